//! `kagami report` on a small scene: it completes under validation, its CSV has one row
//! per model and setting with finite numbers, the plot exists, and MSAA reduces the error
//! on the sphere's silhouette; the compute path's row has msaa1's error (the same frame).

mod common;

use std::collections::HashMap;

/// Settings the report measures; MSAA counts a device lacks are skipped (with a note), and
/// fp16 on a device without shaderFloat16.
const SETTINGS: [&str; 9] = ["msaa1", "fp16", "compute", "msaa2", "msaa4", "msaa8", "ssaa2x2", "ssaa3x3", "ssaa4x4"];
const MODELS: [&str; 5] = ["lambert", "simple", "disney", "standard", "frostbite"];

#[test]
fn report_on_the_sphere_measures_every_model_and_setting() {
    let dir = common::scratch("report_sphere");
    let out = dir.to_str().unwrap();
    let run = common::run_ok(&["report", "sphere", "--size", "64x64", "--frames", "3", "--out", out]);
    let stderr = String::from_utf8_lossy(&run.stderr);

    let csv = std::fs::read_to_string(dir.join("report.csv")).expect("report.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header line").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();

    // One row per model × setting the device supports; a skipped setting is noted.
    let measured: Vec<&str> = SETTINGS.iter().copied().filter(|s| !stderr.contains(&format!("{s}: device "))).collect();
    assert!(measured.contains(&"msaa1") && measured.contains(&"msaa4"), "MSAA 1 and 4 are required of every Vulkan device");
    assert_eq!(rows.len(), MODELS.len() * measured.len(), "rows:\n{csv}");
    for m in MODELS {
        for s in &measured {
            let n = rows.iter().filter(|r| r[col("model")] == m && r[col("setting")] == *s).count();
            assert_eq!(n, 1, "{m}/{s} appears {n} times");
        }
    }
    for r in &rows {
        assert_eq!(r.len(), header.len(), "{r:?}");
        for name in ["gpu_ms_median", "downsample_ms", "display_rmse", "rmse", "max_abs", "silhouette_rmse", "flip_mean", "arithmetic_max_rel", "arithmetic_median_rel"] {
            let v: f64 = r[col(name)].parse().unwrap_or_else(|_| panic!("{name} = '{}' is not a number", r[col(name)]));
            assert!(v.is_finite() && v >= 0.0, "{name} = {v} in {r:?}");
        }
        let flip: f64 = r[col("flip_mean")].parse().unwrap();
        assert!(flip <= 1.0, "FLIP {flip} > 1");
    }

    // The sphere against black: its silhouette is where MSAA acts. Each model's silhouette
    // error with 4 samples must fall below the single-sample one.
    let value = |m: &str, s: &str, name: &str| -> f64 {
        let r = rows.iter().find(|r| r[col("model")] == m && r[col("setting")] == s).unwrap();
        r[col(name)].parse().unwrap()
    };
    // fp16 shading really is fp16: its typical arithmetic error is above fp32's and of
    // the order of fp16's unit round-off (2^-11 = 4.9e-4), far below 1e-2.
    if measured.contains(&"fp16") {
        for m in MODELS {
            let (f32_median, f16_median) = (value(m, "msaa1", "arithmetic_median_rel"), value(m, "fp16", "arithmetic_median_rel"));
            assert!(f16_median > f32_median && f16_median > 1e-5 && f16_median < 1e-2, "{m}: median rel error fp32 {f32_median}, fp16 {f16_median}");
        }
    }
    let mut ratios = HashMap::new();
    for m in MODELS {
        let (one, four) = (value(m, "msaa1", "silhouette_rmse"), value(m, "msaa4", "silhouette_rmse"));
        assert!(four < one, "{m}: silhouette RMSE with MSAA 4 ({four}) is not below MSAA 1 ({one})");
        ratios.insert(m, four / one);
    }
    // Where the silhouette is bright (lambert: N·L lit rim) it dominates the whole frame's error too.
    assert!(value("lambert", "msaa4", "rmse") < value("lambert", "msaa1", "rmse"), "lambert RMSE: MSAA 4 not below MSAA 1");
    // Supersampling 4×4 is closer to the 8×8 reference than 2×2.
    for m in MODELS {
        assert!(value(m, "ssaa4x4", "rmse") < value(m, "ssaa2x2", "rmse"), "{m}: ssaa4x4 RMSE not below ssaa2x2");
    }
    eprintln!("silhouette RMSE ratio MSAA 4 / MSAA 1: {ratios:?}");
    // The displayed image's error falls with supersampling for every model (MSAA does
    // not shade more samples: on `simple` its resolve moves the error, see the
    // silhouette check above, rather than lowering it).
    for m in MODELS {
        let d = |s| value(m, s, "display_rmse");
        assert!(d("ssaa4x4") < d("ssaa2x2") && d("ssaa2x2") < d("msaa1"), "{m}: display RMSE does not fall with supersampling");
    }
    // The compute path (the visibility buffer) draws msaa1's frame up to a sub-pixel shift
    // of its shading points (common::VISBUF_SHIFT_PX): by the triangle inequality the two
    // RMSEs differ by at most the RMS of the frames' difference, which on this untextured
    // sphere tests/compute_path.rs bounds by the shift times the frame's gradient. Against
    // the RMSE itself that is the shift's share of a pixel (1/256) at most; measured on
    // lavapipe: 1.1e-5 relative.
    for m in MODELS {
        let (forward, compute) = (value(m, "msaa1", "rmse"), value(m, "compute", "rmse"));
        assert!((forward - compute).abs() <= common::VISBUF_SHIFT_PX as f64 * forward, "{m}: RMSE forward {forward}, compute {compute}");
    }

    let png = image::open(dir.join("report.png")).expect("report.png is a PNG");
    assert!(png.width() >= 640 && png.height() >= 400);
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    assert!(md.contains("| lambert | msaa1 |"), "{md}");
}

