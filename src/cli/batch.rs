//! `kagami batch SCENARIOS.json`: a regression suite in one process. The file has the
//! shape of the Khronos glTF Render Fidelity configuration; each scenario becomes the
//! argument vector `kagami render` parses (so every render flag works here), is rendered
//! with one shared Vulkan context and pipeline cache, and is judged against its golden
//! by a tolerance preset (report/compare.rs). Writes each frame (PNG, EXR), report.md,
//! a self-contained report.html and, with --junit, JUnit XML.

use super::args::{DeviceArgs, RenderArgs};
use super::scenario::{load, render_args, to_argv, Scenario};
use super::render::{check_device, resolve, Resolved};
use super::{with_context, Failure};
use crate::render;
use crate::report::compare::{self, Metrics, Tolerance};
use clap::Args;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Exit status when some scenario failed its tolerance (0: all passed, 2: bad input).
pub const EXIT_SOME_FAILED: u8 = 4;

#[derive(Args, Debug, Clone)]
pub struct BatchArgs {
    /// The scenario file (`{"scenarios": [...]}`), or the name of one kagami ships:
    /// builtin (the built-in scenes), book (the chapter's samples), gltf-samples.
    pub scenarios: String,
    /// Where the frames, difference images and reports go.
    #[arg(long, default_value = "out/batch")]
    pub out: PathBuf,
    /// The golden PNGs, NAME.png [default: goldens/ beside the scenario file].
    #[arg(long)]
    pub goldens: Option<PathBuf>,
    /// Write every scenario's frame as its golden and exit 0.
    #[arg(long)]
    pub update: bool,
    /// Also write JUnit XML here (one testcase per scenario).
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Only scenarios whose name contains this.
    #[arg(long)]
    pub filter: Option<String>,
    /// Each frame's EXR beside its PNG: f32 (the linear frame as the shader wrote it),
    /// half (16-bit floats rounded to nearest even on the GPU, half the bytes to read back
    /// and write), or none (the PNG only; the judging reads only the PNG).
    #[arg(long, value_name = "f32|half|none", default_value = "f32", value_parser = parse_exr)]
    pub exr: BatchExr,
    #[command(flatten)]
    pub device: DeviceArgs,
}

/// `batch --exr`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BatchExr {
    F32,
    Half,
    None,
}

fn parse_exr(s: &str) -> Result<BatchExr, String> {
    match s {
        "f32" => Ok(BatchExr::F32),
        "half" => Ok(BatchExr::Half),
        "none" => Ok(BatchExr::None),
        _ => Err(format!("'{s}' is not f32, half or none")),
    }
}

/// One scenario's result, for the reports.
struct Outcome {
    name: String,
    tolerance: Tolerance,
    metrics: Option<Metrics>,
    passed: bool,
    /// The scenario could not be rendered (its model or settings were refused): bad input.
    error: bool,
    /// Why it failed without metrics (no golden, wrong size), or a note.
    note: Option<String>,
    /// Load, set-up, draw and readback of the frame.
    render_s: f64,
    /// render_s plus writing and judging it.
    seconds: f64,
    files: Files,
}

#[derive(Default)]
struct Files {
    actual: Option<PathBuf>,
    golden: Option<PathBuf>,
    heat: Option<PathBuf>,
    flip: Option<PathBuf>,
}

fn save(path: &Path, w: u32, h: u32, rgba: &[u8]) -> Result<(), Failure> {
    crate::output::write_png_rgba8(path, w, h, rgba).map_err(|e| Failure::other(e.to_string()))
}

/// The frame as the PNG shows it, alpha = coverage (0 where the background shows), so a
/// golden written by `--update` carries the fidelity metric's domain.
fn display_with_coverage(frame: &crate::vk::Readback, color: render::ColorMode) -> Vec<u8> {
    // The GPU's display pass made it already (with render::display::Alpha::Coverage).
    if let Some(rgba) = &frame.display {
        return rgba.clone();
    }
    let mut rgba = crate::output::display_rgba8(frame, color);
    for (px, src) in rgba.chunks_exact_mut(4).zip(frame.rgba.chunks_exact(4)) {
        px[3] = if src[3] > 0.0 { 255 } else { 0 };
    }
    rgba
}

