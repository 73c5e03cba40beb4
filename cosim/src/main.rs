//! `cosim`: packages the prc-fmu FMUs and runs co-simulations of FMI 2.0 FMUs.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};

use cosim::master::{self, RunOptions};
use cosim::model::ModelInfo;
use cosim::system::{self, Overrides, Source};
use cosim::{cli_extra, info, logging, output, package, plot, report};

#[derive(Parser)]
#[command(
    name = "cosim",
    version,
    about = "FMI 2.0 co-simulation master of prc-fmu",
    long_about = "FMI 2.0 co-simulation master of prc-fmu.\n\nWithout a command: package both FMUs into target/fmu/, run the default system (arm + controller, 3 periods), write results/demo.csv and results/demo.png and print the last-period tracking errors."
)]
struct Cli {
    /// More output: -v FMU event messages and timings, -vv debug, -vvv trace.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Clone, Copy, ValueEnum)]
enum PlotWindow {
    /// The last period (the window of the error table).
    LastPeriod,
    /// The whole run.
    All,
    /// No plot.
    None,
}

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
    /// Run a system description (default: the embedded arm + controller system).
    Run {
        /// System description (TOML); FMU and signal paths are relative to its directory.
        system: Option<PathBuf>,
        /// Stop time [s] (overrides the file's `stop`).
        #[arg(long, value_name = "T")]
        stop_time: Option<f64>,
        /// Communication step [s] (overrides the file's `step`).
        #[arg(long, value_name = "H")]
        step: Option<f64>,
        /// Set a parameter: Component.variable=value (repeatable).
        #[arg(long = "set", value_name = "C.VAR=VALUE")]
        set: Vec<String>,
        /// Output name: writes NAME.csv and NAME.png [default: results/<system name>].
        #[arg(long, value_name = "results/NAME")]
        out: Option<PathBuf>,
        /// What the PNG shows [default: the system's `[report] plot`, else last-period].
        #[arg(long, value_enum)]
        plot: Option<PlotWindow>,
        /// Turn on the FMUs' debug logging (loggingOn = true; shown with -v).
        #[arg(long)]
        fmu_logging: bool,
    },
    /// Show an FMU's variables and capabilities.
    Info {
        /// The .fmu file.
        fmu: PathBuf,
    },
    /// Design analysis of a PrcController parameter set on the arm (no FMUs): eigenvalues,
    /// S and T, margins, noise amplification.
    Analyze(cli_extra::AnalyzeArgs),
    /// Regenerate the study: paper reproduction, robust mode, harmonics, Laguerre.
    Study(cli_extra::StudyArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    logging::init(cli.verbose);
    let root = package::workspace_root();
    let result = match cli.command {
        Some(Command::Package { out, test_fixtures }) => cmd_package(&root, &out, test_fixtures),
        Some(Command::Info { fmu }) => info::describe(&fmu).map(|s| {
            print!("{s}");
            ExitCode::SUCCESS
        }),
        Some(Command::Analyze(args)) => cli_extra::analyze(&root, args),
        Some(Command::Study(args)) => cli_extra::study(&root, args),
        Some(Command::Run {
            system,
            stop_time,
            step,
            set,
            out,
            plot,
            fmu_logging,
        }) => cmd_run(
            &root,
            system.as_deref(),
            Overrides {
                stop: stop_time,
                step,
                set,
            },
            out,
            plot,
            fmu_logging,
            cli.verbose,
        ),
        None => cmd_package(&root, Path::new("target/fmu"), false).and_then(|_| {
            cmd_run(
                &root,
                None,
                Overrides::default(),
                Some(root.join("results").join("demo")),
                None,
                false,
                cli.verbose,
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

#[allow(clippy::too_many_arguments)]
fn cmd_run(
    root: &Path,
    file: Option<&Path>,
    overrides: Overrides,
    out: Option<PathBuf>,
    plot_window: Option<PlotWindow>,
    fmu_logging: bool,
    verbose: u8,
) -> Result<ExitCode> {
    let t0 = Instant::now();
    let (text, name, base_dir) = match file {
        Some(f) => (
            std::fs::read_to_string(f).with_context(|| format!("cannot read {}", f.display()))?,
            f.display().to_string(),
            f.parent()
                .map(Path::to_path_buf)
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or_else(|| PathBuf::from(".")),
        ),
        None => (
            system::DEFAULT_SYSTEM.to_owned(),
            "cosim/systems/arm_prc.toml (embedded default)".to_owned(),
            // Where `cosim package` writes them (SPEC §1: target/fmu/).
            root.join("target").join("fmu"),
        ),
    };
    let src = Source {
        name,
        text: &text,
        base_dir,
    };
    let sys = match system::load(&src, &overrides, &|p| ModelInfo::from_fmu(p)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let comps: Vec<&str> = sys.components.iter().map(|c| c.name.as_str()).collect();
    println!(
        "running {}: {} — {} steps of {} s (t = {} s … {} s)",
        sys.name,
        comps.join(" + "),
        sys.n_steps,
        sys.step,
        sys.start,
        sys.stop
    );
    let outcome = master::run(
        &sys,
        &RunOptions {
            fmu_logging,
            progress: true,
        },
    )?;
    let rec = &outcome.recording;
    // The report period: resolved by the run, else 20 s (the paper's).
    let period = match (&sys.report, outcome.period) {
        (Some(_), Some(p)) => Some(p),
        (Some(_), None) => {
            if outcome.failure.is_none() {
                log::warn!("the report period is not a positive number; using 20 s");
            }
            Some(20.0)
        }
        (None, _) => None,
    };
    let out = out.unwrap_or_else(|| PathBuf::from("results").join(&sys.name));
    let out = match out.extension().and_then(|e| e.to_str()) {
        Some("csv" | "png") => out.with_extension(""),
        _ => out,
    };
    let csv = out.with_extension("csv");
    let t_csv = Instant::now();
    output::write_csv(rec, &csv)?;
    let csv_time = t_csv.elapsed();
    println!(
        "wrote {} ({} rows, {} columns)",
        csv.display(),
        rec.time.len(),
        rec.names.len() + 1
    );
    let plot_all = match plot_window {
        Some(PlotWindow::All) => Some(true),
        Some(PlotWindow::LastPeriod) => Some(false),
        Some(PlotWindow::None) => None,
        None => Some(sys.report.as_ref().is_some_and(|r| r.plot_all)),
    };
    if let Some(all) = plot_all
        && rec.time.len() >= 2
    {
        let png = out.with_extension("png");
        plot::write_png(&sys, rec, period, all, &png)?;
        println!("wrote {}", png.display());
    }
    if outcome.failure.is_none()
        && let Some(table) = report::error_table(&sys, rec, period.unwrap_or(20.0))
    {
        print!("\n{}", table.render());
    }
    if verbose > 0 {
        let t = outcome.timings;
        eprintln!(
            "[cosim] info: load {:.1} ms, initialization {:.1} ms, {} steps {:.1} ms, CSV {:.1} ms, total {:.1} ms",
            t.load.as_secs_f64() * 1e3,
            t.init.as_secs_f64() * 1e3,
            sys.n_steps,
            t.run.as_secs_f64() * 1e3,
            csv_time.as_secs_f64() * 1e3,
            t0.elapsed().as_secs_f64() * 1e3
        );
    }
    if let Some(f) = outcome.failure {
        eprintln!(
            "error: {f:#}\n(the {} rows recorded until then are in {})",
            rec.time.len(),
            csv.display()
        );
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}
