//! The output rows of the constrained move: which predicted outputs are limited (the
//! constraint window) and how the limits are softened (one exact-penalty slack per
//! limited output channel).

use crate::mpc::Mpc;

/// Weight ρ of the slack s_ch ≥ 0 of a limited output channel in the QP cost
/// (½ŨᵀHŨ + fᵀŨ + ρ Σ s_ch, every row of channel ch relaxed by s_ch: ρ per output unit,
/// deg for the arm, of the largest violation over the window). A linear (exact) penalty:
/// when the hard limits can be met and ρ exceeds the sum of their Lagrange multipliers,
/// the soft QP has the hard QP's solution with s = 0. When no move meets the limits the
/// QP still has a solution (a compromise between the violation and the tracking cost),
/// where hard rows were infeasible and fell back to the unconstrained move.
///
/// Why 1e3 and not larger: with ρ = 1e4 or 1e6 Clarabel reached its 200-iteration limit
/// on some steps of the arm at the 1e-10 tolerances (a fallback, status 2, in the Table 1
/// loop and under input-gain mismatch); with 1e3 none did, and no step of the loop tests
/// (tests/output_limits.rs, the limit crossed by the reference for seconds) needed a
/// slack, i.e. 1e3 is above the multipliers there. A model in other units may need
/// another value.
pub const SLACK_WEIGHT: f64 = 1e3;

/// A slack above this [output units, deg for the arm] means the limit was relaxed
/// (`QpStatus::Softened`); an interior-point solution leaves inactive slacks near 1e-9.
pub const SLACK_ACTIVE: f64 = 1e-6;

/// The prediction steps i (1-based, inclusive) whose outputs are limited: d+1..d+Nc
/// capped at Np, where d is the number of leading block rows of `cphi` (the forced
/// response) that are exactly zero, i.e. the samples no planned move can reach yet (the
/// design delay; 0 for a plant with a direct path through ZOH).
///
/// Why not i = 1..Np: with the pulse parameterization ũ = 0 after Nc moves (u returns to
/// the learned feedforward −µ̂), so the predicted error at i > d+Nc is only the free decay
/// of what the first Nc moves stored. Holding y at a limit there, where the reference
/// crosses it for seconds, can only be bought by storing a large error that is still on
/// the right side of the limit after that decay; on the lightly damped arm (whose pulse
/// response changes sign after ≈ 12 samples) the QP then asked for errors of ≈ 80° and
/// the receding horizon kept them. Over the window the moves act on the outputs directly,
/// the limit is met with moves of the size of the violation, and the next steps keep it
/// (tests/output_limits.rs). The rows i ≤ d are left out as well: they do not depend on
/// the moves, and a violation there would only make the QP infeasible.
pub(super) fn output_window(mpc: &Mpc) -> (usize, usize) {
    let p = mpc.p;
    let d = (0..mpc.np)
        .take_while(|&i| mpc.cphi.rows(i * p, p).iter().all(|&v| v == 0.0))
        .count();
    (d + 1, (d + mpc.nc).min(mpc.np))
}
