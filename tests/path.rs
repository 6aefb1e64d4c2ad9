//! The path tracer (`--integrator path`) against closed forms and against the raster where
//! the raster is exact, under validation: white furnaces, an emitting enclosure, a
//! sphere's shadow on a floor, convergence at N^-1/2 with the noise estimate's
//! prediction, environment importance sampling's variance, determinism, bad input.

mod common;
use common::gltf_builder::Gltf;
use common::*;
use serde_json::json;
use std::path::Path;

/// A path-traced frame: its EXR, noise EXR and sidecar.
struct Traced {
    frame: Frame,
    noise: Frame,
    side: serde_json::Value,
}

fn trace(dir: &Path, tag: &str, args: &[&str]) -> Traced {
    let exr = dir.join(format!("{tag}.exr"));
    let noise = dir.join(format!("{tag}.noise.exr"));
    let png = dir.join(format!("{tag}.png"));
    let mut full = vec!["render"];
    full.extend_from_slice(args);
    full.extend([
        "--integrator",
        "path",
        "--exr",
        exr.to_str().unwrap(),
        "--noise-exr",
        noise.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    run_ok(&full);
    let side: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(png.with_extension("path.json")).expect("sidecar written"),
    )
    .expect("sidecar is JSON");
    Traced {
        frame: read_exr(&exr),
        noise: read_exr(&noise),
        side,
    }
}

/// Mean of channel 0 over the pixels `keep` selects, with the mean of their noise (the
/// standard error of each pixel) and their count.
fn mean_over(t: &Traced, keep: impl Fn(u32, u32) -> bool) -> (f64, f64, usize) {
    let (mut sum, mut noise, mut n) = (0.0, 0.0, 0usize);
    for y in 0..t.frame.height {
        for x in 0..t.frame.width {
            if keep(x, y) {
                sum += t.frame.px(x, y)[0] as f64;
                noise += t.noise.px(x, y)[0] as f64;
                n += 1;
            }
        }
    }
    (sum / n as f64, noise / n as f64, n)
}

/// Pixels of the `sphere` scene away from its silhouette (N·V above 0.2).
fn sphere_interior(f: &Frame) -> std::collections::HashSet<(u32, u32)> {
    sphere_pixels(f)
        .into_iter()
        .filter(|p| p.2 > 0.2)
        .map(|p| (p.0, p.1))
        .collect()
}

fn furnace(dir: &Path, tag: &str, extra: &[&str]) -> (f64, f64, usize) {
    let mut args = vec![
        "sphere",
        "--size",
        "48x48",
        "--env",
        "uniform=1",
        "--light",
        "dir=0,-1,0,color=0",
        "--background",
        "transparent",
        "--spp",
        "64",
    ];
    args.extend_from_slice(extra);
    let t = trace(dir, tag, &args);
    let inside = sphere_interior(&t.frame);
    mean_over(&t, |x, y| inside.contains(&(x, y)))
}

#[test]
fn white_lambert_furnace_reads_one_at_one_and_twelve_bounces() {
    let dir = scratch("path-furnace-lambert");
    for bounces in ["1", "12"] {
        let (mean, noise, n) = furnace(
            &dir,
            &format!("b{bounces}"),
            &[
                "--shading",
                "lambert",
                "--albedo",
                "1",
                "--max-bounces",
                bounces,
            ],
        );
        eprintln!("lambert, {bounces} bounces: mean {mean:.5} over {n} pixels (per-pixel noise {noise:.4})");
        assert!(n > 900, "{n} pixels");
        assert!(
            (mean - 1.0).abs() < 0.01,
            "white Lambert in a uniform white environment reads {mean}, not 1 within 1%"
        );
    }
}

#[test]
fn white_metal_furnace_reads_one_with_multiscatter_and_the_mirrors_loss_without() {
    let dir = scratch("path-furnace-metal");
    for s in ["1", "0.75", "0.5", "0.25", "0"] {
        let (mean, _, _) = furnace(
            &dir,
            &format!("ms{s}"),
            &[
                "--shading",
                "standard",
                "--albedo",
                "1",
                "--metallic",
                "1",
                "--smoothness",
                s,
            ],
        );
        eprintln!("white metal, smoothness {s}, multiscatter on: {mean:.5}");
        assert!(
            (mean - 1.0).abs() < 0.01,
            "white metal at smoothness {s} reads {mean}, not 1 within 1%"
        );
    }
    // Off: the spec's single-scatter GGX, whose albedo E(N.V) the f64 mirror integrates.
    for (s, smooth) in [("0.5", 0.5), ("0", 0.0)] {
        let t = trace(
            &dir,
            &format!("ss{s}"),
            &[
                "sphere",
                "--size",
                "48x48",
                "--env",
                "uniform=1",
                "--light",
                "dir=0,-1,0,color=0",
                "--background",
                "transparent",
                "--spp",
                "64",
                "--shading",
                "standard",
                "--albedo",
                "1",
                "--metallic",
                "1",
                "--smoothness",
                s,
                "--multiscatter",
                "off",
            ],
        );
        let m = kagami::furnace::FurnaceMaterial {
            albedo: 1.0,
            metallic: 1.0,
            smoothness: smooth,
        };
        let (mut got, mut want, mut n) = (0.0, 0.0, 0);
        for (x, y, cos_view, _) in sphere_pixels(&t.frame)
            .into_iter()
            .filter(|p| p.2 > 0.2 && p.0 % 3 == 0)
        {
            got += t.frame.px(x, y)[0] as f64;
            want +=
                kagami::furnace::cpu_reference(kagami::brdf::ShadingModel::Standard, m, cos_view);
            n += 1;
        }
        let (got, want) = (got / n as f64, want / n as f64);
        eprintln!("white metal, smoothness {s}, multiscatter off: {got:.5} against the mirror's E {want:.5} ({n} pixels)");
        assert!(
            (got - want).abs() < 0.01 * want,
            "single-scatter white metal at smoothness {s}: {got} against the mirror's {want}"
        );
        if smooth == 0.0 {
            assert!(
                got < 0.95,
                "a rough single-scatter metal must lose energy; it reads {got}"
            );
        }
    }
}

/// The camera inside a closed, double-sided Lambert sphere of albedo `a` that emits Le
/// everywhere: every path sees Le, then a Le, a^2 Le, ...: L = Le / (1 - a).
#[test]
fn an_emitting_enclosure_reads_le_over_one_minus_albedo() {
    let dir = scratch("path-enclosure");
    // With emitter sampling (every triangle emits: light sampling and BSDF hits weighed by
    // MIS) and without (BSDF sampling alone): the same closed form.
    for (a, es, size) in [(0.5f32, "on", "24x24"), (0.5, "off", "24x24"), (0.9, "on", "16x16")] {
        let mut g = Gltf::default();
        let m = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [a, a, a, 1.0], "metallicFactor": 0.0}, "emissiveFactor": [1.0, 1.0, 1.0], "doubleSided": true}));
        g.sphere([0.0, 0.0, 0.0], 2.0, 48, 24, m);
        let file = dir.join(format!("enclosure{a}.gltf"));
        g.write(&file);
        let t = trace(
            &dir,
            &format!("a{a}{es}"),
            &[
                file.to_str().unwrap(),
                "--shading",
                "lambert",
                "--size",
                size,
                "--emitter-sampling",
                es,
                "--camera",
                "eye=0.3,0.2,0.1,target=1,0.5,-2",
                "--env",
                "none",
                "--light",
                "dir=0,-1,0,color=0",
                "--ambient",
                "0",
                "--spp",
                "64",
                "--max-bounces",
                "1000",
            ],
        );
        let (mean, noise, n) = mean_over(&t, |_, _| true);
        let want = 1.0 / (1.0 - a as f64);
        // The frame's standard error: the pixels' errors are independent.
        let se = noise / (n as f64).sqrt();
        eprintln!(
            "enclosure a {a}: mean {mean:.4} against {want:.4} (frame standard error {se:.4})"
        );
        assert!(
            (mean - want).abs() < 4.0 * se + 1e-3 * want,
            "enclosure of albedo {a}: {mean} against Le/(1-a) = {want}"
        );
        let cov = t.frame.px(0, 0)[3];
        assert_eq!(cov, 1.0, "every camera ray meets the enclosure");
    }
}

