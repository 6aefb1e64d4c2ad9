//! KHR_materials_diffuse_transmission (glsl/include/diffuse_transmission.glsl) against
//! the extension's own definition written out here: the dielectric base is
//! mix(diffuse_brdf(base), diffuse_btdf(c), dt) under the specular layer's Fresnel, so
//! a plane seen head on with a light straight behind it shows (1 - F0) c E/π dt, and
//! with the constant ambient A alone (1 - dt) base A + dt c A. Scenes built in code,
//! on the forward and visibility-buffer paths and the path tracer.

mod common;
use common::gltf_builder::Gltf;
use common::*;
use serde_json::json;

/// glTF's dielectric at IOR 1.5: f0 = ((1.5 - 1) / (1.5 + 1))^2.
const F0: f64 = 0.04;
/// The transmitted colour of the tests.
const COLOR: [f64; 3] = [0.8, 0.5, 0.2];
/// Relative tolerance of the raster's closed forms: fp32 shading, the centre pixel's
/// view a hair off the normal (a 4° field of view over 9 pixels).
const REL: f64 = 2e-3;

/// A quad (z = 0, facing +z, white, `roughness`) with the diffuse transmission `ext`,
/// seen head on from z = 2: the frame's centre pixel (linear RGB) under `args` (lights,
/// ambient, an environment: none unless they give one), `textures` (name → RGBA8 2x2 image) put in the extension's texture slots.
fn centre(name: &str, ext: serde_json::Value, textures: &[(&str, [u8; 4])], args: &[&str]) -> [f64; 3] {
    let dir = scratch(&format!("diffuse-transmission-{name}"));
    let mut g = Gltf::default();
    let mut ext = ext;
    for &(key, texel) in textures {
        let t = g.texture(2, 2, texel.repeat(4), json!({"magFilter": 9728, "minFilter": 9728}));
        ext[key] = json!({"index": t});
    }
    let m = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0.0, "roughnessFactor": 0.5}, "extensions": {"KHR_materials_diffuse_transmission": ext}}));
    g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, m, &[]);
    g.extensions_used = vec!["KHR_materials_diffuse_transmission".into()];
    let path = dir.join("scene.gltf");
    g.write(&path);
    let (exr, png) = (dir.join("f.exr"), dir.join("f.png"));
    let mut all = vec!["render", path.to_str().unwrap(), "--size", "9x9", "--camera", "eye=0,0,2,target=0,0,0,up=0,1,0", "--fov", "4", "--shadows", "off", "--ao", "off", "--multiscatter", "off"];
    if !args.contains(&"--env") {
        all.extend(["--env", "none"]);
    }
    all.extend_from_slice(args);
    all.extend_from_slice(&["--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap()]);
    let out = run_ok(&all);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("warning"), "{name}: {stderr}");
    let p = read_exr(&exr).px(4, 4);
    [p[0] as f64, p[1] as f64, p[2] as f64]
}

fn assert_near(got: [f64; 3], want: [f64; 3], what: &str) {
    for c in 0..3 {
        assert!((got[c] - want[c]).abs() <= REL * want[c].abs().max(1e-2), "{what} channel {c}: {} vs the definition's {} (all: {got:?} vs {want:?})", got[c], want[c]);
    }
}

/// A directional light straight behind the plane (travelling +z, towards the camera) of
/// illuminance π, so that E/π = 1; no ambient.
const BEHIND: [&str; 4] = ["--light", "dir=0,0,1,color=3.14159265358979", "--ambient", "0"];

#[test]
fn light_behind_comes_through_by_one_minus_fresnel_times_the_colour() {
    // The raster's two paths, and the path tracer (its next-event estimate of the light
    // through the back lobe; one bounce: nothing else is lit).
    let modes: [&[&str]; 3] = [&["--path", "forward"], &["--path", "compute"], &["--integrator", "path", "--spp", "4", "--max-bounces", "1"]];
    for dt in [1.0, 0.25] {
        for mode in modes {
            let ext = json!({"diffuseTransmissionFactor": dt, "diffuseTransmissionColorFactor": COLOR});
            let mut args = BEHIND.to_vec();
            args.extend(mode);
            let path = mode[1];
            let got = centre(&format!("behind-{dt}-{path}"), ext, &[], &args);
            // Head on, the light mirrored through the plane is the view: V.H' = 1, F = F0.
            let want = COLOR.map(|c| (1.0 - F0) * c * dt);
            assert_near(got, want, &format!("dt {dt} on {path}"));
        }
    }
}

#[test]
fn the_ambient_splits_between_the_base_and_the_transmitted_colour() {
    let a = 0.5;
    let amb = a.to_string();
    let dt = 0.4;
    let ext = json!({"diffuseTransmissionFactor": dt, "diffuseTransmissionColorFactor": COLOR});
    let got = centre("ambient", ext, &[], &["--light", "dir=0,0,-1,color=0", "--ambient", &amb]);
    let want = COLOR.map(|c| (1.0 - dt) * a + dt * c * a);
    assert_near(got, want, "the constant ambient");
}

