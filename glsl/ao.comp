#version 450
// Ground-truth ambient occlusion (Jimenez, Wu, Pesce, Jarabo 2016, "Practical Real-Time
// Strategies for Accurate Indirect Occlusion"), from the occlusion prepass's view-space
// normal and depth (render/ao.rs): per pixel, AO_SLICES planes through the view vector,
// in each the two horizons found by marching AO_STEPS samples each way across the
// screen out to the world-space radius, and the cosine-weighted visible arc between them
// integrated in closed form (the paper's eq. 10, weighted by the projected normal's
// length as eq. 3 prescribes). Its slices and steps turn and shift by a fixed 4x4 pattern
// (no temporal accumulation: the same frame every run), which ao_denoise.comp averages.
// At half resolution (the default) one cell of 2x2 pixels marches, from its first pixel.
// Laid out as in Intel's XeGTAO (MIT), the paper's first author's reference.
#include "gtao.glsl"

layout(local_size_x = AO_GROUP_SIZE, local_size_y = AO_GROUP_SIZE) in;
layout(set = 0, binding = 1, r32f) uniform writeonly image2D aoRaw;

const float PI = 3.14159265358979;
const float HALF_PI = 1.57079632679490;
// Slices per pixel (each gives two directions); the 4x4 pattern and the denoise make it
// 16x as many per tile: 128 slices, 256 directions. tests/ao.rs's closed forms converge
// with 4 (0.002 along a crease); the floor under a sphere of the default scene stayed
// mottled with 4 (and with 4 and 12 steps), which 8 smooths.
const int AO_SLICES = 8;
// Samples per side of a slice. Quadratic spacing (s^2) puts them densest near the pixel,
// where the horizon of a contact or crease is decided.
const int AO_STEPS = 8;
// A sample closer than this many pixels is the pixel itself: marching starts beyond it.
const float AO_MIN_STEP_PIXELS = 1.3;
// Screen radii below this many pixels resolve nothing: the pixel is taken as unoccluded.
const float AO_MIN_RADIUS_PIXELS = 2.0;
// The sample's weight falls from 1 to 0 over this last fraction of the radius, so that
// an occluder entering the radius fades in instead of popping (XeGTAO's 0.615).
const float AO_FALLOFF = 0.615;
// 4x4 Bayer ordering: neighbouring pixels of the tile get distant rotations.
const int BAYER4[16] = int[16](0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5);
// Step offsets of the 16 rotations: a second ordering (k * STEP_STRIDE mod 16), odd and
// prime to 16 so that all 16 offsets occur and none repeats a neighbour's.
const int STEP_STRIDE = 7;
// A sample this many pixel footprints (the pixel's width at its depth) or less above the
// tangent plane is taken as lying on it: the rasterizer's interpolated depth strays from
// the true plane by a fraction of a footprint (measured on lavapipe: an open floor read
// 0.995 to 0.999 without this), which would raise horizons a little and darken open
// surfaces.
const float AO_PLANE_TOLERANCE_PIXELS = 0.25;
// Cosines are clamped into acos's domain (rounding can step past 1).
const float COS_LIMIT = 1.0;

