//! The window's GPU side: surface, swapchain, two frames in flight, and per frame the
//! same Renderer, FrameResources and HDR target kind the offscreen path uses, then the
//! present pass into the swapchain image.

use super::{Error, Result};
use crate::render::present::{HdrTarget, PresentPass, HDR_FORMAT};
use crate::output::ColorMode;
use crate::render::{self, Context, FrameResources, Renderer, SceneResources, VariantKey};
use crate::scene::Scene;
use crate::vk::{self, Acquired, Buffer, Device, FrameSlot, Instance, InstanceDesc, PresentMode, Submitter, Surface, Swapchain, TimestampPool, Access};
use ash::vk as raw;
use gpu_allocator::MemoryLocation;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;
use winit::window::Window;

/// Frames the CPU may record ahead of the GPU.
pub const FRAMES_IN_FLIGHT: usize = 2;

struct Slot {
    frame: FrameSlot,
    /// The slot's uniforms, cluster lists and background pass (over `target`'s colour).
    own: FrameResources,
    target: Option<HdrTarget>,
    timestamps: Option<TimestampPool>,
    timestamps_written: bool,
}

/// What `draw` did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drawn {
    /// A frame was presented. `gpu_ms`: the GPU time of the slot's previous frame, if
    /// known; `cpu_ms`: CPU time spent on this frame (update, record, submit), waits
    /// for the GPU, the swapchain image and the present call excluded.
    Presented { gpu_ms: Option<f64>, cpu_ms: f64 },
    /// Nothing drawn: minimized, or the swapchain had to be recreated first.
    Skipped,
}

pub struct WindowGpu {
    renderer: Renderer,
    present: PresentPass,
    resources: Option<SceneResources>,
    /// The scene's environment (the black stand-in without one).
    env: Option<render::ibl::GpuEnvironment>,
    /// `--background`; None: env when the scene has an environment, else transparent.
    pub background: Option<render::Background>,
    /// `--multiscatter`.
    pub multiscatter: bool,
    /// `--shadows` (None: the shading model's default) and the maps' size and cascades.
    pub shadows: Option<bool>,
    pub shadow_settings: render::ShadowSettings,
    /// `--ao` (None: the shading model's default) and the radius.
    pub ao: Option<render::AoMode>,
    pub ao_settings: render::AoSettings,
    /// The background of the current scene.
    scene_background: render::Background,
    slots: Vec<Slot>,
    submitter: Submitter,
    swapchain: Option<Swapchain>,
    surface: Arc<Surface>,
    pub ctx: Context,
    present_mode: PresentMode,
    /// The window's inner size as last reported.
    wanted: (u32, u32),
    needs_recreate: bool,
    frame_index: u64,
    /// Swapchain (re)creations, for the closing report.
    pub recreations: u32,
    /// Screenshots not yet on disk: the window keeps drawing while they are copied out
    /// and encoded (`finished_screenshots`).
    shots: Vec<Shot>,
    /// `--integrator path`: the path tracer's settings, and its state for the scene shown.
    pub path_settings: Option<render::path::PathSettings>,
    path: Option<PathView>,
    /// Bumped by each set_scene: a path tracer made for an older scene is rebuilt.
    scene_generation: u64,
}

/// The path tracer of the scene in the window, and what it was made for: a change of any
/// rebuilds it; a moved camera restarts its accumulation.
struct PathView {
    tracer: render::path::PathTracer,
    generation: u64,
    size: (u32, u32),
    shading: crate::brdf::ShadingModel,
    color: ColorMode,
    camera: crate::scene::Camera,
}

/// A screenshot on its way to disk.
enum Shot {
    /// The frame's copy into `buffer` was submitted in frame slot `slot`; it is complete
    /// once that slot's fence is (the next time the slot is waited for).
    Copying { buffer: Buffer, slot: usize, path: PathBuf, width: u32, height: u32, format: raw::Format },
    /// The pixels are out of the buffer; a thread encodes and writes the PNG.
    Encoding { path: PathBuf, handle: std::thread::JoinHandle<Result<()>> },
}

