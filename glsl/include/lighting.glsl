// The light loop and the output guards, shared by the forward pass (mesh.frag) and the
// compute path's shading pass (shade.glsl): the same sums in the same order, so that
// both paths turn the same shading inputs into the same fp32 value.
#ifndef KAGAMI_LIGHTING_GLSL
#define KAGAMI_LIGHTING_GLSL

#include "bindings.glsl"
#include "brdf.glsl"
#include "specialization.glsl"
#define KAGAMI_IBL_SHADING
#include "ibl.glsl"
#include "punctual.glsl"
#include "layers.glsl"
#include "iridescence.glsl"
#include "shadow.glsl"
#include "ao.glsl"

// Alpha of a covered pixel: opaque. The EXR keeps it (1 covered, the clear colour's 0
// elsewhere), so a reader can tell geometry from background.
const float COVERED_ALPHA = 1.0;

// Pixels' Monte Carlo streams (--ibl reference): the hash of pixel and sample index.
uint sample_seed(uvec2 pixel, uint i) {
    return pcg_hash(pixel.x ^ pcg_hash(pixel.y ^ pcg_hash(i)));
}

// The environment's light by per-pixel Monte Carlo integration of the unfiltered
// environment (iblCb.sampling: this frame's first sample index and sample count; the
// frames' mean is the estimate). Two samples per index, one from the GGX lobe and one
// from the cosine lobe, combined by the balance heuristic: each contributes
// f L cos / (p_ggx + p_cos), which is unbiased for any BRDF. The book models' ambient
// term (ambient x albedo with ambient = E/pi) is estimated by cosine sampling alone.
vec3 env_reference(Surface s, uvec2 pixel) {
    vec3 n = vec3(brdf_safe_normalize(s.N));
    vec3 v = vec3(brdf_safe_normalize(s.V));
    vec3 t, b;
    basis_of(n, t, b);
    float rough = max(1.0 - clamp(float(s.smoothness), 0.0, 1.0), float(MIN_PERCEPTUAL_ROUGHNESS));
    float alpha = rough * rough;
    uint first = iblCb.sampling.x;
    uint count = iblCb.sampling.y;
    vec3 acc = vec3(0.0);
    for (uint i = 0u; i < count; ++i) {
        uint h0 = sample_seed(pixel, first + i);
        uint h1 = pcg_hash(h0);
        uint h2 = pcg_hash(h1);
        uint h3 = pcg_hash(h2);
        // Cosine-distributed direction (Malley's method).
        float r = sqrt(hash_unit(h0));
        float phi = 2.0 * IBL_PI * hash_unit(h1);
        vec3 lc = t * (r * cos(phi)) + b * (r * sin(phi)) + n * sqrt(max(1.0 - r * r, 0.0));
        if (!SHADING_IS_GLTF(SHADING_MODEL)) {
            // E/pi = mean of L over cosine-distributed directions.
            acc += env_radiance(lc);
            continue;
        }
        vec3 hg = sample_ggx_half(vec2(hash_unit(h2), hash_unit(h3)), n, alpha);
        vec3 lg = reflect(-v, hg);
        vec3 dirs[2] = vec3[2](lg, lc);
        for (int k = 0; k < 2; ++k) {
            vec3 l = dirs[k];
            float NoL = dot(n, l);
            if (!(NoL > 0.0)) continue;
            vec3 hh = normalize(l + v);
            float NoH = max(dot(n, hh), 0.0);
            float VoH = max(dot(v, hh), 1e-8);
            float pg = ggx_d(NoH, alpha) * NoH / (4.0 * VoH);
            float pc = NoL / IBL_PI;
            acc += light_radiance(SHADING_MODEL, s, l, env_radiance(l)) / (pg + pc);
        }
    }
    vec3 mean = acc / float(max(count, 1u));
    return SHADING_IS_GLTF(SHADING_MODEL) ? mean : vec3(s.albedo) * mean;
}

