#version 450
// The occlusion's inputs (render/ao.rs), from the prepass's depth buffer: each pixel's
// view depth, undone from the perspective's depth, and its view-space normal, from the
// positions of its neighbours (the depth buffer's own surface, which is what GTAO marches
// over). Along each axis the tangent is taken toward the side whose depth continues the
// pixel's plane (Turanszki 2021, "Improved normal reconstruction from depth"): a
// rasterized depth is affine across a triangle's pixels, so on one plane the neighbour's
// depth extrapolated by the next one lands on the pixel's own, and across an edge it
// does not. The prepass then writes 4 bytes a pixel (depth only) where it wrote 24.
#define AO_INPUTS_ACCESS writeonly
#include "gtao.glsl"

layout(local_size_x = AO_GROUP_SIZE, local_size_y = AO_GROUP_SIZE) in;
// A sampled depth image's whole view is a 2D array (vk/image.rs, as the shadow maps'):
// its one layer.
layout(set = 0, binding = 4) uniform sampler2DArray depthBuffer;

// The depth clear (the far plane): nothing was drawn at the pixel.
const float EMPTY_DEPTH = 1.0;
// A side that cannot be used: no neighbour there, or an empty one.
const float NO_SIDE = 1e30;
// A pixel's depth, or EMPTY_DEPTH outside the frame.
float fetch_depth(ivec2 q) {
    bool inside = all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, aoPc.size));
    return inside ? texelFetch(depthBuffer, ivec3(q, 0), 0).r : EMPTY_DEPTH;
}

float view_depth_of(float d) {
    return aoPc.depthB / (d + aoPc.depthA);
}

// How far a side's neighbours, at depths d1 (next) and d2 (after it), predict the
// pixel's depth `d0` off (0 on one plane), or NO_SIDE; a side with its first neighbour
// alone (the second outside the frame or empty) is taken only where the other side has
// none.
float side_error(float d1, float d2, float d0) {
    if (!(d1 < EMPTY_DEPTH)) {
        return NO_SIDE;
    }
    if (!(d2 < EMPTY_DEPTH)) {
        return NO_SIDE * 0.5;
    }
    return abs(2.0 * d1 - d2 - d0);
}

// The tangent of the surface at `pixel` (position P, depth d0) along `axis`, toward the
// better side (the neighbours' depths: f1, f2 along +axis, b1, b2 along -axis), or
// vec3(0) when neither side is drawn.
vec3 tangent(ivec2 pixel, ivec2 axis, vec3 P, float d0, float f1, float f2, float b1, float b2) {
    float forward = side_error(f1, f2, d0);
    float backward = side_error(b1, b2, d0);
    if (min(forward, backward) >= NO_SIDE) {
        return vec3(0.0);
    }
    if (forward <= backward) {
        return pixel_position(pixel + axis, view_depth_of(f1)) - P;
    }
    return P - pixel_position(pixel - axis, view_depth_of(b1));
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(pixel, aoPc.size))) {
        return;
    }
    float d0 = fetch_depth(pixel);
    if (!(d0 < EMPTY_DEPTH)) {
        imageStore(normalDepth, pixel, vec4(0.0, 0.0, 1.0, 0.0));
        imageStore(viewDepth, pixel, vec4(0.0));
        return;
    }
    float depth = view_depth_of(d0);
    vec3 P = pixel_position(pixel, depth);
    ivec2 x = ivec2(1, 0);
    ivec2 y = ivec2(0, 1);
    vec3 tx = tangent(pixel, x, P, d0, fetch_depth(pixel + x), fetch_depth(pixel + 2 * x), fetch_depth(pixel - x), fetch_depth(pixel - 2 * x));
    vec3 ty = tangent(pixel, y, P, d0, fetch_depth(pixel + y), fetch_depth(pixel + 2 * y), fetch_depth(pixel - y), fetch_depth(pixel - 2 * y));
    vec3 n = cross(ty, tx);
    float len = length(n);
    // A pixel with no drawn neighbour along an axis (a sliver): taken as facing the eye.
    n = len > 0.0 ? n / len : normalize(-P);
    // Toward the eye, whichever way the axes turn (the projection flips Y).
    if (dot(n, P) > 0.0) {
        n = -n;
    }
    imageStore(normalDepth, pixel, vec4(n, depth));
    imageStore(viewDepth, pixel, vec4(depth));
}