/// A sphere of radius 0.5 at height 2 over a floor, one directional light at 45°, seen
/// from above: with --max-bounces 1 the floor is dark exactly inside the ellipse of
/// semi-axes 0.707 (along the light) and 0.5 centred 2 units along it, lit outside.
#[test]
fn a_sphere_casts_the_elliptic_shadow_of_a_directional_light() {
    let dir = scratch("path-shadow");
    let mut g = Gltf::default();
    let m = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}}));
    g.sphere([0.0, 2.0, 0.0], 0.5, 64, 32, m);
    // The floor: a quad in z = 0 facing +Z, turned to y = 0 facing +Y.
    g.quad((-4.0, -4.0, 6.0, 4.0), 0.0, m, &[]);
    let floor = g.nodes.len() - 1;
    let s = std::f32::consts::FRAC_1_SQRT_2;
    g.nodes[floor]["rotation"] = json!([-s, 0.0, 0.0, s]);
    let file = dir.join("shadow.gltf");
    g.write(&file);
    let (w, h) = (64u32, 64u32);
    let eye = glam::DVec3::new(1.5, 6.0, 0.001);
    let target = glam::DVec3::new(1.5, 0.0, 0.0);
    let fov = 60.0f64;
    let t = trace(
        &dir,
        "shadow",
        &[
            file.to_str().unwrap(),
            "--shading",
            "standard",
            "--size",
            "64x64",
            "--camera",
            "eye=1.5,6,0.001,target=1.5,0,0",
            "--fov",
            "60",
            "--env",
            "none",
            "--ambient",
            "0",
            "--light",
            "dir=1,-1,0,color=3",
            "--spp",
            "8",
            "--max-bounces",
            "1",
        ],
    );
    // Each pixel centre's ray, as the renderer builds it (right-handed, +Y up, row 0 at the top).
    let fwd = (target - eye).normalize();
    let right = fwd.cross(glam::DVec3::Y).normalize();
    let up = right.cross(fwd);
    let tan = (fov.to_radians() / 2.0).tan();
    let (mut dark, mut lit, mut lit_sum) = (0, 0, 0.0f64);
    for y in 0..h {
        for x in 0..w {
            let nx = ((x as f64 + 0.5) / w as f64 * 2.0 - 1.0) * tan;
            let ny = (1.0 - (y as f64 + 0.5) / h as f64 * 2.0) * tan;
            let d = (fwd + right * nx + up * ny).normalize();
            // Pixels that see the sphere (or near its outline) are not the floor's.
            let oc = eye - glam::DVec3::new(0.0, 2.0, 0.0);
            let b = oc.dot(d);
            if b * b - (oc.length_squared() - 0.6 * 0.6) > 0.0 {
                continue;
            }
            let tf = -eye.y / d.y;
            let p = eye + d * tf;
            // The ellipse: (x - 2)^2 / 0.7071^2 + z^2 / 0.5^2; the pixel's footprint
            // (about 0.1 units here) kept out of either class.
            let e = ((p.x - 2.0) / 0.70711).powi(2) + (p.z / 0.5).powi(2);
            let v = t.frame.px(x, y);
            if e < 0.7 {
                assert!(
                    v[0] < 1e-6,
                    "pixel {x},{y} (floor {:.2},{:.2}) is inside the shadow but reads {}",
                    p.x,
                    p.z,
                    v[0]
                );
                dark += 1;
            } else if e > 1.4 && p.x.abs() < 3.8 && p.z.abs() < 3.8 {
                assert!(
                    v[0] > 0.05,
                    "pixel {x},{y} (floor {:.2},{:.2}) is lit but reads {}",
                    p.x,
                    p.z,
                    v[0]
                );
                lit += 1;
                lit_sum += v[0] as f64;
            }
        }
    }
    eprintln!(
        "shadow: {dark} dark pixels inside the ellipse, {lit} lit outside (mean {:.4})",
        lit_sum / lit as f64
    );
    assert!(
        dark > 40 && lit > 1000,
        "{dark} shadow and {lit} lit pixels classified"
    );
}

