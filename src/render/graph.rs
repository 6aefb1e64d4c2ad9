//! The frame as a list of passes. Each pass declares the images and buffers it uses and
//! how (`vk::Access`); recording the list derives every barrier from those declarations
//! and the resources' last recorded accesses (vk/sync.rs), then runs each pass's
//! commands. No pass writes a barrier or names a layout: the environment precompute,
//! the cluster binning, the forward or G-buffer/visibility + compute shading passes, the
//! background, the readback and display passes and the window's present pass are all
//! built this way.

use super::Result;
use crate::vk::{Access, Buffer, CommandRecorder, Image, TimestampPool};

/// One image or buffer a pass uses.
#[derive(Clone, Copy)]
pub enum Use<'a> {
    Image {
        image: &'a Image,
        access: Access,
        /// The pass overwrites the image entirely: earlier contents are discarded.
        discard: bool,
        /// Only mips `first..first + count` (None: every mip).
        mips: Option<(u32, u32)>,
    },
    Buffer {
        buffer: &'a Buffer,
        access: Access,
        /// The host reads the buffer once the submission completed: after the pass's
        /// commands its writes are made visible to the host (`Access::HostRead`).
        to_host: bool,
    },
}

/// The name the image uses had before buffers joined them (`Use::keep` and the rest).
pub type ImageUse<'a> = Use<'a>;

impl<'a> Use<'a> {
    /// The pass reads (or reads and updates) `image`, whose contents it needs.
    pub fn keep(image: &'a Image, access: Access) -> Use<'a> {
        Use::Image { image, access, discard: false, mips: None }
    }
    /// The pass overwrites all of `image`.
    pub fn overwrite(image: &'a Image, access: Access) -> Use<'a> {
        Use::Image { image, access, discard: true, mips: None }
    }
    /// Mip `level` of `image` alone, kept.
    pub fn mip(image: &'a Image, level: u32, access: Access) -> Use<'a> {
        Use::Image { image, access, discard: false, mips: Some((level, 1)) }
    }
    /// Mip `level` of `image` alone, overwritten.
    pub fn overwrite_mip(image: &'a Image, level: u32, access: Access) -> Use<'a> {
        Use::Image { image, access, discard: true, mips: Some((level, 1)) }
    }
    /// The pass uses `buffer` (all of it) with `access`. A buffer read two ways (indirect
    /// arguments and a storage buffer, say) is declared once per way.
    pub fn buffer(buffer: &'a Buffer, access: Access) -> Use<'a> {
        Use::Buffer { buffer, access, to_host: false }
    }
    /// The pass writes `buffer` with `access` for the host, which reads it once the
    /// submission completed.
    pub fn to_host(buffer: &'a Buffer, access: Access) -> Use<'a> {
        Use::Buffer { buffer, access, to_host: true }
    }
}

type Body<'a> = Box<dyn FnOnce(&mut CommandRecorder) -> Result<()> + 'a>;

struct Pass<'a> {
    name: &'static str,
    uses: Vec<Use<'a>>,
    body: Body<'a>,
}

/// Passes in submission order.
#[derive(Default)]
pub struct Frame<'a> {
    passes: Vec<Pass<'a>>,
    /// `time_passes`: the pool whose query 0 is written before the first pass and query
    /// k + 1 after pass k.
    timer: Option<&'a TimestampPool>,
}

impl<'a> Frame<'a> {
    pub fn new() -> Frame<'a> {
        Frame { passes: Vec::new(), timer: None }
    }

    /// Times every pass into `pool` (reset by the caller earlier in the same submission):
    /// query 0 before the first pass, query k + 1 after pass k (passes beyond the pool's
    /// size are not timed). `bench --passes` reads them.
    pub fn time_passes(&mut self, pool: &'a TimestampPool) {
        self.timer = Some(pool);
    }

    /// Appends a pass that uses `uses` and records `body`.
    pub fn pass(&mut self, name: &'static str, uses: Vec<Use<'a>>, body: impl FnOnce(&mut CommandRecorder) -> Result<()> + 'a) {
        self.passes.push(Pass { name, uses, body: Box::new(body) });
    }

    /// The passes' names, in order (for `--stats` and tests).
    pub fn names(&self) -> Vec<&'static str> {
        self.passes.iter().map(|p| p.name).collect()
    }

    /// Records every pass: its declared accesses (barriers derived), then its commands,
    /// then the host's reads of what it wrote for the host.
    pub fn record(self, rec: &mut CommandRecorder) -> Result<()> {
        let timer = self.timer;
        let stamp = |rec: &mut CommandRecorder, query: u32| {
            if let Some(pool) = timer.filter(|p| query < p.count) {
                rec.write_timestamp(pool, ash::vk::PipelineStageFlags2::ALL_COMMANDS, query);
            }
        };
        stamp(rec, 0);
        for (k, pass) in self.passes.into_iter().enumerate() {
            let mut buffers = Vec::new();
            let mut to_host = Vec::new();
            for u in &pass.uses {
                match *u {
                    Use::Image { image, access, discard, mips } => {
                        let (first, count) = mips.unwrap_or((0, image.desc.mip_levels));
                        rec.access_mips(image, first, count, access, discard);
                    }
                    Use::Buffer { buffer, access, to_host: host } => {
                        buffers.push((buffer, access));
                        if host {
                            to_host.push((buffer, Access::HostRead));
                        }
                    }
                }
            }
            rec.access_buffers(&buffers);
            (pass.body)(rec)?;
            rec.access_buffers(&to_host);
            stamp(rec, k as u32 + 1);
        }
        Ok(())
    }
}
