//! `kagami convert`: repacks metallic/roughness textures between workflows, writing PNG.
//!
//! | workflow   | images | channels                                     |
//! |------------|--------|----------------------------------------------|
//! | `gltf-mr`  | 1      | G roughness, B metallic (R: occlusion in ORM) |
//! | `unity-ms` | 1      | R metallic, A smoothness = 1 − roughness      |
//! | `separate` | 2 or 3 | metallic, roughness, occlusion (optional) (greyscale; R is read) |
//!
//! Eight-bit values convert exactly (smoothness = 255 − roughness), so any chain of
//! conversions that ends where it started gives back the metallic and roughness bytes.
//! Occlusion (glTF's ORM packing: R) is carried by gltf-mr and by `separate`'s optional
//! third image, so gltf-mr → separate (three outputs) → gltf-mr gives back all three
//! channels. What a workflow does not carry is written as: gltf-mr R = 255 (no occlusion)
//! when the source had none, A = 255; unity-ms G = B = metallic (a grey preview, as
//! kagami's loader bakes it). An occlusion channel that is not all 255 and that the
//! outputs cannot carry (unity-ms, or `separate` with two outputs) is dropped with a
//! warning.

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

    /// How many images the workflow takes or writes: the least and the most.
    pub fn images(self) -> (usize, usize) {
        match self {
            Workflow::Separate => (2, 3),
            Workflow::GltfMr | Workflow::UnityMs => (1, 1),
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

/// Metallic and roughness planes, one byte per texel, and occlusion where the source
/// has it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Planes {
    pub width: u32,
    pub height: u32,
    pub metallic: Vec<u8>,
    pub roughness: Vec<u8>,
    /// gltf-mr's R, or `separate`'s third image; `None` where the source has no channel
    /// for it (unity-ms, `separate` with two images).
    pub occlusion: Option<Vec<u8>>,
}

/// Reads `inputs` in the `from` workflow and writes `outputs` in the `to` workflow.
/// Returns warnings (occlusion the outputs cannot carry).
pub fn convert(inputs: &[PathBuf], from: Workflow, to: Workflow, outputs: &[PathBuf]) -> Result<Vec<String>> {
    check_count(inputs, from, "input")?;
    check_count(outputs, to, "output")?;
    let images = inputs.iter().map(|p| read_rgba(p)).collect::<Result<Vec<_>>>()?;
    let planes = unpack(from, &images, inputs)?;
    let packed = pack(to, &planes, outputs.len());
    let mut warnings = Vec::new();
    let carried = to == Workflow::GltfMr || packed.len() > 2;
    if let (Some(ao), false) = (&planes.occlusion, carried) {
        if ao.iter().any(|&v| v != 255) {
            let source = inputs.get(if from == Workflow::Separate { 2 } else { 0 }).map_or(String::new(), |p| p.display().to_string());
            let fix = if to == Workflow::Separate { "; give a third -o for it" } else { "" };
            warnings.push(format!("{source}: its occlusion (not all 255) is dropped: {} has no channel for it{fix}", to.name()));
        }
    }
    for (image, path) in packed.into_iter().zip(outputs) {
        write_png(&image, path)?;
    }
    Ok(warnings)
}

fn check_count(paths: &[PathBuf], w: Workflow, what: &str) -> Result<()> {
    let (lo, hi) = w.images();
    if (lo..=hi).contains(&paths.len()) {
        return Ok(());
    }
    let (count, which) = match w {
        Workflow::Separate => (format!("{lo} or {hi}"), " (metallic, roughness, then optionally occlusion)"),
        _ => (lo.to_string(), ""),
    };
    Err(Error::Unknown(format!("workflow {} takes {count} {what} image(s){which}, got {}", w.name(), paths.len())))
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
        Workflow::GltfMr => Ok(Planes {
            width: w,
            height: h,
            metallic: channel(&images[0], 2),
            roughness: channel(&images[0], 1),
            occlusion: Some(channel(&images[0], 0)),
        }),
        Workflow::UnityMs => {
            let roughness = channel(&images[0], 3).into_iter().map(|s| 255 - s).collect();
            Ok(Planes { width: w, height: h, metallic: channel(&images[0], 0), roughness, occlusion: None })
        }
        Workflow::Separate => {
            for (k, what) in [(1, "roughness"), (2, "occlusion")] {
                let Some(img) = images.get(k) else { continue };
                if img.dimensions() != (w, h) {
                    let (w2, h2) = img.dimensions();
                    let path = paths.get(k).cloned().unwrap_or_default();
                    let msg = format!("{what} image is {w2}×{h2} but the metallic image is {w}×{h}; they must match");
                    return Err(Error::Invalid { path, msg });
                }
            }
            Ok(Planes {
                width: w,
                height: h,
                metallic: channel(&images[0], 0),
                roughness: channel(&images[1], 0),
                occlusion: images.get(2).map(|i| channel(i, 0)),
            })
        }
    }
}

