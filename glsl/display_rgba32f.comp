#version 450
// The display pass for an RGBA32F frame (the shader: include/display.glsl).
#define DISPLAY_FORMAT rgba32f
#include "display.glsl"
