//! The harness a CI team relies on (issue 24): negative values on the command line and
//! in scenario files, +Y-up orbits, strict mode, shipped suites that pass from a copy of
//! the binary, a default tolerance that catches a changed light, the sky's alpha,
//! `--ibl-size` limits, output paths checked first, shards joined by `batch-report`.
//! Each test fails without its fix.

mod common;
use common::gltf_builder::Gltf;
use common::*;
use serde_json::json;
use std::path::Path;

fn write(path: &Path, text: &str) -> String {
    std::fs::write(path, text).unwrap();
    path.to_str().unwrap().to_string()
}

fn png(path: &Path) -> image::RgbaImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgba8()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `--orbit -30,70,` used to abort ("unexpected argument '-3' found"): negative values
/// parse as values, and mean what the `--flag=value` form means.
#[test]
fn negative_values_parse_on_the_command_line() {
    let dir = scratch("harness-negative");
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    let common = ["render", "spheres", "--size", "48x32", "--tessellation", "8"];
    let spaced = ["--orbit", "-30,70,", "--look-at", "-0.5,0,0", "--env-rotation", "-90", "--light", "dir=-1,-1,-1,color=2", "--ambient", "0.1"];
    let joined = ["--orbit=-30,70,", "--look-at=-0.5,0,0", "--env-rotation=-90", "--light=dir=-1,-1,-1,color=2", "--ambient=0.1"];
    run_ok(&[&common[..], &spaced, &["--out", a.to_str().unwrap()]].concat());
    run_ok(&[&common[..], &joined, &["--out", b.to_str().unwrap()]].concat());
    assert_eq!(png(&a).as_raw(), png(&b).as_raw(), "the spaced and the --flag=value forms differ");
    // A value out of its range is still refused by its own rule, not by clap's flag rule.
    let o = run(&["render", "--env-intensity", "-1", "--size", "8x8", "--out", dir.join("c.png").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--env-intensity -1") && !stderr(&o).contains("unexpected argument"), "{}", stderr(&o));
}

/// A scenario with a negative theta and target used to abort the whole batch (exit 2):
/// it renders, and equals `render` with the same values.
#[test]
fn negative_values_in_a_scenario_file() {
    let dir = scratch("harness-negative-scenario");
    let file = write(
        &dir.join("s.json"),
        r#"{"scenarios": [{"name": "neg", "model": "spheres", "dimensions": {"width": 48, "height": 32},
             "orbit": {"theta": -30, "phi": 70}, "target": {"x": -0.5, "y": 0, "z": 0},
             "lights": [{"direction": [-1, -1, -1], "color": [2, 2, 2]}]}]}"#,
    );
    run_ok(&["batch", &file, "--update", "--goldens", dir.join("g").to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()]);
    let r = dir.join("r.png");
    run_ok(&["render", "spheres", "--size", "48x32", "--orbit=-30,70,", "--look-at=-0.5,0,0", "--light=dir=-1,-1,-1,color=2", "--out", r.to_str().unwrap()]);
    // The batch PNG has the same colours (its alpha is 255 too: the studio sky is drawn).
    assert_eq!(png(&dir.join("out/neg.png")).as_raw(), png(&r).as_raw());
}

/// A flat model is framed from above with up = −Z; a turntable (`--orbit θ,75,`) must
/// still stand it on the ground, +Y up: a post standing on a floor shows above the floor
/// at every θ (before, θ 90 showed it on its side and 180 upside down).
#[test]
fn orbits_are_y_up_even_for_a_model_framed_from_above() {
    let dir = scratch("harness-turntable");
    let mut g = Gltf::default();
    let unlit = |rgb: [f32; 3]| json!({"pbrMetallicRoughness": {"baseColorFactor": [rgb[0], rgb[1], rgb[2], 1.0]}, "doubleSided": true, "extensions": {"KHR_materials_unlit": {}}});
    let (red, green) = (g.material(unlit([1.0, 0.0, 0.0])), g.material(unlit([0.0, 1.0, 0.0])));
    // The floor: a 4x4 quad turned from facing +Z to facing +Y (a −90° turn about X).
    g.quad((-2.0, -2.0, 2.0, 2.0), 0.0, red, &[]);
    let h = std::f32::consts::FRAC_1_SQRT_2;
    *g.nodes.last_mut().unwrap() = json!({"mesh": 0, "rotation": [-h, 0.0, 0.0, h]});
    // The post: two crossed quads 0.2 wide and 1 high, seen from every side.
    g.quad((-0.1, 0.0, 0.1, 1.0), 0.0, green, &[]);
    g.quad((-0.1, 0.0, 0.1, 1.0), 0.0, green, &[]);
    *g.nodes.last_mut().unwrap() = json!({"mesh": 2, "rotation": [0.0, h, 0.0, h]});
    g.extensions_used.push("KHR_materials_unlit".into());
    let model = dir.join("floor.gltf");
    g.write(&model);
    for theta in [0, 90, 180, 270] {
        let out = dir.join(format!("t{theta}.png"));
        let orbit = format!("--orbit={theta},75,");
        run_ok(&["render", model.to_str().unwrap(), "--size", "96x96", "--env", "none", &orbit, "--out", out.to_str().unwrap()]);
        let img = png(&out);
        let mean_y = |pred: &dyn Fn(&image::Rgba<u8>) -> bool| {
            let ys: Vec<f64> = img.enumerate_pixels().filter(|(_, _, p)| pred(p)).map(|(_, y, _)| y as f64).collect();
            assert!(ys.len() > 20, "theta {theta}: too few pixels of one colour ({})", ys.len());
            ys.iter().sum::<f64>() / ys.len() as f64
        };
        let floor = mean_y(&|p| p[0] > 200 && p[1] < 50);
        let post = mean_y(&|p| p[1] > 200 && p[0] < 50);
        // Image rows grow downwards: the post stands above the floor's middle.
        assert!(post < floor - 5.0, "theta {theta}: the post (mean row {post:.1}) is not above the floor (mean row {floor:.1}): the camera is rolled");
    }
}

