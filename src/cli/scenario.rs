//! Scenario files (`kagami batch`): the Khronos render-fidelity shape with kagami's own
//! fields, read and turned into the argument vector `kagami render` parses.

use super::args::{Cli, Command, RenderArgs};
use super::Failure;
use clap::Parser;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The scenario files kagami ships (assets/scenarios/), embedded so that `kagami batch
/// builtin` works without the source tree. Relative model paths in them resolve against
/// assets/scenarios/ of the checkout (the book's and the conformance models live in
/// ../shared beside it).
pub(super) const SHIPPED: [(&str, &str); 3] = [
    ("builtin", include_str!("../../assets/scenarios/builtin.json")),
    ("book", include_str!("../../assets/scenarios/book.json")),
    ("gltf-samples", include_str!("../../assets/scenarios/gltf-samples.json")),
];

#[derive(Deserialize, Debug, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub(super) struct Dimensions {
    pub(super) width: u32,
    pub(super) height: u32,
}

#[derive(Deserialize, Debug, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub(super) struct Point {
    pub(super) x: f32,
    pub(super) y: f32,
    pub(super) z: f32,
}

/// Each component optional: a missing one keeps the scene's own framing.
#[derive(Deserialize, Debug, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub(super) struct Orbit {
    #[serde(default)]
    pub(super) theta: Option<f32>,
    #[serde(default)]
    pub(super) phi: Option<f32>,
    #[serde(default)]
    pub(super) radius: Option<f32>,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct Light {
    pub(super) direction: [f32; 3],
    #[serde(default)]
    pub(super) color: Option<[f32; 3]>,
}

