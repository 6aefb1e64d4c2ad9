// brdf_corrected.glsl — the corrected models of brdf.glsl: glTF 2.0's BRDF (standard)
// and the Frostbite-renormalized Disney diffuse over GGX (frostbite). Included by
// brdf.glsl after the terms and the book models it builds on (its constants, helpers,
// Surface and `real` come from there), before the environment terms and the dispatch
// that use it; not meant to be included on its own. Mirrored in f64 by
// src/brdf/corrected.rs.
#ifndef KAGAMI_BRDF_CORRECTED_GLSL
#define KAGAMI_BRDF_CORRECTED_GLSL
#ifndef KAGAMI_BRDF_GLSL
#error "brdf_corrected.glsl is part of brdf.glsl: include brdf.glsl"
#endif

// ---------------------------------------------------------------- glTF 2.0

// The glTF 2.0 specification, Appendix B ("BRDF Implementation"), as the Khronos
// glTF-Sample-Renderer implements it: each function is one of the spec's named
// parts, so that layers (multi-scatter compensation, KHR_materials_*) can be put on
// top of them.
//
//   material        = mix(dielectric_brdf, metal_brdf, metallic)
//   metal_brdf      = conductor_fresnel(f0 = baseColor, bsdf = specular_brdf(alpha))
//   dielectric_brdf = fresnel_mix(ior = 1.5, base = diffuse_brdf(baseColor),
//                                 layer = specular_brdf(alpha))

// Normal-incidence reflectance of an interface from vacuum into a medium of index
// `ior` (Fresnel's equations at 0 degrees): ((ior - 1) / (ior + 1))^2.
real f0_from_ior(real ior) {
    real r = (ior - R(1.0)) / (ior + R(1.0));
    return r * r;
}

// specular_brdf(alpha) = V * D: GGX distribution (Walter et al. 2007) times the
// height-correlated Smith visibility (Heitz 2014), which includes 1/(4 N.L N.V) and
// the spec's Heaviside terms (0 below the horizon). In fp32 in both precisions, and
// clamped to the largest finite `real` (fp16: the grazing mirror reaches 1e7) so that
// no Inf reaches the Fresnel products.
float specular_brdf(real NoH, real oneMinusNoHSquared, real NoV, real NoL, real a) {
    real D = D_GGX(NoH, oneMinusNoHSquared, a);
    float Vis = V_SmithGGXCorrelated(float(NoV), float(NoL), float(a));
    return min(float(D) * Vis, REAL_MAX);
}

// diffuse_brdf(color) = (1 / pi) * color: Lambert.
real3 diffuse_brdf(real3 color) {
    return color * Fd_Lambert();
}

// fresnel_mix(ior, base, layer): the dielectric. The specular layer reflects the
// Schlick Fresnel fr of the interface (f0 from ior, f90 = 1, at V.H); the base
// (diffuse) gets the rest: mix(base, layer, fr) = (1 - fr) base + fr layer.
real3 fresnel_mix(real ior, real3 base, real3 layer, real VoH) {
    real fr = F_Schlick(f0_from_ior(ior), VoH);
    return mix(base, layer, fr);
}

// conductor_fresnel(f0, bsdf): the metal. The specular bsdf tinted by the Schlick
// Fresnel with the base colour as f0 (f90 = 1, at V.H).
real3 conductor_fresnel(real3 f0, real3 bsdf, real VoH) {
    return bsdf * F_Schlick3(f0, VoH);
}

// KHR_materials_ior and KHR_materials_specular: the dielectric's Fresnel with a coloured
// f0 = min(f0_from_ior(ior) * specularColor, 1) * specularWeight and f90 = specularWeight,
// mixed per channel: (1 - fr) base + fr layer. With ior 1.5 and white weight 1 it is
// fresnel_mix.
real3 fresnel_mix_specular(real ior, real3 specularColor, real specularWeight, real3 base, real3 layer, real VoH) {
    real3 f0 = min(real3(f0_from_ior(ior)) * specularColor, real3(1.0)) * specularWeight;
    real3 fr = f0 + (real3(specularWeight) - f0) * pow5(R(1.0) - VoH);
    return mix(base, layer, fr);
}

// What every GGX model here derives from unit n, l, v and the material, with the
// corrected models' clamps: base colour, metallic and smoothness to [0, 1], the
// roughness to >= MIN_PERCEPTUAL_ROUGHNESS (alpha = roughness^2), both cosines to
// >= MIN_N_DOT_V; 1 - (N.H)^2 as |N x H|^2 (see D_GGX), and for h = 0 (l = -v, seen
// from below) the values of an h perpendicular to n, as D3D's saturate(NaN) = 0 would
// give for N.H.
struct GgxGeometry {
    real3 baseColor;
    real metal;
    real roughness;
    real a;
    real NoL;
    real NoV;
    real NoH;
    real VoH;
    real LoH;
    real oneMinusNoHSquared;
};

