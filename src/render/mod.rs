//! The frame: pipelines per material variant, the forward pass (or the compute path's
//! G-buffer and shading passes), and targets. Headless and windowed rendering differ
//! only in the target they draw into.

pub mod bench;
pub mod compute;
pub mod gpu;
pub mod background;
pub mod display;
pub mod graph;
pub mod ibl;
mod ibl_cache;
mod offscreen;
mod renderer;
pub mod present;
mod resources;
mod variant;
pub mod visbuf;

pub use resources::{ColorMode, SceneResources, TextureCache, UploadStats};
pub use variant::{IblMode, MaterialVariant, PipelineKey, Precision, RenderPath, VariantKey};
pub use graph::{ImageUse, Use};
pub use offscreen::{render_offscreen, DeferredFrame, Offscreen};
pub use renderer::{lean_tag, Renderer, LEAN_MODELS};
use renderer::shader;

use crate::brdf::ShadingModel;
use crate::scene::Scene;
use crate::vk::{
    self, Buffer, ColorFormat, DescriptorPool, DescriptorSetLayout, Device, DeviceChoice, GraphicsPipeline, GraphicsPipelineDesc, Instance,
    InstanceDesc, LayoutBinding, OffscreenTarget, PipelineLayout, Readback, ShaderModule, Submitter, TimestampPool,
};
use ash::vk as raw;
use gpu_allocator::MemoryLocation;
use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Vk(#[from] vk::Error),
    #[error("{0}")]
    Unsupported(String),
    #[error("shader '{0}' is not embedded in this build")]
    MissingShader(String),
    /// Bad input data (an environment file, say): the message names the file.
    #[error("{0}")]
    Input(String),
}

pub type Result<V, E = Error> = std::result::Result<V, E>;

/// The Vulkan instance and device, created once per process.
pub struct Context {
    pub instance: Arc<Instance>,
    pub device: Arc<Device>,
    /// Why this device was chosen (printed by `kagami devices` and `--stats`).
    pub device_reason: String,
    pub instance_ms: f64,
    pub device_ms: f64,
}

impl Context {
    pub fn new(validation: bool, choice: DeviceChoice) -> Result<Context> {
        let t0 = Instant::now();
        let instance = Instance::new(&InstanceDesc { validation, ..Default::default() })?;
        let t1 = Instant::now();
        let (device, device_reason) = Device::new(instance.clone(), choice, &[])?;
        let t2 = Instant::now();
        Ok(Context { instance, device, device_reason, instance_ms: ms(t0, t1), device_ms: ms(t1, t2) })
    }

    /// Validation errors and warnings seen so far.
    pub fn validation_messages(&self) -> u32 {
        self.instance.messages().validation_total()
    }
}

pub fn ms(a: Instant, b: Instant) -> f64 {
    (b - a).as_secs_f64() * 1e3
}

/// Settings of one frame.
#[derive(Clone, Copy, Debug)]
pub struct FrameSettings {
    pub shading: ShadingModel,
    pub color: ColorMode,
    pub width: u32,
    pub height: u32,
    pub target: ColorFormat,
    /// Build pipelines specialized to each material's maps and the light count (the
    /// default), or only the all-features one (`--no-specialize`).
    pub specialize: bool,
    /// Forward pipelines from the lean mesh.frag variants where one fits (build.rs's
    /// LEAN_VARIANTS), or always from the full shader (`--full-shaders`).
    pub lean_shaders: bool,
    /// MSAA samples per pixel: 1 (off), 2, 4 or 8, as the device supports.
    pub samples: u32,
    /// Shading arithmetic precision (`--precision`).
    pub precision: Precision,
    /// Forward, or the G-buffer + compute shading path (single-sample only).
    pub path: RenderPath,
    /// Environment lighting (the scene's `environment` says which one).
    pub ibl: IblMode,
    /// Multi-scatter energy compensation (`--multiscatter`).
    pub multiscatter: bool,
    /// What is drawn where the scene does not cover the frame.
    pub background: Background,
    /// Precompute parameters of the environment.
    pub ibl_params: ibl::IblParams,
    /// `--ibl reference`: samples per pixel in all (accumulated over frames).
    pub reference_samples: u32,
    /// What the frame is read back as: None, the linear colour image copied as it is
    /// (converted on the CPU); Some, what the GPU's display pass writes (render/display.rs).
    pub outputs: Option<display::Outputs>,
    /// Whether point and spot lights are shaded through the cluster lists (`--clusters`).
    pub clusters: Clustering,
}

