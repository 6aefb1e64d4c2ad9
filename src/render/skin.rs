//! The skinning pass: each frame of a played scene, glsl/skin.comp poses every skinned
//! or morphed mesh into the vertex buffer that the shadow, occlusion, forward and
//! compute passes draw (a compute pre-pass: the vertices are posed once per frame, not
//! once per pass that draws them; the shadow pass alone draws a mesh up to
//! 4 cascades + 1 times). The pose (joint matrices and morph weights) is written by the
//! host into the frame's own buffer (`PoseBuffer`); the rest vertices, influences and
//! morph targets were uploaded with the scene (`GpuDeform`).
//!
//! Each pass that reads vertices declares the posed buffers (`FrameInputs::posed`), so
//! the frame graph orders the writes before every draw, and the next frame's writes
//! after this frame's draws.

use super::{graph, FrameInputs, Result, Use};
use crate::scene::{MeshPose, Scene};
use crate::vk::{self, Buffer, Device, PipelineLayout};
use ash::vk as raw;
use bytemuck::{Pod, Zeroable};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// skin.comp's local_size_x.
pub const SKIN_GROUP_SIZE: u32 = 64;

/// skin.comp's push constants (SkinPc): buffer device addresses, then counts.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct SkinPc {
    pub rest: u64,
    pub posed: u64,
    pub influences: u64,
    pub targets: u64,
    pub joints: u64,
    pub weights: u64,
    pub vertex_count: u32,
    pub target_count: u32,
    pub joint_count: u32,
    pub _pad: u32,
}

/// What a deformed mesh is posed from, on the GPU (uploaded with the scene).
pub struct GpuDeform {
    pub rest: Buffer,
    pub influences: Option<Buffer>,
    pub targets: Option<Buffer>,
    pub vertex_count: u32,
    pub target_count: u32,
    pub joint_count: u32,
}

/// The skinning pipeline (push constants only: every stream is a device address).
pub struct SkinPipeline {
    layout: PipelineLayout,
    pipeline: vk::ComputePipeline,
}

impl SkinPipeline {
    pub fn new(device: &Arc<Device>) -> Result<SkinPipeline> {
        let layout = PipelineLayout::new(device, &[], std::mem::size_of::<SkinPc>() as u32, raw::ShaderStageFlags::COMPUTE)?;
        let module = super::renderer::shader(device, "skin.comp")?;
        let pipeline = vk::ComputePipeline::new(device, &module, &vk::SpecConstants(Vec::new()), &layout)?;
        Ok(SkinPipeline { layout, pipeline })
    }
}

/// One frame's poses in host-visible memory: per posed mesh its joint matrices, then
/// its morph weights (each at a 16-byte aligned offset).
pub struct PoseBuffer {
    buffer: Option<Buffer>,
    /// Per entry of Scene::poses: (byte offset of its joints, of its weights).
    offsets: Vec<(u64, u64)>,
}

impl PoseBuffer {
    pub fn empty() -> PoseBuffer {
        PoseBuffer { buffer: None, offsets: Vec::new() }
    }

    /// Writes `poses` (the GPU is done with this frame's resources whenever they are
    /// updated); grows the buffer when they outgrow it.
    pub fn write(&mut self, device: &Arc<Device>, poses: &[MeshPose]) -> Result<()> {
        self.offsets.clear();
        if poses.is_empty() {
            return Ok(());
        }
        let mut bytes: Vec<u8> = Vec::new();
        for p in poses {
            let joints = bytes.len() as u64;
            bytes.extend_from_slice(bytemuck::cast_slice(&p.joints.iter().map(|m| m.to_cols_array()).collect::<Vec<_>>()));
            bytes.resize(bytes.len().next_multiple_of(16), 0);
            let weights = bytes.len() as u64;
            bytes.extend_from_slice(bytemuck::cast_slice(&p.weights));
            bytes.resize(bytes.len().next_multiple_of(16), 0);
            self.offsets.push((joints, weights));
        }
        if self.buffer.as_ref().is_none_or(|b| (b.size as usize) < bytes.len()) {
            let usage = raw::BufferUsageFlags::STORAGE_BUFFER | raw::BufferUsageFlags::SHADER_DEVICE_ADDRESS;
            self.buffer = Some(Buffer::new(device, "poses", bytes.len().next_power_of_two() as u64, usage, MemoryLocation::CpuToGpu)?);
        }
        if let Some(b) = &mut self.buffer {
            b.write(0, &bytes)?;
        }
        Ok(())
    }
}

/// Whether `scene` has anything for the skinning pass to do.
pub fn active(scene: &Scene) -> bool {
    !scene.poses.is_empty()
}

impl<'a> FrameInputs<'a> {
    /// The vertex buffers this frame's skinning pass writes, read with `access` by a
    /// pass that draws them (none when nothing is posed).
    pub fn posed(&self, access: vk::Access) -> Vec<Use<'a>> {
        let res = self.res;
        self.scene.poses.iter().filter_map(|p| res.meshes.get(p.mesh)).filter(|m| m.deform.is_some()).map(|m| Use::buffer(&m.vertices, access)).collect()
    }
}

/// Appends the skinning pass, when the scene poses meshes this frame.
pub fn pass<'a>(graph: &mut graph::Frame<'a>, inp: FrameInputs<'a>) {
    let poses = &inp.frame.data.poses;
    let (true, Some(pose_buffer)) = (active(inp.scene), poses.buffer.as_ref()) else { return };
    let pipeline = &inp.renderer.skin_pipeline;
    let uses = inp.posed(vk::Access::ComputeStorageWrite);
    graph.pass("skinning", uses, move |rec| {
        rec.bind_compute_pipeline(&pipeline.pipeline);
        let base = pose_buffer.device_address();
        for (p, &(joints, weights)) in inp.scene.poses.iter().zip(&poses.offsets) {
            let Some(mesh) = inp.res.meshes.get(p.mesh) else { continue };
            let Some(d) = &mesh.deform else { continue };
            let pc = SkinPc {
                rest: d.rest.device_address(),
                posed: mesh.vertices.device_address(),
                influences: d.influences.as_ref().map_or(0, Buffer::device_address),
                targets: d.targets.as_ref().map_or(0, Buffer::device_address),
                joints: base + joints,
                weights: base + weights,
                vertex_count: d.vertex_count,
                // The pose may carry fewer weights or joints than the mesh was made for
                // (never more): what it lacks is not read.
                target_count: d.target_count.min(p.weights.len() as u32),
                joint_count: if p.joints.len() as u32 >= d.joint_count { d.joint_count } else { 0 },
                _pad: 0,
            };
            rec.push_constants(&pipeline.layout, raw::ShaderStageFlags::COMPUTE, bytemuck::bytes_of(&pc));
            rec.dispatch(d.vertex_count.div_ceil(SKIN_GROUP_SIZE), 1, 1);
        }
        Ok(())
    });
}
