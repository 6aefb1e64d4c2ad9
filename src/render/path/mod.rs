//! `--integrator path`: the path tracer's frame (glsl/path_trace.comp). The scene is
//! packed (trace/scene_data.rs) and its BVH built (trace/bvh.rs) on the CPU, uploaded
//! once, and traced one sample per pixel per dispatch into two accumulation halves (even
//! and odd samples). The mean of both is the frame; half their difference estimates the
//! noise of that mean, per pixel and for the frame (`PathFrame::noise_rmse`).
//!
//! What it reads of the scene: the same meshes, materials, textures (level 0), lights and
//! environment the raster path draws, the environment at its full range (no clamp to
//! RGBA16F, no sun split: importance sampling finds a sun by itself).

use super::{Background, Error, FrameSettings, Result};
use crate::brdf::ShadingModel;
use crate::scene::env::EnvImage;
use crate::scene::Scene;
use crate::trace::env_sampling::EnvDistribution;
use crate::trace::gpu::{upload, GpuBvh};
use crate::trace::scene_data::{PackOptions, PathScene};
use crate::trace::Bvh;
use crate::vk::{
    Access, Buffer, ComputePipeline, DescriptorPool, DescriptorSetLayout, Device, LayoutBinding,
    PipelineLayout, ShaderModule, SpecConstants, Submitter, TimestampPool,
};
use ash::vk as raw;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;
use std::time::Instant;

mod image;
mod interrupt;
mod settings;

use crate::trace::tables::{emitters, ESS_SIZE};
use interrupt::InterruptGuard;
pub use settings::{resolve, PathFrame, PathSettings, PathStats, DEFAULT_MAX_BOUNCES, DEFAULT_SPP};

/// path_trace.comp's bindings (beside trace.glsl's 0, 1 and env_sampling.glsl's 4).
pub const BINDING_PATH_FRAME: u32 = 2;
pub const BINDING_PATH_INSTANCES: u32 = 3;
pub const BINDING_ENV_DISTRIBUTION: u32 = 4;
pub const BINDING_PATH_ENV_RADIANCE: u32 = 5;
pub const BINDING_PATH_MATERIALS: u32 = 6;
pub const BINDING_PATH_TEXTURES: u32 = 7;
pub const BINDING_PATH_TEXELS: u32 = 8;
pub const BINDING_PATH_VERTICES: u32 = 9;
pub const BINDING_PATH_INDICES: u32 = 10;
pub const BINDING_PATH_COLORS: u32 = 11;
pub const BINDING_PATH_UV1: u32 = 12;
pub const BINDING_PATH_LIGHTS: u32 = 13;
pub const BINDING_PATH_ESS: u32 = 14;
pub const BINDING_PATH_ACCUM: u32 = 15;
pub const BINDING_PATH_COUNTERS: u32 = 16;
pub const BINDING_PATH_EMITTERS: u32 = 17;
const BINDINGS: [u32; 18] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17];
/// Pixels per side of a workgroup (path_trace.comp PATH_GROUP).
const PATH_GROUP: u32 = 8;

/// PathFrame.options.y bits (path_trace.comp FRAME_*).
const FRAME_ENV: u32 = 1;
const FRAME_ENV_NEE: u32 = 2;
const FRAME_MULTISCATTER: u32 = 4;
const FRAME_BACKGROUND_ENV: u32 = 8;
const FRAME_BACKGROUND_COLOR: u32 = 16;
const FRAME_CUTOUTS: u32 = 32;
const FRAME_PASS_THROUGH: u32 = 64;
const FRAME_THIN_TRANSMISSION: u32 = 128;
const FRAME_EMITTERS: u32 = 256;
const FRAME_ANY_TEXTURE: u32 = 512;
// Bits from 1 << features::PATH_FEATURE_FIRST_BIT up: the material features' (features.rs).
const _: () = assert!(FRAME_ANY_TEXTURE < 1 << crate::features::PATH_FEATURE_FIRST_BIT);
/// path_trace.comp's specialization constants: the FRAME_* bits and the shading model.
const SPEC_PT_FLAGS: u32 = 0;
const SPEC_PT_MODEL: u32 = 1;

