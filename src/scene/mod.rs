//! Scene description: meshes, materials, textures, camera, lights. No Vulkan here.

pub mod builtin;
pub mod convert;
pub mod dds;
pub mod env;
pub mod env_sun;
pub mod gltf;
pub mod ktx2_texture;
pub mod load;
pub mod presets;
pub mod texture_cache;
pub mod tkm;
mod deform;
mod material_features;
mod texture;
pub use deform::{cofactor, Influence, MeshDeform, MeshPose, MorphDelta};

pub use texture::*;

use glam::{Mat4, Vec2, Vec3};
use std::path::PathBuf;
use std::sync::Arc;

/// Errors raised while building or loading a scene.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read.
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    /// A file was read but its content is not valid.
    #[error("{path}: {msg}")]
    Invalid { path: PathBuf, msg: String },
    /// A scene name or parameter the renderer does not know.
    #[error("{0}")]
    Unknown(String),
}

pub type Result<V, E = Error> = std::result::Result<V, E>;

/// One vertex as the shaders read it (see `glsl/include/bindings.glsl`, vertex inputs).
/// Tangent and binormal follow the book's convention: built per triangle from positions
/// and UVs, summed per vertex and normalized.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub position: Vec3,
    pub normal: Vec3,
    pub uv: Vec2,
    pub tangent: Vec3,
    pub binormal: Vec3,
}

/// Triangle list, indexed.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub name: String,
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
    /// glTF COLOR_0, linear RGBA per vertex (RGB read as A = 1), multiplying the base
    /// colour; a separate vertex stream, bound only by pipelines of meshes that have it.
    pub colors: Option<Vec<[f32; 4]>>,
    /// glTF TEXCOORD_1, for textures whose texCoord is 1; a separate vertex stream too.
    pub uv1: Option<Vec<Vec2>>,
    /// What poses the vertices each frame when the scene is played (`view`, `--skinning
    /// gpu`): its rest vertices, skin influences and morph targets (render/skin.rs).
    pub deform: Option<Arc<MeshDeform>>,
}


