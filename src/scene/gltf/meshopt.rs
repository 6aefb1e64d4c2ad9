//! EXT_meshopt_compression: buffer views whose bytes are meshoptimizer-encoded in
//! another buffer, decoded with the `meshopt` crate (meshoptimizer's own decoders) and
//! its filters, before any accessor reads them. A buffer marked `fallback` has no bytes
//! of its own: only such views point into it.

use super::Cx;
use crate::scene::Result;
use std::collections::HashMap;

const EXT: &str = "EXT_meshopt_compression";

/// Whether buffer `b` is a meshopt fallback buffer (no data; its views are decoded).
pub(super) fn is_fallback(b: &gltf::Buffer) -> bool {
    b.extension_value(EXT).and_then(|e| e.get("fallback")).and_then(|f| f.as_bool()).unwrap_or(false)
}

/// The decoded bytes of every view that carries the extension, by view index.
pub(super) fn decode_views(cx: &Cx, doc: &gltf::Document, buffers: &[Vec<u8>]) -> Result<HashMap<usize, Vec<u8>>> {
    let mut out = HashMap::new();
    for view in doc.views() {
        let Some(ext) = view.extension_value(EXT) else { continue };
        let who = format!("buffer view {} ({EXT})", view.index());
        let num = |k: &str| ext.get(k).and_then(|v| v.as_u64()).map(|v| v as usize);
        let text = |k: &str| ext.get(k).and_then(|v| v.as_str()).unwrap_or("NONE").to_string();
        let (Some(buffer), Some(length), Some(stride), Some(count)) = (num("buffer"), num("byteLength"), num("byteStride"), num("count")) else {
            return Err(cx.invalid(format!("{who}: needs buffer, byteLength, byteStride and count")));
        };
        let offset = num("byteOffset").unwrap_or(0);
        let source = buffers
            .get(buffer)
            .and_then(|b| b.get(offset..offset.checked_add(length)?))
            .ok_or_else(|| cx.invalid(format!("{who}: bytes {offset}..+{length} of buffer {buffer}, which is shorter or missing (truncated?)")))?;
        // At most a GiB decoded: nothing else in the file bounds what it asks for.
        let size = count.checked_mul(stride).filter(|&s| s <= 1 << 30).ok_or_else(|| cx.invalid(format!("{who}: {count} elements of {stride} bytes is too large")))?;
        let mut bytes = vec![0u8; size];
        let (mode, filter) = (text("mode"), text("filter"));
        let code = match mode.as_str() {
            "ATTRIBUTES" if stride % 4 == 0 && (4..=256).contains(&stride) => {
                // SAFETY: `bytes` holds count × stride bytes, the decoder writes at most that
                // (count vertices of `stride` bytes) and reads at most source.len() bytes.
                unsafe { meshopt::ffi::meshopt_decodeVertexBuffer(bytes.as_mut_ptr().cast(), count, stride, source.as_ptr(), source.len()) }
            }
            "TRIANGLES" if (stride == 2 || stride == 4) && count % 3 == 0 => {
                // SAFETY: as above: count indices of `stride` bytes into count × stride bytes.
                unsafe { meshopt::ffi::meshopt_decodeIndexBuffer(bytes.as_mut_ptr().cast(), count, stride, source.as_ptr(), source.len()) }
            }
            "INDICES" if stride == 2 || stride == 4 => {
                // SAFETY: as above.
                unsafe { meshopt::ffi::meshopt_decodeIndexSequence(bytes.as_mut_ptr().cast(), count, stride, source.as_ptr(), source.len()) }
            }
            _ => return Err(cx.invalid(format!("{who}: mode {mode} with byteStride {stride} and count {count} is not a valid combination"))),
        };
        if code != 0 {
            return Err(cx.invalid(format!("{who}: the {mode} data could not be decoded (meshoptimizer error {code}: truncated or malformed)")));
        }
        match (filter.as_str(), mode.as_str()) {
            ("NONE", _) => {}
            ("OCTAHEDRAL", "ATTRIBUTES") if stride == 4 || stride == 8 => {
                // SAFETY: the filters rewrite count elements of `stride` bytes in place.
                unsafe { meshopt::ffi::meshopt_decodeFilterOct(bytes.as_mut_ptr().cast(), count, stride) }
            }
            ("QUATERNION", "ATTRIBUTES") if stride == 8 => {
                // SAFETY: as above.
                unsafe { meshopt::ffi::meshopt_decodeFilterQuat(bytes.as_mut_ptr().cast(), count, stride) }
            }
            ("EXPONENTIAL", "ATTRIBUTES") => {
                // SAFETY: as above (stride is a multiple of 4, checked with the mode).
                unsafe { meshopt::ffi::meshopt_decodeFilterExp(bytes.as_mut_ptr().cast(), count, stride) }
            }
            _ => return Err(cx.invalid(format!("{who}: filter {filter} does not apply to mode {mode} with byteStride {stride}"))),
        }
        out.insert(view.index(), bytes);
    }
    Ok(out)
}
