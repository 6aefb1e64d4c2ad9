//! The environment's sun split into a directional light (`--env-sun auto`,
//! scene/env_sun.rs): the same light as the unsplit map where nothing is shadowed, the
//! background still showing the sun, the split said in `--stats`, and the shared sky's
//! sun found where it is.

mod common;
use common::*;
use std::path::Path;

/// A 512×256 sky: a gradient and a sun disc of 1.5° radius at `sun` (unit, toward the
/// sun), `sun_radiance` bright (under RGBA16F's 65504, so the unsplit map keeps it all).
fn write_sky(path: &Path, sun: [f32; 3], sun_radiance: f32) {
    let (w, h) = (512u32, 256u32);
    let mut img = image::Rgb32FImage::new(w, h);
    for (x, y, p) in img.enumerate_pixels_mut() {
        let (u, v) = ((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
        let d = kagami::scene::env::equirect_to_dir(u, v);
        let cos = d[0] * sun[0] as f64 + d[1] * sun[1] as f64 + d[2] * sun[2] as f64;
        let sky = 0.4 + 0.6 * d[1].max(0.0) as f32;
        *p = if cos > (1.5f64).to_radians().cos() { image::Rgb([sun_radiance, sun_radiance * 0.95, sun_radiance * 0.85]) } else { image::Rgb([sky * 0.6, sky * 0.75, sky]) };
    }
    image::DynamicImage::ImageRgb32F(img).save_with_format(path, image::ImageFormat::OpenExr).unwrap();
}

fn render(dir: &Path, env: &Path, tag: &str, extra: &[&str]) -> (Frame, String) {
    let (png, exr) = (dir.join(format!("{tag}.png")), dir.join(format!("{tag}.exr")));
    let o = run_ok(&[
        &["render", "sphere", "--shading", "standard", "--albedo", "1", "--metallic", "0", "--smoothness", "0", "--env", env.to_str().unwrap(), "--size", "96x96", "--stats"][..],
        &["--out", png.to_str().unwrap(), "--exr", exr.to_str().unwrap()],
        extra,
    ]
    .concat());
    (read_exr(&exr), String::from_utf8_lossy(&o.stdout).into_owned())
}

/// The largest error of the 9-coefficient SH irradiance of a unit directional light, by
/// its closed form (Ramamoorthi and Hanrahan 2001: A₀ = π, A₁ = 2π/3, A₂ = π/4), against
/// the exact clamped cosine: max over c of |max(c, 0) − (1/4 + c/2 + 5/32·(3c² − 1))|
/// (3/32 at the terminator).
fn sh9_directional_error() -> f64 {
    (0..=20000).map(|k| -1.0 + k as f64 / 10000.0).map(|c: f64| (c.max(0.0) - (0.25 + 0.5 * c + 5.0 / 32.0 * (3.0 * c * c - 1.0))).abs()).fold(0.0, f64::max)
}

/// A white rough dielectric sphere (standard, roughness 1) on a sky whose sun carries
/// most of its light: lit by the split (sun as a directional light + the sun-free map) it
/// reads as lit by the whole map: the mean over the sphere within 1%, and every pixel
/// within what the unsplit map's SH9 irradiance gets wrong about a sun (the split is the
/// exact one of the two there: the directional light's clamped cosine).
#[test]
fn the_split_sun_lights_as_the_unsplit_map() {
    let dir = scratch("env-sun");
    let sky = dir.join("sky.exr");
    let s = glam::Vec3::new(0.5, 0.6, 0.62).normalize();
    write_sky(&sky, s.to_array(), 20000.0);
    let (split, stats) = render(&dir, &sky, "split", &[]);
    let line = stats.lines().find(|l| l.starts_with("env sun:   split out into a directional light")).unwrap_or_else(|| panic!("no split: {stats}"));
    let irradiance: f64 = line.split("irradiance ").nth(1).and_then(|r| r.split_whitespace().nth(1)).and_then(|g| g.parse().ok()).expect("the sun's irradiance in --stats");
    let (whole, stats_off) = render(&dir, &sky, "whole", &["--env-sun", "off"]);
    assert!(!stats_off.contains("env sun:"), "{stats_off}");
    // White Lambert: the sun's radiance off the sphere is E cos/π; SH9 errs by up to
    // sh9_directional_error() of E/π. The 10% more covers the rough specular lobe's own
    // split-sum error and the disc's 1.5° radius.
    let bound = sh9_directional_error() * irradiance / std::f64::consts::PI * 1.1;
    let (mut sum_split, mut sum_whole, mut worst) = (0.0f64, 0.0f64, 0.0f64);
    let mut n = 0;
    for (a, b) in split.rgba.chunks_exact(4).zip(whole.rgba.chunks_exact(4)) {
        if a[3] < 1.0 || b[3] < 1.0 {
            continue;
        }
        n += 1;
        sum_split += a[1] as f64;
        sum_whole += b[1] as f64;
        worst = worst.max((a[1] as f64 - b[1] as f64).abs());
    }
    assert!(n > 3000, "the sphere covers {n} pixels");
    let mean = (sum_split / sum_whole - 1.0).abs();
    eprintln!("split against whole: mean {:.3}%, worst pixel {worst:.3} (bound {bound:.3}, sun irradiance {irradiance:.2}) over {n} pixels", mean * 100.0);
    assert!(mean < 0.01, "the split sphere is {:.2}% off the unsplit one on average", mean * 100.0);
    assert!(worst <= bound, "a pixel differs by {worst}, more than SH9's error for this sun ({bound})");
    // The sun still shows in the background: the brightest texel seen from the sphere's
    // camera is not where the sun is (behind the viewer), so check the EXR of the sky
    // rendered with the camera looking at the sun.
    let eye = format!("--camera=eye=0,0,0,target={},{},{}", s.x, s.y, s.z);
    let (png, exr) = (dir.join("look.png"), dir.join("look.exr"));
    run_ok(&["render", "sphere", "--env", sky.to_str().unwrap(), "--size", "64x64", "--fov", "20", &eye, "--out", png.to_str().unwrap(), "--exr", exr.to_str().unwrap()]);
    let seen = read_exr(&exr);
    let brightest = seen.rgba.chunks_exact(4).map(|p| p[1]).fold(0f32, f32::max);
    assert!(brightest > 1000.0, "the background lost the sun (brightest {brightest})");
}

/// The shared sky: its sun is split, toward the brightest part of the map, carrying most
/// of its light with its full energy (above RGBA16F's 65504 before the split).
#[test]
fn the_shared_sky_s_sun_is_split_with_its_full_energy() {
    let sky = repo_path("../shared/environments/qwantani_afternoon_puresky_1k.hdr");
    if !sky.is_file() {
        kagami::testdata::skip("the_shared_sky_s_sun_is_split_with_its_full_energy", "the shared environments folder is absent");
        return;
    }
    let img = kagami::scene::env::EnvImage::load_full_range(&kagami::scene::env::EnvSource::File(sky.clone()), 16384).unwrap();
    let split = kagami::scene::env_sun::split_sun(&img, kagami::scene::env_sun::SUN_MIN_SHARE).expect("the shared sky's sun");
    // Measured on the file: 15 texels of 1024×512, 78.6% of the luminous flux, 41° above
    // the horizon.
    assert!(split.sun.share > 0.7 && split.sun.texels < 64, "{:?}", split.sun);
    let elevation = split.sun.direction.y.asin().to_degrees();
    assert!((elevation - 41.0).abs() < 1.5, "sun elevation {elevation}°");
    // Clamped at load, the sun would lose a fifth of its light: the split keeps it.
    let clamped = kagami::scene::env::EnvImage::load(&kagami::scene::env::EnvSource::File(sky), 16384).unwrap();
    let clamped_split = kagami::scene::env_sun::split_sun(&clamped, kagami::scene::env_sun::SUN_MIN_SHARE).unwrap();
    assert!(split.sun.irradiance[1] > 1.15 * clamped_split.sun.irradiance[1], "{:?} against {:?}", split.sun.irradiance, clamped_split.sun.irradiance);
}

/// A sky without a sun is not split, and the image read to look for one is what the frame
/// uploads (not read a second time): the same frame as `--env-sun off`, which reads the
/// file in the renderer, bit for bit; the clamp of a too-bright texel is warned about in
/// both.
#[test]
fn a_sky_without_a_sun_draws_as_with_the_split_off() {
    let dir = scratch("env-sun-none");
    let sky = dir.join("sky.exr");
    // A dim sun that carries too little of the light, and one texel above RGBA16F's range
    // at the zenith row (1e-6 sr: 1% of the light, no sun either).
    write_sky(&sky, [0.0, 1.0, 0.0], 3.0);
    let mut img = image::open(&sky).unwrap().to_rgb32f();
    img.put_pixel(5, 0, image::Rgb([7e4, 7e4, 7e4]));
    image::DynamicImage::ImageRgb32F(img).save_with_format(&sky, image::ImageFormat::OpenExr).unwrap();
    let (auto, stats) = render(&dir, &sky, "auto", &[]);
    assert!(!stats.contains("env sun:"), "a dim sun was split: {stats}");
    let (off, _) = render(&dir, &sky, "off", &["--env-sun", "off"]);
    assert!(auto.rgba.iter().zip(&off.rgba).all(|(a, b)| a.to_bits() == b.to_bits()), "the preloaded map draws differently from the one the renderer reads");
    for args in [vec![], vec!["--env-sun", "off"]] {
        let o = run(&[&["render", "sphere", "--env", sky.to_str().unwrap(), "--size", "16x16", "--out", dir.join("w.png").to_str().unwrap()][..], &args].concat());
        assert!(String::from_utf8_lossy(&o.stderr).contains("clamped to 65504"), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    }
}
