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
    expect_failure(&["render", "--fov", "190"], &[], 2, "'190' for '--fov");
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
    // CI has no GPU: lavapipe is listed, usable, and what auto picks there. A GPU
    // machine may have no lavapipe installed (the lent NVIDIA machine has its driver
    // alone): there this says SKIPPED (and fails under CI=true).
    let Some(lavapipe) = stdout.lines().find(|l| l.contains("llvmpipe")) else {
        assert!(stdout.contains("GPU]"), "neither lavapipe nor a GPU listed: {stdout}");
        kagami::testdata::skip("devices_lists_lavapipe_and_the_auto_choice", "lavapipe is not installed here (a GPU is listed)");
        return;
    };
    assert!(lavapipe.contains("(usable"), "{lavapipe}");
    // The MSAA counts that `--msaa --help` sends people to look up (lavapipe: 1 and 4).
    assert!(lavapipe.contains("MSAA 1, 4"), "{lavapipe}");
    let pick = stdout.lines().find(|l| l.starts_with("--device auto picks")).unwrap_or_else(|| panic!("{stdout}"));
    if std::env::var("KAGAMI_TEST_DEVICE").is_err() && !stdout.contains("discrete GPU") && !stdout.contains("integrated GPU") {
        assert!(pick.contains("llvmpipe"), "{pick}");
    }
}

/// No Vulkan driver at all: a check that passes here ran before any Vulkan work.
const NO_DRIVER: [(&str, &str); 2] = [("VK_ICD_FILENAMES", "/nonexistent/icd.json"), ("VK_DRIVER_FILES", "/nonexistent/icd.json")];

#[test]
fn output_paths_are_checked_before_rendering() {
    let dir = scratch("out-paths");
    let jpg = dir.join("frame.jpg");
    expect_failure(&["render", "--size", "8x8", "--out", jpg.to_str().unwrap()], &NO_DRIVER, 2, "not .jpg");
    assert!(!jpg.exists(), "a file was left behind");
    let bare = dir.join("frame");
    expect_failure(&["render", "--size", "8x8", "--out", bare.to_str().unwrap()], &NO_DRIVER, 2, "has no extension");
    let folder = format!("{}/", dir.display());
    expect_failure(&["render", "--size", "8x8", "--out", &folder], &NO_DRIVER, 2, "is a folder");
    expect_failure(&["render", "--size", "8x8", "--out", dir.to_str().unwrap()], &NO_DRIVER, 2, "is a folder");
    let exr = dir.join("frame.png");
    expect_failure(&["render", "--size", "8x8", "--exr", exr.to_str().unwrap(), "--out", dir.join("f.png").to_str().unwrap()], &NO_DRIVER, 2, "--exr");
    expect_failure(&["render", "--size", "8x8", "--out", "/nonexistent-dir/frame.png"], &NO_DRIVER, 1, "/nonexistent-dir");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "nothing may be written");
}

#[test]
fn every_numeric_flag_has_one_range_rule() {
    for (args, needle) in [
        (vec!["render", "--metallic", "2"], "in [0, 1]"),
        (vec!["render", "--smoothness=-1"], "in [0, 1]"),
        (vec!["render", "--albedo=-1"], "in [0, 1]"),
        (vec!["render", "--albedo", "0.5,1.5,0"], "in [0, 1]"),
        (vec!["render", "--light", "dir=0,0,-1,color=-1"], "at least 0"),
        (vec!["render", "--metallic", "nan"], "finite"),
        (vec!["render", "--ambient", "nan"], "finite"),
        (vec!["render", "--ambient=-0.5"], "at least 0"),
        (vec!["render", "--fov", "0"], "(0, 180)"),
        (vec!["furnace", "--albedo", "nan"], "finite"),
        (vec!["furnace", "--smoothness", "1.5"], "in [0, 1]"),
        (vec!["render", "--orbit", "0,200,3"], "orbit phi"),
        (vec!["render", "--orbit", "0,90,0"], "radius"),
    ] {
        expect_failure(&args, &NO_DRIVER, 2, needle);
    }
}

#[test]
fn flags_a_command_would_ignore_are_refused() {
    let mut lights = vec!["render", "--size", "8x8"];
    for _ in 0..65 {
        lights.extend(["--light", "dir=0,-1,0"]);
    }
    expect_failure(&lights, &NO_DRIVER, 2, "65 --light flags: kagami draws at most 64");
    for flag in [vec!["--out", "x.png"], vec!["--exr", "x.exr"], vec!["--stats"], vec!["-q"]] {
        let mut args = vec!["bench", "--size", "8x8"];
        args.extend(flag.iter().copied());
        expect_failure(&args, &NO_DRIVER, 2, "belong(s) to `kagami render`");
    }
    expect_failure(&["view", "--frames", "0"], &NO_DRIVER, 2, "--frames");
}

