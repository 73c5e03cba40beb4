//! Running a validated [`System`] through the FMI 2.0 co-simulation API.
//!
//! Calling sequence per component (FMI 2.0 §4.2.4): `fmi2Instantiate` →
//! `fmi2SetupExperiment(start, stop)` → set the parameters → `fmi2EnterInitializationMode`
//! → exchange (signals and connected outputs at the start time, in schedule order) →
//! `fmi2ExitInitializationMode`; then at every communication point t_k = start + k·h,
//! k = 0…N: exchange (get outputs, set inputs, level by level), record, and — unless
//! k = N — `fmi2DoStep(t_k, h)` on every component (Jacobi: all steps start from the
//! values exchanged at t_k). Finally `fmi2Terminate` and `fmi2FreeInstance`.
//!
//! The loop does not allocate or format: value references, buffers and the recording
//! columns are prepared before it starts. A component that returns fmi2Discard, fmi2Error
//! or fmi2Fatal stops the run; the outcome then carries the error (with the FMU's own
//! logged message and the time) and every row recorded until then.

use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use fmi::fmi2::Fmi2Error;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};

use crate::logging;
use crate::model::VarType;
use crate::system::{Node, Period, System, Value};

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// `loggingOn` of `fmi2Instantiate` (the FMUs' debug categories).
    pub fmu_logging: bool,
    /// Show a progress bar on runs longer than a second when stdout is a terminal.
    pub progress: bool,
}

/// A recorded column.
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    /// Real values.
    Real(Vec<f64>),
    /// Integer (and enumeration) values.
    Integer(Vec<i32>),
    /// Boolean values.
    Boolean(Vec<bool>),
}

impl Column {
    fn truncate(&mut self, n: usize) {
        match self {
            Column::Real(v) => v.truncate(n),
            Column::Integer(v) => v.truncate(n),
            Column::Boolean(v) => v.truncate(n),
        }
    }

    /// Value at row `k` as f64.
    pub fn get(&self, k: usize) -> f64 {
        match self {
            Column::Real(v) => v[k],
            Column::Integer(v) => f64::from(v[k]),
            Column::Boolean(v) => f64::from(u8::from(v[k])),
        }
    }

    /// The Real data, if it is a Real column.
    pub fn as_real(&self) -> Option<&[f64]> {
        match self {
            Column::Real(v) => Some(v),
            _ => None,
        }
    }
}

/// What a run recorded.
#[derive(Clone, Debug)]
pub struct Recording {
    /// Column names (`Component.variable`), without `time`.
    pub names: Vec<String>,
    /// Communication points recorded.
    pub time: Vec<f64>,
    /// One column per name, as long as `time`.
    pub columns: Vec<Column>,
}

impl Recording {
    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| &self.columns[i])
    }
}

/// Wall time of the phases of a run.
#[derive(Clone, Copy, Debug, Default)]
pub struct Timings {
    /// Unpacking, loading, instantiating.
    pub load: Duration,
    /// Parameters and initialization.
    pub init: Duration,
    /// The stepping loop.
    pub run: Duration,
}

/// The result of a run that got as far as initialization.
#[derive(Debug)]
pub struct Outcome {
    /// Rows recorded (all of them, or those before a failure).
    pub recording: Recording,
    /// Why the run stopped early, if it did.
    pub failure: Option<anyhow::Error>,
    /// The report period in seconds (from the system's `[report]`), if resolved.
    pub period: Option<f64>,
    /// Phase timings.
    pub timings: Timings,
}

fn status_name(e: &Fmi2Error) -> &'static str {
    match e {
        Fmi2Error::Discard => "fmi2Discard",
        Fmi2Error::Error => "fmi2Error",
        Fmi2Error::Fatal => "fmi2Fatal",
        Fmi2Error::TypesPlatformMismatch(_) => "an incompatible fmi2TypesPlatform",
    }
}

