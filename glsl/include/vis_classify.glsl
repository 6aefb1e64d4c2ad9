// The visibility buffer's classification pass: one invocation per pixel, one SHADE_GROUP_SIZE²
// workgroup per tile. Each material found in the tile appends the tile once to its list
// and counts it in its indirect dispatch arguments (reset to (0, 1, 1) before the pass);
// pixels no triangle covers get the clear colour here, as no shading dispatch visits
// them. Included by vis_classify_rgba16f.comp and vis_classify_rgba32f.comp, which define
// SHADE_OUTPUT_FORMAT (the storage image's format qualifier must equal the target's).
#ifndef KAGAMI_VIS_CLASSIFY_GLSL
#define KAGAMI_VIS_CLASSIFY_GLSL

#define VISBUF_LISTS_ACCESS
#include "visbuf.glsl"
#include "specialization.glsl"

layout(set = SET_VISBUF, binding = VISBUF_OUTPUT, SHADE_OUTPUT_FORMAT) uniform writeonly image2D outColor;

// What no material is: the material slot of a pixel without a triangle (or off the frame).
const uint NO_MATERIAL = 0xffffffffu;
const uint TILE_PIXELS = SHADE_GROUP_SIZE * SHADE_GROUP_SIZE;

shared uint tileMaterial[TILE_PIXELS];

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    uint me = gl_LocalInvocationIndex;
    uint material = NO_MATERIAL;
    if (all(lessThan(pixel, imageSize(outColor)))) {
        uint id = imageLoad(visIds, pixel).r;
        if (id == 0u) {
            imageStore(outColor, pixel, vec4(CLEAR_RED, CLEAR_GREEN, CLEAR_BLUE, CLEAR_ALPHA));
        } else {
            material = visDraws.draws[vis_find_draw(id - 1u)].material;
        }
    }
    tileMaterial[me] = material;
    barrier();
    if (material == NO_MATERIAL) {
        return;
    }
    // The first invocation of the tile with this material appends the tile for it: one
    // global atomic per material and tile, not per pixel.
    for (uint j = 0u; j < me; j++) {
        if (tileMaterial[j] == material) {
            return;
        }
    }
    uint slot = atomicAdd(visArgs.groups[3u * material], 1u);
    visTiles.tile[material * visDraws.tileCount + slot] = gl_WorkGroupID.y * visDraws.tilesX + gl_WorkGroupID.x;
}

#endif
