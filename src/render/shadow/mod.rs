//! Shadow maps for the scene's punctual lights: which lights get layers (`plan`), each
//! layer's view and projection (`layers`: cascades fitted to the frame for directional
//! lights, one perspective map per spot light, six faces per point light), the layers'
//! images and uniforms (`ShadowMaps`, owned by the frame's `FrameData`) and the depth-only
//! pass that draws the casters into them (`pass`). Shading samples them in
//! glsl/include/shadow.glsl.

use super::{gpu, variant, Result, Use};
use crate::scene::{Camera, Light, LightKind, Scene};
use crate::vk::{self, Buffer, Device, Image, ImageDesc, Sampler};
use ash::vk as raw;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// Depth format of the layers: fp32, so that a perspective map's far end keeps its
/// precision (a spot light's near plane is 1/SPOT_NEAR_RATIO of its far one).
pub const SHADOW_FORMAT: raw::Format = raw::Format::D32_SFLOAT;
/// `--shadow-map-size auto`: texels per side of every layer on a GPU.
pub const DEFAULT_MAP_SIZE: u32 = 2048;
/// `--shadow-map-size auto` on a CPU driver (lavapipe), which clears and rasterizes every
/// layer texel by texel: a quarter of the texels (measured on the default scene, 1280x720:
/// the shadow pass 124 ms at 2048², see docs/performance.md).
pub const CPU_MAP_SIZE: u32 = 1024;
/// `--shadow-map-size` bounds.
pub const MIN_MAP_SIZE: u32 = 64;
pub const MAX_MAP_SIZE: u32 = 8192;
/// `--shadow-cascades` default and bound: a directional light's layers.
pub const DEFAULT_CASCADES: u32 = 4;
pub const MAX_CASCADES: u32 = 4;
/// Directional lights that get cascades (the rest are unshadowed, with a warning).
pub const MAX_SHADOWED_DIRECTIONAL: usize = 4;
/// The practical split's weight of the logarithmic split against the uniform one
/// (Zhang et al. 2006): 0.5, the usual middle, keeps the first cascade from being
/// either a sliver (logarithmic) or most of the frame (uniform).
pub const CASCADE_LOG_WEIGHT: f32 = 0.5;
/// The largest ratio of view depths (far / near) one cascade spans before another is
/// added (up to --shadow-cascades): across one, a shadow texel's footprint on screen
/// varies by at most about this much. A scene seen over a compact depth range (the
/// conformance models: 23.6 to 24.7) gets one cascade, whose texels are as fine as four
/// would give, at a quarter of the shadow raster; one seen over a ratio above 1.5⁴ ≈ 5
/// gets them all.
pub const CASCADE_MAX_DEPTH_RATIO: f32 = 1.5;
/// A layer's Shadows.layers[].params.y (its slice's far view depth) when the frame needs
/// fewer cascades than the light was given layers: no point selects it (their depths are
/// positive), and the shadow pass draws nothing into it.
pub const UNUSED_LAYER_DEPTH: f32 = -1.0;

