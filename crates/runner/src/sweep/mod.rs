//! `ilc sweep` and `ilc merge`: a grid of campaigns over the values of campaign keys, each
//! point flown on the same seeds, on one machine or in shards (a Slurm job array), merged to
//! the same bytes (`docs/sweeps.md`, `docs/cluster.md`).
//!
//! A sweep's campaigns are its (point, seed) pairs, numbered `pair = point * seeds + i`
//! (campaign `i` of a point has the base campaign's seed plus `i`, at every point). Shard
//! `I` of `N` runs the pairs with `pair % N == I`. Every pair is checkpointed after each
//! flight, like a campaign, and keeps its result when it finishes, so an interrupted run or
//! shard resumes with `--resume`. A run on one machine writes `sweep.csv`, `sweep.json` and
//! `sweep.svg`; a shard writes `shard-I-of-N/shard.json`, and `ilc merge` makes the three
//! outputs from all the shards, through the same code.

pub mod file;
pub mod output;
pub mod plot;
pub mod shard;
pub mod slurm;

use crate::campaign::{self, Setup, checkpoint, config::CampaignConfig};
use anyhow::{Context, Result, bail};
use file::SweepFile;
use indicatif::ProgressBar;
use rayon::prelude::*;
use shard::{Header, HeaderKey, Identity, PairResult, Shard, ShardFile};
use std::path::{Path, PathBuf};

/// The most (point, seed) campaigns a sweep may have.
pub const MAX_CAMPAIGNS: usize = 10_000_000;

/// The outputs of a whole sweep, in its output directory.
pub const OUTPUTS: [&str; 3] = ["sweep.csv", "sweep.json", plot::FIGURE];

/// How `ilc sweep` runs and writes.
#[derive(Clone, Debug)]
pub struct Options {
    /// The output directory (default `target/sweeps/<name>`).
    pub out: Option<PathBuf>,
    /// Run only this part of the pairs and write its partial results.
    pub shard: Option<Shard>,
    /// Write the Slurm scripts of this many shards instead of running.
    pub slurm_script: Option<usize>,
    /// Replace the outputs (and checkpoints) of an earlier run.
    pub force: bool,
    /// Continue the interrupted run whose checkpoints are in the output directory.
    pub resume: bool,
    /// No progress bar.
    pub quiet: bool,
    /// Report update times.
    pub timings: bool,
}

/// A sweep loaded and checked: its file, every point's campaign, and what the outputs and
/// the shards' identity derive from.
struct Loaded {
    sweep: SweepFile,
    setups: Vec<Setup>,
    header: Header,
    /// The fingerprint of the sweep without the build.
    sweep_fingerprint: String,
    build: [u8; 8],
}

/// Loads `path` and every point's campaign: each checked as a campaign file (an error about
/// a swept value at its line in the sweep file), its aircraft loaded and the true mass
/// checked; the base campaign's reference is planned once for all.
fn load(path: &Path) -> Result<Loaded> {
    let sweep = SweepFile::load(path)?;
    let base = CampaignConfig::load(&sweep.campaign)?;
    let base_text = std::fs::read_to_string(&sweep.campaign)
        .with_context(|| format!("{}: cannot read the campaign", sweep.campaign.display()))?;
    let reference = campaign::reference::of(&base)?;
    let setups = (0..sweep.points())
        .map(|p| {
            let config = sweep.point(&base_text, p)?;
            Setup::new(config, reference.clone(), &sweep.campaign)
                .map_err(|e| sweep.point_error(p, e))
        })
        .collect::<Result<Vec<_>>>()?;
    let sweep_text =
        std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let described: String = setups.iter().map(Setup::described).collect();
    // Without the options: shards that differ in them are told apart by `Identity`.
    let sweep_fingerprint = checkpoint::fingerprint(
        &[&sweep_text, base_text.as_bytes(), described.as_bytes()],
        &reference,
        sweep.seeds,
        false,
    );
    let header = Header {
        name: sweep.name.clone(),
        campaign: sweep.campaign_as_written.clone(),
        seed: base.seed,
        seeds: sweep.seeds,
        flights: base.flights,
        keys: sweep
            .keys
            .iter()
            .map(|k| {
                Ok(HeaderKey {
                    key: k.key.clone(),
                    values: k.values.iter().map(serde_json::to_value).collect::<Result<_, _>>()?,
                })
            })
            .collect::<Result<_>>()?,
    };
    Ok(Loaded { sweep, setups, header, sweep_fingerprint, build: checkpoint::this_build()? })
}

