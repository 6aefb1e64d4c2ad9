//! The reports of `kagami batch`: one record per scenario, written as results.json
//! (what `kagami batch-report` joins across shards), report.md, a self-contained
//! report.html and JUnit XML.

use super::args::BatchReportArgs;
use super::Failure;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Exit status when some scenario failed its tolerance (0: all passed, 2: bad input).
pub const EXIT_SOME_FAILED: u8 = 4;

/// The file in a batch's `--out` that `batch-report` reads.
pub const RESULTS_FILE: &str = "results.json";

/// Numbers of one frame against its golden (null where not finite: a fidelity of −∞ dB
/// when the frames are equal).
#[derive(Serialize, Deserialize, Clone, Debug, Default)]
pub struct Measures {
    pub max_channel_diff: u8,
    pub over_renderdiff_fraction: f64,
    pub mean_max_diff: f64,
    pub fidelity_db: Option<f64>,
    pub flip_mean: f64,
}

/// `batch --reference path`: the raster frame against the path-traced one.
#[derive(Serialize, Deserialize, Clone, Debug, Default)]
pub struct VsPath {
    pub spp: u32,
    /// The path-traced frame's own noise (RMSE of the mean, linear).
    pub noise_rmse: f64,
    pub flip_mean: f64,
    pub fidelity_db: Option<f64>,
    /// The scenario's "pathTolerance", if it sets one.
    pub max_flip: Option<f64>,
    /// Read from OUT/path-references instead of traced.
    pub cached: bool,
}

/// One scenario's result.
#[derive(Serialize, Deserialize, Clone, Debug, Default)]
pub struct Record {
    pub name: String,
    pub passed: bool,
    /// It could not be rendered (its model or settings were refused): bad input.
    pub error: bool,
    /// The tolerance, described.
    pub tolerance: String,
    /// The measures as one line, and as numbers.
    pub measures_text: Option<String>,
    pub measures: Option<Measures>,
    /// Why it failed without measures (no golden, wrong size), or a note.
    pub note: Option<String>,
    /// The warnings its model, settings and upload gave (each a failure with `strict`).
    pub warnings: Vec<String>,
    pub strict: bool,
    /// Load, set-up, draw and readback of the frame.
    pub render_s: f64,
    /// render_s plus writing and judging it.
    pub seconds: f64,
    /// Its images, relative to the results file's folder.
    pub actual: Option<PathBuf>,
    pub golden: Option<PathBuf>,
    pub heat: Option<PathBuf>,
    pub flip: Option<PathBuf>,
    /// `--reference path`: the frame against the path tracer's.
    #[serde(default)]
    pub vs_path: Option<VsPath>,
}

impl Record {
    pub fn verdict(&self) -> &'static str {
        if self.error {
            "ERROR"
        } else if self.passed {
            "ok"
        } else {
            "FAILED"
        }
    }

    /// What the summary line, report.md and the JUnit message say after the verdict.
    pub fn detail(&self) -> String {
        let mut d = match (&self.measures_text, &self.note) {
            (Some(m), Some(n)) => format!("{m} [{}]; {n}", self.tolerance),
            (Some(m), None) => format!("{m} [{}]", self.tolerance),
            (None, Some(n)) => n.clone(),
            (None, None) => String::new(),
        };
        if let Some(p) = &self.vs_path {
            let db = p.fidelity_db.map_or("-inf".to_string(), |d| format!("{d:.1}"));
            let limit = p.max_flip.map_or(String::new(), |t| format!(", at most {t}"));
            d.push_str(&format!("; raster vs path ({} spp, its noise {:.2e}): FLIP {:.4}{limit}, fidelity {db} dB", p.spp, p.noise_rmse, p.flip_mean));
        }
        if !self.warnings.is_empty() {
            let what = if self.strict { "warning(s), failures under strict" } else { "warning(s)" };
            d.push_str(&format!("; {} {what}: {}", self.warnings.len(), self.warnings.join("; ")));
        }
        d
    }

    pub fn summary_line(&self) -> String {
        format!("{}: {}: {} ({:.2} s, of which rendering {:.2} s)", self.name, self.verdict(), self.detail(), self.seconds, self.render_s)
    }
}

/// One batch run's results (one shard's, or the join of several).
#[derive(Serialize, Deserialize, Clone, Debug, Default)]
pub struct Results {
    pub suite: String,
    pub device: String,
    /// Wall time of the run (the join: the sum of its shards').
    pub total_s: f64,
    /// `K/N` when it ran one shard.
    pub shard: Option<String>,
    pub scenarios: Vec<Record>,
}

impl Results {
    pub fn failed(&self) -> usize {
        self.scenarios.iter().filter(|r| !r.passed).count()
    }
    pub fn errors(&self) -> usize {
        self.scenarios.iter().filter(|r| r.error).count()
    }

