//! The sweep file (TOML): a base system, a full grid of parameter values and/or
//! Monte-Carlo draws, and options of the metrics and the plot. Validated against the base
//! system's components and variables; every problem is reported at once with file, line,
//! column and the offending text, like cosim's system files.
//!
//! ```toml
//! system = "arm_prc.toml"          # base system, relative to this file
//! stop = 60.0                      # optional: overrides the system's stop time
//! timeout_s = 120                  # optional: per-run wall-time limit (see docs/sweeps.md)
//! [set]                            # optional: fixed values for every run
//! "ArmPlant.noise_std" = 0.1
//! [axes]                           # full grid, first axis outermost
//! "PrcController.rob" = [1e3, 1e4, 1e5]
//! "ArmPlant.noise_seed" = { from = 1, to = 10 }          # step 1, inclusive
//! "ArmPlant.gain2" = { from = 0.9, to = 1.1, num = 5 }   # or step = 0.05; log = true
//! [monte_carlo]                    # crossed with the grid (innermost)
//! runs = 100
//! seed = 7
//! "ArmPlant.gain1" = { uniform = [0.9, 1.1] }
//! "ArmPlant.dead_time" = { log_uniform = [1e-4, 1e-2] }
//! "ArmPlant.noise_std" = { normal = [0.1, 0.01] }
//! [divergence]                     # optional
//! growth = 2.0                     # last-period RMS > growth × the smallest earlier one
//! floor = 1e-6                     # ... and above this
//! [plot]                           # optional
//! x = "PrcController.rob"          # default: the first axis
//! series = "ArmPlant.noise_seed"   # default: the second axis ("" for none)
//! metric = "rms_last"              # or "max_last"
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Result;
use cosim::model::{ModelInfo, VarType};
use cosim::system::{self, Loc, Overrides, Problem, Source, System, SystemError, Value, line_col};
use serde::Deserialize;
use toml::Spanned;

/// A swept parameter: `Component.parameter` of the base system.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// `Component.parameter`, the column name.
    pub name: String,
    /// Component index in the base system.
    pub comp: usize,
    /// Variable position in the component's `ModelInfo::variables`.
    pub var: usize,
    /// Its FMI type.
    pub ty: VarType,
}

/// One axis of the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The parameter.
    pub param: Param,
    /// Its values, typed after the parameter.
    pub values: Vec<Value>,
}

/// A Monte-Carlo distribution (Integer parameters: see [`crate::sweep::expand::draw`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distribution {
    /// Uniform on [a, b].
    Uniform(f64, f64),
    /// Normal with mean and standard deviation.
    Normal(f64, f64),
    /// exp of a uniform on [ln a, ln b] (0 < a ≤ b).
    LogUniform(f64, f64),
}

/// A parameter drawn at random.
#[derive(Clone, Debug, PartialEq)]
pub struct Random {
    /// The parameter.
    pub param: Param,
    /// Its distribution.
    pub dist: Distribution,
}

/// The Monte-Carlo part.
#[derive(Clone, Debug, PartialEq)]
pub struct MonteCarlo {
    /// Draws per grid point.
    pub runs: usize,
    /// Seed of the counter-based generator.
    pub seed: u64,
    /// Drawn parameters, in file order.
    pub params: Vec<Random>,
}

/// When a run counts as diverged (besides a non-finite error).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Divergence {
    /// The last full period's RMS exceeds `growth` × the smallest earlier full period's.
    pub growth: f64,
    /// ... and exceeds `floor` (in the outputs' unit).
    pub floor: f64,
}

impl Default for Divergence {
    fn default() -> Self {
        Self {
            growth: 2.0,
            floor: 1e-6,
        }
    }
}

/// What the summary PNG shows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlotSpec {
    /// The x parameter (default: the first axis, else the first random parameter).
    pub x: Option<String>,
    /// One line per value of this axis (default: the second axis; `""`: none).
    pub series: Option<String>,
    /// `rms_last` (default) or `max_last`.
    pub metric: String,
}

/// A validated sweep.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The sweep file.
    pub file: PathBuf,
    /// The sweep file's stem (default output folder `results/<stem>`).
    pub stem: String,
    /// The base system file.
    pub system_file: PathBuf,
    /// The base system, validated (with `stop` applied).
    pub base: System,
    /// Grid axes, first outermost.
    pub axes: Vec<Axis>,
    /// Monte-Carlo draws (innermost), if any.
    pub monte_carlo: Option<MonteCarlo>,
    /// Per-run wall-time limit, seconds.
    pub timeout_s: Option<f64>,
    /// Divergence criterion.
    pub divergence: Divergence,
    /// Summary plot.
    pub plot: PlotSpec,
}