/// A material in the book's convention: t0 albedo, t1 tangent-space normal map,
/// t2 metallic-smooth map (R metallic, A smoothness), plus what glTF adds and the
/// corrected model shades: t3 occlusion (R) and t4 emissive. Absent textures use the
/// renderer's shared defaults (white, flat normal, white, white, white). Factors multiply
/// the texture values, so without a texture the factor is the value. The book's models
/// have all factors 1 and no emission; a book material without a metallic-smooth map is
/// metallic 0, smoothness 0, which `Material::default()`'s factors give.
#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    pub albedo: Option<Arc<Texture>>,
    pub normal: Option<Arc<Texture>>,
    pub metallic_smooth: Option<Arc<Texture>>,
    pub albedo_factor: [f32; 4],
    pub metallic_factor: f32,
    pub smoothness_factor: f32,
    /// glTF normalTexture.scale: multiplies the map's x and y.
    pub normal_scale: f32,
    /// Ambient occlusion in R (glTF occlusionTexture), blended in by `occlusion_strength`.
    pub occlusion: Option<Arc<Texture>>,
    pub occlusion_strength: f32,
    /// Emitted radiance: texture (colour) times factor; the factor is 0 unless the file says.
    pub emissive: Option<Arc<Texture>>,
    pub emissive_factor: [f32; 3],
    /// KHR_materials_clearcoat's textures: intensity (R), roughness (G), normal.
    pub clearcoat: Option<Arc<Texture>>,
    pub clearcoat_roughness: Option<Arc<Texture>>,
    pub clearcoat_normal: Option<Arc<Texture>>,
    /// KHR_materials_clearcoat's factors: intensity (0: no coat), roughness, and the coat
    /// normal map's scale.
    pub clearcoat_factor: f32,
    pub clearcoat_roughness_factor: f32,
    pub clearcoat_normal_scale: f32,
    /// KHR_materials_sheen: colour (sRGB RGB) and roughness (A) textures and factors; a
    /// black colour factor is no sheen.
    pub sheen_color: Option<Arc<Texture>>,
    pub sheen_roughness: Option<Arc<Texture>>,
    pub sheen_color_factor: [f32; 3],
    pub sheen_roughness_factor: f32,
    /// The samplers of albedo, normal, metallic-smooth, occlusion, emissive and the three
    /// clearcoat textures, in MATERIAL_TEXTURES order (glTF gives each texture its own; the
    /// book has one, s0, for all).
    pub samplers: [TextureSampler; MATERIAL_TEXTURES],
    /// glTF doubleSided: back faces drawn, shaded with the normal flipped.
    pub double_sided: bool,
    /// glTF alphaMode (the base colour's alpha: factor × texture × vertex colour).
    pub alpha_mode: AlphaMode,
    /// KHR_materials_unlit: the base colour is the radiance; no light, no BRDF.
    pub unlit: bool,
    /// Each texture's UV set (glTF texCoord, 0 or 1), in `samplers`' order.
    pub tex_coords: [u32; MATERIAL_TEXTURES],
    /// Each texture's KHR_texture_transform as the two rows of a 2×3 matrix applied to
    /// (u, v, 1); `None`: the UVs as they are.
    pub uv_transforms: [Option<[[f32; 3]; 2]>; MATERIAL_TEXTURES],
    /// KHR_materials_ior (1.5 without it): the dielectric's f0 = ((ior − 1)/(ior + 1))².
    pub ior: f32,
    /// KHR_materials_specular's specularColorFactor and specularFactor (white and 1
    /// without it): f0 scaled by the colour, f0 and f90 by the weight.
    pub specular_color: [f32; 3],
    pub specular_weight: f32,
    /// KHR_materials_transmission's texture (R, times the factor) and KHR_materials_volume's
    /// thickness texture (G, times its factor), slots "transmission" and "thickness".
    pub transmission_map: Option<Arc<Texture>>,
    pub thickness_map: Option<Arc<Texture>>,
    /// KHR_materials_transmission, _volume and _dispersion: the transmission factor (0:
    /// none) and the volume (None: thin-walled).
    pub transmission: Transmission,
    /// KHR_materials_anisotropy: its texture (RG direction in tangent space, B strength),
    /// strength (0: none) and the direction's rotation from the tangent (radians,
    /// counter-clockwise).
    pub anisotropy_map: Option<Arc<Texture>>,
    pub anisotropy_strength: f32,
    pub anisotropy_rotation: f32,
    /// KHR_materials_iridescence: its textures (factor in R; the thickness in G, between
    /// the minimum and maximum) and factors.
    pub iridescence_map: Option<Arc<Texture>>,
    pub iridescence_thickness_map: Option<Arc<Texture>>,
    pub iridescence: Iridescence,
    /// KHR_materials_diffuse_transmission: its textures (the factor in A; the colour in
    /// sRGB RGB) and factors.
    pub diffuse_transmission_map: Option<Arc<Texture>>,
    pub diffuse_transmission_color_map: Option<Arc<Texture>>,
    pub diffuse_transmission: DiffuseTransmission,
}

/// KHR_materials_diffuse_transmission's factors: the share of the dielectric's diffuse
/// lobe that leaves through the back (0: none) and the colour it takes on the way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiffuseTransmission {
    pub factor: f32,
    pub color: [f32; 3],
}

impl Default for DiffuseTransmission {
    /// The extension's defaults: none, white.
    fn default() -> DiffuseTransmission {
        DiffuseTransmission { factor: 0.0, color: [1.0; 3] }
    }
}

/// KHR_materials_iridescence's factors: the film's weight (0: none), IOR and thickness
/// range in nanometres (without a thickness texture, the maximum).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iridescence {
    pub factor: f32,
    pub ior: f32,
    pub thickness_min: f32,
    pub thickness_max: f32,
}

