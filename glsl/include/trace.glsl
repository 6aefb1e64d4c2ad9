// Ray tracing against the CPU-built BVH (src/trace/bvh.rs builds and lays it out,
// src/trace/gpu.rs uploads it): the watertight ray-triangle test of Woop, Benthin and
// Wald (JCGT 2013), the robust slab test (Ize, JCGT 2013), and stack-based closest-hit
// and any-hit traversals. Every function mirrors src/trace/intersect.rs and
// traverse.rs operation for operation; `precise` keeps the compiler from fusing a
// multiply and an add (an FMA rounds once where the CPU rounds twice, and the two
// triangles of a shared edge would no longer compute its edge function with opposite
// signs exactly: rays would slip between them).
//
// The includer may define SET_TRACE before including (default 0).
#ifndef KAGAMI_TRACE_GLSL
#define KAGAMI_TRACE_GLSL

#ifndef SET_TRACE
#define SET_TRACE 0
#endif
// The node and triangle arrays (src/trace/gpu.rs BINDING_BVH_*).
#define BINDING_BVH_NODES 0
#define BINDING_BVH_TRIANGLES 1

// A child slot's index when the slot holds nothing (bvh.rs BVH_EMPTY).
#define BVH_EMPTY 0xffffffffu
// TraceHit.triangle of a ray that hit nothing (and the "no best yet" of the tie rule).
#define TRACE_NO_HIT 0xffffffffu
// Entries of the traversal stack: the builder keeps inner nodes at depth <= 61
// (bvh.rs BVH_MAX_DEPTH 62), and the stack holds one pending child per level plus the
// node in hand.
#define TRACE_STACK_SIZE 64
// Veltkamp's splitting constant for fp32: 2^12 + 1 cuts a 24-bit significand into two
// 12-bit halves whose products are exact (intersect.rs SPLITTER).
#define TRACE_SPLITTER 4097.0
// The slab test's far distance is scaled by 1 + 2 gamma(5), gamma(n) = n u / (1 - n u),
// u = 2^-24: a subtraction, a product and a reciprocal that Vulkan lets be 2.5 ULP off
// budget five roundings at either end. That is 1 + 5 ulp(1.0) in fp32
// (intersect.rs BOX_FAR_SCALE; a unit test checks the value).
#define TRACE_BOX_FAR_SCALE (1.0 + 5.0 * 1.1920928955078125e-7)
// Direction components below this magnitude are replaced by it before the reciprocal:
// 1/0 = inf would make (bound - origin) = 0 a NaN (intersect.rs MIN_DIR_COMPONENT).
#define TRACE_MIN_DIR 1e-30

// bvh.rs BvhNode: both children's boxes; count 0 is an inner node (or nothing when the
// index is BVH_EMPTY), count > 0 a leaf of triangles index .. index + count.
struct BvhNode {
    vec3 aLo;
    uint aIndex;
    vec3 aHi;
    uint aCount;
    vec3 bLo;
    uint bIndex;
    vec3 bHi;
    uint bCount;
};

// Child k (0: a, 1: b) of a node: its box, and its first node or triangle and triangle
// count (0: an inner node). Shared by the closest-hit and any-hit traversals.
void bvhChild(BvhNode node, int k, out vec3 lo, out vec3 hi, out uint index, out uint count) {
    lo = k == 0 ? node.aLo : node.bLo;
    hi = k == 0 ? node.aHi : node.bHi;
    index = k == 0 ? node.aIndex : node.bIndex;
    count = k == 0 ? node.aCount : node.bCount;
}

// bvh.rs TraceTriangle: world-space corners, the scene instance and the triangle of its
// mesh (indices 3t .. 3t + 3) it came from.
struct TraceTriangle {
    vec3 p0;
    uint instanceIndex;
    vec3 p1;
    uint triangleIndex;
    vec3 p2;
    uint pad;
};

layout(std430, set = SET_TRACE, binding = BINDING_BVH_NODES) readonly buffer BvhNodes {
    BvhNode bvhNodes[];
};
layout(std430, set = SET_TRACE, binding = BINDING_BVH_TRIANGLES) readonly buffer BvhTriangles {
    TraceTriangle bvhTriangles[];
};

