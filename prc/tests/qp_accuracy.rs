//! Accuracy of the constrained first move that the controller applies (the performance target: the
//! Clarabel settings are tuned for speed, see `constraints.rs`; this bounds what that
//! costs). On the arm with amplitude limits at 80 % of the unconstrained peaks, every
//! solved first move is compared with the exact optimum of the same QP, found here by
//! enumerating the 3^m active sets of the first-move box and solving each face exactly.

mod common;

use nalgebra::{DMatrix, DVector};
use prc::constraints::{ConstrainedMpc, Limits, QpStatus};
use prc::controller::{Controller, ControllerConfig};

/// Bound on |ũ(k) − ũ*(k)| per solved step (measured: 4.0e-8 on this loop; 3.9e-8 with
/// Clarabel's default refinement and step fraction, 5e-11 with tolerances of 1e-13).
const TOL: f64 = 1e-7;

/// Exact minimizer of ½UᵀHU + fᵀU with lo ≤ U[..m] ≤ hi: the best feasible
/// stationary point over all faces of the box.
fn exact_box_qp(h: &DMatrix<f64>, f: &DVector<f64>, lo: &[f64], hi: &[f64]) -> DVector<f64> {
    let n = h.nrows();
    let m = lo.len();
    let mut best: Option<(f64, DVector<f64>)> = None;
    for code in 0..3usize.pow(m as u32) {
        // Per channel: 0 free, 1 at lo, 2 at hi.
        let mut fixed = vec![None; n];
        let mut c = code;
        let mut skip = false;
        for ch in 0..m {
            fixed[ch] = match c % 3 {
                0 => None,
                1 => Some(lo[ch]),
                _ => Some(hi[ch]),
            };
            if fixed[ch].is_some_and(|v: f64| !v.is_finite()) {
                skip = true;
            }
            c /= 3;
        }
        if skip {
            continue;
        }
        let free: Vec<usize> = (0..n).filter(|&i| fixed[i].is_none()).collect();
        let mut x = DVector::from_iterator(n, fixed.iter().map(|v| v.unwrap_or(0.0)));
        let hff = DMatrix::from_fn(free.len(), free.len(), |a, b| h[(free[a], free[b])]);
        let rhs = DVector::from_iterator(
            free.len(),
            free.iter()
                .map(|&i| -(f[i] + (0..n).map(|j| h[(i, j)] * x[j]).sum::<f64>())),
        );
        let xf = hff.cholesky().expect("H positive definite").solve(&rhs);
        for (a, &i) in free.iter().enumerate() {
            x[i] = xf[a];
        }
        if (0..m).any(|ch| x[ch] < lo[ch] - 1e-13 || x[ch] > hi[ch] + 1e-13) {
            continue;
        }
        let obj = 0.5 * x.dot(&(h * &x)) + f.dot(&x);
        if best.as_ref().is_none_or(|(b, _)| obj < *b) {
            best = Some((obj, x));
        }
    }
    best.expect("a feasible face").1
}

#[test]
fn condensed_first_move_is_the_exact_optimum_to_tol() {
    let arm = common::arm(0.05);
    let r = |k: u64| common::pick_and_place(k);
    // Peaks of u over 3 periods of the unconstrained Table 1 loop.
    let plant =
        prc::closed_loop::DiscretePlant::new(arm.am.clone(), arm.bm.clone(), arm.cm.clone());
    let x0 = plant.at_rest_state(&r(0)).unwrap();
    let design = |limits: Limits| {
        let cfg = ControllerConfig {
            limits,
            ..ControllerConfig::default()
        };
        Controller::design_with_blocks(cfg, &arm.am, &arm.bm, &arm.cm, Some(&arm.blocks), &r(0))
            .unwrap()
    };
    let mut c = design(Limits::none());
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut x = x0.clone();
    for k in 0..1200 {
        let y = &plant.c * &x;
        let u = DVector::from_column_slice(c.u());
        for i in 0..2 {
            lo[i] = lo[i].min(u[i]);
            hi[i] = hi[i].max(u[i]);
        }
        c.step(y.as_slice(), &r(k)).unwrap();
        x = &plant.a * &x + &plant.b * u;
    }
    let limits = Limits {
        u_min: lo.iter().map(|v| 0.8 * v).collect(),
        u_max: hi.iter().map(|v| 0.8 * v).collect(),
        ..Limits::none()
    };
    let mut c = design(limits.clone());
    let mut qp = ConstrainedMpc::new(c.mpc(), c.internal_model(), &limits)
        .unwrap()
        .unwrap();
    let (n, _) = c.dims();
    let mut x = x0;
    let (mut solved, mut worst) = (0, 0.0f64);
    for k in 0..800 {
        let y = &plant.c * &x;
        let u = DVector::from_column_slice(c.u());
        let res = c.step(y.as_slice(), &r(k)).unwrap();
        x = &plant.a * &x + &plant.b * u;
        if res.qp_status != QpStatus::Solved {
            continue;
        }
        solved += 1;
        // The same move from the controller's state, then the exact optimum.
        let z = c.z_hat();
        let mut out = [0.0; 2];
        let rep = qp.first_move(&z[..n], &z[n..], c.u_prev(), &[], &mut out);
        assert_eq!(rep.status, QpStatus::Solved);
        let mu = c.mu();
        assert_eq!([out[0] - mu[0], out[1] - mu[1]], [c.u()[0], c.u()[1]]);
        let (blo, bhi) = qp.first_move_box();
        let f = &c.mpc().phi_t_q_fx * DVector::from_column_slice(&z[..n]);
        let exact = exact_box_qp(&c.mpc().hessian, &f, blo, bhi);
        for ch in 0..2 {
            worst = worst.max((out[ch] - exact[ch]).abs());
        }
    }
    eprintln!("{solved} solved first moves, worst |u - u*| = {worst:.2e}");
    assert!(solved > 200, "{solved}");
    assert!(worst <= TOL, "worst |u - u*| = {worst:e}");
}
