//! The offscreen renderer: one scene's pipelines, uploads, per-frame data and target, drawn
//! and read back frame after frame (`render`, `batch`, `report`, the furnace), and the
//! frames `batch` reads out on its workers while the next one draws (`DeferredFrame`).

use super::*;

/// An offscreen renderer for one scene: pipelines, uploaded resources, per-frame data and
/// the target, kept so that several frames (a benchmark, the furnace's light batches)
/// pay the set-up once. Lights, camera and transforms may change between frames;
/// meshes and materials may not.
pub struct Offscreen {
    pub(crate) renderer: Renderer,
    pub(crate) submitter: Submitter,
    pub(crate) res: SceneResources,
    /// The target's uniforms, cluster lists, compute and background passes.
    pub(crate) frame: FrameResources,
    pub(crate) target: OffscreenTarget,
    pub(crate) timestamps: Option<TimestampPool>,
    pub(crate) key: VariantKey,
    pub(crate) env: Arc<ibl::GpuEnvironment>,
    /// What `env` was made from (`env_key`), to share it with the next scene.
    env_key: String,
    /// The environments of earlier renderers this one was given and did not use, kept for
    /// the next (a suite that alternates two skies makes each once).
    other_envs: Vec<(String, Arc<ibl::GpuEnvironment>)>,
    /// The display pass, when `settings.outputs` asks for one (it replaces the readback).
    pub(crate) display: Option<display::DisplayPass>,
    /// The display slot the next frame is drawn into (`draw_deferred` alternates them).
    next_slot: usize,
    settings: FrameSettings,
    /// With `--texture-levels reachable`: the camera the textures' levels were chosen
    /// for, and the first level requested for each material's slots.
    levels: Option<(crate::scene::Camera, Vec<[u32; crate::scene::MATERIAL_TEXTURES]>)>,
    /// Set-up timings and what was built, for `--stats`.
    pub stats: FrameStats,
}

/// A frame drawn by `Offscreen::draw_deferred`: already read back, or waiting in a display
/// slot for `read` (on any thread) while the next frame is drawn into the other slot.
pub enum DeferredFrame {
    Ready(Readback),
    Slot(Arc<display::SlotOutput>),
}

impl DeferredFrame {
    /// The frame in host memory.
    pub fn read(self) -> Result<Readback> {
        match self {
            DeferredFrame::Ready(r) => Ok(r),
            DeferredFrame::Slot(s) => s.read(),
        }
    }
}

/// Display slots of an Offscreen made for a batch (`with_shared`): one frame read out by
/// the batch's workers while the next is drawn.
const SHARED_DISPLAY_SLOTS: usize = 2;

/// Timestamp slots `Offscreen::draw` writes: before the frame and after its copy.
const DRAW_TIMESTAMPS: u32 = 2;

impl Offscreen {
    pub fn new(ctx: &Context, scene: &Scene, settings: &FrameSettings) -> Result<Offscreen> {
        Offscreen::with_timestamp_slots(ctx, scene, settings, DRAW_TIMESTAMPS)
    }

    /// `new` with a timestamp pool of `slots` queries (the benchmark writes more than
    /// `draw` does; `draw` needs exactly DRAW_TIMESTAMPS, as it reads every slot).
    pub(crate) fn with_timestamp_slots(ctx: &Context, scene: &Scene, settings: &FrameSettings, slots: u32) -> Result<Offscreen> {
        Offscreen::build(ctx, scene, settings, slots, 1, None, None)
    }

    /// `new` with the pipelines of an earlier renderer and textures from
    /// `textures` (`kagami batch`: scenes of one list share what they have in common).
    /// `shared` (from `into_shared`) gives the renderer and, when the environment is the
    /// one this frame needs (same source, split, transform and precompute), the GPU
    /// environment too: a suite of one sky pays its load, prefilter or cache read once.
    pub fn with_shared(ctx: &Context, scene: &Scene, settings: &FrameSettings, shared: Option<Shared>, textures: Option<&mut TextureCache>) -> Result<Offscreen> {
        Offscreen::build(ctx, scene, settings, DRAW_TIMESTAMPS, SHARED_DISPLAY_SLOTS, shared, textures)
    }

    /// The renderer (layouts and every pipeline built so far) and the environment, for
    /// the next scene.
    pub fn into_shared(self) -> Shared {
        let mut envs = self.other_envs;
        envs.push((self.env_key, self.env));
        // The most recent few: a suite's skies, without holding every one it ever used.
        let excess = envs.len().saturating_sub(KEPT_ENVIRONMENTS);
        envs.drain(..excess);
        Shared { renderer: self.renderer, envs }
    }

