//! Which Vulkan drivers the loader opens. On a machine with no GPU device node (a CI
//! runner, a container without a GPU), no hardware driver can make a device, yet the
//! loader opens every installed one when an instance is made: with Mesa's four drivers
//! that is 12-20 ms of a 75-130 ms lavapipe render. There, and for `--device cpu`, kagami
//! points the loader at lavapipe's manifests alone (VK_DRIVER_FILES) before the first
//! instance. A loader configured through its own environment is left as it is.
//! (VK_LUNARG_direct_driver_loading would do this per instance, but Debian 12's loader,
//! 1.3.239, does not offer it.)

use super::DeviceChoice;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The /dev entries through which a GPU's Vulkan driver reaches its hardware: DRM (Mesa's
/// drivers, virtio-gpu), NVIDIA's, WSL's, Arm Mali's and Qualcomm's kernel drivers.
pub const GPU_DEVICE_NODES: [&str; 5] = ["dri", "nvidia", "dxg", "mali", "kgsl"];

/// The loader's environment variables: when one is set, the user decides the drivers.
const LOADER_DRIVER_VARIABLES: [&str; 5] = ["VK_DRIVER_FILES", "VK_ICD_FILENAMES", "VK_ADD_DRIVER_FILES", "VK_LOADER_DRIVERS_SELECT", "VK_LOADER_DRIVERS_DISABLE"];

/// The file name of Mesa's lavapipe in its manifests' library_path.
const LAVAPIPE_LIBRARY: &str = "libvulkan_lvp.so";

static LIMITED: AtomicBool = AtomicBool::new(false);

/// Whether `limit_to_cpu_driver` pointed the loader at lavapipe alone.
pub fn limited() -> bool {
    LIMITED.load(Ordering::Relaxed)
}

/// Whether `dev` holds a GPU device node: a non-empty `dri` folder, or an entry whose name
/// starts with one of the other GPU_DEVICE_NODES. An unreadable `dev` counts as having one.
pub fn has_gpu_device_node(dev: &Path) -> bool {
    let Ok(entries) = std::fs::read_dir(dev) else { return true };
    entries.flatten().any(|e| {
        let name = e.file_name().to_string_lossy().into_owned();
        match name.as_str() {
            "dri" => std::fs::read_dir(e.path()).map_or(true, |mut d| d.next().is_some()),
            _ => GPU_DEVICE_NODES[1..].iter().any(|n| name.starts_with(n)),
        }
    })
}

/// The folders the Linux loader reads driver manifests from, in its order.
fn manifest_folders() -> Vec<PathBuf> {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty());
    let home = var("HOME").map(PathBuf::from);
    let mut folders = Vec::new();
    if let Some(c) = var("XDG_CONFIG_HOME").map(PathBuf::from).or_else(|| home.as_ref().map(|h| h.join(".config"))) {
        folders.push(c);
    }
    folders.extend(std::env::split_paths(&var("XDG_CONFIG_DIRS").unwrap_or_else(|| "/etc/xdg".into())));
    folders.push(PathBuf::from("/etc"));
    if let Some(d) = var("XDG_DATA_HOME").map(PathBuf::from).or_else(|| home.as_ref().map(|h| h.join(".local/share"))) {
        folders.push(d);
    }
    folders.extend(std::env::split_paths(&var("XDG_DATA_DIRS").unwrap_or_else(|| "/usr/local/share:/usr/share".into())));
    folders.into_iter().map(|f| f.join("vulkan/icd.d")).collect()
}

