// Specialization constants of every kagami shader that shades or feeds shading
// (mesh.frag, gbuffer.frag, the shading pass shade.glsl). The ids are defined once
// more in src/render/gpu.rs (SPEC_*) and packed by PipelineKey::spec_constants; a
// test reflects the SPIR-V and checks both agree. A shader that does not use a
// constant simply ignores its value.
#ifndef KAGAMI_SPECIALIZATION_GLSL
#define KAGAMI_SPECIALIZATION_GLSL

#include "brdf.glsl"
// SPEC_ID_* of the material features (generated from src/features.rs).
#include "material_features.glsl"

// Which model shades: SHADING_LAMBERT, SHADING_SIMPLE, SHADING_DISNEY, SHADING_STANDARD or
// SHADING_FROSTBITE.
#ifdef BAKED_SHADING_MODEL
const uint SHADING_MODEL = BAKED_SHADING_MODEL;
#else
layout(constant_id = 0) const uint SHADING_MODEL = SHADING_LAMBERT;
#endif
// Largest value written to the colour target: 65504 (the fp16 maximum) for an RGBA16F
// target, so that overflow saturates instead of becoming +Inf; 3.4e38 for RGBA32F.
layout(constant_id = 1) const float OUTPUT_MAX = 65504.0;
// Which of t0–t4 the material has. A map that is absent is not sampled; its constant is
// used (albedo: the factor; normal: the interpolated normal; metallic-smooth: the factors;
// occlusion: none; emissive: the factor), the values the shared default textures give,
// so the all-features pipeline (all true, absent maps bound to the defaults) draws the
// same image.
layout(constant_id = SPEC_ID_HAS_ALBEDO_MAP) const bool HAS_ALBEDO_MAP = true;
layout(constant_id = SPEC_ID_HAS_NORMAL_MAP) const bool HAS_NORMAL_MAP = true;
layout(constant_id = SPEC_ID_HAS_METALLIC_SMOOTH_MAP) const bool HAS_METALLIC_SMOOTH_MAP = true;
layout(constant_id = SPEC_ID_HAS_OCCLUSION_MAP) const bool HAS_OCCLUSION_MAP = true;
layout(constant_id = SPEC_ID_HAS_EMISSIVE_MAP) const bool HAS_EMISSIVE_MAP = true;
// The number of lights the loop runs, known when the pipeline is built; -1: the
// all-features loop over LightCb.numLights.
layout(constant_id = 5) const int LIGHT_COUNT = -1;
// The colour of pixels no triangle covers (CLEAR_COLOR in src/render/mod.rs): the
// forward pass clears its target to it; the compute shading pass, which writes every
// pixel itself, stores it where the G-buffer has no coverage. Defaults: transparent
// black, CLEAR_COLOR's value when this was written.
layout(constant_id = 8) const float CLEAR_RED = 0.0;
layout(constant_id = 9) const float CLEAR_GREEN = 0.0;
layout(constant_id = 10) const float CLEAR_BLUE = 0.0;
layout(constant_id = 11) const float CLEAR_ALPHA = 0.0;
// Image-based light (ibl.glsl, SET_ENV): the environment lights the scene. Off: the
// constant ambient of LightCb, as before environments existed, and no IBL code runs.
#ifdef BAKED_HAS_ENV
const bool HAS_ENV = BAKED_HAS_ENV;
#else
layout(constant_id = 12) const bool HAS_ENV = false;
#endif
// Multi-scatter energy compensation of the corrected model's specular (Fdez-Aguera 2019).
layout(constant_id = 13) const bool MULTISCATTER = true;
// With HAS_ENV: instead of the split sum, per-pixel Monte Carlo integration of the
// unfiltered environment with the model's own BRDF (`--ibl reference`).
#ifdef BAKED_IBL_REFERENCE
const bool IBL_REFERENCE = BAKED_IBL_REFERENCE;
#else
layout(constant_id = 14) const bool IBL_REFERENCE = false;
#endif
// Shadow maps (render/shadow/mod.rs): a light whose Light.shadow names a layer is
// shadowed. Off: no shadow code at all (the book's presets stay the book's frames).
layout(constant_id = 15) const bool HAS_SHADOWS = false;
// Ambient and specular occlusion (render/ao.rs, glsl/include/ao.glsl): the environment's
// (or the constant ambient's) light is darkened by the frame's GTAO, min-combined with
// the occlusion texture. Off: no occlusion code at all (the book's frames stay its own).
layout(constant_id = 16) const bool HAS_AO = false;
// `--ao show`: the frame is GTAO's raw visibility as grey (a debug view; with HAS_AO).
layout(constant_id = 17) const bool AO_SHOW = false;
// Ids 18-19 are free; the glTF features start at 20.
// Whether any light is a point or spot light. False: the loop treats every light as
// directional and needs no surface position, today's code exactly. True (and the
// all-features default): it branches on Light.kind.
layout(constant_id = 20) const bool HAS_PUNCTUAL_LIGHTS = true;
// glTF doubleSided: the pipeline culls nothing and back faces flip their normal frame.
layout(constant_id = 21) const bool DOUBLE_SIDED = false;
// glTF alphaMode: ALPHA_OPAQUE (alpha ignored), ALPHA_MASK (discard below the cutoff),
// ALPHA_BLEND (premultiplied output for the blending pipeline).
#define ALPHA_OPAQUE 0u
#define ALPHA_MASK 1u
#define ALPHA_BLEND 2u
layout(constant_id = 22) const uint ALPHA_MODE = ALPHA_OPAQUE;
// KHR_materials_unlit: the base colour is the output radiance (no light loop).
layout(constant_id = 23) const bool UNLIT = false;
// KHR_texture_transform: a texture's UV goes through MaterialUb's transform (false:
// the UVs are read as they are; the all-features pipeline is true, with identity rows).
layout(constant_id = 24) const bool HAS_TEXTURE_TRANSFORM = true;
// The material features' switches (KHR_materials_ior/_specular as "dielectric",
// clearcoat, sheen, transmission, iridescence, anisotropy, diffuse transmission), one
// per feature of the table (src/features.rs) that has a constant; a switch off compiles
// its feature's code out. Which paths shade which: the table's comments.
#include "material_switches.glsl"

#endif
