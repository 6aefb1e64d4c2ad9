#version 450
// Forward pass, vertex stage: transforms to clip space and hands the world-space
// position, normal, tangent and binormal to the fragment stage.
#include "bindings.glsl"

layout(location = LOC_POSITION) in vec3 inPosition;
layout(location = LOC_NORMAL) in vec3 inNormal;
layout(location = LOC_UV) in vec2 inUv;
layout(location = LOC_TANGENT) in vec3 inTangent;
layout(location = LOC_BINORMAL) in vec3 inBinormal;

layout(location = 0) out vec3 outWorldPos;
layout(location = 1) out vec3 outNormal;
layout(location = 2) out vec2 outUv;
layout(location = 3) out vec3 outTangent;
layout(location = 4) out vec3 outBinormal;
#ifdef KAGAMI_VERTEX_COLOR
layout(location = LOC_COLOR) in vec4 inColor;
layout(location = 5) out vec4 outColor;
#endif
#ifdef KAGAMI_TEXCOORD1
layout(location = LOC_UV1) in vec2 inUv1;
layout(location = 6) out vec2 outUv1;
#endif

void main() {
    vec4 world = modelCb.modelToWorld * vec4(inPosition, 1.0);
    outWorldPos = world.xyz;
    // Not normalized here: the fragment stage normalizes after interpolation.
    outNormal = mat3(modelCb.normalToWorld) * inNormal;
    outTangent = mat3(modelCb.modelToWorld) * inTangent;
    outBinormal = mat3(modelCb.modelToWorld) * inBinormal;
    outUv = inUv;
#ifdef KAGAMI_VERTEX_COLOR
    outColor = inColor;
#endif
#ifdef KAGAMI_TEXCOORD1
    outUv1 = inUv1;
#endif
    // `precise` (no contraction into fused multiply-adds): every pass that rasterizes
    // the camera's view (forward, G-buffer, visibility buffer, the occlusion prepass)
    // must cover the same pixels with the same triangles, and each pipeline's compiler
    // sees other outputs to keep. Fused in one and not another, silhouette pixels moved
    // between triangles on NVIDIA. (`invariant gl_Position` would say the same, but
    // Mesa 22.3 warns on its decoration of gl_PerVertex's member.)
    precise vec4 clip = modelCb.viewToClip * (modelCb.worldToView * world);
    gl_Position = clip;
}
