//! `kagami report`: for every shading model and quality setting, the GPU time per frame
//! against the error of the frame (against an 8×8 supersampled fp32 reference) and of the
//! shading arithmetic (against the f64 mirror, through the probe).

pub mod env;
pub mod compare;
pub mod metrics;
mod plot;
pub mod write;

pub use plot::plot;
pub use write::{write_csv, write_markdown};

use crate::brdf::ShadingModel;
use crate::render::bench::{self, BenchConfig, Summary};
use crate::output::ColorMode;
use crate::render::{Context, FrameSettings, Offscreen, Precision, RenderPath};
use crate::scene::Scene;
use crate::vk::{ColorFormat, Readback};
use std::time::Instant;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Render(#[from] crate::render::Error),
    #[error("{path}: {msg}")]
    Write { path: String, msg: String },
    #[error("{0}")]
    Plot(String),
    #[error("{0}")]
    Other(String),
}

pub type Result<V, E = Error> = std::result::Result<V, E>;

/// Supersampling factor of the reference: 8×8 samples per pixel, box-filtered.
pub const REFERENCE_SUPERSAMPLING: u32 = 8;

/// A quality setting the renderer offers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Setting {
    /// MSAA with this many samples per pixel (1: off), resolved by averaging.
    Msaa(u32),
    /// k×k supersampling: rendered at k·W × k·H, box-filtered on the CPU.
    Supersample(u32),
    /// One sample per pixel with the fp16 shading variant (`--precision f16`).
    Fp16,
    /// One sample per pixel through the compute-shaded path (G-buffer pass, then the light
    /// loop in a compute pass): msaa1's frame, at that path's cost.
    Compute,
    /// Environment light by the split sum, prefiltered at (face size, samples per texel),
    /// against the Monte Carlo reference of the same environment (report/env.rs).
    EnvSplitSum(u32, u32),
    /// Environment light by Monte Carlo integration with this many samples per pixel,
    /// against the reference (its noise floor).
    EnvReference(u32),
}

impl Setting {
    /// Every setting `kagami report` measures.
    pub const ALL: [Setting; 9] = [
        Setting::Msaa(1),
        Setting::Fp16,
        Setting::Compute,
        Setting::Msaa(2),
        Setting::Msaa(4),
        Setting::Msaa(8),
        Setting::Supersample(2),
        Setting::Supersample(3),
        Setting::Supersample(4),
    ];

    pub fn name(self) -> String {
        match self {
            Setting::Msaa(n) => format!("msaa{n}"),
            Setting::Supersample(k) => format!("ssaa{k}x{k}"),
            Setting::Fp16 => "fp16".into(),
            Setting::Compute => "compute".to_string(),
            Setting::EnvSplitSum(size, n) => format!("env split-sum {size}² {n}spt"),
            Setting::EnvReference(n) => format!("env MC {n}spp"),
        }
    }

    pub fn precision(self) -> Precision {
        match self {
            Setting::Fp16 => Precision::F16,
            _ => Precision::F32,
        }
    }

    /// Samples per pixel: what each setting pays for.
    pub fn samples_per_pixel(self) -> u32 {
        match self {
            Setting::Msaa(n) => n,
            Setting::Supersample(k) => k * k,
            Setting::Fp16 | Setting::Compute | Setting::EnvSplitSum(..) => 1,
            Setting::EnvReference(n) => n,
        }
    }

    /// Whether the row measures environment light (against the Monte Carlo reference).
    pub fn is_env(self) -> bool {
        matches!(self, Setting::EnvSplitSum(..) | Setting::EnvReference(_))
    }
}

/// What to measure.
#[derive(Clone, Debug)]
pub struct ReportConfig {
    pub width: u32,
    pub height: u32,
    pub bench: BenchConfig,
    /// Colour target of the measured settings (the reference is always RGBA32F).
    pub target: ColorFormat,
    /// Also write every frame, the reference and an error map here (`--images`).
    pub images: Option<std::path::PathBuf>,
    /// Environment rows: the environment, and the reference's samples per pixel.
    pub env: Option<(crate::scene::env::SceneEnvironment, u32)>,
    /// `--reference path=SPP`: every setting is scored against the path tracer's frame
    /// of this many samples per pixel (shadows, bounces and all) instead of the 8×8
    /// supersampled raster frame.
    pub path_reference: Option<u32>,
}

