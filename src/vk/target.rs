//! The offscreen render target: an HDR colour image, a depth image, and a host buffer
//! that the colour image is copied into for readback.

use super::{Buffer, Device, Error, Image, ImageDesc, Result};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::{Arc, OnceLock};

/// Colour target precision. RGBA16F is what a display path needs; RGBA32F keeps the
/// fragment shader's fp32 value exactly, which error measurements (EXR) require.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorFormat {
    Rgba16f,
    Rgba32f,
}

impl ColorFormat {
    pub fn vk(self) -> vk::Format {
        match self {
            ColorFormat::Rgba16f => vk::Format::R16G16B16A16_SFLOAT,
            ColorFormat::Rgba32f => vk::Format::R32G32B32A32_SFLOAT,
        }
    }
    pub fn texel_bytes(self) -> u64 {
        match self {
            ColorFormat::Rgba16f => 8,
            ColorFormat::Rgba32f => 16,
        }
    }
}

pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// What writes the colour image: the forward pass's colour attachment (or its MSAA
/// resolve), or a compute shader through a storage image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorWriter {
    Attachment,
    Compute,
}

pub struct OffscreenTarget {
    /// The single-sample colour image that is read back (the resolve target under MSAA).
    pub color: Image,
    /// Under MSAA: the multisampled colour image drawn into (`depth` then has as many samples).
    pub color_ms: Option<Image>,
    pub depth: Image,
    /// The host-visible buffer the colour image is copied into, made at the first copy:
    /// frames read through the display pass (render/display.rs) never need it (66 MB at
    /// 3840x2160 in f16).
    readback: OnceLock<Buffer>,
    device: Arc<Device>,
    pub format: ColorFormat,
    pub writer: ColorWriter,
}

/// A frame read back to host memory: linear RGBA, f32, rows top to bottom.
#[derive(Clone, Debug)]
pub struct Readback {
    pub width: u32,
    pub height: u32,
    /// Linear RGBA, f32 (empty when the frame was drawn for its RGBA8 alone).
    pub rgba: Vec<f32>,
    /// The RGBA8 image the PNG holds, when the GPU's display pass made it
    /// (render/display.rs); None: convert `rgba` with `output::display_rgba8`.
    pub display: Option<Vec<u8>>,
    /// The linear RGBA as f16 bits, when the display pass wrote them (`--exr-half`);
    /// `rgba` is then empty.
    pub half: Option<Vec<u16>>,
}

impl OffscreenTarget {
    pub fn new(device: &Arc<Device>, width: u32, height: u32, format: ColorFormat) -> Result<OffscreenTarget> {
        OffscreenTarget::with_samples(device, width, height, format, 1)
    }

    /// A target rendered with `samples` samples per pixel (1: no MSAA), resolved by
    /// averaging into the single-sample colour image at the end of the pass.
    pub fn with_samples(device: &Arc<Device>, width: u32, height: u32, format: ColorFormat, samples: u32) -> Result<OffscreenTarget> {
        check_size(device, width, height)?;
        if !device.info.supports_samples(samples) {
            return Err(Error::Other(format!(
                "{samples} samples per pixel: device '{}' supports {:?} for colour and depth attachments together",
                device.info.name,
                device.info.sample_counts()
            )));
        }
        let color = Image::new(device, "colour target", ImageDesc::color_target(width, height, format.vk()))?;
        let color_ms = match samples {
            1 => None,
            n => Some(Image::new(device, "multisampled colour target", ImageDesc::color_target_ms(width, height, format.vk(), n))?),
        };
        let depth = Image::new(device, "depth target", ImageDesc::depth_target_ms(width, height, DEPTH_FORMAT, samples))?;
        Ok(OffscreenTarget { color, color_ms, depth, readback: OnceLock::new(), device: device.clone(), format, writer: ColorWriter::Attachment })
    }

