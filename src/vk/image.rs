//! 2D images (and cube maps, layered) with a view of the whole image and, for storage
//! images with several mips, one view per mip; samplers. Each image remembers the
//! access it was last used with, per mip (vk/sync.rs), so that barriers are derived.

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
    /// Array layers: 1, or 6 for a cube map.
    pub layers: u32,
    /// A cube map (6 layers, viewed as a cube for sampling).
    pub cube: bool,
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
            layers: 1,
            cube: false,
        }
    }
    /// A cube map of `size`² faces that compute shaders write (storage, one view per
    /// mip) and shaders sample; also a copy source and destination (the cache).
    pub fn storage_cube(size: u32, format: vk::Format, mip_levels: u32) -> ImageDesc {
        ImageDesc {
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::TRANSFER_DST,
            layers: 6,
            cube: true,
            ..ImageDesc::texture(size, size, format, mip_levels)
        }
    }
    /// A 2D image that compute shaders write and shaders sample (a lookup table).
    pub fn storage_texture(width: u32, height: u32, format: vk::Format) -> ImageDesc {
        ImageDesc {
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::TRANSFER_DST,
            ..ImageDesc::texture(width, height, format, 1)
        }
    }
    /// A colour target: rendered into (or its MSAA resolve), read and written by the
    /// background pass (storage), copied out.
    pub fn color_target(width: u32, height: u32, format: vk::Format) -> ImageDesc {
        ImageDesc {
            width,
            height,
            format,
            mip_levels: 1,
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::STORAGE,
            aspect: vk::ImageAspectFlags::COLOR,
            samples: 1,
            layers: 1,
            cube: false,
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
            layers: 1,
            cube: false,
        }
    }
    /// A depth buffer that compute shaders then read (sampled).
    pub fn sampled_depth_target(width: u32, height: u32, format: vk::Format) -> ImageDesc {
        ImageDesc { usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED, ..ImageDesc::depth_target(width, height, format) }
    }
    /// A shadow map array: `layers` square depth layers of `size`² in `format`, each drawn
    /// as a depth attachment through a view of its own, sampled all together as a 2D
    /// array with depth comparison (sampler2DArrayShadow, even with one layer).
    pub fn shadow_array(size: u32, layers: u32, format: vk::Format) -> ImageDesc {
        ImageDesc {
            // TRANSFER_DST: the compute rasterizer's depths are copied in (render/shadow/raster.rs).
            usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            layers: layers.max(1),
            ..ImageDesc::depth_target(size, size, format)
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
        self.mip_range(0, self.mip_levels)
    }
    /// `count` mips from `first`, every layer.
    pub fn mip_range(&self, first: u32, count: u32) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange::default().aspect_mask(self.aspect).base_mip_level(first).level_count(count).layer_count(self.layers)
    }
    /// Width and height of mip `level`.
    pub fn mip_size(&self, level: u32) -> (u32, u32) {
        ((self.width >> level).max(1), (self.height >> level).max(1))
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
    /// Per mip, a view of that mip alone (every layer, as a 2D array for a cube): what a
    /// compute shader writes one level of a storage image through. Empty for images with
    /// one mip and one layer, or without STORAGE usage.
    pub(crate) mip_views: Vec<vk::ImageView>,
    /// Per layer, a 2D view of that layer alone: what a layered depth attachment (a
    /// shadow map array) is drawn into. Empty otherwise.
    pub(crate) layer_views: Vec<vk::ImageView>,
    allocation: Option<Allocation>,
    pub desc: ImageDesc,
    /// Bytes of device memory the image occupies.
    pub bytes: u64,
    /// The access each mip was last recorded with (vk/sync.rs).
    pub(crate) state: std::sync::Mutex<Vec<super::sync::Access>>,
}

/// Images of at least this many bytes get memory of their own (a dedicated allocation)
/// instead of a place in the allocator's shared blocks: the shadow maps (32 MiB for the
/// default scene on lavapipe), large render targets and textures. Their memory is
/// returned when they are dropped, and re-creating one (a new scene's maps) never has to
/// find 32 MiB free in a block the small images fragment: a second 256 MiB block that
/// held such an image for a while made the window's resident memory swing by the image's
/// size between frames (tests/window.rs, the scripted session), on the old code as well.
const DEDICATED_IMAGE_BYTES: u64 = 16 << 20;

