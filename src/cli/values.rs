//! The values the command line's flags take: numbers in their ranges, colours, points,
//! the orbit and camera forms, lights, and the enum-like choices, each parsed with an
//! error that names the flag's value and what it should be.

use crate::brdf::ShadingModel;
use crate::output::ColorMode;
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraArg {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Option<Vec3>,
}

pub fn parse_msaa(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(n @ (1 | 2 | 4 | 8)) => Ok(n),
        _ => Err(format!("'{s}' is not 1, 2, 4 or 8")),
    }
}

pub fn parse_clusters(s: &str) -> Result<crate::render::Clustering, String> {
    s.parse()
}

pub fn parse_path(s: &str) -> Result<crate::render::RenderPath, String> {
    s.parse()
}

pub fn parse_preset(s: &str) -> Result<crate::scene::presets::Preset, String> {
    s.parse()
}

pub fn parse_shading(s: &str) -> Result<ShadingModel, String> {
    s.parse()
}

pub fn parse_color(s: &str) -> Result<ColorMode, String> {
    s.parse()
}

pub use crate::parse::{parse_size, parse_target};

pub fn finite(v: f32, what: &str) -> Result<f32, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{what} must be finite"))
    }
}

pub fn parse_numbers(s: &str, what: &str) -> Result<Vec<f32>, String> {
    s.split(',')
        .map(|t| t.trim().parse::<f32>().map_err(|_| format!("{what}: '{t}' is not a number")).and_then(|v| finite(v, what)))
        .collect()
}

/// The one rule for every numeric flag: a number, finite, and inside the flag's range
/// (`hi` may be infinite: no upper bound). Every message names the range.
pub fn number_in(s: &str, what: &str, lo: f64, hi: f64) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("{what}: '{s}' is not a number"))?;
    if !v.is_finite() {
        return Err(format!("{what} must be finite, not {s}"));
    }
    if v < lo || v > hi {
        let range = if hi.is_infinite() { format!("at least {lo}") } else { format!("in [{lo}, {hi}]") };
        return Err(format!("{what} {v} is outside its range: it must be {range}"));
    }
    Ok(v)
}

pub fn parse_unit(s: &str) -> Result<f32, String> {
    number_in(s, "value", 0.0, 1.0).map(|v| v as f32)
}

pub fn parse_unit_f64(s: &str) -> Result<f64, String> {
    number_in(s, "value", 0.0, 1.0)
}

pub fn parse_fov(s: &str) -> Result<f32, String> {
    let v = number_in(s, "field of view", 0.0, 180.0)?;
    if v == 0.0 || v == 180.0 {
        return Err(format!("field of view {v} is outside (0, 180) degrees"));
    }
    Ok(v as f32)
}

/// Three numbers, each by `number_in`; one number means grey.
pub fn rgb_in(s: &str, what: &str, lo: f64, hi: f64) -> Result<Vec3, String> {
    let v: Vec<f32> = s.split(',').map(|t| number_in(t, what, lo, hi).map(|v| v as f32)).collect::<Result<_, _>>()?;
    match v.as_slice() {
        [g] => Ok(Vec3::splat(*g)),
        [r, g, b] => Ok(Vec3::new(*r, *g, *b)),
        _ => Err(format!("'{s}' is not r,g,b or a single grey value")),
    }
}

/// A light or ambient colour: radiance scale, at least 0 in each channel.
pub fn parse_rgb(s: &str) -> Result<Vec3, String> {
    rgb_in(s, "colour", 0.0, f64::INFINITY)
}

/// A reflectance: each channel in [0, 1].
pub fn parse_albedo(s: &str) -> Result<Vec3, String> {
    rgb_in(s, "albedo", 0.0, 1.0)
}

pub fn parse_point(s: &str) -> Result<Vec3, String> {
    parse_vec3(s, "point")
}

/// `--orbit theta,phi,radius`, degrees and scene units; an empty component keeps the
/// scene's own (`--orbit 30,,` turns the scene's camera to theta 30 at its phi and
/// distance), as a scenario's missing orbit field does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    pub theta_deg: Option<f32>,
    pub phi_deg: Option<f32>,
    pub radius: Option<f32>,
}

