//! Property testing of FMI call sequences on the packaged binaries: the shipped pair and
//! the generated Arm pair ([`Pair::ARM_SIZED`]). Not on pairs of other sizes: the
//! documented parameter rules and alternatives of `sequence_rules` are the arm's (two
//! saturations `u1_sat`, `u2_sat`, the model file `arm.toml`).
//!
//! proptest generates sequences of FMI calls with random arguments (valid and invalid
//! value references, NaN / inf / huge values, random communication points and step
//! sizes, FMU-state get/set/free/serialize round trips with and without corruption,
//! reset, terminate, free + re-instantiate, debug logging, status queries, the
//! unsupported functions). Each sequence runs against a reference model of the FMI 2.0
//! co-simulation state machine and of the variable table (read from the committed
//! modelDescription.xml, or the archive's for a generated FMU), which predicts the
//! status of every call:
//!
//! * a call illegal in the current state is `fmi2Error` and changes nothing;
//! * a legal call with arguments the FMU must refuse (unknown or mistyped value
//!   references, variables the FMI 2.0 table (§2.2.7) does not let be set in the state,
//!   fixed parameters after initialization, non-finite inputs,
//!   out-of-range or NaN parameters, bad step sizes or communication points, steps past
//!   the stop time, corrupted serialized states, NULL FMU states) is `fmi2Error` and
//!   changes nothing;
//! * fmi2ExitInitializationMode, and a getter in initialization mode (which brings the
//!   calculated values up to date), is `fmi2Error` exactly when the parameters break a
//!   documented rule (`sequence_rules::init_refusal`: a bad value in its declared range,
//!   or a combination such as Nc > Np, period/Ts not whole, observer_weighting = 1 with
//!   the companion form); a failed initialization leaves the FMU in Error. Parameters are
//!   set to their start values, documented alternatives, values initialization refuses
//!   and values the setter refuses; inputs to finite values up to 1e6 (or non-finite
//!   ones, refused), so a step with valid arguments is `fmi2OK`;
//! * anything else is `fmi2OK`;
//! * every `fmi2Error` comes with a logged error naming the function; nothing is ever
//!   `fmi2Fatal`, `fmi2Warning` only from the controller's QP fallback;
//! * values read back equal the values set (bit for bit), outputs are finite after a
//!   successful step, `fmi2LastSuccessfulTime` is the FMU time;
//! * no crash (the process survives) and no hang (a watchdog ends the run).
//!
//! The seed is fixed, so a run is reproducible; a failing sequence is shrunk by proptest
//! and printed. `harness = false` so the number of calls is printed.

use std::ptr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use fmu_conformance::*;

mod sequence_rules;
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use sequence_rules::{init_refusal, parameter_value, settable};

/// Sequences per FMU and run.
const CASES: u32 = 256;
/// Ops per sequence.
const LEN: std::ops::Range<usize> = 120..260;
/// Minimum FMI calls per FMU and run.
const MIN_CALLS: usize = 10_000;
const SEED: [u8; 32] = *b"prc-fmu reliability sequences 01";
const SLOTS: u8 = 4;

static CALLS: AtomicUsize = AtomicUsize::new(0);
/// Successful steps, initializations, failed initializations, restores, round trips.
static STATS: [AtomicUsize; 5] = [const { AtomicUsize::new(0) }; 5];

/// Refused initializations by the parameter the reference model blames.
static REFUSED_BY: std::sync::Mutex<std::collections::BTreeMap<&'static str, usize>> =
    std::sync::Mutex::new(std::collections::BTreeMap::new());

fn stat(i: usize) {
    STATS[i].fetch_add(1, Ordering::Relaxed);
}

fn count(n: usize) {
    CALLS.fetch_add(n, Ordering::Relaxed);
}

#[derive(Clone, Debug)]
enum Op {
    Setup { start: u8, stop: u8 },
    Enter,
    Exit,
    Terminate,
    Reset,
    SetReal(Vec<(u16, u8)>),
    SetInteger(Vec<(u16, u8)>),
    SetBoolean(Vec<(u16, bool)>),
    SetString(Vec<(u16, u8)>),
    Get(u8, Vec<u16>),
    Step { t: u8, h: u8 },
    GetState(u8),
    SetState(u8),
    FreeState(u8),
    RoundTrip { slot: u8, corrupt: Option<u16> },
    Reinstantiate { resources: bool },
    DebugLogging(bool),
    Status(u8),
    Unsupported(u8),
}

