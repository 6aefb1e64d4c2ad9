//! `kagami bench`: GPU and wall time per frame, and the start-up phases, for one scene.

use super::args::{BenchArgs, RenderArgs};
use super::render::{resolve, Resolved};
use super::{with_context, Failure};
use crate::render::bench::{self, BenchConfig, BenchResult, Startup, Summary};
use crate::render::{gpu::MAX_PUNCTUAL_LIGHTS, ms, FrameSettings};
use crate::scene::Scene;
use std::time::Instant;

/// `bench --precompute`: what one object of --json holds.
#[derive(serde::Serialize)]
struct PrecomputeReport {
    device: String,
    environment: String,
    source_face: u32,
    prefiltered_face: u32,
    levels: u32,
    samples: u32,
    runs: usize,
    gpu_ms: Option<Summary>,
    wall_ms: Summary,
}

fn run_precompute(args: &BenchArgs, runs: u32) -> Result<(), Failure> {
    let Resolved { scene, settings, .. } = resolve(&args.render)?;
    let env = scene.environment.clone().ok_or_else(|| Failure::bad_input("bench --precompute times an environment's precompute: give --env".to_string()))?;
    with_context(&args.render.device, |ctx| {
        let device = &ctx.device;
        let img = crate::scene::env::EnvImage::load(&env.source, device.info.max_image_dimension_2d).map_err(|e| Failure::bad_input(e.to_string()))?;
        let layout = crate::render::ibl::env_set_layout(device)?;
        let mut submitter = crate::vk::Submitter::new(device)?;
        let (mut gpu, mut wall) = (Vec::new(), Vec::new());
        let mut last = None;
        for i in 0..=runs {
            let t0 = Instant::now();
            let e = crate::render::ibl::GpuEnvironment::new(device, &mut submitter, &layout, Some(&img), env.transform, settings.ibl_params, None)?;
            // Run 0 warms up (pipeline creation, first-use costs); it is not counted.
            if i > 0 {
                wall.push(ms(t0, Instant::now()));
                if let Some(g) = e.stats.gpu_ms {
                    gpu.push(g);
                }
            }
            last = Some(e.stats.clone());
        }
        let st = last.unwrap_or_default();
        let r = PrecomputeReport {
            device: device.info.name.clone(),
            environment: img.name.clone(),
            source_face: st.source_face,
            prefiltered_face: st.prefiltered_face,
            levels: st.levels,
            samples: st.samples,
            runs: wall.len(),
            gpu_ms: Summary::of(&gpu),
            wall_ms: Summary::of(&wall).unwrap_or_default(),
        };
        if args.json {
            println!("{}", serde_json::to_string_pretty(&r).map_err(|e| Failure::other(format!("encoding the report: {e}")))?);
        } else {
            println!("device:      {}", r.device);
            println!("environment: {} ({}x{}), source cube {}², prefiltered {}² x {} levels, {} samples/texel", r.environment, img.width, img.height, r.source_face, r.prefiltered_face, r.levels, r.samples);
            println!("{:<24}{:>10}{:>10}{:>10}", format!("ms per run ({})", r.runs), "median", "min", "max");
            if let Some(g) = &r.gpu_ms {
                println!("{:<24}{:>10.3}{:>10.3}{:>10.3}", "GPU (timestamps)", g.median, g.min, g.max);
            }
            println!("{:<24}{:>10.3}{:>10.3}{:>10.3}", "wall (incl. upload)", r.wall_ms.median, r.wall_ms.min, r.wall_ms.max);
        }
        Ok(())
    })
}

