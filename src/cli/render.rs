//! `kagami render` and `kagami devices`.

use super::args::RenderArgs;
use super::{with_context, Failure};
use crate::render::{self, gpu::MAX_LIGHTS, FrameSettings, RenderPath};
use crate::scene::{self, Scene};
use crate::vk::ColorFormat;
use std::time::Instant;

/// Reports loader warnings (each printed once per process; see `diag`).
pub fn print_warnings(warnings: &[String]) {
    crate::diag::warn_all(warnings);
}

/// A scene by name: a built-in scene (`spheres`, `sphere`), else a model file, with the
/// file's camera `camera_index` when given and a glTF file's scene and pose (`opts`).
/// The loader's warnings are returned, not printed, so that a caller loading a file
/// twice (`view`) can print them once. Used by `render`, `bench`, `golden`, `batch`,
/// `report` and `view`.
pub fn load_scene_with(name: &str, camera_index: Option<usize>, opts: &scene::gltf::LoadOptions) -> Result<(Scene, Vec<String>), Failure> {
    let path = std::path::Path::new(name);
    let builtin = scene::builtin::NAMES.contains(&name) || (path.extension().is_none() && !path.exists());
    if builtin {
        if camera_index.is_some() {
            return Err(Failure::bad_input(format!("--camera-index: '{name}' is not a glTF file")));
        }
        if *opts != scene::gltf::LoadOptions::default() {
            return Err(Failure::bad_input(format!("--scene, --variant, --time and --animation: '{name}' is a built-in scene, not a glTF file")));
        }
        // An unknown name without an extension: the error names the built-in scenes.
        return Ok((scene::builtin::by_name(name)?, Vec::new()));
    }
    if path.is_dir() {
        return Err(Failure::bad_input(format!("{name} is a folder, not a model file (kagami reads .tkm, .gltf and .glb)")));
    }
    let loaded = scene::load::load_model_with(path, opts)?;
    let mut scene = loaded.scene;
    if let Some(i) = camera_index {
        let cam = loaded.cameras.get(i).ok_or_else(|| {
            Failure::bad_input(format!("{}: --camera-index {i}, but the file has {} camera(s)", path.display(), loaded.cameras.len()))
        })?;
        scene.camera = *cam;
    }
    Ok((scene, loaded.warnings))
}

/// `load_scene` with a glTF file's scene and pose and the preset applied (its note
/// printed), as `render` and `view` start from.
pub fn load_with_preset_and(name: &str, camera_index: Option<usize>, preset: Option<scene::presets::Preset>, opts: &scene::gltf::LoadOptions) -> Result<(Scene, Vec<String>), Failure> {
    let (mut scene, warnings) = load_scene_with(name, camera_index, opts)?;
    if let Some(p) = preset {
        if let Some(note) = p.apply(&mut scene) {
            eprintln!("kagami: note: {note}");
        }
    }
    Ok((scene, warnings))
}

pub use crate::output::default_color;
pub use super::environment::{apply_env, split_env_sun};

/// What the render arguments resolve to, presets and defaults applied.
pub struct Resolved {
    pub scene: Scene,
    pub settings: FrameSettings,
    /// Milliseconds the scene took to build (files read, decoded, posed): `--stats`' load.
    pub load_ms: f64,
}

