//! The tooling of prc-fmu, the one place that knows this project's FMUs, systems and
//! studies (the master, `cosim`, runs any FMU and knows none of them):
//!
//! - [`package`]: build the FMU crates and write `target/fmu/*.fmu`; [`ssp`]: the closed
//!   loop as `target/fmu/ArmPrc.ssp`;
//! - [`generate`]: the FMU pair and the SSP for the user's own plant (`prc-fmu generate`);
//! - [`demo`]: the default system (ArmPlant + PrcController, Table 1, three periods);
//! - [`analyze`]: the design analysis of `prc::analysis` (`prc-fmu analyze`);
//! - [`study`]: the report's experiments (`prc-fmu study`), charts with [`cosim::chart`];
//! - [`cli`]: the options of `analyze` and `study`;
//! - [`sweep`]: parameter sweeps and Monte-Carlo studies (`prc-fmu sweep`).

#![forbid(unsafe_code)]

pub mod analyze;
pub mod cli;
pub mod demo;
pub mod generate;
pub mod package;
pub mod ssp;
pub mod study;
pub mod sweep;
