//! The report's environment rows: for the corrected model under an HDR environment,
//! the split sum at several prefilter sizes and sample counts, and the Monte Carlo
//! integration at fewer samples, each against the Monte Carlo reference of the same
//! environment and BRDF (`--ibl reference`), so the precompute's error against its run
//! time is a table too. One sample per pixel everywhere: the geometry's aliasing is the
//! same in the frame and the reference, so the error is the lighting's.

use super::{metrics, Arithmetic, Progress, ReportConfig, Result, Row, Setting};
use crate::brdf::ShadingModel;
use crate::render::bench::{self, Summary};
use crate::output::ColorMode;
use crate::render::{Background, Context, FrameSettings, IblMode, Offscreen};
use crate::scene::Scene;
use crate::vk::ColorFormat;

/// The split-sum settings measured: (prefiltered face size, samples per texel), from
/// cheap to the default (256, 1024) and beyond.
pub const SPLIT_SUM_SETTINGS: [(u32, u32); 5] = [(32, 64), (64, 256), (128, 1024), (256, 1024), (256, 4096)];
/// Samples per pixel of the Monte Carlo rows below the reference.
pub const MC_SETTINGS: [u32; 2] = [16, 64];

/// Steps `rows` reports per scene.
pub fn step_count() -> u64 {
    1 + (SPLIT_SUM_SETTINGS.len() + MC_SETTINGS.len()) as u64
}

fn settings(cfg: &ReportConfig, ibl: IblMode, size: u32, samples: u32, spp: u32) -> FrameSettings {
    let mut s = FrameSettings::new(ShadingModel::Standard, ColorMode::Linear, cfg.width, cfg.height, ColorFormat::Rgba32f);
    s.ibl = ibl;
    // Single scatter in both: the reference integrates the BRDF as it is (no compensation).
    s.multiscatter = false;
    s.background = Background::Transparent;
    s.ibl_params.size = size;
    s.ibl_params.samples = samples;
    s.reference_samples = spp;
    s
}

/// The environment rows of `scene` (its environment replaced by `cfg.env`'s).
pub fn rows(ctx: &Context, name: &str, scene: &Scene, cfg: &ReportConfig, arith: Arithmetic, progress: &mut dyn Progress) -> Result<Vec<Row>> {
    let Some((env, spp)) = &cfg.env else { return Ok(Vec::new()) };
    // Every row pays its own precompute (the report measures it): no cache.
    crate::render::ibl::set_cache_dir(None);
    let mut scene = scene.clone();
    scene.environment = Some(env.clone());
    let color = ColorMode::Linear;
    let mut off = Offscreen::new(ctx, &scene, &settings(cfg, IblMode::Reference, 0, 1024, *spp))?;
    let (reference, ..) = off.draw(&scene)?;
    let reference_rgb = metrics::display_rgb8(&reference, color);
    let reference_display = crate::output::display_rgb_f32(&reference, color);
    progress.step(&format!("{name}/standard: environment reference, {spp} spp"));
    let mut out = Vec::new();
    let row = |setting: Setting, frame: &crate::vk::Readback, gpu_ms: Option<Summary>, precompute_ms: Option<f64>| Row {
        scene: name.to_string(),
        model: ShadingModel::Standard,
        setting,
        gpu_ms,
        downsample_ms: 0.0,
        error: metrics::linear_error(frame, &reference),
        display_rmse: metrics::display_rmse(&crate::output::display_rgb_f32(frame, color), &reference_display),
        flip_mean: metrics::flip_mean(&reference_rgb, &metrics::display_rgb8(frame, color), cfg.width, cfg.height),
        arithmetic_max_rel: arith.max_rel,
        arithmetic_median_rel: arith.median_rel,
        precompute_ms,
    };
    for (size, samples) in SPLIT_SUM_SETTINGS {
        let s = settings(cfg, IblMode::SplitSum, size, samples, 0);
        let result = bench::run(ctx, &scene, &s, cfg.bench)?;
        let frame = result.last_frame.ok_or_else(|| super::Error::Other("no frame measured".into()))?;
        let precompute = result.ibl.as_ref().and_then(|i| i.gpu_ms);
        out.push(row(Setting::EnvSplitSum(size, samples), &frame, Summary::of(&result.gpu_ms), precompute));
        progress.step(&format!("{name}/standard: env split sum {size}² {samples}"));
    }
    for n in MC_SETTINGS {
        let s = settings(cfg, IblMode::Reference, 0, 1024, n);
        let mut off = Offscreen::new(ctx, &scene, &s)?;
        let (frame, gpu, ..) = off.draw(&scene)?;
        let gpu = gpu.map(|g| Summary { median: g, min: g, max: g });
        out.push(row(Setting::EnvReference(n), &frame, gpu, None));
        progress.step(&format!("{name}/standard: env Monte Carlo {n} spp"));
    }
    Ok(out)
}
