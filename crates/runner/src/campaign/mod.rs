//! `ilc campaign`: the learning experiment of paper Section V, from a campaign file. This
//! module runs a campaign (its Monte Carlo runs on rayon, the progress bar, the console
//! table); the output formats are in `output`, the output directory's rules in `outdir`.

pub mod checkpoint;
pub mod config;
pub mod export;
pub mod map;
pub mod outdir;
pub mod output;
pub mod plots;
pub mod reference;
pub mod run;
pub mod stats;
pub mod stream;

use anyhow::{Context, Result, bail};
use config::CampaignConfig;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use run::{CampaignResult, FlightSummary, Trajectory};
use stats::MonteCarlo;
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The seed of campaign `i` of a Monte Carlo run: the configured seed plus `i` (campaign 0
/// is the single campaign of the same file).
pub fn campaign_seed(seed: u64, i: usize) -> u64 {
    seed.wrapping_add(i as u64)
}

/// A campaign's inputs, loaded and checked: its validated file, the learner's and the true
/// aircraft, the reference and the waypoints of its procedure.
pub struct Setup {
    /// The campaign.
    pub config: CampaignConfig,
    /// The learner's model aircraft (and the noise floor's).
    pub aircraft: ilc_bada::Aircraft,
    /// The aircraft the truth flies (`[truth.aircraft]`, else the same).
    pub truth_aircraft: ilc_bada::Aircraft,
    /// The planned reference.
    pub reference: ilc_planner::Reference,
    /// The procedure's fixes (name, along-track m).
    pub waypoints: Vec<(String, f64)>,
}

/// The campaign `config`'s (the file `file`'s) learner aircraft (`aircraft.code`) and true
/// aircraft (`[truth.aircraft]`'s, else the learner's); the errors name the key.
pub(crate) fn aircraft_of(
    config: &CampaignConfig,
    file: &Path,
) -> Result<(ilc_bada::Aircraft, ilc_bada::Aircraft)> {
    let aircraft = crate::perf::load_aircraft(config.bada_dir.as_deref(), &config.aircraft_code)
        .with_context(|| {
            format!("{}: aircraft.code = {:?}", file.display(), config.aircraft_code)
        })?;
    let truth_aircraft = match &config.truth_aircraft {
        Some(choice) => crate::perf::load_aircraft(choice.bada_dir.as_deref(), &choice.code)
            .with_context(|| {
                format!("{}: truth.aircraft.code = {:?}", file.display(), choice.code)
            })?,
        None => aircraft.clone(),
    };
    Ok((aircraft, truth_aircraft))
}

impl Setup {
    /// Loads the aircraft of `config` (the file `file`, for errors) and checks the true
    /// aircraft's mass on `reference`.
    pub fn new(
        config: CampaignConfig,
        reference: ilc_planner::Reference,
        file: &Path,
    ) -> Result<Self> {
        let waypoints = match &config.route {
            Some(route) => route.fixes.iter().map(|f| (f.name.clone(), f.along_track_m)).collect(),
            None => Vec::new(),
        };
        let (aircraft, truth_aircraft) = aircraft_of(&config, file)?;
        reference::check_aircraft(&config, &aircraft)?;
        config.validate_mass(&truth_aircraft, reference.states[0][ilc_dynamics::vertical::M])?;
        config.validate_weather(&reference)?;
        Ok(Self { config, aircraft, truth_aircraft, reference, waypoints })
    }

    /// What the outputs depend on beside the campaign file's bytes and the reference, as
    /// text for a run's fingerprint: the procedure's waypoints, the truth's course, both
    /// aircraft, the truth's weather and the learner's model (its forecast's).
    pub fn described(&self) -> String {
        // The weather file's wind and temperature as sampled along the route: what the truth
        // flies.
        let weather =
            self.config.weather.as_ref().map(|w| format!("{:?}{:?}", w.wind, w.temperature));
        // The learner's model only where a forecast makes it other than the nominal one, so
        // that the fingerprints of runs without one stay as they were.
        let learner =
            self.config.forecast.as_ref().map(|_| format!("{:?}", self.config.learner_model));
        format!(
            "{:?}{:?}{:?}{:?}{weather:?}{}",
            self.waypoints,
            self.config.truth.course,
            self.aircraft,
            self.truth_aircraft,
            learner.unwrap_or_default()
        )
    }

    /// The learner every campaign of this setup shares (which checks the update's program).
    pub fn learner(&self) -> Result<run::Learner<'_>> {
        run::Learner::new(
            &self.config,
            self.waypoints.clone(),
            &self.aircraft,
            &self.truth_aircraft,
            self.reference.clone(),
        )
    }
}

