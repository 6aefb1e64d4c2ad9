//! `kagami view` in a real window: each test starts its own X server (`xvfb-run -a`)
//! and runs the binary under the Khronos validation layer; any validation message fails.
//! The tests run one at a time (one X server and one lavapipe frame at a time on a
//! 2-core machine, and `xvfb-run -a` picks display numbers racily).

mod common;
use common::scratch;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Allowed growth of the heap's live bytes (malloc's chunks in use plus its mmapped
/// blocks, glibc's mallinfo2) between frame 100 and frame 300 of the scripted run.
/// Frames 0-99 already went through every operation of the cycle once (each shading
/// model's pipeline, both models, every window size), so what remains is what a leak
/// would add. The device memory in use must be the same to the byte.
///
/// Why not VmRSS, which this bound applied to until session 15: resident memory also
/// counts freed heap that glibc cannot return because live chunks sit above it, and with
/// lavapipe's threads and the validation layer allocating beside ours that fragmentation
/// differs from run to run. Sampled every 5 frames over 17 runs (MALLOC_ARENA_MAX=1,
/// MALLOC_MMAP_THRESHOLD_ fixed as below), VmRSS at frame 100 ranged 256-314 MiB and
/// moved by -15 to +8.6 MiB between frames 100 and 300 (the +8.6 failed a fresh-clone
/// CI run), while the live bytes grew 0.07-1.1 MiB in every run (the most between
/// frames 100 and 200, caches filling; 0.03 MiB from 200 to 300). Tried on purpose:
/// leaking 512 KiB of host memory per swapchain recreation grew the live bytes by
/// 10.1 MiB (VmRSS fell by 0.7 MiB in that run, so the old bound missed it), and
/// leaking the frames' HDR targets at each recreation grew them by 65 MiB. VmRSS is
/// still printed.
const HEAP_GROWTH_BOUND_KB: u64 = 4 * 1024;

/// The golden tolerance (tests/golden/cases.json, Filament's): at most 5/255 in any
/// channel on at most 0.1% of the pixels.
const MAX_CHANNEL_DIFF: u8 = 5;
const MAX_DIFFERING_FRACTION: f64 = 0.001;

fn xvfb_kagami(args: &[&str]) -> Command {
    let mut c = Command::new("xvfb-run");
    // A screen larger than any window the tests open.
    c.args(["-a", "-s", "-screen 0 1920x1200x24", env!("CARGO_BIN_EXE_kagami")]);
    c.args(args).arg("--validation");
    if let Ok(d) = std::env::var("KAGAMI_TEST_DEVICE") {
        c.args(["--device", &d]);
    }
    c
}

fn check_ok(args: &[&str], out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    eprintln!("$ kagami {}\nstatus: {:?}\nstderr:\n{stderr}", args.join(" "), out.status.code());
    assert!(!stderr.contains("validation ERROR") && !stderr.contains("validation WARNING"), "validation messages:\n{stderr}");
    assert_eq!(out.status.code(), Some(0), "kagami {} failed:\n{stderr}", args.join(" "));
    stderr
}

fn run_view(args: &[&str]) -> String {
    let out = xvfb_kagami(args).output().expect("xvfb-run runs (apt-get install xvfb xauth)");
    check_ok(args, &out)
}

fn rgba(path: &Path) -> (u32, u32, Vec<u8>) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgba8();
    (img.width(), img.height(), img.into_raw())
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn window_matches_offscreen_render() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let dir = scratch("window-vs-render");
    let (shot, png) = (dir.join("view.png"), dir.join("render.png"));
    // The default scene, camera and size (1280x720) of both commands.
    run_view(&["view", "--frames", "3", "--screenshot", s(&shot)]);
    common::run_ok(&["render", "--out", s(&png)]);
    let (vw, vh, view) = rgba(&shot);
    let (rw, rh, render) = rgba(&png);
    assert_eq!((vw, vh), (rw, rh));
    assert_eq!((vw, vh), (1280, 720));
    let (cmp, _) = kagami::cli::golden::compare(&view, &render);
    eprintln!("window vs render: max channel diff {}, {} of {} pixels differ", cmp.max_channel_diff, cmp.differing_pixels, cmp.pixels);
    assert!(cmp.max_channel_diff <= MAX_CHANNEL_DIFF && cmp.differing_fraction() <= MAX_DIFFERING_FRACTION, "{cmp:?}");
}

