#version 450
#ifdef KAGAMI_FP16
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
#endif
// Forward pass, fragment stage: the chapter's shading models over the scene's
// directional lights (Sample_07_01..07_03 as ports, and the corrected model).
#include "bindings.glsl"
#include "brdf.glsl"

// Which model shades: SHADING_LAMBERT, SHADING_SIMPLE, SHADING_DISNEY or SHADING_STANDARD.
layout(constant_id = 0) const uint SHADING_MODEL = SHADING_LAMBERT;
// Largest value written to the colour target: 65504 (the fp16 maximum) for an RGBA16F
// target, so that overflow saturates instead of becoming +Inf; 3.4e38 for RGBA32F.
layout(constant_id = 1) const float OUTPUT_MAX = 65504.0;
// Which of t0–t2 the material has. A map that is absent is not sampled; its constant is
// used (albedo: the factor; normal: the interpolated normal; metallic-smooth: zero), the
// values the shared default textures give, so the all-features pipeline (all true, absent
// maps bound to the defaults) draws the same image.
layout(constant_id = 2) const bool HAS_ALBEDO_MAP = true;
layout(constant_id = 3) const bool HAS_NORMAL_MAP = true;
layout(constant_id = 4) const bool HAS_METALLIC_SMOOTH_MAP = true;
layout(constant_id = 6) const bool HAS_OCCLUSION_MAP = true;
layout(constant_id = 7) const bool HAS_EMISSIVE_MAP = true;
// The number of lights the loop runs, known when the pipeline is built; -1: the
// all-features loop over LightCb.numLights.
layout(constant_id = 5) const int LIGHT_COUNT = -1;

layout(set = SET_MATERIAL, binding = BINDING_ALBEDO) uniform texture2D g_albedo;
layout(set = SET_MATERIAL, binding = BINDING_NORMAL) uniform texture2D g_normalMap;
layout(set = SET_MATERIAL, binding = BINDING_METALLIC_SMOOTH) uniform texture2D g_metallicSmoothMap;
layout(set = SET_MATERIAL, binding = BINDING_SAMPLER) uniform sampler g_sampler;
layout(set = SET_MATERIAL, binding = BINDING_OCCLUSION) uniform texture2D g_occlusionMap;
layout(set = SET_MATERIAL, binding = BINDING_EMISSIVE) uniform texture2D g_emissiveMap;

// centroid: under MSAA a pixel on a silhouette is shaded once, at its centre even when
// only other samples are covered; centroid moves that point inside the triangle, so the
// normal is not extrapolated past the silhouette (grazing N·V < 0). Without MSAA the
// one sample is the centre and nothing changes.
layout(location = 0) centroid in vec3 inWorldPos;
layout(location = 1) centroid in vec3 inNormal;
layout(location = 2) centroid in vec2 inUv;
layout(location = 3) centroid in vec3 inTangent;
layout(location = 4) centroid in vec3 inBinormal;

layout(location = 0) out vec4 outColor;

// Squared length under which a vector counts as zero and cannot be normalized: far
// below any real interpolated normal (|n|^2 ~ 1), far above fp32 denormals.
const float MIN_LENGTH_SQ = 1e-12;

vec3 safe_normalize(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    return l2 > MIN_LENGTH_SQ ? v * inversesqrt(l2) : fallback;
}

void main() {
    vec3 geomN = safe_normalize(inNormal, vec3(0.0, 0.0, 1.0));
    vec4 albedo = materialPc.albedoFactor;
    if (HAS_ALBEDO_MAP) {
        albedo *= texture(sampler2D(g_albedo, g_sampler), inUv);
    }

    vec3 N = geomN;
    float metallic = 0.0;
    float smoothness = 0.0;
    if (SHADING_MODEL != SHADING_LAMBERT) {
        // The samples' tangent-space normal map: (tex - 0.5) * 2 in the tangent frame.
        if (HAS_NORMAL_MAP && (materialPc.flags & MATERIAL_HAS_NORMAL_MAP) != 0u) {
            vec3 t = texture(sampler2D(g_normalMap, g_sampler), inUv).xyz;
            vec3 local = (t - 0.5) * 2.0;
            local.xy *= materialPc.normalScale;
            N = safe_normalize(inTangent * local.x + inBinormal * local.y + geomN * local.z, geomN);
        }
        if (HAS_METALLIC_SMOOTH_MAP) {
            vec4 ms = texture(sampler2D(g_metallicSmoothMap, g_sampler), inUv);
            metallic = ms.r * materialPc.metallicFactor;
            smoothness = ms.a * materialPc.smoothnessFactor;
        }
    }

    Surface s;
    s.N = real3(N);
    s.V = real3(safe_normalize(lightCb.eyePosition.xyz - inWorldPos, N));
    s.albedo = real3(albedo.rgb);
    s.metallic = real(metallic);
    s.smoothness = real(smoothness);

    vec3 lig = vec3(0.0);
    uint n = LIGHT_COUNT >= 0 ? uint(LIGHT_COUNT) : min(lightCb.numLights, uint(MAX_LIGHTS));
    for (uint i = 0u; i < n; ++i) {
        lig += light_radiance(SHADING_MODEL, s, -lightCb.lights[i].direction.xyz, lightCb.lights[i].color.rgb);
    }
    vec3 ambient = ambient_radiance(SHADING_MODEL, s, lightCb.ambient.rgb);
    if (SHADING_MODEL == SHADING_STANDARD) {
        // glTF occlusion darkens the ambient (indirect) light only, blended by strength;
        // emission is added as is. The book's models have neither.
        float strength = materialPc.emissiveOcclusion.a;
        if (HAS_OCCLUSION_MAP) {
            float ao = texture(sampler2D(g_occlusionMap, g_sampler), inUv).r;
            ambient *= 1.0 + strength * (ao - 1.0);
        }
        vec3 emissive = materialPc.emissiveOcclusion.rgb;
        if (HAS_EMISSIVE_MAP) {
            emissive *= texture(sampler2D(g_emissiveMap, g_sampler), inUv).rgb;
        }
        lig += emissive;
    }
    lig += ambient;

    // A NaN must never reach the frame: the models guard every singular case, and this
    // last line keeps a bad input (NaN light colour, say) from spreading.
    bvec3 bad = isnan(lig);
    lig = vec3(bad.x ? 0.0 : lig.x, bad.y ? 0.0 : lig.y, bad.z ? 0.0 : lig.z);
    outColor = vec4(min(lig, vec3(OUTPUT_MAX)), 1.0);
}
