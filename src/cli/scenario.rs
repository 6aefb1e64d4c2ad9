//! Scenario files (`kagami batch`): the Khronos render-fidelity shape with kagami's own
//! fields, read and turned into the argument vector `kagami render` parses.

use super::args::{Cli, Command, RenderArgs};
use super::Failure;
use clap::Parser;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A suite kagami ships (assets/scenarios/), embedded so that `kagami batch NAME` works
/// without the source tree, with its goldens (build.rs embeds them) and the folder its
/// relative model paths resolve against unless `--models` says otherwise.
pub(super) struct Shipped {
    pub(super) name: &'static str,
    pub(super) text: &'static str,
    /// The folder of its models, relative to the checkout the binary was built from
    /// (`../shared/...`: the project does not copy them); None: built-in scenes only.
    pub(super) models: Option<&'static str>,
    /// Its goldens' folder in the checkout (build.rs's GOLDEN_DIRS).
    pub(super) goldens: &'static str,
}

pub(super) const SHIPPED: [Shipped; 3] = [
    Shipped { name: "builtin", text: include_str!("../../assets/scenarios/builtin.json"), models: None, goldens: "tests/golden" },
    Shipped { name: "book", text: include_str!("../../assets/scenarios/book.json"), models: Some("../shared/book-assets"), goldens: "tests/golden" },
    Shipped {
        name: "gltf-samples",
        text: include_str!("../../assets/scenarios/gltf-samples.json"),
        models: Some("../shared/gltf-samples"),
        goldens: "assets/scenarios/goldens/gltf-samples",
    },
];

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/goldens.rs"));
}

/// The file in a goldens folder that names the device each golden was made on.
pub(super) const GOLDEN_DEVICES: &str = "devices.json";

/// A goldens folder's GOLDEN_DEVICES (golden name -> the device that made it); empty
/// where the folder has none.
pub(super) fn read_golden_devices(dir: &Path) -> Result<std::collections::BTreeMap<String, String>, String> {
    let p = dir.join(GOLDEN_DEVICES);
    match std::fs::read_to_string(&p) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Default::default()),
        Err(e) => Err(format!("{}: {e}", p.display())),
        Ok(text) => parse_golden_devices(&text, &p.display().to_string()),
    }
}

/// GOLDEN_DEVICES' text (`what` names it in the error).
fn parse_golden_devices(text: &str, what: &str) -> Result<std::collections::BTreeMap<String, String>, String> {
    serde_json::from_str(text).map_err(|e| format!("{what}: not a JSON object of golden name to device name: {e}"))
}

/// Whether a golden made on `made_on` (None: its folder does not say) is judged as this
/// device's (`this`), by the same-device tolerance; `unnamed_own`: what a golden whose
/// device is not recorded counts as. Otherwise it is judged by the cross-device one.
pub(super) fn golden_is_own(made_on: Option<&str>, this: &str, unnamed_own: bool) -> bool {
    made_on.map_or(unnamed_own, |d| d == this)
}

/// Whether `this` is the device the shipped goldens are made on (lavapipe): what a golden
/// counts as when nothing records its device, in `golden`'s manifest and the built-in
/// suites.
pub(super) fn is_golden_device(this: &str) -> bool {
    this.contains(super::golden::GOLDEN_DEVICE)
}

/// Writes a goldens folder's GOLDEN_DEVICES.
pub(super) fn write_golden_devices(dir: &Path, devices: &std::collections::BTreeMap<String, String>) -> Result<(), String> {
    let p = dir.join(GOLDEN_DEVICES);
    let text = serde_json::to_string_pretty(devices).map_err(|e| e.to_string())? + "\n";
    std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))
}

/// Where a suite's goldens are read from.
#[derive(Clone, Debug)]
pub(super) enum Goldens {
    /// NAME.png in a folder.
    Dir(PathBuf),
    /// Built into the binary: a shipped suite's, made on lavapipe.
    Shipped(&'static str),
}

impl Goldens {
    /// The PNG bytes of golden `name`, or why there are none.
    pub(super) fn read(&self, name: &str) -> Result<Vec<u8>, String> {
        match self {
            Goldens::Dir(d) => {
                let p = d.join(format!("{name}.png"));
                std::fs::read(&p).map_err(|e| format!("no golden {}: {e} (run with --update --goldens DIR to create it)", p.display()))
            }
            Goldens::Shipped(dir) => embedded::SHIPPED_GOLDENS
                .iter()
                .find(|(d, n, _)| d == dir && *n == name)
                .map(|(_, _, b)| b.to_vec())
                .ok_or_else(|| format!("no golden '{name}' among the ones built into kagami ({dir}); give --goldens DIR")),
        }
    }

