//! Closed-loop analysis and simulation on the Rust side (no FMI).
//!
//! Plant xp(k+1) = Ap xp(k) + Bp (diag(gain) u(k) + d(k)), y = Cp xp; controller = the
//! predictor observer (eq. 19) with the unconstrained move u = ũ − µ̂ = −[K, Cd] ẑ. With
//! r = 0, d = 0 the loop state [xp; ẑ] evolves by
//!   [[Ap, −Bp G Kz], [Kob Cp, Ao − Bo Kz − Kob Co]],  Kz = [K, Cd],  G = diag(gain).
//! With plant = model its eigenvalues are those of Am − Bm K and of Ao − Kob Co
//! (separation principle), which the tests use as a cross-check.
#![warn(missing_docs)]

use crate::constraints::QpStatus;
use crate::controller::{Controller, StepError};
use nalgebra::{Complex, DMatrix, DVector, Schur};

/// A discrete plant for closed-loop studies: (Ap, Bp, Cp) and a per-input gain (the
/// plant FMU's `gain1`, `gain2`: v = gain·u + d).
#[derive(Debug, Clone, PartialEq)]
pub struct DiscretePlant {
    /// Ap.
    pub a: DMatrix<f64>,
    /// Bp.
    pub b: DMatrix<f64>,
    /// Cp.
    pub c: DMatrix<f64>,
    /// Input gains (one per input).
    pub gain: Vec<f64>,
}

impl DiscretePlant {
    /// The plant with unit input gains.
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>) -> Self {
        let m = b.ncols();
        Self {
            a,
            b,
            c,
            gain: vec![1.0; m],
        }
    }

    /// The at-rest state for output y0: v* = Gp(1)⁻¹ y0, x = (I − Ap)⁻¹ Bp v*
    /// (TRAJECTORY.md "Initial condition"). `None` if Gp(1) is singular.
    pub fn at_rest_state(&self, y0: &[f64]) -> Option<DVector<f64>> {
        let n = self.a.nrows();
        let x_dc = (DMatrix::<f64>::identity(n, n) - &self.a)
            .lu()
            .solve(&self.b)?;
        let g1 = &self.c * &x_dc;
        let v = g1.lu().solve(&DVector::from_column_slice(y0))?;
        Some(x_dc * v)
    }
}

/// Closed-loop state matrix of plant + observer + unconstrained MPC (module docs), state
/// [xp; ẑ].
pub fn closed_loop_matrix(ctrl: &Controller, plant: &DiscretePlant) -> DMatrix<f64> {
    let np = plant.a.nrows();
    let nz = ctrl.ao().nrows();
    let kz = ctrl.state_feedback();
    let g = DMatrix::from_diagonal(&DVector::from_column_slice(&plant.gain));
    let kob = ctrl.kob();
    let mut acl = DMatrix::zeros(np + nz, np + nz);
    acl.view_mut((0, 0), (np, np)).copy_from(&plant.a);
    acl.view_mut((0, np), (np, nz))
        .copy_from(&(-(&plant.b * g * &kz)));
    acl.view_mut((np, 0), (nz, np)).copy_from(&(kob * &plant.c));
    acl.view_mut((np, np), (nz, nz))
        .copy_from(&(ctrl.ao() - ctrl.bo() * &kz - kob * ctrl.co()));
    acl
}

/// Diagonal similarity scaling by powers of two (Parlett–Reinsch balancing): exact, keeps
/// the eigenvalues, and makes the QR iteration's backward error relative to a matrix with
/// comparable row and column norms.
pub fn balance(a: &DMatrix<f64>) -> DMatrix<f64> {
    let mut b = a.clone();
    let n = b.nrows();
    let mut converged = false;
    let mut sweeps = 0;
    while !converged && sweeps < 100 {
        converged = true;
        sweeps += 1;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += b[(j, i)].abs();
                    r += b[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            while c < r / 2.0 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if c + r < 0.95 * s {
                converged = false;
                for j in 0..n {
                    b[(i, j)] /= f;
                    b[(j, i)] *= f;
                }
            }
        }
    }
    b
}

/// Eigenvalues by balancing + real Schur decomposition; `None` if the QR iteration does
/// not converge.
pub fn eigenvalues(a: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    let n = a.nrows();
    let schur = Schur::try_new(balance(a), f64::EPSILON, 1000 * n.max(10))?;
    Some(schur.complex_eigenvalues().iter().copied().collect())
}

/// Spectral radius max |λ|; `None` if the eigenvalue iteration fails.
pub fn spectral_radius(a: &DMatrix<f64>) -> Option<f64> {
    eigenvalues(a).map(|ev| ev.iter().map(|z| z.norm()).fold(0.0, f64::max))
}

/// A signal generator: writes the value at sample k into the slice.
pub type Signal<'a> = &'a dyn Fn(u64, &mut [f64]);

/// Recorded closed-loop signals, one entry per sample k (before the step at k).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Simulation {
    /// y(k).
    pub y: Vec<Vec<f64>>,
    /// r(k).
    pub r: Vec<Vec<f64>>,
    /// u(k) as applied.
    pub u: Vec<Vec<f64>>,
    /// µ̂(k).
    pub mu: Vec<Vec<f64>>,
    /// Status of u(k).
    pub qp_status: Vec<QpStatus>,
}

impl Simulation {
    /// Tracking error e(k) = y(k) − r(k), channel `ch`.
    pub fn error(&self, ch: usize) -> Vec<f64> {
        self.y
            .iter()
            .zip(&self.r)
            .map(|(y, r)| y[ch] - r[ch])
            .collect()
    }
}

/// Runs `steps` samples of the loop: at each k, y(k) = Cp xp(k), u(k) = the controller's
/// output, then `ctrl.step_with_preview(y(k), r(k), r(k+2..k+1+Np))` and
/// xp(k+1) = Ap xp + Bp (gain·u(k) + d(k)). `reference(k, out)` and `disturbance(k, out)`
/// write r(k), d(k); k counts from the controller's current sample.
pub fn simulate(
    ctrl: &mut Controller,
    plant: &DiscretePlant,
    x0: &DVector<f64>,
    reference: Signal<'_>,
    disturbance: Option<Signal<'_>>,
    steps: usize,
) -> Result<Simulation, StepError> {
    let (_, m) = ctrl.dims();
    let p = plant.c.nrows();
    let np = ctrl.config().np;
    let mut x = x0.clone();
    let mut y = DVector::zeros(p);
    let mut r = vec![0.0; m];
    let mut d = vec![0.0; m];
    let mut v = DVector::zeros(m);
    let mut preview = vec![0.0; np * m];
    let mut sim = Simulation::default();
    for _ in 0..steps {
        let k = ctrl.sample();
        y.gemv(1.0, &plant.c, &x, 0.0);
        reference(k, &mut r);
        let u = ctrl.u().to_vec();
        sim.y.push(y.as_slice().to_vec());
        sim.r.push(r.clone());
        sim.mu.push(ctrl.mu().to_vec());
        sim.qp_status.push(ctrl.qp_status());
        if let Some(dist) = disturbance {
            dist(k, &mut d);
        }
        for i in 0..m {
            v[i] = plant.gain[i] * u[i] + d[i];
        }
        sim.u.push(u);
        for (i, chunk) in preview.chunks_exact_mut(m).enumerate() {
            reference(k + 2 + i as u64, chunk);
        }
        ctrl.step_with_preview(y.as_slice(), &r, &preview)?;
        x = &plant.a * &x + &plant.b * &v;
    }
    Ok(sim)
}
