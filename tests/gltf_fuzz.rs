//! Fuzzes `load_gltf_slice` with mutations of the test scene (`testgen`): truncations,
//! bit flips, byte overwrites, number edits in the JSON text, structured JSON edits
//! repacked into a well-formed GLB, and binary-buffer corruption. Every input must give
//! `Ok` or an `Err`, never a panic. `cargo test --test gltf_fuzz` runs 5,000 inputs;
//! `-- --ignored` runs 100,000 (`KAGAMI_FUZZ_INPUTS` overrides both).

use kagami::scene::gltf::{load_gltf_slice, testgen};
use serde_json::{json, Value};
use std::path::Path;
use std::time::Instant;

/// kagami's stream (kagami::rng).
struct Rng(kagami::rng::XorShift64Star);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0.next_u64()
    }
    fn below(&mut self, n: usize) -> usize {
        self.0.below(n)
    }
}

const NUMBERS: &[&str] = &[
    "0",
    "1",
    "2",
    "3",
    "4",
    "7",
    "-1",
    "255",
    "256",
    "65535",
    "65536",
    "4294967295",
    "4294967296",
    "1e20",
    "0.5",
    "-0.0",
    "1e400",
    "5120",
    "5121",
    "5123",
    "5125",
    "5126",
    "9007199254740993",
    "\"VEC4\"",
    "\"MAT4\"",
    "null",
    "[]",
    "{}",
];

fn interesting(rng: &mut Rng) -> Value {
    serde_json::from_str(NUMBERS[rng.below(NUMBERS.len())]).unwrap_or(json!(0))
}

/// JSON pointers of every value in `v`.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => m.iter().for_each(|(k, c)| pointers(c, format!("{at}/{k}"), out)),
        Value::Array(a) => a.iter().enumerate().for_each(|(i, c)| pointers(c, format!("{at}/{i}"), out)),
        _ => {}
    }
    out.push(at);
}

struct Seeds {
    glb: Vec<u8>,
    embedded: Vec<u8>,
    json: Value,
    bin: Vec<u8>,
    pointers: Vec<String>,
}

fn mutate(rng: &mut Rng, s: &Seeds) -> Vec<u8> {
    match rng.below(8) {
        0 => {
            let src = if rng.below(2) == 0 { &s.glb } else { &s.embedded };
            src[..rng.below(src.len())].to_vec()
        }
        1 | 2 => {
            let mut b = if rng.below(2) == 0 { s.glb.clone() } else { s.embedded.clone() };
            for _ in 0..1 + rng.below(16) {
                let i = rng.below(b.len());
                b[i] ^= 1 << rng.below(8);
            }
            b
        }
        3 => {
            let mut b = s.glb.clone();
            for _ in 0..1 + rng.below(8) {
                let i = rng.below(b.len());
                b[i] = [0, 0xff, 0x7f, 0x80, rng.next() as u8][rng.below(5)];
            }
            b
        }
        4 => {
            // Replace one run of digits in the JSON text by another number.
            let text = String::from_utf8_lossy(&s.embedded[..s.embedded.len().min(8192)]).into_owned();
            let starts: Vec<usize> = text.char_indices().filter(|(_, c)| c.is_ascii_digit()).map(|(i, _)| i).collect();
            let start = starts[rng.below(starts.len())];
            let end = text[start..].find(|c: char| !c.is_ascii_digit()).map_or(text.len(), |e| start + e);
            let mut out = text[..start].to_string() + NUMBERS[rng.below(NUMBERS.len())] + &text[end..];
            out.push_str(&String::from_utf8_lossy(&s.embedded[s.embedded.len().min(8192)..]));
            out.into_bytes()
        }
        5 | 6 => {
            // Structured: well-formed JSON in a well-formed GLB, one to three values edited.
            let mut j = s.json.clone();
            for _ in 0..1 + rng.below(3) {
                let p = &s.pointers[rng.below(s.pointers.len())];
                if let Some(v) = j.pointer_mut(p) {
                    *v = if rng.below(6) == 0 { json!(null) } else { interesting(rng) };
                }
            }
            testgen::glb(&j, &s.bin)
        }
        _ => {
            // Binary buffer corruption: floats to NaN/Inf/huge, indices to large values.
            let mut bin = s.bin.clone();
            for _ in 0..1 + rng.below(6) {
                let at = rng.below(bin.len() / 4) * 4;
                let v = [f32::NAN, f32::INFINITY, -1e38, 0.0, f32::from_bits(0xffff_ffff)][rng.below(5)];
                let bytes = if rng.below(3) == 0 { u32::MAX.to_le_bytes() } else { v.to_le_bytes() };
                bin[at..at + 4].copy_from_slice(&bytes);
            }
            testgen::glb(&s.json, &bin)
        }
    }
}

fn run(inputs: usize, seed: u64) {
    // Every mutated image would be a new entry of the texture cache: none for the fuzzer.
    kagami::scene::texture_cache::set_cache_dir(None);
    let inputs = std::env::var("KAGAMI_FUZZ_INPUTS").ok().and_then(|v| v.parse().ok()).unwrap_or(inputs);
    let (json, bin) = testgen::build(testgen::Form::Glb);
    let mut ptrs = Vec::new();
    pointers(&json, String::new(), &mut ptrs);
    let seeds = Seeds { glb: testgen::glb_bytes(), embedded: testgen::embedded_bytes(), json, bin, pointers: ptrs };
    let mut rng = Rng(kagami::rng::XorShift64Star::new(seed));
    let (mut ok, mut invalid, mut io, mut panics) = (0usize, 0usize, 0usize, Vec::new());
    let start = Instant::now();
    let base = std::env::temp_dir().join("kagami-gltf-fuzz-empty-dir");
    for n in 0..inputs {
        let input = mutate(&mut rng, &seeds);
        match std::panic::catch_unwind(|| load_gltf_slice(&input, &base, Path::new("fuzz.glb"))) {
            Ok(Ok(_)) => ok += 1,
            Ok(Err(kagami::scene::Error::Io { .. })) => io += 1,
            Ok(Err(_)) => invalid += 1,
            Err(_) => {
                let file = std::env::temp_dir().join(format!("kagami-gltf-fuzz-crash-{seed}-{n}.bin"));
                let _ = std::fs::write(&file, &input);
                panics.push(file);
            }
        }
    }
    eprintln!(
        "gltf fuzz: {inputs} inputs in {:.1} s: {ok} loaded, {invalid} rejected as invalid, {io} I/O errors, {} panics",
        start.elapsed().as_secs_f64(),
        panics.len()
    );
    assert!(panics.is_empty(), "inputs that panicked were saved: {panics:?}");
    assert!(ok > inputs / 20 && invalid > inputs / 20, "mutations too mild or too harsh: {ok} ok, {invalid} invalid");
}

#[test]
fn gltf_fuzz_fast() {
    run(5_000, 0x6b61_6761_6d69);
}

#[test]
#[ignore = "100,000 inputs; run with --ignored"]
fn gltf_fuzz_full() {
    run(100_000, 0x9e37_79b9_7f4a_7c15);
}
