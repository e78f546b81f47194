//! A departure stream (`[stream]` in the campaign file): each flight is a new aircraft, with
//! its own take-off mass, its own type (`stream.codes`: its data set, of `[aircraft]` or of a
//! `[[stream.types]]`), its own fuel-optimal plan for that mass and its own truth around the
//! fleet's, and the learners of `stream.learners` fly the same aircraft side by side on the
//! same per-flight noise (common random numbers):
//!
//! - `none`: every aircraft flies its own plan;
//! - `iteration`: the paper's learner, each aircraft the next iteration of one system, its
//!   state carried from aircraft to aircraft by [`Learner::carried`] (matched by time sample).
//!
//! Every aircraft is drawn from the campaign file's `seed` alone ([`aircraft`]), so aircraft
//! `j` is the same in every campaign of a Monte Carlo run: the campaigns differ in their
//! noise and drift, and the per-aircraft means and bands compare like with like. Each
//! aircraft is judged against its own achievable floor ([`Learner::flight_floor`]).

use super::config::{CampaignConfig, ReferenceSource, StreamLearner, StreamMasses, StreamType};
use super::run::transfer::{self, TransferState};
use super::run::{AchievableFloor, FlightRecord, FlightSummary, Learner, Trajectory};
use super::stats::{Band, MonteCarlo, Run};
use super::{Options, campaign_seed, checkpoint, outdir, output, plots, progress_bar};
use anyhow::{Context, Result, bail};
use ilc_atmosphere::units::KT_M_S;
use ilc_planner::{Plan, PlanSettings, Reference};
use ilc_sim::splitmix64;
use rand_distr::{Distribution, StandardNormal, StandardUniform};
use rand_pcg::Pcg64;
use rand_pcg::rand_core::SeedableRng;
use rayon::prelude::*;
use serde_json::json;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How far above its minimum clean speed `C_v_min V_stall` an aircraft's gate is planned,
/// kt, where the planner file's gate speed is slower: the gate state varies from flight to
/// flight by `noise.initial_state_std` (2.5 m/s, about 5 kt, in the realistic campaigns), and
/// a gate on the minimum speed would start half the flights below it.
pub const GATE_SPEED_MARGIN_KT: f64 = 5.0;

/// The salt of the aircraft's draws (`seed ^ salt ^ j`), apart from every flight's noise.
const AIRCRAFT_SEED_SALT: u64 = 0x7374_7265_616d_6163;

/// One aircraft of a stream, as drawn: what its load sheet says and what it is.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamAircraft {
    /// Its place in the stream, from 1 (its flight `j`).
    pub j: usize,
    /// Its type, an index into `stream.types` (0: the campaign's `[aircraft]`).
    pub aircraft_type: usize,
    /// Its type's BADA code.
    pub code: String,
    /// The load sheet's take-off mass, kg: the learner plans for it.
    pub mass_kg: f64,
    /// The true take-off mass, kg: the load sheet's plus the fleet's `truth.mass_offset_kg`
    /// plus the load sheet's error.
    pub true_mass_kg: f64,
    /// The true thrust factor: the fleet's times `1 + thrust_factor_std * w`.
    pub thrust_factor: f64,
    /// The true drag factor: the fleet's times `1 + drag_factor_std * w`.
    pub drag_factor: f64,
}

/// The aircraft of `config`'s stream, drawn from the file's `seed` (each aircraft from its own
/// generator, so that aircraft `j` does not depend on the others' draws). `None` without a
/// stream.
pub fn aircraft(config: &CampaignConfig) -> Option<Vec<StreamAircraft>> {
    let stream = config.stream.as_ref()?;
    let truth = &config.truth;
    Some(
        (1..=config.flights)
            .map(|j| {
                let mut rng =
                    Pcg64::seed_from_u64(splitmix64(config.seed ^ AIRCRAFT_SEED_SALT ^ j as u64));
                // Always the four draws, in this order, whichever are used.
                let uniform: f64 = StandardUniform.sample(&mut rng);
                let w: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(&mut rng));
                let aircraft_type = stream.type_of[j - 1];
                let own = &stream.types[aircraft_type];
                let mass_kg = match &stream.masses {
                    StreamMasses::Listed(masses) => masses[j - 1],
                    // In the aircraft's type's range (loading gives each type one where the
                    // masses are drawn; the campaign's type's is `stream.mass_kg`).
                    StreamMasses::Uniform { min_kg, max_kg } => {
                        let [min_kg, max_kg] = own.mass_kg.unwrap_or([*min_kg, *max_kg]);
                        min_kg + uniform * (max_kg - min_kg)
                    }
                };
                StreamAircraft {
                    j,
                    aircraft_type,
                    code: own.code.clone(),
                    mass_kg,
                    true_mass_kg: mass_kg
                        + truth.mass_offset_kg
                        + stream.load_sheet_error_kg * w[2],
                    thrust_factor: truth.thrust_factor * (1.0 + stream.thrust_factor_std * w[0]),
                    drag_factor: truth.drag_factor * (1.0 + stream.drag_factor_std * w[1]),
                }
            })
            .collect(),
    )
}

/// An aircraft's plan: its fuel-optimal climb for its load-sheet mass, from its gate.
#[derive(Clone, Debug)]
pub struct PlannedAircraft {
    /// The aircraft.
    pub aircraft: StreamAircraft,
    /// Its gate's calibrated airspeed, m/s: the planner file's, or [`GATE_SPEED_MARGIN_KT`]
    /// above the aircraft's minimum speed where that is faster.
    pub gate_cas_m_s: f64,
    /// Its reference on the learner's grid.
    pub reference: Reference,
    /// The plan's fuel, kg.
    pub plan_fuel_kg: f64,
    /// The plan's SQP iterations.
    pub plan_iterations: usize,
    /// The plan's wall time, ms (the failed warm start's included).
    pub plan_ms: f64,
    /// How the plan started.
    pub warm_start: WarmStart,
}

/// How an aircraft's plan started.
#[derive(Clone, Debug, PartialEq)]
pub enum WarmStart {
    /// The first aircraft: from the schedule climb.
    First,
    /// From the plan of the earlier aircraft `from` (its `j`), the nearest in mass.
    Converged { from: usize },
    /// From the schedule climb after the warm start from the previous plan failed (why).
    Failed(String),
}

impl WarmStart {
    /// As `summary.json` gives it.
    fn describe(&self) -> String {
        match self {
            Self::First => "cold: the first aircraft".into(),
            Self::Converged { from } => format!("warm: from aircraft {from}'s plan"),
            Self::Failed(why) => format!("cold: the warm start {why}"),
        }
    }
}

