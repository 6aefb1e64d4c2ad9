//! The renderer proper: the layouts every pass shares and the forward pass's pipelines,
//! one per scene variant (material maps, light count, path, precision), built on first use.

use super::*;
use crate::shader_variant::{Baked, ShaderVariant, LEAN_MODELS};
use crate::vk::SpecConstants;

/// Layouts and pipelines of the forward pass.
pub struct Renderer {
    pub(super) device: Arc<Device>,
    pub(super) frame_layout: DescriptorSetLayout,
    /// cluster_bin.comp: bins the point and spot lights into the cluster lists (set 0 only).
    pub(super) cluster_layout: PipelineLayout,
    pub(super) cluster_pipeline: vk::ComputePipeline,
    /// skin.comp: poses the played scene's skinned and morphed meshes (render/skin.rs).
    pub(super) skin_pipeline: super::skin::SkinPipeline,
    /// The shadow maps' compute rasterizer (`--shadow-raster compute`), made by the first
    /// frame that uses it (a CPU driver's frames never do by default).
    pub(super) shadow_raster: std::sync::OnceLock<super::shadow::raster::RasterPipelines>,
    /// Shared with the scene's upload, which may run on another thread while the
    /// pipelines are built (Offscreen::build).
    pub(super) material_layout: Arc<DescriptorSetLayout>,
    /// The environment's set (ibl.rs), set SET_ENV of the scene and shading layouts.
    pub(super) env_layout: DescriptorSetLayout,
    pub(super) pipeline_layout: PipelineLayout,
    /// The embedded shader modules the pipelines use (mesh.vert, the fragment stages and
    /// their variants: build.rs), each loaded when a pipeline first needs it.
    pub(super) modules: HashMap<String, ShaderModule>,
    /// Hot reload's mesh.vert and mesh.frag, which replace the embedded ones; while they
    /// are in use the lean variants (baked from the embedded GLSL) are not.
    pub(super) reloaded: Option<(ShaderModule, ShaderModule)>,
    pub(super) pipelines: HashMap<PipelineKey, GraphicsPipeline>,
    /// The shadow pass's layout (the frame's and the material's sets, MaterialPc in both
    /// stages) and its pipelines, one per kind of caster (render/shadow/mod.rs).
    pub(super) shadow_layout: PipelineLayout,
    pub(super) shadow_pipelines: HashMap<shadow::CasterKey, GraphicsPipeline>,
    /// The occlusion prepass's pipelines, one per kind of surface (render/ao.rs), in
    /// the shadow pass's layout.
    pub(super) ao_pipelines: HashMap<shadow::CasterKey, GraphicsPipeline>,
    /// The background pass's pipeline per target format, built when first drawn into.
    pub(super) backgrounds: std::sync::Mutex<HashMap<vk::ColorFormat, Arc<super::background::BackgroundPipeline>>>,
    /// The display pass's pipelines (render/display.rs), built when first used.
    pub(crate) displays: super::display::DisplayPipelines,
}

pub(super) fn shader(device: &Arc<Device>, name: &str) -> Result<ShaderModule> {
    let spv = crate::shaders::get(name).ok_or_else(|| Error::MissingShader(name.into()))?;
    Ok(ShaderModule::new(device, name, spv)?)
}

