//! DDS textures: the legacy header (DXT1, DXT5, ATI2/BC5U, 32-bit RGBA/BGRA masks) and the
//! DX10 extension header (BC1/BC3/BC5/BC7 and 8-bit RGBA/BGRA DXGI formats), 2D only, all
//! mip levels. Block-compressed data is kept compressed for upload; `decode_to_rgba8`
//! expands it on the CPU for devices without BC support.
//!
//! sRGB: `TextureFormat` carries no colour space; the caller's `TextureUsage` decides
//! (Color = sRGB, Data = linear). A DXGI `_SRGB` code is accepted like its UNORM twin.

use super::{Error, Result, Texture, TextureFormat, TextureUsage};
use std::path::Path;

pub mod bc7;

/// Largest width or height accepted: the Vulkan limit most devices report for 2D images.
pub const MAX_DIMENSION: u32 = 16384;

const MAGIC: &[u8; 4] = b"DDS ";
const HEADER_SIZE: u32 = 124;
/// Magic plus header.
const DATA_OFFSET: usize = 4 + HEADER_SIZE as usize;
const DX10_HEADER_SIZE: usize = 20;

const DDSD_DEPTH: u32 = 0x80_0000;
const DDPF_ALPHAPIXELS: u32 = 0x1;
const DDPF_FOURCC: u32 = 0x4;
const DDPF_RGB: u32 = 0x40;
const DDSCAPS2_CUBEMAP: u32 = 0x200;
const DDSCAPS2_VOLUME: u32 = 0x20_0000;
const D3D10_RESOURCE_DIMENSION_TEXTURE2D: u32 = 3;
const D3D10_RESOURCE_MISC_TEXTURECUBE: u32 = 0x4;

/// How the stored texels become a `Texture`'s bytes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Layout {
    /// Stored as the target format (BC blocks or RGBA8).
    Direct(TextureFormat),
    /// 32-bit B, G, R, A bytes, swizzled to RGBA8 on load.
    Bgra,
    /// 32-bit texels whose fourth byte is not alpha: forced to 255 (`bgr` says R and B swap).
    NoAlpha { bgr: bool },
}

fn invalid(path: &Path, msg: String) -> Error {
    Error::Invalid { path: path.to_path_buf(), msg }
}

fn u32_at(bytes: &[u8], offset: usize) -> u32 {
    let mut b = [0u8; 4];
    if let Some(s) = bytes.get(offset..offset + 4) {
        b.copy_from_slice(s);
    }
    u32::from_le_bytes(b)
}

/// Reads a DDS file.
pub fn load_dds(path: &Path, usage: TextureUsage) -> Result<Texture> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    parse_dds(&bytes, path, usage)
}

