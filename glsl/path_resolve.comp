#version 450
// The path tracer's frame so far into an image (`kagami view --integrator path`): per pixel
// the mean of the even and odd halves' sums (src/render/path/image.rs PathTracer::record_resolve).
#extension GL_GOOGLE_include_directive : require

// path_trace.comp's PATH_GROUP.
layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(std430, set = 0, binding = 0) readonly buffer Accum { vec4 accum[]; };
layout(set = 0, binding = 1, rgba16f) uniform writeonly image2D outImage;

layout(push_constant, std430) uniform ResolvePc {
    uint width;
    uint height;
    uint samples;
} pc;

// RGBA16F's largest finite value: a brighter mean saturates instead of becoming +Inf.
const float HALF_MAX = 65504.0;

void main() {
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= pc.width || p.y >= pc.height) {
        return;
    }
    uint i = p.y * pc.width + p.x;
    vec4 mean = (accum[2u * i] + accum[2u * i + 1u]) / float(max(pc.samples, 1u));
    imageStore(outImage, ivec2(p), min(mean, vec4(HALF_MAX)));
}
