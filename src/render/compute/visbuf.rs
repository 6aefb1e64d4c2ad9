//! The visibility buffer (`--path compute`). A visibility pass draws the scene with the
//! forward pass's vertex stage, rasterization and depth test, and a fragment stage
//! (vis.frag) that writes each pixel's global triangle id into one R32_UINT image: 4 bytes
//! a pixel besides the depth's 4, where the G-buffer path wrote 64. A classification pass
//! (vis_classify.glsl) then lists, per material, the 8x8 tiles that hold one of its pixels
//! and counts them into that material's indirect dispatch arguments; one indirect dispatch
//! per material (visbuf_shade.glsl), with the material's set, push constants and
//! specialized pipeline bound as the forward pass binds them, rebuilds each pixel's
//! interpolants from its triangle's vertices (read through the meshes' device addresses
//! and the draw table) and runs the forward fragment stage's own shading code on them.

use super::check_target;
use crate::render::{draw_order, gpu, graph, material_pc, record_draws, shader, variant, Error, FrameInputs, MaterialVariant, PipelineKey, Precision, Renderer, Result, SceneResources, TargetImages, Use, VariantKey, CLEAR_COLOR};
use crate::scene::Scene;
use crate::vk::{self, Access, Buffer, CommandRecorder, ComputePipeline, DescriptorPool, DescriptorSetLayout, Device, Image, ImageDesc, LayoutBinding, OffscreenTarget, PipelineLayout, SpecConstants};
use ash::vk as raw;
use gpu_allocator::MemoryLocation;
use std::collections::HashMap;
use std::sync::Arc;

/// The visibility image's format: a triangle id (0: none) per pixel.
pub const VISBUF_FORMAT: raw::Format = raw::Format::R32_UINT;
/// Bytes per pixel of what the visibility pass writes: the id and the 32-bit depth.
pub const VISBUF_BYTES_PER_PIXEL: u64 = 8;
/// What the id image is cleared to: no triangle (an id is the triangle's index + 1).
const VISBUF_CLEAR: [f32; 4] = [0.0; 4];
/// Bytes of one material's indirect dispatch arguments (VkDispatchIndirectCommand).
const DISPATCH_ARGS_BYTES: u64 = 12;

/// The visibility buffer, the draw table and the per-material tile lists of one target,
/// and the classification and shading pipelines.
pub struct VisPass {
    device: Arc<Device>,
    shade_module: vk::ShaderModule,
    _set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    classify: ComputePipeline,
    /// One shading pipeline per material variant (the forward pass's keys).
    pipelines: HashMap<PipelineKey, ComputePipeline>,
    /// The scene's materials as last prepared: (material index, its shading pipeline).
    bins: Vec<(usize, PipelineKey)>,
    ids: Image,
    /// Header and one gpu::VisDraw per draw (host-written at `prepare`).
    draws: Buffer,
    /// Per material: the tile list and the dispatch arguments, and the arguments' reset
    /// values ((0, 1, 1) each), for the materials they were sized for.
    tiles: Buffer,
    args: Buffer,
    args_reset: Buffer,
    materials: usize,
    pool: DescriptorPool,
    set: raw::DescriptorSet,
    target_color: raw::ImageView,
    width: u32,
    height: u32,
    tiles_x: u32,
    tiles_y: u32,
}

