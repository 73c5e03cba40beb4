//! A design model that carries a known input delay of d samples.
//!
//! The paper's design model (eq. 1–2) has the input act in the next sample. A plant with an
//! input dead time of d·Ts (the ArmPlant FMU's `dead_time`) sampled exactly is
//! xm(k+1) = Am xm(k) + Bm u(k−d): the d inputs still in transit are part of its state. The
//! delayed design model makes them states:
//!
//!   xm'(k) = [xm(k); w1(k); …; wd(k)],  wi(k) = u(k−i),
//!   xm(k+1) = Am xm(k) + Bm wd(k),  w1(k+1) = u(k),  wi(k+1) = w(i−1)(k),
//!
//! i.e. Am' = [[Am, 0, …, 0, Bm], [0, 0, …, 0], [0, I, 0, …], …, [0, …, I, 0]],
//! Bm' = [0; I; 0; …; 0], Cm' = [Cm, 0]. The rest of the design (internal model, augmented
//! model of eq. 5, observer of eq. 19, MPC of eqs. 14–18) is built on (Am', Bm', Cm')
//! unchanged. In the augmented model the disturbance µ enters with u (eq. 5: Ao carries
//! Bm'·Cd), so the chain holds ũ = u + µ (eq. 14) and is estimated by the observer like the
//! plant states.
#![warn(missing_docs)]

use nalgebra::DMatrix;

/// (Am', Bm', Cm') of the model with `d` samples of input delay (module docs), states
/// ordered [xm; w1; …; wd]. `d = 0` returns copies of the inputs.
pub fn with_input_delay(
    am: &DMatrix<f64>,
    bm: &DMatrix<f64>,
    cm: &DMatrix<f64>,
    d: usize,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let (n, m, p) = (am.nrows(), bm.ncols(), cm.nrows());
    if d == 0 {
        return (am.clone(), bm.clone(), cm.clone());
    }
    let nx = n + d * m;
    let mut a = DMatrix::zeros(nx, nx);
    a.view_mut((0, 0), (n, n)).copy_from(am);
    // xm(k+1) gets Bm·wd(k).
    a.view_mut((0, n + (d - 1) * m), (n, m)).copy_from(bm);
    // wi(k+1) = w(i−1)(k), i = 2..d.
    for i in 1..d {
        for j in 0..m {
            a[(n + i * m + j, n + (i - 1) * m + j)] = 1.0;
        }
    }
    let mut b = DMatrix::zeros(nx, m);
    for j in 0..m {
        b[(n + j, j)] = 1.0;
    }
    let mut c = DMatrix::zeros(p, nx);
    c.view_mut((0, 0), (p, n)).copy_from(cm);
    (a, b, c)
}

/// The at-rest state of the delayed model for the constant input `u`: the plant part
/// `x_rest` and every chain element equal to `u`.
pub fn delayed_rest_state(x_rest: &[f64], u: &[f64], d: usize) -> Vec<f64> {
    let mut x = Vec::with_capacity(x_rest.len() + d * u.len());
    x.extend_from_slice(x_rest);
    for _ in 0..d {
        x.extend_from_slice(u);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    #[test]
    fn delayed_model_is_the_model_with_a_shifted_input() {
        let am = DMatrix::from_row_slice(2, 2, &[0.9, 0.2, -0.1, 0.7]);
        let bm = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.5, 2.0]);
        let cm = DMatrix::from_row_slice(2, 2, &[1.0, 0.3, 0.0, 1.0]);
        let u = |k: usize| DVector::from_vec(vec![(k as f64 * 0.7).sin(), (k % 3) as f64]);
        for d in [0usize, 1, 3] {
            let (a, b, c) = with_input_delay(&am, &bm, &cm, d);
            assert_eq!(a.nrows(), 2 + 2 * d);
            let mut x = DVector::zeros(2);
            let mut xd = DVector::zeros(2 + 2 * d);
            for k in 0..20 {
                let y = &cm * &x;
                let yd = &c * &xd;
                assert!((y - yd).norm() <= 1e-12, "d = {d}, k = {k}");
                // The undelayed model driven by u(k − d) (zero before the start).
                let ud = if k >= d { u(k - d) } else { DVector::zeros(2) };
                x = &am * &x + &bm * ud;
                xd = &a * &xd + &b * u(k);
            }
        }
    }

    #[test]
    fn rest_state_fills_the_chain() {
        assert_eq!(
            delayed_rest_state(&[1.0, 2.0], &[3.0, 4.0], 2),
            [1.0, 2.0, 3.0, 4.0, 3.0, 4.0]
        );
    }
}
