//! `kagami batch SCENARIOS.json`: a regression suite in one process. The file has the
//! shape of the Khronos glTF Render Fidelity configuration; each scenario becomes the
//! argument vector `kagami render` parses (so every render flag works here), is rendered
//! with one shared Vulkan context and pipeline cache, and is judged against its golden
//! by a tolerance preset (report/compare.rs). Writes each frame (PNG, EXR) and the
//! reports (batch_report.rs).

use super::args::{BatchArgs, BatchExr, RenderArgs};
use super::batch_report::{Measures, Record, Results};
use super::render::{check_device, resolve, Resolved};
use super::batch_path::{against_path, path_reference, PathReference};
use super::scenario::{load, render_args, to_argv, Goldens, Scenario};
use super::{with_context, Failure};
use crate::render;
use crate::report::compare::{self, Metrics, Tolerance};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use super::batch_report::EXIT_SOME_FAILED;

/// Whether the scenario named `name`, of the suite's `names`, is in shard K of N: its
/// index in name order, i, has i mod N = K − 1. Independent of the file's order.
pub(super) fn in_shard(name: &str, names: &[&str], (k, n): (usize, usize)) -> bool {
    let mut sorted: Vec<&str> = names.to_vec();
    sorted.sort_unstable();
    sorted.iter().position(|x| *x == name).is_some_and(|i| i % n == k - 1)
}

fn save(path: &Path, w: u32, h: u32, rgba: &[u8]) -> Result<(), Failure> {
    crate::output::write_png_rgba8(path, w, h, rgba).map_err(|e| Failure::other(e.to_string()))
}

/// The alpha of a scenario's PNG: coverage (0 where the background shows) when nothing is
/// drawn behind the scene, so that a golden carries the fidelity metric's domain; 1 where
/// a background (the sky of `renderSkybox`, a colour) is drawn, which is then part of the
/// picture and of the comparison.
fn png_alpha(background: render::Background) -> render::display::Alpha {
    match background {
        render::Background::Transparent => render::display::Alpha::Coverage,
        _ => render::display::Alpha::Opaque,
    }
}

/// The frame as the PNG shows it, with `alpha`.
pub(super) fn display_rgba8(frame: &crate::vk::Readback, color: crate::output::ColorMode, alpha: render::display::Alpha) -> Vec<u8> {
    // The GPU's display pass made it already.
    if let Some(rgba) = &frame.display {
        return rgba.clone();
    }
    let mut rgba = crate::output::display_rgba8(frame, color);
    for (px, src) in rgba.chunks_exact_mut(4).zip(frame.rgba.chunks_exact(4)) {
        px[3] = match alpha {
            render::display::Alpha::Coverage if src[3] <= 0.0 => 0,
            _ => 255,
        };
    }
    rgba
}

/// What the rendering loop hands the judging thread.
enum Judge<'a> {
    /// A scenario already decided (it could not be rendered).
    Done(Record),
    /// A drawn frame, still in its display slot: the worker reads it out (on lavapipe,
    /// makes its RGBA8 too) while the render loop draws the next scenario into the other.
    /// With `--reference path`, the path-traced frame to report it against.
    Frame { job: &'a Job<'a>, frame: render::DeferredFrame, color: crate::output::ColorMode, alpha: render::display::Alpha, render_s: f64, warnings: Vec<String>, path: Option<PathReference> },
}

/// A scenario ready to render: its render arguments and how it is judged.
pub(super) struct Job<'a> {
    pub(super) scenario: &'a Scenario,
    tolerance: Tolerance,
    strict: bool,
    pub(super) args: RenderArgs,
}

impl Job<'_> {
    fn record(&self) -> Record {
        Record { name: self.scenario.name.clone(), tolerance: self.tolerance.describe(), strict: self.strict, ..Default::default() }
    }
}

fn measures(m: &Metrics) -> Measures {
    Measures {
        max_channel_diff: m.max_channel_diff,
        over_renderdiff_fraction: m.pixels_over(compare::RENDERDIFF_CHANNEL) as f64 / m.pixels.max(1) as f64,
        mean_max_diff: m.mean_max_diff,
        fidelity_db: m.fidelity_db.is_finite().then_some(m.fidelity_db),
        flip_mean: m.flip_mean,
    }
}

