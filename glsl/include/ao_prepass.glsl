// The occlusion prepass's fragment stage (ao_prepass.frag, ao_prepass_mask.frag): the
// surface's unit view-space normal, turned toward the eye on back faces (a double-sided
// surface seen from behind), and its view depth (distance along -Z), which GTAO
// (ao.comp) reconstructs positions from, and that depth again on its own. The clear,
// depth 0, marks empty pixels.
#ifndef KAGAMI_AO_PREPASS_GLSL
#define KAGAMI_AO_PREPASS_GLSL

layout(location = 0) in vec3 inViewNormal;
layout(location = 1) in vec3 inViewPos;
layout(location = 2) in vec2 inUv;

layout(location = 0) out vec4 outNormalDepth;
// The view depth alone (render/ao.rs VIEW_DEPTH_FORMAT): what GTAO's marching and the
// neighbours of the denoise and upsample read, a quarter of the bytes per texel.
layout(location = 1) out float outViewDepth;

// A normal too short to normalize (a degenerate vertex normal): taken as facing the eye.
const float PREPASS_MIN_NORMAL_LENGTH = 1e-8;

void write_normal_depth() {
    float len = length(inViewNormal);
    vec3 n = len > PREPASS_MIN_NORMAL_LENGTH ? inViewNormal / len : vec3(0.0, 0.0, 1.0);
    if (!gl_FrontFacing) {
        n = -n;
    }
    outNormalDepth = vec4(n, -inViewPos.z);
    outViewDepth = -inViewPos.z;
}

#endif
