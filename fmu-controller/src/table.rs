//! The variable table of a controller with p outputs and m inputs: for the 2×2 arm with
//! the built-in trajectory exactly the shipped PrcController table (the value references
//! of [`crate::vr`]), channels ≥ 3 above it ([`fmu_gen::table`]); the parameters come
//! from the one parameter table [`prc::params`].

use fmi2_slave::{Start, Variability, Variable};
use fmu_gen::keep_str;
use fmu_gen::table::Entry;
use prc::model::TfModel;
use prc::params::{LimitKind, PARAMS, Value, id};

use crate::DEFAULT_MODEL_FILE;

/// Whose words the descriptions use and what the generated FMU carries.
#[derive(Clone, Copy)]
pub(crate) enum Words<'a> {
    /// The shipped PrcController (the arm, the built-in pick-and-place trajectory): its
    /// table is checked against the committed modelDescription/PrcController.xml.
    Arm,
    /// A generated controller: its model, model file and reference file (if any).
    Generated {
        model: &'a TfModel,
        model_file: &'a str,
        reference: Option<(&'a str, f64, f64)>,
    },
}

impl Words<'_> {
    fn output_name(&self, i: usize) -> String {
        match self {
            Words::Arm => String::new(),
            Words::Generated { model, .. } => format!(" ({})", model.outputs[i - 1]),
        }
    }

    fn input_name(&self, j: usize) -> String {
        match self {
            Words::Arm => String::new(),
            Words::Generated { model, .. } => format!(" ({})", model.inputs[j - 1]),
        }
    }

    fn unit(&self) -> Option<&'static str> {
        match self {
            Words::Arm => Some("deg"),
            Words::Generated { .. } => None,
        }
    }
}

fn with_unit(v: Variable, unit: Option<&'static str>) -> Variable {
    match unit {
        Some(u) => v.unit(u),
        None => v,
    }
}

/// The variable of a parameter with a name, default, description, unit and range.
fn param_var(
    name: &'static str,
    default: Value,
    description: &'static str,
    unit: Option<&'static str>,
    range: Option<(f64, f64)>,
) -> Variable {
    let v = match default {
        Value::Real(x) => Variable::real(name, 0).parameter(Start::Real(x)),
        Value::Integer(x) => Variable::integer(name, 0).parameter(Start::Integer(x)),
        Value::Boolean(x) => Variable::boolean(name, 0).parameter(Start::Boolean(x)),
    };
    let v = with_unit(v.describe(description), unit);
    match range {
        Some((lo, hi)) => v.range(lo, hi),
        None => v,
    }
}

/// Parameter `i` of [`PARAMS`], with its start replaced by `start` if given.
fn param(i: usize, start: Option<f64>) -> Variable {
    let p = &PARAMS[i];
    let default = match (p.default, start) {
        (Value::Real(_), Some(x)) => Value::Real(x),
        (d, _) => d,
    };
    param_var(p.name, default, p.description, p.unit, p.range)
}

/// The variables of limit `kinds` on channel `ch`.
fn limits(kinds: &[LimitKind], ch: usize, unit: Option<&'static str>) -> Vec<Variable> {
    kinds
        .iter()
        .map(|&k| {
            let unit = if k.on_output() { unit } else { None };
            param_var(
                keep_str(k.name(ch)),
                Value::Real(k.default_value()),
                keep_str(k.description(ch)),
                unit,
                None,
            )
        })
        .collect()
}

