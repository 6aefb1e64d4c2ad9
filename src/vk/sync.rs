//! Synchronization derived from declared accesses (in the manner of vk-sync's access
//! types): every use of an image is one `Access`, which fixes its pipeline stages, its
//! memory accesses and the layout the image must be in. Each `Image` remembers, per mip
//! level, the access it was last used with; declaring the next access
//! (`CommandRecorder::access`) emits the one barrier that orders the two, and nothing
//! when both are reads in the same layout. No pass writes a barrier by hand.
//!
//! The state is what was *recorded*, so it is right as long as command buffers execute
//! in the order they were recorded, which holds on kagami's single queue: every
//! submission is recorded, submitted and (offscreen) waited for in turn, and the
//! window's frame slots record in submission order.

use ash::vk;

/// One way of using an image (or a whole resource, for `Nothing`).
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

/// The barrier between two buffer (or global memory) accesses by stage and access mask.
#[derive(Clone, Copy, Debug)]
pub struct MemoryAccess {
    pub stages: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
}

impl MemoryAccess {
    pub const COMPUTE_WRITE: MemoryAccess = MemoryAccess { stages: vk::PipelineStageFlags2::COMPUTE_SHADER, access: vk::AccessFlags2::SHADER_STORAGE_WRITE };
    pub const COMPUTE_READ_WRITE: MemoryAccess = MemoryAccess {
        stages: vk::PipelineStageFlags2::COMPUTE_SHADER,
        access: vk::AccessFlags2::from_raw(vk::AccessFlags2::SHADER_STORAGE_READ.as_raw() | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw()),
    };
    pub const COMPUTE_READ: MemoryAccess = MemoryAccess { stages: vk::PipelineStageFlags2::COMPUTE_SHADER, access: vk::AccessFlags2::SHADER_STORAGE_READ };
    pub const TRANSFER_WRITE: MemoryAccess = MemoryAccess { stages: vk::PipelineStageFlags2::COPY, access: vk::AccessFlags2::TRANSFER_WRITE };
    pub const TRANSFER_READ: MemoryAccess = MemoryAccess { stages: vk::PipelineStageFlags2::COPY, access: vk::AccessFlags2::TRANSFER_READ };
    pub const HOST_READ: MemoryAccess = MemoryAccess { stages: vk::PipelineStageFlags2::HOST, access: vk::AccessFlags2::HOST_READ };
    pub const VERTEX_INPUT: MemoryAccess =
        MemoryAccess { stages: vk::PipelineStageFlags2::VERTEX_INPUT, access: vk::AccessFlags2::from_raw(vk::AccessFlags2::VERTEX_ATTRIBUTE_READ.as_raw() | vk::AccessFlags2::INDEX_READ.as_raw()) };
    /// A compute-written buffer read as indirect dispatch arguments and by compute shaders.
    pub const INDIRECT_AND_COMPUTE_READ: MemoryAccess = MemoryAccess {
        stages: vk::PipelineStageFlags2::from_raw(vk::PipelineStageFlags2::DRAW_INDIRECT.as_raw() | vk::PipelineStageFlags2::COMPUTE_SHADER.as_raw()),
        access: vk::AccessFlags2::from_raw(vk::AccessFlags2::INDIRECT_COMMAND_READ.as_raw() | vk::AccessFlags2::SHADER_STORAGE_READ.as_raw()),
    };
    /// Uniform or storage reads by any shader that shades (fragment, compute).
    pub const SHADER_READ: MemoryAccess = MemoryAccess {
        stages: vk::PipelineStageFlags2::from_raw(vk::PipelineStageFlags2::FRAGMENT_SHADER.as_raw() | vk::PipelineStageFlags2::COMPUTE_SHADER.as_raw()),
        access: vk::AccessFlags2::from_raw(vk::AccessFlags2::SHADER_STORAGE_READ.as_raw() | vk::AccessFlags2::UNIFORM_READ.as_raw()),
    };
}

#[cfg(test)]
mod tests {
    use super::*;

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
