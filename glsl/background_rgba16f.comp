#version 450
// The background pass for an RGBA16F target (the shader: include/background.glsl).
#define BACKGROUND_FORMAT rgba16f
#include "background.glsl"
