//! Compiles every shader under `glsl/` (not `glsl/include/`) to SPIR-V with shaderc
//! and embeds the result: `OUT_DIR/shaders.rs` holds one `(name, bytes)` entry per file.
//! A GLSL error fails the build with the compiler's `file:line: message` lines.

use std::fs;
use std::path::{Path, PathBuf};

/// The table of material features (the crate's own src/features.rs): its GLSL defines
/// and the features the lean variants bake off.
#[allow(dead_code)]
mod features {
    include!("src/features.rs");
}

/// One shader to compile: its source, the name of its SPIR-V, and its defines.
type Job<'a> = (&'a PathBuf, String, Vec<(String, String)>);

fn kind_of(path: &Path) -> Option<shaderc::ShaderKind> {
    match path.extension()?.to_str()? {
        "vert" => Some(shaderc::ShaderKind::Vertex),
        "frag" => Some(shaderc::ShaderKind::Fragment),
        "comp" => Some(shaderc::ShaderKind::Compute),
        _ => None,
    }
}

/// Shaders also built with KAGAMI_FP16 (fp16 shading arithmetic).
const FP16_VARIANTS: &[&str] = &["mesh.frag", "brdf_probe.comp", "shade_rgba16f.comp", "shade_rgba32f.comp", "visbuf_rgba16f.comp", "visbuf_rgba32f.comp"];
/// Shaders also built with KAGAMI_VERTEX_COLOR (glTF COLOR_0: one more vertex input and
/// interpolant, which meshes without colours do not pay for), as `NAME.vcolor.EXT`.
const VERTEX_COLOR_VARIANTS: &[&str] = &["mesh.vert", "mesh.frag", "gbuffer.frag", "vis.frag"];
/// Shaders also built with KAGAMI_TEXCOORD1 (glTF TEXCOORD_1, for textures whose texCoord
/// is 1), as `NAME.uv1.EXT`.
const TEXCOORD1_VARIANTS: &[&str] = &["mesh.vert", "mesh.frag", "gbuffer.frag", "vis.frag"];
/// Shaders also built "lean", as `NAME.lean-MODEL[-env].EXT`: the shading model and
/// whether an environment lights the scene are baked in as constants, and the features
/// whose code is largest (the Monte Carlo IBL reference, KHR_materials_ior/specular,
/// clearcoat, sheen) are baked off (specialization.glsl's BAKED_*). Specialization
/// constants fold the same code away when a pipeline is built, but a driver that compiles
/// at pipeline creation (lavapipe: SPIR-V to NIR to LLVM) first reads and inlines all of
/// it: the lean SPIR-V is a fifth of the size and builds in a third of the time.
const LEAN_VARIANTS: &[&str] = &["mesh.frag"];
/// The shading models of brdf.glsl, as the lean variants name them.
const LEAN_MODELS: [(&str, &str); 5] = [("lambert", "SHADING_LAMBERT"), ("simple", "SHADING_SIMPLE"), ("disney", "SHADING_DISNEY"), ("standard", "SHADING_STANDARD"), ("frostbite", "SHADING_FROSTBITE")];

