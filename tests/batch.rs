//! `kagami batch`: scenario files rendered in one process and judged by tolerance presets.
//! The built-in scenes' suite (assets/scenarios/builtin.json) against the goldens that
//! `kagami golden` checks (same frames, so batch must go through render's code path), the
//! book's suite, a changed frame failing every preset, bad scenario files, the reports.

mod common;
use common::*;
use serde_json::Value;

fn write(path: &std::path::Path, text: &str) -> String {
    std::fs::write(path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn the_builtin_suite_matches_the_goldens_in_one_process() {
    let out = scratch("batch-builtin");
    let junit = out.join("junit.xml");
    let suite = repo_path("assets/scenarios/builtin.json");
    let o = run_ok(&["batch", suite.to_str().unwrap(), "--goldens", repo_path("tests/golden").to_str().unwrap(), "--out", out.to_str().unwrap(), "--junit", junit.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(stdout.lines().filter(|l| l.contains(": ok: ")).count(), 8, "{stdout}");
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("tests=\"8\" failures=\"0\" errors=\"0\""), "{xml}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    // Self-contained: actual, golden, difference and FLIP map of each scenario inline.
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), 8 * 4, "images in report.html");
    assert!(!html.contains("src=\"/") && !html.contains("src=\"file:"));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("| spheres-standard-compute | ok |"), "{md}");
    assert!(out.join("spheres-disney.exr").is_file() && out.join("spheres-disney-flip.png").is_file());
}

#[test]
fn the_book_suite_matches_the_goldens() {
    let Some(assets) = kagami::testdata::book_assets_or_skip("the_book_suite_matches_the_goldens") else { return };
    // The shipped suite by name, its models wherever the assets are, its goldens built in.
    let out = scratch("batch-book");
    let o = run_ok(&["batch", "book", "--models", assets.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(stdout.lines().filter(|l| l.contains(": ok: ")).count(), 10, "{stdout}");
}

#[test]
fn the_conformance_suite_renders_and_compares_with_itself() {
    let Some(samples) = kagami::testdata::gltf_samples_or_skip("the_conformance_suite_renders_and_compares_with_itself") else { return };
    let out = scratch("batch-gltf");
    let suite = repo_path("assets/scenarios/gltf-samples.json");
    let goldens = out.join("goldens");
    let (s, m, g, o) = (suite.to_str().unwrap(), samples.to_str().unwrap(), goldens.to_str().unwrap(), out.to_str().unwrap());
    run_ok(&["batch", s, "--models", m, "--goldens", g, "--out", o, "--update"]);
    let again = run_ok(&["batch", s, "--models", m, "--goldens", g, "--out", o]);
    let stdout = String::from_utf8_lossy(&again.stdout);
    assert_eq!(stdout.lines().filter(|l| l.contains(": ok: max 0/255")).count(), 14, "{stdout}");
}

/// A tiny scene, its golden, then the same scene with another light: every preset must
/// pass the first and fail the second.
#[test]
fn a_changed_frame_fails_every_preset() {
    let dir = scratch("batch-presets");
    let goldens = dir.join("goldens");
    let (g, o) = (goldens.to_str().unwrap().to_string(), dir.to_str().unwrap().to_string());
    let scenario = |tolerance: &str, light: &str| {
        format!(r#"{{"tolerance": {tolerance}, "scenarios": [{{"name": "tiny", "model": "sphere", "shading": "lambert", "dimensions": {{"width": 48, "height": 48}}, "lights": [{{"direction": {light}, "color": [3, 3, 3]}}]}}]}}"#)
    };
    let file = write(&dir.join("s.json"), &scenario("\"exact\"", "[0, 0, -1]"));
    run_ok(&["batch", &file, "--goldens", &g, "--out", &o, "--update"]);
    assert!(goldens.join("tiny.png").is_file());
    for preset in ["\"exact\"", "\"renderdiff\"", "\"fidelity\"", "\"flip\"", "\"golden\"", "\"cross-device\"", r#"{"preset": "fidelity", "threshold_db": -40}"#] {
        let same = write(&dir.join("s.json"), &scenario(preset, "[0, 0, -1]"));
        run_ok(&["batch", &same, "--goldens", &g, "--out", &o]);
        let changed = write(&dir.join("s.json"), &scenario(preset, "[1, 0, -1]"));
        let junit = dir.join("j.xml");
        let out = run(&["batch", &changed, "--goldens", &g, "--out", &o, "--junit", junit.to_str().unwrap(), "--validation"]);
        assert_eq!(out.status.code(), Some(4), "preset {preset} let a changed light through");
        assert!(String::from_utf8_lossy(&out.stdout).contains("tiny: FAILED"));
        assert!(std::fs::read_to_string(&junit).unwrap().contains("<failure message=\"tiny: FAILED"));
    }
}

/// `--update` records which device made each golden (devices.json in the goldens
/// folder); a golden made on another device is judged by the cross-device tolerance
/// (lavapipe's goldens on a GPU), one made on this device by the suite's own. A golden
/// with 0.5% of its pixels 10/255 off fails renderdiff (at most 0.1% over 5/255) and
/// passes cross-device (at most 1%, mean at most 1/255): it fails while devices.json
/// names this device and passes, with a note, once it names another.
#[test]
fn goldens_made_on_another_device_are_judged_by_the_cross_device_tolerance() {
    let dir = scratch("batch-golden-devices");
    let goldens = dir.join("goldens");
    let (g, o) = (goldens.to_str().unwrap().to_string(), dir.join("out").to_str().unwrap().to_string());
    let file = write(&dir.join("s.json"), r#"{"scenarios": [{"name": "tiny", "model": "sphere", "shading": "lambert", "dimensions": {"width": 40, "height": 40}}]}"#);
    run_ok(&["batch", &file, "--goldens", &g, "--out", &o, "--update"]);
    let record = goldens.join("devices.json");
    let devices: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&std::fs::read_to_string(&record).expect("devices.json written")).unwrap();
    let this = devices["tiny"].as_str().expect("the device's name").to_string();
    assert!(!this.is_empty());
    // 8 of 1600 pixels (0.5%) moved by 10/255.
    let png = goldens.join("tiny.png");
    let mut img = image::open(&png).unwrap().to_rgba8();
    for i in 0..8u32 {
        let p = img.get_pixel_mut(5 + 3 * i, 20);
        p[0] = if p[0] > 127 { p[0] - 10 } else { p[0] + 10 };
    }
    img.save(&png).unwrap();
    let out = run(&["batch", &file, "--goldens", &g, "--out", &o, "--validation"]);
    assert_eq!(out.status.code(), Some(4), "the moved golden passed on its own device");
    std::fs::write(&record, serde_json::json!({"tiny": "Another GPU 9000"}).to_string()).unwrap();
    let out = run(&["batch", &file, "--goldens", &g, "--out", &o, "--validation"]);
    assert_eq!(out.status.code(), Some(0), "a golden from another device was not judged cross-device");
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("[cross-device:") && stderr.contains("were made on Another GPU 9000"), "{stdout}\n{stderr}");
    // A record that is not a name-to-device object is bad input, naming the file.
    std::fs::write(&record, r#"{"tiny": 3}"#).unwrap();
    let out = run(&["batch", &file, "--goldens", &g, "--out", &o]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("devices.json"));
}

#[test]
fn bad_scenario_files_exit_2_naming_the_scenario_and_field() {
    let dir = scratch("batch-bad");
    let expect = |text: &str, needles: &[&str]| {
        let f = write(&dir.join("s.json"), text);
        let out = run(&["batch", &f, "--out", dir.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{text}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        for n in needles {
            assert!(stderr.contains(n), "{text}: message lacks '{n}': {stderr}");
        }
    };
    expect(r#"{"scenarios": [{"name": "a", "model": "sphere", "fov": 40}]}"#, &["s.json", "unknown field `fov`"]);
    expect(r#"{"scenarios": [{"name": "sky", "model": "sphere", "lighting": "sky.hdr"}]}"#, &["scenario 'sky'", "sky.hdr"]);
    expect(r#"{"scenarios": [{"name": "m", "model": "sphere", "shading": "phong"}]}"#, &["scenario 'm'", "phong"]);
    expect(r#"{"scenarios": [{"name": "t", "model": "sphere", "tolerance": "psnr"}]}"#, &["scenario 't'", "psnr"]);
    expect(r#"{"scenarios": [{"name": "d", "model": "sphere"}, {"name": "d", "model": "spheres"}]}"#, &["two scenarios are named 'd'"]);
    expect(r#"{"scenarios": [{"name": "x", "model": "missing.glb"}]}"#, &["missing.glb"]);
}

/// The orbit camera's convention by a closed form: theta 90 (about +Y from +Z), phi 90
/// (from +Y), radius 3 about the origin is the eye at (3, 0, 0).
#[test]
fn orbit_places_the_eye_by_the_render_fidelity_convention() {
    let dir = scratch("orbit");
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    run_ok(&["render", "sphere", "--size", "32x32", "--orbit", "90,90,3", "--look-at", "0,0,0", "--out", a.to_str().unwrap()]);
    run_ok(&["render", "sphere", "--size", "32x32", "--camera", "eye=3,0,0,target=0,0,0", "--out", b.to_str().unwrap()]);
    let (ia, ib) = (image::open(&a).unwrap().to_rgba8(), image::open(&b).unwrap().to_rgba8());
    assert_eq!(ia.as_raw(), ib.as_raw(), "orbit 90,90,3 is not the eye at +X");
    // A missing component keeps the scene's own: the sphere's camera is at (0, 0, 3),
    // phi 90 and radius 3, so theta 90 alone is the same eye.
    let c = dir.join("c.png");
    run_ok(&["render", "sphere", "--size", "32x32", "--orbit", "90,,", "--out", c.to_str().unwrap()]);
    assert_eq!(image::open(&c).unwrap().to_rgba8().as_raw(), ia.as_raw(), "orbit 90,, did not keep the scene's phi and radius");
    // And it is not the default view (the sphere's light comes from one side).
    run_ok(&["render", "sphere", "--size", "32x32", "--out", b.to_str().unwrap()]);
    assert_ne!(ia.as_raw(), image::open(&b).unwrap().to_rgba8().as_raw());
}

/// The suites kagami ships are embedded: `kagami batch builtin` needs no file path.
#[test]
fn a_shipped_suite_runs_by_name() {
    let out = scratch("batch-named");
    let o = run_ok(&["batch", "builtin", "--filter", "lambert", "--goldens", repo_path("tests/golden").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    // The forward case bitwise on the goldens' device (lavapipe; elsewhere within the
    // cross-device tolerance); the visibility buffer's (`-compute`) within its tolerance.
    let exact = if stdout.contains("on llvmpipe") { ": ok: max 0/255" } else { ": ok: max" };
    assert_eq!(stdout.lines().filter(|l| l.starts_with("spheres-lambert:") && l.contains(exact)).count(), 1, "{stdout}");
    assert_eq!(stdout.lines().filter(|l| l.starts_with("spheres-lambert-compute") && l.contains(": ok: max")).count(), 1, "{stdout}");
    let o = run(&["batch", "no-such-suite"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("builtin, book, gltf-samples"));
}

/// Scenarios that differ in their camera alone share one renderer: their frames equal the
/// frames of the same scenarios each rendered by a batch of its own (a fresh renderer), and
/// the same camera twice gives the same bytes.
#[test]
fn a_reused_renderer_draws_what_a_fresh_one_draws() {
    let dir = scratch("batch-reuse");
    let scenario = |name: &str, theta: u32| format!(r#"{{"name": "{name}", "model": "spheres", "dimensions": {{"width": 96, "height": 64}}, "orbit": {{"theta": {theta}}}}}"#);
    let all = write(&dir.join("all.json"), &format!(r#"{{"scenarios": [{}, {}, {}]}}"#, scenario("a", 0), scenario("b", 70), scenario("a2", 0)));
    let one = write(&dir.join("one.json"), &format!(r#"{{"scenarios": [{}]}}"#, scenario("b", 70)));
    let (d_all, d_one) = (dir.join("all"), dir.join("one"));
    for (file, out) in [(&all, &d_all), (&one, &d_one)] {
        run_ok(&["batch", file, "--update", "--goldens", dir.join("goldens").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    }
    let png = |d: &std::path::Path, n: &str| image::open(d.join(format!("{n}.png"))).unwrap().to_rgba8().into_raw();
    let exr = |d: &std::path::Path, n: &str| std::fs::read(d.join(format!("{n}.exr"))).unwrap();
    assert_ne!(png(&d_all, "a"), png(&d_all, "b"), "the orbit changed nothing");
    assert_eq!(png(&d_all, "a"), png(&d_all, "a2"));
    assert_eq!(png(&d_all, "b"), png(&d_one, "b"), "the reused renderer's frame differs from a fresh one's");
    assert_eq!(exr(&d_all, "b"), exr(&d_one, "b"));
}

/// Scenarios that share a model but differ in more than the camera share the renderer's
/// pipelines and the uploaded textures: the second uploads none and builds no pipeline
/// the first built, and each frame equals what a batch of that scenario alone renders.
#[test]
fn scenarios_share_pipelines_and_textures_and_draw_what_they_draw_alone() {
    let dir = scratch("batch-share");
    let paths = kagami::scene::gltf::testgen::write_test_scenes(&dir).expect("test scenes written");
    let model = paths[0].to_str().unwrap().replace('\\', "/");
    let scenario = |name: &str, size: &str| format!(r#"{{"name": "{name}", "model": "{model}", "dimensions": {size}, "lighting": "none"}}"#);
    let (small, large) = (r#"{"width": 64, "height": 48}"#, r#"{"width": 96, "height": 64}"#);
    let both = write(&dir.join("both.json"), &format!(r#"{{"tolerance": "exact", "scenarios": [{}, {}]}}"#, scenario("first", small), scenario("second", large)));
    let goldens = dir.join("goldens");
    let (g, o) = (goldens.to_str().unwrap(), dir.join("out").to_str().unwrap().to_string());
    let out = run_ok(&["batch", &both, "--goldens", g, "--out", &o, "--update"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().find(|l| l.starts_with("shared across scenarios")).unwrap_or_else(|| panic!("no sharing line: {stdout}"));
    // Two renderers, the second finding every pipeline and texture of the first.
    assert!(line.contains("2 renderer(s)"), "{line}");
    let reused: usize = line.split(", ").find_map(|p| p.strip_suffix(" reused from earlier scenarios")).and_then(|p| p.split_whitespace().next()).and_then(|n| n.parse().ok()).expect("a reuse count");
    assert!(reused > 0, "nothing reused: {line}");
    // Each scenario alone, a fresh renderer and upload: the same frame, bit for bit.
    for (name, size) in [("first", small), ("second", large)] {
        let alone = write(&dir.join(format!("{name}.json")), &format!(r#"{{"tolerance": "exact", "scenarios": [{}]}}"#, scenario(name, size)));
        let out = run_ok(&["batch", &alone, "--goldens", g, "--out", &o]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains(&format!("{name}: ok")), "{name} alone differs from {name} after sharing: {stdout}");
    }
}

/// `batch --exr`: f32 writes the frame's values as 32-bit floats, half as 16-bit floats
/// (batch renders into an f16 target, so the values are the same), none no EXR at all; the
/// PNGs are the same bytes in all three.
#[test]
fn batch_exr_f32_half_or_none() {
    let dir = scratch("batch-exr");
    let file = write(&dir.join("s.json"), r#"{"scenarios": [{"name": "s", "model": "spheres", "dimensions": {"width": 96, "height": 64}}]}"#);
    let mut pngs = Vec::new();
    for mode in ["f32", "half", "none"] {
        let out = dir.join(mode);
        run_ok(&["batch", &file, "--update", "--exr", mode, "--goldens", dir.join(format!("goldens-{mode}")).to_str().unwrap(), "--out", out.to_str().unwrap()]);
        pngs.push(std::fs::read(out.join("s.png")).unwrap());
        assert_eq!(out.join("s.exr").is_file(), mode != "none", "--exr {mode}");
    }
    assert!(pngs.windows(2).all(|w| w[0] == w[1]), "the PNG depends on --exr");
    let channel_types = |mode: &str| {
        let meta = exr::meta::MetaData::read_from_file(dir.join(mode).join("s.exr"), false).unwrap();
        meta.headers[0].channels.list.iter().map(|c| c.sample_type).collect::<Vec<_>>()
    };
    assert!(channel_types("f32").iter().all(|t| *t == exr::meta::attribute::SampleType::F32));
    assert!(channel_types("half").iter().all(|t| *t == exr::meta::attribute::SampleType::F16));
    let full = read_exr(&dir.join("f32").join("s.exr"));
    let half = read_exr(&dir.join("half").join("s.exr"));
    assert!(full.rgba.iter().any(|v| *v > 0.0), "a black frame");
    assert!(full.rgba.iter().zip(&half.rgba).all(|(f, h)| f.to_bits() == h.to_bits()), "the half EXR's values differ from the f16 frame's");
    let err = run(&["batch", &file, "--exr", "f64", "--out", dir.join("x").to_str().unwrap()]);
    assert_eq!(err.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&err.stderr).contains("'f64' is not f32, half or none"), "{}", String::from_utf8_lossy(&err.stderr));
}

/// The render loop draws the next scenario into the other display slot while the workers
/// read the last one out: eight scenarios sharing one renderer (orbit steps) give the
/// frames that the same scenarios give each in a renderer of its own (a scenario of
/// another scene between each pair forces a new one), PNG and EXR byte for byte.
#[test]
fn frames_read_while_the_next_renders_equal_frames_drawn_alone() {
    let dir = scratch("batch-slots");
    let scenario = |name: String, model: &str, theta: u32| format!(r#"{{"name": "{name}", "model": "{model}", "dimensions": {{"width": 64, "height": 48}}, "orbit": {{"theta": {theta}}}}}"#);
    let shared: Vec<String> = (0..8).map(|i| scenario(format!("s{i}"), "spheres", 45 * i)).collect();
    let mut alone = Vec::new();
    for i in 0..8 {
        alone.push(scenario(format!("s{i}"), "spheres", 45 * i));
        alone.push(scenario(format!("x{i}"), "sphere", 0));
    }
    let files = [("shared", shared), ("alone", alone)].map(|(name, list)| (name, write(&dir.join(format!("{name}.json")), &format!(r#"{{"scenarios": [{}]}}"#, list.join(", ")))));
    for (name, file) in &files {
        let stdout = run_ok(&["batch", file, "--update", "--goldens", dir.join(format!("goldens-{name}")).to_str().unwrap(), "--out", dir.join(name).to_str().unwrap()]).stdout;
        if *name == "shared" {
            assert!(String::from_utf8_lossy(&stdout).contains("1 renderer(s)"), "the eight scenarios did not share one renderer: {}", String::from_utf8_lossy(&stdout));
        }
    }
    let read = |d: &str, n: &str, ext: &str| std::fs::read(dir.join(d).join(format!("{n}.{ext}"))).unwrap();
    for i in 0..8 {
        let n = format!("s{i}");
        assert_eq!(read("shared", &n, "png"), read("alone", &n, "png"), "{n}: PNG");
        assert_eq!(read("shared", &n, "exr"), read("alone", &n, "exr"), "{n}: EXR");
    }
    assert_ne!(read("shared", "s0", "png"), read("shared", "s1", "png"), "the orbit changed nothing");
}

/// A scenario with `"integrator": "path"` is path-traced (its `spp`, `maxBounces` and `seed`
/// as `render`'s flags): the frame `render --integrator path` makes with the same flags,
/// bit for bit, judged against its golden like any other.
#[test]
fn a_path_traced_scenario_renders_what_render_does() {
    let dir = scratch("batch-path");
    let scenario = r#"{"name": "traced", "model": "sphere", "dimensions": {"width": 32, "height": 32}, "integrator": "path", "spp": 4, "maxBounces": 3, "seed": 5}"#;
    let file = write(&dir.join("p.json"), &format!(r#"{{"tolerance": "exact", "scenarios": [{scenario}]}}"#));
    let goldens = dir.join("goldens");
    let (g, o) = (goldens.to_str().unwrap(), dir.join("out").to_str().unwrap().to_string());
    run_ok(&["batch", &file, "--goldens", g, "--out", &o, "--update"]);
    let alone = dir.join("alone.png");
    run_ok(&["render", "sphere", "--size", "32x32", "--integrator", "path", "--spp", "4", "--max-bounces", "3", "--seed", "5", "--out", alone.to_str().unwrap()]);
    let golden = image::open(goldens.join("traced.png")).expect("the golden batch wrote").to_rgba8();
    let rendered = image::open(&alone).expect("render's PNG").to_rgba8();
    // RGB: render's PNG is opaque, batch's keeps the coverage in alpha on a transparent background.
    let rgb = |img: &image::RgbaImage| img.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect::<Vec<u8>>();
    assert!(rgb(&golden) == rgb(&rendered), "batch's path-traced frame differs from render's");
    // A second run is judged against that golden: the same seed, the same frame.
    let out = run_ok(&["batch", &file, "--goldens", g, "--out", &o]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("traced: ok"), "the path-traced scenario does not match its golden");
}

/// `batch --reference path=SPP`: each raster scenario is also path-traced (cached by
/// content), and its "raster vs path" FLIP and fidelity reach report.md, results.json and
/// the JUnit properties; information only, unless the scenario sets "pathTolerance".
#[test]
fn batch_reports_raster_against_the_path_tracer() {
    let dir = scratch("batch-vs-path");
    let one = |name: &str, extra: &str| format!(r#"{{"name": "{name}", "model": "sphere", "dimensions": {{"width": 32, "height": 32}}{extra}}}"#);
    let file = write(&dir.join("s.json"), &format!(r#"{{"scenarios": [{}, {}]}}"#, one("info", ""), one("strict", r#", "pathTolerance": 0.0"#)));
    let goldens = dir.join("goldens");
    let (g, o) = (goldens.to_str().unwrap(), dir.join("out"));
    let junit = dir.join("junit.xml");
    run_ok(&["batch", &file, "--goldens", g, "--out", o.to_str().unwrap(), "--update"]);
    let args = ["batch", &file, "--goldens", g, "--out", o.to_str().unwrap(), "--reference", "path=4", "--junit", junit.to_str().unwrap()];
    let first = run(&args);
    assert_eq!(first.status.code(), Some(kagami::cli::batch_report::EXIT_SOME_FAILED as i32), "the scenario with pathTolerance 0 must fail: {}", String::from_utf8_lossy(&first.stdout));
    let md = std::fs::read_to_string(o.join("report.md")).expect("report.md");
    assert!(md.contains("raster vs path (4 spp"), "report.md has no raster-vs-path measure:\n{md}");
    let xml = std::fs::read_to_string(&junit).expect("junit");
    assert!(xml.contains("raster_vs_path_flip"), "no JUnit property:\n{xml}");
    let results: Value = serde_json::from_str(&std::fs::read_to_string(o.join("results.json")).expect("results.json")).expect("JSON");
    let rec = |name: &str| results["scenarios"].as_array().unwrap().iter().find(|r| r["name"] == name).cloned().expect("scenario");
    let info = rec("info");
    assert_eq!(info["passed"], true, "a scenario without pathTolerance passes: {info}");
    let flip = info["vs_path"]["flip_mean"].as_f64().expect("flip");
    assert!(flip > 0.0 && flip < 0.5, "raster against path FLIP {flip}");
    assert_eq!(info["vs_path"]["cached"], false);
    assert_eq!(rec("strict")["passed"], false);
    // Again: the path-traced frames come from the cache.
    let _ = run(&args);
    let results: Value = serde_json::from_str(&std::fs::read_to_string(o.join("results.json")).expect("results.json")).expect("JSON");
    let again = results["scenarios"].as_array().unwrap().iter().find(|r| r["name"] == "info").cloned().expect("info");
    assert_eq!(again["vs_path"]["cached"], true, "the second run traced again: {again}");
    assert_eq!(again["vs_path"]["flip_mean"].as_f64(), Some(flip), "the cached reference gives another measure");
}
