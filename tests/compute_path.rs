//! The compute-shaded paths: the visibility buffer (`--path compute`: triangle ids and
//! depth, then per-material compute shading that rebuilds the interpolants) and the
//! G-buffer path it replaced (`--path gbuffer`). Both draw the forward pass's frame (EXR,
//! value by value: the G-buffer path bitwise on lavapipe, the visibility buffer within
//! common::VISBUF_SHIFT_PX), `--stats` shows what each writes per pixel and the pipelines
//! built, `kagami bench` times their passes, and MSAA is refused.

mod common;
use common::gltf_builder::Gltf;
use common::*;
use serde_json::{json, Value};

/// Not a multiple of the 8×8 shading tiles in either direction: the edge tiles, which
/// reach past the frame, must write nothing outside it and miss no pixel inside.
const SIZE: &str = "321x179";

fn render_scene(dir: &std::path::Path, scene: &str, name: &str, args: &[&str]) -> (Frame, String) {
    let exr = dir.join(format!("{name}.exr"));
    let png = dir.join(format!("{name}.png"));
    let mut full = vec!["render", scene, "--size", SIZE, "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap(), "--stats"];
    // The path's own arithmetic: no environment unless the case asks for one (its
    // texture filtering is compared separately, below).
    if !args.contains(&"--env") {
        full.extend_from_slice(&["--env", "none"]);
    }
    // Nor shadows: the G-buffer path rebuilds the shaded point from the eye distance and
    // the visibility buffer from the exact triangle, a few ulps from the rasterizer's,
    // and a lookup at a shadow's edge turns that into a visible step. tests/shadows.rs
    // checks the shadows of all three paths against the closed form.
    if !args.contains(&"--shadows") {
        full.extend_from_slice(&["--shadows", "off"]);
    }
    full.extend_from_slice(args);
    let out = run_ok(&full);
    (read_exr(&exr), String::from_utf8_lossy(&out.stdout).into_owned())
}

fn render(dir: &std::path::Path, name: &str, args: &[&str]) -> (Frame, String) {
    render_scene(dir, "spheres", name, args)
}

/// The frame has geometry and background, and light on the geometry: a comparison of
/// it means something.
fn assert_meaningful(f: &Frame, what: &str) {
    let alphas: Vec<f32> = f.rgba.chunks_exact(4).map(|p| p[3]).collect();
    assert!(alphas.contains(&1.0) && alphas.contains(&0.0), "{what}: the frame should have covered and uncovered pixels");
    assert!(f.rgba.chunks_exact(4).any(|p| p[0] > 0.01), "{what}: the frame is dark");
}

/// The untextured `sphere` (every model): nothing is sampled by derivatives, so every
/// value must lie within the VISBUF_SHIFT_PX bound.
#[test]
fn the_visibility_buffer_draws_the_forward_frame_for_every_model() {
    let dir = scratch("compute-path");
    for shading in ["lambert", "simple", "disney", "standard", "frostbite"] {
        let light = ["--shading", shading, "--light", "dir=-0.4,-0.3,-1,color=2", "--light", "dir=1,-0.2,-0.3,color=0.7"];
        let (forward, _) = render_scene(&dir, "sphere", &format!("{shading}-forward"), &light);
        assert_meaningful(&forward, shading);
        let (compute, _) = render_scene(&dir, "sphere", &format!("{shading}-compute"), &[&light[..], &["--path", "compute"]].concat());
        let d = assert_visbuf_agrees(&forward, &compute, false, shading);
        eprintln!("{shading}, visibility buffer: largest |forward - compute| = {:e}, largest shift {:.5} px", d.worst_abs, d.worst_shift_px);
    }
}

/// The textured `spheres` (albedo maps on the spheres, albedo, normal and metallic-smooth
/// maps on the floor, minified towards the horizon): within the bound but for the
/// VISBUF_LOD_PIXEL_FRACTION of pixels whose minified texels' level the analytic
/// derivatives choose differently. The test prints how many and how far. The G-buffer
/// path draws it bitwise on lavapipe, as before the visibility buffer.
#[test]
fn both_compute_paths_draw_the_textured_forward_frame_the_visibility_buffer_but_for_minified_levels() {
    let dir = scratch("compute-path-textured");
    for shading in ["lambert", "simple", "disney", "standard", "frostbite"] {
        let (forward, stats) = render(&dir, &format!("{shading}-forward"), &["--shading", shading]);
        let (gbuffer, _) = render(&dir, &format!("{shading}-gbuffer"), &["--shading", shading, "--path", "gbuffer"]);
        let worst = assert_paths_agree(&forward, &gbuffer, ran_on_lavapipe(&stats), shading);
        eprintln!("{shading}, G-buffer: largest |forward - gbuffer| = {worst:e}");
        assert_meaningful(&forward, shading);
        let (compute, _) = render(&dir, &format!("{shading}-compute"), &["--shading", shading, "--path", "compute"]);
        let d = assert_visbuf_agrees(&forward, &compute, true, &format!("{shading}, textured"));
        eprintln!("{shading}, textured: {} pixels ({} values) beyond a {VISBUF_SHIFT_PX} px shift, largest shift {:.4} px, largest |forward - compute| {:e}", d.pixels_beyond, d.values_beyond, d.worst_shift_px, d.worst_abs);
    }
}

/// Under an environment the shading also filters the prefiltered cube and the DFG table
/// (explicit levels: no derivatives), on both compute paths.
#[test]
fn both_compute_paths_draw_the_forward_frame_under_an_environment() {
    let dir = scratch("compute-path-env");
    for shading in ["lambert", "standard"] {
        let env = ["--shading", shading, "--env", "studio", "--background", "env"];
        let (forward, _) = render(&dir, &format!("{shading}-forward"), &env);
        let (compute, _) = render(&dir, &format!("{shading}-compute"), &[&env[..], &["--path", "compute"]].concat());
        let d = assert_visbuf_agrees(&forward, &compute, true, &format!("{shading} under the studio"));
        eprintln!("{shading} under the studio, visibility buffer: {d:?}");
        // lavapipe's fragment and compute stages filter with code that may round the last
        // bit differently (measured: 1 ulp on a few hundred values of the standard
        // model's frame): the G-buffer path is held to COMPUTE_PATH_REL here.
        let (gbuffer, _) = render(&dir, &format!("{shading}-gbuffer"), &[&env[..], &["--path", "gbuffer"]].concat());
        let worst = assert_paths_agree(&forward, &gbuffer, false, &format!("{shading} under the studio"));
        eprintln!("{shading} under the studio: largest |forward - gbuffer| = {worst:e}");
    }
}

#[test]
fn the_visibility_buffer_draws_the_forward_frame_with_the_all_features_pipelines() {
    let dir = scratch("compute-path-generic");
    let lights = ["--light", "dir=0,-1,0,color=1", "--light", "dir=1,-1,0,color=0.5", "--light", "dir=0,-1,-1,color=2"];
    let mut args = vec!["--no-specialize"];
    args.extend_from_slice(&lights);
    let (forward, _) = render(&dir, "forward", &args);
    args.extend_from_slice(&["--path", "compute"]);
    let (compute, stats) = render(&dir, "compute", &args);
    assert!(stats.contains("visibility standard maps [t0 t1 t2 t3 t4]") && stats.contains("maps [t0 t1 t2 t3 t4] n lights (loop) (visibility-buffer shading"), "pipelines not listed: {stats}");
    assert_visbuf_agrees(&forward, &compute, true, "--no-specialize, 3 lights");
    // The comparison must be able to fail: one light a little brighter.
    args[4] = "dir=1,-1,0,color=0.51";
    let (changed, _) = render(&dir, "changed", &args);
    let caught = std::panic::catch_unwind(|| assert_visbuf_agrees(&forward, &changed, true, "a changed light"));
    assert!(caught.is_err(), "a frame with a changed light passed as equal");
    let d = visbuf_differences(&forward, &changed);
    eprintln!("a 2% brighter second light: {} of {} pixels beyond the bound", d.pixels_beyond, 321 * 179);
}

/// Point lights through the cluster lists: the shading pass interpolates the world
/// position from the triangle's vertices (no eye distance stored, as the G-buffer did).
#[test]
fn the_visibility_buffer_draws_point_lit_frames_as_forward_does() {
    let dir = scratch("compute-path-point");
    let lights = ["--point-lights", "200", "--seed", "3", "--clusters", "on"];
    let (forward, _) = render(&dir, "forward", &lights);
    let (compute, stats) = render(&dir, "compute", &[&lights[..], &["--path", "compute"]].concat());
    assert!(stats.contains("200 point/spot, clustered") && stats.contains("(point/spot) (visibility-buffer shading"), "{stats}");
    let (unlit, _) = render(&dir, "unlit", &["--path", "compute"]);
    assert!(visbuf_differences(&unlit, &compute).pixels_beyond > 321 * 179 / 10, "the point lights barely light the frame");
    let d = assert_visbuf_agrees(&forward, &compute, true, "200 clustered point lights");
    eprintln!("200 clustered point lights: {} pixels beyond, largest shift {:.4} px, largest |forward - compute| {:e}", d.pixels_beyond, d.worst_shift_px, d.worst_abs);
}

/// A 4×4-texel checkerboard, linear-filtered, over a quad that fills a 64×64 frame:
/// each texel covers 16 pixels (magnified: level 0 whatever the derivatives), so the
/// textured frame must meet the untextured bound. Also seen from behind (doubleSided:
/// the winding decides the facing) and through a mirrored node (front faces clockwise).
#[test]
fn magnified_textures_back_faces_and_mirrored_instances_match_the_forward_frame() {
    let dir = scratch("compute-path-magnified");
    let mut g = Gltf::default();
    let px: Vec<u8> = (0..16u32).flat_map(|i| if (i % 4 + i / 4) % 2 == 0 { [230u8, 200, 40, 255] } else { [30, 60, 200, 255] }).collect();
    let tex = g.texture(4, 4, px, json!({"magFilter": 9729, "minFilter": 9987}));
    let front = g.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": tex}, "metallicFactor": 0.0, "roughnessFactor": 0.4}}));
    let two = g.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": tex}, "metallicFactor": 0.0, "roughnessFactor": 0.6}, "doubleSided": true}));
    g.quad((-1.0, -1.0, 0.0, 1.0), 0.0, front, &[]);
    g.quad_facing((0.0, -1.0, 1.0, 1.0), 0.0, two, &[], true);
    // Mirrored in x (its triangles wind clockwise on screen), double-sided, facing the
    // camera: drawn as a front face, its normal not flipped; over the left quad's lower half.
    let mirrored = g.quad((0.2, -0.9, 0.9, -0.2), 0.0, two, &[]);
    g.nodes[mirrored]["scale"] = json!([-1.0, 1.0, 1.0]);
    g.nodes[mirrored]["translation"] = json!([0.0, 0.0, 0.05]);
    let path = dir.join("magnified.gltf");
    g.write(&path);
    let exr = |n: &str| dir.join(format!("{n}.exr"));
    let draw = |name: &str, extra: &[&str]| {
        let e = exr(name);
        let png = dir.join("f.png");
        let mut args = vec!["render", path.to_str().unwrap(), "--size", "64x64", "--camera", "eye=0.1,0.05,1,target=0,0,0,up=0,1,0", "--fov", "90", "--env", "none"];
        args.extend_from_slice(&["--light", "dir=-0.3,-0.2,-1,color=2", "--light", "dir=0.2,0.3,1,color=1.5", "--exr", e.to_str().unwrap(), "--out", png.to_str().unwrap()]);
        args.extend_from_slice(extra);
        run_ok(&args);
        read_exr(&e)
    };
    for shading in ["lambert", "standard"] {
        let forward = draw("forward", &["--shading", shading]);
        let compute = draw("compute", &["--shading", shading, "--path", "compute"]);
        // Both halves drawn (the back face of the double-sided one), with texture detail.
        let (l, r, m) = (forward.px(16, 20), forward.px(48, 32), forward.px(16, 48));
        assert!(l[3] == 1.0 && r[3] == 1.0 && m[3] == 1.0 && l[0] > 0.0 && r[0] > 0.0 && m[0] > 0.0, "{shading}: {l:?} {r:?} {m:?}");
        // The mirrored quad is lit from the front (its normal +Z), not as a back face.
        let unmirrored_front = forward.px(16, 20);
        assert!(m[0] > 0.5 * unmirrored_front[0].min(1.0) || m[1] > 0.5 * unmirrored_front[1].min(1.0), "{shading}: mirrored quad {m:?}");
        let d = assert_visbuf_agrees(&forward, &compute, false, &format!("{shading}, magnified texture, a back face"));
        eprintln!("{shading}, magnified: largest shift {:.5} px, largest |forward - compute| {:e}", d.worst_shift_px, d.worst_abs);
    }
}

/// KHR_materials_ior/_specular, _clearcoat and _sheen: the visibility buffer shades them
/// as the forward pass does (the G-buffer path has no room for them and draws the base).
#[test]
fn the_visibility_buffer_shades_the_khr_materials_layers_as_forward_does() {
    let dir = scratch("compute-path-layers");
    let mut g = Gltf::default();
    let base = |ext: Value| json!({"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.3, 0.2, 1], "metallicFactor": 0.0, "roughnessFactor": 0.6}, "extensions": ext});
    let ior = g.material(base(json!({"KHR_materials_ior": {"ior": 2.0}, "KHR_materials_specular": {"specularFactor": 0.7, "specularColorFactor": [1.0, 0.6, 0.3]}})));
    let coat = g.material(base(json!({"KHR_materials_clearcoat": {"clearcoatFactor": 0.8, "clearcoatRoughnessFactor": 0.2}})));
    let sheen = g.material(base(json!({"KHR_materials_sheen": {"sheenColorFactor": [1.0, 0.5, 0.25], "sheenRoughnessFactor": 0.5}})));
    g.quad((-1.0, -1.0, -0.34, 1.0), 0.0, ior, &[]);
    g.quad((-0.33, -1.0, 0.33, 1.0), 0.0, coat, &[]);
    g.quad((0.34, -1.0, 1.0, 1.0), 0.0, sheen, &[]);
    g.extensions_used = ["KHR_materials_ior", "KHR_materials_specular", "KHR_materials_clearcoat", "KHR_materials_sheen"].map(String::from).to_vec();
    let path = dir.join("layers.gltf");
    g.write(&path);
    let draw = |p: &str| {
        let e = dir.join(format!("{p}.exr"));
        let png = dir.join("f.png");
        run_ok(&[
            "render", path.to_str().unwrap(), "--shading", "standard", "--size", "48x48", "--camera", "eye=0.05,0.05,1,target=0,0,0,up=0,1,0", "--fov", "90",
            "--light", "dir=-0.2,-0.3,-1,color=3", "--env", "none", "--path", p, "--exr", e.to_str().unwrap(), "--out", png.to_str().unwrap(),
        ]);
        read_exr(&e)
    };
    let (forward, compute, gbuffer) = (draw("forward"), draw("compute"), draw("gbuffer"));
    let d = assert_visbuf_agrees(&forward, &compute, false, "KHR_materials layers");
    eprintln!("KHR_materials layers: largest shift {:.5} px, largest |forward - compute| {:e}", d.worst_shift_px, d.worst_abs);
    // Each layer changes its quad: the G-buffer path, which drops them, is visibly off at
    // each quad's centre (more than 1% in some channel), and beyond the bound on many pixels.
    for x in [8, 24, 40] {
        let (f, b) = (forward.px(x, 24), gbuffer.px(x, 24));
        assert!(f[3] == 1.0 && (0..3).any(|k| (f[k] - b[k]).abs() > 0.01 * f[k].abs()), "column {x}: forward {f:?}, gbuffer {b:?}");
    }
    let dropped = visbuf_differences(&forward, &gbuffer);
    eprintln!("the G-buffer path without the layers: {} of {} pixels beyond the bound", dropped.pixels_beyond, 48 * 48);
}

/// The first number in `line` after `after`.
fn number_after(text: &str, after: &str) -> u64 {
    let at = text.find(after).unwrap_or_else(|| panic!("no '{after}' in {text}")) + after.len();
    text[at..].trim_start().split(|c: char| !c.is_ascii_digit()).next().and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("no number after '{after}' in {text}"))
}

#[test]
fn stats_name_the_path_its_pipelines_and_the_bytes_per_pixel() {
    let dir = scratch("compute-path-stats");
    let (_, forward) = render(&dir, "forward", &[]);
    let (_, compute) = render(&dir, "compute", &["--path", "compute"]);
    let (_, gbuffer) = render(&dir, "gbuffer", &["--path", "gbuffer"]);
    assert!(forward.contains("path:      forward") && !forward.contains("G-buffer:") && !forward.contains("visibility buffer:"), "{forward}");
    assert!(compute.contains("path:      compute (visibility buffer") && compute.contains("8 bytes per pixel"), "{compute}");
    assert!(gbuffer.contains("path:      gbuffer"), "{gbuffer}");
    // One visibility pipeline and one shading pipeline per material variant of the scene.
    for maps in ["[t0 t2]", "[t0 t1 t2]"] {
        assert!(compute.contains(&format!("visibility standard maps {maps}")), "{compute}");
        assert!(compute.contains(&format!("standard/Rgba32f maps {maps} 2 lights (visibility-buffer shading, compute, 8x8 groups)")), "{compute}");
        assert!(gbuffer.contains(&format!("gbuffer standard maps {maps}")), "{gbuffer}");
    }
    assert!(gbuffer.contains("shade standard/Rgba32f 2 lights (compute, 8x8 groups)"), "{gbuffer}");
    let (w, h) = (321u64, 179u64);
    // The visibility image: 4 bytes a pixel (drivers may pad, never shrink); the G-buffer 64.
    let ids = number_after(&compute, "of which visibility buffer:");
    assert!(ids >= w * h * 4 && ids < w * h * 16, "visibility image of {ids} bytes for {w}x{h}");
    let gb = number_after(&gbuffer, "of which G-buffer:");
    assert!(gb >= w * h * 64, "G-buffer of {gb} bytes for {w}x{h}");
    // Besides the draw table and tile lists (a few KiB here), the visibility buffer
    // allocates 60 bytes a pixel less than the G-buffer path.
    let allocated = |s: &str| number_after(s, "memory:");
    assert!(allocated(&compute) + w * h * 56 <= allocated(&gbuffer), "compute {} bytes, gbuffer {} bytes", allocated(&compute), allocated(&gbuffer));
}

fn summary_positive(report: &Value, key: &str) -> f64 {
    let m = report[key]["median"].as_f64().unwrap_or_else(|| panic!("{key} has no median: {report}"));
    assert!(m.is_finite() && m > 0.0, "{key}: {m}");
    m
}

#[test]
fn bench_reports_the_path_and_times_both_parts() {
    for path in ["compute", "gbuffer"] {
        let out = run_ok(&["bench", "spheres", "--size", "64x64", "--frames", "3", "--warmup", "1", "--path", path, "--json"]);
        let report: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
        assert_eq!(report["path"], path);
        let total = summary_positive(&report, "gpu_ms");
        let geometry = summary_positive(&report, "gpu_gbuffer_ms");
        let shade = summary_positive(&report, "gpu_shade_ms");
        // Per frame gpu_ms is exactly the sum of the two parts (one timestamp between them);
        // medians of sums need not be sums of medians, but each part is at most the whole.
        let max_total = report["gpu_ms"]["max"].as_f64().unwrap();
        assert!(geometry <= max_total && shade <= max_total, "{path}: parts {geometry} + {shade}, whole {total} (max {max_total})");
    }

    let out = run_ok(&["bench", "spheres", "--size", "64x64", "--frames", "1", "--warmup", "0", "--json"]);
    let report: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    assert_eq!(report["path"], "forward");
    assert!(report["gpu_gbuffer_ms"].is_null() && report["gpu_shade_ms"].is_null(), "{report}");

    let out = run_ok(&["bench", "sphere", "--size", "32x32", "--frames", "1", "--warmup", "0", "--path", "compute"]);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("path:     compute") && table.contains("visibility pass") && table.contains("classify + shading"), "{table}");
    let out = run_ok(&["bench", "sphere", "--size", "32x32", "--frames", "1", "--warmup", "0", "--path", "gbuffer"]);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("path:     gbuffer") && table.contains("G-buffer pass") && table.contains("compute shading pass"), "{table}");
}

#[test]
fn msaa_with_a_compute_path_is_refused() {
    for path in ["compute", "gbuffer"] {
        for command in ["render", "bench"] {
            let out = run(&[command, "sphere", "--size", "16x16", "--path", path, "--msaa", "4"]);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{command}: {stderr}");
            assert!(stderr.contains(&format!("--path {path}")) && stderr.contains("--msaa 4") && !stderr.contains("panicked"), "{command}: {stderr}");
        }
    }
    let out = run(&["render", "--path", "deferred", "--size", "8x8"]);
    assert_eq!(out.status.code(), Some(2));
    // clap names the value, the flag and every choice (the enum's own table).
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("invalid value 'deferred' for '--path") && stderr.contains("[possible values: forward, compute, gbuffer]"), "{stderr}");
}