/// What the rendering loop hands the judging thread.
enum Judge<'a> {
    /// A scenario already decided (it could not be rendered).
    Done(Outcome),
    /// A drawn frame, still in its display slot: the worker reads it out (on lavapipe,
    /// makes its RGBA8 too) while the render loop draws the next scenario into the other.
    Frame { scenario: &'a Scenario, tolerance: Tolerance, frame: render::DeferredFrame, color: render::ColorMode, render_s: f64 },
}

impl Outcome {
    fn new(s: &Scenario, tolerance: Tolerance) -> Outcome {
        Outcome { name: s.name.clone(), tolerance, metrics: None, passed: false, error: false, note: None, render_s: 0.0, seconds: 0.0, files: Files::default() }
    }
}

/// Writes a scenario's frame (PNG, EXR) and judges it against its golden, or with
/// `--update` writes the golden.
fn judge(args: &BatchArgs, goldens: &Path, s: &Scenario, tolerance: Tolerance, frame: &crate::vk::Readback, color: render::ColorMode, render_s: f64) -> Result<Outcome, Failure> {
    let t0 = Instant::now();
    let mut o = Outcome::new(s, tolerance);
    let rgba = display_with_coverage(frame, color);
    let (w, h) = (frame.width, frame.height);
    let actual = args.out.join(format!("{}.png", s.name));
    save(&actual, w, h, &rgba)?;
    let exr = args.out.join(format!("{}.exr", s.name));
    match (&frame.half, args.exr) {
        (_, BatchExr::None) => {}
        (Some(half), _) => crate::output::write_exr_half(&exr, w, h, half)?,
        (None, _) => crate::output::write_exr(&exr, frame)?,
    }
    let golden_name = s.golden.clone().unwrap_or_else(|| s.name.clone());
    let golden_path = goldens.join(format!("{golden_name}.png"));
    o.files.actual = Some(actual);
    if args.update {
        if s.golden.is_none() {
            save(&golden_path, w, h, &rgba)?;
            o.note = Some(format!("golden written to {}", golden_path.display()));
        } else {
            o.note = Some(format!("compares with {golden_name}.png, not written"));
        }
        o.passed = true;
    } else {
        match image::open(&golden_path) {
            Err(e) => o.note = Some(format!("no golden {}: {e} (run with --update to create it)", golden_path.display())),
            Ok(g) => {
                let g = g.to_rgba8();
                if g.dimensions() != (w, h) {
                    o.note = Some(format!("golden {} is {}x{}, frame is {w}x{h}", golden_path.display(), g.width(), g.height()));
                } else {
                    let (m, flip_map) = compare::measure_with_flip_map(&rgba, g.as_raw(), w, h);
                    let heat = args.out.join(format!("{}-diff.png", s.name));
                    save(&heat, w, h, &compare::heat_map(&rgba, g.as_raw()))?;
                    let flip = args.out.join(format!("{}-flip.png", s.name));
                    save(&flip, w, h, &flip_map)?;
                    o.passed = m.passes(&tolerance);
                    o.metrics = Some(m);
                    o.files.golden = Some(golden_path.clone());
                    o.files.heat = Some(heat);
                    o.files.flip = Some(flip);
                }
            }
        }
    }
    o.render_s = render_s;
    o.seconds = render_s + t0.elapsed().as_secs_f64();
    Ok(o)
}

