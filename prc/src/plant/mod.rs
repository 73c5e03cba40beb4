//! The ArmPlant simulator wrapped by the plant FMU (docs/interface.md §4, §5).
//!
//! The model is driven by v_i(t) = gain_i · sat_i(u_i)(t − dead_time) + d_i(t), with u
//! and d held constant over each step (ZOH) and sat_i the actuator saturation (u clipped
//! to ±u_sat_i). The model itself may be frequency scaled (`freq_scale` α: every
//! element G_ij(s) → G_ij(s/α), [`BlockStateSpace::frequency_scaled`]). A step is integrated exactly: within
//! [t, t+h] the delayed input switches where earlier steps' inputs, shifted by the
//! dead time, begin; every piece is advanced with the exact ZOH of its length.
//!
//! Time inside the plant is the sum of the step lengths it was given: the delay
//! line stores, per input value, how long ago it was applied (as a count of equal
//! steps, so that it does not drift), never an absolute time. Masters that pass
//! `k·h` or accumulate `t += h` therefore get bit-identical results.

use std::collections::VecDeque;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::blockmv::{Cols, block_mv};
use crate::discretize::zoh_siso;
use crate::model::element_name;
use crate::realization::BlockStateSpace;

/// Number of distinct sub-step lengths whose discretization is kept.
///
/// A fixed h with a dead time needs at most three (h and the two pieces of a
/// split step); the rest absorbs occasional other step lengths.
pub const ZOH_CACHE_CAPACITY: usize = 8;

/// Relative tolerance (times max(h, dead_time)) for snapping switch times to the
/// interval ends and for matching cached sub-step lengths: far above the rounding
/// noise of `dead_time − k·h` (a few ulp), far below any physical time scale.
const TIME_TOL: f64 = 1e-12;

/// Plant parameters (docs/interface.md §5); vectors are per output (`y_start`) or per input (`gain`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantParams {
    /// Output values the plant starts at rest at [deg].
    pub y_start: Vec<f64>,
    /// Input gain mismatch per input (1 = nominal).
    pub gain: Vec<f64>,
    /// Input dead time [s], ≥ 0.
    pub dead_time: f64,
    /// Standard deviation of the measurement noise [deg], ≥ 0.
    pub noise_std: f64,
    /// Seed of the noise generator.
    pub noise_seed: u64,
    /// Frequency scale α > 0 of the model: every element G_ij(s) → G_ij(s/α), all poles
    /// and zeros times α, DC gain kept (1 = nominal).
    pub freq_scale: f64,
    /// Actuator saturation per input: u_j is clipped to ±u_sat[j] before the gain and the
    /// dead time. Each > 0; ∞ or ≥ [`NO_SATURATION`] means none; an empty vector means none
    /// on any input.
    pub u_sat: Vec<f64>,
}

/// A saturation level at or above this (or ∞) means no saturation.
pub const NO_SATURATION: f64 = 1e300;

/// sat(u) = u clipped to [−s, s] (s = ∞: u itself); s > 0.
pub fn saturate(u: f64, s: f64) -> f64 {
    u.clamp(-s, s)
}

impl PlantParams {
    /// The ArmPlant defaults of docs/interface.md §5: at rest at the pick posture of
    /// TRAJECTORY.md, nominal gains, no dead time, no noise, seed 1.
    pub fn arm() -> PlantParams {
        PlantParams {
            y_start: vec![-40.019487185716294, 95.07413519068092],
            gain: vec![1.0, 1.0],
            dead_time: 0.0,
            noise_std: 0.0,
            noise_seed: 1,
            freq_scale: 1.0,
            u_sat: Vec::new(),
        }
    }
}