/// Clustered shading of point and spot lights: on, off (every pixel loops over every
/// light), or auto (on from CLUSTER_MIN_LIGHTS lights).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Clustering {
    #[default]
    Auto,
    On,
    Off,
}

/// Point and spot lights from which `Clustering::Auto` bins them. Below, the binning pass
/// costs about what the lights it saves do: on lavapipe at 320x180 (spheres, forward)
/// 8 lights took 21.5 ms plain, 22.0 clustered; 16: 25.6 and 23.7; 32: 38.9 and 18.0.
pub const CLUSTER_MIN_LIGHTS: usize = 16;

impl Clustering {
    /// Whether a frame with `punctual` point and spot lights shades through clusters.
    pub fn enabled(self, punctual: usize) -> bool {
        match self {
            Clustering::On => punctual > 0,
            Clustering::Off => false,
            Clustering::Auto => punctual >= CLUSTER_MIN_LIGHTS,
        }
    }
}

impl std::str::FromStr for Clustering {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Clustering, String> {
        match s {
            "auto" => Ok(Clustering::Auto),
            "on" => Ok(Clustering::On),
            "off" => Ok(Clustering::Off),
            _ => Err(format!("'{s}' is not auto, on or off")),
        }
    }
}

impl FrameSettings {
    /// Settings of a `width`x`height` single-sample fp32-shaded forward frame of
    /// `shading`, specialized, with no environment.
    pub fn new(shading: ShadingModel, color: ColorMode, width: u32, height: u32, target: ColorFormat) -> FrameSettings {
        FrameSettings {
            shading,
            color,
            width,
            height,
            target,
            specialize: true,
            lean_shaders: true,
            samples: 1,
            precision: Precision::F32,
            path: RenderPath::Forward,
            ibl: IblMode::Off,
            multiscatter: true,
            background: Background::Transparent,
            ibl_params: ibl::IblParams::default(),
            reference_samples: DEFAULT_REFERENCE_SAMPLES,
            outputs: None,
            clusters: Clustering::Auto,
        }
    }
}

/// `--ibl reference` without a count: 1024 samples per pixel (two directions each, GGX
/// and cosine), where the Monte Carlo noise of a rough surface under the sample sky is
/// below the split sum's error (docs/ibl.md).
pub const DEFAULT_REFERENCE_SAMPLES: u32 = 1024;
/// Samples per pixel one reference frame takes (more per frame: fewer submissions, but a
/// longer single dispatch, which a desktop driver's watchdog may stop).
pub const REFERENCE_SAMPLES_PER_FRAME: u32 = 64;

/// `--background`: what the background pass draws behind the scene (alpha keeps the
/// coverage either way).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Background {
    /// Nothing: the clear colour, transparent black (the PNG keeps alpha 0 there).
    #[default]
    Transparent,
    /// The environment, unfiltered.
    Env,
    /// The environment's prefiltered radiance at BLUR_ROUGHNESS.
    Blur,
    /// A constant linear colour.
    Color([f32; 3]),
}

impl std::str::FromStr for Background {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "env" => Ok(Background::Env),
            "blur" => Ok(Background::Blur),
            "transparent" => Ok(Background::Transparent),
            _ => {
                let Some(c) = s.strip_prefix("color=") else {
                    return Err(format!("'{s}' is not env, blur, transparent or color=r,g,b"));
                };
                let v: std::result::Result<Vec<f32>, _> = c.split(',').map(|x| x.trim().parse::<f32>()).collect();
                match v.as_deref() {
                    Ok([g]) if g.is_finite() && *g >= 0.0 => Ok(Background::Color([*g; 3])),
                    Ok([r, g, b]) if [r, g, b].iter().all(|x| x.is_finite() && **x >= 0.0) => Ok(Background::Color([*r, *g, *b])),
                    _ => Err(format!("'{s}': color= takes one grey value or r,g,b, finite and >= 0")),
                }
            }
        }
    }
}