// standard's split sum with the dielectric parameters (f0 its f0): ibl_standard_dielectric,
// with KHR_materials_iridescence each f0 moved toward the one whose Schlick Fresnel at
// N.V is the film's there (schlick_f0_of: a film of thickness 0 leaves them as they are).
vec3 env_standard(Surface s, Dielectric dielectric, vec3 f0, float NoV, vec3 diffuseLight, vec3 specLight, vec2 dfg) {
    vec3 base = clamp(vec3(s.albedo), vec3(0.0), vec3(1.0));
    vec3 metalF0 = base;
    if (HAS_IRIDESCENCE) {
        if (dielectric.iridescence > 0.0) {
            f0 = mix(f0, schlick_f0_of(dielectric.irD, NoV, dielectric.specularWeight), dielectric.iridescence);
            metalF0 = mix(base, schlick_f0_of(dielectric.irM, NoV, 1.0), dielectric.iridescence);
        }
    }
    return ibl_standard_layered(base, metalF0, float(s.metallic), f0, dielectric.specularWeight, diffuseLight, specLight, dfg, MULTISCATTER);
}

// The direction the split sum reads the prefiltered environment along: the reflection,
// or with KHR_materials_anisotropy about the bent normal (anisotropic_reflection).
vec3 specular_direction(vec3 n, vec3 v, float rough, Dielectric dielectric) {
    if (HAS_ANISOTROPY) {
        if (dielectric.anisotropy > 0.0) {
            return anisotropic_reflection(n, v, dielectric.anisotropyT, dielectric.anisotropy, rough);
        }
    }
    return reflect(-v, n);
}

// The environment's light by the split sum and SH irradiance. The book models read
// the irradiance as their ambient (ambient x albedo with ambient = E/pi; lambert, which
// has no ambient in 07_01, gets albedo E/pi so a white furnace reads 1); the corrected
// model gets the glTF BRDF's split sum (ibl_standard in brdf.glsl).
vec3 env_split_sum(Surface s, Dielectric dielectric) {
    vec3 n = vec3(brdf_safe_normalize(s.N));
    vec3 diffuseLight = sh_irradiance(n) * (1.0 / IBL_PI);
    if (!SHADING_IS_GLTF(SHADING_MODEL)) {
        return vec3(s.albedo) * diffuseLight;
    }
    vec3 v = vec3(brdf_safe_normalize(s.V));
    float rough = max(1.0 - clamp(float(s.smoothness), 0.0, 1.0), float(MIN_PERCEPTUAL_ROUGHNESS));
    float NoV = max(clamp(dot(n, v), 0.0, 1.0), float(MIN_N_DOT_V));
    vec3 specLight = prefiltered_radiance(specular_direction(n, v, rough, dielectric), rough);
    vec2 dfg = dfg_lookup(NoV, rough);
    if (HAS_DIELECTRIC_PARAMS && SHADING_MODEL == SHADING_STANDARD) {
        // KHR_materials_ior / _specular, as fresnel_mix_specular builds the dielectric;
        // KHR_materials_transmission's share of the diffuse transmits instead.
        vec3 f0 = min(vec3(float(f0_from_ior(real(dielectric.ior)))) * dielectric.specularColor, vec3(1.0)) * dielectric.specularWeight;
        return env_standard(s, dielectric, f0, NoV, diffuseLight * dielectric.diffuseWeight, specLight, dfg);
    }
    return ibl_standard(vec3(s.albedo), float(s.metallic), diffuseLight, specLight, dfg, MULTISCATTER);
}

