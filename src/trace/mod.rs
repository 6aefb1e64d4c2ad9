//! Ray tracing's foundation for the path tracer (issue 20): a BVH over the scene's
//! world-space triangles built on the CPU (bvh.rs), traversed by a Rust reference
//! (traverse.rs, with the watertight ray-triangle test of intersect.rs) and by the same
//! algorithm in GLSL (glsl/include/trace.glsl; gpu.rs uploads the BVH and runs the test
//! shader), and the environment's importance-sampling distribution (env_sampling.rs,
//! mirrored by glsl/include/env_sampling.glsl).
//!
//! Only gpu.rs touches Vulkan (through crate::vk's wrappers); the rest is plain Rust.
//!
//! One level, not two: the BVH holds every instance's triangles already transformed to
//! world space. kagami's scenes are static (no animation to refit) and small next to
//! what a two-level structure pays for (a transform per instance in the inner loop,
//! overlapping instance boxes that a flat build splits apart); the cost is that a mesh
//! drawn by several nodes (SimpleInstancing) is stored once per instance.

pub mod bvh;
pub mod env_sampling;
pub mod gpu;
pub mod intersect;
pub mod scene_data;
pub mod tables;
#[doc(hidden)]
pub mod testgen;
pub mod traverse;

#[cfg(test)]
mod env_sampling_tests;
#[cfg(test)]
mod tests;

pub use bvh::{Bvh, BvhNode, BvhStats, TraceTriangle};
pub use traverse::{Hit, Ray};

/// Errors of building or uploading a BVH.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// More triangles than a 32-bit triangle index can name.
    #[error("the scene has {0} triangles: the BVH indexes them with 32 bits (at most 4,294,967,294)")]
    TooManyTriangles(usize),
    /// The environment image given to the sampling distribution has no texels.
    #[error("environment '{0}': an importance-sampling distribution needs at least one texel")]
    EmptyEnvironment(String),
    #[error(transparent)]
    Vk(#[from] crate::vk::Error),
    #[error("shader {0} is not embedded (build.rs compiles every glsl/*.comp)")]
    MissingShader(String),
}

pub type Result<V, E = Error> = std::result::Result<V, E>;
