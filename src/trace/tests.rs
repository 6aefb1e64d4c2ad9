//! The BVH and the CPU traversal against brute force, the watertight test against an
//! independent f64 intersection and on closed meshes, and the corner cases.

use super::bvh::{Child, BVH_MAX_DEPTH, MAX_LEAF_TRIANGLES};
use super::intersect::{edge_function, ray_triangle, RayPre};
use super::testgen::{closed_ball, edge_rays, rand_dir, rand_vec, soup};
use super::{Bvh, Ray};
use crate::rng::XorShift64Star;
use glam::{DVec3, Vec3};




/// Rays from around the unit cube in random directions; every third with a finite
/// interval (tmin > 0, a finite tmax), as shadow and secondary rays have.
fn rays(seed: u64, n: usize) -> Vec<Ray> {
    let mut r = XorShift64Star::new(seed);
    (0..n)
        .map(|k| {
            let mut ray = Ray::new(rand_vec(&mut r, -0.5, 1.5), rand_dir(&mut r));
            if k % 3 == 0 {
                ray.tmin = 0.1 * r.next_f64() as f32;
                ray.tmax = ray.tmin + 1.5 * r.next_f64() as f32;
            }
            ray
        })
        .collect()
}

/// Relative distance within which two triangles' hits are a tie: the traversal prunes a
/// box whose entry is beyond the best hit so far, and the box's rounded entry and the
/// triangle's rounded distance can differ by a few ulps where both are the same point
/// (the triangle lies on the box's face), so of two hits this close either may win.
const TIE_REL: f32 = 4.0 * f32::EPSILON;

/// The traversal's hit equals brute force's, up to a tie between two triangles.
fn same_hit(got: Option<super::Hit>, want: Option<super::Hit>) -> bool {
    match (got, want) {
        (Some(g), Some(w)) => g == w || (g.t - w.t).abs() <= TIE_REL * w.t,
        (g, w) => g == w,
    }
}

/// Every triangle index lies in exactly one leaf, every child box holds what is below
/// it, and the depth and leaf sizes keep to the build's limits.
fn check_structure(bvh: &Bvh) {
    check_structure_to(bvh, BVH_MAX_DEPTH)
}

fn check_structure_to(bvh: &Bvh, max_depth: u32) {
    let mut seen = vec![0u32; bvh.triangles.len()];
    let mut stack = vec![(0u32, 0u32)];
    let mut depth_max = 0;
    while let Some((index, depth)) = stack.pop() {
        depth_max = depth_max.max(depth);
        for c in bvh.nodes[index as usize].children() {
            match c.kind {
                Child::Empty => {}
                Child::Inner(n) => {
                    for g in bvh.nodes[n as usize].children() {
                        if g.kind != Child::Empty {
                            assert!(g.lo.cmpge(c.lo).all() && g.hi.cmple(c.hi).all(), "node {n}'s child box {g:?} is outside its parent's {c:?}");
                        }
                    }
                    stack.push((n, depth + 1));
                }
                Child::Leaf { first, count } => {
                    assert!(count as usize <= MAX_LEAF_TRIANGLES || depth + 1 >= max_depth, "a leaf of {count} above the depth limit");
                    for i in first..first + count {
                        seen[i as usize] += 1;
                        for p in bvh.triangles[i as usize].positions() {
                            assert!(p.cmpge(c.lo).all() && p.cmple(c.hi).all(), "triangle {i} sticks out of its leaf box");
                        }
                    }
                }
            }
        }
    }
    assert!(seen.iter().all(|&s| s == 1), "every triangle in exactly one leaf");
    assert!(depth_max < max_depth, "inner node at depth {depth_max}");
    assert_eq!(bvh.stats.max_depth, if bvh.nodes.len() > 1 || matches!(bvh.nodes[0].children()[0].kind, Child::Inner(_)) { depth_max } else { 0 });
    assert_eq!(bvh.stats.nodes, bvh.nodes.len());
    assert_eq!(bvh.stats.bytes, bvh.nodes.len() * 64 + bvh.triangles.len() * 48);
}

