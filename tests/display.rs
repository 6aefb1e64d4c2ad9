//! The GPU's display pass (render/display.rs) against the CPU conversion it replaces
//! (`output::display_rgba8`, and batch's coverage alpha): bit for bit, for both colour
//! modes, both target formats and both alpha rules, on frames holding every f16 value,
//! values outside [0, 1], extremes, the tonemap's branch points and inputs on either side
//! of every 8-bit rounding step. Under validation.

use kagami::render::display::{Alpha, Convert, DisplayPass, Outputs};
use kagami::render::graph::{Frame, ImageUse};
use kagami::output::ColorMode;
use kagami::render::Context;
use kagami::vk::{Access, Buffer, ColorFormat, DeviceChoice, Image, ImageDesc, Readback, Submitter};
use half::f16;

mod common;

const WIDTH: u32 = 512;
/// A second frame width, odd: rows are not a multiple of the pass's four pixels an
/// invocation (an invocation's pixels wrap into the next row), nor is the frame (the last
/// invocation runs past it, into the buffers' padding).
const ODD_WIDTH: u32 = 509;

use kagami::rng::XorShift64Star as Rng;

/// Every finite or infinite f16 (no NaN), in bit order.
fn all_f16() -> Vec<f32> {
    (0..=u16::MAX).map(|b| f16::from_bits(b)).filter(|h| !h.is_nan()).map(f16::to_f32).collect()
}

