//! Golden images: `kagami golden` re-renders every case of tests/golden/cases.json under
//! validation and compares with the stored PNGs (tolerances are in the manifest).
//! To regenerate after an intended change: `cargo run --release -- golden --update`.

mod common;
use common::*;

#[test]
fn goldens_match() {
    let out_dir = scratch("golden");
    let manifest = repo_path("tests/golden/cases.json");
    let manifest_json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&manifest).unwrap()).unwrap();
    let cases = manifest_json["cases"].as_array().expect("cases.json: {\"tolerance\", \"cases\"}");
    let out = run_ok(&["golden", "--manifest", manifest.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(!stdout.contains("FAILED"), "{stdout}");
    // Every case is judged: ": ok:" on lavapipe (the goldens' device), ": ok (cross-device):"
    // elsewhere. A case skipped for missing assets is reported as a skip (a failure under CI).
    let ok = stdout.lines().filter(|l| l.contains(": ok:") || l.contains(": ok (cross-device):")).count();
    let skipped: Vec<&str> = stdout.lines().filter(|l| l.contains(": SKIPPED")).collect();
    for line in &skipped {
        kagami::testdata::skip("goldens_match", line);
    }
    assert_eq!(ok + skipped.len(), cases.len(), "{stdout}");
    assert!(ok > 0, "{stdout}");
}

/// The comparison itself must be able to fail: a frame compared with a shifted copy.
#[test]
fn golden_comparison_detects_a_change() {
    let out_dir = scratch("golden-negative");
    let manifest = out_dir.join("cases.json");
    std::fs::write(
        &manifest,
        r#"[{"name": "tiny", "args": ["sphere", "--shading", "lambert", "--size", "32x32"], "max_channel_diff": 5, "max_differing_fraction": 0.001}]"#,
    )
    .unwrap();
    run_ok(&["golden", "--manifest", manifest.to_str().unwrap(), "--out", out_dir.to_str().unwrap(), "--update"]);
    // Same case, different light: the golden must now fail.
    std::fs::write(
        &manifest,
        r#"[{"name": "tiny", "args": ["sphere", "--shading", "lambert", "--size", "32x32", "--light", "dir=1,0,0"], "max_channel_diff": 5, "max_differing_fraction": 0.001}]"#,
    )
    .unwrap();
    let out = run(&["golden", "--manifest", manifest.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("FAILED"));
    assert!(out_dir.join("tiny-diff.png").exists());
    // The looser cross-device criterion (used on GPUs other than lavapipe) must fail it too.
    let out = run(&["golden", "--manifest", manifest.to_str().unwrap(), "--out", out_dir.to_str().unwrap(), "--cross-device"]);
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("FAILED (cross-device)"));
    // The header says why the criterion applies, truthfully: on the goldens' own device
    // because it was asked for, elsewhere because the device differs. (Both name
    // llvmpipe, the goldens' device: the device is told by the second.)
    let own = stdout.contains("is the goldens' device");
    assert!(own != stdout.contains("is not the goldens' device"), "{stdout}");
    assert_eq!(own, stdout.contains("--cross-device was given"), "{stdout}");
    // The manifest's tolerance applies to a case that sets none; a case may override it.
    std::fs::write(
        &manifest,
        r#"{"tolerance": {"max_channel_diff": 255, "max_differing_fraction": 1.0}, "cases": [{"name": "tiny", "args": ["sphere", "--shading", "lambert", "--size", "32x32", "--light", "dir=1,0,0"]}]}"#,
    )
    .unwrap();
    run_ok(&["golden", "--manifest", manifest.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    std::fs::write(
        &manifest,
        r#"{"tolerance": {"max_channel_diff": 255, "max_differing_fraction": 1.0}, "cases": [{"name": "tiny", "args": ["sphere", "--shading", "lambert", "--size", "32x32", "--light", "dir=1,0,0"], "max_channel_diff": 5}]}"#,
    )
    .unwrap();
    let out = run(&["golden", "--manifest", manifest.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "the case's own max_channel_diff did not apply");
}

/// A case with `"golden"` compares with that case's PNG: it passes when it draws the same
/// frame (the G-buffer path, bitwise the forward frame on lavapipe: at 32x32 the
/// visibility buffer's silhouette slivers differ by a few 1/255 on a few of the 1024
/// pixels, more than the 0.1% the mechanism is tested with), fails when it does not, and `--update` leaves the PNG alone.
#[test]
fn a_case_compares_with_the_golden_it_names() {
    let out_dir = scratch("golden-named");
    let manifest = out_dir.join("cases.json");
    let tiny = r#"{"name": "tiny", "args": ["sphere", "--shading", "lambert", "--size", "32x32"], "max_channel_diff": 5, "max_differing_fraction": 0.001}"#;
    std::fs::write(&manifest, format!("[{tiny}]")).unwrap();
    let m = manifest.to_str().unwrap();
    let o = out_dir.to_str().unwrap();
    run_ok(&["golden", "--manifest", m, "--out", o, "--update"]);
    let golden = std::fs::read(out_dir.join("tiny.png")).unwrap();

    let same = r#"{"name": "tiny-compute", "golden": "tiny", "args": ["sphere", "--shading", "lambert", "--size", "32x32", "--path", "gbuffer"], "max_channel_diff": 5, "max_differing_fraction": 0.001}"#;
    std::fs::write(&manifest, format!("[{same}]")).unwrap();
    let out = run_ok(&["golden", "--manifest", m, "--out", o, "--update"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("tiny-compute (against tiny.png): ok"), "{}", String::from_utf8_lossy(&out.stdout));
    assert!(!out_dir.join("tiny-compute.png").exists(), "--update wrote a golden for a case that borrows one");
    assert_eq!(std::fs::read(out_dir.join("tiny.png")).unwrap(), golden, "--update rewrote another case's golden");

    let other = r#"{"name": "tiny-compute", "golden": "tiny", "args": ["sphere", "--shading", "lambert", "--size", "32x32", "--path", "compute", "--light", "dir=1,0,0"], "max_channel_diff": 5, "max_differing_fraction": 0.001}"#;
    std::fs::write(&manifest, format!("[{other}]")).unwrap();
    let out = run(&["golden", "--manifest", m, "--out", o]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("tiny-compute (against tiny.png): FAILED"));
}
