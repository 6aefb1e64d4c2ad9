#version 450
// The occlusion's fixed-pattern denoise (render/ao.rs): each pixel averages GTAO's raw
// visibility over the AO_PATTERN x AO_PATTERN tile around it (offsets -2..1), which holds
// every rotation of the pattern once, weighting each neighbour by how near it lies to
// the pixel's tangent plane, so that nothing across a depth edge bleeds in (no halos).
#include "gtao.glsl"

layout(local_size_x = AO_GROUP_SIZE, local_size_y = AO_GROUP_SIZE) in;
layout(set = 0, binding = 1, r32f) uniform readonly image2D aoRaw;
layout(set = 0, binding = 2, r32f) uniform writeonly image2D aoOut;

// A neighbour's weight falls to 0 at this distance from the pixel's tangent plane, as a
// fraction of the pixel's view depth: 2 % passes a floor seen at a grazing 10 degrees at
// 720p (a pixel steps 0.16 % of the depth there, 0.9 % off the plane over 2 pixels)
// and stops at any edge of more than a few centimetres at a metre.
const float DENOISE_PLANE_TOLERANCE = 0.02;
// The tile's first offset: -AO_PATTERN/2 (a 4-wide window around the pixel).
const int DENOISE_FIRST = -(AO_PATTERN / 2);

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
    float tolerance = DENOISE_PLANE_TOLERANCE * nd.w;
    float sum = 0.0;
    float weights = 0.0;
    for (int y = DENOISE_FIRST; y < DENOISE_FIRST + AO_PATTERN; ++y) {
        for (int x = DENOISE_FIRST; x < DENOISE_FIRST + AO_PATTERN; ++x) {
            ivec2 q = clamp(pixel + ivec2(x, y), ivec2(0), aoPc.size - 1);
            float d = imageLoad(normalDepth, q).w;
            if (!(d > 0.0)) {
                continue;
            }
            float off = abs(dot(nd.xyz, pixel_position(q, d) - P));
            float w = clamp(1.0 - off / tolerance, 0.0, 1.0);
            sum += w * imageLoad(aoRaw, q).r;
            weights += w;
        }
    }
    // The pixel itself always weighs 1, so `weights` >= 1.
    imageStore(aoOut, pixel, vec4(sum / weights));
}