/// What `--json` prints.
#[derive(serde::Serialize)]
struct Report {
    device: String,
    device_kind: String,
    scene: String,
    size: Size,
    shading: String,
    /// Shading arithmetic: "f32" or "f16" (`--precision`).
    precision: String,
    /// forward, compute (visibility pass + classification + per-material shading
    /// dispatches) or gbuffer (G-buffer pass + compute shading pass).
    path: String,
    frames: usize,
    warmup: u32,
    triangles: u64,
    /// Directional lights (LightCb's loop).
    lights: usize,
    /// Point and spot lights (PunctualLights).
    point_lights: usize,
    /// Timestamps around the frame's passes (forward: the forward pass; compute: the
    /// G-buffer and shading passes); null on a device without timestamps.
    gpu_ms: Option<Summary>,
    /// The compute paths' parts of gpu_ms: the visibility (or G-buffer) pass, and the
    /// shading passes with their barriers; null on the forward path. (The names predate
    /// the visibility buffer; scripts read them.)
    gpu_gbuffer_ms: Option<Summary>,
    gpu_shade_ms: Option<Summary>,
    /// Timestamps around the display pass, which writes the output into host memory.
    gpu_copy_ms: Option<Summary>,
    /// The shadow pass's part of gpu_ms; null without shadow maps.
    gpu_shadow_ms: Option<Summary>,
    /// The occlusion passes' part of gpu_ms (prepass, GTAO, denoise); null without --ao.
    gpu_ao_ms: Option<Summary>,
    /// The skinning pass's part of gpu_ms (`--skinning gpu`); null when nothing is posed.
    gpu_skin_ms: Option<Summary>,
    /// The shadow maps: layers, size, memory, lights (null without).
    shadows: Option<String>,
    /// Every pass by name, in recording order, with its GPU time (barriers and
    /// commands); empty without timestamps.
    passes: Vec<PassSummary>,
    /// Frames in flight (--ring).
    ring: usize,
    /// What was read back: png, rgba8 or linear (--readback).
    readback: String,
    /// Wall time per frame in the steady state (from one frame's output in host memory,
    /// encoded, to the next's); with --ring 1, the whole frame.
    frame_ms: Summary,
    /// The host waiting for the frame's fence.
    wait_ms: Summary,
    /// The host copying the output out of mapped memory (no per-pixel conversion).
    convert_ms: Summary,
    /// "gpu" (the display pass) or "host" (from the copied frame: bench --convert).
    rgba8_made_on: &'static str,
    /// The last frame's clusters (null when its lights were not clustered).
    clusters: Option<ClusterCounts>,
    /// PNG encoding in memory (--readback png), and the PNG's size.
    encode_ms: Option<Summary>,
    png_bytes: Option<usize>,
    startup_ms: StartupMs,
    /// 1, 5 and 15 minute load averages when the command ran (CPU drivers share the CPU).
    load_average: Option<[f64; 3]>,
}

/// One pass of `--json`'s `passes`.
#[derive(serde::Serialize)]
struct PassSummary {
    name: &'static str,
    gpu_ms: Summary,
}

/// `--json`'s `clusters`: as `render --stats`' clusters line.
#[derive(serde::Serialize)]
struct ClusterCounts {
    /// The most point and spot lights one cluster lists.
    busiest: u32,
    /// Clusters over CLUSTER_MAX_LIGHTS (their pixels ran the plain loop).
    overflowed: u32,
    /// Light-cluster pairs listed in all.
    pairs: u64,
}

#[derive(serde::Serialize)]
struct Size {
    width: u32,
    height: u32,
}

#[derive(serde::Serialize)]
struct StartupMs {
    /// Building or loading the scene on the CPU.
    scene: f64,
    #[serde(flatten)]
    phases: Startup,
    /// From the command's start to the end of the first frame.
    total: f64,
}

/// `render`'s output flags, which `bench` would otherwise accept and ignore.
fn refuse_output_flags(r: &RenderArgs) -> Result<(), Failure> {
    let given: Vec<&str> = [("--out", r.out.is_some()), ("--exr", r.exr.is_some()), ("--stats", r.stats), ("-q/--quiet", r.quiet)]
        .into_iter()
        .filter_map(|(f, on)| on.then_some(f))
        .collect();
    if given.is_empty() {
        Ok(())
    } else {
        Err(Failure::bad_input(format!(
            "bench writes no image and prints its own timings: {} belong(s) to `kagami render` (for the f32 target use --target f32)",
            given.join(", ")
        )))
    }
}

