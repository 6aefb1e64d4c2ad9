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

/// A ring of frames in flight under synchronization validation (run_ok fails on any
/// message), each read back as PNG, RGBA8 or linear: every stage reported, the PNGs
/// written with --write decode to the frame size, and the frames are identical.
#[test]
fn bench_ring_reports_each_stage_and_writes_the_frames() {
    let dir = common::scratch("bench-ring");
    let d = dir.to_str().unwrap();
    let out = run_ok(&["bench", "sphere", "--size", "48x32", "--frames", "6", "--warmup", "1", "--ring", "3", "--readback", "png", "--write", d, "--json"]);
    let report: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    assert_eq!(report["ring"], 3);
    assert_eq!(report["readback"], "png");
    for key in ["frame_ms", "encode_ms", "gpu_copy_ms", "convert_ms"] {
        summary(&report, key);
    }
    assert!(report["wait_ms"]["median"].as_f64().is_some_and(|w| w >= 0.0));
    positive(&report["png_bytes"], "png_bytes");
    let frames: Vec<_> = (0..7).map(|i| image::open(dir.join(format!("frame-{i}.png"))).expect("frame PNG written").to_rgba8()).collect();
    assert_eq!(frames[0].dimensions(), (48, 32));
    assert!(frames.iter().all(|f| f.as_raw() == frames[0].as_raw()), "the same scene gave different frames across the ring");
    assert!(frames[0].pixels().any(|p| p.0[0] > 0), "the frame is not empty");
    for readback in ["rgba8", "linear"] {
        let out = run_ok(&["bench", "sphere", "--size", "48x32", "--frames", "3", "--warmup", "0", "--ring", "2", "--readback", readback, "--json"]);
        let report: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
        assert_eq!(report["readback"], readback);
        assert!(report["encode_ms"].is_null(), "{readback}: nothing is encoded");
        summary(&report, "frame_ms");
    }
}

/// `bench --convert`: the RGBA8 made by the display pass and by the host from the copied
/// frame are the same PNG bytes, across a ring of frames in flight; the JSON says which.
#[test]
fn bench_convert_gpu_and_host_write_the_same_frames() {
    let mut pngs = Vec::new();
    for convert in ["gpu", "host"] {
        let dir = common::scratch(&format!("bench-convert-{convert}"));
        let out = run_ok(&["bench", "spheres", "--size", "61x37", "--frames", "3", "--warmup", "1", "--ring", "2", "--readback", "png", "--convert", convert, "--write", dir.to_str().unwrap(), "--json"]);
        let report: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
        assert_eq!(report["rgba8_made_on"], convert);
        pngs.push((0..4).map(|i| image::open(dir.join(format!("frame-{i}.png"))).expect("frame PNG written").to_rgba8().into_raw()).collect::<Vec<_>>());
    }
    assert!(pngs[0][0].chunks_exact(4).any(|p| p[0] > 0), "the frame is black");
    assert_eq!(pngs[0], pngs[1], "the host's RGBA8 differs from the display pass's");
}

/// `bench --json`'s `clusters`: the last frame's counts, as `render --stats` reads them for
/// the same scene; null without clustering.
#[test]
fn bench_reports_the_cluster_counts_render_reports() {
    let lights = ["--point-lights", "400", "--seed", "3", "--size", "96x64"];
    let json = |clusters: &str| -> Value {
        let out = run_ok(&[&["bench", "spheres", "--frames", "2", "--warmup", "1", "--clusters", clusters, "--json"][..], &lights[..]].concat());
        serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
    };
    let on = json("on");
    assert!(json("off")["clusters"].is_null());
    let dir = common::scratch("bench-clusters");
    let png = dir.join("f.png");
    let stats = run_ok(&[&["render", "spheres", "--clusters", "on", "--stats", "--out", png.to_str().unwrap()][..], &lights[..]].concat());
    let stats = String::from_utf8_lossy(&stats.stdout).into_owned();
    let line = stats.lines().find(|l| l.starts_with("clusters:")).unwrap_or_else(|| panic!("no clusters line in {stats}"));
    let c = &on["clusters"];
    let busiest = c["busiest"].as_u64().unwrap();
    assert!(busiest > 0 && c["pairs"].as_u64().unwrap() >= busiest, "{c}");
    assert!(line.contains(&format!("busiest {busiest} lights, {} overflowed", c["overflowed"])) && line.contains(&format!("{} light-cluster pairs", c["pairs"])), "bench {c} against render's {line}");
}

