//! Ambient occlusion: GTAO (Jimenez, Wu, Pesce, Jarabo 2016) at half resolution (or
//! full, `--ao-resolution`), made before shading on every path. A prepass draws the opaque and masked surfaces into
//! a depth buffer alone (single-sample, also under MSAA: the occlusion is a per-pixel
//! quantity, as the shading reads it), and glsl/ao_inputs.comp makes each pixel's view
//! depth and normal from it; glsl/ao.comp integrates each pixel's occluded
//! cosine-weighted arc over AO_SLICES slices turned by a fixed 4x4 pattern, and
//! glsl/ao_denoise.comp averages the pattern's tile, edge-aware: deterministic, no
//! temporal accumulation. At half resolution one cell of 2x2 pixels marches (from its
//! first pixel, over the full-resolution depths) and glsl/ao_upsample.comp brings the
//! denoised cells back to every pixel, depth-aware. Shading (glsl/include/ao.glsl) applies the multi-bounce fit to
//! the diffuse indirect light and Lagarde's specular occlusion to the prefiltered
//! specular, each min-combined with the glTF occlusion texture, on indirect light only.
//! `AoImages` (owned by the frame's `FrameData`, a one-texel stand-in without occlusion)
//! holds the images; `pass` appends the passes.

use super::{forward, gpu, graph, variant, FrameInputs, Result, Use};
use crate::scene::{Camera, Scene};
use crate::vk::{Access, CommandRecorder, ComputePipeline, DescriptorPool, DescriptorSetLayout, Device, Image, ImageDesc, LayoutBinding, PipelineLayout, Sampler, SamplerDesc, SpecConstants};
use ash::vk as raw;
use bytemuck::{Pod, Zeroable};
use glam::{Vec2, Vec4};
use std::sync::Arc;

/// `--ao-radius` default: the world-space distance within which surfaces occlude, in the
/// scene's units (metres for glTF). One metre: the scale of a room's creases and of the
/// space under furniture, where ambient light is lost. Measured against the path tracer
/// (tests/ao.rs, a 1 m sphere resting on a floor under a uniform sky): the raster's
/// occlusion error falls by 19 % at 0.5, 50 % at 1, 71 % at 2 and 62 % at 4 (the steps
/// spread too thin); a longer radius also darkens more across depth edges, which a
/// screen-space method cannot see behind.
pub const DEFAULT_AO_RADIUS: f32 = 1.0;
/// The view normals' and depths' format (ao_inputs.comp writes it): fp32 depth keeps the
/// reconstructed positions' differences exact enough at any distance (fp16 would step by
/// 1/1024 of the depth).
pub const NORMAL_DEPTH_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;
/// The view depth alone: GTAO's marching and the denoise's and upsample's neighbours read
/// it, 4 bytes a texel against 16 (on lavapipe at 1280x720 the marching read a quarter of
/// the memory, see docs/performance.md).
pub const VIEW_DEPTH_FORMAT: raw::Format = raw::Format::R32_SFLOAT;
/// The prepass's depth buffer, all it draws: on NVIDIA's H100/H200, whose graphics work
/// runs on two of its TPCs, the prepass that wrote the normals and depths as colour (24
/// bytes a pixel) took 1.31 ms at 1080p, against 0.11 ms for GTAO's compute pass.
pub const PREPASS_DEPTH_FORMAT: raw::Format = raw::Format::D32_SFLOAT;
/// The occlusion images' format: one fp32 channel, a storage format every device has.
pub const AO_FORMAT: raw::Format = raw::Format::R32_SFLOAT;
/// Bytes per pixel of the occlusion's images at full resolution: the view normal and
/// depth (16), view depth (4) and the prepass's depth buffer (4), the raw and the
/// denoised visibility (4 each).
pub const AO_BYTES_PER_PIXEL: u64 = 16 + 4 + 4 + 4 + 4;
/// The same at half resolution: the inputs (16 + 4 + 4) and the upsampled visibility (4)
/// a pixel, the raw and the denoised cells (4 each) a quarter pixel.
pub const AO_HALF_BYTES_PER_PIXEL: u64 = 16 + 4 + 4 + 4 + (4 + 4) / 4;
/// glsl/ao_inputs.comp's binding of the prepass's depth buffer.
const AO_DEPTH_BINDING: u32 = 4;
/// glsl/include/gtao.glsl AO_GROUP_SIZE: square tiles of the occlusion passes.
pub const AO_GROUP_SIZE: u32 = 8;