/// Runs the sweep of `path` (or one shard of it, or writes its Slurm scripts); returns the
/// table for the terminal.
pub fn sweep(path: &Path, options: &Options) -> Result<String> {
    if options.force && options.resume {
        bail!("--force starts over and --resume continues: pass one of them");
    }
    if options.slurm_script.is_some() && options.shard.is_some() {
        bail!("--slurm-script writes the scripts of every shard: pass it without --shard");
    }
    let loaded = load(path)?;
    let out = options
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("target/sweeps").join(&loaded.sweep.name));
    let seeds = loaded.sweep.seeds;
    let campaigns = loaded.setups.len() * seeds;
    if campaigns > MAX_CAMPAIGNS {
        bail!(
            "{}: {} points x {seeds} seeds = {campaigns} campaigns: expected at most \
             {MAX_CAMPAIGNS}",
            loaded.sweep.file,
            loaded.setups.len()
        );
    }
    let shard = options.shard.unwrap_or(Shard::ALL);
    if shard.count > campaigns {
        bail!(
            "--shard {}/{}: more shards than the sweep's {campaigns} campaigns; expected N at \
             most {campaigns}",
            shard.index,
            shard.count
        );
    }
    let pairs: Vec<usize> = (0..campaigns).filter(|&p| shard.has(p)).collect();
    let mut touched = vec![false; loaded.setups.len()];
    for &pair in &pairs {
        touched[pair / seeds] = true;
    }
    // Every point's learner is built (which checks its update's program) before anything is
    // written, so that no shard fails on a point another shard could not have flown either;
    // only the learners of the points this run flies are kept.
    let mut learners = Vec::with_capacity(loaded.setups.len());
    for (p, setup) in loaded.setups.iter().enumerate() {
        let learner = setup.learner().map_err(|e| loaded.sweep.point_error(p, e))?;
        learners.push(touched[p].then_some(learner));
    }
    if let Some(shards) = options.slurm_script {
        return slurm::write(path, &out, shards, &loaded.header, options);
    }
    let (dir, files): (PathBuf, &[&str]) = match options.shard {
        Some(shard) => (shard.dir(&out), &[shard::FILE]),
        None => (out.clone(), &OUTPUTS),
    };
    let fingerprint = checkpoint::fingerprint(
        &[
            loaded.sweep_fingerprint.as_bytes(),
            &loaded.build,
            format!("{}/{}", shard.index, shard.count).as_bytes(),
        ],
        &loaded.setups[0].reference,
        seeds,
        options.timings,
    );
    prepare(&dir, files, &fingerprint, options, &pairs)?;

    let progress = progress_bar(&loaded, &pairs, options.quiet);
    let results: Vec<PairResult> = pairs
        .par_iter()
        .map(|&pair| {
            let (point, i) = (pair / seeds, pair % seeds);
            let seed = campaign::campaign_seed(loaded.header.seed, i);
            if options.resume
                && let Some(body) = checkpoint::load_result(&dir, pair)?
            {
                let file = checkpoint::result_path(&dir, pair).display().to_string();
                let result = PairResult::from_json(&checkpoint::Reader { file: &file }, &body)?;
                if (result.pair, result.seed) != (pair, seed) {
                    bail!("{file}: the result of another campaign (a damaged file?)");
                }
                return Ok(result);
            }
            let learner = learners[point].as_ref().context("the learner of a point it flies")?;
            let state = if options.resume { checkpoint::load(&dir, pair, seed)? } else { None };
            let mut after_flight =
                |_: &campaign::run::FlightSummary,
                 _: &campaign::run::Trajectory,
                 state: &campaign::run::CampaignState| {
                    checkpoint::save(&dir, pair, seed, state)
                };
            let result =
                learner.run(seed, &progress, state, &mut after_flight).with_context(|| {
                    format!(
                        "sweep point {point} ({}), campaign {i} (seed {seed})",
                        loaded.sweep.describe(point)
                    )
                })?;
            let result = PairResult::of(pair, point, i, seed, result, options.timings);
            checkpoint::save_result(&dir, pair, result.to_json())?;
            Ok(result)
        })
        .collect::<Result<_>>()?;
    progress.finish_and_clear();
    let identity = Identity {
        sweep: loaded.sweep_fingerprint.clone(),
        build: hex(&loaded.build),
        timings: options.timings,
    };
    let shard_file =
        ShardFile { dir: dir.clone(), shard, identity, header: loaded.header, pairs: results };
    let text = match options.shard {
        Some(_) => {
            shard_file.write(true)?;
            format!(
                "sweep {}: shard {} of {}: {} of the {} campaigns ({} points x {seeds} seeds) \
                 written to {}\n",
                shard_file.header.name,
                shard.index,
                shard.count,
                shard_file.pairs.len(),
                loaded.setups.len() * seeds,
                loaded.setups.len(),
                dir.join(shard::FILE).display()
            )
        }
        None => {
            let (header, _, pairs) = shard::combine(vec![shard_file])?;
            write_outputs(&dir, &header, &pairs, options.timings, true)?
        }
    };
    checkpoint::finish(&dir, pairs.iter().copied())?;
    Ok(text)
}

/// The hexadecimal digits of a build fingerprint.
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The progress bar of a run of `pairs`: every flight of every campaign, its floors' flights
/// included.
fn progress_bar(loaded: &Loaded, pairs: &[usize], quiet: bool) -> ProgressBar {
    let total = pairs
        .iter()
        .map(|&pair| loaded.setups[pair / loaded.sweep.seeds].config.flights_flown())
        .sum();
    campaign::progress_bar(total, format!("sweep {}", loaded.sweep.name), quiet)
}

