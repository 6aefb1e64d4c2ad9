//! Model files from the command line: the book's models with their missing textures,
//! and bad input that must give exit 2 with a message naming the file, never a panic.

mod common;
use common::*;

#[test]
fn monster_and_human_render_with_fallback_textures_and_say_so() {
    let Some(dir) = kagami::testdata::book_assets_or_skip("monster_and_human_render_with_fallback_textures_and_say_so") else { return };
    let out = scratch("monster");
    let monster = dir.join("monster.tkm");
    let o = run_ok(&["render", monster.to_str().unwrap(), "--preset", "07_02", "--size", "320x180", "--out", out.join("m.png").to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    for missing in ["Doomsday_D", "Doomsday_N"] {
        assert!(stderr.contains(missing) && stderr.contains("not found"), "no warning for {missing}: {stderr}");
    }
    assert_eq!(stderr.lines().filter(|l| l.contains("Doomsday_D")).count(), 1, "warned more than once: {stderr}");
    let human = dir.join("human.tkm");
    let o = run_ok(&["render", human.to_str().unwrap(), "--preset", "07_03", "--size", "320x180", "--out", out.join("h.png").to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.lines().filter(|l| l.contains("not found")).count(), 6, "human names 6 missing files: {stderr}");
}

#[test]
fn inspect_reports_counts_and_textures() {
    let Some(dir) = kagami::testdata::book_assets_or_skip("inspect_reports_counts_and_textures") else { return };
    let o = run(&["inspect", dir.join("lantern.tkm").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("4620 vertices"), "{stdout}");
    assert!(stdout.contains("1540 triangles"), "{stdout}");
    assert!(stdout.contains("Old_lantern_UV_Diffuse"), "{stdout}");
    // A missing texture is named, as the file names it.
    let o = run(&["inspect", dir.join("monster.tkm").to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("albedo:          MISSING 'Doomsday_D.tga'"), "{stdout}");
    assert!(stdout.contains("normal:          MISSING 'Doomsday_N.tga'"), "{stdout}");
    assert!(stdout.contains("metallic-smooth: Doomsday_S.DDS"), "{stdout}");
}

fn expect_bad_input(args: &[&str], needles: &[&str]) {
    let o = run(args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    for n in needles {
        assert!(stderr.contains(n), "message lacks '{n}': {stderr}");
    }
}

#[test]
fn bad_model_files_exit_2_naming_the_file() {
    let dir = scratch("bad-models");
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p.to_str().unwrap().to_string()
    };
    let wrong_version = write("v101.tkm", &[101, 0, 1, 0]);
    expect_bad_input(&["render", &wrong_version, "--size", "8x8"], &["v101.tkm", "version 101"]);
    // One part announced, then the file ends.
    let truncated = write("truncated.tkm", &[100, 0, 1, 0, 1, 0, 0]);
    expect_bad_input(&["render", &truncated, "--size", "8x8"], &["truncated.tkm"]);
    // A part claiming 2^32-1 vertices: rejected before allocating.
    let mut huge = vec![100u8, 0, 1, 0, 1, 0, 0, 0];
    huge.extend_from_slice(&u32::MAX.to_le_bytes());
    huge.extend_from_slice(&[2, 0, 0, 0]);
    let huge = write("huge.tkm", &huge);
    expect_bad_input(&["render", &huge, "--size", "8x8"], &["huge.tkm", "remain"]);
    let obj = write("model.obj", b"v 0 0 0\n");
    expect_bad_input(&["render", &obj, "--size", "8x8"], &["model.obj", "unsupported model format"]);
    expect_bad_input(&["render", "/nonexistent/missing.tkm", "--size", "8x8"], &["/nonexistent/missing.tkm"]);
    expect_bad_input(&["inspect", &wrong_version], &["v101.tkm"]);
}

#[test]
fn a_corrupt_texture_falls_back_with_a_warning() {
    let Some(assets) = kagami::testdata::book_assets_or_skip("a_corrupt_texture_falls_back_with_a_warning") else { return };
    // The lantern, next to a corrupted copy of its albedo texture.
    let dir = scratch("corrupt-texture");
    std::fs::copy(assets.join("lantern.tkm"), dir.join("lantern.tkm")).unwrap();
    std::fs::write(dir.join("Old_lantern_UV_Diffuse.DDS"), b"DDS garbage").unwrap();
    let o = run_ok(&["render", dir.join("lantern.tkm").to_str().unwrap(), "--preset", "07_02", "--size", "64x64", "--out", dir.join("f.png").to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("Old_lantern_UV_Diffuse"), "{stderr}");
}

#[test]
fn convert_repacks_workflows_from_the_command_line() {
    let dir = scratch("convert-cli");
    // glTF metallic-roughness: G roughness, B metallic.
    let mut px = Vec::new();
    for i in 0..16u8 {
        px.extend_from_slice(&[0, i * 16, 255 - i * 16, 255]);
    }
    let mr = dir.join("mr.png");
    image::save_buffer(&mr, &px, 4, 4, image::ColorType::Rgba8).unwrap();
    let ms = dir.join("ms.png");
    let o = run(&["convert", mr.to_str().unwrap(), "--from", "gltf-mr", "--to", "unity-ms", "-o", ms.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&ms).unwrap().to_rgba8();
    for (i, p) in img.pixels().enumerate() {
        let (rough, metal) = (i as u8 * 16, 255 - i as u8 * 16);
        assert_eq!((p[0], p[3]), (metal, 255 - rough), "texel {i}: R metallic, A smoothness = 1 - roughness");
    }
    let o = run(&["convert", mr.to_str().unwrap(), "--from", "blender", "--to", "unity-ms", "-o", ms.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("blender"));
    let o = run(&["convert", "/nonexistent/mr.png", "--from", "gltf-mr", "--to", "unity-ms", "-o", ms.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/mr.png"));
}

/// The cave (bg/bg.tkm) is 10,000 wide, 670 high and 7,090 deep: framed from the front
/// it was an edge-on strip (rows covered: about 670/10,000 of the width-fitted frame). The
/// automatic framing now looks at the bounds' largest face, from above.
#[test]
fn a_flat_scene_is_framed_by_its_largest_face() {
    let Some(dir) = kagami::testdata::book_assets_or_skip("a_flat_scene_is_framed_by_its_largest_face") else { return };
    let out = scratch("bg-framing");
    let exr = out.join("bg.exr");
    run_ok(&["render", dir.join("bg/bg.tkm").to_str().unwrap(), "--size", "320x180", "--exr", exr.to_str().unwrap(), "--out", out.join("bg.png").to_str().unwrap()]);
    let f = read_exr(&exr);
    let covered_rows: Vec<u32> = (0..f.height).filter(|&y| (0..f.width).any(|x| f.px(x, y)[3] > 0.0)).collect();
    let span = covered_rows.last().unwrap() - covered_rows.first().unwrap() + 1;
    assert!(span * 4 >= f.height, "the cave spans {span} of {} rows: still edge-on", f.height);
}

/// inspect lists the materials the meshes use: not the glTF default material the loader
/// keeps for primitives without one, when no primitive needs it.
#[test]
fn inspect_lists_only_used_materials() {
    let Some(samples) = kagami::testdata::gltf_samples_or_skip("inspect_lists_only_used_materials") else { return };
    let o = run(&["inspect", samples.join("OrientationTest/glTF-Binary/OrientationTest.glb").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(!stdout.contains("glTF default material"), "{stdout}");
    let listed = stdout.lines().filter(|l| l.starts_with("  material ")).count();
    assert!(stdout.lines().next().unwrap().contains(&format!(", {listed} materials,")), "{stdout}");
    assert!(listed > 0);
}

/// Mean display byte (RGB of the PNG) over the pixels the model covers (the EXR's
/// alpha), and how many it covers.
fn covered_mean(args: &[&str], dir: &std::path::Path, tag: &str) -> (f64, usize) {
    let (png, exr) = (dir.join(format!("{tag}.png")), dir.join(format!("{tag}.exr")));
    let mut full = args.to_vec();
    full.extend(["--out", png.to_str().unwrap(), "--exr", exr.to_str().unwrap()]);
    run_ok(&full);
    let f = read_exr(&exr);
    let img = image::open(&png).unwrap().to_rgb8();
    let (mut sum, mut n) = (0.0f64, 0usize);
    for y in 0..f.height {
        for x in 0..f.width {
            if f.px(x, y)[3] > 0.0 {
                sum += img.get_pixel(x, y).0.iter().map(|&c| c as f64).sum::<f64>() / 3.0;
                n += 1;
            }
        }
    }
    (sum / n.max(1) as f64, n)
}

/// Mean display byte over covered pixels at 320x180 before TKM files got the book's
/// shading by default (glTF's standard BRDF, linear colour, the samples' lights: metals lit
/// by two directional lights and no environment come out nearly black), measured on
/// lavapipe: the lantern 15.25/255 (3040 pixels), the shield 25.98/255 (7668). After:
/// 41.9 and 74.7; `--preset 07_03` (the sample, its own camera) gives the lantern 44.1.
const LANTERN_MEAN_BEFORE: f64 = 15.25;
const SHIELD_MEAN_BEFORE: f64 = 25.98;
/// At least this multiple of the old mean: a black or near-black frame fails.
const BRIGHTER_BY: f64 = 2.5;
/// And at least this fraction of the sample's own render of the lantern (`--preset
/// 07_03`): the default looks like the book, not merely brighter than before.
const OF_THE_SAMPLE: f64 = 0.85;

/// TKM files without --preset or --shading get the samples' shading (disney, book colour)
/// under the samples' lights; before, the book's lights were shaded with glTF's standard
/// BRDF and the lantern came out nearly black. The shield is no sample's model: the
/// same default shows it.
#[test]
fn a_book_model_without_a_preset_is_lit() {
    let Some(assets) = kagami::testdata::book_assets_or_skip("a_book_model_without_a_preset_is_lit") else { return };
    let dir = scratch("tkm-default-light");
    let lantern = assets.join("lantern.tkm");
    let (mean, covered) = covered_mean(&["render", lantern.to_str().unwrap(), "--size", "320x180"], &dir, "default");
    let (sample, _) = covered_mean(&["render", lantern.to_str().unwrap(), "--size", "320x180", "--preset", "07_03"], &dir, "sample");
    eprintln!("lantern without a preset: mean {mean:.2}/255 over {covered} covered pixels; --preset 07_03: {sample:.2}");
    assert!(covered > 320 * 180 / 40, "the lantern covers {covered} pixels");
    assert!(mean >= LANTERN_MEAN_BEFORE * BRIGHTER_BY, "mean {mean:.2}/255: not well above the {LANTERN_MEAN_BEFORE}/255 of before");
    assert!(mean >= sample * OF_THE_SAMPLE, "mean {mean:.2}/255, the sample's {sample:.2}/255");
    let shield = assets.join("Shield.tkm");
    let (mean, covered) = covered_mean(&["render", shield.to_str().unwrap(), "--size", "320x180"], &dir, "shield");
    eprintln!("shield without a preset: mean {mean:.2}/255 over {covered} covered pixels");
    assert!(covered > 320 * 180 / 40 && mean >= SHIELD_MEAN_BEFORE * BRIGHTER_BY, "shield: mean {mean:.2}/255 over {covered} pixels");
}

/// The lines of `inspect FILE` for material `name` (its header to the next material).
fn material_block(stdout: &str, name: &str) -> String {
    let at = stdout.find(&format!(" '{name}':\n")).unwrap_or_else(|| panic!("no material '{name}':\n{stdout}"));
    let start = stdout[..at].rfind("  material ").unwrap_or(at);
    let rest = &stdout[start + 2..];
    let end = rest.find("\n  material ").or_else(|| rest.find("\n  extensions")).unwrap_or(rest.len());
    // One space after each label's colon (inspect pads the labels to the longest one,
    // which a new slot changes).
    rest[..end]
        .lines()
        .map(|l| match l.split_once(": ") {
            Some((k, v)) => format!("{k}: {}", v.trim_start()),
            None => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// inspect lists every texture slot kagami reads with the image it names and what was
/// loaded, every factor as the file writes it (values from the files' own JSON), the
/// extensions with what kagami does with each, and a texture that cannot be loaded as
/// MISSING.
#[test]
fn inspect_lists_slots_factors_and_extensions() {
    let Some(samples) = kagami::testdata::gltf_samples_or_skip("inspect_lists_slots_factors_and_extensions") else { return };
    let inspect = |rel: &str| {
        let o = run(&["inspect", samples.join(rel).to_str().unwrap()]);
        (o.status.code(), String::from_utf8_lossy(&o.stdout).to_string(), String::from_utf8_lossy(&o.stderr).to_string())
    };
    let (code, out, err) = inspect("ClearCoatTest/glTF-Binary/ClearCoatTest.glb");
    assert_eq!(code, Some(0), "{err}");
    // Simple_Coated: baseColorFactor [0.5, 0.02, 0.01, 1], roughness 0.44, clearcoat 1 / 0.03.
    let coated = material_block(&out, "Simple_Coated");
    for line in ["base colour factor:", "[0.5, 0.02, 0.01, 1]", "roughness factor: 0.44", "clearcoat factor: 1", "clearcoat roughness factor: 0.03", "alpha mode: OPAQUE", "ior: 1.5 (default)"] {
        assert!(coated.contains(line), "no '{line}' in:\n{coated}");
    }
    for slot in ["base colour:", "metallic-roughness:", "normal:", "occlusion:", "emissive:", "clearcoat:", "clearcoat roughness:", "clearcoat normal:", "sheen colour:", "sheen roughness:", "specular:", "specular colour:"] {
        assert!(coated.lines().any(|l| l.trim_start().starts_with(slot)), "slot {slot} not listed:\n{coated}");
    }
    assert!(material_block(&out, "CoatNorm_Coated").contains("clearcoat normal: image 4 'PlasticWrap_normals' (in the file): 1024x1024"), "{out}");
    assert!(out.contains("KHR_materials_clearcoat (used): supported"), "{out}");
    // Sheen: textures from files beside the .gltf; KHR_texture_transform is required.
    let (code, out, err) = inspect("SheenCloth/glTF/SheenCloth.gltf");
    assert_eq!(code, Some(0), "{err}");
    let cloth = material_block(&out, "SheenClothMat");
    assert!(cloth.contains("sheen colour: image 3 (technicalFabricSmall_sheen_256.png): 256x256"), "{cloth}");
    assert!(cloth.contains("occlusion: image 1 (technicalFabricSmall_orm_256.png)") && cloth.contains("double-sided: yes"), "{cloth}");
    assert!(out.contains("KHR_texture_transform (required): supported"), "{out}");
    // An extension kagami does not read is ignored with a warning; one a file requires is refused.
    let (code, out, _) = inspect("TransmissionTest/glTF-Binary/TransmissionTest.glb");
    assert_eq!(code, Some(0));
    assert!(out.contains("KHR_materials_transmission (used): supported (the forward path"), "{out}");
    // Draco, once refused, is read (a required extension kagami lacks is refused: the
    // unit test of inspect's extension_status).
    let (code, out, err) = inspect("Duck/glTF-Draco/Duck.gltf");
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("KHR_draco_mesh_compression (required): supported"), "{out}");
    // A generated scene whose albedo file is gone: MISSING, with the file's URI.
    let dir = scratch("inspect-missing");
    let paths = kagami::scene::gltf::testgen::write_test_scenes(&dir).expect("test scenes written");
    std::fs::remove_file(dir.join("albedo.png")).unwrap();
    let o = run(&["inspect", paths[0].to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    let quad = material_block(&out, "quad");
    assert!(quad.contains("base colour: MISSING image 0 (albedo.png)"), "{quad}");
    assert!(quad.contains("normal: image 1 (normal%20map.png): 4x4 Rgba8, 3 mips") && quad.contains("normal scale: 0.5"), "{quad}");
    assert!(quad.contains("metallic factor: 0.8") && quad.contains("roughness factor: 0.5"), "{quad}");
}