impl Orbit {
    /// The eye about `target`, theta about +Y from +Z, phi from +Y; the components not
    /// given are those of `eye` (the current camera) about `target`.
    pub fn eye(&self, target: Vec3, eye: Vec3) -> Vec3 {
        let d = eye - target;
        let r0 = d.length();
        let phi0 = if r0 > 0.0 { (d.y / r0).clamp(-1.0, 1.0).acos().to_degrees() } else { 90.0 };
        let theta0 = d.x.atan2(d.z).to_degrees();
        let (t, p) = (self.theta_deg.unwrap_or(theta0).to_radians(), self.phi_deg.unwrap_or(phi0).to_radians());
        target + self.radius.unwrap_or(r0) * Vec3::new(p.sin() * t.sin(), p.cos(), p.sin() * t.cos())
    }
}

pub fn parse_orbit(s: &str) -> Result<Orbit, String> {
    let v: Vec<&str> = s.split(',').collect();
    let [t, p, r] = v.as_slice() else { return Err(format!("'{s}' is not theta,phi,radius (a component may be empty)")) };
    let part = |x: &str, what: &str, lo: f64, hi: f64| -> Result<Option<f32>, String> {
        if x.trim().is_empty() {
            Ok(None)
        } else {
            number_in(x, what, lo, hi).map(|v| Some(v as f32))
        }
    };
    let radius = part(r, "orbit radius", 0.0, f64::INFINITY)?;
    if radius == Some(0.0) {
        return Err("orbit radius must be above 0".into());
    }
    Ok(Orbit { theta_deg: part(t, "orbit theta", -360.0, 360.0)?, phi_deg: part(p, "orbit phi", 0.0, 180.0)?, radius })
}

/// `--time`: seconds, finite (negative clamps to each animation's start, as the spec's
/// sampling does).
pub fn parse_time(s: &str) -> Result<f32, String> {
    number_in(s, "--time", f64::NEG_INFINITY, f64::INFINITY).map(|v| v as f32)
}

/// `--ibl-size`: a power of two up to the cap, each refusal with the memory it would take.
pub fn parse_ibl_size(s: &str) -> Result<u32, String> {
    use crate::render::ibl::{prefiltered_bytes, MAX_PREFILTER_FACE};
    let n = number_in(s, "--ibl-size", 1.0, f64::INFINITY)?;
    if n > MAX_PREFILTER_FACE as f64 {
        // Past 65536² the estimate alone is enough to say no.
        let mb = |size: f64| prefiltered_bytes(size.min(65536.0) as u32) as f64 / 1e6;
        return Err(format!(
            "--ibl-size {s}: at most {MAX_PREFILTER_FACE} (a {s}² prefiltered cube needs {:.0} MB on the device and in the cache, and minutes of prefiltering on a CPU driver; {MAX_PREFILTER_FACE}² needs {:.0} MB)",
            mb(n),
            mb(MAX_PREFILTER_FACE as f64)
        ));
    }
    if n.fract() != 0.0 || !(n as u64).is_power_of_two() {
        let up = (n.ceil() as u64).next_power_of_two();
        return Err(format!("--ibl-size {s} is not a power of two (the cube's mips halve it): use {} or {up}", up / 2));
    }
    Ok(n as u32)
}

pub fn parse_vec3(s: &str, what: &str) -> Result<Vec3, String> {
    match parse_numbers(s, what)?.as_slice() {
        [x, y, z] => Ok(Vec3::new(*x, *y, *z)),
        _ => Err(format!("{what}: '{s}' is not x,y,z")),
    }
}

/// Splits `key=a,b,c,key2=d,e` into (key, "a,b,c") pairs.
pub fn keyed(s: &str) -> Result<Vec<(String, String)>, String> {
    let mut out: Vec<(String, String)> = Vec::new();
    for token in s.split(',') {
        if let Some((k, v)) = token.split_once('=') {
            out.push((k.trim().to_string(), v.to_string()));
        } else if let Some(last) = out.last_mut() {
            last.1.push(',');
            last.1.push_str(token);
        } else {
            return Err(format!("'{s}' must start with key=value"));
        }
    }
    Ok(out)
}

/// KHR_lights_punctual's default cone of a spot light: inner 0, outer π/4.
const SPOT_DEFAULT_OUTER_DEG: f32 = 45.0;