/// A grey input whose tonemapped value is the least f32 at or above `t` (bisection over
/// the monotone grey curve of pbr_neutral).
fn grey_for_tonemapped(t: f32) -> f32 {
    let f = |c: f32| kagami::output::pbr_neutral([c; 3])[0];
    let (mut lo, mut hi) = (0.0f32, 1.0e4f32);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) >= t {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

fn neighbours(v: f32, n: i32) -> impl Iterator<Item = f32> {
    (-n..=n).map(move |d| f32::from_bits((v.to_bits() as i64 + d as i64).max(0) as u32)).filter(|x| x.is_finite())
}

/// The test frame's pixels (RGBA), before rounding to the target format.
fn pixels(format: ColorFormat) -> Vec<[f32; 4]> {
    let alphas = [0.0, 1.0, 0.5, 0.25, -0.0, 1.0e-3];
    let mut px = Vec::new();
    let h = all_f16();
    let n = h.len();
    for (i, &v) in h.iter().enumerate() {
        px.push([v, v, v, alphas[i % alphas.len()]]);
        // Channels that differ: the tonemap's min and max pick different ones.
        px.push([v, h[(i * 40503) % n], h[(i * 9973 + 12345) % n], alphas[(i / 7) % alphas.len()]]);
    }
    // Either side of every 8-bit step: book colour on the value itself, linear colour on
    // the tonemapped value.
    for color in [ColorMode::Book, ColorMode::Linear] {
        let steps = kagami::output::display_steps(color);
        for &s in &steps[1..] {
            let c = if color == ColorMode::Book { s } else { grey_for_tonemapped(s) };
            for v in neighbours(c, 3) {
                px.push([v, v, v, 1.0]);
                px.push([v, 0.2, 3.0, 1.0]);
            }
        }
    }
    // The tonemap's branch points: the toe's end and the start of compression.
    for c in [0.08f32, 0.76, 0.8, 0.04] {
        for v in neighbours(c, 4) {
            px.push([v, v, v, 1.0]);
            px.push([v, v + 0.5, v * 2.0, 1.0]);
        }
    }
    // Extremes (finite; NaN-free).
    let big = match format {
        ColorFormat::Rgba16f => 65504.0,
        ColorFormat::Rgba32f => f32::MAX,
    };
    for e in [big, -big, 1.0e-30, -1.0e-30, 0.0, -0.0, 1.0e30, -1.0e30, 1.0e37, 1.0e38] {
        px.push([e, e, e, 1.0]);
        px.push([e, 0.5, -e, 0.5]);
        px.push([0.9, e, 0.1, 0.0]);
    }
    // Random values: uniform in [-1, 4] and over the whole exponent range.
    let mut rng = Rng::new(0x9e37_79b9_7f4a_7c15);
    for _ in 0..20000 {
        let u = |r: &mut Rng| (r.next_u64() >> 40) as f32 / (1u64 << 24) as f32 * 5.0 - 1.0;
        px.push([u(&mut rng), u(&mut rng), u(&mut rng), u(&mut rng)]);
        let w = |r: &mut Rng| {
            let x = f32::from_bits((r.next_u64() >> 32) as u32);
            if x.is_finite() {
                x
            } else {
                1.0
            }
        };
        px.push([w(&mut rng), w(&mut rng), w(&mut rng), 1.0]);
    }
    // Round to the target's precision (what the GPU frame holds).
    if format == ColorFormat::Rgba16f {
        for p in &mut px {
            *p = p.map(|v| f16::from_f32(v).to_f32());
        }
    }
    px
}

fn bytes_of(format: ColorFormat, px: &[[f32; 4]]) -> Vec<u8> {
    match format {
        ColorFormat::Rgba32f => px.iter().flat_map(|p| p.iter().flat_map(|v| v.to_ne_bytes())).collect(),
        ColorFormat::Rgba16f => px.iter().flat_map(|p| p.iter().flat_map(|v| f16::from_f32(*v).to_ne_bytes())).collect(),
    }
}

/// `px` through a display pass with `outputs` (run to completion; its buffers hold the result).
fn run_pass(ctx: &Context, format: ColorFormat, color: ColorMode, outputs: Outputs, px: &[[f32; 4]]) -> DisplayPass {
    run_pass_width(ctx, WIDTH, format, color, outputs, px, Convert::Gpu)
}

/// `run_pass` on a frame `width` pixels wide, the RGBA8 made where `convert` says.
fn run_pass_width(ctx: &Context, width: u32, format: ColorFormat, color: ColorMode, outputs: Outputs, px: &[[f32; 4]], convert: Convert) -> DisplayPass {
    let height = (px.len() as u32).div_ceil(width);
    let mut padded = px.to_vec();
    padded.resize((width * height) as usize, [0.0; 4]);
    let mut desc = ImageDesc::storage_target(width, height, format.vk());
    desc.usage |= ash::vk::ImageUsageFlags::TRANSFER_DST;
    let image = Image::new(&ctx.device, "display test frame", desc).unwrap();
    let staging = Buffer::with_data(&ctx.device, "display test staging", ash::vk::BufferUsageFlags::TRANSFER_SRC, &bytes_of(format, &padded)).unwrap();
    let pass = DisplayPass::with_convert(&ctx.device, &image, format, color, outputs, 1, convert, None).unwrap();
    let mut submitter = Submitter::new(&ctx.device).unwrap();
    submitter
        .run(|rec| {
            let mut g = Frame::new();
            g.pass("upload", vec![ImageUse::overwrite(&image, Access::TransferDst)], |rec| {
                rec.copy_buffer_to_image_levels(&staging, &image, &[0]);
                Ok(())
            });
            pass.pass(&mut g, &image, 0);
            g.record(rec).map_err(|e| kagami::vk::Error::Other(e.to_string()))
        })
        .unwrap();
    pass
}

/// The GPU's RGBA8 and linear output for `px` through the display pass.
fn gpu_display(ctx: &Context, width: u32, format: ColorFormat, color: ColorMode, alpha: Alpha, px: &[[f32; 4]], convert: Convert) -> (Vec<u8>, Vec<f32>) {
    // The host conversion reads the frame's own texels: the linear output then is them
    // (f16 for an f16 frame), so that the host is not refused.
    let half = convert == Convert::Host && format == ColorFormat::Rgba16f;
    let pass = run_pass_width(ctx, width, format, color, Outputs { rgba8: Some(alpha), linear: true, half }, px, convert);
    assert_eq!(pass.converts_on_host(), convert == Convert::Host, "{convert:?} {format:?}");
    let n = px.len();
    let rgba8 = pass.read_rgba8(0).unwrap().unwrap();
    let linear = match half {
        true => pass.read_linear_half(0).unwrap().unwrap().iter().map(|b| f16::from_bits(*b).to_f32()).collect(),
        false => pass.read_linear(0).unwrap().unwrap(),
    };
    (rgba8[..n * 4].to_vec(), linear[..n * 4].to_vec())
}

/// The CPU's conversion: display_rgba8, with batch's coverage alpha when asked.
fn cpu_display(color: ColorMode, alpha: Alpha, px: &[[f32; 4]]) -> Vec<u8> {
    let frame = Readback { width: px.len() as u32, height: 1, rgba: px.iter().flatten().copied().collect(), display: None, half: None };
    let mut out = kagami::output::display_rgba8(&frame, color);
    if alpha == Alpha::Coverage {
        for (o, p) in out.chunks_exact_mut(4).zip(px) {
            o[3] = if p[3] > 0.0 { 255 } else { 0 };
        }
    }
    out
}

#[test]
fn gpu_display_pass_equals_the_cpu_conversion_bit_for_bit() {
    let ctx = Context::new(true, DeviceChoice::Auto).expect("a Vulkan device");
    for format in [ColorFormat::Rgba16f, ColorFormat::Rgba32f] {
        let px = pixels(format);
        for color in [ColorMode::Book, ColorMode::Linear] {
            for (alpha, width, convert) in [(Alpha::Opaque, WIDTH, Convert::Gpu), (Alpha::Coverage, WIDTH, Convert::Gpu), (Alpha::Opaque, ODD_WIDTH, Convert::Gpu), (Alpha::Opaque, ODD_WIDTH, Convert::Host), (Alpha::Coverage, WIDTH, Convert::Host)] {
                let (gpu, linear) = gpu_display(&ctx, width, format, color, alpha, &px, convert);
                let cpu = cpu_display(color, alpha, &px);
                let bad: Vec<String> = (0..px.len())
                    .filter(|&i| gpu[4 * i..4 * i + 4] != cpu[4 * i..4 * i + 4])
                    .take(8)
                    .map(|i| format!("{:?} ({:x?}): GPU {:?}, CPU {:?}", px[i], px[i].map(f32::to_bits), &gpu[4 * i..4 * i + 4], &cpu[4 * i..4 * i + 4]))
                    .collect();
                assert!(bad.is_empty(), "{format:?} {color:?} {alpha:?}, {width} wide, {convert:?}: {} pixels, first differences:\n{}", px.len(), bad.join("\n"));
                // The linear output is the frame's value, exactly (f16 widens exactly).
                let want: Vec<f32> = px.iter().flatten().copied().collect();
                assert!(linear.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits() || (*a == 0.0 && *b == 0.0)), "{format:?}: linear output differs");
                eprintln!("{format:?} {color:?} {alpha:?}, {width} wide, {convert:?}: {} pixels equal", px.len());
            }
        }
    }
    assert_eq!(ctx.validation_messages(), 0, "validation messages were reported");
}

