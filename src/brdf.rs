//! The f64 CPU reference of `glsl/include/brdf.glsl`: every BRDF term and the
//! five shading models, function for function with the same names, so that the
//! GPU's fp32 output can be checked against it.
//!
//! * The guarded functions here compute what the GLSL computes, in f64: the same
//!   operations in the same order, the same guard constants.
//! * [`d3d`] is a literal reading of the book's HLSL under Direct3D semantics
//!   (IEEE division, `max`/`min`/`saturate` that drop NaN), the ground truth the
//!   guarded port must equal wherever it is finite.
//! * [`quadrature`] integrates the models over the hemisphere (directional
//!   albedo) with nodes that double as directional lights for the GPU test.
//!
//! The measured energy and reciprocity of each model are in `docs/energy.md`.
#![allow(non_snake_case)]

pub mod corrected;
pub mod d3d;
pub mod ibl;
pub mod quadrature;
#[cfg(test)]
mod tests;

pub use corrected::*;
pub use quadrature::{directional_albedo, gauss_legendre, hemisphere_quadrature};

use glam::DVec3;
use std::fmt;
use std::str::FromStr;

// ------------------------------------------------------------------ constants
// Each one is the GLSL constant of the same name; the reasons are given there
// and repeated briefly here.

/// pi (the GLSL has it to float precision).
pub const BRDF_PI: f64 = std::f64::consts::PI;
/// The samples' literal `3.1415926f`, kept in the book models.
#[allow(clippy::approx_constant)] // deliberately the book's truncated pi
pub const BOOK_PI: f64 = 3.1415926;
/// Beckmann roughness fixed by Sample_07_02/03 [quirk].
pub const BOOK_BECKMANN_M: f64 = 0.76;
/// Disney diffuse roughness fixed by Sample_07_03 [quirk].
pub const BOOK_DISNEY_ROUGHNESS: f64 = 0.5;
/// Frostbite (Lagarde & de Rousiers 2014): retro-reflection bias at roughness 1.
pub const FROSTBITE_ENERGY_BIAS_MAX: f64 = 0.5;
/// Frostbite: diffuse scale 1/1.51 at roughness 1 (renormalization).
pub const FROSTBITE_ENERGY_FACTOR_MIN: f64 = 1.0 / 1.51;
/// Burley 2012: Fd90 = bias + 2 roughness cos^2(theta_d).
pub const DISNEY_FD90_SCALE: f64 = 2.0;
/// 4% normal-incidence reflectance of dielectrics (IOR 1.5): frostbite's f0.
pub const DIELECTRIC_F0: f64 = 0.04;
/// glTF 2.0's dielectric index of refraction without KHR_materials_ior (Appendix B).
pub const DIELECTRIC_IOR: f64 = 1.5;
/// Smallest perceptual roughness of the corrected model: keeps D_GGX finite
/// (a delta at 0) with a peak 1/(pi alpha^2) = 7.9e4, and alpha^2 = 4.1e-6 well
/// above fp32's epsilon. Filament's fp32 value.
pub const MIN_PERCEPTUAL_ROUGHNESS: f64 = 0.045;
/// Both cosines of the corrected BRDF are clamped to at least this (Filament's
/// value): keeps V_SmithGGXCorrelated's divisor >= 4e-7 at grazing angles, and
/// the BRDF symmetric.
pub const MIN_N_DOT_V: f64 = 1e-4;
/// Smallest divisor any guarded division accepts: 8 decades above fp32's
/// smallest normal 2^-126 (below which GLSL gives division no precision), so
/// quotients stay under 1e30 and, times a light of 1e6, under fp32's max.
pub const BRDF_MIN_DIVISOR: f64 = 1e-30;
/// exp(-746) is exactly 0 in f64 and f32: D_Beckmann skips exp() beyond it.
pub const BECKMANN_MAX_EXPONENT: f64 = 746.0;

// ------------------------------------------------------------------ interface

/// Which model shades (a specialization constant on the GPU).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum ShadingModel {
    /// Sample_07_01, normalized Lambert.
    #[value(alias = "07_01")]
    Lambert,
    /// Sample_07_02, quirks kept.
    #[value(alias = "07_02")]
    Simple,
    /// Sample_07_03, quirks kept.
    #[value(alias = "07_03")]
    Disney,
    /// The glTF 2.0 reference BRDF (spec Appendix B).
    Standard,
    /// The first corrected model (GGX, Smith, Frostbite-renormalized Disney diffuse
    /// weighted by the Fresnel transmission), kept for its energy table.
    Frostbite,
}

