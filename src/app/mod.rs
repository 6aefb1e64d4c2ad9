//! `kagami view`: the interactive window. The event loop (winit), input and script
//! handling, shader hot reload; the GPU side is in `window.rs`.

pub mod gamepad;
pub mod memory;
pub mod input;
pub mod script;
mod timings;
pub mod watch;
pub mod window;

use crate::brdf::ShadingModel;
use crate::render::present::HDR_FORMAT;
use crate::output::ColorMode;
use crate::render::VariantKey;
use crate::scene::Scene;
use crate::vk::{DeviceChoice, MessageCounts, PresentMode};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};
use timings::{median, push_sample, Timings};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Render(#[from] crate::render::Error),
    #[error(transparent)]
    Vk(#[from] crate::vk::Error),
    #[error("{0}")]
    Window(String),
    #[error("{file}:{line}: {msg}")]
    Script { file: String, line: usize, msg: String },
    #[error("{path}: {msg}")]
    Io { path: String, msg: String },
    #[error("{0}")]
    Scene(String),
}

pub type Result<V, E = Error> = std::result::Result<V, E>;

/// One thing a person (or a script, or a gamepad) does to the view.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    Orbit { yaw_deg: f32, pitch_deg: f32 },
    Dolly(f32),
    Pan { dx: f32, dy: f32 },
    RotateLights(f32),
    NextModel,
    Shading(ShadingModel),
    ToggleColor,
    ResetCamera,
    /// A PNG of the next drawn frame, at the path or a generated name.
    Screenshot(Option<PathBuf>),
    Resize(u32, u32),
    Minimize,
    Restore,
    /// Play (true) or pause the model's animations.
    Play(bool),
    TogglePlay,
    /// Move the animation time by this many seconds (wrapping around the duration).
    SeekBy(f32),
    /// Set the animation time, in seconds.
    SeekTo(f32),
    Quit,
}

/// Seconds one comma/period press moves the animation: a frame at 30 frames a second.
pub const PLAYBACK_STEP_S: f32 = 1.0 / 30.0;
/// Seconds a frame advances playing animations in `--frames` mode: a fixed step, so that
/// a scripted session shows the same pose at the same frame on any machine.
pub const FRAMES_MODE_STEP_S: f32 = 1.0 / 60.0;

/// The animation clock of the model shown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Playback {
    pub time: f32,
    pub playing: bool,
    /// The time last posed (None: not posed since the model was loaded).
    posed: Option<f32>,
}

impl Playback {
    pub fn new(time: f32, playing: bool) -> Playback {
        Playback { time, playing, posed: None }
    }

    /// `time` moved by `dt`, wrapped into [0, duration) (an animation loops).
    pub fn advance(&mut self, dt: f32, duration: f32) {
        self.time = if duration > 0.0 { (self.time + dt).rem_euclid(duration) } else { 0.0 };
    }
}

/// Loads a SCENE argument (a built-in name or a model file).
pub type SceneLoader = Box<dyn Fn(&str) -> Result<Scene, String>>;

/// Everything `kagami view` was asked for.
pub struct ViewOptions {
    /// The model list (Space/Tab cycles through it); never empty.
    pub models: Vec<String>,
    /// `--background` (None: env when the scene has an environment, else transparent).
    pub background: Option<crate::render::Background>,
    /// `--multiscatter`.
    pub multiscatter: bool,
    /// `--shadows` (None: the shading model's default, render::shadows_by_default).
    pub shadows: Option<bool>,
    /// `--shadow-map-size` and `--shadow-cascades` (their `enabled` unused).
    pub shadow_settings: crate::render::ShadowSettings,
    /// `--ao` (None: the shading model's default, render::ao_by_default).
    pub ao: Option<crate::render::AoMode>,
    /// `--ao-radius` (its `mode` unused).
    pub ao_settings: crate::render::AoSettings,
    pub shading: ShadingModel,
    /// None: the shading model's default (linear for standard, book otherwise).
    pub color: Option<ColorMode>,
    pub size: (u32, u32),
    pub device: DeviceChoice,
    pub validation: bool,
    pub present_mode: PresentMode,
    /// The shader folder to watch and recompile, with --watch.
    pub watch: Option<PathBuf>,
    pub frames: Option<u64>,
    pub screenshot: Option<PathBuf>,
    pub script: Option<script::Script>,
    /// `--integrator path`: the path tracer's settings (spp: where accumulation stops).
    pub path: Option<crate::render::path::PathSettings>,
    /// `--time` (where playback starts) and `--paused`.
    pub playback: Playback,
}

