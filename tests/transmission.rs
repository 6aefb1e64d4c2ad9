//! KHR_materials_transmission, _volume and _dispersion in the forward pass (render/
//! transmission.rs, glsl/include/transmission.glsl), checked against closed forms on
//! scenes built in code and against the AttenuationTest model's own answer key.

mod common;
use common::gltf_builder::Gltf;
use common::*;
use serde_json::json;

/// The emissive backdrop's colour (KHR_materials_unlit: its radiance).
const BEHIND: [f64; 3] = [0.8, 0.5, 0.2];
/// glTF's dielectric at IOR 1.5: f0 = ((1.5 - 1) / (1.5 + 1))^2.
const F0: f64 = 0.04;
/// How far the split sum's specular albedo of a mirror-smooth dielectric seen head on
/// may be from f0 (the DFG table at N.V = 1 and the smallest roughness), relative to
/// 1 - f0: the table is sampled, not exact.
const SPLIT_SUM_SLACK: f64 = 4e-3;

/// A transmissive quad (z = 0, white, smooth, `ext` its material extensions) in front
/// of an unlit backdrop of colour BEHIND (z = -2), seen head on from z = 2 through a
/// narrow view: returns the frame's centre pixel (linear RGB). `ambient` is the constant
/// ambient (no environment, no lights, no shadows or occlusion: the closed forms' terms
/// alone).
fn centre_through(name: &str, ext: serde_json::Value, ambient: f64, extra: &[&str]) -> [f64; 3] {
    let dir = scratch(&format!("transmission-{name}"));
    let mut g = Gltf::default();
    let backdrop = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [BEHIND[0], BEHIND[1], BEHIND[2], 1.0]}, "extensions": {"KHR_materials_unlit": {}}}));
    let glass = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0.0, "roughnessFactor": 0.0}, "extensions": ext}));
    g.quad((-4.0, -4.0, 4.0, 4.0), -2.0, backdrop, &[]);
    g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, glass, &[]);
    g.extensions_used = vec!["KHR_materials_unlit".into(), "KHR_materials_transmission".into(), "KHR_materials_volume".into()];
    let path = dir.join("scene.gltf");
    g.write(&path);
    let exr = dir.join("f.exr");
    let amb = format!("{ambient}");
    let mut args = vec![
        "render", path.to_str().unwrap(), "--size", "9x9", "--camera", "eye=0,0,2,target=0,0,0,up=0,1,0", "--fov", "4", "--ambient", &amb, "--env", "none", "--light", "dir=0,0,-1,color=0",
        "--shadows", "off", "--ao", "off", "--multiscatter", "off", "--exr", exr.to_str().unwrap(), "--out",
    ];
    let png = dir.join("f.png");
    args.push(png.to_str().unwrap());
    args.extend_from_slice(extra);
    let out = run_ok(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("warning"), "{name}: {stderr}");
    let p = read_exr(&exr).px(4, 4);
    [p[0] as f64, p[1] as f64, p[2] as f64]
}

fn assert_near(got: [f64; 3], want: [f64; 3], rel: f64, what: &str) {
    for c in 0..3 {
        assert!((got[c] - want[c]).abs() <= rel * want[c].abs().max(1e-3), "{what} channel {c}: {} vs the closed form's {} (all: {got:?} vs {want:?})", got[c], want[c]);
    }
}

#[test]
fn a_thin_transmissive_plane_transmits_t_times_one_minus_fresnel_and_keeps_the_rest_diffuse() {
    // glTF's dielectric base is mix(diffuse, btdf, t): head on and mirror smooth, the
    // plane lets through t (1 - F0) of what lies behind it (tinted by its white base),
    // and its constant ambient, a diffuse term, is weighed by 1 - t.
    let ambient = 0.3;
    for t in [0.0, 0.25, 1.0] {
        let got = centre_through(&format!("thin-{t}"), json!({"KHR_materials_transmission": {"transmissionFactor": t}}), ambient, &[]);
        let want = [0, 1, 2].map(|c| (1.0 - t) * ambient + t * (1.0 - F0) * BEHIND[c]);
        assert_near(got, want, SPLIT_SUM_SLACK + 2e-3, &format!("transmission {t}"));
    }
}

