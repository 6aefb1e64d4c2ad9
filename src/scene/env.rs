//! HDR environments: equirectangular images loaded from Radiance `.hdr` or OpenEXR
//! files, or generated (the `studio` environment, a uniform one), checked and cleaned
//! before the GPU turns them into cube maps (render/ibl.rs). No Vulkan here.
//!
//! Equirectangular convention (kagami's, used by every shader and the mirror):
//! pixel column u in [0, 1) is the longitude phi = 2 pi (u - 1/2), row v in [0, 1) the
//! polar angle theta = pi v from +Y, row 0 at the top (+Y, the zenith). The direction
//! of (phi, theta) is (sin theta sin phi, cos theta, -sin theta cos phi): the image's
//! centre column looks down -Z (where the default camera looks), u = 3/4 is +X, and
//! longitude grows from -Z toward +X. `--env-rotation` turns the environment about +Y.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Where an environment comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvSource {
    /// The built-in studio: a sky gradient and rectangular soft boxes, made at load.
    Studio,
    /// Every direction the same radiance (white-furnace tests).
    Uniform([f32; 3]),
    /// An equirectangular `.hdr` or `.exr` file.
    File(PathBuf),
}

impl EnvSource {
    /// Parses `--env`'s value: `studio`, `uniform=r,g,b` (or one grey value), or a path.
    /// (`none` is handled by the caller: no environment.)
    pub fn parse(s: &str) -> Result<EnvSource, String> {
        if s == "studio" {
            return Ok(EnvSource::Studio);
        }
        if let Some(v) = s.strip_prefix("uniform=") {
            let parts: Vec<&str> = v.split(',').collect();
            let nums: Result<Vec<f32>, _> = parts.iter().map(|p| p.trim().parse::<f32>()).collect();
            let nums = nums.map_err(|_| format!("'{s}': uniform= takes a grey value or r,g,b"))?;
            let c = match nums.as_slice() {
                [g] => [*g; 3],
                [r, g, b] => [*r, *g, *b],
                _ => return Err(format!("'{s}': uniform= takes a grey value or r,g,b")),
            };
            if c.iter().any(|x| !x.is_finite() || *x < 0.0) {
                return Err(format!("'{s}': uniform radiance must be finite and >= 0"));
            }
            return Ok(EnvSource::Uniform(c));
        }
        Ok(EnvSource::File(PathBuf::from(s)))
    }

    pub fn describe(&self) -> String {
        match self {
            EnvSource::Studio => "studio".into(),
            EnvSource::Uniform(c) => format!("uniform {},{},{}", c[0], c[1], c[2]),
            EnvSource::File(p) => p.display().to_string(),
        }
    }
}

/// How the environment's settings rotate and scale it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvTransform {
    pub intensity: f32,
    /// Degrees about +Y (counter-clockwise seen from above).
    pub rotation_deg: f32,
}

impl Default for EnvTransform {
    fn default() -> EnvTransform {
        EnvTransform { intensity: 1.0, rotation_deg: 0.0 }
    }
}

/// A scene's environment: where it comes from and how it is turned and scaled.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneEnvironment {
    pub source: EnvSource,
    pub transform: EnvTransform,
    /// With `--env-sun auto` and a sun found: the image as loaded (what the background
    /// shows) and without its sun (what lights the scene, beside the sun's directional
    /// light). None: the source lights as it is.
    pub split: Option<std::sync::Arc<super::env_sun::SunSplit>>,
    /// The image as loaded and cleaned, when it was read already (to look for a sun and
    /// none was split out): the frame uploads it instead of reading the file again.
    pub loaded: Option<std::sync::Arc<EnvImage>>,
}

/// An equirectangular environment ready for upload: linear RGBA f32 (alpha 1), rows top
/// to bottom, every texel finite, >= 0 and <= ENV_MAX.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvImage {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<f32>,
    /// What was changed on load (NaN, negative and out-of-range texels; shape; size).
    pub warnings: Vec<String>,
}

#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    #[error("environment '{path}': {msg}")]
    Bad { path: String, msg: String },
}

/// The largest radiance kept: the cube maps are RGBA16F, whose largest finite value is
/// 65504; a larger (or +Inf) texel would become +Inf there.
pub const ENV_MAX: f32 = 65504.0;

