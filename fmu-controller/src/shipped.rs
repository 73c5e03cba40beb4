//! The shipped PrcController table as a static: what the shipped FMU serves, with no
//! heap behind it, so loading and unloading the library leaves nothing behind.
//! `table(2, 2, Words::Arm)` builds exactly this table (a unit test checks it);
//! generated controllers use the builder.

use fmi2_slave::{DefaultExperiment, ModelInfo, Start, Unit, Variability, Variable};
use prc::params::{PARAMS, Value, id};

use crate::vr::*;
use crate::{ARM_TOML, DEFAULT_MODEL_FILE, DESCRIPTION};

/// The variable of parameter `i` of [`prc::params::PARAMS`] at value reference `vr`.
const fn param(i: usize, vr: u32) -> Variable {
    let p = &PARAMS[i];
    let v = match p.default {
        Value::Real(x) => Variable::real(p.name, vr).parameter(Start::Real(x)),
        Value::Integer(x) => Variable::integer(p.name, vr).parameter(Start::Integer(x)),
        Value::Boolean(x) => Variable::boolean(p.name, vr).parameter(Start::Boolean(x)),
    };
    let v = v.describe(p.description);
    let v = match p.unit {
        Some(u) => v.unit(u),
        None => v,
    };
    match p.range {
        Some((lo, hi)) => v.range(lo, hi),
        None => v,
    }
}

pub(crate) static VARIABLES: [Variable; 43] = [
    Variable::real("y1", Y1)
        .input(Start::Real(0.0), Variability::Continuous)
        .unit("deg")
        .describe("Measured joint angle 1, sampled at every controller sample"),
    Variable::real("y2", Y2)
        .input(Start::Real(0.0), Variability::Continuous)
        .unit("deg")
        .describe("Measured joint angle 2, sampled at every controller sample"),
    Variable::real("r1_ext", R1_EXT)
        .input(Start::Real(0.0), Variability::Continuous)
        .unit("deg")
        .describe("External reference 1 (used when reference_source = 1)"),
    Variable::real("r2_ext", R2_EXT)
        .input(Start::Real(0.0), Variability::Continuous)
        .unit("deg")
        .describe("External reference 2 (used when reference_source = 1)"),
    Variable::real("u1", U1)
        .output(Variability::Discrete)
        .describe("Control input 1, u = u~ - mu^ (held until the next sample)"),
    Variable::real("u2", U2)
        .output(Variability::Discrete)
        .describe("Control input 2, u = u~ - mu^ (held until the next sample)"),
    Variable::real("r1", R1)
        .output(Variability::Discrete)
        .unit("deg")
        .describe("Reference 1 in use at this communication point"),
    Variable::real("r2", R2)
        .output(Variability::Discrete)
        .unit("deg")
        .describe("Reference 2 in use at this communication point"),
    Variable::real("mu1", MU1)
        .output(Variability::Discrete)
        .describe("Estimated periodic input disturbance 1, mu^ = Cd xi^"),
    Variable::real("mu2", MU2)
        .output(Variability::Discrete)
        .describe("Estimated periodic input disturbance 2, mu^ = Cd xi^"),
    Variable::integer("qp_status", QP_STATUS)
        .output(Variability::Discrete)
        .describe("0 unconstrained optimum, 1 QP solved, 2 fallback after QP failure, 3 QP solved with an output limit relaxed"),
    param(id::TS, TS),
    param(id::NP, NP),
    param(id::NC, NC),
    param(id::RC, RC),
    param(id::ROB, ROB),
    param(id::PERIOD, PERIOD),
    param(id::HARMONICS, HARMONICS),
    param(id::INTERNAL_MODEL, INTERNAL_MODEL),
    Variable::integer("reference_source", REFERENCE_SOURCE)
        .parameter(Start::Integer(0))
        .range(0.0, 1.0)
        .describe("0 built-in pick-and-place trajectory, 1 external inputs r1_ext, r2_ext"),
    param(id::START_AT_REST, START_AT_REST),
    param(id::U1_MIN, U1_MIN),
    param(id::U1_MAX, U1_MAX),
    param(id::U2_MIN, U2_MIN),
    param(id::U2_MAX, U2_MAX),
    param(id::DU1_MAX, DU1_MAX),
    param(id::DU2_MAX, DU2_MAX),
    param(id::Y1_MIN, Y1_MIN),
    param(id::Y1_MAX, Y1_MAX),
    param(id::Y2_MIN, Y2_MIN),
    param(id::Y2_MAX, Y2_MAX),
    param(id::CONSTRAIN_ALL_MOVES, CONSTRAIN_ALL_MOVES),
    param(id::OBSERVER_WEIGHTING, OBSERVER_WEIGHTING),
    param(id::WEIGHT_EXPONENT, WEIGHT_EXPONENT),
    Variable::string("model_file", MODEL_FILE)
        .parameter(Start::String(DEFAULT_MODEL_FILE))
        .describe("Design model: a 2x2 transfer-function TOML file in the FMU's resources/"),
    Variable::integer("n_states", N_STATES)
        .calculated_parameter()
        .describe("Dimension of the augmented observer state z = [xm; xi]"),
    Variable::integer("dare_iterations", DARE_ITERATIONS)
        .calculated_parameter()
        .describe("Iterations of the doubling Riccati solver for Kob"),
    Variable::real("dare_residual", DARE_RESIDUAL)
        .calculated_parameter()
        .describe("Relative residual of the observer Riccati solution"),
    param(id::LAGUERRE_A, LAGUERRE_A),
    param(id::LAGUERRE_N, LAGUERRE_N),
    param(id::START_PERIODIC, START_PERIODIC),
    param(id::DESIGN_DELAY, DESIGN_DELAY),
    param(id::OBSERVER, OBSERVER),
];

static UNITS: [Unit; 2] = [Unit::DEGREE, Unit::SECOND];

pub(crate) static INFO: ModelInfo = ModelInfo {
    model_name: "PredictiveRepetitiveController",
    model_identifier: "PrcController",
    description: DESCRIPTION,
    version: env!("CARGO_PKG_VERSION"),
    can_handle_variable_step: false,
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: 60.0,
        step_size: 0.05,
    },
    units: &UNITS,
    variables: &VARIABLES,
    documentation_html: include_str!("documentation.html"),
    resources: &[(DEFAULT_MODEL_FILE, ARM_TOML)],
};