/// Most runs a sweep may have.
pub const MAX_RUNS: usize = 10_000_000;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    system: Spanned<String>,
    stop: Option<Spanned<f64>>,
    timeout_s: Option<Spanned<f64>>,
    #[serde(default)]
    set: BTreeMap<Spanned<String>, Spanned<toml::Value>>,
    #[serde(default)]
    axes: BTreeMap<Spanned<String>, Spanned<toml::Value>>,
    monte_carlo: Option<BTreeMap<Spanned<String>, Spanned<toml::Value>>>,
    divergence: Option<RawDivergence>,
    plot: Option<RawPlot>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDivergence {
    growth: Option<Spanned<f64>>,
    floor: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlot {
    x: Option<Spanned<String>>,
    series: Option<Spanned<String>>,
    metric: Option<Spanned<String>>,
}

/// Loads the base system of a sweep: the one place that reads a system file, so that
/// SSP files can be routed here once cosim reads them (by extension).
pub fn load_base_system(path: &Path, overrides: &Overrides) -> Result<System, SystemError> {
    let name = path.display().to_string();
    let whole = |message: String| SystemError {
        file: name.clone(),
        problems: vec![format!("  {name}: {message}")],
    };
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ssp"))
    {
        return Err(whole(
            "SSP base systems are not read yet: this cosim reads TOML system files".into(),
        ));
    }
    let text = std::fs::read_to_string(path).map_err(|e| whole(format!("cannot read: {e}")))?;
    let src = Source {
        name: name.clone(),
        text: &text,
        base_dir: path
            .parent()
            .map(Path::to_path_buf)
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or_else(|| PathBuf::from(".")),
    };
    system::load(&src, overrides, &|p| ModelInfo::from_fmu(p))
}

/// Renders a located problem like cosim does: `file:line:col: message`, the line, a caret.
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

/// x > 0 (false for NaN).
fn positive(x: f64) -> bool {
    x > 0.0
}

/// The names of the variables of `info` that can be given a value before initialization,
/// parameters first (for messages).
fn settable(info: &ModelInfo) -> String {
    let (mut params, mut inputs) = (Vec::new(), Vec::new());
    for v in info.variables.iter().filter(|v| v.settable()) {
        if v.causality == cosim::model::Causality::Parameter {
            params.push(v.name.as_str());
        } else {
            inputs.push(v.name.as_str());
        }
    }
    params.extend(inputs);
    params.join(", ")
}

fn loc<T>(s: &Spanned<T>) -> Loc {
    Loc::File(s.span())
}

/// Collects problems.
struct V {
    problems: Vec<Problem>,
}

impl V {
    fn err(&mut self, loc: Loc, message: impl Into<String>) {
        self.problems.push(Problem {
            loc,
            message: message.into(),
        });
    }

    /// `Component.parameter` of `sys`, settable before initialization.
    fn param(&mut self, sys: &System, key: &Spanned<String>) -> Option<Param> {
        let text = key.get_ref();
        let Some((cname, var)) = text.split_once('.') else {
            self.err(
                loc(key),
                format!("\"{text}\" is not of the form Component.parameter"),
            );
            return None;
        };
        let Some(comp) = sys.components.iter().position(|c| c.name == cname) else {
            let names: Vec<&str> = sys.components.iter().map(|c| c.name.as_str()).collect();
            self.err(
                loc(key),
                format!(
                    "no component named \"{cname}\" (components: {})",
                    names.join(", ")
                ),
            );
            return None;
        };
        let c = &sys.components[comp];
        let Some(pos) = c.info.position(var) else {
            self.err(
                loc(key),
                format!(
                    "{cname} has no variable \"{var}\" (settable: {})",
                    settable(&c.info)
                ),
            );
            return None;
        };
        let v = &c.info.variables[pos];
        if !v.settable() {
            self.err(
                loc(key),
                format!(
                    "{text} is a {} variable that cannot be given a value (settable: {})",
                    v.causality,
                    settable(&c.info)
                ),
            );
            return None;
        }
        Some(Param {
            name: text.clone(),
            comp,
            var: pos,
            ty: v.ty,
        })
    }

    /// A TOML value as a value of `p`.
    fn value(&mut self, p: &Param, v: &toml::Value, at: &Loc) -> Option<Value> {
        let out = match (p.ty, v) {
            (VarType::Real, toml::Value::Float(x)) if x.is_finite() => Some(Value::Real(*x)),
            (VarType::Real, toml::Value::Integer(x)) => Some(Value::Real(*x as f64)),
            (VarType::Integer | VarType::Enumeration, toml::Value::Integer(x)) => {
                i32::try_from(*x).ok().map(Value::Integer)
            }
            (VarType::Boolean, toml::Value::Boolean(b)) => Some(Value::Boolean(*b)),
            (VarType::String, toml::Value::String(s)) => Some(Value::String(s.clone())),
            _ => None,
        };
        if out.is_none() {
            self.err(
                at.clone(),
                format!("{} is {:?}: {v} is not such a value", p.name, p.ty),
            );
        }
        out
    }

    fn number(&mut self, t: &toml::Table, key: &str, at: &Loc) -> Option<f64> {
        match t.get(key)? {
            toml::Value::Float(x) if x.is_finite() => Some(*x),
            toml::Value::Integer(x) => Some(*x as f64),
            other => {
                self.err(at.clone(), format!("`{key}` must be a number, got {other}"));
                None
            }
        }
    }

    /// The values of one axis: a list, or a range table.
    fn axis(&mut self, p: &Param, v: &Spanned<toml::Value>) -> Option<Vec<Value>> {
        let at = loc(v);
        match v.get_ref() {
            toml::Value::Array(items) => {
                if items.is_empty() {
                    self.err(at, format!("{}: an axis needs at least one value", p.name));
                    return None;
                }
                let vals: Vec<Option<Value>> =
                    items.iter().map(|x| self.value(p, x, &at)).collect();
                vals.into_iter().collect()
            }
            toml::Value::Table(t) => {
                for k in t.keys() {
                    if !["from", "to", "step", "num", "log"].contains(&k.as_str()) {
                        self.err(
                            at.clone(),
                            format!("unknown key `{k}` in a range (from, to, step, num, log)"),
                        );
                        return None;
                    }
                }
                let (Some(a), Some(b)) = (self.number(t, "from", &at), self.number(t, "to", &at))
                else {
                    self.err(at, "a range needs `from` and `to`");
                    return None;
                };
                let log = matches!(t.get("log"), Some(toml::Value::Boolean(true)));
                let xs: Vec<f64> = if let Some(n) = t.get("num") {
                    let Some(n) = n.as_integer().filter(|n| (1..=1_000_000).contains(n)) else {
                        self.err(at, "`num` must be an integer from 1 to 1000000");
                        return None;
                    };
                    if log && (a <= 0.0 || b <= 0.0) {
                        self.err(at, "`log = true` needs from > 0 and to > 0");
                        return None;
                    }
                    let n = n as usize;
                    (0..n)
                        .map(|k| {
                            let f = if n == 1 {
                                0.0
                            } else {
                                k as f64 / (n - 1) as f64
                            };
                            if k + 1 == n && n > 1 {
                                b
                            } else if log {
                                (a.ln() + (b.ln() - a.ln()) * f).exp()
                            } else {
                                a + (b - a) * f
                            }
                        })
                        .collect()
                } else {
                    if log {
                        self.err(at, "`log = true` needs `num`");
                        return None;
                    }
                    let s = self.number(t, "step", &at).unwrap_or(1.0);
                    if !positive(s) || b < a {
                        self.err(at, "a range needs step > 0 and from <= to");
                        return None;
                    }
                    let n = ((b - a) / s * (1.0 + 1e-12) + 1e-9).floor() as usize + 1;
                    if n > 1_000_000 {
                        self.err(at, format!("the range has {n} values (at most 1000000)"));
                        return None;
                    }
                    (0..n).map(|k| a + k as f64 * s).collect()
                };
                let mut out = Vec::with_capacity(xs.len());
                for x in xs {
                    let tv = match p.ty {
                        VarType::Integer | VarType::Enumeration => {
                            if x.fract() != 0.0 {
                                self.err(
                                    at,
                                    format!("{} is an Integer: the range gives {x}", p.name),
                                );
                                return None;
                            }
                            toml::Value::Integer(x as i64)
                        }
                        _ => toml::Value::Float(x),
                    };
                    out.push(self.value(p, &tv, &at)?);
                }
                Some(out)
            }
            other => {
                self.err(
                    at,
                    format!(
                        "{}: an axis is a list of values or a range {{ from, to, step | num }}, got {other}",
                        p.name
                    ),
                );
                None
            }
        }
    }

    fn distribution(&mut self, p: &Param, v: &Spanned<toml::Value>) -> Option<Distribution> {
        let at = loc(v);
        let bad = "a distribution is { uniform = [a, b] }, { normal = [mean, std] } or { log_uniform = [a, b] }";
        let Some(t) = v.get_ref().as_table().filter(|t| t.len() == 1) else {
            self.err(at, format!("{}: {bad}", p.name));
            return None;
        };
        let (kind, args) = t.iter().next().expect("one entry");
        let nums: Option<Vec<f64>> = args.as_array().and_then(|a| {
            a.iter()
                .map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
                .collect()
        });
        let Some([a, b]) = nums
            .as_deref()
            .map(<[f64]>::to_vec)
            .as_deref()
            .and_then(|n| {
                <[f64; 2]>::try_from(n)
                    .ok()
                    .filter(|[a, b]| a.is_finite() && b.is_finite())
            })
        else {
            self.err(at, format!("{}: `{kind}` needs two finite numbers", p.name));
            return None;
        };
        if matches!(p.ty, VarType::Boolean | VarType::String) {
            self.err(at, format!("{} is {:?}: it cannot be drawn", p.name, p.ty));
            return None;
        }
        let d = match kind.as_str() {
            "uniform" if a <= b => Distribution::Uniform(a, b),
            "normal" if b >= 0.0 => Distribution::Normal(a, b),
            "log_uniform" if 0.0 < a && a <= b => Distribution::LogUniform(a, b),
            "uniform" | "log_uniform" => {
                self.err(
                    at,
                    format!("{}: `{kind}` needs 0 < a <= b (log) or a <= b", p.name),
                );
                return None;
            }
            "normal" => {
                self.err(at, format!("{}: `normal` needs std >= 0", p.name));
                return None;
            }
            _ => {
                self.err(
                    at,
                    format!("{}: unknown distribution `{kind}`; {bad}", p.name),
                );
                return None;
            }
        };
        Some(d)
    }
}

/// Reads and validates the sweep file `path` (loading the base system's FMU descriptions).
pub fn load(path: &Path) -> Result<Sweep, SystemError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SystemError {
        file: name.clone(),
        problems: vec![format!("  {name}: cannot read: {e}")],
    })?;
    parse(path, &text)
}

