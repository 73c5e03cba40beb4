//! The per-channel limit parameters of a p×m controller.

use super::*;

/// The five per-channel limits: amplitude and rate on input j, amplitude on output i.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitKind {
    /// `u<j>_min`.
    UMin,
    /// `u<j>_max`.
    UMax,
    /// `du<j>_max`.
    DuMax,
    /// `y<i>_min` (on the predicted outputs over Np).
    YMin,
    /// `y<i>_max`.
    YMax,
}

impl LimitKind {
    /// All kinds, in the order of [`PARAMS`] (u min/max pairs, rates, y min/max pairs).
    pub const ALL: [LimitKind; 5] = [
        LimitKind::UMin,
        LimitKind::UMax,
        LimitKind::DuMax,
        LimitKind::YMin,
        LimitKind::YMax,
    ];

    /// The parameter name of channel `ch` (1-based): `u3_min`, `du3_max`, `y3_max`, …
    pub fn name(self, ch: usize) -> String {
        match self {
            LimitKind::UMin => format!("u{ch}_min"),
            LimitKind::UMax => format!("u{ch}_max"),
            LimitKind::DuMax => format!("du{ch}_max"),
            LimitKind::YMin => format!("y{ch}_min"),
            LimitKind::YMax => format!("y{ch}_max"),
        }
    }

    /// Whether the limit is on an output (else on an input).
    pub fn on_output(self) -> bool {
        matches!(self, LimitKind::YMin | LimitKind::YMax)
    }

    /// Its default: no limit (−[`NO_LIMIT`] for the lower ones).
    pub fn default_value(self) -> f64 {
        match self {
            LimitKind::UMin | LimitKind::YMin => -NO_LIMIT,
            _ => NO_LIMIT,
        }
    }

    /// The one-line description of channel `ch`, in the words of [`PARAMS`].
    pub fn description(self, ch: usize) -> String {
        match self {
            LimitKind::UMin => format!("Lower limit of u{ch} (<= -1e300: none)"),
            LimitKind::UMax => format!("Upper limit of u{ch} (>= 1e300: none)"),
            LimitKind::DuMax => {
                format!("Rate limit |u{ch}(k) - u{ch}(k-1)| (>= 1e300: none)")
            }
            LimitKind::YMin => {
                format!("Lower limit of predicted y{ch} over Np (<= -1e300: none)")
            }
            LimitKind::YMax => {
                format!("Upper limit of predicted y{ch} over Np (>= 1e300: none)")
            }
        }
    }
}

/// One per-channel limit parameter of a p×m controller.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitParam {
    /// Which limit.
    pub kind: LimitKind,
    /// The channel, 1-based (an input for u and du, an output for y).
    pub channel: usize,
    /// Its name, [`LimitKind::name`].
    pub name: String,
}

/// The limit parameters of a controller with `p` outputs and `m` inputs, grouped as in
/// [`PARAMS`]: `u<j>_min`, `u<j>_max` for j = 1..m, then `du<j>_max`, then `y<i>_min`,
/// `y<i>_max` for i = 1..p. For p = m = 2 these are exactly the limits of [`PARAMS`].
pub fn limit_params(p: usize, m: usize) -> Vec<LimitParam> {
    let groups: [(&[LimitKind], usize); 3] = [
        (&[LimitKind::UMin, LimitKind::UMax], m),
        (&[LimitKind::DuMax], m),
        (&[LimitKind::YMin, LimitKind::YMax], p),
    ];
    groups
        .iter()
        .flat_map(|&(kinds, n)| {
            (1..=n).flat_map(move |ch| {
                kinds.iter().map(move |&kind| LimitParam {
                    kind,
                    channel: ch,
                    name: kind.name(ch),
                })
            })
        })
        .collect()
}

/// The [`Limits`] of a p×m controller from the per-channel limit parameters, each read by
/// name with `get` (in the parameter convention, [`limit_from_param`]).
pub fn channel_limits(p: usize, m: usize, all_moves: bool, get: impl Fn(&str) -> f64) -> Limits {
    let read = |kind: LimitKind, n: usize| -> Vec<f64> {
        (1..=n)
            .map(|ch| limit_from_param(get(&kind.name(ch))))
            .collect()
    };
    Limits {
        u_min: read(LimitKind::UMin, m),
        u_max: read(LimitKind::UMax, m),
        du_max: read(LimitKind::DuMax, m),
        y_min: read(LimitKind::YMin, p),
        y_max: read(LimitKind::YMax, p),
        all_moves,
    }
}
