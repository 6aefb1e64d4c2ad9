//! Writing frames: EXR holds the linear value the shader wrote; PNG what a person sees
//! (book colour: the clamped UNORM value; linear colour: tonemapped, sRGB-encoded).

use crate::vk::Readback;
use std::path::Path;

/// How colour textures are read: `Book` as UNORM (the samples' gamma-naive reading),
/// `Linear` decoded from sRGB by the sampler.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum ColorMode {
    Book,
    Linear,
}

impl std::str::FromStr for ColorMode {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        crate::parse::value_enum(s)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{path}: {msg}")]
    Write { path: String, msg: String },
    #[error("{path}: {msg}")]
    Read { path: String, msg: String },
}

pub type Result<V, E = Error> = std::result::Result<V, E>;

/// PBR Neutral: where highlight compression begins.
pub const PBR_NEUTRAL_START_COMPRESSION: f32 = 0.8 - 0.04;
/// PBR Neutral: how fast compressed highlights go to white.
pub const PBR_NEUTRAL_DESATURATION: f32 = 0.15;
/// PBR Neutral's toe: below this darkest channel the offset is x - TOE_SCALE x²,
/// above it MAX_OFFSET (the two meet at x = 0.08).
pub const PBR_NEUTRAL_TOE_END: f32 = 0.08;
pub const PBR_NEUTRAL_TOE_SCALE: f32 = 6.25;
pub const PBR_NEUTRAL_MAX_OFFSET: f32 = 0.04;

/// Khronos PBR Neutral tone mapping (Khronos 3D Commerce working group, 2024): leaves
/// colours below ~0.76 untouched apart from a small toe, compresses highlights. The GPU's
/// display pass (glsl/include/display.glsl) repeats it operation for operation.
pub fn pbr_neutral(c: [f32; 3]) -> [f32; 3] {
    const START_COMPRESSION: f32 = PBR_NEUTRAL_START_COMPRESSION;
    const DESATURATION: f32 = PBR_NEUTRAL_DESATURATION;
    let x = c[0].min(c[1]).min(c[2]);
    // The toe removes a small offset from dark colours (at most 0.04).
    let offset = if x < PBR_NEUTRAL_TOE_END { x - PBR_NEUTRAL_TOE_SCALE * x * x } else { PBR_NEUTRAL_MAX_OFFSET };
    let mut col = [c[0] - offset, c[1] - offset, c[2] - offset];
    let peak = col[0].max(col[1]).max(col[2]);
    if peak < START_COMPRESSION {
        return col;
    }
    let d = 1.0 - START_COMPRESSION;
    let new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    for v in &mut col {
        *v *= new_peak / peak;
    }
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    col.map(|v| v * (1.0 - g) + new_peak * g)
}

/// sRGB encoding (IEC 61966-2-1) of a linear value in [0,1].
pub fn srgb_encode(v: f32) -> f32 {
    if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

fn to_u8(v: f32) -> u8 {
    // NaN becomes 0, like Direct3D's saturate.
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    (v * 255.0 + 0.5) as u8
}

/// The colour handling a frame gets when none is asked for (`--color`): the book's
/// presets and models are shown as the samples showed them (UNORM, no tonemap), the
/// corrected `standard` model in linear colour. The one rule render, view, report and
/// batch apply.
pub fn default_color(preset: bool, shading: crate::brdf::ShadingModel) -> ColorMode {
    match (preset, shading) {
        (true, _) => ColorMode::Book,
        (false, m) if m.is_gltf() => ColorMode::Linear,
        (false, _) => ColorMode::Book,
    }
}

/// One pixel as a person sees it, before 8-bit rounding: book colour as computed (the
/// PNG clamps it), linear colour tonemapped and sRGB-encoded.
pub fn display_value(rgb: [f32; 3], color: ColorMode) -> [f32; 3] {
    match color {
        ColorMode::Book => rgb,
        ColorMode::Linear => pbr_neutral(rgb).map(srgb_encode),
    }
}

/// The displayed value of every pixel, clamped to [0, 1] as the PNG clamps it (NaN as 0),
/// unrounded: packed RGB.
pub fn display_rgb_f32(frame: &Readback, color: ColorMode) -> Vec<f32> {
    frame
        .rgba
        .chunks_exact(4)
        .flat_map(|px| display_value([px[0], px[1], px[2]], color).map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) }))
        .collect()
}

