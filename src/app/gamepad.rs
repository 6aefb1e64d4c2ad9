//! Gamepad input through gilrs (cargo feature `gamepad`; it needs libudev-dev to build
//! on Linux). The samples' mapping: left stick X orbits about Y, left stick Y pitches,
//! D-pad Left/Right rotates the lights, A switches model. No gamepad, or gilrs failing
//! to start, means no gamepad input and nothing else.

use super::Action;

#[cfg(feature = "gamepad")]
mod imp {
    use super::super::input::{LIGHT_DEG_PER_SECOND, STICK_DEG_PER_SECOND};
    use super::Action;
    use gilrs::{Axis, Button, EventType, Gilrs};

    /// Stick deflection below which the stick counts as centred (worn sticks rest off zero).
    const DEAD_ZONE: f32 = 0.15;

    pub struct Gamepad {
        gilrs: Option<Gilrs>,
    }

    impl Gamepad {
        pub fn new() -> Gamepad {
            let gilrs = match Gilrs::new() {
                Ok(g) => Some(g),
                Err(e) => {
                    eprintln!("kagami view: gamepad input unavailable: {e}");
                    None
                }
            };
            Gamepad { gilrs }
        }

        pub fn poll(&mut self, dt: f32) -> Option<Vec<Action>> {
            let gilrs = self.gilrs.as_mut()?;
            let mut actions = Vec::new();
            while let Some(ev) = gilrs.next_event() {
                if let EventType::ButtonPressed(Button::South, _) = ev.event {
                    actions.push(Action::NextModel);
                }
            }
            for (_, pad) in gilrs.gamepads() {
                let axis = |a| {
                    let v = pad.value(a);
                    if v.abs() < DEAD_ZONE { 0.0 } else { v }
                };
                let (x, y) = (axis(Axis::LeftStickX), axis(Axis::LeftStickY));
                if x != 0.0 || y != 0.0 {
                    actions.push(Action::Orbit { yaw_deg: -x * STICK_DEG_PER_SECOND * dt, pitch_deg: y * STICK_DEG_PER_SECOND * dt });
                }
                let lights = pad.is_pressed(Button::DPadRight) as i32 - pad.is_pressed(Button::DPadLeft) as i32;
                if lights != 0 {
                    actions.push(Action::RotateLights(lights as f32 * LIGHT_DEG_PER_SECOND * dt));
                }
            }
            Some(actions).filter(|a| !a.is_empty())
        }
    }
}

#[cfg(not(feature = "gamepad"))]
mod imp {
    use super::Action;

    /// Built without the `gamepad` feature: never any input.
    pub struct Gamepad;

    impl Gamepad {
        pub fn new() -> Gamepad {
            Gamepad
        }
        pub fn poll(&mut self, _dt: f32) -> Option<Vec<Action>> {
            None
        }
    }
}

pub use imp::Gamepad;

impl Default for Gamepad {
    fn default() -> Self {
        Gamepad::new()
    }
}

/// Whether this build reads gamepads.
pub const ENABLED: bool = cfg!(feature = "gamepad");
