//! `kagami view`: the interactive window (src/app/); its flags and the controls its
//! `--help` lists are in args/view.rs.

use super::args::ViewArgs;
use super::{Failure, EXIT_VALIDATION};
use crate::app::{self, script::Script, ViewOptions};
use crate::output::ColorMode;
use std::path::PathBuf;

fn default_shader_dir() -> PathBuf {
    let local = PathBuf::from("glsl");
    if local.join("include").is_dir() {
        local
    } else {
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/glsl"))
    }
}

pub fn run(args: &ViewArgs) -> Result<(), Failure> {
    let models = if args.scenes.is_empty() { vec!["spheres".to_string()] } else { args.scenes.clone() };
    let preset = args.preset;
    if args.env.ibl.is_some_and(|(m, _)| m == crate::render::IblMode::Reference) {
        return Err(Failure::bad_input("kagami view lights with the split sum; --ibl reference is offered by render and report".to_string()));
    }
    let env_args = args.env.clone();
    let (orbit, look_at) = (args.orbit, args.look_at);
    // glTF models are loaded to be played: skins and morph targets keep their rest state
    // for the skinning pass, starting from the pose at --time.
    let pose_opts = crate::scene::gltf::LoadOptions {
        pose: crate::scene::gltf::PoseOptions { time: args.time, animation: args.animation.clone().unwrap_or_default() },
        animate: true,
        ..Default::default()
    };
    // The window loads a model again when it is switched to: each warning is printed once.
    let printed = std::cell::RefCell::new(std::collections::HashSet::<String>::new());
    let load = move |name: &str| -> Result<crate::scene::Scene, Failure> {
        let is_gltf = [".gltf", ".glb"].iter().any(|e| name.to_ascii_lowercase().ends_with(e));
        let opts = if is_gltf { pose_opts.clone() } else { Default::default() };
        let (mut scene, warnings) = super::render::load_with_preset_and(name, None, preset, &opts)?;
        super::render::place_camera(&mut scene, None, look_at, orbit)?;
        let fresh: Vec<String> = warnings.into_iter().filter(|w| printed.borrow_mut().insert(w.clone())).collect();
        super::render::print_warnings(&fresh);
        super::render::apply_env(&env_args, preset, name, &mut scene)?;
        Ok(scene)
    };
    // Load every model once up front, so that a bad name fails before a window opens.
    for m in &models {
        load(m)?;
    }
    let script = match &args.script {
        Some(p) => Some(Script::load(p).map_err(|e| Failure::bad_input(e.to_string()))?),
        None => None,
    };
    let first = models.first().cloned().unwrap_or_default();
    let opts = ViewOptions {
        models,
        // Without --shading or --preset, the first model's default (disney for the book's).
        shading: args.shading.or(preset.map(|p| p.shading())).unwrap_or_else(|| crate::scene::presets::default_shading(&first)),
        color: args.color.or(preset.map(|_| ColorMode::Book)),
        size: args.size,
        device: args.device.device.0,
        validation: args.device.validation,
        present_mode: args.present_mode,
        watch: args.watch.then(|| args.shader_dir.clone().unwrap_or_else(default_shader_dir)),
        frames: args.frames,
        screenshot: args.screenshot.clone(),
        script,
        background: args.env.background,
        multiscatter: args.env.multiscatter,
        shadows: args.env.shadows,
        shadow_settings: args.env.shadow_settings(crate::brdf::ShadingModel::Standard),
        ao: args.env.ao,
        ao_settings: args.env.ao_settings(crate::brdf::ShadingModel::Standard),
        path: (args.integrator == super::args::Integrator::Path).then(|| crate::render::path::PathSettings {
            spp: args.spp.unwrap_or(u32::MAX),
            max_bounces: args.max_bounces.unwrap_or(crate::render::path::DEFAULT_MAX_BOUNCES),
            ..Default::default()
        }),
        playback: app::Playback::new(args.time.unwrap_or(0.0), !args.paused),
    };
    let loader: app::SceneLoader = Box::new(move |name| load(name).map_err(|f| f.message));
    let report = app::run(opts, loader).map_err(|e| match e {
        app::Error::Render(r) => Failure::from(r),
        app::Error::Vk(v) => Failure::from(v),
        e => Failure::other(e.to_string()),
    })?;
    if args.frames.is_some() {
        let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.3} ms"));
        eprintln!(
            "kagami view: {} frames, {} drawn; median GPU {}, CPU {}, frame interval {}; {} swapchain(s) created",
            report.frames,
            report.drawn,
            f(report.gpu_median_ms),
            f(report.cpu_median_ms),
            f(report.interval_median_ms),
            report.swapchains
        );
    }
    let n = report.counts.as_ref().map_or(0, |c| c.validation_total());
    if args.device.validation && n > 0 {
        return Err(Failure { code: EXIT_VALIDATION, message: format!("{n} validation message(s) reported (see above)") });
    }
    Ok(())
}
