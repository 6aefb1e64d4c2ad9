#version 460
// The shadow maps rasterized by compute (render/shadow/raster.rs), first pass: one
// invocation per caster triangle of every (layer, caster) draw of the frame. It projects
// the triangle into its layer, clips it by the near side of the clip volume, culls it as
// the pipeline would, and writes the texels of a small one itself; a large one goes to
// the list that shadow_tiles.comp rasterizes tile by tile (shadow_raster.glsl).
#include "shadow_raster.glsl"

// Invocations per workgroup (render/shadow/raster.rs RASTER_GROUP_SIZE).
const uint RASTER_GROUP_SIZE = 64u;
layout(local_size_x = RASTER_GROUP_SIZE) in;

// scene::Vertex in floats (position first).
const uint VERTEX_FLOATS = 14u;
// ShadowDraw.flags bits (render/shadow/raster.rs).
const uint DRAW_DOUBLE_SIDED = 1u;
const uint DRAW_MIRRORED = 2u;

layout(buffer_reference, std430, buffer_reference_align = 4) readonly buffer CasterVertices { float f[]; };
layout(buffer_reference, std430, buffer_reference_align = 4) readonly buffer CasterIndices { uint i[]; };

// render/shadow/raster.rs ShadowDraw: one caster into one layer.
struct ShadowDraw {
    mat4 modelToClip;      // the layer's world-to-clip times the instance's model-to-world
    CasterVertices vertices;
    CasterIndices indices;
    uint firstIndex;       // its triangles' first index (a shadow level's, or 0)
    uint triangleCount;
    uint firstGroup;       // workgroups of the draws before it
    uint layerFlags;       // layer | flags << 8
};
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer ShadowDraws { ShadowDraw d[]; };

// render/shadow/raster.rs RasterPc.
layout(push_constant) uniform RasterPc {
    ShadowDraws draws;
    ShadowDepths depths;
    ShadowBigTris tris;
    ShadowItems items;
    ShadowCounts counts;
    uint drawCount;
    uint size;             // texels per side of a layer
} pc;

vec3 to_framebuffer(vec4 c) {
    vec3 ndc = c.xyz / c.w;
    return vec3((ndc.xy * 0.5 + 0.5) * float(pc.size), ndc.z);
}

// Every texel of the box [lo, hi] that (a, b, c) covers.
void raster_box(vec3 a, vec3 b, vec3 c, float bias, uint layer, ivec2 lo, ivec2 hi) {
    for (int y = lo.y; y <= hi.y; y++) {
        for (int x = lo.x; x <= hi.x; x++) {
            shadow_texel(pc.depths, a, b, c, bias, layer, pc.size, ivec2(x, y));
        }
    }
}

// A positively wound triangle in framebuffer coordinates: written here when its box is
// small, else listed with its tiles (or written here after all when the lists are full).
void raster(vec3 a, vec3 b, vec3 c, uint layer) {
    ivec2 lo, hi;
    shadow_box(a, b, c, pc.size, lo, hi);
    if (any(greaterThan(lo, hi))) {
        return;
    }
    float bias = shadow_bias(a, b, c);
    uvec2 extent = uvec2(hi - lo) + 1u;
    if (extent.x * extent.y <= SMALL_TEXELS) {
        raster_box(a, b, c, bias, layer, lo, hi);
        return;
    }
    uvec2 t0 = uvec2(lo) / TILE_TEXELS;
    uvec2 t1 = uvec2(hi) / TILE_TEXELS;
    uint tiles = (t1.x - t0.x + 1u) * (t1.y - t0.y + 1u);
    uint tri = atomicAdd(pc.counts.tris, 1u);
    uint first = atomicAdd(pc.counts.items, tiles);
    bool room = tri < TRI_CAPACITY && first + tiles <= ITEM_CAPACITY;
    if (room) {
        pc.tris.t[tri] = ShadowBigTri(vec4(a, uintBitsToFloat(layer)), vec4(b, bias), vec4(c, 0.0));
    }
    uint k = first;
    for (uint ty = t0.y; ty <= t1.y; ty++) {
        for (uint tx = t0.x; tx <= t1.x; tx++) {
            if (k < ITEM_CAPACITY) {
                pc.items.i[k] = room ? uvec2(tri, tx | ty << 16) : uvec2(NO_ITEM);
            }
            k++;
        }
    }
    if (!room) {
        raster_box(a, b, c, bias, layer, lo, hi);
    }
}

// Culls and winds a projected triangle as the pipeline does, then rasterizes it.
void cull_and_raster(vec3 a, vec3 b, vec3 c, uint layer, uint flags) {
    // Twice Vulkan's polygon area is -area: counter-clockwise front faces have area < 0.
    float area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (area == 0.0 || isnan(area)) {
        return;
    }
    bool front = (flags & DRAW_MIRRORED) != 0u ? area > 0.0 : area < 0.0;
    if (!front && (flags & DRAW_DOUBLE_SIDED) == 0u) {
        return;
    }
    if (area < 0.0) {
        raster(a, c, b, layer);
    } else {
        raster(a, b, c, layer);
    }
}

void main() {
    uint group = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
    // The draw whose groups hold this one: the last with firstGroup <= group.
    uint lo = 0u;
    uint hi = pc.drawCount;
    while (hi - lo > 1u) {
        uint mid = (lo + hi) / 2u;
        if (pc.draws.d[mid].firstGroup <= group) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    ShadowDraw d = pc.draws.d[lo];
    uint t = (group - d.firstGroup) * RASTER_GROUP_SIZE + gl_LocalInvocationID.x;
    if (lo >= pc.drawCount || group < d.firstGroup || t >= d.triangleCount) {
        return;
    }
    uint layer = d.layerFlags & 0xffu;
    uint flags = d.layerFlags >> 8;
    vec4 v[3];
    for (uint k = 0u; k < 3u; k++) {
        uint base = d.indices.i[d.firstIndex + 3u * t + k] * VERTEX_FLOATS;
        vec3 p = vec3(d.vertices.f[base], d.vertices.f[base + 1u], d.vertices.f[base + 2u]);
        v[k] = d.modelToClip * vec4(p, 1.0);
    }
    // Clipped by z >= 0 (Sutherland-Hodgman against one plane): at most four vertices.
    vec4 poly[4];
    uint n = 0u;
    for (uint k = 0u; k < 3u; k++) {
        vec4 p = v[k];
        vec4 q = v[(k + 1u) % 3u];
        if (p.z >= 0.0) {
            poly[n++] = p;
        }
        if ((p.z >= 0.0) != (q.z >= 0.0)) {
            poly[n++] = mix(p, q, p.z / (p.z - q.z));
        }
    }
    if (n < 3u) {
        return;
    }
    for (uint k = 0u; k < n; k++) {
        // Past the near side a vertex behind the eye (w <= 0) means a projection the
        // maps never use: nothing is drawn rather than something wrong.
        if (!(poly[k].w > 0.0)) {
            return;
        }
    }
    vec3 a = to_framebuffer(poly[0]);
    for (uint k = 1u; k + 1u < n; k++) {
        cull_and_raster(a, to_framebuffer(poly[k]), to_framebuffer(poly[k + 1u]), layer, flags);
    }
}
