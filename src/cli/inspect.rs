//! `kagami inspect FILE`: what a model file holds. Meshes and their counts; for every
//! material the meshes use, every texture slot kagami reads (the loaded texture, none,
//! or MISSING when the file names one that could not be loaded) and every factor; for a
//! glTF the extensions it uses and requires with what kagami does with each; the bounds.
//!
//! A glTF's factors are shown as the file writes them (its JSON, with the spec's
//! defaults where it says nothing), not as the loader folds them: the loader bakes the
//! metallic and roughness factors into the metallic-smooth texture.

use super::args::InspectArgs;
use super::render::print_warnings;
use super::Failure;
use crate::scene::{self, Material, Texture};
use serde_json::Value;
use std::sync::Arc;

pub fn run(args: &InspectArgs) -> Result<(), Failure> {
    let json = scene::gltf::document_json(&args.file).ok();
    let loaded = match scene::load::load_model(&args.file) {
        Ok(l) => l,
        Err(e) => {
            // Why a glTF is refused is often an extension it requires: say what each is.
            if let Some(j) = &json {
                print_extensions(j);
            }
            return Err(e.into());
        }
    };
    let s = &loaded.scene;
    let used: std::collections::BTreeSet<usize> = s.instances.iter().map(|i| i.material).collect();
    println!("{}: {} meshes, {} materials, {} instances", args.file.display(), s.meshes.len(), used.len(), s.instances.len());
    for (i, m) in s.meshes.iter().enumerate() {
        println!("  mesh {i} '{}': {} vertices, {} triangles", m.name, m.vertices.len(), m.indices.len() / 3);
    }
    for (i, m) in s.materials.iter().enumerate() {
        // A material no instance uses (a loader's fallback) says nothing about the file.
        if !used.contains(&i) {
            continue;
        }
        println!("  material {i} '{}':", m.name);
        let lines = match (&json, json.as_ref().and_then(|j| j.get("materials")).and_then(|ms| ms.get(i))) {
            (Some(doc), Some(jm)) => gltf_material_lines(doc, jm, m),
            (Some(_), None) => vec![("factors".to_string(), "glTF's default material (white, metallic 1, roughness 1)".to_string())],
            (None, _) => tkm_material_lines(i, m, &loaded.missing_textures),
        };
        let width = lines.iter().map(|(k, _)| k.len() + 1).max().unwrap_or(0);
        for (k, v) in lines {
            println!("    {:<width$} {v}", format!("{k}:"));
        }
    }
    if let Some(j) = &json {
        print_extensions(j);
        print_variants(j);
        print_moving_parts(j);
    }
    if let Some((lo, hi)) = scene::load::bounds(s) {
        println!("  bounds: min {lo:?} max {hi:?} (kagami's right-handed world)");
    }
    print_warnings(&loaded.warnings);
    Ok(())
}

fn describe(t: &Texture) -> String {
    format!("{} ({}x{} {:?}, {} mips)", t.name, t.width, t.height, t.format, t.levels.len())
}

/// The book's three slots, a missing texture by the name the file gives it.
fn tkm_material_lines(i: usize, m: &Material, missing: &[(usize, &'static str, String)]) -> Vec<(String, String)> {
    let tex = |slot: &str, t: &Option<Arc<Texture>>| match t {
        Some(t) => describe(t),
        None => match missing.iter().find(|(mi, sl, _)| *mi == i && *sl == slot) {
            Some((_, _, name)) => format!("MISSING '{name}' (not found or unreadable; the renderer's default)"),
            None => "none (the renderer's default)".to_string(),
        },
    };
    vec![
        ("albedo".into(), tex("albedo", &m.albedo)),
        ("normal".into(), tex("normal", &m.normal)),
        ("metallic-smooth".into(), tex("metallic-smooth", &m.metallic_smooth)),
    ]
}

/// A glTF material's texture slot: its name, where its texture info sits in the
/// material's JSON, and the texture the loader made for it (`None` for a slot kagami
/// does not read).
type Slot<'a> = (&'static str, &'static [&'static str], Option<&'a Option<Arc<Texture>>>);

fn gltf_slots(m: &Material) -> Vec<Slot<'_>> {
    // Every slot of the table of material features, with the texture the loader made.
    let mut slots: Vec<Slot<'_>> = crate::features::SLOTS.iter().zip(m.textures()).map(|(slot, tex)| (slot.gltf.0, slot.gltf.1, Some(tex))).collect();
    // Slots of extensions kagami reads without their textures.
    slots.push(("specular", &["extensions", "KHR_materials_specular", "specularTexture"], None));
    slots.push(("specular colour", &["extensions", "KHR_materials_specular", "specularColorTexture"], None));
    slots
}

