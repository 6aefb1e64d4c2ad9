//! Shader modules, pipeline layouts and pipelines (graphics with dynamic rendering, compute).

use super::{DescriptorSetLayout, Device, Error, Result, VkContext};
use ash::vk;
use std::sync::Arc;

pub struct ShaderModule {
    device: Arc<Device>,
    pub(crate) raw: vk::ShaderModule,
}

impl ShaderModule {
    /// A module from SPIR-V bytes (as embedded by build.rs or compiled at run time).
    pub fn new(device: &Arc<Device>, name: &str, spirv: &[u8]) -> Result<ShaderModule> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv)).map_err(|e| Error::Other(format!("shader {name}: invalid SPIR-V: {e}")))?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: the code is a complete SPIR-V module validated by the compiler that produced it.
        let raw = unsafe { device.raw.create_shader_module(&info, None) }.ctx("creating a shader module")?;
        Ok(ShaderModule { device: device.clone(), raw })
    }
}

impl Drop for ShaderModule {
    fn drop(&mut self) {
        // SAFETY: pipelines do not reference the module after creation.
        unsafe { self.device.raw.destroy_shader_module(self.raw, None) };
    }
}

/// Specialization constants: `(constant_id, value)` pairs, all 32-bit.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct SpecConstants(pub Vec<(u32, u32)>);

impl SpecConstants {
    fn entries_and_data(&self) -> (Vec<vk::SpecializationMapEntry>, Vec<u8>) {
        let entries = self
            .0
            .iter()
            .enumerate()
            .map(|(i, &(id, _))| vk::SpecializationMapEntry { constant_id: id, offset: (i * 4) as u32, size: 4 })
            .collect();
        let data = self.0.iter().flat_map(|&(_, v)| v.to_ne_bytes()).collect();
        (entries, data)
    }
}

pub struct PipelineLayout {
    device: Arc<Device>,
    pub(crate) raw: vk::PipelineLayout,
    pub push_stages: vk::ShaderStageFlags,
}

impl PipelineLayout {
    pub fn new(device: &Arc<Device>, sets: &[&DescriptorSetLayout], push_bytes: u32, push_stages: vk::ShaderStageFlags) -> Result<PipelineLayout> {
        let raw_sets: Vec<_> = sets.iter().map(|s| s.raw).collect();
        let ranges = [vk::PushConstantRange { stage_flags: push_stages, offset: 0, size: push_bytes }];
        let mut info = vk::PipelineLayoutCreateInfo::default().set_layouts(&raw_sets);
        if push_bytes > 0 {
            info = info.push_constant_ranges(&ranges);
        }
        // SAFETY: the set layouts are alive for the call.
        let raw = unsafe { device.raw.create_pipeline_layout(&info, None) }.ctx("creating a pipeline layout")?;
        Ok(PipelineLayout { device: device.clone(), raw, push_stages })
    }
}

impl Drop for PipelineLayout {
    fn drop(&mut self) {
        // SAFETY: pipelines created with it are dropped first by their owners.
        unsafe { self.device.raw.destroy_pipeline_layout(self.raw, None) };
    }
}

/// A vertex attribute: location, format, byte offset in the vertex.
pub type VertexAttribute = (u32, vk::Format, u32);

/// Everything that decides a graphics pipeline.
pub struct GraphicsPipelineDesc<'a> {
    pub vertex: &'a ShaderModule,
    /// None: no fragment stage (a depth-only pass: the rasterizer writes depth alone,
    /// which a CPU driver does far faster than running an empty shader per fragment).
    pub fragment: Option<&'a ShaderModule>,
    pub spec: &'a SpecConstants,
    pub layout: &'a PipelineLayout,
    pub vertex_stride: u32,
    pub attributes: &'a [VertexAttribute],
    /// One format per colour attachment, in attachment order (the fragment shader's
    /// output locations).
    pub color_formats: &'a [vk::Format],
    pub depth_format: Option<vk::Format>,
    pub cull: vk::CullModeFlags,
    /// Rasterization samples: 1, or 2, 4, 8 for MSAA (the attachments must match).
    pub samples: u32,
    /// Premultiplied "over" blending (colour and alpha: ONE, ONE_MINUS_SRC_ALPHA) with
    /// the depth test kept and depth writes off: glTF alphaMode BLEND.
    pub blend_over: bool,
    /// Vertex streams besides binding 0: (location, binding, format, stride), offset 0.
    pub extra_streams: &'a [(u32, u32, vk::Format, u32)],
    /// Front faces wind clockwise (a mirroring model transform); else counter-clockwise.
    pub front_face_clockwise: bool,
    /// Depth bias (constant factor, slope factor) added to every fragment's depth: the
    /// shadow maps' (render/shadow/mod.rs). None: no bias.
    pub depth_bias: Option<(f32, f32)>,
}

