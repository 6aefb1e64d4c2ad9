#version 450
// The compute shading pass for an RGBA16F colour target (the shader: include/shade.glsl).
#define SHADE_OUTPUT_FORMAT rgba16f
#include "shade.glsl"
