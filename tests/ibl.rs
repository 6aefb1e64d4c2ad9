//! Image-based light: the white furnace under a uniform environment, the SH projection
//! against closed forms and against the exact irradiance of the sample sky, the
//! prefiltered cube against a brute-force integral of the same GGX-weighted radiance,
//! determinism and the cache, and bad environment files. Every render runs under
//! validation; the library-level checks count validation messages themselves.

mod common;
use common::*;
use glam::DVec3;
use kagami::render::ibl::{self, GpuEnvironment, IblParams, SH_BAND, SH_BAND_FACTOR};
use kagami::scene::env::{self as envmod, EnvImage, EnvTransform};
use std::f64::consts::PI;

/// Pixels with N·V below this are the silhouette band (coverage follows the facets).
const MIN_COS_VIEW: f64 = 0.2;

fn furnace_render(name: &str, extra: &[&str]) -> Frame {
    let dir = scratch(name);
    let exr = dir.join("f.exr");
    let png = dir.join("f.png");
    let mut args = vec![
        "render", "sphere", "--size", "128x128", "--env", "uniform=1", "--light", "dir=0,-1,0,color=0", "--background", "transparent", "--exr",
        exr.to_str().unwrap(), "--out", png.to_str().unwrap(), "--ibl-cache", "none",
    ];
    args.extend_from_slice(extra);
    run_ok(&args);
    read_exr(&exr)
}

/// The largest |channel - 1| over the covered pixels outside the silhouette band, and
/// how many pixels that was.
fn worst_deviation_from_one(f: &Frame) -> (f64, usize) {
    let (mut n, mut worst) = (0, 0.0f64);
    for (x, y, cos_view, _) in sphere_pixels(f) {
        if cos_view < MIN_COS_VIEW {
            continue;
        }
        let p = f.px(x, y);
        for c in &p[..3] {
            worst = worst.max((*c as f64 - 1.0).abs());
        }
        n += 1;
    }
    (worst, n)
}

#[test]
fn furnace_lambert_white_reads_one_everywhere() {
    let f = furnace_render("ibl-furnace-lambert", &["--shading", "lambert", "--albedo", "1"]);
    let (worst, n) = worst_deviation_from_one(&f);
    eprintln!("lambert furnace: worst |pixel - 1| = {worst:.2e} over {n} pixels");
    assert!(worst < 1e-3, "a lambert furnace pixel is {worst} from 1");
    assert!(n > 2000, "{n} pixels checked");
}

#[test]
fn furnace_white_metal_with_compensation_reads_one() {
    for s in ["1", "0.75", "0.5", "0.25", "0"] {
        let f = furnace_render(&format!("ibl-furnace-metal-{s}"), &["--shading", "standard", "--albedo", "1", "--metallic", "1", "--smoothness", s]);
        let (worst, n) = worst_deviation_from_one(&f);
        assert!(n > 2000, "{n} pixels checked");
        eprintln!("smoothness {s}: worst |pixel - 1| = {worst:.2e}");
        assert!(worst < 0.01, "white metal at smoothness {s} is not 1 within 1%: worst deviation {worst}");
    }
}

/// Without compensation the pixel is the single-scatter albedo E(N·V) that `kagami
/// furnace` integrates on the CPU mirror: the DFG table's x + y. The table is sampled
/// (1024 points per node) and linearly interpolated between 128 nodes; measured on
/// lavapipe: worst 2.5e-4 (roughness 0.5); the bound has 4x margin for devices that
/// filter with fewer bits of weight.
#[test]
fn furnace_white_metal_without_compensation_shows_the_single_scatter_loss() {
    const BOUND: f64 = 1e-3;
    for (s, smooth) in [("0.5", 0.5), ("0", 0.0)] {
        let f = furnace_render(&format!("ibl-furnace-ss-{s}"), &["--shading", "standard", "--albedo", "1", "--metallic", "1", "--smoothness", s, "--multiscatter", "off"]);
        let m = kagami::furnace::FurnaceMaterial { albedo: 1.0, metallic: 1.0, smoothness: smooth };
        let mut worst = 0.0f64;
        let mut checked = 0;
        // A few rings of N·V: the mirror's E is slow, so sample pixels along the middle row.
        let y = f.height / 2;
        for (x, py, cos_view, _) in sphere_pixels(&f).into_iter().filter(|p| p.1 == y) {
            if cos_view < 0.3 || x % 4 != 0 {
                continue;
            }
            let e = kagami::furnace::cpu_reference(kagami::brdf::ShadingModel::Standard, m, cos_view);
            let p = f.px(x, py)[0] as f64;
            worst = worst.max((p - e).abs());
            assert!((p - e).abs() < BOUND, "smoothness {s}, N·V {cos_view:.3}: pixel {p:.5} vs mirror E {e:.5}");
            checked += 1;
        }
        assert!(checked >= 8);
        // The loss is real: at roughness 1 a white metal keeps well under all the light.
        if smooth == 0.0 {
            let c = f.px(f.width / 2, f.height / 2)[0];
            assert!(c < 0.9, "single-scatter white metal at roughness 1 reads {c}, no loss shown");
        }
        eprintln!("smoothness {s}: worst |pixel - E_mirror| = {worst:.2e} over {checked} pixels");
    }
}

