//! The parameter ↔ configuration map: one table ([`PARAMS`]) of the controller parameters
//! a user sets by name (the PrcController FMU's variables, `cosim analyze --set`, the
//! study's configurations) with type, range, default and description, and the maps
//! between a set of values ([`ParamSet`]) and a [`ControllerConfig`], including the
//! integer codes of the enumerations (`internal_model`, `observer_weighting`,
//! `laguerre_n`, `observer`).
//!
//! No FMI here: the FMU builds its variable entries from [`PARAMS`] and assigns the value
//! references. The limits are per channel: [`PARAMS`] holds those of the two-channel arm
//! (`u1_min`, …, `y2_max`); [`limit_params`] gives them for any p outputs × m inputs
//! (channels 1–2 as in [`PARAMS`]) and [`channel_limits`] reads them back by name.
#![warn(missing_docs)]

use crate::constraints::Limits;
use crate::controller::{ConfigError, ControllerConfig, MAX_DESIGN_DELAY};
use crate::internal_model::InternalModelForm;
use crate::mpc::InputBasis;
use crate::observer::{ObserverForm, ObserverWeighting};

/// "No limit": any |limit| ≥ 1e300 (or ±inf) means unconstrained (docs/interface.md §5).
pub const NO_LIMIT: f64 = 1e300;
/// Largest Np, Nc and harmonics K: the design's memory and time grow with Np·Nc and with
/// (2K+1)³. At Np = 2000, Nc = 100 it takes 0.8 s and 360 MB, at K = 100 (modal) about
/// 2 s, while Np = Nc = 2000 took 27 s and 6 GB, K = 200 18 s, and the former bounds
/// (10000, 100000) would exhaust the host's memory or never finish.
pub const MAX_NP: f64 = 2000.0;
/// See [`MAX_NP`].
pub const MAX_NC: f64 = 100.0;
/// See [`MAX_NP`].
pub const MAX_HARMONICS: f64 = 100.0;

/// A parameter value, typed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A real number.
    Real(f64),
    /// An integer (counts and enumeration codes).
    Integer(i32),
    /// A flag.
    Boolean(bool),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Integer(i) => write!(f, "{i}"),
            Value::Boolean(b) => write!(f, "{b}"),
        }
    }
}

/// One parameter: its name (the FMU variable name), default (which fixes the type),
/// admissible range (checked on every set), unit and one-line description.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    /// Name.
    pub name: &'static str,
    /// Default value (the paper's Table 1 where it has one).
    pub default: Value,
    /// Closed range [min, max] (Integer and Real), if any.
    pub range: Option<(f64, f64)>,
    /// Unit (`s`, `deg`), if any.
    pub unit: Option<&'static str>,
    /// One-line description.
    pub description: &'static str,
}

impl Param {
    /// An operating limit (`u1_min` … `y2_max`, `constrain_all_moves`): the constrained
    /// move only, not the linear design.
    pub fn is_limit(&self) -> bool {
        self.name.ends_with("_min") || self.name.ends_with("_max") || self.name == LIMIT_ALL
    }
}

const LIMIT_ALL: &str = "constrain_all_moves";

const fn real(name: &'static str, default: f64, description: &'static str) -> Param {
    Param {
        name,
        default: Value::Real(default),
        range: None,
        unit: None,
        description,
    }
}

const fn int(name: &'static str, default: i32, lo: f64, hi: f64, d: &'static str) -> Param {
    Param {
        name,
        default: Value::Integer(default),
        range: Some((lo, hi)),
        unit: None,
        description: d,
    }
}

const fn boolean(name: &'static str, default: bool, description: &'static str) -> Param {
    Param {
        name,
        default: Value::Boolean(default),
        range: None,
        unit: None,
        description,
    }
}

const fn with_unit(mut p: Param, unit: &'static str) -> Param {
    p.unit = Some(unit);
    p
}

