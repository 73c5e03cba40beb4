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
//! preload = []                   # libraries loaded (RTLD_GLOBAL) before the FMU
//! isolate = false                # true: run it in a worker process (crash-safe)
//!
//! [[signals]]                     # a CSV file as a component whose outputs are its columns
//! name = "drive"
//! file = "drive.csv"
//! interpolation = "hold"          # or "linear" (Real columns)
//! ```
//!
//! A connection ends at an input or at a tunable parameter (set between steps); a signal
//! column takes the type of what it drives. When stop − start is not a whole number of
//! steps, the last step is shorter and ends at the stop time (every FMU must declare
//! canHandleVariableCommunicationStepSize).
//!
//! Every problem is reported with the file, line and column of the offending text and
//! what is wrong; all problems of a file are reported at once.

use std::path::{Path, PathBuf};

use crate::model::{Loader, ModelInfo, VarType};
use crate::schedule::Schedule;
use crate::signal::{Interpolation, SignalTable, Values};

mod errors;
mod lookup;
mod raw;
mod single;
mod validate;

pub use errors::{Loc, Problem, SystemError, line_col, render};
pub use single::{SingleFmu, single_fmu};

/// A value for a variable, typed after the variable.
pub use fmi2_host::Value;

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
    /// Libraries to load with RTLD_GLOBAL before the FMU's binary.
    pub preload: Vec<PathBuf>,
    /// Run the FMU in a worker process (`isolate = true`): a crash of its code is an
    /// error of this component, the other components are terminated and the rows kept.
    pub isolate: bool,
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
    /// How Real columns are evaluated between rows.
    pub interpolation: Interpolation,
    /// Per column: the type it was converted to (from what it drives, Real if it only is
    /// recorded) and the converted values; `None` for unused columns.
    pub data: Vec<Option<Values>>,
}

impl Signal {
    /// How column `col` is evaluated: linear only with `interpolation = "linear"` and
    /// when the column drives nothing but continuous Reals (as fmpy does: tunable
    /// parameters and discrete inputs are held).
    pub fn interpolation_of(&self, col: usize, sys: &System, sig: usize) -> Interpolation {
        if self.interpolation == Interpolation::Hold {
            return Interpolation::Hold;
        }
        let all_continuous = sys
            .connections
            .iter()
            .filter(|c| c.from == (Node::Signal { sig, col }))
            .all(|c| {
                let v = &sys.components[c.to_comp].info.variables[c.to_var];
                v.ty == VarType::Real && v.variability == crate::model::Variability::Continuous
            });
        if all_continuous {
            Interpolation::Linear
        } else {
            Interpolation::Hold
        }
    }
    /// The type of column `col` (Real until it is typed).
    pub fn column_type(&self, col: usize) -> VarType {
        match &self.data[col] {
            Some(Values::Integer(_)) => VarType::Integer,
            Some(Values::Boolean(_)) => VarType::Boolean,
            Some(Values::String(_)) => VarType::String,
            Some(Values::Real(_)) | None => VarType::Real,
        }
    }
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
    /// Number of steps, the shorter last one included.
    pub n_steps: usize,
    /// The last step's length when stop − start is not a whole number of steps.
    pub short_last: Option<f64>,
    /// Name recorded columns `variable` instead of `Component.variable` (a run of one
    /// FMU without a system file).
    pub plain_names: bool,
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
    /// Communication point `k` (0 ≤ k ≤ n_steps): start + k·h computed, not accumulated;
    /// the last one is the stop time exactly.
    #[inline]
    pub fn time(&self, k: usize) -> f64 {
        if k >= self.n_steps {
            self.stop
        } else {
            self.start + k as f64 * self.step
        }
    }

    /// The length of step `k` (from `time(k)`): `step`, or the shorter last step.
    #[inline]
    pub fn step_len(&self, k: usize) -> f64 {
        match self.short_last {
            Some(h) if k + 1 == self.n_steps => h,
            _ => self.step,
        }
    }

    /// `Component.variable` of a node.
    pub fn node_name(&self, n: Node) -> String {
        match n {
            Node::Fmu { comp, var } if self.plain_names => {
                self.components[comp].info.variables[var].name.clone()
            }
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

    /// The FMI type of a node (a signal column has the type of what it drives).
    pub fn node_type(&self, n: Node) -> VarType {
        match n {
            Node::Fmu { comp, var } => self.components[comp].info.variables[var].ty,
            Node::Signal { sig, col } => self.signals[sig].column_type(col),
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

/// Largest system file accepted, in bytes (16 MiB; real ones are a few KiB). Larger
/// texts are refused before the TOML parser sees them, and [`read_file`] reads no more.
pub const MAX_FILE_SIZE: usize = 16 << 20;

/// Read a system file, refusing one larger than [`MAX_FILE_SIZE`] without reading it all.
pub fn read_file(path: &Path) -> anyhow::Result<String> {
    use std::io::Read;
    let f = std::fs::File::open(path)?;
    let mut text = String::new();
    f.take(MAX_FILE_SIZE as u64 + 1).read_to_string(&mut text)?;
    if text.len() > MAX_FILE_SIZE {
        anyhow::bail!(
            "larger than {} MiB, the limit for system files",
            MAX_FILE_SIZE >> 20
        );
    }
    Ok(text)
}

/// Parse and validate a system description. `load` reads an FMU's model description
/// (normally [`ModelInfo::from_fmu`]; see [`Loader`]). Texts over [`MAX_FILE_SIZE`] are refused; the
/// TOML parser bounds nesting (deep arrays, inline tables and dotted keys are errors).
pub fn load(
    src: &Source<'_>,
    overrides: &Overrides,
    load: &dyn Loader,
) -> Result<System, SystemError> {
    validate_source(src, overrides, load).map_err(|problems| SystemError {
        file: src.name.clone(),
        problems: problems
            .iter()
            .map(|p| errors::render(&src.name, src.text, p))
            .collect(),
    })
}

/// [`load`] with the problems located in `src.text`, not yet rendered (the SSP reader
/// maps them back to the SSD's lines).
pub(crate) fn validate_source(
    src: &Source<'_>,
    overrides: &Overrides,
    load: &dyn Loader,
) -> Result<System, Vec<Problem>> {
    if src.text.len() > MAX_FILE_SIZE {
        return Err(vec![Problem {
            loc: Loc::Whole,
            message: format!(
                "the file has {} bytes; system files are limited to {} MiB",
                src.text.len(),
                MAX_FILE_SIZE >> 20
            ),
        }]);
    }
    let raw: raw::RawSystem = toml::from_str(src.text).map_err(|e| {
        let loc = e.span().map_or(Loc::Whole, Loc::File);
        vec![Problem {
            loc,
            message: e.message().trim().to_owned(),
        }]
    })?;
    let mut v = validate::Validator::default();
    let sys = v.system(src, raw, overrides, load);
    if v.problems.is_empty()
        && let Some(sys) = sys
    {
        Ok(sys)
    } else {
        Err(v.problems)
    }
}