    /// Which device made each golden (GOLDEN_DEVICES in the folder, written by `batch
    /// --update`; built into kagami with the shipped goldens): a golden made on another
    /// device than the one judging is compared by the cross-device tolerance. Empty for a
    /// folder without the file.
    pub(super) fn devices(&self) -> Result<std::collections::BTreeMap<String, String>, String> {
        match self {
            Goldens::Dir(d) => read_golden_devices(d),
            Goldens::Shipped(dir) => match embedded::SHIPPED_GOLDEN_DEVICES.iter().find(|(d, _)| d == dir) {
                Some((_, text)) => parse_golden_devices(text, &format!("{dir}/{GOLDEN_DEVICES} (built in)")),
                None => Ok(Default::default()),
            },
        }
    }

    /// What a golden whose device `devices` does not name counts as on device `this`:
    /// a folder's, this device's (it was made here before devices.json existed, or by
    /// hand); a built-in one, lavapipe's (every shipped golden is made there).
    pub(super) fn unnamed_own(&self, this: &str) -> bool {
        match self {
            Goldens::Dir(_) => true,
            Goldens::Shipped(_) => is_golden_device(this),
        }
    }

    pub(super) fn describe(&self) -> String {
        match self {
            Goldens::Dir(d) => d.display().to_string(),
            Goldens::Shipped(dir) => format!("built into kagami (from {dir}, made on lavapipe)"),
        }
    }
}

/// A loaded suite: its scenarios and where their files are.
pub(super) struct Suite {
    pub(super) file: ScenarioFile,
    /// What relative model and lighting paths resolve against.
    pub(super) models: PathBuf,
    /// The goldens read when `--goldens` is not given.
    pub(super) goldens: Goldens,
    /// The suite as the reports name it.
    pub(super) shown: String,
}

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
    /// Whether the light casts shadows (default true, where the frame has them).
    #[serde(default)]
    pub(super) shadows: Option<bool>,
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
    /// `--ao`: gtao, off or show.
    #[serde(default)]
    pub(super) ao: Option<String>,
    /// `--ao-resolution`: half or full.
    #[serde(default)]
    pub(super) ao_resolution: Option<String>,
    #[serde(default)]
    pub(super) msaa: Option<u32>,
    /// `--shadows` (default: the shading model's).
    #[serde(default)]
    pub(super) shadows: Option<bool>,
    /// `--time`: seconds into the model's animations.
    #[serde(default)]
    pub(super) time: Option<f32>,
    /// `--animation`: an index or a name (or "all").
    #[serde(default)]
    pub(super) animation: Option<serde_json::Value>,
    /// `--variant`: a KHR_materials_variants name or index.
    #[serde(default)]
    pub(super) variant: Option<serde_json::Value>,
    /// `--integrator`: "raster" or "path", with the path tracer's `spp`, `maxBounces` and `seed`.
    #[serde(default)]
    pub(super) integrator: Option<String>,
    #[serde(default)]
    pub(super) spp: Option<u32>,
    #[serde(default, rename = "maxBounces")]
    pub(super) max_bounces: Option<u32>,
    #[serde(default)]
    pub(super) seed: Option<u64>,
    /// With `batch --reference path`: the largest mean FLIP of the raster frame against the
    /// path-traced one before the scenario fails (absent: reported, never failed).
    #[serde(default, rename = "pathTolerance")]
    pub(super) path_tolerance: Option<f64>,
    #[serde(default)]
    pub(super) tolerance: Option<serde_json::Value>,
    /// Warnings fail this scenario (`--strict`), whatever the file or the command line say.
    #[serde(default)]
    pub(super) strict: Option<bool>,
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
    /// Warnings fail every scenario that does not say otherwise [default: `--strict`].
    #[serde(default)]
    pub(super) strict: Option<bool>,
    pub(super) scenarios: Vec<Scenario>,
}

