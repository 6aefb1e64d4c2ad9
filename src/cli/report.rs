//! `kagami report`: error against run time for every shading model and quality setting.

use super::args::ReportArgs;
use crate::vk::ColorFormat;
use super::render::load_scene_with;
use super::{with_context, Failure};
use crate::render::bench::BenchConfig;
use crate::report::{self, ReportConfig};
use indicatif::{ProgressBar, ProgressStyle};

impl From<report::Error> for Failure {
    fn from(e: report::Error) -> Self {
        match e {
            report::Error::Render(r) => Failure::from(r),
            e => Failure::other(e.to_string()),
        }
    }
}

/// The progress bar on stderr, and the notes printed above it (kept for report.md).
struct Bar {
    bar: ProgressBar,
    notes: Vec<String>,
}

impl report::Progress for Bar {
    fn step(&mut self, done: &str) {
        self.bar.set_message(done.to_string());
        self.bar.inc(1);
    }
    fn note(&mut self, note: &str) {
        if !self.notes.iter().any(|n| n == note) {
            // Suspended so that the note is printed even when the bar is hidden (no terminal).
            self.bar.suspend(|| eprintln!("kagami report: note: {note}"));
            self.notes.push(note.to_string());
        }
    }
}

pub fn run(args: &ReportArgs) -> Result<(), Failure> {
    let names = if args.scenes.is_empty() { vec!["spheres".to_string()] } else { args.scenes.clone() };
    let load = |n: &String| -> Result<(String, crate::scene::Scene), Failure> {
        // A glTF model in the pose --time and --animation ask for (built-in scenes have none).
        let gltf = [".gltf", ".glb"].iter().any(|e| n.to_ascii_lowercase().ends_with(e));
        let opts = crate::scene::gltf::LoadOptions { pose: crate::scene::gltf::PoseOptions { time: args.time, animation: args.animation.clone().unwrap_or_default() }, ..Default::default() };
        if !gltf && args.time.is_some() {
            return Err(Failure::bad_input(format!("--time and --animation pose glTF files; '{n}' is not one")));
        }
        let plain = crate::scene::gltf::LoadOptions::default();
        let (scene, warnings) = load_scene_with(n, None, if gltf { &opts } else { &plain })?;
        super::render::print_warnings(&warnings);
        Ok((n.clone(), scene))
    };
    let scenes = names.iter().map(load).collect::<Result<Vec<_>, Failure>>()?;
    let (width, height) = args.size;
    let env = match args.env.as_deref() {
        None => None,
        Some(e) => {
            let source = crate::scene::env::EnvSource::parse(e).map_err(|m| Failure::bad_input(format!("--env {m}")))?;
            if let crate::scene::env::EnvSource::File(p) = &source {
                if !p.exists() {
                    return Err(Failure::bad_input(format!("--env {}: no such file", p.display())));
                }
            }
            Some((crate::scene::env::SceneEnvironment { source, transform: Default::default(), split: None, loaded: None }, args.env_reference_samples))
        }
    };
    let cfg = ReportConfig { width, height, bench: BenchConfig::linear(args.warmup, args.frames), target: args.target, images: None, env, path_reference: args.reference.0 };
    let mut cfg = cfg;
    let dir = if args.images { args.out.join("images") } else { args.out.clone() };
    std::fs::create_dir_all(&dir).map_err(|e| Failure::other(format!("{}: {e}", dir.display())))?;
    cfg.images = args.images.then_some(dir);
    let command = format!("kagami {}", std::env::args().skip(1).collect::<Vec<_>>().join(" "));
    with_context(&args.device, |ctx| {
        let bar = ProgressBar::new(report::step_count(scenes.len(), cfg.env.is_some()));
        bar.set_style(ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} {msg}").unwrap_or_else(|_| ProgressStyle::default_bar()).progress_chars("=> "));
        let mut progress = Bar { bar, notes: Vec::new() };
        let rows = report::run(ctx, &scenes, &cfg, &mut progress);
        progress.bar.finish_and_clear();
        let rows = rows?;
        let info = &ctx.device.info;
        let device = format!("{} ({}, driver {})", info.name, info.kind, info.driver.trim());
        let mut notes = progress.notes;
        if let Some(load) = load_average() {
            notes.push(format!("load average when the report finished (1, 5, 15 min): {load}"));
        }
        let reference = match args.reference.0 {
            None => "an 8×8 supersampled render to an RGBA32F target".to_string(),
            Some(spp) => format!("the path tracer's frame ({spp} spp, at most {} bounces; shadows, interreflection and the unclamped environment, which no raster setting has: the rows' error includes what the raster leaves out)", crate::render::path::DEFAULT_MAX_BOUNCES),
        };
        let header = report::write::Header { device: &device, command: &command, target: if args.target == ColorFormat::Rgba32f { "RGBA32F" } else { "RGBA16F" }, notes: &notes, reference: &reference };
        let (md, csv, png) = (args.out.join("report.md"), args.out.join("report.csv"), args.out.join("report.png"));
        report::write_markdown(&md, &rows, &header)?;
        report::write_csv(&csv, &rows)?;
        report::plot(&png, &rows, &format!("kagami: error against GPU time ({}, {width}x{height})", info.name))?;
        for p in [&md, &csv, &png] {
            println!("wrote {}", p.display());
        }
        Ok(())
    })
}

/// /proc/loadavg's three load averages (CPU drivers share the CPU with everything else).
fn load_average() -> Option<String> {
    let s = std::fs::read_to_string("/proc/loadavg").ok()?;
    Some(s.split_whitespace().take(3).collect::<Vec<_>>().join(", "))
}
