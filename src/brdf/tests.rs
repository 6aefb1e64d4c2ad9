//! CPU tests of the BRDFs: quadrature accuracy, directional albedo (furnace
//! bound and the book models' recorded gains), reciprocity, and the guards
//! against the literal Direct3D reading. `cargo test --release brdf -- --nocapture`
//! prints the tables that docs/energy.md records.

use super::quadrature::{albedo_surface, directional_albedo_split};
use super::*;

/// Accuracy the brief asks of E(mu): a quadrature and the same one at twice the
/// resolution in each direction must agree to this.
const QUAD_TOL: f64 = 1e-4;
/// Recorded book values are checked to this: QUAD_TOL of quadrature error plus
/// the 6-decimal rounding of the recorded numbers, with a 2x margin.
const RECORD_TOL: f64 = 2e-4;
/// Reciprocity of lambert and standard: f64 rounding of a few dozen operations
/// (~1e-15) with three decades of margin.
const RECIPROCITY_TOL: f64 = 1e-12;
/// Guarded == literal D3D, relative: the two differ only in operation order
/// (pow5 vs pow, a comparison for a division), a few ulp.
const GUARD_REL_TOL: f64 = 1e-12;
/// ... or absolutely below f64's smallest normal, where the literal's exp()
/// returns subnormal crumbs that the guard rounds to 0.
const GUARD_ABS_FLOOR: f64 = f64::MIN_POSITIVE;

const MUS: [f64; 5] = [1.0, 0.7, 0.3, 0.1, 0.01];
const SMOOTHNESS: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];

/// E(mu) at the resolution (n, 2n) that resolves the case, and the difference
/// to the same estimate at (n/2, n): the quadrature's error bound. The integrands
/// have kinks along curves (the book's G = min(...), the horizon cut of the
/// specular lobe), so the error falls as N^-2 and grazing views need more nodes.
/// * Lambert is a polynomial in cos(theta): 32 nodes are exact.
/// * standard at smoothness 1 (alpha = 0.002), and at 0.75 (alpha = 0.0625) for
///   grazing views, has a lobe narrower than the hemisphere nodes: the
///   GGX-warped half-vector quadrature resolves it.
fn estimate(model: ShadingModel, s: f64, m: f64, mu: f64) -> (f64, f64) {
    let standard = model.is_gltf();
    let split = standard && (s >= 1.0 || (s >= 0.75 && mu <= 0.1));
    let n = match model {
        ShadingModel::Lambert => 32,
        _ if split && mu <= 0.01 && s < 1.0 => 2048,
        _ if split || (standard && mu <= 0.1) => 1024,
        _ if standard && s >= 0.75 => 512,
        _ if mu <= 0.01 => 1024,
        _ if mu <= 0.1 => 512,
        _ => 256,
    };
    let e = |n: usize| {
        if split {
            let (d, sp) = directional_albedo_split(model, s, m, 1.0, mu, n, 2 * n);
            d + sp
        } else {
            directional_albedo(model, s, m, 1.0, mu, n, 2 * n)
        }
    };
    let (lo, hi) = (e(n / 2), e(n));
    (hi, (hi - lo).abs())
}

/// E(mu) of simple (07_02) and disney (07_03), albedo 1 (metallic has no effect
/// there: lerp(1, albedo, metallic) = 1), rows smoothness 0..1, columns MUS.
const SIMPLE_E: [[f64; 5]; 5] = [
    [0.666746, 0.470092, 0.247162, 0.232828, 0.299794],
    [0.679577, 0.578224, 0.466862, 0.475237, 0.533639],
    [0.692408, 0.686355, 0.686562, 0.717645, 0.767484],
    [0.705240, 0.794487, 0.906262, 0.960053, 1.001329],
    [0.718071, 0.902619, 1.125961, 1.202462, 1.235174],
];
const DISNEY_E: [[f64; 5]; 5] = [
    [0.826258, 0.828095, 0.849922, 0.885525, 0.926086],
    [0.799211, 0.846726, 0.918932, 0.964759, 1.003358],
    [0.772164, 0.865357, 0.987942, 1.043993, 1.080630],
    [0.745118, 0.883988, 1.056951, 1.123227, 1.157902],
    [0.718071, 0.902619, 1.125961, 1.202462, 1.235174],
];