impl VisPass {
    /// The passes' shaders and layouts for `target`'s format, and a visibility image of
    /// its size. The draw table and tile lists are sized by `prepare`.
    pub fn new(device: &Arc<Device>, renderer: &Renderer, target: &OffscreenTarget, precision: Precision) -> Result<VisPass> {
        check_target(target)?;
        if !device.info.geometry_shader {
            return Err(Error::Unsupported(format!(
                "the visibility buffer (--path compute) reads gl_PrimitiveID in its fragment stage, which needs the geometryShader feature that device '{}' lacks; use --path gbuffer",
                device.info.name
            )));
        }
        precision.check(&device.info)?;
        let (shade, classify) = match target.format {
            vk::ColorFormat::Rgba16f => ("visbuf_rgba16f.comp", "vis_classify_rgba16f.comp"),
            vk::ColorFormat::Rgba32f => ("visbuf_rgba32f.comp", "vis_classify_rgba32f.comp"),
        };
        let shade_module = shader(device, &precision.shader_name(shade))?;
        let classify_module = shader(device, classify)?;
        let cs = raw::ShaderStageFlags::COMPUTE;
        let binding = |binding, ty| LayoutBinding { binding, ty, stages: cs };
        let bindings = [
            binding(gpu::VISBUF_IDS, raw::DescriptorType::STORAGE_IMAGE),
            binding(gpu::VISBUF_DRAWS, raw::DescriptorType::STORAGE_BUFFER),
            binding(gpu::VISBUF_TILES, raw::DescriptorType::STORAGE_BUFFER),
            binding(gpu::VISBUF_ARGS, raw::DescriptorType::STORAGE_BUFFER),
            binding(gpu::VISBUF_OUTPUT, raw::DescriptorType::STORAGE_IMAGE),
        ];
        let set_layout = DescriptorSetLayout::new(device, &bindings)?;
        // The forward pass's sets (frame, material, environment) at their numbers, then
        // this one; the material's push constants, read by the shading stage.
        let layout = PipelineLayout::new(device, &[&renderer.frame_layout, &renderer.material_layout, &renderer.env_layout, &set_layout], std::mem::size_of::<gpu::MaterialPc>() as u32, cs)?;
        let clear = SpecConstants((0..4).map(|i| (gpu::SPEC_CLEAR_COLOR[i], CLEAR_COLOR[i].to_bits())).collect());
        let classify = ComputePipeline::new(device, &classify_module, &clear, &layout)?;

        let (width, height) = (target.width(), target.height());
        let ids = Image::new(device, "visibility ids", ImageDesc::gbuffer_target(width, height, VISBUF_FORMAT))?;
        let (tiles_x, tiles_y) = (width.div_ceil(gpu::SHADE_GROUP_SIZE), height.div_ceil(gpu::SHADE_GROUP_SIZE));
        let pool = DescriptorPool::new(device, 1, bindings.len() as u32)?;
        let set = pool.allocate(&set_layout)?;
        pool.write_storage_image(set, gpu::VISBUF_IDS, &ids);
        pool.write_storage_image(set, gpu::VISBUF_OUTPUT, &target.color);
        let storage = raw::BufferUsageFlags::STORAGE_BUFFER;
        let mut pass = VisPass {
            device: device.clone(),
            shade_module,
            _set_layout: set_layout,
            layout,
            classify,
            pipelines: HashMap::new(),
            bins: Vec::new(),
            ids,
            draws: Buffer::new(device, "visibility draw table", 4, storage, MemoryLocation::CpuToGpu)?,
            tiles: Buffer::new(device, "visibility tiles", 4, storage, MemoryLocation::GpuOnly)?,
            args: Buffer::new(device, "visibility dispatch args", 4, storage, MemoryLocation::GpuOnly)?,
            args_reset: Buffer::new(device, "visibility dispatch args reset", 4, raw::BufferUsageFlags::TRANSFER_SRC, MemoryLocation::CpuToGpu)?,
            materials: 0,
            pool,
            set,
            target_color: target.color.view,
            width,
            height,
            tiles_x,
            tiles_y,
        };
        pass.size_lists(1)?;
        pass.size_draws(1)?;
        Ok(pass)
    }

    /// Device memory of the visibility image (the depth is the target's).
    pub fn visbuf_bytes(&self) -> u64 {
        self.ids.bytes
    }

    fn tile_count(&self) -> u32 {
        self.tiles_x * self.tiles_y
    }

    /// Makes room for the tile lists and dispatch arguments of `materials` materials.
    fn size_lists(&mut self, materials: usize) -> Result<()> {
        if materials <= self.materials {
            return Ok(());
        }
        let m = materials as u64;
        let storage = raw::BufferUsageFlags::STORAGE_BUFFER;
        self.tiles = Buffer::new(&self.device, "visibility tiles", m * self.tile_count() as u64 * 4, storage, MemoryLocation::GpuOnly)?;
        self.args = Buffer::new(&self.device, "visibility dispatch args", m * DISPATCH_ARGS_BYTES, storage | raw::BufferUsageFlags::INDIRECT_BUFFER | raw::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuOnly)?;
        let reset: Vec<u32> = (0..materials).flat_map(|_| [0u32, 1, 1]).collect();
        self.args_reset = Buffer::with_data(&self.device, "visibility dispatch args reset", raw::BufferUsageFlags::TRANSFER_SRC, bytemuck::cast_slice(&reset))?;
        self.pool.write_buffer(self.set, gpu::VISBUF_TILES, raw::DescriptorType::STORAGE_BUFFER, &self.tiles, self.tiles.size);
        self.pool.write_buffer(self.set, gpu::VISBUF_ARGS, raw::DescriptorType::STORAGE_BUFFER, &self.args, self.args.size);
        self.materials = materials;
        Ok(())
    }