/// Timings of a rendered frame, for `--stats`.
#[derive(Clone, Debug, Default)]
pub struct FrameStats {
    pub pipelines_ms: f64,
    pub upload_ms: f64,
    pub draw_ms: f64,
    pub gpu_draw_ms: Option<f64>,
    pub readback_ms: f64,
    pub pipelines_built: Vec<String>,
    /// Of the last clustered frame, read back from the GPU's lists: the most point and
    /// spot lights one cluster overlaps, and how many clusters overflowed
    /// (CLUSTER_MAX_LIGHTS: their pixels ran the plain loop), and the light-cluster pairs
    /// listed in all (the lists' total length, overflow counted). None: not clustered.
    pub clusters: Option<(u32, u32, u64)>,
    /// Device memory in live allocations and in the allocator's blocks once the scene,
    /// the target and the uniforms exist.
    pub gpu_memory: (u64, u64),
    /// Of that, the compute path's G-buffer images (0 on the forward path).
    pub gbuffer_bytes: u64,
    pub upload: UploadStats,
    /// The environment's precompute (or cache load).
    pub ibl: Option<ibl::IblStats>,
    /// `--ibl reference`: the frames accumulated.
    pub reference_frames: u32,
}

/// The GPU environment of `scene` under `settings`: its prefiltered maps when the frame
/// has environment lighting or an environment background, else the black stand-in.
pub fn environment(device: &Arc<Device>, submitter: &mut Submitter, renderer: &Renderer, scene: &Scene, settings: &FrameSettings) -> Result<ibl::GpuEnvironment> {
    let needs = settings.ibl != IblMode::Off || matches!(settings.background, Background::Env | Background::Blur);
    let cache = ibl::cache_dir();
    let source = match (&scene.environment, needs) {
        (Some(e), true) => Some(e),
        (None, true) => return Err(Error::Unsupported("environment lighting or an environment background was asked for, but the scene has no environment (--env)".into())),
        (_, false) => None,
    };
    match source {
        None => ibl::GpuEnvironment::new(device, submitter, renderer.env_layout(), None, Default::default(), settings.ibl_params, cache.as_deref()),
        Some(e) => {
            let img = crate::scene::env::EnvImage::load(&e.source, device.info.max_image_dimension_2d).map_err(|err| Error::Input(err.to_string()))?;
            for w in &img.warnings {
                eprintln!("kagami: warning: environment {}: {w}", img.name);
            }
            ibl::GpuEnvironment::new(device, submitter, renderer.env_layout(), Some(&img), e.transform, settings.ibl_params, cache.as_deref())
        }
    }
}

/// Bytes of the Clusters stand-in of a frame made without room for the lists.
const CLUSTERS_STAND_IN_BYTES: u64 = 4096;
/// Bytes of the lists' counts (Clusters.lightCount, at the buffer's start).
const CLUSTER_COUNTS_BYTES: u64 = gpu::CLUSTER_COUNT as u64 * 4;

/// Per-frame uniform data: every instance's ModelCb (dynamic offsets) and the LightCb.
pub struct FrameData {
    model_cb: Buffer,
    light_cb: Buffer,
    punctual: Buffer,
    /// Kept for the descriptor set: the GPU writes and reads it, the host never.
    clusters: Buffer,
    /// Host-readable copy of the lists' counts (present with `has_clusters`).
    cluster_counts: Option<Buffer>,
    /// Whether point and spot lights are binned (FrameSettings::clusters).
    pub clustering: Clustering,
    /// Whether the cluster lists have room (FrameData::new's `clusters`).
    has_clusters: bool,
    /// Whether the last update turned clustering on: the frame then has the binning pass.
    clustered: bool,
    stride: u64,
    _pool: DescriptorPool,
    set: raw::DescriptorSet,
}

