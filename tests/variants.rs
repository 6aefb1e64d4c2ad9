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
    for shading in ["lambert", "simple", "disney", "standard"] {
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
