//! Constrained move (sec. 3.1, eq. 22): limits are respected, the QP agrees with
//! brute-force solutions computed here, condensed = full, infeasibility falls back.

// Channel loops index several arrays at once; iterators would hide the math.
#![allow(clippy::needless_range_loop)]

mod common;

use common::Rng;
use nalgebra::{DMatrix, DVector};
use prc::constraints::{ConstrainedMpc, Limits, QpMode, QpStatus};
use prc::internal_model::{InternalModel, InternalModelForm};
use prc::mpc::{InputBasis, Mpc};

const NP: usize = 20;
const NC: usize = 6;

fn setup() -> (Mpc, InternalModel) {
    let tp = common::random_plant(7, 0.05);
    let mpc = Mpc::new(&tp.am, &tp.bm, &tp.cm, NP, NC, 0.1, InputBasis::Pulse).unwrap();
    let im = InternalModel::new(InternalModelForm::Modal, 2, 400, 2).unwrap();
    (mpc, im)
}

struct Case {
    xm: Vec<f64>,
    xi: Vec<f64>,
    u_prev: Vec<f64>,
}

fn random_case(rng: &mut Rng, n: usize, nd: usize, scale: f64) -> Case {
    Case {
        xm: (0..n).map(|_| scale * rng.next()).collect(),
        xi: (0..nd).map(|_| 0.5 * rng.next()).collect(),
        u_prev: (0..2).map(|_| 2.0 * rng.next()).collect(),
    }
}

fn mu_pred(im: &InternalModel, xi: &[f64], i: usize) -> DVector<f64> {
    &im.cd * im.ad.pow(i as u32) * DVector::from_column_slice(xi)
}

fn unconstrained(mpc: &Mpc, xm: &[f64]) -> DVector<f64> {
    -(&mpc.full_gain * DVector::from_column_slice(xm))
}

fn box_limits() -> Limits {
    Limits {
        u_min: vec![-1.0, -1.5],
        u_max: vec![1.0, 0.8],
        du_max: vec![0.6, 0.4],
        ..Limits::none()
    }
}

/// First-move box in ũ as docs/interface.md states it, amplitude winning on conflict.
fn first_box(lim: &Limits, mu: &DVector<f64>, u_prev: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut lo = vec![0.0; 2];
    let mut hi = vec![0.0; 2];
    for ch in 0..2 {
        let (alo, ahi) = (lim.u_min[ch] + mu[ch], lim.u_max[ch] + mu[ch]);
        let (rlo, rhi) = (
            -lim.du_max[ch] + u_prev[ch] + mu[ch],
            lim.du_max[ch] + u_prev[ch] + mu[ch],
        );
        let (l, h) = (alo.max(rlo), ahi.min(rhi));
        (lo[ch], hi[ch]) = if l <= h {
            (l, h)
        } else if rlo > ahi {
            (ahi, ahi)
        } else {
            (alo, alo)
        };
    }
    (lo, hi)
}

/// Brute force: FISTA (accelerated projected gradient) on the full Nc·m problem with the
/// first-move box, run to its fixed point.
fn projected_gradient(h: &DMatrix<f64>, f: &DVector<f64>, lo: &[f64], hi: &[f64]) -> DVector<f64> {
    let lmax = h.clone().symmetric_eigen().eigenvalues.max();
    let step = 1.0 / lmax;
    let proj = |x: &mut DVector<f64>| {
        for ch in 0..lo.len() {
            x[ch] = x[ch].clamp(lo[ch], hi[ch]);
        }
    };
    let mut x = DVector::zeros(f.len());
    let mut yv = x.clone();
    let mut t: f64 = 1.0;
    for _ in 0..200_000 {
        let mut xn = &yv - (h * &yv + f) * step;
        proj(&mut xn);
        let tn = (1.0 + (1.0 + 4.0 * t * t).sqrt()) / 2.0;
        yv = &xn + (&xn - &x) * ((t - 1.0) / tn);
        let change = (&xn - &x).amax();
        x = xn;
        t = tn;
        if change < 1e-15 {
            break;
        }
    }
    x
}

