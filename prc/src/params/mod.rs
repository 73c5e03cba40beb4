//! The parameter ↔ configuration map: one table ([`PARAMS`]) of the controller parameters
//! a user sets by name (the PrcController FMU's variables, `prc-fmu analyze --set`, the
//! study's configurations) with type, range, default and description, and the maps
//! between a set of values ([`ParamSet`]) and a [`ControllerConfig`], including the
//! integer codes of the enumerations (`internal_model`, `observer_weighting`,
//! `laguerre_n`, `observer`).
//!
//! No FMI here: the FMU builds its variable entries from [`PARAMS`] and assigns the value
//! references. The limits are per channel: [`PARAMS`] holds those of the two-channel arm
//! (`u1_min`, …, `y2_max`); [`limit_params`] gives them for any p outputs × m inputs
//! (channels 1–2 as in [`PARAMS`]) and [`channel_limits`] reads them back by name.
#![warn(missing_docs)]

use crate::constraints::Limits;
use crate::controller::{ConfigError, ControllerConfig, MAX_DESIGN_DELAY};
use crate::internal_model::InternalModelForm;
use crate::mpc::InputBasis;
use crate::observer::{ObserverForm, ObserverWeighting};

/// "No limit": any |limit| ≥ 1e300 (or ±inf) means unconstrained (docs/interface.md §5).
pub const NO_LIMIT: f64 = 1e300;
/// Largest Np, Nc and harmonics K: the design's memory and time grow with Np·Nc and with
/// (2K+1)³. At Np = 2000, Nc = 100 it takes 0.8 s and 360 MB, at K = 100 (modal) about
/// 2 s, while Np = Nc = 2000 took 27 s and 6 GB, K = 200 18 s, and the former bounds
/// (10000, 100000) would exhaust the host's memory or never finish.
pub const MAX_NP: f64 = 2000.0;
/// See [`MAX_NP`].
pub const MAX_NC: f64 = 100.0;
/// See [`MAX_NP`].
pub const MAX_HARMONICS: f64 = 100.0;

/// A parameter value, typed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A real number.
    Real(f64),
    /// An integer (counts and enumeration codes).
    Integer(i32),
    /// A flag.
    Boolean(bool),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Integer(i) => write!(f, "{i}"),
            Value::Boolean(b) => write!(f, "{b}"),
        }
    }
}

/// One parameter: its name (the FMU variable name), default (which fixes the type),
/// admissible range (checked on every set), unit and one-line description.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    /// Name.
    pub name: &'static str,
    /// Default value (the paper's Table 1 where it has one).
    pub default: Value,
    /// Closed range [min, max] (Integer and Real), if any.
    pub range: Option<(f64, f64)>,
    /// Unit (`s`, `deg`), if any.
    pub unit: Option<&'static str>,
    /// One-line description.
    pub description: &'static str,
}

impl Param {
    /// An operating limit (`u1_min` … `y2_max`, `constrain_all_moves`): the constrained
    /// move only, not the linear design.
    pub fn is_limit(&self) -> bool {
        self.name.ends_with("_min") || self.name.ends_with("_max") || self.name == LIMIT_ALL
    }
}

const LIMIT_ALL: &str = "constrain_all_moves";

const fn real(name: &'static str, default: f64, description: &'static str) -> Param {
    Param {
        name,
        default: Value::Real(default),
        range: None,
        unit: None,
        description,
    }
}

const fn int(name: &'static str, default: i32, lo: f64, hi: f64, d: &'static str) -> Param {
    Param {
        name,
        default: Value::Integer(default),
        range: Some((lo, hi)),
        unit: None,
        description: d,
    }
}

const fn boolean(name: &'static str, default: bool, description: &'static str) -> Param {
    Param {
        name,
        default: Value::Boolean(default),
        range: None,
        unit: None,
        description,
    }
}

const fn with_unit(mut p: Param, unit: &'static str) -> Param {
    p.unit = Some(unit);
    p
}

/// Index of each parameter in [`PARAMS`].
#[allow(missing_docs)]
pub mod id {
    pub const TS: usize = 0;
    pub const NP: usize = 1;
    pub const NC: usize = 2;
    pub const RC: usize = 3;
    pub const ROB: usize = 4;
    pub const PERIOD: usize = 5;
    pub const HARMONICS: usize = 6;
    pub const INTERNAL_MODEL: usize = 7;
    pub const START_AT_REST: usize = 8;
    pub const U1_MIN: usize = 9;
    pub const U1_MAX: usize = 10;
    pub const U2_MIN: usize = 11;
    pub const U2_MAX: usize = 12;
    pub const DU1_MAX: usize = 13;
    pub const DU2_MAX: usize = 14;
    pub const Y1_MIN: usize = 15;
    pub const Y1_MAX: usize = 16;
    pub const Y2_MIN: usize = 17;
    pub const Y2_MAX: usize = 18;
    pub const CONSTRAIN_ALL_MOVES: usize = 19;
    pub const OBSERVER_WEIGHTING: usize = 20;
    pub const WEIGHT_EXPONENT: usize = 21;
    pub const LAGUERRE_A: usize = 22;
    pub const LAGUERRE_N: usize = 23;
    pub const START_PERIODIC: usize = 24;
    pub const DESIGN_DELAY: usize = 25;
    pub const OBSERVER: usize = 26;
}

