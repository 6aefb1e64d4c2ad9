//! The texture levels one fixed view can sample (`--texture-levels reachable`, the
//! default of `render` and `batch`). A 2048² texture on a model that covers 300 pixels
//! of a 512² frame is never read at its first two levels, which hold 94 % of its bytes;
//! on a CPU driver uploading them is most of the frame's cost (page faults of the
//! staging buffer and of the image's memory). Here each texture gets the finest level
//! any pixel of the view can select, by a bound that cannot be above the level the
//! device selects. The image keeps its full chain (the levels above that one are
//! neither staged nor written) and its sampler's minLod is that level: every lookup the
//! bound covers reads the same texels as with the whole chain, so the frame is
//! bit-identical to one with every level (tests/texture_levels.rs).
//!
//! The bound. At a point of a triangle at view depth w, with the eye at distance h from
//! the triangle's plane and f the focal length in pixels, one pixel covers
//! w³/(f²·h) of the plane's area (the solid angle of the pixel, over the cosine at the
//! plane); the texture's texels per area of the plane is the triangle's texel area over
//! its world area (the UVs are affine on the triangle). The product is the determinant
//! of the screen-to-texel Jacobian J, smallest where w is, at the nearest point of the
//! triangle's part inside the frustum (the triangle clipped by the near and side
//! planes, `nearest_visible_depth`). The device's lod is log2 of ρ = the longer
//! of J's two columns (Vulkan's scale factor), at least sqrt(det J); implementations may
//! take the largest component of each column instead (up to √2 shorter, half a level),
//! and derivatives of a 2x2 quad are finite differences reaching pixels beyond the
//! triangle (its plane extended, where the depth is less): the depth is taken that far
//! nearer, and LEVEL_MARGIN more is kept for the log's precision.

use crate::scene::{Scene, Texture};
use std::collections::HashMap;

/// The first level of each texture, by `key` (absent: level 0).
pub type FirstLevels = HashMap<usize, u32>;

/// A texture's key in `FirstLevels`: its address (the scene's textures are shared through
/// Arc, one allocation each).
pub fn key(tex: &Texture) -> usize {
    tex as *const Texture as usize
}

/// Levels kept beyond the bound's level, besides the half level of a component-wise ρ:
/// for the device's approximate log2 and its derivatives' rounding.
pub const LEVEL_MARGIN: f32 = 0.25;
/// How far beyond the triangle a 2x2 quad's finite differences reach, in pixels: a
/// difference may be taken between the two helper pixels of the row beside a covered
/// one, each within √2 of its centre.
const HELPER_REACH_PIXELS: f32 = std::f32::consts::SQRT_2;
/// Pixels beyond the frame's edge that still count as seen: a quad's helper pixels
/// reach one past it.
const FRUSTUM_SLACK_PIXELS: f32 = 2.0;
/// Half a level: ρ taken as the largest component of a column, up to √2 below its length.
const COMPONENT_RHO_LEVELS: f32 = 0.5;

/// `--texture-levels`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum TextureLevels {
    /// Every level of every texture (any camera may follow: the window, the benchmark).
    All,
    /// The levels the frame's own camera can reach (one fixed view: render, batch).
    #[default]
    Reachable,
}

impl std::str::FromStr for TextureLevels {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        crate::parse::value_enum(s)
    }
}