impl ShadingModel {
    /// Every model, in id order.
    pub const ALL: [ShadingModel; 5] = [Self::Lambert, Self::Simple, Self::Disney, Self::Standard, Self::Frostbite];

    /// The models past the book's three: they shade glTF's emission and occlusion
    /// (the GLSL `SHADING_IS_GLTF`), with linear colour by default.
    pub fn is_gltf(self) -> bool {
        matches!(self, Self::Standard | Self::Frostbite)
    }

    /// The value of the GLSL `SHADING_*` define.
    pub fn id(self) -> u32 {
        match self {
            Self::Lambert => 0,
            Self::Simple => 1,
            Self::Disney => 2,
            Self::Standard => 3,
            Self::Frostbite => 4,
        }
    }

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Lambert => "lambert",
            Self::Simple => "simple",
            Self::Disney => "disney",
            Self::Standard => "standard",
            Self::Frostbite => "frostbite",
        }
    }
}

impl fmt::Display for ShadingModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ShadingModel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        crate::parse::value_enum(s)
    }
}

/// The GLSL `Surface`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// Unit shading normal (may be zero/non-unit on bad input: guarded).
    pub N: DVec3,
    /// Unit direction from the surface to the eye.
    pub V: DVec3,
    /// Linear albedo / base colour.
    pub albedo: DVec3,
    /// [0,1] nominally.
    pub metallic: f64,
    /// [0,1] nominally; roughness = 1 - smoothness.
    pub smoothness: f64,
}

/// Radiance contribution of one directional light; `L` points toward the light.
pub fn shade_light(model: ShadingModel, s: &Surface, L: DVec3, light_color: DVec3) -> DVec3 {
    match model {
        ShadingModel::Lambert => shade_lambert(s, L, light_color),
        ShadingModel::Simple => shade_simple(s, L, light_color),
        ShadingModel::Disney => shade_disney(s, L, light_color),
        ShadingModel::Standard => shade_standard(s, L, light_color),
        ShadingModel::Frostbite => shade_frostbite(s, L, light_color),
    }
}

/// The ambient term added once after the light loop (see the GLSL).
pub fn shade_ambient(model: ShadingModel, s: &Surface, ambient: DVec3) -> DVec3 {
    match model {
        ShadingModel::Lambert => DVec3::ZERO,
        ShadingModel::Simple | ShadingModel::Disney => ambient * s.albedo,
        ShadingModel::Standard | ShadingModel::Frostbite => {
            ambient * (saturate3(s.albedo) * (1.0 - brdf_saturate(s.metallic)))
        }
    }
}

/// The cosine each model's shade_light multiplies its BRDF by: saturate(N.L)
/// with N as given for the book models, with N and L normalized for standard and
/// frostbite.
pub fn cosine_factor(model: ShadingModel, s: &Surface, L: DVec3) -> f64 {
    match model {
        ShadingModel::Standard | ShadingModel::Frostbite => {
            brdf_saturate(brdf_safe_normalize(s.N).dot(brdf_safe_normalize(L)))
        }
        _ => brdf_saturate(s.N.dot(L)),
    }
}

/// The effective BRDF f(l, v) = shade_light(L, white) / N.L where N.L > 0, and 0
/// elsewhere (CPU only). For the book models this is what the sample computes
/// divided by the cosine: lambert albedo/pi; simple albedo NoL NoV (1-s)/pi +
/// CT/NoL; disney albedo FL FV k (1-s)/pi + CT/NoL, with CT the sample's
/// F D G / (pi NoV NoH).
pub fn brdf_eval(model: ShadingModel, s: &Surface, L: DVec3) -> DVec3 {
    let c = cosine_factor(model, s, L);
    if c > 0.0 {
        shade_light(model, s, L, DVec3::ONE) / c
    } else {
        DVec3::ZERO
    }
}

// ------------------------------------------------------------------ helpers

