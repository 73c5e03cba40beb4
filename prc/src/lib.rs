//! Control and model math of prc-fmu, free of any FMI code.
//!
//! The modules follow the paper (*Observer-based predictive repetitive control*) and the
//! interface contract in docs/interface.md:
//! the plant side (`model` → `realization` → `discretize` → `plant`), the
//! controller side (`internal_model` → `augmented` → `dare` → `observer`, `mpc`,
//! `constraints`, `controller`) and the built-in reference (`trajectory`).

// Pure declarations and math: no unsafe except the one call of blockmv's AVX variant after
// the run-time CPU check (`deny`, so that one call must say `allow` where it stands).
#![deny(unsafe_code)]

pub mod analysis;
pub mod augmented;
pub mod baselines;
mod blockmv;
pub mod closed_loop;
pub mod constraints;
pub mod controller;
pub mod dare;
pub mod delay;
pub mod discretize;
pub mod internal_model;
pub mod model;
pub mod mpc;
pub mod observer;
pub mod params;
pub mod periodic;
pub mod plant;
pub mod realization;
pub mod reduced_observer;
mod simd;
#[cfg(test)]
mod test_rng;
pub mod trajectory;
mod triangular;
