//! The display pass (glsl/include/display.glsl): a compute shader turns the frame's linear
//! colour into exactly what is written, the PNG's RGBA8 (bit for bit what
//! `output::display_rgba8` computes on the CPU) and the EXR's f32, straight into
//! host-visible buffers, so a frame is read back already converted. It keeps `SLOTS`
//! sets of output buffers so that a frame can be drawn into one while another is read.

use super::graph::{Frame, Use};
use super::{Error, Result};
use crate::output::ColorMode;
use crate::vk::{Access, Buffer, ColorFormat, Readback, ComputePipeline, DescriptorPool, DescriptorSetLayout, Device, Image, LayoutBinding, PipelineLayout, ShaderModule, SpecConstants};
use ash::vk as raw;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// display.glsl's set 0.
pub const BINDING_FRAME: u32 = 0;
pub const BINDING_RGBA8: u32 = 1;
pub const BINDING_LINEAR: u32 = 2;
pub const BINDING_STEPS: u32 = 3;

/// display.glsl's DISPLAY_PIXELS_PER_INVOCATION and workgroup width.
const PIXELS_PER_INVOCATION: u64 = 4;
const GROUP_WIDTH: u64 = 64;
/// The most workgroups a dispatch may have along x (the least maxComputeWorkGroupCount
/// Vulkan allows is 65535); the groups wrap into rows of this many.
const GROUPS_PER_ROW: u64 = 1024;

/// The dispatch covering `width` x `height` pixels, four an invocation, 64 invocations a
/// group, in rows of GROUPS_PER_ROW groups.
fn dispatch_size(width: u32, height: u32) -> (u32, u32) {
    let groups = (width as u64 * height as u64).div_ceil(PIXELS_PER_INVOCATION * GROUP_WIDTH);
    (groups.min(GROUPS_PER_ROW) as u32, groups.div_ceil(GROUPS_PER_ROW) as u32)
}

/// display.glsl's DISPLAY_* flags.
const FLAG_WRITE_RGBA8: u32 = 1;
const FLAG_WRITE_LINEAR: u32 = 2;
const FLAG_ALPHA_COVERAGE: u32 = 4;
const FLAG_LINEAR_HALF: u32 = 8;

/// display.glsl's push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DisplayPc {
    pub width: u32,
    pub height: u32,
    pub color_mode: u32,
    pub flags: u32,
    pub start_compression: f32,
    pub desaturation: f32,
    pub toe_end: f32,
    pub toe_scale: f32,
    pub max_offset: f32,
    pub bucket_low_bits: u32,
    pub bucket_shift: u32,
    pub first_step: f32,
    pub last_step: f32,
}

/// The alpha the RGBA8 image carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Alpha {
    /// 255 everywhere (`output::display_rgba8`, the `render` PNG).
    Opaque,
    /// 255 where the frame's alpha is above 0, else 0 (batch's PNGs and goldens).
    Coverage,
}

/// What the pass writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Outputs {
    /// The PNG's RGBA8, with this alpha.
    pub rgba8: Option<Alpha>,
    /// The linear RGBA (EXR, metrics).
    pub linear: bool,
    /// The linear RGBA as f16, rounded to nearest even (`--exr-half`), instead of f32.
    pub half: bool,
}

impl Outputs {
    /// Bytes per pixel of the linear output.
    fn linear_bytes(&self) -> u64 {
        if self.half {
            8
        } else {
            16
        }
    }
}

/// One frame's output buffers and the set that points at them.
struct Slot {
    set: raw::DescriptorSet,
    /// Shared with whoever reads the frame (`DisplayPass::output`) until they are done.
    out: Arc<SlotOutput>,
    /// What the shader's linear binding points at when the linear output is a copy: the
    /// shader never writes it, but synchronization validation counts every writable
    /// binding as written, which must not be the copy's destination.
    stand_in: Option<Buffer>,
}

/// One slot's output buffers and how to read them: a frame that another thread can turn
/// into a `Readback` while the GPU draws the next one into another slot.
pub struct SlotOutput {
    rgba8: Buffer,
    linear: Buffer,
    width: u32,
    height: u32,
    outputs: Outputs,
    host_rgba8: bool,
    format: ColorFormat,
    color: ColorMode,
}

