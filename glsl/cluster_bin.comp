#version 460
// Bins the point and spot lights into the view-space clusters (froxels) of bindings.glsl:
// one invocation per cluster tests every light's range sphere against the cluster's
// bounding box and writes the indices of those that reach it, ascending, so that a
// pixel's loop over its list adds the same lights in the same order as the plain loop
// over all of them (the others add exactly 0 there: the range falloff is 0 past the range).
// A spot light must also reach the cluster with its cone (outside it the light adds
// exactly 0 too: its angular attenuation clamps to 0).

#define CLUSTERS_ACCESS writeonly
#include "bindings.glsl"

layout(local_size_x = CLUSTER_GROUP_SIZE, local_size_y = 1, local_size_z = 1) in;

// How far each cluster's box is grown on every side, as a fraction of its extent (and
// by one pixel across the screen): shading picks a pixel's cluster from its pixel index
// and its depth by other arithmetic than this box's, so a point on a boundary may be
// given either neighbour; growing the box keeps every light that reaches the point in
// both lists. A light that is listed but does not reach a point adds exactly 0 there.
const float CLUSTER_BOX_MARGIN = 0.01;

// How much wider than its outer cone (radians) a spot light's cone is taken when culling:
// the shading's angular attenuation clamp(cos * scale + offset, 0, 1) rounds at about an
// ulp of the cosine (1e-7), so a point a hair outside the cone may still get light; this
// margin is 10^4 times that at any cone angle above 0.01 rad.
const float SPOT_CULL_MARGIN = 1e-3;

// Whether the cone of a spot light (apex, unit axis, outer half-angle, range; no range:
// 0) may reach the sphere (centre, radius), all in view space: false only when the sphere
// lies wholly outside the cone, beyond its range or behind its apex.
bool spot_cone_reaches(vec3 apex, vec3 axis, float cosOuter, float range, vec3 centre, float radius) {
    float angle = min(acos(clamp(cosOuter, -1.0, 1.0)) + SPOT_CULL_MARGIN, 3.14159265);
    if (angle >= 1.57079633) {
        // A cone of half a turn or wider holds everything in front of a plane and more:
        // the range sphere decides.
        return true;
    }
    vec3 v = centre - apex;
    float along = dot(v, axis);
    float distSq = dot(v, v);
    // Distance from the centre to the cone's surface (positive outside), as the
    // perpendicular distance rotated into the cone's frame.
    float across = sqrt(max(distSq - along * along, 0.0));
    float outside = cos(angle) * across - along * sin(angle);
    bool beyond = range > 0.0 && along > range + radius;
    bool behind = along < -radius;
    return !(outside > radius || beyond || behind);
}

void main() {
    uint c = gl_GlobalInvocationID.x;
    if (c >= CLUSTER_COUNT) {
        return;
    }
    uint tx = c % CLUSTER_X;
    uint ty = (c / CLUSTER_X) % CLUSTER_Y;
    uint tz = c / (CLUSTER_X * CLUSTER_Y);

    float p00 = punctualLights.clusterProjection.x;
    float p11 = punctualLights.clusterProjection.y;
    float near = punctualLights.clusterProjection.z;
    float far = punctualLights.clusterProjection.w;
    vec2 size = punctualLights.clusterFrame.xy;
    // The slice's depths (distance along -z): near (far / near)^(k / CLUSTER_Z).
    float d0 = near * pow(far / near, float(tz) / float(CLUSTER_Z));
    float d1 = near * pow(far / near, float(tz + 1u) / float(CLUSTER_Z));
    float dm = CLUSTER_BOX_MARGIN * (d1 - d0);
    d0 = max(d0 - dm, 0.0);
    d1 = d1 + dm;
    // The tile's NDC range, one pixel and the margin wider; the first and last tiles reach
    // infinitely far out, as the clamp in shading does.
    vec2 pixelNdc = 2.0 / max(size, vec2(1.0));
    vec2 t0 = vec2(tx, ty) / vec2(CLUSTER_X, CLUSTER_Y) * 2.0 - 1.0;
    vec2 t1 = vec2(tx + 1u, ty + 1u) / vec2(CLUSTER_X, CLUSTER_Y) * 2.0 - 1.0;
    vec2 tm = (t1 - t0) * CLUSTER_BOX_MARGIN + pixelNdc;
    t0 -= tm;
    t1 += tm;
    // View x = ndc x * d / P00, y = ndc y * d / P11 (P11 < 0: Vulkan's y points down):
    // the froxel's box spans the four corners at both depths.
    vec2 inv = vec2(1.0 / p00, 1.0 / p11);
    vec2 a = t0 * inv * d0, b = t1 * inv * d0, e = t0 * inv * d1, f = t1 * inv * d1;
    vec2 lo = min(min(a, b), min(e, f));
    vec2 hi = max(max(a, b), max(e, f));
    vec3 boxLo = vec3(lo, d0);
    vec3 boxHi = vec3(hi, d1);

    uint n = min(punctualLights.count, uint(MAX_PUNCTUAL_LIGHTS));
    uint count = 0u;
    uint base = c * CLUSTER_MAX_LIGHTS;
    for (uint i = 0u; i < n; ++i) {
        float r = punctualLights.lights[i].range;
        bool reaches = !(r > 0.0); // no range: the inverse square law reaches everywhere
        if (!reaches) {
            vec3 v = (punctualLights.worldToView * vec4(punctualLights.lights[i].position, 1.0)).xyz;
            vec3 p = vec3(v.xy, -v.z);
            vec3 q = clamp(p, boxLo, boxHi) - p;
            reaches = dot(q, q) <= r * r;
        }
        if (reaches && punctualLights.lights[i].kind == LIGHT_SPOT && punctualLights.lights[i].spotScale > 0.0) {
            Light l = punctualLights.lights[i];
            // The spot's apex and axis in the clusters' frame (x, y as view space, z the
            // distance along -z), and the box's bounding sphere.
            vec3 v = (punctualLights.worldToView * vec4(l.position, 1.0)).xyz;
            vec3 axis = mat3(punctualLights.worldToView) * l.direction.xyz;
            vec3 apex = vec3(v.xy, -v.z);
            vec3 dir = normalize(vec3(axis.xy, -axis.z));
            vec3 centre = 0.5 * (boxLo + boxHi);
            float radius = 0.5 * length(boxHi - boxLo);
            reaches = spot_cone_reaches(apex, dir, -l.spotOffset / l.spotScale, l.range, centre, radius);
        }
        if (reaches) {
            if (count < CLUSTER_MAX_LIGHTS) {
                clusters.lightIndex[base + count] = i;
            }
            count += 1u;
        }
    }
    clusters.lightCount[c] = count;
}
