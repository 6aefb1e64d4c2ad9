//! The Rust side of `glsl/include/bindings.glsl`: binding numbers, uniform structs in
//! std140 layout, push constants and the vertex layout. Defined once here; a test
//! reflects the SPIR-V and checks both sides agree.

use crate::features;
use crate::scene::Vertex;
use ash::vk;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

pub const SET_FRAME: u32 = 0;
pub const BINDING_MODEL_CB: u32 = 0;
pub const BINDING_LIGHT_CB: u32 = 1;
/// The point and spot lights (PunctualLights, a storage buffer).
pub const BINDING_PUNCTUAL_LIGHTS: u32 = 2;
/// The per-cluster light lists (Clusters, a storage buffer cluster_bin.comp writes).
pub const BINDING_CLUSTERS: u32 = 3;
/// The shadow maps' matrices (Shadows, a storage buffer the host writes: render/shadow/mod.rs).
pub const BINDING_SHADOWS: u32 = 4;
/// The shadow map array (a sampler2DArrayShadow).
pub const BINDING_SHADOW_MAP: u32 = 5;
/// The frame's ambient occlusion (a sampler2D read with texelFetch: render/ao.rs).
pub const BINDING_AO: u32 = 6;
/// The opaque frame's copy that transmissive surfaces read (render/transmission.rs).
pub const BINDING_SCREEN: u32 = 7;
/// The shadow maps' depths when the compute rasterizer left them in a buffer (one uint per
/// texel, render/shadow/raster.rs): read in place of the array when Shadows.depthsInBuffer.
pub const BINDING_SHADOW_DEPTHS: u32 = 8;
/// Light.shadow of a light that casts no shadow.
pub const SHADOW_NONE: u32 = u32::MAX;
/// Upper bound of shadow map layers (bindings.glsl MAX_SHADOW_LAYERS): four directional
/// lights of four cascades, or one sun and eight spots and a point light, say.
pub const MAX_SHADOW_LAYERS: usize = 32;
/// The cluster grid (bindings.glsl CLUSTER_*): tiles across, down, depth slices.
pub const CLUSTER_X: u32 = 16;
pub const CLUSTER_Y: u32 = 9;
pub const CLUSTER_Z: u32 = 24;
pub const CLUSTER_COUNT: u32 = CLUSTER_X * CLUSTER_Y * CLUSTER_Z;
pub const CLUSTER_MAX_LIGHTS: u32 = 1024;
pub const CLUSTER_GROUP_SIZE: u32 = 64;
/// Bytes of Clusters: the counts, then the index lists.
pub const CLUSTERS_BYTES: u64 = (CLUSTER_COUNT as u64 + CLUSTER_COUNT as u64 * CLUSTER_MAX_LIGHTS as u64) * 4;
pub const SET_MATERIAL: u32 = 1;
// The material set's textures and samplers: defined in src/features.rs (the table of
// material features), named here for the code that binds one of them by name.
pub const BINDING_ALBEDO: u32 = features::slot("BINDING_ALBEDO").texture_binding;
pub const BINDING_NORMAL: u32 = features::slot("BINDING_NORMAL").texture_binding;
pub const BINDING_METALLIC_SMOOTH: u32 = features::slot("BINDING_METALLIC_SMOOTH").texture_binding;
pub const BINDING_SAMPLER: u32 = features::slot("BINDING_ALBEDO").sampler_binding;
pub const BINDING_OCCLUSION: u32 = features::slot("BINDING_OCCLUSION").texture_binding;
pub const BINDING_EMISSIVE: u32 = features::slot("BINDING_EMISSIVE").texture_binding;
pub const BINDING_NORMAL_SAMPLER: u32 = features::slot("BINDING_NORMAL").sampler_binding;
pub const BINDING_METALLIC_SMOOTH_SAMPLER: u32 = features::slot("BINDING_METALLIC_SMOOTH").sampler_binding;
pub const BINDING_OCCLUSION_SAMPLER: u32 = features::slot("BINDING_OCCLUSION").sampler_binding;
pub const BINDING_EMISSIVE_SAMPLER: u32 = features::slot("BINDING_EMISSIVE").sampler_binding;
/// Texture and sampler bindings in scene::MATERIAL_TEXTURES order (features::SLOTS).
pub const MATERIAL_TEXTURE_BINDINGS: [u32; features::SLOTS.len()] = features::slot_bindings(true);
pub const MATERIAL_SAMPLER_BINDINGS: [u32; features::SLOTS.len()] = features::slot_bindings(false);
pub const MAX_LIGHTS: usize = 64;
/// Point and spot lights PunctualLights holds (bindings.glsl MAX_PUNCTUAL_LIGHTS).
pub const MAX_PUNCTUAL_LIGHTS: usize = 16384;