void main() {
    // One cell of the occlusion's grid (a pixel at full resolution, a 2x2 block's first
    // pixel at half), marching over the full-resolution depths.
    ivec2 cell = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(cell, aoPc.outSize))) {
        return;
    }
    ivec2 pixel = cell_pixel(cell);
    vec4 nd = imageLoad(normalDepth, pixel);
    float depth = nd.w;
    // An empty pixel (depth 0) or a radius that covers too few pixels: unoccluded.
    if (!(depth > 0.0) || aoPc.radius * aoPc.pixelsPerUnit < AO_MIN_RADIUS_PIXELS * depth) {
        imageStore(aoRaw, cell, vec4(1.0));
        return;
    }
    float radiusPixels = aoPc.radius * aoPc.pixelsPerUnit / depth;
    vec3 P = pixel_position(pixel, depth);
    vec3 V = normalize(-P);
    vec3 N = nd.xyz;
    int k = BAYER4[(cell.y % AO_PATTERN) * AO_PATTERN + cell.x % AO_PATTERN];
    float sliceOffset = (float(k) + 0.5) / float(AO_PATTERN * AO_PATTERN);
    float stepOffset = (float((k * STEP_STRIDE) % (AO_PATTERN * AO_PATTERN)) + 0.5) / float(AO_PATTERN * AO_PATTERN);
    float falloffRange = AO_FALLOFF * aoPc.radius;
    float falloffMul = -1.0 / falloffRange;
    float falloffAdd = aoPc.radius / falloffRange;
    float minS = AO_MIN_STEP_PIXELS / radiusPixels;
    float planeTolerance = AO_PLANE_TOLERANCE_PIXELS * depth / aoPc.pixelsPerUnit;
    float visibility = 0.0;
    // Slices turn uniformly about V (the paper's integral over phi is about the view
    // vector): uniform screen angles would not be away from the frame's centre, and an
    // open plane there would read 0.4 % dark. t1, t2: a basis of the plane normal to V
    // (V.z > 0: the eye looks down -Z, so V is never along +X).
    vec3 t1 = normalize(vec3(1.0, 0.0, 0.0) - V.x * V);
    vec3 t2 = cross(V, t1);
    for (int slice = 0; slice < AO_SLICES; ++slice) {
        float phi = (float(slice) + sliceOffset) * PI / float(AO_SLICES);
        vec3 orthoDir = cos(phi) * t1 + sin(phi) * t2;
        // The slice's line on the screen: its direction at equal depth (z = 0), on
        // orthoDir's side, in pixels.
        vec3 d = orthoDir - (orthoDir.z / V.z) * V;
        vec2 omega = normalize(d.xy / aoPc.rayStep);
        vec3 axis = normalize(cross(orthoDir, V));
        vec3 projN = N - axis * dot(N, axis);
        float projLen = length(projN);
        if (!(projLen > 0.0)) {
            continue;
        }
        float signN = dot(orthoDir, projN) >= 0.0 ? 1.0 : -1.0;
        float cosN = clamp(dot(projN, V) / projLen, -COS_LIMIT, COS_LIMIT);
        float n = signN * acos(cosN);
        // The tangent plane's horizons: nothing occludes below them.
        float low0 = cos(n + HALF_PI);
        float low1 = cos(n - HALF_PI);
        float h0cos = low0;
        float h1cos = low1;
        for (int j = 0; j < AO_STEPS; ++j) {
            float s = (float(j) + stepOffset) / float(AO_STEPS);
            s = minS + s * s * (1.0 - minS);
            vec2 offset = omega * (s * radiusPixels);
            for (int side = 0; side < 2; ++side) {
                ivec2 q = ivec2(floor(vec2(pixel) + 0.5 + (side == 0 ? offset : -offset)));
                if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, aoPc.size))) {
                    continue;
                }
                float d = imageLoad(viewDepth, q).r;
                if (!(d > 0.0)) {
                    continue;
                }
                vec3 delta = pixel_position(q, d) - P;
                float dist = length(delta);
                if (!(dist > 0.0)) {
                    continue;
                }
                if (dot(N, delta) <= planeTolerance) {
                    continue;
                }
                float shc = dot(delta / dist, V);
                float weight = clamp(dist * falloffMul + falloffAdd, 0.0, 1.0);
                if (side == 0) {
                    h0cos = max(h0cos, mix(low0, shc, weight));
                } else {
                    h1cos = max(h1cos, mix(low1, shc, weight));
                }
            }
        }
        // Side 0 (+omega) lies toward +orthoDir: its horizon is the positive angle.
        float h1 = acos(clamp(h0cos, -COS_LIMIT, COS_LIMIT));
        float h0 = -acos(clamp(h1cos, -COS_LIMIT, COS_LIMIT));
        h0 = n + max(h0 - n, -HALF_PI);
        h1 = n + min(h1 - n, HALF_PI);
        float sinN = sin(n);
        float arc0 = (cosN + 2.0 * h0 * sinN - cos(2.0 * h0 - n)) * 0.25;
        float arc1 = (cosN + 2.0 * h1 * sinN - cos(2.0 * h1 - n)) * 0.25;
        visibility += projLen * (arc0 + arc1);
    }
    visibility /= float(AO_SLICES);
    imageStore(aoRaw, cell, vec4(clamp(visibility, 0.0, 1.0)));
}
