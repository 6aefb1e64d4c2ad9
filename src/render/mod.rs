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
pub mod present;
mod resources;
mod variant;
pub mod visbuf;

pub use resources::{ColorMode, SceneResources, TextureCache, UploadStats};
pub use variant::{IblMode, MaterialVariant, PipelineKey, Precision, RenderPath, VariantKey};
pub use graph::ImageUse;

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

/// Layouts and pipelines of the forward pass.
pub struct Renderer {
    device: Arc<Device>,
    frame_layout: DescriptorSetLayout,
    /// cluster_bin.comp: bins the point and spot lights into the cluster lists (set 0 only).
    cluster_layout: PipelineLayout,
    cluster_pipeline: vk::ComputePipeline,
    material_layout: DescriptorSetLayout,
    /// The environment's set (ibl.rs), set SET_ENV of the scene and shading layouts.
    env_layout: DescriptorSetLayout,
    pipeline_layout: PipelineLayout,
    vertex: ShaderModule,
    fragment: ShaderModule,
    /// The fp16 fragment shader, created when a pipeline first needs it.
    fragment_fp16: Option<ShaderModule>,
    /// The G-buffer path's fragment stage, loaded when a gbuffer key is first built.
    gbuffer_fragment: Option<ShaderModule>,
    /// The visibility pass's fragment stage, loaded when a compute key is first built.
    vis_fragment: Option<ShaderModule>,
    /// The `.vcolor` shader variants (glTF COLOR_0), loaded when a pipeline first needs one.
    vertex_color_modules: HashMap<String, ShaderModule>,
    pipelines: HashMap<PipelineKey, GraphicsPipeline>,
}

fn shader(device: &Arc<Device>, name: &str) -> Result<ShaderModule> {
    let spv = crate::shaders::get(name).ok_or_else(|| Error::MissingShader(name.into()))?;
    Ok(ShaderModule::new(device, name, spv)?)
}

