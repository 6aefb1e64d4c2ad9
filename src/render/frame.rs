//! One frame: its per-frame uniforms and cluster lists (`FrameData`), what a target's
//! frames own (`FrameResources`) and lend to the passes (`FrameInputs`), and the pass
//! list every path records through (`scene_passes`, `record_frame`).

use super::clusters::{CLUSTERS_STAND_IN_BYTES, CLUSTER_COUNTS_BYTES};
use super::ao::{self, AoImages, AoPipelines, AoSettings};
use super::shadow::{self, ShadowMaps, ShadowSettings};
use super::transmission::{self, ScreenCopy};
use super::{background, clusters, compute, forward, gpu, graph, ibl, Background, Clustering, Error, FrameSettings, IblMode, RenderPath, Renderer, Result, SceneResources, Use, UploadStats, VariantKey};
use crate::scene::Scene;
use crate::vk::{self, Buffer, ColorFormat, DescriptorPool, Device, OffscreenTarget, Submitter};
use ash::vk as raw;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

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
    /// The shadow maps of the last frame (ShadowMaps::describe).
    pub shadows: Option<String>,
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
            // A large HDR's decode and a cold prefilter take seconds on a CPU driver.
            let _progress = crate::diag::Activity::start(format!("loading and prefiltering the environment {}", e.source.describe()));
            let max = device.info.max_image_dimension_2d;
            // Split at load (cli/render.rs: its sun is a light of the scene): lit by the
            // map without it, showing the map as loaded.
            if let Some(split) = e.split.as_deref() {
                if split.original.width > max || split.original.height > max {
                    return Err(Error::Unsupported(format!(
                        "environment {} is {}x{}, larger than device '{}' allows ({max}) with its sun split out: use --env-sun off (the map is then downsampled)",
                        split.original.name, split.original.width, split.original.height, device.info.name
                    )));
                }
                return ibl::GpuEnvironment::with_background(device, submitter, renderer.env_layout(), Some(&split.remainder), Some(&split.original), e.transform, settings.ibl_params, cache.as_deref());
            }
            // Read already at load (its warnings said then), if the device takes its size.
            if let Some(img) = e.loaded.as_deref().filter(|i| i.width <= max && i.height <= max) {
                return ibl::GpuEnvironment::new(device, submitter, renderer.env_layout(), Some(img), e.transform, settings.ibl_params, cache.as_deref());
            }
            let img = crate::scene::env::EnvImage::load(&e.source, max).map_err(|err| Error::Input(err.to_string()))?;
            for w in &img.warnings {
                crate::diag::warn(format!("environment {}: {w}", img.name));
            }
            ibl::GpuEnvironment::new(device, submitter, renderer.env_layout(), Some(&img), e.transform, settings.ibl_params, cache.as_deref())
        }
    }
}

