/// One texture of the material descriptor set: a sampled image and its sampler.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TextureSlot {
    /// Its name in messages and in its default texture's name.
    pub label: &'static str,
    /// The feature it belongs to (`MaterialFeature::name`).
    pub feature: &'static str,
    /// The GLSL define of the image's binding, and its number.
    pub texture_define: &'static str,
    /// The GLSL names of the image and of its sampler (declared in the generated file).
    pub texture_glsl: &'static str,
    pub sampler_glsl: &'static str,
    pub texture_binding: u32,
    /// The GLSL define of the sampler's binding, and its number.
    pub sampler_define: &'static str,
    pub sampler_binding: u32,
    /// What a material without this texture samples (RGBA8): the factors alone then
    /// give the value (white), or the unperturbed normal.
    pub default_texel: [u8; 4],
    /// Colour (read through an sRGB view) or data (linear).
    pub srgb: bool,
    /// The specialization constant that says whether the material has this texture
    /// (GLSL name, id), where there is one.
    pub has_map: Option<(&'static str, u32)>,
    /// Its name in `kagami inspect` and where its texture info sits in a glTF
    /// material's JSON.
    pub gltf: (&'static str, &'static [&'static str]),
    /// Whether a material with this texture needs its mesh's tangent frame (a
    /// tangent-space normal map).
    pub tangents: bool,
}

/// A material feature: a glTF extension or part of the core material.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MaterialFeature {
    pub name: &'static str,
    /// The glTF extension that brings it (None: the core material).
    pub extension: Option<&'static str>,
    /// Its specialization constant (GLSL name, id): off compiles its code out.
    pub spec: Option<(&'static str, u32)>,
    /// Whether the lean mesh.frag variants (build.rs) bake it off.
    pub lean_off: bool,
    /// Whether the G-buffer path shades it (false: forward and visibility buffer only;
    /// the G-buffer has no room for it, and its textures are not read there).
    pub gbuffer: bool,
    /// Its word in a pipeline's description (`--stats`, messages).
    pub tag: &'static str,
    /// Its factors in MaterialUb's `params` (one vec4 each, in this order, after the
    /// features before it): the GLSL define that names each (`Material::feature_params`
    /// gives their values).
    pub params: &'static [&'static str],
    /// Its factors as `kagami inspect` lists them from a glTF material's JSON.
    pub factors: &'static [Factor],
    /// Whether a material with its extension needs its mesh's tangent frame (a direction
    /// given in tangent space), texture or not.
    pub tangents: bool,
}

/// A factor of a material extension as a glTF file writes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Factor {
    /// Its name in `kagami inspect`.
    pub label: &'static str,
    /// The extension object it sits in, and its key there.
    pub extension: &'static str,
    pub key: &'static [&'static str],
    /// What the extension's specification gives without it.
    pub default: &'static str,
}

/// A `Factor` (the table's entries on one line each).
const fn factor(label: &'static str, extension: &'static str, key: &'static [&'static str], default: &'static str) -> Factor {
    Factor { label, extension, key, default }
}

/// A white texel: the factors alone.
const WHITE: [u8; 4] = [255, 255, 255, 255];
/// A tangent-space normal map's unperturbed normal (0, 0, 1).
const FLAT_NORMAL: [u8; 4] = [128, 128, 255, 255];
/// KHR_materials_anisotropy's default texel: direction (1, 0) (the tangent), strength 1.
const ANISOTROPY_ALONG_TANGENT: [u8; 4] = [255, 128, 255, 255];

