//! Textures: their formats and uses, their mip levels (made at load by a 2x2 box, redone
//! in linear space for sRGB reads), the sRGB encode they use, and the samplers.

/// Pixel layout of a CPU-side texture. Block-compressed formats keep their blocks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TextureFormat {
    /// 8-bit RGBA, one byte per channel, row-major, no padding.
    Rgba8,
    /// BC1 (DXT1), 8 bytes per 4×4 block.
    Bc1,
    /// BC3 (DXT5), 16 bytes per 4×4 block.
    Bc3,
    /// BC5 (two-channel), 16 bytes per 4×4 block.
    Bc5,
    /// BC7, 16 bytes per 4×4 block.
    Bc7,
}

impl TextureFormat {
    /// Bytes of one mip level of `w`×`h` texels.
    pub fn level_size(self, w: u32, h: u32) -> usize {
        let blocks = |n: u32| n.div_ceil(4).max(1) as usize;
        match self {
            TextureFormat::Rgba8 => w as usize * h as usize * 4,
            TextureFormat::Bc1 => blocks(w) * blocks(h) * 8,
            TextureFormat::Bc3 | TextureFormat::Bc5 | TextureFormat::Bc7 => blocks(w) * blocks(h) * 16,
        }
    }
}

/// How a texture's colour values are meant: colour data may be sRGB encoded,
/// data maps (normals, metallic-smooth) are always linear.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TextureUsage {
    Color,
    Data,
}

/// A texture in host memory with all of its mip levels, largest first.
#[derive(Clone, Debug)]
pub struct Texture {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub format: TextureFormat,
    pub usage: TextureUsage,
    /// Level 0 first; each level is `format.level_size(max(1, w >> i), max(1, h >> i))` bytes.
    pub levels: Vec<Vec<u8>>,
    /// Whether levels 1.. were generated from level 0 (by `from_rgba8`), and may be
    /// generated again for another colour space; false for a file's own levels.
    pub mips_generated: bool,
    /// The content hash of the image file level 0 was decoded from, when it came from
    /// one: the texture cache's key for the other mip rules (`with_linear_mips`).
    pub source_hash: Option<u128>,
}

/// The full mip chain of an RGBA8 image, level 0 first: each level's texel is `average`
/// of the 2×2 texels above it (clamped at odd edges), channel by channel in RGBA order;
/// `average` gets the channel (0–3) and the four bytes in the order (0,0), (1,0), (0,1),
/// (1,1). Rows are made a band at a time on the machine's cores when a level is large.
fn box_mips(level0: Vec<u8>, width: u32, height: u32, average: impl Fn(usize, [u8; 4]) -> u8 + Sync) -> Vec<Vec<u8>> {
    let mut levels = vec![level0];
    let (mut w, mut h) = (width as usize, height as usize);
    while w > 1 || h > 1 {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let src = levels.last().map(|l| l.as_slice()).unwrap_or(&[]);
        let row = |y: usize, out: &mut [u8]| {
            let a = &src[2 * y * w * 4..][..w * 4];
            let b = &src[(2 * y + 1).min(h - 1) * w * 4..][..w * 4];
            if w >= 2 {
                // Every output texel has two source columns: 8 bytes of each row.
                for ((o, a), b) in out.chunks_exact_mut(4).zip(a.chunks_exact(8)).zip(b.chunks_exact(8)) {
                    for c in 0..4 {
                        o[c] = average(c, [a[c], a[4 + c], b[c], b[4 + c]]);
                    }
                }
            } else {
                for c in 0..4 {
                    out[c] = average(c, [a[c], a[c], b[c], b[c]]);
                }
            }
        };
        let mut dst = vec![0u8; nw * nh * 4];
        // Bands of rows, a few per core, once a level is big enough to be worth a thread.
        const PARALLEL_TEXELS: usize = 256 * 256;
        if nw * nh >= PARALLEL_TEXELS {
            let band_rows = nh.div_ceil(16);
            crate::par::for_each_chunk_mut(&mut dst, band_rows * nw * 4, |k, out| {
                for (i, r) in out.chunks_exact_mut(nw * 4).enumerate() {
                    row(k * band_rows + i, r);
                }
            });
        } else {
            for (y, r) in dst.chunks_exact_mut(nw * 4).enumerate() {
                row(y, r);
            }
        }
        levels.push(dst);
        w = nw;
        h = nh;
    }
    levels
}

/// `from_rgba8`'s mip chain of RGBA8 level-0 pixels: each level a 2x2 box of the bytes.
pub fn byte_box_mips(level0: Vec<u8>, width: u32, height: u32) -> Vec<Vec<u8>> {
    box_mips(level0, width, height, byte_mean)
}

