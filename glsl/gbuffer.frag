#version 450
// The G-buffer path's (--path gbuffer) G-buffer pass, fragment stage: everything mesh.frag computes before
// its light loop (surface.glsl), stored at fp32 for the compute shading pass
// (shade.glsl), which runs the loop. Same vertex stage, rasterization and depth test as
// the forward pass, so the same fragment lands in each pixel.
#include "surface.glsl"

layout(location = GBUFFER_NORMAL) out vec4 outNormal;
layout(location = GBUFFER_VIEW) out vec4 outView;
layout(location = GBUFFER_ALBEDO) out vec4 outAlbedo;
layout(location = GBUFFER_EMISSIVE) out vec4 outEmissive;

void main() {
    ShadingInputs si = shading_inputs(fragment_interpolants());
    // alphaMode MASK: below the cutoff the fragment does not exist. (BLEND is drawn
    // opaque on this path: a G-buffer holds one surface per pixel.)
    if (ALPHA_MODE == ALPHA_MASK && si.alpha < materialPc.alphaCutoff) {
        discard;
    }
    // With point or spot lights, or shadow maps, the shading pass needs the position: the eye distance.
    float w = (HAS_PUNCTUAL_LIGHTS || HAS_SHADOWS) ? max(length(lightCb.eyePosition.xyz - inWorldPos), GBUFFER_MIN_DISTANCE) : GBUFFER_COVERED;
    if (UNLIT) {
        // KHR_materials_unlit: a zero normal and black albedo make every light and the
        // ambient term 0 (the models' zero-normal guards), and the base colour goes in
        // as the emission, which the glTF models add as is.
        si.emissive = vec3(si.s.albedo);
        si.s.N = real3(0.0);
        si.s.albedo = real3(0.0);
        si.s.metallic = real(0.0);
        si.occlusion = 1.0;
    }
    outNormal = vec4(si.s.N, w);
    outView = vec4(si.s.V, si.s.metallic);
    outAlbedo = vec4(si.s.albedo, si.s.smoothness);
    outEmissive = vec4(si.emissive, si.occlusion);
}
