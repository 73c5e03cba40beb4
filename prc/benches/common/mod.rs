//! Fixtures shared by the `prc` benchmarks: the arm as the FMU builds it, a recorded
//! closed loop to replay, and the straightforward ("baseline") implementations the fast
//! paths are measured against.
#![allow(dead_code)]

use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT};
use nalgebra::{DMatrix, DVector};
use prc::constraints::{Limits, QpStatus};
use prc::controller::{Controller, ControllerConfig, ControllerState, Reference};
use prc::discretize::DiscreteModel;
use prc::model::TfModel;
use prc::realization::ccf16;

/// Ts of Table 1.
pub const TS: f64 = 0.05;

/// The arm (paper eq. 23) in ccf16 + ZOH at Ts, with its block offsets, as the
/// controller FMU designs it.
pub fn arm() -> (DiscreteModel, Vec<(usize, usize)>) {
    let ss = ccf16(&TfModel::arm()).expect("arm model");
    let dm = DiscreteModel::new(&ss, TS).expect("ZOH");
    let mut blocks = Vec::new();
    let mut off = 0;
    for b in &dm.blocks {
        blocks.push((off, b.ad.nrows()));
        off += b.ad.nrows();
    }
    (dm, blocks)
}

/// r(k) of TRAJECTORY.md at the Table 1 timing.
pub fn reference(k: u64) -> [f64; 2] {
    prc::trajectory::pick_and_place(k, TS, 20.0)
}

/// The whole design at initialization, as the FMU does it ([`Controller::design_for`]):
/// realization, ZOH, internal model, DARE, MPC gain, QP set-up.
pub fn design_from_scratch(cfg: &ControllerConfig) -> Controller {
    Controller::design_for(&TfModel::arm(), cfg, Reference::Initial(&reference(0))).expect("design")
}

/// [`design_from_scratch`] with the built-in reference known for all k, as the FMU does
/// it (needed for `start_periodic`).
pub fn design_with_reference_from_scratch(cfg: &ControllerConfig) -> Controller {
    let (ts, period) = (cfg.ts, cfg.period);
    let reference =
        |k, r: &mut [f64]| r.copy_from_slice(&prc::trajectory::pick_and_place(k, ts, period));
    Controller::design_for(&TfModel::arm(), cfg, Reference::Known(&reference)).expect("design")
}

/// A recorded closed loop (nominal arm = design model, pick-and-place reference): the
/// measurements y(k) and references r(k) the controller saw, to replay them step by
/// step from `start` (replaying reproduces the loop exactly: the controller is
/// deterministic).
pub struct Recording {
    pub start: ControllerState,
    pub y: Vec<[f64; 2]>,
    pub r: Vec<[f64; 2]>,
    /// u(k) the controller output (k = 0..steps).
    pub u: Vec<[f64; 2]>,
    pub status: Vec<QpStatus>,
}

impl Recording {
    /// Fraction of the steps whose new move needed a QP.
    pub fn qp_fraction(&self) -> f64 {
        self.status
            .iter()
            .filter(|s| **s == QpStatus::Solved)
            .count() as f64
            / self.status.len() as f64
    }
}

/// Runs `steps` samples of the nominal loop with `ctrl` (left at the end state).
pub fn record(ctrl: &mut Controller, steps: usize) -> Recording {
    let (dm, _) = arm();
    let plant = prc::closed_loop::DiscretePlant::new(dm.am.clone(), dm.bm.clone(), dm.cm.clone());
    let mut x = plant.at_rest_state(&reference(0)).expect("at rest");
    let start = ctrl.state();
    let mut rec = Recording {
        start,
        y: Vec::with_capacity(steps),
        r: Vec::with_capacity(steps),
        u: Vec::with_capacity(steps),
        status: Vec::with_capacity(steps),
    };
    for k in 0..steps as u64 {
        let y = &plant.c * &x;
        let u = [ctrl.u()[0], ctrl.u()[1]];
        let r = reference(k);
        let res = ctrl.step(y.as_slice(), &r).expect("step");
        rec.y.push([y[0], y[1]]);
        rec.r.push(r);
        rec.u.push(u);
        rec.status.push(res.qp_status);
        x = &plant.a * &x + &plant.b * DVector::from_column_slice(&u);
    }
    rec
}

