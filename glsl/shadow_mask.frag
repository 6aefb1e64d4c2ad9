#version 450
// The shadow pass (render/shadow.rs), fragment stage of alphaMode MASK and BLEND casters:
// the base colour's alpha (factor times the albedo map at TEXCOORD_0 through its
// KHR_texture_transform) below MaterialPc.alphaCutoff casts no shadow. BLEND casters
// pass a cutoff of SHADOW_BLEND_CUTOFF (render/shadow.rs): a map holds one depth per
// texel, so a blended surface either blocks the light or does not.
#include "bindings.glsl"

layout(set = SET_MATERIAL, binding = BINDING_ALBEDO) uniform texture2D g_albedo;
layout(set = SET_MATERIAL, binding = BINDING_SAMPLER) uniform sampler g_sampler;

layout(location = 0) in vec2 inUv;

void main() {
    vec3 h = vec3(inUv, 1.0);
    vec2 uv = vec2(dot(materialUb.uvTransform[2 * TEX_ALBEDO].xyz, h), dot(materialUb.uvTransform[2 * TEX_ALBEDO + 1].xyz, h));
    float alpha = materialPc.albedoFactor.a * texture(sampler2D(g_albedo, g_sampler), uv).a;
    if (alpha < materialPc.alphaCutoff) {
        discard;
    }
}