/// Where the judging writes and reads.
struct Places<'a> {
    out: &'a Path,
    goldens: &'a Goldens,
    update: bool,
    exr: BatchExr,
}

/// Writes a scenario's frame (PNG, EXR) and judges it against its golden, or with
/// `--update` writes the golden.
fn judge(at: &Places, job: &Job, frame: &crate::vk::Readback, color: crate::output::ColorMode, alpha: render::display::Alpha, render_s: f64, warnings: Vec<String>) -> Result<Record, Failure> {
    let t0 = Instant::now();
    let s = job.scenario;
    let mut o = job.record();
    let rgba = display_rgba8(frame, color, alpha);
    let (w, h) = (frame.width, frame.height);
    let file = |suffix: &str| PathBuf::from(format!("{}{suffix}.png", s.name));
    save(&at.out.join(file("")), w, h, &rgba)?;
    let exr = at.out.join(format!("{}.exr", s.name));
    match (&frame.half, at.exr) {
        (_, BatchExr::None) => {}
        (Some(half), _) => crate::output::write_exr_half(&exr, w, h, half)?,
        (None, _) => crate::output::write_exr(&exr, frame)?,
    }
    let golden_name = s.golden.clone().unwrap_or_else(|| s.name.clone());
    o.actual = Some(file(""));
    if at.update {
        let Goldens::Dir(dir) = at.goldens else { unreachable!("run refuses --update without --goldens") };
        if s.golden.is_none() {
            let path = dir.join(format!("{golden_name}.png"));
            save(&path, w, h, &rgba)?;
            o.note = Some(format!("golden written to {}", path.display()));
        } else {
            o.note = Some(format!("compares with {golden_name}.png, not written"));
        }
        o.passed = true;
    } else {
        match at.goldens.read(&golden_name).and_then(|bytes| image::load_from_memory(&bytes).map_err(|e| format!("golden '{golden_name}' ({}): {e}", at.goldens.describe()))) {
            Err(e) => o.note = Some(e),
            Ok(g) => {
                let g = g.to_rgba8();
                if g.dimensions() != (w, h) {
                    o.note = Some(format!("golden '{golden_name}' ({}) is {}x{}, frame is {w}x{h}", at.goldens.describe(), g.width(), g.height()));
                } else {
                    let (m, flip_map) = compare::measure_with_flip_map(&rgba, g.as_raw(), w, h);
                    save(&at.out.join(file("-diff")), w, h, &compare::heat_map(&rgba, g.as_raw()))?;
                    save(&at.out.join(file("-flip")), w, h, &flip_map)?;
                    o.golden = Some(match at.goldens {
                        Goldens::Dir(d) => std::fs::canonicalize(d.join(format!("{golden_name}.png"))).unwrap_or_else(|_| d.join(format!("{golden_name}.png"))),
                        // Built in: a copy beside the frame, for the report and the user.
                        Goldens::Shipped(_) => {
                            save(&at.out.join(file("-golden")), w, h, g.as_raw())?;
                            file("-golden")
                        }
                    });
                    o.passed = m.passes(&job.tolerance);
                    o.measures_text = Some(metrics_text(&m));
                    o.measures = Some(measures(&m));
                    o.heat = Some(file("-diff"));
                    o.flip = Some(file("-flip"));
                }
            }
        }
    }
    if job.strict && !warnings.is_empty() {
        o.passed = false;
    }
    o.warnings = warnings;
    o.render_s = render_s;
    o.seconds = render_s + t0.elapsed().as_secs_f64();
    Ok(o)
}

