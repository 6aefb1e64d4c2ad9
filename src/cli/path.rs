//! `render --integrator path`: the options' checks, the progress line, the frame's PNG and
//! EXR (through the same conversion as the raster's CPU-side frames) and its sidecar
//! JSON (the noise estimate and what was traced).

use super::args::{Integrator, RenderArgs};
use super::Failure;
use crate::render::path::{render_path, PathFrame, PathSettings, DEFAULT_MAX_BOUNCES, DEFAULT_SPP};
use crate::render::{self, FrameSettings, RenderPath};
use crate::scene::Scene;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Refuses the options that make no sense together: path-tracer options without the
/// path tracer, and raster options with it.
pub fn check_args(args: &RenderArgs) -> Result<(), Failure> {
    let t = &args.trace;
    if t.integrator == Integrator::Raster {
        if t.path_options_given() {
            return Err(Failure::bad_input("--spp, --max-bounces, --clamp, --noise-exr and --env-sampling set the path tracer's samples: give --integrator path".to_string()));
        }
        return Ok(());
    }
    if let Some(n) = args.msaa.filter(|&n| n > 1) {
        return Err(Failure::bad_input(format!(
            "--msaa {n} with --integrator path: the path tracer filters each pixel with a one-pixel box (uniform jitter inside it); its --spp samples are the antialiasing"
        )));
    }
    if args.path != RenderPath::Forward {
        return Err(Failure::bad_input(format!("--path {} with --integrator path: the path tracer has one path of its own (a compute shader over a BVH); drop --path", args.path.name())));
    }
    Ok(())
}

/// The path tracer's settings from the command line.
pub fn path_settings(args: &RenderArgs) -> PathSettings {
    let t = &args.trace;
    PathSettings {
        spp: t.spp.unwrap_or(DEFAULT_SPP),
        max_bounces: t.max_bounces.unwrap_or(DEFAULT_MAX_BOUNCES),
        seed: args.seed.unwrap_or(0) as u32,
        clamp: t.clamp.and_then(|c| c.0),
        env_sampling: t.env_sampling,
        emitter_sampling: t.emitter_sampling,
    }
}

/// Where the sidecar JSON of `png` goes: beside it, `NAME.path.json`.
pub fn sidecar_path(png: &Path) -> PathBuf {
    png.with_extension("path.json")
}

/// The sidecar's record.
pub fn sidecar(
    frame: &PathFrame,
    path: &PathSettings,
    settings: &FrameSettings,
    device: &str,
) -> serde_json::Value {
    let s = &frame.stats;
    let secs = s.trace_ms / 1e3;
    serde_json::json!({
        "integrator": "path",
        "device": device,
        "width": settings.width,
        "height": settings.height,
        "spp_requested": path.spp,
        "spp": s.samples,
        "interrupted": s.interrupted,
        "max_bounces": path.max_bounces,
        "seed": path.seed,
        "clamp": path.clamp,
        "env_sampling": path.env_sampling,
        "emitter_sampling": path.emitter_sampling,
        "multiscatter": settings.multiscatter,
        "noise_rmse": frame.noise_rmse,
        "noise_note": "root mean square over pixels and RGB of the estimated standard error of the mean (linear radiance), from the even and odd samples' difference",
        "trace_seconds": secs,
        "samples_per_second": if secs > 0.0 { s.samples as f64 / secs } else { 0.0 },
        "rays": s.rays,
        "gpu_ms": s.gpu_ms,
        "bvh": {
            "triangles": s.bvh.triangles,
            "skipped": s.bvh.skipped(),
            "nodes": s.bvh.nodes,
            "depth": s.bvh.max_depth,
            "bytes": s.bvh.bytes,
            "build_ms": s.bvh.build_ms,
        },
    })
}

