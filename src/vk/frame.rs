//! Per-frame synchronization for a window: binary semaphores, and a frame slot that
//! owns a command buffer and the fence of its last submission. A slot waits for its
//! fence before it records again, so a command buffer is never reset while pending.

use super::{CommandRecorder, Device, Result, VkContext};
use ash::vk;
use std::sync::Arc;

/// A binary semaphore.
pub struct Semaphore {
    device: Arc<Device>,
    pub(crate) raw: vk::Semaphore,
}

impl Semaphore {
    pub fn new(device: &Arc<Device>) -> Result<Semaphore> {
        // SAFETY: the device is alive.
        let raw = unsafe { device.raw.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }.ctx("creating a semaphore")?;
        Ok(Semaphore { device: device.clone(), raw })
    }
}

impl Drop for Semaphore {
    fn drop(&mut self) {
        // SAFETY: owners destroy semaphores only after the device went idle (swapchain
        // recreation and shutdown both wait), so no queue operation still uses it.
        unsafe { self.device.raw.destroy_semaphore(self.raw, None) };
    }
}

/// One frame in flight: a command pool with one command buffer, the fence signalled
/// when its submission completes, and the semaphore that image acquisition signals.
pub struct FrameSlot {
    device: Arc<Device>,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    /// Signalled by vkAcquireNextImageKHR, waited on by this slot's submission.
    pub image_available: Semaphore,
    /// Whether a submission was made whose fence has not been waited for yet.
    in_flight: bool,
}

impl FrameSlot {
    pub fn new(device: &Arc<Device>) -> Result<FrameSlot> {
        let info = vk::CommandPoolCreateInfo::default().queue_family_index(device.queue_family);
        // SAFETY: the device is alive.
        let pool = unsafe { device.raw.create_command_pool(&info, None) }.ctx("creating a command pool")?;
        let mut slot = FrameSlot {
            device: device.clone(),
            pool,
            cmd: vk::CommandBuffer::null(),
            fence: vk::Fence::null(),
            image_available: Semaphore::new(device)?,
            in_flight: false,
        };
        let alloc = vk::CommandBufferAllocateInfo::default().command_pool(pool).level(vk::CommandBufferLevel::PRIMARY).command_buffer_count(1);
        // SAFETY: `pool` is a live pool of this device.
        slot.cmd = unsafe { device.raw.allocate_command_buffers(&alloc) }.ctx("allocating a command buffer")?[0];
        // SAFETY: the device is alive.
        slot.fence = unsafe { device.raw.create_fence(&vk::FenceCreateInfo::default(), None) }.ctx("creating a fence")?;
        Ok(slot)
    }

    /// Waits until this slot's last submission has completed.
    pub fn wait(&mut self) -> Result<()> {
        if self.in_flight {
            // SAFETY: the fence belongs to this device and was submitted with.
            unsafe { self.device.raw.wait_for_fences(&[self.fence], true, u64::MAX) }.ctx("waiting for a frame")?;
            self.in_flight = false;
        }
        Ok(())
    }

    /// Records the frame's commands (after waiting for the slot's previous submission).
    pub fn record<T>(&mut self, record: impl FnOnce(&mut CommandRecorder) -> Result<T>) -> Result<T> {
        self.wait()?;
        let d = &self.device.raw;
        // SAFETY: the previous submission completed (waited above), so the pool's command
        // buffer is not pending and may be reset.
        unsafe {
            d.reset_command_pool(self.pool, vk::CommandPoolResetFlags::empty()).ctx("resetting a command pool")?;
            d.begin_command_buffer(self.cmd, &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT))
                .ctx("beginning a command buffer")?;
        }
        let mut rec = CommandRecorder::from_raw(&self.device, self.cmd);
        let value = record(&mut rec);
        // SAFETY: recording started above; ending is valid even if `record` failed midway.
        let ended = unsafe { d.end_command_buffer(self.cmd) }.ctx("ending a command buffer");
        let value = value?;
        ended?;
        Ok(value)
    }

    /// Submits the recorded commands: waits for `image_available` at the colour-output
    /// stage, signals `render_done` and this slot's fence.
    pub fn submit(&mut self, render_done: &Semaphore) -> Result<()> {
        let d = &self.device.raw;
        let waits = [vk::SemaphoreSubmitInfo::default()
            .semaphore(self.image_available.raw)
            .stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)];
        let signals = [vk::SemaphoreSubmitInfo::default().semaphore(render_done.raw).stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(self.cmd)];
        let submit = [vk::SubmitInfo2::default().wait_semaphore_infos(&waits).command_buffer_infos(&cmds).signal_semaphore_infos(&signals)];
        // SAFETY: the fence is not in use (waited in `record`), the command buffer is fully
        // recorded, and the acquire that signals `image_available` was made this frame.
        unsafe {
            d.reset_fences(&[self.fence]).ctx("resetting a fence")?;
            d.queue_submit2(self.device.queue, &submit, self.fence).ctx("submitting a frame")?;
        }
        self.in_flight = true;
        Ok(())
    }
}

impl Drop for FrameSlot {
    fn drop(&mut self) {
        let _ = self.wait();
        // SAFETY: the slot's submission completed (waited above), so neither the command
        // buffer nor the fence is in use.
        unsafe {
            self.device.raw.destroy_fence(self.fence, None);
            self.device.raw.destroy_command_pool(self.pool, None);
        }
    }
}
