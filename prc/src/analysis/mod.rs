//! Design analysis of the closed loop: eigenvalues, the sensitivity S and complementary
//! sensitivity T at the plant output, robustness margins and the noise amplification.
//!
//! The paper (abstract): "frequency response analysis based on the sensitivity and
//! complementary functions is used to demonstrate the characteristics of the repetitive
//! control system for disturbance rejection, reference following and measurement noise
//! attenuation". This module provides that analysis for any controller design
//! ([`Controller`]) against a *true* plant that may differ from the design model by
//! input gains and an input dead time (the ArmPlant FMU's `gain1`, `gain2`, `dead_time`).
//!
//! # The loop
//! The true plant is the continuous model (the ccf16 blocks) driven by
//! v(t) = G u(t − τ), G = diag(gain), sampled exactly: with τ = d·Ts + τf, 0 ≤ τf < Ts,
//! the piecewise-constant u gives (modified z-transform)
//!
//!   x(k+1) = Φ x(k) + Γ0 G u(k−d) + Γ1 G u(k−d−1),
//!   Φ = e^{A Ts}, Γ0 = Γ(Ts − τf), Γ1 = Γ(Ts) − Γ(Ts − τf), Γ(h) = ∫₀ʰ e^{As} ds B,
//!
//! a finite-dimensional discrete system (the delayed inputs are extra states), so every
//! margin below is exact for the sampled loop ([`sampled_plant`]). The controller is the
//! predictor observer (eq. 19) with the unconstrained move u = ũ − µ̂ = −Kz ẑ (eq. 18),
//! so the loop state [xp; ẑ] evolves by [`closed_loop_matrix`].
//!
//! # S and T
//! The controller sees y − r (eq. 19). With an output disturbance w (y = Cp xp + w) and
//! measurement noise n (the controller sees y + n), the tracking error e = y − r is
//!
//!   e = S (w − r) − T n,  S = (I + P K)⁻¹,  T = I − S = (I + P K)⁻¹ P K,
//!
//! where u = −K(z)(y − r) is the controller. K(z) has the internal-model poles on the unit
//! circle (the controller's state matrix is block triangular with Ad on its diagonal), so
//! S is *not* computed as (I + PK)⁻¹ with K(e^{jω}) singular there. Instead
//! G(z) = [Cp 0] (zI − Acl)⁻¹ [0; Kob] of the stable closed loop gives S = I + G and
//! T = −G ([`ClosedLoop::response`]); S has exact zeros at the embedded harmonics
//! (the internal model principle, Francis and Wonham 1976), whatever the plant.
//! G is evaluated through one Hessenberg reduction Acl = Q H Qᵀ and an O(n²) Hessenberg
//! solve per frequency (Laub 1981).
//!
//! # Margins and noise
//! [`margins`] scans a uniform input-gain factor and the input dead time and bisects the
//! first crossing of the spectral radius through 1. [`ClosedLoop::noise_gains`] is the H2
//! norm (RMS gain) from white measurement noise to the tracking error, from the discrete
//! Lyapunov equation solved by doubling.
#![warn(missing_docs)]

mod frequency;
mod loop_response;
mod margins;
mod plant;
#[cfg(test)]
mod tests;

pub use frequency::{Resolvent, SigmaPoint, frequency_grid, singular_values, singular_values_2x2};
pub use loop_response::ClosedLoop;
pub use margins::{
    Bound, MarginOptions, Margins, growth_rate, loop_spectral_radius, margins, margins_of,
};
pub use plant::{Perturbation, sampled_plant};

use nalgebra::Complex;
use thiserror::Error;

/// Complex number type of the frequency responses.
pub type C64 = Complex<f64>;

/// Why an analysis could not be done.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    /// A perturbation or option value out of range.
    #[error("{name} = {value}: must be {allowed}")]
    Value {
        /// The parameter (`gain1`, `dead_time`, `Ts`, …).
        name: String,
        /// The offending value.
        value: f64,
        /// The allowed range in words.
        allowed: &'static str,
    },
    /// The plant and the controller do not fit together.
    #[error("dimension mismatch: {0}")]
    Dimensions(String),
    /// The QR iteration for the eigenvalues did not converge.
    #[error("the eigenvalue iteration did not converge ({0} states)")]
    Eigenvalues(usize),
    /// Margins need a stable loop to start from.
    #[error("the loop is unstable at the base point (spectral radius {0}); no margins")]
    UnstableBase(f64),
}

pub(super) fn value_error(name: &str, value: f64, allowed: &'static str) -> AnalysisError {
    AnalysisError::Value {
        name: name.to_string(),
        value,
        allowed,
    }
}
