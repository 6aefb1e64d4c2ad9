#version 450
// The path tracer (`--integrator path`, src/trace/path.rs): one sample per pixel per
// dispatch, added to one of two accumulation halves (even and odd sample indices; their
// difference is the noise estimate). Unidirectional path tracing with next-event
// estimation: every point and directional light by a shadow ray, the environment by
// importance sampling (env_sampling.glsl) combined with BSDF sampling by the power
// heuristic, emissive triangles where BSDF samples hit them. The BSDF is the raster's
// own per-light code (brdf.glsl's light_radiance and light_radiance_dielectric,
// standard_ms_extra, layers.glsl's sheen_light and clearcoat_light), evaluated for the
// sampled direction: what the raster pass computes for a light from L, this computes for
// every direction a path takes. Sampling: cosine for the diffuse lobe, GGX visible
// normals (Heitz 2018) for the specular and coat lobes, one lobe chosen per bounce by
// its estimated weight, the pdf the mixture's (one-sample MIS over lobes). Russian
// roulette after PATH_RR_DEPTH bounces.
#extension GL_GOOGLE_include_directive : require

#define SET_TRACE 0
#include "trace.glsl"
#include "env_sampling.glsl"
#include "brdf.glsl"
#include "layers.glsl"
#include "light.glsl"
#include "punctual.glsl"
#include "ibl.glsl"

// Bindings of SET_TRACE beside the BVH (0, 1) and the environment distribution (4);
// src/trace/path.rs BINDING_PATH_*.
#define BINDING_PATH_FRAME 2
#define BINDING_PATH_INSTANCES 3
#define BINDING_PATH_ENV_RADIANCE 5
#define BINDING_PATH_MATERIALS 6
#define BINDING_PATH_TEXTURES 7
#define BINDING_PATH_TEXELS 8
#define BINDING_PATH_VERTICES 9
#define BINDING_PATH_INDICES 10
#define BINDING_PATH_COLORS 11
#define BINDING_PATH_UV1 12
#define BINDING_PATH_LIGHTS 13
#define BINDING_PATH_ESS 14
#define BINDING_PATH_ACCUM 15
#define BINDING_PATH_COUNTERS 16
#define BINDING_PATH_EMITTERS 17

// 8x8 pixels a workgroup: neighbouring rays share BVH nodes.
#define PATH_GROUP 8
layout(local_size_x = PATH_GROUP, local_size_y = PATH_GROUP, local_size_z = 1) in;

// scene_data.rs PATH_NONE: no stream, no texture.
#define PATH_NONE 0xffffffffu
// PathFrame.options.y bits (path.rs FRAME_*).
#define FRAME_ENV 1u            // an environment lights the scene
#define FRAME_ENV_NEE 2u        // ... and is importance-sampled (off: BSDF sampling alone)
#define FRAME_MULTISCATTER 4u   // standard's multi-scatter compensation
#define FRAME_BACKGROUND_ENV 8u // camera rays that miss see the environment
#define FRAME_BACKGROUND_COLOR 16u // ... or PathFrame.background.rgb
#define FRAME_CUTOUTS 32u       // some material is MASK or BLEND (shadow rays test alpha)
#define FRAME_PASS_THROUGH 64u  // ... or single-sided (camera and bounce rays test each hit)
#define FRAME_THIN_TRANSMISSION 128u // some material is thin-walled transmissive (shadow rays pass it, dimmed)
#define FRAME_EMITTERS 256u     // emissive triangles are sampled as lights (Emitters)
// What some material of the scene has (none: its code is compiled out).
#define FRAME_ANY_TRANSMISSION 512u
#define FRAME_ANY_CLEARCOAT 1024u
#define FRAME_ANY_SHEEN 2048u
#define FRAME_ANY_DIELECTRIC 4096u
#define FRAME_ANY_TEXTURE 8192u

// The frame's FRAME_* bits and the shading model, as specialization constants (path.rs
// sets them when it builds the pipeline): a driver folds every test of them, so the code
// of a feature the scene does not use is not compiled (on lavapipe an unused transmission
// lobe and emitter sampling cost 40% of the pass).
layout(constant_id = 0) const uint PT_FLAGS = 0xffffffffu;
layout(constant_id = 1) const uint PT_MODEL = SHADING_STANDARD;
const bool PT_TRANSMISSION = (PT_FLAGS & FRAME_ANY_TRANSMISSION) != 0u;
const bool PT_CLEARCOAT = (PT_FLAGS & FRAME_ANY_CLEARCOAT) != 0u;
const bool PT_SHEEN = (PT_FLAGS & FRAME_ANY_SHEEN) != 0u;
const bool PT_DIELECTRIC = (PT_FLAGS & FRAME_ANY_DIELECTRIC) != 0u;
const bool PT_TEXTURES = (PT_FLAGS & FRAME_ANY_TEXTURE) != 0u;
// A shadow ray toward a point on an emitter stops this fraction short of it (the
// emitter's own surface must not count as the blocker).
#define PATH_SHADOW_SHORTEN (1.0 - 1e-4)
// scene_data.rs PMAT_* (PathMaterial.flags) and PTEX_* (PathTexture.flags).
#define PMAT_DOUBLE_SIDED 1u
#define PMAT_UNLIT 2u
#define PMAT_DIELECTRIC 4u
#define PMAT_CLEARCOAT 8u
#define PMAT_SHEEN 16u
#define PMAT_MASK 32u
#define PMAT_BLEND 64u
#define PMAT_NORMAL_MAP 128u
#define PMAT_CLEARCOAT_NORMAL 256u
#define PMAT_TRANSMISSION 512u  // KHR_materials_transmission
#define PMAT_VOLUME 1024u       // ... with KHR_materials_volume (else thin-walled)
#define PTEX_SRGB 1u
#define PTEX_LINEAR 2u
#define PTEX_WRAP_U_SHIFT 2u
#define PTEX_WRAP_V_SHIFT 4u
// Texture slots (bindings.glsl TEX_*, Material::textures order).
#define PTEX_ALBEDO 0
#define PTEX_NORMAL 1
#define PTEX_METALLIC_SMOOTH 2
#define PTEX_EMISSIVE 4
#define PTEX_CLEARCOAT 5
#define PTEX_CLEARCOAT_ROUGHNESS 6
#define PTEX_CLEARCOAT_NORMAL 7
#define PTEX_SHEEN_COLOR 8
#define PTEX_SHEEN_ROUGHNESS 9
#define PMAT_FLAGS_WORD 10
#define PMAT_TEXCOORD_WORD 11
#define PMAT_TRANSMISSION_WORD 12
// The transmission texture's UV slot (its transform rows and TEXCOORD_1 bit).
#define PTEX_TRANSMISSION 10

// Floats of one vertex (scene::Vertex) and where each attribute starts (bindings.glsl's
// VERTEX_*, repeated: that file's blocks are not this shader's).
#define PV_FLOATS 14u
#define PV_NORMAL 3u
#define PV_UV 6u
#define PV_TANGENT 8u
#define PV_BINORMAL 11u

