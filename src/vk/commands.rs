//! Command recording and submission. `CommandRecorder` is the only way code above
//! `vk/` records GPU work; its methods are thin, checked wrappers.

use super::sync::{buffer_barrier, image_barrier, Access};
use super::{Buffer, Device, GraphicsPipeline, Image, PipelineLayout, Result, TimestampPool, VkContext, ComputePipeline};
use ash::vk;
use std::sync::Arc;

/// A command pool with one primary command buffer and a fence, reused submit after submit.
/// `run` submits and waits; `submit` and `wait` split the two, so that several submitters
/// (a ring) keep frames in flight while the host reads earlier ones.
pub struct Submitter {
    device: Arc<Device>,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    /// A submission whose fence was not waited for yet.
    pending: bool,
}

impl Submitter {
    pub fn new(device: &Arc<Device>) -> Result<Submitter> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: the device is alive.
        let pool = unsafe { device.raw.create_command_pool(&info, None) }.ctx("creating a command pool")?;
        let mut s = Submitter { device: device.clone(), pool, cmd: vk::CommandBuffer::null(), fence: vk::Fence::null(), pending: false };
        let alloc = vk::CommandBufferAllocateInfo::default().command_pool(pool).level(vk::CommandBufferLevel::PRIMARY).command_buffer_count(1);
        // SAFETY: `pool` is a live pool of this device.
        s.cmd = unsafe { device.raw.allocate_command_buffers(&alloc) }.ctx("allocating a command buffer")?[0];
        // SAFETY: the device is alive.
        s.fence = unsafe { device.raw.create_fence(&vk::FenceCreateInfo::default(), None) }.ctx("creating a fence")?;
        Ok(s)
    }

    /// Records with `record`, submits, and waits for the GPU to finish.
    pub fn run<T>(&mut self, record: impl FnOnce(&mut CommandRecorder) -> Result<T>) -> Result<T> {
        let value = self.submit(record)?;
        self.wait()?;
        Ok(value)
    }

    /// Waits for the last submission, if one is pending.
    pub fn wait(&mut self) -> Result<()> {
        if !self.pending {
            return Ok(());
        }
        let d = &self.device.raw;
        // SAFETY: the fence was submitted with the pending submission; it is reset only after
        // it signalled.
        unsafe {
            d.wait_for_fences(&[self.fence], true, u64::MAX).ctx("waiting for the GPU")?;
            d.reset_fences(&[self.fence]).ctx("resetting a fence")?;
        }
        self.pending = false;
        Ok(())
    }

    /// Waits for the previous submission (the command buffer is reused), then records with
    /// `record` and submits without waiting: `wait` (or the next `submit`/`run`) waits.
    pub fn submit<T>(&mut self, record: impl FnOnce(&mut CommandRecorder) -> Result<T>) -> Result<T> {
        self.wait()?;
        let d = &self.device.raw;
        // SAFETY: the previous submission (if any) was waited for, so the buffer is not pending.
        unsafe {
            d.reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty()).ctx("resetting a command buffer")?;
            d.begin_command_buffer(self.cmd, &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT))
                .ctx("beginning a command buffer")?;
        }
        let mut rec = CommandRecorder { device: &self.device, cmd: self.cmd };
        let value = record(&mut rec);
        // SAFETY: recording started above; ending is valid even if `record` failed midway.
        let ended = unsafe { d.end_command_buffer(self.cmd) }.ctx("ending a command buffer");
        let value = value?;
        ended?;
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(self.cmd)];
        let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmds)];
        // SAFETY: the command buffer is fully recorded; the fence is unsignalled (reset after each wait).
        unsafe { d.queue_submit2(self.device.queue, &submit, self.fence) }.ctx("submitting commands")?;
        self.pending = true;
        Ok(value)
    }
}

