//! The environment distribution: its density integrates to 1, `sample` draws what `pdf`
//! says (a chi-square test, as pbrt's sampling tests), the rotation turns both alike,
//! and on the shared sky importance sampling estimates the zenith irradiance with ten
//! times less variance than cosine sampling (issue 20's test), both estimates agreeing
//! with the closed-form sum over texels.

use super::env_sampling::{equirect_direction, EnvDistribution, LUMINANCE};
use crate::rng::XorShift64Star;
use crate::scene::env::{self, EnvImage};
use glam::{DVec3, Vec3};
use std::f64::consts::PI;

/// A small environment with structure: a gradient, a bright patch, a black row and a
/// black texel (the density must be 0 exactly there, and never sampled).
fn synthetic(w: u32, h: u32) -> EnvImage {
    let mut rgba = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let mut c = [0.2 + 0.1 * x as f32 / w as f32, 0.3 + 0.5 * (y as f32 / h as f32), 0.1 + 0.05 * ((x * 7 + y * 3) % 5) as f32];
            if (x, y) == (w / 4, h / 3) {
                c = [30.0, 25.0, 20.0];
            }
            if y == h - 2 || (x, y) == (w / 2, h / 4) {
                c = [0.0; 3];
            }
            rgba.extend_from_slice(&[c[0], c[1], c[2], 1.0]);
        }
    }
    EnvImage::from_rgba("synthetic", w, h, rgba).unwrap()
}

/// Whether `dir` lies within a rounding of a texel's border (where the f32 sample and
/// the f64 look-up may name neighbouring texels).
fn near_texel_edge(dir: Vec3, w: u32, h: u32) -> bool {
    let (u, v) = env::dir_to_equirect(dir.as_dvec3().into());
    let edge = |f: f64| f.min(1.0 - f) < 1e-4;
    edge((u * w as f64).fract()) || edge((v * h as f64).fract())
}

/// The shared sample sky, or None (SKIPPED, counted; a failure under CI=true).
fn sky(test: &str) -> Option<EnvImage> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/environments/qwantani_afternoon_puresky_1k.hdr");
    if !p.is_file() {
        crate::testdata::skip(test, &format!("{} is absent (the shared environments folder)", p.display()));
        return None;
    }
    Some(EnvImage::load(&env::EnvSource::File(p), 16384).unwrap())
}

/// ∫ pdf dω by the midpoint rule on an n_phi × n_theta grid of (φ, θ), dω = sin θ dθ dφ.
fn integrate_pdf(d: &EnvDistribution, n_phi: usize, n_theta: usize) -> f64 {
    let (dphi, dtheta) = (2.0 * PI / n_phi as f64, PI / n_theta as f64);
    let mut sum = 0.0;
    for j in 0..n_theta {
        let theta = (j as f64 + 0.5) * dtheta;
        for i in 0..n_phi {
            let dir = env::equirect_to_dir((i as f64 + 0.5) / n_phi as f64, theta / PI);
            sum += d.pdf(DVec3::from(dir).as_vec3()) as f64 * theta.sin() * dtheta * dphi;
        }
    }
    sum
}

#[test]
fn the_density_integrates_to_one_over_the_sphere() {
    let img = synthetic(16, 8);
    for rotation in [0.0, 37.0] {
        let d = EnvDistribution::new(&img, rotation).unwrap();
        // A grid that does not line up with the texels: its error is where cells straddle
        // a texel's edge, about (cells per texel)^-1 of the brightest texels' share.
        let total = integrate_pdf(&d, 3001, 1501);
        assert!((total - 1.0).abs() < 3e-3, "rotation {rotation}: ∫ pdf = {total}");
    }
    // A black environment falls back to uniform: 1 / 4π everywhere.
    let black = EnvImage::from_rgba("black", 8, 4, vec![0.0; 8 * 4 * 4]).unwrap();
    let d = EnvDistribution::new(&black, 0.0).unwrap();
    assert!((integrate_pdf(&d, 400, 200) - 1.0).abs() < 5e-3);
    let (dir, pdf) = d.sample(0.3, 0.7);
    assert!((pdf as f64 - 1.0 / (4.0 * PI)).abs() < 0.1 / (4.0 * PI) && (dir.length() - 1.0).abs() < 1e-5, "{pdf}");
    assert!(EnvDistribution::new(&EnvImage { name: "empty".into(), width: 0, height: 0, rgba: vec![], warnings: vec![] }, 0.0).is_err());
}

