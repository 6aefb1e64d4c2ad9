//! The analytic probe: a unit sphere under directional light, shaded with `lambert`,
//! checked pixel by pixel against albedo·color·max(0, N·L)/π evaluated with the exact
//! sphere normal where the pixel centre's ray meets the sphere.

mod common;
use common::*;
use std::f64::consts::PI;

/// Angular step of the probe sphere's tessellation (256 segments, 128 rings: both π/128).
const STEP: f64 = PI / 128.0;

/// Largest gap between a facet and the sphere: a facet's vertices lie on a circle of
/// angular radius at most half the quad's diagonal, √2·STEP/2, so the gap is at most
/// 1 − cos(STEP/√2) ≈ 1.5e-4.
fn max_facet_gap() -> f64 {
    1.0 - (STEP / 2f64.sqrt()).cos()
}

/// fp32 rounding through the transforms, interpolation and shading: a few hundred ulps
/// of values near 1, far below the tessellation error it is added to.
const FP32_SLACK: f64 = 2e-5;

/// Pixels whose exact N·V is below this are the silhouette band: coverage there depends
/// on the facets, not the sphere, so they are only checked for being finite and bounded.
/// At N·V = 0.2, tan γ ≈ 4.9 keeps the normal error under 8e-4 rad.
const MIN_COS_VIEW: f64 = 0.2;

/// Rays passing farther than this outside the unit sphere must hit nothing: the polygon
/// lies inside the sphere, and one pixel at 512² spans ~0.003 at the sphere's distance.
const BACKGROUND_MARGIN: f64 = 0.01;

struct Case<'a> {
    name: &'a str,
    size: u32,
    albedo: [f64; 3],
    light_dir: [f64; 3],
    color: [f64; 3],
}

fn check(case: &Case) {
    let dir = scratch(case.name);
    let exr = dir.join("sphere.exr");
    let png = dir.join("sphere.png");
    let size = format!("{0}x{0}", case.size);
    let light = format!(
        "dir={},{},{},color={},{},{}",
        case.light_dir[0], case.light_dir[1], case.light_dir[2], case.color[0], case.color[1], case.color[2]
    );
    let albedo = format!("{},{},{}", case.albedo[0], case.albedo[1], case.albedo[2]);
    run_ok(&[
        "render", "sphere", "--shading", "lambert", "--size", &size, "--albedo", &albedo, "--light", &light, "--exr",
        exr.to_str().unwrap(), "--out", png.to_str().unwrap(),
    ]);
    let f = read_exr(&exr);
    assert_eq!((f.width, f.height), (case.size, case.size));

    let l = glam::DVec3::from(case.light_dir).normalize() * -1.0;
    let eye = glam::DVec3::new(0.0, 0.0, 3.0);
    let tan_half = (45f64.to_radians() / 2.0).tan();
    let (w, h) = (f.width as f64, f.height as f64);
    let gap = max_facet_gap();
    let mut checked = 0;
    let mut worst = 0.0f64;
    for y in 0..f.height {
        for x in 0..f.width {
            let ndc_x = (x as f64 + 0.5) / w * 2.0 - 1.0;
            let ndc_y = 1.0 - (y as f64 + 0.5) / h * 2.0;
            let d = glam::DVec3::new(ndc_x * tan_half * (w / h), ndc_y * tan_half, -1.0).normalize();
            // Ray eye + t d against the unit sphere.
            let b = eye.dot(d);
            let disc = b * b - (eye.length_squared() - 1.0);
            let px = f.px(x, y);
            assert!(px.iter().all(|v| v.is_finite()), "pixel ({x},{y}) is not finite: {px:?}");
            let miss_distance = (eye - d * b).length(); // closest approach to the centre
            if disc < 0.0 {
                if miss_distance > 1.0 + BACKGROUND_MARGIN {
                    assert_eq!(px, [0.0; 4], "background pixel ({x},{y}) is not the clear value");
                }
                continue;
            }
            let t = -b - disc.sqrt();
            let n = (eye + d * t).normalize();
            let cos_view = n.dot(-d);
            let nl = n.dot(l).max(0.0);
            let scale: Vec<f64> = (0..3).map(|c| case.albedo[c] * case.color[c] / PI).collect();
            if cos_view < MIN_COS_VIEW {
                for c in 0..3 {
                    let v = px[c] as f64;
                    assert!(v >= 0.0 && v <= scale[c] * (1.0 + 1e-3), "silhouette pixel ({x},{y}) out of bounds: {px:?}");
                }
                continue;
            }
            assert_eq!(px[3], 1.0, "pixel ({x},{y}) with N·V = {cos_view:.3} is not covered");
            let tan_view = (1.0 - cos_view * cos_view).sqrt() / cos_view;
            for c in 0..3 {
                let expected = scale[c] * nl;
                let tol = scale[c] * (gap * tan_view + FP32_SLACK);
                let err = (px[c] as f64 - expected).abs();
                worst = worst.max(err / tol);
                assert!(err <= tol, "pixel ({x},{y}) channel {c}: {} vs {expected} (err {err:.3e} > tol {tol:.3e})", px[c]);
            }
            checked += 1;
        }
    }
    eprintln!("{}: {checked} interior pixels checked, worst error {:.2} of its tolerance", case.name, worst);
    assert!(checked > (case.size * case.size) as usize / 5, "too few pixels checked: {checked}");
}