impl SlotOutput {
    fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The frame as `Offscreen::draw` returns it (after the submission that wrote it
    /// completed): the RGBA8 and the linear output that were asked for.
    pub fn read(&self) -> Result<Readback> {
        Ok(Readback { width: self.width, height: self.height, rgba: self.read_linear()?.unwrap_or_default(), display: self.read_rgba8()?, half: self.read_linear_half()? })
    }

    /// The RGBA8 image.
    fn read_rgba8(&self) -> Result<Option<Vec<u8>>> {
        let Some(alpha) = self.outputs.rgba8 else { return Ok(None) };
        if self.host_rgba8 {
            let n = self.pixels() * self.format.texel_bytes() as usize;
            let bytes = self.linear.mapped()?;
            let texels = bytes.get(..n).ok_or_else(|| Error::Unsupported("display buffer smaller than the frame".into()))?;
            let half = self.format == ColorFormat::Rgba16f;
            return Ok(Some(crate::output::display_rgba8_texels(texels, half, self.width, self.height, self.color, alpha == Alpha::Coverage)));
        }
        let n = self.pixels() * 4;
        let bytes = self.rgba8.mapped()?;
        Ok(Some(bytes.get(..n).ok_or_else(|| Error::Unsupported("display buffer smaller than the frame".into()))?.to_vec()))
    }

    /// The linear RGBA as f16 bits (`Outputs::half`).
    fn read_linear_half(&self) -> Result<Option<Vec<u16>>> {
        if !(self.outputs.linear && self.outputs.half) {
            return Ok(None);
        }
        let n = self.pixels() * 8;
        let bytes = self.linear.mapped()?;
        let bytes = bytes.get(..n).ok_or_else(|| Error::Unsupported("linear buffer smaller than the frame".into()))?;
        Ok(Some(match bytemuck::try_cast_slice::<u8, u16>(bytes) {
            Ok(v) => v.to_vec(),
            Err(_) => bytes.chunks_exact(2).map(|c| u16::from_ne_bytes([c[0], c[1]])).collect(),
        }))
    }

    /// The linear RGBA (f32).
    fn read_linear(&self) -> Result<Option<Vec<f32>>> {
        if !self.outputs.linear || self.outputs.half {
            return Ok(None);
        }
        let n = self.pixels() * 16;
        let bytes = self.linear.mapped()?;
        let bytes = bytes.get(..n).ok_or_else(|| Error::Unsupported("linear buffer smaller than the frame".into()))?;
        Ok(Some(match bytemuck::try_cast_slice::<u8, f32>(bytes) {
            Ok(v) => v.to_vec(),
            Err(_) => bytes.chunks_exact(4).map(|c| f32::from_ne_bytes([c[0], c[1], c[2], c[3]])).collect(),
        }))
    }
}

/// The display shader's layouts and its pipeline for one frame format, colour mode and
/// set of outputs: a renderer keeps them (`DisplayPipelines`), so a batch's scenarios
/// build each once (on lavapipe a compute pipeline is an LLVM compile: 4 % of a batch of
/// the 14 conformance models when every scenario built its own).
pub struct DisplayPipeline {
    set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    /// None when the shader has nothing to do (the RGBA8 made on the host, the linear
    /// output a copy): a driver that compiles at pipeline creation is spared it.
    pipeline: Option<ComputePipeline>,
}

/// Display pipelines by (frame format, colour mode id, the shader's flags).
pub type DisplayPipelines = std::sync::Mutex<std::collections::HashMap<(ColorFormat, u32, u32), Arc<DisplayPipeline>>>;

pub struct DisplayPass {
    pipeline: Arc<DisplayPipeline>,
    _pool: DescriptorPool,
    _steps: Buffer,
    slots: Vec<Slot>,
    pc: DisplayPc,
    /// The linear output is the frame's own texels (f32 from an RGBA32F frame, f16 from an
    /// RGBA16F one): a copy, which on a CPU driver costs a memcpy where a shader costs tens
    /// of milliseconds, rather than the shader's conversion.
    linear_by_copy: bool,
    /// The RGBA8 is made on the host from the copied texels (`Convert::Host`).
    host_rgba8: bool,
}

/// Where the PNG's RGBA8 is made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Convert {
    /// By the compute pass on a GPU; on a CPU driver (lavapipe) by the host from the
    /// copied frame when the linear output allows (none asked for, or the frame's own
    /// texels): there the "GPU" is the same cores, and a compute pass, which runs both
    /// sides of every branch for a whole SIMD group, cost 3.7 ms at 512x512 where the host
    /// conversion cost about 1 ms (suzanne.glb, linear colour).
    Auto,
    /// Always the compute pass.
    Gpu,
    /// The host, from the copied frame (where the linear output allows; else the pass).
    Host,
}

