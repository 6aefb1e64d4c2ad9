// The visibility buffer's shading pass, one indirect dispatch per material: workgroup g
// shades tile g of the material's list (vis_classify.glsl), each invocation its pixel if
// the pixel's triangle is of this material. It rebuilds the interpolants (visbuf.glsl)
// and runs the forward fragment stage's own code on them: shading_inputs (surface.glsl,
// with the analytic texture derivatives) and surface_radiance (surface_shade.glsl), with
// the material's set, push constants and specialization constants bound as forward binds
// them. alphaMode MASK was decided by the visibility pass; BLEND is drawn opaque.
// Included by visbuf_rgba16f.comp and visbuf_rgba32f.comp (SHADE_OUTPUT_FORMAT).
#ifndef KAGAMI_VISBUF_SHADE_GLSL
#define KAGAMI_VISBUF_SHADE_GLSL

#define KAGAMI_SURFACE_COMPUTE
#include "surface_shade.glsl"
#include "visbuf.glsl"

layout(set = SET_VISBUF, binding = VISBUF_OUTPUT, SHADE_OUTPUT_FORMAT) uniform writeonly image2D outColor;

void main() {
    uint material = materialPc.materialIndex;
    uint tile = visTiles.tile[material * visDraws.tileCount + gl_WorkGroupID.x];
    ivec2 pixel = ivec2(tile % visDraws.tilesX, tile / visDraws.tilesX) * SHADE_GROUP_SIZE + ivec2(gl_LocalInvocationID.xy);
    ivec2 size = imageSize(outColor);
    if (any(greaterThanEqual(pixel, size))) {
        return;
    }
    uint id = imageLoad(visIds, pixel).r;
    if (id == 0u) {
        return;
    }
    uint tri = id - 1u;
    uint d = vis_find_draw(tri);
    if (visDraws.draws[d].material != material) {
        return;
    }
    Interpolants v = vis_interpolants(d, tri - visDraws.draws[d].triangleBase, pixel, vec2(size));
    ShadingInputs si = shading_inputs(v);
    vec3 radiance = surface_radiance(si, v.worldPos, uvec2(pixel));
    imageStore(outColor, pixel, vec4(radiance, COVERED_ALPHA));
}

#endif