fn op() -> impl Strategy<Value = Op> {
    let vals = || vec((any::<u16>(), any::<u8>()), 0..4);
    prop_oneof![
        3 => (any::<u8>(), any::<u8>()).prop_map(|(start, stop)| Op::Setup { start, stop }),
        3 => Just(Op::Enter),
        3 => Just(Op::Exit),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        8 => vals().prop_map(Op::SetReal),
        3 => vals().prop_map(Op::SetInteger),
        2 => vec((any::<u16>(), any::<bool>()), 0..3).prop_map(Op::SetBoolean),
        1 => vals().prop_map(Op::SetString),
        8 => (0u8..4, vec(any::<u16>(), 0..5)).prop_map(|(t, v)| Op::Get(t, v)),
        20 => (any::<u8>(), any::<u8>()).prop_map(|(t, h)| Op::Step { t, h }),
        2 => (0..SLOTS).prop_map(Op::GetState),
        2 => (0..SLOTS).prop_map(Op::SetState),
        1 => (0..SLOTS).prop_map(Op::FreeState),
        2 => ((0..SLOTS), proptest::option::of(any::<u16>()))
            .prop_map(|(slot, corrupt)| Op::RoundTrip { slot, corrupt }),
        1 => any::<bool>().prop_map(|resources| Op::Reinstantiate { resources }),
        1 => any::<bool>().prop_map(Op::DebugLogging),
        1 => any::<u8>().prop_map(Op::Status),
        1 => any::<u8>().prop_map(Op::Unsupported),
    ]
}

/// A value as the reference model knows it.
#[derive(Clone, Debug, PartialEq)]
enum Val {
    R(u64),
    I(i32),
    B(bool),
    S(String),
}

/// The reference model of one instance.
#[derive(Clone, Debug)]
struct Ref {
    state: St,
    time: f64,
    start: f64,
    stop: Option<f64>,
    /// Values of the settable variables (parameters and inputs), by value reference.
    values: Vec<Option<Val>>,
}

impl Ref {
    fn fresh(md: &ModelDescription) -> Ref {
        let mut values = vec![None; md.vr_end() as usize];
        for v in &md.variables {
            if v.causality == "parameter" || v.causality == "input" {
                values[v.vr as usize] = Some(start_val(v));
            }
        }
        Ref {
            state: St::Instantiated,
            time: 0.0,
            start: 0.0,
            stop: None,
            values,
        }
    }

    /// The current value of the numeric or Boolean variable `name` (Booleans as 0/1).
    fn number(&self, md: &ModelDescription, name: &str) -> f64 {
        match &self.values[md.vr(name) as usize] {
            Some(Val::R(b)) => f64::from_bits(*b),
            Some(Val::I(i)) => f64::from(*i),
            Some(Val::B(b)) => f64::from(u8::from(*b)),
            _ => f64::NAN,
        }
    }

    /// The parameters fmi2ExitInitializationMode refuses now (empty: none).
    fn init_refusal(&self, fmu: &Fmu) -> Vec<&'static str> {
        let md = &fmu.md;
        let file = match md.variables.iter().find(|v| v.name == "model_file") {
            Some(v) => match &self.values[v.vr as usize] {
                Some(Val::S(s)) => s.as_str(),
                _ => "",
            },
            None => "arm.toml",
        };
        let own = own_reference_timing(fmu);
        init_refusal(fmu.which, &|name| self.number(md, name), file, own)
    }
}

/// (Ts, period) of the reference file a generated controller was made with (`reference`
/// in its `resources/generated.toml`): its `Ts` and `period` start at these values and,
/// with its own reference in use, must stay there. `None` for any other FMU.
fn own_reference_timing(fmu: &Fmu) -> Option<(f64, f64)> {
    if fmu.which != Which::Controller {
        return None;
    }
    let manifest = std::fs::read_to_string(fmu.resources_dir()?.join("generated.toml")).ok()?;
    let has_reference = manifest
        .lines()
        .any(|l| l.trim_start().starts_with("reference"));
    if !has_reference {
        return None;
    }
    let start = |name: &str| fmu.md.var(name).start_f64();
    Some((start("Ts")?, start("period")?))
}

fn start_val(v: &Var) -> Val {
    let s = v.start.as_deref().unwrap_or("");
    match v.ty {
        Ty::Real => Val::R(s.parse::<f64>().unwrap_or(0.0).to_bits()),
        Ty::Integer | Ty::Enumeration => Val::I(s.parse().unwrap_or(0)),
        Ty::Boolean => Val::B(s == "true"),
        Ty::String => Val::S(s.to_string()),
    }
}

