use super::*;
use std::path::PathBuf;

/// The book's assets, or None after the skip was reported (the caller returns).
pub(crate) fn book_assets(test: &str) -> Option<PathBuf> {
    crate::testdata::book_assets_or_skip(test)
}

/// A DDS file: `pf` is (flags, FourCC, bit count, masks), `dx10` the extension header's
/// (format, dimension, misc, array size).
pub(crate) fn dds_file(
    w: u32,
    h: u32,
    mips: u32,
    pf: (u32, &[u8; 4], u32, [u32; 4]),
    dx10: Option<[u32; 4]>,
    data: &[u8],
) -> Vec<u8> {
    let mut f = Vec::new();
    let mut put = |v: u32| f.extend_from_slice(&v.to_le_bytes());
    put(u32::from_le_bytes(*b"DDS "));
    put(124);
    put(0x000A_1007);
    put(h);
    put(w);
    put(0); // pitch or linear size
    put(0); // depth
    put(mips);
    (0..11).for_each(|_| put(0));
    put(32);
    put(pf.0);
    put(u32::from_le_bytes(*pf.1));
    put(pf.2);
    pf.3.iter().for_each(|&m| put(m));
    put(0x1000); // caps: texture
    (0..4).for_each(|_| put(0));
    if let Some(x) = dx10 {
        x.iter().for_each(|&v| put(v));
        put(0);
    }
    f.extend_from_slice(data);
    f
}

pub(crate) fn fourcc_file(code: &[u8; 4], w: u32, h: u32, mips: u32, data: &[u8]) -> Vec<u8> {
    dds_file(w, h, mips, (DDPF_FOURCC, code, 0, [0; 4]), None, data)
}

pub(crate) fn dx10_file(dxgi: u32, w: u32, h: u32, mips: u32, data: &[u8]) -> Vec<u8> {
    dds_file(w, h, mips, (DDPF_FOURCC, b"DX10", 0, [0; 4]), Some([dxgi, 3, 0, 1]), data)
}

fn p() -> &'static Path {
    Path::new("t.dds")
}

fn err(bytes: &[u8]) -> String {
    match parse_dds(bytes, p(), TextureUsage::Color) {
        Err(Error::Invalid { msg, .. }) => msg,
        other => panic!("expected Invalid, got {other:?}"),
    }
}

#[test]
fn book_textures_parse_with_all_levels() {
    let Some(dir) = book_assets("book_textures_parse_with_all_levels") else { return };
    let expect = [
        ("Old_lantern_UV_Diffuse.DDS", 512, TextureFormat::Bc3, 10),
        ("Old_lantern_UV_Normal.DDS", 512, TextureFormat::Bc3, 10),
        ("Old_lantern_UV_SPecular.DDS", 512, TextureFormat::Bc7, 10),
        ("Shield_albedo.DDS", 1024, TextureFormat::Bc3, 11),
        ("Doomsday_S.DDS", 1024, TextureFormat::Bc7, 11),
        ("bg/Caves_water.DDS", 256, TextureFormat::Bc3, 9),
        ("bg/teapot.DDS", 4, TextureFormat::Bc3, 3),
        ("preset/NullAlbedoMap.DDS", 4, TextureFormat::Bc1, 1),
        ("preset/NullNormalMap.DDS", 4, TextureFormat::Bc3, 1),
    ];
    for (name, size, format, mips) in expect {
        let t = load_dds(&dir.join(name), TextureUsage::Data).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((t.width, t.height, t.format, t.levels.len()), (size, size, format, mips), "{name}");
        for (i, l) in t.levels.iter().enumerate() {
            assert_eq!(l.len(), format.level_size((size >> i).max(1), (size >> i).max(1)), "{name} level {i}");
        }
    }
    let white =
        decode_to_rgba8(&load_dds(&dir.join("preset/NullAlbedoMap.DDS"), TextureUsage::Color).unwrap()).unwrap();
    assert!(white.levels[0].chunks(4).all(|t| t[0] > 225 && t[3] == 255), "{:?}", &white.levels[0][..8]);
    let flat = decode_to_rgba8(&load_dds(&dir.join("preset/NullNormalMap.DDS"), TextureUsage::Data).unwrap()).unwrap();
    for t in flat.levels[0].chunks(4) {
        // (0.5, 0.5, 1) at BC1's 5:6:5 precision: 0x841F is (132, 130, 255).
        assert_eq!(t, [132, 130, 255, 255]);
    }
}

