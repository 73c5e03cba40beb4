//! The system description file (TOML): components, signals, connections, timing, what
//! to record, and an optional `[report]` (tracking pairs for the plot and the error table).
//!
//! ```toml
//! start = 0.0          # s (default 0)
//! stop = 60.0          # s
//! step = 0.05          # communication step, s
//! connections = ["ArmPlant.y1 -> PrcController.y1", "PrcController.u1 -> ArmPlant.u1"]
//! record = ["ArmPlant.y1", "PrcController.u1"]   # default: every output
//!
//! [[components]]
//! name = "ArmPlant"
//! fmu = "ArmPlant.fmu"            # relative to this file's directory
//! parameters = { gain1 = 1.1 }
//!
//! [[signals]]                     # a CSV file as a component whose outputs are its columns
//! name = "drive"
//! file = "drive.csv"
//! ```
//!
//! Every problem is reported with the file, line and column of the offending text and
//! what is wrong; all problems of a file are reported at once.

use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::model::{Causality, ModelInfo, VarType};
use crate::schedule::{self, Schedule};
use crate::signal::SignalTable;

/// Where a problem is.
#[derive(Clone, Debug, PartialEq)]
pub enum Loc {
    /// A byte range of the system file.
    File(Range<usize>),
    /// A command-line option (its text).
    Cli(String),
    /// The file as a whole.
    Whole,
}

/// One problem of a system description, located.
#[derive(Clone, Debug)]
pub struct Problem {
    /// Where.
    pub loc: Loc,
    /// What is wrong.
    pub message: String,
}

/// All problems of a system description, ready to print.
#[derive(Debug)]
pub struct SystemError {
    /// The file's name as given.
    pub file: String,
    /// Each problem: `file:line:col: message` plus the source line, or `--opt: message`.
    pub problems: Vec<String>,
}

impl fmt::Display for SystemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.problems.len();
        write!(
            f,
            "{} has {} problem{}:",
            self.file,
            n,
            if n == 1 { "" } else { "s" }
        )?;
        for p in &self.problems {
            write!(f, "\n{p}")?;
        }
        Ok(())
    }
}

impl std::error::Error for SystemError {}

/// 1-based line and column of byte offset `pos` in `text`.
pub fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(text.len());
    let before = &text[..pos];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn render(file: &str, text: &str, p: &Problem) -> String {
    match &p.loc {
        Loc::Cli(opt) => format!("  {opt}: {}", p.message),
        Loc::Whole => format!("  {file}: {}", p.message),
        Loc::File(span) => {
            let (line, col) = line_col(text, span.start);
            let src = text.lines().nth(line - 1).unwrap_or("");
            let width = text[span.start.min(text.len())..span.end.min(text.len())]
                .lines()
                .next()
                .map_or(1, |l| l.chars().count().max(1));
            format!(
                "  {file}:{line}:{col}: {}\n   {line:>4} | {src}\n        | {}{}",
                p.message,
                " ".repeat(col - 1),
                "^".repeat(width)
            )
        }
    }
}

