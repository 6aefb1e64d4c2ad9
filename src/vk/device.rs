//! Physical-device choice, the logical device, its one queue and the memory allocator.

use super::{Error, Instance, Result, VkContext};
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

/// Which device `--device` asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeviceChoice {
    /// A real GPU if there is one, else the CPU driver (lavapipe).
    Auto,
    /// The CPU driver.
    Cpu,
    /// A real GPU (discrete, integrated or virtual).
    Gpu,
    /// The n-th device as `kagami devices` lists it.
    Index(usize),
}

impl std::str::FromStr for DeviceChoice {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "auto" => Ok(DeviceChoice::Auto),
            "cpu" => Ok(DeviceChoice::Cpu),
            "gpu" => Ok(DeviceChoice::Gpu),
            n => n.parse().map(DeviceChoice::Index).map_err(|_| format!("'{s}' is not auto, cpu, gpu or a device index")),
        }
    }
}

/// As the user writes it on the command line (`auto`, `cpu`, `gpu`, an index).
impl std::fmt::Display for DeviceChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DeviceChoice::Auto => f.write_str("auto"),
            DeviceChoice::Cpu => f.write_str("cpu"),
            DeviceChoice::Gpu => f.write_str("gpu"),
            DeviceChoice::Index(i) => write!(f, "{i}"),
        }
    }
}

/// One physical device as listed by `kagami devices`.
#[derive(Clone, Debug)]
pub struct PhysicalDeviceSummary {
    pub index: usize,
    pub name: String,
    pub kind: vk::PhysicalDeviceType,
    pub api_version: u32,
    pub driver: String,
    /// Why the device cannot be used, if it cannot.
    pub unsuitable: Option<String>,
    /// Sample counts usable for colour and depth together (bit n: 2^n samples), as
    /// `DeviceInfo::framebuffer_sample_counts`.
    pub framebuffer_sample_counts: u32,
}

impl PhysicalDeviceSummary {
    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            vk::PhysicalDeviceType::DISCRETE_GPU => "discrete GPU",
            vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated GPU",
            vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual GPU",
            vk::PhysicalDeviceType::CPU => "CPU",
            _ => "other",
        }
    }
    pub fn api_string(&self) -> String {
        let v = self.api_version;
        format!("{}.{}.{}", vk::api_version_major(v), vk::api_version_minor(v), vk::api_version_patch(v))
    }
    /// The `--msaa` counts this device accepts, ascending.
    pub fn sample_counts(&self) -> Vec<u32> {
        (0..7).map(|b| 1u32 << b).filter(|&n| self.framebuffer_sample_counts & n != 0).collect()
    }
    fn auto_rank(&self) -> u32 {
        match self.kind {
            vk::PhysicalDeviceType::DISCRETE_GPU => 0,
            vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
            vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
            vk::PhysicalDeviceType::CPU => 3,
            _ => 4,
        }
    }
}

/// Facts about the chosen device that the renderer needs.
#[derive(Clone, Debug)]
pub struct DeviceInfo {
    pub name: String,
    pub kind: &'static str,
    pub driver: String,
    /// Nanoseconds per timestamp tick.
    pub timestamp_period_ns: f64,
    pub timestamps: bool,
    pub max_image_dimension_2d: u32,
    /// The largest storage buffer range a descriptor may bind (the path tracer's arrays).
    pub max_storage_buffer_range: u32,
    pub min_uniform_buffer_offset_alignment: u64,
    pub bc_textures: bool,
    pub shader_float64: bool,
    /// Sample counts usable for a pass with colour and depth attachments (bit n: 2^n samples).
    pub framebuffer_sample_counts: u32,
    /// The Vulkan 1.2 shaderFloat16 feature (fp16 arithmetic in shaders).
    pub shader_float16: bool,
    /// The geometryShader feature, enabled when present: the visibility pass's fragment
    /// stage reads gl_PrimitiveID, which SPIR-V's Geometry capability covers.
    pub geometry_shader: bool,
}

impl DeviceInfo {
    /// Whether a pass with colour and depth attachments may use `samples` samples per pixel.
    pub fn supports_samples(&self, samples: u32) -> bool {
        samples.is_power_of_two() && self.framebuffer_sample_counts & samples != 0
    }

    /// The sample counts `supports_samples` accepts, ascending.
    pub fn sample_counts(&self) -> Vec<u32> {
        (0..7).map(|b| 1u32 << b).filter(|&n| self.supports_samples(n)).collect()
    }
}

