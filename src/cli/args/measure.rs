//! The flags of the commands that measure and judge: `bench`, `report`, `batch` and
//! `batch-report` (their value parsers are in `values.rs`, as the other commands').

use super::{parse_exr, parse_reference, parse_shard, parse_size, parse_target, BasisTargetArg, BatchExr, DeviceArgs, ReferenceArg, RenderArgs};
use crate::render::gpu::MAX_LIGHTS;
use crate::vk::ColorFormat;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// The scene and frame, as for `kagami render` (its output flags --out, --exr,
    /// --stats and -q are refused: bench writes no image; --target f32 selects the
    /// f32 target).
    #[command(flatten)]
    pub render: RenderArgs,
    /// Measured frames.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub frames: u32,
    /// Unmeasured frames before them (the first one compiles what the driver compiles lazily).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(0..=100_000))]
    pub warmup: u32,
    /// Replace the scene's lights with N white directional lights spread over the upper
    /// hemisphere (the same N gives the same lights; total intensity stays 3).
    #[arg(long = "lights", value_name = "N", value_parser = clap::value_parser!(u32).range(1..=MAX_LIGHTS as i64))]
    pub light_count: Option<u32>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also print every pass's GPU time (a timestamp after each pass of the frame graph:
    /// its barriers and commands), median/min/max; --json always has them.
    #[arg(long)]
    pub passes: bool,
    /// Frames in flight: with 2 or more the GPU draws the next frame while the host reads
    /// and encodes the last one; 1 runs each frame to the end before the next.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=8))]
    pub ring: u32,
    /// What each frame reads back: png (the display pass's RGBA8, PNG-encoded in memory:
    /// a frame dump less the disk), rgba8 (not encoded), linear (f32, as `report` does).
    #[arg(long, default_value = "png", value_parser = ["png", "rgba8", "linear"])]
    pub readback: String,
    /// With --readback png: also write each frame's PNG into DIR (frame-N.png, an existing
    /// folder), as a frame dump to disk does; the write is counted in the encode time.
    #[arg(long, value_name = "DIR")]
    pub write: Option<std::path::PathBuf>,
    /// Where the RGBA8 is made: gpu (the display pass), host (from the copied frame, on
    /// the CPU's cores), auto (host on a CPU driver, where it is faster; else gpu).
    #[arg(long, default_value = "auto", value_parser = ["auto", "gpu", "host"])]
    pub convert: String,
    /// Time the environment's precompute instead of frames: N runs (after one warm-up
    /// run) of the cube, mip chain, prefilter and SH passes with the cache off, GPU time
    /// from timestamps and wall time, median/min/max. Needs an environment (--env).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub precompute: Option<u32>,
}

#[derive(Args, Debug, Clone)]
pub struct ReportArgs {
    /// Scenes to measure: built-in names (spheres, sphere) or model files [default: spheres].
    pub scenes: Vec<String>,
    /// Pose the glTF models' animations at this time, in seconds (as `render --time`).
    #[arg(long, value_name = "SECONDS", value_parser = crate::cli::values::parse_time, allow_hyphen_values = true)]
    pub time: Option<f32>,
    /// Which animations --time plays: an index, a name, or all [default: all].
    #[arg(long, value_name = "N|NAME|all", requires = "time")]
    pub animation: Option<crate::scene::gltf::AnimationChoice>,
    /// Frame size of every setting (supersampling renders k times larger in each direction;
    /// the reference 8 times).
    #[arg(long, default_value = "320x180", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Measured frames per (model, setting); the GPU time is their median.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub frames: u32,
    /// Unmeasured frames before them.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(0..=100_000))]
    pub warmup: u32,
    /// Colour target of the measured settings: f16 (the renderer's default) or f32; the
    /// reference is always f32.
    #[arg(long, default_value = "f16", value_parser = parse_target)]
    pub target: ColorFormat,
    /// Also write each setting's frame (PNG, as displayed) and its error map against the
    /// reference (white: 0.05 or more, linear) into OUT/images.
    #[arg(long)]
    pub images: bool,
    /// Where report.md, report.csv and report.png go (created if missing).
    #[arg(long, default_value = "out/report")]
    pub out: PathBuf,
    #[command(flatten)]
    pub device: DeviceArgs,
    /// Also measure environment light: the corrected model under this environment (a
    /// .hdr/.exr file or `studio`), split sum at several prefilter sizes and sample counts
    /// and Monte Carlo at fewer samples, each against the Monte Carlo reference.
    #[arg(long, value_name = "PATH|studio")]
    pub env: Option<String>,
    /// What every setting is scored against: ss (the 8x8 supersampled fp32 raster frame,
    /// the default) or path[=SPP] (the path tracer's frame, 256 spp by default: shadows,
    /// bounces and the unclamped environment, the truth the raster approximates).
    #[arg(long, default_value = "ss", value_name = "ss|path[=SPP]", value_parser = parse_reference)]
    pub reference: ReferenceArg,
    /// Samples per pixel of the environment rows' Monte Carlo reference.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(16..=1_048_576))]
    pub env_reference_samples: u32,
}