/// Size of the generated studio environment (2:1, like a file's).
const STUDIO_WIDTH: u32 = 512;
const STUDIO_HEIGHT: u32 = 256;
/// A uniform environment needs little resolution (every texel is the same), but the SH
/// projection integrates sin(theta) over its rows by the midpoint rule, whose relative
/// error (pi/H)^2/24 is 2.5e-5 at 128 rows: the furnace tests' 1e-3 needs that.
const UNIFORM_WIDTH: u32 = 256;
const UNIFORM_HEIGHT: u32 = 128;

impl EnvImage {
    /// Loads or generates `source`, downsampled (by 2x2 averaging) until neither side
    /// exceeds `max_dimension`.
    pub fn load(source: &EnvSource, max_dimension: u32) -> Result<EnvImage, EnvError> {
        Self::load_up_to(source, max_dimension, ENV_MAX)
    }

    /// `load` keeping every finite radiance (a sun brighter than RGBA16F holds), for the
    /// sun split (env_sun.rs): what is uploaded is clamped after it (`clamp_to_half`).
    pub fn load_full_range(source: &EnvSource, max_dimension: u32) -> Result<EnvImage, EnvError> {
        Self::load_up_to(source, max_dimension, f32::MAX)
    }

    fn load_up_to(source: &EnvSource, max_dimension: u32, max: f32) -> Result<EnvImage, EnvError> {
        let mut img = match source {
            EnvSource::Studio => studio(),
            EnvSource::Uniform(c) => uniform(*c),
            EnvSource::File(p) => read_file(p)?,
        };
        img.sanitize(max);
        while img.width > max_dimension.max(1) || img.height > max_dimension.max(1) {
            let (w, h) = (img.width, img.height);
            img = img.half();
            img.warnings.push(format!("{w}x{h} is larger than the device allows ({max_dimension}): downsampled to {}x{}", img.width, img.height));
        }
        Ok(img)
    }

    /// From raw RGBA f32 texels (tests, generated environments); cleaned like a file.
    pub fn from_rgba(name: &str, width: u32, height: u32, rgba: Vec<f32>) -> Result<EnvImage, EnvError> {
        check_shape(name, width, height, rgba.len())?;
        let mut img = EnvImage { name: name.to_string(), width, height, rgba, warnings: Vec::new() };
        img.sanitize(ENV_MAX);
        Ok(img)
    }

    /// Replaces NaN and negative texels by 0 and clamps the rest to ENV_MAX, counting
    /// each kind; alpha becomes 1. Warns about a shape that is not 2:1.
    /// `clamp_to_half` with `load`'s warning for the channels clamped: the image is then
    /// what `load` would have given.
    pub fn clamp_to_half_warned(&mut self) {
        let n = self.clamp_to_half();
        if n > 0 {
            self.warnings.push(clamp_warning(n));
        }
    }

    /// Clamps every channel to ENV_MAX (the RGBA16F cube's largest value); returns how
    /// many were above it.
    pub fn clamp_to_half(&mut self) -> usize {
        let mut n = 0;
        for c in self.rgba.chunks_exact_mut(4).flat_map(|p| p[..3].iter_mut()) {
            if *c > ENV_MAX {
                *c = ENV_MAX;
                n += 1;
            }
        }
        n
    }

    /// Replaces NaN and negative texels by 0, +Inf by ENV_MAX and clamps the rest to
    /// `max`, counting each kind; alpha becomes 1. Warns about a shape that is not 2:1.
    fn sanitize(&mut self, max: f32) {
        let (mut nan, mut neg, mut big) = (0usize, 0usize, 0usize);
        for px in self.rgba.chunks_exact_mut(4) {
            for c in &mut px[..3] {
                if c.is_nan() {
                    nan += 1;
                    *c = 0.0;
                } else if *c < 0.0 {
                    neg += 1;
                    *c = 0.0;
                } else if c.is_infinite() {
                    big += 1;
                    *c = ENV_MAX;
                } else if *c > max {
                    big += 1;
                    *c = max;
                }
            }
            px[3] = 1.0;
        }
        if nan > 0 {
            self.warnings.push(format!("{nan} NaN texel channel(s) replaced by 0"));
        }
        if neg > 0 {
            self.warnings.push(format!("{neg} negative texel channel(s) replaced by 0"));
        }
        if big > 0 {
            self.warnings.push(clamp_warning(big));
        }
        if self.width != 2 * self.height {
            self.warnings.push(format!("{}x{} is not 2:1; an equirectangular image is read as if it were (the picture is stretched)", self.width, self.height));
        }
    }

