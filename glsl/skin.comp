#version 460
// The skinning pass (render/skin.rs): poses one skinned or morphed mesh's vertices for
// this frame, one invocation per vertex, from its rest vertices, morph targets and
// joint influences into the vertex buffer every draw reads. The CPU mirror is
// scene::MeshDeform::pose: morph targets first (Σ weight × displacement), then linear
// blend skinning (Σ weight × joint matrix), normals by the cofactor matrix (the inverse
// transpose up to a length, and finite where the matrix is singular), tangents by the
// matrix, both renormalized and the tangent made orthogonal to the normal; the
// binormal is rebuilt with the rest frame's handedness.
#extension GL_EXT_buffer_reference : require

// Invocations per workgroup (render/skin.rs SKIN_GROUP_SIZE).
const uint SKIN_GROUP_SIZE = 64;
layout(local_size_x = SKIN_GROUP_SIZE) in;

// scene::Vertex in floats: position 3, normal 3, uv 2, tangent 3, binormal 3.
const uint VERTEX_FLOATS = 14;
const uint AT_NORMAL = 3;
const uint AT_UV = 6;
const uint AT_TANGENT = 8;
const uint AT_BINORMAL = 11;
// Influences per vertex (JOINTS_0 and JOINTS_1).
const uint INFLUENCES = 8;

layout(buffer_reference, std430, buffer_reference_align = 4) readonly buffer RestVertices { float f[]; };
layout(buffer_reference, std430, buffer_reference_align = 4) writeonly buffer PosedVertices { float f[]; };
// scene::Influence: eight joints, then their eight weights.
struct Influence { uvec4 joints[2]; vec4 weights[2]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer Influences { Influence v[]; };
// scene::MorphDelta, target-major: target k's delta of vertex i at k × vertexCount + i.
struct MorphDelta { vec4 position; vec4 normal; vec4 tangent; vec4 uv; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer Targets { MorphDelta d[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer Joints { mat4 m[]; };
layout(buffer_reference, std430, buffer_reference_align = 4) readonly buffer Weights { float w[]; };

// render/skin.rs SkinPc. Absent streams have address 0 and a count of 0.
layout(push_constant) uniform SkinPc {
    RestVertices rest;
    PosedVertices posed;
    Influences influences;
    Targets targets;
    Joints joints;
    Weights weights;
    uint vertexCount;
    uint targetCount;
    // 0: not skinned.
    uint jointCount;
} pc;

vec3 load3(uint at) { return vec3(pc.rest.f[at], pc.rest.f[at + 1], pc.rest.f[at + 2]); }

void store3(uint at, vec3 v) {
    pc.posed.f[at] = v.x;
    pc.posed.f[at + 1] = v.y;
    pc.posed.f[at + 2] = v.z;
}

// A unit vector orthogonal to unit n: the branchless basis of Duff et al. 2017 (glam's
// any_orthonormal_vector, which the CPU mirror uses), for a tangent that vanished.
vec3 any_orthonormal(vec3 n) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float b = n.x * n.y * a;
    return vec3(b, s + n.y * n.y * a, -n.y);
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.vertexCount) {
        return;
    }
    uint base = i * VERTEX_FLOATS;
    vec3 p = load3(base);
    vec3 rn = load3(base + AT_NORMAL);
    vec3 rt = load3(base + AT_TANGENT);
    vec3 rb = load3(base + AT_BINORMAL);
    vec2 uv = vec2(pc.rest.f[base + AT_UV], pc.rest.f[base + AT_UV + 1]);
    float handed = dot(cross(rn, rt), rb) < 0.0 ? -1.0 : 1.0;
    vec3 n = rn;
    vec3 t = rt;
    for (uint k = 0; k < pc.targetCount; k++) {
        float w = pc.weights.w[k];
        if (w != 0.0 && !isinf(w) && !isnan(w)) {
            MorphDelta d = pc.targets.d[k * pc.vertexCount + i];
            p += w * d.position.xyz;
            n += w * d.normal.xyz;
            t += w * d.tangent.xyz;
            uv += w * d.uv.xy;
        }
    }
    if (pc.jointCount > 0) {
        Influence inf = pc.influences.v[i];
        mat4 m = mat4(0.0);
        for (uint k = 0; k < INFLUENCES; k++) {
            float w = inf.weights[k / 4][k % 4];
            uint j = inf.joints[k / 4][k % 4];
            // The load checked every joint against the skin (the CPU mirror's identity
            // past the end is never reached).
            if (w != 0.0) {
                m += pc.joints.m[min(j, pc.jointCount - 1)] * w;
            }
        }
        p = (m * vec4(p, 1.0)).xyz;
        mat3 l = mat3(m);
        mat3 cof = mat3(cross(l[1], l[2]), cross(l[2], l[0]), cross(l[0], l[1]));
        // det < 0 (a mirroring joint): the cofactor is det × the inverse transpose.
        n = cof * n * (determinant(l) < 0.0 ? -1.0 : 1.0);
        t = l * t;
    }
    n = dot(n, n) > 0.0 ? normalize(n) : rn;
    t -= n * dot(t, n);
    t = dot(t, t) > 0.0 ? normalize(t) : any_orthonormal(n);
    store3(base, p);
    store3(base + AT_NORMAL, n);
    pc.posed.f[base + AT_UV] = uv.x;
    pc.posed.f[base + AT_UV + 1] = uv.y;
    store3(base + AT_TANGENT, t);
    store3(base + AT_BINORMAL, cross(n, t) * handed);
}
