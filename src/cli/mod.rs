//! The command line: argument parsing, the offscreen job, device listing, goldens.

pub mod args;
mod values;
pub mod batch;
pub mod batch_report;
mod batch_path;
mod scenario;
mod bench;
pub mod furnace;
pub mod golden;
mod probe;
mod environment;
mod info;
mod inspect;
mod path;
mod render;
mod report;
mod view;

pub use args::{Cli, Command};

use std::process::ExitCode;

/// Exit statuses: 0 ok, 1 other failure, 2 bad arguments or input, 3 validation messages.
pub const EXIT_FAILURE: u8 = 1;
pub const EXIT_BAD_INPUT: u8 = 2;
pub const EXIT_VALIDATION: u8 = 3;

/// A failed command: what to print and the exit status.
#[derive(Debug)]
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl Failure {
    pub fn bad_input(message: impl Into<String>) -> Failure {
        Failure { code: EXIT_BAD_INPUT, message: message.into() }
    }
    pub fn other(message: impl Into<String>) -> Failure {
        Failure { code: EXIT_FAILURE, message: message.into() }
    }
}

impl From<crate::scene::Error> for Failure {
    fn from(e: crate::scene::Error) -> Self {
        Failure::bad_input(e.to_string())
    }
}

impl From<crate::render::Error> for Failure {
    fn from(e: crate::render::Error) -> Self {
        use crate::render::Error as R;
        use crate::vk::Error as V;
        match &e {
            R::Vk(V::NoSuchDevice { .. }) | R::Input(_) => Failure::bad_input(e.to_string()),
            _ => Failure::other(e.to_string()),
        }
    }
}

impl From<crate::vk::Error> for Failure {
    fn from(e: crate::vk::Error) -> Self {
        Failure::from(crate::render::Error::Vk(e))
    }
}

impl From<crate::output::Error> for Failure {
    fn from(e: crate::output::Error) -> Self {
        Failure::other(e.to_string())
    }
}

/// Parses the process arguments and runs the command.
pub fn main() -> ExitCode {
    use clap::Parser;
    // Rust ignores SIGPIPE, so a print into a closed pipe (`kagami devices | head -1`)
    // panics. Like any command-line tool, end quietly instead: the default action.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default, before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_BAD_INPUT } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    // First, while the process has one thread: on a machine without a GPU (and for
    // --device cpu) the Vulkan loader is given lavapipe alone (vk/drivers.rs).
    if let Some(choice) = cli.command.device_choice() {
        crate::vk::drivers::limit_to_cpu_driver(choice);
    }
    // Before any model loads (render loads on a thread of its own from the start).
    if let Some(dir) = texture_cache_flag(&cli.command) {
        crate::scene::texture_cache::set_cache_dir((dir.as_os_str() != "none").then(|| dir.clone()));
    }
    let basis_target = args::BasisTargetArg::resolve(basis_target_flag(&cli.command), crate::vk::drivers::limited());
    crate::scene::ktx2_texture::set_basis_target(basis_target);
    let result = match cli.command {
        Command::Render(a) => render::run(&a),
        Command::Devices(a) => info::devices(&a),
        Command::Golden(a) => golden::run(&a),
        Command::Probe(a) => probe::run(&a),
        Command::Furnace(a) => furnace::run(&a),
        Command::Inspect(a) => inspect::run(&a),
        Command::Convert(a) => info::convert(&a),
        Command::View(a) => view::run(&a),
        Command::Bench(a) => bench::run(&a),
        Command::Report(a) => report::run(&a),
        Command::Batch(a) => batch::run(&a),
        Command::BatchReport(a) => batch_report::merge(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("kagami: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

/// `--texture-cache` of the commands that take it (those with the environment flags).
fn texture_cache_flag(command: &Command) -> Option<&std::path::PathBuf> {
    match command {
        Command::Render(a) => a.env.texture_cache.as_ref(),
        Command::View(a) => a.env.texture_cache.as_ref(),
        Command::Bench(a) => a.render.env.texture_cache.as_ref(),
        Command::Batch(a) => a.texture_cache.as_ref(),
        _ => None,
    }
}

/// `--basis-target` of the commands that take it (those that take `--texture-cache`).
fn basis_target_flag(command: &Command) -> Option<args::BasisTargetArg> {
    match command {
        Command::Render(a) => a.env.basis_target,
        Command::View(a) => a.env.basis_target,
        Command::Bench(a) => a.render.env.basis_target,
        Command::Batch(a) => a.basis_target,
        _ => None,
    }
}

thread_local! {
    /// What happened to the pipeline cache of the current command (for `--stats`).
    pub static PIPELINE_CACHE_NOTE: std::cell::RefCell<String> = const { std::cell::RefCell::new(String::new()) };
}

/// Runs `body` with a Vulkan context, then checks the validation counts after every
/// Vulkan object (the context included) is gone, so messages raised at destruction count.
pub fn with_context<T>(device: &args::DeviceArgs, body: impl FnOnce(&crate::render::Context) -> Result<T, Failure>) -> Result<T, Failure> {
    let ctx = crate::render::Context::new(device.validation, device.device.0)?;
    let counts = ctx.instance.message_counts();
    let cache_path = match &device.pipeline_cache {
        Some(p) if p.as_os_str() == "none" => None,
        Some(p) => Some(p.clone()),
        None => crate::vk::cache::default_path(&ctx.device),
    };
    let used = ctx.device.load_pipeline_cache(cache_path.as_deref())?;
    PIPELINE_CACHE_NOTE.with(|n| {
        *n.borrow_mut() = match &cache_path {
            Some(p) if used => format!("pipeline cache {} (loaded)", p.display()),
            Some(p) => format!("pipeline cache {} (new)", p.display()),
            None => "pipeline cache off".to_string(),
        }
    });
    let value = body(&ctx);
    if let Some(p) = &cache_path {
        if let Err(e) = ctx.device.save_pipeline_cache(p) {
            crate::diag::warn(format!("the pipeline cache was not saved: {e}"));
        }
    }
    if device.validation {
        drop(ctx);
    } else {
        // Nothing is checked at destruction without the layer: the command is over, and
        // the process's exit frees what the driver holds, as a compiler leaves its heap.
        // Saves the driver's teardown (lavapipe: joining its threads, freeing its memory;
        // 5-6 ms of a 512x512 render on the 2-core machine).
        std::mem::forget(ctx);
    }
    let n = counts.validation_total();
    if device.validation && n > 0 {
        return Err(Failure { code: EXIT_VALIDATION, message: format!("{n} validation message(s) reported (see above)") });
    }
    value
}