/// One row of the report: a (scene, model, setting).
#[derive(Clone, Debug)]
pub struct Row {
    pub scene: String,
    pub model: ShadingModel,
    pub setting: Setting,
    /// GPU time of the forward pass (timestamps, MSAA resolve included); `None` on a
    /// device without timestamps.
    pub gpu_ms: Option<Summary>,
    /// CPU time of supersampling's box filter (0 for MSAA), not part of `gpu_ms`.
    pub downsample_ms: f64,
    pub error: metrics::LinearError,
    /// RMSE of the displayed frame against the displayed reference (0 to 1, before 8-bit
    /// rounding): the error the report leads with and plots.
    pub display_rmse: f64,
    /// Mean FLIP of the displayed (8-bit) frame against the displayed reference.
    pub flip_mean: f64,
    /// Largest and median relative error of the model's shade_light outputs against the
    /// f64 mirror, at the setting's precision.
    pub arithmetic_max_rel: f64,
    pub arithmetic_median_rel: f64,
    /// Environment rows: the GPU time of the environment's precompute (timestamps).
    pub precompute_ms: Option<f64>,
}

/// Progress of a report: called once per finished step with what comes next.
pub trait Progress {
    fn step(&mut self, done: &str);
    fn note(&mut self, note: &str);
}

/// Steps `run` reports for `scenes` scenes: the probe, then per scene and model the
/// reference and each setting.
pub fn step_count(scenes: usize, env: bool) -> u64 {
    1 + (scenes * ShadingModel::ALL.len() * (1 + Setting::ALL.len())) as u64 + if env { scenes as u64 * env::step_count() } else { 0 }
}

/// The colour handling `kagami render` defaults to for `model` without a preset.
pub fn default_color(model: ShadingModel) -> ColorMode {
    crate::output::default_color(false, model)
}

/// The probe's errors of one model's shade_light: (max, median) relative error over its
/// three outputs (the largest of each).
#[derive(Clone, Copy, Debug, Default)]
pub struct Arithmetic {
    pub max_rel: f64,
    pub median_rel: f64,
}

/// Per model, the relative error of the GPU's shade_light against the f64 mirror at
/// `precision`.
pub fn arithmetic_errors(ctx: &Context, precision: Precision) -> Result<Vec<(ShadingModel, Arithmetic)>> {
    let inputs = crate::probe::grid();
    let gpu = crate::probe::run_gpu(ctx, &inputs, precision)?;
    let stats = crate::probe::compare(&inputs, &gpu);
    Ok(ShadingModel::ALL
        .iter()
        .map(|&m| {
            let prefix = format!("shade_light({})", m.name());
            let of = |f: fn(&crate::probe::ErrorStats) -> f64| stats.iter().filter(|s| s.name.starts_with(&prefix)).map(f).fold(0.0, f64::max);
            (m, Arithmetic { max_rel: of(|s| s.max_rel), median_rel: of(|s| s.median_rel) })
        })
        .collect())
}

