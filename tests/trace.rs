//! GPU traversal (glsl/include/trace.glsl through glsl/trace_test.comp) against the CPU
//! reference (src/trace/traverse.rs), under validation: the built-in `spheres` scene, the
//! Duck, and a closed tessellated ball hit through its edges and vertices. Both sides run
//! the same fp32 operations (trace.glsl is `precise`), but Vulkan lets a shader's
//! division be 2.5 ULP off, so distances and barycentrics agree within what those
//! divisions can move them by (`division_bounds`, derived per ray and triangle), and
//! where two triangles are hit at one distance (a shared edge) or a ray grazes a
//! triangle's border, either answer may come out; those cases are counted and bounded.

use glam::Vec3;
use kagami::rng::XorShift64Star;
use kagami::scene::Scene;
use kagami::trace::gpu::{self, GpuBvh, GpuHit, TRACE_NO_HIT};
use kagami::trace::intersect::{ray_triangle, RayPre};
use kagami::trace::testgen::{closed_ball, edge_rays, rand_dir};
use kagami::trace::{Bvh, Ray};

/// Two different triangles hit at one distance (a shared edge or vertex) count as a tie
/// within this relative distance (about 80 ULP) or their own division bounds.
const T_REL_TOL: f32 = 1e-5;
/// A hit whose smallest barycentric weight is below this lies on the triangle's border,
/// where the shear's few-ULP difference can move the ray to the other side.
const BORDER: f32 = 1e-4;
/// Of rays not aimed at edges, at most this fraction may be border cases or ties.
const MAX_BORDER_FRACTION: f64 = 0.005;
/// How far apart one division can come out on the two sides, relative: the CPU's is
/// correctly rounded (half an ULP), Vulkan lets the GPU's be 2.5 ULP off.
const DIVISION_REL: f64 = 3.0 * f32::EPSILON as f64;
/// The margin over the first-order estimate in `division_bounds` (it drops products
/// of two errors and the products' own roundings, which both sides share).
const BOUND_SAFETY: f64 = 2.0;

/// How far the GPU's answer may lie from the CPU's for this ray and triangle (t's only
/// where the hit's distance was given).
struct Bounds {
    b1: f64,
    b2: f64,
    t: Option<f64>,
}

impl Bounds {
    fn t(&self) -> f64 {
        self.t.expect("division_bounds was given the hit's t")
    }
}

/// The only operations whose results may differ between the two sides are the
/// divisions (trace.glsl is `precise`): the shear sx = d_kx / d_kz, sy = d_ky / d_kz
/// moves each vertex's sheared coordinates by up to DIVISION_REL · |s| · |p_kz|, and u,
/// v, w (the edge functions, products of those coordinates) and det = u + v + w carry
/// that to b = v / det, w / det; sz = 1 / d_kz scales the vertices' z, which with u, v,
/// w makes T, and t = T / det. A triangle seen at a grazing angle has a small det
/// against large coordinates: there the same shear error moves the answer far more
/// than face-on.
fn division_bounds(ray: &Ray, tri: [Vec3; 3], b1: f32, b2: f32, t: Option<f32>) -> Bounds {
    let pre = RayPre::new(ray.origin, ray.direction);
    let (sx, sy, sz) = (pre.sx as f64, pre.sy as f64, pre.sz as f64);
    let eps = f32::EPSILON as f64;
    // (x, y, the bound on their movement, z scaled by sz)
    let sheared = |p: Vec3| {
        let a = (p - ray.origin).as_dvec3();
        let (x, y, z) = (a[pre.kx], a[pre.ky], a[pre.kz]);
        (x - sx * z, y - sy * z, DIVISION_REL * sx.abs().max(sy.abs()) * z.abs(), sz * z)
    };
    let (a, b, c) = (sheared(tri[0]), sheared(tri[1]), sheared(tri[2]));
    type P = (f64, f64, f64, f64);
    let size = |p: P| p.0.abs() + p.1.abs();
    let edge = |p: P, q: P| p.0 * q.1 - p.1 * q.0;
    // The edge function of (p, q) moves by at most |q| · Δp + |p| · Δq, and its two
    // products, now of other inputs, round differently: up to an ULP of each.
    let rounding = |p: P, q: P| eps * ((p.0 * q.1).abs() + (p.1 * q.0).abs());
    let du = b.2 * size(c) + c.2 * size(b) + rounding(c, b);
    let dv = c.2 * size(a) + a.2 * size(c) + rounding(a, c);
    let dw = a.2 * size(b) + b.2 * size(a) + rounding(b, a);
    let (u, v, w) = (edge(c, b), edge(a, c), edge(b, a));
    let det = (u + v + w).abs();
    if det == 0.0 {
        return Bounds { b1: f64::INFINITY, b2: f64::INFINITY, t: t.map(|_| f64::INFINITY) };
    }
    let ddet = du + dv + dw;
    let bound = |d: f64, x: f64| BOUND_SAFETY * ((d + x.abs() * ddet) / det + DIVISION_REL * x.abs());
    // T = u az + v bz + w cz: each term moves with its edge function and with sz (a
    // division, so z_i by DIVISION_REL), and its products round differently.
    let terms = [(u, du, a.3), (v, dv, b.3), (w, dw, c.3)];
    let dt_sum: f64 = terms.iter().map(|&(e, de, z)| de * z.abs() + e.abs() * (DIVISION_REL + eps) * z.abs() + eps * (e * z).abs()).sum();
    Bounds { b1: bound(dv, b1 as f64), b2: bound(dw, b2 as f64), t: t.map(|t| bound(dt_sum, t as f64)) }
}