impl FrameData {
    /// `clusters`: make room for the cluster lists (13.5 MiB); without it a stand-in is
    /// bound and every frame takes the plain loop, whatever `clustering` says.
    pub fn new(device: &Arc<Device>, renderer: &Renderer, instances: usize, clusters: bool) -> Result<FrameData> {
        let align = device.info.min_uniform_buffer_offset_alignment.max(1);
        let stride = (std::mem::size_of::<gpu::ModelCb>() as u64).next_multiple_of(align);
        let model_cb = Buffer::new(device, "ModelCb", stride * instances.max(1) as u64, raw::BufferUsageFlags::UNIFORM_BUFFER, MemoryLocation::CpuToGpu)?;
        let light_cb = Buffer::new(device, "LightCb", std::mem::size_of::<gpu::LightCb>() as u64, raw::BufferUsageFlags::UNIFORM_BUFFER, MemoryLocation::CpuToGpu)?;
        let punctual_size = std::mem::size_of::<gpu::PunctualLights>() as u64;
        let punctual = Buffer::new(device, "PunctualLights", punctual_size, raw::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::CpuToGpu)?;
        let pool = DescriptorPool::new(device, 1, 2)?;
        let set = pool.allocate(&renderer.frame_layout)?;
        pool.write_buffer(set, gpu::BINDING_PUNCTUAL_LIGHTS, raw::DescriptorType::STORAGE_BUFFER, &punctual, punctual_size);
        let has_clusters = clusters;
        // The stand-in is never read: shading reads the lists only when `clustered` is set.
        let cluster_bytes = if has_clusters { gpu::CLUSTERS_BYTES } else { CLUSTERS_STAND_IN_BYTES };
        let clusters = Buffer::new(device, "Clusters", cluster_bytes, raw::BufferUsageFlags::STORAGE_BUFFER | raw::BufferUsageFlags::TRANSFER_SRC, MemoryLocation::GpuOnly)?;
        let cluster_counts = if has_clusters { Some(Buffer::new(device, "Cluster counts", CLUSTER_COUNTS_BYTES, raw::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?) } else { None };
        pool.write_buffer(set, gpu::BINDING_CLUSTERS, raw::DescriptorType::STORAGE_BUFFER, &clusters, cluster_bytes);
        pool.write_buffer(set, gpu::BINDING_MODEL_CB, raw::DescriptorType::UNIFORM_BUFFER_DYNAMIC, &model_cb, std::mem::size_of::<gpu::ModelCb>() as u64);
        pool.write_buffer(set, gpu::BINDING_LIGHT_CB, raw::DescriptorType::UNIFORM_BUFFER, &light_cb, std::mem::size_of::<gpu::LightCb>() as u64);
        Ok(FrameData { model_cb, light_cb, punctual, clusters, cluster_counts, has_clusters, clustering: Clustering::Auto, clustered: false, stride, _pool: pool, set })
    }

    /// The cluster lists read with `access` (by the passes that shade point and spot
    /// lights), when this frame bins them.
    pub fn clusters_read(&self, access: vk::Access) -> Option<Use<'_>> {
        self.clustered.then(|| Use::buffer(&self.clusters, access))
    }

