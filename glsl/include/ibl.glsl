// Image-based light: what the scene passes read of the environment (set SET_ENV) and
// the helpers every IBL shader shares (the equirectangular convention, spherical
// harmonics, low-discrepancy and hashed random numbers, GGX sampling). The
// precompute shaders (ibl_*.comp) and the shading (lighting.glsl) include it; the f64
// mirror of the arithmetic is src/brdf/ibl.rs.
#ifndef KAGAMI_IBL_GLSL
#define KAGAMI_IBL_GLSL

// Bindings of the environment (src/render/gpu.rs defines the same numbers; tests/reflect.rs
// checks them). Not in bindings.glsl: that file declares the material push constants,
// and the precompute shaders have push constants of their own.
// The environment's set (image-based light, render/ibl.rs): bound with every scene
// pipeline, a 1x1 black stand-in when the scene has no environment (HAS_ENV false, no
// code reads it then).
#define SET_ENV 2
#define BINDING_IBL_CB 0       // IblCb below
#define BINDING_PREFILTERED 1  // samplerCube: GGX-prefiltered radiance, mip = roughness * (levels - 1)
#define BINDING_DFG 2          // sampler2D: the split-sum DFG table, x = N.V, y = perceptual roughness
#define BINDING_ENV_MAP 3      // sampler2D: the unfiltered equirectangular environment
// The compute shading pass's set of the environment (its sets 0 and 1 are taken).
#define SET_ENV_COMPUTE 2


const float IBL_PI = 3.14159265358979;

// Equirectangular convention (src/scene/env.rs): u = phi / 2pi + 1/2 with phi =
// atan(d.x, -d.z), v = theta / pi with theta the angle from +Y; row 0 is the zenith,
// the centre column looks down -Z, u = 3/4 is +X.
vec2 dir_to_equirect(vec3 d) {
    float u = atan(d.x, -d.z) / (2.0 * IBL_PI) + 0.5;
    float v = acos(clamp(d.y, -1.0, 1.0)) / IBL_PI;
    return vec2(u, v);
}

vec3 equirect_to_dir(vec2 uv) {
    float phi = 2.0 * IBL_PI * (uv.x - 0.5);
    float theta = IBL_PI * uv.y;
    return vec3(sin(theta) * sin(phi), cos(theta), -sin(theta) * cos(phi));
}

// The 9 real spherical harmonics of bands 0-2 (Ramamoorthi & Hanrahan 2001), in
// kagami's axes; the constants are the basis' normalizations:
// 0.282095 = 1/(2 sqrt(pi)), 0.488603 = sqrt(3/(4 pi)), 1.092548 = sqrt(15/(4 pi)),
// 0.315392 = sqrt(5/(16 pi)), 0.546274 = sqrt(15/(16 pi)).
void sh_basis(vec3 d, out float y[9]) {
    y[0] = 0.282095;
    y[1] = 0.488603 * d.y;
    y[2] = 0.488603 * d.z;
    y[3] = 0.488603 * d.x;
    y[4] = 1.092548 * d.x * d.y;
    y[5] = 1.092548 * d.y * d.z;
    y[6] = 0.315392 * (3.0 * d.z * d.z - 1.0);
    y[7] = 1.092548 * d.x * d.z;
    y[8] = 0.546274 * (d.x * d.x - d.y * d.y);
}

// The unit direction through texel centre st in [-1, 1]^2 of cube face `face`, by
// Vulkan's cube-map face selection (+X, -X, +Y, -Y, +Z, -Z; s right, t down).
vec3 cube_dir(uint face, vec2 st) {
    vec3 d;
    if (face == 0u) d = vec3(1.0, -st.y, -st.x);
    else if (face == 1u) d = vec3(-1.0, -st.y, st.x);
    else if (face == 2u) d = vec3(st.x, 1.0, st.y);
    else if (face == 3u) d = vec3(st.x, -1.0, -st.y);
    else if (face == 4u) d = vec3(st.x, -st.y, 1.0);
    else d = vec3(-st.x, -st.y, -1.0);
    return normalize(d);
}

// Van der Corput radical inverse in base 2 (bit reversal), the second coordinate of the
// Hammersley set: deterministic, low-discrepancy sample points.
float radical_inverse(uint i) {
    return float(bitfieldReverse(i)) * 2.3283064365386963e-10; // 2^-32
}

vec2 hammersley(uint i, uint n) {
    return vec2((float(i) + 0.5) / float(n), radical_inverse(i));
}

