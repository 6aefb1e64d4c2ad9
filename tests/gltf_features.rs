//! glTF features on scenes built in code (tests/common/gltf_builder.rs), each checked
//! against pixels computed independently (closed forms).

mod common;
use common::gltf_builder::Gltf;
use common::*;
use serde_json::json;

/// The samples' π (3.1415926): a light of this colour makes `lambert`'s pixel equal the
/// albedo under normal incidence, albedo · colour · N·L / π.
const BOOK_PI: &str = "3.1415926";

/// Half a step of 8-bit sRGB near linear 0.5 (bytes 187 and 188 decode to 0.4969 and
/// 0.5029): how far the nearest byte to a linear mean can be from it.
const SRGB8_HALF_STEP_AT_HALF: f32 = 0.0031;
/// The shading's own rounding on top of a decoded texel (fp32 through the light and the
/// frame's fp32 EXR): far below the 0.006 between two bytes' decodes.
const SRGB_READ_SLACK: f32 = 1e-5;

/// A `size`-pixel square frame looking down −Z from (0, 0, 1) at 90°: the plane z = 0
/// from −1 to 1 fills it.
fn render_square(dir: &std::path::Path, gltf: &std::path::Path, size: u32, extra: &[&str]) -> Frame {
    let exr = dir.join("f.exr");
    let s = format!("{size}x{size}");
    let mut args = vec![
        "render", gltf.to_str().unwrap(), "--size", &s, "--camera", "eye=0,0,1,target=0,0,0,up=0,1,0", "--fov", "90", "--exr", exr.to_str().unwrap(), "--out",
    ];
    let png = dir.join("f.png");
    args.push(png.to_str().unwrap());
    // These scenes' expected pixels are closed forms of their lights alone: no
    // environment (glTF files otherwise get the studio), and the single-scatter BRDF as
    // the spec writes it (the multi-scatter compensation is tests/ibl.rs's).
    if !extra.contains(&"--env") {
        args.extend_from_slice(&["--env", "none"]);
    }
    if !extra.contains(&"--multiscatter") {
        args.extend_from_slice(&["--multiscatter", "off"]);
    }
    args.extend_from_slice(extra);
    run_ok(&args);
    read_exr(&exr)
}

#[test]
fn a_minified_srgb_checkerboard_averages_to_the_linear_mean() {
    let dir = scratch("gltf-srgb-mips");
    let mut g = Gltf::default();
    // 256² one-texel black/white checker over a quad twice the frame: 4 pixels see 128
    // texels, 32 a pixel, so the sampler reads mip level 5 (every level >= 1 of such a
    // checker is its mean).
    let n = 256u32;
    let checker = (0..n * n).flat_map(|i| if (i % n + i / n) % 2 == 0 { [0u8, 0, 0, 255] } else { [255, 255, 255, 255] }).collect();
    let tex = g.texture(n, n, checker, json!({"magFilter": 9729, "minFilter": 9987}));
    let m = g.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": tex}, "metallicFactor": 0.0}}));
    g.quad((-2.0, -2.0, 2.0, 2.0), 0.0, m, &[]);
    let path = dir.join("checker.gltf");
    g.write(&path);
    let light = format!("dir=0,0,-1,color={BOOK_PI}");
    let f = render_square(&dir, &path, 4, &["--shading", "lambert", "--color", "linear", "--light", &light]);
    // The levels hold the byte nearest the linear mean: 187 or 188. What the device reads
    // for those bytes, each from a one-texel texture in the same frame: Vulkan does not
    // fix the precision of the sRGB decode (lavapipe's is exact, 0.4969 and 0.5029;
    // NVIDIA's read the checker 0.5039).
    let decoded = |byte: u8| {
        let mut g = Gltf::default();
        let tex = g.texture(1, 1, vec![byte, byte, byte, 255], json!({"magFilter": 9729, "minFilter": 9987}));
        let m = g.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": tex}, "metallicFactor": 0.0}}));
        g.quad((-2.0, -2.0, 2.0, 2.0), 0.0, m, &[]);
        let path = dir.join(format!("byte{byte}.gltf"));
        g.write(&path);
        render_square(&dir, &path, 4, &["--shading", "lambert", "--color", "linear", "--light", &light]).px(1, 1)[0]
    };
    let (lo, hi) = (decoded(187), decoded(188));
    assert!(lo < hi && (lo - 0.5).abs() <= 2.0 * SRGB8_HALF_STEP_AT_HALF && (hi - 0.5).abs() <= 2.0 * SRGB8_HALF_STEP_AT_HALF, "bytes 187, 188 read {lo}, {hi}");
    for y in 0..4 {
        for x in 0..4 {
            let p = f.px(x, y);
            assert_eq!(p[3], 1.0);
            for c in 0..3 {
                // The byte average (128) would read 0.216.
                assert!(p[c] >= lo - SRGB_READ_SLACK && p[c] <= hi + SRGB_READ_SLACK, "pixel ({x},{y}) channel {c}: {} (bytes 187 and 188 read {lo} and {hi}; the linear mean is 0.5)", p[c]);
            }
        }
    }
    // Book colour reads the same texture as UNORM, whose mean is the byte mean 128/255.
    let f = render_square(&dir, &path, 4, &["--shading", "lambert", "--color", "book", "--light", &light]);
    let p = f.px(1, 1);
    assert!((p[0] - 128.0 / 255.0).abs() < 1e-3, "book colour: {}", p[0]);
}