impl Shot {
    /// Starts the encoding of a copied screenshot (its slot's fence has signalled).
    fn encode(buffer: &Buffer, path: PathBuf, width: u32, height: u32, format: raw::Format) -> Result<Shot> {
        let n = width as usize * height as usize * 4;
        let bytes = buffer.mapped()?.get(..n).ok_or_else(|| Error::Window("screenshot buffer too small".into()))?.to_vec();
        let target = path.clone();
        let handle = std::thread::spawn(move || save_screenshot(&target, bytes, width, height, format));
        Ok(Shot::Encoding { path, handle })
    }
}

impl WindowGpu {
    pub fn new(window: Arc<Window>, validation: bool, choice: vk::DeviceChoice, present_mode: PresentMode) -> Result<WindowGpu> {
        use raw_window_handle::HasDisplayHandle;
        let t0 = Instant::now();
        let display = window.display_handle().map_err(|e| Error::Window(format!("the window has no display handle: {e}")))?;
        let surface_extensions = vk::surface::required_extensions(display.as_raw())?;
        let instance = Instance::new(&InstanceDesc { validation, surface_extensions })?;
        let t1 = Instant::now();
        let (device, device_reason) = Device::new(instance.clone(), choice, &vk::surface::SWAPCHAIN_EXTENSIONS)?;
        let t2 = Instant::now();
        let surface = Arc::new(Surface::new(&instance, window.clone())?);
        if !surface.supported_by(&device)? {
            return Err(Error::Window(format!("device '{}' cannot present to this window; try another --device", device.info.name)));
        }
        let ctx = Context { instance, device: device.clone(), device_reason, instance_ms: render::ms(t0, t1), device_ms: render::ms(t1, t2) };
        let renderer = Renderer::new(&device)?;
        let present = PresentPass::new(&device)?;
        let mut slots = Vec::new();
        for _ in 0..FRAMES_IN_FLIGHT {
            let timestamps = if device.info.timestamps { Some(TimestampPool::new(&device, 2)?) } else { None };
            slots.push(Slot { frame: FrameSlot::new(&device)?, own: FrameResources::empty(&device, &renderer)?, target: None, timestamps, timestamps_written: false });
        }
        let size = window.inner_size();
        Ok(WindowGpu {
            renderer,
            present,
            resources: None,
            env: None,
            background: None,
            multiscatter: true,
            shadows: None,
            shadow_settings: render::ShadowSettings::ON,
            ao: None,
            ao_settings: render::AoSettings::ON,
            scene_background: render::Background::Transparent,
            slots,
            submitter: Submitter::new(&device)?,
            swapchain: None,
            surface,
            ctx,
            present_mode,
            wanted: (size.width, size.height),
            needs_recreate: true,
            frame_index: 0,
            recreations: 0,
            shots: Vec::new(),
            path_settings: None,
            path: None,
            scene_generation: 0,
        })
    }

    pub fn device(&self) -> &Arc<Device> {
        &self.ctx.device
    }

    /// The present mode in use, once a swapchain exists.
    pub fn present_mode(&self) -> Option<PresentMode> {
        self.swapchain.as_ref().map(|s| s.present_mode)
    }

    /// The swapchain's size, once one exists.
    pub fn extent(&self) -> Option<(u32, u32)> {
        self.swapchain.as_ref().map(|s| (s.width, s.height))
    }

    /// Uploads `scene` (textures decoded for `color`) and sizes the per-frame data for it.
    pub fn set_scene(&mut self, scene: &Scene, color: ColorMode) -> Result<()> {
        self.ctx.device.wait_idle()?;
        self.resources = None;
        self.path = None;
        self.scene_generation += 1;
        let res = SceneResources::upload(&self.ctx.device, &mut self.submitter, scene, self.renderer.material_layout(), color, true)?;
        let had_env = self.env.as_ref().map(|e| e.present);
        let settings = render::FrameSettings {
            ibl: if scene.environment.is_some() { render::IblMode::SplitSum } else { render::IblMode::Off },
            background: self.background_for(scene),
            ..render::FrameSettings::new(crate::brdf::ShadingModel::Standard, color, 1, 1, HDR_FORMAT)
        };
        self.env = None;
        self.env = Some(render::environment(&self.ctx.device, &mut self.submitter, &self.renderer, scene, &settings)?);
        for slot in &mut self.slots {
            slot.frame.wait()?;
            // Bounds for the shadow maps whichever shading is chosen later (draw enables them).
            slot.own.set_scene(&self.ctx.device, &self.renderer, scene, render::Clustering::Auto, render::ShadowSettings { enabled: true, ..self.shadow_settings })?;
        }
        self.resources = Some(res);
        // The background pass binds the target and depends on the environment: rebuild.
        if had_env != Some(scene.environment.is_some()) || self.background.is_some() {
            self.needs_recreate = true;
        }
        self.scene_background = self.background_for(scene);
        Ok(())
    }