pub struct Device {
    pub(crate) instance: Arc<Instance>,
    pub(crate) physical: vk::PhysicalDevice,
    pub(crate) raw: ash::Device,
    pub(crate) queue: vk::Queue,
    pub(crate) queue_family: u32,
    pub(crate) allocator: ManuallyDrop<Mutex<Allocator>>,
    pub(crate) pipeline_cache: Mutex<vk::PipelineCache>,
    /// The bytes `load_pipeline_cache` read from the cache file (empty: none), which
    /// `save_pipeline_cache` compares with instead of reading the file again.
    pub(crate) pipeline_cache_loaded: Mutex<Vec<u8>>,
    pub info: DeviceInfo,
}

fn summarize(instance: &Instance, index: usize, pd: vk::PhysicalDevice) -> PhysicalDeviceSummary {
    let raw = instance.raw();
    // SAFETY: `pd` was enumerated from this live instance.
    let props = unsafe { raw.get_physical_device_properties(pd) };
    let mut driver_props = vk::PhysicalDeviceDriverProperties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver_props);
    // SAFETY: as above; the chain points at a local that outlives the call.
    unsafe { raw.get_physical_device_properties2(pd, &mut props2) };
    let name = props.device_name_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let driver = format!(
        "{} {}",
        driver_props.driver_name_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        driver_props.driver_info_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
    );
    let unsuitable = check_suitable(instance, pd, props.api_version).err();
    let framebuffer_sample_counts = (props.limits.framebuffer_color_sample_counts & props.limits.framebuffer_depth_sample_counts).as_raw();
    PhysicalDeviceSummary { index, name, kind: props.device_type, api_version: props.api_version, driver, unsuitable, framebuffer_sample_counts }
}

/// Vulkan 1.3 with dynamic rendering and synchronization2, and a graphics+compute queue.
fn check_suitable(instance: &Instance, pd: vk::PhysicalDevice, api: u32) -> std::result::Result<(), String> {
    if api < vk::API_VERSION_1_3 {
        return Err(format!(
            "Vulkan {}.{} < 1.3 (kagami needs dynamic rendering and synchronization2)",
            vk::api_version_major(api),
            vk::api_version_minor(api)
        ));
    }
    let raw = instance.raw();
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
    // SAFETY: `pd` belongs to this instance; the chain points at locals.
    unsafe { raw.get_physical_device_features2(pd, &mut f2) };
    if f13.dynamic_rendering == vk::FALSE {
        return Err("the dynamicRendering feature is missing".into());
    }
    if f13.synchronization2 == vk::FALSE {
        return Err("the synchronization2 feature is missing".into());
    }
    if find_queue_family(instance, pd).is_none() {
        return Err("no queue family with graphics and compute".into());
    }
    Ok(())
}

fn find_queue_family(instance: &Instance, pd: vk::PhysicalDevice) -> Option<u32> {
    // SAFETY: `pd` belongs to this instance.
    let families = unsafe { instance.raw().get_physical_device_queue_family_properties(pd) };
    families
        .iter()
        .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE))
        .map(|i| i as u32)
}

/// Lists every physical device, in the loader's order.
pub fn enumerate(instance: &Instance) -> Result<Vec<(vk::PhysicalDevice, PhysicalDeviceSummary)>> {
    // SAFETY: the instance is alive for the call.
    let pds = unsafe { instance.raw().enumerate_physical_devices() }.map_err(|result| match result {
        vk::Result::ERROR_INITIALIZATION_FAILED => Error::NoDevice,
        result => Error::Vk { what: "enumerating physical devices", result },
    })?;
    Ok(pds.into_iter().enumerate().map(|(i, pd)| (pd, summarize(instance, i, pd))).collect())
}

