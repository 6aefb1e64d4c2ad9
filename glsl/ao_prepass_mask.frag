#version 450
// The occlusion prepass (render/ao.rs), fragment stage of alphaMode MASK surfaces: the
// base colour's alpha (factor times the albedo map at TEXCOORD_0 through its
// KHR_texture_transform) below MaterialPc.alphaCutoff is a hole, as the forward pass
// draws it.
#include "bindings.glsl"
#include "ao_prepass.glsl"
#include "cutout.glsl"

void main() {
    if (cut_out(inUv)) {
        discard;
    }
    write_normal_depth();
}
