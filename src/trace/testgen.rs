//! Test geometry shared by the unit tests and tests/trace.rs: random triangle soups, a
//! closed tessellated ball, and rays aimed at its edges and vertices.

use super::Ray;
use crate::rng::XorShift64Star;
use glam::Vec3;

pub fn rand_vec(r: &mut XorShift64Star, lo: f32, hi: f32) -> Vec3 {
    let mut c = || lo + (hi - lo) * r.next_f64() as f32;
    Vec3::new(c(), c(), c())
}

pub fn rand_dir(r: &mut XorShift64Star) -> Vec3 {
    loop {
        let v = rand_vec(r, -1.0, 1.0);
        if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
            return v.normalize();
        }
    }
}

/// `n` triangles in the unit cube, each corner within `size` of the first.
pub fn soup(seed: u64, n: usize, size: f32) -> Vec<[Vec3; 3]> {
    let mut r = XorShift64Star::new(seed);
    (0..n)
        .map(|_| {
            let a = rand_vec(&mut r, 0.0, 1.0);
            [a, a + rand_vec(&mut r, -size, size), a + rand_vec(&mut r, -size, size)]
        })
        .collect()
}

/// A closed, bumpy, tessellated ball: a cube's six faces cut into n × n squares on
/// shared integer grid points (so neighbours share exactly the same corner values),
/// pushed out to a radius that varies with direction, each square split in two.
pub fn closed_ball(n: u32) -> Vec<[Vec3; 3]> {
    let point = |g: [i32; 3]| {
        let q = Vec3::new(g[0] as f32, g[1] as f32, g[2] as f32) / n as f32 * 2.0 - Vec3::ONE;
        let d = q.normalize();
        d * (1.0 + 0.15 * (3.0 * d.x).sin() * (2.0 * d.y).cos() + 0.1 * (5.0 * d.z).sin())
    };
    let n = n as i32;
    let mut tris = Vec::new();
    for axis in 0..3 {
        for side in [0, n] {
            for i in 0..n {
                for j in 0..n {
                    let g = |a: i32, b: i32| {
                        let mut v = [0; 3];
                        v[axis] = side;
                        v[(axis + 1) % 3] = a;
                        v[(axis + 2) % 3] = b;
                        point(v)
                    };
                    let (p00, p10, p11, p01) = (g(i, j), g(i + 1, j), g(i + 1, j + 1), g(i, j + 1));
                    // Alternate the diagonal so that edges run in every direction.
                    if (i + j) % 2 == 0 {
                        tris.push([p00, p10, p11]);
                        tris.push([p00, p11, p01]);
                    } else {
                        tris.push([p00, p10, p01]);
                        tris.push([p10, p11, p01]);
                    }
                }
            }
        }
    }
    tris
}

/// Rays aimed at the closed ball's vertices and at points on its edges: from the
/// centre (inside, so every ray must hit), and from outside along the radius toward the
/// point (which enters the star-shaped ball there).
pub fn edge_rays(tris: &[[Vec3; 3]], seed: u64, n: usize) -> Vec<Ray> {
    let mut r = XorShift64Star::new(seed);
    (0..n)
        .map(|k| {
            let t = &tris[r.below(tris.len())];
            let e = r.below(3);
            let (a, b) = (t[e], t[(e + 1) % 3]);
            let q = if k % 4 == 0 { a } else { a + (b - a) * r.next_f64() as f32 };
            if k % 2 == 0 {
                Ray::new(Vec3::ZERO, q)
            } else {
                Ray::new(q * 3.0, q - q * 3.0)
            }
        })
        .collect()
}