/// `--exr-half`: the GPU's f16 output is half::f16::from_f32 (round to nearest even) of
/// every value, for an f32 frame of values of every magnitude (f16 overflow, subnormals,
/// ties) and an f16 frame (exactly its values).
#[test]
fn gpu_half_output_rounds_to_nearest_even() {
    let ctx = Context::new(true, DeviceChoice::Auto).expect("a Vulkan device");
    for format in [ColorFormat::Rgba32f, ColorFormat::Rgba16f] {
        let mut px = pixels(format);
        if format == ColorFormat::Rgba32f {
            // Ties and near-ties of f16 rounding, normal and subnormal, and the overflow edge.
            for h in (0u16..0x7c00).step_by(7) {
                let v = f16::from_bits(h).to_f32();
                let next = f16::from_bits(h + 1).to_f32();
                let mid = 0.5 * (v + next);
                for x in neighbours(mid, 1) {
                    px.push([x, -x, mid, 1.0]);
                }
            }
            px.push([65504.0, 65519.0, 65520.0, 1.0e6]);
        }
        let pass = run_pass(&ctx, format, ColorMode::Linear, Outputs { rgba8: None, linear: true, half: true }, &px);
        let got = pass.read_linear_half(0).unwrap().unwrap();
        let bad: Vec<String> = px
            .iter()
            .flatten()
            .zip(&got)
            .filter(|(v, g)| f16::from_f32(**v).to_bits() != **g)
            .take(8)
            .map(|(v, g)| format!("{v:e} ({:#x}): GPU {g:#06x}, CPU {:#06x}", v.to_bits(), f16::from_f32(*v).to_bits()))
            .collect();
        assert!(bad.is_empty(), "{format:?}: first differences:\n{}", bad.join("\n"));
    }
    assert_eq!(ctx.validation_messages(), 0, "validation messages were reported");
}