#[test]
fn a_camera_without_an_image_orientation_is_refused() {
    expect_failure(&["render", "--camera", "eye=0,0,3,target=0,0,0,up=0,0,1"], &NO_DRIVER, 2, "parallel to the view direction");
    expect_failure(&["render", "--camera", "eye=0,0,3,target=0,0,0,up=0,0,0"], &NO_DRIVER, 2, "up vector is zero");
    expect_failure(&["render", "sphere", "--orbit", "0,0,3"], &NO_DRIVER, 2, "parallel to the view direction");
}

#[test]
fn a_huge_frame_says_how_much_memory_it_needs_first() {
    // 16384x16384 with the f16 target: colour 8 + depth 4 + the display pass's RGBA8 in
    // host-visible memory and its copy 2 x 4 = 20 bytes per pixel, plus GTAO's images (on
    // by default for the spheres' standard shading, at half resolution: the prepass's
    // normal-depth RGBA32F 16, its view depth R32F 4 and its depth buffer 4, the
    // upsampled occlusion 4, the raw and the denoised cells 4 + 4 a quarter pixel) = 50
    // bytes per pixel = 13.4 GB; at full resolution the cells are pixels (52 bytes, 14.0
    // GB). The note is printed even when no device is found.
    expect_failure(&["render", "--size", "16384x16384"], &NO_DRIVER, 1, "needs about 13.4 GB");
    expect_failure(&["render", "--size", "16384x16384", "--ao-resolution", "full"], &NO_DRIVER, 1, "needs about 14.0 GB");
}

#[test]
fn a_folder_is_not_a_model_format() {
    let dir = scratch("model-folder");
    expect_failure(&["render", dir.to_str().unwrap()], &NO_DRIVER, 2, "is a folder, not a model file");
}

#[test]
fn an_msaa_count_the_device_lacks_is_bad_input() {
    // lavapipe supports 1 and 4 samples; on another device pick a count it lacks.
    let devices = String::from_utf8_lossy(&run(&["devices"]).stdout).to_string();
    if !devices.lines().any(|l| l.starts_with("--device auto picks") && l.contains("llvmpipe")) || std::env::var("KAGAMI_TEST_DEVICE").is_ok() {
        kagami::testdata::skip("an_msaa_count_the_device_lacks_is_bad_input", "auto does not pick lavapipe here");
        return;
    }
    expect_failure(&["render", "--size", "8x8", "--msaa", "2", "--out", scratch("msaa2").join("f.png").to_str().unwrap()], &[], 2, "supports 1, 4 samples");
}

