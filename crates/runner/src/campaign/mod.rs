//! `ilc campaign`: the learning experiment of paper Section V, from a campaign file.

pub mod config;
pub mod plots;
pub mod run;
pub mod stats;

use crate::output;
use anyhow::{Context, Result, bail};
use config::CampaignConfig;
use ilc_dynamics::vertical::NX;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use run::CampaignResult;
use serde_json::json;
use stats::MonteCarlo;
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

const STATE_NAMES: [&str; NX] = ["tas_m_s", "gamma_rad", "x_m", "h_m", "mass_kg"];

/// `flights.csv`: one row per flight.
fn flights_csv(result: &CampaignResult) -> String {
    let mut out = String::from("j,weighted_error,final_alt_error_m,fuel_kg");
    for name in STATE_NAMES {
        let _ = write!(out, ",rms_{name},max_abs_{name}");
    }
    for (name, _) in &result.waypoints {
        let _ = write!(out, ",time_error_{name}_s");
    }
    out.push_str(",update_status,update_iterations,update_ms,envelope_events,stopped\n");
    for f in &result.flights {
        let _ = write!(out, "{},{},{},{}", f.j, f.weighted_error, f.final_alt_error_m, f.fuel_kg);
        for i in 0..NX {
            let _ = write!(out, ",{},{}", f.rms[i], f.max_abs[i]);
        }
        for (name, _) in &result.waypoints {
            let error = f.waypoint_time_errors_s.iter().find(|(n, _)| n == name).map(|(_, e)| *e);
            let _ = write!(out, ",{}", error.map_or_else(String::new, |e| e.to_string()));
        }
        let _ = writeln!(
            out,
            ",{},{},{},{},{}",
            f.update_status,
            f.update_iterations,
            f.update_ms,
            f.envelope_events.len(),
            f.stopped.as_deref().unwrap_or("")
        );
    }
    out
}

/// `trajectories/flight_<j>.csv`: the flight's true and measured states, applied inputs, the
/// reference it tracked and the reference handed to the next aircraft.
fn trajectory_csv(result: &CampaignResult, j: usize) -> String {
    let f = &result.flights[j - 1];
    let r = &result.reference;
    let mut out = String::from("t_s");
    for prefix in ["true", "measured", "reference", "next_reference"] {
        for name in STATE_NAMES {
            let _ = write!(out, ",{prefix}_{name}");
        }
    }
    out.push_str(",thrust_n,cl,reference_thrust_n,reference_cl\n");
    for k in 0..f.true_states.len() {
        let _ = write!(out, "{}", k as f64 * r.dt_s);
        let blank = [f64::NAN; NX];
        let measured = f.measured.get(k).unwrap_or(&blank);
        let next = match (&f.next_reference, k) {
            (Some(next), k) if k > 0 => next[k - 1],
            _ => r.states[k],
        };
        for row in [&f.true_states[k], measured, &r.states[k], &next] {
            for v in row {
                let _ = write!(out, ",{v}");
            }
        }
        let input = f.applied_inputs.get(k).map_or([f64::NAN; 2], |u| *u);
        let planned = r.inputs.get(k).map_or([f64::NAN; 2], |u| *u);
        let _ = writeln!(out, ",{},{},{},{}", input[0], input[1], planned[0], planned[1]);
    }
    out
}