    /// Appends the copy of this frame's cluster counts to host memory (after the binning
    /// pass and the shading that read them); nothing when not clustered.
    pub fn cluster_counts_pass<'a>(&'a self, graph: &mut graph::Frame<'a>) {
        if let (true, Some(dst)) = (self.clustered, &self.cluster_counts) {
            graph.pass("cluster counts", vec![Use::buffer(&self.clusters, vk::Access::TransferSrc), Use::to_host(dst, vk::Access::TransferDst)], move |rec| {
                rec.copy_buffer(&self.clusters, 0, dst, CLUSTER_COUNTS_BYTES);
                Ok(())
            });
        }
    }

    /// After a frame with `cluster_counts_pass` has finished: the largest count and
    /// the number of clusters over CLUSTER_MAX_LIGHTS.
    pub fn cluster_counts(&self) -> Result<Option<(u32, u32, u64)>> {
        let (true, Some(b)) = (self.clustered, &self.cluster_counts) else { return Ok(None) };
        let bytes = b.mapped()?;
        let counts: Vec<u32> = bytes[..CLUSTER_COUNTS_BYTES as usize].chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        let max = counts.iter().copied().max().unwrap_or(0);
        let over = counts.iter().filter(|&&n| n > gpu::CLUSTER_MAX_LIGHTS).count() as u32;
        let total = counts.iter().map(|&n| n as u64).sum();
        Ok(Some((max, over, total)))
    }

    /// Writes the scene's transforms, lights and camera for a `width`×`height` frame.
    pub fn update(&mut self, scene: &Scene, width: u32, height: u32) -> Result<()> {
        let aspect = width as f32 / height.max(1) as f32;
        let view = scene.camera.world_to_view();
        let proj = scene.camera.view_to_clip(aspect);
        for (i, inst) in scene.instances.iter().enumerate() {
            let cb = gpu::ModelCb::new(inst.model_to_world, view, proj);
            self.model_cb.write(i * self.stride as usize, bytemuck::bytes_of(&cb))?;
        }
        let lights = gpu::LightCb::new(&scene.lights, scene.camera.eye, scene.ambient);
        self.light_cb.write(0, bytemuck::bytes_of(&lights))?;
        let punctual = scene.lights.iter().filter(|l| l.is_punctual()).count().min(gpu::MAX_PUNCTUAL_LIGHTS);
        self.clustered = self.has_clusters && self.clustering.enabled(punctual);
        let c = &scene.camera;
        let view_info = gpu::ClusterView { clustered: self.clustered, world_to_view: view, view_to_clip: proj, near: c.near, far: c.far, width, height };
        self.punctual.write(0, &gpu::punctual_lights(&scene.lights, &view_info))?;
        Ok(())
    }
}

/// The instances a frame draws, in the order drawn: opaque and masked ones in scene order,
/// then blended ones (glTF alphaMode BLEND) back to front: by the view depth of their
/// bounding box centre, farthest first, the usual per-object approximation of the order
/// "over" needs. Instances without a mesh, material or triangles are left out. The
/// visibility buffer's draw table (render/visbuf.rs) lists the same draws in this order.
pub fn draw_order(key: VariantKey, scene: &Scene, res: &SceneResources) -> Vec<usize> {
    let blends = |inst: &crate::scene::Instance| scene.materials.get(inst.material).is_some_and(|m| variant::MaterialState::of(m, None).blends(key.path));
    let drawn = |i: &usize| {
        let inst = &scene.instances[*i];
        res.meshes.get(inst.mesh).is_some_and(|m| m.index_count > 0) && res.material_sets.get(inst.material).is_some() && scene.materials.get(inst.material).is_some()
    };
    let mut order: Vec<usize> = (0..scene.instances.len()).filter(drawn).filter(|&i| !blends(&scene.instances[i])).collect();
    let mut blended: Vec<(f32, usize)> = (0..scene.instances.len())
        .filter(drawn)
        .filter(|&i| blends(&scene.instances[i]))
        .map(|i| {
            let inst = &scene.instances[i];
            let centre = res.meshes.get(inst.mesh).map_or(glam::Vec3::ZERO, |m| m.centre);
            let view = scene.camera.world_to_view().transform_point3(inst.model_to_world.transform_point3(centre));
            // Right-handed view space looks down -Z: the farthest has the most negative z.
            (view.z, i)
        })
        .collect();
    blended.sort_by(|a, b| a.0.total_cmp(&b.0));
    order.extend(blended.into_iter().map(|(_, i)| i));
    order
}

