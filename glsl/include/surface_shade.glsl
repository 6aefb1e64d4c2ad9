// A surface's radiance from its ShadingInputs: the light loop, then the KHR_materials
// layers over it (transmission in the forward pass only, which defines
// KAGAMI_FORWARD_TRANSMISSION: it reads the opaque frame's copy). What mesh.frag shades per fragment, and the visibility buffer's compute
// pass (visbuf.glsl) per pixel, from the same code.
#ifndef KAGAMI_SURFACE_SHADE_GLSL
#define KAGAMI_SURFACE_SHADE_GLSL

#include "surface.glsl"
#include "lighting.glsl"
#ifdef KAGAMI_FORWARD_TRANSMISSION
#include "transmission.glsl"
#endif
#include "diffuse_transmission.glsl"

vec3 surface_radiance(ShadingInputs si, vec3 worldPos, uvec2 pixel) {
    Dielectric dielectric = dielectric_default();
    if (HAS_DIELECTRIC_PARAMS) {
        dielectric.ior = MATERIAL_DIELECTRIC.x;
        dielectric.specularColor = MATERIAL_SPECULAR.rgb;
        dielectric.specularWeight = MATERIAL_SPECULAR.a;
    }
    if (HAS_ANISOTROPY) {
        dielectric.anisotropy = si.anisotropy;
        dielectric.anisotropyT = si.anisotropyT;
    }
    if (HAS_IRIDESCENCE) {
        // The film's Fresnel at N.V, once per pixel (the extension evaluates it there).
        dielectric.iridescence = si.iridescence;
        if (si.iridescence > 0.0) {
            float NoV = max(clamp(dot(vec3(si.s.N), vec3(si.s.V)), 0.0, 1.0), float(MIN_N_DOT_V));
            vec3 f0 = min(vec3(float(f0_from_ior(real(dielectric.ior)))) * dielectric.specularColor, vec3(1.0)) * dielectric.specularWeight;
            dielectric.irD = thin_film_fresnel(MATERIAL_IRIDESCENCE.y, si.iridescenceThickness, NoV, f0);
            dielectric.irM = thin_film_fresnel(MATERIAL_IRIDESCENCE.y, si.iridescenceThickness, NoV, clamp(vec3(si.s.albedo), vec3(0.0), vec3(1.0)));
        }
    }
    // What of the diffuse lobe is not reflected: KHR_materials_transmission's share
    // (forward only; the compute paths draw it opaque), then of the rest
    // KHR_materials_diffuse_transmission's.
    float transmitted = 0.0;
#ifdef KAGAMI_FORWARD_TRANSMISSION
    if (HAS_TRANSMISSION) {
        transmitted = si.transmission;
    }
#endif
    dielectric.diffuseWeight = 1.0 - transmitted;
    if (HAS_DIFFUSE_TRANSMISSION) {
        dielectric.diffuseWeight *= 1.0 - si.diffuseTransmission;
    }
    vec3 radiance = UNLIT ? unlit_radiance(si.s) : shade_lit(si.s, worldPos, si.emissive, si.occlusion, dielectric, pixel);
    if (HAS_DIFFUSE_TRANSMISSION && !UNLIT) {
        radiance = apply_diffuse_transmission(radiance, si.s, worldPos, si.diffuseTransmission, si.diffuseTransmissionColor, transmitted, si.occlusion, dielectric, pixel);
    }
#ifdef KAGAMI_FORWARD_TRANSMISSION
    // Under the coat and the sheen, which layer over the whole base.
    if (HAS_TRANSMISSION && !UNLIT) {
        radiance = apply_transmission(radiance, si.s, worldPos, si.transmission, si.thickness, dielectric, pixel);
    }
#endif
    if (HAS_SHEEN && !UNLIT) {
        radiance = apply_sheen(radiance, si.emissive, vec3(si.s.N), vec3(si.s.V), worldPos, si.sheenColor, si.sheenRoughness, pixel);
    }
    if (HAS_CLEARCOAT && !UNLIT) {
        radiance = apply_clearcoat(radiance, si.clearcoatN, vec3(si.s.V), worldPos, si.clearcoat, si.clearcoatRoughness, pixel);
    }
    return radiance;
}

#endif
