//! The benchmark loop behind `kagami bench`: start-up phases timed once, then warm-up
//! frames, then measured frames. Each frame does what a frame dump pays for: record the
//! passes between timestamps, the display pass writing the output (RGBA8, or linear f32)
//! into host-visible memory, submit; then wait, read the output and (PNG) encode it. With
//! a ring of N frames in flight the GPU draws frame i+1.. while the host reads and encodes
//! frame i (one submitter, timestamp pool and output slot per frame in flight; the image
//! barriers between frames come from the recorded accesses, in submission order). On the
//! compute path the pass is the G-buffer pass and the shading pass together, with a
//! timestamp between them.

use super::display::{Alpha, DisplayPass, Outputs};
use super::{graph, ms, record_frame, Context, FrameInputs, FrameSettings, Offscreen, RenderPath, Result, TargetImages};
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

/// What each measured frame reads back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchOutput {
    /// The linear frame as f32 (what `kagami report` measures), from the display pass.
    Linear,
    /// The PNG's RGBA8 from the display pass.
    Rgba8,
    /// The RGBA8, then encoded as a PNG in memory (what a frame dump pays, minus the disk).
    Png,
}

impl BenchOutput {
    pub fn name(self) -> &'static str {
        match self {
            BenchOutput::Linear => "linear",
            BenchOutput::Rgba8 => "rgba8",
            BenchOutput::Png => "png",
        }
    }
}

/// How many frames to run, and how.
#[derive(Clone, Copy, Debug)]
pub struct BenchConfig {
    pub warmup: u32,
    pub frames: u32,
    /// Frames in flight: with 2 or more the GPU draws frame N+1 while the host reads (and
    /// encodes) frame N; 1 submits, waits and reads each frame in turn.
    pub ring: usize,
    pub output: BenchOutput,
    /// BenchOutput::Png: write each frame's PNG into this folder too (frame-N.png, the
    /// write counted in the encode time).
    pub write_dir: Option<&'static std::path::Path>,
    /// Where the RGBA8 is made (render/display.rs).
    pub convert: super::display::Convert,
}