#[test]
fn a_hand_placed_camera_gets_near_and_far_from_its_own_eye() {
    // A red quad 0.05 in front of the eye on the left half of the view, a green one
    // 40 away behind everything. The automatic framing of these bounds (radius 143) puts
    // its near plane 268 from its eye: kept for this eye, it would clip both quads.
    let dir = scratch("gltf-camera-near-far");
    let mut g = Gltf::default();
    let red = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1], "metallicFactor": 0.0}}));
    let green = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0, 1, 0, 1], "metallicFactor": 0.0}}));
    g.quad((-1.0, -1.0, 0.0, 1.0), 0.95, red, &[]);
    g.quad((-100.0, -100.0, 100.0, 100.0), -39.0, green, &[]);
    let path = dir.join("near-far.gltf");
    g.write(&path);
    let light = format!("dir=0,0,-1,color={BOOK_PI}");
    let f = render_square(&dir, &path, 16, &["--shading", "lambert", "--color", "linear", "--light", &light]);
    let (left, right) = (f.px(3, 8), f.px(12, 8));
    assert_eq!((left[3], right[3]), (1.0, 1.0), "both halves covered");
    assert!(left[0] > 0.99 && left[1] < 1e-6, "near quad clipped: {left:?}");
    assert!(right[1] > 0.99 && right[0] < 1e-6, "far quad clipped: {right:?}");
}


/// The light colour that makes `lambert`'s pixel the albedo under normal incidence.
const UNIT_LAMBERT_LIGHT: &str = "dir=0,0,-1,color=3.1415926";
/// fp32 shading of one light and one texture read: a few ulps of values near 1.
const SHADE_TOL: f32 = 1e-5;

fn near(a: f32, b: f32) -> bool {
    (a - b).abs() <= SHADE_TOL * b.abs().max(1.0)
}

#[test]
fn a_double_sided_back_face_is_drawn_and_lit_with_its_normal_flipped() {
    let dir = scratch("gltf-double-sided");
    let mut g = Gltf::default();
    let two = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.4, 0.2, 1], "metallicFactor": 0.0}, "doubleSided": true}));
    let one = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.4, 0.2, 1], "metallicFactor": 0.0}}));
    // Both show the camera their back; the light shines on that side.
    g.quad_facing((-1.0, -1.0, 0.0, 1.0), 0.0, two, &[], true);
    g.quad_facing((0.0, -1.0, 1.0, 1.0), 0.0, one, &[], true);
    let path = dir.join("double-sided.gltf");
    g.write(&path);
    for p in ["forward", "compute", "gbuffer"] {
        let f = render_square(&dir, &path, 16, &["--shading", "lambert", "--color", "linear", "--light", UNIT_LAMBERT_LIGHT, "--path", p]);
        let (left, right) = (f.px(4, 8), f.px(12, 8));
        assert!(left[3] == 1.0 && near(left[0], 0.6) && near(left[1], 0.4) && near(left[2], 0.2), "{p}: double-sided back face {left:?}");
        assert_eq!(right[3], 0.0, "{p}: a single-sided back face must be culled: {right:?}");
    }
}

