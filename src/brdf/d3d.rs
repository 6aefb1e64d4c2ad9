//! A literal reading of the samples' HLSL under Direct3D semantics, in f64, with
//! no guards: the ground truth that the guarded port (the parent module, and
//! brdf.glsl) must equal wherever this is finite.
//!
//! Direct3D semantics that differ from plain IEEE code (and from GLSL, where
//! these are undefined): `max`/`min` return the non-NaN operand (IEEE 754-2008
//! maxNum/minNum, which is what Rust's `f64::max`/`f64::min` do), so
//! `saturate(NaN) = 0` and `max(NaN, 0) = 0`; `normalize(0)` is
//! `0 * rsqrt(0) = NaN`; `x / 0` is ±Inf and `0 / 0` NaN; `pow(x, 5)` for x >= 0
//! is finite; `lerp(x, y, s) = x + s (y - x)`.
//!
//! Function names follow the HLSL (Beckmann, SpcFresnel, CookTorranceSpecular,
//! CalcDiffuseFromFresnel); the corrected model, which has no HLSL, is read as
//! its formulas with D3D semantics and no guards.
#![allow(non_snake_case)]

use super::{ShadingModel, Surface};
use glam::DVec3;

/// The samples' `static const float PI = 3.1415926f`.
const PI: f64 = super::BOOK_PI;

/// D3D `max`: the non-NaN operand.
pub fn max(a: f64, b: f64) -> f64 {
    a.max(b)
}

/// D3D `min`: the non-NaN operand.
pub fn min(a: f64, b: f64) -> f64 {
    a.min(b)
}

/// D3D `saturate`: `min(max(x, 0), 1)`, NaN -> 0.
pub fn saturate(x: f64) -> f64 {
    min(max(x, 0.0), 1.0)
}

/// D3D `normalize`: `v * rsqrt(dot(v, v))`, NaN for a zero vector.
pub fn normalize(v: DVec3) -> DVec3 {
    v * (1.0 / v.dot(v).sqrt())
}

/// D3D `lerp`.
pub fn lerp(x: f64, y: f64, s: f64) -> f64 {
    x + s * (y - x)
}

/// D3D `lerp` on vectors.
pub fn lerp3(x: DVec3, y: DVec3, s: f64) -> DVec3 {
    x + s * (y - x)
}

/// The samples' Beckmann(m, t).
pub fn Beckmann(m: f64, t: f64) -> f64 {
    let t2 = t * t;
    let t4 = t * t * t * t;
    let m2 = m * m;
    let mut D = 1.0 / (4.0 * m2 * t4);
    D *= ((-1.0 / m2) * (1.0 - t2) / t2).exp();
    D
}

/// The samples' SpcFresnel(f0, u) (Schlick).
pub fn SpcFresnel(f0: f64, u: f64) -> f64 {
    f0 + (1.0 - f0) * (1.0 - u).powf(5.0)
}

/// The samples' CookTorranceSpecular(L, V, N, metallic); they pass smoothness.
pub fn CookTorranceSpecular(L: DVec3, V: DVec3, N: DVec3, metallic: f64) -> f64 {
    let microfacet = 0.76;
    let f0 = metallic;
    let H = normalize(L + V);
    let NdotH = saturate(N.dot(H));
    let VdotH = saturate(V.dot(H));
    let NdotL = saturate(N.dot(L));
    let NdotV = saturate(N.dot(V));
    let D = Beckmann(microfacet, NdotH);
    let F = SpcFresnel(f0, VdotH);
    let G = min(
        1.0,
        min(2.0 * NdotH * NdotV / VdotH, 2.0 * NdotH * NdotL / VdotH),
    );
    let m = PI * NdotV * NdotH;
    max(F * D * G / m, 0.0)
}

/// Sample_07_02's CalcDiffuseFromFresnel.
pub fn CalcDiffuseFromFresnel_07_02(N: DVec3, L: DVec3, V: DVec3) -> f64 {
    let dotNL = saturate(N.dot(L));
    let dotNV = saturate(N.dot(V));
    dotNL * dotNV
}

/// Disney diffuse with the Frostbite renormalization, as Sample_07_03 writes
/// it (its roughness is 0.5; the corrected model passes its own).
pub fn DisneyFrostbite(dotNL: f64, dotNV: f64, dotLH: f64, roughness: f64) -> f64 {
    let energyBias = lerp(0.0, 0.5, roughness);
    let energyFactor = lerp(1.0, 1.0 / 1.51, roughness);
    let Fd90 = energyBias + 2.0 * dotLH * dotLH * roughness;
    let FL = 1.0 + (Fd90 - 1.0) * (1.0 - dotNL).powf(5.0);
    let FV = 1.0 + (Fd90 - 1.0) * (1.0 - dotNV).powf(5.0);
    FL * FV * energyFactor
}

/// Sample_07_03's CalcDiffuseFromFresnel.
pub fn CalcDiffuseFromFresnel_07_03(N: DVec3, L: DVec3, V: DVec3) -> f64 {
    let H = normalize(L + V);
    let roughness = 0.5;
    let dotLH = saturate(L.dot(H));
    let dotNL = saturate(N.dot(L));
    let dotNV = saturate(N.dot(V));
    DisneyFrostbite(dotNL, dotNV, dotLH, roughness)
}

/// One light of the 07_02/07_03 pixel shader's loop.
fn book_light(s: &Surface, L: DVec3, lightColor: DVec3, diffuseFromFresnel: f64) -> DVec3 {
    let NdotL = saturate(s.N.dot(L));
    let lambertDiffuse = lightColor * NdotL / PI;
    let diffuse = s.albedo * diffuseFromFresnel * lambertDiffuse;
    let mut spec = CookTorranceSpecular(L, s.V, s.N, s.smoothness) * lightColor;
    spec *= lerp3(DVec3::ONE, s.albedo, s.metallic);
    diffuse * (1.0 - s.smoothness) + spec
}