/// How `ilc campaign` runs and writes.
#[derive(Clone, Debug)]
pub struct Options {
    /// The output directory (default `target/campaigns/<name>`).
    pub out: Option<PathBuf>,
    /// Replace the outputs (and checkpoints) of an earlier run.
    pub force: bool,
    /// Continue the interrupted run whose checkpoints are in the output directory.
    pub resume: bool,
    /// Independent campaigns (seeds `seed`, `seed + 1`, ...), in parallel.
    pub seeds: usize,
    /// No progress bar.
    pub quiet: bool,
    /// Report the wall time of each update (`update_ms`); without, the outputs of a seed are
    /// the same bytes on every run and machine load.
    pub timings: bool,
}

/// Runs the campaign of `config_path` (`seeds` independent campaigns in parallel when
/// `seeds > 1`) and writes its outputs under the output directory; returns the table for
/// the terminal.
///
/// Everything is checked before the first flight: the campaign file, its reference and
/// aircraft, and the output directory, which may not hold the outputs of another run
/// unless `force` (nor an interrupted run's checkpoints unless `force` or `resume`). After
/// every flight the campaigns write a checkpoint, and campaign 0 its trajectory file; the
/// summary is written last and marks a complete run.
pub fn campaign(config_path: &Path, options: &Options) -> Result<String> {
    let Options { force, resume, seeds, quiet, timings, .. } = *options;
    if seeds == 0 {
        bail!("--seeds 0: expected at least one campaign");
    }
    if force && resume {
        bail!("--force starts over and --resume continues: pass one of them");
    }
    let config = CampaignConfig::load(config_path)?;
    if config.stream.is_some() {
        return stream::run(config, config_path, options);
    }
    let config_text = std::fs::read(config_path)
        .with_context(|| format!("{}: cannot read the campaign", config_path.display()))?;
    let out =
        options.out.clone().unwrap_or_else(|| PathBuf::from("target/campaigns").join(&config.name));
    let reference = reference::of(&config)?;
    let setup = Setup::new(config, reference, config_path)?;
    let (config, reference) = (&setup.config, &setup.reference);
    let fingerprint = checkpoint::fingerprint(
        &[&config_text, setup.described().as_bytes(), &checkpoint::this_build()?],
        reference,
        seeds,
        timings,
    );
    // Everything every campaign shares, checked before the output directory is touched.
    let learner = setup.learner()?;

    // The output directory: a new run, a replaced one, or a resumed one.
    let files = outdir::files(config, seeds);
    outdir::prepare(&out, &files, &fingerprint, options, config.flights)?;

    let progress =
        progress_bar(seeds * config.flights_flown(), format!("campaign {}", config.name), quiet);
    // Each campaign is independent and deterministic in its seed; rayon collects them in
    // order, so the outputs do not depend on the thread count. Campaign 0 writes the
    // trajectories; every campaign checkpoints after each flight.
    let runs: Vec<CampaignResult> = (0..seeds)
        .into_par_iter()
        .map(|i| {
            let seed = campaign_seed(config.seed, i);
            let state = if resume { checkpoint::load(&out, i, seed)? } else { None };
            let mut after_flight = |flight: &FlightSummary,
                                    trajectory: &Trajectory,
                                    state: &run::CampaignState| {
                if i == 0 {
                    let csv = output::trajectory_csv(reference, trajectory, config.route.as_ref());
                    let path = outdir::trajectory_path(&out, flight.j);
                    crate::output::write_new_file(&path, csv.as_bytes(), true)?;
                }
                checkpoint::save(&out, i, seed, state)
            };
            learner
                .run(seed, &progress, state, &mut after_flight)
                .with_context(|| format!("campaign {i} (seed {seed})"))
        })
        .collect::<Result<_>>()?;
    progress.finish_and_clear();
    let monte_carlo = (seeds > 1).then(|| MonteCarlo::of(&runs));
    let Some(mut result) = runs.into_iter().next() else { bail!("no campaign ran") };
    // The flights the plots draw, read back from their trajectory files.
    let last_next =
        result.flights.iter().rev().find(|f| f.summary.has_handed_reference).map(|f| f.summary.j);
    let plotted = plots::plotted_flights(result.flights.len());
    for record in &mut result.flights {
        let j = record.summary.j;
        if plotted.contains(&(j - 1)) || Some(j) == last_next {
            record.trajectory = Some(output::read_trajectory(&out, &record.summary)?);
        }
    }
    let write = |file: &str, text: &str| {
        crate::output::write_new_file(&out.join(file), text.as_bytes(), true)
    };
    write("flights.csv", &output::flights_csv(&result, timings))?;
    if let Some(mc) = &monte_carlo {
        write("monte_carlo.csv", &output::monte_carlo_csv(mc))?;
    }
    plots::write(&out, &result, monte_carlo.as_ref(), true)?;
    // On a procedure, the exports of every flight and of the reference, and the map of the
    // reference and the flights Figs. 3 and 4 draw.
    if let Some(route) = &config.route {
        let flights = result.flights.len();
        export::write_exports(config, reference, route, &out, flights)?;
        let mut tracks = vec![export::Track::of_reference(config, reference, route)];
        for i in plots::plotted_flights(flights) {
            tracks.push(export::Track::of_flight(config, &out, i + 1)?);
        }
        let map = map::Map { route, tracks: &tracks, flights, reference, wind: &config.truth.wind };
        write(map::FIGURE, &map.render()?)?;
    }
    // The summary last: its presence marks a complete campaign.
    let mut summary = output::summary_json(config, &result, monte_carlo.as_ref(), timings)?;
    if let Some(report) = export::weather_report(config, &out, result.flights.len())? {
        summary["weather"] = report;
    }
    if let Some(report) = export::forecast_report(config, reference)? {
        summary["forecast"] = report;
    }
    write("summary.json", &serde_json::to_string_pretty(&summary)?)?;
    checkpoint::finish(&out, 0..seeds)?;
    Ok(table(config, &result, monte_carlo.as_ref(), timings, &out))
}

