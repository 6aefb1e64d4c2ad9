#version 450
#ifdef KAGAMI_FP16
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
#endif
// Forward pass, fragment stage: the chapter's shading models over the scene's lights
// (Sample_07_01..07_03 as ports, and the corrected models), with glTF's alpha modes.
// Transmissive surfaces draw after the opaque frame's copy is made (render/transmission.rs).
#define KAGAMI_FORWARD_TRANSMISSION
#include "surface_shade.glsl"

layout(location = 0) out vec4 outColor;

void main() {
    ShadingInputs si = shading_inputs(fragment_interpolants());
    // alphaMode MASK: below the cutoff the fragment does not exist.
    if (ALPHA_MODE == ALPHA_MASK && si.alpha < materialPc.alphaCutoff) {
        discard;
    }
    vec3 radiance = surface_radiance(si, inWorldPos, uvec2(gl_FragCoord.xy));
    // alphaMode BLEND: premultiplied, for the pipeline's ONE, ONE_MINUS_SRC_ALPHA blend
    // (the EXR's alpha then holds coverage x alpha).
    float a = clamp(si.alpha, 0.0, 1.0);
    outColor = ALPHA_MODE == ALPHA_BLEND ? vec4(radiance * a, a) : vec4(radiance, COVERED_ALPHA);
}
