//! The report's plot: RMSE against GPU time, log-log, one curve per (scene,) model.

use super::{Error, Result, Row};
use plotters::prelude::*;
use std::path::Path;

/// The font the plot's text is drawn with: `KAGAMI_FONT` if set, else the first of
/// these that exists (Debian's fonts-dejavu-core first; any DejaVu Sans or Liberation
/// Sans a system has otherwise).
pub const FONT_ENV: &str = "KAGAMI_FONT";
pub const FONT_PATHS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];
const FONT_FAMILY: &str = "sans-serif";
const SIZE: (u32, u32) = (1000, 640);

fn font_path() -> std::result::Result<std::path::PathBuf, String> {
    if let Some(p) = std::env::var_os(FONT_ENV) {
        return Ok(p.into());
    }
    FONT_PATHS.iter().map(std::path::PathBuf::from).find(|p| p.is_file()).ok_or_else(|| {
        format!("no font for the plot: none of {} exists; install DejaVu Sans (`apt-get install fonts-dejavu-core`) or set {FONT_ENV} to a TrueType file", FONT_PATHS.join(", "))
    })
}

/// Loads the font once per process (plotters keeps a `'static` reference to it).
fn register_font() -> Result<()> {
    static DONE: std::sync::OnceLock<std::result::Result<(), String>> = std::sync::OnceLock::new();
    DONE.get_or_init(|| {
        let path = font_path()?;
        let shown = path.display();
        let bytes = std::fs::read(&path).map_err(|e| format!("{shown}: {e}: the plot needs a TrueType font ({FONT_ENV})"))?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, bytes).map_err(|_| format!("{shown}: not a TrueType font plotters can read"))
    })
    .clone()
    .map_err(Error::Plot)
}

/// A range spanning `values` with a margin of a fifth of a decade on either side.
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, 0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() || hi <= 0.0 {
        return 0.1..1.0;
    }
    let m = 10f64.powf(0.2);
    lo / m..hi * m
}

/// A log axis shows at least this many ticks where its range allows (it has 1, 2 and 5
/// per decade, or every digit when that gives fewer).
pub const MIN_LOG_TICKS: usize = 4;

/// The ticks of a log axis over `range`: the powers of ten inside it, else 1, 2 and 5
/// times them, else every digit times them, whichever first gives MIN_LOG_TICKS; the
/// range's ends when not even two ticks fall inside (a range under a factor of 1.1).
pub fn log_ticks(range: std::ops::Range<f64>) -> Vec<f64> {
    let (lo, hi) = (range.start, range.end);
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Vec::new();
    }
    let (e0, e1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let with = |mantissas: &[u32]| -> Vec<f64> {
        (e0..=e1).flat_map(|e| mantissas.iter().map(move |&m| m as f64 * 10f64.powi(e))).filter(|v| (lo..=hi).contains(v)).collect()
    };
    let mut ticks = Vec::new();
    for set in [&[1u32][..], &[1, 2, 5], &[1, 2, 3, 4, 5, 6, 7, 8, 9]] {
        ticks = with(set);
        if ticks.len() >= MIN_LOG_TICKS {
            break;
        }
    }
    if ticks.len() < 2 {
        ticks = vec![lo, hi];
    }
    ticks
}

/// A tick's label: three significant digits at most, trailing zeros dropped; plain
/// decimals from 0.01 to 9999 (0.01, 0.25, 2, 150), powers of ten below and above (1e-3,
/// 2.5e-4, 1.23e4). An f32 0.01 widened to f64 reads 0.01, not 0.0100000001.
pub fn tick_label(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let trim = |s: &str| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    };
    // The exponent after rounding to three digits (9.996e-3 is 1e-2).
    let sci = format!("{v:.2e}");
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let e: i32 = exp.parse().unwrap_or(0);
    if (-2..4).contains(&e) {
        let decimals = (2 - e).max(0) as usize;
        trim(&format!("{v:.decimals$}"))
    } else {
        format!("{}e{e}", trim(mantissa))
    }
}

/// Writes the plot of `rows` (those with a GPU time and a positive RMSE) to `path` (PNG).
pub fn plot(path: &Path, rows: &[Row], title: &str) -> Result<()> {
    register_font()?;
    // Drawn into memory and encoded with the `image` crate kagami already uses (plotters'
    // own encoder would pull in a second version of it).
    let mut pixels = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    draw(&mut pixels, rows, title).map_err(|e| Error::Plot(format!("{}: {e}", path.display())))?;
    image::save_buffer(path, &pixels, SIZE.0, SIZE.1, image::ColorType::Rgb8).map_err(|e| Error::Write { path: path.display().to_string(), msg: e.to_string() })
}