/// Index of each parameter in [`PARAMS`].
#[allow(missing_docs)]
pub mod id {
    pub const TS: usize = 0;
    pub const NP: usize = 1;
    pub const NC: usize = 2;
    pub const RC: usize = 3;
    pub const ROB: usize = 4;
    pub const PERIOD: usize = 5;
    pub const HARMONICS: usize = 6;
    pub const INTERNAL_MODEL: usize = 7;
    pub const START_AT_REST: usize = 8;
    pub const U1_MIN: usize = 9;
    pub const U1_MAX: usize = 10;
    pub const U2_MIN: usize = 11;
    pub const U2_MAX: usize = 12;
    pub const DU1_MAX: usize = 13;
    pub const DU2_MAX: usize = 14;
    pub const Y1_MIN: usize = 15;
    pub const Y1_MAX: usize = 16;
    pub const Y2_MIN: usize = 17;
    pub const Y2_MAX: usize = 18;
    pub const CONSTRAIN_ALL_MOVES: usize = 19;
    pub const OBSERVER_WEIGHTING: usize = 20;
    pub const WEIGHT_EXPONENT: usize = 21;
    pub const LAGUERRE_A: usize = 22;
    pub const LAGUERRE_N: usize = 23;
    pub const START_PERIODIC: usize = 24;
    pub const DESIGN_DELAY: usize = 25;
    pub const OBSERVER: usize = 26;
}

/// Number of parameters in [`PARAMS`].
pub const N_PARAMS: usize = 27;

/// The parameter table, indexed by [`id`].
pub const PARAMS: [Param; N_PARAMS] = [
    with_unit(real("Ts", 0.05, "Sampling interval (> 0)"), "s"),
    int("Np", 20, 1.0, MAX_NP, "Prediction horizon (>= Nc)"),
    int(
        "Nc",
        6,
        1.0,
        MAX_NC,
        "Control horizon (number of future moves, 1..Np)",
    ),
    real("rc", 0.1, "MPC input weight, R = rc*I (> 0)"),
    real(
        "rob",
        10000.0,
        "Observer measurement weight, Rob = rob*I (> 0)",
    ),
    with_unit(
        real(
            "period",
            20.0,
            "Period of the reference/disturbance; period/Ts must be a whole number",
        ),
        "s",
    ),
    int(
        "harmonics",
        2,
        1.0,
        MAX_HARMONICS,
        "Number K of harmonics in the internal model D (2*K+1 < period/Ts)",
    ),
    int(
        "internal_model",
        0,
        0.0,
        1.0,
        "Internal-model realization: 0 companion (paper eq. 5), 1 modal",
    ),
    boolean(
        "start_at_rest",
        true,
        "Start the observer at rest at the reference (z^(0) = [0; xi*], u(-1) = u*)",
    ),
    real("u1_min", -NO_LIMIT, "Lower limit of u1 (<= -1e300: none)"),
    real("u1_max", NO_LIMIT, "Upper limit of u1 (>= 1e300: none)"),
    real("u2_min", -NO_LIMIT, "Lower limit of u2 (<= -1e300: none)"),
    real("u2_max", NO_LIMIT, "Upper limit of u2 (>= 1e300: none)"),
    real(
        "du1_max",
        NO_LIMIT,
        "Rate limit |u1(k) - u1(k-1)| (>= 1e300: none)",
    ),
    real(
        "du2_max",
        NO_LIMIT,
        "Rate limit |u2(k) - u2(k-1)| (>= 1e300: none)",
    ),
    with_unit(
        real(
            "y1_min",
            -NO_LIMIT,
            "Lower limit of predicted y1 over Np (<= -1e300: none)",
        ),
        "deg",
    ),
    with_unit(
        real(
            "y1_max",
            NO_LIMIT,
            "Upper limit of predicted y1 over Np (>= 1e300: none)",
        ),
        "deg",
    ),
    with_unit(
        real(
            "y2_min",
            -NO_LIMIT,
            "Lower limit of predicted y2 over Np (<= -1e300: none)",
        ),
        "deg",
    ),
    with_unit(
        real(
            "y2_max",
            NO_LIMIT,
            "Upper limit of predicted y2 over Np (>= 1e300: none)",
        ),
        "deg",
    ),
    boolean(
        LIMIT_ALL,
        false,
        "Apply the amplitude limits to all Nc moves (with the predicted disturbance)",
    ),
    int(
        "observer_weighting",
        0,
        0.0,
        1.0,
        "0 Qob = I (paper), 1 harmonic weighting (robust mode, needs internal_model = 1)",
    ),
    real(
        "weight_exponent",
        1.0,
        "Exponent p of the harmonic weighting w_k = 1/k^p",
    ),
    real(
        "laguerre_a",
        0.0,
        "Pole a in [0, 1) of the Laguerre functions of the future moves (with laguerre_n > 0)",
    ),
    int(
        "laguerre_n",
        0,
        0.0,
        10000.0,
        "Laguerre functions per input (Wang 2009); 0 = the paper's pulse basis with Nc moves",
    ),
    boolean(
        "start_periodic",
        false,
        "Start the observer and u(-1) on the periodic steady state of the design model's loop for the built-in reference (needs reference_source = 0, start_at_rest = true)",
    ),
    int(
        "design_delay",
        0,
        0.0,
        MAX_DESIGN_DELAY as f64,
        "Samples d of input delay in the design model (0..100): design for a plant dead time of d*Ts",
    ),
    int(
        "observer",
        0,
        0.0,
        1.0,
        "0 full-order predictor observer (eq. 19), 1 reduced-order disturbance observer (eqs. 9-13 on the steady-state map Cm*Pi; plant transient from the model, needs a stable model)",
    ),
];