impl BenchConfig {
    /// One frame at a time, read back linear (what `kagami report` measures).
    pub fn linear(warmup: u32, frames: u32) -> BenchConfig {
        BenchConfig { warmup, frames, ring: 1, output: BenchOutput::Linear, write_dir: None, convert: super::display::Convert::Auto }
    }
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
    /// Timestamp delta of the display pass, which writes the output into host-visible memory.
    pub gpu_copy_ms: Vec<f64>,
    /// The shadow pass's part of `gpu_ms` (empty without shadow maps).
    pub gpu_shadow_ms: Vec<f64>,
    /// The occlusion passes' part of `gpu_ms` (empty without `--ao`).
    pub gpu_ao_ms: Vec<f64>,
    /// The skinning pass's part of gpu_ms (empty when nothing is posed: `--skinning gpu`).
    pub gpu_skin_ms: Vec<f64>,
    /// Every pass of the frame by name, in recording order, with its GPU time per
    /// measured frame (from a timestamp after each pass: its barriers and commands;
    /// passes of one name summed). Empty on a device without timestamps.
    pub passes: Vec<(&'static str, Vec<f64>)>,
    /// The shadow maps (ShadowMaps::describe).
    pub shadows: Option<String>,
    /// Wall time per frame in the steady state: from one frame's output being in host
    /// memory (and encoded) to the next's. With a ring of 1 this is the whole frame
    /// (uniforms, recording, submit, wait, read, encode).
    pub frame_ms: Vec<f64>,
    /// The host waiting for the frame's fence.
    pub wait_ms: Vec<f64>,
    /// The host copying the frame's output out of mapped memory (and making the RGBA8
    /// from it, when `rgba8_on_host`).
    pub convert_ms: Vec<f64>,
    /// PNG encoding (BenchOutput::Png).
    pub encode_ms: Vec<f64>,
    /// The last PNG's size in bytes (BenchOutput::Png).
    pub png_bytes: Option<usize>,
    /// Triangles drawn per frame (every instance counted).
    pub triangles: u64,
    /// Whether the device has timestamps; without them `gpu_ms` stays empty.
    pub timestamps: bool,
    /// When the first frame's pixels were in host memory (the end of start-up).
    pub first_frame_end: Option<Instant>,
    /// The last frame's pixels (what `kagami report` measures the error of); linear f32
    /// for BenchOutput::Linear, else its RGBA8 in `display`.
    pub last_frame: Option<vk::Readback>,
    /// The environment's precompute (or cache load), when the scene has one.
    pub ibl: Option<super::ibl::IblStats>,
    /// The RGBA8 was made on the host from the copied frame (display::Convert), its time
    /// in `convert_ms`.
    pub rgba8_on_host: bool,
    /// Of the last frame, when its point and spot lights were clustered: the busiest
    /// cluster's light count, the clusters over CLUSTER_MAX_LIGHTS, the pairs listed.
    pub clusters: Option<(u32, u32, u64)>,
}

/// Triangles one frame draws: each instance's mesh, counted per instance.
pub fn drawn_triangles(scene: &Scene) -> u64 {
    scene.instances.iter().filter_map(|i| scene.meshes.get(i.mesh)).map(|m| m.indices.len() as u64 / 3).sum()
}

/// The shortest and longest range of `random_point_lights`, as fractions of the scene
/// bounds' diagonal: lights that each touch a small part of the scene (what clustering
/// is for), the longest still reaching across a few of the default scene's spheres.
pub const POINT_LIGHT_RANGE_MIN: f32 = 0.02;
pub const POINT_LIGHT_RANGE_MAX: f32 = 0.15;
/// Illuminance (lux) a light gives at half its range, before dividing by how many lights
/// overlap a point on average: the frame's exposure stays about that of the default
/// lights (total 3) whatever `n`.
pub const POINT_LIGHT_ILLUMINANCE: f32 = 3.0;

/// `n` point lights with positions uniform in the box `bounds` (lo, hi) and ranges
/// uniform in [POINT_LIGHT_RANGE_MIN, POINT_LIGHT_RANGE_MAX] × the box's diagonal,
/// coloured from the stream too; the same `n` and `seed` give the same lights.
pub fn random_point_lights(n: usize, seed: u64, bounds: (Vec3, Vec3)) -> Vec<Light> {
    use crate::scene::LightKind;
    let (lo, hi) = bounds;
    let size = hi - lo;
    let diagonal = size.length().max(f32::MIN_POSITIVE);
    let mut rng = crate::rng::XorShift64Star::new(seed);
    let mut u = || rng.next_f64() as f32;
    // Mean overlap: n times a mean sphere's share of the box (at least one light).
    let mean_r = 0.5 * (POINT_LIGHT_RANGE_MIN + POINT_LIGHT_RANGE_MAX) * diagonal;
    let volume = size.x.max(mean_r) * size.y.max(mean_r) * size.z.max(mean_r);
    let overlap = (n as f32 * 4.0 / 3.0 * std::f32::consts::PI * mean_r.powi(3) / volume).max(1.0);
    (0..n)
        .map(|_| {
            let position = lo + size * Vec3::new(u(), u(), u());
            let range = diagonal * (POINT_LIGHT_RANGE_MIN + (POINT_LIGHT_RANGE_MAX - POINT_LIGHT_RANGE_MIN) * u());
            // Half range: d^2 = r^2 / 4, so intensity = E r^2 / 4.
            let colour = Vec3::new(0.25 + 0.75 * u(), 0.25 + 0.75 * u(), 0.25 + 0.75 * u());
            let intensity = POINT_LIGHT_ILLUMINANCE * range * range / 4.0 / overlap;
            Light { kind: LightKind::Point, direction: Vec3::NEG_Y, color: colour * intensity, position, range: Some(range), shadows: true }
        })
        .collect()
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
const TS_GBUFFER_END: u32 = 6;
/// After the skinning pass, which runs first of all (written every frame, with or
/// without posed meshes).
const TS_SKIN_END: u32 = 5;
/// After the occlusion passes (prepass, GTAO, denoise), which run after the shadows.
const TS_AO_END: u32 = 4;
/// After the shadow pass, which runs after the skinning (its time is the frame pass's
/// share); written every frame, with or without maps.
const TS_SHADOWS_END: u32 = 3;

/// Timestamps a frame on `path` writes.
fn timestamp_count(path: RenderPath) -> u32 {
    // Begin, pass end, copy end, the shadows' and occlusion's ends, the skinning's end,
    // and the G-buffer's end on the compute paths: every slot read is written.
    match path {
        RenderPath::Forward => 6,
        RenderPath::Compute | RenderPath::Gbuffer => 7,
    }
}

/// The stage the pass-end timestamp waits for: the last pass is graphics on the forward
/// path, compute on the other.
fn pass_end_stage(path: RenderPath) -> raw::PipelineStageFlags2 {
    match path {
        RenderPath::Forward => raw::PipelineStageFlags2::ALL_GRAPHICS,
        RenderPath::Compute | RenderPath::Gbuffer => raw::PipelineStageFlags2::COMPUTE_SHADER,
    }
}

/// GPU milliseconds of one frame: the passes, the copy, and on the compute path the
/// G-buffer and shading parts of the passes.
struct GpuTimes {
    pass: f64,
    copy: f64,
    split: Option<(f64, f64)>,
    /// The shadow pass (from the frame's start), when the frame has shadow maps.
    shadows: Option<f64>,
    /// The occlusion passes (after the shadows).
    ao: Option<f64>,
    /// The skinning pass (from the frame's start).
    skin: f64,
}

/// One frame's host-side timings, as `collect` measured them.
struct Collected {
    gpu: Option<GpuTimes>,
    wait: f64,
    read: f64,
    encode: Option<(f64, usize)>,
    image: vk::Readback,
    /// Each pass's GPU time (PassTimes), in recording order.
    passes: Vec<(&'static str, f64)>,
}

/// Queries of each of a frame's two pass timers (graph::Frame::time_passes): the
/// benchmark's own graph (skinning, shadows, occlusion) and the frame's.
const PASS_QUERIES: u32 = 64;

/// One frame slot's pass timers: two pools and the names of the passes they time.
struct PassTimes {
    pools: [vk::TimestampPool; 2],
    names: [Vec<&'static str>; 2],
}

impl PassTimes {
    /// Each timed pass's milliseconds: query k to k + 1 of each pool. The "timestamp"
    /// passes that delimit the benchmark's own timings are left out.
    fn read(&self) -> Result<Vec<(&'static str, f64)>> {
        let mut out = Vec::new();
        for (pool, names) in self.pools.iter().zip(&self.names) {
            let n = (names.len() as u32 + 1).min(PASS_QUERIES);
            if n < 2 {
                continue;
            }
            let ticks = pool.read_first(n)?;
            for (k, &name) in names.iter().enumerate().take(n as usize - 1) {
                if name != "timestamp" {
                    out.push((name, pool.elapsed_ms(&ticks, k, k + 1)));
                }
            }
        }
        Ok(out)
    }
}

/// Waits for the frame in `slot`, reads its output and (BenchOutput::Png) encodes it.
fn collect(submitter: &mut vk::Submitter, pool: Option<&vk::TimestampPool>, passes: Option<&PassTimes>, display: &DisplayPass, slot: usize, settings: &FrameSettings, cfg: &BenchConfig, index: usize) -> Result<Collected> {
    let output = cfg.output;
    let t0 = Instant::now();
    submitter.wait()?;
    let t1 = Instant::now();
    let (rgba, rgba8) = match output {
        BenchOutput::Linear => match display.read_linear_half(slot)? {
            Some(bits) => (crate::vk::target::f16_bits_to_f32(&bits), None),
            None => (display.read_linear(slot)?.unwrap_or_default(), None),
        },
        BenchOutput::Rgba8 | BenchOutput::Png => (Vec::new(), display.read_rgba8(slot)?),
    };
    let t2 = Instant::now();
    let encode = match (&rgba8, output) {
        (Some(px), BenchOutput::Png) => {
            let mut buf = Vec::new();
            crate::output::encode_png(&mut buf, settings.width, settings.height, px, crate::output::PNG_COMPRESSION).map_err(super::Error::Unsupported)?;
            if let Some(dir) = cfg.write_dir {
                let path = dir.join(format!("frame-{index}.png"));
                std::fs::write(&path, &buf).map_err(|e| super::Error::Input(format!("{}: {e}", path.display())))?;
            }
            Some((ms(t2, Instant::now()), buf.len()))
        }
        _ => None,
    };
    let gpu = match pool {
        Some(q) => {
            let ticks = q.read()?;
            let t = |a: u32, b: u32| q.elapsed_ms(&ticks, a as usize, b as usize);
            let split = settings.path.is_compute().then(|| (t(TS_BEGIN, TS_GBUFFER_END), t(TS_GBUFFER_END, TS_PASS_END)));
            // Written every frame; the caller keeps it when the frame has shadow maps.
            let shadows = Some(t(TS_SKIN_END, TS_SHADOWS_END));
            let ao = Some(t(TS_SHADOWS_END, TS_AO_END));
            Some(GpuTimes { pass: t(TS_BEGIN, TS_PASS_END), copy: t(TS_PASS_END, TS_COPY_END), split, shadows, ao, skin: t(TS_BEGIN, TS_SKIN_END) })
        }
        None => None,
    };
    let image = vk::Readback { width: settings.width, height: settings.height, rgba, display: rgba8, half: None };
    let passes = match passes {
        Some(p) => p.read()?,
        None => Vec::new(),
    };
    Ok(Collected { gpu, wait: ms(t0, t1), read: ms(t1, t2), encode, image, passes })
}

/// Builds everything `scene` needs, then runs `cfg.warmup` unmeasured and `cfg.frames`
/// measured frames, `cfg.ring` of them in flight. `instance` and `device` of the start-up
/// come from `ctx`.
pub fn run(ctx: &Context, scene: &Scene, settings: &FrameSettings, cfg: BenchConfig) -> Result<BenchResult> {
    let device = &ctx.device;
    let mut out = BenchResult { triangles: drawn_triangles(scene), timestamps: device.info.timestamps, ..Default::default() };
    out.startup.instance = ctx.instance_ms;
    out.startup.device = ctx.device_ms;

    // The benchmark makes its own display pass, with a slot per frame in flight.
    let mut own = *settings;
    own.outputs = None;
    let off = Offscreen::with_timestamp_slots(ctx, scene, &own, timestamp_count(settings.path))?;
    out.startup.pipelines = off.stats.pipelines_ms;
    out.startup.upload = off.stats.upload_ms;
    out.ibl = off.stats.ibl.clone();
    let ring = cfg.ring.max(1);
    let outputs = match cfg.output {
        // The frame's own texels copied (f16 widened on the host, as `report` always did).
        BenchOutput::Linear => Outputs { rgba8: None, linear: true, half: settings.target == vk::ColorFormat::Rgba16f },
        BenchOutput::Rgba8 | BenchOutput::Png => Outputs { rgba8: Some(Alpha::Opaque), linear: false, half: false },
    };
    let display = DisplayPass::with_convert(device, &off.target.color, settings.target, settings.color, outputs, ring, cfg.convert, Some(&off.renderer.displays))?;
    out.rgba8_on_host = display.converts_on_host();
    let Offscreen { renderer, submitter, res, frame: mut own, target, timestamps, key, env, .. } = off;
    let mut submitters = vec![submitter];
    let mut pools = vec![timestamps];
    for _ in 1..ring {
        submitters.push(vk::Submitter::new(device)?);
        pools.push(if device.info.timestamps { Some(vk::TimestampPool::new(device, timestamp_count(settings.path))?) } else { None });
    }
    let mut pass_times = Vec::new();
    for _ in 0..ring {
        pass_times.push(if device.info.timestamps {
            Some(PassTimes { pools: [vk::TimestampPool::new(device, PASS_QUERIES)?, vk::TimestampPool::new(device, PASS_QUERIES)?], names: [Vec::new(), Vec::new()] })
        } else {
            None
        });
    }
    // The uniforms do not change between frames: written once, before any frame is in
    // flight (the host never writes memory a pending frame reads).
    own.data.update(scene, settings.width, settings.height)?;
    out.shadows = own.data.shadows.describe(&own.data.instance_bounds);
    let shadowed = own.data.shadows.plan.layers > 0;
    let occluded = key.ao != super::ao::AoMode::Off;
    let posed = super::skin::active(scene);
    let frame = &own.data;

    let total = (cfg.warmup + cfg.frames) as usize;
    let mut last_done = Instant::now();
    let record = |i: usize, out: &mut BenchResult, c: Collected, last_done: &mut Instant| {
        let now = Instant::now();
        let wall = ms(*last_done, now);
        *last_done = now;
        if i == 0 {
            out.startup.first_frame = wall;
            out.first_frame_end = Some(now);
        }
        if i + 1 == total {
            out.last_frame = Some(c.image);
        }
        if i < cfg.warmup as usize {
            return;
        }
        for (name, t) in c.passes {
            // Passes of one name (the readback's parts, say) are summed per frame.
            let frame = i - cfg.warmup as usize;
            match out.passes.iter_mut().find(|(n, _)| *n == name) {
                Some((_, times)) if times.len() > frame => times[frame] += t,
                Some((_, times)) => times.push(t),
                None => out.passes.push((name, vec![t])),
            }
        }
        if let Some(g) = c.gpu {
            out.gpu_ms.push(g.pass);
            out.gpu_copy_ms.push(g.copy);
            if let Some(sh) = g.shadows.filter(|_| shadowed) {
                out.gpu_shadow_ms.push(sh);
            }
            if let Some(a) = g.ao.filter(|_| occluded) {
                out.gpu_ao_ms.push(a);
            }
            if posed {
                out.gpu_skin_ms.push(g.skin);
            }
            if let Some((gbuffer, shade)) = g.split {
                out.gpu_gbuffer_ms.push(gbuffer);
                out.gpu_shade_ms.push(shade);
            }
        }
        out.frame_ms.push(wall);
        out.wait_ms.push(c.wait);
        out.convert_ms.push(c.read);
        if let Some((e, bytes)) = c.encode {
            out.encode_ms.push(e);
            out.png_bytes = Some(bytes);
        }
    };
    for i in 0..total {
        let slot = i % ring;
        if i >= ring {
            // The slot's previous frame: read before its buffers are written again.
            let c = collect(&mut submitters[slot], pools[slot].as_ref(), pass_times[slot].as_ref(), &display, slot, settings, &cfg, i - ring)?;
            record(i - ring, &mut out, c, &mut last_done);
        }
        let ts = &pools[slot];
        let inp = own.inputs(&renderer, key, scene, &res, &env);
        let (tgt, disp) = (&target, &display);
        let timer = pass_times[slot].as_mut();
        submitters[slot].submit(|rec| {
            if let Some(q) = ts {
                rec.reset_queries(q);
                rec.write_timestamp(q, raw::PipelineStageFlags2::TOP_OF_PIPE, TS_BEGIN);
            }
            let (timer_pools, timer_names) = match timer {
                Some(t) => {
                    for p in &t.pools {
                        rec.reset_queries(p);
                    }
                    (Some(&t.pools), Some(&mut t.names))
                }
                None => (None, None),
            };
            let pass_end = pass_end_stage(settings.path);
            let between = move |rec: &mut vk::CommandRecorder| {
                if let Some(q) = ts {
                    rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_GRAPHICS, TS_GBUFFER_END);
                }
            };
            // The skinning, shadow and occlusion passes first, each timed on its own; the
            // frame's passes then skip them.
            let mut g = graph::Frame::new();
            super::skin::pass(&mut g, inp);
            g.pass("timestamp", vec![], move |rec| {
                if let Some(q) = ts {
                    rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_COMMANDS, TS_SKIN_END);
                }
                Ok(())
            });
            super::shadow::pass(&mut g, inp);
            g.pass("timestamp", vec![], move |rec| {
                if let Some(q) = ts {
                    rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_GRAPHICS, TS_SHADOWS_END);
                }
                Ok(())
            });
            super::ao::pass(&mut g, inp);
            g.pass("timestamp", vec![], move |rec| {
                if let Some(q) = ts {
                    rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_COMMANDS, TS_AO_END);
                }
                Ok(())
            });
            let mut timer_names = timer_names;
            if let (Some(p), Some(n)) = (timer_pools, timer_names.as_deref_mut()) {
                g.time_passes(&p[0]);
                n[0] = g.names();
            }
            g.record(rec).map_err(|e| vk::Error::Other(e.to_string()))?;
            let inp = FrameInputs { shadows_recorded: true, ..inp };
            record_frame(rec, inp, TargetImages::of(tgt), between, |g| {
                g.pass("timestamp", vec![], move |rec| {
                    if let Some(q) = ts {
                        rec.write_timestamp(q, pass_end, TS_PASS_END);
                    }
                    Ok(())
                });
                disp.pass(g, &tgt.color, slot);
                g.pass("timestamp", vec![], move |rec| {
                    if let Some(q) = ts {
                        rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_COMMANDS, TS_COPY_END);
                    }
                    Ok(())
                });
                // The last frame's cluster counts, read once every frame is done.
                if i + 1 == total {
                    frame.cluster_counts_pass(g);
                }
                if let (Some(p), Some(n)) = (timer_pools, timer_names) {
                    g.time_passes(&p[1]);
                    n[1] = g.names();
                }
                Ok(())
            })
            .map_err(|e| vk::Error::Other(e.to_string()))?;
            Ok(())
        })?;
    }
    for i in total.saturating_sub(ring)..total {
        let slot = i % ring;
        let c = collect(&mut submitters[slot], pools[slot].as_ref(), pass_times[slot].as_ref(), &display, slot, settings, &cfg, i)?;
        record(i, &mut out, c, &mut last_done);
    }
    out.clusters = frame.cluster_counts()?;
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
    fn random_point_lights_are_deterministic_inside_the_bounds_and_in_range() {
        let bounds = (Vec3::new(-2.0, 0.0, -1.0), Vec3::new(3.0, 1.0, 4.0));
        let diagonal = (bounds.1 - bounds.0).length();
        let a = random_point_lights(500, 7, bounds);
        assert_eq!(a, random_point_lights(500, 7, bounds));
        assert_ne!(a, random_point_lights(500, 8, bounds));
        for l in &a {
            assert!(l.is_punctual());
            assert!(l.position.cmpge(bounds.0).all() && l.position.cmple(bounds.1).all(), "{l:?} outside the bounds");
            let r = l.range.unwrap() / diagonal;
            assert!((POINT_LIGHT_RANGE_MIN..=POINT_LIGHT_RANGE_MAX).contains(&r), "range {r} of the diagonal");
        }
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
