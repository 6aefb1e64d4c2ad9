//! The scene as the path tracer reads it (glsl/path_trace.comp): every mesh's vertices and
//! indices in four flat arrays, one record per instance (its transforms and where its
//! mesh starts), one per material (factors, texture indices, KHR_materials_* layers), and
//! the textures' top levels as RGBA8 words in one array that the shader filters itself.
//! Plain Rust, no Vulkan: the GPU side (path.rs) uploads these as they are.
//!
//! Why textures are read from a storage buffer and filtered in the shader: a path's hits
//! land on any material, so the shader needs every texture at once, indexed by a value
//! that differs between invocations. Vulkan offers that through descriptor indexing
//! (`shaderSampledImageArrayNonUniformIndexing`), which lavapipe (Mesa 22.3) does not
//! have, and it allows lavapipe 128 sampled images per stage. A buffer of texels has no
//! such limits and filters bit for bit alike on every device. The issue allows mip 0:
//! the reference reads level 0 (no ray cones), bilinearly (or nearest, as the
//! material's sampler says), with the sampler's wrap modes.

use super::bvh::Bvh;
use crate::scene::{
    AlphaMode, Material, Scene, Texture, TextureFormat, TextureSampler, TextureUsage, TextureWrap,
    MATERIAL_TEXTURES,
};
use glam::{Mat3, Mat4};
use std::collections::HashMap;
use std::sync::Arc;

/// PathInstance.colorBase / uv1Base of a mesh without the stream, and a material slot
/// without a texture (path_trace.comp PATH_NONE).
pub const PATH_NONE: u32 = u32::MAX;

/// PathInstance.flags: the transform mirrors (front faces wind clockwise in world space).
pub const INSTANCE_MIRRORED: u32 = 1;

/// PathMaterial.flags bits (path_trace.comp PMAT_*).
pub const PMAT_DOUBLE_SIDED: u32 = 1;
pub const PMAT_UNLIT: u32 = 2;
pub const PMAT_DIELECTRIC: u32 = 4;
pub const PMAT_CLEARCOAT: u32 = 8;
pub const PMAT_SHEEN: u32 = 16;
pub const PMAT_MASK: u32 = 32;
pub const PMAT_BLEND: u32 = 64;
pub const PMAT_NORMAL_MAP: u32 = 128;
pub const PMAT_CLEARCOAT_NORMAL: u32 = 256;
pub const PMAT_TRANSMISSION: u32 = 512;
pub const PMAT_VOLUME: u32 = 1024;

/// PathTexture.flags bits: sRGB-encoded colour (decoded before filtering, as an sRGB
/// view does); linear magnification (else nearest); the two wrap modes (2 bits each:
/// 0 repeat, 1 mirrored repeat, 2 clamp to edge).
pub const PTEX_SRGB: u32 = 1;
pub const PTEX_LINEAR: u32 = 2;
pub const PTEX_WRAP_U_SHIFT: u32 = 2;
pub const PTEX_WRAP_V_SHIFT: u32 = 4;

/// One instance (path_trace.comp PathInstance, std430, 160 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PathInstance {
    pub model_to_world: [[f32; 4]; 4],
    pub normal_to_world: [[f32; 4]; 4],
    /// First vertex of its mesh in the vertex array (in vertices).
    pub vertex_base: u32,
    /// First index of its mesh in the index array.
    pub index_base: u32,
    /// First entry of its mesh in the colour / TEXCOORD_1 arrays, or PATH_NONE.
    pub color_base: u32,
    pub uv1_base: u32,
    pub material: u32,
    pub flags: u32,
    pub pad: [u32; 2],
}

/// One material (path_trace.comp PathMaterial, std430).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PathMaterial {
    /// Base colour factor (RGBA).
    pub base_color: [f32; 4],
    /// rgb: emissive factor (times KHR_materials_emissive_strength, as loaded); a: alpha cutoff.
    pub emissive: [f32; 4],
    /// metallic factor, smoothness factor, normal scale, unused.
    pub params: [f32; 4],
    /// The material features' factors exactly as the raster's MaterialUb.params holds them
    /// (render::gpu::MaterialUb::new: Material::feature_params in the table's order), so
    /// that a feature's factors reach the path tracer with no field of their own; the
    /// shader reads them by the generated PARAM_* indices.
    pub features: [[f32; 4]; crate::features::PARAMS],
    /// Texture indices, one per slot of the table of material features (src/features.rs,
    /// Material::textures' order; PATH_NONE: none or not read), then the flags, the
    /// TEXCOORD_1 bits, and padding to a multiple of four words.
    pub textures: [u32; PMAT_WORDS],
    /// KHR_texture_transform rows per slot (identity without one), as MaterialUb
    /// (Material::uv_transform_rows).
    pub uv_transform: [[f32; 4]; 2 * MATERIAL_TEXTURES],
}