/// 64-bit FNV-1a of a byte string (the reference hashes below were computed the same way).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

/// The book's BC7 textures against another decoder: BC7 decoding is bit-exact by the
/// format's definition (6-bit weights, `((64 - w) a + w b + 32) >> 6`), so the top level
/// must equal Pillow 12.3's DDS decoder byte for byte. The hashes are FNV-1a over
/// Pillow's RGBA8 rows (`Image.open(p).convert("RGBA").tobytes()`), computed once and
/// written here; a few texels from the same decode make a mismatch readable.
#[test]
fn book_bc7_textures_match_an_independent_decoder() {
    let Some(dir) = book_assets("book_bc7_textures_match_an_independent_decoder") else { return };
    let cases: [(&str, u32, u64, &[((u32, u32), [u8; 4])]); 2] = [
        (
            "Old_lantern_UV_SPecular.DDS",
            512,
            0xd484_2ca1_70d3_c0c6,
            &[((0, 0), [255, 255, 255, 8]), ((100, 37), [255, 255, 255, 19]), ((255, 255), [255, 255, 255, 33]), ((300, 400), [255, 255, 255, 24])],
        ),
        ("Doomsday_S.DDS", 1024, 0x37c4_9afc_9e58_5bf8, &[]),
    ];
    for (name, size, hash, texels) in cases {
        let t = load_dds(&dir.join(name), TextureUsage::Data).unwrap();
        assert_eq!(t.format, TextureFormat::Bc7, "{name}");
        let rgba = decode_to_rgba8(&t).unwrap();
        let top = &rgba.levels[0];
        assert_eq!(top.len(), (size * size * 4) as usize, "{name}");
        for &((x, y), want) in texels {
            let i = ((y * size + x) * 4) as usize;
            assert_eq!(top[i..i + 4], want, "{name} texel ({x}, {y})");
        }
        assert_eq!(fnv1a(top), hash, "{name}: the decoded top level differs from Pillow's");
        // Every level has its size (the chain down to 1x1).
        for (i, l) in rgba.levels.iter().enumerate() {
            let s = (size >> i).max(1) as usize;
            assert_eq!(l.len(), s * s * 4, "{name} level {i}");
        }
    }
}

#[test]
fn bc1_four_and_three_colour_modes() {
    // Red 0xF800, blue 0x001F; texels 0..3 use indices 0, 1, 2, 3.
    let block = [0x00, 0xF8, 0x1F, 0x00, 0b1110_0100, 0, 0, 0];
    let t = decode_block(TextureFormat::Bc1, &block);
    assert_eq!(&t[..4], &[[255, 0, 0, 255], [0, 0, 255, 255], [170, 0, 85, 255], [85, 0, 170, 255]]);
    // Swapped endpoints (c0 <= c1): midpoint and transparent black.
    let block = [0x1F, 0x00, 0x00, 0xF8, 0b1110_0100, 0, 0, 0];
    let t = decode_block(TextureFormat::Bc1, &block);
    assert_eq!(&t[..4], &[[0, 0, 255, 255], [255, 0, 0, 255], [128, 0, 128, 255], [0, 0, 0, 0]]);
    // BC3 ignores the ordering: always four colours.
    let mut bc3 = [255u8, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0];
    bc3[8..16].copy_from_slice(&block);
    assert_eq!(decode_block(TextureFormat::Bc3, &bc3)[3], [170, 0, 85, 255]);
}

