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
    for y in 0..4 {
        for x in 0..4 {
            let p = f.px(x, y);
            assert_eq!(p[3], 1.0);
            for c in 0..3 {
                // The byte average (128) would read 0.216.
                assert!((p[c] - 0.5).abs() <= SRGB8_HALF_STEP_AT_HALF, "pixel ({x},{y}) channel {c}: {} (linear mean 0.5)", p[c]);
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