/// The first level each texture of `scene` needs for its camera at `width`x`height`,
/// by the texture's address (`Arc::as_ptr`); a texture not listed needs level 0.
/// `shadow_cutouts`: MASK and BLEND materials' base colours are also read by the shadow
/// pass, from the lights' views, which this bound does not cover (they keep level 0).
pub fn reachable(scene: &Scene, width: u32, height: u32, shadow_cutouts: bool) -> FirstLevels {
    let cam = &scene.camera;
    let view = cam.world_to_view();
    let eye = cam.eye;
    let tan_half = (cam.fov_y_deg.to_radians() * 0.5).tan();
    if !(tan_half > 0.0) || width == 0 || height == 0 || !(cam.near > 0.0) {
        return HashMap::new();
    }
    // Pixels per unit of the image plane at distance 1 (square pixels: the same across).
    let focal = height as f32 * 0.5 / tan_half;
    // The frustum's half-widths, FRUSTUM_SLACK_PIXELS wider on each side.
    let tan_x = tan_half * width as f32 / height as f32 * (1.0 + 2.0 * FRUSTUM_SLACK_PIXELS / width as f32);
    let tan_half_y = tan_half * (1.0 + 2.0 * FRUSTUM_SLACK_PIXELS / height as f32);
    // The cosine of the frame's corner off the view axis: a pixel there turns the ray
    // least (cos² of the angle per pixel, radially), and the ray reaches a depth w at
    // w / cos: a pixel's step on any surface is at least w·cos/focal.
    let cos_corner = 1.0 / (1.0 + tan_x * tan_x + tan_half_y * tan_half_y).sqrt();
    let mut first = FirstLevels::new();
    let mut lower = |tex: &Texture, level: u32| {
        let e = first.entry(key(tex)).or_insert(u32::MAX);
        *e = (*e).min(level);
    };
    for inst in &scene.instances {
        let (Some(mesh), Some(m)) = (scene.meshes.get(inst.mesh), scene.materials.get(inst.material)) else { continue };
        let slots = m.textures();
        // The slots that can skip levels here; the others need level 0.
        let mut live: Vec<(usize, &Texture)> = Vec::new();
        for (k, slot) in slots.iter().enumerate() {
            let Some(tex) = slot.as_deref() else { continue };
            let cutout = k == 0 && shadow_cutouts && !matches!(m.alpha_mode, crate::scene::AlphaMode::Opaque);
            // No mipmaps (maxLod 0), one level, a posed mesh (its vertices are not these)
            // or no second UV set where one is named: level 0.
            let uv1_missing = m.tex_coords[k] == 1 && mesh.uv1.is_none();
            if m.samplers[k].mipmap_linear.is_none() || tex.levels.len() < 2 || mesh.deform.is_some() || cutout || uv1_missing {
                lower(tex, 0);
            } else {
                live.push((k, tex));
            }
        }
        if live.is_empty() {
            continue;
        }
        let mut best: Vec<f32> = vec![f32::INFINITY; live.len()];
        let world: Vec<glam::Vec3> = mesh.vertices.iter().map(|v| inst.model_to_world.transform_point3(v.position)).collect();
        let in_view: Vec<glam::Vec3> = world.iter().map(|&p| view.transform_point3(p)).collect();
        for tri in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
            let (Some(&p0), Some(&p1), Some(&p2)) = (world.get(a), world.get(b), world.get(c)) else { continue };
            // The nearest depth of the part of the triangle inside the view's frustum
            // (None: no part is).
            let Some(w_near) = nearest_visible_depth([in_view[a], in_view[b], in_view[c]], cam.near, tan_x, tan_half_y) else { continue };
            let n = (p1 - p0).cross(p2 - p0);
            let twice_area = n.length();
            if !(twice_area > 0.0) || !twice_area.is_finite() {
                continue; // degenerate: the rasterizer draws nothing
            }
            let unit = n / twice_area;
            let h = unit.dot(p0 - eye).abs();
            // A quad's derivatives span pixels up to HELPER_REACH_PIXELS beyond the
            // triangle, on its plane extended; 1/w is affine on the screen, changing by
            // |n.xy| / (focal·h) a pixel (n the unit normal in view space).
            let n_xy = view.transform_vector3(unit).truncate().length();
            let w_near = w_near / (1.0 + HELPER_REACH_PIXELS * w_near * n_xy / (focal * h));
            // World area of the plane under one pixel at the nearest point.
            let pixel_area = w_near * w_near * w_near / (focal * focal * h);
            for (j, &(k, tex)) in live.iter().enumerate() {
                let uv = |i: usize| -> glam::Vec2 {
                    let raw = if m.tex_coords[k] == 1 { mesh.uv1.as_ref().and_then(|u| u.get(i).copied()).unwrap_or_default() } else { mesh.vertices[i].uv };
                    match m.uv_transforms[k] {
                        Some(r) => glam::Vec2::new(r[0][0] * raw.x + r[0][1] * raw.y + r[0][2], r[1][0] * raw.x + r[1][1] * raw.y + r[1][2]),
                        None => raw,
                    }
                };
                let size = glam::Vec2::new(tex.width as f32, tex.height as f32);
                let (t0, t1, t2) = (uv(a) * size, uv(b) * size, uv(c) * size);
                let (d1, d2) = (t1 - t0, t2 - t0);
                let texels_per_area = d1.perp_dot(d2).abs() / twice_area;
                // det J at the nearest point: sqrt(det J) is a least ρ.
                let det = texels_per_area * pixel_area;
                // The other least ρ: J's larger singular value over √2, at least the
                // plane-to-texel map's larger one times the least world step of a pixel.
                let sigma = plane_to_texel_stretch(p1 - p0, p2 - p0, d1, d2) * w_near * cos_corner / focal;
                let rho = det.max(0.0).sqrt().max(sigma * std::f32::consts::FRAC_1_SQRT_2);
                let lod = if rho > 0.0 { rho.log2() } else { f32::NEG_INFINITY };
                best[j] = best[j].min(lod);
            }
        }
        for (j, &(_, tex)) in live.iter().enumerate() {
            let lod = best[j] - COMPONENT_RHO_LEVELS - LEVEL_MARGIN;
            // No visible triangle: nothing reads it; keep the coarsest level only.
            let level = if lod == f32::INFINITY { tex.levels.len() as u32 - 1 } else if lod > 0.0 { (lod.floor() as u32).min(tex.levels.len() as u32 - 1) } else { 0 };
            lower(tex, level);
        }
    }
    first.retain(|_, l| *l > 0);
    first
}

