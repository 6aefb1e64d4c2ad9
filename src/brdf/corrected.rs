//! The corrected models, mirroring `glsl/include/brdf_corrected.glsl` function for
//! function: glTF 2.0's BRDF (standard) and the Frostbite-renormalized Disney diffuse
//! over GGX (frostbite). Re-exported by `brdf`, so they are called as before.
#![allow(non_snake_case)]

use super::*;
use glam::DVec3;

// ------------------------------------------------------------------ glTF 2.0
// The spec's Appendix B, part for part (see the GLSL):
// material = mix(fresnel_mix(1.5, diffuse_brdf(c), specular_brdf(a)),
//                conductor_fresnel(c, specular_brdf(a)), metallic).

/// ((ior - 1) / (ior + 1))^2.
pub fn f0_from_ior(ior: f64) -> f64 {
    let r = (ior - 1.0) / (ior + 1.0);
    r * r
}

/// V * D: GGX times the height-correlated Smith visibility; clamped to fp32's
/// largest value as the shader clamps (never reached in f64 by real inputs).
pub fn specular_brdf(NoH: f64, oneMinusNoHSquared: f64, NoV: f64, NoL: f64, a: f64) -> f64 {
    let D = D_GGX(NoH, oneMinusNoHSquared, a);
    let Vis = V_SmithGGXCorrelated(NoV, NoL, a);
    (D * Vis).min(f32::MAX as f64)
}

/// Lambert: color / pi.
pub fn diffuse_brdf(color: DVec3) -> DVec3 {
    color * Fd_Lambert()
}

/// The dielectric: mix(base, layer, F_Schlick(f0_from_ior(ior), VoH)).
pub fn fresnel_mix(ior: f64, base: DVec3, layer: DVec3, VoH: f64) -> DVec3 {
    let fr = F_Schlick(f0_from_ior(ior), VoH);
    glsl_mix3(base, layer, fr)
}

/// The metal: bsdf * F_Schlick3(f0, VoH).
pub fn conductor_fresnel(f0: DVec3, bsdf: DVec3, VoH: f64) -> DVec3 {
    bsdf * F_Schlick3(f0, VoH)
}

/// KHR_materials_ior / _specular's dielectric: f0 = min(f0_from_ior(ior) specularColor, 1)
/// specularWeight, f90 = specularWeight, mixed per channel.
pub fn fresnel_mix_specular(ior: f64, specularColor: DVec3, specularWeight: f64, base: DVec3, layer: DVec3, VoH: f64) -> DVec3 {
    let f0 = (DVec3::splat(f0_from_ior(ior)) * specularColor).min(DVec3::ONE) * specularWeight;
    let fr = f0 + (DVec3::splat(specularWeight) - f0) * pow5(1.0 - VoH);
    base * (DVec3::ONE - fr) + layer * fr
}

/// brdf.glsl's GgxGeometry: what every GGX model derives from unit n, l, v and the
/// material, with the corrected models' clamps.
pub struct GgxGeometry {
    pub baseColor: DVec3,
    pub metal: f64,
    pub roughness: f64,
    pub a: f64,
    pub NoL: f64,
    pub NoV: f64,
    pub NoH: f64,
    pub VoH: f64,
    pub LoH: f64,
    pub oneMinusNoHSquared: f64,
}

pub fn ggx_geometry(n: DVec3, l: DVec3, v: DVec3, albedo: DVec3, metallic: f64, smoothness: f64) -> GgxGeometry {
    let roughness = (1.0 - brdf_saturate(smoothness)).max(MIN_PERCEPTUAL_ROUGHNESS);
    let h = brdf_safe_normalize(l + v);
    let NxH = n.cross(h);
    GgxGeometry {
        baseColor: saturate3(albedo),
        metal: brdf_saturate(metallic),
        roughness,
        a: roughness * roughness,
        NoL: brdf_saturate(n.dot(l)).max(MIN_N_DOT_V),
        NoV: brdf_saturate(n.dot(v)).max(MIN_N_DOT_V),
        NoH: brdf_saturate(n.dot(h)),
        VoH: brdf_saturate(v.dot(h)),
        LoH: brdf_saturate(l.dot(h)),
        oneMinusNoHSquared: if h.dot(h) > 0.0 { NxH.dot(NxH) } else { 1.0 },
    }
}