#[test]
fn equals_unconstrained_when_no_limit_binds() {
    let (mpc, im) = setup();
    let lim = Limits {
        u_min: vec![-1e3, -1e3],
        u_max: vec![1e3, 1e3],
        du_max: vec![1e3, 1e3],
        ..Limits::none()
    };
    let mut c = ConstrainedMpc::new(&mpc, &im, &lim).unwrap().unwrap();
    assert_eq!(c.mode(), QpMode::Condensed);
    let mut rng = Rng(3);
    for _ in 0..50 {
        let case = random_case(&mut rng, mpc.n, im.dim(), 1.0);
        let mut out = [0.0; 2];
        let rep = c.first_move(&case.xm, &case.xi, &case.u_prev, &[], &mut out);
        assert_eq!(rep.status, QpStatus::Unconstrained);
        let u = unconstrained(&mpc, &case.xm);
        assert_eq!(out, [u[0], u[1]], "the skip must return the exact optimum");
    }
    // No active limit at all: no QP is set up.
    let none = Limits {
        u_min: vec![-1e300, f64::NEG_INFINITY],
        u_max: vec![1e300, f64::INFINITY],
        du_max: vec![1e300, 1e301],
        y_min: vec![-1e300; 2],
        y_max: vec![f64::INFINITY; 2],
        all_moves: true,
    };
    assert!(ConstrainedMpc::new(&mpc, &im, &none).unwrap().is_none());
}

#[test]
fn first_move_limits_hold_and_match_brute_force() {
    let (mpc, im) = setup();
    let lim = box_limits();
    let mut cond = ConstrainedMpc::new(&mpc, &im, &lim).unwrap().unwrap();
    let mut full = ConstrainedMpc::with_mode(&mpc, &im, &lim, Some(QpMode::Full))
        .unwrap()
        .unwrap();
    assert_eq!(cond.mode(), QpMode::Condensed);
    assert_eq!(full.mode(), QpMode::Full);
    let mut rng = Rng(11);
    let (mut solved, mut skipped) = (0, 0);
    for trial in 0..150 {
        let scale = if trial % 3 == 0 { 0.3 } else { 6.0 };
        let mut case = random_case(&mut rng, mpc.n, im.dim(), scale);
        let mu = mu_pred(&im, &case.xi, 0);
        if trial % 3 == 0 {
            // Small state and u(k−1) near the unconstrained u: usually no limit binds.
            let u = unconstrained(&mpc, &case.xm);
            for ch in 0..2 {
                case.u_prev[ch] = u[ch] - mu[ch] + 0.1 * rng.next();
            }
        }
        let mut out_c = [0.0; 2];
        let mut out_f = [0.0; 2];
        let rc = cond.first_move(&case.xm, &case.xi, &case.u_prev, &[], &mut out_c);
        let rf = full.first_move(&case.xm, &case.xi, &case.u_prev, &[], &mut out_f);
        assert_ne!(rc.status, QpStatus::Fallback, "{rc:?}");
        assert_eq!(rc.status, rf.status);
        let (lo, hi) = first_box(&lim, &mu, &case.u_prev);
        for ch in 0..2 {
            // Back in u = ũ − µ̂: amplitude always, rate unless it conflicts.
            let u = out_c[ch] - mu[ch];
            assert!(
                u >= lim.u_min[ch] - 1e-7 && u <= lim.u_max[ch] + 1e-7,
                "u = {u}"
            );
            if lo[ch] < hi[ch] {
                assert!((u - case.u_prev[ch]).abs() <= lim.du_max[ch] + 1e-7);
            }
            assert!(out_c[ch] >= lo[ch] && out_c[ch] <= hi[ch]);
            assert!((out_c[ch] - out_f[ch]).abs() < 1e-6, "condensed vs full");
        }
        if rc.status == QpStatus::Solved {
            solved += 1;
            let f = &mpc.phi_t_q_fx * DVector::from_column_slice(&case.xm);
            let x = projected_gradient(&mpc.hessian, &f, &lo, &hi);
            for ch in 0..2 {
                assert!(
                    (out_c[ch] - x[ch]).abs() < 1e-6,
                    "QP {:?} vs projected gradient {:?}",
                    out_c,
                    [x[0], x[1]]
                );
            }
        } else {
            skipped += 1;
            let u = unconstrained(&mpc, &case.xm);
            assert_eq!(out_c, [u[0], u[1]]);
        }
    }
    // The test must exercise both paths.
    assert!(
        solved > 30 && skipped > 5,
        "solved {solved}, skipped {skipped}"
    );
}

