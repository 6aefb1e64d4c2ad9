//! The commands that render nothing: `devices` (every Vulkan device and the one
//! `--device` picks) and `convert` (material textures repacked between workflows);
//! `inspect` (what a model file holds) is in inspect.rs.

use super::args::{ConvertArgs, DevicesArgs};
use super::render::print_warnings;
use super::Failure;
use crate::scene;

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

pub fn convert(args: &ConvertArgs) -> Result<(), Failure> {
    use scene::convert::Workflow;
    let from: Workflow = args.from.parse().map_err(|e: scene::Error| Failure::bad_input(format!("--from: {e}")))?;
    let to: Workflow = args.to.parse().map_err(|e: scene::Error| Failure::bad_input(format!("--to: {e}")))?;
    let warnings = scene::convert::convert(&args.inputs, from, to, &args.outputs)?;
    print_warnings(&warnings);
    for o in &args.outputs {
        println!("wrote {}", o.display());
    }
    Ok(())
}