/// Samples a submission holds at most, and the GPU time one should take: long enough that
/// submission overhead is small, short enough that progress and Ctrl-C answer quickly
/// and a desktop driver's watchdog never fires.
const MAX_SAMPLES_PER_SUBMIT: u32 = 64;
const TARGET_SUBMIT_MS: f64 = 250.0;
/// The uniform environment that stands for the scene's ambient: every texel alike, so a
/// few suffice (the distribution is then uniform over the sphere).
const AMBIENT_ENV_WIDTH: u32 = 16;
const AMBIENT_ENV_HEIGHT: u32 = 8;
/// The largest environment side the path tracer reads (the raster's limit too).
const MAX_ENV_DIMENSION: u32 = 8192;

/// path_trace.comp PathFrame.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuPathFrame {
    eye: [f32; 4],
    forward: [f32; 4],
    right: [f32; 4],
    up: [f32; 4],
    size: [u32; 4],
    options: [u32; 4],
    background: [f32; 4],
    env: [f32; 4],
}

fn storage(
    device: &Arc<Device>,
    submitter: &mut Submitter,
    name: &str,
    bytes: &[u8],
) -> Result<Buffer> {
    // An empty array still needs a buffer to bind (4 bytes, never read).
    let zero = [0u8; 16];
    upload(
        device,
        submitter,
        name,
        if bytes.is_empty() { &zero } else { bytes },
    )
    .map_err(trace_err)
}

fn trace_err(e: crate::trace::Error) -> Error {
    match e {
        crate::trace::Error::Vk(v) => Error::Vk(v),
        other => Error::Unsupported(other.to_string()),
    }
}

/// The environment the path tracer lights with: the source at full range, and its
/// sampling distribution.
fn environment(scene: &Scene) -> Result<Option<(EnvImage, EnvDistribution, f32)>> {
    let Some(env) = &scene.environment else {
        // The raster's constant ambient is the light of a uniform environment of that
        // radiance (a white Lambert surface under it reflects the ambient): the path
        // tracer lights with that environment, shadowed and bounced.
        let a = scene.ambient;
        if a.max_element().is_nan() || a.max_element() <= 0.0 {
            return Ok(None);
        }
        let (w, h) = (AMBIENT_ENV_WIDTH, AMBIENT_ENV_HEIGHT);
        let rgba = [a.x, a.y, a.z, 1.0].repeat((w * h) as usize);
        let img = EnvImage::from_rgba("the scene's ambient", w, h, rgba)
            .map_err(|e| Error::Unsupported(e.to_string()))?;
        let dist = EnvDistribution::new(&img, 0.0).map_err(trace_err)?;
        return Ok(Some((img, dist, 1.0)));
    };
    let img = match &env.split {
        Some(split) => split.original.clone(),
        None => EnvImage::load_full_range(&env.source, MAX_ENV_DIMENSION)
            .map_err(|e| Error::Unsupported(e.to_string()))?,
    };
    for w in &img.warnings {
        crate::diag::warn(format!("environment '{}': {w}", img.name));
    }
    let dist = EnvDistribution::new(&img, env.transform.rotation_deg).map_err(trace_err)?;
    Ok(Some((img, dist, env.transform.intensity)))
}

