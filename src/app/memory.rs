//! What `kagami view --frames` prints of its memory (tests/window.rs's leak test reads
//! it): resident memory, the heap's live bytes, and (printed by the caller) the device
//! memory in use.

/// In `--frames` mode resident memory is printed every this many frames (frames 100
/// and 300 are what the leak test compares).
pub const RSS_EVERY: u64 = 100;

/// `RSS_EVERY`, or the environment's `KAGAMI_RSS_EVERY` (a finer trace for finding
/// where memory grows).
pub fn rss_every() -> u64 {
    std::env::var("KAGAMI_RSS_EVERY").ok().and_then(|v| v.parse().ok()).filter(|&n| n > 0).unwrap_or(RSS_EVERY)
}
/// Bytes the process's malloc holds live, in kB (glibc's mallinfo2: chunks in use in
/// the arenas plus mmapped blocks), where available. Unlike VmRSS this does not count
/// freed memory that the heap keeps because a live chunk sits above it; with a
/// multithreaded driver that fragmentation differs from run to run by 10-20 MiB.
pub fn heap_in_use_kb() -> Option<u64> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        /// glibc's `struct mallinfo2` (malloc.h): ten size_t fields.
        #[repr(C)]
        #[allow(dead_code)] // filled in by glibc; two of the fields are read
        struct MallInfo2 {
            arena: usize,
            ordblks: usize,
            smblks: usize,
            hblks: usize,
            hblkhd: usize,
            usmblks: usize,
            fsmblks: usize,
            uordblks: usize,
            fordblks: usize,
            keepcost: usize,
        }
        extern "C" {
            fn mallinfo2() -> MallInfo2;
        }
        // SAFETY: mallinfo2 takes no arguments and returns a plain struct (glibc >= 2.33).
        let m = unsafe { mallinfo2() };
        Some(((m.uordblks + m.hblkhd) / 1024) as u64)
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    None
}

/// The window's resident memory in kB (VmRSS of /proc/self/status), where available.
pub fn resident_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