// env_split_sum with its diffuse light darkened by `diffuseOcc` (per channel) and its
// prefiltered specular light by `specularOcc` (ao.glsl, indirect_occlusion), each
// before the split sum weighs it: the diffuse and specular lobes are occluded apart.
vec3 env_split_sum_occluded(Surface s, Dielectric dielectric, vec3 diffuseOcc, float specularOcc) {
    vec3 n = vec3(brdf_safe_normalize(s.N));
    vec3 diffuseLight = sh_irradiance(n) * (1.0 / IBL_PI) * diffuseOcc;
    vec3 v = vec3(brdf_safe_normalize(s.V));
    float rough = max(1.0 - clamp(float(s.smoothness), 0.0, 1.0), float(MIN_PERCEPTUAL_ROUGHNESS));
    float NoV = max(clamp(dot(n, v), 0.0, 1.0), float(MIN_N_DOT_V));
    vec3 specLight = prefiltered_radiance(specular_direction(n, v, rough, dielectric), rough) * specularOcc;
    vec2 dfg = dfg_lookup(NoV, rough);
    if (HAS_DIELECTRIC_PARAMS && SHADING_MODEL == SHADING_STANDARD) {
        vec3 f0 = min(vec3(float(f0_from_ior(real(dielectric.ior)))) * dielectric.specularColor, vec3(1.0)) * dielectric.specularWeight;
        return env_standard(s, dielectric, f0, NoV, diffuseLight * dielectric.diffuseWeight, specLight, dfg);
    }
    return ibl_standard(vec3(s.albedo), float(s.metallic), diffuseLight, specLight, dfg, MULTISCATTER);
}

// The cluster of the shaded point `worldPos` in pixel `pixel` (bindings.glsl, Clusters):
// its screen tile from the pixel, its slice from the view depth. Returns how many point
// and spot lights to loop over and sets `first` to where its list starts in
// clusters.lightIndex, or `first` = CLUSTER_NONE for the plain loop over every light
// (clustering off, or the cluster's list overflowed).
const uint CLUSTER_NONE = 0xffffffffu;
uint punctual_loop(vec3 worldPos, uvec2 pixel, out uint first) {
    uint all = min(punctualLights.count, uint(MAX_PUNCTUAL_LIGHTS));
    first = CLUSTER_NONE;
    if (punctualLights.clustered == 0u) {
        return all;
    }
    uvec2 size = uvec2(punctualLights.clusterFrame.xy);
    uint tx = min(pixel.x * CLUSTER_X / max(size.x, 1u), CLUSTER_X - 1u);
    uint ty = min(pixel.y * CLUSTER_Y / max(size.y, 1u), CLUSTER_Y - 1u);
    float depth = -(punctualLights.worldToView * vec4(worldPos, 1.0)).z;
    float near = punctualLights.clusterProjection.z;
    // log of a depth at or before the near plane (or NaN) lands in slice 0.
    float slice = floor(log(max(depth, near) / near) * punctualLights.clusterFrame.z);
    uint tz = uint(clamp(slice, 0.0, float(CLUSTER_Z - 1u)));
    uint c = (tz * CLUSTER_Y + ty) * CLUSTER_X + tx;
    uint n = clusters.lightCount[c];
    if (n > CLUSTER_MAX_LIGHTS) {
        return all;
    }
    first = c * CLUSTER_MAX_LIGHTS;
    return n;
}

// The j-th light of the loop punctual_loop set up.
uint punctual_index(uint first, uint j) {
    return first == CLUSTER_NONE ? j : clusters.lightIndex[first + j];
}

