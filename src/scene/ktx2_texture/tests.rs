//! KTX2 container checks that need no encoder: bad input is an error, never a panic.

use super::*;

#[test]
fn not_ktx2_and_truncated_headers_are_errors() {
    assert!(decode(b"not a ktx2 file at all", BasisTarget::Bc7).is_err());
    let id = [0xAB, b'K', b'T', b'X', b' ', b'2', b'0', 0xBB, b'\r', b'\n', 0x1A, b'\n'];
    assert!(is_ktx2(&id));
    for n in 0..id.len() {
        assert!(decode(&id[..n], BasisTarget::Rgba8).is_err());
    }
}

const UASTC: &[u8] = include_bytes!("../../../tests/data/ktx2/duck_uastc.ktx2");
const ETC1S: &[u8] = include_bytes!("../../../tests/data/ktx2/duck_etc1s.ktx2");

/// The encoder's files read back as what they are: 512², the full chain of ten levels,
/// sRGB, each level the size of its format.
#[test]
fn the_test_files_decode_to_every_level() {
    for (bytes, payload) in [(UASTC, "UASTC"), (ETC1S, "ETC1S")] {
        for (target, format) in [(BasisTarget::Bc7, TextureFormat::Bc7), (BasisTarget::Rgba8, TextureFormat::Rgba8)] {
            let img = decode(bytes, target).unwrap_or_else(|e| panic!("{payload} as {target:?}: {e}"));
            assert_eq!((img.width, img.height, img.format, img.payload, img.srgb), (512, 512, format, payload, Some(true)));
            assert_eq!(img.levels.len(), 10);
            assert!(!img.mips_generated);
            for (i, l) in img.levels.iter().enumerate() {
                assert_eq!(l.len(), format.level_size(512 >> i, 512 >> i), "{payload} level {i}");
            }
        }
    }
}

/// Every cut of both files (every 7th byte) and a byte flipped every 61 bytes (every 13th, once: 22 s, no failure): an
/// error or an image, never a panic (a caught one would say so in its message).
#[test]
fn cut_and_damaged_files_never_panic() {
    for bytes in [UASTC, ETC1S] {
        for n in (0..bytes.len()).step_by(7) {
            if let Err(e) = decode(&bytes[..n], BasisTarget::Rgba8) {
                assert!(!e.contains("transcoder failed"), "cut at {n}: {e}");
            }
        }
        for at in (0..bytes.len()).step_by(61) {
            let mut b = bytes.to_vec();
            b[at] ^= 0x5a;
            if let Err(e) = decode(&b, BasisTarget::Bc7) {
                assert!(!e.contains("transcoder failed"), "byte {at} flipped: {e}");
            }
        }
    }
}