#[test]
fn a_slab_transmits_the_attenuation_colour_to_the_power_of_thickness_over_distance() {
    // KHR_materials_volume, head on: the refracted ray runs straight through the
    // thickness d, and Beer-Lambert leaves c^(d / a) of the light (the spec's
    // attenuation formula); the plane's node scale of 2 doubles d (thickness is in
    // model units).
    let c = [0.5, 0.8, 1.0];
    for (name, d, a, scale) in [("slab", 0.5, 0.25, 1.0), ("scaled", 0.25, 0.25, 2.0), ("far", 0.5, 2.0, 1.0)] {
        let ext = json!({"KHR_materials_transmission": {"transmissionFactor": 1.0}, "KHR_materials_volume": {"thicknessFactor": d, "attenuationDistance": a, "attenuationColor": c}});
        let got = if scale == 1.0 {
            centre_through(name, ext, 0.0, &[])
        } else {
            scaled_slab(name, ext, scale)
        };
        let want = [0, 1, 2].map(|k| (1.0 - F0) * BEHIND[k] * f64::powf(c[k], d * scale / a));
        assert_near(got, want, SPLIT_SUM_SLACK + 3e-3, name);
    }
}

/// `centre_through`'s scene with the glass quad's node scaled by `scale` about its
/// centre (kept at z = 0).
fn scaled_slab(name: &str, ext: serde_json::Value, scale: f64) -> [f64; 3] {
    let dir = scratch(&format!("transmission-{name}"));
    let mut g = Gltf::default();
    let backdrop = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [BEHIND[0], BEHIND[1], BEHIND[2], 1.0]}, "extensions": {"KHR_materials_unlit": {}}}));
    let glass = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0.0, "roughnessFactor": 0.0}, "extensions": ext}));
    g.quad((-4.0, -4.0, 4.0, 4.0), -2.0, backdrop, &[]);
    let node = g.quad((-0.5, -0.5, 0.5, 0.5), 0.0, glass, &[]);
    g.nodes[node]["scale"] = json!([scale, scale, scale]);
    g.extensions_used = vec!["KHR_materials_unlit".into(), "KHR_materials_transmission".into(), "KHR_materials_volume".into()];
    let path = dir.join("scene.gltf");
    g.write(&path);
    let exr = dir.join("f.exr");
    run_ok(&[
        "render", path.to_str().unwrap(), "--size", "9x9", "--camera", "eye=0,0,2,target=0,0,0,up=0,1,0", "--fov", "4", "--ambient", "0", "--env", "none", "--light", "dir=0,0,-1,color=0", "--shadows", "off",
        "--ao", "off", "--multiscatter", "off", "--exr", exr.to_str().unwrap(), "--out", dir.join("f.png").to_str().unwrap(),
    ]);
    let p = read_exr(&exr).px(4, 4);
    [p[0] as f64, p[1] as f64, p[2] as f64]
}

#[test]
fn a_metallic_or_absent_transmission_keeps_the_surface_opaque() {
    // The transmitted share is (1 - metallic) t: a metal lets nothing through, and a
    // black one with no light reflects nothing either.
    let got = centre_through("metal", json!({"KHR_materials_transmission": {"transmissionFactor": 1.0}}), 0.0, &[]);
    assert!(got[0] > 0.5, "the dielectric transmits: {got:?}");
    let dir = scratch("transmission-metal-1");
    let mut g = Gltf::default();
    let backdrop = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [BEHIND[0], BEHIND[1], BEHIND[2], 1.0]}, "extensions": {"KHR_materials_unlit": {}}}));
    let glass = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 1.0, "roughnessFactor": 0.0}, "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0}}}));
    g.quad((-4.0, -4.0, 4.0, 4.0), -2.0, backdrop, &[]);
    g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, glass, &[]);
    g.extensions_used = vec!["KHR_materials_unlit".into(), "KHR_materials_transmission".into()];
    let path = dir.join("scene.gltf");
    g.write(&path);
    let exr = dir.join("f.exr");
    run_ok(&[
        "render", path.to_str().unwrap(), "--size", "9x9", "--camera", "eye=0,0,2,target=0,0,0,up=0,1,0", "--fov", "4", "--ambient", "0", "--env", "none", "--light", "dir=0,0,-1,color=0", "--shadows", "off",
        "--ao", "off", "--exr", exr.to_str().unwrap(), "--out", dir.join("f.png").to_str().unwrap(),
    ]);
    let p = read_exr(&exr).px(4, 4);
    assert!(p[0].abs() < 1e-6 && p[1].abs() < 1e-6 && p[2].abs() < 1e-6, "a metal transmits nothing: {p:?}");
}