impl Renderer {
    pub fn new(device: &Arc<Device>) -> Result<Renderer> {
        let vf = raw::ShaderStageFlags::VERTEX | raw::ShaderStageFlags::FRAGMENT;
        let frame_layout = DescriptorSetLayout::new(
            device,
            &[
                LayoutBinding { binding: gpu::BINDING_MODEL_CB, ty: raw::DescriptorType::UNIFORM_BUFFER_DYNAMIC, stages: vf },
                // The compute path's shading pass reads the lights too.
                LayoutBinding { binding: gpu::BINDING_LIGHT_CB, ty: raw::DescriptorType::UNIFORM_BUFFER, stages: vf | raw::ShaderStageFlags::COMPUTE },
                // Point and spot lights: the forward pass's and the shading pass's loops.
                LayoutBinding { binding: gpu::BINDING_PUNCTUAL_LIGHTS, ty: raw::DescriptorType::STORAGE_BUFFER, stages: raw::ShaderStageFlags::FRAGMENT | raw::ShaderStageFlags::COMPUTE },
                // The cluster lists: written by the binning pass, read by both loops.
                LayoutBinding { binding: gpu::BINDING_CLUSTERS, ty: raw::DescriptorType::STORAGE_BUFFER, stages: raw::ShaderStageFlags::FRAGMENT | raw::ShaderStageFlags::COMPUTE },
            ],
        )?;
        let cluster_layout = PipelineLayout::new(device, &[&frame_layout], 0, raw::ShaderStageFlags::COMPUTE)?;
        let cluster_module = shader(device, "cluster_bin.comp")?;
        let cluster_pipeline = vk::ComputePipeline::new(device, &cluster_module, &vk::SpecConstants(Vec::new()), &cluster_layout)?;
        // The visibility buffer's shading pass binds the material's set too.
        let fs = raw::ShaderStageFlags::FRAGMENT | raw::ShaderStageFlags::COMPUTE;
        let material_layout = DescriptorSetLayout::new(
            device,
            &[
                LayoutBinding { binding: gpu::BINDING_ALBEDO, ty: raw::DescriptorType::SAMPLED_IMAGE, stages: fs },
                LayoutBinding { binding: gpu::BINDING_NORMAL, ty: raw::DescriptorType::SAMPLED_IMAGE, stages: fs },
                LayoutBinding { binding: gpu::BINDING_METALLIC_SMOOTH, ty: raw::DescriptorType::SAMPLED_IMAGE, stages: fs },
                LayoutBinding { binding: gpu::BINDING_SAMPLER, ty: raw::DescriptorType::SAMPLER, stages: fs },
                LayoutBinding { binding: gpu::BINDING_OCCLUSION, ty: raw::DescriptorType::SAMPLED_IMAGE, stages: fs },
                LayoutBinding { binding: gpu::BINDING_EMISSIVE, ty: raw::DescriptorType::SAMPLED_IMAGE, stages: fs },
                LayoutBinding { binding: gpu::BINDING_NORMAL_SAMPLER, ty: raw::DescriptorType::SAMPLER, stages: fs },
                LayoutBinding { binding: gpu::BINDING_METALLIC_SMOOTH_SAMPLER, ty: raw::DescriptorType::SAMPLER, stages: fs },
                LayoutBinding { binding: gpu::BINDING_OCCLUSION_SAMPLER, ty: raw::DescriptorType::SAMPLER, stages: fs },
                LayoutBinding { binding: gpu::BINDING_EMISSIVE_SAMPLER, ty: raw::DescriptorType::SAMPLER, stages: fs },
                LayoutBinding { binding: gpu::BINDING_MATERIAL_UB, ty: raw::DescriptorType::UNIFORM_BUFFER, stages: fs },
                LayoutBinding { binding: gpu::BINDING_CLEARCOAT, ty: raw::DescriptorType::SAMPLED_IMAGE, stages: fs },
                LayoutBinding { binding: gpu::BINDING_CLEARCOAT_ROUGHNESS, ty: raw::DescriptorType::SAMPLED_IMAGE, stages: fs },
                LayoutBinding { binding: gpu::BINDING_CLEARCOAT_NORMAL, ty: raw::DescriptorType::SAMPLED_IMAGE, stages: fs },
                LayoutBinding { binding: gpu::BINDING_CLEARCOAT_SAMPLER, ty: raw::DescriptorType::SAMPLER, stages: fs },
                LayoutBinding { binding: gpu::BINDING_CLEARCOAT_ROUGHNESS_SAMPLER, ty: raw::DescriptorType::SAMPLER, stages: fs },
                LayoutBinding { binding: gpu::BINDING_CLEARCOAT_NORMAL_SAMPLER, ty: raw::DescriptorType::SAMPLER, stages: fs },
                LayoutBinding { binding: gpu::BINDING_SHEEN_COLOR, ty: raw::DescriptorType::SAMPLED_IMAGE, stages: fs },
                LayoutBinding { binding: gpu::BINDING_SHEEN_ROUGHNESS, ty: raw::DescriptorType::SAMPLED_IMAGE, stages: fs },
                LayoutBinding { binding: gpu::BINDING_SHEEN_COLOR_SAMPLER, ty: raw::DescriptorType::SAMPLER, stages: fs },
                LayoutBinding { binding: gpu::BINDING_SHEEN_ROUGHNESS_SAMPLER, ty: raw::DescriptorType::SAMPLER, stages: fs },
            ],
        )?;
        let env_layout = ibl::env_set_layout(device)?;
        let pipeline_layout = PipelineLayout::new(
            device,
            &[&frame_layout, &material_layout, &env_layout],
            std::mem::size_of::<gpu::MaterialPc>() as u32,
            gpu::PUSH_STAGES,
        )?;
        Ok(Renderer {
            device: device.clone(),
            cluster_layout,
            cluster_pipeline,
            vertex: shader(device, "mesh.vert")?,
            fragment: shader(device, "mesh.frag")?,
            fragment_fp16: None,
            gbuffer_fragment: None,
            vis_fragment: None,
            vertex_color_modules: HashMap::new(),
            frame_layout,
            material_layout,
            env_layout,
            pipeline_layout,
            pipelines: HashMap::new(),
        })
    }

    pub fn material_layout(&self) -> &DescriptorSetLayout {
        &self.material_layout
    }

    pub fn env_layout(&self) -> &DescriptorSetLayout {
        &self.env_layout
    }