pub fn run(args: &BatchArgs) -> Result<(), Failure> {
    let t_start = Instant::now();
    let (file, dir, shown) = load(&args.scenarios)?;
    let default_tolerance = match &file.tolerance {
        Some(v) => Tolerance::from_json(v).map_err(|e| Failure::bad_input(format!("{shown}: {e}")))?,
        None => Tolerance::preset("renderdiff").map_err(Failure::bad_input)?,
    };
    let goldens = args.goldens.clone().unwrap_or_else(|| dir.join("goldens"));
    // Every scenario is turned into render arguments and resolved before the device
    // starts: a bad field fails the run with exit 2 before any frame.
    let mut jobs = Vec::new();
    for s in file.scenarios.iter().filter(|s| args.filter.as_ref().is_none_or(|f| s.name.contains(f.as_str()))) {
        let tolerance = match &s.tolerance {
            Some(v) => Tolerance::from_json(v).map_err(|e| Failure::bad_input(format!("{shown}: scenario '{}': {e}", s.name)))?,
            None => default_tolerance,
        };
        let argv = to_argv(s, &dir);
        let ra = render_args(s, &argv, &shown)?;
        jobs.push((s, tolerance, ra));
    }
    if jobs.is_empty() {
        return Err(Failure::bad_input(format!("{shown}: no scenario to run")));
    }
    std::fs::create_dir_all(&args.out).map_err(|e| Failure::other(format!("{}: {e}", args.out.display())))?;
    if args.update {
        std::fs::create_dir_all(&goldens).map_err(|e| Failure::other(format!("{}: {e}", goldens.display())))?;
    }
    let device_name = std::cell::RefCell::new(String::new());
    let mut shared = Shared::default();
    let outcomes = with_context(&args.device, |ctx| {
        let shared = &mut shared;
        *device_name.borrow_mut() = ctx.device.info.name.clone();
        // The frames are judged (PNG and EXR encoded, compared, FLIP) on worker threads
        // while the next scenarios render; at most `workers` frames wait for a worker (the
        // render loop blocks beyond that, so memory stays bounded); results are printed and
        // returned in the file's order.
        let workers = judge_workers();
        let (send, receive) = std::sync::mpsc::sync_channel::<(usize, Judge)>(workers);
        let receive = std::sync::Mutex::new(receive);
        let stop = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|scope| {
            let (done, results) = std::sync::mpsc::channel::<(usize, Result<Outcome, Failure>)>();
            let goldens = &goldens;
            for _ in 0..workers {
                let (receive, done) = (&receive, done.clone());
                scope.spawn(move || loop {
                    // The lock is held only while taking a job, not while judging it.
                    let job = match receive.lock() {
                        Ok(r) => r.recv(),
                        Err(_) => return,
                    };
                    let Ok((i, job)) = job else { return };
                    let o = match job {
                        Judge::Done(o) => Ok(o),
                        Judge::Frame { scenario, tolerance, frame, color, render_s } => match frame.read() {
                            Ok(frame) => judge(args, goldens, scenario, tolerance, &frame, color, render_s),
                            Err(e) => Err(e.into()),
                        },
                    };
                    if done.send((i, o)).is_err() {
                        return;
                    }
                });
            }
            drop(done);
            let stop_ref = &stop;
            let collector = scope.spawn(move || -> Result<Vec<Outcome>, Failure> {
                let mut slots: Vec<Option<Outcome>> = Vec::new();
                let mut printed = 0;
                let mut first_error = None;
                for (i, o) in results {
                    match o {
                        Ok(o) => {
                            if slots.len() <= i {
                                slots.resize_with(i + 1, || None);
                            }
                            slots[i] = Some(o);
                            while let Some(Some(o)) = slots.get(printed) {
                                println!("{}", summary_line(o));
                                printed += 1;
                            }
                        }
                        Err(f) => {
                            stop_ref.store(true, std::sync::atomic::Ordering::Relaxed);
                            first_error.get_or_insert(f);
                        }
                    }
                }
                match first_error {
                    Some(f) => Err(f),
                    None => Ok(slots.into_iter().flatten().collect()),
                }
            });
            // The renderer of the last scenario, reused by the next one when the two differ
            // in their camera alone (pipelines, uploads, environment and targets paid once).
            let mut cached: Option<(String, render::Offscreen)> = None;
            // Otherwise the next renderer starts from the last one's pipelines and from
            // every texture uploaded so far (matched by content).
            let mut renderer: Option<render::Renderer> = None;
            let mut textures = render::TextureCache::new();
            // The next scenario's model is loaded (files read, images decoded, mips made)
            // on a thread of its own while this one renders; at most one loaded scenario
            // waits, so memory stays bounded. Dropping `loaded` stops the loader.
            let (load_send, loaded) = std::sync::mpsc::sync_channel::<(Result<Resolved, Failure>, f64)>(1);
            let jobs_ref = &jobs;
            scope.spawn(move || {
                for (_, _, ra) in jobs_ref {
                    let t = Instant::now();
                    let r = resolve(ra);
                    if load_send.send((r, t.elapsed().as_secs_f64())).is_err() {
                        return;
                    }
                }
            });
            for (index, (s, tolerance, ra)) in jobs.iter().enumerate() {
                if stop.load(std::sync::atomic::Ordering::Relaxed) {
                    break; // a worker failed: its error is returned below
                }
                let Ok((resolved, load_s)) = loaded.recv() else {
                    return Err(Failure::other("the model loading thread stopped"));
                };
                let t0 = Instant::now();
                // A model the loader refuses, or settings the device lacks, fail this
                // scenario (an error in the reports, exit 2 at the end); the suite goes on.
                let resolved = resolved.and_then(|r| check_device(ctx, &r.settings).map(|_| r));
                let Resolved { scene, mut settings } = match resolved {
                    Ok(r) => r,
                    Err(f) if f.code == super::EXIT_BAD_INPUT => {
                        let mut o = Outcome::new(s, *tolerance);
                        o.error = true;
                        o.note = Some(f.message);
                        o.seconds = load_s + t0.elapsed().as_secs_f64();
                        let _ = send.send((index, Judge::Done(o)));
                        continue;
                    }
                    Err(f) => return Err(f),
                };
                // The PNG's RGBA8 (coverage alpha) and the EXR's values (--exr) come from the GPU.
                settings.outputs = Some(render::display::Outputs { rgba8: Some(render::display::Alpha::Coverage), linear: args.exr != BatchExr::None, half: args.exr == BatchExr::Half });
                let key = reuse_key(ra, &settings);
                if cached.as_ref().map(|(k, _)| k) != Some(&key) {
                    // The old frame's memory goes first; its pipelines stay.
                    if let Some((_, old)) = cached.take() {
                        renderer = Some(old.into_renderer());
                    }
                    let off = render::Offscreen::with_shared(ctx, &scene, &settings, renderer.take(), Some(&mut textures))?;
                    super::render::print_warnings(&off.stats.upload.warnings);
                    shared.pipelines_built += off.stats.pipelines_built.len();
                    shared.textures_uploaded += off.stats.upload.textures;
                    shared.renderers += 1;
                    cached = Some((key, off));
                }
                let Some((_, off)) = cached.as_mut() else { unreachable!("set just above") };
                let (frame, ..) = off.draw_deferred(&scene)?;
                let job = Judge::Frame { scenario: s, tolerance: *tolerance, frame, color: settings.color, render_s: load_s + t0.elapsed().as_secs_f64() };
                if send.send((index, job)).is_err() {
                    break; // the workers stopped: the error is returned below
                }
            }
            drop(send);
            shared.textures_reused = textures.reused;
            collector.join().map_err(|_| Failure::other("the comparison thread panicked"))?
        })
    })?;
    let total = t_start.elapsed().as_secs_f64();
    let device = device_name.into_inner();
    let failed = outcomes.iter().filter(|o| !o.passed).count();
    write_markdown(&args.out.join("report.md"), &outcomes, &shown, &device, total)?;
    write_html(&args.out.join("report.html"), &outcomes, &shown, &device, total)?;
    if let Some(j) = &args.junit {
        write_junit(j, &outcomes, total)?;
    }
    println!("{} scenario(s), {} passed, {failed} failed, {total:.2} s on {device}; report {}", outcomes.len(), outcomes.len() - failed, args.out.join("report.html").display());
    println!(
        "shared across scenarios: {} renderer(s) built {} pipeline(s) in all; {} texture(s) uploaded, {} reused from earlier scenarios",
        shared.renderers, shared.pipelines_built, shared.textures_uploaded, shared.textures_reused
    );
    let errors = outcomes.iter().filter(|o| o.error).count();
    if errors > 0 {
        let why: Vec<String> = outcomes.iter().filter(|o| o.error).map(|o| format!("scenario '{}': {}", o.name, o.note.as_deref().unwrap_or(""))).collect();
        Err(Failure::bad_input(format!("{errors} scenario(s) could not be rendered:\n  {}", why.join("\n  "))))
    } else if failed == 0 {
        Ok(())
    } else {
        let names: Vec<&str> = outcomes.iter().filter(|o| !o.passed).map(|o| o.name.as_str()).collect();
        Err(Failure { code: EXIT_SOME_FAILED, message: format!("{failed} scenario(s) failed: {}", names.join(", ")) })
    }
}