/// How long a script's wait-file / wait-reload may hold the frame counter.
const SCRIPT_WAIT_LIMIT: Duration = Duration::from_secs(30);
struct App {
    opts: ViewOptions,
    loader: SceneLoader,
    window: Option<Arc<Window>>,
    gpu: Option<window::WindowGpu>,
    counts: Option<Arc<MessageCounts>>,
    scene: Option<Scene>,
    /// The current model's own camera (R returns to it).
    home_camera: Option<crate::scene::Camera>,
    model: usize,
    shading: ShadingModel,
    color: ColorMode,
    pointer: input::Pointer,
    gamepad: gamepad::Gamepad,
    watcher: Option<watch::Watcher>,
    reload_attempts: u64,
    reloads_seen: u64,
    wait_since: Option<Instant>,
    frame: u64,
    /// Frames actually drawn and presented (a minimized window counts frames only).
    drawn: u64,
    pending_shot: Option<PathBuf>,
    times: Timings,
    playback: Playback,
    error: Option<Error>,
    quitting: bool,
}

impl App {
    fn load_model(&mut self, index: usize) -> Result<()> {
        let name = &self.opts.models[index];
        let scene = (self.loader)(name).map_err(Error::Scene)?;
        if let Some(gpu) = &mut self.gpu {
            gpu.set_scene(&scene, self.color)?;
        }
        self.model = index;
        self.home_camera = Some(scene.camera);
        self.playback = Playback { posed: None, ..self.opts.playback };
        if scene.animation.as_ref().is_some_and(|a| a.duration() > 0.0) && self.opts.path.is_some() {
            eprintln!("kagami view: note: the path tracer draws {} as loaded; its animations play with --integrator raster", scene.name);
            self.playback.playing = false;
        }
        self.scene = Some(scene);
        Ok(())
    }

    /// Poses the model at the playback time, when it has animations and the time moved.
    fn pose(&mut self) -> Result<()> {
        let Some(scene) = &mut self.scene else { return Ok(()) };
        if scene.animation.is_none() || self.opts.path.is_some() || self.playback.posed == Some(self.playback.time) {
            return Ok(());
        }
        scene.play(self.playback.time).map_err(|e| Error::Scene(e.to_string()))?;
        self.playback.posed = Some(self.playback.time);
        Ok(())
    }

    fn duration(&self) -> f32 {
        self.scene.as_ref().and_then(|s| s.animation.as_ref()).map_or(0.0, |a| a.duration())
    }

    fn start(&mut self, el: &ActiveEventLoop) -> Result<()> {
        let (w, h) = self.opts.size;
        let attrs = Window::default_attributes().with_title("kagami").with_inner_size(PhysicalSize::new(w, h));
        let window = Arc::new(el.create_window(attrs).map_err(|e| Error::Window(format!("cannot open a window: {e}")))?);
        let mut gpu = window::WindowGpu::new(window.clone(), self.opts.validation, self.opts.device, self.opts.present_mode)?;
        gpu.background = self.opts.background;
        gpu.multiscatter = self.opts.multiscatter;
        gpu.shadows = self.opts.shadows;
        gpu.shadow_settings = self.opts.shadow_settings;
        gpu.ao = self.opts.ao;
        gpu.ao_settings = self.opts.ao_settings;
        gpu.path_settings = self.opts.path;
        self.counts = Some(gpu.ctx.instance.message_counts());
        eprintln!("kagami view: device {} ({}, {})", gpu.ctx.device.info.name, gpu.ctx.device.info.kind, gpu.ctx.device_reason);
        self.gpu = Some(gpu);
        self.window = Some(window);
        if let Some(dir) = self.opts.watch.clone() {
            let watcher = watch::Watcher::new(&dir).map_err(Error::Window)?;
            // The folder may already differ from the embedded shaders: start from it.
            self.watcher = Some(watcher);
            self.reload();
            // That compile was the start, not a reload a script waits for.
            self.reloads_seen = self.reload_attempts;
        }
        self.load_model(0)
    }

