// KHR_materials_transmission, _volume and _dispersion in the forward pass (mesh.frag,
// KAGAMI_FORWARD_TRANSMISSION): glTF's dielectric base is mix(diffuse, btdf,
// transmission), so shade_lit weighs the diffuse lobe by 1 - transmission (Dielectric's
// diffuseWeight) and apply_transmission adds the transmitted share:
//   (1 - metallic) t [ (1 - E_spec) baseColor T(behind) + sum over lights of the BTDF ]
// where E_spec is the dielectric's specular albedo from the DFG table (what the specular
// lobe reflects, as ibl_standard_dielectric weighs the diffuse light), T the Beer-Lambert
// transmittance of the volume, and `behind` the opaque frame's copy (render/
// transmission.rs) at the refracted ray's exit, read at the mip of the transmission's
// roughness; where the copy holds nothing there (uncovered, or off screen), the
// prefiltered environment along the refracted direction. Thin-walled surfaces (no volume)
// do not displace the lookup. The scheme is the Khronos sample renderer's; it differs in
// the environment fallback and in the BTDF's cosine (kept here: the lobe then integrates
// to its albedo as a BRDF's does).
#ifndef KAGAMI_TRANSMISSION_GLSL
#define KAGAMI_TRANSMISSION_GLSL

#include "lighting.glsl"

// An attenuation colour channel of 0 absorbs everything; pow() needs it above 0.
const float MIN_ATTENUATION_COLOR = 1e-6;

// The transmission lobe's roughness: the surface's, scaled by how far the IOR bends the
// light (a medium of IOR 1 does not blur what lies behind it; from 1.5 on, fully):
// roughness x clamp(2 ior - 2, 0, 1), the Khronos renderer's rule.
float transmission_roughness(float roughness, float ior) {
    return roughness * clamp(ior * 2.0 - 2.0, 0.0, 1.0);
}

// Beer-Lambert through `distance` of a medium whose light falls to `color` over
// `attenuationDistance` (0: the medium does not absorb).
vec3 volume_transmittance(float distance, vec3 color, float attenuationDistance) {
    if (!(attenuationDistance > 0.0)) {
        return vec3(1.0);
    }
    return pow(max(color, vec3(MIN_ATTENUATION_COLOR)), vec3(max(distance, 0.0) / attenuationDistance));
}

// The model's scale along the refracted ray: thickness is in model units.
float model_scale() {
    mat3 m = mat3(modelCb.modelToWorld);
    return (length(m[0]) + length(m[1]) + length(m[2])) / 3.0;
}

// Radiance arriving from behind the surface along the refracted direction `dir`, whose
// exit from the volume is `exitPos`, at transmission roughness `rough`: the opaque
// frame's copy where it holds the exit point (premultiplied: its alpha is coverage), the
// environment (or the constant ambient) for the rest.
vec3 behind_radiance(vec3 exitPos, vec3 dir, float rough) {
    vec3 far = HAS_ENV ? prefiltered_radiance(dir, rough) : lightCb.ambient.rgb;
    vec4 clip = modelCb.viewToClip * (modelCb.worldToView * vec4(exitPos, 1.0));
    if (!(clip.w > 0.0)) {
        return far;
    }
    // Vulkan's NDC has y down, as the image's rows: uv = ndc / 2 + 1/2.
    vec2 uv = clip.xy / clip.w * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) {
        return far;
    }
    vec2 size = vec2(textureSize(screenColor, 0));
    float lod = log2(max(size.x, size.y)) * rough;
    vec4 c = textureLod(screenColor, uv, lod);
    return c.rgb + (1.0 - clamp(c.a, 0.0, 1.0)) * far;
}

// One light's transmitted radiance (L toward it, `color` its illuminance): the GGX lobe
// of the transmission roughness about the view ray continued through the surface, for
// a light behind it (L mirrored to the front by the surface plane), times 1 - F.
vec3 transmission_light(vec3 n, vec3 v, vec3 L, vec3 color, float alpha, vec3 f0, float f90, vec3 base) {
    vec3 lm = L - 2.0 * n * dot(L, n);
    float NoL = dot(n, lm);
    if (!(NoL > 0.0)) {
        return vec3(0.0);
    }
    vec3 h = normalize(lm + v);
    float NoH = clamp(dot(n, h), 0.0, 1.0);
    float NoV = max(clamp(dot(n, v), 0.0, 1.0), float(MIN_N_DOT_V));
    float VoH = clamp(dot(v, h), 0.0, 1.0);
    vec3 F = f0 + (vec3(f90) - f0) * float(pow5(real(1.0 - VoH)));
    return (vec3(1.0) - F) * base * (ggx_d(NoH, alpha) * V_SmithGGXCorrelated(NoV, NoL, alpha) * NoL) * color;
}

