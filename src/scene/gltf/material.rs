//! glTF materials → kagami's t0–t2 convention, images decoded with `image`.
//!
//! * baseColorTexture → `albedo` (colour), baseColorFactor → `albedo_factor`.
//! * normalTexture → `normal` (data); its scale goes to `MaterialExtras::normal_scale`.
//! * metallicRoughnessTexture (B metallic, G roughness) and both factors are baked
//!   once into an RGBA8 metallic-smooth texture, R = G = B = B·metallicFactor,
//!   A = 1 − G·roughnessFactor. Smoothness is not a product of a texture and a factor
//!   (1 − g·f ≠ (1 − g)·f'), so the factors cannot stay separate: `metallic_factor` and
//!   `smoothness_factor` are 1. Without a texture there is no map: `metallic_factor` is
//!   metallicFactor and `smoothness_factor` 1 − roughnessFactor, exactly (not rounded to
//!   8 bits), and the shader reads no texture for them.
//! * occlusion, emissive, samplers: `MaterialExtras`, not shaded yet.
//!
//! An image that is missing or cannot be decoded gives one warning and leaves every
//! slot that uses it empty (the renderer's defaults).
//!
//! Decoded images (with their mip chains) and baked metallic-smooth textures are kept in
//! the texture disk cache (`texture_cache.rs`), keyed by the image file's bytes.

use super::Data;
use crate::scene::texture_cache::{self as cache, Key, MipRule};
use crate::scene::ktx2_texture;
use crate::scene::{Material, Texture, TextureFormat, TextureUsage};
use std::collections::HashMap;
use std::sync::Arc;

/// Largest image side accepted (Vulkan's common maxImageDimension2D); also bounds what a
/// corrupted header can make the decoder allocate.
pub const MAX_IMAGE_SIDE: u32 = 16384;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    Nearest,
    #[default]
    Linear,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Wrap {
    #[default]
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// A glTF sampler in renderer terms. Unset glTF filters read as linear.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SamplerDesc {
    pub mag: Filter,
    pub min: Filter,
    /// `None`: the file asked for no mipmapping (minFilter NEAREST or LINEAR).
    pub mipmap: Option<Filter>,
    pub wrap_u: Wrap,
    pub wrap_v: Wrap,
}

impl Default for SamplerDesc {
    fn default() -> Self {
        SamplerDesc {
            mag: Filter::Linear,
            min: Filter::Linear,
            mipmap: Some(Filter::Linear),
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
        }
    }
}

/// What a glTF material says that `Material` has no field for yet.
#[derive(Clone, Debug)]
pub struct MaterialExtras {
    /// normalTexture.scale: multiplies the map's x and y.
    pub normal_scale: f32,
    /// R channel is the occlusion; `occlusion_strength` blends it in.
    pub occlusion: Option<Arc<Texture>>,
    pub occlusion_strength: f32,
    /// Colour texture; `emissive_factor` already includes KHR_materials_emissive_strength.
    pub emissive: Option<Arc<Texture>>,
    pub emissive_factor: [f32; 3],
    /// Samplers of albedo, normal, metallic-smooth (its MR texture's), occlusion, emissive.
    pub samplers: [SamplerDesc; crate::scene::MATERIAL_TEXTURES],
    pub double_sided: bool,
}

impl Default for MaterialExtras {
    fn default() -> Self {
        MaterialExtras {
            normal_scale: 1.0,
            occlusion: None,
            occlusion_strength: 1.0,
            emissive: None,
            emissive_factor: [0.0; 3],
            samplers: [SamplerDesc::default(); crate::scene::MATERIAL_TEXTURES],
            double_sided: false,
        }
    }
}