/// The compute path's G-buffer: each number is the G-buffer pass's output location and
/// the shading pass's storage-image binding in SET_GBUFFER (bindings.glsl says what each
/// target holds).
pub const GBUFFER_NORMAL: u32 = 0;
pub const GBUFFER_VIEW: u32 = 1;
pub const GBUFFER_ALBEDO: u32 = 2;
pub const GBUFFER_EMISSIVE: u32 = 3;
pub const GBUFFER_TARGETS: usize = 4;
/// Every G-buffer target is RGBA32F: the shading pass reads the fp32 values the forward
/// pass would have shaded, unrounded.
pub const GBUFFER_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// The shading pass's set: the G-buffer, then the colour target it writes.
pub const SET_GBUFFER: u32 = 1;
pub const BINDING_SHADE_OUTPUT: u32 = 4;
/// Pixels per side of the shading pass's workgroups (local_size_x and _y).
pub const SHADE_GROUP_SIZE: u32 = 8;

/// The visibility buffer's set and bindings (bindings.glsl SET_VISBUF, VISBUF_*).
pub const SET_VISBUF: u32 = 3;
pub const VISBUF_IDS: u32 = 0;
pub const VISBUF_DRAWS: u32 = 1;
pub const VISBUF_TILES: u32 = 2;
pub const VISBUF_ARGS: u32 = 3;
pub const VISBUF_OUTPUT: u32 = 4;
/// VisDraw::flags (bindings.glsl VISDRAW_*).
pub const VISDRAW_MIRRORED: u32 = 1;
pub const VISDRAW_COLORS: u32 = 2;
pub const VISDRAW_UV1: u32 = 4;

/// The visibility buffer's draw table header (visbuf.glsl VisDraws, std430).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct VisDrawsHeader {
    pub world_to_view: [[f32; 4]; 4],
    pub view_to_clip: [[f32; 4]; 4],
    pub draw_count: u32,
    pub tiles_x: u32,
    pub tile_count: u32,
    pub pad: u32,
}

/// One draw of the visibility pass (visbuf.glsl VisDraw, std430): its ModelCb's model
/// matrices, its mesh streams' device addresses (0: the mesh has none), the global id of
/// its first triangle, its material and VISDRAW_* flags.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct VisDraw {
    pub model_to_world: [[f32; 4]; 4],
    pub normal_to_world: [[f32; 4]; 4],
    pub vertices: u64,
    pub indices: u64,
    pub colors: u64,
    pub uv1: u64,
    pub triangle_base: u32,
    pub material: u32,
    pub flags: u32,
    pub pad: u32,
}

/// The environment's set (ibl.glsl): bound with every scene pipeline (a black stand-in
/// without an environment). The compute shading pass binds it at the same number.
pub const SET_ENV: u32 = 2;
pub const BINDING_IBL_CB: u32 = 0;
pub const BINDING_PREFILTERED: u32 = 1;
pub const BINDING_DFG: u32 = 2;
pub const BINDING_ENV_MAP: u32 = 3;