/// Records the forward pass of `scene` into the current rendering scope (or the
/// G-buffer or visibility pass: the same draws). Each instance is drawn with its
/// specialized pipeline when one was prepared, else the all-features one.
pub fn record_draws(rec: &mut vk::CommandRecorder, renderer: &Renderer, key: VariantKey, frame: &FrameData, scene: &Scene, res: &SceneResources, env: &ibl::GpuEnvironment) -> Result<()> {
    let order = draw_order(key, scene, res);
    rec.bind_descriptor_set(raw::PipelineBindPoint::GRAPHICS, &renderer.pipeline_layout, gpu::SET_ENV, env.set, &[]);
    let mut bound: Option<PipelineKey> = None;
    // Global triangle ids: each draw's first is the triangles of the draws before it.
    let mut triangle_base = 0u32;
    for i in order {
        let inst = &scene.instances[i];
        let (Some(mesh), Some(&set), Some(m)) = (res.meshes.get(inst.mesh), res.material_sets.get(inst.material), scene.materials.get(inst.material)) else {
            continue;
        };
        if mesh.index_count == 0 {
            continue;
        }
        let Some(special) = Renderer::specialized_key(key, scene, inst) else { continue };
        let (pk, pipeline) = match renderer.pipelines.get(&special) {
            Some(p) => (special, p),
            None => {
                let generic = Renderer::generic_key(key, scene, inst);
                (generic, renderer.pipelines.get(&generic).ok_or_else(|| Error::Unsupported(format!("no pipeline prepared for {}", special.describe())))?)
            }
        };
        if bound != Some(pk) {
            rec.bind_graphics_pipeline(pipeline);
            bound = Some(pk);
        }
        let pc = gpu::MaterialPc { triangle_base, material_index: inst.material as u32, ..material_pc(m) };
        triangle_base = triangle_base.wrapping_add(mesh.index_count / 3);
        let offset = (i as u64 * frame.stride) as u32;
        rec.bind_descriptor_set(raw::PipelineBindPoint::GRAPHICS, &renderer.pipeline_layout, gpu::SET_FRAME, frame.set, &[offset]);
        rec.bind_descriptor_set(raw::PipelineBindPoint::GRAPHICS, &renderer.pipeline_layout, gpu::SET_MATERIAL, set, &[]);
        rec.push_constants(&renderer.pipeline_layout, gpu::PUSH_STAGES, bytemuck::bytes_of(&pc));
        rec.bind_vertex_buffer(&mesh.vertices);
        if pk.material.state.vertex_color {
            if let Some(colors) = &mesh.colors {
                rec.bind_vertex_buffer_at(gpu::VERTEX_COLOR_BINDING, colors);
            }
        }
        if pk.material.state.uv1 {
            if let Some(uv1) = &mesh.uv1 {
                rec.bind_vertex_buffer_at(gpu::UV1_BINDING, uv1);
            }
        }
        rec.bind_index_buffer(&mesh.indices);
        rec.draw_indexed(mesh.index_count, 0);
    }
    Ok(())
}

/// The push constants of material `m` (the draw's triangle base and the material's index
/// left 0 for the caller).
pub fn material_pc(m: &crate::scene::Material) -> gpu::MaterialPc {
    let e = m.emissive_factor;
    let cutoff = match m.alpha_mode {
        crate::scene::AlphaMode::Mask { cutoff } => cutoff,
        _ => 0.0,
    };
    gpu::MaterialPc {
        albedo_factor: m.albedo_factor,
        emissive_occlusion: [e[0], e[1], e[2], m.occlusion_strength],
        metallic_factor: m.metallic_factor,
        smoothness_factor: m.smoothness_factor,
        normal_scale: m.normal_scale,
        flags: if m.normal.is_some() { gpu::MATERIAL_HAS_NORMAL_MAP } else { 0 },
        alpha_cutoff: cutoff,
        triangle_base: 0,
        material_index: 0,
        pad0: 0,
    }
}

/// Background colour of every frame (linear, alpha 0 marks uncovered pixels).
pub const CLEAR_COLOR: [f32; 4] = [0.0, 0.0, 0.0, 0.0];

/// The target a frame with `settings` draws into: a colour attachment for the forward
/// pass, a storage image for the compute paths.
pub fn offscreen_target(device: &Arc<Device>, settings: &FrameSettings) -> Result<OffscreenTarget> {
    match settings.path {
        RenderPath::Forward => Ok(OffscreenTarget::with_samples(device, settings.width, settings.height, settings.target, settings.samples)?),
        RenderPath::Compute | RenderPath::Gbuffer => {
            compute::check_samples(settings.samples)?;
            Ok(OffscreenTarget::for_compute(device, settings.width, settings.height, settings.target)?)
        }
    }
}