GgxGeometry ggx_geometry(real3 n, real3 l, real3 v, real3 albedo, real metallic, real smoothness) {
    GgxGeometry g;
    g.baseColor = real3(brdf_saturate(albedo.r), brdf_saturate(albedo.g), brdf_saturate(albedo.b));
    g.metal = brdf_saturate(metallic);
    g.roughness = max(R(1.0) - brdf_saturate(smoothness), MIN_PERCEPTUAL_ROUGHNESS);
    g.a = g.roughness * g.roughness;
    g.NoL = max(brdf_saturate(dot(n, l)), MIN_N_DOT_V);
    g.NoV = max(brdf_saturate(dot(n, v)), MIN_N_DOT_V);
    real3 h = brdf_safe_normalize(l + v);
    g.NoH = brdf_saturate(dot(n, h));
    g.VoH = brdf_saturate(dot(v, h));
    g.LoH = brdf_saturate(dot(l, h));
    real3 NxH = cross(n, h);
    g.oneMinusNoHSquared = (dot(h, h) > R(0.0)) ? dot(NxH, NxH) : R(1.0);
    return g;
}

// standard with KHR_materials_ior / _specular: BRDF_Standard with its dielectric built by
// fresnel_mix_specular; its diffuse lobe weighted by `diffuseWeight` (1, or with
// KHR_materials_transmission 1 - transmission: the rest transmits, transmission.glsl).
real3 BRDF_Standard_dielectric(real3 n, real3 l, real3 v, real3 albedo, real metallic, real smoothness, real ior, real3 specularColor, real specularWeight, real diffuseWeight) {
    GgxGeometry g = ggx_geometry(n, l, v, albedo, metallic, smoothness);
    real3 specular = real3(real(specular_brdf(g.NoH, g.oneMinusNoHSquared, g.NoV, g.NoL, g.a)));
    real3 dielectric = fresnel_mix_specular(ior, specularColor, specularWeight, diffuse_brdf(g.baseColor) * diffuseWeight, specular, g.VoH);
    real3 metalBrdf = conductor_fresnel(g.baseColor, specular, g.VoH);
    return mix(dielectric, metalBrdf, g.metal);
}

// KHR_materials_anisotropy: GGX with roughness at along the direction T and ab along
// B = N x T (the extension: at = mix(a, 1, strength^2), ab = a; Burley 2012's
// anisotropic GGX), D = 1 / (pi at ab ((T.H/at)^2 + (B.H/ab)^2 + (N.H)^2)^2) written as
// a2 w2^2 / pi with a2 = at ab and w2 = a2 / |(ab T.H, at B.H, a2 N.H)|^2, which at
// at = ab = a is D_GGX exactly.
float D_GGX_anisotropic(float NoH, float ToH, float BoH, float at, float ab) {
    float a2 = at * ab;
    vec3 f = vec3(ab * ToH, at * BoH, a2 * NoH);
    float w2 = a2 / max(dot(f, f), 1e-30);
    return a2 * w2 * w2 / float(BRDF_PI);
}

// Its height-correlated Smith visibility (Heitz 2014, anisotropic Lambda):
// 1 / (2 (N.L |(at T.V, ab B.V, N.V)| + N.V |(at T.L, ab B.L, N.L)|)).
float V_GGX_anisotropic(float NoL, float NoV, float ToV, float BoV, float ToL, float BoL, float at, float ab) {
    float lv = NoL * length(vec3(at * ToV, ab * BoV, NoV));
    float ll = NoV * length(vec3(at * ToL, ab * BoL, NoL));
    return 0.5 / max(lv + ll, float(BRDF_MIN_DIVISOR));
}

