//! The environment's arguments (`--env` and its drawing and precompute), shared by the
//! commands that light a scene.

use super::*;

/// Image-based light: the environment, how it is drawn, and its precompute.
#[derive(Args, Debug, Clone, Default)]
pub struct EnvArgs {
    /// The environment that lights the scene: an equirectangular Radiance .hdr or OpenEXR
    /// .exr file, `studio` (built in: a sky gradient and soft boxes), `uniform=R,G,B` (one
    /// radiance everywhere), or `none` (the constant --ambient only). Default: studio for
    /// the built-in `spheres` scene and for glTF files; none for the analytic `sphere`, the
    /// book's TKM models and the presets, which keep the book's constant ambient exactly.
    /// Given with a preset (or a book model), the ambient term reads the environment's
    /// irradiance instead of the constant.
    #[arg(long, value_name = "PATH|studio|uniform=R,G,B|none")]
    pub env: Option<String>,
    /// Multiplies the environment's radiance.
    #[arg(long, default_value_t = 1.0, value_name = "K", allow_hyphen_values = true)]
    pub env_intensity: f32,
    /// Turns the environment about +Y by this many degrees.
    #[arg(long, default_value_t = 0.0, value_name = "DEG", allow_hyphen_values = true)]
    pub env_rotation: f32,
    /// What is drawn behind the scene, in a pass of its own: env (the environment), blur
    /// (its prefiltered radiance at roughness 0.5), color=R,G,B, or transparent (alpha 0).
    /// The EXR's alpha stays the coverage either way. Default: env when the scene has an
    /// environment, else transparent.
    #[arg(long, value_name = "env|blur|color=R,G,B|transparent")]
    pub background: Option<crate::render::Background>,
    /// How the environment lights: split-sum (prefiltered specular + SH irradiance, the
    /// default) or reference[=N] (per-pixel Monte Carlo integration of the unfiltered
    /// environment with the same BRDF, N samples per pixel accumulated over frames with
    /// fixed seeds; default N = 1024).
    #[arg(long, value_name = "split-sum|reference[=N]", value_parser = parse_ibl)]
    pub ibl: Option<(crate::render::IblMode, Option<u32>)>,
    /// The environment's sun: auto moves a compact region that carries at least a fifth of
    /// the map's light (the shared sky's sun: 79%) into a directional light of the same
    /// irradiance and direction, fills its texels from around it and prefilters the rest
    /// (the split-sum lighting of standard and frostbite; not with --ibl reference); off
    /// prefilters the map as it is.
    #[arg(long, default_value = "auto", value_name = "auto|off", value_parser = parse_env_sun, action = clap::ArgAction::Set)]
    pub env_sun: bool,
    /// Shadow maps for the lights that cast shadows (every light unless its --light says
    /// shadows=off): cascades for directional lights, one map per spot light, six faces
    /// per point light, hard-edged as glTF's punctual lights are. Default: on for
    /// standard and frostbite, off for the book's models (their frames stay the book's).
    #[arg(long, value_name = "on|off", value_parser = parse_on_off)]
    pub shadows: Option<bool>,
    /// Texels per side of every shadow map layer: a power of two from 64 to 8192, or auto:
    /// 2048 on a GPU, 1024 on a CPU driver (lavapipe rasterizes every texel on the CPU).
    #[arg(long, default_value = "auto", value_name = "auto|N", value_parser = parse_shadow_map_size)]
    pub shadow_map_size: u32,
    /// Cascades of a directional light's shadow map, 1 to 4, split between the frame's
    /// nearest and farthest visible geometry (half logarithmic, half uniform).
    #[arg(long, default_value_t = crate::render::shadow::DEFAULT_CASCADES, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=4))]
    pub shadow_cascades: u32,
    /// What rasterizes the casters into the shadow maps: `hw` (the GPU's rasterizer, a
    /// depth-only pass per layer), `compute` (compute shaders; casters cut out by their
    /// alpha still go through the rasterizer), or `auto`: hw on a CPU driver, compute on
    /// a GPU (measured faster on the NVIDIA H100 and H200, whose rasterizer is a small
    /// GPU's). KAGAMI_SHADOW_RASTER sets the default (a CI job's, say).
    #[arg(long, default_value = "auto", value_enum, env = "KAGAMI_SHADOW_RASTER")]
    pub shadow_raster: crate::render::shadow::raster::ShadowRaster,
    /// Ambient and specular occlusion of the indirect light (environment or ambient,
    /// never punctual lights): `gtao` (Jimenez et al. 2016, with its multi-bounce fit and
    /// Lagarde's specular occlusion, min-combined with a glTF occlusion texture), `off`,
    /// or `show` (a debug view: the frame is GTAO's raw visibility as grey). Default:
    /// gtao for standard and frostbite, off for the book's models.
    #[arg(long, value_enum)]
    pub ao: Option<crate::render::AoMode>,
    /// GTAO's radius in world units (metres for glTF): surfaces farther than this from a
    /// point do not occlude it.
    #[arg(long, default_value_t = crate::render::ao::DEFAULT_AO_RADIUS, value_name = "R", value_parser = parse_ao_radius)]
    pub ao_radius: f32,
    /// The grid GTAO marches on: `half` (one cell of 2x2 pixels, upsampled depth-aware;
    /// the default) or `full` (every pixel).
    #[arg(long, default_value = "half", value_enum)]
    pub ao_resolution: crate::render::ao::AoResolution,
    /// Multi-scatter energy compensation of the corrected model's environment specular
    /// (Fdez-Aguera 2019): on (default) or off.
    #[arg(long, default_value = "on", value_name = "on|off", value_parser = parse_on_off, action = clap::ArgAction::Set)]
    pub multiscatter: bool,
    /// Folder of the prefiltered-environment cache (keyed by the image's content hash, the
    /// parameters, the shaders and the device), or `none`. Default:
    /// $XDG_CACHE_HOME/kagami/ibl or ~/.cache/kagami/ibl.
    #[arg(long, value_name = "DIR|none")]
    pub ibl_cache: Option<PathBuf>,
    /// Folder of the decoded-texture cache (a glTF's PNG/JPEG images decoded and mipped,
    /// keyed by the file's content hash, the mip rule and a version), or `none`. Default:
    /// $XDG_CACHE_HOME/kagami/textures or ~/.cache/kagami/textures.
    #[arg(long, value_name = "DIR|none")]
    pub texture_cache: Option<PathBuf>,
    /// What KTX2 textures' Basis Universal payloads (KHR_texture_basisu) are transcoded
    /// to: bc7 (kept compressed; decoded on the CPU for a device that cannot sample BC7),
    /// rgba8, or auto: rgba8 on the CPU driver (lavapipe decodes a BC7 block at every
    /// texel fetch), else bc7 [default: auto].
    #[arg(long, value_name = "auto|bc7|rgba8", value_enum)]
    pub basis_target: Option<BasisTargetArg>,
    /// Face size of the prefiltered cube's first mip: a power of two, at most 1024
    /// [default: the source's face size, at most 256].
    #[arg(long, value_name = "N", value_parser = parse_ibl_size)]
    pub ibl_size: Option<u32>,
    /// Mips (roughness levels) of the prefiltered cube [default: 5].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=16))]
    pub ibl_levels: Option<u32>,
    /// Importance samples per prefiltered texel [default: 1024].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=65536))]
    pub ibl_samples: Option<u32>,
}

impl EnvArgs {
    /// The occlusion settings these flags give frames of `shading`.
    pub fn ao_settings(&self, shading: crate::brdf::ShadingModel) -> crate::render::AoSettings {
        let default = if crate::render::ao_by_default(shading) { crate::render::AoMode::Gtao } else { crate::render::AoMode::Off };
        crate::render::AoSettings { mode: self.ao.unwrap_or(default), radius: self.ao_radius, resolution: self.ao_resolution }
    }
    /// The shadow settings these flags give frames of `shading`.
    pub fn shadow_settings(&self, shading: crate::brdf::ShadingModel) -> crate::render::ShadowSettings {
        crate::render::ShadowSettings { enabled: self.shadows.unwrap_or(crate::render::shadows_by_default(shading)), map_size: self.shadow_map_size, cascades: self.shadow_cascades, raster: self.shadow_raster }
    }
}