/// Specialization constant ids (specialization.glsl).
pub const SPEC_SHADING_MODEL: u32 = 0;
pub const SPEC_OUTPUT_MAX: u32 = 1;
pub const SPEC_HAS_ALBEDO_MAP: u32 = features::has_map_id("BINDING_ALBEDO");
pub const SPEC_HAS_NORMAL_MAP: u32 = features::has_map_id("BINDING_NORMAL");
pub const SPEC_HAS_METALLIC_SMOOTH_MAP: u32 = features::has_map_id("BINDING_METALLIC_SMOOTH");
pub const SPEC_LIGHT_COUNT: u32 = 5;
pub const SPEC_HAS_OCCLUSION_MAP: u32 = features::has_map_id("BINDING_OCCLUSION");
pub const SPEC_HAS_EMISSIVE_MAP: u32 = features::has_map_id("BINDING_EMISSIVE");
/// The clear colour, r g b a (CLEAR_COLOR), which the shading pass writes where nothing was drawn.
pub const SPEC_CLEAR_COLOR: [u32; 4] = [8, 9, 10, 11];
/// The environment lights the scene (split sum, or the Monte Carlo reference).
pub const SPEC_HAS_ENV: u32 = 12;
/// Multi-scatter energy compensation (`--multiscatter`).
pub const SPEC_MULTISCATTER: u32 = 13;
/// `--ibl reference`: Monte Carlo integration of the unfiltered environment.
pub const SPEC_IBL_REFERENCE: u32 = 14;
/// Shadow maps: lights whose Light.shadow names a layer are shadowed (render/shadow/mod.rs).
pub const SPEC_HAS_SHADOWS: u32 = 15;
/// GTAO darkens the indirect light (render/ao.rs, glsl/include/ao.glsl).
pub const SPEC_HAS_AO: u32 = 16;
/// `--ao show`: the frame is GTAO's raw visibility.
pub const SPEC_AO_SHOW: u32 = 17;
/// Ids 18-19 are free; glTF features start at 20.
/// Whether any light is a point or spot light: without, the loop is the directional one.
pub const SPEC_HAS_PUNCTUAL_LIGHTS: u32 = 20;
/// glTF doubleSided (back faces flip their normal frame; the pipeline culls nothing).
pub const SPEC_DOUBLE_SIDED: u32 = 21;
/// glTF alphaMode: ALPHA_OPAQUE, ALPHA_MASK, ALPHA_BLEND.
pub const SPEC_ALPHA_MODE: u32 = 22;
/// KHR_materials_unlit.
pub const SPEC_UNLIT: u32 = 23;
/// KHR_texture_transform (MaterialUb's rows applied to the UVs).
pub const SPEC_HAS_TEXTURE_TRANSFORM: u32 = 24;
/// KHR_materials_ior / KHR_materials_specular (forward pass, standard).
pub const SPEC_HAS_DIELECTRIC_PARAMS: u32 = features::spec_id("dielectric");
/// KHR_materials_clearcoat (forward pass).
pub const SPEC_HAS_CLEARCOAT: u32 = features::spec_id("clearcoat");
/// KHR_materials_sheen (forward pass).
pub const SPEC_HAS_SHEEN: u32 = features::spec_id("sheen");
pub const ALPHA_OPAQUE: u32 = 0;
pub const ALPHA_MASK: u32 = 1;
pub const ALPHA_BLEND: u32 = 2;
/// glTF COLOR_0's vertex stream: location and binding (bindings.glsl LOC_COLOR,
/// VERTEX_COLOR_BINDING), one RGBA32F per vertex.
pub const LOC_COLOR: u32 = 5;
pub const VERTEX_COLOR_BINDING: u32 = 1;
pub const VERTEX_COLOR_STRIDE: u32 = 16;
/// glTF TEXCOORD_1's vertex stream (LOC_UV1, UV1_BINDING), one RG32F per vertex.
pub const LOC_UV1: u32 = 6;
pub const UV1_BINDING: u32 = 2;
pub const UV1_STRIDE: u32 = 8;
/// Set 1's per-material uniform buffer (MaterialUb).
pub const BINDING_MATERIAL_UB: u32 = 10;

/// Per material (set 1, std140): texture k's UV transform rows 2k and 2k+1 acting on
/// (u, v, 1), and in tex_coord[0] bit k set where texture k reads TEXCOORD_1.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct MaterialUb {
    pub uv_transform: [[f32; 4]; 2 * crate::scene::MATERIAL_TEXTURES],
    pub tex_coord: [u32; 4],
    /// The material features' factors, each feature's vec4s in features::FEATURES order
    /// (`MaterialFeature::params`: KHR_materials_specular's colour and weight, the ior,
    /// clearcoat's factor, roughness, normal scale and coat-normal flag, sheen's colour
    /// and roughness).
    pub params: [[f32; 4]; features::PARAMS],
}