/// The 8-bit value of one channel whose display input (after the tonemap, before the sRGB
/// encode in linear colour; the value itself in book colour) is `t`.
pub fn display_channel_u8(t: f32, color: ColorMode) -> u8 {
    match color {
        ColorMode::Book => to_u8(t),
        ColorMode::Linear => to_u8(srgb_encode(t)),
    }
}

/// The steps of `display_channel_u8` as a function of `t`: entry k (1..=255) is the least
/// f32 whose 8-bit value is at least k (entry 0 is unused, -inf). The function is monotone
/// (a correctly rounded multiply and add, then truncation; in linear colour after
/// `powf`, which the test `display_steps_reproduce_every_f32_in_0_1` checks exhaustively),
/// so the 8-bit value of any t is the number of steps at or below it: what the GPU's display
/// pass computes, with no pow or rounding of its own.
pub fn display_steps(color: ColorMode) -> [f32; 256] {
    steps_of(|t| display_channel_u8(t, color))
}

/// The steps of a monotone map from [0, 1] to bytes with f(0) = 0 and f(1) = 255: entry k
/// (1..=255) is the least f32 whose byte is at least k, found by bisection over the f32
/// bits (non-negative floats order as their bits); entry 0 is unused (-inf).
pub fn steps_of(f: impl Fn(f32) -> u8) -> [f32; 256] {
    let mut steps = [f32::NEG_INFINITY; 256];
    for (k, step) in steps.iter_mut().enumerate().skip(1) {
        let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if f(f32::from_bits(mid)) as usize >= k {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        *step = f32::from_bits(hi);
    }
    steps
}

/// The number of `steps` (display_steps) at or below `t`: the GPU's quantization, on the CPU.
pub fn quantize_by_steps(t: f32, steps: &[f32; 256]) -> u8 {
    steps[1..].iter().filter(|s| t >= **s).count() as u8
}

/// `step_buckets`' first bucket starts at 2^-14, below every colour mode's first step
/// (book 1/510, linear about 1.5e-4), so that every t between the first and last step
/// falls in a bucket.
pub const STEP_BUCKET_LOW_BITS: u32 = 0x3880_0000;
/// Buckets are 2^14 f32 bit patterns wide: 512 to an octave, so a bucket spans at most
/// 2^-9 of its start, less than the relative gap between any two steps of either mode
/// (book: 1/254.5 at the top; linear: about 0.9% at the top, far more below). The builder
/// checks that no bucket holds two steps, whatever the steps.
pub const STEP_BUCKET_SHIFT: u32 = 14;
/// Buckets from 2^-14 to 1: 14 octaves.
pub const STEP_BUCKETS: usize = 14 << (23 - STEP_BUCKET_SHIFT);

/// The number of steps at or below each bucket's first value, for `quantize_by_buckets`:
/// the step function reads in one table load and one compare instead of a search (the
/// GPU display pass's fast path). An error if some bucket holds more than one step, or
/// the steps leave the range the buckets cover.
pub fn step_buckets(steps: &[f32; 256]) -> Result<Vec<u8>, String> {
    if !(steps[1] >= f32::from_bits(STEP_BUCKET_LOW_BITS) && steps[255] <= 1.0) {
        return Err(format!("steps [{:e}, {:e}] leave the buckets' range [2^-14, 1]", steps[1], steps[255]));
    }
    let mut table = Vec::with_capacity(STEP_BUCKETS);
    for b in 0..STEP_BUCKETS as u32 {
        let start = f32::from_bits(STEP_BUCKET_LOW_BITS + (b << STEP_BUCKET_SHIFT));
        let end = f32::from_bits(STEP_BUCKET_LOW_BITS + ((b + 1) << STEP_BUCKET_SHIFT));
        let inside = steps[1..].iter().filter(|s| **s > start && **s < end).count();
        if inside > 1 {
            return Err(format!("bucket [{start:e}, {end:e}) holds {inside} steps"));
        }
        table.push(quantize_by_steps(start, steps));
    }
    Ok(table)
}

/// `quantize_by_steps` through `step_buckets`' table: below the first step 0 (NaN
/// included), at or above the last 255, else the bucket's count plus one if t reaches the
/// next step (at most one step lies inside a bucket, so that is every step it can pass).
pub fn quantize_by_buckets(t: f32, steps: &[f32; 256], buckets: &[u8]) -> u8 {
    if !(t >= steps[1]) {
        return 0;
    }
    if t >= steps[255] {
        return 255;
    }
    let n = buckets[((t.to_bits() - STEP_BUCKET_LOW_BITS) >> STEP_BUCKET_SHIFT) as usize];
    n + (t >= steps[n as usize + 1]) as u8
}

/// Linear colour's steps and their buckets, made once (a few milliseconds).
pub fn linear_step_table() -> &'static ([f32; 256], Vec<u8>) {
    static TABLE: std::sync::OnceLock<([f32; 256], Vec<u8>)> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let steps = display_steps(ColorMode::Linear);
        // An empty table (never, for these steps) falls back to the formula.
        let buckets = step_buckets(&steps).unwrap_or_default();
        (steps, buckets)
    })
}

