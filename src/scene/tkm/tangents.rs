//! Normal, tangent and binormal rebuilding in the book's convention (its `TkmFile.cpp`):
//!
//! * normal: sum of the unit face normals of the triangles using the vertex, normalized;
//!   then, unless flat, each vertex adds the normals of the other vertices at exactly
//!   the same position whose normals point the same way (dot > 0), and normalizes;
//! * tangent = dP/du, binormal = dP/dv, each per triangle and normalized, summed per
//!   vertex and normalized. Not orthogonalized against the normal (the book does not).
//!
//! Works in whatever handedness the positions are in; `Cross(v1 - v0, v2 - v0)` must
//! point out of the front face (true for the book's clockwise triangles in its
//! left-handed world, and for kagami's counter-clockwise ones in its right-handed one).
//! Degenerate input never yields NaN: see `fallback_frame`.

use glam::{Vec2, Vec3};

/// Position groups larger than this are not smoothed: only degenerate geometry puts so
/// many vertices at one exact point, and smoothing is quadratic in the group size.
pub const MAX_SMOOTH_GROUP: usize = 4096;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub normal: Vec3,
    pub tangent: Vec3,
    pub binormal: Vec3,
}

/// What `rebuild` had to make up, for the caller's warnings.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fallbacks {
    /// Vertices whose rebuilt normal was zero (unused, or only in degenerate triangles).
    pub normals: usize,
    /// Vertices whose tangent or binormal was zero or parallel to the normal.
    pub tangent_frames: usize,
    /// Position groups left unsmoothed for exceeding `MAX_SMOOTH_GROUP`.
    pub unsmoothed_groups: usize,
}

/// Rebuilds every vertex's frame. Triangles naming a vertex past `positions` are skipped.
/// `uvs` and `stored_normals` may be shorter than `positions` (missing entries read as
/// zero); a stored normal is only used where the rebuilt one is zero.
pub fn rebuild(
    positions: &[Vec3],
    uvs: &[Vec2],
    stored_normals: &[Vec3],
    triangles: &[[u32; 3]],
    smooth: bool,
) -> (Vec<Frame>, Fallbacks) {
    let n = positions.len();
    let mut fallbacks = Fallbacks::default();
    let valid = |t: &&[u32; 3]| t.iter().all(|&i| (i as usize) < n);
    let uv = |i: u32| uvs.get(i as usize).copied().unwrap_or(Vec2::ZERO);

    let mut normals = vec![Vec3::ZERO; n];
    let mut tangents = vec![Vec3::ZERO; n];
    let mut binormals = vec![Vec3::ZERO; n];
    for t in triangles.iter().filter(valid) {
        let [p0, p1, p2] = t.map(|i| positions[i as usize]);
        let (e1, e2) = (rescaled(p1 - p0), rescaled(p2 - p0));
        let face = unit(e1.cross(e2));
        let (tangent, binormal) = uv_axes([p0, p1, p2], t.map(uv));
        for &i in t {
            normals[i as usize] += face;
            tangents[i as usize] += tangent;
            binormals[i as usize] += binormal;
        }
    }
    for v in normals.iter_mut() {
        *v = v.normalize_or_zero();
    }
    if smooth {
        fallbacks.unsmoothed_groups = smooth_normals(positions, &mut normals);
    }

    let frames = (0..n)
        .map(|i| {
            let mut normal = normals[i];
            if normal == Vec3::ZERO {
                fallbacks.normals += 1;
                let stored = stored_normals.get(i).copied().unwrap_or(Vec3::ZERO).normalize_or_zero();
                normal = if stored == Vec3::ZERO { Vec3::Y } else { stored };
            }
            let tangent = tangents[i].normalize_or_zero();
            let binormal = binormals[i].normalize_or_zero();
            let frame = complete_frame(normal, tangent, binormal);
            if frame.tangent != tangent || frame.binormal != binormal {
                fallbacks.tangent_frames += 1;
            }
            frame
        })
        .collect();
    (frames, fallbacks)
}