/// Per-frame uniform data: every instance's ModelCb (dynamic offsets) and the LightCb.
pub struct FrameData {
    pub(super) model_cb: Buffer,
    pub(super) light_cb: Buffer,
    pub(super) punctual: Buffer,
    /// Kept for the descriptor set: the GPU writes and reads it, the host never.
    pub(super) clusters: Buffer,
    /// Host-readable copy of the lists' counts (present with `has_clusters`).
    pub(super) cluster_counts: Option<Buffer>,
    /// Whether point and spot lights are binned (FrameSettings::clusters).
    pub clustering: Clustering,
    /// Whether the cluster lists have room (FrameData::new's `clusters`).
    pub(super) has_clusters: bool,
    /// Whether the last update turned clustering on: the frame then has the binning pass.
    pub(super) clustered: bool,
    pub(super) stride: u64,
    /// The shadow maps the frame's lights are shadowed by (the stand-in without).
    pub shadows: ShadowMaps,
    /// How they are made (FrameSettings::shadows).
    pub shadow_settings: ShadowSettings,
    /// The frame's ambient occlusion (the stand-in without).
    pub ao: AoImages,
    /// How it is made (FrameSettings::ao).
    pub ao_settings: AoSettings,
    /// The occlusion passes' pipelines, built when occlusion is first turned on.
    ao_pipelines: Option<Arc<AoPipelines>>,
    /// On the compute paths, the target's depth, which the occlusion reads after the
    /// geometry pass (None: the occlusion draws a prepass of its own).
    pub(super) ao_geometry_depth: Option<raw::ImageView>,
    /// The opaque frame's copy that transmissive surfaces look through (the stand-in
    /// unless `transmits`).
    pub screen: ScreenCopy,
    /// The frames draw transmissive surfaces on the forward path: they make the copy.
    pub transmits: bool,
    /// The played scene's joint matrices and morph weights this frame (render/skin.rs).
    pub poses: super::skin::PoseBuffer,
    /// The scene's world bounds, which the light projections fit (None: no geometry).
    pub(super) bounds: Option<(glam::Vec3, glam::Vec3)>,
    /// Each instance's world bounds, against which the shadow pass culls casters.
    pub(super) instance_bounds: Vec<Option<(glam::Vec3, glam::Vec3)>>,
    device: Arc<Device>,
    pub(super) _pool: DescriptorPool,
    pub(super) set: raw::DescriptorSet,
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
        // Four storage buffers: the punctual lights, the clusters, the shadow layers and depths.
        let pool = DescriptorPool::new(device, 1, 4)?;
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
        let shadows = ShadowMaps::new(device, 1, 0, false)?;
        let ao = AoImages::stand_in(device)?;
        let screen = ScreenCopy::stand_in(device)?;
        let data = FrameData {
            model_cb,
            light_cb,
            punctual,
            clusters,
            cluster_counts,
            has_clusters,
            clustering: Clustering::Auto,
            clustered: false,
            stride,
            shadows,
            shadow_settings: ShadowSettings::OFF,
            ao,
            ao_settings: AoSettings::OFF,
            ao_pipelines: None,
            ao_geometry_depth: None,
            screen,
            transmits: false,
            poses: super::skin::PoseBuffer::empty(),
            bounds: None,
            instance_bounds: Vec::new(),
            device: device.clone(),
            _pool: pool,
            set,
        };
        data.write_shadow_descriptors();
        data.write_ao_descriptor();
        data.write_screen_descriptor();
        Ok(data)
    }

    fn write_screen_descriptor(&self) {
        self._pool.write_combined(self.set, gpu::BINDING_SCREEN, &self.screen.image, &self.screen.sampler);
    }

    /// The opaque frame's copy for a `width`x`height` frame: made (or remade at a new
    /// size) when the frames transmit, the stand-in when they no longer do (the GPU is
    /// done with this frame's resources whenever they are updated).
    fn update_screen(&mut self, width: u32, height: u32) -> Result<()> {
        if !self.transmits {
            if self.screen.active() {
                self.screen = ScreenCopy::stand_in(&self.device)?;
                self.write_screen_descriptor();
            }
            return Ok(());
        }
        if !self.screen.fits(width, height) {
            self.screen = ScreenCopy::new(&self.device, width, height)?;
            self.write_screen_descriptor();
        }
        Ok(())
    }

    fn write_ao_descriptor(&self) {
        self._pool.write_combined(self.set, gpu::BINDING_AO, &self.ao.image, &self.ao.sampler);
    }

    /// The frame's occlusion for a `width`x`height` frame of `scene`: new images when the
    /// size changed or occlusion was turned on, the stand-in when it was turned off (the
    /// GPU is done with this frame's resources whenever they are updated).
    fn update_ao(&mut self, scene: &Scene, width: u32, height: u32) -> Result<()> {
        if !self.ao_settings.mode.enabled() {
            if self.ao.active() {
                self.ao = AoImages::stand_in(&self.device)?;
                self.write_ao_descriptor();
            }
            return Ok(());
        }
        if !self.ao.fits(width, height, self.ao_settings.resolution, self.ao_geometry_depth) {
            let pipelines = match &self.ao_pipelines {
                Some(p) => p.clone(),
                None => {
                    let p = Arc::new(AoPipelines::new(&self.device)?);
                    self.ao_pipelines = Some(p.clone());
                    p
                }
            };
            self.ao = AoImages::new(&self.device, pipelines, width, height, self.ao_settings.resolution, self.ao_geometry_depth)?;
            self.write_ao_descriptor();
        }
        self.ao.update(scene, self.ao_settings.radius);
        Ok(())
    }

    fn write_shadow_descriptors(&self) {
        self._pool.write_buffer(self.set, gpu::BINDING_SHADOWS, raw::DescriptorType::STORAGE_BUFFER, &self.shadows.buffer, shadow::SHADOWS_BYTES);
        self._pool.write_combined(self.set, gpu::BINDING_SHADOW_MAP, &self.shadows.image, &self.shadows.sampler);
        // The depths of the compute rasterizer, or the layers' buffer as a stand-in (never
        // read: Shadows.depthsInBuffer is 0 then).
        let depths = self.shadows.compute.as_ref().map_or(&self.shadows.buffer, |c| c.depths());
        self._pool.write_buffer(self.set, gpu::BINDING_SHADOW_DEPTHS, raw::DescriptorType::STORAGE_BUFFER, depths, depths.size);
    }

    /// The shadow maps' settings, and the scene bounds their projections fit.
    pub fn set_shadows(&mut self, settings: ShadowSettings, scene: &Scene) {
        self.shadow_settings = settings;
        self.instance_bounds = if settings.enabled { shadow::instance_bounds(scene) } else { Vec::new() };
        self.bounds = self.instance_bounds.iter().flatten().copied().reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)));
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
        // The lights' shadow layers: new maps when they outgrow these (the GPU is done with
        // this frame's resources whenever they are updated).
        let plan = shadow::plan(&scene.lights, &self.shadow_settings);
        if plan.left_out > 0 {
            crate::diag::warn(format!(
                "{} of the scene's lights cast no shadow: shadow maps hold {} directional lights and {} layers in all (a directional light takes --shadow-cascades, a spot light 1, a point light 6)",
                plan.left_out,
                shadow::MAX_SHADOWED_DIRECTIONAL,
                gpu::MAX_SHADOW_LAYERS
            ));
        }
        let size = self.shadow_settings.map_size_on(self.device.info.kind);
        // The compute rasterizer's depths are one storage buffer: maps larger than the
        // device lets a shader address at once are the rasterizer's.
        let want = self.shadow_settings.raster.compute_on(self.device.info.kind);
        let depth_bytes = plan.layers as u64 * size as u64 * size as u64 * 4;
        let compute = want && depth_bytes <= self.device.info.max_storage_buffer_range as u64;
        if !self.shadows.fits(&plan, size, compute) {
            if want && !compute && self.shadow_settings.raster == shadow::raster::ShadowRaster::Compute {
                crate::diag::warn(format!(
                    "--shadow-raster compute: {} layers of {size}² need {depth_bytes} bytes of depths, more than this device's largest storage buffer ({} bytes); the rasterizer draws them",
                    plan.layers, self.device.info.max_storage_buffer_range
                ));
            }
            self.shadows = ShadowMaps::new(&self.device, size, plan.layers, compute)?;
            self.write_shadow_descriptors();
        }
        let first = plan.first.clone();
        let settings = ShadowSettings { map_size: size, ..self.shadow_settings };
        self.shadows.update(scene, plan, aspect, self.bounds, &settings)?;
        self.update_ao(scene, width, height)?;
        self.update_screen(width, height)?;
        self.poses.write(&self.device, &scene.poses)?;
        let lights = gpu::LightCb::new(&scene.lights, &first, scene.camera.eye, scene.ambient);
        self.light_cb.write(0, bytemuck::bytes_of(&lights))?;
        let punctual = scene.lights.iter().filter(|l| l.is_punctual()).count().min(gpu::MAX_PUNCTUAL_LIGHTS);
        self.clustered = self.has_clusters && self.clustering.enabled(punctual);
        let c = &scene.camera;
        let view_info = gpu::ClusterView { clustered: self.clustered, world_to_view: view, view_to_clip: proj, near: c.near, far: c.far, width, height };
        self.punctual.write(0, &gpu::punctual_lights(&scene.lights, &first, &view_info))?;
        Ok(())
    }
}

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
        own.set_scene(device, renderer, scene, settings.clusters, settings.shadows)?;
        own.data.ao_settings = settings.ao;
        own.data.ao_geometry_depth = (settings.path != RenderPath::Forward).then_some(target.depth.view);
        own.data.transmits &= settings.path == RenderPath::Forward;
        if let Some(w) = transmission::compute_warning(scene, settings.path) {
            crate::diag::warn(w);
        }
        own.compute = match settings.path {
            RenderPath::Forward => None,
            RenderPath::Gbuffer => Some(compute::ComputePass::Gbuffer(compute::GbufferPass::new(device, renderer, target, settings.precision)?)),
            RenderPath::Compute => Some(compute::ComputePass::Visbuf(compute::VisPass::new(device, renderer, target, settings.precision)?)),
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
    /// its point and spot lights and shadow maps by `shadows` (the GPU must be done with
    /// the old ones).
    pub fn set_scene(&mut self, device: &Arc<Device>, renderer: &Renderer, scene: &Scene, clustering: Clustering, shadows: ShadowSettings) -> Result<()> {
        let punctual = scene.lights.iter().filter(|l| l.is_punctual()).count();
        self.data = FrameData::new(device, renderer, scene.instances.len(), clustering.enabled(punctual))?;
        self.data.clustering = clustering;
        self.data.set_shadows(shadows, scene);
        self.data.transmits = transmission::scene_transmits(scene);
        Ok(())
    }

    /// The background pass over `color` (of `format`), for `background` (the GPU must be
    /// done with the old one).
    pub fn set_background(&mut self, device: &Arc<Device>, renderer: &Renderer, color: &vk::Image, format: ColorFormat, background: Background) -> Result<()> {
        self.background = None;
        self.background = background::BackgroundPass::new(device, renderer, color, format, background)?;
        Ok(())
    }

    /// What the passes of a frame of `scene` read: these resources and what every frame
    /// of the scene shares.
    pub fn inputs<'a>(&'a self, renderer: &'a Renderer, key: VariantKey, scene: &'a Scene, res: &'a SceneResources, env: &'a ibl::GpuEnvironment) -> FrameInputs<'a> {
        FrameInputs { renderer, key, scene, res, env, frame: self, shadows_recorded: false }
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
    /// The skinning, shadow and occlusion passes were recorded already (the benchmark
    /// times them on their own).
    pub shadows_recorded: bool,
}

/// Appends the passes that leave the finished frame in `targets.color`: the forward pass,
/// or the G-buffer pass, `between` (a timestamp, say; not called on the forward path) and
/// the compute shading pass.
pub fn scene_passes<'a>(graph: &mut graph::Frame<'a>, inp: FrameInputs<'a>, targets: TargetImages<'a>, between: impl FnOnce(&mut vk::CommandRecorder) + 'a) {
    clusters::pass(graph, inp);
    if !inp.shadows_recorded {
        super::skin::pass(graph, inp);
        shadow::pass(graph, inp);
        ao::pass(graph, inp);
    }
    match &inp.frame.compute {
        None => {
            forward::pass(graph, inp, targets);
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
