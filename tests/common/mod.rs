//! Helpers shared by the integration tests: run the kagami binary, read its output.
#![allow(dead_code)]

pub mod gltf_builder;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test: KAGAMI_BIN (to run prebuilt tests on another machine), else
/// the one cargo built.
pub fn kagami() -> Command {
    Command::new(std::env::var_os("KAGAMI_BIN").unwrap_or_else(|| env!("CARGO_BIN_EXE_kagami").into()))
}

/// A path in the source tree: the compile-time checkout, else relative to the working
/// directory (prebuilt tests run from another copy of the repository).
pub fn repo_path(rel: &str) -> PathBuf {
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    if built.exists() {
        built
    } else {
        PathBuf::from(rel)
    }
}

/// A fresh scratch folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let base = std::env::var_os("KAGAMI_TEST_TMP").map(PathBuf::from).unwrap_or_else(|| PathBuf::from(env!("CARGO_TARGET_TMPDIR")));
    let dir = base.join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Runs kagami with `args` (validation is the caller's choice) and returns its output.
pub fn run(args: &[&str]) -> Output {
    let out = kagami().args(args).output().expect("kagami runs");
    eprintln!("$ kagami {}\nstatus: {:?}\nstdout:\n{}\nstderr:\n{}", args.join(" "), out.status.code(), String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    out
}

/// Runs kagami under validation and asserts it succeeded with no validation message.
pub fn run_ok(args: &[&str]) -> Output {
    let mut full = args.to_vec();
    full.push("--validation");
    // KAGAMI_TEST_DEVICE runs the render tests on another device (e.g. `gpu` on a GPU machine).
    let device = std::env::var("KAGAMI_TEST_DEVICE").ok();
    if let Some(d) = device.as_deref() {
        full.extend(["--device", d]);
    }
    let out = run(&full);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("validation ERROR") && !stderr.contains("validation WARNING"), "validation messages:\n{stderr}");
    assert_eq!(out.status.code(), Some(0), "kagami {} failed:\n{stderr}", args.join(" "));
    out
}

/// Linear RGBA f32 pixels of an EXR.
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<f32>,
}

impl Frame {
    pub fn px(&self, x: u32, y: u32) -> [f32; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2], self.rgba[i + 3]]
    }
}

pub fn read_exr(path: &Path) -> Frame {
    let f = kagami::output::read_exr(path).expect("EXR readable");
    Frame { width: f.width, height: f.height, rgba: f.rgba }
}

/// Whether `kagami render --stats` output says the frame ran on lavapipe (llvmpipe).
pub fn ran_on_lavapipe(stats: &str) -> bool {
    stats.lines().any(|l| l.starts_with("device:") && l.contains("llvmpipe"))
}

/// How far the compute path may be from the forward pass, value by value, on a device
/// other than lavapipe. Both paths run the same GLSL (surface.glsl, lighting.glsl) on the
/// same fp32 inputs: the G-buffer stores them unrounded (RGBA32F), and the light loop,
/// emission, ambient, NaN guard and clamp come in the same order. What a driver may still
/// do differently in two pipelines is contract a multiply and an add into an fma (SPIR-V
/// allows it without NoContraction), which changes a result by an ulp or so per
/// operation: 1e-5 relative is about 80 fp32 ulps, room for a chain of them through the
/// BRDF and a 64-light sum; the absolute 1e-7 covers values that cancel to near zero.
pub const COMPUTE_PATH_REL: f32 = 1e-5;
pub const COMPUTE_PATH_ABS: f32 = 1e-7;

/// Checks a compute-path frame against the forward frame: bitwise equal on lavapipe
/// (measured: one LLVM back end compiles both pipelines with the same code for the shared
/// functions), within COMPUTE_PATH_REL elsewhere. Returns the largest absolute difference.
pub fn assert_paths_agree(forward: &Frame, compute: &Frame, lavapipe: bool, what: &str) -> f32 {
    assert_eq!((forward.width, forward.height), (compute.width, compute.height), "{what}: sizes differ");
    let mut worst = 0.0f32;
    for (i, (f, c)) in forward.rgba.iter().zip(&compute.rgba).enumerate() {
        let d = (f - c).abs();
        worst = worst.max(d);
        if lavapipe {
            assert!(f.to_bits() == c.to_bits(), "{what}: value {i} (pixel {}): forward {f:e}, compute {c:e}: not bitwise equal on lavapipe", i / 4);
        } else {
            assert!(d <= COMPUTE_PATH_REL * f.abs().max(c.abs()) + COMPUTE_PATH_ABS, "{what}: value {i} (pixel {}): forward {f:e}, compute {c:e}", i / 4);
        }
    }
    worst
}

