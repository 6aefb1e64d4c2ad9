//! The environment flags of `render`, `view` and `batch`: which environment lights the
//! scene (`--env` and its default), the IBL cache folder, and the sun split out of a sky
//! (`--env-sun`).

use super::Failure;
use crate::render::{self, gpu::MAX_LIGHTS};
use crate::scene::{self, Scene};

/// Whether the scene is one whose default environment is the studio: the built-in
/// `spheres` scene and glTF files, unless a preset asks for the book's lighting.
fn studio_by_default(preset: Option<crate::scene::presets::Preset>, name: &str) -> bool {
    if preset.is_some() {
        return false;
    }
    let ext = std::path::Path::new(name).extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase());
    name == "spheres" || matches!(ext.as_deref(), Some("gltf" | "glb"))
}

/// Sets the scene (named `name`)'s environment from --env (or the default), and the IBL
/// cache folder. Returns the lighting mode and --ibl reference's sample count.
pub fn apply_env(e: &super::args::EnvArgs, preset: Option<crate::scene::presets::Preset>, name: &str, scene: &mut Scene) -> Result<(render::IblMode, Option<u32>), Failure> {
    if !(e.env_intensity.is_finite() && e.env_intensity >= 0.0) {
        return Err(Failure::bad_input(format!("--env-intensity {}: must be finite and >= 0", e.env_intensity)));
    }
    if !e.env_rotation.is_finite() {
        return Err(Failure::bad_input(format!("--env-rotation {}: must be finite", e.env_rotation)));
    }
    match e.ibl_cache.as_deref() {
        Some(p) if p.as_os_str() == "none" => render::ibl::set_cache_dir(None),
        Some(p) => render::ibl::set_cache_dir(Some(p.to_path_buf())),
        None => {}
    }
    let source = match e.env.as_deref() {
        Some("none") => None,
        Some(s) => Some(scene::env::EnvSource::parse(s).map_err(|m| Failure::bad_input(format!("--env {m}")))?),
        None if studio_by_default(preset, name) => Some(scene::env::EnvSource::Studio),
        None => None,
    };
    if let Some(scene::env::EnvSource::File(p)) = &source {
        if !p.exists() {
            return Err(Failure::bad_input(format!("--env {}: no such file", p.display())));
        }
    }
    let transform = scene::env::EnvTransform { intensity: e.env_intensity, rotation_deg: e.env_rotation };
    scene.environment = source.map(|source| scene::env::SceneEnvironment { source, transform, split: None, loaded: None });
    let (mode, n) = e.ibl.unwrap_or((render::IblMode::SplitSum, None));
    if scene.environment.is_none() {
        if mode == render::IblMode::Reference {
            return Err(Failure::bad_input("--ibl reference integrates an environment, but there is none: give --env".to_string()));
        }
        return Ok((render::IblMode::Off, None));
    }
    Ok((mode, n))
}

/// The largest map loaded at resolve to split its sun: larger ones are halved as the
/// device's limit would (Vulkan guarantees 4096; lavapipe and NVIDIA allow 16384+).
const SUN_SPLIT_MAX_DIMENSION: u32 = 16384;

/// `--env-sun auto`: a file environment's sun becomes a directional light of the scene
/// and the environment lights without it (scene/env_sun.rs). Only for the split-sum
/// lighting of the corrected models: the book's models keep their constant ambient, and
/// `--ibl reference` integrates the map as it is.
pub fn split_env_sun(e: &super::args::EnvArgs, shading: crate::brdf::ShadingModel, ibl: render::IblMode, scene: &mut Scene) -> Result<(), Failure> {
    use crate::brdf::ShadingModel as M;
    if !e.env_sun || ibl != render::IblMode::SplitSum || !matches!(shading, M::Standard | M::Frostbite) {
        return Ok(());
    }
    let Some(env) = scene.environment.as_mut() else { return Ok(()) };
    // The built-in environments have no sun (the studio's boxes are large: env_sun's tests).
    if !matches!(env.source, scene::env::EnvSource::File(_)) {
        return Ok(());
    }
    let _progress = crate::diag::Activity::start(format!("loading the environment {} to find its sun", env.source.describe()));
    // Full range: a sun brighter than RGBA16F's 65504 (the shared sky's is 1.06e5) keeps
    // all its light in the directional light; only what is uploaded is clamped.
    let img = scene::env::EnvImage::load_full_range(&env.source, SUN_SPLIT_MAX_DIMENSION).map_err(|err| Failure::bad_input(err.to_string()))?;
    let warn_all = |img: &scene::env::EnvImage| {
        for w in &img.warnings {
            crate::diag::warn(format!("environment {}: {w}", img.name));
        }
    };
    // Without a split the map, clamped as `load` would, is what the frame uploads: a large
    // HDR is decoded once.
    let keep_unsplit = |env: &mut scene::env::SceneEnvironment, mut img: scene::env::EnvImage| {
        img.clamp_to_half_warned();
        warn_all(&img);
        env.loaded = Some(std::sync::Arc::new(img));
    };
    let Some(mut split) = scene::env_sun::split_sun(&img, scene::env_sun::SUN_MIN_SHARE) else {
        keep_unsplit(env, img);
        return Ok(());
    };
    if scene.lights.iter().filter(|l| !l.is_punctual()).count() >= MAX_LIGHTS {
        crate::diag::warn(format!("environment {}: its sun is not split out: the scene already has {MAX_LIGHTS} directional lights", img.name));
        keep_unsplit(env, img);
        return Ok(());
    }
    warn_all(&img);
    let clamped = split.remainder.clamp_to_half();
    if clamped > 0 {
        crate::diag::warn(format!("environment {}: {clamped} texel channel(s) of the map without its sun above {} clamped", img.name, scene::env::ENV_MAX));
    }
    // The background's sun, clamped for the RGBA16F-free equirect upload as before: it is
    // seen, not lit by.
    split.original.clamp_to_half();
    // World from the map's frame: the map is turned by +rotation about +Y.
    let to_sun = glam::Mat3::from_rotation_y(env.transform.rotation_deg.to_radians()) * split.sun.direction;
    let colour = glam::Vec3::from(split.sun.irradiance) * env.transform.intensity;
    scene.lights.push(scene::Light::directional(-to_sun, colour));
    env.split = Some(std::sync::Arc::new(split));
    Ok(())
}

