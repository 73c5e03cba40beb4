//! The constrained receding-horizon move of paper sec. 3.1 (eq. 22) as a quadratic program
//! solved with Clarabel.
//!
//! Minimize ½ ŨᵀHŨ + fᵀŨ, f = ΦᵀQ̄Fx x̂m (eq. 17 halved: same minimizer), subject to
//! - first-move amplitude umin ≤ u(k) ≤ umax, i.e. umin + µ̂(k) ≤ ũ(k) ≤ umax + µ̂(k);
//! - first-move rate |u(k) − u(k−1)| ≤ Δumax, i.e.
//!   −Δumax + u(k−1) + µ̂(k) ≤ ũ(k) ≤ Δumax + u(k−1) + µ̂(k) (eq. 22);
//! - optionally the amplitude on all Nc moves, with µ̂(k+i|k) = Cd Ad^i ξ̂(k) the internal
//!   model's own prediction of the disturbance;
//! - optionally output limits ymin ≤ r(k+i) + Cm x̂m(k+i|k) ≤ ymax through eq. 16 (the
//!   observer works on y − r, so the predicted output is the predicted error plus the
//!   known future reference), over the constraint window i = d+1..d+Nc (capped at Np; d =
//!   the samples before any planned move reaches an output, the design delay), not over
//!   the whole prediction horizon: see [`ConstrainedMpc::output_window`] and the
//!   comment of the private `output_window` for why.
//!
//! A limit with |value| ≥ 1e300 (or ±∞) is "no limit" and creates no constraint row; the
//! row set is fixed at design time, so Clarabel's problem is built once and each step only
//! updates q and b. The QP is solved only when the unconstrained optimum violates a row
//! (otherwise the unconstrained optimum *is* the constrained one). When only first-move
//! limits exist the other Nc−1 moves are eliminated exactly (Schur complement of H) and an
//! m-variable box QP is solved instead of the full one.
//!
//! Where amplitude and rate limits of a channel conflict (empty intersection, possible
//! e.g. right after a start away from the limits), amplitude wins: the first move is fixed
//! at the amplitude bound nearest to the rate interval.
#![warn(missing_docs)]

mod limits;
mod output;
mod status;

pub use limits::{Limits, NO_LIMIT, is_limit};
use limits::{lower, upper};
use output::output_window;
pub use output::{SLACK_ACTIVE, SLACK_WEIGHT};
pub use status::{MoveReport, QpMode, QpStatus, SolverStatusCode};

use crate::controller::ConfigError;
use crate::internal_model::InternalModel;
use crate::mpc::Mpc;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus,
};
use nalgebra::{DMatrix, DVector, DVectorView};
use thiserror::Error;

/// Why the constrained move cannot be set up.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConstraintError {
    /// Limits invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// H22 of the Schur complement not positive definite (cannot happen for rc > 0).
    #[error("constrained MPC: the Hessian block of the eliminated moves is not positive definite")]
    Hessian,
    /// Clarabel refused the problem set-up.
    #[error("constrained MPC: QP set-up failed: {0}")]
    Setup(String),
    /// The internal model does not match the MPC.
    #[error("constrained MPC: internal model has {im_m} channels, MPC has {m} inputs")]
    Dimensions {
        /// channels of the internal model
        im_m: usize,
        /// MPC inputs
        m: usize,
    },
}

/// One inequality row a·x ≤ b; b is computed per step from the kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Row {
    /// ũ_ch(k) ≤ hi_ch (first-move box upper).
    FirstUpper(usize),
    /// −ũ_ch(k) ≤ −lo_ch.
    FirstLower(usize),
    /// ũ_ch(k+i) ≤ umax_ch + µ̂_ch(k+i|k).
    MoveUpper(usize, usize),
    /// −ũ_ch(k+i) ≤ −(umin_ch + µ̂_ch(k+i|k)).
    MoveLower(usize, usize),
    /// (CmΦ)_{i,ch} Ũ ≤ ymax − r(k+i) − (CmAm^i x̂)_ch, i in [`output_window`].
    OutUpper(usize, usize),
    /// −(CmΦ)_{i,ch} Ũ ≤ −(ymin − r(k+i) − (CmAm^i x̂)_ch).
    OutLower(usize, usize),
    /// −s_j ≤ 0 for the slack j of a limited output channel (the output rows of that
    /// channel are relaxed by s_j).
    SlackNonneg(usize),
}