    /// Half the size, each texel the mean of a 2x2 block (odd sizes keep their last column/row).
    fn half(&self) -> EnvImage {
        let (w, h) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let mut out = vec![0f32; (w * h * 4) as usize];
        for y in 0..h {
            for x in 0..w {
                let mut acc = [0f64; 4];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let sx = (2 * x + dx).min(self.width - 1);
                    let sy = (2 * y + dy).min(self.height - 1);
                    let i = ((sy * self.width + sx) * 4) as usize;
                    for c in 0..4 {
                        acc[c] += self.rgba[i + c] as f64;
                    }
                }
                let o = ((y * w + x) * 4) as usize;
                for c in 0..4 {
                    out[o + c] = (acc[c] / 4.0) as f32;
                }
            }
        }
        EnvImage { name: self.name.clone(), width: w, height: h, rgba: out, warnings: self.warnings.clone() }
    }

    /// A stable 64-bit hash of the cleaned texels and size (FNV-1a): the IBL cache key's
    /// content part. Stable across runs, builds and machines (no random seed).
    pub fn content_hash(&self) -> u64 {
        let mut h = Fnv::new();
        h.write(&self.width.to_le_bytes());
        h.write(&self.height.to_le_bytes());
        for v in &self.rgba {
            h.write(&v.to_le_bytes());
        }
        h.finish()
    }

    /// The texel (nearest) seen in direction `d` (unit), by the convention above.
    pub fn lookup(&self, d: [f64; 3]) -> [f64; 3] {
        let (u, v) = dir_to_equirect(d);
        let x = ((u * self.width as f64) as i64).rem_euclid(self.width as i64) as u32;
        let y = ((v * self.height as f64) as u32).min(self.height - 1);
        let i = ((y * self.width + x) * 4) as usize;
        [self.rgba[i] as f64, self.rgba[i + 1] as f64, self.rgba[i + 2] as f64]
    }
}

/// FNV-1a, 64 bit (Fowler, Noll, Vo): tiny and stable, which is all a cache key needs.
pub struct Fnv(u64);

impl Fnv {
    /// The FNV-1a 64-bit offset basis.
    pub fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    pub fn write(&mut self, bytes: &[u8]) {
        // The FNV-1a 64-bit prime.
        const PRIME: u64 = 0x0000_0100_0000_01b3;
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(PRIME);
        }
    }
    pub fn finish(&self) -> u64 {
        self.0
    }
}

impl Default for Fnv {
    fn default() -> Self {
        Fnv::new()
    }
}

/// The direction of equirectangular coordinates (u, v) in [0,1]^2.
pub fn equirect_to_dir(u: f64, v: f64) -> [f64; 3] {
    let phi = 2.0 * PI * (u - 0.5);
    let theta = PI * v;
    [theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos()]
}

/// The equirectangular coordinates (u in [0,1), v in [0,1]) of unit direction `d`.
pub fn dir_to_equirect(d: [f64; 3]) -> (f64, f64) {
    let phi = d[0].atan2(-d[2]);
    let u = phi / (2.0 * PI) + 0.5;
    let v = d[1].clamp(-1.0, 1.0).acos() / PI;
    (u.rem_euclid(1.0), v)
}

fn clamp_warning(n: usize) -> String {
    format!("{n} texel channel(s) above {ENV_MAX} (or +Inf) clamped to {ENV_MAX}, the largest RGBA16F value")
}

fn check_shape(name: &str, width: u32, height: u32, len: usize) -> Result<(), EnvError> {
    if width == 0 || height == 0 {
        return Err(EnvError::Bad { path: name.into(), msg: format!("the image is {width}x{height}: an environment needs at least one texel") });
    }
    if len != width as usize * height as usize * 4 {
        return Err(EnvError::Bad { path: name.into(), msg: format!("{len} values for a {width}x{height} RGBA image") });
    }
    Ok(())
}

fn read_file(path: &Path) -> Result<EnvImage, EnvError> {
    let name = path.display().to_string();
    let bad = |msg: String| EnvError::Bad { path: name.clone(), msg };
    if path.is_dir() {
        return Err(bad("is a directory, not an .hdr or .exr file".into()));
    }
    let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).unwrap_or_default();
    let format = match ext.as_str() {
        "hdr" => image::ImageFormat::Hdr,
        "exr" => image::ImageFormat::OpenExr,
        _ => return Err(bad(format!("unsupported environment format '.{ext}': use a Radiance .hdr or an OpenEXR .exr equirectangular image"))),
    };
    let bytes = std::fs::read(path).map_err(|e| bad(format!("cannot be read: {}", e.kind().to_string().to_lowercase())))?;
    let kind = if format == image::ImageFormat::Hdr { "Radiance HDR" } else { "OpenEXR" };
    let reader = image::ImageReader::with_format(std::io::Cursor::new(&bytes), format);
    let decoded = reader.decode().map_err(|e| bad(format!("not a readable {kind} image: {e}")))?;
    let (w, h) = (decoded.width(), decoded.height());
    let rgba = decoded.into_rgba32f().into_raw();
    check_shape(&name, w, h, rgba.len())?;
    Ok(EnvImage { name, width: w, height: h, rgba, warnings: Vec::new() })
}