/// Every material of the file, then glTF's default material (white, metallic 1,
/// roughness 1) for primitives that name none.
pub(super) fn load_all(data: &Data, doc: &gltf::Document) -> (Vec<Material>, Vec<MaterialExtras>, Vec<String>) {
    let mut set = ImageSet {
        data,
        images: HashMap::new(),
        predecoded: HashMap::new(),
        textures: HashMap::new(),
        baked: HashMap::new(),
        warnings: Vec::new(),
    };
    set.predecode(doc);
    let (mut materials, mut extras) = (Vec::new(), Vec::new());
    for m in doc.materials() {
        let (material, extra) = set.material(&m);
        materials.push(material);
        extras.push(extra);
    }
    materials.push(Material {
        name: "glTF default material".into(),
        // The spec's defaults: metallic 1, roughness 1.
        metallic_factor: 1.0,
        smoothness_factor: 0.0,
        ..Material::default()
    });
    extras.push(MaterialExtras::default());
    (materials, extras, set.warnings)
}

/// A texture info's KHR_texture_transform, which the crate parses itself, as the JSON
/// object `texture_transform` reads (normal and occlusion infos have no typed accessor;
/// their extension is read from the raw extensions).
fn info_transform(i: &gltf::texture::Info) -> Option<serde_json::Value> {
    i.texture_transform().map(|t| {
        let mut v = serde_json::json!({"offset": t.offset(), "rotation": t.rotation(), "scale": t.scale()});
        if let Some(c) = t.tex_coord() {
            v["texCoord"] = serde_json::json!(c);
        }
        v
    })
}

/// The extension's key in a texture info.
/// The extension the diffuse transmission of a material comes from.
const DIFFUSE_TRANSMISSION: &str = "KHR_materials_diffuse_transmission";
const TEXTURE_TRANSFORM: &str = "KHR_texture_transform";

/// KHR_texture_transform's object: its matrix rows (defaults: offset 0, rotation 0, scale
/// 1; a malformed member reads as its default) and its texCoord override.
fn texture_transform(v: &serde_json::Value) -> ([[f32; 3]; 2], Option<u32>) {
    let pair = |key: &str, default: [f32; 2]| -> [f32; 2] {
        match v.get(key).and_then(|a| a.as_array()).map(|a| a.iter().map(|x| x.as_f64()).collect::<Vec<_>>()) {
            Some(a) if a.len() == 2 => match (a[0], a[1]) {
                (Some(x), Some(y)) if x.is_finite() && y.is_finite() => [x as f32, y as f32],
                _ => default,
            },
            _ => default,
        }
    };
    let rotation = v.get("rotation").and_then(|r| r.as_f64()).filter(|r| r.is_finite()).unwrap_or(0.0) as f32;
    let tex_coord = v.get("texCoord").and_then(|t| t.as_u64()).map(|t| t.min(u32::MAX as u64) as u32);
    (crate::scene::uv_transform_rows(pair("offset", [0.0, 0.0]), rotation, pair("scale", [1.0, 1.0])), tex_coord)
}

fn to_scene_sampler(s: SamplerDesc) -> crate::scene::TextureSampler {
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => crate::scene::TextureWrap::Repeat,
        Wrap::MirroredRepeat => crate::scene::TextureWrap::MirroredRepeat,
        Wrap::ClampToEdge => crate::scene::TextureWrap::ClampToEdge,
    };
    crate::scene::TextureSampler {
        mag_linear: s.mag == Filter::Linear,
        min_linear: s.min == Filter::Linear,
        mipmap_linear: s.mipmap.map(|m| m == Filter::Linear),
        wrap_u: wrap(s.wrap_u),
        wrap_v: wrap(s.wrap_v),
    }
}

/// An image's full mip chain (byte box, `Texture::from_rgba8`'s), decoded or from the
/// texture cache, and the content hash of its file.
struct Decoded {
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

struct ImageSet<'a> {
    data: &'a Data<'a>,
    /// Image index → decoded pixels, `None` once it failed (and was warned about).
    images: HashMap<usize, Option<Arc<Decoded>>>,
    /// Images decoded ahead on worker threads (`predecode`), taken by `pixels` when a
    /// material first asks for them (a failure is warned about only then, as before).
    predecoded: HashMap<usize, Result<Decoded, String>>,
    textures: HashMap<(usize, TextureUsage), Arc<Texture>>,
    /// (MR image, metallic factor bits, roughness factor bits) → metallic-smooth texture.
    baked: HashMap<(usize, u32, u32), Arc<Texture>>,
    warnings: Vec<String>,
}