/// Every texture slot, in the material's slot order (`Material::textures`, the
/// per-slot samplers, texture coordinates and transforms of `scene::Material`).
pub const SLOTS: [TextureSlot; 17] = [
    TextureSlot { label: "albedo", feature: "core", texture_define: "BINDING_ALBEDO", texture_glsl: "g_albedo", sampler_glsl: "g_sampler", texture_binding: 0, sampler_define: "BINDING_SAMPLER", sampler_binding: 3, default_texel: WHITE, srgb: true, has_map: Some(("HAS_ALBEDO_MAP", 2)), gltf: ("base colour", &["pbrMetallicRoughness", "baseColorTexture"]), tangents: false },
    TextureSlot { label: "normal", feature: "core", texture_define: "BINDING_NORMAL", texture_glsl: "g_normalMap", sampler_glsl: "g_normalSampler", texture_binding: 1, sampler_define: "BINDING_NORMAL_SAMPLER", sampler_binding: 6, default_texel: FLAT_NORMAL, srgb: false, has_map: Some(("HAS_NORMAL_MAP", 3)), gltf: ("normal", &["normalTexture"]), tangents: true },
    // White: the metallic and smoothness factors alone (R and A).
    TextureSlot { label: "metallic-smooth", feature: "core", texture_define: "BINDING_METALLIC_SMOOTH", texture_glsl: "g_metallicSmoothMap", sampler_glsl: "g_metallicSmoothSampler", texture_binding: 2, sampler_define: "BINDING_METALLIC_SMOOTH_SAMPLER", sampler_binding: 7, default_texel: WHITE, srgb: false, has_map: Some(("HAS_METALLIC_SMOOTH_MAP", 4)), gltf: ("metallic-roughness", &["pbrMetallicRoughness", "metallicRoughnessTexture"]), tangents: false },
    TextureSlot { label: "occlusion", feature: "core", texture_define: "BINDING_OCCLUSION", texture_glsl: "g_occlusionMap", sampler_glsl: "g_occlusionSampler", texture_binding: 4, sampler_define: "BINDING_OCCLUSION_SAMPLER", sampler_binding: 8, default_texel: WHITE, srgb: false, has_map: Some(("HAS_OCCLUSION_MAP", 6)), gltf: ("occlusion", &["occlusionTexture"]), tangents: false },
    // White: the emissive factor alone then gives the emission.
    TextureSlot { label: "emissive", feature: "core", texture_define: "BINDING_EMISSIVE", texture_glsl: "g_emissiveMap", sampler_glsl: "g_emissiveSampler", texture_binding: 5, sampler_define: "BINDING_EMISSIVE_SAMPLER", sampler_binding: 9, default_texel: WHITE, srgb: true, has_map: Some(("HAS_EMISSIVE_MAP", 7)), gltf: ("emissive", &["emissiveTexture"]), tangents: false },
    // White: the clearcoat factors alone (intensity in R, roughness in G).
    TextureSlot { label: "clearcoat", feature: "clearcoat", texture_define: "BINDING_CLEARCOAT", texture_glsl: "g_clearcoatMap", sampler_glsl: "g_clearcoatSampler", texture_binding: 11, sampler_define: "BINDING_CLEARCOAT_SAMPLER", sampler_binding: 14, default_texel: WHITE, srgb: false, has_map: None, gltf: ("clearcoat", &["extensions", "KHR_materials_clearcoat", "clearcoatTexture"]), tangents: false },
    TextureSlot { label: "clearcoat roughness", feature: "clearcoat", texture_define: "BINDING_CLEARCOAT_ROUGHNESS", texture_glsl: "g_clearcoatRoughnessMap", sampler_glsl: "g_clearcoatRoughnessSampler", texture_binding: 12, sampler_define: "BINDING_CLEARCOAT_ROUGHNESS_SAMPLER", sampler_binding: 15, default_texel: WHITE, srgb: false, has_map: None, gltf: ("clearcoat roughness", &["extensions", "KHR_materials_clearcoat", "clearcoatRoughnessTexture"]), tangents: false },
    TextureSlot { label: "clearcoat normal", feature: "clearcoat", texture_define: "BINDING_CLEARCOAT_NORMAL", texture_glsl: "g_clearcoatNormalMap", sampler_glsl: "g_clearcoatNormalSampler", texture_binding: 13, sampler_define: "BINDING_CLEARCOAT_NORMAL_SAMPLER", sampler_binding: 16, default_texel: FLAT_NORMAL, srgb: false, has_map: None, gltf: ("clearcoat normal", &["extensions", "KHR_materials_clearcoat", "clearcoatNormalTexture"]), tangents: true },
    // White: the sheen factors alone.
    TextureSlot { label: "sheen colour", feature: "sheen", texture_define: "BINDING_SHEEN_COLOR", texture_glsl: "g_sheenColorMap", sampler_glsl: "g_sheenColorSampler", texture_binding: 17, sampler_define: "BINDING_SHEEN_COLOR_SAMPLER", sampler_binding: 19, default_texel: WHITE, srgb: true, has_map: None, gltf: ("sheen colour", &["extensions", "KHR_materials_sheen", "sheenColorTexture"]), tangents: false },
    TextureSlot { label: "sheen roughness", feature: "sheen", texture_define: "BINDING_SHEEN_ROUGHNESS", texture_glsl: "g_sheenRoughnessMap", sampler_glsl: "g_sheenRoughnessSampler", texture_binding: 18, sampler_define: "BINDING_SHEEN_ROUGHNESS_SAMPLER", sampler_binding: 20, default_texel: WHITE, srgb: false, has_map: None, gltf: ("sheen roughness", &["extensions", "KHR_materials_sheen", "sheenRoughnessTexture"]), tangents: false },
    // White: the transmission factor alone (R).
    TextureSlot { label: "transmission", feature: "transmission", texture_define: "BINDING_TRANSMISSION", texture_glsl: "g_transmissionMap", sampler_glsl: "g_transmissionSampler", texture_binding: 21, sampler_define: "BINDING_TRANSMISSION_SAMPLER", sampler_binding: 23, default_texel: WHITE, srgb: false, has_map: None, gltf: ("transmission", &["extensions", "KHR_materials_transmission", "transmissionTexture"]), tangents: false },
    // White: KHR_materials_volume's thickness factor alone (G).
    TextureSlot { label: "thickness", feature: "transmission", texture_define: "BINDING_THICKNESS", texture_glsl: "g_thicknessMap", sampler_glsl: "g_thicknessSampler", texture_binding: 22, sampler_define: "BINDING_THICKNESS_SAMPLER", sampler_binding: 24, default_texel: WHITE, srgb: false, has_map: None, gltf: ("thickness", &["extensions", "KHR_materials_volume", "thicknessTexture"]), tangents: false },
    // KHR_materials_anisotropy's direction (RG, tangent space, [0,1] for [-1,1]) and
    // strength (B): the default is +X at full strength, the factors alone.
    TextureSlot { label: "anisotropy", feature: "anisotropy", texture_define: "BINDING_ANISOTROPY", texture_glsl: "g_anisotropyMap", sampler_glsl: "g_anisotropySampler", texture_binding: 25, sampler_define: "BINDING_ANISOTROPY_SAMPLER", sampler_binding: 26, default_texel: ANISOTROPY_ALONG_TANGENT, srgb: false, has_map: None, gltf: ("anisotropy", &["extensions", "KHR_materials_anisotropy", "anisotropyTexture"]), tangents: false },
    // White: KHR_materials_iridescence's factor alone (R), and the thickness maximum (G).
    TextureSlot { label: "iridescence", feature: "iridescence", texture_define: "BINDING_IRIDESCENCE", texture_glsl: "g_iridescenceMap", sampler_glsl: "g_iridescenceSampler", texture_binding: 27, sampler_define: "BINDING_IRIDESCENCE_SAMPLER", sampler_binding: 29, default_texel: WHITE, srgb: false, has_map: None, gltf: ("iridescence", &["extensions", "KHR_materials_iridescence", "iridescenceTexture"]), tangents: false },
    TextureSlot { label: "iridescence thickness", feature: "iridescence", texture_define: "BINDING_IRIDESCENCE_THICKNESS", texture_glsl: "g_iridescenceThicknessMap", sampler_glsl: "g_iridescenceThicknessSampler", texture_binding: 28, sampler_define: "BINDING_IRIDESCENCE_THICKNESS_SAMPLER", sampler_binding: 30, default_texel: WHITE, srgb: false, has_map: None, gltf: ("iridescence thickness", &["extensions", "KHR_materials_iridescence", "iridescenceThicknessTexture"]), tangents: false },
    // White: KHR_materials_diffuse_transmission's factor alone (A), and its colour factor
    // alone (sRGB RGB).
    TextureSlot { label: "diffuse transmission", feature: "diffuse transmission", texture_define: "BINDING_DIFFUSE_TRANSMISSION", texture_glsl: "g_diffuseTransmissionMap", sampler_glsl: "g_diffuseTransmissionSampler", texture_binding: 31, sampler_define: "BINDING_DIFFUSE_TRANSMISSION_SAMPLER", sampler_binding: 33, default_texel: WHITE, srgb: false, has_map: None, gltf: ("diffuse transmission", &["extensions", "KHR_materials_diffuse_transmission", "diffuseTransmissionTexture"]), tangents: false },
    TextureSlot { label: "diffuse transmission colour", feature: "diffuse transmission", texture_define: "BINDING_DIFFUSE_TRANSMISSION_COLOR", texture_glsl: "g_diffuseTransmissionColorMap", sampler_glsl: "g_diffuseTransmissionColorSampler", texture_binding: 32, sampler_define: "BINDING_DIFFUSE_TRANSMISSION_COLOR_SAMPLER", sampler_binding: 34, default_texel: WHITE, srgb: true, has_map: None, gltf: ("diffuse transmission colour", &["extensions", "KHR_materials_diffuse_transmission", "diffuseTransmissionColorTexture"]), tangents: false },
];