/// A Real value for `v`: parameters from `parameter_value`; inputs finite up to 1e6 in
/// magnitude (so steps stay finite) or non-finite (refused); anything for the rest (the
/// setter refuses those whatever the value).
fn real_pool(pick: u8, v: Option<&Var>) -> f64 {
    if let Some(v) = v.filter(|v| v.causality == "parameter") {
        return parameter_value(pick, v);
    }
    let start = v.and_then(|v| v.start_f64()).unwrap_or(0.0);
    match pick % 16 {
        0..=4 => start,
        5 => start * 1.01,
        6 => 0.0,
        7 => 1.0,
        8 => -1.0,
        9 => 0.1 * f64::from(pick),
        10 => -40.0 + f64::from(pick) / 16.0,
        11 => 1e6,
        12 => -1e6,
        13 => f64::NAN,
        14 => [f64::INFINITY, f64::NEG_INFINITY][usize::from(pick / 16) % 2],
        _ => 1e-300,
    }
}

/// An Integer value for `v`: parameters from `parameter_value`, anything for the rest.
fn int_pool(pick: u8, v: Option<&Var>) -> i32 {
    if let Some(v) = v.filter(|v| v.causality == "parameter") {
        return parameter_value(pick, v) as i32;
    }
    let start = v.and_then(|v| v.start_f64()).unwrap_or(0.0) as i32;
    match pick % 6 {
        0..=2 => start,
        3 => 1,
        4 => i32::MIN,
        _ => i32::MAX,
    }
}

const STRINGS: [&str; 4] = ["arm.toml", "missing.toml", "", "ümlaut %s.toml"];

/// The variable a pick means: mostly one of type `ty`, sometimes any or an invalid one.
fn pick_vr(md: &ModelDescription, ty: Ty, pick: u16) -> u32 {
    let of_ty: Vec<&Var> = md.variables.iter().filter(|v| v.ty == ty).collect();
    if !pick.is_multiple_of(4) && !of_ty.is_empty() {
        return of_ty[(pick / 4) as usize % of_ty.len()].vr;
    }
    let n = md.variables.len();
    match (pick / 4) as usize % (n + 2) {
        i if i < n => md.variables[i].vr,
        i if i == n => md.vr_end(),
        _ => u32::MAX,
    }
}

/// Why the layer refuses setting `vr` in `state` to `x` (None: accepted).
fn refuse_set(md: &ModelDescription, state: St, vr: u32, ty: Ty, x: &Val) -> Option<&'static str> {
    let Some(v) = md.variables.iter().find(|v| v.vr == vr) else {
        return Some("unknown value reference");
    };
    if v.ty != ty {
        return Some("of type");
    }
    if !settable(v, state) {
        return Some(if v.causality == "parameter" {
            "is fixed"
        } else {
            "cannot be set"
        });
    }
    let num = match x {
        Val::R(b) => Some(f64::from_bits(*b)),
        Val::I(i) => Some(f64::from(*i)),
        _ => None,
    };
    if let Some(x) = num {
        if v.causality == "input" && !x.is_finite() {
            return Some("must be finite");
        }
        if x.is_nan() {
            return Some("NaN");
        }
        if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) {
            return Some("out of its allowed range");
        }
    }
    None
}

struct Runner<'a> {
    fmu: &'a Fmu,
    inst: Instance<'a>,
    model: Ref,
    slots: Vec<Option<(fmi2FMUstate, Ref)>>,
    resources: Option<String>,
    trace: Vec<String>,
}

