// brdf.glsl — every BRDF term of kagami and its five shading models.
//
// Mirrored function for function, with the same names, in f64 by src/brdf.rs (the
// corrected models: src/brdf/corrected.rs, as brdf_corrected.glsl here);
// that mirror is the reference the GPU output is checked against, so any change
// here is made there too.
//
// Requires: GLSL 4.50 (Vulkan), `#extension GL_GOOGLE_include_directive : require`
// in the including shader, and with KAGAMI_FP16 also
// GL_EXT_shader_explicit_arithmetic_types_float16 (the device's shaderFloat16). No
// float64, no uniforms: the caller passes everything in (a Surface, one light, the
// ambient colour).
//
// Conventions: all vectors in one space (world); L is the unit direction from the
// surface TOWARD the light (the book's shaders use -lightDirection), V from the
// surface toward the eye. shade_light() returns radiance (BRDF x light x cosine).
//
// NaN policy. The book's HLSL survives its divisions by zero because Direct3D's
// max(), min() and saturate() return the non-NaN operand (saturate(NaN) = 0).
// GLSL leaves min/max/clamp with a NaN operand undefined, so the book models
// here compute exactly what the HLSL computes wherever the HLSL's result is
// finite, but without ever producing a NaN or Inf: every division is guarded
// before it happens (BRDF_MIN_DIVISOR), and brdf_saturate/brdf_max0 reproduce
// D3D's NaN -> 0 by comparison, as a second line of defence. The guards and the
// one range where they change a finite HLSL value (divisors in (0, 1e-30)) are
// documented at each constant.
#ifndef KAGAMI_BRDF_GLSL
#define KAGAMI_BRDF_GLSL

// Precision. The shading arithmetic uses `real` (and real3): fp32 by default; with
// KAGAMI_FP16 defined (the build compiles mesh.frag and brdf_probe.comp a second time
// so, and the including shader enables GL_EXT_shader_explicit_arithmetic_types_float16)
// it is fp16, with the constants below chosen for fp16's range (largest 65504,
// smallest normal 2^-14 = 6.1e-5, 11 significant bits). R(x) writes a literal of that
// type. Three things stay fp32 in both: the light and ambient colours (intensities up
// to 1e6 overflow fp16; the fp16 shaders multiply them in after the BRDF, which is
// linear in them), V_SmithGGXCorrelated (its divisor reaches 4e-7 at grazing angles,
// below fp16's normals) and the product D * Vis, clamped to REAL_MAX before it
// returns to fp16.
#ifdef KAGAMI_FP16
#define real float16_t
#define real3 f16vec3
#else
#define real float
#define real3 vec3
#endif
#define R(x) real(x)

#define SHADING_LAMBERT  0u   // Sample_07_01
#define SHADING_SIMPLE   1u   // Sample_07_02, quirks kept
#define SHADING_DISNEY   2u   // Sample_07_03, quirks kept
#define SHADING_STANDARD 3u   // the glTF 2.0 reference BRDF (spec, Appendix B)
#define SHADING_FROSTBITE 4u  // the first corrected model (Frostbite diffuse), kept for its energy table

// The models past the book's three, which read glTF's emission and occlusion. A macro,
// not a function, so that on a specialization constant it stays a constant expression.
#define SHADING_IS_GLTF(model) ((model) == SHADING_STANDARD || (model) == SHADING_FROSTBITE)

struct Surface {
    real3 N;          // unit shading normal (may be zero/non-unit on bad input: guarded)
    real3 V;          // unit direction from surface to eye
    real3 albedo;     // linear albedo / base colour
    real metallic;    // [0,1] nominally, may be outside on bad input
    real smoothness;  // [0,1] nominally (Unity convention; roughness = 1 - smoothness)
};

// ---------------------------------------------------------------- constants

