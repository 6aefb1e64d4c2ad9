//! What decides a pipeline: the shading precision, the render path, the frame's key,
//! the material's maps and the light count, and how a key becomes specialization
//! constants.

use super::{gpu, AoMode, Error, FrameSettings, Result, CLEAR_COLOR};
use crate::brdf::ShadingModel;
use crate::vk::{self, ColorFormat, SpecConstants};

/// The arithmetic precision of the shading (brdf.glsl's `real`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, clap::ValueEnum)]
pub enum Precision {
    /// fp32 throughout (the default; what the mirror checks to 1e-4).
    #[default]
    #[value(alias = "fp32")]
    F32,
    /// fp16 BRDF arithmetic (`mesh.fp16.frag`), with light colours, the Smith visibility
    /// and D·Vis in fp32; needs the device's shaderFloat16.
    #[value(alias = "fp16")]
    F16,
}

impl Precision {
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F16 => "f16",
        }
    }

    /// The embedded name of `shader` (e.g. "mesh.frag") compiled at this precision.
    pub fn shader_name(self, shader: &str) -> String {
        crate::shader_variant::ShaderVariant { fp16: self == Precision::F16, ..crate::shader_variant::ShaderVariant::plain(shader) }.name()
    }

    /// Fails on a device that cannot run this precision.
    pub fn check(self, info: &vk::DeviceInfo) -> Result<()> {
        if self == Precision::F16 && !info.shader_float16 {
            return Err(Error::Unsupported(format!("--precision f16 needs the shaderFloat16 feature, which device '{}' lacks", info.name)));
        }
        Ok(())
    }
}

impl std::str::FromStr for Precision {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        crate::parse::value_enum(s)
    }
}

/// How a frame is shaded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum RenderPath {
    /// One pass: the fragment shader samples the material and runs the light loop.
    #[default]
    Forward,
    /// The visibility buffer (`visbuf`): a pass rasterizes depth and each pixel's triangle
    /// id, then compute passes rebuild the triangle's interpolants per pixel and shade
    /// them, one indirect dispatch per material over the tiles it covers. Single-sample,
    /// offscreen.
    Compute,
    /// The G-buffer path it replaced (`compute`): the fragment shader stores the shading
    /// inputs in four RGBA32F targets, a compute pass runs the light loop. Kept until a
    /// measurement on NVIDIA says whether it still wins anywhere.
    Gbuffer,
}

impl RenderPath {
    pub fn name(self) -> &'static str {
        match self {
            RenderPath::Forward => "forward",
            RenderPath::Compute => "compute",
            RenderPath::Gbuffer => "gbuffer",
        }
    }

    /// Whether the frame is shaded by a compute pass into a storage image (single-sample).
    pub fn is_compute(self) -> bool {
        self != RenderPath::Forward
    }
}

impl std::str::FromStr for RenderPath {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        crate::parse::value_enum(s)
    }
}

/// How the environment lights a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum IblMode {
    /// No environment: the scene's constant ambient (and no IBL code in the pipelines).
    #[default]
    Off,
    /// Split-sum specular and SH irradiance.
    SplitSum,
    /// Per-pixel Monte Carlo integration of the unfiltered environment (`--ibl reference`).
    Reference,
}

impl IblMode {
    pub fn name(self) -> &'static str {
        match self {
            IblMode::Off => "off",
            IblMode::SplitSum => "split-sum",
            IblMode::Reference => "reference",
        }
    }
}

/// What decides a pipeline: one pipeline is built per distinct key the scene uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct VariantKey {
    pub shading: ShadingModel,
    pub target: ColorFormat,
    /// Rasterization samples per pixel (1: no MSAA).
    pub samples: u32,
    /// Shading arithmetic precision.
    pub precision: Precision,
    /// Forward: the key's graphics pipelines shade. Compute: they fill the visibility
    /// buffer. Gbuffer: they fill the G-buffer.
    pub path: RenderPath,
    /// Shadow maps: lights with a layer are shadowed (spec constant HAS_SHADOWS).
    pub shadows: bool,
    /// Ambient occlusion of the indirect light (spec constants HAS_AO, AO_SHOW).
    pub ao: AoMode,
    /// Environment lighting.
    pub ibl: IblMode,
    /// Multi-scatter energy compensation.
    pub multiscatter: bool,
    /// The forward pass's fragment stage from a lean variant where one fits (the same
    /// frame; a faster pipeline build), or from the full shader.
    pub lean: bool,
}

