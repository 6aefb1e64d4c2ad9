//! Shadow maps (`--shadows`) against closed forms, under validation: a sphere's elliptic
//! shadow under a directional light on the forward, visibility-buffer and G-buffer
//! paths, under MSAA and at every cascade boundary; no acne on a lit floor at 45° and at
//! a grazing 75°; the contact of a resting sphere shadowed; a point light's and a spot
//! light's shadows against the exact segment-to-light test, across a cube face's edge;
//! the flags' bad input.

mod common;
use common::gltf_builder::Gltf;
use common::*;
use glam::DVec3;
use serde_json::json;
use std::path::{Path, PathBuf};

const SIZE: u32 = 256;
const FOV: f64 = 60.0;

/// A white-grey rough sphere of `radius` at `centre` over a floor quad in y = 0 covering
/// x in [x0, x1], z in [z0, z1].
fn scene(dir: &Path, name: &str, centre: [f32; 3], radius: f32, (x0, x1, z0, z1): (f32, f32, f32, f32)) -> PathBuf {
    let mut g = Gltf::default();
    let m = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}}));
    g.sphere(centre, radius, 96, 48, m);
    // The quad in z = 0 facing +Z, turned to y = 0 facing +Y: (x, y, 0) -> (x, 0, -y).
    g.quad((x0, -z1, x1, -z0), 0.0, m, &[]);
    let floor = g.nodes.len() - 1;
    let s = std::f32::consts::FRAC_1_SQRT_2;
    g.nodes[floor]["rotation"] = json!([-s, 0.0, 0.0, s]);
    let file = dir.join(format!("{name}.gltf"));
    g.write(&file);
    file
}

struct Shot {
    frame: Frame,
    stdout: String,
}

/// Renders `file` at SIZE² from `eye` toward `target` with no environment and no
/// ambient light, under validation, into an EXR.
fn shoot(dir: &Path, tag: &str, file: &Path, eye: DVec3, target: DVec3, extra: &[&str]) -> Shot {
    let exr = dir.join(format!("{tag}.exr"));
    let png = dir.join(format!("{tag}.png"));
    let camera = format!("eye={},{},{},target={},{},{},up=0,1,0", eye.x, eye.y, eye.z, target.x, target.y, target.z);
    let size = format!("{SIZE}x{SIZE}");
    let fov = FOV.to_string();
    let shading = if extra.contains(&"--shading") { vec![] } else { vec!["--shading", "standard"] };
    let mut args = vec![
        "render",
        file.to_str().unwrap(),
        "--size",
        &size,
        "--camera",
        &camera,
        "--fov",
        &fov,
        "--env",
        "none",
        "--ambient",
        "0",
        "--stats",
        "--exr",
        exr.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ];
    args.extend(shading);
    args.extend_from_slice(extra);
    let out = run_ok(&args);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    if extra.windows(2).any(|w| w == ["--shadow-raster", "compute"]) {
        let line = stdout.lines().find(|l| l.starts_with("shadows:")).unwrap_or_else(|| panic!("{tag}: no shadows line:\n{stdout}"));
        assert!(line.contains("rasterized by compute"), "{tag}: the maps were not rasterized by compute: {line}");
    }
    Shot { frame: read_exr(&exr), stdout }
}

/// The unit ray through pixel (x, y)'s centre, as the renderer builds it (right-handed,
/// +Y up, row 0 at the top, a square frame).
fn ray(eye: DVec3, target: DVec3, x: u32, y: u32) -> DVec3 {
    let fwd = (target - eye).normalize();
    let right = fwd.cross(DVec3::Y).normalize();
    let up = right.cross(fwd);
    let tan = (FOV.to_radians() / 2.0).tan();
    let nx = ((x as f64 + 0.5) / SIZE as f64 * 2.0 - 1.0) * tan;
    let ny = (1.0 - (y as f64 + 0.5) / SIZE as f64 * 2.0) * tan;
    (fwd + right * nx + up * ny).normalize()
}

/// The distance along the unit ray (o, d) to the sphere (c, r), if it meets it.
fn hit_sphere(o: DVec3, d: DVec3, c: DVec3, r: f64) -> Option<f64> {
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - r * r);
    (disc >= 0.0).then(|| -b - disc.sqrt()).filter(|&t| t > 0.0)
}