/// E(mu) of frostbite (the first corrected model), albedo 1, [metallic 0, 1][smoothness][mu].
const FROSTBITE_E: [[[f64; 5]; 5]; 2] = [
    [
        [0.609325, 0.611257, 0.583280, 0.379057, 0.122577],
        [0.688234, 0.688591, 0.625669, 0.383587, 0.150729],
        [0.763599, 0.763857, 0.684421, 0.429069, 0.245683],
        [0.828330, 0.827887, 0.775697, 0.618583, 0.529988],
        [0.877287, 0.875623, 0.789641, 0.760904, 0.927580],
    ],
    [
        [0.306853, 0.378888, 0.560099, 0.760210, 0.953849],
        [0.626886, 0.636447, 0.721728, 0.848356, 0.971950],
        [0.915812, 0.885336, 0.837906, 0.891622, 0.981968],
        [0.995688, 0.993168, 0.971596, 0.896779, 0.966653],
        [0.999996, 0.999994, 0.999975, 0.999783, 0.975662],
    ],
];
/// E(mu) of standard (the glTF 2.0 BRDF), albedo 1, [metallic 0, 1][smoothness][mu].
/// The metal rows equal frostbite's (the same conductor lobe); the dielectric rows
/// exceed 1 at grazing views: the spec's fresnel_mix weights the Lambert base by
/// 1 - F(V.H) per light direction, which stays near 0.96 for most of them while the
/// specular lobe reflects up to F(N.V) of a grazing view.
const STANDARD_E: [[[f64; 5]; 5]; 2] = [
    [
        [0.972228, 0.974283, 0.980069, 0.993156, 1.012948],
        [0.985043, 0.986048, 0.999976, 1.024249, 1.047940],
        [0.996580, 0.998055, 1.045826, 1.109605, 1.152141],
        [0.999752, 1.001131, 1.133393, 1.351664, 1.447978],
        [0.999921, 1.000599, 1.150882, 1.546082, 1.856648],
    ],
    FROSTBITE_E[1],
];

#[test]
fn gauss_legendre_is_exact_for_polynomials() {
    for n in [1usize, 2, 5, 8, 16] {
        let nodes = gauss_legendre(n);
        assert_eq!(nodes.len(), n);
        for k in 0..2 * n {
            let exact = if k % 2 == 0 {
                2.0 / (k as f64 + 1.0)
            } else {
                0.0
            };
            let q: f64 = nodes.iter().map(|&(x, w)| w * x.powi(k as i32)).sum();
            assert!((q - exact).abs() < 1e-13, "n={n} k={k}: {q} vs {exact}");
        }
    }
    let wsum: f64 = gauss_legendre(1024).iter().map(|p| p.1).sum();
    assert!((wsum - 2.0).abs() < 1e-12, "{wsum}");
}

#[test]
fn hemisphere_weights_are_solid_angles() {
    let q = hemisphere_quadrature(16, 32);
    assert_eq!(q.len(), 16 * 32);
    let w: f64 = q.iter().map(|p| p.1).sum();
    let wc: f64 = q.iter().map(|p| p.1 * p.0.z).sum();
    assert!((w - 2.0 * std::f64::consts::PI).abs() < 1e-12, "{w}");
    assert!((wc - std::f64::consts::PI).abs() < 1e-12, "{wc}");
    assert!(q
        .iter()
        .all(|p| (p.0.length() - 1.0).abs() < 1e-14 && p.0.z > 0.0));
}

#[test]
fn lambert_integrates_to_albedo() {
    for albedo in [0.0, 0.3, 1.0] {
        for mu in MUS {
            let e = directional_albedo(ShadingModel::Lambert, 0.5, 0.0, albedo, mu, 16, 8);
            // Exactly albedo * pi / BOOK_PI: the sample divides by 3.1415926.
            let exact = albedo * BRDF_PI / BOOK_PI;
            assert!((e - exact).abs() < 1e-13, "{e} vs {exact}");
            assert!((e - albedo).abs() < QUAD_TOL);
        }
    }
}