// One light's reflected radiance (`L` toward it, `color` its illuminance at the point),
// with the multi-scatter extra of standard when `compensate` (see shade_lit).
vec3 shade_light(Surface s, vec3 L, vec3 color, Dielectric dielectric, bool compensate, vec3 f0d, float f90d, float ess) {
    // KHR_materials_ior / _specular (forward only) replace standard's dielectric;
    // the plain call stays as it was, so that without them both paths shade alike.
    vec3 radiance = light_radiance(SHADING_MODEL, s, L, color);
    if (HAS_DIELECTRIC_PARAMS && SHADING_MODEL == SHADING_STANDARD) {
        radiance = light_radiance_dielectric(s, L, color, dielectric.ior, dielectric.specularColor, dielectric.specularWeight, dielectric.diffuseWeight);
    }
    // KHR_materials_anisotropy and _iridescence: the same material with the stretched
    // lobe and the thin film's Fresnel (the multi-scatter extra below stays the plain
    // lobe's).
    bool layered = false;
    if (HAS_ANISOTROPY) {
        layered = dielectric.anisotropy > 0.0;
    }
    if (HAS_IRIDESCENCE) {
        layered = layered || dielectric.iridescence > 0.0;
    }
    if (layered && SHADING_MODEL == SHADING_STANDARD) {
        radiance = shade_standard_layered(s, L, color, dielectric.ior, dielectric.specularColor, dielectric.specularWeight, dielectric.diffuseWeight, dielectric.anisotropyT, dielectric.anisotropy, dielectric.iridescence, dielectric.irD, dielectric.irM);
    }
    if (compensate) {
        radiance += standard_ms_extra(s, L, f0d, f90d, ess) * color;
    }
    return radiance;
}

// ACC += TERM over every light that reaches `WORLD_POS`, in the one order all three loops
// (the base, the sheen, the coat) share: LightCb's directional lights (the pipeline's
// LIGHT_COUNT of them, or numLights in the all-features pipeline), then with
// HAS_PUNCTUAL_LIGHTS the point and spot lights of the pixel's cluster (or all of them),
// ascending. TERM reads `L`, the unit direction toward the light, and `color`, its
// colour as it arrives at the point: with HAS_SHADOWS, times the fraction of the light
// its shadow map lets through (`SHADOW_N`, the surface's unit normal, offsets the lookup;
// a light behind it is not looked up: every TERM is 0 there, its cosine clamped).
#define ADD_OVER_LIGHTS(ACC, WORLD_POS, SHADOW_N, PIXEL, TERM) \
    { \
        uint lightCount_ = LIGHT_COUNT >= 0 ? uint(LIGHT_COUNT) : min(lightCb.numLights, uint(MAX_LIGHTS)); \
        for (uint i_ = 0u; i_ < lightCount_; ++i_) { \
            vec3 L = -lightCb.lights[i_].direction.xyz; \
            vec3 color = lightCb.lights[i_].color.rgb; \
            if (HAS_SHADOWS && lightCb.lights[i_].shadow != SHADOW_NONE && dot(SHADOW_N, L) > 0.0) { \
                color *= light_shadow(lightCb.lights[i_], WORLD_POS, SHADOW_N, L); \
            } \
            ACC += TERM; \
        } \
        if (HAS_PUNCTUAL_LIGHTS) { \
            uint first_; \
            uint np_ = punctual_loop(WORLD_POS, PIXEL, first_); \
            for (uint j_ = 0u; j_ < np_; ++j_) { \
                vec3 L, color; \
                uint k_ = punctual_index(first_, j_); \
                punctual_light(punctualLights.lights[k_], WORLD_POS, L, color); \
                if (HAS_SHADOWS && punctualLights.lights[k_].shadow != SHADOW_NONE && dot(SHADOW_N, L) > 0.0) { \
                    color *= light_shadow(punctualLights.lights[k_], WORLD_POS, SHADOW_N, L); \
                } \
                ACC += TERM; \
            } \
        } \
    }

