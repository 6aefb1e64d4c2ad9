//! The only layer that calls `ash`. Every Vulkan object has one owning type whose
//! `Drop` destroys it; children hold an `Arc` of their parent, so destruction order
//! follows from ownership.

mod buffer;
pub mod cache;
pub mod commands;
mod descriptor;
pub mod device;
pub mod drivers;
mod image;
mod instance;
mod pipeline;
mod query;
pub mod target;
pub mod frame;
pub mod surface;
pub mod swapchain;
pub mod sync;

pub use buffer::Buffer;
pub use commands::{CommandRecorder, Submitter};
pub use sync::Access;
pub use descriptor::{DescriptorPool, DescriptorSetLayout, LayoutBinding};
pub use device::{DeviceChoice, DeviceInfo, Device, PhysicalDeviceSummary};
pub use image::{Image, ImageDesc, Sampler, SamplerDesc};
pub use instance::{Instance, InstanceDesc, MessageCounts};
pub use pipeline::{GraphicsPipeline, GraphicsPipelineDesc, PipelineLayout, ShaderModule, SpecConstants, ComputePipeline};
pub use query::TimestampPool;
pub use target::{OffscreenTarget, ColorFormat, ColorWriter, Readback};
pub use frame::{FrameSlot, Semaphore};
pub use surface::Surface;
pub use swapchain::{Acquired, PresentMode, Swapchain};

pub use ash::vk::Format;

/// Errors of the Vulkan layer.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("the Vulkan loader (libvulkan.so.1) could not be loaded: {0}. Install it with `apt-get install libvulkan1 mesa-vulkan-drivers` (Debian) or your GPU vendor's driver")]
    NoLoader(String),
    #[error("no Vulkan device found: install a driver, for example `apt-get install mesa-vulkan-drivers` (lavapipe, the CPU driver)")]
    NoDevice,
    #[error("the Khronos validation layer was requested (--validation) but is not installed: `apt-get install vulkan-validationlayers`")]
    NoValidationLayer,
    #[error("device {index} does not exist: {count} device(s) found (see `kagami devices`)")]
    NoSuchDevice { index: usize, count: usize },
    #[error("no {kind} Vulkan device found (see `kagami devices`)")]
    NoDeviceOfKind { kind: &'static str },
    #[error("device '{device}' cannot be used: {reason}")]
    Unsuitable { device: String, reason: String },
    #[error("{what}: {result}")]
    Vk { what: &'static str, result: ash::vk::Result },
    #[error("GPU memory allocation for {what} failed: {source}")]
    Alloc { what: String, source: gpu_allocator::AllocationError },
    #[error("{0}")]
    Other(String),
}

pub type Result<V, E = Error> = std::result::Result<V, E>;

/// Attaches a description to a raw Vulkan result.
pub(crate) trait VkContext<T> {
    fn ctx(self, what: &'static str) -> Result<T>;
}

impl<T> VkContext<T> for std::result::Result<T, ash::vk::Result> {
    fn ctx(self, what: &'static str) -> Result<T> {
        self.map_err(|result| Error::Vk { what, result })
    }
}
