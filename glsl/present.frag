#version 450
// Present pass, fragment stage: the HDR frame converted for display exactly as the
// PNG writer converts it (book: clamped; linear: PBR Neutral, sRGB-encoded), one
// texel per pixel.
#include "tonemap.glsl"

layout(set = 0, binding = 0) uniform texture2D hdrFrame;
layout(set = 0, binding = 1) uniform sampler hdrSampler;

layout(push_constant) uniform PresentPc {
    uint colorMode;
    // 1 when the swapchain encodes sRGB on write: the display value is decoded so that
    // the hardware's encode gives it back.
    uint srgbTarget;
} presentPc;

layout(location = 0) out vec4 outColor;

void main() {
    vec3 hdr = texelFetch(sampler2D(hdrFrame, hdrSampler), ivec2(gl_FragCoord.xy), 0).rgb;
    vec3 rgb = display_color(hdr, presentPc.colorMode);
    if (presentPc.srgbTarget != 0u) {
        rgb = vec3(srgb_decode(rgb.r), srgb_decode(rgb.g), srgb_decode(rgb.b));
    }
    outColor = vec4(rgb, 1.0);
}