/// Validates the sweep text `text` of the file `path` (relative paths start at its folder).
pub fn parse(path: &Path, text: &str) -> Result<Sweep, SystemError> {
    let name = path.display().to_string();
    let fail = |problems: Vec<Problem>| SystemError {
        file: name.clone(),
        problems: problems.iter().map(|p| render(&name, text, p)).collect(),
    };
    let raw: Raw = toml::from_str(text).map_err(|e| {
        fail(vec![Problem {
            loc: e.span().map_or(Loc::Whole, Loc::File),
            message: e.message().trim().to_owned(),
        }])
    })?;
    let mut v = V {
        problems: Vec::new(),
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let system_file = dir.join(raw.system.get_ref());
    if let Some(s) = &raw.stop
        && !positive(*s.get_ref())
    {
        v.err(loc(s), "stop must be a positive number of seconds");
    }
    let timeout_s = raw.timeout_s.as_ref().map(|t| *t.get_ref());
    if let Some(t) = &raw.timeout_s
        && !positive(*t.get_ref())
    {
        v.err(loc(t), "timeout_s must be positive");
    }
    if !v.problems.is_empty() {
        return Err(fail(v.problems));
    }
    let ov = Overrides {
        stop: raw.stop.as_ref().map(|s| *s.get_ref()),
        ..Overrides::default()
    };
    if !system_file.is_file() {
        v.err(
            loc(&raw.system),
            format!("base system {} not found", system_file.display()),
        );
        return Err(fail(v.problems));
    }
    let mut base = load_base_system(&system_file, &ov)?;
    // Fixed settings of every run, on top of the base system's parameters.
    for (k, val) in &raw.set {
        if let Some(p) = v.param(&base, k)
            && let Some(x) = v.value(&p, val.get_ref(), &loc(val))
        {
            let params = &mut base.components[p.comp].parameters;
            match params.iter_mut().find(|(pos, _)| *pos == p.var) {
                Some(slot) => slot.1 = x,
                None => params.push((p.var, x)),
            }
        }
    }

    // Keys in file order.
    let mut axes_raw: Vec<_> = raw.axes.into_iter().collect();
    axes_raw.sort_by_key(|(k, _)| k.span().start);
    let mut axes = Vec::new();
    let mut seen: Vec<String> = Vec::new();
    for (k, val) in &axes_raw {
        if let Some(p) = v.param(&base, k)
            && let Some(values) = v.axis(&p, val)
        {
            seen.push(p.name.clone());
            axes.push(Axis { param: p, values });
        }
    }
    let mut monte_carlo = None;
    if let Some(mc) = raw.monte_carlo {
        let mut entries: Vec<_> = mc.into_iter().collect();
        entries.sort_by_key(|(k, _)| k.span().start);
        let (mut runs, mut seed, mut params) = (None, 0u64, Vec::new());
        for (k, val) in &entries {
            match k.get_ref().as_str() {
                "runs" => match val.get_ref().as_integer() {
                    Some(n) if (1..=MAX_RUNS as i64).contains(&n) => runs = Some(n as usize),
                    _ => v.err(
                        loc(val),
                        format!("runs must be an integer from 1 to {MAX_RUNS}"),
                    ),
                },
                "seed" => match val.get_ref().as_integer() {
                    Some(n) if n >= 0 => seed = n as u64,
                    _ => v.err(loc(val), "seed must be a non-negative integer"),
                },
                _ => {
                    if let Some(p) = v.param(&base, k) {
                        if seen.contains(&p.name) {
                            v.err(loc(k), format!("{} is already an axis of the grid", p.name));
                        } else if let Some(dist) = v.distribution(&p, val) {
                            params.push(Random { param: p, dist });
                        }
                    }
                }
            }
        }
        match runs {
            Some(runs) => {
                monte_carlo = Some(MonteCarlo { runs, seed, params });
            }
            None if v.problems.is_empty() => {
                v.err(Loc::Whole, "[monte_carlo] needs `runs`");
            }
            None => {}
        }
    }
    let mut divergence = Divergence::default();
    if let Some(d) = raw.divergence {
        if let Some(g) = d.growth {
            if *g.get_ref() > 1.0 {
                divergence.growth = *g.get_ref();
            } else {
                v.err(loc(&g), "growth must be > 1");
            }
        }
        if let Some(f) = d.floor {
            if *f.get_ref() >= 0.0 {
                divergence.floor = *f.get_ref();
            } else {
                v.err(loc(&f), "floor must be >= 0");
            }
        }
    }
    let swept: Vec<String> = axes
        .iter()
        .map(|a| a.param.name.clone())
        .chain(
            monte_carlo
                .iter()
                .flat_map(|m| m.params.iter().map(|r| r.param.name.clone())),
        )
        .collect();
    let mut plot = PlotSpec {
        metric: "rms_last".into(),
        ..PlotSpec::default()
    };
    if let Some(p) = raw.plot {
        for (field, val) in [("x", &p.x), ("series", &p.series)] {
            if let Some(s) = val {
                let ok =
                    swept.contains(s.get_ref()) || (field == "series" && s.get_ref().is_empty());
                if !ok {
                    v.err(
                        loc(s),
                        format!(
                            "plot {field} \"{}\" is not a swept parameter ({})",
                            s.get_ref(),
                            swept.join(", ")
                        ),
                    );
                }
            }
        }
        plot.x = p.x.map(|s| s.into_inner());
        plot.series = p.series.map(|s| s.into_inner());
        if let Some(m) = p.metric {
            if ["rms_last", "max_last"].contains(&m.get_ref().as_str()) {
                plot.metric = m.into_inner();
            } else {
                v.err(loc(&m), "metric must be \"rms_last\" or \"max_last\"");
            }
        }
    }
    let n: Option<usize> = axes
        .iter()
        .map(|a| a.values.len())
        .chain(monte_carlo.iter().map(|m| m.runs))
        .try_fold(1usize, |acc, n| acc.checked_mul(n));
    if n.is_none_or(|n| n > MAX_RUNS) {
        v.err(
            Loc::Whole,
            format!("the sweep has more than {MAX_RUNS} runs"),
        );
    }
    if !v.problems.is_empty() {
        return Err(fail(v.problems));
    }
    Ok(Sweep {
        file: path.to_path_buf(),
        stem: path
            .file_stem()
            .map_or_else(|| "sweep".into(), |s| s.to_string_lossy().into_owned()),
        system_file,
        base,
        axes,
        monte_carlo,
        timeout_s,
        divergence,
        plot,
    })
}