struct Comp {
    name: String,
    inst: InstanceCS,
    /// fmi2Error/fmi2Fatal seen: no fmi2Terminate.
    broken: bool,
    /// Left initialization mode: before that FMI 2.0 allows fmi2FreeInstance (and
    /// fmi2Reset) but not fmi2Terminate, e.g. when another component failed to initialize.
    initialized: bool,
}

/// A batched get from one component into contiguous slots.
struct Get {
    comp: usize,
    ty: VarType,
    vrs: Vec<u32>,
    first: usize,
}

/// A batched set of one component's inputs from slots.
struct Set {
    comp: usize,
    ty: VarType,
    vrs: Vec<u32>,
    slots: Vec<usize>,
    buf_r: Vec<f64>,
    buf_i: Vec<i32>,
}

/// Signal columns to copy into Real slots.
struct SigGet {
    sig: usize,
    cols: Vec<(usize, usize)>,
}

struct Level {
    gets: Vec<Get>,
    sig_gets: Vec<SigGet>,
    sets: Vec<Set>,
}

/// A batched read of recorded variables of one component.
struct Rec {
    comp: usize,
    ty: VarType,
    vrs: Vec<u32>,
    cols: Vec<usize>,
    buf_r: Vec<f64>,
    buf_i: Vec<i32>,
}

struct Slots {
    r: Vec<f64>,
    i: Vec<i32>,
    b: Vec<i32>,
}

/// Why a call failed.
struct Failure {
    comp: usize,
    func: &'static str,
    err: Fmi2Error,
}

type Step<T> = std::result::Result<T, Failure>;

fn call<T>(comp: usize, func: &'static str, r: std::result::Result<T, Fmi2Error>) -> Step<T> {
    r.map_err(|err| Failure { comp, func, err })
}

/// Run `sys`. Errors before initialization (unpacking, loading, instantiating) are
/// returned as `Err`; a failure from initialization on is reported in
/// [`Outcome::failure`] with what was recorded until then.
pub fn run(sys: &System, opts: &RunOptions) -> Result<Outcome> {
    let t0 = Instant::now();
    // One import (unpacked archive, parsed description) per distinct FMU file.
    let mut imports: Vec<(PathBuf, Fmi2Import)> = Vec::new();
    let mut import_of = Vec::new();
    for c in &sys.components {
        let i = match imports.iter().position(|(p, _)| *p == c.fmu) {
            Some(i) => i,
            None => {
                let imp: Fmi2Import = fmi::import::from_path(&c.fmu)
                    .with_context(|| format!("cannot unpack {}", c.fmu.display()))?;
                imports.push((c.fmu.clone(), imp));
                imports.len() - 1
            }
        };
        import_of.push(i);
    }
    let mut comps: Vec<Comp> = Vec::new();
    for (c, &i) in sys.components.iter().zip(&import_of) {
        logging::forget(&c.name);
        let inst = imports[i]
            .1
            .instantiate_cs(&c.name, false, opts.fmu_logging)
            .with_context(|| {
                let why = logging::explain(&c.name)
                    .map(|m| format!(": {m}"))
                    .unwrap_or_default();
                format!(
                    "{}: fmi2Instantiate failed for {}{why}",
                    c.name,
                    c.fmu.display()
                )
            })?;
        comps.push(Comp {
            name: c.name.clone(),
            inst,
            broken: false,
            initialized: false,
        });
    }
    let load = t0.elapsed();

    let mut m = Machine::new(sys, comps);
    let t1 = Instant::now();
    let init = m.initialize();
    let init_time = t1.elapsed();
    let mut period = None;
    let mut failure = None;
    let mut rows = 0;
    let t2 = Instant::now();
    match init {
        Err(f) => failure = Some(m.describe(f, "during initialization")),
        Ok(()) => {
            period = m.period();
            match m.run_loop(opts.progress) {
                Ok(()) => rows = sys.n_steps + 1,
                Err((k, t, f)) => {
                    rows = k;
                    failure = Some(m.describe(f, &format!("at t = {t}")));
                }
            }
        }
    }
    let run_time = t2.elapsed();
    m.terminate();
    let mut recording = m.recording;
    recording.time.truncate(rows);
    for c in &mut recording.columns {
        c.truncate(rows);
    }
    // Instances are freed before their imports remove the unpacked files.
    drop(m.comps);
    drop(imports);
    Ok(Outcome {
        recording,
        failure,
        period,
        timings: Timings {
            load,
            init: init_time,
            run: run_time,
        },
    })
}

