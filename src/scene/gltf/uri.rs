//! URIs of a glTF file: relative paths (percent-encoded) and `data:` URIs (base64 or
//! percent-encoded).

use std::path::{Path, PathBuf};

/// The file a relative URI names: percent-decoded, relative to `base`.
pub(super) fn resolve_uri(base: &Path, uri: &str) -> PathBuf {
    base.join(String::from_utf8_lossy(&percent_decode(uri)).as_ref())
}

fn percent_decode(s: &str) -> Vec<u8> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |k: usize| bytes.get(k).and_then(|&b| (b as char).to_digit(16));
        match (bytes[i], hex(i + 1), hex(i + 2)) {
            (b'%', Some(h), Some(l)) => {
                out.push((h * 16 + l) as u8);
                i += 3;
            }
            (b, _, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    out
}

/// The bytes of a `data:` URI (the part after `data:`), base64 or percent-encoded.
pub(super) fn decode_data_uri(data: &str) -> std::result::Result<Vec<u8>, String> {
    let (header, payload) = data.split_once(',').ok_or("has no ',' before its data")?;
    if !header.ends_with(";base64") {
        return Ok(percent_decode(payload));
    }
    let mut out = Vec::with_capacity(payload.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for (k, c) in payload.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => break,
            _ => return Err(format!("has the byte {c:#04x} at {k}, which is not base64")),
        };
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    Ok(out)
}
