//! Controller parameters ([`ControllerConfig`]) and their validation with errors naming the
//! parameter ([`ConfigError`]); the names, integer codes and defaults are in
//! [`crate::params`].

use crate::constraints::Limits;
use crate::internal_model::InternalModelForm;
use crate::mpc::InputBasis;
use crate::observer::{ObserverForm, ObserverWeighting};
use thiserror::Error;

/// An invalid controller parameter. `name` is the FMU variable name (`Ts`, `Np`, `Nc`,
/// `rc`, `rob`, `period`, `harmonics`, `internal_model`, `observer_weighting`,
/// `weight_exponent`, `u1_min`, …) and `allowed` the admissible range.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("invalid parameter `{name}` = {value}: must be {allowed}")]
pub struct ConfigError {
    /// FMU variable name.
    pub name: String,
    /// The offending value, formatted.
    pub value: String,
    /// The allowed range, in words.
    pub allowed: String,
}

impl ConfigError {
    /// Builds the error for parameter `name` with `value` outside `allowed`.
    pub fn invalid(name: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> Self {
        Self {
            name: name.to_string(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Controller parameters (docs/interface.md §3, §5, §7). `Default` is the paper's Table 1.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// Sampling interval Ts [s] (`Ts`).
    pub ts: f64,
    /// Prediction horizon Np (`Np`).
    pub np: usize,
    /// Control horizon Nc (`Nc`).
    pub nc: usize,
    /// Input weight rc, R = rc·I (`rc`).
    pub rc: f64,
    /// Observer measurement weight rob, Rob = rob·I (`rob`).
    pub rob: f64,
    /// Period of the reference / disturbance [s] (`period`); period/Ts samples.
    pub period: f64,
    /// K, number of harmonics in D(z⁻¹) (`harmonics`).
    pub harmonics: usize,
    /// Realization of the internal model (`internal_model`: 0 companion, 1 modal).
    pub form: InternalModelForm,
    /// Observer weighting (`observer_weighting`, `weight_exponent`).
    pub weighting: ObserverWeighting,
    /// Operating limits (`u1_min`, …, `constrain_all_moves`).
    pub limits: Limits,
    /// Parameterization of the future moves (`laguerre_n`, `laguerre_a`; pulse = eq. 16).
    pub basis: InputBasis,
    /// At-rest start (TRAJECTORY.md "Initial condition") instead of ẑ(0) = 0, u(−1) = 0
    /// (`start_at_rest`).
    pub start_at_rest: bool,
    /// Start the observer and u(−1) on the periodic steady state of the design model's
    /// closed loop for the reference (`start_periodic`; needs the reference over one
    /// period: [`crate::controller::Controller::design_with_reference`]).
    pub start_periodic: bool,
    /// Samples d of input delay carried by the design model (`design_delay`, at most
    /// [`MAX_DESIGN_DELAY`]): xm' = [xm; ũ(k−1); …; ũ(k−d)].
    pub design_delay: usize,
    /// The observer (`observer`: 0 full-order predictor of eq. 19, 1 reduced-order of
    /// eqs. 20–21 in the form that tracks, [`crate::reduced_observer`]).
    pub observer: ObserverForm,
}

/// Largest `design_delay` [samples]: every sample of delay adds m states to the design
/// model, the observer and the MPC prediction (100 samples = 5 s at Ts = 0.05 s).
pub const MAX_DESIGN_DELAY: usize = 100;

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            ts: 0.05,
            np: 20,
            nc: 6,
            rc: 0.1,
            rob: 1e4,
            period: 20.0,
            harmonics: 2,
            form: InternalModelForm::Companion,
            weighting: ObserverWeighting::Identity,
            limits: Limits::none(),
            basis: InputBasis::Pulse,
            start_at_rest: true,
            start_periodic: false,
            design_delay: 0,
            observer: ObserverForm::Full,
        }
    }
}

impl ControllerConfig {
    /// Table 1 with the modal internal model of `harmonics` harmonics (docs/interface.md §3).
    pub fn modal(harmonics: usize) -> Self {
        Self {
            form: InternalModelForm::Modal,
            harmonics,
            ..Self::default()
        }
    }

    /// The robust mode of docs/interface.md §7 as first specified: modal internal model
    /// with K = 40, harmonic observer weighting with p = 1, rob 1e4, Np 20, Nc 6, rc 0.1.
    pub fn robust() -> Self {
        Self {
            weighting: ObserverWeighting::Harmonic { exponent: 1.0 },
            ..Self::modal(40)
        }
    }