#[test]
fn directional_albedo_table() {
    println!("\nE(mu), albedo 1; columns mu = {MUS:?}; (quadrature error bound)");
    for model in ShadingModel::ALL {
        let metals: &[f64] = if model.is_gltf() {
            &[0.0, 1.0]
        } else {
            &[0.0]
        };
        for (mi, &m) in metals.iter().enumerate() {
            for (i, &s) in SMOOTHNESS.iter().enumerate() {
                let mut line = format!("{:8} metallic {m} smoothness {s:4}:", model.name());
                for (j, &mu) in MUS.iter().enumerate() {
                    let (e, err) = estimate(model, s, m, mu);
                    line += &format!(" {e:.6} ({err:.0e})");
                    assert!(
                        err < QUAD_TOL,
                        "{model} s={s} m={m} mu={mu}: not converged, {err:e}"
                    );
                    match model {
                        ShadingModel::Lambert => assert!((e - 1.0).abs() < QUAD_TOL),
                        ShadingModel::Simple => {
                            assert!((e - SIMPLE_E[i][j]).abs() < RECORD_TOL, "{e}")
                        }
                        ShadingModel::Disney => {
                            assert!((e - DISNEY_E[i][j]).abs() < RECORD_TOL, "{e}")
                        }
                        // The spec's BRDF as written: not bounded by 1 (see STANDARD_E).
                        ShadingModel::Standard => {
                            assert!((e - STANDARD_E[mi][i][j]).abs() < RECORD_TOL, "{s} {m} {mu}: {e}")
                        }
                        ShadingModel::Frostbite => {
                            assert!((e - FROSTBITE_E[mi][i][j]).abs() < RECORD_TOL, "{s} {m} {mu}: {e}");
                            assert!(e <= 1.0 + QUAD_TOL, "{s} {m} {mu}: {e}")
                        }
                    }
                }
                println!("{line}");
            }
        }
    }
    // The book models ignore metallic at albedo 1: the tint lerp(1, albedo, m) is 1.
    for model in [ShadingModel::Simple, ShadingModel::Disney] {
        let a = directional_albedo(model, 0.5, 0.0, 1.0, 0.3, 32, 64);
        let b = directional_albedo(model, 0.5, 1.0, 1.0, 0.3, 32, 64);
        assert_eq!(a, b);
    }
}

#[test]
fn split_quadrature_agrees_with_hemisphere_quadrature() {
    // Where both resolve the lobe (alpha = 0.25), the lobe-adapted quadrature
    // used at smoothness >= 0.75 must give the hemisphere quadrature's value.
    for model in [ShadingModel::Standard, ShadingModel::Frostbite] {
        for m in [0.0, 1.0] {
            for mu in [1.0, 0.7, 0.3] {
                let plain = directional_albedo(model, 0.5, m, 1.0, mu, 256, 512);
                let (d, s) = directional_albedo_split(model, 0.5, m, 1.0, mu, 512, 1024);
                assert!(
                    (plain - d - s).abs() < QUAD_TOL,
                    "{model} m={m} mu={mu}: {plain} vs {}",
                    d + s
                );
            }
        }
    }
}

/// The project's stream (crate::rng) with the directions these tests draw.
struct XorShift(crate::rng::XorShift64Star);
impl XorShift {
    fn next_f64(&mut self) -> f64 {
        self.0.next_f64()
    }
    /// A unit direction of the upper hemisphere about +Z (cos theta uniform in (0, 1]).
    fn upper_dir(&mut self) -> DVec3 {
        let c = 1.0 - self.next_f64();
        let phi = 2.0 * std::f64::consts::PI * self.next_f64();
        let s = (1.0 - c * c).max(0.0).sqrt();
        DVec3::new(s * phi.cos(), s * phi.sin(), c)
    }
}

/// Largest relative residual |f(l,v) - f(v,l)| / max|f| over random pairs and materials.
fn reciprocity_residual(model: ShadingModel, pairs: usize) -> f64 {
    let mut rng = XorShift(crate::rng::XorShift64Star::new(0x9E37_79B9_7F4A_7C15));
    let mut worst: f64 = 0.0;
    for _ in 0..pairs {
        let (l, v) = (rng.upper_dir(), rng.upper_dir());
        let albedo = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64());
        let (metallic, smoothness) = (rng.next_f64(), rng.next_f64());
        let a = Surface {
            N: DVec3::Z,
            V: v,
            albedo,
            metallic,
            smoothness,
        };
        let b = Surface { V: l, ..a };
        let (f, g) = (brdf_eval(model, &a, l), brdf_eval(model, &b, v));
        let scale = f.abs().max(g.abs()).max_element();
        if scale > 0.0 {
            worst = worst.max((f - g).abs().max_element() / scale);
        }
    }
    worst
}

