//! Validation of a parsed system file: timing, components, signals, parameters,
//! connections, what is recorded, the report, and the exchange order. Every problem is
//! collected with its location; nothing stops at the first.

use std::collections::{BTreeMap, HashMap};

use toml::Spanned;

use super::raw::{RawPeriod, RawReport, RawSystem};
use super::{
    Component, Connection, Loc, Node, Overrides, Period, Problem, Report, Signal, Source, System,
    Tracking, Value,
};
use crate::model::{Causality, Loader, VarType};
use crate::schedule::{self, Schedule};
use crate::signal::{Interpolation, SignalTable};

/// Collects the problems of one file.
#[derive(Default)]
pub(super) struct Validator {
    pub(super) problems: Vec<Problem>,
}

pub(super) fn span<T>(s: &Spanned<T>) -> Loc {
    Loc::File(s.span())
}

/// Relative tolerance for "a whole number of steps".
const STEP_TOL: f64 = 1e-9;

pub(super) fn whole_multiple(x: f64, unit: f64) -> Option<usize> {
    let n = (x / unit).round();
    (n >= 1.0 && (n * unit - x).abs() <= STEP_TOL * x.abs().max(unit)).then_some(n as usize)
}

/// The timing of a run: steps, and the shorter last step if any.
struct Timing {
    start: f64,
    stop: f64,
    step: f64,
    n_steps: usize,
    short_last: Option<f64>,
    step_loc: Loc,
}

/// Per component, what the later passes need from the file.
struct CompExtra {
    ok: bool,
    check_step: bool,
    params: BTreeMap<Spanned<String>, Spanned<toml::Value>>,
}

impl Validator {
    pub(super) fn err(&mut self, loc: Loc, message: impl Into<String>) {
        self.problems.push(Problem {
            loc,
            message: message.into(),
        });
    }

    pub(super) fn system(
        &mut self,
        src: &Source<'_>,
        raw: RawSystem,
        ov: &Overrides,
        load: &dyn Loader,
    ) -> Option<System> {
        let timing = self.timing(&raw, ov);
        let mut names: HashMap<String, Loc> = HashMap::new();
        let (components, mut extra) = self.components(src, raw.components, &mut names, load);
        let signals = self.signals(src, raw.signals, &mut names);
        let mut sys = System {
            name: raw
                .name
                .map(|n| n.into_inner())
                .unwrap_or_else(|| super::lookup::stem(&src.name)),
            start: timing.start,
            stop: timing.stop,
            step: timing.step,
            n_steps: timing.n_steps,
            short_last: timing.short_last,
            plain_names: false,
            components,
            signals,
            connections: Vec::new(),
            record: Vec::new(),
            report: None,
            schedule: Schedule::default(),
        };
        let ok: Vec<bool> = extra.iter().map(|e| e.ok).collect();
        self.steps_the_fmus_take(&sys, &timing, &extra);
        self.parameters(&mut sys, &mut extra, ov);
        self.connections(src, &mut sys, &ok, &raw.connections);
        self.record(&mut sys, &ok, raw.record.as_deref());
        if let Some(r) = raw.report {
            self.report(&mut sys, &ok, r.into_inner());
        }
        self.type_recorded_signals(&mut sys);
        // Exchange order; algebraic loops.
        if self.problems.is_empty() {
            match schedule::build(&sys) {
                Ok(s) => sys.schedule = s,
                Err(e) => self.err(sys.connections[e.connection].loc.clone(), e.message),
            }
        }
        self.problems.is_empty().then_some(sys)
    }

