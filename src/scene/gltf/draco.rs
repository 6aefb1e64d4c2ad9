//! KHR_draco_mesh_compression: a primitive whose extension names a buffer view of
//! Draco-compressed geometry. The stream is decoded with `draco-oxide-decoder` (a Rust
//! port of Google's decoder, bitstream 2.2), and the decoded attributes become the bytes
//! of the accessors the primitive's `attributes` name (the extension's `attributes` map
//! gives each one's Draco attribute id), in each accessor's own component type; the
//! decoded faces become its `indices` accessor. Everything downstream (morph targets,
//! skins, tangents) then reads those accessors as if they had been stored plain.
//!
//! Morph targets are not compressed by the extension: they stay plain accessors, valid
//! because encoders keep the vertex order for such primitives (the sample set's
//! MorphPrimitivesTest is sequentially encoded, which keeps it).

use super::Cx;
use crate::scene::Result;
use draco_oxide_core::attribute::ComponentDataType;
use gltf::accessor::DataType;
use std::collections::HashMap;

pub(super) const EXT: &str = "KHR_draco_mesh_compression";

/// A decoded stream, as the rest of this module reads it.
struct Decoded {
    /// Three point indices per face.
    indices: Vec<u32>,
    /// Draco attribute id → its values.
    attributes: HashMap<usize, Attribute>,
    points: usize,
}

struct Attribute {
    components: usize,
    /// Whether the stream stores floats (else integers, taken as they are).
    float: bool,
    /// Every point's components, point after point.
    values: Vec<f64>,
}

/// The bytes of every accessor a Draco primitive names, by accessor index, packed
/// tightly in the accessor's component type.
pub(super) fn decode_primitives(cx: &Cx, doc: &gltf::Document, buffers: &[Vec<u8>]) -> Result<HashMap<usize, Vec<u8>>> {
    let mut out = HashMap::new();
    for mesh in doc.meshes() {
        for prim in mesh.primitives() {
            let Some(ext) = prim.extension_value(EXT) else { continue };
            let who = format!("mesh {} primitive {} ({EXT})", mesh.index(), prim.index());
            let view = ext
                .get("bufferView")
                .and_then(|v| v.as_u64())
                .and_then(|v| doc.views().nth(v as usize))
                .ok_or_else(|| cx.invalid(format!("{who}: needs a bufferView that exists")))?;
            let bytes = buffers
                .get(view.buffer().index())
                .and_then(|b| b.get(view.offset()..view.offset().checked_add(view.length())?))
                .ok_or_else(|| cx.invalid(format!("{who}: buffer view {} runs past the end of buffer {} (truncated?)", view.index(), view.buffer().index())))?;
            let decoded = decode(bytes).map_err(|why| cx.invalid(format!("{who}: the Draco data in buffer view {} ({} bytes) could not be decoded: {why}", view.index(), bytes.len())))?;
            let attributes = ext.get("attributes").and_then(|a| a.as_object()).ok_or_else(|| cx.invalid(format!("{who}: has no attributes map")))?;
            for (name, id) in attributes {
                let Some(acc) = prim.attributes().find(|(sem, _)| sem.to_string() == *name).map(|(_, acc)| acc) else {
                    // The extension may carry attributes the primitive does not use.
                    continue;
                };
                let what = format!("{who} {name} (accessor {})", acc.index());
                let att = id
                    .as_u64()
                    .and_then(|id| decoded.attributes.get(&(id as usize)))
                    .ok_or_else(|| cx.invalid(format!("{what}: Draco attribute {id} is not in the stream (it has {:?})", sorted_ids(&decoded))))?;
                let want = acc.dimensions().multiplicity();
                if att.components != want || decoded.points != acc.count() {
                    return Err(cx.invalid(format!(
                        "{what}: the stream decodes {} points of {} components, the accessor says {} of {want}",
                        decoded.points,
                        att.components,
                        acc.count()
                    )));
                }
                out.insert(acc.index(), encode(&att.values, acc.data_type(), att.float && acc.normalized()));
            }
            if let Some(acc) = prim.indices() {
                let what = format!("{who} indices (accessor {})", acc.index());
                if acc.count() != decoded.indices.len() {
                    return Err(cx.invalid(format!("{what}: the stream decodes {} indices, the accessor says {}", decoded.indices.len(), acc.count())));
                }
                let limit = match acc.data_type() {
                    DataType::U8 => u8::MAX as u32,
                    DataType::U16 => u16::MAX as u32,
                    _ => u32::MAX,
                };
                if decoded.indices.iter().any(|&i| i > limit) {
                    return Err(cx.invalid(format!("{what}: a decoded index does not fit its {:?} component type", acc.data_type())));
                }
                let values: Vec<f64> = decoded.indices.iter().map(|&i| i as f64).collect();
                out.insert(acc.index(), encode(&values, acc.data_type(), false));
            }
        }
    }
    Ok(out)
}