/// Amplitude limits at 80 % of the peaks of u over 3 periods of the unconstrained Table 1
/// loop (as `tests/test_controller.py`): u_max = 0.8·max u, u_min = 0.8·min u.
pub fn limits_80(all_moves: bool) -> Limits {
    let mut c = design_from_scratch(&ControllerConfig::default());
    let rec = record(&mut c, 1200);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for u in &rec.u {
        for i in 0..2 {
            lo[i] = lo[i].min(u[i]);
            hi[i] = hi[i].max(u[i]);
        }
    }
    Limits {
        u_min: lo.iter().map(|v| 0.8 * v).collect(),
        u_max: hi.iter().map(|v| 0.8 * v).collect(),
        all_moves,
        ..Limits::none()
    }
}

/// Replays a recording: one call = one controller step; wraps around (restoring the
/// start state) at the end.
pub struct Replay {
    pub rec: Recording,
    pub k: usize,
}

impl Replay {
    pub fn new(rec: Recording) -> Self {
        Self { rec, k: 0 }
    }

    /// (y(k), r(k)) of the next step; `true` when the caller must restore `start` first.
    #[inline]
    pub fn next(&mut self) -> (bool, [f64; 2], [f64; 2]) {
        let wrap = self.k == self.rec.y.len();
        if wrap {
            self.k = 0;
        }
        let k = self.k;
        self.k += 1;
        (wrap, self.rec.y[k], self.rec.r[k])
    }
}

/// The baseline of the unconstrained step: eq. 19 and eq. 18 written directly with freshly
/// allocated `nalgebra` dynamic matrices every step (dense Ao, Bo, Co).
pub struct NaiveController {
    pub ao: DMatrix<f64>,
    pub bo: DMatrix<f64>,
    pub co: DMatrix<f64>,
    pub kob: DMatrix<f64>,
    pub k: DMatrix<f64>,
    pub cd: DMatrix<f64>,
    pub n: usize,
    pub z: DVector<f64>,
    pub u: DVector<f64>,
    pub u_prev: DVector<f64>,
    /// Set for the constrained baseline.
    pub qp: Option<NaiveQp>,
}

/// The baseline of the constrained move: the full Nc·m-variable QP with the same rows as
/// the controller's, a fresh Clarabel solver built (default settings, presolve on, the
/// controller's tolerances) and solved at every step.
pub struct NaiveQp {
    pub hessian: DMatrix<f64>,
    pub f_map: DMatrix<f64>,
    /// The controller's amplitude limits (u_min, u_max, all_moves; the rest unused).
    pub limits: Limits,
    pub mu_pred: DMatrix<f64>,
}

impl NaiveController {
    pub fn from(c: &Controller) -> Self {
        let (n, _) = c.dims();
        let qp = c.constraints().map(|_| {
            let lim = &c.config().limits;
            let mu_pred = c.internal_model().disturbance_prediction(c.config().nc);
            NaiveQp {
                hessian: c.mpc().hessian.clone(),
                f_map: c.mpc().phi_t_q_fx.clone(),
                limits: lim.clone(),
                mu_pred,
            }
        });
        Self {
            ao: c.ao().clone(),
            bo: c.bo().clone(),
            co: c.co().clone(),
            kob: c.kob().clone(),
            k: c.mpc_gain().clone(),
            cd: c.internal_model().cd.clone(),
            n,
            z: DVector::from_column_slice(c.z_hat()),
            u: DVector::from_column_slice(c.u()),
            u_prev: DVector::from_column_slice(c.u_prev()),
            qp,
        }
    }

    pub fn restore(&mut self, s: &ControllerState) {
        self.z = DVector::from_column_slice(s.z_hat());
        self.u = DVector::from_column_slice(s.u());
        self.u_prev = DVector::from_column_slice(s.u_prev());
    }