/// `--ao`: what the frame's indirect light is occluded by.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum AoMode {
    /// None: the occlusion texture alone, as before.
    #[default]
    Off,
    /// GTAO, min-combined with the occlusion texture.
    #[value(alias = "on")]
    Gtao,
    /// A debug view: the frame is GTAO's raw visibility as grey.
    Show,
}

impl AoMode {
    pub fn enabled(self) -> bool {
        self != AoMode::Off
    }
}

impl std::str::FromStr for AoMode {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        crate::parse::value_enum(s)
    }
}

/// `--ao-resolution`: the grid GTAO marches on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum AoResolution {
    /// One cell of 2x2 pixels, upsampled depth-aware (the default, as Filament's SSAO):
    /// a quarter of the marching. Measured on lavapipe at 1280x720 (docs/performance.md,
    /// session 10) the occlusion passes cost about a third of full resolution's; the
    /// closed forms of tests/ao.rs hold at both.
    #[default]
    Half,
    /// Every pixel marches.
    Full,
}

impl AoResolution {
    /// Full-resolution pixels a side per cell.
    pub fn scale(self) -> u32 {
        match self {
            AoResolution::Half => 2,
            AoResolution::Full => 1,
        }
    }
}

impl std::str::FromStr for AoResolution {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        crate::parse::value_enum(s)
    }
}

/// How the frame's occlusion is made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AoSettings {
    pub mode: AoMode,
    /// `--ao-radius`, world units.
    pub radius: f32,
    /// `--ao-resolution`.
    pub resolution: AoResolution,
}

impl AoSettings {
    pub const OFF: AoSettings = AoSettings { mode: AoMode::Off, radius: DEFAULT_AO_RADIUS, resolution: AoResolution::Half };
    pub const ON: AoSettings = AoSettings { mode: AoMode::Gtao, ..AoSettings::OFF };
}

/// glsl/include/gtao.glsl's push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct AoPc {
    pub ray_origin: [f32; 2],
    pub ray_step: [f32; 2],
    pub size: [i32; 2],
    pub radius: f32,
    pub pixels_per_unit: f32,
    pub out_size: [i32; 2],
    pub scale: i32,
    /// A depth-buffer value d is at view depth depth_b / (d + depth_a).
    pub depth_a: f32,
    pub depth_b: f32,
}

impl AoPc {
    /// The constants of a `width`x`height` frame seen by `camera` with `radius`, its
    /// occlusion on a grid of `scale`-pixel cells: the view rays through the pixels from
    /// the inverse projection (whichever way it flips Y).
    pub fn new(camera: &Camera, width: u32, height: u32, radius: f32, scale: u32) -> AoPc {
        let aspect = width as f32 / height.max(1) as f32;
        let view_to_clip = camera.view_to_clip(aspect);
        let clip_to_view = view_to_clip.inverse();
        // The ray at view depth 1 through framebuffer coordinate p.
        let ray = |p: Vec2| {
            let ndc = Vec2::new(2.0 * p.x / width.max(1) as f32 - 1.0, 2.0 * p.y / height.max(1) as f32 - 1.0);
            let v = clip_to_view * Vec4::new(ndc.x, ndc.y, 0.5, 1.0);
            let v = v.truncate() / v.w;
            Vec2::new(v.x, v.y) / -v.z
        };
        let origin = ray(Vec2::ZERO);
        let far = ray(Vec2::new(width as f32, height as f32));
        let step = (far - origin) / Vec2::new(width.max(1) as f32, height.max(1) as f32);
        let scale = scale.max(1);
        AoPc {
            ray_origin: origin.to_array(),
            ray_step: step.to_array(),
            size: [width as i32, height as i32],
            radius,
            pixels_per_unit: 1.0 / step.x.abs().max(f32::MIN_POSITIVE),
            out_size: [width.div_ceil(scale) as i32, height.div_ceil(scale) as i32],
            scale: scale as i32,
            // A perspective's z row (its w is -z): d = (a z + b) / -z, so -z = b / (d + a).
            depth_a: view_to_clip.z_axis.z,
            depth_b: view_to_clip.w_axis.z,
        }
    }
}

/// The occlusion passes' compute pipelines and their set's layout (set 0: the view
/// normals and depths, a pass's input and its output occlusion, as storage images; the
/// prepass's depth buffer, sampled).
pub struct AoPipelines {
    set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    inputs: ComputePipeline,
    gtao: ComputePipeline,
    denoise: ComputePipeline,
    upsample: ComputePipeline,
}

