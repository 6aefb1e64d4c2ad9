//! Ctrl-C during a path-traced frame: the accumulation stops and the frame so far is
//! written; a second Ctrl-C ends the process as usual.

use std::sync::atomic::{AtomicBool, Ordering};

/// Set by the SIGINT handler while a path-traced frame accumulates.
static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_sigint(_: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
}

/// Ctrl-C stops the accumulation (the frame so far is written) while this lives; a
/// second Ctrl-C ends the process as usual.
pub struct InterruptGuard {
    previous: libc::sighandler_t,
}

impl InterruptGuard {
    pub fn install() -> InterruptGuard {
        STOP.store(false, Ordering::SeqCst);
        // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
        let previous = unsafe {
            libc::signal(
                libc::SIGINT,
                on_sigint as extern "C" fn(libc::c_int) as libc::sighandler_t,
            )
        };
        InterruptGuard { previous }
    }
    pub fn stopped(&self) -> bool {
        if STOP.load(Ordering::SeqCst) {
            // The next Ctrl-C is the default's again.
            // SAFETY: restoring the handler that was installed before.
            unsafe { libc::signal(libc::SIGINT, self.previous) };
            return true;
        }
        false
    }
}

impl Drop for InterruptGuard {
    fn drop(&mut self) {
        // SAFETY: as in `stopped`.
        unsafe { libc::signal(libc::SIGINT, self.previous) };
    }
}