/// The check can fail: a frame whose values differ from the one converted on the CPU by one
/// ulp at a step gives different bytes (the comparison sees single-step differences).
#[test]
fn an_ulp_below_a_step_changes_the_byte() {
    let steps = kagami::output::display_steps(ColorMode::Linear);
    for k in [1usize, 100, 255] {
        let s = steps[k];
        let below = f32::from_bits(s.to_bits() - 1);
        assert_eq!(kagami::output::display_channel_u8(s, ColorMode::Linear) as usize, k);
        assert_eq!(kagami::output::display_channel_u8(below, ColorMode::Linear) as usize, k - 1);
    }
}

/// Size against speed of the PNG encoder's settings on a rendered frame (prints a table;
/// run with `cargo test --release --test display png_compression_levels -- --ignored --nocapture`).
#[test]
#[ignore]
fn png_compression_levels() {
    use image::codecs::png::{CompressionType as C, FilterType as F};
    let dir = std::env::temp_dir().join("kagami-png-levels");
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("frame.png");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_kagami")).args(["render", "--size", "1280x720", "--out"]).arg(&png).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = image::open(&png).unwrap().to_rgba8();
    let (w, h) = img.dimensions();
    let settings = [
        ("fast, adaptive (image's default)", C::Fast, F::Adaptive),
        ("fast, up", C::Fast, F::Up),
        ("fast, sub", C::Fast, F::Sub),
        ("fast, paeth", C::Fast, F::Paeth),
        ("fast, none", C::Fast, F::NoFilter),
        ("level 1, up", C::Level(1), F::Up),
        ("balanced, adaptive", C::Default, F::Adaptive),
        ("uncompressed", C::Uncompressed, F::NoFilter),
    ];
    println!("{w}x{h} frame, RGBA8 {} bytes", w * h * 4);
    for (name, c, f) in settings {
        let mut best = f64::MAX;
        let mut size = 0;
        for _ in 0..5 {
            let mut buf = Vec::new();
            let t = std::time::Instant::now();
            kagami::output::encode_png(&mut buf, w, h, img.as_raw(), (c, f)).unwrap();
            best = best.min(t.elapsed().as_secs_f64() * 1e3);
            size = buf.len();
        }
        println!("{name:36} {:9} bytes  {best:7.2} ms", size);
    }
}

/// `render --exr-half` of an f16 frame holds exactly the values `--exr` (f32) holds, and
/// the PNG is the same file content either way.
#[test]
fn exr_half_holds_the_f16_frame_exactly() {
    let dir = common::scratch("exr-half");
    let p = |n: &str| dir.join(n).to_str().unwrap().to_string();
    common::run_ok(&["render", "--size", "96x64", "--target", "f16", "--out", &p("h.png"), "--exr", &p("h.exr"), "--exr-half"]);
    common::run_ok(&["render", "--size", "96x64", "--target", "f16", "--out", &p("f.png"), "--exr", &p("f.exr")]);
    let h = kagami::output::read_exr(std::path::Path::new(&p("h.exr"))).unwrap();
    let f = kagami::output::read_exr(std::path::Path::new(&p("f.exr"))).unwrap();
    assert_eq!((h.width, h.height), (96, 64));
    assert!(f.rgba.iter().any(|v| *v > 0.0 && *v != 1.0), "the frame has content");
    assert!(h.rgba.iter().zip(&f.rgba).all(|(a, b)| a.to_bits() == b.to_bits()), "half EXR differs from the f32 EXR of the same f16 frame");
    assert_eq!(std::fs::read(p("h.png")).unwrap(), std::fs::read(p("f.png")).unwrap());
    assert!(std::fs::metadata(p("h.exr")).unwrap().len() < std::fs::metadata(p("f.exr")).unwrap().len());
}

