//! KHR_materials_transmission in the forward pass. Transmissive surfaces draw after the
//! opaque ones, sorted back to front with the blended ones (`forward::draw_order`): the
//! forward pass is cut in two, and between its halves the opaque frame (resolved under
//! MSAA) is copied into `ScreenCopy`, an RGBA16F image with a full mip chain (each level
//! a linear blit of the one above, a 2x2 box for even sizes). glsl/include/
//! transmission.glsl reads it at the refracted ray's exit, at the mip of the
//! transmission's roughness (the Khronos sample renderer's scheme), and the prefiltered
//! environment where the copy holds nothing. The copy keeps coverage in alpha (the
//! background pass runs last), so what a transmissive surface sees of the sky is the
//! environment along its own refracted ray. A frame with nothing transmissive keeps the
//! one forward pass and binds a one-texel stand-in.
//!
//! What lies behind a transmissive surface is the opaque frame only: another
//! transmissive or a blended surface behind it does not show through it (one copy per
//! frame, as in the Khronos renderer). The compute paths (visibility buffer, G-buffer)
//! draw transmissive surfaces opaque, with a warning (`warn_compute`).

use super::{graph, RenderPath, Result, Use};
use crate::scene::Scene;
use crate::vk::{Access, Device, Image, ImageDesc, Sampler, SamplerDesc};
use ash::vk as raw;
use std::sync::Arc;

/// The copy's format: what the frame holds is HDR radiance, premultiplied by coverage;
/// half floats hold it to 65504 (the forward pass clamps RGBA16F targets there too).
pub const SCREEN_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;

/// The opaque frame's copy with its mips (or the stand-in: one texel, never written,
/// never read: the pipelines that read it exist only in frames that make it).
pub struct ScreenCopy {
    pub image: Image,
    pub sampler: Sampler,
    active: bool,
}

impl ScreenCopy {
    pub fn stand_in(device: &Arc<Device>) -> Result<ScreenCopy> {
        Ok(ScreenCopy { image: Image::new(device, "transmission stand-in", ImageDesc::texture(1, 1, SCREEN_FORMAT, 1))?, sampler: Sampler::new(device, SamplerDesc::linear_clamp())?, active: false })
    }

    /// The copy of a `width`x`height` frame: every mip down to 1x1.
    pub fn new(device: &Arc<Device>, width: u32, height: u32) -> Result<ScreenCopy> {
        let mips = 32 - width.max(height).max(1).leading_zeros();
        let mut desc = ImageDesc::texture(width, height, SCREEN_FORMAT, mips);
        desc.usage |= raw::ImageUsageFlags::TRANSFER_SRC;
        Ok(ScreenCopy { image: Image::new(device, "transmission screen copy", desc)?, sampler: Sampler::new(device, SamplerDesc::linear_clamp())?, active: true })
    }

    pub fn active(&self) -> bool {
        self.active
    }

    /// Whether this is the copy of a `width`x`height` frame.
    pub fn fits(&self, width: u32, height: u32) -> bool {
        self.active && self.image.desc.width == width && self.image.desc.height == height
    }

    pub fn read(&self, access: Access) -> Use<'_> {
        Use::keep(&self.image, access)
    }

    /// Bytes of the copy (0 for the stand-in), for `--stats`.
    pub fn bytes(&self) -> u64 {
        if self.active {
            self.image.bytes
        } else {
            0
        }
    }

    /// Appends the copy of `color` (the opaque frame, single-sample) and its mip chain.
    pub fn passes<'a>(&'a self, graph: &mut graph::Frame<'a>, color: &'a Image) {
        graph.pass("transmission copy", vec![Use::keep(color, Access::TransferSrc), Use::overwrite_mip(&self.image, 0, Access::TransferDst)], move |rec| {
            rec.blit_image(color, &self.image);
            Ok(())
        });
        for level in 1..self.image.desc.mip_levels {
            graph.pass("transmission mips", vec![Use::mip(&self.image, level - 1, Access::TransferSrc), Use::overwrite_mip(&self.image, level, Access::TransferDst)], move |rec| {
                rec.blit_down(&self.image, level);
                Ok(())
            });
        }
    }
}

/// Whether some instance of `scene` is drawn with a transmissive material.
pub fn scene_transmits(scene: &Scene) -> bool {
    scene.instances.iter().any(|i| scene.materials.get(i.material).is_some_and(|m| m.has_transmission()))
}

/// The warning of a frame on `path` of a scene with transmissive materials, where the
/// path draws them opaque (None: the path transmits, or nothing does).
pub fn compute_warning(scene: &Scene, path: RenderPath) -> Option<String> {
    if path == RenderPath::Forward || !scene_transmits(scene) {
        return None;
    }
    let n = scene.materials.iter().filter(|m| m.has_transmission()).count();
    Some(format!(
        "{n} material(s) use KHR_materials_transmission, which --path {} draws opaque (it reads the opaque frame's copy, which only the forward path makes): use --path forward, or --integrator path",
        path.name()
    ))
}
