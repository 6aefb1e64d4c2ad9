#version 450
// Environment precompute, step 3: the 9 spherical-harmonic coefficients of the
// radiance (Ramamoorthi & Hanrahan 2001), L_i = sum over texels of L(d) Y_i(d) dOmega,
// reduced on the GPU in a fixed order, so two runs give the same bits. Stage 0: one
// workgroup per equirectangular row sums its texels (dOmega = (2 pi / W)(pi / H) sin
// theta at the texel centre); stage 1: one workgroup sums the rows.
#include "ibl.glsl"

// Threads per workgroup; the tree reduction below halves it, so it is a power of two.
#define SH_THREADS 64
layout(local_size_x = SH_THREADS, local_size_y = 1, local_size_z = 1) in;
layout(set = 0, binding = 0) uniform sampler2D srcEquirect;
// [0, 9): the result; [9, 9 + 9 H): the rows' partial sums.
layout(std430, set = 0, binding = 2) buffer ShBuffer {
    vec4 coeffs[];
} sh;

layout(push_constant) uniform Pc {
    uint stage;
    uint width;
    uint height;
} pc;

// Offset of the rows' partial sums in ShBuffer.
#define PARTIALS 9u

shared vec3 acc[SH_THREADS][9];

void reduce_and_store(uint t, uint dst) {
    for (uint stride = SH_THREADS / 2; stride > 0u; stride >>= 1) {
        barrier();
        if (t < stride) {
            for (int i = 0; i < 9; ++i) acc[t][i] += acc[t + stride][i];
        }
    }
    barrier();
    if (t == 0u) {
        for (uint i = 0u; i < 9u; ++i) sh.coeffs[dst + i] = vec4(acc[0][i], 0.0);
    }
}

void main() {
    uint t = gl_LocalInvocationID.x;
    for (int i = 0; i < 9; ++i) acc[t][i] = vec3(0.0);
    if (pc.stage == 0u) {
        uint row = gl_WorkGroupID.x;
        float v = (float(row) + 0.5) / float(pc.height);
        float dOmega = (2.0 * IBL_PI / float(pc.width)) * (IBL_PI / float(pc.height)) * sin(IBL_PI * v);
        for (uint x = t; x < pc.width; x += SH_THREADS) {
            vec3 d = equirect_to_dir(vec2((float(x) + 0.5) / float(pc.width), v));
            vec3 c = texelFetch(srcEquirect, ivec2(x, row), 0).rgb * dOmega;
            float y[9];
            sh_basis(d, y);
            for (int i = 0; i < 9; ++i) acc[t][i] += c * y[i];
        }
        reduce_and_store(t, PARTIALS + 9u * row);
    } else {
        for (uint row = t; row < pc.height; row += SH_THREADS) {
            for (uint i = 0u; i < 9u; ++i) acc[t][i] += sh.coeffs[PARTIALS + 9u * row + i].rgb;
        }
        reduce_and_store(t, 0u);
    }
}
