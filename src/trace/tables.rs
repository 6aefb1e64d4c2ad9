//! The tables the path tracer (glsl/path_trace.comp) reads beside the scene, made on the
//! CPU: the white conductor's single-scatter albedo E_ss for the multi-scatter
//! compensation, and the emissive triangles' CDF for next-event estimation.

use super::Bvh;
use crate::scene::Scene;

/// Rec. 709 luminance (path_trace.comp PATH_LUMINANCE), the emitters' sampling weight.
const LUMINANCE: [f32; 3] = [0.2126, 0.7152, 0.0722];

/// The emissive triangles for next-event estimation, as path_trace.comp reads them: a
/// 4-word header (count), the triangles' BVH indices, then count + 1 CDF values (f32
/// bits) over weight = area × luminance of the emissive factor (the texture modulates
/// what a sample brings, not how often it is drawn); and the weights' sum. Unlit
/// materials are not lights (their colour is what they show, not what they shed).
pub fn emitters(bvh: &Bvh, scene: &Scene) -> (Vec<u32>, f32) {
    let mut tris = Vec::new();
    let mut weights = Vec::new();
    for (i, t) in bvh.triangles.iter().enumerate() {
        let Some(inst) = scene.instances.get(t.instance as usize) else { continue };
        let Some(m) = scene.materials.get(inst.material) else { continue };
        if m.unlit {
            continue;
        }
        let lum: f32 = (0..3).map(|k| LUMINANCE[k] * m.emissive_factor[k].max(0.0)).sum();
        let [p0, p1, p2] = t.positions();
        let w = 0.5 * (p1 - p0).cross(p2 - p0).length() * lum;
        if w > 0.0 && w.is_finite() {
            tris.push(i as u32);
            weights.push(w as f64);
        }
    }
    let total: f64 = weights.iter().sum();
    let mut words = vec![tris.len() as u32, 0, 0, 0];
    words.extend_from_slice(&tris);
    let mut acc = 0.0f64;
    words.push(0f32.to_bits());
    for (k, w) in weights.iter().enumerate() {
        acc += w;
        let c = if k + 1 == weights.len() { 1.0 } else { (acc / total) as f32 };
        words.push(c.to_bits());
    }
    (words, total as f32)
}

/// The E_ss table's nodes per side and VNDF samples per node (the raster's DFG table
/// takes 128 and 1024 on the GPU; this one is made on the CPU each run: 64 nodes keep
/// the bilinear error below 1e-3 where E_ss bends most, at grazing N.V).
pub const ESS_SIZE: usize = 64;
pub const ESS_SAMPLES: u32 = 512;
/// E_ss of a white conductor on an `n`×`n` grid (N.V = i/(n−1), perceptual roughness
/// j/(n−1), row-major by roughness), each node from `samples` Hammersley points drawn
/// from GGX's visible normals: E_ss = mean of G2/G1(V) (ibl_dfg.comp's x + y, in f64).
pub fn ess_table(n: usize, samples: u32) -> Vec<f32> {
    use crate::brdf::MIN_PERCEPTUAL_ROUGHNESS;
    let min_nov = 1e-4;
    let rows: Vec<usize> = (0..n).collect();
    let per_row = crate::par::map(&rows, |&j| {
        let mut row = vec![0f32; n];
        for (i, out) in row.iter_mut().enumerate() {
            let nov = (i as f64 / (n - 1) as f64).max(min_nov);
            let rough = (j as f64 / (n - 1) as f64).max(MIN_PERCEPTUAL_ROUGHNESS);
            let a = rough * rough;
            let v = glam::DVec3::new((1.0 - nov * nov).max(0.0).sqrt(), 0.0, nov);
            let g1v = 2.0 * nov / (nov + (a * a + (1.0 - a * a) * nov * nov).sqrt());
            let mut sum = 0.0;
            for s in 0..samples {
                let u1 = (s as f64 + 0.5) / samples as f64;
                let u2 = (s.reverse_bits() as f64) / 4294967296.0;
                let h = vndf(u1, u2, v, a);
                let voh = v.dot(h);
                let l = 2.0 * voh * h - v;
                if l.z <= 0.0 || voh <= 0.0 {
                    continue;
                }
                let vis = crate::brdf::V_SmithGGXCorrelated(nov, l.z, a);
                sum += 4.0 * vis * l.z * nov / g1v;
            }
            *out = (sum / samples as f64) as f32;
        }
        row
    });
    per_row.into_iter().flatten().collect()
}

/// `ess_table(ESS_SIZE, ESS_SAMPLES)`, made once per process (a batch of path-traced
/// scenarios reads the same table).
pub fn ess() -> &'static [f32] {
    static TABLE: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| ess_table(ESS_SIZE, ESS_SAMPLES))
}

/// Heitz 2018's visible-normal sample (isotropic), the tangent frame's normal +Z.
fn vndf(u1: f64, u2: f64, v: glam::DVec3, alpha: f64) -> glam::DVec3 {
    use glam::DVec3;
    let vh = DVec3::new(alpha * v.x, alpha * v.y, v.z).normalize();
    let lensq = vh.x * vh.x + vh.y * vh.y;
    let t1 = if lensq > 0.0 {
        DVec3::new(-vh.y, vh.x, 0.0) / lensq.sqrt()
    } else {
        DVec3::X
    };
    let t2 = vh.cross(t1);
    let r = u1.sqrt();
    let phi = 2.0 * std::f64::consts::PI * u2;
    let p1 = r * phi.cos();
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
    let nh = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * vh;
    DVec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(0.0)).normalize()
}

