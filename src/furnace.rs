//! The white furnace: directional albedo E(μ) = ∫ f(l,v) cos θ_l dω_l of a shading model,
//! on the CPU mirror and on the GPU. The GPU renders a plane under directional lights
//! placed at the quadrature nodes, each with colour = its solid-angle weight, so that the
//! centre pixel equals Σ shade_light(L_i, w_i) = E(μ). Lights go in batches of
//! MAX_LIGHTS frames, summed in f64.

use crate::brdf::{self, quadrature, ShadingModel, Surface};
use crate::output::ColorMode;
use crate::render::{gpu::MAX_LIGHTS, Context, FrameSettings, Offscreen};
use crate::scene::{builtin, Camera, Light, Instance, Material, Scene};
use crate::vk::ColorFormat;
use glam::{DVec3, Mat4, Vec3};

/// The view cosines the chapter's claims are checked at.
pub const MUS: [f64; 5] = [1.0, 0.7, 0.3, 0.1, 0.01];

/// A material of the furnace: grey albedo, metallic, smoothness.
#[derive(Clone, Copy, Debug)]
pub struct FurnaceMaterial {
    pub albedo: f64,
    pub metallic: f64,
    pub smoothness: f64,
}

/// Quadrature resolution: Gauss-Legendre nodes in cos θ × midpoint nodes in φ.
#[derive(Clone, Copy, Debug)]
pub struct Nodes {
    pub theta: usize,
    pub phi: usize,
}

/// The quadrature's frame has N = +Z; kagami's plane faces +Y: (x, y, z) → (x, z, −y).
fn to_world(v: DVec3) -> DVec3 {
    DVec3::new(v.x, v.z, -v.y)
}

/// E(μ) on the CPU mirror with the given nodes (what the GPU's node set integrates).
pub fn cpu(model: ShadingModel, m: FurnaceMaterial, mu: f64, nodes: Nodes) -> f64 {
    quadrature::directional_albedo(model, m.smoothness, m.metallic, m.albedo, mu, nodes.theta, nodes.phi)
}

/// Nodes of the accurate CPU value: the result changes by less than 1e-4 when they are
/// halved (checked by the brdf module's tests at these view angles).
pub const REFERENCE_NODES: Nodes = Nodes { theta: 256, phi: 512 };

/// E(μ) on the CPU mirror accurate to 1e-4: the hemisphere quadrature at REFERENCE_NODES,
/// and for the corrected model the GGX-warped quadrature of its specular lobe, which
/// resolves the narrow lobes of smooth surfaces that fixed nodes miss.
pub fn cpu_reference(model: ShadingModel, m: FurnaceMaterial, mu: f64) -> f64 {
    let n = REFERENCE_NODES;
    match model {
        ShadingModel::Standard | ShadingModel::Frostbite => {
            let (d, s) = quadrature::directional_albedo_split(model, m.smoothness, m.metallic, m.albedo, mu, n.theta, n.phi);
            d + s
        }
        _ => cpu(model, m, mu, n),
    }
}

/// E above 1 by more than this is an energy gain: the reference quadrature's accuracy.
pub const ENERGY_TOLERANCE: f64 = 1e-4;

/// The furnace's one pixel sees the plane through this field of view. The shaded
/// point is the plane position interpolated at the pixel centre, and rasterizers snap
/// vertices to a sub-pixel grid (NVIDIA: 1/256 pixel) before interpolating, which moves
/// that point by the snap step times the pixel's footprint. At 10° the footprint is
/// 0.5 units and the view direction moved by 3e-4 rad on an H100 (E(0.7) off by 2e-5);
/// at 0.01° it is 5e-4 units and the error 1000 times smaller.
const FURNACE_FOV_DEG: f32 = 0.01;
/// Side of the furnace plane: it only has to contain the origin, where the pixel
/// centre's ray lands; a small plane keeps the interpolated positions small too.
const FURNACE_PLANE_SIZE: f32 = 1.0;