/// Plans every aircraft of the stream in the learner's model, its type's data set
/// (`models`, per type of `stream.types`), each warm-started ([`ilc_planner::plan_from`])
/// from the plan of the earlier aircraft of its type nearest in mass
/// ([`ilc_planner::nearest_in_mass`]), the first of a type from the schedule climb. A plan
/// that fails or does not converge is an error naming the aircraft, and so is a type's own
/// planner configuration whose `[aircraft]` is another data set.
pub fn plan(
    config: &CampaignConfig,
    stream: &[StreamAircraft],
    models: &[ilc_bada::Aircraft],
) -> Result<Vec<PlannedAircraft>> {
    let ReferenceSource::Plan(path) = &config.reference else {
        bail!("a stream plans its aircraft: expected `reference.plan`");
    };
    let types = config.stream.as_ref().map_or(&[][..], |s| &s.types[..]);
    if models.len() != types.len() {
        bail!("{} data sets for the stream's {} types", models.len(), types.len());
    }
    // Per type: its planner configuration's file, settings, step and problem, flown by the
    // type's data set.
    let mut problems = Vec::with_capacity(types.len());
    let mut stream_dt_s = None;
    for (t, (kind, model)) in types.iter().zip(models).enumerate() {
        let own = if t == 0 { Some(path) } else { kind.plan.as_ref() };
        let file = own.unwrap_or(path);
        let (plan_config, mut problem) = crate::plan::load_problem(file)?;
        if own.is_some() {
            let whose = match t {
                0 => "the campaign's aircraft.code".to_owned(),
                t => format!("stream.types[{}]'s code {:?}", t - 1, kind.code),
            };
            super::reference::plans_for(file, &problem.model.aircraft, model, &whose)?;
        }
        // The learners carry their state by time sample from one aircraft to the next.
        let dt_s = *stream_dt_s.get_or_insert(plan_config.dt_s);
        if plan_config.dt_s != dt_s {
            bail!(
                "{}: reference.dt_s = {} s, the reference plan's {dt_s} s: expected every type's \
                 plan on the stream's step (the learners carry their state by time sample)",
                file.display(),
                plan_config.dt_s
            );
        }
        problem.model.aircraft = model.clone();
        problem.model.params = config.learner_model.clone();
        let settings =
            PlanSettings { intervals: plan_config.intervals, sqp: plan_config.sqp.clone() };
        problems.push((file.display().to_string(), settings, problem));
    }
    let dt_s = stream_dt_s.context("a stream has a type")?;
    // Every plan so far, per type, in the order of `planned`.
    let mut earlier: Vec<Vec<Plan>> = vec![Vec::new(); types.len()];
    let mut planned: Vec<PlannedAircraft> = Vec::with_capacity(stream.len());
    for aircraft in stream {
        let j = aircraft.j;
        let t = aircraft.aircraft_type;
        let (file, settings, problem) = &problems[t];
        let (problem, gate_cas_m_s) =
            problem.clone().at_mass(aircraft.mass_kg, GATE_SPEED_MARGIN_KT * KT_M_S);
        let start = Instant::now();
        // Warm from the nearest earlier plan in mass; where that fails to converge, cold
        // from the schedule climb, as the first aircraft.
        let warm = match ilc_planner::nearest_in_mass(&earlier[t], aircraft.mass_kg) {
            Some((k, from)) => {
                // The k-th plan of this type is its k-th aircraft's.
                let from_j = planned
                    .iter()
                    .filter(|p| p.aircraft.aircraft_type == t)
                    .nth(k)
                    .map(|p| p.aircraft.j)
                    .context("the warm start's aircraft")?;
                Some((from_j, ilc_planner::plan_from(problem.clone(), settings, from)))
            }
            None => None,
        };
        let (plan, warm_start) = match warm {
            Some((from, Ok(plan))) if plan.converged => (Ok(plan), WarmStart::Converged { from }),
            Some((_, failed)) => {
                let why = match failed {
                    Ok(plan) => format!(
                        "did not converge after {} SQP iterations ({})",
                        plan.iterations, plan.message
                    ),
                    Err(e) => format!("{e:#}"),
                };
                (ilc_planner::plan(problem, settings), WarmStart::Failed(why))
            }
            None => (ilc_planner::plan(problem, settings), WarmStart::First),
        };
        let plan = plan.with_context(|| {
            format!(
                "{file}: the plan of aircraft {j} ({}, {:.0} kg)",
                aircraft.code, aircraft.mass_kg
            )
        })?;
        let plan_ms = start.elapsed().as_secs_f64() * 1e3;
        if !plan.converged {
            bail!(
                "{file}: the plan of aircraft {j} ({}, {:.0} kg) did not converge after {} SQP \
                 iterations ({}); the stream does not start",
                aircraft.code,
                aircraft.mass_kg,
                plan.iterations,
                plan.message
            );
        }
        let (reference, _) = plan
            .reference(dt_s)
            .with_context(|| format!("{file}: the reference of aircraft {j}"))?;
        planned.push(PlannedAircraft {
            aircraft: aircraft.clone(),
            gate_cas_m_s,
            reference,
            plan_fuel_kg: plan.fuel_kg,
            plan_iterations: plan.iterations,
            plan_ms,
            warm_start,
        });
        earlier[t].push(plan);
    }
    Ok(planned)
}

/// The campaign of aircraft `a` alone: the stream's, with the aircraft's own truth.
fn aircraft_config(config: &CampaignConfig, a: &StreamAircraft) -> CampaignConfig {
    let mut own = config.clone();
    own.truth.thrust_factor = a.thrust_factor;
    own.truth.drag_factor = a.drag_factor;
    own.truth.mass_offset_kg = a.true_mass_kg - a.mass_kg;
    own
}

/// Per type of the stream of `config` (the file `config_path`), the learner's data set and
/// the truth's: the type's own, or for the campaign's type `[truth.aircraft]` where the file
/// gives one (loading refuses it in a mixed stream).
pub fn type_models(
    config: &CampaignConfig,
    config_path: &Path,
) -> Result<(Vec<ilc_bada::Aircraft>, Vec<ilc_bada::Aircraft>)> {
    let file = config_path.display();
    // The campaign's type is its `[aircraft]` (and `[truth.aircraft]`), as a campaign's.
    let (model, truth) = super::aircraft_of(config, config_path)?;
    let (mut models, mut truths) = (vec![model], vec![truth]);
    let types = config.stream.as_ref().map_or(&[][..], |s| &s.types[..]);
    for (i, kind) in types.iter().enumerate().skip(1) {
        let model = crate::perf::load_aircraft(kind.bada_dir.as_deref(), &kind.code)
            .with_context(|| format!("{file}: stream.types[{}].code = {:?}", i - 1, kind.code))?;
        truths.push(model.clone());
        models.push(model);
    }
    Ok((models, truths))
}

/// One campaign of the stream: every learner's flights, and each aircraft's achievable floor.
struct StreamCampaign {
    learners: Vec<Vec<FlightRecord>>,
    floor: AchievableFloor,
    /// The transfer learner's estimate after the last aircraft, if it flew.
    transfer: Option<TransferState>,
}

