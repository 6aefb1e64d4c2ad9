//! The shadow maps rasterized by compute shaders instead of the rasterizer
//! (`--shadow-raster compute`). An NVIDIA H100 or H200 has the graphics units of a small
//! GPU beside 132 compute SMs (two of its TPCs can run graphics work): there the shadow
//! pass of the default scene took 5.1 ms of a 8.8 ms frame while the GTAO compute pass
//! over every pixel took 0.11 ms (docs/performance.md, session 16). The casters'
//! triangles are rasterized by glsl/shadow_raster.comp (one invocation per triangle of
//! every layer's casters, the small ones written there) and glsl/shadow_tiles.comp (the
//! large ones, a workgroup per 64x64-texel tile) into a buffer of depths by atomicMin,
//! which is then copied into the depth array the shading samples; casters cut out by
//! their alpha (MASK, BLEND) are drawn into it afterwards by the rasterizer, as before.
//! What the rasterizer's rules decide (coverage, culling, clipping, depth bias) the
//! shaders decide the same way (glsl/include/shadow_raster.glsl); tests/shadows.rs
//! compares the two maps texel by texel.

use super::{CasterKey, ShadowMaps, SHADOW_DEPTH_BIAS, UNUSED_LAYER_DEPTH};
use crate::render::{graph, FrameInputs, Result, Use};
use crate::vk::{self, Buffer, Device, PipelineLayout};
use ash::vk as raw;
use bytemuck::{Pod, Zeroable};
use glam::Mat4;
use gpu_allocator::MemoryLocation;
use std::sync::{Arc, Mutex};

/// How the casters get into the maps (`--shadow-raster`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ShadowRaster {
    /// The rasterizer on a CPU driver (lavapipe's is its fastest path), compute shaders on
    /// a GPU (measured on the only GPU these machines lend, an NVIDIA H200: see the
    /// module's documentation).
    #[default]
    Auto,
    /// The rasterizer (a depth-only graphics pass per layer).
    #[value(name = "hw")]
    Hardware,
    /// Compute shaders (this module).
    Compute,
}

impl ShadowRaster {
    /// Whether maps on a device of `kind` (DeviceInfo::kind) are rasterized by compute.
    pub fn compute_on(self, kind: &str) -> bool {
        match self {
            ShadowRaster::Auto => kind != "CPU",
            ShadowRaster::Hardware => false,
            ShadowRaster::Compute => true,
        }
    }
}

/// shadow_raster.comp's local_size_x.
const RASTER_GROUP_SIZE: u32 = 64;
/// shadow_raster.comp's dispatch is this many workgroups wide (and as many rows as it
/// takes): within every device's maxComputeWorkGroupCount[0] (at least 65535).
const RASTER_ROW_GROUPS: u32 = 32768;
/// Workgroups of shadow_tiles.comp, which stride over the tile list: enough to fill a
/// GPU of 132 SMs several times over; on a CPU driver those past the list's end return
/// at once.
const TILE_GROUPS: u32 = 2048;
/// Large triangles the list holds per frame (shadow_raster.glsl TRI_CAPACITY), and their
/// tiles (ITEM_CAPACITY): the default scene's 12 layers use 24 triangles and 8,000
/// tiles. A triangle that finds no room is rasterized by its own invocation (slowly,
/// but drawn).
const TRI_CAPACITY: u32 = 65536;
const ITEM_CAPACITY: u32 = 1 << 20;
/// shadow_raster.glsl's list records: ShadowBigTri (three vec4) and an item (uvec2).
const TRI_BYTES: u64 = 48;
const ITEM_BYTES: u64 = 8;
/// ShadowDraw.flags (shadow_raster.comp DRAW_*).
const DRAW_DOUBLE_SIDED: u32 = 1;
const DRAW_MIRRORED: u32 = 2;

/// One caster into one layer (shadow_raster.comp ShadowDraw, std430).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ShadowDraw {
    pub model_to_clip: [[f32; 4]; 4],
    pub vertices: u64,
    pub indices: u64,
    pub first_index: u32,
    pub triangle_count: u32,
    pub first_group: u32,
    pub layer_flags: u32,
}

/// shadow_raster.comp's push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct RasterPc {
    draws: u64,
    depths: u64,
    tris: u64,
    items: u64,
    counts: u64,
    draw_count: u32,
    size: u32,
}

/// shadow_tiles.comp's push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct TilesPc {
    depths: u64,
    tris: u64,
    items: u64,
    counts: u64,
    size: u32,
    pad: u32,
}

/// The two compute pipelines (push constants only: every buffer is a device address).
pub struct RasterPipelines {
    raster_layout: PipelineLayout,
    raster: vk::ComputePipeline,
    tiles_layout: PipelineLayout,
    tiles: vk::ComputePipeline,
}