/// `--light`: `dir=x,y,z` (directional, from the light into the scene),
/// `point=x,y,z` (a point light there) or `spot=x,y,z,dir=x,y,z` (a spot light there,
/// shining along dir), each with `color=r,g,b` (or one grey value; candela for point and
/// spot lights), and for point and spot `range=r`, for spot `inner=deg` and `outer=deg`;
/// any of them `shadows=on|off` (on: the light casts shadows where the frame has them).
pub fn parse_light(s: &str) -> Result<crate::scene::Light, String> {
    use crate::scene::{Light, LightKind};
    let (mut dir, mut point, mut spot) = (None, None, None);
    let (mut range, mut inner, mut outer) = (None, None, None);
    let mut color = Vec3::ONE;
    let mut shadows = true;
    let degrees = |v: &str, what: &str| -> Result<f32, String> {
        match parse_numbers(v, what)?.as_slice() {
            [d] if d.is_finite() => Ok(*d),
            _ => Err(format!("{what}: '{v}' is not one angle in degrees")),
        }
    };
    for (k, v) in keyed(s)? {
        match k.as_str() {
            "dir" | "direction" => dir = Some(parse_vec3(&v, "light direction")?),
            "point" => point = Some(parse_vec3(&v, "point light position")?),
            "spot" => spot = Some(parse_vec3(&v, "spot light position")?),
            "color" | "colour" => color = parse_rgb(&v)?,
            "range" => match parse_numbers(&v, "light range")?.as_slice() {
                [r] if *r > 0.0 && r.is_finite() => range = Some(*r),
                _ => return Err(format!("light range: '{v}' is not one positive number")),
            },
            "inner" => inner = Some(degrees(&v, "spot inner cone")?),
            "outer" => outer = Some(degrees(&v, "spot outer cone")?),
            "shadows" | "shadow" => {
                shadows = match v.as_str() {
                    "on" => true,
                    "off" => false,
                    _ => return Err(format!("light shadows: '{v}' is not on or off")),
                }
            }
            _ => return Err(format!("unknown light key '{k}' (use dir=, point= or spot=, color=, range=, inner=, outer=, shadows=)")),
        }
    }
    let nonzero = |d: Vec3| if d.length_squared() == 0.0 { Err("light direction must not be zero".to_string()) } else { Ok(d) };
    match (point, spot) {
        (Some(_), Some(_)) => Err("a light is point= or spot=, not both".into()),
        (None, None) => {
            if range.is_some() || inner.is_some() || outer.is_some() {
                return Err("range=, inner= and outer= belong to point= and spot= lights".into());
            }
            Ok(Light { shadows, ..Light::directional(nonzero(dir.ok_or("a light needs dir=x,y,z, point=x,y,z or spot=x,y,z")?)?, color) })
        }
        (Some(position), None) => {
            if dir.is_some() || inner.is_some() || outer.is_some() {
                return Err("a point light has no dir=, inner= or outer=".into());
            }
            Ok(Light { kind: LightKind::Point, direction: Vec3::ZERO, color, position, range, shadows })
        }
        (None, Some(position)) => {
            let direction = nonzero(dir.ok_or("a spot light needs dir=x,y,z (where it shines)")?)?;
            let (i, o) = (inner.unwrap_or(0.0), outer.unwrap_or(SPOT_DEFAULT_OUTER_DEG));
            // KHR_lights_punctual: 0 <= inner < outer <= pi/2.
            if !(0.0 <= i && i < o && o <= 90.0) {
                return Err(format!("spot cone inner={i} outer={o}: needs 0 <= inner < outer <= 90 degrees"));
            }
            Ok(Light { kind: LightKind::Spot { inner_cone: i.to_radians(), outer_cone: o.to_radians() }, direction, color, position, range, shadows })
        }
    }
}

pub fn parse_camera(s: &str) -> Result<CameraArg, String> {
    let (mut eye, mut target, mut up) = (None, None, None);
    for (k, v) in keyed(s)? {
        match k.as_str() {
            "eye" => eye = Some(parse_vec3(&v, "camera eye")?),
            "target" => target = Some(parse_vec3(&v, "camera target")?),
            "up" => up = Some(parse_vec3(&v, "camera up")?),
            _ => return Err(format!("unknown camera key '{k}' (use eye=, target=, up=)")),
        }
    }
    let (eye, target) = (eye.ok_or("camera needs eye=x,y,z")?, target.ok_or("camera needs target=x,y,z")?);
    if (eye - target).length_squared() == 0.0 {
        return Err("camera eye and target must differ".into());
    }
    Ok(CameraArg { eye, target, up })
}

