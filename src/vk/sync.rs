//! Synchronization derived from declared accesses (in the manner of vk-sync's access
//! types): every use of an image is one `Access`, which fixes its pipeline stages, its
//! memory accesses and the layout the image must be in. Each `Image` remembers, per mip
//! level, the access it was last used with; declaring the next access
//! (`CommandRecorder::access`) emits the one barrier that orders the two, and nothing
//! when both are reads in the same layout. Buffers are tracked the same way, whole
//! (`BufferState`, `buffer_barrier`): each remembers its last write and the reads since.
//! No pass writes a barrier by hand.
//!
//! The state is what was *recorded*, so it is right as long as command buffers execute
//! in the order they were recorded, which holds on kagami's single queue: every
//! submission is recorded, submitted and (offscreen) waited for in turn, and the
//! window's frame slots record in submission order.

use ash::vk;

/// One way of using an image or a buffer (or a whole resource, for `Nothing`). The
/// storage and transfer accesses serve both; a buffer's access ignores the layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Access {
    /// Not used yet: contents undefined, no earlier work to wait for.
    Nothing,
    /// A swapchain image just acquired: the acquire semaphore is waited on at the
    /// colour-output stage, so the barrier's first scope is that stage (no access).
    Acquired,
    /// Written (and read, for blending/loading) as a colour attachment.
    ColorAttachment,
    /// Depth test and write.
    DepthAttachment,
    /// Sampled by fragment shaders.
    FragmentSampled,
    /// Sampled by compute shaders.
    ComputeSampled,
    /// Sampled by fragment or compute shaders (a texture both paths read).
    AnyShaderSampled,
    /// Read as a storage image by compute shaders.
    ComputeStorageRead,
    /// Written as a storage image by compute shaders.
    ComputeStorageWrite,
    /// Read and written as a storage image by compute shaders (read-modify-write).
    ComputeStorageReadWrite,
    /// Source of a copy or blit.
    TransferSrc,
    /// Destination of a copy or blit.
    TransferDst,
    /// Handed to the presentation engine.
    Present,
    /// A buffer read as a storage buffer by fragment shaders (the cluster lists).
    FragmentStorageRead,
    /// A buffer read as indirect dispatch or draw arguments.
    IndirectRead,
    /// A buffer read as vertex attributes or indices.
    VertexInput,
    /// A host-visible buffer read by the host once the submission completed.
    HostRead,
}

/// What an access means to Vulkan.
#[derive(Clone, Copy, Debug)]
pub struct AccessInfo {
    pub stages: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
    pub layout: vk::ImageLayout,
}

impl Access {
    pub fn info(self) -> AccessInfo {
        use vk::AccessFlags2 as A;
        use vk::ImageLayout as L;
        use vk::PipelineStageFlags2 as S;
        let (stages, access, layout) = match self {
            Access::Nothing => (S::NONE, A::NONE, L::UNDEFINED),
            Access::Acquired => (S::COLOR_ATTACHMENT_OUTPUT, A::NONE, L::UNDEFINED),
            Access::ColorAttachment => (S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE | A::COLOR_ATTACHMENT_READ, L::COLOR_ATTACHMENT_OPTIMAL),
            Access::DepthAttachment => (
                S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_WRITE | A::DEPTH_STENCIL_ATTACHMENT_READ,
                L::DEPTH_ATTACHMENT_OPTIMAL,
            ),
            Access::FragmentSampled => (S::FRAGMENT_SHADER, A::SHADER_SAMPLED_READ, L::SHADER_READ_ONLY_OPTIMAL),
            Access::ComputeSampled => (S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ, L::SHADER_READ_ONLY_OPTIMAL),
            Access::AnyShaderSampled => (S::FRAGMENT_SHADER | S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ, L::SHADER_READ_ONLY_OPTIMAL),
            Access::ComputeStorageRead => (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ, L::GENERAL),
            Access::ComputeStorageWrite => (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE, L::GENERAL),
            Access::ComputeStorageReadWrite => (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE, L::GENERAL),
            Access::TransferSrc => (S::COPY | S::BLIT, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL),
            Access::TransferDst => (S::COPY | S::BLIT, A::TRANSFER_WRITE, L::TRANSFER_DST_OPTIMAL),
            Access::Present => (S::NONE, A::NONE, L::PRESENT_SRC_KHR),
            // Buffers have no layout: UNDEFINED is never used for them.
            Access::FragmentStorageRead => (S::FRAGMENT_SHADER, A::SHADER_STORAGE_READ, L::UNDEFINED),
            Access::IndirectRead => (S::DRAW_INDIRECT, A::INDIRECT_COMMAND_READ, L::UNDEFINED),
            Access::VertexInput => (S::VERTEX_INPUT, A::VERTEX_ATTRIBUTE_READ | A::INDEX_READ, L::UNDEFINED),
            Access::HostRead => (S::HOST, A::HOST_READ, L::UNDEFINED),
        };
        AccessInfo { stages, access, layout }
    }

