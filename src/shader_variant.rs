// One embedded shader variant: which file under glsl/, which vertex streams it reads,
// its precision, and the constants a lean variant bakes in. build.rs compiles every
// variant `ShaderVariant::all` lists under the name `ShaderVariant::name` gives, with the
// defines `ShaderVariant::defines` gives; the renderer picks its stages by building the
// same value (render/renderer.rs), so a name is never spelled by hand on either side.
//
// Plain data with no imports but the table of material features (`super::features`):
// build.rs includes this file beside src/features.rs.

/// The shading models of brdf.glsl as the lean variants name them, indexed by the
/// SHADING_MODEL constant's value, with the GLSL constant each bakes in.
pub const LEAN_MODELS: [(&str, &str); 5] = [("lambert", "SHADING_LAMBERT"), ("simple", "SHADING_SIMPLE"), ("disney", "SHADING_DISNEY"), ("standard", "SHADING_STANDARD"), ("frostbite", "SHADING_FROSTBITE")];

/// Shaders also built with KAGAMI_FP16 (fp16 shading arithmetic).
pub const FP16_VARIANTS: &[&str] = &["mesh.frag", "brdf_probe.comp", "shade_rgba16f.comp", "shade_rgba32f.comp", "visbuf_rgba16f.comp", "visbuf_rgba32f.comp"];
/// Shaders also built with KAGAMI_VERTEX_COLOR (glTF COLOR_0: one more vertex input and
/// interpolant, which meshes without colours do not pay for).
pub const VERTEX_COLOR_VARIANTS: &[&str] = &["mesh.vert", "mesh.frag", "gbuffer.frag", "vis.frag"];
/// Shaders also built with KAGAMI_TEXCOORD1 (glTF TEXCOORD_1, for textures whose texCoord
/// is 1).
pub const TEXCOORD1_VARIANTS: &[&str] = &["mesh.vert", "mesh.frag", "gbuffer.frag", "vis.frag"];
/// Shaders also built "lean": the shading model and whether an environment lights the
/// scene are baked in as constants, and the features whose code is largest (the Monte
/// Carlo IBL reference and the table's `lean_off` features) are baked off
/// (specialization.glsl's BAKED_*). Specialization constants fold the same code away
/// when a pipeline is built, but a driver that compiles at pipeline creation (lavapipe:
/// SPIR-V to NIR to LLVM) first reads and inlines all of it: the lean SPIR-V is a fifth
/// of the size and builds in a third of the time. A lean variant has no fp16 form.
pub const LEAN_VARIANTS: &[&str] = &["mesh.frag"];

/// What a lean variant bakes in: the shading model (an index of LEAN_MODELS) and whether
/// an environment lights the scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Baked {
    pub model: usize,
    pub env: bool,
}

impl Baked {
    /// Its tag in the embedded name: `lean-MODEL` or `lean-MODEL-env`.
    pub fn tag(self) -> String {
        let model = LEAN_MODELS.get(self.model).map_or("?", |m| m.0);
        format!("lean-{model}{}", if self.env { "-env" } else { "" })
    }

    /// Every lean form, in LEAN_MODELS' order, without and with the environment.
    pub fn all() -> Vec<Baked> {
        (0..LEAN_MODELS.len()).flat_map(|model| [false, true].map(|env| Baked { model, env })).collect()
    }
}

/// One embedded shader.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ShaderVariant<'a> {
    /// The file under glsl/ ("mesh.frag").
    pub file: &'a str,
    /// It reads glTF COLOR_0 (KAGAMI_VERTEX_COLOR).
    pub vertex_color: bool,
    /// It reads glTF TEXCOORD_1 (KAGAMI_TEXCOORD1).
    pub uv1: bool,
    /// fp16 shading arithmetic (KAGAMI_FP16).
    pub fp16: bool,
    /// The constants a lean variant bakes in (None: all left to specialization).
    pub baked: Option<Baked>,
}

impl<'a> ShaderVariant<'a> {
    /// The file as written: no variant defines.
    pub fn plain(file: &'a str) -> ShaderVariant<'a> {
        ShaderVariant { file, vertex_color: false, uv1: false, fp16: false, baked: None }
    }

    /// The embedded name: `STEM[.lean-MODEL[-env]][.vcolor][.uv1][.fp16].EXT`.
    pub fn name(&self) -> String {
        let (stem, ext) = self.file.rsplit_once('.').unwrap_or((self.file, ""));
        let mut name = stem.to_string();
        if let Some(b) = self.baked {
            name += ".";
            name += &b.tag();
        }
        for (on, tag) in [(self.vertex_color, ".vcolor"), (self.uv1, ".uv1"), (self.fp16, ".fp16")] {
            if on {
                name += tag;
            }
        }
        format!("{name}.{ext}")
    }

    /// The preprocessor definitions it is compiled with.
    pub fn defines(&self) -> Vec<(String, String)> {
        let mut d = Vec::new();
        if let Some(b) = self.baked {
            let model = LEAN_MODELS.get(b.model).map_or("SHADING_STANDARD", |m| m.1);
            d.push(("BAKED_SHADING_MODEL".to_string(), model.to_string()));
            d.push(("BAKED_HAS_ENV".to_string(), b.env.to_string()));
            d.push(("BAKED_IBL_REFERENCE".to_string(), "false".to_string()));
            for f in super::features::FEATURES.iter().filter(|f| f.lean_off) {
                if let Some((name, _)) = f.spec {
                    d.push((format!("BAKED_{name}"), "false".to_string()));
                }
            }
        }
        for (on, define) in [(self.vertex_color, "KAGAMI_VERTEX_COLOR"), (self.uv1, "KAGAMI_TEXCOORD1"), (self.fp16, "KAGAMI_FP16")] {
            if on {
                d.push((define.to_string(), "1".to_string()));
            }
        }
        d
    }

    /// Every variant of `file` that build.rs embeds: each subset of the stream variants
    /// and precision the file has, as written and in each lean form (those without fp16).
    pub fn all(file: &'a str) -> Vec<ShaderVariant<'a>> {
        let has = |list: &[&str]| list.contains(&file);
        let mut bakes = vec![None];
        if has(LEAN_VARIANTS) {
            bakes.extend(Baked::all().into_iter().map(Some));
        }
        let mut out = Vec::new();
        for baked in bakes {
            for vertex_color in [false, true] {
                for uv1 in [false, true] {
                    for fp16 in [false, true] {
                        let v = ShaderVariant { file, vertex_color, uv1, fp16, baked };
                        let wanted = (!vertex_color || has(VERTEX_COLOR_VARIANTS)) && (!uv1 || has(TEXCOORD1_VARIANTS)) && (!fp16 || (has(FP16_VARIANTS) && baked.is_none()));
                        if wanted {
                            out.push(v);
                        }
                    }
                }
            }
        }
        out
    }
}
