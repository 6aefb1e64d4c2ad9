//! The one pseudo-random stream of the project: xorshift64* (Vigna, "An experimental
//! exploration of Marsaglia's xorshift generators, scrambled", 2016). Small,
//! deterministic from its seed, and no crate: what the fuzzers, the reciprocity checks
//! and the direction sampling need (not cryptography, not statistics beyond spreading).

/// xorshift64* with a fixed seed chosen by the caller (any nonzero value).
#[derive(Clone, Debug)]
pub struct XorShift64Star(u64);

impl XorShift64Star {
    /// A stream from `seed` (0 is replaced by 1: the all-zero state never leaves zero).
    pub fn new(seed: u64) -> Self {
        XorShift64Star(seed.max(1))
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [0, 1) with 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform-ish in 0..n (modulo bias is irrelevant for picking mutations); 0 for n = 0.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_values_follow_the_published_recurrence() {
        // By hand from the recurrence for seed 1: x ^= x >> 12 (1), x ^= x << 25
        // (0x2000001), x ^= x >> 27 (0x2000001), times 0x2545F4914F6CDD1D mod 2^64.
        let mut r = XorShift64Star::new(1);
        assert_eq!(r.next_u64(), 0x2000001u64.wrapping_mul(0x2545_F491_4F6C_DD1D));
        let f = r.next_f64();
        assert!((0.0..1.0).contains(&f));
        assert_eq!(XorShift64Star::new(0).next_u64(), XorShift64Star::new(1).next_u64());
    }
}
