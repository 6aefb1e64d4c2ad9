//! Scene data on the GPU: meshes, textures, material descriptor sets. Everything is
//! uploaded in one submission through one staging buffer.

use super::gpu;
use super::{Error, Result};
use crate::output::ColorMode;
use crate::scene::{Scene, Texture, TextureFormat, TextureUsage};
use crate::vk::{self, Buffer, DescriptorPool, DescriptorSetLayout, Device, Image, ImageDesc, Sampler, SamplerDesc, Submitter};
use ash::vk as raw;
use gpu_allocator::MemoryLocation;
use std::collections::HashMap;
use std::sync::Arc;

/// What every mesh stream (vertices, indices, colours, TEXCOORD_1) is created with beyond
/// its vertex-input use: the visibility buffer's shading pass (render/compute/visbuf.rs) reads a
/// pixel's triangle through the buffers' device addresses.
const MESH_STREAM_USAGE: raw::BufferUsageFlags = raw::BufferUsageFlags::SHADER_DEVICE_ADDRESS;

pub struct GpuMesh {
    pub vertices: Buffer,
    pub indices: Buffer,
    pub index_count: u32,
    /// glTF COLOR_0 (vertex binding 1), when the mesh has it.
    pub colors: Option<Buffer>,
    /// glTF TEXCOORD_1 (vertex binding 2), when the mesh has it.
    pub uv1: Option<Buffer>,
    /// Centre of the mesh's bounding box (model space): blended instances are sorted
    /// back to front by it.
    pub centre: glam::Vec3,
    /// What the skinning pass poses `vertices` from, for a mesh of a played scene.
    pub deform: Option<super::skin::GpuDeform>,
    /// The shadow pass's coarser levels (render/shadow/lod.rs): their indices into
    /// `vertices`, every level concatenated, and the levels (empty: the pass draws the
    /// mesh itself).
    pub shadow_indices: Option<Buffer>,
    pub shadow_lods: Vec<super::shadow::lod::ShadowLod>,
}

/// Upload statistics for `--stats`.
#[derive(Clone, Debug, Default)]
pub struct UploadStats {
    pub textures: usize,
    pub texture_bytes: u64,
    /// Bytes of texture levels the view cannot reach, left out (render/texture_levels.rs).
    pub texture_bytes_unreached: u64,
    pub mesh_bytes: u64,
    pub triangles: u64,
    /// What the upload had to change (CPU decode, downscaling), to tell the user.
    pub warnings: Vec<String>,
}

pub struct SceneResources {
    pub meshes: Vec<GpuMesh>,
    pub material_sets: Vec<raw::DescriptorSet>,
    _images: Vec<Arc<Image>>,
    _samplers: Vec<Sampler>,
    _material_ubs: Vec<Buffer>,
    _pool: DescriptorPool,
    pub stats: UploadStats,
}

fn vk_format(format: TextureFormat, usage: TextureUsage, color: ColorMode) -> raw::Format {
    let srgb = usage == TextureUsage::Color && color == ColorMode::Linear;
    match (format, srgb) {
        (TextureFormat::Rgba8, false) => raw::Format::R8G8B8A8_UNORM,
        (TextureFormat::Rgba8, true) => raw::Format::R8G8B8A8_SRGB,
        (TextureFormat::Bc1, false) => raw::Format::BC1_RGBA_UNORM_BLOCK,
        (TextureFormat::Bc1, true) => raw::Format::BC1_RGBA_SRGB_BLOCK,
        (TextureFormat::Bc3, false) => raw::Format::BC3_UNORM_BLOCK,
        (TextureFormat::Bc3, true) => raw::Format::BC3_SRGB_BLOCK,
        (TextureFormat::Bc5, _) => raw::Format::BC5_UNORM_BLOCK,
        (TextureFormat::Bc7, false) => raw::Format::BC7_UNORM_BLOCK,
        (TextureFormat::Bc7, true) => raw::Format::BC7_SRGB_BLOCK,
    }
}