impl ImageSet<'_> {
    fn warn(&mut self, msg: String) {
        self.warnings.push(format!("{}: {msg}", self.data.cx.model));
    }

    fn material(&mut self, m: &gltf::Material) -> (Material, MaterialExtras) {
        let index = m.index().unwrap_or(usize::MAX);
        let name = m.name().map_or_else(|| format!("material {index}"), str::to_string);
        let pbr = m.pbr_metallic_roughness();
        let mut extra = MaterialExtras { double_sided: m.double_sided(), ..MaterialExtras::default() };
        let mut coords = [0u32; crate::scene::MATERIAL_TEXTURES];
        let mut transforms: [Option<[[f32; 3]; 2]>; crate::scene::MATERIAL_TEXTURES] = [None; crate::scene::MATERIAL_TEXTURES];
        // A texture slot's image (its coordinates, transform and sampler recorded); the
        // caller makes the texture, except for the MR image, which is only baked.
        let mut slot = |set: &mut Self, info: Option<(gltf::Texture, u32, Option<serde_json::Value>)>, what: &str, k: usize| {
            let (tex, mut coord, transform) = info?;
            if let Some(t) = transform {
                let (rows, tex_coord) = texture_transform(&t);
                transforms[k] = Some(rows);
                // KHR_texture_transform's texCoord overrides the texture info's.
                coord = tex_coord.unwrap_or(coord);
            }
            if coord > 1 {
                set.warn(format!("material '{name}' {what}: uses TEXCOORD_{coord}; kagami reads TEXCOORD_0 and TEXCOORD_1, TEXCOORD_0 used"));
                coord = 0;
            }
            coords[k] = coord;
            extra.samplers[k] = sampler(&tex.sampler());
            let image = texture_image(set.data.doc, &tex);
            if image.is_none() {
                set.warn(format!("material '{name}' {what}: texture {} names no image (no source, and no extension source that exists); slot left empty", tex.index()));
            }
            image
        };
        let albedo = slot(
            self,
            pbr.base_color_texture().map(|i| (i.texture(), i.tex_coord(), info_transform(&i))),
            "baseColorTexture",
            0,
        )
        .and_then(|i| self.texture(i, TextureUsage::Color));
        let normal_info = m.normal_texture();
        let normal = slot(
            self,
            normal_info.as_ref().map(|i| (i.texture(), i.tex_coord(), i.extension_value(TEXTURE_TRANSFORM).cloned())),
            "normalTexture",
            1,
        )
        .and_then(|i| self.texture(i, TextureUsage::Data));
        let mr = pbr.metallic_roughness_texture();
        let mr_image = slot(
            self,
            mr.as_ref().map(|i| (i.texture(), i.tex_coord(), info_transform(i))),
            "metallicRoughnessTexture",
            2,
        );
        let occlusion_info = m.occlusion_texture();
        let occlusion = slot(
            self,
            occlusion_info.as_ref().map(|i| (i.texture(), i.tex_coord(), i.extension_value(TEXTURE_TRANSFORM).cloned())),
            "occlusionTexture",
            3,
        )
        .and_then(|i| self.texture(i, TextureUsage::Data));
        let emissive = slot(
            self,
            m.emissive_texture().map(|i| (i.texture(), i.tex_coord(), info_transform(&i))),
            "emissiveTexture",
            4,
        )
        .and_then(|i| self.texture(i, TextureUsage::Color));
        // KHR_materials_clearcoat (no typed accessor in the crate: read from the JSON).
        let cc = m.extension_value("KHR_materials_clearcoat").cloned();
        let cc_info = |key: &str| -> Option<(gltf::Texture, u32, Option<serde_json::Value>)> {
            let info = cc.as_ref()?.get(key)?;
            let index = info.get("index")?.as_u64()? as usize;
            let tex = self.data.doc.textures().nth(index)?;
            let coord = info.get("texCoord").and_then(|c| c.as_u64()).unwrap_or(0) as u32;
            Some((tex, coord, info.get("extensions").and_then(|e| e.get(TEXTURE_TRANSFORM)).cloned()))
        };
        let (cc_tex, cc_rough_tex, cc_normal_tex) = (cc_info("clearcoatTexture"), cc_info("clearcoatRoughnessTexture"), cc_info("clearcoatNormalTexture"));
        let cc_normal_scale = cc.as_ref().and_then(|c| c.get("clearcoatNormalTexture")).and_then(|n| n.get("scale")).and_then(|s| s.as_f64()).unwrap_or(1.0) as f32;
        let factor = |key: &str, default: f64| cc.as_ref().and_then(|c| c.get(key)).and_then(|v| v.as_f64()).filter(|v| v.is_finite()).unwrap_or(default).clamp(0.0, 1.0) as f32;
        let (cc_factor, cc_rough) = (factor("clearcoatFactor", 0.0), factor("clearcoatRoughnessFactor", 0.0));
        // KHR_materials_sheen (read from the JSON too).
        let sh = m.extension_value("KHR_materials_sheen").cloned();
        let sh_info = |key: &str| -> Option<(gltf::Texture, u32, Option<serde_json::Value>)> {
            let info = sh.as_ref()?.get(key)?;
            let index = info.get("index")?.as_u64()? as usize;
            let tex = self.data.doc.textures().nth(index)?;
            let coord = info.get("texCoord").and_then(|c| c.as_u64()).unwrap_or(0) as u32;
            Some((tex, coord, info.get("extensions").and_then(|e| e.get(TEXTURE_TRANSFORM)).cloned()))
        };
        let (sh_color_tex, sh_rough_tex) = (sh_info("sheenColorTexture"), sh_info("sheenRoughnessTexture"));
        let sh_color: [f32; 3] = sh
            .as_ref()
            .and_then(|s| s.get("sheenColorFactor"))
            .and_then(|v| v.as_array())
            .filter(|a| a.len() == 3)
            .map(|a| [0, 1, 2].map(|k| a[k].as_f64().filter(|x| x.is_finite()).unwrap_or(0.0).clamp(0.0, 1.0) as f32))
            .unwrap_or([0.0; 3]);
        let sh_rough = sh.as_ref().and_then(|s| s.get("sheenRoughnessFactor")).and_then(|v| v.as_f64()).filter(|v| v.is_finite()).unwrap_or(0.0).clamp(0.0, 1.0) as f32;
        let sheen_maps = [slot(self, sh_color_tex, "sheenColorTexture", 8).and_then(|i| self.texture(i, TextureUsage::Color)), slot(self, sh_rough_tex, "sheenRoughnessTexture", 9).and_then(|i| self.texture(i, TextureUsage::Data))];
        // KHR_materials_transmission's and KHR_materials_volume's textures (JSON too).
        let ext_info = |ext: &str, key: &str| -> Option<(gltf::Texture, u32, Option<serde_json::Value>)> {
            let info = m.extension_value(ext)?.get(key)?;
            let index = info.get("index")?.as_u64()? as usize;
            let tex = self.data.doc.textures().nth(index)?;
            let coord = info.get("texCoord").and_then(|c| c.as_u64()).unwrap_or(0) as u32;
            Some((tex, coord, info.get("extensions").and_then(|e| e.get(TEXTURE_TRANSFORM)).cloned()))
        };
        let (tr_tex, th_tex) = (ext_info("KHR_materials_transmission", "transmissionTexture"), ext_info("KHR_materials_volume", "thicknessTexture"));
        let an_tex = ext_info("KHR_materials_anisotropy", "anisotropyTexture");
        let anisotropy = m.extension_value("KHR_materials_anisotropy").cloned();
        let an_factor = |key: &str| anisotropy.as_ref().and_then(|a| a.get(key)).and_then(|v| v.as_f64()).filter(|v| v.is_finite()).unwrap_or(0.0);
        let (an_strength, an_rotation) = (an_factor("anisotropyStrength").clamp(0.0, 1.0) as f32, an_factor("anisotropyRotation") as f32);
        let transmission_maps = [slot(self, tr_tex, "transmissionTexture", 10).and_then(|i| self.texture(i, TextureUsage::Data)), slot(self, th_tex, "thicknessTexture", 11).and_then(|i| self.texture(i, TextureUsage::Data))];
        let anisotropy_map = slot(self, an_tex, "anisotropyTexture", 12).and_then(|i| self.texture(i, TextureUsage::Data));
        let (ir_tex, ir_th_tex) = (ext_info("KHR_materials_iridescence", "iridescenceTexture"), ext_info("KHR_materials_iridescence", "iridescenceThicknessTexture"));
        let iridescence_maps = [slot(self, ir_tex, "iridescenceTexture", 13).and_then(|i| self.texture(i, TextureUsage::Data)), slot(self, ir_th_tex, "iridescenceThicknessTexture", 14).and_then(|i| self.texture(i, TextureUsage::Data))];
        let iridescence = m.extension_value("KHR_materials_iridescence").map_or_else(crate::scene::Iridescence::default, |e| {
            let d = crate::scene::Iridescence::default();
            let get = |key: &str, default: f32| e.get(key).and_then(|v| v.as_f64()).filter(|v| v.is_finite()).map_or(default, |v| v as f32);
            crate::scene::Iridescence {
                factor: get("iridescenceFactor", 0.0).clamp(0.0, 1.0),
                ior: get("iridescenceIor", d.ior).max(1.0),
                thickness_min: get("iridescenceThicknessMinimum", d.thickness_min).max(0.0),
                thickness_max: get("iridescenceThicknessMaximum", d.thickness_max).max(0.0),
            }
        });
        let (dt_tex, dt_color_tex) = (ext_info(DIFFUSE_TRANSMISSION, "diffuseTransmissionTexture"), ext_info(DIFFUSE_TRANSMISSION, "diffuseTransmissionColorTexture"));
        let diffuse_transmission_maps = [slot(self, dt_tex, "diffuseTransmissionTexture", 15).and_then(|i| self.texture(i, TextureUsage::Data)), slot(self, dt_color_tex, "diffuseTransmissionColorTexture", 16).and_then(|i| self.texture(i, TextureUsage::Color))];
        let diffuse_transmission = m.extension_value(DIFFUSE_TRANSMISSION).map_or_else(crate::scene::DiffuseTransmission::default, |e| {
            let unit = |v: Option<&serde_json::Value>, default: f64| v.and_then(|x| x.as_f64()).filter(|x| x.is_finite()).unwrap_or(default).clamp(0.0, 1.0) as f32;
            let color = e.get("diffuseTransmissionColorFactor").and_then(|c| c.as_array()).filter(|a| a.len() == 3).map_or([1.0; 3], |a| [0, 1, 2].map(|k| unit(a.get(k), 1.0)));
            crate::scene::DiffuseTransmission { factor: unit(e.get("diffuseTransmissionFactor"), 0.0), color }
        });
        let clearcoat_maps = [
            slot(self, cc_tex, "clearcoatTexture", 5).and_then(|i| self.texture(i, TextureUsage::Data)),
            slot(self, cc_rough_tex, "clearcoatRoughnessTexture", 6).and_then(|i| self.texture(i, TextureUsage::Data)),
            slot(self, cc_normal_tex, "clearcoatNormalTexture", 7).and_then(|i| self.texture(i, TextureUsage::Data)),
        ];
        extra.normal_scale = normal_info.as_ref().map_or(1.0, |n| n.scale());
        extra.occlusion = occlusion;
        extra.occlusion_strength = occlusion_info.as_ref().map_or(1.0, |o| o.strength());
        extra.emissive = emissive;
        let strength = m.emissive_strength().unwrap_or(1.0);
        extra.emissive_factor = m.emissive_factor().map(|c| c * strength);
        // A file whose MR texture failed to load falls back to its factors alone.
        let mr_source = mr_image;
        let (metallic, roughness) = (pbr.metallic_factor(), pbr.roughness_factor());
        let metallic_smooth = mr_source.and_then(|image| self.baked(image, metallic, roughness));
        let (metallic_factor, smoothness_factor) = match metallic_smooth {
            Some(_) => (1.0, 1.0),
            // Clamped as the baked texels are: the spec's range, whatever the file says.
            None => (metallic.clamp(0.0, 1.0), 1.0 - roughness.clamp(0.0, 1.0)),
        };
        let material = Material {
            name,
            albedo: albedo,
            normal: normal,
            metallic_smooth,
            albedo_factor: pbr.base_color_factor(),
            metallic_factor,
            smoothness_factor,
            normal_scale: extra.normal_scale,
            occlusion: extra.occlusion.clone(),
            occlusion_strength: extra.occlusion_strength,
            emissive: extra.emissive.clone(),
            emissive_factor: extra.emissive_factor,
            samplers: extra.samplers.map(to_scene_sampler),
            double_sided: m.double_sided(),
            alpha_mode: match m.alpha_mode() {
                gltf::material::AlphaMode::Opaque => crate::scene::AlphaMode::Opaque,
                // The spec's default cutoff is 0.5.
                gltf::material::AlphaMode::Mask => crate::scene::AlphaMode::Mask { cutoff: m.alpha_cutoff().unwrap_or(0.5) },
                gltf::material::AlphaMode::Blend => crate::scene::AlphaMode::Blend,
            },
            unlit: m.unlit(),
            tex_coords: coords,
            uv_transforms: transforms,
            // The spec allows ior 0 (a value that marks "no dielectric Fresnel") and >= 1.
            ior: m.ior().filter(|i| i.is_finite() && (*i == 0.0 || *i >= 1.0)).unwrap_or(1.5),
            specular_color: m.specular().map_or([1.0; 3], |s| s.specular_color_factor()),
            specular_weight: m.specular().map_or(1.0, |s| s.specular_factor()),
            clearcoat: clearcoat_maps[0].clone(),
            clearcoat_roughness: clearcoat_maps[1].clone(),
            clearcoat_normal: clearcoat_maps[2].clone(),
            clearcoat_factor: cc_factor,
            clearcoat_roughness_factor: cc_rough,
            clearcoat_normal_scale: cc_normal_scale,
            sheen_color: sheen_maps[0].clone(),
            sheen_roughness: sheen_maps[1].clone(),
            sheen_color_factor: sh_color,
            sheen_roughness_factor: sh_rough,
            transmission_map: transmission_maps[0].clone(),
            thickness_map: transmission_maps[1].clone(),
            transmission: self.transmission(m),
            anisotropy_map,
            anisotropy_strength: an_strength,
            anisotropy_rotation: an_rotation,
            iridescence_map: iridescence_maps[0].clone(),
            iridescence_thickness_map: iridescence_maps[1].clone(),
            iridescence,
            diffuse_transmission_map: diffuse_transmission_maps[0].clone(),
            diffuse_transmission_color_map: diffuse_transmission_maps[1].clone(),
            diffuse_transmission,
        };
        let mut material = material;
        if let Some(sg) = m.extension_value("KHR_materials_pbrSpecularGlossiness").cloned() {
            self.spec_gloss(&mut material, &sg);
        }
        if let Some(s) = m.specular() {
            if s.specular_texture().is_some() || s.specular_color_texture().is_some() {
                self.warn(format!("material '{}': KHR_materials_specular textures are not read (its factors are)", material.name));
            }
        }
        (material, extra)
    }

    /// KHR_materials_pbrSpecularGlossiness, converted at load (the extension's guidance:
    /// glTF's dielectric with f0 = the specular colour represents it): metallic 0, the
    /// diffuse colour (factor and texture) as the base colour, KHR_materials_specular's
    /// colour = specular / 0.04 (so that f0 = specularFactor per channel), roughness =
    /// 1 - glossiness. The specular-glossiness texture's alpha (glossiness) is read as
    /// the metallic-smooth slot's smoothness, its metallic factor 0; its RGB specular
    /// colour is not read (warned: the factor alone sets f0).
    fn spec_gloss(&mut self, material: &mut Material, sg: &serde_json::Value) {
        let finite = |v: Option<&serde_json::Value>| v.and_then(|x| x.as_f64()).filter(|x| x.is_finite());
        let diffuse = sg.get("diffuseFactor").and_then(|c| c.as_array()).filter(|a| a.len() == 4).map(|a| [0, 1, 2, 3].map(|k| finite(a.get(k)).unwrap_or(1.0).clamp(0.0, 1.0) as f32)).unwrap_or([1.0; 4]);
        let specular = sg.get("specularFactor").and_then(|c| c.as_array()).filter(|a| a.len() == 3).map(|a| [0, 1, 2].map(|k| finite(a.get(k)).unwrap_or(1.0).clamp(0.0, 1.0) as f32)).unwrap_or([1.0; 3]);
        let gloss = finite(sg.get("glossinessFactor")).unwrap_or(1.0).clamp(0.0, 1.0) as f32;
        material.albedo_factor = diffuse;
        material.metallic_factor = 0.0;
        material.smoothness_factor = gloss;
        material.ior = 1.5;
        // f0 = min(0.04 colour, 1) weight (fresnel_mix_specular): colour = specular / 0.04.
        let f0_ior = 0.04f32;
        material.specular_color = specular.map(|c| c / f0_ior);
        material.specular_weight = 1.0;
        material.metallic_smooth = None;
        // A texture info: its texture, sampler, UV set and transform, in slot `k`.
        let mut read = |set: &mut Self, key: &str, k: usize, usage: TextureUsage| -> Option<Arc<Texture>> {
            let info = sg.get(key)?;
            let index = info.get("index")?.as_u64()? as usize;
            let tex = set.data.doc.textures().nth(index)?;
            let mut coord = info.get("texCoord").and_then(|c| c.as_u64()).unwrap_or(0) as u32;
            material.uv_transforms[k] = None;
            if let Some(t) = info.get("extensions").and_then(|e| e.get(TEXTURE_TRANSFORM)) {
                let (rows, c) = texture_transform(t);
                material.uv_transforms[k] = Some(rows);
                coord = c.unwrap_or(coord);
            }
            material.tex_coords[k] = coord.min(1);
            material.samplers[k] = to_scene_sampler(sampler(&tex.sampler()));
            let image = texture_image(set.data.doc, &tex)?;
            set.texture(image, usage)
        };
        material.albedo = read(self, "diffuseTexture", 0, TextureUsage::Color);
        material.metallic_smooth = read(self, "specularGlossinessTexture", 2, TextureUsage::Data);
        if material.metallic_smooth.is_some() {
            self.warn(format!("material '{}': KHR_materials_pbrSpecularGlossiness: its specular-glossiness texture's specular colour is not read (its glossiness is; the specular factor sets f0)", material.name));
        }
    }

    /// KHR_materials_transmission's factor, KHR_materials_volume and
    /// KHR_materials_dispersion, read from the JSON (their textures are slots, read by
    /// `material`).
    fn transmission(&mut self, m: &gltf::Material) -> crate::scene::Transmission {
        let Some(t) = m.extension_value("KHR_materials_transmission").cloned() else {
            return crate::scene::Transmission::default();
        };
        let finite = |v: Option<&serde_json::Value>, default: f64| v.and_then(|x| x.as_f64()).filter(|x| x.is_finite()).unwrap_or(default);
        let factor = finite(t.get("transmissionFactor"), 0.0).clamp(0.0, 1.0) as f32;
        let volume = m.extension_value("KHR_materials_volume").cloned().and_then(|v| {
            let thickness = finite(v.get("thicknessFactor"), 0.0).max(0.0) as f32;
            // The spec: thickness 0 is thin-walled (no volume).
            (thickness > 0.0).then(|| {
                let distance = finite(v.get("attenuationDistance"), f64::INFINITY);
                let color = v.get("attenuationColor").and_then(|c| c.as_array()).filter(|a| a.len() == 3).map(|a| [0, 1, 2].map(|k| a[k].as_f64().filter(|x| x.is_finite()).unwrap_or(1.0).clamp(0.0, 1.0) as f32)).unwrap_or([1.0; 3]);
                crate::scene::Volume { thickness_factor: thickness, attenuation_distance: if distance > 0.0 { distance as f32 } else { f32::INFINITY }, attenuation_color: color }
            })
        });
        // KHR_materials_dispersion's dispersion is 20 / Abbe number; the spec applies it to
        // volumes only (a thin wall does not refract).
        let dispersion = m.extension_value("KHR_materials_dispersion").map_or(0.0, |d| finite(d.get("dispersion"), 0.0).max(0.0) as f32);
        crate::scene::Transmission { factor, volume, dispersion: if volume.is_some() { dispersion } else { 0.0 } }
    }

    /// Decodes every image a texture of the file names, on as many threads as the machine
    /// has cores (PNG and JPEG decoding is most of a textured model's load).
    fn predecode(&mut self, doc: &gltf::Document) {
        let mut wanted: Vec<usize> = doc.textures().filter_map(|t| texture_image(doc, &t)).collect();
        wanted.sort_unstable();
        wanted.dedup();
        let this = &*self;
        let done = crate::par::map(&wanted, |&image| (image, this.decode(image)));
        self.predecoded.extend(done);
    }

    fn pixels(&mut self, image: usize) -> Option<Arc<Decoded>> {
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

    fn texture(&mut self, image: usize, usage: TextureUsage) -> Option<Arc<Texture>> {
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
    fn baked(&mut self, mr: usize, metallic: f32, roughness: f32) -> Option<Arc<Texture>> {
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

fn sampler(s: &gltf::texture::Sampler) -> SamplerDesc {
    use gltf::texture::{MagFilter, MinFilter, WrappingMode};
    let wrap = |w| match w {
        WrappingMode::Repeat => Wrap::Repeat,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
    };
    let (min, mipmap) = match s.min_filter() {
        None | Some(MinFilter::LinearMipmapLinear) => (Filter::Linear, Some(Filter::Linear)),
        Some(MinFilter::Nearest) => (Filter::Nearest, None),
        Some(MinFilter::Linear) => (Filter::Linear, None),
        Some(MinFilter::NearestMipmapNearest) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(MinFilter::LinearMipmapNearest) => (Filter::Linear, Some(Filter::Nearest)),
        Some(MinFilter::NearestMipmapLinear) => (Filter::Nearest, Some(Filter::Linear)),
    };
    let mag = match s.mag_filter() {
        Some(MagFilter::Nearest) => Filter::Nearest,
        _ => Filter::Linear,
    };
    SamplerDesc { mag, min, mipmap, wrap_u: wrap(s.wrap_s()), wrap_v: wrap(s.wrap_t()) }
}

/// The image a texture shows: KHR_texture_basisu's KTX2 source, else EXT_texture_webp's
/// (WebP is decoded by the `image` crate), when the texture has one that names an image;
/// else its own `source` (the PNG or JPEG fallback such files may carry for viewers
/// without the extension). None when it names no image at all (a texture whose only
/// source was in an extension that named none).
fn texture_image(doc: &gltf::Document, tex: &gltf::Texture) -> Option<usize> {
    let images = doc.images().len();
    let from = |ext: &str| tex.extension_value(ext).and_then(|e| e.get("source")).and_then(|s| s.as_u64()).map(|s| s as usize).filter(|&s| s < images);
    from(ktx2_texture::EXT).or_else(|| from("EXT_texture_webp")).or_else(|| tex.source().map(|i| i.index()))
}