/// The rounded mean of four bytes.
fn byte_mean(_channel: usize, q: [u8; 4]) -> u8 {
    ((q[0] as u32 + q[1] as u32 + q[2] as u32 + q[3] as u32 + 2) / 4) as u8
}


/// sRGB's decoding (IEC 61966-2-1) of every byte value.
pub fn srgb_decode_table() -> [f32; 256] {
    let mut t = [0.0f32; 256];
    for (i, v) in t.iter_mut().enumerate() {
        let c = i as f64 / 255.0;
        *v = if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) } as f32;
    }
    t
}

/// sRGB's encoding (IEC 61966-2-1) of a linear value in [0, 1], rounded to the nearest byte.
pub fn srgb_encode_u8(linear: f32) -> u8 {
    let l = linear.clamp(0.0, 1.0) as f64;
    let c = if l <= 0.0031308 { l * 12.92 } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 };
    (c * 255.0).round().clamp(0.0, 255.0) as u8
}

/// The steps of `srgb_encode_u8` (entry k, 1..=255: the least f32 whose byte is at least
/// k) and their bucket table (`output::step_buckets`), found once by bisection over the
/// f32s of [0, 1]: the function is a monotone step function of its input, so the byte of
/// any value is the number of steps at or below it.
fn srgb_u8_steps() -> &'static ([f32; 256], Vec<u8>) {
    static STEPS: std::sync::OnceLock<([f32; 256], Vec<u8>)> = std::sync::OnceLock::new();
    STEPS.get_or_init(|| {
        let steps = crate::output::steps_of(srgb_encode_u8);
        // The sRGB steps are spaced as the display's (the first at 1.5e-4, the top ones
        // 0.9% apart), which the buckets are sized for; a failure here is a bug, and
        // the per-value formula stays correct.
        let buckets = crate::output::step_buckets(&steps).unwrap_or_default();
        (steps, buckets)
    })
}

/// `srgb_encode_u8` without its f64 `pow`: the step table read through its buckets, the
/// same byte for every f32 (tested around every step and across [0, 1]). Mip generation
/// encodes a byte per channel per texel, where the `pow` cost 60-80 ms a 1024² texture.
pub fn srgb_encode_u8_fast(linear: f32) -> u8 {
    let (steps, buckets) = srgb_u8_steps();
    if buckets.is_empty() {
        return srgb_encode_u8(linear);
    }
    crate::output::quantize_by_buckets(linear, steps, buckets)
}

impl Texture {
    /// An RGBA8 texture from level-0 pixels; mips are generated by a 2×2 box filter of
    /// the bytes (what a UNORM read averages: data maps, and colour in book mode, where
    /// the samples read colour textures as UNORM). An sRGB read gets its mips averaged
    /// in linear space instead at upload (`with_linear_mips`).
    pub fn from_rgba8(name: &str, width: u32, height: u32, usage: TextureUsage, pixels: Vec<u8>) -> Texture {
        debug_assert_eq!(pixels.len(), width as usize * height as usize * 4);
        Texture::from_levels(name, width, height, usage, byte_box_mips(pixels, width, height), None)
    }

    /// An RGBA8 texture from a full mip chain made by `byte_box_mips` (as `from_rgba8`
    /// makes it, or as the texture cache kept it), decoded from a file of content hash
    /// `source_hash`.
    pub fn from_levels(name: &str, width: u32, height: u32, usage: TextureUsage, levels: Vec<Vec<u8>>, source_hash: Option<u128>) -> Texture {
        Texture { name: name.to_string(), width, height, format: TextureFormat::Rgba8, usage, levels, mips_generated: true, source_hash }
    }