/// One 50-frame cycle of everything a person does; repeated, so that frames 100..300
/// repeat what frames 0..100 did.
fn cycle(base: u64) -> String {
    let steps = [
        (2, "orbit 30 5"),
        (5, "resize 400x300"),
        (10, "minimize"),
        (15, "restore"),
        (18, "resize 256x200"),
        (22, "next-model"),
        (24, "shading 1"),
        (27, "shading 2"),
        (30, "shading 3"),
        (33, "color"),
        (36, "shading 4"),
        (38, "color"),
        (40, "lights 45"),
        (42, "dolly 0.9"),
        (44, "pan 5 3"),
        (46, "resize 320x240"),
    ];
    steps.iter().map(|(f, cmd)| format!("at {} {cmd}\n", base + f)).collect()
}

/// The number after `key` on the memory line `kagami view` prints for `frame`.
fn memory_at(stderr: &str, frame: u64, key: &str) -> u64 {
    let tag = format!("frame {frame}: VmRSS ");
    let line = stderr.lines().find(|l| l.contains(&tag)).unwrap_or_else(|| panic!("no memory line for frame {frame}:\n{stderr}"));
    let rest = line.split(key).nth(1).unwrap_or_else(|| panic!("no '{key}' in {line:?}"));
    rest.split_whitespace().next().and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("no number after '{key}' in {line:?}"))
}

#[test]
fn scripted_session_resizes_minimizes_and_does_not_leak() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let dir = scratch("window-script");
    let script = dir.join("session.script");
    let text: String = (0..6).map(|c| cycle(c * 50)).collect();
    std::fs::write(&script, text).unwrap();
    let args = ["view", "spheres", "sphere", "--size", "320x240", "--present-mode", "immediate", "--frames", "320", "--script", s(&script)];
    let out = xvfb_kagami(&args).env("MALLOC_MMAP_THRESHOLD_", "131072").env("MALLOC_ARENA_MAX", "1").output().expect("xvfb-run runs");
    let stderr = check_ok(&args, &out);
    let at = |frame, key| memory_at(&stderr, frame, key);
    let (rss_a, rss_b) = (at(100, "VmRSS "), at(300, "VmRSS "));
    eprintln!("VmRSS frame 100: {rss_a} kB, frame 300: {rss_b} kB (reported, not bounded: see HEAP_GROWTH_BOUND_KB)");
    let (a, b) = (at(100, "heap in use "), at(300, "heap in use "));
    eprintln!("heap in use frame 100: {a} kB, frame 300: {b} kB, growth {} kB (bound {HEAP_GROWTH_BOUND_KB} kB)", b as i64 - a as i64);
    assert!(b < a + HEAP_GROWTH_BOUND_KB, "the heap's live bytes grew from {a} kB to {b} kB");
    let (da, db) = (at(100, "device memory "), at(300, "device memory "));
    assert_eq!(da, db, "device memory in use went from {da} kB at frame 100 to {db} kB at frame 300");
    // Frames 10..15 of each cycle are minimized: counted, not drawn.
    let drawn: u64 = stderr
        .lines()
        .find_map(|l| l.strip_prefix("kagami view: 320 frames, ").and_then(|r| r.split(' ').next()).and_then(|n| n.parse().ok()))
        .unwrap_or_else(|| panic!("no frame summary:\n{stderr}"));
    assert!(drawn <= 320 - 6 * 5, "{drawn} of 320 frames drawn although 30 were minimized");
}

