//! `cosim`: a general FMI 2.0 co-simulation master. It runs any FMI 2.0 co-simulation
//! FMUs (through `fmi2_host`, the workspace's host layer) and knows none of them.
//!
//! - [`system`]: the TOML system description, validated against the FMUs' model
//!   descriptions with located messages, and the run of one FMU without a file;
//! - [`ssp`]: SSP packages (`.ssp`, `.ssd`) read into the same validated system;
//! - [`schedule`]: the exchange order (direct feedthrough, algebraic loops);
//! - [`master`]: the run through the FMI API ([`component`]: an FMU in this process or
//!   isolated in a worker process); [`recording`]: what it records;
//! - [`signal`]: CSV input signals; [`output`]: CSV results; [`plot`]: the PNG of a run,
//!   drawn with [`chart`], the one chart model of the workspace (panels of series);
//!   [`report`]: the tracking-error table; [`info`]: `cosim info`;
//! - [`cli`]: the `run` command (also used by the project's tooling); [`logging`]: the
//!   process logger.

// No FFI of its own: every FMI call goes through fmi2_host's safe API.
#![forbid(unsafe_code)]

pub mod chart;
pub mod cli;
pub mod component;
pub mod info;
pub mod logging;
pub mod master;
pub mod model;
pub mod output;
pub mod plot;
pub mod png_out;
pub mod recording;
pub mod report;
pub mod schedule;
pub mod signal;
pub mod ssp;
pub mod stream;
pub mod system;
pub mod text_cache;
pub mod unpacking;

/// `m`'s guard, also when another thread panicked while holding it: the data behind the
/// crate's mutexes (caches, slots, queues) stays valid whatever a panic interrupted.
pub(crate) fn lock<T>(m: &std::sync::Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The cores this process may use (`std::thread::available_parallelism`, 1 when unknown),
/// asked once per process: on Linux every ask reads the cgroup's CPU quota files, ~40 µs
/// here, and a run asked five times, three of them on its critical path.
pub(crate) fn cores() -> usize {
    static CORES: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *CORES
        .get_or_init(|| std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get))
}
