// Descriptor bindings, uniform blocks and vertex inputs shared by every kagami shader.
// The Rust side defines the same numbers and structs once in src/render/gpu.rs; a test
// reflects the SPIR-V and checks that both agree (set, binding, type, size, offsets).
#ifndef KAGAMI_BINDINGS_GLSL
#define KAGAMI_BINDINGS_GLSL

// HLSL b0/b1 -> set 0; t0..t2 and s0 -> set 1 (see DESIGN.md, Bindings).
#define SET_FRAME 0
#define BINDING_MODEL_CB 0
#define BINDING_LIGHT_CB 1
// The point and spot lights (PunctualLights, a storage buffer beside LightCb).
#define BINDING_PUNCTUAL_LIGHTS 2
// Per-cluster light lists (Clusters), written by cluster_bin.comp, read by shading.
#define BINDING_CLUSTERS 3
// The shadow maps (render/shadow.rs): each layer's matrix (Shadows) and the layers
// themselves (a sampler2DArrayShadow).
#define BINDING_SHADOWS 4
#define BINDING_SHADOW_MAP 5
// The frame's ambient occlusion (render/ao.rs): GTAO's cosine-weighted visibility per
// pixel (R32F, 1: unoccluded), read with texelFetch at the shaded pixel.
#define BINDING_AO 6
#define SET_MATERIAL 1
#define BINDING_ALBEDO 0
#define BINDING_NORMAL 1
#define BINDING_METALLIC_SMOOTH 2
#define BINDING_SAMPLER 3
// What glTF adds and the corrected model shades: t3 occlusion (R), t4 emissive.
#define BINDING_OCCLUSION 4
#define BINDING_EMISSIVE 5
// One sampler per texture, as glTF gives each texture its own: s0 (BINDING_SAMPLER) is
// the albedo's (the book's one sampler), these the other four maps'.
#define BINDING_NORMAL_SAMPLER 6
#define BINDING_METALLIC_SMOOTH_SAMPLER 7
#define BINDING_OCCLUSION_SAMPLER 8
#define BINDING_EMISSIVE_SAMPLER 9
// Per material: each texture's texCoord set and KHR_texture_transform (MaterialUb).
#define BINDING_MATERIAL_UB 10
// Textures in MaterialUb's order.
#define TEX_ALBEDO 0
#define TEX_NORMAL 1
#define TEX_METALLIC_SMOOTH 2
#define TEX_OCCLUSION 3
#define TEX_EMISSIVE 4
#define TEX_CLEARCOAT 5
#define TEX_CLEARCOAT_ROUGHNESS 6
#define TEX_CLEARCOAT_NORMAL 7
#define TEX_SHEEN_COLOR 8
#define TEX_SHEEN_ROUGHNESS 9
// KHR_materials_clearcoat's maps (intensity R, roughness G, normal) and their samplers.
#define BINDING_CLEARCOAT 11
#define BINDING_CLEARCOAT_ROUGHNESS 12
#define BINDING_CLEARCOAT_NORMAL 13
#define BINDING_CLEARCOAT_SAMPLER 14
#define BINDING_CLEARCOAT_ROUGHNESS_SAMPLER 15
#define BINDING_CLEARCOAT_NORMAL_SAMPLER 16
// KHR_materials_sheen's maps (colour RGB, roughness A) and their samplers.
#define BINDING_SHEEN_COLOR 17
#define BINDING_SHEEN_ROUGHNESS 18
#define BINDING_SHEEN_COLOR_SAMPLER 19
#define BINDING_SHEEN_ROUGHNESS_SAMPLER 20

// Upper bound of lights in LightCb. The book uses 4; the scaling
// benchmarks go to 64. The loop runs numLights times, not MAX_LIGHTS.
#define MAX_LIGHTS 64
// Upper bound of point and spot lights in PunctualLights: 16384 x 64 B = 1 MiB, what
// `kagami bench --point-lights` goes to (10,000 in the issue's benchmarks) with room.
#define MAX_PUNCTUAL_LIGHTS 16384

// Clustered shading: the view frustum cut into CLUSTER_X x CLUSTER_Y screen tiles (16:9,
// the common frame shape, so tiles are near square) and CLUSTER_Z depth slices spaced
// exponentially between the camera's near and far planes (each slice as deep, relative
// to its distance, as the others: near slices are thin where the frame is dense).
#define CLUSTER_X 16u
#define CLUSTER_Y 9u
#define CLUSTER_Z 24u
#define CLUSTER_COUNT (CLUSTER_X * CLUSTER_Y * CLUSTER_Z)
// Indices a cluster's list holds. A cluster that more lights overlap keeps its true
// count and its pixels run the plain loop over every light (slower, never wrong).
// 1024 x 4 B x 3456 clusters = 13.5 MiB.
#define CLUSTER_MAX_LIGHTS 1024u
// Invocations of cluster_bin.comp's workgroups, one cluster each.
#define CLUSTER_GROUP_SIZE 64