/// Why a plant could not be built, stepped or restored.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlantError {
    /// A vector has the wrong number of entries.
    #[error("{name} has {found} entries, the model has {expected}")]
    Length {
        /// What was passed (`gain`, `y_start`, `u`, `d`, ...).
        name: &'static str,
        /// Entries given.
        found: usize,
        /// Entries expected.
        expected: usize,
    },
    /// A value outside its allowed range.
    #[error("{name} = {value}: must be {allowed}")]
    Value {
        /// The variable, named as in the FMU (`gain2`, `dead_time`, `u1`, ...).
        name: String,
        /// The offending value.
        value: f64,
        /// The allowed range in words.
        allowed: &'static str,
    },
    /// The plant cannot be put at rest at `y_start`.
    #[error("cannot start at rest at y_start: {0}")]
    AtRest(String),
    /// The block model is inconsistent.
    #[error("inconsistent block model: {0}")]
    Model(String),
    /// A state snapshot that does not belong to this plant.
    #[error("state snapshot does not fit this plant: {0}")]
    State(String),
}

/// One value of the delay line: `gain ∘ u` applied at the start of some step.
///
/// Its age (time since that step began) is `base + count·count_h`: counting equal
/// steps instead of summing them keeps `dead_time − age` free of accumulated rounding.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct DelayEntry {
    /// Age accumulated over earlier runs of steps of other lengths [s].
    base: f64,
    /// Number of steps of length `count_h` since then.
    count: u64,
    /// The step length counted by `count` [s].
    count_h: f64,
    /// gain_j · u_j, one per input.
    value: Vec<f64>,
}

/// A plain-data snapshot of everything that determines the plant's future, from
/// [`Plant::state`] for [`Plant::restore`]; serializable (serde) for FMU states. Its
/// fields are the plant's internals (delay line, generator, cache keys) and stay private.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// Model states, blocks concatenated in model order.
    x: Vec<f64>,
    /// The current (measured) outputs.
    y: Vec<f64>,
    /// Input gains in force.
    gain: Vec<f64>,
    /// Dead time in force [s].
    dead_time: f64,
    /// Noise standard deviation in force.
    noise_std: f64,
    /// Frequency scale of the model the state belongs to.
    freq_scale: f64,
    /// Saturation levels in force, one per input (∞ = none).
    u_sat: Vec<f64>,
    /// The delay line, oldest first; the first entry is in force now.
    history: Vec<DelayEntry>,
    /// xoshiro256++ state of the noise generator.
    rng: [u64; 4],
    /// Second Box–Muller sample not yet used.
    spare_normal: Option<f64>,
    /// Sub-step lengths held in the ZOH cache, per slot (`None` = empty); restoring
    /// them keeps a continuation bit-identical even where a lookup matched a
    /// length only within the tolerance.
    cache_keys: Vec<Option<f64>>,
    /// Next cache slot to be replaced.
    cache_next: usize,
}

impl PlantState {
    /// The model states, blocks concatenated in model order (the rest of the snapshot is
    /// the plant's internals).
    pub fn x(&self) -> &[f64] {
        &self.x
    }
}

/// Layout of one SISO block inside the flat state vector.
#[derive(Debug, Clone)]
struct BlockInfo {
    output: usize,
    input: usize,
    offset: usize,
    n: usize,
}

/// Discretizations per distinct sub-step length, allocated once (fixed capacity).
#[derive(Debug, Clone)]
struct ZohCache {
    a: Vec<DMatrix<f64>>,
    b: Vec<DVector<f64>>,
    keys: [f64; ZOH_CACHE_CAPACITY],
    phi: Vec<Vec<DMatrix<f64>>>,
    gamma: Vec<Vec<DVector<f64>>>,
    next: usize,
}

impl ZohCache {
    fn new(model: &BlockStateSpace) -> ZohCache {
        let a: Vec<DMatrix<f64>> = model.blocks.iter().map(|b| b.a.clone()).collect();
        let b: Vec<DVector<f64>> = model.blocks.iter().map(|b| b.b.clone()).collect();
        let phi = (0..ZOH_CACHE_CAPACITY)
            .map(|_| {
                a.iter()
                    .map(|m| DMatrix::zeros(m.nrows(), m.nrows()))
                    .collect()
            })
            .collect();
        let gamma = (0..ZOH_CACHE_CAPACITY)
            .map(|_| a.iter().map(|m| DVector::zeros(m.nrows())).collect())
            .collect();
        ZohCache {
            a,
            b,
            keys: [f64::NAN; ZOH_CACHE_CAPACITY],
            phi,
            gamma,
            next: 0,
        }
    }

