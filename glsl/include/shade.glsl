// The compute path's shading pass: one invocation per pixel reads the G-buffer that
// gbuffer.frag wrote, runs lighting.glsl's light loop (the forward pass's own code) and
// writes the colour target as a storage image. Included by shade_rgba16f.comp and
// shade_rgba32f.comp, which define SHADE_OUTPUT_FORMAT: a storage image's format qualifier
// must equal its view's format, and the target is RGBA16F or RGBA32F (--target).
#ifndef KAGAMI_SHADE_GLSL
#define KAGAMI_SHADE_GLSL

#include "bindings.glsl"
#include "brdf.glsl"
#include "specialization.glsl"
#include "lighting.glsl"

// 8×8 pixels a workgroup: 64 invocations fill two 32-wide NVIDIA warps or one 64-wide
// AMD wave exactly, and a square tile keeps the invocations of a warp on neighbouring
// pixels, which mostly share a material (uniform branches in shade_light) and the
// G-buffer's cache lines. 16×16 (256) would also fill them, but leaves more idle
// invocations in the partial tiles at the frame's right and bottom edges.
layout(local_size_x = SHADE_GROUP_SIZE, local_size_y = SHADE_GROUP_SIZE, local_size_z = 1) in;

layout(set = SET_GBUFFER, binding = GBUFFER_NORMAL, rgba32f) uniform readonly image2D gNormal;
layout(set = SET_GBUFFER, binding = GBUFFER_VIEW, rgba32f) uniform readonly image2D gView;
layout(set = SET_GBUFFER, binding = GBUFFER_ALBEDO, rgba32f) uniform readonly image2D gAlbedo;
layout(set = SET_GBUFFER, binding = GBUFFER_EMISSIVE, rgba32f) uniform readonly image2D gEmissive;
layout(set = SET_GBUFFER, binding = BINDING_SHADE_OUTPUT, SHADE_OUTPUT_FORMAT) uniform writeonly image2D outColor;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    // The edge tiles reach past the frame when its size is not a multiple of the tile.
    if (any(greaterThanEqual(pixel, imageSize(outColor)))) {
        return;
    }
    vec4 normal = imageLoad(gNormal, pixel);
    // Covered pixels have w > 0 (GBUFFER_COVERED or the eye distance); the clear is 0.
    if (!(normal.w > 0.0)) {
        imageStore(outColor, pixel, vec4(CLEAR_RED, CLEAR_GREEN, CLEAR_BLUE, CLEAR_ALPHA));
        return;
    }
    vec4 view = imageLoad(gView, pixel);
    vec4 albedo = imageLoad(gAlbedo, pixel);
    vec4 emissive = imageLoad(gEmissive, pixel);
    Surface s;
    s.N = real3(normal.xyz);
    s.V = real3(view.xyz);
    s.albedo = real3(albedo.rgb);
    s.metallic = real(view.w);
    s.smoothness = real(albedo.a);
    // The shaded point, from the eye distance (only read with point or spot lights).
    vec3 worldPos = lightCb.eyePosition.xyz - view.xyz * normal.w;
    imageStore(outColor, pixel, vec4(shade_lit(s, worldPos, emissive.rgb, emissive.a, dielectric_default(), uvec2(pixel)), COVERED_ALPHA));
}

#endif