impl Drop for Submitter {
    fn drop(&mut self) {
        if self.pending {
            // SAFETY: the fence belongs to the pending submission; a failed wait (device
            // lost) leaves nothing better to do than to wait for the whole device.
            unsafe {
                if self.device.raw.wait_for_fences(&[self.fence], true, u64::MAX).is_err() {
                    let _ = self.device.raw.device_wait_idle();
                }
            }
        }
        // SAFETY: nothing submitted from this pool is pending (waited for above).
        unsafe {
            self.device.raw.destroy_fence(self.fence, None);
            self.device.raw.destroy_command_pool(self.pool, None);
        }
    }
}

/// A colour attachment in COLOR_ATTACHMENT_OPTIMAL, cleared to `clear` and stored.
fn color_attachment(image: &Image, clear: [f32; 4]) -> vk::RenderingAttachmentInfo<'static> {
    vk::RenderingAttachmentInfo::default()
        .image_view(image.view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: clear } })
}

/// The image barrier from `prev` to `next` on `range`, if one is needed.
fn barrier_of(image: vk::Image, range: vk::ImageSubresourceRange, prev: Access, next: Access, discard: bool) -> Option<vk::ImageMemoryBarrier2<'static>> {
    let (src, dst, old) = image_barrier(prev, next, discard)?;
    Some(
        vk::ImageMemoryBarrier2::default()
            .src_stage_mask(src.stages)
            .src_access_mask(src.access)
            .dst_stage_mask(dst.stages)
            .dst_access_mask(dst.access)
            .old_layout(old)
            .new_layout(dst.layout)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(image)
            .subresource_range(range),
    )
}

/// Records into a command buffer that is in the recording state.
pub struct CommandRecorder<'a> {
    device: &'a Arc<Device>,
    cmd: vk::CommandBuffer,
}

impl<'a> CommandRecorder<'a> {
    /// A recorder for `cmd`, which must be in the recording state (for other vk/ types
    /// that own command buffers, such as the window's per-frame commands).
    pub(crate) fn from_raw(device: &'a Arc<Device>, cmd: vk::CommandBuffer) -> CommandRecorder<'a> {
        CommandRecorder { device, cmd }
    }
}

impl CommandRecorder<'_> {
    pub fn raw(&self) -> vk::CommandBuffer {
        self.cmd
    }

    /// Declares that the commands recorded next use every mip of `image` with `next`:
    /// records the barrier from the image's last recorded access, if one is needed.
    pub fn access(&mut self, image: &Image, next: Access) {
        self.access_mips(image, 0, image.desc.mip_levels, next, false);
    }

    /// As `access`, for a use that overwrites the whole image (old contents discarded).
    pub fn access_discard(&mut self, image: &Image, next: Access) {
        self.access_mips(image, 0, image.desc.mip_levels, next, true);
    }

    /// As `access`, for mips `first..first + count` (every layer).
    pub fn access_mips(&mut self, image: &Image, first: u32, count: u32, next: Access, discard: bool) {
        let mut state = image.state.lock().unwrap_or_else(|p| p.into_inner());
        let end = (first + count).min(image.desc.mip_levels);
        let mut barriers = Vec::new();
        let mut level = first;
        while level < end {
            let prev = state[level as usize];
            let mut run = level + 1;
            while run < end && state[run as usize] == prev {
                run += 1;
            }
            if let Some(b) = barrier_of(image.raw, image.desc.mip_range(level, run - level), prev, next, discard) {
                barriers.push(b);
            }
            for l in level..run {
                state[l as usize] = next;
            }
            level = run;
        }
        drop(state);
        self.image_barriers(&barriers);
    }

    /// The barrier from `prev` to `next` on `range` of an image this module does not own
    /// (a swapchain image, whose owner keeps its state); the caller keeps the image alive
    /// until the submission completes.
    pub(crate) fn access_raw(&mut self, image: vk::Image, range: vk::ImageSubresourceRange, prev: Access, next: Access, discard: bool) {
        if let Some(b) = barrier_of(image, range, prev, next, discard) {
            self.image_barriers(&[b]);
        }
    }