#[test]
fn closest_and_any_hit_equal_brute_force_on_random_soups() {
    for (seed, n, size) in [(1u64, 1usize, 0.5f32), (2, 7, 0.5), (3, 100, 0.2), (4, 3000, 0.05), (5, 3000, 0.5)] {
        let tris = soup(seed, n, size);
        let bvh = Bvh::from_triangles(&tris).unwrap();
        check_structure(&bvh);
        assert_eq!(bvh.stats.triangles, n);
        let (mut hits, mut total) = (0, 0);
        for ray in rays(seed + 100, 4000) {
            let want = bvh.brute_force_closest(&ray);
            let got = bvh.closest_hit(&ray);
            assert!(same_hit(got, want), "soup {seed} ({n} triangles), ray {ray:?}: {got:?} vs {want:?}");
            assert_eq!(bvh.any_hit(&ray), want.is_some(), "any hit, soup {seed}, ray {ray:?}");
            hits += want.is_some() as usize;
            total += 1;
        }
        // Both outcomes must be exercised for the comparison to mean something.
        let enough = if n >= 100 { total / 20 } else { 0 };
        assert!(hits > enough && hits < total, "soup {seed}: {hits} of {total} rays hit");
        // The reference's triangle ids name the input: the soup's triangle `triangle`.
        for t in &bvh.triangles {
            assert_eq!(t.positions(), tris[t.triangle as usize]);
        }
    }
}

/// An independent intersection in f64 (Möller and Trumbore 1997): distance and the
/// barycentric weights of p1, p2.
fn moller_trumbore(o: DVec3, d: DVec3, p: [Vec3; 3]) -> Option<(f64, f64, f64)> {
    let (p0, p1, p2) = (p[0].as_dvec3(), p[1].as_dvec3(), p[2].as_dvec3());
    let (e1, e2) = (p1 - p0, p2 - p0);
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det == 0.0 {
        return None;
    }
    let s = o - p0;
    let u = s.dot(pv) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    let t = e2.dot(q) / det;
    Some((t, u, v))
}

/// Barycentric weights this far from 0 decide hit or miss beyond any f32 rounding.
const EDGE_MARGIN: f64 = 1e-4;
/// Relative distance error of the f32 test: a few dozen roundings, well inside 1e-5 for
/// triangles that are not near-parallel to the ray (|cos| > 0.05 here).
const T_REL_TOL: f64 = 1e-5;

#[test]
fn watertight_test_agrees_with_an_f64_intersection_away_from_edges() {
    let mut r = XorShift64Star::new(7);
    let (mut checked, mut hits) = (0, 0);
    for _ in 0..200_000 {
        let p = [rand_vec(&mut r, -1.0, 1.0), rand_vec(&mut r, -1.0, 1.0), rand_vec(&mut r, -1.0, 1.0)];
        // Aimed at a point of the triangle's plane with barycentrics in [-0.5, 1.5]: about
        // a third of the rays hit.
        let (bu, bv) = (2.0 * r.next_f64() as f32 - 0.5, 2.0 * r.next_f64() as f32 - 0.5);
        let target = p[0] + (p[1] - p[0]) * bu + (p[2] - p[0]) * bv;
        let o = rand_vec(&mut r, -2.0, 2.0);
        let d = (target - o) * (0.5 + r.next_f64() as f32);
        let n = (p[1] - p[0]).as_dvec3().cross((p[2] - p[0]).as_dvec3());
        let Some((t, u, v)) = moller_trumbore(o.as_dvec3(), d.as_dvec3(), p) else { continue };
        if n.normalize().dot(d.as_dvec3().normalize()).abs() < 0.05 || t.abs() < 1e-3 {
            continue;
        }
        let w = 1.0 - u - v;
        let inside = u > 0.0 && v > 0.0 && w > 0.0 && t > 0.0;
        if u.abs().min(v.abs()).min(w.abs()) < EDGE_MARGIN {
            continue;
        }
        checked += 1;
        let got = ray_triangle(&RayPre::new(o, d), p[0], p[1], p[2], 0.0, f32::INFINITY);
        assert_eq!(got.is_some(), inside, "triangle {p:?}, ray {o:?} {d:?}: f64 says t {t} u {u} v {v}");
        if let Some(h) = got {
            hits += 1;
            assert!((h.t as f64 - t).abs() <= T_REL_TOL * t, "t {} vs {t}", h.t);
            // Barycentrics' error grows as the triangle thins (a position error over its
            // altitude): judged on triangles whose area is at least a tenth of the
            // square of their longest edge.
            let longest = [(p[1] - p[0]), (p[2] - p[1]), (p[0] - p[2])].iter().map(|e| e.as_dvec3().length_squared()).fold(0.0, f64::max);
            if 0.5 * n.length() >= 0.1 * longest {
                assert!((h.b1 as f64 - u).abs() < 1e-5 && (h.b2 as f64 - v).abs() < 1e-5, "barycentrics {h:?} vs {u} {v}");
            }
        }
    }
    assert!(checked > 100_000 && hits > 20_000, "{checked} checked, {hits} hits");
}