/// The floor points the frame's pixels see: (x, y, point) where the pixel's ray meets
/// the floor (y = 0, inside `rect`) before the sphere, keeping `margin` from the
/// sphere's outline (a pixel near it may show either).
fn floor_pixels(eye: DVec3, target: DVec3, c: DVec3, r: f64, rect: (f64, f64, f64, f64)) -> Vec<(u32, u32, DVec3)> {
    let mut out = Vec::new();
    for y in 0..SIZE {
        for x in 0..SIZE {
            let d = ray(eye, target, x, y);
            if d.y >= 0.0 || hit_sphere(eye, d, c, r * 1.05).is_some() {
                continue;
            }
            let p = eye + d * (-eye.y / d.y);
            // A margin of 0.05 from the floor's edges.
            if p.x > rect.0 + 0.05 && p.x < rect.1 - 0.05 && p.z > rect.2 + 0.05 && p.z < rect.3 - 0.05 {
                out.push((x, y, p));
            }
        }
    }
    out
}

/// Of the floor pixels, how well the dark ones (below half of `lit(x, y)`, the pixel's
/// value with nothing in the way) match `shadowed`: the share of the shadowed pixels that
/// are dark, dark unshadowed pixels as a share of the shadowed ones, and the shadowed
/// count. `ambiguous` pixels (at the shadow's edge) are left out.
fn coverage(f: &Frame, floor: &[(u32, u32, DVec3)], lit: impl Fn(u32, u32) -> f64, shadowed: impl Fn(DVec3) -> bool, ambiguous: impl Fn(u32, u32, DVec3) -> bool) -> (f64, f64, usize) {
    let (mut inside, mut dark_inside, mut dark_outside) = (0usize, 0usize, 0usize);
    for &(x, y, p) in floor {
        if ambiguous(x, y, p) {
            continue;
        }
        let dark = (f.px(x, y)[0] as f64) < 0.5 * lit(x, y);
        if shadowed(p) {
            inside += 1;
            dark_inside += dark as usize;
        } else {
            dark_outside += dark as usize;
        }
    }
    (dark_inside as f64 / inside.max(1) as f64, dark_outside as f64 / inside.max(1) as f64, inside)
}