fn uniform(c: [f32; 3]) -> EnvImage {
    let n = (UNIFORM_WIDTH * UNIFORM_HEIGHT) as usize;
    let rgba = (0..n).flat_map(|_| [c[0], c[1], c[2], 1.0]).collect();
    EnvImage { name: format!("uniform {},{},{}", c[0], c[1], c[2]), width: UNIFORM_WIDTH, height: UNIFORM_HEIGHT, rgba, warnings: Vec::new() }
}

/// A rectangular soft box: a patch of the sphere between two longitudes and two polar
/// angles, with a smooth edge, of constant radiance.
struct SoftBox {
    phi: (f64, f64),
    theta: (f64, f64),
    radiance: [f64; 3],
}

/// Width of a soft box's edge in radians: the falloff from full to zero radiance.
const SOFTBOX_EDGE: f64 = 0.06;

/// The studio: a sky gradient (zenith, horizon, ground) and three soft boxes (a key
/// light above-front-left, a strip fill at the right, a rim light behind). Radiance
/// values are chosen so that a white Lambert surface facing up reads about 1.
fn studio() -> EnvImage {
    let zenith = [0.55, 0.6, 0.7];
    let horizon = [0.35, 0.35, 0.35];
    let ground = [0.08, 0.075, 0.07];
    let boxes = [
        SoftBox { phi: (-1.2, -0.5), theta: (0.35, 0.9), radiance: [6.0, 5.8, 5.5] },
        SoftBox { phi: (1.2, 1.5), theta: (0.6, 1.45), radiance: [3.0, 3.0, 3.2] },
        SoftBox { phi: (2.6, 3.4), theta: (0.5, 0.8), radiance: [4.0, 4.0, 4.0] },
    ];
    let (w, h) = (STUDIO_WIDTH, STUDIO_HEIGHT);
    let mut rgba = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        let theta = PI * (y as f64 + 0.5) / h as f64;
        let up = theta.cos();
        for x in 0..w {
            let phi = 2.0 * PI * ((x as f64 + 0.5) / w as f64 - 0.5);
            // Sky above the horizon (smoothly from horizon to zenith), ground below.
            let mut c = [0f64; 3];
            for i in 0..3 {
                c[i] = if up >= 0.0 { horizon[i] + (zenith[i] - horizon[i]) * up.sqrt() } else { horizon[i] + (ground[i] - horizon[i]) * (-up * 8.0).min(1.0) };
            }
            for b in &boxes {
                let wgt = edge(phi, b.phi) * edge(theta, b.theta);
                for i in 0..3 {
                    c[i] += wgt * b.radiance[i];
                }
            }
            rgba.extend_from_slice(&[c[0] as f32, c[1] as f32, c[2] as f32, 1.0]);
        }
    }
    EnvImage { name: "studio".into(), width: w, height: h, rgba, warnings: Vec::new() }
}

