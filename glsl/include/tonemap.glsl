#ifndef KAGAMI_TONEMAP_GLSL
#define KAGAMI_TONEMAP_GLSL
// HDR -> display conversion of the window's present pass. Mirrors src/output.rs
// (display_rgba8), which writes the PNG: the two must agree within 1/255.

// Colour modes (ColorMode in src/render/resources.rs).
#define COLOR_MODE_BOOK 0u
#define COLOR_MODE_LINEAR 1u

// Khronos PBR Neutral tone mapping (Khronos 3D Commerce working group, 2024): leaves
// colours below ~0.76 untouched apart from a small toe, compresses highlights.
vec3 pbr_neutral(vec3 c) {
    const float START_COMPRESSION = 0.8 - 0.04; // where highlight compression begins
    const float DESATURATION = 0.15;            // how fast compressed highlights go to white
    float x = min(c.r, min(c.g, c.b));
    // The toe removes a small offset from dark colours (at most 0.04).
    float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
    vec3 col = c - offset;
    float peak = max(col.r, max(col.g, col.b));
    if (peak < START_COMPRESSION) {
        return col;
    }
    const float d = 1.0 - START_COMPRESSION;
    float newPeak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    col *= newPeak / peak;
    float g = 1.0 - 1.0 / (DESATURATION * (peak - newPeak) + 1.0);
    return mix(col, vec3(newPeak), g);
}

// sRGB encoding (IEC 61966-2-1) of a linear value in [0,1].
float srgb_encode(float v) {
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}

// sRGB decoding, the inverse of srgb_encode (for swapchains that encode on write).
float srgb_decode(float v) {
    return v <= 0.04045 ? v / 12.92 : pow((v + 0.055) / 1.055, 2.4);
}

// NaN becomes 0 and everything is clamped to [0,1], like Direct3D's saturate and the
// PNG writer's quantization.
float saturate_nan0(float v) {
    return isnan(v) ? 0.0 : clamp(v, 0.0, 1.0);
}

// The display value (what the PNG stores, before quantization) of an HDR colour.
vec3 display_color(vec3 hdr, uint mode) {
    vec3 rgb = hdr;
    if (mode == COLOR_MODE_LINEAR) {
        vec3 t = pbr_neutral(hdr);
        rgb = vec3(srgb_encode(t.r), srgb_encode(t.g), srgb_encode(t.b));
    }
    return vec3(saturate_nan0(rgb.r), saturate_nan0(rgb.g), saturate_nan0(rgb.b));
}

#endif
