//! `kagami render` and `kagami devices`.

use super::args::{ConvertArgs, DevicesArgs, InspectArgs, RenderArgs};
use super::{with_context, Failure};
use crate::render::{self, ColorMode, FrameSettings, RenderPath};
use crate::scene::{self, Scene, Texture, TextureUsage};
use crate::vk::ColorFormat;
use std::sync::Arc;
use std::time::Instant;

/// Prints loader warnings, each once.
pub fn print_warnings(warnings: &[String]) {
    for w in warnings {
        eprintln!("kagami: warning: {w}");
    }
}

/// A built-in scene by name, else a model file, with the file's camera `camera_index`.
pub fn load_scene_with_camera(name: &str, camera_index: Option<usize>) -> Result<Scene, Failure> {
    if scene::builtin::NAMES.contains(&name) || std::path::Path::new(name).extension().is_none() {
        if camera_index.is_some() {
            return Err(Failure::bad_input(format!("--camera-index: '{name}' is not a glTF file")));
        }
        return load_scene(name);
    }
    let path = std::path::Path::new(name);
    let loaded = scene::load::load_model(path)?;
    print_warnings(&loaded.warnings);
    let mut scene = loaded.scene;
    if let Some(i) = camera_index {
        let cam = loaded.cameras.get(i).ok_or_else(|| {
            Failure::bad_input(format!("{}: --camera-index {i}, but the file has {} camera(s)", path.display(), loaded.cameras.len()))
        })?;
        scene.camera = *cam;
    }
    Ok(scene)
}

/// A built-in scene by name, else a model file.
pub fn load_scene(name: &str) -> Result<Scene, Failure> {
    if scene::builtin::NAMES.contains(&name) {
        return Ok(scene::builtin::by_name(name)?);
    }
    let path = std::path::Path::new(name);
    if path.extension().is_none() && !path.exists() {
        // Neither a built-in name nor a file: say both.
        return Ok(scene::builtin::by_name(name)?);
    }
    let loaded = scene::load::load_model(path)?;
    print_warnings(&loaded.warnings);
    Ok(loaded.scene)
}

/// What the render arguments resolve to, presets and defaults applied.
pub struct Resolved {
    pub scene: Scene,
    pub settings: FrameSettings,
}

/// Builds the scene and frame settings that `args` describe: explicit flags win over
/// the preset, the preset over the defaults.
pub fn resolve(args: &RenderArgs) -> Result<Resolved, Failure> {
    let scene = build_scene(args)?;
    let shading = args.shading.or(args.preset.map(|p| p.shading())).unwrap_or(crate::brdf::ShadingModel::Standard);
    let color = args.color.unwrap_or(match (args.preset, shading) {
        (Some(_), _) => ColorMode::Book,
        (None, m) if m.is_gltf() => ColorMode::Linear,
        (None, _) => ColorMode::Book,
    });
    let (width, height) = args.size.unwrap_or(scene::presets::BOOK_SIZE);
    let target = args.target.unwrap_or(if args.exr.is_some() { ColorFormat::Rgba32f } else { ColorFormat::Rgba16f });
    let samples = args.msaa.unwrap_or(1);
    if args.path == RenderPath::Compute && samples > 1 {
        return Err(Failure::bad_input(format!(
            "--path compute shades one sample per pixel and cannot be combined with --msaa {samples}: use --path forward --msaa {samples}, or --path compute without --msaa"
        )));
    }
    Ok(Resolved { scene, settings: FrameSettings { shading, color, width, height, target, specialize: !args.no_specialize, samples, path: args.path, precision: args.precision } })
}

