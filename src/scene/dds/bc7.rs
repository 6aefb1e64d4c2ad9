//! BC7 block decoder, written from the format specification (Khronos Data Format
//! Specification, "BC7"; Direct3D 11 "BC7 format"). One 16-byte block in, 16 RGBA8
//! texels out, row-major. Every bit pattern decodes to something: the reserved mode
//! (first byte zero) gives transparent black, as the specification requires.

/// Field widths of one BC7 mode, in the order the fields appear in the block.
struct Mode {
    subsets: usize,
    partition_bits: u32,
    rotation_bits: u32,
    index_selection_bits: u32,
    color_bits: u32,
    alpha_bits: u32,
    /// One p-bit per endpoint (modes 0, 3, 6, 7).
    endpoint_pbits: bool,
    /// One p-bit per subset, shared by its two endpoints (mode 1).
    shared_pbits: bool,
    /// Primary index width (colour, and alpha unless a secondary set exists).
    index_bits: u32,
    /// Secondary index width (modes 4 and 5), 0 when absent.
    index2_bits: u32,
}

#[allow(clippy::too_many_arguments)] // one row of the specification's mode table
const fn mode(
    subsets: usize,
    partition_bits: u32,
    rotation_bits: u32,
    index_selection_bits: u32,
    color_bits: u32,
    alpha_bits: u32,
    endpoint_pbits: bool,
    shared_pbits: bool,
    index_bits: u32,
    index2_bits: u32,
) -> Mode {
    Mode {
        subsets,
        partition_bits,
        rotation_bits,
        index_selection_bits,
        color_bits,
        alpha_bits,
        endpoint_pbits,
        shared_pbits,
        index_bits,
        index2_bits,
    }
}

#[rustfmt::skip]
const MODES: [Mode; 8] = [
    //   NS PB RB ISB CB AB  EPB    SPB    IB IB2
    mode(3, 4, 0, 0,  4, 0, true,  false, 3, 0),
    mode(2, 6, 0, 0,  6, 0, false, true,  3, 0),
    mode(3, 6, 0, 0,  5, 0, false, false, 2, 0),
    mode(2, 6, 0, 0,  7, 0, true,  false, 2, 0),
    mode(1, 0, 2, 1,  5, 6, false, false, 2, 3),
    mode(1, 0, 2, 0,  7, 8, false, false, 2, 2),
    mode(1, 0, 0, 0,  7, 7, true,  false, 4, 0),
    mode(2, 6, 0, 0,  5, 5, true,  false, 2, 0),
];

/// Interpolation weights (out of 64) for 2-, 3- and 4-bit indices.
const WEIGHTS2: [u32; 4] = [0, 21, 43, 64];
const WEIGHTS3: [u32; 8] = [0, 9, 18, 27, 37, 46, 55, 64];
const WEIGHTS4: [u32; 16] = [0, 4, 9, 13, 17, 21, 26, 30, 34, 38, 43, 47, 51, 55, 60, 64];

/// Two-subset partitions: bit `i` is the subset of texel `i`.
#[rustfmt::skip]
pub(crate) const PARTITIONS2: [u16; 64] = [
    0xCCCC, 0x8888, 0xEEEE, 0xECC8, 0xC880, 0xFEEC, 0xFEC8, 0xEC80,
    0xC800, 0xFFEC, 0xFE80, 0xE800, 0xFFE8, 0xFF00, 0xFFF0, 0xF000,
    0xF710, 0x008E, 0x7100, 0x08CE, 0x008C, 0x7310, 0x3100, 0x8CCE,
    0x088C, 0x3110, 0x6666, 0x366C, 0x17E8, 0x0FF0, 0x718E, 0x399C,
    0xAAAA, 0xF0F0, 0x5A5A, 0x33CC, 0x3C3C, 0x55AA, 0x9696, 0xA55A,
    0x73CE, 0x13C8, 0x324C, 0x3BDC, 0x6996, 0xC33C, 0x9966, 0x0660,
    0x0272, 0x04E4, 0x4E40, 0x2720, 0xC936, 0x936C, 0x39C6, 0x639C,
    0x9336, 0x9CC6, 0x817E, 0xE718, 0xCCF0, 0x0FCC, 0x7744, 0xEE22,
];