    /// Discretizes every block for `delta` into `slot` (allocates: a cache miss only).
    fn fill(&mut self, slot: usize, delta: f64) {
        for (k, (a, b)) in self.a.iter().zip(&self.b).enumerate() {
            let (phi, gamma) = zoh_siso(a, b, delta);
            self.phi[slot][k].copy_from(&phi);
            self.gamma[slot][k].copy_from(&gamma);
        }
        self.keys[slot] = delta;
    }

    /// The slot holding `delta` (within `tol`), filling the round-robin slot on a miss.
    fn slot(&mut self, delta: f64, tol: f64) -> usize {
        if let Some(s) = self.keys.iter().position(|&k| (k - delta).abs() <= tol) {
            return s;
        }
        let s = self.next;
        self.fill(s, delta);
        self.next = (s + 1) % ZOH_CACHE_CAPACITY;
        s
    }
}

/// The constant drive v* = G(0)⁻¹ y_start that holds the plant at rest at `y_start`
/// (continuous DC gain, so it is the same for every step size; docs/interface.md §5).
pub fn rest_drive(model: &BlockStateSpace, y_start: &[f64]) -> Result<Vec<f64>, PlantError> {
    let (p, m) = (model.n_outputs, model.n_inputs);
    if y_start.len() != p {
        return Err(PlantError::Length {
            name: "y_start",
            found: y_start.len(),
            expected: p,
        });
    }
    if y_start.iter().all(|&y| y == 0.0) {
        // Nothing to invert: zero drive holds zero outputs for any model.
        return Ok(vec![0.0; m]);
    }
    if p > m {
        return Err(PlantError::AtRest(format!(
            "the model is {p}×{m}; a nonzero y_start needs at least as many inputs as outputs"
        )));
    }
    let g = model
        .dc_gain()
        .map_err(|e| PlantError::AtRest(e.to_string()))?;
    if p < m {
        // Wide: the least-norm drive v* = Gᵀ (G Gᵀ)⁻¹ y_start, the one a wide controller
        // applies at rest (prc::controller's design_for_plant).
        let w = (&g * g.transpose())
            .lu()
            .solve(&DVector::from_column_slice(y_start))
            .ok_or_else(|| PlantError::AtRest("G(0) G(0)^T is singular".into()))?;
        return Ok((g.transpose() * w).iter().copied().collect());
    }
    let v = g
        .lu()
        .solve(&DVector::from_column_slice(y_start))
        .ok_or_else(|| PlantError::AtRest("the DC gain G(0) is singular".into()))?;
    Ok(v.iter().copied().collect())
}

fn check_finite(name: String, value: f64) -> Result<(), PlantError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(PlantError::Value {
            name,
            value,
            allowed: "finite",
        })
    }
}

fn check_len(name: &'static str, found: usize, expected: usize) -> Result<(), PlantError> {
    if found == expected {
        Ok(())
    } else {
        Err(PlantError::Length {
            name,
            found,
            expected,
        })
    }
}

/// The saturation levels per input (∞ = none) from `u_sat` (empty = none); each must be
/// > 0, ≥ [`NO_SATURATION`] means none.
fn saturation_levels(u_sat: &[f64], m: usize) -> Result<Vec<f64>, PlantError> {
    if u_sat.is_empty() {
        return Ok(vec![f64::INFINITY; m]);
    }
    check_len("u_sat", u_sat.len(), m)?;
    u_sat
        .iter()
        .enumerate()
        .map(|(j, &s)| {
            if s.is_nan() || s <= 0.0 {
                Err(PlantError::Value {
                    name: format!("u{}_sat", j + 1),
                    value: s,
                    allowed: "> 0 (>= 1e300: no saturation)",
                })
            } else if s >= NO_SATURATION {
                Ok(f64::INFINITY)
            } else {
                Ok(s)
            }
        })
        .collect()
}

fn check_freq_scale(alpha: f64) -> Result<(), PlantError> {
    if alpha.is_finite() && alpha > 0.0 {
        Ok(())
    } else {
        Err(PlantError::Value {
            name: "freq_scale".into(),
            value: alpha,
            allowed: "finite and > 0",
        })
    }
}