// The compute path (gbuffer.frag writes, shade.glsl reads): one RGBA32F image per
// G-buffer target, so the shading pass sees exactly the fp32 values mesh.frag shades.
// Each number is both the fragment output location in the G-buffer pass and the
// storage image binding in SET_GBUFFER of the shading pass.
#define GBUFFER_NORMAL 0   // xyz: shading normal N; w: > 0 where covered (the clear 0: no triangle): the eye distance with punctual lights, else GBUFFER_COVERED
#define GBUFFER_VIEW 1     // xyz: V, surface to eye; w: metallic
#define GBUFFER_ALBEDO 2   // rgb: albedo; a: smoothness
#define GBUFFER_EMISSIVE 3 // rgb: emission; a: the ambient term's occlusion factor
#define GBUFFER_TARGETS 4
// What the G-buffer pass writes into GBUFFER_NORMAL's w where it draws when the scene
// has no point or spot light. With them it writes the distance from the eye instead
// (at least GBUFFER_MIN_DISTANCE), from which the shading pass rebuilds the position as
// eye - V * distance. The target is cleared to 0: w > 0 means a triangle covered it.
#define GBUFFER_COVERED 1.0
// fp32's smallest normal number: a covered pixel's distance is never stored as 0 (an
// eye on the surface), which would read as uncovered.
#define GBUFFER_MIN_DISTANCE 1.17549435e-38
// The shading pass's pipeline layout: set 0 is the frame's (it reads LightCb only),
// set 1 this one: the G-buffer images, then the colour target it writes.
#define SET_GBUFFER 1
#define BINDING_SHADE_OUTPUT 4
// Pixels per side of the shading pass's square workgroups (see shade.glsl).
#define SHADE_GROUP_SIZE 8

// The visibility buffer (--path compute; render/visbuf.rs, visbuf.glsl): the visibility
// pass writes each pixel's triangle id (0: none, else the global triangle index + 1) into
// an R32_UINT image; the classification and shading passes read it with the draw table,
// the per-material tile lists and their indirect dispatch arguments, and the colour
// target the shading writes, all in SET_VISBUF
// (after the frame, material and environment sets of the shading layout).
#define SET_VISBUF 3
#define VISBUF_IDS 0
#define VISBUF_DRAWS 1
#define VISBUF_TILES 2
#define VISBUF_ARGS 3
#define VISBUF_OUTPUT 4
// VisDraw.flags bits: the transform mirrors (front faces wind clockwise); the mesh has a
// COLOR_0 stream; it has a TEXCOORD_1 stream.
#define VISDRAW_MIRRORED 1u
#define VISDRAW_COLORS 2u
#define VISDRAW_UV1 4u
// Floats of one vertex (scene::Vertex, 56 bytes) and where each attribute starts.
#define VERTEX_FLOATS 14u
#define VERTEX_POSITION 0u
#define VERTEX_NORMAL 3u
#define VERTEX_UV 6u
#define VERTEX_TANGENT 8u
#define VERTEX_BINORMAL 11u

// Vertex input locations (src/scene/mod.rs, Vertex).
#define LOC_POSITION 0
#define LOC_NORMAL 1
#define LOC_UV 2
#define LOC_TANGENT 3
#define LOC_BINORMAL 4
// glTF COLOR_0, its own vertex stream (binding 1), in the KAGAMI_VERTEX_COLOR shaders only.
#define LOC_COLOR 5
#define VERTEX_COLOR_BINDING 1
// glTF TEXCOORD_1, its own vertex stream (binding 2), in the KAGAMI_TEXCOORD1 shaders only.
#define LOC_UV1 6
#define UV1_BINDING 2

#include "light.glsl"

// b0: per-instance transforms, bound with a dynamic offset per draw.
layout(std140, set = SET_FRAME, binding = BINDING_MODEL_CB) uniform ModelCb {
    mat4 modelToWorld;
    mat4 normalToWorld; // inverse transpose of modelToWorld's upper 3x3, in a mat4
    mat4 worldToView;
    mat4 viewToClip;
} modelCb;

// b1: the directional lights, eye and ambient (point and spot lights: PunctualLights).
layout(std140, set = SET_FRAME, binding = BINDING_LIGHT_CB) uniform LightCb {
    Light lights[MAX_LIGHTS];
    vec4 eyePosition; // xyz: world-space eye
    vec4 ambient;     // rgb: ambient light
    uint numLights;
} lightCb;

