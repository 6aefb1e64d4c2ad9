//! Hemisphere quadrature for directional albedo,
//! E(mu) = integral over the hemisphere of f(l, v) cos(theta_l) d(omega_l):
//! Gauss-Legendre in cos(theta) times the midpoint rule in phi (spectrally
//! accurate for the periodic phi integrand).
//!
//! The nodes double as directional lights for the GPU test: with N = +Z, a light
//! at each node L_i with colour w_i (its solid-angle weight) gives a pixel of
//! sum_i shade_light(L_i, w_i) = E(mu), since shade_light already contains N.L.

use super::{brdf_corrected_lobes, shade_light, ShadingModel, Surface, D_GGX, MIN_PERCEPTUAL_ROUGHNESS};
use glam::DVec3;
use std::f64::consts::PI;

/// Newton's iteration stops when a node moves less than this: 2 ulp at 1, the
/// accuracy a Legendre root can be found to in f64.
const LEGENDRE_NEWTON_TOL: f64 = 4.0 * f64::EPSILON;
/// Newton converges quadratically from the asymptotic first guess in 3-5 steps;
/// this bound only stops a pathological loop.
const LEGENDRE_NEWTON_MAX_ITER: usize = 100;

/// cos(theta) nodes for the diffuse lobe in directional_albedo_split: the
/// diffuse lobes (Lambert weighted by 1 - F(V.H), Disney/Frostbite) are smooth on
/// the hemisphere; 256 nodes converge them to 1e-9 at every view tested (the
/// specular lobe needs far more).
const DIFFUSE_NODES: usize = 256;

/// Gauss-Legendre nodes and weights on [-1, 1], n >= 1, nodes descending:
/// Newton's method on P_n (three-term recurrence), started from Tricomi's
/// asymptotic guess cos(pi (i + 3/4) / (n + 1/2)); w_i = 2 / ((1 - x_i^2) P_n'(x_i)^2).
/// Exact for polynomials of degree <= 2n - 1.
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..LEGENDRE_NEWTON_MAX_ITER {
            let (p, d) = legendre_and_derivative(n, x);
            dp = d;
            let dx = p / d;
            x -= dx;
            if dx.abs() < LEGENDRE_NEWTON_TOL {
                dp = legendre_and_derivative(n, x).1;
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

/// (P_n(x), P_n'(x)) for |x| < 1.
fn legendre_and_derivative(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    for k in 2..=n {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    if n == 0 {
        return (1.0, 0.0);
    }
    (p1, n as f64 * (x * p1 - p0) / (x * x - 1.0))
}

/// The nodes of the upper hemisphere about +Z: (L, w) with L a unit direction
/// and w its SOLID-ANGLE weight d(omega) (no cosine: shade_light has it), so
/// that sum_i w_i = 2 pi and sum_i shade_light(L_i, colour = w_i) = E(mu).
/// n_theta Gauss-Legendre nodes in cos(theta) over (0, 1) (none at the horizon
/// or the pole), n_phi midpoint nodes in phi, phi_j = 2 pi (j + 1/2) / n_phi;
/// order: theta-major. n_theta * n_phi nodes.
pub fn hemisphere_quadrature(n_theta: usize, n_phi: usize) -> Vec<(DVec3, f64)> {
    let mut out = Vec::with_capacity(n_theta * n_phi);
    let wphi = 2.0 * PI / n_phi as f64;
    for (x, w) in gauss_legendre(n_theta) {
        let c = 0.5 * (x + 1.0);
        let s = (1.0 - c * c).max(0.0).sqrt();
        for j in 0..n_phi {
            let phi = wphi * (j as f64 + 0.5);
            out.push((DVec3::new(s * phi.cos(), s * phi.sin(), c), 0.5 * w * wphi));
        }
    }
    out
}

/// The surface the albedo is measured on: N = +Z, V = (sqrt(1 - mu^2), 0, mu),
/// grey albedo.
pub fn albedo_surface(smoothness: f64, metallic: f64, albedo: f64, mu: f64) -> Surface {
    Surface {
        N: DVec3::Z,
        V: DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu),
        albedo: DVec3::splat(albedo),
        metallic,
        smoothness,
    }
}

/// Directional albedo E(mu) of a grey surface (red channel; all are equal) with
/// the hemisphere quadrature above: sum_i w_i shade_light(L_i, white).
pub fn directional_albedo(
    model: ShadingModel,
    smoothness: f64,
    metallic: f64,
    albedo: f64,
    mu: f64,
    n_theta: usize,
    n_phi: usize,
) -> f64 {
    let s = albedo_surface(smoothness, metallic, albedo, mu);
    hemisphere_quadrature(n_theta, n_phi)
        .iter()
        .map(|&(l, w)| w * shade_light(model, &s, l, DVec3::ONE).x)
        .sum()
}

/// E(mu) of a corrected model (standard or frostbite) with a quadrature adapted to its specular lobe,
/// for smoothness near 1 where the lobe (width ~ alpha = 0.002 rad at the bound)
/// falls between the hemisphere nodes: the diffuse lobe on the hemisphere nodes,
/// the specular one over half vectors warped by GGX's own distribution
/// (cos^2 theta_h = (1 - xi) / (1 + (alpha^2 - 1) xi), density D N.H), with
/// Gauss-Legendre in xi and the midpoint rule in phi_h. With d(omega_l) =
/// 4 V.H d(omega_h) the integrand is f_s N.L 4 V.H / (D N.H): D cancels, so the
/// integrand is smooth at any alpha. The diffuse lobe, smooth, uses a fixed
/// DIFFUSE_NODES x 2 DIFFUSE_NODES nodes. Returns (diffuse, specular).
pub fn directional_albedo_split(
    model: ShadingModel,
    smoothness: f64,
    metallic: f64,
    albedo: f64,
    mu: f64,
    n_theta: usize,
    n_phi: usize,
) -> (f64, f64) {
    let s = albedo_surface(smoothness, metallic, albedo, mu);
    let (n, v) = (s.N, s.V);
    let diffuse: f64 = hemisphere_quadrature(DIFFUSE_NODES, 2 * DIFFUSE_NODES)
        .iter()
        .map(|&(l, w)| {
            w * brdf_corrected_lobes(model, n, l, v, s.albedo, metallic, smoothness)
                .0
                .x
                * l.z
        })
        .sum();

    let roughness = (1.0 - smoothness.clamp(0.0, 1.0)).max(MIN_PERCEPTUAL_ROUGHNESS);
    let a = roughness * roughness;
    let wphi = 1.0 / n_phi as f64;
    let mut specular = 0.0;
    for (x, wx) in gauss_legendre(n_theta) {
        let xi = 0.5 * (x + 1.0);
        let cos2 = (1.0 - xi) / (1.0 + (a * a - 1.0) * xi);
        let ct = cos2.sqrt();
        let st = (1.0 - cos2).max(0.0).sqrt();
        for j in 0..n_phi {
            let phi = 2.0 * PI * (j as f64 + 0.5) * wphi;
            let h = DVec3::new(st * phi.cos(), st * phi.sin(), ct);
            let voh = v.dot(h);
            let l = 2.0 * voh * h - v;
            if voh <= 0.0 || l.z <= 0.0 {
                continue;
            }
            let l = l.normalize();
            let pdf = D_GGX(ct, st * st, a) * ct;
            let fs = brdf_corrected_lobes(model, n, l, v, s.albedo, metallic, smoothness)
                .1
                .x;
            specular += 0.5 * wx * wphi * fs * l.z * 4.0 * voh / pdf;
        }
    }
    (diffuse, specular)
}