    /// The background of `scene`: --background, else env when it has an environment.
    fn background_for(&self, scene: &Scene) -> render::Background {
        self.background.unwrap_or(if scene.environment.is_some() { render::Background::Env } else { render::Background::Transparent })
    }

    /// The window's new inner size (zero while minimized).
    pub fn resized(&mut self, width: u32, height: u32) {
        self.wanted = (width, height);
        if self.extent() != Some((width, height)) {
            self.needs_recreate = true;
        }
    }

    pub fn minimized(&self) -> bool {
        self.wanted.0 == 0 || self.wanted.1 == 0
    }

    /// Swaps the window's shaders (hot reload) between frames.
    pub fn replace_shaders(&mut self, shaders: &super::watch::CompiledShaders) -> Result<()> {
        self.ctx.device.wait_idle()?;
        self.renderer.replace_shaders(shaders.get("mesh.vert"), shaders.get("mesh.frag"))?;
        self.present.replace_shaders(shaders.get("present.vert"), shaders.get("present.frag"))?;
        Ok(())
    }

    fn recreate(&mut self) -> Result<()> {
        let device = self.ctx.device.clone();
        device.wait_idle()?;
        for slot in &mut self.slots {
            slot.frame.wait()?;
            slot.target = None;
        }
        let old = self.swapchain.take();
        let new = Swapchain::new(&device, &self.surface, self.wanted.0, self.wanted.1, self.present_mode, old.as_ref())?;
        drop(old);
        let Some(sc) = new else {
            return Ok(()); // zero extent: stay without a swapchain, try again next frame
        };
        for slot in &mut self.slots {
            let target = HdrTarget::new(&device, &self.present, sc.width, sc.height)?;
            slot.own.set_background(&device, &self.renderer, &target.color, HDR_FORMAT, self.scene_background)?;
            slot.target = Some(target);
        }
        if sc.present_mode != self.present_mode && self.recreations == 0 {
            eprintln!("kagami view: present mode {} is not supported here; using fifo", self.present_mode.name());
        }
        self.swapchain = Some(sc);
        self.needs_recreate = false;
        self.recreations += 1;
        Ok(())
    }

