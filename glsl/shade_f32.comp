#version 450
// The compute shading pass for an RGBA32F colour target (the shader: include/shade.glsl).
#define SHADE_OUTPUT_FORMAT rgba32f
#include "shade.glsl"