// What a ray precomputes once (intersect.rs RayPre).
struct TracePre {
    vec3 origin;
    int kx;
    int ky;
    int kz;
    float sx;
    float sy;
    float sz;
    vec3 invDir;
};

// The nearest hit: distance, triangle (index into bvhTriangles, BVH order; TRACE_NO_HIT
// for none), barycentric weights of p1 and p2.
struct TraceHit {
    float t;
    uint triangle;
    float b1;
    float b2;
};

float traceSafeComponent(float d) {
    return abs(d) >= TRACE_MIN_DIR ? d : (d < 0.0 ? -TRACE_MIN_DIR : TRACE_MIN_DIR);
}

TracePre tracePrepare(vec3 origin, vec3 dir) {
    TracePre r;
    r.origin = origin;
    vec3 a = abs(dir);
    r.kz = (a.x >= a.y && a.x >= a.z) ? 0 : (a.y >= a.z ? 1 : 2);
    r.kx = r.kz == 2 ? 0 : r.kz + 1;
    r.ky = r.kx == 2 ? 0 : r.kx + 1;
    // A negative dominant component mirrors the 2D frame; swapping restores the winding.
    if (dir[r.kz] < 0.0) {
        int k = r.kx;
        r.kx = r.ky;
        r.ky = k;
    }
    precise float sx = dir[r.kx] / dir[r.kz];
    precise float sy = dir[r.ky] / dir[r.kz];
    precise float sz = 1.0 / dir[r.kz];
    r.sx = sx;
    r.sy = sy;
    r.sz = sz;
    precise vec3 inv = vec3(1.0) / vec3(traceSafeComponent(dir.x), traceSafeComponent(dir.y), traceSafeComponent(dir.z));
    r.invDir = inv;
    return r;
}

// The rounding error of a * b, exactly (Dekker's TwoProduct).
float traceProductError(float a, float b) {
    precise float p = a * b;
    precise float ca = TRACE_SPLITTER * a;
    precise float ah = ca - (ca - a);
    precise float al = a - ah;
    precise float cb = TRACE_SPLITTER * b;
    precise float bh = cb - (cb - b);
    precise float bl = b - bh;
    precise float e = (((ah * bh - p) + ah * bl) + al * bh) + al * bl;
    return e;
}

// a * b - c * d with the exact sign (see intersect.rs edge_function).
float traceEdge(float a, float b, float c, float d) {
    precise float e = a * b - c * d;
    if (e != 0.0) {
        return e;
    }
    precise float f = traceProductError(a, b) - traceProductError(c, d);
    return f;
}

// The watertight test, both faces, distances in [tmin, tmax].
bool traceTriangle(TracePre r, vec3 p0, vec3 p1, vec3 p2, float tmin, float tmax, out float t, out float b1, out float b2) {
    precise vec3 a = p0 - r.origin;
    precise vec3 b = p1 - r.origin;
    precise vec3 c = p2 - r.origin;
    precise float ax = a[r.kx] - r.sx * a[r.kz];
    precise float ay = a[r.ky] - r.sy * a[r.kz];
    precise float bx = b[r.kx] - r.sx * b[r.kz];
    precise float by = b[r.ky] - r.sy * b[r.kz];
    precise float cx = c[r.kx] - r.sx * c[r.kz];
    precise float cy = c[r.ky] - r.sy * c[r.kz];
    float u = traceEdge(cx, by, cy, bx);
    float v = traceEdge(ax, cy, ay, cx);
    float w = traceEdge(bx, ay, by, ax);
    t = 0.0;
    b1 = 0.0;
    b2 = 0.0;
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) {
        return false;
    }
    precise float det = u + v + w;
    if (det == 0.0) {
        return false;
    }
    precise float az = r.sz * a[r.kz];
    precise float bz = r.sz * b[r.kz];
    precise float cz = r.sz * c[r.kz];
    precise float bigT = u * az + v * bz + w * cz;
    precise float tt = bigT / det;
    if (!(tt >= tmin && tt <= tmax)) {
        return false;
    }
    precise float w1 = v / det;
    precise float w2 = w / det;
    t = tt;
    b1 = w1;
    b2 = w2;
    return true;
}

