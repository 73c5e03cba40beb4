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
mod entry;
mod start;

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

fn check_finite(what: &'static str, v: &[f64]) -> Result<(), StepError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(StepError::NonFinite {
            what,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

fn check_len(what: &'static str, v: &[f64], expected: usize) -> Result<(), StepError> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(StepError::Dimensions {
            what,
            expected,
            got: v.len(),
        })
    }
}

/// `acc[i] += a[i] * x` over the common length (one column of a matrix-vector product,
/// in the order and rounding of nalgebra's `gemv` with α = β = 1).
#[inline(always)]
fn axpy(acc: &mut [f64], a: &[f64], x: f64) {
    for (t, &ai) in acc.iter_mut().zip(a) {
        *t += ai * x;
    }
}

impl Controller {
    /// Designs the controller for the discrete model (Am, Bm, Cm) (square: m inputs,
    /// m outputs) and the reference r(0) at the start. Detects the block-diagonal
    /// structure of Am for the fast observer step. See [`Controller::design_with_blocks`].
    pub fn design(
        config: ControllerConfig,
        am: &DMatrix<f64>,
        bm: &DMatrix<f64>,
        cm: &DMatrix<f64>,
        r0: &[f64],
    ) -> Result<Self, DesignError> {
        Self::design_with_blocks(config, am, bm, cm, None, r0)
    }

    /// Does all design work: validation, internal model (eq. 4, 5, 24), augmented model
    /// (eq. 5), filter DARE and Kob (eq. 6, 19), MPC gain (eqs. 14–18), the QP set-up
    /// (sec. 3.1) and the start: with `start_at_rest`, u* = Gm(1)⁻¹ r(0),
    /// Gm(1) = Cm (I − Am)⁻¹ Bm, ẑ(0) = [0; ξ*] with Cd ξ* = −u*, u(−1) = u*; otherwise
    /// ẑ(0) = 0, u(−1) = 0. Then u(0) is computed from ẑ(0) (constrained if limits, with the
    /// reference preview held at r(0)).
    ///
    /// With `design_delay` = d > 0 everything from the augmented model on is designed on
    /// the model with d samples of input delay ([`crate::delay`]); the at-rest start then
    /// also has the (error-coordinate) delay states at zero.
    ///
    /// `blocks` optionally gives the block-diagonal structure of Am as (offset, size); it is
    /// checked (entries outside must be exactly zero). `None` detects it.
    ///
    /// `start_periodic` needs the reference over a whole period: it is refused here, use
    /// [`Controller::design_with_reference`].
    pub fn design_with_blocks(
        config: ControllerConfig,
        am: &DMatrix<f64>,
        bm: &DMatrix<f64>,
        cm: &DMatrix<f64>,
        blocks: Option<&[(usize, usize)]>,
        r0: &[f64],
    ) -> Result<Self, DesignError> {
        if config.start_periodic {
            return Err(ConfigError::invalid(
                "start_periodic",
                true,
                "false when only r(0) is known (the periodic start needs the reference over one period: Controller::design_with_reference)",
            )
            .into());
        }
        Self::design_core(config, am, bm, cm, blocks, r0)
    }

