//! The Khronos conformance models in ../shared/gltf-samples (README there): each renders
//! under validation with no warning other than the known gaps listed here (an extension
//! the model uses that kagami does not implement), and the models that show a red
//! "error" mark when a renderer gets their feature wrong show none.
//! SKIPPED (loudly) without the folder; under CI=true a missing folder fails.

mod common;
use common::*;
use std::path::PathBuf;

struct Model {
    name: &'static str,
    file: &'static str,
    /// Substrings of the only warnings allowed: features the model uses that are out of
    /// scope (each must still be warned about, so the list stays true).
    known_gaps: &'static [&'static str],
    /// The model's only saturated red is its error mark (their layouts: NegativeScaleTest's
    /// "scale -1.0" row, TextureSettingsTest's "double-sided" row), so no such pixel may show.
    no_red: bool,
}

const MODELS: &[Model] = &[
    Model { name: "AlphaBlendModeTest", file: "glTF-Binary/AlphaBlendModeTest.glb", known_gaps: &[], no_red: false },
    Model { name: "ClearCoatTest", file: "glTF-Binary/ClearCoatTest.glb", known_gaps: &[], no_red: false },
    Model { name: "EmissiveStrengthTest", file: "glTF-Binary/EmissiveStrengthTest.glb", known_gaps: &[], no_red: false },
    Model { name: "LightsPunctualLamp", file: "glTF/LightsPunctualLamp.gltf", known_gaps: &[], no_red: false },
    Model { name: "MultiUVTest", file: "glTF-Binary/MultiUVTest.glb", known_gaps: &[], no_red: false },
    Model { name: "NegativeScaleTest", file: "glTF-Binary/NegativeScaleTest.glb", known_gaps: &[], no_red: true },
    Model { name: "OrientationTest", file: "glTF-Binary/OrientationTest.glb", known_gaps: &[], no_red: false },
    Model { name: "SheenCloth", file: "glTF/SheenCloth.gltf", known_gaps: &[], no_red: false },
    Model { name: "TextureCoordinateTest", file: "glTF-Binary/TextureCoordinateTest.glb", known_gaps: &[], no_red: false },
    Model { name: "TextureEncodingTest", file: "glTF-Binary/TextureEncodingTest.glb", known_gaps: &[], no_red: false },
    Model { name: "TextureSettingsTest", file: "glTF-Binary/TextureSettingsTest.glb", known_gaps: &[], no_red: true },
    // Its red marker is geometry beside the arrow tile, visible whatever the renderer does
    // (the arrow's direction is the check): not a no-red model.
    Model { name: "TextureTransformTest", file: "glTF/TextureTransformTest.gltf", known_gaps: &[], no_red: false },
    Model { name: "UnlitTest", file: "glTF-Binary/UnlitTest.glb", known_gaps: &[], no_red: false },
    Model { name: "VertexColorTest", file: "glTF-Binary/VertexColorTest.glb", known_gaps: &[], no_red: false },
];

/// A pixel counts as the red of an error mark when red dominates this strongly (8-bit,
/// displayed): the marks are saturated (1, 0, 0)-ish, while the models' beige, orange and
/// skin tones keep green above 80.
fn is_mark_red(p: &[u8]) -> bool {
    p[0] > 150 && p[1] < 80 && p[2] < 80
}

fn samples() -> Option<PathBuf> {
    let dir = repo_path("../shared/gltf-samples");
    if dir.join("README.md").is_file() {
        return Some(dir);
    }
    let msg = format!("SKIPPED: the Khronos conformance models are not at {} (../shared/gltf-samples)", dir.display());
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("{msg}; CI=true requires them");
    }
    eprintln!("{msg}");
    println!("{msg}");
    None
}

