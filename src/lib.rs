//! kagami: a physically based renderer on raw Vulkan that reproduces, then corrects,
//! the PBR chapter of a shader textbook.

pub mod app;
pub mod brdf;
pub mod cache_folder;
pub mod cli;
pub mod diag;
pub mod output;
pub mod par;
pub mod furnace;
pub mod parse;
pub mod probe;
pub mod render;
pub mod report;
pub mod rng;
pub mod scene;
pub mod testdata;
pub mod trace;
pub mod vk;

/// SPIR-V of every shader under `glsl/`, compiled by build.rs.
pub mod shaders {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));

    /// The SPIR-V bytes of `name` (a file name under `glsl/`).
    pub fn get(name: &str) -> Option<&'static [u8]> {
        SHADERS.iter().find(|(n, _)| *n == name).map(|(_, b)| *b)
    }
}
