//! Clustered shading of point and spot lights: the setting (`Clustering`), the binning
//! pass (cluster_bin.comp) that lists each view cluster's lights into the frame's
//! Clusters buffer, the shading passes' declared reads of those lists, and the copy of
//! their counts for `--stats`.

use super::{gpu, graph, FrameData, FrameInputs, Result, Use};
use crate::vk;
use ash::vk as raw;

/// Clustered shading of point and spot lights: on, off (every pixel loops over every
/// light), or auto (on from CLUSTER_MIN_LIGHTS lights).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Clustering {
    #[default]
    Auto,
    On,
    Off,
}

/// Point and spot lights from which `Clustering::Auto` bins them. Below, the binning pass
/// costs about what the lights it saves do: on lavapipe at 320x180 (spheres, forward)
/// 8 lights took 21.5 ms plain, 22.0 clustered; 16: 25.6 and 23.7; 32: 38.9 and 18.0.
pub const CLUSTER_MIN_LIGHTS: usize = 16;

impl Clustering {
    /// Whether a frame with `punctual` point and spot lights shades through clusters.
    pub fn enabled(self, punctual: usize) -> bool {
        match self {
            Clustering::On => punctual > 0,
            Clustering::Off => false,
            Clustering::Auto => punctual >= CLUSTER_MIN_LIGHTS,
        }
    }
}

impl std::str::FromStr for Clustering {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Clustering, String> {
        crate::parse::value_enum(s)
    }
}

/// Bytes of the Clusters stand-in of a frame made without room for the lists.
pub(super) const CLUSTERS_STAND_IN_BYTES: u64 = 4096;
/// Bytes of the lists' counts (Clusters.lightCount, at the buffer's start).
pub(super) const CLUSTER_COUNTS_BYTES: u64 = gpu::CLUSTER_COUNT as u64 * 4;

impl FrameData {
    /// The cluster lists read with `access` (by the passes that shade point and spot
    /// lights), when this frame bins them.
    pub fn clusters_read(&self, access: vk::Access) -> Option<Use<'_>> {
        self.clustered.then(|| Use::buffer(&self.clusters, access))
    }

    /// Appends the copy of this frame's cluster counts to host memory (after the binning
    /// pass and the shading that read them); nothing when not clustered.
    pub fn cluster_counts_pass<'a>(&'a self, graph: &mut graph::Frame<'a>) {
        if let (true, Some(dst)) = (self.clustered, &self.cluster_counts) {
            graph.pass("cluster counts", vec![Use::buffer(&self.clusters, vk::Access::TransferSrc), Use::to_host(dst, vk::Access::TransferDst)], move |rec| {
                rec.copy_buffer(&self.clusters, 0, dst, CLUSTER_COUNTS_BYTES);
                Ok(())
            });
        }
    }

    /// After a frame with `cluster_counts_pass` has finished: the largest count and
    /// the number of clusters over CLUSTER_MAX_LIGHTS.
    pub fn cluster_counts(&self) -> Result<Option<(u32, u32, u64)>> {
        let (true, Some(b)) = (self.clustered, &self.cluster_counts) else { return Ok(None) };
        let bytes = b.mapped()?;
        let counts: Vec<u32> = bytes[..CLUSTER_COUNTS_BYTES as usize].chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        let max = counts.iter().copied().max().unwrap_or(0);
        let over = counts.iter().filter(|&&n| n > gpu::CLUSTER_MAX_LIGHTS).count() as u32;
        let total = counts.iter().map(|&n| n as u64).sum();
        Ok(Some((max, over, total)))
    }
}

/// Appends the binning pass, when this frame bins its point and spot lights.
pub fn pass<'a>(graph: &mut graph::Frame<'a>, inp: FrameInputs<'a>) {
    let data = &inp.frame.data;
    if !data.clustered {
        return;
    }
    // The last frame's shading read the lists this pass overwrites; this frame's
    // shading passes declare their reads (FrameData::clusters_read).
    graph.pass("clusters", vec![Use::buffer(&data.clusters, vk::Access::ComputeStorageWrite)], move |rec| {
        rec.bind_compute_pipeline(&inp.renderer.cluster_pipeline);
        // ModelCb's dynamic offset: any in-range value, the pass does not read it.
        rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &inp.renderer.cluster_layout, gpu::SET_FRAME, data.set, &[0]);
        rec.dispatch(gpu::CLUSTER_COUNT.div_ceil(gpu::CLUSTER_GROUP_SIZE), 1, 1);
        Ok(())
    });
}
