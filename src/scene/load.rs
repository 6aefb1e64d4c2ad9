//! Scenes from files: picks the loader by extension, composes a Scene with a camera that
//! frames the model and default lights, and returns the loader's warnings.

use super::{tkm, Camera, Light, Error, Instance, Result, Scene};
use glam::{Mat4, Vec3};
use std::path::Path;

/// A scene with what the loader had to say about it.
pub struct Loaded {
    pub scene: Scene,
    pub warnings: Vec<String>,
    /// Cameras the file defines (glTF); the scene's camera frames the model.
    pub cameras: Vec<Camera>,
    /// Texture files named but not loaded: (material index, slot, name in the file).
    pub missing_textures: Vec<(usize, &'static str, String)>,
}

/// The book's camera lens (all samples): vertical FOV 60°, near 1, far 5000.
pub const BOOK_FOV_Y_DEG: f32 = 60.0;
pub const BOOK_NEAR: f32 = 1.0;
pub const BOOK_FAR: f32 = 5000.0;

/// Sample_07_02's lights, in kagami's right-handed world (book directions, z negated).
pub fn book_07_02_lights() -> Vec<Light> {
    vec![
        Light::directional(tkm::lh_to_rh(Vec3::new(2.0, -1.0, 3.0)).normalize(), Vec3::splat(3.0)),
        Light::directional(tkm::lh_to_rh(Vec3::new(0.0, 0.0, -1.0)), Vec3::splat(1.5)),
    ]
}

/// World-space bounds of every instance's vertices.
pub fn bounds(scene: &Scene) -> Option<(Vec3, Vec3)> {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for inst in &scene.instances {
        for v in scene.meshes.get(inst.mesh).map(|m| m.vertices.as_slice()).unwrap_or(&[]) {
            let p = inst.model_to_world.transform_point3(v.position);
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    (lo.x <= hi.x).then_some((lo, hi))
}

/// Whether any instance has a triangle of non-zero area in world space (a zero scale
/// flattens a mesh as surely as repeated indices do). Stops at the first one found.
pub fn has_visible_triangle(meshes: &[super::Mesh], instances: &[Instance]) -> bool {
    instances.iter().any(|inst| {
        let Some(mesh) = meshes.get(inst.mesh) else { return false };
        mesh.indices.chunks_exact(3).any(|t| {
            let p = |k: usize| mesh.vertices.get(t[k] as usize).map(|v| inst.model_to_world.transform_point3(v.position));
            match (p(0), p(1), p(2)) {
                (Some(a), Some(b), Some(c)) => (b - a).cross(c - a) != glam::Vec3::ZERO,
                _ => false,
            }
        })
    })
}

/// Below this ratio of the front face's area to the bounds' largest face, the automatic
/// framing looks at the largest face instead: a model that is mostly flat seen from its
/// front (the book's cave, bg/bg.tkm: 10,000 wide, 670 high, 7,090 deep) would show as an
/// edge-on strip. At 1/2 a model at least half as broad from the front keeps the
/// front view its file was made for (the lantern: 0.61; the shield: the largest).
pub const FRONT_FACE_MIN_RATIO: f32 = 0.5;

/// The direction the automatic camera looks from, and its up: `front` unless the bounds'
/// face seen from there is under FRONT_FACE_MIN_RATIO of the largest face; then from the
/// positive side of the largest face's axis, with up pointing away from `front`'s viewer
/// when that axis is +Y (a view from above), else +Y.
pub fn framing_direction(lo: Vec3, hi: Vec3, front: Vec3) -> (Vec3, Vec3) {
    let e = (hi - lo).max(Vec3::splat(1e-6));
    let area = [e.y * e.z, e.x * e.z, e.x * e.y];
    let f = front.abs();
    let axis_of_front = if f.x >= f.y && f.x >= f.z { 0 } else if f.y >= f.z { 1 } else { 2 };
    let (largest, max_area) = area.iter().copied().enumerate().fold((0, 0.0f32), |b, (i, a)| if a > b.1 { (i, a) } else { b });
    if area[axis_of_front] >= FRONT_FACE_MIN_RATIO * max_area {
        return (front, Vec3::Y);
    }
    let mut dir = Vec3::ZERO;
    dir[largest] = 1.0;
    let up = if largest == 1 { -front.normalize() } else { Vec3::Y };
    (dir, up)
}

/// A camera that fits the scene's bounding sphere, looking at its centre along `-front`
/// (or at the bounds' largest face: `framing_direction`).
pub fn frame_camera(scene: &Scene, front: Vec3, fov_y_deg: f32) -> Camera {
    let (lo, hi) = bounds(scene).unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
    let (front, up) = framing_direction(lo, hi, front);
    let centre = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-3);
    // Distance at which the bounding sphere fills the vertical field of view, plus 10%.
    let distance = radius / (fov_y_deg.to_radians() * 0.5).sin() * 1.1;
    Camera {
        eye: centre + front.normalize() * distance,
        target: centre,
        up,
        fov_y_deg,
        near: (distance - radius).max(distance * 1e-3),
        far: distance + radius * 2.0,
    }
}

/// The near plane is kept at least this fraction of the far plane when the eye is inside
/// the bounds (where the nearest geometry can be at distance 0): a 32-bit float depth
/// buffer resolves a range of 1e4 easily, and nothing in front of far·1e-4 is clipped
/// that a user could notice at the frame's resolution.
const MIN_NEAR_OVER_FAR: f32 = 1e-4;
/// Near and far are pulled back by this fraction of the depth range, so that geometry
/// exactly on the bounds (a corner facing the eye) is not clipped by fp32 rounding.
const DEPTH_RANGE_MARGIN: f32 = 0.01;

/// Near and far planes for `camera`'s actual eye and view direction, from the scene's
/// bounds: the nearest and farthest depth of the bounding box's corners along the view
/// axis. A camera placed by hand (`--camera`) closer than the automatic framing would
/// otherwise clip the model with that framing's planes. `None` when the scene is empty
/// or entirely behind the eye (the camera's planes are left alone).
pub fn fit_near_far(scene: &Scene, camera: &Camera) -> Option<(f32, f32)> {
    let (lo, hi) = bounds(scene)?;
    let forward = (camera.target - camera.eye).normalize_or_zero();
    if forward == Vec3::ZERO {
        return None;
    }
    let (mut dmin, mut dmax) = (f32::INFINITY, f32::NEG_INFINITY);
    for i in 0..8 {
        let corner = Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z });
        let d = (corner - camera.eye).dot(forward);
        dmin = dmin.min(d);
        dmax = dmax.max(d);
    }
    if !(dmax > 0.0) || !dmax.is_finite() {
        return None;
    }
    let margin = (dmax - dmin).max(dmax * MIN_NEAR_OVER_FAR) * DEPTH_RANGE_MARGIN;
    let far = dmax + margin;
    let near = (dmin - margin).max(far * MIN_NEAR_OVER_FAR);
    Some((near, far))
}

