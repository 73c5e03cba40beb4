//! Frequency responses: the Hessenberg resolvent C (zI − A)⁻¹ B evaluated per frequency,
//! singular values of S and T, the peak search and the plot grid.

use super::C64;
use nalgebra::DMatrix;

/// σ_max and σ_min of S(e^{jω}) and T(e^{jω}) at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SigmaPoint {
    /// ω [rad/sample] (f = ω/(2π Ts) Hz).
    pub omega: f64,
    /// Largest singular value of S.
    pub s_max: f64,
    /// Smallest singular value of S.
    pub s_min: f64,
    /// Largest singular value of T.
    pub t_max: f64,
    /// Smallest singular value of T.
    pub t_min: f64,
}

/// Singular values (σ_max, σ_min) of a 2×2 complex matrix M = [[a, b], [c, d]] in closed
/// form: σ² are the eigenvalues of the Hermitian M Mᴴ = [[p, q], [q̄, s]] with
/// p = |a|² + |b|², s = |c|² + |d|², q = a c̄ + b d̄, i.e.
/// σ_max² = (p + s)/2 + √(((p − s)/2)² + |q|²) (no cancellation under the root), and
/// σ_min = |det M| / σ_max (no cancellation either).
pub fn singular_values_2x2(m: [[C64; 2]; 2]) -> (f64, f64) {
    let [[a, b], [c, d]] = m;
    let p = a.norm_sqr() + b.norm_sqr();
    let s = c.norm_sqr() + d.norm_sqr();
    let q = a * c.conj() + b * d.conj();
    let h = 0.5 * (p - s);
    let s_max = (0.5 * (p + s) + h.hypot(q.norm())).sqrt();
    let det = (a * d - b * c).norm();
    let s_min = if s_max > 0.0 { det / s_max } else { 0.0 };
    (s_max, s_min)
}

/// Singular values (σ_max, σ_min) of a square complex matrix: closed form for 2×2,
/// otherwise nalgebra's SVD.
pub fn singular_values(m: &DMatrix<C64>) -> (f64, f64) {
    if m.shape() == (2, 2) {
        return singular_values_2x2([[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]]);
    }
    let sv = m.clone().singular_values();
    (sv.max(), sv.min())
}

/// Precomputed Hessenberg form for repeated evaluations of C (zI − A)⁻¹ B.
#[derive(Debug, Clone)]
pub struct Resolvent {
    n: usize,
    /// H, row-major.
    h: Vec<f64>,
    /// Qᵀ B, row-major n × m.
    qtb: Vec<f64>,
    /// C Q, p × n.
    cq: DMatrix<f64>,
    m: usize,
}

