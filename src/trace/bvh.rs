//! The BVH: built on the CPU over every world-space triangle of a scene by binned SAH
//! (Wald, "On fast Construction of SAH-based Bounding Volume Hierarchies", 2007), then
//! kept in the layout the GPU reads (glsl/include/trace.glsl): 64-byte nodes that hold
//! both children's boxes, so a traversal step tests two boxes from one fetch, and
//! 48-byte triangles in BVH order, each naming its instance and its triangle there.

use super::{Error, Result};
use crate::scene::Scene;
use glam::{DVec3, Vec3};
use std::time::Instant;

/// Centroid bins per axis: 16 finds splits within a few percent of a full sweep's SAH
/// cost at a fraction of its time (Wald 2007 reports 16-32 as the knee).
pub const SAH_BINS: usize = 16;
/// The SAH's cost of one traversal step (two box tests) relative to one triangle test:
/// about equal in this traversal (two slab tests against one watertight test).
pub const TRAVERSAL_COST: f32 = 1.0;
pub const TRIANGLE_COST: f32 = 1.0;
/// A range of at most this many triangles may become a leaf when the SAH prefers it;
/// larger ranges are always split (where the centroids allow it).
pub const MAX_LEAF_TRIANGLES: usize = 8;
/// The deepest inner node: the traversals' stacks (BVH_STACK_SIZE entries here and
/// TRACE_STACK_SIZE in trace.glsl) hold one pending child per level and the node in
/// hand. Deeper ranges become leaves whatever their size (only pathological input, such
/// as exponentially spaced triangles, gets there).
pub const BVH_MAX_DEPTH: u32 = 62;
pub const BVH_STACK_SIZE: usize = 64;
/// A child slot's `index` when the slot holds nothing (an empty scene, a root leaf).
pub const BVH_EMPTY: u32 = u32::MAX;

/// One node: the boxes of its two children and what each is. A child with `count` 0 is
/// an inner node (`index` into the nodes), or nothing when `index` is BVH_EMPTY; with
/// `count` > 0 it is a leaf of the triangles index..index + count. Node 0 is the root.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BvhNode {
    pub a_lo: [f32; 3],
    pub a_index: u32,
    pub a_hi: [f32; 3],
    pub a_count: u32,
    pub b_lo: [f32; 3],
    pub b_index: u32,
    pub b_hi: [f32; 3],
    pub b_count: u32,
}

/// A triangle in world space, with where it came from: `instance` in Scene::instances
/// and `triangle` in that instance's mesh (its indices are 3t..3t+3).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TraceTriangle {
    pub p0: [f32; 3],
    pub instance: u32,
    pub p1: [f32; 3],
    pub triangle: u32,
    pub p2: [f32; 3],
    pub pad: u32,
}

impl TraceTriangle {
    pub fn positions(&self) -> [Vec3; 3] {
        [Vec3::from(self.p0), Vec3::from(self.p1), Vec3::from(self.p2)]
    }
}

/// What a child slot holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Child {
    Empty,
    Inner(u32),
    Leaf { first: u32, count: u32 },
}

/// A child slot read back: its box and kind.
#[derive(Clone, Copy, Debug)]
pub struct ChildRef {
    pub lo: Vec3,
    pub hi: Vec3,
    pub kind: Child,
}

fn kind(index: u32, count: u32) -> Child {
    match (index, count) {
        (BVH_EMPTY, 0) => Child::Empty,
        (n, 0) => Child::Inner(n),
        (first, count) => Child::Leaf { first, count },
    }
}

impl BvhNode {
    pub fn children(&self) -> [ChildRef; 2] {
        [
            ChildRef { lo: self.a_lo.into(), hi: self.a_hi.into(), kind: kind(self.a_index, self.a_count) },
            ChildRef { lo: self.b_lo.into(), hi: self.b_hi.into(), kind: kind(self.b_index, self.b_count) },
        ]
    }
}

/// What the build did, for `--stats` and for callers to warn about skipped triangles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BvhStats {
    /// Triangles the scene's instances draw.
    pub input_triangles: usize,
    /// Triangles in the BVH.
    pub triangles: usize,
    /// Skipped: zero area in world space (collinear or repeated corners).
    pub degenerate: usize,
    /// Skipped: a corner with a NaN or infinite coordinate (after the transform).
    pub non_finite: usize,
    /// Skipped: an index past the mesh's vertices (an instance of a missing mesh counts once).
    pub bad_index: usize,
    pub nodes: usize,
    pub leaves: usize,
    /// Depth of the deepest inner node (the root is 0).
    pub max_depth: u32,
    pub max_leaf_triangles: usize,
    /// The SAH cost of the tree (TRAVERSAL_COST, TRIANGLE_COST units per ray that
    /// crosses the root box).
    pub sah_cost: f64,
    pub build_ms: f64,
    /// Bytes of the node and triangle arrays (what the GPU stores).
    pub bytes: usize,
}

