#version 450
// The split-sum DFG table (Karis 2013) with the height-correlated Smith visibility of
// the shading (brdf.glsl): at node (i, j), N.V = i/(n-1) and perceptual roughness
// j/(n-1), x = int (1 - Fc) f cos and y = int Fc f cos over the GGX lobe without F,
// Fc = (1 - V.H)^5. x + y is the single-scatter albedo of a white conductor, which
// multi-scatter compensation needs. Half vectors are drawn from the distribution of
// visible normals (Heitz 2018, "Sampling the GGX Distribution of Visible Normals"),
// whose estimator f cos / pdf = F G2 / G1(V) varies little: at grazing N.V it converges
// to 5e-4 in 1024 Hammersley points, where sampling D alone is still 0.7% off.
#include "brdf.glsl"
#include "ibl.glsl"

// Square 8x8 tiles, as in ibl_cube.comp.
layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D dstTable;

layout(push_constant) uniform Pc {
    uint size;
    uint samples;
} pc;

void main() {
    uvec2 id = gl_GlobalInvocationID.xy;
    if (id.x >= pc.size || id.y >= pc.size) return;
    float last = float(pc.size - 1u);
    // The shading clamps both to these bounds too (brdf.glsl), so the node at 0 holds
    // the value the shading's clamped inputs read.
    float NoV = max(float(id.x) / last, float(MIN_N_DOT_V));
    float roughness = max(float(id.y) / last, float(MIN_PERCEPTUAL_ROUGHNESS));
    float alpha = roughness * roughness;
    vec3 n = vec3(0.0, 0.0, 1.0);
    vec3 v = vec3(sqrt(max(1.0 - NoV * NoV, 0.0)), 0.0, NoV);
    // Smith G1 of the view direction (the VNDF's normalization).
    float g1v = 2.0 * NoV / (NoV + sqrt(alpha * alpha + (1.0 - alpha * alpha) * NoV * NoV));
    float a = 0.0;
    float b = 0.0;
    for (uint i = 0u; i < pc.samples; ++i) {
        vec3 h = sample_ggx_vndf(hammersley(i, pc.samples), v, alpha);
        float VoH = dot(v, h);
        vec3 l = 2.0 * VoH * h - v;
        float NoL = l.z;
        if (NoL <= 0.0 || VoH <= 0.0) continue;
        // G2 = 4 Vis N.L N.V; f cos / pdf = F G2 / G1(V).
        float g = 4.0 * V_SmithGGXCorrelated(NoV, NoL, alpha) * NoL * NoV / g1v;
        float fc = pow5(1.0 - VoH);
        a += (1.0 - fc) * g;
        b += fc * g;
    }
    imageStore(dstTable, ivec2(id), vec4(a / float(pc.samples), b / float(pc.samples), 0.0, 1.0));
}
