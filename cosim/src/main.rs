//! `cosim`: packages the prc-fmu FMUs and runs co-simulations.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand};

mod package;

#[derive(Parser)]
#[command(
    name = "cosim",
    version,
    about = "FMI 2.0 co-simulation master of prc-fmu"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Build both FMU crates and write target/fmu/<modelIdentifier>.fmu.
    Package {
        /// Output directory.
        #[arg(long, default_value = "target/fmu")]
        out: PathBuf,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let root = package::workspace_root();
    match cli.command {
        Some(Command::Package { out }) => {
            for fmu in package::package_all(&root, &root.join(out))? {
                println!("wrote {}", fmu.display());
            }
        }
        None => {
            for fmu in package::package_all(&root, &root.join("target/fmu"))? {
                println!("wrote {}", fmu.display());
            }
            println!(
                "The co-simulation master is not implemented yet: only the FMUs were packaged."
            );
        }
    }
    Ok(())
}