// The point and spot lights, std430: a 112-byte header (the count, whether shading reads
// the cluster lists, and the camera the clusters are cut from), then the lights in scene
// order. Written by the host only.
layout(std430, set = SET_FRAME, binding = BINDING_PUNCTUAL_LIGHTS) readonly buffer PunctualLights {
    uint count;
    uint clustered;          // 1: shading loops over its cluster's list; 0: over every light
    uint pad0;
    uint pad1;
    mat4 worldToView;        // the camera's (view space looks down -z)
    vec4 clusterProjection;  // x: viewToClip[0][0], y: viewToClip[1][1], z: near, w: far
    vec4 clusterFrame;       // x: width, y: height (pixels), z: CLUSTER_Z / log(far / near), w unused
    Light lights[MAX_PUNCTUAL_LIGHTS];
} punctualLights;

// Cluster c's lights: lightCount[c] of them (possibly more than CLUSTER_MAX_LIGHTS: an
// overflow), their indices into punctualLights.lights ascending in
// lightIndex[c * CLUSTER_MAX_LIGHTS ...]. cluster_bin.comp defines CLUSTERS_ACCESS writeonly.
#ifndef CLUSTERS_ACCESS
#define CLUSTERS_ACCESS readonly
#endif
layout(std430, set = SET_FRAME, binding = BINDING_CLUSTERS) CLUSTERS_ACCESS buffer Clusters {
    uint lightCount[CLUSTER_COUNT];
    uint lightIndex[CLUSTER_COUNT * CLUSTER_MAX_LIGHTS];
} clusters;

// Upper bound of shadow map layers (src/render/gpu.rs MAX_SHADOW_LAYERS).
#define MAX_SHADOW_LAYERS 32

// One shadow map layer: the light's view and projection, and what shading needs to
// offset and pick it.
struct ShadowLayer {
    mat4 worldToClip; // world to the layer's clip space (depth 0..1)
    vec4 params;      // x: a texel's world size (orthographic) or its size per unit of distance along the
                      // light's axis (perspective); y: a cascade's farthest view depth; z: 1 perspective,
                      // 0 orthographic; w unused
};

// The frame's shadow layers, std430, written by the host: a directional light's
// cascades are `cascades` consecutive layers from its Light.shadow, a spot light's one
// layer, a point light's six (the faces +x, -x, +y, -y, +z, -z).
layout(std430, set = SET_FRAME, binding = BINDING_SHADOWS) readonly buffer Shadows {
    vec4 viewAxis;   // xyz: the camera's forward axis, w: -dot(axis, eye): a point's view depth is dot(axis, p) + w
    uint cascades;   // layers per directional light
    uint mapSize;    // texels per side of every layer
    uint pad0;
    uint pad1;
    ShadowLayer layers[MAX_SHADOW_LAYERS];
} shadows;

layout(set = SET_FRAME, binding = BINDING_SHADOW_MAP) uniform sampler2DArrayShadow shadowMap;

layout(set = SET_FRAME, binding = BINDING_AO) uniform sampler2D aoMap;

// MaterialPc.flags bits.
// The material has a normal map: without one the interpolated normal is used as is
// (an 8-bit "flat" texel, 128/255, would decode to 0.0039, not 0, and tilt it).
#define MATERIAL_HAS_NORMAL_MAP 1u

// Per material (set 1, TEX_* order): texture k's UV is uv' = (dot(uvTransform[2k].xyz, (uv, 1)),
// dot(uvTransform[2k+1].xyz, (uv, 1))), KHR_texture_transform's offset * rotation * scale
// (identity rows without it), of TEXCOORD_1 where bit k of texCoord.x is set.
layout(std140, set = SET_MATERIAL, binding = BINDING_MATERIAL_UB) uniform MaterialUb {
    vec4 uvTransform[20];
    uvec4 texCoord;
    vec4 specular;    // rgb: KHR_materials_specular colour; a: its weight (specularFactor)
    vec4 dielectric;  // x: KHR_materials_ior's ior; yzw unused
    vec4 clearcoat;   // KHR_materials_clearcoat: x factor, y roughness, z normal scale, w 1 with a coat normal map
    vec4 sheen;       // KHR_materials_sheen: rgb colour factor, a roughness factor
} materialUb;

// Per-draw material constants (push constants).
layout(push_constant, std430) uniform MaterialPc {
    vec4 albedoFactor;
    vec4 emissiveOcclusion; // rgb: emissive factor; a: occlusion strength
    float metallicFactor;
    float smoothnessFactor;
    float normalScale;
    uint flags;
    float alphaCutoff;  // alphaMode MASK
    // The visibility pass: the draw's first triangle's global id (VisDraw.triangleBase).
    uint triangleBase;
    // The visibility buffer's shading pass: the material whose tiles a dispatch shades.
    uint materialIndex;
    // The shadow pass: the shadow map layer drawn (shadows.layers' index).
    uint shadowLayer;
} materialPc;

#endif