    /// Whether the access writes memory (a later access of any kind must wait for it).
    pub fn writes(self) -> bool {
        matches!(
            self,
            Access::ColorAttachment | Access::DepthAttachment | Access::ComputeStorageWrite | Access::ComputeStorageReadWrite | Access::TransferDst
        )
    }
}

/// The write bits of the access masks above: only writes need making available.
const WRITE_ACCESSES: vk::AccessFlags2 = vk::AccessFlags2::from_raw(
    vk::AccessFlags2::COLOR_ATTACHMENT_WRITE.as_raw()
        | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw()
        | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw()
        | vk::AccessFlags2::TRANSFER_WRITE.as_raw(),
);

/// The barrier from `prev` to `next` on one subresource range, or None when none is
/// needed (both read-only in the same layout). `discard`: the contents need not be kept,
/// so the old layout is UNDEFINED (the execution dependency on `prev` stays: a write
/// after a read or a write must still wait for it).
pub fn image_barrier(prev: Access, next: Access, discard: bool) -> Option<(AccessInfo, AccessInfo, vk::ImageLayout)> {
    let (p, n) = (prev.info(), next.info());
    let same_layout = p.layout == n.layout && !discard;
    if same_layout && !prev.writes() && !next.writes() {
        return None;
    }
    // A read before a write needs only an execution dependency (write-after-read): no
    // memory is made available, so the first access scope is empty.
    let src = AccessInfo { access: if prev.writes() { p.access & WRITE_ACCESSES } else { vk::AccessFlags2::NONE }, ..p };
    let old = if discard { vk::ImageLayout::UNDEFINED } else { p.layout };
    Some((src, n, old))
}

/// Stages and memory accesses: one side of a buffer barrier.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scope {
    pub stages: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
}

/// What a buffer was used for since it was made, as far as the next access must know:
/// its last device write, and the accesses that read it since (each one already made
/// that write visible to itself, or found nothing to make visible). Buffers have no
/// layouts and are tracked whole (range-free).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BufferState {
    write: Option<Access>,
    reads: Vec<Access>,
}

