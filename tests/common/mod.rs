//! Helpers shared by the integration tests: run the kagami binary, read its output.
#![allow(dead_code)]

pub mod gltf_builder;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test: KAGAMI_BIN (to run prebuilt tests on another machine), else
/// the one cargo built.
pub fn kagami() -> Command {
    Command::new(std::env::var_os("KAGAMI_BIN").unwrap_or_else(|| env!("CARGO_BIN_EXE_kagami").into()))
}

/// A path in the source tree: the compile-time checkout, else relative to the working
/// directory (prebuilt tests run from another copy of the repository).
pub fn repo_path(rel: &str) -> PathBuf {
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    if built.exists() {
        built
    } else {
        PathBuf::from(rel)
    }
}

/// A fresh scratch folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let base = std::env::var_os("KAGAMI_TEST_TMP").map(PathBuf::from).unwrap_or_else(|| PathBuf::from(env!("CARGO_TARGET_TMPDIR")));
    let dir = base.join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Runs kagami with `args` (validation is the caller's choice) and returns its output.
pub fn run(args: &[&str]) -> Output {
    let out = kagami().args(args).output().expect("kagami runs");
    eprintln!("$ kagami {}\nstatus: {:?}\nstdout:\n{}\nstderr:\n{}", args.join(" "), out.status.code(), String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    out
}

/// Runs kagami under validation and asserts it succeeded with no validation message.
pub fn run_ok(args: &[&str]) -> Output {
    let mut full = args.to_vec();
    full.push("--validation");
    // KAGAMI_TEST_DEVICE runs the render tests on another device (e.g. `gpu` on a GPU machine).
    let device = std::env::var("KAGAMI_TEST_DEVICE").ok();
    if let Some(d) = device.as_deref() {
        full.extend(["--device", d]);
    }
    let out = run(&full);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("validation ERROR") && !stderr.contains("validation WARNING"), "validation messages:\n{stderr}");
    assert_eq!(out.status.code(), Some(0), "kagami {} failed:\n{stderr}", args.join(" "));
    out
}

/// Linear RGBA f32 pixels of an EXR.
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<f32>,
}

impl Frame {
    pub fn px(&self, x: u32, y: u32) -> [f32; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2], self.rgba[i + 3]]
    }
}

pub fn read_exr(path: &Path) -> Frame {
    let f = kagami::output::read_exr(path).expect("EXR readable");
    Frame { width: f.width, height: f.height, rgba: f.rgba }
}

/// Whether `kagami render --stats` output says the frame ran on lavapipe (llvmpipe).
pub fn ran_on_lavapipe(stats: &str) -> bool {
    stats.lines().any(|l| l.starts_with("device:") && l.contains("llvmpipe"))
}

/// How far the compute path may be from the forward pass, value by value, on a device
/// other than lavapipe. Both paths run the same GLSL (surface.glsl, lighting.glsl) on the
/// same fp32 inputs: the G-buffer stores them unrounded (RGBA32F), and the light loop,
/// emission, ambient, NaN guard and clamp come in the same order. What a driver may still
/// do differently in two pipelines is contract a multiply and an add into an fma (SPIR-V
/// allows it without NoContraction), which changes a result by an ulp or so per
/// operation: 1e-5 relative is about 80 fp32 ulps, room for a chain of them through the
/// BRDF and a 64-light sum; the absolute 1e-7 covers values that cancel to near zero.
pub const COMPUTE_PATH_REL: f32 = 1e-5;
pub const COMPUTE_PATH_ABS: f32 = 1e-7;

/// Checks a compute-path frame against the forward frame: bitwise equal on lavapipe
/// (measured: one LLVM back end compiles both pipelines with the same code for the shared
/// functions), within COMPUTE_PATH_REL elsewhere. Returns the largest absolute difference.
pub fn assert_paths_agree(forward: &Frame, compute: &Frame, lavapipe: bool, what: &str) -> f32 {
    assert_eq!((forward.width, forward.height), (compute.width, compute.height), "{what}: sizes differ");
    let mut worst = 0.0f32;
    for (i, (f, c)) in forward.rgba.iter().zip(&compute.rgba).enumerate() {
        let d = (f - c).abs();
        worst = worst.max(d);
        if lavapipe {
            assert!(f.to_bits() == c.to_bits(), "{what}: value {i} (pixel {}): forward {f:e}, compute {c:e}: not bitwise equal on lavapipe", i / 4);
        } else {
            assert!(d <= COMPUTE_PATH_REL * f.abs().max(c.abs()) + COMPUTE_PATH_ABS, "{what}: value {i} (pixel {}): forward {f:e}, compute {c:e}", i / 4);
        }
    }
    worst
}