    fn reload(&mut self) {
        let (Some(watcher), Some(gpu)) = (&self.watcher, &mut self.gpu) else { return };
        self.reload_attempts += 1;
        match watcher.compile() {
            Ok(shaders) => match gpu.replace_shaders(&shaders) {
                Ok(()) => eprintln!("kagami view: shaders reloaded"),
                Err(e) => eprintln!("kagami view: shader reload failed, keeping the previous pipelines: {e}"),
            },
            Err(msg) => eprintln!("kagami view: shader compilation failed, keeping the previous pipelines:\n{msg}"),
        }
    }

    fn act(&mut self, action: Action, el: &ActiveEventLoop) -> Result<()> {
        let height = self.gpu.as_ref().and_then(|g| g.extent()).map_or(self.opts.size.1, |e| e.1);
        let window = self.window.clone();
        match action {
            Action::Orbit { yaw_deg, pitch_deg } => self.with_camera(|c| input::orbit(c, yaw_deg, pitch_deg)),
            Action::Dolly(f) => self.with_camera(|c| input::dolly(c, f)),
            Action::Pan { dx, dy } => self.with_camera(|c| input::pan(c, dx, dy, height)),
            Action::RotateLights(deg) => {
                if let Some(s) = &mut self.scene {
                    input::rotate_lights(&mut s.lights, deg);
                }
            }
            Action::NextModel => self.load_model((self.model + 1) % self.opts.models.len())?,
            Action::Shading(s) => self.shading = s,
            Action::ToggleColor => {
                self.color = match self.color {
                    ColorMode::Book => ColorMode::Linear,
                    ColorMode::Linear => ColorMode::Book,
                };
                // Colour textures are decoded differently per mode: upload again, keeping the view.
                if let (Some(gpu), Some(scene)) = (&mut self.gpu, &self.scene) {
                    gpu.set_scene(scene, self.color)?;
                }
            }
            Action::ResetCamera => {
                if let Some(home) = self.home_camera {
                    self.with_camera(|c| *c = home);
                }
            }
            Action::Screenshot(path) => {
                let path = path.unwrap_or_else(|| PathBuf::from(format!("kagami-{}-{}.png", std::process::id(), self.frame)));
                self.pending_shot = Some(path);
            }
            Action::Resize(w, h) => {
                if let Some(win) = &window {
                    if let Some(size) = win.request_inner_size(PhysicalSize::new(w, h)) {
                        self.resized(size.width, size.height);
                    }
                }
            }
            Action::Minimize => {
                if let Some(win) = &window {
                    win.set_minimized(true);
                }
                // Some window systems report no size change on minimize (X11 without a
                // window manager does nothing at all): treat it as the zero extent it is.
                self.resized(0, 0);
            }
            Action::Restore => {
                if let Some(win) = &window {
                    win.set_minimized(false);
                    let s = win.inner_size();
                    self.resized(s.width, s.height);
                }
            }
            Action::Play(on) => self.playback.playing = on,
            Action::TogglePlay => self.playback.playing = !self.playback.playing,
            Action::SeekBy(dt) => {
                let d = self.duration();
                self.playback.advance(dt, d);
            }
            Action::SeekTo(t) => {
                let d = self.duration();
                self.playback.time = 0.0;
                self.playback.advance(t, d);
            }
            Action::Quit => self.quit(el),
        }
        Ok(())
    }

    fn with_camera(&mut self, f: impl FnOnce(&mut crate::scene::Camera)) {
        if let Some(s) = &mut self.scene {
            f(&mut s.camera);
        }
    }

    fn resized(&mut self, w: u32, h: u32) {
        if let Some(gpu) = &mut self.gpu {
            gpu.resized(w, h);
        }
    }

    fn quit(&mut self, el: &ActiveEventLoop) {
        // --screenshot without --frames: the last frame before quitting.
        if let (Some(path), None) = (self.opts.screenshot.clone(), self.opts.frames) {
            if !self.quitting {
                self.quitting = true;
                self.pending_shot = Some(path);
                return;
            }
        }
        el.exit();
    }

