//! Coarser triangle lists of a mesh for the shadow pass alone. A cascade far from the eye
//! spreads a texel over centimetres: a sphere of the default scene covers about 60x60
//! texels of its last cascade, where its 4096 triangles each cover about one. The pass
//! draws a caster at the coarsest level whose geometric error stays below
//! SHADOW_LOD_TEXELS of the layer's texel, so the map changes by a fraction of a texel
//! (the 3x3 tent filters over 1.5), at a fraction of the triangles.
//!
//! The levels are simplified by meshoptimizer over the mesh's positions welded (a seam
//! of the texture coordinates or normals does not hold the simplification back: the
//! depth map sees positions only), each from the level before, and index the mesh's own
//! vertex buffer (a welded vertex is the first of its position), so they draw with the
//! same vertex input as the mesh.

use crate::scene::Mesh;
use glam::Mat4;
use std::collections::HashMap;

/// A level's largest geometric error, in texels of the layer it is drawn into. A
/// quarter texel moves a shadow edge by less than the 3x3 tent's 1.5-texel blur
/// reaches, and a surface by less than the slope-scaled depth bias allows on a face
/// seen at 45 degrees: measured by tests/shadows.rs (the elliptic shadow, acne, contact)
/// and against the full meshes (docs/performance.md, session 14).
pub const SHADOW_LOD_TEXELS: f32 = 1.0;
/// Meshes with fewer triangles get no levels (a level saves little there).
const MIN_TRIANGLES: usize = 256;
/// Each level aims at this fraction of the triangles of the level before.
const LEVEL_RATIO: f32 = 0.5;
/// The chain stops at a level of more than this fraction of the level before's
/// triangles (the simplification stalls).
const MIN_REDUCTION: f32 = 0.8;
/// No level below this many triangles.
const MIN_LEVEL_TRIANGLES: usize = 32;
/// meshoptimizer's error (from its quadrics) is an estimate, not a bound: on the unit
/// tests' smooth and bumpy spheres the farthest point of a level from the full mesh lay
/// up to 1.73 times beyond it. A level's error is taken as this many times the estimate.
const ERROR_SAFETY: f32 = 2.0;

/// One level: indices `first..first + count` of the mesh's shadow index list, with
/// their largest distance from the full mesh (model units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowLod {
    pub first: u32,
    pub count: u32,
    pub error: f32,
}

/// The mesh's shadow levels: their index list (every level, concatenated) and the
/// levels, coarser ones after finer ones (more error, fewer indices). Empty for a mesh
/// of fewer than MIN_TRIANGLES triangles or one whose positions are not all finite.
pub fn shadow_lods(mesh: &Mesh) -> (Vec<u32>, Vec<ShadowLod>) {
    let triangles = mesh.indices.len() / 3;
    if triangles < MIN_TRIANGLES || mesh.vertices.iter().any(|v| !v.position.is_finite()) || mesh.indices.iter().any(|&i| i as usize >= mesh.vertices.len()) {
        return (Vec::new(), Vec::new());
    }
    // Weld by position: each index becomes the first vertex with its position.
    let mut first_of: HashMap<[u32; 3], u32> = HashMap::with_capacity(mesh.vertices.len());
    let canonical: Vec<u32> = mesh.vertices.iter().enumerate().map(|(k, v)| *first_of.entry(v.position.to_array().map(f32::to_bits)).or_insert(k as u32)).collect();
    let welded: Vec<u32> = mesh.indices.iter().map(|&i| canonical[i as usize]).collect();
    let positions: Vec<[f32; 3]> = mesh.vertices.iter().map(|v| v.position.to_array()).collect();
    let Ok(adapter) = meshopt::VertexDataAdapter::new(bytemuck::cast_slice(&positions), std::mem::size_of::<[f32; 3]>(), 0) else {
        return (Vec::new(), Vec::new());
    };
    let mut indices = Vec::new();
    let mut lods = Vec::new();
    // Each level is simplified from the one before (the whole chain costs about twice
    // the first level's simplification): its distance from the full mesh is at most the
    // sum of the steps' (the triangle inequality of the Hausdorff distance).
    let mut source = welded;
    let mut total_error = 0.0f32;
    loop {
        let target = ((source.len() as f32 * LEVEL_RATIO) as usize / 3) * 3;
        if target < MIN_LEVEL_TRIANGLES * 3 {
            break;
        }
        let mut error = 0.0f32;
        let level = meshopt::simplify(&source, &adapter, target, f32::MAX, meshopt::SimplifyOptions::ErrorAbsolute, Some(&mut error));
        if level.len() < MIN_LEVEL_TRIANGLES * 3 || !error.is_finite() || (level.len() as f32) > source.len() as f32 * MIN_REDUCTION {
            break;
        }
        total_error += error * ERROR_SAFETY;
        lods.push(ShadowLod { first: indices.len() as u32, count: level.len() as u32, error: total_error });
        indices.extend_from_slice(&level);
        source = level;
    }
    (indices, lods)
}

