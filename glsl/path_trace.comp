#version 450
// The path tracer (`--integrator path`, src/render/path/mod.rs): one sample per pixel per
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
#include "iridescence.glsl"
// The table of material features (src/features.rs, generated): texture slots, factors,
// and the frame bits FRAME_ANY_<feature> with PATH_FEATURE_CONSTANTS.
#include "material_features.glsl"

// Bindings of SET_TRACE beside the BVH (0, 1) and the environment distribution (4);
// src/render/path/mod.rs BINDING_PATH_*.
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
// PathFrame.options.y bits (render/path/mod.rs FRAME_*).
#define FRAME_ENV 1u            // an environment lights the scene
#define FRAME_ENV_NEE 2u        // ... and is importance-sampled (off: BSDF sampling alone)
#define FRAME_MULTISCATTER 4u   // standard's multi-scatter compensation
#define FRAME_BACKGROUND_ENV 8u // camera rays that miss see the environment
#define FRAME_BACKGROUND_COLOR 16u // ... or PathFrame.background.rgb
#define FRAME_CUTOUTS 32u       // some material is MASK or BLEND (shadow rays test alpha)
#define FRAME_PASS_THROUGH 64u  // ... or single-sided (camera and bounce rays test each hit)
#define FRAME_THIN_TRANSMISSION 128u // some material is thin-walled transmissive (shadow rays pass it, dimmed)
#define FRAME_EMITTERS 256u     // emissive triangles are sampled as lights (Emitters)
// Some material of the scene has a texture (none: the reads are compiled out). Which
// material features some material has: FRAME_ANY_<feature>, one bit each from bit 10
// up, generated from src/features.rs into the header bindings.glsl includes.
#define FRAME_ANY_TEXTURE 512u

// The frame's FRAME_* bits and the shading model, as specialization constants (render/path/mod.rs
// sets them when it builds the pipeline): a driver folds every test of them, so the code
// of a feature the scene does not use is not compiled (on lavapipe an unused transmission
// lobe and emitter sampling cost 40% of the pass).
layout(constant_id = 0) const uint PT_FLAGS = 0xffffffffu;
layout(constant_id = 1) const uint PT_MODEL = SHADING_STANDARD;
const bool PT_TEXTURES = (PT_FLAGS & FRAME_ANY_TEXTURE) != 0u;
// PT_<feature> for each material feature (PT_CLEARCOAT, PT_TRANSMISSION, ...).
PATH_FEATURE_CONSTANTS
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
// Texture slots: the table of material features' TEX_* (Material::textures order), one
// word each in PathMaterial.textures, then its flags and TEXCOORD_1 bits (scene_data.rs
// PMAT_FLAGS_WORD, PMAT_TEXCOORD_WORD), padded to whole vec4s (PMAT_WORDS).
#define PMAT_FLAGS_WORD MATERIAL_TEXTURES
#define PMAT_TEXCOORD_WORD (MATERIAL_TEXTURES + 1)
#define PMAT_WORDS (((MATERIAL_TEXTURES + 2 + 3) / 4) * 4)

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
    vec4 params;        // metallic, smoothness, normal scale
    // The material features' factors as the raster's MaterialUb.params holds them (the
    // table's layout: features[PARAM_MATERIAL_SHEEN] is MATERIAL_SHEEN, and so on).
    vec4 features[MATERIAL_PARAMS];
    uint textures[PMAT_WORDS]; // per slot (PATH_NONE: none), then flags, TEXCOORD_1 bits
    vec4 uvTransform[2 * MATERIAL_TEXTURES];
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
// n x n grid (trace/tables.rs ess_table), for standard's multi-scatter compensation.
layout(std430, set = SET_TRACE, binding = BINDING_PATH_ESS) readonly buffer Ess { float ess[]; };
// Per pixel two sums (even, odd sample indices) of (radiance, coverage).
layout(std430, set = SET_TRACE, binding = BINDING_PATH_ACCUM) buffer Accum { vec4 accum[]; };

// The emissive triangles (trace/tables.rs emitters): their count, their BVH triangle indices,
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

#include "path_surface.glsl"

#include "path_rays.glsl"

#include "path_bsdf.glsl"

