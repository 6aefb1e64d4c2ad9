#ifndef KAGAMI_SHADOW_RASTER_GLSL
#define KAGAMI_SHADOW_RASTER_GLSL
// The shadow maps rasterized by compute (render/shadow/raster.rs): what shadow_raster.comp
// (one invocation per caster triangle) and shadow_tiles.comp (the large triangles, one
// workgroup per 64x64-texel tile of each) share. Depths go into a buffer of one uint per
// texel, layer-major then row-major, by atomicMin on the bits of a depth in [0, 1]
// (non-negative floats order as their bits do); the pass then copies it into the depth
// array the shading samples, which is what the rasterizer would have left there:
//   - a texel is covered when its centre is inside the triangle, a centre on an edge
//     by exactly one of the two triangles sharing it (each edge's function is evaluated
//     from its lexicographically first vertex, so the two see the same value negated,
//     and the owning side is a rule on the edge's direction), so casters are watertight;
//   - the culling and winding are the pipeline's (render/renderer.rs build_caster: back
//     faces culled unless double-sided, front faces clockwise when mirrored), by the
//     sign of Vulkan's polygon area in framebuffer coordinates;
//   - the clip volume's near side (z >= 0) clips the triangle, its far side (z <= w)
//     and the layer's sides bound the texels tested;
//   - the depth bias is Vulkan's: the slope factor times the larger of |dz/dx| and
//     |dz/dy|, plus the constant factor times 2^(e - 23) for the largest depth's
//     exponent e (a float depth format), and the result clamped to [0, 1].
#extension GL_EXT_buffer_reference : require

// render/shadow/mod.rs SHADOW_DEPTH_BIAS (constant, slope) and render/shadow/raster.rs
// TRI_CAPACITY and ITEM_CAPACITY (the large triangles and their tiles that the lists
// have room for), as specialization constants.
layout(constant_id = 0) const float BIAS_CONSTANT = 4.0;
layout(constant_id = 1) const float BIAS_SLOPE = 2.0;
layout(constant_id = 2) const uint TRI_CAPACITY = 65536u;
layout(constant_id = 3) const uint ITEM_CAPACITY = 1048576u;

// A large triangle's tile side in texels (render/shadow/raster.rs TILE_TEXELS): one
// workgroup of TILE_GROUP_SIZE invocations tests its TILE_TEXELS² texels.
const uint TILE_TEXELS = 64u;
const uint TILE_GROUP_SIZE = 256u;
// A triangle whose texel box holds more than this many texels is left to
// shadow_tiles.comp (render/shadow/raster.rs SMALL_TEXELS): an invocation that tests
// a few hundred texels keeps pace with its neighbours; one that tests a floor's
// millions would hold its whole workgroup back.
const uint SMALL_TEXELS = 256u;
// An item slot that holds no tile (reserved by a triangle the list had no room for).
const uint NO_ITEM = 0xffffffffu;

layout(buffer_reference, std430, buffer_reference_align = 4) buffer ShadowDepths { uint d[]; };
// xyz: a vertex in framebuffer coordinates and depth; a.w: the layer (bits), b.w: the bias.
struct ShadowBigTri { vec4 a; vec4 b; vec4 c; };
layout(buffer_reference, std430, buffer_reference_align = 16) buffer ShadowBigTris { ShadowBigTri t[]; };
// x: the triangle, y: its tile (x | y << 16, in tiles of TILE_TEXELS).
layout(buffer_reference, std430, buffer_reference_align = 8) buffer ShadowItems { uvec2 i[]; };
layout(buffer_reference, std430, buffer_reference_align = 4) buffer ShadowCounts { uint tris; uint items; };

// The edge function of a -> b at p: positive on its left in a positively wound triangle.
// Evaluated from the lexicographically first endpoint, so that b -> a gives exactly its
// negation (`precise`: no contraction that could differ between the two shaders).
float shadow_edge(vec2 a, vec2 b, vec2 p) {
    bool swap = a.x > b.x || (a.x == b.x && a.y > b.y);
    vec2 s = swap ? b : a;
    vec2 t = swap ? a : b;
    precise float e = (t.x - s.x) * (p.y - s.y) - (t.y - s.y) * (p.x - s.x);
    return swap ? -e : e;
}

// Whether edge a -> b of a positively wound triangle covers the centres on it: true for
// exactly one of its two directions.
bool shadow_owns(vec2 a, vec2 b) {
    vec2 d = b - a;
    return d.y > 0.0 || (d.y == 0.0 && d.x < 0.0);
}

// The texel box of a triangle, clamped to a layer of `size` texels: the texels whose
// centres (i + 0.5) lie within its bounds. Empty when lo > hi.
void shadow_box(vec3 a, vec3 b, vec3 c, uint size, out ivec2 lo, out ivec2 hi) {
    vec2 mn = clamp(min(a.xy, min(b.xy, c.xy)), vec2(-1.0), vec2(float(size) + 1.0));
    vec2 mx = clamp(max(a.xy, max(b.xy, c.xy)), vec2(-1.0), vec2(float(size) + 1.0));
    lo = max(ivec2(ceil(mn - 0.5)), ivec2(0));
    hi = min(ivec2(floor(mx - 0.5)), ivec2(int(size) - 1));
}

// Writes the depth of positively wound triangle (a, b, c) (framebuffer coordinates and
// depth) plus `bias` at texel `t` of layer `layer`, if its centre is covered and its
// depth within the clip volume.
void shadow_texel(ShadowDepths depths, vec3 a, vec3 b, vec3 c, float bias, uint layer, uint size, ivec2 t) {
    vec2 p = vec2(t) + 0.5;
    float e0 = shadow_edge(b.xy, c.xy, p);
    float e1 = shadow_edge(c.xy, a.xy, p);
    float e2 = shadow_edge(a.xy, b.xy, p);
    bool in0 = e0 > 0.0 || (e0 == 0.0 && shadow_owns(b.xy, c.xy));
    bool in1 = e1 > 0.0 || (e1 == 0.0 && shadow_owns(c.xy, a.xy));
    bool in2 = e2 > 0.0 || (e2 == 0.0 && shadow_owns(a.xy, b.xy));
    if (!(in0 && in1 && in2)) {
        return;
    }
    float z = (e0 * a.z + e1 * b.z + e2 * c.z) / (e0 + e1 + e2);
    if (z < 0.0 || z > 1.0) {
        return;
    }
    float biased = clamp(z + bias, 0.0, 1.0);
    atomicMin(depths.d[(layer * size + uint(t.y)) * size + uint(t.x)], floatBitsToUint(biased));
}

// Vulkan's depth bias of a triangle (framebuffer coordinates and depth).
float shadow_bias(vec3 a, vec3 b, vec3 c) {
    float area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    float dzdx = ((b.z - a.z) * (c.y - a.y) - (c.z - a.z) * (b.y - a.y)) / area;
    float dzdy = ((c.z - a.z) * (b.x - a.x) - (b.z - a.z) * (c.x - a.x)) / area;
    float m = max(abs(dzdx), abs(dzdy));
    int e;
    frexp(max(abs(a.z), max(abs(b.z), abs(c.z))), e);
    // frexp's mantissa is in [0.5, 1): IEEE's exponent is e - 1, r = 2^(e - 1 - 23).
    float r = exp2(float(e - 24));
    return m * BIAS_SLOPE + r * BIAS_CONSTANT;
}

#endif
