#version 450
// The half-resolution occlusion's depth-aware upsample (render/ao.rs): each pixel blends
// the (up to four) cells around it bilinearly, each weighted as well by how near the
// cell's pixel lies to the pixel's tangent plane (the denoise's test), so that an edge's
// occlusion stays on its own side. A pixel that is a cell's own takes that cell's value
// alone; one that no cell shares a plane with (a sliver) takes the nearest plane's.
#include "gtao.glsl"

layout(local_size_x = AO_GROUP_SIZE, local_size_y = AO_GROUP_SIZE) in;
layout(set = 0, binding = 1, r32f) uniform readonly image2D aoHalf;
layout(set = 0, binding = 2, r32f) uniform writeonly image2D aoOut;

// Below this total weight no cell shares the pixel's plane.
const float UPSAMPLE_MIN_WEIGHT = 1e-3;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(pixel, aoPc.size))) {
        return;
    }
    vec4 nd = imageLoad(normalDepth, pixel);
    if (!(nd.w > 0.0)) {
        imageStore(aoOut, pixel, vec4(1.0));
        return;
    }
    vec3 P = pixel_position(pixel, nd.w);
    float tolerance = AO_PLANE_TOLERANCE * nd.w;
    // Cell c stands for pixel 2c: an even coordinate is its cell's own, an odd one lies
    // halfway between two cells.
    ivec2 base = pixel / 2;
    ivec2 odd = pixel - 2 * base;
    float sum = 0.0;
    float weights = 0.0;
    float nearest = 1.0;
    float nearestOff = 1e30;
    for (int y = 0; y <= odd.y; ++y) {
        for (int x = 0; x <= odd.x; ++x) {
            ivec2 c = min(base + ivec2(x, y), aoPc.outSize - 1);
            ivec2 q = cell_pixel(c);
            float d = imageLoad(viewDepth, q).r;
            if (!(d > 0.0)) {
                continue;
            }
            float ao = imageLoad(aoHalf, c).r;
            float off = abs(dot(nd.xyz, pixel_position(q, d) - P));
            // Bilinear: 1 for the own cell, 1/2 or 1/4 for the cells an odd pixel lies between.
            float w = clamp(1.0 - off / tolerance, 0.0, 1.0) / float((odd.x + 1) * (odd.y + 1));
            sum += w * ao;
            weights += w;
            if (off < nearestOff) {
                nearestOff = off;
                nearest = ao;
            }
        }
    }
    imageStore(aoOut, pixel, vec4(weights > UPSAMPLE_MIN_WEIGHT ? sum / weights : nearest));
}
