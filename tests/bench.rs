//! `kagami bench --json`: the report has its fields, with finite positive numbers. It
//! measures; nothing here asserts a time.

mod common;

use common::run_ok;
use serde_json::Value;

fn positive(v: &Value, what: &str) -> f64 {
    let x = v.as_f64().unwrap_or_else(|| panic!("{what} is not a number: {v}"));
    assert!(x.is_finite() && x > 0.0, "{what} = {x} is not finite and positive");
    x
}

fn summary(report: &Value, key: &str) {
    let s = &report[key];
    let (median, min, max) = (positive(&s["median"], key), positive(&s["min"], key), positive(&s["max"], key));
    assert!(min <= median && median <= max, "{key}: min {min}, median {median}, max {max} out of order");
}

#[test]
fn bench_json_reports_every_field() {
    let out = run_ok(&["bench", "sphere", "--size", "64x64", "--frames", "5", "--warmup", "1", "--json"]);
    let report: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    assert!(report["device"].as_str().is_some_and(|d| !d.is_empty()), "device named: {report}");
    assert_eq!(report["size"]["width"], 64);
    assert_eq!(report["size"]["height"], 64);
    assert_eq!(report["frames"], 5);
    assert_eq!(report["lights"], 1);
    positive(&report["triangles"], "triangles");
    summary(&report, "frame_ms");
    // A device without timestamps reports null; every device these tests run on has them.
    summary(&report, "gpu_ms");
    for phase in ["instance", "device", "pipelines", "upload", "first_frame", "total"] {
        positive(&report["startup_ms"][phase], phase);
    }
}

#[test]
fn bench_lights_and_tessellation_change_the_scene() {
    let out = run_ok(&["bench", "spheres", "--size", "32x32", "--frames", "1", "--warmup", "0", "--lights", "8", "--tessellation", "16", "--json"]);
    let report: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    assert_eq!(report["lights"], 8);
    // 25 spheres of 16 segments × 8 rings (2·16·7 triangles each) and a 2-triangle floor.
    assert_eq!(report["triangles"], 25 * 2 * 16 * 7 + 2);
}
