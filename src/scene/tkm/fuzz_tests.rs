//! Deterministic fuzzing of `parse_tkm` (+ `build_meshes`) and `parse_dds`
//! (+ `decode_to_rgba8`): every input must give `Ok` or `Err`, never a panic.
//! 5,000 inputs each in the normal run; 100,000 each with
//! `cargo test --release -- --ignored`.

use super::super::dds::{
    self,
    tests::{book_assets, dds_file, dx10_file, fourcc_file},
};
use super::tests::{book_quad, tkm_file, PartSpec};
use super::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The project's stream (crate::rng), with the shapes of input the fuzzers draw.
struct Rng(crate::rng::XorShift64Star);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0.next_u64()
    }
    fn below(&mut self, n: usize) -> usize {
        self.0.below(n)
    }
    fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next() as u8).collect()
    }
    fn up_to_bytes(&mut self, max: usize) -> Vec<u8> {
        let n = self.below(max);
        self.bytes(n)
    }
    /// Values that make counts and sizes interesting.
    fn nasty_u32(&mut self) -> u32 {
        const V: [u32; 10] = [0, 1, 2, 3, 4, 0xFF, 0xFFFF, 0x7FFF_FFFF, 0x8000_0000, 0xFFFF_FFFF];
        if self.below(3) == 0 {
            self.next() as u32
        } else {
            V[self.below(V.len())]
        }
    }
}

/// Applies one to three mutations: truncation, bit flips, an overwritten u32, a
/// duplicated or deleted span.
fn mutate(rng: &mut Rng, mut b: Vec<u8>) -> Vec<u8> {
    for _ in 0..1 + rng.below(3) {
        match rng.below(5) {
            0 => b.truncate(rng.below(b.len() + 1)),
            1 => {
                for _ in 0..1 + rng.below(8) {
                    if !b.is_empty() {
                        let i = rng.below(b.len());
                        b[i] ^= 1 << rng.below(8);
                    }
                }
            }
            2 if b.len() >= 4 => {
                let i = rng.below(b.len() - 3);
                b[i..i + 4].copy_from_slice(&rng.nasty_u32().to_le_bytes());
            }
            3 if !b.is_empty() => {
                let (i, n) = (rng.below(b.len()), rng.below(64));
                let span: Vec<u8> = b[i..(i + n).min(b.len())].to_vec();
                b.splice(i..i, span);
            }
            _ if !b.is_empty() => {
                let (i, n) = (rng.below(b.len()), rng.below(64));
                b.drain(i..(i + n).min(b.len()));
            }
            _ => {}
        }
    }
    b
}

fn random_tkm(rng: &mut Rng) -> Vec<u8> {
    let names = ["", "a.png", "tex/b.tga", "C.DDS"];
    let parts: Vec<PartSpec> = (0..1 + rng.below(3))
        .map(|_| {
            let nv = 3 + rng.below(12);
            let nm = 1 + rng.below(3);
            let coord = |rng: &mut Rng| (rng.below(5) as f32 - 2.0) * if rng.below(8) == 0 { 1e30 } else { 0.5 };
            PartSpec {
                materials: (0..nm).map(|_| std::array::from_fn(|_| names[rng.below(names.len())])).collect(),
                vertices: (0..nv).map(|_| ([coord(rng), coord(rng), coord(rng)], [coord(rng), coord(rng)])).collect(),
                index_size: if rng.below(2) == 0 { 2 } else { 4 },
                triangles: (0..nm)
                    .map(|_| (0..rng.below(6)).map(|_| std::array::from_fn(|_| 1 + rng.below(nv) as u32)).collect())
                    .collect(),
            }
        })
        .collect();
    tkm_file(rng.below(2) == 0, &parts)
}

fn random_dds(rng: &mut Rng) -> Vec<u8> {
    let (w, h) = (1 + rng.below(20) as u32, 1 + rng.below(20) as u32);
    let mips = rng.below(6) as u32;
    let data = rng.up_to_bytes(3000);
    match rng.below(6) {
        0 => fourcc_file([b"DXT1", b"DXT5", b"ATI2", b"BC5U", b"DXT3"][rng.below(5)], w, h, mips, &data),
        1 => dx10_file([71, 72, 77, 78, 83, 98, 99, 28, 29, 87, 88, 10][rng.below(12)], w, h, mips, &data),
        2 => dds_file(w, h, mips, (0x41, &[0; 4], 32, [0xff0000, 0xff00, 0xff, 0xff000000]), None, &data),
        3 => {
            // Valid-looking header, random everything that matters.
            let dx10 = [rng.nasty_u32(), rng.below(6) as u32, rng.nasty_u32() & 7, rng.nasty_u32()];
            dds_file(
                rng.nasty_u32(),
                rng.nasty_u32(),
                rng.nasty_u32(),
                (rng.nasty_u32(), b"DX10", 32, [0; 4]),
                Some(dx10),
                &data,
            )
        }
        _ => {
            // A valid BC7 texture of random blocks: exercises every mode in decode.
            let mut all = Vec::new();
            for i in 0..mips.max(1) {
                let (lw, lh) = ((w >> i).max(1), (h >> i).max(1));
                all.extend(rng.bytes(lw.div_ceil(4) as usize * lh.div_ceil(4) as usize * 16));
            }
            dx10_file(98, w, h, mips.min(32 - w.max(h).leading_zeros()), &all)
        }
    }
}

