//! Command-line definitions: the commands and their flags; the flags of view (`view.rs`)
//! and of bench, report, batch and batch-report (`measure.rs`) in child modules, the
//! values' parsers in `values.rs`.

use crate::brdf::ShadingModel;
use crate::output::ColorMode;
use crate::vk::DeviceChoice;
use clap::{Args, Parser, Subcommand};
use glam::Vec3;
use std::path::PathBuf;
pub use super::values::*;

#[derive(Parser, Debug)]
#[command(name = "kagami", version, about = "A physically based renderer on raw Vulkan: the textbook's PBR chapter as exact ports, then corrected")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene offscreen to PNG (and optionally EXR).
    Render(RenderArgs),
    /// List Vulkan devices, which one `--device auto` picks, and why.
    Devices(DevicesArgs),
    /// Check (or with --update, rewrite) the golden images listed in a manifest.
    Golden(GoldenArgs),
    /// Evaluate every BRDF term and model on the GPU and compare with the f64 mirror.
    Probe(ProbeArgs),
    /// The white furnace: directional albedo E(mu) on the CPU mirror and the GPU, energy
    /// gain flagged, and the reciprocity residual.
    Furnace(FurnaceArgs),
    /// Print what a model file contains: meshes, vertex and triangle counts, materials,
    /// textures found and missing, bounds.
    Inspect(InspectArgs),
    /// Repack material textures between workflows: gltf-mr (G roughness, B metallic),
    /// unity-ms (R metallic, A smoothness), separate (a metallic and a roughness image, and
    /// optionally an occlusion one: gltf-mr's R), with roughness = 1 - smoothness. Writes PNG.
    Convert(ConvertArgs),
    /// Open an interactive window: orbit, rotate the lights, switch model and shading,
    /// hot-reload shaders (controls: `kagami view --help`). Forward path only: the compute
    /// path (--path compute) is offered by `render` and `bench`.
    View(ViewArgs),
    /// Time frames of a scene: GPU time from timestamps, wall time with readback, and the
    /// start-up phases (median, min, max; --json for one object).
    Bench(BenchArgs),
    /// Error against run time: for every shading model and quality setting (MSAA 1/2/4/8,
    /// supersampling 2x2-4x4), GPU time per frame and error against an 8x8 supersampled
    /// fp32 reference (RMSE, max, FLIP) and of the shading arithmetic against the f64
    /// mirror; writes report.md, report.csv and report.png.
    Report(ReportArgs),
    /// Render a suite of scenarios (a JSON file in the Khronos render-fidelity shape) in one
    /// process and judge each against its golden by a tolerance preset; writes the frames,
    /// report.md, report.html and JUnit XML. Exit 0 all passed, 4 some failed, 2 bad input.
    Batch(BatchArgs),
    /// Join the results of several `kagami batch` runs (the shards of one suite, each a
    /// CI job with `--shard K/N`) into one report.html, report.md and JUnit file. Exit 0
    /// all passed, 4 some failed, 2 some could not be rendered or bad input.
    BatchReport(BatchReportArgs),
}

impl Command {
    /// The device the command renders on (`--device`); none for the commands that render
    /// nothing or list every device.
    pub fn device_choice(&self) -> Option<DeviceChoice> {
        let d = match self {
            Command::Render(a) => &a.device,
            Command::Golden(a) => &a.device,
            Command::Probe(a) => &a.device,
            Command::Furnace(a) => &a.device,
            Command::View(a) => &a.device,
            Command::Bench(a) => &a.render.device,
            Command::Report(a) => &a.device,
            Command::Batch(a) => &a.device,
            Command::Devices(_) | Command::Inspect(_) | Command::Convert(_) | Command::BatchReport(_) => return None,
        };
        Some(d.device.0)
    }
}

mod env;
mod measure;
mod view;
pub use env::EnvArgs;
pub use measure::{BatchArgs, BatchReportArgs, BenchArgs, ReportArgs};
pub use view::ViewArgs;

#[derive(Args, Debug, Clone, Default)]
pub struct DeviceArgs {
    /// auto (prefer a real GPU, else lavapipe), cpu, gpu, or an index from `kagami devices`.
    #[arg(long, default_value = "auto", value_parser = parse_device)]
    pub device: DeviceArgValue,
    /// Run under VK_LAYER_KHRONOS_validation with synchronization validation; any
    /// validation error or warning makes the command exit with status 3.
    #[arg(long)]
    pub validation: bool,
    /// The pipeline cache file (read at start when it matches the device and driver,
    /// written at exit): default $XDG_CACHE_HOME/kagami/ or ~/.cache/kagami/, one file per
    /// device; `none` turns it off.
    #[arg(long, value_name = "PATH|none")]
    pub pipeline_cache: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug)]
