//! What kagami tells the user besides its results: warnings and the progress of long
//! phases.
//!
//! Every warning goes through [`warn`]. It is printed on stderr once per process (a batch
//! that loads the same model for five scenarios prints its missing texture once), and it is
//! recorded by every [`capture`] open on the calling thread, so that `--strict` can turn
//! the warnings of one command, or of one batch scenario, into a failure.

use std::cell::RefCell;
use std::collections::HashSet;
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::Duration;

/// Messages printed so far, so that a repeated one is printed once.
static PRINTED: Mutex<Option<HashSet<String>>> = Mutex::new(None);

thread_local! {
    /// The warnings of the captures open on this thread, innermost last.
    static CAPTURES: RefCell<Vec<Vec<String>>> = const { RefCell::new(Vec::new()) };
}

/// Reports a warning: printed as `kagami: warning: MSG` unless the same message was
/// printed before, and recorded by every capture open on this thread.
pub fn warn(msg: impl Into<String>) {
    let msg = msg.into();
    CAPTURES.with(|c| {
        for scope in c.borrow_mut().iter_mut() {
            scope.push(msg.clone());
        }
    });
    let first = match PRINTED.lock() {
        Ok(mut p) => p.get_or_insert_with(HashSet::new).insert(msg.clone()),
        // A thread panicked while holding the set: print rather than lose the warning.
        Err(_) => true,
    };
    if first {
        eprintln!("kagami: warning: {msg}");
    }
}

/// Reports each of `warnings` (a loader's list).
pub fn warn_all(warnings: &[String]) {
    for w in warnings {
        warn(w.clone());
    }
}

/// Runs `body` and returns what it returned with the warnings it reported on this thread
/// (those printed already included).
pub fn capture<R>(body: impl FnOnce() -> R) -> (R, Vec<String>) {
    CAPTURES.with(|c| c.borrow_mut().push(Vec::new()));
    // Popped by the guard even when `body` unwinds, so a later capture starts clean.
    struct Pop;
    impl Drop for Pop {
        fn drop(&mut self) {
            CAPTURES.with(|c| {
                c.borrow_mut().pop();
            });
        }
    }
    let pop = Pop;
    let r = body();
    let got = CAPTURES.with(|c| c.borrow().last().cloned().unwrap_or_default());
    drop(pop);
    (r, got)
}

/// How long a phase runs before its progress is shown: a phase shorter than this is not
/// worth a line on the terminal.
pub const PROGRESS_AFTER: Duration = Duration::from_secs(1);

/// A phase that may take long (an environment's prefilter, a large HDR's decode): after
/// PROGRESS_AFTER, and only when stderr is a terminal, a spinner with the phase's name and
/// its elapsed time runs until the guard is dropped. Nothing is shown in pipes or CI logs.
pub struct Activity {
    stop: Option<std::sync::mpsc::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Activity {
    pub fn start(what: impl Into<String>) -> Activity {
        if !std::io::stderr().is_terminal() {
            return Activity { stop: None, thread: None };
        }
        let what = what.into();
        let (stop, stopped) = std::sync::mpsc::channel::<()>();
        let thread = std::thread::spawn(move || {
            if stopped.recv_timeout(PROGRESS_AFTER).is_ok() {
                return;
            }
            let bar = indicatif::ProgressBar::new_spinner();
            if let Ok(style) = indicatif::ProgressStyle::with_template("kagami: {spinner} {msg} ({elapsed})") {
                bar.set_style(style);
            }
            bar.set_message(what);
            bar.enable_steady_tick(Duration::from_millis(100));
            // Until the guard is dropped (or its sender is gone).
            let _ = stopped.recv();
            bar.finish_and_clear();
        });
        Activity { stop: Some(stop), thread: Some(thread) }
    }
}

impl Drop for Activity {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn captures_nest_and_see_repeated_warnings() {
        let (((), inner), outer) = capture(|| {
            warn("diag test: a");
            let r = capture(|| warn("diag test: b"));
            // Printed once already: still recorded.
            warn("diag test: a");
            r
        });
        assert_eq!(inner, ["diag test: b"]);
        assert_eq!(outer, ["diag test: a", "diag test: b", "diag test: a"]);
        let ((), none) = capture(|| ());
        assert!(none.is_empty());
    }

    #[test]
    fn a_capture_sees_only_its_own_thread() {
        let ((), got) = capture(|| {
            std::thread::spawn(|| warn("diag test: elsewhere")).join().unwrap();
        });
        assert!(got.is_empty(), "{got:?}");
    }
}