/// The median value of the floor pixels `keep` selects.
fn median_of(f: &Frame, floor: &[(u32, u32, DVec3)], keep: impl Fn(DVec3) -> bool) -> f64 {
    let mut v: Vec<f64> = floor.iter().filter(|p| keep(p.2)).map(|&(x, y, _)| f.px(x, y)[0] as f64).collect();
    assert!(!v.is_empty(), "no floor pixel to take the lit level from");
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// The cascades' farthest view depths, from `--stats`' shadows line.
fn cascade_ends(stdout: &str) -> Vec<f64> {
    let line = stdout.lines().find(|l| l.starts_with("shadows:")).unwrap_or_else(|| panic!("no shadows line in --stats:\n{stdout}"));
    let ends = line.split("view depths").nth(1).unwrap_or_else(|| panic!("no cascades in '{line}'"));
    // Up to the next field ("; casters per layer ...").
    ends.split(';').next().unwrap_or("").split_whitespace().map(|w| w.parse().expect("a depth")).collect()
}

/// The ellipse test of the issue: a sphere of radius 0.5 centred 2 above a white floor,
/// one directional light at 45° (shining along (0, −1, 1)): the shadow is the ellipse of
/// semi-axes 0.5 (across, x) and 0.5 / cos 45° (along, z) centred 2 tan 45° = 2 along +z
/// from below the sphere. The sphere is placed so that the ellipse's centre lies on each
/// cascade boundary in turn (read from --stats, which the placements do not move: the
/// floor sets the bounds), on the forward and visibility-buffer paths, and once on the
/// G-buffer path and under MSAA; the dark pixels must cover at least 97% of the ellipse
/// and at most 3% of its area may lie dark outside it.
#[test]
fn a_sphere_casts_the_elliptic_shadow_at_every_cascade_boundary() {
    a_sphere_casts_the_elliptic_shadow_at_every_cascade_boundary_with(&[]);
}

/// The same, the maps rasterized by compute (`--shadow-raster compute`; on a CPU driver
/// auto picks the rasterizer).
#[test]
fn a_sphere_casts_the_elliptic_shadow_at_every_cascade_boundary_by_compute() {
    a_sphere_casts_the_elliptic_shadow_at_every_cascade_boundary_with(&["--shadow-raster", "compute"]);
}

fn a_sphere_casts_the_elliptic_shadow_at_every_cascade_boundary_with(raster: &[&str]) {
    let dir = scratch(&format!("shadows-ellipse{}", raster.join("")));
    let rect = (-7.0f32, 5.0f32, -5.0f32, 5.0f32);
    let rect64 = (rect.0 as f64, rect.1 as f64, rect.2 as f64, rect.3 as f64);
    let (eye, target) = (DVec3::new(-9.0, 3.0, 0.0), DVec3::new(0.0, 0.0, 0.0));
    let light: Vec<&str> = ["--light", "dir=0,-1,1,color=3", "--shadow-map-size", "1024"].iter().chain(raster).copied().collect();
    // The boundaries, from a first frame.
    let first = scene(&dir, "first", [0.0, 2.0, -1.0], 0.5, rect);
    let ends = cascade_ends(&shoot(&dir, "first", &first, eye, target, &light).stdout);
    assert_eq!(ends.len(), 4, "four cascades by default: {ends:?}");
    let fwd = (target - eye).normalize();
    let mut placements: Vec<(String, f64, Vec<&str>)> = Vec::new();
    for (k, &s) in ends[..3].iter().enumerate() {
        for (path, tag) in [("forward", "fwd"), ("compute", "vis")] {
            placements.push((format!("boundary{}-{tag}", k + 1), s, vec!["--path", path]));
        }
    }
    placements.push(("boundary2-gbuffer".into(), ends[1], vec!["--path", "gbuffer"]));
    placements.push(("boundary2-msaa4".into(), ends[1], vec!["--msaa", "4"]));
    for (tag, depth, extra) in placements {
        // The floor point on the line z = 1 (the ellipse's centre line) at view depth `depth`.
        let (a, b) = (DVec3::new(0.0, 0.0, 1.0), DVec3::X);
        let t = (depth - fwd.dot(a - eye)) / fwd.dot(b);
        let centre = a + b * t;
        assert!(centre.x > rect64.0 + 1.0 && centre.x < rect64.1 - 1.0, "{tag}: the boundary's ellipse ({centre}) lies off the floor");
        let sphere = DVec3::new(centre.x, 2.0, centre.z - 2.0);
        let file = scene(&dir, &tag, sphere.as_vec3().to_array(), 0.5, rect);
        let mut args = light.to_vec();
        args.extend(extra.iter().copied());
        let shot = shoot(&dir, &tag, &file, eye, target, &args);
        let now = cascade_ends(&shot.stdout);
        assert!((now[0] - ends[0]).abs() < 1e-3 && (now[2] - ends[2]).abs() < 1e-3, "{tag}: the placement moved the cascades: {now:?} against {ends:?}");
        let floor = floor_pixels(eye, target, sphere, 0.5, rect64);
        let e = |p: DVec3| ((p.x - centre.x) / 0.5).powi(2) + ((p.z - centre.z) / (0.5 / std::f64::consts::FRAC_1_SQRT_2)).powi(2);
        let lit = median_of(&shot.frame, &floor, |p| e(p) > 4.0);
        // The pixels the ellipse's edge crosses (their footprint here is under 0.06 units,
        // some 6% of the semi-axes) may read either way.
        let (cover, outside, n) = coverage(&shot.frame, &floor, |_, _| lit, |p| e(p) < 1.0, |_, _, p| (e(p).sqrt() - 1.0).abs() < 0.06);
        eprintln!("{tag}: view depth {depth:.3}, {n} pixels in the ellipse, {:.2}% dark, {:.2}% dark outside; lit floor {lit:.4}", cover * 100.0, outside * 100.0);
        assert!(n > 120, "{tag}: only {n} pixels of the ellipse are seen");
        assert!(cover >= 0.97, "{tag}: the dark pixels cover {:.2}% of the ellipse (at least 97%)", cover * 100.0);
        assert!(outside <= 0.03, "{tag}: {:.2}% of the ellipse's area lies dark outside it (at most 3%)", outside * 100.0);
    }
}

/// No acne: the lit floor with shadows on equals the floor with them off within 1/255
/// (the PNGs) wherever it is outside the shadow, for a light at 45° and one grazing the
/// floor at 75° from its normal.
#[test]
fn a_lit_floor_shows_no_acne() {
    a_lit_floor_shows_no_acne_with(&[]);
}

/// The same, the maps rasterized by compute (`--shadow-raster compute`; on a CPU driver
/// auto picks the rasterizer).
#[test]
fn a_lit_floor_shows_no_acne_by_compute() {
    a_lit_floor_shows_no_acne_with(&["--shadow-raster", "compute"]);
}

fn a_lit_floor_shows_no_acne_with(raster: &[&str]) {
    let dir = scratch(&format!("shadows-acne{}", raster.join("")));
    let rect = (-7.0f32, 5.0f32, -5.0f32, 5.0f32);
    let rect64 = (rect.0 as f64, rect.1 as f64, rect.2 as f64, rect.3 as f64);
    let (eye, target) = (DVec3::new(-9.0, 3.0, 0.0), DVec3::new(0.0, 0.0, 0.0));
    let sphere = DVec3::new(-1.0, 2.0, -1.0);
    let file = scene(&dir, "acne", sphere.as_vec3().to_array(), 0.5, rect);
    for (deg, tag) in [(45f64, "45"), (75.0, "75")] {
        let l = DVec3::new(0.0, -deg.to_radians().cos(), deg.to_radians().sin());
        let light = format!("dir={},{},{},color=3", l.x, l.y, l.z);
        let on = shoot(&dir, &format!("on{tag}"), &file, eye, target, &[&["--light", &light, "--shadow-map-size", "1024"], raster].concat());
        let _off = shoot(&dir, &format!("off{tag}"), &file, eye, target, &["--light", &light, "--shadows", "off"]);
        assert!(on.stdout.contains("shadows:"), "the frame with shadows has maps:\n{}", on.stdout);
        let (a, b) = (image::open(dir.join(format!("on{tag}.png"))).unwrap().to_rgba8(), image::open(dir.join(format!("off{tag}.png"))).unwrap().to_rgba8());
        // Outside the shadow: the floor point's ray toward the light misses the sphere by
        // more than 0.06 (a pixel's footprint here is up to 0.05 along the view: the
        // edge's pixels may read either way).
        let (mut n, mut worst) = (0usize, 0i32);
        for (x, y, p) in floor_pixels(eye, target, sphere, 0.5, rect64) {
            let oc = p - sphere;
            let t = -oc.dot(-l);
            let miss = (oc + (-l) * t).length();
            if t > 0.0 && miss < 0.5 + 0.06 {
                continue;
            }
            let (pa, pb) = (a.get_pixel(x, y), b.get_pixel(x, y));
            let d = (0..3).map(|c| (pa[c] as i32 - pb[c] as i32).abs()).max().unwrap();
            worst = worst.max(d);
            n += 1;
        }
        eprintln!("light at {deg}°: {n} lit floor pixels, largest difference {worst}/255");
        assert!(n > 20000, "{n} lit floor pixels compared");
        assert!(worst <= 1, "light at {deg}°: the lit floor differs by {worst}/255 with shadows on (acne)");
    }
}

/// A surface lit face-on has no slope, so neither the slope-scaled bias nor the
/// sine-scaled normal offset lifts it off its own map texels: only the least offset does
/// (shadow.glsl SHADOW_MIN_OFFSET_*). Far from the origin the shaded point's rounding is
/// largest: a quad 2 wide at (500, 300, -400) and at (3000, -2000, 1000), lit along its
/// normal, must equal itself with shadows off on every path. Without the least offset
/// the visibility buffer shadowed 48 and 22 of its 400 pixels on lavapipe, and on NVIDIA
/// the G-buffer path shadowed a face-on quad at the origin.
#[test]
fn a_face_on_surface_far_from_the_origin_does_not_shadow_itself() {
    let dir = scratch("shadows-face-on");
    for (tag, at) in [("origin", [0.0f32, 0.0, 0.0]), ("far", [500.0, 300.0, -400.0]), ("farther", [3000.0, -2000.0, 1000.0])] {
        let mut g = Gltf::default();
        let m = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0.0}}));
        g.quad((at[0] - 1.0, at[1] - 1.0, at[0] + 1.0, at[1] + 1.0), at[2], m, &[]);
        let file = dir.join(format!("{tag}.gltf"));
        g.write(&file);
        for path in ["forward", "gbuffer", "compute"] {
            let frame = |shadows: &str| {
                let exr = dir.join(format!("{tag}-{path}-{shadows}.exr"));
                let png = dir.join("f.png");
                let args = ["render", file.to_str().unwrap(), "--size", "32x32", "--shading", "standard", "--light", "dir=0,0,-1,color=1", "--ambient", "0", "--env", "none"];
                run_ok(&[&args[..], &["--path", path, "--shadows", shadows, "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap()]].concat());
                read_exr(&exr)
            };
            let (on, off) = (frame("on"), frame("off"));
            let covered = off.rgba.chunks_exact(4).filter(|p| p[3] > 0.0).count();
            let dark = on.rgba.chunks_exact(4).zip(off.rgba.chunks_exact(4)).filter(|(a, b)| b[3] > 0.0 && (0..3).any(|c| (a[c] - b[c]).abs() > 1.0 / 255.0)).count();
            assert!(covered > 100, "{tag}, {path}: only {covered} pixels covered");
            assert_eq!(dark, 0, "{tag}, {path}: {dark} of {covered} pixels of a face-on quad shadowed by itself");
        }
    }
}

/// Contact: a sphere resting on the floor shadows the floor right beside its contact
/// point (seen from low on the shadow's side, under the sphere): no light leaks in.
#[test]
fn a_resting_sphere_shadows_its_contact() {
    a_resting_sphere_shadows_its_contact_with(&[]);
}

/// The same, the maps rasterized by compute (`--shadow-raster compute`; on a CPU driver
/// auto picks the rasterizer).
#[test]
fn a_resting_sphere_shadows_its_contact_by_compute() {
    a_resting_sphere_shadows_its_contact_with(&["--shadow-raster", "compute"]);
}

fn a_resting_sphere_shadows_its_contact_with(raster: &[&str]) {
    let dir = scratch(&format!("shadows-contact{}", raster.join("")));
    let rect = (-4.0f32, 4.0f32, -4.0f32, 4.0f32);
    let rect64 = (-4.0, 4.0, -4.0, 4.0);
    let sphere = DVec3::new(0.0, 0.5, 0.0);
    let file = scene(&dir, "contact", sphere.as_vec3().to_array(), 0.5, rect);
    let (eye, target) = (DVec3::new(0.0, 0.3, 3.0), DVec3::new(0.0, 0.05, 0.0));
    let shot = shoot(&dir, "contact", &file, eye, target, &[&["--light", "dir=0,-1,1,color=3", "--shadow-map-size", "1024"], raster].concat());
    let floor = floor_pixels(eye, target, sphere, 0.5, rect64);
    // The shadow: the ellipse of semi-axes 0.5 (x) and 0.707 (z) centred at z = 0.5.
    let e = |p: DVec3| (p.x / 0.5).powi(2) + ((p.z - 0.5) / 0.70711).powi(2);
    let lit = median_of(&shot.frame, &floor, |p| e(p) > 4.0 && p.z > 2.0);
    let near: Vec<_> = floor.iter().filter(|(_, _, p)| p.x.abs() < 0.15 && p.z > 0.02 && p.z < 0.35).collect();
    assert!(near.len() > 30, "{} floor pixels beside the contact are seen", near.len());
    let leaks: Vec<_> = near.iter().filter(|&&&(x, y, _)| shot.frame.px(x, y)[0] as f64 >= 0.5 * lit).collect();
    eprintln!("contact: {} pixels within 0.35 of the contact, {} lit; lit floor {lit:.4}", near.len(), leaks.len());
    assert!(leaks.is_empty(), "light leaks at the contact: {} of {} pixels lit, e.g. {:?}", leaks.len(), near.len(), leaks.first().map(|p| p.2));
    let (cover, outside, n) = coverage(&shot.frame, &floor, |_, _| lit, |p| e(p) < 1.0, |_, _, p| (e(p).sqrt() - 1.0).abs() < 0.08);
    eprintln!("contact: {n} pixels in the shadow, {:.2}% dark, {:.2}% dark outside", cover * 100.0, outside * 100.0);
    assert!(cover >= 0.97 && outside <= 0.03, "the resting sphere's shadow: {:.2}% covered, {:.2}% outside", cover * 100.0, outside * 100.0);
}

/// A point light and a spot light 4 above the floor, a sphere of radius 0.5 2 above it:
/// straight below, the shadow is the disc of radius 4 tan(asin(1/4)) = 1.0328; with the
/// sphere moved along +x to where the light's −y and +x cube faces meet, an oval that
/// crosses the faces' edge. Either is judged against the exact test (the segment from
/// the floor point to the light meets the sphere), with the floor's light without
/// shadows as the lit level of each pixel.
#[test]
fn point_and_spot_lights_cast_their_closed_form_shadows() {
    point_and_spot_lights_cast_their_closed_form_shadows_with(&[]);
}

/// The same, the maps rasterized by compute (`--shadow-raster compute`; on a CPU driver
/// auto picks the rasterizer).
#[test]
fn point_and_spot_lights_cast_their_closed_form_shadows_by_compute() {
    point_and_spot_lights_cast_their_closed_form_shadows_with(&["--shadow-raster", "compute"]);
}

fn point_and_spot_lights_cast_their_closed_form_shadows_with(raster: &[&str]) {
    let dir = scratch(&format!("shadows-local{}", raster.join("")));
    let rect = (-6.0f32, 6.0f32, -6.0f32, 6.0f32);
    let rect64 = (-6.0, 6.0, -6.0, 6.0);
    let light_pos = DVec3::new(0.0, 4.0, 0.0);
    let cases = [
        ("point-below", DVec3::new(0.0, 2.0, 0.0), "point=0,4,0,color=40"),
        ("point-seam", DVec3::new(2.0, 2.0, 0.0), "point=0,4,0,color=40"),
        ("spot-below", DVec3::new(0.0, 2.0, 0.0), "spot=0,4,0,dir=0,-1,0,outer=60,color=40"),
    ];
    for (tag, sphere, light) in cases {
        let file = scene(&dir, tag, sphere.as_vec3().to_array(), 0.5, rect);
        let (eye, target) = (DVec3::new(sphere.x - 4.0, 7.0, 0.5), DVec3::new(sphere.x + 0.5, 0.0, 0.0));
        let on = shoot(&dir, &format!("{tag}-on"), &file, eye, target, &[&["--light", light, "--shadow-map-size", "1024"], raster].concat());
        let off = shoot(&dir, &format!("{tag}-off"), &file, eye, target, &["--light", light, "--shadows", "off"]);
        let floor = floor_pixels(eye, target, sphere, 0.5, rect64);
        // How far the segment from p to the light passes from the sphere's centre.
        let miss = |p: DVec3| {
            let d = (light_pos - p).normalize();
            let t = (sphere - p).dot(d).clamp(0.0, (light_pos - p).length());
            (p + d * t - sphere).length()
        };
        // The lit level of each pixel: its value without shadows; pixels the light does
        // not reach (outside the spot's cone) are left out with the edge's.
        let base = |x: u32, y: u32| off.frame.px(x, y)[0] as f64;
        let (cover, outside, inside) = coverage(&on.frame, &floor, base, |p| miss(p) < 0.5, |x, y, p| (miss(p) - 0.5).abs() < 0.02 || base(x, y) < 1e-3);
        eprintln!("{tag}: {inside} pixels in the shadow, {:.2}% dark, {:.2}% dark outside", cover * 100.0, outside * 100.0);
        assert!(inside > 300, "{tag}: only {inside} shadow pixels seen");
        assert!(cover >= 0.97, "{tag}: the dark pixels cover {:.2}% of the shadow", cover * 100.0);
        assert!(outside <= 0.03, "{tag}: {:.2}% dark outside the shadow", outside * 100.0);
    }
}

/// A convex object casts nothing on itself: the built-in sphere under two lights, one
/// from behind and to the side (a terminator across the frame), with shadows on equals
/// it without within 1/255 at every pixel of the PNG, for a rough and a smooth surface.
#[test]
fn a_convex_sphere_does_not_shadow_itself() {
    let dir = scratch("shadows-convex");
    for (m, s) in [("0", "0.3"), ("1", "0.8")] {
        let mut frames = Vec::new();
        for on in ["on", "off"] {
            let png = dir.join(format!("{m}-{on}.png"));
            run_ok(&[
                "render", "sphere", "--shading", "standard", "--size", "256x256", "--albedo", "0.8,0.6,0.4", "--metallic", m, "--smoothness", s, "--ambient", "0.1",
                "--light", "dir=0.3,-0.4,-1,color=1,0.9,0.8", "--light", "dir=-1,0.2,-0.3,color=0.3,0.4,0.9", "--shadows", on, "--out", png.to_str().unwrap(),
            ]);
            frames.push(image::open(&png).unwrap().to_rgba8());
        }
        let worst = frames[0].pixels().zip(frames[1].pixels()).map(|(a, b)| (0..3).map(|c| (a[c] as i32 - b[c] as i32).abs()).max().unwrap()).max().unwrap();
        eprintln!("sphere metallic {m} smoothness {s}: largest difference with shadows {worst}/255");
        assert!(worst <= 1, "the sphere shadows itself: {worst}/255");
    }
}

/// The flags' bad input: a clear message and exit 2.
#[test]
fn bad_shadow_flags_are_refused() {
    for (args, needle) in [
        (vec!["render", "--shadow-map-size", "100"], "power of two"),
        (vec!["render", "--shadow-map-size", "16384"], "power of two from 64 to 8192"),
        (vec!["render", "--shadow-cascades", "5"], "1..=4"),
        (vec!["render", "--shadows", "maybe"], "not on or off"),
        (vec!["render", "--light", "dir=0,-1,0,shadows=maybe"], "not on or off"),
    ] {
        let out = run(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?} should say '{needle}':\n{err}");
    }
}

/// The book's models draw no shadows unless told, and a light with shadows=off casts
/// none: both frames equal the frame with --shadows off bit for bit.
#[test]
fn shadows_are_off_for_the_book_and_for_lights_that_say_so() {
    let dir = scratch("shadows-off");
    let file = scene(&dir, "off", [0.0, 2.0, 0.0], 0.5, (-4.0, 4.0, -4.0, 4.0));
    let (eye, target) = (DVec3::new(-5.0, 4.0, 0.0), DVec3::ZERO);
    let pairs: [(&str, Vec<&str>, Vec<&str>); 2] = [
        ("book", vec!["--shading", "disney", "--light", "dir=1,-1,0,color=3"], vec!["--shading", "disney", "--light", "dir=1,-1,0,color=3", "--shadows", "off"]),
        ("light", vec!["--light", "dir=1,-1,0,color=3,shadows=off"], vec!["--light", "dir=1,-1,0,color=3", "--shadows", "off"]),
    ];
    for (tag, a, b) in pairs {
        let fa = shoot(&dir, &format!("{tag}-a"), &file, eye, target, &a);
        let fb = shoot(&dir, &format!("{tag}-b"), &file, eye, target, &b);
        assert!(!fa.stdout.contains("shadows:"), "{tag}: no shadow maps expected:\n{}", fa.stdout);
        assert!(fa.frame.rgba == fb.frame.rgba, "{tag}: the frames differ");
    }
    // And on: the same light with shadows on darkens the floor somewhere.
    let on = shoot(&dir, "on", &file, eye, target, &["--light", "dir=1,-1,0,color=3"]);
    let off = shoot(&dir, "off", &file, eye, target, &["--light", "dir=1,-1,0,color=3", "--shadows", "off"]);
    let darker = on.frame.rgba.chunks(4).zip(off.frame.rgba.chunks(4)).filter(|(a, b)| a[0] < 0.5 * b[0]).count();
    assert!(darker > 100, "shadows on darkened only {darker} pixels");
}

/// The compute rasterizer (`--shadow-raster compute`) leaves the rasterizer's maps: the
/// frames of the default scene, of a scene lit by a point and a spot light (cube faces
/// and a perspective map), of a model with mirrored nodes (the winding) and of one with
/// MASK and BLEND casters (drawn by the rasterizer over the compute maps) agree with the
/// rasterizer's (`hw`) within 2/255 at all but 0.1% of their pixels (a texel whose
/// centre lies on an edge may be covered by either rule: a shadow edge's pixel may move).
#[test]
fn the_compute_rasterizer_leaves_the_rasterizers_maps() {
    let dir = scratch("shadows-raster");
    let samples = std::env::var_os("KAGAMI_GLTF_SAMPLES").map(PathBuf::from).unwrap_or_else(|| repo_path("../shared/gltf-samples"));
    let model = |rel: &str| samples.join(rel).to_str().expect("utf-8 path").to_string();
    let mut cases: Vec<(&str, Vec<String>)> = vec![
        ("spheres", vec!["spheres".into()]),
        ("local", ["spheres", "--light", "point=0,3,0,color=30", "--light", "spot=2,3,2,dir=-1,-1,-1,outer=50,color=30"].map(String::from).to_vec()),
    ];
    if samples.exists() {
        cases.push(("negative-scale", vec![model("NegativeScaleTest/glTF-Binary/NegativeScaleTest.glb")]));
        cases.push(("alpha-modes", vec![model("AlphaBlendModeTest/glTF-Binary/AlphaBlendModeTest.glb")]));
    } else {
        let msg = format!("SKIPPED: {} is absent: the glTF models' cases", samples.display());
        assert!(std::env::var("CI").as_deref() != Ok("true"), "{msg}: CI=true needs it");
        eprintln!("{msg}");
        println!("{msg}");
    }
    for (tag, scene) in cases {
        let mut frames = Vec::new();
        for raster in ["hw", "compute"] {
            let png = dir.join(format!("{tag}-{raster}.png"));
            let mut args: Vec<&str> = vec!["render"];
            args.extend(scene.iter().map(String::as_str));
            args.extend(["--size", "320x240", "--shadow-raster", raster, "--stats", "--out", png.to_str().unwrap()]);
            let out = String::from_utf8_lossy(&run_ok(&args).stdout).into_owned();
            let line = out.lines().find(|l| l.starts_with("shadows:")).unwrap_or_else(|| panic!("{tag}: no shadow maps:\n{out}"));
            assert_eq!(line.contains("rasterized by compute"), raster == "compute", "{tag} {raster}: {line}");
            frames.push(image::open(&png).unwrap().to_rgba8());
        }
        let d: Vec<i32> = frames[0].pixels().zip(frames[1].pixels()).map(|(a, b)| (0..3).map(|c| (a[c] as i32 - b[c] as i32).abs()).max().unwrap()).collect();
        let over = d.iter().filter(|&&x| x > 2).count();
        eprintln!("{tag}: hw against compute: largest difference {}/255, {over} of {} pixels over 2/255", d.iter().max().unwrap(), d.len());
        assert!(over as f64 <= 0.001 * d.len() as f64, "{tag}: {over} of {} pixels differ by more than 2/255 between the rasterizers", d.len());
    }
}

/// Maps whose depths outgrow the device's largest storage buffer (lavapipe's is 128 MiB:
/// 8 layers of 4096² need 512 MiB) are drawn by the rasterizer, with a warning, when
/// compute was asked for; the frame is still written.
#[test]
fn maps_too_large_for_a_storage_buffer_fall_back_to_the_rasterizer() {
    let dir = scratch("shadows-raster-limit");
    let png = dir.join("big.png");
    let out = run_ok(&["render", "spheres", "--size", "64x48", "--shadow-raster", "compute", "--shadow-map-size", "4096", "--stats", "--out", png.to_str().unwrap()]);
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    let line = stdout.lines().find(|l| l.starts_with("shadows:")).unwrap_or_else(|| panic!("no shadows line:\n{stdout}"));
    let warned = stderr.contains("more than this device's largest storage buffer");
    if ran_on_lavapipe(&stdout) {
        assert!(warned, "lavapipe's 128 MiB limit should send 512 MiB of depths to the rasterizer:\n{stderr}");
    }
    assert_eq!(line.contains("rasterized by compute"), !warned, "{line}\n{stderr}");
    assert!(png.is_file());
}
