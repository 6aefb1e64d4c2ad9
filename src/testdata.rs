//! Where the data that tests and `kagami golden`/`batch` read lives (the book's assets,
//! the Khronos conformance models), and how a test says it could not run.
//!
//! A test whose data is missing calls [`skip`]: the reason goes to the terminal even
//! while libtest captures output, one line is appended to the skip log that
//! `ci/test.sh` counts in its summary, and under `CI=true` the test fails instead.

use std::io::Write;
use std::path::{Path, PathBuf};

/// The book's assets: `KAGAMI_BOOK_ASSETS`, else `../shared/book-assets` beside the
/// checkout (compile-time, then relative to the working directory).
pub fn book_assets() -> Option<PathBuf> {
    shared_dir("KAGAMI_BOOK_ASSETS", "book-assets", "lantern.tkm")
}

/// The Khronos conformance models: `KAGAMI_GLTF_SAMPLES`, else `../shared/gltf-samples`.
pub fn gltf_samples() -> Option<PathBuf> {
    shared_dir("KAGAMI_GLTF_SAMPLES", "gltf-samples", "README.md")
}

/// `var` when set (only there: pointing it elsewhere is how a skip is tested), else
/// `../shared/NAME`.
fn shared_dir(var: &str, name: &str, marker: &str) -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os(var) {
        let dir = PathBuf::from(dir);
        return dir.join(marker).is_file().then_some(dir);
    }
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let candidates: [PathBuf; 2] = [
        manifest.join("../shared").join(name),
        Path::new("../shared").join(name),
    ];
    candidates.into_iter().find(|p| p.join(marker).is_file())
}

/// Whether this run is CI's (`CI=true` or `CI=1`): missing data is then a failure.
pub fn in_ci() -> bool {
    matches!(std::env::var("CI").as_deref(), Ok("true" | "1"))
}

/// The file `ci/test.sh` reads to count skipped tests (`KAGAMI_SKIP_LOG`), if set.
pub const SKIP_LOG_VAR: &str = "KAGAMI_SKIP_LOG";

/// Reports that `test` could not run because of `reason`: printed on the terminal
/// (stderr, bypassing libtest's capture) and appended to the skip log; under CI it
/// panics, failing the test.
pub fn skip(test: &str, reason: &str) {
    let line = format!("SKIPPED {test}: {reason}");
    if in_ci() {
        panic!("{line} (CI=true: missing test data is a failure)");
    }
    // std::io::stderr() is not redirected by libtest's capture (only the print macros are).
    let _ = writeln!(std::io::stderr(), "{line}");
    if let Some(log) = std::env::var_os(SKIP_LOG_VAR) {
        if let Ok(mut f) = std::fs::OpenOptions::new().create(true).append(true).open(log) {
            let _ = writeln!(f, "{line}");
        }
    }
}

/// The book's assets, or `None` after [`skip`] said so for `test`.
pub fn book_assets_or_skip(test: &str) -> Option<PathBuf> {
    let found = book_assets();
    if found.is_none() {
        skip(test, "the book's assets are not at ../shared/book-assets (set KAGAMI_BOOK_ASSETS)");
    }
    found
}

/// The conformance models, or `None` after [`skip`] said so for `test`.
pub fn gltf_samples_or_skip(test: &str) -> Option<PathBuf> {
    let found = gltf_samples();
    if found.is_none() {
        skip(test, "the conformance models are not at ../shared/gltf-samples (set KAGAMI_GLTF_SAMPLES)");
    }
    found
}

/// An empty folder of its own for a test, `kagami-TAG-PID` in the system's temporary
/// folder (emptied first if a run before left it). Panics if it cannot be made: tests only.
pub fn scratch_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kagami-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    if let Err(e) = std::fs::create_dir_all(&dir) {
        panic!("cannot make the scratch folder {}: {e}", dir.display());
    }
    dir
}
