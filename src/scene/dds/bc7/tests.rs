//! BC7 tests: the tables' internal consistency, and one hand-built block per mode whose
//! texels are worked out by hand from the specification's formulas:
//! expand(v, n) = v << (8-n) | v >> (2n-8); interp = ((64-w)*e0 + w*e1 + 32) >> 6.

use super::*;

/// Writes fields least significant bit first, the inverse of `Bits`.
struct Writer {
    value: u128,
    pos: u32,
}

impl Writer {
    fn put(&mut self, n: u32, v: u32) {
        assert!(v < (1 << n) || n == 0 && v == 0, "{v} does not fit {n} bits");
        self.value |= (v as u128) << self.pos;
        self.pos += n;
    }
}

/// Endpoint values before p-bits, `ends[subset][end] = [r, g, b, a]`; `pbits` in the
/// order the block stores them; `idx`/`idx2` the primary and secondary index of each texel.
struct Spec {
    mode: usize,
    partition: u32,
    rotation: u32,
    selection: u32,
    ends: Vec<[[u32; 4]; 2]>,
    pbits: Vec<u32>,
    idx: [u32; 16],
    idx2: [u32; 16],
}

fn encode(s: &Spec) -> [u8; 16] {
    let m = &MODES[s.mode];
    let mut w = Writer { value: 0, pos: 0 };
    w.put(s.mode as u32 + 1, 1 << s.mode);
    w.put(m.partition_bits, s.partition);
    w.put(m.rotation_bits, s.rotation);
    w.put(m.index_selection_bits, s.selection);
    for c in 0..4 {
        let width = if c < 3 { m.color_bits } else { m.alpha_bits };
        for subset in &s.ends {
            for end in subset {
                w.put(width, end[c]);
            }
        }
    }
    for &p in &s.pbits {
        w.put(1, p);
    }
    let (_, anchor) = layout(m.subsets, s.partition as usize);
    for (&index, &is_anchor) in s.idx.iter().zip(&anchor) {
        w.put(m.index_bits - is_anchor as u32, index);
    }
    if m.index2_bits > 0 {
        for i in 0..16 {
            w.put(m.index2_bits - (i == 0) as u32, s.idx2[i]);
        }
    }
    assert_eq!(w.pos, 128, "mode {} spec is not 128 bits", s.mode);
    w.value.to_le_bytes()
}

fn spec(mode: usize, ends: Vec<[[u32; 4]; 2]>, pbits: Vec<u32>) -> Spec {
    Spec { mode, partition: 0, rotation: 0, selection: 0, ends, pbits, idx: [0; 16], idx2: [0; 16] }
}

#[test]
fn every_mode_fills_exactly_128_bits() {
    for (i, m) in MODES.iter().enumerate() {
        let ns = m.subsets as u32;
        let channels = 3 * m.color_bits + m.alpha_bits;
        let pbits = if m.endpoint_pbits {
            2 * ns
        } else if m.shared_pbits {
            ns
        } else {
            0
        };
        let indices = 16 * m.index_bits - ns + if m.index2_bits > 0 { 16 * m.index2_bits - 1 } else { 0 };
        let total = i as u32
            + 1
            + m.partition_bits
            + m.rotation_bits
            + m.index_selection_bits
            + 2 * ns * channels
            + pbits
            + indices;
        assert_eq!(total, 128, "mode {i}");
    }
}

#[test]
fn partition_tables_are_consistent() {
    for p in 0..64 {
        let (two, anchor2) = layout(2, p);
        assert_eq!(two[0], 0, "2-subset partition {p}: texel 0 is subset 0");
        assert_eq!(two[ANCHORS2[p] as usize], 1, "2-subset partition {p}: anchor in subset 1");
        assert_eq!(anchor2.iter().filter(|&&a| a).count(), 2);
        let (three, _) = layout(3, p);
        assert_eq!(three[0], 0, "3-subset partition {p}");
        let [a1, a2] = ANCHORS3[p];
        assert_eq!(three[a1 as usize], 1, "3-subset partition {p}: anchor 1");
        assert_eq!(three[a2 as usize], 2, "3-subset partition {p}: anchor 2");
        for s in 0..3 {
            assert!(three.contains(&s), "3-subset partition {p} lacks subset {s}");
        }
        // An anchor is its subset's first texel in all but a few partitions; every texel
        // before it must belong to another subset when it is.
        assert!(two.contains(&1));
    }
    // A few rows checked against the specification's printed table.
    assert_eq!(layout(2, 13).0, [0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1]);
    assert_eq!(layout(2, 34).0, [0, 1, 0, 1, 1, 0, 1, 0, 0, 1, 0, 1, 1, 0, 1, 0]);
    assert_eq!(PARTITIONS3[63], [0, 1, 1, 1, 2, 0, 1, 1, 2, 2, 0, 1, 2, 2, 2, 0]);
}

