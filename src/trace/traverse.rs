//! The CPU reference traversal: closest hit and any hit over a [`Bvh`], stack-based,
//! testing both child boxes of a node and visiting the nearer first. trace.glsl's
//! `traceClosest` and `traceAny` are the same loops.

use super::bvh::{Bvh, Child, BVH_STACK_SIZE};
use super::intersect::{ray_box, ray_triangle, RayPre};
use glam::Vec3;

/// A ray: origin, direction (any length; distances are in its units) and the interval of
/// distances it accepts (tmin >= 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Ray {
    pub origin: Vec3,
    pub tmin: f32,
    pub direction: Vec3,
    pub tmax: f32,
}

impl Ray {
    pub fn new(origin: Vec3, direction: Vec3) -> Ray {
        Ray { origin, tmin: 0.0, direction, tmax: f32::INFINITY }
    }
}

/// The nearest triangle a ray meets: its distance, its index in [`Bvh::triangles`] (BVH
/// order; the triangle's `instance` and `triangle` name it in the scene) and the
/// barycentric weights of its p1 and p2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub triangle: u32,
    pub b1: f32,
    pub b2: f32,
}

/// Whether a hit at `t` on triangle `tri` replaces the best so far. Equal distances go to
/// the lower index, so that the answer does not depend on the order triangles are met in
/// (a ray through a shared edge meets both at one distance).
pub fn closer(t: f32, tri: u32, best_t: f32, best_tri: u32) -> bool {
    t < best_t || (t == best_t && tri < best_tri)
}

impl Bvh {
    /// The nearest hit within [ray.tmin, ray.tmax], or None.
    pub fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        let pre = RayPre::new(ray.origin, ray.direction);
        let mut best: Option<Hit> = None;
        let mut best_t = ray.tmax;
        let mut stack = [(0u32, 0f32); BVH_STACK_SIZE];
        let mut top = 1usize;
        stack[0] = (0, ray.tmin);
        while top > 0 {
            top -= 1;
            let (index, enter) = stack[top];
            if enter > best_t {
                continue;
            }
            let node = &self.nodes[index as usize];
            let mut inner: [(u32, f32); 2] = [(0, 0.0); 2];
            let mut count = 0;
            for child in node.children() {
                let Some(t) = ray_box(&pre, child.lo, child.hi, ray.tmin, best_t) else { continue };
                match child.kind {
                    Child::Empty => {}
                    Child::Leaf { first, count: n } => {
                        for i in first..first + n {
                            let [p0, p1, p2] = self.triangles[i as usize].positions();
                            if let Some(h) = ray_triangle(&pre, p0, p1, p2, ray.tmin, best_t) {
                                if closer(h.t, i, best_t, best.map_or(u32::MAX, |b| b.triangle)) {
                                    best_t = h.t;
                                    best = Some(Hit { t: h.t, triangle: i, b1: h.b1, b2: h.b2 });
                                }
                            }
                        }
                    }
                    Child::Inner(n) => {
                        inner[count] = (n, t);
                        count += 1;
                    }
                }
            }
            // The farther child goes on the stack first, so the nearer is popped next.
            if count == 2 && inner[0].1 < inner[1].1 {
                inner.swap(0, 1);
            }
            for &entry in &inner[..count] {
                if top < BVH_STACK_SIZE {
                    stack[top] = entry;
                    top += 1;
                }
            }
        }
        best
    }

    /// Whether anything lies within [ray.tmin, ray.tmax] (a shadow ray's question).
    pub fn any_hit(&self, ray: &Ray) -> bool {
        let pre = RayPre::new(ray.origin, ray.direction);
        let mut stack = [0u32; BVH_STACK_SIZE];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            for child in node.children() {
                if ray_box(&pre, child.lo, child.hi, ray.tmin, ray.tmax).is_none() {
                    continue;
                }
                match child.kind {
                    Child::Empty => {}
                    Child::Leaf { first, count } => {
                        for i in first..first + count {
                            let [p0, p1, p2] = self.triangles[i as usize].positions();
                            if ray_triangle(&pre, p0, p1, p2, ray.tmin, ray.tmax).is_some() {
                                return true;
                            }
                        }
                    }
                    Child::Inner(n) => {
                        if top < BVH_STACK_SIZE {
                            stack[top] = n;
                            top += 1;
                        }
                    }
                }
            }
        }
        false
    }

    /// The nearest hit by testing every triangle (the reference the BVH is checked with).
    pub fn brute_force_closest(&self, ray: &Ray) -> Option<Hit> {
        let pre = RayPre::new(ray.origin, ray.direction);
        let mut best: Option<Hit> = None;
        let mut best_t = ray.tmax;
        for (i, tri) in self.triangles.iter().enumerate() {
            let [p0, p1, p2] = tri.positions();
            if let Some(h) = ray_triangle(&pre, p0, p1, p2, ray.tmin, best_t) {
                if closer(h.t, i as u32, best_t, best.map_or(u32::MAX, |b| b.triangle)) {
                    best_t = h.t;
                    best = Some(Hit { t: h.t, triangle: i as u32, b1: h.b1, b2: h.b2 });
                }
            }
        }
        best
    }
}