fn verdict(o: &Outcome) -> &'static str {
    if o.error {
        "ERROR"
    } else if o.passed {
        "ok"
    } else {
        "FAILED"
    }
}

fn metrics_text(m: &Metrics) -> String {
    format!(
        "max {}/255, {:.3}% differ, {:.3}% over 5/255, mean {:.3}/255, fidelity {:.1} dB, FLIP {:.4}",
        m.max_channel_diff,
        m.differing_pixels as f64 / m.pixels.max(1) as f64 * 100.0,
        m.pixels_over(compare::RENDERDIFF_CHANNEL) as f64 / m.pixels.max(1) as f64 * 100.0,
        m.mean_max_diff,
        m.fidelity_db,
        m.flip_mean
    )
}

/// What one batch process shared between its scenarios, for the summary.
#[derive(Default)]
struct Shared {
    /// Renderers set up (scenarios that differ in more than the camera).
    renderers: usize,
    /// Pipelines built, over all of them (the rest were found in the kept renderer).
    pipelines_built: usize,
    textures_uploaded: usize,
    /// Textures a scenario found already on the GPU (the same texels, from any file).
    textures_reused: usize,
}

/// What decides whether a scenario can reuse the previous one's renderer: its render
/// arguments less the camera (which `Offscreen::draw` may change between frames) and
/// less the output paths, and the resolved frame settings.
fn reuse_key(ra: &RenderArgs, settings: &render::FrameSettings) -> String {
    let mut r = ra.clone();
    (r.camera, r.fov, r.orbit, r.look_at, r.camera_index, r.out, r.exr) = (None, None, None, None, None, None, None);
    format!("{r:?} {settings:?}")
}