#[test]
fn the_sky_density_integrates_to_one() {
    let Some(img) = sky("the_sky_density_integrates_to_one") else { return };
    let d = EnvDistribution::new(&img, 0.0).unwrap();
    // Two cells per texel each way: every cell inside one texel, the rule exact but for
    // f32 rounding.
    let total = integrate_pdf(&d, 2 * img.width as usize, 2 * img.height as usize);
    assert!((total - 1.0).abs() < 1e-3, "∫ pdf = {total}");
}

#[test]
fn sampled_directions_are_unit_and_their_pdf_is_pdfs() {
    let d = EnvDistribution::new(&synthetic(16, 8), 25.0).unwrap();
    let mut r = XorShift64Star::new(3);
    for _ in 0..20_000 {
        let (dir, pdf) = d.sample(r.next_f64() as f32, r.next_f64() as f32);
        assert!((dir.length() - 1.0).abs() < 1e-5);
        let p = d.pdf(dir);
        assert!(pdf > 0.0);
        assert!((p - pdf).abs() <= 1e-3 * pdf || near_texel_edge(dir, d.width, d.height), "sample says {pdf}, pdf says {p} at {dir:?}");
    }
}

/// The f32 direction formula is scene::env's convention (f64, written apart).
#[test]
fn directions_follow_the_equirect_convention() {
    for &(u, v) in &[(0.1f32, 0.2f32), (0.5, 0.5), (0.75, 0.5), (0.9, 0.8)] {
        let (d, _) = equirect_direction(u, v);
        let want = env::equirect_to_dir(u as f64, v as f64);
        assert!((d.as_dvec3() - DVec3::from(want)).length() < 1e-6, "{u},{v}: {d:?} vs {want:?}");
    }
}

/// Rotation: a distribution turned by r samples the unturned one's directions turned by r
/// about +Y (render/ibl.rs's sense: the environment turns by +r), with the same density.
#[test]
fn rotation_turns_samples_and_density_alike() {
    let img = synthetic(16, 8);
    let (d0, d1) = (EnvDistribution::new(&img, 0.0).unwrap(), EnvDistribution::new(&img, 90.0).unwrap());
    let mut r = XorShift64Star::new(5);
    for _ in 0..1000 {
        let (u1, u2) = (r.next_f64() as f32, r.next_f64() as f32);
        let ((a, pa), (b, pb)) = (d0.sample(u1, u2), d1.sample(u1, u2));
        // +90° about +Y takes -Z (the image's centre) to -X: (x, y, z) -> (z, y, -x).
        assert!((b - Vec3::new(a.z, a.y, -a.x)).length() < 1e-5, "{a:?} turned is not {b:?}");
        assert!((pa - pb).abs() <= 1e-5 * pa);
        assert!((d1.pdf(b) - d0.pdf(a)).abs() <= 1e-3 * pa || near_texel_edge(a, d0.width, d0.height));
    }
}

/// The chi-square quantile for `dof` degrees of freedom at the upper tail `z` standard
/// deviations out (Wilson and Hilferty 1931: (χ²/k)^(1/3) is near normal).
fn chi2_quantile(dof: f64, z: f64) -> f64 {
    let c = 2.0 / (9.0 * dof);
    dof * (1.0 - c + z * c.sqrt()).powi(3)
}

/// z of the 1e-5 upper tail: a correct sampler fails once in 100,000 runs (the seed is
/// fixed, so a run is reproducible either way).
const CHI2_Z: f64 = 4.265;

/// Pearson's statistic of `counts` against `expected`, bins with an expectation under 5
/// merged (pbrt's rule), and the degrees of freedom.
fn chi2(counts: &[f64], expected: &[f64]) -> (f64, f64) {
    let (mut stat, mut bins) = (0.0, 0.0);
    let (mut pool_o, mut pool_e) = (0.0, 0.0);
    for (&o, &e) in counts.iter().zip(expected) {
        if e < 5.0 {
            pool_o += o;
            pool_e += e;
            continue;
        }
        stat += (o - e) * (o - e) / e;
        bins += 1.0;
    }
    if pool_e > 0.0 {
        stat += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
        bins += 1.0;
    }
    (stat, bins - 1.0)
}

