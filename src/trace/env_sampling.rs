//! Importance sampling of the environment: a piecewise-constant 2D distribution over the
//! equirectangular image (pbrt's `PiecewiseConstant2D`: a marginal distribution over
//! rows, a conditional one per row), weighted by each texel's luminance times sin θ (the
//! solid angle a texel covers shrinks toward the poles). `sample` maps two uniform
//! numbers to a world direction and its density over solid angle, `pdf` gives the
//! density of any direction; both in f32 on flat arrays, as a shader will read them.
//!
//! Convention: scene::env's (column u: longitude φ = 2π(u − 1/2), row v: θ = πv from +Y,
//! direction (sin θ sin φ, cos θ, −sin θ cos φ)), turned about +Y by `--env-rotation`
//! as render/ibl.rs turns it: a world direction is turned by −rotation to find its texel.

use super::{Error, Result};
use crate::scene::env::EnvImage;
use glam::{Mat3, Vec3};
use std::f32::consts::PI;

/// Rec. 709 luminance weights (the primaries kagami's linear RGB is in).
pub const LUMINANCE: [f32; 3] = [0.2126, 0.7152, 0.0722];

/// The distribution, laid out as the flat f32 arrays a shader will read.
#[derive(Clone, Debug)]
pub struct EnvDistribution {
    pub width: u32,
    pub height: u32,
    /// Row-major, width × height: luminance × sin θ of the row's centre (the density over
    /// (u, v) up to the factor 1 / integral). Where the whole image is black, sin θ alone
    /// (uniform over the sphere).
    pub func: Vec<f32>,
    /// (width + 1) per row: the row's CDF over its columns, 0 first and exactly 1 last
    /// (i / width for a black row, which is never chosen).
    pub conditional_cdf: Vec<f32>,
    /// Per row: the mean of its `func` (its integral over u in [0, 1]).
    pub row_integral: Vec<f32>,
    /// height + 1: the CDF over rows of `row_integral`.
    pub marginal_cdf: Vec<f32>,
    /// The mean of `func`: its integral over [0, 1]².
    pub integral: f32,
    /// Environment to world: the rotation about +Y by `--env-rotation`.
    pub env_to_world: Mat3,
}

/// The largest index i with cdf[i] <= u, within 0..cdf.len() - 1 (cdf ascending, cdf[0] = 0).
fn find_interval(cdf: &[f32], u: f32) -> usize {
    let last = cdf.len().saturating_sub(2);
    cdf.partition_point(|&c| c <= u).saturating_sub(1).min(last)
}

/// A CDF of `func` (n values, n + 1 entries) built in f64 and stored in f32, and the
/// integral (mean) of `func`. A zero function gets the uniform CDF.
fn cdf_of(func: &[f32]) -> (Vec<f32>, f64) {
    let n = func.len();
    let mut sums = Vec::with_capacity(n + 1);
    let mut acc = 0.0f64;
    sums.push(0.0);
    for &f in func {
        acc += f as f64;
        sums.push(acc);
    }
    let cdf = if acc > 0.0 { sums.iter().map(|&s| (s / acc) as f32).collect::<Vec<f32>>() } else { (0..=n).map(|i| i as f32 / n as f32).collect() };
    let mut cdf = cdf;
    cdf[n] = 1.0;
    (cdf, acc / n as f64)
}

/// One value sampled from a 1D piecewise-constant distribution: its position in [0, 1),
/// the bin, and the density there (func[bin] / integral).
fn sample_1d(cdf: &[f32], func: &[f32], integral: f32, u: f32) -> (f32, usize, f32) {
    let n = func.len();
    let i = find_interval(cdf, u);
    let width = cdf[i + 1] - cdf[i];
    let du = if width > 0.0 { (u - cdf[i]) / width } else { 0.0 };
    let x = ((i as f32 + du) / n as f32).min(1.0 - f32::EPSILON / 2.0);
    let pdf = if integral > 0.0 { func[i] / integral } else { 0.0 };
    (x, i, pdf)
}

/// The environment-space direction of (u, v) in [0, 1]², and sin θ.
pub fn equirect_direction(u: f32, v: f32) -> (Vec3, f32) {
    let phi = 2.0 * PI * (u - 0.5);
    let theta = PI * v;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    (Vec3::new(st * sp, ct, -st * cp), st)
}