// Standard's BRDF (with the dielectric parameters), extended: with
// KHR_materials_anisotropy (strength > 0) the stretched lobe replaces specular_brdf;
// with KHR_materials_iridescence (iridescence > 0) each Fresnel is mixed toward the thin
// film's reflectance at N.V (irD over the dielectric's f0, irM over the metal's base
// colour: iridescence.glsl), as the extension mixes them. Nothing else changes: with
// both off it is BRDF_Standard_dielectric.
vec3 BRDF_Standard_layered(vec3 n, vec3 l, vec3 v, Surface s, float ior, vec3 specularColor, float specularWeight, float diffuseWeight, vec3 t, float strength, float iridescence, vec3 irD, vec3 irM) {
    GgxGeometry g = ggx_geometry(real3(n), real3(l), real3(v), s.albedo, s.metallic, s.smoothness);
    vec3 h = normalize(l + v);
    float a = float(g.a);
    float NoL = float(g.NoL);
    float NoV = float(g.NoV);
    float VoH = float(g.VoH);
    float spec;
    if (strength > 0.0) {
        vec3 b = cross(n, t);
        float at = mix(a, 1.0, strength * strength);
        spec = D_GGX_anisotropic(clamp(dot(n, h), 0.0, 1.0), dot(t, h), dot(b, h), at, a) * V_GGX_anisotropic(NoL, NoV, dot(t, v), dot(b, v), dot(t, l), dot(b, l), at, a);
    } else {
        spec = specular_brdf(g.NoH, g.oneMinusNoHSquared, g.NoV, g.NoL, g.a);
    }
    spec = min(spec, float(REAL_MAX));
    vec3 base = vec3(g.baseColor);
    float fc = float(pow5(real(1.0 - VoH)));
    vec3 f0 = min(vec3(float(f0_from_ior(real(ior)))) * specularColor, vec3(1.0)) * specularWeight;
    vec3 frD = mix(f0 + (vec3(specularWeight) - f0) * fc, irD, iridescence);
    vec3 frM = mix(base + (vec3(1.0) - base) * fc, irM, iridescence);
    vec3 dielectric = mix(base * float(Fd_Lambert()) * diffuseWeight, vec3(spec), frD);
    return mix(dielectric, spec * frM, float(g.metal));
}

// BRDF_Standard_layered's light from direction L (unit), lightColor its illuminance.
vec3 shade_standard_layered(Surface s, vec3 L, vec3 lightColor, float ior, vec3 specularColor, float specularWeight, float diffuseWeight, vec3 t, float strength, float iridescence, vec3 irD, vec3 irM) {
    vec3 n = vec3(brdf_safe_normalize(s.N));
    vec3 l = vec3(brdf_safe_normalize(real3(L)));
    vec3 v = vec3(brdf_safe_normalize(s.V));
    float NoL = clamp(dot(n, l), 0.0, 1.0);
    if (!(NoL > 0.0)) return vec3(0.0);
    return BRDF_Standard_layered(n, l, v, s, ior, specularColor, specularWeight, diffuseWeight, t, strength, iridescence, irD, irM) * lightColor * NoL;
}

// The direction the environment's specular light is looked up along for an
// anisotropic lobe: the reflection about a normal bent toward the plane the lobe
// stretches in, the more the stronger and smoother (Filament's and the Khronos
// renderer's approximation of the anisotropic prefilter).
vec3 anisotropic_reflection(vec3 n, vec3 v, vec3 t, float strength, float roughness) {
    vec3 b = cross(n, t);
    vec3 tangentOfV = cross(b, v);
    vec3 normalOfV = cross(tangentOfV, b);
    float bend = 1.0 - strength * (1.0 - roughness);
    float bend2 = bend * bend;
    vec3 bent = mix(normalOfV, n, bend2 * bend2);
    // (v along b: no plane to bend toward; the plain reflection.)
    return dot(bent, bent) > 1e-12 ? reflect(-v, normalize(bent)) : reflect(-v, n);
}

// shade_standard with the dielectric parameters.
real3 shade_standard_dielectric(Surface s, real3 L, real3 lightColor, real ior, real3 specularColor, real specularWeight, real diffuseWeight) {
    real3 n = brdf_safe_normalize(s.N);
    real3 l = brdf_safe_normalize(L);
    real3 v = brdf_safe_normalize(s.V);
    real NoL = brdf_saturate(dot(n, l));
    if (!(NoL > R(0.0))) return real3(0.0);
    return BRDF_Standard_dielectric(n, l, v, s.albedo, s.metallic, s.smoothness, ior, specularColor, specularWeight, diffuseWeight) * lightColor * NoL;
}