/// BRDF_Standard with the dielectric of fresnel_mix_specular.
#[allow(clippy::too_many_arguments)]
pub fn BRDF_Standard_dielectric(n: DVec3, l: DVec3, v: DVec3, albedo: DVec3, metallic: f64, smoothness: f64, ior: f64, specularColor: DVec3, specularWeight: f64) -> DVec3 {
    let GgxGeometry { baseColor, metal, a, NoL, NoV, NoH, VoH, oneMinusNoHSquared, .. } = ggx_geometry(n, l, v, albedo, metallic, smoothness);
    let specular = DVec3::splat(specular_brdf(NoH, oneMinusNoHSquared, NoV, NoL, a));
    let dielectric = fresnel_mix_specular(ior, specularColor, specularWeight, diffuse_brdf(baseColor), specular, VoH);
    let metalBrdf = conductor_fresnel(baseColor, specular, VoH);
    glsl_mix3(dielectric, metalBrdf, metal)
}

/// GLSL's mix(x, y, a) = x (1 - a) + y a.
pub fn glsl_mix3(x: DVec3, y: DVec3, a: f64) -> DVec3 {
    x * (1.0 - a) + y * a
}

/// standard's two lobes (diffuse, specular), no cosine; unit n, l, v. The diffuse
/// is (1 - metallic) (1 - F) c / pi, the specular the rest; their sum is the GLSL's
/// BRDF_Standard up to rounding (the GLSL mixes the two materials, not the lobes).
pub fn BRDF_Standard_lobes(
    n: DVec3,
    l: DVec3,
    v: DVec3,
    albedo: DVec3,
    metallic: f64,
    smoothness: f64,
) -> (DVec3, DVec3) {
    let GgxGeometry { baseColor, metal, a, NoL, NoV, NoH, VoH, oneMinusNoHSquared, .. } = ggx_geometry(n, l, v, albedo, metallic, smoothness);

    let specular = DVec3::splat(specular_brdf(NoH, oneMinusNoHSquared, NoV, NoL, a));
    let fr = F_Schlick(f0_from_ior(DIELECTRIC_IOR), VoH);
    let diffuse = diffuse_brdf(baseColor) * ((1.0 - fr) * (1.0 - metal));
    let spec = specular * (fr * (1.0 - metal)) + conductor_fresnel(baseColor, specular, VoH) * metal;
    (diffuse, spec)
}

/// The glTF 2.0 BRDF f(l, v), no cosine; unit n, l, v: the GLSL's BRDF_Standard in
/// its operation order.
pub fn BRDF_Standard(
    n: DVec3,
    l: DVec3,
    v: DVec3,
    albedo: DVec3,
    metallic: f64,
    smoothness: f64,
) -> DVec3 {
    let GgxGeometry { baseColor, metal, a, NoL, NoV, NoH, VoH, oneMinusNoHSquared, .. } = ggx_geometry(n, l, v, albedo, metallic, smoothness);

    let specular = DVec3::splat(specular_brdf(NoH, oneMinusNoHSquared, NoV, NoL, a));
    let dielectric = fresnel_mix(DIELECTRIC_IOR, diffuse_brdf(baseColor), specular, VoH);
    let metalBrdf = conductor_fresnel(baseColor, specular, VoH);
    glsl_mix3(dielectric, metalBrdf, metal)
}

/// standard: BRDF_Standard * lightColor * N.L.
pub fn shade_standard(s: &Surface, L: DVec3, lightColor: DVec3) -> DVec3 {
    let n = brdf_safe_normalize(s.N);
    let l = brdf_safe_normalize(L);
    let v = brdf_safe_normalize(s.V);
    let NoL = brdf_saturate(n.dot(l));
    if NoL <= 0.0 {
        return DVec3::ZERO;
    }
    let f = BRDF_Standard(n, l, v, s.albedo, s.metallic, s.smoothness);
    f * lightColor * NoL
}

/// The BRDF (no cosine, unit vectors) of standard or frostbite; zero for the book's
/// models, which have no such form.
pub fn brdf_corrected(
    model: ShadingModel,
    n: DVec3,
    l: DVec3,
    v: DVec3,
    albedo: DVec3,
    metallic: f64,
    smoothness: f64,
) -> DVec3 {
    match model {
        ShadingModel::Standard => BRDF_Standard(n, l, v, albedo, metallic, smoothness),
        ShadingModel::Frostbite => BRDF_Frostbite(n, l, v, albedo, metallic, smoothness),
        _ => DVec3::ZERO,
    }
}