impl BvhStats {
    /// Triangles that were skipped, for a warning.
    pub fn skipped(&self) -> usize {
        self.degenerate + self.non_finite + self.bad_index
    }
}

/// The built hierarchy: the arrays the GPU reads, and the build's statistics.
#[derive(Clone, Debug)]
pub struct Bvh {
    pub nodes: Vec<BvhNode>,
    pub triangles: Vec<TraceTriangle>,
    pub stats: BvhStats,
}

/// An axis-aligned box in the build (empty: lo = +inf, hi = -inf).
#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: Vec3,
    hi: Vec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb { lo: Vec3::splat(f32::INFINITY), hi: Vec3::splat(f32::NEG_INFINITY) };
    fn grow(&mut self, o: &Aabb) {
        self.lo = self.lo.min(o.lo);
        self.hi = self.hi.max(o.hi);
    }
    fn grow_point(&mut self, p: Vec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }
    /// Half the surface area (the SAH needs ratios only); 0 when empty.
    fn half_area(&self) -> f32 {
        let e = self.hi - self.lo;
        if e.x < 0.0 {
            return 0.0;
        }
        e.x * e.y + e.y * e.z + e.z * e.x
    }
}

/// A triangle during the build: its box, centroid and index in the input. The build
/// reorders these in place (no index indirection on its hot loops).
#[derive(Clone, Copy)]
struct Prim {
    bounds: Aabb,
    centroid: Vec3,
    index: u32,
}

/// Whether the triangle has zero area, judged in f64 (where the cross product of f32
/// edges is exact but for one rounding per component, so only truly collinear corners
/// give exactly 0).
fn is_degenerate(p: &[Vec3; 3]) -> bool {
    let (a, b, c) = (p[0].as_dvec3(), p[1].as_dvec3(), p[2].as_dvec3());
    (b - a).cross(c - a) == DVec3::ZERO
}

impl Bvh {
    /// The BVH of every triangle `scene`'s instances draw, in world space.
    pub fn build(scene: &Scene) -> Result<Bvh> {
        let t0 = Instant::now();
        let mut stats = BvhStats::default();
        let mut tris = Vec::new();
        for (i, inst) in scene.instances.iter().enumerate() {
            let Some(mesh) = scene.meshes.get(inst.mesh) else {
                // Its triangle count is unknown: the instance counts as one.
                stats.input_triangles += 1;
                stats.bad_index += 1;
                continue;
            };
            stats.input_triangles += mesh.indices.len() / 3;
            for (t, idx) in mesh.indices.chunks_exact(3).enumerate() {
                let corner = |k: usize| mesh.vertices.get(idx[k] as usize).map(|v| inst.model_to_world.transform_point3(v.position));
                let (Some(p0), Some(p1), Some(p2)) = (corner(0), corner(1), corner(2)) else {
                    stats.bad_index += 1;
                    continue;
                };
                tris.push(([p0, p1, p2], i as u32, t as u32));
            }
        }
        Self::from_tagged(tris, stats, t0, BVH_MAX_DEPTH)
    }

    /// The BVH of a triangle soup; each triangle's `instance` is 0 and `triangle` its
    /// index in `tris`.
    pub fn from_triangles(tris: &[[Vec3; 3]]) -> Result<Bvh> {
        let t0 = Instant::now();
        let stats = BvhStats { input_triangles: tris.len(), ..Default::default() };
        Self::from_tagged(tris.iter().enumerate().map(|(i, p)| (*p, 0, i as u32)).collect(), stats, t0, BVH_MAX_DEPTH)
    }

    /// As `from_triangles`, with inner nodes only above `max_depth` (tests of the limit,
    /// which real input hardly reaches).
    #[cfg(test)]
    pub(crate) fn from_triangles_max_depth(tris: &[[Vec3; 3]], max_depth: u32) -> Result<Bvh> {
        let stats = BvhStats { input_triangles: tris.len(), ..Default::default() };
        Self::from_tagged(tris.iter().enumerate().map(|(i, p)| (*p, 0, i as u32)).collect(), stats, Instant::now(), max_depth.min(BVH_MAX_DEPTH))
    }