    /// Makes room in the draw table for `draws` draws.
    fn size_draws(&mut self, draws: usize) -> Result<()> {
        let bytes = (std::mem::size_of::<gpu::VisDrawsHeader>() + draws.max(1) * std::mem::size_of::<gpu::VisDraw>()) as u64;
        if bytes <= self.draws.size && self.draws.size > 4 {
            return Ok(());
        }
        self.draws = Buffer::new(&self.device, "visibility draw table", bytes, raw::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::CpuToGpu)?;
        self.pool.write_buffer(self.set, gpu::VISBUF_DRAWS, raw::DescriptorType::STORAGE_BUFFER, &self.draws, bytes);
        Ok(())
    }

    /// The shading pipeline of `material`: its forward variant (maps, doubleSided, unlit,
    /// KHR_materials_* layers, light count), less what is per draw here (vertex streams
    /// and handedness, read from the draw table), or the all-features one.
    fn key_of(key: VariantKey, scene: &Scene, material: &crate::scene::Material, specialize: bool) -> PipelineKey {
        let state = variant::MaterialState::of(material, None);
        if !specialize {
            return PipelineKey::generic_with(key, state);
        }
        let variant = MaterialVariant { state, ..MaterialVariant::of(material, None) };
        PipelineKey { frame: key, material: variant, lights: Some(gpu::directional_count(&scene.lights) as u32), punctual: scene.has_punctual_lights() }
    }

    /// Writes the draw table of `scene` (its transforms and camera as they are now: call
    /// it before each frame that may have moved them) and makes every material's shading
    /// pipeline current. Returns the descriptions of the pipelines it had to build.
    pub fn prepare(&mut self, key: VariantKey, scene: &Scene, res: &SceneResources, specialize: bool, width: u32, height: u32) -> Result<Vec<String>> {
        let order = draw_order(key, scene, res);
        self.size_draws(order.len())?;
        self.size_lists(scene.materials.len().max(1))?;
        let aspect = width as f32 / height.max(1) as f32;
        let (view, proj) = (scene.camera.world_to_view(), scene.camera.view_to_clip(aspect));
        let header = gpu::VisDrawsHeader {
            world_to_view: view.to_cols_array_2d(),
            view_to_clip: proj.to_cols_array_2d(),
            draw_count: order.len() as u32,
            tiles_x: self.tiles_x,
            tile_count: self.tile_count(),
            pad: 0,
        };
        let mut bytes = bytemuck::bytes_of(&header).to_vec();
        let mut base = 0u32;
        let mut used: Vec<usize> = Vec::new();
        for &i in &order {
            let inst = &scene.instances[i];
            let mesh = &res.meshes[inst.mesh];
            // The same matrices the draw's ModelCb holds (mesh.vert's).
            let cb = gpu::ModelCb::new(inst.model_to_world, view, proj);
            let mirrored = glam::Mat3::from_mat4(inst.model_to_world).determinant() < 0.0;
            let flags = if mirrored { gpu::VISDRAW_MIRRORED } else { 0 } | mesh.colors.as_ref().map_or(0, |_| gpu::VISDRAW_COLORS) | mesh.uv1.as_ref().map_or(0, |_| gpu::VISDRAW_UV1);
            let draw = gpu::VisDraw {
                model_to_world: cb.model_to_world,
                normal_to_world: cb.normal_to_world,
                vertices: mesh.vertices.device_address(),
                indices: mesh.indices.device_address(),
                colors: mesh.colors.as_ref().map_or(0, Buffer::device_address),
                uv1: mesh.uv1.as_ref().map_or(0, Buffer::device_address),
                triangle_base: base,
                material: inst.material as u32,
                flags,
                pad: 0,
            };
            bytes.extend_from_slice(bytemuck::bytes_of(&draw));
            base = base.wrapping_add(mesh.index_count / 3);
            if !used.contains(&inst.material) {
                used.push(inst.material);
            }
        }
        self.draws.write(0, &bytes)?;
        used.sort_unstable();
        let mut built = Vec::new();
        self.bins.clear();
        for m in used {
            let pk = VisPass::key_of(key, scene, &scene.materials[m], specialize);
            if !self.pipelines.contains_key(&pk) {
                let p = ComputePipeline::new(&self.device, &self.shade_module, &pk.spec_constants(), &self.layout)?;
                self.pipelines.insert(pk, p);
                built.push(describe(&pk));
            }
            self.bins.push((m, pk));
        }
        Ok(built)
    }

