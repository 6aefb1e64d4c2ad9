// The per-direction parts of the KHR_materials_* layers and the dielectric's parameters:
// one light's (or one sampled direction's) sheen and clearcoat lobes, with no descriptor
// of their own, so that the raster light loop (lighting.glsl) and the path tracer
// (path_trace.comp) evaluate the same functions. Moved here from lighting.glsl unchanged.
#ifndef KAGAMI_LAYERS_GLSL
#define KAGAMI_LAYERS_GLSL

#include "brdf.glsl"

// KHR_materials_dispersion: the half spread of the per-channel IORs (the raster's transmission.glsl and the path tracer) for dispersion 1
// (20 / Abbe number), as the extension's README relates IOR and Abbe number around the
// d line: ior_{r,b} = ior -/+ (ior - 1) DISPERSION_HALF_SPREAD dispersion.
const float DISPERSION_HALF_SPREAD = 0.025;

// Squared length under which anisotropy_direction's vectors count as zero: far below a
// unit vector's, far above fp32 denormals (surface.glsl's MIN_LENGTH_SQ).
const float ANISOTROPY_MIN_LENGTH_SQ = 1e-12;

vec3 anisotropy_normalize(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    return l2 > ANISOTROPY_MIN_LENGTH_SQ ? v * inversesqrt(l2) : fallback;
}

// KHR_materials_anisotropy at a surface point, for the raster (surface.glsl) and the
// path tracer (path_surface.glsl) alike: the strength in [0, 1], returned, and in `T`
// the unit direction the lobe stretches along. `params`: MATERIAL_ANISOTROPY (the
// strength, the rotation's cosine and sine). `texel`: where `textured`, the direction
// texture's RGB: RG the direction in the tangent frame ([0, 1] for [-1, 1]), B a factor
// of the strength. The direction (the texture's, else the tangent) is turned by the
// rotation toward the binormal (counter-clockwise), then put into the plane of the unit
// shading normal `N` (a normal map tilts it), falling back to the tangent's projection.
float anisotropy_direction(vec4 params, bool textured, vec3 texel, vec3 N, vec3 tangent, vec3 binormal, out vec3 T) {
    vec2 dir = vec2(1.0, 0.0);
    float strength = params.x;
    if (textured) {
        dir = anisotropy_normalize(vec3(texel.rg * 2.0 - 1.0, 0.0), vec3(1.0, 0.0, 0.0)).xy;
        strength *= texel.b;
    }
    float c = params.y;
    float sn = params.z;
    dir = vec2(c * dir.x - sn * dir.y, sn * dir.x + c * dir.y);
    vec3 t = tangent * dir.x + binormal * dir.y;
    T = anisotropy_normalize(t - N * dot(N, t), anisotropy_normalize(tangent - N * dot(N, tangent), vec3(1.0, 0.0, 0.0)));
    return clamp(strength, 0.0, 1.0);
}

// KHR_materials_ior / _specular parameters of standard's dielectric, and the weight of
// its diffuse lobe (1 - KHR_materials_transmission's factor: the rest transmits).
// With KHR_materials_anisotropy the specular lobe's shape too: its strength (0:
// isotropic) and the unit direction it stretches along.
struct Dielectric {
    float ior;
    vec3 specularColor;
    float specularWeight;
    float diffuseWeight;
    float anisotropy;
    vec3 anisotropyT;
    // KHR_materials_iridescence: the film's weight (0: none) and its Fresnel at N.V over
    // the dielectric's f0 (irD) and over the metal's base colour (irM).
    float iridescence;
    vec3 irD;
    vec3 irM;
};

// glTF's defaults: IOR 1.5, white, weight 1 (shade_lit then shades as fresnel_mix does).
Dielectric dielectric_default() {
    Dielectric d;
    d.ior = float(DIELECTRIC_IOR);
    d.specularColor = vec3(1.0);
    d.specularWeight = 1.0;
    d.diffuseWeight = 1.0;
    d.anisotropy = 0.0;
    d.anisotropyT = vec3(1.0, 0.0, 0.0);
    d.iridescence = 0.0;
    d.irD = vec3(0.0);
    d.irM = vec3(0.0);
    return d;
}

