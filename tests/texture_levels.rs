//! `--texture-levels reachable` (render/texture_levels.rs): the levels finer than any
//! pixel of the frame can sample are left out, and the frame must be the same bit for
//! bit as with every level (`--texture-levels all`). Checked on conformance models whose
//! large textures are seen small (so levels really are left out: the test asserts that
//! too) and by a batch that reuses one model's upload for a nearer camera (which must
//! upload again). Missing models: SKIPPED, and a failure under CI=true.

mod common;
use common::{run_ok, scratch};
use std::path::{Path, PathBuf};

fn model(samples: &Path, rel: &str) -> String {
    samples.join(rel).to_str().expect("utf-8 path").to_string()
}

/// The bytes left out, from `--stats`' upload line.
fn unreached_bytes(stdout: &str) -> u64 {
    let line = stdout.lines().find(|l| l.starts_with("upload:")).unwrap_or_else(|| panic!("no upload line:\n{stdout}"));
    let before = line.split(" bytes of levels the view cannot reach").next().expect("the phrase");
    before.rsplit(' ').next().and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("no byte count in {line:?}"))
}

fn pixels(path: &Path) -> Vec<u8> {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgba8().into_raw()
}

/// Renders `args` with every level and with the reachable ones; returns the bytes left out.
fn same_frame(dir: &Path, tag: &str, args: &[&str]) -> u64 {
    let all: PathBuf = dir.join(format!("{tag}-all.png"));
    let reach: PathBuf = dir.join(format!("{tag}-reachable.png"));
    let mut a = args.to_vec();
    a.extend(["--texture-levels", "all", "--out", all.to_str().unwrap()]);
    run_ok(&a);
    let mut r = args.to_vec();
    r.extend(["--texture-levels", "reachable", "--stats", "--out", reach.to_str().unwrap()]);
    let out = run_ok(&r);
    let left_out = unreached_bytes(&String::from_utf8_lossy(&out.stdout));
    let (pa, pr) = (pixels(&all), pixels(&reach));
    let differing = pa.chunks_exact(4).zip(pr.chunks_exact(4)).filter(|(x, y)| x != y).count();
    assert_eq!(differing, 0, "{tag}: {differing} pixels differ between --texture-levels all and reachable ({left_out} bytes left out)");
    left_out
}

#[test]
fn reachable_levels_leave_bytes_out_and_the_frame_unchanged() {
    let Some(samples) = kagami::testdata::gltf_samples_or_skip("reachable_levels_leave_bytes_out_and_the_frame_unchanged") else { return };
    let dir = scratch("texture-levels");
    // AlphaBlendModeTest: 2048² textures (95 MB of them) on a 256² frame; the default
    // lighting (studio environment, shadows, occlusion).
    let blend = model(&samples, "AlphaBlendModeTest/glTF-Binary/AlphaBlendModeTest.glb");
    let left_out = same_frame(&dir, "blend", &["render", &blend, "--size", "256x256"]);
    // Its five 2048² maps' first two levels are 16 + 4 MiB each, more than 64 MiB together.
    assert!(left_out > 64 << 20, "only {left_out} bytes left out");
    // Orbited, MSAA, and the compute path (textureGrad with analytic derivatives).
    same_frame(&dir, "blend-orbit", &["render", &blend, "--size", "320x200", "--orbit", "-70,80,", "--msaa", "4"]);
    same_frame(&dir, "blend-compute", &["render", &blend, "--size", "256x256", "--path", "compute"]);
    // Mixed texture sizes, transforms and samplers.
    for rel in ["TextureSettingsTest/glTF-Binary/TextureSettingsTest.glb", "TextureTransformTest/glTF/TextureTransformTest.gltf", "LightsPunctualLamp/glTF/LightsPunctualLamp.gltf"] {
        let m = model(&samples, rel);
        let tag = Path::new(rel).file_stem().unwrap().to_str().unwrap().to_string();
        same_frame(&dir, &tag, &["render", &m, "--size", "256x256", "--orbit", "40,60,"]);
    }
}

/// One batch, one model: a far camera first (few levels uploaded), then a near one. The
/// second frame must equal a standalone render with every level: the batch may not
/// reuse the first upload for it.
#[test]
fn a_batch_uploads_again_for_a_nearer_camera() {
    let Some(samples) = kagami::testdata::gltf_samples_or_skip("a_batch_uploads_again_for_a_nearer_camera") else { return };
    let dir = scratch("texture-levels-batch");
    let blend = model(&samples, "AlphaBlendModeTest/glTF-Binary/AlphaBlendModeTest.glb");
    let scenario = |name: &str, distance: f64| serde_json::json!({"name": name, "model": blend, "dimensions": {"width": 256, "height": 256}, "orbit": {"theta": 10, "phi": 80, "radius": distance}});
    let file = serde_json::json!({"scenarios": [scenario("a-far", 40.0), scenario("b-near", 3.0)]});
    let suite = dir.join("suite.json");
    std::fs::write(&suite, file.to_string()).unwrap();
    let out = dir.join("out");
    run_ok(&["batch", suite.to_str().unwrap(), "--update", "--goldens", dir.join("goldens").to_str().unwrap(), "--out", out.to_str().unwrap(), "--exr", "none"]);
    let alone = dir.join("near-all.png");
    run_ok(&["render", &blend, "--size", "256x256", "--orbit", "10,80,3", "--texture-levels", "all", "--out", alone.to_str().unwrap()]);
    let (a, b) = (pixels(&out.join("b-near.png")), pixels(&alone));
    let differing = a.chunks_exact(4).zip(b.chunks_exact(4)).filter(|(x, y)| x != y).count();
    assert_eq!(differing, 0, "the batch's near frame differs from a render with every level in {differing} pixels");
}