fn at<'v>(v: &'v Value, path: &[&str]) -> Option<&'v Value> {
    path.iter().try_fold(v, |v, k| v.get(k))
}

/// The image a texture info names: "image N 'name' (uri)" as far as the file says; the
/// source of KHR_texture_basisu or EXT_texture_webp first, as the loader takes them.
fn image_of(doc: &Value, info: &Value) -> String {
    let texture = info.get("index").and_then(Value::as_u64).and_then(|t| doc.get("textures")?.get(t as usize));
    let from = |ext: &str| texture.and_then(|t| at(t, &["extensions", ext, "source"])).and_then(Value::as_u64);
    let source = from("KHR_texture_basisu").or_else(|| from("EXT_texture_webp")).or_else(|| texture.and_then(|t| t.get("source")).and_then(Value::as_u64));
    let Some(source) = source else {
        return "a texture without an image".to_string();
    };
    let image = doc.get("images").and_then(|i| i.get(source as usize));
    let name = image.and_then(|i| i.get("name")).and_then(Value::as_str).map(|n| format!(" '{n}'")).unwrap_or_default();
    let place = match image.and_then(|i| i.get("uri")).and_then(Value::as_str) {
        Some(u) if u.starts_with("data:") => " (data URI)".to_string(),
        Some(u) => format!(" ({u})"),
        None => " (in the file)".to_string(),
    };
    format!("image {source}{name}{place}")
}

fn gltf_material_lines(doc: &Value, jm: &Value, m: &Material) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for (name, path, loaded) in gltf_slots(m) {
        let value = match (at(jm, path), loaded) {
            (None, _) => "none".to_string(),
            (Some(info), None) => format!("{}: not read by kagami (ignored with a warning)", image_of(doc, info)),
            (Some(info), Some(Some(t))) => {
                let baked = if name == "metallic-roughness" { " (baked with its factors into kagami's metallic-smooth)" } else { "" };
                format!("{}: {}x{} {:?}, {} mips{baked}", image_of(doc, info), t.width, t.height, t.format, t.levels.len())
            }
            (Some(info), Some(None)) => format!("MISSING {} (not found or not decodable; the renderer's default)", image_of(doc, info)),
        };
        out.push((name.to_string(), value));
    }
    for (k, v) in gltf_factors(jm) {
        out.push((k.to_string(), v));
    }
    out
}

/// A JSON number or array of numbers as written, each at f32 precision (glTF's factors
/// are f32: an exporter's 0.019999999552965164 is the f32 0.02), else the spec's default
/// (marked so).
fn num(jm: &Value, path: &[&str], default: &str) -> String {
    let one = |v: &Value| v.as_f64().map_or_else(|| v.to_string(), |x| (x as f32).to_string());
    match at(jm, path) {
        Some(Value::Array(a)) => format!("[{}]", a.iter().map(one).collect::<Vec<_>>().join(", ")),
        Some(v @ Value::Number(_)) => one(v),
        Some(v) => format!("{v} (not a number: the loader uses {default})"),
        None => format!("{default} (default)"),
    }
}