/// The level to draw of `lods` (None: the full mesh) for a layer whose texel is `texel`
/// world units wide, the mesh placed by `model_to_world`: the coarsest whose error, as
/// the transform stretches it at most, stays within SHADOW_LOD_TEXELS texels.
pub fn choose(lods: &[ShadowLod], texel: f32, model_to_world: Mat4) -> Option<ShadowLod> {
    let allowed = SHADOW_LOD_TEXELS * texel;
    let scale = max_scale(model_to_world);
    lods.iter().rev().find(|l| l.error * scale <= allowed).copied()
}

/// An upper bound of the factor by which `m` stretches a length: its longest column
/// when the columns are orthogonal (a rotation and scale, as a glTF node's TRS), else
/// the Frobenius norm (never below the largest singular value).
fn max_scale(m: Mat4) -> f32 {
    let (x, y, z) = (m.x_axis.truncate(), m.y_axis.truncate(), m.z_axis.truncate());
    let (lx, ly, lz) = (x.length(), y.length(), z.length());
    // Orthogonal within this fraction of the columns' lengths.
    const ORTHOGONAL: f32 = 1e-4;
    let orthogonal = x.dot(y).abs() <= ORTHOGONAL * lx * ly && y.dot(z).abs() <= ORTHOGONAL * ly * lz && z.dot(x).abs() <= ORTHOGONAL * lz * lx;
    if orthogonal { lx.max(ly).max(lz) } else { (lx * lx + ly * ly + lz * lz).sqrt() }
}