// standard: the glTF 2.0 BRDF f(l, v) (no cosine) for unit n, l, v with N.L > 0, the
// metallic-roughness material (roughness = 1 - smoothness, alpha = roughness^2).
// Albedo, metallic and smoothness are clamped to [0,1] (bad input); the roughness is
// kept >= MIN_PERCEPTUAL_ROUGHNESS and both cosines >= MIN_N_DOT_V (see there).
// Linear in metallic: a metallic m shades as (1 - m) * metallic 0 + m * metallic 1.
real3 BRDF_Standard(real3 n, real3 l, real3 v, real3 albedo, real metallic, real smoothness) {
    GgxGeometry g = ggx_geometry(n, l, v, albedo, metallic, smoothness);
    real3 specular = real3(real(specular_brdf(g.NoH, g.oneMinusNoHSquared, g.NoV, g.NoL, g.a)));
    real3 dielectric = fresnel_mix(DIELECTRIC_IOR, diffuse_brdf(g.baseColor), specular, g.VoH);
    real3 metalBrdf = conductor_fresnel(g.baseColor, specular, g.VoH);
    return mix(dielectric, metalBrdf, g.metal);
}

// standard: BRDF_Standard * lightColor * N.L, with N, L, V normalized (zero on
// degenerate input) and 0 when the light is behind the surface.
real3 shade_standard(Surface s, real3 L, real3 lightColor) {
    real3 n = brdf_safe_normalize(s.N);
    real3 l = brdf_safe_normalize(L);
    real3 v = brdf_safe_normalize(s.V);
    real NoL = brdf_saturate(dot(n, l));
    // Light behind the surface, or a zero normal / light direction.
    if (!(NoL > R(0.0))) return real3(0.0);
    real3 f = BRDF_Standard(n, l, v, s.albedo, s.metallic, s.smoothness);
    return f * lightColor * NoL;
}

// ---------------------------------------------------------------- frostbite

// frostbite: the first corrected BRDF f(l, v) (no cosine), for unit n, l, v with N.L > 0:
// GGX D, height-correlated Smith V, Schlick F with f0 = lerp(0.04, albedo,
// metallic), plus Disney/Frostbite diffuse of colour albedo (1 - metallic) / pi
// weighted by the Fresnel transmission (1 - F(N.L)) (1 - F(N.V)).
// Albedo, metallic and smoothness are clamped to [0,1] (bad input).
real3 BRDF_Frostbite(real3 n, real3 l, real3 v, real3 albedo, real metallic, real smoothness) {
    GgxGeometry g = ggx_geometry(n, l, v, albedo, metallic, smoothness);
    real3 baseColor = g.baseColor;
    real metal = g.metal;
    real roughness = g.roughness;
    real a = g.a;
    real3 f0 = brdf_lerp3(real3(DIELECTRIC_F0), baseColor, metal);
    real3 diffuseColor = baseColor * (R(1.0) - metal);
    real NoL = g.NoL;
    real NoV = g.NoV;
    real NoH = g.NoH;
    real LoH = g.LoH;
    real oneMinusNoHSquared = g.oneMinusNoHSquared;

    real D = D_GGX(NoH, oneMinusNoHSquared, a);
    float Vis = V_SmithGGXCorrelated(float(NoV), float(NoL), float(a));
    real3 F = F_Schlick3(f0, LoH);
    // D * Vis in fp32, clamped to the largest finite `real` (fp16: the grazing mirror
    // reaches 1e7), so that no Inf reaches F's product.
    real3 Fr = real(min(float(D) * Vis, REAL_MAX)) * F;
    real3 Fd = diffuseColor * (Fd_DisneyFrostbite(NoL, NoV, LoH, roughness) * Fd_Lambert());
    // Energy coupling: the diffuse lobe gets only what the specular interface
    // transmits, in and out (Ashikhmin & Shirley 2000; Kelemen & Szirmay-Kalos
    // 2001), a factor symmetric in l and v. Without it Disney/Frostbite diffuse +
    // GGX reflect up to 1.098 of the light at grazing views (roughness 1, N.V =
    // 0.01) and 1.031 at roughness 0.045 (docs/energy.md).
    Fd *= (real3(1.0) - F_Schlick3(f0, NoL)) * (real3(1.0) - F_Schlick3(f0, NoV));
    return Fd + Fr;
}

// frostbite: BRDF_Frostbite * lightColor * N.L, with N, L, V normalized
// (zero on degenerate input) and 0 when the light is behind the surface.
real3 shade_frostbite(Surface s, real3 L, real3 lightColor) {
    real3 n = brdf_safe_normalize(s.N);
    real3 l = brdf_safe_normalize(L);
    real3 v = brdf_safe_normalize(s.V);
    real NoL = brdf_saturate(dot(n, l));
    // Light behind the surface, or a zero normal / light direction.
    if (!(NoL > R(0.0))) return real3(0.0);
    real3 f = BRDF_Frostbite(n, l, v, s.albedo, s.metallic, s.smoothness);
    return f * lightColor * NoL;
}

#endif