/// The path tracer of one scene and frame size, set up (BVH, uploads, pipeline) and
/// accumulating: `render_path` runs it to a frame; `kagami view` adds a pass per frame,
/// restarting where the camera moves.
pub struct PathTracer {
    device: Arc<Device>,
    /// Its own submissions (uploads, camera moves, readback); `render_path` borrows it for
    /// the sample loop (None meanwhile).
    submitter: Option<Submitter>,
    pipeline: ComputePipeline,
    layout: PipelineLayout,
    set: raw::DescriptorSet,
    _pool: DescriptorPool,
    _set_layout: DescriptorSetLayout,
    _module: ShaderModule,
    buffers: Vec<(u32, Buffer)>,
    gpu_bvh: GpuBvh,
    accum: Buffer,
    counters: Buffer,
    accum_bytes: u64,
    frame: GpuPathFrame,
    width: u32,
    height: u32,
    /// Samples per pixel accumulated so far.
    pub done: u32,
    /// What the set-up built and measured.
    pub stats: PathStats,
    /// One per image resolved into (a window has a target per frame in flight); kept
    /// until the tracer goes, as frames in flight use them.
    resolves: Vec<image::Resolve>,
}

impl PathTracer {
    /// Sets up the path tracer of `scene` with `settings`' frame (size, shading, colour
    /// mode, background, multi-scatter) and `path`'s bounces, seed and clamp.
    pub fn new(device: &Arc<Device>, scene: &Scene, settings: &FrameSettings, path: &PathSettings) -> Result<PathTracer> {
        if path.spp == 0 {
            return Err(Error::Unsupported(
                "--spp 0: a path-traced frame needs at least one sample per pixel".into(),
            ));
        }
        if scene.instances.is_empty() {
            return Err(Error::Unsupported(format!(
                "scene '{}' has nothing to draw: the path tracer needs at least one mesh instance",
                scene.name
            )));
        }
        let mut stats = PathStats::default();
        let t0 = Instant::now();
        let bvh = Bvh::build(scene).map_err(trace_err)?;
        stats.bvh = bvh.stats.clone();
        if bvh.stats.skipped() > 0 {
            let s = &bvh.stats;
            stats.warnings.push(format!(
                "path tracer: {} of {} triangles skipped ({} degenerate, {} with a NaN or infinite corner, {} with an index past the mesh)",
                s.skipped(),
                s.input_triangles,
                s.degenerate,
                s.non_finite,
                s.bad_index
            ));
        }
        if bvh.triangles.is_empty() {
            return Err(Error::Unsupported(format!(
                "scene '{}': none of its {} triangles can be traced (all degenerate or non-finite)",
                scene.name, bvh.stats.input_triangles
            )));
        }
        let limit = device.info.max_storage_buffer_range as u64;
        let packed = PathScene::pack(
            scene,
            &PackOptions {
                srgb_color: settings.color == crate::output::ColorMode::Linear,
                max_texel_bytes: limit,
            },
        )
        .map_err(Error::Unsupported)?;
        stats.warnings.extend(packed.warnings.iter().cloned());
        let env = environment(scene)?;
        let ess = crate::trace::tables::ess();
        stats.pack_ms = super::ms(t0, Instant::now());
        for (what, bytes) in [
            ("BVH nodes", bvh.nodes.len() * 64),
            ("BVH triangles", bvh.triangles.len() * 48),
            ("vertices", packed.vertices.len() * 4),
            ("textures", packed.texels.len() * 4),
        ] {
            if bytes as u64 > limit {
                return Err(Error::Unsupported(format!("the path tracer's {what} take {bytes} bytes, more than device '{}' binds in one storage buffer ({limit})", device.info.name)));
            }
        }

        let t1 = Instant::now();
        let mut submitter = Submitter::new(device)?;
        let gpu_bvh = GpuBvh::new(device, &mut submitter, &bvh).map_err(trace_err)?;
        let (w, h) = (settings.width, settings.height);
        let camera = &scene.camera;
        let forward = (camera.target - camera.eye).normalize_or_zero();
        let right = forward.cross(camera.up).normalize_or_zero();
        let up = right.cross(forward);
        let mut flags = 0;
        if env.is_some() {
            flags |= FRAME_ENV;
            if path.env_sampling {
                flags |= FRAME_ENV_NEE;
            }
        }
        if settings.multiscatter {
            flags |= FRAME_MULTISCATTER;
        }
        let mut background = [0.0f32; 4];
        match settings.background {
            Background::Env | Background::Blur => flags |= FRAME_BACKGROUND_ENV,
            Background::Color(c) => {
                flags |= FRAME_BACKGROUND_COLOR;
                background[..3].copy_from_slice(&c);
            }
            Background::Transparent => {}
        }
        if packed.cutouts {
            flags |= FRAME_CUTOUTS;
        }
        // Each material feature some material has (its code is compiled out otherwise).
        for (f, bit) in crate::features::path_feature_bits() {
            if scene.materials.iter().any(|m| m.has_own_feature(f.name)) {
                flags |= bit;
            }
        }
        if !packed.textures.is_empty() {
            flags |= FRAME_ANY_TEXTURE;
        }
        if packed.thin_transmission {
            flags |= FRAME_THIN_TRANSMISSION;
        }
        if packed.one_sided || packed.cutouts {
            flags |= FRAME_PASS_THROUGH;
        }
        background[3] = path.clamp.unwrap_or(0.0);
        let model = match settings.shading {
            ShadingModel::Lambert => 0,
            ShadingModel::Simple => 1,
            ShadingModel::Disney => 2,
            ShadingModel::Standard => 3,
            ShadingModel::Frostbite => 4,
        };
        let (emitter_words, emitter_total) = emitters(&bvh, scene);
        if emitter_words[0] > 0 && path.emitter_sampling {
            flags |= FRAME_EMITTERS;
        }
        let lights: Vec<super::gpu::GpuLight> =
            scene.lights.iter().map(super::gpu::GpuLight::new).collect();
        let (env_w, env_h, intensity) = env
            .as_ref()
            .map_or((1, 1, 0.0), |(img, _, i)| (img.width, img.height, *i));
        let frame = GpuPathFrame {
            eye: [
                camera.eye.x,
                camera.eye.y,
                camera.eye.z,
                (camera.fov_y_deg.to_radians() * 0.5).tan(),
            ],
            forward: [forward.x, forward.y, forward.z, w as f32 / h as f32],
            right: [right.x, right.y, right.z, 0.0],
            up: [up.x, up.y, up.z, 0.0],
            size: [w, h, path.max_bounces, lights.len() as u32],
            options: [path.seed, flags, model, ESS_SIZE as u32],
            background,
            env: [intensity, env_w as f32, env_h as f32, emitter_total],
        };
        let env_words = env
            .as_ref()
            .map(|(_, d, _)| d.gpu_words())
            .unwrap_or_else(|| vec![0u32; 16]);
        let env_rgba: &[f32] = env.as_ref().map_or(&[0.0; 4], |(img, ..)| &img.rgba);
        stats.env_texels = env
            .as_ref()
            .map_or(0, |(img, ..)| img.width as u64 * img.height as u64);
        // Every array the shader reads, uploaded once to device-local memory.
        let arrays: [(u32, &str, &[u8]); 14] = [
            (BINDING_PATH_EMITTERS, "path emitters", bytemuck::cast_slice(&emitter_words)),
            (BINDING_PATH_FRAME, "path frame", bytemuck::bytes_of(&frame)),
            (BINDING_PATH_INSTANCES, "path instances", bytemuck::cast_slice(&packed.instances)),
            (BINDING_ENV_DISTRIBUTION, "environment distribution", bytemuck::cast_slice(&env_words)),
            (BINDING_PATH_ENV_RADIANCE, "environment radiance", bytemuck::cast_slice(env_rgba)),
            (BINDING_PATH_MATERIALS, "path materials", bytemuck::cast_slice(&packed.materials)),
            (BINDING_PATH_TEXTURES, "path textures", bytemuck::cast_slice(&packed.textures)),
            (BINDING_PATH_TEXELS, "path texels", bytemuck::cast_slice(&packed.texels)),
            (BINDING_PATH_VERTICES, "path vertices", bytemuck::cast_slice(&packed.vertices)),
            (BINDING_PATH_INDICES, "path indices", bytemuck::cast_slice(&packed.indices)),
            (BINDING_PATH_COLORS, "path colours", bytemuck::cast_slice(&packed.colors)),
            (BINDING_PATH_UV1, "path texcoord1", bytemuck::cast_slice(&packed.uv1)),
            (BINDING_PATH_LIGHTS, "path lights", bytemuck::cast_slice(&lights)),
            (BINDING_PATH_ESS, "E_ss table", bytemuck::cast_slice(ess)),
        ];
        let buffers = arrays.into_iter().map(|(binding, name, bytes)| Ok((binding, storage(device, &mut submitter, name, bytes)?))).collect::<Result<Vec<(u32, Buffer)>>>()?;
        stats.scene_bytes = packed.bytes() + bvh.stats.bytes;
        let pixels = w as u64 * h as u64;
        let accum_bytes = pixels * 2 * 16;
        let usage = raw::BufferUsageFlags::STORAGE_BUFFER
            | raw::BufferUsageFlags::TRANSFER_DST
            | raw::BufferUsageFlags::TRANSFER_SRC;
        let accum = Buffer::new(
            device,
            "path accumulation",
            accum_bytes,
            usage,
            MemoryLocation::GpuOnly,
        )?;
        let counters = Buffer::new(
            device,
            "path ray counter",
            16,
            usage,
            MemoryLocation::GpuOnly,
        )?;
        stats.upload_ms = super::ms(t1, Instant::now());

        let t2 = Instant::now();
        let name = "path_trace.comp";
        let spv = crate::shaders::get(name)
            .ok_or_else(|| Error::Unsupported(format!("shader {name} is not embedded")))?;
        let module = ShaderModule::new(device, name, spv)?;
        let cs = raw::ShaderStageFlags::COMPUTE;
        let bindings: Vec<LayoutBinding> = BINDINGS
            .iter()
            .map(|&binding| LayoutBinding {
                binding,
                ty: raw::DescriptorType::STORAGE_BUFFER,
                stages: cs,
            })
            .collect();
        let set_layout = DescriptorSetLayout::new(device, &bindings)?;
        let layout = PipelineLayout::new(device, &[&set_layout], 4, cs)?;
        let spec = SpecConstants(vec![(SPEC_PT_FLAGS, flags), (SPEC_PT_MODEL, model)]);
        let pipeline = ComputePipeline::new(device, &module, &spec, &layout)?;
        let pool = DescriptorPool::new(device, 1, bindings.len() as u32)?;
        let set = pool.allocate(&set_layout)?;
        gpu_bvh.write(&pool, set);
        for (binding, b) in &buffers {
            pool.write_buffer(
                set,
                *binding,
                raw::DescriptorType::STORAGE_BUFFER,
                b,
                b.size,
            );
        }
        pool.write_buffer(
            set,
            BINDING_PATH_ACCUM,
            raw::DescriptorType::STORAGE_BUFFER,
            &accum,
            accum.size,
        );
        pool.write_buffer(
            set,
            BINDING_PATH_COUNTERS,
            raw::DescriptorType::STORAGE_BUFFER,
            &counters,
            counters.size,
        );
        stats.pipeline_ms = super::ms(t2, Instant::now());
        Ok(PathTracer {
            device: device.clone(),
            submitter: Some(submitter),
            pipeline,
            layout,
            set,
            _pool: pool,
            _set_layout: set_layout,
            _module: module,
            buffers,
            gpu_bvh,
            accum,
            counters,
            accum_bytes,
            frame,
            width: w,
            height: h,
            done: 0,
            stats,
            resolves: Vec::new(),
        })
    }