fn gltf_factors(jm: &Value) -> Vec<(&'static str, String)> {
    let pbr = |k: &'static str| -> Vec<&'static str> { vec!["pbrMetallicRoughness", k] };
    let ext = |e: &str| at(jm, &["extensions", e]).is_some();
    let mut f = vec![
        ("base colour factor", num(jm, &pbr("baseColorFactor"), "[1, 1, 1, 1]")),
        ("metallic factor", num(jm, &pbr("metallicFactor"), "1")),
        ("roughness factor", num(jm, &pbr("roughnessFactor"), "1")),
        ("emissive factor", num(jm, &["emissiveFactor"], "[0, 0, 0]")),
        ("emissive strength", num(jm, &["extensions", "KHR_materials_emissive_strength", "emissiveStrength"], "1")),
        ("normal scale", num(jm, &["normalTexture", "scale"], "1")),
        ("occlusion strength", num(jm, &["occlusionTexture", "strength"], "1")),
    ];
    let mode = jm.get("alphaMode").and_then(Value::as_str).unwrap_or("OPAQUE");
    let alpha = match mode {
        "MASK" => format!("MASK, cutoff {}", num(jm, &["alphaCutoff"], "0.5")),
        other => other.to_string(),
    };
    f.push(("alpha mode", alpha));
    f.push(("double-sided", if jm.get("doubleSided").and_then(Value::as_bool).unwrap_or(false) { "yes" } else { "no" }.to_string()));
    f.push(("ior", num(jm, &["extensions", "KHR_materials_ior", "ior"], "1.5")));
    // Each material extension's factors (the table of material features), as the file
    // writes them or the default, where the material has the extension.
    for factor in crate::features::FEATURES.iter().flat_map(|f| f.factors) {
        if ext(factor.extension) {
            let path: Vec<&str> = ["extensions", factor.extension].into_iter().chain(factor.key.iter().copied()).collect();
            f.push((factor.label, num(jm, &path, factor.default)));
        }
    }
    f.push(("unlit", if ext("KHR_materials_unlit") { "yes (KHR_materials_unlit)" } else { "no" }.to_string()));
    f
}

/// What kagami does with an extension a file lists: `required` says whether it is in
/// extensionsRequired.
pub fn extension_status(name: &str, required: bool) -> &'static str {
    if crate::scene::gltf::FORWARD_ONLY_EXTENSIONS.contains(&name) {
        return "supported (the forward path and the path tracer; --path compute and gbuffer draw it opaque, with a warning)";
    }
    match (scene::gltf::supported_extensions().contains(&name), required) {
        (true, _) if name == "KHR_materials_specular" => "supported (its factors; its textures are ignored with a warning)",
        (true, _) => "supported",
        (false, false) => "ignored with a warning",
        (false, true) => "refused: the file requires it and kagami does not support it",
    }
}