/// Solver settings: presolve must be off or Clarabel refuses data updates; tolerances
/// tighter than the defaults (1e-8) so that the first move is accurate to ~1e-8.
///
/// Tuned for these small QPs (measured with callgrind on the arm with amplitude
/// limits, `examples/step_probe.rs`): no iterative refinement of the KKT solves (−18 %
/// instructions per solve, same number of interior-point iterations) and a step to 99.9 %
/// of the distance to the cone boundary instead of 99 % (≈ 12 % fewer iterations).
/// Termination is still decided on the true residuals with the tolerances above; the
/// solved first moves stay within 4.1e-8 of the exact optimum (3.9e-8 with Clarabel's
/// defaults for both), bounded in `tests/qp_accuracy.rs`.
fn settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .presolve_enable(false)
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .iterative_refinement_enable(false)
        .max_step_fraction(0.999)
        .build()
        .expect("static Clarabel settings are valid")
}

/// Upper triangle of a symmetric dense matrix as CSC (Clarabel's P convention). Every
/// upper entry is stored, zeros included, so the pattern never depends on values.
fn upper_csc(h: &DMatrix<f64>) -> CscMatrix<f64> {
    let n = h.nrows();
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..n {
        for i in 0..=j {
            rowval.push(i);
            nzval.push(h[(i, j)]);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

/// Dense matrix as CSC, keeping only structural nonzeros (A never changes).
pub fn dense_csc(a: &DMatrix<f64>) -> CscMatrix<f64> {
    let (m, n) = a.shape();
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..n {
        for i in 0..m {
            if a[(i, j)] != 0.0 {
                rowval.push(i);
                nzval.push(a[(i, j)]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// The constrained move: the rows, the preallocated buffers and the Clarabel problem that
/// is built once (sec. 3.1, eq. 22).
pub struct ConstrainedMpc {
    mode: QpMode,
    m: usize,
    p: usize,
    n: usize,
    np: usize,
    npar: usize,
    /// Move variables of the QP (npar full, m condensed); the slacks follow them.
    nmove: usize,
    /// Normalized limits (±∞ = none).
    amp_lo: Vec<f64>,
    amp_hi: Vec<f64>,
    du: Vec<f64>,
    y_lo: Vec<f64>,
    y_hi: Vec<f64>,
    has_output_limits: bool,
    /// [`output_window`] of the design.
    y_window: (usize, usize),
    rows: Vec<Row>,
    /// Dense constraint matrix over the QP variables (rows × nvar), for the violation check.
    a: DMatrix<f64>,
    /// Unconstrained full solution map H⁻¹ΦᵀQ̄Fx (npar × n).
    full_gain: DMatrix<f64>,
    /// Linear-term map: ΦᵀQ̄Fx (full) or G = F1 − H12 H22⁻¹ F2 (condensed), nvar × n.
    q_map: DMatrix<f64>,
    /// [Cd; Cd Ad; …; Cd Ad^{Nc−1}], (Nc·m) × nξ.
    mu_pred: DMatrix<f64>,
    /// Cm Am^i stacked for i = 1..(last step of [`output_window`]), × n (output limits
    /// only; the rows before the window are computed but unused).
    cfx: DMatrix<f64>,
    solver: DefaultSolver<f64>,
    /// The QP data the solver was built from, to build an identical one on clone.
    p_csc: CscMatrix<f64>,
    a_csc: CscMatrix<f64>,
    // Buffers.
    u_unc: DVector<f64>,
    mu_buf: DVector<f64>,
    yfree: DVector<f64>,
    q_buf: Vec<f64>,
    b_buf: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    ax: DVector<f64>,
}

/// The Clarabel problem for quadratic term `p` (upper triangle) and rows `a`, set up with
/// the canonical q = 0 on the `nmove` moves (the slacks after them at their fixed
/// [`SLACK_WEIGHT`]), b = 1: Clarabel's cost scaling depends on q at set-up, so a fixed
/// set-up makes every solver built from the same data identical, whatever was solved
/// before (q of the moves and b are replaced before every solve).
fn build_solver(
    p: &CscMatrix<f64>,
    a: &CscMatrix<f64>,
    nmove: usize,
) -> Result<DefaultSolver<f64>, ConstraintError> {
    let q0: Vec<f64> = (0..p.n)
        .map(|j| if j < nmove { 0.0 } else { SLACK_WEIGHT })
        .collect();
    let b0 = vec![1.0; a.m];
    let solver = DefaultSolver::new(p, &q0, a, &b0, &[NonnegativeConeT(a.m)], settings())
        .map_err(|e| ConstraintError::Setup(e.to_string()))?;
    if !solver.is_data_update_allowed() {
        return Err(ConstraintError::Setup(
            "Clarabel does not allow data updates for this problem".into(),
        ));
    }
    Ok(solver)
}

impl Clone for ConstrainedMpc {
    /// A copy with a freshly built solver (Clarabel solvers cannot be cloned). Clarabel
    /// starts every solve from its own initial point, so the copy solves the same
    /// problems to the same bits (tested in `tests/controller.rs`).
    fn clone(&self) -> Self {
        Self {
            mode: self.mode,
            nmove: self.nmove,
            m: self.m,
            p: self.p,
            n: self.n,
            np: self.np,
            npar: self.npar,
            amp_lo: self.amp_lo.clone(),
            amp_hi: self.amp_hi.clone(),
            du: self.du.clone(),
            y_lo: self.y_lo.clone(),
            y_hi: self.y_hi.clone(),
            has_output_limits: self.has_output_limits,
            y_window: self.y_window,
            rows: self.rows.clone(),
            a: self.a.clone(),
            full_gain: self.full_gain.clone(),
            q_map: self.q_map.clone(),
            mu_pred: self.mu_pred.clone(),
            cfx: self.cfx.clone(),
            solver: build_solver(&self.p_csc, &self.a_csc, self.nmove)
                .expect("the same QP data built a solver before"),
            p_csc: self.p_csc.clone(),
            a_csc: self.a_csc.clone(),
            u_unc: self.u_unc.clone(),
            mu_buf: self.mu_buf.clone(),
            yfree: self.yfree.clone(),
            q_buf: self.q_buf.clone(),
            b_buf: self.b_buf.clone(),
            lo: self.lo.clone(),
            hi: self.hi.clone(),
            ax: self.ax.clone(),
        }
    }
}

impl std::fmt::Debug for ConstrainedMpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ConstrainedMpc")
            .field("mode", &self.mode)
            .field("rows", &self.rows.len())
            .field("variables", &self.a.ncols())
            .finish_non_exhaustive()
    }
}

impl ConstrainedMpc {
    /// Sets up the constrained move for `mpc`, the internal model `im` (for µ̂(k+i|k)) and
    /// `limits`; `None` when no limit is active (the unconstrained move is then exact).
    /// Picks [`QpMode::Condensed`] when only first-move limits exist.
    pub fn new(
        mpc: &Mpc,
        im: &InternalModel,
        limits: &Limits,
    ) -> Result<Option<Self>, ConstraintError> {
        Self::with_mode(mpc, im, limits, None)
    }

    /// As [`ConstrainedMpc::new`], optionally forcing the full QP (`Some(QpMode::Full)`)
    /// even when the condensed one would do (for cross-checks). Forcing `Condensed` when
    /// all-moves or output limits are active is ignored (the full QP is needed).
    pub fn with_mode(
        mpc: &Mpc,
        im: &InternalModel,
        limits: &Limits,
        mode: Option<QpMode>,
    ) -> Result<Option<Self>, ConstraintError> {
        let (m, p, n, nc, np) = (mpc.m, mpc.p, mpc.n, mpc.nc, mpc.np);
        if im.m != m {
            return Err(ConstraintError::Dimensions { im_m: im.m, m });
        }
        limits.validate(m, p)?;
        if !limits.any(m, p) {
            return Ok(None);
        }
        let npar = mpc.n_params();
        let amp_lo: Vec<f64> = (0..m).map(|i| lower(&limits.u_min, i)).collect();
        let amp_hi: Vec<f64> = (0..m).map(|i| upper(&limits.u_max, i)).collect();
        let du: Vec<f64> = (0..m).map(|i| upper(&limits.du_max, i)).collect();
        let y_lo: Vec<f64> = (0..p).map(|i| lower(&limits.y_min, i)).collect();
        let y_hi: Vec<f64> = (0..p).map(|i| upper(&limits.y_max, i)).collect();
        let has_output_limits = y_lo.iter().chain(&y_hi).any(|v| v.is_finite());
        let has_move_limits =
            limits.all_moves && nc > 1 && amp_lo.iter().chain(&amp_hi).any(|v| v.is_finite());
        let need_full = has_output_limits || has_move_limits;
        let mode = if need_full || mode == Some(QpMode::Full) {
            QpMode::Full
        } else {
            QpMode::Condensed
        };

        let mut rows = Vec::new();
        for ch in 0..m {
            if amp_hi[ch].is_finite() || du[ch].is_finite() {
                rows.push(Row::FirstUpper(ch));
            }
            if amp_lo[ch].is_finite() || du[ch].is_finite() {
                rows.push(Row::FirstLower(ch));
            }
        }
        if has_move_limits {
            for i in 1..nc {
                for ch in 0..m {
                    if amp_hi[ch].is_finite() {
                        rows.push(Row::MoveUpper(i, ch));
                    }
                    if amp_lo[ch].is_finite() {
                        rows.push(Row::MoveLower(i, ch));
                    }
                }
            }
        }
        let (y_first, y_last) = output_window(mpc);
        if has_output_limits {
            for i in y_first..=y_last {
                for ch in 0..p {
                    if y_hi[ch].is_finite() {
                        rows.push(Row::OutUpper(i, ch));
                    }
                    if y_lo[ch].is_finite() {
                        rows.push(Row::OutLower(i, ch));
                    }
                }
            }
        }
        // One slack per limited output channel, after the moves (output limits need the
        // full QP, so the moves are the npar first variables).
        let mut slack_of = vec![usize::MAX; p];
        let mut ns = 0;
        for ch in 0..p {
            if has_output_limits && (y_lo[ch].is_finite() || y_hi[ch].is_finite()) {
                slack_of[ch] = ns;
                rows.push(Row::SlackNonneg(ns));
                ns += 1;
            }
        }

        let nmove = match mode {
            QpMode::Full => npar,
            QpMode::Condensed => m,
        };
        let nvar = nmove + ns;
        let mut a = DMatrix::zeros(rows.len(), nvar);
        for (r, row) in rows.iter().enumerate() {
            match *row {
                Row::FirstUpper(ch) => a[(r, ch)] = 1.0,
                Row::FirstLower(ch) => a[(r, ch)] = -1.0,
                // Move i is L(i)·Ũ (a unit row for the pulse basis, Laguerre otherwise).
                Row::MoveUpper(i, ch) => a
                    .view_mut((r, 0), (1, nmove))
                    .copy_from(&mpc.input_map(i).row(ch)),
                Row::MoveLower(i, ch) => a
                    .view_mut((r, 0), (1, nmove))
                    .copy_from(&(-mpc.input_map(i).row(ch))),
                Row::OutUpper(i, ch) => {
                    let row = mpc.cphi.row((i - 1) * p + ch);
                    a.view_mut((r, 0), (1, nmove)).copy_from(&row);
                    a[(r, nmove + slack_of[ch])] = -1.0;
                }
                Row::OutLower(i, ch) => {
                    let row = mpc.cphi.row((i - 1) * p + ch);
                    a.view_mut((r, 0), (1, nmove)).copy_from(&(-row));
                    a[(r, nmove + slack_of[ch])] = -1.0;
                }
                Row::SlackNonneg(j) => a[(r, nmove + j)] = -1.0,
            }
        }

        // Quadratic term and the map x̂m ↦ linear term.
        let (p_mat, q_map) = match mode {
            QpMode::Full => (mpc.hessian.clone(), mpc.phi_t_q_fx.clone()),
            QpMode::Condensed if npar == m => (mpc.hessian.clone(), mpc.phi_t_q_fx.clone()),
            QpMode::Condensed => {
                // Minimizing over the later moves w for a fixed first move v gives
                // w = −H22⁻¹(H21 v + F2 x), leaving ½vᵀSv + (Gx)ᵀv with
                // S = H11 − H12 H22⁻¹ H21 and G = F1 − H12 H22⁻¹ F2 (exact elimination).
                let h = &mpc.hessian;
                let r = npar - m;
                let h11 = h.view((0, 0), (m, m));
                let h12 = h.view((0, m), (m, r));
                let h22 = h.view((m, m), (r, r)).into_owned();
                let f1 = mpc.phi_t_q_fx.rows(0, m);
                let f2 = mpc.phi_t_q_fx.rows(m, r);
                let ch = h22.cholesky().ok_or(ConstraintError::Hessian)?;
                let h22_inv_h21 = ch.solve(&h12.transpose());
                let h22_inv_f2 = ch.solve(&f2.into_owned());
                let mut s = h11 - h12 * h22_inv_h21;
                for i in 0..m {
                    for j in (i + 1)..m {
                        let v = 0.5 * (s[(i, j)] + s[(j, i)]);
                        s[(i, j)] = v;
                        s[(j, i)] = v;
                    }
                }
                let g = f1 - h12 * h22_inv_f2;
                (s, g)
            }
        };

        let mu_pred = im.disturbance_prediction(nc);

        // No quadratic term on the slacks (linear exact penalty).
        let mut p_full = DMatrix::zeros(nvar, nvar);
        p_full.view_mut((0, 0), (nmove, nmove)).copy_from(&p_mat);
        let p_csc = upper_csc(&p_full);
        let a_csc = dense_csc(&a);
        let solver = build_solver(&p_csc, &a_csc, nmove)?;
        let nrows = rows.len();
        Ok(Some(Self {
            mode,
            m,
            p,
            n,
            np,
            npar,
            amp_lo,
            amp_hi,
            du,
            y_lo,
            y_hi,
            has_output_limits,
            y_window: (y_first, y_last),
            rows,
            a,
            full_gain: mpc.full_gain.clone(),
            q_map,
            mu_pred,
            cfx: if has_output_limits {
                mpc.cfx.rows(0, y_last * p).into_owned()
            } else {
                DMatrix::zeros(0, n)
            },
            solver,
            p_csc,
            a_csc,
            u_unc: DVector::zeros(npar),
            mu_buf: DVector::zeros(nc * m),
            yfree: DVector::zeros(if has_output_limits { y_last * p } else { 0 }),
            q_buf: (0..nvar)
                .map(|j| if j < nmove { 0.0 } else { SLACK_WEIGHT })
                .collect(),
            nmove,
            b_buf: vec![0.0; nrows],
            lo: vec![f64::NEG_INFINITY; m],
            hi: vec![f64::INFINITY; m],
            ax: DVector::zeros(nrows),
        }))
    }

    /// The QP in use.
    pub fn mode(&self) -> QpMode {
        self.mode
    }

    /// Number of inequality rows.
    pub fn n_rows(&self) -> usize {
        self.rows.len()
    }

    /// `true` if output limits are active (the caller must then pass r(k+1..k+Np)).
    pub fn has_output_limits(&self) -> bool {
        self.has_output_limits
    }

    /// The first-move box [lo, hi] of ũ(k) used by the last call (amplitude ∩ rate, with
    /// amplitude winning on conflict); ±∞ where unbounded.
    pub fn first_move_box(&self) -> (&[f64], &[f64]) {
        (&self.lo, &self.hi)
    }

    /// Computes the constrained first move ũ(k) into `out` (m values).
    ///
    /// `xm` = x̂m(k) (n), `xi` = ξ̂(k) (γ·m), `u_prev` = u(k−1) (m), `r_future` =
    /// r(k+1), …, r(k+Np) stacked (Np·p; only read when output limits are active, and
    /// then only over the constraint window of [`ConstrainedMpc::output_window`]).
    /// Allocation-free except inside Clarabel's solve.
    ///
    /// # Panics
    /// If a slice is shorter than stated (the controller checks the lengths).
    pub fn first_move(
        &mut self,
        xm: &[f64],
        xi: &[f64],
        u_prev: &[f64],
        r_future: &[f64],
        out: &mut [f64],
    ) -> MoveReport {
        let (m, p) = (self.m, self.p);
        let xm_v = DVectorView::from_slice(xm, self.n);
        let xi_v = DVectorView::from_slice(xi, self.mu_pred.ncols());
        // Unconstrained optimum Ũ* = −H⁻¹ΦᵀQ̄Fx x̂m (eq. 18) and µ̂(k+i|k) = Cd Ad^i ξ̂(k);
        // the condensed QP only needs the first move of both (the rows are independent, so
        // computing fewer of them does not change the ones computed).
        let k = match self.mode {
            QpMode::Condensed => m,
            QpMode::Full => self.npar,
        };
        self.u_unc
            .rows_mut(0, k)
            .gemv(-1.0, &self.full_gain.rows(0, k), &xm_v, 0.0);
        self.mu_buf
            .rows_mut(0, k)
            .gemv(1.0, &self.mu_pred.rows(0, k), &xi_v, 0.0);
        // First-move box in ũ: amplitude ∩ rate (eq. 22); amplitude wins on conflict.
        for (ch, &up) in u_prev[..m].iter().enumerate() {
            let mu = self.mu_buf[ch];
            let (alo, ahi) = (self.amp_lo[ch] + mu, self.amp_hi[ch] + mu);
            let (rlo, rhi) = (-self.du[ch] + up + mu, self.du[ch] + up + mu);
            let (lo, hi) = (alo.max(rlo), ahi.min(rhi));
            (self.lo[ch], self.hi[ch]) = if lo <= hi {
                (lo, hi)
            } else if rlo > ahi {
                (ahi, ahi)
            } else {
                (alo, alo)
            };
        }
        if self.has_output_limits {
            self.yfree.gemv(1.0, &self.cfx, &xm_v, 0.0);
        }
        for (r, row) in self.rows.iter().enumerate() {
            self.b_buf[r] = match *row {
                Row::FirstUpper(ch) => self.hi[ch],
                Row::FirstLower(ch) => -self.lo[ch],
                Row::MoveUpper(i, ch) => self.amp_hi[ch] + self.mu_buf[i * m + ch],
                Row::MoveLower(i, ch) => -(self.amp_lo[ch] + self.mu_buf[i * m + ch]),
                Row::OutUpper(i, ch) => {
                    let k = (i - 1) * p + ch;
                    self.y_hi[ch] - r_future[k] - self.yfree[k]
                }
                Row::OutLower(i, ch) => {
                    let k = (i - 1) * p + ch;
                    -(self.y_lo[ch] - r_future[k] - self.yfree[k])
                }
                Row::SlackNonneg(_) => 0.0,
            };
        }
        // Exact skip: if Ũ* satisfies every row it is the constrained optimum.
        // (Ũ*, s = 0): only the move columns of A.
        let nmove = self.nmove;
        let x_unc = self.u_unc.rows(0, nmove);
        self.ax.gemv(1.0, &self.a.columns(0, nmove), &x_unc, 0.0);
        // (A NaN comparison counts as a violation, hence `partial_cmp`.)
        let violated = (0..self.rows.len()).any(|r| {
            !matches!(
                self.ax[r].partial_cmp(&self.b_buf[r]),
                Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
            )
        });
        if !violated {
            out[..m].copy_from_slice(&self.u_unc.as_slice()[..m]);
            return MoveReport::default();
        }

        // Linear term: f = ΦᵀQ̄Fx x̂m (full) or g = G x̂m (condensed).
        {
            // (The slack entries stay at SLACK_WEIGHT.)
            let mut q = nalgebra::DVectorViewMut::from_slice(&mut self.q_buf[..nmove], nmove);
            q.gemv(1.0, &self.q_map, &xm_v, 0.0);
        }
        let updated =
            self.solver.update_q(&self.q_buf).is_ok() && self.solver.update_b(&self.b_buf).is_ok();
        let mut report = MoveReport {
            status: QpStatus::Fallback,
            iterations: 0,
            solver_status: None,
        };
        let mut ok = false;
        if updated {
            self.solver.solve();
            let sol = &self.solver.solution;
            report.iterations = sol.iterations;
            report.solver_status = Some(sol.status.into());
            ok = matches!(
                sol.status,
                SolverStatus::Solved | SolverStatus::AlmostSolved
            ) && sol.x[..m].iter().all(|v| v.is_finite());
            if ok {
                out[..m].copy_from_slice(&sol.x[..m]);
            }
        }
        if !ok {
            out[..m].copy_from_slice(&self.u_unc.as_slice()[..m]);
        }
        // Tolerance-level cleanup (after a solve) or saturation (fallback): the first move
        // never leaves its box by more than rounding.
        for ((o, &lo), &hi) in out[..m].iter_mut().zip(&self.lo).zip(&self.hi) {
            *o = o.max(lo).min(hi);
        }
        if ok {
            let softened = self.solver.solution.x[nmove..]
                .iter()
                .any(|&s| s > SLACK_ACTIVE);
            report.status = if softened {
                QpStatus::Softened
            } else {
                QpStatus::Solved
            };
        }
        report
    }

    /// Primal solution of the last QP solved (Ũ in full mode, ũ(k) in condensed mode),
    /// before the first-move projection; stale when the last call skipped the QP.
    pub fn last_solution(&self) -> &[f64] {
        &self.solver.solution.x
    }

    /// Variables of the QP in use (Nc·m full, m condensed).
    pub fn n_variables(&self) -> usize {
        self.a.ncols()
    }

    /// The prediction steps (first, last; 1-based, inclusive) whose outputs are limited
    /// when output limits are active: d+1..d+Nc capped at Np, d = the design delay (see
    /// the module docs).
    pub fn output_window(&self) -> (usize, usize) {
        self.y_window
    }

    /// Np (r_future must hold Np·p values when output limits are active).
    pub fn np(&self) -> usize {
        self.np
    }

    /// Nc·m, the full decision vector length.
    pub fn n_params(&self) -> usize {
        self.npar
    }
}