/// f64 real SH basis, the same order and constants as ibl.glsl's sh_basis.
fn sh_basis(d: DVec3) -> [f64; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    let c0 = 0.5 / PI.sqrt();
    let c1 = (3.0 / (4.0 * PI)).sqrt();
    let c2 = (15.0 / (4.0 * PI)).sqrt();
    let c3 = (5.0 / (16.0 * PI)).sqrt();
    let c4 = (15.0 / (16.0 * PI)).sqrt();
    [c0, c1 * y, c1 * z, c1 * x, c2 * x * y, c2 * y * z, c3 * (3.0 * z * z - 1.0), c2 * x * z, c4 * (x * x - y * y)]
}

/// The GPU environment of `img` on a validating context; returns it with what is needed
/// to read it back, and asserts no validation message at the end.
struct Gpu {
    ctx: kagami::render::Context,
    submitter: kagami::vk::Submitter,
    layout: kagami::vk::DescriptorSetLayout,
}

impl Gpu {
    fn new() -> Gpu {
        let ctx = kagami::render::Context::new(true, kagami::vk::DeviceChoice::Auto).expect("a Vulkan device");
        let submitter = kagami::vk::Submitter::new(&ctx.device).unwrap();
        let layout = ibl::env_set_layout(&ctx.device).unwrap();
        Gpu { ctx, submitter, layout }
    }
    fn env(&mut self, img: &EnvImage, params: IblParams) -> GpuEnvironment {
        GpuEnvironment::new(&self.ctx.device, &mut self.submitter, &self.layout, Some(img), EnvTransform::default(), params, None).unwrap()
    }
    fn read(&mut self, env: &GpuEnvironment) -> Vec<Vec<f32>> {
        env.read_back(&self.ctx.device, &mut self.submitter).unwrap().0
    }
}

impl Drop for Gpu {
    fn drop(&mut self) {
        let n = self.ctx.validation_messages();
        if !std::thread::panicking() {
            assert_eq!(n, 0, "validation messages were reported");
        }
    }
}

/// An environment made only of SH bands 0-2 is projected exactly: the GPU's coefficients
/// equal the ones it was made from within 1e-4 (relative to the largest), so the
/// irradiance they give is exact to that too.
#[test]
fn sh_of_a_band_limited_environment_is_exact() {
    let coeffs: [[f64; 3]; 9] = [
        [3.0, 2.5, 2.0],
        [0.8, 0.6, 0.4],
        [-0.3, 0.2, 0.1],
        [0.5, -0.4, 0.3],
        [0.2, 0.1, -0.2],
        [-0.1, 0.3, 0.2],
        [0.25, -0.15, 0.1],
        [0.1, 0.1, 0.3],
        [-0.2, 0.2, 0.05],
    ];
    let (w, h) = (1024u32, 512u32);
    let mut rgba = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let d = DVec3::from(envmod::equirect_to_dir((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64));
            let b = sh_basis(d);
            for c in 0..3 {
                let v: f64 = (0..9).map(|i| coeffs[i][c] * b[i]).sum();
                assert!(v > 0.0, "the test environment must be positive");
                rgba.push(v as f32);
            }
            rgba.push(1.0);
        }
    }
    let img = EnvImage::from_rgba("sh-bands", w, h, rgba).unwrap();
    let mut gpu = Gpu::new();
    let env = gpu.env(&img, IblParams { levels: 1, ..IblParams::default() });
    let scale = coeffs.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..9 {
        for c in 0..3 {
            let err = (env.sh[i][c] as f64 - coeffs[i][c]).abs() / scale;
            assert!(err < 1e-4, "coefficient {i} channel {c}: GPU {} vs {} (relative {err:.2e})", env.sh[i][c], coeffs[i][c]);
        }
    }
    // And the irradiance of those coefficients is the closed form E = sum A_l L_lm Y_lm.
    let cb = env.ibl_cb(0, 0);
    for d in [DVec3::Y, DVec3::NEG_Z, DVec3::new(0.3, -0.5, 0.8).normalize()] {
        let b = sh_basis(d);
        for c in 0..3 {
            let exact: f64 = (0..9).map(|i| SH_BAND_FACTOR[SH_BAND[i]] * coeffs[i][c] * b[i]).sum();
            let gpu_e: f64 = (0..9).map(|i| cb.sh[i][c] as f64 * b[i]).sum();
            assert!((gpu_e - exact).abs() < 1e-4 * exact.abs().max(1.0), "E({d:?}) channel {c}: {gpu_e} vs {exact}");
        }
    }
}