#[test]
fn reserved_mode_is_transparent_black() {
    assert_eq!(decode_block(&[0; 16]), [[0; 4]; 16]);
    let mut b = [0xFFu8; 16];
    b[0] = 0;
    assert_eq!(decode_block(&b), [[0; 4]; 16]);
}

#[test]
fn mode0_three_subsets_with_endpoint_pbits() {
    // Partition 0: subsets 0,0,1,1 / 0,0,1,1 / 0,2,2,1 / 2,2,2,2; anchors 0, 3, 15.
    let mut s = spec(
        0,
        vec![[[15, 0, 0, 0], [0; 4]], [[0, 15, 0, 0], [0; 4]], [[0, 0, 15, 0], [0; 4]]],
        vec![1, 0, 0, 0, 1, 0],
    );
    s.idx[1] = 7;
    s.idx[4] = 4;
    let t = decode_block(&encode(&s));
    // 4 bits + p-bit 1: R = 11111 -> 255, G = 00001 -> 8.
    assert_eq!(t[0], [255, 8, 8, 255]);
    assert_eq!(t[1], [0, 0, 0, 255]);
    // weight 37: R (27*255 + 32) >> 6 = 108, G (27*8 + 32) >> 6 = 3.
    assert_eq!(t[4], [108, 3, 3, 255]);
    // subset 1, p-bit 0: G = 11110 -> 247.
    assert_eq!(t[2], [0, 247, 0, 255]);
    // subset 2, p-bit 1.
    assert_eq!(t[9], [8, 8, 255, 255]);
}

#[test]
fn mode1_shares_a_pbit_per_subset() {
    // Partition 0: left half subset 0, right half subset 1 (anchor 15).
    let mut s = spec(1, vec![[[63, 0, 32, 0], [0, 63, 0, 0]], [[1, 2, 3, 0], [4, 5, 6, 0]]], vec![1, 0]);
    s.idx[1] = 7;
    s.idx[15] = 3;
    let t = decode_block(&encode(&s));
    // 6 bits + shared p 1 = 7 bits: 63 -> 127 -> 255; 0 -> 1 -> 2; 32 -> 65 -> 131.
    assert_eq!(t[0], [255, 2, 131, 255]);
    assert_eq!(t[1], [2, 255, 2, 255]);
    // subset 1, p 0: 1 -> 2 -> 4, 2 -> 4 -> 8, 3 -> 6 -> 12; idx 0 at texel 2.
    assert_eq!(t[2], [4, 8, 12, 255]);
    // texel 15 (anchor, 2 bits), idx 3 weight 27: e1 = 4->8->16, 5->10->20, 6->12->24;
    // R (37*4 + 27*16 + 32) >> 6 = 9, G (37*8 + 27*20 + 32) >> 6 = 13, B (37*12 + 27*24 + 32) >> 6 = 17.
    assert_eq!(t[15], [9, 13, 17, 255]);
}

#[test]
fn mode2_three_subsets_without_pbits() {
    let mut s = spec(2, vec![[[31, 0, 16, 0], [0; 4]], [[0; 4], [0, 31, 0, 0]], [[0; 4]; 2]], vec![]);
    s.partition = 1; // 0,0,0,1 / 0,0,1,1 / 2,2,1,1 / 2,2,2,1; anchors 0, 3, 8
    s.idx[1] = 2;
    s.idx[3] = 1; // anchor of subset 1: one bit
    let t = decode_block(&encode(&s));
    assert_eq!(t[0], [255, 0, 132, 255]); // 16 -> 10000 -> 132
                                          // weight 43: R (21*255 + 32) >> 6 = 84, B (21*132 + 32) >> 6 = 43.
    assert_eq!(t[1], [84, 0, 43, 255]);
    // weight 21 toward G 255: (21*255 + 32) >> 6 = 84.
    assert_eq!(t[3], [0, 84, 0, 255]);
    assert_eq!(t[8], [0, 0, 0, 255]);
}

