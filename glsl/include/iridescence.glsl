// KHR_materials_iridescence: the reflectance of a thin dielectric film (index `filmIor`,
// `thickness` nanometres) over a base of normal reflectance `baseF0`, seen at cosine
// `cosTheta` from a medium of index 1: Belcour and Barla 2017 ("A practical extension
// to microfacet theory for the modeling of varying iridescence"), the Airy sum of the
// film's two interfaces with its first two interference terms integrated against the
// CIE colour matching functions (their Gaussian fit) and brought to linear Rec.709.
#ifndef KAGAMI_IRIDESCENCE_GLSL
#define KAGAMI_IRIDESCENCE_GLSL

#include "brdf.glsl"

// Below this thickness (nm) the film fades into the outer medium (its IOR toward 1), so
// that thickness 0 is the base's own Fresnel (the extension's rule).
const float IRIDESCENCE_FADE_NM = 30.0;
// The film's interference terms summed beyond the first (Belcour and Barla use 2).
const int IRIDESCENCE_ORDERS = 2;
// Reflectances held below 1 where an IOR is derived from them (1 is an infinite IOR).
const float IRIDESCENCE_MAX_F0 = 0.9999;
// The Airy sum's compound reflectance R12 R23, held below 1 (at 0 the film has vanished:
// no interference term, and the sum is the base's own Fresnel exactly).
const float IRIDESCENCE_MIN_R = 0.0;

// Normal reflectance of the interface from index `incident` into index `transmitted`.
vec3 iridescence_f0(vec3 transmitted, float incident) {
    vec3 r = (transmitted - vec3(incident)) / (transmitted + vec3(incident));
    return r * r;
}

// The interference term of optical path difference `opd` (nm) and phase `shift`,
// integrated over the visible spectrum: the paper's Gaussian fit of the colour matching
// functions' Fourier transform (XYZ), then XYZ to linear Rec.709.
vec3 iridescence_sensitivity(float opd, vec3 shift) {
    float phase = 2.0 * float(BRDF_PI) * opd * 1.0e-9;
    const vec3 amplitude = vec3(5.4856e-13, 4.4201e-13, 5.2481e-13);
    const vec3 centre = vec3(1.6810e+06, 1.7953e+06, 2.2084e+06);
    const vec3 variance = vec3(4.3278e+09, 9.3046e+09, 6.6121e+09);
    vec3 xyz = amplitude * sqrt(2.0 * float(BRDF_PI) * variance) * cos(centre * phase + shift) * exp(-phase * phase * variance);
    // X has a second lobe.
    xyz.x += 9.7470e-14 * sqrt(2.0 * float(BRDF_PI) * 4.5282e+09) * cos(2.2399e+06 * phase + shift.x) * exp(-4.5282e+09 * phase * phase);
    xyz /= 1.0685e-7;
    const mat3 XYZ_TO_REC709 = mat3(3.2404542, -0.9692660, 0.0556434, -1.5371385, 1.8760108, -0.2040259, -0.4985314, 0.0415560, 1.0572252);
    return XYZ_TO_REC709 * xyz;
}

vec3 thin_film_fresnel(float filmIor, float thickness, float cosTheta, vec3 baseF0) {
    float eta = mix(1.0, filmIor, smoothstep(0.0, IRIDESCENCE_FADE_NM, thickness));
    float c1 = clamp(cosTheta, 0.0, 1.0);
    // Snell into the film; total internal reflection reflects everything.
    float sin2 = (1.0 / (eta * eta)) * (1.0 - c1 * c1);
    float cos2sq = 1.0 - sin2;
    if (cos2sq <= 0.0) {
        return vec3(1.0);
    }
    float c2 = sqrt(cos2sq);
    // Outer interface (Schlick, as the base's Fresnel is) and its phase change.
    float r0 = iridescence_f0(vec3(eta), 1.0).x;
    float R12 = r0 + (1.0 - r0) * float(pow5(real(1.0 - c1)));
    float T121 = 1.0 - R12;
    float phi12 = eta < 1.0 ? float(BRDF_PI) : 0.0;
    float phi21 = float(BRDF_PI) - phi12;
    // Inner interface: the base's IOR from its normal reflectance.
    vec3 sq = sqrt(clamp(baseF0, vec3(0.0), vec3(IRIDESCENCE_MAX_F0)));
    vec3 baseIor = (vec3(1.0) + sq) / (vec3(1.0) - sq);
    vec3 r1 = iridescence_f0(baseIor, eta);
    vec3 R23 = r1 + (vec3(1.0) - r1) * float(pow5(real(1.0 - c2)));
    vec3 phi23 = vec3(baseIor.x < eta ? float(BRDF_PI) : 0.0, baseIor.y < eta ? float(BRDF_PI) : 0.0, baseIor.z < eta ? float(BRDF_PI) : 0.0);
    float opd = 2.0 * eta * thickness * c2;
    vec3 phi = vec3(phi21) + phi23;
    vec3 R123 = clamp(R12 * R23, vec3(IRIDESCENCE_MIN_R), vec3(IRIDESCENCE_MAX_F0));
    vec3 r123 = sqrt(R123);
    vec3 Rs = T121 * T121 * R23 / (vec3(1.0) - R123);
    vec3 I = R12 + Rs;
    vec3 Cm = Rs - T121;
    for (int m = 1; m <= IRIDESCENCE_ORDERS; ++m) {
        Cm *= r123;
        I += Cm * 2.0 * iridescence_sensitivity(float(m) * opd, float(m) * phi);
    }
    // The Gaussian fit can leave the gamut: no negative reflectance.
    return max(I, vec3(0.0));
}

// The normal reflectance whose Schlick Fresnel at `cosTheta` (f90 `f90`) is `F`: what the
// split sum reads for a thin-film Fresnel evaluated at N.V (so that a film of thickness
// 0 gives back the base's own f0).
vec3 schlick_f0_of(vec3 F, float cosTheta, float f90) {
    float fc = float(pow5(real(1.0 - clamp(cosTheta, 0.0, 1.0))));
    return clamp((F - vec3(f90 * fc)) / max(1.0 - fc, 1e-4), vec3(0.0), vec3(1.0));
}

#endif