/// Builds the scene and frame settings that `args` describe: explicit flags win over
/// the preset, the preset over the defaults.
pub fn resolve(args: &RenderArgs) -> Result<Resolved, Failure> {
    super::path::check_args(args)?;
    let t_load = Instant::now();
    let scene = build_scene(args)?;
    let load_ms = render::ms(t_load, Instant::now());
    let shading = args.shading.or(args.preset.map(|p| p.shading())).unwrap_or_else(|| scene::presets::default_shading(args.scene.as_deref().unwrap_or("")));
    let color = args.color.unwrap_or(default_color(args.preset.is_some(), shading));
    let (width, height) = args.size.unwrap_or(scene::presets::BOOK_SIZE);
    let target = args.target.unwrap_or(if args.exr.is_some() { ColorFormat::Rgba32f } else { ColorFormat::Rgba16f });
    let samples = args.msaa.unwrap_or(1);
    if args.path.is_compute() && samples > 1 {
        let p = args.path.name();
        return Err(Failure::bad_input(format!(
            "--path {p} shades one sample per pixel and cannot be combined with --msaa {samples}: use --path forward --msaa {samples}, or --path {p} without --msaa"
        )));
    }
    let mut scene = scene;
    let (ibl, reference_samples) = apply_env(&args.env, args.preset, args.scene.as_deref().unwrap_or("spheres"), &mut scene)?;
    // The path tracer samples the environment at its full range, sun and all.
    if args.trace.integrator == super::args::Integrator::Raster {
        split_env_sun(&args.env, shading, ibl, &mut scene)?;
    }
    let background = args.env.background.unwrap_or(if scene.environment.is_some() { render::Background::Env } else { render::Background::Transparent });
    if matches!(background, render::Background::Env | render::Background::Blur) && scene.environment.is_none() {
        return Err(Failure::bad_input("--background env and blur draw the environment, but there is none (--env none, or a scene without a default one): give --env".to_string()));
    }
    let mut ibl_params = render::ibl::IblParams::default();
    if let Some(n) = args.env.ibl_size {
        ibl_params.size = n;
    }
    if let Some(n) = args.env.ibl_levels {
        ibl_params.levels = n;
    }
    if let Some(n) = args.env.ibl_samples {
        ibl_params.samples = n;
    }
    Ok(Resolved {
        scene,
        load_ms,
        settings: FrameSettings {
            specialize: !args.no_specialize,
            lean_shaders: !args.full_shaders,
            texture_levels: args.texture_levels,
            samples,
            path: args.path,
            clusters: args.clusters,
            precision: args.precision,
            ibl,
            multiscatter: args.env.multiscatter,
            shadows: args.env.shadow_settings(shading),
            ao: args.env.ao_settings(shading),
            background,
            ibl_params,
            reference_samples: reference_samples.unwrap_or(render::DEFAULT_REFERENCE_SAMPLES),
            ..FrameSettings::new(shading, color, width, height, target)
        },
    })
}

/// Builds the scene that `args` describe, preset and overrides applied.
pub fn build_scene(args: &RenderArgs) -> Result<Scene, Failure> {
    let name = args.scene.as_deref().unwrap_or("spheres");
    let opts = scene::gltf::LoadOptions { scene: args.gltf_scene, variant: args.variant.clone(), pose: scene::gltf::PoseOptions { time: args.time, animation: args.animation.clone().unwrap_or_default() }, animate: args.skinning == super::args::Skinning::Gpu };
    if args.animation.is_some() && args.time.is_none() {
        return Err(Failure::bad_input("--animation picks what --time plays: give --time SECONDS too"));
    }
    if opts.animate && args.time.is_none() {
        return Err(Failure::bad_input("--skinning gpu poses what --time plays: give --time SECONDS too"));
    }
    let (mut scene, warnings) = load_with_preset_and(name, args.camera_index, args.preset, &opts)?;
    print_warnings(&warnings);
    if let (true, Some(t)) = (scene.animation.is_some(), args.time) {
        scene.play(t).map_err(|e| Failure::bad_input(e.to_string()))?;
    }
    if args.lights.len() > MAX_LIGHTS {
        return Err(Failure::bad_input(format!("{} --light flags: kagami draws at most {MAX_LIGHTS} lights", args.lights.len())));
    }
    if !args.lights.is_empty() {
        scene.lights = args.lights.clone();
    }
    if let Some(a) = args.ambient {
        scene.ambient = a;
    }
    if let Some(n) = args.point_lights {
        let bounds = crate::scene::load::bounds(&scene).ok_or_else(|| Failure::bad_input(format!("--point-lights: scene {name} has no geometry to place lights in")))?;
        scene.lights.retain(|l| !l.is_punctual());
        scene.lights.extend(render::bench::random_point_lights(n as usize, args.seed.unwrap_or(1), bounds));
    }
    place_camera(&mut scene, args.camera, args.look_at, args.orbit)?;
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
        scene.camera.fov_y_deg = f;
    }
    if args.albedo.is_some() || args.metallic.is_some() || args.smoothness.is_some() {
        // An overridden channel is a constant: the material's texture for it is dropped and
        // the factor carries the value.
        for m in &mut scene.materials {
            if let Some(a) = args.albedo {
                m.albedo = None;
                m.albedo_factor = [a.x, a.y, a.z, 1.0];
            }
            if args.metallic.is_some() || args.smoothness.is_some() {
                m.metallic_smooth = None;
                m.metallic_factor = args.metallic.unwrap_or(0.0);
                m.smoothness_factor = args.smoothness.unwrap_or(0.0);
            }
        }
    }
    Ok(scene)
}