// The robust slab test: whether the ray enters [lo, hi] within [tmin, tmax], and where.
bool traceBox(TracePre r, vec3 lo, vec3 hi, float tmin, float tmax, out float enter) {
    precise vec3 t0 = (lo - r.origin) * r.invDir;
    precise vec3 t1 = (hi - r.origin) * r.invDir;
    vec3 nearT = min(t0, t1);
    vec3 farT = max(t0, t1);
    enter = max(max(max(nearT.x, nearT.y), nearT.z), tmin);
    precise float exitT = min(min(min(farT.x, farT.y), farT.z) * TRACE_BOX_FAR_SCALE, tmax);
    return enter <= exitT;
}

// Whether a hit at t on triangle tri replaces the best so far: equal distances go to
// the lower index (traverse.rs closer).
bool traceCloser(float t, uint tri, TraceHit best) {
    return t < best.t || (t == best.t && tri < best.triangle);
}

// The nearest hit within [tmin, tmax] (triangle TRACE_NO_HIT for none).
TraceHit traceClosest(vec3 origin, vec3 dir, float tmin, float tmax) {
    TracePre r = tracePrepare(origin, dir);
    TraceHit best;
    best.t = tmax;
    best.triangle = TRACE_NO_HIT;
    best.b1 = 0.0;
    best.b2 = 0.0;
    uint stackNode[TRACE_STACK_SIZE];
    float stackEnter[TRACE_STACK_SIZE];
    int top = 1;
    stackNode[0] = 0u;
    stackEnter[0] = tmin;
    while (top > 0) {
        top--;
        if (stackEnter[top] > best.t) {
            continue;
        }
        BvhNode node = bvhNodes[stackNode[top]];
        uint innerNode[2];
        float innerEnter[2];
        int count = 0;
        for (int k = 0; k < 2; k++) {
            vec3 lo, hi;
            uint index, n;
            bvhChild(node, k, lo, hi, index, n);
            float enter;
            if (!traceBox(r, lo, hi, tmin, best.t, enter)) {
                continue;
            }
            if (n > 0u) {
                for (uint i = index; i < index + n; i++) {
                    TraceTriangle tri = bvhTriangles[i];
                    float t, b1, b2;
                    if (traceTriangle(r, tri.p0, tri.p1, tri.p2, tmin, best.t, t, b1, b2) && traceCloser(t, i, best)) {
                        best.t = t;
                        best.triangle = i;
                        best.b1 = b1;
                        best.b2 = b2;
                    }
                }
            } else if (index != BVH_EMPTY) {
                innerNode[count] = index;
                innerEnter[count] = enter;
                count++;
            }
        }
        // The farther child goes on the stack first, so the nearer is popped next.
        if (count == 2 && innerEnter[0] < innerEnter[1]) {
            uint n = innerNode[0];
            innerNode[0] = innerNode[1];
            innerNode[1] = n;
            float e = innerEnter[0];
            innerEnter[0] = innerEnter[1];
            innerEnter[1] = e;
        }
        for (int k = 0; k < count; k++) {
            if (top < TRACE_STACK_SIZE) {
                stackNode[top] = innerNode[k];
                stackEnter[top] = innerEnter[k];
                top++;
            }
        }
    }
    if (best.triangle == TRACE_NO_HIT) {
        best.t = tmax;
    }
    return best;
}

// Whether anything lies within [tmin, tmax] (a shadow ray's question).
bool traceAny(vec3 origin, vec3 dir, float tmin, float tmax) {
    TracePre r = tracePrepare(origin, dir);
    uint stackNode[TRACE_STACK_SIZE];
    int top = 1;
    stackNode[0] = 0u;
    while (top > 0) {
        top--;
        BvhNode node = bvhNodes[stackNode[top]];
        for (int k = 0; k < 2; k++) {
            vec3 lo, hi;
            uint index, n;
            bvhChild(node, k, lo, hi, index, n);
            float enter;
            if (!traceBox(r, lo, hi, tmin, tmax, enter)) {
                continue;
            }
            if (n > 0u) {
                for (uint i = index; i < index + n; i++) {
                    TraceTriangle tri = bvhTriangles[i];
                    float t, b1, b2;
                    if (traceTriangle(r, tri.p0, tri.p1, tri.p2, tmin, tmax, t, b1, b2)) {
                        return true;
                    }
                }
            } else if (index != BVH_EMPTY && top < TRACE_STACK_SIZE) {
                stackNode[top] = index;
                top++;
            }
        }
    }
    return false;
}

#endif