fn print_extensions(doc: &Value) {
    let list = |key: &str| -> Vec<String> {
        doc.get(key).and_then(Value::as_array).map(|a| a.iter().filter_map(|e| e.as_str().map(str::to_string)).collect()).unwrap_or_default()
    };
    let (used, required) = (list("extensionsUsed"), list("extensionsRequired"));
    let mut all: Vec<&String> = used.iter().chain(&required).collect();
    all.sort();
    all.dedup();
    if all.is_empty() {
        println!("  extensions: none");
        return;
    }
    println!("  extensions:");
    for e in all {
        let req = required.contains(e);
        println!("    {e} ({}): {}", if req { "required" } else { "used" }, extension_status(e, req));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extension_status_follows_the_loader() {
        assert_eq!(extension_status("KHR_materials_clearcoat", true), "supported");
        assert!(extension_status("KHR_materials_transmission", false).starts_with("supported (the forward path"));
        assert_eq!(extension_status("KHR_materials_iridescence", false), "supported");
        assert_eq!(extension_status("KHR_materials_diffuse_transmission", false), "supported");
        assert_eq!(extension_status("EXT_lights_image_based", false), "ignored with a warning");
        assert_eq!(extension_status("KHR_draco_mesh_compression", true), "supported");
        assert_eq!(extension_status("KHR_texture_basisu", true), "supported");
        assert!(extension_status("KHR_materials_volume", true).starts_with("supported"));
        assert!(extension_status("EXT_lights_image_based", true).starts_with("refused"));
    }
}

/// KHR_materials_variants: each variant `--variant` picks, with how many primitives it
/// changes (those without a mapping for it keep their own material).
fn print_variants(doc: &Value) {
    let Some(variants) = doc.pointer("/extensions/KHR_materials_variants/variants").and_then(Value::as_array) else { return };
    println!("  material variants: {} (--variant NAME|INDEX; without it each primitive's own material)", variants.len());
    let prims: Vec<&Value> = doc.get("meshes").and_then(Value::as_array).into_iter().flatten().filter_map(|m| m.get("primitives").and_then(Value::as_array)).flatten().collect();
    for (i, v) in variants.iter().enumerate() {
        let name = v.get("name").and_then(Value::as_str).unwrap_or("(unnamed)");
        let changed = prims
            .iter()
            .filter(|p| {
                p.pointer("/extensions/KHR_materials_variants/mappings").and_then(Value::as_array).is_some_and(|maps| {
                    maps.iter().any(|m| m.get("variants").and_then(Value::as_array).is_some_and(|vs| vs.iter().any(|x| x.as_u64() == Some(i as u64))))
                })
            })
            .count();
        println!("    {i} '{name}': {changed} primitive(s) mapped");
    }
}

/// What `--time`, `--animation` and `--scene` choose among: the scenes, each animation
/// with its time range (the spec requires min and max on every sampler input) and
/// channels, the skins and the morph targets with their default weights.
fn print_moving_parts(doc: &Value) {
    let list = |k: &str| doc.get(k).and_then(Value::as_array).map(Vec::as_slice).unwrap_or(&[]);
    let scenes = list("scenes");
    if scenes.len() > 1 {
        let default = doc.get("scene").and_then(Value::as_u64).map_or("none (scene 0 is drawn)".to_string(), |d| d.to_string());
        println!("  scenes: {} (default {default}; --scene N draws another)", scenes.len());
    }
    let accessors = list("accessors");
    let animations = list("animations");
    if !animations.is_empty() {
        println!("  animations: {} (--time SECONDS poses them; --animation N|NAME picks one)", animations.len());
    }
    for (i, a) in animations.iter().enumerate() {
        let name = a.get("name").and_then(Value::as_str).map(|n| format!(" '{n}'")).unwrap_or_default();
        let samplers = a.get("samplers").and_then(Value::as_array).map(Vec::as_slice).unwrap_or(&[]);
        let bound = |s: &Value, k: &str| s.get("input").and_then(Value::as_u64).and_then(|acc| accessors.get(acc as usize)).and_then(|acc| acc.get(k)).and_then(|m| m.get(0)).and_then(Value::as_f64);
        let start = samplers.iter().filter_map(|s| bound(s, "min")).fold(f64::INFINITY, f64::min);
        let end = samplers.iter().filter_map(|s| bound(s, "max")).fold(f64::NEG_INFINITY, f64::max);
        let range = if start <= end { format!("{start:.3} .. {end:.3} s") } else { "no time range (input min/max missing)".to_string() };
        let channels: Vec<String> = a
            .get("channels")
            .and_then(Value::as_array)
            .map(Vec::as_slice)
            .unwrap_or(&[])
            .iter()
            .map(|c| {
                let node = c.pointer("/target/node").and_then(Value::as_u64).map_or("?".into(), |n| n.to_string());
                let path = c.pointer("/target/path").and_then(Value::as_str).unwrap_or("?");
                let interp = c.get("sampler").and_then(Value::as_u64).and_then(|k| samplers.get(k as usize)).and_then(|s| s.get("interpolation")).and_then(Value::as_str).unwrap_or("LINEAR");
                format!("node {node} {path} ({interp})")
            })
            .collect();
        println!("    animation {i}{name}: {range}, {} channel(s): {}", channels.len(), channels.join(", "));
    }
    for (i, skin) in list("skins").iter().enumerate() {
        let joints = skin.get("joints").and_then(Value::as_array).map_or(0, Vec::len);
        println!("  skin {i}: {joints} joints (applied at load; the posed mesh is drawn)");
    }
    for (m, mesh) in list("meshes").iter().enumerate() {
        let targets = mesh.get("primitives").and_then(Value::as_array).map_or(0, |p| p.iter().map(|p| p.get("targets").and_then(Value::as_array).map_or(0, Vec::len)).max().unwrap_or(0));
        if targets > 0 {
            let weights = mesh.get("weights").map_or("none (all 0)".to_string(), |w| w.to_string());
            println!("  mesh {m}: {targets} morph target(s), default weights {weights}");
        }
    }
}
