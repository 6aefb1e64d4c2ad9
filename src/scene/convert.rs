//! `kagami convert`: repacks metallic/roughness textures between workflows, writing PNG.
//!
//! | workflow   | images | channels                                     |
//! |------------|--------|----------------------------------------------|
//! | `gltf-mr`  | 1      | G roughness, B metallic (R: occlusion in ORM) |
//! | `unity-ms` | 1      | R metallic, A smoothness = 1 − roughness      |
//! | `separate` | 2      | metallic, roughness (greyscale; R is read)    |
//!
//! Eight-bit values convert exactly (smoothness = 255 − roughness), so any chain of
//! conversions that ends where it started gives back the metallic and roughness bytes.
//! What a workflow does not carry is written as: gltf-mr R = 255 (no occlusion), A = 255;
//! unity-ms G = B = metallic (a grey preview, as kagami's loader bakes it).

use super::{Error, Result};
use std::path::{Path, PathBuf};
use std::str::FromStr;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Workflow {
    /// glTF metallic-roughness: G roughness, B metallic.
    GltfMr,
    /// Unity metallic-smooth: R metallic, A smoothness.
    UnityMs,
    /// Two greyscale images: metallic, then roughness (Unreal).
    Separate,
}

impl Workflow {
    /// The names `FromStr` accepts, for the command line's help.
    pub const NAMES: [&'static str; 3] = ["gltf-mr", "unity-ms", "separate"];

    /// The name the command line uses for it.
    pub fn name(self) -> &'static str {
        match self {
            Workflow::GltfMr => "gltf-mr",
            Workflow::UnityMs => "unity-ms",
            Workflow::Separate => "separate",
        }
    }

    /// How many images the workflow takes or writes.
    pub fn images(self) -> usize {
        match self {
            Workflow::Separate => 2,
            Workflow::GltfMr | Workflow::UnityMs => 1,
        }
    }
}

impl FromStr for Workflow {
    type Err = Error;
    fn from_str(s: &str) -> Result<Workflow> {
        match s.to_ascii_lowercase().as_str() {
            "gltf-mr" | "gltf" | "mr" => Ok(Workflow::GltfMr),
            "unity-ms" | "unity" | "ms" => Ok(Workflow::UnityMs),
            "separate" | "unreal" => Ok(Workflow::Separate),
            _ => Err(Error::Unknown(format!("unknown workflow '{s}'; expected one of {}", Workflow::NAMES.join(", ")))),
        }
    }
}

/// Metallic and roughness planes, one byte per texel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Planes {
    pub width: u32,
    pub height: u32,
    pub metallic: Vec<u8>,
    pub roughness: Vec<u8>,
}

/// Reads `inputs` in the `from` workflow and writes `outputs` in the `to` workflow.
pub fn convert(inputs: &[PathBuf], from: Workflow, to: Workflow, outputs: &[PathBuf]) -> Result<()> {
    check_count(inputs, from, "input")?;
    check_count(outputs, to, "output")?;
    let images = inputs.iter().map(|p| read_rgba(p)).collect::<Result<Vec<_>>>()?;
    let planes = unpack(from, &images, inputs)?;
    for (image, path) in pack(to, &planes).into_iter().zip(outputs) {
        write_png(&image, path)?;
    }
    Ok(())
}

fn check_count(paths: &[PathBuf], w: Workflow, what: &str) -> Result<()> {
    if paths.len() == w.images() {
        return Ok(());
    }
    let which = if w == Workflow::Separate { " (metallic, then roughness)" } else { "" };
    Err(Error::Unknown(format!("workflow {} takes {} {what} image(s){which}, got {}", w.name(), w.images(), paths.len())))
}

fn read_rgba(path: &Path) -> Result<image::RgbaImage> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    let img = image::load_from_memory(&bytes).map_err(|e| Error::Invalid {
        path: path.to_path_buf(),
        msg: format!("could not be decoded as an image: {}", super::image_error_words(&e)),
    })?;
    Ok(img.to_rgba8())
}

/// Splits decoded images into planes. `paths` name them in errors.
pub fn unpack(from: Workflow, images: &[image::RgbaImage], paths: &[PathBuf]) -> Result<Planes> {
    let channel = |img: &image::RgbaImage, c: usize| img.as_raw().chunks_exact(4).map(|p| p[c]).collect::<Vec<u8>>();
    let (w, h) = images.first().map_or((0, 0), |i| i.dimensions());
    match from {
        Workflow::GltfMr => {
            Ok(Planes { width: w, height: h, metallic: channel(&images[0], 2), roughness: channel(&images[0], 1) })
        }
        Workflow::UnityMs => {
            let roughness = channel(&images[0], 3).into_iter().map(|s| 255 - s).collect();
            Ok(Planes { width: w, height: h, metallic: channel(&images[0], 0), roughness })
        }
        Workflow::Separate => {
            if images[1].dimensions() != (w, h) {
                let (w2, h2) = images[1].dimensions();
                let path = paths.get(1).cloned().unwrap_or_default();
                let msg = format!("roughness image is {w2}×{h2} but the metallic image is {w}×{h}; they must match");
                return Err(Error::Invalid { path, msg });
            }
            Ok(Planes { width: w, height: h, metallic: channel(&images[0], 0), roughness: channel(&images[1], 0) })
        }
    }
}