/// A glTF whose base colour texture file is missing: a warning (and exit 0) for a viewer,
/// a failure with `--strict`.
fn model_with_a_missing_texture(dir: &Path) -> String {
    let mut g = Gltf::default();
    g.images.push(json!({"uri": "no-such-texture.png"}));
    g.textures.push(json!({"source": 0}));
    let m = g.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}));
    g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, m, &[]);
    let path = dir.join("missing-texture.gltf");
    g.write(&path);
    path.to_str().unwrap().to_string()
}

#[test]
fn strict_turns_warnings_into_failures() {
    let dir = scratch("harness-strict");
    let model = model_with_a_missing_texture(&dir);
    let out = dir.join("f.png");
    let args = ["render", model.as_str(), "--size", "32x32", "--out", out.to_str().unwrap(), "--validation"];
    let o = run(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning") && stderr(&o).contains("no-such-texture.png"), "{}", stderr(&o));
    let o = run(&[&args[..], &["--strict"]].concat());
    assert_eq!(o.status.code(), Some(2), "--strict let a missing texture through: {}", stderr(&o));
    assert!(stderr(&o).contains("--strict") && stderr(&o).contains("no-such-texture.png"), "{}", stderr(&o));
    // The frame is still written, for whoever looks into the failure.
    assert!(out.is_file());

    // In a batch: a strict scenario fails with the warning in the reports; the same model in
    // a second scenario prints its warning once in all.
    let scenario = |name: &str, strict: bool| format!(r#"{{"name": "{name}", "model": "{model}", "dimensions": {{"width": 32, "height": 32}}, "strict": {strict}}}"#);
    let (g, o_dir, junit) = (dir.join("g"), dir.join("out"), dir.join("j.xml"));
    // The goldens, made leniently (a strict --update fails too: its golden would hold the fallback).
    let file = write(&dir.join("s.json"), &format!(r#"{{"scenarios": [{}, {}]}}"#, scenario("lenient", false), scenario("strict", false)));
    run_ok(&["batch", &file, "--update", "--goldens", g.to_str().unwrap(), "--out", o_dir.to_str().unwrap()]);
    let file = write(&dir.join("s.json"), &format!(r#"{{"scenarios": [{}, {}]}}"#, scenario("lenient", false), scenario("strict", true)));
    let o = run(&["batch", &file, "--goldens", g.to_str().unwrap(), "--out", o_dir.to_str().unwrap(), "--junit", junit.to_str().unwrap(), "--validation"]);
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.lines().any(|l| l.starts_with("lenient: ok")), "{stdout}");
    assert!(stdout.lines().any(|l| l.starts_with("strict: FAILED") && l.contains("no-such-texture.png")), "{stdout}");
    assert_eq!(stderr(&o).lines().filter(|l| l.contains("kagami: warning:") && l.contains("no-such-texture")).count(), 1, "the repeated warning printed more than once: {}", stderr(&o));
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("failures=\"1\"") && xml.contains("<system-err>") && xml.contains("no-such-texture.png"), "{xml}");
    let md = std::fs::read_to_string(o_dir.join("report.md")).unwrap();
    assert!(md.contains("| strict | FAILED |") && md.contains("failures under strict"), "{md}");
    // --strict on the command line makes the lenient one strict too, but a scenario's own
    // "strict": false wins.
    let o = run(&["batch", &file, "--strict", "--goldens", g.to_str().unwrap(), "--out", o_dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.lines().any(|l| l.starts_with("lenient: ok")), "{stdout}");
}

/// The shipped suites pass out of the box with their built-in goldens, from a copy of the
/// binary in an empty folder; `--update` never writes into the checkout.
#[test]
fn shipped_suites_pass_from_a_copy_of_the_binary() {
    let dir = scratch("harness-shipped");
    let bin = dir.join("kagami");
    std::fs::copy(std::env::var_os("KAGAMI_BIN").unwrap_or_else(|| env!("CARGO_BIN_EXE_kagami").into()), &bin).unwrap();
    let run_here = |args: &[&str]| {
        let o = std::process::Command::new(&bin).args(args).arg("--validation").current_dir(&dir).output().unwrap();
        eprintln!("$ kagami {}\n{}\n{}", args.join(" "), String::from_utf8_lossy(&o.stdout), stderr(&o));
        o
    };
    let o = run_here(&["batch", "builtin", "--filter", "standard", "--out", "out-builtin"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().filter(|l| l.contains(": ok: ")).count(), 2);
    // Its golden is copied beside the frame for the report.
    assert!(dir.join("out-builtin/spheres-standard-golden.png").is_file());
    if let Some(samples) = kagami::testdata::gltf_samples_or_skip("shipped_suites_pass_from_a_copy_of_the_binary") {
        let o = run_here(&["batch", "gltf-samples", "--models", samples.to_str().unwrap(), "--out", "out-gltf"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert_eq!(String::from_utf8_lossy(&o.stdout).lines().filter(|l| l.contains(": ok: ")).count(), 14);
    }
    let o = run_here(&["batch", "builtin", "--update", "--out", "out-update"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--update writes goldens only where --goldens"), "{}", stderr(&o));
    let o = run_here(&["batch", "gltf-samples", "--models", dir.to_str().unwrap(), "--out", "out-missing"]);
    assert_eq!(o.status.code(), Some(2), "models missing from --models must be an error: {}", stderr(&o));
}

/// The shipped conformance suite's default tolerance must catch an added warm light
/// (under `fidelity`, −22 dB, such a change passed).
#[test]
fn the_shipped_suite_catches_a_changed_light() {
    let Some(samples) = kagami::testdata::gltf_samples_or_skip("the_shipped_suite_catches_a_changed_light") else { return };
    let dir = scratch("harness-changed-light");
    let mut suite: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(repo_path("assets/scenarios/gltf-samples.json")).unwrap()).unwrap();
    let scenarios = suite["scenarios"].as_array_mut().unwrap();
    scenarios.retain(|s| s["name"] == "SheenCloth");
    assert_eq!(scenarios.len(), 1);
    let (m, g, o) = (samples.to_str().unwrap().to_string(), repo_path("assets/scenarios/goldens/gltf-samples"), dir.join("out"));
    let args = |f: &str| vec!["batch".to_string(), f.to_string(), "--models".into(), m.clone(), "--goldens".into(), g.to_str().unwrap().into(), "--out".into(), o.to_str().unwrap().into()];
    let same = write(&dir.join("same.json"), &suite.to_string());
    run_ok(&args(&same).iter().map(String::as_str).collect::<Vec<_>>());
    suite["scenarios"][0]["lights"] = json!([{"direction": [-1, -1, -1], "color": [1.0, 0.6, 0.3]}]);
    let changed = write(&dir.join("changed.json"), &suite.to_string());
    let out = run(&args(&changed).iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(out.status.code(), Some(4), "an added warm light passed the shipped suite's tolerance: {}", String::from_utf8_lossy(&out.stdout));
}

/// `renderSkybox: true` draws the sky: alpha 1 there (viewers and report.html show it);
/// false leaves the background transparent.
#[test]
fn a_drawn_sky_is_opaque() {
    let dir = scratch("harness-skybox");
    let scenario = |name: &str, sky: bool| format!(r#"{{"name": "{name}", "model": "sphere", "lighting": "studio", "renderSkybox": {sky}, "dimensions": {{"width": 32, "height": 32}}}}"#);
    let file = write(&dir.join("s.json"), &format!(r#"{{"scenarios": [{}, {}]}}"#, scenario("sky", true), scenario("bare", false)));
    run_ok(&["batch", &file, "--update", "--goldens", dir.join("g").to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()]);
    let sky = png(&dir.join("out/sky.png"));
    assert!(sky.pixels().all(|p| p[3] == 255), "the sky's pixels are not opaque");
    let bare = png(&dir.join("out/bare.png"));
    assert_eq!(bare.get_pixel(0, 0)[3], 0, "the transparent background is not transparent");
    assert_eq!(bare.get_pixel(16, 16)[3], 255, "the sphere is not covered");
}

#[test]
fn ibl_size_is_a_power_of_two_under_the_cap() {
    for (size, needle) in [("100", "not a power of two (the cube's mips halve it): use 64 or 128"), ("3000", "at most 1024"), ("4096", "MB"), ("0", "at least 1")] {
        let o = run(&["render", "--ibl-size", size, "--size", "8x8"]);
        assert_eq!(o.status.code(), Some(2), "--ibl-size {size}");
        assert!(stderr(&o).contains(needle), "--ibl-size {size}: {}", stderr(&o));
    }
}

/// An output that cannot be written is found before any Vulkan work (here there is no
/// driver at all, so reaching Vulkan would give another message), with its path.
#[test]
fn unwritable_outputs_fail_first_with_their_path() {
    let no_driver = [("VK_ICD_FILENAMES", "/nonexistent/icd.json"), ("VK_DRIVER_FILES", "/nonexistent/icd.json")];
    let o = kagami().args(["render", "--size", "8x8", "--out", "/proc/kagami-frame.png"]).envs(no_driver).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("/proc/kagami-frame.png") && stderr(&o).contains("cannot be written"), "{}", stderr(&o));
    let dir = scratch("harness-out-file");
    let file = dir.join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let o = run(&["batch", "builtin", "--out", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("is a file") && stderr(&o).contains("give a folder"), "{}", stderr(&o));
    // An existing, writable output is left as it was by the check.
    let existing = dir.join("keep.png");
    std::fs::write(&existing, b"old").unwrap();
    let o = kagami().args(["render", "--size", "8x8", "--out", existing.to_str().unwrap()]).envs(no_driver).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(std::fs::read(&existing).unwrap(), b"old");
}

/// `--shard K/N` splits a suite; `batch-report` joins the shards into one report and one
/// JUnit file, and exits as one run over all of them would.
#[test]
fn shards_run_apart_and_join_in_one_report() {
    let dir = scratch("harness-shards");
    let scenario = |name: &str, theta: i32| format!(r#"{{"name": "{name}", "model": "sphere", "shading": "lambert", "dimensions": {{"width": 24, "height": 24}}, "orbit": {{"theta": {theta}}}}}"#);
    let names = ["c", "a", "e", "b", "d"];
    let list: Vec<String> = names.iter().enumerate().map(|(i, n)| scenario(n, i as i32 * 40 - 60)).collect();
    let file = write(&dir.join("s.json"), &format!(r#"{{"scenarios": [{}]}}"#, list.join(", ")));
    let g = dir.join("g");
    run_ok(&["batch", &file, "--update", "--goldens", g.to_str().unwrap(), "--out", dir.join("all").to_str().unwrap()]);
    let mut seen = Vec::new();
    for k in 1..=2 {
        let out = dir.join(format!("shard{k}"));
        let o = run_ok(&["batch", &file, "--shard", &format!("{k}/2"), "--goldens", g.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let stdout = String::from_utf8_lossy(&o.stdout);
        let ran: Vec<String> = stdout.lines().filter_map(|l| l.split_once(": ok: ").map(|(n, _)| n.to_string())).collect();
        // Name order a b c d e: shard 1 runs a, c, e; shard 2 b, d.
        assert_eq!(ran.len(), if k == 1 { 3 } else { 2 }, "{stdout}");
        seen.extend(ran);
    }
    seen.sort();
    assert_eq!(seen, ["a", "b", "c", "d", "e"]);
    let (merged, junit) = (dir.join("merged"), dir.join("junit.xml"));
    let o = run(&["batch-report", dir.join("shard1").to_str().unwrap(), dir.join("shard2").to_str().unwrap(), "--out", merged.to_str().unwrap(), "--junit", junit.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("tests=\"5\" failures=\"0\" errors=\"0\""), "{xml}");
    let html = std::fs::read_to_string(merged.join("report.html")).unwrap();
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), 5 * 4, "the joined report lost images");
    // A failure in one shard fails the join.
    std::fs::copy(dir.join("all/a.png"), g.join("b.png")).unwrap();
    let o = run(&["batch", &file, "--shard", "2/2", "--goldens", g.to_str().unwrap(), "--out", dir.join("shard2").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(4));
    let o = run(&["batch-report", dir.join("shard1").to_str().unwrap(), dir.join("shard2").to_str().unwrap(), "--out", merged.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 scenario(s) failed: b"), "{}", stderr(&o));
    // The same shard twice is an error, not a double count.
    let o = run(&["batch-report", dir.join("shard1").to_str().unwrap(), dir.join("shard1").to_str().unwrap(), "--out", merged.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}