/// `display_rgba8` for a frame's raw texels, fast: linear colour quantized through the
/// step tables' buckets (no `powf`), a pixel equal to the one before it copied, rows spread
/// over the machine's cores. The same bytes as `display_rgba8` for every input (its
/// quantization is `quantize_by_buckets`, checked against every f32 in [0, 1]); alpha 255,
/// or with `coverage` 255 where the frame's alpha is above 0 and 0 elsewhere. `texels` is
/// the frame's texel bytes (RGBA f16 when `half`, else RGBA f32, native byte order).
/// For CPU drivers, where a compute pass over the frame costs several times this
/// (render/display.rs).
pub fn display_rgba8_texels(texels: &[u8], half: bool, width: u32, height: u32, color: ColorMode, coverage: bool) -> Vec<u8> {
    let (steps, buckets) = linear_step_table();
    let texel = if half { 8 } else { 16 };
    let row_bytes = width as usize * texel;
    let rows: Vec<&[u8]> = texels.chunks(row_bytes).take(height as usize).collect();
    let channel = |v: f32| -> u8 {
        match color {
            ColorMode::Book => to_u8(v),
            ColorMode::Linear if !buckets.is_empty() => quantize_by_buckets(v, steps, buckets),
            ColorMode::Linear => display_channel_u8(v, ColorMode::Linear),
        }
    };
    // Bands of rows, a few per core, so that the cores' shares stay even; each band
    // writes its rows of the one output in place.
    let w = width as usize;
    let mut out = vec![0u8; rows.len() * w * 4];
    let band_rows = rows.len().div_ceil(16).max(1);
    crate::par::for_each_chunk_mut(&mut out, band_rows * w * 4, |k, out_band| {
        let band = &rows[k * band_rows..((k + 1) * band_rows).min(rows.len())];
        // A row's values as f32 (f16 rows converted a row at a time, F16C where the CPU
        // has it) and, per texel, its raw bits, which decide whether it equals the last.
        let mut values = vec![0f32; w * 4];
        let mut halves = vec![0u16; w * 4];
        let mut last: Option<(u128, [u8; 4])> = None;
        for (row, out_row) in band.iter().zip(out_band.chunks_mut(w * 4)) {
            let row = &row[..row.len().min(row_bytes)];
            let n = row.len() / texel;
            let out_row = &mut out_row[..n * 4];
            // A row whose every texel equals the last one converted (a background row)
            // is copies only: its values are not needed.
            if let Some((k, px)) = last {
                let same = match half {
                    true => row.chunks_exact(8).all(|t| t.try_into().map_or(false, |b| u64::from_ne_bytes(b) as u128 == k)),
                    false => row.chunks_exact(16).all(|t| t.try_into().map_or(false, |b| u128::from_ne_bytes(b) == k)),
                };
                if same {
                    for o in out_row.chunks_exact_mut(4) {
                        o.copy_from_slice(&px);
                    }
                    continue;
                }
            }
            if half {
                use half::slice::{HalfBitsSliceExt, HalfFloatSliceExt};
                // The mapped bytes are 2-aligned in practice: read them as u16 in place.
                let bits: &[u16] = match bytemuck::try_cast_slice(&row[..n * 8]) {
                    Ok(b) => b,
                    Err(_) => {
                        for (h, b) in halves.iter_mut().zip(row.chunks_exact(2)) {
                            *h = u16::from_ne_bytes([b[0], b[1]]);
                        }
                        &halves[..n * 4]
                    }
                };
                bits.reinterpret_cast::<half::f16>().convert_to_f32_slice(&mut values[..n * 4]);
            } else {
                for (v, b) in values.iter_mut().zip(row.chunks_exact(4)) {
                    *v = f32::from_ne_bytes([b[0], b[1], b[2], b[3]]);
                }
            }
            for ((x, t), o) in row.chunks_exact(texel).enumerate().zip(out_row.chunks_exact_mut(4)) {
                // The texel's bits as one integer (chunks_exact: always 8 or 16 bytes).
                let key = match half {
                    true => t.try_into().map_or(0, |b| u64::from_ne_bytes(b) as u128),
                    false => t.try_into().map_or(0, u128::from_ne_bytes),
                };
                if let Some((k, px)) = last {
                    if k == key {
                        o.copy_from_slice(&px);
                        continue;
                    }
                }
                let c = &values[4 * x..4 * x + 4];
                let rgb = if color == ColorMode::Linear { pbr_neutral([c[0], c[1], c[2]]) } else { [c[0], c[1], c[2]] };
                let a = if coverage && !(c[3] > 0.0) { 0 } else { 255 };
                let px = [channel(rgb[0]), channel(rgb[1]), channel(rgb[2]), a];
                o.copy_from_slice(&px);
                last = Some((key, px));
            }
        }
    });
    out
}