impl VariantKey {
    /// A single-sample fp32 forward key.
    pub fn new(shading: ShadingModel, target: ColorFormat) -> VariantKey {
        VariantKey { shading, target, samples: 1, precision: Precision::F32, path: RenderPath::Forward, shadows: false, ao: AoMode::Off, ibl: IblMode::Off, multiscatter: true, lean: true }
    }

    /// The key a frame with `settings` is drawn with.
    pub fn of(settings: &FrameSettings) -> VariantKey {
        VariantKey {
            shading: settings.shading,
            target: settings.target,
            samples: settings.samples,
            precision: settings.precision,
            path: settings.path,
            shadows: settings.shadows.enabled,
            ao: settings.ao.mode,
            ibl: settings.ibl,
            multiscatter: settings.multiscatter,
            lean: settings.lean_shaders,
        }
    }
}

/// What decides a pipeline's fixed-function state and shader variant beyond the maps:
/// glTF's doubleSided (no culling), alphaMode (blending), unlit, and whether the mesh
/// has a COLOR_0 stream (the `.vcolor` shaders). Every pipeline has these, the
/// all-features one included: they change what is drawn, not only how fast.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct MaterialState {
    pub double_sided: bool,
    /// gpu::ALPHA_OPAQUE, ALPHA_MASK or ALPHA_BLEND.
    pub alpha_mode: u32,
    pub unlit: bool,
    pub vertex_color: bool,
    /// A texture reads TEXCOORD_1 and the mesh has it (the `.uv1` shaders, binding 2).
    pub uv1: bool,
    /// The instance's transform mirrors (negative determinant): its triangles wind
    /// clockwise on screen, so the pipeline's front face is clockwise.
    pub mirrored: bool,
    /// The material features of the table (src/features.rs) that are on, as bits in
    /// `features::FEATURES` order (`Material::feature_bits`): KHR_materials_ior /
    /// _specular where they differ from glTF's defaults, clearcoat, sheen. A state rather
    /// than a map switch: the all-features pipeline of default materials keeps them off,
    /// and so the plain fresnel_mix and the compute path's exact frame.
    pub features: u32,
}

impl MaterialState {
    /// The state of an instance: its material's, its mesh's streams, its transform's handedness.
    pub fn of_instance(scene: &crate::scene::Scene, inst: &crate::scene::Instance) -> MaterialState {
        let Some(m) = scene.materials.get(inst.material) else { return MaterialState::default() };
        let mirrored = glam::Mat3::from_mat4(inst.model_to_world).determinant() < 0.0;
        MaterialState { mirrored, ..MaterialState::of(m, scene.meshes.get(inst.mesh)) }
    }

    pub fn of(m: &crate::scene::Material, mesh: Option<&crate::scene::Mesh>) -> MaterialState {
        use crate::scene::AlphaMode;
        MaterialState {
            double_sided: m.double_sided,
            alpha_mode: match m.alpha_mode {
                AlphaMode::Opaque => gpu::ALPHA_OPAQUE,
                AlphaMode::Mask { .. } => gpu::ALPHA_MASK,
                AlphaMode::Blend => gpu::ALPHA_BLEND,
            },
            unlit: m.unlit,
            vertex_color: mesh.is_some_and(|m| m.colors.is_some()),
            uv1: mesh.is_some_and(|m| m.uv1.is_some()) && m.tex_coords.contains(&1),
            mirrored: false,
            features: m.feature_bits(),
        }
    }

    /// Blended after the opaque geometry (the forward pass only: the compute path's
    /// G-buffer holds one surface per pixel and draws BLEND as opaque).
    pub fn blends(&self, path: RenderPath) -> bool {
        self.alpha_mode == gpu::ALPHA_BLEND && path == RenderPath::Forward
    }

    /// KHR_materials_transmission is on (whichever path: the compute paths draw it opaque).
    pub fn transmits(&self) -> bool {
        self.features & crate::features::feature_bit("transmission") != 0
    }

    /// Drawn after the opaque geometry, back to front: blended, or transmissive (on the
    /// forward path, which copies the opaque frame for it: render/transmission.rs).
    pub fn late(&self, path: RenderPath) -> bool {
        self.blends(path) || (self.transmits() && path == RenderPath::Forward)
    }
}

/// Which of t0–t2 a material has: a specialized pipeline samples only those and uses the
/// factor (white, flat or zero) for the others; and the material's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MaterialVariant {
    pub albedo_map: bool,
    pub normal_map: bool,
    pub metallic_smooth_map: bool,
    pub occlusion_map: bool,
    pub emissive_map: bool,
    pub state: MaterialState,
    /// A texture has a KHR_texture_transform (true in the all-features pipeline, whose
    /// identity rows leave the UVs exactly as they are).
    pub texture_transform: bool,
}

