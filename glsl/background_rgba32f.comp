#version 450
// The background pass for an RGBA32F target (the shader: include/background.glsl).
#define BACKGROUND_FORMAT rgba32f
#include "background.glsl"
