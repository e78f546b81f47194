//! Project automation: `cargo xtask ci | tidy | fit-aircraft | fixtures | regress | pybada |
//! traffic-test | bench | run-campaign | slurm-test`.

mod bench;
mod fit;
mod fixtures;
mod pybada;
mod regress;
mod slurm;
mod tidy;
mod traffic;
mod venv;

use anyhow::{Context, Result, bail};
use clap::{CommandFactory, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::Command;

#[derive(Parser)]
#[command(about = "ilc project automation")]
struct Cli {
    #[command(subcommand)]
    command: Task,
}

#[derive(Subcommand)]
enum Task {
    /// Everything CI checks: fmt, clippy -D warnings, tests, docs, bench compilation, that
    /// the generated fixtures (the open A320, the planned references) are current, that
    /// pyBADA reads the BADA files and agrees with ilc-bada, that the traffic library loads
    /// the traffic export, and the regression suite.
    Ci,
    /// Fit the bundled open A320 data set to its public figures and write it to
    /// fixtures/aircraft/open-a320 (with --check: fail if the committed files differ).
    FitAircraft {
        /// Compare with the committed files instead of writing them.
        #[arg(long)]
        check: bool,
    },
    /// Plan every `fixtures/plans/*.toml` into `fixtures/references/<name>.{json,csv}` (with
    /// --check: fail if the committed references are not current).
    Fixtures {
        /// Compare with the committed files instead of writing them.
        #[arg(long)]
        check: bool,
    },
    /// Check that README.md and ARCHITECTURE.md name every `ilc` subcommand and xtask task.
    Tidy,
    /// Compare ilc-bada with pyBADA, EUROCONTROL's BADA implementation (pinned in
    /// xtask/py/requirements.txt, installed into target/pybada/venv), on the open A320 and
    /// the DUMMY aircraft, each parsed by pyBADA itself.
    Pybada,
    /// Check that a campaign's traffic.csv loads into the traffic library (pinned in
    /// xtask/py/traffic-requirements.txt, installed into target/traffic/venv) and agrees with
    /// the campaign's trajectories and the procedure's route.
    TrafficTest,
    /// Run every campaign scenario with an expected curve (fixtures/curves) and fail on any
    /// e_w or final altitude error outside its band.
    Regress,
    /// Run the criterion benchmarks (release build). `bench update [ARGS]` runs the learning
    /// update's benchmark and prints one JSON line per sample count; `bench stream` times one
    /// 8-campaign run of the departure stream and prints one JSON line.
    Bench {
        /// `update`, then or else extra arguments for criterion (a name filter,
        /// `--measurement-time 3`, ...).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Run the main job on the bundled defaults.
    RunCampaign {
        /// The campaign file (default fixtures/campaigns/default.toml).
        config: Option<PathBuf>,
        /// The output directory (default `target/campaigns/<name>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Independent campaigns to run in parallel (Monte Carlo bands when above 1).
        #[arg(long, default_value_t = 1)]
        seeds: usize,
    },
    /// Run a tiny `ilc sweep` as a job array on a one-node Slurm cluster on localhost.
    SlurmTest,
}

/// The names of the xtask tasks, from the command line's own definition.
fn tasks() -> Vec<String> {
    Cli::command().get_subcommands().map(|c| c.get_name().to_string()).collect()
}

fn workspace_root() -> PathBuf {
    // xtask lives one level below the workspace root.
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default()
}

fn cargo(args: &[&str], envs: &[(&str, &str)]) -> Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    eprintln!("$ cargo {}", args.join(" "));
    let status = Command::new(&cargo)
        .args(args)
        .envs(envs.iter().copied())
        .current_dir(workspace_root())
        .status()
        .with_context(|| format!("could not start {cargo}"))?;
    if !status.success() {
        bail!("cargo {} failed ({status})", args.join(" "));
    }
    Ok(())
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Task::Ci => {
            cargo(&["fmt", "--all", "--", "--check"], &[])?;
            cargo(
                &["clippy", "--workspace", "--all-targets", "--release", "--", "-D", "warnings"],
                &[],
            )?;
            cargo(&["test", "--workspace", "--release"], &[])?;
            cargo(
                &["doc", "--workspace", "--no-deps", "--release"],
                &[("RUSTDOCFLAGS", "-D warnings")],
            )?;
            cargo(&["bench", "--workspace", "--no-run"], &[])?;
            tidy::run(&workspace_root(), &tasks())?;
            fit::run(&workspace_root(), true)?;
            pybada::run_check(&workspace_root())?;
            traffic::run_check(&workspace_root())?;
            fixtures::run(&workspace_root(), true)?;
            regress::run(&workspace_root())?;
            eprintln!("ci: all checks passed");
            Ok(())
        }
        Task::FitAircraft { check } => fit::run(&workspace_root(), check),
        Task::Fixtures { check } => fixtures::run(&workspace_root(), check),
        Task::Regress => regress::run(&workspace_root()),
        Task::Pybada => pybada::run_check(&workspace_root()),
        Task::TrafficTest => traffic::run_check(&workspace_root()),
        Task::Tidy => tidy::run(&workspace_root(), &tasks()),
        Task::SlurmTest => slurm::run(&workspace_root()),
        Task::Bench { args } if args.first().is_some_and(|a| a == "update") => {
            bench::update(&workspace_root(), &args[1..])
        }
        Task::Bench { args } if args.first().is_some_and(|a| a == "stream") => {
            bench::stream(&workspace_root())
        }
        Task::Bench { args } => {
            let mut all = vec!["bench", "--workspace", "--bench", "*", "--"];
            all.extend(args.iter().map(String::as_str));
            cargo(&all, &[])
        }
        Task::RunCampaign { config, out, seeds } => {
            let root = workspace_root();
            let config = config.unwrap_or_else(|| root.join("fixtures/campaigns/default.toml"));
            let config = config.to_str().context("non-UTF-8 campaign path")?.to_string();
            // Build first, with cargo's progress shown: on a fresh clone this takes minutes,
            // and the quiet `cargo run` below would show nothing while it compiles.
            cargo(&["build", "--release", "--bin", "ilc"], &[])?;
            let mut args =
                vec!["run", "--release", "--quiet", "--bin", "ilc", "--", "campaign", &config];
            let seeds = seeds.to_string();
            args.extend(["--seeds", &seeds]);
            let out = out.map(|o| o.to_string_lossy().into_owned());
            match &out {
                Some(out) => args.extend(["--out", out]),
                None => {
                    // The default location holds the previous default run, which this one
                    // replaces (said here, not silently); a chosen --out is never replaced.
                    eprintln!("run-campaign: replacing the outputs under target/campaigns/");
                    args.push("--force");
                }
            }
            cargo(&args, &[])
        }
    }
}
