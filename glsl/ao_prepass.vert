#version 450
// The occlusion prepass (render/ao.rs), vertex stage: the camera's view of every opaque
// and masked surface, handing the fragment stage its view-space normal and position.
#include "bindings.glsl"

layout(location = LOC_POSITION) in vec3 inPosition;
layout(location = LOC_NORMAL) in vec3 inNormal;
layout(location = LOC_UV) in vec2 inUv;

layout(location = 0) out vec3 outViewNormal;
layout(location = 1) out vec3 outViewPos;
layout(location = 2) out vec2 outUv;

void main() {
    vec4 view = modelCb.worldToView * (modelCb.modelToWorld * vec4(inPosition, 1.0));
    // Not normalized here: the fragment stage normalizes after interpolation.
    outViewNormal = mat3(modelCb.worldToView) * (mat3(modelCb.normalToWorld) * inNormal);
    outViewPos = view.xyz;
    outUv = inUv;
    // `precise`, as mesh.vert's, so that the prepass covers the forward pass's pixels.
    precise vec4 clip = modelCb.viewToClip * view;
    gl_Position = clip;
}