    /// [`Controller::design_with_blocks`] without the `start_periodic` check.
    fn design_core(
        config: ControllerConfig,
        am: &DMatrix<f64>,
        bm: &DMatrix<f64>,
        cm: &DMatrix<f64>,
        blocks: Option<&[(usize, usize)]>,
        r0: &[f64],
    ) -> Result<Self, DesignError> {
        config.validate()?;
        let n = am.nrows();
        let m = bm.ncols();
        if am.ncols() != n || bm.nrows() != n || cm.ncols() != n || n == 0 || m == 0 {
            return Err(DesignError::Dimensions(format!(
                "Am {:?}, Bm {:?}, Cm {:?}",
                am.shape(),
                bm.shape(),
                cm.shape()
            )));
        }
        if cm.nrows() != m {
            return Err(DesignError::Dimensions(format!(
                "the plant must be square (m inputs = m outputs), got {m} inputs and {} outputs",
                cm.nrows()
            )));
        }
        if r0.len() != m {
            return Err(DesignError::Dimensions(format!(
                "r(0) has {} values, expected {m}",
                r0.len()
            )));
        }
        for (what, mat) in [("Am", am), ("Bm", bm), ("Cm", cm)] {
            if mat.iter().any(|v| !v.is_finite()) {
                return Err(DesignError::NonFinite(what));
            }
        }
        if r0.iter().any(|v| !v.is_finite()) {
            return Err(DesignError::NonFinite("r(0)"));
        }
        config.limits.validate(m, m)?;
        let blocks = match blocks {
            Some(b) => {
                check_blocks(am, b)?;
                b.to_vec()
            }
            None => detect_blocks(am),
        };
        let period_samples = config
            .period_samples()
            .expect("validated period has a whole number of samples");

        let n_plant = n;
        let delay = config.design_delay;
        // The design model: the plant model, or with the delay chain (crate::delay).
        let delayed = (delay > 0).then(|| crate::delay::with_input_delay(am, bm, cm, delay));
        let (amd, bmd, cmd) = match &delayed {
            Some((a, b, c)) => (a, b, c),
            None => (am, bm, cm),
        };
        let n = amd.nrows();
        let im = InternalModel::new(config.form, config.harmonics, period_samples, m)?;
        let aug = AugmentedModel::new(amd, bmd, cmd, &im)?;
        let opts = DareOptions::default();
        let obs = match config.observer {
            ObserverForm::Full => design_observer(&aug, &im, config.weighting, config.rob, &opts)?,
            ObserverForm::Reduced => crate::reduced_observer::predictor_form(
                &aug,
                &im,
                config.weighting,
                config.rob,
                &opts,
            )?,
        };
        let mpc = Mpc::new(amd, bmd, cmd, config.np, config.nc, config.rc, config.basis)?;
        let constrained = ConstrainedMpc::new(&mpc, &im, &config.limits)?;

        let ad = match im.form {
            InternalModelForm::Companion => {
                AdStructure::Companion((0..im.gamma()).map(|j| im.ad[(0, j * m)]).collect())
            }
            InternalModelForm::Modal => AdStructure::Modal(
                (1..=im.harmonics)
                    .map(|k| {
                        let a = (2 * k - 1) * m;
                        (im.ad[(a, a)], im.ad[(a + m, a)])
                    })
                    .collect(),
            ),
        };

        let nz = aug.nz();
        let mut z = DVector::zeros(nz);
        let mut u_prev = DVector::zeros(m);
        let mut u_star = vec![0.0; m];
        if config.start_at_rest {
            let eye = DMatrix::<f64>::identity(n_plant, n_plant);
            let x_dc = (eye - am)
                .lu()
                .solve(bm)
                .ok_or(DesignError::SingularDcGain)?;
            let g1 = cm * x_dc;
            let us = g1
                .lu()
                .solve(&DVector::from_column_slice(r0))
                .ok_or(DesignError::SingularDcGain)?;
            if us.iter().any(|v| !v.is_finite()) {
                return Err(DesignError::SingularDcGain);
            }
            u_star.copy_from_slice(us.as_slice());
            z.rows_mut(n, im.dim())
                .copy_from(&im.at_rest_state(&u_star));
            u_prev.copy_from_slice(&u_star);
        }

        let np = config.np;
        let mut ctrl = Self {
            config,
            n,
            n_plant,
            delay,
            m,
            period_samples,
            im,
            aug,
            obs,
            mpc,
            constrained,
            am_packed: pack_blocks(am, &blocks),
            blocks,
            am: am.clone(),
            bm: bm.clone(),
            cm: cm.clone(),
            delayed,
            ad,
            u_star,
            periodic: None,
            sample: 0,
            z,
            u: DVector::zeros(m),
            u_prev,
            mu: DVector::zeros(m),
            qp_status: QpStatus::Unconstrained,
            z_next: DVector::zeros(nz),
            innov: DVector::zeros(m),
            v: DVector::zeros(m),
            u_tilde: vec![0.0; m],
            preview: vec![0.0; np * m],
        };
        ctrl.fill_preview_hold(r0);
        ctrl.compute_move();
        Ok(ctrl)
    }