// The transmitted share over the lit base `base` (see the top of the file): `t` the
// transmission, `thickness` the volume's (model units; 0: thin-walled).
vec3 apply_transmission(vec3 base, Surface s, vec3 worldPos, float t, float thickness, Dielectric dielectric, uvec2 pixel) {
    float metal = clamp(float(s.metallic), 0.0, 1.0);
    if (!(t > 0.0) || metal >= 1.0) {
        return base;
    }
    vec3 n = vec3(brdf_safe_normalize(s.N));
    vec3 v = vec3(brdf_safe_normalize(s.V));
    vec3 albedo = clamp(vec3(s.albedo), vec3(0.0), vec3(1.0));
    float rough = max(1.0 - clamp(float(s.smoothness), 0.0, 1.0), float(MIN_PERCEPTUAL_ROUGHNESS));
    float NoV = max(clamp(dot(n, v), 0.0, 1.0), float(MIN_N_DOT_V));
    float ior = dielectric.ior;
    vec3 f0 = min(vec3(float(f0_from_ior(real(ior)))) * dielectric.specularColor, vec3(1.0)) * dielectric.specularWeight;
    float f90 = dielectric.specularWeight;
    vec2 dfg = dfg_lookup(NoV, rough);
    vec3 kd = ibl_fss_ess(f0, f90, dfg) + (MULTISCATTER ? ibl_fms_ems(f0, f90, dfg) : vec3(0.0));
    float tRough = transmission_roughness(rough, ior);
    bool thin = !(thickness > 0.0);
    float dispersion = thin ? 0.0 : MATERIAL_TRANSMISSION.w;
    vec3 attenuationColor = MATERIAL_VOLUME.rgb;
    float attenuationDistance = MATERIAL_TRANSMISSION.z;
    float scale = model_scale();
    // What lies behind, per channel when the IOR disperses (one lookup otherwise).
    vec3 behind;
    vec3 transmittance;
    if (thin) {
        behind = behind_radiance(worldPos, -v, tRough);
        transmittance = vec3(1.0);
    } else if (dispersion > 0.0) {
        float spread = (ior - 1.0) * DISPERSION_HALF_SPREAD * dispersion;
        vec3 iors = vec3(ior - spread, ior, ior + spread);
        for (int c = 0; c < 3; ++c) {
            vec3 dir = normalize(refract(-v, n, 1.0 / max(iors[c], 1.0)));
            vec3 ray = dir * thickness * scale;
            behind[c] = behind_radiance(worldPos + ray, dir, tRough)[c];
            transmittance[c] = volume_transmittance(length(ray), attenuationColor, attenuationDistance)[c];
        }
    } else {
        vec3 dir = normalize(refract(-v, n, 1.0 / max(ior, 1.0)));
        vec3 ray = dir * thickness * scale;
        behind = behind_radiance(worldPos + ray, dir, tRough);
        transmittance = volume_transmittance(length(ray), attenuationColor, attenuationDistance);
    }
    vec3 through = (vec3(1.0) - kd) * albedo * behind;
    // The lights behind the surface, through the same lobe (a volume's light as
    // attenuated as its view ray: the Khronos renderer's approximation).
    float alphaT = max(tRough, float(MIN_PERCEPTUAL_ROUGHNESS));
    alphaT *= alphaT;
    vec3 lights = vec3(0.0);
    ADD_OVER_LIGHTS(lights, worldPos, -n, pixel, transmission_light(n, v, L, color, alphaT, f0, f90, albedo))
    vec3 lig = base + (1.0 - metal) * t * transmittance * (through + lights);
    bvec3 bad = isnan(lig);
    lig = vec3(bad.x ? 0.0 : lig.x, bad.y ? 0.0 : lig.y, bad.z ? 0.0 : lig.z);
    return min(lig, vec3(OUTPUT_MAX));
}

#endif