/// How many of `max` cascades a view depth range [near, far] needs: one per factor of
/// CASCADE_MAX_DEPTH_RATIO, at least one.
pub fn cascade_count(near: f32, far: f32, max: u32) -> u32 {
    let ratio = (far / near.max(f32::MIN_POSITIVE)).max(1.0);
    let n = (ratio.ln() / CASCADE_MAX_DEPTH_RATIO.ln()).ceil();
    if n.is_finite() { (n as u32).clamp(1, max.max(1)) } else { max.max(1) }
}
/// The rasterizer's depth bias of the casters: (constant, slope) factors, Vulkan's
/// depthBiasConstantFactor (units of the format's resolution at the depth) and
/// depthBiasSlopeFactor (times the triangle's depth slope per texel). The slope term
/// covers the 3x3-texel tent's reach (1.5 texels) with a margin; the normal offset in
/// shadow.glsl covers grazing angles. Measured by tests/shadows.rs (acne and contact).
pub const SHADOW_DEPTH_BIAS: (f32, f32) = (4.0, 2.0);
/// BLEND casters cast where their alpha is at least this (shadow_mask.frag).
pub const SHADOW_BLEND_CUTOFF: f32 = 0.5;
/// A spot light's near plane, as a fraction of its far plane.
const SPOT_NEAR_RATIO: f32 = 1.0 / 1024.0;
/// A spot light's map covers its outer cone plus this many texels on each side (the
/// tent's reach and the normal offset), and at most this field of view: a wider cone's
/// rim is not shadowed.
const SPOT_MARGIN_TEXELS: f32 = 4.0;
const SPOT_MAX_FOV: f32 = 170.0f32 * std::f32::consts::PI / 180.0;
/// A point light's faces reach this many texels past 90 degrees on each side, so that a
/// lookup near a face's edge stays inside that face.
const POINT_MARGIN_TEXELS: f32 = 4.0;
/// A cascade's bounding sphere's radius is rounded up to the next power of 2^(1/8): the
/// texel size then changes in steps, not with every move of the camera (which would
/// make the shadow's edges crawl), as the snapped centre does not with its translation.
const RADIUS_STEPS_PER_OCTAVE: f32 = 8.0;
/// The light-space depth range reaches this fraction of the scene's extent past its
/// bounds, so that no caster lies on a clip plane.
const DEPTH_MARGIN: f32 = 0.01;
/// How far past a cascade's slice (in its texels) a caster still counts when the pass
/// culls against the slice: the normal offset moves a lookup 1.5 texels and the 3x3
/// filter reaches 1.5 more; 4 leaves room for both.
const REACH_MARGIN_TEXELS: f32 = 4.0;

/// How the frame's lights are shadowed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowSettings {
    /// `--shadows on|off`: whether lights that cast shadows get maps.
    pub enabled: bool,
    /// `--shadow-map-size` (0: auto, DEFAULT_MAP_SIZE or on a CPU driver CPU_MAP_SIZE).
    pub map_size: u32,
    /// `--shadow-cascades`.
    pub cascades: u32,
    /// `--shadow-raster`.
    pub raster: raster::ShadowRaster,
}

impl ShadowSettings {
    pub const OFF: ShadowSettings = ShadowSettings { enabled: false, map_size: 0, cascades: DEFAULT_CASCADES, raster: raster::ShadowRaster::Auto };
    pub const ON: ShadowSettings = ShadowSettings { enabled: true, ..ShadowSettings::OFF };

    /// The map size on a device of `kind` (DeviceInfo::kind).
    pub fn map_size_on(&self, kind: &str) -> u32 {
        match self.map_size {
            0 if kind == "CPU" => CPU_MAP_SIZE,
            0 => DEFAULT_MAP_SIZE,
            n => n,
        }
    }
}

/// Which layers each light has.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShadowPlan {
    /// Per scene light: its first layer, or gpu::SHADOW_NONE.
    pub first: Vec<u32>,
    /// Layers in all.
    pub layers: u32,
    /// Lights that cast shadows but found no room (MAX_SHADOWED_DIRECTIONAL,
    /// gpu::MAX_SHADOW_LAYERS).
    pub left_out: usize,
}

/// The layers of `lights` under `settings`: directional lights first (their cascades),
/// then spot lights (one each), then point lights (six each), in scene order within a
/// kind, while gpu::MAX_SHADOW_LAYERS lasts. Lights with `shadows` off get none.
pub fn plan(lights: &[Light], settings: &ShadowSettings) -> ShadowPlan {
    let mut p = ShadowPlan { first: vec![gpu::SHADOW_NONE; lights.len()], layers: 0, left_out: 0 };
    if !settings.enabled {
        return p;
    }
    let cascades = settings.cascades.clamp(1, MAX_CASCADES);
    let mut directional = 0;
    for pass in 0..3 {
        for (i, l) in lights.iter().enumerate() {
            let (kind_pass, need) = match l.kind {
                LightKind::Directional => (0, cascades),
                LightKind::Spot { .. } => (1, 1),
                LightKind::Point => (2, 6),
            };
            if kind_pass != pass || !l.shadows {
                continue;
            }
            let directional_full = kind_pass == 0 && directional >= MAX_SHADOWED_DIRECTIONAL;
            // LightCb holds MAX_LIGHTS directional lights: one past them is never shaded.
            if directional_full || p.layers + need > gpu::MAX_SHADOW_LAYERS as u32 {
                p.left_out += 1;
                continue;
            }
            if kind_pass == 0 {
                directional += 1;
            }
            p.first[i] = p.layers;
            p.layers += need;
        }
    }
    p
}

