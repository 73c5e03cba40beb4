//! A run of one FMU without a system file (`cosim run MODEL.fmu`, in the spirit of
//! fmusim): inputs from a CSV file whose columns are named after the FMU's inputs (or
//! tunable parameters), start values from the command line, timing from the options or
//! the FMU's DefaultExperiment, every output recorded under its plain name.

use std::path::{Path, PathBuf};

use super::{Loc, Overrides, Problem, Source, System, SystemError, load};
use crate::model::Loader;
use crate::signal::{Interpolation, SignalTable};

/// What `cosim run MODEL.fmu` was asked.
#[derive(Clone, Debug, Default)]
pub struct SingleFmu {
    /// The `.fmu` file (or unpacked folder).
    pub fmu: PathBuf,
    /// `--input-file`.
    pub input_file: Option<PathBuf>,
    /// `--start-time` (default: DefaultExperiment, else 0).
    pub start: Option<f64>,
    /// `--stop-time` (default: DefaultExperiment, else 1 s).
    pub stop: Option<f64>,
    /// `--step` (default: DefaultExperiment stepSize, else (stop − start)/500).
    pub step: Option<f64>,
    /// `--start-value NAME=VALUE`.
    pub start_values: Vec<String>,
    /// `--interpolation`.
    pub interpolation: Interpolation,
    /// `--preload`.
    pub preload: Vec<PathBuf>,
    /// `--isolate`: run the FMU in a worker process.
    pub isolate: bool,
}

/// The name of the one component (not shown in the CSV, which uses plain names).
const COMPONENT: &str = "fmu";

/// The system of a run of one FMU.
pub fn single_fmu(req: &SingleFmu, load_info: &dyn Loader) -> Result<System, SystemError> {
    let name = req.fmu.display().to_string();
    let fail = |message: String| SystemError {
        file: name.clone(),
        problems: vec![super::errors::render(
            &name,
            "",
            &Problem {
                loc: Loc::Whole,
                message,
            },
        )],
    };
    let info = load_info
        .load(&req.fmu, req.isolate)
        .map_err(|e| fail(format!("{e:#}")))?;
    let start = req.start.or(info.default_start).unwrap_or(0.0);
    let stop = req.stop.or(info.default_stop).unwrap_or(start + 1.0);
    let step = req
        .step
        .or(info.default_step)
        .unwrap_or((stop - start) / 500.0);

    let mut doc = toml::Table::new();
    let stem = req
        .fmu
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "fmu".into());
    doc.insert("name".into(), stem.into());
    doc.insert("start".into(), start.into());
    doc.insert("stop".into(), stop.into());
    doc.insert("step".into(), step.into());
    let mut comp = toml::Table::new();
    comp.insert("name".into(), COMPONENT.into());
    comp.insert("fmu".into(), abs(&req.fmu).display().to_string().into());
    comp.insert(
        "preload".into(),
        toml::Value::Array(
            req.preload
                .iter()
                .map(|p| abs(p).display().to_string().into())
                .collect(),
        ),
    );
    comp.insert("isolate".into(), req.isolate.into());
    doc.insert(
        "components".into(),
        toml::Value::Array(vec![toml::Value::Table(comp)]),
    );
    if let Some(input) = &req.input_file {
        let table = SignalTable::load(input).map_err(|e| fail(format!("{e:#}")))?;
        let mut sig = toml::Table::new();
        sig.insert("name".into(), "input".into());
        sig.insert("file".into(), abs(input).display().to_string().into());
        sig.insert(
            "interpolation".into(),
            match req.interpolation {
                Interpolation::Hold => "hold",
                Interpolation::Linear => "linear",
            }
            .into(),
        );
        doc.insert(
            "signals".into(),
            toml::Value::Array(vec![toml::Value::Table(sig)]),
        );
        doc.insert(
            "connections".into(),
            toml::Value::Array(
                table
                    .columns
                    .iter()
                    .map(|c| format!("input.{c} -> {COMPONENT}.{c}").into())
                    .collect(),
            ),
        );
    }
    let text = toml::to_string(&doc).map_err(|e| fail(format!("{e}")))?;
    let overrides = Overrides {
        stop: None,
        step: None,
        set: req
            .start_values
            .iter()
            .map(|s| format!("{COMPONENT}.{s}"))
            .collect(),
    };
    let src = Source {
        name: format!("{name} (run without a system file)"),
        text: &text,
        base_dir: PathBuf::from("."),
    };
    let mut sys = load(&src, &overrides, load_info)?;
    sys.plain_names = true;
    Ok(sys)
}

fn abs(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}