impl RasterPipelines {
    pub fn new(device: &Arc<Device>) -> Result<RasterPipelines> {
        let spec = vk::SpecConstants(vec![(0, SHADOW_DEPTH_BIAS.0.to_bits()), (1, SHADOW_DEPTH_BIAS.1.to_bits()), (2, TRI_CAPACITY), (3, ITEM_CAPACITY)]);
        let raster_layout = PipelineLayout::new(device, &[], std::mem::size_of::<RasterPc>() as u32, raw::ShaderStageFlags::COMPUTE)?;
        let raster = vk::ComputePipeline::new(device, &crate::render::renderer::shader(device, "shadow_raster.comp")?, &spec, &raster_layout)?;
        let tiles_layout = PipelineLayout::new(device, &[], std::mem::size_of::<TilesPc>() as u32, raw::ShaderStageFlags::COMPUTE)?;
        let tiles = vk::ComputePipeline::new(device, &crate::render::renderer::shader(device, "shadow_tiles.comp")?, &spec, &tiles_layout)?;
        Ok(RasterPipelines { raster_layout, raster, tiles_layout, tiles })
    }
}

impl crate::render::renderer::Renderer {
    /// The compute rasterizer's pipelines, made on first use.
    fn raster_pipelines(&self) -> Result<&RasterPipelines> {
        if let Some(p) = self.shadow_raster.get() {
            return Ok(p);
        }
        let made = RasterPipelines::new(&self.device)?;
        Ok(self.shadow_raster.get_or_init(|| made))
    }
}

/// What a frame's maps need to be rasterized by compute: the depths (one u32 per texel
/// of every layer), the large triangles' lists and their counts, and the draw table
/// (host-visible, rewritten as each frame is recorded).
pub struct ComputeMaps {
    depths: Buffer,
    tris: Buffer,
    items: Buffer,
    counts: Buffer,
    draws: Mutex<Option<Buffer>>,
}

impl ComputeMaps {
    pub fn new(device: &Arc<Device>, size: u32, layers: u32) -> Result<ComputeMaps> {
        let usage = raw::BufferUsageFlags::STORAGE_BUFFER | raw::BufferUsageFlags::SHADER_DEVICE_ADDRESS | raw::BufferUsageFlags::TRANSFER_DST | raw::BufferUsageFlags::TRANSFER_SRC;
        let texels = size as u64 * size as u64 * layers.max(1) as u64;
        Ok(ComputeMaps {
            depths: Buffer::new(device, "Shadow depths", texels * 4, usage, MemoryLocation::GpuOnly)?,
            tris: Buffer::new(device, "Shadow large triangles", TRI_CAPACITY as u64 * TRI_BYTES, usage, MemoryLocation::GpuOnly)?,
            items: Buffer::new(device, "Shadow tiles", ITEM_CAPACITY as u64 * ITEM_BYTES, usage, MemoryLocation::GpuOnly)?,
            counts: Buffer::new(device, "Shadow list counts", 16, usage, MemoryLocation::GpuOnly)?,
            draws: Mutex::new(None),
        })
    }

    /// The depths (one u32 per texel of every layer).
    pub fn depths(&self) -> &Buffer {
        &self.depths
    }

    /// Device bytes (for --stats).
    pub fn bytes(&self) -> u64 {
        self.depths.size + self.tris.size + self.items.size + self.counts.size
    }
}

/// The draw table of the frame: every caster `order` lists (all opaque: the cut-out ones
/// are the rasterizer's) into every used layer it may darken, with the level of detail
/// the graphics pass would draw. Returns the draws and the workgroups they take.
fn draws(inp: &FrameInputs, maps: &ShadowMaps, order: &[usize]) -> (Vec<ShadowDraw>, u32) {
    let frame = &inp.frame.data;
    let mut out = Vec::new();
    let mut groups = 0u32;
    // Each caster's culling and winding, once (not once per layer).
    let keys: Vec<CasterKey> = order.iter().map(|&i| CasterKey::of(inp.scene, &inp.scene.instances[i])).collect();
    for (layer, (l, reach)) in maps.layers.iter().enumerate().take(maps.plan.layers as usize) {
        if l.params[1] == UNUSED_LAYER_DEPTH {
            continue;
        }
        let world_to_clip = Mat4::from_cols_array_2d(&l.world_to_clip);
        for (&i, &key) in order.iter().zip(&keys) {
            let inst = &inp.scene.instances[i];
            if let Some(b) = frame.instance_bounds.get(i).copied().flatten() {
                if !super::box_reaches(l, reach, b) {
                    continue;
                }
            }
            let Some(mesh) = inp.res.meshes.get(inst.mesh) else { continue };
            let (indices, first_index, count) = super::caster_indices(mesh, Some(l), inst, key);
            let triangles = count / 3;
            if triangles == 0 {
                continue;
            }
            let flags = if key.double_sided { DRAW_DOUBLE_SIDED } else { 0 } | if key.mirrored { DRAW_MIRRORED } else { 0 };
            out.push(ShadowDraw {
                model_to_clip: (world_to_clip * inst.model_to_world).to_cols_array_2d(),
                vertices: mesh.vertices.device_address(),
                indices: indices.device_address(),
                first_index,
                triangle_count: triangles,
                first_group: groups,
                layer_flags: layer as u32 | flags << 8,
            });
            groups += triangles.div_ceil(RASTER_GROUP_SIZE);
        }
    }
    (out, groups)
}

