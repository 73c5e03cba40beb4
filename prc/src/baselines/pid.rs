//! The decoupled PID with model-inversion feedforward ([`Pid`], module docs of
//! [`crate::baselines`]).

use nalgebra::{DMatrix, DVector};

use super::{Baseline, dc_gain, inverse_feedforward};
use crate::analysis::C64;
use crate::closed_loop::DiscretePlant;

/// Gains of [`Pid`] (per sample: ki multiplies the running sum, kd the first difference).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain per sample.
    pub ki: f64,
    /// Derivative gain per sample.
    pub kd: f64,
}

/// Decoupled PID with model-inversion feedforward (module docs).
#[derive(Clone, Debug)]
pub struct Pid {
    k0: DMatrix<f64>,
    gains: PidGains,
    /// u_ff over one period, u_ff[k mod N].
    uff: Vec<DVector<f64>>,
    sum: DVector<f64>,
    e_prev: DVector<f64>,
    k: usize,
    u: Vec<f64>,
    /// Fed back through the feedback path only (without u_ff).
    u_fb: DVector<f64>,
}

impl Pid {
    /// The PID for the design model (Am, Bm, Cm) and one period of the reference `r`
    /// (feedforward over `ff_harmonics` harmonics; 0 for none). Starts at rest at r(0):
    /// u(0) = u_ff(0) + (Gm(1)⁻¹ r(0) − u_ff(0)) held by the integrator.
    pub fn new(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
        gains: PidGains,
        r: &[Vec<f64>],
        ff_harmonics: usize,
    ) -> Option<Self> {
        let g1 = dc_gain(a, b, c)?;
        let k0 = g1.clone().try_inverse()?;
        let m = b.ncols();
        let uff = if ff_harmonics > 0 {
            inverse_feedforward(a, b, c, r, ff_harmonics)?
        } else {
            vec![DVector::zeros(m); r.len()]
        };
        let u_rest = &k0 * DVector::from_column_slice(&r[0]);
        let u_fb = &u_rest - &uff[0];
        let sum = if gains.ki != 0.0 {
            k0.clone().try_inverse()? * &u_fb / gains.ki
        } else {
            DVector::zeros(m)
        };
        Some(Self {
            k0,
            gains,
            uff,
            sum,
            e_prev: DVector::zeros(m),
            k: 0,
            u: u_rest.as_slice().to_vec(),
            u_fb: if gains.ki != 0.0 {
                u_fb
            } else {
                DVector::zeros(m)
            },
        })
    }

    /// The gains.
    pub fn gains(&self) -> PidGains {
        self.gains
    }

    /// K0 = Gm(1)⁻¹.
    pub fn k0(&self) -> &DMatrix<f64> {
        &self.k0
    }

    /// The feedback part of u(k).
    pub fn feedback(&self) -> &DVector<f64> {
        &self.u_fb
    }

    /// The closed-loop state matrix with `plant` for r = 0, state [xp; u(k); Σe; e(k−1)]
    /// (2 inputs of the feedback path and 2×2 controller states per channel).
    pub fn closed_loop(&self, plant: &DiscretePlant) -> DMatrix<f64> {
        let (n, m) = (plant.a.nrows(), plant.b.ncols());
        let g = DMatrix::from_diagonal(&DVector::from_column_slice(&plant.gain));
        let bg = &plant.b * g;
        let PidGains { kp, ki, kd } = self.gains;
        let nx = n + 3 * m;
        let mut acl = DMatrix::zeros(nx, nx);
        // e(k) = −C x(k) for r = 0.
        let ce = -&plant.c;
        acl.view_mut((0, 0), (n, n)).copy_from(&plant.a);
        acl.view_mut((0, n), (n, m)).copy_from(&bg);
        // Σ(k+1) = Σ(k) + e(k)
        acl.view_mut((n + m, 0), (m, n)).copy_from(&ce);
        for j in 0..m {
            acl[(n + m + j, n + m + j)] = 1.0;
        }
        // e_prev(k+1) = e(k)
        acl.view_mut((n + 2 * m, 0), (m, n)).copy_from(&ce);
        // u(k+1) = K0 (kp e + ki Σ(k+1) + kd (e − e_prev)) = K0((kp + ki + kd) e + ki Σ − kd e_prev)
        let ux = &self.k0 * &ce * (kp + ki + kd);
        acl.view_mut((n, 0), (m, n)).copy_from(&ux);
        acl.view_mut((n, n + m), (m, m)).copy_from(&(&self.k0 * ki));
        acl.view_mut((n, n + 2 * m), (m, m))
            .copy_from(&(&self.k0 * (-kd)));
        acl
    }

    /// C(z) of the feedback path u = C(z) e (including the computational delay z⁻¹):
    /// z⁻¹ K0 (kp + ki z/(z − 1) + kd (1 − z⁻¹)).
    pub fn controller_response(&self, omega: f64) -> DMatrix<C64> {
        let z = C64::from_polar(1.0, omega);
        let one = C64::new(1.0, 0.0);
        let PidGains { kp, ki, kd } = self.gains;
        let s = (C64::new(kp, 0.0) + z / (z - one) * ki + (one - one / z) * kd) / z;
        self.k0.map(|x| C64::new(x, 0.0) * s)
    }
}

impl Baseline for Pid {
    fn u(&self) -> &[f64] {
        &self.u
    }

    fn step(&mut self, y: &[f64], r: &[f64]) {
        let e = DVector::from_column_slice(r) - DVector::from_column_slice(y);
        let PidGains { kp, ki, kd } = self.gains;
        self.sum += &e;
        self.u_fb = &self.k0 * (&e * kp + &self.sum * ki + (&e - &self.e_prev) * kd);
        self.e_prev = e;
        self.k += 1;
        let n = self.uff.len();
        let u = &self.uff[self.k % n] + &self.u_fb;
        self.u.copy_from_slice(u.as_slice());
    }
}
