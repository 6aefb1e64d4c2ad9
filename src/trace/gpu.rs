//! The BVH on the GPU: its two arrays in device-local storage buffers, bound at
//! trace.glsl's SET_TRACE bindings, and the traversal test (glsl/trace_test.comp) that
//! traces a buffer of rays and reads back what each hit. The only file of `trace` that
//! touches Vulkan, through crate::vk's wrappers.

use super::{Bvh, Error, Ray, Result};
use crate::vk::{Access, Buffer, ComputePipeline, DescriptorPool, DescriptorSetLayout, Device, LayoutBinding, PipelineLayout, ShaderModule, SpecConstants, Submitter};
use ash::vk as raw;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// trace.glsl's set and bindings (SET_TRACE's default, BINDING_BVH_*), and
/// trace_test.comp's (BINDING_TRACE_*).
pub const SET_TRACE: u32 = 0;
pub const BINDING_BVH_NODES: u32 = 0;
pub const BINDING_BVH_TRIANGLES: u32 = 1;
pub const BINDING_TRACE_RAYS: u32 = 2;
pub const BINDING_TRACE_HITS: u32 = 3;
/// trace_test.comp's workgroup size.
const TRACE_TEST_GROUP: u32 = 64;
/// GpuHit::triangle of a ray that hit nothing (trace.glsl TRACE_NO_HIT).
pub const TRACE_NO_HIT: u32 = u32::MAX;

/// What trace_test.comp writes per ray (TraceTestHit): the closest hit and whether the
/// any-hit query found something.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuHit {
    pub t: f32,
    pub triangle: u32,
    pub b1: f32,
    pub b2: f32,
    pub any_hit: u32,
    pub pad: [u32; 3],
}

/// The node and triangle arrays in device-local storage buffers.
pub struct GpuBvh {
    pub nodes: Buffer,
    pub triangles: Buffer,
}

/// A device-local storage buffer holding `bytes`, copied there through a staging buffer.
pub fn upload(device: &Arc<Device>, submitter: &mut Submitter, name: &str, bytes: &[u8]) -> Result<Buffer> {
    let usage = raw::BufferUsageFlags::STORAGE_BUFFER | raw::BufferUsageFlags::TRANSFER_DST;
    let buffer = Buffer::new(device, name, bytes.len() as u64, usage, MemoryLocation::GpuOnly)?;
    if bytes.is_empty() {
        // Nothing to copy (an empty scene's triangles); the 4-byte buffer is never read.
        return Ok(buffer);
    }
    let staging = Buffer::with_data(device, &format!("{name} (staging)"), raw::BufferUsageFlags::TRANSFER_SRC, bytes)?;
    submitter.run(|rec| {
        rec.access_buffers(&[(&staging, Access::TransferSrc), (&buffer, Access::TransferDst)]);
        rec.copy_buffer(&staging, 0, &buffer, bytes.len() as u64);
        rec.access_buffer(&buffer, Access::ComputeStorageRead);
        Ok(())
    })?;
    Ok(buffer)
}

impl GpuBvh {
    /// Uploads `bvh`'s arrays; waits for the copies.
    pub fn new(device: &Arc<Device>, submitter: &mut Submitter, bvh: &Bvh) -> Result<GpuBvh> {
        let nodes = upload(device, submitter, "BVH nodes", bytemuck::cast_slice(&bvh.nodes))?;
        let triangles = upload(device, submitter, "BVH triangles", bytemuck::cast_slice(&bvh.triangles))?;
        Ok(GpuBvh { nodes, triangles })
    }

    /// The layout bindings of the two arrays (to put in a set layout with the caller's own).
    pub fn layout_bindings(stages: raw::ShaderStageFlags) -> [LayoutBinding; 2] {
        let storage = |binding| LayoutBinding { binding, ty: raw::DescriptorType::STORAGE_BUFFER, stages };
        [storage(BINDING_BVH_NODES), storage(BINDING_BVH_TRIANGLES)]
    }

    /// Points the set's BVH bindings at the two arrays.
    pub fn write(&self, pool: &DescriptorPool, set: raw::DescriptorSet) {
        pool.write_buffer(set, BINDING_BVH_NODES, raw::DescriptorType::STORAGE_BUFFER, &self.nodes, self.nodes.size);
        pool.write_buffer(set, BINDING_BVH_TRIANGLES, raw::DescriptorType::STORAGE_BUFFER, &self.triangles, self.triangles.size);
    }
}