/// Checks gain, dead time and noise level (shared by `new` and `restore`).
fn check_params(gain: &[f64], dead_time: f64, noise_std: f64) -> Result<(), PlantError> {
    for (j, &g) in gain.iter().enumerate() {
        check_finite(format!("gain{}", j + 1), g)?;
    }
    if !(dead_time.is_finite() && dead_time >= 0.0) {
        return Err(PlantError::Value {
            name: "dead_time".into(),
            value: dead_time,
            allowed: "finite and >= 0 [s]",
        });
    }
    if !(noise_std.is_finite() && noise_std >= 0.0) {
        return Err(PlantError::Value {
            name: "noise_std".into(),
            value: noise_std,
            allowed: "finite and >= 0",
        });
    }
    Ok(())
}

/// The arm plant: exact ZOH simulation with input gains, dead time, saturation, frequency
/// scaling and noise.
#[derive(Debug, Clone)]
pub struct Plant {
    freq_scale: f64,
    /// Saturation level per input (∞ = none).
    sat: Vec<f64>,
    n_inputs: usize,
    n_outputs: usize,
    blocks: Vec<BlockInfo>,
    c: Vec<DVector<f64>>,
    x: DVector<f64>,
    /// Scratch of x's size: each ZOH step writes here and swaps (no copy back).
    x_next: DVector<f64>,
    y: Vec<f64>,
    gain: Vec<f64>,
    dead_time: f64,
    noise_std: f64,
    rng: NormalRng,
    /// Delay-line timing, oldest first: (base, count, count_h), the entry's age being
    /// base + count·count_h. The count is a whole number kept as f64 (exact below 2⁵³,
    /// which [`Plant::restore`] enforces), so the per-step age needs no integer
    /// conversion; `values` holds `n_inputs` numbers per entry.
    history: VecDeque<(f64, f64, f64)>,
    values: VecDeque<f64>,
    cache: ZohCache,
}

impl Plant {
    /// A plant at rest at `params.y_start` with the input disturbance at `d0`.
    ///
    /// The drive v* = G(0)⁻¹ y_start is held since t = −∞: x(0) = −A⁻¹B v* per block
    /// and the delay line holds gain·u = v* − d0, so y(0) = y_start for any gain. The drive
    /// before the start is not saturated (it is the state the plant is in, not a command);
    /// if |v* − d0| / gain exceeds u_sat, no admissible command holds the rest. With
    /// `freq_scale` α ≠ 1 the plant is the scaled model (same DC gain, so the same v*).
    pub fn new(
        model: &BlockStateSpace,
        params: &PlantParams,
        d0: &[f64],
    ) -> Result<Plant, PlantError> {
        check_freq_scale(params.freq_scale)?;
        let scaled;
        let model = if params.freq_scale == 1.0 {
            model
        } else {
            scaled = model.frequency_scaled(params.freq_scale);
            &scaled
        };
        let (p, m) = (model.n_outputs, model.n_inputs);
        let mut blocks = Vec::with_capacity(model.blocks.len());
        let mut offset = 0;
        for blk in &model.blocks {
            let n = blk.a.nrows();
            if blk.output >= p
                || blk.input >= m
                || blk.a.ncols() != n
                || blk.b.len() != n
                || blk.c.len() != n
            {
                return Err(PlantError::Model(format!(
                    "block for output {} / input {} has inconsistent dimensions",
                    blk.output, blk.input
                )));
            }
            blocks.push(BlockInfo {
                output: blk.output,
                input: blk.input,
                offset,
                n,
            });
            offset += n;
        }
        check_len("y_start", params.y_start.len(), p)?;
        check_len("gain", params.gain.len(), m)?;
        check_len("d", d0.len(), m)?;
        for (i, &y) in params.y_start.iter().enumerate() {
            check_finite(format!("y{}_start", i + 1), y)?;
        }
        for (j, &d) in d0.iter().enumerate() {
            check_finite(format!("d{}", j + 1), d)?;
        }
        check_params(&params.gain, params.dead_time, params.noise_std)?;
        let sat = saturation_levels(&params.u_sat, m)?;

        let v_star = rest_drive(model, &params.y_start)?;
        let mut x = DVector::zeros(offset);
        for (info, blk) in blocks.iter().zip(&model.blocks) {
            let v = v_star[info.input];
            if v == 0.0 {
                continue;
            }
            // Continuous equilibrium 0 = A x + B v (docs/interface.md §5, valid for every h).
            let sol = blk.a.clone().lu().solve(&blk.b).ok_or_else(|| {
                PlantError::AtRest(format!(
                    "{} has a pole at s = 0",
                    element_name(info.output, info.input, p, m)
                ))
            })?;
            x.rows_mut(info.offset, info.n).axpy(-v, &sol, 0.0);
        }

        let history_capacity = 16;
        let mut values = VecDeque::with_capacity(history_capacity * m);
        values.extend(v_star.iter().zip(d0).map(|(v, d)| v - d));
        let mut history = VecDeque::with_capacity(history_capacity);
        // Age = dead_time: the pre-start drive is in force from t = 0 on (and before).
        history.push_back((params.dead_time, 0.0, 0.0));

        let mut plant = Plant {
            freq_scale: params.freq_scale,
            sat,
            n_inputs: m,
            n_outputs: p,
            blocks,
            c: model
                .blocks
                .iter()
                .map(|b| DVector::from_iterator(b.c.len(), b.c.iter().copied()))
                .collect(),
            x,
            x_next: DVector::zeros(offset),
            y: vec![0.0; p],
            gain: params.gain.clone(),
            dead_time: params.dead_time,
            noise_std: params.noise_std,
            rng: NormalRng::new(params.noise_seed),
            history,
            values,
            cache: ZohCache::new(model),
        };
        plant.update_outputs();
        Ok(plant)
    }

