//! Options and entry points of `prc-fmu analyze` and `prc-fmu study` (kept out of `main.rs`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

use crate::{analyze, package, study};

/// `prc-fmu analyze` options.
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// A PrcController or ArmPlant parameter: [PrcController.]name=value or
    /// ArmPlant.gain1=..., ArmPlant.dead_time=... (repeatable; defaults are Table 1).
    #[arg(long = "set", value_name = "[C.]VAR=VALUE")]
    pub set: Vec<String>,
    /// The true plant: gain=G (both inputs), gain1=, gain2=, dead_time=T [s], noise_std=S.
    #[arg(long, value_name = "gain=..,dead_time=..")]
    pub plant: Option<String>,
    /// Design model file (TOML, default the arm of paper eq. 23).
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// Output directory for sigma.csv, sigma.png and poles.png.
    #[arg(long, default_value = "results/analyze")]
    pub out: PathBuf,
    /// Skip the margin scan (faster).
    #[arg(long)]
    pub no_margins: bool,
}

/// `prc-fmu study` options.
#[derive(Args, Debug)]
pub struct StudyArgs {
    /// What to run.
    #[arg(value_enum, default_value = "all")]
    pub part: study::Part,
    /// Directory of the figures, study.md and the table CSVs.
    #[arg(long, default_value = "results/study")]
    pub out: PathBuf,
    /// Markdown file whose <!-- study:NAME --> regions are refreshed (e.g. docs/REPORT.md).
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Also write the CSV of every co-simulation run (into OUT/runs/).
    #[arg(long)]
    pub csv: bool,
    /// Do not build and package the FMUs first (use those in target/fmu/).
    #[arg(long)]
    pub no_package: bool,
}

/// `prc-fmu analyze`.
pub fn analyze(root: &Path, a: AnalyzeArgs) -> Result<ExitCode> {
    let setup = analyze::Setup::from_args(&a.set, a.plant.as_deref(), a.model.as_deref())?;
    let res = analyze::analyze(
        &setup,
        &analyze::AnalyzeOptions {
            margins: !a.no_margins,
            ..analyze::AnalyzeOptions::default()
        },
    )?;
    print!("{}", analyze::render(&res));
    let out = root.join(&a.out);
    for p in analyze::write_outputs(&res, &out)? {
        println!("wrote {}", p.display());
    }
    let fmu = setup.fmu_settings();
    if !fmu.is_empty() {
        println!(
            "\nthe same loop through the FMUs: cosim run systems/paper.toml{}",
            fmu.iter()
                .map(|s| format!(" --set {s}"))
                .collect::<String>()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `prc-fmu study`.
pub fn study(root: &Path, a: StudyArgs) -> Result<ExitCode> {
    if !a.no_package {
        for fmu in package::package_all(root, &root.join("target").join("fmu"))? {
            println!("wrote {}", fmu.display());
        }
    }
    study::run(
        root,
        a.part,
        study::Options {
            out: root.join(&a.out),
            report: a.report.map(|r| root.join(r)),
            csv: a.csv,
        },
    )?;
    Ok(ExitCode::SUCCESS)
}
