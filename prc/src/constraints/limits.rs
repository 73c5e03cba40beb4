//! The operating limits of sec. 3.1 as the user gives them (per channel, ±1e300 or ±∞ for
//! "no limit") and their validation; [`super::ConstrainedMpc`] turns them into QP rows.

use crate::controller::ConfigError;

/// Magnitude from which a limit means "no limit" (the FMU parameters' default ±1e300).
pub const NO_LIMIT: f64 = 1e300;

/// `true` if `v` is an active limit (finite and |v| < 1e300).
pub fn is_limit(v: f64) -> bool {
    v.is_finite() && v.abs() < NO_LIMIT
}

/// Operating limits per channel (sec. 3.1). An empty vector means "no limit on any
/// channel"; otherwise a vector has one entry per input (u, Δu) or output (y). Entries
/// with |value| ≥ 1e300 or ±∞ are "no limit".
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Limits {
    /// umin per input (`u1_min`, …).
    pub u_min: Vec<f64>,
    /// umax per input (`u1_max`, …).
    pub u_max: Vec<f64>,
    /// Δumax per input (`du1_max`, …), > 0; the rate limit is symmetric.
    pub du_max: Vec<f64>,
    /// ymin per output (`y1_min`, …), on r + predicted error over Np.
    pub y_min: Vec<f64>,
    /// ymax per output (`y1_max`, …).
    pub y_max: Vec<f64>,
    /// Apply the amplitude limits to all Nc moves, not only the first (`constrain_all_moves`).
    pub all_moves: bool,
}

fn entry(v: &[f64], i: usize) -> f64 {
    v.get(i).copied().unwrap_or(f64::INFINITY)
}

/// Lower limit of channel i as a float with −∞ for "none".
pub(super) fn lower(v: &[f64], i: usize) -> f64 {
    let x = entry(v, i);
    if is_limit(x) { x } else { f64::NEG_INFINITY }
}

/// Upper limit of channel i as a float with +∞ for "none".
pub(super) fn upper(v: &[f64], i: usize) -> f64 {
    let x = entry(v, i);
    if is_limit(x) { x } else { f64::INFINITY }
}

impl Limits {
    /// No limits at all.
    pub fn none() -> Self {
        Self::default()
    }

    /// Checks the limits for `m` inputs and `p` outputs: lengths (empty or one per
    /// channel) and [`Limits::validate_values`]. Errors name the FMU variable (`u1_min`, …).
    pub fn validate(&self, m: usize, p: usize) -> Result<(), ConfigError> {
        let check_len = |v: &[f64], len: usize, what: &str| {
            if v.is_empty() || v.len() == len {
                Ok(())
            } else {
                Err(ConfigError::invalid(
                    what,
                    format!("{} values", v.len()),
                    format!("empty (no limits) or one value per channel ({len})"),
                ))
            }
        };
        check_len(&self.u_min, m, "u_min")?;
        check_len(&self.u_max, m, "u_max")?;
        check_len(&self.du_max, m, "du_max")?;
        check_len(&self.y_min, p, "y_min")?;
        check_len(&self.y_max, p, "y_max")?;
        self.validate_values()
    }

    /// Checks the values: no NaN, min < max where both are limits, Δumax > 0 (a NaN, zero
    /// or negative rate limit is an error; +∞ / 1e300 is "no limit").
    pub fn validate_values(&self) -> Result<(), ConfigError> {
        let pairs = [
            ("u", &self.u_min, &self.u_max),
            ("y", &self.y_min, &self.y_max),
        ];
        for (sym, lo, hi) in pairs {
            for i in 0..lo.len().max(hi.len()) {
                let lname = format!("{sym}{}_min", i + 1);
                let hname = format!("{sym}{}_max", i + 1);
                if lo.get(i).is_some_and(|v| v.is_nan()) {
                    return Err(ConfigError::invalid(
                        &lname,
                        f64::NAN,
                        "a number (±1e300 = no limit)",
                    ));
                }
                if hi.get(i).is_some_and(|v| v.is_nan()) {
                    return Err(ConfigError::invalid(
                        &hname,
                        f64::NAN,
                        "a number (±1e300 = no limit)",
                    ));
                }
                let (l, h) = (lower(lo, i), upper(hi, i));
                if l.is_finite() && h.is_finite() && l >= h {
                    return Err(ConfigError::invalid(&lname, l, format!("< {hname} = {h}")));
                }
            }
        }
        for (i, &d) in self.du_max.iter().enumerate() {
            if d.is_nan() || d <= 0.0 {
                return Err(ConfigError::invalid(
                    &format!("du{}_max", i + 1),
                    d,
                    "> 0 (1e300 = no limit)",
                ));
            }
        }
        Ok(())
    }

    /// `true` if any limit is active for `m` inputs / `p` outputs.
    pub fn any(&self, m: usize, p: usize) -> bool {
        (0..m).any(|i| {
            is_limit(entry(&self.u_min, i))
                || is_limit(entry(&self.u_max, i))
                || is_limit(entry(&self.du_max, i))
        }) || (0..p).any(|i| is_limit(entry(&self.y_min, i)) || is_limit(entry(&self.y_max, i)))
    }
}
