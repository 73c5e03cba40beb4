//! The whole observer-based predictive repetitive controller as the FMU runs it:
//! [`ControllerConfig`] → [`Controller::design_for`] (model → realization → ZOH → all
//! design work; or [`Controller::design`] from sampled matrices) → [`Controller::step`]
//! (the allocation-free per-sample loop).
//!
//! Per sample (docs/interface.md §4; paper eq. 19 and sec. 3): the controller holds ẑ(k) and its output
//! u(k), which depends on ẑ(k) alone (no direct feedthrough). `step(y(k), r(k))` computes
//!   ẑ(k+1) = Ao ẑ(k) + Bo u(k) + Kob (y(k) − r(k) − Co ẑ(k))          (eq. 19)
//! then the next move from ẑ(k+1) = [x̂m; ξ̂]:
//!   µ̂ = Cd ξ̂,  ũ = −K x̂m (eq. 18) or the constrained move (sec. 3.1),  u = ũ − µ̂.
#![warn(missing_docs)]

use crate::augmented::{AugmentedError, AugmentedModel};
use crate::blockmv::{Cols, block_mv};
use crate::constraints::{ConstrainedMpc, ConstraintError, QpStatus};
use crate::dare::DareOptions;
use crate::internal_model::{InternalModel, InternalModelError, InternalModelForm};
use crate::mpc::{Mpc, MpcError};
use crate::observer::{ObserverDesign, ObserverError, ObserverForm, design_observer};
use nalgebra::{DMatrix, DVector};
use thiserror::Error;

mod access;
mod blocks;
mod config;
mod design;
mod entry;
mod start;
mod step;

pub use blocks::detect_blocks;
use blocks::{check_blocks, pack_blocks};

pub use config::{ConfigError, ControllerConfig, MAX_DESIGN_DELAY};
pub use entry::Reference;
pub use start::PeriodicStart;

/// Why the controller cannot be designed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DesignError {
    /// A parameter is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The plant matrices or the reference have inconsistent sizes.
    #[error("controller design: {0}")]
    Dimensions(String),
    /// NaN or infinity in the plant matrices or r(0).
    #[error("controller design: non-finite value in {0}")]
    NonFinite(&'static str),
    /// Internal model.
    #[error(transparent)]
    InternalModel(#[from] InternalModelError),
    /// Augmented model.
    #[error(transparent)]
    Augmented(#[from] AugmentedError),
    /// Observer (including a failed Riccati equation).
    #[error(transparent)]
    Observer(#[from] ObserverError),
    /// The transfer-function model cannot be realized ([`Controller::design_for`]).
    #[error("{0}")]
    Model(String),
    /// The ZOH discretization failed ([`Controller::design_for`]).
    #[error(transparent)]
    Discretize(#[from] crate::discretize::DiscretizeError),
    /// Predictive controller.
    #[error(transparent)]
    Mpc(#[from] MpcError),
    /// Reduced-order observer (`observer = 1`).
    #[error(transparent)]
    ReducedObserver(#[from] crate::reduced_observer::ReducedObserverError),
    /// Constrained move set-up.
    #[error(transparent)]
    Constraint(#[from] ConstraintError),
    /// The at-rest input u* = Gm(1)⁻¹ r(0) does not exist.
    #[error(
        "at-rest start: the model's DC gain Gm(1) = Cm (I - Am)^-1 Bm is singular; use start_at_rest = false"
    )]
    SingularDcGain,
    /// The periodic start cannot be computed (`start_periodic`).
    #[error("start_periodic = true: {0}; use start_periodic = false")]
    Periodic(String),
    /// A supplied block structure of Am is not a contiguous block-diagonal partition.
    #[error("Am block structure: {0}")]
    Blocks(String),
}

/// Why a step or a restore was refused (the state is left unchanged).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StepError {
    /// Wrong slice length.
    #[error("{what}: expected {expected} values, got {got}")]
    Dimensions {
        /// which input
        what: &'static str,
        /// expected length
        expected: usize,
        /// actual length
        got: usize,
    },
    /// NaN or infinite input.
    #[error("{what}[{index}] = {value} is not finite")]
    NonFinite {
        /// which input
        what: &'static str,
        /// 0-based index
        index: usize,
        /// the value
        value: f64,
    },
}

/// What a step did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepResult {
    /// How the new move was obtained (`qp_status`).
    pub qp_status: QpStatus,
    /// Interior-point iterations of the QP (0 if none was solved).
    pub qp_iterations: u32,
}

/// Plain-data snapshot of the controller's run-time state (for FMU get/set state).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControllerState {
    /// k.
    sample: u64,
    /// ẑ(k).
    z_hat: Vec<f64>,
    /// u(k).
    u: Vec<f64>,
    /// u(k−1).
    u_prev: Vec<f64>,
    /// µ̂(k).
    mu: Vec<f64>,
    /// Status of the move u(k).
    qp_status: QpStatus,
}

impl ControllerState {
    /// ẑ(k).
    pub fn z_hat(&self) -> &[f64] {
        &self.z_hat
    }
    /// u(k).
    pub fn u(&self) -> &[f64] {
        &self.u
    }
    /// u(k−1).
    pub fn u_prev(&self) -> &[f64] {
        &self.u_prev
    }
}

/// Structured form of Ad for the fast observer step.
#[derive(Debug, Clone)]
enum AdStructure {
    /// First block row coefficients −d_1 … −d_γ (companion).
    Companion(Vec<f64>),
    /// (cos ω_k, sin ω_k) per harmonic (modal), read from Ad itself.
    Modal(Vec<(f64, f64)>),
}

/// The designed controller and its run-time state.
#[derive(Debug, Clone)]
pub struct Controller {
    config: ControllerConfig,
    /// States of the design model: the plant's n_plant plus design_delay·m delay states.
    n: usize,
    /// States of the plant model (Am, Bm, Cm) as given.
    n_plant: usize,
    /// design_delay, samples.
    delay: usize,
    m: usize,
    period_samples: usize,
    im: InternalModel,
    aug: AugmentedModel,
    obs: ObserverDesign,
    mpc: Mpc,
    constrained: Option<ConstrainedMpc>,
    blocks: Vec<(usize, usize)>,
    /// The diagonal blocks of Am packed one after the other, each column-major (for the
    /// observer step's contiguous block products).
    am_packed: Vec<f64>,
    am: DMatrix<f64>,
    bm: DMatrix<f64>,
    cm: DMatrix<f64>,
    /// (Am', Bm', Cm') with the delay chain ([`crate::delay`]); `None` without delay.
    delayed: Option<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)>,
    ad: AdStructure,
    u_star: Vec<f64>,
    /// Figures of the periodic start, when it was used.
    periodic: Option<start::PeriodicStart>,
    // Run-time state.
    sample: u64,
    z: DVector<f64>,
    u: DVector<f64>,
    u_prev: DVector<f64>,
    mu: DVector<f64>,
    qp_status: QpStatus,
    // Buffers.
    z_next: DVector<f64>,
    innov: DVector<f64>,
    v: DVector<f64>,
    u_tilde: Vec<f64>,
    preview: Vec<f64>,
}