impl MaterialVariant {
    /// The all-features variant: every map sampled (absent ones bound to the defaults),
    /// opaque, single-sided, lit, no vertex colours.
    pub const ALL: MaterialVariant =
        MaterialVariant { albedo_map: true, normal_map: true, metallic_smooth_map: true, occlusion_map: true, emissive_map: true, state: MaterialState { double_sided: false, alpha_mode: gpu::ALPHA_OPAQUE, unlit: false, vertex_color: false, uv1: false, mirrored: false, features: 0 }, texture_transform: true };

    pub fn of(m: &crate::scene::Material, mesh: Option<&crate::scene::Mesh>) -> MaterialVariant {
        MaterialVariant {
            albedo_map: m.albedo.is_some(),
            normal_map: m.normal.is_some(),
            metallic_smooth_map: m.metallic_smooth.is_some(),
            occlusion_map: m.occlusion.is_some(),
            emissive_map: m.emissive.is_some(),
            state: MaterialState::of(m, mesh),
            texture_transform: m.uv_transforms.iter().any(Option::is_some),
        }
    }

    /// The all-features maps with `state`.
    pub fn all_with(state: MaterialState) -> MaterialVariant {
        MaterialVariant { state, ..MaterialVariant::ALL }
    }
}

/// A pipeline: the frame's key, the material's maps, the light count the loop is
/// unrolled for (`None`: the all-features loop over LightCb.numLights), and whether the
/// loop handles point and spot lights (false: directional lights only).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    pub frame: VariantKey,
    pub material: MaterialVariant,
    pub lights: Option<u32>,
    pub punctual: bool,
}

impl PipelineKey {
    /// The all-features pipeline of a frame key (`--no-specialize`, the window's default).
    pub fn generic(frame: VariantKey) -> PipelineKey {
        PipelineKey::generic_with(frame, MaterialState::default())
    }

    /// The all-features pipeline for materials of `state`.
    pub fn generic_with(frame: VariantKey, state: MaterialState) -> PipelineKey {
        PipelineKey { frame, material: MaterialVariant::all_with(state), lights: None, punctual: true }
    }

    /// Packs the key into specialization constants (the only place that does).
    pub fn spec_constants(&self) -> SpecConstants {
        let output_max = match self.frame.target {
            // fp16's largest finite value: larger results saturate instead of becoming +Inf.
            ColorFormat::Rgba16f => 65504.0f32,
            ColorFormat::Rgba32f => f32::MAX,
        };
        let m = self.material;
        // -1: loop over LightCb.numLights (mesh.frag, LIGHT_COUNT).
        let lights = self.lights.map_or(-1i32, |n| n.min(gpu::MAX_LIGHTS as u32) as i32);
        let mut spec = vec![
            (gpu::SPEC_SHADING_MODEL, self.frame.shading.id()),
            (gpu::SPEC_OUTPUT_MAX, output_max.to_bits()),
            (gpu::SPEC_HAS_ALBEDO_MAP, m.albedo_map as u32),
            (gpu::SPEC_HAS_NORMAL_MAP, m.normal_map as u32),
            (gpu::SPEC_HAS_METALLIC_SMOOTH_MAP, m.metallic_smooth_map as u32),
            (gpu::SPEC_LIGHT_COUNT, lights as u32),
            (gpu::SPEC_HAS_OCCLUSION_MAP, m.occlusion_map as u32),
            (gpu::SPEC_HAS_EMISSIVE_MAP, m.emissive_map as u32),
            (gpu::SPEC_CLEAR_COLOR[0], CLEAR_COLOR[0].to_bits()),
            (gpu::SPEC_CLEAR_COLOR[1], CLEAR_COLOR[1].to_bits()),
            (gpu::SPEC_CLEAR_COLOR[2], CLEAR_COLOR[2].to_bits()),
            (gpu::SPEC_CLEAR_COLOR[3], CLEAR_COLOR[3].to_bits()),
            (gpu::SPEC_HAS_ENV, (self.frame.ibl != IblMode::Off) as u32),
            (gpu::SPEC_MULTISCATTER, self.frame.multiscatter as u32),
            (gpu::SPEC_IBL_REFERENCE, (self.frame.ibl == IblMode::Reference) as u32),
            (gpu::SPEC_HAS_SHADOWS, self.frame.shadows as u32),
            (gpu::SPEC_HAS_AO, self.frame.ao.enabled() as u32),
            (gpu::SPEC_AO_SHOW, (self.frame.ao == AoMode::Show) as u32),
            (gpu::SPEC_HAS_PUNCTUAL_LIGHTS, self.punctual as u32),
            (gpu::SPEC_DOUBLE_SIDED, m.state.double_sided as u32),
            (gpu::SPEC_ALPHA_MODE, m.state.alpha_mode),
            (gpu::SPEC_UNLIT, m.state.unlit as u32),
            (gpu::SPEC_HAS_TEXTURE_TRANSFORM, m.texture_transform as u32),
        ];
        // Every switch of the table of material features (src/features.rs).
        for (k, f) in crate::features::FEATURES.iter().enumerate() {
            if let Some((_, id)) = f.spec {
                spec.push((id, (m.state.features >> k) & 1));
            }
        }
        SpecConstants(spec)
    }