impl MaterialUb {
    pub fn new(m: &crate::scene::Material) -> MaterialUb {
        let mut ub = MaterialUb::zeroed();
        ub.params = m.packed_params();
        ub.uv_transform = m.uv_transform_rows();
        ub.tex_coord[0] = m.texcoord1_bits();
        ub
    }
}

/// Light.kind (bindings.glsl LIGHT_*).
pub const LIGHT_DIRECTIONAL: u32 = 0;
pub const LIGHT_POINT: u32 = 1;
pub const LIGHT_SPOT: u32 = 2;
/// KHR_lights_punctual's guard on a spot's cone: cos(inner) − cos(outer) is kept at
/// least this, so that the angle scale 1 / (cos inner − cos outer) stays finite.
pub const SPOT_MIN_COS_DIFFERENCE: f32 = 0.001;

/// One light of LightCb (std140, 64 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuLight {
    /// xyz: from the light into the scene (directional, spot).
    pub direction: [f32; 4],
    /// rgb: colour times intensity.
    pub color: [f32; 4],
    /// World position (point, spot).
    pub position: [f32; 3],
    /// LIGHT_DIRECTIONAL, LIGHT_POINT or LIGHT_SPOT.
    pub kind: u32,
    /// Where the range falloff reaches 0; 0: none (inverse square alone).
    pub range: f32,
    /// Spot: the angular attenuation is saturate(cos · scale + offset)², with
    /// scale = 1 / (cos inner − cos outer) and offset = −cos outer · scale.
    pub spot_scale: f32,
    pub spot_offset: f32,
    /// The first shadow map layer of the light (its cascades, its cube's faces), or
    /// SHADOW_NONE: unshadowed.
    pub shadow: u32,
}

/// b0. std140: four column-major mat4, 64 bytes each.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ModelCb {
    pub model_to_world: [[f32; 4]; 4],
    pub normal_to_world: [[f32; 4]; 4],
    pub world_to_view: [[f32; 4]; 4],
    pub view_to_clip: [[f32; 4]; 4],
}

impl ModelCb {
    pub fn new(model_to_world: Mat4, world_to_view: Mat4, view_to_clip: Mat4) -> ModelCb {
        // Normals transform with the inverse transpose of the linear part; a singular
        // model matrix (scale 0) keeps the plain matrix so nothing becomes NaN.
        let lin = glam::Mat3::from_mat4(model_to_world);
        let det = lin.determinant();
        let n = if det.abs() > f32::MIN_POSITIVE && det.is_finite() { lin.inverse().transpose() } else { lin };
        ModelCb {
            model_to_world: model_to_world.to_cols_array_2d(),
            normal_to_world: Mat4::from_mat3(n).to_cols_array_2d(),
            world_to_view: world_to_view.to_cols_array_2d(),
            view_to_clip: view_to_clip.to_cols_array_2d(),
        }
    }
}

/// b1. std140: an array of 4×vec4 structs (stride 64), then three vec4-sized members.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct LightCb {
    pub lights: [GpuLight; MAX_LIGHTS],
    pub eye_position: [f32; 4],
    pub ambient: [f32; 4],
    pub num_lights: u32,
    pub _pad: [u32; 3],
}

impl GpuLight {
    /// A scene light as the shaders read it (directions normalized here, as the book's
    /// C++ did before upload).
    pub fn new(l: &crate::scene::Light) -> GpuLight {
        use crate::scene::LightKind;
        let mut dst = GpuLight::zeroed();
        dst.shadow = SHADOW_NONE;
        let d = l.direction.normalize_or_zero();
        dst.direction = [d.x, d.y, d.z, 0.0];
        dst.color = [l.color.x, l.color.y, l.color.z, 0.0];
        dst.position = l.position.to_array();
        dst.range = l.range.unwrap_or(0.0);
        dst.kind = match l.kind {
            LightKind::Directional => LIGHT_DIRECTIONAL,
            LightKind::Point => LIGHT_POINT,
            LightKind::Spot { inner_cone, outer_cone } => {
                let (ci, co) = (inner_cone.cos(), outer_cone.cos());
                dst.spot_scale = 1.0 / (ci - co).max(SPOT_MIN_COS_DIFFERENCE);
                dst.spot_offset = -co * dst.spot_scale;
                LIGHT_SPOT
            }
        };
        dst
    }
}

