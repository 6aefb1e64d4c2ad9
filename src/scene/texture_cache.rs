//! The disk cache of decoded, mipped textures (`--texture-cache`): every run of a CI
//! suite decodes the same PNG and JPEG files and rebuilds the same mip chains. A file
//! here holds one texture's RGBA8 mip chain, level 0 first, ready to upload.
//!
//! Key: XXH3-128 of the image file's bytes (as the glTF stores them: a file, a buffer
//! view or a data URI), combined with what was made of them (`what`: the decoded image, or
//! a baked metallic-smooth texture with its factors), the mip rule, and `VERSION`. The
//! folder is the environment cache's sibling: `$XDG_CACHE_HOME/kagami/textures`, else
//! `~/.cache/kagami/textures`. A file that is truncated, of another version or whose
//! checksum fails is ignored (counted in `stats().rejected`) and the texture is made
//! again and rewritten; files are written under a temporary name and renamed, so a
//! reader never sees half of one. The cache is an optimization: a failure to write
//! only warns.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Bumped when what is cached changes meaning (the decoder's output, a mip rule): every
/// older file then misses.
pub const VERSION: u32 = 1;
/// The file layout's magic.
const MAGIC: &[u8; 8] = b"KGMTEX01";
/// The largest side a cached texture may claim (the glTF loader's limit, Vulkan's common
/// maxImageDimension2D): a corrupt header cannot make a read allocate more.
const MAX_SIDE: u32 = 16384;
/// magic, version, width, height, level count.
const HEADER: usize = 8 + 4 * 4;

/// How levels 1.. are made from level 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MipRule {
    /// 2x2 box of the bytes (`Texture::from_rgba8`): data maps, and colour read as UNORM.
    ByteBox,
    /// 2x2 box in linear space for a read through an sRGB view (`with_linear_mips`).
    SrgbLinear,
}

/// A cache entry's name: 128 bits of XXH3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Key(pub u128);

impl Key {
    /// The key of `what` made from `source` (an image file's bytes) by `rule`.
    pub fn of_source(source: &[u8], what: &str, rule: MipRule) -> Key {
        Key::derive(xxhash_rust::xxh3::xxh3_128(source), what, rule)
    }

    /// The key of `what` made by `rule` from a source whose content hash is `source`.
    pub fn derive(source: u128, what: &str, rule: MipRule) -> Key {
        let mut bytes = Vec::with_capacity(64 + what.len());
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&VERSION.to_le_bytes());
        bytes.push(rule as u8);
        bytes.extend_from_slice(&source.to_le_bytes());
        bytes.extend_from_slice(what.as_bytes());
        Key(xxhash_rust::xxh3::xxh3_128(&bytes))
    }
}

/// The folder every texture of this process uses (`--texture-cache`).
static FOLDER: crate::cache_folder::CacheFolder = crate::cache_folder::CacheFolder::new("textures");

/// Sets the process's texture cache folder (None: no cache).
pub fn set_cache_dir(dir: Option<PathBuf>) {
    FOLDER.set(dir);
}

/// The process's texture cache folder, if any.
pub fn cache_dir() -> Option<PathBuf> {
    FOLDER.get()
}

/// $XDG_CACHE_HOME/kagami/textures, else ~/.cache/kagami/textures.
pub fn default_cache_dir() -> Option<PathBuf> {
    FOLDER.default_dir()
}

/// What the cache did in this process.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Textures read from the cache.
    pub hits: u64,
    /// Lookups with no file (the texture was made and written).
    pub misses: u64,
    /// Files found but unusable (truncated, corrupt, another version); made again.
    pub rejected: u64,
    /// Files written.
    pub written: u64,
}

static HITS: AtomicU64 = AtomicU64::new(0);
static MISSES: AtomicU64 = AtomicU64::new(0);
static REJECTED: AtomicU64 = AtomicU64::new(0);
static WRITTEN: AtomicU64 = AtomicU64::new(0);

pub fn stats() -> Stats {
    Stats { hits: HITS.load(Ordering::Relaxed), misses: MISSES.load(Ordering::Relaxed), rejected: REJECTED.load(Ordering::Relaxed), written: WRITTEN.load(Ordering::Relaxed) }
}

fn path_of(dir: &Path, key: Key) -> PathBuf {
    dir.join(format!("{:032x}.tex", key.0))
}

/// Byte length of every level of a full RGBA8 mip chain of `w`x`h`.
fn level_sizes(w: u32, h: u32) -> Vec<usize> {
    let mut sizes = Vec::new();
    let (mut w, mut h) = (w.max(1) as usize, h.max(1) as usize);
    loop {
        sizes.push(w * h * 4);
        if w == 1 && h == 1 {
            return sizes;
        }
        w = (w / 2).max(1);
        h = (h / 2).max(1);
    }
}

/// The mip chain stored for `key`, `(width, height, levels)`, if the cache has a sound one.
pub fn load(key: Key) -> Option<(u32, u32, Vec<Vec<u8>>)> {
    let dir = cache_dir()?;
    let Ok(file) = std::fs::File::open(path_of(&dir, key)) else {
        MISSES.fetch_add(1, Ordering::Relaxed);
        return None;
    };
    match read_chain(file) {
        Some(found) => {
            HITS.fetch_add(1, Ordering::Relaxed);
            Some(found)
        }
        None => {
            REJECTED.fetch_add(1, Ordering::Relaxed);
            None
        }
    }
}

