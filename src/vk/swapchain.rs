//! The window's swapchain: images, their views, one "render done" semaphore per image
//! (a present's wait semaphore is only known to be free again once its image is
//! acquired again, so it cannot belong to a frame slot), and the recording helpers that
//! draw into and copy from a swapchain image.

use super::frame::Semaphore;
use super::sync::Access;
use super::{Buffer, CommandRecorder, Device, Error, Result, Surface, VkContext};
use ash::vk;
use std::sync::Arc;

/// How frames are queued for display (`--present-mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PresentMode {
    /// Wait for vertical blank; always supported.
    Fifo,
    /// Wait for vertical blank, newest frame wins.
    Mailbox,
    /// No waiting; may tear.
    Immediate,
}

impl PresentMode {
    fn vk(self) -> vk::PresentModeKHR {
        match self {
            PresentMode::Fifo => vk::PresentModeKHR::FIFO,
            PresentMode::Mailbox => vk::PresentModeKHR::MAILBOX,
            PresentMode::Immediate => vk::PresentModeKHR::IMMEDIATE,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            PresentMode::Fifo => "fifo",
            PresentMode::Mailbox => "mailbox",
            PresentMode::Immediate => "immediate",
        }
    }
}

impl std::str::FromStr for PresentMode {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        crate::parse::value_enum(s)
    }
}

/// The result of asking for the next image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Acquired {
    Image { index: u32, suboptimal: bool },
    /// The surface changed: recreate the swapchain (nothing was signalled).
    OutOfDate,
}

pub struct Swapchain {
    device: Arc<Device>,
    _surface: Arc<Surface>,
    loader: ash::khr::swapchain::Device,
    raw: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    views: Vec<vk::ImageView>,
    render_done: Vec<Semaphore>,
    pub format: vk::Format,
    pub width: u32,
    pub height: u32,
    /// The mode in use (FIFO when the one asked for is not supported).
    pub present_mode: PresentMode,
    /// Whether images can be copied out (screenshots).
    pub transfer_src: bool,
    /// The access each image was last recorded with (Acquired once acquired).
    state: std::sync::Mutex<Vec<Access>>,
}

fn choose_format(formats: &[vk::SurfaceFormatKHR]) -> Option<vk::SurfaceFormatKHR> {
    // UNORM first: the present pass encodes sRGB itself, exactly as the PNG writer does.
    let preference = [vk::Format::B8G8R8A8_UNORM, vk::Format::R8G8B8A8_UNORM, vk::Format::B8G8R8A8_SRGB, vk::Format::R8G8B8A8_SRGB];
    preference
        .iter()
        .find_map(|&want| formats.iter().find(|f| f.format == want && f.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR).copied())
}

/// Whether `format` encodes sRGB on write (the present pass then must not encode again).
pub fn is_srgb(format: vk::Format) -> bool {
    matches!(format, vk::Format::B8G8R8A8_SRGB | vk::Format::R8G8B8A8_SRGB)
}