/// Chooses a device and says why. Returns the index into `devices`.
pub fn choose(devices: &[(vk::PhysicalDevice, PhysicalDeviceSummary)], choice: DeviceChoice) -> Result<(usize, String)> {
    if devices.is_empty() {
        return Err(Error::NoDevice);
    }
    let usable = |s: &PhysicalDeviceSummary| s.unsuitable.is_none();
    let pick = |want: &dyn Fn(&PhysicalDeviceSummary) -> bool, kind: &'static str| -> Result<usize> {
        devices
            .iter()
            .enumerate()
            .filter(|(_, (_, s))| want(s) && usable(s))
            .min_by_key(|(_, (_, s))| s.auto_rank())
            .map(|(i, _)| i)
            .ok_or(Error::NoDeviceOfKind { kind })
    };
    let is_cpu = |s: &PhysicalDeviceSummary| s.kind == vk::PhysicalDeviceType::CPU;
    match choice {
        DeviceChoice::Index(index) => {
            let (_, s) = devices.get(index).ok_or(Error::NoSuchDevice { index, count: devices.len() })?;
            if let Some(reason) = &s.unsuitable {
                return Err(Error::Unsuitable { device: s.name.clone(), reason: reason.clone() });
            }
            Ok((index, format!("device {index} was asked for")))
        }
        DeviceChoice::Cpu => pick(&is_cpu, "CPU").map(|i| (i, "the CPU driver was asked for".into())),
        DeviceChoice::Gpu => pick(&|s| !is_cpu(s), "GPU").map(|i| (i, "a GPU was asked for".into())),
        DeviceChoice::Auto => {
            if let Ok(i) = pick(&|s| !is_cpu(s), "GPU") {
                return Ok((i, format!("auto prefers a real GPU; this is the best usable one ({})", devices[i].1.kind_name())));
            }
            match pick(&is_cpu, "CPU") {
                Ok(i) if super::drivers::limited() => Ok((i, format!("auto: no GPU device node in /dev ({}), so the loader was given lavapipe alone", super::drivers::GPU_DEVICE_NODES.join(", ")))),
                Ok(i) => Ok((i, "auto found no usable GPU and fell back to the CPU driver".into())),
                Err(_) => {
                    let reasons: Vec<String> = devices
                        .iter()
                        .filter_map(|(_, s)| s.unsuitable.as_ref().map(|r| format!("{}: {r}", s.name)))
                        .collect();
                    Err(Error::Unsuitable { device: "every device".into(), reason: reasons.join("; ") })
                }
            }
        }
    }
}

