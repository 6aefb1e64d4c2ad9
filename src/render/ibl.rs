//! Image-based light on the GPU. From an equirectangular HDR environment, compute
//! shaders make (one submission, every barrier derived by the pass structure):
//!
//! 1. the source cube map (RGBA16F, face size from the source, full mip chain by blits);
//! 2. the GGX-prefiltered cube (`levels` mips, roughness = mip / (levels - 1)), by
//!    importance sampling with PDF-based source-mip selection;
//! 3. the 9 spherical-harmonic coefficients of the radiance, reduced in a fixed order;
//! 4. once per device, the split-sum DFG table (N.V x roughness, height-correlated Smith).
//!
//! All of it is deterministic (Hammersley points, fixed reduction order), and the
//! results are cached on disk keyed by the image's content hash, the parameters, the
//! shaders' SPIR-V and the device (`--ibl-cache`), so a second render of the same
//! environment uploads them instead (the cache: ibl_cache.rs). A scene without an environment binds a 1x1 black
//! stand-in (its pipelines are specialized with HAS_ENV false and read none of it).

use super::graph::{Frame, Use};
use super::{gpu, Error, Result};
use super::ibl_cache::{cache_key, read_cache, write_cache};
pub use super::ibl_cache::{cache_dir, default_cache_dir, set_cache_dir};
use crate::scene::env::{EnvImage, EnvTransform};
use crate::vk::{
    self, Access, Buffer, ComputePipeline, DescriptorPool, DescriptorSetLayout, Device, Image, ImageDesc, LayoutBinding, PipelineLayout,
    Sampler, SamplerDesc, ShaderModule, SpecConstants, Submitter, TimestampPool,
};
use ash::vk as raw;
use gpu_allocator::MemoryLocation;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// The cube maps' format: RGBA16F holds radiance to 65504 (scene/env.rs clamps there)
/// with 11 significant bits, half the memory of RGBA32F.
pub const CUBE_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;
/// The source equirectangular image on the GPU: fp32, exactly the loaded values (the
/// reference integrates these).
pub const EQUIRECT_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;
/// The DFG table: fp32, so that its interpolation, not its storage, bounds its error.
pub const DFG_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;
/// Workgroup side of the 2D precompute shaders (local_size in ibl_*.comp).
const GROUP: u32 = 8;
/// Largest source cube face: 1024 texels (6 faces x 8 MB at RGBA16F with mips), enough
/// for a 4k equirectangular image (face = width / 4).
const MAX_SOURCE_FACE: u32 = 1024;
/// Clamped-cosine convolution of SH band l (Ramamoorthi & Hanrahan 2001, eq. 8):
/// A_0 = pi, A_1 = 2 pi / 3, A_2 = pi / 4; irradiance E = sum A_l L_lm Y_lm.
pub const SH_BAND_FACTOR: [f64; 3] = [std::f64::consts::PI, 2.0 * std::f64::consts::PI / 3.0, std::f64::consts::PI / 4.0];
/// Band of each of the 9 coefficients (order Y00, Y1-1, Y10, Y11, Y2-2, Y2-1, Y20, Y21, Y22).
pub const SH_BAND: [usize; 9] = [0, 1, 1, 1, 2, 2, 2, 2, 2];

/// Largest `--ibl-size`: a 1024² prefiltered cube is 6·1024²·8 bytes·4/3 (its mips) =
/// 67 MB on the device and in the cache file, and minutes of prefiltering on a CPU driver;
/// a mirror-like reflection of a 1k environment needs no more (its source face is 256²).
pub const MAX_PREFILTER_FACE: u32 = 1024;

/// Bytes of a prefiltered cube of face `size` with its full mip chain (RGBA16F).
pub fn prefiltered_bytes(size: u32) -> u64 {
    6 * size as u64 * size as u64 * 8 * 4 / 3
}