struct Tally {
    rays: usize,
    hits: usize,
    ties: usize,
    border: usize,
    worst_rel: f32,
    /// The largest barycentric difference over its bound (division_bounds).
    worst_bary_ratio: f64,
}

fn min_weight(b1: f32, b2: f32) -> f32 {
    b1.min(b2).min(1.0 - b1 - b2)
}

/// Whether a hit lies so near its triangle's border that the other side may have missed
/// it: within BORDER, or within what the divisions can move its weights by
/// (`division_bounds`, the third weight by the sum of the two).
fn on_border(ray: &Ray, bvh: &Bvh, triangle: u32, b1: f32, b2: f32) -> bool {
    let d = division_bounds(ray, bvh.triangles[triangle as usize].positions(), b1, b2, None);
    (min_weight(b1, b2) as f64) < (BORDER as f64).max(d.b1 + d.b2)
}

/// Compares every GPU answer with the CPU's; panics on a difference that is neither a tie
/// nor a border case.
fn compare(what: &str, bvh: &Bvh, rays: &[Ray], gpu: &[GpuHit]) -> Tally {
    assert_eq!(rays.len(), gpu.len());
    let mut tally = Tally { rays: rays.len(), hits: 0, ties: 0, border: 0, worst_rel: 0.0, worst_bary_ratio: 0.0 };
    for (k, (ray, g)) in rays.iter().zip(gpu).enumerate() {
        let cpu = bvh.closest_hit(ray);
        let gpu_hit = (g.triangle != TRACE_NO_HIT).then_some(g);
        match (cpu, gpu_hit) {
            (None, None) => {}
            (Some(c), Some(h)) if c.triangle == h.triangle => {
                tally.hits += 1;
                let rel = (c.t - h.t).abs() / c.t.abs().max(f32::MIN_POSITIVE);
                tally.worst_rel = tally.worst_rel.max(rel);
                let d = division_bounds(ray, bvh.triangles[c.triangle as usize].positions(), c.b1, c.b2, Some(c.t));
                assert!(c.t == h.t || ((c.t - h.t).abs() as f64) <= d.t(), "{what}, ray {k} {ray:?}: t {} on the CPU, {} on the GPU (bound {:e})", c.t, h.t, d.t());
                let (db1, db2) = (d.b1, d.b2);
                // Equal values are within any bound, a zero one included.
                let over = |a: f32, b: f32, bound: f64| if a == b { 0.0 } else { (a - b).abs() as f64 / bound };
                let ratio = over(c.b1, h.b1, db1).max(over(c.b2, h.b2, db2));
                tally.worst_bary_ratio = tally.worst_bary_ratio.max(ratio);
                assert!(ratio <= 1.0, "{what}, ray {k} {ray:?}: barycentrics {c:?} vs {h:?}, beyond the division bounds ({db1:e}, {db2:e})");
            }
            (Some(c), Some(h)) => {
                // A tie: the GPU's triangle is hit (by the CPU's own test) as near as the CPU's.
                let tri = bvh.triangles[h.triangle as usize].positions();
                let other = ray_triangle(&RayPre::new(ray.origin, ray.direction), tri[0], tri[1], tri[2], ray.tmin, ray.tmax);
                let (dc, dh) = (division_bounds(ray, bvh.triangles[c.triangle as usize].positions(), c.b1, c.b2, Some(c.t)), division_bounds(ray, tri, h.b1, h.b2, Some(h.t)));
                let near = |t: f32| ((t - c.t).abs() as f64) <= (T_REL_TOL as f64 * c.t as f64).max(dc.t() + dh.t());
                let border = min_weight(c.b1, c.b2) < BORDER || min_weight(h.b1, h.b2) < BORDER;
                if near(h.t) {
                    assert!(other.is_some_and(|o| near(o.t)) || border, "{what}, ray {k} {ray:?}: CPU {c:?}, GPU {h:?} (CPU test of the GPU's triangle: {other:?})");
                    tally.ties += 1;
                } else {
                    // Not a tie: one side slipped past the border of the nearer triangle
                    // and found the one behind it. The nearer hit must lie on its border,
                    // and where the GPU's is nearer the CPU's own test must miss it
                    // (else the CPU would have returned it).
                    let nearer_on_border = if h.t < c.t { on_border(ray, bvh, h.triangle, h.b1, h.b2) } else { on_border(ray, bvh, c.triangle, c.b1, c.b2) };
                    assert!(nearer_on_border && (c.t < h.t || other.is_none()), "{what}, ray {k} {ray:?}: CPU {c:?}, GPU {h:?} (CPU test of the GPU's triangle: {other:?})");
                    tally.border += 1;
                }
            }
            (Some(c), None) => {
                assert!(on_border(ray, bvh, c.triangle, c.b1, c.b2), "{what}, ray {k} {ray:?}: the CPU hits {c:?}, the GPU nothing");
                tally.border += 1;
            }
            (None, Some(h)) => {
                assert!(on_border(ray, bvh, h.triangle, h.b1, h.b2), "{what}, ray {k} {ray:?}: the GPU hits {h:?}, the CPU nothing");
                tally.border += 1;
            }
        }
        let any = bvh.any_hit(ray);
        if any != (g.any_hit == 1) {
            // Only where the closest answers themselves were a border case.
            assert!(cpu.is_none() != gpu_hit.is_none(), "{what}, ray {k} {ray:?}: any hit {any} on the CPU, {} on the GPU", g.any_hit);
        }
    }
    eprintln!(
        "{what}: {} rays, {} hits equal (worst relative t difference {:e}, worst barycentric difference {:.3} of its bound), {} ties, {} border cases",
        tally.rays, tally.hits, tally.worst_rel, tally.worst_bary_ratio, tally.ties, tally.border
    );
    tally
}