/// Encodes planes as the `to` workflow's images (RGBA8; `separate` as greyscale in RGBA).
/// `separate` writes the occlusion image when `images` is 3 (white where the source had
/// none).
pub fn pack(to: Workflow, p: &Planes, images: usize) -> Vec<image::RgbaImage> {
    let n = p.metallic.len();
    let white = vec![255u8; n];
    let ao = p.occlusion.as_deref().filter(|a| a.len() == n).unwrap_or(&white);
    let make = |f: &dyn Fn(u8, u8, u8) -> [u8; 4]| {
        let px: Vec<u8> = (0..n).flat_map(|i| f(p.metallic[i], p.roughness[i], ao[i])).collect();
        image::RgbaImage::from_raw(p.width, p.height, px).unwrap_or_default()
    };
    match to {
        Workflow::GltfMr => vec![make(&|m, r, o| [o, r, m, 255])],
        Workflow::UnityMs => vec![make(&|m, r, _| [m, m, m, 255 - r])],
        Workflow::Separate => {
            let mut out = vec![make(&|m, _, _| [m, m, m, 255]), make(&|_, r, _| [r, r, r, 255])];
            if images > 2 {
                out.push(make(&|_, _, o| [o, o, o, 255]));
            }
            out
        }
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

    /// An ORM texture: occlusion in R varies independently of G and B.
    fn orm() -> image::RgbaImage {
        image::RgbaImage::from_fn(64, 32, |x, y| image::Rgba([(x * 4 + y) as u8 ^ 0x5a, (y * 8) as u8, (x * 3) as u8, 255]))
    }

    #[test]
    fn occlusion_survives_gltf_mr_to_separate_and_back() {
        let dir = temp_dir("orm");
        let src = dir.join("orm.png");
        orm().save(&src).unwrap();
        let (m, r, o, back) = (dir.join("m.png"), dir.join("r.png"), dir.join("o.png"), dir.join("back.png"));
        let w = convert(std::slice::from_ref(&src), Workflow::GltfMr, Workflow::Separate, &[m.clone(), r.clone(), o.clone()]).unwrap();
        assert!(w.is_empty(), "{w:?}");
        let ao = image::open(&o).unwrap().to_luma8();
        assert_eq!(ao.get_pixel(5, 3).0, [(5 * 4 + 3) as u8 ^ 0x5a], "the third image is R");
        convert(&[m.clone(), r.clone(), o], Workflow::Separate, Workflow::GltfMr, std::slice::from_ref(&back)).unwrap();
        assert_eq!(read_rgba(&back).unwrap(), orm(), "R, G and B all back");
        // Two outputs: the occlusion has nowhere to go, and the user is told.
        let w = convert(std::slice::from_ref(&src), Workflow::GltfMr, Workflow::Separate, &[m.clone(), r.clone()]).unwrap();
        assert!(w.len() == 1 && w[0].contains("orm.png: its occlusion (not all 255) is dropped") && w[0].contains("third -o"), "{w:?}");
        // Without occlusion in the source, separate → gltf-mr writes R = 255.
        convert(&[m, r], Workflow::Separate, Workflow::GltfMr, std::slice::from_ref(&back)).unwrap();
        assert!(read_rgba(&back).unwrap().pixels().all(|p| p.0[0] == 255));
        // A source whose R is all 255 (no occlusion) is not warned about.
        let w = convert(std::slice::from_ref(&back), Workflow::GltfMr, Workflow::UnityMs, &[dir.join("ms.png")]).unwrap();
        assert!(w.is_empty(), "{w:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn bad_arguments_and_files_are_named() {
        let dir = temp_dir("bad");
        let e = convert(&[dir.join("a.png")], Workflow::Separate, Workflow::GltfMr, &[dir.join("o.png")]).unwrap_err();
        assert_eq!(e.to_string(), "workflow separate takes 2 or 3 input image(s) (metallic, roughness, then optionally occlusion), got 1");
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
