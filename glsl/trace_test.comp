#version 450
// The traversal test: traces a buffer of rays through trace.glsl's closest-hit and
// any-hit queries and writes what each found, for tests/trace.rs to compare with the
// CPU reference (src/trace/traverse.rs). Bindings and records: src/trace/gpu.rs.
#include "trace.glsl"

// One workgroup covers this many rays (a multiple of common SIMD widths: 32, 64).
layout(local_size_x = 64) in;

// The rays and the hits, beside the BVH's two arrays in SET_TRACE (gpu.rs BINDING_TRACE_*).
#define BINDING_TRACE_RAYS 2
#define BINDING_TRACE_HITS 3

// traverse.rs Ray.
struct TraceRay {
    vec3 origin;
    float tmin;
    vec3 direction;
    float tmax;
};

// gpu.rs GpuHit: the closest hit (t, triangle, b1, b2) and the any-hit answer (1: occluded).
struct TraceTestHit {
    float t;
    uint triangle;
    float b1;
    float b2;
    uint anyHit;
    uint pad0;
    uint pad1;
    uint pad2;
};

layout(std430, set = SET_TRACE, binding = BINDING_TRACE_RAYS) readonly buffer Rays { TraceRay rays[]; };
layout(std430, set = SET_TRACE, binding = BINDING_TRACE_HITS) writeonly buffer Hits { TraceTestHit hits[]; };
layout(push_constant, std430) uniform TracePc { uint count; } tracePc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= tracePc.count) {
        return;
    }
    TraceRay ray = rays[i];
    TraceHit h = traceClosest(ray.origin, ray.direction, ray.tmin, ray.tmax);
    TraceTestHit o;
    o.t = h.t;
    o.triangle = h.triangle;
    o.b1 = h.b1;
    o.b2 = h.b2;
    o.anyHit = traceAny(ray.origin, ray.direction, ray.tmin, ray.tmax) ? 1u : 0u;
    o.pad0 = 0u;
    o.pad1 = 0u;
    o.pad2 = 0u;
    hits[i] = o;
}