/// A `n` x `n` grid of rays through the camera's pixels.
fn camera_rays(scene: &Scene, n: u32) -> Vec<Ray> {
    let c = &scene.camera;
    let forward = (c.target - c.eye).normalize();
    let right = forward.cross(c.up).normalize();
    let up = right.cross(forward);
    let tan = (c.fov_y_deg.to_radians() / 2.0).tan();
    let mut out = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let sx = ((x as f32 + 0.5) / n as f32 * 2.0 - 1.0) * tan;
            let sy = (1.0 - (y as f32 + 0.5) / n as f32 * 2.0) * tan;
            out.push(Ray::new(c.eye, forward + right * sx + up * sy));
        }
    }
    out
}

/// Rays from random points of the scene's bounds in random directions, half of them with
/// a finite interval (shadow rays' kind).
fn random_rays(lo: Vec3, hi: Vec3, seed: u64, n: usize) -> Vec<Ray> {
    let mut r = XorShift64Star::new(seed);
    (0..n)
        .map(|k| {
            let f = Vec3::new(r.next_f64() as f32, r.next_f64() as f32, r.next_f64() as f32);
            let mut ray = Ray::new(lo + (hi - lo) * f, rand_dir(&mut r));
            if k % 2 == 0 {
                ray.tmax = (hi - lo).length() * r.next_f64() as f32;
            }
            ray
        })
        .collect()
}

