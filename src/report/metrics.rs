//! Image error measures of `kagami report`: the box filter that turns a supersampled
//! frame into pixels, RMSE and maximum error on the linear frame, and FLIP on the
//! displayed one.

use crate::output::ColorMode;
use crate::vk::Readback;

/// Averages each `k`×`k` block of `frame` into one pixel (all four channels, linear
/// values): the box filter of supersampling. `frame`'s size must be a multiple of `k`.
pub fn downsample(frame: &Readback, k: u32) -> Readback {
    if k <= 1 {
        return frame.clone();
    }
    let (w, h) = (frame.width / k, frame.height / k);
    debug_assert_eq!((w * k, h * k), (frame.width, frame.height), "frame is not a multiple of {k}");
    let mut rgba = vec![0f32; (w * h * 4) as usize];
    let inv = 1.0 / (k * k) as f64;
    for y in 0..h {
        for x in 0..w {
            // f64 sums: 64 values of very different magnitude (HDR highlights) lose
            // nothing, so the reference's own rounding stays below fp32's.
            let mut sum = [0f64; 4];
            for sy in 0..k {
                let row = ((y * k + sy) * frame.width + x * k) as usize * 4;
                for px in frame.rgba[row..row + k as usize * 4].chunks_exact(4) {
                    for c in 0..4 {
                        sum[c] += px[c] as f64;
                    }
                }
            }
            let o = ((y * w + x) * 4) as usize;
            for c in 0..4 {
                rgba[o + c] = (sum[c] * inv) as f32;
            }
        }
    }
    Readback { width: w, height: h, rgba, display: None, half: None }
}

/// Error of a frame against the reference, on linear values.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinearError {
    /// Root mean square over every pixel and the three colour channels.
    pub rmse: f64,
    /// Largest absolute difference of any colour channel of any pixel.
    pub max_abs: f64,
    /// RMSE over the silhouette only: pixels the reference covers partly (alpha strictly
    /// between 0 and 1), where MSAA and supersampling act; NaN if there are none.
    pub silhouette_rmse: f64,
    /// How many pixels the silhouette has.
    pub silhouette_pixels: usize,
}

/// Reference alpha within this of 0 or 1 counts as fully uncovered or covered: the 8×8
/// reference's coverage moves in steps of 1/64, far above it.
const COVERAGE_EPS: f32 = 1e-3;

/// RMSE and maximum absolute error of `test` against `reference`, over R, G and B of every
/// pixel, background included. Alpha (coverage, not radiance) only selects the silhouette.
pub fn linear_error(test: &Readback, reference: &Readback) -> LinearError {
    assert_eq!((test.width, test.height), (reference.width, reference.height), "frames of different sizes");
    let (mut sum, mut max_abs, mut edge_sum, mut edge_n) = (0f64, 0f64, 0f64, 0usize);
    for (t, r) in test.rgba.chunks_exact(4).zip(reference.rgba.chunks_exact(4)) {
        let mut px = 0f64;
        for c in 0..3 {
            let d = t[c] as f64 - r[c] as f64;
            px += d * d;
            max_abs = max_abs.max(d.abs());
        }
        sum += px;
        if r[3] > COVERAGE_EPS && r[3] < 1.0 - COVERAGE_EPS {
            edge_sum += px;
            edge_n += 1;
        }
    }
    let n = (test.rgba.len() / 4 * 3).max(1) as f64;
    let silhouette_rmse = if edge_n == 0 { f64::NAN } else { (edge_sum / (edge_n * 3) as f64).sqrt() };
    LinearError { rmse: (sum / n).sqrt(), max_abs, silhouette_rmse, silhouette_pixels: edge_n }
}

/// Pixels per degree of visual angle FLIP assumes: a 0.7 m wide 4K monitor seen from
/// 0.7 m (Andersson et al. 2020, section 5), the value FLIP's own tools default to.
pub const PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;

/// Packed 8-bit RGB of the image a person sees (`output::display_rgba8`).
pub fn display_rgb8(frame: &Readback, color: ColorMode) -> Vec<u8> {
    crate::output::display_rgba8(frame, color).chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
}

/// RMSE of the displayed image: over R, G and B of every pixel of the frames as a person
/// sees them (`output::display_rgb_f32`: clamped, tonemapped in linear colour), before
/// the 8-bit rounding (whose ±1/510 would put a floor under small errors), in units of
/// full scale (0 to 1). Bounded per pixel, so that a few HDR highlights cannot outweigh
/// the rest of the frame as they do in the linear RMSE (a mirror highlight of 500
/// against a converged 20).
pub fn display_rmse(test: &[f32], reference: &[f32]) -> f64 {
    assert_eq!(test.len(), reference.len(), "images of different sizes");
    let sum: f64 = test.iter().zip(reference).map(|(&t, &r)| (t as f64 - r as f64).powi(2)).sum();
    (sum / test.len().max(1) as f64).sqrt()
}