#[test]
fn alpha_mask_cuts_at_the_cutoff() {
    let dir = scratch("gltf-alpha-mask");
    let mut g = Gltf::default();
    // Four texels of alpha 0.2, 0.4, 0.6, 0.8 (bytes 51, 102, 153, 204) across the quad,
    // read nearest: with the cutoff 0.5 the left half is cut.
    let px: Vec<u8> = [51u8, 102, 153, 204].iter().flat_map(|&a| [255, 255, 255, a]).collect();
    let tex = g.texture(4, 1, px, json!({"magFilter": 9728, "minFilter": 9728}));
    let m = g.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": tex}, "baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0.0}, "alphaMode": "MASK", "alphaCutoff": 0.5}));
    g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, m, &[]);
    let path = dir.join("mask.gltf");
    g.write(&path);
    for p in ["forward", "compute", "gbuffer"] {
        let f = render_square(&dir, &path, 16, &["--shading", "lambert", "--color", "linear", "--light", UNIT_LAMBERT_LIGHT, "--path", p]);
        for x in 0..16 {
            let v = f.px(x, 8);
            if x < 8 {
                assert_eq!(v[3], 0.0, "{p}: column {x} is below the cutoff: {v:?}");
            } else {
                assert!(v[3] == 1.0 && near(v[0], 0.5), "{p}: column {x} is above the cutoff, opaque: {v:?}");
            }
        }
    }
}

#[test]
fn blended_quads_are_composited_back_to_front_premultiplied() {
    let dir = scratch("gltf-alpha-blend");
    let mut g = Gltf::default();
    let mat = |g: &mut Gltf, c: [f32; 3]| g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [c[0], c[1], c[2], 0.5], "metallicFactor": 0.0}, "alphaMode": "BLEND"}));
    let (red, green, blue) = (mat(&mut g, [1.0, 0.0, 0.0]), mat(&mut g, [0.0, 1.0, 0.0]), mat(&mut g, [0.0, 0.0, 1.0]));
    // In the file: front (blue), back (red), middle (green); each covers the whole view.
    g.quad((-5.0, -5.0, 5.0, 5.0), 0.5, blue, &[]);
    g.quad((-5.0, -5.0, 5.0, 5.0), -0.5, red, &[]);
    g.quad((-5.0, -5.0, 5.0, 5.0), 0.0, green, &[]);
    let path = dir.join("blend.gltf");
    g.write(&path);
    let f = render_square(&dir, &path, 8, &["--shading", "lambert", "--color", "linear", "--light", UNIT_LAMBERT_LIGHT]);
    // "over", back to front, from the clear (0,0,0,0): red, then green, then blue at 0.5.
    let mut want = [0.0f32; 4];
    for c in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] {
        for k in 0..3 {
            want[k] = c[k] * 0.5 + want[k] * 0.5;
        }
        want[3] = 0.5 + want[3] * 0.5;
    }
    assert_eq!(want, [0.125, 0.25, 0.5, 0.875]);
    for y in 0..8 {
        for x in 0..8 {
            let v = f.px(x, y);
            assert!((0..4).all(|k| near(v[k], want[k])), "pixel ({x},{y}): {v:?}, composited back to front {want:?}");
        }
    }
}