    /// This texture with its mip levels regenerated from level 0 averaged in linear
    /// space, for a read through an sRGB view: RGB decoded from sRGB, averaged 2×2, and
    /// encoded again (alpha, always linear, averaged as is). Averaging the encoded bytes
    /// instead darkens every minified colour texture: a black and white checkerboard
    /// becomes byte 128, linear 0.216, where the linear mean is 0.5. `None` when there is
    /// nothing to redo: no generated RGBA8 mips (a DDS file brings its own levels).
    pub fn with_linear_mips(&self) -> Option<Texture> {
        if self.format != TextureFormat::Rgba8 || !self.mips_generated || self.levels.len() < 2 {
            return None;
        }
        use super::texture_cache::{self as cache, Key, MipRule};
        let key = self.source_hash.map(|h| Key::derive(h, "image", MipRule::SrgbLinear));
        if let Some((_, _, levels)) = key.and_then(cache::load).filter(|(w, h, _)| (*w, *h) == (self.width, self.height)) {
            return Some(Texture { name: self.name.clone(), levels, ..*self });
        }
        let lut = srgb_decode_table();
        let (steps, buckets) = srgb_u8_steps();
        let levels = box_mips(self.levels[0].clone(), self.width, self.height, |c, quad| {
            if c == 3 {
                byte_mean(c, quad)
            } else {
                // Summed in the quad's order: the same f32 as before, whatever the order of work.
                let mean = (lut[quad[0] as usize] + lut[quad[1] as usize] + lut[quad[2] as usize] + lut[quad[3] as usize]) * 0.25;
                if buckets.is_empty() {
                    srgb_encode_u8(mean)
                } else {
                    crate::output::quantize_by_buckets(mean, steps, buckets)
                }
            }
        });
        if let Some(key) = key {
            cache::store(key, self.width, self.height, &levels);
        }
        Some(Texture { name: self.name.clone(), width: self.width, height: self.height, format: self.format, usage: self.usage, levels, mips_generated: true, source_hash: self.source_hash })
    }

    /// A 1×1 texture of one RGBA8 value.
    pub fn solid(name: &str, usage: TextureUsage, rgba: [u8; 4]) -> Texture {
        Texture::from_rgba8(name, 1, 1, usage, rgba.to_vec())
    }
}

