//! Helpers shared by the integration tests: run the kagami binary, read its output.
#![allow(dead_code)]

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