    /// Draws and presents one frame of `scene`; with `screenshot`, also copies the
    /// presented image out, to be written there as PNG on a thread once the frame is done
    /// (`finished_screenshots` says when).
    pub fn draw(&mut self, scene: &Scene, key: VariantKey, color: ColorMode, screenshot: Option<&Path>) -> Result<Drawn> {
        if self.minimized() {
            return Ok(Drawn::Skipped);
        }
        if self.needs_recreate || self.swapchain.is_none() {
            self.recreate()?;
        }
        let device = self.ctx.device.clone();
        let (Some(sc), Some(res), Some(env)) = (self.swapchain.as_ref(), self.resources.as_ref(), self.env.as_ref()) else {
            return Ok(Drawn::Skipped);
        };
        let mut key = key;
        key.ibl = if env.present { render::IblMode::SplitSum } else { render::IblMode::Off };
        key.multiscatter = self.multiscatter;
        key.shadows = self.shadows.unwrap_or(render::shadows_by_default(key.shading));
        key.ao = self.ao.unwrap_or(if render::ao_by_default(key.shading) { render::AoMode::Gtao } else { render::AoMode::Off });
        let slot_index = (self.frame_index % FRAMES_IN_FLIGHT as u64) as usize;
        let slot = &mut self.slots[slot_index];
        slot.frame.wait()?;
        // The screenshots this slot's last frame copied are complete now.
        for shot in &mut self.shots {
            if let Shot::Copying { buffer, slot, path, width, height, format } = shot {
                if *slot == slot_index {
                    *shot = Shot::encode(buffer, std::mem::take(path), *width, *height, *format)?;
                }
            }
        }
        let mut gpu_ms = None;
        if let (Some(q), true) = (&slot.timestamps, slot.timestamps_written) {
            let ticks = q.read()?;
            gpu_ms = Some(q.elapsed_ms(&ticks, 0, 1));
        }
        let (index, suboptimal) = match sc.acquire(&slot.frame.image_available)? {
            Acquired::Image { index, suboptimal } => (index, suboptimal),
            Acquired::OutOfDate => {
                self.needs_recreate = true;
                return Ok(Drawn::Skipped);
            }
        };
        let t_cpu = Instant::now();
        // The path tracer for this scene, size, model and colour mode; restarted where the
        // camera moved. Its buffers are read by frames in flight: changed only when idle.
        if let Some(ps) = self.path_settings {
            let stale = self.path.as_ref().is_none_or(|p| p.generation != self.scene_generation || p.size != (sc.width, sc.height) || p.shading != key.shading || p.color != color);
            if stale {
                device.wait_idle()?;
                self.path = None;
                let settings = render::FrameSettings { background: self.scene_background, multiscatter: self.multiscatter, ..render::FrameSettings::new(key.shading, color, sc.width, sc.height, HDR_FORMAT) };
                let tracer = render::path::PathTracer::new(&device, scene, &settings, &ps)?;
                for w in &tracer.stats.warnings {
                    crate::diag::warn(w.clone());
                }
                self.path = Some(PathView { tracer, generation: self.scene_generation, size: (sc.width, sc.height), shading: key.shading, color, camera: scene.camera });
            } else if let Some(p) = self.path.as_mut().filter(|p| p.camera != scene.camera) {
                device.wait_idle()?;
                p.tracer.set_camera(&scene.camera)?;
                p.camera = scene.camera;
            }
        }
        key_is_hdr(key)?;
        self.renderer.prepare_scene(key, scene, false)?;
        self.present.prepare(sc.format)?;
        if scene.animation.is_some() {
            // Played: the shadow maps fit this frame's pose (casters' bounds, the scene's).
            slot.own.data.set_shadows(render::ShadowSettings { enabled: true, ..self.shadow_settings }, scene);
        }
        slot.own.data.shadow_settings = render::ShadowSettings { enabled: key.shadows, ..self.shadow_settings };
        slot.own.data.ao_settings = render::AoSettings { mode: key.ao, ..self.ao_settings };
        slot.own.data.update(scene, sc.width, sc.height)?;
        let shot_buffer = match screenshot {
            Some(_) => Some(Buffer::new(&device, "screenshot", sc.width as u64 * sc.height as u64 * 4, raw::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?),
            None => None,
        };
        let target = slot.target.as_ref().ok_or_else(|| Error::Window("no HDR target for the swapchain".into()))?;
        let (renderer, present, own, timestamps) = (&self.renderer, &self.present, &slot.own, &slot.timestamps);
        let srgb = vk::swapchain::is_srgb(sc.format);
        let spp_cap = self.path_settings.map_or(0, |p| p.spp);
        let mut path = self.path.as_mut();
        slot.frame.record(|rec| {
            if let Some(q) = timestamps {
                rec.reset_queries(q);
                rec.write_timestamp(q, raw::PipelineStageFlags2::TOP_OF_PIPE, 0);
            }
            if let Some(p) = path.as_mut() {
                // One more sample per pixel (until --spp), the mean so far into the HDR
                // target, then the present pass as the raster's frames have it.
                let n = u32::from(p.tracer.done < spp_cap);
                p.tracer.record(rec, n, None);
                p.tracer.record_resolve(rec, &target.color).map_err(|e| vk::Error::Other(e.to_string()))?;
                let mut g = render::graph::Frame::new();
                present_pass(&mut g, sc, index, present, target, color, srgb, shot_buffer.as_ref());
                g.record(rec).map_err(|e| vk::Error::Other(e.to_string()))?;
                if let Some(q) = timestamps {
                    rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_COMMANDS, 1);
                }
                return Ok(());
            }
            let inp = own.inputs(renderer, key, scene, res, env);
            let images = render::TargetImages { color: &target.color, color_ms: None, depth: &target.depth };
            let shot = shot_buffer.as_ref();
            render::record_frame(rec, inp, images, |_| {}, |g| {
                present_pass(g, sc, index, present, target, color, srgb, shot);
                Ok(())
            })
            .map_err(|e| vk::Error::Other(e.to_string()))?;
            if let Some(q) = timestamps {
                rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_COMMANDS, 1);
            }
            Ok(())
        })?;
        slot.frame.submit(sc.render_done(index))?;
        slot.timestamps_written = timestamps.is_some();
        // Before present: lavapipe's present waits for the frame and copies it on the CPU.
        let cpu_ms = render::ms(t_cpu, Instant::now());
        let recreate = sc.present(index)? || suboptimal;
        if let (Some(path), Some(buffer)) = (screenshot, shot_buffer) {
            self.shots.push(Shot::Copying { buffer, slot: slot_index, path: path.to_path_buf(), width: sc.width, height: sc.height, format: sc.format });
        }
        self.needs_recreate |= recreate;
        self.frame_index += 1;
        Ok(Drawn::Presented { gpu_ms, cpu_ms })
    }
}

