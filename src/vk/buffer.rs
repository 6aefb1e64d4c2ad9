//! Buffers with their memory, freed on drop.

use super::{Device, Error, Result, VkContext};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

pub struct Buffer {
    device: Arc<Device>,
    pub(crate) raw: vk::Buffer,
    allocation: Option<Allocation>,
    pub size: u64,
    /// The uses recorded so far (vk/sync.rs): what the next declared access waits for.
    pub(crate) state: std::sync::Mutex<super::sync::BufferState>,
}

impl Buffer {
    /// A buffer of `size` bytes. `CpuToGpu` and `GpuToCpu` buffers are host-mapped.
    pub fn new(device: &Arc<Device>, name: &str, size: u64, usage: vk::BufferUsageFlags, location: MemoryLocation) -> Result<Buffer> {
        let size = size.max(4);
        let info = vk::BufferCreateInfo::default().size(size).usage(usage).sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: the device is alive and `info` is complete.
        let raw = unsafe { device.raw.create_buffer(&info, None) }.ctx("creating a buffer")?;
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let allocation = device.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: the buffer is unused and unbound.
                unsafe { device.raw.destroy_buffer(raw, None) };
                return Err(Error::Alloc { what: format!("buffer '{name}' ({size} bytes)"), source });
            }
        };
        // SAFETY: the allocation satisfies `requirements` of this buffer and is not bound elsewhere.
        let bound = unsafe { device.raw.bind_buffer_memory(raw, allocation.memory(), allocation.offset()) };
        let buffer = Buffer { device: device.clone(), raw, allocation: Some(allocation), size, state: Default::default() };
        bound.ctx("binding buffer memory")?;
        Ok(buffer)
    }

    /// A host-visible buffer filled with `data`.
    pub fn with_data(device: &Arc<Device>, name: &str, usage: vk::BufferUsageFlags, data: &[u8]) -> Result<Buffer> {
        let mut b = Buffer::new(device, name, data.len() as u64, usage, MemoryLocation::CpuToGpu)?;
        b.write(0, data)?;
        Ok(b)
    }

    /// Copies `data` into the mapped memory at `offset`.
    pub fn write(&mut self, offset: usize, data: &[u8]) -> Result<()> {
        let slice = self.mapped_mut()?;
        let end = offset.checked_add(data.len()).filter(|&e| e <= slice.len());
        let end = end.ok_or_else(|| Error::Other(format!("write of {} bytes at {offset} overflows a {}-byte buffer", data.len(), slice.len())))?;
        slice[offset..end].copy_from_slice(data);
        Ok(())
    }

    pub fn mapped(&self) -> Result<&[u8]> {
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .ok_or_else(|| Error::Other("buffer is not host-visible".into()))
    }

    pub fn mapped_mut(&mut self) -> Result<&mut [u8]> {
        self.allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| Error::Other("buffer is not host-visible".into()))
    }

    pub fn raw(&self) -> vk::Buffer {
        self.raw
    }

    /// The buffer's device address (shaders read it through GL_EXT_buffer_reference). The
    /// buffer must have been created with SHADER_DEVICE_ADDRESS usage.
    pub fn device_address(&self) -> u64 {
        let info = vk::BufferDeviceAddressInfo::default().buffer(self.raw);
        // SAFETY: the buffer is alive; bufferDeviceAddress is enabled on every device
        // (device.rs) and the allocator binds memory allocated with DEVICE_ADDRESS.
        unsafe { self.device.raw.get_buffer_device_address(&info) }
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: users finish GPU work that reads this buffer before dropping it (the
        // renderer waits for its fences); the allocation is freed after the buffer.
        unsafe { self.device.raw.destroy_buffer(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            let _ = self.device.allocator().free(a);
        }
    }
}