/// The slots the path tracer does not read: occlusion (it traces the occlusion the map
/// approximates) and the volume's thickness (the raster's hint of a distance the path
/// tracer measures). Their textures are not uploaded.
const PATH_UNREAD: [&str; 2] = ["occlusion", "thickness"];

/// Where PathMaterial.textures holds its flags and TEXCOORD_1 bits (path_trace.comp
/// PMAT_FLAGS_WORD, PMAT_TEXCOORD_WORD), and its length (PMAT_WORDS).
pub const PMAT_FLAGS_WORD: usize = MATERIAL_TEXTURES;
pub const PMAT_TEXCOORD_WORD: usize = MATERIAL_TEXTURES + 1;
pub const PMAT_WORDS: usize = (MATERIAL_TEXTURES + 2).div_ceil(4) * 4;
const _: () = assert!(crate::features::PARAMS > 0, "path_trace.comp sizes PathMaterial.features by MATERIAL_PARAMS = max(PARAMS, 1)");
const _: () = assert!(MATERIAL_TEXTURES <= 32, "PMAT_TEXCOORD_WORD holds one bit per slot");

/// One texture's top level in the texel array (path_trace.comp PathTexture).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PathTexture {
    /// First word (RGBA8, R in the low byte) of its texels, row-major.
    pub offset: u32,
    pub width: u32,
    pub height: u32,
    pub flags: u32,
}

/// The packed scene.
#[derive(Default)]
pub struct PathScene {
    /// 14 floats per vertex, scene::Vertex's layout.
    pub vertices: Vec<f32>,
    pub indices: Vec<u32>,
    pub colors: Vec<[f32; 4]>,
    pub uv1: Vec<[f32; 2]>,
    pub instances: Vec<PathInstance>,
    pub materials: Vec<PathMaterial>,
    pub textures: Vec<PathTexture>,
    pub texels: Vec<u32>,
    /// Whether any material is MASK or BLEND (shadow rays then test each hit's alpha;
    /// without, they stop at the first hit, the any-hit query).
    pub cutouts: bool,
    /// Whether any material is single-sided (camera and bounce rays then pass through its
    /// back faces, as the raster culls them).
    pub one_sided: bool,
    /// Whether any material is thin-walled transmissive (shadow rays then pass through
    /// it, dimmed by its transmission).
    pub thin_transmission: bool,
    /// What packing changed, for the user (textures decoded or reduced).
    pub warnings: Vec<String>,
}

/// The mat4 of `m`, column-major as GLSL reads it.
fn cols(m: Mat4) -> [[f32; 4]; 4] {
    m.to_cols_array_2d()
}

/// The inverse transpose of `m`'s upper 3×3 (normals), or the 3×3 itself when singular.
pub fn normal_matrix(m: &Mat4) -> Mat4 {
    let lin = Mat3::from_mat4(*m);
    let det = lin.determinant();
    let n = if det.abs() > f32::MIN_POSITIVE && det.is_finite() {
        lin.inverse().transpose()
    } else {
        lin
    };
    Mat4::from_mat3(n)
}

/// What the packing needs to know of the frame: whether colour textures are sRGB
/// (ColorMode::Linear; the book's colour mode reads them as UNORM), and the most texel
/// bytes one storage buffer may hold.
pub struct PackOptions {
    pub srgb_color: bool,
    pub max_texel_bytes: u64,
}

fn wrap_bits(w: TextureWrap) -> u32 {
    match w {
        TextureWrap::Repeat => 0,
        TextureWrap::MirroredRepeat => 1,
        TextureWrap::ClampToEdge => 2,
    }
}

/// A texture's level `level` as RGBA8 (block-compressed formats decoded on the CPU).
fn rgba8_level(tex: &Texture, level: usize) -> Result<(u32, u32, Vec<u8>), String> {
    let t: std::borrow::Cow<Texture> = if tex.format == TextureFormat::Rgba8 {
        std::borrow::Cow::Borrowed(tex)
    } else {
        std::borrow::Cow::Owned(crate::scene::dds::decode_to_rgba8(tex).map_err(|e| e.to_string())?)
    };
    let (w, h) = ((t.width >> level).max(1), (t.height >> level).max(1));
    let bytes = t
        .levels
        .get(level)
        .cloned()
        .ok_or_else(|| format!("texture '{}' has no level {level}", tex.name))?;
    if bytes.len() != (w * h * 4) as usize {
        return Err(format!(
            "texture '{}' level {level}: {} bytes for {w}x{h} RGBA8",
            tex.name,
            bytes.len()
        ));
    }
    Ok((w, h, bytes))
}