    /// Number of inputs m (u and d each have m entries).
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Number of outputs p.
    pub fn n_outputs(&self) -> usize {
        self.n_outputs
    }

    /// Number of model states.
    pub fn n_states(&self) -> usize {
        self.x.len()
    }

    /// The input gains in force.
    pub fn gain(&self) -> &[f64] {
        &self.gain
    }

    /// The dead time in force [s].
    pub fn dead_time(&self) -> f64 {
        self.dead_time
    }

    /// The noise standard deviation in force.
    pub fn noise_std(&self) -> f64 {
        self.noise_std
    }

    /// The frequency scale α of the model.
    pub fn freq_scale(&self) -> f64 {
        self.freq_scale
    }

    /// The saturation level per input (∞ = none).
    pub fn u_sat(&self) -> &[f64] {
        &self.sat
    }

    /// Measured outputs y(t_k) = C x(t_k) + noise_k at the current point.
    pub fn outputs(&self) -> &[f64] {
        &self.y
    }

    /// Advances by `h` with u and d held over the step (ZOH), exactly.
    ///
    /// Allocation-free once every sub-step length in use is cached (after the first
    /// step or two for a fixed h and dead time) and the delay line has reached its
    /// length. On error nothing changes.
    pub fn step(&mut self, h: f64, u: &[f64], d: &[f64]) -> Result<(), PlantError> {
        let m = self.n_inputs;
        if !(h.is_finite() && h > 0.0) {
            return Err(PlantError::Value {
                name: "h".into(),
                value: h,
                allowed: "finite and > 0 [s]",
            });
        }
        check_len("u", u.len(), m)?;
        check_len("d", d.len(), m)?;
        for j in 0..m {
            if !u[j].is_finite() {
                return Err(PlantError::Value {
                    name: format!("u{}", j + 1),
                    value: u[j],
                    allowed: "finite",
                });
            }
            if !d[j].is_finite() {
                return Err(PlantError::Value {
                    name: format!("d{}", j + 1),
                    value: d[j],
                    allowed: "finite",
                });
            }
        }

        crate::simd::wide(
            #[inline(always)]
            || self.step_checked(h, u, d),
        );
        Ok(())
    }

