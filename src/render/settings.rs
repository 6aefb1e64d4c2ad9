//! What one frame is drawn with (`FrameSettings`) and the settings parsed from the
//! command line's words (`--background`).

use super::ao::{AoMode, AoSettings};
use super::shadow::ShadowSettings;
use super::{display, ibl, Clustering, IblMode, Precision, RenderPath};
use crate::brdf::ShadingModel;
use crate::output::ColorMode;
use crate::vk::ColorFormat;

/// Settings of one frame.
#[derive(Clone, Copy, Debug)]
pub struct FrameSettings {
    pub shading: ShadingModel,
    pub color: ColorMode,
    pub width: u32,
    pub height: u32,
    pub target: ColorFormat,
    /// Build pipelines specialized to each material's maps and the light count (the
    /// default), or only the all-features one (`--no-specialize`).
    pub specialize: bool,
    /// Forward pipelines from the lean mesh.frag variants where one fits (build.rs's
    /// LEAN_VARIANTS), or always from the full shader (`--full-shaders`).
    pub lean_shaders: bool,
    /// MSAA samples per pixel: 1 (off), 2, 4 or 8, as the device supports.
    pub samples: u32,
    /// Shading arithmetic precision (`--precision`).
    pub precision: Precision,
    /// Forward, or the G-buffer + compute shading path (single-sample only).
    pub path: RenderPath,
    /// Environment lighting (the scene's `environment` says which one).
    pub ibl: IblMode,
    /// Multi-scatter energy compensation (`--multiscatter`).
    pub multiscatter: bool,
    /// What is drawn where the scene does not cover the frame.
    pub background: Background,
    /// Precompute parameters of the environment.
    pub ibl_params: ibl::IblParams,
    /// `--ibl reference`: samples per pixel in all (accumulated over frames).
    pub reference_samples: u32,
    /// What the frame is read back as: None, the linear colour image copied as it is
    /// (converted on the CPU); Some, what the GPU's display pass writes (render/display.rs).
    pub outputs: Option<display::Outputs>,
    /// Whether point and spot lights are shaded through the cluster lists (`--clusters`).
    pub clusters: Clustering,
    /// Shadow maps (`--shadows`, `--shadow-map-size`, `--shadow-cascades`).
    pub shadows: ShadowSettings,
    /// Ambient occlusion (`--ao`, `--ao-radius`).
    pub ao: AoSettings,
    /// The texture levels uploaded (`--texture-levels`): every one, or those the
    /// frame's own camera reaches.
    pub texture_levels: super::TextureLevels,
}

impl FrameSettings {
    /// Settings of a `width`x`height` single-sample fp32-shaded forward frame of
    /// `shading`, specialized, with no environment.
    pub fn new(shading: ShadingModel, color: ColorMode, width: u32, height: u32, target: ColorFormat) -> FrameSettings {
        FrameSettings {
            shading,
            color,
            width,
            height,
            target,
            specialize: true,
            lean_shaders: true,
            samples: 1,
            precision: Precision::F32,
            path: RenderPath::Forward,
            ibl: IblMode::Off,
            multiscatter: true,
            background: Background::Transparent,
            ibl_params: ibl::IblParams::default(),
            reference_samples: DEFAULT_REFERENCE_SAMPLES,
            outputs: None,
            clusters: Clustering::Auto,
            shadows: ShadowSettings { enabled: shadows_by_default(shading), ..ShadowSettings::ON },
            ao: AoSettings { mode: if ao_by_default(shading) { AoMode::Gtao } else { AoMode::Off }, ..AoSettings::ON },
            texture_levels: super::TextureLevels::All,
        }
    }
}

/// Whether `shading` draws shadows unless told: the corrected models (standard,
/// frostbite) do; the book's models do not, so that the chapter's frames stay its own.
pub fn shadows_by_default(shading: ShadingModel) -> bool {
    matches!(shading, ShadingModel::Standard | ShadingModel::Frostbite)
}

/// Whether `shading` has ambient occlusion unless told: the corrected models (standard,
/// frostbite) do; the book's models do not, so that the chapter's frames stay its own.
pub fn ao_by_default(shading: ShadingModel) -> bool {
    matches!(shading, ShadingModel::Standard | ShadingModel::Frostbite)
}

/// `--ibl reference` without a count: 1024 samples per pixel (two directions each, GGX
/// and cosine), where the Monte Carlo noise of a rough surface under the sample sky is
/// below the split sum's error (docs/ibl.md).
pub const DEFAULT_REFERENCE_SAMPLES: u32 = 1024;
/// Samples per pixel one reference frame takes (more per frame: fewer submissions, but a
/// longer single dispatch, which a desktop driver's watchdog may stop).
pub const REFERENCE_SAMPLES_PER_FRAME: u32 = 64;

/// `--background`: what the background pass draws behind the scene (alpha keeps the
/// coverage either way).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Background {
    /// Nothing: the clear colour, transparent black (the PNG keeps alpha 0 there).
    #[default]
    Transparent,
    /// The environment, unfiltered.
    Env,
    /// The environment's prefiltered radiance at BLUR_ROUGHNESS.
    Blur,
    /// A constant linear colour.
    Color([f32; 3]),
}

impl std::str::FromStr for Background {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "env" => Ok(Background::Env),
            "blur" => Ok(Background::Blur),
            "transparent" => Ok(Background::Transparent),
            _ => {
                let Some(c) = s.strip_prefix("color=") else {
                    return Err(format!("'{s}' is not env, blur, transparent or color=r,g,b"));
                };
                let v: std::result::Result<Vec<f32>, _> = c.split(',').map(|x| x.trim().parse::<f32>()).collect();
                match v.as_deref() {
                    Ok([g]) if g.is_finite() && *g >= 0.0 => Ok(Background::Color([*g; 3])),
                    Ok([r, g, b]) if [r, g, b].iter().all(|x| x.is_finite() && **x >= 0.0) => Ok(Background::Color([*r, *g, *b])),
                    _ => Err(format!("'{s}': color= takes one grey value or r,g,b, finite and >= 0")),
                }
            }
        }
    }
}