/// The 8-bit image a person sees.
pub fn display_rgba8(frame: &Readback, color: ColorMode) -> Vec<u8> {
    let mut out = Vec::with_capacity(frame.rgba.len());
    for px in frame.rgba.chunks_exact(4) {
        let rgb = display_value([px[0], px[1], px[2]], color);
        out.extend_from_slice(&[to_u8(rgb[0]), to_u8(rgb[1]), to_u8(rgb[2]), 255]);
    }
    out
}

/// Writes the frame's PNG: the GPU's RGBA8 when the display pass made it, else the CPU's
/// conversion of the linear frame.
pub fn write_png(path: &Path, frame: &Readback, color: ColorMode) -> Result<()> {
    match &frame.display {
        Some(rgba) => write_png_rgba8(path, frame.width, frame.height, rgba),
        None => write_png_rgba8(path, frame.width, frame.height, &display_rgba8(frame, color)),
    }
}

/// How PNGs are deflated: `png`'s fast (fdeflate) compressor with the Paeth filter on
/// every row. Measured on a 1280x720 default-scene frame on the 2-core development machine
/// (tests/display.rs `png_compression_levels`, ignored): fast + adaptive (image's default)
/// 12.7 ms, 400.6 kB; fast + Paeth 3.3 ms, 407.2 kB (+1.7 %); balanced + adaptive 69.5 ms,
/// 318.8 kB; uncompressed 2.9 ms, 3.69 MB.
pub const PNG_COMPRESSION: (image::codecs::png::CompressionType, image::codecs::png::FilterType) =
    (image::codecs::png::CompressionType::Fast, image::codecs::png::FilterType::Paeth);