/// Direct3D's saturate: NaN -> 0.
pub fn brdf_saturate(x: f64) -> f64 {
    if x > 0.0 {
        x.min(1.0)
    } else {
        0.0
    }
}

/// Direct3D's max(x, 0): NaN -> 0.
pub fn brdf_max0(x: f64) -> f64 {
    if x > 0.0 {
        x
    } else {
        0.0
    }
}

/// Direct3D's lerp, x + s (y - x).
pub fn brdf_lerp(x: f64, y: f64, s: f64) -> f64 {
    x + s * (y - x)
}

/// Direct3D's lerp on vectors.
pub fn brdf_lerp3(x: DVec3, y: DVec3, s: f64) -> DVec3 {
    x + s * (y - x)
}

/// normalize() returning zero for |v|^2 < BRDF_MIN_DIVISOR.
pub fn brdf_safe_normalize(v: DVec3) -> DVec3 {
    let len2 = v.dot(v);
    if len2 >= BRDF_MIN_DIVISOR {
        v * (1.0 / len2.sqrt())
    } else {
        DVec3::ZERO
    }
}

/// x^5 by multiplication.
pub fn pow5(x: f64) -> f64 {
    let x2 = x * x;
    x2 * x2 * x
}

fn saturate3(v: DVec3) -> DVec3 {
    DVec3::new(brdf_saturate(v.x), brdf_saturate(v.y), brdf_saturate(v.z))
}

// ------------------------------------------------------------------ terms

/// Beckmann 1963 in the unnormalized form of Cook & Torrance 1982,
/// exp(-tan^2/m^2) / (4 m^2 cos^4), NoH in [0,1].
pub fn D_Beckmann(NoH: f64, m: f64) -> f64 {
    let t = NoH;
    let t2 = t * t;
    let t4 = t * t * t * t;
    let m2 = m * m;
    if m2 < BRDF_MIN_DIVISOR || t2 < BRDF_MIN_DIVISOR {
        return 0.0;
    }
    if (1.0 - t2) > BECKMANN_MAX_EXPONENT * m2 * t2 {
        return 0.0;
    }
    let denom = 4.0 * m2 * t4;
    if denom < BRDF_MIN_DIVISOR {
        return 0.0;
    }
    let mut D = 1.0 / denom;
    D *= ((-1.0 / m2) * (1.0 - t2) / t2).exp();
    D
}

/// Walter et al. 2007 GGX, with 1 - NoH^2 passed in (|N x H|^2).
pub fn D_GGX(NoH: f64, oneMinusNoHSquared: f64, a: f64) -> f64 {
    let aNoH = NoH * a;
    let d = oneMinusNoHSquared + aNoH * aNoH;
    if d < BRDF_MIN_DIVISOR {
        return 0.0;
    }
    let k = a / d;
    k * k * (1.0 / BRDF_PI)
}

/// Schlick 1994, scalar f0, f90 = 1.
pub fn F_Schlick(f0: f64, VoH: f64) -> f64 {
    f0 + (1.0 - f0) * pow5(1.0 - VoH)
}

/// Schlick 1994, colour f0, f90 = 1.
pub fn F_Schlick3(f0: DVec3, VoH: f64) -> DVec3 {
    f0 + (DVec3::ONE - f0) * pow5(1.0 - VoH)
}

/// Cook & Torrance 1982 V-groove G, min(1, 2 NoH NoV / VoH, 2 NoH NoL / VoH),
/// evaluated without dividing when the quotient is >= 1.
pub fn G_CookTorranceBook(NoH: f64, NoV: f64, NoL: f64, VoH: f64) -> f64 {
    let c = (2.0 * NoH * NoV).min(2.0 * NoH * NoL);
    if c >= VoH {
        return 1.0;
    }
    if VoH < BRDF_MIN_DIVISOR {
        return 0.0;
    }
    c / VoH
}

/// Heitz 2014 height-correlated Smith GGX, as visibility G2 / (4 NoL NoV); 0 for a
/// direction below the horizon (where the two products of mixed sign would cancel).
pub fn V_SmithGGXCorrelated(NoV: f64, NoL: f64, a: f64) -> f64 {
    if !(NoV > 0.0 && NoL > 0.0) {
        return 0.0;
    }
    let a2 = a * a;
    let GGXV = NoL * (NoV * NoV * (1.0 - a2) + a2).sqrt();
    let GGXL = NoV * (NoL * NoL * (1.0 - a2) + a2).sqrt();
    let d = GGXV + GGXL;
    if d < BRDF_MIN_DIVISOR {
        return 0.0;
    }
    0.5 / d
}