/// One layer as the shaders read it (bindings.glsl ShadowLayer, std430).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ShadowLayer {
    pub world_to_clip: [[f32; 4]; 4],
    /// x: a texel's world size (orthographic) or its size per unit of distance along the
    /// light's axis (perspective); y: a cascade's farthest view depth; z: 1 perspective.
    pub params: [f32; 4],
}

/// The part of a layer's clip volume that holds what the layer is read for (CPU side:
/// the pass culls the casters that lie wholly outside it, which can darken nothing the
/// layer serves). A cascade's map covers its slice's bounding sphere for a stable texel
/// grid, but its slice fills only part of that square and ends nearer the light than the
/// scene does: casters beside it or beyond it from the light are not drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reach {
    /// Clip-space x, y and z bounds (homogeneous: compared against w).
    pub lo: Vec3,
    pub hi: Vec3,
    /// World-space planes (xyz: outward unit normal, w: offset; inside where
    /// dot(n, p) + w <= 0) that the slice swept toward the light stays inside: the
    /// slice's own planes that face away from the light. Zero planes cull nothing.
    pub planes: [Vec4; 6],
}

impl Reach {
    /// The whole clip volume (the perspective layers: what their frustum sees is read).
    pub const ALL: Reach = Reach { lo: Vec3::new(-1.0, -1.0, 0.0), hi: Vec3::new(1.0, 1.0, 1.0), planes: [Vec4::ZERO; 6] };
    /// Nothing (an unused cascade's layer: no caster is drawn into it).
    pub const NONE: Reach = Reach { lo: Vec3::splat(f32::MAX), hi: Vec3::splat(f32::MIN), planes: [Vec4::ZERO; 6] };
}

/// The planes of the view-space slice between view depths `d0` and `d1` of a frustum
/// with half-angle tangents `tan_x`, `tan_y`, in world space (`view_to_world`), each
/// pushed out by `margin`, keeping those whose outward normal does not face `to_light`:
/// a half-space whose plane faces away from the light holds the slice swept toward it.
fn swept_slice_planes(view_to_world: Mat4, d0: f32, d1: f32, tan_x: f32, tan_y: f32, to_light: Vec3, margin: f32) -> [Vec4; 6] {
    let view = [
        Vec4::new(0.0, 0.0, 1.0, d0),
        Vec4::new(0.0, 0.0, -1.0, -d1),
        Vec4::new(1.0, 0.0, tan_x, 0.0),
        Vec4::new(-1.0, 0.0, tan_x, 0.0),
        Vec4::new(0.0, 1.0, tan_y, 0.0),
        Vec4::new(0.0, -1.0, tan_y, 0.0),
    ];
    let eye = view_to_world.transform_point3(Vec3::ZERO);
    view.map(|p| {
        let len = p.truncate().length();
        let n = view_to_world.transform_vector3(p.truncate() / len).normalize();
        let w = p.w / len - n.dot(eye) - margin;
        if n.dot(to_light) <= 0.0 {
            n.extend(w)
        } else {
            Vec4::ZERO
        }
    })
}

/// Shadows (bindings.glsl), std430: a 32-byte header, then the layers. Uploaded as the
/// header and the frame's layers (`ShadowMaps::update`); this struct gives the layout
/// (which tests/reflect.rs checks against the SPIR-V).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Shadows {
    /// xyz: the camera's forward axis; w: −dot(axis, eye).
    pub view_axis: [f32; 4],
    pub cascades: u32,
    pub map_size: u32,
    /// 1: the shading reads the layers from the compute rasterizer's depths (ShadowMaps::in_buffer).
    pub depths_in_buffer: u32,
    pub pad1: u32,
    pub layers: [ShadowLayer; gpu::MAX_SHADOW_LAYERS],
}

