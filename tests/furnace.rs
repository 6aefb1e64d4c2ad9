//! The white furnace on the GPU against the CPU mirror, for every model at three
//! smoothness values, and the chapter's energy claims as numbers.

mod common;
use common::*;

/// GPU vs the mirror on the same nodes: fp32 shading of 8192 lights summed in f64;
/// each term is good to ~1e-7 relative (the probe), their sum to a few 1e-6.
const SHADING_TOLERANCE: f64 = 1e-5;

fn furnace(model: &str, smoothness: f64) -> serde_json::Value {
    let s = smoothness.to_string();
    let out = run_ok(&["furnace", "--json", "--shading", model, "--smoothness", &s, "--metallic", "0", "--albedo", "1"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("furnace --json prints JSON");
    v["result"].clone()
}

fn rows(v: &serde_json::Value) -> Vec<(f64, f64, f64, f64, f64)> {
    v["rows"]
        .as_array()
        .expect("rows")
        .iter()
        .map(|r| {
            let f = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{k} missing in {r}"));
            (f("mu"), f("cpu"), f("gpu"), f("cpu_same_nodes"), f("node_error"))
        })
        .collect()
}

#[test]
fn gpu_furnace_agrees_with_the_mirror() {
    for model in ["lambert", "simple", "disney", "standard", "frostbite"] {
        for smoothness in [0.25, 0.5, 0.75] {
            let v = furnace(model, smoothness);
            for (mu, cpu, gpu, same, node_error) in rows(&v) {
                assert!(gpu.is_finite() && cpu.is_finite());
                assert!((gpu - same).abs() <= SHADING_TOLERANCE, "{model} s={smoothness} mu={mu}: gpu {gpu} vs mirror on the same nodes {same}");
                assert!((gpu - cpu).abs() <= node_error.abs() + SHADING_TOLERANCE, "{model} s={smoothness} mu={mu}: gpu {gpu} vs cpu {cpu}");
            }
        }
    }
}

#[test]
fn the_chapters_energy_claims() {
    // Normalized Lambert integrates to the albedo (to 1e-4: π vs the book's 3.1415926).
    for (_, cpu, gpu, ..) in rows(&furnace("lambert", 0.5)) {
        assert!((cpu - 1.0).abs() < 1e-4 && (gpu - 1.0).abs() < 1e-4);
    }
    // frostbite (the first corrected model) never reflects more than arrives.
    for s in [0.25, 0.5, 0.75] {
        for (mu, cpu, ..) in rows(&furnace("frostbite", s)) {
            assert!(cpu <= 1.0 + 1e-4, "frostbite s={s} mu={mu}: E = {cpu}");
        }
    }
    // standard is the glTF 2.0 BRDF as the spec writes it: a rough white dielectric
    // facing the view keeps 97% (Lambert minus the 4% Fresnel, plus what the specular
    // lobe returns), 1.6x frostbite's; and at grazing views it reflects more than arrives,
    // because fresnel_mix weights the Lambert base by 1 - F(V.H) per light direction while
    // the specular lobe reflects the grazing Fresnel (docs/energy.md records the table).
    let rough = rows(&furnace("standard", 0.25));
    let frost = rows(&furnace("frostbite", 0.25));
    assert!((rough[0].1 - 0.9850).abs() < 1e-3 && (rough[0].2 - 0.9850).abs() < 1e-3, "{:?}", rough[0]);
    assert!(rough[0].1 / frost[0].1 > 1.4, "standard {} vs frostbite {}", rough[0].1, frost[0].1);
    let smooth = rows(&furnace("standard", 0.75));
    let at = |mu: f64| smooth.iter().find(|r| r.0 == mu).map(|r| r.1).expect("mu row");
    assert!((at(0.1) - 1.3517).abs() < 1e-3, "{}", at(0.1));
    // Sample_07_03 (Disney diffuse, Frostbite renormalization, fixed roughness 0.5) gains
    // energy at grazing views: recorded values at smoothness 0.5.
    let disney = rows(&furnace("disney", 0.5));
    let at = |mu: f64| disney.iter().find(|r| r.0 == mu).map(|r| r.1).expect("mu row");
    assert!((at(0.1) - 1.0440).abs() < 1e-3, "{}", at(0.1));
    assert!((at(0.01) - 1.0807).abs() < 1e-3, "{}", at(0.01));
    // Sample_07_02 loses energy at normal incidence: E(1) = 0.6924 at smoothness 0.5.
    let simple = rows(&furnace("simple", 0.5));
    assert!((simple[0].1 - 0.6924).abs() < 1e-3, "{}", simple[0].1);
}