/// The lean variant (shader_variant.rs) whose baked constants have the values in
/// `spec`, or None when a baked-off feature is on.
pub fn lean_tag(spec: &SpecConstants) -> Option<Baked> {
    let value = |id: u32| spec.0.iter().find(|(i, _)| *i == id).map(|(_, v)| *v);
    let model = value(gpu::SPEC_SHADING_MODEL)? as usize;
    if model >= LEAN_MODELS.len() {
        return None;
    }
    let env = match value(gpu::SPEC_HAS_ENV)? {
        0 => false,
        1 => true,
        _ => return None,
    };
    // Baked off: the Monte Carlo reference and the table's lean_off features.
    let mut off = std::iter::once(gpu::SPEC_IBL_REFERENCE).chain(crate::features::FEATURES.iter().filter(|f| f.lean_off).filter_map(|f| f.spec.map(|s| s.1)));
    off.all(|id| value(id) == Some(0)).then_some(Baked { model, env })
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
                // The shadow layers: the shadow pass's vertex stage, both shading loops.
                LayoutBinding { binding: gpu::BINDING_SHADOWS, ty: raw::DescriptorType::STORAGE_BUFFER, stages: vf | raw::ShaderStageFlags::COMPUTE },
                LayoutBinding { binding: gpu::BINDING_SHADOW_MAP, ty: raw::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: raw::ShaderStageFlags::FRAGMENT | raw::ShaderStageFlags::COMPUTE },
                // The compute rasterizer's depths, read in place of the array.
                LayoutBinding { binding: gpu::BINDING_SHADOW_DEPTHS, ty: raw::DescriptorType::STORAGE_BUFFER, stages: raw::ShaderStageFlags::FRAGMENT | raw::ShaderStageFlags::COMPUTE },
                // The occlusion: both shading loops.
                LayoutBinding { binding: gpu::BINDING_AO, ty: raw::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: raw::ShaderStageFlags::FRAGMENT | raw::ShaderStageFlags::COMPUTE },
                // The opaque frame's copy: the forward pass's transmissive draws.
                LayoutBinding { binding: gpu::BINDING_SCREEN, ty: raw::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: raw::ShaderStageFlags::FRAGMENT | raw::ShaderStageFlags::COMPUTE },
            ],
        )?;
        let cluster_layout = PipelineLayout::new(device, &[&frame_layout], 0, raw::ShaderStageFlags::COMPUTE)?;
        let cluster_module = shader(device, "cluster_bin.comp")?;
        let cluster_pipeline = vk::ComputePipeline::new(device, &cluster_module, &vk::SpecConstants(Vec::new()), &cluster_layout)?;
        // The visibility buffer's shading pass binds the material's set too.
        let fs = raw::ShaderStageFlags::FRAGMENT | raw::ShaderStageFlags::COMPUTE;
        // Every slot of the table of material features (src/features.rs): its image and
        // its sampler; then the material's factors.
        let mut material_bindings: Vec<LayoutBinding> = crate::features::SLOTS
            .iter()
            .flat_map(|slot| [LayoutBinding { binding: slot.texture_binding, ty: raw::DescriptorType::SAMPLED_IMAGE, stages: fs }, LayoutBinding { binding: slot.sampler_binding, ty: raw::DescriptorType::SAMPLER, stages: fs }])
            .collect();
        material_bindings.push(LayoutBinding { binding: gpu::BINDING_MATERIAL_UB, ty: raw::DescriptorType::UNIFORM_BUFFER, stages: fs });
        let material_layout = DescriptorSetLayout::new(device, &material_bindings)?;
        let env_layout = ibl::env_set_layout(device)?;
        let pipeline_layout = PipelineLayout::new(
            device,
            &[&frame_layout, &material_layout, &env_layout],
            std::mem::size_of::<gpu::MaterialPc>() as u32,
            gpu::PUSH_STAGES,
        )?;
        let shadow_layout = PipelineLayout::new(device, &[&frame_layout, &material_layout], std::mem::size_of::<gpu::MaterialPc>() as u32, shadow::SHADOW_PUSH_STAGES)?;
        Ok(Renderer {
            device: device.clone(),
            shadow_layout,
            shadow_pipelines: HashMap::new(),
            ao_pipelines: HashMap::new(),
            cluster_layout,
            cluster_pipeline,
            skin_pipeline: super::skin::SkinPipeline::new(device)?,
            shadow_raster: std::sync::OnceLock::new(),
            modules: HashMap::new(),
            reloaded: None,
            frame_layout,
            material_layout: Arc::new(material_layout),
            env_layout,
            pipeline_layout,
            pipelines: HashMap::new(),
            backgrounds: Default::default(),
            displays: Default::default(),
        })
    }

    pub fn material_layout(&self) -> &DescriptorSetLayout {
        &self.material_layout
    }

    /// The material set's layout, to hand to another thread.
    pub fn material_layout_shared(&self) -> Arc<DescriptorSetLayout> {
        self.material_layout.clone()
    }

    pub fn env_layout(&self) -> &DescriptorSetLayout {
        &self.env_layout
    }

    /// The background pass's pipeline for targets of `format` (built once).
    pub fn background_pipeline(&self, format: vk::ColorFormat) -> Result<Arc<super::background::BackgroundPipeline>> {
        let mut cache = self.backgrounds.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(p) = cache.get(&format) {
            return Ok(p.clone());
        }
        let p = Arc::new(super::background::BackgroundPipeline::new(&self.device, &self.env_layout, format)?);
        cache.insert(format, p.clone());
        Ok(p)
    }

    /// Swaps in new forward-pass shader code (hot reload) and drops every pipeline; the
    /// next `prepare` rebuilds them. On error the old modules and pipelines stay. The
    /// caller makes sure no submitted frame still uses the old pipelines.
    pub fn replace_shaders(&mut self, vertex_spv: &[u8], fragment_spv: &[u8]) -> Result<()> {
        let vertex = ShaderModule::new(&self.device, "mesh.vert", vertex_spv)?;
        let fragment = ShaderModule::new(&self.device, "mesh.frag", fragment_spv)?;
        self.pipelines.clear();
        self.reloaded = Some((vertex, fragment));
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
        if key.shadows && scene.lights.iter().any(|l| l.shadows) {
            for inst in &scene.instances {
                self.build_caster(shadow::CasterKey::of(scene, inst))?;
            }
        }
        if key.ao.enabled() {
            for inst in &scene.instances {
                self.build_ao_prepass(shadow::CasterKey::of(scene, inst))?;
            }
        }
        // The keys not built yet, each once, in the instances' order; then built on as
        // many threads as there are cores (a driver that compiles at pipeline creation,
        // as lavapipe does, takes most of a scenario's set-up there: ClearCoatTest's 7).
        let mut wanted: Vec<PipelineKey> = Vec::new();
        let mut want = |pk: PipelineKey, pipelines: &HashMap<PipelineKey, GraphicsPipeline>| {
            if !pipelines.contains_key(&pk) && !wanted.contains(&pk) {
                wanted.push(pk);
            }
        };
        if !specialize {
            want(PipelineKey::generic(key), &self.pipelines);
            for inst in &scene.instances {
                want(Renderer::generic_key(key, scene, inst), &self.pipelines);
            }
        } else {
            for inst in &scene.instances {
                if let Some(pk) = Renderer::specialized_key(key, scene, inst) {
                    want(pk, &self.pipelines);
                }
            }
        }
        self.build_all(&wanted)?;
        Ok(wanted)
    }

    /// The embedded names of `key`'s vertex and fragment stages (build.rs's variants):
    /// NAME.vcolor.uv1(.fp16).EXT and subsets for the vertex streams; for the forward pass
    /// at f32, the lean variant whose baked constants (specialization.glsl's BAKED_*) have
    /// the values `spec` gives them, so the pipeline is the one the full shader would give.
    fn stage_names(&self, key: &PipelineKey, spec: &SpecConstants) -> (String, String) {
        let state = key.material.state;
        let streams = |file| ShaderVariant { vertex_color: state.vertex_color, uv1: state.uv1, ..ShaderVariant::plain(file) };
        let fragment = match (key.frame.path, key.frame.precision) {
            (RenderPath::Gbuffer, _) => streams("gbuffer.frag"),
            (RenderPath::Compute, _) => streams("vis.frag"),
            (RenderPath::Forward, Precision::F32) if key.frame.lean && self.reloaded.is_none() => ShaderVariant { baked: lean_tag(spec), ..streams("mesh.frag") },
            (RenderPath::Forward, p) => ShaderVariant { fp16: p == Precision::F16, ..streams("mesh.frag") },
        };
        (streams("mesh.vert").name(), fragment.name())
    }

    /// What `--stats` lists for a built pipeline: the key's description and, where the
    /// forward pass takes a lean variant, its fragment shader.
    pub fn describe(&self, key: &PipelineKey) -> String {
        let fragment = self.stage_names(key, &key.spec_constants()).1;
        match fragment.contains(".lean-") {
            true => format!("{} ({fragment})", key.describe()),
            false => key.describe(),
        }
    }

    /// The shadow pass's pipeline for casters of `key`, unless it exists: opaque casters
    /// with no fragment stage at all (depth only), masked ones cut out; the vertex
    /// stage reads LOC_POSITION (0) and LOC_UV (2), the cut-out's base colour UV.
    fn build_caster(&mut self, key: shadow::CasterKey) -> Result<()> {
        if self.shadow_pipelines.contains_key(&key) {
            return Ok(());
        }
        let fragment = key.cutout.then_some("shadow_mask.frag");
        let p = self.depth_pass_pipeline(key, "shadow.vert", fragment, &[0, 2], &[], shadow::SHADOW_FORMAT, Some(shadow::SHADOW_DEPTH_BIAS))?;
        self.shadow_pipelines.insert(key, p);
        Ok(())
    }

    /// The occlusion prepass's pipeline for surfaces of `key`, unless it exists: culled
    /// and wound as the forward pass draws them, into depth only, masked ones cut out;
    /// the vertex stage reads LOC_POSITION (0) and LOC_UV (2).
    fn build_ao_prepass(&mut self, key: shadow::CasterKey) -> Result<()> {
        if self.ao_pipelines.contains_key(&key) {
            return Ok(());
        }
        let fragment = key.cutout.then_some("ao_prepass_mask.frag");
        let p = self.depth_pass_pipeline(key, "ao_prepass.vert", fragment, &[0, 2], &[], ao::PREPASS_DEPTH_FORMAT, None)?;
        self.ao_pipelines.insert(key, p);
        Ok(())
    }

    /// A pipeline of the passes that draw the scene's surfaces into depth (and
    /// `color_formats`) before shading, in the shadow layout: `vertex` and `fragment`
    /// (None: no fragment stage) with the vertex attributes at `locations`, culled and
    /// wound as `key` says, single-sample.
    #[allow(clippy::too_many_arguments)]
    fn depth_pass_pipeline(&mut self, key: shadow::CasterKey, vertex: &str, fragment: Option<&str>, locations: &[u32], color_formats: &[raw::Format], depth_format: raw::Format, depth_bias: Option<(f32, f32)>) -> Result<GraphicsPipeline> {
        for name in std::iter::once(vertex).chain(fragment) {
            if !self.modules.contains_key(name) {
                let m = shader(&self.device, name)?;
                self.modules.insert(name.to_string(), m);
            }
        }
        let module = |name: &str| self.modules.get(name).ok_or_else(|| Error::MissingShader(name.to_string()));
        let fragment = fragment.map(module).transpose()?;
        let attributes: Vec<_> = gpu::vertex_attributes().into_iter().filter(|a| locations.contains(&a.0)).collect();
        Ok(GraphicsPipeline::new(
            &self.device,
            &GraphicsPipelineDesc {
                vertex: module(vertex)?,
                fragment,
                spec: &SpecConstants::default(),
                layout: &self.shadow_layout,
                vertex_stride: gpu::VERTEX_STRIDE,
                attributes: &attributes,
                color_formats,
                depth_format: Some(depth_format),
                cull: if key.double_sided { raw::CullModeFlags::NONE } else { raw::CullModeFlags::BACK },
                samples: 1,
                blend_over: false,
                extra_streams: &[],
                front_face_clockwise: key.mirrored,
                depth_bias,
            },
        )?)
    }

    fn build(&mut self, key: PipelineKey) -> Result<bool> {
        if self.pipelines.contains_key(&key) {
            return Ok(false);
        }
        self.build_all(&[key])?;
        Ok(true)
    }

    /// Builds the pipelines of `keys` (none built yet, each once): their shader modules
    /// first, here, then the pipelines on up to as many threads as the machine has cores
    /// (vkCreateGraphicsPipelines may run concurrently; the pipeline cache synchronizes
    /// itself). The first error wins; the pipelines built beside it are kept.
    fn build_all(&mut self, keys: &[PipelineKey]) -> Result<()> {
        for key in keys {
            if key.frame.path.is_compute() {
                compute::check_samples(key.frame.samples)?;
            }
            key.frame.precision.check(&self.device.info)?;
            let (vertex_name, fragment_name) = self.stage_names(key, &key.spec_constants());
            for name in [vertex_name, fragment_name] {
                if !self.modules.contains_key(&name) {
                    let m = shader(&self.device, &name)?;
                    self.modules.insert(name, m);
                }
            }
        }
        let this = &*self;
        let built = crate::par::map(keys, |key| this.create(key));
        let mut first_error = None;
        for (key, p) in keys.iter().zip(built) {
            match p {
                Ok(p) => {
                    self.pipelines.insert(*key, p);
                }
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        first_error.map_or(Ok(()), Err)
    }

    /// The pipeline of `key`, its modules loaded (build_all).
    fn create(&self, key: &PipelineKey) -> Result<GraphicsPipeline> {
        let state = key.material.state;
        let spec = key.spec_constants();
        let (vertex_name, fragment_name) = self.stage_names(key, &spec);
        let target = [key.frame.target.vk()];
        let gbuffer = [gpu::GBUFFER_FORMAT; gpu::GBUFFER_TARGETS];
        let ids = [visbuf::VISBUF_FORMAT];
        let color_formats: &[raw::Format] = match key.frame.path {
            RenderPath::Gbuffer => &gbuffer,
            RenderPath::Compute => &ids,
            RenderPath::Forward => &target,
        };
        let module = |name: &String| self.modules.get(name).ok_or_else(|| Error::MissingShader(name.clone()));
        let (mut vertex, mut fragment) = (module(&vertex_name)?, module(&fragment_name)?);
        if let Some((v, f)) = &self.reloaded {
            if vertex_name == "mesh.vert" {
                vertex = v;
            }
            if fragment_name == "mesh.frag" {
                fragment = f;
            }
        }
        let mut extra_streams = Vec::new();
        if state.vertex_color {
            extra_streams.push((gpu::LOC_COLOR, gpu::VERTEX_COLOR_BINDING, raw::Format::R32G32B32A32_SFLOAT, gpu::VERTEX_COLOR_STRIDE));
        }
        if state.uv1 {
            extra_streams.push((gpu::LOC_UV1, gpu::UV1_BINDING, raw::Format::R32G32_SFLOAT, gpu::UV1_STRIDE));
        }
        let extra_streams = extra_streams.as_slice();
        let attributes = gpu::vertex_attributes();
        Ok(GraphicsPipeline::new(
            &self.device,
            &GraphicsPipelineDesc {
                vertex,
                fragment: Some(fragment),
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
                depth_bias: None,
            },
        )?)
    }
}