fn wait_for(path: &Path, child: &mut Child) {
    let start = Instant::now();
    while !path.exists() {
        if let Ok(Some(status)) = child.try_wait() {
            panic!("kagami exited ({status}) before writing {}", path.display());
        }
        assert!(start.elapsed() < Duration::from_secs(40), "{} did not appear", path.display());
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Replaces a file in one step, so the watcher never sees it half written.
fn replace(path: &Path, text: &str) {
    let tmp = path.with_extension("tmp-edit");
    std::fs::write(&tmp, text).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn hot_reload_changes_the_image_and_survives_a_syntax_error() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let dir = scratch("window-reload");
    let glsl = dir.join("glsl");
    copy_dir(&PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/glsl")), &glsl);
    let (a, b, c) = (dir.join("a.png"), dir.join("b.png"), dir.join("c.png"));
    let (flag1, flag2) = (dir.join("edit1.done"), dir.join("edit2.done"));
    let script = dir.join("reload.script");
    std::fs::write(
        &script,
        format!(
            "at 3 screenshot {}\nat 4 wait-file {}\nat 5 wait-reload\nat 6 screenshot {}\nat 7 wait-file {}\nat 8 wait-reload\nat 9 screenshot {}\nat 10 quit\n",
            s(&a),
            s(&flag1),
            s(&b),
            s(&flag2),
            s(&c)
        ),
    )
    .unwrap();
    let args = ["view", "--size", "160x120", "--watch", "--shader-dir", s(&glsl), "--frames", "100000", "--script", s(&script)];
    let mut child = xvfb_kagami(&args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("xvfb-run runs");

    let tonemap = glsl.join("include/tonemap.glsl");
    let original = std::fs::read_to_string(&tonemap).unwrap();
    wait_for(&a, &mut child);
    // A variant that halves the exposure before the tonemap: visibly darker.
    let darker = original.replace("vec3 t = pbr_neutral(hdr);", "vec3 t = pbr_neutral(hdr * 0.5);");
    assert_ne!(darker, original, "tonemap.glsl no longer has the line this test edits");
    replace(&tonemap, &darker);
    std::fs::write(&flag1, "").unwrap();
    wait_for(&b, &mut child);
    // A syntax error on line 4 of the include.
    let mut lines: Vec<&str> = darker.lines().collect();
    lines.insert(3, "this is not glsl");
    replace(&tonemap, &(lines.join("\n") + "\n"));
    std::fs::write(&flag2, "").unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = check_ok(&args, &out);

    assert!(stderr.contains("tonemap.glsl:4:"), "no file:line for the syntax error:\n{stderr}");
    assert!(stderr.contains("keeping the previous pipelines"), "{stderr}");
    let (ra, rb, rc) = (rgba(&a).2, rgba(&b).2, rgba(&c).2);
    let (ab, _) = kagami::cli::golden::compare(&ra, &rb);
    assert!(ab.max_channel_diff > 20 && ab.differing_fraction() > 0.1, "the edit did not change the image: {ab:?}");
    assert_eq!(rb, rc, "the image changed although the shader failed to compile");
}

/// `view --orbit` starts where `render --orbit` looks from (the shared camera flags).
#[test]
fn window_orbit_matches_render_orbit() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let dir = scratch("window-orbit");
    let (shot, png, plain) = (dir.join("view.png"), dir.join("render.png"), dir.join("plain.png"));
    let orbit = ["--orbit", "40,70,3.5", "--look-at", "0,0.2,0"];
    let mut view = vec!["view", "sphere", "--size", "160x120", "--frames", "3", "--screenshot", s(&shot)];
    view.extend(orbit);
    run_view(&view);
    let mut render = vec!["render", "sphere", "--size", "160x120", "--out", s(&png)];
    render.extend(orbit);
    common::run_ok(&render);
    common::run_ok(&["render", "sphere", "--size", "160x120", "--out", s(&plain)]);
    let ((_, _, v), (_, _, r), (_, _, p)) = (rgba(&shot), rgba(&png), rgba(&plain));
    let (cmp, _) = kagami::cli::golden::compare(&v, &r);
    assert!(cmp.max_channel_diff <= MAX_CHANNEL_DIFF && cmp.differing_fraction() <= MAX_DIFFERING_FRACTION, "{cmp:?}");
    assert_ne!(r, p, "the orbit did not move the camera");
}

#[test]
fn view_help_tells_the_truth_about_the_gamepad() {
    let out = Command::new(env!("CARGO_BIN_EXE_kagami")).args(["view", "--help"]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("in the default build") && !text.contains("builds with `--features gamepad`"), "{text}");
}

/// `view --help` names a shading model for every number key the window maps, the one it
/// maps (key_action), and every shading model has a key.
#[test]
fn view_help_lists_the_shading_keys_the_window_maps() {
    use kagami::app::input::key_action;
    use kagami::app::Action;
    use winit::keyboard::KeyCode;
    let out = Command::new(env!("CARGO_BIN_EXE_kagami")).args(["view", "--help"]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let digits = [KeyCode::Digit1, KeyCode::Digit2, KeyCode::Digit3, KeyCode::Digit4, KeyCode::Digit5, KeyCode::Digit6, KeyCode::Digit7, KeyCode::Digit8, KeyCode::Digit9];
    let mapped: Vec<kagami::brdf::ShadingModel> = digits.iter().map_while(|&k| match key_action(k) { Some(Action::Shading(m)) => Some(m), _ => None }).collect();
    assert_eq!(mapped.len(), kagami::brdf::ShadingModel::ALL.len(), "a shading model without a key: {mapped:?}");
    let numbers: Vec<String> = (1..=mapped.len()).map(|n| n.to_string()).collect();
    let names: Vec<&str> = mapped.iter().map(|m| m.name()).collect();
    let line = text.lines().find(|l| l.trim_start().starts_with(&numbers.join(" "))).unwrap_or_else(|| panic!("no line for keys {}:\n{text}", numbers.join(" ")));
    assert!(line.ends_with(&format!("shading: {}", names.join(", "))), "{line}");
    let script: Vec<String> = names.iter().enumerate().map(|(i, n)| format!("{} {n}", i + 1)).collect();
    assert!(text.contains(&format!("shading N|NAME      {}", script.join(", "))), "{text}");
}

/// `view --integrator path`: one sample per pixel per frame added in the window until
/// --spp; the frame after 12 frames at --spp 8 is what `render --integrator path --spp 8`
/// makes (the same seeds and samples; the window's resolve in RGBA16F and the present
/// pass against the CPU's conversion: at most 1/255 apart).
#[test]
fn window_path_tracer_accumulates_what_render_traces() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let dir = scratch("window-path");
    let (shot, png) = (dir.join("view.png"), dir.join("render.png"));
    run_view(&["view", "sphere", "--size", "160x120", "--integrator", "path", "--spp", "8", "--frames", "12", "--screenshot", s(&shot)]);
    common::run_ok(&["render", "sphere", "--size", "160x120", "--integrator", "path", "--spp", "8", "--out", s(&png)]);
    let (_, _, view) = rgba(&shot);
    let (_, _, render) = rgba(&png);
    let worst = view.chunks(4).zip(render.chunks(4)).map(|(a, b)| (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap_or(0)).max().unwrap_or(0);
    eprintln!("window path tracer against render: worst channel difference {worst}/255");
    assert!(worst <= 1, "the window's path-traced frame is {worst}/255 from render's");
}

/// A session that orbits, resizes and changes the model and the shading under the path
/// tracer (each rebuilds or restarts the accumulation): no validation message, all frames drawn.
#[test]
fn window_path_tracer_survives_camera_size_model_and_shading_changes() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let dir = scratch("window-path-session");
    let script = dir.join("s.txt");
    std::fs::write(&script, "at 2 orbit 30 5\nat 4 resize 96x72\nat 6 next-model\nat 8 shading 1\nat 10 dolly 0.9\n").unwrap();
    let stderr = run_view(&["view", "sphere", "spheres", "--size", "128x96", "--integrator", "path", "--max-bounces", "2", "--frames", "12", "--script", s(&script)]);
    assert!(stderr.contains("12 frames"), "{stderr}");
}

/// The window plays a glTF file's animations: skins and morph targets posed by the GPU
/// skinning pass each frame (render/skin.rs), which `render --time` poses on the CPU at
/// load (scene/gltf/mesh.rs, code the window never runs). Paused at --time, sought, then
/// played at --frames mode's fixed 1/60 s a frame and looped: each screenshot is what
/// `render --time` draws at that time, within the golden tolerance, and the poses differ.
#[test]
fn window_plays_animations_as_render_poses_them() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let Some(samples) = kagami::testdata::gltf_samples_or_skip("window_plays_animations_as_render_poses_them") else { return };
    // RiggedFigure: a skin of 19 joints (1.25 s); AnimatedMorphCube: two morph targets (4.2 s).
    let models = [("RiggedFigure/glTF-Binary/RiggedFigure.glb", "--orbit=20,80,3", "--look-at=0,0.75,0", 1.25f32), ("AnimatedMorphCube/glTF-Binary/AnimatedMorphCube.glb", "--orbit=30,70,5", "--look-at=0,0,0", 4.2)];
    for (model, orbit, look_at, duration) in models {
        let file = samples.join(model);
        let name = model.split('/').next().unwrap_or("model");
        let dir = scratch(&format!("play-{name}"));
        let shots: Vec<PathBuf> = ["a", "b", "c"].iter().map(|k| dir.join(format!("{k}.png"))).collect();
        // Frame 6 starts playing; frames 6..=40 each advance 1/60 s, so frame 40 shows 1.0 + 35/60 s, wrapped.
        let script = dir.join("play.script");
        let text = format!("at 2 screenshot {}\nat 3 seek 1.0\nat 5 screenshot {}\nat 6 play\nat 40 screenshot {}\n", s(&shots[0]), s(&shots[1]), s(&shots[2]));
        std::fs::write(&script, text).unwrap();
        let camera = ["--size", "160x120", orbit, look_at];
        let mut view = vec!["view", s(&file), "--time", "0.3", "--paused", "--frames", "42", "--script", s(&script)];
        view.extend(camera);
        run_view(&view);
        let times = [0.3f32, 1.0, (1.0 + 35.0 / 60.0f32).rem_euclid(duration)];
        let mut frames = Vec::new();
        for (shot, t) in shots.iter().zip(times) {
            let png = dir.join(format!("render-{t}.png"));
            let t = t.to_string();
            let mut render = vec!["render", s(&file), "--time", &t, "--out", s(&png)];
            render.extend(camera);
            common::run_ok(&render);
            let (_, _, seen) = rgba(shot);
            let (_, _, posed) = rgba(&png);
            let (cmp, _) = kagami::cli::golden::compare(&seen, &posed);
            eprintln!("{name} at {t} s: window against render: max channel diff {}, {} of {} pixels differ", cmp.max_channel_diff, cmp.differing_pixels, cmp.pixels);
            assert!(cmp.max_channel_diff <= MAX_CHANNEL_DIFF && cmp.differing_fraction() <= MAX_DIFFERING_FRACTION, "{name} at {t} s: {cmp:?}");
            frames.push(seen);
        }
        let (moved, _) = kagami::cli::golden::compare(&frames[0], &frames[1]);
        assert!(moved.differing_fraction() > 0.01, "{name}: the frames at 0.3 s and 1.0 s hardly differ ({moved:?}): nothing was posed");
    }
}