#[test]
fn reciprocity() {
    // The book models turn out reciprocal too: their effective BRDFs
    // (albedo NoL NoV (1-s)/pi, albedo FL FV k (1-s)/pi and F D G/(pi NoV NoH NoL))
    // are symmetric in l and v; the chapter's models fail energy, not reciprocity.
    // Measured with 100000 pairs: lambert 5.2e-16, simple 9.9e-14, disney
    // 9.9e-14, standard 2.4e-14: rounding only, largest for L close to -V, where
    // H = normalize(L + V) is a difference of nearly opposite vectors.
    println!("\nreciprocity, max relative |f(l,v) - f(v,l)|:");
    let residuals = ShadingModel::ALL.map(|m| (m, reciprocity_residual(m, 100_000)));
    for (model, r) in residuals {
        println!("{:8} {r:.2e}", model.name());
    }
    for (model, r) in residuals {
        let bound = match model {
            ShadingModel::Lambert | ShadingModel::Frostbite => RECIPROCITY_TOL,
            // V.H in the Fresnel where frostbite has L.H: f(v, l) reads L.H, the same
            // number up to the rounding of two dot products.
            ShadingModel::Standard => RECIPROCITY_TOL,
            ShadingModel::Simple | ShadingModel::Disney => 1e-12,
        };
        assert!(r < bound, "{model}: {r:e}");
    }
}

/// The guard grid: directions with dot products of exactly 0 and 1, L = -V,
/// L = V = N, non-unit and zero vectors.
fn grid_dirs() -> Vec<DVec3> {
    let s2 = std::f64::consts::FRAC_1_SQRT_2;
    let mut unit = vec![
        DVec3::X,
        DVec3::Y,
        DVec3::Z,
        DVec3::new(s2, 0.0, s2),
        DVec3::new(0.6, 0.0, 0.8),
        DVec3::new(0.0, 0.6, 0.8),
        DVec3::new(0.8, 0.0, 0.6),
    ];
    let neg: Vec<DVec3> = unit.iter().map(|&d| -d).collect();
    unit.extend(neg);
    unit
}