/// The (diffuse, specular) lobes of standard or frostbite.
pub fn brdf_corrected_lobes(
    model: ShadingModel,
    n: DVec3,
    l: DVec3,
    v: DVec3,
    albedo: DVec3,
    metallic: f64,
    smoothness: f64,
) -> (DVec3, DVec3) {
    match model {
        ShadingModel::Frostbite => BRDF_Frostbite_lobes(n, l, v, albedo, metallic, smoothness),
        _ => BRDF_Standard_lobes(n, l, v, albedo, metallic, smoothness),
    }
}

// ------------------------------------------------------------------ frostbite

/// frostbite's two lobes (diffuse, specular), no cosine; unit n, l, v.
pub fn BRDF_Frostbite_lobes(
    n: DVec3,
    l: DVec3,
    v: DVec3,
    albedo: DVec3,
    metallic: f64,
    smoothness: f64,
) -> (DVec3, DVec3) {
    let GgxGeometry { baseColor, metal, roughness, a, NoL, NoV, NoH, LoH, oneMinusNoHSquared, .. } = ggx_geometry(n, l, v, albedo, metallic, smoothness);
    let f0 = brdf_lerp3(DVec3::splat(DIELECTRIC_F0), baseColor, metal);
    let diffuseColor = baseColor * (1.0 - metal);

    let D = D_GGX(NoH, oneMinusNoHSquared, a);
    let Vis = V_SmithGGXCorrelated(NoV, NoL, a);
    let F = F_Schlick3(f0, LoH);
    let Fr = (D * Vis) * F;
    let mut Fd = diffuseColor * (Fd_DisneyFrostbite(NoL, NoV, LoH, roughness) * Fd_Lambert());
    // Energy coupling, symmetric in l and v (see the GLSL).
    Fd *= (DVec3::ONE - F_Schlick3(f0, NoL)) * (DVec3::ONE - F_Schlick3(f0, NoV));
    (Fd, Fr)
}

/// frostbite's BRDF f(l, v), no cosine; unit n, l, v.
pub fn BRDF_Frostbite(
    n: DVec3,
    l: DVec3,
    v: DVec3,
    albedo: DVec3,
    metallic: f64,
    smoothness: f64,
) -> DVec3 {
    let (Fd, Fr) = BRDF_Frostbite_lobes(n, l, v, albedo, metallic, smoothness);
    Fd + Fr
}

/// frostbite: BRDF_Frostbite * lightColor * N.L.
pub fn shade_frostbite(s: &Surface, L: DVec3, lightColor: DVec3) -> DVec3 {
    let n = brdf_safe_normalize(s.N);
    let l = brdf_safe_normalize(L);
    let v = brdf_safe_normalize(s.V);
    let NoL = brdf_saturate(n.dot(l));
    if NoL <= 0.0 {
        // brdf_saturate never returns NaN, so this is the GLSL's !(NoL > 0.0).
        return DVec3::ZERO;
    }
    let f = BRDF_Frostbite(n, l, v, s.albedo, s.metallic, s.smoothness);
    f * lightColor * NoL
}

// ------------------------------------------------------------------ KHR_materials_anisotropy
// brdf_corrected.glsl's anisotropic lobe, function for function.

/// GGX with roughness `at` along T and `ab` along B: a2 w2^2 / pi, a2 = at ab,
/// w2 = a2 / |(ab T.H, at B.H, a2 N.H)|^2.
pub fn D_GGX_anisotropic(NoH: f64, ToH: f64, BoH: f64, at: f64, ab: f64) -> f64 {
    let a2 = at * ab;
    let f = DVec3::new(ab * ToH, at * BoH, a2 * NoH);
    let w2 = a2 / f.length_squared().max(1e-30);
    a2 * w2 * w2 / BRDF_PI
}

/// Its height-correlated Smith visibility: 1 / (2 (N.L |(at T.V, ab B.V, N.V)| + N.V |(at T.L, ab B.L, N.L)|)).
#[allow(clippy::too_many_arguments)] // the GLSL's signature
pub fn V_GGX_anisotropic(NoL: f64, NoV: f64, ToV: f64, BoV: f64, ToL: f64, BoL: f64, at: f64, ab: f64) -> f64 {
    let lv = NoL * DVec3::new(at * ToV, ab * BoV, NoV).length();
    let ll = NoV * DVec3::new(at * ToL, ab * BoL, NoL).length();
    0.5 / (lv + ll).max(BRDF_MIN_DIVISOR)
}