/// Runs the stream of `config` (the file `config_path`) and writes its outputs; returns the
/// console table. Everything is checked and planned before the output directory is touched.
pub fn run(config: CampaignConfig, config_path: &Path, options: &Options) -> Result<String> {
    let Options { resume, seeds, quiet, timings, .. } = *options;
    let Some(stream) = &config.stream else { bail!("{}: no [stream]", config_path.display()) };
    let file = config_path.display();
    let out =
        options.out.clone().unwrap_or_else(|| PathBuf::from("target/campaigns").join(&config.name));
    let drawn = aircraft(&config).context("the stream's aircraft")?;
    let (models, truths) = type_models(&config, config_path)?;
    // Every aircraft's masses within the limits before any is planned.
    for a in &drawn {
        let truth_aircraft = &truths[a.aircraft_type];
        let (m_min, m_max) = (truth_aircraft.minimum_mass_kg(), truth_aircraft.maximum_mass_kg());
        let (planned, true_mass) = (a.mass_kg, a.true_mass_kg);
        if !(m_min..=m_max).contains(&true_mass) || !(m_min..=m_max).contains(&planned) {
            return Err(config.stream_mass_error(
                a.j,
                format!(
                    "{}: load sheet {planned:.1} kg, true {true_mass:.1} kg \
                     (truth.mass_offset_kg and the load sheet's error): expected both within \
                     the mass limits [{m_min}, {m_max}] kg of {}",
                    a.code, truth_aircraft.opf.code
                ),
            ));
        }
    }
    let started = Instant::now();
    let planned = plan(&config, &drawn, &models)?;
    let planning_s = started.elapsed().as_secs_f64();
    let waypoints: Vec<(String, f64)> = match &config.route {
        Some(route) => route.fixes.iter().map(|f| (f.name.clone(), f.along_track_m)).collect(),
        None => Vec::new(),
    };
    let configs: Vec<CampaignConfig> =
        planned.iter().map(|p| aircraft_config(&config, &p.aircraft)).collect();
    let started = Instant::now();
    let learners = planned
        .iter()
        .zip(&configs)
        .map(|(p, own)| {
            let j = p.aircraft.j;
            own.validate_weather(&p.reference)?;
            let t = p.aircraft.aircraft_type;
            Learner::new(own, waypoints.clone(), &models[t], &truths[t], p.reference.clone())
                .with_context(|| format!("the learner of aircraft {j}"))
        })
        .collect::<Result<Vec<Learner<'_>>>>()?;
    let linearization_s = started.elapsed().as_secs_f64();

    let files = files(&config, &stream.learners, seeds);
    // The run's fingerprint: the file, what it names, the build, and every aircraft's plan.
    let config_text =
        std::fs::read(config_path).with_context(|| format!("{file}: cannot read the campaign"))?;
    let described = format!(
        "{:?}{:?}{:?}{:?}{:?}",
        waypoints,
        config.truth.course,
        models,
        truths,
        planned
            .iter()
            .map(|p| (&p.aircraft, &p.reference.states, &p.reference.inputs))
            .collect::<Vec<_>>()
    );
    let fingerprint = checkpoint::fingerprint(
        &[&config_text, described.as_bytes(), &checkpoint::this_build()?],
        &planned[0].reference,
        seeds,
        timings,
    );
    outdir::prepare(&out, &files, &fingerprint, options, config.flights)?;
    for kind in &stream.learners {
        let names: Vec<String> = (1..=config.flights).map(|j| format!("flight_{j}.csv")).collect();
        let dir = out.join("trajectories").join(kind.name());
        crate::output::remove_stale_temporaries(&dir, &names)?;
    }
    let pairs = seeds * stream.learners.len();
    checkpoint::remove_temporaries(&out, 0..pairs)?;

    let flights = config.flights;
    let total = seeds * flights * (stream.learners.len() + config.noise_floor_flights);
    let progress = progress_bar(total, format!("stream {}", config.name), quiet);
    let flying = Instant::now();
    let floor_s = std::sync::Mutex::new(0.0);
    let learner_s = std::sync::Mutex::new(vec![0.0; stream.learners.len()]);
    let campaigns: Vec<StreamCampaign> = (0..seeds)
        .into_par_iter()
        .map(|i| {
            let seed = campaign_seed(config.seed, i);
            let mut runs = Vec::with_capacity(stream.learners.len());
            let mut transfer = None;
            for (l, &kind) in stream.learners.iter().enumerate() {
                // Each learner of each campaign checkpoints as a campaign of its own.
                let pair = i * stream.learners.len() + l;
                let context = || format!("campaign {i} (seed {seed}), learner {}", kind.name());
                let mut state = if resume {
                    checkpoint::load(&out, pair, seed).with_context(context)?
                } else {
                    None
                };
                let mut records: Vec<FlightSummary> =
                    state.as_ref().map(|s| s.records.clone()).unwrap_or_default();
                if records.len() > flights {
                    bail!("{}: the checkpoint has more flights than the stream", context());
                }
                progress.inc(records.len() as u64);
                let started = Instant::now();
                for (learner, p) in learners.iter().zip(&planned).skip(records.len()) {
                    let j = p.aircraft.j;
                    let (trajectory, mut after) = match (kind, state) {
                        (StreamLearner::Transfer, state) => learner.transfer_flight(
                            seed,
                            j,
                            state,
                            (p.aircraft.aircraft_type, stream.types.len()),
                        ),
                        (StreamLearner::None, _) | (_, None) => {
                            learner.stream_flight(seed, j, None)
                        }
                        (StreamLearner::Iteration, Some(s)) => {
                            learner.stream_flight(seed, j, Some(learner.carried(s)?))
                        }
                    }
                    .with_context(context)?;
                    let summary = after.records.last().cloned().context("the flight's record")?;
                    if i == 0 {
                        write_trajectory(&out, kind, &p.reference, &trajectory, &summary, &config)?;
                    }
                    // The state carries the learner's records, every aircraft's (`none`
                    // starts each from nothing): its checkpoint resumes them.
                    records.push(summary);
                    after.records = records.clone();
                    checkpoint::save(&out, pair, seed, &after).with_context(context)?;
                    state = Some(after);
                    progress.inc(1);
                }
                if let Ok(mut s) = learner_s.lock() {
                    s[l] += started.elapsed().as_secs_f64();
                }
                if kind == StreamLearner::Transfer {
                    transfer = state.and_then(|s| s.transfer);
                }
                let records =
                    records.into_iter().map(|summary| FlightRecord { summary, trajectory: None });
                let records: Vec<FlightRecord> = records.collect();
                runs.push(records);
            }
            let started = Instant::now();
            let mut per_flight = Vec::with_capacity(flights);
            let mut solves = Vec::with_capacity(flights);
            let mut noisy = Vec::with_capacity(flights);
            let mut without_margin = Vec::with_capacity(flights);
            for (learner, p) in learners.iter().zip(&planned) {
                let (solve, e_w, without) = learner
                    .flight_floor(seed, p.aircraft.j, &progress)
                    .with_context(|| format!("campaign {i} (seed {seed})"))?;
                per_flight.push(super::run::mean_of(&e_w));
                solves.push(solve);
                noisy.push(e_w);
                without_margin.push(without);
            }
            if let Ok(mut s) = floor_s.lock() {
                *s += started.elapsed().as_secs_f64();
            }
            let floor = AchievableFloor {
                mean: super::run::mean_of(&per_flight),
                per_flight,
                solves,
                flights: noisy,
                without_margin,
            };
            Ok(StreamCampaign { learners: runs, floor, transfer })
        })
        .collect::<Result<_>>()?;
    progress.finish_and_clear();
    let wall_s = flying.elapsed().as_secs_f64();
    let floor_cpu_s = floor_s.into_inner().unwrap_or(f64::NAN);
    let learner_cpu_s = learner_s.into_inner().unwrap_or_default();

    let write = |name: &str, text: &str| {
        crate::output::write_new_file(&out.join(name), text.as_bytes(), true)
    };
    let mut learners_json = serde_json::Map::new();
    let mut table = format!(
        "stream {}: {flights} aircraft, {seeds} campaign{}; e_w / achievable floor per \
         aircraft (mean over campaigns)\n   j  type    mass t  floor    ",
        config.name,
        if seeds == 1 { "" } else { "s" }
    );
    for kind in &stream.learners {
        let _ = write!(table, "  {:>9}", kind.name());
    }
    table.push('\n');
    // Each aircraft's floor over the campaigns.
    let floors: Vec<Band> =
        (0..flights).map(|k| Band::of(campaigns.iter().map(|c| c.floor.per_flight[k]))).collect();
    let mut ratios_of = Vec::new();
    let mut curves = Vec::new();
    for (l, kind) in stream.learners.iter().enumerate() {
        let runs: Vec<Run<'_>> = campaigns
            .iter()
            .map(|c| Run {
                flights: &c.learners[l],
                noise_floor: f64::NAN,
                achievable_floor: &c.floor,
            })
            .collect();
        let first = &campaigns[0];
        write(
            &format!("flights-{}.csv", kind.name()),
            &output::flights_csv_of(
                &first.learners[l],
                f64::NAN,
                &first.floor,
                &waypoints,
                timings,
            ),
        )?;
        let monte_carlo = (seeds > 1).then(|| MonteCarlo::of_runs(&runs));
        if let Some(mc) = &monte_carlo {
            write(&format!("monte_carlo-{}.csv", kind.name()), &output::monte_carlo_csv(mc))?;
        }
        // Per aircraft, the mean over the campaigns of its e_w over its own floor.
        let ratios: Vec<Band> = (0..flights)
            .map(|k| {
                Band::of(
                    campaigns
                        .iter()
                        .map(|c| c.learners[l][k].summary.weighted_error / c.floor.per_flight[k]),
                )
            })
            .collect();
        let flights_json: Vec<serde_json::Value> = first.learners[l]
            .iter()
            .zip(&planned)
            .zip(&ratios)
            .map(|((record, p), ratio)| {
                let mut value =
                    output::flight_json(&record.summary, f64::NAN, &first.floor, timings);
                value["code"] = json!(p.aircraft.code);
                value["mass_kg"] = json!(p.aircraft.mass_kg);
                value["true_mass_kg"] = json!(p.aircraft.true_mass_kg);
                value["e_w_over_achievable_floor_monte_carlo"] = json!(ratio);
                value
            })
            .collect();
        let mut learner = json!({ "flights": flights_json });
        if let Some(mc) = &monte_carlo {
            learner["monte_carlo"] = serde_json::to_value(mc)?;
            if !timings && let Some(flights) = learner["monte_carlo"]["flights"].as_array_mut() {
                for f in flights {
                    f["update_ms"] = serde_json::Value::Null;
                }
            }
        }
        learners_json.insert(kind.name().to_owned(), learner);
        let mean_error = (0..flights)
            .map(|k| {
                Band::of(campaigns.iter().map(|c| c.learners[l][k].summary.weighted_error)).mean
            })
            .collect();
        curves.push((kind.name().to_owned(), mean_error));
        ratios_of.push(ratios);
    }
    for (k, p) in planned.iter().enumerate() {
        let _ = write!(
            table,
            " {:>3}  {:<6}  {:>6.2}  {:>7.3}  ",
            p.aircraft.j,
            p.aircraft.code,
            p.aircraft.mass_kg / 1e3,
            floors[k].mean
        );
        for ratios in &ratios_of {
            let _ = write!(table, "  {:>9.2}", ratios[k].mean);
        }
        table.push('\n');
    }
    let aircraft_json: Vec<serde_json::Value> = planned
        .iter()
        .map(|p| {
            let a = &p.aircraft;
            json!({
                "j": a.j,
                "code": a.code,
                "mass_kg": a.mass_kg,
                "true_mass_kg": a.true_mass_kg,
                "thrust_factor": a.thrust_factor,
                "drag_factor": a.drag_factor,
                "gate_cas_kt": p.gate_cas_m_s / KT_M_S,
                "samples": p.reference.inputs.len(),
                "plan_fuel_kg": p.plan_fuel_kg,
                "plan_iterations": p.plan_iterations,
                "plan_start": p.warm_start.describe(),
                "plan_ms": if timings { json!(p.plan_ms) } else { serde_json::Value::Null },
            })
        })
        .collect();
    let floors_json: Vec<serde_json::Value> = (0..flights)
        .map(|k| {
            json!({
                "j": k + 1,
                "achievable_floor": floors[k],
                "converged": campaigns.iter().all(|c| c.floor.solves[k].converged),
                // The campaigns in which the floor's speed margin bound (`FloorMargin`).
                "speed_margin_bound": campaigns
                    .iter()
                    .filter(|c| c.floor.solves[k].margin.as_ref().is_some_and(|m| m.binding))
                    .count(),
            })
        })
        .collect();
    let mut summary = json!({
        "name": config.name,
        "seed": config.seed,
        "seeds": seeds,
        "stream": {
            "aircraft": aircraft_json,
            "achievable_floors": floors_json,
        },
        "learners": learners_json,
    });
    if timings {
        summary["timings_s"] = json!({
            "planning": planning_s,
            "linearisation": linearization_s,
            "flights_and_floors_wall": wall_s,
            "achievable_floors_summed_over_campaigns": floor_cpu_s,
            "learners_summed_over_campaigns": stream
                .learners
                .iter()
                .zip(&learner_cpu_s)
                .map(|(kind, s)| (kind.name().to_owned(), json!(s)))
                .collect::<serde_json::Map<_, _>>(),
        });
    }
    let floor_means: Vec<f64> = floors.iter().map(|f| f.mean).collect();
    write(plots::STREAM_FIGURE, &plots::stream_error(&curves, &floor_means, seeds)?)?;
    if let Some(estimate) = &campaigns[0].transfer {
        let last = planned.last().context("a stream has an aircraft")?;
        let drift = config.drift_of(campaign_seed(config.seed, 0), last.aircraft.j);
        let profiles = transfer_profiles(estimate, &config, &drift, &last.reference);
        summary["learners"]["transfer"]["estimate"] =
            profiles_json(estimate, &profiles, &stream.types);
        write(plots::TRANSFER_FIGURE, &plots::transferred_atmosphere(&profiles, last.aircraft.j)?)?;
    }
    write("summary.json", &serde_json::to_string_pretty(&summary)?)?;
    checkpoint::finish(&out, 0..pairs)?;
    let _ = writeln!(table, "outputs: {}", out.display());
    Ok(table)
}