/// Rays from the eye toward points on random triangles' edges and corners.
fn eye_to_edge_rays(scene: &Scene, bvh: &Bvh, seed: u64, n: usize) -> Vec<Ray> {
    let mut r = XorShift64Star::new(seed);
    (0..n)
        .map(|k| {
            let t = bvh.triangles[r.below(bvh.triangles.len())].positions();
            let e = r.below(3);
            let q = if k % 4 == 0 { t[e] } else { t[e] + (t[(e + 1) % 3] - t[e]) * r.next_f64() as f32 };
            Ray::new(scene.camera.eye, q - scene.camera.eye)
        })
        .collect()
}

struct Gpu {
    ctx: kagami::render::Context,
    submitter: kagami::vk::Submitter,
}

impl Gpu {
    fn new() -> Gpu {
        let ctx = kagami::render::Context::new(true, kagami::vk::DeviceChoice::Auto).expect("a Vulkan device");
        let submitter = kagami::vk::Submitter::new(&ctx.device).expect("a command buffer");
        Gpu { ctx, submitter }
    }
    fn trace(&mut self, bvh: &Bvh, rays: &[Ray]) -> Vec<GpuHit> {
        let gpu_bvh = GpuBvh::new(&self.ctx.device, &mut self.submitter, bvh).expect("BVH upload");
        let hits = gpu::trace_test(&self.ctx.device, &mut self.submitter, &gpu_bvh, rays).expect("trace_test.comp runs");
        assert_eq!(self.ctx.validation_messages(), 0, "validation messages (printed above)");
        hits
    }
}

/// Camera and random rays, then EDGE_RAYS rays aimed at edges and corners.
fn scene_rays(scene: &Scene, bvh: &Bvh, seed: u64) -> Vec<Ray> {
    let (lo, hi) = kagami::scene::load::bounds(scene).expect("the scene draws something");
    let margin = (hi - lo) * 0.1;
    let mut rays = camera_rays(scene, 64);
    rays.extend(random_rays(lo - margin, hi + margin, seed, 4096));
    rays.extend(eye_to_edge_rays(scene, bvh, seed + 1, EDGE_RAYS));
    rays
}

/// How many of scene_rays' rays aim at edges (the last ones): ties are their point, so
/// they are left out of MAX_BORDER_FRACTION.
const EDGE_RAYS: usize = 2048;

fn check_scene(gpu: &mut Gpu, what: &str, scene: &Scene) {
    let bvh = Bvh::build(scene).unwrap();
    assert_eq!(bvh.stats.skipped(), 0, "{what}: {:?}", bvh.stats);
    let rays = scene_rays(scene, &bvh, 5);
    let hits = gpu.trace(&bvh, &rays);
    let plain = rays.len() - EDGE_RAYS;
    compare(&format!("{what}, aimed at edges"), &bvh, &rays[plain..], &hits[plain..]);
    let tally = compare(what, &bvh, &rays[..plain], &hits[..plain]);
    assert!(tally.hits > plain / 5, "{what}: only {} of {} rays hit: the comparison would say little", tally.hits, plain);
    let odd = (tally.ties + tally.border) as f64 / tally.rays as f64;
    assert!(odd <= MAX_BORDER_FRACTION, "{what}: {} ties and {} border cases in {} rays", tally.ties, tally.border, tally.rays);
}

