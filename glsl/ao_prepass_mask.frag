#version 450
// The occlusion prepass (render/ao.rs), fragment stage of alphaMode MASK surfaces: the
// base colour's alpha (factor times the albedo map at TEXCOORD_0 through its
// KHR_texture_transform) below MaterialPc.alphaCutoff is a hole, as the forward pass
// draws it.
#include "bindings.glsl"
#include "ao_prepass.glsl"

layout(set = SET_MATERIAL, binding = BINDING_ALBEDO) uniform texture2D g_albedo;
layout(set = SET_MATERIAL, binding = BINDING_SAMPLER) uniform sampler g_sampler;

void main() {
    vec3 h = vec3(inUv, 1.0);
    vec2 uv = vec2(dot(materialUb.uvTransform[2 * TEX_ALBEDO].xyz, h), dot(materialUb.uvTransform[2 * TEX_ALBEDO + 1].xyz, h));
    float alpha = materialPc.albedoFactor.a * texture(sampler2D(g_albedo, g_sampler), uv).a;
    if (alpha < materialPc.alphaCutoff) {
        discard;
    }
    write_normal_depth();
}