/// The files a stream writes, relative to its output directory.
fn files(config: &CampaignConfig, learners: &[StreamLearner], seeds: usize) -> Vec<PathBuf> {
    let mut files = vec![PathBuf::from("summary.json"), PathBuf::from(plots::STREAM_FIGURE)];
    if learners.contains(&StreamLearner::Transfer) {
        files.push(PathBuf::from(plots::TRANSFER_FIGURE));
    }
    for kind in learners {
        files.push(format!("flights-{}.csv", kind.name()).into());
        if seeds > 1 {
            files.push(format!("monte_carlo-{}.csv", kind.name()).into());
        }
        files.extend((1..=config.flights).map(|j| trajectory_path(Path::new(""), *kind, j)));
    }
    files
}

/// Per altitude node, `(altitude m, estimate [north m/s, east m/s, K], truth)`.
type Profiles = Vec<(f64, [f64; 3], [f64; 3])>;

/// The transfer learner's atmosphere against the truth's, per altitude node it has
/// measured, the truth the repetitive one (drifted by `drift`, without a flight's own
/// variation) where the last aircraft's plan `reference` passes that altitude.
fn transfer_profiles(
    estimate: &TransferState,
    config: &CampaignConfig,
    drift: &ilc_sim::FlightDrift,
    reference: &Reference,
) -> Profiles {
    let mut started = config.truth.clone();
    started.start_at(drift.start_s);
    estimate
        .atmosphere
        .iter()
        .enumerate()
        .filter(|(_, v)| v.iter().all(|v| v.is_finite()))
        .map(|(i, v)| {
            let h = i as f64 * transfer::ALTITUDE_STEP_M;
            let states = &reference.states;
            let x = states
                .iter()
                .find(|s| s[ilc_dynamics::vertical::H] >= h)
                .unwrap_or(&states[states.len() - 1])[ilc_dynamics::vertical::X];
            (h, *v, transfer::true_atmosphere(&started, drift, x, h))
        })
        .collect()
}

