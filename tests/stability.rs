//! Stiff and extreme cases through full renders: every model, back-lit and grazing
//! configurations (the sphere's silhouette is grazing everywhere), material values at the
//! ends of [0,1] (values outside it are refused by the command line's range rule;
//! `kagami probe` feeds them to the BRDF on the GPU), albedo 0 and 1, light intensities from 1e-6 to 1e6. No NaN or Inf may
//! reach the frame, and every pixel stays under the bound the mirror gives.

mod common;
use common::*;
use glam::DVec3;
use kagami::brdf::{self, ShadingModel, Surface};

/// Directions sampled for the mirror's bound: a Fibonacci sphere of normals, and views
/// from the camera's range of directions.
const BOUND_SAMPLES: usize = 4000;
/// Margin on the bound for fp32 shading (the probe's relative bound, generously).
const BOUND_MARGIN: f64 = 1e-3;

/// Candidates refined by local search after the sampling.
const REFINED: usize = 8;

/// An upper bound of any pixel: the largest mirror value over the sphere's points (each
/// seen from the camera), found by sampling a Fibonacci sphere and refining the best
/// candidates by a shrinking pattern search, so narrow highlights are not missed.
fn mirror_bound(model: ShadingModel, albedo: f64, metallic: f64, smoothness: f64, light: DVec3, intensity: f64) -> f64 {
    let eye = DVec3::new(0.0, 0.0, 3.0);
    let value = |n: DVec3| {
        let s = Surface { N: n, V: (eye - n).normalize(), albedo: DVec3::splat(albedo), metallic, smoothness };
        brdf::shade_light(model, &s, -light.normalize(), DVec3::splat(intensity)).max_element()
    };
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let mut samples: Vec<(f64, DVec3)> = (0..BOUND_SAMPLES)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / BOUND_SAMPLES as f64;
            let r = (1.0 - y * y).sqrt();
            let n = DVec3::new(r * (golden * i as f64).cos(), y, r * (golden * i as f64).sin());
            (value(n), n)
        })
        .collect();
    samples.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut max = samples.first().map_or(0.0, |s| s.0);
    for &(mut best, mut n) in samples.iter().take(REFINED) {
        let mut step = 0.05f64;
        while step > 1e-7 {
            let t1 = n.any_orthonormal_vector();
            let t2 = n.cross(t1);
            let mut improved = false;
            for axis in [t1, -t1, t2, -t2] {
                let m = (n * step.cos() + axis * step.sin()).normalize();
                let v = value(m);
                if v > best {
                    (best, n, improved) = (v, m, true);
                }
            }
            if !improved {
                step *= 0.5;
            }
        }
        max = max.max(best);
    }
    max
}

/// Margin on the bound for fp16 shading: about 40 fp16 unit round-offs (2^-11 each), for
/// the tens of fp16 operations of a model (the probe measures a median relative error
/// of 6e-4 to 1.6e-3). The fp16 variant's larger guards (minimum roughness 0.089,
/// divisors >= 2^-14) only lower values.
const FP16_BOUND_MARGIN: f64 = 2e-2;
/// Below fp16's smallest normal (6.1e-5) values lie on the subnormal grid of spacing 2^-24
/// (6e-8), so the fp16 BRDF of a unit light (the light colour is multiplied in fp32
/// afterwards) carries an absolute error of a few such steps: four, times the intensity.
const FP16_ABS_STEPS: f64 = 4.0 / 16_777_216.0;

#[test]
fn extreme_inputs_never_reach_the_frame_as_nan_or_inf() {
    extreme_renders("stability", "f32", BOUND_MARGIN, 0.0);
}

#[test]
fn extreme_inputs_in_fp16_shading_never_reach_the_frame_as_nan_or_inf() {
    extreme_renders("stability-fp16", "f16", FP16_BOUND_MARGIN, FP16_ABS_STEPS);
}

/// Renders every model × light × intensity × material at `precision`; every value must be
/// finite and below the mirror's bound times (1 + margin) plus abs_per_intensity × intensity.
fn extreme_renders(name: &str, precision: &str, margin: f64, abs_per_intensity: f64) {
    let dir = scratch(name);
    // Back-lit (the light comes from behind the sphere: only the grazing rim is lit) and
    // oblique (every N·L from 1 to below 0 on one frame). Intensity 1 is covered by the
    // analytic tests.
    let lights = [DVec3::new(0.0, 0.0, 1.0), DVec3::new(0.3, -0.2, -1.0)];
    let materials = [(0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (1.0, 0.0, 1.0), (0.5, 1.0, 0.0)];
    let mut renders = 0;
    for model in ShadingModel::ALL {
        for (li, light) in lights.iter().enumerate() {
            for &intensity in &[1e-6, 1e6] {
                for (mi, &(albedo, metallic, smoothness)) in materials.iter().enumerate() {
                    let exr = dir.join(format!("{}-{li}-{intensity}-{mi}.exr", model.name()));
                    let png = dir.join("f.png");
                    let light_arg = format!("dir={},{},{},color={intensity}", light.x, light.y, light.z);
                    // `--flag=value` so that negative values are not read as flags.
                    let (a, m, s) = (format!("--albedo={albedo}"), format!("--metallic={metallic}"), format!("--smoothness={smoothness}"));
                    run_ok(&[
                        "render", "sphere", "--shading", model.name(), "--size", "48x48", "--light", &light_arg, &a, &m, &s, "--exr",
                        exr.to_str().unwrap(), "--out", png.to_str().unwrap(), "--precision", precision,
                    ]);
                    let f = read_exr(&exr);
                    let bound = mirror_bound(model, albedo, metallic, smoothness, *light, intensity);
                    // Ambient: the sphere scene has none.
                    for (i, v) in f.rgba.iter().enumerate() {
                        assert!(v.is_finite(), "{}: value {i} is {v}", exr.display());
                        if i % 4 != 3 {
                            assert!((*v as f64) <= bound * (1.0 + margin) + abs_per_intensity * intensity + 1e-30, "{}: {v} above the mirror's bound {bound}", exr.display());
                        }
                    }
                    renders += 1;
                }
            }
        }
    }
    assert_eq!(renders, ShadingModel::ALL.len() * 2 * 2 * 4);
}

#[test]
fn an_fp16_target_saturates_instead_of_overflowing() {
    // A smooth metal lit with 1e6 at a grazing mirror configuration exceeds fp16's 65504.
    let dir = scratch("fp16");
    let exr = dir.join("f.exr");
    run_ok(&[
        "render", "sphere", "--shading", "standard", "--size", "64x64", "--target", "f16", "--light", "dir=0,0,-1,color=1000000", "--albedo", "1",
        "--metallic", "1", "--smoothness", "1", "--exr", exr.to_str().unwrap(), "--out", dir.join("f.png").to_str().unwrap(),
    ]);
    let f = read_exr(&exr);
    let max = f.rgba.iter().cloned().fold(0.0f32, f32::max);
    assert!(f.rgba.iter().all(|v| v.is_finite()), "an fp16 value overflowed to Inf");
    assert_eq!(max, 65504.0, "the highlight should saturate at fp16's maximum");
}