/// Parses DDS bytes; `path` only names the file in errors and gives the texture its name.
pub fn parse_dds(bytes: &[u8], path: &Path, usage: TextureUsage) -> Result<Texture> {
    if bytes.len() < DATA_OFFSET {
        return Err(invalid(
            path,
            format!("file is {} bytes, shorter than the {DATA_OFFSET}-byte DDS header", bytes.len()),
        ));
    }
    if &bytes[0..4] != MAGIC {
        return Err(invalid(path, format!("not a DDS file: magic {:02x?}, expected \"DDS \"", &bytes[0..4])));
    }
    let header_size = u32_at(bytes, 4);
    if header_size != HEADER_SIZE {
        return Err(invalid(path, format!("DDS header size {header_size}, expected {HEADER_SIZE}")));
    }
    let flags = u32_at(bytes, 8);
    let height = u32_at(bytes, 12);
    let width = u32_at(bytes, 16);
    let depth = u32_at(bytes, 24);
    let mip_count = u32_at(bytes, 28).max(1);
    let pf_flags = u32_at(bytes, 80);
    let four_cc = u32_at(bytes, 84);
    let caps2 = u32_at(bytes, 112);

    if caps2 & DDSCAPS2_CUBEMAP != 0 {
        return Err(invalid(path, "cube maps are not supported (only 2D textures)".into()));
    }
    if caps2 & DDSCAPS2_VOLUME != 0 || (flags & DDSD_DEPTH != 0 && depth > 1) {
        return Err(invalid(path, format!("volume textures (depth {depth}) are not supported (only 2D textures)")));
    }

    let mut data_offset = DATA_OFFSET;
    let layout = if pf_flags & DDPF_FOURCC != 0 {
        match &four_cc.to_le_bytes() {
            b"DXT1" => Layout::Direct(TextureFormat::Bc1),
            b"DXT5" => Layout::Direct(TextureFormat::Bc3),
            b"ATI2" | b"BC5U" => Layout::Direct(TextureFormat::Bc5),
            b"DX10" => {
                data_offset += DX10_HEADER_SIZE;
                dx10_layout(bytes, path)?
            }
            _ => return Err(invalid(path, format!("unsupported FourCC {}", four_cc_name(four_cc)))),
        }
    } else if pf_flags & DDPF_RGB != 0 {
        mask_layout(bytes, pf_flags, path)?
    } else {
        return Err(invalid(path, format!("unsupported pixel format (flags {pf_flags:#x}: neither FourCC nor RGB)")));
    };

    for (name, v) in [("width", width), ("height", height)] {
        if v == 0 || v > MAX_DIMENSION {
            return Err(invalid(path, format!("{name} {v} is outside 1..={MAX_DIMENSION}")));
        }
    }
    let full_chain = 32 - width.max(height).leading_zeros();
    if mip_count > full_chain {
        return Err(invalid(path, format!("{mip_count} mip levels, but {width}×{height} has at most {full_chain}")));
    }

    let format = match layout {
        Layout::Direct(f) => f,
        Layout::Bgra | Layout::NoAlpha { .. } => TextureFormat::Rgba8,
    };
    let sizes: Vec<u64> =
        (0..mip_count).map(|i| level_bytes(format, level_dim(width, i), level_dim(height, i))).collect();
    let needed: u64 = sizes.iter().sum();
    let available = (bytes.len() - data_offset.min(bytes.len())) as u64;
    if available < needed {
        return Err(invalid(
            path,
            format!(
                "file holds {available} bytes of texel data, but {width}×{height} {format:?} with {mip_count} mip levels needs {needed} (file should be {} bytes, is {})",
                needed + data_offset as u64,
                bytes.len()
            ),
        ));
    }

    let mut levels = Vec::with_capacity(sizes.len());
    let mut offset = data_offset;
    for size in sizes {
        // `size` fits: the sum was checked against the slice length above.
        let end = offset + size as usize;
        let src = bytes.get(offset..end).ok_or_else(|| invalid(path, "texel data out of range".into()))?;
        levels.push(convert_texels(src, layout));
        offset = end;
    }
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    Ok(Texture { name, width, height, format, usage, levels, mips_generated: false, source_hash: None })
}

fn level_dim(size: u32, level: u32) -> u32 {
    size.checked_shr(level).unwrap_or(0).max(1)
}

/// Bytes of one level, in u64 so that no header value can overflow it.
fn level_bytes(format: TextureFormat, w: u32, h: u32) -> u64 {
    let blocks = |n: u32| n.div_ceil(4).max(1) as u64;
    match format {
        TextureFormat::Rgba8 => w as u64 * h as u64 * 4,
        TextureFormat::Bc1 => blocks(w) * blocks(h) * 8,
        TextureFormat::Bc3 | TextureFormat::Bc5 | TextureFormat::Bc7 => blocks(w) * blocks(h) * 16,
    }
}

fn convert_texels(src: &[u8], layout: Layout) -> Vec<u8> {
    let mut v = src.to_vec();
    match layout {
        Layout::Direct(_) => {}
        Layout::Bgra => v.chunks_exact_mut(4).for_each(|t| t.swap(0, 2)),
        Layout::NoAlpha { bgr } => v.chunks_exact_mut(4).for_each(|t| {
            if bgr {
                t.swap(0, 2);
            }
            t[3] = 255;
        }),
    }
    v
}

fn four_cc_name(code: u32) -> String {
    let b = code.to_le_bytes();
    if b.iter().all(|c| c.is_ascii_graphic() || *c == b' ') {
        format!("'{}' ({code:#010x})", String::from_utf8_lossy(&b))
    } else {
        format!("{code:#010x} (a D3DFORMAT number: {code})")
    }
}

