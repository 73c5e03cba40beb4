//! The integer codes of the enumerations and the limit convention, both ways.

use super::*;

/// `internal_model` code → form: 0 companion, 1 modal.
pub fn form_from_code(code: i32) -> Result<InternalModelForm, ConfigError> {
    match code {
        0 => Ok(InternalModelForm::Companion),
        1 => Ok(InternalModelForm::Modal),
        _ => Err(ConfigError::invalid(
            "internal_model",
            code,
            "0 (companion) or 1 (modal)",
        )),
    }
}

/// `observer_weighting` code and `weight_exponent` → weighting: 0 identity (paper),
/// 1 harmonic (docs/interface.md §7; the exponent must be finite).
pub fn weighting_from_code(code: i32, exponent: f64) -> Result<ObserverWeighting, ConfigError> {
    match code {
        0 => Ok(ObserverWeighting::Identity),
        1 if exponent.is_finite() => Ok(ObserverWeighting::Harmonic { exponent }),
        1 => Err(ConfigError::invalid(
            "weight_exponent",
            exponent,
            "a finite real number",
        )),
        _ => Err(ConfigError::invalid(
            "observer_weighting",
            code,
            "0 (identity, paper) or 1 (harmonic, needs internal_model = 1)",
        )),
    }
}

/// `laguerre_n` and `laguerre_a` → basis: n = 0 the pulse basis of eq. 16 with Nc moves
/// (a must then be 0), n ≥ 1 that many Laguerre functions per input with pole a ∈ [0, 1)
/// (Wang 2009).
pub fn basis_from_code(n: i32, a: f64) -> Result<InputBasis, ConfigError> {
    match n {
        0 if a == 0.0 => Ok(InputBasis::Pulse),
        0 => Err(ConfigError::invalid(
            "laguerre_a",
            a,
            "0 while laguerre_n = 0 (the pulse basis); set laguerre_n >= 1 for Laguerre functions",
        )),
        n if n > 0 && (0.0..1.0).contains(&a) => Ok(InputBasis::Laguerre {
            a,
            terms: n as usize,
        }),
        n if n > 0 => Err(ConfigError::invalid("laguerre_a", a, "in [0, 1)")),
        _ => Err(ConfigError::invalid(
            "laguerre_n",
            n,
            ">= 0 (0 = pulse basis with Nc moves, N >= 1 Laguerre functions per input)",
        )),
    }
}

/// `observer` code → observer: 0 full-order predictor (eq. 19), 1 reduced-order (eqs.
/// 20–21 in the form that tracks, [`crate::reduced_observer`]).
pub fn observer_from_code(code: i32) -> Result<ObserverForm, ConfigError> {
    match code {
        0 => Ok(ObserverForm::Full),
        1 => Ok(ObserverForm::Reduced),
        _ => Err(ConfigError::invalid(
            "observer",
            code,
            "0 (full-order) or 1 (reduced-order)",
        )),
    }
}

/// A limit in the parameter convention (|x| ≥ [`NO_LIMIT`] means none) → ±inf or x.
pub fn limit_from_param(x: f64) -> f64 {
    if x.abs() >= NO_LIMIT {
        x.signum() * f64::INFINITY
    } else {
        x
    }
}

pub(super) fn limit_to_param(x: f64) -> f64 {
    if x.is_infinite() {
        x.signum() * NO_LIMIT
    } else {
        x
    }
}