/// How far, in pixels, the point the visibility buffer (`--path compute`) shades may lie
/// from the one the rasterizer's interpolants describe. The visibility buffer intersects
/// the pixel centre's ray with the triangle in fp32 (visbuf.glsl); the rasterizer
/// evaluates its own plane equations, on lavapipe and NVIDIA from vertices snapped to a
/// 1/256-pixel grid (DESIGN.md). Either way the shaded point moves by a fraction of that
/// grid step, and the shaded value by that distance times the frame's own gradient there
/// (the attribute's gradient carried through the shading): at a silhouette, where a
/// triangle is seen edge-on, that gradient is large, inside a flat area it is small.
/// Measured on lavapipe (untextured `sphere`, every model, 321x179): at most 0.0035 px.
pub const VISBUF_SHIFT_PX: f32 = 1.0 / 256.0;
/// The share of a frame's pixels that may exceed the VISBUF_SHIFT_PX bound when the
/// frame samples minified textures: the shading pass picks the level from analytic UV
/// derivatives (taken over the pixel's 2x2 quad, as the rasterizer's are, but from the
/// exact triangle), the forward pass from the quad's interpolants, and where the two
/// levels differ the trilinear blend moves by the difference times the distance between
/// two mip levels' texels, which no pixel gradient bounds. Filament renderdiff's share
/// (0.1%); measured on lavapipe (spheres, textured, 321x179, the five models): 8 to 20
/// of 57,459 pixels (at most 0.035%), none on untextured frames.
pub const VISBUF_LOD_PIXEL_FRACTION: f64 = 0.001;

/// What `visbuf_differences` found: the values beyond the bound, the pixels they are in,
/// the largest |forward − compute| and the largest shift in pixels the difference means.
#[derive(Debug)]
pub struct VisbufDiff {
    pub values_beyond: usize,
    pub pixels_beyond: usize,
    pub worst_abs: f32,
    pub worst_shift_px: f32,
}

/// Compares a visibility-buffer frame with the forward frame value by value: each may
/// differ by COMPUTE_PATH_REL (the shading's own arithmetic, as on the G-buffer path)
/// plus VISBUF_SHIFT_PX times the local gradient (the largest change to a 4-neighbour in
/// either frame, same channel).
pub fn visbuf_differences(forward: &Frame, compute: &Frame) -> VisbufDiff {
    assert_eq!((forward.width, forward.height), (compute.width, compute.height), "sizes differ");
    let (w, h) = (forward.width as i64, forward.height as i64);
    let mut out = VisbufDiff { values_beyond: 0, pixels_beyond: 0, worst_abs: 0.0, worst_shift_px: 0.0 };
    let mut last_pixel = usize::MAX;
    for (i, (f, c)) in forward.rgba.iter().zip(&compute.rgba).enumerate() {
        let d = (f - c).abs();
        out.worst_abs = out.worst_abs.max(d);
        let arithmetic = COMPUTE_PATH_REL * f.abs().max(c.abs()) + COMPUTE_PATH_ABS;
        if d <= arithmetic {
            continue;
        }
        let (p, ch) = ((i / 4) as i64, i % 4);
        let (x, y) = (p % w, p / w);
        let mut gradient = 0.0f32;
        for (dx, dy) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
            let (nx, ny) = (x + dx, y + dy);
            if nx >= 0 && ny >= 0 && nx < w && ny < h {
                let j = ((ny * w + nx) * 4) as usize + ch;
                gradient = gradient.max((forward.rgba[j] - f).abs()).max((compute.rgba[j] - c).abs());
            }
        }
        let shift = if gradient > 0.0 { (d - arithmetic) / gradient } else { f32::INFINITY };
        out.worst_shift_px = out.worst_shift_px.max(shift);
        if shift > VISBUF_SHIFT_PX {
            out.values_beyond += 1;
            if i / 4 != last_pixel {
                out.pixels_beyond += 1;
                last_pixel = i / 4;
            }
        }
    }
    out
}

