//! Golden images as data: `tests/golden/cases.json` lists each case's render arguments
//! and tolerances; `kagami golden` re-renders them and compares, `--update` rewrites
//! them, and every run writes the frames and amplified diff images to `--out`.

use super::args::{Cli, Command, GoldenArgs, RenderArgs};
use super::render::{resolve, Resolved};
use super::{with_context, Failure};
use crate::render;
use clap::Parser;
use std::path::{Path, PathBuf};

/// One golden case.
#[derive(serde::Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: String,
    /// Arguments of `kagami render` (without the program name and `render`).
    pub args: Vec<String>,
    /// Largest allowed difference of any channel of any pixel, in 1/255 steps
    /// [default: the manifest's tolerance].
    #[serde(default)]
    pub max_channel_diff: Option<u8>,
    /// Largest allowed fraction of pixels that differ at all [default: the manifest's].
    #[serde(default)]
    pub max_differing_fraction: Option<f64>,
    /// The golden PNG to compare with (without `.png`), when it is another case's: a case
    /// that must draw what another draws (the compute path against the forward pass)
    /// shares its golden, and `--update` does not rewrite it. Default: the case's name.
    #[serde(default)]
    pub golden: Option<String>,
}

/// The same-device tolerance of every case that sets none: `{"max_channel_diff": 5,
/// "max_differing_fraction": 0.001}` in the manifest, Filament's numbers.
#[derive(serde::Deserialize, Debug, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct CaseTolerance {
    pub max_channel_diff: u8,
    pub max_differing_fraction: f64,
}

/// A manifest: `{"tolerance": {...}, "cases": [...]}`, or a bare list of cases that each
/// carry their tolerance.
#[derive(serde::Deserialize, Debug)]
#[serde(untagged)]
enum Manifest {
    WithTolerance { tolerance: CaseTolerance, cases: Vec<Case> },
    List(Vec<Case>),
}

impl Case {
    /// The name of the golden PNG this case compares with.
    pub fn golden_name(&self) -> &str {
        self.golden.as_deref().unwrap_or(&self.name)
    }

    /// Whether the golden belongs to another case (and `--update` leaves it alone).
    pub fn borrows_golden(&self) -> bool {
        self.golden_name() != self.name
    }
}

/// How a frame compares with its golden.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    pub max_channel_diff: u8,
    pub differing_pixels: usize,
    pub pixels: usize,
    /// Pixels whose largest channel difference exceeds CROSS_DEVICE_STEP.
    pub over_step_pixels: usize,
    /// Sum over pixels of the largest channel difference (for the mean).
    pub diff_sum: u64,
}

/// The goldens are rendered on lavapipe (llvmpipe), the device CI has. On any other
/// device the frame is compared by the cross-device criterion below instead of the
/// case's own tolerance: Vulkan leaves texture filtering precision (sub-texel and mip
/// LOD bits, the LOD formula's approximation) and block-compressed texture decoding to
/// the implementation, so textured pixels legitimately differ between vendors by more
/// than a same-device regression allows.
pub const GOLDEN_DEVICE: &str = "llvmpipe";
pub use crate::report::compare::{CROSS_DEVICE_MAX_FRACTION, CROSS_DEVICE_MAX_MEAN, CROSS_DEVICE_STEP};

impl Comparison {
    pub fn differing_fraction(&self) -> f64 {
        self.differing_pixels as f64 / self.pixels.max(1) as f64
    }
    pub fn passes(&self, t: &CaseTolerance) -> bool {
        self.max_channel_diff <= t.max_channel_diff && self.differing_fraction() <= t.max_differing_fraction
    }
    pub fn over_step_fraction(&self) -> f64 {
        self.over_step_pixels as f64 / self.pixels.max(1) as f64
    }
    pub fn mean_diff(&self) -> f64 {
        self.diff_sum as f64 / self.pixels.max(1) as f64
    }
    pub fn passes_cross_device(&self) -> bool {
        self.over_step_fraction() <= CROSS_DEVICE_MAX_FRACTION && self.mean_diff() <= CROSS_DEVICE_MAX_MEAN
    }
}

/// Compares two RGBA8 images of equal size; also returns a diff image (|a-b| × 16, alpha 255).
pub fn compare(a: &[u8], b: &[u8]) -> (Comparison, Vec<u8>) {
    let mut cmp = Comparison { max_channel_diff: 0, differing_pixels: 0, pixels: a.len() / 4, over_step_pixels: 0, diff_sum: 0 };
    let mut diff = Vec::with_capacity(a.len());
    for (pa, pb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        let d: Vec<u8> = pa.iter().zip(pb).map(|(x, y)| x.abs_diff(*y)).collect();
        let m = d.iter().copied().max().unwrap_or(0);
        cmp.max_channel_diff = cmp.max_channel_diff.max(m);
        if m > 0 {
            cmp.differing_pixels += 1;
        }
        if m > CROSS_DEVICE_STEP {
            cmp.over_step_pixels += 1;
        }
        cmp.diff_sum += m as u64;
        // Amplified so that a 1/255 difference is visible.
        diff.extend_from_slice(&[d[0].saturating_mul(16), d[1].saturating_mul(16), d[2].saturating_mul(16), 255]);
    }
    (cmp, diff)
}

