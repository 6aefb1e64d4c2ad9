//! The window's target: the same HDR colour + depth images the offscreen path draws
//! into, and the present pass that converts them for display (glsl/present.frag, the
//! GPU twin of `output::display_rgba8`).

use super::{Error, Result};
use crate::output::ColorMode;
use crate::vk::{
    self, ColorFormat, CommandRecorder, DescriptorPool, DescriptorSetLayout, Device, GraphicsPipeline, GraphicsPipelineDesc, Image, ImageDesc,
    LayoutBinding, PipelineLayout, Sampler, SamplerDesc, ShaderModule, SpecConstants,
};
use ash::vk as raw;
use std::sync::Arc;

/// Bindings of present.frag's set 0.
pub const BINDING_HDR_FRAME: u32 = 0;
pub const BINDING_HDR_SAMPLER: u32 = 1;

/// present.frag's push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PresentPc {
    /// COLOR_MODE_BOOK (0) or COLOR_MODE_LINEAR (1), as in tonemap.glsl.
    pub color_mode: u32,
    pub srgb_target: u32,
}

/// The HDR format the window renders the scene into: the display path's precision, the
/// same variant key the offscreen PNG path uses.
pub const HDR_FORMAT: ColorFormat = ColorFormat::Rgba16f;

/// The present pass: fullscreen triangle, one pipeline for the swapchain's format.
pub struct PresentPass {
    device: Arc<Device>,
    set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    sampler: Sampler,
    vertex: ShaderModule,
    fragment: ShaderModule,
    pipeline: Option<(raw::Format, GraphicsPipeline)>,
}

fn embedded(device: &Arc<Device>, name: &str) -> Result<ShaderModule> {
    let spv = crate::shaders::get(name).ok_or_else(|| Error::MissingShader(name.into()))?;
    Ok(ShaderModule::new(device, name, spv)?)
}

impl PresentPass {
    pub fn new(device: &Arc<Device>) -> Result<PresentPass> {
        let fs = raw::ShaderStageFlags::FRAGMENT;
        let set_layout = DescriptorSetLayout::new(
            device,
            &[
                LayoutBinding { binding: BINDING_HDR_FRAME, ty: raw::DescriptorType::SAMPLED_IMAGE, stages: fs },
                LayoutBinding { binding: BINDING_HDR_SAMPLER, ty: raw::DescriptorType::SAMPLER, stages: fs },
            ],
        )?;
        let layout = PipelineLayout::new(device, &[&set_layout], std::mem::size_of::<PresentPc>() as u32, fs)?;
        // texelFetch ignores filtering; nearest + clamp says so.
        let sampler = Sampler::new(
            device,
            SamplerDesc {
                mag: raw::Filter::NEAREST,
                min: raw::Filter::NEAREST,
                mipmap: raw::SamplerMipmapMode::NEAREST,
                wrap_u: raw::SamplerAddressMode::CLAMP_TO_EDGE,
                wrap_v: raw::SamplerAddressMode::CLAMP_TO_EDGE,
                mipmaps: false,
                min_level: 0,
            },
        )?;
        Ok(PresentPass {
            device: device.clone(),
            set_layout,
            layout,
            sampler,
            vertex: embedded(device, "present.vert")?,
            fragment: embedded(device, "present.frag")?,
            pipeline: None,
        })
    }

    /// Swaps in new shader code (hot reload); the pipeline is rebuilt on next use. The
    /// caller makes sure no submitted frame still uses the old pipeline.
    pub fn replace_shaders(&mut self, vertex_spv: &[u8], fragment_spv: &[u8]) -> Result<()> {
        let vertex = ShaderModule::new(&self.device, "present.vert", vertex_spv)?;
        let fragment = ShaderModule::new(&self.device, "present.frag", fragment_spv)?;
        self.pipeline = None;
        self.vertex = vertex;
        self.fragment = fragment;
        Ok(())
    }

    /// Builds the pipeline for swapchain `format` unless it exists.
    pub fn prepare(&mut self, format: raw::Format) -> Result<()> {
        if self.pipeline.as_ref().is_some_and(|(f, _)| *f == format) {
            return Ok(());
        }
        let spec = SpecConstants::default();
        let p = GraphicsPipeline::new(
            &self.device,
            &GraphicsPipelineDesc {
                vertex: &self.vertex,
                fragment: Some(&self.fragment),
                spec: &spec,
                layout: &self.layout,
                vertex_stride: 0,
                attributes: &[],
                color_formats: &[format],
                depth_format: None,
                cull: raw::CullModeFlags::NONE,
                samples: 1,
                blend_over: false,
                extra_streams: &[],
                front_face_clockwise: false,
                depth_bias: None,
            },
        )?;
        self.pipeline = Some((format, p));
        Ok(())
    }

    /// Records the conversion of `target`'s colour image (in SHADER_READ_ONLY_OPTIMAL)
    /// into the current rendering scope.
    pub fn record(&self, rec: &mut CommandRecorder, target: &HdrTarget, color: ColorMode, srgb_target: bool) -> Result<()> {
        let (_, pipeline) = self.pipeline.as_ref().ok_or_else(|| Error::Unsupported("the present pipeline was not prepared".into()))?;
        rec.bind_graphics_pipeline(pipeline);
        rec.bind_descriptor_set(raw::PipelineBindPoint::GRAPHICS, &self.layout, 0, target.set, &[]);
        let pc = PresentPc { color_mode: color_mode_id(color), srgb_target: srgb_target as u32 };
        rec.push_constants(&self.layout, raw::ShaderStageFlags::FRAGMENT, bytemuck::bytes_of(&pc));
        rec.draw(3);
        Ok(())
    }
}

/// tonemap.glsl's COLOR_MODE_* value of `color`.
pub fn color_mode_id(color: ColorMode) -> u32 {
    match color {
        ColorMode::Book => 0,
        ColorMode::Linear => 1,
    }
}

/// One frame slot's HDR colour (sampled by the present pass) and depth images.
pub struct HdrTarget {
    pub color: Image,
    pub depth: Image,
    _pool: DescriptorPool,
    set: raw::DescriptorSet,
}

impl HdrTarget {
    pub fn new(device: &Arc<Device>, pass: &PresentPass, width: u32, height: u32) -> Result<HdrTarget> {
        let mut desc = ImageDesc::color_target(width, height, HDR_FORMAT.vk());
        // Sampled by the present pass; read and written by the background pass.
        desc.usage |= raw::ImageUsageFlags::SAMPLED | raw::ImageUsageFlags::STORAGE;
        let color = Image::new(device, "window HDR colour", desc)?;
        let depth = Image::new(device, "window depth", ImageDesc::depth_target(width, height, vk::target::DEPTH_FORMAT))?;
        let pool = DescriptorPool::new(device, 1, 1)?;
        let set = pool.allocate(&pass.set_layout)?;
        pool.write_sampled_image(set, BINDING_HDR_FRAME, &color);
        pool.write_sampler(set, BINDING_HDR_SAMPLER, &pass.sampler);
        Ok(HdrTarget { color, depth, _pool: pool, set })
    }

    pub fn width(&self) -> u32 {
        self.color.desc.width
    }

    pub fn height(&self) -> u32 {
        self.color.desc.height
    }
}