    fn image_barriers(&mut self, barriers: &[vk::ImageMemoryBarrier2]) {
        if barriers.is_empty() {
            return;
        }
        let dep = vk::DependencyInfo::default().image_memory_barriers(barriers);
        // SAFETY: the command buffer is recording; callers keep the images alive until the
        // submission completes.
        unsafe { self.device.raw.cmd_pipeline_barrier2(self.cmd, &dep) };
    }

    /// Declares that the commands recorded next use `buffer` with `next`: records the
    /// barrier from the buffer's recorded uses, if one is needed (vk/sync.rs).
    pub fn access_buffer(&mut self, buffer: &Buffer, next: Access) {
        self.access_buffers(&[(buffer, next)]);
    }

    /// As `access_buffer` for several buffers (or several accesses of one), in one
    /// barrier command.
    pub fn access_buffers(&mut self, uses: &[(&Buffer, Access)]) {
        let mut barriers = Vec::new();
        for &(buffer, next) in uses {
            let mut state = buffer.state.lock().unwrap_or_else(|p| p.into_inner());
            if let Some((src, dst)) = buffer_barrier(&mut state, next) {
                barriers.push(
                    vk::BufferMemoryBarrier2::default()
                        .src_stage_mask(src.stages)
                        .src_access_mask(src.access)
                        .dst_stage_mask(dst.stages)
                        .dst_access_mask(dst.access)
                        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .buffer(buffer.raw)
                        .offset(0)
                        .size(vk::WHOLE_SIZE),
                );
            }
        }
        if barriers.is_empty() {
            return;
        }
        let dep = vk::DependencyInfo::default().buffer_memory_barriers(&barriers);
        // SAFETY: the command buffer is recording; callers keep the buffers alive until the
        // submission completes.
        unsafe { self.device.raw.cmd_pipeline_barrier2(self.cmd, &dep) };
    }

    /// Copies `size` bytes from `src` at `src_offset` to the start of `dst`.
    pub fn copy_buffer(&mut self, src: &Buffer, src_offset: u64, dst: &Buffer, size: u64) {
        if size == 0 {
            return;
        }
        let region = [vk::BufferCopy { src_offset, dst_offset: 0, size }];
        // SAFETY: recording; both ranges lie within the buffers (sized by the caller).
        unsafe { self.device.raw.cmd_copy_buffer(self.cmd, src.raw, dst.raw, &region) };
    }

    /// Copies tightly packed mip levels from `src` (at the given byte offsets) into `dst`,
    /// which must be in TRANSFER_DST_OPTIMAL.
    pub fn copy_buffer_to_image_levels(&mut self, src: &Buffer, dst: &Image, offsets: &[u64]) {
        self.copy_buffer_to_image_levels_from(src, dst, 0, offsets);
    }

