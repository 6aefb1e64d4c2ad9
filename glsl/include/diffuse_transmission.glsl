// KHR_materials_diffuse_transmission over the lit base (surface_shade.glsl), on the
// forward and visibility-buffer paths. The extension's dielectric base is
//   mix(diffuse_brdf(base), diffuse_btdf(c), dt)
// under the specular layer's Fresnel: a share dt of the diffuse lobe leaves through the
// back face as a Lambertian lobe of colour c (diffuseTransmissionColor), and light
// arriving from behind comes through it the same way. shade_lit weighed the front
// diffuse lobe by 1 - dt (Dielectric's diffuseWeight); this adds the back's share:
//   (1 - metallic) (1 - transmission) dt [ Σ lights behind (1 - F(V.H')) c/π (-N.L) E
//                                        + (1 - E_spec) c E_env(-N)/π ]
// where H' is the half vector of V and the light mirrored through the surface (the BTDF
// is the BRDF's diffuse lobe seen from the other side, as the Khronos renderer mirrors
// it), E_spec the split-sum specular albedo at N.V (what the front's diffuse IBL term
// is weighed by), E_env(-N) the environment's irradiance from behind (without one, the
// constant ambient, as standard's front reads it). Thin-walled: a volume's thickness
// does not attenuate it.
#ifndef KAGAMI_DIFFUSE_TRANSMISSION_GLSL
#define KAGAMI_DIFFUSE_TRANSMISSION_GLSL

#include "lighting.glsl"

// One light's radiance through the back (`L` toward it, from behind: N.L < 0).
vec3 diffuse_transmission_light(vec3 n, vec3 v, vec3 L, vec3 color, vec3 f0, float f90, vec3 c) {
    float NoL = clamp(-dot(n, L), 0.0, 1.0);
    if (NoL <= 0.0) {
        return vec3(0.0);
    }
    vec3 mirrored = L - 2.0 * dot(n, L) * n;
    vec3 hv = mirrored + v;
    vec3 h = dot(hv, hv) > 0.0 ? normalize(hv) : n;
    float VoH = clamp(dot(v, h), 0.0, 1.0);
    vec3 F = f0 + (vec3(f90) - f0) * float(pow5(real(1.0 - VoH)));
    return (vec3(1.0) - F) * c * (NoL / IBL_PI) * color;
}

// The back's share over the lit base `base` (see the top of the file): `dt` and `c` the
// factor and colour at the point, `t` KHR_materials_transmission's (0 without),
// `occlusion` the material's (the back's ambient has no screen-space occlusion: GTAO
// sees the front).
vec3 apply_diffuse_transmission(vec3 base, Surface s, vec3 worldPos, float dt, vec3 c, float t, float occlusion, Dielectric dielectric, uvec2 pixel) {
    float metal = clamp(float(s.metallic), 0.0, 1.0);
    float w = (1.0 - metal) * (1.0 - t) * dt;
    if (!(w > 0.0)) {
        return base;
    }
    vec3 n = vec3(brdf_safe_normalize(s.N));
    vec3 v = vec3(brdf_safe_normalize(s.V));
    vec3 f0 = min(vec3(float(f0_from_ior(real(dielectric.ior)))) * dielectric.specularColor, vec3(1.0)) * dielectric.specularWeight;
    float f90 = dielectric.specularWeight;
    vec3 lights = vec3(0.0);
    ADD_OVER_LIGHTS(lights, worldPos, -n, pixel, diffuse_transmission_light(n, v, L, color, f0, f90, c))
    vec3 ambient;
    if (HAS_ENV) {
        float rough = max(1.0 - clamp(float(s.smoothness), 0.0, 1.0), float(MIN_PERCEPTUAL_ROUGHNESS));
        float NoV = max(clamp(dot(n, v), 0.0, 1.0), float(MIN_N_DOT_V));
        vec2 dfg = dfg_lookup(NoV, rough);
        vec3 kd = ibl_fss_ess(f0, f90, dfg) + (MULTISCATTER ? ibl_fms_ems(f0, f90, dfg) : vec3(0.0));
        ambient = (vec3(1.0) - kd) * c * sh_irradiance(-n) * (1.0 / IBL_PI);
    } else {
        ambient = c * lightCb.ambient.rgb;
    }
    vec3 lig = base + w * (lights + ambient * occlusion);
    bvec3 bad = isnan(lig);
    lig = vec3(bad.x ? 0.0 : lig.x, bad.y ? 0.0 : lig.y, bad.z ? 0.0 : lig.z);
    return min(lig, vec3(OUTPUT_MAX));
}

#endif
