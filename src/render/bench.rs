//! The benchmark loop behind `kagami bench`: start-up phases timed once, then warm-up
//! frames, then measured frames. Each frame does what a frame dump pays for: update
//! the uniforms, record the pass between timestamps, copy the colour image to host
//! memory, submit and wait, and convert the pixels to f32. On the compute path the pass
//! is the G-buffer pass and the shading pass together, with a timestamp between them.

use super::{ms, readback_pass, record_frame, Context, FrameInputs, FrameSettings, Offscreen, RenderPath, Result, TargetImages};
use crate::scene::{Light, Scene};
use crate::vk;
use ash::vk as raw;
use glam::Vec3;
use std::time::Instant;

/// Median, minimum and maximum of a series of milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Summary {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Summary {
    /// `None` for an empty series. The median of an even count is the mean of the middle two.
    pub fn of(samples: &[f64]) -> Option<Summary> {
        if samples.is_empty() {
            return None;
        }
        let mut s = samples.to_vec();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let median = if n % 2 == 1 { s[n / 2] } else { (s[n / 2 - 1] + s[n / 2]) * 0.5 };
        Some(Summary { median, min: s[0], max: s[n - 1] })
    }
}

/// Wall time of each start-up phase, in milliseconds.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct Startup {
    pub instance: f64,
    pub device: f64,
    /// Layouts, shader modules and the frame's pipeline.
    pub pipelines: f64,
    /// Meshes and textures, uniform buffers, the offscreen target.
    pub upload: f64,
    /// The first frame (a warm-up frame, or the first measured one with no warm-up):
    /// drivers that compile shader variants at first draw (llvmpipe) pay that here.
    pub first_frame: f64,
}

/// How many frames to run.
#[derive(Clone, Copy, Debug)]
pub struct BenchConfig {
    pub warmup: u32,
    pub frames: u32,
}

/// Per-frame timings of the measured frames.
#[derive(Clone, Debug, Default)]
pub struct BenchResult {
    pub startup: Startup,
    /// Timestamp delta around the frame's passes: the forward pass (clear, draws, end of
    /// rendering), or the G-buffer pass and the compute shading pass.
    pub gpu_ms: Vec<f64>,
    /// The compute path's two parts of `gpu_ms`: the G-buffer pass, then the shading pass
    /// (its barriers included). Empty on the forward path.
    pub gpu_gbuffer_ms: Vec<f64>,
    pub gpu_shade_ms: Vec<f64>,
    /// Timestamp delta of the copy into the host-visible readback buffer.
    pub gpu_copy_ms: Vec<f64>,
    /// Wall time of the whole frame: uniforms, recording, submit, wait, conversion to f32.
    pub frame_ms: Vec<f64>,
    /// Wall time of the host's part of the readback: the pixels converted to f32.
    pub convert_ms: Vec<f64>,
    /// Triangles drawn per frame (every instance counted).
    pub triangles: u64,
    /// Whether the device has timestamps; without them `gpu_ms` stays empty.
    pub timestamps: bool,
    /// When the first frame's pixels were in host memory (the end of start-up).
    pub first_frame_end: Option<Instant>,
    /// The last frame's pixels (what `kagami report` measures the error of).
    pub last_frame: Option<vk::Readback>,
    /// The environment's precompute (or cache load), when the scene has one.
    pub ibl: Option<super::ibl::IblStats>,
}

/// Triangles one frame draws: each instance's mesh, counted per instance.
pub fn drawn_triangles(scene: &Scene) -> u64 {
    scene.instances.iter().filter_map(|i| scene.meshes.get(i.mesh)).map(|m| m.indices.len() as u64 / 3).sum()
}

/// `n` white directional lights from the upper hemisphere (+Y up), on a Fibonacci spiral
/// so that any count spreads evenly and the same `n` always gives the same lights. The
/// total intensity stays 3 whatever `n`, so the frame's exposure does not change.
pub fn hemisphere_lights(n: usize) -> Vec<Light> {
    let golden_angle = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    (0..n)
        .map(|i| {
            // Heights in (0, 1): no light at the horizon, none exactly overhead twice.
            let y = (i as f32 + 0.5) / n as f32;
            let r = (1.0 - y * y).sqrt();
            let phi = i as f32 * golden_angle;
            let towards_light = Vec3::new(r * phi.cos(), y, r * phi.sin());
            Light::directional(-towards_light, Vec3::splat(3.0 / n as f32))
        })
        .collect()
}

/// Timestamp slots of one frame. TS_GBUFFER_END, between the compute path's two passes,
/// exists on that path only (a query that is reset but never written cannot be read).
const TS_BEGIN: u32 = 0;
const TS_PASS_END: u32 = 1;
const TS_COPY_END: u32 = 2;
const TS_GBUFFER_END: u32 = 3;

/// Timestamps a frame on `path` writes.
fn timestamp_count(path: RenderPath) -> u32 {
    match path {
        RenderPath::Forward => 3,
        RenderPath::Compute => 4,
    }
}

/// The stage the pass-end timestamp waits for: the last pass is graphics on the forward
/// path, compute on the other.
fn pass_end_stage(path: RenderPath) -> raw::PipelineStageFlags2 {
    match path {
        RenderPath::Forward => raw::PipelineStageFlags2::ALL_GRAPHICS,
        RenderPath::Compute => raw::PipelineStageFlags2::COMPUTE_SHADER,
    }
}