#[derive(Args, Debug, Clone)]
pub struct BatchArgs {
    /// The scenario file (`{"scenarios": [...]}`), or the name of one kagami ships:
    /// builtin (the built-in scenes), book (the chapter's samples), gltf-samples.
    pub scenarios: String,
    /// The folder where the frames, difference images and reports go (created if needed).
    #[arg(long, default_value = "out/batch")]
    pub out: PathBuf,
    /// The golden PNGs, NAME.png [default: goldens/ beside the scenario file; a shipped
    /// suite's are built into kagami]. `--update` writes here, and only here.
    #[arg(long)]
    pub goldens: Option<PathBuf>,
    /// The folder the scenarios' relative model and lighting paths resolve against
    /// [default: the scenario file's folder; for a shipped suite, its models' folder
    /// beside the checkout kagami was built from].
    #[arg(long, value_name = "DIR")]
    pub models: Option<PathBuf>,
    /// Write every scenario's frame as its golden (into --goldens, which must be given)
    /// and exit 0.
    #[arg(long)]
    pub update: bool,
    /// Also write JUnit XML here (one testcase per scenario).
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Only scenarios whose name contains this.
    #[arg(long)]
    pub filter: Option<String>,
    /// Run one shard of the suite, for suites split across CI jobs: the scenarios whose
    /// index in name order, i, has i mod N = K - 1 (Playwright's and Jest's convention).
    /// `kagami batch-report DIR...` joins the shards' reports.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Every warning (a missing texture, an unsupported extension...) fails its scenario,
    /// unless the scenario file (or the scenario) sets "strict": false.
    #[arg(long)]
    pub strict: bool,
    /// Folder of the decoded-texture cache for every scenario (as `render
    /// --texture-cache`), or `none` [default: $XDG_CACHE_HOME/kagami/textures or
    /// ~/.cache/kagami/textures].
    #[arg(long, value_name = "DIR|none")]
    pub texture_cache: Option<PathBuf>,
    /// What KTX2 textures' Basis Universal payloads are transcoded to (as `render
    /// --basis-target`) [default: auto].
    #[arg(long, value_name = "auto|bc7|rgba8", value_enum)]
    pub basis_target: Option<BasisTargetArg>,
    /// Texture levels uploaded for every scenario (as `render --texture-levels`):
    /// `reachable` (default), the levels each scenario's camera can reach, or `all`.
    #[arg(long, value_name = "reachable|all", value_enum, default_value = "reachable")]
    pub texture_levels: crate::render::TextureLevels,
    /// Each frame's EXR beside its PNG: f32 (the linear frame as the shader wrote it),
    /// half (16-bit floats rounded to nearest even on the GPU, half the bytes to read back
    /// and write), or none (the PNG only; the judging reads only the PNG).
    #[arg(long, value_name = "f32|half|none", default_value = "f32", value_parser = parse_exr)]
    pub exr: BatchExr,
    /// Also path-trace every raster scenario at SPP samples per pixel (path: 256) and
    /// report the raster frame against it ("raster vs path" FLIP and fidelity, with the
    /// reference's noise) in report.md, report.html, results.json and the JUnit properties:
    /// information, a failure only where a scenario sets "pathTolerance" (the largest mean
    /// FLIP). The path-traced frames are cached by content in OUT/path-references.
    #[arg(long, default_value = "ss", value_name = "path[=SPP]", value_parser = parse_reference, hide_default_value = true)]
    pub reference: ReferenceArg,
    #[command(flatten)]
    pub device: DeviceArgs,
}

#[derive(Args, Debug, Clone)]
pub struct BatchReportArgs {
    /// The `--out` folders of the batch runs to join (each holds results.json), e.g. one
    /// per `--shard K/N` CI job.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where the joined report.md, report.html and results.json go.
    #[arg(long, default_value = "out/batch")]
    pub out: PathBuf,
    /// Also write the joined JUnit XML here.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
}
