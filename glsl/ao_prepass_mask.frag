#version 450
// The occlusion prepass (render/ao.rs), fragment stage of alphaMode MASK surfaces (opaque
// ones have none: depth only): the base colour's alpha (factor times the albedo map at
// TEXCOORD_0 through its KHR_texture_transform) below MaterialPc.alphaCutoff is a hole,
// as the forward pass draws it.
#include "cutout.glsl"

layout(location = 0) in vec2 inUv;

void main() {
    if (cut_out(inUv)) {
        discard;
    }
}
