//! A glTF file's images: decoded ahead on worker threads, mipped, kept in the texture
//! disk cache (`texture_cache.rs`, keyed by the image file's bytes), made into textures
//! per use (colour or data), and the metallic-roughness image baked into kagami's
//! metallic-smooth texture. `ImageSet` holds them for one file's materials (material.rs).

use super::material::MAX_IMAGE_SIDE;
use super::Data;
use crate::scene::texture_cache::{self as cache, Key, MipRule};
use crate::scene::ktx2_texture;
use crate::scene::{Texture, TextureFormat, TextureUsage};
use std::collections::HashMap;
use std::sync::Arc;

/// An image's full mip chain (byte box, `Texture::from_rgba8`'s), decoded or from the
/// texture cache, and the content hash of its file.
pub(super) struct Decoded {
    width: u32,
    height: u32,
    /// RGBA8 for PNG, JPEG and WebP; a KTX2 image's own or transcoded format.
    format: TextureFormat,
    levels: Vec<Vec<u8>>,
    /// Whether levels 1.. were made here (false: a KTX2 file's own levels).
    mips_generated: bool,
    source_hash: u128,
    /// A KTX2 file's transfer function: Some(true) sRGB, Some(false) linear.
    file_srgb: Option<bool>,
}

pub(super) struct ImageSet<'a> {
    pub(super) data: &'a Data<'a>,
    /// Image index → decoded pixels, `None` once it failed (and was warned about).
    pub(super) images: HashMap<usize, Option<Arc<Decoded>>>,
    /// Images decoded ahead on worker threads (`predecode`), taken by `pixels` when a
    /// material first asks for them (a failure is warned about only then, as before).
    pub(super) predecoded: HashMap<usize, Result<Decoded, String>>,
    pub(super) textures: HashMap<(usize, TextureUsage), Arc<Texture>>,
    /// (MR image, metallic factor bits, roughness factor bits) → metallic-smooth texture.
    pub(super) baked: HashMap<(usize, u32, u32), Arc<Texture>>,
    pub(super) warnings: Vec<String>,
}

