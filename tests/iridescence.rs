//! KHR_materials_iridescence in the raster paths and the path tracer: a film of thickness 0 leaves the base's
//! Fresnel as it is (the extension's rule), a real film colours the reflection, and the
//! model that tests it renders with no warning.

mod common;
use common::gltf_builder::Gltf;
use common::*;
use serde_json::json;

/// The centre pixel of a black dielectric quad (only its specular reflects) seen and lit
/// head on, in the studio environment too (the split sum's Fresnel and the light's).
/// `textures`: (the extension's texture key, an RGBA8 texel), each a 2x2 nearest texture.
fn centre_textured(name: &str, ext: serde_json::Value, textures: &[(&str, [u8; 4])], mode: &[&str]) -> [f64; 3] {
    let dir = scratch(&format!("iridescence-{name}"));
    let mut g = Gltf::default();
    let mut ext = ext;
    for &(key, texel) in textures {
        let t = g.texture(2, 2, texel.repeat(4), json!({"magFilter": 9728, "minFilter": 9728}));
        ext["KHR_materials_iridescence"][key] = json!({"index": t});
    }
    let m = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0, "roughnessFactor": 0.3}, "extensions": ext}));
    g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, m, &[]);
    g.extensions_used = vec!["KHR_materials_iridescence".into()];
    let file = dir.join("scene.gltf");
    g.write(&file);
    let exr = dir.join("f.exr");
    let png = dir.join("f.png");
    let mut args = vec![
        "render", file.to_str().unwrap(), "--size", "9x9", "--camera", "eye=0,0,2,target=0,0,0,up=0,1,0", "--fov", "1", "--light", "dir=0,0,-1,color=1", "--env", "studio", "--shadows", "off",
        "--ao", "off", "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap(),
    ];
    args.extend_from_slice(mode);
    let out = run_ok(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("iridescence"), "{name}: {stderr}");
    let p = read_exr(&exr).px(4, 4);
    [p[0] as f64, p[1] as f64, p[2] as f64]
}

fn centre(name: &str, ext: serde_json::Value, mode: &[&str]) -> [f64; 3] {
    centre_textured(name, ext, &[], mode)
}

/// The raster's two paths, and the path tracer (one seed: the same paths through the
/// same lobes, the film's Fresnel the only difference).
const MODES: [&[&str]; 3] = [&["--path", "forward"], &["--path", "compute"], &["--integrator", "path", "--spp", "16", "--max-bounces", "2", "--seed", "7"]];

fn assert_same(got: [f64; 3], want: [f64; 3], what: &str) {
    for c in 0..3 {
        assert!((got[c] / want[c] - 1.0).abs() < 1e-4, "{what} channel {c}: {} against {} ({got:?} vs {want:?})", got[c], want[c]);
    }
}

fn apart(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|c| (a[c] / b[c] - 1.0).abs()).fold(0.0, f64::max)
}

#[test]
fn a_film_of_thickness_zero_is_the_base_fresnel_and_a_real_film_colours_the_reflection() {
    for mode in MODES {
        let path = mode[1];
        let plain = centre(&format!("plain-{path}"), json!({}), mode);
        let zero = centre(&format!("zero-{path}"), json!({"KHR_materials_iridescence": {"iridescenceFactor": 1.0, "iridescenceThicknessMaximum": 0.0}}), mode);
        for c in 0..3 {
            assert!(plain[c] > 1e-3, "{path}: no reflection to compare ({plain:?})");
            assert!((zero[c] / plain[c] - 1.0).abs() < 1e-4, "{path} channel {c}: thickness 0 gives {} against the base's {}", zero[c], plain[c]);
        }
        // A 300 nm film of IOR 1.3 on glass: the interference's colour (channels apart
        // by more than a tenth), and more reflection than the bare glass's 4 %.
        let film = centre(&format!("film-{path}"), json!({"KHR_materials_iridescence": {"iridescenceFactor": 1.0, "iridescenceThicknessMaximum": 300.0}}), mode);
        let (lo, hi) = film.iter().fold((f64::MAX, 0.0f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        assert!(hi > 1.1 * lo, "{path}: a 300 nm film leaves the reflection grey: {film:?}");
    }
}

#[test]
fn the_textures_scale_the_factor_and_pick_the_thickness_between_minimum_and_maximum() {
    // The extension: factor x iridescenceTexture's R; thickness = mix(minimum, maximum,
    // iridescenceThicknessTexture's G), the maximum without that texture. So the texel
    // G = 0 with the range 300-800 nm is a 300 nm film, and R = 102 (0.4 exactly) with
    // factor 1 is factor 0.4. Checked against the same films given by their factors
    // (which the test above ties to the base Fresnel); the 800 nm film and factor 1 are
    // the answers of a path that ignored the textures, and must differ.
    let thin = json!({"KHR_materials_iridescence": {"iridescenceFactor": 1.0, "iridescenceThicknessMaximum": 300.0}});
    for mode in MODES {
        let path = mode[1];
        let want = centre(&format!("t300-{path}"), thin.clone(), mode);
        let thick = centre(&format!("t800-{path}"), json!({"KHR_materials_iridescence": {"iridescenceFactor": 1.0, "iridescenceThicknessMaximum": 800.0}}), mode);
        assert!(apart(want, thick) > 0.05, "{path}: 300 and 800 nm films look alike ({want:?}, {thick:?})");
        let textured = json!({"KHR_materials_iridescence": {"iridescenceFactor": 1.0, "iridescenceThicknessMinimum": 300.0, "iridescenceThicknessMaximum": 800.0}});
        let got = centre_textured(&format!("thickness-texture-{path}"), textured, &[("iridescenceThicknessTexture", [255, 0, 255, 255])], mode);
        assert_same(got, want, &format!("{path}: the thickness texture's G = 0"));
        let weak = centre(&format!("f04-{path}"), json!({"KHR_materials_iridescence": {"iridescenceFactor": 0.4, "iridescenceThicknessMaximum": 300.0}}), mode);
        assert!(apart(weak, want) > 0.05, "{path}: factors 0.4 and 1 look alike ({weak:?}, {want:?})");
        let got = centre_textured(&format!("factor-texture-{path}"), thin.clone(), &[("iridescenceTexture", [102, 255, 255, 255])], mode);
        assert_same(got, weak, &format!("{path}: the factor texture's R = 0.4"));
    }
}

#[test]
fn iridescence_suzanne_renders_with_no_warning() {
    let Some(dir) = kagami::testdata::gltf_samples_or_skip("iridescence_suzanne_renders_with_no_warning") else { return };
    let file = dir.join("IridescenceSuzanne/glTF-Binary/IridescenceSuzanne.glb");
    let out_dir = scratch("iridescence-suzanne");
    let out = run_ok(&["render", file.to_str().unwrap(), "--size", "128x96", "--out", out_dir.join("f.png").to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("KHR_materials_iridescence"), "{stderr}");
}
