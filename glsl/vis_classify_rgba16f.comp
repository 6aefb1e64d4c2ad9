#version 450
// The visibility buffer's classification pass for an RGBA16F colour target (include/vis_classify.glsl).
#define SHADE_OUTPUT_FORMAT rgba16f
#include "vis_classify.glsl"