    fn fill_preview_hold(&mut self, r: &[f64]) {
        let m = self.m;
        for chunk in self.preview.chunks_exact_mut(m) {
            chunk.copy_from_slice(r);
        }
    }

    /// u(k) = ũ(k) − µ̂(k) from the current ẑ(k), u(k−1) and the reference preview.
    ///
    /// Hand-written loops over the contiguous column-major data, in exactly the order of
    /// operations of the `nalgebra` products they replace (`gemv` accumulates column by
    /// column), so the results are bit-identical to them.
    fn compute_move(&mut self) -> StepResult {
        let (n, m) = (self.n, self.m);
        let nd = self.im.dim();
        let z = self.z.as_slice();
        let (xm, xi) = (&z[..n], &z[n..n + nd]);
        // µ̂ = Cd ξ̂: c0 (companion: µ(k)) plus, modal, the cosine part of every harmonic.
        let mu = self.mu.as_mut_slice();
        mu.copy_from_slice(&xi[..m]);
        if let AdStructure::Modal(_) = self.ad {
            for k in 1..=self.im.harmonics {
                let a = (2 * k - 1) * m;
                for (mi, &c) in mu.iter_mut().zip(&xi[a..a + m]) {
                    *mi += c;
                }
            }
        }
        let mut result = StepResult::default();
        match self.constrained.as_mut() {
            None => {
                // ũ = −K x̂m (eq. 18, first block row), as gemv(−1, K, x̂m, 0).
                let mut cols = self.mpc.gain.as_slice().chunks_exact(m).zip(xm);
                let ut = &mut self.u_tilde[..m];
                if let Some((k0, &x0)) = cols.next() {
                    for (t, &kij) in ut.iter_mut().zip(k0) {
                        *t = -kij * x0;
                    }
                }
                if let [t0, t1] = ut {
                    for (kj, &xj) in cols {
                        *t0 -= kj[0] * xj;
                        *t1 -= kj[1] * xj;
                    }
                } else {
                    for (kj, &xj) in cols {
                        for (t, &kij) in ut.iter_mut().zip(kj) {
                            *t -= kij * xj;
                        }
                    }
                }
            }
            Some(c) => {
                let report = c.first_move(
                    xm,
                    xi,
                    self.u_prev.as_slice(),
                    &self.preview,
                    &mut self.u_tilde,
                );
                result.qp_status = report.status;
                result.qp_iterations = report.iterations;
            }
        }
        for i in 0..m {
            self.u[i] = self.u_tilde[i] - self.mu[i];
        }
        self.qp_status = result.qp_status;
        result
    }

