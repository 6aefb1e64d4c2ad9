//! KHR_materials_variants: `--variant NAME|INDEX` (and the scenario field `variant`)
//! draws each primitive with its mapping's material; `inspect` lists the variants; a
//! variant the file lacks is an error naming the file and the variants it has.

mod common;
use common::gltf_builder::Gltf;
use common::*;
use serde_json::json;

/// A quad whose own material is unlit red, mapped to unlit blue under variant 0
/// ("blue") and to unlit green under variant 1 ("green"); a second quad with no mapping
/// stays grey under every variant.
fn scene(dir: &std::path::Path) -> std::path::PathBuf {
    let mut g = Gltf::default();
    let unlit = |c: [f64; 3]| json!({"pbrMetallicRoughness": {"baseColorFactor": [c[0], c[1], c[2], 1.0]}, "extensions": {"KHR_materials_unlit": {}}});
    let red = g.material(unlit([1.0, 0.0, 0.0]));
    let blue = g.material(unlit([0.0, 0.0, 1.0]));
    let green = g.material(unlit([0.0, 1.0, 0.0]));
    let grey = g.material(unlit([0.5, 0.5, 0.5]));
    let left = g.quad((-1.0, -1.0, 0.0, 1.0), 0.0, red, &[]);
    g.quad((0.0, -1.0, 1.0, 1.0), 0.0, grey, &[]);
    g.primitive_extension(left, "KHR_materials_variants", json!({"mappings": [{"material": blue, "variants": [0]}, {"material": green, "variants": [1]}]}));
    g.extensions = json!({"KHR_materials_variants": {"variants": [{"name": "blue"}, {"name": "green"}]}});
    g.extensions_used = vec!["KHR_materials_unlit".into(), "KHR_materials_variants".into()];
    let path = dir.join("variants.gltf");
    g.write(&path);
    path
}

fn render(dir: &std::path::Path, file: &std::path::Path, variant: Option<&str>) -> ([f32; 4], [f32; 4]) {
    let exr = dir.join("f.exr");
    let mut args = vec!["render", file.to_str().unwrap(), "--size", "8x8", "--camera", "eye=0,0,1,target=0,0,0,up=0,1,0", "--fov", "90", "--env", "none", "--exr", exr.to_str().unwrap()];
    let png = dir.join("f.png");
    args.extend(["--out", png.to_str().unwrap()]);
    if let Some(v) = variant {
        args.extend(["--variant", v]);
    }
    let out = run_ok(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("warning"), "{stderr}");
    let f = read_exr(&exr);
    (f.px(2, 4), f.px(6, 4))
}

#[test]
fn a_variant_draws_its_mapped_materials_and_the_default_keeps_each_primitives_own() {
    let dir = scratch("material-variants");
    let file = scene(&dir);
    let near = |p: [f32; 4], c: [f32; 3]| (0..3).all(|k| (p[k] - c[k]).abs() < 1e-3);
    let grey = [0.5, 0.5, 0.5];
    for (variant, left) in [(None, [1.0, 0.0, 0.0]), (Some("blue"), [0.0, 0.0, 1.0]), (Some("0"), [0.0, 0.0, 1.0]), (Some("green"), [0.0, 1.0, 0.0]), (Some("1"), [0.0, 1.0, 0.0])] {
        let (l, r) = render(&dir, &file, variant);
        assert!(near(l, left), "--variant {variant:?}: the mapped quad reads {l:?}, not {left:?}");
        assert!(near(r, grey), "--variant {variant:?}: the unmapped quad reads {r:?}, not its own grey");
    }
}

#[test]
fn an_unknown_variant_is_an_error_naming_the_file_and_the_variants() {
    let dir = scratch("material-variants-bad");
    let file = scene(&dir);
    for bad in ["red", "2"] {
        let out = run(&["render", file.to_str().unwrap(), "--size", "8x8", "--variant", bad, "--out", dir.join("f.png").to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("variants.gltf") && stderr.contains(&format!("--variant {bad}: no such variant")) && stderr.contains("0 'blue', 1 'green'"), "{stderr}");
    }
    // A built-in scene has no variants.
    let out = run(&["render", "spheres", "--variant", "blue", "--out", dir.join("g.png").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--variant"));
}

#[test]
fn inspect_lists_the_variants_and_a_scenario_picks_one() {
    let dir = scratch("material-variants-inspect");
    let file = scene(&dir);
    let out = run(&["inspect", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("material variants: 2") && text.contains("0 'blue': 1 primitive(s) mapped") && text.contains("1 'green': 1 primitive(s) mapped"), "{text}");
    assert!(text.contains("KHR_materials_variants (used): supported"), "{text}");
    // A scenario file's `variant` field.
    let suite = dir.join("suite.json");
    let scenarios = json!({"scenarios": [{"name": "green", "model": file.to_str().unwrap(), "dimensions": {"width": 8, "height": 8}, "variant": "green", "lighting": "none",
        "target": {"x": 0, "y": 0, "z": 0}, "orbit": {"theta": 0, "phi": 90, "radius": 1}, "verticalFoV": 90}]});
    std::fs::write(&suite, serde_json::to_vec_pretty(&scenarios).unwrap()).unwrap();
    let out_dir = dir.join("out");
    let out = run(&["batch", suite.to_str().unwrap(), "--out", out_dir.to_str().unwrap(), "--update", "--goldens", dir.join("goldens").to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}\n{}", String::from_utf8_lossy(&out.stdout));
    let img = image::open(out_dir.join("green.png")).expect("the scenario's frame").to_rgb8();
    let p = img.get_pixel(2, 4).0;
    assert!(p[1] > 200 && p[0] < 60 && p[2] < 60, "the scenario's variant draws green (its own material is red): {p:?}");
}