/// The exact irradiance of an equirectangular image at normal n: the sum over texels of
/// L max(0, n·d) dΩ (the image is the environment; this is its integral).
fn exact_irradiance(img: &EnvImage, n: DVec3) -> [f64; 3] {
    let (w, h) = (img.width as usize, img.height as usize);
    let mut e = [0.0f64; 3];
    for y in 0..h {
        let v = (y as f64 + 0.5) / h as f64;
        let d_omega = (2.0 * PI / w as f64) * (PI / h as f64) * (PI * v).sin();
        for x in 0..w {
            let d = DVec3::from(envmod::equirect_to_dir((x as f64 + 0.5) / w as f64, v));
            let c = n.dot(d);
            if c <= 0.0 {
                continue;
            }
            let i = (y * w + x) * 4;
            for k in 0..3 {
                e[k] += img.rgba[i + k] as f64 * c * d_omega;
            }
        }
    }
    e
}

/// SH irradiance of the sample sky against its exact irradiance. Nine coefficients
/// cannot represent the sun (a few texels at up to 65504): for a point source of
/// irradiance E0 the 3-band irradiance is E0 (1/4 + cos/2 + 5/16 P2(cos)), which is off
/// by 0.0625 E0 facing it and behind it and by 0.094 E0 at 90 degrees: at most 9.4% of
/// the sun's share, and the sky's smooth rest is represented far better. So the bound
/// is 10% of the peak irradiance; measured over 26 normals on lavapipe: 5.8%.
#[test]
fn sh_irradiance_of_the_sample_sky_is_within_the_band_limit_error() {
    let Some(path) = sample_sky() else { return };
    let img = EnvImage::load(&envmod::EnvSource::File(path), 16384).unwrap();
    let mut gpu = Gpu::new();
    let env = gpu.env(&img, IblParams { levels: 1, ..IblParams::default() });
    let cb = env.ibl_cb(0, 0);
    let mut normals = Vec::new();
    for &y in &[-1.0, -0.5, 0.0, 0.5, 1.0f64] {
        let r = (1.0 - y * y).sqrt();
        let k = if r > 0.0 { 6 } else { 1 };
        for j in 0..k {
            let a = 2.0 * PI * j as f64 / k as f64;
            normals.push(DVec3::new(r * a.cos(), y, r * a.sin()));
        }
    }
    let exact: Vec<[f64; 3]> = normals.iter().map(|&n| exact_irradiance(&img, n)).collect();
    let peak = exact.iter().flatten().fold(0.0f64, |m, v| m.max(*v));
    let mut worst = 0.0f64;
    for (n, e) in normals.iter().zip(&exact) {
        let b = sh_basis(*n);
        for c in 0..3 {
            let sh: f64 = (0..9).map(|i| cb.sh[i][c] as f64 * b[i]).sum::<f64>().max(0.0);
            worst = worst.max((sh - e[c]).abs() / peak);
        }
    }
    eprintln!("sample sky: SH irradiance vs exact, worst error {:.2}% of the peak irradiance {peak:.1}", worst * 100.0);
    assert!(worst < 0.10, "SH irradiance error {worst} of the peak exceeds the band-limit bound");
}

