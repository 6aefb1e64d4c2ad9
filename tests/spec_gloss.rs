//! KHR_materials_pbrSpecularGlossiness, converted at load to glTF's dielectric with f0 =
//! the specular colour (metallic 0, base colour = diffuse, roughness = 1 - glossiness):
//! checked against the closed forms of that definition.

mod common;
use common::gltf_builder::Gltf;
use common::*;
use serde_json::json;

/// The samples' π, as a light colour: a Lambert pixel under normal incidence then reads
/// its albedo.
const BOOK_PI: &str = "3.1415926";

fn centre(name: &str, material: serde_json::Value, light: &str) -> [f64; 3] {
    let dir = scratch(&format!("spec-gloss-{name}"));
    let mut g = Gltf::default();
    let m = g.material(material);
    g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, m, &[]);
    g.extensions_used = vec!["KHR_materials_pbrSpecularGlossiness".into()];
    let file = dir.join("scene.gltf");
    g.write(&file);
    let exr = dir.join("f.exr");
    let out = run_ok(&[
        "render", file.to_str().unwrap(), "--size", "9x9", "--camera", "eye=0,0,2,target=0,0,0,up=0,1,0", "--fov", "1", "--light", light, "--ambient", "0", "--env", "none", "--shadows", "off",
        "--ao", "off", "--multiscatter", "off", "--exr", exr.to_str().unwrap(), "--out", dir.join("f.png").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("warning"), "{name}: {stderr}");
    let p = read_exr(&exr).px(4, 4);
    [p[0] as f64, p[1] as f64, p[2] as f64]
}

#[test]
fn the_specular_colour_is_the_f0_and_the_diffuse_colour_the_base() {
    // Black diffuse, lit and seen head on: only the specular lobe, F(1) D V N.L E with
    // F(1) = f0; against glTF's default dielectric (f0 0.04, the same roughness) the
    // ratio is specularFactor / 0.04 per channel.
    let light = format!("dir=0,0,-1,color={BOOK_PI}");
    let sg = |specular: [f64; 3], diffuse: [f64; 4]| json!({"extensions": {"KHR_materials_pbrSpecularGlossiness": {"diffuseFactor": diffuse, "specularFactor": specular, "glossinessFactor": 0.5}}});
    let plain = centre("plain", json!({"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0, "roughnessFactor": 0.5}}), &light);
    let spec = [0.5, 0.25, 0.08];
    let coloured = centre("specular", sg(spec, [0.0, 0.0, 0.0, 1.0]), &light);
    for c in 0..3 {
        let want = spec[c] / 0.04;
        assert!(plain[c] > 1e-3 && (coloured[c] / plain[c] / want - 1.0).abs() < 1e-4, "channel {c}: ratio {} vs {want}", coloured[c] / plain[c]);
    }
    // No specular (f0 0, so F = 0 at every angle): the diffuse colour alone, under a
    // light of colour pi at normal incidence, is the pixel.
    let diffuse = [0.8, 0.4, 0.2];
    let matte = centre("diffuse", sg([0.0; 3], [diffuse[0], diffuse[1], diffuse[2], 1.0]), &light);
    for c in 0..3 {
        assert!((matte[c] - diffuse[c]).abs() < 1e-5, "channel {c}: {} vs the diffuse colour {}", matte[c], diffuse[c]);
    }
}
