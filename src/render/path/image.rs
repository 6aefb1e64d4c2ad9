//! The path tracer's frame so far into an image (`kagami view --integrator path`):
//! glsl/path_resolve.comp, the mean of the two halves per pixel, into a storage image.

use super::{Error, PathTracer, Result, PATH_GROUP};
use crate::vk::{Access, ComputePipeline, DescriptorPool, DescriptorSetLayout, LayoutBinding, PipelineLayout, ShaderModule, SpecConstants};
use ash::vk as raw;

/// path_resolve.comp: the mean of the two halves into a storage image.
pub(super) struct Resolve {
    pipeline: ComputePipeline,
    layout: PipelineLayout,
    set: raw::DescriptorSet,
    image: raw::ImageView,
    _pool: DescriptorPool,
    _set_layout: DescriptorSetLayout,
    _module: ShaderModule,
}

impl PathTracer {
    /// Records the mean of the samples so far into `image` (a storage image of the frame's
    /// size, HDR_FORMAT), after the passes recorded before.
    pub fn record_resolve(&mut self, rec: &mut crate::vk::CommandRecorder, image: &crate::vk::Image) -> Result<()> {
        if !self.resolves.iter().any(|r| r.image == image.view) {
            let r = self.make_resolve(image)?;
            self.resolves.push(r);
        }
        let Some(r) = self.resolves.iter().find(|r| r.image == image.view) else { unreachable!("made above") };
        rec.access_buffer(&self.accum, Access::ComputeStorageRead);
        rec.access_discard(image, Access::ComputeStorageWrite);
        rec.bind_compute_pipeline(&r.pipeline);
        rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &r.layout, 0, r.set, &[]);
        let pc = [self.width, self.height, self.done];
        rec.push_constants(&r.layout, raw::ShaderStageFlags::COMPUTE, bytemuck::cast_slice(&pc));
        rec.dispatch(self.width.div_ceil(PATH_GROUP), self.height.div_ceil(PATH_GROUP), 1);
        Ok(())
    }

    fn make_resolve(&self, image: &crate::vk::Image) -> Result<Resolve> {
        let device = &self.device;
        let name = "path_resolve.comp";
        let spv = crate::shaders::get(name).ok_or_else(|| Error::Unsupported(format!("shader {name} is not embedded")))?;
        let module = ShaderModule::new(device, name, spv)?;
        let cs = raw::ShaderStageFlags::COMPUTE;
        let bindings = [LayoutBinding { binding: 0, ty: raw::DescriptorType::STORAGE_BUFFER, stages: cs }, LayoutBinding { binding: 1, ty: raw::DescriptorType::STORAGE_IMAGE, stages: cs }];
        let set_layout = DescriptorSetLayout::new(device, &bindings)?;
        let layout = PipelineLayout::new(device, &[&set_layout], 12, cs)?;
        let pipeline = ComputePipeline::new(device, &module, &SpecConstants::default(), &layout)?;
        let pool = DescriptorPool::new(device, 1, 2)?;
        let set = pool.allocate(&set_layout)?;
        pool.write_buffer(set, 0, raw::DescriptorType::STORAGE_BUFFER, &self.accum, self.accum.size);
        pool.write_storage_image(set, 1, image);
        Ok(Resolve { pipeline, layout, set, image: image.view, _pool: pool, _set_layout: set_layout, _module: module })
    }
}
