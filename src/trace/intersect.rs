//! The ray-triangle and ray-box tests, in f32, mirrored operation for operation by
//! glsl/include/trace.glsl (whose arithmetic is `precise`: no contraction into fused
//! multiply-adds, which would break the symmetry watertightness rests on).
//!
//! Triangles: Woop, Benthin and Wald, "Watertight Ray/Triangle Intersection", JCGT 2(1),
//! 2013. The ray's dominant axis becomes z (the other two permuted so that winding is
//! kept), a shear maps the ray onto the z axis, and three 2D edge functions decide the
//! hit. An edge function is a difference of two products; rounding each product is
//! monotone, so the rounded difference has the exact sign or is 0. Only an exact 0 needs
//! more precision: the paper recomputes it in f64, this code with Dekker's error-free
//! product (Veltkamp splitting), which every GPU has (f64 in shaders is optional in
//! Vulkan): when the rounded products are equal, the exact difference is the difference
//! of their rounding errors. Both sides of a shared edge compute the same two products,
//! so a ray never slips between two triangles.
//!
//! Boxes: the slab test with the far distance scaled up by 1 + 2γ(5) (Ize, "Robust BVH
//! Ray Traversal", JCGT 2(2), 2013), so that rounding never culls a box the exact ray
//! passes through.

use glam::Vec3;

/// Veltkamp's splitting constant for f32: 2^12 + 1 splits a 24-bit significand into two
/// halves of at most 12 bits, whose pairwise products are exact.
pub const SPLITTER: f32 = 4097.0;

/// fp32's unit round-off, 2^-24.
const UNIT_ROUNDOFF: f32 = f32::EPSILON / 2.0;

/// γ(n) = n u / (1 - n u), the bound on n rounded operations' relative error (Higham).
const fn gamma(n: f32) -> f32 {
    n * UNIT_ROUNDOFF / (1.0 - n * UNIT_ROUNDOFF)
}

/// The slab distances are (bound - origin) * (1 / direction): a subtraction, a product
/// and a reciprocal, each at most one rounding on the CPU, but Vulkan allows 1/x an
/// error of 2.5 ULP, so five roundings are budgeted; both ends of the interval move.
pub const BOX_FAR_SCALE: f32 = 1.0 + 2.0 * gamma(5.0);

/// Direction components smaller than this are treated as this (with their sign) when the
/// reciprocal is taken: 1/0 = inf would turn (bound - origin) = 0 into inf * 0 = NaN.
/// The slab of such an axis then spans ±(bound - origin) * 1e30: conservative, since the
/// true slab is at least that wide.
pub const MIN_DIR_COMPONENT: f32 = 1e-30;

/// What a ray precomputes once for every triangle and box it meets.
#[derive(Clone, Copy, Debug)]
pub struct RayPre {
    pub origin: Vec3,
    /// The permuted axes: kz the dominant one, (kx, ky) the others in winding order.
    pub kx: usize,
    pub ky: usize,
    pub kz: usize,
    /// The shear: (dir[kx], dir[ky]) / dir[kz] and 1 / dir[kz].
    pub sx: f32,
    pub sy: f32,
    pub sz: f32,
    pub inv_dir: Vec3,
}

impl RayPre {
    pub fn new(origin: Vec3, dir: Vec3) -> RayPre {
        let a = dir.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // A negative dominant component mirrors the 2D frame: swapping x and y restores
        // the winding (the paper's footnote).
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        // (-0.0 becomes +MIN_DIR_COMPONENT, as in GLSL, where -0.0 < 0.0 is false too.)
        let safe = |d: f32| if d.abs() >= MIN_DIR_COMPONENT { d } else if d < 0.0 { -MIN_DIR_COMPONENT } else { MIN_DIR_COMPONENT };
        let inv_dir = Vec3::new(1.0 / safe(dir.x), 1.0 / safe(dir.y), 1.0 / safe(dir.z));
        RayPre { origin, kx, ky, kz, sx: dir[kx] / dir[kz], sy: dir[ky] / dir[kz], sz: 1.0 / dir[kz], inv_dir }
    }
}

/// The rounding error of a * b: a * b - fl(a * b), exactly (Dekker's TwoProduct), as
/// long as nothing overflows or underflows (|a|, |b| < 1e34 and |a b| > 1e-30).
pub fn product_error(a: f32, b: f32) -> f32 {
    let p = a * b;
    let split = |x: f32| {
        let c = SPLITTER * x;
        let hi = c - (c - x);
        (hi, x - hi)
    };
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    (((ah * bh - p) + ah * bl) + al * bh) + al * bl
}

/// a * b - c * d with the exact sign: the rounded difference, or, where that is 0, the
/// difference of the two products' rounding errors.
pub fn edge_function(a: f32, b: f32, c: f32, d: f32) -> f32 {
    let e = a * b - c * d;
    if e != 0.0 {
        return e;
    }
    product_error(a, b) - product_error(c, d)
}

/// Where a ray meets a triangle: its distance and the barycentric weights of p1 and p2
/// (the point is (1 - b1 - b2) p0 + b1 p1 + b2 p2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    pub t: f32,
    pub b1: f32,
    pub b2: f32,
}

/// The watertight test of the ray `pre` against (p0, p1, p2), both faces, accepting
/// distances in [tmin, tmax].
pub fn ray_triangle(pre: &RayPre, p0: Vec3, p1: Vec3, p2: Vec3, tmin: f32, tmax: f32) -> Option<TriangleHit> {
    let (kx, ky, kz) = (pre.kx, pre.ky, pre.kz);
    let a = p0 - pre.origin;
    let b = p1 - pre.origin;
    let c = p2 - pre.origin;
    let ax = a[kx] - pre.sx * a[kz];
    let ay = a[ky] - pre.sy * a[kz];
    let bx = b[kx] - pre.sx * b[kz];
    let by = b[ky] - pre.sy * b[kz];
    let cx = c[kx] - pre.sx * c[kz];
    let cy = c[ky] - pre.sy * c[kz];
    // U is the edge (p1, p2)'s function, the weight of p0; V of p1, W of p2.
    let u = edge_function(cx, by, cy, bx);
    let v = edge_function(ax, cy, ay, cx);
    let w = edge_function(bx, ay, by, ax);
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let az = pre.sz * a[kz];
    let bz = pre.sz * b[kz];
    let cz = pre.sz * c[kz];
    let big_t = u * az + v * bz + w * cz;
    let t = big_t / det;
    // Written so that a NaN distance (a zero direction) is a miss.
    if !(t >= tmin && t <= tmax) {
        return None;
    }
    Some(TriangleHit { t, b1: v / det, b2: w / det })
}

/// The robust slab test: the distance where the ray enters [lo, hi] if it does within
/// [tmin, tmax] (tmin >= 0).
pub fn ray_box(pre: &RayPre, lo: Vec3, hi: Vec3, tmin: f32, tmax: f32) -> Option<f32> {
    let t0 = (lo - pre.origin) * pre.inv_dir;
    let t1 = (hi - pre.origin) * pre.inv_dir;
    let near = t0.min(t1);
    let far = t0.max(t1);
    let enter = near.x.max(near.y).max(near.z).max(tmin);
    let exit = (far.x.min(far.y).min(far.z) * BOX_FAR_SCALE).min(tmax);
    (enter <= exit).then_some(enter)
}
