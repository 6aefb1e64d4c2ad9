#version 450
// The visibility buffer's classification pass for an RGBA32F colour target (include/vis_classify.glsl).
#define SHADE_OUTPUT_FORMAT rgba32f
#include "vis_classify.glsl"
