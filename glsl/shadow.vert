#version 450
// The shadow pass (render/shadow/mod.rs), vertex stage: a caster's vertices into the shadow
// map layer MaterialPc.shadowLayer names, and its UV for the masked casters' cutout.
#include "bindings.glsl"

layout(location = LOC_POSITION) in vec3 inPosition;
layout(location = LOC_UV) in vec2 inUv;

layout(location = 0) out vec2 outUv;

void main() {
    outUv = inUv;
    gl_Position = shadows.layers[materialPc.shadowLayer].worldToClip * (modelCb.modelToWorld * vec4(inPosition, 1.0));
}