/// The Vulkan sampler state of a material's sampler.
fn sampler_desc(s: &crate::scene::TextureSampler) -> SamplerDesc {
    use crate::scene::TextureWrap;
    let filter = |linear: bool| if linear { raw::Filter::LINEAR } else { raw::Filter::NEAREST };
    let wrap = |w: TextureWrap| match w {
        TextureWrap::Repeat => raw::SamplerAddressMode::REPEAT,
        TextureWrap::MirroredRepeat => raw::SamplerAddressMode::MIRRORED_REPEAT,
        TextureWrap::ClampToEdge => raw::SamplerAddressMode::CLAMP_TO_EDGE,
    };
    SamplerDesc {
        mag: filter(s.mag_linear),
        min: filter(s.min_linear),
        mipmap: if s.mipmap_linear == Some(true) { raw::SamplerMipmapMode::LINEAR } else { raw::SamplerMipmapMode::NEAREST },
        wrap_u: wrap(s.wrap_u),
        wrap_v: wrap(s.wrap_v),
        mipmaps: s.mipmap_linear.is_some(),
        min_level: 0,
    }
}

/// Staging: every byte to upload, placed first (borrowed, with its offset) and copied
/// once, straight into the mapped staging buffer (no host-side buffer in between).
#[derive(Default)]
struct Staging<'a> {
    pieces: Vec<(usize, &'a [u8])>,
    len: usize,
}

impl<'a> Staging<'a> {
    /// Places `data` at an offset aligned to 16 bytes (a multiple of every texel block size).
    fn push(&mut self, data: &'a [u8]) -> u64 {
        let offset = self.len.next_multiple_of(16);
        self.pieces.push((offset, data));
        self.len = offset + data.len();
        offset as u64
    }

    /// The host-visible buffer holding every piece at its offset.
    fn buffer(&self, device: &Arc<Device>) -> Result<Buffer> {
        let mut buffer = Buffer::new(device, "staging", self.len.max(1) as u64, raw::BufferUsageFlags::TRANSFER_SRC, MemoryLocation::CpuToGpu)?;
        for &(offset, data) in &self.pieces {
            buffer.write(offset, data)?;
        }
        Ok(buffer)
    }
}

struct PendingImage {
    image: Arc<Image>,
    /// The finest level uploaded (its sampler's minLod), and the staged levels' offsets
    /// from it on.
    first: u32,
    level_offsets: Vec<u64>,
    /// Already on the GPU (from a TextureCache): nothing to copy.
    cached: bool,
}

/// Textures kept on the GPU across scenes (`kagami batch`): a scene whose texture has
/// the same texels, size, mips and format as one uploaded before uses that image. Keyed
/// by content, so two loads of one file (or the shared defaults) match whatever their
/// names.
#[derive(Default)]
pub struct TextureCache {
    /// By the hash of the uploaded levels, the format and the first uploaded level.
    images: HashMap<(u64, raw::Format, u32), Arc<Image>>,
    /// Textures a scene took from the cache instead of uploading, over the cache's life.
    pub reused: usize,
}

impl TextureCache {
    pub fn new() -> TextureCache {
        TextureCache::default()
    }

    /// Images held.
    pub fn len(&self) -> usize {
        self.images.len()
    }

    pub fn is_empty(&self) -> bool {
        self.images.is_empty()
    }
}

/// The cache key's content part: size, level count and every byte of the levels.
fn texture_hash(w: u32, h: u32, levels: &[Vec<u8>]) -> u64 {
    // XXH3: a 64-bit hash at memory speed (FNV-1a, a byte at a time, took 7 % of a batch
    // of the conformance models). The cache lives in one process, so the hash is never
    // stored.
    let mut f = xxhash_rust::xxh3::Xxh3::new();
    f.update(&w.to_le_bytes());
    f.update(&h.to_le_bytes());
    f.update(&(levels.len() as u32).to_le_bytes());
    for l in levels {
        f.update(&(l.len() as u64).to_le_bytes());
        f.update(l);
    }
    f.digest()
}

