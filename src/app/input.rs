//! Camera and light control: what a drag, a wheel step, a key or a stick does to the
//! scene. Pure functions on scene values, so that they can be tested without a window.

use super::Action;
use crate::brdf::ShadingModel;
use crate::scene::{Camera, Light};
use glam::{Quat, Vec3};
use winit::keyboard::KeyCode;

/// Degrees of orbit per pixel of mouse drag.
pub const ORBIT_DEG_PER_PIXEL: f32 = 0.25;
/// Distance factor per wheel line: 10% closer per notch.
pub const DOLLY_PER_LINE: f32 = 0.9;
/// Light rotation while Left/Right is held: the samples turn 1° per frame at 60 fps.
pub const LIGHT_DEG_PER_SECOND: f32 = 90.0;
/// Orbit speed of a fully deflected stick.
pub const STICK_DEG_PER_SECOND: f32 = 90.0;
/// Pitch stays this far from the poles, so the view never flips over the up axis.
const POLE_MARGIN_DEG: f32 = 1.0;

/// Orbits the eye about the target: `yaw_deg` about the up axis, `pitch_deg` about the
/// axis perpendicular to the view direction and up (positive looks from higher up).
pub fn orbit(cam: &mut Camera, yaw_deg: f32, pitch_deg: f32) {
    let up = cam.up.normalize_or(Vec3::Y);
    let offset = Quat::from_axis_angle(up, yaw_deg.to_radians()) * (cam.eye - cam.target);
    let polar = offset.angle_between(up).to_degrees();
    let new_polar = (polar - pitch_deg).clamp(POLE_MARGIN_DEG, 180.0 - POLE_MARGIN_DEG);
    let right = up.cross(offset).normalize_or_zero();
    let offset = if right == Vec3::ZERO { offset } else { Quat::from_axis_angle(right, (new_polar - polar).to_radians()) * offset };
    cam.eye = cam.target + offset;
}

/// Moves the eye towards (factor < 1) or away from the target.
pub fn dolly(cam: &mut Camera, factor: f32) {
    let offset = cam.eye - cam.target;
    let d = offset.length();
    // Never onto the target (the view direction would vanish) nor past the far plane.
    let new_d = (d * factor).clamp(cam.near.max(1e-4), cam.far * 0.5);
    if d > 0.0 {
        cam.eye = cam.target + offset * (new_d / d);
    }
}

/// Pans eye and target together so the point under the cursor follows it; `dx`, `dy` in
/// pixels of a `height`-pixel-high view.
pub fn pan(cam: &mut Camera, dx: f32, dy: f32, height: u32) {
    let forward = (cam.target - cam.eye).normalize_or_zero();
    let right = forward.cross(cam.up).normalize_or_zero();
    let up = right.cross(forward);
    // World units per pixel at the target's distance.
    let d = (cam.target - cam.eye).length();
    let per_px = 2.0 * d * (cam.fov_y_deg.to_radians() * 0.5).tan() / height.max(1) as f32;
    let shift = (-dx * right + dy * up) * per_px;
    cam.eye += shift;
    cam.target += shift;
}

/// Rotates every light's direction about +Y.
pub fn rotate_lights(lights: &mut [Light], deg: f32) {
    let q = Quat::from_rotation_y(deg.to_radians());
    for l in lights {
        l.direction = q * l.direction;
    }
}

/// The shading model of each number key: key 1 is the first (the window, `view --help`
/// and the script's `shading N` all read this table).
pub const SHADING_KEYS: [ShadingModel; 5] = [ShadingModel::Lambert, ShadingModel::Simple, ShadingModel::Disney, ShadingModel::Standard, ShadingModel::Frostbite];

/// The shading model of number key `n` (1-based), if it has one.
pub fn shading_key(n: usize) -> Option<ShadingModel> {
    n.checked_sub(1).and_then(|i| SHADING_KEYS.get(i)).copied()
}