/// Unit dP/du and dP/dv of one triangle, zero where the UVs are degenerate
/// (the book's `ABC.x == 0` case). Dividing by the UV determinant is replaced by
/// multiplying by its sign: the result is normalized anyway, and no tiny determinant
/// can overflow it.
fn uv_axes(p: [Vec3; 3], uv: [Vec2; 3]) -> (Vec3, Vec3) {
    // One scale for both edges (and one for both UV deltas) keeps the directions.
    let (e1, e2) = rescaled_pair(p[1] - p[0], p[2] - p[0]);
    let (d1, d2) = rescaled_pair((uv[1] - uv[0]).extend(0.0), (uv[2] - uv[0]).extend(0.0));
    let (d1, d2) = (d1.truncate(), d2.truncate());
    let det = d1.x * d2.y - d2.x * d1.y;
    if det == 0.0 || !det.is_finite() {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    let s = det.signum();
    let tangent = unit((e1 * d2.y - e2 * d1.y) * s);
    let binormal = unit((e2 * d1.x - e1 * d2.x) * s);
    (tangent, binormal)
}

/// Scales by a power of two (exact) when products of the components could overflow or
/// underflow f32; leaves ordinary values bit for bit as the book computes them.
/// Unit vector, or zero, for any finite input however large or small.
fn unit(v: Vec3) -> Vec3 {
    rescaled(v).normalize_or_zero()
}

fn rescaled(v: Vec3) -> Vec3 {
    rescaled_pair(v, Vec3::ZERO).0
}

fn rescaled_pair(a: Vec3, b: Vec3) -> (Vec3, Vec3) {
    let m = a.abs().max_element().max(b.abs().max_element());
    if m.is_finite() && m > 0.0 && !(1e-15..=1e15).contains(&m) {
        let s = (-m.log2().floor()).exp2();
        (a * s, b * s)
    } else {
        (a, b)
    }
}

/// The book's second pass over vertices sharing an exact position. Reads the first-pass
/// normals only, so the result does not depend on vertex order. Returns the number of
/// groups skipped for size.
fn smooth_normals(positions: &[Vec3], normals: &mut [Vec3]) -> usize {
    // -0.0 and 0.0 compare equal in the book's `==`; give them one key.
    let key = |p: Vec3| [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f32::to_bits);
    let mut order: Vec<u32> = (0..positions.len() as u32).collect();
    order.sort_unstable_by_key(|&i| key(positions[i as usize]));
    let first_pass = normals.to_vec();
    let mut skipped = 0;
    for group in order.chunk_by(|&a, &b| key(positions[a as usize]) == key(positions[b as usize])) {
        if group.len() == 1 {
            continue;
        }
        if group.len() > MAX_SMOOTH_GROUP {
            skipped += 1;
            continue;
        }
        for &a in group {
            let na = first_pass[a as usize];
            let mut sum = na;
            for &b in group {
                let nb = first_pass[b as usize];
                if a != b && na.dot(nb) > 0.0 {
                    sum += nb;
                }
            }
            normals[a as usize] = sum.normalize_or_zero();
        }
    }
    skipped
}

/// Keeps the rebuilt tangent and binormal when both are usable; otherwise derives the
/// missing one, or both, from the normal. The made-up frame has the handedness of an
/// unmirrored book mapping seen after `tkm::lh_to_rh`: `tangent × binormal = -normal`
/// (in the book's own left-handed world the same mapping gives `+normal`; the convention
/// follows whichever world `Cross` out of the front face is computed in, see the module
/// docs, since the sign flips with the mirror).
pub fn complete_frame(normal: Vec3, tangent: Vec3, binormal: Vec3) -> Frame {
    let usable = |v: Vec3| v != Vec3::ZERO && v.cross(normal).length_squared() > 1e-12;
    let (tangent, binormal) = match (usable(tangent), usable(binormal)) {
        (true, true) => (tangent, binormal),
        (true, false) => (tangent, tangent.cross(normal).normalize_or_zero()),
        (false, true) => (normal.cross(binormal).normalize_or_zero(), binormal),
        (false, false) => {
            let t = normal.any_orthonormal_vector();
            (t, t.cross(normal).normalize_or_zero())
        }
    };
    Frame { normal, tangent, binormal }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quad_facing_plus_z_has_tangent_x_and_binormal_down() {
        // Counter-clockwise seen from +Z (right-handed front face), UV origin top-left.
        let p = [Vec3::new(0., 0., 0.), Vec3::new(1., 0., 0.), Vec3::new(1., 1., 0.), Vec3::new(0., 1., 0.)];
        let uv = [Vec2::new(0., 1.), Vec2::new(1., 1.), Vec2::new(1., 0.), Vec2::new(0., 0.)];
        let (frames, fb) = rebuild(&p, &uv, &[], &[[0, 1, 2], [0, 2, 3]], true);
        assert_eq!(fb, Fallbacks::default());
        for f in frames {
            assert!((f.normal - Vec3::Z).length() < 1e-6);
            assert!((f.tangent - Vec3::X).length() < 1e-6);
            assert!((f.binormal + Vec3::Y).length() < 1e-6, "binormal = dP/dv points down the image");
        }
    }

    #[test]
    fn smoothing_joins_only_normals_pointing_the_same_way() {
        // Two triangles meeting at a 90° edge, vertices duplicated along it; a third
        // triangle facing the opposite way shares vertex positions too.
        let p = [
            Vec3::new(0., 0., 0.),
            Vec3::new(1., 0., 0.),
            Vec3::new(0., 1., 0.), // faces +Z
            Vec3::new(0., 0., 0.),
            Vec3::new(0., 1., 0.),
            Vec3::new(0., 0., -1.), // faces -X
            Vec3::new(0., 0., 0.),
            Vec3::new(0., 1., 0.),
            Vec3::new(1., 0., 0.), // faces -Z
        ];
        let tris = [[0, 1, 2], [3, 4, 5], [6, 7, 8]];
        let (flat, _) = rebuild(&p, &[], &[], &tris, false);
        let (smooth, _) = rebuild(&p, &[], &[], &tris, true);
        assert!((flat[0].normal - Vec3::Z).length() < 1e-6);
        let n3 = flat[3].normal;
        assert!(n3.dot(Vec3::Z) == 0.0, "the side face is perpendicular");
        // dot(+Z, side) = 0, not > 0, and dot(+Z, -Z) < 0: vertex 0 keeps its normal.
        assert!((smooth[0].normal - Vec3::Z).length() < 1e-6);
        assert!((smooth[6].normal + Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn degenerate_input_gives_finite_orthonormal_fallbacks() {
        // Triangle 0 has no area; triangle 1 is so large that its cross product
        // overflows f32 unless rescaled; triangle 2 names a vertex that does not exist.
        let h = f32::MAX / 2.0;
        let p = [Vec3::ZERO, Vec3::ZERO, Vec3::ZERO, Vec3::new(h, 0., 0.), Vec3::new(0., h, 0.), Vec3::new(-h, 0., 0.)];
        let uv = [Vec2::ZERO; 6];
        let tris = [[0, 1, 2], [3, 4, 5], [0, 9, 1]];
        let (frames, fb) = rebuild(&p, &uv, &[Vec3::ZERO, Vec3::new(0., 0., 2.)], &tris, true);
        assert_eq!(fb.tangent_frames, 6, "all UVs are equal");
        assert_eq!(fb.normals, 3, "vertices 0, 1, 2 are only in the zero-area triangle");
        assert_eq!(frames[0].normal, Vec3::Y, "no stored normal: +Y");
        assert_eq!(frames[1].normal, Vec3::Z, "stored normal used when the rebuilt one is zero");
        assert_eq!(frames[3].normal, Vec3::Z, "huge triangle still has its normal");
        for f in frames {
            for v in [f.normal, f.tangent, f.binormal] {
                assert!(v.is_finite() && (v.length() - 1.0).abs() < 1e-5, "{f:?}");
            }
            assert!((f.tangent.cross(f.binormal) + f.normal).length() < 1e-5, "{f:?}");
        }
    }

    #[test]
    fn complete_frame_derives_the_missing_axis_with_the_same_handedness() {
        let n = Vec3::Z;
        let f = complete_frame(n, Vec3::X, Vec3::ZERO);
        assert!((f.binormal + Vec3::Y).length() < 1e-6);
        let f = complete_frame(n, Vec3::ZERO, -Vec3::Y);
        assert!((f.tangent - Vec3::X).length() < 1e-6);
    }
}
