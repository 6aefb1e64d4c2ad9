#version 450
#ifdef KAGAMI_FP16
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
#endif
// Forward pass, fragment stage: the chapter's shading models over the scene's lights
// (Sample_07_01..07_03 as ports, and the corrected models), with glTF's alpha modes.
#include "surface.glsl"
#include "lighting.glsl"

layout(location = 0) out vec4 outColor;

void main() {
    ShadingInputs si = shading_inputs();
    // alphaMode MASK: below the cutoff the fragment does not exist.
    if (ALPHA_MODE == ALPHA_MASK && si.alpha < materialPc.alphaParams.x) {
        discard;
    }
    Dielectric dielectric = dielectric_default();
    if (HAS_DIELECTRIC_PARAMS) {
        dielectric.ior = materialUb.dielectric.x;
        dielectric.specularColor = materialUb.specular.rgb;
        dielectric.specularWeight = materialUb.specular.a;
    }
    vec3 radiance = UNLIT ? unlit_radiance(si.s) : shade_lit(si.s, inWorldPos, si.emissive, si.occlusion, dielectric, uvec2(gl_FragCoord.xy));
    if (HAS_SHEEN && !UNLIT) {
        radiance = apply_sheen(radiance, si.emissive, vec3(si.s.N), vec3(si.s.V), inWorldPos, si.sheenColor, si.sheenRoughness, uvec2(gl_FragCoord.xy));
    }
    if (HAS_CLEARCOAT && !UNLIT) {
        radiance = apply_clearcoat(radiance, si.clearcoatN, vec3(si.s.V), inWorldPos, si.clearcoat, si.clearcoatRoughness, uvec2(gl_FragCoord.xy));
    }
    // alphaMode BLEND: premultiplied, for the pipeline's ONE, ONE_MINUS_SRC_ALPHA blend
    // (the EXR's alpha then holds coverage x alpha).
    float a = clamp(si.alpha, 0.0, 1.0);
    outColor = ALPHA_MODE == ALPHA_BLEND ? vec4(radiance * a, a) : vec4(radiance, COVERED_ALPHA);
}
