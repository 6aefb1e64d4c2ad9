//! KHR_lights_punctual point and spot lights against closed forms: a `lambert` plane lit
//! by a point light at distance d has radiance I·cos θ/(π·d²)·albedo (times the range
//! falloff clamp(1 − (d/r)⁴, 0, 1) when the light has a range), and a spot light adds
//! saturate((cos α − cos outer)/(cos inner − cos outer))², α the angle off its axis.
//! Every path: the visibility buffer (`--path compute`) interpolates the position from
//! the triangle's vertices, the G-buffer path rebuilds it from the eye distance it stores.

mod common;
use common::gltf_builder::Gltf;
use common::*;
use glam::DVec3;
use serde_json::json;

/// The samples' π, which `lambert` divides by.
const BOOK_PI: f64 = 3.1415926;
/// fp32 through the interpolated (or, on the compute path, rebuilt) world position, the
/// squared distance, inversesqrt and the products: a few ulps each, amplified up to 4×
/// by the fourth power of the range falloff; 1e-5 relative is ten times that.
const PUNCTUAL_REL: f64 = 1e-5;
/// Near the range edge and the cone edges the value falls to 0 through a difference
/// (1 − (d/r)⁴, cos α − cos outer) whose rounding is absolute: 1e-6 of the peak.
const PUNCTUAL_ABS_OF_PEAK: f64 = 1e-6;

const SIZE: u32 = 48;
const EYE: DVec3 = DVec3::new(0.0, 0.0, 2.0);
const ALBEDO: f64 = 0.8;

/// The plane z = 0 from −2 to 2 (it fills the view from EYE at 90°), `lambert`.
fn plane(dir: &std::path::Path) -> std::path::PathBuf {
    let mut g = Gltf::default();
    let m = g.material(json!({"pbrMetallicRoughness": {"metallicFactor": 0.0}}));
    g.quad((-2.5, -2.5, 2.5, 2.5), 0.0, m, &[]);
    let path = dir.join("plane.gltf");
    g.write(&path);
    path
}

/// The plane point each pixel centre sees: the exact ray from EYE through it.
fn plane_point(x: u32, y: u32) -> DVec3 {
    let ndc_x = (x as f64 + 0.5) / SIZE as f64 * 2.0 - 1.0;
    let ndc_y = 1.0 - (y as f64 + 0.5) / SIZE as f64 * 2.0;
    // tan(45°) = 1: the ray (ndc_x, ndc_y, −1) meets z = 0 at t = EYE.z.
    EYE + DVec3::new(ndc_x, ndc_y, -1.0) * EYE.z
}

fn render(dir: &std::path::Path, name: &str, light: &str, path: &str) -> (Frame, String) {
    let gltf = plane(dir);
    let exr = dir.join(format!("{name}-{path}.exr"));
    let albedo = ALBEDO.to_string();
    let out = run_ok(&[
        "render", gltf.to_str().unwrap(), "--shading", "lambert", "--size", &format!("{SIZE}x{SIZE}"), "--camera", "eye=0,0,2,target=0,0,0,up=0,1,0", "--fov", "90", "--albedo",
        &albedo, "--ambient", "0", "--env", "none", "--light", light, "--path", path, "--exr", exr.to_str().unwrap(), "--out", dir.join("f.png").to_str().unwrap(), "--stats",
    ]);
    (read_exr(&exr), String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Compares every pixel with `want(p)` (radiance at plane point p); returns how many
/// pixels were lit and unlit.
fn check(name: &str, f: &Frame, want: impl Fn(DVec3) -> f64) -> (usize, usize) {
    let peak = (0..SIZE * SIZE).map(|i| want(plane_point(i % SIZE, i / SIZE))).fold(0.0, f64::max);
    let (mut lit, mut dark) = (0, 0);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let w = want(plane_point(x, y));
            let px = f.px(x, y);
            assert_eq!(px[3], 1.0, "{name}: ({x},{y}) uncovered");
            for c in 0..3 {
                let err = (px[c] as f64 - w).abs();
                let tol = PUNCTUAL_REL * w + PUNCTUAL_ABS_OF_PEAK * peak;
                assert!(err <= tol, "{name}: pixel ({x},{y}) channel {c}: {} vs closed form {w} (err {err:.3e}, tol {tol:.3e})", px[c]);
            }
            if w > 1e-3 * peak {
                lit += 1;
            } else if w == 0.0 {
                dark += 1;
            }
        }
    }
    (lit, dark)
}

/// Lambert under a light of intensity `i` at `pos`: i · cos θ / (π d²) · albedo.
fn lambert_point(p: DVec3, pos: DVec3, i: f64) -> f64 {
    let to = pos - p;
    let d2 = to.length_squared();
    let cos = (to.z / d2.sqrt()).max(0.0);
    ALBEDO * i * cos / (BOOK_PI * d2)
}

