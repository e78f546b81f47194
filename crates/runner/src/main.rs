//! The `ilc` command-line tool.
//!
//! `ilc perf` evaluates the BADA 3 performance model at points from a CSV file; `ilc procedure`
//! prints the legs of a SID procedure file; `ilc plan` plans the fuel-optimal climb of a
//! planner configuration and writes its reference; `ilc campaign` runs the learning campaigns
//! of a campaign file (`docs/campaigns.md`); `ilc sweep` runs a grid of campaigns over the
//! values of campaign keys, on one machine or in shards, and `ilc merge` combines the shards
//! (`docs/sweeps.md`, `docs/cluster.md`).

mod campaign;
mod output;
mod perf;
mod plan;
mod procedure;
mod sweep;
// Wired into the campaign file by the weather readers (in progress).
#[cfg(test)]
mod testing;
#[allow(dead_code)]
mod weather;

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
    /// Print the legs of a SID procedure file (TOML): fixes, leg lengths, along-track distances
    /// from the runway's departure end, true courses, turns and altitude windows (SI units).
    Procedure {
        /// The procedure file, e.g. fixtures/procedures/LEMD-PINAR1U.toml.
        file: PathBuf,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Run a learning campaign (TOML): flights of the true aircraft, each after the
    /// constrained input update at its gate and followed by the Kalman estimate of the
    /// repetitive disturbance; writes
    /// summary.json, flights.csv and trajectories/ under --out (default
    /// `target/campaigns/<name>`).
    Campaign {
        /// The campaign file, e.g. fixtures/campaigns/default.toml.
        config: PathBuf,
        /// The output directory.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace the outputs of an earlier run (or start an interrupted one over).
        #[arg(long)]
        force: bool,
        /// Continue the interrupted run whose checkpoints are in the output directory, to
        /// the outputs an uninterrupted run gives.
        #[arg(long)]
        resume: bool,
        /// Leave the update wall times (update_ms) out of the outputs, which are then the
        /// same bytes on every run of the same file and seed.
        #[arg(long)]
        no_timings: bool,
        /// Run this many independent campaigns (seeds seed, seed + 1, ...) in parallel and add
        /// their per-flight mean and 10/90 % bands (monte_carlo.csv, summary.json).
        #[arg(long, default_value_t = 1)]
        seeds: usize,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Run a sweep (TOML): a base campaign file and a `[sweep]` table of campaign keys and
    /// their values; every point of their grid runs the same seeds. Writes sweep.csv,
    /// sweep.json and sweep.svg under --out (default `target/sweeps/<name>`); with --shard,
    /// one part's results, which `ilc merge` combines.
    Sweep {
        /// The sweep file, e.g. fixtures/sweeps/thrust-wind.toml.
        config: PathBuf,
        /// The output directory (a shard writes into its `shard-I-of-N` directory in it).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run only part I of N of the (point, seed) campaigns, dealt round-robin (I from 0,
        /// like a Slurm array's task index), and write its results to OUT/shard-I-of-N.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Write the Slurm scripts of a job array of N shards, their merge and a submit
        /// script into --out instead of running (docs/cluster.md).
        #[arg(long, value_name = "N")]
        slurm_script: Option<usize>,
        /// Replace the outputs of an earlier run (or start an interrupted one over).
        #[arg(long)]
        force: bool,
        /// Continue the interrupted run whose checkpoints are in the output directory.
        #[arg(long)]
        resume: bool,
        /// Leave the update wall times out of the outputs, which are then the same bytes on
        /// every run, sharded or not.
        #[arg(long)]
        no_timings: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Combine the shards of a sweep (their directories, or the --out that holds them) into
    /// the outputs of a run on one machine.
    Merge {
        /// The shard directories (`shard-I-of-N`), or a directory holding them.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where to write sweep.csv, sweep.json and sweep.svg (default: the shards' common
        /// parent).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace existing outputs.
        #[arg(long)]
        force: bool,
    },
    /// Plan the fuel-optimal continuous climb of a planner configuration (TOML) and write
    /// DIR/reference.csv, DIR/reference.json and DIR/plan.json.
    Plan {
        /// The planner configuration, e.g. fixtures/plans/a320-pinar1u.toml.
        config: PathBuf,
        /// The output directory (created if needed).
        #[arg(long)]
        out: PathBuf,
        /// Replace existing output files.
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
        Command::Procedure { file, json } => {
            output::write_stdout(procedure::report(&file, json)?.as_bytes())
        }
        Command::Campaign { config, out, force, resume, no_timings, seeds, quiet } => {
            let options =
                campaign::Options { out, force, resume, seeds, quiet, timings: !no_timings };
            output::write_stdout(campaign::campaign(&config, &options)?.as_bytes())
        }
        Command::Sweep { config, out, shard, slurm_script, force, resume, no_timings, quiet } => {
            let shard = shard.as_deref().map(sweep::shard::Shard::parse).transpose()?;
            let options = sweep::Options {
                out,
                shard,
                slurm_script,
                force,
                resume,
                quiet,
                timings: !no_timings,
            };
            output::write_stdout(sweep::sweep(&config, &options)?.as_bytes())
        }
        Command::Merge { dirs, out, force } => {
            output::write_stdout(sweep::merge(&dirs, out, force)?.as_bytes())
        }
        Command::Plan { config, out, force } => {
            output::write_stdout(plan::write(&config, &out, force)?.as_bytes())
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