#[test]
fn bc4_eight_and_six_value_modes() {
    // Indices of texels 0..7: 0,1,2,3,4,5,6,7 (3 bits each, LSB first).
    let idx: u64 = (0..8).map(|i| (i as u64) << (3 * i)).sum();
    let mut block = [255u8, 0, 0, 0, 0, 0, 0, 0];
    block[2..8].copy_from_slice(&idx.to_le_bytes()[..6]);
    // a_k = ((8-k) a0 + (k-1) a1 + 3) / 7: 219, 182, 146, 109, 73, 36.
    let t = decode_block(TextureFormat::Bc5, &[block, [0; 8]].concat());
    let r: Vec<u8> = t[..8].iter().map(|t| t[0]).collect();
    assert_eq!(r, [255, 0, 219, 182, 146, 109, 73, 36]);
    assert!(t.iter().all(|t| t[1] == 0 && t[2] == 0 && t[3] == 255));
    block[0] = 0;
    block[1] = 255;
    // a_k = ((6-k) a0 + (k-1) a1 + 2) / 5: 51, 102, 153, 204, then 0 and 255.
    let t = decode_block(TextureFormat::Bc3, &[block, [0; 8]].concat());
    let a: Vec<u8> = t[..8].iter().map(|t| t[3]).collect();
    assert_eq!(a, [0, 255, 51, 102, 153, 204, 0, 255]);
}

#[test]
fn decode_crops_partial_blocks_on_every_level() {
    // 5×3 BC1, 3 levels (5×3, 2×1, 1×1): 2×1 blocks, then 1, then 1.
    let red = [0x00, 0xF8, 0x00, 0xF8, 0, 0, 0, 0];
    let data: Vec<u8> = std::iter::repeat_n(red, 4).flatten().collect();
    let t = parse_dds(&fourcc_file(b"DXT1", 5, 3, 3, &data), p(), TextureUsage::Color).unwrap();
    let d = decode_to_rgba8(&t).unwrap();
    assert_eq!(d.levels.iter().map(Vec::len).collect::<Vec<_>>(), [5 * 3 * 4, 2 * 4, 4]);
    assert!(d.levels.iter().all(|l| l.chunks(4).all(|t| t == [255, 0, 0, 255])));
    let mut broken = t.clone();
    broken.levels[1].pop();
    assert!(decode_to_rgba8(&broken).is_err());
}

#[test]
fn uncompressed_layouts_by_masks_and_dxgi() {
    let px = [10u8, 20, 30, 40];
    let rgba =
        dds_file(1, 1, 1, (DDPF_RGB | DDPF_ALPHAPIXELS, &[0; 4], 32, [0xff, 0xff00, 0xff0000, 0xff000000]), None, &px);
    assert_eq!(parse_dds(&rgba, p(), TextureUsage::Color).unwrap().levels[0], [10, 20, 30, 40]);
    let bgra =
        dds_file(1, 1, 1, (DDPF_RGB | DDPF_ALPHAPIXELS, &[0; 4], 32, [0xff0000, 0xff00, 0xff, 0xff000000]), None, &px);
    assert_eq!(parse_dds(&bgra, p(), TextureUsage::Color).unwrap().levels[0], [30, 20, 10, 40]);
    let bgrx = dds_file(1, 1, 1, (DDPF_RGB, &[0; 4], 32, [0xff0000, 0xff00, 0xff, 0]), None, &px);
    assert_eq!(parse_dds(&bgrx, p(), TextureUsage::Color).unwrap().levels[0], [30, 20, 10, 255]);
    assert_eq!(parse_dds(&dx10_file(87, 1, 1, 1, &px), p(), TextureUsage::Color).unwrap().levels[0], [30, 20, 10, 40]);
    assert_eq!(parse_dds(&dx10_file(29, 1, 1, 1, &px), p(), TextureUsage::Color).unwrap().levels[0], [10, 20, 30, 40]);
    let rgb24 = dds_file(1, 1, 1, (DDPF_RGB, &[0; 4], 24, [0xff0000, 0xff00, 0xff, 0]), None, &px);
    assert!(err(&rgb24).contains("24 bits"));
}