pub fn run(args: &BenchArgs) -> Result<(), Failure> {
    if let Some(n) = args.precompute {
        return run_precompute(args, n);
    }
    refuse_output_flags(&args.render)?;
    let t_start = Instant::now();
    let Resolved { mut scene, settings, .. } = resolve(&args.render)?;
    let name = args.render.scene.clone().unwrap_or_else(|| "spheres".into());
    if let Some(n) = args.light_count {
        // The directional lights only: --point-lights' stay.
        scene.lights.retain(|l| l.is_punctual());
        scene.lights.extend(bench::hemisphere_lights(n as usize));
    }
    let scene_ms = ms(t_start, Instant::now());
    if args.render.trace.integrator == super::args::Integrator::Path {
        return run_path(args, &name, &scene, &settings);
    }
    let output = match args.readback.as_str() {
        "rgba8" => bench::BenchOutput::Rgba8,
        "linear" => bench::BenchOutput::Linear,
        _ => bench::BenchOutput::Png,
    };
    if let Some(dir) = &args.write {
        if output != bench::BenchOutput::Png || !dir.is_dir() {
            return Err(Failure::bad_input(format!("--write {}: needs --readback png and an existing folder", dir.display())));
        }
    }
    // Lives for the process (the benchmark's config is Copy).
    let write_dir: Option<&'static std::path::Path> = args.write.clone().map(|d| &*Box::leak(d.into_boxed_path()));
    let convert = match args.convert.as_str() {
        "gpu" => crate::render::display::Convert::Gpu,
        "host" => crate::render::display::Convert::Host,
        _ => crate::render::display::Convert::Auto,
    };
    let cfg = BenchConfig { warmup: args.warmup, frames: args.frames, ring: args.ring as usize, output, write_dir, convert };
    with_context(&args.render.device, |ctx| {
        super::render::check_device(ctx, &settings)?;
        let result = bench::run(ctx, &scene, &settings, cfg)?;
        let total = ms(t_start, result.first_frame_end.unwrap_or_else(Instant::now));
        let startup = StartupMs { scene: scene_ms, phases: result.startup, total };
        let report = report(ctx, &name, &scene, &settings, args, &result, startup)?;
        if args.json {
            let text = serde_json::to_string_pretty(&report).map_err(|e| Failure::other(format!("encoding the report: {e}")))?;
            println!("{text}");
        } else {
            print_table(&report);
            if args.passes {
                print_passes(&report);
            }
        }
        Ok(())
    })
}