#[test]
fn guards_finite_and_equal_to_d3d() {
    let unit = grid_dirs();
    let mut lights = unit.clone();
    // Non-unit: longer, shorter, zero, and one with V.(L+V) = 0 for V = (0.6,0,0.8).
    lights.extend([
        2.0 * DVec3::new(0.6, 0.0, 0.8),
        0.5 * DVec3::Z,
        DVec3::ZERO,
        DVec3::new(-5.0 / 3.0, 0.0, 0.0),
    ]);
    let normals = [
        DVec3::Z,
        DVec3::ZERO,
        2.0 * DVec3::Z,
        0.5 * DVec3::Z,
        DVec3::new(0.6, 0.0, 0.8),
    ];
    let params = [0.0, 1.0, -0.5, 1.5, 0.5];
    let albedos = [DVec3::ZERO, DVec3::ONE, DVec3::new(0.2, 0.5, 0.9)];
    let intensities = [1e-6, 1.0, 1e6];
    println!("\nguards: evaluations, literal-D3D non-finite, max relative difference where finite");
    for model in ShadingModel::ALL {
        let (mut count, mut nonfinite, mut worst) = (0usize, 0usize, 0.0f64);
        for &N in &normals {
            for &V in unit.iter().chain(lights[unit.len()..unit.len() + 2].iter()) {
                for &L in &lights {
                    for &smoothness in &params {
                        for &metallic in &params[..4] {
                            for &albedo in &albedos {
                                let s = Surface {
                                    N,
                                    V,
                                    albedo,
                                    metallic,
                                    smoothness,
                                };
                                let amb = shade_ambient(model, &s, DVec3::splat(0.4));
                                assert!(amb.is_finite(), "{model} ambient {s:?}");
                                for &k in &intensities {
                                    let c = DVec3::splat(k);
                                    let g = shade_light(model, &s, L, c);
                                    assert!(g.is_finite(), "{model} {s:?} L={L} k={k}: {g}");
                                    let d = d3d::shade_light(model, &s, L, c);
                                    count += 1;
                                    if !d.is_finite() {
                                        nonfinite += 1;
                                        continue;
                                    }
                                    let diff = (g - d).abs().max_element();
                                    let scale = g.abs().max(d.abs()).max_element();
                                    assert!(
                                        diff <= GUARD_REL_TOL * scale || diff < GUARD_ABS_FLOOR,
                                        "{model} {s:?} L={L} k={k}: guarded {g} vs d3d {d}"
                                    );
                                    if scale > 0.0 {
                                        worst = worst.max(diff / scale);
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        println!("{:8} {count} {nonfinite} {worst:.1e}", model.name());
    }
}

#[test]
fn beckmann_guard_covers_the_fp32_overflow() {
    let m = BOOK_BECKMANN_M as f32;
    // The sample's Beckmann in fp32: 1/(4 m^2 t^4) overflows below t ~ 2e-10 and
    // meets exp(-inf) = 0: NaN, which D3D's max() hides and GLSL does not.
    let literal32 = |t: f32| {
        let (t2, t4, m2) = (t * t, t * t * t * t, m * m);
        (1.0 / (4.0 * m2 * t4)) * ((-1.0 / m2) * (1.0 - t2) / t2).exp()
    };
    assert!(literal32(1e-10).is_nan() && literal32(0.0).is_nan());
    assert!(d3d::Beckmann(BOOK_BECKMANN_M, 0.0).is_nan());
    for t in [
        0.0, 1e-300, 1e-10, 2e-10, 1e-5, 0.01, 0.04, 0.0479, 0.048, 0.05, 0.1, 0.5, 0.99, 1.0,
    ] {
        let g = D_Beckmann(t, BOOK_BECKMANN_M);
        assert!(g.is_finite() && g >= 0.0);
        let d = d3d::Beckmann(BOOK_BECKMANN_M, t);
        if d.is_finite() {
            assert!(
                (g - d).abs() <= GUARD_REL_TOL * d.abs() || (g - d).abs() < GUARD_ABS_FLOOR,
                "t={t}: {g} vs {d}"
            );
        }
    }
    // The guard returns 0 only where exp() of the exponent is already exactly 0.
    assert_eq!(D_Beckmann(0.047, BOOK_BECKMANN_M), 0.0);
    assert!(D_Beckmann(0.05, BOOK_BECKMANN_M) > 0.0);
}

#[test]
fn shading_model_ids_names_and_aliases() {
    for (model, id, alias) in [
        (ShadingModel::Lambert, 0, Some("07_01")),
        (ShadingModel::Simple, 1, Some("07_02")),
        (ShadingModel::Disney, 2, Some("07_03")),
        (ShadingModel::Standard, 3, None),
        (ShadingModel::Frostbite, 4, None),
    ] {
        assert_eq!(model.id(), id);
        assert_eq!(model.name().parse::<ShadingModel>(), Ok(model));
        if let Some(a) = alias {
            assert_eq!(a.parse::<ShadingModel>(), Ok(model));
        }
    }
    assert!("phong".parse::<ShadingModel>().is_err());
}

#[test]
fn albedo_surface_views_along_xz() {
    let s = albedo_surface(0.5, 0.0, 1.0, 0.3);
    assert!((s.V.length() - 1.0).abs() < 1e-15 && (s.V.z - 0.3).abs() < 1e-15 && s.V.y == 0.0);
}

/// The rows of the Markdown table that follows `heading` in docs/energy.md, for a
/// metallic value, as numbers (bold marks stripped).
fn doc_table(doc: &str, heading: &str, metallic: &str) -> Vec<Vec<f64>> {
    let start = doc.find(heading).unwrap_or_else(|| panic!("docs/energy.md has no '{heading}'"));
    doc[start..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .filter_map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split('|').map(|c| c.trim().trim_matches('*')).collect();
            (cells.len() == 7 && cells[0] == metallic).then(|| cells[2..].iter().map(|c| c.parse().expect("a number")).collect())
        })
        .collect()
}

#[test]
fn docs_energy_tables_are_the_asserted_ones() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/energy.md")).expect("docs/energy.md");
    for (heading, table) in [("### standard", &STANDARD_E), ("### frostbite", &FROSTBITE_E)] {
        for (mi, m) in ["0", "1"].iter().enumerate() {
            let rows = doc_table(&doc, heading, m);
            assert_eq!(rows.len(), 5, "{heading} metallic {m}: {rows:?}");
            for (i, row) in rows.iter().enumerate() {
                for (j, v) in row.iter().enumerate() {
                    assert_eq!(*v, table[mi][i][j], "{heading} metallic {m} row {i} column {j}");
                }
            }
        }
    }
}

#[test]
fn the_specular_dielectric_with_glTF_defaults_is_fresnel_mix() {
    let mut rng = XorShift(crate::rng::XorShift64Star::new(7));
    for _ in 0..10_000 {
        let (l, v) = (rng.upper_dir(), rng.upper_dir());
        let albedo = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64());
        let (m, s) = (rng.next_f64(), rng.next_f64());
        let a = BRDF_Standard(DVec3::Z, l, v, albedo, m, s);
        let b = BRDF_Standard_dielectric(DVec3::Z, l, v, albedo, m, s, DIELECTRIC_IOR, DVec3::ONE, 1.0);
        assert!((a - b).abs().max_element() <= 1e-14 * a.abs().max_element().max(1.0), "{a} vs {b}");
    }
    // At normal incidence f0 scales as the extension says: ior 2 gives (1/3)^2.
    assert!((fresnel_mix_specular(2.0, DVec3::ONE, 1.0, DVec3::ZERO, DVec3::ONE, 1.0).x - 1.0 / 9.0).abs() < 1e-15);
}
