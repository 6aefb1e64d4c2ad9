//! Ambient occlusion (`--ao`, GTAO) under validation: its visibility against closed forms
//! (a floor beside a wall and in a 120° groove), the shaded frame against the path
//! tracer, the glTF combination rule (min with the occlusion texture, indirect light
//! only), the three paths and MSAA, determinism, the book's models untouched, bad flags.

mod common;
use common::gltf_builder::Gltf;
use common::*;
use glam::DVec3;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

const SIZE: u32 = 256;
const FOV: f64 = 60.0;

/// A quad from `o` spanned by `u` and `v`, its front (counter-clockwise) toward u x v.
fn plane(g: &mut Gltf, o: DVec3, u: DVec3, v: DVec3, material: usize) {
    let n = u.cross(v).normalize();
    let corners = [o, o + u, o + u + v, o + v];
    let pos: Vec<f32> = corners.iter().flat_map(|c| [c.x as f32, c.y as f32, c.z as f32]).collect();
    let nrm: Vec<f32> = (0..4).flat_map(|_| [n.x as f32, n.y as f32, n.z as f32]).collect();
    let uv = [0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0f32];
    g.mesh(&pos, &nrm, &uv, &[0, 1, 2, 0, 2, 3], material);
}

/// A floor (y = 0, x in [0, 8], z in [-4, 4], facing +Y) meeting along the z axis a wall
/// that leans `groove_deg` from the floor (90: upright at x = 0 facing +X; 120: leaning
/// away over -x), 6 long up its slope, both of `floor` / `wall` materials.
fn groove(dir: &Path, name: &str, groove_deg: f64, floor: Value, wall: Value, textures: impl FnOnce(&mut Gltf)) -> PathBuf {
    let mut g = Gltf::default();
    textures(&mut g);
    let mf = g.material(floor);
    let mw = g.material(wall);
    plane(&mut g, DVec3::new(0.0, 0.0, 4.0), DVec3::new(8.0, 0.0, 0.0), DVec3::new(0.0, 0.0, -8.0), mf);
    let b = groove_deg.to_radians();
    let up = DVec3::new(b.cos(), b.sin(), 0.0) * 6.0;
    plane(&mut g, DVec3::new(0.0, 0.0, -4.0), up, DVec3::new(0.0, 0.0, 8.0), mw);
    let file = dir.join(format!("{name}.gltf"));
    g.write(&file);
    file
}

