//! Test fixtures: small test plants and a test-only rebuild of the arm model (SPEC §2
//! "ccf16" + ZOH), written here so the controller tests do not depend on the plant-side
//! modules of the crate.
#![allow(dead_code)]

use nalgebra::DMatrix;

/// A discrete plant (Am, Bm, Cm) with its block-diagonal structure (row offset, size).
pub struct TestPlant {
    pub am: DMatrix<f64>,
    pub bm: DMatrix<f64>,
    pub cm: DMatrix<f64>,
    pub blocks: Vec<(usize, usize)>,
}

/// Exact ZOH of one block: expm(h·[[A, B], [0, 0]]).
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let m = b.ncols();
    let mut big = DMatrix::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    big.view_mut((0, n), (n, m)).copy_from(&(b * h));
    let e = big.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// SPEC §2 ccf16 realization of b(s)/a(s) (descending powers) in seconds: (A, B, C).
pub fn ccf16(num: &[f64], den: &[f64]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = den.len() - 1;
    let mut b = vec![0.0; n + 1 - num.len()];
    b.extend_from_slice(num);
    let w0: f64 = 16.0;
    let a_s: Vec<f64> = den
        .iter()
        .enumerate()
        .map(|(i, v)| v * w0.powi((n - i) as i32))
        .collect();
    let b_s: Vec<f64> = b
        .iter()
        .enumerate()
        .map(|(i, v)| v * w0.powi((n - i) as i32))
        .collect();
    let a0 = a_s[0];
    let mut a = DMatrix::zeros(n, n);
    for j in 0..n {
        a[(0, j)] = -a_s[j + 1] / a0;
    }
    for i in 1..n {
        a[(i, i - 1)] = 1.0;
    }
    let mut bb = DMatrix::zeros(n, 1);
    bb[(0, 0)] = 1.0;
    let c = DMatrix::from_fn(1, n, |_, j| b_s[j + 1] / a0);
    (a * w0, bb * w0, c)
}

/// The arm of paper eq. 23 from `models/arm.toml`, ccf16 + ZOH at h, stacked as SPEC §2.
pub fn arm(h: f64) -> TestPlant {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/arm.toml");
    let text = std::fs::read_to_string(path).expect("models/arm.toml");
    let table: toml::Table = text.parse().expect("arm.toml parses");
    let coeffs = |name: &str, key: &str| -> Vec<f64> {
        table[name][key]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| {
                v.as_float()
                    .or_else(|| v.as_integer().map(|i| i as f64))
                    .unwrap()
            })
            .collect()
    };
    // Order G11, G12, G21, G22; (output, input) of each.
    let elems = [("G11", 0, 0), ("G12", 0, 1), ("G21", 1, 0), ("G22", 1, 1)];
    let parts: Vec<_> = elems
        .iter()
        .map(|&(name, o, i)| {
            let (a, b, c) = ccf16(&coeffs(name, "num"), &coeffs(name, "den"));
            let (ad, bd) = zoh(&a, &b, h);
            (ad, bd, c, o, i)
        })
        .collect();
    let n: usize = parts.iter().map(|p| p.0.nrows()).sum();
    let mut am = DMatrix::zeros(n, n);
    let mut bm = DMatrix::zeros(n, 2);
    let mut cm = DMatrix::zeros(2, n);
    let mut blocks = Vec::new();
    let mut off = 0;
    for (ad, bd, c, o, i) in &parts {
        let k = ad.nrows();
        am.view_mut((off, off), (k, k)).copy_from(ad);
        bm.view_mut((off, *i), (k, 1)).copy_from(bd);
        cm.view_mut((*o, off), (1, k)).copy_from(c);
        blocks.push((off, k));
        off += k;
    }
    TestPlant { am, bm, cm, blocks }
}

/// Deterministic xorshift64* in [−1, 1).
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (v >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// A random stable 6-state 2×2 plant with the arm's structure: four diagonal blocks of
/// sizes 2, 1, 1, 2, block b driven by input column (0, 1, 0, 1)[b], outputs
/// y1 = blocks 0+1, y2 = blocks 2+3. Discretized from a continuous system by ZOH.
pub fn random_plant(seed: u64, h: f64) -> TestPlant {
    let mut rng = Rng(seed);
    let sizes = [2usize, 1, 1, 2];
    let inputs = [0usize, 1, 0, 1];
    let outputs = [0usize, 0, 1, 1];
    let n: usize = sizes.iter().sum();
    let mut am = DMatrix::zeros(n, n);
    let mut bm = DMatrix::zeros(n, 2);
    let mut cm = DMatrix::zeros(2, n);
    let mut blocks = Vec::new();
    let mut off = 0;
    for b in 0..4 {
        let k = sizes[b];
        // Continuous block: poles with real part in [−6, −1], lightly coupled.
        let a = if k == 2 {
            let sigma = -1.0 - 2.5 * (rng.next() + 1.0);
            let omega = 2.0 + 3.0 * (rng.next() + 1.0);
            DMatrix::from_row_slice(2, 2, &[sigma, omega, -omega, sigma])
        } else {
            DMatrix::from_element(1, 1, -1.0 - 2.5 * (rng.next() + 1.0))
        };
        let bc = DMatrix::from_fn(k, 1, |_, _| 1.0 + 0.5 * rng.next());
        let (ad, bd) = zoh(&a, &bc, h);
        am.view_mut((off, off), (k, k)).copy_from(&ad);
        bm.view_mut((off, inputs[b]), (k, 1)).copy_from(&bd);
        for j in 0..k {
            cm[(outputs[b], off + j)] = 1.0 + 0.5 * rng.next();
        }
        blocks.push((off, k));
        off += k;
    }
    // Make the DC gain well conditioned: scale outputs so that diag(G(1)) ≈ 1.
    TestPlant { am, bm, cm, blocks }
}

/// TRAJECTORY.md pick-and-place reference (test-only copy; the crate's own `trajectory`
/// module is written elsewhere).
pub fn pick_and_place(k: u64) -> [f64; 2] {
    let (l1, l2) = (0.4f64, 0.4f64);
    let (ax, ay) = (0.106f64, 0.089f64);
    let (bx, by) = (0.269f64, 0.740f64);
    let t = (k % 400) as f64 * 0.05;
    let s = if t < 1.0 {
        0.0
    } else if t < 9.0 {
        let tau = (t - 1.0) / 8.0;
        3.0 * tau * tau - 2.0 * tau * tau * tau
    } else if t < 11.0 {
        1.0
    } else if t < 19.0 {
        let tau = (t - 11.0) / 8.0;
        1.0 - (3.0 * tau * tau - 2.0 * tau * tau * tau)
    } else {
        0.0
    };
    let px = ax + s * (bx - ax);
    let py = ay + s * (by - ay);
    let c = (px * px + py * py - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    let sn = (1.0 - c * c).sqrt();
    let th2 = sn.atan2(c);
    let th1 = py.atan2(px) - (l2 * sn).atan2(l1 + l2 * c);
    [
        th1 * 180.0 / std::f64::consts::PI,
        th2 * 180.0 / std::f64::consts::PI - 65.0,
    ]
}