// pi to float precision, for the corrected model.
const real BRDF_PI = R(3.14159265358979);
// The samples' own literal `3.1415926f` (one fp32 ulp below pi), kept in the book
// models so the port divides by the same number the HLSL does.
const real BOOK_PI = R(3.1415926);
// Sample_07_02/03 fix the Beckmann roughness at 0.76 instead of reading the
// material [quirk kept].
const real BOOK_BECKMANN_M = R(0.76);
// Sample_07_03 fixes the Disney diffuse roughness at 0.5 [quirk kept].
const real BOOK_DISNEY_ROUGHNESS = R(0.5);
// Frostbite renormalization (Lagarde & de Rousiers 2014, listing 1): the retro-
// reflection bias reaches 0.5 at roughness 1 ...
const real FROSTBITE_ENERGY_BIAS_MAX = R(0.5);
// ... and the diffuse is scaled down by 1/1.51 at roughness 1, the factor that
// brings Disney diffuse + GGX specular back to an albedo of about 1 at roughness 1.
const real FROSTBITE_ENERGY_FACTOR_MIN = R(1.0 / 1.51);
// Burley 2012: Fd90 = bias + 2 * roughness * cos^2(theta_d); the 2 is his fit of
// the grazing retro-reflection of the MERL measurements.
const real DISNEY_FD90_SCALE = R(2.0);
// Normal-incidence reflectance of dielectrics: 4%, i.e. an index of refraction of
// 1.5 ((n-1)/(n+1))^2, the usual value for non-metals in the metallic workflow
// (frostbite's f0; standard derives its f0 from DIELECTRIC_IOR).
const real DIELECTRIC_F0 = R(0.04);
// glTF 2.0's index of refraction of a dielectric without KHR_materials_ior (spec,
// Appendix B: "ior = 1.5"); f0_from_ior turns it into the 4% above.
const real DIELECTRIC_IOR = R(1.5);
#ifdef KAGAMI_FP16
// fp16: Filament's mobile (mediump) bound. alpha = 0.089^2 = 0.00792 and alpha^2 =
// 6.3e-5 stay above fp16's smallest normal (6.1e-5), so D_GGX's divisor
// (1 - NoH^2) + (NoH alpha)^2 keeps alpha's contribution, and D's peak
// 1/(pi alpha^2) = 5.1e3 stays below 65504. Smoother materials shade as 0.911.
const real MIN_PERCEPTUAL_ROUGHNESS = R(0.089);
#else
// Smallest perceptual roughness of the corrected model (alpha = 0.045^2 = 0.002025,
// alpha^2 = 4.1e-6). At alpha -> 0 D_GGX becomes a delta (0/0 at N.H = 1); at this
// bound its peak 1/(pi alpha^2) = 7.9e4 times the strongest light (1e6) stays far
// below fp32's max (3.4e38), and alpha^2 stays 34x above fp32's epsilon (1.2e-7)
// so the sum (1 - NoH^2) + (NoH alpha)^2 keeps alpha's contribution. Filament's
// fp32 value, so images are comparable.
const real MIN_PERCEPTUAL_ROUGHNESS = R(0.045);
#endif
// Both cosines of the corrected model are clamped to at least this inside the
// BRDF (Filament's MIN_N_DOT_V): V_SmithGGXCorrelated divides by
// NoL*Lambda_V + NoV*Lambda_L, which the clamp keeps >= 2e-4 * alpha >= 4e-7, a
// normal fp32 number, at grazing or back-facing (normal-mapped) views. Applied to
// N.L as well as N.V so the BRDF stays symmetric (reciprocal). It changes f only
// within 0.006 degrees of the horizon. (1e-4 is an fp16 normal too; the visibility
// is computed in fp32 in both precisions.)
const real MIN_N_DOT_V = R(1e-4);
#ifdef KAGAMI_FP16
// fp16: every guarded division has a divisor >= 2^-14, fp16's smallest normal, so an
// O(1) numerator gives a quotient <= 16384 < 65504 and the division is in the range
// where GLSL defines its precision. The book models' CookTorrance returns 0 where
// pi N.V N.H < 2^-14 (N.V below about 2e-5 at N.H = 1), which fp32 still evaluates.
const real BRDF_MIN_DIVISOR = R(6.103515625e-5);
// fp16: exp(-18) = 1.5e-8 is below half of fp16's smallest subnormal (6e-8), so it
// rounds to 0: D_Beckmann returns 0 beyond this exponent, which also keeps t >= 0.31
// (for m = 0.76) and 1/(4 m^2 t^4) <= 49, far from fp16 overflow.
const real BECKMANN_MAX_EXPONENT = R(18.0);
// Largest finite fp16.
const float REAL_MAX = 65504.0;
#else
// Every guarded division has a divisor >= this, or is not done. GLSL 4.50 gives
// division a precision only for divisors in [2^-126, 2^126]; 1e-30 is 8 decades
// above 2^-126 (1.2e-38), so a quotient of an O(1) numerator stays <= 1e30 and,
// times a light of 1e6, below fp32's max 3.4e38. The HLSL in f64 gives a finite
// nonzero value for divisors in (0, 1e-30) that this port returns as 0: no real
// input reaches it (unit vectors give V.H >= 5e-16 whenever H exists).
const real BRDF_MIN_DIVISOR = R(1e-30);
// exp(-746) is exactly 0 in f64 (the smallest subnormal is exp(-744.4)) and long
// since 0 in fp32 (exp(-104)), so D_Beckmann returns 0 without evaluating it when
// the exponent (1 - t^2)/(m^2 t^2) exceeds this: the value is unchanged in both
// precisions, and t^4 and t^2 stay away from fp32 underflow (for m = 0.76,
// N.H >= 0.048 whenever D != 0; the HLSL's 1/(4 m^2 t^4) overflows fp32 for
// N.H < 2e-10 and makes inf * 0).
const real BECKMANN_MAX_EXPONENT = R(746.0);
// Largest finite fp32.
const float REAL_MAX = 3.402823466e38;
#endif

