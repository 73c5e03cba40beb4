//! The periodic start (`start_periodic`): the observer state ẑ(0) and u(−1) on the
//! periodic steady state of the design model's closed loop for the reference.
//!
//! # The loop
//! The design model (Am', Bm', Cm') (with the delay chain of `design_delay`, if any) as the
//! plant, xp(k+1) = Am' xp + Bm' u, y = Cm' xp, and the controller as it is stepped: the
//! predictor observer of eq. 19 with the unconstrained move u = ũ − µ̂ = −Kz ẑ,
//! Kz = [K, Cd] (eq. 18). With zp = [xp; 0] (the plant as a state of the augmented model of
//! eq. 5, without disturbance) the estimation error e = zp − ẑ and xp evolve by
//!
//!   e(k+1)  = F e(k) + Kob r(k),           F = Ao − Kob Co,
//!   xp(k+1) = G xp(k) + Bm' Kz e(k),       G = Am' − Bm' K,
//!
//! a block-triangular loop (the separation principle). Its periodic steady state for an
//! N-periodic r is found block by block with the lifted one-period map of
//! [`crate::periodic`]: e(0) from (I − F^N) e(0) = w_e, then xp(0) from
//! (I − G^N) xp(0) = w_x, where w_e and w_x are the states after one period from zero.
//! Both w's come from running the controller's own step (the structured eq. 19 update the
//! FMU runs) against the design model for one period, so the start is consistent with how
//! the controller is stepped; a third period from the computed state checks that the loop
//! returns to it (residual).
//!
//! # What the start sets
//! The true plant starts at rest at r(0), not on the periodic orbit; the periodic plant
//! state xp(0) at the start of a period differs from rest by what is left of the previous
//! period's return move (small: the reference dwells at the pick posture for 2 s around
//! t = 0). The start keeps the periodic estimation error and uses the known plant start:
//!
//!   ẑ(0) = [x_rest; 0] − e(0),   u(−1) = u(N−1) of the periodic orbit,
//!
//! with x_rest the design model's state at rest at r(0) (the at-rest start's u* in the
//! delay chain). Then the estimation error is on its periodic orbit from the first sample
//! and the plant's offset from the orbit, xp(0) − x_rest, decays with the fast MPC loop G
//! instead of exciting the slow observer error modes of F, as starting from the periodic
//! ẑ(0) = [xp(0); 0] − e(0) itself would do.
//!
//! With limits, the moves are those of the unconstrained loop (the QP only acts when a
//! limit binds; the start assumes it does not).

use super::{Controller, ControllerConfig, DesignError};
use crate::closed_loop::spectral_radius;
use crate::periodic::{matrix_power, solve_lifted};
use nalgebra::{DMatrix, DVector};

/// Largest accepted relative residual ‖X(N) − X(0)‖∞ / max(‖X(0)‖∞, 1) of the loop run for
/// one period from the computed periodic state.
pub const MAX_PERIODIC_RESIDUAL: f64 = 1e-6;

/// Figures of the periodic start.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicStart {
    /// ρ(Am' − Bm' K), the nominal MPC loop (< 1 is required).
    pub spectral_radius: f64,
    /// Reciprocal condition number (1-norm) of I − F^N, F = Ao − Kob Co.
    pub rcond_observer: f64,
    /// Reciprocal condition number (1-norm) of I − G^N, G = Am' − Bm' K.
    pub rcond_plant: f64,
    /// Relative residual of one period of the loop from the periodic state.
    pub residual: f64,
    /// ‖xp(0) − x_rest‖∞: how far the periodic plant state at the start of a period is
    /// from rest at r(0).
    pub rest_offset: f64,
    /// RMS of y − r over the periodic orbit of the nominal loop, per output.
    pub rms_error: Vec<f64>,
    /// max |y − r| over the periodic orbit, per output.
    pub max_error: Vec<f64>,
}

/// The end of one period of the nominal loop.
struct PeriodEnd {
    xp: DVector<f64>,
    z: DVector<f64>,
    /// u(N−1).
    u_last: DVector<f64>,
    /// y(k) − r(k), k = 0..N, stacked.
    errors: Vec<f64>,
}

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |a, x| a.max(x.abs()))
}