    fn from_tagged(input: Vec<([Vec3; 3], u32, u32)>, mut stats: BvhStats, t0: Instant, max_depth: u32) -> Result<Bvh> {
        let mut kept = Vec::with_capacity(input.len());
        for (p, instance, triangle) in input {
            if !p.iter().all(|v| v.is_finite()) {
                stats.non_finite += 1;
            } else if is_degenerate(&p) {
                stats.degenerate += 1;
            } else {
                kept.push(TraceTriangle { p0: p[0].into(), instance, p1: p[1].into(), triangle, p2: p[2].into(), pad: 0 });
            }
        }
        // BVH_EMPTY is the one index no triangle may have.
        if kept.len() >= BVH_EMPTY as usize {
            return Err(Error::TooManyTriangles(kept.len()));
        }
        let prims: Vec<Prim> = kept
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let mut bounds = Aabb::EMPTY;
                for p in t.positions() {
                    bounds.grow_point(p);
                }
                Prim { bounds, centroid: (bounds.lo + bounds.hi) * 0.5, index: i as u32 }
            })
            .collect();
        let n = prims.len();
        let mut builder = Builder { prims, nodes: Vec::new(), stats: &mut stats, max_depth };
        let root = builder.child(0, n, 0);
        if !matches!(root.1, Child::Inner(_)) {
            let empty = (Aabb::EMPTY, Child::Empty);
            builder.nodes.push(node_of(root, empty));
        }
        let (prims, nodes) = (builder.prims, builder.nodes);
        let triangles: Vec<TraceTriangle> = prims.iter().map(|p| kept[p.index as usize]).collect();
        stats.triangles = triangles.len();
        stats.nodes = nodes.len();
        stats.bytes = std::mem::size_of_val(nodes.as_slice()) + std::mem::size_of_val(triangles.as_slice());
        let mut bvh = Bvh { nodes, triangles, stats };
        bvh.stats.sah_cost = bvh.sah_cost();
        bvh.stats.build_ms = t0.elapsed().as_secs_f64() * 1e3;
        Ok(bvh)
    }

    /// The tree's SAH cost: every node's traversal and every leaf's triangles, weighted
    /// by their box's area relative to the root's (the chance that a ray through the
    /// root box enters them).
    fn sah_cost(&self) -> f64 {
        let area = |lo: [f32; 3], hi: [f32; 3]| {
            let e = DVec3::from(Vec3::from(hi).as_dvec3() - Vec3::from(lo).as_dvec3());
            if e.x < 0.0 {
                0.0
            } else {
                e.x * e.y + e.y * e.z + e.z * e.x
            }
        };
        let root = &self.nodes[0];
        let mut lo = Vec3::from(root.a_lo).min(Vec3::from(root.b_lo));
        let mut hi = Vec3::from(root.a_hi).max(Vec3::from(root.b_hi));
        if root.b_index == BVH_EMPTY && root.b_count == 0 {
            (lo, hi) = (root.a_lo.into(), root.a_hi.into());
        }
        let root_area = area(lo.into(), hi.into());
        if root_area <= 0.0 {
            return TRAVERSAL_COST as f64;
        }
        let mut cost = TRAVERSAL_COST as f64;
        for node in &self.nodes {
            for c in node.children() {
                let a = area(c.lo.into(), c.hi.into()) / root_area;
                match c.kind {
                    Child::Empty => {}
                    Child::Inner(_) => cost += a * TRAVERSAL_COST as f64,
                    Child::Leaf { count, .. } => cost += a * count as f64 * TRIANGLE_COST as f64,
                }
            }
        }
        cost
    }
}

fn node_of(a: (Aabb, Child), b: (Aabb, Child)) -> BvhNode {
    let slot = |k: Child| match k {
        Child::Empty => (BVH_EMPTY, 0),
        Child::Inner(n) => (n, 0),
        Child::Leaf { first, count } => (first, count),
    };
    let ((ai, ac), (bi, bc)) = (slot(a.1), slot(b.1));
    // An empty child's box is stored as a point at the origin: its kind, not the box,
    // says it holds nothing (an inverted box's slabs would read as the whole line).
    let fix = |bx: Aabb, k: Child| if k == Child::Empty { (Vec3::ZERO, Vec3::ZERO) } else { (bx.lo, bx.hi) };
    let ((alo, ahi), (blo, bhi)) = (fix(a.0, a.1), fix(b.0, b.1));
    BvhNode { a_lo: alo.into(), a_index: ai, a_hi: ahi.into(), a_count: ac, b_lo: blo.into(), b_index: bi, b_hi: bhi.into(), b_count: bc }
}

struct Builder<'a> {
    /// Every range the build hands out is a contiguous slice of these.
    prims: Vec<Prim>,
    nodes: Vec<BvhNode>,
    stats: &'a mut BvhStats,
    /// Ranges at this depth become leaves (BVH_MAX_DEPTH but in tests).
    max_depth: u32,
}

/// A candidate split: the axis, the first bin of the right side and the SAH cost.
struct Split {
    axis: usize,
    bin: usize,
    cost: f32,
}

