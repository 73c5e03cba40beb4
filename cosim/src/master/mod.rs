//! Running a validated [`System`] through the FMI 2.0 co-simulation API (`fmi2_host`).
//!
//! Calling sequence per component (FMI 2.0 §4.2.4): `fmi2Instantiate` →
//! `fmi2SetupExperiment(start, stop)` → set the parameters → `fmi2EnterInitializationMode`
//! → exchange (signals and connected outputs at the start time, in schedule order) →
//! `fmi2ExitInitializationMode`; then at every communication point t_k = start + k·h
//! (the last one the stop time), k = 0…N: exchange (get outputs, set inputs, level by
//! level), record, and — unless k = N — `fmi2DoStep(t_k, h_k)` on every component
//! (Jacobi: all steps start from the values exchanged at t_k). Finally `fmi2Terminate`
//! and `fmi2FreeInstance`.
//!
//! The loop does not allocate or format for numeric variables: value references,
//! buffers and the recording columns are prepared before it starts (String variables are
//! copied when they change). A component that returns fmi2Discard, fmi2Pending,
//! fmi2Error or fmi2Fatal stops the run; the outcome then carries the error (with the
//! FMU's own logged message and the time) and every row recorded until then.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Result;
use fmi2_host::{CallError, Logger, StepStatus};

use crate::component::Handle;

use crate::model::VarType;
use crate::recording::Recording;
use crate::signal::{self, Values};
use crate::stream::{Kind, Streamer};
use crate::system::{Node, Period, System, Value};
use crate::unpacking::Unpacking;

mod plan;

use plan::{Level, Rec, RecSource, Slots};

/// One recorded value on its way to its column and the CSV.
enum Cell<'a> {
    Real(f64),
    Integer(i32),
    Text(&'a str),
}

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// `loggingOn` of `fmi2Instantiate` (the FMUs' debug categories).
    pub fmu_logging: bool,
    /// Show a progress bar on runs longer than a second when stdout is a terminal.
    pub progress: bool,
    /// Write the CSV to this file while running (rows reach the file at least every
    /// quarter second, so a crash or a kill loses at most that).
    pub csv: Option<PathBuf>,
    /// Stop at the next step boundary when this becomes true (e.g. set by a SIGINT or
    /// SIGTERM handler); the run then ends like a failure, with every row so far.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Which rows [`Outcome::recording`] holds (the CSV gets every row).
    pub keep: Keep,
    /// Archives unpacked ahead of the run (see [`crate::unpacking`]): a component's FMU
    /// found here is opened from its unpacked folder instead of being unpacked again.
    pub unpacked: Option<Arc<Unpacking>>,
    /// Work of the caller's done on a thread of its own from the start of the FMUs'
    /// initialization, joined before [`run`] returns: a controller's design keeps one
    /// core busy then and leaves the others idle (the CLI makes the plot's canvases).
    pub meanwhile: Option<Meanwhile>,
}

/// Work for [`RunOptions::meanwhile`].
#[derive(Clone)]
pub struct Meanwhile(pub Arc<dyn Fn() + Send + Sync>);

impl std::fmt::Debug for Meanwhile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Meanwhile(..)")
    }
}

/// Which rows of a run its [`Recording`] holds in memory. The CSV, when one is written,
/// gets every row whatever is kept; keeping fewer rows spares the memory of a long run
/// and its page faults in the stepping loop (the whole hour's ten columns are 5.8 MB,
/// about 2 ms of the loop's 35 ms).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Keep {
    /// Every row.
    #[default]
    All,
    /// The last `n` rows (at least one).
    Last(usize),
    /// The rows the error table and the last-period plot read: the report's last period
    /// and the row before it, [`crate::report::window_rows`] rows, with the period as
    /// [`Outcome::period`] resolves it after initialization (else
    /// [`crate::report::FALLBACK_PERIOD`]). Every row for a system without a `[report]`.
    LastPeriod,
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
    /// Waiting for the CSV writer after the loop (the rows it had not written yet).
    pub csv_tail: Duration,
}

/// The result of a run that got as far as initialization.
#[derive(Debug)]
pub struct Outcome {
    /// Rows recorded (all of them, or those before a failure), as far as
    /// [`RunOptions::keep`] keeps them.
    pub recording: Recording,
    /// Communication points completed: the rows the CSV got.
    pub rows: usize,
    /// Why the run stopped early, if it did.
    pub failure: Option<anyhow::Error>,
    /// The communication point where an interrupt stopped the run, if one did.
    pub interrupted: Option<f64>,
    /// The report period in seconds (from the system's `[report]`), if resolved.
    pub period: Option<f64>,
    /// Phase timings.
    pub timings: Timings,
    /// The FMUs being unloaded; dropping the outcome waits for it.
    pub unload: crate::component::Unload,
}

