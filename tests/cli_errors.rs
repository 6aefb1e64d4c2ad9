//! Bad arguments and missing or unusable devices: a message, the documented exit status
//! (2 bad arguments or input, 1 other failure), and never a panic.

mod common;
use common::*;

fn expect_failure(args: &[&str], env: &[(&str, &str)], code: i32, needle: &str) {
    let mut cmd = kagami();
    cmd.args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().expect("kagami runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("$ kagami {}\n{stderr}", args.join(" "));
    assert!(!stderr.contains("panicked"), "kagami panicked: {stderr}");
    assert_eq!(out.status.code(), Some(code), "exit status for {args:?}: {stderr}");
    assert!(stderr.contains(needle), "message for {args:?} does not mention '{needle}': {stderr}");
}

#[test]
fn bad_arguments_exit_2() {
    expect_failure(&["render", "--size", "0x5"], &[], 2, "outside 1..=16384");
    expect_failure(&["render", "--size", "12"], &[], 2, "is not WxH");
    expect_failure(&["render", "no-such-scene"], &[], 2, "unknown scene 'no-such-scene'");
    expect_failure(&["render", "--light", "dir=0,0,0"], &[], 2, "must not be zero");
    expect_failure(&["render", "--light", "color=1,1,1"], &[], 2, "needs dir=");
    expect_failure(&["render", "--light", "dir=1,nan,0"], &[], 2, "must be finite");
    expect_failure(&["render", "--camera", "eye=1,2,3,target=1,2,3"], &[], 2, "must differ");
    expect_failure(&["render", "--shading", "phong"], &[], 2, "phong");
    expect_failure(&["render", "--fov", "190"], &[], 2, "--fov 190");
    expect_failure(&["render", "--device", "banana"], &[], 2, "banana");
    expect_failure(&["frobnicate"], &[], 2, "frobnicate");
}

#[test]
fn missing_device_index_exits_2() {
    expect_failure(&["render", "--device", "42", "--size", "8x8"], &[], 2, "device 42 does not exist");
}

#[test]
fn no_vulkan_driver_is_one_clear_sentence() {
    // Point the loader at a driver manifest that does not exist: no device at all.
    let env = [("VK_ICD_FILENAMES", "/nonexistent/icd.json"), ("VK_DRIVER_FILES", "/nonexistent/icd.json")];
    expect_failure(&["render", "--size", "8x8"], &env, 1, "mesa-vulkan-drivers");
    expect_failure(&["devices"], &env, 1, "mesa-vulkan-drivers");
}

#[test]
fn missing_validation_layer_is_reported() {
    // VK_LAYER_PATH replaces the loader's search path for explicit layers, so the
    // system-wide copy is not found either.
    let env = [("VK_LAYER_PATH", "/nonexistent"), ("VK_ADD_LAYER_PATH", "/nonexistent")];
    expect_failure(&["render", "--size", "8x8", "--validation"], &env, 1, "vulkan-validationlayers");
}

#[test]
fn unwritable_output_names_the_path() {
    expect_failure(&["render", "--size", "8x8", "--out", "/nonexistent-dir/frame.png"], &[], 1, "/nonexistent-dir/frame.png");
}

#[test]
fn devices_lists_lavapipe_and_the_auto_choice() {
    let out = run(&["devices"]);
    assert_eq!(out.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&out.stdout);
    // CI has no GPU: lavapipe is listed, usable, and what auto picks there.
    let lavapipe = stdout.lines().find(|l| l.contains("llvmpipe")).unwrap_or_else(|| panic!("no llvmpipe line: {stdout}"));
    assert!(lavapipe.contains("(usable"), "{lavapipe}");
    // The MSAA counts that `--msaa --help` sends people to look up (lavapipe: 1 and 4).
    assert!(lavapipe.contains("MSAA 1, 4"), "{lavapipe}");
    let pick = stdout.lines().find(|l| l.starts_with("--device auto picks")).unwrap_or_else(|| panic!("{stdout}"));
    if std::env::var("KAGAMI_TEST_DEVICE").is_err() && !stdout.contains("discrete GPU") && !stdout.contains("integrated GPU") {
        assert!(pick.contains("llvmpipe"), "{pick}");
    }
}