    fn timing(&mut self, raw: &RawSystem, ov: &Overrides) -> Timing {
        let start = raw.start.as_ref().map_or(0.0, |s| *s.get_ref());
        let start_loc = raw.start.as_ref().map_or(Loc::Whole, span);
        if !start.is_finite() {
            self.err(start_loc, format!("start = {start} is not finite"));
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
        let mut t = Timing {
            start,
            stop,
            step,
            n_steps: 0,
            short_last: None,
            step_loc: step_loc.clone(),
        };
        if !(step.is_finite() && step > 0.0) {
            if !step.is_nan() || raw.step.is_some() || ov.step.is_some() {
                self.err(step_loc, format!("step = {step} must be finite and > 0"));
            }
        } else if !(stop.is_finite() && stop > start) {
            if !stop.is_nan() || raw.stop.is_some() || ov.stop.is_some() {
                self.err(
                    stop_loc,
                    format!("stop = {stop} must be finite and after start = {start}"),
                );
            }
        } else if let Some(n) = whole_multiple(stop - start, step) {
            t.n_steps = n;
        } else {
            // Full steps, then a shorter one that ends at the stop time.
            let full = ((stop - start) / step).floor() as usize;
            let last = stop - (start + full as f64 * step);
            t.n_steps = full + 1;
            t.short_last = Some(last);
        }
        t
    }

    fn components(
        &mut self,
        src: &Source<'_>,
        raw: Vec<Spanned<super::raw::RawComponent>>,
        names: &mut HashMap<String, Loc>,
        load: &dyn Loader,
    ) -> (Vec<Component>, Vec<CompExtra>) {
        let mut components = Vec::new();
        let mut extra = Vec::new();
        for c in raw {
            let c = c.into_inner();
            let name = c.name.get_ref().clone();
            self.check_name(&name, span(&c.name), names);
            let path = src.base_dir.join(c.fmu.get_ref());
            let info = if path.exists() {
                match load.load(&path, c.isolate) {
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
                    " (build it with `cargo run --release -- package`)"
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
            let mut preload = Vec::new();
            for p in &c.preload {
                let path = src.base_dir.join(p.get_ref());
                if path.is_file() {
                    preload.push(path);
                } else {
                    self.err(
                        span(p),
                        format!(
                            "component \"{name}\": preload library {} not found",
                            path.display()
                        ),
                    );
                }
            }
            extra.push(CompExtra {
                ok: info.is_some(),
                check_step: c.check_step,
                params: c.parameters,
            });
            components.push(Component {
                name,
                fmu: path,
                info: info.unwrap_or_else(super::lookup::empty_info),
                parameters: Vec::new(),
                preload,
                isolate: c.isolate,
            });
        }
        (components, extra)
    }

    fn signals(
        &mut self,
        src: &Source<'_>,
        raw: Vec<Spanned<super::raw::RawSignal>>,
        names: &mut HashMap<String, Loc>,
    ) -> Vec<Signal> {
        let mut signals = Vec::new();
        for s in raw {
            let s = s.into_inner();
            let name = s.name.get_ref().clone();
            self.check_name(&name, span(&s.name), names);
            let path = src.base_dir.join(s.file.get_ref());
            let table = match SignalTable::load(&path) {
                Ok(t) => t,
                Err(e) => {
                    self.err(span(&s.file), format!("signal \"{name}\": {e:#}"));
                    SignalTable {
                        columns: Vec::new(),
                        times: vec![0.0],
                        cells: Vec::new(),
                        lines: Vec::new(),
                    }
                }
            };
            let interpolation = match s.interpolation.as_ref().map(|i| (i.get_ref().as_str(), i)) {
                None | Some(("hold", _)) => Interpolation::Hold,
                Some(("linear", _)) => Interpolation::Linear,
                Some((other, i)) => {
                    self.err(
                        span(i),
                        format!("interpolation = \"{other}\": expected \"hold\" or \"linear\""),
                    );
                    Interpolation::Hold
                }
            };
            let n = table.columns.len();
            signals.push(Signal {
                name,
                file: path,
                table,
                interpolation,
                data: vec![None; n],
            });
        }
        signals
    }

    /// Step sizes the FMUs can take.
    fn steps_the_fmus_take(&mut self, sys: &System, t: &Timing, extra: &[CompExtra]) {
        if t.n_steps == 0 {
            return;
        }
        for (c, e) in sys.components.iter().zip(extra) {
            if !e.ok {
                continue;
            }
            if let Some(last) = t.short_last
                && !c.info.can_handle_variable_step
            {
                self.err(
                    t.step_loc.clone(),
                    format!(
                        "stop − start = {} s is not a whole number of steps of {} s, and {} cannot take the shorter last step of {last} s: it declares canHandleVariableCommunicationStepSize=\"false\"; choose a stop time start + k·step",
                        t.stop - t.start,
                        t.step,
                        c.name
                    ),
                );
            }
            if !e.check_step || c.info.can_handle_variable_step {
                continue;
            }
            if let Some(h) = c.info.default_step
                && h > 0.0
                && whole_multiple(t.step, h).is_none()
            {
                self.err(
                    t.step_loc.clone(),
                    format!(
                        "{} cannot take the communication step {} s: it declares canHandleVariableCommunicationStepSize=\"false\" and DefaultExperiment stepSize=\"{h}\"; use a whole multiple of {h} s (or set `check_step = false` on the component if its step is a parameter)",
                        c.name, t.step
                    ),
                );
            }
        }
    }

    /// Parameters (file, then --set on top).
    fn parameters(&mut self, sys: &mut System, extra: &mut [CompExtra], ov: &Overrides) {
        let mut params: Vec<BTreeMap<String, (Value, Loc)>> =
            vec![BTreeMap::new(); sys.components.len()];
        for (i, e) in extra.iter_mut().enumerate() {
            if !e.ok {
                continue;
            }
            for (k, val) in std::mem::take(&mut e.params) {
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
                    format!(
                        "no component named \"{cname}\" ({})",
                        super::lookup::comp_names(sys)
                    ),
                );
                continue;
            };
            if !extra[ci].ok {
                continue;
            }
            let value = parse_value(rhs.trim());
            if let Some(v) = self.param(&sys.components[ci], var, &value, loc.clone(), loc.clone())
            {
                params[ci].insert(var.to_owned(), (v, loc));
            }
        }
        for (c, ps) in sys.components.iter_mut().zip(params) {
            c.parameters = ps
                .into_iter()
                .filter_map(|(k, (v, _))| c.info.position(&k).map(|p| (p, v)))
                .collect();
        }
    }

    fn connections(
        &mut self,
        src: &Source<'_>,
        sys: &mut System,
        ok: &[bool],
        raw: &[Spanned<String>],
    ) {
        let mut driven: HashMap<(usize, usize), (Node, Loc)> = HashMap::new();
        for c in raw {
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
            let from = self.source(sys, ok, a, loc.clone());
            let to = self.destination(sys, ok, b, loc.clone());
            let (Some(from), Some((tc, tv))) = (from, to) else {
                continue;
            };
            let tt = sys.components[tc].info.variables[tv].ty;
            if let Node::Signal { sig, col } = from
                && !self.type_signal(sys, sig, col, tt, &loc)
            {
                continue;
            }
            let ft = sys.node_type(from);
            // Enumerations travel as Integers (fmi2GetInteger/fmi2SetInteger).
            if ft.access() != tt.access() {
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
            if let Some((prev, ploc)) = driven.get(&(tc, tv)) {
                let where_ = match ploc {
                    Loc::File(r) => format!("line {}", super::line_col(src.text, r.start).0),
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
    }

    /// Give signal column `col` the type `ty` (converting its cells); false (with a
    /// problem) if it cannot be converted or already has another type.
    fn type_signal(
        &mut self,
        sys: &mut System,
        sig: usize,
        col: usize,
        ty: VarType,
        loc: &Loc,
    ) -> bool {
        let access = ty.access();
        let s = &mut sys.signals[sig];
        if s.data[col].is_some() {
            let have = s.column_type(col);
            if have != access {
                self.err(
                    loc.clone(),
                    format!(
                        "signal column {}.{} already drives a {have} and cannot also drive a {ty}",
                        s.name, s.table.columns[col]
                    ),
                );
                return false;
            }
            return true;
        }
        match s.table.convert(col, access) {
            Ok(v) => {
                s.data[col] = Some(v);
                true
            }
            Err(e) => {
                self.err(loc.clone(), format!("signal \"{}\": {e:#}", s.name));
                false
            }
        }
    }

    /// Recorded signal columns that drive nothing are Real.
    fn type_recorded_signals(&mut self, sys: &mut System) {
        let recorded: Vec<(usize, usize)> = sys
            .record
            .iter()
            .filter_map(|n| match *n {
                Node::Signal { sig, col } => Some((sig, col)),
                Node::Fmu { .. } => None,
            })
            .collect();
        for (sig, col) in recorded {
            if sys.signals[sig].data[col].is_none() {
                self.type_signal(sys, sig, col, VarType::Real, &Loc::Whole);
            }
        }
    }

    fn record(&mut self, sys: &mut System, ok: &[bool], raw: Option<&[Spanned<String>]>) {
        match raw {
            Some(list) => {
                for r in list {
                    if let Some(n) = self.any_node(sys, ok, r.get_ref(), span(r)) {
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
    }

    fn report(&mut self, sys: &mut System, ok: &[bool], r: RawReport) {
        let mut report = Report {
            tracking: Vec::new(),
            controls: Vec::new(),
            period: Period::Seconds(20.0),
            plot_all: false,
        };
        for t in &r.tracking {
            let t = t.get_ref();
            let o = self.real_node(sys, ok, &t.output);
            let rf = self.real_node(sys, ok, &t.reference);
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
            if let Some(n) = self.real_node(sys, ok, c) {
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
                if let Some(n) = self.any_node(sys, ok, name, loc.clone()) {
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
}

/// A value typed on the command line: a TOML value (1e4, 3, true, "text"); a bare word
/// is a string.
pub(super) fn parse_value(rhs: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {rhs}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(rhs.to_owned()))
}
