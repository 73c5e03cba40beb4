//! `prc-fmu` (what `cargo run --release` runs): packages the ArmPlant and PrcController
//! FMUs and runs the default demo; also the study, the design analysis, and `run`/`info`
//! of the general master with this project's default system.

// No FFI: FMUs are run through cosim, which calls fmi2_host's safe API.
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};

use cosim::cli::{self, DefaultSystem, RunArgs};
use cosim::{info, logging};
use prc_fmu::{demo, package};

#[derive(Parser)]
#[command(
    name = "prc-fmu",
    version,
    about = "prc-fmu: package the FMUs, generate them for your own plant, run the demo, the study and the design analysis",
    long_about = "prc-fmu: the predictive repetitive controller and the two-joint arm as FMI 2.0 co-simulation FMUs.\n\nWithout a command: package both FMUs into target/fmu/, run the default system (arm + controller, 3 periods), write results/demo.csv and results/demo.png and print the last-period tracking errors."
)]
struct Cli {
    /// More output: -v FMU event messages and timings, -vv debug, -vvv trace.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Option<Command>,
}

// Parsed once per process: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Build the FMU crates and write target/fmu/<modelIdentifier>.fmu.
    Package {
        /// Output directory.
        #[arg(long, default_value = "target/fmu")]
        out: PathBuf,
        /// Also package the test FMUs (FaultInjector).
        #[arg(long)]
        test_fixtures: bool,
    },
    /// Run a system file or one FMU (default: the embedded arm + controller system).
    Run(RunArgs),
    /// Show an FMU's variables and capabilities.
    Info {
        /// The .fmu file.
        fmu: PathBuf,
    },
    /// Design analysis of a PrcController parameter set on the arm (no FMUs): eigenvalues,
    /// S and T, margins, noise amplification.
    Analyze(prc_fmu::cli::AnalyzeArgs),
    /// Regenerate the study: paper reproduction, robust mode, harmonics, Laguerre, constraints, baselines.
    Study(prc_fmu::cli::StudyArgs),
    /// The controller and plant FMUs and the closed-loop SSP for your own plant model.
    Generate(prc_fmu::generate::GenerateArgs),
    /// Parameter sweep / Monte-Carlo study of a system on all cores (docs/sweeps.md).
    Sweep(prc_fmu::sweep::SweepArgs),
}

fn default_system(root: &Path) -> DefaultSystem<'static> {
    DefaultSystem {
        text: demo::DEFAULT_SYSTEM,
        name: "systems/arm_prc.toml (embedded default)",
        base_dir: demo::base_dir(root),
        out: root.join("results").join("demo"),
    }
}

fn main() -> ExitCode {
    let args = Cli::parse();
    logging::init(args.verbose);
    let root = package::workspace_root();
    let result = match args.command {
        Some(Command::Package { out, test_fixtures }) => cmd_package(&root, &out, test_fixtures),
        Some(Command::Info { fmu }) => info::describe(&fmu).map(|s| {
            print!("{s}");
            ExitCode::SUCCESS
        }),
        Some(Command::Analyze(a)) => prc_fmu::cli::analyze(&root, a),
        Some(Command::Study(a)) => prc_fmu::cli::study(&root, a),
        Some(Command::Sweep(a)) => prc_fmu::sweep::command(a),
        Some(Command::Generate(a)) => prc_fmu::generate::generate(&root, &a).map(|files| {
            for f in files {
                println!("wrote {}", f.display());
            }
            ExitCode::SUCCESS
        }),
        Some(Command::Run(r)) => {
            let d = default_system(&root);
            // `run` without a file is the demo; its output name is results/demo.
            let d = DefaultSystem {
                out: PathBuf::from("results").join("demo"),
                ..d
            };
            cli::run(r, args.verbose, Some(d))
        }
        None => cmd_package(&root, Path::new("target/fmu"), false).and_then(|_| {
            cli::run(
                RunArgs::default(),
                args.verbose,
                Some(default_system(&root)),
            )
        }),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn cmd_package(root: &Path, out: &Path, fixtures: bool) -> Result<ExitCode> {
    let out = root.join(out);
    for fmu in package::package_all(root, &out)? {
        println!("wrote {}", fmu.display());
    }
    if fixtures {
        for fmu in package::package(package::FIXTURES, root, &out)? {
            println!("wrote {}", fmu.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