#[test]
fn vertex_colours_multiply_the_base_colour_in_every_encoding() {
    let dir = scratch("gltf-color0");
    let mut g = Gltf::default();
    let m = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0.5, 1.0, 1.0, 1], "metallicFactor": 0.0}}));
    // Normalized u8 RGBA (255, 102, 51, 255), normalized u16 RGBA, float RGB.
    let u8s: Vec<u8> = [255u8, 102, 51, 255].repeat(4);
    let c8 = g.normalized(&u8s, 5121, "VEC4", 4);
    let u16s: Vec<u8> = [65535u16, 13107, 52428, 65535].repeat(4).iter().flat_map(|v| v.to_le_bytes()).collect();
    let c16 = g.normalized(&u16s, 5123, "VEC4", 4);
    let cf = g.floats(&[0.25f32, 0.75, 1.0].repeat(4), "VEC3", 3);
    g.quad((-1.0, -1.0, -0.4, 1.0), 0.0, m, &[("COLOR_0", c8)]);
    g.quad((-0.3, -1.0, 0.3, 1.0), 0.0, m, &[("COLOR_0", c16)]);
    g.quad((0.4, -1.0, 1.0, 1.0), 0.0, m, &[("COLOR_0", cf)]);
    let path = dir.join("color0.gltf");
    g.write(&path);
    let want = [[0.5, 0.4, 0.2], [0.5, 0.2, 0.8], [0.125, 0.75, 1.0]];
    for p in ["forward", "compute", "gbuffer"] {
        let f = render_square(&dir, &path, 20, &["--shading", "lambert", "--color", "linear", "--light", UNIT_LAMBERT_LIGHT, "--path", p, "--stats"]);
        for (x, w) in [(3u32, want[0]), (10, want[1]), (17, want[2])] {
            let v = f.px(x, 10);
            assert!(v[3] == 1.0 && (0..3).all(|k| near(v[k], w[k])), "{p}: column {x}: {v:?}, want {w:?}");
        }
    }
}

#[test]
fn unlit_and_emissive_strength_give_their_colour_whatever_the_light() {
    let dir = scratch("gltf-unlit-emissive");
    let mut g = Gltf::default();
    let unlit = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0.3, 0.6, 0.9, 1]}, "extensions": {"KHR_materials_unlit": {}}}));
    let glow = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0},
        "emissiveFactor": [1.0, 0.5, 0.25], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}}}));
    g.quad((-1.0, -1.0, 0.0, 1.0), 0.0, unlit, &[]);
    g.quad((0.0, -1.0, 1.0, 1.0), 0.0, glow, &[]);
    g.extensions_used = vec!["KHR_materials_unlit".into(), "KHR_materials_emissive_strength".into()];
    let path = dir.join("unlit.gltf");
    g.write(&path);
    for p in ["forward", "compute", "gbuffer"] {
        // A strong light and ambient: unlit ignores both. The emissive quad is black with
        // no light (its dielectric specular would add to the emission).
        let f = render_square(&dir, &path, 16, &["--shading", "standard", "--light", "dir=0.3,0.2,-1,color=5", "--ambient", "0.5", "--path", p]);
        let v = f.px(4, 8);
        assert!(near(v[0], 0.3) && near(v[1], 0.6) && near(v[2], 0.9), "{p}: unlit {v:?}");
        let f = render_square(&dir, &path, 16, &["--shading", "standard", "--light", "dir=0,0,-1,color=0", "--ambient", "0", "--path", p]);
        let v = f.px(12, 8);
        assert!(near(v[0], 4.0) && near(v[1], 2.0) && near(v[2], 1.0), "{p}: emission x strength 4: {v:?}");
    }
}