/// The prefiltered value of direction n at GGX alpha, brute force: the radiance
/// averaged with the weight the importance sampler's estimate converges to,
/// D(h) (n·l) over directions l (V = N = R: the pdf of l is D/4, times N·L).
fn prefilter_reference(img: &EnvImage, n: DVec3, alpha: f64) -> [f64; 3] {
    let (w, h) = (img.width as usize, img.height as usize);
    let a2 = alpha * alpha;
    let (mut sum, mut wsum) = ([0.0f64; 3], 0.0f64);
    for y in 0..h {
        let v = (y as f64 + 0.5) / h as f64;
        let d_omega = (PI * v).sin();
        for x in 0..w {
            let l = DVec3::from(envmod::equirect_to_dir((x as f64 + 0.5) / w as f64, v));
            let nl = n.dot(l);
            if nl <= 0.0 {
                continue;
            }
            let hv = (n + l).normalize();
            let nh = n.dot(hv);
            let dd = nh * nh * (a2 - 1.0) + 1.0;
            let d = a2 / (PI * dd * dd);
            let wt = d * nl * d_omega;
            let i = (y * w + x) * 4;
            for k in 0..3 {
                sum[k] += img.rgba[i + k] as f64 * wt;
            }
            wsum += wt;
        }
    }
    [sum[0] / wsum, sum[1] / wsum, sum[2] / wsum]
}

/// Vulkan's cube face directions (as ibl.glsl's cube_dir).
fn cube_dir(face: usize, s: f64, t: f64) -> DVec3 {
    match face {
        0 => DVec3::new(1.0, -t, -s),
        1 => DVec3::new(-1.0, -t, s),
        2 => DVec3::new(s, 1.0, t),
        3 => DVec3::new(s, -1.0, -t),
        4 => DVec3::new(s, -t, 1.0),
        _ => DVec3::new(-s, -t, -1.0),
    }
    .normalize()
}

/// Worst relative error per level (levels 1..) of the prefiltered cube of `img` against
/// the brute-force integral, over a grid of texels on every face.
fn prefilter_errors(gpu: &mut Gpu, img: &EnvImage, params: IblParams) -> Vec<f64> {
    let env = gpu.env(img, params);
    let mips = gpu.read(&env);
    let face = env.prefiltered.desc.width as usize;
    let levels = mips.len();
    let mut out = Vec::new();
    for (l, mip) in mips.iter().enumerate().skip(1) {
        let size = (face >> l).max(1);
        let rough = l as f64 / (levels - 1) as f64;
        let mut worst = 0.0f64;
        for f in 0..6 {
            for (gx, gy) in [(1usize, 1usize), (1, 3), (3, 1), (3, 3), (2, 2)] {
                let (x, y) = (gx * size / 4, gy * size / 4);
                let s = (x as f64 + 0.5) / size as f64 * 2.0 - 1.0;
                let t = (y as f64 + 0.5) / size as f64 * 2.0 - 1.0;
                let r = prefilter_reference(img, cube_dir(f, s, t), rough * rough);
                let i = ((f * size + y) * size + x) * 4;
                let scale = r.iter().fold(0.0f64, |m, v| m.max(*v)).max(1e-3);
                for c in 0..3 {
                    worst = worst.max((mip[i + c] as f64 - r[c]).abs() / scale);
                }
            }
        }
        out.push(worst);
    }
    out
}

