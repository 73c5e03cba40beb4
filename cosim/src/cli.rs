//! The `run` command: a system file, or one FMU without a file (`cosim run MODEL.fmu`,
//! in the spirit of fmusim); writes the CSV (and, with a report or for a system file, the
//! PNG), prints the tracking-error table. Shared by `cosim` and the project's tooling.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};

use crate::master::{self, Keep, Meanwhile, RunOptions};
use crate::model::{Loader, ModelInfo};
use crate::signal::Interpolation;
use crate::system::{self, Overrides, SingleFmu, Source, System};
use crate::unpacking::Unpacking;
use crate::{plot, report, ssp};

/// What the PNG shows.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum PlotWindow {
    /// The last period (the window of the error table).
    LastPeriod,
    /// The whole run.
    All,
    /// No plot.
    None,
}

/// How `--input-file` columns are evaluated between rows.
#[derive(Clone, Copy, Debug, Default, ValueEnum)]
pub enum InterpolationArg {
    /// Sample and hold.
    #[default]
    Hold,
    /// Linear (continuous Real inputs; others hold).
    Linear,
}

/// Options of `run`.
#[derive(Args, Debug, Default)]
pub struct RunArgs {
    /// A system file (TOML; FMU and signal paths relative to its folder), an SSP system
    /// (.ssp, or .ssd in an unpacked folder), or one FMU (.fmu or an unpacked folder) to
    /// run without a system file.
    pub file: Option<PathBuf>,
    /// The parameter set of an SSP to use instead of the top-level system's bindings:
    /// the `name` of an .ssv in the package's resources/ (or its file stem).
    #[arg(long, value_name = "NAME")]
    pub parameter_set: Option<String>,
    /// Start time [s] (one FMU only; default: its DefaultExperiment, else 0).
    #[arg(long, value_name = "T0")]
    pub start_time: Option<f64>,
    /// Stop time [s] (overrides the file's `stop` / the DefaultExperiment).
    #[arg(long, value_name = "T")]
    pub stop_time: Option<f64>,
    /// Communication step [s] (overrides the file's `step` / the DefaultExperiment).
    #[arg(long, value_name = "H")]
    pub step: Option<f64>,
    /// Set a parameter of a system: Component.variable=value (repeatable).
    #[arg(long = "set", value_name = "C.VAR=VALUE")]
    pub set: Vec<String>,
    /// Start value of one FMU's variable: NAME=VALUE (repeatable; one FMU only).
    #[arg(long = "start-value", value_name = "NAME=VALUE")]
    pub start_value: Vec<String>,
    /// CSV of input values, columns named after the FMU's inputs or tunable parameters
    /// (one FMU only).
    #[arg(long, value_name = "CSV")]
    pub input_file: Option<PathBuf>,
    /// How the input file is evaluated between rows (one FMU only).
    #[arg(long, value_enum, default_value = "hold")]
    pub interpolation: InterpolationArg,
    /// Load this library with RTLD_GLOBAL before the FMU (repeatable; one FMU only —
    /// in a system file use `preload = [...]` on the component).
    #[arg(long, value_name = "LIB")]
    pub preload: Vec<PathBuf>,
    /// The CSV to write (one FMU; default: results/<FMU name>.csv).
    #[arg(long, value_name = "CSV")]
    pub output_file: Option<PathBuf>,
    /// Output name for a system: writes NAME.csv and NAME.png [default: results/<name>].
    #[arg(long, value_name = "results/NAME")]
    pub out: Option<PathBuf>,
    /// What the PNG shows [default: the system's `[report] plot`, else last-period].
    #[arg(long, value_enum)]
    pub plot: Option<PlotWindow>,
    /// Turn on the FMUs' debug logging (loggingOn = true; shown with -v).
    #[arg(long)]
    pub fmu_logging: bool,
    /// Run the FMU (with a system file: every FMU) in a worker process, so a crash of
    /// its code is an error naming the signal, with the rows until then kept.
    #[arg(long)]
    pub isolate: bool,
}

/// A system to run when `run` is given no file (the project's default demo).
pub struct DefaultSystem<'a> {
    /// The TOML text.
    pub text: &'a str,
    /// Its name for messages.
    pub name: &'a str,
    /// The folder its FMU paths are relative to.
    pub base_dir: PathBuf,
    /// Output name when `--out` is not given.
    pub out: PathBuf,
}

/// The CLI's [`Loader`]: [`ModelInfo::from_fmu`], after starting to unpack the archive of
/// a component that runs in this process.
struct UnpackingLoader<'a> {
    unpacking: &'a Unpacking,
    /// `--isolate`: every component runs in a worker.
    isolate_all: bool,
}

impl Loader for UnpackingLoader<'_> {
    fn load(&self, path: &Path, isolated: bool) -> anyhow::Result<ModelInfo> {
        if !(isolated || self.isolate_all) {
            self.unpacking.start(path);
        }
        ModelInfo::from_fmu(path)
    }
}