/// How far llvmpipe's sRGB decode of a texel may be from the exact curve: it decodes by
/// a polynomial (measured 0.36 % off at 128/255). Linear data read as sRGB, or sRGB read
/// as data, would be 130 % off at 128.
const SRGB_DECODE_REL: f64 = 1e-2;

#[test]
fn the_textures_multiply_the_factors() {
    // The factor texture's alpha (its RGB unused) and the colour texture's RGB, sRGB:
    // 255 and 0 decode exactly, 128 to 0.2159 (0.502 if it were read as data).
    // On the raster's two paths and the path tracer (which decodes sRGB by the exact
    // curve itself, filtering texels from a buffer).
    let modes: [&[&str]; 3] = [&["--path", "forward"], &["--path", "compute"], &["--integrator", "path", "--spp", "4", "--max-bounces", "1"]];
    for mode in modes {
        let path = mode[1];
        let ext = json!({"diffuseTransmissionFactor": 1.0, "diffuseTransmissionColorFactor": [1.0, 1.0, 1.0]});
        let mut args = BEHIND.to_vec();
        args.extend(mode);
        let got = centre(&format!("textures-{path}"), ext, &[("diffuseTransmissionTexture", [0, 0, 0, 128]), ("diffuseTransmissionColorTexture", [255, 128, 0, 255])], &args);
        let dt = 128.0 / 255.0;
        let srgb_128 = ((128.0 / 255.0 + 0.055) / 1.055f64).powf(2.4);
        let want = [1.0, srgb_128, 0.0].map(|c| (1.0 - F0) * c * dt);
        assert_near([got[0], 0.0, got[2]], [want[0], 0.0, want[2]], &format!("{path}: the textures' exact texels"));
        assert!((got[1] - want[1]).abs() <= SRGB_DECODE_REL * want[1], "{path}: the colour texture's 128, read as sRGB: {} vs {}", got[1], want[1]);
    }
}

#[test]
fn without_the_extension_nothing_comes_through() {
    // A factor of 0 is the extension's default: the light behind stays behind.
    let got = centre("none", json!({"diffuseTransmissionColorFactor": COLOR}), &[], &BEHIND);
    assert!(got.iter().all(|&v| v.abs() < 1e-6), "{got:?}");
}

/// How far the raster's split sum may be from the path tracer's converged integral of
/// the same lobes under a uniform sky: the split sum weighs the diffuse lobes by
/// 1 - E_spec (the specular albedo), where the integral has the mean of 1 - F(V.H) over
/// each hemisphere (measured 0.5-0.7 % at roughness 0.5), and 4096 paths leave about 0.4 % of noise.
const SPLIT_SUM_VS_PATH_REL: f64 = 0.02;

#[test]
fn the_path_tracer_and_the_raster_agree_under_a_uniform_sky() {
    // Both sides of the plane see the sky: the front through the reflection lobes (a
    // share 1 - dt of the diffuse), the back through the diffuse transmission. The path
    // tracer samples the back lobe (and weighs the sky's own samples behind the plane
    // against it).
    let ext = json!({"diffuseTransmissionFactor": 0.7, "diffuseTransmissionColorFactor": COLOR});
    let sky = ["--env", "uniform=1", "--light", "dir=0,0,-1,color=0", "--ambient", "0"];
    let raster = centre("sky-raster", ext.clone(), &[], &sky);
    let mut path_args = sky.to_vec();
    path_args.extend(["--integrator", "path", "--spp", "4096", "--max-bounces", "1", "--seed", "5"]);
    let path = centre("sky-path", ext, &[], &path_args);
    eprintln!("uniform sky: raster {raster:?}, path tracer {path:?}");
    for c in 0..3 {
        assert!((raster[c] - path[c]).abs() <= SPLIT_SUM_VS_PATH_REL * path[c], "channel {c}: raster {} vs path tracer {} ({raster:?} vs {path:?})", raster[c], path[c]);
    }
}

#[test]
fn inspect_lists_the_slots_and_factors() {
    let dir = scratch("diffuse-transmission-inspect");
    let mut g = Gltf::default();
    let m = g.material(json!({"extensions": {"KHR_materials_diffuse_transmission": {"diffuseTransmissionFactor": 0.25, "diffuseTransmissionColorFactor": [0.5, 0.25, 1.0]}}}));
    g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, m, &[]);
    g.extensions_used = vec!["KHR_materials_diffuse_transmission".into()];
    let path = dir.join("scene.gltf");
    g.write(&path);
    let out = run(&["inspect", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    for want in ["diffuse transmission: ", "diffuse transmission colour: ", "diffuse transmission factor: ", "KHR_materials_diffuse_transmission (used): supported"] {
        assert!(text.contains(want), "inspect lacks '{want}':\n{text}");
    }
    let line = |label: &str| text.lines().find(|l| l.trim_start().starts_with(label)).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string());
    assert_eq!(line("diffuse transmission factor").as_deref(), Some("0.25"));
    assert_eq!(line("diffuse transmission colour factor").as_deref(), Some("[0.5, 0.25, 1]"));
}