/// Runs `check` on `count` inputs; panics (failing the test) with the case that panicked,
/// after writing it to a file for a regression test. Returns (ok, err) counts.
fn run(
    name: &str,
    count: usize,
    seed: u64,
    make: &mut dyn FnMut(&mut Rng) -> Vec<u8>,
    check: &dyn Fn(&[u8]) -> bool,
) -> (usize, usize) {
    // KAGAMI_FUZZ_SEED explores other inputs; the default keeps CI deterministic.
    let extra = std::env::var("KAGAMI_FUZZ_SEED").ok().and_then(|s| s.parse::<u64>().ok()).unwrap_or(0);
    let seed = seed ^ extra.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let mut rng = Rng(crate::rng::XorShift64Star::new(seed));
    let (mut ok, mut err) = (0, 0);
    let start = std::time::Instant::now();
    for case in 0..count {
        let input = make(&mut rng);
        match catch_unwind(AssertUnwindSafe(|| check(&input))) {
            Ok(true) => ok += 1,
            Ok(false) => err += 1,
            Err(_) => {
                let file = std::env::temp_dir().join(format!("{name}-crash-{case}.bin"));
                let _ = std::fs::write(&file, &input);
                panic!(
                    "{name}: case {case} (seed {seed}) panicked; input ({} bytes) saved to {}",
                    input.len(),
                    file.display()
                );
            }
        }
    }
    eprintln!("{name}: {count} inputs, {ok} Ok, {err} Err, {:.2} s", start.elapsed().as_secs_f64());
    (ok, err)
}

fn tkm_inputs(count: usize) -> (usize, usize) {
    let lantern = book_assets("fuzz parse_tkm (real-file mutations only)")
        .and_then(|d| std::fs::read(d.join("lantern.tkm")).ok());
    let quad = tkm_file(false, &[book_quad(["a.png", "", "", "", ""], 2)]);
    let mut make = |rng: &mut Rng| match rng.below(20) {
        0 => match &lantern {
            Some(l) => mutate(rng, l.clone()),
            None => mutate(rng, quad.clone()),
        },
        1 | 2 => rng.up_to_bytes(600),
        3 | 4 => {
            // Header and part header with random counts, random tail.
            let mut b = vec![TKM_VERSION, rng.below(2) as u8];
            b.extend_from_slice(&(rng.nasty_u32() as u16).to_le_bytes());
            [rng.nasty_u32(), rng.nasty_u32(), rng.nasty_u32()]
                .iter()
                .for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
            b.extend(rng.up_to_bytes(400));
            b
        }
        5 => random_tkm(rng),
        _ => {
            let base = random_tkm(rng);
            mutate(rng, base)
        }
    };
    let check = |b: &[u8]| match parse_tkm(b, Path::new("fuzz.tkm")) {
        Ok(raw) => {
            let (meshes, _, _) = build_meshes(&raw, "fuzz");
            for m in &meshes {
                assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()));
                assert!(m
                    .vertices
                    .iter()
                    .all(|v| v.normal.is_finite() && v.tangent.is_finite() && v.binormal.is_finite()));
            }
            true
        }
        Err(_) => false,
    };
    run("parse_tkm", count, 0x7EC0_0001, &mut make, &check)
}

fn dds_inputs(count: usize) -> (usize, usize) {
    let real: Vec<Vec<u8>> = book_assets("fuzz parse_dds (real-file mutations only)")
        .map(|d| {
            ["preset/NullAlbedoMap.DDS", "preset/NullNormalMap.DDS", "bg/teapot.DDS", "Old_lantern_UV_SPecular.DDS"]
                .iter()
                .filter_map(|n| std::fs::read(d.join(n)).ok())
                .collect()
        })
        .unwrap_or_default();
    let mut make = |rng: &mut Rng| match rng.below(10) {
        0 if !real.is_empty() => {
            // The big BC7 file is rarer: each decode of it takes milliseconds.
            let i = if rng.below(20) == 0 { rng.below(real.len()) } else { rng.below(real.len().saturating_sub(1)) };
            mutate(rng, real[i].clone())
        }
        1 => rng.up_to_bytes(400),
        2 | 3 => random_dds(rng),
        _ => {
            let base = random_dds(rng);
            mutate(rng, base)
        }
    };
    let check = |b: &[u8]| match dds::parse_dds(b, Path::new("fuzz.dds"), TextureUsage::Color) {
        Ok(t) => {
            let d = dds::decode_to_rgba8(&t).expect("a parsed texture always decodes");
            assert_eq!(d.levels.len(), t.levels.len());
            true
        }
        Err(_) => false,
    };
    run("parse_dds", count, 0xDD5_0002, &mut make, &check)
}

#[test]
fn fuzz_parse_tkm_5k() {
    let (ok, err) = tkm_inputs(5_000);
    assert!(ok > 100 && err > 100, "the generator reaches both outcomes ({ok} Ok, {err} Err)");
}

#[test]
fn fuzz_parse_dds_5k() {
    let (ok, err) = dds_inputs(5_000);
    assert!(ok > 100 && err > 100, "the generator reaches both outcomes ({ok} Ok, {err} Err)");
}

#[test]
#[ignore = "100,000 inputs; run with cargo test --release -- --ignored"]
fn fuzz_parse_tkm_100k() {
    tkm_inputs(100_000);
}

#[test]
#[ignore = "100,000 inputs; run with cargo test --release -- --ignored"]
fn fuzz_parse_dds_100k() {
    dds_inputs(100_000);
}