impl PathScene {
    /// Packs `scene` for the path tracer. The BVH's triangles name instances by their
    /// index in `scene.instances`, which `instances` keeps.
    pub fn pack(scene: &Scene, opts: &PackOptions) -> Result<PathScene, String> {
        let mut out = PathScene::default();
        // Meshes: where each starts in the flat arrays.
        let mut mesh_base = Vec::with_capacity(scene.meshes.len());
        for mesh in &scene.meshes {
            let vb = (out.vertices.len() / 14) as u32;
            let ib = out.indices.len() as u32;
            out.vertices
                .extend_from_slice(bytemuck::cast_slice(&mesh.vertices));
            out.indices.extend_from_slice(&mesh.indices);
            let cb = mesh.colors.as_ref().map_or(PATH_NONE, |c| {
                let b = out.colors.len() as u32;
                out.colors.extend_from_slice(c);
                b
            });
            let ub = mesh.uv1.as_ref().map_or(PATH_NONE, |u| {
                let b = out.uv1.len() as u32;
                out.uv1.extend(u.iter().map(|v| [v.x, v.y]));
                b
            });
            mesh_base.push((vb, ib, cb, ub));
        }
        for inst in &scene.instances {
            let (vb, ib, cb, ub) = mesh_base
                .get(inst.mesh)
                .copied()
                .unwrap_or((0, 0, PATH_NONE, PATH_NONE));
            let mirrored = Mat3::from_mat4(inst.model_to_world).determinant() < 0.0;
            out.instances.push(PathInstance {
                model_to_world: cols(inst.model_to_world),
                normal_to_world: cols(normal_matrix(&inst.model_to_world)),
                vertex_base: vb,
                index_base: ib,
                color_base: cb,
                uv1_base: ub,
                material: inst.material.min(scene.materials.len().saturating_sub(1)) as u32,
                flags: if mirrored { INSTANCE_MIRRORED } else { 0 },
                pad: [0; 2],
            });
        }
        // Textures: each (texture, sampler, colour space) once, its top level that fits.
        let mut chosen: Vec<(Arc<Texture>, TextureSampler, bool)> = Vec::new();
        let mut index_of: HashMap<(*const Texture, TextureSampler, bool), u32> = HashMap::new();
        let mut slots = Vec::with_capacity(scene.materials.len());
        for m in &scene.materials {
            let mut ids = [PATH_NONE; MATERIAL_TEXTURES];
            let all = m.textures().into_iter().enumerate().map(|(k, t)| (k, t.as_ref().map(|t| (t, m.samplers[k]))));
            for (k, tex) in all {
                let Some((tex, sampler)) = tex else { continue };
                if PATH_UNREAD.contains(&crate::features::SLOTS[k].label) {
                    continue;
                }
                let srgb = tex.usage == TextureUsage::Color && opts.srgb_color;
                let key = (Arc::as_ptr(tex), sampler, srgb);
                let id = *index_of.entry(key).or_insert_with(|| {
                    chosen.push((tex.clone(), sampler, srgb));
                    (chosen.len() - 1) as u32
                });
                ids[k] = id;
            }
            slots.push(ids);
        }
        // Level 0 of each, unless together they pass the buffer's limit: then the largest
        // drop a level at a time (warned), as the raster path's upload does for images
        // above the device's size limit.
        let mut levels = vec![0usize; chosen.len()];
        let bytes_of = |t: &Texture, l: usize| {
            4 * ((t.width >> l).max(1) as u64) * ((t.height >> l).max(1) as u64)
        };
        loop {
            let total: u64 = chosen
                .iter()
                .zip(&levels)
                .map(|((t, ..), &l)| bytes_of(t, l))
                .sum();
            if total <= opts.max_texel_bytes {
                break;
            }
            let biggest = (0..chosen.len())
                .filter(|&i| levels[i] + 1 < chosen[i].0.levels.len())
                .max_by_key(|&i| bytes_of(&chosen[i].0, levels[i]));
            let Some(i) = biggest else {
                return Err(format!("the textures' smallest levels take {total} bytes, more than the device's storage buffer range ({} bytes)", opts.max_texel_bytes));
            };
            levels[i] += 1;
        }
        for ((tex, sampler, srgb), &level) in chosen.iter().zip(&levels) {
            let (w, h, bytes) = rgba8_level(tex, level)?;
            if level > 0 {
                out.warnings.push(format!("path tracer: texture '{}' ({}x{}) read at level {level} ({w}x{h}): the textures' top levels exceed the device's storage buffer range", tex.name, tex.width, tex.height));
            }
            let mut flags = if *srgb { PTEX_SRGB } else { 0 };
            if sampler.mag_linear {
                flags |= PTEX_LINEAR;
            }
            flags |= wrap_bits(sampler.wrap_u) << PTEX_WRAP_U_SHIFT
                | wrap_bits(sampler.wrap_v) << PTEX_WRAP_V_SHIFT;
            out.textures.push(PathTexture {
                offset: out.texels.len() as u32,
                width: w,
                height: h,
                flags,
            });
            out.texels.extend(
                bytes
                    .chunks_exact(4)
                    .map(|p| u32::from_le_bytes([p[0], p[1], p[2], p[3]])),
            );
        }
        for (m, ids) in scene.materials.iter().zip(&slots) {
            out.cutouts |= m.alpha_mode != AlphaMode::Opaque;
            out.one_sided |= !m.double_sided;
            out.thin_transmission |= m.transmission.factor > 0.0 && m.transmission.volume.is_none();
            out.materials.push(material(m, ids));
        }
        Ok(out)
    }

