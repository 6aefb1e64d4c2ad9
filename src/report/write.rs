//! The report's markdown table and CSV.

use super::{Error, Result, Row};
use crate::render::bench;
use std::fmt::Write as _;
use std::path::Path;

fn save(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| Error::Write { path: path.display().to_string(), msg: e.to_string() })
}

fn gpu_median(r: &Row) -> Option<f64> {
    r.gpu_ms.map(|s| s.median)
}

/// Three significant digits, in scientific notation where that is shorter to read.
fn sig(v: f64) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    if v == 0.0 || (1e-2..1e4).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:.2e}")
    }
}

/// CSV column names, in order.
pub const CSV_HEADER: &str =
    "scene,model,setting,samples_per_pixel,gpu_ms_median,gpu_ms_min,gpu_ms_max,downsample_ms,display_rmse,rmse,max_abs,silhouette_rmse,silhouette_pixels,flip_mean,arithmetic_max_rel,arithmetic_median_rel,precompute_gpu_ms";

/// One line per row, header first. A device without timestamps leaves the GPU columns empty.
pub fn write_csv(path: &Path, rows: &[Row]) -> Result<()> {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for r in rows {
        let g = |f: fn(&bench::Summary) -> f64| r.gpu_ms.as_ref().map_or(String::new(), |s| format!("{}", f(s)));
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.scene,
            r.model.name(),
            r.setting.name(),
            r.setting.samples_per_pixel(),
            g(|s| s.median),
            g(|s| s.min),
            g(|s| s.max),
            r.downsample_ms,
            r.display_rmse,
            r.error.rmse,
            r.error.max_abs,
            r.error.silhouette_rmse,
            r.error.silhouette_pixels,
            r.flip_mean,
            r.arithmetic_max_rel,
            r.arithmetic_median_rel,
            r.precompute_ms.map_or(String::new(), |v| format!("{v}"))
        );
    }
    save(path, &s)
}

/// What the markdown file says above the table.
pub struct Header<'a> {
    pub device: &'a str,
    pub command: &'a str,
    /// The settings' colour target, as `--target` names it.
    pub target: &'a str,
    pub notes: &'a [String],
    /// What the errors are against, in words ("an 8×8 supersampled render to an RGBA32F
    /// target", or the path tracer's frame).
    pub reference: &'a str,
}

/// The markdown table, one row per (scene, model, setting), with the device and notes.
pub fn write_markdown(path: &Path, rows: &[Row], header: &Header) -> Result<()> {
    let mut s = String::new();
    let _ = writeln!(s, "# kagami report\n\nDevice: {}\n\nCommand: `{}`\n", header.device, header.command);
    let _ = writeln!(
        s,
        "Errors are against {}; the settings render to the {} target. \
Display RMSE, the error this report leads with and plots, is over R, G, B of the displayed image (what the PNG shows: \
book colour clamped, linear colour tonemapped and sRGB-encoded; before 8-bit rounding), in units of full scale: it falls as quality rises. \
Linear RMSE, max abs and silhouette RMSE (pixels the reference covers partly) are over the linear R, G, B the shader computed, \
unbounded: a few mirror highlights (hundreds in linear units, their value hinging on where one sample lands) can dominate \
them and make them rise with quality. FLIP (mean, LDR) is on the displayed 8-bit image. GPU ms is the median GPU time of the frame's passes (timestamps; the forward pass with its MSAA resolve, or the `compute` setting's G-buffer and compute shading passes together); \
supersampling's CPU box filter is listed apart. Arithmetic max / median rel: shade_light of the model on the GPU against \
the f64 mirror over the probe grid, at the setting's precision (fp32 for all but `fp16`, the fp16 shading variant \
at one sample per pixel).\n",
        header.reference,
        header.target
    );
    for n in header.notes {
        let _ = writeln!(s, "- {n}");
    }
    if !header.notes.is_empty() {
        s.push('\n');
    }
    s.push_str("| scene | model | setting | GPU ms | CPU downsample ms | display RMSE | linear RMSE | max abs | silhouette RMSE | FLIP mean | arithmetic max rel | arithmetic median rel |\n");
    s.push_str("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in rows.iter().filter(|r| !r.setting.is_env()) {
        let gpu = gpu_median(r).map_or("n/a".to_string(), |g| format!("{g:.3}"));
        let down = if r.downsample_ms > 0.0 { format!("{:.2}", r.downsample_ms) } else { "–".into() };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {gpu} | {down} | {} | {} | {} | {} | {} | {} | {} |",
            r.scene,
            r.model.name(),
            r.setting.name(),
            sig(r.display_rmse),
            sig(r.error.rmse),
            sig(r.error.max_abs),
            sig(r.error.silhouette_rmse),
            sig(r.flip_mean),
            sig(r.arithmetic_max_rel),
            sig(r.arithmetic_median_rel)
        );
    }
    let env: Vec<&Row> = rows.iter().filter(|r| r.setting.is_env()).collect();
    if !env.is_empty() {
        s.push_str(
            "\n## Environment light\n\nThe corrected model under the environment, one sample per pixel, against a Monte Carlo \
reference of the same environment and BRDF (`--ibl reference`, GGX and cosine sampling by multiple importance sampling, \
single scatter in both): the split sum at prefiltered face sizes and samples per texel, and Monte Carlo at fewer samples \
(its noise). GPU ms is the frame's; precompute ms the GPU time of the environment's cube, mips, prefilter and SH.\n\n",
        );
        s.push_str("| scene | setting | GPU ms | precompute GPU ms | display RMSE | linear RMSE | max abs | FLIP mean |\n|---|---|---:|---:|---:|---:|---:|---:|\n");
        for r in env {
            let gpu = gpu_median(r).map_or("n/a".to_string(), |g| format!("{g:.3}"));
            let pre = r.precompute_ms.map_or("–".to_string(), |g| format!("{g:.2}"));
            let _ = writeln!(s, "| {} | {} | {gpu} | {pre} | {} | {} | {} | {} |", r.scene, r.setting.name(), sig(r.display_rmse), sig(r.error.rmse), sig(r.error.max_abs), sig(r.flip_mean));
        }
    }
    save(path, &s)
}