/// `summary.json`'s `learners.transfer.estimate`.
fn profiles_json(
    estimate: &TransferState,
    profiles: &Profiles,
    types: &[StreamType],
) -> serde_json::Value {
    let column = |c: usize, truth: bool| -> Vec<f64> {
        profiles.iter().map(|(_, e, t)| if truth { t[c] } else { e[c] }).collect()
    };
    let nodes = transfer::MACH_NODES.len();
    json!({
        "altitude_m": profiles.iter().map(|p| p.0).collect::<Vec<f64>>(),
        "wind_north_m_s": column(0, false),
        "wind_east_m_s": column(1, false),
        "isa_dev_k": column(2, false),
        "true_wind_north_m_s": column(0, true),
        "true_wind_east_m_s": column(1, true),
        "true_isa_dev_k": column(2, true),
        "mach_nodes": transfer::MACH_NODES,
        "aircraft_learned_from": estimate.flights,
        "fleets": types
            .iter()
            .zip(&estimate.type_flights)
            .enumerate()
            .map(|(t, (kind, flights))| {
                let factors = estimate.factors_of(t);
                json!({
                    "code": kind.code,
                    "thrust_error": factors[..nodes],
                    "drag_error": factors[nodes..],
                    "aircraft_learned_from": flights,
                })
            })
            .collect::<Vec<_>>(),
    })
}

/// The trajectory file of aircraft `j` under `learner`.
fn trajectory_path(out: &Path, learner: StreamLearner, j: usize) -> PathBuf {
    out.join("trajectories").join(learner.name()).join(format!("flight_{j}.csv"))
}