pub struct DeviceArgValue(pub DeviceChoice);

impl Default for DeviceArgValue {
    fn default() -> Self {
        DeviceArgValue(DeviceChoice::Auto)
    }
}

fn parse_device(s: &str) -> Result<DeviceArgValue, String> {
    s.parse().map(DeviceArgValue)
}

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// A built-in scene (spheres, the default, or sphere) or a model file (.tkm, .gltf, .glb).
    pub scene: Option<String>,
    /// A sample of the chapter: 07_01, 07_02 or 07_03 sets the shading model, the sample's
    /// lights, ambient and camera for the model (monster, human, lantern), 1280x720 and
    /// book colour. Explicit flags still win.
    #[arg(long, value_enum)]
    pub preset: Option<crate::scene::presets::Preset>,
    /// Shading model: lambert (07_01), simple (07_02), disney (07_03), standard (glTF 2.0
    /// reference BRDF), frostbite (the first corrected model, Frostbite diffuse).
    /// Default: standard, or the preset's.
    #[arg(long, value_enum)]
    pub shading: Option<ShadingModel>,
    /// Colour handling: book (UNORM in, clamped UNORM out; default for the book's models)
    /// or linear (sRGB textures decoded, PBR Neutral tonemap, sRGB out; default for standard and frostbite).
    #[arg(long, value_enum)]
    pub color: Option<ColorMode>,
    /// Frame size [default: 1280x720, the book's].
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// The PNG to write [default: frame.png].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the linear frame as a 32-bit float EXR.
    #[arg(long)]
    pub exr: Option<PathBuf>,
    /// Write the --exr file with 16-bit half floats instead (converted on the GPU, rounded
    /// to nearest even; exact for the default f16 target).
    #[arg(long, requires = "exr")]
    pub exr_half: bool,
    /// Colour target precision: f16 or f32. Default: f32 when --exr is given (the EXR then
    /// holds the shader's fp32 value exactly), else f16.
    #[arg(long, value_parser = parse_target)]
    pub target: Option<crate::vk::ColorFormat>,
    #[command(flatten)]
    pub device: DeviceArgs,
    /// Replace the scene's lights (repeatable): dir=x,y,z,color=r,g,b (directional, from the
    /// light into the scene), point=x,y,z,color=..[,range=r], or
    /// spot=x,y,z,dir=x,y,z,color=..[,inner=deg][,outer=deg][,range=r] (candela).
    #[arg(long = "light", value_parser = parse_light, allow_hyphen_values = true)]
    pub lights: Vec<crate::scene::Light>,
    /// Ambient light r,g,b (or one grey value), each at least 0.
    #[arg(long, value_parser = parse_rgb, allow_hyphen_values = true)]
    pub ambient: Option<Vec3>,
    /// Override every material's albedo with r,g,b (or one grey value), each in [0, 1].
    #[arg(long, value_parser = parse_albedo, allow_hyphen_values = true)]
    pub albedo: Option<Vec3>,
    /// Override every material's metallic value (0 to 1).
    #[arg(long, value_parser = parse_unit, allow_hyphen_values = true)]
    pub metallic: Option<f32>,
    /// Override every material's smoothness value (0 to 1).
    #[arg(long, value_parser = parse_unit, allow_hyphen_values = true)]
    pub smoothness: Option<f32>,
    /// Camera: eye=x,y,z,target=x,y,z[,up=x,y,z].
    #[arg(long, value_parser = parse_camera, allow_hyphen_values = true)]
    pub camera: Option<CameraArg>,
    /// Vertical field of view in degrees, in (0, 180).
    #[arg(long, value_parser = parse_fov, allow_hyphen_values = true)]
    pub fov: Option<f32>,
    /// Orbit camera (the Khronos render-fidelity convention): theta degrees about +Y from
    /// +Z, phi degrees from +Y, radius from the target; replaces --camera's eye.
    #[arg(long, value_name = "THETA,PHI,RADIUS", value_parser = parse_orbit, allow_hyphen_values = true)]
    pub orbit: Option<Orbit>,
    /// The point the camera looks at (with --orbit, the orbit's centre) [default: the
    /// scene's target]. (The scenario files' `target`; `--target` is the colour target.)
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point, allow_hyphen_values = true)]
    pub look_at: Option<Vec3>,
    /// Use the glTF file's camera N instead of the automatic framing.
    #[arg(long)]
    pub camera_index: Option<usize>,
    /// Draw the glTF file's scene N instead of its default scene.
    #[arg(long = "scene", id = "gltf_scene", value_name = "N")]
    pub gltf_scene: Option<usize>,
    /// Draw a glTF file's material variant (KHR_materials_variants), by name or index
    /// [default: each primitive's own material]; `inspect` lists them.
    #[arg(long, value_name = "NAME|INDEX")]
    pub variant: Option<String>,
    /// Pose a glTF file's animations at this time, in seconds (times outside an
    /// animation's keyframes clamp to its ends); without it, the file's static pose.
    #[arg(long, value_name = "SECONDS", value_parser = parse_time, allow_hyphen_values = true)]
    pub time: Option<f32>,
    /// Which animations --time plays: an index, a name, or all [default: all].
    #[arg(long, value_name = "N|NAME|all")]
    pub animation: Option<crate::scene::gltf::AnimationChoice>,
    /// Where --time's skins and morph targets are applied: cpu (at load, once) or gpu
    /// (the skinning pass, each frame, as `view` plays them; `bench` times it).
    #[arg(long, default_value = "cpu", value_name = "cpu|gpu")]
    pub skinning: Skinning,
    /// Print the time of each phase and what was built and uploaded.
    #[arg(long)]
    pub stats: bool,
    /// Treat every warning (a missing or unreadable texture, an unsupported extension, a
    /// cleaned environment texel...) as a failure: the frame is still written, and the
    /// command exits 2 with the warnings. For CI, where a fallback is a regression.
    #[arg(long)]
    pub strict: bool,
    /// Print nothing on success (no "wrote ..." line).
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// Build only the all-features pipeline (every map sampled, the light loop over
    /// LightCb.numLights) instead of one specialized to each material and the light count.
    #[arg(long)]
    pub no_specialize: bool,
    /// Build the forward pipelines from the full mesh.frag, every feature behind
    /// specialization constants, instead of the lean variant baked for the frame's model
    /// and environment (when the scene's materials use no clearcoat, sheen or
    /// ior/specular). The frames are the same bit for bit; the lean SPIR-V builds faster
    /// on drivers that compile at pipeline creation (lavapipe: 29 against 12 ms).
    #[arg(long)]
    pub full_shaders: bool,
    /// Texture levels uploaded: `reachable` (default) leaves out the levels finer than
    /// any pixel of this camera's frame can sample (a bound with a level and a half to
    /// spare; the frame is the same bit for bit, and a large texture on a small frame
    /// uploads a fraction of its bytes), `all` uploads every level.
    #[arg(long, value_name = "reachable|all", value_enum, default_value = "reachable")]
    pub texture_levels: crate::render::TextureLevels,
    /// Segments around each sphere of the built-in scenes (rings: half as many); each
    /// sphere then has K·(K−2) triangles. Defaults: 64 (spheres), 256 (sphere).
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u32).range(4..=4096))]
    pub tessellation: Option<u32>,
    /// MSAA: 1 (off, the default), 2, 4 or 8 samples per pixel, resolved by averaging;
    /// the device must support the count for colour and depth (`kagami devices`).
    #[arg(long, value_name = "N", value_parser = parse_msaa)]
    pub msaa: Option<u32>,
    /// Shading arithmetic: f32 (default) or f16 (the BRDF in fp16, light colours in fp32;
    /// needs the device's shaderFloat16 feature; a device without it is an error).
    #[arg(long, default_value = "f32", value_enum)]
    pub precision: crate::render::Precision,
    /// Shading path: forward (one pass; the fragment shader runs the light loop),
    /// compute (the visibility buffer: triangle ids and depth, 8 bytes a pixel, then
    /// per-material compute shading that rebuilds the interpolants) or gbuffer (the
    /// G-buffer path it replaced: RGBA32F targets, then the light loop in a compute
    /// shader). The compute paths are single-sample, so not with --msaa; `kagami view`
    /// is forward only.
    #[arg(long, default_value = "forward", value_enum)]
    pub path: crate::render::RenderPath,
    /// Point and spot lights: on (a compute pass bins them into 16x9x24 view-space
    /// clusters each frame and each pixel loops over its cluster's list), off (each pixel
    /// loops over every light), or auto (on from 16 point and spot lights).
    #[arg(long, default_value = "auto", value_enum)]
    pub clusters: crate::render::Clustering,
    /// Replace the scene's point and spot lights with N point lights at random positions
    /// inside the scene's bounds, with random ranges (2-15 % of the bounds' diagonal) and
    /// colours; the directional lights (the scene's or --lights') stay. Deterministic for
    /// a --seed.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=crate::render::gpu::MAX_PUNCTUAL_LIGHTS as i64))]
    pub point_lights: Option<u32>,
    /// The random stream of --point-lights [default: 1] and of --integrator path's
    /// samples [default: 0]; the same seed gives the same frame bit for bit on one device.
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    #[command(flatten)]
    pub env: EnvArgs,
    #[command(flatten)]
    pub trace: PathArgs,
}