fn is_fmu(p: &Path) -> bool {
    p.extension().is_some_and(|e| e == "fmu") || p.join("modelDescription.xml").is_file()
}

/// Run `args`; exit status 0, 1 when an FMU failed (the CSV holds what was recorded
/// until then), 2 when the system or the options are invalid.
pub fn run(args: RunArgs, verbose: u8, default: Option<DefaultSystem<'_>>) -> Result<ExitCode> {
    let t0 = Instant::now();
    // The archive of each component run in this process starts unpacking as soon as the
    // system names it, while the rest is read and checked (crate::unpacking); an isolated
    // component's worker unpacks its own.
    let unpacking = Arc::new(Unpacking::default());
    let loader = UnpackingLoader {
        unpacking: &unpacking,
        isolate_all: args.isolate,
    };
    if args.parameter_set.is_some() && !args.file.as_deref().is_some_and(ssp::is_ssp) {
        eprintln!("error: --parameter-set is for an SSP system (.ssp or .ssd)");
        return Ok(ExitCode::from(2));
    }
    // An SSP's extracted folder lives until the run is over.
    let mut _ssp_folder = None;
    let (sys, out, single) = match &args.file {
        Some(f) if ssp::is_ssp(f) => {
            if let Some(code) = refuse_single_fmu_options(&args) {
                return Ok(code);
            }
            let overrides = Overrides {
                stop: args.stop_time,
                step: args.step,
                set: args.set.clone(),
            };
            match ssp::load(f, args.parameter_set.as_deref(), &overrides, &loader) {
                Ok(s) => {
                    let out = args
                        .out
                        .clone()
                        .unwrap_or_else(|| PathBuf::from("results").join(&s.system.name));
                    let (system, folder) = s.into_parts();
                    _ssp_folder = Some(folder);
                    (system, out, false)
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    return Ok(ExitCode::from(2));
                }
            }
        }
        Some(f) if is_fmu(f) => {
            let req = SingleFmu {
                fmu: f.clone(),
                input_file: args.input_file.clone(),
                start: args.start_time,
                stop: args.stop_time,
                step: args.step,
                start_values: args.start_value.clone(),
                interpolation: match args.interpolation {
                    InterpolationArg::Hold => Interpolation::Hold,
                    InterpolationArg::Linear => Interpolation::Linear,
                },
                preload: args.preload.clone(),
                isolate: args.isolate,
            };
            match system::single_fmu(&req, &loader) {
                Ok(s) => {
                    let out = match &args.output_file {
                        Some(o) => o.with_extension(""),
                        None => PathBuf::from("results").join(&s.name),
                    };
                    (s, out, true)
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    return Ok(ExitCode::from(2));
                }
            }
        }
        file => {
            if let Some(code) = refuse_single_fmu_options(&args) {
                return Ok(code);
            }
            let (text, name, base_dir, default_out) = match (file, &default) {
                (Some(f), _) => (
                    system::read_file(f).with_context(|| format!("cannot read {}", f.display()))?,
                    f.display().to_string(),
                    f.parent()
                        .map(Path::to_path_buf)
                        .filter(|p| !p.as_os_str().is_empty())
                        .unwrap_or_else(|| PathBuf::from(".")),
                    None,
                ),
                (None, Some(d)) => (
                    d.text.to_owned(),
                    d.name.to_owned(),
                    d.base_dir.clone(),
                    Some(d.out.clone()),
                ),
                (None, None) => {
                    eprintln!("error: run needs a system file or an FMU");
                    return Ok(ExitCode::from(2));
                }
            };
            let src = Source {
                name,
                text: &text,
                base_dir,
            };
            let overrides = Overrides {
                stop: args.stop_time,
                step: args.step,
                set: args.set.clone(),
            };
            match system::load(&src, &overrides, &loader) {
                Ok(mut s) => {
                    if args.isolate {
                        for c in &mut s.components {
                            c.isolate = true;
                        }
                    }
                    let out = args
                        .out
                        .clone()
                        .or(default_out)
                        .unwrap_or_else(|| PathBuf::from("results").join(&s.name));
                    (s, out, false)
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    return Ok(ExitCode::from(2));
                }
            }
        }
    };
    run_system(&sys, &args, &out, single, verbose, t0, unpacking)
}

/// The options of a run of one FMU, refused for a system (exit status 2).
fn refuse_single_fmu_options(args: &RunArgs) -> Option<ExitCode> {
    for (given, opt) in [
        (args.input_file.is_some(), "--input-file"),
        (args.start_time.is_some(), "--start-time"),
        (!args.start_value.is_empty(), "--start-value"),
        (!args.preload.is_empty(), "--preload"),
        (args.output_file.is_some(), "--output-file"),
    ] {
        if given {
            eprintln!("error: {opt} is for a run of one FMU; a system file sets this in the file");
            return Some(ExitCode::from(2));
        }
    }
    None
}