impl SceneResources {
    /// Uploads `scene`; with `shadow_lods`, each static mesh's shadow levels too
    /// (render/shadow/lod.rs: built only for frames that draw shadow maps).
    pub fn upload(device: &Arc<Device>, submitter: &mut Submitter, scene: &Scene, material_layout: &DescriptorSetLayout, color: ColorMode, shadow_lods: bool) -> Result<SceneResources> {
        SceneResources::upload_cached(device, submitter, scene, material_layout, color, None, shadow_lods, &HashMap::new())
    }

    /// `upload`, taking textures from `cache` where it has them and adding the new ones;
    /// each texture from the level `first_levels` gives it (render/texture_levels.rs: a
    /// fixed view's bound; absent: every level).
    #[allow(clippy::too_many_arguments)] // the upload's whole context
    pub fn upload_cached(
        device: &Arc<Device>,
        submitter: &mut Submitter,
        scene: &Scene,
        material_layout: &DescriptorSetLayout,
        color: ColorMode,
        mut cache: Option<&mut TextureCache>,
        shadow_lods: bool,
        first_levels: &super::texture_levels::FirstLevels,
    ) -> Result<SceneResources> {
        let mut staging = Staging::default();
        let mut stats = UploadStats::default();
        // The shadow levels of the meshes that are not played (a posed mesh's shape
        // changes under its levels), on every core.
        let lods: Vec<(Vec<u32>, Vec<super::shadow::lod::ShadowLod>)> =
            if shadow_lods { crate::par::map(&scene.meshes, |m| if m.deform.is_none() { super::shadow::lod::shadow_lods(m) } else { Default::default() }) } else { vec![Default::default(); scene.meshes.len()] };
        let lod_offsets: Vec<Option<u64>> = lods.iter().map(|(ix, _)| (!ix.is_empty()).then(|| staging.push(bytemuck::cast_slice(ix)))).collect();

        // Meshes: vertex and index data go to device-local buffers.
        let mut mesh_offsets = Vec::new();
        let mut color_offsets = Vec::new();
        let mut uv1_offsets = Vec::new();
        // Played meshes: their rest vertices, influences and morph targets (flattened
        // target-major, kept here until the staging buffer is written).
        let mut deform_offsets = Vec::new();
        let flats: Vec<Vec<crate::scene::MorphDelta>> = scene.meshes.iter().map(|m| m.deform.as_ref().map_or(Vec::new(), |d| d.targets.iter().flatten().copied().collect())).collect();
        for (mesh, flat) in scene.meshes.iter().zip(&flats) {
            let v = staging.push(bytemuck::cast_slice(&mesh.vertices));
            let i = staging.push(bytemuck::cast_slice(&mesh.indices));
            color_offsets.push(mesh.colors.as_ref().map(|c| {
                stats.mesh_bytes += (c.len() * 16) as u64;
                staging.push(bytemuck::cast_slice(c))
            }));
            uv1_offsets.push(mesh.uv1.as_ref().map(|u| {
                stats.mesh_bytes += (u.len() * 8) as u64;
                staging.push(bytemuck::cast_slice(u))
            }));
            stats.mesh_bytes += (mesh.vertices.len() * std::mem::size_of::<crate::scene::Vertex>() + mesh.indices.len() * 4) as u64;
            stats.triangles += mesh.indices.len() as u64 / 3;
            mesh_offsets.push((v, i));
            deform_offsets.push(mesh.deform.as_ref().map(|d| {
                let sizes = [std::mem::size_of_val(d.rest.as_slice()), std::mem::size_of_val(d.influences.as_slice()), std::mem::size_of_val(flat.as_slice())];
                stats.mesh_bytes += sizes.iter().sum::<usize>() as u64;
                let rest = staging.push(bytemuck::cast_slice(&d.rest));
                let influences = (!d.influences.is_empty()).then(|| staging.push(bytemuck::cast_slice(&d.influences)));
                let targets = (!flat.is_empty()).then(|| staging.push(bytemuck::cast_slice(flat)));
                (rest, influences, targets, sizes)
            }));
        }

        // Textures: each distinct one once (materials share them through Arc), plus
        // the shared defaults for absent slots.
        let defaults: Vec<Arc<Texture>> = crate::features::SLOTS
            .iter()
            .map(|slot| Arc::new(Texture::solid(&format!("default {}", slot.label), if slot.srgb { TextureUsage::Color } else { TextureUsage::Data }, slot.default_texel)))
            .collect();
        // Textures read through an sRGB view get their generated mips averaged in linear
        // space: all of them at once, on the machine's cores.
        let mut srgb: Vec<&Arc<Texture>> = Vec::new();
        let mut seen: std::collections::HashSet<*const Texture> = std::collections::HashSet::new();
        for material in &scene.materials {
            for tex in material.textures().into_iter().flatten() {
                if vk_format(tex.format, tex.usage, color) == raw::Format::R8G8B8A8_SRGB && seen.insert(Arc::as_ptr(tex)) {
                    srgb.push(tex);
                }
            }
        }
        let relinearized: HashMap<*const Texture, Texture> =
            srgb.iter().zip(crate::par::map(&srgb, |t| t.with_linear_mips())).filter_map(|(t, l)| Some((Arc::as_ptr(t), l?))).collect();
        // Block-compressed textures the device cannot sample: decoded on the CPU, all mip
        // levels (before the staging buffer borrows the texels).
        let mut decoded: HashMap<*const Texture, Texture> = HashMap::new();
        for material in &scene.materials {
            for tex in material.textures().into_iter().flatten() {
                let format = vk_format(tex.format, tex.usage, color);
                if !device.supports_sampled(format) && tex.format != TextureFormat::Rgba8 && !decoded.contains_key(&Arc::as_ptr(tex)) {
                    let d = crate::scene::dds::decode_to_rgba8(tex).map_err(|e| Error::Unsupported(e.to_string()))?;
                    stats.warnings.push(format!("texture '{}': device cannot sample {format:?}; decoded to RGBA8 on the CPU", tex.name));
                    decoded.insert(Arc::as_ptr(tex), d);
                }
            }
        }
        let mut index_of: HashMap<*const Texture, usize> = HashMap::new();
        let mut pending: Vec<PendingImage> = Vec::new();
        let mut slot_images: Vec<[usize; crate::scene::MATERIAL_TEXTURES]> = Vec::new();
        for material in &scene.materials {
            let slots = material.textures();
            let mut ids = [0usize; crate::scene::MATERIAL_TEXTURES];
            for (k, slot) in slots.iter().enumerate() {
                let tex = slot.as_ref().unwrap_or(&defaults[k]);
                let key = Arc::as_ptr(tex);
                if let Some(&i) = index_of.get(&key) {
                    ids[k] = i;
                    continue;
                }
                // Read through an sRGB view: generated mips averaged in linear space. A
                // format the device cannot sample: its RGBA8 decode.
                let tex: &Texture = relinearized.get(&key).or_else(|| decoded.get(&key)).unwrap_or(tex);
                let format = vk_format(tex.format, tex.usage, color);
                if !device.supports_sampled(format) {
                    return Err(Error::Unsupported(format!("texture '{}': device '{}' cannot sample {format:?}", tex.name, device.info.name)));
                }
                // Larger than the device allows: start at the first mip level that fits.
                let max = device.info.max_image_dimension_2d;
                let skip = (0..tex.levels.len()).find(|&i| (tex.width >> i).max(1) <= max && (tex.height >> i).max(1) <= max);
                let Some(skip) = skip.filter(|_| !tex.levels.is_empty()) else {
                    return Err(Error::Unsupported(format!("texture '{}' is {}x{}, above the device's {max}, and has no mip level that fits", tex.name, tex.width, tex.height)));
                };
                if skip > 0 {
                    stats.warnings.push(format!("texture '{}' is {}x{}, above the device's limit {max}: downscaled to mip level {skip}", tex.name, tex.width, tex.height));
                }
                let (w, h) = ((tex.width >> skip).max(1), (tex.height >> skip).max(1));
                let levels = &tex.levels[skip..];
                // The levels the view reaches (the image keeps the whole chain; only
                // these are staged and written).
                let first = first_levels.get(&(key as usize /* texture_levels::key of the scene's texture */)).map_or(0, |&l| (l as usize).saturating_sub(skip)).min(levels.len().saturating_sub(1));
                let staged = &levels[first..];
                let cache_key = cache.as_ref().map(|_| (texture_hash(w, h, staged), format, first as u32));
                let hit = match (&cache, cache_key) {
                    (Some(c), Some(k)) => c.images.get(&k).cloned(),
                    _ => None,
                };
                index_of.insert(key, pending.len());
                ids[k] = pending.len();
                if let Some(image) = hit {
                    if let Some(c) = cache.as_mut() {
                        c.reused += 1;
                    }
                    pending.push(PendingImage { image, first: first as u32, level_offsets: Vec::new(), cached: true });
                    continue;
                }
                let image = Arc::new(Image::new(device, &tex.name, ImageDesc::texture(w, h, format, levels.len() as u32))?);
                let level_offsets = staged.iter().map(|l| staging.push(l)).collect();
                stats.textures += 1;
                stats.texture_bytes += staged.iter().map(|l| l.len() as u64).sum::<u64>();
                stats.texture_bytes_unreached += levels[..first].iter().map(|l| l.len() as u64).sum::<u64>();
                if let (Some(c), Some(k)) = (cache.as_mut(), cache_key) {
                    c.images.insert(k, image.clone());
                }
                pending.push(PendingImage { image, first: first as u32, level_offsets, cached: false });
            }
            slot_images.push(ids);
        }

        let staging_buffer = staging.buffer(device)?;
        let mut meshes = Vec::new();
        let mut deform_copies: Vec<(&Buffer, u64, u64)> = Vec::new();
        let mut deforms: Vec<Option<super::skin::GpuDeform>> = Vec::new();
        for (mesh, offsets) in scene.meshes.iter().zip(&deform_offsets) {
            let (Some(d), Some((_, influences, targets, sizes))) = (&mesh.deform, offsets) else {
                deforms.push(None);
                continue;
            };
            let usage = raw::BufferUsageFlags::STORAGE_BUFFER | raw::BufferUsageFlags::TRANSFER_DST | raw::BufferUsageFlags::SHADER_DEVICE_ADDRESS;
            let make = |what: &str, size: usize| Buffer::new(device, &format!("{} {what}", mesh.name), size as u64, usage, MemoryLocation::GpuOnly);
            deforms.push(Some(super::skin::GpuDeform {
                rest: make("rest vertices", sizes[0])?,
                influences: influences.map(|_| make("influences", sizes[1])).transpose()?,
                targets: targets.map(|_| make("morph targets", sizes[2])).transpose()?,
                vertex_count: d.rest.len() as u32,
                target_count: d.targets.len() as u32,
                joint_count: d.joint_count as u32,
            }));
        }
        for (d, offsets) in deforms.iter().zip(&deform_offsets) {
            if let (Some(d), Some((rest, influences, targets, sizes))) = (d, offsets) {
                deform_copies.push((&d.rest, *rest, sizes[0] as u64));
                if let (Some(b), Some(o)) = (&d.influences, influences) {
                    deform_copies.push((b, *o, sizes[1] as u64));
                }
                if let (Some(b), Some(o)) = (&d.targets, targets) {
                    deform_copies.push((b, *o, sizes[2] as u64));
                }
            }
        }
        let mut lod_buffers = Vec::new();
        for (k, (mesh, (ix, levels))) in scene.meshes.iter().zip(&lods).enumerate() {
            if let Some(off) = lod_offsets[k] {
                let size = (ix.len() * 4) as u64;
                let b = Buffer::new(device, &format!("{} shadow levels", mesh.name), size, raw::BufferUsageFlags::INDEX_BUFFER | raw::BufferUsageFlags::TRANSFER_DST | MESH_STREAM_USAGE, MemoryLocation::GpuOnly)?;
                stats.mesh_bytes += size;
                lod_buffers.push((Some(b), levels.clone(), Some((off, size))));
            } else {
                lod_buffers.push((None, Vec::new(), None));
            }
        }
        let lod_copies: Vec<Option<(u64, u64)>> = lod_buffers.iter().map(|l| l.2).collect();
        for ((((mesh, &(v, i)), &c), &u), (shadow_indices, shadow_lods, _)) in scene.meshes.iter().zip(&mesh_offsets).zip(&color_offsets).zip(&uv1_offsets).zip(lod_buffers) {
            let vb_size = (mesh.vertices.len() * std::mem::size_of::<crate::scene::Vertex>()) as u64;
            let ib_size = (mesh.indices.len() * 4) as u64;
            // A played mesh's vertices are written by the skinning pass too.
            let posed = if mesh.deform.is_some() { raw::BufferUsageFlags::STORAGE_BUFFER } else { raw::BufferUsageFlags::empty() };
            let vertices = Buffer::new(device, &format!("{} vertices", mesh.name), vb_size, raw::BufferUsageFlags::VERTEX_BUFFER | raw::BufferUsageFlags::TRANSFER_DST | MESH_STREAM_USAGE | posed, MemoryLocation::GpuOnly)?;
            let indices = Buffer::new(device, &format!("{} indices", mesh.name), ib_size, raw::BufferUsageFlags::INDEX_BUFFER | raw::BufferUsageFlags::TRANSFER_DST | MESH_STREAM_USAGE, MemoryLocation::GpuOnly)?;
            let cb_size = (mesh.vertices.len() * 16) as u64;
            let colors = match (c, &mesh.colors) {
                (Some(_), Some(_)) if cb_size > 0 => Some(Buffer::new(device, &format!("{} colours", mesh.name), cb_size, raw::BufferUsageFlags::VERTEX_BUFFER | raw::BufferUsageFlags::TRANSFER_DST | MESH_STREAM_USAGE, MemoryLocation::GpuOnly)?),
                _ => None,
            };
            let ub_size = (mesh.vertices.len() * 8) as u64;
            let uv1 = match (u, &mesh.uv1) {
                (Some(_), Some(_)) if ub_size > 0 => Some(Buffer::new(device, &format!("{} texcoord1", mesh.name), ub_size, raw::BufferUsageFlags::VERTEX_BUFFER | raw::BufferUsageFlags::TRANSFER_DST | MESH_STREAM_USAGE, MemoryLocation::GpuOnly)?),
                _ => None,
            };
            let (lo, hi) = mesh.vertices.iter().fold((glam::Vec3::splat(f32::INFINITY), glam::Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), v| (lo.min(v.position), hi.max(v.position)));
            let centre = if lo.x <= hi.x { (lo + hi) * 0.5 } else { glam::Vec3::ZERO };
            meshes.push((GpuMesh { vertices, indices, index_count: mesh.indices.len() as u32, colors, uv1, centre, deform: None, shadow_indices, shadow_lods }, v, i, vb_size, ib_size, c, cb_size, u, ub_size));
        }
        // Every mesh stream: written by the copies, then read as vertex input and (the
        // visibility buffer, through device addresses) by compute shaders.
        let mut streams: Vec<&Buffer> = meshes.iter().flat_map(|(m, ..)| [Some(&m.vertices), Some(&m.indices), m.colors.as_ref(), m.uv1.as_ref(), m.shadow_indices.as_ref()]).flatten().collect();
        streams.extend(deform_copies.iter().map(|&(b, ..)| b));
        let declare = |rec: &mut vk::CommandRecorder, accesses: &[vk::Access]| {
            let uses: Vec<(&Buffer, vk::Access)> = streams.iter().flat_map(|&b| accesses.iter().map(move |&a| (b, a))).collect();
            rec.access_buffers(&uses);
        };
        submitter.run(|rec| {
            declare(rec, &[vk::Access::TransferDst]);
            for (k, (m, v, i, vb, ib, c, cb, u, ub)) in meshes.iter().enumerate() {
                if let (Some(buf), Some(off)) = (&m.uv1, u) {
                    rec.copy_buffer(&staging_buffer, *off, buf, *ub);
                }
                rec.copy_buffer(&staging_buffer, *v, &m.vertices, *vb);
                rec.copy_buffer(&staging_buffer, *i, &m.indices, *ib);
                if let (Some(buf), Some((off, size))) = (&m.shadow_indices, lod_copies[k]) {
                    rec.copy_buffer(&staging_buffer, off, buf, size);
                }
                if let (Some(buf), Some(off)) = (&m.colors, c) {
                    rec.copy_buffer(&staging_buffer, *off, buf, *cb);
                }
            }
            for &(buf, off, size) in &deform_copies {
                rec.copy_buffer(&staging_buffer, off, buf, size);
            }
            for p in pending.iter().filter(|p| !p.cached) {
                rec.access_discard(&p.image, vk::Access::TransferDst);
                rec.copy_buffer_to_image_levels_from(&staging_buffer, &p.image, p.first, &p.level_offsets);
                rec.access(&p.image, vk::Access::AnyShaderSampled);
            }
            declare(rec, &[vk::Access::VertexInput, vk::Access::ComputeStorageRead]);
            Ok(())
        })?;
        drop(staging_buffer);

        // One sampler per distinct sampler state the materials use (with the first level
        // of the slot's image as its minLod).
        let mut samplers: HashMap<SamplerDesc, Sampler> = HashMap::new();
        for (ids, m) in slot_images.iter().zip(&scene.materials) {
            for (s, &id) in m.samplers.iter().zip(ids.iter()) {
                let desc = SamplerDesc { min_level: pending[id].first, ..sampler_desc(s) };
                if !samplers.contains_key(&desc) {
                    samplers.insert(desc, Sampler::new(device, desc)?);
                }
            }
        }
        let n = scene.materials.len() as u32;
        let pool = DescriptorPool::new(device, n, n * crate::scene::MATERIAL_TEXTURES as u32)?;
        let mut material_sets = Vec::new();
        let mut material_ubs = Vec::new();
        for (ids, m) in slot_images.iter().zip(&scene.materials) {
            let set = pool.allocate(material_layout)?;
            for (binding, &id) in gpu::MATERIAL_TEXTURE_BINDINGS.iter().zip(ids.iter()) {
                pool.write_sampled_image(set, *binding, &pending[id].image);
            }
            let ub = Buffer::with_data(device, &format!("{} MaterialUb", m.name), raw::BufferUsageFlags::UNIFORM_BUFFER, bytemuck::bytes_of(&gpu::MaterialUb::new(m)))?;
            pool.write_buffer(set, gpu::BINDING_MATERIAL_UB, raw::DescriptorType::UNIFORM_BUFFER, &ub, std::mem::size_of::<gpu::MaterialUb>() as u64);
            material_ubs.push(ub);
            for ((binding, s), &id) in gpu::MATERIAL_SAMPLER_BINDINGS.into_iter().zip(&m.samplers).zip(ids.iter()) {
                if let Some(sampler) = samplers.get(&SamplerDesc { min_level: pending[id].first, ..sampler_desc(s) }) {
                    pool.write_sampler(set, binding, sampler);
                }
            }
            material_sets.push(set);
        }
        drop(deform_copies);
        Ok(SceneResources {
            meshes: meshes.into_iter().zip(deforms).map(|((mut m, ..), d)| {
                m.deform = d;
                m
            }).collect(),
            material_sets,
            _images: pending.into_iter().map(|p| p.image).collect(),
            _samplers: samplers.into_values().collect(),
            _material_ubs: material_ubs,
            _pool: pool,
            stats,
        })
    }
}