/// Makes `dir` ready for a run that writes `files` and checkpoints `pairs`: with `resume`,
/// checks that its checkpoints are this run's; otherwise refuses a directory with another
/// run's outputs or checkpoints unless `force` (which removes them first) and starts the
/// checkpoints. Either way removes the temporaries of writes a killed run did not finish.
fn prepare(
    dir: &Path,
    files: &[&str],
    fingerprint: &str,
    options: &Options,
    pairs: &[usize],
) -> Result<()> {
    if options.resume {
        checkpoint::check(dir, fingerprint)?;
        // An interrupted run has not written its outputs: what is there is another run's.
        if let Some(existing) = files.iter().map(|f| dir.join(f)).find(|p| p.exists()) {
            bail!(
                "{} exists beside the interrupted run's checkpoints, which would replace it: \
                 move it away, or start over with --force",
                existing.display()
            );
        }
    } else {
        if !options.force {
            if checkpoint::started(dir) {
                bail!(
                    "{} holds an interrupted run: pass --resume to continue it or --force to \
                     start over",
                    dir.display()
                );
            }
            if let Some(existing) = files.iter().map(|f| dir.join(f)).find(|p| p.exists()) {
                bail!("{} exists; pass --force to replace the sweep's outputs", existing.display());
            }
        } else {
            for file in files {
                crate::output::remove_if_present(&dir.join(file))?;
            }
        }
        checkpoint::clear(dir)?;
        checkpoint::start(dir, fingerprint)?;
    }
    let names: Vec<String> = files.iter().map(|f| f.to_string()).collect();
    crate::output::remove_stale_temporaries(dir, &names)?;
    checkpoint::remove_temporaries(dir, pairs.iter().copied())
}

/// Writes `sweep.csv`, `sweep.json` and `sweep.svg` into `dir` from every campaign of the
/// sweep (in pair order); returns the console table. Nothing is written unless all three
/// render, and an existing output is replaced only with `force`.
fn write_outputs(
    dir: &Path,
    header: &Header,
    pairs: &[PairResult],
    timings: bool,
    force: bool,
) -> Result<String> {
    let points = output::points(header, pairs);
    let csv = output::sweep_csv(header, &points)?;
    let json = serde_json::to_string_pretty(&output::sweep_json(header, &points, timings)?)? + "\n";
    let svg = plot::figure(header, &points)?;
    if !force && let Some(existing) = OUTPUTS.iter().map(|f| dir.join(f)).find(|p| p.exists()) {
        bail!("{} exists; pass --force to replace the sweep's outputs", existing.display());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for (name, text) in OUTPUTS.iter().zip([&csv, &json, &svg]) {
        crate::output::write_new_file(&dir.join(name), text.as_bytes(), true)?;
    }
    Ok(output::table(header, &points, dir))
}

/// The shard directories of `dirs`: each a shard's own directory, or a directory holding
/// `shard-I-of-N` directories (a sweep's `--out`), which stands for all of them.
fn shard_dirs(dirs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    for dir in dirs {
        if dir.join(shard::FILE).exists() {
            found.push(dir.clone());
            continue;
        }
        let mut inside: Vec<PathBuf> = std::fs::read_dir(dir)
            .with_context(|| format!("{}: cannot read the directory", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.is_dir()
                    && p.file_name().and_then(|n| n.to_str()).is_some_and(|n| {
                        n.strip_prefix("shard-")
                            .and_then(|rest| rest.split_once("-of-"))
                            .is_some_and(|(i, n)| {
                                i.parse::<usize>().is_ok() && n.parse::<usize>().is_ok()
                            })
                    })
            })
            .collect();
        if inside.is_empty() {
            bail!(
                "{}: no {} in it, nor shard-I-of-N directories; expected the directory of a \
                 finished shard (`ilc sweep SWEEP --shard I/N --out DIR` writes DIR/shard-I-of-N)",
                dir.display(),
                shard::FILE
            );
        }
        inside.sort();
        found.extend(inside);
    }
    Ok(found)
}

/// `ilc merge DIR...`: combines the shards of one sweep into the outputs a run on one
/// machine writes (the same bytes), in `out` (default: the shards' common parent).
pub fn merge(dirs: &[PathBuf], out: Option<PathBuf>, force: bool) -> Result<String> {
    let dirs = shard_dirs(dirs)?;
    let out = match out {
        Some(out) => out,
        None => {
            let parent = |d: &PathBuf| d.parent().map(Path::to_path_buf).unwrap_or_default();
            let first = parent(&dirs[0]);
            if dirs.iter().any(|d| parent(d) != first) {
                bail!("the shards are in different directories: pass --out for the merged outputs");
            }
            first
        }
    };
    let shards = dirs.iter().map(|d| ShardFile::read(d)).collect::<Result<Vec<_>>>()?;
    let (header, identity, pairs) = shard::combine(shards)?;
    write_outputs(&out, &header, &pairs, identity.timings, force)
}