/// The index in [`PARAMS`] of the parameter `name`.
pub fn index(name: &str) -> Option<usize> {
    PARAMS.iter().position(|p| p.name == name)
}

/// `internal_model` code → form: 0 companion, 1 modal.
pub fn form_from_code(code: i32) -> Result<InternalModelForm, ConfigError> {
    match code {
        0 => Ok(InternalModelForm::Companion),
        1 => Ok(InternalModelForm::Modal),
        _ => Err(ConfigError::invalid(
            "internal_model",
            code,
            "0 (companion) or 1 (modal)",
        )),
    }
}

/// `observer_weighting` code and `weight_exponent` → weighting: 0 identity (paper),
/// 1 harmonic (docs/interface.md §7; the exponent must be finite).
pub fn weighting_from_code(code: i32, exponent: f64) -> Result<ObserverWeighting, ConfigError> {
    match code {
        0 => Ok(ObserverWeighting::Identity),
        1 if exponent.is_finite() => Ok(ObserverWeighting::Harmonic { exponent }),
        1 => Err(ConfigError::invalid(
            "weight_exponent",
            exponent,
            "a finite real number",
        )),
        _ => Err(ConfigError::invalid(
            "observer_weighting",
            code,
            "0 (identity, paper) or 1 (harmonic, needs internal_model = 1)",
        )),
    }
}

/// `laguerre_n` and `laguerre_a` → basis: n = 0 the pulse basis of eq. 16 with Nc moves
/// (a must then be 0), n ≥ 1 that many Laguerre functions per input with pole a ∈ [0, 1)
/// (Wang 2009).
pub fn basis_from_code(n: i32, a: f64) -> Result<InputBasis, ConfigError> {
    match n {
        0 if a == 0.0 => Ok(InputBasis::Pulse),
        0 => Err(ConfigError::invalid(
            "laguerre_a",
            a,
            "0 while laguerre_n = 0 (the pulse basis); set laguerre_n >= 1 for Laguerre functions",
        )),
        n if n > 0 && (0.0..1.0).contains(&a) => Ok(InputBasis::Laguerre {
            a,
            terms: n as usize,
        }),
        n if n > 0 => Err(ConfigError::invalid("laguerre_a", a, "in [0, 1)")),
        _ => Err(ConfigError::invalid(
            "laguerre_n",
            n,
            ">= 0 (0 = pulse basis with Nc moves, N >= 1 Laguerre functions per input)",
        )),
    }
}

/// `observer` code → observer: 0 full-order predictor (eq. 19), 1 reduced-order (eqs.
/// 20–21 in the form that tracks, [`crate::reduced_observer`]).
pub fn observer_from_code(code: i32) -> Result<ObserverForm, ConfigError> {
    match code {
        0 => Ok(ObserverForm::Full),
        1 => Ok(ObserverForm::Reduced),
        _ => Err(ConfigError::invalid(
            "observer",
            code,
            "0 (full-order) or 1 (reduced-order)",
        )),
    }
}

/// A limit in the parameter convention (|x| ≥ [`NO_LIMIT`] means none) → ±inf or x.
pub fn limit_from_param(x: f64) -> f64 {
    if x.abs() >= NO_LIMIT {
        x.signum() * f64::INFINITY
    } else {
        x
    }
}