// V_SmithGGXCorrelated is fp32 in both precisions, so its divisor guard is fp32's
// BRDF_MIN_DIVISOR (1e-30, see above) in both.
const float V_MIN_DIVISOR = 1e-30;

// ---------------------------------------------------------------- helpers

// Direct3D's saturate: clamp to [0,1], NaN -> 0 (by comparison, which is defined
// for NaN in GLSL, unlike clamp()).
real brdf_saturate(real x) {
    return (x > R(0.0)) ? min(x, R(1.0)) : R(0.0);
}

// Direct3D's max(x, 0): NaN -> 0.
real brdf_max0(real x) {
    return (x > R(0.0)) ? x : R(0.0);
}

// Direct3D's lerp, x + s (y - x) (not GLSL mix's x (1 - s) + y s, which rounds
// differently).
real brdf_lerp(real x, real y, real s) {
    return x + s * (y - x);
}
real3 brdf_lerp3(real3 x, real3 y, real s) {
    return x + s * (y - x);
}

// normalize() that returns the zero vector for a (near-)zero input instead of
// NaN (GLSL: 0 * inversesqrt(0)). Every use of the result goes through
// brdf_saturate(dot(., .)), and a zero vector gives there the 0 that D3D's
// saturate(NaN) gives, so the book's value is reproduced exactly.
real3 brdf_safe_normalize(real3 v) {
    real len2 = dot(v, v);
    return (len2 >= BRDF_MIN_DIVISOR) ? v * inversesqrt(len2) : real3(0.0);
}

// x^5 by multiplication: pow(x, 5.0) is undefined in GLSL for x < 0 and is an
// exp2/log2 pair on most GPUs.
real pow5(real x) {
    real x2 = x * x;
    return x2 * x2 * x;
}

// ---------------------------------------------------------------- terms

