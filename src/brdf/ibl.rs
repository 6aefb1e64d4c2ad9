//! The f64 mirror of brdf.glsl's environment terms (ibl_fss_ess, ibl_fms_ems,
//! ibl_standard), function for function.


use glam::DVec3;

/// Single-scatter directional albedo of the specular lobe for `f0` and `f90` from the
/// split-sum table's two terms.
pub fn ibl_fss_ess(f0: DVec3, f90: f64, dfg: (f64, f64)) -> DVec3 {
    f0 * dfg.0 + DVec3::splat(f90 * dfg.1)
}

/// brdf.glsl's IBL_MS_MIN_DIVISOR.
pub const IBL_MS_MIN_DIVISOR: f64 = 1e-4;

/// Fdez-Aguera 2019's multiple-scattering term (eq. 15-18), E_ms clamped to [0, 1].
pub fn ibl_fms_ems(f0: DVec3, f90: f64, dfg: (f64, f64)) -> DVec3 {
    let fss_ess = ibl_fss_ess(f0, f90, dfg);
    let ems = (1.0 - (dfg.0 + dfg.1)).clamp(0.0, 1.0);
    let favg = f0 + (DVec3::splat(f90) - f0) / 21.0;
    fss_ess * favg * ems / (DVec3::ONE - favg * ems).max(DVec3::splat(IBL_MS_MIN_DIVISOR))
}

/// The environment's light on the glTF BRDF: dielectric (diffuse and specular mixed by the
/// Fresnel-weighted albedo) and metal, mixed by metallic.
pub fn ibl_standard(albedo: DVec3, metallic: f64, diffuse_light: DVec3, spec_light: DVec3, dfg: (f64, f64), multiscatter: bool) -> DVec3 {
    ibl_standard_dielectric(albedo, metallic, DVec3::splat(super::f0_from_ior(super::DIELECTRIC_IOR)), 1.0, diffuse_light, spec_light, dfg, multiscatter)
}

/// ibl_standard with the dielectric's Fresnel f0, f90 (KHR_materials_ior / _specular).
#[allow(clippy::too_many_arguments)]
pub fn ibl_standard_dielectric(albedo: DVec3, metallic: f64, f0d: DVec3, f90d: f64, diffuse_light: DVec3, spec_light: DVec3, dfg: (f64, f64), multiscatter: bool) -> DVec3 {
    let base = albedo.clamp(DVec3::ZERO, DVec3::ONE);
    let metal = metallic.clamp(0.0, 1.0);
    let ms = |f0: DVec3, f90: f64| if multiscatter { ibl_fms_ems(f0, f90, dfg) } else { DVec3::ZERO };
    let kd = ibl_fss_ess(f0d, f90d, dfg) + ms(f0d, f90d);
    let km = ibl_fss_ess(base, 1.0, dfg) + ms(base, 1.0);
    let dielectric = diffuse_light * base * (DVec3::ONE - kd) + spec_light * kd;
    let metal_light = spec_light * km;
    dielectric + metal * (metal_light - dielectric)
}

/// brdf.glsl's IBL_MIN_E_SS.
pub const IBL_MIN_E_SS: f64 = 1e-2;

/// brdf.glsl's standard_ms_extra: the radiance (unit light, times N·L) that multi-scatter
/// compensation adds to shade_standard for light direction `l`, with `ess` the white
/// conductor's single-scatter albedo at the pixel's N·V and roughness.
pub fn standard_ms_extra(s: &super::Surface, l: DVec3, f0d: DVec3, f90d: f64, ess: f64) -> DVec3 {
    use super::brdf_safe_normalize;
    standard_ms_extra_lv(brdf_safe_normalize(s.N), brdf_safe_normalize(l), brdf_safe_normalize(s.V), s.albedo, s.metallic, s.smoothness, f0d, f90d, ess)
}

/// standard_ms_extra for n, l, v taken as given (the probe's rounding spread scales them).
#[allow(clippy::too_many_arguments)]
pub fn standard_ms_extra_lv(n: DVec3, l: DVec3, v: DVec3, albedo: DVec3, metallic: f64, smoothness: f64, f0d: DVec3, f90d: f64, ess: f64) -> DVec3 {
    use super::*;
    let nol = brdf_saturate(n.dot(l));
    if !(nol > 0.0) {
        return DVec3::ZERO;
    }
    let g = ggx_geometry(n, l, v, albedo, metallic, smoothness);
    let (base, metal, voh) = (g.baseColor, g.metal, g.VoH);
    let spec = specular_brdf(g.NoH, g.oneMinusNoHSquared, g.NoV, g.NoL, g.a);
    let fc = pow5(1.0 - voh);
    let fr_d = f0d + (DVec3::splat(f90d) - f0d) * fc;
    let fr_m = base + (DVec3::ONE - base) * fc;
    let inv = 1.0 / ess.max(IBL_MIN_E_SS) - 1.0;
    spec * ((1.0 - metal) * fr_d * (f0d * inv) + metal * fr_m * (base * inv)) * nol
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Any table entry with A + B <= 1: a white conductor under a uniform environment
    /// reflects exactly all of it with compensation, and E_ss = A + B without.
    #[test]
    fn white_furnace_is_one_with_compensation() {
        for &(a, b) in &[(0.9, 0.05), (0.5, 0.1), (0.2, 0.05), (0.95, 0.04)] {
            let with = ibl_standard(DVec3::ONE, 1.0, DVec3::ONE, DVec3::ONE, (a, b), true);
            let without = ibl_standard(DVec3::ONE, 1.0, DVec3::ONE, DVec3::ONE, (a, b), false);
            assert!((with - DVec3::ONE).abs().max_element() < 1e-12, "{with:?}");
            assert!((without - DVec3::splat(a + b)).abs().max_element() < 1e-12);
        }
    }

    /// A white dielectric under a uniform environment conserves energy exactly (the
    /// diffuse gets what the specular does not take), with or without compensation.
    #[test]
    fn white_dielectric_furnace_is_one() {
        for ms in [false, true] {
            let v = ibl_standard(DVec3::ONE, 0.0, DVec3::ONE, DVec3::ONE, (0.6, 0.1), ms);
            assert!((v - DVec3::ONE).abs().max_element() < 1e-12, "{v:?}");
        }
    }

    /// The spec's linear mix by metallic.
    #[test]
    fn metallic_mixes_linearly() {
        let (d, s, t) = (DVec3::new(0.3, 0.5, 0.7), DVec3::new(1.5, 1.0, 0.5), (0.7, 0.08));
        let a = DVec3::new(0.8, 0.4, 0.2);
        let m0 = ibl_standard(a, 0.0, d, s, t, true);
        let m1 = ibl_standard(a, 1.0, d, s, t, true);
        let mh = ibl_standard(a, 0.3, d, s, t, true);
        assert!((mh - (m0 * 0.7 + m1 * 0.3)).abs().max_element() < 1e-12);
    }
}