/// The larger singular value of the linear map that takes the triangle's world edges
/// `e1`, `e2` to its texel edges `d1`, `d2` (texels per unit of length, in the direction
/// the texture is stretched least): 0 for a degenerate triangle.
fn plane_to_texel_stretch(e1: glam::Vec3, e2: glam::Vec3, d1: glam::Vec2, d2: glam::Vec2) -> f32 {
    // An orthonormal basis of the plane: x along e1.
    let len1 = e1.length();
    if !(len1 > 0.0) {
        return 0.0;
    }
    let x = e1 / len1;
    let y = (e2 - x * e2.dot(x)).normalize_or_zero();
    let (a, b) = (glam::Vec2::new(len1, 0.0), glam::Vec2::new(e2.dot(x), e2.dot(y)));
    let det = a.perp_dot(b);
    if !(det.abs() > 0.0) {
        return 0.0;
    }
    // T = [d1 d2] · [a b]⁻¹.
    let inv = glam::Mat2::from_cols(a, b).inverse();
    let t = glam::Mat2::from_cols(d1, d2) * inv;
    // The larger singular value: sqrt of the larger eigenvalue of TᵀT.
    let (p, q, r) = (t.x_axis.length_squared(), t.x_axis.dot(t.y_axis), t.y_axis.length_squared());
    let mean = 0.5 * (p + r);
    let spread = (0.25 * (p - r) * (p - r) + q * q).sqrt();
    (mean + spread).sqrt()
}