/// Bytes a pixel costs in host memory for `outputs`.
pub fn host_bytes_per_pixel(outputs: Outputs) -> u64 {
    outputs.rgba8.map_or(0, |_| 4) + if outputs.linear { outputs.linear_bytes() } else { 0 }
}

impl DisplayPipeline {
    fn new(device: &Arc<Device>, format: ColorFormat, color: ColorMode, flags: u32) -> Result<DisplayPipeline> {
        let name = match format {
            ColorFormat::Rgba16f => "display_rgba16f.comp",
            ColorFormat::Rgba32f => "display_rgba32f.comp",
        };
        let cs = raw::ShaderStageFlags::COMPUTE;
        let sb = raw::DescriptorType::STORAGE_BUFFER;
        let set_layout = DescriptorSetLayout::new(
            device,
            &[
                LayoutBinding { binding: BINDING_FRAME, ty: raw::DescriptorType::STORAGE_IMAGE, stages: cs },
                LayoutBinding { binding: BINDING_RGBA8, ty: sb, stages: cs },
                LayoutBinding { binding: BINDING_LINEAR, ty: sb, stages: cs },
                LayoutBinding { binding: BINDING_STEPS, ty: sb, stages: cs },
            ],
        )?;
        let layout = PipelineLayout::new(device, &[&set_layout], std::mem::size_of::<DisplayPc>() as u32, cs)?;
        // display.glsl's DISPLAY_COLOR_MODE (constant_id 0) and DISPLAY_FLAGS (1).
        let pipeline = match flags {
            0 => None,
            _ => {
                let spv = crate::shaders::get(name).ok_or_else(|| Error::MissingShader(name.into()))?;
                let module = ShaderModule::new(device, name, spv)?;
                Some(ComputePipeline::new(device, &module, &SpecConstants(vec![(0, super::present::color_mode_id(color)), (1, flags)]), &layout)?)
            }
        };
        Ok(DisplayPipeline { set_layout, layout, pipeline })
    }
}

impl DisplayPass {
    /// The pass over `frame` (a single-sample colour image of `format` with storage usage),
    /// with `slots` sets of output buffers.
    /// `shared`: the renderer's display pipelines, taken from and added to.
    pub fn new(device: &Arc<Device>, frame: &Image, format: ColorFormat, color: ColorMode, outputs: Outputs, slots: usize, shared: Option<&DisplayPipelines>) -> Result<DisplayPass> {
        DisplayPass::with_convert(device, frame, format, color, outputs, slots, Convert::Auto, shared)
    }