struct Comp {
    name: String,
    inst: Handle,
    /// fmi2Error/fmi2Fatal seen: no fmi2Terminate.
    broken: bool,
    /// Left initialization mode: before that FMI 2.0 allows fmi2FreeInstance (and
    /// fmi2Reset) but not fmi2Terminate, e.g. when another component failed to initialize.
    initialized: bool,
}

/// Why a call failed.
struct Failure {
    comp: usize,
    err: CallError,
    /// What happened instead of a status, where the status does not say it all.
    detail: Option<String>,
}

type Step<T> = std::result::Result<T, Failure>;

#[inline]
fn call<T>(comp: usize, r: std::result::Result<T, CallError>) -> Step<T> {
    r.map_err(|err| Failure {
        comp,
        err,
        detail: None,
    })
}

/// The logger of one instance: keeps its last messages (to explain a failure) and
/// forwards each to the `log` crate with the instance name as target (printed with -v,
/// or warnings and errors always).
fn instance_logger() -> Logger {
    Logger::with_forward(64, Some(Box::new(crate::logging::forward)))
}

/// Run `sys`. Errors before initialization (unpacking, loading, instantiating) are
/// returned as `Err`; a failure from initialization on is reported in
/// [`Outcome::failure`] with what was recorded until then.
pub fn run(sys: &System, opts: &RunOptions) -> Result<Outcome> {
    let t0 = Instant::now();
    let (fmus, handles) = crate::component::instantiate(
        sys,
        opts.fmu_logging,
        instance_logger,
        opts.unpacked.as_deref(),
    )?;
    let comps: Vec<Comp> = sys
        .components
        .iter()
        .zip(handles)
        .map(|(c, inst)| Comp {
            name: c.name.clone(),
            inst,
            broken: false,
            initialized: false,
        })
        .collect();
    let load = t0.elapsed();

    let streamer = match &opts.csv {
        Some(path) => Some(Streamer::start(
            path,
            &sys.record
                .iter()
                .map(|n| sys.node_name(*n))
                .collect::<Vec<_>>(),
            sys.record
                .iter()
                .map(|n| Kind::of(sys.node_type(*n)))
                .collect(),
            sys.n_steps + 1,
        )?),
        None => None,
    };
    let mut m = Machine::new(sys, comps, streamer);
    let meanwhile = opts.meanwhile.clone().and_then(|Meanwhile(work)| {
        // Without a thread the work is not done; the caller's result says so.
        std::thread::Builder::new()
            .name("meanwhile".into())
            .spawn(move || work())
            .ok()
    });
    let t1 = Instant::now();
    let init = m.initialize();
    let init_time = t1.elapsed();
    let mut period = None;
    let mut failure = None;
    let mut interrupted = None;
    let mut rows = 0;
    let t2 = Instant::now();
    match init {
        Err(f) => failure = Some(m.describe(f, "during initialization")),
        Ok(()) => {
            period = m.period();
            let all = sys.n_steps + 1;
            m.keep_rows(match opts.keep {
                Keep::All => all,
                Keep::Last(n) => n.clamp(1, all),
                Keep::LastPeriod if sys.report.is_some() => crate::report::window_rows(
                    sys.step,
                    period.unwrap_or(crate::report::FALLBACK_PERIOD),
                )
                .min(all),
                Keep::LastPeriod => all,
            });
            match m.run_loop(opts.progress, opts.interrupt.as_deref()) {
                Ok(()) => rows = sys.n_steps + 1,
                Err(Stop::Failed(k, t, f)) => {
                    rows = k;
                    failure = Some(m.describe(f, &format!("at t = {t}")));
                }
                Err(Stop::Interrupted(k, t)) => {
                    rows = k;
                    interrupted = Some(t);
                }
            }
        }
    }
    let run_time = t2.elapsed();
    m.terminate();
    // Instances are freed before their FMUs unload and remove the unpacked files, which
    // starts before the wait for the CSV writer's last rows, so that it runs meanwhile.
    drop(m.comps);
    let unload = crate::component::Unload::start(fmus);
    let t3 = Instant::now();
    let streamed = m.streamer.take().map(Streamer::finish);
    let csv_tail = t3.elapsed();
    let mut recording = m.recording;
    recording.finish_ring(rows, m.capacity, |k| sys.time(k));
    if let Some(h) = meanwhile {
        // A panic in the caller's work is the caller's to see (its result is missing).
        let _ = h.join();
    }
    if let Some(Err(e)) = streamed {
        failure.get_or_insert(e);
    }
    Ok(Outcome {
        recording,
        rows,
        failure,
        interrupted,
        period,
        timings: Timings {
            load,
            init: init_time,
            run: run_time,
            csv_tail,
        },
        unload,
    })
}