/// A 4×4 texture whose texel (column c, row r) is (60c + 10, 60r + 10, 100)/255, read
/// nearest, so each pixel of a 4-pixel frame shows one texel exactly (UNORM in book
/// colour: byte/255).
fn texel_grid(g: &mut Gltf) -> usize {
    let px: Vec<u8> = (0..16u8).flat_map(|i| [60 * (i % 4) + 10, 60 * (i / 4) + 10, 100, 255]).collect();
    g.texture(4, 4, px, json!({"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071}))
}

/// Checks that pixel (x, y) of a 4×4 frame shows texel `texel(x, y)` = (column, row).
fn assert_texels(name: &str, f: &Frame, texel: impl Fn(u32, u32) -> (u32, u32)) {
    for y in 0..4 {
        for x in 0..4 {
            let (c, r) = texel(x, y);
            let want = [(60 * c + 10) as f32 / 255.0, (60 * r + 10) as f32 / 255.0, 100.0 / 255.0];
            let v = f.px(x, y);
            assert!(v[3] == 1.0 && (0..3).all(|k| near(v[k], want[k])), "{name}: pixel ({x},{y}) is {v:?}, texel ({c},{r}) is {want:?}");
        }
    }
}

/// KHR_texture_transform: translation * rotation * scale applied to (u, v, 1), the
/// rotation's rows (cos, sin) and (-sin, cos), the direction in which the Khronos
/// TextureTransformTest model's arrows point at its green markers (rendered and checked
/// by eye against the model's README: the other direction points them at the red ones).
fn spec_texture_transform(offset: [f64; 2], rotation: f64, scale: [f64; 2], uv: [f64; 2]) -> [f64; 2] {
    let (s, c) = rotation.sin_cos();
    let (u, v) = (uv[0] * scale[0], uv[1] * scale[1]);
    [c * u + s * v + offset[0], -s * u + c * v + offset[1]]
}

#[test]
fn texture_transforms_map_known_texels() {
    let dir = scratch("gltf-texture-transform");
    // (offset, rotation, scale): the top-right quarter; a quarter turn (and back into
    // [0,1]); the conformance model's 22.5 degrees with a shift.
    let cases = [("scale-offset", [0.5, 0.0], 0.0, [0.5, 0.5]), ("quarter-turn", [0.0, 1.0], std::f64::consts::FRAC_PI_2, [1.0, 1.0]), ("rotation", [0.2, -0.1], 0.392699, [0.8, 0.8])];
    for (name, offset, rotation, scale) in cases {
        let mut g = Gltf::default();
        let tex = texel_grid(&mut g);
        let transform = json!({"offset": offset, "rotation": rotation, "scale": scale});
        let m = g.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": tex, "extensions": {"KHR_texture_transform": transform}}, "metallicFactor": 0.0}}));
        g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, m, &[]);
        g.extensions_used = vec!["KHR_texture_transform".into()];
        g.extensions_required = vec!["KHR_texture_transform".into()];
        let path = dir.join(format!("{name}.gltf"));
        g.write(&path);
        // The texel each pixel centre lands on (the sampler clamps to the edge).
        let texel = |x: u32, y: u32| {
            let t = spec_texture_transform(offset, rotation, scale, [(x as f64 + 0.5) / 4.0, (y as f64 + 0.5) / 4.0]);
            let cell = |c: f64| ((c * 4.0).floor() as i64).clamp(0, 3) as u32;
            (cell(t[0]), cell(t[1]))
        };
        for p in ["forward", "compute", "gbuffer"] {
            let f = render_square(&dir, &path, 4, &["--shading", "lambert", "--color", "book", "--light", UNIT_LAMBERT_LIGHT, "--path", p]);
            assert_texels(&format!("{name} {p}"), &f, texel);
        }
    }
}

#[test]
fn a_texture_can_read_texcoord_1() {
    let dir = scratch("gltf-texcoord1");
    let mut g = Gltf::default();
    let tex = texel_grid(&mut g);
    let m = g.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": tex, "texCoord": 1}, "metallicFactor": 0.0}}));
    // TEXCOORD_1 mirrors TEXCOORD_0 in u: (1 - u, v).
    let uv1 = g.floats(&[1.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0], "VEC2", 2);
    g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, m, &[("TEXCOORD_1", uv1)]);
    let path = dir.join("texcoord1.gltf");
    g.write(&path);
    for p in ["forward", "compute", "gbuffer"] {
        let f = render_square(&dir, &path, 4, &["--shading", "lambert", "--color", "book", "--light", UNIT_LAMBERT_LIGHT, "--path", p]);
        assert_texels(&format!("texcoord1 {p}"), &f, |x, y| (3 - x, y));
    }
}

#[test]
fn ior_and_specular_scale_the_dielectric_f0() {
    // A black dielectric (no diffuse) seen and lit head on through a 10-degree view: every
    // pixel is F(V.H ~ 1) D Vis, so with everything else equal the ratio of two renders is
    // the ratio of their f0: KHR_materials_ior 2.0 gives (1/3)^2 / 0.04; specular weight
    // 0.5 with colour (1, 0.5, 0.25) gives 0.5 x the colour. (1 - V.H)^5 < 1e-12 here.
    let dir = scratch("gltf-ior-specular");
    let mut renders = Vec::new();
    for (name, ext) in [
        ("default", json!({})),
        ("ior", json!({"KHR_materials_ior": {"ior": 2.0}})),
        ("specular", json!({"KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1.0, 0.5, 0.25]}})),
    ] {
        let mut g = Gltf::default();
        let m = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0, "roughnessFactor": 0.5}, "extensions": ext}));
        g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, m, &[]);
        g.extensions_used = vec!["KHR_materials_ior".into(), "KHR_materials_specular".into()];
        let path = dir.join(format!("{name}.gltf"));
        g.write(&path);
        let exr = dir.join(format!("{name}.exr"));
        run_ok(&[
            "render", path.to_str().unwrap(), "--shading", "standard", "--size", "8x8", "--camera", "eye=0,0,2,target=0,0,0,up=0,1,0", "--fov", "10", "--light", "dir=0,0,-1,color=2",
            "--ambient", "0", "--env", "none", "--multiscatter", "off", "--exr", exr.to_str().unwrap(), "--out", dir.join("f.png").to_str().unwrap(),
        ]);
        renders.push(read_exr(&exr));
    }
    let want = [[(1.0f64 / 9.0) / 0.04; 3], [0.5, 0.25, 0.125]];
    for (k, w) in want.iter().enumerate() {
        for i in 0..64 {
            for c in 0..3 {
                let (a, b) = (renders[0].rgba[4 * i + c] as f64, renders[k + 1].rgba[4 * i + c] as f64);
                assert!(a > 1e-3, "pixel {i}: no highlight to compare ({a})");
                assert!((b / a - w[c]).abs() < 1e-5 * w[c], "case {k} pixel {i} channel {c}: ratio {} vs f0 ratio {}", b / a, w[c]);
            }
        }
    }
}

