//! glTF scenes built by the tests themselves (a textured, normal-mapped quad and a cube
//! with several materials) render to a golden image, identically from `.gltf` + `.bin`,
//! from `.gltf` with embedded buffers and from `.glb`.

mod common;
use common::*;

#[test]
fn gltf_three_forms_render_identically_and_match_the_golden() {
    let dir = scratch("gltf-forms");
    let paths = kagami::scene::gltf::testgen::write_test_scenes(&dir).expect("test scenes written");
    let mut frames = Vec::new();
    for (i, p) in paths.iter().enumerate() {
        let png = dir.join(format!("form{i}.png"));
        let exr = dir.join(format!("form{i}.exr"));
        run_ok(&["render", p.to_str().unwrap(), "--size", "320x240", "--out", png.to_str().unwrap(), "--exr", exr.to_str().unwrap()]);
        frames.push(read_exr(&exr).rgba);
    }
    assert_eq!(frames[0], frames[1], ".gltf+.bin and embedded .gltf differ");
    assert_eq!(frames[0], frames[2], ".gltf+.bin and .glb differ");
    assert!(frames[0].iter().any(|&v| v > 0.0), "the frame is empty");

    // The golden, through the manifest machinery (tolerances beside the case), drawn by
    // the forward pass and by the compute path.
    let manifest = dir.join("cases.json");
    let scene = paths[2].to_str().unwrap().replace('\\', "/");
    std::fs::write(
        &manifest,
        format!(
            r#"[{{"name": "gltf-testgen", "args": ["{scene}", "--size", "320x240"], "max_channel_diff": 5, "max_differing_fraction": 0.001}},
               {{"name": "gltf-testgen-compute", "golden": "gltf-testgen", "args": ["{scene}", "--size", "320x240", "--path", "compute"], "max_channel_diff": 5, "max_differing_fraction": 0.001}}]"#
        ),
    )
    .unwrap();
    let golden = repo_path("tests/golden/gltf-testgen.png");
    std::fs::copy(&golden, dir.join("gltf-testgen.png")).expect("tests/golden/gltf-testgen.png exists");
    run_ok(&["golden", "--manifest", manifest.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()]);
}

#[test]
fn gltf_camera_index_and_bad_files() {
    let dir = scratch("gltf-bad");
    let paths = kagami::scene::gltf::testgen::write_test_scenes(&dir).expect("test scenes written");
    let out = run(&["render", paths[2].to_str().unwrap(), "--camera-index", "99", "--size", "8x8", "--out", dir.join("x.png").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--camera-index 99"));
    std::fs::write(dir.join("broken.gltf"), b"{ not json").unwrap();
    let out = run(&["render", dir.join("broken.gltf").to_str().unwrap(), "--size", "8x8"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("broken.gltf"));
    std::fs::remove_file(dir.join("scene.bin")).unwrap();
    let out = run(&["render", paths[0].to_str().unwrap(), "--size", "8x8"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("scene.bin"));
}