/// Bytes before Shadows.layers.
pub const SHADOWS_HEADER: usize = std::mem::offset_of!(Shadows, layers);
/// Bytes of the Shadows buffer.
pub const SHADOWS_BYTES: u64 = std::mem::size_of::<Shadows>() as u64;

/// Vulkan's framebuffer Y points down: every light projection flips Y as the camera's
/// does (Camera::view_to_clip), so that the casters' front faces wind as in the frame.
fn flip_y(mut m: Mat4) -> Mat4 {
    m.y_axis.y = -m.y_axis.y;
    m.x_axis.y = -m.x_axis.y;
    m.z_axis.y = -m.z_axis.y;
    m.w_axis.y = -m.w_axis.y;
    m
}

/// A rotation looking along `dir`, with an up vector not parallel to it.
fn look_along(eye: Vec3, dir: Vec3) -> Mat4 {
    let dir = dir.normalize_or(Vec3::NEG_Y);
    let up = if dir.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
    Mat4::look_to_rh(eye, dir, up)
}

fn corners(lo: Vec3, hi: Vec3) -> [Vec3; 8] {
    std::array::from_fn(|i| Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z }))
}

/// The view depths `near = d_0 < d_1 < … < d_n = far` of `n` cascades by the practical
/// split: CASCADE_LOG_WEIGHT of the logarithmic split plus the rest of the uniform one.
pub fn cascade_splits(near: f32, far: f32, n: u32) -> Vec<f32> {
    let n = n.max(1);
    (0..=n)
        .map(|i| {
            let t = i as f32 / n as f32;
            let log = near * (far / near).powf(t);
            let uniform = near + (far - near) * t;
            CASCADE_LOG_WEIGHT * log + (1.0 - CASCADE_LOG_WEIGHT) * uniform
        })
        .collect()
}

/// The view depth range of the frame that holds scene geometry: the camera's near and
/// far planes clipped to the depths of the scene's bounds.
fn visible_depths(camera: &Camera, bounds: (Vec3, Vec3)) -> (f32, f32) {
    let view = camera.world_to_view();
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for c in corners(bounds.0, bounds.1) {
        let d = -view.transform_point3(c).z;
        lo = lo.min(d);
        hi = hi.max(d);
    }
    let near = lo.max(camera.near);
    let far = hi.min(camera.far);
    if far > near {
        (near, far)
    } else {
        (camera.near, camera.far.max(camera.near * 2.0))
    }
}