#[test]
fn amplitude_wins_over_rate() {
    let (mpc, im) = setup();
    let lim = box_limits();
    let mut c = ConstrainedMpc::new(&mpc, &im, &lim).unwrap().unwrap();
    let xm = vec![0.0; mpc.n];
    let xi = vec![0.0; im.dim()];
    // u(k−1) far above u_max: rate interval [4.4, 5.6] vs amplitude [−1, 1] → u = 1;
    // channel 2 far below: rate [−5.4, −4.6] vs [−1.5, 0.8] → u = −1.5.
    let mut out = [0.0; 2];
    let rep = c.first_move(&xm, &xi, &[5.0, -5.0], &[], &mut out);
    assert_eq!(rep.status, QpStatus::Solved);
    assert!(
        (out[0] - 1.0).abs() < 1e-12 && (out[1] + 1.5).abs() < 1e-12,
        "{out:?}"
    );
}

/// KKT check of a general inequality QP min ½xᵀHx + fᵀx, Ax ≤ b at a candidate x: solve
/// the equality QP on the rows active at x and require its solution to be x (to `tol`),
/// feasible, and to have nonnegative multipliers.
fn kkt_check(
    h: &DMatrix<f64>,
    f: &DVector<f64>,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    x: &DVector<f64>,
    tol: f64,
) {
    let slack = b - a * x;
    assert!(slack.min() > -1e-7, "infeasible candidate: {}", slack.min());
    let active: Vec<usize> = (0..b.len()).filter(|&i| slack[i] < 1e-6).collect();
    let (n, k) = (x.len(), active.len());
    let mut kkt = DMatrix::zeros(n + k, n + k);
    let mut rhs = DVector::zeros(n + k);
    kkt.view_mut((0, 0), (n, n)).copy_from(h);
    for (j, &i) in active.iter().enumerate() {
        for c in 0..n {
            kkt[(c, n + j)] = a[(i, c)];
            kkt[(n + j, c)] = a[(i, c)];
        }
        rhs[n + j] = b[i];
    }
    rhs.rows_mut(0, n).copy_from(&(-f));
    let sol = kkt
        .lu()
        .solve(&rhs)
        .expect("active constraints independent");
    let x_eq = sol.rows(0, n).into_owned();
    let lambda = sol.rows(n, k);
    assert!(
        (&x_eq - x).amax() < tol,
        "x differs from the KKT point by {}",
        (&x_eq - x).amax()
    );
    assert!(
        lambda.iter().all(|&l| l > -1e-8),
        "negative multiplier {lambda:?}"
    );
    assert!((b - a * &x_eq).min() > -1e-9);
    assert!(k > 0, "the case should have active rows");
}