/// `--integrator path`: the path tracer and its samples.
#[derive(Args, Debug, Clone)]
pub struct PathArgs {
    /// raster (the default: the forward or compute path's frame) or path (the path
    /// tracer: the same scene, materials, lights and environment with shadows, bounces
    /// and importance-sampled light; the reference raster frames are judged against).
    #[arg(long, default_value = "raster", value_enum)]
    pub integrator: Integrator,
    /// Path tracer: samples per pixel [default: 256].
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = parse_spp)]
    pub spp: Option<u32>,
    /// Path tracer: surface interactions per path, 1 = direct light only [default: 12].
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = parse_bounces)]
    pub max_bounces: Option<u32>,
    /// Path tracer: off (the default, unbiased) or V, the largest value a sample's
    /// channel may bring (fewer fireflies, biased dark).
    #[arg(long, value_name = "off|V", allow_hyphen_values = true, value_parser = parse_clamp)]
    pub clamp: Option<Clamp>,
    /// Path tracer: also write each pixel's estimated noise (the standard error of its
    /// mean, per channel, linear) to this EXR.
    #[arg(long, value_name = "FILE.exr")]
    pub noise_exr: Option<std::path::PathBuf>,
    /// Path tracer: importance-sample the environment (on, the default) or only follow
    /// BSDF samples to it (off; for measuring what the sampling gains).
    #[arg(long, default_value = "on", value_name = "on|off", value_parser = parse_on_off, action = clap::ArgAction::Set, hide = true)]
    pub env_sampling: bool,
    /// Path tracer: sample emissive triangles as lights (on, the default) or only follow
    /// BSDF samples to them (off; for measuring what the sampling gains).
    #[arg(long, default_value = "on", value_name = "on|off", value_parser = parse_on_off, action = clap::ArgAction::Set, hide = true)]
    pub emitter_sampling: bool,
}

