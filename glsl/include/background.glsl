// The background pass: where the frame is not fully covered (alpha < 1), the
// environment (or its blur, or a colour) is added behind the scene, weighted by
// 1 - alpha; alpha, the coverage, is kept (the EXR reports it). Runs after the scene
// (and the MSAA resolve), so an anti-aliased silhouette composites exactly: the resolve
// averaged premultiplied colour and coverage. Included by background_rgba16f.comp and
// background_rgba32f.comp, which define BACKGROUND_FORMAT (the target's).
#ifndef KAGAMI_BACKGROUND_GLSL
#define KAGAMI_BACKGROUND_GLSL

#define KAGAMI_IBL_SHADING
#include "ibl.glsl"

// Square 8x8 tiles, as the shading pass (bindings.glsl, SHADE_GROUP_SIZE).
layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;
layout(set = 0, binding = 0, BACKGROUND_FORMAT) uniform image2D target;

// What is drawn behind (render/ibl.rs, Background).
#define BACKGROUND_ENV 0u
#define BACKGROUND_BLUR 1u
#define BACKGROUND_COLOR 2u

layout(push_constant) uniform Pc {
    mat4 clipToWorld;  // inverse of view-to-clip times world-to-view
    vec4 eye;          // xyz: world-space eye
    vec4 color;        // rgb: BACKGROUND_COLOR's colour
    uint mode;
    float blurRoughness; // BACKGROUND_BLUR: the prefiltered mip's roughness
} pc;

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(target);
    if (any(greaterThanEqual(px, size))) return;
    vec4 c = imageLoad(target, px);
    if (c.a >= 1.0) return;
    vec2 ndc = (vec2(px) + 0.5) / vec2(size) * 2.0 - 1.0;
    vec4 far = pc.clipToWorld * vec4(ndc, 1.0, 1.0);
    vec3 d = normalize(far.xyz / far.w - pc.eye.xyz);
    vec3 bg;
    if (pc.mode == BACKGROUND_ENV) bg = env_radiance(d);
    else if (pc.mode == BACKGROUND_BLUR) bg = prefiltered_radiance(d, pc.blurRoughness);
    else bg = pc.color.rgb;
    imageStore(target, px, vec4(c.rgb + (1.0 - c.a) * bg, c.a));
}

#endif
