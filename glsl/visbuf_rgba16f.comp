#version 450
#ifdef KAGAMI_FP16
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
#endif
// The visibility buffer's shading pass for an RGBA16F colour target (include/visbuf_shade.glsl).
#define SHADE_OUTPUT_FORMAT rgba16f
#include "visbuf_shade.glsl"