    /// [`Plant::step`] after its checks (inlined into each [`crate::simd::wide`] variant).
    #[inline(always)]
    fn step_checked(&mut self, h: f64, u: &[f64], d: &[f64]) {
        let m = self.n_inputs;
        if self.dead_time == 0.0 && self.history.len() == 1 {
            // No dead time: the input is in force over the whole step, and the delay line
            // holds just it. The general path below ends in the same state: the new entry
            // (age 0) is in force at once, no switch point splits the step, and the old
            // entry retires — this is that path without the bookkeeping.
            for (((vj, g), &uj), &s) in self.values.iter_mut().zip(&self.gain).zip(u).zip(&self.sat)
            {
                *vj = g * saturate(uj, s);
            }
            self.advance(h, 0, d, TIME_TOL * h);
            self.history[0] = (0.0, 1.0, h);
            self.update_outputs();
            return;
        }
        // This step's input enters the delay line with age 0.
        self.history.push_back((0.0, 0.0, h));
        for ((g, &uj), &s) in self.gain.iter().zip(u).zip(&self.sat) {
            self.values.push_back(g * saturate(uj, s));
        }

        let tol = TIME_TOL * h.max(self.dead_time);
        let tau = self.dead_time;
        let offset = |e: &(f64, f64, f64)| tau - (e.0 + e.1 * e.2);

        // In force at the start: the newest entry that is due by then (within tol).
        let mut current = 0;
        for (k, e) in self.history.iter().enumerate().skip(1) {
            if offset(e) <= tol {
                current = k;
            } else {
                break;
            }
        }
        // Switch points inside (tol, h − tol) split the step; later ones wait.
        let mut start = 0.0;
        for k in current + 1..self.history.len() {
            let o = offset(&self.history[k]);
            if o >= h - tol {
                break;
            }
            if o - start > tol {
                self.advance(o - start, current, d, tol);
                start = o;
            }
            current = k;
        }
        self.advance(h - start, current, d, tol);

        // Age every entry by h; a change of step length folds the count into base.
        for e in self.history.iter_mut() {
            if e.1 > 0.0 && e.2 != h {
                e.0 += e.1 * e.2;
                e.1 = 0.0;
            }
            e.2 = h;
            e.1 += 1.0;
        }
        // The oldest entry retires once its successor is in force.
        while self.history.len() >= 2 && offset(&self.history[1]) <= 0.0 {
            self.history.pop_front();
            self.values.drain(..m);
        }
        self.update_outputs();
    }

    /// x ← Φ(δ) x + Γ(δ) v with v = history value `entry` + d, block by block (one
    /// register-blocked kernel per block, bit-identical to `gemv(1, Φ, x, 0)` followed by
    /// `axpy(v, Γ, 1)`).
    #[inline(always)]
    fn advance(&mut self, delta: f64, entry: usize, d: &[f64], tol: f64) {
        let slot = self.cache.slot(delta, tol);
        let m = self.n_inputs;
        let (x, xn) = (self.x.as_slice(), self.x_next.as_mut_slice());
        for (k, info) in self.blocks.iter().enumerate() {
            let v = [self.values[entry * m + info.input] + d[info.input]];
            let phi = &self.cache.phi[slot][k];
            let gamma = &self.cache.gamma[slot][k];
            let block = info.offset..info.offset + info.n;
            let extra = [Cols {
                data: gamma.as_slice(),
                ld: info.n,
                w: &v,
            }];
            block_mv(&mut xn[block.clone()], phi.as_slice(), &x[block], &extra);
        }
        // The blocks tile x (block-diagonal Φ), so every entry of x_next was written.
        std::mem::swap(&mut self.x, &mut self.x_next);
    }

    /// y = C x, plus fresh noise when noise_std > 0.
    #[inline(always)]
    fn update_outputs(&mut self) {
        self.y.fill(0.0);
        for (info, c) in self.blocks.iter().zip(&self.c) {
            self.y[info.output] += c.dot(&self.x.rows(info.offset, info.n));
        }
        if self.noise_std > 0.0 {
            for y in &mut self.y {
                *y += self.noise_std * self.rng.normal();
            }
        }
    }