/// The least view depth (-z) over the part of the view-space triangle `tri` in front of
/// `near` and within the half-angle tangents `tan_x`, `tan_y` of the view axis: the
/// triangle clipped by those five planes (Sutherland-Hodgman); depth is linear on it, so
/// the least is at a corner of the clipped polygon. None where nothing is left.
fn nearest_visible_depth(tri: [glam::Vec3; 3], near: f32, tan_x: f32, tan_y: f32) -> Option<f32> {
    // Wholly inside (the common case): its least depth, no clipping.
    let inside = |p: glam::Vec3| -p.z >= near && -p.z * tan_x >= p.x.abs() && -p.z * tan_y >= p.y.abs();
    if tri.iter().all(|&p| inside(p)) {
        return Some(tri.iter().map(|p| -p.z).fold(f32::INFINITY, f32::min));
    }
    // Each plane as the signed distance of a view-space point (inside: >= 0).
    let planes: [&dyn Fn(glam::Vec3) -> f32; 5] =
        [&|p| -p.z - near, &|p| -p.z * tan_x - p.x, &|p| -p.z * tan_x + p.x, &|p| -p.z * tan_y - p.y, &|p| -p.z * tan_y + p.y];
    // A triangle clipped by five planes has at most 8 corners.
    let mut poly = [glam::Vec3::ZERO; 8];
    poly[..3].copy_from_slice(&tri);
    let mut n = 3;
    for plane in planes {
        let mut out = [glam::Vec3::ZERO; 8];
        let mut m = 0;
        for i in 0..n {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let (da, db) = (plane(a), plane(b));
            if da >= 0.0 {
                out[m] = a;
                m += 1;
            }
            if (da >= 0.0) != (db >= 0.0) {
                out[m] = a + (b - a) * (da / (da - db));
                m += 1;
            }
        }
        (poly, n) = (out, m);
        if n == 0 {
            return None;
        }
    }
    // The clip's own rounding can leave a corner a hair before the near plane.
    poly[..n].iter().map(|p| -p.z).reduce(f32::min).map(|w| w.max(near))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{builtin, Camera};
    use glam::Vec3;

    /// The floor of the default scene seen from straight above at the distance where
    /// one pixel covers exactly 2^k texels of its 1:1-mapped texture across: the bound
    /// is k less the margins (a closed form: det J = 4^k there).
    #[test]
    fn a_plane_seen_face_on_needs_the_level_its_texel_ratio_gives() {
        let mut scene = builtin::spheres();
        // Only the floor.
        let floor = scene.instances.iter().position(|i| scene.meshes[i.mesh].name == "floor").unwrap();
        scene.instances = vec![scene.instances[floor].clone()];
        let tex = scene.materials[scene.instances[0].material].albedo.clone().unwrap();
        let (tw, th) = (tex.width as f32, tex.height as f32);
        assert_eq!(tw, th);
        // The floor: 12 m, its UVs repeating 6 times: texels per metre.
        let texels_per_m = tw * 6.0 / 12.0;
        let size = 512u32;
        let fov: f32 = 40.0;
        let focal = size as f32 * 0.5 / (fov.to_radians() * 0.5).tan();
        for k in [3.0f32, 4.0, 5.0] {
            // Pixels per metre at distance d: focal / d = texels_per_m / 2^k.
            let d = focal * 2f32.powf(k) / texels_per_m;
            let y = -0.05 + d;
            scene.camera = Camera { eye: Vec3::new(0.0, y, 0.0), target: Vec3::new(0.0, -0.05, 0.0), up: Vec3::Z, fov_y_deg: fov, near: d * 0.5, far: d * 2.0 };
            let first = reachable(&scene, size, size, false);
            let got = first.get(&key(&tex)).copied().unwrap_or(0);
            let want = (k - COMPONENT_RHO_LEVELS - LEVEL_MARGIN).floor() as u32;
            // k is exact up to rounding: the floor of k - 1.5 (k whole) is k - 2.
            assert_eq!(got, want, "k {k}: distance {d}");
        }
    }

    /// A floor that runs under the camera: its nearest visible point is where the
    /// frustum's lower plane meets it, not the near plane.
    #[test]
    fn the_nearest_visible_depth_is_where_the_frustum_meets_a_floor() {
        // Eye 2 above a floor, looking along -z: the lower plane (tan 0.5) meets it at
        // depth 4.
        let floor = [Vec3::new(-50.0, -2.0, 10.0), Vec3::new(50.0, -2.0, 10.0), Vec3::new(0.0, -2.0, -100.0)];
        let w = nearest_visible_depth(floor, 0.1, 1.0, 0.5).unwrap();
        assert!((w - 4.0).abs() < 1e-3, "{w}");
        // Behind the eye: nothing.
        assert_eq!(nearest_visible_depth([Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 0.0, 2.0), Vec3::new(0.0, 1.0, 3.0)], 0.1, 1.0, 1.0), None);
        // Across the near plane, straight ahead: the near plane.
        let w = nearest_visible_depth([Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.1, 0.0, -5.0), Vec3::new(-0.1, 0.1, -5.0)], 0.1, 1.0, 1.0).unwrap();
        assert!((w - 0.1).abs() < 1e-6, "{w}");
    }
}
