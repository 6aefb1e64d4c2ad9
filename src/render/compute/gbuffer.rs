//! The G-buffer path (`--path gbuffer`). A G-buffer pass draws the scene with the forward pass's vertex
//! stage, rasterization and depth test, and a fragment stage (gbuffer.frag) that stores
//! each pixel's shading inputs in RGBA32F targets instead of shading them; its pipelines,
//! one per material variant, are built by `Renderer` like the forward ones. Then a compute
//! pass (shade_rgba16f.comp or shade_rgba32f.comp, by target format) runs the light loop once
//! per pixel and writes the colour target as a storage image. Both stages share their
//! GLSL with mesh.frag (surface.glsl, lighting.glsl), so the frame equals the forward one.

use super::check_target;
use crate::render::{gpu, graph, record_draws, shader, Error, FrameInputs, MaterialVariant, PipelineKey, Precision, Renderer, Result, TargetImages, Use, VariantKey};
use crate::scene::Scene;
use crate::vk::{self, CommandRecorder, ComputePipeline, DescriptorPool, DescriptorSetLayout, Device, Image, ImageDesc, LayoutBinding, OffscreenTarget, PipelineLayout, Access};
use ash::vk as raw;
use std::collections::HashMap;
use std::sync::Arc;

/// What every G-buffer target is cleared to: a zero coverage marker (GBUFFER_COVERED in
/// bindings.glsl is 1) tells the shading pass that no triangle covered the pixel.
const GBUFFER_CLEAR: [f32; 4] = [0.0; 4];

/// Bytes of G-buffer per pixel: four RGBA32F texels.
pub const GBUFFER_BYTES_PER_PIXEL: u64 = gpu::GBUFFER_TARGETS as u64 * 16;

/// The shading pass and the G-buffer it reads, for one target.
pub struct GbufferPass {
    device: Arc<Device>,
    module: vk::ShaderModule,
    _set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    pipelines: HashMap<PipelineKey, ComputePipeline>,
    /// The shading pipeline of the scene as last prepared.
    current: Option<PipelineKey>,
    gbuffer: Vec<Image>,
    _pool: DescriptorPool,
    set: raw::DescriptorSet,
    width: u32,
    height: u32,
}

impl GbufferPass {
    /// The shading pass's shader and layout for `target`'s format, and a G-buffer of its
    /// size, bound with the target's colour image in the pass's descriptor set.
    /// `precision` picks the shading pass's arithmetic (the G-buffer is fp32 either way).
    pub fn new(device: &Arc<Device>, renderer: &Renderer, target: &OffscreenTarget, precision: Precision) -> Result<GbufferPass> {
        check_target(target)?;
        let name = match target.format {
            vk::ColorFormat::Rgba16f => "shade_rgba16f.comp",
            vk::ColorFormat::Rgba32f => "shade_rgba32f.comp",
        };
        precision.check(&device.info)?;
        let module = shader(device, &precision.shader_name(name))?;
        let cs = raw::ShaderStageFlags::COMPUTE;
        let storage = |binding| LayoutBinding { binding, ty: raw::DescriptorType::STORAGE_IMAGE, stages: cs };
        let bindings = [storage(gpu::GBUFFER_NORMAL), storage(gpu::GBUFFER_VIEW), storage(gpu::GBUFFER_ALBEDO), storage(gpu::GBUFFER_EMISSIVE), storage(gpu::BINDING_SHADE_OUTPUT)];
        let set_layout = DescriptorSetLayout::new(device, &bindings)?;
        // Set 0 is the frame's set (LightCb); no push constants.
        let layout = PipelineLayout::new(device, &[&renderer.frame_layout, &set_layout, &renderer.env_layout], 0, cs)?;

        let (width, height) = (target.width(), target.height());
        let names = ["G-buffer normal", "G-buffer view", "G-buffer albedo", "G-buffer emissive"];
        let gbuffer = names.iter().map(|n| Image::new(device, n, ImageDesc::gbuffer_target(width, height, gpu::GBUFFER_FORMAT))).collect::<vk::Result<Vec<_>>>()?;
        let pool = DescriptorPool::new(device, 1, bindings.len() as u32)?;
        let set = pool.allocate(&set_layout)?;
        for (binding, image) in [gpu::GBUFFER_NORMAL, gpu::GBUFFER_VIEW, gpu::GBUFFER_ALBEDO, gpu::GBUFFER_EMISSIVE].into_iter().zip(&gbuffer) {
            pool.write_storage_image(set, binding, image);
        }
        pool.write_storage_image(set, gpu::BINDING_SHADE_OUTPUT, &target.color);
        Ok(GbufferPass { device: device.clone(), module, _set_layout: set_layout, layout, pipelines: HashMap::new(), current: None, gbuffer, _pool: pool, set, width, height })
    }