/// Measures every model and setting on each of `scenes` (name, scene).
pub fn run(ctx: &Context, scenes: &[(String, Scene)], cfg: &ReportConfig, progress: &mut dyn Progress) -> Result<Vec<Row>> {
    let arithmetic = arithmetic_errors(ctx, Precision::F32)?;
    let fp16 = ctx.device.info.shader_float16;
    let arithmetic16 = if fp16 { arithmetic_errors(ctx, Precision::F16)? } else { Vec::new() };
    progress.step("probe: GPU shading against the f64 mirror");
    let supported = ctx.device.info.sample_counts();
    if !fp16 {
        progress.note(&format!("fp16: device '{}' lacks shaderFloat16; not measured", ctx.device.info.name));
    }
    let mut rows = Vec::new();
    for (name, scene) in scenes {
        for (i, &(model, arith32)) in arithmetic.iter().enumerate() {
            let color = default_color(model);
            let reference = match cfg.path_reference {
                Some(spp) => path_reference(ctx, scene, model, color, cfg, spp, name, progress)?,
                None => reference(ctx, scene, model, color, cfg)?,
            };
            let reference_rgb = metrics::display_rgb8(&reference, color);
            let reference_display = crate::output::display_rgb_f32(&reference, color);
            progress.step(&format!("{name}/{}: {} reference", model.name(), if cfg.path_reference.is_some() { "path-traced" } else { "8x8 fp32" }));
            for setting in Setting::ALL {
                if setting == Setting::Fp16 && !fp16 {
                    progress.step(&format!("{name}/{}/fp16: skipped", model.name()));
                    continue;
                }
                let arith = if setting == Setting::Fp16 { arithmetic16[i].1 } else { arith32 };
                if let Setting::Msaa(n) = setting {
                    if !supported.contains(&n) {
                        progress.note(&format!("{}: device supports {supported:?} samples; skipped", setting.name()));
                        progress.step(&format!("{name}/{}/{}: skipped", model.name(), setting.name()));
                        continue;
                    }
                }
                let (frame, gpu_ms, downsample_ms) = measure(ctx, scene, model, color, setting, cfg)?;
                let rgb = metrics::display_rgb8(&frame, color);
                if let Some(dir) = &cfg.images {
                    let stem = dir.join(format!("{}_{}_{}", image_stem(name), model.name(), setting.name()));
                    write_images(&stem, &frame, &reference, color)?;
                }
                rows.push(Row {
                    scene: name.clone(),
                    model,
                    setting,
                    gpu_ms,
                    downsample_ms,
                    error: metrics::linear_error(&frame, &reference),
                    display_rmse: metrics::display_rmse(&crate::output::display_rgb_f32(&frame, color), &reference_display),
                    flip_mean: metrics::flip_mean(&reference_rgb, &rgb, cfg.width, cfg.height),
                    arithmetic_max_rel: arith.max_rel,
                    arithmetic_median_rel: arith.median_rel,
                    precompute_ms: None,
                });
                progress.step(&format!("{name}/{}/{}", model.name(), setting.name()));
            }
            if model == ShadingModel::Standard {
                rows.extend(env::rows(ctx, name, scene, cfg, arith32, progress)?);
            }
        }
    }
    Ok(rows)
}

fn settings(model: ShadingModel, color: ColorMode, width: u32, height: u32, target: ColorFormat, samples: u32, path: RenderPath, precision: Precision) -> FrameSettings {
    FrameSettings { samples, path, precision, ..FrameSettings::new(model, color, width, height, target) }
}

/// The 8×8 supersampled fp32 frame of `scene` with `model`, box-filtered to the report's size.
fn reference(ctx: &Context, scene: &Scene, model: ShadingModel, color: ColorMode, cfg: &ReportConfig) -> Result<Readback> {
    let k = REFERENCE_SUPERSAMPLING;
    let s = settings(model, color, cfg.width * k, cfg.height * k, ColorFormat::Rgba32f, 1, RenderPath::Forward, Precision::F32);
    let mut off = Offscreen::new(ctx, scene, &s)?;
    let (frame, ..) = off.draw(scene)?;
    Ok(metrics::downsample(&frame, k))
}

/// The path tracer's frame of `scene` with `model` (`--reference path`), its noise floor
/// noted for report.md: the error no raster setting can be measured below.
#[allow(clippy::too_many_arguments)]
fn path_reference(ctx: &Context, scene: &Scene, model: ShadingModel, color: ColorMode, cfg: &ReportConfig, spp: u32, name: &str, progress: &mut dyn Progress) -> Result<Readback> {
    let s = settings(model, color, cfg.width, cfg.height, ColorFormat::Rgba32f, 1, RenderPath::Forward, Precision::F32);
    let path = crate::render::path::PathSettings { spp, ..Default::default() };
    let frame = crate::render::path::render_path(&ctx.device, scene, &s, &path, &mut |_, _, _| {})?;
    progress.note(&format!(
        "{name}/{}: the reference is path-traced, {} spp, {} bounces at most, in {:.1} s; its own noise (RMSE of the mean, linear) is {:.2e}, the floor under every row's linear RMSE",
        model.name(),
        frame.stats.samples,
        path.max_bounces,
        frame.stats.trace_ms / 1e3,
        frame.noise_rmse
    ));
    Ok(frame.image)
}

