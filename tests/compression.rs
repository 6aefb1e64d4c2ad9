//! Compressed glTF (issue 23): KHR_draco_mesh_compression on the conformance set's Draco
//! variants, and KHR_texture_basisu with KTX2 files made from the Duck's PNG by the Basis
//! Universal encoder (tests/data/ktx2/README.md). Each compressed file is checked against
//! its plain source, rendered and loaded by the same code; bad input is an error or a
//! warned fallback, never a panic.

mod common;
use common::*;
use kagami::scene::gltf::{load_gltf_with, AnimationChoice, GltfScene, LoadOptions, PoseOptions};
use std::path::{Path, PathBuf};

fn sample_path(rel: &str, test: &str) -> Option<PathBuf> {
    let root = kagami::testdata::gltf_samples_or_skip(test)?;
    let p = root.join(rel);
    assert!(p.is_file(), "{} is missing from the shared samples", p.display());
    Some(p)
}

fn load(path: &Path, time: Option<f32>) -> GltfScene {
    let opts = LoadOptions { scene: None, pose: PoseOptions { time, animation: AnimationChoice::All }, ..Default::default() };
    load_gltf_with(path, &opts).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Draco quantizes positions (the samples: 14 bits or more over the model's extent), so
/// two loads agree to this fraction of the extent, not bit for bit.
const DRACO_POSITION_FRACTION: f32 = 1e-3;

fn assert_bounds_agree(plain: &GltfScene, draco: &GltfScene, what: &str) {
    let (a, b) = (plain.bounds, draco.bounds);
    let size = (a.1 - a.0).length();
    let off = (a.0 - b.0).abs().max((a.1 - b.1).abs()).max_element();
    assert!(off <= DRACO_POSITION_FRACTION * size, "{what}: bounds {a:?} against {b:?} (off by {off}, extent {size})");
}

fn triangles(s: &GltfScene) -> usize {
    s.instances.iter().map(|i| s.meshes[i.mesh].indices.len() / 3).sum()
}

/// Duck plain and Draco: the same triangles and extent, and alike on screen.
#[test]
fn draco_duck_renders_as_the_plain_duck() {
    let test = "draco_duck_renders_as_the_plain_duck";
    let Some(plain) = sample_path("Duck/glTF/Duck.gltf", test) else { return };
    let Some(draco) = sample_path("Duck/glTF-Draco/Duck.gltf", test) else { return };
    let (a, b) = (load(&plain, None), load(&draco, None));
    assert_eq!(triangles(&a), triangles(&b), "triangles");
    assert_bounds_agree(&a, &b, "Duck");
    let dir = scratch("compress-draco-duck");
    assert_alike(&covered_frame(&plain, &dir, "plain", &[]), &covered_frame(&draco, &dir, "draco", &[]), "Duck Draco against plain");
}

/// MorphPrimitivesTest (its morph targets stay plain accessors beside the Draco stream, so
/// the decoded vertex order must be the file's) and RiggedSimple (JOINTS_0 and WEIGHTS_0
/// come out of the stream) pose as their plain files do: the morphed mesh raised in the
/// centre by the same height at the default weight, seen from the side, and the skin bent
/// alike at a time inside the animation.
#[test]
fn draco_morph_targets_and_skins_pose_as_the_plain_files() {
    let test = "draco_morph_targets_and_skins_pose_as_the_plain_files";
    let Some(morph) = sample_path("MorphPrimitivesTest/glTF-Binary/MorphPrimitivesTest.glb", test) else { return };
    let Some(morph_draco) = sample_path("MorphPrimitivesTest/glTF-Draco/MorphPrimitivesTest.gltf", test) else { return };
    let Some(rigged) = sample_path("RiggedSimple/glTF-Binary/RiggedSimple.glb", test) else { return };
    let Some(rigged_draco) = sample_path("RiggedSimple/glTF-Draco/RiggedSimple.gltf", test) else { return };
    let dir = scratch("compress-draco-posed");
    let (a, b) = (load(&morph, None), load(&morph_draco, None));
    assert_eq!(triangles(&a), triangles(&b), "MorphPrimitivesTest triangles");
    // The bounds include the raised centre: a mesh morphed out of order would not reach it.
    assert_bounds_agree(&a, &b, "MorphPrimitivesTest at its default weight");
    let side = ["--orbit", "0,65,"];
    assert_alike(&covered_frame(&morph, &dir, "morph", &side), &covered_frame(&morph_draco, &dir, "morph-draco", &side), "MorphPrimitivesTest Draco against plain");
    for t in ["0.5", "1.5"] {
        let time = t.parse().ok();
        let (a, b) = (load(&rigged, time), load(&rigged_draco, time));
        assert_eq!(triangles(&a), triangles(&b), "RiggedSimple triangles");
        assert_bounds_agree(&a, &b, &format!("RiggedSimple at {t} s"));
        // A narrower lens: the thin cylinder covers few pixels of the automatic framing.
        let at = ["--time", t, "--fov", "25"];
        assert_alike(&covered_frame(&rigged, &dir, &format!("rigged-{t}"), &at), &covered_frame(&rigged_draco, &dir, &format!("rigged-draco-{t}"), &at), &format!("RiggedSimple Draco against plain at {t} s"));
    }
}

/// A Draco buffer cut short: `render` exits 2 with a message naming the file, the
/// primitive and the extension; no panic. Shorter cuts, loaded in this process, are
/// errors too (or, where the cut spares what the stream needs, a load), never a panic.
#[test]
fn truncated_draco_is_a_clear_error() {
    let Some(draco) = sample_path("Duck/glTF-Draco/Duck.gltf", "truncated_draco_is_a_clear_error") else { return };
    let dir = scratch("compress-draco-truncated");
    let mut doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&draco).unwrap()).unwrap();
    let bin = std::fs::read(draco.with_file_name("Duck.bin")).unwrap();
    std::fs::write(dir.join("Duck.bin"), &bin).unwrap();
    std::fs::copy(draco.with_file_name("DuckCM.png"), dir.join("DuckCM.png")).unwrap();
    let full = doc["bufferViews"][0]["byteLength"].as_u64().unwrap();
    let path = dir.join("truncated.gltf");
    doc["bufferViews"][0]["byteLength"] = serde_json::json!(full / 2);
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let o = run(&["render", path.to_str().unwrap(), "--size", "8x8", "--out", dir.join("x.png").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("truncated.gltf") && err.contains("mesh 0 primitive 0 (KHR_draco_mesh_compression)") && !err.contains("panicked"), "{err}");
    let mut errors = 0;
    for len in (0..full).step_by(53) {
        doc["bufferViews"][0]["byteLength"] = serde_json::json!(len);
        let bytes = serde_json::to_vec(&doc).unwrap();
        let cut = kagami::scene::gltf::load_gltf_slice(&bytes, &dir, &path);
        errors += usize::from(cut.is_err());
    }
    assert!(errors > 0, "no truncation of the Draco stream was refused");
    // A byte of the stream flipped every 97: loads or errors, no abort, no panic.
    doc["bufferViews"][0]["byteLength"] = serde_json::json!(full);
    let view_start = doc["bufferViews"][0]["byteOffset"].as_u64().unwrap_or(0) as usize;
    let damaged = dir.join("damaged.gltf");
    for at in (0..full as usize).step_by(97) {
        let mut b = bin.clone();
        b[view_start + at] ^= 0x5a;
        std::fs::write(dir.join("Duck.bin"), &b).unwrap();
        let _ = kagami::scene::gltf::load_gltf_slice(&serde_json::to_vec(&doc).unwrap(), &dir, &damaged);
    }
}

/// The Duck's glTF in `dir` with its texture's image a KTX2 file through
/// KHR_texture_basisu, required, the PNG source removed (so a renderer that skipped the
/// extension would draw the duck untextured, and the comparison would fail).
fn duck_with_ktx2(plain: &Path, dir: &Path, ktx2: &str) -> PathBuf {
    let mut doc: serde_json::Value = serde_json::from_slice(&std::fs::read(plain).unwrap()).unwrap();
    std::fs::copy(plain.with_file_name("Duck0.bin"), dir.join("Duck0.bin")).unwrap();
    std::fs::copy(repo_path(&format!("tests/data/ktx2/{ktx2}")), dir.join(ktx2)).unwrap();
    doc["images"] = serde_json::json!([{"uri": ktx2, "mimeType": "image/ktx2"}]);
    for t in doc["textures"].as_array_mut().unwrap() {
        t.as_object_mut().unwrap().remove("source");
        t["extensions"] = serde_json::json!({"KHR_texture_basisu": {"source": 0}});
    }
    doc["extensionsUsed"] = serde_json::json!(["KHR_texture_basisu"]);
    doc["extensionsRequired"] = serde_json::json!(["KHR_texture_basisu"]);
    let path = dir.join(ktx2.replace(".ktx2", ".gltf"));
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    path
}

/// Mean FLIP between the Duck drawn with its PNG and with each KTX2 encoding of it, each
/// transcode target; measured on lavapipe at 128²: UASTC 0.0033 (BC7) / 0.0018 (RGBA8),
/// ETC1S 0.0065 / 0.0054 (Draco's Duck against plain: 0.0054). The bounds are about 1.5x
/// those: ETC1S is the lossy codec (its blocks' endpoints and selectors come from
/// codebooks shared by the whole image), UASTC near BC7's quality, and BC7 from either
/// adds its own rounding.
const KTX2_MAX_FLIP: [(&str, &str, f64); 4] = [
    ("duck_uastc.ktx2", "bc7", 0.005),
    ("duck_uastc.ktx2", "rgba8", 0.003),
    ("duck_etc1s.ktx2", "bc7", 0.010),
    ("duck_etc1s.ktx2", "rgba8", 0.008),
];

/// KHR_texture_basisu: the Duck with its texture as UASTC and as ETC1S KTX2 renders as it
/// does with the PNG those were encoded from, transcoded to BC7 and to RGBA8, with no
/// warning.
#[test]
fn ktx2_duck_renders_as_its_png() {
    let Some(plain) = sample_path("Duck/glTF/Duck.gltf", "ktx2_duck_renders_as_its_png") else { return };
    let dir = scratch("compress-ktx2-duck");
    let png = covered_frame(&plain, &dir, "png", &[]);
    for (file, target, max) in KTX2_MAX_FLIP {
        let model = duck_with_ktx2(&plain, &dir, file);
        let tag = format!("{file}-{target}");
        let out = dir.join(format!("{tag}.png"));
        let o = run_ok(&["render", model.to_str().unwrap(), "--size", "32x32", "--basis-target", target, "--stats", "--out", out.to_str().unwrap()]);
        let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        assert!(!stderr.contains("warning"), "{tag}: {stderr}");
        assert!(stdout.contains("textures ("), "{tag}: {stdout}");
        let ktx = covered_frame(&model, &dir, &tag, &["--basis-target", target]);
        assert_alike_within(&png, &ktx, max, &format!("Duck {file} as {target} against its PNG"));
    }
}

/// A KTX2 file cut short, and one whose header names a supercompression scheme nobody
/// defined: each a warning naming the model, the image and the KTX2 file, the slot left to
/// the default texture (the frame still written), a failure under --strict; never a panic.
#[test]
fn bad_ktx2_is_a_warned_default() {
    let Some(plain) = sample_path("Duck/glTF/Duck.gltf", "bad_ktx2_is_a_warned_default") else { return };
    let dir = scratch("compress-ktx2-bad");
    let model = duck_with_ktx2(&plain, &dir, "duck_uastc.ktx2");
    let good = std::fs::read(dir.join("duck_uastc.ktx2")).unwrap();
    let mut unknown = good.clone();
    unknown[44..48].copy_from_slice(&7u32.to_le_bytes());
    for (bytes, needle) in [(good[..good.len() / 2].to_vec(), "truncated"), (unknown, "supercompression scheme 7")] {
        std::fs::write(dir.join("duck_uastc.ktx2"), &bytes).unwrap();
        let out = dir.join("f.png");
        let o = run(&["render", model.to_str().unwrap(), "--size", "16x16", "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{err}");
        assert!(out.is_file());
        assert!(err.contains("duck_uastc.gltf: image 0 (KTX2 file") && err.contains("duck_uastc.ktx2") && err.contains(needle) && !err.contains("panicked"), "{err}");
        let o = run(&["render", model.to_str().unwrap(), "--size", "16x16", "--strict", "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "--strict: {}", String::from_utf8_lossy(&o.stderr));
    }
}