fn sorted_ids(d: &Decoded) -> Vec<usize> {
    let mut ids: Vec<usize> = d.attributes.keys().copied().collect();
    ids.sort_unstable();
    ids
}

/// Decodes one Draco stream. The decoder returns errors for the malformed streams it
/// recognizes; a panic inside it (a case it does not) is caught and reported as one.
fn decode(bytes: &[u8]) -> std::result::Result<Decoded, String> {
    let mesh = std::panic::catch_unwind(|| draco_oxide_decoder::Decoder::new().decode_mesh(bytes))
        .map_err(|_| "the decoder failed on malformed data (truncated or corrupt)".to_string())?
        .map_err(|e| format!("{e} (truncated or corrupt?)"))?;
    let points = mesh.attributes.first().map_or(0, |a| a.len());
    let mut attributes = HashMap::new();
    for att in &mesh.attributes {
        let n = att.get_num_components();
        let ty = att.get_component_type();
        let size = ty.size();
        let data = att.get_data_as_bytes();
        if att.len() != points || n == 0 || size == 0 || data.len() < att.num_unique_values() * n * size {
            return Err(format!("attribute {} is inconsistent ({} points of {n} components, {} bytes)", att.get_id().as_usize(), att.len(), data.len()));
        }
        let map = att.point_map_as_slice();
        let mut values = Vec::with_capacity(points * n);
        for p in 0..points {
            let v = map.map_or(p, |m| usize::from(m[p]));
            let Some(bytes) = data.get(v * n * size..(v + 1) * n * size) else {
                return Err(format!("attribute {}: point {p} names value {v}, past its {} values", att.get_id().as_usize(), att.num_unique_values()));
            };
            values.extend(bytes.chunks_exact(size).map(|c| component(c, ty)));
        }
        attributes.insert(att.get_id().as_usize(), Attribute { components: n, float: ty.is_float(), values });
    }
    let mut indices = Vec::with_capacity(mesh.faces.len() * 3);
    for face in &mesh.faces {
        for &p in face {
            let p = usize::from(p);
            if p >= points {
                return Err(format!("a face names point {p}, past the {points} decoded"));
            }
            indices.push(p as u32);
        }
    }
    Ok(Decoded { indices, attributes, points })
}

/// One little-endian component of a Draco attribute as f64 (exact for every type used).
fn component(c: &[u8], ty: ComponentDataType) -> f64 {
    let word = |n: usize| c.iter().take(n).rev().fold(0u64, |v, &b| (v << 8) | b as u64);
    match ty {
        ComponentDataType::F32 => f32::from_bits(word(4) as u32) as f64,
        ComponentDataType::F64 => f64::from_bits(word(8)),
        ComponentDataType::U8 => word(1) as f64,
        ComponentDataType::U16 => word(2) as f64,
        ComponentDataType::U32 => word(4) as f64,
        ComponentDataType::I8 => word(1) as u8 as i8 as f64,
        ComponentDataType::I16 => word(2) as u16 as i16 as f64,
        ComponentDataType::I32 => word(4) as u32 as i32 as f64,
        _ => word(8) as f64,
    }
}

/// Values in an accessor's component type, little-endian, tightly packed. `scale`: the
/// values are floats for a normalized integer type, scaled as glTF's normalization
/// defines (v × the type's maximum); integers are rounded and clamped to the type's range.
fn encode(values: &[f64], ty: DataType, scale: bool) -> Vec<u8> {
    let mut out = Vec::with_capacity(values.len() * ty.size());
    for &v in values {
        let int = |max: f64, min: f64| (if scale { v * max } else { v }).round().clamp(min, max);
        match ty {
            DataType::F32 => out.extend_from_slice(&(v as f32).to_le_bytes()),
            DataType::U8 => out.push(int(255.0, 0.0) as u8),
            DataType::I8 => out.push(int(127.0, -128.0) as i8 as u8),
            DataType::U16 => out.extend_from_slice(&(int(65535.0, 0.0) as u16).to_le_bytes()),
            DataType::I16 => out.extend_from_slice(&(int(32767.0, -32768.0) as i16).to_le_bytes()),
            DataType::U32 => out.extend_from_slice(&(v.round().clamp(0.0, u32::MAX as f64) as u32).to_le_bytes()),
        }
    }
    out
}