pub fn parse_spp(s: &str) -> Result<u32, String> {
    match s.parse::<i64>() {
        Ok(n) if n >= 1 && n <= u32::MAX as i64 => Ok(n as u32),
        Ok(n) => Err(format!(
            "{n}: a path-traced frame needs at least one sample per pixel (1 to {})",
            u32::MAX
        )),
        Err(_) => Err(format!("'{s}' is not a whole number of samples per pixel")),
    }
}

pub fn parse_bounces(s: &str) -> Result<u32, String> {
    match s.parse::<i64>() {
        Ok(n) if (1..=1024).contains(&n) => Ok(n as u32),
        Ok(n) => Err(format!(
            "{n}: a path needs 1 to 1024 bounces (1 = direct light only)"
        )),
        Err(_) => Err(format!("'{s}' is not a whole number of bounces")),
    }
}

pub fn parse_env_sun(s: &str) -> Result<bool, String> {
    match s {
        "auto" => Ok(true),
        "off" => Ok(false),
        _ => Err(format!("'{s}' is not auto or off")),
    }
}

pub fn parse_on_off(s: &str) -> Result<bool, String> {
    match s {
        "on" => Ok(true),
        "off" => Ok(false),
        _ => Err(format!("'{s}' is not on or off")),
    }
}

pub fn parse_shadow_map_size(s: &str) -> Result<u32, String> {
    use crate::render::shadow::{MAX_MAP_SIZE, MIN_MAP_SIZE};
    if s == "auto" {
        return Ok(0);
    }
    let n: u32 = s.parse().map_err(|_| format!("'{s}' is neither auto nor a whole number"))?;
    if !(MIN_MAP_SIZE..=MAX_MAP_SIZE).contains(&n) || !n.is_power_of_two() {
        return Err(format!("{n}: a shadow map's side is a power of two from {MIN_MAP_SIZE} to {MAX_MAP_SIZE}"));
    }
    Ok(n)
}

pub fn parse_ao_radius(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(r) if r.is_finite() && r > 0.0 => Ok(r),
        _ => Err(format!("'{s}': the occlusion radius is a world-space distance, finite and > 0")),
    }
}

pub fn parse_ibl(s: &str) -> Result<(crate::render::IblMode, Option<u32>), String> {
    use crate::render::IblMode;
    match s {
        "split-sum" => Ok((IblMode::SplitSum, None)),
        "reference" => Ok((IblMode::Reference, None)),
        _ => match s.strip_prefix("reference=").map(|n| n.parse::<u32>()) {
            Some(Ok(n)) if (1..=1 << 20).contains(&n) => Ok((IblMode::Reference, Some(n))),
            _ => Err(format!("'{s}' is not split-sum, reference or reference=N (N from 1 to 1048576 samples per pixel)")),
        },
    }
}

pub fn parse_present_mode(s: &str) -> Result<crate::vk::PresentMode, String> {
    s.parse()
}

/// `--reference`: None for the supersampled raster, Some(spp) for the path tracer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceArg(pub Option<u32>);

pub fn parse_reference(s: &str) -> Result<ReferenceArg, String> {
    match s {
        "ss" => Ok(ReferenceArg(None)),
        "path" => Ok(ReferenceArg(Some(crate::render::path::DEFAULT_SPP))),
        _ => match s.strip_prefix("path=").map(str::parse::<u32>) {
            Some(Ok(n)) if n >= 1 => Ok(ReferenceArg(Some(n))),
            _ => Err(format!("'{s}' is not ss, path or path=SPP (SPP at least 1)")),
        },
    }
}

pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("'{s}' is not K/N with 1 <= K <= N (e.g. 2/4: the second of four shards)");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// `batch --exr`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BatchExr {
    F32,
    Half,
    None,
}

pub fn parse_exr(s: &str) -> Result<BatchExr, String> {
    match s {
        "f32" => Ok(BatchExr::F32),
        "half" => Ok(BatchExr::Half),
        "none" => Ok(BatchExr::None),
        _ => Err(format!("'{s}' is not f32, half or none")),
    }
}