impl AoPipelines {
    pub fn new(device: &Arc<Device>) -> Result<AoPipelines> {
        let cs = raw::ShaderStageFlags::COMPUTE;
        let binding = |b| LayoutBinding { binding: b, ty: raw::DescriptorType::STORAGE_IMAGE, stages: cs };
        let depth = LayoutBinding { binding: AO_DEPTH_BINDING, ty: raw::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: cs };
        let set_layout = DescriptorSetLayout::new(device, &[binding(0), binding(1), binding(2), binding(3), depth])?;
        let layout = PipelineLayout::new(device, &[&set_layout], std::mem::size_of::<AoPc>() as u32, cs)?;
        let inputs = ComputePipeline::new(device, &super::shader(device, "ao_inputs.comp")?, &SpecConstants::default(), &layout)?;
        let gtao = ComputePipeline::new(device, &super::shader(device, "ao.comp")?, &SpecConstants::default(), &layout)?;
        let denoise = ComputePipeline::new(device, &super::shader(device, "ao_denoise.comp")?, &SpecConstants::default(), &layout)?;
        let upsample = ComputePipeline::new(device, &super::shader(device, "ao_upsample.comp")?, &SpecConstants::default(), &layout)?;
        Ok(AoPipelines { set_layout, layout, inputs, gtao, denoise, upsample })
    }

    /// Records one occlusion pass: `pipeline` (one of these) with `set` and `pc`, over
    /// `groups` workgroups.
    fn record(&self, rec: &mut CommandRecorder, pipeline: &ComputePipeline, set: raw::DescriptorSet, pc: &AoPc, groups: (u32, u32)) {
        rec.bind_compute_pipeline(pipeline);
        rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &self.layout, 0, set, &[]);
        rec.push_constants(&self.layout, raw::ShaderStageFlags::COMPUTE, bytemuck::bytes_of(pc));
        rec.dispatch(groups.0, groups.1, 1);
    }
}

/// What the occlusion passes of a `width`x`height` frame draw into and read.
struct AoTargets {
    /// The prepass's depth buffer (forward path), or None where the occlusion reads the
    /// geometry pass's depth (the compute paths: `depth_view`'s, the target's).
    depth: Option<Image>,
    depth_view: raw::ImageView,
    /// How ao_inputs.comp reads the depth (texel by texel).
    _depth_sampler: Sampler,
    normal_depth: Image,
    /// normal_depth's w alone (VIEW_DEPTH_FORMAT).
    view_depth: Image,
    /// GTAO's visibility on the occlusion's grid.
    raw: Image,
    /// At half resolution, the denoised cells (None: the denoise writes `AoImages::image`).
    half: Option<Image>,
    pipelines: Arc<AoPipelines>,
    _pool: DescriptorPool,
    /// GTAO's and the denoise's set (raw in binding 1; the half cells or the image in 2).
    set: raw::DescriptorSet,
    /// The upsample's set (the half cells in binding 1, the image in 2).
    upsample_set: Option<raw::DescriptorSet>,
}

/// The frame's occlusion: the image shading reads (BINDING_AO), and with occlusion on the
/// prepass's and the raw pass's images.
pub struct AoImages {
    /// The denoised visibility (a never-written texel for the stand-in, which no
    /// shader reads: HAS_AO is off wherever it is bound).
    pub image: Image,
    pub sampler: Sampler,
    targets: Option<AoTargets>,
    /// The push constants of the frame last updated.
    pc: AoPc,
}

impl AoImages {
    /// The stand-in: one texel, no passes.
    pub fn stand_in(device: &Arc<Device>) -> Result<AoImages> {
        Ok(AoImages { image: Image::new(device, "AO stand-in", ImageDesc::storage_texture(1, 1, AO_FORMAT))?, sampler: Sampler::new(device, SamplerDesc::linear_clamp())?, targets: None, pc: AoPc::zeroed() })
    }