/// The layers of a directional light shining along `dir` (into the scene): one per
/// cascade of the frame seen by `camera` at `aspect`, each an orthographic map of the
/// cascade's bounding sphere, its centre snapped to whole texels in light space, its
/// depth range the scene's `bounds`; with each, the clip box of its slice (its reach).
pub fn directional_layers(dir: Vec3, camera: &Camera, aspect: f32, bounds: (Vec3, Vec3), settings: &ShadowSettings) -> Vec<(ShadowLayer, Reach)> {
    let size = settings.map_size.max(1) as f32;
    let (near, far) = visible_depths(camera, bounds);
    let given = settings.cascades.clamp(1, MAX_CASCADES);
    let splits = cascade_splits(near, far, cascade_count(near, far, given));
    let view_to_world = camera.world_to_view().inverse();
    let tan_y = (camera.fov_y_deg.to_radians() * 0.5).tan();
    let tan_x = tan_y * aspect;
    let rot = look_along(Vec3::ZERO, dir);
    // The scene's depth range along the light.
    let (mut zlo, mut zhi) = (f32::INFINITY, f32::NEG_INFINITY);
    for c in corners(bounds.0, bounds.1) {
        let d = -rot.transform_point3(c).z;
        zlo = zlo.min(d);
        zhi = zhi.max(d);
    }
    let margin = DEPTH_MARGIN * (bounds.1 - bounds.0).length().max(1e-3);
    let (zlo, zhi) = (zlo - margin, zhi + margin);
    let unused = (ShadowLayer { world_to_clip: Mat4::IDENTITY.to_cols_array_2d(), params: [0.0, UNUSED_LAYER_DEPTH, 0.0, 0.0] }, Reach::NONE);
    splits
        .windows(2)
        .map(|w| {
            let slice: Vec<Vec3> = [w[0], w[1]]
                .iter()
                .flat_map(|&d| [(-1.0f32, -1.0f32), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)].map(move |(sx, sy)| Vec3::new(sx * tan_x * d, sy * tan_y * d, -d)))
                .map(|p| view_to_world.transform_point3(p))
                .collect();
            let centre = slice.iter().copied().sum::<Vec3>() / slice.len() as f32;
            let radius = slice.iter().map(|p| p.distance(centre)).fold(0.0f32, f32::max).max(1e-4);
            let radius = 2f32.powf((radius.log2() * RADIUS_STEPS_PER_OCTAVE).ceil() / RADIUS_STEPS_PER_OCTAVE);
            let texel = 2.0 * radius / size;
            let c = rot.transform_point3(centre);
            let (cx, cy) = ((c.x / texel).round() * texel, (c.y / texel).round() * texel);
            let proj = Mat4::orthographic_rh(cx - radius, cx + radius, cy - radius, cy + radius, zlo, zhi);
            let world_to_clip = flip_y(proj) * rot;
            // The slice's clip box, widened by the filter's and the offset's reach; the
            // near side open (casters between the light and the slice all count).
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for p in &slice {
                let q = world_to_clip.project_point3(*p);
                lo = lo.min(q);
                hi = hi.max(q);
            }
            let margin = Vec3::new(2.0, 2.0, 0.0) * (REACH_MARGIN_TEXELS / size) + Vec3::Z * (REACH_MARGIN_TEXELS * texel / (zhi - zlo));
            let planes = swept_slice_planes(view_to_world, w[0], w[1], tan_x, tan_y, -dir, REACH_MARGIN_TEXELS * texel);
            let reach = Reach { lo: Vec3::new(lo.x, lo.y, 0.0) - margin, hi: hi + margin, planes };
            (ShadowLayer { world_to_clip: world_to_clip.to_cols_array_2d(), params: [texel, w[1], 0.0, 0.0] }, reach)
        })
        // The layers the frame needs, then unused ones up to the light's `given`.
        .chain(std::iter::repeat(unused))
        .take(given as usize)
        .collect()
}

/// The nearest and farthest distance from `p` to the box `bounds` (0 inside).
fn box_distances(p: Vec3, bounds: (Vec3, Vec3)) -> (f32, f32) {
    let nearest = p.clamp(bounds.0, bounds.1).distance(p);
    let farthest = corners(bounds.0, bounds.1).iter().map(|c| c.distance(p)).fold(0.0f32, f32::max);
    (nearest, farthest)
}

/// The perspective layer of a spot light at `pos` along `axis` with outer cone `outer`
/// (radians) and `range` (None: none), over the scene's `bounds`.
pub fn spot_layer(pos: Vec3, axis: Vec3, outer: f32, range: Option<f32>, bounds: (Vec3, Vec3), settings: &ShadowSettings) -> ShadowLayer {
    let size = settings.map_size.max(1) as f32;
    let (_, farthest) = box_distances(pos, bounds);
    let far = range.map_or(farthest, |r| r.min(farthest)).max(1e-3) * (1.0 + DEPTH_MARGIN);
    let near = far * SPOT_NEAR_RATIO;
    let half = outer.clamp(1e-3, std::f32::consts::FRAC_PI_2);
    let tan_half = half.tan() * (1.0 + 2.0 * SPOT_MARGIN_TEXELS / size);
    let fov = (2.0 * tan_half.atan()).min(SPOT_MAX_FOV);
    let tan_half = (fov * 0.5).tan();
    let proj = Mat4::perspective_rh(fov, 1.0, near, far);
    let view = look_along(pos, axis);
    ShadowLayer { world_to_clip: (flip_y(proj) * view).to_cols_array_2d(), params: [2.0 * tan_half / size, 0.0, 1.0, 0.0] }
}

