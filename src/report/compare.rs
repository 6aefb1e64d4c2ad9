//! Image comparison as regression suites do it, on the 8-bit image a person sees: the
//! tolerance presets of `kagami batch` (Filament's renderdiff, the Khronos / model-viewer
//! fidelity metric, FLIP, exact, and `kagami golden`'s same-device and cross-device
//! criteria), and the difference images of its report.

use serde::Deserialize;

/// A tolerance preset with its parameters. In a scenario file: a name
/// (`"tolerance": "fidelity"`) or an object (`{"preset": "fidelity", "threshold_db": -25}`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tolerance {
    /// Every channel of every pixel equal.
    Exact,
    /// Filament's renderdiff: at most `max_fraction` of the pixels have a channel that
    /// differs by more than `max_channel_diff` 1/255 steps.
    Renderdiff { max_channel_diff: u8, max_fraction: f64 },
    /// The Khronos glTF Render Fidelity / model-viewer metric: pixelmatch's YIQ colour
    /// difference over the covered pixels, as `fidelity_db`; fails above `threshold_db`.
    Fidelity { threshold_db: f64 },
    /// Mean LDR-FLIP at most `max_mean`.
    Flip { max_mean: f64 },
    /// `kagami golden`'s same-device criterion: no channel off by more than
    /// `max_channel_diff`, and at most `max_differing_fraction` of the pixels differ at all.
    Golden { max_channel_diff: u8, max_differing_fraction: f64 },
    /// `kagami golden`'s cross-device criterion (constants in cli/golden.rs).
    CrossDevice,
}

/// Filament's renderdiff default: 5/255 ...
pub const RENDERDIFF_CHANNEL: u8 = 5;
/// ... on at most 0.1% of the pixels.
pub const RENDERDIFF_FRACTION: f64 = 0.001;
/// The Khronos render-fidelity pass mark: a scenario fails above -22 dB.
pub const FIDELITY_THRESHOLD_DB: f64 = -22.0;
/// pixelmatch's largest YIQ difference (black against white is 32857; the largest pair of
/// colours reaches 35215), the metric's normalization.
pub const YIQ_MAX_DELTA: f64 = 35215.0;
/// Mean FLIP allowed by the `flip` preset unless set. The field has no common default;
/// 0.01 is about what the cross-device criterion lets through on the goldens (a mean of
/// 1/255 in the worst channel) and far below what a changed light gives (0.1 and up).
pub const FLIP_MAX_MEAN: f64 = 0.01;

/// `kagami golden`'s cross-device criterion (the goldens are rendered on lavapipe;
/// another device's texture filtering and block decoding legitimately differ).
/// Cross-device: a pixel counts as changed when a channel differs by more than this
/// many 1/255 steps (Filament's per-channel tolerance) ...
pub const CROSS_DEVICE_STEP: u8 = 5;
/// ... and at most this fraction of the pixels may change. On an H100 against the
/// lavapipe goldens the worst case had 0.50% (spheres-simple: the book's mirror-like
/// dielectric highlights on the tiles' normal-mapped bevels, where the filtered normal
/// differs); 1% leaves twice that.
pub const CROSS_DEVICE_MAX_FRACTION: f64 = 0.01;
/// ... and the mean of every pixel's largest channel difference may be at most this
/// many 1/255 steps. Worst on the H100: 0.74 (shield-07_01: its BC-compressed textures,
/// decoded by the GPU's own decoder). A changed light, model or material moves the
/// mean by many steps.
pub const CROSS_DEVICE_MAX_MEAN: f64 = 1.0;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ToleranceObject {
    preset: String,
    #[serde(default)]
    max_channel_diff: Option<u8>,
    #[serde(default)]
    max_fraction: Option<f64>,
    #[serde(default)]
    threshold_db: Option<f64>,
    #[serde(default)]
    max_mean: Option<f64>,
}

impl Tolerance {
    /// The preset `name` with its defaults.
    pub fn preset(name: &str) -> Result<Tolerance, String> {
        Ok(match name {
            "exact" => Tolerance::Exact,
            "renderdiff" => Tolerance::Renderdiff { max_channel_diff: RENDERDIFF_CHANNEL, max_fraction: RENDERDIFF_FRACTION },
            "fidelity" => Tolerance::Fidelity { threshold_db: FIDELITY_THRESHOLD_DB },
            "flip" => Tolerance::Flip { max_mean: FLIP_MAX_MEAN },
            "golden" | "same-device" => Tolerance::Golden { max_channel_diff: RENDERDIFF_CHANNEL, max_differing_fraction: RENDERDIFF_FRACTION },
            "cross-device" => Tolerance::CrossDevice,
            _ => return Err(format!("unknown tolerance preset '{name}' (exact, renderdiff, fidelity, flip, golden, cross-device)")),
        })
    }