/// Applies the camera flags `render` and `view` share: `--camera`, then `--look-at`
/// (the eye keeps its offset from the target), then `--orbit` about the target; the
/// depth range follows an orbit so that the scene's bounding sphere stays inside it.
pub fn place_camera(scene: &mut Scene, camera: Option<super::args::CameraArg>, look_at: Option<glam::Vec3>, orbit: Option<super::args::Orbit>) -> Result<(), Failure> {
    if let Some(c) = camera {
        scene.camera.eye = c.eye;
        scene.camera.target = c.target;
        if let Some(up) = c.up {
            scene.camera.up = up;
        }
    }
    if let Some(t) = look_at {
        scene.camera.eye += t - scene.camera.target;
        scene.camera.target = t;
    }
    if let Some(o) = orbit {
        // The Khronos render-fidelity convention: an orbit turns about +Y with +Y up,
        // whatever up the automatic framing chose (a model framed from above has up −Z,
        // and a turntable would show it on its side); an explicit `--camera up=` stays.
        if camera.and_then(|c| c.up).is_none() {
            scene.camera.up = glam::Vec3::Y;
        }
        scene.camera.eye = o.eye(scene.camera.target, scene.camera.eye);
        let (lo, hi) = scene::load::bounds(scene).unwrap_or((glam::Vec3::splat(-1.0), glam::Vec3::splat(1.0)));
        let (centre, radius) = ((lo + hi) * 0.5, (hi - lo).length() * 0.5);
        // 1% beyond the sphere so that its front and back are not clipped by rounding.
        let d = (scene.camera.eye - centre).length();
        scene.camera.near = (d - radius * 1.01).max(d * 1e-3).max(1e-4);
        scene.camera.far = d + radius * 1.01;
    }
    check_up(&scene.camera)
}

