//! The commands that render nothing: `devices` (every Vulkan device and the one
//! `--device` picks), `inspect` (what a model file holds) and `convert` (material
//! textures repacked between workflows).

use super::args::{ConvertArgs, DevicesArgs, InspectArgs};
use super::render::print_warnings;
use super::Failure;
use crate::scene::{self, Texture};
use std::sync::Arc;

pub fn devices(args: &DevicesArgs) -> Result<(), Failure> {
    let instance = crate::vk::Instance::new(&Default::default())?;
    let devices = crate::vk::device::enumerate(&instance)?;
    for (_, d) in &devices {
        let usable = match &d.unsuitable {
            None => "usable".to_string(),
            Some(r) => format!("not usable: {r}"),
        };
        let msaa: Vec<String> = d.sample_counts().iter().map(u32::to_string).collect();
        println!("{}: {} [{}] Vulkan {} driver {} ({usable}; MSAA {})", d.index, d.name, d.kind_name(), d.api_string(), d.driver.trim(), msaa.join(", "));
    }
    match crate::vk::device::choose(&devices, args.device.0) {
        Ok((i, why)) => println!("--device {} picks {}: {} ({why})", args.device.0, i, devices[i].1.name),
        Err(e) => return Err(Failure::from(e)),
    }
    if !crate::vk::drivers::has_gpu_device_node(std::path::Path::new("/dev")) {
        println!(
            "no GPU device node in /dev ({}): the rendering commands give the Vulkan loader lavapipe alone with --device auto (as with --device cpu), unless VK_DRIVER_FILES or another loader variable is set",
            crate::vk::drivers::GPU_DEVICE_NODES.join(", ")
        );
    }
    Ok(())
}

pub fn inspect(args: &InspectArgs) -> Result<(), Failure> {
    let loaded = scene::load::load_model(&args.file)?;
    let s = &loaded.scene;
    let used = s.instances.iter().map(|i| i.material).collect::<std::collections::BTreeSet<_>>().len();
    println!("{}: {} meshes, {used} materials, {} instances", args.file.display(), s.meshes.len(), s.instances.len());
    for (i, m) in s.meshes.iter().enumerate() {
        println!("  mesh {i} '{}': {} vertices, {} triangles", m.name, m.vertices.len(), m.indices.len() / 3);
    }
    let used: std::collections::BTreeSet<usize> = s.instances.iter().map(|i| i.material).collect();
    let tex = |i: usize, slot: &str, t: &Option<Arc<Texture>>| match t {
        Some(t) => format!("{} ({}x{} {:?}, {} mips)", t.name, t.width, t.height, t.format, t.levels.len()),
        None => match loaded.missing_textures.iter().find(|(m, sl, _)| *m == i && *sl == slot) {
            Some((_, _, name)) => format!("MISSING '{name}' (not found or unreadable; the renderer's default)"),
            None => "none (the renderer's default)".to_string(),
        },
    };
    for (i, m) in s.materials.iter().enumerate() {
        // A material no instance uses (a loader's fallback) says nothing about the file.
        if !used.contains(&i) {
            continue;
        }
        println!("  material {i} '{}':", m.name);
        println!("    albedo:          {}", tex(i, "albedo", &m.albedo));
        println!("    normal:          {}", tex(i, "normal", &m.normal));
        println!("    metallic-smooth: {}", tex(i, "metallic-smooth", &m.metallic_smooth));
    }
    if let Some((lo, hi)) = scene::load::bounds(s) {
        println!("  bounds: min {lo:?} max {hi:?} (kagami's right-handed world)");
    }
    print_warnings(&loaded.warnings);
    Ok(())
}

pub fn convert(args: &ConvertArgs) -> Result<(), Failure> {
    use scene::convert::Workflow;
    let from: Workflow = args.from.parse().map_err(|e: scene::Error| Failure::bad_input(format!("--from: {e}")))?;
    let to: Workflow = args.to.parse().map_err(|e: scene::Error| Failure::bad_input(format!("--to: {e}")))?;
    scene::convert::convert(&args.inputs, from, to, &args.outputs)?;
    for o in &args.outputs {
        println!("wrote {}", o.display());
    }
    Ok(())
}
