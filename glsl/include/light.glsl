// A light as every shader reads it (src/render/gpu.rs GpuLight): moved out of
// bindings.glsl so that shaders with descriptor sets of their own (the path tracer)
// share it without bindings.glsl's blocks.
#ifndef KAGAMI_LIGHT_GLSL
#define KAGAMI_LIGHT_GLSL

// Light.kind: KHR_lights_punctual's three kinds (src/render/gpu.rs LIGHT_*).
#define LIGHT_DIRECTIONAL 0u
#define LIGHT_POINT 1u
#define LIGHT_SPOT 2u
// Light.shadow of a light that casts no shadow (src/render/gpu.rs SHADOW_NONE).
#define SHADOW_NONE 0xffffffffu

struct Light {
    vec4 direction;    // xyz: from the light into the scene (the book's convention; spot: its axis); w unused
    vec4 color;        // rgb: colour times intensity (directional: lux; point, spot: candela); a unused
    vec3 position;     // world position (point, spot)
    uint kind;         // LIGHT_*
    float range;       // where the range falloff reaches 0; 0: none
    float spotScale;   // spot: 1 / (cos inner - cos outer)
    float spotOffset;  // spot: -cos outer * spotScale
    uint shadow;       // the first shadow map layer (its cascades, its cube's faces); SHADOW_NONE: unshadowed
};

#endif