#[test]
fn output_and_all_move_limits_satisfy_kkt() {
    let (mpc, im) = setup();
    let lim = Limits {
        u_min: vec![-4.0, -4.0],
        u_max: vec![4.0, 4.0],
        du_max: vec![],
        y_min: vec![-0.6, -0.6],
        y_max: vec![0.6, 0.5],
        all_moves: true,
    };
    let mut c = ConstrainedMpc::new(&mpc, &im, &lim).unwrap().unwrap();
    assert_eq!(c.mode(), QpMode::Full);
    assert!(c.has_output_limits());
    assert_eq!(c.output_window(), (1, NC));
    let mut rng = Rng(5);
    let mut solved = 0;
    for trial in 0..120 {
        let case = random_case(&mut rng, mpc.n, im.dim(), 1.0);
        // A smooth future reference r(k+1..k+Np).
        let r_future: Vec<f64> = (1..=NP)
            .flat_map(|i| {
                let t = i as f64 + trial as f64;
                [0.1 * (0.2 * t).sin(), -0.05 * (0.1 * t).cos()]
            })
            .collect();
        let mut out = [0.0; 2];
        let rep = c.first_move(&case.xm, &case.xi, &case.u_prev, &r_future, &mut out);
        if rep.status != QpStatus::Solved {
            continue;
        }
        solved += 1;
        // Rebuild the QP independently: amplitude rows on all moves with µ̂(k+i|k),
        // output rows from eq. 16.
        let xm = DVector::from_column_slice(&case.xm);
        let npar = mpc.n_params();
        let mut rows: Vec<(DVector<f64>, f64)> = Vec::new();
        for i in 0..NC {
            let mu = mu_pred(&im, &case.xi, i);
            for ch in 0..2 {
                let mut e = DVector::zeros(npar);
                e[i * 2 + ch] = 1.0;
                rows.push((e.clone(), lim.u_max[ch] + mu[ch]));
                rows.push((-e, -(lim.u_min[ch] + mu[ch])));
            }
        }
        let yfree = &mpc.cfx * &xm;
        // The constraint window: no design delay, so the outputs at k+1..k+Nc.
        for i in 0..NC {
            for ch in 0..2 {
                let row = mpc.cphi.row(i * 2 + ch).transpose();
                let rf = r_future[i * 2 + ch] + yfree[i * 2 + ch];
                rows.push((row.clone(), lim.y_max[ch] - rf));
                rows.push((-row, -(lim.y_min[ch] - rf)));
            }
        }
        let a = DMatrix::from_fn(rows.len(), npar, |r, j| rows[r].0[j]);
        let b = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
        let f = &mpc.phi_t_q_fx * &xm;
        // Optimality certificate for the whole Ũ Clarabel returned, then the first move.
        // (The slacks of the soft output rows follow the moves; a solved, not softened QP
        // has them at 0 and is the hard QP's solution.)
        let npar = mpc.n_params();
        let x = DVector::from_column_slice(&c.last_solution()[..npar]);
        assert!(c.last_solution()[npar..].iter().all(|s| s.abs() < 1e-6));
        kkt_check(&mpc.hessian, &f, &a, &b, &x, 1e-6);
        let mu0 = mu_pred(&im, &case.xi, 0);
        for ch in 0..2 {
            assert!(
                (x[ch] - out[ch]).abs() < 1e-7,
                "projection moved the first move"
            );
            let u = out[ch] - mu0[ch];
            assert!(u <= lim.u_max[ch] + 1e-7 && u >= lim.u_min[ch] - 1e-7);
        }
        // Predicted outputs within limits (to solver tolerance).
        let y = &mpc.cfx * &xm + &mpc.cphi * &x;
        for i in 0..NC {
            for ch in 0..2 {
                let yi = y[i * 2 + ch] + r_future[i * 2 + ch];
                assert!(yi <= lim.y_max[ch] + 1e-7 && yi >= lim.y_min[ch] - 1e-7);
            }
        }
    }
    assert!(solved >= 10, "only {solved} cases needed the QP");
}

/// The soft QP's objective at the move vector `x` (independent of the solver): ½xᵀHx + fᵀx
/// plus SLACK_WEIGHT times the largest violation of each limited output channel over the
/// window i = 1..NC.
fn soft_objective(
    mpc: &Mpc,
    lim: &Limits,
    xm: &DVector<f64>,
    r_future: &[f64],
    x: &DVector<f64>,
) -> f64 {
    let f = &mpc.phi_t_q_fx * xm;
    let mut j = 0.5 * x.dot(&(&mpc.hessian * x)) + f.dot(x);
    let y = &mpc.cfx * xm + &mpc.cphi * x;
    for ch in 0..2 {
        let mut worst = 0.0f64;
        for i in 0..NC {
            let yi = y[i * 2 + ch] + r_future[i * 2 + ch];
            worst = worst.max(yi - lim.y_max[ch]).max(lim.y_min[ch] - yi);
        }
        j += prc::constraints::SLACK_WEIGHT * worst;
    }
    j
}

