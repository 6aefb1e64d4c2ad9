#version 450
#ifdef KAGAMI_FP16
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
#endif
// The GPU probe: evaluates every term and every model of brdf.glsl for a list of
// input records, so that tests can compare the fp32 GPU values with the f64 mirror
// (src/brdf.rs). Inputs and outputs are laid out by src/probe.rs.
#include "brdf.glsl"

// One workgroup covers this many records (a multiple of common SIMD widths: 32, 64).
layout(local_size_x = 64) in;

struct ProbeIn {
    vec4 L;      // xyz: direction toward the light; w: light intensity (grey)
    vec4 V;      // xyz: direction toward the eye
    vec4 N;      // xyz: shading normal
    vec4 albedo; // rgb: albedo
    vec4 dots;   // N·L, N·V, N·H, V·H for the scalar terms
    vec4 params; // L·H, smoothness (also the scalar f0), metallic, roughness parameter (m, α or r)
};

// Outputs per record; the order is PROBE_OUTPUT_NAMES in src/probe.rs.
#define PROBE_OUTPUTS 50
// Shading models probed: SHADING_LAMBERT .. SHADING_FROSTBITE.
#define PROBE_MODELS 5u

layout(std430, set = 0, binding = 0) readonly buffer Inputs { ProbeIn inputs[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Outputs { float outputs[]; };
layout(push_constant, std430) uniform ProbePc { uint count; } probePc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= probePc.count) {
        return;
    }
    ProbeIn p = inputs[i];
    // Inputs rounded to the shading precision first (a no-op in fp32), as the forward
    // pass rounds its fp32 interpolants.
    real NoL = real(p.dots.x), NoV = real(p.dots.y), NoH = real(p.dots.z), VoH = real(p.dots.w);
    real LoH = real(p.params.x), smoothness = real(p.params.y), metallic = real(p.params.z), r = real(p.params.w);
    real3 L = real3(p.L.xyz), V = real3(p.V.xyz), N = real3(p.N.xyz);
    uint o = i * PROBE_OUTPUTS;
    outputs[o + 0] = float(D_Beckmann(NoH, r));
    outputs[o + 1] = float(D_GGX(NoH, real(1.0 - p.dots.z * p.dots.z), r));
    outputs[o + 2] = float(F_Schlick(smoothness, VoH));
    outputs[o + 3] = float(G_CookTorranceBook(NoH, NoV, NoL, VoH));
    outputs[o + 4] = V_SmithGGXCorrelated(float(NoV), float(NoL), float(r));
    outputs[o + 5] = float(Fd_SimpleFresnel(NoL, NoV));
    outputs[o + 6] = float(Fd_DisneyFrostbite(NoL, NoV, LoH, r));
    outputs[o + 7] = float(CookTorrance_Book(L, V, N, smoothness));
    // The glTF 2.0 parts: the specular lobe, and the two Fresnel combinations with the
    // albedo's red as base / f0 and the smoothness as the layer's value.
    outputs[o + 8] = specular_brdf(NoH, real(1.0 - p.dots.z * p.dots.z), NoV, NoL, r);
    outputs[o + 9] = float(fresnel_mix(DIELECTRIC_IOR, real3(p.albedo.rgb), real3(smoothness), VoH).r);
    outputs[o + 10] = float(conductor_fresnel(real3(p.albedo.rgb), real3(smoothness), VoH).r);
    Surface s;
    s.N = N;
    s.V = V;
    s.albedo = real3(p.albedo.rgb);
    s.metallic = metallic;
    s.smoothness = smoothness;
    for (uint m = 0u; m < PROBE_MODELS; ++m) {
        vec3 c = light_radiance(m, s, p.L.xyz, vec3(p.L.w));
        vec3 a = ambient_radiance(m, s, vec3(1.0));
        uint light = o + 11u + 3u * m;
        uint ambient = o + 11u + 3u * PROBE_MODELS + 3u * m;
        outputs[light + 0u] = c.r;
        outputs[light + 1u] = c.g;
        outputs[light + 2u] = c.b;
        outputs[ambient + 0u] = a.r;
        outputs[ambient + 1u] = a.g;
        outputs[ambient + 2u] = a.b;
    }
    // The environment's split-sum combination (fp32 in both precisions): N.L and N.V
    // stand for the table's two terms, the light's intensity for the diffuse light and
    // half of it for the prefiltered radiance; multi-scatter compensation on, then off.
    uint env = o + 11u + 6u * PROBE_MODELS;
    for (uint k = 0u; k < 2u; ++k) {
        vec3 e = ibl_standard(p.albedo.rgb, p.params.z, vec3(p.L.w), vec3(0.5 * p.L.w), p.dots.xy, k == 0u);
        outputs[env + 3u * k + 0u] = e.r;
        outputs[env + 3u * k + 1u] = e.g;
        outputs[env + 3u * k + 2u] = e.b;
    }
    // Multi-scatter compensation of a punctual light (standard_ms_extra), for a white
    // conductor albedo E = 0.5 + 0.5 N.L (the table's range) and glTF's default dielectric.
    vec3 ms = standard_ms_extra(s, p.L.xyz, vec3(0.04), 1.0, 0.5 + 0.5 * p.dots.x) * p.L.w;
    outputs[env + 6u] = ms.r;
    outputs[env + 7u] = ms.g;
    outputs[env + 8u] = ms.b;
}
