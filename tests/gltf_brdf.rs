//! The glTF 2.0 BRDF (`standard`) on the GPU: the spec mixes the dielectric and the metal
//! BRDFs linearly by metallic (Appendix B: mix(dielectric_brdf, metal_brdf, metallic)),
//! so a material of metallic m must render, in linear EXR values, as (1 − m) × the
//! metallic-0 render + m × the metallic-1 render. `frostbite`, which mixes f0 instead,
//! must not (the check can fail).

mod common;
use common::*;

/// fp32 shading of the three renders, each a sum of a few dozen rounded operations, and
/// the f32 arithmetic of the mix: a few ulps of values of order 1.
const MIX_REL: f64 = 1e-5;
const MIX_ABS: f64 = 1e-6;

fn render(dir: &std::path::Path, model: &str, metallic: f64) -> Frame {
    let exr = dir.join(format!("{model}-{metallic}.exr"));
    let m = format!("--metallic={metallic}");
    run_ok(&[
        "render", "sphere", "--shading", model, "--size", "96x96", "--albedo", "0.9,0.5,0.2", "--smoothness=0.6", &m, "--light", "dir=-0.4,-0.5,-1,color=3",
        "--ambient", "0.1,0.1,0.1", "--exr", exr.to_str().unwrap(), "--out", dir.join("f.png").to_str().unwrap(),
        // The BRDF alone: GTAO's multi-bounce fit scales the ambient term by a cubic in
        // the diffuse albedo, which metallic changes, so with it the mix is not linear.
        "--ao", "off",
    ]);
    read_exr(&exr)
}

/// Largest |f_m − ((1 − m) f_0 + m f_1)| over the covered pixels, relative to the tolerance.
fn worst_mix_error(dir: &std::path::Path, model: &str, m: f64) -> (f64, f64) {
    let (f0, f1, fm) = (render(dir, model, 0.0), render(dir, model, 1.0), render(dir, model, m));
    let (mut worst_ratio, mut worst_abs, mut covered) = (0.0f64, 0.0f64, 0);
    for i in 0..fm.rgba.len() / 4 {
        if fm.rgba[4 * i + 3] != 1.0 {
            continue;
        }
        covered += 1;
        for c in 0..3 {
            let (a, b, x) = (f0.rgba[4 * i + c] as f64, f1.rgba[4 * i + c] as f64, fm.rgba[4 * i + c] as f64);
            let want = (1.0 - m) * a + m * b;
            let err = (x - want).abs();
            worst_abs = worst_abs.max(err);
            worst_ratio = worst_ratio.max(err / (MIX_REL * want.abs() + MIX_ABS));
        }
    }
    assert!(covered > 3000, "{model}: only {covered} covered pixels");
    (worst_ratio, worst_abs)
}

#[test]
fn a_partly_metallic_material_is_the_linear_mix_of_dielectric_and_metal() {
    let dir = scratch("gltf-brdf-metallic-mix");
    for m in [0.17, 0.5, 0.83] {
        let (ratio, abs) = worst_mix_error(&dir, "standard", m);
        eprintln!("standard metallic {m}: largest deviation from the linear mix {abs:.3e} ({ratio:.2} of the tolerance)");
        assert!(ratio <= 1.0, "standard metallic {m}: {abs:e} from (1 - m) f0 + m f1");
    }
    // The check can fail: frostbite mixes f0 = lerp(0.04, base, m) and weights the
    // diffuse by the mixed Fresnel, which is not linear in m.
    let (ratio, abs) = worst_mix_error(&dir, "frostbite", 0.5);
    assert!(ratio > 100.0, "frostbite at metallic 0.5 is the linear mix to {abs:e}: the test cannot tell");
}