/// Traces `rays` through `bvh` with trace_test.comp: each ray's closest hit and any-hit
/// answer, in order.
pub fn trace_test(device: &Arc<Device>, submitter: &mut Submitter, bvh: &GpuBvh, rays: &[Ray]) -> Result<Vec<GpuHit>> {
    let name = "trace_test.comp";
    let spv = crate::shaders::get(name).ok_or_else(|| Error::MissingShader(name.into()))?;
    let module = ShaderModule::new(device, name, spv)?;
    let cs = raw::ShaderStageFlags::COMPUTE;
    let mut bindings = GpuBvh::layout_bindings(cs).to_vec();
    bindings.push(LayoutBinding { binding: BINDING_TRACE_RAYS, ty: raw::DescriptorType::STORAGE_BUFFER, stages: cs });
    bindings.push(LayoutBinding { binding: BINDING_TRACE_HITS, ty: raw::DescriptorType::STORAGE_BUFFER, stages: cs });
    let set_layout = DescriptorSetLayout::new(device, &bindings)?;
    let layout = PipelineLayout::new(device, &[&set_layout], 4, cs)?;
    let pipeline = ComputePipeline::new(device, &module, &SpecConstants::default(), &layout)?;
    let ray_buffer = Buffer::with_data(device, "trace test rays", raw::BufferUsageFlags::STORAGE_BUFFER, bytemuck::cast_slice(rays))?;
    let hit_bytes = (std::mem::size_of::<GpuHit>() * rays.len()) as u64;
    let hits = Buffer::new(device, "trace test hits", hit_bytes, raw::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::GpuToCpu)?;
    let pool = DescriptorPool::new(device, 1, bindings.len() as u32)?;
    let set = pool.allocate(&set_layout)?;
    bvh.write(&pool, set);
    pool.write_buffer(set, BINDING_TRACE_RAYS, raw::DescriptorType::STORAGE_BUFFER, &ray_buffer, ray_buffer.size);
    pool.write_buffer(set, BINDING_TRACE_HITS, raw::DescriptorType::STORAGE_BUFFER, &hits, hits.size);
    let count = rays.len() as u32;
    if count > 0 {
        submitter.run(|rec| {
            rec.bind_compute_pipeline(&pipeline);
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &layout, SET_TRACE, set, &[]);
            rec.push_constants(&layout, cs, &count.to_ne_bytes());
            rec.access_buffers(&[(&bvh.nodes, Access::ComputeStorageRead), (&bvh.triangles, Access::ComputeStorageRead), (&ray_buffer, Access::ComputeStorageRead), (&hits, Access::ComputeStorageWrite)]);
            rec.dispatch(count.div_ceil(TRACE_TEST_GROUP), 1, 1);
            rec.access_buffer(&hits, Access::HostRead);
            Ok(())
        })?;
    }
    let bytes = hits.mapped()?;
    Ok(bytemuck::pod_collect_to_vec(&bytes[..hit_bytes as usize]))
}

/// env_sampling.glsl's binding (its default, in SET_TRACE's set) and
/// env_sampling_test.comp's (BINDING_ENV_TEST_*).
pub const BINDING_ENV_DISTRIBUTION: u32 = 4;
pub const BINDING_ENV_TEST_INPUTS: u32 = 5;
pub const BINDING_ENV_TEST_OUTPUTS: u32 = 6;

/// env_sampling_test.comp's record: `u.xy` the uniform numbers for envSample, `dir.xyz`
/// a direction for envPdf.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct EnvTestIn {
    pub u: [f32; 4],
    pub dir: [f32; 4],
}

/// What env_sampling_test.comp writes: the sampled direction (xyz) and its pdf (w), and
/// envPdf of the record's direction (x).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct EnvTestOut {
    pub sampled: [f32; 4],
    pub pdf_of_dir: [f32; 4],
}

/// Runs env_sampling_test.comp over `inputs` with `dist` uploaded as env_sampling.glsl
/// reads it.
pub fn env_sampling_test(device: &Arc<Device>, submitter: &mut Submitter, dist: &super::env_sampling::EnvDistribution, inputs: &[EnvTestIn]) -> Result<Vec<EnvTestOut>> {
    let name = "env_sampling_test.comp";
    let spv = crate::shaders::get(name).ok_or_else(|| Error::MissingShader(name.into()))?;
    let module = ShaderModule::new(device, name, spv)?;
    let cs = raw::ShaderStageFlags::COMPUTE;
    let storage = |binding| LayoutBinding { binding, ty: raw::DescriptorType::STORAGE_BUFFER, stages: cs };
    let bindings = [storage(BINDING_ENV_DISTRIBUTION), storage(BINDING_ENV_TEST_INPUTS), storage(BINDING_ENV_TEST_OUTPUTS)];
    let set_layout = DescriptorSetLayout::new(device, &bindings)?;
    let layout = PipelineLayout::new(device, &[&set_layout], 4, cs)?;
    let pipeline = ComputePipeline::new(device, &module, &SpecConstants::default(), &layout)?;
    let words = dist.gpu_words();
    let distribution = upload(device, submitter, "environment distribution", bytemuck::cast_slice(&words))?;
    let input = Buffer::with_data(device, "env sampling test inputs", raw::BufferUsageFlags::STORAGE_BUFFER, bytemuck::cast_slice(inputs))?;
    let out_bytes = (std::mem::size_of::<EnvTestOut>() * inputs.len()) as u64;
    let output = Buffer::new(device, "env sampling test outputs", out_bytes, raw::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::GpuToCpu)?;
    let pool = DescriptorPool::new(device, 1, bindings.len() as u32)?;
    let set = pool.allocate(&set_layout)?;
    pool.write_buffer(set, BINDING_ENV_DISTRIBUTION, raw::DescriptorType::STORAGE_BUFFER, &distribution, distribution.size);
    pool.write_buffer(set, BINDING_ENV_TEST_INPUTS, raw::DescriptorType::STORAGE_BUFFER, &input, input.size);
    pool.write_buffer(set, BINDING_ENV_TEST_OUTPUTS, raw::DescriptorType::STORAGE_BUFFER, &output, output.size);
    let count = inputs.len() as u32;
    if count > 0 {
        submitter.run(|rec| {
            rec.bind_compute_pipeline(&pipeline);
            rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &layout, SET_TRACE, set, &[]);
            rec.push_constants(&layout, cs, &count.to_ne_bytes());
            rec.access_buffers(&[(&distribution, Access::ComputeStorageRead), (&input, Access::ComputeStorageRead), (&output, Access::ComputeStorageWrite)]);
            rec.dispatch(count.div_ceil(TRACE_TEST_GROUP), 1, 1);
            rec.access_buffer(&output, Access::HostRead);
            Ok(())
        })?;
    }
    let bytes = output.mapped()?;
    Ok(bytemuck::pod_collect_to_vec(&bytes[..out_bytes as usize]))
}