/// What one target's frames own: the per-frame uniforms and cluster lists, the compute
/// path's passes and the background pass. The offscreen renderer and the benchmark own
/// one, the window one per frame slot; `inputs` lends it, with what every frame of the
/// scene shares, to a frame's passes (`FrameInputs`), so that a pass with resources of
/// its own (a shadow map) keeps them here: a field built by `new`, and a line in
/// `scene_passes`.
pub struct FrameResources {
    pub data: FrameData,
    /// The compute path's G-buffer and shading passes (None: forward).
    pub compute: Option<compute::ComputePass>,
    /// The background pass, when the frame has one.
    pub background: Option<background::BackgroundPass>,
}

impl FrameResources {
    /// The resources of `target`'s frames of `scene` under `settings`: uniforms for its
    /// instances, cluster lists when `settings.clusters` bins its lights, the compute
    /// path's passes (their pipelines made by `ComputePass::prepare`), the background.
    pub fn new(device: &Arc<Device>, renderer: &Renderer, scene: &Scene, settings: &FrameSettings, target: &OffscreenTarget) -> Result<FrameResources> {
        let mut own = FrameResources::empty(device, renderer)?;
        own.set_scene(device, renderer, scene, settings.clusters)?;
        own.compute = match settings.path {
            RenderPath::Forward => None,
            RenderPath::Gbuffer => Some(compute::ComputePass::Gbuffer(compute::GbufferPass::new(device, renderer, target, settings.precision)?)),
            RenderPath::Compute => Some(compute::ComputePass::Visbuf(visbuf::VisPass::new(device, renderer, target, settings.precision)?)),
        };
        own.set_background(device, renderer, &target.color, settings.target, settings.background)?;
        Ok(own)
    }

    /// Forward frames of no scene yet (the window's slots before `set_scene`): uniforms
    /// for one instance, no cluster lists, no background.
    pub fn empty(device: &Arc<Device>, renderer: &Renderer) -> Result<FrameResources> {
        Ok(FrameResources { data: FrameData::new(device, renderer, 1, false)?, compute: None, background: None })
    }

    /// Uniforms sized for `scene`'s instances, with cluster lists when `clustering` bins
    /// its point and spot lights (the GPU must be done with the old ones).
    pub fn set_scene(&mut self, device: &Arc<Device>, renderer: &Renderer, scene: &Scene, clustering: Clustering) -> Result<()> {
        let punctual = scene.lights.iter().filter(|l| l.is_punctual()).count();
        self.data = FrameData::new(device, renderer, scene.instances.len(), clustering.enabled(punctual))?;
        self.data.clustering = clustering;
        Ok(())
    }

    /// The background pass over `color` (of `format`), for `background` (the GPU must be
    /// done with the old one).
    pub fn set_background(&mut self, device: &Arc<Device>, renderer: &Renderer, color: &vk::Image, format: ColorFormat, background: Background) -> Result<()> {
        self.background = None;
        self.background = background::BackgroundPass::new(device, renderer.env_layout(), color, format, background)?;
        Ok(())
    }

    /// What the passes of a frame of `scene` read: these resources and what every frame
    /// of the scene shares.
    pub fn inputs<'a>(&'a self, renderer: &'a Renderer, key: VariantKey, scene: &'a Scene, res: &'a SceneResources, env: &'a ibl::GpuEnvironment) -> FrameInputs<'a> {
        FrameInputs { renderer, key, scene, res, env, frame: self }
    }
}

/// The images a frame draws into, whichever target owns them (the offscreen target, the
/// window's HDR target).
#[derive(Clone, Copy)]
pub struct TargetImages<'a> {
    /// The single-sample colour image the frame ends in (the resolve target under MSAA,
    /// the storage image on the compute path).
    pub color: &'a vk::Image,
    /// Under MSAA, the multisampled image drawn into.
    pub color_ms: Option<&'a vk::Image>,
    pub depth: &'a vk::Image,
}

impl<'a> TargetImages<'a> {
    pub fn of(target: &'a OffscreenTarget) -> TargetImages<'a> {
        TargetImages { color: &target.color, color_ms: target.color_ms.as_ref(), depth: &target.depth }
    }
}

/// What the scene passes of a frame read (made by `FrameResources::inputs`).
#[derive(Clone, Copy)]
pub struct FrameInputs<'a> {
    pub renderer: &'a Renderer,
    pub key: VariantKey,
    pub scene: &'a Scene,
    pub res: &'a SceneResources,
    /// The environment (the black stand-in without one).
    pub env: &'a ibl::GpuEnvironment,
    /// The target's own: uniforms, cluster lists, compute and background passes.
    pub frame: &'a FrameResources,
}

