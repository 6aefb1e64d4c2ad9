//! Descriptor set layouts, a pool, and set updates.

use super::{Buffer, Device, Image, Result, Sampler, VkContext};
use ash::vk;
use std::sync::Arc;

/// One binding of a set layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LayoutBinding {
    pub binding: u32,
    pub ty: vk::DescriptorType,
    pub stages: vk::ShaderStageFlags,
}

pub struct DescriptorSetLayout {
    device: Arc<Device>,
    pub(crate) raw: vk::DescriptorSetLayout,
    pub bindings: Vec<LayoutBinding>,
}

impl DescriptorSetLayout {
    pub fn new(device: &Arc<Device>, bindings: &[LayoutBinding]) -> Result<DescriptorSetLayout> {
        let raw_bindings: Vec<_> = bindings
            .iter()
            .map(|b| vk::DescriptorSetLayoutBinding::default().binding(b.binding).descriptor_type(b.ty).descriptor_count(1).stage_flags(b.stages))
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&raw_bindings);
        // SAFETY: the device is alive; `info` points at a local vector.
        let raw = unsafe { device.raw.create_descriptor_set_layout(&info, None) }.ctx("creating a descriptor set layout")?;
        Ok(DescriptorSetLayout { device: device.clone(), raw, bindings: bindings.to_vec() })
    }
}

impl Drop for DescriptorSetLayout {
    fn drop(&mut self) {
        // SAFETY: pipelines layouts built from it keep no reference after creation.
        unsafe { self.device.raw.destroy_descriptor_set_layout(self.raw, None) };
    }
}

/// A pool from which sets are allocated; the sets die with the pool.
pub struct DescriptorPool {
    device: Arc<Device>,
    raw: vk::DescriptorPool,
}

impl DescriptorPool {
    /// A pool for `max_sets` sets with up to `per_type` descriptors of each type in total.
    pub fn new(device: &Arc<Device>, max_sets: u32, per_type: u32) -> Result<DescriptorPool> {
        let sizes: Vec<_> = [
            vk::DescriptorType::UNIFORM_BUFFER,
            vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
            vk::DescriptorType::STORAGE_BUFFER,
            vk::DescriptorType::STORAGE_IMAGE,
            vk::DescriptorType::SAMPLED_IMAGE,
            vk::DescriptorType::SAMPLER,
            vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        ]
        .iter()
        .map(|&ty| vk::DescriptorPoolSize { ty, descriptor_count: per_type.max(1) })
        .collect();
        let info = vk::DescriptorPoolCreateInfo::default().max_sets(max_sets.max(1)).pool_sizes(&sizes);
        // SAFETY: the device is alive.
        let raw = unsafe { device.raw.create_descriptor_pool(&info, None) }.ctx("creating a descriptor pool")?;
        Ok(DescriptorPool { device: device.clone(), raw })
    }

    pub fn allocate(&self, layout: &DescriptorSetLayout) -> Result<vk::DescriptorSet> {
        let layouts = [layout.raw];
        let info = vk::DescriptorSetAllocateInfo::default().descriptor_pool(self.raw).set_layouts(&layouts);
        // SAFETY: pool and layout belong to this device.
        Ok(unsafe { self.device.raw.allocate_descriptor_sets(&info) }.ctx("allocating a descriptor set")?[0])
    }

    /// Points `binding` of `set` at a buffer range.
    pub fn write_buffer(&self, set: vk::DescriptorSet, binding: u32, ty: vk::DescriptorType, buffer: &Buffer, range: u64) {
        let info = [vk::DescriptorBufferInfo { buffer: buffer.raw, offset: 0, range }];
        let write = [vk::WriteDescriptorSet::default().dst_set(set).dst_binding(binding).descriptor_type(ty).buffer_info(&info)];
        // SAFETY: the set is not in use by the GPU (sets are written before first submission).
        unsafe { self.device.raw.update_descriptor_sets(&write, &[]) };
    }

