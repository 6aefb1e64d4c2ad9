//! What `--integrator path` is asked for, what it measured, and the finished frame with
//! its noise estimate (`resolve`, from the even and odd halves).

use crate::vk::Readback;

/// What `--integrator path` is asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathSettings {
    /// Samples per pixel in all.
    pub spp: u32,
    /// Surface interactions a path may have (1: direct light only).
    pub max_bounces: u32,
    pub seed: u32,
    /// The largest channel a sample may bring (None: unbiased).
    pub clamp: Option<f32>,
    /// Environment next-event estimation (off: BSDF sampling alone, the variance test's
    /// baseline).
    pub env_sampling: bool,
    /// Next-event estimation of emissive triangles (off: BSDF sampling finds them alone).
    pub emitter_sampling: bool,
}

impl Default for PathSettings {
    fn default() -> PathSettings {
        PathSettings {
            spp: DEFAULT_SPP,
            max_bounces: DEFAULT_MAX_BOUNCES,
            seed: 0,
            clamp: None,
            env_sampling: true,
            emitter_sampling: true,
        }
    }
}

/// `--spp` and `--max-bounces` defaults (the issue's).
pub const DEFAULT_SPP: u32 = 256;
pub const DEFAULT_MAX_BOUNCES: u32 = 12;

/// What the path tracer measured and built, for `--stats` and the sidecar.
#[derive(Clone, Debug, Default)]
pub struct PathStats {
    pub bvh: crate::trace::BvhStats,
    pub pack_ms: f64,
    pub upload_ms: f64,
    pub pipeline_ms: f64,
    pub scene_bytes: usize,
    pub env_texels: u64,
    pub samples: u32,
    pub trace_ms: f64,
    /// GPU time of all sample dispatches (timestamps), when the device has them.
    pub gpu_ms: Option<f64>,
    /// GPU time of each pass (one sample per pixel), in order.
    pub pass_gpu_ms: Vec<f64>,
    /// Rays traced (camera, bounce and shadow rays, each query once).
    pub rays: u64,
    /// Stopped by Ctrl-C before the samples asked for.
    pub interrupted: bool,
    pub warnings: Vec<String>,
}

/// A finished path-traced frame.
pub struct PathFrame {
    /// The mean (linear RGB, alpha the camera rays' coverage), as the raster's readback.
    pub image: Readback,
    /// Per pixel, the estimated standard error of the mean per channel (RGBA, alpha 1),
    /// from the two halves.
    pub noise: Vec<f32>,
    /// The frame's noise: the root mean square over pixels and RGB channels of the
    /// estimated error of the mean (half the halves' difference for equal halves).
    pub noise_rmse: f64,
    pub stats: PathStats,
}

/// The frame from the two halves' sums after `samples` samples (even indices in the
/// first half): the mean, and the noise estimate per pixel (RGB, alpha 1) and for the frame.
pub fn resolve(sums: &[f32], w: u32, h: u32, samples: u32) -> (Readback, Vec<f32>, f64) {
    let n_even = samples.div_ceil(2) as f64;
    let n_odd = (samples / 2) as f64;
    let n = samples.max(1) as f64;
    let pixels = (w * h) as usize;
    let mut rgba = Vec::with_capacity(pixels * 4);
    let mut noise = Vec::with_capacity(pixels * 4);
    let mut sq = 0.0f64;
    // Var(mean) = E[(mean_even - mean_odd)^2] n_even n_odd / n^2 for independent halves.
    // One sample has no second half: no estimate (NaN).
    let scale = if n_odd > 0.0 {
        n_even * n_odd / (n * n)
    } else {
        f64::NAN
    };
    for p in 0..pixels {
        let a = &sums[p * 8..p * 8 + 4];
        let b = &sums[p * 8 + 4..p * 8 + 8];
        for c in 0..4 {
            rgba.push(((a[c] as f64 + b[c] as f64) / n) as f32);
        }
        for c in 0..3 {
            let d = a[c] as f64 / n_even
                - if n_odd > 0.0 {
                    b[c] as f64 / n_odd
                } else {
                    0.0
                };
            let var = d * d * scale;
            sq += var;
            noise.push(var.sqrt() as f32);
        }
        noise.push(1.0);
    }
    let rmse = (sq / (pixels as f64 * 3.0)).sqrt();
    (
        Readback {
            width: w,
            height: h,
            rgba,
            display: None,
            half: None,
        },
        noise,
        rmse,
    )
}
