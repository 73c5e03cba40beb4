//! The host side of FMI 2.0 co-simulation, on `libloading` (no bindgen, no C headers).
//!
//! - [`archive`]: open an `.fmu` (extracted into a private temporary folder that is
//!   removed on drop, with bounded sizes and no entry escaping it) or an unpacked folder;
//! - [`description`]: the modelDescription.xml reader (every element and attribute an
//!   importer uses, with the standard's defaults and rules; errors name element,
//!   attribute and line);
//! - [`library`]: the shared library of a platform and its resolved functions;
//! - [`instance`]: a safe instance API (common and co-simulation functions, FMU state,
//!   a per-instance logger written in C);
//! - [`isolated`]: an instance in a worker process (`fmi2-worker`), so a crashing FMU
//!   becomes an error of that instance instead of the end of the host;
//! - [`raw`]: the unchecked calls conformance suites need (NULL pointers, foreign handles).
//!
//! Every FMU is treated as hostile: statuses are read as C `int`s, strings it returns are
//! checked for NULL and copied, and nothing unwinds into its code.

pub mod archive;
pub mod description;
pub mod fmu;
pub mod instance;
pub mod isolated;
pub mod library;
pub mod logger;
pub mod raw;

pub use fmi2_types::{Causality, Initial, Value, VarType, Variability, ffi};
pub use fmu::{Fmu, FmuError, OpenOptions, read_description};
pub use instance::{CallError, CallResult, Instance, StepStatus};
pub use logger::{LogRecord, Logger};