/// The six layers of a point light at `pos` (+x, −x, +y, −y, +z, −z, the order
/// shadow.glsl picks them in), each a little wider than 90 degrees.
pub fn point_layers(pos: Vec3, range: Option<f32>, bounds: (Vec3, Vec3), settings: &ShadowSettings) -> Vec<ShadowLayer> {
    let size = settings.map_size.max(1) as f32;
    let (_, farthest) = box_distances(pos, bounds);
    let far = range.map_or(farthest, |r| r.min(farthest)).max(1e-3) * (1.0 + DEPTH_MARGIN);
    let near = far * SPOT_NEAR_RATIO;
    let tan_half = 1.0 + 2.0 * POINT_MARGIN_TEXELS / size;
    let proj = flip_y(Mat4::perspective_rh(2.0 * tan_half.atan(), 1.0, near, far));
    [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z]
        .iter()
        .map(|&axis| ShadowLayer { world_to_clip: (proj * look_along(pos, axis)).to_cols_array_2d(), params: [2.0 * tan_half / size, 0.0, 1.0, 0.0] })
        .collect()
}

/// Every layer of `plan` for `scene`'s lights seen by its camera at `aspect`, in layer
/// order, each with its reach.
pub fn layers(scene: &Scene, plan: &ShadowPlan, aspect: f32, bounds: (Vec3, Vec3), settings: &ShadowSettings) -> Vec<(ShadowLayer, Reach)> {
    let mut out = vec![(ShadowLayer::zeroed(), Reach::ALL); plan.layers as usize];
    for (l, &first) in scene.lights.iter().zip(&plan.first) {
        if first == gpu::SHADOW_NONE {
            continue;
        }
        let these = match l.kind {
            LightKind::Directional => directional_layers(l.direction, &scene.camera, aspect, bounds, settings),
            LightKind::Spot { outer_cone, .. } => vec![(spot_layer(l.position, l.direction, outer_cone, l.range, bounds, settings), Reach::ALL)],
            LightKind::Point => point_layers(l.position, l.range, bounds, settings).into_iter().map(|l| (l, Reach::ALL)).collect(),
        };
        for (k, layer) in these.into_iter().enumerate() {
            if let Some(dst) = out.get_mut(first as usize + k) {
                *dst = layer;
            }
        }
    }
    out
}

/// A frame's shadow maps: the layer array (a one-texel stand-in when no light is
/// shadowed, so that the frame's descriptor set is always complete), its sampler and
/// the Shadows buffer.
pub struct ShadowMaps {
    pub image: Image,
    pub sampler: Sampler,
    pub buffer: Buffer,
    /// The lights' layers as last updated.
    pub plan: ShadowPlan,
    /// The first shadowed directional light's cascades' farthest view depths.
    pub cascade_depths: Vec<f32>,
    /// The layers as last written, with their reach (the pass culls casters against them).
    pub layers: Vec<(ShadowLayer, Reach)>,
    /// Whether the next pass clears the layers no cascade uses too: true until the first
    /// pass after the maps are made has recorded it (it takes the flag). Unused layers are never read,
    /// but a layer first written many frames later (the camera moved, the depth range
    /// grew) would only then make its memory resident on a driver that allocates lazily
    /// (lavapipe: a 2048² layer is 16 MB), so a session's memory would creep up as the
    /// view changed; cleared once, the maps' memory is all resident from the start.
    pub clear_unused: std::sync::atomic::AtomicBool,
    /// The compute rasterizer's buffers, when the maps are rasterized by compute.
    pub compute: Option<raster::ComputeMaps>,
    /// Whether the shading reads the layers from the compute rasterizer's depths as they
    /// are (no caster is cut out: every one is the compute rasterizer's), rather than
    /// from the array they are copied into (for the rasterizer to draw the cut-out
    /// casters over them). As last updated.
    pub in_buffer: bool,
}

