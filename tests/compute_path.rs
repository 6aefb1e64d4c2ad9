//! The compute-shaded path (`--path compute`): the G-buffer pass and the compute shading
//! pass draw the forward pass's frame (EXR, value by value), `--stats` shows the G-buffer
//! and the pipelines built for it, `kagami bench` times both passes, and MSAA is refused.

mod common;
use common::*;
use serde_json::Value;

/// Not a multiple of the 8×8 shading tiles in either direction: the edge tiles, which
/// reach past the frame, must write nothing outside it and miss no pixel inside.
const SIZE: &str = "321x179";

fn render(dir: &std::path::Path, name: &str, args: &[&str]) -> (Frame, String) {
    let exr = dir.join(format!("{name}.exr"));
    let png = dir.join(format!("{name}.png"));
    let mut full = vec!["render", "spheres", "--size", SIZE, "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap(), "--stats"];
    // The path's own arithmetic: no environment unless the case asks for one (its
    // texture filtering is compared separately, below).
    if !args.contains(&"--env") {
        full.extend_from_slice(&["--env", "none"]);
    }
    full.extend_from_slice(args);
    let out = run_ok(&full);
    (read_exr(&exr), String::from_utf8_lossy(&out.stdout).into_owned())
}

#[test]
fn compute_path_draws_the_forward_frame_for_every_model() {
    let dir = scratch("compute-path");
    for shading in ["lambert", "simple", "disney", "standard", "frostbite"] {
        let (forward, _) = render(&dir, &format!("{shading}-forward"), &["--shading", shading]);
        let (compute, stats) = render(&dir, &format!("{shading}-compute"), &["--shading", shading, "--path", "compute"]);
        // The comparison means something only if the frame has both geometry and
        // background, and light on the geometry.
        let alphas: Vec<f32> = forward.rgba.chunks_exact(4).map(|p| p[3]).collect();
        assert!(alphas.contains(&1.0) && alphas.contains(&0.0), "{shading}: the frame should have covered and uncovered pixels");
        assert!(forward.rgba.chunks_exact(4).any(|p| p[0] > 0.01), "{shading}: the frame is dark");
        let worst = assert_paths_agree(&forward, &compute, ran_on_lavapipe(&stats), shading);
        eprintln!("{shading}: largest |forward - compute| = {worst:e}");
    }
}

/// Under an environment the shading also filters textures (the prefiltered cube, the DFG
/// table), and lavapipe's fragment and compute stages filter with code that may round
/// the last bit differently (measured: 1 ulp on a few hundred values of the standard
/// model's frame, none for the SH-only book models). So on every device the paths must
/// agree within COMPUTE_PATH_REL, the tolerance other devices already have.
#[test]
fn compute_path_draws_the_forward_frame_under_an_environment() {
    let dir = scratch("compute-path-env");
    for shading in ["lambert", "standard"] {
        let env = ["--shading", shading, "--env", "studio", "--background", "env"];
        let (forward, _) = render(&dir, &format!("{shading}-forward"), &env);
        let mut c = env.to_vec();
        c.extend_from_slice(&["--path", "compute"]);
        let (compute, _) = render(&dir, &format!("{shading}-compute"), &c);
        let worst = assert_paths_agree(&forward, &compute, false, &format!("{shading} under the studio"));
        eprintln!("{shading} under the studio: largest |forward - compute| = {worst:e}");
    }
}

#[test]
fn compute_path_draws_the_forward_frame_with_the_all_features_pipelines() {
    let dir = scratch("compute-path-generic");
    let lights = ["--light", "dir=0,-1,0,color=1", "--light", "dir=1,-1,0,color=0.5", "--light", "dir=0,-1,-1,color=2"];
    let mut args = vec!["--no-specialize"];
    args.extend_from_slice(&lights);
    let (forward, _) = render(&dir, "forward", &args);
    args.extend_from_slice(&["--path", "compute"]);
    let (compute, stats) = render(&dir, "compute", &args);
    assert!(stats.contains("gbuffer standard maps [t0 t1 t2 t3 t4]") && stats.contains("n lights (loop)"), "pipelines not listed: {stats}");
    let lavapipe = ran_on_lavapipe(&stats);
    assert_paths_agree(&forward, &compute, lavapipe, "--no-specialize, 3 lights");
    // The comparison must be able to fail: one light a little brighter.
    args[4] = "dir=1,-1,0,color=0.51";
    let (changed, _) = render(&dir, "changed", &args);
    let caught = std::panic::catch_unwind(|| assert_paths_agree(&forward, &changed, lavapipe, "a changed light"));
    assert!(caught.is_err(), "a frame with a changed light passed as equal");
}

/// The first number in `line` after `after`.
fn number_after(text: &str, after: &str) -> u64 {
    let at = text.find(after).unwrap_or_else(|| panic!("no '{after}' in {text}")) + after.len();
    text[at..].trim_start().split(|c: char| !c.is_ascii_digit()).next().and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("no number after '{after}' in {text}"))
}