impl Default for PathArgs {
    fn default() -> PathArgs {
        PathArgs {
            integrator: Integrator::Raster,
            spp: None,
            max_bounces: None,
            clamp: None,
            noise_exr: None,
            env_sampling: true,
            emitter_sampling: true,
        }
    }
}

impl PathArgs {
    /// Whether any path tracer option was given (they mean nothing to the raster).
    pub fn path_options_given(&self) -> bool {
        self.spp.is_some()
            || self.max_bounces.is_some()
            || self.clamp.is_some()
            || self.noise_exr.is_some()
            || !self.env_sampling
            || !self.emitter_sampling
    }
}

/// `--integrator`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Integrator {
    #[default]
    Raster,
    Path,
}

/// `--clamp`'s value: none, or the largest channel a sample may bring.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clamp(pub Option<f32>);

fn parse_clamp(s: &str) -> Result<Clamp, String> {
    if s == "off" {
        return Ok(Clamp(None));
    }
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(Clamp(Some(v))),
        _ => Err(format!("'{s}' is not off or a positive finite value")),
    }
}

#[derive(Args, Debug, Clone)]
pub struct DevicesArgs {
    /// Which choice to explain (as for --device).
    #[arg(long, default_value = "auto", value_parser = parse_device)]
    pub device: DeviceArgValue,
}

#[derive(Args, Debug, Clone)]
pub struct GoldenArgs {
    /// The manifest: a JSON list of cases (name, render arguments, tolerances).
    #[arg(long, default_value = "tests/golden/cases.json")]
    pub manifest: PathBuf,
    /// Re-render every case and overwrite its golden PNG.
    #[arg(long)]
    pub update: bool,
    /// Only cases whose name contains this.
    #[arg(long)]
    pub filter: Option<String>,
    /// Where the rendered frames and diff images go.
    #[arg(long, default_value = "out/golden")]
    pub out: PathBuf,
    /// Judge by the cross-device criterion (at most 1% of pixels off by more than 5/255,
    /// mean difference at most 1/255) instead of each case's tolerance; automatic on any
    /// device but lavapipe, where the goldens are made.
    #[arg(long)]
    pub cross_device: bool,
    /// Render every case under this environment (`--env` of `kagami render`: a file,
    /// `studio`, `uniform=R,G,B` or `none`) unless the case's own arguments name one; with
    /// --update the goldens are written under it.
    #[arg(long, value_name = "PATH|studio|none")]
    pub env: Option<String>,
    #[command(flatten)]
    pub device: DeviceArgs,
}

