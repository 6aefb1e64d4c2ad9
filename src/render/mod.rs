//! The frame: pipelines per material variant, the forward pass (or the compute path's
//! G-buffer and shading passes), and targets. Headless and windowed rendering differ
//! only in the target they draw into. The seams: error.rs, settings.rs, frame.rs (the
//! per-frame resources and the pass list), forward.rs, clusters.rs, compute/ (the
//! G-buffer and visibility-buffer paths), graph.rs (passes and their declared uses).

pub mod ao;
pub mod background;
pub mod bench;
mod clusters;
pub mod compute;
pub mod display;
mod error;
mod forward;
mod frame;
pub mod gpu;
pub mod graph;
pub mod ibl;
mod ibl_cache;
mod offscreen;
pub mod path;
pub mod present;
mod renderer;
mod resources;
mod settings;
pub mod texture_levels;
pub mod shadow;
pub mod skin;
pub mod transmission;
mod variant;

pub use resources::{SceneResources, TextureCache, UploadStats};
pub use variant::{IblMode, MaterialVariant, PipelineKey, Precision, RenderPath, VariantKey};
pub use graph::{ImageUse, Use};
pub use offscreen::{render_offscreen, DeferredFrame, Offscreen, Shared};
pub use renderer::{lean_tag, Renderer};
pub use clusters::{Clustering, CLUSTER_MIN_LIGHTS};
pub use compute::visbuf;
pub use error::{Error, Result};
pub use forward::{draw_lists, draw_order, material_pc, record_draw_list, record_draws, CLEAR_COLOR};
pub use frame::{environment, offscreen_target, readback_pass, record_frame, scene_passes, FrameData, FrameInputs, FrameResources, FrameStats, TargetImages};
pub use settings::{ao_by_default, shadows_by_default, Background, FrameSettings, DEFAULT_REFERENCE_SAMPLES, REFERENCE_SAMPLES_PER_FRAME};
pub use shadow::ShadowSettings;
pub use ao::{AoMode, AoSettings};
pub use texture_levels::TextureLevels;
use renderer::shader;

// Also what renderer.rs and offscreen.rs take through `use super::*`.
use crate::scene::Scene;
use crate::vk::{
    self, DescriptorSetLayout, Device, DeviceChoice, GraphicsPipeline, GraphicsPipelineDesc, Instance,
    InstanceDesc, LayoutBinding, OffscreenTarget, PipelineLayout, Readback, ShaderModule, Submitter, TimestampPool,
};
use ash::vk as raw;
use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

/// The Vulkan instance and device, created once per process.
pub struct Context {
    pub instance: Arc<Instance>,
    pub device: Arc<Device>,
    /// Why this device was chosen (printed by `kagami devices` and `--stats`).
    pub device_reason: String,
    pub instance_ms: f64,
    pub device_ms: f64,
}

impl Context {
    pub fn new(validation: bool, choice: DeviceChoice) -> Result<Context> {
        let t0 = Instant::now();
        let instance = Instance::new(&InstanceDesc { validation, ..Default::default() })?;
        let t1 = Instant::now();
        let (device, device_reason) = Device::new(instance.clone(), choice, &[])?;
        let t2 = Instant::now();
        Ok(Context { instance, device, device_reason, instance_ms: ms(t0, t1), device_ms: ms(t1, t2) })
    }

    /// Validation errors and warnings seen so far.
    pub fn validation_messages(&self) -> u32 {
        self.instance.messages().validation_total()
    }
}

pub fn ms(a: Instant, b: Instant) -> f64 {
    (b - a).as_secs_f64() * 1e3
}