/// Asserts a visibility-buffer frame equals the forward frame within VISBUF_SHIFT_PX
/// everywhere (`textured`: false) or on all but VISBUF_LOD_PIXEL_FRACTION of its pixels
/// (minified textures). Returns what it measured.
pub fn assert_visbuf_agrees(forward: &Frame, compute: &Frame, textured: bool, what: &str) -> VisbufDiff {
    let d = visbuf_differences(forward, compute);
    let pixels = (forward.width * forward.height) as f64;
    let allowed = if textured { (VISBUF_LOD_PIXEL_FRACTION * pixels) as usize } else { 0 };
    assert!(d.pixels_beyond <= allowed, "{what}: {} pixels ({} values) differ by more than a {VISBUF_SHIFT_PX} px shift (allowed: {allowed}); {d:?}", d.pixels_beyond, d.values_beyond);
    d
}

/// The unit sphere scene, lit by the environment alone: covered pixels, each with its
/// exact N·V (from the ray through the pixel centre), for a `size`² frame.
pub fn sphere_pixels(f: &Frame) -> Vec<(u32, u32, f64, glam::DVec3)> {
    let eye = glam::DVec3::new(0.0, 0.0, 3.0);
    let tan_half = (45f64.to_radians() / 2.0).tan();
    let (w, h) = (f.width as f64, f.height as f64);
    let mut out = Vec::new();
    for y in 0..f.height {
        for x in 0..f.width {
            let ndc_x = (x as f64 + 0.5) / w * 2.0 - 1.0;
            let ndc_y = 1.0 - (y as f64 + 0.5) / h * 2.0;
            let d =
                glam::DVec3::new(ndc_x * tan_half * (w / h), ndc_y * tan_half, -1.0).normalize();
            let b = eye.dot(d);
            let disc = b * b - (eye.length_squared() - 1.0);
            if disc < 0.0 {
                continue;
            }
            let n = (eye + d * (-b - disc.sqrt())).normalize();
            out.push((x, y, n.dot(-d), n));
        }
    }
    out
}

/// The shared sample sky, or None (SKIPPED, printed; a failure under CI=true).
pub fn sample_sky() -> Option<std::path::PathBuf> {
    let p = repo_path("../shared/environments/qwantani_afternoon_puresky_1k.hdr");
    if p.exists() {
        return Some(p);
    }
    let msg = format!(
        "SKIPPED: {} is absent (the shared environments folder)",
        p.display()
    );
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "{msg}: CI=true needs it"
    );
    eprintln!("{msg}");
    println!("{msg}");
    None
}

/// A render's PNG with its alpha made the EXR's coverage (the PNG of `render` is opaque),
/// so that the comparison's covered pixels are the model's.
pub fn covered_frame(model: &Path, dir: &Path, tag: &str, extra: &[&str]) -> image::RgbaImage {
    let (png, exr) = (dir.join(format!("{tag}.png")), dir.join(format!("{tag}.exr")));
    run_ok(&[&["render", model.to_str().unwrap(), "--size", "128x128", "--env", "none", "--out", png.to_str().unwrap(), "--exr", exr.to_str().unwrap()][..], extra].concat());
    let mut img = image::open(&png).unwrap().to_rgba8();
    let cover = read_exr(&exr);
    for (p, c) in img.pixels_mut().zip(cover.rgba.chunks_exact(4)) {
        p[3] = if c[3] > 0.0 { 255 } else { 0 };
    }
    img
}

/// Two renders of one model alike: mean FLIP over the covered pixels at most 0.01 (the
/// issue's bound for two encodings of the same model).
pub fn assert_alike(a: &image::RgbaImage, b: &image::RgbaImage, what: &str) {
    assert_alike_within(a, b, 0.01, what);
}

/// `assert_alike` with another FLIP bound; returns the FLIP measured (printed too).
pub fn assert_alike_within(a: &image::RgbaImage, b: &image::RgbaImage, max_flip: f64, what: &str) -> f64 {
    let m = kagami::report::compare::measure(a.as_raw(), b.as_raw(), a.width(), a.height());
    assert!(m.covered_pixels > 1500, "{what}: the model covers {} pixels", m.covered_pixels);
    eprintln!("{what}: FLIP {} over {} covered pixels", m.flip_mean, m.covered_pixels);
    assert!(m.flip_mean <= max_flip, "{what}: FLIP {} (at most {max_flip})", m.flip_mean);
    m.flip_mean
}