pub struct GraphicsPipeline {
    device: Arc<Device>,
    pub(crate) raw: vk::Pipeline,
}

impl GraphicsPipeline {
    pub fn new(device: &Arc<Device>, desc: &GraphicsPipelineDesc) -> Result<GraphicsPipeline> {
        let (entries, data) = desc.spec.entries_and_data();
        let spec = vk::SpecializationInfo::default().map_entries(&entries).data(&data);
        let mut stages = vec![vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::VERTEX).module(desc.vertex.raw).name(c"main").specialization_info(&spec)];
        if let Some(f) = desc.fragment {
            stages.push(vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::FRAGMENT).module(f.raw).name(c"main").specialization_info(&spec));
        }
        // A pass with no vertex input (a full-screen triangle from gl_VertexIndex) declares
        // no binding: a declared one must have a buffer bound at every draw.
        let mut bindings = if desc.attributes.is_empty() && desc.vertex_stride == 0 {
            Vec::new()
        } else {
            vec![vk::VertexInputBindingDescription { binding: 0, stride: desc.vertex_stride, input_rate: vk::VertexInputRate::VERTEX }]
        };
        let mut attributes: Vec<_> = desc
            .attributes
            .iter()
            .map(|&(location, format, offset)| vk::VertexInputAttributeDescription { location, binding: 0, format, offset })
            .collect();
        for &(location, binding, format, stride) in desc.extra_streams {
            bindings.push(vk::VertexInputBindingDescription { binding, stride, input_rate: vk::VertexInputRate::VERTEX });
            attributes.push(vk::VertexInputAttributeDescription { location, binding, format, offset: 0 });
        }
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default().vertex_binding_descriptions(&bindings).vertex_attribute_descriptions(&attributes);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(desc.cull)
            .front_face(if desc.front_face_clockwise { vk::FrontFace::CLOCKWISE } else { vk::FrontFace::COUNTER_CLOCKWISE })
            .depth_bias_enable(desc.depth_bias.is_some())
            .depth_bias_constant_factor(desc.depth_bias.map_or(0.0, |b| b.0))
            .depth_bias_slope_factor(desc.depth_bias.map_or(0.0, |b| b.1))
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(super::image::sample_count_flag(desc.samples));
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(desc.depth_format.is_some())
            .depth_write_enable(desc.depth_format.is_some() && !desc.blend_over)
            .depth_compare_op(vk::CompareOp::LESS);
        let mut att = vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA);
        if desc.blend_over {
            att = att
                .blend_enable(true)
                .src_color_blend_factor(vk::BlendFactor::ONE)
                .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
                .color_blend_op(vk::BlendOp::ADD)
                .src_alpha_blend_factor(vk::BlendFactor::ONE)
                .dst_alpha_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
                .alpha_blend_op(vk::BlendOp::ADD);
        }
        let blend_att = vec![att; desc.color_formats.len()];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_att);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(desc.color_formats)
            .depth_attachment_format(desc.depth_format.unwrap_or(vk::Format::UNDEFINED));
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(desc.layout.raw)
            .push_next(&mut rendering);
        // SAFETY: every state struct above outlives the call; modules and layout are alive.
        let raw = unsafe { device.raw.create_graphics_pipelines(device.pipeline_cache(), &[info], None) }
            .map_err(|(_, result)| Error::Vk { what: "creating a graphics pipeline", result })?[0];
        Ok(GraphicsPipeline { device: device.clone(), raw })
    }
}

impl Drop for GraphicsPipeline {
    fn drop(&mut self) {
        // SAFETY: owners wait for submissions that use the pipeline before dropping it.
        unsafe { self.device.raw.destroy_pipeline(self.raw, None) };
    }
}

pub struct ComputePipeline {
    device: Arc<Device>,
    pub(crate) raw: vk::Pipeline,
}

impl ComputePipeline {
    pub fn new(device: &Arc<Device>, module: &ShaderModule, spec: &SpecConstants, layout: &PipelineLayout) -> Result<ComputePipeline> {
        let (entries, data) = spec.entries_and_data();
        let spec_info = vk::SpecializationInfo::default().map_entries(&entries).data(&data);
        let stage = vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::COMPUTE).module(module.raw).name(c"main").specialization_info(&spec_info);
        let info = vk::ComputePipelineCreateInfo::default().stage(stage).layout(layout.raw);
        // SAFETY: module and layout are alive; the spec data outlives the call.
        let raw = unsafe { device.raw.create_compute_pipelines(device.pipeline_cache(), &[info], None) }
            .map_err(|(_, result)| Error::Vk { what: "creating a compute pipeline", result })?[0];
        Ok(ComputePipeline { device: device.clone(), raw })
    }
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        // SAFETY: as for GraphicsPipeline.
        unsafe { self.device.raw.destroy_pipeline(self.raw, None) };
    }
}