// The thin-walled transmission lobe times the cosine, for a light behind the surface in
// direction `Ld` seen from `V`: glTF's (1 - metallic) t (1 - F) base colour times the GGX
// reflection lobe about the far side's mirror of Ld (D and the height-correlated
// visibility, as the raster's transmission_light), under the coat's attenuation.
vec3 thin_btdf_fcos(Hit h, Lobes o, vec3 V, vec3 Ld) {
    vec3 N = vec3(h.s.N);
    vec3 lm = Ld - 2.0 * dot(N, Ld) * N;
    float NoL = dot(N, lm);
    float NoV = max(dot(N, V), float(MIN_N_DOT_V));
    if (!(NoL > 0.0) || !(dot(N, V) > 0.0)) {
        return vec3(0.0);
    }
    vec3 m = path_normalize(lm + V, N);
    vec3 F = dielectric_fresnel(o.f0d, o.f90d, clamp(dot(V, m), 0.0, 1.0));
    float metal = clamp(float(h.s.metallic), 0.0, 1.0);
    float lobe = ggx_d(clamp(dot(N, m), 0.0, 1.0), o.alpha) * V_SmithGGXCorrelated(NoV, NoL, o.alpha) * NoL;
    return (1.0 - metal) * h.transmission * o.coatScale * (vec3(1.0) - F) * clamp(vec3(h.s.albedo), 0.0, 1.0) * lobe;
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
    // KHR_materials_dispersion: the colour channel the path carries after its first
    // dispersive refraction (-1: all three). One channel, picked uniformly, takes the
    // whole throughput times 3 (an unbiased estimate of each channel in turn), so that
    // each refraction can bend by that channel's own IOR.
    int channel = -1;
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
            if (mm.features[PARAM_MATERIAL_TRANSMISSION].z > 0.0) {
                throughput *= pow(max(mm.features[PARAM_MATERIAL_VOLUME].rgb, vec3(1e-30)), vec3(length(h.pos - origin) / mm.features[PARAM_MATERIAL_TRANSMISSION].z));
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
        // KHR_materials_diffuse_transmission: light from behind comes through, so the
        // estimates below look behind too (from the far side's offset).
        bool backLobe = PT_DIFFUSE_TRANSMISSION && o.pDiffuseT > 0.0;
        vec3 pBack = offset_ray(h.pos, -ng);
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
            if (!(dot(color, color) > 0.0)) {
                continue;
            }
            vec3 fc = vec3(0.0);
            vec3 from = p;
            if (dot(Ld, ng) > 0.0) {
                fc = bsdf_fcos(h, o, Ld);
            } else {
                // A light behind a thin-walled transmissive surface shines through its
                // transmission lobe (the one the sampling below draws): a directional or
                // punctual light is reached by this estimate alone; through a diffusely
                // transmitting one, by its back lobe.
                if (PT_TRANSMISSION && thin_transmits(h)) {
                    fc += thin_btdf_fcos(h, o, V, Ld);
                }
                if (backLobe) {
                    fc += bsdf_fcos(h, o, Ld);
                }
                from = pBack;
            }
            if (!(dot(fc, fc) > 0.0)) {
                continue;
            }
            L += throughput * fc * color * transmittance(from, Ld, dist);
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
            bool behindQ = dot(Lq, ng) <= 0.0;
            if (dist > 0.0 && (!behindQ || backLobe) && pSel > 0.0) {
                Hit e = surface_at(eh, Lq);
                vec3 fc = bsdf_fcos(h, o, Lq);
                float cosE = abs(dot(e.ng, Lq));
                if (!e.passThrough && dot(e.emissive, e.emissive) > 0.0 && dot(fc, fc) > 0.0) {
                    float pdfW = emitter_pdf(tri, dist, cosE);
                    if (pdfW > 0.0) {
                        vec3 T = transmittance(behindQ ? pBack : p, Lq, dist * PATH_SHADOW_SHORTEN);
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
            bool behindE = dot(Le, ng) <= 0.0;
            if (pdfL > 0.0 && (!behindE || backLobe)) {
                vec3 fc = bsdf_fcos(h, o, Le);
                if (dot(fc, fc) > 0.0) {
                    vec3 T = transmittance(behindE ? pBack : p, Le, 3.0e38);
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
                float ior = (h.flags & PMAT_DIELECTRIC) != 0u ? materials[h.material].features[PARAM_MATERIAL_DIELECTRIC].x : float(DIELECTRIC_IOR);
                float dispersion = materials[h.material].features[PARAM_MATERIAL_TRANSMISSION].w;
                if (dispersion > 0.0) {
                    if (channel < 0) {
                        channel = min(int(rnd() * 3.0), 2);
                        vec3 pick = vec3(0.0);
                        pick[channel] = 3.0;
                        throughput *= pick;
                    }
                    // The raster's per-channel IORs (transmission.glsl): red and blue
                    // either side of the d line's IOR, green on it.
                    ior += float(channel - 1) * (ior - 1.0) * DISPERSION_HALF_SPREAD * dispersion;
                }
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
        // Through the back only by the diffuse transmission's lobe (whose side the shading
        // normal and the geometric one agree on).
        bool through = backLobe && dot(nd, ng) < 0.0 && dot(nd, vec3(h.s.N)) < 0.0;
        if (!(dot(nd, nd) > 0.0) || (dot(nd, ng) <= 0.0 && !through)) {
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
        origin = through ? pBack : p;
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