fn dx10_layout(bytes: &[u8], path: &Path) -> Result<Layout> {
    if bytes.len() < DATA_OFFSET + DX10_HEADER_SIZE {
        return Err(invalid(path, format!("file is {} bytes, too short for the DX10 extension header", bytes.len())));
    }
    let dxgi = u32_at(bytes, DATA_OFFSET);
    let dimension = u32_at(bytes, DATA_OFFSET + 4);
    let misc = u32_at(bytes, DATA_OFFSET + 8);
    let array_size = u32_at(bytes, DATA_OFFSET + 12);
    if dimension != D3D10_RESOURCE_DIMENSION_TEXTURE2D {
        let what = match dimension {
            2 => "1D",
            4 => "3D",
            _ => "unknown",
        };
        return Err(invalid(
            path,
            format!("resource dimension {dimension} ({what}) is not supported (only 2D textures)"),
        ));
    }
    if misc & D3D10_RESOURCE_MISC_TEXTURECUBE != 0 {
        return Err(invalid(path, "cube maps are not supported (only 2D textures)".into()));
    }
    if array_size != 1 {
        return Err(invalid(
            path,
            format!("texture arrays (array size {array_size}) are not supported (only single 2D textures)"),
        ));
    }
    Ok(match dxgi {
        70..=72 => Layout::Direct(TextureFormat::Bc1),
        76..=78 => Layout::Direct(TextureFormat::Bc3),
        82 | 83 => Layout::Direct(TextureFormat::Bc5),
        97..=99 => Layout::Direct(TextureFormat::Bc7),
        27..=29 => Layout::Direct(TextureFormat::Rgba8),
        87 | 90 | 91 => Layout::Bgra,
        88 | 92 | 93 => Layout::NoAlpha { bgr: true },
        _ => return Err(invalid(path, format!("unsupported DXGI format {dxgi}{}", dxgi_name(dxgi)))),
    })
}

/// Names of DXGI formats a user is likely to meet, for error messages.
fn dxgi_name(code: u32) -> &'static str {
    match code {
        2 => " (R32G32B32A32_FLOAT)",
        10 => " (R16G16B16A16_FLOAT)",
        24 => " (R10G10B10A2_UNORM)",
        61 => " (R8_UNORM)",
        73..=75 => " (BC2)",
        79..=81 => " (BC4)",
        84 => " (BC5_SNORM)",
        94..=96 => " (BC6H)",
        _ => "",
    }
}

fn mask_layout(bytes: &[u8], pf_flags: u32, path: &Path) -> Result<Layout> {
    let bit_count = u32_at(bytes, 88);
    let masks = [u32_at(bytes, 92), u32_at(bytes, 96), u32_at(bytes, 100), u32_at(bytes, 104)];
    let has_alpha = pf_flags & DDPF_ALPHAPIXELS != 0 && masks[3] == 0xff00_0000;
    match (bit_count, [masks[0], masks[1], masks[2]]) {
        (32, [0xff, 0xff00, 0xff_0000]) if has_alpha => Ok(Layout::Direct(TextureFormat::Rgba8)),
        (32, [0xff, 0xff00, 0xff_0000]) => Ok(Layout::NoAlpha { bgr: false }),
        (32, [0xff_0000, 0xff00, 0xff]) if has_alpha => Ok(Layout::Bgra),
        (32, [0xff_0000, 0xff00, 0xff]) => Ok(Layout::NoAlpha { bgr: true }),
        _ => Err(invalid(
            path,
            format!(
                "unsupported uncompressed layout: {bit_count} bits, masks R {:#x} G {:#x} B {:#x} A {:#x} (only 32-bit RGBA/BGRA)",
                masks[0], masks[1], masks[2], masks[3]
            ),
        )),
    }
}

/// Expands BC1/BC3/BC5/BC7 textures to RGBA8, every level; RGBA8 input is returned as is.
/// BC5 becomes (R, G, 0, 255), as a GPU samples it.
pub fn decode_to_rgba8(tex: &Texture) -> Result<Texture> {
    let mut levels = Vec::with_capacity(tex.levels.len());
    for (i, level) in tex.levels.iter().enumerate() {
        let (w, h) = (level_dim(tex.width, i as u32), level_dim(tex.height, i as u32));
        let expected = level_bytes(tex.format, w, h);
        if level.len() as u64 != expected {
            let msg =
                format!("mip level {i} ({w}×{h} {:?}) holds {} bytes, expected {expected}", tex.format, level.len());
            return Err(Error::Invalid { path: tex.name.clone().into(), msg });
        }
        levels.push(match tex.format {
            TextureFormat::Rgba8 => level.clone(),
            f => decode_level(f, level, w as usize, h as usize),
        });
    }
    Ok(Texture { format: TextureFormat::Rgba8, levels, ..tex.clone() })
}