impl Image {
    pub fn new(device: &Arc<Device>, name: &str, desc: ImageDesc) -> Result<Image> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D { width: desc.width, height: desc.height, depth: 1 })
            .mip_levels(desc.mip_levels)
            .array_layers(desc.layers)
            .flags(if desc.cube { vk::ImageCreateFlags::CUBE_COMPATIBLE } else { vk::ImageCreateFlags::empty() })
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
            allocation_scheme: if requirements.size >= DEDICATED_IMAGE_BYTES { AllocationScheme::DedicatedImage(raw) } else { AllocationScheme::GpuAllocatorManaged },
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: the image is unused and unbound.
                unsafe { device.raw.destroy_image(raw, None) };
                return Err(Error::Alloc { what: format!("image '{name}' ({}x{})", desc.width, desc.height), source });
            }
        };
        let mut image = Image {
            device: device.clone(),
            raw,
            view: vk::ImageView::null(),
            mip_views: Vec::new(),
            layer_views: Vec::new(),
            allocation: None,
            desc,
            bytes: requirements.size,
            state: std::sync::Mutex::new(vec![super::sync::Access::Nothing; desc.mip_levels as usize]),
        };
        // SAFETY: the allocation satisfies this image's requirements and is bound once.
        let bound = unsafe { device.raw.bind_image_memory(raw, allocation.memory(), allocation.offset()) };
        image.allocation = Some(allocation);
        bound.ctx("binding image memory")?;
        // A sampled depth image is a shadow map array: a 2D array view even of one layer.
        let shadow_array = desc.aspect == vk::ImageAspectFlags::DEPTH && desc.usage.contains(vk::ImageUsageFlags::SAMPLED);
        let whole = match (desc.cube, desc.layers) {
            (true, _) => vk::ImageViewType::CUBE,
            (false, 1) if !shadow_array => vk::ImageViewType::TYPE_2D,
            (false, _) => vk::ImageViewType::TYPE_2D_ARRAY,
        };
        image.view = image.make_view(whole, desc.full_range())?;
        if desc.usage.contains(vk::ImageUsageFlags::STORAGE) && (desc.mip_levels > 1 || desc.layers > 1) {
            let per_mip = if desc.layers > 1 { vk::ImageViewType::TYPE_2D_ARRAY } else { vk::ImageViewType::TYPE_2D };
            for level in 0..desc.mip_levels {
                let v = image.make_view(per_mip, desc.mip_range(level, 1))?;
                image.mip_views.push(v);
            }
        }
        if shadow_array {
            for layer in 0..desc.layers {
                let range = vk::ImageSubresourceRange { base_array_layer: layer, layer_count: 1, ..desc.full_range() };
                let v = image.make_view(vk::ImageViewType::TYPE_2D, range)?;
                image.layer_views.push(v);
            }
        }
        Ok(image)
    }

    fn make_view(&self, ty: vk::ImageViewType, range: vk::ImageSubresourceRange) -> Result<vk::ImageView> {
        let info = vk::ImageViewCreateInfo::default().image(self.raw).view_type(ty).format(self.desc.format).subresource_range(range);
        // SAFETY: the image is bound to memory and the range lies within it.
        unsafe { self.device.raw.create_image_view(&info, None) }.ctx("creating an image view")
    }

    /// The view of mip `level` alone (every layer): the whole view for an image of one
    /// mip and one layer.
    pub fn mip_view(&self, level: u32) -> vk::ImageView {
        self.mip_views.get(level as usize).copied().unwrap_or(self.view)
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
            for &v in self.mip_views.iter().chain(&self.layer_views) {
                self.device.raw.destroy_image_view(v, None);
            }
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
    /// The finest level sampled (minLod): the levels above it are not needed by the
    /// view (render/texture_levels.rs) and not uploaded.
    pub min_level: u32,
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
            min_level: 0,
        }
    }
}

impl SamplerDesc {
    /// Linear filtering and mips, clamped: lookup tables and cube maps.
    pub fn linear_clamp() -> SamplerDesc {
        SamplerDesc { wrap_u: vk::SamplerAddressMode::CLAMP_TO_EDGE, wrap_v: vk::SamplerAddressMode::CLAMP_TO_EDGE, ..SamplerDesc::linear_wrap() }
    }
    /// No filtering, level 0, clamped: images read texel by texel (a depth buffer).
    pub fn nearest_clamp() -> SamplerDesc {
        SamplerDesc { mag: vk::Filter::NEAREST, min: vk::Filter::NEAREST, mipmap: vk::SamplerMipmapMode::NEAREST, mipmaps: false, ..SamplerDesc::linear_clamp() }
    }
    /// An equirectangular image: longitude wraps, the poles clamp.
    pub fn equirect() -> SamplerDesc {
        SamplerDesc { wrap_v: vk::SamplerAddressMode::CLAMP_TO_EDGE, ..SamplerDesc::linear_wrap() }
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
            .min_lod(desc.min_level as f32)
            .max_lod(if desc.mipmaps { vk::LOD_CLAMP_NONE } else { 0.0 });
        // SAFETY: the device is alive; no anisotropy or compare is enabled.
        let raw = unsafe { device.raw.create_sampler(&info, None) }.ctx("creating a sampler")?;
        Ok(Sampler { device: device.clone(), raw, desc })
    }

    /// The shadow maps' sampler: bilinear depth comparison (a texel passes where the
    /// reference depth is at most its stored depth; the four nearest are weighted, the
    /// hardware's 2x2 PCF), clamped to an opaque white border, so that a point outside a
    /// map is lit.
    pub fn shadow_compare(device: &Arc<Device>) -> Result<Sampler> {
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .border_color(vk::BorderColor::FLOAT_OPAQUE_WHITE)
            .compare_enable(true)
            .compare_op(vk::CompareOp::LESS_OR_EQUAL)
            .max_lod(0.0);
        // SAFETY: the device is alive; the compare state is core Vulkan 1.0.
        let raw = unsafe { device.raw.create_sampler(&info, None) }.ctx("creating the shadow sampler")?;
        let desc = SamplerDesc { mipmaps: false, ..SamplerDesc::linear_clamp() };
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