fn furnace_scene(m: FurnaceMaterial, mu: f64) -> Scene {
    let v = to_world(DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu));
    let a = m.albedo as f32;
    Scene {
        name: "furnace".into(),
        meshes: vec![builtin::floor_quad("furnace plane", FURNACE_PLANE_SIZE, 1.0)],
        materials: vec![Material {
            name: "furnace".into(),
            // No map: the factors are the values.
            albedo_factor: [a, a, a, 1.0],
            metallic_factor: m.metallic as f32,
            smoothness_factor: m.smoothness as f32,
            ..Default::default()
        }],
        instances: vec![Instance { mesh: 0, material: 0, model_to_world: Mat4::IDENTITY }],
        // The 1×1 frame's one pixel centre looks exactly along the axis, at the origin.
        // Up is +Z, never parallel to the view (which lies in the XY plane).
        camera: Camera { eye: (v * 3.0).as_vec3(), target: Vec3::ZERO, up: Vec3::Z, fov_y_deg: FURNACE_FOV_DEG, near: 0.01, far: 100.0 },
        lights: Vec::new(),
        ambient: Vec3::ZERO,
        environment: None,
        animation: None,
        poses: Vec::new(),
    }
}

/// E(μ) on the GPU for every μ of `mus`, same nodes as `cpu`: the BRDF as it is (single
/// scatter), which is what the mirror integrates.
pub fn gpu(ctx: &Context, model: ShadingModel, m: FurnaceMaterial, mus: &[f64], nodes: Nodes) -> Result<Vec<f64>, crate::render::Error> {
    gpu_with(ctx, model, m, mus, nodes, false)
}

/// `gpu` with or without the multi-scatter compensation of punctual lights (standard).
pub fn gpu_with(ctx: &Context, model: ShadingModel, m: FurnaceMaterial, mus: &[f64], nodes: Nodes, multiscatter: bool) -> Result<Vec<f64>, crate::render::Error> {
    let settings = FrameSettings { specialize: false, multiscatter, ..FrameSettings::new(model, ColorMode::Book, 1, 1, ColorFormat::Rgba32f) };
    let lights: Vec<Light> = quadrature::hemisphere_quadrature(nodes.theta, nodes.phi)
        .into_iter()
        .map(|(l, w)| Light::directional((-to_world(l)).as_vec3(), Vec3::splat(w as f32)))
        .collect();
    let mut scene = furnace_scene(m, mus.first().copied().unwrap_or(1.0));
    let mut off = Offscreen::new(ctx, &scene, &settings)?;
    let mut out = Vec::new();
    for &mu in mus {
        scene.camera = furnace_scene(m, mu).camera;
        let mut sum = 0.0f64;
        for batch in lights.chunks(MAX_LIGHTS) {
            scene.lights = batch.to_vec();
            let (frame, ..) = off.draw(&scene)?;
            sum += frame.rgba[0] as f64;
        }
        out.push(sum);
    }
    Ok(out)
}

/// max |f(l,v) − f(v,l)| of the effective BRDF over `pairs` random direction pairs in the
/// upper hemisphere (fixed seed), relative to the larger of the two values.
pub fn reciprocity_residual(model: ShadingModel, m: FurnaceMaterial, pairs: usize) -> (f64, f64) {
    // Fixed seed for repeatability.
    let mut rng = crate::rng::XorShift64Star::new(0x9E37_79B9_7F4A_7C15);
    let mut next = || rng.next_f64();
    let mut dir = || {
        let z: f64 = next().max(1e-3);
        let phi = 2.0 * std::f64::consts::PI * next();
        let s = (1.0 - z * z).sqrt();
        DVec3::new(s * phi.cos(), s * phi.sin(), z)
    };
    let (mut abs, mut rel) = (0.0f64, 0.0f64);
    for _ in 0..pairs {
        let (l, v) = (dir(), dir());
        let surf = |v: DVec3| Surface { N: DVec3::Z, V: v, albedo: DVec3::splat(m.albedo), metallic: m.metallic, smoothness: m.smoothness };
        let a = brdf::brdf_eval(model, &surf(v), l).x;
        let b = brdf::brdf_eval(model, &surf(l), v).x;
        let d = (a - b).abs();
        abs = abs.max(d);
        if a.abs().max(b.abs()) > 0.0 {
            rel = rel.max(d / a.abs().max(b.abs()));
        }
    }
    (abs, rel)
}