/// The RMSE against a 16× render falls as N^-1/2, and the noise estimate predicts it.
#[test]
fn the_error_falls_as_the_inverse_square_root_and_the_noise_estimate_predicts_it() {
    let dir = scratch("path-convergence");
    let base = [
        "sphere",
        "--size",
        "32x32",
        "--env",
        "studio",
        "--light",
        "dir=0,-1,0,color=0",
        "--shading",
        "standard",
        "--metallic",
        "0.3",
        "--smoothness",
        "0.6",
        "--max-bounces",
        "4",
    ];
    let with = |spp: &str, seed: &str| -> Vec<String> {
        base.iter()
            .map(|s| s.to_string())
            .chain(["--spp".into(), spp.into(), "--seed".into(), seed.into()])
            .collect()
    };
    let reference = {
        let a = with("512", "99");
        trace(
            &dir,
            "ref",
            &a.iter().map(String::as_str).collect::<Vec<_>>(),
        )
    };
    let mut points = Vec::new();
    for spp in [2u32, 8, 32] {
        let a = with(&spp.to_string(), "1");
        let t = trace(
            &dir,
            &format!("n{spp}"),
            &a.iter().map(String::as_str).collect::<Vec<_>>(),
        );
        let mut sq = 0.0;
        for (p, r) in t.frame.rgba.chunks(4).zip(reference.frame.rgba.chunks(4)) {
            for c in 0..3 {
                sq += (p[c] as f64 - r[c] as f64).powi(2);
            }
        }
        let rmse = (sq / (t.frame.rgba.len() / 4 * 3) as f64).sqrt();
        let predicted = t.side["noise_rmse"].as_f64().expect("noise_rmse");
        // The reference's own noise (1/16 of the variance of the 32-sample frame at most).
        let ref_noise = reference.side["noise_rmse"].as_f64().expect("noise_rmse");
        let expected = (predicted * predicted + ref_noise * ref_noise).sqrt();
        eprintln!("spp {spp}: RMSE {rmse:.5} against the 512-spp frame; noise estimate {predicted:.5} (with the reference's {ref_noise:.5}: {expected:.5})");
        assert!(
            (rmse / expected - 1.0).abs() < 0.2,
            "spp {spp}: measured RMSE {rmse} against the estimate {expected}"
        );
        points.push(((spp as f64).ln(), rmse.ln()));
    }
    let n = points.len() as f64;
    let (mx, my) = (
        points.iter().map(|p| p.0).sum::<f64>() / n,
        points.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let slope = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / points.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    eprintln!("log-log slope {slope:.3}");
    assert!(
        (slope + 0.5).abs() < 0.1,
        "the RMSE falls with slope {slope}, not -0.5 ± 0.1"
    );
}

/// On the shared sky, at equal samples, sampling the environment's luminance lowers the
/// error at least tenfold (in mean squared error against a converged frame) against
/// BSDF sampling alone. The error, not the frames' own noise estimates: BSDF sampling
/// meets the sun (15 texels) so rarely that 32 samples mostly miss it, and its sample
/// variance then understates its true variance.
#[test]
fn environment_importance_sampling_lowers_the_variance_tenfold() {
    let Some(sky) = sample_sky() else { return };
    let dir = scratch("path-env-sampling");
    let sky = sky.to_str().unwrap().to_string();
    let args = |on: &str, spp: &str, seed: &str| -> Vec<String> {
        [
            "sphere",
            "--size",
            "32x32",
            "--env",
            &sky,
            "--light",
            "dir=0,-1,0,color=0",
            "--shading",
            "standard",
            "--metallic",
            "0",
            "--smoothness",
            "0.2",
            "--max-bounces",
            "1",
            "--env-sampling",
            on,
            "--spp",
            spp,
            "--seed",
            seed,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let go = |tag: &str, a: Vec<String>| {
        trace(&dir, tag, &a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let reference = go("ref", args("on", "1024", "9"));
    let on = go("on", args("on", "32", "1"));
    let off = go("off", args("off", "32", "1"));
    let inside = sphere_interior(&on.frame);
    let mse = |t: &Traced| {
        inside
            .iter()
            .map(|&(x, y)| {
                (0..3)
                    .map(|c| {
                        (t.frame.px(x, y)[c] as f64 - reference.frame.px(x, y)[c] as f64).powi(2)
                    })
                    .sum::<f64>()
            })
            .sum::<f64>()
    };
    let (e_on, e_off) = (mse(&on), mse(&off));
    let ratio = e_off / e_on;
    eprintln!("squared error against 1024 spp: {e_off:.4e} with BSDF sampling alone, {e_on:.4e} with environment sampling: ratio {ratio:.1}");
    assert!(
        ratio >= 10.0,
        "environment sampling lowers the error {ratio}x, not 10x"
    );
}

/// One directional light, no environment, one convex object: nothing is shadowed and
/// nothing bounces back, so the path tracer at one bounce is the raster's frame (both
/// single-scatter) within its noise. The path tracer's pixel is a one-pixel box filter,
/// the raster's a point at the centre: the raster is drawn at 8x the size and averaged
/// 8x8 (the box, to 1/64 of the centre sample's bias), then compared.
#[test]
fn with_one_light_on_a_convex_object_path_equals_raster() {
    const SS: u32 = 8;
    let dir = scratch("path-vs-raster");
    let common_args = [
        "sphere",
        "--env",
        "none",
        "--ambient",
        "0",
        "--light",
        "dir=-0.3,-0.5,-1,color=2",
        "--shading",
        "standard",
        "--metallic",
        "0.4",
        "--smoothness",
        "0.3",
        "--multiscatter",
        "off",
    ];
    let t = trace(
        &dir,
        "path",
        &[
            &common_args[..],
            &["--size", "48x48", "--spp", "64", "--max-bounces", "1"],
        ]
        .concat(),
    );
    let exr = dir.join("raster.exr");
    let png = dir.join("raster.png");
    let big = format!("{0}x{0}", 48 * SS);
    let mut a = vec!["render"];
    a.extend_from_slice(&common_args);
    a.extend([
        "--size",
        &big,
        "--target",
        "f32",
        "--exr",
        exr.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    run_ok(&a);
    let raster = read_exr(&exr);
    let boxed = |x: u32, y: u32, c: usize| -> f64 {
        (0..SS * SS)
            .map(|k| raster.px(x * SS + k % SS, y * SS + k / SS)[c] as f64)
            .sum::<f64>()
            / (SS * SS) as f64
    };
    let (mut sum, mut sq, mut noise_sq, mut n) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    for y in 0..t.frame.height {
        for x in 0..t.frame.width {
            if t.frame.px(x, y)[3] < 1.0 || boxed(x, y, 3) < 1.0 {
                continue;
            }
            for c in 0..3 {
                let d = t.frame.px(x, y)[c] as f64 - boxed(x, y, c);
                sum += d;
                sq += d * d;
                noise_sq += (t.noise.px(x, y)[c] as f64).powi(2);
                n += 1;
            }
        }
    }
    let mean = sum / n as f64;
    let se = (noise_sq / n as f64 / n as f64).sqrt();
    let (rms, rms_noise) = ((sq / n as f64).sqrt(), (noise_sq / n as f64).sqrt());
    eprintln!("path - raster over {n} values: mean {mean:.2e} (standard error {se:.2e}), RMS {rms:.3e} against the noise estimate's {rms_noise:.3e}");
    assert!(n > 3000, "{n} values compared");
    assert!(
        mean.abs() < 4.0 * se,
        "the path tracer is {mean} off the raster on average, {} standard errors",
        mean / se
    );
    assert!(
        (rms / rms_noise - 1.0).abs() < 0.2,
        "the frames differ by RMS {rms}, the noise estimate says {rms_noise}"
    );
}

#[test]
fn the_same_seed_gives_the_same_bits_and_another_seed_another_frame() {
    let dir = scratch("path-determinism");
    let args = ["sphere", "--size", "24x24", "--env", "studio", "--spp", "4"];
    let bits = |tag: &str, seed: &str| -> Vec<u8> {
        let exr = dir.join(format!("{tag}.exr"));
        let png = dir.join(format!("{tag}.png"));
        let mut a = vec!["render"];
        a.extend_from_slice(&args);
        a.extend([
            "--integrator",
            "path",
            "--seed",
            seed,
            "--exr",
            exr.to_str().unwrap(),
            "--out",
            png.to_str().unwrap(),
        ]);
        run_ok(&a);
        std::fs::read(&exr).expect("exr")
    };
    let (a, b, c) = (bits("a", "7"), bits("b", "7"), bits("c", "8"));
    assert!(a == b, "the same seed gave different EXR bytes");
    assert!(a != c, "another seed gave the same frame");
}

fn expect_failure(args: &[&str], needle: &str) {
    let out = run(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "kagami {args:?} should fail with a bad-input error: {stderr}"
    );
    assert!(
        stderr.contains(needle),
        "kagami {args:?}: the error does not say '{needle}':\n{stderr}"
    );
    assert!(
        !stderr.contains("panicked"),
        "kagami {args:?} panicked:\n{stderr}"
    );
}

#[test]
fn bad_path_tracer_input_gets_a_clear_error() {
    let dir = scratch("path-bad-input");
    let out = dir.join("x.png");
    let o = out.to_str().unwrap();
    expect_failure(
        &["render", "--integrator", "path", "--spp", "0", "--out", o],
        "at least one sample",
    );
    expect_failure(
        &[
            "render",
            "--integrator",
            "path",
            "--max-bounces",
            "-2",
            "--out",
            o,
        ],
        "1 to 1024 bounces",
    );
    expect_failure(
        &["render", "--integrator", "path", "--msaa", "4", "--out", o],
        "one-pixel box",
    );
    expect_failure(
        &[
            "render",
            "--integrator",
            "path",
            "--path",
            "compute",
            "--out",
            o,
        ],
        "drop --path",
    );
    expect_failure(
        &["render", "--spp", "16", "--out", o],
        "give --integrator path",
    );
    expect_failure(
        &[
            "render",
            "--integrator",
            "path",
            "--clamp",
            "-1",
            "--out",
            o,
        ],
        "positive finite",
    );
    // A scene whose only triangle is degenerate: nothing to trace, said so.
    let mut g = Gltf::default();
    let m = g.material(json!({}));
    g.mesh(
        &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0],
        &[0.0, 0.0, 1.0].repeat(3),
        &[0.0; 6],
        &[0, 1, 2],
        m,
    );
    let file = dir.join("degenerate.gltf");
    g.write(&file);
    let r = run(&[
        "render",
        file.to_str().unwrap(),
        "--integrator",
        "path",
        "--spp",
        "1",
        "--out",
        o,
        "--validation",
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_ne!(
        r.status.code(),
        Some(0),
        "a scene of one degenerate triangle rendered:\n{stderr}"
    );
    assert!(
        stderr.contains("degenerate") || stderr.contains("nothing to draw"),
        "the error does not name the degenerate triangle:\n{stderr}"
    );
}

/// A degenerate triangle beside real ones is skipped with a warning, and the frame renders.
#[test]
fn a_degenerate_triangle_beside_real_ones_is_warned_and_skipped() {
    let dir = scratch("path-degenerate");
    let mut g = Gltf::default();
    let m = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0]}}));
    g.quad((-1.0, -1.0, 1.0, 1.0), 0.0, m, &[]);
    g.mesh(
        &[0.0, 0.0, 0.5, 1.0, 1.0, 0.5, 2.0, 2.0, 0.5],
        &[0.0, 0.0, 1.0].repeat(3),
        &[0.0; 6],
        &[0, 1, 2],
        m,
    );
    let file = dir.join("mixed.gltf");
    g.write(&file);
    let png = dir.join("m.png");
    let out = run_ok(&[
        "render",
        file.to_str().unwrap(),
        "--integrator",
        "path",
        "--spp",
        "2",
        "--size",
        "16x16",
        "--out",
        png.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("1 of 3 triangles skipped (1 degenerate"),
        "no warning of the skipped triangle:\n{stderr}"
    );
    assert!(png.exists());
}

/// A camera looking at -Z through `layers` (z, facing -Z?, material) in front of a
/// uniform emitter of radiance 1 at z = -1, at `spp`: per channel, the centre pixels' mean
/// and its standard error (from the noise estimate; the pixels are independent).
fn through_layers(dir: &Path, tag: &str, materials: &[serde_json::Value], layers: &[(f32, bool, usize)], spp: &str) -> [(f64, f64); 3] {
    let mut g = Gltf::default();
    let ids: Vec<usize> = materials.iter().map(|m| g.material(m.clone())).collect();
    let emitter = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}, "emissiveFactor": [1.0, 1.0, 1.0]}));
    g.quad((-20.0, -20.0, 20.0, 20.0), -1.0, emitter, &[]);
    for &(z, back, m) in layers {
        g.quad_facing((-20.0, -20.0, 20.0, 20.0), z, ids[m], &[], back);
    }
    g.extensions_used = vec!["KHR_materials_transmission".into(), "KHR_materials_volume".into()];
    let file = dir.join(format!("{tag}.gltf"));
    g.write(&file);
    let t = trace(dir, tag, &[file.to_str().unwrap(), "--size", "16x16", "--camera", "eye=0,0,3,target=0,0,0", "--fov", "20", "--env", "none", "--ambient", "0", "--light", "dir=0,-1,0,color=0", "--spp", spp, "--max-bounces", "8", "--multiscatter", "off"]);
    [0, 1, 2].map(|ch| {
        let (mut sum, mut sq, mut n) = (0.0, 0.0, 0);
        for y in 4..12 {
            for x in 4..12 {
                sum += t.frame.px(x, y)[ch] as f64;
                sq += (t.noise.px(x, y)[ch] as f64).powi(2);
                n += 1;
            }
        }
        (sum / n as f64, sq.sqrt() / n as f64)
    })
}