struct Machine<'s> {
    sys: &'s System,
    comps: Vec<Comp>,
    levels: Vec<Level>,
    slots: Slots,
    cursors: Vec<signal::Cursor>,
    recs: Vec<Rec>,
    /// Per recorded column, in order: where its value comes from.
    rec_sources: Vec<RecSource>,
    /// The kept rows: a ring of `capacity` rows, the current one at `slot` (= k mod
    /// capacity for communication point k).
    recording: Recording,
    capacity: usize,
    slot: usize,
    streamer: Option<Streamer>,
}

/// Why the loop stopped early: (complete rows, communication point, …).
enum Stop {
    Failed(usize, f64, Failure),
    Interrupted(usize, f64),
}

impl<'s> Machine<'s> {
    fn initialize(&mut self) -> Step<()> {
        let sys = self.sys;
        for (ci, c) in sys.components.iter().enumerate() {
            let inst = &mut self.comps[ci].inst;
            call(ci, inst.setup_experiment(None, sys.start, Some(sys.stop)))?;
            for (vi, value) in &c.parameters {
                let vr = [c.info.variables[*vi].vr];
                let r = match value {
                    Value::Real(x) => inst.set_real(&vr, &[*x]),
                    Value::Integer(x) => inst.set_integer(&vr, &[*x]),
                    Value::Boolean(b) => inst.set_boolean(&vr, &[i32::from(*b)]),
                    Value::String(s) => inst.set_string(&vr, &[s.as_str()]),
                };
                call(ci, r)?;
            }
            call(ci, inst.enter_initialization_mode())?;
        }
        // Initial values through the connections, so the FMUs initialize with them.
        self.exchange(sys.start)?;
        for ci in 0..self.comps.len() {
            call(ci, self.comps[ci].inst.exit_initialization_mode())?;
            self.comps[ci].initialized = true;
        }
        Ok(())
    }

    /// Make room for `rows` rows (≥ 1) in the recording; zeroed columns are mapped
    /// lazily (calloc), so rows the loop never writes cost nothing.
    fn keep_rows(&mut self, rows: usize) {
        self.recording = plan::recording(self.sys, rows);
        self.capacity = rows;
        self.slot = 0;
    }

    fn period(&mut self) -> Option<f64> {
        let report = self.sys.report.as_ref()?;
        match report.period {
            Period::Seconds(s) => Some(s),
            Period::Variable(Node::Fmu { comp, var }) => {
                let vr = [self.sys.components[comp].info.variables[var].vr];
                let mut x = [f64::NAN];
                self.comps[comp].inst.get_real(&vr, &mut x).ok()?;
                (x[0].is_finite() && x[0] > 0.0).then_some(x[0])
            }
            Period::Variable(Node::Signal { sig, col }) => match &self.sys.signals[sig].data[col] {
                Some(Values::Real(v)) => v.first().copied(),
                _ => None,
            },
        }
    }

