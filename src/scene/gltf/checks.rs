//! What a glTF file must be before it is loaded: the extensions kagami reads (and which
//! a file may require), the `gltf` crate's validation less its one rule that Draco
//! primitives break, and the crate's own unchecked assumptions, each an error naming
//! the file and what is wrong.

use super::{draco, Cx};
use crate::scene::Result;

/// Extensions the forward pass and the path tracer shade, and the compute paths draw
/// opaque (warned when such a frame is made: render/transmission.rs).
pub const FORWARD_ONLY_EXTENSIONS: &[&str] = &["KHR_materials_transmission", "KHR_materials_volume", "KHR_materials_dispersion"];

/// Extensions kagami reads beyond the material features of the table (src/features.rs,
/// whose extensions `supported_extensions` adds).
const OTHER_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_unlit",
    "KHR_texture_transform",
    // Converted to metallic-roughness with KHR_materials_specular's f0 (material.rs).
    "KHR_materials_pbrSpecularGlossiness",
    // Each primitive's material for the variant --variant names (variants.rs).
    "KHR_materials_variants",
    // Integer and normalized attribute types (Data::floats reads them); the node
    // transforms that dequantize positions apply as any other.
    "KHR_mesh_quantization",
    // Each instance a node transform of its own (Walk::instancing).
    "EXT_mesh_gpu_instancing",
    // Buffer views decoded by meshoptimizer's decoders (meshopt.rs).
    "EXT_meshopt_compression",
    // WebP images, decoded by the `image` crate (material.rs texture_image).
    "EXT_texture_webp",
    // Draco-compressed primitives, decoded into their accessors (draco.rs).
    "KHR_draco_mesh_compression",
    // KTX2 images with Basis Universal payloads, transcoded to BC7 or RGBA8 (scene/ktx2_texture/).
    "KHR_texture_basisu",
];

/// Extensions the `gltf` crate itself reads (its features): the others kagami reads
/// from the JSON, and the crate's validation must not see them required.
pub(super) const CRATE_EXTENSIONS: &[&str] = &["KHR_lights_punctual", "KHR_materials_emissive_strength", "KHR_materials_unlit", "KHR_texture_transform", "KHR_materials_ior", "KHR_materials_specular"];

/// Extensions a file may list in `extensionsRequired` (any other one there is an error:
/// the file says it cannot be drawn right without it): OTHER_EXTENSIONS and every
/// extension of the table of material features.
pub fn supported_extensions() -> Vec<&'static str> {
    let table = crate::features::FEATURES.iter().filter_map(|f| f.extension).flat_map(|e| e.split(' '));
    let mut out: Vec<&'static str> = OTHER_EXTENSIONS.iter().copied().chain(table).collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// The `gltf` crate's parse error as a message for the file's error.
pub(super) fn parse_message(e: &gltf::Error) -> String {
    match e {
        gltf::Error::Deserialize(e) => format!("malformed glTF JSON: {e}"),
        gltf::Error::Binary(e) => format!("malformed GLB container: {e}"),
        gltf::Error::Validation(problems) => {
            let shown: Vec<String> = problems.iter().take(5).map(|(path, what)| format!("{path}: {what}")).collect();
            let more = if problems.len() > 5 { format!(" (and {} more)", problems.len() - 5) } else { String::new() };
            format!("invalid glTF: {}{more}", shown.join("; "))
        }
        other => format!("could not be parsed as glTF: {other}"),
    }
}

pub(super) fn check_extensions(cx: &Cx, json: &gltf::json::Root) -> Result<()> {
    let supported = supported_extensions();
    let missing: Vec<&str> = json
        .extensions_required
        .iter()
        .map(String::as_str)
        .filter(|e| !supported.contains(e))
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    Err(cx.invalid(format!(
        "requires extension {}, which kagami does not support (supported: {}); re-export the file without it",
        missing.join(", "),
        supported.join(", ")
    )))
}

/// `gltf::Document::from_json`, less one rule the crate applies without knowing
/// KHR_draco_mesh_compression: an accessor a Draco primitive names has neither a buffer
/// view nor sparse data, since its values are in the Draco stream (draco.rs).
pub(super) fn validated(json: gltf::json::Root) -> std::result::Result<gltf::Document, gltf::Error> {
    use gltf::json::validation::{Error as Problem, Validate};
    let mut excused = std::collections::HashSet::new();
    for prim in json.meshes.iter().flat_map(|m| &m.primitives) {
        if prim.extensions.as_ref().is_some_and(|e| e.others.contains_key(draco::EXT)) {
            excused.extend(prim.attributes.values().map(|a| format!("accessors[{}].bufferView", a.value())));
            excused.extend(prim.indices.map(|a| format!("accessors[{}].bufferView", a.value())));
        }
    }
    let mut problems = Vec::new();
    json.validate(&json, gltf::json::Path::new, &mut |path, error| {
        let path = path();
        if !(matches!(error, Problem::Missing) && excused.contains(path.as_str())) {
            problems.push((path, error));
        }
    });
    if problems.is_empty() {
        Ok(gltf::Document::from_json_without_validation(json))
    } else {
        Err(gltf::Error::Validation(problems))
    }
}

/// What the `gltf` crate (1.4) indexes or unwraps without checking first; each was
/// found by the fuzzer (`tests/gltf_fuzz.rs`) as a panic inside the crate.
pub(super) fn check_crate_assumptions(cx: &Cx, json: &gltf::json::Root) -> Result<()> {
    use gltf::json::validation::Checked;
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let pos = prim.attributes.get(&Checked::Valid(gltf::Semantic::Positions));
            if let Some(a) = pos.filter(|a| a.value() >= json.accessors.len()) {
                let msg = format!(
                    "mesh {m} primitive {p}: POSITION names accessor {}, but there are {}",
                    a.value(),
                    json.accessors.len()
                );
                return Err(cx.invalid(msg));
            }
        }
    }
    for (i, image) in json.images.iter().enumerate() {
        let msg = match (&image.uri, &image.buffer_view, &image.mime_type) {
            (None, None, _) => format!("image {i} has neither a uri nor a bufferView"),
            (_, Some(_), None) => format!("image {i} is in a bufferView but has no mimeType (glTF requires one)"),
            _ => continue,
        };
        return Err(cx.invalid(msg));
    }
    Ok(())
}