/// Every material feature.
pub const FEATURES: [MaterialFeature; 8] = [
    MaterialFeature { name: "core", extension: None, spec: None, lean_off: false, gbuffer: true, tag: "", params: &[], factors: &[], tangents: false },
    // KHR_materials_ior and KHR_materials_specular: standard's dielectric Fresnel.
    MaterialFeature {
        name: "dielectric",
        extension: Some("KHR_materials_ior KHR_materials_specular"),
        spec: Some(("HAS_DIELECTRIC_PARAMS", 25)),
        lean_off: true,
        gbuffer: false,
        tag: "ior/specular",
        params: &["MATERIAL_SPECULAR", "MATERIAL_DIELECTRIC"],
        factors: &[factor("specular factor", "KHR_materials_specular", &["specularFactor"], "1"), factor("specular colour", "KHR_materials_specular", &["specularColorFactor"], "[1, 1, 1]")],
        tangents: false,
    },
    MaterialFeature {
        name: "clearcoat",
        extension: Some("KHR_materials_clearcoat"),
        spec: Some(("HAS_CLEARCOAT", 26)),
        lean_off: true,
        gbuffer: false,
        tag: "clearcoat",
        params: &["MATERIAL_CLEARCOAT"],
        factors: &[
            factor("clearcoat factor", "KHR_materials_clearcoat", &["clearcoatFactor"], "0"),
            factor("clearcoat roughness factor", "KHR_materials_clearcoat", &["clearcoatRoughnessFactor"], "0"),
            factor("clearcoat normal scale", "KHR_materials_clearcoat", &["clearcoatNormalTexture", "scale"], "1"),
        ],
        tangents: false,
    },
    MaterialFeature {
        name: "sheen",
        extension: Some("KHR_materials_sheen"),
        spec: Some(("HAS_SHEEN", 27)),
        lean_off: true,
        gbuffer: false,
        tag: "sheen",
        params: &["MATERIAL_SHEEN"],
        factors: &[factor("sheen colour factor", "KHR_materials_sheen", &["sheenColorFactor"], "[0, 0, 0]"), factor("sheen roughness factor", "KHR_materials_sheen", &["sheenRoughnessFactor"], "0")],
        tangents: false,
    },
    // KHR_materials_transmission with _volume and _dispersion: the forward pass only (it
    // reads the opaque frame's copy, render/transmission.rs); the compute paths draw
    // the surfaces opaque, warned.
    MaterialFeature {
        name: "transmission",
        extension: Some("KHR_materials_transmission KHR_materials_volume KHR_materials_dispersion"),
        spec: Some(("HAS_TRANSMISSION", 28)),
        lean_off: true,
        gbuffer: false,
        tag: "transmission",
        params: &["MATERIAL_TRANSMISSION", "MATERIAL_VOLUME"],
        factors: &[
            factor("transmission factor", "KHR_materials_transmission", &["transmissionFactor"], "0"),
            factor("thickness factor", "KHR_materials_volume", &["thicknessFactor"], "0"),
            factor("attenuation distance", "KHR_materials_volume", &["attenuationDistance"], "infinite"),
            factor("attenuation colour", "KHR_materials_volume", &["attenuationColor"], "[1, 1, 1]"),
        ],
        tangents: false,
    },
    // KHR_materials_anisotropy: the base's GGX lobe stretched along a direction.
    // KHR_materials_iridescence: a thin film over the base, in every Fresnel of the base.
    MaterialFeature {
        name: "iridescence",
        extension: Some("KHR_materials_iridescence"),
        spec: Some(("HAS_IRIDESCENCE", 30)),
        lean_off: true,
        gbuffer: false,
        tag: "iridescence",
        params: &["MATERIAL_IRIDESCENCE"],
        factors: &[
            factor("iridescence factor", "KHR_materials_iridescence", &["iridescenceFactor"], "0"),
            factor("iridescence ior", "KHR_materials_iridescence", &["iridescenceIor"], "1.3"),
            factor("iridescence thickness min", "KHR_materials_iridescence", &["iridescenceThicknessMinimum"], "100"),
            factor("iridescence thickness max", "KHR_materials_iridescence", &["iridescenceThicknessMaximum"], "400"),
        ],
        tangents: false,
    },
    MaterialFeature {
        name: "anisotropy",
        extension: Some("KHR_materials_anisotropy"),
        spec: Some(("HAS_ANISOTROPY", 29)),
        lean_off: true,
        gbuffer: false,
        tag: "anisotropy",
        params: &["MATERIAL_ANISOTROPY"],
        factors: &[factor("anisotropy strength", "KHR_materials_anisotropy", &["anisotropyStrength"], "0"), factor("anisotropy rotation", "KHR_materials_anisotropy", &["anisotropyRotation"], "0")],
        // Its direction is given in the tangent frame.
        tangents: true,
    },
    // KHR_materials_diffuse_transmission: a share of the dielectric's diffuse lobe
    // leaves through the back face (a Lambertian BTDF of its own colour), and light
    // from behind comes through it: lights, the environment, the ambient.
    MaterialFeature {
        name: "diffuse transmission",
        extension: Some("KHR_materials_diffuse_transmission"),
        spec: Some(("HAS_DIFFUSE_TRANSMISSION", 31)),
        lean_off: true,
        gbuffer: false,
        tag: "diffuse-transmission",
        params: &["MATERIAL_DIFFUSE_TRANSMISSION"],
        factors: &[
            factor("diffuse transmission factor", "KHR_materials_diffuse_transmission", &["diffuseTransmissionFactor"], "0"),
            factor("diffuse transmission colour factor", "KHR_materials_diffuse_transmission", &["diffuseTransmissionColorFactor"], "[1, 1, 1]"),
        ],
        tangents: false,
    },
];