// Radiance toward the eye: every directional light of LightCb, then (with
// HAS_PUNCTUAL_LIGHTS) every point and spot light of PunctualLights, then the emission, then the ambient
// term (or with HAS_ENV the environment's light) darkened by `occlusion` (see
// ShadingInputs in surface.glsl), NaN removed and clamped to what the colour target
// holds. `worldPos` is the shaded point, read only for point and spot lights
// (HAS_PUNCTUAL_LIGHTS); `dielectric` only with HAS_DIELECTRIC_PARAMS under standard;
// `pixel` seeds the reference's random streams.
vec3 shade_lit(Surface s, vec3 worldPos, vec3 emissive, float occlusion, Dielectric dielectric, uvec2 pixel) {
    vec3 lig = vec3(0.0);
    // Multi-scatter compensation of standard's punctual lights (standard_ms_extra): the
    // white conductor's single-scatter albedo at this pixel's N.V and roughness, read
    // once from the DFG table, and the dielectric's Fresnel.
    bool compensate = MULTISCATTER && SHADING_MODEL == SHADING_STANDARD;
    float ess = 1.0;
    vec3 f0d = vec3(float(f0_from_ior(DIELECTRIC_IOR)));
    float f90d = 1.0;
    if (compensate) {
        vec3 nn = vec3(brdf_safe_normalize(s.N));
        float rough = max(1.0 - clamp(float(s.smoothness), 0.0, 1.0), float(MIN_PERCEPTUAL_ROUGHNESS));
        float NoV = max(clamp(dot(nn, vec3(brdf_safe_normalize(s.V))), 0.0, 1.0), float(MIN_N_DOT_V));
        vec2 dfg = dfg_lookup(NoV, rough);
        ess = dfg.x + dfg.y;
        if (HAS_DIELECTRIC_PARAMS) {
            f0d = min(vec3(float(f0_from_ior(real(dielectric.ior)))) * dielectric.specularColor, vec3(1.0)) * dielectric.specularWeight;
            f90d = dielectric.specularWeight;
        }
    }
    vec3 shadowN = vec3(brdf_safe_normalize(s.N));
    ADD_OVER_LIGHTS(lig, worldPos, shadowN, pixel, shade_light(s, L, color, dielectric, compensate, f0d, f90d, ess))
    vec3 ambient;
    // GTAO (HAS_AO, the glTF models only; not on blended surfaces, which the
    // occlusion image does not see): min-combined with the occlusion texture, on the
    // indirect light alone.
    // (Nested: glslang's optimizer fails on one && of a baked and a specialized constant.)
    bool occluded = false;
    if (HAS_AO) {
        if (SHADING_IS_GLTF(SHADING_MODEL)) {
            occluded = ALPHA_MODE != ALPHA_BLEND;
#ifdef KAGAMI_FORWARD_TRANSMISSION
            // Transmissive surfaces draw after the occlusion image was made (its pixels
            // hold what lies behind them).
            if (HAS_TRANSMISSION) {
                occluded = false;
            }
#endif
        }
    }
    if (occluded) {
        vec3 n = vec3(brdf_safe_normalize(s.N));
        float NoV = max(clamp(dot(n, vec3(brdf_safe_normalize(s.V))), 0.0, 1.0), float(MIN_N_DOT_V));
        float rough = max(1.0 - clamp(float(s.smoothness), 0.0, 1.0), float(MIN_PERCEPTUAL_ROUGHNESS));
        float metal = clamp(float(s.metallic), 0.0, 1.0);
        vec3 diffuseOcc;
        float specularOcc;
        indirect_occlusion(pixel, occlusion, vec3(s.albedo) * (1.0 - metal), NoV, rough * rough, diffuseOcc, specularOcc);
        if (AO_SHOW) {
            return vec3(ao_visibility(pixel));
        }
        if (HAS_ENV && !IBL_REFERENCE) {
            ambient = env_split_sum_occluded(s, dielectric, diffuseOcc, specularOcc);
        } else {
            // The reference and the constant ambient are not split into lobes: the
            // diffuse occlusion darkens all of it.
            ambient = (HAS_ENV ? env_reference(s, pixel) : ambient_radiance(SHADING_MODEL, s, lightCb.ambient.rgb) * dielectric.diffuseWeight) * diffuseOcc;
        }
        lig += emissive;
    } else {
        if (HAS_ENV) {
            ambient = IBL_REFERENCE ? env_reference(s, pixel) : env_split_sum(s, dielectric);
        } else {
            // (standard's constant ambient is its diffuse term alone: transmission's share
            // of it transmits instead.)
            ambient = ambient_radiance(SHADING_MODEL, s, lightCb.ambient.rgb) * dielectric.diffuseWeight;
        }
        if (SHADING_IS_GLTF(SHADING_MODEL)) {
            ambient *= occlusion;
            lig += emissive;
        }
    }
    lig += ambient;

    // A NaN must never reach the frame: the models guard every singular case, and this
    // last line keeps a bad input (NaN light colour, say) from spreading.
    bvec3 bad = isnan(lig);
    lig = vec3(bad.x ? 0.0 : lig.x, bad.y ? 0.0 : lig.y, bad.z ? 0.0 : lig.z);
    return min(lig, vec3(OUTPUT_MAX));
}