/// Precompute parameters (`--ibl-size`, `--ibl-levels`, `--ibl-samples`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IblParams {
    /// Face size of the prefiltered cube's mip 0 (0: the source face size, at most 256).
    pub size: u32,
    /// Mips of the prefiltered cube (roughness 0, 1/(levels-1), ..., 1).
    pub levels: u32,
    /// Importance samples per prefiltered texel.
    pub samples: u32,
    /// Added to the PDF-based source lod (Karis 2013 uses +1; kagami 0, which measured
    /// closer to the lobe integral).
    pub mip_bias: f32,
    /// Nodes per side of the DFG table and samples per node.
    pub dfg_size: u32,
    pub dfg_samples: u32,
}

impl Default for IblParams {
    fn default() -> IblParams {
        // 5 levels of 256^2 (Filament's and Vulkan-glTF-PBR's usual set-up) at 1024
        // samples, with PDF-based mip selection and no extra bias: against the exact lobe
        // integral (tests/ibl.rs, studio environment, lavapipe) the worst relative error
        // per level (roughness 0.25 .. 1) is 0.006 0.007 0.010 0.023; Karis' +1 bias gives
        // 0.027 0.029 0.038 0.080 (a blurrier read than the lobe), and 256 samples without
        // it 0.033 0.031 0.037 0.082. The DFG table: 128^2 nodes of 1024 VNDF samples.
        IblParams { size: 0, levels: 5, samples: 1024, mip_bias: 0.0, dfg_size: 128, dfg_samples: 1024 }
    }
}

/// Largest prefiltered face when IblParams::size is 0.
const AUTO_PREFILTER_FACE: u32 = 256;

/// IblCb of ibl.glsl: std140, 14 vec4-sized members.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct IblCb {
    pub sh: [[f32; 4]; 9],
    pub to_env: [[f32; 4]; 3],
    pub params: [f32; 4],
    pub sampling: [u32; 4],
}

const _: () = assert!(std::mem::size_of::<IblCb>() == 14 * 16);

/// What the precompute did, for `--stats` and the report.
#[derive(Clone, Debug, Default)]
pub struct IblStats {
    /// Wall time of loading the results (upload on a cache hit, the GPU work otherwise).
    pub precompute_ms: f64,
    /// GPU time of the environment's precompute submission (timestamps), when it ran.
    pub gpu_ms: Option<f64>,
    /// GPU time of the DFG table, when it was made.
    pub dfg_gpu_ms: Option<f64>,
    /// "hit", "miss" (computed and written), "off" (--ibl-cache none) or "none" (no environment).
    pub cache: &'static str,
    pub dfg_cache: &'static str,
    pub source_face: u32,
    pub prefiltered_face: u32,
    pub levels: u32,
    pub samples: u32,
}

/// The environment's set layout (SET_ENV), shared by every scene pipeline layout.
pub fn env_set_layout(device: &Arc<Device>) -> Result<DescriptorSetLayout> {
    let st = raw::ShaderStageFlags::FRAGMENT | raw::ShaderStageFlags::COMPUTE;
    let combined = |binding| LayoutBinding { binding, ty: raw::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: st };
    Ok(DescriptorSetLayout::new(
        device,
        &[
            LayoutBinding { binding: gpu::BINDING_IBL_CB, ty: raw::DescriptorType::UNIFORM_BUFFER, stages: st },
            combined(gpu::BINDING_PREFILTERED),
            combined(gpu::BINDING_DFG),
            combined(gpu::BINDING_ENV_MAP),
        ],
    )?)
}

/// The environment as the scene passes read it.
pub struct GpuEnvironment {
    /// The unfiltered source (background, `--ibl reference`).
    pub equirect: Image,
    /// The GGX-prefiltered cube.
    pub prefiltered: Image,
    /// The split-sum DFG table.
    pub dfg: Image,
    /// Raw SH coefficients of the radiance, L_lm (before the cosine convolution).
    pub sh: [[f32; 3]; 9],
    pub present: bool,
    ibl_cb: Buffer,
    transform: EnvTransform,
    levels: u32,
    dfg_size: u32,
    _samplers: [Sampler; 2],
    _pool: DescriptorPool,
    pub set: raw::DescriptorSet,
    pub stats: IblStats,
}

fn shader(device: &Arc<Device>, name: &str) -> Result<ShaderModule> {
    let spv = crate::shaders::get(name).ok_or_else(|| Error::MissingShader(name.into()))?;
    Ok(ShaderModule::new(device, name, spv)?)
}