fn report(ctx: &crate::render::Context, name: &str, scene: &Scene, settings: &FrameSettings, args: &BenchArgs, r: &BenchResult, startup: StartupMs) -> Result<Report, Failure> {
    let frame_ms = Summary::of(&r.frame_ms).ok_or_else(|| Failure::other("no frame was measured"))?;
    Ok(Report {
        device: ctx.device.info.name.clone(),
        device_kind: ctx.device.info.kind.to_string(),
        scene: name.to_string(),
        size: Size { width: settings.width, height: settings.height },
        shading: format!("{:?}", settings.shading).to_lowercase(),
        precision: settings.precision.name().to_string(),
        path: settings.path.name().to_string(),
        frames: r.frame_ms.len(),
        warmup: args.warmup,
        triangles: r.triangles,
        lights: crate::render::gpu::directional_count(&scene.lights),
        point_lights: scene.lights.iter().filter(|l| l.is_punctual()).count().min(MAX_PUNCTUAL_LIGHTS),
        gpu_ms: Summary::of(&r.gpu_ms),
        gpu_gbuffer_ms: Summary::of(&r.gpu_gbuffer_ms),
        gpu_shade_ms: Summary::of(&r.gpu_shade_ms),
        gpu_copy_ms: Summary::of(&r.gpu_copy_ms),
        gpu_shadow_ms: Summary::of(&r.gpu_shadow_ms),
        gpu_ao_ms: Summary::of(&r.gpu_ao_ms),
        gpu_skin_ms: Summary::of(&r.gpu_skin_ms),
        shadows: r.shadows.clone(),
        passes: r.passes.iter().filter_map(|(name, t)| Some(PassSummary { name, gpu_ms: Summary::of(t)? })).collect(),
        ring: args.ring as usize,
        readback: args.readback.clone(),
        frame_ms,
        wait_ms: Summary::of(&r.wait_ms).unwrap_or_default(),
        convert_ms: Summary::of(&r.convert_ms).unwrap_or_default(),
        rgba8_made_on: if r.rgba8_on_host { "host" } else { "gpu" },
        clusters: r.clusters.map(|(busiest, overflowed, pairs)| ClusterCounts { busiest, overflowed, pairs }),
        encode_ms: Summary::of(&r.encode_ms),
        png_bytes: r.png_bytes,
        startup_ms: startup,
        load_average: load_average(),
    })
}

/// The system's load averages (Linux), so a reader can judge a CPU driver's numbers.
fn load_average() -> Option<[f64; 3]> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    let mut it = text.split_whitespace().map(|t| t.parse::<f64>().ok());
    Some([it.next()??, it.next()??, it.next()??])
}

fn print_table(r: &Report) {
    println!("device:   {} ({})", r.device, r.device_kind);
    println!("scene:    {}, {}x{}, {} shading ({}), {} triangles, {} lights, {} point lights", r.scene, r.size.width, r.size.height, r.shading, r.precision, r.triangles, r.lights, r.point_lights);
    println!("path:     {}", r.path);
    println!("frames:   {} measured after {} warm-up, {} in flight, read back as {}", r.frames, r.warmup, r.ring, r.readback);
    let s = &r.startup_ms;
    println!(
        "start-up: scene {:.1} ms, instance {:.1}, device {:.1}, pipelines {:.1}, upload {:.1}, first frame {:.1}; total {:.1} ms",
        s.scene, s.phases.instance, s.phases.device, s.phases.pipelines, s.phases.upload, s.phases.first_frame, s.total
    );
    if let Some(l) = r.load_average {
        println!("load:     {:.2} {:.2} {:.2}", l[0], l[1], l[2]);
    }
    println!("{:<24}{:>10}{:>10}{:>10}", "ms per frame", "median", "min", "max");
    let row = |label: &str, s: &Summary| println!("{label:<24}{:>10.3}{:>10.3}{:>10.3}", s.median, s.min, s.max);
    match (&r.gpu_ms, &r.gpu_copy_ms) {
        (Some(g), Some(c)) => {
            row("GPU pass (timestamps)", g);
            if let Some(sk) = &r.gpu_skin_ms {
                row("  skinning pass", sk);
            }
            if let Some(sh) = &r.gpu_shadow_ms {
                row("  shadow pass", sh);
            }
            if let Some(a) = &r.gpu_ao_ms {
                row("  occlusion passes", a);
            }
            if let (Some(gb), Some(sh)) = (&r.gpu_gbuffer_ms, &r.gpu_shade_ms) {
                // The visibility buffer's geometry pass writes ids, then classifies and shades.
                let (geometry, shading) = if r.path == "compute" { ("  visibility pass", "  classify + shading") } else { ("  G-buffer pass", "  compute shading pass") };
                row(geometry, gb);
                row(shading, sh);
            }
            row("GPU display pass", c);
        }
        _ => println!("GPU: the device has no timestamps"),
    }
    row("  host: wait for fence", &r.wait_ms);
    row(if r.rgba8_made_on == "host" { "  host: read + RGBA8" } else { "  host: read output" }, &r.convert_ms);
    if let Some(e) = &r.encode_ms {
        row("  host: PNG encode", e);
    }
    row("frame (wall, steady)", &r.frame_ms);
    if let Some(b) = r.png_bytes {
        println!("PNG:      {b} bytes");
    }
}

