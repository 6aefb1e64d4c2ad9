//! Pipeline variants: a scene drawn with pipelines specialized to each material's maps
//! and the light count equals the same scene drawn with the all-features pipeline.

mod common;
use common::*;

/// Specialization removes texture reads of default textures whose values are exact
/// (white, zero) and fixes the loop bound: the arithmetic is the same up to the
/// compiler's reassociation, a few fp32 ulps.
const SPECIALIZED_REL: f32 = 1e-5;

#[test]
fn specialized_pipelines_draw_what_the_all_features_pipeline_draws() {
    let dir = scratch("variants");
    for shading in ["lambert", "simple", "disney", "standard", "frostbite"] {
        let a = dir.join(format!("{shading}-special.exr"));
        let b = dir.join(format!("{shading}-generic.exr"));
        let out = run_ok(&["render", "spheres", "--shading", shading, "--size", "320x180", "--exr", a.to_str().unwrap(), "--out", dir.join("a.png").to_str().unwrap(), "--stats"]);
        let stats = String::from_utf8_lossy(&out.stdout);
        assert!(stats.contains("maps [t0 t2] 2 lights") && stats.contains("maps [t0 t1 t2] 2 lights"), "variants not listed: {stats}");
        let out = run_ok(&[
            "render", "spheres", "--shading", shading, "--size", "320x180", "--no-specialize", "--exr", b.to_str().unwrap(), "--out", dir.join("b.png").to_str().unwrap(), "--stats",
        ]);
        assert!(String::from_utf8_lossy(&out.stdout).contains("n lights (loop)"));
        let (fa, fb) = (read_exr(&a), read_exr(&b));
        for (i, (x, y)) in fa.rgba.iter().zip(&fb.rgba).enumerate() {
            assert!((x - y).abs() <= SPECIALIZED_REL * x.abs().max(y.abs()) + 1e-7, "{shading}: value {i}: specialized {x} vs all-features {y}");
        }
    }
}

#[test]
fn the_pipeline_cache_is_written_reused_and_a_foreign_one_ignored() {
    let dir = scratch("pipeline-cache");
    let cache = dir.join("cache.bin");
    let png = dir.join("f.png");
    let args = |c: &std::path::Path| {
        vec!["render".to_string(), "sphere".into(), "--size".into(), "32x32".into(), "--stats".into(), "--pipeline-cache".into(), c.to_str().unwrap().into(), "--out".into(), png.to_str().unwrap().into()]
    };
    let run_args = |a: Vec<String>| {
        let refs: Vec<&str> = a.iter().map(|s| s.as_str()).collect();
        String::from_utf8_lossy(&run_ok(&refs).stdout).into_owned()
    };
    assert!(run_args(args(&cache)).contains("(new)"));
    assert!(cache.exists(), "the cache was not written");
    assert!(run_args(args(&cache)).contains("(loaded)"), "the cache was not used");
    // A file of another device or garbage: ignored, no validation message.
    std::fs::write(&cache, vec![7u8; 64]).unwrap();
    assert!(run_args(args(&cache)).contains("(new)"));
    let none = std::path::PathBuf::from("none");
    assert!(run_args(args(&none)).contains("pipeline cache off"));
}

/// The fp16 shading variant draws the default scene as the fp32 one does, to within 8-bit
/// rounding: fp16's median relative error (~1e-3, the probe) moves a displayed value by
/// about a quarter of a step, so a pixel rarely differs by more than one step. Measured on
/// lavapipe at 320x180: at most 0.017% of pixels more than 1/255 apart, 4/255 at most.
/// The corrected model is compared at smoothness 0.5: above 0.911 fp16 clamps the
/// roughness to 0.089 (against 0.045) by design, which changes mirror highlights.
#[test]
fn fp16_shading_matches_fp32_within_display_rounding() {
    let dir = scratch("fp16-vs-fp32");
    for (model, extra) in [("lambert", None), ("simple", None), ("disney", None), ("standard", Some("--smoothness=0.5")), ("frostbite", Some("--smoothness=0.5"))] {
        let mut frames = Vec::new();
        for precision in ["f32", "f16"] {
            let png = dir.join(format!("{model}-{precision}.png"));
            let mut args = vec!["render", "spheres", "--shading", model, "--size", "320x180", "--precision", precision, "--out", png.to_str().unwrap()];
            args.extend(extra);
            run_ok(&args);
            frames.push(image::open(&png).expect("PNG").to_rgb8().into_raw());
        }
        let (a, b) = (&frames[0], &frames[1]);
        let diffs: Vec<u8> = a.chunks(3).zip(b.chunks(3)).map(|(p, q)| (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap()).collect();
        let over_one = diffs.iter().filter(|&&d| d > 1).count() as f64 / diffs.len() as f64;
        let max = *diffs.iter().max().unwrap();
        assert!(over_one <= 1e-3 && max <= 8, "{model}: {:.3}% of pixels differ by more than 1/255, max {max}/255", over_one * 100.0);
        assert!(diffs.iter().any(|&d| d > 0), "{model}: fp16 and fp32 frames are identical: is the fp16 variant built?");
    }
}

/// The lean mesh.frag variants (model and environment baked in, the largest features
/// baked off: build.rs) draw bit for bit what the full shader draws with the same
/// specialization constants, for every model, with and without the environment; and
/// `--stats` names the lean shader the pipelines were built from.
#[test]
fn lean_variants_draw_what_the_full_shader_draws_bit_for_bit() {
    let dir = scratch("lean-variants");
    for shading in ["lambert", "simple", "disney", "standard", "frostbite"] {
        for env in ["none", "studio"] {
            let mut frames = Vec::new();
            for full in [false, true] {
                let exr = dir.join(format!("{shading}-{env}-{full}.exr"));
                let png = dir.join(format!("{shading}-{env}-{full}.png"));
                let mut args = vec!["render", "spheres", "--shading", shading, "--env", env, "--size", "96x64", "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap(), "--stats"];
                if full {
                    args.push("--full-shaders");
                }
                let stats = String::from_utf8_lossy(&run_ok(&args).stdout).into_owned();
                let lean = format!("(mesh.lean-{shading}{}.frag)", if env == "none" { "" } else { "-env" });
                let built = stats.lines().find(|l| l.starts_with("pipelines:")).unwrap_or_else(|| panic!("no pipelines line: {stats}")).to_string();
                assert_eq!(built.contains(&lean), !full, "{shading}, env {env}, full {full}: {built}");
                assert_eq!(built.contains("mesh.lean-"), !full, "{built}");
                frames.push((std::fs::read(&exr).unwrap(), std::fs::read(&png).unwrap()));
            }
            assert!(frames[0].0 == frames[1].0, "{shading}, env {env}: the lean variant's EXR differs from the full shader's");
            assert!(frames[0].1 == frames[1].1, "{shading}, env {env}: the lean variant's PNG differs from the full shader's");
        }
    }
}