/// The layouts of the precompute's shaders. Each set layout has exactly the bindings its
/// shaders use (a set must be completely written before use; lavapipe reads every
/// binding of a bound set): 0 a combined image sampler (the input), 1 a storage image (the
/// output), 2 a storage buffer (the SH sums).
struct Precompute {
    device: Arc<Device>,
    /// Input and output image: ibl_cube, ibl_prefilter.
    filter: (DescriptorSetLayout, PipelineLayout),
    /// Output image only: ibl_dfg.
    table: (DescriptorSetLayout, PipelineLayout),
    /// Input image and output buffer: ibl_sh.
    reduce: (DescriptorSetLayout, PipelineLayout),
}

/// Push constant bytes of the precompute layouts (the largest: ibl_prefilter's 6 words).
const PRECOMPUTE_PUSH_BYTES: u32 = 32;

impl Precompute {
    fn new(device: &Arc<Device>) -> Result<Precompute> {
        let cs = raw::ShaderStageFlags::COMPUTE;
        let input = LayoutBinding { binding: 0, ty: raw::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: cs };
        let output = LayoutBinding { binding: 1, ty: raw::DescriptorType::STORAGE_IMAGE, stages: cs };
        let buffer = LayoutBinding { binding: 2, ty: raw::DescriptorType::STORAGE_BUFFER, stages: cs };
        let make = |bindings: &[LayoutBinding]| -> Result<(DescriptorSetLayout, PipelineLayout)> {
            let set = DescriptorSetLayout::new(device, bindings)?;
            let layout = PipelineLayout::new(device, &[&set], PRECOMPUTE_PUSH_BYTES, cs)?;
            Ok((set, layout))
        };
        Ok(Precompute { device: device.clone(), filter: make(&[input, output])?, table: make(&[output])?, reduce: make(&[input, buffer])? })
    }

    fn pipeline(&self, name: &str, layout: &PipelineLayout) -> Result<ComputePipeline> {
        let m = shader(&self.device, name)?;
        Ok(ComputePipeline::new(&self.device, &m, &SpecConstants::default(), layout)?)
    }
}

fn push_words(words: &[u32]) -> Vec<u8> {
    let mut v: Vec<u8> = words.iter().flat_map(|w| w.to_ne_bytes()).collect();
    v.resize(PRECOMPUTE_PUSH_BYTES as usize, 0);
    v
}

/// Bytes of mips 0..levels of a cube of `face` texels at `texel` bytes, and each mip's offset.
fn cube_layout(face: u32, levels: u32, texel: u64) -> (u64, Vec<u64>) {
    let mut offsets = Vec::new();
    let mut total = 0u64;
    for l in 0..levels {
        offsets.push(total);
        let s = (face >> l).max(1) as u64;
        total += 6 * s * s * texel;
    }
    (total, offsets)
}

/// Records the upload of `data` (tightly packed mips at `offsets`) into `image`, leaving it
/// sampled by fragment and compute shaders. Returns the staging buffer to keep alive.
fn upload(rec: &mut vk::CommandRecorder, device: &Arc<Device>, image: &Image, data: &[u8], offsets: &[u64]) -> vk::Result<Buffer> {
    let staging = Buffer::with_data(device, "IBL staging", raw::BufferUsageFlags::TRANSFER_SRC, data)?;
    rec.access_discard(image, Access::TransferDst);
    rec.copy_buffer_to_image_levels(&staging, image, offsets);
    rec.access(image, Access::AnyShaderSampled);
    Ok(staging)
}

impl GpuEnvironment {
    /// The environment of `source` (None: the black stand-in), with the DFG table.
    /// `cache`: the cache folder, or None for no cache.
    pub fn new(device: &Arc<Device>, submitter: &mut Submitter, layout: &DescriptorSetLayout, source: Option<&EnvImage>, transform: EnvTransform, params: IblParams, cache: Option<&Path>) -> Result<GpuEnvironment> {
        Self::with_background(device, submitter, layout, source, None, transform, params, cache)
    }