// Russian roulette starts after this many bounces (the issue's 3), and keeps a path
// with probability at least PATH_RR_MIN_KEEP (a throughput near 0 still survives
// sometimes, so the estimate stays unbiased with a bounded weight 1/q).
#define PATH_RR_DEPTH 3u
#define PATH_RR_MIN_KEEP 0.05
// Surfaces a ray may pass through (alpha cut-outs, single-sided back faces) before it is
// taken as blocked: far above any real stack of leaves, a bound on the loop.
#define PATH_MAX_PASS_THROUGH 64
// Lobe probabilities are kept at least this (a lobe with weight never sampled would be
// missing from the estimator wherever the weight guess is wrong).
#define PATH_MIN_LOBE 0.05
// Ray origins are moved off the surface by Waechter and Binder's method (Ray Tracing Gems,
// ch. 6): integer ulps of the position along the normal, a fixed float step near 0.
#define OFFSET_ORIGIN (1.0 / 32.0)
#define OFFSET_FLOAT_SCALE (1.0 / 65536.0)
#define OFFSET_INT_SCALE 256.0
// Rec. 709 luminance (env_sampling.rs LUMINANCE).
#define PATH_LUMINANCE vec3(0.2126, 0.7152, 0.0722)
// 1/255: an 8-bit texel's step.
#define UNORM8 (1.0 / 255.0)

struct PathFrame {
    vec4 eye;        // xyz; w: tan(vertical fov / 2)
    vec4 forward;    // xyz unit; w: aspect (width / height)
    vec4 right;      // xyz unit
    vec4 up;         // xyz unit
    uvec4 size;      // width, height, max bounces, light count
    uvec4 options;   // x: seed, y: FRAME_*, z: shading model, w: Ess table size
    vec4 background; // rgb: FRAME_BACKGROUND_COLOR's; a: the sample clamp (0: off)
    vec4 env;        // x: intensity; y, z: the radiance map's width, height; w: the emitters' total weight
};

struct PathInstance {
    mat4 modelToWorld;
    mat4 normalToWorld;
    uint vertexBase;
    uint indexBase;
    uint colorBase;
    uint uv1Base;
    uint material;
    uint flags;      // 1: mirrored
    uint pad0;
    uint pad1;
};

struct PathMaterial {
    vec4 baseColor;
    vec4 emissive;      // rgb; a: alpha cutoff
    vec4 params;        // metallic, smoothness, normal scale, clearcoat normal scale
    vec4 dielectric;    // ior, specular weight, clearcoat factor, clearcoat roughness
    vec4 specularColor; // rgb
    vec4 sheen;         // rgb colour, a roughness
    vec4 transmission;  // x: KHR_materials_transmission factor; y: attenuation distance (0: none)
    vec4 attenuation;   // rgb: KHR_materials_volume attenuation colour
    uint textures[16];  // per slot (PATH_NONE: none), then flags, TEXCOORD_1 bits, transmission texture
    vec4 uvTransform[22];
};

struct PathTexture {
    uint offset;
    uint width;
    uint height;
    uint flags;
};

layout(std430, set = SET_TRACE, binding = BINDING_PATH_FRAME) readonly buffer Frame { PathFrame frame; };
layout(std430, set = SET_TRACE, binding = BINDING_PATH_INSTANCES) readonly buffer Instances { PathInstance instances[]; };
layout(std430, set = SET_TRACE, binding = BINDING_PATH_ENV_RADIANCE) readonly buffer EnvRadiance { vec4 envRadiance[]; };
layout(std430, set = SET_TRACE, binding = BINDING_PATH_MATERIALS) readonly buffer Materials { PathMaterial materials[]; };
layout(std430, set = SET_TRACE, binding = BINDING_PATH_TEXTURES) readonly buffer Textures { PathTexture textures[]; };
layout(std430, set = SET_TRACE, binding = BINDING_PATH_TEXELS) readonly buffer Texels { uint texels[]; };
layout(std430, set = SET_TRACE, binding = BINDING_PATH_VERTICES) readonly buffer Vertices { float vertices[]; };
layout(std430, set = SET_TRACE, binding = BINDING_PATH_INDICES) readonly buffer Indices { uint indices[]; };
layout(std430, set = SET_TRACE, binding = BINDING_PATH_COLORS) readonly buffer Colors { vec4 colors[]; };
layout(std430, set = SET_TRACE, binding = BINDING_PATH_UV1) readonly buffer Uv1 { vec2 uv1s[]; };
layout(std430, set = SET_TRACE, binding = BINDING_PATH_LIGHTS) readonly buffer Lights { Light lights[]; };
// The white conductor's single-scatter albedo E_ss(N.V, perceptual roughness) on an
// n x n grid (path.rs ess_table), for standard's multi-scatter compensation.
layout(std430, set = SET_TRACE, binding = BINDING_PATH_ESS) readonly buffer Ess { float ess[]; };
// Per pixel two sums (even, odd sample indices) of (radiance, coverage).
layout(std430, set = SET_TRACE, binding = BINDING_PATH_ACCUM) buffer Accum { vec4 accum[]; };

// The emissive triangles (path.rs emitters): their count, their BVH triangle indices,
// then count + 1 CDF values (float bits) over area x emissive luminance.
layout(std430, set = SET_TRACE, binding = BINDING_PATH_EMITTERS) readonly buffer Emitters {
    uint emitterCount;
    uint emitterPad0;
    uint emitterPad1;
    uint emitterPad2;
    uint emitterData[];
};

// Rays traced: a 64-bit count as two words (low, high), one atomic add per invocation.
layout(std430, set = SET_TRACE, binding = BINDING_PATH_COUNTERS) buffer Counters { uint rayCount[2]; };

layout(push_constant, std430) uniform PathPc {
    uint sampleIndex;
} pc;

// ---------------------------------------------------------------- random numbers

// A PCG stream per (pixel, sample, seed): each draw advances the state by one LCG step
// and outputs its permuted hash (ibl.glsl pcg_hash's output function).
uint rngState;
// Rays this invocation traced (every closest-hit and any-hit query).
uint raysTraced = 0u;

void rng_init(uvec2 pixel, uint sampleIndex, uint seed) {
    rngState = pcg_hash(pixel.x ^ pcg_hash(pixel.y ^ pcg_hash(sampleIndex ^ pcg_hash(seed))));
}

float rnd() {
    rngState = rngState * 747796405u + 2891336453u;
    uint word = ((rngState >> ((rngState >> 28u) + 4u)) ^ rngState) * 277803737u;
    return hash_unit((word >> 22u) ^ word);
}

// ---------------------------------------------------------------- textures