/// The prefiltered cube against the brute-force integral of the same lobe, per
/// roughness level, on the studio environment (soft boxes on a gradient). The bounds are
/// the errors measured on lavapipe at the default parameters (1024 samples, PDF-based
/// source mips, bias 0) with a margin of about 1.8x; a wrong mip bias (+4: every sample
/// reads a source mip 16x coarser) must break them.
#[test]
fn prefiltered_cube_matches_the_lobe_integral_and_a_wrong_mip_bias_fails() {
    // Levels 1..4 = roughness 0.25, 0.5, 0.75, 1: measured worst relative error
    // 0.0062, 0.0065, 0.0100, 0.0228.
    const BOUNDS: [f64; 4] = [0.012, 0.012, 0.018, 0.04];
    let img = EnvImage::load(&envmod::EnvSource::Studio, 16384).unwrap();
    let mut gpu = Gpu::new();
    let good = prefilter_errors(&mut gpu, &img, IblParams::default());
    eprintln!("prefilter vs integral, worst relative error per level: {good:?}");
    for (l, (e, b)) in good.iter().zip(BOUNDS).enumerate() {
        assert!(*e < b, "level {} (roughness {}): error {e} over the bound {b}", l + 1, (l + 1) as f64 / 4.0);
    }
    let bad = prefilter_errors(&mut gpu, &img, IblParams { mip_bias: 4.0, ..IblParams::default() });
    eprintln!("with mip bias +4: {bad:?}");
    assert!(bad.iter().zip(BOUNDS).any(|(e, b)| *e > b), "a +4 mip bias went unnoticed: {bad:?}");
}

/// Not a check: the table of prefilter error against samples and mip bias for the notes
/// (`cargo test --release --test ibl -- --ignored --nocapture prefilter_error_table`).
#[test]
#[ignore]
fn prefilter_error_table() {
    let img = EnvImage::load(&envmod::EnvSource::Studio, 16384).unwrap();
    let mut gpu = Gpu::new();
    for samples in [64, 256, 1024, 4096] {
        for bias in [0.0f32, 1.0] {
            let e = prefilter_errors(&mut gpu, &img, IblParams { samples, mip_bias: bias, ..IblParams::default() });
            eprintln!("samples {samples:5} bias {bias}: {}", e.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(" "));
        }
    }
}

#[test]
fn prefiltering_is_deterministic() {
    let img = EnvImage::load(&envmod::EnvSource::Studio, 16384).unwrap();
    let mut gpu = Gpu::new();
    let a = gpu.env(&img, IblParams::default());
    let b = gpu.env(&img, IblParams::default());
    let (ma, mb) = (gpu.read(&a), gpu.read(&b));
    assert_eq!(ma.len(), mb.len());
    for (l, (x, y)) in ma.iter().zip(&mb).enumerate() {
        assert!(x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()), "mip {l} differs between two runs");
    }
    assert!(a.sh.iter().flatten().zip(b.sh.iter().flatten()).all(|(p, q)| p.to_bits() == q.to_bits()), "SH differ between two runs");
}

/// A cold render, a render that fills the cache, and one that reads it: the same frame.
#[test]
fn cache_hit_draws_the_cold_frame() {
    let dir = scratch("ibl-cache");
    let cache = dir.join("cache");
    let frame = |name: &str, cache_arg: &str| -> (Frame, String) {
        let exr = dir.join(format!("{name}.exr"));
        let out = run_ok(&["render", "--size", "96x64", "--exr", exr.to_str().unwrap(), "--out", dir.join("x.png").to_str().unwrap(), "--ibl-cache", cache_arg, "--stats"]);
        (read_exr(&exr), String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr))
    };
    let (cold, _) = frame("cold", "none");
    let (miss, s1) = frame("miss", cache.to_str().unwrap());
    let (hit, s2) = frame("hit", cache.to_str().unwrap());
    assert!(s1.contains("cache miss"), "first cached render should miss:\n{s1}");
    assert!(s2.contains("cache hit"), "second cached render should hit:\n{s2}");
    for (name, f) in [("miss", &miss), ("hit", &hit)] {
        assert!(cold.rgba.iter().zip(&f.rgba).all(|(a, b)| a.to_bits() == b.to_bits()), "{name} frame differs from the cold one");
    }
}