impl<'a> Runner<'a> {
    fn new(fmu: &'a Fmu, resources: Option<String>) -> Runner<'a> {
        let inst = fmu
            .instantiate("seq", resources.as_deref())
            .expect("fmi2Instantiate");
        Runner {
            fmu,
            inst,
            model: Ref::fresh(&fmu.md),
            slots: (0..SLOTS).map(|_| None).collect(),
            resources,
            trace: Vec::new(),
        }
    }

    /// Check the log of the last call: an error names `fname`; never fatal, never a
    /// panic; warnings only for the controller's QP fallback.
    fn check_log(&self, fname: &str, s: fmi2Status) -> Result<Vec<LogRecord>, String> {
        let recs = self.inst.rec.take();
        for r in &recs {
            if r.status.0 == 4 || r.message.contains("panic") {
                return Err(format!("fatal or panic: {}", r.message));
            }
            if r.status.0 == 1 && !r.message.contains("QP failed") {
                return Err(format!("unexpected warning: {}", r.message));
            }
        }
        if s == ERR
            && !recs
                .iter()
                .any(|r| r.status.0 == 3 && r.message.contains(fname))
        {
            return Err(format!(
                "{fname} returned fmi2Error without a logged error naming it: {recs:?}"
            ));
        }
        Ok(recs)
    }

    fn expect(
        &self,
        fname: &str,
        got: fmi2Status,
        want: fmi2Status,
    ) -> Result<Vec<LogRecord>, String> {
        if got != want {
            return Err(format!(
                "{fname} returned {got:?}, the reference model expects {want:?} (state {:?}); log: {}",
                self.model.state,
                self.inst.dump()
            ));
        }
        self.check_log(fname, got)
    }

    /// Whether `f` is legal in the current state (the calling-sequence table).
    fn legal(&self, f: F) -> bool {
        f.legal(self.model.state)
    }

    fn ts(&self) -> f64 {
        match self.fmu.which {
            Which::Plant => 0.05,
            Which::Controller => match &self.model.values[self.fmu.md.vr("Ts") as usize] {
                Some(Val::R(b)) => f64::from_bits(*b),
                _ => 0.05,
            },
        }
    }

    fn run(&mut self, op: &Op) -> Result<(), String> {
        use St::*;
        let md = &self.fmu.md;
        self.trace.push(format!(
            "{op:?} in {:?} at t = {}",
            self.model.state, self.model.time
        ));
        match op {
            Op::Setup { start, stop } => {
                let start_t = match start % 6 {
                    0..=2 => 0.0,
                    3 => 1.5,
                    4 => -3.0,
                    _ => [f64::NAN, f64::INFINITY][(*start as usize / 6) % 2],
                };
                let stop_t = match stop % 6 {
                    0 | 1 => None,
                    2 => Some(start_t + 5.0),
                    3 => Some(start_t + 0.3),
                    4 => Some(start_t - 1.0),
                    _ => Some(f64::NAN),
                };
                let s = self.inst.setup(start_t, stop_t);
                count(1);
                let valid =
                    start_t.is_finite() && stop_t.is_none_or(|x| x.is_finite() && x >= start_t);
                let want = if self.legal(F::SetupExperiment) && valid {
                    OK
                } else {
                    ERR
                };
                self.expect("fmi2SetupExperiment", s, want)?;
                if s == OK {
                    self.model.start = start_t;
                    self.model.time = start_t;
                    self.model.stop = stop_t;
                }
            }
            Op::Enter => {
                let s = self.inst.enter();
                count(1);
                let want = if self.legal(F::EnterInitializationMode) {
                    OK
                } else {
                    ERR
                };
                self.expect("fmi2EnterInitializationMode", s, want)?;
                if s == OK {
                    self.model.state = InitializationMode;
                    self.model.time = self.model.start;
                }
            }
            Op::Exit => {
                let s = self.inst.exit();
                count(1);
                let legal = self.legal(F::ExitInitializationMode);
                let refusal = self.model.init_refusal(self.fmu);
                let want = if legal && refusal.is_empty() { OK } else { ERR };
                let recs = self.expect("fmi2ExitInitializationMode", s, want)?;
                if legal && s == ERR {
                    names_one_of(&recs, &refusal)?;
                    let mut by = REFUSED_BY.lock().unwrap_or_else(|e| e.into_inner());
                    for p in &refusal {
                        *by.entry(p).or_default() += 1;
                    }
                }
                if self.legal(F::ExitInitializationMode) {
                    self.model.state = if s == OK { StepComplete } else { Error };
                    stat(if s == OK { 1 } else { 2 });
                }
            }
            Op::Terminate => {
                let s = self.inst.terminate();
                count(1);
                let want = if self.legal(F::Terminate) { OK } else { ERR };
                self.expect("fmi2Terminate", s, want)?;
                if s == OK {
                    self.model.state = Terminated;
                }
            }
            Op::Reset => {
                let s = self.inst.reset();
                count(1);
                self.expect("fmi2Reset", s, OK)?;
                self.model = Ref::fresh(md);
            }
            Op::SetReal(items) | Op::SetInteger(items) | Op::SetString(items) => {
                let ty = match op {
                    Op::SetReal(_) => Ty::Real,
                    Op::SetInteger(_) => Ty::Integer,
                    _ => Ty::String,
                };
                let vrs: Vec<u32> = items.iter().map(|(p, _)| pick_vr(md, ty, *p)).collect();
                let var = |vr: u32| md.variables.iter().find(|v| v.vr == vr);
                let vals: Vec<Val> = vrs
                    .iter()
                    .zip(items)
                    .map(|(&vr, (_, x))| match ty {
                        Ty::Real => Val::R(real_pool(*x, var(vr)).to_bits()),
                        Ty::Integer | Ty::Enumeration => Val::I(int_pool(*x, var(vr))),
                        _ => Val::S(STRINGS[*x as usize % STRINGS.len()].to_string()),
                    })
                    .collect();
                let s = match ty {
                    Ty::Real => {
                        let xs: Vec<f64> = vals
                            .iter()
                            .map(|v| {
                                if let Val::R(b) = v {
                                    f64::from_bits(*b)
                                } else {
                                    0.0
                                }
                            })
                            .collect();
                        self.inst.set_real(&vrs, &xs)
                    }
                    Ty::Integer | Ty::Enumeration => {
                        let xs: Vec<i32> = vals
                            .iter()
                            .map(|v| if let Val::I(i) = v { *i } else { 0 })
                            .collect();
                        self.inst.set_integer(&vrs, &xs)
                    }
                    _ => {
                        let xs: Vec<&str> = vals
                            .iter()
                            .map(|v| if let Val::S(s) = v { s.as_str() } else { "" })
                            .collect();
                        self.inst.set_string(&vrs, &xs)
                    }
                };
                count(1);
                let fname = match ty {
                    Ty::Real => "fmi2SetReal",
                    Ty::Integer | Ty::Enumeration => "fmi2SetInteger",
                    _ => "fmi2SetString",
                };
                self.check_set(fname, s, ty, &vrs, &vals)?;
            }
            Op::SetBoolean(items) => {
                let vrs: Vec<u32> = items
                    .iter()
                    .map(|(p, _)| pick_vr(md, Ty::Boolean, *p))
                    .collect();
                let bs: Vec<bool> = items.iter().map(|(_, b)| *b).collect();
                let s = self.inst.set_boolean(&vrs, &bs);
                count(1);
                let vals: Vec<Val> = bs.iter().map(|&b| Val::B(b)).collect();
                self.check_set("fmi2SetBoolean", s, Ty::Boolean, &vrs, &vals)?;
            }
            Op::Get(t, picks) => {
                let ty = [Ty::Real, Ty::Integer, Ty::Boolean, Ty::String][*t as usize % 4];
                let vrs: Vec<u32> = picks.iter().map(|p| pick_vr(md, ty, *p)).collect();
                let (s, got): (fmi2Status, Vec<Val>) = match ty {
                    Ty::Real => {
                        let (s, v) = self.inst.get_real(&vrs);
                        (s, v.into_iter().map(|x| Val::R(x.to_bits())).collect())
                    }
                    Ty::Integer | Ty::Enumeration => {
                        let (s, v) = self.inst.get_integer(&vrs);
                        (s, v.into_iter().map(Val::I).collect())
                    }
                    Ty::Boolean => {
                        let (s, v) = self.inst.get_boolean(&vrs);
                        (s, v.into_iter().map(Val::B).collect())
                    }
                    Ty::String => {
                        let (s, v) = self.inst.get_string(&vrs);
                        (s, v.into_iter().map(Val::S).collect())
                    }
                };
                count(1);
                let fname = format!(
                    "fmi2Get{}",
                    ["Real", "Integer", "Boolean", "String"][*t as usize % 4]
                );
                let legal = self.legal(F::GetReal);
                let bad_vr = vrs.iter().any(|&vr| {
                    md.variables
                        .iter()
                        .find(|v| v.vr == vr)
                        .is_none_or(|v| v.ty != ty)
                });
                if !legal || (bad_vr && !vrs.is_empty()) {
                    self.expect(&fname, s, ERR)?;
                } else if self.model.state == InitializationMode
                    && !vrs.is_empty()
                    && !self.model.init_refusal(self.fmu).is_empty()
                {
                    // Reading calculated values runs the initialization, which fails.
                    self.expect(&fname, s, ERR)?;
                } else {
                    self.expect(&fname, s, OK)?;
                }
                if s == OK {
                    for (vr, g) in vrs.iter().zip(&got) {
                        let v = md.variables.iter().find(|v| v.vr == *vr).unwrap();
                        if let Some(want) = &self.model.values[*vr as usize] {
                            if want != g {
                                return Err(format!(
                                    "{fname}({}) = {g:?}, was set to {want:?}",
                                    v.name
                                ));
                            }
                        } else if v.causality == "output"
                            && matches!(self.model.state, StepComplete | Terminated)
                            && let Val::R(b) = g
                            && !f64::from_bits(*b).is_finite()
                        {
                            return Err(format!(
                                "output {} = {} after a successful step",
                                v.name,
                                f64::from_bits(*b)
                            ));
                        }
                    }
                }
            }
            Op::Step { t, h } => {
                let ts = self.ts();
                let now = self.model.time;
                let t_arg = match t % 10 {
                    0..=6 => now,
                    7 => now + 1e-12,
                    8 => now + 0.5,
                    _ => [now - 1.0, f64::NAN, f64::INFINITY][(*t as usize / 10) % 3],
                };
                let h_arg = match h % 16 {
                    0..=5 => ts,
                    6 | 7 => 2.0 * ts,
                    8 => 3.0 * ts,
                    9 => 0.01,
                    10 => 0.07,
                    11 => 0.0,
                    12 => -ts,
                    13 => [f64::NAN, f64::INFINITY][(*h as usize / 16) % 2],
                    14 => 1e6,
                    _ => 1e300,
                };
                let s = self.inst.step(t_arg, h_arg);
                count(1);
                let tol = 1e-9 * now.abs().max(1.0);
                let valid_args = h_arg.is_finite()
                    && h_arg > 0.0
                    && t_arg.is_finite()
                    && (t_arg - now).abs() <= tol
                    && self
                        .model
                        .stop
                        .is_none_or(|stop| t_arg + h_arg <= stop + 1e-9 * stop.abs().max(1.0));
                let model_ok = match self.fmu.which {
                    Which::Plant => true,
                    Which::Controller => {
                        let r = h_arg / ts;
                        let n = r.round();
                        n >= 1.0 && (r - n).abs() <= 1e-9 * r && n <= 1e5
                    }
                };
                let recs = if !self.legal(F::DoStep) || !valid_args || !model_ok {
                    self.expect("fmi2DoStep", s, ERR)?
                } else {
                    self.expect("fmi2DoStep", s, OK)?
                };
                if s == OK {
                    self.model.time = t_arg + h_arg;
                    stat(0);
                } else if recs.iter().any(|r| r.message.contains("produced output")) {
                    self.model.state = Error;
                }
            }
            Op::GetState(slot) => {
                let slot = *slot as usize;
                let mut p = self.slots[slot]
                    .as_ref()
                    .map_or(ptr::null_mut(), |(p, _)| *p);
                let s = self.inst.get_state(&mut p);
                count(1);
                self.expect("fmi2GetFMUstate", s, OK)?;
                self.slots[slot] = Some((p, self.model.clone()));
            }
            Op::SetState(slot) => {
                let entry = self.slots[*slot as usize].clone();
                let s = self
                    .inst
                    .set_state(entry.as_ref().map_or(ptr::null_mut(), |(p, _)| *p));
                count(1);
                match entry {
                    Some((_, m)) => {
                        self.expect("fmi2SetFMUstate", s, OK)?;
                        self.model = m;
                        stat(3);
                    }
                    None => {
                        self.expect("fmi2SetFMUstate", s, ERR)?;
                    }
                }
            }
            Op::FreeState(slot) => {
                let slot = *slot as usize;
                let mut p = self.slots[slot].take().map_or(ptr::null_mut(), |(p, _)| p);
                let s = self.inst.free_state(&mut p);
                count(1);
                self.expect("fmi2FreeFMUstate", s, OK)?;
                if !p.is_null() {
                    return Err("fmi2FreeFMUstate left the pointer non-NULL".into());
                }
            }
            Op::RoundTrip { slot, corrupt } => {
                let slot = *slot as usize;
                let Some((p, m)) = self.slots[slot].clone() else {
                    let mut size = 0usize;
                    // SAFETY: NULL state on purpose, valid size pointer.
                    let s = unsafe {
                        (self.fmu.lib.fmi2SerializedFMUstateSize)(
                            self.inst.c,
                            ptr::null_mut(),
                            &mut size,
                        )
                    };
                    count(1);
                    self.expect("fmi2SerializedFMUstateSize", s, ERR)?;
                    return Ok(());
                };
                let mut bytes = self.inst.serialize(p).map_err(|s| {
                    format!("serializing a live state: {s:?}: {}", self.inst.dump())
                })?;
                count(2);
                self.check_log("fmi2SerializeFMUstate", OK)?;
                if let Some(i) = corrupt {
                    let i = *i as usize % bytes.len();
                    bytes[i] ^= 1 << (i % 8);
                }
                let (s, q) = self.inst.deserialize(&bytes);
                count(1);
                if corrupt.is_some() {
                    self.expect("fmi2DeSerializeFMUstate", s, ERR)?;
                    if !q.is_null() {
                        return Err("a refused deserialization returned a state".into());
                    }
                } else {
                    self.expect("fmi2DeSerializeFMUstate", s, OK)?;
                    let dst = (slot + 1) % SLOTS as usize;
                    if let Some((mut old, _)) = self.slots[dst].take() {
                        let s = self.inst.free_state(&mut old);
                        count(1);
                        self.expect("fmi2FreeFMUstate", s, OK)?;
                    }
                    self.slots[dst] = Some((q, m));
                    stat(4);
                }
            }
            Op::Reinstantiate { resources } => {
                let uri = if *resources {
                    self.resources.clone()
                } else {
                    None
                };
                let new = self
                    .fmu
                    .instantiate("seq2", uri.as_deref())
                    .ok_or("fmi2Instantiate returned NULL")?;
                count(2);
                // The FMU states of the old instance stay valid and are used by the new
                // one from here on (cross-instance restore).
                self.inst = new;
                self.model = Ref::fresh(md);
            }
            Op::DebugLogging(on) => {
                let cats = [c"logEvents".as_ptr(), c"logAll".as_ptr()];
                // SAFETY: a valid array of two categories.
                let s = unsafe {
                    (self.fmu.lib.fmi2SetDebugLogging)(
                        self.inst.c,
                        i32::from(*on),
                        if *on { 1 } else { 0 },
                        cats.as_ptr(),
                    )
                };
                count(1);
                self.expect("fmi2SetDebugLogging", s, OK)?;
            }
            Op::Status(k) => {
                let mut r = f64::NAN;
                let kind = [FMI2_LAST_SUCCESSFUL_TIME, FMI2_DO_STEP_STATUS, 17][*k as usize % 3];
                // SAFETY: valid out pointer.
                let s = unsafe { (self.fmu.lib.fmi2GetRealStatus)(self.inst.c, kind, &mut r) };
                count(1);
                let want = if self.legal(F::GetRealStatus) && kind == FMI2_LAST_SUCCESSFUL_TIME {
                    OK
                } else {
                    ERR
                };
                self.expect("fmi2GetRealStatus", s, want)?;
                if s == OK && r.to_bits() != self.model.time.to_bits() {
                    return Err(format!(
                        "fmi2LastSuccessfulTime = {r}, the FMU time is {}",
                        self.model.time
                    ));
                }
            }
            Op::Unsupported(k) => {
                let lib = &self.fmu.lib;
                let c = self.inst.c;
                let vr = 0u32;
                let order = 1;
                let mut x = 0.0;
                // SAFETY: valid one-element arrays.
                let (fname, s) = unsafe {
                    match k % 4 {
                        0 => ("fmi2CancelStep", (lib.fmi2CancelStep)(c)),
                        1 => (
                            "fmi2GetDirectionalDerivative",
                            (lib.fmi2GetDirectionalDerivative)(c, &vr, 1, &vr, 1, &1.0, &mut x),
                        ),
                        2 => (
                            "fmi2SetRealInputDerivatives",
                            (lib.fmi2SetRealInputDerivatives)(c, &vr, 1, &order, &1.0),
                        ),
                        _ => (
                            "fmi2GetRealOutputDerivatives",
                            (lib.fmi2GetRealOutputDerivatives)(c, &vr, 1, &order, &mut x),
                        ),
                    }
                };
                count(1);
                self.expect(fname, s, ERR)?;
            }
        }
        Ok(())
    }

    fn check_set(
        &mut self,
        fname: &str,
        s: fmi2Status,
        ty: Ty,
        vrs: &[u32],
        vals: &[Val],
    ) -> Result<(), String> {
        let md = &self.fmu.md;
        let legal = self.legal(F::SetReal);
        let refusal = vrs
            .iter()
            .zip(vals)
            .find_map(|(&vr, x)| refuse_set(md, self.model.state, vr, ty, x));
        let want = if !legal || refusal.is_some() { ERR } else { OK };
        let recs = self.expect(fname, s, want)?;
        if let (ERR, Some(why), true) = (s, refusal, legal)
            && !recs.iter().any(|r| r.message.contains(why))
        {
            return Err(format!("{fname} refused without saying '{why}': {recs:?}"));
        }
        if s == OK {
            for (&vr, x) in vrs.iter().zip(vals) {
                self.model.values[vr as usize] = Some(x.clone());
            }
        }
        Ok(())
    }

    /// Free every FMU state still held.
    fn cleanup(&mut self) -> Result<(), String> {
        for slot in &mut self.slots {
            if let Some((mut p, _)) = slot.take() {
                let s = self.inst.free_state(&mut p);
                count(1);
                if s != OK {
                    return Err(format!("freeing a state at the end: {s:?}"));
                }
            }
        }
        Ok(())
    }
}

/// An error of a refused initialization names one of the offending parameters (or, for
/// the model file, says which file).
fn names_one_of(recs: &[LogRecord], params: &[&str]) -> Result<(), String> {
    if recs
        .iter()
        .any(|r| r.status.0 == 3 && params.iter().any(|p| r.message.contains(p)))
    {
        Ok(())
    } else {
        Err(format!("the refusal names none of {params:?}: {recs:?}"))
    }
}

fn run_sequence(fmu: &Fmu, resources: &Option<String>, ops: &[Op]) -> Result<(), String> {
    let mut r = Runner::new(fmu, resources.clone());
    count(1);
    for (i, op) in ops.iter().enumerate() {
        let started = Instant::now();
        let result = r.run(op);
        let took = started.elapsed();
        if took > Duration::from_secs(5) {
            return Err(format!("op {i} {op:?} took {took:?}"));
        }
        if let Err(e) = result {
            let from = r.trace.len().saturating_sub(12);
            return Err(format!(
                "op {i}: {e}\nlast ops:\n  {}",
                r.trace[from..].join("\n  ")
            ));
        }
    }
    r.cleanup()
}

/// Fuzz `fmu` of `pair`: with the resources of its package (a shipped binary) or its own
/// (a generated FMU, which also gets them when a re-instantiation passes none).
fn fuzz(pair: Pair, fmu: &Fmu) -> Result<(usize, f64), String> {
    let w = fmu.which;
    let unpacked = fmu.is_shipped().then(|| Unpacked::new(w));
    let resources = unpacked
        .as_ref()
        .map(Unpacked::resources_uri)
        .or(fmu.resources().map(str::to_string));
    let config = Config {
        cases: CASES,
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    };
    let mut seed = SEED;
    seed[31] ^= w as u8;
    seed[30] ^= pair as u8;
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &seed));
    let before = CALLS.load(Ordering::Relaxed);
    for s in &STATS {
        s.store(0, Ordering::Relaxed);
    }
    REFUSED_BY.lock().unwrap_or_else(|e| e.into_inner()).clear();
    let started = Instant::now();
    runner
        .run(&vec(op(), LEN), |ops| {
            run_sequence(fmu, &resources, &ops).map_err(TestCaseError::fail)
        })
        .map_err(|e| format!("{}: {e}", fmu.id()))?;
    let st: Vec<usize> = STATS.iter().map(|s| s.load(Ordering::Relaxed)).collect();
    println!(
        "  {}: {} successful steps, {} initializations ({} refused), {} FMU-state restores, {} serialize/deserialize round trips",
        fmu.id(),
        st[0],
        st[1],
        st[2],
        st[3],
        st[4]
    );
    println!(
        "    refused initializations by parameter: {:?}",
        REFUSED_BY.lock().unwrap_or_else(|e| e.into_inner())
    );
    Ok((
        CALLS.load(Ordering::Relaxed) - before,
        started.elapsed().as_secs_f64(),
    ))
}

fn main() {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let results: Vec<_> = Pair::ARM_SIZED
            .iter()
            .flat_map(|&pair| {
                let (plant, ctrl) = pair.load();
                [(pair, plant), (pair, ctrl)]
            })
            .map(|(pair, fmu)| {
                let r = fuzz(pair, &fmu);
                (fmu.id().to_string(), r)
            })
            .collect();
        let _ = tx.send(results);
    });
    // A hang is a failure too: the whole run takes a few seconds.
    let Ok(results) = rx.recv_timeout(Duration::from_secs(300)) else {
        println!("FAILED: the call-sequence fuzzing did not finish within 300 s (hang?)");
        std::process::exit(2);
    };
    let mut failed = false;
    for (id, r) in results {
        match r {
            Ok((calls, secs)) => {
                println!(
                    "call-sequence fuzzing {id}: {CASES} sequences, {calls} FMI calls, all statuses as the FMI 2.0 state machine allows ({secs:.1} s)"
                );
                if calls < MIN_CALLS {
                    println!("FAILED: fewer than {MIN_CALLS} calls");
                    failed = true;
                }
            }
            Err(e) => {
                println!("FAILED {e}");
                failed = true;
            }
        }
    }
    if failed {
        std::process::exit(1);
    }
}