fn limit_to_param(x: f64) -> f64 {
    if x.is_infinite() {
        x.signum() * NO_LIMIT
    } else {
        x
    }
}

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

/// One value for every parameter of [`PARAMS`] (by index), defaults first.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSet {
    values: [Value; N_PARAMS],
}

impl Default for ParamSet {
    fn default() -> Self {
        Self {
            values: PARAMS.map(|p| p.default),
        }
    }
}

fn type_name(v: Value) -> &'static str {
    match v {
        Value::Real(_) => "a Real",
        Value::Integer(_) => "an Integer",
        Value::Boolean(_) => "a Boolean",
    }
}

impl ParamSet {
    /// The value of parameter `i` (an [`id`]).
    pub fn get(&self, i: usize) -> Value {
        self.values[i]
    }

    /// All values, in the order of [`PARAMS`].
    pub fn values(&self) -> &[Value; N_PARAMS] {
        &self.values
    }

    /// Sets parameter `i` (an [`id`]), checking its type and range.
    pub fn set(&mut self, i: usize, v: Value) -> Result<(), ConfigError> {
        let p = &PARAMS[i];
        if std::mem::discriminant(&v) != std::mem::discriminant(&p.default) {
            return Err(ConfigError::invalid(p.name, v, type_name(p.default)));
        }
        let x = match v {
            Value::Real(x) => x,
            Value::Integer(i) => f64::from(i),
            Value::Boolean(_) => 0.0,
        };
        if let Some((lo, hi)) = p.range
            && !(lo..=hi).contains(&x)
        {
            return Err(ConfigError::invalid(p.name, v, format!("in {lo}..={hi}")));
        }
        self.values[i] = v;
        Ok(())
    }

    /// Parses `text` as the type of parameter `name` and sets it; `Ok(false)` if there is
    /// no such parameter. Integers accept a whole real (`40`, `4e1`), Booleans
    /// `true`/`false`/`1`/`0`.
    pub fn set_str(&mut self, name: &str, text: &str) -> Result<bool, ConfigError> {
        let Some(i) = index(name) else {
            return Ok(false);
        };
        let t = text.trim();
        let bad = |what: &str| ConfigError::invalid(name, format!("{t:?}"), what);
        let v = match PARAMS[i].default {
            Value::Real(_) => Value::Real(t.parse().map_err(|_| bad("a number"))?),
            Value::Integer(_) => {
                let x: f64 = t.parse().map_err(|_| bad("an integer"))?;
                if x.fract() != 0.0 || x.abs() > 1e9 {
                    return Err(bad("an integer"));
                }
                Value::Integer(x as i32)
            }
            Value::Boolean(_) => Value::Boolean(match t {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err(bad("true or false")),
            }),
        };
        self.set(i, v)?;
        Ok(true)
    }

    fn r(&self, i: usize) -> f64 {
        match self.values[i] {
            Value::Real(x) => x,
            _ => unreachable!("typed by set"),
        }
    }

    fn i(&self, i: usize) -> i32 {
        match self.values[i] {
            Value::Integer(x) => x,
            _ => unreachable!("typed by set"),
        }
    }

    fn b(&self, i: usize) -> bool {
        match self.values[i] {
            Value::Boolean(x) => x,
            _ => unreachable!("typed by set"),
        }
    }

    fn count(&self, i: usize) -> Result<usize, ConfigError> {
        let v = self.i(i);
        usize::try_from(v).map_err(|_| ConfigError::invalid(PARAMS[i].name, v, ">= 0"))
    }