impl ShadowMaps {
    /// Room for `layers` layers of `size`² (none: the stand-in), rasterized by compute
    /// when `compute` is true.
    pub fn new(device: &Arc<Device>, size: u32, layers: u32, compute: bool) -> Result<ShadowMaps> {
        let (size, n) = if layers == 0 { (1, 1) } else { (size, layers) };
        let compute = if compute && layers > 0 { Some(raster::ComputeMaps::new(device, size, n)?) } else { None };
        let image = Image::new(device, "Shadow maps", ImageDesc::shadow_array(size, n, SHADOW_FORMAT))?;
        let sampler = Sampler::shadow_compare(device)?;
        let buffer = Buffer::new(device, "Shadows", SHADOWS_BYTES, raw::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::CpuToGpu)?;
        Ok(ShadowMaps { image, sampler, buffer, plan: ShadowPlan::default(), cascade_depths: Vec::new(), layers: Vec::new(), clear_unused: std::sync::atomic::AtomicBool::new(true), compute, in_buffer: false })
    }

    /// Whether the maps have room for `plan` at `size`, rasterized by compute or not.
    pub fn fits(&self, plan: &ShadowPlan, size: u32, compute: bool) -> bool {
        plan.layers == 0 || (self.image.desc.width == size && self.image.desc.layers >= plan.layers && self.compute.is_some() == compute)
    }

    /// Writes the layers of `plan` for `scene` seen at `aspect`.
    pub fn update(&mut self, scene: &Scene, plan: ShadowPlan, aspect: f32, bounds: Option<(Vec3, Vec3)>, settings: &ShadowSettings) -> Result<()> {
        let c = &scene.camera;
        let axis = (c.target - c.eye).normalize_or(Vec3::NEG_Z);
        let cascades = settings.cascades.clamp(1, MAX_CASCADES);
        let cut_out = scene.instances.iter().any(|i| CasterKey::of(scene, i).cutout);
        self.in_buffer = self.compute.is_some() && !cut_out;
        let header = [Vec4::from((axis, -axis.dot(c.eye))).to_array().map(f32::to_bits), [cascades, self.image.desc.width, self.in_buffer as u32, 0]];
        let list = match bounds {
            Some(b) if plan.layers > 0 => layers(scene, &plan, aspect, b, settings),
            _ => Vec::new(),
        };
        self.buffer.write(0, bytemuck::bytes_of(&header))?;
        let gpu_list: Vec<ShadowLayer> = list.iter().map(|l| l.0).collect();
        self.buffer.write(SHADOWS_HEADER, bytemuck::cast_slice(&gpu_list))?;
        // The first shadowed directional light's cascades, for --stats.
        let first_directional = scene.lights.iter().zip(&plan.first).find(|(l, f)| !l.is_punctual() && **f != gpu::SHADOW_NONE).map(|(_, f)| *f as usize);
        self.cascade_depths = first_directional.map_or(Vec::new(), |f| list[f..f + cascades as usize].iter().map(|l| l.0.params[1]).filter(|&d| d != UNUSED_LAYER_DEPTH).collect());
        self.plan = plan;
        self.layers = list;
        Ok(())
    }

    /// What `--stats` says of the maps: the layers, their memory, the lights shadowed and
    /// the first directional light's cascade ends (view depths), and how many of the
    /// instances (of `instance_bounds`) each layer draws. None: no shadows.
    pub fn describe(&self, instance_bounds: &[Option<(Vec3, Vec3)>]) -> Option<String> {
        if self.plan.layers == 0 {
            return None;
        }
        let lit = self.plan.first.iter().filter(|&&f| f != gpu::SHADOW_NONE).count();
        let size = self.image.desc.width;
        let mut s = format!("{} layers of {size}x{size} ({} bytes), {lit} lights shadowed", self.plan.layers, self.image.bytes);
        if let Some(cm) = &self.compute {
            let read = if self.in_buffer { "read where they are" } else { "copied into the array for the cut-out casters" };
            s += &format!(", rasterized by compute ({} more bytes, {read})", cm.bytes());
        }
        if self.plan.left_out > 0 {
            s += &format!(", {} left out", self.plan.left_out);
        }
        if !self.cascade_depths.is_empty() {
            let ends: Vec<String> = self.cascade_depths.iter().map(|d| format!("{d:.4}")).collect();
            s += &format!("; cascades end at view depths {}", ends.join(" "));
        }
        let drawn: Vec<String> = self.layers.iter().map(|(l, r)| instance_bounds.iter().flatten().filter(|b| box_reaches(l, r, **b)).count().to_string()).collect();
        s += &format!("; casters per layer {}", drawn.join(" "));
        Some(s)
    }