// PCG hash (O'Neill 2014, the RXS-M-XS output of one LCG step): a fixed function from
// (pixel, sample) to random bits, so the Monte Carlo reference is repeatable.
uint pcg_hash(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// Uniform [0, 1) from the top 24 bits (exactly representable in fp32).
float hash_unit(uint h) {
    return float(h >> 8u) * 5.9604644775390625e-8; // 2^-24
}

// An orthonormal frame around unit n (Duff et al. 2017, branchless).
void basis_of(vec3 n, out vec3 t, out vec3 b) {
    float sgn = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (sgn + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + sgn * n.x * n.x * a, sgn * c, -sgn * n.x);
    b = vec3(c, sgn + n.y * n.y * a, -n.y);
}

// A half vector about n distributed as D_GGX(h) (h.n): cos^2 theta_h =
// (1 - u) / (1 + (alpha^2 - 1) u) (Walter et al. 2007, eq. 35-36).
vec3 sample_ggx_half(vec2 xi, vec3 n, float alpha) {
    float a2 = alpha * alpha;
    float cos2 = (1.0 - xi.x) / (1.0 + (a2 - 1.0) * xi.x);
    float cosT = sqrt(max(cos2, 0.0));
    float sinT = sqrt(max(1.0 - cos2, 0.0));
    float phi = 2.0 * IBL_PI * xi.y;
    vec3 t, b;
    basis_of(n, t, b);
    return normalize(t * (sinT * cos(phi)) + b * (sinT * sin(phi)) + n * cosT);
}

// A half vector distributed as GGX's visible normals for view v, in the tangent frame
// where the normal is +Z (Heitz 2018, listing 1), with roughness alpha.x along the
// frame's x and alpha.y along its y (the view stretched, the disc sampled, the normal
// unstretched); sample_ggx_vndf is the isotropic case.
vec3 sample_ggx_vndf_aniso(vec2 xi, vec3 v, vec2 alpha) {
    vec3 vh = normalize(vec3(alpha.x * v.x, alpha.y * v.y, v.z));
    float lensq = vh.x * vh.x + vh.y * vh.y;
    vec3 t1 = lensq > 0.0 ? vec3(-vh.y, vh.x, 0.0) * inversesqrt(lensq) : vec3(1.0, 0.0, 0.0);
    vec3 t2 = cross(vh, t1);
    float r = sqrt(xi.x);
    float phi = 2.0 * IBL_PI * xi.y;
    float p1 = r * cos(phi);
    float p2 = r * sin(phi);
    float s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * sqrt(max(1.0 - p1 * p1, 0.0)) + s * p2;
    vec3 nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    return normalize(vec3(alpha.x * nh.x, alpha.y * nh.y, max(0.0, nh.z)));
}

vec3 sample_ggx_vndf(vec2 xi, vec3 v, float alpha) {
    return sample_ggx_vndf_aniso(xi, v, vec2(alpha));
}

// GGX D, in fp32 for the precompute and the reference (brdf.glsl's D_GGX is in the
// shading precision and takes 1 - (N.H)^2 separately).
float ggx_d(float NoH, float alpha) {
    float a2 = alpha * alpha;
    float d = NoH * NoH * (a2 - 1.0) + 1.0;
    return a2 / (IBL_PI * d * d);
}

#ifdef KAGAMI_IBL_SHADING
// ---------------------------------------------------------------- what shading reads

layout(std140, set = SET_ENV, binding = BINDING_IBL_CB) uniform IblCb {
    vec4 sh[9];        // rgb per coefficient, order Y00, Y1-1, Y10, Y11, Y2-2, Y2-1, Y20, Y21, Y22;
                       // times the cosine lobe's A_l and the intensity: E(n) = sum sh[i] Y_i(n)
    vec4 toEnv[3];     // rows of the world-to-environment rotation (xyz)
    vec4 params;       // x: intensity, y: prefiltered mips - 1, z: DFG table size, w: unused
    uvec4 sampling;    // --ibl reference: x: first sample index of this frame, y: samples per frame
} iblCb;
layout(set = SET_ENV, binding = BINDING_PREFILTERED) uniform samplerCube g_prefiltered;
layout(set = SET_ENV, binding = BINDING_DFG) uniform sampler2D g_dfg;
layout(set = SET_ENV, binding = BINDING_ENV_MAP) uniform sampler2D g_envMap;

// A world direction in the environment's space (--env-rotation about +Y).
vec3 to_env(vec3 d) {
    return vec3(dot(iblCb.toEnv[0].xyz, d), dot(iblCb.toEnv[1].xyz, d), dot(iblCb.toEnv[2].xyz, d));
}

// Irradiance E(n) from the SH coefficients (world normal n).
vec3 sh_irradiance(vec3 n) {
    float y[9];
    sh_basis(to_env(n), y);
    vec3 e = vec3(0.0);
    for (int i = 0; i < 9; ++i) {
        e += iblCb.sh[i].rgb * y[i];
    }
    // A band-limited E can dip below 0 opposite a bright sun; radiance cannot.
    return max(e, vec3(0.0));
}

// The split-sum table at (N.V, perceptual roughness): texel centres are the table's
// nodes i/(n-1), so a value between nodes is their linear interpolation.
vec2 dfg_lookup(float NoV, float roughness) {
    float n = iblCb.params.z;
    vec2 uv = (vec2(NoV, roughness) * (n - 1.0) + 0.5) / n;
    return textureLod(g_dfg, uv, 0.0).xy;
}

// Prefiltered radiance around world direction r at perceptual roughness `roughness`.
vec3 prefiltered_radiance(vec3 r, float roughness) {
    return textureLod(g_prefiltered, to_env(r), roughness * iblCb.params.y).rgb * iblCb.params.x;
}

// Unfiltered environment radiance in world direction d (the reference, the background).
vec3 env_radiance(vec3 d) {
    return textureLod(g_envMap, dir_to_equirect(to_env(d)), 0.0).rgb * iblCb.params.x;
}
#endif

#endif
