//! `cosim`: run FMI 2.0 co-simulation FMUs — a system of them from a TOML file, or one
//! FMU with an input file — and describe an FMU.

// No FFI of its own: every FMI call goes through fmi2_host's safe API.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cosim::{cli, info, logging};

#[derive(Parser)]
#[command(
    name = "cosim",
    version,
    about = "A general FMI 2.0 co-simulation master: runs systems of FMUs described in TOML, or one FMU with a CSV input file"
)]
struct Cli {
    /// More output: -v FMU event messages and timings, -vv debug, -vvv trace.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

// Parsed once per process: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Run a system file, or one FMU (`cosim run MODEL.fmu --input-file in.csv`).
    Run(cli::RunArgs),
    /// Show an FMU's variables and capabilities.
    Info {
        /// The .fmu file (or an unpacked FMU folder).
        fmu: PathBuf,
    },
}

fn main() -> ExitCode {
    let args = Cli::parse();
    logging::init(args.verbose);
    let result = match args.command {
        Command::Run(r) => cli::run(r, args.verbose, None),
        Command::Info { fmu } => info::describe(&fmu).map(|s| {
            print!("{s}");
            ExitCode::SUCCESS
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