    /// `new`, with the RGBA8 made where `convert` says.
    #[allow(clippy::too_many_arguments)] // the pass's whole description
    pub fn with_convert(device: &Arc<Device>, frame: &Image, format: ColorFormat, color: ColorMode, outputs: Outputs, slots: usize, convert: Convert, shared: Option<&DisplayPipelines>) -> Result<DisplayPass> {
        if !frame.desc.usage.contains(raw::ImageUsageFlags::STORAGE) || frame.desc.samples != 1 {
            return Err(Error::Unsupported("the display pass needs a single-sample colour image with storage usage".into()));
        }
        let sb = raw::DescriptorType::STORAGE_BUFFER;
        // Linear colour's step table, by bucket: the count below the bucket and the next
        // step's bits (book colour quantizes by its formula and never reads it).
        // Made once a process (output::linear_step_table), not once a pass.
        let (linear_steps, counts) = crate::output::linear_step_table();
        if counts.is_empty() {
            return Err(Error::Unsupported("the display pass's step table: a bucket holds two steps".into()));
        }
        let steps: Vec<[u32; 2]> = counts.iter().map(|&n| [n as u32, linear_steps[(n as usize + 1).min(255)].to_bits()]).collect();
        let steps = Buffer::with_data(device, "display steps", raw::BufferUsageFlags::STORAGE_BUFFER, bytemuck::cast_slice(&steps))?;
        let slots = slots.max(1);
        let texels_copied = (format == ColorFormat::Rgba16f) == outputs.half;
        let host_rgba8 = outputs.rgba8.is_some()
            && (!outputs.linear || texels_copied)
            && match convert {
                Convert::Auto => device.info.kind == "CPU",
                Convert::Gpu => false,
                Convert::Host => true,
            };
        // The host conversion reads the frame's texels from the linear buffer.
        let linear_by_copy = (outputs.linear && texels_copied) || host_rgba8;
        let linear_by_shader = outputs.linear && !linear_by_copy;
        let flags = outputs.rgba8.filter(|_| !host_rgba8).map_or(0, |a| FLAG_WRITE_RGBA8 | if a == Alpha::Coverage { FLAG_ALPHA_COVERAGE } else { 0 }) | if linear_by_shader { FLAG_WRITE_LINEAR } else { 0 }
            | if linear_by_shader && outputs.half { FLAG_LINEAR_HALF } else { 0 };
        let key = (format, super::present::color_mode_id(color), flags);
        let kept = shared.and_then(|m| m.lock().unwrap_or_else(|p| p.into_inner()).get(&key).cloned());
        let bundle = match kept {
            Some(b) => b,
            None => {
                let b = Arc::new(DisplayPipeline::new(device, format, color, flags)?);
                if let Some(m) = shared {
                    m.lock().unwrap_or_else(|p| p.into_inner()).insert(key, b.clone());
                }
                b
            }
        };
        let pool = DescriptorPool::new(device, slots as u32, 3 * slots as u32)?;
        // Padded to whole invocations (display.glsl stores four pixels at a time).
        let pixels = (frame.desc.width as u64 * frame.desc.height as u64).next_multiple_of(PIXELS_PER_INVOCATION);
        let mut made = Vec::with_capacity(slots);
        for _ in 0..slots {
            let set = pool.allocate(&bundle.set_layout)?;
            // An output not asked for gets a 16-byte stand-in the shader never writes.
            let rgba8 = Buffer::new(device, "display rgba8", outputs.rgba8.map_or(16, |_| pixels * 4), raw::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::GpuToCpu)?;
            let usage = raw::BufferUsageFlags::STORAGE_BUFFER | raw::BufferUsageFlags::TRANSFER_DST;
            let linear_bytes = if host_rgba8 { pixels * format.texel_bytes() } else if outputs.linear { pixels * outputs.linear_bytes() } else { 16 };
            let linear = Buffer::new(device, "display linear", linear_bytes, usage, MemoryLocation::GpuToCpu)?;
            pool.write_storage_image(set, BINDING_FRAME, frame);
            pool.write_buffer(set, BINDING_RGBA8, sb, &rgba8, rgba8.size);
            let stand_in = if linear_by_copy { Some(Buffer::new(device, "display linear stand-in", 16, raw::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::GpuToCpu)?) } else { None };
            let bound = stand_in.as_ref().unwrap_or(&linear);
            pool.write_buffer(set, BINDING_LINEAR, sb, bound, bound.size);
            pool.write_buffer(set, BINDING_STEPS, sb, &steps, steps.size);
            made.push(Slot { set, out: Arc::new(SlotOutput { rgba8, linear, width: frame.desc.width, height: frame.desc.height, outputs, host_rgba8, format, color }), stand_in });
        }
        let pc = DisplayPc {
            width: frame.desc.width,
            height: frame.desc.height,
            color_mode: super::present::color_mode_id(color),
            flags,
            start_compression: crate::output::PBR_NEUTRAL_START_COMPRESSION,
            desaturation: crate::output::PBR_NEUTRAL_DESATURATION,
            toe_end: crate::output::PBR_NEUTRAL_TOE_END,
            toe_scale: crate::output::PBR_NEUTRAL_TOE_SCALE,
            max_offset: crate::output::PBR_NEUTRAL_MAX_OFFSET,
            bucket_low_bits: crate::output::STEP_BUCKET_LOW_BITS,
            bucket_shift: crate::output::STEP_BUCKET_SHIFT,
            first_step: linear_steps[1],
            last_step: linear_steps[255],
        };
        Ok(DisplayPass { pipeline: bundle, _pool: pool, _steps: steps, slots: made, pc, linear_by_copy, host_rgba8 })
    }

