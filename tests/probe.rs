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

/// The fp16 variant of the same probe: never a NaN or Inf (the fp16 guards), and a
/// typical error of the order of fp16's unit round-off (2^-11 = 4.9e-4): the median
/// relative error of every model output is above fp32's (it really is fp16) and below
/// 4e-3 (eight round-offs).
#[test]
fn fp16_probe_is_finite_and_typically_within_a_few_roundoffs() {
    let out = run_ok(&["probe", "--precision", "f16", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["precision"], "f16");
    let rows = v["functions"].as_array().expect("functions");
    for r in rows {
        assert_eq!(r["non_finite"].as_u64(), Some(0), "{r}");
        let name = r["name"].as_str().unwrap();
        if name.starts_with("shade_light(") {
            let median = r["median_rel"].as_f64().unwrap();
            assert!(median > 1e-5 && median < 4e-3, "{name}: median relative error {median}");
        }
    }
}