#[test]
fn unreachable_output_limits_are_softened_to_the_least_violation() {
    let (mpc, im) = setup();
    // The predicted outputs must stay in [4.99, 5.01] over the 6 samples of the window
    // from a state far away, with |u| ≤ 1: impossible, so the rows are relaxed.
    let lim = Limits {
        u_min: vec![-1.0, -1.0],
        u_max: vec![1.0, 1.0],
        du_max: vec![],
        y_min: vec![4.99, 4.99],
        y_max: vec![5.01, 5.01],
        all_moves: false,
    };
    let mut c = ConstrainedMpc::new(&mpc, &im, &lim).unwrap().unwrap();
    let mut rng = Rng(9);
    let case = random_case(&mut rng, mpc.n, im.dim(), 8.0);
    let r_future = [0.0; 2 * NP];
    let mut out = [0.0; 2];
    let rep = c.first_move(&case.xm, &case.xi, &case.u_prev, &r_future, &mut out);
    assert_eq!(rep.status, QpStatus::Softened, "{rep:?}");
    assert_eq!(rep.status.code(), 3);
    let mu = mu_pred(&im, &case.xi, 0);
    for ch in 0..2 {
        let u = out[ch] - mu[ch];
        assert!(u <= lim.u_max[ch] + 1e-9 && u >= lim.u_min[ch] - 1e-9);
    }
    // Optimality of the soft problem, checked on its objective computed here: no move
    // vector nearby that keeps the first move in its box does better (a convex
    // objective: local = global).
    let npar = mpc.n_params();
    let xm = DVector::from_column_slice(&case.xm);
    let x = DVector::from_column_slice(&c.last_solution()[..npar]);
    let j0 = soft_objective(&mpc, &lim, &xm, &r_future, &x);
    let (lo, hi): (Vec<f64>, Vec<f64>) = (0..2)
        .map(|ch| (lim.u_min[ch] + mu[ch], lim.u_max[ch] + mu[ch]))
        .unzip();
    let mut tried = 0;
    for _ in 0..400 {
        let d = DVector::from_fn(npar, |_, _| rng.next());
        for eps in [1e-2, 1e-4] {
            let mut y = &x + &d * eps;
            for ch in 0..2 {
                y[ch] = y[ch].clamp(lo[ch], hi[ch]);
            }
            tried += 1;
            let j = soft_objective(&mpc, &lim, &xm, &r_future, &y);
            assert!(j >= j0 - 1e-6 * j0.abs(), "{j} < {j0}");
        }
    }
    assert!(tried > 0);
}

#[test]
fn limit_validation_names_the_variable() {
    let bad = [
        (
            Limits {
                u_min: vec![0.0, f64::NAN],
                ..Limits::none()
            },
            "u2_min",
        ),
        (
            Limits {
                u_min: vec![1.0, 0.0],
                u_max: vec![1.0, 2.0],
                ..Limits::none()
            },
            "u1_min",
        ),
        (
            Limits {
                du_max: vec![1.0, 0.0],
                ..Limits::none()
            },
            "du2_max",
        ),
        (
            Limits {
                y_max: vec![f64::NAN, 0.0],
                ..Limits::none()
            },
            "y1_max",
        ),
    ];
    for (lim, name) in bad {
        let err = lim.validate(2, 2).unwrap_err();
        assert_eq!(err.name, name, "{err}");
        assert!(err.to_string().contains(name));
    }
    assert!(
        Limits {
            u_min: vec![1.0],
            ..Limits::none()
        }
        .validate(2, 2)
        .is_err()
    );
}