    /// Whether the RGBA8 is made on the host (Convert).
    pub fn converts_on_host(&self) -> bool {
        self.host_rgba8
    }

    pub fn slots(&self) -> usize {
        self.slots.len()
    }

    /// Appends the pass that converts `frame` (the image given to `new`) into slot `slot`'s
    /// buffers, made visible to the host.
    pub fn pass<'a>(&'a self, graph: &mut Frame<'a>, frame: &'a Image, slot: usize) {
        let s = &self.slots[slot % self.slots.len()];
        if let Some(pipeline) = self.pipeline.pipeline.as_ref().filter(|_| self.pc.flags != 0) {
            // Synchronization validation counts every writable binding as written: the
            // linear binding is declared written with the RGBA8 (its stand-in, which the
            // host never reads, as a plain write).
            let linear = match &s.stand_in {
                Some(b) => Use::buffer(b, Access::ComputeStorageWrite),
                None => Use::to_host(&s.out.linear, Access::ComputeStorageWrite),
            };
            let uses = vec![Use::keep(frame, Access::ComputeStorageRead), Use::to_host(&s.out.rgba8, Access::ComputeStorageWrite), linear];
            graph.pass("display", uses, move |rec| {
                rec.bind_compute_pipeline(pipeline);
                rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &self.pipeline.layout, 0, s.set, &[]);
                rec.push_constants(&self.pipeline.layout, raw::ShaderStageFlags::COMPUTE, bytemuck::bytes_of(&self.pc));
                let (x, y) = dispatch_size(self.pc.width, self.pc.height);
                rec.dispatch(x, y, 1);
                Ok(())
            });
        }
        if self.linear_by_copy {
            graph.pass("display copy", vec![Use::keep(frame, Access::TransferSrc), Use::to_host(&s.out.linear, Access::TransferDst)], move |rec| {
                rec.copy_image_to_buffer(frame, &s.out.linear);
                Ok(())
            });
        }
    }

    /// Slot `slot`'s RGBA8 image (after the submission that wrote it completed).
    pub fn read_rgba8(&self, slot: usize) -> Result<Option<Vec<u8>>> {
        self.slots[slot % self.slots.len()].out.read_rgba8()
    }

    /// Slot `slot`'s linear RGBA as f16 bits (`Outputs::half`).
    pub fn read_linear_half(&self, slot: usize) -> Result<Option<Vec<u16>>> {
        self.slots[slot % self.slots.len()].out.read_linear_half()
    }

    /// Slot `slot`'s linear RGBA (after the submission that wrote it completed).
    pub fn read_linear(&self, slot: usize) -> Result<Option<Vec<f32>>> {
        self.slots[slot % self.slots.len()].out.read_linear()
    }

    /// Slot `slot`'s outputs, to be read on another thread once the submission that wrote
    /// them completed. Before the slot is drawn into again, `wait_unshared` waits until
    /// every such reader has let go of them.
    pub fn output(&self, slot: usize) -> Arc<SlotOutput> {
        self.slots[slot % self.slots.len()].out.clone()
    }

    /// Waits until nothing but this pass holds slot `slot`'s outputs (their readers are
    /// done), so that the GPU may write them again.
    pub fn wait_unshared(&mut self, slot: usize) {
        let n = self.slots.len();
        // Arc::get_mut succeeds only when the count is 1, with the ordering that makes the
        // readers' last accesses happen before the next write.
        while Arc::get_mut(&mut self.slots[slot % n].out).is_none() {
            std::thread::sleep(std::time::Duration::from_micros(100));
        }
    }
}
