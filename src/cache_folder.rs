//! The per-process folder of one of kagami's disk caches (the prefiltered environments,
//! the decoded textures): a flag sets it or turns it off, else it is
//! $XDG_CACHE_HOME/kagami/NAME, or ~/.cache/kagami/NAME.

use std::path::PathBuf;
use std::sync::Mutex;

pub struct CacheFolder {
    /// The folder's name under kagami's cache folder.
    name: &'static str,
    /// Unset: the default folder; Some(None): no cache.
    dir: Mutex<Option<Option<PathBuf>>>,
}

impl CacheFolder {
    pub const fn new(name: &'static str) -> CacheFolder {
        CacheFolder { name, dir: Mutex::new(None) }
    }

    /// Sets the folder (None: no cache) for the rest of the process.
    pub fn set(&self, dir: Option<PathBuf>) {
        *self.dir.lock().unwrap_or_else(|p| p.into_inner()) = Some(dir);
    }

    /// The folder in use, if any.
    pub fn get(&self) -> Option<PathBuf> {
        match self.dir.lock().unwrap_or_else(|p| p.into_inner()).clone() {
            Some(set) => set,
            None => self.default_dir(),
        }
    }

    /// $XDG_CACHE_HOME/kagami/NAME, else ~/.cache/kagami/NAME.
    pub fn default_dir(&self) -> Option<PathBuf> {
        let base = std::env::var_os("XDG_CACHE_HOME").map(PathBuf::from).or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
        Some(base.join("kagami").join(self.name))
    }
}