#[test]
fn stats_name_the_path_its_pipelines_and_the_gbuffer_memory() {
    let dir = scratch("compute-path-stats");
    let (_, forward) = render(&dir, "forward", &[]);
    let (_, compute) = render(&dir, "compute", &["--path", "compute"]);
    assert!(forward.contains("path:      forward") && !forward.contains("G-buffer:"), "{forward}");
    assert!(compute.contains("path:      compute"), "{compute}");
    // One G-buffer pipeline per material variant of the scene, and one shading pipeline.
    assert!(compute.contains("gbuffer standard maps [t0 t2]") && compute.contains("gbuffer standard maps [t0 t1 t2]"), "{compute}");
    assert!(compute.contains("shade standard/Rgba32f 2 lights (compute, 8x8 groups)"), "{compute}");
    // Four RGBA32F targets: at least 64 bytes a pixel (drivers may pad, never shrink).
    let (w, h) = (321u64, 179u64);
    let gbuffer = number_after(&compute, "of which G-buffer:");
    assert!(gbuffer >= w * h * 64, "G-buffer of {gbuffer} bytes for {w}x{h}");
    // The forward frame creates no G-buffer: the compute frame allocates it on top. Its
    // colour image is a storage image instead of an attachment, which a driver may lay
    // out differently (compression metadata), by less than the image's own 16 B a pixel.
    let allocated = |s: &str| number_after(s, "memory:");
    let colour = w * h * 16;
    assert!(allocated(&compute) + colour >= allocated(&forward) + gbuffer, "forward {} bytes, compute {} bytes, G-buffer {gbuffer}", allocated(&forward), allocated(&compute));
}

fn summary_positive(report: &Value, key: &str) -> f64 {
    let m = report[key]["median"].as_f64().unwrap_or_else(|| panic!("{key} has no median: {report}"));
    assert!(m.is_finite() && m > 0.0, "{key}: {m}");
    m
}

#[test]
fn bench_reports_the_path_and_times_both_passes() {
    let out = run_ok(&["bench", "spheres", "--size", "64x64", "--frames", "3", "--warmup", "1", "--path", "compute", "--json"]);
    let report: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    assert_eq!(report["path"], "compute");
    let total = summary_positive(&report, "gpu_ms");
    let gbuffer = summary_positive(&report, "gpu_gbuffer_ms");
    let shade = summary_positive(&report, "gpu_shade_ms");
    // Per frame gpu_ms is exactly the sum of the two parts (one timestamp between them);
    // medians of sums need not be sums of medians, but each part is at most the whole.
    let max_total = report["gpu_ms"]["max"].as_f64().unwrap();
    assert!(gbuffer <= max_total && shade <= max_total, "parts {gbuffer} + {shade}, whole {total} (max {max_total})");

    let out = run_ok(&["bench", "spheres", "--size", "64x64", "--frames", "1", "--warmup", "0", "--json"]);
    let report: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    assert_eq!(report["path"], "forward");
    assert!(report["gpu_gbuffer_ms"].is_null() && report["gpu_shade_ms"].is_null(), "{report}");

    let out = run_ok(&["bench", "sphere", "--size", "32x32", "--frames", "1", "--warmup", "0", "--path", "compute"]);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("path:     compute") && table.contains("G-buffer pass") && table.contains("compute shading pass"), "{table}");
}

#[test]
fn msaa_with_the_compute_path_is_refused() {
    for command in ["render", "bench"] {
        let out = run(&[command, "sphere", "--size", "16x16", "--path", "compute", "--msaa", "4"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{command}: {stderr}");
        assert!(stderr.contains("--path compute") && stderr.contains("--msaa 4") && !stderr.contains("panicked"), "{command}: {stderr}");
    }
    let out = run(&["render", "--path", "deferred", "--size", "8x8"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("'deferred' is not forward or compute"));
}