/// The vec4s of every feature's factors in MaterialUb's `params`.
pub const PARAMS: usize = {
    let mut n = 0;
    let mut i = 0;
    while i < FEATURES.len() {
        n += FEATURES[i].params.len();
        i += 1;
    }
    n
};

/// The feature named `name`.
pub fn feature(name: &str) -> Option<&'static MaterialFeature> {
    FEATURES.iter().find(|f| f.name == name)
}

/// The slot whose texture binding is defined as `define` (for the gpu.rs constants).
pub const fn slot(define: &str) -> TextureSlot {
    let mut i = 0;
    while i < SLOTS.len() {
        if str_eq(SLOTS[i].texture_define, define) {
            return SLOTS[i];
        }
        i += 1;
    }
    panic!("no texture slot of that name");
}

/// The specialization constant id of feature `name`.
pub const fn spec_id(name: &str) -> u32 {
    let mut i = 0;
    while i < FEATURES.len() {
        if str_eq(FEATURES[i].name, name) {
            if let Some((_, id)) = FEATURES[i].spec {
                return id;
            }
        }
        i += 1;
    }
    panic!("no feature of that name with a specialization constant");
}

/// The has-map specialization constant id of the slot whose texture binding is `define`.
pub const fn has_map_id(define: &str) -> u32 {
    match slot(define).has_map {
        Some((_, id)) => id,
        None => panic!("the slot has no has-map constant"),
    }
}

