//! BVH build time per million triangles, and the CPU reference's ray rate.
//!
//! `cargo run --release --example bvh_build [MODEL ...]`: without arguments, every model
//! of ../shared (the book's .tkm files and the conformance models' glTF), the largest
//! one reported in detail, then the built-in spheres scene tessellated to about 1.6
//! million triangles. Each build is repeated and the fastest kept (the machine is shared).

use kagami::scene::{builtin, load, Scene};
use kagami::trace::{Bvh, Ray};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Builds kept per scene: the fastest is reported.
const REPEATS: usize = 5;
/// Camera rays traced for the ray rate (a 256 x 256 frame).
const FRAME: u32 = 256;

fn models(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut dirs = vec![root.join("book-assets"), root.join("gltf-samples")];
    while let Some(d) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for e in entries.flatten() {
            let p = e.path();
            let ext = p.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
            // Plain glTF folders only: Draco and quantized copies are the same meshes.
            let plain = !p.to_string_lossy().contains("Draco") && !p.to_string_lossy().contains("Quantized");
            if p.is_dir() {
                dirs.push(p);
            } else if ext == "tkm" || (plain && (ext == "gltf" || ext == "glb")) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn triangles(scene: &Scene) -> usize {
    scene.instances.iter().filter_map(|i| scene.meshes.get(i.mesh)).map(|m| m.indices.len() / 3).sum()
}

fn best_build(scene: &Scene) -> Bvh {
    let mut best: Option<Bvh> = None;
    for _ in 0..REPEATS {
        let Ok(bvh) = Bvh::build(scene) else { continue };
        if best.as_ref().is_none_or(|b| bvh.stats.build_ms < b.stats.build_ms) {
            best = Some(bvh);
        }
    }
    best.unwrap_or_else(|| {
        eprintln!("the BVH could not be built");
        std::process::exit(1)
    })
}

fn report(name: &str, scene: &Scene) {
    let bvh = best_build(scene);
    let s = &bvh.stats;
    let per_million = s.build_ms / (s.triangles.max(1) as f64 / 1e6);
    println!(
        "{name}: {} triangles ({} skipped), build {:.1} ms = {per_million:.0} ms per million triangles; {} nodes, {} leaves, depth {}, largest leaf {}, SAH cost {:.1}, {:.2} MiB",
        s.triangles,
        s.skipped(),
        s.build_ms,
        s.nodes,
        s.leaves,
        s.max_depth,
        s.max_leaf_triangles,
        s.sah_cost,
        s.bytes as f64 / (1 << 20) as f64
    );
    let c = &scene.camera;
    let forward = (c.target - c.eye).normalize();
    let right = forward.cross(c.up).normalize();
    let up = right.cross(forward);
    let tan = (c.fov_y_deg.to_radians() / 2.0).tan();
    let rays: Vec<Ray> = (0..FRAME * FRAME)
        .map(|k| {
            let (x, y) = ((k % FRAME) as f32, (k / FRAME) as f32);
            let d = forward + right * ((x + 0.5) / FRAME as f32 * 2.0 - 1.0) * tan + up * (1.0 - (y + 0.5) / FRAME as f32 * 2.0) * tan;
            Ray::new(c.eye, d)
        })
        .collect();
    let t = Instant::now();
    let hits = rays.iter().filter(|r| bvh.closest_hit(r).is_some()).count();
    let secs = t.elapsed().as_secs_f64();
    println!("  CPU reference, one thread: {} camera rays ({hits} hit) in {:.0} ms = {:.2} M rays/s", rays.len(), secs * 1e3, rays.len() as f64 / secs / 1e6);
}

fn main() {
    let args: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    let paths = if args.is_empty() { models(Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared").as_path()) } else { args };
    let mut largest: Option<(usize, PathBuf, Scene)> = None;
    for p in paths {
        match load::load_model(&p) {
            Ok(l) => {
                let n = triangles(&l.scene);
                println!("{}: {n} triangles", p.display());
                if largest.as_ref().is_none_or(|(m, _, _)| n > *m) {
                    largest = Some((n, p, l.scene));
                }
            }
            Err(e) => eprintln!("{}: not loaded: {e}", p.display()),
        }
    }
    if let Some((_, p, scene)) = largest {
        report(&format!("largest model, {}", p.display()), &scene);
    }
    report("spheres scene at 256 x 128 segments", &builtin::spheres_with(256, 128));
}