    /// How the shading pass reads the maps (with `access`): declared even for the
    /// stand-in, which the descriptor set names (the layer wants it in a shader-read
    /// layout whether or not a light samples it).
    /// With the compute rasterizer, its depths too (as a storage buffer read by the same
    /// stage): the descriptor set names them, whether or not this frame reads them.
    pub fn read(&self, access: vk::Access) -> Vec<Use<'_>> {
        let mut uses = vec![Use::keep(&self.image, access)];
        if let Some(cm) = &self.compute {
            let buffer_access = if access == vk::Access::FragmentSampled { vk::Access::FragmentStorageRead } else { vk::Access::ComputeStorageRead };
            uses.push(Use::buffer(cm.depths(), buffer_access));
        }
        uses
    }
}

/// Whether the box `bounds` (world space) may reach what layer `layer` is read for: false
/// when all eight corners lie beyond one side of its `reach` (left, right, bottom, top,
/// far; the near side is the light's, whose casters all count) or behind the light.
pub fn box_reaches(layer: &ShadowLayer, reach: &Reach, bounds: (Vec3, Vec3)) -> bool {
    let m = Mat4::from_cols_array_2d(&layer.world_to_clip);
    let world = corners(bounds.0, bounds.1);
    let clip = world.map(|c| m * c.extend(1.0));
    let outside = |f: &dyn Fn(&Vec4) -> bool| clip.iter().all(f);
    let (lo, hi) = (reach.lo, reach.hi);
    let beyond = |p: &Vec4| world.iter().all(|c| p.truncate().dot(*c) + p.w > 0.0);
    if reach.planes.iter().any(beyond) {
        return false;
    }
    !(outside(&|c| c.x > hi.x * c.w) || outside(&|c| c.x < lo.x * c.w) || outside(&|c| c.y > hi.y * c.w) || outside(&|c| c.y < lo.y * c.w) || outside(&|c| c.z > hi.z * c.w) || outside(&|c| c.w <= 0.0))
}

/// Each instance's world-space bounds (None: no vertices), for culling casters.
pub fn instance_bounds(scene: &Scene) -> Vec<Option<(Vec3, Vec3)>> {
    scene
        .instances
        .iter()
        .map(|inst| {
            let mesh = scene.meshes.get(inst.mesh)?;
            // A mesh the skinning pass poses this frame: its pose's bounds.
            if let (Some(d), Some(p)) = (&mesh.deform, scene.poses.iter().find(|p| p.mesh == inst.mesh)) {
                let (lo, hi) = d.bounds(&p.joints, &p.weights)?;
                let corners = (0..8).map(|i| Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z }));
                return corners.map(|c| inst.model_to_world.transform_point3(c)).fold(None, |acc: Option<(Vec3, Vec3)>, p| Some(acc.map_or((p, p), |(l, h)| (l.min(p), h.max(p)))));
            }
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for v in &mesh.vertices {
                let p = inst.model_to_world.transform_point3(v.position);
                lo = lo.min(p);
                hi = hi.max(p);
            }
            (lo.x <= hi.x).then_some((lo, hi))
        })
        .collect()
}

/// What decides a caster's pipeline: its alpha cut-out, its culling and winding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CasterKey {
    /// MASK or BLEND: the fragment stage tests the base colour's alpha.
    pub cutout: bool,
    /// glTF doubleSided: both faces cast; else only the faces toward the light do, as
    /// the path tracer's rays pass single-sided back faces.
    pub double_sided: bool,
    pub mirrored: bool,
}

impl CasterKey {
    pub fn of(scene: &Scene, inst: &crate::scene::Instance) -> CasterKey {
        let state = variant::MaterialState::of_instance(scene, inst);
        CasterKey { cutout: state.alpha_mode != gpu::ALPHA_OPAQUE, double_sided: state.double_sided, mirrored: state.mirrored }
    }
}

pub mod lod;
mod pass;
pub use pass::{caster_indices, pass, SHADOW_PUSH_STAGES};
pub mod raster;

#[cfg(test)]
mod tests;
