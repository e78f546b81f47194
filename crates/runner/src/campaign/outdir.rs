//! The rules of a campaign's output directory: which files a run writes, when a directory
//! may be written (new, replaced with `--force`, or resumed with `--resume`), and which
//! files a run removes (only those of its own names).

use super::config::CampaignConfig;
use super::{Options, checkpoint, export, plots};
use crate::output;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// The path of flight `j`'s trajectory file.
pub fn trajectory_path(out: &Path, j: usize) -> PathBuf {
    out.join("trajectories").join(format!("flight_{j}.csv"))
}

/// The files a run writes, relative to the output directory (the checkpoints aside).
pub fn files(config: &CampaignConfig, seeds: usize) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = ["summary.json", "flights.csv"].map(PathBuf::from).to_vec();
    if seeds > 1 {
        files.push("monte_carlo.csv".into());
    }
    files.extend(plots::FIGURES.iter().map(PathBuf::from));
    if seeds > 1 {
        files.push(plots::BANDS_FIGURE.into());
    }
    if config.route.is_some() {
        files.extend(export::FILES.map(PathBuf::from));
    }
    files.extend((1..=config.flights).map(|j| trajectory_path(Path::new(""), j)));
    files
}

/// Before a run replaces an earlier one (`--force`): removes the earlier run's outputs that
/// this run will not write again, so that the directory does not mix two runs. Only files
/// the earlier run is known to have written go: the trajectories of the flights its
/// `summary.json` (or, if it was interrupted, its checkpoint) lists, and its Monte Carlo
/// files.
fn remove_earlier_outputs(out: &Path, files: &[PathBuf]) -> Result<()> {
    let read = |path: PathBuf| -> Option<serde_json::Value> {
        serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
    };
    let summary = read(out.join("summary.json"));
    let summary_flights =
        summary.as_ref().and_then(|s| s["flights"].as_array().map(Vec::len)).unwrap_or(0);
    // An interrupted run may have written the trajectory of the flight after its last
    // checkpoint, and its Monte Carlo files before its summary.
    let checkpoint_flights = checkpoint::flights(out, 0).map_or(0, |j| j + 1);
    let mut earlier: Vec<PathBuf> = (1..=summary_flights.max(checkpoint_flights))
        .map(|j| trajectory_path(Path::new(""), j))
        .collect();
    // The exports of a run on a procedure.
    earlier.extend(export::FILES.map(PathBuf::from));
    if summary.as_ref().is_some_and(|s| s.get("monte_carlo").is_some())
        || checkpoint::state_path(out, 1).exists()
    {
        earlier.push("monte_carlo.csv".into());
        earlier.push(plots::BANDS_FIGURE.into());
    }
    for file in earlier.iter().filter(|f| !files.contains(f)) {
        output::remove_if_present(&out.join(file))?;
    }
    Ok(())
}

/// Makes `out` ready for a run of `flights` flights that writes `files` (relative to it):
/// with `resume`, checks that its checkpoints are of the run of `fingerprint`; otherwise
/// refuses a directory with another run's outputs or checkpoints unless `force` (which
/// removes the earlier run's outputs first) and starts the checkpoints. Either way, removes
/// the temporaries of writes a killed run did not finish.
pub fn prepare(
    out: &Path,
    files: &[PathBuf],
    fingerprint: &str,
    options: &Options,
    flights: usize,
) -> Result<()> {
    let Options { force, resume, seeds, .. } = *options;
    if resume {
        checkpoint::check(out, fingerprint)?;
    } else {
        if !force {
            if checkpoint::started(out) {
                bail!(
                    "{} holds an interrupted campaign: pass --resume to continue it or --force \
                     to start over",
                    out.display()
                );
            }
            if let Some(existing) = files.iter().map(|f| out.join(f)).find(|p| p.exists()) {
                bail!(
                    "{} exists; pass --force to replace the campaign's outputs",
                    existing.display()
                );
            }
        }
        if force {
            remove_earlier_outputs(out, files)?;
            // While this run is under way, nothing may mark the directory complete.
            output::remove_if_present(&out.join("summary.json"))?;
        }
        checkpoint::clear(out)?;
        std::fs::create_dir_all(out.join("trajectories"))
            .with_context(|| format!("creating {}", out.join("trajectories").display()))?;
        checkpoint::start(out, fingerprint)?;
    }

    // A killed run may have left the temporary file of a write it did not finish.
    let top: Vec<String> = files
        .iter()
        .filter(|f| f.parent() == Some(Path::new("")))
        .map(|f| f.to_string_lossy().into_owned())
        .collect();
    output::remove_stale_temporaries(out, &top)?;
    let flights: Vec<String> = (1..=flights).map(|j| format!("flight_{j}.csv")).collect();
    output::remove_stale_temporaries(&out.join("trajectories"), &flights)?;
    checkpoint::remove_temporaries(out, 0..seeds)?;
    Ok(())
}