#[derive(Args, Debug, Clone)]
pub struct ConvertArgs {
    /// Input image(s): one for gltf-mr and unity-ms; metallic, roughness and optionally
    /// occlusion for separate.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The inputs' workflow: gltf-mr, unity-ms or separate.
    #[arg(long)]
    pub from: String,
    /// The outputs' workflow: gltf-mr, unity-ms or separate.
    #[arg(long)]
    pub to: String,
    /// Output PNG(s), as many as the target workflow has images (repeatable); a third for
    /// separate writes the occlusion (gltf-mr's R).
    #[arg(long = "out", short = 'o', required = true)]
    pub outputs: Vec<PathBuf>,
}

#[derive(Args, Debug, Clone)]
pub struct InspectArgs {
    /// The model file.
    pub file: PathBuf,
}

#[derive(Args, Debug, Clone)]
pub struct FurnaceArgs {
    /// One model (default: all four).
    #[arg(long, value_enum)]
    pub shading: Option<ShadingModel>,
    /// Smoothness, 0 to 1.
    #[arg(long, default_value_t = 0.5, value_parser = parse_unit_f64, allow_hyphen_values = true)]
    pub smoothness: f64,
    /// Metallic, 0 to 1.
    #[arg(long, default_value_t = 0.0, value_parser = parse_unit_f64, allow_hyphen_values = true)]
    pub metallic: f64,
    /// Grey albedo, 0 to 1.
    #[arg(long, default_value_t = 1.0, value_parser = parse_unit_f64, allow_hyphen_values = true)]
    pub albedo: f64,
    /// Quadrature nodes THETAxPHI (Gauss-Legendre in cos theta x midpoint in phi); the
    /// GPU renders one light per node.
    #[arg(long, default_value = "64x128", value_parser = parse_size)]
    pub nodes: (u32, u32),
    /// The GPU column with standard's multi-scatter compensation of punctual lights (on:
    /// a white metal then reads 1 instead of its single-scatter loss; the mirror's column
    /// stays the BRDF as it is).
    #[arg(long, default_value = "off", value_name = "on|off", value_parser = parse_on_off, action = clap::ArgAction::Set)]
    pub multiscatter: bool,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub device: DeviceArgs,
}

#[derive(Args, Debug, Clone)]
pub struct ProbeArgs {
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// The shading arithmetic probed: f32 (judged against the bounds) or f16 (errors
    /// reported; only a NaN or Inf output fails).
    #[arg(long, default_value = "f32", value_enum)]
    pub precision: crate::render::Precision,
    #[command(flatten)]
    pub device: DeviceArgs,
}

/// `--basis-target`: a transcode target, or `auto` (resolved by `BasisTargetArg::resolve`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BasisTargetArg {
    Auto,
    Bc7,
    Rgba8,
}

impl BasisTargetArg {
    /// The target: `auto` is RGBA8 when the process's Vulkan loader was given the CPU
    /// driver alone (Duck at 256², BC7 textures: 337 ms of GPU time a frame on lavapipe,
    /// RGBA8: 10 ms), else BC7.
    pub fn resolve(arg: Option<BasisTargetArg>, cpu_driver_only: bool) -> crate::scene::ktx2_texture::BasisTarget {
        use crate::scene::ktx2_texture::BasisTarget;
        match arg.unwrap_or(BasisTargetArg::Auto) {
            BasisTargetArg::Bc7 => BasisTarget::Bc7,
            BasisTargetArg::Rgba8 => BasisTarget::Rgba8,
            BasisTargetArg::Auto if cpu_driver_only => BasisTarget::Rgba8,
            BasisTargetArg::Auto => BasisTarget::Bc7,
        }
    }
}

/// `--skinning`: where skins and morph targets are applied.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Skinning {
    /// On the CPU, once at load (scene/gltf/mesh.rs).
    #[default]
    Cpu,
    /// By the skinning pass on the GPU, each frame (render/skin.rs).
    Gpu,
}
