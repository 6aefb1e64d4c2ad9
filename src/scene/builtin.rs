//! Built-in procedural scenes, so that the default run needs no files.
//! `sphere`: the analytic probe. `spheres`: the default scene, a metallic × smoothness
//! grid on a floor, with every texture generated here.

use super::{Camera, Light, Error, Instance, Material, Mesh, Result, Scene, Texture, TextureUsage, Vertex};
use glam::{Mat4, Vec2, Vec3};
use std::f32::consts::PI;
use std::sync::Arc;

/// Names accepted by `kagami render SCENE`.
pub const NAMES: &[&str] = &["spheres", "sphere"];

/// Segments of the analytic sphere around its axis and from pole to pole.
pub const PROBE_SEGMENTS: (u32, u32) = (256, 128);

pub fn by_name(name: &str) -> Result<Scene> {
    match name {
        "sphere" => Ok(sphere()),
        "spheres" => Ok(spheres()),
        _ => Err(Error::Unknown(format!("unknown scene '{name}': built-in scenes are {}; or give a model file", NAMES.join(", ")))),
    }
}

/// A UV sphere of `radius` around the origin with smooth (exact) normals, +Y the axis.
/// Tangent and binormal follow the book's convention: dP/du and dP/dv (u along the
/// longitude, v from the north pole down).
pub fn uv_sphere(name: &str, radius: f32, segments: u32, rings: u32) -> Mesh {
    let mut vertices = Vec::with_capacity(((segments + 1) * (rings + 1)) as usize);
    for r in 0..=rings {
        let v = r as f32 / rings as f32;
        let theta = v * PI; // from the north pole (+Y) down
        for s in 0..=segments {
            let u = s as f32 / segments as f32;
            let phi = u * 2.0 * PI;
            let n = Vec3::new(theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos());
            let tangent = Vec3::new(phi.cos(), 0.0, -phi.sin());
            let binormal = tangent.cross(n).normalize_or_zero();
            vertices.push(Vertex { position: n * radius, normal: n, uv: Vec2::new(u, v), tangent, binormal });
        }
    }
    let mut indices = Vec::with_capacity((segments * rings * 6) as usize);
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let a = r * row + s;
            let b = a + row;
            // Counter-clockwise seen from outside.
            if r != 0 {
                indices.extend_from_slice(&[a, b, a + 1]);
            }
            if r != rings - 1 {
                indices.extend_from_slice(&[a + 1, b, b + 1]);
            }
        }
    }
    Mesh { name: name.into(), vertices, indices, colors: None, uv1: None, deform: None }
}

/// A square in the XZ plane facing +Y, `size` wide, UVs repeating `uv_repeat` times.
pub fn floor_quad(name: &str, size: f32, uv_repeat: f32) -> Mesh {
    let h = size / 2.0;
    let corners = [(-h, -h, 0.0, 0.0), (h, -h, 1.0, 0.0), (h, h, 1.0, 1.0), (-h, h, 0.0, 1.0)];
    let vertices = corners
        .iter()
        .map(|&(x, z, u, v)| Vertex {
            position: Vec3::new(x, 0.0, z),
            normal: Vec3::Y,
            uv: Vec2::new(u, v) * uv_repeat,
            tangent: Vec3::X,
            binormal: Vec3::Z, // dP/dv: v grows along +Z
        })
        .collect();
    // Counter-clockwise seen from above (+Y).
    Mesh { name: name.into(), vertices, indices: vec![0, 2, 1, 0, 3, 2], colors: None, uv1: None, deform: None }
}