#[test]
fn mode3_seven_bit_colour_with_endpoint_pbits() {
    let mut s = spec(3, vec![[[127, 64, 0, 0], [0, 0, 127, 0]], [[1, 1, 1, 0], [1, 1, 1, 0]]], vec![1, 0, 0, 1]);
    s.idx[1] = 3;
    let t = decode_block(&encode(&s));
    assert_eq!(t[0], [255, 129, 1, 255]);
    assert_eq!(t[1], [0, 0, 254, 255]);
    // subset 1 end 0 p 0: 1 -> 2; the block's other subset texel 2 uses it.
    assert_eq!(t[2], [2, 2, 2, 255]);
}

#[test]
fn mode4_rotation_and_index_selection() {
    // Colour 5 bits, alpha 6 bits; primary 2-bit, secondary 3-bit.
    let mut s = spec(4, vec![[[31, 0, 0, 63], [0, 31, 0, 0]]], vec![]);
    s.idx[1] = 3;
    s.idx2[1] = 0;
    s.idx2[2] = 7;
    let t = decode_block(&encode(&s));
    // selection 0: colour from the 2-bit index, alpha from the 3-bit one.
    assert_eq!(t[0], [255, 0, 0, 255]);
    assert_eq!(t[1], [0, 255, 0, 255]);
    assert_eq!(t[2], [255, 0, 0, 0]);
    // selection 1 swaps the roles; rotation 1 then swaps R and A.
    s.selection = 1;
    s.rotation = 1;
    let t = decode_block(&encode(&s));
    assert_eq!(t[1], [0, 0, 0, 255], "colour idx2=0 -> (255,0,0), alpha idx=3 -> 0, then R<->A");
    assert_eq!(t[2], [255, 255, 0, 0], "colour idx2=7 -> (0,255,0), alpha idx=0 -> 255, then R<->A");
}

#[test]
fn mode5_separate_alpha_indices_and_rotation() {
    let mut s = spec(5, vec![[[127, 0, 0, 200], [0, 0, 127, 10]]], vec![]);
    s.rotation = 3;
    s.idx[5] = 2;
    s.idx2[5] = 1;
    let t = decode_block(&encode(&s));
    // R 127 -> 255; alpha 8 bits as is; rotation 3 swaps B and A.
    assert_eq!(t[0], [255, 0, 200, 0]);
    // colour weight 43: R (21*255+32)>>6 = 84, B (43*255+32)>>6 = 171; alpha weight 21: (43*200 + 21*10 + 32)>>6 = 138.
    assert_eq!(t[5], [84, 0, 138, 171]);
}

#[test]
fn mode6_four_bit_indices_with_alpha() {
    let mut s = spec(6, vec![[[127, 0, 64, 127], [0, 0, 0, 0]]], vec![1, 0]);
    s.idx[1] = 15;
    s.idx[2] = 8;
    let t = decode_block(&encode(&s));
    assert_eq!(t[0], [255, 1, 129, 255]);
    assert_eq!(t[1], [0, 0, 0, 0]);
    // weight 34: (30*255 + 32) >> 6 = 120, (30*1 + 32) >> 6 = 0, (30*129 + 32) >> 6 = 60.
    assert_eq!(t[2], [120, 0, 60, 120]);
}

#[test]
fn mode7_two_subsets_with_alpha() {
    let s = spec(7, vec![[[31, 0, 0, 15], [0; 4]], [[0, 0, 31, 31], [0; 4]]], vec![1, 0, 0, 1]);
    let t = decode_block(&encode(&s));
    // 5 bits + p: R 31,1 -> 63 -> 255; A 15,1 -> 31 -> 125.
    assert_eq!(t[0], [255, 4, 4, 125]);
    // texel 2 is subset 1 (partition 0), end 0 has p-bit 0: B, A 31,0 -> 62 -> 251.
    assert_eq!(t[2], [0, 0, 251, 251]);
}