#[test]
fn edge_functions_have_the_exact_sign_where_the_rounded_products_tie() {
    // a*b and c*d round to the same f32 but differ exactly: only the error-free
    // products can tell their order. The exact value in f64: each product of two f32
    // is exact there, and the one rounding of their difference keeps its sign.
    let mut r = XorShift64Star::new(11);
    let mut ties = 0;
    for _ in 0..200_000 {
        let (a, b) = (rand_vec(&mut r, -2.0, 2.0).x, rand_vec(&mut r, -2.0, 2.0).x);
        let k = 1 + r.below(20) as u32;
        // c = a nudged by k ulps, d = a*b/c rounded: c*d lands within an ulp of a*b.
        let c = f32::from_bits(a.to_bits().wrapping_add(k));
        let d = (a * b) / c;
        let exact = a as f64 * b as f64 - c as f64 * d as f64;
        if a * b == c * d {
            ties += 1;
        }
        let e = edge_function(a, b, c, d);
        assert_eq!(e.partial_cmp(&0.0), exact.partial_cmp(&0.0), "{a} {b} {c} {d}: {e} vs exact {exact}");
        // The same edge seen from the neighbouring triangle is the exact negation.
        assert_eq!(edge_function(d, c, b, a), -e);
    }
    assert!(ties > 10_000, "only {ties} ties: the inputs do not test the fallback");
}



#[test]
fn rays_through_shared_edges_and_vertices_never_slip_through() {
    for n in [3u32, 16] {
        let tris = closed_ball(n);
        let bvh = Bvh::from_triangles(&tris).unwrap();
        assert_eq!(bvh.stats.skipped(), 0);
        check_structure(&bvh);
        let rays = edge_rays(&tris, 21 + n as u64, 100_000);
        let misses = rays.iter().filter(|r| bvh.closest_hit(r).is_none()).count();
        let brute = rays.iter().step_by(10).filter(|r| bvh.brute_force_closest(r).is_none()).count();
        let occluded = rays.iter().filter(|r| !bvh.any_hit(r)).count();
        assert_eq!((misses, brute, occluded), (0, 0, 0), "{n}x{n} ball: rays through edges and vertices that found no triangle");
    }
}

#[test]
fn an_empty_scene_has_a_root_and_no_hits() {
    for bvh in [Bvh::from_triangles(&[]).unwrap(), Bvh::build(&crate::scene::Scene { instances: vec![], ..crate::scene::builtin::sphere() }).unwrap()] {
        assert_eq!(bvh.nodes.len(), 1);
        assert!(bvh.nodes[0].children().iter().all(|c| c.kind == Child::Empty));
        for ray in rays(3, 100) {
            assert_eq!(bvh.closest_hit(&ray), None);
            assert!(!bvh.any_hit(&ray));
        }
    }
}

#[test]
fn degenerate_and_non_finite_triangles_are_skipped_and_counted() {
    // Exactly representable collinear points: a, 2a, 1.5a, 4a.
    let (a, b) = (Vec3::new(0.25, 0.5, 0.75), Vec3::new(0.5, 1.0, 1.5));
    let bad = vec![
        [a, a, a],
        [a, b, b],
        [a, b, Vec3::new(0.375, 0.75, 1.125)],
        [a, b, Vec3::new(1.0, 2.0, 3.0)],
        [a, b, Vec3::new(f32::NAN, 0.0, 0.0)],
        [a, Vec3::splat(f32::INFINITY), b],
    ];
    let bvh = Bvh::from_triangles(&bad).unwrap();
    assert_eq!((bvh.stats.degenerate, bvh.stats.non_finite, bvh.stats.triangles), (4, 2, 0));
    assert_eq!(bvh.stats.skipped(), 6);
    for ray in rays(5, 500) {
        assert_eq!(bvh.closest_hit(&ray), None);
    }
    // Mixed in with good ones, the good ones are still found.
    let mut mixed = soup(9, 200, 0.3);
    mixed.extend(bad.iter().cycle().take(60));
    let bvh = Bvh::from_triangles(&mixed).unwrap();
    assert_eq!((bvh.stats.triangles, bvh.stats.skipped()), (200, 60));
    for ray in rays(6, 2000) {
        let (got, want) = (bvh.closest_hit(&ray), bvh.brute_force_closest(&ray));
        assert!(same_hit(got, want), "{got:?} vs {want:?}");
    }
}