#[cfg(test)]
mod framing_tests {
    use super::*;

    #[test]
    fn a_flat_model_is_framed_by_its_largest_face() {
        // The cave's bounds (bg/bg.tkm in kagami's world): seen from -Z it is 10,000 x 670,
        // from +Y 10,000 x 7,090: viewed from above, up away from the front viewer (+Z).
        let (lo, hi) = (Vec3::new(-9487.15, -40.07, -585.73), Vec3::new(509.86, 630.71, 6503.47));
        assert_eq!(framing_direction(lo, hi, Vec3::NEG_Z), (Vec3::Y, Vec3::Z));
        // The lantern (43 x 114 x 70): front face 0.61 of the largest: kept.
        let (lo, hi) = (Vec3::new(-21.58, -0.70, -35.37), Vec3::new(21.42, 113.86, 35.17));
        assert_eq!(framing_direction(lo, hi, Vec3::NEG_Z), (Vec3::NEG_Z, Vec3::Y));
        // A wide, shallow-but-tall wall seen edge-on from +Z is turned to face +X.
        let (lo, hi) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.1, 5.0, 8.0));
        assert_eq!(framing_direction(lo, hi, Vec3::Z), (Vec3::X, Vec3::Y));
    }
}

/// Loads a model file: `.tkm` (the book's format), `.gltf` or `.glb`.
pub fn load_model(path: &Path) -> Result<Loaded> {
    load_model_with(path, &super::gltf::LoadOptions::default())
}

/// `load_model` with a glTF file's scene and pose (`--scene`, `--time`, `--animation`);
/// a TKM model has neither (asking for them is an error).
pub fn load_model_with(path: &Path, opts: &super::gltf::LoadOptions) -> Result<Loaded> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    match ext.as_str() {
        "tkm" if *opts != super::gltf::LoadOptions::default() => {
            Err(Error::Invalid { path: path.to_path_buf(), msg: "--scene, --time and --animation apply to glTF files; a TKM model has one static pose".into() })
        }
        "tkm" => load_tkm_scene(path),
        "gltf" | "glb" => load_gltf_scene(path, opts),
        _ => Err(Error::Invalid { path: path.to_path_buf(), msg: format!("unsupported model format '.{ext}' (kagami reads .tkm, .gltf and .glb)") }),
    }
}

fn load_gltf_scene(path: &Path, opts: &super::gltf::LoadOptions) -> Result<Loaded> {
    let g = super::gltf::load_gltf_with(path, opts)?;
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut scene = Scene {
        name,
        meshes: g.meshes,
        materials: g.materials,
        instances: g.instances,
        camera: Camera { eye: Vec3::Z, target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 45.0, near: 0.1, far: 100.0 },
        // The file's directional lights, else the book's 07_02 pair.
        lights: if g.lights.is_empty() { book_07_02_lights() } else { g.lights },
        ambient: Vec3::splat(0.1),
        environment: None,
        animation: g.animator,
        poses: Vec::new(),
    };
    // glTF's front is +Z (the asset's forward faces the default camera looking down -Z).
    scene.camera = frame_camera(&scene, Vec3::Z, 45.0);
    Ok(Loaded { scene, warnings: g.warnings, cameras: g.cameras, missing_textures: Vec::new() })
}

fn load_tkm_scene(path: &Path) -> Result<Loaded> {
    let model = tkm::load_tkm(path)?;
    let instances: Vec<Instance> = model.parts.iter().map(|&(mesh, material)| Instance { mesh, material, model_to_world: Mat4::IDENTITY }).collect();
    if !has_visible_triangle(&model.meshes, &instances) {
        return Err(Error::Invalid { path: path.to_path_buf(), msg: "nothing to draw: the model has no triangle of non-zero area".into() });
    }
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut scene = Scene {
        name,
        meshes: model.meshes,
        materials: model.materials,
        instances,
        camera: Camera { eye: Vec3::Z, target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: BOOK_FOV_Y_DEG, near: BOOK_NEAR, far: BOOK_FAR },
        lights: book_07_02_lights(),
        ambient: Vec3::splat(0.4),
        environment: None,
        animation: None,
        poses: Vec::new(),
    };
    // The book's models face the book's camera at +Z of its left-handed world: -Z here.
    scene.camera = frame_camera(&scene, Vec3::NEG_Z, BOOK_FOV_Y_DEG);
    Ok(Loaded { scene, warnings: model.warnings, cameras: Vec::new(), missing_textures: model.missing_textures })
}