#[test]
fn clearcoat_over_a_black_base_and_over_a_white_one() {
    // Seen and lit head on at the centre pixel of a 3x3 frame (its ray is the view axis, so
    // N = V = L = H there): the coat (IOR 1.5, f0 0.04, roughness 0.5: alpha 0.25) reflects
    // c * 0.04 * D(1) Vis(1, 1) * E = c * 0.04 * (1 / (pi alpha^2)) * (1/4) * E, and lets
    // through the base times 1 - c * 0.04.
    let dir = scratch("gltf-clearcoat");
    let (c, alpha, e) = (0.8f64, 0.25f64, 2.0f64);
    let coat = c * 0.04 * (1.0 / (std::f64::consts::PI * alpha * alpha)) * 0.25 * e;
    let mut centre = Vec::new();
    for (name, base, coated) in [("black", json!([0, 0, 0, 1]), true), ("white", json!([1, 1, 1, 1]), false), ("white-coated", json!([1, 1, 1, 1]), true)] {
        let mut g = Gltf::default();
        // The black base is a metal of f0 0: F(V.H = 1) = 0, nothing of its own.
        let metallic = if name == "black" { 1.0 } else { 0.0 };
        let mut m = json!({"pbrMetallicRoughness": {"baseColorFactor": base, "metallicFactor": metallic, "roughnessFactor": 1.0}});
        if coated {
            m["extensions"] = json!({"KHR_materials_clearcoat": {"clearcoatFactor": c, "clearcoatRoughnessFactor": 0.5}});
            g.extensions_used = vec!["KHR_materials_clearcoat".into()];
        }
        let mat = g.material(m);
        g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, mat, &[]);
        let path = dir.join(format!("{name}.gltf"));
        g.write(&path);
        let exr = dir.join(format!("{name}.exr"));
        run_ok(&[
            "render", path.to_str().unwrap(), "--shading", "standard", "--size", "3x3", "--camera", "eye=0,0,2,target=0,0,0,up=0,1,0", "--fov", "2", "--light", "dir=0,0,-1,color=2",
            "--ambient", "0", "--env", "none", "--multiscatter", "off", "--exr", exr.to_str().unwrap(), "--out", dir.join("f.png").to_str().unwrap(),
        ]);
        centre.push(read_exr(&exr).px(1, 1));
    }
    for k in 0..3 {
        let black = centre[0][k] as f64;
        assert!((black - coat).abs() <= 1e-4 * coat, "channel {k}: coat over black {black}, closed form {coat}");
        let (white, coated) = (centre[1][k] as f64, centre[2][k] as f64);
        let want = white * (1.0 - c * 0.04) + coat;
        assert!((coated - want).abs() <= 1e-4 * want, "channel {k}: coated white {coated}, want {want} (uncoated {white})");
    }
}