fn draw(pixels: &mut [u8], rows: &[Row], title: &str) -> std::result::Result<(), String> {
    let pts: Vec<(&Row, f64, f64)> =
        rows.iter().filter_map(|r| Some((r, r.gpu_ms?.median, r.display_rmse))).filter(|(_, t, e)| *t > 0.0 && *e > 0.0 && e.is_finite()).collect();
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let root = BitMapBackend::with_buffer(pixels, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT_FAMILY, 20))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(
            log_range(pts.iter().map(|p| p.1)).log_scale().with_key_points(log_ticks(log_range(pts.iter().map(|p| p.1)))),
            log_range(pts.iter().map(|p| p.2)).log_scale().with_key_points(log_ticks(log_range(pts.iter().map(|p| p.2)))),
        )
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .x_desc("GPU time per frame (ms, median, log scale)")
        .y_desc("RMSE of the displayed image against 8x8 SSAA fp32 (log scale)")
        .label_style((FONT_FAMILY, 14))
        .axis_desc_style((FONT_FAMILY, 16))
        .draw()
        .map_err(|e| err(&e))?;
    let mut curves: Vec<String> = Vec::new();
    for (r, ..) in &pts {
        let name = curve_name(r, rows);
        if !curves.contains(&name) {
            curves.push(name);
        }
    }
    for (i, name) in curves.iter().enumerate() {
        let colour = Palette99::pick(i).to_rgba();
        let mut curve: Vec<(&Row, f64, f64)> = pts.iter().filter(|p| &curve_name(p.0, rows) == name).copied().collect();
        curve.sort_by(|a, b| a.1.total_cmp(&b.1));
        let line: Vec<(f64, f64)> = curve.iter().map(|p| (p.1, p.2)).collect();
        chart
            .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2)));
        chart.draw_series(line.iter().map(|&p| Circle::new(p, 4, colour.filled()))).map_err(|e| err(&e))?;
        // Each point named by its setting, beside it.
        chart
            .draw_series(curve.iter().map(|p| Text::new(p.0.setting.name(), (p.1, p.2), (FONT_FAMILY, 11).into_font().color(&colour))))
            .map_err(|e| err(&e))?;
    }
    chart
        .configure_series_labels()
        .label_font((FONT_FAMILY, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}

/// The model's name, prefixed with the scene's when the report covers several scenes.
fn curve_name(r: &Row, rows: &[Row]) -> String {
    // Environment rows are their own curve: their reference is the Monte Carlo one.
    let model = if r.setting.is_env() { format!("{} (environment)", r.model.name()) } else { r.model.name().to_string() };
    if rows.iter().any(|o| o.scene != r.scene) {
        format!("{}/{model}", r.scene)
    } else {
        model
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short_and_exact_enough() {
        for (v, want) in [
            (0.01f32 as f64, "0.01"),
            (1e-3, "1e-3"),
            (2.5e-4, "2.5e-4"),
            (0.0099996, "0.01"),
            (0.5, "0.5"),
            (0.25, "0.25"),
            (2.0, "2"),
            (150.0, "150"),
            (9990.0, "9990"),
            (9999.0, "1e4"),
            (12345.0, "1.23e4"),
            (0.1f32 as f64, "0.1"),
            (3.0000001, "3"),
        ] {
            assert_eq!(tick_label(v), want, "{v:e}");
        }
    }

    #[test]
    fn a_log_axis_under_a_decade_gets_several_ticks() {
        // A GPU-time range like a report's (0.4 to 3 ms): powers of ten alone give one tick.
        let t = log_ticks(0.4..3.0);
        assert!(t.len() >= MIN_LOG_TICKS, "{t:?}");
        assert!(t.iter().all(|v| (0.4..=3.0).contains(v)), "{t:?}");
        let labels: Vec<String> = t.iter().map(|&v| tick_label(v)).collect();
        assert_eq!(labels, ["0.4", "0.5", "0.6", "0.7", "0.8", "0.9", "1", "2", "3"]);
        // Several decades: the powers of ten.
        let labels: Vec<String> = log_ticks(3e-5..0.2).iter().map(|&v| tick_label(v)).collect();
        assert_eq!(labels, ["1e-4", "1e-3", "0.01", "0.1"]);
        // Two decades: 1, 2, 5.
        let labels: Vec<String> = log_ticks(0.15..12.0).iter().map(|&v| tick_label(v)).collect();
        assert_eq!(labels, ["0.2", "0.5", "1", "2", "5", "10"]);
        // Narrower than any digit step: the ends.
        assert_eq!(log_ticks(1.01..1.05), vec![1.01, 1.05]);
    }
}