impl Device {
    /// Creates the logical device on the chosen physical device.
    pub fn new(instance: Arc<Instance>, choice: DeviceChoice, device_extensions: &[*const std::ffi::c_char]) -> Result<(Arc<Device>, String)> {
        let devices = enumerate(&instance)?;
        let (index, why) = choose(&devices, choice)?;
        let (pd, summary) = &devices[index];
        let pd = *pd;
        let raw_instance = instance.raw();
        let queue_family = find_queue_family(&instance, pd).ok_or_else(|| Error::Unsuitable {
            device: summary.name.clone(),
            reason: "no graphics+compute queue".into(),
        })?;
        // SAFETY: `pd` belongs to this live instance.
        let props = unsafe { raw_instance.get_physical_device_properties(pd) };
        // SAFETY: as above.
        let families = unsafe { raw_instance.get_physical_device_queue_family_properties(pd) };
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default();
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut supported = vk::PhysicalDeviceFeatures2::default().push_next(&mut f12).push_next(&mut f13);
        // SAFETY: the chain points at locals that outlive the call.
        unsafe { raw_instance.get_physical_device_features2(pd, &mut supported) };
        let base = supported.features;

        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default().queue_family_index(queue_family).queue_priorities(&priorities)];
        let features = vk::PhysicalDeviceFeatures::default()
            .texture_compression_bc(base.texture_compression_bc == vk::TRUE)
            .shader_float64(base.shader_float64 == vk::TRUE)
            .sampler_anisotropy(base.sampler_anisotropy == vk::TRUE)
            .fill_mode_non_solid(base.fill_mode_non_solid == vk::TRUE)
            .geometry_shader(base.geometry_shader == vk::TRUE);
        // shaderFloat16 when the device has it: the fp16 shading variant (`--precision f16`).
        let mut enable12 = vk::PhysicalDeviceVulkan12Features::default()
            .host_query_reset(f12.host_query_reset == vk::TRUE)
            .shader_float16(f12.shader_float16 == vk::TRUE)
            // Vulkan 1.3 requires bufferDeviceAddress: the visibility buffer's shading pass
            // reads each mesh's vertices and indices through their addresses.
            .buffer_device_address(true);
        // maintenance4 is required by Vulkan 1.3; shaderc's SPIR-V for 1.3 declares workgroup
        // sizes with LocalSizeId, which needs it enabled.
        let mut enable13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true)
            .maintenance4(f13.maintenance4 == vk::TRUE);
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_features(&features)
            .enabled_extension_names(device_extensions)
            .push_next(&mut enable12)
            .push_next(&mut enable13);
        // SAFETY: the features enabled were checked as supported above; pointers refer to locals.
        let raw = unsafe { raw_instance.create_device(pd, &info, None) }.ctx("creating the logical device")?;
        // SAFETY: queue 0 of the family was requested in `info`.
        let queue = unsafe { raw.get_device_queue(queue_family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: raw_instance.clone(),
            device: raw.clone(),
            physical_device: pd,
            debug_settings: Default::default(),
            buffer_device_address: true,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: nothing was created from the device yet.
                unsafe { raw.destroy_device(None) };
                return Err(Error::Alloc { what: "the allocator".into(), source });
            }
        };
        let info = DeviceInfo {
            name: summary.name.clone(),
            kind: summary.kind_name(),
            driver: summary.driver.clone(),
            timestamp_period_ns: props.limits.timestamp_period as f64,
            timestamps: families[queue_family as usize].timestamp_valid_bits > 0,
            max_image_dimension_2d: props.limits.max_image_dimension2_d,
            max_storage_buffer_range: props.limits.max_storage_buffer_range,
            min_uniform_buffer_offset_alignment: props.limits.min_uniform_buffer_offset_alignment,
            bc_textures: base.texture_compression_bc == vk::TRUE,
            shader_float64: base.shader_float64 == vk::TRUE,
            framebuffer_sample_counts: (props.limits.framebuffer_color_sample_counts & props.limits.framebuffer_depth_sample_counts).as_raw(),
            shader_float16: f12.shader_float16 == vk::TRUE,
            geometry_shader: base.geometry_shader == vk::TRUE,
        };
        let device = Device { instance, physical: pd, raw, queue, queue_family, allocator: ManuallyDrop::new(Mutex::new(allocator)), pipeline_cache: Mutex::new(vk::PipelineCache::null()), pipeline_cache_loaded: Mutex::new(Vec::new()), info };
        Ok((Arc::new(device), why))
    }

    pub fn raw(&self) -> &ash::Device {
        &self.raw
    }

    pub fn instance(&self) -> &Arc<Instance> {
        &self.instance
    }

    pub fn queue_family(&self) -> u32 {
        self.queue_family
    }

    pub fn physical(&self) -> vk::PhysicalDevice {
        self.physical
    }

    /// Locks the allocator. A poisoned lock only means another thread panicked while
    /// allocating; the allocator's state is still consistent, so keep going.
    pub(crate) fn allocator(&self) -> std::sync::MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Waits until the device has finished all work.
    pub fn wait_idle(&self) -> Result<()> {
        // SAFETY: the device is alive; waiting has no other precondition.
        unsafe { self.raw.device_wait_idle() }.ctx("waiting for the device")
    }

    /// Whether `format` can be sampled from an optimal-tiling image with linear filtering.
    /// Whether `format` (optimal tiling) can be the source and destination of a blit with
    /// linear filtering (mip generation).
    pub fn supports_linear_blit(&self, format: vk::Format) -> bool {
        // SAFETY: the physical device belongs to the live instance.
        let p = unsafe { self.instance.raw().get_physical_device_format_properties(self.physical, format) };
        p.optimal_tiling_features.contains(vk::FormatFeatureFlags::BLIT_SRC | vk::FormatFeatureFlags::BLIT_DST | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR)
    }

    pub fn supports_sampled(&self, format: vk::Format) -> bool {
        // SAFETY: the physical device belongs to the live instance.
        let p = unsafe { self.instance.raw().get_physical_device_format_properties(self.physical, format) };
        p.optimal_tiling_features.contains(vk::FormatFeatureFlags::SAMPLED_IMAGE | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR)
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: every child object holds an Arc<Device>, so none is alive; the allocator
        // is dropped (freeing its memory blocks) before the device that owns them.
        unsafe {
            let _ = self.raw.device_wait_idle();
            let cache = *self.pipeline_cache.get_mut().unwrap_or_else(|p| p.into_inner());
            if cache != vk::PipelineCache::null() {
                self.raw.destroy_pipeline_cache(cache, None);
            }
            ManuallyDrop::drop(&mut self.allocator);
            self.raw.destroy_device(None);
        }
    }
}