    /// Writes report.md, report.html and results.json into `out` (image paths relative to
    /// it), and JUnit XML to `junit`.
    pub fn write(&self, out: &Path, junit: Option<&Path>) -> Result<(), Failure> {
        write_text(&out.join("report.md"), &self.markdown())?;
        write_text(&out.join("report.html"), &self.html(out))?;
        let json = serde_json::to_string_pretty(self).map_err(|e| Failure::other(format!("{}: {e}", out.join(RESULTS_FILE).display())))?;
        write_text(&out.join(RESULTS_FILE), &json)?;
        if let Some(j) = junit {
            write_text(j, &self.junit())?;
        }
        Ok(())
    }

    /// The exit the results call for: every scenario passed, some failed (4), or some
    /// could not be rendered (2).
    pub fn exit(&self) -> Result<(), Failure> {
        let errors = self.errors();
        if errors > 0 {
            let why: Vec<String> = self.scenarios.iter().filter(|o| o.error).map(|o| format!("scenario '{}': {}", o.name, o.note.as_deref().unwrap_or(""))).collect();
            Err(Failure::bad_input(format!("{errors} scenario(s) could not be rendered:\n  {}", why.join("\n  "))))
        } else if self.failed() == 0 {
            Ok(())
        } else {
            let names: Vec<&str> = self.scenarios.iter().filter(|o| !o.passed).map(|o| o.name.as_str()).collect();
            Err(Failure { code: EXIT_SOME_FAILED, message: format!("{} scenario(s) failed: {}", self.failed(), names.join(", ")) })
        }
    }

    fn markdown(&self) -> String {
        let mut md = format!("# kagami batch {}\n\nDevice: {}. {} scenario(s) in {:.2} s.\n\n", self.suite, self.device, self.scenarios.len(), self.total_s);
        md.push_str("| scenario | result | tolerance | measures |\n|---|---|---|---|\n");
        for o in &self.scenarios {
            md.push_str(&format!("| {} | {} | {} | {} |\n", o.name, o.verdict(), o.tolerance, o.detail().replace('|', "\\|")));
        }
        md.push_str("\nfidelity: 10 log10(mean pixelmatch YIQ delta / 35215) over the pixels covered in the frame or the golden (the RMS YIQ distance relative to its maximum, in dB).\n");
        md
    }

    fn html(&self, dir: &Path) -> String {
        let mut h = format!(
            "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>kagami batch {t}</title><style>\
             body{{font-family:sans-serif;margin:1em}} td{{vertical-align:top;padding:4px}} img{{max-width:320px;image-rendering:pixelated;background:#000}}\
             .ok{{color:#070}} .FAILED,.ERROR{{color:#b00;font-weight:bold}} .none{{color:#888}}</style></head><body>\
             <h1>kagami batch {t}</h1><p>Device: {d}. {n} scenario(s), {failed} failed, {total:.2} s.</p>\
             <table><tr><th>scenario</th><th>actual</th><th>golden</th><th>difference (full scale {fs}/255)</th><th>FLIP</th></tr>\n",
            t = escape(&self.suite),
            d = escape(&self.device),
            n = self.scenarios.len(),
            failed = self.failed(),
            total = self.total_s,
            fs = crate::report::compare::HEAT_FULL_SCALE
        );
        for o in &self.scenarios {
            h.push_str(&format!(
                "<tr><td><b>{}</b><br><span class=\"{v}\">{v}</span><br>{}<br><small>{}</small></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                escape(&o.name),
                escape(&o.detail()),
                escape(&o.tolerance),
                img_tag(dir, &o.actual, "actual"),
                img_tag(dir, &o.golden, "golden"),
                img_tag(dir, &o.heat, "difference"),
                img_tag(dir, &o.flip, "FLIP map"),
                v = o.verdict()
            ));
        }
        h.push_str("</table></body></html>\n");
        h
    }

    fn junit(&self) -> String {
        let (failed, errors) = (self.failed(), self.errors());
        let mut x = format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites><testsuite name=\"kagami batch\" tests=\"{}\" failures=\"{}\" errors=\"{errors}\" time=\"{:.3}\">\n",
            self.scenarios.len(),
            failed - errors,
            self.total_s
        );
        for o in &self.scenarios {
            x.push_str(&format!("  <testcase classname=\"kagami.batch\" name=\"{}\" time=\"{:.3}\"", escape(&o.name), o.seconds));
            let tag = if o.passed { None } else if o.error { Some("error") } else { Some("failure") };
            let warnings = (!o.warnings.is_empty()).then(|| format!("    <system-err>{}</system-err>\n", escape(&o.warnings.join("\n"))));
            let props = o.vs_path.as_ref().map(|p| {
                let db = p.fidelity_db.map_or("-inf".to_string(), |d| format!("{d:.2}"));
                format!(
                    "    <properties><property name=\"raster_vs_path_flip\" value=\"{:.5}\"/><property name=\"raster_vs_path_fidelity_db\" value=\"{db}\"/><property name=\"path_spp\" value=\"{}\"/><property name=\"path_noise_rmse\" value=\"{:.3e}\"/></properties>\n",
                    p.flip_mean, p.spp, p.noise_rmse
                )
            });
            match (tag, warnings, props) {
                (None, None, None) => x.push_str("/>\n"),
                (tag, w, props) => {
                    x.push_str(">\n");
                    x.push_str(&props.unwrap_or_default());
                    if let Some(t) = tag {
                        x.push_str(&format!("    <{t} message=\"{}\"/>\n", escape(&o.summary_line())));
                    }
                    x.push_str(&w.unwrap_or_default());
                    x.push_str("  </testcase>\n");
                }
            }
        }
        x.push_str("</testsuite></testsuites>\n");
        x
    }
}