/// The buffer barrier that orders `next` after the uses `state` records (None when none
/// is needed), with `state` updated to include `next`:
/// - a write waits for the last write (its memory made available: write-after-write)
///   and for every device read since (execution only: write-after-read);
/// - a read waits for the last write, unless an earlier read since that write was
///   already made visible at the stages and accesses this one uses;
/// - a read after reads alone (or the first use) needs nothing.
///
/// Host reads (`Access::HostRead`) happen after the host waited for the submission, so
/// a later device write needs no dependency on them.
pub fn buffer_barrier(state: &mut BufferState, next: Access) -> Option<(Scope, Scope)> {
    let n = next.info();
    let dst = Scope { stages: n.stages, access: n.access };
    let written = state.write.map(|w| w.info());
    if next.writes() {
        let mut src = written.map_or(Scope { stages: vk::PipelineStageFlags2::NONE, access: vk::AccessFlags2::NONE }, |w| Scope { stages: w.stages, access: w.access & WRITE_ACCESSES });
        for r in state.reads.iter().filter(|r| **r != Access::HostRead) {
            src.stages |= r.info().stages;
        }
        *state = BufferState { write: Some(next), reads: Vec::new() };
        return (!src.stages.is_empty()).then_some((src, dst));
    }
    let covered = state.reads.iter().any(|r| {
        let i = r.info();
        i.stages.contains(n.stages) && i.access.contains(n.access)
    });
    if !state.reads.contains(&next) {
        state.reads.push(next);
    }
    match written {
        Some(w) if !covered => Some((Scope { stages: w.stages, access: w.access & WRITE_ACCESSES }, dst)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vk::AccessFlags2 as A;
    use vk::PipelineStageFlags2 as S;

    #[test]
    fn a_buffer_read_waits_for_the_write_before_it() {
        let mut st = BufferState::default();
        // The first use of a buffer has nothing to wait for.
        assert_eq!(buffer_barrier(&mut st, Access::ComputeStorageWrite), None);
        let (src, dst) = buffer_barrier(&mut st, Access::FragmentStorageRead).unwrap();
        assert_eq!(src, Scope { stages: S::COMPUTE_SHADER, access: A::SHADER_STORAGE_WRITE });
        assert_eq!(dst, Scope { stages: S::FRAGMENT_SHADER, access: A::SHADER_STORAGE_READ });
        // The same read again: the write is visible there already.
        assert_eq!(buffer_barrier(&mut st, Access::FragmentStorageRead), None);
        // Another stage was not covered by the first barrier.
        let (src, dst) = buffer_barrier(&mut st, Access::IndirectRead).unwrap();
        assert_eq!(src.access, A::SHADER_STORAGE_WRITE);
        assert_eq!(dst, Scope { stages: S::DRAW_INDIRECT, access: A::INDIRECT_COMMAND_READ });
    }

    #[test]
    fn buffer_reads_alone_need_no_barrier() {
        let mut st = BufferState::default();
        assert_eq!(buffer_barrier(&mut st, Access::TransferSrc), None);
        assert_eq!(buffer_barrier(&mut st, Access::ComputeStorageRead), None);
        assert_eq!(buffer_barrier(&mut st, Access::VertexInput), None);
    }

    #[test]
    fn a_buffer_write_waits_for_the_reads_and_the_write_before_it() {
        let mut st = BufferState::default();
        buffer_barrier(&mut st, Access::ComputeStorageReadWrite);
        buffer_barrier(&mut st, Access::IndirectRead);
        buffer_barrier(&mut st, Access::ComputeStorageRead);
        let (src, dst) = buffer_barrier(&mut st, Access::TransferDst).unwrap();
        // Execution on every reader, memory on the write only (read bits are not made available).
        assert_eq!(src.stages, S::COMPUTE_SHADER | S::DRAW_INDIRECT);
        assert_eq!(src.access, A::SHADER_STORAGE_WRITE);
        assert_eq!(dst.access, A::TRANSFER_WRITE);
        // Write after reads with no write before them: an execution dependency only.
        let mut st = BufferState::default();
        buffer_barrier(&mut st, Access::FragmentStorageRead);
        let (src, _) = buffer_barrier(&mut st, Access::ComputeStorageWrite).unwrap();
        assert_eq!(src, Scope { stages: S::FRAGMENT_SHADER, access: A::NONE });
    }

    #[test]
    fn a_host_read_is_made_visible_and_not_waited_for() {
        let mut st = BufferState::default();
        buffer_barrier(&mut st, Access::TransferDst);
        let (src, dst) = buffer_barrier(&mut st, Access::HostRead).unwrap();
        assert_eq!(src.access, A::TRANSFER_WRITE);
        assert_eq!(dst, Scope { stages: S::HOST, access: A::HOST_READ });
        // The next frame's copy waits for the last copy, not for the host.
        let (src, _) = buffer_barrier(&mut st, Access::TransferDst).unwrap();
        assert!(!src.stages.contains(S::HOST));
        assert_eq!(src.access, A::TRANSFER_WRITE);
    }

    #[test]
    fn read_after_read_in_one_layout_needs_no_barrier() {
        assert!(image_barrier(Access::FragmentSampled, Access::FragmentSampled, false).is_none());
        assert!(image_barrier(Access::FragmentSampled, Access::ComputeSampled, false).is_none());
    }

    #[test]
    fn a_write_is_always_waited_for() {
        let (src, dst, old) = image_barrier(Access::ComputeStorageWrite, Access::FragmentSampled, false).unwrap();
        assert_eq!(src.access, vk::AccessFlags2::SHADER_STORAGE_WRITE);
        assert_eq!(dst.layout, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
        assert_eq!(old, vk::ImageLayout::GENERAL);
        // write after write in the same layout still needs a barrier
        assert!(image_barrier(Access::ComputeStorageWrite, Access::ComputeStorageWrite, false).is_some());
    }

    #[test]
    fn write_after_read_is_an_execution_dependency_only() {
        let (src, _, old) = image_barrier(Access::TransferSrc, Access::ColorAttachment, true).unwrap();
        assert_eq!(src.access, vk::AccessFlags2::NONE);
        assert!(src.stages.contains(vk::PipelineStageFlags2::COPY));
        assert_eq!(old, vk::ImageLayout::UNDEFINED);
    }
}
