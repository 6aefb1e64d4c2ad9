//! Replayed input for tests and demos (`--script FILE`): one command per line,
//! `at FRAME COMMAND ARGS...`, `#` starts a comment. Frames count loop iterations,
//! drawn or not (a minimized window counts frames without drawing them).

use super::{Action, Error, Result};
use crate::brdf::ShadingModel;
use std::path::{Path, PathBuf};

/// What a script line does.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// Something a person could do with keyboard, mouse or window.
    Act(Action),
    /// Hold the frame counter (frames keep drawing) until the file exists.
    WaitFile(PathBuf),
    /// Hold the frame counter until the shader watcher has finished a reload attempt
    /// (successful or not) that it started after the previous wait-reload.
    WaitReload,
}

impl std::fmt::Display for Step {
    /// As the script file writes it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Step::Act(a) => write!(f, "{a:?}"),
            Step::WaitFile(p) => write!(f, "wait-file {}", p.display()),
            Step::WaitReload => f.write_str("wait-reload"),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    pub frame: u64,
    pub step: Step,
}

/// A parsed script, in frame order (lines of one frame keep their order).
#[derive(Clone, Debug, Default)]
pub struct Script {
    events: Vec<Event>,
    next: usize,
}

// The commands are listed for users in `kagami view --help` (src/cli/view.rs).

fn parse_step(cmd: &str, args: &[&str]) -> std::result::Result<Step, String> {
    let num = |i: usize| -> std::result::Result<f32, String> {
        let s = args.get(i).ok_or_else(|| format!("{cmd} needs {} argument(s)", i + 1))?;
        s.parse::<f32>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("'{s}' is not a number"))
    };
    let path = || -> std::result::Result<PathBuf, String> { args.first().map(PathBuf::from).ok_or_else(|| format!("{cmd} needs a path")) };
    let act = Step::Act;
    Ok(match cmd {
        "orbit" => act(Action::Orbit { yaw_deg: num(0)?, pitch_deg: num(1)? }),
        "dolly" => act(Action::Dolly(num(0)?)),
        "pan" => act(Action::Pan { dx: num(0)?, dy: num(1)? }),
        "lights" => act(Action::RotateLights(num(0)?)),
        "next-model" => act(Action::NextModel),
        "shading" => {
            let keys = crate::app::input::SHADING_KEYS.len();
            let a = args.first().ok_or_else(|| format!("shading needs 1-{keys} or a model name"))?;
            let model = match a.parse::<usize>() {
                Ok(n) => crate::app::input::shading_key(n).ok_or_else(|| format!("shading {n}: the keys are 1-{keys}"))?,
                Err(_) => a.parse::<ShadingModel>()?,
            };
            act(Action::Shading(model))
        }
        "color" | "colour" => act(Action::ToggleColor),
        "reset-camera" => act(Action::ResetCamera),
        "resize" => {
            let (w, h) = crate::parse::parse_size(args.first().ok_or("resize needs WxH")?)?;
            act(Action::Resize(w, h))
        }
        "minimize" => act(Action::Minimize),
        "restore" => act(Action::Restore),
        "screenshot" => act(Action::Screenshot(Some(path()?))),
        "wait-file" => Step::WaitFile(path()?),
        "wait-reload" => Step::WaitReload,
        "play" => act(Action::Play(true)),
        "pause" => act(Action::Play(false)),
        "seek" => act(Action::SeekTo(num(0)?)),
        "advance" => act(Action::SeekBy(num(0)?)),
        "quit" => act(Action::Quit),
        _ => return Err(format!("unknown command '{cmd}'")),
    })
}

impl Script {
    pub fn parse(text: &str, file: &Path) -> Result<Script> {
        let mut events = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let err = |msg: String| Error::Script { file: file.display().to_string(), line: n + 1, msg };
            let words: Vec<&str> = line.split_whitespace().collect();
            let (frame, cmd, args) = match words.as_slice() {
                ["at", frame, cmd, args @ ..] => (frame, cmd, args),
                _ => return Err(err("expected `at FRAME COMMAND ...`".into())),
            };
            let frame: u64 = frame.parse().map_err(|_| err(format!("'{frame}' is not a frame number")))?;
            let step = parse_step(cmd, args).map_err(err)?;
            events.push(Event { frame, step });
        }
        // Stable: lines of the same frame keep the file's order.
        events.sort_by_key(|e| e.frame);
        Ok(Script { events, next: 0 })
    }

    pub fn load(path: &Path) -> Result<Script> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io { path: path.display().to_string(), msg: e.to_string() })?;
        Script::parse(&text, path)
    }

    /// The next step due at or before `frame`, without consuming it.
    pub fn peek(&self, frame: u64) -> Option<&Step> {
        self.events.get(self.next).filter(|e| e.frame <= frame).map(|e| &e.step)
    }

    /// Consumes the step `peek` returned.
    pub fn advance(&mut self) {
        self.next += 1;
    }

    /// The last frame any step is scheduled at.
    pub fn last_frame(&self) -> Option<u64> {
        self.events.last().map(|e| e.frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waiting_steps_read_as_the_script_writes_them() {
        assert_eq!(Step::WaitFile(PathBuf::from("/tmp/go")).to_string(), "wait-file /tmp/go");
        assert_eq!(Step::WaitReload.to_string(), "wait-reload");
    }

    #[test]
    fn parses_every_command_and_reports_bad_lines() {
        let text = "# demo\nat 10 orbit 30 -5\nat 5 resize 640x480\nat 20 minimize\nat 30 restore\nat 40 next-model\n\
                    at 50 shading 2\nat 51 shading disney\nat 60 color\nat 70 lights 45\nat 80 screenshot a.png\nat 81 wait-file f\nat 82 wait-reload\n\
                    at 83 pause\nat 84 seek 1.5\nat 85 advance -0.25\nat 86 play\n";
        let mut s = Script::parse(text, Path::new("t.script")).unwrap();
        assert_eq!(s.peek(4), None);
        assert_eq!(s.peek(5), Some(&Step::Act(Action::Resize(640, 480))));
        s.advance();
        assert_eq!(s.peek(10), Some(&Step::Act(Action::Orbit { yaw_deg: 30.0, pitch_deg: -5.0 })));
        assert_eq!(s.last_frame(), Some(86));
        let steps: Vec<Step> = std::iter::from_fn(|| {
            let step = s.peek(u64::MAX).cloned();
            s.advance();
            step
        })
        .collect();
        let tail = &steps[steps.len() - 4..];
        assert_eq!(tail, [Action::Play(false), Action::SeekTo(1.5), Action::SeekBy(-0.25), Action::Play(true)].map(Step::Act));
        let e = Script::parse("at 1 orbit 1 0\nat x orbit\n", Path::new("t.script")).unwrap_err();
        assert_eq!(e.to_string(), "t.script:2: 'x' is not a frame number");
        let e = Script::parse("at 3 fly\n", Path::new("t.script")).unwrap_err();
        assert!(e.to_string().contains("unknown command 'fly'"), "{e}");
    }
}