/// A camera whose up vector is zero or parallel to its view direction has no image
/// orientation (the view matrix is NaN: a black frame): refuse it.
fn check_up(c: &scene::Camera) -> Result<(), Failure> {
    let view = (c.target - c.eye).normalize_or_zero();
    let up = c.up.normalize_or_zero();
    if up == glam::Vec3::ZERO {
        return Err(Failure::bad_input("camera up vector is zero: give up=x,y,z, e.g. up=0,1,0"));
    }
    // sin of the angle between them; below 1e-3 (0.06°) the image's roll is noise.
    if view.cross(up).length() < 1e-3 {
        return Err(Failure::bad_input(format!(
            "camera up {:?} is parallel to the view direction {:?}: give another up=x,y,z (an orbit with phi 0 or 180 looks straight along +-Y: use phi in (0, 180))",
            c.up.to_array(),
            view.to_array()
        )));
    }
    Ok(())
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

/// The PNG `render` writes: `--out`, else frame.png.
pub const DEFAULT_OUT: &str = "frame.png";

/// Checks an output path before any rendering: a file name (not a folder) whose
/// extension is `ext` (the only format written there), in a folder that exists.
/// A wrong name or format is bad input (2); a missing folder an unwritable output (1).
pub fn check_output_path(path: &std::path::Path, ext: &str, flag: &str) -> Result<(), Failure> {
    let shown = path.display();
    let format = ext.to_ascii_uppercase();
    if path.as_os_str().to_string_lossy().ends_with('/') || path.is_dir() {
        return Err(Failure::bad_input(format!("{flag} {shown} is a folder: give a file name ending in .{ext}")));
    }
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase) {
        Some(e) if e == ext => {}
        Some(e) => {
            let hint = if ext == "png" { " (and EXR with --exr PATH)" } else { "" };
            return Err(Failure::bad_input(format!("{flag} {shown}: kagami writes {format} here, not .{e}: use a name ending in .{ext}{hint}")));
        }
        None => return Err(Failure::bad_input(format!("{flag} {shown} has no extension: use a name ending in .{ext} ({format})"))),
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    if !parent.is_dir() {
        return Err(Failure::other(format!("{flag} {shown}: the folder {} does not exist", parent.display())));
    }
    check_writable(path).map_err(|e| Failure::other(format!("{flag} {shown}: cannot be written ({e})")))
}

/// Whether `path` can be written, found out before any rendering by doing it: an existing
/// file is opened for appending (its bytes untouched); for a new one a file of this
/// process's own name is created beside it and removed. (Creating `path` itself raced
/// with another kagami writing the same path: its create failed with "File exists".)
fn check_writable(path: &std::path::Path) -> std::io::Result<()> {
    if path.exists() {
        return std::fs::OpenOptions::new().append(true).open(path).map(drop);
    }
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let probe = path.with_file_name(format!(".{name}.kagami-{}.probe", std::process::id()));
    std::fs::OpenOptions::new().write(true).create_new(true).open(&probe)?;
    std::fs::remove_file(&probe)
}

/// Memory a frame of `settings` needs, in bytes, device and host together: the colour
/// target (and its multisampled twin), depth, the G-buffer on the compute path, the
/// occlusion's images, and what
/// the frame is read back through (the display pass's outputs, or the readback buffer)
/// with its copies in host memory.
pub fn frame_memory_bytes(settings: &FrameSettings) -> u64 {
    let pixels = settings.width as u64 * settings.height as u64;
    let texel = match settings.target {
        ColorFormat::Rgba16f => 8,
        ColorFormat::Rgba32f => 16,
    };
    let samples = settings.samples as u64;
    let msaa_colour = if samples > 1 { texel * samples } else { 0 };
    let gbuffer = match settings.path {
        RenderPath::Forward => 0,
        // The id image (the depth is counted below).
        RenderPath::Compute => render::visbuf::VISBUF_BYTES_PER_PIXEL - 4,
        RenderPath::Gbuffer => render::compute::GBUFFER_BYTES_PER_PIXEL,
    };
    let depth = 4 * samples;
    let ao = match (settings.ao.mode.enabled(), settings.ao.resolution) {
        (false, _) => 0,
        (true, render::ao::AoResolution::Half) => render::ao::AO_HALF_BYTES_PER_PIXEL,
        (true, render::ao::AoResolution::Full) => render::ao::AO_BYTES_PER_PIXEL,
    };
    // Read through the display pass: its host-visible outputs and their copies in host
    // memory. Else the readback buffer (a texel), the f32 copy and the 8-bit rows.
    let host = match settings.outputs {
        Some(o) => 2 * render::display::host_bytes_per_pixel(o),
        None => texel + 16 + 4,
    };
    pixels * (texel + msaa_colour + depth + gbuffer + ao + host)
}

/// Above this, `render` says how much memory the frame needs before starting (1 GiB).
pub const MEMORY_NOTE_BYTES: u64 = 1 << 30;

/// The note printed before a frame that needs more than MEMORY_NOTE_BYTES.
pub fn memory_note(settings: &FrameSettings) -> Option<String> {
    let bytes = frame_memory_bytes(settings);
    (bytes > MEMORY_NOTE_BYTES).then(|| {
        format!(
            "a {}x{} frame needs about {:.1} GB of memory (device and host); on a CPU driver this takes seconds to minutes",
            settings.width,
            settings.height,
            bytes as f64 / 1e9
        )
    })
}

/// Refuses settings the device cannot draw, before any pipeline is built: an MSAA count
/// it lacks is bad input (the message lists what it has).
pub fn check_device(ctx: &render::Context, settings: &FrameSettings) -> Result<(), Failure> {
    let info = &ctx.device.info;
    if !info.supports_samples(settings.samples) {
        let counts: Vec<String> = info.sample_counts().iter().map(u32::to_string).collect();
        return Err(Failure::bad_input(format!(
            "--msaa {}: {} supports {} samples per pixel for colour and depth together (see `kagami devices`)",
            settings.samples,
            info.name,
            counts.join(", ")
        )));
    }
    Ok(())
}

pub fn run(args: &RenderArgs) -> Result<(), Failure> {
    let t_start = Instant::now();
    let out = args.out.clone().unwrap_or_else(|| DEFAULT_OUT.into());
    check_output_path(&out, "png", "--out")?;
    if let Some(exr) = &args.exr {
        check_output_path(exr, "exr", "--exr")?;
    }
    if let Some(exr) = &args.trace.noise_exr {
        check_output_path(exr, "exr", "--noise-exr")?;
    }
    // The warnings of the loading thread (the model's) and of this one (the device's,
    // the upload's, the environment's), for --strict.
    let load_warnings = std::sync::Mutex::new(Vec::new());
    // The model loads (files read, images decoded, mips made) on a thread of its own
    // while the Vulkan instance and device are made.
    let (result, warnings) = crate::diag::capture(|| std::thread::scope(|scope| {
        let mut loading = Some(scope.spawn(|| {
            let (r, w) = crate::diag::capture(|| resolve(args));
            if let Ok(mut l) = load_warnings.lock() {
                *l = w;
            }
            r.map(|mut r| {
                // The PNG's RGBA8 comes from the GPU's display pass; the linear frame only for --exr.
                r.settings.outputs = Some(render::display::Outputs { rgba8: Some(render::display::Alpha::Opaque), linear: args.exr.is_some(), half: args.exr_half });
                r
            })
        }));
        let result = with_context(&args.device, |ctx| {
            let resolved = loaded(loading.take())?;
            draw_and_write(args, ctx, resolved, &out, t_start)
        });
        match (result, loading) {
            // No device: a model that could not be loaded is still the error to report,
            // as when the model was loaded first; and a frame too large for memory says
            // so even then.
            (Err(f), Some(handle)) => {
                let resolved = loaded(Some(handle))?;
                if let Some(note) = memory_note(&resolved.settings) {
                    eprintln!("kagami: note: {note}");
                }
                Err(f)
            }
            (result, _) => result,
        }
    }));
    result?;
    let mut all = load_warnings.into_inner().unwrap_or_default();
    all.extend(warnings);
    strict_check(args.strict, &all)
}

/// `--strict`: any warning is a failure (exit 2), its messages repeated in the error.
pub fn strict_check(strict: bool, warnings: &[String]) -> Result<(), Failure> {
    if !strict || warnings.is_empty() {
        return Ok(());
    }
    Err(Failure::bad_input(format!("--strict: {} warning(s), each a failure:\n  {}", warnings.len(), warnings.join("\n  "))))
}

/// The loading thread's model and settings.
fn loaded(handle: Option<std::thread::ScopedJoinHandle<'_, Result<Resolved, Failure>>>) -> Result<Resolved, Failure> {
    match handle.map(|h| h.join()) {
        Some(Ok(r)) => r,
        Some(Err(_)) => Err(Failure::other("the model loading thread panicked")),
        None => Err(Failure::other("the model was already taken")),
    }
}

/// `render` once the model is loaded and the device made: the frame, its PNG (and EXR),
/// the statistics.
fn draw_and_write(args: &RenderArgs, ctx: &render::Context, resolved: Resolved, out: &std::path::Path, t_start: Instant) -> Result<(), Failure> {
    let Resolved { scene, settings, load_ms } = resolved;
    // A frame this large takes tens of seconds on a CPU driver: say so, and say which
    // phase it is in (nothing else on stderr moves meanwhile).
    let large = memory_note(&settings);
    let phase = |what: &str| {
        if large.is_some() && !args.quiet {
            eprintln!("kagami: {what} ({:.1} s)", t_start.elapsed().as_secs_f64());
        }
    };
    if let Some(note) = &large {
        eprintln!("kagami: note: {note}");
    }
    let (color, target) = (settings.color, settings.target);
    if settings.path.is_compute() {
        for m in scene.materials.iter().filter(|m| m.alpha_mode == scene::AlphaMode::Blend) {
            crate::diag::warn(format!("material '{}': alphaMode BLEND is drawn opaque on --path {} (it holds one surface per pixel); use --path forward", m.name, settings.path.name()));
        }
    }
    // The visibility buffer shades every KHR_materials_* layer the forward pass does; the
    // G-buffer has no room for them.
    if settings.path == RenderPath::Gbuffer {
        for m in scene.materials.iter().filter(|m| m.has_sheen()) {
            crate::diag::warn(format!("material '{}': KHR_materials_sheen is shaded on the forward and visibility-buffer paths only; --path gbuffer draws the base alone", m.name));
        }
        for m in scene.materials.iter().filter(|m| m.has_clearcoat()) {
            crate::diag::warn(format!("material '{}': KHR_materials_clearcoat is shaded on the forward and visibility-buffer paths only; --path gbuffer draws the base alone", m.name));
        }
        for m in scene.materials.iter().filter(|m| m.has_dielectric_params()) {
            crate::diag::warn(format!("material '{}': KHR_materials_ior/_specular are shaded on the forward and visibility-buffer paths only; --path gbuffer uses IOR 1.5", m.name));
        }
    }
    check_device(ctx, &settings)?;
    if args.trace.integrator == super::args::Integrator::Path {
        return super::path::draw_and_write(args, ctx, &scene, &settings, out, t_start);
    }
    phase("rendering and reading back the frame");
    let (frame, stats) = render::render_offscreen(ctx, &scene, &settings)?;
    print_warnings(&stats.upload.warnings);
    let t_encode = Instant::now();
    phase(&format!("writing {}", out.display()));
    crate::output::write_png(&out, &frame, color)?;
    if let Some(exr) = &args.exr {
        phase(&format!("writing {}", exr.display()));
        match (&frame.half, args.exr_half) {
            (Some(h), _) => crate::output::write_exr_half(exr, frame.width, frame.height, h)?,
            // --ibl reference averages on the host: its frame is f32, rounded here.
            (None, true) => {
                let bits: Vec<u16> = frame.rgba.iter().map(|v| half::f16::from_f32(*v).to_bits()).collect();
                crate::output::write_exr_half(exr, frame.width, frame.height, &bits)?
            }
            (None, false) => crate::output::write_exr(exr, &frame)?,
        }
    }
    let encode_ms = render::ms(t_encode, Instant::now());
    if args.stats {
        println!("device:    {} ({}, {})", ctx.device.info.name, ctx.device.info.kind, ctx.device_reason);
        println!("frame:     {}x{} {:?} shading, {:?} colour, {:?} target", settings.width, settings.height, settings.shading, color, target);
        println!("path:      {}", path_description(settings.path));
        let punctual = scene.lights.iter().filter(|l| l.is_punctual()).count().min(render::gpu::MAX_PUNCTUAL_LIGHTS);
        let clusters = if settings.clusters.enabled(punctual) {
            format!("clustered ({}x{}x{} clusters, at most {} lights each)", render::gpu::CLUSTER_X, render::gpu::CLUSTER_Y, render::gpu::CLUSTER_Z, render::gpu::CLUSTER_MAX_LIGHTS)
        } else {
            "plain loop".to_string()
        };
        println!("lights:    {} directional, {punctual} point/spot, {clusters}; camera near {:e} far {:e}", render::gpu::directional_count(&scene.lights), scene.camera.near, scene.camera.far);
        if let Some(s) = &stats.shadows {
            println!("shadows:   {s}");
        }
        if let Some((max, over, total)) = stats.clusters {
            println!("clusters:  busiest {max} lights, {over} overflowed (over {} lights: plain loop there), {total} light-cluster pairs listed", render::gpu::CLUSTER_MAX_LIGHTS);
        }
        println!("load:      {load_ms:8.2} ms  the model read, decoded and posed (on a thread of its own, beside instance and device)");
        println!("instance:  {:8.2} ms", ctx.instance_ms);
        println!("device:    {:8.2} ms", ctx.device_ms);
        println!("pipelines: {:8.2} ms  built: {}", stats.pipelines_ms, stats.pipelines_built.join(", "));
        println!("           {}", super::PIPELINE_CACHE_NOTE.with(|n| n.borrow().clone()));
        println!(
            "upload:    {:8.2} ms  {} textures ({} bytes; {} bytes of levels the view cannot reach left out), {} mesh bytes, {} triangles",
            stats.upload_ms, stats.upload.textures, stats.upload.texture_bytes, stats.upload.texture_bytes_unreached, stats.upload.mesh_bytes, stats.upload.triangles
        );
        match stats.gpu_draw_ms {
            Some(g) => println!("draw:      {:8.2} ms  (GPU {g:.3} ms from timestamps)", stats.draw_ms),
            None => println!("draw:      {:8.2} ms", stats.draw_ms),
        }
        if let Some(i) = &stats.ibl {
            match i.cache {
                "none" => println!("ibl:       none (constant ambient); DFG table cache {}", i.dfg_cache),
                c => {
                    let gpu = i.gpu_ms.map_or(String::new(), |g| format!(", GPU {g:.3} ms"));
                    println!(
                        "ibl:       {:8.2} ms  {} lighting; source cube {}², prefiltered {}² x {} levels, {} samples/texel; cache {c}{gpu}; DFG table cache {}",
                        i.precompute_ms,
                        settings.ibl.name(),
                        i.source_face,
                        i.prefiltered_face,
                        i.levels,
                        i.samples,
                        i.dfg_cache
                    );
                }
            }
        }
        if let Some(split) = scene.environment.as_ref().and_then(|e| e.split.as_deref()) {
            let s = &split.sun;
            println!(
                "env sun:   split out into a directional light: {} texels ({:.2e} sr), {:.1}% of the map's light, irradiance {:.4} {:.4} {:.4}, toward {:.4} {:.4} {:.4} in the map's frame",
                s.texels, s.solid_angle, s.share * 100.0, s.irradiance[0], s.irradiance[1], s.irradiance[2], s.direction.x, s.direction.y, s.direction.z
            );
        }
        if stats.reference_frames > 0 {
            println!("reference: {} samples per pixel in {} frames", settings.reference_samples, stats.reference_frames);
        }
        println!("readback:  {:8.2} ms", stats.readback_ms);
        let (allocated, reserved) = stats.gpu_memory;
        println!("memory:    {allocated} bytes allocated on the device, in {reserved} bytes of memory blocks (target, textures, meshes, uniforms)");
        match settings.path {
            RenderPath::Forward => {}
            RenderPath::Compute => println!(
                "           of which visibility buffer: {} bytes of triangle ids ({} bytes per pixel with the depth)",
                stats.gbuffer_bytes,
                render::visbuf::VISBUF_BYTES_PER_PIXEL
            ),
            RenderPath::Gbuffer => println!("           of which G-buffer: {} bytes ({} bytes per pixel)", stats.gbuffer_bytes, render::compute::GBUFFER_BYTES_PER_PIXEL),
        }
        println!("encode:    {encode_ms:8.2} ms");
        println!("total:     {:8.2} ms", render::ms(t_start, Instant::now()));
    }
    if !args.quiet {
        let exr = args.exr.as_ref().map(|p| format!(" and {}", p.display())).unwrap_or_default();
        println!(
            "wrote {}{exr} {}x{}, {}, {}, {:.0} ms",
            out.display(),
            settings.width,
            settings.height,
            settings.shading.name(),
            ctx.device.info.name,
            render::ms(t_start, Instant::now())
        );
    }
    Ok(())
}

/// What `--stats` says of the path's passes.
fn path_description(path: RenderPath) -> String {
    match path {
        RenderPath::Forward => "forward (one pass: mesh.frag samples the material and runs the light loop)".into(),
        RenderPath::Compute => format!(
            "compute (visibility buffer: vis.frag writes triangle ids, {} bytes per pixel with the depth; a classification pass lists each material's {g}x{g} tiles; one indirect dispatch per material rebuilds the interpolants and shades, visbuf_shade.glsl)",
            render::visbuf::VISBUF_BYTES_PER_PIXEL,
            g = render::gpu::SHADE_GROUP_SIZE
        ),
        RenderPath::Gbuffer => format!(
            "gbuffer (G-buffer pass: gbuffer.frag into {} RGBA32F targets, {} bytes per pixel; then the light loop in a compute pass, shade.glsl, {g}x{g} workgroups)",
            render::gpu::GBUFFER_TARGETS,
            render::compute::GBUFFER_BYTES_PER_PIXEL,
            g = render::gpu::SHADE_GROUP_SIZE
        ),
    }
}