    /// The configuration (not yet validated: [`ControllerConfig::validate`]); the codes
    /// are decoded with [`form_from_code`], [`weighting_from_code`], [`basis_from_code`]
    /// and [`observer_from_code`], the limits with [`limit_from_param`].
    pub fn to_config(&self) -> Result<ControllerConfig, ConfigError> {
        use id::*;
        let lim = |i| limit_from_param(self.r(i));
        Ok(ControllerConfig {
            ts: self.r(TS),
            np: self.count(NP)?,
            nc: self.count(NC)?,
            rc: self.r(RC),
            rob: self.r(ROB),
            period: self.r(PERIOD),
            harmonics: self.count(HARMONICS)?,
            form: form_from_code(self.i(INTERNAL_MODEL))?,
            weighting: weighting_from_code(self.i(OBSERVER_WEIGHTING), self.r(WEIGHT_EXPONENT))?,
            limits: Limits {
                u_min: vec![lim(U1_MIN), lim(U2_MIN)],
                u_max: vec![lim(U1_MAX), lim(U2_MAX)],
                du_max: vec![lim(DU1_MAX), lim(DU2_MAX)],
                y_min: vec![lim(Y1_MIN), lim(Y2_MIN)],
                y_max: vec![lim(Y1_MAX), lim(Y2_MAX)],
                all_moves: self.b(CONSTRAIN_ALL_MOVES),
            },
            basis: basis_from_code(self.i(LAGUERRE_N), self.r(LAGUERRE_A))?,
            start_at_rest: self.b(START_AT_REST),
            start_periodic: self.b(START_PERIODIC),
            design_delay: self.count(DESIGN_DELAY)?,
            observer: observer_from_code(self.i(OBSERVER))?,
        })
    }

    /// The values that give `c` (the inverse of [`ParamSet::to_config`] for a
    /// two-channel configuration; unset limit entries are none, the weight exponent of the
    /// identity weighting and the Laguerre pole of the pulse basis are their defaults).
    pub fn from_config(c: &ControllerConfig) -> Self {
        use id::*;
        let mut s = Self::default();
        let v = &mut s.values;
        v[TS] = Value::Real(c.ts);
        let count = |n: usize| Value::Integer(i32::try_from(n).unwrap_or(i32::MAX));
        v[NP] = count(c.np);
        v[NC] = count(c.nc);
        v[RC] = Value::Real(c.rc);
        v[ROB] = Value::Real(c.rob);
        v[PERIOD] = Value::Real(c.period);
        v[HARMONICS] = count(c.harmonics);
        v[INTERNAL_MODEL] = Value::Integer(match c.form {
            InternalModelForm::Companion => 0,
            InternalModelForm::Modal => 1,
        });
        v[START_AT_REST] = Value::Boolean(c.start_at_rest);
        let l = &c.limits;
        let entry = |x: &[f64], j: usize, none: f64| {
            Value::Real(limit_to_param(x.get(j).copied().unwrap_or(none)))
        };
        let inf = f64::INFINITY;
        for j in 0..2 {
            v[U1_MIN + 2 * j] = entry(&l.u_min, j, -inf);
            v[U1_MAX + 2 * j] = entry(&l.u_max, j, inf);
            v[DU1_MAX + j] = entry(&l.du_max, j, inf);
            v[Y1_MIN + 2 * j] = entry(&l.y_min, j, -inf);
            v[Y1_MAX + 2 * j] = entry(&l.y_max, j, inf);
        }
        v[CONSTRAIN_ALL_MOVES] = Value::Boolean(l.all_moves);
        if let ObserverWeighting::Harmonic { exponent } = c.weighting {
            v[OBSERVER_WEIGHTING] = Value::Integer(1);
            v[WEIGHT_EXPONENT] = Value::Real(exponent);
        }
        if let InputBasis::Laguerre { a, terms } = c.basis {
            v[LAGUERRE_N] = count(terms);
            v[LAGUERRE_A] = Value::Real(a);
        }
        v[START_PERIODIC] = Value::Boolean(c.start_periodic);
        v[DESIGN_DELAY] = count(c.design_delay);
        v[OBSERVER] = Value::Integer(match c.observer {
            ObserverForm::Full => 0,
            ObserverForm::Reduced => 1,
        });
        s
    }