/// Appends the passes that rasterize the opaque casters `order` into `maps` by compute:
/// the depths cleared to 1, the triangles, the large ones' tiles, and, unless the
/// shading reads the depths where they are (ShadowMaps::in_buffer), the copy of the used
/// layers into the depth array (whose other layers no shading reads).
pub fn passes<'a>(g: &mut graph::Frame<'a>, inp: FrameInputs<'a>, maps: &'a ShadowMaps, cm: &'a ComputeMaps, order: &[usize]) {
    let size = maps.image.desc.width;
    let layer_bytes = size as u64 * size as u64 * 4;
    let used: Vec<u32> = (0..maps.plan.layers).filter(|&k| maps.layers.get(k as usize).is_some_and(|(l, _)| l.params[1] != UNUSED_LAYER_DEPTH)).collect();
    let (table, groups) = draws(&inp, maps, order);
    let used_clear = used.clone();
    g.pass("shadows clear", vec![Use::buffer(&cm.depths, vk::Access::TransferDst), Use::buffer(&cm.counts, vk::Access::TransferDst)], move |rec| {
        // Depth 1.0's bits: the far end of every layer.
        for &k in &used_clear {
            rec.fill_buffer_range(&cm.depths, k as u64 * layer_bytes, layer_bytes, 1.0f32.to_bits());
        }
        rec.fill_buffer(&cm.counts, cm.counts.size, 0);
        Ok(())
    });
    let renderer = inp.renderer;
    let device = &inp.renderer.device;
    let mut uses = vec![
        Use::buffer(&cm.depths, vk::Access::ComputeStorageReadWrite),
        Use::buffer(&cm.counts, vk::Access::ComputeStorageReadWrite),
        Use::buffer(&cm.tris, vk::Access::ComputeStorageWrite),
        Use::buffer(&cm.items, vk::Access::ComputeStorageWrite),
    ];
    uses.extend(inp.posed(vk::Access::ComputeStorageRead));
    let draw_count = table.len() as u32;
    g.pass("shadows raster", uses, move |rec| {
        if draw_count == 0 {
            return Ok(());
        }
        // The draw table, host-written as the frame is recorded (the GPU is done with
        // this frame's resources then), grown to fit; read by its device address.
        let bytes: &[u8] = bytemuck::cast_slice(&table);
        let mut slot = cm.draws.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if slot.as_ref().is_none_or(|b| (b.size as usize) < bytes.len()) {
            let usage = raw::BufferUsageFlags::STORAGE_BUFFER | raw::BufferUsageFlags::SHADER_DEVICE_ADDRESS;
            *slot = Some(Buffer::new(device, "Shadow draw table", bytes.len().next_power_of_two() as u64, usage, MemoryLocation::CpuToGpu)?);
        }
        let Some(draws) = slot.as_mut() else { return Ok(()) };
        draws.write(0, bytes)?;
        let pipelines = renderer.raster_pipelines()?;
        rec.bind_compute_pipeline(&pipelines.raster);
        let pc = RasterPc {
            draws: draws.device_address(),
            depths: cm.depths.device_address(),
            tris: cm.tris.device_address(),
            items: cm.items.device_address(),
            counts: cm.counts.device_address(),
            draw_count,
            size,
        };
        rec.push_constants(&pipelines.raster_layout, raw::ShaderStageFlags::COMPUTE, bytemuck::bytes_of(&pc));
        rec.dispatch(groups.min(RASTER_ROW_GROUPS), groups.div_ceil(RASTER_ROW_GROUPS), 1);
        Ok(())
    });
    let uses = vec![
        Use::buffer(&cm.depths, vk::Access::ComputeStorageReadWrite),
        Use::buffer(&cm.counts, vk::Access::ComputeStorageRead),
        Use::buffer(&cm.tris, vk::Access::ComputeStorageRead),
        Use::buffer(&cm.items, vk::Access::ComputeStorageRead),
    ];
    g.pass("shadows tiles", uses, move |rec| {
        if draw_count == 0 {
            return Ok(());
        }
        let pipelines = renderer.raster_pipelines()?;
        rec.bind_compute_pipeline(&pipelines.tiles);
        let pc = TilesPc { depths: cm.depths.device_address(), tris: cm.tris.device_address(), items: cm.items.device_address(), counts: cm.counts.device_address(), size, pad: 0 };
        rec.push_constants(&pipelines.tiles_layout, raw::ShaderStageFlags::COMPUTE, bytemuck::bytes_of(&pc));
        rec.dispatch(TILE_GROUPS, 1, 1);
        Ok(())
    });
    if maps.in_buffer {
        return;
    }
    g.pass("shadows copy", vec![Use::buffer(&cm.depths, vk::Access::TransferSrc), Use::overwrite(&maps.image, vk::Access::TransferDst)], move |rec| {
        rec.copy_buffer_to_depth_layers(&cm.depths, &maps.image, &used.iter().map(|&k| (k as u64 * layer_bytes, k)).collect::<Vec<_>>());
        Ok(())
    });
}