/// Three-subset partitions, texel by texel.
#[rustfmt::skip]
pub(crate) const PARTITIONS3: [[u8; 16]; 64] = [
    [0,0,1,1, 0,0,1,1, 0,2,2,1, 2,2,2,2], [0,0,0,1, 0,0,1,1, 2,2,1,1, 2,2,2,1],
    [0,0,0,0, 2,0,0,1, 2,2,1,1, 2,2,1,1], [0,2,2,2, 0,0,2,2, 0,0,1,1, 0,1,1,1],
    [0,0,0,0, 0,0,0,0, 1,1,2,2, 1,1,2,2], [0,0,1,1, 0,0,1,1, 0,0,2,2, 0,0,2,2],
    [0,0,2,2, 0,0,2,2, 1,1,1,1, 1,1,1,1], [0,0,1,1, 0,0,1,1, 2,2,1,1, 2,2,1,1],
    [0,0,0,0, 0,0,0,0, 1,1,1,1, 2,2,2,2], [0,0,0,0, 1,1,1,1, 1,1,1,1, 2,2,2,2],
    [0,0,0,0, 1,1,1,1, 2,2,2,2, 2,2,2,2], [0,0,1,2, 0,0,1,2, 0,0,1,2, 0,0,1,2],
    [0,1,1,2, 0,1,1,2, 0,1,1,2, 0,1,1,2], [0,1,2,2, 0,1,2,2, 0,1,2,2, 0,1,2,2],
    [0,0,1,1, 0,1,1,2, 1,1,2,2, 1,2,2,2], [0,0,1,1, 2,0,0,1, 2,2,0,0, 2,2,2,0],
    [0,0,0,1, 0,0,1,1, 0,1,1,2, 1,1,2,2], [0,1,1,1, 0,0,1,1, 2,0,0,1, 2,2,0,0],
    [0,0,0,0, 1,1,2,2, 1,1,2,2, 1,1,2,2], [0,0,2,2, 0,0,2,2, 0,0,2,2, 1,1,1,1],
    [0,1,1,1, 0,1,1,1, 0,2,2,2, 0,2,2,2], [0,0,0,1, 0,0,0,1, 2,2,2,1, 2,2,2,1],
    [0,0,0,0, 0,0,1,1, 0,1,2,2, 0,1,2,2], [0,0,0,0, 1,1,0,0, 2,2,1,0, 2,2,1,0],
    [0,1,2,2, 0,1,2,2, 0,0,1,1, 0,0,0,0], [0,0,1,2, 0,0,1,2, 1,1,2,2, 2,2,2,2],
    [0,1,1,0, 1,2,2,1, 1,2,2,1, 0,1,1,0], [0,0,0,0, 0,1,1,0, 1,2,2,1, 1,2,2,1],
    [0,0,2,2, 1,1,0,2, 1,1,0,2, 0,0,2,2], [0,1,1,0, 0,1,1,0, 2,0,0,2, 2,2,2,2],
    [0,0,1,1, 0,1,2,2, 0,1,2,2, 0,0,1,1], [0,0,0,0, 2,0,0,0, 2,2,1,1, 2,2,2,1],
    [0,0,0,0, 0,0,0,2, 1,1,2,2, 1,2,2,2], [0,2,2,2, 0,0,2,2, 0,0,1,2, 0,0,1,1],
    [0,0,1,1, 0,0,1,2, 0,0,2,2, 0,2,2,2], [0,1,2,0, 0,1,2,0, 0,1,2,0, 0,1,2,0],
    [0,0,0,0, 1,1,1,1, 2,2,2,2, 0,0,0,0], [0,1,2,0, 1,2,0,1, 2,0,1,2, 0,1,2,0],
    [0,1,2,0, 2,0,1,2, 1,2,0,1, 0,1,2,0], [0,0,1,1, 2,2,0,0, 1,1,2,2, 0,0,1,1],
    [0,0,1,1, 1,1,2,2, 2,2,0,0, 0,0,1,1], [0,1,0,1, 0,1,0,1, 2,2,2,2, 2,2,2,2],
    [0,0,0,0, 0,0,0,0, 2,1,2,1, 2,1,2,1], [0,0,2,2, 1,1,2,2, 0,0,2,2, 1,1,2,2],
    [0,0,2,2, 0,0,1,1, 0,0,2,2, 0,0,1,1], [0,2,2,0, 1,2,2,1, 0,2,2,0, 1,2,2,1],
    [0,1,0,1, 2,2,2,2, 2,2,2,2, 0,1,0,1], [0,0,0,0, 2,1,2,1, 2,1,2,1, 2,1,2,1],
    [0,1,0,1, 0,1,0,1, 0,1,0,1, 2,2,2,2], [0,2,2,2, 0,1,1,1, 0,2,2,2, 0,1,1,1],
    [0,0,0,2, 1,1,1,2, 0,0,0,2, 1,1,1,2], [0,0,0,0, 2,1,1,2, 2,1,1,2, 2,1,1,2],
    [0,2,2,2, 0,1,1,1, 0,1,1,1, 0,2,2,2], [0,0,0,2, 1,1,1,2, 1,1,1,2, 0,0,0,2],
    [0,1,1,0, 0,1,1,0, 0,1,1,0, 2,2,2,2], [0,0,0,0, 0,0,0,0, 2,1,1,2, 2,1,1,2],
    [0,1,1,0, 0,1,1,0, 2,2,2,2, 2,2,2,2], [0,0,2,2, 0,0,1,1, 0,0,1,1, 0,0,2,2],
    [0,0,2,2, 1,1,2,2, 1,1,2,2, 0,0,2,2], [0,0,0,0, 0,0,0,0, 0,0,0,0, 2,1,1,2],
    [0,0,0,2, 0,0,0,1, 0,0,0,2, 0,0,0,1], [0,2,2,2, 1,2,2,2, 0,2,2,2, 1,2,2,2],
    [0,1,0,1, 2,2,2,2, 2,2,2,2, 2,2,2,2], [0,1,1,1, 2,0,1,1, 2,2,0,1, 2,2,2,0],
];