    /// Runs the script steps due at this frame; false while a wait holds the counter.
    fn run_script(&mut self, el: &ActiveEventLoop) -> Result<bool> {
        loop {
            let Some(step) = self.opts.script.as_ref().and_then(|s| s.peek(self.frame)).cloned() else { return Ok(true) };
            let ready = match &step {
                script::Step::Act(a) => {
                    self.act(a.clone(), el)?;
                    true
                }
                script::Step::WaitFile(p) => p.exists(),
                script::Step::WaitReload => {
                    let done = self.reload_attempts > self.reloads_seen;
                    if done {
                        self.reloads_seen = self.reload_attempts;
                    }
                    done
                }
            };
            if !ready {
                let since = *self.wait_since.get_or_insert_with(Instant::now);
                if since.elapsed() > SCRIPT_WAIT_LIMIT {
                    return Err(Error::Window(format!("script: {step} still waiting after {} s", SCRIPT_WAIT_LIMIT.as_secs())));
                }
                return Ok(false);
            }
            self.wait_since = None;
            if let Some(s) = &mut self.opts.script {
                s.advance();
            }
        }
    }

    fn tick(&mut self, el: &ActiveEventLoop) -> Result<()> {
        let now = Instant::now();
        let dt = self.times.last_frame.map_or(0.0, |t| (now - t).as_secs_f32()).min(0.25);
        if let Some(t) = self.times.last_frame {
            push_sample(&mut self.times.interval_ms, (now - t).as_secs_f64() * 1e3);
        }
        self.times.last_frame = Some(now);
        if self.watcher.as_mut().is_some_and(|w| w.changed()) {
            self.reload();
        }
        let advance = self.run_script(el)?;
        if let Some(a) = self.gamepad.poll(dt) {
            for action in a {
                self.act(action, el)?;
            }
        }
        let rate = self.pointer.held_light_rate();
        if rate != 0.0 {
            self.act(Action::RotateLights(rate * dt), el)?;
        }
        let last = self.opts.frames.is_some_and(|n| self.frame + 1 >= n);
        if last {
            if let Some(p) = &self.opts.screenshot {
                self.pending_shot = Some(p.clone());
            }
        }
        if self.playback.playing && self.opts.path.is_none() {
            let step = if self.opts.frames.is_some() { FRAMES_MODE_STEP_S } else { dt };
            let d = self.duration();
            self.playback.advance(step, d);
        }
        self.pose()?;
        let key = VariantKey::new(self.shading, HDR_FORMAT);
        let (Some(gpu), Some(scene)) = (&mut self.gpu, &self.scene) else { return Ok(()) };
        let drawn = gpu.draw(scene, key, self.color, self.pending_shot.as_deref())?;
        for p in gpu.finished_screenshots(false)? {
            eprintln!("kagami view: screenshot {}", p.display());
        }
        match drawn {
            window::Drawn::Presented { gpu_ms, cpu_ms } => {
                push_sample(&mut self.times.cpu_ms, cpu_ms);
                if let Some(g) = gpu_ms {
                    push_sample(&mut self.times.gpu_ms, g);
                    self.times.title_gpu += g;
                    self.times.title_gpu_n += 1;
                }
                self.times.title_frames += 1;
                self.drawn += 1;
                self.pending_shot = None;
                if self.quitting {
                    el.exit();
                }
            }
            window::Drawn::Skipped => std::thread::sleep(Duration::from_millis(5)),
        }
        self.update_title(now);
        if advance {
            self.frame += 1;
            if self.opts.frames.is_some() && self.frame.is_multiple_of(memory::rss_every()) {
                let (used, reserved) = self.gpu.as_ref().map_or((0, 0), |g| g.ctx.device.memory_in_use());
                let heap = memory::heap_in_use_kb().map_or("n/a".to_string(), |k| k.to_string());
                eprintln!(
                    "kagami view: frame {}: VmRSS {} kB, heap in use {heap} kB, device memory {} kB in use, {} kB reserved",
                    self.frame,
                    memory::resident_kb().unwrap_or(0),
                    used / 1024,
                    reserved / 1024
                );
            }
            if last {
                el.exit();
            }
        }
        Ok(())
    }

