//! Test support for FMI 2.0 co-simulation slaves, on the host layer `fmi2-host`:
//!
//! * [`Recorder`]: the host's C logger, keeping every message an FMU sends, so tests can
//!   assert on statuses, categories and texts;
//! * [`Fmi2Library`]: every exported function of a built FMU shared library, resolved
//!   strictly, to drive the binary exactly as a host would (the host layer's raw table);
//! * [`slave`]: a minimal handle over a library or an FMU crate's linked rlib, for
//!   benchmarks and allocation counts; [`alloc`]: a counting global allocator;
//! * [`fuzz`]: the text mutator and fixed-seed runner of the readers' fuzz tests;
//! * [`plot`]: curves read back out of a PNG plot, to check a figure against its data;
//! * [`process`]: whether a process the tests started or killed is gone.

pub mod alloc;
pub mod fuzz;
pub mod plot;
pub mod process;
pub mod slave;

pub use fmi2_host::ffi::*;
pub use fmi2_host::raw::Fmi2Library;
pub use fmi2_host::{LogRecord, Logger as Recorder};
