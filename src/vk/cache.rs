//! The pipeline cache: loaded from a file when one matches this device and driver, used
//! for every pipeline, and written back so that the next run compiles less.

use super::{Device, Result, VkContext};
use ash::vk;
use std::path::{Path, PathBuf};

/// Bytes of the version-one header of pipeline cache data (Vulkan spec, "Pipeline Cache
/// Header"): length, version, vendor id, device id, 16-byte cache UUID.
const HEADER_BYTES: usize = 32;

/// Whether `data` starts with a version-one header of this device (the driver rejects a
/// foreign cache anyway, but the validation layer complains about one; check first).
fn matches_device(data: &[u8], props: &vk::PhysicalDeviceProperties) -> bool {
    if data.len() < HEADER_BYTES {
        return false;
    }
    let u32_at = |i: usize| u32::from_le_bytes([data[i], data[i + 1], data[i + 2], data[i + 3]]);
    u32_at(0) as usize == HEADER_BYTES
        && u32_at(4) == vk::PipelineCacheHeaderVersion::ONE.as_raw() as u32
        && u32_at(8) == props.vendor_id
        && u32_at(12) == props.device_id
        && data[16..32] == props.pipeline_cache_uuid
}

/// The default cache file: $XDG_CACHE_HOME/kagami (or ~/.cache/kagami), one file per
/// device and driver version.
pub fn default_path(device: &Device) -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CACHE_HOME").map(PathBuf::from).or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    // SAFETY: the physical device belongs to the live instance.
    let props = unsafe { device.instance.raw().get_physical_device_properties(device.physical) };
    let uuid: String = props.pipeline_cache_uuid.iter().map(|b| format!("{b:02x}")).collect();
    Some(base.join("kagami").join(format!("pipelines-{:04x}-{:04x}-{uuid}.bin", props.vendor_id, props.device_id)))
}

impl Device {
    /// Creates the device's pipeline cache, seeded from `path` when the file exists and
    /// was written for this device and driver. Returns whether the file was used.
    pub fn load_pipeline_cache(&self, path: Option<&Path>) -> Result<bool> {
        // SAFETY: as in default_path.
        let props = unsafe { self.instance.raw().get_physical_device_properties(self.physical) };
        let data = path.and_then(|p| std::fs::read(p).ok()).filter(|d| matches_device(d, &props));
        let used = data.is_some();
        let bytes = data.unwrap_or_default();
        let info = vk::PipelineCacheCreateInfo::default().initial_data(&bytes);
        // SAFETY: the initial data, if any, carries this device's header (checked above).
        let cache = unsafe { self.raw.create_pipeline_cache(&info, None) }.ctx("creating the pipeline cache")?;
        let mut slot = self.pipeline_cache.lock().unwrap_or_else(|p| p.into_inner());
        if *slot != vk::PipelineCache::null() {
            // SAFETY: pipelines created from the old cache do not reference it afterwards.
            unsafe { self.raw.destroy_pipeline_cache(*slot, None) };
        }
        *slot = cache;
        *self.pipeline_cache_loaded.lock().unwrap_or_else(|p| p.into_inner()) = bytes;
        Ok(used)
    }

    /// Writes the cache's data to `path` (creating its folder) unless it is what
    /// `load_pipeline_cache` read from the file. Returns the bytes written.
    pub fn save_pipeline_cache(&self, path: &Path) -> std::result::Result<usize, String> {
        let cache = self.pipeline_cache();
        if cache == vk::PipelineCache::null() {
            return Ok(0);
        }
        // SAFETY: the cache is alive; no pipeline is being created on another thread.
        let data = unsafe { self.raw.get_pipeline_cache_data(cache) }.map_err(|e| format!("reading the pipeline cache: {e}"))?;
        // Nothing new compiled since the file was read (or a driver whose cache holds
        // nothing): the file stays.
        if *self.pipeline_cache_loaded.lock().unwrap_or_else(|p| p.into_inner()) == data {
            return Ok(0);
        }
        if let Some(dir) = path.parent() {
            // A file where a folder of the path should be: say which (the OS says only
            // "File exists" or "Not a directory").
            if let Some(file) = dir.ancestors().find(|a| a.exists()).filter(|a| !a.is_dir()) {
                return Err(format!("cannot make the folder {}: {} is a file, not a folder (use --pipeline-cache PATH, or none)", dir.display(), file.display()));
            }
            std::fs::create_dir_all(dir).map_err(|e| format!("cannot make the folder {}: {e}", dir.display()))?;
        }
        // Write then rename, so that a concurrent run never reads half a file.
        let tmp = path.with_extension(format!("tmp{}", std::process::id()));
        std::fs::write(&tmp, &data).and_then(|_| std::fs::rename(&tmp, path)).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(data.len())
    }

    /// The pipeline cache handle (null before `load_pipeline_cache`).
    pub(crate) fn pipeline_cache(&self) -> vk::PipelineCache {
        *self.pipeline_cache.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// GPU memory the allocator holds: (bytes in live allocations, bytes of reserved blocks).
    pub fn memory_in_use(&self) -> (u64, u64) {
        let report = self.allocator().generate_report();
        (report.total_allocated_bytes, report.total_reserved_bytes)
    }
}
