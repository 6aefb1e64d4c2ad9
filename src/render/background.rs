//! The background pass (glsl/include/background.glsl): after the scene passes, a compute
//! shader adds the environment (unfiltered or blurred) or a colour behind the scene,
//! weighted by 1 - coverage, in the frame's own colour image; alpha keeps the coverage.

use super::graph::{Frame, Use};
use super::{gpu, Background, Error, FrameInputs, Result};
use crate::vk::{Access, ColorFormat, ComputePipeline, DescriptorPool, DescriptorSetLayout, Device, Image, LayoutBinding, PipelineLayout, ShaderModule, SpecConstants};
use ash::vk as raw;
use glam::Mat4;
use std::sync::Arc;

/// The perceptual roughness of the prefiltered mip `--background blur` shows: a soft but
/// recognisable environment.
pub const BLUR_ROUGHNESS: f32 = 0.5;

/// background.glsl's BACKGROUND_* modes.
const MODE_ENV: u32 = 0;
const MODE_BLUR: u32 = 1;
const MODE_COLOR: u32 = 2;

/// background.glsl's push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BackgroundPc {
    pub clip_to_world: [[f32; 4]; 4],
    pub eye: [f32; 4],
    pub color: [f32; 4],
    pub mode: u32,
    pub blur_roughness: f32,
    pub _pad: [u32; 2],
}

/// The background shader's layouts and pipeline for one target format: built once per
/// renderer (`Renderer::background_pipeline`) and shared by every target it draws into
/// (a driver that compiles at pipeline creation, lavapipe, pays it once per batch).
pub struct BackgroundPipeline {
    set_layout: DescriptorSetLayout,
    _empty: DescriptorSetLayout,
    layout: PipelineLayout,
    pipeline: ComputePipeline,
}

impl BackgroundPipeline {
    pub fn new(device: &Arc<Device>, env_layout: &DescriptorSetLayout, format: ColorFormat) -> Result<BackgroundPipeline> {
        let name = match format {
            ColorFormat::Rgba16f => "background_rgba16f.comp",
            ColorFormat::Rgba32f => "background_rgba32f.comp",
        };
        let spv = crate::shaders::get(name).ok_or_else(|| Error::MissingShader(name.into()))?;
        let module = ShaderModule::new(device, name, spv)?;
        let cs = raw::ShaderStageFlags::COMPUTE;
        let set_layout = DescriptorSetLayout::new(device, &[LayoutBinding { binding: 0, ty: raw::DescriptorType::STORAGE_IMAGE, stages: cs }])?;
        // Set 1 is unused: the environment keeps its number (SET_ENV) in every layout.
        let empty = DescriptorSetLayout::new(device, &[])?;
        let layout = PipelineLayout::new(device, &[&set_layout, &empty, env_layout], std::mem::size_of::<BackgroundPc>() as u32, cs)?;
        let pipeline = ComputePipeline::new(device, &module, &SpecConstants::default(), &layout)?;
        Ok(BackgroundPipeline { set_layout, _empty: empty, layout, pipeline })
    }
}

pub struct BackgroundPass {
    shared: Arc<BackgroundPipeline>,
    _pool: DescriptorPool,
    set: raw::DescriptorSet,
    background: Background,
    width: u32,
    height: u32,
}

impl BackgroundPass {
    /// The pass for `target` (a colour image with STORAGE usage, of `format`); None for
    /// `Background::Transparent`, which needs no pass.
    pub fn new(device: &Arc<Device>, renderer: &super::Renderer, target: &Image, format: ColorFormat, background: Background) -> Result<Option<BackgroundPass>> {
        if background == Background::Transparent {
            return Ok(None);
        }
        if !target.desc.usage.contains(raw::ImageUsageFlags::STORAGE) || target.desc.samples != 1 {
            return Err(Error::Unsupported("the background pass needs a single-sample colour image with storage usage".into()));
        }
        let shared = renderer.background_pipeline(format)?;
        let pool = DescriptorPool::new(device, 1, 1)?;
        let set = pool.allocate(&shared.set_layout)?;
        pool.write_storage_image(set, 0, target);
        Ok(Some(BackgroundPass {
            shared,
            _pool: pool,
            set,
            background,
            width: target.desc.width,
            height: target.desc.height,
        }))
    }

    /// Appends the pass over `color` (the image given to `new`).
    pub fn pass<'a>(&'a self, graph: &mut Frame<'a>, inp: FrameInputs<'a>, color: &'a Image) {
        let aspect = self.width as f32 / self.height.max(1) as f32;
        let cam = &inp.scene.camera;
        let clip_to_world = (cam.view_to_clip(aspect) * cam.world_to_view()).inverse();
        let (mode, c) = match self.background {
            Background::Env => (MODE_ENV, [0.0; 3]),
            Background::Blur => (MODE_BLUR, [0.0; 3]),
            Background::Color(c) => (MODE_COLOR, c),
            Background::Transparent => return,
        };
        let pc = BackgroundPc {
            clip_to_world: if clip_to_world.is_finite() { clip_to_world.to_cols_array_2d() } else { Mat4::IDENTITY.to_cols_array_2d() },
            eye: [cam.eye.x, cam.eye.y, cam.eye.z, 1.0],
            color: [c[0], c[1], c[2], 0.0],
            mode,
            blur_roughness: BLUR_ROUGHNESS,
            _pad: [0; 2],
        };
        let mut uses = vec![Use::keep(color, Access::ComputeStorageReadWrite)];
        uses.extend(inp.env.images().map(|i| Use::keep(i, Access::ComputeSampled)));
        graph.pass("background", uses, move |rec| {
            let s = &self.shared;
            rec.bind_compute_pipeline(&s.pipeline);
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &s.layout, 0, self.set, &[]);
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &s.layout, gpu::SET_ENV, inp.env.set, &[]);
            rec.push_constants(&s.layout, raw::ShaderStageFlags::COMPUTE, bytemuck::bytes_of(&pc));
            rec.dispatch(self.width.div_ceil(gpu::SHADE_GROUP_SIZE), self.height.div_ceil(gpu::SHADE_GROUP_SIZE), 1);
            Ok(())
        });
    }
}
