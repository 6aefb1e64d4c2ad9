#version 450
// The shadow pass (render/shadow/mod.rs), fragment stage of alphaMode MASK and BLEND casters:
// the base colour's alpha (factor times the albedo map at TEXCOORD_0 through its
// KHR_texture_transform) below MaterialPc.alphaCutoff casts no shadow. BLEND casters
// pass a cutoff of SHADOW_BLEND_CUTOFF (render/shadow/mod.rs): a map holds one depth per
// texel, so a blended surface either blocks the light or does not.
#include "cutout.glsl"

layout(location = 0) in vec2 inUv;

void main() {
    if (cut_out(inUv)) {
        discard;
    }
}
