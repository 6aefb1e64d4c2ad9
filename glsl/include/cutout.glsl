// The alpha cut-out of the depth-only passes (the shadow casters, shadow_mask.frag; the
// occlusion prepass, ao_prepass_mask.frag): the base colour's alpha, factor times the
// albedo map at TEXCOORD_0 through its KHR_texture_transform row (identity rows without
// one), against MaterialPc.alphaCutoff.
#ifndef KAGAMI_CUTOUT_GLSL
#define KAGAMI_CUTOUT_GLSL

#include "bindings.glsl"

// g_albedo and g_sampler (with the material's other textures, which it does not read).
#include "material_textures.glsl"

// Whether the surface at UV `uv0` is a hole (alpha below the cutoff).
bool cut_out(vec2 uv0) {
    vec3 h = vec3(uv0, 1.0);
    vec2 uv = vec2(dot(materialUb.uvTransform[2 * TEX_ALBEDO].xyz, h), dot(materialUb.uvTransform[2 * TEX_ALBEDO + 1].xyz, h));
    float alpha = materialPc.albedoFactor.a * texture(sampler2D(g_albedo, g_sampler), uv).a;
    return alpha < materialPc.alphaCutoff;
}

#endif
