//! `kagami view`: the interactive window (src/app/), its flags and controls.

use super::args::{parse_integrator as parse_integrator_arg, parse_size, DeviceArgs};
use super::{Failure, EXIT_VALIDATION};
use crate::app::{self, script::Script, ViewOptions};
use crate::brdf::ShadingModel;
use crate::render::ColorMode;
use crate::vk::PresentMode;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
#[command(after_long_help = help_text())]
pub struct ViewArgs {
    /// Models to cycle through with Space/Tab: built-in scenes (spheres, sphere) or
    /// model files. Default: spheres.
    pub scenes: Vec<String>,
    /// Shading model at start: lambert, simple, disney, standard, frostbite (keys 1-5, as
    /// listed below). Default: the preset's, else disney for a first model that is .tkm
    /// (the book's), else standard.
    #[arg(long, value_parser = parse_shading)]
    pub shading: Option<ShadingModel>,
    /// Colour handling at start: book or linear (key C). Default: linear for standard,
    /// book for the book's models.
    #[arg(long, value_parser = parse_color)]
    pub color: Option<ColorMode>,
    /// A sample of the chapter (07_01, 07_02, 07_03): its shading model, book colour, and
    /// for every model of the list the sample's lights, ambient and camera (Space/Tab
    /// resets to it). `kagami view --preset 07_02 monster.tkm human.tkm lantern.tkm` is
    /// Sample_07_02 with its A button.
    #[arg(long, value_parser = parse_preset)]
    pub preset: Option<crate::scene::presets::Preset>,
    /// Initial window size (inner, in pixels).
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    pub size: (u32, u32),
    #[command(flatten)]
    pub device: DeviceArgs,
    /// fifo (default, waits for vertical blank), mailbox or immediate; an unsupported
    /// mode falls back to fifo with a note.
    #[arg(long, default_value = "fifo", value_parser = parse_present_mode)]
    pub present_mode: PresentMode,
    /// Watch the shader folder and recompile changed shaders while running; a compile
    /// error is printed (file:line: message) and the previous pipelines stay.
    #[arg(long)]
    pub watch: bool,
    /// The shader folder --watch recompiles from (with its include/). Default: ./glsl if
    /// it exists, else the source tree's glsl/.
    #[arg(long)]
    pub shader_dir: Option<PathBuf>,
    /// Start the camera on an orbit: theta degrees about +Y from +Z, phi degrees from +Y,
    /// radius from the target (as `kagami render --orbit`; R resets to it).
    #[arg(long, value_name = "THETA,PHI,RADIUS", value_parser = super::args::parse_orbit, allow_hyphen_values = true)]
    pub orbit: Option<super::args::Orbit>,
    /// The point the camera looks at [default: the scene's target].
    #[arg(long, value_name = "X,Y,Z", value_parser = super::args::parse_point, allow_hyphen_values = true)]
    pub look_at: Option<glam::Vec3>,
    /// Draw this many frames (at least 1), then exit with status 0.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub frames: Option<u64>,
    /// Write the last presented frame as PNG.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Replay input from a file of `at FRAME COMMAND` lines (see below).
    #[arg(long)]
    pub script: Option<PathBuf>,
    #[command(flatten)]
    pub env: super::args::EnvArgs,
    /// raster (the default) or path: the path tracer, one sample per pixel per frame
    /// added to what the window shows, restarted when the camera, model or window moves.
    #[arg(long, default_value = "raster", value_name = "raster|path", value_parser = parse_integrator_arg)]
    pub integrator: super::args::Integrator,
    /// With --integrator path: stop adding samples at N per pixel [default: no limit].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: Option<u32>,
    /// With --integrator path: surface interactions per path [default: 12].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub max_bounces: Option<u32>,
}

/// The controls and the script commands (`kagami view --help`).
const HELP_TEXT: &str = concat!(
    "Controls:\n",
    "  left drag            orbit the camera about its target\n",
    "  wheel                dolly towards / away from the target\n",
    "  right drag, Shift+left drag\n",
    "                       pan\n",
    "  Left / Right         rotate every light about Y (90°/s while held)\n",
    "  Space, Tab           next model (the SCENE list); the camera resets to its own\n",
    "  SHADING_KEYS\n",
    "  C                    toggle book / linear colour\n",
    "  R                    reset the camera\n",
    "  P, F12               write a screenshot PNG (kagami-PID-FRAME.png)\n",
    "  Esc                  quit\n",
    "Gamepad (gilrs, in the default build; `--no-default-features` leaves it out): left\nstick orbits and pitches, D-pad ",
    "Left/Right rotates the lights, A switches model.\n\n",
    "The title bar shows the model, the shading model and colour, the GPU frame time (from\n",
    "timestamp queries) and the frame rate, four times a second.\n\n",
    "Automation: --frames N draws N frames and exits 0; --screenshot PATH writes the last\n",
    "presented frame; --script FILE replays input at given frames. In --frames mode the\n",
    "resident memory (VmRSS) is printed every 100 frames, and frame-time medians at\n",
    "exit. With --validation any validation message makes the exit status 3.\n\n",
    "The window draws with the forward pass only; the compute-shaded path (--path compute)\n",
    "is offered by `kagami render` and `kagami bench`.\n\n",
    "Script commands (one per line: `at FRAME COMMAND`, # starts a comment):\n",
    "  orbit YAW PITCH     orbit the camera about its target (degrees)\n",
    "  dolly FACTOR        multiply the camera's distance to its target\n",
    "  pan DX DY           pan by DX, DY pixels\n",
    "  lights DEGREES      rotate every light about Y\n",
    "  next-model          switch to the next SCENE (camera reset)\n",
    "  shading N|NAME      SHADING_NUMBERS\n",
    "  color               toggle book/linear colour\n",
    "  reset-camera        the scene's own camera\n",
    "  resize WxH          resize the window\n",
    "  minimize | restore  zero size (counted, nothing drawn) and back\n",
    "  screenshot PATH     write the frame drawn at this frame as PNG\n",
    "  wait-file PATH      hold the frame count until PATH exists (30 s at most)\n",
    "  wait-reload         hold until the shader watcher finished its next reload\n",
    "  quit                exit (status 0)\n",
);

/// HELP_TEXT with the number keys' shading models filled in from the window's own table
/// (`app::input::SHADING_KEYS`), so that the help says what the keys do.
fn help_text() -> String {
    let keys = app::input::SHADING_KEYS;
    let numbers: Vec<String> = (1..=keys.len()).map(|n| n.to_string()).collect();
    let names: Vec<&str> = keys.iter().map(|m| m.name()).collect();
    let key_line = format!("{:<21}shading: {}", numbers.join(" "), names.join(", "));
    let script: Vec<String> = names.iter().enumerate().map(|(i, n)| format!("{} {n}", i + 1)).collect();
    HELP_TEXT.replace("SHADING_KEYS", &key_line).replace("SHADING_NUMBERS", &script.join(", "))
}

fn parse_shading(s: &str) -> Result<ShadingModel, String> {
    s.parse()
}

fn parse_color(s: &str) -> Result<ColorMode, String> {
    s.parse()
}

fn parse_preset(s: &str) -> Result<crate::scene::presets::Preset, String> {
    s.parse()
}

fn parse_present_mode(s: &str) -> Result<PresentMode, String> {
    s.parse()
}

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
    // The window loads a model again when it is switched to: each warning is printed once.
    let printed = std::cell::RefCell::new(std::collections::HashSet::<String>::new());
    let load = move |name: &str| -> Result<crate::scene::Scene, Failure> {
        let (mut scene, warnings) = super::render::load_with_preset(name, None, preset)?;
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