/// Anchor texel of subset 1 in two-subset partitions.
#[rustfmt::skip]
pub(crate) const ANCHORS2: [u8; 64] = [
    15,15,15,15,15,15,15,15, 15,15,15,15,15,15,15,15,
    15, 2, 8, 2, 2, 8, 8,15,  2, 8, 2, 2, 8, 8, 2, 2,
    15,15, 6, 8, 2, 8,15,15,  2, 8, 2, 2, 2,15,15, 6,
     6, 2, 6, 8,15,15, 2, 2, 15,15,15,15,15, 2, 2,15,
];

/// Anchor texels of subsets 1 and 2 in three-subset partitions.
#[rustfmt::skip]
pub(crate) const ANCHORS3: [[u8; 2]; 64] = [
    [3,15], [3,8], [15,8], [15,3], [8,15], [3,15], [15,3], [15,8],
    [8,15], [8,15], [6,15], [6,15], [6,15], [5,15], [3,15], [3,8],
    [3,15], [3,8], [8,15], [15,3], [3,15], [3,8], [6,15], [10,8],
    [5,3], [8,15], [8,6], [6,10], [8,15], [5,15], [15,10], [15,8],
    [8,15], [15,3], [3,15], [5,10], [6,10], [10,8], [8,9], [15,10],
    [15,6], [3,15], [15,8], [5,15], [15,3], [15,6], [15,6], [15,8],
    [3,15], [15,3], [5,15], [5,15], [5,15], [8,15], [5,15], [10,15],
    [5,15], [10,15], [8,15], [13,15], [15,3], [12,15], [3,15], [3,8],
];

/// Reads fields least significant bit first, as BC7 stores them.
struct Bits {
    value: u128,
    pos: u32,
}

impl Bits {
    fn read(&mut self, n: u32) -> u8 {
        // n <= 8 everywhere in BC7; pos never passes 128 for a valid mode table
        // (each mode's fields add up to exactly 128 bits, checked by a test).
        let v = self.value.checked_shr(self.pos).unwrap_or(0) & ((1u128 << n) - 1);
        self.pos += n;
        v as u8
    }
}

/// Bit replication from `bits` (5..=8) to 8 bits.
fn expand(v: u8, bits: u32) -> u8 {
    if bits >= 8 {
        v
    } else {
        let v = v << (8 - bits);
        v | (v >> bits)
    }
}

fn interpolate(e0: u8, e1: u8, weight: u32) -> u8 {
    (((64 - weight) * e0 as u32 + weight * e1 as u32 + 32) >> 6) as u8
}

