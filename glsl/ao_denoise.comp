#version 450
// The occlusion's fixed-pattern denoise (render/ao.rs), on the occlusion's grid: each
// cell averages GTAO's raw visibility over the AO_PATTERN x AO_PATTERN cells around it
// (offsets -2..1), which hold every rotation of the pattern once, weighting each
// neighbour by how near its pixel lies to the cell's tangent plane, so that nothing
// across a depth edge bleeds in (no halos). At full resolution it writes the image that
// shading reads; at half, ao_upsample.comp's input.
#include "gtao.glsl"

layout(local_size_x = AO_GROUP_SIZE, local_size_y = AO_GROUP_SIZE) in;
layout(set = 0, binding = 1, r32f) uniform readonly image2D aoRaw;
layout(set = 0, binding = 2, r32f) uniform writeonly image2D aoOut;

// The tile's first offset: -AO_PATTERN/2 (a 4-wide window around the cell).
const int DENOISE_FIRST = -(AO_PATTERN / 2);

void main() {
    ivec2 cell = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(cell, aoPc.outSize))) {
        return;
    }
    ivec2 pixel = cell_pixel(cell);
    vec4 nd = imageLoad(normalDepth, pixel);
    if (!(nd.w > 0.0)) {
        imageStore(aoOut, cell, vec4(1.0));
        return;
    }
    vec3 P = pixel_position(pixel, nd.w);
    float tolerance = AO_PLANE_TOLERANCE * nd.w;
    float sum = 0.0;
    float weights = 0.0;
    for (int y = DENOISE_FIRST; y < DENOISE_FIRST + AO_PATTERN; ++y) {
        for (int x = DENOISE_FIRST; x < DENOISE_FIRST + AO_PATTERN; ++x) {
            ivec2 c = clamp(cell + ivec2(x, y), ivec2(0), aoPc.outSize - 1);
            ivec2 q = cell_pixel(c);
            float d = imageLoad(viewDepth, q).r;
            if (!(d > 0.0)) {
                continue;
            }
            float off = abs(dot(nd.xyz, pixel_position(q, d) - P));
            float w = clamp(1.0 - off / tolerance, 0.0, 1.0);
            sum += w * imageLoad(aoRaw, c).r;
            weights += w;
        }
    }
    // The cell itself always weighs 1, so `weights` >= 1.
    imageStore(aoOut, cell, vec4(sum / weights));
}
