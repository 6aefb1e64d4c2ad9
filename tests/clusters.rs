//! Clustered point and spot lights (cluster_bin.comp, lighting.glsl punctual_loop): a
//! frame shaded through the cluster lists equals the frame of the plain loop over every
//! light, on every path, for random lights, for lights whose range sphere ends exactly on
//! a cluster boundary and for lights behind the camera.
//!
//! The bound is bitwise equality, not a rounding tolerance: each cluster's list holds its
//! lights in ascending index order, so a pixel adds the lights it is listed in in the
//! plain loop's order, and every light it skips adds exactly +0.0 in the plain loop (the
//! range falloff clamp(1 − (d/r)⁴, 0, 1) is 0 at d ≥ r, the BRDF is finite, and x + 0 = x
//! in fp32). The summation order is the same, so there is no reordering error to bound.
//! Off lavapipe a driver may contract the two loops' multiply-adds differently: there the
//! compute path's tolerance (common::COMPUTE_PATH_REL) applies, for the same reason.

mod common;
use common::*;

const W: u32 = 160;
const H: u32 = 90;

fn render(dir: &std::path::Path, name: &str, extra: &[&str]) -> (Frame, String) {
    let exr = dir.join(format!("{name}.exr"));
    let png = dir.join("f.png");
    let mut args = vec!["render", "--size", "160x90", "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap(), "--stats"];
    args.extend_from_slice(extra);
    let out = run_ok(&args);
    (read_exr(&exr), String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Asserts the clustered frame equals the plain loop's: bitwise on lavapipe, else within
/// the paths' fma tolerance.
fn assert_equal(plain: &Frame, clustered: &Frame, lavapipe: bool, what: &str) {
    assert_eq!((plain.width, plain.height), (clustered.width, clustered.height));
    for (i, (p, c)) in plain.rgba.iter().zip(&clustered.rgba).enumerate() {
        let (x, y) = ((i / 4) as u32 % plain.width, (i / 4) as u32 / plain.width);
        if lavapipe {
            assert!(p.to_bits() == c.to_bits(), "{what}: value {i} (pixel {x},{y}): plain {p:e}, clustered {c:e}: not bitwise equal");
        } else {
            assert!((p - c).abs() <= COMPUTE_PATH_REL * p.abs().max(c.abs()) + COMPUTE_PATH_ABS, "{what}: value {i} (pixel {x},{y}): plain {p:e}, clustered {c:e}");
        }
    }
}

/// How many values differ between two frames.
fn differing(a: &Frame, b: &Frame) -> usize {
    a.rgba.iter().zip(&b.rgba).filter(|(x, y)| x.to_bits() != y.to_bits()).count()
}

/// `--stats`' cluster line: the busiest cluster's light count and the overflowed clusters.
fn cluster_line(stats: &str) -> (u32, u32) {
    let line = stats.lines().find(|l| l.starts_with("clusters:")).unwrap_or_else(|| panic!("no clusters: line in\n{stats}"));
    let words: Vec<&str> = line.split_whitespace().collect();
    (words[2].parse().unwrap(), words[4].parse().unwrap())
}

/// `--stats`' camera near and far planes.
fn near_far(stats: &str) -> (f64, f64) {
    let line = stats.lines().find(|l| l.starts_with("lights:")).expect("a lights: line in --stats");
    let num = |key: &str| -> f64 { line.split(key).nth(1).and_then(|r| r.split_whitespace().next()).and_then(|v| v.parse().ok()).unwrap_or_else(|| panic!("no {key} in {line}")) };
    (num("near "), num("far "))
}

#[test]
fn clustered_shading_equals_the_plain_loop_on_every_path() {
    let dir = scratch("clusters-random");
    for path in ["forward", "compute", "gbuffer"] {
        let lights = ["--point-lights", "400", "--seed", "5", "--path", path];
        let (plain, stats_off) = render(&dir, &format!("{path}-off"), &[&lights[..], &["--clusters", "off"]].concat());
        let (clustered, stats_on) = render(&dir, &format!("{path}-on"), &[&lights[..], &["--clusters", "on"]].concat());
        assert!(stats_off.contains("400 point/spot, plain loop"), "{stats_off}");
        assert!(stats_on.contains("400 point/spot, clustered"), "{stats_on}");
        let busiest = cluster_line(&stats_on);
        assert!(busiest.0 > 0 && busiest.0 <= 400 && busiest.1 == 0, "{path}: {busiest:?}");
        // The point lights light the frame: equality is not that of two unlit frames.
        let (unlit, _) = render(&dir, &format!("{path}-none"), &["--path", path]);
        let lit = differing(&plain, &unlit);
        assert!(lit > (W * H) as usize, "{path}: the 400 point lights change only {lit} values");
        assert_equal(&plain, &clustered, ran_on_lavapipe(&stats_on), &format!("{path}, 400 random point lights"));
    }
}

/// The eye looks down at a plane from above and in front, so that its pixels span many
/// depth slices. Lights: on the view axis with a range that ends exactly at a slice
/// boundary (the far and the near side of the sphere), beside it with a range that ends
/// exactly at a tile boundary at their depth, and behind the camera (positive view z)
/// with ranges that reach the plane.
#[test]
fn lights_on_cluster_boundaries_and_behind_the_camera_shade_as_the_plain_loop() {
    let dir = scratch("clusters-boundaries");
    let gltf = dir.join("plane.gltf");
    let mut g = common::gltf_builder::Gltf::default();
    let m = g.material(serde_json::json!({"pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.5}}));
    g.quad((-4.0, -4.0, 4.0, 4.0), 0.0, m, &[]);
    g.write(&gltf);
    // Eye at (0, -3, 2) looking at the origin: view depth along f = (0, 3, -2) / |.|.
    let eye = glam::DVec3::new(0.0, -3.0, 2.0);
    let forward = (-eye).normalize();
    let up_hint = glam::DVec3::Z;
    let right = forward.cross(up_hint).normalize();
    let up = right.cross(forward);
    let base = ["render", gltf.to_str().unwrap(), "--camera", "eye=0,-3,2,target=0,0,0,up=0,0,1", "--fov", "60", "--env", "none", "--ambient", "0"];
    let exr0 = dir.join("probe.exr");
    let probe = run_ok(&[&base[..], &["--size", "160x90", "--light", "dir=0,0,-1,color=0", "--exr", exr0.to_str().unwrap(), "--out", dir.join("p.png").to_str().unwrap(), "--stats"]].concat());
    let (near, far) = near_far(&String::from_utf8_lossy(&probe.stdout));
    assert!(near > 0.0 && far > near, "near {near}, far {far}");
    let slice = |k: f64| near * (far / near).powf(k / 24.0);
    let tan_y = (30f64).to_radians().tan();
    let tan_x = tan_y * W as f64 / H as f64;

    let mut lights: Vec<String> = Vec::new();
    let mut add = |p: glam::DVec3, r: f64| lights.push(format!("point={},{},{},color=4,range={}", p.x as f32, p.y as f32, p.z as f32, r as f32));
    let to_plane = eye.length();
    for k in [6.0, 9.0, 12.0, 15.0, 18.0] {
        let d = slice(k);
        // Centre in front of the boundary, far side of the sphere exactly on it.
        let centre = to_plane * 0.9;
        if d > centre {
            add(eye + forward * centre, d - centre);
        }
        // Centre behind the boundary (under the plane), near side exactly on it.
        let centre = to_plane * 1.1;
        if d < centre {
            add(eye + forward * centre, centre - d);
        }
    }
    // Beside the axis at the plane's depth: the sphere's left side at tile boundary i.
    for i in [3.0, 7.0, 12.0] {
        let d = to_plane;
        let x_boundary = (i / 16.0 * 2.0 - 1.0) * tan_x * d;
        let r = 0.4;
        add(eye + forward * d + right * (x_boundary + r) + up * 0.05, r);
        // Below it on screen: a tile row boundary.
        let y_boundary = (1.0 - 5.0 / 9.0 * 2.0) * tan_y * d;
        add(eye + forward * d + up * (y_boundary - r) + right * 0.05 * i, r);
    }
    // Behind the camera: view depth negative, ranges long enough to reach the plane.
    for (dx, back, r) in [(0.0, 0.5, 4.5), (1.0, 1.0, 5.0), (-1.5, 2.0, 6.0)] {
        add(eye - forward * back + right * dx + up * 0.3, r);
    }
    assert!(lights.len() >= 12, "{lights:?}");
    let light_args: Vec<&str> = lights.iter().flat_map(|l| ["--light", l.as_str()]).collect();
    for path in ["forward", "compute", "gbuffer"] {
        let mut frames = Vec::new();
        let mut lavapipe = true;
        for mode in ["off", "on"] {
            let exr = dir.join(format!("{path}-{mode}.exr"));
            let out = run_ok(&[&base[..], &["--size", "160x90", "--path", path, "--clusters", mode, "--exr", exr.to_str().unwrap(), "--out", dir.join("f.png").to_str().unwrap(), "--stats"], &light_args[..]].concat());
            let stats = String::from_utf8_lossy(&out.stdout).into_owned();
            assert_eq!(stats.contains("clustered"), mode == "on", "{stats}");
            lavapipe = ran_on_lavapipe(&stats);
            frames.push(read_exr(&exr));
        }
        let unlit = read_exr(&exr0);
        let lit = differing(&frames[0], &unlit);
        assert!(lit > (W * H) as usize / 4, "{path}: the boundary lights change only {lit} values");
        assert_equal(&frames[0], &frames[1], lavapipe, &format!("{path}, boundary and behind-camera lights"));
    }
}

/// More lights over one cluster than its list holds: the overflow is counted (read back
/// from the GPU's lists), and those pixels' plain loop keeps the frame equal.
#[test]
fn overflowing_clusters_are_counted_and_still_shade_as_the_plain_loop() {
    let dir = scratch("clusters-overflow");
    let lights = ["--point-lights", "10000", "--seed", "2"];
    let (plain, _) = render(&dir, "off", &[&lights[..], &["--clusters", "off"]].concat());
    let (clustered, stats) = render(&dir, "on", &[&lights[..], &["--clusters", "on"]].concat());
    let (busiest, over) = cluster_line(&stats);
    assert!(busiest > 1024 && over > 0, "10000 lights: busiest cluster {busiest}, {over} overflowed");
    assert_equal(&plain, &clustered, ran_on_lavapipe(&stats), "10000 point lights, overflowing clusters");
}

/// `--stats`' count of light-cluster pairs listed.
fn listed_pairs(stats: &str) -> u64 {
    let line = stats.lines().find(|l| l.starts_with("clusters:")).unwrap_or_else(|| panic!("no clusters: line in\n{stats}"));
    line.split(", ").find_map(|p| p.strip_suffix(" light-cluster pairs listed")).and_then(|n| n.trim().parse().ok()).unwrap_or_else(|| panic!("no pair count in {line}"))
}

/// Spot lights are binned by their cone as well as their range: clusters outside the
/// cone do not list them, and the frame still equals the plain loop's (a point outside
/// the outer cone gets exactly 0 from the light). The cone culling must do something:
/// the same lights as point lights (same positions and ranges) list far more pairs.
#[test]
fn spot_lights_are_binned_by_their_cone_and_shade_as_the_plain_loop() {
    let dir = scratch("clusters-spots");
    let gltf = dir.join("plane.gltf");
    let mut g = common::gltf_builder::Gltf::default();
    let m = g.material(serde_json::json!({"pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.4}}));
    g.quad((-4.0, -4.0, 4.0, 4.0), 0.0, m, &[]);
    g.write(&gltf);
    let base = ["render", gltf.to_str().unwrap(), "--camera", "eye=0,-4,3,target=0,0,0,up=0,0,1", "--fov", "60", "--env", "none", "--ambient", "0"];
    // A fixed stream (numerical recipes' LCG): positions over the plane, axes in every
    // direction (down onto it, sideways, up away from it), cones of 3 to 70 degrees.
    let mut state = 12345u32;
    let mut next = move || {
        state = state.wrapping_mul(1664525).wrapping_add(1013904223);
        (state >> 8) as f32 / 16_777_216.0
    };
    let (mut spots, mut points) = (Vec::new(), Vec::new());
    for _ in 0..60 {
        let p = [next() * 6.0 - 3.0, next() * 6.0 - 3.0, 0.2 + next() * 1.8];
        let d = glam::Vec3::new(next() * 2.0 - 1.0, next() * 2.0 - 1.0, next() * 2.0 - 1.4).normalize_or(glam::Vec3::NEG_Z);
        let outer = 3.0 + next() * 67.0;
        let range = 1.0 + next() * 3.0;
        spots.push(format!("spot={},{},{},dir={},{},{},color=6,inner={},outer={outer},range={range}", p[0], p[1], p[2], d.x, d.y, d.z, outer * 0.6));
        points.push(format!("point={},{},{},color=6,range={range}", p[0], p[1], p[2]));
    }
    let args = |lights: &[String]| -> Vec<String> { lights.iter().flat_map(|l| ["--light".to_string(), l.clone()]).collect() };
    let (spot_args, point_args) = (args(&spots), args(&points));
    let (f_png, p_png) = (dir.join("f.png"), dir.join("p.png"));
    for path in ["forward", "compute"] {
        let mut frames = Vec::new();
        let mut stats_on = String::new();
        for mode in ["off", "on"] {
            let exr = dir.join(format!("{path}-{mode}.exr"));
            let mut a: Vec<&str> = base.to_vec();
            a.extend_from_slice(&["--size", "160x90", "--path", path, "--clusters", mode, "--exr", exr.to_str().unwrap(), "--out", f_png.to_str().unwrap(), "--stats"]);
            a.extend(spot_args.iter().map(String::as_str));
            let out = run_ok(&a);
            stats_on = String::from_utf8_lossy(&out.stdout).into_owned();
            frames.push(read_exr(&exr));
        }
        let lit = frames[0].rgba.chunks_exact(4).filter(|p| p[0] > 0.0).count();
        assert!(lit > (W * H) as usize / 4, "{path}: the spot lights light only {lit} pixels");
        assert_equal(&frames[0], &frames[1], ran_on_lavapipe(&stats_on), &format!("{path}, 60 spot lights"));
        if path == "forward" {
            let mut a: Vec<&str> = base.to_vec();
            a.extend_from_slice(&["--size", "160x90", "--clusters", "on", "--out", p_png.to_str().unwrap(), "--stats"]);
            a.extend(point_args.iter().map(String::as_str));
            let points_stats = String::from_utf8_lossy(&run_ok(&a).stdout).into_owned();
            let (s, p) = (listed_pairs(&stats_on), listed_pairs(&points_stats));
            eprintln!("light-cluster pairs: 60 spot lights {s}, the same as point lights {p}");
            assert!(s > 0 && (s as f64) < 0.6 * p as f64, "cone culling listed {s} pairs against {p} for the range spheres alone");
        }
    }
}
