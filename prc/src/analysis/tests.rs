//! Unit tests of the analysis internals.

use super::*;
use nalgebra::DMatrix;

#[test]
fn singular_values_closed_form_matches_svd() {
    let c = |re: f64, im: f64| C64::new(re, im);
    for m in [
        [[c(1.0, 0.0), c(0.0, 0.0)], [c(0.0, 0.0), c(1e-9, 0.0)]],
        [[c(0.3, -1.2), c(2.0, 0.5)], [c(-0.7, 0.1), c(0.05, 3.0)]],
        [[c(1.0, 1.0), c(1.0, 1.0)], [c(1.0, 1.0), c(1.0, 1.0)]],
        [[c(0.0, 0.0), c(0.0, 0.0)], [c(0.0, 0.0), c(0.0, 0.0)]],
    ] {
        let (smax, smin) = singular_values_2x2(m);
        let dm = DMatrix::from_row_slice(2, 2, &[m[0][0], m[0][1], m[1][0], m[1][1]]);
        let sv = dm.singular_values();
        assert!((smax - sv.max()).abs() <= 1e-14 * sv.max().max(1e-300));
        assert!((smin - sv.min()).abs() <= 1e-14 * sv.max().max(1e-300) + 1e-300);
    }
}

#[test]
fn hessenberg_resolvent_matches_dense_solve() {
    let n = 7;
    let a = DMatrix::from_fn(n, n, |i, j| ((i * 3 + j * 5) % 7) as f64 / 10.0 - 0.3);
    let b = DMatrix::from_fn(n, 2, |i, j| (i + 2 * j) as f64 / 5.0 - 0.5);
    let c = DMatrix::from_fn(2, n, |i, j| ((i + j) % 3) as f64 - 1.0);
    let r = Resolvent::new(&a, &b, &c);
    for omega in [0.0, 0.3, 1.7, std::f64::consts::PI] {
        let z = C64::from_polar(1.0, omega);
        let zi = DMatrix::from_diagonal_element(n, n, z) - a.map(|x| C64::new(x, 0.0));
        let x = zi.lu().solve(&b.map(|x| C64::new(x, 0.0))).unwrap();
        let g = c.map(|x| C64::new(x, 0.0)) * x;
        let h = r.eval(omega).unwrap();
        assert!((g - h).norm() <= 1e-12, "omega = {omega}");
    }
}

#[test]
fn grid_contains_harmonics_and_nyquist() {
    let f = frequency_grid(0.05, 20.0, 3, 50);
    for k in 1..=3 {
        assert!(f.iter().any(|&x| x == k as f64 / 20.0));
    }
    assert_eq!(*f.last().unwrap(), 10.0);
    assert!(f.windows(2).all(|w| w[0] < w[1]));
}