/// The bound is checked on the CPU, where the divisions can be moved at will: every hit
/// of the spheres scene's rays, recomputed with sx, sy and sz each 2.5 ULP off (Vulkan's
/// allowance, all eight sign triples), stays within `division_bounds`, and comes within
/// a factor of 100 of it (measured: half of it, the margin BOUND_SAFETY), so the bound
/// is no blanket. (The bound's median here is 1.3e-4, about the fixed 1e-4 it replaces;
/// at grazing triangles it is far wider, where NVIDIA's hits were 1.2e-4 apart.)
#[test]
fn the_division_bounds_cover_divisions_off_by_their_allowance() {
    let scene = kagami::scene::builtin::spheres();
    let bvh = Bvh::build(&scene).unwrap();
    let rays = scene_rays(&scene, &bvh, 5);
    let off = 2.5 * f32::EPSILON;
    let (mut worst, mut worst_t, mut bounds) = (0.0f64, 0.0f64, Vec::new());
    for ray in &rays {
        let Some(c) = bvh.closest_hit(ray) else { continue };
        let tri = bvh.triangles[c.triangle as usize].positions();
        let d = division_bounds(ray, tri, c.b1, c.b2, Some(c.t));
        bounds.push(d.b1.max(d.b2));
        for k in 0..8 {
            let sign = |bit: i32| if k & bit == 0 { 1.0 } else { -1.0 };
            let mut pre = RayPre::new(ray.origin, ray.direction);
            pre.sx *= 1.0 + sign(1) * off;
            pre.sy *= 1.0 + sign(2) * off;
            pre.sz *= 1.0 + sign(4) * off;
            let Some(h) = ray_triangle(&pre, tri[0], tri[1], tri[2], ray.tmin, ray.tmax) else { continue };
            let ratio = ((c.b1 - h.b1).abs() as f64 / d.b1).max((c.b2 - h.b2).abs() as f64 / d.b2);
            let ratio_t = (c.t - h.t).abs() as f64 / d.t();
            assert!(ratio <= 1.0 && ratio_t <= 1.0, "{ray:?}: {c:?} against {h:?} with the divisions moved: beyond ({:e}, {:e}, t {:e})", d.b1, d.b2, d.t());
            worst = worst.max(ratio);
            worst_t = worst_t.max(ratio_t);
        }
    }
    bounds.sort_by(f64::total_cmp);
    let median = bounds[bounds.len() / 2];
    eprintln!("{} hits: worst moved difference {worst:.3} of its bound (t: {worst_t:.3}), median bound {median:e}", bounds.len());
    assert!(worst > 0.01 && worst_t > 0.01, "the moved divisions never came near the bounds ({worst}, {worst_t}): the check would say little");
}

#[test]
fn gpu_hits_equal_the_cpu_reference_on_the_spheres_scene() {
    let mut gpu = Gpu::new();
    check_scene(&mut gpu, "spheres", &kagami::scene::builtin::spheres());
}

#[test]
fn gpu_hits_equal_the_cpu_reference_on_the_duck() {
    let Some(samples) = kagami::testdata::gltf_samples_or_skip("gpu_hits_equal_the_cpu_reference_on_the_duck") else { return };
    let loaded = kagami::scene::load::load_model(&samples.join("Duck/glTF/Duck.gltf")).expect("the Duck loads");
    let mut gpu = Gpu::new();
    check_scene(&mut gpu, "Duck", &loaded.scene);
}

/// The GPU is watertight too: every ray through the closed ball's edges and vertices
/// (from inside, or from outside toward the surface) hits.
#[test]
fn gpu_rays_through_shared_edges_and_vertices_never_slip_through() {
    let tris = closed_ball(16);
    let bvh = Bvh::from_triangles(&tris).unwrap();
    let rays = edge_rays(&tris, 77, 20_000);
    let mut gpu = Gpu::new();
    let hits = gpu.trace(&bvh, &rays);
    let misses = hits.iter().filter(|h| h.triangle == TRACE_NO_HIT).count();
    let unoccluded = hits.iter().filter(|h| h.any_hit == 0).count();
    assert_eq!((misses, unoccluded), (0, 0), "GPU rays through edges and vertices that found no triangle");
    compare("closed ball edges", &bvh, &rays, &hits);
}

#[test]
fn an_empty_bvh_on_the_gpu_hits_nothing() {
    let bvh = Bvh::from_triangles(&[]).unwrap();
    let rays = random_rays(Vec3::splat(-1.0), Vec3::ONE, 3, 256);
    let mut gpu = Gpu::new();
    let hits = gpu.trace(&bvh, &rays);
    assert!(hits.iter().all(|h| h.triangle == TRACE_NO_HIT && h.any_hit == 0));
}