/// The glTF 2.0 BRDF read literally from the spec's Appendix B, no guards
/// (normalize(0) = NaN, no zero-divisor checks, pow for the fifth powers):
/// mix(fresnel_mix(1.5, c / pi, V D), V D (c + (1 - c)(1 - V.H)^5), metallic).
fn standard_light(s: &Surface, L: DVec3, lightColor: DVec3) -> DVec3 {
    let n = normalize(s.N);
    let l = normalize(L);
    let v = normalize(s.V);
    let NoL_raw = saturate(n.dot(l));
    if NoL_raw <= 0.0 {
        return DVec3::ZERO;
    }
    let sat3 = |c: DVec3| DVec3::new(saturate(c.x), saturate(c.y), saturate(c.z));
    let c = sat3(s.albedo);
    let metallic = saturate(s.metallic);
    let roughness = max(1.0 - saturate(s.smoothness), super::MIN_PERCEPTUAL_ROUGHNESS);
    let alpha = roughness * roughness;
    let NoL = max(saturate(n.dot(l)), 1e-4);
    let NoV = max(saturate(n.dot(v)), 1e-4);
    let h = normalize(l + v);
    let NoH = saturate(n.dot(h));
    let VoH = saturate(v.dot(h));
    // D = alpha^2 / (pi ((N.H)^2 (alpha^2 - 1) + 1)^2), the denominator's
    // 1 - (N.H)^2 taken as |N x H|^2 as the port does (the same number, without
    // the cancellation near N.H = 1).
    let NxH = n.cross(h);
    let k = alpha / (NxH.dot(NxH) + (NoH * alpha) * (NoH * alpha));
    let D = k * k / std::f64::consts::PI;
    let a2 = alpha * alpha;
    let Vis = 0.5 / (NoL * (NoV * NoV * (1.0 - a2) + a2).sqrt() + NoV * (NoL * NoL * (1.0 - a2) + a2).sqrt());
    let specular = DVec3::splat(Vis * D);
    let f0 = ((1.5f64 - 1.0) / (1.5 + 1.0)).powf(2.0);
    let fr = f0 + (1.0 - f0) * (1.0 - VoH).powf(5.0);
    let dielectric = (c / std::f64::consts::PI) * (1.0 - fr) + specular * fr;
    let metal = specular * (c + (DVec3::ONE - c) * (1.0 - VoH).powf(5.0));
    (dielectric * (1.0 - metallic) + metal * metallic) * lightColor * NoL_raw
}

/// frostbite read literally: same formulas as the guarded one, no
/// guards (normalize(0) = NaN, no zero-divisor checks).
fn frostbite_light(s: &Surface, L: DVec3, lightColor: DVec3) -> DVec3 {
    let n = normalize(s.N);
    let l = normalize(L);
    let v = normalize(s.V);
    let NoL_raw = saturate(n.dot(l));
    if NoL_raw <= 0.0 {
        return DVec3::ZERO;
    }
    let sat3 = |c: DVec3| DVec3::new(saturate(c.x), saturate(c.y), saturate(c.z));
    let baseColor = sat3(s.albedo);
    let metal = saturate(s.metallic);
    let roughness = max(
        1.0 - saturate(s.smoothness),
        super::MIN_PERCEPTUAL_ROUGHNESS,
    );
    let a = roughness * roughness;
    let f0 = lerp3(DVec3::splat(0.04), baseColor, metal);
    let diffuseColor = baseColor * (1.0 - metal);
    let NoL = max(saturate(n.dot(l)), 1e-4);
    let NoV = max(saturate(n.dot(v)), 1e-4);
    let h = normalize(l + v);
    let NoH = saturate(n.dot(h));
    let LoH = saturate(l.dot(h));
    let NxH = n.cross(h);
    let k = a / (NxH.dot(NxH) + (NoH * a) * (NoH * a));
    let D = k * k * (1.0 / std::f64::consts::PI);
    let a2 = a * a;
    let GGXV = NoL * (NoV * NoV * (1.0 - a2) + a2).sqrt();
    let GGXL = NoV * (NoL * NoL * (1.0 - a2) + a2).sqrt();
    let Vis = 0.5 / (GGXV + GGXL);
    let F = f0 + (DVec3::ONE - f0) * (1.0 - LoH).powf(5.0);
    let Fr = (D * Vis) * F;
    let mut Fd =
        diffuseColor * (DisneyFrostbite(NoL, NoV, LoH, roughness) * (1.0 / std::f64::consts::PI));
    let schlick = |c: f64| f0 + (DVec3::ONE - f0) * (1.0 - c).powf(5.0);
    Fd *= (DVec3::ONE - schlick(NoL)) * (DVec3::ONE - schlick(NoV));
    (Fd + Fr) * lightColor * NoL_raw
}

/// One light, literally.
pub fn shade_light(model: ShadingModel, s: &Surface, L: DVec3, lightColor: DVec3) -> DVec3 {
    match model {
        // Sample_07_01: lightColor * saturate(dot(N, L)) / PI, times the albedo.
        ShadingModel::Lambert => s.albedo * (lightColor * saturate(s.N.dot(L)) / PI),
        ShadingModel::Simple => {
            book_light(s, L, lightColor, CalcDiffuseFromFresnel_07_02(s.N, L, s.V))
        }
        ShadingModel::Disney => {
            book_light(s, L, lightColor, CalcDiffuseFromFresnel_07_03(s.N, L, s.V))
        }
        ShadingModel::Standard => standard_light(s, L, lightColor),
        ShadingModel::Frostbite => frostbite_light(s, L, lightColor),
    }
}