    /// The images of a `width`x`height` frame at `resolution`, whose passes run `pipelines`:
    /// with a prepass of their own, or with `geometry_depth`'s (a sampled depth image of
    /// the frame's size that the frame's geometry pass draws, and that outlives these).
    pub fn new(device: &Arc<Device>, pipelines: Arc<AoPipelines>, width: u32, height: u32, resolution: AoResolution, geometry_depth: Option<raw::ImageView>) -> Result<AoImages> {
        let scale = resolution.scale();
        let (cw, ch) = (width.div_ceil(scale), height.div_ceil(scale));
        let image = Image::new(device, "AO", ImageDesc::storage_texture(width, height, AO_FORMAT))?;
        let raw_ao = Image::new(device, "AO raw", ImageDesc::storage_texture(cw, ch, AO_FORMAT))?;
        let half = match resolution {
            AoResolution::Half => Some(Image::new(device, "AO half", ImageDesc::storage_texture(cw, ch, AO_FORMAT))?),
            AoResolution::Full => None,
        };
        let normal_depth = Image::new(device, "AO normal and depth", ImageDesc::gbuffer_target(width, height, NORMAL_DEPTH_FORMAT))?;
        let view_depth = Image::new(device, "AO view depth", ImageDesc::gbuffer_target(width, height, VIEW_DEPTH_FORMAT))?;
        let depth = match geometry_depth {
            Some(_) => None,
            None => Some(Image::new(device, "AO prepass depth", ImageDesc::sampled_depth_target(width, height, PREPASS_DEPTH_FORMAT))?),
        };
        let depth_view = depth.as_ref().map_or_else(|| geometry_depth.unwrap_or_default(), |d| d.view);
        let depth_sampler = Sampler::new(device, SamplerDesc::nearest_clamp())?;
        let pool = DescriptorPool::new(device, 2, 8)?;
        let set = pool.allocate(&pipelines.set_layout)?;
        pool.write_combined_view(set, AO_DEPTH_BINDING, depth_view, &depth_sampler);
        pool.write_storage_image(set, 0, &normal_depth);
        pool.write_storage_image(set, 1, &raw_ao);
        pool.write_storage_image(set, 2, half.as_ref().unwrap_or(&image));
        pool.write_storage_image(set, 3, &view_depth);
        let upsample_set = match &half {
            Some(h) => {
                let s = pool.allocate(&pipelines.set_layout)?;
                pool.write_storage_image(s, 0, &normal_depth);
                pool.write_storage_image(s, 1, h);
                pool.write_storage_image(s, 2, &image);
                pool.write_storage_image(s, 3, &view_depth);
                // Unread by the upsample, but every binding of a bound set is written:
                // lavapipe (Mesa 22.3) reads each of them when the set is bound.
                pool.write_combined_view(s, AO_DEPTH_BINDING, depth_view, &depth_sampler);
                Some(s)
            }
            None => None,
        };
        let targets = AoTargets { depth, depth_view, _depth_sampler: depth_sampler, normal_depth, view_depth, raw: raw_ao, half, pipelines, _pool: pool, set, upsample_set };
        Ok(AoImages { image, sampler: Sampler::new(device, SamplerDesc::linear_clamp())?, targets: Some(targets), pc: AoPc::zeroed() })
    }

    /// Whether these are the images of a `width`x`height` frame with occlusion at
    /// `resolution`, reading `geometry_depth` (as `new`'s).
    pub fn fits(&self, width: u32, height: u32, resolution: AoResolution, geometry_depth: Option<raw::ImageView>) -> bool {
        // Its own prepass depth where none is given, else that very view.
        let same_depth = |t: &AoTargets| match geometry_depth {
            Some(v) => t.depth.is_none() && t.depth_view == v,
            None => t.depth.is_some(),
        };
        self.targets.as_ref().is_some_and(|t| t.half.is_some() == (resolution == AoResolution::Half) && same_depth(t))
            && self.image.desc.width == width
            && self.image.desc.height == height
    }

    /// Whether the frame has occlusion passes.
    pub fn active(&self) -> bool {
        self.targets.is_some()
    }

    /// Sets the push constants of a frame of `scene` with `radius`.
    pub fn update(&mut self, scene: &Scene, radius: f32) {
        let scale = self.targets.as_ref().map_or(1, |t| if t.half.is_some() { 2 } else { 1 });
        self.pc = AoPc::new(&scene.camera, self.image.desc.width, self.image.desc.height, radius, scale);
    }

    /// How a shading pass reads the occlusion (with `access`): declared even for the
    /// stand-in, which the frame's descriptor set names.
    pub fn read(&self, access: Access) -> Use<'_> {
        Use::keep(&self.image, access)
    }

    /// Bytes of the occlusion's images (0 for the stand-in), for `--stats`.
    pub fn bytes(&self) -> u64 {
        self.targets.as_ref().map_or(0, |t| self.image.bytes + t.raw.bytes + t.half.as_ref().map_or(0, |h| h.bytes) + t.normal_depth.bytes + t.view_depth.bytes + t.depth.as_ref().map_or(0, |d| d.bytes))
    }
}