impl EnvDistribution {
    /// The distribution of `img` turned by `rotation_deg` about +Y.
    pub fn new(img: &EnvImage, rotation_deg: f32) -> Result<EnvDistribution> {
        let (w, h) = (img.width as usize, img.height as usize);
        if w == 0 || h == 0 || img.rgba.len() < w * h * 4 {
            return Err(Error::EmptyEnvironment(img.name.clone()));
        }
        let sin_row = |y: usize| (PI * (y as f32 + 0.5) / h as f32).sin();
        let mut func: Vec<f32> = (0..w * h)
            .map(|i| {
                let p = &img.rgba[4 * i..4 * i + 3];
                (LUMINANCE[0] * p[0] + LUMINANCE[1] * p[1] + LUMINANCE[2] * p[2]) * sin_row(i / w)
            })
            .collect();
        if func.iter().all(|&f| f <= 0.0) {
            func = (0..w * h).map(|i| sin_row(i / w)).collect();
        }
        let mut conditional_cdf = Vec::with_capacity(h * (w + 1));
        let mut row_integral = Vec::with_capacity(h);
        for row in func.chunks_exact(w) {
            let (cdf, integral) = cdf_of(row);
            conditional_cdf.extend_from_slice(&cdf);
            row_integral.push(integral as f32);
        }
        let (marginal_cdf, integral) = cdf_of(&row_integral);
        let env_to_world = Mat3::from_rotation_y(rotation_deg.to_radians());
        Ok(EnvDistribution { width: w as u32, height: h as u32, func, conditional_cdf, row_integral, marginal_cdf, integral: integral as f32, env_to_world })
    }

    /// A world direction for the uniform numbers (u1, u2) in [0, 1)², and its density
    /// over solid angle (0 at the poles, where the map from (u, v) collapses).
    pub fn sample(&self, u1: f32, u2: f32) -> (Vec3, f32) {
        let w = self.width as usize;
        let (v, row, pdf_v) = sample_1d(&self.marginal_cdf, &self.row_integral, self.integral, u1);
        let cdf = &self.conditional_cdf[row * (w + 1)..(row + 1) * (w + 1)];
        let (u, _, pdf_u) = sample_1d(cdf, &self.func[row * w..(row + 1) * w], self.row_integral[row], u2);
        let (dir, sin_theta) = equirect_direction(u, v);
        let pdf = if sin_theta > 0.0 { pdf_u * pdf_v / (2.0 * PI * PI * sin_theta) } else { 0.0 };
        (self.env_to_world * dir, pdf)
    }

    /// The density over solid angle with which `sample` returns the world direction `dir`
    /// (unit length).
    pub fn pdf(&self, dir: Vec3) -> f32 {
        let d = self.env_to_world.transpose() * dir;
        let sin_theta = (d.x * d.x + d.z * d.z).sqrt();
        if sin_theta <= 0.0 || self.integral <= 0.0 {
            return 0.0;
        }
        let u = (d.x.atan2(-d.z) / (2.0 * PI) + 0.5).rem_euclid(1.0);
        // θ from atan2 rather than acos: exact for a direction of any length, and what
        // env_sampling.glsl computes (with its own atan, GLSL's being too coarse).
        let v = sin_theta.atan2(d.y) / PI;
        let x = ((u * self.width as f32) as usize).min(self.width as usize - 1);
        let y = ((v * self.height as f32) as usize).min(self.height as usize - 1);
        self.func[y * self.width as usize + x] / self.integral / (2.0 * PI * PI * sin_theta)
    }

    /// Bytes of the four arrays as f32 (what a GPU upload stores).
    pub fn bytes(&self) -> usize {
        4 * (self.func.len() + self.conditional_cdf.len() + self.row_integral.len() + self.marginal_cdf.len())
    }
}

/// Words of the GPU layout's header (env_sampling.glsl's EnvDistribution block):
/// width, height, integral, a pad word, then the rows of env_to_world as three vec4.
pub const GPU_HEADER_WORDS: usize = 16;

impl EnvDistribution {
    /// The distribution as env_sampling.glsl reads it, in 32-bit words: the header, then
    /// func, the conditional CDFs, the row integrals and the marginal CDF as f32.
    pub fn gpu_words(&self) -> Vec<u32> {
        let mut out = Vec::with_capacity(GPU_HEADER_WORDS + self.bytes() / 4);
        out.extend_from_slice(&[self.width, self.height, self.integral.to_bits(), 0]);
        for row in 0..3 {
            let r = self.env_to_world.row(row);
            out.extend_from_slice(&[r.x.to_bits(), r.y.to_bits(), r.z.to_bits(), 0]);
        }
        for a in [&self.func, &self.conditional_cdf, &self.row_integral, &self.marginal_cdf] {
            out.extend(a.iter().map(|v| v.to_bits()));
        }
        out
    }
}
