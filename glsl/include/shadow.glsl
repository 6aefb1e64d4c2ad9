// Shadow maps (render/shadow/mod.rs draws them): the fraction of a light that reaches a
// shaded point, from the layer the light's Light.shadow names. Hard shadows, as glTF's
// punctual lights cast: a 3x3-texel tent (four bilinear depth comparisons a texel apart)
// hides the texels without widening the penumbra beyond them.
#ifndef KAGAMI_SHADOW_GLSL
#define KAGAMI_SHADOW_GLSL

#include "bindings.glsl"

// How far the shaded point moves along its normal before the lookup, in texels of the
// layer at that point, times the sine of the angle between normal and light: a surface
// the light grazes samples the map past its own texels' depth slope (normal-offset
// shadows), one lit face-on needs no offset. The rasterizer's slope-scaled depth bias
// (render/shadow/mod.rs SHADOW_DEPTH_BIAS) does the rest. Both measured by tests/shadows.rs's
// acne and contact cases.
const float SHADOW_NORMAL_OFFSET_TEXELS = 1.5;
// The least offset, at every angle: face-on the sine term is 0, and the depth bias alone
// (4 steps of the depth's last bit) is thinner than the rounding of the shaded point
// itself (the G-buffer path rebuilds it from the eye distance, the rasterizer
// interpolates it, each device rounds its own way: 4 ULP of the eye distance shadowed a
// face-on quad everywhere). A tenth of a texel (the light leaking that far under a
// contact is below what a tap resolves), and at least SHADOW_MIN_OFFSET_ULPS of the
// point's largest coordinate, for points far from the origin in a fine cascade.
const float SHADOW_MIN_OFFSET_TEXELS = 0.1;
const float SHADOW_MIN_OFFSET_ULPS = 64.0;
// fp32's ULP at 1, 2^-23.
const float SHADOW_FP32_ULP = 1.1920929e-7;

// The tent's four bilinear taps, in texels from the point.
const float SHADOW_TAP_OFFSET = 0.5;

// The tent's four bilinear depth comparisons (as the compare sampler makes them:
// LESS_OR_EQUAL, a white border that is lit) of layer `layer` in shadowDepths around
// `uv` (0..1 across the layer) against `ref`, averaged. Taps a texel apart share their
// fraction f, so together they weigh the 3x3 texels from the lower tap's first by
// (1 - f, 1, f) along each axis: nine reads instead of sixteen.
float shadow_buffer_tent(uint layer, vec2 uv, float ref) {
    int size = int(max(shadows.mapSize, 1u));
    vec2 c = uv * float(size) - 0.5 - SHADOW_TAP_OFFSET;
    ivec2 i = ivec2(floor(c));
    vec2 f = c - vec2(i);
    vec3 wx = vec3(1.0 - f.x, 1.0, f.x);
    vec3 wy = vec3(1.0 - f.y, 1.0, f.y);
    float lit = 0.0;
    for (int y = 0; y < 3; ++y) {
        for (int x = 0; x < 3; ++x) {
            ivec2 t = i + ivec2(x, y);
            bool inside = all(greaterThanEqual(t, ivec2(0))) && all(lessThan(t, ivec2(size)));
            float d = inside ? uintBitsToFloat(shadowDepths.d[(int(layer) * size + t.y) * size + t.x]) : 1.0;
            lit += ref <= d ? wx[x] * wy[y] : 0.0;
        }
    }
    return lit * 0.25;
}

// The fraction of layer `layer`'s light that reaches world point `p`: 1 outside the
// layer (its border is lit) and behind its projection.
float shadow_layer_visibility(uint layer, vec3 p) {
    vec4 clip = shadows.layers[layer].worldToClip * vec4(p, 1.0);
    if (!(clip.w > 0.0)) {
        return 1.0;
    }
    vec3 ndc = clip.xyz / clip.w;
    if (!(ndc.z <= 1.0)) {
        return 1.0;
    }
    vec2 uv = ndc.xy * 0.5 + 0.5;
    float texel = 1.0 / float(max(shadows.mapSize, 1u));
    if (shadows.depthsInBuffer != 0u) {
        return shadow_buffer_tent(layer, uv, ndc.z);
    }
    float lit = 0.0;
    for (int k = 0; k < 4; ++k) {
        vec2 o = vec2((k & 1) == 0 ? -SHADOW_TAP_OFFSET : SHADOW_TAP_OFFSET, (k & 2) == 0 ? -SHADOW_TAP_OFFSET : SHADOW_TAP_OFFSET);
        lit += texture(shadowMap, vec4(uv + o * texel, float(layer), ndc.z));
    }
    return lit * 0.25;
}

// `p` moved along the unit normal `n` by SHADOW_NORMAL_OFFSET_TEXELS texels of world
// size `texel`, scaled by the sine of the angle between `n` and the light's direction `L`,
// and by no less than the least offset above.
vec3 shadow_offset(vec3 p, vec3 n, vec3 L, float texel) {
    float c = clamp(dot(n, L), 0.0, 1.0);
    vec3 a = abs(p);
    float least = max(texel * SHADOW_MIN_OFFSET_TEXELS, SHADOW_MIN_OFFSET_ULPS * SHADOW_FP32_ULP * max(a.x, max(a.y, a.z)));
    return p + n * max(texel * SHADOW_NORMAL_OFFSET_TEXELS * sqrt(1.0 - c * c), least);
}

// The shadow of `light` (Light.shadow not SHADOW_NONE) at world point `p` with unit
// normal `n`, `L` toward the light: a directional light's cascade from the point's view
// depth (1 past the last), a spot light's one layer, a point light's cube face from the
// direction's largest axis.
float light_shadow(Light light, vec3 p, vec3 n, vec3 L) {
    uint layer = light.shadow;
    float texelSize;
    if (light.kind == LIGHT_DIRECTIONAL) {
        // The first cascade whose slice ends at or beyond the point's view depth; the
        // lookup itself is done once, after the search (a lookup inside the loop would be
        // inlined once per cascade, and SIMD lanes in different cascades run them all).
        float depth = dot(shadows.viewAxis.xyz, p) + shadows.viewAxis.w;
        uint c = 0u;
        while (c < shadows.cascades && !(depth <= shadows.layers[layer + c].params.y)) {
            ++c;
        }
        if (c == shadows.cascades) {
            return 1.0;
        }
        layer += c;
        texelSize = shadows.layers[layer].params.x;
    } else {
        vec3 d = p - light.position;
        float along;
        if (light.kind == LIGHT_POINT) {
            vec3 a = abs(d);
            if (a.x >= a.y && a.x >= a.z) {
                layer += d.x >= 0.0 ? 0u : 1u;
                along = a.x;
            } else if (a.y >= a.z) {
                layer += d.y >= 0.0 ? 2u : 3u;
                along = a.y;
            } else {
                layer += d.z >= 0.0 ? 4u : 5u;
                along = a.z;
            }
        } else {
            along = max(dot(d, light.direction.xyz), 0.0);
        }
        texelSize = shadows.layers[layer].params.x * along;
    }
    return shadow_layer_visibility(layer, shadow_offset(p, n, L, texelSize));
}

#endif