pub fn run(args: &BatchArgs) -> Result<(), Failure> {
    let t_start = Instant::now();
    if args.out.is_file() {
        return Err(Failure::bad_input(format!("--out {} is a file: batch writes a folder (the frames, their differences and the reports); give a folder", args.out.display())));
    }
    if args.update && args.goldens.is_none() {
        return Err(Failure::bad_input("--update writes goldens only where --goldens DIR says (a shipped suite's are built into kagami; a suite's checkout is not written to)"));
    }
    let suite = load(&args.scenarios, args.models.as_deref())?;
    let file = &suite.file;
    let shown = suite.shown.as_str();
    let default_tolerance = match &file.tolerance {
        Some(v) => Tolerance::from_json(v).map_err(|e| Failure::bad_input(format!("{shown}: {e}")))?,
        None => Tolerance::preset("renderdiff").map_err(Failure::bad_input)?,
    };
    let goldens = args.goldens.clone().map(Goldens::Dir).unwrap_or_else(|| suite.goldens.clone());
    // Every scenario is turned into render arguments before the device starts: a bad
    // field fails the run with exit 2 before any frame.
    let names: Vec<&str> = file.scenarios.iter().map(|s| s.name.as_str()).collect();
    let mut jobs = Vec::new();
    for s in &file.scenarios {
        if args.shard.is_some_and(|k| !in_shard(&s.name, &names, k)) || args.filter.as_ref().is_some_and(|f| !s.name.contains(f.as_str())) {
            continue;
        }
        let tolerance = match &s.tolerance {
            Some(v) => Tolerance::from_json(v).map_err(|e| Failure::bad_input(format!("{shown}: scenario '{}': {e}", s.name)))?,
            None => default_tolerance,
        };
        let argv = to_argv(s, &suite.models);
        let mut ra = render_args(s, &argv, shown)?;
        ra.texture_levels = args.texture_levels;
        jobs.push(Job { scenario: s, tolerance, strict: s.strict.or(file.strict).unwrap_or(args.strict), args: ra });
    }
    if jobs.is_empty() {
        let why = match args.shard {
            Some((k, n)) => format!(" in shard {k}/{n}"),
            None => String::new(),
        };
        return Err(Failure::bad_input(format!("{shown}: no scenario to run{why}")));
    }
    std::fs::create_dir_all(&args.out).map_err(|e| Failure::other(format!("--out {}: {e}", args.out.display())))?;
    if let Goldens::Dir(d) = &goldens {
        if args.update {
            std::fs::create_dir_all(d).map_err(|e| Failure::other(format!("--goldens {}: {e}", d.display())))?;
        }
    }
    let golden_devices = goldens.devices().map_err(Failure::bad_input)?;
    let device_name = std::cell::RefCell::new(String::new());
    let mut shared = Shared::default();
    let records = with_context(&args.device, |ctx| {
        let shared = &mut shared;
        *device_name.borrow_mut() = ctx.device.info.name.clone();
        // Goldens made on another device (their devices.json says which, the folder's or
        // the built-in one) are judged by `kagami golden`'s cross-device criterion
        // (cli/golden.rs), as `kagami golden` judges them.
        if !args.update {
            let (mut others, mut n) = (std::collections::BTreeSet::new(), 0);
            let this = ctx.device.info.name.as_str();
            let unnamed_own = goldens.unnamed_own(this);
            for j in &mut jobs {
                let name = j.scenario.golden.as_ref().unwrap_or(&j.scenario.name);
                let made_on = golden_devices.get(name).map(String::as_str);
                if !super::scenario::golden_is_own(made_on, this, unnamed_own) {
                    others.insert(made_on.unwrap_or(super::golden::GOLDEN_DEVICE).to_string());
                    j.tolerance = Tolerance::CrossDevice;
                    n += 1;
                }
            }
            if !others.is_empty() {
                let on: Vec<&str> = others.iter().map(String::as_str).collect();
                eprintln!("kagami: note: {n} golden(s) in {} were made on {}; on {} they are judged by the cross-device tolerance", goldens.describe(), on.join(", "), ctx.device.info.name);
            }
        }
        let jobs = &jobs;
        let places = Places { out: &args.out, goldens: &goldens, update: args.update, exr: args.exr };
        let places = &places;
        // The frames are judged (PNG and EXR encoded, compared, FLIP) on worker threads
        // while the next scenarios render; at most `workers` frames wait for a worker (the
        // render loop blocks beyond that, so memory stays bounded); results are printed and
        // returned in the file's order.
        let workers = judge_workers();
        let (send, receive) = std::sync::mpsc::sync_channel::<(usize, Judge)>(workers);
        let receive = std::sync::Mutex::new(receive);
        let stop = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|scope| {
            let (done, results) = std::sync::mpsc::channel::<(usize, Result<Record, Failure>)>();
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
                        Judge::Frame { job, frame, color, alpha, render_s, warnings, path } => match frame.read() {
                            Ok(frame) => judge(places, job, &frame, color, alpha, render_s, warnings).map(|mut o| {
                                if let Some(p) = path {
                                    against_path(&mut o, job, &frame, &p, color, alpha);
                                }
                                o
                            }),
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
            let collector = scope.spawn(move || -> Result<Vec<Record>, Failure> {
                let mut slots: Vec<Option<Record>> = Vec::new();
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
                                println!("{}", o.summary_line());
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
            // Otherwise the next renderer starts from the last one's pipelines (and its
            // environment, when it is the same) and from every texture uploaded so far
            // (matched by content).
            let mut renderer: Option<render::Shared> = None;
            let mut textures = render::TextureCache::new();
            // The next scenario's model is loaded (files read, images decoded, mips made)
            // on a thread of its own while this one renders; at most one loaded scenario
            // waits, so memory stays bounded. Dropping `loaded` stops the loader. Its
            // warnings come with it.
            type Loaded = (Result<Resolved, Failure>, f64, Vec<String>);
            let (load_send, loaded) = std::sync::mpsc::sync_channel::<Loaded>(1);
            scope.spawn(move || {
                for job in jobs {
                    let t = Instant::now();
                    let (r, warnings) = crate::diag::capture(|| resolve(&job.args));
                    if load_send.send((r, t.elapsed().as_secs_f64(), warnings)).is_err() {
                        return;
                    }
                }
            });
            for (index, job) in jobs.iter().enumerate() {
                if stop.load(std::sync::atomic::Ordering::Relaxed) {
                    break; // a worker failed: its error is returned below
                }
                let Ok((resolved, load_s, mut warnings)) = loaded.recv() else {
                    return Err(Failure::other("the model loading thread stopped"));
                };
                let t0 = Instant::now();
                // A model the loader refuses, or settings the device lacks, fail this
                // scenario (an error in the reports, exit 2 at the end); the suite goes on.
                let resolved = resolved.and_then(|r| check_device(ctx, &r.settings).map(|_| r));
                let Resolved { scene, mut settings, .. } = match resolved {
                    Ok(r) => r,
                    Err(f) if f.code == super::EXIT_BAD_INPUT => {
                        let mut o = job.record();
                        o.error = true;
                        o.note = Some(f.message);
                        o.warnings = warnings;
                        o.seconds = load_s + t0.elapsed().as_secs_f64();
                        let _ = send.send((index, Judge::Done(o)));
                        continue;
                    }
                    Err(f) => return Err(f),
                };
                // The PNG's RGBA8 and the EXR's values (--exr) come from the GPU.
                let alpha = png_alpha(settings.background);
                settings.outputs = Some(render::display::Outputs { rgba8: Some(alpha), linear: args.exr != BatchExr::None, half: args.exr == BatchExr::Half });
                if job.args.trace.integrator == super::args::Integrator::Path {
                    // The path tracer: its own upload and BVH, no renderer to share.
                    let path = super::path::path_settings(&job.args);
                    let (traced, set_up) = crate::diag::capture(|| render::path::render_path(&ctx.device, &scene, &settings, &path, &mut |_, _, _| {}));
                    warnings.extend(set_up);
                    let traced = traced?;
                    warnings.extend(traced.stats.warnings.iter().cloned());
                    let frame = render::DeferredFrame::Ready(traced.image);
                    let judged = Judge::Frame { job, frame, color: settings.color, alpha, render_s: load_s + t0.elapsed().as_secs_f64(), warnings, path: None };
                    if send.send((index, judged)).is_err() {
                        break;
                    }
                    continue;
                }
                let key = reuse_key(&job.args, &settings);
                // Another model or settings, or textures uploaded for a view that this
                // camera sees closer: a new renderer (its pipelines kept).
                if cached.as_ref().map(|(k, _)| k) != Some(&key) || cached.as_mut().is_some_and(|(_, off)| !off.covers(&scene)) {
                    // The old frame's memory goes first; its pipelines stay.
                    if let Some((_, old)) = cached.take() {
                        renderer = Some(old.into_shared());
                    }
                    let (off, set_up) = crate::diag::capture(|| -> Result<render::Offscreen, Failure> {
                        let off = render::Offscreen::with_shared(ctx, &scene, &settings, renderer.take(), Some(&mut textures))?;
                        super::render::print_warnings(&off.stats.upload.warnings);
                        Ok(off)
                    });
                    let off = off?;
                    warnings.extend(set_up);
                    shared.pipelines_built += off.stats.pipelines_built.len();
                    shared.textures_uploaded += off.stats.upload.textures;
                    shared.renderers += 1;
                    cached = Some((key, off));
                }
                let Some((_, off)) = cached.as_mut() else { unreachable!("set just above") };
                let (frame, ..) = off.draw_deferred(&scene)?;
                let render_s = load_s + t0.elapsed().as_secs_f64();
                let path = match args.reference.0 {
                    Some(spp) => Some(path_reference(ctx, &args.out, job, &scene, &settings, spp)?),
                    None => None,
                };
                let judged = Judge::Frame { job, frame, color: settings.color, alpha, render_s, warnings, path };
                if send.send((index, judged)).is_err() {
                    break; // the workers stopped: the error is returned below
                }
            }
            drop(send);
            shared.textures_reused = textures.reused;
            collector.join().map_err(|_| Failure::other("the comparison thread panicked"))?
        })
    })?;
    // The goldens just written are this device's: devices.json says so for the next run
    // (on another device they are then judged by the cross-device tolerance).
    if let (true, Goldens::Dir(d)) = (args.update, &goldens) {
        let mut devices = golden_devices;
        let made_on = device_name.borrow().clone();
        for (j, r) in jobs.iter().zip(&records) {
            if j.scenario.golden.is_none() && !r.error {
                devices.insert(j.scenario.name.clone(), made_on.clone());
            }
        }
        super::scenario::write_golden_devices(d, &devices).map_err(Failure::other)?;
    }
    let total = t_start.elapsed().as_secs_f64();
    let results = Results {
        suite: shown.to_string(),
        device: device_name.into_inner(),
        total_s: total,
        shard: args.shard.map(|(k, n)| format!("{k}/{n}")),
        scenarios: records,
    };
    results.write(&args.out, args.junit.as_deref())?;
    let n = results.scenarios.len();
    let shard = results.shard.as_ref().map(|s| format!(" (shard {s})")).unwrap_or_default();
    println!("{n} scenario(s){shard}, {} passed, {} failed, {total:.2} s on {}; report {}", n - results.failed(), results.failed(), results.device, args.out.join("report.html").display());
    println!(
        "shared across scenarios: {} renderer(s) built {} pipeline(s) in all; {} texture(s) uploaded, {} reused from earlier scenarios",
        shared.renderers, shared.pipelines_built, shared.textures_uploaded, shared.textures_reused
    );
    results.exit()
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::args::parse_shard;

    #[test]
    fn shards_split_a_suite_by_name_whatever_its_order() {
        let names = ["d", "a", "c", "b", "e"];
        let shard = |k| names.iter().copied().filter(|n| in_shard(n, &names, (k, 2))).collect::<Vec<_>>();
        // Name order a b c d e: indices 0, 2, 4 in shard 1/2; 1, 3 in 2/2.
        assert_eq!(shard(1), ["a", "c", "e"]);
        assert_eq!(shard(2), ["d", "b"]);
        let reordered = ["e", "b", "a", "d", "c"];
        assert!(reordered.iter().all(|n| in_shard(n, &reordered, (1, 2)) == shard(1).contains(n)));
        assert_eq!(parse_shard("2/4"), Ok((2, 4)));
        for bad in ["0/4", "5/4", "2", "a/b", "1/0"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }
}
