#version 450
// The environment-sampling test: for each record, envSample of its two uniform numbers
// and envPdf of its direction, for tests/trace.rs to compare with the CPU
// (src/trace/env_sampling.rs). Bindings and records: src/trace/gpu.rs.
#include "env_sampling.glsl"

// One workgroup covers this many records (a multiple of common SIMD widths: 32, 64).
layout(local_size_x = 64) in;

// The records and the results, beside the distribution (gpu.rs BINDING_ENV_TEST_*).
#define BINDING_ENV_TEST_INPUTS 5
#define BINDING_ENV_TEST_OUTPUTS 6

// gpu.rs EnvTestIn: xy the uniform numbers; dir.xyz a direction for envPdf.
struct EnvTestIn {
    vec4 u;
    vec4 dir;
};

// gpu.rs EnvTestOut: the sampled direction and its pdf (w); envPdf of the input direction.
struct EnvTestOut {
    vec4 sampled;
    vec4 pdfOfDir;
};

layout(std430, set = SET_ENV_SAMPLING, binding = BINDING_ENV_TEST_INPUTS) readonly buffer Inputs { EnvTestIn inputs[]; };
layout(std430, set = SET_ENV_SAMPLING, binding = BINDING_ENV_TEST_OUTPUTS) writeonly buffer Outputs { EnvTestOut outputs[]; };
layout(push_constant, std430) uniform EnvTestPc { uint count; } envTestPc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= envTestPc.count) {
        return;
    }
    EnvTestIn p = inputs[i];
    float pdf;
    vec3 d = envSample(p.u.x, p.u.y, pdf);
    EnvTestOut o;
    o.sampled = vec4(d, pdf);
    o.pdfOfDir = vec4(envPdf(p.dir.xyz), 0.0, 0.0, 0.0);
    outputs[i] = o;
}