    /// Swaps in new forward-pass shader code (hot reload) and drops every pipeline; the
    /// next `prepare` rebuilds them. On error the old modules and pipelines stay. The
    /// caller makes sure no submitted frame still uses the old pipelines.
    pub fn replace_shaders(&mut self, vertex_spv: &[u8], fragment_spv: &[u8]) -> Result<()> {
        let vertex = ShaderModule::new(&self.device, "mesh.vert", vertex_spv)?;
        let fragment = ShaderModule::new(&self.device, "mesh.frag", fragment_spv)?;
        self.pipelines.clear();
        self.vertex = vertex;
        self.fragment = fragment;
        self.fragment_fp16 = None;
        self.vertex_color_modules.clear();
        Ok(())
    }

    /// Builds the all-features pipeline of `key` unless it exists (every scene can be drawn
    /// with it). Returns whether it was built.
    pub fn prepare(&mut self, key: VariantKey) -> Result<bool> {
        self.build(PipelineKey::generic(key))
    }

    /// The specialized pipeline an instance of `material` in `scene` is drawn with. The
    /// G-buffer and visibility passes have no light loop: one pipeline per material
    /// whatever the light count.
    pub fn specialized_key(key: VariantKey, scene: &Scene, inst: &crate::scene::Instance) -> Option<PipelineKey> {
        let material = scene.materials.get(inst.material)?;
        let lights = match key.path {
            RenderPath::Forward => Some(gpu::directional_count(&scene.lights) as u32),
            RenderPath::Compute | RenderPath::Gbuffer => None,
        };
        let variant = MaterialVariant { state: variant::MaterialState::of_instance(scene, inst), ..MaterialVariant::of(material, scene.meshes.get(inst.mesh)) };
        Some(PipelineKey { frame: key, material: variant, lights, punctual: scene.has_punctual_lights() })
    }

    /// The all-features pipeline an instance falls back to: every map, the loop over
    /// LightCb, and the instance's material state (culling, blending, shader variant).
    pub fn generic_key(key: VariantKey, scene: &Scene, inst: &crate::scene::Instance) -> PipelineKey {
        PipelineKey::generic_with(key, variant::MaterialState::of_instance(scene, inst))
    }

    /// Builds the pipelines `scene` uses: one per distinct specialized key of its
    /// instances, or the all-features one when `specialize` is off. Returns the ones built.
    pub fn prepare_scene(&mut self, key: VariantKey, scene: &Scene, specialize: bool) -> Result<Vec<PipelineKey>> {
        let mut built = Vec::new();
        if !specialize {
            if self.prepare(key)? {
                built.push(PipelineKey::generic(key));
            }
            for inst in &scene.instances {
                let pk = Renderer::generic_key(key, scene, inst);
                if self.build(pk)? {
                    built.push(pk);
                }
            }
            return Ok(built);
        }
        for inst in &scene.instances {
            let Some(pk) = Renderer::specialized_key(key, scene, inst) else { continue };
            if self.build(pk)? {
                built.push(pk);
            }
        }
        Ok(built)
    }