    /// A plain-data snapshot (allocates; not for the hot path).
    pub fn state(&self) -> PlantState {
        let m = self.n_inputs;
        PlantState {
            x: self.x.iter().copied().collect(),
            y: self.y.clone(),
            gain: self.gain.clone(),
            dead_time: self.dead_time,
            noise_std: self.noise_std,
            freq_scale: self.freq_scale,
            u_sat: self.sat.clone(),
            history: self
                .history
                .iter()
                .enumerate()
                .map(|(k, e)| DelayEntry {
                    base: e.0,
                    // A whole number below 2⁵³ (see `history`): exact.
                    count: e.1 as u64,
                    count_h: e.2,
                    value: self.values.range(k * m..(k + 1) * m).copied().collect(),
                })
                .collect(),
            rng: self.rng.s,
            spare_normal: self.rng.spare,
            cache_keys: self
                .cache
                .keys
                .iter()
                .map(|&k| (!k.is_nan()).then_some(k))
                .collect(),
            cache_next: self.cache.next,
        }
    }

    /// Continues from a snapshot taken by [`Plant::state`] of a plant of the same
    /// model; the continuation is bit-identical. On error nothing changes.
    pub fn restore(&mut self, s: &PlantState) -> Result<(), PlantError> {
        let bad = |what: String| Err(PlantError::State(what));
        let m = self.n_inputs;
        if s.x.len() != self.x.len() {
            return bad(format!(
                "{} states, the plant has {}",
                s.x.len(),
                self.x.len()
            ));
        }
        if s.y.len() != self.n_outputs || s.gain.len() != m {
            return bad("output or input count differs".into());
        }
        if s.x.iter().chain(&s.y).any(|v| !v.is_finite()) {
            return bad("non-finite state or output".into());
        }
        check_params(&s.gain, s.dead_time, s.noise_std)?;
        if s.freq_scale.to_bits() != self.freq_scale.to_bits() {
            return bad(format!(
                "freq_scale {} differs from the plant's {}",
                s.freq_scale, self.freq_scale
            ));
        }
        let sat = saturation_levels(&s.u_sat, m)?;
        if s.u_sat.len() != m {
            return bad("u_sat count differs".into());
        }
        if s.history.is_empty() {
            return bad("empty delay line".into());
        }
        for e in &s.history {
            let ok = e.value.len() == m
                && e.value.iter().all(|v| v.is_finite())
                && e.base.is_finite()
                && e.base >= 0.0
                && e.count_h.is_finite()
                && e.count_h >= 0.0
                && e.count <= 1 << 53;
            if !ok {
                return bad("malformed delay-line entry".into());
            }
        }
        let keys_ok = s.cache_keys.len() == ZOH_CACHE_CAPACITY
            && s.cache_keys
                .iter()
                .flatten()
                .all(|k| k.is_finite() && *k > 0.0);
        if !keys_ok || s.cache_next >= ZOH_CACHE_CAPACITY {
            return bad("malformed ZOH cache keys".into());
        }
        if s.rng == [0; 4] {
            return bad("all-zero noise generator state".into());
        }

        self.x.copy_from_slice(&s.x);
        self.y.copy_from_slice(&s.y);
        self.gain.copy_from_slice(&s.gain);
        self.dead_time = s.dead_time;
        self.noise_std = s.noise_std;
        self.sat = sat;
        self.history.clear();
        self.values.clear();
        for e in &s.history {
            self.history.push_back((e.base, e.count as f64, e.count_h));
            self.values.extend(e.value.iter().copied());
        }
        self.rng.s = s.rng;
        self.rng.spare = s.spare_normal;
        for (slot, &key) in s.cache_keys.iter().enumerate() {
            match key {
                None => self.cache.keys[slot] = f64::NAN,
                Some(k) if k.to_bits() != self.cache.keys[slot].to_bits() => {
                    self.cache.fill(slot, k)
                }
                Some(_) => {}
            }
        }
        self.cache.next = s.cache_next;
        Ok(())
    }
}

mod noise;
#[cfg(test)]
mod tests;

use noise::NormalRng;