    /// A single-sample target whose colour image a compute shader writes (a storage image,
    /// not an attachment); the depth image serves the pass that feeds that shader.
    pub fn for_compute(device: &Arc<Device>, width: u32, height: u32, format: ColorFormat) -> Result<OffscreenTarget> {
        check_size(device, width, height)?;
        let color = Image::new(device, "colour target (storage)", ImageDesc::storage_target(width, height, format.vk()))?;
        // Sampled: the occlusion (render/ao.rs) reads the geometry pass's depth.
        let depth = Image::new(device, "depth target", ImageDesc::sampled_depth_target(width, height, DEPTH_FORMAT))?;
        Ok(OffscreenTarget { color, color_ms: None, depth, readback: OnceLock::new(), device: device.clone(), format, writer: ColorWriter::Compute })
    }

    /// Samples per pixel of the pass.
    pub fn samples(&self) -> u32 {
        self.depth.desc.samples
    }

    pub fn width(&self) -> u32 {
        self.color.desc.width
    }

    pub fn height(&self) -> u32 {
        self.color.desc.height
    }

    /// The host-visible buffer the colour image is copied into (made on first use): the
    /// readback pass (render::readback_pass) declares it and records the copy.
    pub fn readback_buffer(&self) -> Result<&Buffer> {
        if self.readback.get().is_none() {
            let buffer = readback_buffer(&self.device, self.width(), self.height(), self.format)?;
            // Only this thread records into the target, so the cell is still empty.
            let _ = self.readback.set(buffer);
        }
        self.readback.get().ok_or_else(|| Error::Other("the readback buffer could not be kept".into()))
    }

    /// Bytes of the readback buffer, once a copy made it (0 before).
    pub fn readback_bytes(&self) -> u64 {
        self.readback.get().map_or(0, |b| b.size)
    }

    /// Converts the readback buffer's contents (after the copy's submission completed).
    pub fn read(&self) -> Result<Readback> {
        let bytes = self.readback.get().ok_or_else(|| Error::Other("the frame was not copied to the host before it was read".into()))?.mapped()?;
        let rgba = match self.format {
            ColorFormat::Rgba32f => bytes.chunks_exact(4).map(|c| f32::from_ne_bytes([c[0], c[1], c[2], c[3]])).collect(),
            ColorFormat::Rgba16f => f16_to_f32(bytes),
        };
        Ok(Readback { width: self.width(), height: self.height(), rgba, display: None, half: None })
    }
}

fn check_size(device: &Device, width: u32, height: u32) -> Result<()> {
    let max = device.info.max_image_dimension_2d;
    if width == 0 || height == 0 || width > max || height > max {
        return Err(Error::Other(format!("frame size {width}x{height} is outside 1..={max} that device '{}' allows", device.info.name)));
    }
    Ok(())
}

/// The host-visible buffer a `width`×`height` frame of `format` is copied into.
fn readback_buffer(device: &Arc<Device>, width: u32, height: u32, format: ColorFormat) -> Result<Buffer> {
    let bytes = width as u64 * height as u64 * format.texel_bytes();
    Buffer::new(device, "readback", bytes, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)
}

/// Converts f16 bits to f32 (as `f16_to_f32`).
pub fn f16_bits_to_f32(bits: &[u16]) -> Vec<f32> {
    use half::slice::{HalfBitsSliceExt, HalfFloatSliceExt};
    let mut out = vec![0f32; bits.len()];
    bits.reinterpret_cast::<half::f16>().convert_to_f32_slice(&mut out);
    out
}

/// Converts native-endian f16 bytes to f32. Through `half`'s slice conversion, which
/// uses F16C where the CPU has it: per value, the conversion cost a 512×512 frame about
/// 1.8 ms on lavapipe's host, a quarter of the whole frame (`kagami bench`).
fn f16_to_f32(bytes: &[u8]) -> Vec<f32> {
    use half::slice::{HalfBitsSliceExt, HalfFloatSliceExt};
    match bytemuck::try_cast_slice::<u8, u16>(bytes) {
        Ok(bits) => {
            let mut out = vec![0f32; bits.len()];
            bits.reinterpret_cast::<half::f16>().convert_to_f32_slice(&mut out);
            out
        }
        // Mapped memory is aligned; this only guards against a driver that maps oddly.
        Err(_) => bytes.chunks_exact(2).map(|c| half::f16::from_ne_bytes([c[0], c[1]]).to_f32()).collect(),
    }
}