impl Builder<'_> {
    /// The child for order[first..first + count] at `depth`: a leaf, nothing, or an inner
    /// node (pushed, then its children built).
    fn child(&mut self, first: usize, count: usize, depth: u32) -> (Aabb, Child) {
        let mut bounds = Aabb::EMPTY;
        let mut centroids = Aabb::EMPTY;
        for p in &self.prims[first..first + count] {
            bounds.grow(&p.bounds);
            centroids.grow_point(p.centroid);
        }
        if count == 0 {
            return (bounds, Child::Empty);
        }
        let leaf_cost = count as f32 * TRIANGLE_COST;
        let split = self.best_split(first, count, &bounds, &centroids);
        let wants_leaf = count <= MAX_LEAF_TRIANGLES && split.as_ref().is_none_or(|s| s.cost >= leaf_cost);
        if wants_leaf || depth >= self.max_depth || count == 1 {
            return (bounds, self.leaf(first, count));
        }
        let mid = match split {
            Some(s) => self.partition(first, count, &centroids, s.axis, s.bin),
            // Every centroid in one point: halves in the order given.
            None => first + count / 2,
        };
        let index = self.nodes.len() as u32;
        self.stats.max_depth = self.stats.max_depth.max(depth);
        self.nodes.push(BvhNode::zeroed_node());
        let a = self.child(first, mid - first, depth + 1);
        let b = self.child(mid, first + count - mid, depth + 1);
        self.nodes[index as usize] = node_of(a, b);
        (bounds, Child::Inner(index))
    }

    fn leaf(&mut self, first: usize, count: usize) -> Child {
        self.stats.leaves += 1;
        self.stats.max_leaf_triangles = self.stats.max_leaf_triangles.max(count);
        Child::Leaf { first: first as u32, count: count as u32 }
    }

    /// The bin of a centroid along `axis`, as both the sweep and the partition compute it.
    fn bin(centroids: &Aabb, axis: usize, c: Vec3) -> usize {
        let extent = centroids.hi[axis] - centroids.lo[axis];
        let k = ((c[axis] - centroids.lo[axis]) / extent * SAH_BINS as f32) as usize;
        k.min(SAH_BINS - 1)
    }

    /// The cheapest binned split over the three axes (None when the centroids coincide),
    /// every axis binned in one pass over the range.
    fn best_split(&self, first: usize, count: usize, bounds: &Aabb, centroids: &Aabb) -> Option<Split> {
        let parent = bounds.half_area();
        let axes: Vec<usize> = (0..3).filter(|&a| centroids.hi[a] - centroids.lo[a] > 0.0).collect();
        let mut boxes = [[Aabb::EMPTY; SAH_BINS]; 3];
        let mut counts = [[0usize; SAH_BINS]; 3];
        for p in &self.prims[first..first + count] {
            for &axis in &axes {
                let k = Self::bin(centroids, axis, p.centroid);
                boxes[axis][k].grow(&p.bounds);
                counts[axis][k] += 1;
            }
        }
        let mut best: Option<Split> = None;
        for &axis in &axes {
            let (boxes, counts) = (&boxes[axis], &counts[axis]);
            // right[k]: area and count of bins k.. (the right side of a split before bin k).
            let mut right = [(0f32, 0usize); SAH_BINS];
            let (mut acc, mut n) = (Aabb::EMPTY, 0);
            for k in (1..SAH_BINS).rev() {
                acc.grow(&boxes[k]);
                n += counts[k];
                right[k] = (acc.half_area(), n);
            }
            let (mut acc, mut n) = (Aabb::EMPTY, 0);
            for k in 1..SAH_BINS {
                acc.grow(&boxes[k - 1]);
                n += counts[k - 1];
                let (ra, rn) = right[k];
                if n == 0 || rn == 0 {
                    continue;
                }
                let cost = TRAVERSAL_COST + TRIANGLE_COST * (acc.half_area() * n as f32 + ra * rn as f32) / parent.max(f32::MIN_POSITIVE);
                if best.as_ref().is_none_or(|b| cost < b.cost) {
                    best = Some(Split { axis, bin: k, cost });
                }
            }
        }
        best
    }

    /// Moves the range's prims whose bin is below `bin` to its front; returns where the
    /// rest begins.
    fn partition(&mut self, first: usize, count: usize, centroids: &Aabb, axis: usize, bin: usize) -> usize {
        let slice = &mut self.prims[first..first + count];
        let mut left = 0;
        for k in 0..slice.len() {
            if Self::bin(centroids, axis, slice[k].centroid) < bin {
                slice.swap(left, k);
                left += 1;
            }
        }
        first + left
    }
}

impl BvhNode {
    fn zeroed_node() -> BvhNode {
        bytemuck::Zeroable::zeroed()
    }
}