/// Threads that judge frames: the host's cores less the one that renders (a CPU driver
/// renders on the rest), at least 1, at most 4.
fn judge_workers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get().saturating_sub(1)).clamp(1, 4)
}

fn summary_line(o: &Outcome) -> String {
    let detail = match (&o.metrics, &o.note) {
        (Some(m), _) => format!("{} [{}]", metrics_text(m), o.tolerance.describe()),
        (None, Some(n)) => n.clone(),
        (None, None) => String::new(),
    };
    format!("{}: {}: {detail} ({:.2} s, of which rendering {:.2} s)", o.name, verdict(o), o.seconds, o.render_s)
}

fn write_text(path: &Path, text: &str) -> Result<(), Failure> {
    std::fs::write(path, text).map_err(|e| Failure::other(format!("{}: {e}", path.display())))
}

fn write_markdown(path: &Path, outcomes: &[Outcome], shown: &str, device: &str, total: f64) -> Result<(), Failure> {
    let mut md = format!("# kagami batch {shown}\n\nDevice: {device}. {} scenario(s) in {total:.2} s.\n\n", outcomes.len());
    md.push_str("| scenario | result | tolerance | measures |\n|---|---|---|---|\n");
    for o in outcomes {
        let m = o.metrics.as_ref().map(metrics_text).or(o.note.clone()).unwrap_or_default();
        md.push_str(&format!("| {} | {} | {} | {m} |\n", o.name, verdict(o), o.tolerance.describe()));
    }
    md.push_str("\nfidelity: 10 log10(mean pixelmatch YIQ delta / 35215) over the pixels covered in the frame or the golden (the RMS YIQ distance relative to its maximum, in dB).\n");
    write_text(path, &md)
}