/// What a key press does (held keys are handled per frame by `held_light_rate`).
pub fn key_action(code: KeyCode) -> Option<Action> {
    Some(match code {
        KeyCode::Space | KeyCode::Tab => Action::NextModel,
        KeyCode::Digit1 | KeyCode::Numpad1 => Action::Shading(shading_key(1)?),
        KeyCode::Digit2 | KeyCode::Numpad2 => Action::Shading(shading_key(2)?),
        KeyCode::Digit3 | KeyCode::Numpad3 => Action::Shading(shading_key(3)?),
        KeyCode::Digit4 | KeyCode::Numpad4 => Action::Shading(shading_key(4)?),
        KeyCode::Digit5 | KeyCode::Numpad5 => Action::Shading(shading_key(5)?),
        KeyCode::Digit6 | KeyCode::Numpad6 => Action::Shading(shading_key(6)?),
        KeyCode::Digit7 | KeyCode::Numpad7 => Action::Shading(shading_key(7)?),
        KeyCode::Digit8 | KeyCode::Numpad8 => Action::Shading(shading_key(8)?),
        KeyCode::Digit9 | KeyCode::Numpad9 => Action::Shading(shading_key(9)?),
        KeyCode::KeyC => Action::ToggleColor,
        KeyCode::KeyR => Action::ResetCamera,
        KeyCode::KeyP | KeyCode::F12 => Action::Screenshot(None),
        // Playback, as video players have it: K plays or pauses, J and L jump a second
        // back and on, comma and period one frame of PLAYBACK_STEP_S, Home to the start.
        KeyCode::KeyK => Action::TogglePlay,
        KeyCode::KeyJ => Action::SeekBy(-1.0),
        KeyCode::KeyL => Action::SeekBy(1.0),
        KeyCode::Comma => Action::SeekBy(-super::PLAYBACK_STEP_S),
        KeyCode::Period => Action::SeekBy(super::PLAYBACK_STEP_S),
        KeyCode::Home => Action::SeekTo(0.0),
        KeyCode::Escape => Action::Quit,
        _ => return None,
    })
}

/// Mouse and held-key state of the window.
#[derive(Debug, Default)]
pub struct Pointer {
    pub left: bool,
    pub right: bool,
    pub shift: bool,
    pub last: Option<(f64, f64)>,
    pub left_key: bool,
    pub right_key: bool,
}

impl Pointer {
    /// The action a cursor move to (x, y) makes, given the buttons held.
    pub fn moved(&mut self, x: f64, y: f64) -> Option<Action> {
        let last = self.last.replace((x, y));
        let (lx, ly) = last?;
        let (dx, dy) = ((x - lx) as f32, (y - ly) as f32);
        if self.right || (self.left && self.shift) {
            Some(Action::Pan { dx, dy })
        } else if self.left {
            Some(Action::Orbit { yaw_deg: -dx * ORBIT_DEG_PER_PIXEL, pitch_deg: dy * ORBIT_DEG_PER_PIXEL })
        } else {
            None
        }
    }

    /// Light rotation in degrees per second from the held arrow keys.
    pub fn held_light_rate(&self) -> f32 {
        (self.right_key as i32 - self.left_key as i32) as f32 * LIGHT_DEG_PER_SECOND
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> Camera {
        Camera { eye: Vec3::new(0.0, 0.0, 5.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 60.0, near: 0.1, far: 100.0 }
    }

    #[test]
    fn orbit_keeps_distance_and_stops_short_of_the_pole() {
        let mut c = cam();
        orbit(&mut c, 90.0, 0.0);
        assert!((c.eye - Vec3::new(5.0, 0.0, 0.0)).length() < 1e-4, "{:?}", c.eye);
        orbit(&mut c, 0.0, 200.0);
        assert!((c.eye.length() - 5.0).abs() < 1e-4);
        let polar = c.eye.angle_between(Vec3::Y).to_degrees();
        assert!((polar - POLE_MARGIN_DEG).abs() < 1e-2, "{polar}");
    }

    #[test]
    fn dolly_pan_and_lights() {
        let mut c = cam();
        dolly(&mut c, 0.5);
        assert!((c.eye.z - 2.5).abs() < 1e-5);
        pan(&mut c, 10.0, 0.0, 100);
        assert!(c.target.x < 0.0 && (c.eye - c.target).z > 0.0);
        let mut l = [Light::directional(Vec3::X, Vec3::ONE)];
        rotate_lights(&mut l, 90.0);
        assert!((l[0].direction - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-5);
    }
}