impl Resolvent {
    /// Reduces A = Q H Qᵀ once (Householder, backward stable).
    pub fn new(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>) -> Self {
        let n = a.nrows();
        let (q, h) = nalgebra::linalg::Hessenberg::new(a.clone()).unpack();
        let qtb_m = q.transpose() * b;
        let m = b.ncols();
        let mut hv = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                hv[i * n + j] = h[(i, j)];
            }
        }
        let mut qtb = vec![0.0; n * m];
        for i in 0..n {
            for j in 0..m {
                qtb[i * m + j] = qtb_m[(i, j)];
            }
        }
        Self {
            n,
            h: hv,
            qtb,
            cq: c * q,
            m,
        }
    }

    /// C (zI − A)⁻¹ B at z = e^{jω}: Gaussian elimination with partial pivoting on the
    /// upper Hessenberg zI − H (pivoting between adjacent rows only), O(n²) per call.
    /// Returns `None` if zI − H is exactly singular (z an eigenvalue).
    pub fn eval(&self, omega: f64) -> Option<DMatrix<C64>> {
        let (n, m) = (self.n, self.m);
        let z = C64::from_polar(1.0, omega);
        let mut w: Vec<C64> = self.h.iter().map(|&x| C64::new(-x, 0.0)).collect();
        for i in 0..n {
            w[i * n + i] += z;
        }
        let mut x: Vec<C64> = self.qtb.iter().map(|&v| C64::new(v, 0.0)).collect();
        for k in 0..n.saturating_sub(1) {
            let (r0, r1) = (k * n, (k + 1) * n);
            if w[r1 + k].norm_sqr() > w[r0 + k].norm_sqr() {
                for j in k..n {
                    w.swap(r0 + j, r1 + j);
                }
                for j in 0..m {
                    x.swap(k * m + j, (k + 1) * m + j);
                }
            }
            let piv = w[r0 + k];
            if piv == C64::new(0.0, 0.0) {
                continue;
            }
            let l = w[r1 + k] / piv;
            if l != C64::new(0.0, 0.0) {
                w[r1 + k] = C64::new(0.0, 0.0);
                for j in k + 1..n {
                    let v = w[r0 + j];
                    w[r1 + j] -= l * v;
                }
                for j in 0..m {
                    let v = x[k * m + j];
                    x[(k + 1) * m + j] -= l * v;
                }
            }
        }
        for k in (0..n).rev() {
            let piv = w[k * n + k];
            if piv == C64::new(0.0, 0.0) {
                return None;
            }
            for j in 0..m {
                let mut acc = x[k * m + j];
                for i in k + 1..n {
                    acc -= w[k * n + i] * x[i * m + j];
                }
                x[k * m + j] = acc / piv;
            }
        }
        let p = self.cq.nrows();
        let mut g = DMatrix::from_element(p, m, C64::new(0.0, 0.0));
        for r in 0..p {
            for i in 0..n {
                let cqi = self.cq[(r, i)];
                if cqi != 0.0 {
                    for j in 0..m {
                        g[(r, j)] += x[i * m + j] * cqi;
                    }
                }
            }
        }
        Some(g)
    }
}

pub(super) fn sigma_at(r: &Resolvent, omega: f64) -> SigmaPoint {
    match r.eval(omega) {
        Some(g) => {
            let mut s = g.clone();
            for i in 0..s.nrows().min(s.ncols()) {
                s[(i, i)] += C64::new(1.0, 0.0);
            }
            let (s_max, s_min) = singular_values(&s);
            let (t_max, t_min) = singular_values(&g);
            SigmaPoint {
                omega,
                s_max,
                s_min,
                t_max,
                t_min,
            }
        }
        None => SigmaPoint {
            omega,
            s_max: f64::INFINITY,
            s_min: f64::INFINITY,
            t_max: f64::INFINITY,
            t_min: f64::INFINITY,
        },
    }
}

/// Golden-section search for the maximum of `f` on [lo, hi].
pub(super) fn golden_max(
    f: &dyn Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    iterations: usize,
) -> (f64, f64) {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (lo, hi);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..iterations {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    if fc > fd { (c, fc) } else { (d, fd) }
}

/// Frequencies [Hz] for a plot of S and T on a log axis: `per_decade` log-spaced points
/// from two decades below the fundamental 1/period up to the Nyquist frequency 1/(2 Ts),
/// plus each harmonic k/period (k = 1..=harmonics) exactly and points at
/// f_k·(1 ± 10⁻ʲ), j = 1..=6, so that the notches of S are resolved.
pub fn frequency_grid(ts: f64, period: f64, harmonics: usize, per_decade: usize) -> Vec<f64> {
    let f0 = 1.0 / period;
    let nyq = 0.5 / ts;
    let lo = f0 / 100.0;
    let decades = (nyq / lo).log10();
    let n = (decades * per_decade as f64).ceil() as usize;
    let mut f: Vec<f64> = (0..n)
        .map(|i| lo * 10f64.powf(decades * i as f64 / n as f64))
        .collect();
    f.push(nyq);
    for k in 1..=harmonics {
        let fk = k as f64 / period;
        if fk >= nyq {
            break;
        }
        f.push(fk);
        for j in 1..=6 {
            let d = 10f64.powi(-j);
            f.push(fk * (1.0 - d));
            if fk * (1.0 + d) < nyq {
                f.push(fk * (1.0 + d));
            }
        }
    }
    f.retain(|&x| x > 0.0 && x <= nyq);
    f.sort_by(f64::total_cmp);
    f.dedup_by(|a, b| (*a - *b).abs() <= 1e-14 * b.abs());
    f
}
