#version 460
// The shadow maps rasterized by compute (render/shadow/raster.rs), second pass: the
// large triangles shadow_raster.comp listed, one TILE_TEXELS² tile of one triangle per
// workgroup at a time (the workgroups stride over the list, however long it grew),
// each invocation testing TILE_TEXELS² / TILE_GROUP_SIZE texels of it.
#include "shadow_raster.glsl"

layout(local_size_x = TILE_GROUP_SIZE) in;

// render/shadow/raster.rs TilesPc.
layout(push_constant) uniform TilesPc {
    ShadowDepths depths;
    ShadowBigTris tris;
    ShadowItems items;
    ShadowCounts counts;
    uint size;
} pc;

void main() {
    uint n = min(pc.counts.items, ITEM_CAPACITY);
    for (uint it = gl_WorkGroupID.x; it < n; it += gl_NumWorkGroups.x) {
        uvec2 item = pc.items.i[it];
        if (item.x == NO_ITEM) {
            continue;
        }
        ShadowBigTri t = pc.tris.t[item.x];
        uint layer = floatBitsToUint(t.a.w);
        ivec2 lo, hi;
        shadow_box(t.a.xyz, t.b.xyz, t.c.xyz, pc.size, lo, hi);
        ivec2 origin = ivec2(item.y & 0xffffu, item.y >> 16) * int(TILE_TEXELS);
        for (uint k = gl_LocalInvocationID.x; k < TILE_TEXELS * TILE_TEXELS; k += TILE_GROUP_SIZE) {
            ivec2 texel = origin + ivec2(k % TILE_TEXELS, k / TILE_TEXELS);
            if (all(greaterThanEqual(texel, lo)) && all(lessThanEqual(texel, hi))) {
                shadow_texel(pc.depths, t.a.xyz, t.b.xyz, t.c.xyz, t.b.w, layer, pc.size, texel);
            }
        }
    }
}