impl Default for Iridescence {
    /// The extension's defaults: no film, IOR 1.3, 100 to 400 nm.
    fn default() -> Iridescence {
        Iridescence { factor: 0.0, ior: 1.3, thickness_min: 100.0, thickness_max: 400.0 }
    }
}

/// KHR_materials_transmission's factor, KHR_materials_volume's medium,
/// KHR_materials_dispersion's spread.
#[derive(Clone, Debug, Default)]
pub struct Transmission {
    pub factor: f32,
    pub volume: Option<Volume>,
    /// KHR_materials_dispersion: 20 / Abbe number (0: none), the spread of the IOR over
    /// the visible range (the raster's per-channel IORs; the path tracer ignores it).
    pub dispersion: f32,
}

/// KHR_materials_volume: the medium behind a transmissive surface (the mesh's inside),
/// its light falling as attenuation_color^(distance / attenuation_distance) (Beer–Lambert).
/// thickness_factor is the raster's hint of the mesh's thickness (a path tracer measures
/// the distance itself).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Volume {
    pub thickness_factor: f32,
    pub attenuation_distance: f32,
    pub attenuation_color: [f32; 3],
}

impl Material {
    /// The texture slots, in the order of the material descriptor set's texture bindings
    /// (TEX_* in bindings.glsl: albedo, normal, metallic-smooth, occlusion, emissive,
    /// clearcoat, its roughness and normal, sheen colour and roughness, transmission, thickness, anisotropy, iridescence and its thickness, diffuse
    /// transmission and its colour).
    pub fn textures(&self) -> [&Option<Arc<Texture>>; MATERIAL_TEXTURES] {
        [
            &self.albedo,
            &self.normal,
            &self.metallic_smooth,
            &self.occlusion,
            &self.emissive,
            &self.clearcoat,
            &self.clearcoat_roughness,
            &self.clearcoat_normal,
            &self.sheen_color,
            &self.sheen_roughness,
            &self.transmission_map,
            &self.thickness_map,
            &self.anisotropy_map,
            &self.iridescence_map,
            &self.iridescence_thickness_map,
            &self.diffuse_transmission_map,
            &self.diffuse_transmission_color_map,
        ]
    }