    /// `new`, lit by `source` but showing `background` (same size) where the
    /// environment is drawn: the map with its sun split out lights, the map as loaded is
    /// seen (scene/env_sun.rs).
    #[allow(clippy::too_many_arguments)]
    pub fn with_background(
        device: &Arc<Device>,
        submitter: &mut Submitter,
        layout: &DescriptorSetLayout,
        source: Option<&EnvImage>,
        background: Option<&EnvImage>,
        transform: EnvTransform,
        params: IblParams,
        cache: Option<&Path>,
    ) -> Result<GpuEnvironment> {
        if params.levels == 0 || params.levels > 16 || params.dfg_size < 2 || params.dfg_samples == 0 {
            return Err(Error::Unsupported(format!("IBL parameters out of range: {params:?}")));
        }
        let t0 = Instant::now();
        let pre = Precompute::new(device)?;
        let mut stats = IblStats { levels: params.levels, samples: params.samples, ..Default::default() };
        let dfg = make_dfg(device, submitter, &pre, &params, cache, &mut stats)?;

        let (equirect, prefiltered, sh) = match source {
            None => {
                stats.cache = "none";
                let equirect = Image::new(device, "environment (none)", ImageDesc::texture(1, 1, EQUIRECT_FORMAT, 1))?;
                let prefiltered = Image::new(device, "prefiltered environment (none)", ImageDesc::storage_cube(1, CUBE_FORMAT, 1))?;
                let black32 = [0u8; 16];
                let black16 = [0u8; 8 * 6];
                submitter.run(|rec| {
                    let a = upload(rec, device, &equirect, &black32, &[0])?;
                    let b = upload(rec, device, &prefiltered, &black16, &[0])?;
                    Ok((a, b))
                })?;
                (equirect, prefiltered, [[0f32; 3]; 9])
            }
            Some(img) => {
                let max = device.info.max_image_dimension_2d;
                if img.width > max || img.height > max {
                    return Err(Error::Unsupported(format!("environment {} is {}x{}, larger than device '{}' allows ({max})", img.name, img.width, img.height, device.info.name)));
                }
                let made = prefilter(device, submitter, &pre, img, &params, cache, &mut stats)?;
                if let Some(b) = background {
                    if (b.width, b.height) != (img.width, img.height) {
                        return Err(Error::Unsupported(format!("environment background {} is {}x{}, its lighting {}x{}", b.name, b.width, b.height, img.width, img.height)));
                    }
                    // What the background pass (and nothing that lights) samples.
                    submitter.run(|rec| upload(rec, device, &made.0, bytemuck::cast_slice(&b.rgba), &[0]))?;
                }
                made
            }
        };

        let ibl_cb = Buffer::new(device, "IblCb", std::mem::size_of::<IblCb>() as u64, raw::BufferUsageFlags::UNIFORM_BUFFER, MemoryLocation::CpuToGpu)?;
        let samplers = [Sampler::new(device, SamplerDesc::linear_clamp())?, Sampler::new(device, SamplerDesc::equirect())?];
        let pool = DescriptorPool::new(device, 1, 3)?;
        let set = pool.allocate(layout)?;
        pool.write_buffer(set, gpu::BINDING_IBL_CB, raw::DescriptorType::UNIFORM_BUFFER, &ibl_cb, std::mem::size_of::<IblCb>() as u64);
        pool.write_combined(set, gpu::BINDING_PREFILTERED, &prefiltered, &samplers[0]);
        pool.write_combined(set, gpu::BINDING_DFG, &dfg, &samplers[0]);
        pool.write_combined(set, gpu::BINDING_ENV_MAP, &equirect, &samplers[1]);
        stats.precompute_ms = super::ms(t0, Instant::now());
        let levels = prefiltered.desc.mip_levels;
        let mut env = GpuEnvironment {
            equirect,
            prefiltered,
            dfg,
            sh,
            present: source.is_some(),
            ibl_cb,
            transform,
            levels,
            dfg_size: params.dfg_size,
            _samplers: samplers,
            _pool: pool,
            set,
            stats,
        };
        env.set_sampling(0, 0)?;
        Ok(env)
    }