#[test]
fn bad_environment_files_are_clear_errors() {
    let dir = scratch("ibl-bad");
    let png = dir.join("x.png");
    let png = png.to_str().unwrap();
    let truncated = dir.join("truncated.hdr");
    std::fs::write(&truncated, b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 8 +X 16\n\x02\x02\x00").unwrap();
    let garbage = dir.join("garbage.exr");
    std::fs::write(&garbage, b"not an exr at all").unwrap();
    let wrong = dir.join("sky.png");
    std::fs::write(&wrong, b"x").unwrap();
    for (path, words) in [(&truncated, "Radiance HDR"), (&garbage, "OpenEXR"), (&wrong, "unsupported environment format")] {
        let out = run(&["render", "--size", "32x32", "--env", path.to_str().unwrap(), "--out", png, "--ibl-cache", "none"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}: {err}", path.display());
        assert!(err.contains(path.file_name().unwrap().to_str().unwrap()) && err.contains(words), "{}: {err}", path.display());
        assert!(!err.contains("panicked"), "{err}");
    }
    let out = run(&["render", "--size", "32x32", "--env", dir.join("missing.hdr").to_str().unwrap(), "--out", png]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.hdr"));
}

/// NaN, infinite and negative texels are cleaned and counted with a warning, a non-2:1
/// image warns, and the frame is finite.
#[test]
fn nan_inf_negative_texels_are_clamped_counted_and_warned() {
    let dir = scratch("ibl-nan");
    let exr = dir.join("bad.exr");
    let (w, h) = (48u32, 32u32);
    let mut rgba = vec![0.5f32; (w * h * 4) as usize];
    rgba[0] = f32::NAN;
    rgba[5] = f32::INFINITY;
    rgba[10] = -2.0;
    let frame = kagami::vk::Readback { width: w, height: h, rgba, display: None, half: None };
    kagami::output::write_exr(&exr, &frame).unwrap();
    let out_exr = dir.join("out.exr");
    let out = run_ok(&["render", "--size", "64x64", "--env", exr.to_str().unwrap(), "--exr", out_exr.to_str().unwrap(), "--out", dir.join("o.png").to_str().unwrap(), "--ibl-cache", "none"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("1 NaN texel") && err.contains("1 negative texel") && err.contains("clamped to 65504"), "{err}");
    assert!(err.contains("not 2:1"), "{err}");
    let f = read_exr(&out_exr);
    assert!(f.rgba.iter().all(|v| v.is_finite()), "the frame has non-finite values");
}

/// The split sum against the Monte Carlo reference of the same light and BRDF on the
/// default scene under the studio: the mean error over covered pixels is small (the
/// split sum's N = V = R assumption and the SH band limit), and both are finite.
#[test]
fn split_sum_is_close_to_the_monte_carlo_reference() {
    let dir = scratch("ibl-reference");
    let render = |name: &str, extra: &[&str]| -> Frame {
        let exr = dir.join(format!("{name}.exr"));
        let png = dir.join("x.png");
        let mut args = vec!["render", "--size", "96x64", "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap(), "--multiscatter", "off", "--background", "transparent", "--ibl-cache", "none"];
        args.extend_from_slice(extra);
        run_ok(&args);
        read_exr(&exr)
    };
    let split = render("split", &[]);
    let reference = render("reference", &["--ibl", "reference=256"]);
    let (mut sum, mut n, mut base) = (0.0f64, 0usize, 0.0f64);
    for (a, b) in split.rgba.chunks_exact(4).zip(reference.rgba.chunks_exact(4)) {
        assert!(a.iter().chain(b).all(|v| v.is_finite()));
        if b[3] < 1.0 {
            continue;
        }
        for c in 0..3 {
            sum += (a[c] as f64 - b[c] as f64).abs();
            base += b[c] as f64;
        }
        n += 1;
    }
    let rel = sum / base;
    eprintln!("split sum vs reference (256 spp): mean relative difference {rel:.4} over {n} pixels");
    assert!(n > 1000);
    // Measured 0.053 on lavapipe (the noise of 256 samples included); a split sum that
    // lost its specular or irradiance term, or a reference with another BRDF (the
    // Frostbite diffuse before the glTF BRDF landed: 0.24), is off by far more.
    assert!(rel < 0.08, "split sum and reference differ by {rel} on average");
}

/// The DFG table against the mirror's own quadrature of the directional albedo (not
/// the importance-sampled estimator the table uses): x + y is a white conductor's E(N·V),
/// y that of a conductor with f0 = 0 (kagami furnace's integral, accurate to 1e-4). The
/// table takes 1024 visible-normal samples per node: measured on lavapipe, worst 6.1e-4;
/// the bound has 2.5x margin (sampling D alone, the same nodes were 7e-3 off).
#[test]
fn dfg_table_matches_the_mirror_quadrature() {
    const BOUND: f64 = 1.5e-3;
    let mut gpu = Gpu::new();
    let img = EnvImage::load(&envmod::EnvSource::Uniform([1.0; 3]), 16384).unwrap();
    let env = gpu.env(&img, IblParams { levels: 1, ..IblParams::default() });
    let (_, table) = env.read_back(&gpu.ctx.device, &mut gpu.submitter).unwrap();
    let n = IblParams::default().dfg_size as usize;
    let mut worst = 0.0f64;
    for &i in &[n / 5, n / 2, 4 * n / 5, n - 1] {
        for &j in &[n / 4, n / 2, 3 * n / 4, n - 1] {
            let nov = i as f64 / (n - 1) as f64;
            let rough = j as f64 / (n - 1) as f64;
            let t = ((j * n + i) * 4, 0);
            let (a, b) = (table[t.0] as f64, table[t.0 + 1] as f64);
            let m = |albedo| kagami::furnace::FurnaceMaterial { albedo, metallic: 1.0, smoothness: 1.0 - rough };
            let e1 = kagami::furnace::cpu_reference(kagami::brdf::ShadingModel::Standard, m(1.0), nov);
            let e0 = kagami::furnace::cpu_reference(kagami::brdf::ShadingModel::Standard, m(0.0), nov);
            let err = ((a + b) - e1).abs().max((b - e0).abs());
            worst = worst.max(err);
            assert!(err < BOUND, "DFG node N·V {nov:.3}, roughness {rough:.3}: table ({a:.5}, {b:.5}) vs mirror E(1) {e1:.5}, E(0) {e0:.5}");
        }
    }
    eprintln!("DFG table vs mirror quadrature: worst {worst:.2e}");
}

/// Multi-scatter compensation of punctual lights: `kagami furnace`'s GPU integral of a
/// white metal under the quadrature's directional lights, with compensation, reads 1:
/// the lobe is scaled by 1/E_ss(N·V) from the DFG table, so the integral is the
/// quadrature's E_ss over the table's. Rough and medium surfaces, where the 64x128 node
/// set resolves the lobe (its own error is under 1e-3 there); bound 1%, measured below.
/// Without compensation the same integral is the single-scatter loss (< 0.9 at roughness 1).
#[test]
fn punctual_multiscatter_compensation_restores_a_white_metals_energy() {
    let ctx = kagami::render::Context::new(true, kagami::vk::DeviceChoice::Auto).expect("a Vulkan device");
    let nodes = kagami::furnace::Nodes { theta: 64, phi: 128 };
    let mus = [1.0, 0.7, 0.3];
    let mut worst = 0.0f64;
    for smooth in [0.0, 0.25, 0.5] {
        let m = kagami::furnace::FurnaceMaterial { albedo: 1.0, metallic: 1.0, smoothness: smooth };
        let on = kagami::furnace::gpu_with(&ctx, kagami::brdf::ShadingModel::Standard, m, &mus, nodes, true).unwrap();
        let off = kagami::furnace::gpu_with(&ctx, kagami::brdf::ShadingModel::Standard, m, &mus, nodes, false).unwrap();
        for ((e_on, e_off), mu) in on.iter().zip(&off).zip(mus) {
            worst = worst.max((e_on - 1.0).abs());
            assert!((e_on - 1.0).abs() < 0.01, "smoothness {smooth}, mu {mu}: compensated E = {e_on} (uncompensated {e_off})");
            if smooth == 0.0 {
                assert!(*e_off < 0.9, "smoothness 0, mu {mu}: uncompensated E = {e_off} shows no loss");
            }
        }
    }
    eprintln!("punctual multi-scatter compensation: worst |E - 1| = {worst:.2e}");
    assert_eq!(ctx.validation_messages(), 0);
}

/// `kagami golden --env` renders every case under that environment: the spheres goldens
/// were made under the default studio, so `--env studio` matches them and `--env none`
/// (the constant ambient) must not.
#[test]
fn golden_env_applies_to_every_case() {
    let dir = scratch("ibl-golden-env");
    let manifest = repo_path("tests/golden/cases.json");
    let m = manifest.to_str().unwrap();
    let out = dir.to_str().unwrap();
    run_ok(&["golden", "--manifest", m, "--filter", "spheres-lambert", "--env", "studio", "--out", out]);
    let bad = run(&["golden", "--manifest", m, "--filter", "spheres-lambert", "--env", "none", "--out", out]);
    assert_ne!(bad.status.code(), Some(0), "the goldens made under the studio matched a frame without it");
}