/// 1 inside [lo, hi], 0 outside, smoothstep over SOFTBOX_EDGE at both ends (wrapping
/// longitudes are not needed: the boxes lie within (-pi, pi)).
fn edge(x: f64, (lo, hi): (f64, f64)) -> f64 {
    let s = |t: f64| {
        let t = t.clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    s((x - lo) / SOFTBOX_EDGE + 0.5) * s((hi - x) / SOFTBOX_EDGE + 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equirect_convention_round_trips_and_names_its_axes() {
        let c = equirect_to_dir(0.5, 0.5);
        assert!((c[2] + 1.0).abs() < 1e-12, "centre column looks down -Z: {c:?}");
        let x = equirect_to_dir(0.75, 0.5);
        assert!((x[0] - 1.0).abs() < 1e-12, "u = 3/4 is +X: {x:?}");
        let top = equirect_to_dir(0.3, 0.0);
        assert!((top[1] - 1.0).abs() < 1e-12, "row 0 is +Y");
        for &(u, v) in &[(0.1, 0.2), (0.6, 0.7), (0.95, 0.45)] {
            let (u2, v2) = dir_to_equirect(equirect_to_dir(u, v));
            assert!((u - u2).abs() < 1e-12 && (v - v2).abs() < 1e-12, "{u},{v} -> {u2},{v2}");
        }
    }

    #[test]
    fn bad_texels_are_cleaned_counted_and_warned() {
        let mut rgba = vec![1.0f32; 4 * 4 * 2 * 4];
        rgba[0] = f32::NAN;
        rgba[1] = -3.0;
        rgba[2] = f32::INFINITY;
        rgba[4] = 1e9;
        let img = EnvImage::from_rgba("t", 4, 2, rgba.clone()).map(|_| ()).err();
        assert!(img.is_some(), "a wrong value count is an error");
        let img = EnvImage::from_rgba("t", 8, 4, rgba).unwrap();
        assert_eq!(&img.rgba[..3], &[0.0, 0.0, ENV_MAX]);
        assert_eq!(img.rgba[4], ENV_MAX);
        let w = img.warnings.join("; ");
        assert!(w.contains("1 NaN") && w.contains("1 negative") && w.contains("2 texel channel(s) above"), "{w}");
        assert!(img.rgba.iter().all(|v| v.is_finite() && *v >= 0.0));
    }

    #[test]
    fn zero_size_and_odd_shapes() {
        assert!(EnvImage::from_rgba("z", 0, 0, vec![]).is_err());
        let img = EnvImage::from_rgba("sq", 4, 4, vec![0.5; 64]).unwrap();
        assert!(img.warnings.iter().any(|w| w.contains("not 2:1")), "{:?}", img.warnings);
    }

    #[test]
    fn oversize_environments_are_downsampled_with_a_note() {
        let img = EnvImage::load(&EnvSource::Studio, 128).unwrap();
        assert_eq!((img.width, img.height), (128, 64));
        assert!(img.warnings.iter().any(|w| w.contains("downsampled")));
    }

    #[test]
    fn studio_is_deterministic_and_bright_where_the_key_light_is() {
        let a = EnvImage::load(&EnvSource::Studio, 4096).unwrap();
        let b = EnvImage::load(&EnvSource::Studio, 4096).unwrap();
        assert_eq!(a.content_hash(), b.content_hash());
        // The key soft box centre: phi = -0.85, theta = 0.625.
        let d = [0.625f64.sin() * (-0.85f64).sin(), 0.625f64.cos(), -0.625f64.sin() * (-0.85f64).cos()];
        assert!(a.lookup(d)[0] > 5.0);
        assert!(a.lookup([0.0, -1.0, 0.0])[0] < 0.1, "the ground is dark");
    }

    #[test]
    fn env_values_parse() {
        assert_eq!(EnvSource::parse("studio").unwrap(), EnvSource::Studio);
        assert_eq!(EnvSource::parse("uniform=1").unwrap(), EnvSource::Uniform([1.0; 3]));
        assert!(EnvSource::parse("uniform=nan").is_err());
        assert!(EnvSource::parse("uniform=1,2").is_err());
        assert_eq!(EnvSource::parse("a.hdr").unwrap(), EnvSource::File("a.hdr".into()));
    }

    #[test]
    fn truncated_and_corrupt_files_are_clear_errors() {
        let dir = std::env::temp_dir().join(format!("kagami-env-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("bad.hdr");
        std::fs::write(&p, b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 512 +X 1024\n\x02\x02").unwrap();
        let e = EnvImage::load(&EnvSource::File(p.clone()), 16384).unwrap_err().to_string();
        assert!(e.contains("bad.hdr") && e.contains("Radiance HDR"), "{e}");
        let p = dir.join("bad.exr");
        std::fs::write(&p, b"v/1\x01garbage").unwrap();
        let e = EnvImage::load(&EnvSource::File(p), 16384).unwrap_err().to_string();
        assert!(e.contains("bad.exr") && e.contains("OpenEXR"), "{e}");
        let e = EnvImage::load(&EnvSource::File(dir.join("missing.hdr")), 16384).unwrap_err().to_string();
        assert!(e.contains("missing.hdr") && e.contains("cannot be read"), "{e}");
        let e = EnvImage::load(&EnvSource::File(dir.clone()), 16384).unwrap_err().to_string();
        assert!(e.contains("directory"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