struct Machine<'s> {
    sys: &'s System,
    comps: Vec<Comp>,
    levels: Vec<Level>,
    slots: Slots,
    cursors: Vec<crate::signal::Cursor>,
    recs: Vec<Rec>,
    /// Recorded signal columns: (column index, signal, signal column).
    rec_sigs: Vec<(usize, usize, usize)>,
    recording: Recording,
}

impl<'s> Machine<'s> {
    fn new(sys: &'s System, comps: Vec<Comp>) -> Machine<'s> {
        let var = |n: Node| match n {
            Node::Fmu { comp, var } => Some(&sys.components[comp].info.variables[var]),
            Node::Signal { .. } => None,
        };
        // Slots: one per connection source, contiguous per (level, component, type).
        let mut slot_of: HashMap<Node, usize> = HashMap::new();
        let (mut nr, mut ni, mut nb) = (0usize, 0usize, 0usize);
        let mut levels = Vec::new();
        for lv in &sys.schedule.levels {
            let mut gets: Vec<Get> = Vec::new();
            let mut sig_gets: Vec<SigGet> = Vec::new();
            for (ci, _) in sys.components.iter().enumerate() {
                for ty in [VarType::Real, VarType::Integer, VarType::Boolean] {
                    let nodes: Vec<Node> = lv
                        .gets
                        .iter()
                        .copied()
                        .filter(|n| {
                            matches!(n, Node::Fmu { comp, .. } if *comp == ci)
                                && group(sys.node_type(*n)) == ty
                        })
                        .collect();
                    if nodes.is_empty() {
                        continue;
                    }
                    let counter = match ty {
                        VarType::Real => &mut nr,
                        VarType::Integer => &mut ni,
                        _ => &mut nb,
                    };
                    let first = *counter;
                    let mut vrs = Vec::new();
                    for n in nodes {
                        slot_of.insert(n, *counter);
                        *counter += 1;
                        vrs.push(var(n).unwrap().vr);
                    }
                    gets.push(Get {
                        comp: ci,
                        ty,
                        vrs,
                        first,
                    });
                }
            }
            for (si, _) in sys.signals.iter().enumerate() {
                let mut cols = Vec::new();
                for n in &lv.gets {
                    if let Node::Signal { sig, col } = *n
                        && sig == si
                    {
                        slot_of.insert(*n, nr);
                        cols.push((col, nr));
                        nr += 1;
                    }
                }
                if !cols.is_empty() {
                    sig_gets.push(SigGet { sig: si, cols });
                }
            }
            let mut sets: Vec<Set> = Vec::new();
            for (ci, _) in sys.components.iter().enumerate() {
                for ty in [VarType::Real, VarType::Integer, VarType::Boolean] {
                    let conns: Vec<_> = lv
                        .sets
                        .iter()
                        .map(|&i| &sys.connections[i])
                        .filter(|c| {
                            c.to_comp == ci
                                && group(sys.components[ci].info.variables[c.to_var].ty) == ty
                        })
                        .collect();
                    if conns.is_empty() {
                        continue;
                    }
                    let vrs: Vec<u32> = conns
                        .iter()
                        .map(|c| sys.components[ci].info.variables[c.to_var].vr)
                        .collect();
                    let slots: Vec<usize> = conns.iter().map(|c| slot_of[&c.from]).collect();
                    let n = vrs.len();
                    sets.push(Set {
                        comp: ci,
                        ty,
                        vrs,
                        slots,
                        buf_r: vec![0.0; if ty == VarType::Real { n } else { 0 }],
                        buf_i: vec![0; if ty == VarType::Real { 0 } else { n }],
                    });
                }
            }
            levels.push(Level {
                gets,
                sig_gets,
                sets,
            });
        }

        // Recording: batched per component and type.
        let rows = sys.n_steps + 1;
        let mut recs = Vec::new();
        let mut rec_sigs = Vec::new();
        for (ci, _) in sys.components.iter().enumerate() {
            for ty in [VarType::Real, VarType::Integer, VarType::Boolean] {
                let mut vrs = Vec::new();
                let mut cols = Vec::new();
                for (k, n) in sys.record.iter().enumerate() {
                    if let Node::Fmu { comp, .. } = n
                        && *comp == ci
                        && group(sys.node_type(*n)) == ty
                    {
                        vrs.push(var(*n).unwrap().vr);
                        cols.push(k);
                    }
                }
                if vrs.is_empty() {
                    continue;
                }
                let n = vrs.len();
                recs.push(Rec {
                    comp: ci,
                    ty,
                    vrs,
                    cols,
                    buf_r: vec![0.0; if ty == VarType::Real { n } else { 0 }],
                    buf_i: vec![0; if ty == VarType::Real { 0 } else { n }],
                });
            }
        }
        for (k, n) in sys.record.iter().enumerate() {
            if let Node::Signal { sig, col } = *n {
                rec_sigs.push((k, sig, col));
            }
        }
        let columns = sys
            .record
            .iter()
            .map(|n| match sys.node_type(*n) {
                VarType::Real | VarType::String => Column::Real(vec![f64::NAN; rows]),
                VarType::Integer | VarType::Enumeration => Column::Integer(vec![0; rows]),
                VarType::Boolean => Column::Boolean(vec![false; rows]),
            })
            .collect();
        let recording = Recording {
            names: sys.record.iter().map(|n| sys.node_name(*n)).collect(),
            time: (0..rows).map(|k| sys.start + k as f64 * sys.step).collect(),
            columns,
        };
        Machine {
            sys,
            comps,
            levels,
            slots: Slots {
                r: vec![0.0; nr],
                i: vec![0; ni],
                b: vec![0; nb],
            },
            cursors: vec![crate::signal::Cursor::default(); sys.signals.len()],
            recs,
            rec_sigs,
            recording,
        }
    }

    fn initialize(&mut self) -> Step<()> {
        let sys = self.sys;
        for (ci, c) in sys.components.iter().enumerate() {
            let inst = &mut self.comps[ci].inst;
            call(
                ci,
                "fmi2SetupExperiment",
                Common::setup_experiment(inst, None, sys.start, Some(sys.stop)),
            )?;
            for (vi, value) in &c.parameters {
                let vr = [c.info.variables[*vi].vr];
                let r = match value {
                    Value::Real(x) => Common::set_real(inst, &vr, &[*x]),
                    Value::Integer(x) => Common::set_integer(inst, &vr, &[*x]),
                    Value::Boolean(b) => Common::set_boolean(inst, &vr, &[i32::from(*b)]),
                    Value::String(s) => {
                        let s = std::ffi::CString::new(s.as_str()).map_err(|_| Failure {
                            comp: ci,
                            func: "fmi2SetString",
                            err: Fmi2Error::Error,
                        })?;
                        Common::set_string(inst, &vr, &[s]).map(|()| fmi::fmi2::Fmi2Res::OK)
                    }
                };
                call(ci, "fmi2Set* (parameters)", r)?;
            }
            call(
                ci,
                "fmi2EnterInitializationMode",
                Common::enter_initialization_mode(inst),
            )?;
        }
        // Initial values through the connections, so the FMUs initialize with them.
        self.exchange(sys.start)?;
        for ci in 0..self.comps.len() {
            call(
                ci,
                "fmi2ExitInitializationMode",
                Common::exit_initialization_mode(&mut self.comps[ci].inst),
            )?;
            self.comps[ci].initialized = true;
        }
        Ok(())
    }

    fn period(&mut self) -> Option<f64> {
        let report = self.sys.report.as_ref()?;
        match report.period {
            Period::Seconds(s) => Some(s),
            Period::Variable(Node::Fmu { comp, var }) => {
                let vr = [self.sys.components[comp].info.variables[var].vr];
                let mut x = [f64::NAN];
                Common::get_real(&mut self.comps[comp].inst, &vr, &mut x).ok()?;
                (x[0].is_finite() && x[0] > 0.0).then_some(x[0])
            }
            Period::Variable(Node::Signal { sig, col }) => {
                Some(self.sys.signals[sig].table.values[col][0])
            }
        }
    }

    /// Get and set at time `t`, level by level.
    #[inline]
    fn exchange(&mut self, t: f64) -> Step<()> {
        let sys = self.sys;
        for lv in &mut self.levels {
            for g in &lv.gets {
                let inst = &mut self.comps[g.comp].inst;
                let n = g.vrs.len();
                match g.ty {
                    VarType::Real => call(
                        g.comp,
                        "fmi2GetReal",
                        Common::get_real(inst, &g.vrs, &mut self.slots.r[g.first..g.first + n]),
                    )?,
                    VarType::Integer => call(
                        g.comp,
                        "fmi2GetInteger",
                        Common::get_integer(inst, &g.vrs, &mut self.slots.i[g.first..g.first + n]),
                    )?,
                    _ => call(
                        g.comp,
                        "fmi2GetBoolean",
                        Common::get_boolean(inst, &g.vrs, &mut self.slots.b[g.first..g.first + n]),
                    )?,
                };
            }
            for sg in &lv.sig_gets {
                let table = &sys.signals[sg.sig].table;
                let row = self.cursors[sg.sig].row_at(&table.times, t);
                for &(col, slot) in &sg.cols {
                    self.slots.r[slot] = table.values[col][row];
                }
            }
            for s in &mut lv.sets {
                let inst = &mut self.comps[s.comp].inst;
                match s.ty {
                    VarType::Real => {
                        for (b, &k) in s.buf_r.iter_mut().zip(&s.slots) {
                            *b = self.slots.r[k];
                        }
                        call(
                            s.comp,
                            "fmi2SetReal",
                            Common::set_real(inst, &s.vrs, &s.buf_r),
                        )?;
                    }
                    VarType::Integer => {
                        for (b, &k) in s.buf_i.iter_mut().zip(&s.slots) {
                            *b = self.slots.i[k];
                        }
                        call(
                            s.comp,
                            "fmi2SetInteger",
                            Common::set_integer(inst, &s.vrs, &s.buf_i),
                        )?;
                    }
                    _ => {
                        for (b, &k) in s.buf_i.iter_mut().zip(&s.slots) {
                            *b = self.slots.b[k];
                        }
                        call(
                            s.comp,
                            "fmi2SetBoolean",
                            Common::set_boolean(inst, &s.vrs, &s.buf_i),
                        )?;
                    }
                }
            }
        }
        Ok(())
    }

    #[inline]
    fn record(&mut self, k: usize) -> Step<()> {
        let sys = self.sys;
        for r in &mut self.recs {
            let inst = &mut self.comps[r.comp].inst;
            match r.ty {
                VarType::Real => {
                    call(
                        r.comp,
                        "fmi2GetReal",
                        Common::get_real(inst, &r.vrs, &mut r.buf_r),
                    )?;
                    for (&c, &x) in r.cols.iter().zip(&r.buf_r) {
                        if let Column::Real(v) = &mut self.recording.columns[c] {
                            v[k] = x;
                        }
                    }
                }
                VarType::Integer => {
                    call(
                        r.comp,
                        "fmi2GetInteger",
                        Common::get_integer(inst, &r.vrs, &mut r.buf_i),
                    )?;
                    for (&c, &x) in r.cols.iter().zip(&r.buf_i) {
                        if let Column::Integer(v) = &mut self.recording.columns[c] {
                            v[k] = x;
                        }
                    }
                }
                _ => {
                    call(
                        r.comp,
                        "fmi2GetBoolean",
                        Common::get_boolean(inst, &r.vrs, &mut r.buf_i),
                    )?;
                    for (&c, &x) in r.cols.iter().zip(&r.buf_i) {
                        if let Column::Boolean(v) = &mut self.recording.columns[c] {
                            v[k] = x != 0;
                        }
                    }
                }
            }
        }
        let t = self.recording.time[k];
        for &(c, sig, col) in &self.rec_sigs {
            let table = &sys.signals[sig].table;
            let row = self.cursors[sig].row_at(&table.times, t);
            if let Column::Real(v) = &mut self.recording.columns[c] {
                v[k] = table.values[col][row];
            }
        }
        Ok(())
    }

    /// The stepping loop; on failure, the number of complete rows, the communication
    /// point and the failure.
    fn run_loop(&mut self, progress: bool) -> std::result::Result<(), (usize, f64, Failure)> {
        let sys = self.sys;
        let n = sys.n_steps;
        let h = sys.step;
        let started = Instant::now();
        let show = progress && std::io::stdout().is_terminal();
        let mut bar: Option<indicatif::ProgressBar> = None;
        for k in 0..=n {
            let t = sys.start + k as f64 * h;
            self.exchange(t).map_err(|f| (k, t, f))?;
            self.record(k).map_err(|f| (k, t, f))?;
            if k == n {
                break;
            }
            for (ci, c) in self.comps.iter().enumerate() {
                call(ci, "fmi2DoStep", c.inst.do_step(t, h, true)).map_err(|f| (k + 1, t, f))?;
            }
            if show && k % 512 == 511 {
                match &bar {
                    Some(b) => b.set_position(k as u64 + 1),
                    None if started.elapsed() > Duration::from_secs(1) => {
                        let b = indicatif::ProgressBar::new(n as u64);
                        b.set_style(
                            indicatif::ProgressStyle::with_template(
                                "{bar:40} {pos}/{len} steps, {elapsed} (eta {eta})",
                            )
                            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                        );
                        b.set_position(k as u64 + 1);
                        bar = Some(b);
                    }
                    None => {}
                }
            }
        }
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        Ok(())
    }

    fn describe(&mut self, f: Failure, when: &str) -> anyhow::Error {
        let name = self.comps[f.comp].name.clone();
        if matches!(f.err, Fmi2Error::Error | Fmi2Error::Fatal) {
            self.comps[f.comp].broken = true;
        }
        let msg = logging::explain(&name).unwrap_or_else(|| "(the FMU logged no message)".into());
        // FMUs often start their message with the function's name; say it once.
        let func = if msg.starts_with(f.func) {
            String::new()
        } else {
            format!("{}: ", f.func)
        };
        anyhow::anyhow!(
            "{name} returned {} {when}: {func}{msg}",
            status_name(&f.err)
        )
    }

    fn terminate(&mut self) {
        for c in &mut self.comps {
            if c.broken || !c.initialized {
                continue;
            }
            if let Err(e) = Common::terminate(&mut c.inst) {
                log::warn!(
                    "{}: fmi2Terminate returned {}{}",
                    c.name,
                    status_name(&e),
                    logging::explain(&c.name)
                        .map(|m| format!(": {m}"))
                        .unwrap_or_default()
                );
            }
        }
    }
}

/// The access group of a type (enumerations are accessed as integers).
fn group(t: VarType) -> VarType {
    match t {
        VarType::Enumeration => VarType::Integer,
        other => other,
    }
}