/// Appends the occlusion passes of a frame with a prepass of its own (the forward path;
/// nothing without occlusion or on the compute paths, whose geometry pass calls
/// `from_geometry_depth`): the depth prepass of every opaque and masked instance (blended
/// and transmissive ones neither occlude nor receive), then `from_depth`'s.
pub fn pass<'a>(g: &mut graph::Frame<'a>, inp: FrameInputs<'a>) {
    let ao = &inp.frame.data.ao;
    let Some(t) = &ao.targets else { return };
    let Some(depth) = &t.depth else { return };
    let order: Vec<usize> = forward::draw_order(inp.key, inp.scene, inp.res)
        .into_iter()
        .filter(|&i| {
            inp.scene.materials.get(inp.scene.instances[i].material).is_some_and(|m| {
                let state = variant::MaterialState::of(m, None);
                // Transmissive surfaces draw after the forward pass's copy, over what it saw.
                state.alpha_mode != gpu::ALPHA_BLEND && !state.late(inp.key.path)
            })
        })
        .collect();
    let mut uses = vec![Use::overwrite(depth, Access::DepthAttachment)];
    uses.extend(inp.posed(Access::VertexInput));
    g.pass("ao prepass", uses, move |rec| {
        let r = inp.renderer;
        let frame = &inp.frame.data;
        rec.begin_rendering_depth_layer(depth, 0, false);
        let mut bound: Option<super::shadow::CasterKey> = None;
        for &i in &order {
            let inst = &inp.scene.instances[i];
            let (Some(mesh), Some(&set), Some(m)) = (inp.res.meshes.get(inst.mesh), inp.res.material_sets.get(inst.material), inp.scene.materials.get(inst.material)) else {
                continue;
            };
            let key = super::shadow::CasterKey::of(inp.scene, inst);
            let Some(pipeline) = r.ao_pipelines.get(&key) else { continue };
            if bound != Some(key) {
                rec.bind_graphics_pipeline(pipeline);
                bound = Some(key);
            }
            let pc = forward::material_pc(m);
            let offset = (i as u64 * frame.stride) as u32;
            rec.bind_descriptor_set(raw::PipelineBindPoint::GRAPHICS, &r.shadow_layout, gpu::SET_FRAME, frame.set, &[offset]);
            if key.cutout {
                rec.bind_descriptor_set(raw::PipelineBindPoint::GRAPHICS, &r.shadow_layout, gpu::SET_MATERIAL, set, &[]);
            }
            rec.push_constants(&r.shadow_layout, super::shadow::SHADOW_PUSH_STAGES, bytemuck::bytes_of(&pc));
            rec.bind_vertex_buffer(&mesh.vertices);
            rec.bind_index_buffer(&mesh.indices);
            rec.draw_indexed(mesh.index_count, 0);
        }
        rec.end_rendering();
        Ok(())
    });
    from_depth(g, inp, depth);
}

/// On the compute paths, after the geometry pass: the occlusion passes from its depth
/// buffer `depth` (the target's, which `AoImages::new` was given), where every surface
/// drawn occludes (blended and transmissive ones are drawn opaque there). Nothing without
/// occlusion or where the frame has a prepass of its own.
pub fn from_geometry_depth<'a>(g: &mut graph::Frame<'a>, inp: FrameInputs<'a>, depth: &'a Image) {
    let Some(t) = &inp.frame.data.ao.targets else { return };
    if t.depth.is_some() {
        return;
    }
    debug_assert_eq!(depth.view, t.depth_view, "the occlusion was made for another depth");
    from_depth(g, inp, depth);
}