// ---------------------------------------------------------------------------------------
// The file as written.

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSystem {
    name: Option<Spanned<String>>,
    start: Option<Spanned<f64>>,
    stop: Option<Spanned<f64>>,
    step: Option<Spanned<f64>>,
    #[serde(default)]
    connections: Vec<Spanned<String>>,
    record: Option<Vec<Spanned<String>>>,
    #[serde(default)]
    components: Vec<Spanned<RawComponent>>,
    #[serde(default)]
    signals: Vec<Spanned<RawSignal>>,
    report: Option<Spanned<RawReport>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawComponent {
    name: Spanned<String>,
    fmu: Spanned<String>,
    #[serde(default)]
    parameters: BTreeMap<Spanned<String>, Spanned<toml::Value>>,
    /// Skip the step-size check against DefaultExperiment (for FMUs whose step is a
    /// parameter).
    #[serde(default = "yes")]
    check_step: bool,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSignal {
    name: Spanned<String>,
    file: Spanned<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReport {
    #[serde(default)]
    tracking: Vec<Spanned<RawTracking>>,
    #[serde(default)]
    controls: Vec<Spanned<String>>,
    period: Option<Spanned<RawPeriod>>,
    plot: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTracking {
    output: Spanned<String>,
    reference: Spanned<String>,
    label: Option<String>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawPeriod {
    Seconds(f64),
    Variable(String),
}

// ---------------------------------------------------------------------------------------
// The validated system.

/// A value for a variable, typed after the variable.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// fmi2Real.
    Real(f64),
    /// fmi2Integer (also enumerations).
    Integer(i32),
    /// fmi2Boolean.
    Boolean(bool),
    /// fmi2String.
    String(String),
}

/// One FMU instance.
#[derive(Clone, Debug)]
pub struct Component {
    /// Instance name.
    pub name: String,
    /// The .fmu file.
    pub fmu: PathBuf,
    /// Its model description.
    pub info: ModelInfo,
    /// Start values to set before initialization: (variable position, value).
    pub parameters: Vec<(usize, Value)>,
}

/// One CSV input signal.
#[derive(Clone, Debug)]
pub struct Signal {
    /// Name used in connections.
    pub name: String,
    /// The file.
    pub file: PathBuf,
    /// Its samples.
    pub table: SignalTable,
}

/// A value source or any variable: an FMU variable or a signal column.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// Variable `var` (position in `ModelInfo::variables`) of component `comp`.
    Fmu {
        /// Component index.
        comp: usize,
        /// Variable position.
        var: usize,
    },
    /// Column `col` of signal `sig`.
    Signal {
        /// Signal index.
        sig: usize,
        /// Column index.
        col: usize,
    },
}

/// A connection from an output (or signal column) to an input.
#[derive(Clone, Debug)]
pub struct Connection {
    /// Source.
    pub from: Node,
    /// Destination component.
    pub to_comp: usize,
    /// Destination variable position.
    pub to_var: usize,
    /// Where it is written.
    pub loc: Loc,
}

/// An output compared with a reference (plot and error table).
#[derive(Clone, Debug)]
pub struct Tracking {
    /// The measured output.
    pub output: Node,
    /// The reference.
    pub reference: Node,
    /// Label ("joint 1").
    pub label: String,
}

/// Where the period of the error table comes from.
#[derive(Clone, Debug)]
pub enum Period {
    /// A number of seconds.
    Seconds(f64),
    /// A Real parameter of a component, read after initialization.
    Variable(Node),
}

/// What to plot and tabulate.
#[derive(Clone, Debug)]
pub struct Report {
    /// Tracking pairs.
    pub tracking: Vec<Tracking>,
    /// Control signals.
    pub controls: Vec<Node>,
    /// Period of the error table (and of the plotted window).
    pub period: Period,
    /// Plot the whole run instead of the last period.
    pub plot_all: bool,
}

/// A validated system, ready to run.
#[derive(Clone, Debug)]
pub struct System {
    /// Name (the file stem, or `name = ...`).
    pub name: String,
    /// Start time.
    pub start: f64,
    /// Stop time.
    pub stop: f64,
    /// Communication step.
    pub step: f64,
    /// Number of steps: stop = start + n_steps·step.
    pub n_steps: usize,
    /// FMU instances.
    pub components: Vec<Component>,
    /// Input signals.
    pub signals: Vec<Signal>,
    /// Connections.
    pub connections: Vec<Connection>,
    /// Recorded variables, in CSV column order.
    pub record: Vec<Node>,
    /// Plot and error table.
    pub report: Option<Report>,
    /// Exchange order at a communication point.
    pub schedule: Schedule,
}

impl System {
    /// `Component.variable` of a node.
    pub fn node_name(&self, n: Node) -> String {
        match n {
            Node::Fmu { comp, var } => {
                let c = &self.components[comp];
                format!("{}.{}", c.name, c.info.variables[var].name)
            }
            Node::Signal { sig, col } => {
                let s = &self.signals[sig];
                format!("{}.{}", s.name, s.table.columns[col])
            }
        }
    }

    /// The FMI type of a node (signal columns are Real).
    pub fn node_type(&self, n: Node) -> VarType {
        match n {
            Node::Fmu { comp, var } => self.components[comp].info.variables[var].ty,
            Node::Signal { .. } => VarType::Real,
        }
    }

    /// The unit of a node, if declared.
    pub fn node_unit(&self, n: Node) -> Option<&str> {
        match n {
            Node::Fmu { comp, var } => self.components[comp].info.variables[var].unit.as_deref(),
            Node::Signal { .. } => None,
        }
    }
}

/// Command-line changes applied on top of the file.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// `--stop-time`.
    pub stop: Option<f64>,
    /// `--step`.
    pub step: Option<f64>,
    /// `--set Component.var=value`, as typed.
    pub set: Vec<String>,
}

/// The text of a system description and where relative paths start.
pub struct Source<'a> {
    /// Name for messages (the path as given).
    pub name: String,
    /// The TOML text.
    pub text: &'a str,
    /// Directory FMU and signal paths are relative to.
    pub base_dir: PathBuf,
}

/// The default system (arm + controller), embedded; its FMU paths are relative to the
/// workspace's `target/fmu/`.
pub const DEFAULT_SYSTEM: &str = include_str!("../systems/arm_prc.toml");

/// Parse and validate a system description. `load` reads an FMU's model description
/// (normally [`ModelInfo::from_fmu`]).
pub fn load(
    src: &Source<'_>,
    overrides: &Overrides,
    load: &dyn Fn(&Path) -> anyhow::Result<ModelInfo>,
) -> Result<System, SystemError> {
    let fail = |problems: Vec<Problem>| SystemError {
        file: src.name.clone(),
        problems: problems
            .iter()
            .map(|p| render(&src.name, src.text, p))
            .collect(),
    };
    let raw: RawSystem = toml::from_str(src.text).map_err(|e| {
        let loc = e.span().map_or(Loc::Whole, Loc::File);
        fail(vec![Problem {
            loc,
            message: e.message().trim().to_owned(),
        }])
    })?;
    let mut v = Validator {
        problems: Vec::new(),
    };
    let sys = v.system(src, raw, overrides, load);
    if v.problems.is_empty()
        && let Some(sys) = sys
    {
        Ok(sys)
    } else {
        Err(fail(v.problems))
    }
}

struct Validator {
    problems: Vec<Problem>,
}

fn span<T>(s: &Spanned<T>) -> Loc {
    Loc::File(s.span())
}

/// Relative tolerance for "a whole number of steps".
const STEP_TOL: f64 = 1e-9;

fn whole_multiple(x: f64, unit: f64) -> Option<usize> {
    let n = (x / unit).round();
    (n >= 1.0 && (n * unit - x).abs() <= STEP_TOL * x.abs().max(unit)).then_some(n as usize)
}

impl Validator {
    fn err(&mut self, loc: Loc, message: impl Into<String>) {
        self.problems.push(Problem {
            loc,
            message: message.into(),
        });
    }

    fn system(
        &mut self,
        src: &Source<'_>,
        raw: RawSystem,
        ov: &Overrides,
        load: &dyn Fn(&Path) -> anyhow::Result<ModelInfo>,
    ) -> Option<System> {
        // Timing.
        let start = raw.start.as_ref().map_or(0.0, |s| *s.get_ref());
        let start_loc = raw.start.as_ref().map_or(Loc::Whole, span);
        if !start.is_finite() {
            self.err(start_loc.clone(), format!("start = {start} is not finite"));
        }
        let (stop, stop_loc) = match (ov.stop, &raw.stop) {
            (Some(s), _) => (s, Loc::Cli(format!("--stop-time {s}"))),
            (None, Some(s)) => (*s.get_ref(), span(s)),
            (None, None) => {
                self.err(Loc::Whole, "`stop = <seconds>` is missing");
                (f64::NAN, Loc::Whole)
            }
        };
        let (step, step_loc) = match (ov.step, &raw.step) {
            (Some(s), _) => (s, Loc::Cli(format!("--step {s}"))),
            (None, Some(s)) => (*s.get_ref(), span(s)),
            (None, None) => {
                self.err(
                    Loc::Whole,
                    "`step = <seconds>` (the communication step) is missing",
                );
                (f64::NAN, Loc::Whole)
            }
        };
        let mut n_steps = 0;
        if !(step.is_finite() && step > 0.0) {
            if !step.is_nan() || raw.step.is_some() || ov.step.is_some() {
                self.err(
                    step_loc.clone(),
                    format!("step = {step} must be finite and > 0"),
                );
            }
        } else if !(stop.is_finite() && stop > start) {
            if !stop.is_nan() || raw.stop.is_some() || ov.stop.is_some() {
                self.err(
                    stop_loc.clone(),
                    format!("stop = {stop} must be finite and after start = {start}"),
                );
            }
        } else {
            match whole_multiple(stop - start, step) {
                Some(n) => n_steps = n,
                None => self.err(
                    step_loc.clone(),
                    format!(
                        "stop − start = {} s is not a whole number of steps of {step} s",
                        stop - start
                    ),
                ),
            }
        }

        // Components.
        let mut names: HashMap<String, Loc> = HashMap::new();
        let mut components = Vec::new();
        let mut comp_ok = Vec::new();
        let mut check_step = Vec::new();
        let mut raw_params = Vec::new();
        for c in raw.components {
            let c = c.into_inner();
            let name = c.name.get_ref().clone();
            self.check_name(&name, span(&c.name), &mut names);
            let path = src.base_dir.join(c.fmu.get_ref());
            let info = if path.is_file() {
                match load(&path) {
                    Ok(info) => Some(info),
                    Err(e) => {
                        self.err(
                            span(&c.fmu),
                            format!("component \"{name}\": cannot use {}: {e:#}", path.display()),
                        );
                        None
                    }
                }
            } else {
                let hint = if path.to_string_lossy().contains("target/fmu") {
                    " (build it with `cosim package`)"
                } else {
                    ""
                };
                self.err(
                    span(&c.fmu),
                    format!(
                        "component \"{name}\": FMU file {} not found{hint}",
                        path.display()
                    ),
                );
                None
            };
            comp_ok.push(info.is_some());
            components.push(Component {
                name,
                fmu: path,
                info: info.unwrap_or_else(empty_info),
                parameters: Vec::new(),
            });
            check_step.push((c.check_step, span(&c.fmu)));
            raw_params.push(c.parameters);
        }

        // Signals.
        let mut signals = Vec::new();
        for s in raw.signals {
            let s = s.into_inner();
            let name = s.name.get_ref().clone();
            self.check_name(&name, span(&s.name), &mut names);
            let path = src.base_dir.join(s.file.get_ref());
            let table = match SignalTable::load(&path) {
                Ok(t) => t,
                Err(e) => {
                    self.err(span(&s.file), format!("signal \"{name}\": {e:#}"));
                    SignalTable {
                        columns: Vec::new(),
                        times: vec![0.0],
                        values: Vec::new(),
                    }
                }
            };
            signals.push(Signal {
                name,
                file: path,
                table,
            });
        }

        let mut sys = System {
            name: raw
                .name
                .map(|n| n.into_inner())
                .unwrap_or_else(|| stem(&src.name)),
            start,
            stop,
            step,
            n_steps,
            components,
            signals,
            connections: Vec::new(),
            record: Vec::new(),
            report: None,
            schedule: Schedule::default(),
        };

        // Step sizes the FMUs can take.
        if n_steps > 0 {
            for (i, c) in sys.components.iter().enumerate() {
                let (check, _) = &check_step[i];
                if !comp_ok[i] || !check || c.info.can_handle_variable_step {
                    continue;
                }
                if let Some(h) = c.info.default_step
                    && h > 0.0
                    && whole_multiple(step, h).is_none()
                {
                    self.err(
                        step_loc.clone(),
                        format!(
                            "{} cannot take the communication step {step} s: it declares canHandleVariableCommunicationStepSize=\"false\" and DefaultExperiment stepSize=\"{h}\"; use a whole multiple of {h} s (or set `check_step = false` on the component if its step is a parameter)",
                            c.name
                        ),
                    );
                }
            }
        }

        // Parameters (file, then --set on top).
        let mut params: Vec<BTreeMap<String, (Value, Loc)>> =
            vec![BTreeMap::new(); sys.components.len()];
        for (i, ps) in raw_params.into_iter().enumerate() {
            if !comp_ok[i] {
                continue;
            }
            for (k, val) in ps {
                let loc = span(&k);
                if let Some(v) = self.param(
                    &sys.components[i],
                    k.get_ref(),
                    val.get_ref(),
                    loc.clone(),
                    span(&val),
                ) {
                    params[i].insert(k.into_inner(), (v, loc));
                }
            }
        }
        for s in &ov.set {
            let loc = Loc::Cli(format!("--set {s}"));
            let Some((lhs, rhs)) = s.split_once('=') else {
                self.err(loc, "expected Component.variable=value");
                continue;
            };
            let Some((cname, var)) = lhs.trim().split_once('.') else {
                self.err(loc, "expected Component.variable=value");
                continue;
            };
            let Some(ci) = sys.components.iter().position(|c| c.name == cname) else {
                self.err(
                    loc,
                    format!("no component named \"{cname}\" ({})", comp_names(&sys)),
                );
                continue;
            };
            if !comp_ok[ci] {
                continue;
            }
            let rhs = rhs.trim();
            // A TOML value (1e4, 3, true, "text"); a bare word is a string.
            let value = toml::from_str::<toml::Table>(&format!("v = {rhs}"))
                .ok()
                .and_then(|mut t| t.remove("v"))
                .unwrap_or_else(|| toml::Value::String(rhs.to_owned()));
            if let Some(v) = self.param(&sys.components[ci], var, &value, loc.clone(), loc.clone())
            {
                params[ci].insert(var.to_owned(), (v, loc));
            }
        }
        for (c, ps) in sys.components.iter_mut().zip(params) {
            c.parameters = ps
                .into_iter()
                .map(|(k, (v, _))| (c.info.position(&k).unwrap(), v))
                .collect();
        }

        // Connections.
        let mut driven: HashMap<(usize, usize), (Node, Loc)> = HashMap::new();
        for c in &raw.connections {
            let loc = span(c);
            let text = c.get_ref();
            let Some((a, b)) = text.split_once("->") else {
                self.err(
                    loc,
                    format!("expected \"Component.output -> Component.input\", found \"{text}\""),
                );
                continue;
            };
            let (a, b) = (a.trim(), b.trim());
            let from = self.source(&sys, &comp_ok, a, loc.clone());
            let to = self.destination(&sys, &comp_ok, b, loc.clone());
            let (Some(from), Some((tc, tv))) = (from, to) else {
                continue;
            };
            let (ft, tt) = (
                sys.node_type(from),
                sys.components[tc].info.variables[tv].ty,
            );
            if ft != tt {
                self.err(
                    loc.clone(),
                    format!(
                        "cannot connect {} ({ft}) to {} ({tt}): the types differ",
                        sys.node_name(from),
                        b
                    ),
                );
                continue;
            }
            if ft == VarType::String {
                self.err(
                    loc.clone(),
                    format!(
                        "cannot connect {}: String connections are not supported",
                        sys.node_name(from)
                    ),
                );
                continue;
            }
            if let Some((prev, ploc)) = driven.get(&(tc, tv)) {
                let where_ = match ploc {
                    Loc::File(r) => format!("line {}", line_col(src.text, r.start).0),
                    other => format!("{other:?}"),
                };
                self.err(
                    loc.clone(),
                    format!(
                        "input {b} is connected twice: it is already driven by {} ({where_})",
                        sys.node_name(*prev)
                    ),
                );
                continue;
            }
            driven.insert((tc, tv), (from, loc.clone()));
            sys.connections.push(Connection {
                from,
                to_comp: tc,
                to_var: tv,
                loc,
            });
        }

        // Record.
        match &raw.record {
            Some(list) => {
                for r in list {
                    if let Some(n) = self.any_node(&sys, &comp_ok, r.get_ref(), span(r)) {
                        if sys.record.contains(&n) {
                            self.err(span(r), format!("{} is recorded twice", r.get_ref()));
                        } else {
                            sys.record.push(n);
                        }
                    }
                }
            }
            None => {
                for (ci, c) in sys.components.iter().enumerate() {
                    for (vi, v) in c.info.variables.iter().enumerate() {
                        if v.causality == Causality::Output {
                            sys.record.push(Node::Fmu { comp: ci, var: vi });
                        }
                    }
                }
            }
        }
        for n in &sys.record {
            if sys.node_type(*n) == VarType::String {
                self.err(
                    Loc::Whole,
                    format!(
                        "{} is a String: only numbers can be recorded",
                        sys.node_name(*n)
                    ),
                );
            }
        }

        // Report.
        if let Some(r) = raw.report {
            let r = r.into_inner();
            let mut report = Report {
                tracking: Vec::new(),
                controls: Vec::new(),
                period: Period::Seconds(20.0),
                plot_all: false,
            };
            for t in &r.tracking {
                let t = t.get_ref();
                let o = self.real_node(&sys, &comp_ok, &t.output);
                let rf = self.real_node(&sys, &comp_ok, &t.reference);
                if let (Some(output), Some(reference)) = (o, rf) {
                    let label = t.label.clone().unwrap_or_else(|| sys.node_name(output));
                    report.tracking.push(Tracking {
                        output,
                        reference,
                        label,
                    });
                }
            }
            for c in &r.controls {
                if let Some(n) = self.real_node(&sys, &comp_ok, c) {
                    report.controls.push(n);
                }
            }
            match r.period.as_ref().map(|p| (p.get_ref(), span(p))) {
                None => {}
                Some((RawPeriod::Seconds(s), loc)) => {
                    if s.is_finite() && *s > 0.0 {
                        report.period = Period::Seconds(*s);
                    } else {
                        self.err(loc, format!("period = {s} must be finite and > 0"));
                    }
                }
                Some((RawPeriod::Variable(name), loc)) => {
                    if let Some(n) = self.any_node(&sys, &comp_ok, name, loc.clone()) {
                        if sys.node_type(n) == VarType::Real {
                            report.period = Period::Variable(n);
                        } else {
                            self.err(loc, format!("period: {name} is not a Real"));
                        }
                    }
                }
            }
            if let Some(p) = &r.plot {
                match p.get_ref().as_str() {
                    "all" => report.plot_all = true,
                    "last-period" => report.plot_all = false,
                    other => self.err(
                        span(p),
                        format!("plot = \"{other}\": expected \"last-period\" or \"all\""),
                    ),
                }
            }
            // What is tabulated and plotted is recorded.
            let needed: Vec<Node> = report
                .tracking
                .iter()
                .flat_map(|t| [t.output, t.reference])
                .chain(report.controls.iter().copied())
                .collect();
            for n in needed {
                if !sys.record.contains(&n) {
                    sys.record.push(n);
                }
            }
            sys.report = Some(report);
        }

        // Exchange order; algebraic loops.
        if self.problems.is_empty() {
            match schedule::build(&sys) {
                Ok(s) => sys.schedule = s,
                Err(e) => self.err(sys.connections[e.connection].loc.clone(), e.message),
            }
        }
        let _ = start_loc;
        self.problems.is_empty().then_some(sys)
    }

    fn check_name(&mut self, name: &str, loc: Loc, names: &mut HashMap<String, Loc>) {
        if name.is_empty() || name.contains('.') || name.contains("->") {
            self.err(
                loc.clone(),
                format!("name \"{name}\" must be non-empty and contain no '.'"),
            );
        }
        if names.insert(name.to_owned(), loc.clone()).is_some() {
            self.err(
                loc,
                format!("there are two components or signals named \"{name}\""),
            );
        }
    }

    fn param(
        &mut self,
        c: &Component,
        name: &str,
        val: &toml::Value,
        key_loc: Loc,
        val_loc: Loc,
    ) -> Option<Value> {
        let Some(var) = c.info.var(name) else {
            self.err(
                key_loc,
                format!(
                    "{} has no variable \"{name}\" (parameters: {})",
                    c.name,
                    c.info.names_with(Causality::Parameter)
                ),
            );
            return None;
        };
        if !var.settable() {
            self.err(
                key_loc,
                format!(
                    "{}.{name} is {} {}: only parameters and inputs can be given values",
                    c.name,
                    article(&var.causality.to_string()),
                    var.causality
                ),
            );
            return None;
        }
        let got = match val {
            toml::Value::Float(_) => "a float",
            toml::Value::Integer(_) => "an integer",
            toml::Value::Boolean(_) => "a boolean",
            toml::Value::String(_) => "a string",
            _ => "a table or array",
        };
        let v = match (var.ty, val) {
            (VarType::Real, toml::Value::Float(x)) if x.is_finite() => Some(Value::Real(*x)),
            (VarType::Real, toml::Value::Integer(x)) => Some(Value::Real(*x as f64)),
            (VarType::Integer | VarType::Enumeration, toml::Value::Integer(x)) => {
                match i32::try_from(*x) {
                    Ok(x) => Some(Value::Integer(x)),
                    Err(_) => {
                        self.err(
                            val_loc,
                            format!("{}.{name} = {x} does not fit an Integer (32 bit)", c.name),
                        );
                        return None;
                    }
                }
            }
            (VarType::Boolean, toml::Value::Boolean(b)) => Some(Value::Boolean(*b)),
            (VarType::String, toml::Value::String(s)) => Some(Value::String(s.clone())),
            _ => None,
        };
        if v.is_none() {
            let what = if matches!(val, toml::Value::Float(x) if !x.is_finite()) {
                "a non-finite float".to_owned()
            } else {
                got.to_owned()
            };
            self.err(
                val_loc,
                format!(
                    "{}.{name} is {} {}, got {what}",
                    c.name,
                    article(&var.ty.to_string()),
                    var.ty
                ),
            );
        }
        v
    }

    /// `Comp.var` split, the component looked up; None (with a problem) if unknown.
    fn lookup<'s>(
        &mut self,
        sys: &System,
        text: &'s str,
        loc: &Loc,
    ) -> Option<(Result<usize, usize>, &'s str)> {
        let Some((cname, var)) = text.split_once('.') else {
            self.err(
                loc.clone(),
                format!("\"{text}\" is not of the form Component.variable"),
            );
            return None;
        };
        if let Some(i) = sys.components.iter().position(|c| c.name == cname) {
            return Some((Ok(i), var));
        }
        if let Some(i) = sys.signals.iter().position(|s| s.name == cname) {
            return Some((Err(i), var));
        }
        self.err(
            loc.clone(),
            format!(
                "\"{text}\": there is no component or signal named \"{cname}\" ({})",
                comp_names(sys)
            ),
        );
        None
    }

    fn signal_col(&mut self, sys: &System, si: usize, col: &str, loc: &Loc) -> Option<Node> {
        let s = &sys.signals[si];
        if s.table.columns.is_empty() {
            return None; // the file already failed
        }
        match s.table.column(col) {
            Some(c) => Some(Node::Signal { sig: si, col: c }),
            None => {
                self.err(
                    loc.clone(),
                    format!(
                        "signal \"{}\" has no column \"{col}\" (columns of {}: {})",
                        s.name,
                        s.file.display(),
                        s.table.columns.join(", ")
                    ),
                );
                None
            }
        }
    }

    fn source(&mut self, sys: &System, ok: &[bool], text: &str, loc: Loc) -> Option<Node> {
        match self.lookup(sys, text, &loc)? {
            (Err(si), col) => self.signal_col(sys, si, col, &loc),
            (Ok(ci), var) => {
                if !ok[ci] {
                    return None;
                }
                let c = &sys.components[ci];
                let Some(vi) = c.info.position(var) else {
                    self.err(
                        loc,
                        format!(
                            "{} has no variable \"{var}\" (outputs: {})",
                            c.name,
                            c.info.names_with(Causality::Output)
                        ),
                    );
                    return None;
                };
                let v = &c.info.variables[vi];
                if v.causality != Causality::Output {
                    self.err(
                        loc,
                        format!(
                            "{text} is {} {}: a connection must start at an output (outputs of {}: {})",
                            article(&v.causality.to_string()),
                            v.causality,
                            c.name,
                            c.info.names_with(Causality::Output)
                        ),
                    );
                    return None;
                }
                Some(Node::Fmu { comp: ci, var: vi })
            }
        }
    }

    fn destination(
        &mut self,
        sys: &System,
        ok: &[bool],
        text: &str,
        loc: Loc,
    ) -> Option<(usize, usize)> {
        match self.lookup(sys, text, &loc)? {
            (Err(si), _) => {
                self.err(
                    loc,
                    format!("{text}: signal \"{}\" has no inputs; a connection must end at an input of a component", sys.signals[si].name),
                );
                None
            }
            (Ok(ci), var) => {
                if !ok[ci] {
                    return None;
                }
                let c = &sys.components[ci];
                let Some(vi) = c.info.position(var) else {
                    self.err(
                        loc,
                        format!(
                            "{} has no variable \"{var}\" (inputs: {})",
                            c.name,
                            c.info.names_with(Causality::Input)
                        ),
                    );
                    return None;
                };
                let v = &c.info.variables[vi];
                if v.causality != Causality::Input {
                    self.err(
                        loc,
                        format!(
                            "{text} is {} {}: a connection must end at an input (inputs of {}: {})",
                            article(&v.causality.to_string()),
                            v.causality,
                            c.name,
                            c.info.names_with(Causality::Input)
                        ),
                    );
                    return None;
                }
                Some((ci, vi))
            }
        }
    }

    fn any_node(&mut self, sys: &System, ok: &[bool], text: &str, loc: Loc) -> Option<Node> {
        match self.lookup(sys, text, &loc)? {
            (Err(si), col) => self.signal_col(sys, si, col, &loc),
            (Ok(ci), var) => {
                if !ok[ci] {
                    return None;
                }
                let c = &sys.components[ci];
                match c.info.position(var) {
                    Some(vi) => Some(Node::Fmu { comp: ci, var: vi }),
                    None => {
                        self.err(
                            loc,
                            format!(
                                "{} has no variable \"{var}\" (outputs: {})",
                                c.name,
                                c.info.names_with(Causality::Output)
                            ),
                        );
                        None
                    }
                }
            }
        }
    }

    fn real_node(&mut self, sys: &System, ok: &[bool], s: &Spanned<String>) -> Option<Node> {
        let n = self.any_node(sys, ok, s.get_ref(), span(s))?;
        if sys.node_type(n) != VarType::Real {
            self.err(span(s), format!("{} is not a Real", s.get_ref()));
            return None;
        }
        Some(n)
    }
}

fn article(word: &str) -> &'static str {
    match word.chars().next() {
        Some('a' | 'e' | 'i' | 'o' | 'u' | 'A' | 'E' | 'I' | 'O' | 'U') => "an",
        _ => "a",
    }
}

fn comp_names(sys: &System) -> String {
    let names: Vec<&str> = sys
        .components
        .iter()
        .map(|c| c.name.as_str())
        .chain(sys.signals.iter().map(|s| s.name.as_str()))
        .collect();
    if names.is_empty() {
        "the system has none".into()
    } else {
        format!("known: {}", names.join(", "))
    }
}

fn stem(name: &str) -> String {
    Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "system".into())
}

fn empty_info() -> ModelInfo {
    ModelInfo::from_xml(EMPTY_XML).expect("the placeholder description parses")
}

const EMPTY_XML: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="missing" guid="{}">
  <CoSimulation modelIdentifier="missing"/>
  <ModelVariables/>
  <ModelStructure/>
</fmiModelDescription>"#;
