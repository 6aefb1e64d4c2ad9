#version 450
// The occlusion prepass (render/ao.rs), vertex stage: the camera's view of every opaque
// and masked surface, into depth alone (ao_inputs.comp makes the view depths and normals
// from it), and the base colour's UV for the masked surfaces' cut-out.
#include "bindings.glsl"

layout(location = LOC_POSITION) in vec3 inPosition;
layout(location = LOC_UV) in vec2 inUv;

layout(location = 0) out vec2 outUv;

void main() {
    outUv = inUv;
    // The product mesh.vert forms, `precise` as there, so that the prepass covers the
    // forward pass's pixels.
    precise vec4 clip = modelCb.viewToClip * (modelCb.worldToView * (modelCb.modelToWorld * vec4(inPosition, 1.0)));
    gl_Position = clip;
}