// Beckmann 1963 distribution, in the form of Cook & Torrance 1982:
// D = exp(-tan^2(a)/m^2) / (4 m^2 cos^4(a)), t = cos(a) = N.H in [0,1].
// Unnormalized as the paper (and the sample) write it: its projected integral is
// pi/4, not 1. Written in the sample's operation order.
real D_Beckmann(real NoH, real m) {
    real t = NoH;
    real t2 = t * t;
    real t4 = t * t * t * t;
    real m2 = m * m;
    if (m2 < BRDF_MIN_DIVISOR || t2 < BRDF_MIN_DIVISOR) return R(0.0);
    // exponent beyond BECKMANN_MAX_EXPONENT: exp() is exactly 0 (f64, fp32; fp16).
    if ((R(1.0) - t2) > BECKMANN_MAX_EXPONENT * m2 * t2) return R(0.0);
    real denom = R(4.0) * m2 * t4;
    if (denom < BRDF_MIN_DIVISOR) return R(0.0);
    real D = R(1.0) / denom;
    D *= exp((R(-1.0) / m2) * (R(1.0) - t2) / t2);
    return D;
}

// Walter, Marschner, Li & Torrance 2007, "Microfacet models for refraction"
// (GGX / Trowbridge-Reitz): D = a^2 / (pi ((N.H)^2 (a^2 - 1) + 1)^2).
// Written with 1 - (N.H)^2 passed in (the caller takes it as |N x H|^2,
// Lagrange's identity, as Filament does), which fp32 keeps accurate near N.H = 1
// where 1 - NoH^2 would cancel. The divisor is >= a^2 for a unit H.
real D_GGX(real NoH, real oneMinusNoHSquared, real a) {
    real aNoH = NoH * a;
    real d = oneMinusNoHSquared + aNoH * aNoH;
    if (d < BRDF_MIN_DIVISOR) return R(0.0);
    real k = a / d;
    return k * k * (R(1.0) / BRDF_PI);
}

// Schlick 1994, "An inexpensive BRDF model for physically-based rendering":
// F = f0 + (1 - f0)(1 - u)^5, scalar f0 (the sample's SpcFresnel).
real F_Schlick(real f0, real VoH) {
    return f0 + (R(1.0) - f0) * pow5(R(1.0) - VoH);
}

// Schlick 1994 with a colour f0 and f90 = 1 (the corrected model).
real3 F_Schlick3(real3 f0, real VoH) {
    return f0 + (real3(1.0) - f0) * pow5(R(1.0) - VoH);
}

// Cook & Torrance 1982 geometric attenuation (V-groove, Torrance-Sparrow 1967):
// G = min(1, 2 NoH NoV / VoH, 2 NoH NoL / VoH), as the sample writes it.
// Evaluated without dividing when the quotient would be >= 1: rounding is
// monotonic, so this returns exactly what the HLSL returns, including its 1 at
// VoH = 0, where D3D's min(1, inf or NaN) gives 1.
real G_CookTorranceBook(real NoH, real NoV, real NoL, real VoH) {
    real c = min(R(2.0) * NoH * NoV, R(2.0) * NoH * NoL);
    if (c >= VoH) return R(1.0);
    if (VoH < BRDF_MIN_DIVISOR) return R(0.0);  // c < VoH < BRDF_MIN_DIVISOR
    return c / VoH;
}

