//! The frame: pipelines per material variant, the forward pass (or the compute path's
//! G-buffer and shading passes), and targets. Headless and windowed rendering differ
//! only in the target they draw into.

pub mod bench;
pub mod compute;
pub mod gpu;
pub mod present;
mod resources;
mod variant;

pub use resources::{ColorMode, SceneResources, UploadStats};
pub use variant::{MaterialVariant, PipelineKey, Precision, RenderPath, VariantKey};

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
    /// Device memory in live allocations and in the allocator's blocks once the scene,
    /// the target and the uniforms exist.
    pub gpu_memory: (u64, u64),
    /// Of that, the compute path's G-buffer images (0 on the forward path).
    pub gbuffer_bytes: u64,
    pub upload: UploadStats,
}

/// Layouts and pipelines of the forward pass.
pub struct Renderer {
    device: Arc<Device>,
    frame_layout: DescriptorSetLayout,
    material_layout: DescriptorSetLayout,
    pipeline_layout: PipelineLayout,
    vertex: ShaderModule,
    fragment: ShaderModule,
    /// The fp16 fragment shader, created when a pipeline first needs it.
    fragment_fp16: Option<ShaderModule>,
    /// The compute path's G-buffer fragment stage, loaded when a compute key is first built.
    gbuffer_fragment: Option<ShaderModule>,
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
            ],
        )?;
        let fs = raw::ShaderStageFlags::FRAGMENT;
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
        let pipeline_layout = PipelineLayout::new(
            device,
            &[&frame_layout, &material_layout],
            std::mem::size_of::<gpu::MaterialPc>() as u32,
            gpu::PUSH_STAGES,
        )?;
        Ok(Renderer {
            device: device.clone(),
            vertex: shader(device, "mesh.vert")?,
            fragment: shader(device, "mesh.frag")?,
            fragment_fp16: None,
            gbuffer_fragment: None,
            vertex_color_modules: HashMap::new(),
            frame_layout,
            material_layout,
            pipeline_layout,
            pipelines: HashMap::new(),
        })
    }

    pub fn material_layout(&self) -> &DescriptorSetLayout {
        &self.material_layout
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
    /// compute path's G-buffer pass has no light loop: one pipeline per material whatever
    /// the light count.
    pub fn specialized_key(key: VariantKey, scene: &Scene, inst: &crate::scene::Instance) -> Option<PipelineKey> {
        let material = scene.materials.get(inst.material)?;
        let lights = match key.path {
            RenderPath::Forward => Some(scene.lights.len().min(gpu::MAX_LIGHTS) as u32),
            RenderPath::Compute => None,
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
        if key.frame.path == RenderPath::Compute {
            compute::check_samples(key.frame.samples)?;
            if self.gbuffer_fragment.is_none() {
                self.gbuffer_fragment = Some(shader(&self.device, "gbuffer.frag")?);
            }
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
                (RenderPath::Compute, _) => format!("gbuffer{tags}.frag"),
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
        // The G-buffer pass computes no BRDF, so it is the same at either precision; the
        // compute shading pass picks its precision (compute.rs).
        let (mut fragment, color_formats): (&ShaderModule, &[raw::Format]) = match (key.frame.path, key.frame.precision) {
            (RenderPath::Compute, _) => (self.gbuffer_fragment.as_ref().expect("created above"), &gbuffer),
            (RenderPath::Forward, Precision::F32) => (&self.fragment, &target),
            (RenderPath::Forward, Precision::F16) => (self.fragment_fp16.as_ref().expect("created above"), &target),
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
            vertex = self.vertex_color_modules.get(v).expect("loaded above");
            fragment = self.vertex_color_modules.get(f).expect("loaded above");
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

/// Per-frame uniform data: every instance's ModelCb (dynamic offsets) and the LightCb.
pub struct FrameData {
    model_cb: Buffer,
    light_cb: Buffer,
    stride: u64,
    _pool: DescriptorPool,
    set: raw::DescriptorSet,
}

impl FrameData {
    pub fn new(device: &Arc<Device>, renderer: &Renderer, instances: usize) -> Result<FrameData> {
        let align = device.info.min_uniform_buffer_offset_alignment.max(1);
        let stride = (std::mem::size_of::<gpu::ModelCb>() as u64).next_multiple_of(align);
        let model_cb = Buffer::new(device, "ModelCb", stride * instances.max(1) as u64, raw::BufferUsageFlags::UNIFORM_BUFFER, MemoryLocation::CpuToGpu)?;
        let light_cb = Buffer::new(device, "LightCb", std::mem::size_of::<gpu::LightCb>() as u64, raw::BufferUsageFlags::UNIFORM_BUFFER, MemoryLocation::CpuToGpu)?;
        let pool = DescriptorPool::new(device, 1, 2)?;
        let set = pool.allocate(&renderer.frame_layout)?;
        pool.write_buffer(set, gpu::BINDING_MODEL_CB, raw::DescriptorType::UNIFORM_BUFFER_DYNAMIC, &model_cb, std::mem::size_of::<gpu::ModelCb>() as u64);
        pool.write_buffer(set, gpu::BINDING_LIGHT_CB, raw::DescriptorType::UNIFORM_BUFFER, &light_cb, std::mem::size_of::<gpu::LightCb>() as u64);
        Ok(FrameData { model_cb, light_cb, stride, _pool: pool, set })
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
        Ok(())
    }
}

/// Records the forward pass of `scene` into the current rendering scope. Each instance is
/// drawn with its specialized pipeline when one was prepared, else the all-features one.
pub fn record_draws(rec: &mut vk::CommandRecorder, renderer: &Renderer, key: VariantKey, frame: &FrameData, scene: &Scene, res: &SceneResources) -> Result<()> {
    // Opaque and masked instances in scene order, then blended ones (glTF alphaMode
    // BLEND) back to front: by the view depth of their bounding box centre, farthest
    // first, the usual per-object approximation of the order "over" needs.
    let blends = |inst: &crate::scene::Instance| scene.materials.get(inst.material).is_some_and(|m| variant::MaterialState::of(m, None).blends(key.path));
    let mut order: Vec<usize> = (0..scene.instances.len()).filter(|&i| !blends(&scene.instances[i])).collect();
    let mut blended: Vec<(f32, usize)> = (0..scene.instances.len())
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

    let mut bound: Option<PipelineKey> = None;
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
        let e = m.emissive_factor;
        let cutoff = match m.alpha_mode {
            crate::scene::AlphaMode::Mask { cutoff } => cutoff,
            _ => 0.0,
        };
        let pc = gpu::MaterialPc {
            albedo_factor: m.albedo_factor,
            emissive_occlusion: [e[0], e[1], e[2], m.occlusion_strength],
            metallic_factor: m.metallic_factor,
            smoothness_factor: m.smoothness_factor,
            normal_scale: m.normal_scale,
            flags: if m.normal.is_some() { gpu::MATERIAL_HAS_NORMAL_MAP } else { 0 },
            alpha_params: [cutoff, 0.0, 0.0, 0.0],
        };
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

/// Background colour of every frame (linear, alpha 0 marks uncovered pixels).
pub const CLEAR_COLOR: [f32; 4] = [0.0, 0.0, 0.0, 0.0];

/// The target a frame with `settings` draws into: a colour attachment for the forward
/// pass, a storage image for the compute path (with the path's G-buffer and shading
/// pass, whose pipeline the caller prepares).
pub fn offscreen_target(device: &Arc<Device>, renderer: &Renderer, settings: &FrameSettings) -> Result<(OffscreenTarget, Option<compute::ComputePass>)> {
    match settings.path {
        RenderPath::Forward => Ok((OffscreenTarget::with_samples(device, settings.width, settings.height, settings.target, settings.samples)?, None)),
        RenderPath::Compute => {
            compute::check_samples(settings.samples)?;
            let target = OffscreenTarget::for_compute(device, settings.width, settings.height, settings.target)?;
            let pass = compute::ComputePass::new(device, renderer, &target, settings.precision)?;
            Ok((target, Some(pass)))
        }
    }
}

/// Records the passes that leave the finished frame in `target`'s colour image, ready for
/// `copy_to_host`: the forward pass, or with `compute` the G-buffer pass, `between` (a
/// timestamp, say; not called on the forward path) and the shading pass.
#[allow(clippy::too_many_arguments)]
pub fn record_frame(
    rec: &mut vk::CommandRecorder,
    renderer: &Renderer,
    compute: Option<&compute::ComputePass>,
    key: VariantKey,
    frame: &FrameData,
    scene: &Scene,
    res: &SceneResources,
    target: &OffscreenTarget,
    between: impl FnOnce(&mut vk::CommandRecorder),
) -> Result<()> {
    match compute {
        None => {
            target.begin(rec, CLEAR_COLOR);
            record_draws(rec, renderer, key, frame, scene, res)?;
            target.end(rec);
            Ok(())
        }
        Some(pass) => pass.record(rec, renderer, key, frame, scene, res, target, between),
    }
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
    settings: FrameSettings,
    /// Set-up timings and what was built, for `--stats`.
    pub stats: FrameStats,
}

/// Timestamp slots `Offscreen::draw` writes: before the frame and after its copy.
const DRAW_TIMESTAMPS: u32 = 2;

impl Offscreen {
    pub fn new(ctx: &Context, scene: &Scene, settings: &FrameSettings) -> Result<Offscreen> {
        Offscreen::with_timestamp_slots(ctx, scene, settings, DRAW_TIMESTAMPS)
    }

    /// `new` with a timestamp pool of `slots` queries (the benchmark writes more than
    /// `draw` does; `draw` needs exactly DRAW_TIMESTAMPS, as it reads every slot).
    pub(crate) fn with_timestamp_slots(ctx: &Context, scene: &Scene, settings: &FrameSettings, slots: u32) -> Result<Offscreen> {
        let device = &ctx.device;
        let mut stats = FrameStats::default();
        let t0 = Instant::now();
        let mut renderer = Renderer::new(device)?;
        let key = VariantKey::of(settings);
        for pk in renderer.prepare_scene(key, scene, settings.specialize)? {
            stats.pipelines_built.push(pk.describe());
        }
        let t1 = Instant::now();
        let mut submitter = Submitter::new(device)?;
        let res = SceneResources::upload(device, &mut submitter, scene, renderer.material_layout(), settings.color)?;
        stats.upload = res.stats.clone();
        let frame = FrameData::new(device, &renderer, scene.instances.len())?;
        let (target, mut compute) = offscreen_target(device, &renderer, settings)?;
        let timestamps = if device.info.timestamps { Some(TimestampPool::new(device, slots)?) } else { None };
        let t2 = Instant::now();
        if let Some(pass) = &mut compute {
            stats.pipelines_built.extend(pass.prepare(key, scene, settings.specialize)?);
            stats.gbuffer_bytes = pass.gbuffer_bytes();
        }
        stats.pipelines_ms = ms(t0, t1) + ms(t2, Instant::now());
        stats.upload_ms = ms(t1, t2);
        stats.gpu_memory = device.memory_in_use();
        Ok(Offscreen { renderer, submitter, res, frame, target, compute, timestamps, key, settings: *settings, stats })
    }

    /// Draws `scene` (the one given to `new`, possibly with other lights or camera) and
    /// reads the frame back. Returns the frame, the GPU time of the pass if the device
    /// has timestamps, and the wall times of draw (record + submit + wait) and readback.
    pub fn draw(&mut self, scene: &Scene) -> Result<(Readback, Option<f64>, f64, f64)> {
        let t0 = Instant::now();
        // A changed light count needs its own specialized pipeline (built once).
        for pk in self.renderer.prepare_scene(self.key, scene, self.settings.specialize)? {
            self.stats.pipelines_built.push(pk.describe());
        }
        if let Some(pass) = &mut self.compute {
            self.stats.pipelines_built.extend(pass.prepare(self.key, scene, self.settings.specialize)?);
        }
        self.frame.update(scene, self.settings.width, self.settings.height)?;
        let (renderer, compute, key, frame, res, target, timestamps) = (&self.renderer, self.compute.as_ref(), self.key, &self.frame, &self.res, &self.target, &self.timestamps);
        self.submitter.run(|rec| {
            if let Some(q) = timestamps {
                rec.reset_queries(q);
                rec.write_timestamp(q, raw::PipelineStageFlags2::TOP_OF_PIPE, 0);
            }
            record_frame(rec, renderer, compute, key, frame, scene, res, target, |_| {}).map_err(|e| vk::Error::Other(e.to_string()))?;
            target.copy_to_host(rec);
            if let Some(q) = timestamps {
                rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_COMMANDS, 1);
            }
            Ok(())
        })?;
        let t1 = Instant::now();
        let gpu = match &self.timestamps {
            Some(q) => {
                let ticks = q.read()?;
                Some(q.elapsed_ms(&ticks, 0, 1))
            }
            None => None,
        };
        let image = self.target.read()?;
        Ok((image, gpu, ms(t0, t1), ms(t1, Instant::now())))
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