/// The progress bar of a run of `total` flights on stderr, hidden with `quiet` or when
/// stderr is not a terminal.
pub fn progress_bar(total: usize, prefix: String, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{prefix} {bar:40} {pos}/{len} flights {elapsed}")
    {
        bar.set_style(style);
    }
    bar.set_prefix(prefix);
    bar
}

/// The console table: per flight e_w, its ratio to the noise floor, the final altitude
/// error, the fuel and the update's status; with a Monte Carlo run, its bands of e_w.
fn table(
    config: &CampaignConfig,
    result: &CampaignResult,
    monte_carlo: Option<&MonteCarlo>,
    timings: bool,
    out: &Path,
) -> String {
    let floor = &result.achievable_floor;
    let mut table = format!(
        "campaign {}: {} flights, noise floor e_w = {:.3}, achievable floor e_w = {:.3}{}\n flight   e_w      e_w/noise  e_w/achv  final alt err m  fuel kg  update\n",
        config.name,
        result.flights.len(),
        result.noise_floor,
        floor.mean,
        if floor.converged() { "" } else { " (NOT CONVERGED)" },
    );
    for f in result.flights.iter().map(|f| &f.summary) {
        let achievable = floor.of_flight(f.j);
        let _ = writeln!(
            table,
            " {:>6}  {:>8.3}  {:>9.2}  {:>8.2}  {:>15.1}  {:>7.1}  {}{}",
            f.j,
            f.weighted_error,
            f.weighted_error / result.noise_floor,
            f.weighted_error / achievable,
            f.final_alt_error_m,
            f.fuel_kg,
            f.update_status,
            if timings { format!(" ({:.0} ms)", f.update_ms) } else { String::new() }
        );
    }
    if let Some(mc) = monte_carlo {
        let _ = writeln!(
            table,
            "Monte Carlo over {} campaigns (seeds {}..): noise floor mean {:.3}, achievable floor mean {:.3}{}\n flight   e_w mean  10 %      90 %      /noise  /achv",
            mc.seeds,
            config.seed,
            mc.noise_floor.mean,
            mc.achievable_floor.mean,
            if mc.achievable_floor_converged { "" } else { " (NOT CONVERGED)" },
        );
        for f in &mc.flights {
            let e = f.weighted_error;
            let _ = writeln!(
                table,
                " {:>6}  {:>8.3}  {:>8.3}  {:>8.3}  {:>6.2}  {:>5.2}",
                f.j,
                e.mean,
                e.p10,
                e.p90,
                e.mean / mc.noise_floor.mean,
                e.mean / f.achievable_floor.mean
            );
        }
    }
    let _ = writeln!(table, "outputs: {}", out.display());
    table
}
