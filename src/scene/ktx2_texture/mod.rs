//! KTX2 textures (glTF's KHR_texture_basisu, and plain KTX2 files): the container is
//! read and checked by the `ktx2` crate; a Basis Universal payload (ETC1S in BasisLZ, or
//! UASTC, raw or in Zstandard) is transcoded by `basisu`, a port of the reference
//! transcoder checked byte for byte against it, to BC7 (kagami uploads BC7, and decodes
//! it on the CPU for a device that cannot sample it) or to RGBA8; `--basis-target`
//! chooses (cli/args.rs: by default RGBA8 on the CPU driver, else BC7). A plain KTX2 of RGBA8 or BC1/3/5/7 texels, without
//! supercompression, is taken as it is. The file's mip levels are kept; a one-level
//! RGBA8 result gets the box-filtered chain other images get. Colour space follows the
//! texture's use in the material (glTF's rule), not the file's transfer function.
//!
//! Every failure is a message for the caller to attach the file's name to: a texture
//! that cannot be read leaves its slot to the renderer's default, with a warning.

use super::gltf::MAX_IMAGE_SIDE;
use super::texture::TextureFormat;
use std::sync::atomic::{AtomicU8, Ordering};

/// The glTF extension whose `source` names a KTX2 image.
pub const EXT: &str = "KHR_texture_basisu";

/// What a Basis Universal payload is transcoded to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BasisTarget {
    /// BC7 blocks (RGBA, 8 bits per texel), kept compressed on the GPU.
    #[default]
    Bc7,
    /// Uncompressed 8-bit RGBA.
    Rgba8,
}

static TARGET: AtomicU8 = AtomicU8::new(0);

/// Sets the target of every Basis transcode for the rest of the process (`--basis-target`).
pub fn set_basis_target(t: BasisTarget) {
    TARGET.store(t as u8, Ordering::Relaxed);
}

/// The target set by `set_basis_target` (BC7 unless set).
pub fn basis_target() -> BasisTarget {
    if TARGET.load(Ordering::Relaxed) == BasisTarget::Rgba8 as u8 {
        BasisTarget::Rgba8
    } else {
        BasisTarget::Bc7
    }
}

/// A KTX2 file's texels, ready for `Texture`.
#[derive(Clone, Debug)]
pub struct Ktx2Image {
    pub width: u32,
    pub height: u32,
    pub format: TextureFormat,
    /// Level 0 first, each `format.level_size` of its dimensions.
    pub levels: Vec<Vec<u8>>,
    /// Whether levels 1.. were made here (a one-level RGBA8 file), not read from the file.
    pub mips_generated: bool,
    /// The file's transfer function says sRGB (for a warning when the use disagrees).
    pub srgb: Option<bool>,
    /// What the file held, for messages and `--stats`: "UASTC", "ETC1S", "BC7"...
    pub payload: &'static str,
}

/// Whether `bytes` start with KTX2's identifier.
pub fn is_ktx2(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0xAB, b'K', b'T', b'X', b' ', b'2', b'0', 0xBB, b'\r', b'\n', 0x1A, b'\n'])
}

/// Reads a KTX2 file; Basis payloads are transcoded to `target`.
pub fn decode(bytes: &[u8], target: BasisTarget) -> Result<Ktx2Image, String> {
    let reader = ::ktx2::Reader::new(bytes).map_err(|e| format!("is not a readable KTX2 file ({e}; truncated or corrupt?)"))?;
    let h = reader.header();
    let (width, height) = (h.pixel_width, h.pixel_height.max(1));
    if h.pixel_depth > 1 || h.layer_count > 1 || h.face_count != 1 {
        return Err(format!(
            "is a {} KTX2 texture; glTF textures are 2D",
            if h.face_count != 1 { "cube map" } else if h.layer_count > 1 { "array" } else { "3D" }
        ));
    }
    if width == 0 || width > MAX_IMAGE_SIDE || height > MAX_IMAGE_SIDE {
        return Err(format!("is {width}x{height}; kagami reads images of 1 to {} texels a side", MAX_IMAGE_SIDE));
    }
    use ::ktx2::SupercompressionScheme as S;
    let srgb = reader.transfer_function().map(|t| t == ::ktx2::TransferFunction::SRGB);
    match (h.format, h.supercompression_scheme) {
        // The transcoder returns errors for the malformed data it recognizes; a panic
        // inside it (a case it does not) is caught and reported as one.
        (None, None | Some(S::BasisLZ) | Some(S::Zstandard)) => std::panic::catch_unwind(|| basis(&reader, width, height, target, srgb))
            .unwrap_or_else(|_| Err("holds a Basis Universal payload on which the transcoder failed (truncated or corrupt?)".into())),
        (_, Some(s)) if ![S::BasisLZ, S::Zstandard, S::ZLIB].contains(&s) => {
            Err(format!("uses supercompression scheme {}, which kagami does not know (it reads BasisLZ and Zstandard Basis payloads, and plain levels)", s.value()))
        }
        (None, Some(s)) => Err(format!("uses supercompression {s:?} on a Basis payload; kagami reads BasisLZ, Zstandard or none")),
        (Some(f), Some(s)) => Err(format!("stores {f:?} with supercompression {s:?}; kagami reads plain (not supercompressed) levels of non-Basis formats")),
        (Some(f), None) => plain(&reader, f, width, height, srgb),
    }
}

