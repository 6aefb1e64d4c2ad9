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
//! the texture disk cache (`texture_cache.rs`), keyed by the image file's bytes: images.rs.

use super::images::{texture_image, ImageSet};
use super::Data;
use crate::scene::{Material, Texture, TextureUsage};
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

impl ImageSet<'_> {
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