#[test]
fn a_point_light_over_a_lambert_plane_follows_the_inverse_square_law() {
    let dir = scratch("punctual-point");
    let pos = DVec3::new(0.3, -0.2, 0.5);
    for path in ["forward", "compute", "gbuffer"] {
        let (f, stats) = render(&dir, "point", "point=0.3,-0.2,0.5,color=2", path);
        assert!(stats.contains("(point/spot)") || stats.contains("(eye distance)"), "{path}: the pipelines should handle point lights:\n{stats}");
        let (lit, _) = check(&format!("point {path}"), &f, |p| lambert_point(p, pos, 2.0));
        assert_eq!(lit, (SIZE * SIZE) as usize);
    }
}

#[test]
fn a_point_lights_range_falls_off_to_zero() {
    let dir = scratch("punctual-range");
    let (pos, range) = (DVec3::new(0.3, -0.2, 0.5), 1.2);
    for path in ["forward", "compute", "gbuffer"] {
        let (f, _) = render(&dir, "range", "point=0.3,-0.2,0.5,color=2,range=1.2", path);
        let (lit, dark) = check(&format!("range {path}"), &f, |p| {
            let d = (pos - p).length();
            lambert_point(p, pos, 2.0) * (1.0 - (d / range).powi(4)).clamp(0.0, 1.0)
        });
        // The range circle (radius sqrt(1.2² − 0.5²) = 1.09 on the plane) splits the frame.
        assert!(lit > 300 && dark > 300, "{path}: {lit} lit, {dark} beyond the range");
    }
}

#[test]
fn a_spot_lights_cone_is_full_inside_zero_outside_and_smooth_between() {
    let dir = scratch("punctual-spot");
    let pos = DVec3::new(0.0, 0.0, 1.0);
    let axis = DVec3::new(0.2, 0.0, -1.0).normalize();
    let (ci, co) = (30f64.to_radians().cos(), 50f64.to_radians().cos());
    let want = |p: DVec3| {
        let cd = axis.dot((p - pos).normalize());
        let a = ((cd - co) / (ci - co)).clamp(0.0, 1.0);
        lambert_point(p, pos, 3.0) * a * a
    };
    for path in ["forward", "compute", "gbuffer"] {
        let (f, _) = render(&dir, "spot", "spot=0,0,1,dir=0.2,0,-1,color=3,inner=30,outer=50", path);
        let (lit, dark) = check(&format!("spot {path}"), &f, want);
        // Inside the inner cone (the full inverse square) and outside the outer one.
        let full = (0..SIZE * SIZE).filter(|i| { let p = plane_point(i % SIZE, i / SIZE); axis.dot((p - pos).normalize()) >= ci }).count();
        let edge = (0..SIZE * SIZE).filter(|i| { let c = axis.dot((plane_point(i % SIZE, i / SIZE) - pos).normalize()); c > co && c < ci }).count();
        assert!(full > 100 && edge > 100 && dark > 300, "{path}: {full} inside the inner cone, {edge} between, {dark} outside ({lit} lit)");
    }
}

#[test]
fn directional_scenes_build_no_punctual_code() {
    let dir = scratch("punctual-none");
    let out = run_ok(&["render", "spheres", "--size", "32x32", "--out", dir.join("f.png").to_str().unwrap(), "--stats"]);
    let stats = String::from_utf8_lossy(&out.stdout);
    assert!(stats.contains("2 lights") && !stats.contains("(point/spot)"), "{stats}");
    let out = run_ok(&["render", "spheres", "--size", "32x32", "--path", "compute", "--out", dir.join("f.png").to_str().unwrap(), "--stats"]);
    let stats = String::from_utf8_lossy(&out.stdout);
    assert!(stats.contains("2 lights (visibility-buffer shading") && !stats.contains("(point/spot)"), "{stats}");
    let out = run_ok(&["render", "spheres", "--size", "32x32", "--path", "gbuffer", "--out", dir.join("f.png").to_str().unwrap(), "--stats"]);
    assert!(!String::from_utf8_lossy(&out.stdout).contains("(eye distance)"));
}

#[test]
fn bad_light_arguments_are_refused() {
    for (arg, msg) in [
        ("spot=0,0,1,color=1", "needs dir="),
        ("point=0,0,1,range=-1", "positive"),
        ("spot=0,0,1,dir=0,0,-1,inner=40,outer=30", "inner < outer"),
        ("point=0,0,1,spot=0,0,1,dir=0,0,-1", "not both"),
        ("dir=0,0,-1,range=3", "belong to point"),
    ] {
        let out = run(&["render", "sphere", "--size", "8x8", "--light", arg]);
        assert_eq!(out.status.code(), Some(2), "{arg}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(msg), "{arg}: {}", String::from_utf8_lossy(&out.stderr));
    }
}
