//! The compute-shaded paths: the visibility buffer (`--path compute`, visbuf.rs) and the
//! G-buffer path it replaced (`--path gbuffer`, gbuffer.rs), behind one `ComputePass`.

pub mod gbuffer;
pub mod visbuf;

pub use gbuffer::{GbufferPass, GBUFFER_BYTES_PER_PIXEL};
pub use visbuf::VisPass;

use super::{graph, Error, FrameInputs, Result, SceneResources, TargetImages, VariantKey};
use crate::scene::Scene;
use crate::vk::{self, CommandRecorder, OffscreenTarget};

/// The compute path shades one sample per pixel: MSAA would need the G-buffer per sample
/// and a resolve after shading, which this path does not have.
pub fn check_samples(samples: u32) -> Result<()> {
    if samples > 1 {
        return Err(Error::Unsupported(format!(
            "the compute paths (--path compute, --path gbuffer) shade one sample per pixel; --msaa {samples} needs --path forward"
        )));
    }
    Ok(())
}

/// A target the compute paths can shade into: single-sample, its colour a storage image.
pub fn check_target(target: &OffscreenTarget) -> Result<()> {
    check_samples(target.samples())?;
    if target.writer != vk::ColorWriter::Compute {
        return Err(Error::Unsupported("the compute paths need a target made with OffscreenTarget::for_compute".into()));
    }
    Ok(())
}

/// The compute-shaded frame of one target: the visibility buffer or the G-buffer path.
pub enum ComputePass {
    Visbuf(VisPass),
    Gbuffer(GbufferPass),
}

impl ComputePass {
    /// Device memory of what the geometry pass writes besides the depth: the visibility
    /// image or the G-buffer images.
    pub fn gbuffer_bytes(&self) -> u64 {
        match self {
            ComputePass::Visbuf(v) => v.visbuf_bytes(),
            ComputePass::Gbuffer(g) => g.gbuffer_bytes(),
        }
    }

    /// Makes the shading pipelines of `scene` current (and, for the visibility buffer,
    /// writes its draw table). Returns the descriptions of those it had to build.
    pub fn prepare(&mut self, key: VariantKey, scene: &Scene, res: &SceneResources, specialize: bool) -> Result<Vec<String>> {
        match self {
            ComputePass::Visbuf(v) => {
                let (w, h) = v.size();
                v.prepare(key, scene, res, specialize, w, h)
            }
            ComputePass::Gbuffer(g) => Ok(g.prepare(key, scene, specialize)?.into_iter().collect()),
        }
    }

    /// Appends the geometry pass, `between` (a timestamp, say) and the shading passes.
    pub fn passes<'a>(&'a self, graph: &mut graph::Frame<'a>, inp: FrameInputs<'a>, targets: TargetImages<'a>, between: impl FnOnce(&mut CommandRecorder) + 'a) {
        match self {
            ComputePass::Visbuf(v) => v.passes(graph, inp, targets, between),
            ComputePass::Gbuffer(g) => g.passes(graph, inp, targets, between),
        }
    }
}