    /// The uniform block: SH times A_l and the intensity, the rotation, the sampling
    /// range of a reference frame (first sample index, samples per frame).
    pub fn ibl_cb(&self, first_sample: u32, samples: u32) -> IblCb {
        let k = self.transform.intensity as f64;
        let mut cb = IblCb { sh: [[0.0; 4]; 9], to_env: [[0.0; 4]; 3], params: [0.0; 4], sampling: [first_sample, samples, 0, 0] };
        for (i, c) in self.sh.iter().enumerate() {
            let a = SH_BAND_FACTOR[SH_BAND[i]] * k;
            cb.sh[i] = [(c[0] as f64 * a) as f32, (c[1] as f64 * a) as f32, (c[2] as f64 * a) as f32, 0.0];
        }
        // World to environment: the environment turned by +rotation about +Y, so a world
        // direction is turned by -rotation to find its texel.
        let r = glam::Mat3::from_rotation_y(-self.transform.rotation_deg.to_radians());
        let rows = r.transpose();
        for (i, row) in [rows.x_axis, rows.y_axis, rows.z_axis].iter().enumerate() {
            cb.to_env[i] = [row.x, row.y, row.z, 0.0];
        }
        cb.params = [self.transform.intensity, (self.levels - 1) as f32, self.dfg_size as f32, 0.0];
        cb
    }

    /// Writes IblCb for a frame that takes `samples` reference samples from `first`.
    pub fn set_sampling(&mut self, first: u32, samples: u32) -> Result<()> {
        let cb = self.ibl_cb(first, samples);
        self.ibl_cb.write(0, bytemuck::bytes_of(&cb))?;
        Ok(())
    }

    /// The images the scene passes sample (declared by the passes that read them).
    pub fn images(&self) -> [&Image; 3] {
        [&self.prefiltered, &self.dfg, &self.equirect]
    }