/// The cases with each one's tolerance resolved (its own, else the manifest's).
fn load_manifest(path: &Path) -> Result<Vec<(Case, CaseTolerance)>, Failure> {
    let text = std::fs::read_to_string(path).map_err(|e| Failure::bad_input(format!("{}: {e}", path.display())))?;
    let manifest: Manifest = serde_json::from_str(&text).map_err(|e| {
        Failure::bad_input(format!("{}: {e} (expected {{\"tolerance\": {{...}}, \"cases\": [...]}} or a list of cases)", path.display()))
    })?;
    let (default, cases) = match manifest {
        Manifest::WithTolerance { tolerance, cases } => (Some(tolerance), cases),
        Manifest::List(cases) => (None, cases),
    };
    cases
        .into_iter()
        .map(|c| {
            let t = match (c.max_channel_diff, c.max_differing_fraction, default) {
                (Some(m), Some(f), _) => CaseTolerance { max_channel_diff: m, max_differing_fraction: f },
                (m, f, Some(d)) => CaseTolerance { max_channel_diff: m.unwrap_or(d.max_channel_diff), max_differing_fraction: f.unwrap_or(d.max_differing_fraction) },
                _ => return Err(Failure::bad_input(format!("{}: case {} has no tolerance and the manifest none for it", path.display(), c.name))),
            };
            Ok((c, t))
        })
        .collect()
}

pub use crate::testdata::book_assets;

/// Marker in a case's arguments replaced by the book-assets folder.
const BOOK_ASSETS_MARKER: &str = "{book-assets}";

fn render_args(case: &Case, assets: &Path, env: Option<&str>) -> Result<RenderArgs, Failure> {
    let mut args: Vec<String> = case.args.iter().map(|a| a.replace(BOOK_ASSETS_MARKER, &assets.to_string_lossy())).collect();
    if let Some(e) = env {
        if !args.iter().any(|a| a == "--env") {
            args.extend(["--env".to_string(), e.to_string()]);
        }
    }
    let argv = ["kagami", "render"].into_iter().map(String::from).chain(args);
    match Cli::try_parse_from(argv) {
        Ok(Cli { command: Command::Render(a) }) => Ok(a),
        Ok(_) => Err(Failure::bad_input(format!("case {}: not a render command", case.name))),
        Err(e) => Err(Failure::bad_input(format!("case {}: {e}", case.name))),
    }
}

fn save(path: &Path, w: u32, h: u32, rgba: &[u8]) -> Result<(), Failure> {
    image::save_buffer(path, rgba, w, h, image::ColorType::Rgba8).map_err(|e| Failure::other(format!("{}: {e}", path.display())))
}

