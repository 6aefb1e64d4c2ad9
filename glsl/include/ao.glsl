// Ambient and specular occlusion at shading time (render/ao.rs makes the GTAO image):
// the multi-bounce fit of the diffuse visibility, the specular occlusion, and their
// combination with glTF's occlusion texture. Both darken indirect light only (the
// environment, or the constant ambient): the glTF spec's rule for occlusion, which
// GTAO's visibility follows; punctual lights have their shadow maps.
#ifndef KAGAMI_AO_GLSL
#define KAGAMI_AO_GLSL

#include "bindings.glsl"
#include "specialization.glsl"

// GTAO's visibility at `pixel` (1: nothing within the radius occludes it).
float ao_visibility(uvec2 pixel) {
    return texelFetch(aoMap, ivec2(pixel), 0).r;
}

// Multi-bounce approximation (Jimenez et al. 2016, section 5, eq. 10): the cubic in the
// albedo fitted to ray-traced interreflections in a set of scenes; the light that
// bounces between occluders brightens the single-bounce visibility `x`, more so the
// brighter the surface. Per colour channel; never below `x` itself.
// The fit's coefficients, as the paper prints them: a = A1 albedo + A0, and so on.
const float GTAO_MB_A1 = 2.0404;
const float GTAO_MB_A0 = -0.3324;
const float GTAO_MB_B1 = -4.7951;
const float GTAO_MB_B0 = 0.6417;
const float GTAO_MB_C1 = 2.7552;
const float GTAO_MB_C0 = 0.6903;
vec3 gtao_multibounce(float x, vec3 albedo) {
    vec3 a = GTAO_MB_A1 * albedo + GTAO_MB_A0;
    vec3 b = GTAO_MB_B1 * albedo + GTAO_MB_B0;
    vec3 c = GTAO_MB_C1 * albedo + GTAO_MB_C0;
    return max(vec3(x), ((x * a + b) * x + c) * x);
}

// Specular occlusion from the ambient visibility (Lagarde and de Rousiers 2014, "Moving
// Frostbite to PBR", section 4.10.2, eq. 23): a fit that tends to `ao` for rough
// surfaces and to 1 at grazing view for smooth ones. `alpha`: GGX roughness
// (perceptual squared), as the course notes' "roughness".
// The fit's exponent exp2(SO_ALPHA_SCALE alpha + SO_ALPHA_BIAS), as printed.
const float SO_ALPHA_SCALE = -16.0;
const float SO_ALPHA_BIAS = -1.0;
float specular_occlusion(float NoV, float ao, float alpha) {
    return clamp(pow(NoV + ao, exp2(SO_ALPHA_SCALE * alpha + SO_ALPHA_BIAS)) - 1.0 + ao, 0.0, 1.0);
}

// The occlusion of a surface's diffuse (`diffuse`, per channel) and specular
// (`specular`) indirect light: glTF's occlusion texture (`texture`, strength applied)
// and GTAO at `pixel`, combined by min (both estimate the same visibility; min never
// darkens twice). `albedo`: the diffuse albedo the multi-bounce fit takes.
void indirect_occlusion(uvec2 pixel, float texture, vec3 albedo, float NoV, float alpha, out vec3 diffuse, out float specular) {
    float ao = ao_visibility(pixel);
    diffuse = min(vec3(texture), gtao_multibounce(ao, clamp(albedo, vec3(0.0), vec3(1.0))));
    specular = min(texture, specular_occlusion(NoV, ao, alpha));
}

#endif