impl ImageSet<'_> {
    /// A warning about the file's images or materials, prefixed with the model's name.
    pub(super) fn warn(&mut self, msg: String) {
        self.warnings.push(format!("{}: {msg}", self.data.cx.model));
    }

    /// Decodes every image a texture of the file names, on as many threads as the machine
    /// has cores (PNG and JPEG decoding is most of a textured model's load).
    pub(super) fn predecode(&mut self, doc: &gltf::Document) {
        let mut wanted: Vec<usize> = doc.textures().filter_map(|t| texture_image(doc, &t)).collect();
        wanted.sort_unstable();
        wanted.dedup();
        let this = &*self;
        let done = crate::par::map(&wanted, |&image| (image, this.decode(image)));
        self.predecoded.extend(done);
    }

    pub(super) fn pixels(&mut self, image: usize) -> Option<Arc<Decoded>> {
        if let Some(done) = self.images.get(&image) {
            return done.clone();
        }
        let decoded = self.predecoded.remove(&image).unwrap_or_else(|| self.decode(image)).map(Arc::new);
        if let Err(why) = &decoded {
            self.warn(format!("image {image} {why}; the slots using it are left empty (renderer defaults)"));
        }
        let decoded = decoded.ok();
        self.images.insert(image, decoded.clone());
        decoded
    }

    /// The image's mip chain: from the texture cache when it has this file's, else
    /// decoded, mipped and stored there.
    fn decode(&self, index: usize) -> Result<Decoded, String> {
        let (bytes, mime, file) = self.source(index)?;
        if mime.as_deref() == Some("image/ktx2") || ktx2_texture::is_ktx2(&bytes) {
            return Self::decode_ktx2(&bytes, file);
        }
        let source_hash = xxhash_rust::xxh3::xxh3_128(&bytes);
        let key = Key::derive(source_hash, "image", MipRule::ByteBox);
        if let Some((width, height, levels)) = cache::load(key) {
            return Ok(Decoded { width, height, format: TextureFormat::Rgba8, levels, mips_generated: true, source_hash, file_srgb: None });
        }
        let img = self.decode_bytes(bytes, mime, file)?;
        let (width, height) = img.dimensions();
        let levels = crate::scene::byte_box_mips(img.into_raw(), width, height);
        cache::store(key, width, height, &levels);
        Ok(Decoded { width, height, format: TextureFormat::Rgba8, levels, mips_generated: true, source_hash, file_srgb: None })
    }

    /// A KTX2 image (KHR_texture_basisu), its Basis payload transcoded to the process's
    /// target. Not kept in the texture cache: transcoding is the fast part.
    fn decode_ktx2(bytes: &[u8], file: Option<std::path::PathBuf>) -> Result<Decoded, String> {
        let target = ktx2_texture::basis_target();
        let where_ = file.map_or(String::new(), |f| format!("(KTX2 file {}) ", f.display()));
        let img = ktx2_texture::decode(bytes, target).map_err(|why| format!("{where_}{why}"))?;
        // The target is part of what the texels are (and so of what is baked from them).
        let mut hash = xxhash_rust::xxh3::Xxh3::new();
        hash.update(bytes);
        hash.update(format!("KTX2 as {target:?}").as_bytes());
        let source_hash = hash.digest128();
        Ok(Decoded { width: img.width, height: img.height, format: img.format, levels: img.levels, mips_generated: img.mips_generated, source_hash, file_srgb: img.srgb })
    }

    /// The image's encoded bytes, its MIME type if known, and its file if it has one.
    #[allow(clippy::type_complexity)]
    fn source(&self, index: usize) -> Result<(Vec<u8>, Option<String>, Option<std::path::PathBuf>), String> {
        let doc_image = self.doc_image(index).ok_or("does not exist")?;
        let (bytes, mime, file) = match doc_image.source() {
            gltf::image::Source::View { view, mime_type } => {
                let b = self.data.view_bytes(&view, &format!("image {index}")).map_err(|e| e.to_string())?;
                (b.to_vec(), Some(mime_type.to_string()), None)
            }
            gltf::image::Source::Uri { uri, mime_type } => match uri.strip_prefix("data:") {
                Some(d) => {
                    let mime = d.split([';', ',']).next().map(str::to_string);
                    (
                        super::decode_data_uri(d).map_err(|e| format!("data URI {e}"))?,
                        mime.or(mime_type.map(str::to_string)),
                        None,
                    )
                }
                None => {
                    let path = super::resolve_uri(&self.data.cx.base, uri);
                    let bytes =
                        std::fs::read(&path).map_err(|e| format!("file {} could not be read: {e}", path.display()))?;
                    (bytes, mime_type.map(str::to_string), Some(path))
                }
            },
        };
        Ok((bytes, mime, file))
    }

    fn decode_bytes(&self, bytes: Vec<u8>, mime: Option<String>, file: Option<std::path::PathBuf>) -> Result<image::RgbaImage, String> {
        let hint = mime
            .as_deref()
            .and_then(image::ImageFormat::from_mime_type)
            .or_else(|| file.as_deref().and_then(|f| image::ImageFormat::from_path(f).ok()));
        let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes));
        reader = reader.with_guessed_format().map_err(|e| format!("could not be read: {e}"))?;
        if reader.format().is_none() {
            reader.set_format(hint.ok_or("is in an unknown format")?);
        }
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_IMAGE_SIDE);
        limits.max_image_height = Some(MAX_IMAGE_SIDE);
        reader.limits(limits);
        let where_ = file.map_or(String::new(), |f| format!(" ({})", f.display()));
        let img = reader.decode().map_err(|e| format!("could not be decoded{where_}: {}", crate::scene::image_error_words(&e)))?;
        Ok(img.to_rgba8())
    }

    fn doc_image(&self, index: usize) -> Option<gltf::Image<'_>> {
        self.data.doc.images().nth(index)
    }

    pub(super) fn texture(&mut self, image: usize, usage: TextureUsage) -> Option<Arc<Texture>> {
        if let Some(t) = self.textures.get(&(image, usage)) {
            return Some(t.clone());
        }
        let px = self.pixels(image)?;
        let name = self
            .doc_image(image)
            .and_then(|i| i.name().map(str::to_string))
            .unwrap_or_else(|| format!("image {image}"));
        if let Some(srgb) = px.file_srgb.filter(|&srgb| srgb != (usage == TextureUsage::Color)) {
            let (file, used) = if srgb { ("sRGB", "data (linear)") } else { ("linear", "colour (sRGB)") };
            self.warn(format!("image {image}: its KTX2 file says {file} but a material uses it as {used}; read as glTF's use says"));
        }
        let mut t = Texture::from_levels(&name, px.width, px.height, usage, px.levels.clone(), Some(px.source_hash));
        t.format = px.format;
        t.mips_generated = px.mips_generated;
        let t = Arc::new(t);
        self.textures.insert((image, usage), t.clone());
        Some(t)
    }

    /// The metallic-smooth texture for an MR image and the two factors; none when the
    /// image cannot be decoded (the factors alone then give the values).
    pub(super) fn baked(&mut self, mr: usize, metallic: f32, roughness: f32) -> Option<Arc<Texture>> {
        let key = (mr, metallic.to_bits(), roughness.to_bits());
        if let Some(t) = self.baked.get(&key) {
            return Some(t.clone());
        }
        let px = self.pixels(mr)?;
        let name = format!("metallic-smooth of image {mr} (metallic ×{metallic}, roughness ×{roughness})");
        let cache_key = Key::derive(px.source_hash, &format!("metallic-smooth {:08x} {:08x}", metallic.to_bits(), roughness.to_bits()), MipRule::ByteBox);
        if let Some((w, h, levels)) = cache::load(cache_key) {
            let t = Arc::new(Texture::from_levels(&name, w, h, TextureUsage::Data, levels, None));
            self.baked.insert(key, t.clone());
            return Some(t);
        }
        let rgba8;
        let src = match px.format {
            TextureFormat::Rgba8 => px.levels[0].as_slice(),
            format => {
                // A KTX2 image of blocks: its level 0 decoded to bake from.
                let level0 = Texture { name: name.clone(), width: px.width, height: px.height, format, usage: TextureUsage::Data, levels: vec![px.levels[0].clone()], mips_generated: false, source_hash: None };
                rgba8 = crate::scene::dds::decode_to_rgba8(&level0).ok()?;
                rgba8.levels[0].as_slice()
            }
        };
        let (w, h) = (px.width, px.height);
        let to8 = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        // Every byte's baked value, once: a texel is then two table reads.
        let metal: [u8; 256] = std::array::from_fn(|b| to8(b as f32 / 255.0 * metallic));
        let smooth: [u8; 256] = std::array::from_fn(|g| to8(1.0 - g as f32 / 255.0 * roughness));
        let mut out = vec![0u8; src.len()];
        for (o, p) in out.chunks_exact_mut(4).zip(src.chunks_exact(4)) {
            let m = metal[p[2] as usize];
            o.copy_from_slice(&[m, m, m, smooth[p[1] as usize]]);
        }
        let t = Arc::new(Texture::from_rgba8(&name, w, h, TextureUsage::Data, out));
        cache::store(cache_key, w, h, &t.levels);
        self.baked.insert(key, t.clone());
        Some(t)
    }
}

/// The image a texture shows: KHR_texture_basisu's KTX2 source, else EXT_texture_webp's
/// (WebP is decoded by the `image` crate), when the texture has one that names an image;
/// else its own `source` (the PNG or JPEG fallback such files may carry for viewers
/// without the extension). None when it names no image at all (a texture whose only
/// source was in an extension that named none).
pub(super) fn texture_image(doc: &gltf::Document, tex: &gltf::Texture) -> Option<usize> {
    let images = doc.images().len();
    let from = |ext: &str| tex.extension_value(ext).and_then(|e| e.get("source")).and_then(|s| s.as_u64()).map(|s| s as usize).filter(|&s| s < images);
    from(ktx2_texture::EXT).or_else(|| from("EXT_texture_webp")).or_else(|| tex.source().map(|i| i.index()))
}
