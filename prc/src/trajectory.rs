//! The built-in pick-and-place reference of docs/interface.md §6.
//!
//! The formulas are written exactly as in the document (per-coordinate
//! interpolation, the IK as printed, `x * 180.0 / PI`), so that its check table
//! is reproduced to the last ulp on the libm it was computed with.

use std::f64::consts::PI;

/// Link length of link 1 [m].
pub const L1: f64 = 0.4;
/// Link length of link 2 [m].
pub const L2: f64 = 0.4;
/// Pick point A (x, y) [m].
pub const PICK: [f64; 2] = [0.106, 0.089];
/// Place point B (x, y) [m].
pub const PLACE: [f64; 2] = [0.269, 0.740];
/// Length of the document's timetable [s]; other periods are scaled to it.
pub const TIMETABLE_PERIOD: f64 = 20.0;
/// Joint-2 zero offset [deg]: elbow bent 65° from straight.
pub const R2_OFFSET_DEG: f64 = 65.0;

/// Reference (r1, r2) [deg] for sample k with sample time `ts` and period `period`.
///
/// The phase is `t = (k mod N)·ts`, N = round(period/ts), never accumulated; for a
/// period other than 20 s it is mapped onto the 20 s timetable by `t·(20/period)`
/// (a factor of exactly 1.0 for the default). The caller validates ts > 0 and
/// period ≥ ts; degenerate values are clamped to N = 1 instead of panicking.
pub fn pick_and_place(k: u64, ts: f64, period: f64) -> [f64; 2] {
    let n = samples_per_period(ts, period);
    let t = (k % n) as f64 * ts;
    pick_and_place_at(t * (TIMETABLE_PERIOD / period))
}

/// N = round(period/ts), at least 1: the reference repeats every N samples.
fn samples_per_period(ts: f64, period: f64) -> u64 {
    ((period / ts).round() as u64).max(1)
}

/// [`pick_and_place`] tabulated over one period, so a controller stepping every sample
/// reads r(k) instead of evaluating three `atan2` (the reference depends on k only
/// through k mod N, so the table holds the same bits). Periods longer than
/// [`PickAndPlaceTable::MAX_ROWS`] samples are evaluated directly.
#[derive(Clone, Debug)]
pub struct PickAndPlaceTable {
    ts: f64,
    period: f64,
    /// r(0), …, r(N−1); empty when N exceeds `MAX_ROWS`.
    rows: Box<[[f64; 2]]>,
}

impl PickAndPlaceTable {
    /// Longest period tabulated, in samples (1 MiB of table).
    pub const MAX_ROWS: u64 = 1 << 16;

    /// The table for sample time `ts` and period `period` (as for [`pick_and_place`]).
    pub fn new(ts: f64, period: f64) -> PickAndPlaceTable {
        let n = samples_per_period(ts, period);
        let rows = if n <= Self::MAX_ROWS {
            (0..n).map(|k| pick_and_place(k, ts, period)).collect()
        } else {
            Box::default()
        };
        PickAndPlaceTable { ts, period, rows }
    }

    /// r(k), bit for bit [`pick_and_place`]`(k, ts, period)`.
    #[inline]
    pub fn at(&self, k: u64) -> [f64; 2] {
        match self.rows.len() as u64 {
            0 => pick_and_place(k, self.ts, self.period),
            n => self.rows[(k % n) as usize],
        }
    }
}

/// Reference (r1, r2) [deg] at time `t` ∈ [0, 20) s of the 20 s timetable.
pub fn pick_and_place_at(t: f64) -> [f64; 2] {
    let s = path_parameter(t);
    let [ax, ay] = PICK;
    let [bx, by] = PLACE;
    let px = ax + s * (bx - ax);
    let py = ay + s * (by - ay);
    let [theta1, theta2] = inverse_kinematics(px, py);
    // Joint-1 zero is link 1 along the base x axis (the document's `- 0`).
    [theta1 * 180.0 / PI, theta2 * 180.0 / PI - R2_OFFSET_DEG]
}

/// The path parameter s(t) ∈ [0, 1] of the timetable (dwell, move, dwell, move back, dwell).
fn path_parameter(t: f64) -> f64 {
    // Rest-to-rest profile 3τ² − 2τ³ (minimum ∫ acceleration²).
    let smooth = |tau: f64| 3.0 * tau * tau - 2.0 * tau * tau * tau;
    if t < 1.0 {
        0.0
    } else if t < 9.0 {
        smooth((t - 1.0) / 8.0)
    } else if t < 11.0 {
        1.0
    } else if t < 19.0 {
        1.0 - smooth((t - 11.0) / 8.0)
    } else {
        0.0
    }
}

/// Elbow branch θ2 ∈ (0, π) of the planar 2-link IK, as printed in TRAJECTORY.md.
fn inverse_kinematics(px: f64, py: f64) -> [f64; 2] {
    let c = (px * px + py * py - L1 * L1 - L2 * L2) / (2.0 * L1 * L2);
    let sn = (1.0 - c * c).sqrt();
    let theta2 = sn.atan2(c);
    let theta1 = py.atan2(px) - (L2 * sn).atan2(L1 + L2 * c);
    [theta1, theta2]
}