    pub fn step(&mut self, y: &[f64], r: &[f64]) {
        let n = self.n;
        let nd = self.z.len() - n;
        let e = DVector::from_column_slice(y) - DVector::from_column_slice(r) - &self.co * &self.z;
        let z = &self.ao * &self.z + &self.bo * &self.u + &self.kob * e;
        let mu = &self.cd * z.rows(n, nd);
        let xm = z.rows(0, n);
        let u_tilde = match &self.qp {
            None => -(&self.k * xm),
            Some(qp) => qp.solve(&xm.into_owned(), &z.rows(n, nd).into_owned(), &mu),
        };
        self.u_prev = std::mem::replace(&mut self.u, u_tilde - mu);
        self.z = z;
    }
}

impl NaiveQp {
    /// ũ(k) from a freshly built and solved full QP.
    fn solve(&self, xm: &DVector<f64>, xi: &DVector<f64>, mu: &DVector<f64>) -> DVector<f64> {
        let m = mu.len();
        let npar = self.hessian.nrows();
        let mu_all = &self.mu_pred * xi;
        let moves = if self.limits.all_moves { npar / m } else { 1 };
        let mut a_rows: Vec<(usize, f64)> = Vec::new();
        let mut b = Vec::new();
        for i in 0..moves {
            for ch in 0..m {
                let k = i * m + ch;
                if let Some(&hi) = self.limits.u_max.get(ch) {
                    a_rows.push((k, 1.0));
                    b.push(hi + mu_all[k]);
                }
                if let Some(&lo) = self.limits.u_min.get(ch) {
                    a_rows.push((k, -1.0));
                    b.push(-(lo + mu_all[k]));
                }
            }
        }
        let mut a = DMatrix::zeros(a_rows.len(), npar);
        for (r, &(k, v)) in a_rows.iter().enumerate() {
            a[(r, k)] = v;
        }
        let q = &self.f_map * xm;
        let p = prc::constraints::dense_csc(&self.hessian.upper_triangle());
        let a = prc::constraints::dense_csc(&a);
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-10)
            .tol_gap_rel(1e-10)
            .tol_feas(1e-10)
            .build()
            .expect("settings");
        let mut solver = DefaultSolver::new(
            &p,
            q.as_slice(),
            &a,
            &b,
            &[NonnegativeConeT(b.len())],
            settings,
        )
        .expect("QP");
        solver.solve();
        DVector::from_column_slice(&solver.solution.x[..m])
    }
}

/// A dense but preallocated eq. 19 step (206×206 Ao for the robust configuration): the
/// baseline of the structured robust-mode update.
pub struct DenseController {
    pub inner: NaiveController,
    z_next: DVector<f64>,
    e: DVector<f64>,
    mu: DVector<f64>,
    ut: DVector<f64>,
}

impl DenseController {
    pub fn from(c: &Controller) -> Self {
        let inner = NaiveController::from(c);
        let (nz, m) = (inner.z.len(), inner.u.len());
        Self {
            inner,
            z_next: DVector::zeros(nz),
            e: DVector::zeros(m),
            mu: DVector::zeros(m),
            ut: DVector::zeros(m),
        }
    }

    pub fn step(&mut self, y: &[f64], r: &[f64]) {
        let s = &mut self.inner;
        let n = s.n;
        let nd = s.z.len() - n;
        for i in 0..self.e.len() {
            self.e[i] = y[i] - r[i];
        }
        self.e.gemv(-1.0, &s.co, &s.z, 1.0);
        self.z_next.gemv(1.0, &s.ao, &s.z, 0.0);
        self.z_next.gemv(1.0, &s.bo, &s.u, 1.0);
        self.z_next.gemv(1.0, &s.kob, &self.e, 1.0);
        std::mem::swap(&mut s.z, &mut self.z_next);
        self.mu.gemv(1.0, &s.cd, &s.z.rows(n, nd), 0.0);
        self.ut.gemv(-1.0, &s.k, &s.z.rows(0, n), 0.0);
        s.u_prev.copy_from(&s.u);
        s.u.copy_from(&self.ut);
        s.u -= &self.mu;
    }
}