/// Standard base64 (RFC 4648), for images embedded in report.html.
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        for i in 0..4 {
            if i <= c.len() {
                out.push(A[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn img_tag(path: &Option<PathBuf>, alt: &str) -> String {
    match path.as_ref().and_then(|p| std::fs::read(p).ok()) {
        Some(bytes) => format!("<img alt=\"{alt}\" title=\"{alt}\" src=\"data:image/png;base64,{}\">", base64(&bytes)),
        None => format!("<span class=\"none\">no {alt}</span>"),
    }
}

fn write_html(path: &Path, outcomes: &[Outcome], shown: &str, device: &str, total: f64) -> Result<(), Failure> {
    let failed = outcomes.iter().filter(|o| !o.passed).count();
    let mut h = format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>kagami batch {t}</title><style>\
         body{{font-family:sans-serif;margin:1em}} td{{vertical-align:top;padding:4px}} img{{max-width:320px;image-rendering:pixelated;background:#000}}\
         .ok{{color:#070}} .FAILED{{color:#b00;font-weight:bold}} .none{{color:#888}}</style></head><body>\
         <h1>kagami batch {t}</h1><p>Device: {d}. {n} scenario(s), {failed} failed, {total:.2} s.</p>\
         <table><tr><th>scenario</th><th>actual</th><th>golden</th><th>difference (full scale {fs}/255)</th><th>FLIP</th></tr>\n",
        t = escape(shown),
        d = escape(device),
        n = outcomes.len(),
        fs = compare::HEAT_FULL_SCALE
    );
    for o in outcomes {
        let m = o.metrics.as_ref().map(metrics_text).or(o.note.clone()).unwrap_or_default();
        h.push_str(&format!(
            "<tr><td><b>{}</b><br><span class=\"{v}\">{v}</span><br>{}<br><small>{}</small></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(&o.name),
            escape(&m),
            escape(&o.tolerance.describe()),
            img_tag(&o.files.actual, "actual"),
            img_tag(&o.files.golden, "golden"),
            img_tag(&o.files.heat, "difference"),
            img_tag(&o.files.flip, "FLIP map"),
            v = verdict(o)
        ));
    }
    h.push_str("</table></body></html>\n");
    write_text(path, &h)
}

fn write_junit(path: &Path, outcomes: &[Outcome], total: f64) -> Result<(), Failure> {
    let failed = outcomes.iter().filter(|o| !o.passed).count();
    let errors = outcomes.iter().filter(|o| o.error).count();
    let mut x = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites><testsuite name=\"kagami batch\" tests=\"{}\" failures=\"{}\" errors=\"{errors}\" time=\"{total:.3}\">\n",
        outcomes.len(),
        failed - errors
    );
    for o in outcomes {
        x.push_str(&format!("  <testcase classname=\"kagami.batch\" name=\"{}\" time=\"{:.3}\"", escape(&o.name), o.seconds));
        if o.passed {
            x.push_str("/>\n");
        } else if o.error {
            x.push_str(&format!(">\n    <error message=\"{}\"/>\n  </testcase>\n", escape(&summary_line(o))));
        } else {
            x.push_str(&format!(">\n    <failure message=\"{}\"/>\n  </testcase>\n", escape(&summary_line(o))));
        }
    }
    x.push_str("</testsuite></testsuites>\n");
    write_text(path, &x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_examples() {
        for (i, o) in [("", ""), ("f", "Zg=="), ("fo", "Zm8="), ("foo", "Zm9v"), ("foob", "Zm9vYg=="), ("fooba", "Zm9vYmE="), ("foobar", "Zm9vYmFy")] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }

}