    /// Get and set at time `t`, level by level.
    #[inline]
    fn exchange(&mut self, t: f64) -> Step<()> {
        let sys = self.sys;
        let slots = &mut self.slots;
        for lv in &mut self.levels {
            for g in &lv.gets {
                let inst = &mut self.comps[g.comp].inst;
                let n = g.vrs.len();
                let r = match g.ty {
                    VarType::Real => inst.get_real(&g.vrs, &mut slots.r[g.first..g.first + n]),
                    VarType::Integer => {
                        inst.get_integer(&g.vrs, &mut slots.i[g.first..g.first + n])
                    }
                    VarType::Boolean => {
                        inst.get_boolean(&g.vrs, &mut slots.b[g.first..g.first + n])
                    }
                    _ => inst.get_string(&g.vrs, &mut slots.s[g.first..g.first + n]),
                };
                call(g.comp, r)?;
            }
            for sg in &lv.sig_gets {
                let s = &sys.signals[sg.sig];
                let row = self.cursors[sg.sig].row_at(&s.table.times, t);
                match &s.data[sg.col] {
                    Some(Values::Real(v)) => {
                        slots.r[sg.slot] = signal::real_at(&s.table.times, v, row, t, sg.interp)
                    }
                    Some(Values::Integer(v)) => slots.i[sg.slot] = v[row],
                    Some(Values::Boolean(v)) => slots.b[sg.slot] = v[row],
                    Some(Values::String(v)) if slots.s[sg.slot] != v[row] => {
                        slots.s[sg.slot].clone_from(&v[row]);
                    }
                    Some(Values::String(_)) | None => {}
                }
            }
            for s in &mut lv.sets {
                let inst = &mut self.comps[s.comp].inst;
                let r = match s.ty {
                    VarType::Real => {
                        for (b, &k) in s.buf_r.iter_mut().zip(&s.slots) {
                            *b = slots.r[k];
                        }
                        inst.set_real(&s.vrs, &s.buf_r)
                    }
                    VarType::Integer => {
                        for (b, &k) in s.buf_i.iter_mut().zip(&s.slots) {
                            *b = slots.i[k];
                        }
                        inst.set_integer(&s.vrs, &s.buf_i)
                    }
                    VarType::Boolean => {
                        for (b, &k) in s.buf_i.iter_mut().zip(&s.slots) {
                            *b = slots.b[k];
                        }
                        inst.set_boolean(&s.vrs, &s.buf_i)
                    }
                    _ => {
                        for (b, &k) in s.buf_s.iter_mut().zip(&s.slots) {
                            if *b != slots.s[k] {
                                b.clone_from(&slots.s[k]);
                            }
                        }
                        let strs: Vec<&str> = s.buf_s.iter().map(String::as_str).collect();
                        inst.set_string(&s.vrs, &strs)
                    }
                };
                call(s.comp, r)?;
            }
        }
        Ok(())
    }

    #[inline]
    fn record(&mut self, k: usize) -> Step<()> {
        let sys = self.sys;
        for r in &mut self.recs {
            let inst = &mut self.comps[r.comp].inst;
            let res = match r.ty {
                VarType::Real => inst.get_real(&r.vrs, &mut r.buf_r),
                VarType::Integer => inst.get_integer(&r.vrs, &mut r.buf_i),
                VarType::Boolean => inst.get_boolean(&r.vrs, &mut r.buf_i),
                _ => inst.get_string(&r.vrs, &mut r.buf_s),
            };
            call(r.comp, res)?;
        }
        // Each value goes into its column (at its slot of the ring) and, in the same pass,
        // into the CSV chunk.
        let t = sys.time(k);
        let at = self.slot;
        let mut chunk = self.streamer.as_mut().map(|st| {
            let c = st.chunk();
            c.begin_row(t);
            c
        });
        let cols = self.recording.columns.iter_mut();
        for (col, src) in cols.zip(&self.rec_sources) {
            let cell = match *src {
                RecSource::Slot(ty, slot) => match ty {
                    VarType::Real => Cell::Real(self.slots.r[slot]),
                    VarType::Integer => Cell::Integer(self.slots.i[slot]),
                    VarType::Boolean => Cell::Integer(self.slots.b[slot]),
                    _ => Cell::Text(&self.slots.s[slot]),
                },
                RecSource::Read(r, i) => {
                    let r = &self.recs[r];
                    match r.ty {
                        VarType::Real => Cell::Real(r.buf_r[i]),
                        VarType::Integer | VarType::Boolean => Cell::Integer(r.buf_i[i]),
                        _ => Cell::Text(&r.buf_s[i]),
                    }
                }
                RecSource::Signal(sig, c, interp) => {
                    let s = &sys.signals[sig];
                    let row = self.cursors[sig].row_at(&s.table.times, t);
                    match &s.data[c] {
                        Some(Values::Real(v)) => {
                            Cell::Real(signal::real_at(&s.table.times, v, row, t, interp))
                        }
                        Some(Values::Integer(v) | Values::Boolean(v)) => Cell::Integer(v[row]),
                        Some(Values::String(v)) => Cell::Text(&v[row]),
                        // No data (validation types every recorded signal column, so
                        // only a hand-built System gets here): the column keeps what it
                        // holds, its zero start value.
                        None => {
                            if let Some(c) = &mut chunk {
                                match col.get_str(at) {
                                    Some(s) => c.text(s),
                                    None => c.num(col.get(at)),
                                }
                            }
                            continue;
                        }
                    }
                }
            };
            match cell {
                Cell::Real(x) => {
                    col.set_real(at, x);
                    if let Some(c) = &mut chunk {
                        c.num(x);
                    }
                }
                Cell::Integer(x) => {
                    col.set_integer(at, x);
                    if let Some(c) = &mut chunk {
                        // Exact; a Boolean's CSV cell is 1 for any non-zero number.
                        c.num(f64::from(x));
                    }
                }
                Cell::Text(s) => {
                    col.set_string(at, s);
                    if let Some(c) = &mut chunk {
                        c.text(s);
                    }
                }
            }
        }
        self.slot = if at + 1 == self.capacity { 0 } else { at + 1 };
        if let Some(st) = &mut self.streamer {
            st.row_done(k);
        }
        Ok(())
    }

