//! The one definition of FMI 2.0's C interface and enumerations in this workspace.
//!
//! - [`ffi`]: the C types and function types of `fmi2TypesPlatform.h` and
//!   `fmi2FunctionTypes.h` (no bindgen, no C headers needed at build time);
//! - [`enums`]: causality, variability, initial, base type, and the standard's table of
//!   legal combinations, and a [`Value`] of any access type.
//!
//! `fmi2-slave` (the export side) and `fmi2-host` (the host side) both use these, so a
//! signature or an enum value cannot differ between the two.

// Pure declarations and math: no unsafe anywhere, and none may creep in.
#![forbid(unsafe_code)]

pub mod enums;
pub mod ffi;

pub use enums::{
    Causality, Initial, Value, VarType, Variability, illegal_combination, initial_rule,
};