/// KHR_materials_transmission, thin-walled: a smooth transmissive sheet of factor t lets
/// through t (1 − F) of what is behind it (F = 0.04 at normal incidence, IOR 1.5).
#[test]
fn a_thin_transmissive_sheet_lets_through_t_times_one_minus_f() {
    let dir = scratch("path-thin-transmission");
    for t in [0.6f64, 1.0] {
        let sheet = json!({"pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.0}, "extensions": {"KHR_materials_transmission": {"transmissionFactor": t}}});
        let (got, se) = through_layers(&dir, &format!("t{t}"), &[sheet], &[(0.0, false, 0)], "1024")[0];
        let want = t * (1.0 - 0.04);
        eprintln!("thin sheet, transmission {t}: {got:.4} ± {se:.4} against t(1 - F) = {want:.4}");
        assert!(se < 0.005 * want, "the estimate is too noisy to judge: standard error {se}");
        assert!((got - want).abs() < 4.0 * se + 1e-3 * want, "a thin sheet of transmission {t} lets through {got}, not t(1 - F) = {want}");
    }
}

/// KHR_materials_volume: a slab of thickness d between two smooth interfaces, attenuation
/// distance a and colour c, lets through (1 − F)² c^(d/a) (Beer–Lambert inside, Fresnel at
/// both faces; the light reflected inside and out again adds F² of that, below 0.2%).
#[test]
fn a_slab_attenuates_as_the_colour_to_the_thickness_over_the_distance() {
    let dir = scratch("path-volume");
    let (d, a, c) = (0.5f64, 1.0f64, [0.5f64, 0.8, 0.25]);
    let slab = json!({"pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.0},
        "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0}, "KHR_materials_volume": {"thicknessFactor": d, "attenuationDistance": a, "attenuationColor": c}}});
    // Two faces of one closed slab: the front at z = 0 facing +Z, the back at z = -d facing -Z.
    let channels = through_layers(&dir, "slab", &[slab], &[(0.0, false, 0), (-d as f32, true, 0)], "256");
    for (ch, (cc, (got, se))) in c.iter().zip(channels).enumerate() {
        let want = (1.0 - 0.04f64).powi(2) * cc.powf(d / a);
        eprintln!("slab channel {ch}: {got:.4} ± {se:.4} against (1 - F)^2 c^(d/a) = {want:.4}");
        assert!(se < 0.005 * want, "the estimate is too noisy to judge: standard error {se}");
        // 2e-3: the light reflected inside and out again, (1 - F)^2 F^2 c^(3d/a), at most 0.16%.
        assert!((got - want).abs() < 4.0 * se + 2e-3 * want, "slab channel {ch}: {got} against {want}");
    }
}

/// A small emissive quad over a floor: sampling the emitter as a light lowers the floor's
/// squared error against a converged frame at least tenfold at equal samples, and both
/// estimates agree with that frame (unbiased either way).
#[test]
fn emitter_sampling_lowers_the_error_tenfold() {
    let dir = scratch("path-emitter-sampling");
    let mut g = Gltf::default();
    let floor = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}}));
    let lamp = g.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0}, "emissiveFactor": [1.0, 1.0, 1.0], "doubleSided": true}));
    g.quad((-3.0, -3.0, 3.0, 3.0), 0.0, floor, &[]);
    // The lamp: 0.4 x 0.4 at height 1.5 over the floor (the floor is z = 0 facing +Z).
    g.quad((-0.2, -0.2, 0.2, 0.2), 1.5, lamp, &[]);
    let file = dir.join("lamp.gltf");
    g.write(&file);
    let f = file.to_str().unwrap().to_string();
    let args = |es: &str, spp: &str, seed: &str| -> Vec<String> {
        [f.as_str(), "--size", "24x24", "--camera", "eye=0,-2.5,2.5,target=0,0,0", "--env", "none", "--ambient", "0", "--light", "dir=0,-1,0,color=0", "--max-bounces", "2", "--emitter-sampling", es, "--spp", spp, "--seed", seed]
            .iter()
            .map(|s| s.to_string())
            .collect()
    };
    let go = |tag: &str, a: Vec<String>| trace(&dir, tag, &a.iter().map(String::as_str).collect::<Vec<_>>());
    let reference = go("ref", args("on", "512", "3"));
    let on = go("on", args("on", "16", "1"));
    let off = go("off", args("off", "16", "1"));
    // Over the floor: the pixels that see the lamp itself (radiance 1, their noise the
    // pixel filter's at its edge) are alike in both and not what light sampling is for.
    let sq = |t: &Traced| t.frame.rgba.chunks(4).zip(reference.frame.rgba.chunks(4)).filter(|(_, r)| r[0] < 0.5).map(|(p, r)| (p[0] as f64 - r[0] as f64).powi(2)).sum::<f64>();
    let (e_on, e_off) = (sq(&on), sq(&off));
    let mean = |t: &Traced| t.frame.rgba.chunks(4).map(|p| p[0] as f64).sum::<f64>() / (t.frame.rgba.len() / 4) as f64;
    eprintln!("squared error against 512 spp: {e_off:.4e} by BSDF sampling alone, {e_on:.4e} with emitter sampling (ratio {:.1}); means {:.5} / {:.5} / reference {:.5}", e_off / e_on, mean(&off), mean(&on), mean(&reference));
    assert!(e_off / e_on >= 10.0, "emitter sampling lowers the error {}x, not 10x", e_off / e_on);
    let se_ref = reference.side["noise_rmse"].as_f64().unwrap() / 24.0;
    for (what, t) in [("emitter sampling", &on), ("BSDF sampling", &off)] {
        let se = t.side["noise_rmse"].as_f64().unwrap() / 24.0;
        assert!((mean(t) - mean(&reference)).abs() < 4.0 * (se * se + se_ref * se_ref).sqrt() + 1e-4, "{what}: frame mean {} against the reference's {}", mean(t), mean(&reference));
    }
}