/// The manifests (every architecture's: the loader skips the ones it cannot load) whose
/// library is lavapipe, found in `folders`.
pub fn lavapipe_manifests(folders: &[PathBuf]) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for folder in folders {
        let Ok(entries) = std::fs::read_dir(folder) else { continue };
        let mut paths: Vec<PathBuf> = entries.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "json")).collect();
        paths.sort();
        for path in paths {
            let Ok(text) = std::fs::read_to_string(&path) else { continue };
            let Ok(json) = serde_json::from_str::<serde_json::Value>(&text) else { continue };
            let library = json.get("ICD").and_then(|i| i.get("library_path")).and_then(|l| l.as_str());
            if library.is_some_and(|l| Path::new(l).file_name().is_some_and(|f| f == LAVAPIPE_LIBRARY)) && !found.contains(&path) {
                found.push(path);
            }
        }
    }
    found
}

/// For `--device cpu`, and for `--device auto` on a machine without a GPU device node:
/// points the loader at lavapipe's manifests alone, unless the loader's own environment
/// already says which drivers to use or no lavapipe manifest is found.
///
/// Must be called before the process starts a thread (it sets an environment variable);
/// `cli::main` calls it first.
pub fn limit_to_cpu_driver(choice: DeviceChoice) {
    if !cfg!(target_os = "linux") || LOADER_DRIVER_VARIABLES.iter().any(|v| std::env::var_os(v).is_some()) {
        return;
    }
    let wanted = match choice {
        DeviceChoice::Cpu => true,
        DeviceChoice::Auto => !has_gpu_device_node(Path::new("/dev")),
        DeviceChoice::Gpu | DeviceChoice::Index(_) => false,
    };
    let manifests = if wanted { lavapipe_manifests(&manifest_folders()) } else { Vec::new() };
    let Ok(joined) = std::env::join_paths(&manifests) else { return };
    if manifests.is_empty() {
        return;
    }
    // Sound: no other thread exists yet (see above), so nothing reads the environment
    // while it changes.
    std::env::set_var("VK_DRIVER_FILES", joined);
    LIMITED.store(true, Ordering::Relaxed);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        crate::testdata::scratch_dir(&format!("drivers-{name}"))
    }

    #[test]
    fn gpu_device_nodes_are_told_apart() {
        let dev = scratch("dev");
        std::fs::write(dev.join("null"), b"").unwrap();
        std::fs::create_dir(dev.join("dri")).unwrap();
        assert!(!has_gpu_device_node(&dev), "an empty dri folder and /dev/null are no GPU");
        std::fs::write(dev.join("dri").join("renderD128"), b"").unwrap();
        assert!(has_gpu_device_node(&dev), "a render node is");
        let dev2 = scratch("dev2");
        std::fs::write(dev2.join("nvidia0"), b"").unwrap();
        assert!(has_gpu_device_node(&dev2), "an NVIDIA node is");
        assert!(has_gpu_device_node(&dev2.join("missing")), "an unreadable /dev counts as a GPU");
    }

    #[test]
    fn lavapipe_manifests_are_found_by_their_library() {
        let a = scratch("icd-a");
        let b = scratch("icd-b");
        let icd = |lib: &str| format!(r#"{{"file_format_version": "1.0.0", "ICD": {{"library_path": "{lib}", "api_version": "1.3.230"}}}}"#);
        std::fs::write(a.join("lvp_icd.x86_64.json"), icd("/usr/lib/x86_64-linux-gnu/libvulkan_lvp.so")).unwrap();
        std::fs::write(a.join("radeon_icd.x86_64.json"), icd("/usr/lib/x86_64-linux-gnu/libvulkan_radeon.so")).unwrap();
        std::fs::write(a.join("broken.json"), b"{ not json").unwrap();
        std::fs::write(b.join("lvp_icd.i686.json"), icd("/usr/lib/i386-linux-gnu/libvulkan_lvp.so")).unwrap();
        std::fs::write(b.join("notes.txt"), icd("libvulkan_lvp.so")).unwrap();
        let found = lavapipe_manifests(&[a.clone(), b.clone(), a.join("missing")]);
        assert_eq!(found, vec![a.join("lvp_icd.x86_64.json"), b.join("lvp_icd.i686.json")]);
        assert!(lavapipe_manifests(&[b.join("missing")]).is_empty());
    }
}