/// Every lean variant: its tag and its BAKED_* definitions.
fn lean_variants() -> Vec<(String, Vec<(String, String)>)> {
    let mut out = Vec::new();
    for (model, constant) in LEAN_MODELS {
        for env in [false, true] {
            let tag = format!("lean-{model}{}", if env { "-env" } else { "" });
            let mut defines = vec![("BAKED_SHADING_MODEL".to_string(), constant.to_string()), ("BAKED_HAS_ENV".to_string(), env.to_string())];
            defines.push(("BAKED_IBL_REFERENCE".to_string(), "false".to_string()));
            for f in features::FEATURES.iter().filter(|f| f.lean_off) {
                let (name, _) = f.spec.expect("a feature lean variants bake off has a constant");
                defines.push((format!("BAKED_{name}"), "false".to_string()));
            }
            out.push((tag, defines));
        }
    }
    out
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let glsl = root.join("glsl");
    let include = glsl.join("include");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    println!("cargo:rerun-if-changed=glsl");
    println!("cargo:rerun-if-changed=src/features.rs");
    // The table's defines, where the include callback finds them before glsl/include.
    let generated = out.join("glsl");
    fs::create_dir_all(&generated).expect("OUT_DIR writable");
    fs::write(generated.join(features::GLSL_FILE), features::glsl_defines()).expect("OUT_DIR writable");
    fs::write(generated.join(features::GLSL_TEXTURES_FILE), features::glsl_textures()).expect("OUT_DIR writable");
    fs::write(generated.join(features::GLSL_SWITCHES_FILE), features::glsl_switches()).expect("OUT_DIR writable");

    let mut files: Vec<PathBuf> = fs::read_dir(&glsl)
        .expect("glsl/ exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| kind_of(p).is_some())
        .collect();
    files.sort();
    for entry in fs::read_dir(&include).expect("glsl/include/ exists").flatten() {
        println!("cargo:rerun-if-changed={}", entry.path().display());
    }

    let compiler = shaderc::Compiler::new().expect("shaderc initialises");
    let mut table = String::from("/// Every embedded shader: (file name, SPIR-V bytes).\npub static SHADERS: &[(&str, &[u8])] = &[\n");
    let mut failed = false;
    // Every shader once as written, and the shading shaders a second time in fp16
    // (brdf.glsl's KAGAMI_FP16), embedded as `NAME.fp16.EXT`.
    let mut jobs: Vec<Job> = Vec::new();
    // Every subset of the variants a shader has, in this order (fp16 last, so that
    // Precision::shader_name can append it): NAME.vcolor.uv1.fp16.EXT and the rest.
    let variants: [(&str, &str, &[&str]); 3] = [
        ("vcolor", "KAGAMI_VERTEX_COLOR", VERTEX_COLOR_VARIANTS),
        ("uv1", "KAGAMI_TEXCOORD1", TEXCOORD1_VARIANTS),
        ("fp16", "KAGAMI_FP16", FP16_VARIANTS),
    ];
    for path in &files {
        let name = path.file_name().and_then(|n| n.to_str()).expect("utf-8 shader name").to_string();
        let (stem, ext) = name.rsplit_once('.').expect("shader names have an extension");
        let own: Vec<(&str, &str)> = variants.iter().filter(|v| v.2.contains(&name.as_str())).map(|v| (v.0, v.1)).collect();
        // The baked forms (none, then LEAN_VARIANTS' for mesh.frag), each with every subset
        // of the stream variants; a baked form has no fp16 variant.
        let mut bakes: Vec<(String, Vec<(String, String)>)> = vec![(String::new(), Vec::new())];
        if LEAN_VARIANTS.contains(&name.as_str()) {
            bakes.extend(lean_variants());
        }
        for (bake_tag, bake_defines) in &bakes {
            for mask in 0..(1u32 << own.len()) {
                let chosen: Vec<(&str, &str)> = own.iter().enumerate().filter(|(k, _)| mask & (1 << k) != 0).map(|(_, v)| *v).collect();
                if !bake_tag.is_empty() && chosen.iter().any(|c| c.0 == "fp16") {
                    continue;
                }
                let tags: Vec<&str> = std::iter::once(bake_tag.as_str()).filter(|t| !t.is_empty()).chain(chosen.iter().map(|c| c.0)).collect();
                let full = if tags.is_empty() { name.clone() } else { format!("{stem}.{}.{ext}", tags.join(".")) };
                let mut defines = bake_defines.clone();
                defines.extend(chosen.iter().map(|c| (c.1.to_string(), "1".to_string())));
                jobs.push((path, full, defines));
            }
        }
    }
    for (path, name, defines) in jobs {
        let source = fs::read_to_string(path).expect("shader readable");
        let mut options = shaderc::CompileOptions::new().expect("shaderc options");
        for (d, value) in &defines {
            options.add_macro_definition(d, Some(value));
        }
        options.set_target_env(shaderc::TargetEnv::Vulkan, shaderc::EnvVersion::Vulkan1_3 as u32);
        options.set_optimization_level(shaderc::OptimizationLevel::Performance);
        options.set_generate_debug_info();
        options.set_warnings_as_errors();
        let include_dir = include.clone();
        let generated_dir = generated.clone();
        options.set_include_callback(move |requested, _ty, _from, _depth| {
            let own = generated_dir.join(requested);
            let p = if own.is_file() { own } else { include_dir.join(requested) };
            fs::read_to_string(&p)
                .map(|content| shaderc::ResolvedInclude { resolved_name: p.display().to_string(), content })
                .map_err(|e| format!("{}: {e}", p.display()))
        });
        let display = match defines.is_empty() {
            false => format!("glsl/{} (with {})", path.file_name().and_then(|n| n.to_str()).unwrap_or("?"), defines.iter().map(|(d, v)| format!("{d}={v}")).collect::<Vec<_>>().join(", ")),
            true => format!("glsl/{name}"),
        };
        match compiler.compile_into_spirv(&source, kind_of(path).expect("filtered"), &display, "main", Some(&options)) {
            Ok(artifact) => {
                let spv = out.join(format!("{name}.spv"));
                fs::write(&spv, artifact.as_binary_u8()).expect("OUT_DIR writable");
                table.push_str(&format!("    ({name:?}, include_bytes!({:?})),\n", spv.display().to_string()));
            }
            Err(e) => {
                eprintln!("error: shader compilation failed:\n{e}");
                failed = true;
            }
        }
    }
    if failed {
        std::process::exit(1);
    }
    table.push_str("];\n");
    fs::write(out.join("shaders.rs"), table).expect("OUT_DIR writable");
    embed_goldens(&root, &out);
}

/// The golden folders of the suites kagami ships (cli/scenario.rs's SHIPPED names them),
/// relative to the checkout. Every PNG in them is embedded, so that `kagami batch
/// gltf-samples` judges its frames wherever the binary is.
const GOLDEN_DIRS: &[&str] = &["tests/golden", "assets/scenarios/goldens/gltf-samples"];

/// Writes OUT_DIR/goldens.rs: `SHIPPED_GOLDENS`, one (folder, name, PNG bytes) per file.
fn embed_goldens(root: &Path, out: &Path) {
    let mut table = String::from("/// (golden folder, scenario name, PNG bytes), generated by build.rs.\npub const SHIPPED_GOLDENS: &[(&str, &str, &[u8])] = &[\n");
    for dir in GOLDEN_DIRS {
        let path = root.join(dir);
        println!("cargo:rerun-if-changed={}", path.display());
        let Ok(entries) = fs::read_dir(&path) else { continue };
        let mut pngs: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|e| e == "png")).collect();
        pngs.sort();
        for png in pngs {
            let name = png.file_stem().and_then(|s| s.to_str()).expect("PNG names are UTF-8");
            table.push_str(&format!("    ({dir:?}, {name:?}, include_bytes!({:?})),\n", png.display().to_string()));
        }
    }
    table.push_str("];\n");
    fs::write(out.join("goldens.rs"), table).expect("OUT_DIR writable");
}