impl Controller {
    /// Designs like [`Controller::design_with_blocks`] for the reference `reference(k, r)`
    /// (writes r(k)); with `start_periodic` the start is then moved onto the periodic
    /// steady state of the design model's loop for r(0), …, r(N−1) (module docs of
    /// `controller::start`; the error names `start_periodic` when it cannot be computed).
    pub fn design_with_reference(
        config: ControllerConfig,
        am: &DMatrix<f64>,
        bm: &DMatrix<f64>,
        cm: &DMatrix<f64>,
        blocks: Option<&[(usize, usize)]>,
        reference: &dyn Fn(u64, &mut [f64]),
    ) -> Result<Self, DesignError> {
        let m = bm.ncols();
        let mut r0 = vec![0.0; m];
        reference(0, &mut r0);
        let periodic = config.start_periodic;
        let mut ctrl = Self::design_core(config, am, bm, cm, blocks, &r0)?;
        if periodic {
            let n = ctrl.period_samples;
            let mut r = vec![0.0; n * m];
            for (k, chunk) in r.chunks_exact_mut(m).enumerate() {
                reference(k as u64, chunk);
            }
            if r.iter().any(|v| !v.is_finite()) {
                return Err(DesignError::NonFinite("the reference"));
            }
            ctrl.apply_periodic_start(&r)?;
        }
        Ok(ctrl)
    }

    /// Runs one period of the nominal loop (module docs) from xp(0) = `xp`, ẑ(0) = `z`
    /// with the unconstrained move, exactly as [`Controller::step`] does.
    fn run_nominal_period(
        &mut self,
        design: &(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>),
        xp: DVector<f64>,
        z: &DVector<f64>,
        r: &[f64],
    ) -> PeriodEnd {
        let (a, b, c) = design;
        let m = self.m;
        let n = r.len() / m;
        self.z.copy_from(z);
        self.compute_move();
        let mut xp = xp;
        let mut next = DVector::zeros(xp.len());
        let mut y = DVector::zeros(m);
        let mut u_last = DVector::zeros(m);
        let mut errors = Vec::with_capacity(n * m);
        for (k, rk) in r.chunks_exact(m).enumerate() {
            y.gemv(1.0, c, &xp, 0.0);
            errors.extend(y.iter().zip(rk).map(|(y, r)| y - r));
            if k + 1 == n {
                u_last.copy_from(&self.u);
            }
            next.gemv(1.0, a, &xp, 0.0);
            next.gemv(1.0, b, &self.u, 1.0);
            self.step_unchecked(y.as_slice(), rk);
            std::mem::swap(&mut xp, &mut next);
        }
        PeriodEnd {
            xp,
            z: self.z.clone(),
            u_last,
            errors,
        }
    }

    /// e = [xp; 0] − ẑ.
    fn estimation_error(&self, xp: &DVector<f64>, z: &DVector<f64>) -> DVector<f64> {
        let mut e = -z;
        let mut top = e.rows_mut(0, self.n);
        top += xp;
        e
    }

    /// Moves the start onto the periodic orbit of the nominal loop for the reference
    /// `r` = r(0), …, r(N−1) stacked (N·m values; module docs). Requires sample 0 and the
    /// at-rest design (u*).
    fn apply_periodic_start(&mut self, r: &[f64]) -> Result<(), DesignError> {
        let fail = |what: String| DesignError::Periodic(what);
        let m = self.m;
        let big_n = self.period_samples;
        if r.len() != big_n * m || self.sample != 0 {
            return Err(DesignError::Dimensions(format!(
                "periodic start: {} reference values for N = {big_n} samples of {m} outputs at sample {}",
                r.len(),
                self.sample
            )));
        }
        let design = {
            let (a, b, c) = self.design_model();
            (a.clone(), b.clone(), c.clone())
        };
        // G = Am' − Bm' K must be stable: otherwise the periodic orbit repels.
        let g = &design.0 - &design.1 * &self.mpc.gain;
        let rho = spectral_radius(&g)
            .ok_or_else(|| fail("the eigenvalues of Am - Bm*K did not converge".into()))?;
        if rho.is_nan() || rho >= 1.0 {
            return Err(fail(format!(
                "the MPC's nominal loop Am - Bm*K is not asymptotically stable (spectral radius {rho:.6}), so the loop has no periodic steady state to start on"
            )));
        }
        let f = &self.aug.ao - &self.obs.kob * &self.aug.co;
        let phi_f = matrix_power(&f, big_n);
        let phi_g = matrix_power(&g, big_n);

        // The passes run the controller's own step without limits (module docs).
        let constrained = self.constrained.take();
        let result = self.periodic_passes(&design, &phi_f, &phi_g, r);
        self.constrained = constrained;
        let (z0, u_prev, mut figures) = result?;
        figures.spectral_radius = rho;
        self.z.copy_from(&z0);
        self.u_prev.copy_from(&u_prev);
        self.sample = 0;
        let r0 = r[..m].to_vec();
        self.fill_preview_hold(&r0);
        self.compute_move();
        self.periodic = Some(figures);
        Ok(())
    }

