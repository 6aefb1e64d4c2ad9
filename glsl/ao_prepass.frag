#version 450
// The occlusion prepass (render/ao.rs), fragment stage of opaque surfaces.
#include "ao_prepass.glsl"

void main() {
    write_normal_depth();
}