    fn build(&mut self, key: PipelineKey) -> Result<bool> {
        if self.pipelines.contains_key(&key) {
            return Ok(false);
        }
        if key.frame.path.is_compute() {
            compute::check_samples(key.frame.samples)?;
        }
        if key.frame.path == RenderPath::Gbuffer && self.gbuffer_fragment.is_none() {
            self.gbuffer_fragment = Some(shader(&self.device, "gbuffer.frag")?);
        }
        if key.frame.path == RenderPath::Compute && self.vis_fragment.is_none() {
            self.vis_fragment = Some(shader(&self.device, "vis.frag")?);
        }
        key.frame.precision.check(&self.device.info)?;
        if key.frame.path == RenderPath::Forward && key.frame.precision == Precision::F16 && self.fragment_fp16.is_none() {
            self.fragment_fp16 = Some(shader(&self.device, &Precision::F16.shader_name("mesh.frag"))?);
        }
        let state = key.material.state;
        // The vertex-stream variants (build.rs): NAME.vcolor.uv1(.fp16).EXT and subsets.
        let tags: String = [(state.vertex_color, ".vcolor"), (state.uv1, ".uv1")].iter().filter(|t| t.0).map(|t| t.1).collect();
        let variant_names = (!tags.is_empty()).then(|| {
            let fragment = match (key.frame.path, key.frame.precision) {
                (RenderPath::Gbuffer, _) => format!("gbuffer{tags}.frag"),
                (RenderPath::Compute, _) => format!("vis{tags}.frag"),
                (RenderPath::Forward, p) => p.shader_name(&format!("mesh{tags}.frag")),
            };
            (format!("mesh{tags}.vert"), fragment)
        });
        if let Some((v, f)) = &variant_names {
            for name in [v, f] {
                if !self.vertex_color_modules.contains_key(name) {
                    let m = shader(&self.device, name)?;
                    self.vertex_color_modules.insert(name.clone(), m);
                }
            }
        }
        let target = [key.frame.target.vk()];
        let gbuffer = [gpu::GBUFFER_FORMAT; gpu::GBUFFER_TARGETS];
        let ids = [visbuf::VISBUF_FORMAT];
        // The G-buffer pass computes no BRDF, so it is the same at either precision; the
        // compute shading pass picks its precision (compute.rs).
        let (mut fragment, color_formats): (&ShaderModule, &[raw::Format]) = match (key.frame.path, key.frame.precision) {
            (RenderPath::Gbuffer, _) => (self.gbuffer_fragment.as_ref().ok_or_else(|| Error::MissingShader("gbuffer.frag".into()))?, &gbuffer),
            (RenderPath::Compute, _) => (self.vis_fragment.as_ref().ok_or_else(|| Error::MissingShader("vis.frag".into()))?, &ids),
            (RenderPath::Forward, Precision::F32) => (&self.fragment, &target),
            (RenderPath::Forward, Precision::F16) => (self.fragment_fp16.as_ref().ok_or_else(|| Error::MissingShader("mesh.fp16.frag".into()))?, &target),
        };
        let mut vertex = &self.vertex;
        let mut extra_streams = Vec::new();
        if state.vertex_color {
            extra_streams.push((gpu::LOC_COLOR, gpu::VERTEX_COLOR_BINDING, raw::Format::R32G32B32A32_SFLOAT, gpu::VERTEX_COLOR_STRIDE));
        }
        if state.uv1 {
            extra_streams.push((gpu::LOC_UV1, gpu::UV1_BINDING, raw::Format::R32G32_SFLOAT, gpu::UV1_STRIDE));
        }
        if let Some((v, f)) = &variant_names {
            vertex = self.vertex_color_modules.get(v).ok_or_else(|| Error::MissingShader(v.clone()))?;
            fragment = self.vertex_color_modules.get(f).ok_or_else(|| Error::MissingShader(f.clone()))?;
        }
        let extra_streams = extra_streams.as_slice();
        let spec = key.spec_constants();
        let attributes = gpu::vertex_attributes();
        let p = GraphicsPipeline::new(
            &self.device,
            &GraphicsPipelineDesc {
                vertex,
                fragment,
                spec: &spec,
                layout: &self.pipeline_layout,
                vertex_stride: gpu::VERTEX_STRIDE,
                attributes: &attributes,
                color_formats,
                depth_format: Some(vk::target::DEPTH_FORMAT),
                // glTF doubleSided: both faces drawn.
                cull: if state.double_sided { raw::CullModeFlags::NONE } else { raw::CullModeFlags::BACK },
                samples: key.frame.samples,
                blend_over: state.blends(key.frame.path),
                extra_streams,
                front_face_clockwise: state.mirrored,
            },
        )?;
        self.pipelines.insert(key, p);
        Ok(true)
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

    /// Writes the scene's transforms, lights and camera for a `width`×`height` frame.
    /// Records the copy of this frame's cluster counts to host memory (after the
    /// binning pass and the shading that read them); nothing when not clustered.
    pub fn record_cluster_counts(&self, rec: &mut vk::CommandRecorder) {
        if let (true, Some(dst)) = (self.clustered, &self.cluster_counts) {
            rec.memory(vk::MemoryAccess::COMPUTE_WRITE, vk::MemoryAccess::TRANSFER_READ);
            rec.copy_buffer(&self.clusters, 0, dst, CLUSTER_COUNTS_BYTES);
            rec.memory(vk::MemoryAccess::TRANSFER_WRITE, vk::MemoryAccess::HOST_READ);
        }
    }

    /// After a frame with `record_cluster_counts` has finished: the largest count and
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
/// pass, a storage image for the compute path (with the path's G-buffer and shading
/// pass, whose pipeline the caller prepares).
pub fn offscreen_target(device: &Arc<Device>, renderer: &Renderer, settings: &FrameSettings) -> Result<(OffscreenTarget, Option<compute::ComputePass>)> {
    match settings.path {
        RenderPath::Forward => Ok((OffscreenTarget::with_samples(device, settings.width, settings.height, settings.target, settings.samples)?, None)),
        RenderPath::Compute | RenderPath::Gbuffer => {
            compute::check_samples(settings.samples)?;
            let target = OffscreenTarget::for_compute(device, settings.width, settings.height, settings.target)?;
            let pass = match settings.path {
                RenderPath::Gbuffer => compute::ComputePass::Gbuffer(compute::GbufferPass::new(device, renderer, &target, settings.precision)?),
                _ => compute::ComputePass::Visbuf(visbuf::VisPass::new(device, renderer, &target, settings.precision)?),
            };
            Ok((target, Some(pass)))
        }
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

/// What the scene passes of a frame read.
#[derive(Clone, Copy)]
pub struct FrameInputs<'a> {
    pub renderer: &'a Renderer,
    /// The compute path's G-buffer and shading pass (None: forward).
    pub compute: Option<&'a compute::ComputePass>,
    pub key: VariantKey,
    pub frame: &'a FrameData,
    pub scene: &'a Scene,
    pub res: &'a SceneResources,
    /// The environment (the black stand-in without one).
    pub env: &'a ibl::GpuEnvironment,
    /// The background pass, when the frame has one.
    pub background: Option<&'a background::BackgroundPass>,
}

/// Appends the passes that leave the finished frame in `targets.color`: the forward pass,
/// or the G-buffer pass, `between` (a timestamp, say; not called on the forward path) and
/// the compute shading pass.
pub fn scene_passes<'a>(graph: &mut graph::Frame<'a>, inp: FrameInputs<'a>, targets: TargetImages<'a>, between: impl FnOnce(&mut vk::CommandRecorder) + 'a) {
    if inp.frame.clustered {
        graph.pass("clusters", Vec::new(), move |rec| {
            // The last frame's shading read the lists this pass overwrites.
            rec.memory(vk::MemoryAccess::SHADER_READ, vk::MemoryAccess::COMPUTE_WRITE);
            rec.bind_compute_pipeline(&inp.renderer.cluster_pipeline);
            // ModelCb's dynamic offset: any in-range value, the pass does not read it.
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &inp.renderer.cluster_layout, gpu::SET_FRAME, inp.frame.set, &[0]);
            rec.dispatch(gpu::CLUSTER_COUNT.div_ceil(gpu::CLUSTER_GROUP_SIZE), 1, 1);
            rec.memory(vk::MemoryAccess::COMPUTE_WRITE, vk::MemoryAccess::SHADER_READ);
            Ok(())
        });
    }
    match inp.compute {
        None => {
            let mut uses = vec![ImageUse::overwrite(targets.depth, vk::Access::DepthAttachment), ImageUse::overwrite(targets.color, vk::Access::ColorAttachment)];
            if let Some(ms) = targets.color_ms {
                uses.push(ImageUse::overwrite(ms, vk::Access::ColorAttachment));
            }
            uses.extend(inp.env.images().map(|i| ImageUse::keep(i, vk::Access::FragmentSampled)));
            graph.pass("forward", uses, move |rec| {
                match targets.color_ms {
                    None => rec.begin_rendering(targets.color, CLEAR_COLOR, Some(targets.depth)),
                    // The resolve writes `color` at COLOR_ATTACHMENT_OUTPUT, as a plain pass would.
                    Some(ms) => rec.begin_rendering_resolved(ms, Some(targets.color), CLEAR_COLOR, Some(targets.depth)),
                }
                record_draws(rec, inp.renderer, inp.key, inp.frame, inp.scene, inp.res, inp.env)?;
                rec.end_rendering();
                Ok(())
            });
            // `between` marks the G-buffer/shading boundary, which the forward path lacks.
            drop(between);
        }
        Some(pass) => pass.passes(graph, inp, targets, between),
    }
    if let Some(bg) = inp.background {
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
    output: impl FnOnce(&mut graph::Frame<'a>),
) -> Result<()> {
    let mut g = graph::Frame::new();
    scene_passes(&mut g, inp, targets, between);
    output(&mut g);
    g.record(rec)
}

/// The readback pass of an offscreen target: its colour image copied to host memory.
pub fn readback_pass<'a>(graph: &mut graph::Frame<'a>, target: &'a OffscreenTarget) {
    graph.pass("readback", vec![ImageUse::keep(&target.color, vk::Access::TransferSrc)], move |rec| {
        target.copy_to_host(rec)?;
        Ok(())
    });
}

/// An offscreen renderer for one scene: pipelines, uploaded resources, per-frame data and
/// the target, kept so that several frames (a benchmark, the furnace's light batches)
/// pay the set-up once. Lights, camera and transforms may change between frames;
/// meshes and materials may not.
pub struct Offscreen {
    pub(crate) renderer: Renderer,
    pub(crate) submitter: Submitter,
    pub(crate) res: SceneResources,
    pub(crate) frame: FrameData,
    pub(crate) target: OffscreenTarget,
    pub(crate) compute: Option<compute::ComputePass>,
    pub(crate) timestamps: Option<TimestampPool>,
    pub(crate) key: VariantKey,
    pub(crate) env: ibl::GpuEnvironment,
    pub(crate) background: Option<background::BackgroundPass>,
    /// The display pass, when `settings.outputs` asks for one (it replaces the readback).
    pub(crate) display: Option<display::DisplayPass>,
    /// The display slot the next frame is drawn into (`draw_deferred` alternates them).
    next_slot: usize,
    settings: FrameSettings,
    /// Set-up timings and what was built, for `--stats`.
    pub stats: FrameStats,
}

/// A frame drawn by `Offscreen::draw_deferred`: already read back, or waiting in a display
/// slot for `read` (on any thread) while the next frame is drawn into the other slot.
pub enum DeferredFrame {
    Ready(Readback),
    Slot(Arc<display::SlotOutput>),
}

impl DeferredFrame {
    /// The frame in host memory.
    pub fn read(self) -> Result<Readback> {
        match self {
            DeferredFrame::Ready(r) => Ok(r),
            DeferredFrame::Slot(s) => s.read(),
        }
    }
}

/// Display slots of an Offscreen made for a batch (`with_shared`): one frame read out by
/// the batch's workers while the next is drawn.
const SHARED_DISPLAY_SLOTS: usize = 2;

/// Timestamp slots `Offscreen::draw` writes: before the frame and after its copy.
const DRAW_TIMESTAMPS: u32 = 2;

impl Offscreen {
    pub fn new(ctx: &Context, scene: &Scene, settings: &FrameSettings) -> Result<Offscreen> {
        Offscreen::with_timestamp_slots(ctx, scene, settings, DRAW_TIMESTAMPS)
    }

    /// `new` with a timestamp pool of `slots` queries (the benchmark writes more than
    /// `draw` does; `draw` needs exactly DRAW_TIMESTAMPS, as it reads every slot).
    pub(crate) fn with_timestamp_slots(ctx: &Context, scene: &Scene, settings: &FrameSettings, slots: u32) -> Result<Offscreen> {
        Offscreen::build(ctx, scene, settings, slots, 1, None, None)
    }

    /// `new` with the pipelines of an earlier renderer (`into_renderer`) and textures from
    /// `textures` (`kagami batch`: scenes of one list share what they have in common).
    pub fn with_shared(ctx: &Context, scene: &Scene, settings: &FrameSettings, renderer: Option<Renderer>, textures: Option<&mut TextureCache>) -> Result<Offscreen> {
        Offscreen::build(ctx, scene, settings, DRAW_TIMESTAMPS, SHARED_DISPLAY_SLOTS, renderer, textures)
    }

    /// The renderer (layouts and every pipeline built so far), for the next scene.
    pub fn into_renderer(self) -> Renderer {
        self.renderer
    }

    fn build(ctx: &Context, scene: &Scene, settings: &FrameSettings, slots: u32, display_slots: usize, renderer: Option<Renderer>, textures: Option<&mut TextureCache>) -> Result<Offscreen> {
        let device = &ctx.device;
        let mut stats = FrameStats::default();
        let t0 = Instant::now();
        let mut renderer = match renderer {
            Some(r) => r,
            None => Renderer::new(device)?,
        };
        let key = VariantKey::of(settings);
        for pk in renderer.prepare_scene(key, scene, settings.specialize)? {
            stats.pipelines_built.push(pk.describe());
        }
        let t1 = Instant::now();
        let mut submitter = Submitter::new(device)?;
        let res = SceneResources::upload_cached(device, &mut submitter, scene, renderer.material_layout(), settings.color, textures)?;
        stats.upload = res.stats.clone();
        let punctual = scene.lights.iter().filter(|l| l.is_punctual()).count();
        let mut frame = FrameData::new(device, &renderer, scene.instances.len(), settings.clusters.enabled(punctual))?;
        frame.clustering = settings.clusters;
        let env = environment(device, &mut submitter, &renderer, scene, settings)?;
        stats.ibl = Some(env.stats.clone());
        let (target, mut compute) = offscreen_target(device, &renderer, settings)?;
        let background = background::BackgroundPass::new(device, renderer.env_layout(), &target.color, settings.target, settings.background)?;
        // The reference accumulates linear frames on the CPU: it reads them back as they are.
        let display = match settings.outputs.filter(|_| settings.ibl != IblMode::Reference) {
            Some(o) => Some(display::DisplayPass::new(device, &target.color, settings.target, settings.color, o, display_slots)?),
            None => None,
        };
        let timestamps = if device.info.timestamps { Some(TimestampPool::new(device, slots)?) } else { None };
        let t2 = Instant::now();
        if let Some(pass) = &mut compute {
            stats.pipelines_built.extend(pass.prepare(key, scene, &res, settings.specialize)?);
            stats.gbuffer_bytes = pass.gbuffer_bytes();
        }
        stats.pipelines_ms = ms(t0, t1) + ms(t2, Instant::now());
        stats.upload_ms = ms(t1, t2);
        stats.gpu_memory = device.memory_in_use();
        Ok(Offscreen { renderer, submitter, res, frame, target, compute, timestamps, key, env, background, display, next_slot: 0, settings: *settings, stats })
    }

    /// Draws `scene` (the one given to `new`, possibly with other lights or camera) and
    /// reads the frame back. Returns the frame, the GPU time of the pass if the device
    /// has timestamps, and the wall times of draw (record + submit + wait) and readback.
    pub fn draw(&mut self, scene: &Scene) -> Result<(Readback, Option<f64>, f64, f64)> {
        if self.settings.ibl != IblMode::Reference {
            return self.draw_once(scene);
        }
        // The reference: frames of REFERENCE_SAMPLES_PER_FRAME samples each, averaged.
        let total = self.settings.reference_samples.max(1);
        let per = REFERENCE_SAMPLES_PER_FRAME.min(total);
        let frames = total.div_ceil(per);
        let mut sum: Vec<f64> = Vec::new();
        let (mut gpu_sum, mut draw_sum, mut read_sum) = (None::<f64>, 0.0, 0.0);
        let mut last = None;
        for f in 0..frames {
            let n = per.min(total - f * per);
            self.env.set_sampling(f * per, n)?;
            let (img, gpu, d, r) = self.draw_once(scene)?;
            if sum.is_empty() {
                sum = vec![0.0; img.rgba.len()];
            }
            // Weighted by the frame's sample count (the last frame may take fewer).
            for (acc, v) in sum.iter_mut().zip(&img.rgba) {
                *acc += *v as f64 * n as f64;
            }
            gpu_sum = match (gpu_sum, gpu) {
                (Some(a), Some(b)) => Some(a + b),
                (None, Some(b)) if f == 0 => Some(b),
                _ => None,
            };
            draw_sum += d;
            read_sum += r;
            last = Some(img);
        }
        self.stats.reference_frames = frames;
        let mut img = last.ok_or_else(|| Error::Unsupported("no reference frame was drawn".into()))?;
        for (dst, acc) in img.rgba.iter_mut().zip(&sum) {
            *dst = (*acc / total as f64) as f32;
        }
        Ok((img, gpu_sum, draw_sum, read_sum))
    }

    fn draw_once(&mut self, scene: &Scene) -> Result<(Readback, Option<f64>, f64, f64)> {
        let t0 = Instant::now();
        if let Some(d) = &mut self.display {
            d.wait_unshared(0);
        }
        let gpu = self.submit_and_wait(scene, 0)?;
        let t1 = Instant::now();
        let image = match &self.display {
            Some(d) => d.output(0).read()?,
            None => self.target.read()?,
        };
        Ok((image, gpu, ms(t0, t1), ms(t1, Instant::now())))
    }

    /// Draws `scene` as `draw` does, but leaves the frame in a display slot for
    /// `DeferredFrame::read`, which may run on another thread while the next frame is
    /// drawn into the other slot (made with `with_shared`: two slots). Before a slot is
    /// drawn into again this waits until its last frame's readers let go of it. Without a
    /// display pass, or for the IBL reference, the frame is read here. Returns the frame,
    /// the GPU time and the wall time of the draw.
    pub fn draw_deferred(&mut self, scene: &Scene) -> Result<(DeferredFrame, Option<f64>, f64)> {
        if self.display.is_none() || self.settings.ibl == IblMode::Reference {
            let (image, gpu, draw_ms, _) = self.draw(scene)?;
            return Ok((DeferredFrame::Ready(image), gpu, draw_ms));
        }
        let t0 = Instant::now();
        let slot = self.next_slot;
        if let Some(d) = &mut self.display {
            self.next_slot = (slot + 1) % d.slots();
            d.wait_unshared(slot);
        }
        let gpu = self.submit_and_wait(scene, slot)?;
        let out = self.display.as_ref().map(|d| d.output(slot)).ok_or_else(|| Error::Unsupported("no display pass".into()))?;
        Ok((DeferredFrame::Slot(out), gpu, ms(t0, Instant::now())))
    }

    /// Records, submits and waits for one frame of `scene` into display slot `slot` (or
    /// the readback buffer); returns the GPU time.
    fn submit_and_wait(&mut self, scene: &Scene, slot: usize) -> Result<Option<f64>> {
        // A changed light count needs its own specialized pipeline (built once).
        for pk in self.renderer.prepare_scene(self.key, scene, self.settings.specialize)? {
            self.stats.pipelines_built.push(pk.describe());
        }
        if let Some(pass) = &mut self.compute {
            self.stats.pipelines_built.extend(pass.prepare(self.key, scene, &self.res, self.settings.specialize)?);
        }
        self.frame.update(scene, self.settings.width, self.settings.height)?;
        let inp = FrameInputs {
            renderer: &self.renderer,
            compute: self.compute.as_ref(),
            key: self.key,
            frame: &self.frame,
            scene,
            res: &self.res,
            env: &self.env,
            background: self.background.as_ref(),
        };
        let (target, timestamps, display, frame) = (&self.target, &self.timestamps, self.display.as_ref(), &self.frame);
        self.submitter.run(|rec| {
            if let Some(q) = timestamps {
                rec.reset_queries(q);
                rec.write_timestamp(q, raw::PipelineStageFlags2::TOP_OF_PIPE, 0);
            }
            record_frame(rec, inp, TargetImages::of(target), |_| {}, |g| match display {
                Some(d) => d.pass(g, &target.color, slot),
                None => readback_pass(g, target),
            })
            .map_err(|e| vk::Error::Other(e.to_string()))?;
            frame.record_cluster_counts(rec);
            if let Some(q) = timestamps {
                rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_COMMANDS, 1);
            }
            Ok(())
        })?;
        if let Some(c) = self.frame.cluster_counts()? {
            self.stats.clusters = Some(c);
        }
        let gpu = match &self.timestamps {
            Some(q) => {
                let ticks = q.read()?;
                Some(q.elapsed_ms(&ticks, 0, 1))
            }
            None => None,
        };
        Ok(gpu)
    }

    /// The environment this renderer lights with.
    pub fn environment(&self) -> &ibl::GpuEnvironment {
        &self.env
    }

    /// The device and submitter (reading the environment back, in tests).
    pub fn read_environment(&mut self, device: &Arc<Device>) -> Result<(Vec<Vec<f32>>, Vec<f32>)> {
        self.env.read_back(device, &mut self.submitter)
    }
}

/// Renders one frame of `scene` offscreen and reads it back.
pub fn render_offscreen(ctx: &Context, scene: &Scene, settings: &FrameSettings) -> Result<(Readback, FrameStats)> {
    let mut off = Offscreen::new(ctx, scene, settings)?;
    let (image, gpu, draw_ms, readback_ms) = off.draw(scene)?;
    let mut stats = off.stats.clone();
    stats.gpu_draw_ms = gpu;
    stats.draw_ms = draw_ms;
    stats.readback_ms = readback_ms;
    Ok((image, stats))
}