/// Times `setting` (warm-up, then measured frames) and returns its last frame at the
/// report's size, the GPU time and the CPU time of the downsample.
fn measure(ctx: &Context, scene: &Scene, model: ShadingModel, color: ColorMode, setting: Setting, cfg: &ReportConfig) -> Result<(Readback, Option<Summary>, f64)> {
    let (k, samples, path) = match setting {
        Setting::Msaa(n) => (1, n, RenderPath::Forward),
        Setting::Supersample(k) => (k, 1, RenderPath::Forward),
        Setting::Fp16 => (1, 1, RenderPath::Forward),
        Setting::Compute => (1, 1, RenderPath::Compute),
        Setting::EnvSplitSum(..) | Setting::EnvReference(_) => return Err(Error::Other("environment rows are measured by report::env".into())),
    };
    let s = settings(model, color, cfg.width * k, cfg.height * k, cfg.target, samples, path, setting.precision());
    let result = bench::run(ctx, scene, &s, cfg.bench)?;
    let frame = result.last_frame.ok_or_else(|| Error::Other("the benchmark measured no frame (--frames 0?)".into()))?;
    let t0 = Instant::now();
    let frame = metrics::downsample(&frame, k);
    let downsample_ms = if k > 1 { crate::render::ms(t0, Instant::now()) } else { 0.0 };
    Ok((frame, Summary::of(&result.gpu_ms), downsample_ms))
}

/// Writes `frame` as `STEM.png` (displayed) and `STEM_error.png`: the largest linear colour
/// difference against `reference` per pixel, ERROR_MAP_FULL_SCALE and above white.
/// A scene's name as a file name in OUT/images: a model file's stem (not its path: a
/// path would put the images beside the model), every character but letters, digits,
/// '-' and '_' made '_'.
fn image_stem(scene: &str) -> String {
    let base = std::path::Path::new(scene).file_stem().map_or(scene.to_string(), |s| s.to_string_lossy().into_owned());
    base.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}

fn write_images(stem: &std::path::Path, frame: &Readback, reference: &Readback, color: ColorMode) -> Result<()> {
    const ERROR_MAP_FULL_SCALE: f32 = 0.05;
    let out = |e: crate::output::Error| Error::Write { path: stem.display().to_string(), msg: e.to_string() };
    crate::output::write_png(&std::path::PathBuf::from(format!("{}.png", stem.display())), frame, color).map_err(out)?;
    let rgba: Vec<f32> = frame
        .rgba
        .chunks_exact(4)
        .zip(reference.rgba.chunks_exact(4))
        .flat_map(|(t, r)| {
            let e = (0..3).map(|c| (t[c] - r[c]).abs()).fold(0.0, f32::max) / ERROR_MAP_FULL_SCALE;
            [e, e, e, 1.0]
        })
        .collect();
    let map = Readback { width: frame.width, height: frame.height, rgba, display: None, half: None };
    let path = std::path::PathBuf::from(format!("{}_error.png", stem.display()));
    crate::output::write_png(&path, &map, ColorMode::Book).map_err(out)
}

#[cfg(test)]
mod image_name_tests {
    #[test]
    fn a_model_path_becomes_a_file_name_in_the_images_folder() {
        assert_eq!(super::image_stem("/models/Rigged Figure/glTF/RiggedFigure.glb"), "RiggedFigure");
        assert_eq!(super::image_stem("spheres"), "spheres");
        assert_eq!(super::image_stem("a.b.gltf"), "a_b");
    }
}