/// Lambert: 1/pi.
pub fn Fd_Lambert() -> f64 {
    1.0 / BRDF_PI
}

/// Sample_07_02's diffuseFromFresnel: NoL * NoV (both saturated).
pub fn Fd_SimpleFresnel(NoL: f64, NoV: f64) -> f64 {
    NoL * NoV
}

/// Burley 2012 diffuse with the Frostbite renormalization (Lagarde & de
/// Rousiers 2014); without 1/pi, energy factor included.
pub fn Fd_DisneyFrostbite(NoL: f64, NoV: f64, LoH: f64, roughness: f64) -> f64 {
    let energyBias = brdf_lerp(0.0, FROSTBITE_ENERGY_BIAS_MAX, roughness);
    let energyFactor = brdf_lerp(1.0, FROSTBITE_ENERGY_FACTOR_MIN, roughness);
    let Fd90 = energyBias + DISNEY_FD90_SCALE * LoH * LoH * roughness;
    let FL = 1.0 + (Fd90 - 1.0) * pow5(1.0 - NoL);
    let FV = 1.0 + (Fd90 - 1.0) * pow5(1.0 - NoV);
    FL * FV * energyFactor
}

/// The samples' CookTorranceSpecular: max(F D G / (pi NoV NoH), 0), m = 0.76.
pub fn CookTorrance_Book(L: DVec3, V: DVec3, N: DVec3, f0: f64) -> f64 {
    let H = brdf_safe_normalize(L + V);
    let NoH = brdf_saturate(N.dot(H));
    let VoH = brdf_saturate(V.dot(H));
    let NoL = brdf_saturate(N.dot(L));
    let NoV = brdf_saturate(N.dot(V));
    let D = D_Beckmann(NoH, BOOK_BECKMANN_M);
    let F = F_Schlick(f0, VoH);
    let G = G_CookTorranceBook(NoH, NoV, NoL, VoH);
    let m = BOOK_PI * NoV * NoH;
    if m < BRDF_MIN_DIVISOR {
        return 0.0;
    }
    brdf_max0(F * D * G / m)
}

// ------------------------------------------------------------------ models

/// Sample_07_01.
pub fn shade_lambert(s: &Surface, L: DVec3, lightColor: DVec3) -> DVec3 {
    let NoL = brdf_saturate(s.N.dot(L));
    s.albedo * (lightColor * NoL / BOOK_PI)
}

/// The body shared by Sample_07_02 and 07_03.
pub fn shade_book(s: &Surface, L: DVec3, lightColor: DVec3, diffuseFromFresnel: f64) -> DVec3 {
    let NoL = brdf_saturate(s.N.dot(L));
    let lambert = lightColor * NoL / BOOK_PI;
    let diffuse = s.albedo * diffuseFromFresnel * lambert;
    let mut spec = CookTorrance_Book(L, s.V, s.N, s.smoothness) * lightColor;
    spec *= brdf_lerp3(DVec3::ONE, s.albedo, s.metallic);
    diffuse * (1.0 - s.smoothness) + spec
}

/// Sample_07_02.
pub fn shade_simple(s: &Surface, L: DVec3, lightColor: DVec3) -> DVec3 {
    let NoL = brdf_saturate(s.N.dot(L));
    let NoV = brdf_saturate(s.N.dot(s.V));
    shade_book(s, L, lightColor, Fd_SimpleFresnel(NoL, NoV))
}

/// Sample_07_03.
pub fn shade_disney(s: &Surface, L: DVec3, lightColor: DVec3) -> DVec3 {
    let H = brdf_safe_normalize(L + s.V);
    let LoH = brdf_saturate(L.dot(H));
    let NoL = brdf_saturate(s.N.dot(L));
    let NoV = brdf_saturate(s.N.dot(s.V));
    let dff = Fd_DisneyFrostbite(NoL, NoV, LoH, BOOK_DISNEY_ROUGHNESS);
    shade_book(s, L, lightColor, dff)
}
