//! The true plant of the analysis: the design model's continuous blocks with input gains
//! and an input dead time, sampled exactly (module docs of `analysis`, "The loop").

use super::{AnalysisError, value_error};
use crate::closed_loop::DiscretePlant;
use crate::discretize::zoh_siso;
use crate::realization::BlockStateSpace;
use nalgebra::DMatrix;

/// How the true plant differs from the design model: per-input gains and an input dead
/// time, as the ArmPlant FMU's `gain1`, `gain2`, `dead_time` (v = G u(t − τ)).
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbation {
    /// Input gain per input (1 = nominal).
    pub gain: Vec<f64>,
    /// Input dead time τ [s], ≥ 0.
    pub dead_time: f64,
}

impl Perturbation {
    /// The nominal plant for `m` inputs: unit gains, no dead time.
    pub fn nominal(m: usize) -> Self {
        Self::uniform(m, 1.0, 0.0)
    }

    /// The same gain `g` on all `m` inputs and the dead time `dead_time`.
    pub fn uniform(m: usize, g: f64, dead_time: f64) -> Self {
        Self {
            gain: vec![g; m],
            dead_time,
        }
    }
}

/// The true plant, sampled exactly at `ts` with the input gains and the input dead time of
/// `pert` (module docs: Φ, Γ0, Γ1 per block, the delayed inputs u(k−1), …, u(k−L) as extra
/// states, L = d + 1 if τf > 0 else d). A dead time within 1e-9·Ts of a whole number of
/// samples counts as that whole number. The gains are returned in
/// [`DiscretePlant::gain`] (they act on u before the delay line, so `b·G` is exact).
pub fn sampled_plant(
    model: &BlockStateSpace,
    ts: f64,
    pert: &Perturbation,
) -> Result<DiscretePlant, AnalysisError> {
    let (p, m) = (model.n_outputs, model.n_inputs);
    if !(ts.is_finite() && ts > 0.0) {
        return Err(value_error("Ts", ts, "finite and > 0 [s]"));
    }
    if pert.gain.len() != m {
        return Err(AnalysisError::Dimensions(format!(
            "{} gains for a plant with {m} inputs",
            pert.gain.len()
        )));
    }
    for (j, &g) in pert.gain.iter().enumerate() {
        if !g.is_finite() {
            return Err(value_error(&format!("gain{}", j + 1), g, "finite"));
        }
    }
    let tau = pert.dead_time;
    if !(tau.is_finite() && tau >= 0.0) {
        return Err(value_error("dead_time", tau, "finite and >= 0 [s]"));
    }
    let ratio = tau / ts;
    let (d, frac) = if (ratio - ratio.round()).abs() <= 1e-9 * ratio.max(1.0) {
        (ratio.round() as usize, 0.0)
    } else {
        let d = ratio.floor();
        (d as usize, tau - d * ts)
    };
    let l = d + usize::from(frac > 0.0);
    let n = model.n_states();
    let nx = n + l * m;
    let mut a = DMatrix::zeros(nx, nx);
    let mut b = DMatrix::zeros(nx, m);
    let mut c = DMatrix::zeros(p, nx);
    let mut off = 0;
    for blk in &model.blocks {
        let k = blk.n_states();
        let j = blk.input;
        let (phi, g_full) = zoh_siso(&blk.a, &blk.b, ts);
        let g0 = if frac > 0.0 {
            zoh_siso(&blk.a, &blk.b, ts - frac).1
        } else {
            g_full.clone()
        };
        a.view_mut((off, off), (k, k)).copy_from(&phi);
        // Γ0 acts on u(k−d): the input itself (d = 0) or the delay state w_d.
        if d == 0 {
            b.view_mut((off, j), (k, 1)).copy_from(&g0);
        } else {
            a.view_mut((off, n + (d - 1) * m + j), (k, 1))
                .copy_from(&g0);
        }
        // Γ1 acts on u(k−d−1) = w_{d+1}.
        if frac > 0.0 {
            a.view_mut((off, n + d * m + j), (k, 1))
                .copy_from(&(&g_full - &g0));
        }
        c.view_mut((blk.output, off), (1, k)).copy_from(&blk.c);
        off += k;
    }
    // Delay line: w_1(k+1) = u(k), w_i(k+1) = w_{i−1}(k).
    if l > 0 {
        for j in 0..m {
            b[(n + j, j)] = 1.0;
            for i in 1..l {
                a[(n + i * m + j, n + (i - 1) * m + j)] = 1.0;
            }
        }
    }
    Ok(DiscretePlant {
        a,
        b,
        c,
        gain: pert.gain.clone(),
    })
}
