//! `cosim`: a general FMI 2.0 co-simulation master, and the packaging of this
//! workspace's FMUs.
//!
//! - [`system`]: the TOML system description, validated against the FMUs' model
//!   descriptions with located messages;
//! - [`schedule`]: the exchange order (direct feedthrough, algebraic loops);
//! - [`master`]: the run through the FMI API (the `fmi` crate);
//! - [`signal`]: CSV input signals; [`output`]: CSV results; [`plot`]: the PNG;
//!   [`report`]: the tracking-error table; [`info`]: `cosim info`;
//! - [`package`]: `cosim package`;
//! - [`analyze`]: `cosim analyze` (the design analysis of `prc::analysis`);
//!   [`study`]: `cosim study`; [`figures`]: their charts; [`cli_extra`]: their options.

pub mod analyze;
pub mod cli_extra;
pub mod figures;
pub mod info;
pub mod logging;
pub mod master;
pub mod model;
pub mod output;
pub mod package;
pub mod plot;
pub mod report;
pub mod schedule;
pub mod signal;
pub mod study;
pub mod system;