/// How a material's textures are filtered and wrapped (glTF samplers; the book uses
/// linear filtering and wrap).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TextureSampler {
    pub mag_linear: bool,
    pub min_linear: bool,
    /// `None`: no mipmapping; `Some(linear)`: mip levels blended or nearest.
    pub mipmap_linear: Option<bool>,
    pub wrap_u: TextureWrap,
    pub wrap_v: TextureWrap,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TextureWrap {
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

impl Default for TextureSampler {
    /// The book's s0: linear, mipmapped, wrapping.
    fn default() -> Self {
        TextureSampler { mag_linear: true, min_linear: true, mipmap_linear: Some(true), wrap_u: TextureWrap::Repeat, wrap_v: TextureWrap::Repeat }
    }
}

#[cfg(test)]
mod mip_tests {
    use super::*;

    /// A 1-texel black/white checkerboard, `n`×`n`, opaque.
    fn checker(n: u32) -> Vec<u8> {
        (0..n * n).flat_map(|i| if (i % n + i / n) % 2 == 0 { [0, 0, 0, 255] } else { [255, 255, 255, 255] }).collect()
    }

    #[test]
    fn srgb_mips_of_a_checkerboard_hold_the_linear_mean() {
        let t = Texture::from_rgba8("checker", 64, 64, TextureUsage::Color, checker(64));
        // Byte averages: 128, which an sRGB read decodes to 0.216.
        assert!(t.levels[1..].iter().all(|l| l.chunks(4).all(|p| p[0] == 128 && p[3] == 255)));
        let lin = t.with_linear_mips().expect("generated mips are redone");
        let lut = srgb_decode_table();
        assert_eq!(lin.levels[0], t.levels[0], "level 0 is the file's");
        assert_eq!(lin.levels.len(), 7);
        for (i, level) in lin.levels.iter().enumerate().skip(1) {
            for p in level.chunks(4) {
                // Half a step of sRGB-8 near 0.5 is 0.003: the mean as the nearest byte.
                assert!((lut[p[0] as usize] - 0.5).abs() < 0.003, "level {i}: byte {} decodes to {}", p[0], lut[p[0] as usize]);
                assert_eq!(p[3], 255);
            }
        }
        // Round trip: every byte encodes back to itself.
        assert!((0..=255u8).all(|b| srgb_encode_u8(lut[b as usize]) == b));
    }

    /// The table-driven encode gives `srgb_encode_u8`'s byte for every f32 within 256
    /// ulps of each step (where a rounding difference could show), for every 61st f32 of
    /// [0, 1] between them, and outside [0, 1] (negative, NaN, above 1).
    #[test]
    fn fast_srgb_encode_equals_the_formula() {
        let (steps, buckets) = srgb_u8_steps();
        assert_eq!(buckets.len(), crate::output::STEP_BUCKETS, "the step buckets were refused");
        for k in 1..256 {
            let b = steps[k].to_bits();
            for bits in b.saturating_sub(256)..=(b + 256).min(1.0f32.to_bits()) {
                let x = f32::from_bits(bits);
                assert_eq!(srgb_encode_u8_fast(x), srgb_encode_u8(x), "step {k}, x = {x:e}");
            }
        }
        for bits in (0..=1.0f32.to_bits()).step_by(61) {
            let x = f32::from_bits(bits);
            assert_eq!(srgb_encode_u8_fast(x), srgb_encode_u8(x), "x = {x:e}");
        }
        for x in [-0.0, -1e-30, -1.0, f32::NEG_INFINITY, 1.0, 1.0 + f32::EPSILON, 2.0, f32::INFINITY, f32::NAN] {
            assert_eq!(srgb_encode_u8_fast(x), srgb_encode_u8(x), "x = {x:e}");
        }
    }

    #[test]
    #[ignore = "a timing, not a check: cargo test --release --lib mip_timing -- --ignored --nocapture"]
    fn mip_timing() {
        let n = 1024u32;
        let px: Vec<u8> = (0..n * n * 4).map(|i| (i * 2654435761u32 >> 24) as u8).collect();
        let t = std::time::Instant::now();
        let tex = Texture::from_rgba8("t", n, n, TextureUsage::Color, px);
        let t1 = t.elapsed();
        let _ = tex.with_linear_mips();
        let t2 = t.elapsed();
        let lut = srgb_decode_table();
        let _ = box_mips(tex.levels[0].clone(), n, n, |c, quad| {
            if c == 3 {
                byte_mean(c, quad)
            } else {
                srgb_encode_u8(quad.iter().map(|&b| lut[b as usize]).sum::<f32>() * 0.25)
            }
        });
        let t3 = t.elapsed();
        eprintln!("1024^2: byte mips {t1:?}, linear mips {:?} (by the f64 formula: {:?})", t2 - t1, t3 - t2);
    }

    /// The mip chain by the definition, one texel and channel at a time: each texel the
    /// mean of the 2×2 above it, coordinates clamped to the level's last row and column.
    fn mips_by_definition(level0: &[u8], width: u32, height: u32, average: impl Fn(usize, [u8; 4]) -> u8) -> Vec<Vec<u8>> {
        let mut levels = vec![level0.to_vec()];
        let (mut w, mut h) = (width, height);
        while w > 1 || h > 1 {
            let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
            let src = &levels[levels.len() - 1];
            let mut dst = vec![0u8; (nw * nh * 4) as usize];
            for y in 0..nh {
                for x in 0..nw {
                    for c in 0..4 {
                        let at = |dx: u32, dy: u32| src[((((2 * y + dy).min(h - 1)) * w + (2 * x + dx).min(w - 1)) * 4 + c) as usize];
                        dst[((y * nw + x) * 4 + c) as usize] = average(c as usize, [at(0, 0), at(1, 0), at(0, 1), at(1, 1)]);
                    }
                }
            }
            levels.push(dst);
            (w, h) = (nw, nh);
        }
        levels
    }

    /// The row-wise (and, for big levels, banded) chain is the definition's, byte for byte,
    /// for byte means and linear-space means, at odd, even, one-wide and one-high sizes and
    /// at one big enough to be made on several threads.
    #[test]
    fn mip_chains_equal_the_definition() {
        let lut = srgb_decode_table();
        let linear = |c: usize, q: [u8; 4]| if c == 3 { byte_mean(c, q) } else { srgb_encode_u8(q.iter().map(|&b| lut[b as usize]).sum::<f32>() * 0.25) };
        for (w, h) in [(1, 1), (1, 7), (9, 1), (5, 3), (2, 2), (7, 7), (64, 33), (600, 515)] {
            let px: Vec<u8> = (0..w * h * 4).map(|i: u32| (i.wrapping_mul(2654435761) >> 24) as u8).collect();
            let bytes = Texture::from_rgba8("t", w, h, TextureUsage::Color, px.clone());
            assert_eq!(bytes.levels, mips_by_definition(&px, w, h, byte_mean), "{w}x{h} byte means");
            let want = mips_by_definition(&px, w, h, linear);
            match bytes.with_linear_mips() {
                Some(lin) => assert_eq!(lin.levels, want, "{w}x{h} linear means"),
                None => assert_eq!(want.len(), 1, "{w}x{h}: only a 1x1 has no mips to redo"),
            }
        }
    }

    #[test]
    fn a_files_own_levels_are_kept() {
        let mut t = Texture::from_rgba8("checker", 8, 8, TextureUsage::Color, checker(8));
        t.mips_generated = false;
        assert!(t.with_linear_mips().is_none());
        assert!(Texture::solid("one texel", TextureUsage::Color, [1, 2, 3, 4]).with_linear_mips().is_none());
    }
}
