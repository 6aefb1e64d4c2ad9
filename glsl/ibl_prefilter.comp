#version 450
// Environment precompute, step 2: one mip of the specular cube, the source radiance
// convolved with the GGX lobe of the mip's roughness under the split sum's N = V = R
// assumption (Karis 2013), by importance sampling with a Hammersley set (deterministic)
// and PDF-based source-mip selection (Colbert & Krivanek 2007, GPU Gems 3 ch. 20): each
// sample reads the source mip whose texel's solid angle matches the sample's share of
// the lobe, which removes the aliasing of few samples on a sharp environment.
#include "ibl.glsl"

// Square 8x8 tiles, as in ibl_cube.comp.
layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;
layout(set = 0, binding = 0) uniform samplerCube srcCube;
layout(set = 0, binding = 1, rgba16f) uniform writeonly image2DArray dstCube;

layout(push_constant) uniform Pc {
    uint size;        // face size of the mip written
    uint samples;     // importance samples per texel
    float roughness;  // perceptual roughness of this mip (0: the mirror, a plain lookup)
    float srcSize;    // face size of the source's mip 0
    float srcMaxLod;  // the source's last mip
    float mipBias;    // added to the PDF-based source lod (Karis uses +1, a blurrier read; kagami 0)
} pc;

void main() {
    uvec3 id = gl_GlobalInvocationID;
    if (id.x >= pc.size || id.y >= pc.size) return;
    vec2 st = (vec2(id.xy) + 0.5) / float(pc.size) * 2.0 - 1.0;
    vec3 n = cube_dir(id.z, st);
    if (pc.roughness <= 0.0 || pc.samples == 0u) {
        // The mirror: the source at this mip's resolution (a box-filtered source mip).
        float lod = log2(pc.srcSize / float(pc.size));
        imageStore(dstCube, ivec3(id), vec4(textureLod(srcCube, n, lod).rgb, 1.0));
        return;
    }
    float alpha = pc.roughness * pc.roughness;
    // Solid angle of one source texel at mip 0 (the cube's 6 faces share 4 pi).
    float omegaTexel = 4.0 * IBL_PI / (6.0 * pc.srcSize * pc.srcSize);
    vec3 sum = vec3(0.0);
    float weight = 0.0;
    for (uint i = 0u; i < pc.samples; ++i) {
        vec3 h = sample_ggx_half(hammersley(i, pc.samples), n, alpha);
        float NoH = dot(n, h);
        vec3 l = 2.0 * NoH * h - n;
        float NoL = dot(n, l);
        if (NoL <= 0.0) continue;
        // pdf of l: D(h) N.H / (4 V.H), and V.H = N.H when V = N.
        float pdf = ggx_d(NoH, alpha) * 0.25;
        float omegaSample = 1.0 / (float(pc.samples) * pdf);
        float lod = clamp(0.5 * log2(omegaSample / omegaTexel) + pc.mipBias, 0.0, pc.srcMaxLod);
        sum += textureLod(srcCube, l, lod).rgb * NoL;
        weight += NoL;
    }
    imageStore(dstCube, ivec3(id), vec4(sum / max(weight, 1e-30), 1.0));
}