fn run_system(
    sys: &System,
    args: &RunArgs,
    out: &Path,
    single: bool,
    verbose: u8,
    t0: Instant,
    unpacked: Arc<Unpacking>,
) -> Result<ExitCode> {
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
    let out = match out.extension().and_then(|e| e.to_str()) {
        Some("csv" | "png") => out.with_extension(""),
        _ => out.to_path_buf(),
    };
    let csv = out.with_extension("csv");
    let plot_all = match args.plot {
        Some(PlotWindow::All) => Some(true),
        Some(PlotWindow::LastPeriod) => Some(false),
        Some(PlotWindow::None) => None,
        // One FMU without a file: the CSV is the result (a plot on request).
        None if single => None,
        None => Some(sys.report.as_ref().is_some_and(|r| r.plot_all)),
    };
    // The CSV gets every row; memory keeps what the plot and the error table read.
    let keep = match (plot_all, &sys.report) {
        // The whole run is plotted (without a report period, a plot shows all of it).
        (Some(true), _) | (Some(false), None) => Keep::All,
        (_, Some(_)) => Keep::LastPeriod,
        (None, None) => Keep::Last(1),
    };
    let png = out.with_extension("png");
    // The plot's canvases are made while the FMUs initialize (master::Meanwhile), and the
    // previous run's plot is removed then, as the master replaced the CSV when the run
    // started: removing a file that is on disk takes ~0.3 ms of the kernel's time, which
    // a truncating create would spend after the loop.
    let canvases: Arc<Mutex<Option<plot::Canvases>>> = Arc::default();
    let meanwhile = plot_all.is_some().then(|| {
        let (width, heights) = plot::canvas_sizes(sys);
        let slot = Arc::clone(&canvases);
        let previous = png.clone();
        Meanwhile(Arc::new(move || {
            // Where it cannot be removed, the create at the end truncates it.
            let _ = std::fs::remove_file(&previous);
            let made = plot::Canvases::new(width, &heights);
            *crate::lock(&slot) = Some(made);
        }))
    });
    let outcome = master::run(
        sys,
        &RunOptions {
            fmu_logging: args.fmu_logging,
            progress: true,
            csv: Some(csv.clone()),
            interrupt: interrupt_flag(),
            keep,
            unpacked: Some(unpacked),
            meanwhile,
        },
    )?;
    let rec = &outcome.recording;
    // The report period: resolved by the run, else the fallback.
    let period = match (&sys.report, outcome.period) {
        (Some(_), Some(p)) => Some(p),
        (Some(_), None) => {
            if outcome.failure.is_none() {
                log::warn!(
                    "the report period is not a positive number; using {} s",
                    report::FALLBACK_PERIOD
                );
            }
            Some(report::FALLBACK_PERIOD)
        }
        (None, _) => None,
    };
    println!(
        "wrote {} ({} rows, {} columns)",
        csv.display(),
        outcome.rows,
        rec.names.len() + 1
    );
    let t_png = Instant::now();
    if let Some(all) = plot_all
        && rec.time.len() >= 2
    {
        let canvases = crate::lock(&canvases).take();
        plot::write_png(sys, rec, period, all, &png, canvases)?;
        println!("wrote {}", png.display());
    }
    let png_time = t_png.elapsed();
    if outcome.failure.is_none()
        && outcome.interrupted.is_none()
        && let Some(table) =
            report::error_table(sys, rec, period.unwrap_or(report::FALLBACK_PERIOD))
    {
        print!("\n{}", table.render());
    }
    if verbose > 0 {
        let t = outcome.timings;
        eprintln!(
            "[cosim] info: load {:.1} ms, initialization {:.1} ms, {} steps {:.1} ms (CSV written meanwhile, its tail {:.1} ms), PNG {:.1} ms, total {:.1} ms",
            t.load.as_secs_f64() * 1e3,
            t.init.as_secs_f64() * 1e3,
            sys.n_steps,
            t.run.as_secs_f64() * 1e3,
            t.csv_tail.as_secs_f64() * 1e3,
            png_time.as_secs_f64() * 1e3,
            t0.elapsed().as_secs_f64() * 1e3
        );
    }
    if let Some(t) = outcome.interrupted {
        eprintln!(
            "interrupted at t = {t}: the FMUs were terminated and freed; the {} rows recorded until then are in {}",
            outcome.rows,
            csv.display()
        );
        return Ok(ExitCode::from(130));
    }
    if let Some(f) = outcome.failure {
        eprintln!(
            "error: {f:#}\n(the {} rows recorded until then are in {})",
            outcome.rows,
            csv.display()
        );
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

/// The process's SIGINT/SIGTERM flag: the first signal asks the running loop to stop at
/// the next step boundary (the FMUs are then terminated and freed, the CSV and the plot
/// written, exit status 130); a second one exits at once.
fn interrupt_flag() -> Option<Arc<AtomicBool>> {
    static FLAG: OnceLock<Option<Arc<AtomicBool>>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = Arc::clone(&flag);
        ctrlc::set_handler(move || {
            if f.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        })
        .ok()
        .map(|()| flag)
    })
    .clone()
}