/// Appends the passes that leave the finished frame in `targets.color`: the forward pass,
/// or the G-buffer pass, `between` (a timestamp, say; not called on the forward path) and
/// the compute shading pass.
pub fn scene_passes<'a>(graph: &mut graph::Frame<'a>, inp: FrameInputs<'a>, targets: TargetImages<'a>, between: impl FnOnce(&mut vk::CommandRecorder) + 'a) {
    let data = &inp.frame.data;
    if data.clustered {
        // The last frame's shading read the lists this pass overwrites; this frame's
        // shading passes declare their reads (FrameData::clusters_read).
        graph.pass("clusters", vec![Use::buffer(&data.clusters, vk::Access::ComputeStorageWrite)], move |rec| {
            rec.bind_compute_pipeline(&inp.renderer.cluster_pipeline);
            // ModelCb's dynamic offset: any in-range value, the pass does not read it.
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &inp.renderer.cluster_layout, gpu::SET_FRAME, data.set, &[0]);
            rec.dispatch(gpu::CLUSTER_COUNT.div_ceil(gpu::CLUSTER_GROUP_SIZE), 1, 1);
            Ok(())
        });
    }
    match &inp.frame.compute {
        None => {
            let mut uses = vec![Use::overwrite(targets.depth, vk::Access::DepthAttachment), Use::overwrite(targets.color, vk::Access::ColorAttachment)];
            if let Some(ms) = targets.color_ms {
                uses.push(Use::overwrite(ms, vk::Access::ColorAttachment));
            }
            uses.extend(inp.env.images().map(|i| Use::keep(i, vk::Access::FragmentSampled)));
            uses.extend(data.clusters_read(vk::Access::FragmentStorageRead));
            graph.pass("forward", uses, move |rec| {
                match targets.color_ms {
                    None => rec.begin_rendering(targets.color, CLEAR_COLOR, Some(targets.depth)),
                    // The resolve writes `color` at COLOR_ATTACHMENT_OUTPUT, as a plain pass would.
                    Some(ms) => rec.begin_rendering_resolved(ms, Some(targets.color), CLEAR_COLOR, Some(targets.depth)),
                }
                record_draws(rec, inp.renderer, inp.key, &inp.frame.data, inp.scene, inp.res, inp.env)?;
                rec.end_rendering();
                Ok(())
            });
            // `between` marks the G-buffer/shading boundary, which the forward path lacks.
            drop(between);
        }
        Some(pass) => pass.passes(graph, inp, targets, between),
    }
    if let Some(bg) = &inp.frame.background {
        bg.pass(graph, inp, targets.color);
    }
}

/// Records a whole frame: the scene passes, then what `output` appends (the readback of
/// an offscreen target, the window's present pass), with every barrier derived from the
/// passes' declared accesses. The offscreen, benchmark, window and compute paths all
/// record through here.
pub fn record_frame<'a>(
    rec: &mut vk::CommandRecorder,
    inp: FrameInputs<'a>,
    targets: TargetImages<'a>,
    between: impl FnOnce(&mut vk::CommandRecorder) + 'a,
    output: impl FnOnce(&mut graph::Frame<'a>) -> Result<()>,
) -> Result<()> {
    let mut g = graph::Frame::new();
    scene_passes(&mut g, inp, targets, between);
    output(&mut g)?;
    g.record(rec)
}

/// The readback pass of an offscreen target: its colour image copied to host memory.
pub fn readback_pass<'a>(graph: &mut graph::Frame<'a>, target: &'a OffscreenTarget) -> Result<()> {
    let buffer = target.readback_buffer()?;
    graph.pass("readback", vec![Use::keep(&target.color, vk::Access::TransferSrc), Use::to_host(buffer, vk::Access::TransferDst)], move |rec| {
        rec.copy_image_to_buffer(&target.color, buffer);
        Ok(())
    });
    Ok(())
}