// KHR_materials_sheen over the lit base `base` (emission `emissive` kept out of the
// scaling): base scaled by 1 - max(sheenColor) E(N.V), plus the sum over the lights of
// sheenColor D V E N.L, plus with an environment its light on the sheen lobe,
// approximated as sheenColor E_sheen(N.V) times the irradiance E(n)/pi: the Charlie lobe
// is broad, and a Charlie-prefiltered cube (what the Khronos renderer uses) is not made.
vec3 apply_sheen(vec3 base, vec3 emissive, vec3 N, vec3 V, vec3 worldPos, vec3 sheenColor, float roughness, uvec2 pixel) {
    float peak = max(sheenColor.r, max(sheenColor.g, sheenColor.b));
    if (!(peak > 0.0)) {
        return base;
    }
    float r = max(clamp(roughness, 0.0, 1.0), MIN_SHEEN_ROUGHNESS);
    float alpha = r * r;
    float NoV = max(clamp(dot(N, V), 0.0, 1.0), float(MIN_N_DOT_V));
    vec3 sheen = vec3(0.0);
    ADD_OVER_LIGHTS(sheen, worldPos, N, pixel, sheen_light(N, V, L, color, sheenColor, NoV, alpha))
    if (HAS_ENV) {
        sheen += sheenColor * sheen_albedo(NoV, alpha) * sh_irradiance(N) * (1.0 / IBL_PI);
    }
    vec3 lig = (base - emissive) * (1.0 - peak * sheen_albedo(NoV, alpha)) + emissive + sheen;
    bvec3 bad = isnan(lig);
    lig = vec3(bad.x ? 0.0 : lig.x, bad.y ? 0.0 : lig.y, bad.z ? 0.0 : lig.z);
    return clamp(lig, vec3(0.0), vec3(OUTPUT_MAX));
}

// KHR_materials_clearcoat over the base radiance `base`: the coat, a dielectric of IOR
// 1.5 (f0 4%) with its own normal `Nc` and roughness, reflects
// c * sum over the lights of specular_brdf(alpha_c) F(V.H) E N_c.L, and lets through
// base * (1 - c F(N_c.V)) (the extension's fresnel_coat with the coat's Fresnel at the
// view, as the Khronos sample renderer applies it). With an environment the coat also
// reflects it by the split sum: the prefiltered radiance along the coat's reflection at
// its roughness, times its single-scatter albedo f0 x + y from the DFG table (the
// reference mode integrates the base alone and keeps this split-sum coat).
vec3 apply_clearcoat(vec3 base, vec3 Nc, vec3 V, vec3 worldPos, float c, float roughness, uvec2 pixel) {
    if (!(c > 0.0)) {
        return base;
    }
    float r = max(clamp(roughness, 0.0, 1.0), float(MIN_PERCEPTUAL_ROUGHNESS));
    float a = r * r;
    float NoV = max(clamp(dot(Nc, V), 0.0, 1.0), float(MIN_N_DOT_V));
    float f0 = float(f0_from_ior(DIELECTRIC_IOR));
    vec3 coat = vec3(0.0);
    ADD_OVER_LIGHTS(coat, worldPos, Nc, pixel, clearcoat_light(Nc, V, L, color, NoV, a, f0))
    if (HAS_ENV) {
        coat += prefiltered_radiance(reflect(-V, Nc), r) * ibl_fss_ess(vec3(f0), 1.0, dfg_lookup(NoV, r));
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