/// The bit of feature `name` in a material's feature bits (`Material::feature_bits`,
/// `MaterialState::features`).
pub const fn feature_bit(name: &str) -> u32 {
    let mut i = 0;
    while i < FEATURES.len() {
        if str_eq(FEATURES[i].name, name) {
            return 1 << i;
        }
        i += 1;
    }
    panic!("no feature of that name");
}

/// The image bindings (`images: true`) or the sampler bindings of every slot, in slot order.
pub const fn slot_bindings(images: bool) -> [u32; SLOTS.len()] {
    let mut out = [0u32; SLOTS.len()];
    let mut i = 0;
    while i < SLOTS.len() {
        out[i] = if images { SLOTS[i].texture_binding } else { SLOTS[i].sampler_binding };
        i += 1;
    }
    out
}

pub const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The name the shaders include the table's defines by (build.rs writes the file into
/// OUT_DIR/glsl; the window's shader hot reload serves it from `glsl_defines`).
pub const GLSL_FILE: &str = "material_features.glsl";

/// The file of the material's texture and sampler declarations (generated as the defines).
pub const GLSL_TEXTURES_FILE: &str = "material_textures.glsl";

/// The file of the features' switches (specialization constants), which
/// specialization.glsl includes (generated as the defines).
pub const GLSL_SWITCHES_FILE: &str = "material_switches.glsl";

