//! The unchecked layer, for conformance suites that call an FMU's functions with NULL
//! pointers, foreign handles or in illegal states: the strictly resolved function table
//! and the C logger's callbacks, with no state tracking in between.

pub use crate::library::strict::Fmi2Library;
pub use crate::logger::{LogRecord, Logger};
pub use fmi2_types::ffi::*;