/// Writes `rgba` (width x height RGBA8) as a PNG with `PNG_COMPRESSION`.
pub fn write_png_rgba8(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<()> {
    let err = |msg: String| Error::Write { path: path.display().to_string(), msg };
    let file = std::fs::File::create(path).map_err(|e| err(e.to_string()))?;
    let w = std::io::BufWriter::new(file);
    encode_png(w, width, height, rgba, PNG_COMPRESSION).map_err(err)
}

/// Encodes `rgba` as a PNG into `w` with the given compression and filter.
pub fn encode_png<W: std::io::Write>(
    w: W,
    width: u32,
    height: u32,
    rgba: &[u8],
    (compression, filter): (image::codecs::png::CompressionType, image::codecs::png::FilterType),
) -> std::result::Result<(), String> {
    use image::ImageEncoder;
    image::codecs::png::PngEncoder::new_with_quality(w, compression, filter)
        .write_image(rgba, width, height, image::ExtendedColorType::Rgba8)
        .map_err(|e| e.to_string())
}

/// Writes the frame's linear RGBA (alpha: 1 where covered, 0 where background) as a
/// 32-bit float EXR.
pub fn write_exr(path: &Path, frame: &Readback) -> Result<()> {
    let img = image::Rgba32FImage::from_raw(frame.width, frame.height, frame.rgba.clone())
        .ok_or_else(|| Error::Write { path: path.display().to_string(), msg: "frame size does not match its pixels".into() })?;
    image::DynamicImage::ImageRgba32F(img)
        .save_with_format(path, image::ImageFormat::OpenExr)
        .map_err(|e| Error::Write { path: path.display().to_string(), msg: e.to_string() })
}

/// Writes linear RGBA f16 bits (`Readback::half`) as a 16-bit half float EXR.
pub fn write_exr_half(path: &Path, width: u32, height: u32, half_bits: &[u16]) -> Result<()> {
    let err = |msg: String| Error::Write { path: path.display().to_string(), msg };
    if half_bits.len() != width as usize * height as usize * 4 {
        return Err(err("frame size does not match its pixels".into()));
    }
    let w = width as usize;
    let h = |i: usize| half::f16::from_bits(half_bits[i]);
    exr::prelude::write_rgba_file(path, w, height as usize, |x, y| {
        let i = 4 * (y * w + x);
        (h(i), h(i + 1), h(i + 2), h(i + 3))
    })
    .map_err(|e| err(e.to_string()))
}

/// Reads an EXR back as linear RGBA f32 (for tests and error measurements).
pub fn read_exr(path: &Path) -> Result<Readback> {
    let img = image::open(path).map_err(|e| Error::Read { path: path.display().to_string(), msg: e.to_string() })?;
    let img = img.to_rgba32f();
    Ok(Readback { width: img.width(), height: img.height(), rgba: img.into_raw(), display: None, half: None })
}

#[cfg(test)]
mod tests {
    /// The host conversion's time on a 512² f16 frame like suzanne's (a disk of varied
    /// colour over 12 % of it, transparent black around).
    #[test]
    #[ignore = "a timing, not a check: cargo test --release --lib conversion_timing -- --ignored --nocapture"]
    fn conversion_timing() {
        let n = 512usize;
        let mut texels = vec![0u8; n * n * 8];
        for y in 0..n {
            for x in 0..n {
                let (dx, dy) = (x as f32 - 256.0, y as f32 - 256.0);
                if dx * dx + dy * dy < 0.12 * (n * n) as f32 / std::f32::consts::PI {
                    let v = [0.2 + x as f32 / 1024.0, 0.3 + y as f32 / 1024.0, 0.1, 1.0].map(|c| half::f16::from_f32(c).to_bits().to_ne_bytes());
                    texels[(y * n + x) * 8..][..8].copy_from_slice(&v.concat());
                }
            }
        }
        let time = |what: &str, frame: &[u8]| {
            let _ = super::display_rgba8_texels(frame, true, n as u32, n as u32, super::ColorMode::Linear, true);
            let mut times: Vec<f64> = (0..100)
                .map(|_| {
                    let t = std::time::Instant::now();
                    std::hint::black_box(super::display_rgba8_texels(frame, true, n as u32, n as u32, super::ColorMode::Linear, true));
                    t.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            times.sort_by(f64::total_cmp);
            eprintln!("512^2 f16, {what}: median {:.3} ms, min {:.3} ms", times[50], times[0]);
        };
        time("12 % covered", &texels);
        time("empty", &vec![0u8; n * n * 8]);
    }

    use super::*;

    /// The step tables give display_channel_u8's value for every f32 in [0, 1] (walked in
    /// order, so each value costs one comparison), and for the values outside it.
    #[test]
    fn display_steps_reproduce_every_f32_in_0_1() {
        for color in [ColorMode::Book, ColorMode::Linear] {
            let steps = display_steps(color);
            assert!(steps[1..].windows(2).all(|w| w[0] <= w[1]), "{color:?}: steps ascend");
            let buckets = step_buckets(&steps).unwrap();
            let mut n = 0usize;
            for bits in 0..=1.0f32.to_bits() {
                let t = f32::from_bits(bits);
                while n < 255 && t >= steps[n + 1] {
                    n += 1;
                }
                let want = display_channel_u8(t, color);
                assert_eq!(n, want as usize, "{color:?}: t = {t:e} ({bits:#x})");
                assert_eq!(quantize_by_buckets(t, &steps, &buckets), want, "{color:?}: buckets at t = {t:e} ({bits:#x})");
            }
            for t in [-0.0, -1e-30, -1.0, -f32::MAX, f32::NEG_INFINITY, 1.0 + f32::EPSILON, 2.0, 65504.0, f32::MAX, f32::INFINITY, f32::NAN] {
                assert_eq!(quantize_by_steps(t, &steps), display_channel_u8(t, color), "{color:?}: t = {t:e}");
                assert_eq!(quantize_by_buckets(t, &steps, &buckets), display_channel_u8(t, color), "{color:?}: buckets at t = {t:e}");
            }
        }
    }

    #[test]
    fn step_buckets_refuse_two_steps_in_a_bucket() {
        // The guard that makes the one-compare lookup exact must be able to fail: squeeze
        // two of the linear steps into one bucket.
        let mut steps = display_steps(ColorMode::Linear);
        steps[200] = f32::from_bits(steps[201].to_bits() - 1);
        assert!(step_buckets(&steps).unwrap_err().contains("holds 2 steps"));
        let mut low = display_steps(ColorMode::Book);
        low[1] = 1e-6;
        assert!(step_buckets(&low).is_err());
    }
}