/// `render` with the path tracer, once the scene is loaded and the device made.
pub fn draw_and_write(
    args: &RenderArgs,
    ctx: &render::Context,
    scene: &Scene,
    settings: &FrameSettings,
    out: &Path,
    t_start: Instant,
) -> Result<(), Failure> {
    let path = path_settings(args);
    let bar = (!args.quiet).then(|| progress_bar(path.spp));
    let mut tick = |done: u32, _total: u32, secs: f64| {
        if let Some(b) = &bar {
            b.set_position(done as u64);
            if secs > 0.0 {
                b.set_message(format!("{:.1} samples/s", done as f64 / secs));
            }
        }
    };
    let frame = render_path(&ctx.device, scene, settings, &path, &mut tick)?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    for w in &frame.stats.warnings {
        crate::diag::warn(w.clone());
    }
    if frame.stats.interrupted {
        eprintln!(
            "kagami: interrupted: writing the {} of {} samples per pixel accumulated",
            frame.stats.samples, path.spp
        );
    }
    crate::output::write_png(out, &frame.image, settings.color)?;
    if let Some(exr) = &args.exr {
        if args.exr_half {
            let bits: Vec<u16> = frame
                .image
                .rgba
                .iter()
                .map(|v| half::f16::from_f32(*v).to_bits())
                .collect();
            crate::output::write_exr_half(exr, frame.image.width, frame.image.height, &bits)?;
        } else {
            crate::output::write_exr(exr, &frame.image)?;
        }
    }
    if let Some(p) = &args.trace.noise_exr {
        crate::output::write_exr(
            p,
            &crate::vk::Readback {
                width: frame.image.width,
                height: frame.image.height,
                rgba: frame.noise.clone(),
                display: None,
                half: None,
            },
        )?;
    }
    let json = sidecar(&frame, &path, settings, &ctx.device.info.name);
    let side = sidecar_path(out);
    let text = serde_json::to_string_pretty(&json).map_err(|e| Failure::other(e.to_string()))?;
    std::fs::write(&side, text + "\n")
        .map_err(|e| Failure::bad_input(format!("writing {}: {e}", side.display())))?;
    let s = &frame.stats;
    if args.stats {
        println!(
            "device:    {} ({}, {})",
            ctx.device.info.name, ctx.device.info.kind, ctx.device_reason
        );
        println!(
            "frame:     {}x{} {:?} shading, path traced, {} spp, at most {} bounces, seed {}",
            settings.width,
            settings.height,
            settings.shading,
            s.samples,
            path.max_bounces,
            path.seed
        );
        println!(
            "bvh:       {:8.2} ms  {} triangles ({} skipped), {} nodes, depth {}, {} bytes",
            s.bvh.build_ms,
            s.bvh.triangles,
            s.bvh.skipped(),
            s.bvh.nodes,
            s.bvh.max_depth,
            s.bvh.bytes
        );
        println!(
            "pack:      {:8.2} ms  (BVH, materials, textures, E_ss table) {} bytes of scene data",
            s.pack_ms, s.scene_bytes
        );
        println!("upload:    {:8.2} ms", s.upload_ms);
        println!("pipeline:  {:8.2} ms", s.pipeline_ms);
        let secs = s.trace_ms / 1e3;
        let gpu = s.gpu_ms.map_or(String::new(), |g| {
            format!(", GPU {g:.1} ms ({:.1} Mrays/s)", s.rays as f64 / (g * 1e3))
        });
        println!(
            "trace:     {:8.2} ms  {:.2} samples/s, {} rays{gpu}",
            s.trace_ms,
            s.samples as f64 / secs.max(1e-9),
            s.rays
        );
        println!(
            "noise:     {:.6} (RMSE of the mean, linear; sidecar {})",
            frame.noise_rmse,
            side.display()
        );
        println!("total:     {:8.2} ms", render::ms(t_start, Instant::now()));
    }
    if !args.quiet {
        let exr = args
            .exr
            .as_ref()
            .map(|p| format!(" and {}", p.display()))
            .unwrap_or_default();
        println!(
            "wrote {}{exr} {}x{}, path traced, {} spp, noise {:.3e}, {}, {:.0} ms",
            out.display(),
            settings.width,
            settings.height,
            s.samples,
            frame.noise_rmse,
            ctx.device.info.name,
            render::ms(t_start, Instant::now())
        );
    }
    Ok(())
}

/// Samples done, samples/s and time left, on stderr when it is a terminal (indicatif hides
/// it otherwise).
fn progress_bar(total: u32) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(total as u64);
    let style = indicatif::ProgressStyle::with_template(
        "{spinner} path tracing {pos}/{len} spp  {msg}  elapsed {elapsed}, left {eta}",
    )
    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
    bar.set_style(style);
    bar
}