/// KHR_materials_sheen's README formulas in f64: the Charlie distribution, the visibility
/// through the Lambda curve fit, and the directional-albedo fit of the albedo scaling.
mod sheen_reference {
    use std::f64::consts::PI;
    pub fn d_charlie(noh: f64, alpha: f64) -> f64 {
        (2.0 + 1.0 / alpha) * (1.0 - noh * noh).max(0.0).powf(0.5 / alpha) / (2.0 * PI)
    }
    fn l(x: f64, alpha: f64) -> f64 {
        let t = (1.0 - alpha) * (1.0 - alpha);
        let mix = |a: f64, b: f64| a + (b - a) * t;
        let (a, b, c, d, e) = (mix(21.5473, 25.3245), mix(3.82987, 3.32435), mix(0.19823, 0.16801), mix(-1.97760, -1.27393), mix(-4.32054, -4.85967));
        a / (1.0 + b * x.powf(c)) + d * x + e
    }
    fn lambda(cos: f64, alpha: f64) -> f64 {
        if cos < 0.5 { l(cos, alpha).exp() } else { (2.0 * l(0.5, alpha) - l(1.0 - cos, alpha)).exp() }
    }
    pub fn v_charlie(nov: f64, nol: f64, alpha: f64) -> f64 {
        1.0 / ((1.0 + lambda(nov, alpha) + lambda(nol, alpha)) * 4.0 * nov * nol)
    }
    pub fn albedo(nov: f64, alpha: f64) -> f64 {
        let c = 1.0 - nov;
        0.65584461 * c * c * c + 1.0 / (4.16526551 + (-7.97291361 * alpha.sqrt() + 6.33516894).exp())
    }
}

#[test]
fn sheen_adds_the_charlie_lobe_over_the_albedo_scaled_base() {
    // The centre pixel of a head-on 3x3 view (N = V), a light 60 degrees off the normal:
    // N.L = 1/2, N.H = cos 30. With sheen colour c and roughness 0.5 (alpha 0.25) the pixel
    // is the sheen-less render x (1 - max(c) E(1)) + c D(N.H) V(1, 1/2) E_light N.L.
    let dir = scratch("gltf-sheen");
    let (alpha, e, nol) = (0.25f64, 2.0f64, 0.5f64);
    let sheen_color = [1.0f64, 0.5, 0.25];
    let mut centre = Vec::new();
    for (name, sheen) in [("plain", false), ("sheen", true)] {
        let mut g = Gltf::default();
        let mut m = json!({"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0.0, "roughnessFactor": 1.0}});
        if sheen {
            m["extensions"] = json!({"KHR_materials_sheen": {"sheenColorFactor": sheen_color, "sheenRoughnessFactor": 0.5}});
            g.extensions_used = vec!["KHR_materials_sheen".into()];
        }
        let mat = g.material(m);
        g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, mat, &[]);
        let path = dir.join(format!("{name}.gltf"));
        g.write(&path);
        let exr = dir.join(format!("{name}.exr"));
        run_ok(&[
            "render", path.to_str().unwrap(), "--shading", "standard", "--size", "3x3", "--camera", "eye=0,0,2,target=0,0,0,up=0,1,0", "--fov", "2", "--light",
            "dir=-0.8660254,0,-0.5,color=2", "--ambient", "0", "--env", "none", "--multiscatter", "off", "--exr", exr.to_str().unwrap(), "--out", dir.join("f.png").to_str().unwrap(),
        ]);
        centre.push(read_exr(&exr).px(1, 1));
    }
    let noh = 30f64.to_radians().cos();
    let lobe = sheen_reference::d_charlie(noh, alpha) * sheen_reference::v_charlie(1.0, nol, alpha) * e * nol;
    let scale = 1.0 - sheen_reference::albedo(1.0, alpha);
    assert!(lobe > 1e-3, "the configuration should show the sheen lobe: {lobe}");
    for k in 0..3 {
        let want = centre[0][k] as f64 * scale + sheen_color[k] * lobe;
        let got = centre[1][k] as f64;
        assert!((got - want).abs() <= 1e-4 * want, "channel {k}: {got} vs {want} (base {}, lobe {})", centre[0][k], sheen_color[k] * lobe);
    }
}