// Heitz 2014, "Understanding the masking-shadowing function in microfacet-based
// BRDFs", height-correlated Smith for GGX, as the visibility
// V = G2 / (4 NoL NoV) = 0.5 / (NoL sqrt(NoV^2 (1 - a^2) + a^2) + NoV sqrt(NoL^2 (1 - a^2) + a^2)).
// Callers clamp both cosines to >= MIN_N_DOT_V. A direction below the horizon
// (a cosine <= 0) is not visible: 0. Without this test, mixed signs make the two
// products cancel, and the quotient is rounding noise: for N.L = -N.V the exact sum
// is 0, but with the products fused (FMA, as NVIDIA compiles it) it is 2e-8, and
// 0.5/d = 2e7.
// Always fp32 (see Precision): its divisor reaches 4e-7 at grazing angles.
float V_SmithGGXCorrelated(float NoV, float NoL, float a) {
    if (!(NoV > 0.0 && NoL > 0.0)) return 0.0;
    float a2 = a * a;
    float GGXV = NoL * sqrt(NoV * NoV * (1.0 - a2) + a2);
    float GGXL = NoV * sqrt(NoL * NoL * (1.0 - a2) + a2);
    float d = GGXV + GGXL;
    if (d < V_MIN_DIVISOR) return 0.0;
    return 0.5 / d;
}

// Lambert 1760: the constant BRDF 1/pi of a perfectly diffuse white surface.
real Fd_Lambert() {
    return R(1.0) / BRDF_PI;
}

// Sample_07_02's "diffuseFromFresnel": saturate(N.L) * saturate(N.V) (arguments
// already saturated). Not from a paper; it dims the diffuse at grazing angles.
real Fd_SimpleFresnel(real NoL, real NoV) {
    return NoL * NoV;
}

// Burley 2012, "Physically-based shading at Disney", diffuse, with the energy
// renormalization of Lagarde & de Rousiers 2014, "Moving Frostbite to PBR"
// (listing 1). Without the 1/pi; includes the energy factor. roughness is the
// perceptual (linear) roughness. Written in the sample's operation order.
real Fd_DisneyFrostbite(real NoL, real NoV, real LoH, real roughness) {
    real energyBias = brdf_lerp(R(0.0), FROSTBITE_ENERGY_BIAS_MAX, roughness);
    real energyFactor = brdf_lerp(R(1.0), FROSTBITE_ENERGY_FACTOR_MIN, roughness);
    real Fd90 = energyBias + DISNEY_FD90_SCALE * LoH * LoH * roughness;
    real FL = R(1.0) + (Fd90 - R(1.0)) * pow5(R(1.0) - NoL);
    real FV = R(1.0) + (Fd90 - R(1.0)) * pow5(R(1.0) - NoV);
    return FL * FV * energyFactor;
}

// The samples' whole Cook-Torrance specular (CookTorranceSpecular), f0 scalar:
// max(F D G / (pi NoV NoH), 0) with Beckmann m fixed at 0.76 [quirk]. Note the
// divisor NoV NoH where Cook & Torrance have pi NoL NoV, and that the caller
// multiplies by the light without N.L: the effective BRDF is
// F D G / (pi NoV NoH NoL), which is still reciprocal.
real CookTorrance_Book(real3 L, real3 V, real3 N, real f0) {
    real3 H = brdf_safe_normalize(L + V);
    real NoH = brdf_saturate(dot(N, H));
    real VoH = brdf_saturate(dot(V, H));
    real NoL = brdf_saturate(dot(N, L));
    real NoV = brdf_saturate(dot(N, V));
    real D = D_Beckmann(NoH, BOOK_BECKMANN_M);
    real F = F_Schlick(f0, VoH);
    real G = G_CookTorranceBook(NoH, NoV, NoL, VoH);
    real m = BOOK_PI * NoV * NoH;
    // m = 0: the HLSL makes 0/0 (-> 0) or x/0 (inf, not finite); 0 here.
    if (m < BRDF_MIN_DIVISOR) return R(0.0);
    return brdf_max0(F * D * G / m);
}

// ---------------------------------------------------------------- models

// Sample_07_01: albedo * lightColor * saturate(N.L) / pi.
real3 shade_lambert(Surface s, real3 L, real3 lightColor) {
    real NoL = brdf_saturate(dot(s.N, L));
    return s.albedo * (lightColor * NoL / BOOK_PI);
}