    /// The stepping loop; on failure or interrupt, the number of complete rows and the
    /// communication point.
    fn run_loop(
        &mut self,
        progress: bool,
        interrupt: Option<&AtomicBool>,
    ) -> std::result::Result<(), Stop> {
        let sys = self.sys;
        let n = sys.n_steps;
        let started = Instant::now();
        let show = progress && std::io::stdout().is_terminal();
        let mut bar: Option<indicatif::ProgressBar> = None;
        for k in 0..=n {
            let t = sys.time(k);
            self.exchange(t).map_err(|f| Stop::Failed(k, t, f))?;
            self.record(k).map_err(|f| Stop::Failed(k, t, f))?;
            if k == n {
                break;
            }
            if interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
                return Err(Stop::Interrupted(k + 1, t));
            }
            let h = sys.step_len(k);
            for ci in 0..self.comps.len() {
                self.step(ci, t, h).map_err(|f| Stop::Failed(k + 1, t, f))?;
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

    /// `fmi2DoStep` of one component; Discard and Pending stop the run like an error
    /// (this master neither retries nor waits).
    #[inline]
    fn step(&mut self, ci: usize, t: f64, h: f64) -> Step<()> {
        let inst = &mut self.comps[ci].inst;
        match inst.do_step(t, h, true) {
            Ok(StepStatus::Ok | StepStatus::Warning) => Ok(()),
            Ok(StepStatus::Discard) => {
                let last = inst
                    .get_real_status(
                        fmi2_host::instance::co_simulation::StatusKind::LastSuccessfulTime,
                    )
                    .ok();
                Err(Failure {
                    comp: ci,
                    err: CallError::Discard("fmi2DoStep"),
                    detail: Some(match last {
                        Some(tl) => format!(
                            "the step was discarded (last successful time {tl}); this master does not retry steps"
                        ),
                        None => "the step was discarded; this master does not retry steps".into(),
                    }),
                })
            }
            Ok(StepStatus::Pending) => Err(Failure {
                comp: ci,
                err: CallError::Pending("fmi2DoStep"),
                detail: Some("asynchronous steps are not supported by this master".into()),
            }),
            Err(err) => Err(Failure {
                comp: ci,
                err,
                detail: None,
            }),
        }
    }

    fn describe(&mut self, f: Failure, when: &str) -> anyhow::Error {
        let comp = &mut self.comps[f.comp];
        if let CallError::Crashed(func, death) = f.err {
            comp.broken = true;
            let last = comp
                .inst
                .logger()
                .last_problem()
                .map(|r| format!(" (its last message: {})", r.message))
                .unwrap_or_default();
            return anyhow::anyhow!(
                "{} crashed {when}: its isolated process {death} during {func}{last}; the other components were terminated",
                comp.name
            );
        }
        if !matches!(f.err, CallError::Discard(_) | CallError::Pending(_)) {
            comp.broken = true;
        }
        let msg = f.detail.clone().unwrap_or_else(|| {
            comp.inst
                .logger()
                .last_problem()
                .map(|r| r.message)
                .unwrap_or_else(|| "(the FMU logged no message)".into())
        });
        let func = f.err.function();
        // FMUs often start their message with the function's name; say it once.
        let prefix = if msg.starts_with(func) {
            String::new()
        } else {
            format!("{func}: ")
        };
        let status = match f.err {
            CallError::Invalid(_, s) => format!("the invalid status {s}"),
            CallError::NotExported(_) => "no such function".into(),
            CallError::Refused(_, why) => format!("nothing ({why})"),
            e => e.status_name().to_string(),
        };
        anyhow::anyhow!("{} returned {status} {when}: {prefix}{msg}", comp.name)
    }

    fn terminate(&mut self) {
        for c in &mut self.comps {
            if c.broken || !c.initialized || c.inst.is_fatal() {
                continue;
            }
            if let Err(e) = c.inst.terminate() {
                log::warn!(
                    "{}: fmi2Terminate returned {}{}",
                    c.name,
                    e.status_name(),
                    c.inst
                        .logger()
                        .last_problem()
                        .map(|m| format!(": {}", m.message))
                        .unwrap_or_default()
                );
            }
        }
    }
}