/// How many of `lights` LightCb holds: the directional ones, at most MAX_LIGHTS (the
/// light count the forward loop is specialized to).
pub fn directional_count(lights: &[crate::scene::Light]) -> usize {
    lights.iter().filter(|l| !l.is_punctual()).count().min(MAX_LIGHTS)
}

impl LightCb {
    /// The directional lights of `lights` (the first MAX_LIGHTS of them, in scene order);
    /// point and spot lights go to PunctualLights.
    /// `shadows[i]`: scene light i's first shadow layer (SHADOW_NONE or absent: none).
    pub fn new(lights: &[crate::scene::Light], shadows: &[u32], eye: Vec3, ambient: Vec3) -> LightCb {
        let mut cb = LightCb::zeroed();
        let directional = lights.iter().enumerate().filter(|(_, l)| !l.is_punctual()).take(MAX_LIGHTS);
        let mut n = 0;
        for (dst, (i, l)) in cb.lights.iter_mut().zip(directional) {
            *dst = GpuLight::new(l);
            dst.shadow = shadows.get(i).copied().unwrap_or(SHADOW_NONE);
            n += 1;
        }
        cb.num_lights = n as u32;
        cb.eye_position = [eye.x, eye.y, eye.z, 1.0];
        cb.ambient = [ambient.x, ambient.y, ambient.z, 0.0];
        cb
    }
}

/// b2, the point and spot lights (std430): a 16-byte header, then the lights. Uploaded as
/// the header and the first `count` lights (`punctual_lights`), not as a whole, so this
/// struct gives the layout only (its size and offsets, which the reflection test checks).
#[repr(C)]
pub struct PunctualLights {
    pub count: u32,
    /// 1: shading loops over its cluster's list; 0: over every light.
    pub clustered: u32,
    pub pad0: u32,
    pub pad1: u32,
    /// The camera's world-to-view matrix (column-major).
    pub world_to_view: [[f32; 4]; 4],
    /// x: viewToClip[0][0], y: viewToClip[1][1], z: near, w: far.
    pub cluster_projection: [f32; 4],
    /// x: width, y: height, z: CLUSTER_Z / ln(far / near), w unused.
    pub cluster_frame: [f32; 4],
    pub lights: [GpuLight; MAX_PUNCTUAL_LIGHTS],
}

/// The camera and frame the clusters are cut from, and whether shading reads them.
#[derive(Clone, Copy, Debug)]
pub struct ClusterView {
    pub clustered: bool,
    pub world_to_view: Mat4,
    pub view_to_clip: Mat4,
    pub near: f32,
    pub far: f32,
    pub width: u32,
    pub height: u32,
}

/// The bytes of PunctualLights that matter for `lights`: the header with the count, then
/// each point and spot light in scene order (at most MAX_PUNCTUAL_LIGHTS).
pub fn punctual_lights(lights: &[crate::scene::Light], shadows: &[u32], view: &ClusterView) -> Vec<u8> {
    let with_shadow = |(i, l): (usize, &crate::scene::Light)| GpuLight { shadow: shadows.get(i).copied().unwrap_or(SHADOW_NONE), ..GpuLight::new(l) };
    let list: Vec<GpuLight> = lights.iter().enumerate().filter(|(_, l)| l.is_punctual()).take(MAX_PUNCTUAL_LIGHTS).map(with_shadow).collect();
    let mut bytes = Vec::with_capacity(PUNCTUAL_LIGHTS_HEADER + list.len() * std::mem::size_of::<GpuLight>());
    bytes.extend_from_slice(bytemuck::bytes_of(&[list.len() as u32, view.clustered as u32, 0, 0]));
    bytes.extend_from_slice(bytemuck::bytes_of(&view.world_to_view.to_cols_array()));
    let p = view.view_to_clip;
    bytes.extend_from_slice(bytemuck::bytes_of(&[p.x_axis.x, p.y_axis.y, view.near, view.far]));
    let slices = CLUSTER_Z as f32 / (view.far / view.near).ln();
    bytes.extend_from_slice(bytemuck::bytes_of(&[view.width as f32, view.height as f32, slices, 0.0]));
    bytes.extend_from_slice(bytemuck::cast_slice(&list));
    bytes
}