/// Builds the scene that `args` describe, preset and overrides applied.
pub fn build_scene(args: &RenderArgs) -> Result<Scene, Failure> {
    let name = args.scene.as_deref().unwrap_or("spheres");
    let mut scene = load_scene_with_camera(name, args.camera_index)?;
    if let Some(p) = args.preset {
        if let Some(note) = p.apply(&mut scene) {
            eprintln!("kagami: note: {note}");
        }
    }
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
    if let Some(k) = args.tessellation {
        retessellate(&mut scene, name, k)?;
    }
    // A hand-placed eye: near and far from the scene's bounds as seen from it.
    if args.camera.is_some() {
        if let Some((near, far)) = scene::load::fit_near_far(&scene, &scene.camera) {
            scene.camera.near = near;
            scene.camera.far = far;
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

/// Swaps the spheres of a built-in scene for ones with `k` segments and `k / 2` rings.
fn retessellate(scene: &mut Scene, name: &str, k: u32) -> Result<(), Failure> {
    let rings = k / 2;
    match name {
        "spheres" => scene.meshes[0] = scene::builtin::spheres_with(k, rings).meshes.swap_remove(0),
        // The analytic probe is a unit sphere.
        "sphere" => scene.meshes[0] = scene::builtin::uv_sphere("sphere", 1.0, k, rings),
        _ => return Err(Failure::bad_input(format!("--tessellation applies to the built-in scenes spheres and sphere, not '{name}'"))),
    }
    Ok(())
}

pub fn run(args: &RenderArgs) -> Result<(), Failure> {
    let t_start = Instant::now();
    let Resolved { scene, settings } = resolve(args)?;
    let (color, target) = (settings.color, settings.target);
    if settings.path == RenderPath::Compute {
        for m in scene.materials.iter().filter(|m| m.alpha_mode == scene::AlphaMode::Blend) {
            eprintln!("kagami: warning: material '{}': alphaMode BLEND is drawn opaque on --path compute (its G-buffer holds one surface per pixel); use --path forward", m.name);
        }
        for m in scene.materials.iter().filter(|m| m.has_sheen()) {
            eprintln!("kagami: warning: material '{}': KHR_materials_sheen is shaded on the forward path only; --path compute draws the base alone", m.name);
        }
        for m in scene.materials.iter().filter(|m| m.has_clearcoat()) {
            eprintln!("kagami: warning: material '{}': KHR_materials_clearcoat is shaded on the forward path only; --path compute draws the base alone", m.name);
        }
        for m in scene.materials.iter().filter(|m| m.has_dielectric_params()) {
            eprintln!("kagami: warning: material '{}': KHR_materials_ior/_specular are shaded on the forward path only; --path compute uses IOR 1.5", m.name);
        }
    }
    with_context(&args.device, |ctx| {
        let (frame, stats) = render::render_offscreen(ctx, &scene, &settings)?;
        print_warnings(&stats.upload.warnings);
        let t_encode = Instant::now();
        crate::output::write_png(&args.out, &frame, color)?;
        if let Some(exr) = &args.exr {
            crate::output::write_exr(exr, &frame)?;
        }
        let encode_ms = render::ms(t_encode, Instant::now());
        if args.stats {
            println!("device:    {} ({}, {})", ctx.device.info.name, ctx.device.info.kind, ctx.device_reason);
            println!("frame:     {}x{} {:?} shading, {:?} colour, {:?} target", settings.width, settings.height, settings.shading, color, target);
            println!("path:      {}", path_description(settings.path));
            println!("instance:  {:8.2} ms", ctx.instance_ms);
            println!("device:    {:8.2} ms", ctx.device_ms);
            println!("pipelines: {:8.2} ms  built: {}", stats.pipelines_ms, stats.pipelines_built.join(", "));
            println!("           {}", super::PIPELINE_CACHE_NOTE.with(|n| n.borrow().clone()));
            println!(
                "upload:    {:8.2} ms  {} textures ({} bytes), {} mesh bytes, {} triangles",
                stats.upload_ms, stats.upload.textures, stats.upload.texture_bytes, stats.upload.mesh_bytes, stats.upload.triangles
            );
            match stats.gpu_draw_ms {
                Some(g) => println!("draw:      {:8.2} ms  (GPU {g:.3} ms from timestamps)", stats.draw_ms),
                None => println!("draw:      {:8.2} ms", stats.draw_ms),
            }
            println!("readback:  {:8.2} ms", stats.readback_ms);
            let (allocated, reserved) = stats.gpu_memory;
            println!("memory:    {allocated} bytes allocated on the device, in {reserved} bytes of memory blocks (target, textures, meshes, uniforms)");
            if settings.path == RenderPath::Compute {
                println!("           of which G-buffer: {} bytes ({} bytes per pixel)", stats.gbuffer_bytes, render::compute::GBUFFER_BYTES_PER_PIXEL);
            }
            println!("encode:    {encode_ms:8.2} ms");
            println!("total:     {:8.2} ms", render::ms(t_start, Instant::now()));
        }
        Ok(())
    })
}

/// What `--stats` says of the path's passes.
fn path_description(path: RenderPath) -> String {
    match path {
        RenderPath::Forward => "forward (one pass: mesh.frag samples the material and runs the light loop)".into(),
        RenderPath::Compute => format!(
            "compute (G-buffer pass: gbuffer.frag into {} RGBA32F targets, {} bytes per pixel; then the light loop in a compute pass, shade.glsl, {g}x{g} workgroups)",
            render::gpu::GBUFFER_TARGETS,
            render::compute::GBUFFER_BYTES_PER_PIXEL,
            g = render::gpu::SHADE_GROUP_SIZE
        ),
    }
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

pub fn inspect(args: &InspectArgs) -> Result<(), Failure> {
    let loaded = scene::load::load_model(&args.file)?;
    let s = &loaded.scene;
    println!("{}: {} meshes, {} materials, {} instances", args.file.display(), s.meshes.len(), s.materials.len(), s.instances.len());
    for (i, m) in s.meshes.iter().enumerate() {
        println!("  mesh {i} '{}': {} vertices, {} triangles", m.name, m.vertices.len(), m.indices.len() / 3);
    }
    let tex = |t: &Option<Arc<Texture>>| match t {
        Some(t) => format!("{} ({}x{} {:?}, {} mips)", t.name, t.width, t.height, t.format, t.levels.len()),
        None => "missing (default)".to_string(),
    };
    for (i, m) in s.materials.iter().enumerate() {
        println!("  material {i} '{}':", m.name);
        println!("    albedo:          {}", tex(&m.albedo));
        println!("    normal:          {}", tex(&m.normal));
        println!("    metallic-smooth: {}", tex(&m.metallic_smooth));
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