    /// From a scenario file's value: a preset name, or an object naming the preset and
    /// overriding its parameters.
    pub fn from_json(v: &serde_json::Value) -> Result<Tolerance, String> {
        if let Some(name) = v.as_str() {
            return Tolerance::preset(name);
        }
        let o: ToleranceObject = serde_json::from_value(v.clone()).map_err(|e| format!("tolerance: {e}"))?;
        let mut t = Tolerance::preset(&o.preset)?;
        let unused = |what: &str| Err(format!("tolerance: '{what}' does not apply to the {} preset", o.preset));
        match &mut t {
            Tolerance::Renderdiff { max_channel_diff, max_fraction } => {
                *max_channel_diff = o.max_channel_diff.unwrap_or(*max_channel_diff);
                *max_fraction = o.max_fraction.unwrap_or(*max_fraction);
            }
            Tolerance::Golden { max_channel_diff, max_differing_fraction } => {
                *max_channel_diff = o.max_channel_diff.unwrap_or(*max_channel_diff);
                *max_differing_fraction = o.max_fraction.unwrap_or(*max_differing_fraction);
            }
            _ if o.max_channel_diff.is_some() => return unused("max_channel_diff"),
            _ if o.max_fraction.is_some() => return unused("max_fraction"),
            _ => {}
        }
        match &mut t {
            Tolerance::Fidelity { threshold_db } => *threshold_db = o.threshold_db.unwrap_or(*threshold_db),
            _ if o.threshold_db.is_some() => return unused("threshold_db"),
            _ => {}
        }
        match &mut t {
            Tolerance::Flip { max_mean } => *max_mean = o.max_mean.unwrap_or(*max_mean),
            _ if o.max_mean.is_some() => return unused("max_mean"),
            _ => {}
        }
        Ok(t)
    }

    /// What a reader of the report sees as the rule.
    pub fn describe(&self) -> String {
        match *self {
            Tolerance::Exact => "exact: every channel equal".into(),
            Tolerance::Renderdiff { max_channel_diff, max_fraction } => {
                format!("renderdiff: at most {:.2}% of pixels off by more than {max_channel_diff}/255", max_fraction * 100.0)
            }
            Tolerance::Fidelity { threshold_db } => format!("fidelity: YIQ RMS over covered pixels at most {threshold_db} dB"),
            Tolerance::Flip { max_mean } => format!("flip: mean FLIP at most {max_mean}"),
            Tolerance::Golden { max_channel_diff, max_differing_fraction } => {
                format!("golden: max {max_channel_diff}/255, at most {:.2}% of pixels differ", max_differing_fraction * 100.0)
            }
            Tolerance::CrossDevice => format!(
                "cross-device: at most {:.1}% of pixels off by more than {}/255, mean at most {}/255",
                CROSS_DEVICE_MAX_FRACTION * 100.0,
                CROSS_DEVICE_STEP,
                CROSS_DEVICE_MAX_MEAN
            ),
        }
    }
}

/// Every measure of one frame against its golden (RGBA8, same size; alpha is coverage:
/// 0 where the background shows).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metrics {
    pub pixels: usize,
    /// Largest difference of any colour channel, in 1/255 steps.
    pub max_channel_diff: u8,
    /// Pixels with any colour channel different.
    pub differing_pixels: usize,
    /// Pixels with a colour channel off by more than RENDERDIFF_CHANNEL.
    pub over_renderdiff_pixels: usize,
    /// How many pixels have each largest channel difference (index: 1/255 steps).
    pub diff_histogram: [u32; 256],
    /// Mean over pixels of the largest channel difference, in 1/255 steps.
    pub mean_max_diff: f64,
    /// Pixels covered in either image (the fidelity metric's domain).
    pub covered_pixels: usize,
    /// 10 log10(mean YIQ delta / YIQ_MAX_DELTA) over the covered pixels, in dB: the RMS of
    /// the YIQ distance relative to its maximum, as an amplitude ratio (20 log10). -inf
    /// when they agree, 0 dB at the largest difference.
    pub fidelity_db: f64,
    /// Mean LDR-FLIP of the frame against the golden.
    pub flip_mean: f64,
}

impl Metrics {
    /// Pixels whose largest channel difference exceeds `step`.
    pub fn pixels_over(&self, step: u8) -> usize {
        self.diff_histogram[step as usize + 1..].iter().map(|&n| n as usize).sum()
    }