    /// Records `n` passes of one sample per pixel after the `done` ones (the accumulation
    /// cleared first when none is), each between timestamps 2k and 2k + 1 of `timestamps`.
    pub fn record(&mut self, rec: &mut crate::vk::CommandRecorder, n: u32, timestamps: Option<&TimestampPool>) {
        let cs = raw::ShaderStageFlags::COMPUTE;
        if self.done == 0 {
            rec.access_buffers(&[(&self.accum, Access::TransferDst), (&self.counters, Access::TransferDst)]);
            rec.fill_buffer(&self.accum, self.accum_bytes, 0);
            rec.fill_buffer(&self.counters, 16, 0);
        }
        let reads: Vec<(&Buffer, Access)> = self.buffers.iter().map(|(_, b)| b).chain([&self.gpu_bvh.nodes, &self.gpu_bvh.triangles]).map(|b| (b, Access::ComputeStorageRead)).collect();
        rec.access_buffers(&reads);
        rec.bind_compute_pipeline(&self.pipeline);
        rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &self.layout, 0, self.set, &[]);
        for k in 0..n {
            rec.access_buffers(&[(&self.accum, Access::ComputeStorageReadWrite), (&self.counters, Access::ComputeStorageReadWrite)]);
            rec.push_constants(&self.layout, cs, &(self.done + k).to_ne_bytes());
            // Each pass (one sample per pixel) between its own two timestamps.
            if let Some(q) = timestamps {
                rec.write_timestamp(q, raw::PipelineStageFlags2::TOP_OF_PIPE, 2 * k);
            }
            rec.dispatch(self.width.div_ceil(PATH_GROUP), self.height.div_ceil(PATH_GROUP), 1);
            if let Some(q) = timestamps {
                rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_COMMANDS, 2 * k + 1);
            }
        }
        self.done += n;
    }

    /// Moves the camera: the frame uniform rewritten, the accumulation restarted.
    pub fn set_camera(&mut self, camera: &crate::scene::Camera) -> Result<()> {
        let forward = (camera.target - camera.eye).normalize_or_zero();
        let right = forward.cross(camera.up).normalize_or_zero();
        let up = right.cross(forward);
        self.frame.eye = [camera.eye.x, camera.eye.y, camera.eye.z, (camera.fov_y_deg.to_radians() * 0.5).tan()];
        self.frame.forward = [forward.x, forward.y, forward.z, self.width as f32 / self.height as f32];
        self.frame.right = [right.x, right.y, right.z, 0.0];
        self.frame.up = [up.x, up.y, up.z, 0.0];
        let staging = Buffer::with_data(&self.device, "path frame (staging)", raw::BufferUsageFlags::TRANSFER_SRC, bytemuck::bytes_of(&self.frame))?;
        let Some((_, dst)) = self.buffers.iter().find(|(b, _)| *b == BINDING_PATH_FRAME) else {
            return Err(Error::Unsupported("the path tracer has no frame buffer".into()));
        };
        let submitter = self.submitter.as_mut().ok_or_else(|| Error::Unsupported("the path tracer's submitter is in use".into()))?;
        submitter.run(|rec| {
            rec.access_buffers(&[(&staging, Access::TransferSrc), (dst, Access::TransferDst)]);
            rec.copy_buffer(&staging, 0, dst, std::mem::size_of::<GpuPathFrame>() as u64);
            rec.access_buffer(dst, Access::ComputeStorageRead);
            Ok(())
        })?;
        self.done = 0;
        Ok(())
    }

    /// The two halves' sums and the ray count, read back.
    fn read_sums(&mut self) -> Result<(Vec<f32>, u64)> {
        let readback = Buffer::new(&self.device, "path readback", self.accum_bytes, raw::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?;
        let counter_readback = Buffer::new(&self.device, "path ray counter readback", 16, raw::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?;
        let (accum, counters, bytes) = (&self.accum, &self.counters, self.accum_bytes);
        let submitter = self.submitter.as_mut().ok_or_else(|| Error::Unsupported("the path tracer's submitter is in use".into()))?;
        submitter.run(|rec| {
            rec.access_buffers(&[(accum, Access::TransferSrc), (counters, Access::TransferSrc), (&readback, Access::TransferDst), (&counter_readback, Access::TransferDst)]);
            rec.copy_buffer(accum, 0, &readback, bytes);
            rec.copy_buffer(counters, 0, &counter_readback, 16);
            rec.access_buffers(&[(&readback, Access::HostRead), (&counter_readback, Access::HostRead)]);
            Ok(())
        })?;
        let sums: Vec<f32> = bytemuck::pod_collect_to_vec(&readback.mapped()?[..bytes as usize]);
        let counter: [u32; 2] = bytemuck::pod_read_unaligned(&counter_readback.mapped()?[..8]);
        Ok((sums, counter[0] as u64 | (counter[1] as u64) << 32))
    }
}

/// Path-traces `scene` with `settings`' frame (size, shading, colour mode, background,
/// multi-scatter) and `path`'s samples. `progress` is told after each submission: samples
/// done, samples asked for, seconds so far.
pub fn render_path(device: &Arc<Device>, scene: &Scene, settings: &FrameSettings, path: &PathSettings, progress: &mut dyn FnMut(u32, u32, f64)) -> Result<PathFrame> {
    let mut tracer = PathTracer::new(device, scene, settings, path)?;
    let timestamps = if device.info.timestamps { Some(TimestampPool::new(device, 2 * MAX_SAMPLES_PER_SUBMIT)?) } else { None };
    let guard = InterruptGuard::install();
    let t3 = Instant::now();
    let mut per_submit = 1u32;
    let mut gpu_total = timestamps.as_ref().map(|_| 0.0);
    let mut pass_ms = Vec::new();
    let mut interrupted = false;
    // The tracer's submitter, lent to the loop (its command pool made once).
    let mut sub = tracer.submitter.take().ok_or_else(|| Error::Unsupported("the path tracer's submitter is in use".into()))?;
    while tracer.done < path.spp {
        let n = per_submit.min(path.spp - tracer.done);
        let ts = Instant::now();
        let result = sub.run(|rec| {
            if let Some(q) = &timestamps {
                rec.reset_queries(q);
            }
            tracer.record(rec, n, timestamps.as_ref());
            Ok(())
        });
        if let Err(e) = result {
            tracer.submitter = Some(sub);
            return Err(e.into());
        }
        if let (Some(q), Some(total)) = (&timestamps, gpu_total.as_mut()) {
            let ticks = q.read_first(2 * n)?;
            for k in 0..n as usize {
                let pass = q.elapsed_ms(&ticks, 2 * k, 2 * k + 1);
                *total += pass;
                pass_ms.push(pass);
            }
        }
        let took = super::ms(ts, Instant::now()).max(1e-3);
        // Aim the next submission at TARGET_SUBMIT_MS.
        let per_sample = took / n as f64;
        per_submit = ((TARGET_SUBMIT_MS / per_sample) as u32).clamp(1, MAX_SAMPLES_PER_SUBMIT);
        progress(tracer.done, path.spp, t3.elapsed().as_secs_f64());
        if guard.stopped() {
            interrupted = tracer.done < path.spp;
            break;
        }
    }
    drop(guard);
    tracer.submitter = Some(sub);
    let (sums, rays) = tracer.read_sums()?;
    let done = tracer.done;
    let mut stats = std::mem::take(&mut tracer.stats);
    stats.trace_ms = super::ms(t3, Instant::now());
    stats.gpu_ms = gpu_total;
    stats.pass_gpu_ms = pass_ms;
    stats.samples = done;
    stats.interrupted = interrupted;
    stats.rays = rays;
    let (image, noise, noise_rmse) = resolve(&sums, tracer.width, tracer.height, done);
    Ok(PathFrame { image, noise, noise_rmse, stats })
}