    /// Device memory of the G-buffer images.
    pub fn gbuffer_bytes(&self) -> u64 {
        self.gbuffer.iter().map(|i| i.bytes).sum()
    }

    /// Makes the shading pipeline of `scene` current: its light loop unrolled for the
    /// scene's light count (LIGHT_COUNT), or the loop over LightCb.numLights when
    /// `specialize` is off. Returns its description when it had to be built.
    pub fn prepare(&mut self, key: VariantKey, scene: &Scene, specialize: bool) -> Result<Option<String>> {
        let lights = specialize.then(|| gpu::directional_count(&scene.lights) as u32);
        // The material maps do not reach this pass; ALL leaves their constants at the
        // shader's defaults and keys the pipeline by frame and light count alone.
        let pk = PipelineKey { frame: key, material: MaterialVariant::ALL, lights, punctual: !specialize || scene.has_punctual_lights() };
        self.current = Some(pk);
        if self.pipelines.contains_key(&pk) {
            return Ok(None);
        }
        let pipeline = ComputePipeline::new(&self.device, &self.module, &pk.spec_constants(), &self.layout)?;
        self.pipelines.insert(pk, pipeline);
        Ok(Some(describe(&pk)))
    }

    /// Appends the G-buffer pass (into the G-buffer and the target's depth), `between`
    /// (a timestamp, say) and the shading pass (into the target's colour image).
    pub fn passes<'a>(&'a self, graph: &mut graph::Frame<'a>, inp: FrameInputs<'a>, targets: TargetImages<'a>, between: impl FnOnce(&mut CommandRecorder) + 'a) {
        let mut uses: Vec<Use> = self.gbuffer.iter().map(|i| Use::overwrite(i, Access::ColorAttachment)).collect();
        uses.push(Use::overwrite(targets.depth, Access::DepthAttachment));
        uses.extend(inp.env.images().map(|i| Use::keep(i, Access::FragmentSampled)));
        uses.extend(inp.posed(Access::VertexInput));
        graph.pass("gbuffer", uses, move |rec| {
            let colors: Vec<&Image> = self.gbuffer.iter().collect();
            rec.begin_rendering_targets(&colors, GBUFFER_CLEAR, Some(targets.depth));
            record_draws(rec, inp.renderer, inp.key, &inp.frame.data, inp.scene, inp.res, inp.env)?;
            rec.end_rendering();
            between(rec);
            Ok(())
        });
        crate::render::ao::from_geometry_depth(graph, inp, targets.depth);
        let mut uses: Vec<Use> = self.gbuffer.iter().map(|i| Use::keep(i, Access::ComputeStorageRead)).collect();
        uses.push(Use::overwrite(targets.color, Access::ComputeStorageWrite));
        uses.extend(inp.env.images().map(|i| Use::keep(i, Access::ComputeSampled)));
        uses.extend(inp.frame.data.shadows.read(Access::ComputeSampled));
        uses.push(inp.frame.data.ao.read(Access::ComputeSampled));
        uses.extend(inp.frame.data.clusters_read(Access::ComputeStorageRead));
        graph.pass("shade", uses, move |rec| {
            let pipeline = self.current.and_then(|k| self.pipelines.get(&k)).ok_or_else(|| Error::Unsupported("the compute path's shading pipeline was not prepared".into()))?;
            rec.bind_compute_pipeline(pipeline);
            // ModelCb's dynamic offset: any in-range value, the shading pass does not read it.
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &self.layout, gpu::SET_FRAME, inp.frame.data.set, &[0]);
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &self.layout, gpu::SET_GBUFFER, self.set, &[]);
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &self.layout, gpu::SET_ENV, inp.env.set, &[]);
            rec.dispatch(self.width.div_ceil(gpu::SHADE_GROUP_SIZE), self.height.div_ceil(gpu::SHADE_GROUP_SIZE), 1);
            Ok(())
        });
    }
}

/// What `--stats` lists for a shading pipeline.
fn describe(key: &PipelineKey) -> String {
    let lights = key.lights.map_or("n lights (loop)".to_string(), |n| format!("{n} lights"));
    let g = gpu::SHADE_GROUP_SIZE;
    let fp16 = if key.frame.precision == Precision::F16 { " fp16" } else { "" };
    format!("shade {}/{:?}{fp16} {lights} (compute, {g}x{g} groups)", key.frame.shading.name(), key.frame.target)
}