#[test]
fn render_says_what_it_wrote_in_one_line_unless_quiet() {
    let dir = scratch("one-line");
    let png = dir.join("f.png");
    let out = run_ok(&["render", "sphere", "--size", "16x8", "--shading", "lambert", "--out", png.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1, "{stdout}");
    assert!(lines[0].starts_with(&format!("wrote {} 16x8, lambert, ", png.display())) && lines[0].ends_with(" ms"), "{stdout}");
    let out = run_ok(&["render", "sphere", "--size", "16x8", "--out", png.to_str().unwrap(), "-q"]);
    assert!(out.stdout.is_empty() && out.stderr.is_empty(), "-q printed something");
}

#[test]
fn internal_names_stay_out_of_messages() {
    let dir = scratch("plain-words");
    // A file where the pipeline cache's folder should be.
    let blocker = dir.join("blocker");
    std::fs::write(&blocker, b"").unwrap();
    let cache = blocker.join("cache.bin");
    let out = run(&["render", "--size", "8x8", "--out", dir.join("f.png").to_str().unwrap(), "--pipeline-cache", cache.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(&format!("{} is a file, not a folder", blocker.display())) && !stderr.contains("os error"), "{stderr}");
    // A damaged PNG: the decoder's structs are not shown.
    let mut png = Vec::new();
    image::RgbaImage::new(4, 4).write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
    let at = png.windows(4).position(|w| w == b"IDAT").unwrap();
    png[at + 3] ^= 0xff;
    let bad = dir.join("bad.png");
    std::fs::write(&bad, &png).unwrap();
    expect_failure(&["convert", bad.to_str().unwrap(), "--from", "gltf-mr", "--to", "unity-ms", "-o", dir.join("o.png").to_str().unwrap()], &[], 2, "PNG data is damaged");
    // Workflows by the names the command line takes.
    let ok = dir.join("ok.png");
    image::RgbaImage::new(4, 4).save(&ok).unwrap();
    let ok = ok.to_str().unwrap();
    expect_failure(&["convert", ok, ok, "--from", "gltf-mr", "--to", "unity-ms", "-o", dir.join("o.png").to_str().unwrap()], &[], 2, "workflow gltf-mr takes 1");
}

/// Without a GPU device node, `render` gives the Vulkan loader lavapipe alone and says so;
/// with a GPU node, or with the loader's own VK_DRIVER_FILES set, it does not. The frame is
/// the same either way.
#[test]
fn without_a_gpu_node_the_loader_gets_lavapipe_alone() {
    let dir = scratch("cpu-driver-only");
    let render = |env: &[(&str, &str)], name: &str| {
        let png = dir.join(name);
        let mut cmd = kagami();
        cmd.args(["render", "sphere", "--size", "16x16", "--stats", "--pipeline-cache", "none", "--out", png.to_str().unwrap()]);
        for (k, v) in env {
            cmd.env(k, v);
        }
        let out = cmd.output().expect("kagami runs");
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        let device = String::from_utf8_lossy(&out.stdout).lines().find(|l| l.starts_with("device:")).unwrap_or_default().to_string();
        (device, std::fs::read(&png).expect("the PNG was written"))
    };
    let (device, frame) = render(&[], "auto.png");
    let limited = device.contains("the loader was given lavapipe alone");
    if kagami::vk::drivers::has_gpu_device_node(std::path::Path::new("/dev")) {
        assert!(!limited, "a GPU node is present: every driver is loaded: {device}");
        return;
    }
    assert!(limited, "no GPU node here (CI): {device}");
    // The loader's own variable decides: the manifests kagami would have chosen, set by hand.
    let folders = ["/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d"].map(std::path::PathBuf::from);
    let manifests = kagami::vk::drivers::lavapipe_manifests(&folders);
    let joined = std::env::join_paths(&manifests).expect("manifest paths join");
    let (by_hand, by_hand_frame) = render(&[("VK_DRIVER_FILES", joined.to_str().unwrap())], "by-hand.png");
    assert!(!by_hand.contains("the loader was given lavapipe alone"), "{by_hand}");
    assert!(by_hand.contains("llvmpipe"), "{by_hand}");
    assert_eq!(frame, by_hand_frame, "the same driver draws the same frame");
}

/// Output into a pipe whose reader is gone (`kagami devices | head -0`) ends the process
/// quietly, as the default SIGPIPE action does for any command-line tool: no panic.
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let mut child = kagami().arg("devices").stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().expect("kagami starts");
    // The reader goes before kagami has listed anything (it looks for devices first).
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("kagami ends");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success() || out.status.signal() == Some(13), "ended by {:?}: {stderr}", out.status);
}

/// A glTF that draws nothing is refused (exit 2, the file and the reason named) instead
/// of giving a background frame and "wrote ...".
#[test]
fn a_gltf_that_draws_nothing_is_bad_input() {
    use kagami::scene::gltf::testgen::{self, Form};
    let dir = scratch("draws-nothing");
    let write = |name: &str, doc: &serde_json::Value| {
        let p = dir.join(name);
        std::fs::write(&p, doc.to_string()).unwrap();
        p.to_str().unwrap().to_string()
    };
    let (full, _) = testgen::build(Form::Embedded);
    let mut no_nodes = full.clone();
    for key in ["nodes", "scenes", "scene"] {
        no_nodes.as_object_mut().unwrap().remove(key);
    }
    let mut empty_scene = full.clone();
    empty_scene["scenes"] = serde_json::json!([{"nodes": []}]);
    // No scene at all: kagami draws the root nodes (glTF leaves the choice to the
    // viewer), and these hold only a camera and a light.
    let mut no_scene = full.clone();
    no_scene.as_object_mut().unwrap().remove("scene");
    no_scene.as_object_mut().unwrap().remove("scenes");
    no_scene["nodes"] = serde_json::json!([{"camera": 0}, {"extensions": {"KHR_lights_punctual": {"light": 0}}}]);
    // One triangle whose corners lie on a line.
    let collinear: Vec<u8> = [0.0f32, 0.0, 0.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0].iter().flat_map(|f| f.to_le_bytes()).collect();
    let degenerate = serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [2.0, 2.0, 2.0]}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "buffers": [{"byteLength": 36, "uri": format!("data:application/octet-stream;base64,{}", testgen::base64(&collinear))}]
    });
    let out = dir.join("f.png");
    for (name, doc, why) in [
        ("no-nodes.gltf", &no_nodes, "nothing to draw: the file has no nodes"),
        ("empty-scene.gltf", &empty_scene, "nothing to draw: scene 0 (the one drawn) has no nodes"),
        ("no-scene.gltf", &no_scene, "nothing to draw: the file has no scene, and none of its root nodes has a mesh that kagami draws"),
        ("degenerate.gltf", &degenerate, "nothing to draw: every triangle of the 1 drawn primitive(s) has zero area"),
    ] {
        let file = write(name, doc);
        expect_failure(&["render", &file, "--size", "8x8", "--out", out.to_str().unwrap()], &[], 2, &format!("{file}: {why}"));
        assert!(!out.exists(), "{name}: a frame was written");
    }
}