/// Directions within a rounding of a texel's border, where the GPU's sin, cos, atan
/// and acos (a few ULP off, as Vulkan allows) and the CPU's may name neighbouring texels.
fn near_texel_edge(d: Vec3, w: u32, h: u32) -> bool {
    let (u, v) = kagami::scene::env::dir_to_equirect(d.as_dvec3().into());
    let edge = |f: f64| f.min(1.0 - f) < 1e-4;
    edge((u * w as f64).fract()) || edge((v * h as f64).fract())
}

/// The sampled direction's agreement: Vulkan bounds a shader's sin and cos only by 2^-11
/// absolute over [-pi, pi] (lavapipe's measured 1.9e-7 here); 1e-3 covers the bound.
const DIR_TOL: f32 = 1e-3;
/// The densities' agreement away from texel borders: sin θ in the denominator carries
/// the same error, relative 1e-3 in all but the polar rows under Vulkan's bound
/// (lavapipe: 3e-7). The texel look-up uses env_sampling.glsl's own atan, not GLSL's.
const PDF_REL_TOL: f32 = 1e-3;

/// env_sampling.glsl's envSample and envPdf on the GPU against env_sampling.rs on the
/// CPU, for the shared sky turned by 30°.
#[test]
fn gpu_environment_sampling_equals_the_cpu_distribution() {
    use kagami::trace::env_sampling::EnvDistribution;
    use kagami::trace::gpu::EnvTestIn;
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/environments/qwantani_afternoon_puresky_1k.hdr");
    if !p.is_file() {
        kagami::testdata::skip("gpu_environment_sampling_equals_the_cpu_distribution", "the shared sky is absent (../shared/environments)");
        return;
    }
    let img = kagami::scene::env::EnvImage::load(&kagami::scene::env::EnvSource::File(p), 16384).unwrap();
    let dist = EnvDistribution::new(&img, 30.0).unwrap();
    let mut r = XorShift64Star::new(41);
    let inputs: Vec<EnvTestIn> = (0..8192)
        .map(|_| {
            let d = rand_dir(&mut r);
            EnvTestIn { u: [r.next_f64() as f32, r.next_f64() as f32, 0.0, 0.0], dir: [d.x, d.y, d.z, 0.0] }
        })
        .collect();
    let mut gpu = Gpu::new();
    let out = gpu::env_sampling_test(&gpu.ctx.device, &mut gpu.submitter, &dist, &inputs).expect("env_sampling_test.comp runs");
    assert_eq!(gpu.ctx.validation_messages(), 0);
    let (mut border, mut worst_dir, mut worst_pdf) = (0, 0.0f32, 0.0f32);
    for (i, o) in inputs.iter().zip(&out) {
        let (dir, pdf) = dist.sample(i.u[0], i.u[1]);
        let g = Vec3::new(o.sampled[0], o.sampled[1], o.sampled[2]);
        let unturned = |d: Vec3| dist.env_to_world.transpose() * d;
        worst_dir = worst_dir.max((g - dir).length());
        assert!((g - dir).length() <= DIR_TOL, "u {:?}: GPU {g:?}, CPU {dir:?}", i.u);
        let rel = (o.sampled[3] - pdf).abs() / pdf.max(f32::MIN_POSITIVE);
        let q = Vec3::new(i.dir[0], i.dir[1], i.dir[2]);
        let (want, got) = (dist.pdf(q), o.pdf_of_dir[0]);
        let rel_q = (got - want).abs() / want.max(f32::MIN_POSITIVE);
        if near_texel_edge(unturned(dir), dist.width, dist.height) || near_texel_edge(unturned(q), dist.width, dist.height) {
            border += 1;
            continue;
        }
        worst_pdf = worst_pdf.max(rel).max(rel_q);
        assert!(rel <= PDF_REL_TOL, "u {:?}: pdf {} on the GPU, {pdf} on the CPU", i.u, o.sampled[3]);
        assert!(rel_q <= PDF_REL_TOL, "pdf of {q:?}: {got} on the GPU, {want} on the CPU");
    }
    eprintln!("environment sampling: {} records, worst direction difference {worst_dir:e}, worst pdf relative {worst_pdf:e}, {border} near texel borders", inputs.len());
    assert!(border < inputs.len() / 50, "{border} records near texel borders");
}
