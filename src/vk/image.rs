//! 2D images with one view, and samplers.

use super::{Device, Error, Result, VkContext};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// What an image is: a small `Copy` description with named constructors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ImageDesc {
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub mip_levels: u32,
    pub usage: vk::ImageUsageFlags,
    pub aspect: vk::ImageAspectFlags,
    /// Samples per texel: 1, or 2, 4, 8 for a multisampled attachment.
    pub samples: u32,
}

impl ImageDesc {
    pub fn texture(width: u32, height: u32, format: vk::Format, mip_levels: u32) -> ImageDesc {
        ImageDesc {
            width,
            height,
            format,
            mip_levels,
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            aspect: vk::ImageAspectFlags::COLOR,
            samples: 1,
        }
    }
    pub fn color_target(width: u32, height: u32, format: vk::Format) -> ImageDesc {
        ImageDesc {
            width,
            height,
            format,
            mip_levels: 1,
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            aspect: vk::ImageAspectFlags::COLOR,
            samples: 1,
        }
    }
    /// A colour target that a compute shader writes (storage image) and that is then
    /// copied out; never a render attachment.
    pub fn storage_target(width: u32, height: u32, format: vk::Format) -> ImageDesc {
        ImageDesc { usage: vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC, ..ImageDesc::color_target(width, height, format) }
    }
    /// A G-buffer target: rendered into, then read by a compute shader as a storage image.
    pub fn gbuffer_target(width: u32, height: u32, format: vk::Format) -> ImageDesc {
        ImageDesc { usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::STORAGE, ..ImageDesc::color_target(width, height, format) }
    }
    pub fn depth_target(width: u32, height: u32, format: vk::Format) -> ImageDesc {
        ImageDesc {
            width,
            height,
            format,
            mip_levels: 1,
            usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            aspect: vk::ImageAspectFlags::DEPTH,
            samples: 1,
        }
    }
    /// A multisampled colour attachment: rendered into, then resolved into a
    /// single-sample `color_target` at the end of the pass, never read otherwise.
    pub fn color_target_ms(width: u32, height: u32, format: vk::Format, samples: u32) -> ImageDesc {
        ImageDesc { usage: vk::ImageUsageFlags::COLOR_ATTACHMENT, samples, ..ImageDesc::color_target(width, height, format) }
    }
    /// A depth attachment with `samples` samples per texel.
    pub fn depth_target_ms(width: u32, height: u32, format: vk::Format, samples: u32) -> ImageDesc {
        ImageDesc { samples, ..ImageDesc::depth_target(width, height, format) }
    }
    pub fn full_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange::default().aspect_mask(self.aspect).level_count(self.mip_levels).layer_count(1)
    }
}

/// The flag of a sample count (1, 2, 4, 8, ...: the flags' bits are the counts themselves).
pub(crate) fn sample_count_flag(samples: u32) -> vk::SampleCountFlags {
    vk::SampleCountFlags::from_raw(samples.max(1))
}

pub struct Image {
    device: Arc<Device>,
    pub(crate) raw: vk::Image,
    pub(crate) view: vk::ImageView,
    allocation: Option<Allocation>,
    pub desc: ImageDesc,
    /// Bytes of device memory the image occupies.
    pub bytes: u64,
}

impl Image {
    pub fn new(device: &Arc<Device>, name: &str, desc: ImageDesc) -> Result<Image> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D { width: desc.width, height: desc.height, depth: 1 })
            .mip_levels(desc.mip_levels)
            .array_layers(1)
            .samples(sample_count_flag(desc.samples))
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: the device is alive and `info` is complete.
        let raw = unsafe { device.raw.create_image(&info, None) }.ctx("creating an image")?;
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { device.raw.get_image_memory_requirements(raw) };
        let allocation = device.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: the image is unused and unbound.
                unsafe { device.raw.destroy_image(raw, None) };
                return Err(Error::Alloc { what: format!("image '{name}' ({}x{})", desc.width, desc.height), source });
            }
        };
        let mut image = Image { device: device.clone(), raw, view: vk::ImageView::null(), allocation: None, desc, bytes: requirements.size };
        // SAFETY: the allocation satisfies this image's requirements and is bound once.
        let bound = unsafe { device.raw.bind_image_memory(raw, allocation.memory(), allocation.offset()) };
        image.allocation = Some(allocation);
        bound.ctx("binding image memory")?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(desc.format)
            .subresource_range(desc.full_range());
        // SAFETY: the image is bound to memory and the range lies within it.
        image.view = unsafe { device.raw.create_image_view(&view_info, None) }.ctx("creating an image view")?;
        Ok(image)
    }

    pub fn raw(&self) -> vk::Image {
        self.raw
    }

    pub fn view(&self) -> vk::ImageView {
        self.view
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: GPU work using the image has completed (owners wait on fences first);
        // the view goes before the image, the memory after it.
        unsafe {
            if self.view != vk::ImageView::null() {
                self.device.raw.destroy_image_view(self.view, None);
            }
            self.device.raw.destroy_image(self.raw, None);
        }
        if let Some(a) = self.allocation.take() {
            let _ = self.device.allocator().free(a);
        }
    }
}

/// Sampler state, hashable so that equal samplers are shared.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SamplerDesc {
    pub mag: vk::Filter,
    pub min: vk::Filter,
    pub mipmap: vk::SamplerMipmapMode,
    pub wrap_u: vk::SamplerAddressMode,
    pub wrap_v: vk::SamplerAddressMode,
    /// false: sample mip level 0 only.
    pub mipmaps: bool,
}

impl SamplerDesc {
    /// The book's s0: linear filtering, wrap.
    pub fn linear_wrap() -> SamplerDesc {
        SamplerDesc {
            mag: vk::Filter::LINEAR,
            min: vk::Filter::LINEAR,
            mipmap: vk::SamplerMipmapMode::LINEAR,
            wrap_u: vk::SamplerAddressMode::REPEAT,
            wrap_v: vk::SamplerAddressMode::REPEAT,
            mipmaps: true,
        }
    }
}

pub struct Sampler {
    device: Arc<Device>,
    pub(crate) raw: vk::Sampler,
    pub desc: SamplerDesc,
}

impl Sampler {
    pub fn new(device: &Arc<Device>, desc: SamplerDesc) -> Result<Sampler> {
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(desc.mag)
            .min_filter(desc.min)
            .mipmap_mode(desc.mipmap)
            .address_mode_u(desc.wrap_u)
            .address_mode_v(desc.wrap_v)
            .address_mode_w(vk::SamplerAddressMode::REPEAT)
            .max_lod(if desc.mipmaps { vk::LOD_CLAMP_NONE } else { 0.0 });
        // SAFETY: the device is alive; no anisotropy or compare is enabled.
        let raw = unsafe { device.raw.create_sampler(&info, None) }.ctx("creating a sampler")?;
        Ok(Sampler { device: device.clone(), raw, desc })
    }

    pub fn raw(&self) -> vk::Sampler {
        self.raw
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        // SAFETY: descriptor sets using the sampler are no longer in use by the GPU.
        unsafe { self.device.raw.destroy_sampler(self.raw, None) };
    }
}