// The body shared by Sample_07_02 and 07_03, given their diffuseFromFresnel.
// Inputs are used as given (N not renormalized, smoothness and metallic not
// clamped), exactly as the HLSL does; smoothness is passed as f0 [quirk], the
// specular is tinted by lerp(1, albedo, metallic) and the diffuse weighted by
// (1 - smoothness).
real3 shade_book(Surface s, real3 L, real3 lightColor, real diffuseFromFresnel) {
    real NoL = brdf_saturate(dot(s.N, L));
    real3 lambert = lightColor * NoL / BOOK_PI;
    real3 diffuse = s.albedo * diffuseFromFresnel * lambert;
    real3 spec = CookTorrance_Book(L, s.V, s.N, s.smoothness) * lightColor;
    spec *= brdf_lerp3(real3(1.0), s.albedo, s.metallic);
    return diffuse * (R(1.0) - s.smoothness) + spec;
}

// Sample_07_02.
real3 shade_simple(Surface s, real3 L, real3 lightColor) {
    real NoL = brdf_saturate(dot(s.N, L));
    real NoV = brdf_saturate(dot(s.N, s.V));
    return shade_book(s, L, lightColor, Fd_SimpleFresnel(NoL, NoV));
}

// Sample_07_03: Disney/Frostbite diffuseFromFresnel at roughness 0.5 [quirk].
real3 shade_disney(Surface s, real3 L, real3 lightColor) {
    real3 H = brdf_safe_normalize(L + s.V);
    real LoH = brdf_saturate(dot(L, H));
    real NoL = brdf_saturate(dot(s.N, L));
    real NoV = brdf_saturate(dot(s.N, s.V));
    real dff = Fd_DisneyFrostbite(NoL, NoV, LoH, BOOK_DISNEY_ROUGHNESS);
    return shade_book(s, L, lightColor, dff);
}

// ---------------------------------------------------------------- corrected models
// glTF 2.0 (standard) and frostbite, in their own file.
#include "brdf_corrected.glsl"

// ---------------------------------------------------------------- environment

// The split sum (Karis 2013) with the DFG table's two terms at (N.V, roughness):
// dfg.x = int (1 - Fc) G_vis, dfg.y = int Fc G_vis over the GGX lobe, Fc = (1 - V.H)^5,
// so the directional albedo of the single-scatter specular for f0 and f90 is
// E_ss = f0 dfg.x + f90 dfg.y. Evaluated in fp32 in both precisions (radiance-scaled
// values).
vec3 ibl_fss_ess(vec3 f0, float f90, vec2 dfg) {
    return f0 * dfg.x + vec3(f90 * dfg.y);
}

// Fdez-Aguera 2019, "A multiple-scattering microfacet model for real-time image based
// lighting", eq. 15-18: the energy the single-scatter lobe loses (E_ms = 1 - E_ss of a
// white conductor), re-emitted with the average Fresnel F_avg = f0 + (f90 - f0)/21 (the
// cosine-weighted hemispherical mean of Schlick's F) and its series of bounces.
// Added to ibl_fss_ess when multi-scatter compensation is on. The lost energy is
// clamped to [0, 1] (a sampled table can put x + y a hair above 1), and the series'
// divisor 1 - F_avg E_ms kept >= IBL_MS_MIN_DIVISOR: it reaches 0 only for E_ss = 0
// with F_avg = 1, which no table entry has (E_ss >= 0.4 everywhere).
const float IBL_MS_MIN_DIVISOR = 1e-4;
vec3 ibl_fms_ems(vec3 f0, float f90, vec2 dfg) {
    vec3 fssEss = ibl_fss_ess(f0, f90, dfg);
    float ems = clamp(1.0 - (dfg.x + dfg.y), 0.0, 1.0);
    vec3 favg = f0 + (vec3(f90) - f0) * (1.0 / 21.0);
    return fssEss * favg * ems / max(vec3(1.0) - favg * ems, vec3(IBL_MS_MIN_DIVISOR));
}

