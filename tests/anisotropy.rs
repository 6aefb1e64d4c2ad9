//! KHR_materials_anisotropy in the raster paths and the path tracer, checked against the f64 mirror of the
//! anisotropic lobe (kagami::brdf::anisotropic_specular, itself checked against the
//! isotropic GGX and for normalization in its unit tests).

mod common;
use common::gltf_builder::Gltf;
use common::*;
use glam::DVec3;
use serde_json::json;

/// The light's tilt from the quad's normal, toward its tangent (+X) or its bitangent (+Y).
const TILT_DEG: f64 = 30.0;
const ROUGHNESS: f64 = 0.4;

/// The centre pixel of a black dielectric quad (facing +Z, its tangent +X from its UVs)
/// with `ext` as its material extensions, seen head on and lit by one directional light
/// from `l` (unit, toward the light): the specular lobe alone (no diffuse, no
/// environment, no multi-scatter extra), F D V N.L E. `texture`: an RGBA8 texel put in
/// the extension's anisotropyTexture (2x2, nearest).
fn centre_textured(name: &str, ext: serde_json::Value, texture: Option<[u8; 4]>, l: DVec3, mode: &[&str]) -> f64 {
    let dir = scratch(&format!("anisotropy-{name}"));
    let mut g = Gltf::default();
    let mut ext = ext;
    if let Some(texel) = texture {
        let t = g.texture(2, 2, texel.repeat(4), json!({"magFilter": 9728, "minFilter": 9728}));
        ext["KHR_materials_anisotropy"]["anisotropyTexture"] = json!({"index": t});
    }
    let m = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0, "roughnessFactor": ROUGHNESS}, "extensions": ext}));
    g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, m, &[]);
    g.extensions_used = vec!["KHR_materials_anisotropy".into()];
    let file = dir.join("scene.gltf");
    g.write(&file);
    let exr = dir.join("f.exr");
    let light = format!("dir={},{},{},color=1", -l.x, -l.y, -l.z);
    let png = dir.join("f.png");
    let mut args = vec![
        "render", file.to_str().unwrap(), "--size", "9x9", "--camera", "eye=0,0,2,target=0,0,0,up=0,1,0", "--fov", "1", "--light", &light, "--ambient", "0", "--env", "none", "--shadows",
        "off", "--ao", "off", "--multiscatter", "off", "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap(),
    ];
    args.extend_from_slice(mode);
    let out = run_ok(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("anisotropy"), "{name}: {stderr}");
    read_exr(&exr).px(4, 4)[0] as f64
}

fn centre(name: &str, ext: serde_json::Value, l: DVec3, mode: &[&str]) -> f64 {
    centre_textured(name, ext, None, l, mode)
}

/// The raster's two paths and the path tracer.
const MODES: [&[&str]; 3] = [&["--path", "forward"], &["--path", "compute"], &["--integrator", "path", "--spp", "64", "--max-bounces", "1"]];

fn tilted(along_x: bool) -> DVec3 {
    let (s, c) = TILT_DEG.to_radians().sin_cos();
    if along_x {
        DVec3::new(s, 0.0, c)
    } else {
        DVec3::new(0.0, s, c)
    }
}

/// The mirror's ratio of the lobe lit along X to the lobe lit along Y, with direction `t`.
fn mirror_ratio(strength: f64, t: DVec3) -> f64 {
    let (n, v) = (DVec3::Z, DVec3::Z);
    kagami::brdf::anisotropic_specular(n, tilted(true), v, t, strength, ROUGHNESS) / kagami::brdf::anisotropic_specular(n, tilted(false), v, t, strength, ROUGHNESS)
}