/// `bench --integrator path --json`: per-pass GPU times (timestamps) and rays per second,
/// finite, with as many passes as asked.
#[test]
fn bench_of_the_path_tracer_times_its_passes() {
    let out = common::run_ok(&["bench", "sphere", "--integrator", "path", "--size", "32x32", "--frames", "4", "--warmup", "1", "--json"]);
    let line = String::from_utf8_lossy(&out.stdout).lines().last().unwrap_or_default().to_string();
    let j: serde_json::Value = serde_json::from_str(&line).unwrap_or_else(|e| panic!("not JSON ({e}): {line}"));
    assert_eq!(j["integrator"], "path");
    assert_eq!(j["frames"], 4);
    assert!(j["rays"].as_u64().unwrap_or(0) > 32 * 32 * 5, "fewer rays than camera rays: {j}");
    if let Some(m) = j["pass_gpu_ms_median"].as_f64() {
        assert!(m > 0.0 && m.is_finite(), "{j}");
        assert!(j["mrays_per_s"].as_f64().is_some_and(|r| r > 0.0 && r.is_finite()), "{j}");
    }
}

/// `bench --json`'s `passes`: every pass of the frame graph by name, in recording order,
/// each timed; with shadows and occlusion on, their passes come before the forward pass,
/// and the passes of the frame sum to no more than the frame's own timestamps bracket.
#[test]
fn bench_times_every_pass_of_the_frame() {
    let out = run_ok(&["bench", "spheres", "--size", "96x64", "--frames", "4", "--warmup", "1", "--shadows", "on", "--ao", "gtao", "--json"]);
    let report: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    let passes = report["passes"].as_array().unwrap_or_else(|| panic!("no passes: {report}"));
    let names: Vec<&str> = passes.iter().map(|p| p["name"].as_str().unwrap_or("")).collect();
    // The shadow pass is "shadows", or by the compute rasterizer (a GPU's default)
    // "shadows clear", "shadows raster" and "shadows tiles": the first of them counts.
    let at = |n: &str| names.iter().position(|&m| m == n || (n == "shadows" && m.starts_with("shadows "))).unwrap_or_else(|| panic!("no pass {n} in {names:?}"));
    assert!(at("shadows") < at("ao prepass") && at("ao prepass") < at("gtao") && at("gtao") < at("forward"), "order {names:?}");
    assert!(!names.contains(&"timestamp"), "the benchmark's own markers are not passes: {names:?}");
    let mut sum = 0.0;
    for p in passes {
        let s = &p["gpu_ms"];
        let (median, min, max) = (s["median"].as_f64().unwrap(), s["min"].as_f64().unwrap(), s["max"].as_f64().unwrap());
        assert!(min >= 0.0 && min <= median && median <= max, "{p}");
        if p["name"] != "display copy" {
            sum += min;
        }
    }
    // The minima of the scene's passes fit inside the slowest frame's pass bracket.
    let frame_max = report["gpu_ms"]["max"].as_f64().unwrap();
    assert!(sum <= frame_max * 1.01 + 0.01, "passes' minima sum to {sum} ms, frame at most {frame_max} ms");
    let without = run_ok(&["bench", "spheres", "--size", "96x64", "--frames", "2", "--warmup", "0", "--shadows", "off", "--ao", "off", "--json"]);
    let report: Value = serde_json::from_slice(&without.stdout).expect("stdout is one JSON object");
    let names: Vec<&str> = report["passes"].as_array().unwrap().iter().map(|p| p["name"].as_str().unwrap_or("")).collect();
    assert!(names.contains(&"forward") && !names.contains(&"shadows") && !names.contains(&"gtao"), "{names:?}");
}