    /// Bytes of everything packed (what the upload copies, beside the BVH).
    pub fn bytes(&self) -> usize {
        self.vertices.len() * 4
            + self.indices.len() * 4
            + self.colors.len() * 16
            + self.uv1.len() * 8
            + self.instances.len() * std::mem::size_of::<PathInstance>()
            + self.materials.len() * std::mem::size_of::<PathMaterial>()
            + self.textures.len() * 16
            + self.texels.len() * 4
    }
}

fn material(m: &Material, ids: &[u32; MATERIAL_TEXTURES]) -> PathMaterial {
    let mut flags = 0;
    if m.double_sided {
        flags |= PMAT_DOUBLE_SIDED;
    }
    if m.unlit {
        flags |= PMAT_UNLIT;
    }
    if m.has_dielectric_params() {
        flags |= PMAT_DIELECTRIC;
    }
    if m.has_clearcoat() {
        flags |= PMAT_CLEARCOAT;
        if m.clearcoat_normal.is_some() {
            flags |= PMAT_CLEARCOAT_NORMAL;
        }
    }
    if m.has_sheen() {
        flags |= PMAT_SHEEN;
    }
    if m.normal.is_some() {
        flags |= PMAT_NORMAL_MAP;
    }
    let t = &m.transmission;
    if t.factor > 0.0 {
        flags |= PMAT_TRANSMISSION;
        if t.volume.is_some() {
            flags |= PMAT_VOLUME;
        }
    }
    let cutoff = match m.alpha_mode {
        AlphaMode::Mask { cutoff } => {
            flags |= PMAT_MASK;
            cutoff
        }
        AlphaMode::Blend => {
            flags |= PMAT_BLEND;
            0.0
        }
        AlphaMode::Opaque => 0.0,
    };
    let mut textures = [0u32; PMAT_WORDS];
    textures[..MATERIAL_TEXTURES].copy_from_slice(ids);
    textures[PMAT_FLAGS_WORD] = flags;
    textures[PMAT_TEXCOORD_WORD] = m.texcoord1_bits();
    PathMaterial {
        base_color: m.albedo_factor,
        emissive: [
            m.emissive_factor[0],
            m.emissive_factor[1],
            m.emissive_factor[2],
            cutoff,
        ],
        params: [m.metallic_factor, m.smoothness_factor, m.normal_scale, 0.0],
        features: m.packed_params(),
        textures,
        uv_transform: m.uv_transform_rows(),
    }
}

/// Whether every instance of the BVH is one the packing recorded (a check for callers).
pub fn covers(bvh: &Bvh, packed: &PathScene) -> bool {
    bvh.triangles
        .iter()
        .all(|t| (t.instance as usize) < packed.instances.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_have_the_shader_layouts_sizes() {
        // std430: PathInstance two mat4 + 8 words; PathMaterial 3 + PARAMS vec4, PMAT_WORDS words,
        // two vec4 per slot (path_trace.comp's PathMaterial, field for field).
        assert_eq!(std::mem::size_of::<PathInstance>(), 160);
        assert_eq!(std::mem::size_of::<PathMaterial>(), (3 + crate::features::PARAMS) * 16 + 4 * PMAT_WORDS + 2 * MATERIAL_TEXTURES * 16);
        assert_eq!(PMAT_WORDS % 4, 0, "the uv rows that follow are vec4-aligned");
        assert_eq!(std::mem::size_of::<PathTexture>(), 16);
    }
}