    /// `copy_buffer_to_image_levels` of levels `first`.. (offsets[0] is level `first`'s).
    pub fn copy_buffer_to_image_levels_from(&mut self, src: &Buffer, dst: &Image, first: u32, offsets: &[u64]) {
        let regions: Vec<vk::BufferImageCopy> = offsets
            .iter()
            .enumerate()
            .map(|(k, &offset)| (k + first as usize, offset))
            .map(|(level, offset)| {
                vk::BufferImageCopy::default()
                    .buffer_offset(offset)
                    .image_subresource(vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::COLOR).mip_level(level as u32).layer_count(dst.desc.layers))
                    .image_extent(vk::Extent3D {
                        width: (dst.desc.width >> level).max(1),
                        height: (dst.desc.height >> level).max(1),
                        depth: 1,
                    })
            })
            .collect();
        // SAFETY: recording; the regions lie within both resources (sizes computed from the same desc).
        unsafe { self.device.raw.cmd_copy_buffer_to_image(self.cmd, src.raw, dst.raw, vk::ImageLayout::TRANSFER_DST_OPTIMAL, &regions) };
    }

    /// Copies the given mips of `src` (in TRANSFER_SRC_OPTIMAL), every layer, into `dst`
    /// at the given byte offsets, tightly packed (the inverse of
    /// `copy_buffer_to_image_levels`).
    pub fn copy_image_levels_to_buffer(&mut self, src: &Image, dst: &Buffer, offsets: &[u64]) {
        let regions: Vec<vk::BufferImageCopy> = offsets
            .iter()
            .enumerate()
            .map(|(level, &offset)| {
                let (w, h) = src.desc.mip_size(level as u32);
                vk::BufferImageCopy::default()
                    .buffer_offset(offset)
                    .image_subresource(vk::ImageSubresourceLayers::default().aspect_mask(src.desc.aspect).mip_level(level as u32).layer_count(src.desc.layers))
                    .image_extent(vk::Extent3D { width: w, height: h, depth: 1 })
            })
            .collect();
        // SAFETY: recording; the regions lie within both resources (sizes from the same desc).
        unsafe { self.device.raw.cmd_copy_image_to_buffer(self.cmd, src.raw, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, dst.raw, &regions) };
    }

    /// Averages mip `level - 1` of `image` (in TRANSFER_SRC_OPTIMAL) into mip `level` (in
    /// TRANSFER_DST_OPTIMAL), every layer, with a linear blit: a 2x2 box filter for
    /// power-of-two sizes.
    pub fn blit_down(&mut self, image: &Image, level: u32) {
        let (sw, sh) = image.desc.mip_size(level - 1);
        let (dw, dh) = image.desc.mip_size(level);
        let layers = |mip| vk::ImageSubresourceLayers::default().aspect_mask(image.desc.aspect).mip_level(mip).layer_count(image.desc.layers);
        let region = [vk::ImageBlit2::default()
            .src_subresource(layers(level - 1))
            .src_offsets([vk::Offset3D::default(), vk::Offset3D { x: sw as i32, y: sh as i32, z: 1 }])
            .dst_subresource(layers(level))
            .dst_offsets([vk::Offset3D::default(), vk::Offset3D { x: dw as i32, y: dh as i32, z: 1 }])];
        let info = vk::BlitImageInfo2::default()
            .src_image(image.raw)
            .src_image_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            .dst_image(image.raw)
            .dst_image_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
            .regions(&region)
            .filter(vk::Filter::LINEAR);
        // SAFETY: recording; the two mips are distinct subresources in the layouts named
        // (callers declare the accesses first), and the format supports linear blits
        // (checked by the caller).
        unsafe { self.device.raw.cmd_blit_image2(self.cmd, &info) };
    }

    /// Copies mip 0 of `src` (in TRANSFER_SRC_OPTIMAL) into mip 0 of `dst` (in
    /// TRANSFER_DST_OPTIMAL), of the same size, converting the format (a blit: both
    /// formats must support blits; a nearest one, texel for texel).
    pub fn blit_image(&mut self, src: &Image, dst: &Image) {
        let layers = |image: &Image| vk::ImageSubresourceLayers::default().aspect_mask(image.desc.aspect).layer_count(1);
        let size = vk::Offset3D { x: src.desc.width.min(dst.desc.width) as i32, y: src.desc.height.min(dst.desc.height) as i32, z: 1 };
        let region = [vk::ImageBlit2::default().src_subresource(layers(src)).src_offsets([vk::Offset3D::default(), size]).dst_subresource(layers(dst)).dst_offsets([vk::Offset3D::default(), size])];
        let info = vk::BlitImageInfo2::default()
            .src_image(src.raw)
            .src_image_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            .dst_image(dst.raw)
            .dst_image_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
            .regions(&region)
            .filter(vk::Filter::NEAREST);
        // SAFETY: recording; both images are in the layouts named (callers declare the
        // accesses first) and single-sample colour images.
        unsafe { self.device.raw.cmd_blit_image2(self.cmd, &info) };
    }

    /// Copies mip 0 of `src` (in TRANSFER_SRC_OPTIMAL) into `dst`, tightly packed.
    pub fn copy_image_to_buffer(&mut self, src: &Image, dst: &Buffer) {
        let region = [vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers::default().aspect_mask(src.desc.aspect).layer_count(1))
            .image_extent(vk::Extent3D { width: src.desc.width, height: src.desc.height, depth: 1 })];
        // SAFETY: recording; the buffer was sized for the full level by the caller.
        unsafe { self.device.raw.cmd_copy_image_to_buffer(self.cmd, src.raw, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, dst.raw, &region) };
    }

    /// Begins dynamic rendering into `color` (cleared to `clear`) and optionally `depth` (cleared to 1).
    pub fn begin_rendering(&mut self, color: &Image, clear: [f32; 4], depth: Option<&Image>) {
        self.begin_rendering_resolved(color, None, clear, depth);
    }

    /// As `begin_rendering`; with `resolve`, `color` is multisampled and is averaged into
    /// the single-sample `resolve` (in COLOR_ATTACHMENT_OPTIMAL) when rendering ends: the
    /// samples themselves are not stored.
    pub fn begin_rendering_resolved(&mut self, color: &Image, resolve: Option<&Image>, clear: [f32; 4], depth: Option<&Image>) {
        let mut att = color_attachment(color, clear);
        if let Some(r) = resolve {
            att = att
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                .resolve_image_view(r.view)
                .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        }
        self.begin_rendering_attachments(&[att], color, depth);
    }

    /// One half of a forward pass cut in two (KHR_materials_transmission draws after a
    /// copy of the opaque half): as `begin_rendering_resolved`, but the first half
    /// (`first`) clears colour and depth and stores both (the multisampled colour too),
    /// and the second loads them; only the second lets depth (and the samples) go. Under
    /// MSAA both halves resolve into `resolve`: the copy reads the first's.
    pub fn begin_rendering_part(&mut self, color: &Image, resolve: Option<&Image>, clear: [f32; 4], depth: &Image, first: bool) {
        let load = if first { vk::AttachmentLoadOp::CLEAR } else { vk::AttachmentLoadOp::LOAD };
        let keep = if first { vk::AttachmentStoreOp::STORE } else { vk::AttachmentStoreOp::DONT_CARE };
        let mut att = color_attachment(color, clear).load_op(load);
        if let Some(r) = resolve {
            att = att.store_op(keep).resolve_mode(vk::ResolveModeFlags::AVERAGE).resolve_image_view(r.view).resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        }
        let depth_att = vk::RenderingAttachmentInfo::default()
            .image_view(depth.view)
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .load_op(load)
            .store_op(keep)
            .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 1.0, stencil: 0 } });
        let extent = vk::Extent2D { width: color.desc.width, height: color.desc.height };
        let atts = [att];
        let info = vk::RenderingInfo::default().render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent }).layer_count(1).color_attachments(&atts).depth_attachment(&depth_att);
        self.begin_rendering_info(&info, extent);
    }

    /// Begins dynamic rendering into several single-sample colour images of one size (a
    /// G-buffer), each cleared to `clear` and stored, and optionally `depth`.
    pub fn begin_rendering_targets(&mut self, colors: &[&Image], clear: [f32; 4], depth: Option<&Image>) {
        let atts: Vec<_> = colors.iter().map(|c| color_attachment(c, clear)).collect();
        if let Some(first) = colors.first() {
            self.begin_rendering_attachments(&atts, first, depth);
        }
    }

    /// Begins depth-only rendering into layer `layer` of a shadow map array (cleared to 1,
    /// or with `load` kept, and stored), with viewport and scissor over the layer.
    pub fn begin_rendering_depth_layer(&mut self, image: &Image, layer: u32, load: bool) {
        let view = image.layer_views.get(layer as usize).copied().unwrap_or(image.view);
        let depth_att = vk::RenderingAttachmentInfo::default()
            .image_view(view)
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .load_op(if load { vk::AttachmentLoadOp::LOAD } else { vk::AttachmentLoadOp::CLEAR })
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 1.0, stencil: 0 } });
        let extent = vk::Extent2D { width: image.desc.width, height: image.desc.height };
        let info = vk::RenderingInfo::default().render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent }).layer_count(1).depth_attachment(&depth_att);
        // The image is in DEPTH_ATTACHMENT_OPTIMAL: the pass declared it.
        self.begin_rendering_info(&info, extent);
    }

    /// Begins dynamic rendering with `info`, viewport and scissor over `extent`.
    fn begin_rendering_info(&mut self, info: &vk::RenderingInfo, extent: vk::Extent2D) {
        let viewport = [vk::Viewport { x: 0.0, y: 0.0, width: extent.width as f32, height: extent.height as f32, min_depth: 0.0, max_depth: 1.0 }];
        let scissor = [vk::Rect2D { offset: vk::Offset2D::default(), extent }];
        // SAFETY: recording; the attachments are in the layouts `info` names (callers declare them first).
        unsafe {
            self.device.raw.cmd_begin_rendering(self.cmd, info);
            self.device.raw.cmd_set_viewport(self.cmd, 0, &viewport);
            self.device.raw.cmd_set_scissor(self.cmd, 0, &scissor);
        }
    }

    /// Begins rendering over the whole of `sized` (whose size every attachment shares),
    /// with viewport and scissor set to it.
    fn begin_rendering_attachments(&mut self, color_att: &[vk::RenderingAttachmentInfo], sized: &Image, depth: Option<&Image>) {
        let depth_att = depth.map(|d| {
            vk::RenderingAttachmentInfo::default()
                .image_view(d.view)
                .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                // Kept: on the compute paths the occlusion (render/ao.rs) reads it.
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 1.0, stencil: 0 } })
        });
        let extent = vk::Extent2D { width: sized.desc.width, height: sized.desc.height };
        let mut info = vk::RenderingInfo::default()
            .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent })
            .layer_count(1)
            .color_attachments(color_att);
        if let Some(d) = depth_att.as_ref() {
            info = info.depth_attachment(d);
        }
        self.begin_rendering_info(&info, extent);
    }

    pub fn end_rendering(&mut self) {
        // SAFETY: paired with begin_rendering by the caller.
        unsafe { self.device.raw.cmd_end_rendering(self.cmd) };
    }

    pub fn bind_graphics_pipeline(&mut self, p: &GraphicsPipeline) {
        // SAFETY: recording; the pipeline outlives the submission.
        unsafe { self.device.raw.cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::GRAPHICS, p.raw) };
    }

    pub fn bind_compute_pipeline(&mut self, p: &ComputePipeline) {
        // SAFETY: recording; the pipeline outlives the submission.
        unsafe { self.device.raw.cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::COMPUTE, p.raw) };
    }

    pub fn bind_descriptor_set(&mut self, bind_point: vk::PipelineBindPoint, layout: &PipelineLayout, set: u32, descriptor: vk::DescriptorSet, dynamic_offsets: &[u32]) {
        // SAFETY: recording; the set was allocated from a layout compatible with `layout` at `set`.
        unsafe { self.device.raw.cmd_bind_descriptor_sets(self.cmd, bind_point, layout.raw, set, &[descriptor], dynamic_offsets) };
    }

    pub fn push_constants(&mut self, layout: &PipelineLayout, stages: vk::ShaderStageFlags, bytes: &[u8]) {
        // SAFETY: recording; the layout declares a push-constant range covering these bytes.
        unsafe { self.device.raw.cmd_push_constants(self.cmd, layout.raw, stages, 0, bytes) };
    }

    pub fn bind_vertex_buffer(&mut self, buffer: &Buffer) {
        self.bind_vertex_buffer_at(0, buffer);
    }

    /// Binds `buffer` as vertex binding `binding`, offset 0.
    pub fn bind_vertex_buffer_at(&mut self, binding: u32, buffer: &Buffer) {
        // SAFETY: recording; the buffer outlives the submission.
        unsafe { self.device.raw.cmd_bind_vertex_buffers(self.cmd, binding, &[buffer.raw], &[0]) };
    }

    pub fn bind_index_buffer(&mut self, buffer: &Buffer) {
        // SAFETY: recording; the buffer holds u32 indices.
        unsafe { self.device.raw.cmd_bind_index_buffer(self.cmd, buffer.raw, 0, vk::IndexType::UINT32) };
    }

    pub fn draw_indexed(&mut self, index_count: u32, first_index: u32) {
        // SAFETY: recording inside a render pass instance with a bound pipeline.
        unsafe { self.device.raw.cmd_draw_indexed(self.cmd, index_count, 1, first_index, 0, 0) };
    }

    /// A non-indexed draw of `vertex_count` vertices (a fullscreen triangle, say).
    pub fn draw(&mut self, vertex_count: u32) {
        // SAFETY: recording inside a render pass instance with a bound pipeline.
        unsafe { self.device.raw.cmd_draw(self.cmd, vertex_count, 1, 0, 0) };
    }

    /// Fills `size` bytes of `dst` from its start with the 4-byte `value`.
    pub fn fill_buffer(&mut self, dst: &Buffer, size: u64, value: u32) {
        self.fill_buffer_range(dst, 0, size, value);
    }

    /// Fills `size` bytes of `dst` from `offset` with `value`.
    pub fn fill_buffer_range(&mut self, dst: &Buffer, offset: u64, size: u64, value: u32) {
        // SAFETY: recording; the range lies within the buffer (sized by the caller), both multiples of 4.
        unsafe { self.device.raw.cmd_fill_buffer(self.cmd, dst.raw, offset, size, value) };
    }

    /// Copies depth layers of `dst` (in TRANSFER_DST_OPTIMAL, a depth format) from `src`:
    /// each (byte offset, layer) pair one layer of tightly packed texels.
    pub fn copy_buffer_to_depth_layers(&mut self, src: &Buffer, dst: &Image, layers: &[(u64, u32)]) {
        let regions: Vec<vk::BufferImageCopy> = layers
            .iter()
            .map(|&(offset, layer)| {
                vk::BufferImageCopy::default()
                    .buffer_offset(offset)
                    .image_subresource(vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::DEPTH).base_array_layer(layer).layer_count(1))
                    .image_extent(vk::Extent3D { width: dst.desc.width, height: dst.desc.height, depth: 1 })
            })
            .collect();
        if regions.is_empty() {
            return;
        }
        // SAFETY: recording; each region lies within both resources (the caller sized the buffer by the image).
        unsafe { self.device.raw.cmd_copy_buffer_to_image(self.cmd, src.raw, dst.raw, vk::ImageLayout::TRANSFER_DST_OPTIMAL, &regions) };
    }

    /// A dispatch whose group counts (three u32) are read from `args` at `offset` when it runs.
    pub fn dispatch_indirect(&mut self, args: &Buffer, offset: u64) {
        // SAFETY: recording with a bound compute pipeline; `args` has INDIRECT_BUFFER usage
        // and holds a VkDispatchIndirectCommand at `offset`.
        unsafe { self.device.raw.cmd_dispatch_indirect(self.cmd, args.raw, offset) };
    }

    pub fn dispatch(&mut self, x: u32, y: u32, z: u32) {
        // SAFETY: recording with a bound compute pipeline.
        unsafe { self.device.raw.cmd_dispatch(self.cmd, x, y, z) };
    }

    pub fn reset_queries(&mut self, pool: &TimestampPool) {
        // SAFETY: recording outside a render pass; the range lies within the pool.
        unsafe { self.device.raw.cmd_reset_query_pool(self.cmd, pool.raw, 0, pool.count) };
    }

    pub fn write_timestamp(&mut self, pool: &TimestampPool, stage: vk::PipelineStageFlags2, query: u32) {
        // SAFETY: recording; the query index is within the pool and was reset.
        unsafe { self.device.raw.cmd_write_timestamp2(self.cmd, stage, pool.raw, query) };
    }
}