#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// The distance from `p` to triangle `abc` (Ericson, Real-Time Collision Detection,
    /// 5.1.5: the closest point by the Voronoi regions of the vertices, edges and face).
    fn point_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f32 {
        let (ab, ac, ap) = (b - a, c - a, p - a);
        let (d1, d2) = (ab.dot(ap), ac.dot(ap));
        if d1 <= 0.0 && d2 <= 0.0 {
            return ap.length();
        }
        let bp = p - b;
        let (d3, d4) = (ab.dot(bp), ac.dot(bp));
        if d3 >= 0.0 && d4 <= d3 {
            return bp.length();
        }
        let vc = d1 * d4 - d3 * d2;
        if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            return (p - (a + ab * (d1 / (d1 - d3)))).length();
        }
        let cp = p - c;
        let (d5, d6) = (ab.dot(cp), ac.dot(cp));
        if d6 >= 0.0 && d5 <= d6 {
            return cp.length();
        }
        let vb = d5 * d2 - d1 * d6;
        if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            return (p - (a + ac * (d2 / (d2 - d6)))).length();
        }
        let va = d3 * d6 - d5 * d4;
        if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).length();
        }
        let denom = 1.0 / (va + vb + vc);
        (p - (a + ab * (vb * denom) + ac * (vc * denom))).length()
    }

    /// The largest distance from the points of `from` (its vertices and its triangles'
    /// centroids) to the surface `to`.
    fn one_sided(mesh: &Mesh, from: &[u32], to: &[u32]) -> f32 {
        let pos = |i: u32| mesh.vertices[i as usize].position;
        let points: Vec<Vec3> = from.chunks(3).flat_map(|t| [pos(t[0]), (pos(t[0]) + pos(t[1]) + pos(t[2])) / 3.0]).collect();
        points.iter().map(|&p| to.chunks(3).map(|t| point_triangle(p, pos(t[0]), pos(t[1]), pos(t[2]))).fold(f32::MAX, f32::min)).fold(0.0, f32::max)
    }

    fn check_levels(mesh: &Mesh) -> Vec<ShadowLod> {
        let (indices, lods) = shadow_lods(mesh);
        assert!(lods.len() >= 3, "{lods:?}");
        let mut prev = (mesh.indices.len() as u32, 0.0f32);
        for l in &lods {
            assert!(l.count < prev.0 && l.error >= prev.1, "levels coarsen in order: {lods:?}");
            let level = &indices[l.first as usize..(l.first + l.count) as usize];
            assert!(level.iter().all(|&i| (i as usize) < mesh.vertices.len()));
            // The level's stated error bounds its distance from the full mesh both ways
            // (a one-sided Hausdorff distance each way, over vertices and centroids).
            let away = one_sided(mesh, level, &mesh.indices);
            let missed = one_sided(mesh, &mesh.indices, level);
            assert!(away.max(missed) <= l.error, "level of {} indices: {away} from the mesh, the mesh {missed} from it, stated error {}", l.count, l.error);
            prev = (l.count, l.error);
        }
        lods
    }

    #[test]
    fn a_sphere_gets_coarser_levels_within_their_error() {
        let lods = check_levels(&crate::scene::builtin::uv_sphere("s", 0.4, 64, 32));
        assert_eq!(choose(&lods, 1e-9, Mat4::IDENTITY), None, "a fine texel takes the full mesh");
        assert_eq!(choose(&lods, 1e9, Mat4::IDENTITY), lods.last().copied(), "a huge texel takes the coarsest");
        let texel = lods[1].error / SHADOW_LOD_TEXELS;
        assert_eq!(choose(&lods, texel, Mat4::IDENTITY), Some(lods[1]));
        let doubled = Mat4::from_scale_rotation_translation(glam::Vec3::new(2.0, 1.0, 0.5), glam::Quat::from_rotation_y(0.7), glam::Vec3::ONE);
        assert!(choose(&lods, texel, doubled).is_none_or(|l| l.error * 2.0 <= lods[1].error), "the scale counts");
        // A shear (columns x, x + y, z) stretches by the golden ratio, 1.618; its longest
        // column (1.414) would undercount it, the Frobenius norm (2) does not.
        let sheared = Mat4::from_cols_array(&[1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        assert!((max_scale(sheared) - 2.0).abs() < 1e-6, "{}", max_scale(sheared));
    }

    #[test]
    fn a_bumpy_sphere_gets_levels_within_their_error() {
        let mut mesh = crate::scene::builtin::uv_sphere("s", 0.4, 64, 32);
        for v in &mut mesh.vertices {
            let d = v.position.normalize_or_zero();
            let bump = 1.0 + 0.15 * (5.0 * d.y.acos()).sin() * (4.0 * d.z.atan2(d.x)).cos();
            v.position = d * 0.4 * bump;
        }
        check_levels(&mesh);
    }

    #[test]
    fn small_or_broken_meshes_get_no_levels() {
        let small = crate::scene::builtin::uv_sphere("s", 1.0, 8, 4);
        assert!(shadow_lods(&small).1.is_empty());
        let mut nan = crate::scene::builtin::uv_sphere("s", 1.0, 64, 32);
        nan.vertices[3].position.x = f32::NAN;
        assert!(shadow_lods(&nan).1.is_empty());
    }
}