/// Encodes planes as the `to` workflow's images (RGBA8; `separate` as greyscale in RGBA).
pub fn pack(to: Workflow, p: &Planes) -> Vec<image::RgbaImage> {
    let make = |f: &dyn Fn(u8, u8) -> [u8; 4]| {
        let px: Vec<u8> = p.metallic.iter().zip(&p.roughness).flat_map(|(&m, &r)| f(m, r)).collect();
        image::RgbaImage::from_raw(p.width, p.height, px).unwrap_or_default()
    };
    match to {
        Workflow::GltfMr => vec![make(&|m, r| [255, r, m, 255])],
        Workflow::UnityMs => vec![make(&|m, r| [m, m, m, 255 - r])],
        Workflow::Separate => vec![make(&|m, _| [m, m, m, 255]), make(&|_, r| [r, r, r, 255])],
    }
}

fn write_png(img: &image::RgbaImage, path: &Path) -> Result<()> {
    // Greyscale results are written as 8-bit grey PNGs.
    let grey = img.as_raw().chunks_exact(4).all(|p| p[0] == p[1] && p[1] == p[2] && p[3] == 255);
    let result = if grey {
        image::DynamicImage::ImageRgba8(img.clone()).to_luma8().save_with_format(path, image::ImageFormat::Png)
    } else {
        img.save_with_format(path, image::ImageFormat::Png)
    };
    result.map_err(|e| match e {
        image::ImageError::IoError(source) => Error::Io { path: path.to_path_buf(), source },
        other => Error::Invalid { path: path.to_path_buf(), msg: format!("could not be written as PNG: {other}") },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        crate::testdata::scratch_dir(&format!("convert-{name}"))
    }

    /// Every (metallic, roughness) byte pair appears once: 256 × 256 texels.
    fn all_pairs_mr() -> image::RgbaImage {
        image::RgbaImage::from_fn(256, 256, |x, y| image::Rgba([255, y as u8, x as u8, 255]))
    }

    #[test]
    fn round_trip_through_every_workflow_is_lossless() {
        let dir = temp_dir("round");
        let mr = dir.join("mr.png");
        all_pairs_mr().save(&mr).unwrap();
        let (ms, metal, rough, back) = (dir.join("ms.png"), dir.join("m.png"), dir.join("r.png"), dir.join("back.png"));
        convert(std::slice::from_ref(&mr), Workflow::GltfMr, Workflow::UnityMs, std::slice::from_ref(&ms)).unwrap();
        convert(std::slice::from_ref(&ms), Workflow::UnityMs, Workflow::Separate, &[metal.clone(), rough.clone()])
            .unwrap();
        convert(&[metal, rough.clone()], Workflow::Separate, Workflow::GltfMr, std::slice::from_ref(&back)).unwrap();
        assert_eq!(read_rgba(&back).unwrap(), all_pairs_mr());
        let ms_img = read_rgba(&ms).unwrap();
        assert_eq!(ms_img.get_pixel(7, 200).0, [7, 7, 7, 255 - 200], "R metallic = B, A = 255 − G");
        let r = image::open(&rough).unwrap();
        assert_eq!(r.color(), image::ColorType::L8, "separate maps are greyscale");
        assert_eq!(r.to_luma8().get_pixel(3, 99).0, [99]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn bad_arguments_and_files_are_named() {
        let dir = temp_dir("bad");
        let e = convert(&[dir.join("a.png")], Workflow::Separate, Workflow::GltfMr, &[dir.join("o.png")]).unwrap_err();
        assert_eq!(e.to_string(), "workflow separate takes 2 input image(s) (metallic, then roughness), got 1");
        let e =
            convert(&[dir.join("missing.png")], Workflow::GltfMr, Workflow::UnityMs, &[dir.join("o.png")]).unwrap_err();
        assert!(matches!(&e, Error::Io { path, .. } if path.ends_with("missing.png")), "{e}");
        std::fs::write(dir.join("junk.png"), b"not a png").unwrap();
        let e =
            convert(&[dir.join("junk.png")], Workflow::GltfMr, Workflow::UnityMs, &[dir.join("o.png")]).unwrap_err();
        assert!(e.to_string().contains("junk.png: could not be decoded as an image"), "{e}");
        image::RgbaImage::new(2, 2).save(dir.join("m.png")).unwrap();
        image::RgbaImage::new(4, 2).save(dir.join("r.png")).unwrap();
        let e = convert(
            &[dir.join("m.png"), dir.join("r.png")],
            Workflow::Separate,
            Workflow::UnityMs,
            &[dir.join("o.png")],
        )
        .unwrap_err();
        assert!(e.to_string().contains("r.png: roughness image is 4×2 but the metallic image is 2×2"), "{e}");
        assert!("Unity-MS".parse::<Workflow>().unwrap() == Workflow::UnityMs);
        assert!("pbr"
            .parse::<Workflow>()
            .unwrap_err()
            .to_string()
            .contains("expected one of gltf-mr, unity-ms, separate"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