/// The present pass: samples the HDR frame and draws into swapchain image `index` (which
/// the swapchain tracks itself: it is not one of our images), copying it to `shot` too.
#[allow(clippy::too_many_arguments)]
fn present_pass<'a>(g: &mut render::graph::Frame<'a>, sc: &'a Swapchain, index: u32, present: &'a PresentPass, target: &'a HdrTarget, color: ColorMode, srgb: bool, shot: Option<&'a Buffer>) {
    let mut uses = vec![render::Use::keep(&target.color, Access::FragmentSampled)];
    uses.extend(shot.map(|b| render::Use::to_host(b, Access::TransferDst)));
    g.pass("present", uses, move |rec| {
        sc.access(rec, index, Access::ColorAttachment);
        sc.begin_rendering(rec, index);
        present.record(rec, target, color, srgb)?;
        rec.end_rendering();
        if let Some(buf) = shot {
            sc.access(rec, index, Access::TransferSrc);
            sc.copy_to_buffer(rec, index, buf)?;
        }
        sc.access(rec, index, Access::Present);
        Ok(())
    });
}

impl WindowGpu {
    /// The screenshots written since the last call, in the order asked for; with `wait`,
    /// all of them (their frames waited for, their encoding joined). The first that failed
    /// is the error.
    pub fn finished_screenshots(&mut self, wait: bool) -> Result<Vec<PathBuf>> {
        let mut done = Vec::new();
        let mut keep = Vec::new();
        for shot in std::mem::take(&mut self.shots) {
            let shot = match shot {
                Shot::Copying { buffer, slot, path, width, height, format } if wait => {
                    self.slots[slot].frame.wait()?;
                    Shot::encode(&buffer, path, width, height, format)?
                }
                other => other,
            };
            match shot {
                Shot::Encoding { path, handle } if wait || handle.is_finished() => {
                    handle.join().map_err(|_| Error::Window(format!("{}: the thread writing it panicked", path.display())))??;
                    done.push(path);
                }
                other => keep.push(other),
            }
        }
        self.shots = keep;
        Ok(done)
    }
}

fn key_is_hdr(key: VariantKey) -> Result<()> {
    if key.target != HDR_FORMAT {
        return Err(Error::Window(format!("the window renders into {HDR_FORMAT:?}, not {:?}", key.target)));
    }
    Ok(())
}

/// Writes a swapchain image's bytes as an RGBA PNG; written beside and renamed, so that
/// a reader never sees half a file.
fn save_screenshot(path: &Path, mut rgba: Vec<u8>, width: u32, height: u32, format: raw::Format) -> Result<()> {
    if matches!(format, raw::Format::B8G8R8A8_UNORM | raw::Format::B8G8R8A8_SRGB) {
        for px in rgba.chunks_exact_mut(4) {
            px.swap(0, 2);
        }
    }
    let io = |e: String| Error::Io { path: path.display().to_string(), msg: e };
    let tmp = path.with_extension("partial");
    // The fast deflate every PNG of kagami's uses (output::PNG_COMPRESSION).
    crate::output::write_png_rgba8(&tmp, width, height, &rgba).map_err(|e| io(e.to_string()))?;
    std::fs::rename(&tmp, path).map_err(|e| io(e.to_string()))?;
    Ok(())
}

impl Drop for WindowGpu {
    fn drop(&mut self) {
        // Every frame finishes before anything it uses is destroyed; then fields drop in
        // order: pipelines and scene data, frame slots, swapchain, surface, device.
        let _ = self.ctx.device.wait_idle();
    }
}