    /// `name=value` for every parameter that differs from its default, in table order.
    pub fn changed(&self) -> Vec<(&'static str, Value)> {
        PARAMS
            .iter()
            .zip(&self.values)
            .filter(|(p, v)| p.default != **v)
            .map(|(p, v)| (p.name, *v))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_match_the_table() {
        use id::*;
        for (i, name) in [
            (TS, "Ts"),
            (INTERNAL_MODEL, "internal_model"),
            (START_AT_REST, "start_at_rest"),
            (U1_MIN, "u1_min"),
            (DU2_MAX, "du2_max"),
            (Y2_MAX, "y2_max"),
            (CONSTRAIN_ALL_MOVES, "constrain_all_moves"),
            (LAGUERRE_N, "laguerre_n"),
            (DESIGN_DELAY, "design_delay"),
            (OBSERVER, "observer"),
        ] {
            assert_eq!(PARAMS[i].name, name);
            assert_eq!(index(name), Some(i));
        }
    }

    #[test]
    fn defaults_are_table1_and_round_trip() {
        // The defaults are Table 1 with explicit "no limit" entries (±inf per channel).
        let d = ParamSet::default().to_config().unwrap();
        assert_eq!(d.limits.u_max, vec![f64::INFINITY; 2]);
        assert_eq!(
            ControllerConfig {
                limits: Limits::none(),
                ..d
            },
            ControllerConfig::default()
        );
        for c in [
            ControllerConfig::default(),
            ControllerConfig::robust(),
            ControllerConfig {
                observer: ObserverForm::Reduced,
                basis: InputBasis::Laguerre { a: 0.5, terms: 3 },
                limits: Limits {
                    du_max: vec![2.0, 3.0],
                    ..Limits::none()
                },
                ..ControllerConfig::modal(5)
            },
        ] {
            let back = ParamSet::from_config(&c).to_config().unwrap();
            if !c.limits.du_max.is_empty() {
                assert_eq!(back.limits.du_max, c.limits.du_max);
            }
            assert_eq!(
                ControllerConfig {
                    limits: c.limits.clone(),
                    ..back
                },
                c
            );
        }
        assert!(ParamSet::default().changed().is_empty());
    }

    #[test]
    fn limit_params_of_2x2_are_those_of_the_table_and_grow_by_channel() {
        // The 2×2 list is the table's limit block in its order, with its descriptions.
        let two = limit_params(2, 2);
        let table: Vec<&Param> = PARAMS[id::U1_MIN..=id::Y2_MAX].iter().collect();
        assert_eq!(two.len(), table.len());
        for (l, p) in two.iter().zip(&table) {
            assert_eq!(l.name, p.name);
            assert_eq!(l.kind.description(l.channel), p.description);
            assert_eq!(Value::Real(l.kind.default_value()), p.default);
        }
        // 2 outputs × 3 inputs: three u pairs, three rates, two y pairs.
        let names: Vec<String> = limit_params(2, 3).into_iter().map(|l| l.name).collect();
        assert_eq!(
            names,
            [
                "u1_min", "u1_max", "u2_min", "u2_max", "u3_min", "u3_max", "du1_max", "du2_max",
                "du3_max", "y1_min", "y1_max", "y2_min", "y2_max"
            ]
        );
        // Read back by name: a limit given on u3 only.
        let l = channel_limits(2, 3, false, |n| {
            if n == "u3_max" {
                4.0
            } else if n.ends_with("_min") {
                -NO_LIMIT
            } else {
                NO_LIMIT
            }
        });
        assert_eq!(l.u_max, [f64::INFINITY, f64::INFINITY, 4.0]);
        assert_eq!(l.y_min, [f64::NEG_INFINITY; 2]);
        assert_eq!(l.du_max.len(), 3);
    }

    #[test]
    fn set_checks_type_range_and_codes() {
        let mut s = ParamSet::default();
        assert_eq!(s.set_str("harmonics", "40"), Ok(true));
        assert_eq!(s.set_str("nope", "1"), Ok(false));
        assert_eq!(s.set_str("Np", "1.5").unwrap_err().name, "Np");
        assert_eq!(s.set_str("Np", "0").unwrap_err().name, "Np");
        assert_eq!(
            s.set_str("start_at_rest", "maybe").unwrap_err().name,
            "start_at_rest"
        );
        assert_eq!(s.set(id::RC, Value::Integer(1)).unwrap_err().name, "rc");
        assert_eq!(observer_from_code(2).unwrap_err().name, "observer");
        assert_eq!(form_from_code(2).unwrap_err().name, "internal_model");
        assert_eq!(
            weighting_from_code(1, f64::NAN).unwrap_err().name,
            "weight_exponent"
        );
        assert_eq!(basis_from_code(0, 0.5).unwrap_err().name, "laguerre_a");
        s.set_str("observer", "1").unwrap();
        assert_eq!(s.to_config().unwrap().observer, ObserverForm::Reduced);
        assert_eq!(s.changed().len(), 2);
    }
}
