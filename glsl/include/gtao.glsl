// What the occlusion passes share (ao_inputs.comp, ao.comp, ao_denoise.comp,
// ao_upsample.comp; render/ao.rs AoPc): the push constants, the view normals and depths
// (written by ao_inputs.comp, which defines AO_INPUTS_ACCESS empty; read by the others),
// and positions reconstructed from them.
#ifndef KAGAMI_GTAO_GLSL
#define KAGAMI_GTAO_GLSL

// Square tiles of the occlusion passes (render/ao.rs AO_GROUP_SIZE).
#define AO_GROUP_SIZE 8
// The fixed pattern: each pixel of a PATTERN x PATTERN tile turns its slices and shifts
// its steps by its own amount; the denoise averages the tile, so every pixel ends with
// PATTERN^2 times the slices of one (render/ao.rs AO_PATTERN).
#define AO_PATTERN 4

#ifndef AO_INPUTS_ACCESS
#define AO_INPUTS_ACCESS readonly
#endif
// Per pixel the unit view-space normal (facing the eye) and the view depth (distance
// along -Z; 0: nothing drawn there).
layout(set = 0, binding = 0, rgba32f) uniform AO_INPUTS_ACCESS image2D normalDepth;
// The view depth alone (normalDepth's w): the neighbours' reads.
layout(set = 0, binding = 3, r32f) uniform AO_INPUTS_ACCESS image2D viewDepth;

layout(push_constant, std430) uniform AoPc {
    // The view-space ray through pixel coordinate p (pixel centres at +0.5) at view depth
    // 1 is (rayOrigin + rayStep * p, -1).
    vec2 rayOrigin;
    vec2 rayStep;
    // The frame's size in pixels.
    ivec2 size;
    // The world-space radius within which surfaces occlude (--ao-radius).
    float radius;
    // The screen-space length in pixels of a unit at view depth 1.
    float pixelsPerUnit;
    // The occlusion's own grid (render/ao.rs AoResolution): `scale` full-resolution
    // pixels a side per cell (1 or 2), `outSize` cells; cell c stands for pixel c*scale.
    ivec2 outSize;
    int scale;
    // The view depth of a depth-buffer value d: depthB / (d + depthA) (the perspective's
    // z row: d = (depthA * z + depthB) / -z at view z).
    float depthA;
    float depthB;
} aoPc;

// A neighbour's weight in the denoise and the upsample falls to 0 at this distance from
// the pixel's tangent plane, as a fraction of the pixel's view depth: 2 % passes a floor
// seen at a grazing 10 degrees at 720p (a pixel steps 0.16 % of the depth there, 0.9 %
// off the plane over 2 pixels) and stops at any edge of more than a few centimetres at a
// metre.
const float AO_PLANE_TOLERANCE = 0.02;

// The full-resolution pixel that cell `c` of the occlusion's grid stands for.
ivec2 cell_pixel(ivec2 c) {
    return min(c * aoPc.scale, aoPc.size - 1);
}

vec3 view_position(vec2 p, float depth) {
    return vec3(aoPc.rayOrigin + aoPc.rayStep * p, -1.0) * depth;
}

// The position of pixel `q` from its view depth (its centre).
vec3 pixel_position(ivec2 q, float depth) {
    return view_position(vec2(q) + 0.5, depth);
}

#endif
