// Importance sampling of the environment on the GPU: src/trace/env_sampling.rs builds the
// piecewise-constant 2D distribution (luminance x sin theta; a marginal CDF over rows, a
// conditional CDF per row) and lays it out as EnvDistribution below (gpu_words); these
// functions mirror its `sample` and `pdf` in fp32. Convention: scene/env.rs's
// equirectangular mapping, turned about +Y by --env-rotation (envToWorld).
//
// The includer may define SET_ENV_SAMPLING and BINDING_ENV_DISTRIBUTION first.
#ifndef KAGAMI_ENV_SAMPLING_GLSL
#define KAGAMI_ENV_SAMPLING_GLSL

#ifndef SET_ENV_SAMPLING
#define SET_ENV_SAMPLING 0
#endif
// After trace.glsl's BVH arrays (0, 1) and its test shader's rays and hits (2, 3).
#ifndef BINDING_ENV_DISTRIBUTION
#define BINDING_ENV_DISTRIBUTION 4
#endif

// pi in fp32 (the nearest float; the CPU's std::f32::consts::PI).
#define ENV_PI 3.14159265358979
// The largest float below 1: a sampled coordinate stays inside [0, 1).
#define ENV_ONE_MINUS_EPSILON 0.99999994

// env_sampling.rs gpu_words: the header (GPU_HEADER_WORDS = 16 words), then `data`:
// func (width x height), the conditional CDFs (height x (width + 1)), the row
// integrals (height), the marginal CDF (height + 1).
layout(std430, set = SET_ENV_SAMPLING, binding = BINDING_ENV_DISTRIBUTION) readonly buffer EnvDistribution {
    uint width;
    uint height;
    float integral;     // the mean of func over [0, 1]^2
    float pad;
    vec4 envToWorld[3]; // rows (xyz) of the rotation about +Y
    float data[];
} envDist;

// Cephes' atanf (S. Moshier) range reduction: above tan(3 pi / 8) atan(x) is
// pi/2 - atan(1/x), above tan(pi / 8) pi/4 + atan((x - 1)/(x + 1)).
#define ENV_TAN_3PI_8 2.414213562373095
#define ENV_TAN_PI_8 0.4142135623730950
// Its odd polynomial on [0, tan(pi/8)] (coefficients of x^9, x^7, x^5, x^3): about
// 2e-7 relative error.
#define ENV_ATAN_C9 8.05374449538e-2
#define ENV_ATAN_C7 -1.38776856032e-1
#define ENV_ATAN_C5 1.99777106478e-1
#define ENV_ATAN_C3 -3.33329491539e-1

// atan(x) for x >= 0. GLSL's atan may be 4096 ULP off (Vulkan's bound), which on
// lavapipe moved directions by 1e-4 rad, across texel rows: a direction would get its
// neighbour's density. This one is within a few ULP, as the CPU's.
float envAtanPositive(float x) {
    float base = 0.0;
    if (x > ENV_TAN_3PI_8) {
        base = 0.5 * ENV_PI;
        x = -1.0 / x;
    } else if (x > ENV_TAN_PI_8) {
        base = 0.25 * ENV_PI;
        x = (x - 1.0) / (x + 1.0);
    }
    float z = x * x;
    return base + ((((ENV_ATAN_C9 * z + ENV_ATAN_C7) * z + ENV_ATAN_C5) * z + ENV_ATAN_C3) * z * x + x);
}

// atan2(y, x) in [-pi, pi] from envAtanPositive.
float envAtan2(float y, float x) {
    if (x == 0.0) {
        return y > 0.0 ? 0.5 * ENV_PI : (y < 0.0 ? -0.5 * ENV_PI : 0.0);
    }
    float a = envAtanPositive(abs(y) / abs(x));
    if (x < 0.0) {
        a = ENV_PI - a;
    }
    return y < 0.0 ? -a : a;
}

// The largest i in [0, n - 1] with data[base + i] <= u, over a CDF of n + 1 entries
// (env_sampling.rs find_interval: Rust's partition_point, minus one, clamped).
uint envFindInterval(uint base, uint n, float u) {
    uint first = 0u;
    uint count = n + 1u;
    while (count > 0u) {
        uint step = count / 2u;
        uint mid = first + step;
        if (envDist.data[base + mid] <= u) {
            first = mid + 1u;
            count -= step + 1u;
        } else {
            count = step;
        }
    }
    return uint(clamp(int(first) - 1, 0, int(n) - 1));
}

// One value of a 1D piecewise-constant distribution (env_sampling.rs sample_1d): its
// position in [0, 1), its bin, and the density there.
float envSample1d(uint cdfBase, uint funcBase, uint n, float integral, float u, out uint bin, out float pdf) {
    uint i = envFindInterval(cdfBase, n, u);
    float c0 = envDist.data[cdfBase + i];
    float w = envDist.data[cdfBase + i + 1u] - c0;
    float du = w > 0.0 ? (u - c0) / w : 0.0;
    bin = i;
    pdf = integral > 0.0 ? envDist.data[funcBase + i] / integral : 0.0;
    return min((float(i) + du) / float(n), ENV_ONE_MINUS_EPSILON);
}

vec3 envToWorldDir(vec3 d) {
    return vec3(dot(envDist.envToWorld[0].xyz, d), dot(envDist.envToWorld[1].xyz, d), dot(envDist.envToWorld[2].xyz, d));
}

vec3 envFromWorldDir(vec3 d) {
    return envDist.envToWorld[0].xyz * d.x + envDist.envToWorld[1].xyz * d.y + envDist.envToWorld[2].xyz * d.z;
}

// A world direction for uniform numbers (u1, u2) in [0, 1)^2 and its density over solid
// angle (0 at the poles).
vec3 envSample(float u1, float u2, out float pdf) {
    uint w = envDist.width;
    uint h = envDist.height;
    uint condBase = w * h;
    uint rowBase = condBase + h * (w + 1u);
    uint margBase = rowBase + h;
    uint row;
    float pdfV;
    float v = envSample1d(margBase, rowBase, h, envDist.integral, u1, row, pdfV);
    uint col;
    float pdfU;
    float u = envSample1d(condBase + row * (w + 1u), row * w, w, envDist.data[rowBase + row], u2, col, pdfU);
    float phi = 2.0 * ENV_PI * (u - 0.5);
    float theta = ENV_PI * v;
    float st = sin(theta);
    vec3 dir = vec3(st * sin(phi), cos(theta), -st * cos(phi));
    pdf = st > 0.0 ? pdfU * pdfV / (2.0 * ENV_PI * ENV_PI * st) : 0.0;
    return envToWorldDir(dir);
}

// The density over solid angle with which envSample returns the world direction dir (unit).
float envPdf(vec3 dir) {
    vec3 d = envFromWorldDir(dir);
    float st = sqrt(d.x * d.x + d.z * d.z);
    if (st <= 0.0 || envDist.integral <= 0.0) {
        return 0.0;
    }
    float u = fract(envAtan2(d.x, -d.z) / (2.0 * ENV_PI) + 0.5);
    float v = envAtan2(st, d.y) / ENV_PI;
    uint x = min(uint(u * float(envDist.width)), envDist.width - 1u);
    uint y = min(uint(v * float(envDist.height)), envDist.height - 1u);
    return envDist.data[y * envDist.width + x] / envDist.integral / (2.0 * ENV_PI * ENV_PI * st);
}

#endif