#[test]
fn the_compute_path_draws_transmission_opaque_and_says_so() {
    let dir = scratch("transmission-compute");
    let mut g = Gltf::default();
    let m = g.material(json!({"pbrMetallicRoughness": {"metallicFactor": 0.0}, "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0}}}));
    g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, m, &[]);
    g.extensions_used = vec!["KHR_materials_transmission".into()];
    let path = dir.join("scene.gltf");
    g.write(&path);
    let out = run_ok(&["render", path.to_str().unwrap(), "--size", "16x16", "--path", "compute", "--out", dir.join("f.png").to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("KHR_materials_transmission, which --path compute draws opaque"), "{stderr}");
    // The forward path transmits, and shows its two halves and the copy in --stats.
    let out = run_ok(&["render", path.to_str().unwrap(), "--size", "16x16", "--stats", "--out", dir.join("g.png").to_str().unwrap()]);
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(!text.contains("draws opaque"), "{text}");
    assert!(text.contains("transmission"), "{text}");
}

#[test]
fn attenuation_test_columns_match_their_sample_colour() {
    // The model's README: row 1 ("Sample Color") is the answer key, thin-walled cubes
    // whose base colours are the attenuation formula's results; each of the four volume
    // rows (thickness factor, thickness texture, node scale, attenuation distance) must
    // show the same shade in each column, and the shade deepens with the column's
    // thickness. Seen face on (as the README asks), in a uniform environment (a light's
    // mirror highlight on the smooth faces near the view axis, or the studio's sky above
    // and floor below reflected in the upper and lower rows, would cover the shade),
    // shadows and occlusion off so that the backdrop behind every cube is lit alike.
    let Some(dir) = kagami::testdata::gltf_samples_or_skip("attenuation_test_columns_match_their_sample_colour") else { return };
    let file = dir.join("AttenuationTest/glTF-Binary/AttenuationTest.glb");
    let out_dir = scratch("transmission-attenuation");
    let exr = out_dir.join("f.exr");
    let (w, h) = (640u32, 640u32);
    let fov = 30.0f64;
    let (eye_x, eye_y, eye_z) = (1.25f64, 0.0f64, 32.0f64);
    let camera = format!("eye={eye_x},{eye_y},{eye_z},target={eye_x},{eye_y},0,up=0,1,0");
    let out = run_ok(&[
        "render", file.to_str().unwrap(), "--size", &format!("{w}x{h}"), "--camera", &camera, "--fov", &format!("{fov}"), "--shadows", "off", "--ao", "off", "--light", "dir=0,0,-1,color=0", "--env", "uniform=1,1,1",
        "--exr", exr.to_str().unwrap(),
        "--out", out_dir.join("f.png").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("KHR_materials_transmission") && !stderr.contains("KHR_materials_volume"), "{stderr}");
    let f = read_exr(&exr);
    // The cubes' centres (the nodes' translations), projected by the camera above.
    let columns = [-3.5f64, -2.0, 0.0, 2.5, 6.0];
    let rows = [6.0f64, 3.0, 0.0, -3.0, -6.0];
    let focal = (h as f64 / 2.0) / (fov.to_radians() / 2.0).tan();
    // The median of the central fifth of the cube's face (the backdrop's grid lines seen
    // through it shift under refraction; the median looks past them).
    let sizes = [0.25f64, 0.5, 1.0, 1.5, 2.0];
    let patch = |x: f64, y: f64, size: f64| -> [f64; 3] {
        let px = w as f64 / 2.0 + (x - eye_x) * focal / eye_z;
        let py = h as f64 / 2.0 - (y - eye_y) * focal / eye_z;
        let r = (0.2 * size * focal / eye_z).round().max(1.0) as i32;
        let mut per = [Vec::new(), Vec::new(), Vec::new()];
        for dy in -r..=r {
            for dx in -r..=r {
                let p = f.px((px.round() as i32 + dx) as u32, (py.round() as i32 + dy) as u32);
                for c in 0..3 {
                    per[c].push(p[c] as f64);
                }
            }
        }
        per.map(|mut v| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        })
    };
    let mut table = String::new();
    let mut worst: f64 = 0.0;
    for (ci, &x) in columns.iter().enumerate() {
        let key = patch(x, rows[0], sizes[ci]);
        for (ri, &y) in rows.iter().enumerate().skip(1) {
            // The last row's cubes are all of unit size.
            let got = patch(x, y, if ri == 4 { 1.0 } else { sizes[ci] });
            // Relative difference of the red channel (the most attenuated: 0.1^d) and the green.
            for c in 0..2 {
                let rel = (got[c] - key[c]).abs() / key[c].max(1e-3);
                worst = worst.max(rel);
                table += &format!("column {ci} row {ri} channel {c}: {:.4} vs key {:.4} ({:.1} %)\n", got[c], key[c], 100.0 * rel);
            }
        }
    }
    println!("{table}");
    // The thickness texture's row reads its thickness from 8-bit texels, filtered (5 %
    // here); one column to the next differs by 20 % or more in red.
    assert!(worst < 0.08, "a row differs from its column's sample colour by {:.1} %:\n{table}", 100.0 * worst);
    for (ri, &y) in rows.iter().enumerate() {
        let reds: Vec<f64> = columns.iter().enumerate().map(|(ci, &x)| patch(x, y, if ri == 4 { 1.0 } else { sizes[ci] })[0]).collect();
        assert!(reds.windows(2).all(|p| p[1] < p[0] * 0.85), "row {ri}: red must fall with each thicker column: {reds:?}");
    }
}

#[test]
fn a_light_behind_a_thin_rough_pane_shines_through_it_alike_in_the_raster_and_the_path_tracer() {
    // A thin-walled rough pane (t = 1, white, roughness 0.5) lit from behind at 20
    // degrees off the view axis, nothing else in the scene: what the eye sees is the
    // transmission lobe of the light alone, which the raster evaluates per light and the
    // path tracer by next-event estimation through the pane (a directional light is
    // reached no other way); both evaluate (1 - F) base D V N.L about the mirrored light.
    let dir = scratch("transmission-backlit");
    let mut g = Gltf::default();
    let glass = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0.0, "roughnessFactor": 0.5}, "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0}}}));
    g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, glass, &[]);
    g.extensions_used = vec!["KHR_materials_transmission".into()];
    let path = dir.join("scene.gltf");
    g.write(&path);
    let (s, c) = 20f64.to_radians().sin_cos();
    // The light travels toward +Z (from behind the pane toward the eye), tilted along X.
    let light = format!("dir={},0,{},color=2", -s, c);
    let mut centre = Vec::new();
    for integrator in ["raster", "path"] {
        let exr = dir.join(format!("{integrator}.exr"));
        let mut args = vec![
            "render", path.to_str().unwrap(), "--size", "9x9", "--camera", "eye=0,0,2,target=0,0,0,up=0,1,0", "--fov", "2", "--light", &light, "--ambient", "0", "--env", "none", "--shadows", "off",
            "--ao", "off", "--multiscatter", "off", "--integrator", integrator, "--exr", exr.to_str().unwrap(), "--out",
        ];
        let png = dir.join(format!("{integrator}.png"));
        args.push(png.to_str().unwrap());
        if integrator == "path" {
            args.extend(["--spp", "64", "--max-bounces", "1"]);
        }
        run_ok(&args);
        let f = read_exr(&exr);
        centre.push((0..3).map(|k| f.px(4, 4)[k] as f64).collect::<Vec<f64>>());
    }
    for k in 0..3 {
        assert!(centre[0][k] > 0.01, "the raster lets the light through: {:?}", centre[0]);
        assert!((centre[1][k] / centre[0][k] - 1.0).abs() < 0.02, "channel {k}: path {} vs raster {}", centre[1][k], centre[0][k]);
    }
}

/// A smooth glass sphere (radius 1, a volume: KHR_materials_volume, no absorption) in
/// front of an unlit backdrop of black and white vertical stripes (z = -3), seen from
/// z = 3 by the path tracer: the frame (linear RGB). `glass` is the sphere's extensions.
fn sphere_over_stripes(name: &str, glass: serde_json::Value, spp: &str) -> Frame {
    let dir = scratch(&format!("transmission-{name}"));
    let mut g = Gltf::default();
    // 32x1 texels, 4 white then 4 black: 4 stripe pairs across the backdrop.
    let stripes: Vec<u8> = (0..32).flat_map(|i| if (i / 4) % 2 == 0 { [255, 255, 255, 255] } else { [0, 0, 0, 255] }).collect();
    let t = g.texture(32, 1, stripes, json!({"magFilter": 9728, "minFilter": 9728}));
    let backdrop = g.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": t}}, "extensions": {"KHR_materials_unlit": {}}}));
    let m = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0.0, "roughnessFactor": 0.0}, "extensions": glass}));
    g.quad((-4.0, -4.0, 4.0, 4.0), -3.0, backdrop, &[]);
    g.sphere([0.0, 0.0, 0.0], 1.0, 96, 48, m);
    g.extensions_used = vec!["KHR_materials_unlit".into(), "KHR_materials_transmission".into(), "KHR_materials_volume".into(), "KHR_materials_ior".into(), "KHR_materials_dispersion".into()];
    let path = dir.join("scene.gltf");
    g.write(&path);
    let (exr, png) = (dir.join("f.exr"), dir.join("f.png"));
    let args = [
        "render", path.to_str().unwrap(), "--size", "32x32", "--camera", "eye=0,0,3,target=0,0,0,up=0,1,0", "--fov", "30", "--env", "none", "--light", "dir=0,0,-1,color=0", "--ambient", "0",
        "--integrator", "path", "--spp", spp, "--max-bounces", "12", "--seed", "3", "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap(),
    ];
    let out = run_ok(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // The UV sphere's pole triangles are degenerate (skipped, said); nothing else warns.
    assert!(!stderr.lines().any(|l| l.contains("warning") && !l.contains("degenerate")), "{name}: {stderr}");
    read_exr(&exr)
}