fn decode_level(format: TextureFormat, data: &[u8], w: usize, h: usize) -> Vec<u8> {
    let block_bytes = if format == TextureFormat::Bc1 { 8 } else { 16 };
    let blocks_x = w.div_ceil(4);
    let mut out = vec![0u8; w * h * 4];
    for (b, block) in data.chunks_exact(block_bytes).enumerate() {
        let texels = decode_block(format, block);
        let (bx, by) = (b % blocks_x * 4, b / blocks_x * 4);
        for (t, rgba) in texels.iter().enumerate() {
            let (x, y) = (bx + t % 4, by + t / 4);
            if x < w && y < h {
                let o = (y * w + x) * 4;
                if let Some(dst) = out.get_mut(o..o + 4) {
                    dst.copy_from_slice(rgba);
                }
            }
        }
    }
    out
}

/// Decodes one block (8 bytes for BC1, 16 otherwise) to 16 RGBA8 texels, row-major.
pub fn decode_block(format: TextureFormat, block: &[u8]) -> [[u8; 4]; 16] {
    let mut b = [0u8; 16];
    let n = block.len().min(16);
    b[..n].copy_from_slice(&block[..n]);
    match format {
        TextureFormat::Bc1 => decode_bc1(&b[0..8], false),
        TextureFormat::Bc3 => {
            let mut texels = decode_bc1(&b[8..16], true);
            let alpha = decode_bc4(&b[0..8]);
            texels.iter_mut().zip(alpha).for_each(|(t, a)| t[3] = a);
            texels
        }
        TextureFormat::Bc5 => {
            let (r, g) = (decode_bc4(&b[0..8]), decode_bc4(&b[8..16]));
            std::array::from_fn(|i| [r[i], g[i], 0, 255])
        }
        TextureFormat::Bc7 => bc7::decode_block(&b),
        TextureFormat::Rgba8 => {
            std::array::from_fn(|i| [b[i % 4 * 4], b[i % 4 * 4 + 1], b[i % 4 * 4 + 2], b[i % 4 * 4 + 3]])
        }
    }
}

fn rgb565(c: u16) -> [u32; 3] {
    let (r, g, b) = ((c >> 11) as u32 & 31, (c >> 5) as u32 & 63, c as u32 & 31);
    [(r << 3) | (r >> 2), (g << 2) | (g >> 4), (b << 3) | (b >> 2)]
}

/// BC1 colour block. BC2/BC3 colour blocks always use the four-colour mode
/// (`four_colour_only`); plain BC1 switches to three colours plus transparent black
/// when the first endpoint is not greater than the second.
fn decode_bc1(b: &[u8], four_colour_only: bool) -> [[u8; 4]; 16] {
    let c0 = u16::from_le_bytes([b[0], b[1]]);
    let c1 = u16::from_le_bytes([b[2], b[3]]);
    let (e0, e1) = (rgb565(c0), rgb565(c1));
    let mix = |f: &dyn Fn(u32, u32) -> u32| -> [u8; 4] {
        [f(e0[0], e1[0]) as u8, f(e0[1], e1[1]) as u8, f(e0[2], e1[2]) as u8, 255]
    };
    let palette = if c0 > c1 || four_colour_only {
        [mix(&|a, _| a), mix(&|_, b| b), mix(&|a, b| (2 * a + b + 1) / 3), mix(&|a, b| (a + 2 * b + 1) / 3)]
    } else {
        [mix(&|a, _| a), mix(&|_, b| b), mix(&|a, b| (a + b).div_ceil(2)), [0, 0, 0, 0]]
    };
    let indices = u32::from_le_bytes([b[4], b[5], b[6], b[7]]);
    std::array::from_fn(|i| palette[(indices >> (2 * i)) as usize & 3])
}

/// BC4 single channel (BC3 alpha, each BC5 channel).
fn decode_bc4(b: &[u8]) -> [u8; 16] {
    let (a0, a1) = (b[0] as u32, b[1] as u32);
    let mut palette = [a0, a1, 0, 0, 0, 0, 0, 0];
    if a0 > a1 {
        for (k, p) in palette.iter_mut().enumerate().skip(2) {
            let k = k as u32;
            *p = ((8 - k) * a0 + (k - 1) * a1 + 3) / 7;
        }
    } else {
        for (k, p) in palette.iter_mut().enumerate().take(6).skip(2) {
            let k = k as u32;
            *p = ((6 - k) * a0 + (k - 1) * a1 + 2) / 5;
        }
        palette[7] = 255;
    }
    let mut bits = 0u64;
    for (i, byte) in b[2..8].iter().enumerate() {
        bits |= (*byte as u64) << (8 * i);
    }
    std::array::from_fn(|i| palette[(bits >> (3 * i)) as usize & 7] as u8)
}

#[cfg(test)]
pub(crate) mod tests;