fn summary_json(config: &CampaignConfig, result: &CampaignResult) -> serde_json::Value {
    let flights: Vec<_> = result
        .flights
        .iter()
        .map(|f| {
            json!({
                "j": f.j,
                "weighted_error": f.weighted_error,
                "final_alt_error_m": f.final_alt_error_m,
                "fuel_kg": f.fuel_kg,
                "update_status": f.update_status,
                "update_iterations": f.update_iterations,
                "update_ms": f.update_ms,
                "rms": STATE_NAMES.iter().zip(f.rms).map(|(n, v)| (n.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
                "max_abs": STATE_NAMES.iter().zip(f.max_abs).map(|(n, v)| (n.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
                "waypoint_time_errors_s": f.waypoint_time_errors_s.iter().map(|(n, e)| (n.clone(), json!(e))).collect::<serde_json::Map<_, _>>(),
                "envelope_events": f.envelope_events,
                "stopped": f.stopped,
            })
        })
        .collect();
    json!({
        "name": config.name,
        "seed": config.seed,
        "flight_mode": match config.mode {
            config::FlightMode::Feedforward => "feedforward",
            config::FlightMode::Reference { .. } => "reference",
        },
        "noise_floor": result.noise_floor,
        "noise_floor_flights": result.noise_floor_flights,
        "reference": {"source": config.reference.to_string(), "samples": result.reference.inputs.len(), "dt_s": result.reference.dt_s},
        "flights": flights,
    })
}

/// `monte_carlo.csv`: per flight, the mean and 10/90 % band of e_w and the final altitude
/// error over the campaigns.
fn monte_carlo_csv(mc: &MonteCarlo) -> String {
    let mut out = String::from(
        "j,weighted_error_mean,weighted_error_p10,weighted_error_p90,final_alt_error_m_mean,\
         final_alt_error_m_p10,final_alt_error_m_p90,fuel_kg_mean,fuel_kg_p10,fuel_kg_p90\n",
    );
    for f in &mc.flights {
        let (e, a, q) = (f.weighted_error, f.final_alt_error_m, f.fuel_kg);
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{}",
            f.j, e.mean, e.p10, e.p90, a.mean, a.p10, a.p90, q.mean, q.p10, q.p90
        );
    }
    out
}

/// The seed of campaign `i` of a Monte Carlo run: the configured seed plus `i` (campaign 0
/// is the single campaign of the same file).
pub fn campaign_seed(seed: u64, i: usize) -> u64 {
    seed.wrapping_add(i as u64)
}

/// Runs the campaign of `config_path` (`seeds` independent campaigns in parallel when
/// `seeds > 1`) and writes its outputs under `out` (default `target/campaigns/<name>`);
/// returns the table for the terminal.
pub fn campaign(
    config_path: &Path,
    out: Option<PathBuf>,
    force: bool,
    seeds: usize,
    quiet: bool,
) -> Result<String> {
    if seeds == 0 {
        bail!("--seeds 0: expected at least one campaign");
    }
    let config = CampaignConfig::load(config_path)?;
    let out = out.unwrap_or_else(|| PathBuf::from("target/campaigns").join(&config.name));
    let summary_path = out.join("summary.json");
    if summary_path.exists() && !force {
        bail!("{} exists; pass --force to replace the campaign's outputs", summary_path.display());
    }
    let waypoints = match &config.procedure_file {
        Some(path) => crate::procedure::load(path)?
            .route()
            .fixes
            .iter()
            .map(|f| (f.name.clone(), f.along_track_m))
            .collect(),
        None => Vec::new(),
    };
    // Each campaign is independent and deterministic in its seed; rayon collects them in
    // order, so the outputs do not depend on the thread count.
    let reference = run::PlannedReference::of(&config.reference)?;
    let aircraft = crate::perf::load_aircraft(config.bada_dir.as_deref(), &config.aircraft_code)?;
    let total = (seeds * (config.flights + config.noise_floor_flights)) as u64;
    let progress = if quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::new(total);
        if let Ok(style) =
            ProgressStyle::with_template("{prefix} {bar:40} {pos}/{len} flights {elapsed}")
        {
            bar.set_style(style);
        }
        bar.set_prefix(format!("campaign {}", config.name));
        bar
    };
    let mut runs: Vec<CampaignResult> = (0..seeds)
        .into_par_iter()
        .map(|i| {
            run::run(
                &config,
                waypoints.clone(),
                campaign_seed(config.seed, i),
                &aircraft,
                reference.clone(),
                &progress,
            )
        })
        .collect::<Result<_>>()?;
    progress.finish_and_clear();
    let monte_carlo = (seeds > 1).then(|| MonteCarlo::of(&runs));
    runs.truncate(1);
    let Some(result) = runs.pop() else { bail!("no campaign ran") };
    let trajectories = out.join("trajectories");
    std::fs::create_dir_all(&trajectories)
        .with_context(|| format!("creating {}", trajectories.display()))?;
    for f in &result.flights {
        let path = trajectories.join(format!("flight_{}.csv", f.j));
        output::write_new_file(&path, trajectory_csv(&result, f.j).as_bytes(), force)?;
    }
    output::write_new_file(&out.join("flights.csv"), flights_csv(&result).as_bytes(), force)?;
    if let Some(mc) = &monte_carlo {
        output::write_new_file(
            &out.join("monte_carlo.csv"),
            monte_carlo_csv(mc).as_bytes(),
            force,
        )?;
    }
    plots::write(&out, &result, monte_carlo.as_ref(), force)?;
    // The summary last: its presence marks a complete campaign.
    let mut summary = summary_json(&config, &result);
    if let Some(mc) = &monte_carlo {
        summary["monte_carlo"] = serde_json::to_value(mc)?;
    }
    let summary = serde_json::to_string_pretty(&summary)?;
    output::write_new_file(&summary_path, summary.as_bytes(), force)?;
    let mut table = format!(
        "campaign {}: {} flights, noise floor e_w = {:.3}\n flight   e_w      e_w/floor  final alt err m  fuel kg  update\n",
        config.name,
        result.flights.len(),
        result.noise_floor
    );
    for f in &result.flights {
        let _ = writeln!(
            table,
            " {:>6}  {:>8.3}  {:>9.2}  {:>15.1}  {:>7.1}  {} ({:.0} ms)",
            f.j,
            f.weighted_error,
            f.weighted_error / result.noise_floor,
            f.final_alt_error_m,
            f.fuel_kg,
            f.update_status,
            f.update_ms
        );
    }
    if let Some(mc) = &monte_carlo {
        let _ = writeln!(
            table,
            "Monte Carlo over {} campaigns (seeds {}..): noise floor mean {:.3}\n flight   e_w mean  10 %      90 %",
            mc.seeds, config.seed, mc.noise_floor.mean
        );
        for f in &mc.flights {
            let e = f.weighted_error;
            let _ = writeln!(table, " {:>6}  {:>8.3}  {:>8.3}  {:>8.3}", f.j, e.mean, e.p10, e.p90);
        }
    }
    let _ = writeln!(table, "outputs: {}", out.display());
    Ok(table)
}