/// A Basis Universal payload, every level transcoded.
fn basis(reader: &::ktx2::Reader<&[u8]>, width: u32, height: u32, target: BasisTarget, srgb: Option<bool>) -> Result<Ktx2Image, String> {
    let t = basisu::Transcoder::new(reader.data()).map_err(|e| format!("holds a Basis Universal payload that could not be read ({})", basis_error(&e)))?;
    let payload = match t.source_format() {
        basisu::SourceFormat::Etc1s => "ETC1S",
        basisu::SourceFormat::UastcLdr => "UASTC",
        other => return Err(format!("holds a {other:?} Basis payload; kagami reads ETC1S and UASTC LDR")),
    };
    if t.is_video() {
        return Err("is a Basis video; kagami reads still textures".into());
    }
    let (format, to) = match target {
        BasisTarget::Bc7 => (TextureFormat::Bc7, basisu::TargetFormat::Bc7Rgba),
        BasisTarget::Rgba8 => (TextureFormat::Rgba8, basisu::TargetFormat::Rgba32),
    };
    if payload == "UASTC" {
        // A UASTC level is one 16-byte block per 4x4 texels, raw or in Zstandard. The
        // transcoder allocates what the level index says before it inflates: a corrupt
        // length there would be an abort (an allocation of terabytes), not an error.
        for (i, level) in reader.levels().enumerate() {
            let (w, h) = ((width >> i).max(1), (height >> i).max(1));
            let want = TextureFormat::Bc7.level_size(w, h) as u64;
            if level.uncompressed_byte_length != want {
                return Err(format!("UASTC level {i} ({w}x{h}) says it holds {} bytes uncompressed, expected {want} (corrupt?)", level.uncompressed_byte_length));
            }
        }
    }
    let mut levels = Vec::new();
    for level in 0..t.level_count().max(1) {
        let (w, h) = ((width >> level).max(1), (height >> level).max(1));
        let data = t.transcode(level, to, basisu::DecodeFlags::NONE).map_err(|e| format!("{payload} level {level} ({w}x{h}) could not be transcoded to {format:?} ({})", basis_error(&e)))?;
        if data.len() != format.level_size(w, h) {
            return Err(format!("{payload} level {level} transcoded to {} bytes, expected {} for {w}x{h} {format:?}", data.len(), format.level_size(w, h)));
        }
        levels.push(data);
    }
    Ok(finish(width, height, format, levels, srgb, payload))
}

/// Levels stored as they are uploaded: RGBA8 or BC1/3/5/7.
fn plain(reader: &::ktx2::Reader<&[u8]>, f: ::ktx2::Format, width: u32, height: u32, srgb: Option<bool>) -> Result<Ktx2Image, String> {
    use ::ktx2::Format as F;
    let (format, payload) = match f {
        F::R8G8B8A8_UNORM | F::R8G8B8A8_SRGB => (TextureFormat::Rgba8, "RGBA8"),
        F::BC1_RGBA_UNORM_BLOCK | F::BC1_RGBA_SRGB_BLOCK | F::BC1_RGB_UNORM_BLOCK | F::BC1_RGB_SRGB_BLOCK => (TextureFormat::Bc1, "BC1"),
        F::BC3_UNORM_BLOCK | F::BC3_SRGB_BLOCK => (TextureFormat::Bc3, "BC3"),
        F::BC5_UNORM_BLOCK => (TextureFormat::Bc5, "BC5"),
        F::BC7_UNORM_BLOCK | F::BC7_SRGB_BLOCK => (TextureFormat::Bc7, "BC7"),
        other => return Err(format!("stores {other:?}; kagami reads KTX2 files of RGBA8, BC1, BC3, BC5 and BC7, or Basis Universal payloads")),
    };
    let srgb = srgb.or(Some(matches!(f, F::R8G8B8A8_SRGB | F::BC1_RGBA_SRGB_BLOCK | F::BC1_RGB_SRGB_BLOCK | F::BC3_SRGB_BLOCK | F::BC7_SRGB_BLOCK)));
    // Levels past the full chain (to 1x1) would be empty: the rest is ignored.
    let full_chain = (32 - width.max(height).leading_zeros()) as usize;
    let mut levels = Vec::new();
    for (i, level) in reader.levels().enumerate().take(full_chain) {
        let (w, h) = ((width >> i).max(1), (height >> i).max(1));
        let want = format.level_size(w, h);
        if level.data.len() != want {
            return Err(format!("{payload} level {i} ({w}x{h}) holds {} bytes, expected {want} (truncated or corrupt?)", level.data.len()));
        }
        levels.push(level.data.to_vec());
    }
    Ok(finish(width, height, format, levels, srgb, payload))
}

/// The image, with the box-filtered mip chain when the file gave only one RGBA8 level.
fn finish(width: u32, height: u32, format: TextureFormat, mut levels: Vec<Vec<u8>>, srgb: Option<bool>, payload: &'static str) -> Ktx2Image {
    let mut mips_generated = false;
    if levels.len() == 1 && format == TextureFormat::Rgba8 && (width > 1 || height > 1) {
        levels = super::texture::byte_box_mips(levels.remove(0), width, height);
        mips_generated = true;
    }
    Ktx2Image { width, height, format, levels, mips_generated, srgb, payload }
}

fn basis_error(e: &basisu::Error) -> String {
    match e {
        basisu::Error::Truncated => "truncated: an offset or length runs past the data".into(),
        basisu::Error::InvalidData => "corrupt or not Basis Universal data".into(),
        other => format!("{other:?}"),
    }
}

#[cfg(test)]
mod tests;