/// Mean LDR-FLIP of `test` against `reference` (packed 8-bit sRGB-encoded RGB of the
/// same `width`×`height`), through NVIDIA's reference implementation (the `nv-flip` crate):
/// 0 for identical images, at most 1.
pub fn flip_mean(reference: &[u8], test: &[u8], width: u32, height: u32) -> f64 {
    let r = nv_flip::FlipImageRgb8::with_data(width, height, reference);
    let t = nv_flip::FlipImageRgb8::with_data(width, height, test);
    let map = nv_flip::flip(r, t, PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&map).mean() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(width: u32, height: u32, f: impl Fn(u32, u32) -> [f32; 4]) -> Readback {
        let rgba = (0..height).flat_map(|y| (0..width).map(move |x| (x, y))).flat_map(|(x, y)| f(x, y)).collect();
        Readback { width, height, rgba, display: None, half: None }
    }

    #[test]
    fn downsample_averages_blocks() {
        // A 4×2 frame of two 2×2 blocks: values 0..3 and a constant.
        let f = frame(4, 2, |x, y| if x < 2 { [(x + 2 * y) as f32, 0.0, 1.0, 1.0] } else { [5.0, 5.0, 5.0, 0.0] });
        let d = downsample(&f, 2);
        assert_eq!((d.width, d.height), (2, 1));
        assert_eq!(d.rgba, vec![1.5, 0.0, 1.0, 1.0, 5.0, 5.0, 5.0, 0.0]);
        // k = 1 is the identity; a half-covered edge block gives alpha 0.5.
        assert_eq!(downsample(&f, 1).rgba, f.rgba);
        let edge = frame(2, 2, |x, _| [1.0, 1.0, 1.0, if x == 0 { 1.0 } else { 0.0 }]);
        assert_eq!(downsample(&edge, 2).rgba[3], 0.5);
    }

    #[test]
    fn linear_error_of_a_known_difference() {
        let r = frame(2, 1, |x, _| [0.0, 0.0, 0.0, if x == 0 { 0.5 } else { 1.0 }]);
        let t = frame(2, 1, |x, _| if x == 0 { [0.3, 0.0, 0.0, 1.0] } else { [0.0; 4] });
        let e = linear_error(&t, &r);
        assert!((e.rmse - (0.09f64 / 6.0).sqrt()).abs() < 1e-7, "{e:?}");
        assert!((e.max_abs - 0.3).abs() < 1e-7);
        // Only pixel 0 is partly covered.
        assert_eq!(e.silhouette_pixels, 1);
        assert!((e.silhouette_rmse - (0.09f64 / 3.0).sqrt()).abs() < 1e-7);
        assert_eq!(linear_error(&r, &r).rmse, 0.0);
    }

    #[test]
    fn display_rmse_by_hand() {
        // Two pixels; one channel off by 0.2 of full scale: sqrt(0.2² / 6) = 0.0816497.
        let r = [0.1f32, 0.2, 0.3, 0.4, 0.5, 0.6];
        let t = [0.1f32, 0.4, 0.3, 0.4, 0.5, 0.6];
        assert!((display_rmse(&t, &r) - (0.04f64 / 6.0).sqrt()).abs() < 1e-8);
        assert_eq!(display_rmse(&r, &r), 0.0);
    }

    #[test]
    fn flip_of_identical_images_is_zero() {
        let img: Vec<u8> = (0..32 * 32 * 3).map(|i| (i * 7 % 256) as u8).collect();
        assert_eq!(flip_mean(&img, &img, 32, 32), 0.0);
    }

    #[test]
    fn flip_of_black_against_white_is_near_one() {
        // The largest colour difference there is: FLIP maps it close to its maximum, 1.
        let (black, white) = (vec![0u8; 16 * 16 * 3], vec![255u8; 16 * 16 * 3]);
        let m = flip_mean(&black, &white, 16, 16);
        assert!(m > 0.9 && m <= 1.0, "FLIP(black, white) = {m}");
        // A 1/255 step of red on mid grey is near the threshold of visibility: FLIP gives
        // about 0.025 (nv-flip 0.1.2); anything above 0.05 would call it plainly visible.
        let grey = vec![128u8; 16 * 16 * 3];
        let mut step = grey.clone();
        step.iter_mut().step_by(3).for_each(|v| *v = 129);
        let s = flip_mean(&grey, &step, 16, 16);
        assert!(s > 0.0 && s < 0.05, "FLIP of a 1/255 step = {s}");
    }
}