fn glass(ior: f64, dispersion: f64) -> serde_json::Value {
    json!({"KHR_materials_transmission": {"transmissionFactor": 1.0}, "KHR_materials_volume": {"thicknessFactor": 1.0}, "KHR_materials_ior": {"ior": ior}, "KHR_materials_dispersion": {"dispersion": dispersion}})
}

/// The sum over the frame of |a's channel ca - b's channel cb|.
fn channel_distance(a: &Frame, ca: usize, b: &Frame, cb: usize) -> f64 {
    let mut d = 0.0;
    for y in 0..a.height {
        for x in 0..a.width {
            d += (a.px(x, y)[ca] as f64 - b.px(x, y)[cb] as f64).abs();
        }
    }
    d
}

#[test]
fn the_path_tracer_refracts_each_channel_by_its_own_ior_under_dispersion() {
    // KHR_materials_dispersion 8 on IOR 1.5 spreads the channels' IORs to 1.4 (red), 1.5
    // and 1.6 (blue): half spread (ior - 1) 0.025 dispersion, as the raster's
    // transmission.glsl. Seen through the sphere (a lens), the stripes of the dispersive
    // glass's red channel must be those of a plain glass of IOR 1.4, its blue those of
    // IOR 1.6 (each up to the noise of a third of the paths, which carry one channel
    // each); a path tracer with one IOR for all three shows the same stripes in each.
    let spread = 0.5 * 0.025 * 8.0;
    let spp = "256";
    let d = sphere_over_stripes("dispersion-8", glass(1.5, 8.0), spp);
    let red = sphere_over_stripes("ior-red", glass(1.5 - spread, 0.0), spp);
    let blue = sphere_over_stripes("ior-blue", glass(1.5 + spread, 0.0), spp);
    let (r_r, r_b) = (channel_distance(&d, 0, &red, 0), channel_distance(&d, 0, &blue, 0));
    let (b_b, b_r) = (channel_distance(&d, 2, &blue, 2), channel_distance(&d, 2, &red, 2));
    let lenses = channel_distance(&red, 0, &blue, 0);
    eprintln!("red channel: {r_r:.1} from IOR 1.4's, {r_b:.1} from 1.6's; blue: {b_b:.1} from 1.6's, {b_r:.1} from 1.4's; the two lenses {lenses:.1} apart");
    assert!(lenses > 20.0, "the two IORs' stripes look alike ({lenses}): the scene cannot tell them apart");
    assert!(r_r < 0.5 * r_b, "the dispersive red is not IOR 1.4's: {r_r} from it, {r_b} from IOR 1.6's");
    assert!(b_b < 0.5 * b_r, "the dispersive blue is not IOR 1.6's: {b_b} from it, {b_r} from IOR 1.4's");
    // Each channel keeps its energy: the frame's mean per channel is the plain glass's
    // (a path carrying one channel weighs it by 3).
    let mean = |f: &Frame, c: usize| (0..f.height).flat_map(|y| (0..f.width).map(move |x| (x, y))).map(|(x, y)| f.px(x, y)[c] as f64).sum::<f64>() / (f.width * f.height) as f64;
    for (c, plain) in [(0, &red), (2, &blue)] {
        let (got, want) = (mean(&d, c), mean(plain, c));
        assert!((got / want - 1.0).abs() < 0.05, "channel {c}: the dispersive glass's mean {got} vs the plain glass's {want}");
    }
}