    pub fn passes(&self, t: &Tolerance) -> bool {
        let n = self.pixels.max(1) as f64;
        match *t {
            Tolerance::Exact => self.max_channel_diff == 0,
            Tolerance::Renderdiff { max_channel_diff, max_fraction } => self.pixels_over(max_channel_diff) as f64 / n <= max_fraction,
            Tolerance::Fidelity { threshold_db } => self.fidelity_db <= threshold_db,
            Tolerance::Flip { max_mean } => self.flip_mean <= max_mean,
            Tolerance::Golden { max_channel_diff, max_differing_fraction } => {
                self.max_channel_diff <= max_channel_diff && self.differing_pixels as f64 / n <= max_differing_fraction
            }
            Tolerance::CrossDevice => {
                self.pixels_over(CROSS_DEVICE_STEP) as f64 / n <= CROSS_DEVICE_MAX_FRACTION && self.mean_max_diff <= CROSS_DEVICE_MAX_MEAN
            }
        }
    }
}

/// pixelmatch's YIQ colour difference of two 8-bit RGB colours (Kotsarenko and Ramos,
/// "Measuring perceived color difference using YIQ NTSC transmission color space"): the
/// weighted squared distance 0.5053 ΔY² + 0.299 ΔI² + 0.1957 ΔQ².
pub fn yiq_delta(a: [u8; 3], b: [u8; 3]) -> f64 {
    let yiq = |c: [u8; 3]| {
        let [r, g, b] = c.map(|v| v as f64);
        [
            r * 0.298_895_31 + g * 0.586_622_47 + b * 0.114_482_23,
            r * 0.595_977_99 - g * 0.274_176_10 - b * 0.321_801_89,
            r * 0.211_470_17 - g * 0.522_617_11 + b * 0.311_146_94,
        ]
    };
    let (p, q) = (yiq(a), yiq(b));
    let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    0.5053 * d[0] * d[0] + 0.299 * d[1] * d[1] + 0.1957 * d[2] * d[2]
}

/// A golden with alpha 255 everywhere (`kagami golden`'s PNGs) carries no coverage; then
/// the frame's coverage alone decides.
fn golden_has_coverage(golden: &[u8]) -> bool {
    golden.chunks_exact(4).any(|p| p[3] == 0)
}

/// Measures `actual` against `golden` (RGBA8 rows of `width`×`height`).
pub fn measure(actual: &[u8], golden: &[u8], width: u32, height: u32) -> Metrics {
    measure_with_flip_map(actual, golden, width, height).0
}