/// One scenario: the Khronos configuration's fields, then kagami's.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
pub(super) struct Scenario {
    pub(super) name: String,
    pub(super) model: String,
    #[serde(default)]
    pub(super) lighting: Option<String>,
    #[serde(default)]
    pub(super) dimensions: Option<Dimensions>,
    #[serde(default)]
    pub(super) target: Option<Point>,
    #[serde(default)]
    pub(super) orbit: Option<Orbit>,
    #[serde(default, rename = "verticalFoV")]
    pub(super) vertical_fov: Option<f32>,
    #[serde(default)]
    pub(super) render_skybox: Option<bool>,
    // kagami's own fields.
    #[serde(default)]
    pub(super) preset: Option<String>,
    #[serde(default)]
    pub(super) shading: Option<String>,
    #[serde(default)]
    pub(super) color: Option<String>,
    #[serde(default)]
    pub(super) lights: Option<Vec<Light>>,
    #[serde(default)]
    pub(super) precision: Option<String>,
    #[serde(default)]
    pub(super) path: Option<String>,
    #[serde(default)]
    pub(super) msaa: Option<u32>,
    #[serde(default)]
    pub(super) tolerance: Option<serde_json::Value>,
    /// Another scenario's golden to compare with (the compute path against the forward
    /// pass); `--update` does not write it.
    #[serde(default)]
    pub(super) golden: Option<String>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct ScenarioFile {
    /// The tolerance of every scenario that names none [default: renderdiff].
    #[serde(default)]
    pub(super) tolerance: Option<serde_json::Value>,
    pub(super) scenarios: Vec<Scenario>,
}

/// Reads a scenario file (or a shipped one by name); returns it and the folder its
/// relative paths resolve against.
pub(super) fn load(arg: &str) -> Result<(ScenarioFile, PathBuf, String), Failure> {
    let path = Path::new(arg);
    let (text, dir, shown) = if path.is_file() {
        let text = std::fs::read_to_string(path).map_err(|e| Failure::bad_input(format!("{arg}: {e}")))?;
        (text, path.parent().map(Path::to_path_buf).unwrap_or_default(), arg.to_string())
    } else if let Some((_, text)) = SHIPPED.iter().find(|(n, _)| *n == arg) {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
        let dir = if dir.is_dir() { dir } else { PathBuf::from("assets/scenarios") };
        (text.to_string(), dir, format!("assets/scenarios/{arg}.json"))
    } else {
        let names: Vec<&str> = SHIPPED.iter().map(|(n, _)| *n).collect();
        return Err(Failure::bad_input(format!("{arg}: no such scenario file (or shipped suite: {})", names.join(", "))));
    };
    let file: ScenarioFile = serde_json::from_str(&text).map_err(|e| Failure::bad_input(format!("{shown}: {e}")))?;
    let mut seen = std::collections::HashSet::new();
    for s in &file.scenarios {
        if !seen.insert(s.name.as_str()) {
            return Err(Failure::bad_input(format!("{shown}: two scenarios are named '{}'", s.name)));
        }
    }
    Ok((file, dir, shown))
}

/// The `kagami render` arguments a scenario stands for (without the program name).
pub(super) fn to_argv(s: &Scenario, dir: &Path) -> Vec<String> {
    let model = if crate::scene::builtin::NAMES.contains(&s.model.as_str()) || Path::new(&s.model).is_absolute() {
        s.model.clone()
    } else {
        dir.join(&s.model).to_string_lossy().into_owned()
    };
    let mut a: Vec<String> = vec![model];
    let mut flag = |f: &str, v: String| {
        a.push(format!("--{f}"));
        a.push(v);
    };
    if let Some(l) = &s.lighting {
        let p = Path::new(l);
        flag("env", if p.is_absolute() || l == "studio" || l == "none" { l.clone() } else { dir.join(p).to_string_lossy().into_owned() });
    }
    if let Some(d) = s.dimensions {
        flag("size", format!("{}x{}", d.width, d.height));
    }
    if let Some(t) = s.target {
        flag("look-at", format!("{},{},{}", t.x, t.y, t.z));
    }
    if let Some(o) = s.orbit {
        let c = |v: Option<f32>| v.map(|x| x.to_string()).unwrap_or_default();
        flag("orbit", format!("{},{},{}", c(o.theta), c(o.phi), c(o.radius)));
    }
    if let Some(f) = s.vertical_fov {
        flag("fov", f.to_string());
    }
    // renderSkybox true draws the environment, false leaves the background transparent;
    // absent, kagami's default (the environment when there is one).
    match s.render_skybox {
        Some(true) => flag("background", "env".into()),
        Some(false) => flag("background", "transparent".into()),
        None => {}
    }
    for (f, v) in [("preset", &s.preset), ("shading", &s.shading), ("color", &s.color), ("precision", &s.precision), ("path", &s.path)] {
        if let Some(v) = v {
            flag(f, v.clone());
        }
    }
    if let Some(n) = s.msaa {
        flag("msaa", n.to_string());
    }
    for l in s.lights.iter().flatten() {
        let [x, y, z] = l.direction;
        let [r, g, b] = l.color.unwrap_or([1.0; 3]);
        flag("light", format!("dir={x},{y},{z},color={r},{g},{b}"));
    }
    a
}

/// Parses a scenario's argument vector as `kagami render` does.
pub(super) fn render_args(s: &Scenario, argv: &[String], shown: &str) -> Result<RenderArgs, Failure> {
    let full = ["kagami", "render"].into_iter().map(String::from).chain(argv.iter().cloned());
    match Cli::try_parse_from(full) {
        Ok(Cli { command: Command::Render(a) }) => Ok(a),
        Ok(_) => Err(Failure::bad_input(format!("{shown}: scenario '{}': not a render", s.name))),
        Err(e) => {
            let msg = e.to_string();
            let first = msg.lines().next().unwrap_or("").trim_start_matches("error: ");
            Err(Failure::bad_input(format!("{shown}: scenario '{}' (kagami render {}): {first}", s.name, argv.join(" "))))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scenario_becomes_render_arguments() {
        let s: Scenario = serde_json::from_value(serde_json::json!({
            "name": "n", "model": "m.glb", "dimensions": {"width": 64, "height": 32},
            "target": {"x": 0, "y": 1, "z": 0}, "orbit": {"theta": 30, "phi": 60, "radius": 4},
            "verticalFoV": 45, "lights": [{"direction": [0, -1, 0], "color": [2, 2, 2]}], "msaa": 4
        }))
        .unwrap();
        let argv = to_argv(&s, Path::new("/d"));
        assert_eq!(
            argv,
            ["/d/m.glb", "--size", "64x32", "--look-at", "0,1,0", "--orbit", "30,60,4", "--fov", "45", "--msaa", "4", "--light", "dir=0,-1,0,color=2,2,2"]
        );
        let partial: Scenario = serde_json::from_value(serde_json::json!({"name": "n", "model": "sphere", "orbit": {"theta": 30}})).unwrap();
        assert_eq!(to_argv(&partial, Path::new("/d")), ["sphere", "--orbit", "30,,"]);
        let e = serde_json::from_value::<Scenario>(serde_json::json!({"name": "n", "model": "m", "fov": 3})).unwrap_err();
        assert!(e.to_string().contains("unknown field `fov`"), "{e}");
    }
}
