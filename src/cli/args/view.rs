//! The flags of `kagami view`, and its controls and script commands for `--help`.

use super::{parse_orbit, parse_point, parse_size, DeviceArgs, EnvArgs, Integrator, Orbit};
use crate::app;
use crate::brdf::ShadingModel;
use crate::output::ColorMode;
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
    #[arg(long, value_enum)]
    pub shading: Option<ShadingModel>,
    /// Colour handling at start: book or linear (key C). Default: linear for standard,
    /// book for the book's models.
    #[arg(long, value_enum)]
    pub color: Option<ColorMode>,
    /// A sample of the chapter (07_01, 07_02, 07_03): its shading model, book colour, and
    /// for every model of the list the sample's lights, ambient and camera (Space/Tab
    /// resets to it). `kagami view --preset 07_02 monster.tkm human.tkm lantern.tkm` is
    /// Sample_07_02 with its A button.
    #[arg(long, value_enum)]
    pub preset: Option<crate::scene::presets::Preset>,
    /// Initial window size (inner, in pixels).
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    pub size: (u32, u32),
    #[command(flatten)]
    pub device: DeviceArgs,
    /// fifo (default, waits for vertical blank), mailbox or immediate; an unsupported
    /// mode falls back to fifo with a note.
    #[arg(long, default_value = "fifo", value_enum)]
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
    #[arg(long, value_name = "THETA,PHI,RADIUS", value_parser = parse_orbit, allow_hyphen_values = true)]
    pub orbit: Option<Orbit>,
    /// The point the camera looks at [default: the scene's target].
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point, allow_hyphen_values = true)]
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
    pub env: EnvArgs,
    /// raster (the default) or path: the path tracer, one sample per pixel per frame
    /// added to what the window shows, restarted when the camera, model or window moves.
    #[arg(long, default_value = "raster", value_enum)]
    pub integrator: Integrator,
    /// With --integrator path: stop adding samples at N per pixel [default: no limit].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: Option<u32>,
    /// Where a glTF model's animations start playing, in seconds [default: 0].
    #[arg(long, value_name = "SECONDS", value_parser = super::parse_time, allow_hyphen_values = true)]
    pub time: Option<f32>,
    /// Which animations play: an index, a name, or all [default: all].
    #[arg(long, value_name = "N|NAME|all")]
    pub animation: Option<crate::scene::gltf::AnimationChoice>,
    /// Start with the animations paused (K plays them).
    #[arg(long)]
    pub paused: bool,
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
    "  K                    play / pause a glTF model's animations (skinned and morphed\n",
    "                       meshes posed on the GPU each frame)\n",
    "  J / L                one second back / on; comma / period one frame (1/30 s)\n",
    "  Home                 back to the start\n",
    "  Esc                  quit\n",
    "Gamepad (gilrs, in the default build; `--no-default-features` leaves it out): left\nstick orbits and pitches, D-pad ",
    "Left/Right rotates the lights, A switches model.\n\n",
    "The title bar shows the model, the shading model and colour, the GPU frame time (from\n",
    "timestamp queries) and the frame rate, four times a second.\n\n",
    "Automation: --frames N draws N frames and exits 0; --screenshot PATH writes the last\n",
    "presented frame; --script FILE replays input at given frames. In --frames mode the\n",
    "resident memory (VmRSS), the heap's live bytes and the device memory in use are\n",
    "printed every 100 frames, and frame-time medians at exit. With --validation any validation message makes the exit status 3.\n\n",
    "Animations loop, advancing by the wall-clock time (in --frames mode by 1/60 s per\n",
    "frame, so that a script sees the same pose at the same frame anywhere); the title\n",
    "shows the time.\n\n",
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
    "  play | pause        play or pause the animations\n",
    "  seek SECONDS        set the animation time\n",
    "  advance SECONDS     move the animation time (negative: back)\n",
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
