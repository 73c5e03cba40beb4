//! The tooling of prc-fmu, the one place that knows this project's FMUs, systems and
//! studies (the master, `cosim`, runs any FMU and knows none of them):
//!
//! - [`package`]: build the FMU crates and write `target/fmu/*.fmu`;
//! - [`demo`]: the default system (ArmPlant + PrcController, Table 1, three periods);
//! - [`analyze`]: the design analysis of `prc::analysis` (`prc-fmu analyze`);
//! - [`study`]: the report's experiments (`prc-fmu study`), charts with [`cosim::chart`];
//! - [`cli`]: the options of `analyze` and `study`.

pub mod analyze;
pub mod cli;
pub mod demo;
pub mod package;
pub mod study;