#[test]
fn sampled_histogram_matches_the_density_by_chi_square() {
    let (w, h) = (16u32, 8u32);
    let d = EnvDistribution::new(&synthetic(w, h), 0.0).unwrap();
    // Histogram bins that do not line up with texels (12 × 6), each integrated on a
    // 4 × 4 grid of cells that do (48 and 24 are common multiples), where pdf · sin θ is
    // constant in each cell: the expected counts are exact.
    let (bp, bt, sub) = (12usize, 6usize, 4usize);
    let (cp, ct) = (bp * sub, bt * sub);
    let mut prob = vec![0.0f64; bp * bt];
    for j in 0..ct {
        let theta = (j as f64 + 0.5) * PI / ct as f64;
        for i in 0..cp {
            let dir = env::equirect_to_dir((i as f64 + 0.5) / cp as f64, theta / PI);
            prob[(j / sub) * bp + i / sub] += d.pdf(DVec3::from(dir).as_vec3()) as f64 * theta.sin() * (PI / ct as f64) * (2.0 * PI / cp as f64);
        }
    }
    let n = 1_000_000usize;
    let mut counts = vec![0.0f64; bp * bt];
    let mut r = XorShift64Star::new(17);
    for _ in 0..n {
        let (dir, _) = d.sample(r.next_f64() as f32, r.next_f64() as f32);
        let (u, v) = env::dir_to_equirect(dir.as_dvec3().into());
        let (i, j) = (((u * bp as f64) as usize).min(bp - 1), ((v * bt as f64) as usize).min(bt - 1));
        counts[j * bp + i] += 1.0;
    }
    let expected: Vec<f64> = prob.iter().map(|p| p * n as f64).collect();
    let (stat, dof) = chi2(&counts, &expected);
    let limit = chi2_quantile(dof, CHI2_Z);
    assert!(stat < limit, "χ² = {stat:.1} over {dof} degrees of freedom, limit {limit:.1}");
    // The test has power: against a uniform density the same histogram fails by far.
    let uniform: Vec<f64> = (0..bp * bt)
        .map(|k| {
            let j = k / bp;
            let (t0, t1) = (j as f64 * PI / bt as f64, (j + 1) as f64 * PI / bt as f64);
            (t0.cos() - t1.cos()) * (2.0 * PI / bp as f64) / (4.0 * PI) * n as f64
        })
        .collect();
    let (bad, _) = chi2(&counts, &uniform);
    assert!(bad > 10.0 * limit, "χ² against uniform {bad:.1}: the histogram cannot tell densities apart");
}

#[test]
fn a_black_texel_is_never_sampled() {
    let (w, h) = (16u32, 8u32);
    let img = synthetic(w, h);
    let d = EnvDistribution::new(&img, 0.0).unwrap();
    let mut r = XorShift64Star::new(23);
    for _ in 0..200_000 {
        let (dir, pdf) = d.sample(r.next_f64() as f32, r.next_f64() as f32);
        let l = img.lookup(dir.as_dvec3().into());
        assert!(pdf > 0.0);
        assert!(l != [0.0; 3] || near_texel_edge(dir, w, h), "a black texel was sampled at {dir:?}");
    }
}

/// Luminance of the sky's texel seen in world direction `d` (rotation 0).
fn luminance_at(img: &EnvImage, d: DVec3) -> f64 {
    let c = img.lookup(d.into());
    LUMINANCE.iter().zip(c).map(|(w, c)| *w as f64 * c).sum()
}

/// The irradiance at an upward normal of the piecewise-constant sky, exactly: each
/// texel's luminance times ∫ cos θ dω over its part of the upper hemisphere,
/// Δφ (sin² θ1 − sin² θ0) / 2.
fn zenith_irradiance(img: &EnvImage) -> f64 {
    let (w, h) = (img.width as usize, img.height as usize);
    let dphi = 2.0 * PI / w as f64;
    let mut e = 0.0;
    for y in 0..h {
        let t0 = PI * y as f64 / h as f64;
        let t1 = (PI * (y + 1) as f64 / h as f64).min(PI / 2.0);
        if t0 >= PI / 2.0 {
            break;
        }
        let band = dphi * (t1.sin().powi(2) - t0.sin().powi(2)) / 2.0;
        for x in 0..w {
            let i = 4 * (y * w + x);
            let lum: f64 = LUMINANCE.iter().zip(&img.rgba[i..i + 3]).map(|(a, b)| *a as f64 * *b as f64).sum();
            e += lum * band;
        }
    }
    e
}

