//! Test fixtures: the arm model through the crate's plant-side modules and small random
//! test plants with the same structure.
#![allow(dead_code)]

use nalgebra::DMatrix;

/// A discrete plant (Am, Bm, Cm) with its block-diagonal structure (row offset, size).
pub struct TestPlant {
    pub am: DMatrix<f64>,
    pub bm: DMatrix<f64>,
    pub cm: DMatrix<f64>,
    pub blocks: Vec<(usize, usize)>,
}

/// The arm of paper eq. 23 (`models/arm.toml`) through the crate's own ccf16 + ZOH, with
/// the block offsets of the stacked realization.
pub fn arm(h: f64) -> TestPlant {
    let ss = prc::realization::ccf16(&prc::model::TfModel::arm()).expect("arm model");
    let dm = prc::discretize::DiscreteModel::new(&ss, h).expect("discretization");
    let mut blocks = Vec::new();
    let mut off = 0;
    for b in &dm.blocks {
        blocks.push((off, b.ad.nrows()));
        off += b.ad.nrows();
    }
    TestPlant {
        am: dm.am,
        bm: dm.bm,
        cm: dm.cm,
        blocks,
    }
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
        let (ad, bd) = prc::discretize::zoh(&a, &bc, h);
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

/// The TRAJECTORY.md reference at the default timing (Ts 0.05 s, period 20 s).
pub fn pick_and_place(k: u64) -> [f64; 2] {
    prc::trajectory::pick_and_place(k, 0.05, 20.0)
}

/// The loop `c` + `plant` run for `steps` samples from the plant at rest at `r0` with the
/// reference held at `r0`; asserts that it stays there: y and u equal r0 to within `tol`
/// at every sample (`what` names the case).
pub fn assert_stays_at_rest(
    c: &mut prc::controller::Controller,
    plant: &prc::closed_loop::DiscretePlant,
    r0: &[f64; 2],
    steps: usize,
    tol: f64,
    what: &str,
) {
    let x0 = plant.at_rest_state(r0).unwrap();
    let sim = prc::closed_loop::simulate(
        c,
        plant,
        &x0,
        &|_, r: &mut [f64]| r.copy_from_slice(r0),
        None,
        steps,
    )
    .unwrap();
    for k in 0..steps {
        for (i, r) in r0.iter().enumerate() {
            assert!((sim.y[k][i] - r).abs() < tol, "{what}: y at k = {k}");
            assert!((sim.u[k][i] - r).abs() < tol, "{what}: u at k = {k}");
        }
    }
}

/// The loop `c` + `plant` on the pick-and-place reference for `steps` samples, from the
/// plant at rest at r(0).
pub fn run_pick_and_place(
    c: &mut prc::controller::Controller,
    plant: &prc::closed_loop::DiscretePlant,
    steps: usize,
) -> prc::closed_loop::Simulation {
    let x0 = plant.at_rest_state(&pick_and_place(0)).unwrap();
    prc::closed_loop::simulate(
        c,
        plant,
        &x0,
        &|k, out: &mut [f64]| out.copy_from_slice(&pick_and_place(k)),
        None,
        steps,
    )
    .unwrap()
}

/// The largest relative difference between the controller's structured observer step
/// and the dense eq. 19 over 60 steps with random y and r of size `scale`.
pub fn worst_observer_step_error(c: &mut prc::controller::Controller, scale: f64) -> f64 {
    let mut rng = Rng(17);
    let mut worst: f64 = 0.0;
    for _ in 0..60 {
        let y = [scale * rng.next(), scale * rng.next()];
        let r = [scale * rng.next(), scale * rng.next()];
        let dense = c.observer_update_dense(&y, &r);
        c.step(&y, &r).unwrap();
        let fast = nalgebra::DVector::from_column_slice(c.z_hat());
        worst = worst.max((&fast - &dense).amax() / dense.amax());
    }
    worst
}