/// Bytes before PunctualLights.lights.
pub const PUNCTUAL_LIGHTS_HEADER: usize = std::mem::offset_of!(PunctualLights, lights);

/// MaterialPc.flags: the material has a normal map (bindings.glsl).
pub const MATERIAL_HAS_NORMAL_MAP: u32 = 1;

/// Per-draw material constants (push constants, std430).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct MaterialPc {
    pub albedo_factor: [f32; 4],
    /// rgb: emissive factor; a: occlusion strength.
    pub emissive_occlusion: [f32; 4],
    pub metallic_factor: f32,
    pub smoothness_factor: f32,
    pub normal_scale: f32,
    pub flags: u32,
    /// alphaMode MASK's cutoff.
    pub alpha_cutoff: f32,
    /// The visibility pass: the draw's first triangle's global id (VisDraw::triangle_base).
    pub triangle_base: u32,
    /// The visibility buffer's shading pass: the material whose tiles a dispatch shades.
    pub material_index: u32,
    /// The shadow pass: the shadow map layer drawn (Shadows.layers' index).
    pub shadow_layer: u32,
}

pub const PUSH_STAGES: vk::ShaderStageFlags = vk::ShaderStageFlags::FRAGMENT;

/// Vertex attributes: (location, format, offset), matching LOC_* in bindings.glsl.
pub fn vertex_attributes() -> [(u32, vk::Format, u32); 5] {
    use std::mem::offset_of;
    [
        (0, vk::Format::R32G32B32_SFLOAT, offset_of!(Vertex, position) as u32),
        (1, vk::Format::R32G32B32_SFLOAT, offset_of!(Vertex, normal) as u32),
        (2, vk::Format::R32G32_SFLOAT, offset_of!(Vertex, uv) as u32),
        (3, vk::Format::R32G32B32_SFLOAT, offset_of!(Vertex, tangent) as u32),
        (4, vk::Format::R32G32B32_SFLOAT, offset_of!(Vertex, binormal) as u32),
    ]
}

pub const VERTEX_STRIDE: u32 = std::mem::size_of::<Vertex>() as u32;

const _: () = assert!(std::mem::size_of::<ModelCb>() == 256);
const _: () = assert!(std::mem::size_of::<GpuLight>() == 64);
const _: () = assert!(std::mem::size_of::<LightCb>() == MAX_LIGHTS * 64 + 48);
const _: () = assert!(std::mem::size_of::<MaterialPc>() == 64);
const _: () = assert!(PUNCTUAL_LIGHTS_HEADER == 112);
const _: () = assert!(std::mem::size_of::<PunctualLights>() == 112 + MAX_PUNCTUAL_LIGHTS * 64);
// std140: two vec4 rows per texture slot, the texCoord uvec4, the features' vec4s.
const _: () = assert!(std::mem::size_of::<MaterialUb>() == (2 * crate::scene::MATERIAL_TEXTURES + 1 + crate::features::PARAMS) * 16);
const _: () = assert!(std::mem::size_of::<Vertex>() == 56);
const _: () = assert!(std::mem::size_of::<VisDrawsHeader>() == 144);
const _: () = assert!(std::mem::size_of::<VisDraw>() == 176);
// visbuf.glsl reads a vertex as VERTEX_FLOATS floats with each attribute at VERTEX_*.
const _: () = assert!(std::mem::offset_of!(Vertex, normal) == 3 * 4 && std::mem::offset_of!(Vertex, uv) == 6 * 4);
const _: () = assert!(std::mem::offset_of!(Vertex, tangent) == 8 * 4 && std::mem::offset_of!(Vertex, binormal) == 11 * 4);
