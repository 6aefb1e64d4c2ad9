//! `kagami view`'s timings: the frame samples whose medians the closing report gives
//! (GPU, CPU and interval, a bounded ring each), and the title bar they refresh.

use super::App;
use crate::output::ColorMode;
use std::time::{Duration, Instant};

/// How often the title bar is refreshed.
const TITLE_INTERVAL: Duration = Duration::from_millis(250);
/// Kept samples for the closing medians (a ring, so a long session stays bounded).
const MAX_SAMPLES: usize = 4096;

/// The median of the finite samples, by the definition the benchmark uses
/// (`render::bench::Summary`: the mean of the middle two for an even count).
pub(super) fn median(v: &[f64]) -> Option<f64> {
    let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    crate::render::bench::Summary::of(&finite).map(|s| s.median)
}

pub(super) fn push_sample(v: &mut Vec<f64>, x: f64) {
    if v.len() >= MAX_SAMPLES {
        v.remove(0);
    }
    v.push(x);
}

#[derive(Default)]
pub(super) struct Timings {
    pub(super) gpu_ms: Vec<f64>,
    pub(super) cpu_ms: Vec<f64>,
    pub(super) interval_ms: Vec<f64>,
    pub(super) last_frame: Option<Instant>,
    pub(super) title_at: Option<Instant>,
    pub(super) title_frames: u32,
    pub(super) title_gpu: f64,
    pub(super) title_gpu_n: u32,
}

impl App {
    /// Refreshes the title bar (model, clock, shading, GPU time, frame rate) at most every
    /// TITLE_INTERVAL.
    pub(super) fn update_title(&mut self, now: Instant) {
        let d = self.duration();
        let t = &mut self.times;
        let since = *t.title_at.get_or_insert(now);
        let elapsed = now - since;
        if elapsed < TITLE_INTERVAL {
            return;
        }
        let fps = t.title_frames as f64 / elapsed.as_secs_f64();
        let gpu = if t.title_gpu_n > 0 { format!("GPU {:.2} ms", t.title_gpu / t.title_gpu_n as f64) } else { "GPU -".into() };
        let model = self.scene.as_ref().map_or("", |s| s.name.as_str());
        let clock = if d > 0.0 { format!(" — {:.2}/{d:.2} s{}", self.playback.time, if self.playback.playing { "" } else { " (paused)" }) } else { String::new() };
        let color = match self.color {
            ColorMode::Book => "book",
            ColorMode::Linear => "linear",
        };
        if let Some(w) = &self.window {
            w.set_title(&format!("kagami — {model}{clock} — {} ({color}) — {gpu} — {fps:.1} fps", self.shading.name()));
        }
        t.title_at = Some(now);
        t.title_frames = 0;
        t.title_gpu = 0.0;
        t.title_gpu_n = 0;
    }
}
