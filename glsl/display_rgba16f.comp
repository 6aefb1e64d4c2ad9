#version 450
// The display pass for an RGBA16F frame (the shader: include/display.glsl).
#define DISPLAY_FORMAT rgba16f
#include "display.glsl"