    fn fail(&mut self, el: &ActiveEventLoop, e: Error) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        el.exit();
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.window.is_none() {
            if let Err(e) = self.start(el) {
                self.fail(el, e);
            }
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let result = match event {
            WindowEvent::CloseRequested => {
                self.quit(el);
                Ok(())
            }
            WindowEvent::Resized(size) => {
                self.resized(size.width, size.height);
                Ok(())
            }
            WindowEvent::ModifiersChanged(m) => {
                self.pointer.shift = m.state().shift_key();
                Ok(())
            }
            WindowEvent::KeyboardInput { event, .. } => {
                let pressed = event.state == ElementState::Pressed;
                match event.physical_key {
                    PhysicalKey::Code(KeyCode::ArrowLeft) => self.pointer.left_key = pressed,
                    PhysicalKey::Code(KeyCode::ArrowRight) => self.pointer.right_key = pressed,
                    PhysicalKey::Code(code) if pressed && !event.repeat => {
                        if let Some(a) = input::key_action(code) {
                            if let Err(e) = self.act(a, el) {
                                self.fail(el, e);
                            }
                        }
                    }
                    _ => {}
                }
                Ok(())
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let down = state == ElementState::Pressed;
                match button {
                    MouseButton::Left => self.pointer.left = down,
                    MouseButton::Right => self.pointer.right = down,
                    _ => {}
                }
                Ok(())
            }
            WindowEvent::CursorMoved { position, .. } => match self.pointer.moved(position.x, position.y) {
                Some(a) => self.act(a, el),
                None => Ok(()),
            },
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.act(Action::Dolly(input::DOLLY_PER_LINE.powf(lines)), el)
            }
            _ => Ok(()),
        };
        if let Err(e) = result {
            self.fail(el, e);
        }
    }

    fn about_to_wait(&mut self, el: &ActiveEventLoop) {
        if self.error.is_some() || self.gpu.is_none() {
            return;
        }
        if let Err(e) = self.tick(el) {
            self.fail(el, e);
        }
    }
}

/// What a finished `kagami view` reports.
pub struct ViewReport {
    /// Messages the validation layer reported (read after every Vulkan object is gone).
    pub counts: Option<Arc<MessageCounts>>,
    pub frames: u64,
    pub drawn: u64,
    pub gpu_median_ms: Option<f64>,
    pub cpu_median_ms: Option<f64>,
    pub interval_median_ms: Option<f64>,
    pub swapchains: u32,
}

/// Opens the window and runs until Esc, the window closing, `--frames` or `quit`.
pub fn run(opts: ViewOptions, loader: SceneLoader) -> Result<ViewReport> {
    let event_loop = EventLoop::new().map_err(|e| {
        Error::Window(format!("cannot connect to a display: {e} (is DISPLAY set? without a screen run `xvfb-run -a kagami view ...`)"))
    })?;
    event_loop.set_control_flow(ControlFlow::Poll);
    // A preset sets `opts.color` (book) itself; else the shared rule.
    let color = opts.color.unwrap_or(crate::output::default_color(false, opts.shading));
    let playback = opts.playback;
    let mut app = App {
        shading: opts.shading,
        color,
        opts,
        loader,
        window: None,
        gpu: None,
        counts: None,
        scene: None,
        home_camera: None,
        model: 0,
        pointer: input::Pointer::default(),
        gamepad: gamepad::Gamepad::new(),
        watcher: None,
        reload_attempts: 0,
        reloads_seen: 0,
        wait_since: None,
        frame: 0,
        drawn: 0,
        pending_shot: None,
        times: Timings::default(),
        playback,
        error: None,
        quitting: false,
    };
    let ran = event_loop.run_app(&mut app);
    let swapchains = app.gpu.as_ref().map_or(0, |g| g.recreations);
    // The screenshots still being copied or encoded reach the disk first.
    let written = app.gpu.as_mut().map(|g| g.finished_screenshots(true));
    // Destroy every Vulkan object (device idle first) before the window goes.
    app.gpu = None;
    app.window = None;
    if let Some(e) = app.error.take() {
        return Err(e);
    }
    for p in written.transpose()?.unwrap_or_default() {
        eprintln!("kagami view: screenshot {}", p.display());
    }
    ran.map_err(|e| Error::Window(format!("the event loop failed: {e}")))?;
    if let Some(p) = &app.pending_shot {
        return Err(Error::Window(format!("{}: not written: no frame was drawn after the screenshot was asked for (minimized?)", p.display())));
    }
    Ok(ViewReport {
        counts: app.counts.clone(),
        frames: app.frame,
        drawn: app.drawn,
        gpu_median_ms: median(&app.times.gpu_ms),
        cpu_median_ms: median(&app.times.cpu_ms),
        interval_median_ms: median(&app.times.interval_ms),
        swapchains,
    })
}
