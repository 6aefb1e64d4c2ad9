#version 450
#ifdef KAGAMI_FP16
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
#endif
// Forward pass, fragment stage: the chapter's shading models over the scene's
// directional lights (Sample_07_01..07_03 as ports, and the corrected model).
#include "surface.glsl"
#include "lighting.glsl"

layout(location = 0) out vec4 outColor;

void main() {
    ShadingInputs si = shading_inputs();
    outColor = vec4(shade_lit(si.s, inWorldPos, si.emissive, si.occlusion), COVERED_ALPHA);
}