/// What build.rs writes to OUT_DIR/glsl/material_switches.glsl: for every feature with a
/// specialization constant, its switch `HAS_...` — a constant of the lean variants'
/// baking (`BAKED_HAS_...`, build.rs) where one is defined, else the constant, off by
/// default (the pipeline turns it on for a material that uses the feature).
pub fn glsl_switches() -> String {
    let mut s = String::from("// Generated by build.rs from src/features.rs (the table of material features): do not edit.\n");
    s += "#ifndef KAGAMI_MATERIAL_SWITCHES_GLSL\n#define KAGAMI_MATERIAL_SWITCHES_GLSL\n#include \"material_features.glsl\"\n";
    for f in &FEATURES {
        let Some((name, _)) = f.spec else { continue };
        let what = f.extension.unwrap_or("the core material");
        s += &format!("// {} ({what}).\n#ifdef BAKED_{name}\nconst bool {name} = BAKED_{name};\n#else\nlayout(constant_id = SPEC_ID_{name}) const bool {name} = false;\n#endif\n", f.name);
    }
    s += "#endif\n";
    s
}

/// Every slot's image and sampler declared in the material set (what build.rs writes
/// to OUT_DIR/glsl/material_textures.glsl): a shader that reads none of them keeps none
/// (the optimizer drops unread declarations).
pub fn glsl_textures() -> String {
    let mut s = String::from("// Generated by build.rs from src/features.rs (the table of material features): do not edit.\n");
    s += "#ifndef KAGAMI_MATERIAL_TEXTURES_GLSL\n#define KAGAMI_MATERIAL_TEXTURES_GLSL\n#include \"bindings.glsl\"\n";
    for slot in &SLOTS {
        s += &format!("layout(set = SET_MATERIAL, binding = {}) uniform texture2D {};\n", slot.texture_define, slot.texture_glsl);
        s += &format!("layout(set = SET_MATERIAL, binding = {}) uniform sampler {};\n", slot.sampler_define, slot.sampler_glsl);
    }
    s += "#endif\n";
    s
}

/// The GLSL that build.rs writes to OUT_DIR/glsl/material_features.glsl: a binding
/// define for every slot's image and sampler, a SPEC_ID_ define for every constant.
/// The path tracer's frame bit of the first feature after `core` (path_trace.comp's
/// PT_FLAGS): each feature in the table's order gets the next one, set when some
/// material of the scene has it (Material::has_own_feature), so that its code is compiled
/// out of a scene without it. The bits below are render/path/mod.rs's own FRAME_* bits.
pub const PATH_FEATURE_FIRST_BIT: u32 = 10;

/// The path tracer's frame bit of every feature but `core`, by name: its GLSL names are
/// FRAME_ANY_<NAME> (the bit) and PT_<NAME> (whether it is on), NAME upper-cased with
/// spaces as underscores.
pub fn path_feature_bits() -> impl Iterator<Item = (&'static MaterialFeature, u32)> {
    FEATURES.iter().filter(|f| f.name != "core").enumerate().map(|(k, f)| (f, 1u32 << (PATH_FEATURE_FIRST_BIT + k as u32)))
}

/// A feature's name as its GLSL names spell it ("diffuse transmission": DIFFUSE_TRANSMISSION).
pub fn glsl_name(feature: &MaterialFeature) -> String {
    feature.name.to_uppercase().replace(' ', "_")
}