    /// ẑ(k+1) = Ao ẑ(k) + Bo u(k) + Kob e, e = y − r − Co ẑ(k) (eq. 19), exploiting the
    /// structure: block-diagonal Am, Bm·Cd ξ̂ = Bm µ̂, companion shift or modal rotations
    /// for Ad, and one dense nz × m product for Kob·e.
    ///
    /// Every entry is accumulated in the order of the `nalgebra` formulation
    /// (per block `gemv(1, A_b, x̂_b, 0)`, then `gemv(1, Bm, u + µ̂, 1)`, the Ad part, then
    /// `gemv(1, Kob, e, 1)`, with `e` from `gemv(−1, Cm, x̂m, 1)`), so the result is
    /// bit-identical to it; the loops run over contiguous slices, and each Am block with
    /// its rows of Bm and Kob is one register-blocked kernel (`blockmv`).
    ///
    /// With a delay chain ([`crate::delay`], d = design_delay > 0) the plant blocks are
    /// driven by the oldest chain element ŵd instead of u + µ̂, the chain shifts
    /// (ŵ1 ← u + µ̂, ŵi ← ŵ(i−1)), and Kob·e is added to the chain rows as to all others.
    fn observer_update(&mut self, y: &[f64], r: &[f64]) {
        let (n, m) = (self.n, self.m);
        let (np, d) = (self.n_plant, self.delay);
        let nd = self.im.dim();
        let nz = n + nd;
        let z = self.z.as_slice();
        let (xm, xi) = (&z[..n], &z[n..nz]);
        // Innovation e = (y − r) − Cm x̂m.
        let e = self.innov.as_mut_slice();
        for i in 0..m {
            e[i] = y[i] - r[i];
        }
        let cols = self.cm.as_slice().chunks_exact(m).zip(&xm[..np]);
        if let [e0, e1] = e {
            for (cj, &xj) in cols {
                *e0 -= cj[0] * xj;
                *e1 -= cj[1] * xj;
            }
        } else {
            for (cj, &xj) in cols {
                for (ei, &cij) in e.iter_mut().zip(cj) {
                    *ei -= cij * xj;
                }
            }
        }
        // v = u + µ̂ (µ̂ = Cd ξ̂ was computed with u(k)).
        let v = self.v.as_mut_slice();
        for ((vi, &ui), &mi) in v.iter_mut().zip(self.u.iter()).zip(self.mu.iter()) {
            *vi = ui + mi;
        }
        let zn = self.z_next.as_mut_slice();
        // What drives the plant blocks: u + µ̂, or the oldest chain element ŵd.
        let w: &[f64] = if d == 0 { v } else { &xm[np + (d - 1) * m..n] };
        // x̂m(k+1) = Am x̂m + Bm w + (Kob e)[..np], Am block by block.
        let (bm, kob) = (self.bm.as_slice(), self.obs.kob.as_slice());
        let mut a = self.am_packed.as_slice();
        for &(off, size) in &self.blocks {
            let (blk, rest) = a.split_at(size * size);
            a = rest;
            let extra = [
                Cols {
                    data: &bm[off..],
                    ld: np,
                    w,
                },
                Cols {
                    data: &kob[off..],
                    ld: nz,
                    w: e,
                },
            ];
            block_mv(&mut zn[off..off + size], blk, &xm[off..off + size], &extra);
        }
        // The delay chain shifts: ŵ1(k+1) = u + µ̂, ŵi(k+1) = ŵ(i−1)(k).
        if d > 0 {
            zn[np..np + m].copy_from_slice(v);
            zn[np + m..n].copy_from_slice(&xm[np..n - m]);
        }
        // ξ̂(k+1) = Ad ξ̂.
        {
            let xn = &mut zn[n..nz];
            match &self.ad {
                AdStructure::Companion(row) => {
                    for i in 0..m {
                        let mut acc = 0.0;
                        for (j, &c) in row.iter().enumerate() {
                            acc += c * xi[j * m + i];
                        }
                        xn[i] = acc;
                    }
                    xn[m..nd].copy_from_slice(&xi[..nd - m]);
                }
                AdStructure::Modal(rot) => {
                    xn[..m].copy_from_slice(&xi[..m]);
                    for (k, &(c, s)) in rot.iter().enumerate() {
                        let a = (2 * k + 1) * m;
                        for i in 0..m {
                            let (ck, sk) = (xi[a + i], xi[a + m + i]);
                            xn[a + i] = c * ck - s * sk;
                            xn[a + m + i] = s * ck + c * sk;
                        }
                    }
                }
            }
        }
        // + (Kob e)[np..] (the chain and ξ rows).
        for (kc, &ec) in kob.chunks_exact(nz).zip(e.iter()) {
            axpy(&mut zn[np..nz], &kc[np..], ec);
        }
        std::mem::swap(&mut self.z, &mut self.z_next);
    }

    /// One sample with the reference preview held at r(k) (see
    /// [`Controller::step_with_preview`]).
    pub fn step(&mut self, y: &[f64], r: &[f64]) -> Result<StepResult, StepError> {
        check_len("y", y, self.m)?;
        check_len("r", r, self.m)?;
        check_finite("y", y)?;
        check_finite("r", r)?;
        // Only output limits read the preview.
        if self
            .constrained
            .as_ref()
            .is_some_and(|c| c.has_output_limits())
        {
            self.fill_preview_hold(r);
        }
        Ok(self.step_unchecked(y, r))
    }