impl Swapchain {
    /// A swapchain of `width`×`height` (the surface's own extent wins where it has one),
    /// replacing `old` if given. `Ok(None)` while the surface has a zero extent
    /// (minimized): nothing can be presented then.
    pub fn new(device: &Arc<Device>, surface: &Arc<Surface>, width: u32, height: u32, mode: PresentMode, old: Option<&Swapchain>) -> Result<Option<Swapchain>> {
        let (pd, s) = (device.physical, surface.raw);
        // SAFETY: the physical device and the surface belong to the same live instance.
        let caps = unsafe { surface.loader.get_physical_device_surface_capabilities(pd, s) }.ctx("reading the surface capabilities")?;
        // SAFETY: as above.
        let formats = unsafe { surface.loader.get_physical_device_surface_formats(pd, s) }.ctx("reading the surface formats")?;
        // SAFETY: as above.
        let modes = unsafe { surface.loader.get_physical_device_surface_present_modes(pd, s) }.ctx("reading the present modes")?;
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: width.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: height.clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        if extent.width == 0 || extent.height == 0 {
            return Ok(None);
        }
        let format = choose_format(&formats).ok_or_else(|| Error::Other(format!("the window offers no 8-bit RGBA surface format (it offers {formats:?})")))?;
        let present_mode = if modes.contains(&mode.vk()) { mode } else { PresentMode::Fifo };
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let transfer_src = caps.supported_usage_flags.contains(vk::ImageUsageFlags::TRANSFER_SRC);
        let mut usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
        if transfer_src {
            usage |= vk::ImageUsageFlags::TRANSFER_SRC;
        }
        let alpha = [vk::CompositeAlphaFlagsKHR::OPAQUE, vk::CompositeAlphaFlagsKHR::INHERIT, vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED, vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED]
            .into_iter()
            .find(|&a| caps.supported_composite_alpha.contains(a))
            .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(s)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(alpha)
            .present_mode(present_mode.vk())
            .clipped(true)
            .old_swapchain(old.map(|o| o.raw).unwrap_or_default());
        let loader = ash::khr::swapchain::Device::new(&device.instance.raw, &device.raw);
        // SAFETY: every value was checked against the capabilities just read; the old
        // swapchain (if any) is alive and is retired by this call.
        let raw = unsafe { loader.create_swapchain(&info, None) }.ctx("creating the swapchain")?;
        let mut sc = Swapchain {
            device: device.clone(),
            _surface: surface.clone(),
            loader,
            raw,
            images: Vec::new(),
            views: Vec::new(),
            render_done: Vec::new(),
            format: format.format,
            width: extent.width,
            height: extent.height,
            present_mode,
            transfer_src,
            state: std::sync::Mutex::new(Vec::new()),
        };
        // SAFETY: `raw` is the live swapchain just created.
        sc.images = unsafe { sc.loader.get_swapchain_images(raw) }.ctx("reading the swapchain images")?;
        for &image in &sc.images {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format.format)
                .subresource_range(color_range());
            // SAFETY: the image belongs to the swapchain, which outlives the view (Drop order).
            sc.views.push(unsafe { device.raw.create_image_view(&view_info, None) }.ctx("creating a swapchain image view")?);
            sc.render_done.push(Semaphore::new(device)?);
        }
        Ok(Some(sc))
    }

    pub fn image_count(&self) -> usize {
        self.images.len()
    }

    /// Asks for the next image; `signal` is signalled when it may be written.
    pub fn acquire(&self, signal: &Semaphore) -> Result<Acquired> {
        // SAFETY: the swapchain is alive; `signal` is unsignalled with no pending wait (its
        // slot's previous submission, which waited on it, has completed).
        match unsafe { self.loader.acquire_next_image(self.raw, u64::MAX, signal.raw, vk::Fence::null()) } {
            Ok((index, suboptimal)) => {
                let mut state = self.state.lock().unwrap_or_else(|p| p.into_inner());
                if state.len() < self.images.len() {
                    state.resize(self.images.len(), Access::Acquired);
                }
                state[index as usize] = Access::Acquired;
                Ok(Acquired::Image { index, suboptimal })
            }
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Acquired::OutOfDate),
            Err(result) => Err(Error::Vk { what: "acquiring a swapchain image", result }),
        }
    }

    /// The semaphore the frame drawing into image `index` signals and present waits on.
    pub fn render_done(&self, index: u32) -> &Semaphore {
        &self.render_done[index as usize]
    }

    /// Queues image `index` for display. Returns true when the swapchain should be
    /// recreated (out of date or suboptimal).
    pub fn present(&self, index: u32) -> Result<bool> {
        let waits = [self.render_done[index as usize].raw];
        let swapchains = [self.raw];
        let indices = [index];
        let info = vk::PresentInfoKHR::default().wait_semaphores(&waits).swapchains(&swapchains).image_indices(&indices);
        // SAFETY: `index` was acquired and a submission that signals `waits` was made.
        match unsafe { self.loader.queue_present(self.device.queue, &info) } {
            Ok(suboptimal) => Ok(suboptimal),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(true),
            Err(result) => Err(Error::Vk { what: "presenting a frame", result }),
        }
    }

    /// Declares the next use of image `index` and records the barrier from its last one
    /// (`Access::Acquired` after acquisition; an acquired image's contents are discarded).
    pub fn access(&self, rec: &mut CommandRecorder, index: u32, next: Access) {
        let mut state = self.state.lock().unwrap_or_else(|p| p.into_inner());
        let prev = state[index as usize];
        rec.access_raw(self.images[index as usize], color_range(), prev, next, prev == Access::Acquired);
        state[index as usize] = next;
    }

    /// Begins dynamic rendering into image `index` (in COLOR_ATTACHMENT_OPTIMAL; its
    /// previous contents are not kept), with viewport and scissor over the whole image.
    pub fn begin_rendering(&self, rec: &mut CommandRecorder, index: u32) {
        let color_att = [vk::RenderingAttachmentInfo::default()
            .image_view(self.views[index as usize])
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::DONT_CARE)
            .store_op(vk::AttachmentStoreOp::STORE)];
        let extent = vk::Extent2D { width: self.width, height: self.height };
        let area = vk::Rect2D { offset: vk::Offset2D::default(), extent };
        let info = vk::RenderingInfo::default().render_area(area).layer_count(1).color_attachments(&color_att);
        let viewport = [vk::Viewport { x: 0.0, y: 0.0, width: extent.width as f32, height: extent.height as f32, min_depth: 0.0, max_depth: 1.0 }];
        // SAFETY: recording; the view is alive and the caller transitioned the image.
        unsafe {
            self.device.raw.cmd_begin_rendering(rec.raw(), &info);
            self.device.raw.cmd_set_viewport(rec.raw(), 0, &viewport);
            self.device.raw.cmd_set_scissor(rec.raw(), 0, &[area]);
        }
    }

    /// Copies image `index` (in TRANSFER_SRC_OPTIMAL) into `dst`, tightly packed (the pass
    /// that calls this declares `dst`, for the host).
    pub fn copy_to_buffer(&self, rec: &mut CommandRecorder, index: u32, dst: &Buffer) -> Result<()> {
        if !self.transfer_src {
            return Err(Error::Other("this window's swapchain images cannot be copied (no TRANSFER_SRC usage): screenshots are unavailable".into()));
        }
        if dst.size < self.width as u64 * self.height as u64 * 4 {
            return Err(Error::Other("screenshot buffer is smaller than the swapchain image".into()));
        }
        let region = [vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::COLOR).layer_count(1))
            .image_extent(vk::Extent3D { width: self.width, height: self.height, depth: 1 })];
        // SAFETY: recording; the buffer holds the whole image (checked above).
        unsafe { self.device.raw.cmd_copy_image_to_buffer(rec.raw(), self.images[index as usize], vk::ImageLayout::TRANSFER_SRC_OPTIMAL, dst.raw, &region) };
        Ok(())
    }
}

fn color_range() -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default().aspect_mask(vk::ImageAspectFlags::COLOR).level_count(1).layer_count(1)
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        // SAFETY: owners wait for the device to go idle before dropping a swapchain, so no
        // frame still renders into its images; views go before the swapchain that owns
        // the images; the surface outlives it through `_surface`.
        unsafe {
            for &v in &self.views {
                self.device.raw.destroy_image_view(v, None);
            }
            self.loader.destroy_swapchain(self.raw, None);
        }
    }
}