/// The table of a controller with `p` outputs and `m` inputs.
pub(crate) fn table(p: usize, m: usize, words: Words<'_>) -> Vec<Variable> {
    let unit = words.unit();
    let real = |name: String| Variable::real(keep_str(name), 0);
    let y = |i: usize| {
        let text = match words {
            Words::Arm => format!("Measured joint angle {i}, sampled at every controller sample"),
            _ => format!(
                "Measured output {i}{}, sampled at every controller sample",
                words.output_name(i)
            ),
        };
        vec![
            with_unit(
                real(format!("y{i}")).input(Start::Real(0.0), Variability::Continuous),
                unit,
            )
            .describe(keep_str(text)),
        ]
    };
    let r_ext = |i: usize| {
        vec![
            with_unit(
                real(format!("r{i}_ext")).input(Start::Real(0.0), Variability::Continuous),
                unit,
            )
            .describe(keep_str(format!(
                "External reference {i}{} (used when reference_source = 1)",
                words.output_name(i)
            ))),
        ]
    };
    let u = |j: usize| {
        vec![
            real(format!("u{j}"))
                .output(Variability::Discrete)
                .describe(keep_str(format!(
                    "Control input {j}{}, u = u~ - mu^ (held until the next sample)",
                    words.input_name(j)
                ))),
        ]
    };
    let r = |i: usize| {
        vec![
            with_unit(real(format!("r{i}")).output(Variability::Discrete), unit).describe(
                keep_str(format!(
                    "Reference {i}{} in use at this communication point",
                    words.output_name(i)
                )),
            ),
        ]
    };
    let mu = |j: usize| {
        vec![
            real(format!("mu{j}"))
                .output(Variability::Discrete)
                .describe(keep_str(format!(
                    "Estimated periodic input disturbance {j}{}, mu^ = Cd xi^",
                    words.input_name(j)
                ))),
        ]
    };
    let u_amp = |j: usize| limits(&[LimitKind::UMin, LimitKind::UMax], j, unit);
    let u_rate = |j: usize| limits(&[LimitKind::DuMax], j, unit);
    let y_amp = |i: usize| limits(&[LimitKind::YMin, LimitKind::YMax], i, unit);
    let (ts, period) = match words {
        Words::Generated {
            reference: Some((_, ts, period)),
            ..
        } => (Some(ts), Some(period)),
        _ => (None, None),
    };
    let (source_start, source_text) = match words {
        Words::Arm => (
            0,
            "0 built-in pick-and-place trajectory, 1 external inputs r1_ext, r2_ext".to_string(),
        ),
        Words::Generated {
            reference: Some((file, ..)),
            ..
        } => (
            0,
            format!("0 the one-period reference resources/{file}, 1 external inputs r<i>_ext"),
        ),
        Words::Generated { .. } => (
            1,
            "1 external inputs r<i>_ext (0, an own reference, needs an FMU generated with --reference)"
                .to_string(),
        ),
    };
    let (model_start, model_text) = match words {
        Words::Arm => (
            DEFAULT_MODEL_FILE,
            "Design model: a 2x2 transfer-function TOML file in the FMU's resources/".to_string(),
        ),
        Words::Generated { model_file, .. } => (
            model_file,
            format!(
                "Design model: a {p}x{m} model file (transfer functions or [ss]) in the FMU's resources/"
            ),
        ),
    };
    let one = Entry::One;
    fmu_gen::table::build(&[
        Entry::PerChannel { count: p, make: &y },
        Entry::PerChannel {
            count: p,
            make: &r_ext,
        },
        Entry::PerChannel { count: m, make: &u },
        Entry::PerChannel { count: p, make: &r },
        Entry::PerChannel {
            count: m,
            make: &mu,
        },
        one(Variable::integer("qp_status", 0)
            .output(Variability::Discrete)
            .describe("0 unconstrained optimum, 1 QP solved, 2 fallback after QP failure, 3 QP solved with an output limit relaxed")),
        one(param(id::TS, ts)),
        one(param(id::NP, None)),
        one(param(id::NC, None)),
        one(param(id::RC, None)),
        one(param(id::ROB, None)),
        one(param(id::PERIOD, period)),
        one(param(id::HARMONICS, None)),
        one(param(id::INTERNAL_MODEL, None)),
        one(Variable::integer("reference_source", 0)
            .parameter(Start::Integer(source_start))
            .range(0.0, 1.0)
            .describe(keep_str(source_text))),
        one(param(id::START_AT_REST, None)),
        Entry::PerChannel {
            count: m,
            make: &u_amp,
        },
        Entry::PerChannel {
            count: m,
            make: &u_rate,
        },
        Entry::PerChannel {
            count: p,
            make: &y_amp,
        },
        one(param(id::CONSTRAIN_ALL_MOVES, None)),
        one(param(id::OBSERVER_WEIGHTING, None)),
        one(param(id::WEIGHT_EXPONENT, None)),
        one(Variable::string("model_file", 0)
            .parameter(Start::String(keep_str(model_start.to_string())))
            .describe(keep_str(model_text))),
        one(Variable::integer("n_states", 0)
            .calculated_parameter()
            .describe("Dimension of the augmented observer state z = [xm; xi]")),
        one(Variable::integer("dare_iterations", 0)
            .calculated_parameter()
            .describe("Iterations of the doubling Riccati solver for Kob")),
        one(Variable::real("dare_residual", 0)
            .calculated_parameter()
            .describe("Relative residual of the observer Riccati solution")),
        one(param(id::LAGUERRE_A, None)),
        one(param(id::LAGUERRE_N, None)),
        one(param(id::START_PERIODIC, None)),
        one(param(id::DESIGN_DELAY, None)),
        one(param(id::OBSERVER, None)),
    ])
}