/// display.glsl's div_exact, line for line, with its hardware guess moved by `miss` and its
/// remainder count by `count_miss` (the
/// shader's guess is within 3 of the answer where division is 2.5 ULP off; lavapipe divides
/// exactly, so the GPU test never exercises the correction).
fn div_exact_mirror(a: f32, b: f32, miss: i32, count_miss: i32) -> f32 {
    let (ba, bb) = (a.to_bits(), b.to_bits());
    let mut e = (ba >> 23) as i32 - (bb >> 23) as i32;
    let mut ma = (ba & 0x7f_ffff) | 0x80_0000;
    let mb = (bb & 0x7f_ffff) | 0x80_0000;
    if ma < mb {
        ma <<= 1;
        e -= 1;
    }
    let mut q = ((ma as f32 / mb as f32 * 8_388_608.0) as u32).wrapping_add_signed(miss);
    let mut r = (ma.wrapping_mul(8_388_608)).wrapping_sub(q.wrapping_mul(mb)) as i32;
    let k = (r as f32 / mb as f32).floor() as i32 + count_miss;
    q = (q as i32 + k) as u32;
    r -= k * mb as i32;
    if r < 0 {
        q -= 1;
        r += mb as i32;
    } else if r >= mb as i32 {
        q += 1;
        r -= mb as i32;
    }
    let twice = 2 * r as u32;
    if twice > mb || (twice == mb && q & 1 != 0) {
        q += 1;
        if q == 0x100_0000 {
            q = 0x80_0000;
            e += 1;
        }
    }
    let biased = e + 127;
    if biased <= 0 {
        return 0.0;
    }
    if biased >= 255 {
        return f32::INFINITY;
    }
    f32::from_bits(((biased as u32) << 23) | (q & 0x7f_ffff))
}

/// The correction gives the correctly rounded quotient (the CPU's `/`) from any guess within
/// 3 of it (the mirror's second division is the CPU's, exact; the shader's may be 2.5 ULP off,
/// which the final compare-and-step covers), on the tonemap's operand ranges and on random normal operands.
#[test]
fn div_exact_corrects_a_guess_within_three() {
    let mut rng = Rng::new(0x5eed_d1f0);
    let mut unit = || (rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
    for i in 0..200_000 {
        let (a, b) = match i % 3 {
            // the tonemap's: d^2 / (peak + d - start), new_peak / peak, 1 / (...)
            0 => (0.0576, 0.24 + unit() * 1.0e3),
            1 => (0.76 + unit() * 0.24, 0.76 + unit() * 50.0),
            _ => (f32::from_bits(0x0080_0000 + (unit() * 2.0e9) as u32), f32::from_bits(0x0080_0000 + (unit() * 2.0e9) as u32)),
        };
        let want = a / b;
        if !want.is_normal() {
            continue;
        }
        for miss in -3..=3 {
            // The second division's count one off either way, as a 2.5-ULP division may make it.
            for count_miss in -1..=1 {
                let got = div_exact_mirror(a, b, miss, count_miss);
                assert_eq!(got.to_bits(), want.to_bits(), "{a:e} / {b:e} with the guess {miss:+} and the count {count_miss:+} off: {got:e}, want {want:e}");
            }
        }
    }
}

/// A slot's outputs handed to a reader (batch's workers) are not drawn into again until the
/// reader lets go: `wait_unshared` returns only after the last holder dropped them, and at
/// once for a slot nobody holds.
#[test]
fn a_slot_is_not_reused_while_a_reader_holds_it() {
    let ctx = Context::new(true, DeviceChoice::Auto).expect("a Vulkan device");
    let image = Image::new(&ctx.device, "slots test frame", ImageDesc::storage_target(8, 8, ColorFormat::Rgba16f.vk())).unwrap();
    let mut pass = DisplayPass::new(&ctx.device, &image, ColorFormat::Rgba16f, ColorMode::Linear, Outputs { rgba8: Some(Alpha::Opaque), linear: false, half: false }, 2, None).unwrap();
    assert_eq!(pass.slots(), 2);
    let held = pass.output(0);
    let released = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = released.clone();
    let reader = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(200));
        flag.store(true, std::sync::atomic::Ordering::SeqCst);
        drop(held);
    });
    let t = std::time::Instant::now();
    pass.wait_unshared(1);
    assert!(t.elapsed() < std::time::Duration::from_millis(150), "slot 1 is held by nobody");
    pass.wait_unshared(0);
    assert!(released.load(std::sync::atomic::Ordering::SeqCst), "slot 0 was given back before its reader let go");
    reader.join().unwrap();
    assert_eq!(ctx.validation_messages(), 0);
}