#[cfg(test)]
mod tests {
    use super::*;

    const CHECK: [(u64, f64, f64); 6] = [
        (0, -40.019487185716294, 95.07413519068092),
        (21, -39.99586190770081, 95.06491080997563),
        (100, 10.317783619934165, 45.684984965019666),
        (180, 59.831014433556206, -44.61580793103214),
        (300, 10.317783619934165, 45.684984965019666),
        (399, -40.019487185716294, 95.07413519068092),
    ];

    #[test]
    fn check_table() {
        for (k, r1, r2) in CHECK {
            for kk in [k, k + 400, k + 400 * 1000] {
                let r = pick_and_place(kk, 0.05, 20.0);
                assert!((r[0] - r1).abs() <= 1e-12, "k={kk}: r1 {} vs {r1}", r[0]);
                assert!((r[1] - r2).abs() <= 1e-12, "k={kk}: r2 {} vs {r2}", r[1]);
            }
        }
    }

    /// The table against the direct evaluation, bit for bit, over several periods, for
    /// the default timing, an uneven period and one too long to tabulate.
    #[test]
    fn table_equals_direct_evaluation() {
        for (ts, period, ks) in [
            (0.05, 20.0, 0..2_000u64),
            (0.01, 7.3, 0..3_000),
            (0.002, 200.0, 0..1_000),
        ] {
            let table = PickAndPlaceTable::new(ts, period);
            let tabulated = ((period / ts).round() as u64) <= PickAndPlaceTable::MAX_ROWS;
            assert_eq!(
                table.rows.is_empty(),
                !tabulated,
                "ts={ts}, period={period}"
            );
            for k in ks.chain([u64::MAX - 1, 1 << 40]) {
                let (a, b) = (table.at(k), pick_and_place(k, ts, period));
                assert!(
                    a[0].to_bits() == b[0].to_bits() && a[1].to_bits() == b[1].to_bits(),
                    "ts={ts}, period={period}, k={k}: {a:?} vs {b:?}"
                );
            }
        }
    }

    #[test]
    fn symmetric_about_the_middle() {
        for k in 1..400u64 {
            let a = pick_and_place(k, 0.05, 20.0);
            let b = pick_and_place(400 - k, 0.05, 20.0);
            assert!(
                (a[0] - b[0]).abs() <= 1e-12 && (a[1] - b[1]).abs() <= 1e-12,
                "k={k}"
            );
        }
    }

    #[test]
    fn monotone_within_each_move() {
        let r: Vec<[f64; 2]> = (0..400).map(|k| pick_and_place(k, 0.05, 20.0)).collect();
        // A→B on samples 20..=180: r1 rises, r2 falls; B→A on 220..=380 the reverse.
        for k in 20..180 {
            assert!(r[k + 1][0] > r[k][0] && r[k + 1][1] < r[k][1], "k={k}");
        }
        for k in 220..380 {
            assert!(r[k + 1][0] < r[k][0] && r[k + 1][1] > r[k][1], "k={k}");
        }
        // Dwells are constant.
        for k in (0..20).chain(180..220).chain(380..400) {
            assert_eq!(r[k], r[if (180..220).contains(&k) { 180 } else { 0 }]);
        }
    }

    #[test]
    fn continuous_at_segment_boundaries() {
        for b in [1.0, 9.0, 11.0, 19.0] {
            let before = pick_and_place_at(b - 1e-9);
            let at = pick_and_place_at(b);
            for j in 0..2 {
                // Peak rates are < 30 °/s, so 1e-9 s moves less than 3e-8 °.
                assert!((at[j] - before[j]).abs() <= 1e-7, "t={b}, joint {j}");
            }
        }
        // Periodic: the end of the period meets its start.
        let end = pick_and_place_at(20.0 - 1e-9);
        let start = pick_and_place_at(0.0);
        assert!((end[0] - start[0]).abs() <= 1e-12 && (end[1] - start[1]).abs() <= 1e-12);
    }

    #[test]
    fn other_periods_scale_the_timetable() {
        // A 40 s period at 0.05 s: sample 2k there is sample k of the 20 s timetable.
        for k in [0u64, 21, 100, 180, 300, 399] {
            let a = pick_and_place(2 * k, 0.05, 40.0);
            let b = pick_and_place(k, 0.05, 20.0);
            assert!(
                (a[0] - b[0]).abs() <= 1e-9 && (a[1] - b[1]).abs() <= 1e-9,
                "k={k}"
            );
        }
        // Ts = 0.1 s with the default period: N = 200, sample k is t = 0.1 k.
        let a = pick_and_place(50, 0.1, 20.0);
        let b = pick_and_place(100, 0.05, 20.0);
        assert!((a[0] - b[0]).abs() <= 1e-9);
        assert_eq!(pick_and_place(7, 0.1, 20.0), pick_and_place(207, 0.1, 20.0));
    }
}