    pub fn write_sampled_image(&self, set: vk::DescriptorSet, binding: u32, image: &Image) {
        let info = [vk::DescriptorImageInfo { sampler: vk::Sampler::null(), image_view: image.view, image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL }];
        let write = [vk::WriteDescriptorSet::default().dst_set(set).dst_binding(binding).descriptor_type(vk::DescriptorType::SAMPLED_IMAGE).image_info(&info)];
        // SAFETY: as in write_buffer.
        unsafe { self.device.raw.update_descriptor_sets(&write, &[]) };
    }

    /// Points `binding` of `set` at `image` (whole view, SHADER_READ_ONLY_OPTIMAL) with
    /// `sampler`, as a combined image sampler.
    pub fn write_combined(&self, set: vk::DescriptorSet, binding: u32, image: &Image, sampler: &Sampler) {
        self.write_combined_view(set, binding, image.view, sampler);
    }

    /// Points `binding` of `set` at image view `view` (SHADER_READ_ONLY_OPTIMAL) with
    /// `sampler`, as a combined image sampler: an image another owner keeps alive.
    pub fn write_combined_view(&self, set: vk::DescriptorSet, binding: u32, view: vk::ImageView, sampler: &Sampler) {
        let info = [vk::DescriptorImageInfo { sampler: sampler.raw, image_view: view, image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL }];
        let write = [vk::WriteDescriptorSet::default().dst_set(set).dst_binding(binding).descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER).image_info(&info)];
        // SAFETY: as in write_buffer; the caller keeps the view alive while the set is used.
        unsafe { self.device.raw.update_descriptor_sets(&write, &[]) };
    }

    /// Points `binding` of `set` at mip `level` of `image` (every layer) as a storage image.
    pub fn write_storage_mip(&self, set: vk::DescriptorSet, binding: u32, image: &Image, level: u32) {
        let info = [vk::DescriptorImageInfo { sampler: vk::Sampler::null(), image_view: image.mip_view(level), image_layout: vk::ImageLayout::GENERAL }];
        let write = [vk::WriteDescriptorSet::default().dst_set(set).dst_binding(binding).descriptor_type(vk::DescriptorType::STORAGE_IMAGE).image_info(&info)];
        // SAFETY: as in write_buffer.
        unsafe { self.device.raw.update_descriptor_sets(&write, &[]) };
    }

    /// Points `binding` of `set` at `image` as a storage image (read or written by a
    /// compute shader in the GENERAL layout).
    pub fn write_storage_image(&self, set: vk::DescriptorSet, binding: u32, image: &Image) {
        let info = [vk::DescriptorImageInfo { sampler: vk::Sampler::null(), image_view: image.view, image_layout: vk::ImageLayout::GENERAL }];
        let write = [vk::WriteDescriptorSet::default().dst_set(set).dst_binding(binding).descriptor_type(vk::DescriptorType::STORAGE_IMAGE).image_info(&info)];
        // SAFETY: as in write_buffer.
        unsafe { self.device.raw.update_descriptor_sets(&write, &[]) };
    }

    pub fn write_sampler(&self, set: vk::DescriptorSet, binding: u32, sampler: &Sampler) {
        let info = [vk::DescriptorImageInfo { sampler: sampler.raw, image_view: vk::ImageView::null(), image_layout: vk::ImageLayout::UNDEFINED }];
        let write = [vk::WriteDescriptorSet::default().dst_set(set).dst_binding(binding).descriptor_type(vk::DescriptorType::SAMPLER).image_info(&info)];
        // SAFETY: as in write_buffer.
        unsafe { self.device.raw.update_descriptor_sets(&write, &[]) };
    }
}

impl Drop for DescriptorPool {
    fn drop(&mut self) {
        // SAFETY: no submitted work still uses sets from this pool.
        unsafe { self.device.raw.destroy_descriptor_pool(self.raw, None) };
    }
}
