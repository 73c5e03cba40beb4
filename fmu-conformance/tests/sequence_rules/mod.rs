//! What the call-sequence reference model knows of the two FMUs beyond the FMI 2.0 state
//! table, so that it predicts every status exactly: which variables may be set in which
//! state (FMI 2.0.4 §2.2.7, from causality, variability and initial), the values a
//! sequence sets each parameter to, and which parameter sets fmi2ExitInitializationMode
//! refuses. The rules come from docs/interface.md §3–§5 and the variables' descriptions
//! in the committed modelDescription.xml, not from the FMUs' code.

use fmu_conformance::{St, Var, Which};

/// FMI 2.0.4 §2.2.7 (the table "which variables may be set"): before initialization a
/// variable that is not constant and has initial = exact or approx (parameters: exact
/// when absent) or is an input; in StepComplete an input or a tunable parameter. Outputs,
/// calculated parameters and locals (initial calculated) never.
pub fn settable(v: &Var, state: St) -> bool {
    let initial_exact = matches!(v.causality.as_str(), "parameter") && v.variability != "constant";
    let input = v.causality == "input";
    match state {
        St::Instantiated | St::InitializationMode => input || initial_exact,
        St::StepComplete => input || (v.causality == "parameter" && v.variability == "tunable"),
        St::Terminated | St::Error => false,
    }
}

/// Values a sequence sets a parameter to besides its start value, all within the declared
/// range: `good` ones initialization accepts with the other parameters at their start
/// values, `bad` ones it refuses then (by a rule of [`init_refusal`]). Combined with other
/// parameters either may go either way; [`init_refusal`] decides.
struct Alternatives {
    name: &'static str,
    good: &'static [f64],
    bad: &'static [f64],
}

const fn alt(name: &'static str, good: &'static [f64], bad: &'static [f64]) -> Alternatives {
    Alternatives { name, good, bad }
}

/// docs/interface.md §5 (ArmPlant: starts, gains, dead time, noise; the descriptions:
/// freq_scale > 0, saturations > 0) and §3–§4 (PrcController: Table 1 and its neighbours;
/// Ts > 0, rc > 0, rob > 0, period/Ts whole, laguerre_a in [0, 1)).
const ALTERNATIVES: &[Alternatives] = &[
    alt("y1_start", &[0.0, 10.0], &[]),
    alt("y2_start", &[0.0, -20.0], &[]),
    alt("gain1", &[0.9, 1.1], &[]),
    alt("gain2", &[0.9, 1.1], &[]),
    alt("dead_time", &[0.012, 0.1], &[]),
    alt("noise_std", &[0.1], &[]),
    alt("noise_seed", &[2.0, 7.0], &[]),
    alt("freq_scale", &[0.5, 2.0], &[0.0, -1.0]),
    alt("u1_sat", &[50.0], &[0.0, -5.0]),
    alt("u2_sat", &[50.0], &[0.0, -5.0]),
    alt("Ts", &[0.1], &[0.0, -0.05, 0.03]),
    alt("Np", &[25.0, 10.0], &[4.0]),
    alt("Nc", &[3.0, 12.0], &[21.0]),
    alt("rc", &[0.2], &[0.0, -1.0]),
    alt("rob", &[1e5, 1e3], &[0.0, -1.0]),
    alt("period", &[10.0, 2.0], &[20.01, 0.0, 0.25]),
    alt("harmonics", &[1.0], &[]),
    alt("internal_model", &[1.0], &[]),
    alt("reference_source", &[1.0], &[]),
    alt("u1_min", &[-500.0], &[]),
    alt("u1_max", &[500.0], &[]),
    alt("u2_min", &[-500.0], &[]),
    alt("u2_max", &[500.0], &[]),
    alt("du1_max", &[50.0], &[]),
    alt("du2_max", &[50.0], &[]),
    alt("y1_min", &[-500.0], &[]),
    alt("y1_max", &[500.0], &[]),
    alt("y2_min", &[-500.0], &[]),
    alt("y2_max", &[500.0], &[]),
    alt("observer_weighting", &[1.0], &[]),
    alt("weight_exponent", &[0.5], &[]),
    alt("laguerre_a", &[0.5], &[1.0, -0.1]),
    alt("laguerre_n", &[3.0], &[]),
    alt("design_delay", &[1.0], &[]),
    alt("observer", &[1.0], &[]),
];