#[test]
fn lambert_sphere_head_on_light() {
    check(&Case { name: "head_on", size: 512, albedo: [1.0; 3], light_dir: [0.0, 0.0, -1.0], color: [1.0; 3] });
    // The centre pixel: N = L = V (up to half a pixel), so the value is 1/π.
    let f = read_exr(&scratch_path("head_on").join("sphere.exr"));
    let c = f.px(256, 256);
    for v in &c[..3] {
        let rel = ((*v as f64) - 1.0 / PI).abs() * PI;
        assert!(rel < 1e-4, "centre pixel {v} is not 1/π within 1e-4 (relative {rel:.2e})");
    }
}

#[test]
fn lambert_sphere_oblique_coloured_light() {
    check(&Case { name: "oblique", size: 384, albedo: [0.25, 0.5, 0.9], light_dir: [1.0, -1.0, -1.0], color: [2.0, 1.0, 0.5] });
}

fn scratch_path(name: &str) -> std::path::PathBuf {
    std::env::var_os("KAGAMI_TEST_TMP").map(std::path::PathBuf::from).unwrap_or_else(|| std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"))).join(name)
}

// ---------------------------------------------------------------------------------
// Every model against the f64 mirror on the same sphere.

use kagami::brdf::{self, ShadingModel, Surface};

/// Relative fp32 slack of a whole shading evaluation: the probe bound (src/probe.rs).
const SHADE_REL: f64 = 1e-4;
/// Absolute floor of the comparison, as in the probe.
const SHADE_ABS: f64 = 1e-6;
/// The mirror is evaluated at normals tilted by the worst tessellation error in four
/// directions; the largest change, times this margin for the curvature that a linear
/// estimate misses, bounds the pixel's error.
const PERTURBATION_MARGIN: f64 = 2.0;

struct Light {
    dir: glam::DVec3,
    color: glam::DVec3,
}

fn shade(model: ShadingModel, s: &Surface, lights: &[Light], ambient: glam::DVec3) -> glam::DVec3 {
    let mut c = brdf::shade_ambient(model, s, ambient);
    for l in lights {
        c += brdf::shade_light(model, s, -l.dir.normalize(), l.color);
    }
    c
}

fn tilt(n: glam::DVec3, axis: glam::DVec3, angle: f64) -> glam::DVec3 {
    (n * angle.cos() + axis * angle.sin()).normalize()
}

fn check_model(model: ShadingModel, albedo: [f64; 3], metallic: f64, smoothness: f64) {
    let size = 256u32;
    let lights = [
        Light { dir: glam::DVec3::new(0.3, -0.4, -1.0), color: glam::DVec3::new(1.0, 0.9, 0.8) },
        Light { dir: glam::DVec3::new(-1.0, 0.2, -0.3), color: glam::DVec3::new(0.3, 0.4, 0.9) },
    ];
    let ambient = glam::DVec3::splat(0.1);
    let name = format!("model-{}-{metallic}-{smoothness}", model.name());
    let dir = scratch(&name);
    let exr = dir.join("f.exr");
    let png = dir.join("f.png");
    let light_args: Vec<String> = lights
        .iter()
        .map(|l| format!("dir={},{},{},color={},{},{}", l.dir.x, l.dir.y, l.dir.z, l.color.x, l.color.y, l.color.z))
        .collect();
    let (size_s, albedo_s, m_s, s_s) = (format!("{size}x{size}"), format!("{},{},{}", albedo[0], albedo[1], albedo[2]), metallic.to_string(), smoothness.to_string());
    let mut args = vec![
        "render", "sphere", "--shading", model.name(), "--size", &size_s, "--albedo", &albedo_s, "--metallic", &m_s, "--smoothness", &s_s,
        "--ambient", "0.1", "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap(),
        // The mirror integrates the BRDF as it is; the multi-scatter compensation reads the
        // DFG table and is checked by tests/ibl.rs against the furnace.
        "--multiscatter", "off",
        // The mirror has no visibility: a convex sphere casts nothing on itself, but its
        // shadow map's lookups near a terminator reach the facets' depths (a few 1e-4 here,
        // under 1/255: tests/shadows.rs checks the frame), and GTAO reads a sphere's
        // screen-space horizons a little below 1 (tests/ao.rs checks it against closed forms).
        "--shadows", "off", "--ao", "off",
    ];
    for l in &light_args {
        args.extend(["--light", l.as_str()]);
    }
    run_ok(&args);
    let f = read_exr(&exr);
    let eye = glam::DVec3::new(0.0, 0.0, 3.0);
    let tan_half = (45f64.to_radians() / 2.0).tan();
    let gap = max_facet_gap();
    let (mut checked, mut worst) = (0, 0.0f64);
    for y in 0..size {
        for x in 0..size {
            let px = f.px(x, y);
            assert!(px.iter().all(|v| v.is_finite()), "{name}: pixel ({x},{y}) not finite");
            let ndc_x = (x as f64 + 0.5) / size as f64 * 2.0 - 1.0;
            let ndc_y = 1.0 - (y as f64 + 0.5) / size as f64 * 2.0;
            let d = glam::DVec3::new(ndc_x * tan_half, ndc_y * tan_half, -1.0).normalize();
            let b = eye.dot(d);
            let disc = b * b - (eye.length_squared() - 1.0);
            if disc < 0.0 {
                continue;
            }
            let p = eye + d * (-b - disc.sqrt());
            let n = p.normalize();
            let cos_view = n.dot(-d);
            if cos_view < MIN_COS_VIEW {
                continue;
            }
            assert_eq!(px[3], 1.0, "{name}: pixel ({x},{y}) not covered");
            let v = (eye - p).normalize();
            let s = Surface { N: n, V: v, albedo: glam::DVec3::from(albedo), metallic, smoothness };
            let want = shade(model, &s, &lights, ambient);
            let tan_view = (1.0 - cos_view * cos_view).sqrt() / cos_view;
            let eps = gap * tan_view + FP32_SLACK;
            let t1 = n.cross(glam::DVec3::Y).normalize_or(glam::DVec3::X);
            let t2 = n.cross(t1);
            let mut spread = glam::DVec3::ZERO;
            for axis in [t1, -t1, t2, -t2] {
                let sp = Surface { N: tilt(n, axis, eps), ..s };
                spread = spread.max((shade(model, &sp, &lights, ambient) - want).abs());
            }
            for c in 0..3 {
                let tol = PERTURBATION_MARGIN * spread[c] + SHADE_REL * want[c].abs() + SHADE_ABS;
                let err = (px[c] as f64 - want[c]).abs();
                worst = worst.max(err / tol);
                assert!(err <= tol, "{name}: pixel ({x},{y}) channel {c}: gpu {} vs mirror {} (err {err:.3e} > tol {tol:.3e})", px[c], want[c]);
            }
            checked += 1;
        }
    }
    eprintln!("{name}: {checked} pixels checked against the mirror, worst error {worst:.2} of its tolerance");
    assert!(checked > 10_000);
}

#[test]
fn every_model_matches_the_mirror_on_the_sphere() {
    for model in ShadingModel::ALL {
        check_model(model, [0.8, 0.6, 0.4], 0.0, 0.3);
        check_model(model, [0.95, 0.7, 0.3], 1.0, 0.8);
        check_model(model, [0.5, 0.5, 0.5], 0.5, 0.0);
    }
}