    fn build(ctx: &Context, scene: &Scene, settings: &FrameSettings, slots: u32, display_slots: usize, shared: Option<Shared>, textures: Option<&mut TextureCache>) -> Result<Offscreen> {
        let device = &ctx.device;
        let mut stats = FrameStats::default();
        let t0 = Instant::now();
        let (renderer, mut envs) = match shared {
            Some(s) => (Some(s.renderer), s.envs),
            None => (None, Vec::new()),
        };
        let mut renderer = match renderer {
            Some(r) => r,
            None => Renderer::new(device)?,
        };
        let key = VariantKey::of(settings);
        // The pipelines are built while the scene uploads on another thread: a driver
        // that compiles at pipeline creation (lavapipe: LLVM) keeps one core busy, and
        // the upload's host work (staging, mips) and its copies take the others.
        let material_layout = renderer.material_layout_shared();
        let first_levels = match settings.texture_levels {
            super::TextureLevels::Reachable => super::texture_levels::reachable(scene, settings.width, settings.height, settings.shadows.enabled),
            super::TextureLevels::All => super::texture_levels::FirstLevels::new(),
        };
        let levels = (settings.texture_levels == super::TextureLevels::Reachable).then(|| (scene.camera, slot_levels(scene, &first_levels)));
        let first_levels = &first_levels;
        let (built, uploaded) = std::thread::scope(|s| {
            let upload = s.spawn(move || -> Result<(Submitter, SceneResources, f64)> {
                let t = Instant::now();
                let mut submitter = Submitter::new(device)?;
                let res = SceneResources::upload_cached(device, &mut submitter, scene, &material_layout, settings.color, textures, settings.shadows.enabled, first_levels)?;
                Ok((submitter, res, ms(t, Instant::now())))
            });
            let built = renderer.prepare_scene(key, scene, settings.specialize);
            let t = Instant::now();
            (built.map(|b| (b, ms(t0, t))), upload.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
        });
        let (built, pipelines_ms) = built?;
        let (mut submitter, res, upload_ms) = uploaded?;
        for pk in built {
            stats.pipelines_built.push(renderer.describe(&pk));
        }
        let t1 = Instant::now();
        stats.upload = res.stats.clone();
        let env_key = env_key(scene, settings);
        // The reference writes its sampling range into the environment each frame: its
        // own, never shared.
        let kept = envs.iter().position(|(k, _)| *k == env_key).filter(|_| settings.ibl != IblMode::Reference);
        let env = match kept {
            Some(i) => envs.remove(i).1,
            None => Arc::new(environment(device, &mut submitter, &renderer, scene, settings)?),
        };
        stats.ibl = Some(env.stats.clone());
        let target = offscreen_target(device, settings)?;
        let mut frame = FrameResources::new(device, &renderer, scene, settings, &target)?;
        // The reference accumulates linear frames on the CPU: it reads them back as they are.
        let display = match settings.outputs.filter(|_| settings.ibl != IblMode::Reference) {
            Some(o) => Some(display::DisplayPass::new(device, &target.color, settings.target, settings.color, o, display_slots, Some(&renderer.displays))?),
            None => None,
        };
        let timestamps = if device.info.timestamps { Some(TimestampPool::new(device, slots)?) } else { None };
        let t2 = Instant::now();
        if let Some(pass) = &mut frame.compute {
            stats.pipelines_built.extend(pass.prepare(key, scene, &res, settings.specialize)?);
            stats.gbuffer_bytes = pass.gbuffer_bytes();
        }
        stats.pipelines_ms = pipelines_ms + ms(t2, Instant::now());
        // The upload's own time (it ran beside the pipelines' build) and what followed it
        // before the compute pass's pipelines (frame data, environment, target, passes).
        stats.upload_ms = upload_ms + ms(t1, t2);
        stats.gpu_memory = device.memory_in_use();
        Ok(Offscreen { renderer, submitter, res, frame, target, timestamps, key, env, env_key, other_envs: envs, display, next_slot: 0, settings: *settings, levels, stats })
    }

    /// Draws `scene` (the one given to `new`, possibly with other lights or camera) and
    /// reads the frame back. Returns the frame, the GPU time of the pass if the device
    /// has timestamps, and the wall times of draw (record + submit + wait) and readback.
    pub fn draw(&mut self, scene: &Scene) -> Result<(Readback, Option<f64>, f64, f64)> {
        if self.settings.ibl != IblMode::Reference {
            return self.draw_once(scene);
        }
        // The reference: frames of REFERENCE_SAMPLES_PER_FRAME samples each, averaged.
        let total = self.settings.reference_samples.max(1);
        let per = REFERENCE_SAMPLES_PER_FRAME.min(total);
        let frames = total.div_ceil(per);
        let mut sum: Vec<f64> = Vec::new();
        let (mut gpu_sum, mut draw_sum, mut read_sum) = (None::<f64>, 0.0, 0.0);
        let mut last = None;
        for f in 0..frames {
            let n = per.min(total - f * per);
            Arc::get_mut(&mut self.env).ok_or_else(|| Error::Unsupported("the reference's environment is shared".into()))?.set_sampling(f * per, n)?;
            let (img, gpu, d, r) = self.draw_once(scene)?;
            if sum.is_empty() {
                sum = vec![0.0; img.rgba.len()];
            }
            // Weighted by the frame's sample count (the last frame may take fewer).
            for (acc, v) in sum.iter_mut().zip(&img.rgba) {
                *acc += *v as f64 * n as f64;
            }
            gpu_sum = match (gpu_sum, gpu) {
                (Some(a), Some(b)) => Some(a + b),
                (None, Some(b)) if f == 0 => Some(b),
                _ => None,
            };
            draw_sum += d;
            read_sum += r;
            last = Some(img);
        }
        self.stats.reference_frames = frames;
        let mut img = last.ok_or_else(|| Error::Unsupported("no reference frame was drawn".into()))?;
        for (dst, acc) in img.rgba.iter_mut().zip(&sum) {
            *dst = (*acc / total as f64) as f32;
        }
        Ok((img, gpu_sum, draw_sum, read_sum))
    }

    fn draw_once(&mut self, scene: &Scene) -> Result<(Readback, Option<f64>, f64, f64)> {
        let t0 = Instant::now();
        if let Some(d) = &mut self.display {
            d.wait_unshared(0);
        }
        let gpu = self.submit_and_wait(scene, 0)?;
        let t1 = Instant::now();
        let image = match &self.display {
            Some(d) => d.output(0).read()?,
            None => self.target.read()?,
        };
        Ok((image, gpu, ms(t0, t1), ms(t1, Instant::now())))
    }

    /// Draws `scene` as `draw` does, but leaves the frame in a display slot for
    /// `DeferredFrame::read`, which may run on another thread while the next frame is
    /// drawn into the other slot (made with `with_shared`: two slots). Before a slot is
    /// drawn into again this waits until its last frame's readers let go of it. Without a
    /// display pass, or for the IBL reference, the frame is read here. Returns the frame,
    /// the GPU time and the wall time of the draw.
    pub fn draw_deferred(&mut self, scene: &Scene) -> Result<(DeferredFrame, Option<f64>, f64)> {
        if self.display.is_none() || self.settings.ibl == IblMode::Reference {
            let (image, gpu, draw_ms, _) = self.draw(scene)?;
            return Ok((DeferredFrame::Ready(image), gpu, draw_ms));
        }
        let t0 = Instant::now();
        let slot = self.next_slot;
        if let Some(d) = &mut self.display {
            self.next_slot = (slot + 1) % d.slots();
            d.wait_unshared(slot);
        }
        let gpu = self.submit_and_wait(scene, slot)?;
        let out = self.display.as_ref().map(|d| d.output(slot)).ok_or_else(|| Error::Unsupported("no display pass".into()))?;
        Ok((DeferredFrame::Slot(out), gpu, ms(t0, Instant::now())))
    }

    /// Whether the textures as uploaded hold every level `scene`'s camera can reach
    /// (always, when every level was uploaded): a renderer reused for another view must
    /// be rebuilt where not. A camera found covered is remembered, so the draw's own
    /// check of it costs nothing.
    pub fn covers(&mut self, scene: &Scene) -> bool {
        let Some((camera, uploaded)) = &mut self.levels else { return true };
        if scene.camera == *camera {
            return true;
        }
        let need = slot_levels(scene, &super::texture_levels::reachable(scene, self.settings.width, self.settings.height, self.settings.shadows.enabled));
        let covered = need.len() == uploaded.len() && need.iter().zip(uploaded.iter()).all(|(n, u)| n.iter().zip(u).all(|(n, u)| n >= u));
        if covered {
            *camera = scene.camera;
        }
        covered
    }

    /// Records, submits and waits for one frame of `scene` into display slot `slot` (or
    /// the readback buffer); returns the GPU time.
    fn submit_and_wait(&mut self, scene: &Scene, slot: usize) -> Result<Option<f64>> {
        if !self.covers(scene) {
            return Err(super::Error::Unsupported(
                "this renderer's textures were uploaded for another camera and lack levels this one reaches (--texture-levels all keeps every level)".into(),
            ));
        }
        // A changed light count needs its own specialized pipeline (built once).
        for pk in self.renderer.prepare_scene(self.key, scene, self.settings.specialize)? {
            self.stats.pipelines_built.push(self.renderer.describe(&pk));
        }
        if let Some(pass) = &mut self.frame.compute {
            self.stats.pipelines_built.extend(pass.prepare(self.key, scene, &self.res, self.settings.specialize)?);
        }
        self.frame.data.update(scene, self.settings.width, self.settings.height)?;
        let inp = self.frame.inputs(&self.renderer, self.key, scene, &self.res, &self.env);
        let (target, timestamps, display, frame) = (&self.target, &self.timestamps, self.display.as_ref(), &self.frame.data);
        self.submitter.run(|rec| {
            if let Some(q) = timestamps {
                rec.reset_queries(q);
                rec.write_timestamp(q, raw::PipelineStageFlags2::TOP_OF_PIPE, 0);
            }
            record_frame(rec, inp, TargetImages::of(target), |_| {}, |g| {
                match display {
                    Some(d) => d.pass(g, &target.color, slot),
                    None => readback_pass(g, target)?,
                }
                frame.cluster_counts_pass(g);
                Ok(())
            })
            .map_err(|e| vk::Error::Other(e.to_string()))?;
            if let Some(q) = timestamps {
                rec.write_timestamp(q, raw::PipelineStageFlags2::ALL_COMMANDS, 1);
            }
            Ok(())
        })?;
        if let Some(c) = self.frame.data.cluster_counts()? {
            self.stats.clusters = Some(c);
        }
        self.stats.shadows = self.frame.data.shadows.describe(&self.frame.data.instance_bounds);
        let gpu = match &self.timestamps {
            Some(q) => {
                let ticks = q.read()?;
                Some(q.elapsed_ms(&ticks, 0, 1))
            }
            None => None,
        };
        Ok(gpu)
    }

    /// The environment this renderer lights with.
    pub fn environment(&self) -> &ibl::GpuEnvironment {
        &self.env
    }

    /// The device and submitter (reading the environment back, in tests).
    pub fn read_environment(&mut self, device: &Arc<Device>) -> Result<(Vec<Vec<f32>>, Vec<f32>)> {
        self.env.read_back(device, &mut self.submitter)
    }
}

/// The first level `first` gives each slot's texture of each material (0: none given).
fn slot_levels(scene: &Scene, first: &super::texture_levels::FirstLevels) -> Vec<[u32; crate::scene::MATERIAL_TEXTURES]> {
    scene.materials.iter().map(|m| m.textures().map(|t| t.as_ref().and_then(|t| first.get(&super::texture_levels::key(t)).copied()).unwrap_or(0))).collect()
}

/// Renders one frame of `scene` offscreen and reads it back.
pub fn render_offscreen(ctx: &Context, scene: &Scene, settings: &FrameSettings) -> Result<(Readback, FrameStats)> {
    let mut off = Offscreen::new(ctx, scene, settings)?;
    let (image, gpu, draw_ms, readback_ms) = off.draw(scene)?;
    let mut stats = off.stats.clone();
    stats.gpu_draw_ms = gpu;
    stats.draw_ms = draw_ms;
    stats.readback_ms = readback_ms;
    Ok((image, stats))
}

/// What a renderer passes to the next (`Offscreen::into_shared`): its pipelines, and its
/// environment with the key it was made for.
pub struct Shared {
    pub renderer: Renderer,
    envs: Vec<(String, Arc<ibl::GpuEnvironment>)>,
}

/// Environments a batch keeps for later scenarios (each a few MB of cubes on the device).
const KEPT_ENVIRONMENTS: usize = 4;

impl From<Renderer> for Shared {
    fn from(renderer: Renderer) -> Shared {
        Shared { renderer, envs: Vec::new() }
    }
}

/// What the GPU environment of `scene` under `settings` is made from: whether one is
/// needed, its source, transform and sun split (by the sun found: the same source gives
/// the same), and the precompute parameters.
fn env_key(scene: &Scene, settings: &FrameSettings) -> String {
    let needs = settings.ibl != IblMode::Off || matches!(settings.background, super::Background::Env | super::Background::Blur);
    let env = scene.environment.as_ref().map(|e| (&e.source, e.transform, e.split.as_ref().map(|s| &s.sun)));
    format!("{needs} {env:?} {:?}", settings.ibl_params)
}