/// `measure`, and the FLIP error map in FLIP's magma colour scale (RGBA8), from one FLIP
/// evaluation.
pub fn measure_with_flip_map(actual: &[u8], golden: &[u8], width: u32, height: u32) -> (Metrics, Vec<u8>) {
    assert_eq!(actual.len(), golden.len(), "images of different sizes");
    let coverage = golden_has_coverage(golden);
    let mut m = Metrics {
        pixels: actual.len() / 4,
        max_channel_diff: 0,
        differing_pixels: 0,
        over_renderdiff_pixels: 0,
        diff_histogram: [0; 256],
        mean_max_diff: 0.0,
        covered_pixels: 0,
        fidelity_db: 0.0,
        flip_mean: 0.0,
    };
    let (mut sum_max, mut sum_yiq) = (0u64, 0f64);
    for (a, g) in actual.chunks_exact(4).zip(golden.chunks_exact(4)) {
        let d = (0..3).map(|c| a[c].abs_diff(g[c])).max().unwrap_or(0);
        m.max_channel_diff = m.max_channel_diff.max(d);
        m.differing_pixels += (d > 0) as usize;
        m.over_renderdiff_pixels += (d > RENDERDIFF_CHANNEL) as usize;
        m.diff_histogram[d as usize] += 1;
        sum_max += d as u64;
        if a[3] > 0 || (coverage && g[3] > 0) {
            m.covered_pixels += 1;
            sum_yiq += yiq_delta([a[0], a[1], a[2]], [g[0], g[1], g[2]]);
        }
    }
    m.mean_max_diff = sum_max as f64 / m.pixels.max(1) as f64;
    m.fidelity_db = if m.covered_pixels == 0 { f64::NEG_INFINITY } else { 10.0 * (sum_yiq / m.covered_pixels as f64 / YIQ_MAX_DELTA).log10() };
    let lut = nv_flip::magma_lut();
    if m.differing_pixels == 0 {
        // Equal colours (what a passing regression suite sees for most frames): FLIP's
        // colour and feature differences are both zero, so its mean is 0 and its map
        // the colour scale's first entry, without running it.
        m.flip_mean = 0.0;
        let zero = nv_flip::FlipImageFloat::with_data(1, 1, &[0.0]).apply_color_lut(&lut).to_vec();
        let c = [zero[0], zero[1], zero[2], 255];
        return (m, std::iter::repeat_n(c, m.pixels).flatten().collect());
    }
    let rgb = |img: &[u8]| -> Vec<u8> { img.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect() };
    let r = nv_flip::FlipImageRgb8::with_data(width, height, &rgb(golden));
    let t = nv_flip::FlipImageRgb8::with_data(width, height, &rgb(actual));
    let flip = nv_flip::flip(r, t, super::metrics::PIXELS_PER_DEGREE);
    m.flip_mean = nv_flip::FlipPool::from_image(&flip).mean() as f64;
    let map = flip.apply_color_lut(&lut).to_vec().chunks_exact(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect();
    (m, map)
}

/// Heat map of the largest channel difference per pixel: black where equal, then red,
/// yellow and white; full scale at HEAT_FULL_SCALE steps, so that 1/255 is visible.
pub fn heat_map(actual: &[u8], golden: &[u8]) -> Vec<u8> {
    actual
        .chunks_exact(4)
        .zip(golden.chunks_exact(4))
        .flat_map(|(a, g)| {
            let d = (0..3).map(|c| a[c].abs_diff(g[c])).max().unwrap_or(0) as f32;
            let t = if d == 0.0 { 0.0 } else { (d / HEAT_FULL_SCALE).clamp(0.0, 1.0) * 0.9 + 0.1 };
            let ramp = |lo: f32| ((t - lo) * 3.0).clamp(0.0, 1.0);
            [ramp(0.0), ramp(1.0 / 3.0), ramp(2.0 / 3.0)].map(|v| (v * 255.0).round() as u8).into_iter().chain([255])
        })
        .collect()
}

/// The heat map's full scale: 32/255, where a change is plainly visible.
pub const HEAT_FULL_SCALE: f32 = 32.0;

#[cfg(test)]
mod tests {
    use super::*;

    fn image(px: &[[u8; 4]]) -> Vec<u8> {
        px.iter().flatten().copied().collect()
    }

    #[test]
    fn yiq_delta_of_black_and_white_is_the_luma_weight_times_255_squared() {
        // Y of white = 255 (the Y weights sum to 1), I = Q = 0 (their weights sum to 0).
        let d = yiq_delta([0, 0, 0], [255, 255, 255]);
        assert!((d - 0.5053 * 255.0 * 255.0).abs() < 1e-3, "{d}");
        assert_eq!(yiq_delta([7, 8, 9], [7, 8, 9]), 0.0);
    }

    #[test]
    fn fidelity_db_by_hand() {
        // One covered pixel of four, red off by 10: ΔY = 2.9889531, ΔI = 5.9597799,
        // ΔQ = 2.1147017; delta = 0.5053·8.93384 + 0.299·35.51898 + 0.1957·4.47196
        // = 16.00962; over the 1 covered pixel: 10 log10(16.00962 / 35215) = -33.4236 dB.
        let golden = image(&[[100, 50, 0, 255], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]);
        let actual = image(&[[110, 50, 0, 255], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]);
        let m = measure(&actual, &golden, 2, 2);
        assert_eq!(m.covered_pixels, 1);
        assert!((m.fidelity_db - -33.4236).abs() < 1e-3, "{}", m.fidelity_db);
        // Two covered pixels, one of them equal: half the mean, 3.0103 dB lower.
        let golden = image(&[[100, 50, 0, 255], [9, 9, 9, 255], [0, 0, 0, 0], [0, 0, 0, 0]]);
        let actual = image(&[[110, 50, 0, 255], [9, 9, 9, 255], [0, 0, 0, 0], [0, 0, 0, 0]]);
        let m = measure(&actual, &golden, 2, 2);
        assert!((m.fidelity_db - -36.4339).abs() < 1e-3, "{}", m.fidelity_db);
        assert!(m.passes(&Tolerance::preset("fidelity").unwrap()));
        // Black against white over every pixel: 10 log10(32857.08 / 35215) = -0.3010 dB.
        let m = measure(&image(&[[0, 0, 0, 255]; 4]), &image(&[[255, 255, 255, 255]; 4]), 2, 2);
        assert!((m.fidelity_db - -0.30100).abs() < 1e-3, "{}", m.fidelity_db);
        assert!(!m.passes(&Tolerance::preset("fidelity").unwrap()));
        assert_eq!(measure(&golden, &golden, 2, 2).fidelity_db, f64::NEG_INFINITY);
    }

    #[test]
    fn renderdiff_golden_and_exact_by_hand() {
        // 2000 pixels; k of them off by 6/255 (over renderdiff's 5), one off by 3/255.
        let frame = |k: usize| {
            let mut px = vec![[40u8, 40, 40, 255]; 2000];
            px[1999] = [43, 40, 40, 255];
            for p in px.iter_mut().take(k) {
                *p = [46, 40, 40, 255];
            }
            image(&px)
        };
        let golden = image(&vec![[40u8, 40, 40, 255]; 2000]);
        let renderdiff = Tolerance::preset("renderdiff").unwrap();
        // 2 of 2000 = 0.1%: allowed; 3 = 0.15%: not.
        let m = measure(&frame(2), &golden, 50, 40);
        assert_eq!((m.over_renderdiff_pixels, m.differing_pixels, m.max_channel_diff), (2, 3, 6));
        assert!(m.passes(&renderdiff));
        assert!(!measure(&frame(3), &golden, 50, 40).passes(&renderdiff));
        // With the step at 2/255 the 3/255 pixel counts too: 3 of 2000.
        assert_eq!(m.pixels_over(2), 3);
        assert!(!m.passes(&Tolerance::Renderdiff { max_channel_diff: 2, max_fraction: 0.001 }));
        // golden: max 5/255 breaks at 6 whatever the count; within 5 passes if <= 0.1% differ.
        assert!(!m.passes(&Tolerance::preset("golden").unwrap()));
        let m0 = measure(&frame(0), &golden, 50, 40);
        assert!(m0.passes(&Tolerance::preset("golden").unwrap()));
        assert!(!m0.passes(&Tolerance::Exact));
        assert!(measure(&golden, &golden, 50, 40).passes(&Tolerance::Exact));
        // cross-device: the mean of the per-pixel maximum, by hand: (2·6 + 3) / 2000.
        assert!((m.mean_max_diff - 15.0 / 2000.0).abs() < 1e-12);
        assert!(m.passes(&Tolerance::CrossDevice));
    }

    #[test]
    fn tolerance_objects_override_and_reject_what_does_not_apply() {
        let t = Tolerance::from_json(&serde_json::json!({"preset": "fidelity", "threshold_db": -30})).unwrap();
        assert_eq!(t, Tolerance::Fidelity { threshold_db: -30.0 });
        let e = Tolerance::from_json(&serde_json::json!({"preset": "exact", "max_mean": 0.1})).unwrap_err();
        assert!(e.contains("max_mean"), "{e}");
        let e = Tolerance::from_json(&serde_json::json!({"preset": "fidelity", "treshold": 1})).unwrap_err();
        assert!(e.contains("treshold"), "{e}");
        assert!(Tolerance::from_json(&serde_json::json!("psnr")).unwrap_err().contains("psnr"));
    }

    /// Equal frames skip FLIP: the shortcut's mean and map are what FLIP itself gives.
    #[test]
    fn equal_frames_get_flips_own_zero() {
        let (w, h) = (16u32, 8u32);
        let img: Vec<u8> = (0..w * h).flat_map(|i| [(i * 7) as u8, (i * 13) as u8, (i * 29) as u8, 255]).collect();
        let (m, map) = measure_with_flip_map(&img, &img, w, h);
        let rgb: Vec<u8> = img.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
        let flip = nv_flip::flip(nv_flip::FlipImageRgb8::with_data(w, h, &rgb), nv_flip::FlipImageRgb8::with_data(w, h, &rgb), super::super::metrics::PIXELS_PER_DEGREE);
        assert_eq!(m.flip_mean, nv_flip::FlipPool::from_image(&flip).mean() as f64);
        let full: Vec<u8> = flip.apply_color_lut(&nv_flip::magma_lut()).to_vec().chunks_exact(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect();
        assert_eq!(map, full);
    }

    #[test]
    fn heat_map_is_black_where_equal_and_bright_where_not() {
        let a = image(&[[10, 10, 10, 255], [10, 10, 10, 255]]);
        let g = image(&[[10, 10, 10, 255], [10, 10, 250, 255]]);
        let h = heat_map(&a, &g);
        assert_eq!(&h[..4], &[0, 0, 0, 255]);
        assert_eq!(&h[4..], &[255, 255, 255, 255]);
    }
}