/// GPU milliseconds of one frame: the passes, the copy, and on the compute path the
/// G-buffer and shading parts of the passes.
struct GpuTimes {
    pass: f64,
    copy: f64,
    split: Option<(f64, f64)>,
}

/// Builds everything `scene` needs, then runs `cfg.warmup` unmeasured and `cfg.frames`
/// measured frames. `instance` and `device` of the start-up come from `ctx`.
pub fn run(ctx: &Context, scene: &Scene, settings: &FrameSettings, cfg: BenchConfig) -> Result<BenchResult> {
    let device = &ctx.device;
    let mut out = BenchResult { triangles: drawn_triangles(scene), timestamps: device.info.timestamps, ..Default::default() };
    out.startup.instance = ctx.instance_ms;
    out.startup.device = ctx.device_ms;

    let off = Offscreen::with_timestamp_slots(ctx, scene, settings, timestamp_count(settings.path))?;
    out.startup.pipelines = off.stats.pipelines_ms;
    out.startup.upload = off.stats.upload_ms;
    out.ibl = off.stats.ibl.clone();
    let Offscreen { renderer, mut submitter, res, mut frame, target, compute, timestamps, key, env, background, .. } = off;

    let mut last_frame = None;
    let mut one_frame = || -> Result<(Option<GpuTimes>, f64, f64)> {
        let start = Instant::now();
        frame.update(scene, settings.width, settings.height)?;
        submitter.run(|rec| {
            if let Some(q) = &timestamps {
                rec.reset_queries(q);
                rec.write_timestamp(q, raw::PipelineStageFlags2::TOP_OF_PIPE, TS_BEGIN);
            }
            let ts = &timestamps;
            let pass_end = pass_end_stage(settings.path);
            let between = move |rec: &mut vk::CommandRecorder| {
                if let Some(q) = ts {
                    rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_GRAPHICS, TS_GBUFFER_END);
                }
            };
            let inp = FrameInputs { renderer: &renderer, compute: compute.as_ref(), key, frame: &frame, scene, res: &res, env: &env, background: background.as_ref() };
            let tgt = &target;
            record_frame(rec, inp, TargetImages::of(tgt), between, |g| {
                g.pass("timestamp", vec![], move |rec| {
                    if let Some(q) = ts {
                        rec.write_timestamp(q, pass_end, TS_PASS_END);
                    }
                    Ok(())
                });
                readback_pass(g, tgt);
                g.pass("timestamp", vec![], move |rec| {
                    if let Some(q) = ts {
                        rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_COMMANDS, TS_COPY_END);
                    }
                    Ok(())
                });
            })
            .map_err(|e| vk::Error::Other(e.to_string()))?;
            Ok(())
        })?;
        let waited = Instant::now();
        let image = target.read()?;
        let end = Instant::now();
        let (wall, convert) = (ms(start, end), ms(waited, end));
        // Keeps the conversion from being optimized away.
        std::hint::black_box(&image.rgba);
        last_frame = Some(image);
        let gpu = match &timestamps {
            Some(q) => {
                let ticks = q.read()?;
                let t = |a: u32, b: u32| q.elapsed_ms(&ticks, a as usize, b as usize);
                let split = (settings.path == RenderPath::Compute).then(|| (t(TS_BEGIN, TS_GBUFFER_END), t(TS_GBUFFER_END, TS_PASS_END)));
                Some(GpuTimes { pass: t(TS_BEGIN, TS_PASS_END), copy: t(TS_PASS_END, TS_COPY_END), split })
            }
            None => None,
        };
        Ok((gpu, wall, convert))
    };

    for i in 0..cfg.warmup + cfg.frames {
        let (gpu, wall, convert) = one_frame()?;
        if i == 0 {
            out.startup.first_frame = wall;
            out.first_frame_end = Some(Instant::now());
        }
        if i < cfg.warmup {
            continue;
        }
        if let Some(g) = gpu {
            out.gpu_ms.push(g.pass);
            out.gpu_copy_ms.push(g.copy);
            if let Some((gbuffer, shade)) = g.split {
                out.gpu_gbuffer_ms.push(gbuffer);
                out.gpu_shade_ms.push(shade);
            }
        }
        out.frame_ms.push(wall);
        out.convert_ms.push(convert);
    }
    out.last_frame = last_frame;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_of_odd_and_even_series() {
        assert_eq!(Summary::of(&[3.0, 1.0, 2.0]), Some(Summary { median: 2.0, min: 1.0, max: 3.0 }));
        assert_eq!(Summary::of(&[4.0, 1.0, 2.0, 3.0]), Some(Summary { median: 2.5, min: 1.0, max: 4.0 }));
        assert_eq!(Summary::of(&[]), None);
    }

    #[test]
    fn hemisphere_lights_are_deterministic_unit_and_from_above() {
        for n in [1, 2, 7, 64] {
            let a = hemisphere_lights(n);
            assert_eq!(a.len(), n);
            let total: f32 = a.iter().map(|l| l.color.x).sum();
            assert!((total - 3.0).abs() < 1e-4, "total intensity {total}");
            for (l, m) in a.iter().zip(hemisphere_lights(n)) {
                assert_eq!(l.direction, m.direction);
                assert!((l.direction.length() - 1.0).abs() < 1e-5);
                assert!(l.direction.y < 0.0, "light {l:?} does not shine downwards");
            }
        }
    }
}