// The environment's light on the glTF BRDF, as the Khronos sample renderer combines it:
// the dielectric mixes the diffuse and the specular light by the (multi-scatter)
// Fresnel-weighted albedo k = E_ss(f0d, f90d) [+ E_ms term]; the metal is the specular
// light times k of f0 = base colour, f90 = 1; the two mix linearly by metallic (glTF
// spec, Appendix B). f0d, f90d: the dielectric's Fresnel (0.04 and 1 for IOR 1.5;
// KHR_materials_ior / _specular change them as fresnel_mix_specular does).
// diffuseLight = E(n)/pi (irradiance as radiance), specLight the prefiltered radiance
// along the reflection. Inputs clamped like BRDF_Standard's.
vec3 ibl_standard_layered(vec3 albedo, vec3 metalF0, float metallic, vec3 f0d, float f90d, vec3 diffuseLight, vec3 specLight, vec2 dfg, bool multiscatter);
vec3 ibl_standard_dielectric(vec3 albedo, float metallic, vec3 f0d, float f90d, vec3 diffuseLight, vec3 specLight, vec2 dfg, bool multiscatter) {
    return ibl_standard_layered(albedo, albedo, metallic, f0d, f90d, diffuseLight, specLight, dfg, multiscatter);
}

// ibl_standard_dielectric with the metal's f0 apart from its base colour (`metalF0`:
// KHR_materials_iridescence moves it toward the thin film's).
vec3 ibl_standard_layered(vec3 albedo, vec3 metalF0, float metallic, vec3 f0d, float f90d, vec3 diffuseLight, vec3 specLight, vec2 dfg, bool multiscatter) {
    vec3 base = clamp(albedo, vec3(0.0), vec3(1.0));
    vec3 mf0 = clamp(metalF0, vec3(0.0), vec3(1.0));
    float metal = clamp(metallic, 0.0, 1.0);
    vec3 kd = ibl_fss_ess(f0d, f90d, dfg) + (multiscatter ? ibl_fms_ems(f0d, f90d, dfg) : vec3(0.0));
    vec3 km = ibl_fss_ess(mf0, 1.0, dfg) + (multiscatter ? ibl_fms_ems(mf0, 1.0, dfg) : vec3(0.0));
    vec3 dielectric = diffuseLight * base * (vec3(1.0) - kd) + specLight * kd;
    vec3 metalLight = specLight * km;
    return dielectric + metal * (metalLight - dielectric);
}

// ibl_standard_dielectric for glTF's default dielectric (IOR 1.5: f0 0.04, f90 1).
vec3 ibl_standard(vec3 albedo, float metallic, vec3 diffuseLight, vec3 specLight, vec2 dfg, bool multiscatter) {
    return ibl_standard_dielectric(albedo, metallic, vec3(float(f0_from_ior(DIELECTRIC_IOR))), 1.0, diffuseLight, specLight, dfg, multiscatter);
}

// Multi-scatter energy compensation for punctual lights (Fdez-Aguera 2019; Filament's
// "energy compensation"): a single-scatter GGX lobe of f0 reflects E_ss, the rest is
// lost between microfacets; scaling the lobe by 1 + f0 (1/E - 1), E = E_ss of a white
// conductor at (N.V, roughness), puts that energy back (a white metal reflects 1).
// Returned as the extra radiance this adds to shade_standard's (for a unit light, times
// N.L): the specular part of each of the glTF mix's two BRDFs, times its f0 (1/E - 1).
// f0d, f90d: the dielectric's Fresnel (IOR 1.5: 0.04, 1). E below IBL_MIN_E_SS (never:
// the table's smallest is 0.4) is held there so the factor stays finite.
const float IBL_MIN_E_SS = 1e-2;
vec3 standard_ms_extra(Surface s, vec3 L, vec3 f0d, float f90d, float Ess) {
    real3 n = brdf_safe_normalize(s.N);
    real3 l = brdf_safe_normalize(real3(L));
    real3 v = brdf_safe_normalize(s.V);
    float NoL = float(brdf_saturate(dot(n, l)));
    if (!(NoL > 0.0)) return vec3(0.0);
    GgxGeometry g = ggx_geometry(n, l, v, s.albedo, s.metallic, s.smoothness);
    vec3 base = vec3(g.baseColor);
    float metal = float(g.metal);
    float VoH = float(g.VoH);
    float spec = specular_brdf(g.NoH, g.oneMinusNoHSquared, g.NoV, g.NoL, g.a);
    float fc = float(pow5(real(1.0 - VoH)));
    vec3 frD = f0d + (vec3(f90d) - f0d) * fc;
    vec3 frM = base + (vec3(1.0) - base) * fc;
    float inv = 1.0 / max(Ess, IBL_MIN_E_SS) - 1.0;
    vec3 extra = spec * ((1.0 - metal) * frD * (f0d * inv) + metal * frM * (base * inv));
    return extra * NoL;
}

