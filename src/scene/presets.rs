//! The chapter's samples as presets: shading model, lights, ambient, camera per model,
//! frame size and colour handling, from the samples' main.cpp (book-assets/README.md).

use super::load::{book_07_02_lights, BOOK_FAR, BOOK_FOV_Y_DEG, BOOK_NEAR};
use super::{tkm::lh_to_rh, Camera, Light, Scene};
use crate::brdf::ShadingModel;
use glam::{Mat4, Vec3};

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Preset {
    #[value(name = "07_01", alias = "7_1")]
    S07_01,
    #[value(name = "07_02", alias = "7_2")]
    S07_02,
    #[value(name = "07_03", alias = "7_3")]
    S07_03,
}

impl std::str::FromStr for Preset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        crate::parse::value_enum(s)
    }
}

/// The shading model a model file is drawn with when neither --shading nor --preset
/// says: the book's models (`.tkm`) the samples' final one (Sample_07_03's, disney; with
/// book colour, as `output::default_color` gives it), under the samples' lights and
/// ambient that the loader gives them (load.rs), as the book's engine drew them: glTF's
/// standard BRDF under those lights, with no environment, leaves a metal such as the
/// lantern nearly black (mean 15/255 over its pixels, the sample 44). glTF files and the
/// built-in scenes: standard.
pub fn default_shading(scene_name: &str) -> ShadingModel {
    let ext = std::path::Path::new(scene_name).extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("tkm") => ShadingModel::Disney,
        _ => ShadingModel::Standard,
    }
}

/// The book's frame size.
pub const BOOK_SIZE: (u32, u32) = (1280, 720);
/// Sample_07_01 draws its model scaled by 9.
const SAMPLE_07_01_SCALE: f32 = 9.0;

impl Preset {
    pub fn shading(self) -> ShadingModel {
        match self {
            Preset::S07_01 => ShadingModel::Lambert,
            Preset::S07_02 => ShadingModel::Simple,
            Preset::S07_03 => ShadingModel::Disney,
        }
    }

    /// Sets the sample's lights, ambient and camera on `scene`. The camera comes from the
    /// model's name (monster/sample, human, lantern); other models keep their framing.
    /// Returns a note when the model is not one the sample knows.
    pub fn apply(self, scene: &mut Scene) -> Option<String> {
        let book_camera = |eye: Vec3, target: Vec3| Camera {
            eye: lh_to_rh(eye),
            target: lh_to_rh(target),
            up: Vec3::Y,
            fov_y_deg: BOOK_FOV_Y_DEG,
            near: BOOK_NEAR,
            far: BOOK_FAR,
        };
        let name = scene.name.to_ascii_lowercase();
        match self {
            Preset::S07_01 => {
                let dirs = [Vec3::new(1.0, -1.0, -1.0), Vec3::new(1.0, 1.0, -1.0), Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 0.0)];
                let colors = [5.8, 0.8, 1.2, 1.2];
                scene.lights = dirs
                    .iter()
                    .zip(colors)
                    .map(|(d, c)| Light::directional(lh_to_rh(*d).normalize(), Vec3::splat(c)))
                    .collect();
                // Declared by the sample; its shader does not add it.
                scene.ambient = Vec3::splat(0.6);
                for inst in &mut scene.instances {
                    inst.model_to_world = Mat4::from_scale(Vec3::splat(SAMPLE_07_01_SCALE)) * inst.model_to_world;
                }
                scene.camera = book_camera(Vec3::new(0.0, 400.0, 1000.0), Vec3::new(0.0, 400.0, 0.0));
                (!(name.contains("monster") || name.contains("sample"))).then(|| format!("preset 07_01 was made for the monster (sample.tkm), not '{}'", scene.name))
            }
            Preset::S07_02 | Preset::S07_03 => {
                scene.lights = book_07_02_lights();
                scene.ambient = Vec3::splat(0.4);
                let cam = if name.contains("monster") {
                    Some((Vec3::new(0.0, 85.0, 50.0), Vec3::new(0.0, 85.0, 0.0)))
                } else if name.contains("human") {
                    Some((Vec3::new(0.0, 160.0, 50.0), Vec3::new(0.0, 160.0, 0.0)))
                } else if name.contains("lantern") {
                    Some((Vec3::new(0.0, 50.0, 120.0), Vec3::new(0.0, 50.0, 0.0)))
                } else {
                    None
                };
                match cam {
                    Some((eye, target)) => {
                        scene.camera = book_camera(eye, target);
                        None
                    }
                    None => Some(format!("the samples have no camera for '{}': it keeps an automatic framing", scene.name)),
                }
            }
        }
    }
}