#[test]
fn the_lobe_stretches_along_the_tangent_or_the_rotated_direction_as_the_f64_mirror_does() {
    // Lit from 30 degrees along the tangent or along the bitangent, head on: the Fresnel
    // and the cosine are the same, so the ratio of the two pixels is the ratio of the
    // lobe's D V, which the mirror gives. anisotropyRotation pi/2 turns the direction
    // onto the bitangent and inverts the ratio; strength 0.8 at roughness 0.4 makes it
    // far from 1 (a swapped axis or a missed rotation fails by a factor of several).
    // The path tracer too: one bounce, so the pixel is its estimate of the light alone
    // (deterministic for a directional light, but for the jitter inside the pixel: at 4
    // paths the ratio came 0.25 % off, at 64 within the raster's 0.2 %).
    let strength = 0.8;
    for mode in MODES {
        let path = mode[1];
        for (name, rotation, t) in [("along-t", 0.0, DVec3::X), ("rotated", std::f64::consts::FRAC_PI_2, DVec3::Y)] {
            let ext = json!({"KHR_materials_anisotropy": {"anisotropyStrength": strength, "anisotropyRotation": rotation}});
            let x = centre(&format!("{name}-{path}-x"), ext.clone(), tilted(true), mode);
            let y = centre(&format!("{name}-{path}-y"), ext, tilted(false), mode);
            let want = mirror_ratio(strength, t);
            assert!((want - 1.0).abs() > 0.5, "{name}: the mirror's ratio {want} must tell the axes apart");
            assert!(x > 0.0 && y > 0.0, "{name} {path}: no highlight ({x}, {y})");
            eprintln!("{name} {path}: ratio {} against the mirror's {want}", x / y);
            assert!(((x / y) / want - 1.0).abs() < 2e-3, "{name} {path}: the pixels' ratio {} vs the mirror's {want}", x / y);
        }
    }
}

#[test]
fn the_texture_turns_the_direction_and_scales_the_strength_as_the_f64_mirror_says() {
    // anisotropyTexture's RG is the direction in the tangent frame ((1, -0.498) for the
    // texel (255, 64): 26.5 degrees below the tangent), its B the strength's scale (204:
    // 0.8); rotation 0. Both read exactly from 8 bits: the mirror gets the same numbers.
    // A path that ignored the texture would give the along-the-tangent ratio at strength
    // 1 (the mirror's 1/3.6 against 1/1.9 here).
    let texel = [255u8, 64, 204, 255];
    let t = DVec3::new(1.0, 2.0 * 64.0 / 255.0 - 1.0, 0.0).normalize();
    let strength = 204.0 / 255.0;
    let want = mirror_ratio(strength, t);
    let ignored = mirror_ratio(1.0, DVec3::X);
    assert!((want / ignored - 1.0).abs() > 0.2, "the mirror's ratios {want} and {ignored} must tell the texture's use apart");
    for mode in MODES {
        let path = mode[1];
        let ext = json!({"KHR_materials_anisotropy": {"anisotropyStrength": 1.0}});
        let x = centre_textured(&format!("texture-{path}-x"), ext.clone(), Some(texel), tilted(true), mode);
        let y = centre_textured(&format!("texture-{path}-y"), ext, Some(texel), tilted(false), mode);
        assert!(x > 0.0 && y > 0.0, "{path}: no highlight ({x}, {y})");
        eprintln!("texture {path}: ratio {} against the mirror's {want}", x / y);
        assert!(((x / y) / want - 1.0).abs() < 2e-3, "{path}: the pixels' ratio {} vs the mirror's {want} (the texture ignored: {ignored})", x / y);
    }
}

#[test]
fn a_vanishing_strength_shades_as_the_isotropic_lobe() {
    // The anisotropic code path (the feature on) at strength 1e-4 against the plain
    // isotropic material: at = mix(a, 1, 1e-8) = a to 1e-8.
    for along_x in [true, false] {
        let an = centre(&format!("faint-{along_x}"), json!({"KHR_materials_anisotropy": {"anisotropyStrength": 1e-4}}), tilted(along_x), MODES[0]);
        let iso = centre(&format!("iso-{along_x}"), json!({}), tilted(along_x), MODES[0]);
        assert!(iso > 0.0 && ((an / iso) - 1.0).abs() < 1e-4, "along x {along_x}: {an} vs the isotropic {iso}");
    }
}

#[test]
fn the_anisotropy_models_render_with_no_warning() {
    let Some(dir) = kagami::testdata::gltf_samples_or_skip("the_anisotropy_models_render_with_no_warning") else { return };
    for m in ["AnisotropyStrengthTest", "AnisotropyRotationTest"] {
        let file = dir.join(m).join(format!("glTF-Binary/{m}.glb"));
        let out_dir = scratch(&format!("anisotropy-{m}"));
        let out = run_ok(&["render", file.to_str().unwrap(), "--size", "128x96", "--out", out_dir.join("f.png").to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("KHR_materials_anisotropy"), "{m}: {stderr}");
    }
}
