//! `--watch`: polls the shader folder's modification times and recompiles the window's
//! shaders with shaderc when anything changed, with the build script's options and
//! `#include` resolved from `include/`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

/// How often the folder is looked at: fast enough to feel immediate, rare enough to
/// cost nothing (a few stat calls).
pub const POLL_INTERVAL: Duration = Duration::from_millis(250);

/// The shaders the window uses, recompiled together so that a reload is all or nothing.
pub const WINDOW_SHADERS: [&str; 4] = ["mesh.vert", "mesh.frag", "present.vert", "present.frag"];

/// SPIR-V of `WINDOW_SHADERS`, in that order.
pub struct CompiledShaders {
    pub spirv: Vec<Vec<u8>>,
}

impl CompiledShaders {
    pub fn get(&self, name: &str) -> &[u8] {
        WINDOW_SHADERS.iter().position(|n| *n == name).map(|i| self.spirv[i].as_slice()).unwrap_or(&[])
    }
}

type Snapshot = Vec<(PathBuf, Option<SystemTime>, u64)>;

pub struct Watcher {
    dir: PathBuf,
    snapshot: Snapshot,
    last_poll: Instant,
    compiler: shaderc::Compiler,
}

fn snapshot(dir: &Path) -> Snapshot {
    let mut out = Vec::new();
    for d in [dir.to_path_buf(), dir.join("include")] {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for e in entries.flatten() {
            if let Ok(m) = e.metadata() {
                if m.is_file() {
                    out.push((e.path(), m.modified().ok(), m.len()));
                }
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

fn kind_of(name: &str) -> shaderc::ShaderKind {
    match name.rsplit('.').next() {
        Some("vert") => shaderc::ShaderKind::Vertex,
        Some("frag") => shaderc::ShaderKind::Fragment,
        _ => shaderc::ShaderKind::Compute,
    }
}

impl Watcher {
    pub fn new(dir: &Path) -> Result<Watcher, String> {
        if !dir.join("include").is_dir() {
            return Err(format!("{}: not a shader folder (no include/ inside); pass --shader-dir", dir.display()));
        }
        let compiler = shaderc::Compiler::new().ok_or("shaderc could not be initialised")?;
        Ok(Watcher { dir: dir.to_path_buf(), snapshot: snapshot(dir), last_poll: Instant::now(), compiler })
    }

    /// Whether any file changed since the last look (looks at most every POLL_INTERVAL).
    pub fn changed(&mut self) -> bool {
        if self.last_poll.elapsed() < POLL_INTERVAL {
            return false;
        }
        self.last_poll = Instant::now();
        let now = snapshot(&self.dir);
        if now == self.snapshot {
            return false;
        }
        self.snapshot = now;
        true
    }

    /// Compiles every window shader; on failure the compiler's `file:line: message` lines.
    pub fn compile(&self) -> Result<CompiledShaders, String> {
        let mut spirv = Vec::new();
        let mut errors = Vec::new();
        for name in WINDOW_SHADERS {
            match self.compile_one(name) {
                Ok(words) => spirv.push(words),
                Err(e) => errors.push(e),
            }
        }
        if errors.is_empty() {
            Ok(CompiledShaders { spirv })
        } else {
            Err(errors.join("\n"))
        }
    }

    fn compile_one(&self, name: &str) -> Result<Vec<u8>, String> {
        let path = self.dir.join(name);
        let source = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut options = shaderc::CompileOptions::new().ok_or("shaderc options could not be created")?;
        options.set_target_env(shaderc::TargetEnv::Vulkan, shaderc::EnvVersion::Vulkan1_3 as u32);
        options.set_optimization_level(shaderc::OptimizationLevel::Performance);
        options.set_generate_debug_info();
        options.set_warnings_as_errors();
        let include_dir = self.dir.join("include");
        options.set_include_callback(move |requested, _ty, _from, _depth| {
            // The table of material features' defines, which build.rs generates (not a
            // file of the shader folder): from the table this binary was built with.
            let generated = match requested {
                crate::features::GLSL_FILE => Some(crate::features::glsl_defines()),
                crate::features::GLSL_TEXTURES_FILE => Some(crate::features::glsl_textures()),
                crate::features::GLSL_SWITCHES_FILE => Some(crate::features::glsl_switches()),
                _ => None,
            };
            if let Some(content) = generated {
                return Ok(shaderc::ResolvedInclude { resolved_name: format!("{requested} (generated from src/features.rs)"), content });
            }
            let p = include_dir.join(requested);
            std::fs::read_to_string(&p)
                .map(|content| shaderc::ResolvedInclude { resolved_name: p.display().to_string(), content })
                .map_err(|e| format!("{}: {e}", p.display()))
        });
        let display = path.display().to_string();
        self.compiler
            .compile_into_spirv(&source, kind_of(name), &display, "main", Some(&options))
            .map(|a| a.as_binary_u8().to_vec())
            .map_err(|e| e.to_string().trim_end().to_string())
    }
}