    /// The recommended configuration of `systems/robust.toml` (the report's re-tuning of
    /// the robust mode): weights w_k = 1/√k, rob 1e5, started on the periodic steady state;
    /// bounded for input gains 0.3 and 3, 0.1 s of dead time and frequency scales 0.8 and
    /// 1.2 of the arm.
    pub fn recommended() -> Self {
        Self {
            weighting: ObserverWeighting::Harmonic { exponent: 0.5 },
            rob: 1e5,
            start_periodic: true,
            ..Self::modal(40)
        }
    }

    /// Checks every parameter (docs/interface.md §5): Ts > 0 finite; Np ≥ 1; 1 ≤ Nc ≤ Np; rc > 0 and
    /// rob > 0 finite; period/Ts a whole number N ≥ 3 (relative tolerance 1e-9);
    /// harmonics ≥ 1 with 2K+1 < N; harmonic weighting only with the modal form and a
    /// finite exponent; design_delay ≤ [`MAX_DESIGN_DELAY`]; start_periodic only with
    /// start_at_rest; limits without NaN, min < max, Δumax > 0.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(self.ts.is_finite() && self.ts > 0.0) {
            return Err(ConfigError::invalid("Ts", self.ts, "finite and > 0 [s]"));
        }
        if self.np < 1 {
            return Err(ConfigError::invalid("Np", self.np, ">= 1"));
        }
        if self.nc < 1 || self.nc > self.np {
            return Err(ConfigError::invalid(
                "Nc",
                self.nc,
                format!("in 1..=Np (Np = {})", self.np),
            ));
        }
        if !(self.rc.is_finite() && self.rc > 0.0) {
            return Err(ConfigError::invalid("rc", self.rc, "finite and > 0"));
        }
        if !(self.rob.is_finite() && self.rob > 0.0) {
            return Err(ConfigError::invalid("rob", self.rob, "finite and > 0"));
        }
        let n = self.period_samples_checked()?;
        if self.harmonics < 1 || 2 * self.harmonics + 1 >= n {
            return Err(ConfigError::invalid(
                "harmonics",
                self.harmonics,
                format!(
                    "in 1..={} (2*harmonics+1 < period/Ts = {n}, Nyquist)",
                    (n - 1).div_ceil(2) - 1
                ),
            ));
        }
        if let ObserverWeighting::Harmonic { exponent } = self.weighting {
            if self.form != InternalModelForm::Modal {
                return Err(ConfigError::invalid(
                    "observer_weighting",
                    1,
                    "0 (identity) unless internal_model = 1 (modal): the harmonic weighting needs the modal form",
                ));
            }
            if !exponent.is_finite() {
                return Err(ConfigError::invalid(
                    "weight_exponent",
                    exponent,
                    "a finite real number",
                ));
            }
        }
        if let InputBasis::Laguerre { a, terms } = self.basis {
            if !(0.0..1.0).contains(&a) {
                return Err(ConfigError::invalid("laguerre_a", a, "in [0, 1)"));
            }
            if terms < 1 {
                return Err(ConfigError::invalid(
                    "laguerre_n",
                    terms,
                    ">= 1 for the Laguerre basis (0 = pulse basis)",
                ));
            }
        }
        if self.design_delay > MAX_DESIGN_DELAY {
            return Err(ConfigError::invalid(
                "design_delay",
                self.design_delay,
                format!("in 0..={MAX_DESIGN_DELAY} [samples]"),
            ));
        }
        if self.start_periodic && !self.start_at_rest {
            return Err(ConfigError::invalid(
                "start_periodic",
                true,
                "false while start_at_rest = false: the periodic start assumes the plant at rest at r(0)",
            ));
        }
        self.limits.validate_values()
    }

    /// N = period/Ts as a whole number (relative tolerance 1e-9), ≥ 3.
    fn period_samples_checked(&self) -> Result<usize, ConfigError> {
        let allowed = || format!("a finite whole multiple (>= 3) of Ts = {} s", self.ts);
        if !(self.period.is_finite() && self.period > 0.0) {
            return Err(ConfigError::invalid("period", self.period, allowed()));
        }
        let ratio = self.period / self.ts;
        let n = ratio.round();
        let whole = (ratio - n).abs() <= 1e-9 * ratio;
        if !whole || !(3.0..=1e12).contains(&n) {
            return Err(ConfigError::invalid("period", self.period, allowed()));
        }
        Ok(n as usize)
    }

    /// N = period/Ts samples per period (call [`ControllerConfig::validate`] first).
    pub fn period_samples(&self) -> Option<usize> {
        self.period_samples_checked().ok()
    }
}