/// Reads a scenario file (or a shipped suite by name). Relative model paths resolve
/// against `models` when given, else the file's folder (a shipped suite: its models'
/// folder beside the checkout the binary was built from, if it is there).
pub(super) fn load(arg: &str, models: Option<&Path>) -> Result<Suite, Failure> {
    let path = Path::new(arg);
    let (text, base, goldens, shown) = if path.is_file() {
        let text = std::fs::read_to_string(path).map_err(|e| Failure::bad_input(format!("{arg}: {e}")))?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        (text, Some(dir.clone()), Goldens::Dir(dir.join("goldens")), arg.to_string())
    } else if let Some(s) = SHIPPED.iter().find(|s| s.name == arg) {
        let base = s.models.map(|m| Path::new(env!("CARGO_MANIFEST_DIR")).join(m)).filter(|d| d.is_dir());
        (s.text.to_string(), base, Goldens::Shipped(s.goldens), format!("{arg} (shipped)"))
    } else {
        let names: Vec<&str> = SHIPPED.iter().map(|s| s.name).collect();
        return Err(Failure::bad_input(format!("{arg}: no such scenario file (or shipped suite: {})", names.join(", "))));
    };
    let file: ScenarioFile = serde_json::from_str(&text).map_err(|e| Failure::bad_input(format!("{shown}: {e}")))?;
    let mut seen = std::collections::HashSet::new();
    for s in &file.scenarios {
        if !seen.insert(s.name.as_str()) {
            return Err(Failure::bad_input(format!("{shown}: two scenarios are named '{}'", s.name)));
        }
    }
    let models = match (models, base) {
        (Some(m), _) => {
            if !m.is_dir() {
                return Err(Failure::bad_input(format!("--models {}: not a folder", m.display())));
            }
            m.to_path_buf()
        }
        (None, Some(b)) => b,
        (None, None) => {
            // A shipped suite whose models are not beside this binary's checkout: fine if
            // it names none (the built-in scenes), else say where to point.
            let needs = file.scenarios.iter().any(|s| !crate::scene::builtin::NAMES.contains(&s.model.as_str()) && !Path::new(&s.model).is_absolute());
            if needs {
                let folder = SHIPPED.iter().find(|s| s.name == arg).and_then(|s| s.models).unwrap_or("");
                return Err(Failure::bad_input(format!(
                    "{shown}: its models are not where this binary was built ({folder} beside {}): give --models DIR, the folder that holds them",
                    env!("CARGO_MANIFEST_DIR")
                )));
            }
            PathBuf::new()
        }
    };
    Ok(Suite { file, models, goldens, shown })
}