/// The occlusion passes from `depth`: the view depths and normals, GTAO, the denoise and
/// at half resolution the upsample.
fn from_depth<'a>(g: &mut graph::Frame<'a>, inp: FrameInputs<'a>, depth: &'a Image) {
    let ao = &inp.frame.data.ao;
    let Some(t) = &ao.targets else { return };
    let pc = ao.pc;
    let (pixels, pixel_rows) = ((pc.size[0].max(0) as u32).div_ceil(AO_GROUP_SIZE), (pc.size[1].max(0) as u32).div_ceil(AO_GROUP_SIZE));
    g.pass("ao inputs", vec![Use::keep(depth, Access::ComputeSampled), Use::overwrite(&t.normal_depth, Access::ComputeStorageWrite), Use::overwrite(&t.view_depth, Access::ComputeStorageWrite)], move |rec| {
        t.pipelines.record(rec, &t.pipelines.inputs, t.set, &pc, (pixels, pixel_rows));
        Ok(())
    });
    let groups = (pc.out_size[0].max(0) as u32).div_ceil(AO_GROUP_SIZE);
    let rows = (pc.out_size[1].max(0) as u32).div_ceil(AO_GROUP_SIZE);
    g.pass("gtao", vec![Use::keep(&t.normal_depth, Access::ComputeStorageRead), Use::keep(&t.view_depth, Access::ComputeStorageRead), Use::overwrite(&t.raw, Access::ComputeStorageWrite)], move |rec| {
        t.pipelines.record(rec, &t.pipelines.gtao, t.set, &pc, (groups, rows));
        Ok(())
    });
    let denoised = t.half.as_ref().unwrap_or(&ao.image);
    g.pass(
        "ao denoise",
        vec![Use::keep(&t.normal_depth, Access::ComputeStorageRead), Use::keep(&t.view_depth, Access::ComputeStorageRead), Use::keep(&t.raw, Access::ComputeStorageRead), Use::overwrite(denoised, Access::ComputeStorageWrite)],
        move |rec| {
            t.pipelines.record(rec, &t.pipelines.denoise, t.set, &pc, (groups, rows));
            Ok(())
        },
    );
    let (Some(half), Some(set)) = (&t.half, t.upsample_set) else { return };
    g.pass(
        "ao upsample",
        vec![Use::keep(&t.normal_depth, Access::ComputeStorageRead), Use::keep(&t.view_depth, Access::ComputeStorageRead), Use::keep(half, Access::ComputeStorageRead), Use::overwrite(&ao.image, Access::ComputeStorageWrite)],
        move |rec| {
            t.pipelines.record(rec, &t.pipelines.upsample, set, &pc, (pixels, pixel_rows));
            Ok(())
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_span_the_field_of_view() {
        let camera = Camera { eye: glam::Vec3::new(0.0, 2.0, 6.0), target: glam::Vec3::ZERO, up: glam::Vec3::Y, fov_y_deg: 45.0, near: 0.1, far: 50.0 };
        let pc = AoPc::new(&camera, 200, 100, 1.0, 2);
        assert_eq!((pc.out_size, pc.scale), ([100, 50], 2));
        assert_eq!(AoPc::new(&camera, 201, 99, 1.0, 2).out_size, [101, 50]);
        let half = (camera.fov_y_deg.to_radians() / 2.0).tan();
        // The top edge's ray reaches tan(fov/2) up (+Y view), the bottom's down.
        assert!((pc.ray_origin[1] - half).abs() < 1e-4, "{:?} {half}", pc.ray_origin);
        assert!((pc.ray_origin[1] + pc.ray_step[1] * 100.0 + half).abs() < 1e-4);
        assert!((pc.ray_origin[0] + 2.0 * half).abs() < 1e-4);
        assert!((pc.pixels_per_unit - 50.0 / half).abs() < 1e-2 * pc.pixels_per_unit);
    }

    #[test]
    fn depth_buffer_values_undo_to_view_depths() {
        let camera = Camera { eye: glam::Vec3::ZERO, target: -glam::Vec3::Z, up: glam::Vec3::Y, fov_y_deg: 45.0, near: 0.05, far: 80.0 };
        let pc = AoPc::new(&camera, 640, 360, 1.0, 2);
        let clip = camera.view_to_clip(640.0 / 360.0);
        for depth in [0.05f32, 0.3, 1.0, 7.5, 40.0, 80.0] {
            // The depth buffer's value of a view point at that depth, off the axis.
            let p = clip * Vec4::new(0.2 * depth, -0.1 * depth, -depth, 1.0);
            let d = p.z / p.w;
            let back = pc.depth_b / (d + pc.depth_a);
            // A few ULPs of d (below 1: 2^-24 each), which the perspective turns into
            // depth² / near (d's slope is near / depth²), and of the depth itself.
            let ulps = 4.0 * f32::EPSILON / 2.0;
            assert!((back - depth).abs() <= ulps * (depth * depth / camera.near + depth), "{depth}: {back}");
        }
    }
}
