//! Probe vs mirror: every BRDF term and model evaluated on the GPU (fp32, brdf.glsl
//! through glsl/brdf_probe.comp) over a dense grid including exactly 0 and 1 and the
//! degenerate configurations, compared with the f64 mirror (src/brdf.rs).
//! Bounds: relative 1e-4 where |mirror| > 1e-3, absolute 1e-6 elsewhere (src/probe.rs).

mod common;
use common::*;

#[test]
fn probe_matches_mirror() {
    let out = run_ok(&["probe"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("D_Beckmann"), "{stdout}");
    assert!(stdout.contains("all within bounds"), "{stdout}");
}
