//! KHR_materials_variants: the file's named material variants (`inspect` lists them) and
//! the one `--variant NAME|INDEX` draws (each primitive with its mapping's material for
//! it, else its own; without `--variant`, every primitive's own material, the file's
//! default look, as the extension says).

use super::{Cx, Result};

pub const EXT: &str = "KHR_materials_variants";

/// The variants' names, in the file's order (empty without the extension).
pub fn names(doc: &gltf::Document) -> Vec<String> {
    let list = doc.extension_value(EXT).and_then(|e| e.get("variants")).and_then(|v| v.as_array());
    list.map(|a| a.iter().enumerate().map(|(i, v)| v.get("name").and_then(|n| n.as_str()).map_or_else(|| format!("variant {i}"), str::to_string)).collect()).unwrap_or_default()
}

/// The index of the variant `choice` names (its name, else its index), None without a choice.
pub(super) fn resolve(cx: &Cx, doc: &gltf::Document, choice: Option<&str>) -> Result<Option<usize>> {
    let Some(choice) = choice else { return Ok(None) };
    let names = names(doc);
    if names.is_empty() {
        return Err(cx.invalid(format!("--variant {choice}: the file has no material variants ({EXT})")));
    }
    if let Some(i) = names.iter().position(|n| n == choice) {
        return Ok(Some(i));
    }
    if let Some(i) = choice.parse::<usize>().ok().filter(|&i| i < names.len()) {
        return Ok(Some(i));
    }
    let listed: Vec<String> = names.iter().enumerate().map(|(i, n)| format!("{i} '{n}'")).collect();
    Err(cx.invalid(format!("--variant {choice}: no such variant; the file has {}: {}", names.len(), listed.join(", "))))
}

/// The mappings of primitive `prim`: (material, the variants it is drawn with).
fn mappings(prim: &gltf::Primitive) -> Vec<(Option<u64>, Vec<Option<u64>>)> {
    let list = prim.extension_value(EXT).and_then(|e| e.get("mappings")).and_then(|m| m.as_array());
    list.map(|maps| {
        maps.iter()
            .map(|m| (m.get("material").and_then(|x| x.as_u64()), m.get("variants").and_then(|v| v.as_array()).map(|vs| vs.iter().map(|x| x.as_u64()).collect()).unwrap_or_default()))
            .collect()
    })
    .unwrap_or_default()
}

/// The material `prim` is drawn with under `variant` (of `materials` in the file).
pub(super) fn material(prim: &gltf::Primitive, variant: Option<usize>, materials: usize) -> Option<usize> {
    let own = prim.material().index();
    let Some(v) = variant else { return own };
    let mapped = mappings(prim).into_iter().find(|(_, vs)| vs.contains(&Some(v as u64))).and_then(|(m, _)| m).map(|m| m as usize).filter(|&m| m < materials);
    mapped.or(own)
}

/// Warnings for mappings that name no material or variant of the file (they are skipped).
pub(super) fn check(doc: &gltf::Document) -> Vec<String> {
    let (variants, materials) = (names(doc).len() as u64, doc.materials().len() as u64);
    let mut out = Vec::new();
    for mesh in doc.meshes() {
        for prim in mesh.primitives() {
            for (k, (m, vs)) in mappings(&prim).iter().enumerate() {
                let bad_material = m.is_none_or(|m| m >= materials);
                let bad_variant = vs.iter().any(|v| v.is_none_or(|v| v >= variants));
                if bad_material || bad_variant {
                    out.push(format!("mesh {} primitive {} {EXT} mapping {k}: names a material or variant the file does not have; skipped", mesh.index(), prim.index()));
                }
            }
        }
    }
    out
}