#[test]
fn conformance_models_render_with_no_unexpected_warning_and_no_error_mark() {
    let Some(dir) = samples() else { return };
    let out_dir = scratch("conformance");
    for m in MODELS {
        let file = dir.join(m.name).join(m.file);
        assert!(file.is_file(), "{} is missing from {}", m.file, dir.display());
        let png = out_dir.join(format!("{}.png", m.name));
        let out = run_ok(&["render", file.to_str().unwrap(), "--size", "256x256", "--out", png.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let warnings: Vec<&str> = stderr.lines().filter(|l| l.contains("warning:")).collect();
        for w in &warnings {
            assert!(m.known_gaps.iter().any(|g| w.contains(g)), "{}: unexpected warning: {w}", m.name);
        }
        for g in m.known_gaps {
            assert!(warnings.iter().any(|w| w.contains(g)), "{}: the known gap '{g}' is no longer warned about: update the list", m.name);
        }
        if m.no_red {
            let img = image::open(&png).expect("PNG").to_rgb8();
            let red = img.pixels().filter(|p| is_mark_red(&p.0)).count();
            assert_eq!(red, 0, "{}: {red} pixels of an error mark's red are visible ({})", m.name, png.display());
        }
    }
}

/// The visibility buffer (`--path compute`) draws each model as the forward pass does,
/// within common::VISBUF_SHIFT_PX but for the VISBUF_LOD_PIXEL_FRACTION of pixels where a
/// minified texture's level differs (measured on lavapipe at 320x240: at most 20 pixels,
/// SheenCloth; most models none). Left out: the models with alphaMode BLEND materials
/// (AlphaBlendModeTest, ClearCoatTest's "partial coating" overlay), which that path draws
/// opaque, with a warning, by design.
/// Materials with clearcoat, sheen or ior/specular are drawn from the full mesh.frag
/// (the lean variants bake those features off), the others of the same model from a lean
/// variant (with its vertex streams: VertexColorTest's COLOR_0); either way the frame is
/// the one the full shader draws, bit for bit.
#[test]
fn lean_variants_are_taken_only_where_they_fit_and_draw_the_same() {
    let Some(dir) = samples() else { return };
    let out_dir = scratch("conformance-lean");
    for (model, file) in [("ClearCoatTest", "glTF-Binary/ClearCoatTest.glb"), ("SheenCloth", "glTF/SheenCloth.gltf"), ("VertexColorTest", "glTF-Binary/VertexColorTest.glb")] {
        let path = dir.join(model).join(file);
        let mut frames = Vec::new();
        for full in [false, true] {
            let exr = out_dir.join(format!("{model}-{full}.exr"));
            let png = out_dir.join(format!("{model}-{full}.png"));
            let mut args = vec!["render", path.to_str().unwrap(), "--size", "160x120", "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap(), "--stats"];
            if full {
                args.push("--full-shaders");
            }
            let stats = String::from_utf8_lossy(&run_ok(&args).stdout).into_owned();
            let built = stats.lines().find(|l| l.starts_with("pipelines:")).unwrap_or_else(|| panic!("{model}: no pipelines line: {stats}")).to_string();
            let pipelines: Vec<&str> = built.split_once("built: ").map_or(vec![], |(_, b)| b.split(", ").collect());
            assert!(!pipelines.is_empty(), "{model}: {built}");
            for p in &pipelines {
                // The table's features that lean variants bake off (src/features.rs).
                let baked_off = kagami::features::FEATURES.iter().filter(|f| f.lean_off).any(|f| p.contains(f.tag));
                assert_eq!(p.contains("(mesh.lean-"), !full && !baked_off, "{model}, full {full}: {p}");
                if model == "VertexColorTest" && p.contains(" vertex-colour") && !full {
                    assert!(p.contains(".vcolor.frag)"), "{model}: {p}");
                }
            }
            // SheenCloth's one material has sheen; the others have plain materials too.
            if !full && model != "SheenCloth" {
                assert!(pipelines.iter().any(|p| p.contains("(mesh.lean-")), "{model}: no lean pipeline in {built}");
            }
            frames.push((std::fs::read(&exr).unwrap(), std::fs::read(&png).unwrap()));
        }
        assert!(frames[0].0 == frames[1].0, "{model}: EXR differs between the lean and the full shaders");
        assert!(frames[0].1 == frames[1].1, "{model}: PNG differs between the lean and the full shaders");
    }
}

#[test]
fn the_visibility_buffer_draws_each_conformance_model_as_forward_does() {
    let Some(dir) = samples() else { return };
    let out_dir = scratch("conformance-visbuf");
    // (LightsPunctualLamp's glass shade transmits on the forward path only: the compute
    // path draws it opaque, warned.)
    for m in MODELS.iter().filter(|m| !["AlphaBlendModeTest", "ClearCoatTest", "LightsPunctualLamp"].contains(&m.name)) {
        let file = dir.join(m.name).join(m.file);
        let mut frames = Vec::new();
        for path in ["forward", "compute"] {
            let exr = out_dir.join(format!("{}-{path}.exr", m.name));
            let png = out_dir.join(format!("{}-{path}.png", m.name));
            run_ok(&["render", file.to_str().unwrap(), "--size", "320x240", "--path", path, "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap()]);
            frames.push(read_exr(&exr));
        }
        let d = assert_visbuf_agrees(&frames[0], &frames[1], true, m.name);
        eprintln!("{}: {} pixels beyond a {VISBUF_SHIFT_PX} px shift, largest |forward - compute| {:e}", m.name, d.pixels_beyond, d.worst_abs);
    }
}