/// Writes the trajectory of campaign 0's aircraft `summary.j` under `learner`.
fn write_trajectory(
    out: &Path,
    learner: StreamLearner,
    reference: &Reference,
    trajectory: &Trajectory,
    summary: &FlightSummary,
    config: &CampaignConfig,
) -> Result<()> {
    let path = trajectory_path(out, learner, summary.j);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let csv = output::trajectory_csv(reference, trajectory, config.route.as_ref());
    crate::output::write_new_file(&path, csv.as_bytes(), true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::scratch;
    use ilc_bada::Configuration;

    fn fixtures() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
    }

    /// The stream fixture with its paths made absolute, `flights` aircraft and `stream`'s
    /// keys in place of its own.
    fn stream_text(flights: usize, stream: &str) -> String {
        let text = std::fs::read_to_string(fixtures().join("campaigns/stream.toml"))
            .expect("the stream fixture");
        let text = text.replace("\"../", &format!("\"{}/", fixtures().display()));
        let text = text.replacen("flights = 20", &format!("flights = {flights}"), 1);
        text.replacen("mass_kg = [55000.0, 77000.0]", stream, 1)
    }

    fn config_of(dir: &Path, text: &str) -> CampaignConfig {
        let path = dir.join("stream.toml");
        std::fs::write(&path, text).expect("write");
        CampaignConfig::load(&path).expect("the stream loads")
    }

    #[test]
    fn the_aircraft_are_drawn_from_the_files_seed_each_on_its_own() {
        let dir = scratch("stream-draws");
        let spread = "mass_kg = [55000.0, 77000.0]\nthrust_factor_std = 0.01\n\
                      drag_factor_std = 0.02\nload_sheet_error_kg = 300.0";
        let many = aircraft(&config_of(&dir, &stream_text(4000, spread))).expect("a stream");
        let few = aircraft(&config_of(&dir, &stream_text(5, spread))).expect("a stream");
        // Aircraft j does not depend on how many follow it.
        assert_eq!(few[..], many[..5]);
        let config = config_of(&dir, &stream_text(4000, spread));
        let n = many.len() as f64;
        let mean = |f: &dyn Fn(&StreamAircraft) -> f64| many.iter().map(f).sum::<f64>() / n;
        let std = |f: &dyn Fn(&StreamAircraft) -> f64| {
            let m = mean(f);
            (many.iter().map(|a| (f(a) - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        };
        assert!(many.iter().all(|a| (55000.0..=77000.0).contains(&a.mass_kg)));
        // Uniform on [55, 77] t: mean 66 t, std 22 / sqrt(12) = 6.35 t; the sampling error
        // of 4000 draws is about 1.6 % of a std.
        let mass = |a: &StreamAircraft| a.mass_kg;
        assert!((mean(&mass) - 66000.0).abs() < 0.05 * 6351.0, "{}", mean(&mass));
        assert!((std(&mass) / 6351.0 - 1.0).abs() < 0.05, "{}", std(&mass));
        let (thrust, drag) = (config.truth.thrust_factor, config.truth.drag_factor);
        let t = |a: &StreamAircraft| a.thrust_factor / thrust - 1.0;
        let d = |a: &StreamAircraft| a.drag_factor / drag - 1.0;
        let e = |a: &StreamAircraft| a.true_mass_kg - a.mass_kg - config.truth.mass_offset_kg;
        assert!((std(&t) / 0.01 - 1.0).abs() < 0.05, "{}", std(&t));
        assert!((std(&d) / 0.02 - 1.0).abs() < 0.05, "{}", std(&d));
        assert!((std(&e) / 300.0 - 1.0).abs() < 0.05, "{}", std(&e));
        assert!(mean(&t).abs() < 0.05 * 0.01 && mean(&e).abs() < 0.05 * 300.0);
        // A listed sequence is flown as listed, without a spread exactly the fleet's truth.
        let listed = config_of(&dir, &stream_text(2, "masses_kg = [61000.0, 70500.0]"));
        let drawn = aircraft(&listed).expect("a stream");
        assert_eq!(drawn.iter().map(|a| a.mass_kg).collect::<Vec<_>>(), [61000.0, 70500.0]);
        assert!(drawn.iter().all(|a| a.thrust_factor == listed.truth.thrust_factor
            && a.drag_factor == listed.truth.drag_factor
            && a.true_mass_kg == a.mass_kg + listed.truth.mass_offset_kg));
    }

    #[test]
    fn each_aircraft_plans_its_own_climb_from_a_gate_above_its_minimum_speed() {
        let dir = scratch("stream-plans");
        let config = config_of(&dir, &stream_text(3, "masses_kg = [65000.0, 77000.0, 65000.0]"));
        let (models, _) = type_models(&config, &dir.join("stream.toml")).expect("the A320");
        let planned = plan(&config, &aircraft(&config).expect("a stream"), &models).expect("plans");
        let aircraft = crate::perf::load_aircraft(None, "A320").expect("the bundled A320");
        // The planner file's 220 kt, above 1.3 V_stall at 65 t; at 77 t the minimum speed
        // (about 226 kt) plus the margin.
        let alt = planned[0].reference.states[0][ilc_dynamics::vertical::H];
        let v_min = aircraft.minimum_speed_cas(Configuration::Cruise, 77000.0, alt, 0.0) / KT_M_S;
        assert!((planned[0].gate_cas_m_s / KT_M_S - 220.0).abs() < 1e-9);
        assert!((planned[1].gate_cas_m_s / KT_M_S - (v_min + GATE_SPEED_MARGIN_KT)).abs() < 1e-9);
        assert!(v_min > 220.0, "{v_min}");
        let masses: Vec<f64> =
            planned.iter().map(|p| p.reference.states[0][ilc_dynamics::vertical::M]).collect();
        for (m, want) in masses.iter().zip([65000.0, 77000.0, 65000.0]) {
            assert!((m - want).abs() < 1e-6, "{m}");
        }
        // The heavier climb is longer and burns more. The second starts from the first's
        // plan, the only one; the third from the first's too, the nearest in mass (not the
        // second's, the previous), and so is the first's optimum again at once.
        assert!(planned[1].reference.inputs.len() > planned[0].reference.inputs.len());
        assert!(planned[1].plan_fuel_kg > planned[0].plan_fuel_kg + 100.0);
        let first = planned[0].aircraft.j;
        assert_eq!(planned[0].warm_start, WarmStart::First);
        assert_eq!(planned[1].warm_start, WarmStart::Converged { from: first });
        assert_eq!(planned[2].warm_start, WarmStart::Converged { from: first });
        assert!(planned[2].plan_iterations <= 2, "{}", planned[2].plan_iterations);
        let relative = (planned[2].plan_fuel_kg / planned[0].plan_fuel_kg - 1.0).abs();
        assert!(relative < 1e-6, "{relative}");
    }

    /// The stream fixture's `[stream]` masses as `masses`, with the DUMMY J2M as a second
    /// type and `codes`; `plan` the J2M's `plan` key, if any.
    fn mixed_text(masses: &str, codes: &str, plan: Option<&str>) -> String {
        let flights = codes.matches(',').count() + 1;
        let plan = plan.map_or(String::new(), |p| format!("plan = \"../plans/{p}\"\n"));
        let keys = format!(
            "masses_kg = {masses}\ncodes = {codes}\n\n[[stream.types]]\ncode = \"J2M\"\n\
             bada_dir = \"../bada3/dummy\"\n{plan}"
        );
        let text = std::fs::read_to_string(fixtures().join("campaigns/stream.toml"))
            .expect("the stream fixture")
            .replacen("flights = 20", &format!("flights = {flights}"), 1)
            .replacen("mass_kg = [55000.0, 77000.0]", &keys, 1);
        text.replace("\"../", &format!("\"{}/", fixtures().display()))
    }

    #[test]
    fn each_type_plans_with_its_own_data_set_and_warm_starts_from_its_own_plans() {
        let dir = scratch("stream-types");
        let text = mixed_text(
            "[65000.0, 60000.0, 62000.0, 66000.0]",
            "[\"A320\", \"J2M\", \"A320\", \"J2M\"]",
            Some("j2m-pinar1u-margin.toml"),
        );
        let config = config_of(&dir, &text);
        let drawn = aircraft(&config).expect("a stream");
        let codes: Vec<&str> = drawn.iter().map(|a| a.code.as_str()).collect();
        assert_eq!(codes, ["A320", "J2M", "A320", "J2M"]);
        let (models, truths) = type_models(&config, &dir.join("stream.toml")).expect("loads");
        assert_eq!(
            (models[0].opf.code.as_str(), models[1].opf.code.as_str()),
            ("A320__", "J2M___")
        );
        assert!(truths[1].same_model(&models[1]) && !truths[1].same_model(&models[0]));
        let planned = plan(&config, &drawn, &models).expect("plans");
        // Each type's first plans from its schedule climb; the second A320 warm from the
        // first A320 (not from the J2M between them, nearer in mass), the second J2M from
        // the first J2M.
        let starts: Vec<&WarmStart> = planned.iter().map(|p| &p.warm_start).collect();
        assert_eq!(
            starts,
            [
                &WarmStart::First,
                &WarmStart::First,
                &WarmStart::Converged { from: 1 },
                &WarmStart::Converged { from: 2 }
            ]
        );
        // The J2M's own plan (Mach 0.74 cruise) against the A320's alone on the stream's plan
        // at 60 t: another climb.
        let alone = mixed_text("[60000.0]", "[\"A320\"]", None);
        let alone = config_of(&dir, &alone);
        let a320 = plan(&alone, &aircraft(&alone).expect("a stream"), &models).expect("plans");
        let (j2m, a320) = (&planned[1].reference, &a320[0].reference);
        assert!((j2m.states[0][ilc_dynamics::vertical::M] - 60000.0).abs() < 1e-6);
        assert_ne!(j2m.inputs.len(), a320.inputs.len());
        let fuel = |r: &Reference| {
            r.states[0][ilc_dynamics::vertical::M]
                - r.states.last().expect("a state")[ilc_dynamics::vertical::M]
        };
        assert!((fuel(j2m) / fuel(a320) - 1.0).abs() > 0.02, "{} {}", fuel(j2m), fuel(a320));
        // Without its own plan, the J2M flies the stream's plan file on its own data set.
        let text = mixed_text("[65000.0, 60000.0]", "[\"A320\", \"J2M\"]", None);
        let config = config_of(&dir, &text);
        let on_stream_plan =
            plan(&config, &aircraft(&config).expect("a stream"), &models).expect("plans");
        assert_ne!(on_stream_plan[1].reference.inputs, planned[1].reference.inputs);
        // A type's plan on another step than the stream's is an error: the learners carry
        // their state by time sample.
        let fixture_plan = fixtures().join("plans/j2m-pinar1u-margin.toml");
        let plan_text = std::fs::read_to_string(&fixture_plan).expect("the J2M's plan");
        let plan_text = plan_text.replace("\"../", &format!("\"{}/", fixtures().display()));
        assert!(plan_text.contains("dt_s = 2.0"));
        let fine = dir.join("j2m-1s.toml");
        std::fs::write(&fine, plan_text.replace("dt_s = 2.0", "dt_s = 1.0")).expect("write");
        let text = mixed_text(
            "[65000.0, 60000.0]",
            "[\"A320\", \"J2M\"]",
            Some("j2m-pinar1u-margin.toml"),
        )
        .replace(&fixture_plan.display().to_string(), &fine.display().to_string());
        let config = config_of(&dir, &text);
        let error =
            plan(&config, &aircraft(&config).expect("a stream"), &models).expect_err("a 1 s step");
        let message = format!("{error:#}");
        assert!(
            message.contains("j2m-1s.toml: reference.dt_s = 1 s, the reference plan's 2 s"),
            "{message}"
        );
        // A type's own plan of another data set is an error naming both.
        let text = mixed_text(
            "[65000.0, 60000.0]",
            "[\"A320\", \"J2M\"]",
            Some("a320-pinar1u-margin.toml"),
        );
        let config = config_of(&dir, &text);
        let error = plan(&config, &aircraft(&config).expect("a stream"), &models)
            .expect_err("the A320's plan for the J2M");
        let message = format!("{error:#}");
        assert!(
            message.contains(
                "a320-pinar1u-margin.toml: plans for A320__ (its [aircraft]), but \
                 stream.types[0]'s code \"J2M\" is J2M___ (their OPF, APF differ): expected a \
                 plan of that data set"
            ),
            "{message}"
        );
    }

    #[test]
    fn a_mass_outside_the_aircrafts_limits_is_an_error_at_the_streams_masses() {
        let dir = scratch("stream-mass");
        let text = stream_text(2, "masses_kg = [60000.0, 90000.0]");
        let path = dir.join("stream.toml");
        let options = Options {
            out: Some(dir.join("out")),
            force: false,
            resume: false,
            seeds: 1,
            quiet: true,
            timings: false,
        };
        // The error of the stream `text`, which writes nothing.
        let error_of = |text: &str| {
            std::fs::write(&path, text).expect("write");
            let error = super::super::campaign(&path, &options).expect_err("out of its limits");
            assert!(!dir.join("out").exists(), "nothing is written");
            format!("{error:#}")
        };
        let error = error_of(&text);
        let line = crate::testing::line_starting(&text, "masses_kg");
        let head = format!(
            "{}:{line}: stream.masses_kg: aircraft 2: A320: load sheet 90000.0 kg",
            path.display()
        );
        assert!(error.starts_with(&head), "{error}");
        assert!(error.contains("expected both within the mass limits"), "{error}");
        // A drawn mass of another type, at its type's `mass_kg`.
        let text = stream_text(
            2,
            &format!(
                "mass_kg = [55000.0, 77000.0]\ncodes = [\"A320\", \"J2M\"]\n\n\
                 [[stream.types]]\ncode = \"J2M\"\nbada_dir = {:?}\nmass_kg = [70000.0, 80000.0]",
                fixtures().join("bada3/dummy").display().to_string()
            ),
        );
        let error = error_of(&text);
        let line = crate::testing::line_starting(&text, "mass_kg = [70000.0");
        let head = format!(
            "{}:{line}: stream.types[0].mass_kg: aircraft 2: J2M: load sheet",
            path.display()
        );
        assert!(error.starts_with(&head), "{error}");
        assert!(error.contains("mass limits [34820, 68000] kg of J2M___"), "{error}");
    }

    /// Runs the stream file `text` in `dir` over `seeds` campaigns (no timings, quiet) into
    /// `dir/out`; returns that directory, the options and its summary.
    fn run_stream(dir: &Path, text: &str, seeds: usize) -> (PathBuf, Options, serde_json::Value) {
        let path = dir.join("stream.toml");
        std::fs::write(&path, text).expect("write");
        let out = dir.join("out");
        let options = Options {
            out: Some(out.clone()),
            force: false,
            resume: false,
            seeds,
            quiet: true,
            timings: false,
        };
        super::super::campaign(&path, &options).expect("the stream runs");
        let summary = std::fs::read_to_string(out.join("summary.json")).expect("read");
        (out, options, serde_json::from_str(&summary).expect("JSON"))
    }

    /// The text of `stream_text` with its `[section]` table replaced by `table`.
    fn with_table(text: &str, section: &str, table: &str) -> String {
        let start = text.find(&format!("\n[{section}]\n")).expect("the section") + 1;
        let end = text[start + 1..].find("\n[").map_or(text.len(), |e| start + 1 + e + 1);
        format!("{}{table}\n{}", &text[..start], &text[end..])
    }

    #[test]
    fn the_transfer_learner_learns_the_fleets_thrust_error_and_the_routes_atmosphere() {
        // A noise-free stream of four aircraft with a drift-free truth: 3 % less thrust
        // than the model, ISA-6, and a westerly veering with height; no effects the
        // model lacks. What the learner ends with is compared with that truth.
        let dir = scratch("stream-transfer");
        let text = stream_text(
            4,
            "masses_kg = [60000.0, 75000.0, 57000.0, 70000.0]\nlearners = [\"none\", \"transfer\"]",
        );
        let text = with_table(
            &text,
            "truth",
            "[truth]\nthrust_factor = 0.97\nisa_dev_k = -6.0\nwind = [\n\
             { alt_m = 0.0, speed_kt = 20.0, from_deg = 260.0 },\n\
             { alt_m = 5000.0, speed_kt = 50.0, from_deg = 280.0 },\n\
             { alt_m = 11000.0, speed_kt = 70.0, from_deg = 290.0 },\n]\n",
        );
        let text = with_table(&text, "drift", "");
        let text = with_table(&text, "noise", "[noise]\n");
        let text = with_table(&text, "noise_floor", "[noise_floor]\nflights = 1\n");
        let (out, _, summary) = run_stream(&dir, &text, 1);
        let transfer = &summary["learners"]["transfer"];
        let estimate = &transfer["estimate"];
        let floats = |key: &str| -> Vec<f64> {
            estimate[key].as_array().expect(key).iter().map(|v| v.as_f64().expect(key)).collect()
        };
        assert_eq!(estimate["aircraft_learned_from"], 4);
        // The wind by hand: a profile interpolated in north and east, 5000 m between the
        // first two rows; it blows towards from + 180 deg.
        let vector = |speed_kt: f64, from_deg: f64| {
            let speed = speed_kt * KT_M_S;
            let from = from_deg.to_radians();
            [-speed * from.cos(), -speed * from.sin()]
        };
        let rows = [
            (0.0, vector(20.0, 260.0)),
            (5000.0, vector(50.0, 280.0)),
            (11000.0, vector(70.0, 290.0)),
        ];
        let truth_at = |h: f64| -> [f64; 2] {
            let i = rows.iter().rposition(|r| r.0 <= h).unwrap_or(0).min(rows.len() - 2);
            let (a, b) = (rows[i], rows[i + 1]);
            let f = ((h - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
            [a.1[0] + f * (b.1[0] - a.1[0]), a.1[1] + f * (b.1[1] - a.1[1])]
        };
        let (altitudes, north, east, isa) = (
            floats("altitude_m"),
            floats("wind_north_m_s"),
            floats("wind_east_m_s"),
            floats("isa_dev_k"),
        );
        assert!(altitudes.len() >= 15, "{altitudes:?}");
        for (k, &h) in altitudes.iter().enumerate() {
            let want = truth_at(h);
            // Exact downlinks fitted on 500 m hat functions: the profile's breakpoints are
            // nodes, so the fit is the profile but at the climb's ends (a node the samples
            // weigh on from one side only).
            assert!((north[k] - want[0]).abs() < 0.3, "{h} m: north {} vs {}", north[k], want[0]);
            assert!((east[k] - want[1]).abs() < 0.3, "{h} m: east {} vs {}", east[k], want[1]);
            assert!((isa[k] + 6.0).abs() < 0.05, "{h} m: {} K", isa[k]);
        }
        // The fleet's thrust error per Mach node, and no drag error: along one climb the two
        // push on the path alike, and only the masses' different drags tell them apart, so
        // each is known to about a third of the error (the flights' predictions below are
        // what the pair is for).
        let fleet = &estimate["fleets"][0];
        assert_eq!((&fleet["code"], &fleet["aircraft_learned_from"]), (&json!("A320"), &json!(4)));
        for thrust in fleet["thrust_error"].as_array().expect("thrust") {
            let thrust = thrust.as_f64().expect("a number");
            assert!((thrust + 0.03).abs() < 0.01, "{thrust}");
        }
        let drag = fleet["drag_error"][0].as_f64().expect("drag");
        assert!(drag.abs() < 0.01, "{drag}");
        // The last aircraft, learned from three others, flies close to its own floor.
        let ratio = transfer["flights"][3]["e_w_over_achievable_floor"].as_f64().expect("ratio");
        let none = summary["learners"]["none"]["flights"][3]["e_w_over_achievable_floor"]
            .as_f64()
            .expect("ratio");
        assert!(ratio < 1.05 && none > 3.0 * ratio, "transfer {ratio}, none {none}");
        assert!(out.join(plots::TRANSFER_FIGURE).exists());
    }

    #[test]
    fn the_learners_fly_the_same_aircraft_on_the_same_noise_and_report_each() {
        let dir = scratch("stream-run");
        let text = stream_text(3, "masses_kg = [62000.0, 72000.0, 66000.0]").replacen(
            "flights = 20\n",
            "flights = 2\n",
            1,
        );
        let (out, options, summary) = run_stream(&dir, &text, 2);
        let path = dir.join("stream.toml");
        let (none, iteration) =
            (&summary["learners"]["none"]["flights"], &summary["learners"]["iteration"]["flights"]);
        assert_eq!(none.as_array().map(Vec::len), Some(3));
        // The first aircraft flies its plan under both, on the same noise; the third differs:
        // `iteration` learned from the first two (its update for the second, 10 t heavier
        // than the first, may find its program infeasible and fly the plan).
        assert_eq!(none[0]["weighted_error"], iteration[0]["weighted_error"]);
        assert_eq!(iteration[2]["update_status"], "solved", "{iteration:#}");
        assert_ne!(none[2]["weighted_error"], iteration[2]["weighted_error"]);
        assert!(none[2]["update_status"].as_str().is_some_and(|s| s.starts_with("none")));
        for (k, mass) in [62000.0, 72000.0, 66000.0].into_iter().enumerate() {
            assert_eq!(none[k]["mass_kg"], mass);
            let floor = summary["stream"]["achievable_floors"][k]["achievable_floor"]["mean"]
                .as_f64()
                .expect("a floor");
            assert!(floor.is_finite() && floor > 0.0);
        }
        assert!(out.join(plots::STREAM_FIGURE).exists());
        for file in ["flights-none.csv", "flights-iteration.csv", "monte_carlo-none.csv"] {
            let text = std::fs::read_to_string(out.join(file)).expect(file);
            assert_eq!(text.lines().count(), 4, "{file}");
        }
        assert!(out.join("trajectories/iteration/flight_3.csv").exists());
        assert!(!out.join("checkpoint").exists());
        // A second run does not overwrite the first; a finished one has nothing to resume.
        let again = super::super::campaign(&path, &options).expect_err("outputs exist");
        assert!(format!("{again:#}").contains("pass --force"), "{again:#}");
        let resume = Options { resume: true, ..options };
        let error = super::super::campaign(&path, &resume).expect_err("no checkpoints");
        assert!(format!("{error:#}").contains("no checkpoint"), "{error:#}");
    }
}
