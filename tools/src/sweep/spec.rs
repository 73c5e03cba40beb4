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
use cosim::system::{self, Loc, Overrides, Problem, Source, System, SystemError, Value, render};
use serde::Deserialize;
use toml::Spanned;

use super::validate::{V, loc, positive};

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
    /// The unpacked SSP of an `.ssp` base system, kept while the sweep's runs use it.
    pub ssp_folder: std::sync::Arc<Option<cosim::ssp::Extraction>>,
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

/// Loads the base system of a sweep: the one place that reads a system file — a TOML
/// system file, or an SSP (`.ssp` archive or `.ssd`, with the parameter sets it binds);
/// for an `.ssp` also the guard of its unpacked folder, to keep while runs use it.
pub fn load_base_system(
    path: &Path,
    overrides: &Overrides,
) -> Result<(System, Option<cosim::ssp::Extraction>), SystemError> {
    let name = path.display().to_string();
    let whole = |message: String| SystemError {
        file: name.clone(),
        problems: vec![format!("  {name}: {message}")],
    };
    if cosim::ssp::is_ssp(path) {
        let ssp = cosim::ssp::load(path, None, overrides, &ModelInfo::from_fmu)?;
        let (sys, guard) = ssp.into_parts();
        return Ok((sys, Some(guard)));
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
    system::load(&src, overrides, &ModelInfo::from_fmu).map(|s| (s, None))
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
    let (mut base, ssp_folder) = load_base_system(&system_file, &ov)?;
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
        ssp_folder: std::sync::Arc::new(ssp_folder),
    })
}
