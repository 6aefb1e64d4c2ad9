//! The frame as a list of passes. Each pass declares the images it uses and how
//! (`vk::Access`); recording the list derives every barrier from those declarations and
//! the images' last recorded accesses (vk/sync.rs), then runs each pass's commands. No
//! pass writes a barrier or names a layout: the environment precompute, the forward or
//! G-buffer + compute shading passes, the background, the readback and the window's
//! present pass are all built this way.

use super::Result;
use crate::vk::{Access, CommandRecorder, Image};

/// One image a pass uses.
pub struct ImageUse<'a> {
    pub image: &'a Image,
    pub access: Access,
    /// The pass overwrites the image entirely: earlier contents are discarded.
    pub discard: bool,
    /// Only mips `first..first + count` (None: every mip).
    pub mips: Option<(u32, u32)>,
}

impl<'a> ImageUse<'a> {
    /// The pass reads (or reads and updates) `image`, whose contents it needs.
    pub fn keep(image: &'a Image, access: Access) -> ImageUse<'a> {
        ImageUse { image, access, discard: false, mips: None }
    }
    /// The pass overwrites all of `image`.
    pub fn overwrite(image: &'a Image, access: Access) -> ImageUse<'a> {
        ImageUse { image, access, discard: true, mips: None }
    }
    /// Mip `level` of `image` alone, kept.
    pub fn mip(image: &'a Image, level: u32, access: Access) -> ImageUse<'a> {
        ImageUse { image, access, discard: false, mips: Some((level, 1)) }
    }
    /// Mip `level` of `image` alone, overwritten.
    pub fn overwrite_mip(image: &'a Image, level: u32, access: Access) -> ImageUse<'a> {
        ImageUse { image, access, discard: true, mips: Some((level, 1)) }
    }
}

type Body<'a> = Box<dyn FnOnce(&mut CommandRecorder) -> Result<()> + 'a>;

struct Pass<'a> {
    name: &'static str,
    uses: Vec<ImageUse<'a>>,
    body: Body<'a>,
}

/// Passes in submission order.
#[derive(Default)]
pub struct Frame<'a> {
    passes: Vec<Pass<'a>>,
}

impl<'a> Frame<'a> {
    pub fn new() -> Frame<'a> {
        Frame { passes: Vec::new() }
    }

    /// Appends a pass that uses `uses` and records `body`.
    pub fn pass(&mut self, name: &'static str, uses: Vec<ImageUse<'a>>, body: impl FnOnce(&mut CommandRecorder) -> Result<()> + 'a) {
        self.passes.push(Pass { name, uses, body: Box::new(body) });
    }

    /// The passes' names, in order (for `--stats` and tests).
    pub fn names(&self) -> Vec<&'static str> {
        self.passes.iter().map(|p| p.name).collect()
    }

    /// Records every pass: its declared accesses (barriers derived), then its commands.
    pub fn record(self, rec: &mut CommandRecorder) -> Result<()> {
        for pass in self.passes {
            for u in &pass.uses {
                let (first, count) = u.mips.unwrap_or((0, u.image.desc.mip_levels));
                rec.access_mips(u.image, first, count, u.access, u.discard);
            }
            (pass.body)(rec)?;
        }
        Ok(())
    }
}