    /// A shading pipeline's description: model, target, maps, lights and glTF state (the
    /// forward pass's, and the visibility buffer's per-material shading pipelines').
    pub fn describe_forward(&self) -> String {
        let m = self.material;
        let maps: Vec<&str> = [(m.albedo_map, "t0"), (m.normal_map, "t1"), (m.metallic_smooth_map, "t2"), (m.occlusion_map, "t3"), (m.emissive_map, "t4")].iter().filter(|(on, _)| *on).map(|(_, n)| *n).collect();
        let mut lights = self.lights.map_or("n lights (loop)".to_string(), |n| format!("{n} lights"));
        if self.punctual && self.lights.is_some() {
            lights += " (point/spot)";
        }
        let msaa = if self.frame.samples > 1 { format!(" msaa {}", self.frame.samples) } else { String::new() };
        let (tags, gltf) = self.describe_tags();
        // (The glTF state twice, as the forward pipelines were always listed.)
        let fp16 = format!("{tags}{gltf}");
        format!("{}/{:?}{msaa}{fp16} maps [{}] {lights}{gltf}", self.frame.shading.name(), self.frame.target, maps.join(" "))
    }

    /// The precision, environment and glTF parts of a description.
    fn describe_tags(&self) -> (String, String) {
        let m = self.material;
        let fp16 = if self.frame.precision == Precision::F16 { " fp16" } else { "" };
        let st = m.state;
        let mut gltf: String = [(st.double_sided, " double-sided"), (st.alpha_mode == gpu::ALPHA_MASK, " mask"), (st.alpha_mode == gpu::ALPHA_BLEND, " blend"), (st.unlit, " unlit"), (st.vertex_color, " vertex-colour"), (st.uv1, " texcoord1"), (st.mirrored, " mirrored"), (m.texture_transform && self.lights.is_some(), " uv-transform")]
            .iter()
            .filter(|(on, _)| *on)
            .map(|(_, n)| *n)
            .collect();
        for (k, f) in crate::features::FEATURES.iter().enumerate() {
            if st.features & (1 << k) != 0 {
                gltf += &format!(" {}", f.tag);
            }
        }
        if !gltf.is_empty() {
            gltf = format!(" [{}]", gltf.trim());
        }
        let ibl = match self.frame.ibl {
            IblMode::Off => String::new(),
            m => format!(" ibl {}", m.name()),
        };
        (format!("{fp16}{ibl}{}", if self.frame.multiscatter { "" } else { " no-multiscatter" }), gltf)
    }

    pub fn describe(&self) -> String {
        let m = self.material;
        let maps: Vec<&str> = [(m.albedo_map, "t0"), (m.normal_map, "t1"), (m.metallic_smooth_map, "t2"), (m.occlusion_map, "t3"), (m.emissive_map, "t4")].iter().filter(|(on, _)| *on).map(|(_, n)| *n).collect();
        let (_, gltf) = self.describe_tags();
        match self.frame.path {
            RenderPath::Forward => self.describe_forward(),
            // The visibility pass writes triangle ids (its maps: alphaMode MASK's albedo).
            RenderPath::Compute => format!("visibility {} maps [{}]{gltf}", self.frame.shading.name(), maps.join(" ")),
            // The G-buffer pass has no light loop and does not write the target.
            RenderPath::Gbuffer => format!("gbuffer {} maps [{}]{}{gltf}", self.frame.shading.name(), maps.join(" "), if self.punctual { " (eye distance)" } else { "" }),
        }
    }
}