    /// Reads back the prefiltered cube (RGBA16F as f32, mips in order, 6 faces each) and
    /// the DFG table (RGBA f32): for tests and the report.
    pub fn read_back(&self, device: &Arc<Device>, submitter: &mut Submitter) -> Result<(Vec<Vec<f32>>, Vec<f32>)> {
        let face = self.prefiltered.desc.width;
        let (bytes, offsets) = cube_layout(face, self.levels, 8);
        let buf = Buffer::new(device, "IBL readback", bytes, raw::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?;
        let n = self.dfg_size as u64;
        let dbuf = Buffer::new(device, "DFG readback", n * n * 16, raw::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?;
        submitter.run(|rec| {
            rec.access(&self.prefiltered, Access::TransferSrc);
            rec.access_buffers(&[(&buf, Access::TransferDst), (&dbuf, Access::TransferDst)]);
            rec.copy_image_levels_to_buffer(&self.prefiltered, &buf, &offsets);
            rec.access(&self.prefiltered, Access::AnyShaderSampled);
            rec.access(&self.dfg, Access::TransferSrc);
            rec.copy_image_levels_to_buffer(&self.dfg, &dbuf, &[0]);
            rec.access(&self.dfg, Access::AnyShaderSampled);
            rec.access_buffers(&[(&buf, Access::HostRead), (&dbuf, Access::HostRead)]);
            Ok(())
        })?;
        let raw16 = buf.mapped()?;
        let mut mips = Vec::new();
        for (l, &off) in offsets.iter().enumerate() {
            let s = (face >> l).max(1) as usize;
            let len = 6 * s * s * 8;
            let bytes = &raw16[off as usize..off as usize + len];
            mips.push(bytes.chunks_exact(2).map(|c| half::f16::from_ne_bytes([c[0], c[1]]).to_f32()).collect());
        }
        let d = dbuf.mapped()?;
        let table = d.chunks_exact(4).map(|c| f32::from_ne_bytes([c[0], c[1], c[2], c[3]])).collect();
        Ok((mips, table))
    }
}

/// The DFG table, from the cache or computed (and cached).
fn make_dfg(device: &Arc<Device>, submitter: &mut Submitter, pre: &Precompute, params: &IblParams, cache: Option<&Path>, stats: &mut IblStats) -> Result<Image> {
    let n = params.dfg_size;
    let bytes = n as usize * n as usize * 16;
    let image = Image::new(device, "DFG table", ImageDesc::storage_texture(n, n, DFG_FORMAT))?;
    let path = cache.map(|d| d.join(format!("dfg-{:016x}.bin", cache_key(device, 0, &IblParams { size: 0, levels: 1, samples: 0, mip_bias: 0.0, ..*params }, "dfg"))));
    if let Some(data) = path.as_deref().and_then(|p| read_cache(p, bytes)) {
        stats.dfg_cache = "hit";
        submitter.run(|rec| upload(rec, device, &image, &data, &[0]))?;
        return Ok(image);
    }
    stats.dfg_cache = if path.is_some() { "miss" } else { "off" };
    let (set_layout, layout) = &pre.table;
    let pipeline = pre.pipeline("ibl_dfg.comp", layout)?;
    let pool = DescriptorPool::new(device, 1, 1)?;
    let set = pool.allocate(set_layout)?;
    pool.write_storage_image(set, 1, &image);
    let readback = Buffer::new(device, "DFG readback", bytes as u64, raw::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?;
    let ts = if device.info.timestamps { Some(TimestampPool::new(device, 2)?) } else { None };
    submitter.run(|rec| {
        if let Some(q) = &ts {
            rec.reset_queries(q);
            rec.write_timestamp(q, raw::PipelineStageFlags2::TOP_OF_PIPE, 0);
        }
        let mut g = Frame::new();
        g.pass("dfg table", vec![Use::overwrite(&image, Access::ComputeStorageWrite)], |rec| {
            rec.bind_compute_pipeline(&pipeline);
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, layout, 0, set, &[]);
            rec.push_constants(layout, raw::ShaderStageFlags::COMPUTE, &push_words(&[n, params.dfg_samples]));
            rec.dispatch(n.div_ceil(GROUP), n.div_ceil(GROUP), 1);
            Ok(())
        });
        g.pass("dfg readback", vec![Use::keep(&image, Access::TransferSrc), Use::to_host(&readback, Access::TransferDst)], |rec| {
            rec.copy_image_levels_to_buffer(&image, &readback, &[0]);
            Ok(())
        });
        g.pass("dfg ready", vec![Use::keep(&image, Access::AnyShaderSampled)], |_| Ok(()));
        g.record(rec).map_err(|e| vk::Error::Other(e.to_string()))?;
        if let Some(q) = &ts {
            rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_COMMANDS, 1);
        }
        Ok(())
    })?;
    if let Some(q) = &ts {
        let ticks = q.read()?;
        stats.dfg_gpu_ms = Some(q.elapsed_ms(&ticks, 0, 1));
    }
    if let Some(p) = &path {
        write_cache(p, readback.mapped()?);
    }
    Ok(image)
}

/// Face size of the source cube for an equirectangular image `width` wide: a quarter of
/// the width (the equator's texel density), rounded up to a power of two.
pub fn source_face(width: u32) -> u32 {
    (width / 4).max(1).next_power_of_two().min(MAX_SOURCE_FACE)
}

/// Uploads the source, and makes (or loads from the cache) the prefiltered cube and the SH.
fn prefilter(device: &Arc<Device>, submitter: &mut Submitter, pre: &Precompute, img: &EnvImage, params: &IblParams, cache: Option<&Path>, stats: &mut IblStats) -> Result<(Image, Image, [[f32; 3]; 9])> {
    let face = source_face(img.width);
    let src_mips = face.ilog2() + 1;
    let out_face = if params.size == 0 { face.min(AUTO_PREFILTER_FACE) } else { params.size.next_power_of_two() };
    let levels = params.levels.min(out_face.ilog2() + 1);
    stats.source_face = face;
    stats.prefiltered_face = out_face;
    stats.levels = levels;

    let equirect = Image::new(device, "environment", ImageDesc::texture(img.width, img.height, EQUIRECT_FORMAT, 1))?;
    let prefiltered = Image::new(device, "prefiltered environment", ImageDesc::storage_cube(out_face, CUBE_FORMAT, levels))?;
    let (cube_bytes, offsets) = cube_layout(out_face, levels, 8);
    let sh_bytes = 9 * 12;
    let key = cache_key(device, img.content_hash(), &IblParams { size: out_face, levels, ..*params }, "environment");
    let path = cache.map(|d| d.join(format!("env-{key:016x}.bin")));
    let texels: &[u8] = bytemuck::cast_slice(&img.rgba);

    if let Some(data) = path.as_deref().and_then(|p| read_cache(p, sh_bytes + cube_bytes as usize)) {
        stats.cache = "hit";
        let sh = sh_from_bytes(&data[..sh_bytes]);
        submitter.run(|rec| {
            let a = upload(rec, device, &equirect, texels, &[0])?;
            let b = upload(rec, device, &prefiltered, &data[sh_bytes..], &offsets)?;
            Ok((a, b))
        })?;
        return Ok((equirect, prefiltered, sh));
    }
    stats.cache = if path.is_some() { "miss" } else { "off" };
    if !device.supports_linear_blit(CUBE_FORMAT) {
        return Err(Error::Unsupported(format!("device '{}' cannot blit {CUBE_FORMAT:?} with linear filtering, which the environment's mip chain needs", device.info.name)));
    }

    let source = Image::new(device, "environment cube", ImageDesc::storage_cube(face, CUBE_FORMAT, src_mips))?;
    let (filter_set, layout) = (&pre.filter.0, &pre.filter.1);
    let (reduce_set, reduce_layout) = (&pre.reduce.0, &pre.reduce.1);
    let cube_p = pre.pipeline("ibl_cube.comp", layout)?;
    let prefilter_p = pre.pipeline("ibl_prefilter.comp", layout)?;
    let sh_p = pre.pipeline("ibl_sh.comp", reduce_layout)?;
    let samplers = [Sampler::new(device, SamplerDesc::equirect())?, Sampler::new(device, SamplerDesc::linear_clamp())?];
    let pool = DescriptorPool::new(device, 2 + levels, 2 + levels)?;
    let cube_set = pool.allocate(filter_set)?;
    pool.write_combined(cube_set, 0, &equirect, &samplers[0]);
    pool.write_storage_mip(cube_set, 1, &source, 0);
    let mut level_sets = Vec::new();
    for l in 0..levels {
        let s = pool.allocate(filter_set)?;
        pool.write_combined(s, 0, &source, &samplers[1]);
        pool.write_storage_mip(s, 1, &prefiltered, l);
        level_sets.push(s);
    }
    let sh_buffer = Buffer::new(device, "SH coefficients", (9 + 9 * img.height as u64) * 16, raw::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::GpuToCpu)?;
    let sh_set = pool.allocate(reduce_set)?;
    pool.write_combined(sh_set, 0, &equirect, &samplers[0]);
    pool.write_buffer(sh_set, 2, raw::DescriptorType::STORAGE_BUFFER, &sh_buffer, sh_buffer.size);
    let readback = match path {
        Some(_) => Some(Buffer::new(device, "IBL cache readback", cube_bytes, raw::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?),
        None => None,
    };
    let ts = if device.info.timestamps { Some(TimestampPool::new(device, 2)?) } else { None };
    let cs = raw::ShaderStageFlags::COMPUTE;
    let (cube_p, prefilter_p, sh_p) = (&cube_p, &prefilter_p, &sh_p);

    submitter.run(|rec| {
        if let Some(q) = &ts {
            rec.reset_queries(q);
            rec.write_timestamp(q, raw::PipelineStageFlags2::TOP_OF_PIPE, 0);
        }
        let staging = Buffer::with_data(device, "environment staging", raw::BufferUsageFlags::TRANSFER_SRC, texels)?;
        let mut g = Frame::new();
        g.pass("environment upload", vec![Use::overwrite(&equirect, Access::TransferDst)], |rec| {
            rec.copy_buffer_to_image_levels(&staging, &equirect, &[0]);
            Ok(())
        });
        g.pass("equirect to cube", vec![Use::keep(&equirect, Access::ComputeSampled), Use::overwrite_mip(&source, 0, Access::ComputeStorageWrite)], |rec| {
            rec.bind_compute_pipeline(cube_p);
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, layout, 0, cube_set, &[]);
            rec.push_constants(layout, cs, &push_words(&[face]));
            rec.dispatch(face.div_ceil(GROUP), face.div_ceil(GROUP), 6);
            Ok(())
        });
        for level in 1..src_mips {
            let src = &source;
            g.pass("cube mip", vec![Use::mip(src, level - 1, Access::TransferSrc), Use::overwrite_mip(src, level, Access::TransferDst)], move |rec| {
                rec.blit_down(src, level);
                Ok(())
            });
        }
        for (l, &set) in level_sets.iter().enumerate() {
            let l = l as u32;
            let size = (out_face >> l).max(1);
            let roughness = if levels > 1 { l as f32 / (levels - 1) as f32 } else { 0.0 };
            let words = [size, params.samples, roughness.to_bits(), (face as f32).to_bits(), ((src_mips - 1) as f32).to_bits(), params.mip_bias.to_bits()];
            g.pass("prefilter", vec![Use::keep(&source, Access::ComputeSampled), Use::overwrite_mip(&prefiltered, l, Access::ComputeStorageWrite)], move |rec| {
                rec.bind_compute_pipeline(prefilter_p);
                rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, layout, 0, set, &[]);
                rec.push_constants(layout, cs, &push_words(&words));
                rec.dispatch(size.div_ceil(GROUP), size.div_ceil(GROUP), 6);
                Ok(())
            });
        }
        let (w, h) = (img.width, img.height);
        // One buffer: the per-row sums, then the total (read by the host).
        g.pass("sh rows", vec![Use::keep(&equirect, Access::ComputeSampled), Use::buffer(&sh_buffer, Access::ComputeStorageWrite)], |rec| {
            rec.bind_compute_pipeline(sh_p);
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, reduce_layout, 0, sh_set, &[]);
            rec.push_constants(reduce_layout, cs, &push_words(&[0, w, h]));
            rec.dispatch(h, 1, 1);
            Ok(())
        });
        g.pass("sh sum", vec![Use::to_host(&sh_buffer, Access::ComputeStorageReadWrite)], |rec| {
            rec.push_constants(reduce_layout, cs, &push_words(&[1, w, h]));
            rec.dispatch(1, 1, 1);
            Ok(())
        });
        if let Some(buf) = &readback {
            g.pass("cache readback", vec![Use::keep(&prefiltered, Access::TransferSrc), Use::to_host(buf, Access::TransferDst)], |rec| {
                rec.copy_image_levels_to_buffer(&prefiltered, buf, &offsets);
                Ok(())
            });
        }
        g.pass("environment ready", vec![Use::keep(&prefiltered, Access::AnyShaderSampled), Use::keep(&equirect, Access::AnyShaderSampled)], |_| Ok(()));
        g.record(rec).map_err(|e| vk::Error::Other(e.to_string()))?;
        if let Some(q) = &ts {
            rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_COMMANDS, 1);
        }
        Ok(staging)
    })?;
    if let Some(q) = &ts {
        let ticks = q.read()?;
        stats.gpu_ms = Some(q.elapsed_ms(&ticks, 0, 1));
    }
    let shb = sh_buffer.mapped()?;
    let mut sh = [[0f32; 3]; 9];
    for (i, c) in sh.iter_mut().enumerate() {
        for (j, v) in c.iter_mut().enumerate() {
            let o = (i * 4 + j) * 4;
            *v = f32::from_ne_bytes([shb[o], shb[o + 1], shb[o + 2], shb[o + 3]]);
        }
    }
    if let (Some(p), Some(buf)) = (&path, &readback) {
        let mut payload: Vec<u8> = sh.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
        payload.extend_from_slice(buf.mapped()?);
        write_cache(p, &payload);
    }
    Ok((equirect, prefiltered, sh))
}

fn sh_from_bytes(b: &[u8]) -> [[f32; 3]; 9] {
    let mut sh = [[0f32; 3]; 9];
    for (i, v) in sh.iter_mut().flatten().enumerate() {
        *v = f32::from_le_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]]);
    }
    sh
}