    /// Each slot's KHR_texture_transform as two rows (identity without one), as MaterialUb
    /// and PathMaterial hold them.
    pub fn uv_transform_rows(&self) -> [[f32; 4]; 2 * MATERIAL_TEXTURES] {
        let mut out = [[0.0; 4]; 2 * MATERIAL_TEXTURES];
        for (k, t) in self.uv_transforms.iter().enumerate().take(MATERIAL_TEXTURES) {
            let rows = t.unwrap_or([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
            out[2 * k] = [rows[0][0], rows[0][1], rows[0][2], 0.0];
            out[2 * k + 1] = [rows[1][0], rows[1][1], rows[1][2], 0.0];
        }
        out
    }

    /// One bit per slot whose texture reads TEXCOORD_1 (MaterialUb.tex_coord, PathMaterial).
    pub fn texcoord1_bits(&self) -> u32 {
        self.tex_coords.iter().take(32).enumerate().filter(|&(_, &c)| c == 1).fold(0, |acc, (k, _)| acc | (1 << k))
    }

}

/// KHR_texture_transform's matrix, translation × rotation × scale, as two rows acting on
/// (u, v, 1): (cos·sx, sin·sy, ox) and (−sin·sx, cos·sy, oy). The extension's README
/// lists the rotation as mat3(cos, sin, 0, −sin, cos, 0, 0, 0, 1), and these are those
/// numbers read as rows: the Khronos TextureTransformTest model confirms this direction
/// (its arrows point at the green "correct" markers; with the listing read column-major,
/// as GLSL would, they point at the red "rotated the opposite way" ones).
pub fn uv_transform_rows(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> [[f32; 3]; 2] {
    let (s, c) = rotation.sin_cos();
    [[c * scale[0], s * scale[1], offset[0]], [-s * scale[0], c * scale[1], offset[1]]]
}

/// Texture slots of a material: albedo, normal, metallic-smooth, occlusion, emissive,
/// clearcoat, clearcoat roughness, clearcoat normal, sheen colour, sheen roughness
/// (bindings.glsl TEX_*).
pub const MATERIAL_TEXTURES: usize = crate::features::SLOTS.len();

/// glTF's alphaMode.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum AlphaMode {
    /// Alpha ignored, fully opaque.
    #[default]
    Opaque,
    /// Opaque where alpha >= the cutoff, not drawn elsewhere.
    Mask { cutoff: f32 },
    /// Composited over what is behind (premultiplied "over", after the opaque geometry,
    /// back to front).
    Blend,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            name: String::new(),
            albedo: None,
            normal: None,
            metallic_smooth: None,
            albedo_factor: [1.0; 4],
            // No metallic-smooth map: a rough dielectric (the book's black default map).
            metallic_factor: 0.0,
            smoothness_factor: 0.0,
            normal_scale: 1.0,
            occlusion: None,
            occlusion_strength: 1.0,
            emissive: None,
            emissive_factor: [0.0; 3],
            clearcoat: None,
            clearcoat_roughness: None,
            clearcoat_normal: None,
            clearcoat_factor: 0.0,
            clearcoat_roughness_factor: 0.0,
            clearcoat_normal_scale: 1.0,
            sheen_color: None,
            sheen_roughness: None,
            sheen_color_factor: [0.0; 3],
            sheen_roughness_factor: 0.0,
            samplers: [TextureSampler::default(); MATERIAL_TEXTURES],
            double_sided: false,
            alpha_mode: AlphaMode::Opaque,
            unlit: false,
            tex_coords: [0; MATERIAL_TEXTURES],
            uv_transforms: [None; MATERIAL_TEXTURES],
            ior: 1.5,
            specular_color: [1.0; 3],
            specular_weight: 1.0,
            transmission_map: None,
            thickness_map: None,
            transmission: Transmission::default(),
            anisotropy_map: None,
            anisotropy_strength: 0.0,
            anisotropy_rotation: 0.0,
            iridescence_map: None,
            iridescence_thickness_map: None,
            iridescence: Iridescence::default(),
            diffuse_transmission_map: None,
            diffuse_transmission_color_map: None,
            diffuse_transmission: DiffuseTransmission::default(),
        }
    }
}

/// One mesh drawn with one material and a model-to-world transform.
#[derive(Clone, Debug)]
pub struct Instance {
    pub mesh: usize,
    pub material: usize,
    pub model_to_world: Mat4,
}

/// What kind of light (KHR_lights_punctual's types).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// The book's lights and glTF's directional: `color` is the illuminance scale (lux).
    Directional,
    /// At `position`, shining in all directions; `color` is the intensity (candela).
    Point,
    /// At `position`, shining along `direction`, full within `inner_cone` radians of it
    /// and falling smoothly to zero at `outer_cone`; `color` is the intensity (candela).
    Spot { inner_cone: f32, outer_cone: f32 },
}

/// A light. `direction` points from the light into the scene, as in the book
/// (directional and spot lights); `position` places point and spot lights; `range`
/// (point, spot) is where KHR_lights_punctual's falloff reaches zero, `None` for the
/// inverse square law alone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    pub direction: Vec3,
    pub color: Vec3,
    pub position: Vec3,
    pub range: Option<f32>,
    /// Whether the light casts shadows (where the frame has shadow maps: `--shadows`);
    /// `shadows=off` in `--light` and a scenario light's `"shadows": false` clear it.
    pub shadows: bool,
}

impl Light {
    /// A directional light, the book's kind.
    pub fn directional(direction: Vec3, color: Vec3) -> Light {
        Light { kind: LightKind::Directional, direction, color, position: Vec3::ZERO, range: None, shadows: true }
    }

