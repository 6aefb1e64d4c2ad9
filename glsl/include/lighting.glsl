// The light loop and the output guards, shared by the forward pass (mesh.frag) and the
// compute path's shading pass (shade.glsl): the same sums in the same order, so that
// both paths turn the same shading inputs into the same fp32 value.
#ifndef KAGAMI_LIGHTING_GLSL
#define KAGAMI_LIGHTING_GLSL

#include "bindings.glsl"
#include "brdf.glsl"
#include "specialization.glsl"
#include "punctual.glsl"

// Alpha of a covered pixel: opaque. The EXR keeps it (1 covered, the clear colour's 0
// elsewhere), so a reader can tell geometry from background.
const float COVERED_ALPHA = 1.0;

// KHR_materials_ior / _specular parameters of standard's dielectric.
struct Dielectric {
    float ior;
    vec3 specularColor;
    float specularWeight;
};

// glTF's defaults: IOR 1.5, white, weight 1 (shade_lit then shades as fresnel_mix does).
Dielectric dielectric_default() {
    Dielectric d;
    d.ior = float(DIELECTRIC_IOR);
    d.specularColor = vec3(1.0);
    d.specularWeight = 1.0;
    return d;
}

// Radiance toward the eye: every light of LightCb, then the emission, then the ambient
// term darkened by `occlusion` (see ShadingInputs in surface.glsl), NaN removed and
// clamped to what the colour target holds. `worldPos` is the shaded point, read only
// for point and spot lights (HAS_PUNCTUAL_LIGHTS); `dielectric` only with
// HAS_DIELECTRIC_PARAMS under standard.
vec3 shade_lit(Surface s, vec3 worldPos, vec3 emissive, float occlusion, Dielectric dielectric) {
    vec3 lig = vec3(0.0);
    uint n = LIGHT_COUNT >= 0 ? uint(LIGHT_COUNT) : min(lightCb.numLights, uint(MAX_LIGHTS));
    for (uint i = 0u; i < n; ++i) {
        vec3 L = -lightCb.lights[i].direction.xyz;
        vec3 color = lightCb.lights[i].color.rgb;
        if (HAS_PUNCTUAL_LIGHTS && lightCb.lights[i].kind != LIGHT_DIRECTIONAL) {
            punctual_light(lightCb.lights[i], worldPos, L, color);
        }
        // KHR_materials_ior / _specular (forward only) replace standard's dielectric;
        // the plain call stays as it was, so that without them both paths shade alike.
        vec3 radiance = light_radiance(SHADING_MODEL, s, L, color);
        if (HAS_DIELECTRIC_PARAMS && SHADING_MODEL == SHADING_STANDARD) {
            radiance = light_radiance_dielectric(s, L, color, dielectric.ior, dielectric.specularColor, dielectric.specularWeight);
        }
        lig += radiance;
    }
    vec3 ambient = ambient_radiance(SHADING_MODEL, s, lightCb.ambient.rgb);
    if (SHADING_IS_GLTF(SHADING_MODEL)) {
        ambient *= occlusion;
        lig += emissive;
    }
    lig += ambient;

    // A NaN must never reach the frame: the models guard every singular case, and this
    // last line keeps a bad input (NaN light colour, say) from spreading.
    bvec3 bad = isnan(lig);
    lig = vec3(bad.x ? 0.0 : lig.x, bad.y ? 0.0 : lig.y, bad.z ? 0.0 : lig.z);
    return min(lig, vec3(OUTPUT_MAX));
}

// KHR_materials_clearcoat over the base radiance `base`: the coat, a dielectric of IOR
// 1.5 (f0 4%) with its own normal `Nc` and roughness, reflects
// c * sum over the lights of specular_brdf(alpha_c) F(V.H) E N_c.L, and lets through
// base * (1 - c F(N_c.V)) (the extension's fresnel_coat with the coat's Fresnel at the
// view, as the Khronos sample renderer applies it). No ambient term for the coat.
vec3 apply_clearcoat(vec3 base, vec3 Nc, vec3 V, vec3 worldPos, float c, float roughness) {
    if (!(c > 0.0)) {
        return base;
    }
    float r = max(clamp(roughness, 0.0, 1.0), float(MIN_PERCEPTUAL_ROUGHNESS));
    float a = r * r;
    float NoV = max(clamp(dot(Nc, V), 0.0, 1.0), float(MIN_N_DOT_V));
    float f0 = float(f0_from_ior(DIELECTRIC_IOR));
    vec3 coat = vec3(0.0);
    uint n = LIGHT_COUNT >= 0 ? uint(LIGHT_COUNT) : min(lightCb.numLights, uint(MAX_LIGHTS));
    for (uint i = 0u; i < n; ++i) {
        vec3 L = -lightCb.lights[i].direction.xyz;
        vec3 color = lightCb.lights[i].color.rgb;
        if (HAS_PUNCTUAL_LIGHTS && lightCb.lights[i].kind != LIGHT_DIRECTIONAL) {
            punctual_light(lightCb.lights[i], worldPos, L, color);
        }
        float NoLraw = dot(Nc, L);
        if (!(NoLraw > 0.0)) {
            continue;
        }
        float NoL = max(NoLraw, float(MIN_N_DOT_V));
        // L = -V (no half vector): the normal's, whose lobe value is then finite and tiny.
        vec3 hv = L + V;
        float h2 = dot(hv, hv);
        vec3 H = h2 > float(BRDF_MIN_DIVISOR) ? hv * inversesqrt(h2) : Nc;
        float NoH = clamp(dot(Nc, H), 0.0, 1.0);
        float VoH = clamp(dot(V, H), 0.0, 1.0);
        vec3 NxH = cross(Nc, H);
        float DV = specular_brdf(real(NoH), real(dot(NxH, NxH)), real(NoV), real(NoL), real(a));
        float F = f0 + (1.0 - f0) * float(pow5(real(1.0 - VoH)));
        coat += DV * F * color * NoLraw;
    }
    float Fv = f0 + (1.0 - f0) * float(pow5(real(1.0 - NoV)));
    vec3 lig = base * (1.0 - c * Fv) + c * coat;
    bvec3 bad = isnan(lig);
    lig = vec3(bad.x ? 0.0 : lig.x, bad.y ? 0.0 : lig.y, bad.z ? 0.0 : lig.z);
    return min(lig, vec3(OUTPUT_MAX));
}

// KHR_materials_unlit: the base colour (albedo) is the radiance, NaN removed and clamped
// as shade_lit's is.
vec3 unlit_radiance(Surface s) {
    vec3 c = vec3(s.albedo);
    bvec3 bad = isnan(c);
    c = vec3(bad.x ? 0.0 : c.x, bad.y ? 0.0 : c.y, bad.z ? 0.0 : c.z);
    return min(max(c, vec3(0.0)), vec3(OUTPUT_MAX));
}

#endif
