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

/// Every embedded shader variant: its name, its defines (src/shader_variant.rs).
#[allow(dead_code)]
mod shader_variant {
    include!("src/shader_variant.rs");
}
use shader_variant::ShaderVariant;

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

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let glsl = root.join("glsl");
    let include = glsl.join("include");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    println!("cargo:rerun-if-changed=glsl");
    println!("cargo:rerun-if-changed=src/features.rs");
    println!("cargo:rerun-if-changed=src/shader_variant.rs");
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
    // Every shader as written, and the variants src/shader_variant.rs lists for it (its
    // vertex streams, fp16, the lean forms), each under the name that file gives it.
    let mut jobs: Vec<Job> = Vec::new();
    for path in &files {
        let name = path.file_name().and_then(|n| n.to_str()).expect("utf-8 shader name");
        for v in ShaderVariant::all(name) {
            jobs.push((path, v.name(), v.defines()));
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
    // Which device made them: each folder's devices.json (cli/scenario.rs GOLDEN_DEVICES).
    table.push_str("/// (golden folder, its devices.json), generated by build.rs.\npub const SHIPPED_GOLDEN_DEVICES: &[(&str, &str)] = &[\n");
    for dir in GOLDEN_DIRS {
        let json = root.join(dir).join("devices.json");
        if json.is_file() {
            println!("cargo:rerun-if-changed={}", json.display());
            table.push_str(&format!("    ({dir:?}, include_str!({:?})),\n", json.display().to_string()));
        }
    }
    table.push_str("];\n");
    fs::write(out.join("goldens.rs"), table).expect("OUT_DIR writable");
}