pub fn glsl_defines() -> String {
    let mut s = String::from("// Generated by build.rs from src/features.rs (the table of material features): do not edit.\n");
    s += "#ifndef KAGAMI_MATERIAL_FEATURES_GLSL\n#define KAGAMI_MATERIAL_FEATURES_GLSL\n";
    s += &format!("#define MATERIAL_TEXTURES {}\n", SLOTS.len());
    for (k, slot) in SLOTS.iter().enumerate() {
        s += &format!("#define {} {}\n#define {} {}\n", slot.texture_define, slot.texture_binding, slot.sampler_define, slot.sampler_binding);
        s += &format!("#define TEX_{} {k}\n", slot.texture_define.trim_start_matches("BINDING_"));
        if let Some((name, id)) = slot.has_map {
            s += &format!("#define SPEC_ID_{name} {id}\n");
        }
    }
    for f in &FEATURES {
        if let Some((name, id)) = f.spec {
            s += &format!("#define SPEC_ID_{name} {id}\n");
        }
    }
    // MaterialUb's params: how many, and each feature's by name.
    s += &format!("#define MATERIAL_PARAMS {}\n", PARAMS.max(1));
    // Each also by its index (PARAM_name: the path tracer's PathMaterial.features).
    for (k, name) in FEATURES.iter().flat_map(|f| f.params.iter()).enumerate() {
        s += &format!("#define {name} materialUb.params[{k}]\n#define PARAM_{name} {k}\n");
    }
    // The path tracer's feature bits, and PATH_FEATURE_CONSTANTS: a `const bool PT_<NAME>`
    // for each, which path_trace.comp expands after its PT_FLAGS.
    let mut constants = String::new();
    for (f, bit) in path_feature_bits() {
        let name = glsl_name(f);
        s += &format!("#define FRAME_ANY_{name} {bit}u\n");
        constants += &format!(" const bool PT_{name} = (PT_FLAGS & FRAME_ANY_{name}) != 0u;");
    }
    s += &format!("#define PATH_FEATURE_CONSTANTS{constants}\n");
    s += "#endif\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every feature but `core` has its own path-tracer frame bit, within 32 bits, and
    /// the generated GLSL names each bit and its PT_ constant.
    #[test]
    fn path_feature_bits_are_distinct_and_named_in_the_glsl() {
        let bits: Vec<(String, u32)> = path_feature_bits().map(|(f, b)| (glsl_name(f), b)).collect();
        assert_eq!(bits.len(), FEATURES.len() - 1);
        let all = bits.iter().fold(0u32, |acc, (n, b)| {
            assert_eq!(b.count_ones(), 1, "{n}");
            assert_eq!(acc & b, 0, "{n} shares a bit");
            acc | b
        });
        assert!(all.trailing_zeros() >= PATH_FEATURE_FIRST_BIT);
        let glsl = glsl_defines();
        for (n, b) in &bits {
            assert!(glsl.contains(&format!("#define FRAME_ANY_{n} {b}u\n")), "{n}");
            assert!(glsl.contains(&format!("const bool PT_{n} = (PT_FLAGS & FRAME_ANY_{n}) != 0u;")), "{n}");
        }
        assert!(bits.iter().any(|(n, _)| n == "DIFFUSE_TRANSMISSION"));
    }

    #[test]
    fn bindings_and_constants_are_distinct_and_features_exist() {
        let mut bindings: Vec<u32> = SLOTS.iter().flat_map(|s| [s.texture_binding, s.sampler_binding]).collect();
        bindings.sort();
        let n = bindings.len();
        bindings.dedup();
        assert_eq!(bindings.len(), n, "two slots share a binding");
        let mut ids: Vec<u32> = SLOTS.iter().filter_map(|s| s.has_map.map(|h| h.1)).chain(FEATURES.iter().filter_map(|f| f.spec.map(|s| s.1))).collect();
        ids.sort();
        let n = ids.len();
        ids.dedup();
        assert_eq!(ids.len(), n, "two constants share an id");
        for s in &SLOTS {
            assert!(FEATURES.iter().any(|f| f.name == s.feature), "slot {} names no feature", s.label);
        }
        let glsl = glsl_defines();
        assert!(glsl.contains("#define BINDING_SHEEN_ROUGHNESS_SAMPLER 20\n") && glsl.contains("#define SPEC_ID_HAS_CLEARCOAT 26\n"), "{glsl}");
    }
}