fn white(albedo: f64) -> Value {
    json!({"pbrMetallicRoughness": {"baseColorFactor": [albedo, albedo, albedo, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}})
}

/// A light of no colour: the scene is lit by its environment alone.
const DARK: &str = "dir=0,-1,0,color=0";

/// The camera of the groove scenes: above the open side, looking at the crease.
const EYE: DVec3 = DVec3::new(3.0, 2.5, 0.0);
const TARGET: DVec3 = DVec3::new(0.3, 0.0, 0.0);

/// Renders `file` at SIZE² from EYE under validation into an EXR (no lights unless
/// `extra` adds them).
fn shoot(dir: &Path, tag: &str, file: &Path, extra: &[&str]) -> Frame {
    shoot_from(dir, tag, file, EYE, TARGET, extra)
}

fn shoot_from(dir: &Path, tag: &str, file: &Path, eye: DVec3, target: DVec3, extra: &[&str]) -> Frame {
    let exr = dir.join(format!("{tag}.exr"));
    let png = dir.join(format!("{tag}.png"));
    let camera = format!("eye={},{},{},target={},{},{},up=0,1,0", eye.x, eye.y, eye.z, target.x, target.y, target.z);
    let size = format!("{SIZE}x{SIZE}");
    let fov = FOV.to_string();
    let mut args = vec!["render", file.to_str().unwrap(), "--size", &size, "--camera", &camera, "--fov", &fov, "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap()];
    if !extra.contains(&"--shading") {
        args.extend(["--shading", "standard"]);
    }
    // No punctual light unless `extra` gives one (a glTF without lights gets a default).
    if !extra.contains(&"--light") {
        args.extend(["--light", DARK]);
    }
    args.extend_from_slice(extra);
    run_ok(&args);
    read_exr(&exr)
}

/// The pixel world point `p` falls in (the renderer's camera: right-handed, +Y up, row 0
/// at the top, a square frame).
fn pixel_of(p: DVec3) -> (u32, u32) {
    let fwd = (TARGET - EYE).normalize();
    let right = fwd.cross(DVec3::Y).normalize();
    let up = right.cross(fwd);
    let d = p - EYE;
    let tan = (FOV.to_radians() / 2.0).tan();
    let nx = d.dot(right) / d.dot(fwd) / tan;
    let ny = d.dot(up) / d.dot(fwd) / tan;
    (((nx + 1.0) / 2.0 * SIZE as f64) as u32, ((1.0 - ny) / 2.0 * SIZE as f64) as u32)
}

/// Floor points at `x` from the crease, z across the middle of the floor.
fn floor_points(x: f64) -> Vec<DVec3> {
    (-6..=6).map(|k| DVec3::new(x, 0.0, k as f64 * 0.1)).collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The closed form. Cosine-weighted visibility of a floor point is
/// V = (1/pi) ∫ over the unoccluded directions of cos(theta) dw. For geometry extruded
/// along z (a groove), integrating along z first leaves, for each direction's angle psi
/// from the normal in the x-y plane, the density (1/2) cos(psi) dpsi (the 2D cosine law:
/// over psi in [-pi/2, pi/2] it integrates to 1). A wall meeting the floor at angle
/// beta blocks every direction whose angle from the floor (+x) exceeds beta, from any
/// floor point, if the planes are infinite (a ray from (x, 0) at angle theta > beta
/// meets the wall's half-line at angle beta from the origin), so
/// V = ∫_{pi/2 - beta}^{pi/2} (1/2) cos psi dpsi = (1 - cos beta) / 2:
/// 0.5 beside an upright wall, 0.75 in a 120° groove, whatever the distance from it.
fn groove_visibility(beta_deg: f64) -> f64 {
    (1.0 - beta_deg.to_radians().cos()) / 2.0
}

/// How far GTAO may stay from the closed form at x = 0.05 from the crease with a radius
/// of 8: GTAO sees only what lies within its radius (full weight to 0.385 of it, fading
/// to 0 at the radius), so the wall's part beyond it is missed: a horizon low by about
/// atan(x / (0.385 R)) = 0.9° square to the wall, more in oblique slices, which meet the
/// wall farther out. The error is linear in x / R (measured on lavapipe, 90°: 0.066,
/// 0.036, 0.015 at x = 0.2, 0.1, 0.05), so the test asks for it to shrink with x and to
/// be below this at the nearest point.
const CLOSED_FORM_TOLERANCE: f64 = 0.025;
/// How much darker than the closed form GTAO may read (it should not at all: the
/// discretization of the arc's end points, and fp32 acos near 1).
const CLOSED_FORM_BELOW: f64 = 0.005;

#[test]
fn gtao_matches_the_closed_form_beside_a_wall_and_in_a_groove() {
    let dir = scratch("ao_closed_form");
    // At half resolution (the default) and full: the cells march from their first pixel,
    // and the upsample brings them back to every pixel.
    for (beta, res) in [(90.0, "half"), (120.0, "half"), (90.0, "full"), (120.0, "full")] {
        let file = groove(&dir, &format!("groove{beta}"), beta, white(0.8), white(0.8), |_| {});
        let f = shoot(&dir, &format!("show{beta}{res}"), &file, &["--ao", "show", "--ao-radius", "8", "--env", "uniform=1", "--ao-resolution", res]);
        let expected = groove_visibility(beta);
        let mut last = f64::INFINITY;
        for x in [0.2, 0.1, 0.05] {
            let values: Vec<f64> = floor_points(x).iter().map(|&p| {
                let (px, py) = pixel_of(p);
                f.px(px, py)[0] as f64
            }).collect();
            let m = mean(&values);
            let spread = values.iter().map(|v| (v - m).abs()).fold(0.0, f64::max);
            eprintln!("groove {beta}° ({res}), x = {x}: GTAO {m:.4} (spread {spread:.4}), closed form {expected:.4}");
            // A finite radius only misses occluders: never darker than the closed form,
            // and nearer it the nearer the crease (x / radius -> 0).
            assert!(m > expected - CLOSED_FORM_BELOW && m < last, "groove {beta}° at x = {x}: GTAO {m}, closed form {expected}, {last} farther out");
            last = m;
            // Converged along the crease: the 4x4 pattern leaves no noise between points.
            assert!(spread < CONVERGED_SPREAD, "groove {beta}° at x = {x}: spread {spread} along the crease");
        }
        assert!((last - expected).abs() < CLOSED_FORM_TOLERANCE, "groove {beta}° at x = 0.05: GTAO {last}, closed form {expected}");
        // Far from any occluder (and the radius): unoccluded, exactly.
        let open = shoot(&dir, &format!("open{beta}{res}"), &file, &["--ao", "show", "--ao-radius", "0.2", "--env", "uniform=1", "--ao-resolution", res]);
        let (px, py) = pixel_of(DVec3::new(2.0, 0.0, 0.0));
        assert!((open.px(px, py)[0] - 1.0).abs() < OPEN_TOLERANCE, "groove {beta}°: an open floor point reads {}", open.px(px, py)[0]);
    }
}

/// An open point's visibility, 1 in closed form: the fp32 sum of 4 slices' arcs (each
/// near 1) over the tile's 16 rotations.
const OPEN_TOLERANCE: f32 = 1e-4;

/// Points along a straight crease see the same geometry: after the denoise, GTAO's
/// values there may differ by no more than this (what is left of the pattern, and of the
/// sample steps landing on different pixels).
const CONVERGED_SPREAD: f64 = 0.02;

/// The mean grey value of every BLOCK x BLOCK block that `frames` all cover entirely (in
/// the same order for each frame; None for a block some frame leaves uncovered): the
/// block mean divides the path tracer's per-pixel noise by BLOCK.
const BLOCK: u32 = 8;
fn blocks(frames: &[&Frame]) -> Vec<Vec<f64>> {
    let f0 = frames[0];
    let grey = |p: [f32; 4]| (p[0] + p[1] + p[2]) as f64 / 3.0;
    let mut out = vec![Vec::new(); frames.len()];
    for by in 0..f0.height / BLOCK {
        for bx in 0..f0.width / BLOCK {
            let pixels = || (by * BLOCK..(by + 1) * BLOCK).flat_map(move |y| (bx * BLOCK..(bx + 1) * BLOCK).map(move |x| (x, y)));
            if !frames.iter().all(|f| pixels().all(|(x, y)| f.px(x, y)[3] > 0.0)) {
                continue;
            }
            for (k, f) in frames.iter().enumerate() {
                out[k].push(pixels().map(|(x, y)| grey(f.px(x, y))).sum::<f64>() / (BLOCK * BLOCK) as f64);
            }
        }
    }
    out
}

fn mean_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>() / a.len().max(1) as f64
}

#[test]
fn gtao_brings_the_raster_closer_to_the_path_tracer() {
    // A concave scene under a uniform white sky, no lights: what the path tracer darkens
    // is the occlusion, what it brightens the interreflection the multi-bounce fit
    // stands for. Two radii: the default (DEFAULT_AO_RADIUS, 1) and 2, the sphere's
    // diameter, within which most of its shadow on the sky lies. Two measures: the frames' own
    // difference (which also holds the split sum's error on open surfaces: 0.027 on this
    // floor, where the split sum reads 0.803 and the path tracer 0.776), and the
    // occlusion alone: the raster's on/off ratio against the path tracer's frame over
    // the same integral without visibility (`--ibl reference`: the BRDF times the sky,
    // Monte Carlo, nothing blocked), whose ratio to 1 is what --ao off assumes.
    let dir = scratch("ao_path");
    let mut g = Gltf::default();
    let m = g.material(white(0.8));
    plane(&mut g, DVec3::new(-2.0, 0.0, 2.0), DVec3::new(4.0, 0.0, 0.0), DVec3::new(0.0, 0.0, -4.0), m);
    g.sphere([0.0, 0.5, 0.0], 0.5, 96, 48, m);
    let spheres = dir.join("sphere_on_floor.gltf");
    g.write(&spheres);
    // (The groove scenes are room-sized: their walls darken the floor metres out, which no
    // radius of a screen-space method is meant to reach; the closed-form test has them.)
    let sphere_view = (DVec3::new(1.6, 1.2, 1.6), DVec3::new(0.0, 0.3, 0.0));
    for (tag, file, (eye, target)) in [("sphere", &spheres, sphere_view)] {
        let sky = ["--env", "uniform=1", "--background", "transparent"];
        let shot = |name: &str, more: &[&str]| shoot_from(&dir, &format!("{tag}_{name}"), file, eye, target, &[&sky[..], more].concat());
        let off = shot("off", &["--ao", "off"]);
        let unblocked = shot("unblocked", &["--ao", "off", "--ibl", "reference=256"]);
        let path = shot("path", &["--integrator", "path", "--spp", PATH_SPP, "--seed", "1"]);
        for (radius, least) in [("1", DEFAULT_RADIUS_RATIO), ("2", OCCLUSION_ERROR_RATIO)] {
            let on = shot(&format!("on{radius}"), &["--ao", "gtao", "--ao-radius", radius]);
            let b = blocks(&[&on, &off, &unblocked, &path]);
            let (e_on, e_off) = (mean_abs_diff(&b[0], &b[3]), mean_abs_diff(&b[1], &b[3]));
            let ratio = |x: &[f64], y: &[f64]| -> Vec<f64> { x.iter().zip(y).map(|(a, b)| a / b).collect() };
            let (raster, truth) = (ratio(&b[0], &b[1]), ratio(&b[3], &b[2]));
            let ones = vec![1.0; truth.len()];
            let (o_on, o_off) = (mean_abs_diff(&raster, &truth), mean_abs_diff(&ones, &truth));
            eprintln!(
                "{tag}, radius {radius} ({} blocks): mean |raster - path| with GTAO {e_on:.5}, without {e_off:.5} ({:.0}% less); occlusion ratio error with GTAO {o_on:.5}, without {o_off:.5} ({:.0}% less)",
                truth.len(),
                100.0 * (1.0 - e_on / e_off),
                100.0 * (1.0 - o_on / o_off)
            );
            assert!(e_on < e_off, "{tag}, radius {radius}: GTAO's frame error {e_on} is not below the unoccluded raster's {e_off}");
            assert!(o_on < least * o_off, "{tag}, radius {radius}: GTAO's occlusion error {o_on} is not below {least} x the unoccluded raster's {o_off}");
        }
    }
}

/// Samples per pixel of the path-traced frames: about 0.03 of noise a pixel (the
/// tracer's own estimate), 0.004 a block.
const PATH_SPP: &str = "64";
/// With a radius of 2, GTAO must remove at least half of the raster's occlusion error
/// against the path tracer on this scene (measured: see the test's output);
/// what is left is GTAO's screen-space blind spots (behind and under the sphere), what
/// lies beyond its radius, and noise.
const OCCLUSION_ERROR_RATIO: f64 = 0.5;
/// With the default radius, a third of it (measured: half).
const DEFAULT_RADIUS_RATIO: f64 = 0.67;

#[test]
fn occlusion_texture_and_gtao_combine_by_min_on_indirect_light_only() {
    let dir = scratch("ao_rule");
    // The floor's occlusion texture: one texel of 230/255 = 0.90 (R).
    let textured = |g: &mut Gltf| {
        g.texture(1, 1, vec![230, 0, 0, 255], json!({"magFilter": 9728, "minFilter": 9728}));
    };
    let floor_tex = json!({"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}, "occlusionTexture": {"index": 0}});
    let with_tex = groove(&dir, "tex", 90.0, floor_tex, white(0.8), textured);
    let without = groove(&dir, "notex", 90.0, white(0.8), white(0.8), textured);
    let env = ["--env", "uniform=1", "--ao-radius", "0.5"];
    let a = shoot(&dir, "tex_gtao", &with_tex, &[&env[..], &["--ao", "gtao"]].concat());
    let b = shoot(&dir, "notex_gtao", &without, &[&env[..], &["--ao", "gtao"]].concat());
    let c = shoot(&dir, "tex_off", &with_tex, &[&env[..], &["--ao", "off"]].concat());
    // Beside the wall GTAO (0.5 single-bounce, 0.8 multi-bounce at albedo 0.8) is below
    // the texture's 0.9: the min is GTAO's alone, not the product of both (10 % darker).
    for p in floor_points(0.05) {
        let (x, y) = pixel_of(p);
        let (va, vb, vc) = (a.px(x, y)[0], b.px(x, y)[0], c.px(x, y)[0]);
        assert!((va - vb).abs() <= MIN_RULE_REL * vb, "at {p}: textured {va}, untextured {vb}: min takes GTAO here");
        assert!(va < vc, "at {p}: textured with GTAO {va} against the texture alone {vc}");
    }
    // Far from the wall (beyond the radius) GTAO is 1: the min is the texture's.
    for p in floor_points(2.0) {
        let (x, y) = pixel_of(p);
        let (va, vc) = (a.px(x, y)[0], c.px(x, y)[0]);
        assert!((va - vc).abs() <= MIN_RULE_REL * vc, "at {p}: textured with GTAO {va}, texture alone {vc}");
    }
    // Punctual light alone (no environment, no ambient): GTAO changes nothing, bit for bit.
    let lit = ["--env", "none", "--ambient", "0", "--light", "dir=-1,-2,-0.5,color=3"];
    let on = shoot(&dir, "lit_gtao", &with_tex, &[&lit[..], &["--ao", "gtao"]].concat());
    let off = shoot(&dir, "lit_off", &with_tex, &[&lit[..], &["--ao", "off"]].concat());
    assert!(on.rgba.iter().any(|v| *v > 0.1), "the light reaches the scene");
    assert!(on.rgba.iter().zip(&off.rgba).all(|(a, b)| a.to_bits() == b.to_bits()), "a directional light's contribution changed with --ao");
}

/// The texture-and-GTAO frame against the frame of the factor that wins the min: the
/// same products in another order (the split sum's diffuse and specular light each
/// scaled before the sum, not the sum after), a few fp32 roundings apart.
const MIN_RULE_REL: f32 = 1e-5;

#[test]
fn gtao_agrees_on_the_three_paths_and_under_msaa_and_is_deterministic() {
    let dir = scratch("ao_paths");
    let file = groove(&dir, "corner", 90.0, white(0.8), white(0.5), |_| {});
    let env = ["--env", "studio", "--ao", "gtao", "--stats"];
    let forward = shoot(&dir, "forward", &file, &env);
    let again = shoot(&dir, "forward_again", &file, &env);
    assert!(forward.rgba.iter().zip(&again.rgba).all(|(a, b)| a.to_bits() == b.to_bits()), "two runs differ");
    let gbuffer = shoot(&dir, "gbuffer", &file, &[&env[..], &["--path", "gbuffer"]].concat());
    let compute = shoot(&dir, "compute", &file, &[&env[..], &["--path", "compute"]].concat());
    // lavapipe unless KAGAMI_TEST_DEVICE names another device.
    let lavapipe = std::env::var("KAGAMI_TEST_DEVICE").is_err();
    assert_paths_agree(&forward, &gbuffer, lavapipe, "G-buffer path with GTAO");
    assert_visbuf_agrees(&forward, &compute, false, "visibility buffer with GTAO");
    // MSAA: the occlusion is per pixel (a single-sample prepass); inside the floor every
    // sample shades the pixel's centre value, so the frame equals the single-sample one
    // away from edges.
    let msaa = shoot(&dir, "msaa", &file, &[&env[..], &["--msaa", "4"]].concat());
    for p in floor_points(0.3).into_iter().chain(floor_points(1.0)) {
        let (x, y) = pixel_of(p);
        let (m, f) = (msaa.px(x, y)[0], forward.px(x, y)[0]);
        assert!((m - f).abs() <= MSAA_REL * f, "at {p}: MSAA {m}, single-sample {f}");
    }
    // And GTAO darkened the crease on every path.
    let (x, y) = pixel_of(DVec3::new(0.05, 0.0, 0.0));
    let off = shoot(&dir, "off", &file, &["--env", "studio", "--ao", "off"]);
    for (what, f) in [("forward", &forward), ("gbuffer", &gbuffer), ("compute", &compute), ("msaa", &msaa)] {
        assert!(f.px(x, y)[0] < 0.9 * off.px(x, y)[0], "{what}: the crease is not darker with GTAO");
    }
}

/// MSAA against single-sample inside a surface: the samples' interpolants sit at the
/// sample positions, not the pixel centre (a rough floor's shading varies slowly).
const MSAA_REL: f32 = 2e-3;

#[test]
fn the_books_models_and_ao_off_are_untouched() {
    let dir = scratch("ao_book");
    let file = groove(&dir, "corner", 90.0, white(0.8), white(0.8), |_| {});
    for shading in ["lambert", "simple", "disney"] {
        let base = ["--env", "uniform=1", "--shading", shading];
        let default = shoot(&dir, &format!("{shading}_default"), &file, &base);
        let off = shoot(&dir, &format!("{shading}_off"), &file, &[&base[..], &["--ao", "off"]].concat());
        assert!(default.rgba.iter().zip(&off.rgba).all(|(a, b)| a.to_bits() == b.to_bits()), "{shading}: occlusion is on by default");
    }
    // Standard has it by default.
    let on = shoot(&dir, "standard_default", &file, &["--env", "uniform=1"]);
    let off = shoot(&dir, "standard_off", &file, &["--env", "uniform=1", "--ao", "off"]);
    let (x, y) = pixel_of(DVec3::new(0.05, 0.0, 0.0));
    assert!(on.px(x, y)[0] < 0.9 * off.px(x, y)[0], "standard: no occlusion by default");
}

#[test]
fn bad_ao_flags_are_refused() {
    for args in [&["render", "--ao", "ssao"][..], &["render", "--ao-radius", "0"], &["render", "--ao-radius=-1"], &["render", "--ao-radius", "inf"], &["render", "--ao-resolution", "quarter"]] {
        let out = run(args);
        assert_eq!(out.status.code(), Some(2), "kagami {} was accepted", args.join(" "));
    }
}
