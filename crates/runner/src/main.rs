//! The `ilc` command-line tool.
//!
//! `ilc perf` evaluates the BADA 3 performance model at points from a CSV file. The learning
//! campaign commands arrive with later issues.

mod output;
mod perf;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "ilc",
    version,
    about = "Iterative learning control for continuous climb operations"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate the performance model at each row of a CSV file
    /// (header `alt_m,tas_m_s,mass_kg,isa_dev_k`; SI units).
    Perf {
        /// BADA 3 model directory (BADA.GPF, SYNONYM.NEW, *.OPF, *.APF); default: the bundled
        /// open A320 data set.
        #[arg(long)]
        bada_dir: Option<PathBuf>,
        /// ICAO type code (resolved through SYNONYM.NEW) or model file code.
        #[arg(long, default_value = "A320")]
        aircraft: String,
        /// The points to evaluate.
        #[arg(long)]
        points: PathBuf,
        /// Write the results here instead of standard output (only if every row succeeds).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace `--out` if it exists.
        #[arg(long)]
        force: bool,
    },
}

fn run() -> Result<()> {
    match Cli::parse().command {
        Command::Perf { bada_dir, aircraft, points, out, force } => {
            let aircraft = perf::load_aircraft(bada_dir.as_deref(), &aircraft)?;
            let table = perf::evaluate_file(&aircraft, &points)?;
            match out {
                Some(path) => output::write_new_file(&path, table.as_bytes(), force),
                None => output::write_stdout(table.as_bytes()),
            }
        }
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::FAILURE
        }
    }
}
