//! `batch --reference path[=SPP]`: each raster scenario's path-traced frame (cached by
//! content in OUT/path-references) and the raster frame measured against it.

use super::batch::{display_rgba8, Job};
use super::batch_report::Record;
use super::Failure;
use crate::render;
use crate::report::compare;

/// `--reference path`: a scenario's path-traced frame and its noise.
pub(super) struct PathReference {
    frame: crate::vk::Readback,
    spp: u32,
    noise_rmse: f64,
    cached: bool,
}

/// The path-traced frame of a scenario (`--reference path=SPP`), from the cache in
/// OUT/path-references when its key (the scenario's render words, the spp, the model
/// file's bytes, kagami's version) was traced before.
pub(super) fn path_reference(ctx: &render::Context, out: &std::path::Path, job: &Job, scene: &crate::scene::Scene, settings: &render::FrameSettings, spp: u32) -> Result<PathReference, Failure> {
    // The raster's own settings (its shadow maps, occlusion, path, MSAA, precision) do not change
    // the traced frame: left out of the key, so that scenarios differing only there
    // share one reference.
    let raster_only = ["--shadows=", "--shadow-map-size=", "--shadow-cascades=", "--shadow-raster=", "--ao=", "--ao-radius=", "--ao-resolution=", "--path=", "--msaa=", "--precision="];
    let argv = super::scenario::to_argv(job.scenario, &std::path::PathBuf::new());
    let mut words = argv.iter().filter(|w| !raster_only.iter().any(|p| w.starts_with(p))).map(|w| w.replace(",shadows=off", "")).collect::<Vec<_>>().join(" ");
    words.push_str(&format!(" spp={spp} v={}", env!("CARGO_PKG_VERSION")));
    let mut h = xxhash_rust::xxh3::Xxh3::new();
    h.update(words.as_bytes());
    if let Some(model) = job.args.scene.as_deref().filter(|m| std::path::Path::new(m).is_file()) {
        if let Ok(bytes) = std::fs::read(model) {
            h.update(&bytes);
        }
    }
    let dir = out.join("path-references");
    let key = format!("{:032x}", h.digest128());
    let (exr, side) = (dir.join(format!("{key}.exr")), dir.join(format!("{key}.json")));
    if let (Ok(frame), Ok(text)) = (crate::output::read_exr(&exr), std::fs::read_to_string(&side)) {
        let noise = serde_json::from_str::<serde_json::Value>(&text).ok().and_then(|v| v["noise_rmse"].as_f64());
        if let Some(noise_rmse) = noise.filter(|_| frame.width == settings.width && frame.height == settings.height) {
            let frame = crate::vk::Readback { width: frame.width, height: frame.height, rgba: frame.rgba, display: None, half: None };
            return Ok(PathReference { frame, spp, noise_rmse, cached: true });
        }
    }
    let path = render::path::PathSettings { spp, ..super::path::path_settings(&job.args) };
    let traced = render::path::render_path(&ctx.device, scene, settings, &path, &mut |_, _, _| {})?;
    std::fs::create_dir_all(&dir).map_err(|e| Failure::other(format!("{}: {e}", dir.display())))?;
    crate::output::write_exr(&exr, &traced.image)?;
    let _ = std::fs::write(&side, serde_json::json!({"noise_rmse": traced.noise_rmse, "spp": spp, "words": words}).to_string());
    Ok(PathReference { frame: traced.image, spp, noise_rmse: traced.noise_rmse, cached: false })
}

/// `--reference path`: the raster frame's display against the path-traced frame's
/// (the same conversion and alpha), into the record; a failure only under the
/// scenario's "pathTolerance".
pub(super) fn against_path(o: &mut Record, job: &Job, frame: &crate::vk::Readback, p: &PathReference, color: crate::output::ColorMode, alpha: render::display::Alpha) {
    if (frame.width, frame.height) != (p.frame.width, p.frame.height) {
        return;
    }
    let raster = display_rgba8(frame, color, alpha);
    let traced = display_rgba8(&p.frame, color, alpha);
    let m = compare::measure(&raster, &traced, frame.width, frame.height);
    let max = job.scenario.path_tolerance;
    let passed = max.is_none_or(|t| m.flip_mean <= t);
    if !passed {
        o.passed = false;
    }
    o.vs_path = Some(super::batch_report::VsPath { spp: p.spp, noise_rmse: p.noise_rmse, flip_mean: m.flip_mean, fidelity_db: m.fidelity_db.is_finite().then_some(m.fidelity_db), max_flip: max, cached: p.cached });
}

