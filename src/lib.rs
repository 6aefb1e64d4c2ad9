//! kagami: a physically based renderer on raw Vulkan that reproduces, then corrects,
//! the PBR chapter of a shader textbook.

pub mod app;
pub mod brdf;
pub mod cache_folder;
pub mod cli;
pub mod diag;
/// The one table of material features (issue 22): each texture slot of the material
/// descriptor set and each feature's specialization constant are defined here, once.
/// What follows from it:
/// - the material set's descriptor layout (render/renderer.rs) and its writes
///   (render/resources.rs), through `gpu::MATERIAL_TEXTURE_BINDINGS` and
///   `gpu::MATERIAL_SAMPLER_BINDINGS`;
/// - the default texel of an absent slot (render/resources.rs) and its colour space;
/// - `scene::MATERIAL_TEXTURES`, the length of every per-slot array of a material;
/// - the GLSL defines: build.rs includes this file and writes
///   `OUT_DIR/glsl/material_features.glsl` (BINDING_* of every slot, SPEC_ID_* of every
///   constant), which `bindings.glsl` and `specialization.glsl` include;
/// - the features the lean variants bake off (build.rs's BAKED_* list and
///   render/renderer.rs's `lean_tag`, through src/shader_variant.rs).
///
/// Plain data with no imports: build.rs compiles it into the build script as well.
/// tests/reflect.rs checks every entry against the reflected SPIR-V.
///
/// (Its doc lives here: build.rs includes the file itself, where an inner doc comment cannot stand.)
pub mod features;
pub mod output;
pub mod par;
pub mod furnace;
pub mod parse;
pub mod probe;
pub mod render;
pub mod report;
pub mod rng;
pub mod scene;
/// The embedded shader variants (file, vertex streams, precision, baked constants) and
/// their names: build.rs includes the file to compile them, the renderer builds the same
/// values to pick them.
pub mod shader_variant;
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