    /// Appends the visibility pass (into the id image and the target's depth), `between`
    /// (a timestamp, say), the reset of the dispatch arguments, the classification pass
    /// (tile lists and arguments) and the shading dispatches (into the target's colour
    /// image).
    pub fn passes<'a>(&'a self, graph: &mut graph::Frame<'a>, inp: FrameInputs<'a>, targets: TargetImages<'a>, between: impl FnOnce(&mut CommandRecorder) + 'a) {
        debug_assert_eq!(targets.color.view, self.target_color, "the pass was made for another target");
        let mut uses = vec![Use::overwrite(&self.ids, Access::ColorAttachment), Use::overwrite(targets.depth, Access::DepthAttachment)];
        uses.extend(inp.env.images().map(|i| Use::keep(i, Access::FragmentSampled)));
        uses.extend(inp.posed(Access::VertexInput));
        graph.pass("visibility", uses, move |rec| {
            rec.begin_rendering_targets(&[&self.ids], VISBUF_CLEAR, Some(targets.depth));
            record_draws(rec, inp.renderer, inp.key, &inp.frame.data, inp.scene, inp.res, inp.env)?;
            rec.end_rendering();
            between(rec);
            Ok(())
        });
        crate::render::ao::from_geometry_depth(graph, inp, targets.depth);
        // The dispatch arguments back to (0, 1, 1) each, after the last frame's dispatches
        // read them.
        let reset = self.materials as u64 * DISPATCH_ARGS_BYTES;
        graph.pass("classify reset", vec![Use::buffer(&self.args_reset, Access::TransferSrc), Use::buffer(&self.args, Access::TransferDst)], move |rec| {
            rec.copy_buffer(&self.args_reset, 0, &self.args, reset);
            Ok(())
        });
        let uses = vec![
            Use::keep(&self.ids, Access::ComputeStorageRead),
            Use::overwrite(targets.color, Access::ComputeStorageWrite),
            Use::buffer(&self.args, Access::ComputeStorageReadWrite),
            Use::buffer(&self.tiles, Access::ComputeStorageWrite),
        ];
        graph.pass("classify", uses, move |rec| {
            rec.bind_compute_pipeline(&self.classify);
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &self.layout, gpu::SET_VISBUF, self.set, &[]);
            rec.dispatch(self.tiles_x, self.tiles_y, 1);
            Ok(())
        });
        let mut uses = vec![
            Use::keep(&self.ids, Access::ComputeStorageRead),
            Use::keep(targets.color, Access::ComputeStorageWrite),
            Use::buffer(&self.args, Access::IndirectRead),
            Use::buffer(&self.args, Access::ComputeStorageRead),
            Use::buffer(&self.tiles, Access::ComputeStorageRead),
        ];
        uses.extend(inp.env.images().map(|i| Use::keep(i, Access::ComputeSampled)));
        uses.extend(inp.frame.data.shadows.read(Access::ComputeSampled));
        uses.push(inp.frame.data.ao.read(Access::ComputeSampled));
        uses.extend(inp.frame.data.clusters_read(Access::ComputeStorageRead));
        // The pixels' triangles are read through the vertex buffers' device addresses.
        uses.extend(inp.posed(Access::ComputeStorageRead));
        graph.pass("shade", uses, move |rec| {
            // ModelCb's dynamic offset: any in-range value, the shading pass does not read it.
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &self.layout, gpu::SET_FRAME, inp.frame.data.set, &[0]);
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &self.layout, gpu::SET_ENV, inp.env.set, &[]);
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &self.layout, gpu::SET_VISBUF, self.set, &[]);
            for &(m, pk) in &self.bins {
                let pipeline = self.pipelines.get(&pk).ok_or_else(|| Error::Unsupported("the visibility buffer's shading pipeline was not prepared".into()))?;
                let (Some(material), Some(&set)) = (inp.scene.materials.get(m), inp.res.material_sets.get(m)) else { continue };
                rec.bind_compute_pipeline(pipeline);
                rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &self.layout, gpu::SET_MATERIAL, set, &[]);
                let pc = gpu::MaterialPc { material_index: m as u32, ..material_pc(material) };
                rec.push_constants(&self.layout, raw::ShaderStageFlags::COMPUTE, bytemuck::bytes_of(&pc));
                rec.dispatch_indirect(&self.args, m as u64 * DISPATCH_ARGS_BYTES);
            }
            Ok(())
        });
    }

    /// Frame size the pass was made for.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
}

/// What `--stats` lists for a shading pipeline.
fn describe(key: &PipelineKey) -> String {
    let g = gpu::SHADE_GROUP_SIZE;
    format!("{} (visibility-buffer shading, compute, {g}x{g} groups)", key.describe_forward())
}
