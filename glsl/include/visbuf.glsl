// The visibility buffer's compute side (--path compute, render/visbuf.rs): the draw
// table, the lookup of a pixel's draw by its triangle id, and the rebuild of the
// interpolants mesh.vert hands the rasterizer, from the triangle's three vertices and
// the pixel's perspective-correct barycentrics. Included by vis_classify.glsl and
// visbuf_shade.glsl (8x8 workgroups, as shade.glsl's); the latter defines KAGAMI_SURFACE_COMPUTE for the rebuild.
#ifndef KAGAMI_VISBUF_GLSL
#define KAGAMI_VISBUF_GLSL

#extension GL_EXT_buffer_reference : require

#include "bindings.glsl"

// A mesh's streams, read through their device addresses (std430: tightly packed floats).
layout(buffer_reference, std430, buffer_reference_align = 4) readonly buffer VisVertices { float f[]; };
layout(buffer_reference, std430, buffer_reference_align = 4) readonly buffer VisIndices { uint i[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer VisColors { vec4 c[]; };
layout(buffer_reference, std430, buffer_reference_align = 8) readonly buffer VisUv1 { vec2 t[]; };

// One draw of the visibility pass, in the order drawn (gpu::VisDraw).
struct VisDraw {
    mat4 modelToWorld;   // ModelCb's, the same matrices mesh.vert multiplies by
    mat4 normalToWorld;
    VisVertices vertices;
    VisIndices indices;
    VisColors colors;    // VISDRAW_COLORS only
    VisUv1 uv1;          // VISDRAW_UV1 only
    uint triangleBase;   // global id of its first triangle (ids before it: earlier draws)
    uint material;       // index into the scene's materials: whose dispatch shades it
    uint flags;          // VISDRAW_*
    uint pad;
};

layout(std430, set = SET_VISBUF, binding = VISBUF_DRAWS) readonly buffer VisDraws {
    mat4 worldToView;    // the camera's, as in ModelCb
    mat4 viewToClip;
    uint drawCount;
    uint tilesX;         // SHADE_GROUP_SIZE-pixel tiles per row
    uint tileCount;      // tiles of the frame: each material's list has room for all
    uint pad;
    VisDraw draws[];
} visDraws;

layout(set = SET_VISBUF, binding = VISBUF_IDS, r32ui) uniform readonly uimage2D visIds;

// Per material m: the tiles holding one of its pixels, at tile[m * tileCount ...], as many
// as its dispatch arguments' x (args[3m], [3m+1] and [3m+2] are the x, y, z group counts of
// its indirect dispatch, y = z = 1). vis_classify.glsl writes them (VISBUF_LISTS_ACCESS
// empty), the shading pass reads them.
#ifndef VISBUF_LISTS_ACCESS
#define VISBUF_LISTS_ACCESS readonly
#endif
layout(std430, set = SET_VISBUF, binding = VISBUF_TILES) VISBUF_LISTS_ACCESS buffer VisTiles { uint tile[]; } visTiles;
layout(std430, set = SET_VISBUF, binding = VISBUF_ARGS) VISBUF_LISTS_ACCESS buffer VisArgs { uint groups[]; } visArgs;

layout(local_size_x = SHADE_GROUP_SIZE, local_size_y = SHADE_GROUP_SIZE, local_size_z = 1) in;

// The draw holding global triangle `tri`: the last whose triangleBase is at most `tri`
// (binary search; the bases ascend in draw order).
uint vis_find_draw(uint tri) {
    uint lo = 0u;
    uint hi = visDraws.drawCount - 1u;
    while (lo < hi) {
        uint mid = (lo + hi + 1u) >> 1u;
        if (visDraws.draws[mid].triangleBase <= tri) {
            lo = mid;
        } else {
            hi = mid - 1u;
        }
    }
    return lo;
}

#ifdef KAGAMI_SURFACE_COMPUTE
vec3 vis_vec3(VisVertices v, uint at) {
    return vec3(v.f[at], v.f[at + 1u], v.f[at + 2u]);
}

// Perspective-correct barycentrics of the point of the triangle that the ray through NDC
// point `ndc` meets, from the clip-space vertices' (x, y, w), columns of M: a point
// sum(b_i p_i) of the triangle lands on `ndc` when M b is parallel to (ndc, 1), so b is
// M^-1 (ndc, 1) scaled to sum 1. M^-1's rows are the cofactors `e` (over det M, which the
// scaling cancels). This holds whatever the vertices' w signs (homogeneous rasterization,
// Olano and Greer 1997): no division by a w that may be 0.
vec3 vis_barycentrics(vec3 e0, vec3 e1, vec3 e2, vec2 ndc) {
    vec3 r = vec3(ndc, 1.0);
    vec3 l = vec3(dot(e0, r), dot(e1, r), dot(e2, r));
    return l / (l.x + l.y + l.z);
}

// Interpolates `a` with barycentrics `b`.
#define VIS_LERP(b, a0, a1, a2) ((b).x * (a0) + (b).y * (a1) + (b).z * (a2))

// The interpolants of pixel `pixel` (of a `size` frame) on triangle `local` of draw `d`:
// each vertex transformed as mesh.vert does (same matrices, same order of operations),
// then interpolated at the pixel centre as the rasterizer does for a single sample. The
// UV derivatives are the change of the interpolated UV between neighbouring pixel
// centres along x and along y, on the triangle's plane (Burns and Hunt 2013's analytic
// derivatives: no neighbouring pixel needs to be on the triangle).
Interpolants vis_interpolants(uint d, uint local, ivec2 pixel, vec2 size) {
    VisDraw dr = visDraws.draws[d];
    vec3 pos[3];
    vec4 clip[3];
    uint idx[3];
    for (int k = 0; k < 3; k++) {
        idx[k] = dr.indices.i[3u * local + uint(k)];
        vec3 p = vis_vec3(dr.vertices, idx[k] * VERTEX_FLOATS + VERTEX_POSITION);
        vec4 world = dr.modelToWorld * vec4(p, 1.0);
        pos[k] = world.xyz;
        clip[k] = visDraws.viewToClip * (visDraws.worldToView * world);
    }
    vec3 c0 = clip[0].xyw;
    vec3 c1 = clip[1].xyw;
    vec3 c2 = clip[2].xyw;
    vec3 e0 = cross(c1, c2);
    vec3 e1 = cross(c2, c0);
    vec3 e2 = cross(c0, c1);
    // The pixel centre in NDC (the viewport covers the frame, y down as framebuffer y),
    // and one pixel's step in NDC along x and y.
    vec2 step = 2.0 / size;
    vec2 ndc = (vec2(pixel) + 0.5) * step - 1.0;
    vec3 b = vis_barycentrics(e0, e1, e2, ndc);
    // The derivatives as a rasterizer's 2x2 quad takes them, from the quad's first pixel
    // to its neighbours along x and y (all three on this triangle's plane, extrapolated
    // where the quad leaves the triangle, as helper invocations are): the quad's pixels
    // then choose the texture level the forward pass's implicit derivatives choose, up to
    // rounding. (The pixel's own forward difference differs from the quad's by the
    // perspective's second derivative, which at grazing angles moves the level visibly:
    // measured on lavapipe, textured spheres, standard: 4002 pixels more than 1e-3 apart
    // with it, 22 with the quad's.)
    vec2 quad = (vec2(pixel & ~1) + 0.5) * step - 1.0;
    vec3 bq = vis_barycentrics(e0, e1, e2, quad);
    vec3 bx = vis_barycentrics(e0, e1, e2, quad + vec2(step.x, 0.0)) - bq;
    vec3 by = vis_barycentrics(e0, e1, e2, quad + vec2(0.0, step.y)) - bq;

    Interpolants v;
    v.worldPos = VIS_LERP(b, pos[0], pos[1], pos[2]);
    // The normal frame is interpolated in the model's space and transformed once: the
    // transform is linear, so this is mesh.vert's per-vertex transform and the
    // rasterizer's interpolation up to rounding, for a third of the matrix products.
    vec3 n[3];
    vec3 t[3];
    vec3 bn[3];
    vec2 uv[3];
    for (int k = 0; k < 3; k++) {
        uint at = idx[k] * VERTEX_FLOATS;
        n[k] = vis_vec3(dr.vertices, at + VERTEX_NORMAL);
        t[k] = vis_vec3(dr.vertices, at + VERTEX_TANGENT);
        bn[k] = vis_vec3(dr.vertices, at + VERTEX_BINORMAL);
        uv[k] = vec2(dr.vertices.f[at + VERTEX_UV], dr.vertices.f[at + VERTEX_UV + 1u]);
    }
    v.normal = mat3(dr.normalToWorld) * VIS_LERP(b, n[0], n[1], n[2]);
    v.tangent = mat3(dr.modelToWorld) * VIS_LERP(b, t[0], t[1], t[2]);
    v.binormal = mat3(dr.modelToWorld) * VIS_LERP(b, bn[0], bn[1], bn[2]);
    v.uv = VIS_LERP(b, uv[0], uv[1], uv[2]);
    v.uvDx = VIS_LERP(bx, uv[0], uv[1], uv[2]);
    v.uvDy = VIS_LERP(by, uv[0], uv[1], uv[2]);
    v.color = vec4(1.0);
    if ((dr.flags & VISDRAW_COLORS) != 0u) {
        v.color = VIS_LERP(b, dr.colors.c[idx[0]], dr.colors.c[idx[1]], dr.colors.c[idx[2]]);
    }
    v.uv1 = v.uv;
    v.uv1Dx = v.uvDx;
    v.uv1Dy = v.uvDy;
    if ((dr.flags & VISDRAW_UV1) != 0u) {
        vec2 u0 = dr.uv1.t[idx[0]];
        vec2 u1 = dr.uv1.t[idx[1]];
        vec2 u2 = dr.uv1.t[idx[2]];
        v.uv1 = VIS_LERP(b, u0, u1, u2);
        v.uv1Dx = VIS_LERP(bx, u0, u1, u2);
        v.uv1Dy = VIS_LERP(by, u0, u1, u2);
    }
    // gl_FrontFacing: det M = dot(c0, e0) has the sign of the triangle's signed area in
    // framebuffer coordinates (times w0 w1 w2, positive where it is drawn). Vulkan's area
    // is -det/2 (y down): counter-clockwise front faces, the default, have det M < 0; a
    // mirrored draw's pipeline makes clockwise ones front instead.
    bool ccw = dot(c0, e0) < 0.0;
    v.frontFacing = ccw != ((dr.flags & VISDRAW_MIRRORED) != 0u);
    return v;
}
#endif

#endif