#[test]
fn mip_count_zero_means_one_and_dx10_formats_map() {
    let t = parse_dds(&fourcc_file(b"DXT5", 8, 8, 0, &[0; 64]), p(), TextureUsage::Color).unwrap();
    assert_eq!(t.levels.len(), 1);
    for (code, f) in [
        (71, TextureFormat::Bc1),
        (72, TextureFormat::Bc1),
        (77, TextureFormat::Bc3),
        (83, TextureFormat::Bc5),
        (98, TextureFormat::Bc7),
        (99, TextureFormat::Bc7),
    ] {
        let t = parse_dds(&dx10_file(code, 4, 4, 1, &[0; 16]), p(), TextureUsage::Data).unwrap();
        assert_eq!(t.format, f, "DXGI {code}");
    }
    assert_eq!(
        parse_dds(&fourcc_file(b"ATI2", 4, 4, 1, &[0; 16]), p(), TextureUsage::Data).unwrap().format,
        TextureFormat::Bc5
    );
    assert_eq!(
        parse_dds(&fourcc_file(b"BC5U", 4, 4, 1, &[0; 16]), p(), TextureUsage::Data).unwrap().format,
        TextureFormat::Bc5
    );
}

#[test]
fn malformed_headers_name_the_problem() {
    let good = fourcc_file(b"DXT5", 8, 8, 2, &[0; 80]);
    assert!(parse_dds(&good, p(), TextureUsage::Color).is_ok());
    assert!(err(&good[..100]).contains("shorter than the 128-byte DDS header"));
    let mut bad = good.clone();
    bad[0] = b'X';
    assert!(err(&bad).contains("magic"));
    let mut bad = good.clone();
    bad[4] = 100;
    assert!(err(&bad).contains("header size 100, expected 124"));
    let m = err(&good[..good.len() - 1]);
    assert!(m.contains("holds 79 bytes") && m.contains("needs 80"), "{m}");
    assert!(err(&fourcc_file(b"DXT5", 0, 8, 1, &[0; 64])).contains("width 0"));
    assert!(err(&fourcc_file(b"DXT5", 8, 20000, 1, &[0; 64])).contains("height 20000"));
    assert!(err(&fourcc_file(b"DXT5", 8, 8, 5, &[0; 200])).contains("5 mip levels, but 8×8 has at most 4"));
    assert!(err(&fourcc_file(b"DXT3", 4, 4, 1, &[0; 16])).contains("FourCC 'DXT3'"));
    assert!(err(&fourcc_file(&[113, 0, 0, 0], 4, 4, 1, &[0; 16])).contains("0x00000071"));
    assert!(err(&dx10_file(10, 4, 4, 1, &[0; 128])).contains("DXGI format 10 (R16G16B16A16_FLOAT)"));
    let cube = dds_file(4, 4, 1, (DDPF_FOURCC, b"DX10", 0, [0; 4]), Some([98, 3, 4, 1]), &[0; 96]);
    assert!(err(&cube).contains("cube maps are not supported"));
    let array = dds_file(4, 4, 1, (DDPF_FOURCC, b"DX10", 0, [0; 4]), Some([98, 3, 0, 6]), &[0; 96]);
    assert!(err(&array).contains("array size 6"));
    let volume = dds_file(4, 4, 1, (DDPF_FOURCC, b"DX10", 0, [0; 4]), Some([98, 4, 0, 1]), &[0; 96]);
    assert!(err(&volume).contains("(3D) is not supported"));
    let mut legacy_cube = good.clone();
    legacy_cube[112..116].copy_from_slice(&0xFE00u32.to_le_bytes());
    assert!(err(&legacy_cube).contains("cube maps"));
    assert!(err(&dx10_file(98, 4, 4, 1, &[])[..140]).contains("DX10 extension header"));
}

#[test]
fn read_failures_are_io_errors() {
    match load_dds(Path::new("/nonexistent/x.dds"), TextureUsage::Color) {
        Err(Error::Io { path, .. }) => assert_eq!(path, Path::new("/nonexistent/x.dds")),
        other => panic!("{other:?}"),
    }
}