/// The case: `standard` on the spheres, where a few mirror-highlight pixels (HDR
/// values in the hundreds, which a sample hits or misses) made the linear RMSE rise with
/// quality (msaa1 0.18, msaa4 1.18, ssaa3x3 2.87). The error the report leads with, on the
/// displayed image, falls with every step of supersampling.
#[test]
fn the_reported_error_falls_with_quality_on_the_spheres() {
    let dir = common::scratch("report_spheres");
    common::run_ok(&["report", "spheres", "--size", "160x90", "--frames", "1", "--warmup", "0", "--out", dir.to_str().unwrap()]);
    let csv = std::fs::read_to_string(dir.join("report.csv")).expect("report.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let d = |s: &str| -> f64 {
        rows.iter().find(|r| r[col("model")] == "standard" && r[col("setting")] == s).map(|r| r[col("display_rmse")].parse().unwrap()).unwrap()
    };
    let chain = [d("msaa1"), d("ssaa2x2"), d("ssaa3x3"), d("ssaa4x4")];
    assert!(chain.windows(2).all(|w| w[1] < w[0]), "standard display RMSE msaa1, ssaa2x2..4x4: {chain:?}");
    assert!(d("msaa4") < d("msaa1"));
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("display RMSE") && md.contains("it falls as quality rises"), "report.md does not say which error it reports");
}

/// `--reference path=SPP`: every row is scored against the path tracer's frame, whose
/// noise floor report.md names per model; no row's linear RMSE can be below it (the
/// error against a noisy reference carries the reference's own noise).
#[test]
fn report_against_the_path_tracer_names_its_noise_floor() {
    let dir = common::scratch("report_path_reference");
    common::run_ok(&["report", "sphere", "--size", "32x18", "--frames", "1", "--warmup", "0", "--reference", "path=16", "--out", dir.to_str().unwrap()]);
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    assert!(md.contains("Errors are against the path tracer's frame (16 spp"), "report.md does not say what it scores against:\n{md}");
    let csv = std::fs::read_to_string(dir.join("report.csv")).expect("report.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    for model in MODELS {
        let note = md.lines().find(|l| l.starts_with(&format!("- sphere/{model}: the reference is path-traced, 16 spp"))).unwrap_or_else(|| panic!("no noise note for {model}:\n{md}"));
        let floor: f64 = note.rsplit("is ").next().and_then(|t| t.split(',').next()).and_then(|v| v.trim().parse().ok()).unwrap_or_else(|| panic!("no noise value in '{note}'"));
        assert!(floor > 0.0 && floor.is_finite(), "{model}: noise floor {floor}");
        for r in rows.iter().filter(|r| r[col("model")] == model) {
            let rmse: f64 = r[col("rmse")].parse().expect("rmse");
            assert!(rmse >= 0.8 * floor, "{model}/{}: linear RMSE {rmse} is below the reference's own noise {floor}", r[col("setting")]);
        }
    }
}

/// `report FILE --images` writes the frames into OUT/images under the model's name: a
/// model path used as the name put them beside the model (an absolute path joined onto
/// OUT/images is that path), and the dots in the name made every setting's frame
/// overwrite one `MODEL.png` there. `--time` poses the model (a built-in scene has no
/// animations: an error).
#[test]
fn report_images_of_a_model_file_go_into_the_out_folder() {
    let dir = common::scratch("report-model-images");
    let models = dir.join("models");
    std::fs::create_dir_all(&models).unwrap();
    let model = models.join("test.scene.glb");
    std::fs::write(&model, kagami::scene::gltf::testgen::glb_bytes()).unwrap();
    let out = dir.join("out");
    common::run_ok(&["report", model.to_str().unwrap(), "--size", "16x9", "--frames", "1", "--warmup", "0", "--images", "--out", out.to_str().unwrap()]);
    let beside: Vec<String> = std::fs::read_dir(&models).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(beside, ["test.scene.glb"], "the report wrote beside the model");
    let images: Vec<String> = std::fs::read_dir(out.join("images")).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(images.iter().any(|n| n == "test_scene_standard_msaa1.png") && images.iter().any(|n| n == "test_scene_standard_msaa1_error.png"), "{images:?}");
    let bad = common::run(&["report", "spheres", "--time", "1", "--out", out.to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(2), "{}", String::from_utf8_lossy(&bad.stderr));
}