/// A file's mip chain, or `None` unless every size, the version and the checksum agree.
/// Each level is read straight into its own buffer and hashed on the way (a 2048²
/// texture's 22 MB are copied once, not read whole and then split).
fn read_chain(mut r: impl std::io::Read) -> Option<(u32, u32, Vec<Vec<u8>>)> {
    let mut header = [0u8; HEADER];
    r.read_exact(&mut header).ok()?;
    let word = |k: usize| u32::from_le_bytes([header[8 + 4 * k], header[9 + 4 * k], header[10 + 4 * k], header[11 + 4 * k]]);
    let (version, w, h, count) = (word(0), word(1), word(2), word(3) as usize);
    if &header[..8] != MAGIC || version != VERSION || w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE {
        return None;
    }
    let sizes = level_sizes(w, h);
    if count != sizes.len() {
        return None;
    }
    let mut hasher = xxhash_rust::xxh3::Xxh3::new();
    hasher.update(&header);
    let mut levels = Vec::with_capacity(sizes.len());
    for n in sizes {
        let mut level = vec![0u8; n];
        r.read_exact(&mut level).ok()?;
        hasher.update(&level);
        levels.push(level);
    }
    let mut sum = [0u8; 8];
    r.read_exact(&mut sum).ok()?;
    // Nothing may follow the checksum (a file of another layout that happens to match).
    if r.read(&mut [0u8; 1]).ok()? != 0 || u64::from_le_bytes(sum) != hasher.digest() {
        return None;
    }
    Some((w, h, levels))
}

/// `read_chain` of bytes in memory.
#[cfg(test)]
fn parse(data: &[u8]) -> Option<(u32, u32, Vec<Vec<u8>>)> {
    read_chain(data)
}

/// Stores a full RGBA8 mip chain for `key` (nothing without a folder, or for a chain
/// that is not a full one of `width`x`height`).
pub fn store(key: Key, width: u32, height: u32, levels: &[Vec<u8>]) {
    let Some(dir) = cache_dir() else { return };
    let sizes = level_sizes(width, height);
    if levels.len() != sizes.len() || levels.iter().zip(&sizes).any(|(l, &n)| l.len() != n) {
        return;
    }
    let mut data = Vec::with_capacity(HEADER + sizes.iter().sum::<usize>() + 8);
    data.extend_from_slice(MAGIC);
    for v in [VERSION, width, height, levels.len() as u32] {
        data.extend_from_slice(&v.to_le_bytes());
    }
    for l in levels {
        data.extend_from_slice(l);
    }
    let sum = xxhash_rust::xxh3::xxh3_64(&data);
    data.extend_from_slice(&sum.to_le_bytes());
    let path = path_of(&dir, key);
    let result = (|| -> std::io::Result<()> {
        std::fs::create_dir_all(&dir)?;
        // A name of this process and thread: parallel writers of one key never share it.
        let tmp = path.with_extension(format!("partial{}-{:?}", std::process::id(), std::thread::current().id()).replace(['(', ')'], ""));
        std::fs::write(&tmp, &data)?;
        std::fs::rename(&tmp, &path).inspect_err(|_| {
            let _ = std::fs::remove_file(&tmp);
        })
    })();
    match result {
        Ok(()) => {
            WRITTEN.fetch_add(1, Ordering::Relaxed);
        }
        Err(e) => eprintln!("kagami: warning: the texture cache file {} could not be written ({e}); the texture will be decoded again next time", path.display()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_parses_only_when_whole() {
        // Written and parsed without the folder: the layout alone.
        let levels: Vec<Vec<u8>> = level_sizes(3, 2).iter().enumerate().map(|(i, &n)| vec![i as u8 + 1; n]).collect();
        assert_eq!(level_sizes(3, 2), vec![24, 4]);
        let mut data = MAGIC.to_vec();
        for v in [VERSION, 3, 2, 2] {
            data.extend_from_slice(&v.to_le_bytes());
        }
        levels.iter().for_each(|l| data.extend_from_slice(l));
        let sum = xxhash_rust::xxh3::xxh3_64(&data);
        data.extend_from_slice(&sum.to_le_bytes());
        assert_eq!(parse(&data), Some((3, 2, levels)));
        for cut in [0, 1, 8, HEADER, data.len() - 9, data.len() - 1] {
            assert_eq!(parse(&data[..cut]), None, "truncated to {cut}");
        }
        let mut flipped = data.clone();
        flipped[HEADER + 5] ^= 1;
        assert_eq!(parse(&flipped), None, "a texel changed");
        let mut other = data.clone();
        other[8] = VERSION as u8 + 1;
        assert_eq!(parse(&other), None, "another version");
        assert_ne!(Key::of_source(b"png", "image", MipRule::ByteBox), Key::of_source(b"png", "image", MipRule::SrgbLinear));
        assert_ne!(Key::of_source(b"png", "image", MipRule::ByteBox), Key::of_source(b"png!", "image", MipRule::ByteBox));
    }
}