    /// One sample: uses y(k), r(k) and the held u(k) to compute ẑ(k+1) (eq. 19), advances
    /// k, and computes u(k+1). `preview` = r(k+2), …, r(k+1+Np) stacked (Np·m values), the
    /// reference over the horizon of the new move; only output limits read it.
    /// Allocation-free (except inside Clarabel when a QP is solved). Invalid input leaves
    /// the state unchanged.
    pub fn step_with_preview(
        &mut self,
        y: &[f64],
        r: &[f64],
        preview: &[f64],
    ) -> Result<StepResult, StepError> {
        check_len("y", y, self.m)?;
        check_len("r", r, self.m)?;
        check_len("preview", preview, self.config.np * self.m)?;
        check_finite("y", y)?;
        check_finite("r", r)?;
        check_finite("preview", preview)?;
        self.preview.copy_from_slice(preview);
        Ok(self.step_unchecked(y, r))
    }

    fn step_unchecked(&mut self, y: &[f64], r: &[f64]) -> StepResult {
        self.observer_update(y, r);
        self.sample += 1;
        self.u_prev.copy_from(&self.u);
        self.compute_move()
    }

    /// Recomputes u(k) from the current ẑ(k) and u(k−1) with a reference preview
    /// r(k+1), …, r(k+Np) (only output limits use it), e.g. at start when the future
    /// reference is known.
    pub fn recompute_move_with_preview(
        &mut self,
        preview: &[f64],
    ) -> Result<StepResult, StepError> {
        check_len("preview", preview, self.config.np * self.m)?;
        check_finite("preview", preview)?;
        self.preview.copy_from_slice(preview);
        Ok(self.compute_move())
    }

    /// The dense eq. 19 update Ao ẑ + Bo u + Kob (y − r − Co ẑ) of the current state, for
    /// checking the structured step.
    pub fn observer_update_dense(&self, y: &[f64], r: &[f64]) -> DVector<f64> {
        let e = DVector::from_iterator(self.m, y.iter().zip(r).map(|(a, b)| a - b));
        crate::observer::predict_dense(&self.aug, &self.obs.kob, &self.z, &self.u, &e)
    }

    /// u(k), the output at the current sample.
    pub fn u(&self) -> &[f64] {
        self.u.as_slice()
    }

    /// µ̂(k) = Cd ξ̂(k).
    pub fn mu(&self) -> &[f64] {
        self.mu.as_slice()
    }

    /// ẑ(k) = [x̂m; ξ̂].
    pub fn z_hat(&self) -> &[f64] {
        self.z.as_slice()
    }

    /// k.
    pub fn sample(&self) -> u64 {
        self.sample
    }

    /// u(k−1).
    pub fn u_prev(&self) -> &[f64] {
        self.u_prev.as_slice()
    }

    /// Status of the move u(k).
    pub fn qp_status(&self) -> QpStatus {
        self.qp_status
    }

    /// The at-rest input u* (zero when `start_at_rest` is false).
    pub fn u_star(&self) -> &[f64] {
        &self.u_star
    }

    /// Snapshot of the run-time state.
    pub fn state(&self) -> ControllerState {
        ControllerState {
            sample: self.sample,
            z_hat: self.z.as_slice().to_vec(),
            u: self.u.as_slice().to_vec(),
            u_prev: self.u_prev.as_slice().to_vec(),
            mu: self.mu.as_slice().to_vec(),
            qp_status: self.qp_status,
        }
    }

    /// Restores a snapshot taken from a controller with the same design.
    pub fn restore(&mut self, s: &ControllerState) -> Result<(), StepError> {
        check_len("z_hat", &s.z_hat, self.z.len())?;
        check_len("u", &s.u, self.m)?;
        check_len("u_prev", &s.u_prev, self.m)?;
        check_len("mu", &s.mu, self.m)?;
        check_finite("z_hat", &s.z_hat)?;
        check_finite("u", &s.u)?;
        check_finite("u_prev", &s.u_prev)?;
        check_finite("mu", &s.mu)?;
        self.sample = s.sample;
        self.z.copy_from_slice(&s.z_hat);
        self.u.copy_from_slice(&s.u);
        self.u_prev.copy_from_slice(&s.u_prev);
        self.mu.copy_from_slice(&s.mu);
        self.qp_status = s.qp_status;
        Ok(())
    }
}