fn write_text(path: &Path, text: &str) -> Result<(), Failure> {
    std::fs::write(path, text).map_err(|e| Failure::other(format!("{}: {e}", path.display())))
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

fn img_tag(dir: &Path, path: &Option<PathBuf>, alt: &str) -> String {
    match path.as_ref().and_then(|p| std::fs::read(dir.join(p)).ok()) {
        Some(bytes) => format!("<img alt=\"{alt}\" title=\"{alt}\" src=\"data:image/png;base64,{}\">", base64(&bytes)),
        None => format!("<span class=\"none\">no {alt}</span>"),
    }
}

/// `kagami batch-report DIR...`: joins the results of several batch runs (the shards of
/// one suite) into one report and one JUnit file; exits as one batch over all of them
/// would have.
pub fn merge(args: &BatchReportArgs) -> Result<(), Failure> {
    if args.out.is_file() {
        return Err(Failure::bad_input(format!("--out {} is a file: the joined reports go into a folder", args.out.display())));
    }
    std::fs::create_dir_all(&args.out).map_err(|e| Failure::other(format!("--out {}: {e}", args.out.display())))?;
    let out_abs = std::fs::canonicalize(&args.out).map_err(|e| Failure::other(format!("--out {}: {e}", args.out.display())))?;
    let mut joined = Results::default();
    let (mut suites, mut devices, mut shards) = (Vec::new(), Vec::new(), Vec::new());
    for dir in &args.dirs {
        let path = dir.join(RESULTS_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| Failure::bad_input(format!("{}: {e} (is {} the --out of a kagami batch run?)", path.display(), dir.display())))?;
        let r: Results = serde_json::from_str(&text).map_err(|e| Failure::bad_input(format!("{}: {e}", path.display())))?;
        let dir_abs = std::fs::canonicalize(dir).map_err(|e| Failure::bad_input(format!("{}: {e}", dir.display())))?;
        for mut rec in r.scenarios {
            if joined.scenarios.iter().any(|o| o.name == rec.name) {
                return Err(Failure::bad_input(format!("{}: scenario '{}' is in more than one of the runs joined", path.display(), rec.name)));
            }
            // Image paths become relative to the joined report's folder where they can;
            // absolute otherwise.
            for p in [&mut rec.actual, &mut rec.golden, &mut rec.heat, &mut rec.flip].into_iter().flatten() {
                let abs = dir_abs.join(&*p);
                *p = abs.strip_prefix(&out_abs).map(Path::to_path_buf).unwrap_or(abs);
            }
            joined.scenarios.push(rec);
        }
        joined.total_s += r.total_s;
        suites.push(r.suite);
        devices.push(r.device);
        shards.extend(r.shard);
    }
    for list in [&mut suites, &mut devices] {
        list.dedup();
    }
    joined.scenarios.sort_by(|a, b| a.name.cmp(&b.name));
    joined.suite = suites.join(" + ");
    joined.device = devices.join(", ");
    joined.shard = (!shards.is_empty()).then(|| format!("joined from {}", shards.join(", ")));
    joined.write(&args.out, args.junit.as_deref())?;
    println!(
        "{} scenario(s) from {} run(s), {} passed, {} failed; report {}",
        joined.scenarios.len(),
        args.dirs.len(),
        joined.scenarios.len() - joined.failed(),
        joined.failed(),
        args.out.join("report.html").display()
    );
    joined.exit()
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

    #[test]
    fn results_survive_their_json() {
        let r = Results {
            suite: "s".into(),
            device: "d".into(),
            total_s: 1.5,
            shard: Some("1/2".into()),
            scenarios: vec![Record { name: "a".into(), passed: true, measures: Some(Measures { fidelity_db: None, ..Default::default() }), warnings: vec!["w".into()], ..Default::default() }],
        };
        let back: Results = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
        assert_eq!(back.scenarios[0].name, "a");
        assert_eq!(back.scenarios[0].warnings, ["w"]);
        assert_eq!(back.shard.as_deref(), Some("1/2"));
        assert!(back.exit().is_ok());
    }
}
