//! `kagami render` and `kagami devices`.

use super::args::{DevicesArgs, RenderArgs};
use super::{with_context, Failure};
use crate::render::{self, ColorMode, FrameSettings};
use crate::scene::{self, Scene, Texture, TextureUsage};
use crate::vk::ColorFormat;
use std::sync::Arc;
use std::time::Instant;

/// Builds the scene that `args` describe, overrides applied.
pub fn build_scene(args: &RenderArgs) -> Result<Scene, Failure> {
    let name = args.scene.as_deref().unwrap_or("spheres");
    let mut scene = scene::builtin::by_name(name)?;
    if !args.lights.is_empty() {
        scene.lights = args.lights.clone();
    }
    if let Some(a) = args.ambient {
        scene.ambient = a;
    }
    if let Some(c) = args.camera {
        scene.camera.eye = c.eye;
        scene.camera.target = c.target;
        if let Some(up) = c.up {
            scene.camera.up = up;
        }
    }
    if let Some(f) = args.fov {
        if !(f > 0.0 && f < 180.0) {
            return Err(Failure::bad_input(format!("--fov {f} is outside (0, 180) degrees")));
        }
        scene.camera.fov_y_deg = f;
    }
    if args.albedo.is_some() || args.metallic.is_some() || args.smoothness.is_some() {
        // An overridden channel is a constant: the material's texture for it is dropped and
        // the factor carries the value (the shared default texture is white / one).
        let white = Arc::new(Texture::solid("override white", TextureUsage::Data, [255, 0, 0, 255]));
        for m in &mut scene.materials {
            if let Some(a) = args.albedo {
                m.albedo = None;
                m.albedo_factor = [a.x, a.y, a.z, 1.0];
            }
            if args.metallic.is_some() || args.smoothness.is_some() {
                m.metallic_smooth = Some(white.clone());
                m.metallic_factor = args.metallic.unwrap_or(0.0);
                m.smoothness_factor = args.smoothness.unwrap_or(0.0);
            }
        }
    }
    Ok(scene)
}

pub fn run(args: &RenderArgs) -> Result<(), Failure> {
    let t_start = Instant::now();
    let scene = build_scene(args)?;
    let color = args.color.unwrap_or(match args.shading {
        crate::brdf::ShadingModel::Standard => ColorMode::Linear,
        _ => ColorMode::Book,
    });
    let target = args.target.unwrap_or(if args.exr.is_some() { ColorFormat::Rgba32f } else { ColorFormat::Rgba16f });
    let settings = FrameSettings { shading: args.shading, color, width: args.size.0, height: args.size.1, target };
    with_context(&args.device, |ctx| {
        let (frame, stats) = render::render_offscreen(ctx, &scene, &settings)?;
        let t_encode = Instant::now();
        crate::output::write_png(&args.out, &frame, color)?;
        if let Some(exr) = &args.exr {
            crate::output::write_exr(exr, &frame)?;
        }
        let encode_ms = render::ms(t_encode, Instant::now());
        if args.stats {
            println!("device:    {} ({}, {})", ctx.device.info.name, ctx.device.info.kind, ctx.device_reason);
            println!("frame:     {}x{} {:?} shading, {:?} colour, {:?} target", settings.width, settings.height, settings.shading, color, target);
            println!("instance:  {:8.2} ms", ctx.instance_ms);
            println!("device:    {:8.2} ms", ctx.device_ms);
            println!("pipelines: {:8.2} ms  built: {}", stats.pipelines_ms, stats.pipelines_built.join(", "));
            println!(
                "upload:    {:8.2} ms  {} textures ({} bytes), {} mesh bytes, {} triangles",
                stats.upload_ms, stats.upload.textures, stats.upload.texture_bytes, stats.upload.mesh_bytes, stats.upload.triangles
            );
            match stats.gpu_draw_ms {
                Some(g) => println!("draw:      {:8.2} ms  (GPU {g:.3} ms from timestamps)", stats.draw_ms),
                None => println!("draw:      {:8.2} ms", stats.draw_ms),
            }
            println!("readback:  {:8.2} ms", stats.readback_ms);
            println!("encode:    {encode_ms:8.2} ms");
            println!("total:     {:8.2} ms", render::ms(t_start, Instant::now()));
        }
        Ok(())
    })
}

pub fn devices(args: &DevicesArgs) -> Result<(), Failure> {
    let instance = crate::vk::Instance::new(&Default::default())?;
    let devices = crate::vk::device::enumerate(&instance)?;
    for (_, d) in &devices {
        let usable = match &d.unsuitable {
            None => "usable".to_string(),
            Some(r) => format!("not usable: {r}"),
        };
        println!("{}: {} [{}] Vulkan {} driver {} ({usable})", d.index, d.name, d.kind_name(), d.api_string(), d.driver.trim());
    }
    match crate::vk::device::choose(&devices, args.device.0) {
        Ok((i, why)) => println!("--device {:?} picks {}: {} ({why})", args.device.0, i, devices[i].1.name),
        Err(e) => return Err(Failure::from(e)),
    }
    Ok(())
}