/// Number of parameters in [`PARAMS`].
pub const N_PARAMS: usize = 27;

/// The parameter table, indexed by [`id`].
pub const PARAMS: [Param; N_PARAMS] = [
    with_unit(real("Ts", 0.05, "Sampling interval (> 0)"), "s"),
    int("Np", 20, 1.0, MAX_NP, "Prediction horizon (>= Nc)"),
    int(
        "Nc",
        6,
        1.0,
        MAX_NC,
        "Control horizon (number of future moves, 1..Np)",
    ),
    real("rc", 0.1, "MPC input weight, R = rc*I (> 0)"),
    real(
        "rob",
        10000.0,
        "Observer measurement weight, Rob = rob*I (> 0)",
    ),
    with_unit(
        real(
            "period",
            20.0,
            "Period of the reference/disturbance; period/Ts must be a whole number",
        ),
        "s",
    ),
    int(
        "harmonics",
        2,
        1.0,
        MAX_HARMONICS,
        "Number K of harmonics in the internal model D (2*K+1 < period/Ts)",
    ),
    int(
        "internal_model",
        0,
        0.0,
        1.0,
        "Internal-model realization: 0 companion (paper eq. 5), 1 modal",
    ),
    boolean(
        "start_at_rest",
        true,
        "Start the observer at rest at the reference (z^(0) = [0; xi*], u(-1) = u*)",
    ),
    real("u1_min", -NO_LIMIT, "Lower limit of u1 (<= -1e300: none)"),
    real("u1_max", NO_LIMIT, "Upper limit of u1 (>= 1e300: none)"),
    real("u2_min", -NO_LIMIT, "Lower limit of u2 (<= -1e300: none)"),
    real("u2_max", NO_LIMIT, "Upper limit of u2 (>= 1e300: none)"),
    real(
        "du1_max",
        NO_LIMIT,
        "Rate limit |u1(k) - u1(k-1)| (>= 1e300: none)",
    ),
    real(
        "du2_max",
        NO_LIMIT,
        "Rate limit |u2(k) - u2(k-1)| (>= 1e300: none)",
    ),
    with_unit(
        real(
            "y1_min",
            -NO_LIMIT,
            "Lower limit of predicted y1 over Np (<= -1e300: none)",
        ),
        "deg",
    ),
    with_unit(
        real(
            "y1_max",
            NO_LIMIT,
            "Upper limit of predicted y1 over Np (>= 1e300: none)",
        ),
        "deg",
    ),
    with_unit(
        real(
            "y2_min",
            -NO_LIMIT,
            "Lower limit of predicted y2 over Np (<= -1e300: none)",
        ),
        "deg",
    ),
    with_unit(
        real(
            "y2_max",
            NO_LIMIT,
            "Upper limit of predicted y2 over Np (>= 1e300: none)",
        ),
        "deg",
    ),
    boolean(
        LIMIT_ALL,
        false,
        "Apply the amplitude limits to all Nc moves (with the predicted disturbance)",
    ),
    int(
        "observer_weighting",
        0,
        0.0,
        1.0,
        "0 Qob = I (paper), 1 harmonic weighting (robust mode, needs internal_model = 1)",
    ),
    real(
        "weight_exponent",
        1.0,
        "Exponent p of the harmonic weighting w_k = 1/k^p",
    ),
    real(
        "laguerre_a",
        0.0,
        "Pole a in [0, 1) of the Laguerre functions of the future moves (with laguerre_n > 0)",
    ),
    int(
        "laguerre_n",
        0,
        0.0,
        10000.0,
        "Laguerre functions per input (Wang 2009); 0 = the paper's pulse basis with Nc moves",
    ),
    boolean(
        "start_periodic",
        false,
        "Start the observer and u(-1) on the periodic steady state of the design model's loop for the built-in reference (needs reference_source = 0, start_at_rest = true)",
    ),
    int(
        "design_delay",
        0,
        0.0,
        MAX_DESIGN_DELAY as f64,
        "Samples d of input delay in the design model (0..100): design for a plant dead time of d*Ts",
    ),
    int(
        "observer",
        0,
        0.0,
        1.0,
        "0 full-order predictor observer (eq. 19), 1 reduced-order disturbance observer (eqs. 9-13 on the steady-state map Cm*Pi; plant transient from the model, needs a stable model)",
    ),
];

/// The index in [`PARAMS`] of the parameter `name`.
pub fn index(name: &str) -> Option<usize> {
    PARAMS.iter().position(|p| p.name == name)
}

mod codes;
mod limits;
mod set;
#[cfg(test)]
mod tests;

use codes::limit_to_param;
pub use codes::{
    basis_from_code, form_from_code, limit_from_param, observer_from_code, weighting_from_code,
};
pub use limits::{LimitKind, LimitParam, channel_limits, limit_params};
pub use set::ParamSet;