/// The anisotropic specular lobe D V for unit n, l, v, direction t (in the plane of
/// n), strength and perceptual roughness (clamped as the models clamp it): at =
/// mix(a, 1, strength^2), ab = a.
pub fn anisotropic_specular(n: DVec3, l: DVec3, v: DVec3, t: DVec3, strength: f64, roughness: f64) -> f64 {
    let r = roughness.clamp(MIN_PERCEPTUAL_ROUGHNESS, 1.0);
    let a = r * r;
    let at = a + (1.0 - a) * strength * strength;
    let b = n.cross(t);
    let h = brdf_safe_normalize(l + v);
    let NoL = brdf_saturate(n.dot(l)).max(MIN_N_DOT_V);
    let NoV = brdf_saturate(n.dot(v)).max(MIN_N_DOT_V);
    D_GGX_anisotropic(brdf_saturate(n.dot(h)), t.dot(h), b.dot(h), at, a) * V_GGX_anisotropic(NoL, NoV, t.dot(v), b.dot(v), t.dot(l), b.dot(l), at, a)
}

#[cfg(test)]
mod anisotropy_tests {
    use super::*;
    use crate::brdf::quadrature::hemisphere_quadrature;

    #[test]
    fn anisotropic_ggx_is_the_isotropic_one_at_equal_roughnesses() {
        let n = DVec3::Z;
        let t = DVec3::X;
        for a in [0.002f64, 0.1, 0.5, 1.0] {
            for &(hx, hy) in &[(0.0, 0.0), (0.3, 0.1), (-0.5, 0.6), (0.9, -0.2)] {
                let h = DVec3::new(hx, hy, (1.0f64 - hx * hx - hy * hy).max(0.0).sqrt()).normalize();
                let iso = D_GGX(h.z, 1.0 - h.z * h.z, a);
                let an = D_GGX_anisotropic(h.z, t.dot(h), n.cross(t).dot(h), a, a);
                assert!((an - iso).abs() <= 1e-9 * iso.max(1.0), "a {a} h {h}: {an} vs {iso}");
            }
            for (nol, nov) in [(0.2f64, 0.9f64), (0.7, 0.7), (1.0, 0.05)] {
                let (sl, sv) = ((1.0 - nol * nol).sqrt(), (1.0 - nov * nov).sqrt());
                // Any split of each sine between T and B: the isotropic lobe has no axis.
                let an = V_GGX_anisotropic(nol, nov, sv * 0.6, sv * 0.8, sl, 0.0, a, a);
                let iso = V_SmithGGXCorrelated(nov, nol, a);
                assert!((an - iso).abs() <= 1e-9 * iso, "a {a}: {an} vs {iso}");
            }
        }
    }

    #[test]
    fn anisotropic_ggx_is_a_distribution_of_normals_and_its_lobe_loses_energy_not_gains() {
        // The projected normal density integrates to 1 over the hemisphere of H, for
        // every pair of roughnesses; and the white lobe D V N.L over L reflects at most 1,
        // between what the isotropic lobes at the two roughnesses reflect.
        let quad = hemisphere_quadrature(256, 512);
        for (at, ab) in [(0.3f64, 0.3f64), (0.6, 0.2), (1.0, 0.1), (0.25, 0.05)] {
            let total: f64 = quad.iter().map(|&(h, w)| D_GGX_anisotropic(h.z, h.x, h.y, at, ab) * h.z * w).sum();
            assert!((total - 1.0).abs() < 2e-3, "at {at} ab {ab}: the distribution integrates to {total}");
        }
        let n = DVec3::Z;
        let v = DVec3::new(0.6, 0.0, 0.8);
        let energy = |strength: f64, roughness: f64, t: DVec3| -> f64 { quad.iter().map(|&(l, w)| anisotropic_specular(n, l, v, t, strength, roughness) * l.z * w).sum() };
        for r in [0.3f64, 0.6] {
            let iso = energy(0.0, r, DVec3::X);
            let full_rough = energy(0.0, 1.0, DVec3::X);
            for t in [DVec3::X, DVec3::Y] {
                let e = energy(0.7, r, t);
                assert!(e <= 1.0 + 1e-3, "roughness {r}: the lobe reflects {e}");
                assert!(e <= iso + 1e-3 && e >= full_rough - 1e-3, "roughness {r} t {t}: {e} outside [{full_rough}, {iso}]");
            }
        }
    }
}