/// `bench --passes`: each pass's GPU time, in recording order.
fn print_passes(r: &Report) {
    println!("{:<24}{:>10}{:>10}{:>10}", "GPU ms per pass", "median", "min", "max");
    for p in &r.passes {
        println!("  {:<22}{:>10.3}{:>10.3}{:>10.3}", p.name, p.gpu_ms.median, p.gpu_ms.min, p.gpu_ms.max);
    }
}

/// `bench --integrator path`: --warmup + --frames passes of one sample per pixel (the
/// integrator's dispatch), each between its own timestamps; the median pass time of the
/// measured ones, and rays per second from the rays all passes traced over their GPU time.
fn run_path(args: &BenchArgs, name: &str, scene: &Scene, settings: &FrameSettings) -> Result<(), Failure> {
    let mut path = super::path::path_settings(&args.render);
    path.spp = args.warmup + args.frames;
    with_context(&args.render.device, |ctx| {
        let frame = crate::render::path::render_path(&ctx.device, scene, settings, &path, &mut |_, _, _| {})?;
        let s = &frame.stats;
        let measured = s.pass_gpu_ms.get(args.warmup as usize..).unwrap_or(&[]);
        let summary = Summary::of(measured);
        let gpu_all: f64 = s.pass_gpu_ms.iter().sum();
        let mrays = (gpu_all > 0.0).then(|| s.rays as f64 / (gpu_all * 1e3));
        let rays_per_pass = s.rays as f64 / s.samples.max(1) as f64;
        let device = &ctx.device.info.name;
        if args.json {
            let j = serde_json::json!({
                "scene": name, "device": device, "integrator": "path", "width": settings.width, "height": settings.height,
                "max_bounces": path.max_bounces, "warmup": args.warmup, "frames": args.frames,
                "pass_gpu_ms_median": summary.map(|m| m.median), "pass_gpu_ms_min": summary.map(|m| m.min), "pass_gpu_ms_max": summary.map(|m| m.max),
                "rays": s.rays, "rays_per_pass": rays_per_pass, "mrays_per_s": mrays,
                "samples_per_s_wall": s.samples as f64 / (s.trace_ms / 1e3).max(1e-9),
                "bvh_build_ms": s.bvh.build_ms, "bvh_triangles": s.bvh.triangles, "bvh_nodes": s.bvh.nodes, "bvh_bytes": s.bvh.bytes,
                "noise_rmse": frame.noise_rmse,
            });
            println!("{j}");
            return Ok(());
        }
        println!("scene:     {name}, {}x{}, path traced, at most {} bounces, on {device}", settings.width, settings.height, path.max_bounces);
        println!("bvh:       {:.2} ms to build, {} triangles, {} nodes, {} bytes", s.bvh.build_ms, s.bvh.triangles, s.bvh.nodes, s.bvh.bytes);
        match summary {
            Some(m) => println!("pass GPU:  median {:.3} ms (min {:.3}, max {:.3}) over {} passes of 1 spp after {} warm-up", m.median, m.min, m.max, measured.len(), args.warmup),
            None => println!("pass GPU:  no timestamps on this device"),
        }
        if let Some(r) = mrays {
            println!("rays:      {:.0} per pass (camera, bounce and shadow rays), {r:.1} Mrays/s over all passes' GPU time", rays_per_pass);
        }
        println!("wall:      {:.2} samples/s ({:.0} ms for {} passes)", s.samples as f64 / (s.trace_ms / 1e3).max(1e-9), s.trace_ms, s.samples);
        Ok(())
    })
}