/// The analytic probe: a unit sphere, white, one light straight from the camera.
pub fn sphere() -> Scene {
    let (segments, rings) = PROBE_SEGMENTS;
    Scene {
        name: "sphere".into(),
        meshes: vec![uv_sphere("sphere", 1.0, segments, rings)],
        materials: vec![Material { name: "white".into(), ..Default::default() }],
        instances: vec![Instance { mesh: 0, material: 0, model_to_world: Mat4::IDENTITY }],
        camera: Camera { eye: Vec3::new(0.0, 0.0, 3.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 45.0, near: 0.1, far: 100.0 },
        lights: vec![Light::directional(Vec3::new(0.0, 0.0, -1.0), Vec3::ONE)],
        ambient: Vec3::ZERO,
        environment: None,
        animation: None,
        poses: Vec::new(),
    }
}

/// Grid size of the default scene: metallic varies along X, smoothness along Y.
const GRID: usize = 5;

/// The default scene: a 5×5 grid of spheres (metallic 0→1 left to right, smoothness
/// 0→1 bottom to top) standing over a tiled floor, lit by Sample_07_02's two lights.
pub fn spheres() -> Scene {
    spheres_with(64, 32)
}

/// The default scene with `segments` × `rings` spheres (`kagami bench --tessellation`).
pub fn spheres_with(segments: u32, rings: u32) -> Scene {
    let mut meshes = vec![uv_sphere("grid sphere", 0.4, segments, rings), floor_quad("floor", 12.0, 6.0)];
    meshes[1].name = "floor".into();
    let sphere_albedo = Arc::new(sphere_albedo_texture());
    let mut materials = Vec::new();
    let mut instances = Vec::new();
    for j in 0..GRID {
        for i in 0..GRID {
            let metallic = i as f32 / (GRID - 1) as f32;
            let smoothness = j as f32 / (GRID - 1) as f32;
            let ms = [(metallic * 255.0).round() as u8, 0, 0, (smoothness * 255.0).round() as u8];
            materials.push(Material {
                name: format!("sphere m{metallic:.2} s{smoothness:.2}"),
                albedo: Some(sphere_albedo.clone()),
                metallic_smooth: Some(Arc::new(Texture::from_rgba8(&format!("metallic-smooth m{metallic:.2} s{smoothness:.2}"), 4, 4, TextureUsage::Data, ms.repeat(16)))),
                metallic_factor: 1.0,
                smoothness_factor: 1.0,
                ..Default::default()
            });
            let x = (i as f32 - (GRID - 1) as f32 / 2.0) * 1.0;
            let y = 0.5 + j as f32 * 1.0;
            instances.push(Instance { mesh: 0, material: materials.len() - 1, model_to_world: Mat4::from_translation(Vec3::new(x, y, 0.0)) });
        }
    }
    let (albedo, normal, ms) = floor_textures();
    materials.push(Material {
        name: "floor tiles".into(),
        albedo: Some(Arc::new(albedo)),
        normal: Some(Arc::new(normal)),
        metallic_smooth: Some(Arc::new(ms)),
        metallic_factor: 1.0,
        smoothness_factor: 1.0,
        ..Default::default()
    });
    instances.push(Instance { mesh: 1, material: materials.len() - 1, model_to_world: Mat4::from_translation(Vec3::new(0.0, -0.05, 0.0)) });
    // Sample_07_02's lights, converted from the book's left-handed world (z negated).
    let lights = vec![
        Light::directional(Vec3::new(2.0, -1.0, -3.0).normalize(), Vec3::splat(3.0)),
        Light::directional(Vec3::new(0.0, 0.0, 1.0), Vec3::splat(1.5)),
    ];
    Scene {
        name: "spheres".into(),
        meshes,
        materials,
        instances,
        camera: Camera { eye: Vec3::new(0.0, 2.8, 5.8), target: Vec3::new(0.0, 2.5, 0.0), up: Vec3::Y, fov_y_deg: 60.0, near: 0.1, far: 100.0 },
        lights,
        ambient: Vec3::splat(0.4),
        environment: None,
        animation: None,
        poses: Vec::new(),
    }
}

/// A warm off-white with faint latitude bands, so albedo sampling is visible.
fn sphere_albedo_texture() -> Texture {
    let (w, h) = (64u32, 32u32);
    let mut px = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        let band = if (y / 4) % 2 == 0 { 1.0 } else { 0.9 };
        for _ in 0..w {
            px.extend_from_slice(&[(230.0 * band) as u8, (180.0 * band) as u8, (120.0 * band) as u8, 255]);
        }
    }
    Texture::from_rgba8("sphere albedo", w, h, TextureUsage::Color, px)
}

/// Floor tiles: checker albedo, beveled-groove normal map, alternating smoothness.
fn floor_textures() -> (Texture, Texture, Texture) {
    const N: u32 = 128; // texels per texture side, one tile pair per repeat
    const TILE: u32 = N / 2;
    const GROOVE: f32 = 4.0; // texels over which a tile edge bevels down
    let height = |x: u32, y: u32| -> f32 {
        let (tx, ty) = ((x % TILE) as f32 + 0.5, (y % TILE) as f32 + 0.5);
        let d = tx.min(ty).min(TILE as f32 - tx).min(TILE as f32 - ty);
        (d / GROOVE).min(1.0)
    };
    let mut albedo = Vec::new();
    let mut normal = Vec::new();
    let mut ms = Vec::new();
    for y in 0..N {
        for x in 0..N {
            let dark = ((x / TILE) + (y / TILE)) % 2 == 1;
            let a: u8 = if dark { 70 } else { 200 };
            albedo.extend_from_slice(&[a, a, a, 255]);
            let dx = height((x + 1) % N, y) - height((x + N - 1) % N, y);
            let dy = height(x, (y + 1) % N) - height(x, (y + N - 1) % N);
            let n = Vec3::new(-dx, -dy, 1.0).normalize();
            let enc = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
            normal.extend_from_slice(&[enc(n.x), enc(n.y), enc(n.z), 255]);
            ms.extend_from_slice(&[0, 0, 0, if dark { 200 } else { 80 }]);
        }
    }
    (
        Texture::from_rgba8("floor albedo", N, N, TextureUsage::Color, albedo),
        Texture::from_rgba8("floor normal", N, N, TextureUsage::Data, normal),
        Texture::from_rgba8("floor metallic-smooth", N, N, TextureUsage::Data, ms),
    )
}
