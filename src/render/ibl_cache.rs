//! The image-based light's disk cache (`--ibl-cache`): where it lives, the key of a result
//! (content, parameters, the precompute shaders' SPIR-V, the device), and reading and
//! writing its files. The precompute itself is ibl.rs.

use super::ibl::IblParams;
use crate::scene::env::Fnv;
use crate::vk::Device;
use std::path::{Path, PathBuf};

/// The cache folder every environment of this process uses (`--ibl-cache`).
static FOLDER: crate::cache_folder::CacheFolder = crate::cache_folder::CacheFolder::new("ibl");

/// Sets the process's IBL cache folder (None: no cache).
pub fn set_cache_dir(dir: Option<PathBuf>) {
    FOLDER.set(dir);
}

/// The process's IBL cache folder.
pub fn cache_dir() -> Option<PathBuf> {
    FOLDER.get()
}

/// Where the IBL cache lives: `--ibl-cache PATH` (a folder), `none`, or the default
/// $XDG_CACHE_HOME/kagami/ibl (~/.cache/kagami/ibl).
pub fn default_cache_dir() -> Option<PathBuf> {
    FOLDER.default_dir()
}

/// The shaders whose SPIR-V the cached results depend on.
const PRECOMPUTE_SHADERS: [&str; 4] = ["ibl_cube.comp", "ibl_prefilter.comp", "ibl_sh.comp", "ibl_dfg.comp"];

/// Bumped when the cache file layout changes.
const CACHE_MAGIC: &[u8; 8] = b"KGMIBL01";

/// Cache key of the environment results: content, parameters, shader code, device.
pub(super) fn cache_key(device: &Device, content: u64, params: &IblParams, what: &str) -> u64 {
    let mut h = Fnv::new();
    h.write(CACHE_MAGIC);
    h.write(what.as_bytes());
    h.write(&content.to_le_bytes());
    for v in [params.size, params.levels, params.samples, params.mip_bias.to_bits(), params.dfg_size, params.dfg_samples] {
        h.write(&v.to_le_bytes());
    }
    for name in PRECOMPUTE_SHADERS {
        h.write(crate::shaders::get(name).unwrap_or_default());
    }
    h.write(device.info.name.as_bytes());
    h.write(device.info.driver.as_bytes());
    h.finish()
}

pub(super) fn read_cache(path: &Path, expect: usize) -> Option<Vec<u8>> {
    let data = std::fs::read(path).ok()?;
    (data.len() == expect + CACHE_MAGIC.len() && &data[..CACHE_MAGIC.len()] == CACHE_MAGIC).then(|| data[CACHE_MAGIC.len()..].to_vec())
}

/// Writes beside and renames, so a reader never sees half a file. Failure only warns:
/// the cache is an optimization.
pub(super) fn write_cache(path: &Path, payload: &[u8]) {
    let result = (|| -> std::io::Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let tmp = path.with_extension(format!("partial{}", std::process::id()));
        let mut data = CACHE_MAGIC.to_vec();
        data.extend_from_slice(payload);
        std::fs::write(&tmp, &data)?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        crate::diag::warn(format!("the IBL cache file {} could not be written ({e}); the environment will be prefiltered again next time", path.display()));
    }
}