// ---------------------------------------------------------------- interface

// Radiance contribution of one directional light (L toward the light).
real3 shade_light(uint model, Surface s, real3 L, real3 lightColor) {
    if (model == SHADING_LAMBERT) return shade_lambert(s, L, lightColor);
    if (model == SHADING_SIMPLE) return shade_simple(s, L, lightColor);
    if (model == SHADING_DISNEY) return shade_disney(s, L, lightColor);
    if (model == SHADING_FROSTBITE) return shade_frostbite(s, L, lightColor);
    return shade_standard(s, L, lightColor);
}

// The ambient term, added once after the light loop. lambert: none (07_01 adds
// none). simple, disney: ambient * albedo (the book). standard: ambient times the
// diffuse colour albedo (1 - metallic) only, with albedo and metallic clamped;
// no specular ambient (a uniform environment would add ambient * E_spec(mu),
// which needs a DFG table this renderer does not have), so metals get no
// ambient: an under-estimate, never an energy gain.
real3 shade_ambient(uint model, Surface s, real3 ambient) {
    if (model == SHADING_LAMBERT) return real3(0.0);
    if (model == SHADING_SIMPLE || model == SHADING_DISNEY) return ambient * s.albedo;
    real3 baseColor = real3(brdf_saturate(s.albedo.r), brdf_saturate(s.albedo.g), brdf_saturate(s.albedo.b));
    return ambient * (baseColor * (R(1.0) - brdf_saturate(s.metallic)));
}

// What the shaders call: one light's radiance and the ambient term, with the colours
// in fp32. In fp16 the BRDF is evaluated for a unit light and the colour multiplied
// in after (every model is linear in it), so intensities up to 1e6 cannot overflow.
vec3 light_radiance(uint model, Surface s, vec3 L, vec3 lightColor) {
#ifdef KAGAMI_FP16
    return vec3(shade_light(model, s, real3(L), real3(1.0))) * lightColor;
#else
    return shade_light(model, s, L, lightColor);
#endif
}

// One light's radiance under standard with KHR_materials_ior / _specular (colours fp32 as
// in light_radiance).
vec3 light_radiance_dielectric(Surface s, vec3 L, vec3 lightColor, float ior, vec3 specularColor, float specularWeight, float diffuseWeight) {
#ifdef KAGAMI_FP16
    return vec3(shade_standard_dielectric(s, real3(L), real3(1.0), real(ior), real3(specularColor), real(specularWeight), real(diffuseWeight))) * lightColor;
#else
    return shade_standard_dielectric(s, L, lightColor, ior, specularColor, specularWeight, diffuseWeight);
#endif
}

vec3 ambient_radiance(uint model, Surface s, vec3 ambient) {
#ifdef KAGAMI_FP16
    return vec3(shade_ambient(model, s, real3(1.0))) * ambient;
#else
    return shade_ambient(model, s, ambient);
#endif
}

#endif // KAGAMI_BRDF_GLSL