float srgb_to_linear(float c) {
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

vec4 texel_at(PathTexture t, int x, int y) {
    uint w = texels[t.offset + uint(y) * t.width + uint(x)];
    vec4 c = vec4(float(w & 0xffu), float((w >> 8u) & 0xffu), float((w >> 16u) & 0xffu), float(w >> 24u)) * UNORM8;
    if ((t.flags & PTEX_SRGB) != 0u) {
        c.rgb = vec3(srgb_to_linear(c.r), srgb_to_linear(c.g), srgb_to_linear(c.b));
    }
    return c;
}

// Texel coordinate i of n under wrap mode `mode` (0 repeat, 1 mirrored repeat, 2 clamp).
int wrap_index(int i, int n, uint mode) {
    if (mode == 2u) {
        return clamp(i, 0, n - 1);
    }
    if (mode == 1u) {
        int period = 2 * n;
        int m = ((i % period) + period) % period;
        return m < n ? m : period - 1 - m;
    }
    return ((i % n) + n) % n;
}

// Texture `id` at uv, level 0: bilinear (sRGB decoded before the weights, as a sampler
// of an sRGB view filters) or nearest, with the sampler's wrap modes.
vec4 tex_sample(uint id, vec2 uv) {
    PathTexture t = textures[id];
    uint wu = (t.flags >> PTEX_WRAP_U_SHIFT) & 3u;
    uint wv = (t.flags >> PTEX_WRAP_V_SHIFT) & 3u;
    int w = int(t.width);
    int h = int(t.height);
    // Far outside [0, 1] the float texel position loses its fraction: reduce repeating
    // coordinates first (clamped ones need no reduction).
    vec2 st = uv;
    if (wu == 0u) st.x = fract(st.x);
    if (wv == 0u) st.y = fract(st.y);
    if (wu == 1u) st.x = st.x - 2.0 * floor(st.x * 0.5);
    if (wv == 1u) st.y = st.y - 2.0 * floor(st.y * 0.5);
    vec2 p = st * vec2(float(w), float(h));
    if ((t.flags & PTEX_LINEAR) == 0u) {
        int x = wrap_index(int(floor(p.x)), w, wu);
        int y = wrap_index(int(floor(p.y)), h, wv);
        return texel_at(t, x, y);
    }
    p -= 0.5;
    vec2 f = fract(p);
    ivec2 i0 = ivec2(floor(p));
    int x0 = wrap_index(i0.x, w, wu);
    int x1 = wrap_index(i0.x + 1, w, wu);
    int y0 = wrap_index(i0.y, h, wv);
    int y1 = wrap_index(i0.y + 1, h, wv);
    vec4 a = mix(texel_at(t, x0, y0), texel_at(t, x1, y0), f.x);
    vec4 b = mix(texel_at(t, x0, y1), texel_at(t, x1, y1), f.x);
    return mix(a, b, f.y);
}

// ---------------------------------------------------------------- the environment

// The environment's radiance toward world direction d: the texel the distribution's
// pdf reads (nearest, so that sampling density and radiance agree texel for texel).
vec3 env_radiance_at(vec3 d) {
    vec3 e = envFromWorldDir(d);
    float st = sqrt(e.x * e.x + e.z * e.z);
    float u = fract(envAtan2(e.x, -e.z) / (2.0 * ENV_PI) + 0.5);
    float v = envAtan2(st, e.y) / ENV_PI;
    uint w = uint(frame.env.y);
    uint h = uint(frame.env.z);
    uint x = min(uint(u * float(w)), w - 1u);
    uint y = min(uint(v * float(h)), h - 1u);
    return envRadiance[y * w + x].rgb * frame.env.x;
}

// ---------------------------------------------------------------- surfaces

// What a hit point shades with: the raster's ShadingInputs (surface.glsl) for one path
// vertex, with the geometric normal beside them.
struct Hit {
    vec3 pos;
    vec3 ng;          // geometric normal, on the side the ray came from
    Surface s;        // N, V, albedo, metallic, smoothness as the raster shades them
    vec3 emissive;
    float alpha;
    uint material;
    uint flags;       // PathMaterial flags
    float clearcoat;
    float clearcoatRoughness;
    vec3 clearcoatN;
    vec3 sheenColor;
    float sheenRoughness;
    bool passThrough; // a single-sided back face: the ray goes on as if nothing was there
    bool front;       // the ray met the face's front (enters a volume) or back (leaves it)
    float transmission; // KHR_materials_transmission at the point (0: none)
};

vec3 pvec3(uint at) {
    return vec3(vertices[at], vertices[at + 1u], vertices[at + 2u]);
}

// Texture slot k's UV: its texCoord set, through its KHR_texture_transform rows.
vec2 slot_uv(PathMaterial m, int k, vec2 uv0, vec2 uv1) {
    vec2 uv = ((m.textures[PMAT_TEXCOORD_WORD] >> uint(k)) & 1u) != 0u ? uv1 : uv0;
    vec3 h = vec3(uv, 1.0);
    return vec2(dot(m.uvTransform[2 * k].xyz, h), dot(m.uvTransform[2 * k + 1].xyz, h));
}

// Slot k's texel, or white where the material has no texture there (the raster's
// default textures are white, and the factor alone is then the value).
vec4 slot_sample(PathMaterial m, int k, vec2 uv0, vec2 uv1) {
    uint id = m.textures[k];
    return (!PT_TEXTURES || id == PATH_NONE) ? vec4(1.0) : tex_sample(id, slot_uv(m, k, uv0, uv1));
}

vec3 path_normalize(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    return l2 > 1e-24 ? v * inversesqrt(l2) : fallback;
}

// The surface at hit `h` of a ray along `dir`: interpolated as the raster's vertex stage
// and rasterizer would, then the material read as shading_inputs reads it.
Hit surface_at(TraceHit th, vec3 dir) {
    TraceTriangle tri = bvhTriangles[th.triangle];
    PathInstance inst = instances[tri.instanceIndex];
    PathMaterial m = materials[inst.material];
    Hit h;
    h.material = inst.material;
    h.flags = m.textures[PMAT_FLAGS_WORD];
    vec3 b = vec3(1.0 - th.b1 - th.b2, th.b1, th.b2);
    h.pos = b.x * tri.p0 + b.y * tri.p1 + b.z * tri.p2;
    vec3 faceN = cross(tri.p1 - tri.p0, tri.p2 - tri.p0);
    // A mirroring transform turns the model's counter-clockwise fronts clockwise.
    if ((inst.flags & 1u) != 0u) {
        faceN = -faceN;
    }
    faceN = path_normalize(faceN, -dir);
    bool front = dot(faceN, dir) < 0.0;
    bool doubleSided = (h.flags & PMAT_DOUBLE_SIDED) != 0u;
    // A volume's back faces are its inside's boundary, met by rays leaving it.
    bool volume = (h.flags & PMAT_VOLUME) != 0u;
    h.passThrough = !front && !doubleSided && !volume;
    h.front = front;
    uint idx[3];
    for (int k = 0; k < 3; k++) {
        idx[k] = indices[inst.indexBase + 3u * tri.triangleIndex + uint(k)];
    }
    vec3 n = vec3(0.0);
    vec3 t = vec3(0.0);
    vec3 bn = vec3(0.0);
    vec2 uv = vec2(0.0);
    for (int k = 0; k < 3; k++) {
        uint at = (inst.vertexBase + idx[k]) * PV_FLOATS;
        n += b[k] * pvec3(at + PV_NORMAL);
        t += b[k] * pvec3(at + PV_TANGENT);
        bn += b[k] * pvec3(at + PV_BINORMAL);
        uv += b[k] * vec2(vertices[at + PV_UV], vertices[at + PV_UV + 1u]);
    }
    vec4 color = vec4(1.0);
    if (inst.colorBase != PATH_NONE) {
        color = b.x * colors[inst.colorBase + idx[0]] + b.y * colors[inst.colorBase + idx[1]] + b.z * colors[inst.colorBase + idx[2]];
    }
    vec2 uv1 = uv;
    if (inst.uv1Base != PATH_NONE) {
        uv1 = b.x * uv1s[inst.uv1Base + idx[0]] + b.y * uv1s[inst.uv1Base + idx[1]] + b.z * uv1s[inst.uv1Base + idx[2]];
    }
    vec3 geomN = path_normalize(mat3(inst.normalToWorld) * n, faceN);
    vec3 tangent = mat3(inst.modelToWorld) * t;
    vec3 binormal = mat3(inst.modelToWorld) * bn;
    // glTF doubleSided: a back face is the front of a surface facing the other way.
    if ((doubleSided || volume) && !front) {
        geomN = -geomN;
        tangent = -tangent;
        binormal = -binormal;
        faceN = -faceN;
    }
    // The geometric normal on the side the ray came from.
    h.ng = dot(faceN, dir) < 0.0 ? faceN : -faceN;
    vec4 albedo = m.baseColor * slot_sample(m, PTEX_ALBEDO, uv, uv1) * color;
    vec3 N = geomN;
    if ((h.flags & PMAT_NORMAL_MAP) != 0u) {
        vec3 local = (slot_sample(m, PTEX_NORMAL, uv, uv1).xyz - 0.5) * 2.0;
        local.xy *= m.params.z;
        N = path_normalize(tangent * local.x + binormal * local.y + geomN * local.z, geomN);
    }
    vec4 ms = slot_sample(m, PTEX_METALLIC_SMOOTH, uv, uv1);
    h.s.N = N;
    h.s.V = -dir;
    h.s.albedo = albedo.rgb;
    h.s.metallic = ms.r * m.params.x;
    h.s.smoothness = ms.a * m.params.y;
    h.alpha = albedo.a;
    h.emissive = m.emissive.rgb * slot_sample(m, PTEX_EMISSIVE, uv, uv1).rgb;
    h.clearcoat = 0.0;
    h.clearcoatRoughness = 0.0;
    h.clearcoatN = geomN;
    if (PT_CLEARCOAT && (h.flags & PMAT_CLEARCOAT) != 0u) {
        h.clearcoat = m.dielectric.z * slot_sample(m, PTEX_CLEARCOAT, uv, uv1).r;
        h.clearcoatRoughness = m.dielectric.w * slot_sample(m, PTEX_CLEARCOAT_ROUGHNESS, uv, uv1).g;
        if ((h.flags & PMAT_CLEARCOAT_NORMAL) != 0u) {
            vec3 local = (slot_sample(m, PTEX_CLEARCOAT_NORMAL, uv, uv1).xyz - 0.5) * 2.0;
            local.xy *= m.params.w;
            h.clearcoatN = path_normalize(tangent * local.x + binormal * local.y + geomN * local.z, geomN);
        }
    }
    h.transmission = 0.0;
    if (PT_TRANSMISSION && (h.flags & PMAT_TRANSMISSION) != 0u) {
        uint tid = m.textures[PMAT_TRANSMISSION_WORD];
        float tex = tid == PATH_NONE ? 1.0 : tex_sample(tid, slot_uv(m, PTEX_TRANSMISSION, uv, uv1)).r;
        h.transmission = clamp(m.transmission.x * tex, 0.0, 1.0);
    }
    h.sheenColor = vec3(0.0);
    h.sheenRoughness = 0.0;
    if (PT_SHEEN && (h.flags & PMAT_SHEEN) != 0u) {
        h.sheenColor = m.sheen.rgb * slot_sample(m, PTEX_SHEEN_COLOR, uv, uv1).rgb;
        h.sheenRoughness = m.sheen.a * slot_sample(m, PTEX_SHEEN_ROUGHNESS, uv, uv1).a;
    }
    return h;
}

// Whether the ray passes through the surface it hit: a single-sided back face (the
// raster culls it), an alpha MASK texel below the cutoff, or BLEND's stochastic
// transparency (kept with probability alpha).
bool passes_through(Hit h) {
    if (h.passThrough) {
        return true;
    }
    if ((h.flags & PMAT_MASK) != 0u) {
        return h.alpha < materials[h.material].emissive.a;
    }
    if ((h.flags & PMAT_BLEND) != 0u) {
        return rnd() >= h.alpha;
    }
    return false;
}

// ---------------------------------------------------------------- rays

// The origin of a ray leaving `p` to the side of `n` (Waechter and Binder 2019).
vec3 offset_ray(vec3 p, vec3 n) {
    ivec3 of = ivec3(OFFSET_INT_SCALE * n);
    vec3 pi = vec3(intBitsToFloat(floatBitsToInt(p.x) + (p.x < 0.0 ? -of.x : of.x)),
                   intBitsToFloat(floatBitsToInt(p.y) + (p.y < 0.0 ? -of.y : of.y)),
                   intBitsToFloat(floatBitsToInt(p.z) + (p.z < 0.0 ? -of.z : of.z)));
    return vec3(abs(p.x) < OFFSET_ORIGIN ? p.x + OFFSET_FLOAT_SCALE * n.x : pi.x,
                abs(p.y) < OFFSET_ORIGIN ? p.y + OFFSET_FLOAT_SCALE * n.y : pi.y,
                abs(p.z) < OFFSET_ORIGIN ? p.z + OFFSET_FLOAT_SCALE * n.z : pi.z);
}

// The closest surface along the ray that the ray does not pass through (see
// passes_through), or a hit with triangle TRACE_NO_HIT. `h` is its surface.
TraceHit trace_surface(inout vec3 origin, vec3 dir, out Hit h) {
    for (int i = 0; i < PATH_MAX_PASS_THROUGH; i++) {
        TraceHit th = traceClosest(origin, dir, 0.0, 3.0e38);
        raysTraced++;
        if (th.triangle == TRACE_NO_HIT) {
            return th;
        }
        h = surface_at(th, dir);
        if ((PT_FLAGS & FRAME_PASS_THROUGH) == 0u || !passes_through(h)) {
            return th;
        }
        // Beyond the surface, on the far side of its face.
        origin = offset_ray(h.pos, -h.ng);
    }
    TraceHit none;
    none.t = 0.0;
    none.triangle = TRACE_NO_HIT;
    none.b1 = 0.0;
    none.b2 = 0.0;
    return none;
}

// The dielectric's Fresnel (KHR_materials_ior / _specular as fresnel_mix_specular) at a
// cosine `c`, per channel.
vec3 dielectric_fresnel(vec3 f0d, float f90d, float c) {
    return f0d + (vec3(f90d) - f0d) * float(pow5(real(1.0 - clamp(c, 0.0, 1.0))));
}

// What a thin-walled transmissive surface lets through along a straight line at cosine
// `c` to its normal: the transmission weight of glTF's dielectric, (1 - metallic) t
// (1 - F) base colour (a smooth sheet: no refraction, no blur).
vec3 thin_transmittance(Hit h, float c) {
    PathMaterial m = materials[h.material];
    vec3 f0d = vec3(float(f0_from_ior(DIELECTRIC_IOR)));
    float f90d = 1.0;
    if (PT_DIELECTRIC && (h.flags & PMAT_DIELECTRIC) != 0u) {
        f0d = min(vec3(float(f0_from_ior(m.dielectric.x))) * m.specularColor.rgb, vec3(1.0)) * m.dielectric.y;
        f90d = m.dielectric.y;
    }
    float metal = clamp(float(h.s.metallic), 0.0, 1.0);
    return (1.0 - metal) * h.transmission * (vec3(1.0) - dielectric_fresnel(f0d, f90d, c)) * clamp(vec3(h.s.albedo), 0.0, 1.0);
}

// What reaches `origin` along `dir` from `tmax` away: 1 where nothing is in between, 0
// where something opaque is. With cut-outs, surfaces the ray passes through are skipped
// (alpha MASK and BLEND, the latter stochastically); thin-walled transmissive surfaces
// dim it by their transmission; single-sided back faces and volumes block (a closed
// object's shadow; refraction cannot be followed by a straight shadow ray).
vec3 transmittance(vec3 origin, vec3 dir, float tmax) {
    if ((PT_FLAGS & (FRAME_CUTOUTS | FRAME_THIN_TRANSMISSION)) == 0u) {
        raysTraced++;
        return traceAny(origin, dir, 0.0, tmax) ? vec3(0.0) : vec3(1.0);
    }
    vec3 o = origin;
    float left = tmax;
    vec3 T = vec3(1.0);
    for (int i = 0; i < PATH_MAX_PASS_THROUGH; i++) {
        TraceHit th = traceClosest(o, dir, 0.0, left);
        raysTraced++;
        if (th.triangle == TRACE_NO_HIT) {
            return T;
        }
        Hit h = surface_at(th, dir);
        h.passThrough = false;
        if (!passes_through(h)) {
            if ((h.flags & (PMAT_TRANSMISSION | PMAT_VOLUME)) != PMAT_TRANSMISSION || h.transmission <= 0.0) {
                return vec3(0.0);
            }
            T *= thin_transmittance(h, abs(dot(vec3(h.s.N), dir)));
            if (!(max(T.r, max(T.g, T.b)) > 0.0)) {
                return vec3(0.0);
            }
        }
        vec3 next = offset_ray(h.pos, -h.ng);
        left -= length(next - o);
        o = next;
        if (left <= 0.0) {
            return T;
        }
    }
    return vec3(0.0);
}

// ---------------------------------------------------------------- the BSDF

// E_ss of the white conductor at (N.V, perceptual roughness), bilinear in the table.
float ess_lookup(float NoV, float roughness) {
    uint n = frame.options.w;
    vec2 p = clamp(vec2(NoV, roughness), 0.0, 1.0) * float(n - 1u);
    uvec2 i0 = uvec2(min(floor(p), vec2(float(n - 2u))));
    vec2 f = p - vec2(i0);
    float a = mix(ess[i0.y * n + i0.x], ess[i0.y * n + i0.x + 1u], f.x);
    float c = mix(ess[(i0.y + 1u) * n + i0.x], ess[(i0.y + 1u) * n + i0.x + 1u], f.x);
    return mix(a, c, f.y);
}

// What the layers of a hit need once per vertex (their view-dependent factors).
struct Lobes {
    float rough;      // base perceptual roughness (clamped as ggx_geometry)
    float alpha;
    float NoV;
    float ess;        // E_ss for the compensation
    vec3 f0d;         // the dielectric's f0 and f90 (KHR_materials_ior / _specular)
    float f90d;
    float sheenAlpha;
    float sheenPeak;
    float sheenScale; // 1 - peak E_sheen(N.V)
    float coatAlpha;
    float coatNoV;
    float coatScale;  // 1 - c F_coat(N_c.V)
    float pDiffuse;   // lobe selection probabilities
    float pSpecular;
    float pCoat;
    float pTransmit;
};

Lobes lobes_of(Hit h) {
    Lobes o;
    vec3 N = vec3(h.s.N);
    vec3 V = vec3(h.s.V);
    o.rough = max(1.0 - clamp(float(h.s.smoothness), 0.0, 1.0), float(MIN_PERCEPTUAL_ROUGHNESS));
    o.alpha = o.rough * o.rough;
    o.NoV = max(clamp(dot(N, V), 0.0, 1.0), float(MIN_N_DOT_V));
    o.ess = 1.0;
    o.f0d = vec3(float(f0_from_ior(DIELECTRIC_IOR)));
    o.f90d = 1.0;
    PathMaterial m = materials[h.material];
    if (PT_DIELECTRIC && (h.flags & PMAT_DIELECTRIC) != 0u) {
        o.f0d = min(vec3(float(f0_from_ior(m.dielectric.x))) * m.specularColor.rgb, vec3(1.0)) * m.dielectric.y;
        o.f90d = m.dielectric.y;
    }
    if ((PT_FLAGS & FRAME_MULTISCATTER) != 0u && PT_MODEL == SHADING_STANDARD) {
        o.ess = ess_lookup(o.NoV, o.rough);
    }
    o.sheenPeak = max(h.sheenColor.r, max(h.sheenColor.g, h.sheenColor.b));
    float sr = max(clamp(h.sheenRoughness, 0.0, 1.0), MIN_SHEEN_ROUGHNESS);
    o.sheenAlpha = sr * sr;
    o.sheenScale = o.sheenPeak > 0.0 ? 1.0 - o.sheenPeak * sheen_albedo(o.NoV, o.sheenAlpha) : 1.0;
    float cr = max(clamp(h.clearcoatRoughness, 0.0, 1.0), float(MIN_PERCEPTUAL_ROUGHNESS));
    o.coatAlpha = cr * cr;
    o.coatNoV = max(clamp(dot(h.clearcoatN, V), 0.0, 1.0), float(MIN_N_DOT_V));
    float fc0 = float(f0_from_ior(DIELECTRIC_IOR));
    float fv = fc0 + (1.0 - fc0) * float(pow5(real(1.0 - o.coatNoV)));
    o.coatScale = h.clearcoat > 0.0 ? 1.0 - h.clearcoat * fv : 1.0;
    // Lobe weights: the diffuse colour's and the specular's reflectance at N.V.
    float metal = clamp(float(h.s.metallic), 0.0, 1.0);
    vec3 base = clamp(vec3(h.s.albedo), 0.0, 1.0);
    float fr = pow5(1.0 - o.NoV);
    vec3 spec = mix(o.f0d + (vec3(o.f90d) - o.f0d) * fr, base + (1.0 - base) * fr, metal);
    float wd = dot(PATH_LUMINANCE, base * (1.0 - metal) * (1.0 - dot(PATH_LUMINANCE, spec))) + o.sheenPeak;
    float ws = dot(PATH_LUMINANCE, spec);
    float wc = h.clearcoat * fv;
    // KHR_materials_transmission: that share of the diffuse base transmits instead.
    float wt = wd * h.transmission;
    wd *= 1.0 - h.transmission;
    if (PT_MODEL == SHADING_LAMBERT) {
        ws = 0.0;
        wc = 0.0;
        wt = 0.0;
        wd = 1.0;
    }
    wd *= o.coatScale;
    ws *= o.coatScale;
    wt *= o.coatScale;
    float total = wd + ws + wc + wt;
    o.pDiffuse = total > 0.0 ? wd / total : 1.0;
    o.pSpecular = total > 0.0 ? ws / total : 0.0;
    o.pCoat = total > 0.0 ? wc / total : 0.0;
    o.pTransmit = total > 0.0 ? wt / total : 0.0;
    if (PT_MODEL != SHADING_LAMBERT) {
        // Every lobe that has weight keeps a floor of probability.
        o.pDiffuse = h.transmission < 1.0 ? max(o.pDiffuse, PATH_MIN_LOBE) : 0.0;
        o.pSpecular = max(o.pSpecular, PATH_MIN_LOBE);
        o.pCoat = h.clearcoat > 0.0 ? max(o.pCoat, PATH_MIN_LOBE) : 0.0;
        o.pTransmit = h.transmission > 0.0 && metal < 1.0 ? max(o.pTransmit, PATH_MIN_LOBE) : 0.0;
        float s = o.pDiffuse + o.pSpecular + o.pCoat + o.pTransmit;
        o.pDiffuse /= s;
        o.pSpecular /= s;
        o.pCoat /= s;
        o.pTransmit /= s;
    }
    return o;
}

// f(l, v) cos(theta_l) toward unit L: the raster's per-light response for a unit light.
vec3 bsdf_fcos(Hit h, Lobes o, vec3 L) {
    uint model = PT_MODEL;
    vec3 f = light_radiance(model, h.s, L, vec3(1.0));
    if (PT_DIELECTRIC && (h.flags & PMAT_DIELECTRIC) != 0u && model == SHADING_STANDARD) {
        PathMaterial m = materials[h.material];
        f = light_radiance_dielectric(h.s, L, vec3(1.0), m.dielectric.x, m.specularColor.rgb, m.dielectric.y);
    }
    if ((PT_FLAGS & FRAME_MULTISCATTER) != 0u && model == SHADING_STANDARD) {
        f += standard_ms_extra(h.s, L, o.f0d, o.f90d, o.ess);
    }
    if (PT_TRANSMISSION && h.transmission > 0.0 && SHADING_IS_GLTF(model)) {
        // glTF's dielectric base is mix(diffuse, specular_btdf, transmission): the
        // transmitted share of the diffuse reflection, (1 - F(V.H)) base / pi N.L, is not
        // reflected (the transmission lobe, sampled apart, carries it through).
        vec3 n = vec3(h.s.N);
        float NoL = max(dot(n, L), 0.0);
        vec3 H = path_normalize(L + vec3(h.s.V), n);
        float metal = clamp(float(h.s.metallic), 0.0, 1.0);
        vec3 diffuse = (1.0 - metal) * (vec3(1.0) - dielectric_fresnel(o.f0d, o.f90d, dot(vec3(h.s.V), H))) * clamp(vec3(h.s.albedo), 0.0, 1.0) / IBL_PI * NoL;
        f -= h.transmission * diffuse;
    }
    if (PT_SHEEN && o.sheenPeak > 0.0) {
        f = f * o.sheenScale + sheen_light(vec3(h.s.N), vec3(h.s.V), L, vec3(1.0), h.sheenColor, o.NoV, o.sheenAlpha);
    }
    if (PT_CLEARCOAT && h.clearcoat > 0.0) {
        f = f * o.coatScale + h.clearcoat * clearcoat_light(h.clearcoatN, vec3(h.s.V), L, vec3(1.0), o.coatNoV, o.coatAlpha, float(f0_from_ior(DIELECTRIC_IOR)));
    }
    bvec3 bad = isnan(f);
    return max(vec3(bad.x ? 0.0 : f.x, bad.y ? 0.0 : f.y, bad.z ? 0.0 : f.z), vec3(0.0));
}

// The density of the GGX visible-normal sample of reflected direction L about n with
// roughness alpha: D_v(h) / (4 V.H) = G1(V) D(h) / (4 N.V).
float vndf_pdf(vec3 n, vec3 V, vec3 L, float alpha) {
    float NoV = dot(n, V);
    float NoL = dot(n, L);
    if (!(NoV > 0.0) || !(NoL > 0.0)) {
        return 0.0;
    }
    vec3 hv = normalize(V + L);
    float NoH = max(dot(n, hv), 0.0);
    // D from 1 - (N.H)^2 = |N x H|^2, as the BRDF takes it: near a mirror (alpha 2e-3)
    // the form with 1 - (N.H)^2 cancels to a few per cent of D.
    vec3 nxh = cross(n, hv);
    float a2 = alpha * alpha;
    float g1 = 2.0 * NoV / (NoV + sqrt(a2 + (1.0 - a2) * NoV * NoV));
    return g1 * float(D_GGX(real(NoH), real(dot(nxh, nxh)), real(alpha))) / (4.0 * NoV);
}

// The mixture's density of L.
float bsdf_pdf(Hit h, Lobes o, vec3 L) {
    vec3 N = vec3(h.s.N);
    vec3 V = vec3(h.s.V);
    float p = o.pDiffuse * max(dot(N, L), 0.0) / IBL_PI;
    if (o.pSpecular > 0.0) {
        p += o.pSpecular * vndf_pdf(N, V, L, o.alpha);
    }
    if (o.pCoat > 0.0) {
        p += o.pCoat * vndf_pdf(h.clearcoatN, V, L, o.coatAlpha);
    }
    return p;
}

// A GGX visible-normal reflection of V about n.
vec3 sample_vndf_dir(vec3 n, vec3 V, float alpha, vec2 xi) {
    vec3 t, b;
    basis_of(n, t, b);
    vec3 vl = vec3(dot(V, t), dot(V, b), dot(V, n));
    if (vl.z <= 0.0) {
        return vec3(0.0);
    }
    vec3 hl = sample_ggx_vndf(xi, vl, alpha);
    vec3 hw = t * hl.x + b * hl.y + n * hl.z;
    return reflect(-V, hw);
}

// A reflected direction from the mixture for the lobe choice `u` in [pTransmit, 1) (zero
// when the chosen lobe gave none).
vec3 bsdf_sample(Hit h, Lobes o, float u) {
    vec3 N = vec3(h.s.N);
    vec3 V = vec3(h.s.V);
    u -= o.pTransmit;
    vec2 xi = vec2(rnd(), rnd());
    if (u < o.pDiffuse) {
        vec3 t, b;
        basis_of(N, t, b);
        float r = sqrt(xi.x);
        float phi = 2.0 * IBL_PI * xi.y;
        return t * (r * cos(phi)) + b * (r * sin(phi)) + N * sqrt(max(1.0 - xi.x, 0.0));
    }
    if (u < o.pDiffuse + o.pSpecular) {
        return sample_vndf_dir(N, V, o.alpha, xi);
    }
    return sample_vndf_dir(h.clearcoatN, V, o.coatAlpha, xi);
}

// An emitter's sampling weight, as path.rs computes it: area x luminance of the factor.
float emitter_weight(uint tri) {
    TraceTriangle t = bvhTriangles[tri];
    PathMaterial m = materials[instances[t.instanceIndex].material];
    if ((m.textures[PMAT_FLAGS_WORD] & PMAT_UNLIT) != 0u) {
        return 0.0;
    }
    float lum = dot(PATH_LUMINANCE, max(m.emissive.rgb, vec3(0.0)));
    return 0.5 * length(cross(t.p1 - t.p0, t.p2 - t.p0)) * lum;
}

// An emitter drawn by its CDF for u in [0, 1): its BVH triangle and its probability.
uint emitter_pick(float u, out float prob) {
    uint n = emitterCount;
    uint lo = 0u;
    uint hi = n - 1u;
    // The last i with cdf[i] <= u.
    while (lo < hi) {
        uint mid = (lo + hi + 1u) >> 1u;
        if (uintBitsToFloat(emitterData[n + mid]) <= u) {
            lo = mid;
        } else {
            hi = mid - 1u;
        }
    }
    prob = uintBitsToFloat(emitterData[n + lo + 1u]) - uintBitsToFloat(emitterData[n + lo]);
    return emitterData[lo];
}

// The density over solid angle with which emitter sampling picks the point at distance
// `dist` on triangle `tri`, seen at cosine `cosE` from its surface.
float emitter_pdf(uint tri, float dist, float cosE) {
    float total = frame.env.w;
    TraceTriangle t = bvhTriangles[tri];
    float area = 0.5 * length(cross(t.p1 - t.p0, t.p2 - t.p0));
    if (!(total > 0.0) || !(area > 0.0) || !(cosE > 0.0)) {
        return 0.0;
    }
    return (emitter_weight(tri) / total) / area * dist * dist / cosE;
}

float power_heuristic(float a, float b) {
    float a2 = a * a;
    float b2 = b * b;
    return a2 + b2 > 0.0 ? a2 / (a2 + b2) : 0.0;
}

// ---------------------------------------------------------------- the integrator

// One path's radiance through the camera ray's pixel; `covered`: the camera ray met a
// surface it did not pass through.
vec3 trace_path(vec3 origin, vec3 dir, out bool covered) {
    covered = false;
    vec3 L = vec3(0.0);
    vec3 throughput = vec3(1.0);
    float prevPdf = 0.0;   // the BSDF density of the last bounce (0: the camera ray)
    bool prevDelta = true; // the last direction came from no density NEE could match (the camera, a transmission)
    uint medium = PATH_NONE; // the volume material the path is inside, if any
    uint maxBounces = frame.size.z;
    bool hasEnv = (PT_FLAGS & FRAME_ENV) != 0u;
    bool envNee = hasEnv && (PT_FLAGS & FRAME_ENV_NEE) != 0u;
    for (uint depth = 0u;; depth++) {
        Hit h;
        TraceHit th = trace_surface(origin, dir, h);
        if (th.triangle == TRACE_NO_HIT) {
            if (depth == 0u) {
                if ((PT_FLAGS & FRAME_BACKGROUND_ENV) != 0u && hasEnv) {
                    L += env_radiance_at(dir);
                } else if ((PT_FLAGS & FRAME_BACKGROUND_COLOR) != 0u) {
                    L += frame.background.rgb;
                }
            } else if (hasEnv) {
                float w = envNee && !prevDelta ? power_heuristic(prevPdf, envPdf(dir)) : 1.0;
                L += throughput * env_radiance_at(dir) * w;
            }
            break;
        }
        if (depth == 0u) {
            covered = true;
        }
        // Inside a KHR_materials_volume medium: Beer–Lambert over the distance travelled.
        if (medium != PATH_NONE) {
            PathMaterial mm = materials[medium];
            if (mm.transmission.y > 0.0) {
                throughput *= pow(max(mm.attenuation.rgb, vec3(1e-30)), vec3(length(h.pos - origin) / mm.transmission.y));
            }
        }
        // Emission reaches the eye as it is (the raster adds it as is; emissive
        // triangles are found by BSDF sampling alone, so no MIS weight). Whatever the
        // model: the book's materials have none, and an enclosure's closed form needs it
        // under Lambert.
        bool unlit = (h.flags & PMAT_UNLIT) != 0u;
        if (unlit) {
            // KHR_materials_unlit: the base colour is the radiance, nothing scatters.
            L += throughput * max(vec3(h.s.albedo), vec3(0.0));
            break;
        }
        float emitW = 1.0;
        if ((PT_FLAGS & FRAME_EMITTERS) != 0u && !prevDelta && dot(h.emissive, h.emissive) > 0.0) {
            // Emitter sampling could have drawn this point too: weigh against it.
            float dist = length(h.pos - origin);
            emitW = power_heuristic(prevPdf, emitter_pdf(th.triangle, dist, abs(dot(h.ng, dir))));
        }
        L += throughput * h.emissive * emitW;
        if (depth >= maxBounces) {
            break;
        }
        Lobes o = lobes_of(h);
        vec3 V = -dir;
        // The side the path is on: the geometric normal faces the incoming ray.
        vec3 ng = h.ng;
        vec3 p = offset_ray(h.pos, ng);
        // Next-event estimation of the punctual and directional lights.
        uint lightCount = frame.size.w;
        for (uint i = 0u; i < lightCount; i++) {
            Light li = lights[i];
            vec3 Ld;
            vec3 color;
            float dist = 3.0e38;
            if (li.kind == LIGHT_DIRECTIONAL) {
                Ld = path_normalize(-li.direction.xyz, vec3(0.0, 1.0, 0.0));
                color = li.color.rgb;
            } else {
                punctual_light(li, h.pos, Ld, color);
                dist = length(li.position - p);
            }
            if (dot(Ld, ng) <= 0.0 || !(dot(color, color) > 0.0)) {
                continue;
            }
            vec3 fc = bsdf_fcos(h, o, Ld);
            if (!(dot(fc, fc) > 0.0)) {
                continue;
            }
            L += throughput * fc * color * transmittance(p, Ld, dist);
        }
        // Next-event estimation of the emissive triangles, weighted against BSDF sampling.
        if ((PT_FLAGS & FRAME_EMITTERS) != 0u) {
            float pSel;
            uint tri = emitter_pick(rnd(), pSel);
            float s1 = sqrt(rnd());
            float u2 = rnd();
            TraceHit eh;
            eh.triangle = tri;
            eh.b1 = 1.0 - s1;
            eh.b2 = u2 * s1;
            TraceTriangle et = bvhTriangles[tri];
            vec3 q = (1.0 - eh.b1 - eh.b2) * et.p0 + eh.b1 * et.p1 + eh.b2 * et.p2;
            vec3 toQ = q - p;
            float dist = length(toQ);
            vec3 Lq = toQ / max(dist, 1e-30);
            eh.t = dist;
            if (dist > 0.0 && dot(Lq, ng) > 0.0 && pSel > 0.0) {
                Hit e = surface_at(eh, Lq);
                vec3 fc = bsdf_fcos(h, o, Lq);
                float cosE = abs(dot(e.ng, Lq));
                if (!e.passThrough && dot(e.emissive, e.emissive) > 0.0 && dot(fc, fc) > 0.0) {
                    float pdfW = emitter_pdf(tri, dist, cosE);
                    if (pdfW > 0.0) {
                        vec3 T = transmittance(p, Lq, dist * PATH_SHADOW_SHORTEN);
                        float w = power_heuristic(pdfW, bsdf_pdf(h, o, Lq));
                        L += throughput * fc * e.emissive * T * (w / pdfW);
                    }
                }
            }
        }
        // Next-event estimation of the environment, weighted against BSDF sampling.
        if (envNee) {
            float pdfL;
            vec3 Le = envSample(rnd(), rnd(), pdfL);
            if (pdfL > 0.0 && dot(Le, ng) > 0.0) {
                vec3 fc = bsdf_fcos(h, o, Le);
                if (dot(fc, fc) > 0.0) {
                    vec3 T = transmittance(p, Le, 3.0e38);
                    float w = power_heuristic(pdfL, bsdf_pdf(h, o, Le));
                    L += throughput * fc * env_radiance_at(Le) * T * (w / pdfL);
                }
            }
        }
        // The next direction.
        float lobe = rnd();
        if (PT_TRANSMISSION && lobe < o.pTransmit) {
            // KHR_materials_transmission: through the surface, by a GGX visible normal m.
            // Thin-walled: the reflection about m mirrored to the far side (no bending);
            // a volume: refracted by the IOR (total internal reflection where it must).
            vec3 N = vec3(h.s.N);
            vec3 m = sample_vndf_dir(N, V, o.alpha, vec2(rnd(), rnd()));
            m = path_normalize(m + V, N);
            float VoM = dot(V, m);
            vec3 F = dielectric_fresnel(o.f0d, o.f90d, VoM);
            float metal = clamp(float(h.s.metallic), 0.0, 1.0);
            vec3 weight = (1.0 - metal) * h.transmission * o.coatScale * (vec3(1.0) - F) / o.pTransmit;
            bool volume = (h.flags & PMAT_VOLUME) != 0u;
            vec3 nd;
            bool crossed = true;
            if (volume) {
                float ior = (h.flags & PMAT_DIELECTRIC) != 0u ? materials[h.material].dielectric.x : float(DIELECTRIC_IOR);
                float eta = h.front ? 1.0 / max(ior, 1e-4) : max(ior, 1e-4);
                nd = refract(-V, m, eta);
                if (!(dot(nd, nd) > 0.0)) {
                    // Total internal reflection: all of it reflects.
                    nd = reflect(-V, m);
                    weight = (1.0 - metal) * h.transmission * o.coatScale * vec3(1.0) / o.pTransmit;
                    crossed = false;
                }
            } else {
                nd = reflect(-V, m);
                nd -= 2.0 * dot(nd, N) * N;
            }
            nd = path_normalize(nd, -N);
            // Smith G1 of the outgoing direction (the visible-normal sample's remaining
            // masking), about the macro-normal on the side the ray leaves by.
            float cl = abs(dot(N, nd));
            float a2 = o.alpha * o.alpha;
            weight *= 2.0 * cl / (cl + sqrt(a2 + (1.0 - a2) * cl * cl));
            // The base colour tints what crosses the surface: a thin wall each time, a
            // volume where light enters it.
            if (crossed && (!volume || h.front)) {
                weight *= clamp(vec3(h.s.albedo), 0.0, 1.0);
            }
            bool farSide = dot(nd, ng) < 0.0;
            if (crossed != farSide) {
                break;
            }
            throughput *= weight;
            if (crossed && volume) {
                medium = h.front ? h.material : PATH_NONE;
            }
            prevPdf = 0.0;
            prevDelta = true;
            origin = offset_ray(h.pos, farSide ? -ng : ng);
            dir = nd;
            if (depth + 1u >= PATH_RR_DEPTH) {
                float keep = clamp(max(throughput.r, max(throughput.g, throughput.b)), PATH_RR_MIN_KEEP, 1.0);
                if (rnd() >= keep) {
                    break;
                }
                throughput /= keep;
            }
            if (!(dot(throughput, throughput) > 0.0)) {
                break;
            }
            continue;
        }
        vec3 nd = bsdf_sample(h, o, lobe);
        if (!(dot(nd, nd) > 0.0) || dot(nd, ng) <= 0.0) {
            break;
        }
        nd = normalize(nd);
        float pdf = bsdf_pdf(h, o, nd);
        if (!(pdf > 0.0)) {
            break;
        }
        throughput *= bsdf_fcos(h, o, nd) / pdf;
        prevPdf = pdf;
        prevDelta = false;
        if (depth + 1u >= PATH_RR_DEPTH) {
            float keep = clamp(max(throughput.r, max(throughput.g, throughput.b)), PATH_RR_MIN_KEEP, 1.0);
            if (rnd() >= keep) {
                break;
            }
            throughput /= keep;
        }
        if (!(dot(throughput, throughput) > 0.0)) {
            break;
        }
        origin = p;
        dir = nd;
    }
    bvec3 nan = isnan(L);
    bvec3 inf = isinf(L);
    return vec3(nan.x || inf.x ? 0.0 : L.x, nan.y || inf.y ? 0.0 : L.y, nan.z || inf.z ? 0.0 : L.z);
}

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy;
    if (pixel.x >= frame.size.x || pixel.y >= frame.size.y) {
        return;
    }
    rng_init(pixel, pc.sampleIndex, frame.options.x);
    // A one-pixel box filter: uniform jitter inside the pixel. Row 0 is the image's top.
    vec2 jitter = vec2(rnd(), rnd());
    vec2 ndc = (vec2(pixel) + jitter) / vec2(frame.size.xy) * 2.0 - 1.0;
    float tanHalf = frame.eye.w;
    vec3 dir = normalize(frame.forward.xyz + frame.right.xyz * (ndc.x * tanHalf * frame.forward.w) - frame.up.xyz * (ndc.y * tanHalf));
    bool covered;
    vec3 L = trace_path(frame.eye.xyz, dir, covered);
    float clampMax = frame.background.a;
    if (clampMax > 0.0) {
        float peak = max(L.r, max(L.g, L.b));
        if (peak > clampMax) {
            L *= clampMax / peak;
        }
    }
    uint at = 2u * (pixel.y * frame.size.x + pixel.x) + (pc.sampleIndex & 1u);
    accum[at] += vec4(L, covered ? 1.0 : 0.0);
    uint before = atomicAdd(rayCount[0], raysTraced);
    if (before + raysTraced < before) {
        atomicAdd(rayCount[1], 1u);
    }
}