/// The `kagami render` arguments a scenario stands for (without the program name).
pub(super) fn to_argv(s: &Scenario, dir: &Path) -> Vec<String> {
    let model = if crate::scene::builtin::NAMES.contains(&s.model.as_str()) || Path::new(&s.model).is_absolute() {
        s.model.clone()
    } else {
        dir.join(&s.model).to_string_lossy().into_owned()
    };
    // Each flag and its value as one `--flag=value` word, so that a value starting with
    // '-' (a negative angle or coordinate) is never taken for a flag; the model comes
    // last, after `--`, for the same reason.
    let mut a: Vec<String> = Vec::new();
    let mut flag = |f: &str, v: String| a.push(format!("--{f}={v}"));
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
    for (f, v) in [("preset", &s.preset), ("shading", &s.shading), ("color", &s.color), ("precision", &s.precision), ("path", &s.path), ("ao", &s.ao), ("ao-resolution", &s.ao_resolution)] {
        if let Some(v) = v {
            flag(f, v.clone());
        }
    }
    if let Some(n) = s.msaa {
        flag("msaa", n.to_string());
    }
    if let Some(on) = s.shadows {
        flag("shadows", if on { "on" } else { "off" }.to_string());
    }
    if let Some(t) = s.time {
        flag("time", t.to_string());
    }
    if let Some(i) = &s.integrator {
        flag("integrator", i.clone());
    }
    for (f, v) in [("spp", s.spp.map(u64::from)), ("max-bounces", s.max_bounces.map(u64::from)), ("seed", s.seed)] {
        if let Some(v) = v {
            flag(f, v.to_string());
        }
    }
    match &s.animation {
        Some(serde_json::Value::String(a)) => flag("animation", a.clone()),
        Some(v) => flag("animation", v.to_string()),
        None => {}
    }
    match &s.variant {
        Some(serde_json::Value::String(a)) => flag("variant", a.clone()),
        Some(v) => flag("variant", v.to_string()),
        None => {}
    }
    for l in s.lights.iter().flatten() {
        let [x, y, z] = l.direction;
        let [r, g, b] = l.color.unwrap_or([1.0; 3]);
        let shadows = match l.shadows {
            Some(false) => ",shadows=off",
            _ => "",
        };
        flag("light", format!("dir={x},{y},{z},color={r},{g},{b}{shadows}"));
    }
    a.push("--".into());
    a.push(model);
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
    fn built_in_goldens_know_their_device_as_folders_do() {
        // Every shipped golden is named in its folder's devices.json, built in with it:
        // the same record a folder's goldens are judged by.
        for s in SHIPPED {
            let goldens = Goldens::Shipped(s.goldens);
            let devices = goldens.devices().unwrap();
            let names: Vec<&str> = embedded::SHIPPED_GOLDENS.iter().filter(|(d, _, _)| *d == s.goldens).map(|(_, n, _)| *n).collect();
            assert!(!names.is_empty(), "{}: no goldens built in", s.goldens);
            for n in names {
                let made_on = devices.get(n).unwrap_or_else(|| panic!("{}: golden {n} has no device in {GOLDEN_DEVICES}", s.goldens));
                assert!(made_on.contains(crate::cli::golden::GOLDEN_DEVICE), "{n}: made on {made_on}");
                assert!(golden_is_own(Some(made_on), made_on, false));
                assert!(!golden_is_own(Some(made_on), "NVIDIA H100 80GB HBM3", true));
            }
        }
        // Unnamed goldens: a folder's count as this device's, built-in ones as lavapipe's.
        assert!(Goldens::Dir(PathBuf::from("g")).unnamed_own("NVIDIA H200"));
        assert!(!Goldens::Shipped("tests/golden").unnamed_own("NVIDIA H200"));
        assert!(Goldens::Shipped("tests/golden").unnamed_own("llvmpipe (LLVM 15.0.6, 256 bits)"));
    }

    #[test]
    fn a_scenario_becomes_render_arguments() {
        let s: Scenario = serde_json::from_value(serde_json::json!({
            "name": "n", "model": "m.glb", "dimensions": {"width": 64, "height": 32},
            "target": {"x": 0, "y": 1, "z": 0}, "orbit": {"theta": 30, "phi": 60, "radius": 4},
            "verticalFoV": 45, "lights": [{"direction": [0, -1, 0], "color": [2, 2, 2]}], "msaa": 4
        }))
        .unwrap();
        let argv = to_argv(&s, Path::new("/d"));
        assert_eq!(argv, ["--size=64x32", "--look-at=0,1,0", "--orbit=30,60,4", "--fov=45", "--msaa=4", "--light=dir=0,-1,0,color=2,2,2", "--", "/d/m.glb"]);
        let partial: Scenario = serde_json::from_value(serde_json::json!({"name": "n", "model": "sphere", "orbit": {"theta": 30}})).unwrap();
        assert_eq!(to_argv(&partial, Path::new("/d")), ["--orbit=30,,", "--", "sphere"]);
        // Negative values (issue 24: `"theta": -30` aborted the whole batch) parse as values.
        let negative: Scenario = serde_json::from_value(serde_json::json!({
            "name": "n", "model": "sphere", "orbit": {"theta": -30, "phi": 70}, "target": {"x": -0.5, "y": 0, "z": -1e-3},
            "lights": [{"direction": [-1, -1, -0.25]}]
        }))
        .unwrap();
        let ra = render_args(&negative, &to_argv(&negative, Path::new("/d")), "t.json").unwrap();
        let o = ra.orbit.unwrap();
        assert_eq!((o.theta_deg, o.phi_deg, o.radius), (Some(-30.0), Some(70.0), None));
        assert_eq!(ra.look_at, Some(glam::Vec3::new(-0.5, 0.0, -1e-3)));
        assert_eq!(ra.lights[0].direction, glam::Vec3::new(-1.0, -1.0, -0.25));
        assert_eq!(ra.scene.as_deref(), Some("sphere"));
        let e = serde_json::from_value::<Scenario>(serde_json::json!({"name": "n", "model": "m", "fov": 3})).unwrap_err();
        assert!(e.to_string().contains("unknown field `fov`"), "{e}");
    }
}
