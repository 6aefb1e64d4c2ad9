//! The disk cache of decoded, mipped textures (`--texture-cache`): a second load of a
//! model reads its textures from the cache (counted) with the same texels, bit for bit,
//! as a load without a cache; a truncated or corrupted cache file is ignored, and
//! remade. One test per process state: the cache folder and its counters are the
//! process's, so this file holds the only test that sets them.

mod common;
use common::*;
use kagami::scene::gltf::{load_gltf, testgen, GltfScene};
use kagami::scene::texture_cache as cache;
use kagami::scene::TextureUsage;

/// Every texture of every material, as (name, levels), in a fixed order.
fn texels(s: &GltfScene) -> Vec<(String, Vec<Vec<u8>>)> {
    s.materials.iter().flat_map(|m| m.textures().into_iter().flatten().map(|t| (t.name.clone(), t.levels.clone()))).collect()
}

/// The linear-space mips (an sRGB read's) of every colour texture, each texture once (as
/// the renderer's upload asks for them).
fn linear_mips(s: &GltfScene) -> Vec<Vec<Vec<u8>>> {
    let mut seen = std::collections::HashSet::new();
    s.materials
        .iter()
        .flat_map(|m| m.textures().into_iter().flatten())
        .filter(|t| t.usage == TextureUsage::Color && seen.insert(std::sync::Arc::as_ptr(t)))
        .filter_map(|t| t.with_linear_mips().map(|l| l.levels))
        .collect()
}

fn cache_files(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(dir).map(|r| r.flatten().map(|e| e.path()).collect()).unwrap_or_default();
    files.sort();
    files
}

#[test]
fn a_second_load_hits_the_cache_and_a_corrupt_file_is_ignored() {
    let dir = scratch("texture-cache");
    let paths = testgen::write_test_scenes(&dir.join("model")).expect("test scenes written");
    let load = || load_gltf(&paths[0]).unwrap_or_else(|e| panic!("{e}"));
    // The reference: decoded and mipped, no cache involved.
    cache::set_cache_dir(None);
    let reference = load();
    let (want, want_linear) = (texels(&reference), linear_mips(&reference));
    assert!(!want.is_empty() && !want_linear.is_empty());

    let folder = dir.join("cache");
    cache::set_cache_dir(Some(folder.clone()));
    let s0 = cache::stats();
    let first = load();
    let first_linear = linear_mips(&first);
    let s1 = cache::stats();
    assert_eq!(s1.hits, s0.hits, "an empty cache hit: {s1:?}");
    assert!(s1.written > s0.written && s1.misses - s0.misses == s1.written - s0.written, "{s0:?} -> {s1:?}");
    assert_eq!(cache_files(&folder).len() as u64, s1.written - s0.written, "one file per entry, no temporary left");
    assert_eq!((texels(&first), first_linear), (want.clone(), want_linear.clone()));

    let second = load();
    let second_linear = linear_mips(&second);
    let s2 = cache::stats();
    assert_eq!(s2.hits - s1.hits, s1.written - s0.written, "every entry written is read back: {s1:?} -> {s2:?}");
    assert_eq!((s2.misses, s2.written, s2.rejected), (s1.misses, s1.written, s1.rejected), "{s2:?}");
    assert_eq!(texels(&second), want, "cached texels differ from decoded ones");
    assert_eq!(second_linear, want_linear, "cached linear mips differ");

    // Damage every file: truncated, a flipped texel byte, garbage, empty.
    let files = cache_files(&folder);
    for (k, f) in files.iter().enumerate() {
        let mut bytes = std::fs::read(f).unwrap();
        match k % 4 {
            0 => bytes.truncate(bytes.len() / 2),
            1 => bytes[30] ^= 0x40,
            2 => bytes = b"not a texture cache file".to_vec(),
            _ => bytes.clear(),
        }
        std::fs::write(f, bytes).unwrap();
    }
    let third = load();
    let third_linear = linear_mips(&third);
    let s3 = cache::stats();
    assert_eq!(s3.rejected - s2.rejected, files.len() as u64, "{s3:?}");
    assert_eq!(s3.hits, s2.hits, "a damaged file was used: {s3:?}");
    assert_eq!((texels(&third), third_linear), (want.clone(), want_linear.clone()));
    // Remade: the next load hits again.
    let _ = linear_mips(&load());
    let s4 = cache::stats();
    assert_eq!(s4.hits - s3.hits, files.len() as u64, "{s4:?}");

    // The command line: --texture-cache DIR fills DIR; none writes nothing, not even in
    // the default folder.
    let cli_cache = dir.join("cli-cache");
    let xdg = dir.join("xdg");
    let png = dir.join("f.png");
    let out = kagami()
        .args(["render", paths[0].to_str().unwrap(), "--size", "32x32", "--validation", "--out", png.to_str().unwrap(), "--texture-cache", cli_cache.to_str().unwrap()])
        .env("XDG_CACHE_HOME", &xdg)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!cache_files(&cli_cache).is_empty(), "--texture-cache DIR wrote nothing there");
    assert!(!xdg.join("kagami/textures").exists(), "the default folder was used as well");
    let out = kagami()
        .args(["render", paths[0].to_str().unwrap(), "--size", "32x32", "--validation", "--out", png.to_str().unwrap(), "--texture-cache", "none"])
        .env("XDG_CACHE_HOME", &xdg)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!xdg.join("kagami/textures").exists(), "--texture-cache none wrote a cache");
}