    /// The three periods of the module docs; returns ẑ(0), u(−1) and the figures.
    fn periodic_passes(
        &mut self,
        design: &(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>),
        phi_f: &DMatrix<f64>,
        phi_g: &DMatrix<f64>,
        r: &[f64],
    ) -> Result<(DVector<f64>, DVector<f64>, PeriodicStart), DesignError> {
        let fail = |what: String| DesignError::Periodic(what);
        let (n, m, np) = (self.n, self.m, self.n_plant);
        let nz = self.z.len();
        // Pass 1: from all zero, the estimation error after one period is w_e.
        let end = self.run_nominal_period(design, DVector::zeros(n), &DVector::zeros(nz), r);
        let w_e = self.estimation_error(&end.xp, &end.z);
        let e0 = solve_lifted(phi_f, &w_e)
            .map_err(|e| fail(format!("observer error loop Ao - Kob*Co: {e}")))?;
        // Pass 2: xp(0) = 0 with e(0) on its orbit (ẑ(0) = −e(0)): xp(N) is w_x.
        let end = self.run_nominal_period(design, DVector::zeros(n), &-&e0.x, r);
        let x0 =
            solve_lifted(phi_g, &end.xp).map_err(|e| fail(format!("MPC loop Am - Bm*K: {e}")))?;
        // Pass 3: on the orbit, X(N) must return to X(0).
        let z_orbit = -&e0.x + {
            let mut zp = DVector::zeros(nz);
            zp.rows_mut(0, n).copy_from(&x0.x);
            zp
        };
        let end = self.run_nominal_period(design, x0.x.clone(), &z_orbit, r);
        let scale = max_abs(x0.x.iter().chain(z_orbit.iter()).copied()).max(1.0);
        let residual = max_abs(
            (&end.xp - &x0.x)
                .iter()
                .chain((&end.z - &z_orbit).iter())
                .copied(),
        ) / scale;
        if residual.is_nan() || residual > MAX_PERIODIC_RESIDUAL {
            return Err(fail(format!(
                "one period of the loop from the computed periodic state does not return to it (relative residual {residual:.1e} > {MAX_PERIODIC_RESIDUAL:.0e})"
            )));
        }
        // The design model at rest at r(0): Am x + Bm u* = x in the plant part, u* in the chain.
        let x_rest_plant = (DMatrix::<f64>::identity(np, np) - &self.am)
            .lu()
            .solve(&(&self.bm * DVector::from_column_slice(&self.u_star)))
            .ok_or(DesignError::SingularDcGain)?;
        let x_rest = DVector::from_vec(crate::delay::delayed_rest_state(
            x_rest_plant.as_slice(),
            &self.u_star,
            self.delay,
        ));
        let rest_offset = max_abs((&x0.x - &x_rest).iter().copied());
        let mut z0 = -&e0.x;
        {
            let mut top = z0.rows_mut(0, n);
            top += &x_rest;
        }
        let len = r.len() / m;
        let rms_error = (0..m)
            .map(|i| {
                (end.errors
                    .iter()
                    .skip(i)
                    .step_by(m)
                    .map(|e| e * e)
                    .sum::<f64>()
                    / len as f64)
                    .sqrt()
            })
            .collect();
        let max_error = (0..m)
            .map(|i| max_abs(end.errors.iter().skip(i).step_by(m).copied()))
            .collect();
        let figures = PeriodicStart {
            spectral_radius: f64::NAN,
            rcond_observer: e0.rcond,
            rcond_plant: x0.rcond,
            residual,
            rest_offset,
            rms_error,
            max_error,
        };
        Ok((z0, end.u_last, figures))
    }
}