#[test]
fn pathological_spacing_stays_within_the_depth_limit() {
    // Triangles at x = 2^-k: every SAH split peels a few off the end, a deep and thin
    // tree (about 30 levels), which traversal handles like any other.
    let tris: Vec<[Vec3; 3]> = (0..120).map(|k| {
        let x = 0.5f32.powi(k);
        [Vec3::new(x, 0.0, 0.0), Vec3::new(x, 1.0, 0.0), Vec3::new(x, 0.0, 1.0)]
    }).collect();
    let bvh = Bvh::from_triangles(&tris).unwrap();
    check_structure(&bvh);
    assert!(bvh.stats.max_depth < BVH_MAX_DEPTH);
    let mut r = XorShift64Star::new(4);
    for _ in 0..2000 {
        let ray = Ray::new(Vec3::new(-1.0, 0.3 * r.next_f64() as f32, 0.3 * r.next_f64() as f32), Vec3::new(1.0, 0.01, 0.01) + rand_vec(&mut r, -0.01, 0.01));
        let (got, want) = (bvh.closest_hit(&ray), bvh.brute_force_closest(&ray));
        assert!(same_hit(got, want), "{got:?} vs {want:?}");
    }
}

#[test]
fn the_depth_limit_makes_leaves_and_traversal_still_finds_every_hit() {
    let tris = soup(31, 3000, 0.1);
    for limit in [1u32, 3, 6] {
        let bvh = Bvh::from_triangles_max_depth(&tris, limit).unwrap();
        check_structure_to(&bvh, limit);
        assert!(bvh.stats.max_leaf_triangles > MAX_LEAF_TRIANGLES, "limit {limit}: the limit did not bind");
        for ray in rays(32, 2000) {
            let (got, want) = (bvh.closest_hit(&ray), bvh.brute_force_closest(&ray));
            assert!(same_hit(got, want), "limit {limit}: {got:?} vs {want:?}");
            assert_eq!(bvh.any_hit(&ray), want.is_some());
        }
    }
}

#[test]
fn a_scenes_triangles_are_in_world_space_and_name_their_source() {
    let scene = crate::scene::builtin::spheres_with(16, 8);
    let bvh = Bvh::build(&scene).unwrap();
    check_structure(&bvh);
    let input: usize = scene.instances.iter().map(|i| scene.meshes[i.mesh].indices.len() / 3).sum();
    assert_eq!(bvh.stats.input_triangles, input);
    assert_eq!(bvh.stats.triangles + bvh.stats.skipped(), input);
    let mut seen = std::collections::HashSet::new();
    for t in &bvh.triangles {
        assert!(seen.insert((t.instance, t.triangle)), "triangle {t:?} twice");
        let inst = &scene.instances[t.instance as usize];
        let mesh = &scene.meshes[inst.mesh];
        for (k, p) in t.positions().into_iter().enumerate() {
            let v = mesh.vertices[mesh.indices[3 * t.triangle as usize + k] as usize].position;
            assert_eq!(p, inst.model_to_world.transform_point3(v));
        }
    }
    assert!(bvh.stats.sah_cost > 1.0 && bvh.stats.leaves > 0 && bvh.stats.build_ms >= 0.0);
}

/// The control for the test above: the same rays through f32 Möller-Trumbore (not
/// watertight: each triangle rounds its own edge vectors) do slip through, so the rays
/// really probe the edges.
#[test]
fn a_test_that_is_not_watertight_leaks_on_the_same_rays() {
    let mt = |o: Vec3, d: Vec3, p: &[Vec3; 3]| {
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let pv = d.cross(e2);
        let det = e1.dot(pv);
        let s = o - p[0];
        let u = s.dot(pv) / det;
        let q = s.cross(e1);
        let v = d.dot(q) / det;
        u >= 0.0 && v >= 0.0 && u + v <= 1.0 && e2.dot(q) / det > 0.0
    };
    let tris = closed_ball(16);
    let rays = edge_rays(&tris, 37, 20_000);
    let leaks = rays.iter().filter(|r| !tris.iter().any(|t| mt(r.origin, r.direction, t))).count();
    eprintln!("f32 Möller-Trumbore: {leaks} of {} edge rays slipped through", rays.len());
    assert!(leaks > 0, "the edge rays never found a crack: they do not test watertightness");
}

#[test]
fn the_box_scale_is_five_ulps_of_one_as_trace_glsl_writes_it() {
    assert_eq!(super::intersect::BOX_FAR_SCALE, 1.0 + 5.0 * f32::EPSILON);
    assert_eq!(std::mem::size_of::<super::BvhNode>(), 64);
    assert_eq!(std::mem::size_of::<super::TraceTriangle>(), 48);
    assert_eq!(std::mem::size_of::<Ray>(), 32);
}