// KHR_materials_sheen (the extension's README, "Theory"): the Charlie distribution of
// Estevez & Kulla 2017, D = (2 + 1/alpha) sin(theta_h)^(1/alpha) / (2 pi), alpha =
// roughness^2 ...
float D_Charlie(float NoH, float alpha) {
    float invAlpha = 1.0 / alpha;
    float sin2h = max(1.0 - NoH * NoH, 0.0);
    return (2.0 + invAlpha) * pow(sin2h, 0.5 * invAlpha) / (2.0 * float(BRDF_PI));
}

// ... their visibility through the curve fit of Lambda, V = 1 / ((1 + Lambda(N.V) +
// Lambda(N.L)) 4 N.V N.L), the fit's coefficients interpolated by (1 - alpha)^2 ...
float sheen_L(float x, float alpha) {
    float t = (1.0 - alpha) * (1.0 - alpha);
    float a = mix(21.5473, 25.3245, t);
    float b = mix(3.82987, 3.32435, t);
    float c = mix(0.19823, 0.16801, t);
    float d = mix(-1.97760, -1.27393, t);
    float e = mix(-4.32054, -4.85967, t);
    return a / (1.0 + b * pow(x, c)) + d * x + e;
}
float sheen_lambda(float cosTheta, float alpha) {
    return cosTheta < 0.5 ? exp(sheen_L(cosTheta, alpha)) : exp(2.0 * sheen_L(0.5, alpha) - sheen_L(1.0 - cosTheta, alpha));
}
float V_Charlie(float NoV, float NoL, float alpha) {
    return 1.0 / ((1.0 + sheen_lambda(NoV, alpha) + sheen_lambda(NoL, alpha)) * (4.0 * NoV * NoL));
}

// ... and the README's fit of the sheen lobe's directional albedo, which scales the base
// down by 1 - max(sheen colour) E(N.V) (the albedo-scaling layer).
float sheen_albedo(float NoV, float alpha) {
    float c = 1.0 - NoV;
    return 0.65584461 * c * c * c + 1.0 / (4.16526551 + exp(-7.97291361 * sqrt(alpha) + 6.33516894));
}

// The smallest sheen roughness: alpha = 1e-3 keeps 1/alpha and the pow exponent finite
// (a smoother sheen is a delta at grazing angles that no pixel resolves).
const float MIN_SHEEN_ROUGHNESS = 0.0316;

// One light's sheen lobe: sheenColor D V E N.L (0 below the horizon).
vec3 sheen_light(vec3 N, vec3 V, vec3 L, vec3 color, vec3 sheenColor, float NoV, float alpha) {
    float NoLraw = dot(N, L);
    if (!(NoLraw > 0.0)) {
        return vec3(0.0);
    }
    float NoL = max(NoLraw, float(MIN_N_DOT_V));
    vec3 hv = L + V;
    float h2 = dot(hv, hv);
    vec3 H = h2 > float(BRDF_MIN_DIVISOR) ? hv * inversesqrt(h2) : N;
    float NoH = clamp(dot(N, H), 0.0, 1.0);
    return sheenColor * (D_Charlie(NoH, alpha) * V_Charlie(NoV, NoL, alpha)) * color * NoLraw;
}

// One light on the coat: specular_brdf(alpha_c) F(V.H) E N_c.L (0 below the horizon).
vec3 clearcoat_light(vec3 Nc, vec3 V, vec3 L, vec3 color, float NoV, float a, float f0) {
    float NoLraw = dot(Nc, L);
    if (!(NoLraw > 0.0)) {
        return vec3(0.0);
    }
    float NoL = max(NoLraw, float(MIN_N_DOT_V));
    // L = -V (no half vector): the normal's, whose lobe value is then finite and tiny.
    vec3 hv = L + V;
    float h2 = dot(hv, hv);
    vec3 H = h2 > float(BRDF_MIN_DIVISOR) ? hv * inversesqrt(h2) : Nc;
    float NoH = clamp(dot(Nc, H), 0.0, 1.0);
    float VoH = clamp(dot(V, H), 0.0, 1.0);
    vec3 NxH = cross(Nc, H);
    float DV = specular_brdf(real(NoH), real(dot(NxH, NxH)), real(NoV), real(NoL), real(a));
    float F = f0 + (1.0 - f0) * float(pow5(real(1.0 - VoH)));
    return DV * F * color * NoLraw;
}

#endif