fn weight(bits: u32, index: u8) -> u32 {
    let i = index as usize;
    match bits {
        2 => WEIGHTS2[i & 3],
        3 => WEIGHTS3[i & 7],
        _ => WEIGHTS4[i & 15],
    }
}

/// Subset of each texel and whether it is an anchor (its index has one bit less).
fn layout(subsets: usize, partition: usize) -> ([u8; 16], [bool; 16]) {
    let mut subset = [0u8; 16];
    let mut anchor = [false; 16];
    anchor[0] = true;
    let p = partition & 63;
    match subsets {
        2 => {
            for (i, s) in subset.iter_mut().enumerate() {
                *s = ((PARTITIONS2[p] >> i) & 1) as u8;
            }
            anchor[ANCHORS2[p] as usize & 15] = true;
        }
        3 => {
            subset = PARTITIONS3[p];
            for a in ANCHORS3[p] {
                anchor[a as usize & 15] = true;
            }
        }
        _ => {}
    }
    (subset, anchor)
}

/// Decodes one BC7 block into 16 RGBA8 texels, row-major.
pub fn decode_block(block: &[u8; 16]) -> [[u8; 4]; 16] {
    if block[0] == 0 {
        return [[0; 4]; 16];
    }
    let mode_index = block[0].trailing_zeros();
    let m = &MODES[mode_index as usize];
    let mut bits = Bits { value: u128::from_le_bytes(*block), pos: mode_index + 1 };
    let partition = bits.read(m.partition_bits) as usize;
    let rotation = bits.read(m.rotation_bits);
    let index_selection = bits.read(m.index_selection_bits);

    // endpoints[subset][end][channel], stored channel-major: all R, then G, B, A.
    let mut endpoints = [[[0u8; 4]; 2]; 3];
    for channel in 0..4 {
        let width = if channel < 3 { m.color_bits } else { m.alpha_bits };
        if width == 0 {
            continue;
        }
        for subset in endpoints.iter_mut().take(m.subsets) {
            for end in subset.iter_mut() {
                end[channel] = bits.read(width);
            }
        }
    }
    let (mut color_bits, mut alpha_bits) = (m.color_bits, m.alpha_bits);
    if m.endpoint_pbits || m.shared_pbits {
        for subset in endpoints.iter_mut().take(m.subsets) {
            let shared = if m.shared_pbits { bits.read(1) } else { 0 };
            for end in subset.iter_mut() {
                let p = if m.endpoint_pbits { bits.read(1) } else { shared };
                for c in end.iter_mut() {
                    *c = (*c << 1) | p;
                }
            }
        }
        color_bits += 1;
        if alpha_bits > 0 {
            alpha_bits += 1;
        }
    }
    for subset in endpoints.iter_mut() {
        for end in subset.iter_mut() {
            for c in end.iter_mut().take(3) {
                *c = expand(*c, color_bits);
            }
            end[3] = if alpha_bits > 0 { expand(end[3], alpha_bits) } else { 255 };
        }
    }

    let (subset_of, anchor) = layout(m.subsets, partition);
    let mut primary = [0u8; 16];
    for (i, index) in primary.iter_mut().enumerate() {
        *index = bits.read(m.index_bits - anchor[i] as u32);
    }
    let mut secondary = [0u8; 16];
    if m.index2_bits > 0 {
        for (i, index) in secondary.iter_mut().enumerate() {
            *index = bits.read(m.index2_bits - (i == 0) as u32);
        }
    }

    let mut out = [[0u8; 4]; 16];
    for (i, texel) in out.iter_mut().enumerate() {
        let [e0, e1] = endpoints[subset_of[i] as usize % 3];
        let (color_w, alpha_w) = if m.index2_bits == 0 {
            let w = weight(m.index_bits, primary[i]);
            (w, w)
        } else if index_selection == 0 {
            (weight(m.index_bits, primary[i]), weight(m.index2_bits, secondary[i]))
        } else {
            (weight(m.index2_bits, secondary[i]), weight(m.index_bits, primary[i]))
        };
        for c in 0..3 {
            texel[c] = interpolate(e0[c], e1[c], color_w);
        }
        texel[3] = interpolate(e0[3], e1[3], alpha_w);
        match rotation {
            1 => texel.swap(0, 3),
            2 => texel.swap(1, 3),
            3 => texel.swap(2, 3),
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests;