/// The value `pick` means for the numeric parameter `v`: mostly its start value, else a
/// documented alternative, a value initialization refuses, NaN or (with a declared range)
/// a value outside it — the last two the setter refuses.
pub fn parameter_value(pick: u8, v: &Var) -> f64 {
    let start = v.start_f64().unwrap_or(0.0);
    let alts = ALTERNATIVES.iter().find(|a| a.name == v.name);
    let from = |list: &[f64]| {
        if list.is_empty() {
            start
        } else {
            list[usize::from(pick / 10) % list.len()]
        }
    };
    match pick % 10 {
        0..=4 => start,
        5 | 6 => alts.map_or(start, |a| from(a.good)),
        7 => alts.map_or(start, |a| from(a.bad)),
        8 if v.ty == fmu_conformance::Ty::Real => f64::NAN,
        _ => match (v.min, v.max) {
            (_, Some(hi)) if pick.is_multiple_of(2) => hi + 1.0,
            (Some(lo), _) => lo - 1.0,
            (None, Some(hi)) => hi + 1.0,
            (None, None) if v.ty == fmu_conformance::Ty::Real => f64::NAN,
            (None, None) => start,
        },
    }
}

/// Why fmi2ExitInitializationMode refuses the parameters `x` (numbers by name, Booleans
/// as 0/1) and `model_file`: the names of the offending parameters, one of which the
/// message names (empty: accepted). `own_reference`: (Ts, period) of the reference file
/// of a generated controller (docs/own-plant.md: with it in use, `reference_source` = 0,
/// `Ts` and `period` must keep these values).
pub fn init_refusal(
    w: Which,
    x: &dyn Fn(&str) -> f64,
    model_file: &str,
    own_reference: Option<(f64, f64)>,
) -> Vec<&'static str> {
    let mut bad = Vec::new();
    let positive = |name: &'static str, bad: &mut Vec<&'static str>| {
        let v = x(name);
        if v.is_nan() || v <= 0.0 {
            bad.push(name);
        }
    };
    match w {
        Which::Plant => {
            for name in ["freq_scale", "u1_sat", "u2_sat"] {
                positive(name, &mut bad);
            }
        }
        Which::Controller => {
            for name in ["Ts", "rc", "rob", "period"] {
                positive(name, &mut bad);
            }
            let (ts, period) = (x("Ts"), x("period"));
            if ts > 0.0 && period > 0.0 {
                // N = period/Ts samples, a whole number; the internal model needs 2K+1 < N.
                let n = period / ts;
                if (n - n.round()).abs() > 1e-9 * n {
                    bad.push("period");
                } else if 2.0 * x("harmonics") + 1.0 >= n.round() {
                    bad.push("harmonics");
                }
            }
            if x("Nc") > x("Np") {
                bad.push("Nc");
            }
            if x("observer_weighting") == 1.0 && x("internal_model") == 0.0 {
                bad.push("observer_weighting");
            }
            let a = x("laguerre_a");
            if !(0.0..1.0).contains(&a) || (a != 0.0 && x("laguerre_n") == 0.0) {
                bad.push("laguerre_a");
            }
            if x("start_periodic") == 1.0
                && (x("reference_source") != 0.0 || x("start_at_rest") == 0.0)
            {
                bad.push("start_periodic");
            }
            if let Some((ts0, period0)) = own_reference {
                let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
                if x("reference_source") == 0.0
                    && !(close(x("Ts"), ts0) && close(x("period"), period0))
                {
                    bad.push("Ts");
                }
            }
            if model_file != "arm.toml" {
                bad.push("model_file");
            }
        }
    }
    bad
}