/// Mean and variance of `n` samples of `f`.
fn mean_var(n: usize, mut f: impl FnMut() -> f64) -> (f64, f64) {
    let (mut s, mut s2) = (0.0, 0.0);
    for _ in 0..n {
        let x = f();
        s += x;
        s2 += x * x;
    }
    let mean = s / n as f64;
    (mean, (s2 / n as f64 - mean * mean) * n as f64 / (n - 1) as f64)
}

/// Issue 20's test: at equal sample counts, the environment's importance sampling
/// estimates the zenith-facing irradiance with at least ten times less variance than
/// cosine-weighted sampling, and both estimates agree with the exact value.
#[test]
fn importance_sampling_the_sky_beats_cosine_sampling_tenfold() {
    let Some(img) = sky("importance_sampling_the_sky_beats_cosine_sampling_tenfold") else { return };
    let d = EnvDistribution::new(&img, 0.0).unwrap();
    let exact = zenith_irradiance(&img);
    let n = 1 << 18;
    let mut r = XorShift64Star::new(99);
    let (is_mean, is_var) = mean_var(n, || {
        let (dir, pdf) = d.sample(r.next_f64() as f32, r.next_f64() as f32);
        let dir = dir.as_dvec3();
        if pdf <= 0.0 || dir.y <= 0.0 {
            return 0.0;
        }
        luminance_at(&img, dir) * dir.y / pdf as f64
    });
    let mut r = XorShift64Star::new(98);
    let (cos_mean, cos_var) = mean_var(n, || {
        // Malley's method: a uniform disc point lifted onto the hemisphere around +Y.
        let (r1, r2) = (r.next_f64(), r.next_f64());
        let (rad, phi) = (r1.sqrt(), 2.0 * PI * r2);
        let dir = DVec3::new(rad * phi.cos(), (1.0 - r1).max(0.0).sqrt(), rad * phi.sin());
        // L cos θ / (cos θ / π) = π L.
        PI * luminance_at(&img, dir)
    });
    let ratio = cos_var / is_var;
    eprintln!("zenith irradiance: exact {exact:.4}, importance {is_mean:.4} (variance {is_var:.4e}), cosine {cos_mean:.4} (variance {cos_var:.4e}), ratio {ratio:.1}");
    for (what, mean, var) in [("importance", is_mean, is_var), ("cosine", cos_mean, cos_var)] {
        let sigma = (var / n as f64).sqrt();
        assert!((mean - exact).abs() < 5.0 * sigma + 1e-4 * exact, "{what} sampling's mean {mean} is {:.1} standard errors from the exact {exact}", (mean - exact).abs() / sigma);
    }
    assert!(ratio >= 10.0, "variance ratio {ratio:.2}: importance sampling should be at least 10x better");
}

/// The GPU layout: the header env_sampling.glsl declares, then the four arrays in order.
#[test]
fn gpu_words_lay_out_the_header_and_the_arrays() {
    use super::env_sampling::GPU_HEADER_WORDS;
    let d = EnvDistribution::new(&synthetic(16, 8), 90.0).unwrap();
    let words = d.gpu_words();
    let (w, h) = (16usize, 8usize);
    assert_eq!(words.len(), GPU_HEADER_WORDS + w * h + h * (w + 1) + h + (h + 1));
    assert_eq!((words[0], words[1], f32::from_bits(words[2])), (16, 8, d.integral));
    // Row 0 of a +90° turn about +Y: (cos, 0, sin) = (0, 0, 1).
    let row0: Vec<f32> = words[4..7].iter().map(|&b| f32::from_bits(b)).collect();
    assert!((row0[0]).abs() < 1e-6 && row0[1] == 0.0 && (row0[2] - 1.0).abs() < 1e-6, "{row0:?}");
    let data = &words[GPU_HEADER_WORDS..];
    assert_eq!(f32::from_bits(data[w * h + w]), 1.0, "row 0's CDF ends at 1");
    assert_eq!(f32::from_bits(*data.last().unwrap()), 1.0, "the marginal CDF ends at 1");
}