    /// Whether the light has a position (point, spot): its light falls off with distance.
    pub fn is_punctual(&self) -> bool {
        !matches!(self.kind, LightKind::Directional)
    }
}

/// A pinhole camera, right-handed, looking from `eye` to `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    /// Vertical field of view in degrees.
    pub fov_y_deg: f32,
    pub near: f32,
    pub far: f32,
}

impl Camera {
    pub fn world_to_view(&self) -> Mat4 {
        Mat4::look_at_rh(self.eye, self.target, self.up)
    }

    /// View to Vulkan clip space (depth 0..1, +Y of the image at the top).
    pub fn view_to_clip(&self, aspect: f32) -> Mat4 {
        let mut m = Mat4::perspective_rh(self.fov_y_deg.to_radians(), aspect, self.near, self.far);
        // Vulkan's framebuffer Y points down; flip so that world +Y is the image's top.
        m.y_axis.y = -m.y_axis.y;
        m
    }
}

/// Everything needed to draw a frame.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    pub instances: Vec<Instance>,
    pub camera: Camera,
    pub lights: Vec<Light>,
    pub ambient: Vec3,
    /// The HDR environment that lights the scene (None: the constant ambient alone).
    pub environment: Option<env::SceneEnvironment>,
    /// The file's animations, when it was loaded to be played (`view`, `--skinning gpu`).
    pub animation: Option<Arc<gltf::Animator>>,
    /// The deformed meshes' pose this frame (what the skinning pass applies); empty: the
    /// vertices stay as uploaded.
    pub poses: Vec<MeshPose>,
}

impl Scene {
    /// Whether any light is a point or spot light (the light loop then needs the shaded
    /// point's position; specialized pipelines without them compile none of it).
    pub fn has_punctual_lights(&self) -> bool {
        self.lights.iter().any(Light::is_punctual)
    }

    /// Poses a played scene (`animation`) at `time`: its instances' transforms, and the
    /// meshes the skinning pass poses (render/skin.rs). Nothing without an animation.
    pub fn play(&mut self, time: f32) -> Result<()> {
        let Some(animator) = self.animation.clone() else { return Ok(()) };
        let posed = animator.pose(time)?;
        for (inst, m) in self.instances.iter_mut().zip(posed.instances) {
            inst.model_to_world = m;
        }
        self.poses = posed.meshes;
        Ok(())
    }
}

/// An image decoder's error in a user's words: the decoder's own text where it is plain,
/// a plain sentence where it would print its internal structures (the png crate writes
/// `ChunkType { type: …, critical: true, … }` for a damaged chunk).
pub fn image_error_words(e: &image::ImageError) -> String {
    let text = e.to_string();
    if text.contains('{') {
        let format = match e {
            image::ImageError::Decoding(d) => format!("{:?}", d.format_hint()),
            _ => String::new(),
        };
        let format = format.trim_start_matches("Exact(").trim_end_matches(')').to_ascii_uppercase();
        let format = if format.is_empty() || format.contains("UNKNOWN") { "image".to_string() } else { format };
        format!("the {format} data is damaged (a chunk or block of it does not parse)")
    } else {
        text
    }
}

#[cfg(test)]
mod image_error_tests {
    #[test]
    fn a_damaged_png_chunk_is_described_without_the_decoders_structs() {
        let mut png = Vec::new();
        image::RgbaImage::new(8, 8).write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
        // The first chunk after IHDR is IDAT; damage its type.
        let at = png.windows(4).position(|w| w == b"IDAT").unwrap();
        png[at + 3] ^= 0xff;
        let e = image::load_from_memory(&png).unwrap_err();
        assert!(e.to_string().contains("ChunkType"), "the decoder's words changed: {e}");
        let words = super::image_error_words(&e);
        assert!(!words.contains('{') && words.contains("PNG data is damaged"), "{words}");
    }
}