pub fn run(args: &GoldenArgs) -> Result<(), Failure> {
    let cases = load_manifest(&args.manifest)?;
    let dir = args.manifest.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
    std::fs::create_dir_all(&args.out).map_err(|e| Failure::other(format!("{}: {e}", args.out.display())))?;
    let selected: Vec<&(Case, CaseTolerance)> = cases.iter().filter(|(c, _)| args.filter.as_ref().is_none_or(|f| c.name.contains(f.as_str()))).collect();
    if selected.is_empty() {
        return Err(Failure::bad_input(format!("{}: no case matches", args.manifest.display())));
    }
    // Which device made each golden: devices.json beside the manifest (written by
    // --update); a golden it does not name is lavapipe's (GOLDEN_DEVICE), as every
    // golden was before the file.
    let mut recorded = super::scenario::read_golden_devices(&dir).map_err(Failure::bad_input)?;
    with_context(&args.device, |ctx| {
        let this = ctx.device.info.name.as_str();
        let made_on = |case: &Case| recorded.get(case.golden_name()).cloned();
        let own = |case: &Case| super::scenario::golden_is_own(made_on(case).as_deref(), this, super::scenario::is_golden_device(this));
        let others: std::collections::BTreeSet<String> = selected.iter().filter(|(c, _)| !own(c)).map(|(c, _)| made_on(c).unwrap_or_else(|| GOLDEN_DEVICE.to_string())).collect();
        let cross_device = args.cross_device || !others.is_empty();
        if cross_device && !args.update {
            let why = if others.is_empty() {
                format!("--cross-device was given ('{this}' is the goldens' device)")
            } else {
                format!("'{this}' is not the goldens' device ({})", others.into_iter().collect::<Vec<_>>().join(", "))
            };
            println!(
                "cross-device comparison: {why}; a case passes when at most {:.1}% of pixels differ by more than {CROSS_DEVICE_STEP}/255 and the mean difference is at most {CROSS_DEVICE_MAX_MEAN}/255",
                CROSS_DEVICE_MAX_FRACTION * 100.0
            );
        }
        let mut failed = Vec::new();
        let mut written = Vec::new();
        let assets = book_assets();
        for (case, tolerance) in selected {
            let needs_assets = case.args.iter().any(|a| a.contains(BOOK_ASSETS_MARKER));
            let assets_dir = match (&assets, needs_assets) {
                (Some(dir), _) => dir.clone(),
                (None, false) => PathBuf::new(),
                (None, true) => {
                    println!("{}: SKIPPED: the book's assets (../shared/book-assets or KAGAMI_BOOK_ASSETS) are not here", case.name);
                    continue;
                }
            };
            let ra = render_args(case, &assets_dir, args.env.as_deref())?;
            let Resolved { scene, settings, .. } = resolve(&ra)?;
            let color = settings.color;
            let frame = if ra.trace.integrator == super::args::Integrator::Path {
                render::path::render_path(&ctx.device, &scene, &settings, &super::path::path_settings(&ra), &mut |_, _, _| {})?.image
            } else {
                render::render_offscreen(ctx, &scene, &settings)?.0
            };
            let rgba = crate::output::display_rgba8(&frame, color);
            let golden_path = dir.join(format!("{}.png", case.golden_name()));
            save(&args.out.join(format!("{}-actual.png", case.name)), frame.width, frame.height, &rgba)?;
            if args.update && !case.borrows_golden() {
                save(&golden_path, frame.width, frame.height, &rgba)?;
                written.push(case.golden_name().to_string());
                println!("{}: golden written to {}", case.name, golden_path.display());
                continue;
            }
            let golden = image::open(&golden_path).map_err(|e| Failure::bad_input(format!("{}: {e} (run `kagami golden --update` to create it)", golden_path.display())))?;
            let golden = golden.to_rgba8();
            if golden.dimensions() != (frame.width, frame.height) {
                failed.push(format!("{}: golden is {:?}, frame is {}x{}", case.name, golden.dimensions(), frame.width, frame.height));
                continue;
            }
            let (cmp, diff) = compare(&rgba, golden.as_raw());
            let diff_path = args.out.join(format!("{}-diff.png", case.name));
            save(&diff_path, frame.width, frame.height, &diff)?;
            let against = if case.borrows_golden() { format!(" (against {}.png)", case.golden_name()) } else { String::new() };
            let cross_device = args.cross_device || !own(case);
            let passed = if cross_device { cmp.passes_cross_device() } else { cmp.passes(tolerance) };
            let verdict = if passed { "ok" } else { "FAILED" };
            if cross_device {
                println!(
                    "{}{against}: {verdict} (cross-device): {:.3}% of pixels differ by more than {CROSS_DEVICE_STEP}/255 (allowed {:.1}%), mean diff {:.3}/255 (allowed {CROSS_DEVICE_MAX_MEAN}), max {}/255, {:.3}% differ at all; diff image {}",
                    case.name,
                    cmp.over_step_fraction() * 100.0,
                    CROSS_DEVICE_MAX_FRACTION * 100.0,
                    cmp.mean_diff(),
                    cmp.max_channel_diff,
                    cmp.differing_fraction() * 100.0,
                    diff_path.display()
                );
            } else {
                println!(
                    "{}{against}: {verdict}: max channel diff {}/255 (allowed {}), {} of {} pixels differ ({:.4}%, allowed {:.4}%); diff image {}",
                    case.name,
                    cmp.max_channel_diff,
                    tolerance.max_channel_diff,
                    cmp.differing_pixels,
                    cmp.pixels,
                    cmp.differing_fraction() * 100.0,
                    tolerance.max_differing_fraction * 100.0,
                    diff_path.display()
                );
            }
            if !passed {
                failed.push(case.name.clone());
            }
        }
        if !written.is_empty() {
            for name in written {
                recorded.insert(name, this.to_string());
            }
            super::scenario::write_golden_devices(&dir, &recorded).map_err(Failure::other)?;
        }
        if failed.is_empty() {
            Ok(())
        } else {
            Err(Failure::other(format!("golden images differ: {}", failed.join(", "))))
        }
    })
}
