//! The formats of a campaign's outputs: `flights.csv`, `trajectories/flight_<j>.csv` (and
//! reading it back for the plots and the exports), `summary.json` and `monte_carlo.csv`.

use super::config::{self, CampaignConfig};
use super::outdir;
use super::run::{
    AchievableFloor, CampaignResult, EventRecord, FlightRecord, FlightSummary, Trajectory,
    total_variation,
};
use super::stats::MonteCarlo;
use anyhow::{Context, Result, anyhow, bail};
use ilc_atmosphere::speed;
use ilc_dynamics::vertical::{CL, H, NU, NX, THRUST, V, X};
use ilc_planner::Reference;
use ilc_planner::procedure::Route;
use serde_json::json;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The state columns' names, in the layout of `ilc_dynamics::vertical`.
const STATE_NAMES: [&str; NX] = ["tas_m_s", "gamma_rad", "x_m", "h_m", "mass_kg"];

/// `flights.csv`: one row per flight (`update_ms` empty without timings).
pub fn flights_csv(result: &CampaignResult, timings: bool) -> String {
    flights_csv_of(
        &result.flights,
        result.noise_floor,
        &result.achievable_floor,
        &result.waypoints,
        timings,
    )
}

/// [`flights_csv`] of the flights `flights` with the noise floor `noise_floor` (NaN: none),
/// their achievable floor `floor` and the waypoints `waypoints` of their time errors (a
/// stream's learner, whose flights are of different aircraft).
pub fn flights_csv_of(
    flights: &[FlightRecord],
    noise_floor: f64,
    floor: &AchievableFloor,
    waypoints: &[(String, f64)],
    timings: bool,
) -> String {
    let mut out = String::from(
        "j,weighted_error,e_w_over_noise_floor,achievable_floor,e_w_over_achievable_floor,\
         final_alt_error_m,fuel_kg,variation_thrust_n,variation_cl",
    );
    for name in STATE_NAMES {
        let _ = write!(out, ",rms_{name},max_abs_{name}");
    }
    for (name, _) in waypoints {
        let _ = write!(out, ",time_error_{name}_s");
    }
    out.push_str(",update_status,update_iterations,update_ms,envelope_events");
    for (kind, limit) in event_columns() {
        let _ = write!(out, ",{kind}_{limit}");
    }
    out.push_str(",stopped,failed\n");
    for f in flights.iter().map(|f| &f.summary) {
        let achievable = floor.of_flight(f.j);
        let _ = write!(
            out,
            "{},{},{},{achievable},{},{},{},{},{}",
            f.j,
            f.weighted_error,
            f.weighted_error / noise_floor,
            f.weighted_error / achievable,
            f.final_alt_error_m,
            f.fuel_kg,
            f.input_variation[THRUST],
            f.input_variation[CL],
        );
        for i in 0..NX {
            let _ = write!(out, ",{},{}", f.rms[i], f.max_abs[i]);
        }
        for (name, _) in waypoints {
            let error = f.waypoint_time_errors_s.iter().find(|(n, _)| n == name).map(|(_, e)| *e);
            let _ = write!(out, ",{}", error.map_or_else(String::new, |e| e.to_string()));
        }
        let _ = write!(
            out,
            ",{},{},{},{}",
            f.update_status,
            f.update_iterations,
            if timings { f.update_ms.to_string() } else { String::new() },
            f.envelope_events.len(),
        );
        for (kind, limit) in event_columns() {
            let count =
                f.envelope_events.iter().filter(|e| e.kind == kind && e.limit == limit).count();
            let _ = write!(out, ",{count}");
        }
        let _ = writeln!(
            out,
            ",{},{}",
            // A reason holds commas; quoted, as CSV quotes a cell.
            f.stopped
                .as_deref()
                .map(|s| format!("\"{}\"", s.replace('"', "\"\"")))
                .unwrap_or_default(),
            f.failed
        );
    }
    out
}

/// The per-limit event counts of flights.csv, `(kind, limit)`: every limit of Eq. (22)
/// exceeded, and the engine saturated at its maximum or idle thrust.
fn event_columns() -> impl Iterator<Item = (&'static str, &'static str)> {
    let [exceeded, saturated] = EventRecord::KINDS;
    ilc_envelope::KEYS
        .into_iter()
        .map(move |key| (exceeded, key))
        .chain(["thrust_max", "thrust_idle"].map(|key| (saturated, key)))
}

/// The ground track at sample `k` of `states` (`dt_s` apart) on `route`: latitude and
/// longitude (deg, WGS84) of its along-track position, the track (deg true), and its ground
/// speed and vertical rate (m/s) as the change of the along-track position and of the
/// altitude over the neighbouring samples (central, one-sided at the ends).
pub fn ground_track(route: &Route, states: &[[f64; NX]], dt_s: f64, k: usize) -> [f64; 5] {
    let (position, track_deg) = route.position_at(states[k][X]);
    let (before, after) = (k.saturating_sub(1), (k + 1).min(states.len() - 1));
    let span_s = (after - before) as f64 * dt_s;
    let rate = |i: usize| {
        if span_s > 0.0 { (states[after][i] - states[before][i]) / span_s } else { f64::NAN }
    };
    [position.lat_deg, position.lon_deg, track_deg, rate(X), rate(H)]
}

/// The Mach number and calibrated airspeed (m/s) of a state in an atmosphere `isa_dev_k`
/// from ISA.
pub fn air_data(state: &[f64; NX], isa_dev_k: f64) -> [f64; 2] {
    let (tas, alt) = (state[V], state[H]);
    [speed::tas_to_mach(tas, alt, isa_dev_k), speed::tas_to_cas(tas, alt, isa_dev_k)]
}

/// The names of the air data columns of a trajectory file: the true aircraft's Mach number
/// and CAS, and the air's temperature deviation they are computed in.
pub const AIR_DATA: [&str; 3] = ["true_mach", "true_cas_m_s", "true_isa_dev_k"];

/// The name of the column of the static air temperature the aircraft reported, K.
pub const MEASURED_TEMPERATURE: &str = "measured_temperature_k";

/// The names of the ground-track columns of a trajectory file.
pub const GROUND_TRACK: [&str; 5] = [
    "true_latitude_deg",
    "true_longitude_deg",
    "true_track_deg",
    "true_groundspeed_m_s",
    "true_vertical_rate_m_s",
];

/// The prefixes of the four state blocks of a trajectory file, in order.
const STATE_BLOCKS: [&str; 4] = ["true", "measured", "reference", "handed_reference"];

/// `trajectories/flight_<j>.csv`: the flight's true and measured states, applied inputs, the
/// planned reference it is judged against and the reference handed to it at its gate; the
/// true aircraft's Mach number and CAS; the temperature it reported; and its ground track on
/// the procedure's `route` (empty without one).
pub fn trajectory_csv(r: &Reference, f: &Trajectory, route: Option<&Route>) -> String {
    let mut out = String::from("t_s");
    for prefix in STATE_BLOCKS {
        for name in STATE_NAMES {
            let _ = write!(out, ",{prefix}_{name}");
        }
    }
    out.push_str(",thrust_n,cl,reference_thrust_n,reference_cl");
    for name in AIR_DATA.iter().chain(&[MEASURED_TEMPERATURE]).chain(&GROUND_TRACK) {
        let _ = write!(out, ",{name}");
    }
    out.push('\n');
    for k in 0..f.true_states.len() {
        let _ = write!(out, "{}", k as f64 * r.dt_s);
        let blank = [f64::NAN; NX];
        let measured = f.measured.get(k).unwrap_or(&blank);
        let next = f.handed_reference.as_ref().map_or(r.states[k], |next| next[k]);
        for row in [&f.true_states[k], measured, &r.states[k], &next] {
            for v in row {
                let _ = write!(out, ",{v}");
            }
        }
        let input = f.applied_inputs.get(k).map_or([f64::NAN; 2], |u| *u);
        let planned = r.inputs.get(k).map_or([f64::NAN; 2], |u| *u);
        let _ = write!(out, ",{},{},{},{}", input[0], input[1], planned[0], planned[1]);
        let dev = f.isa_dev_k.get(k).copied().unwrap_or(f64::NAN);
        let [mach, cas] = air_data(&f.true_states[k], dev);
        let reported = f.measured_temperature_k.get(k).copied().unwrap_or(f64::NAN);
        let _ = write!(out, ",{mach},{cas},{dev},{reported}");
        match route {
            Some(route) => {
                for v in ground_track(route, &f.true_states, r.dt_s, k) {
                    let _ = write!(out, ",{v}");
                }
            }
            None => out.push_str(&",".repeat(GROUND_TRACK.len())),
        }
        out.push('\n');
    }
    out
}

/// The columns of a trajectory file as read back, by name (as [`trajectory_csv`] wrote them;
/// Rust prints every `f64` so that it parses back exactly, and an empty cell is NaN).
pub struct TrajectoryFile {
    path: PathBuf,
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl TrajectoryFile {
    /// Reads flight `j`'s trajectory file of the output directory `out`.
    pub fn read(out: &Path, j: usize) -> Result<Self> {
        let path = outdir::trajectory_path(out, j);
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        let mut lines = text.lines();
        let names: Vec<String> =
            lines.next().unwrap_or_default().split(',').map(str::to_owned).collect();
        let rows = lines
            .enumerate()
            .map(|(i, line)| {
                let row: Vec<f64> = line
                    .split(',')
                    .map(|c| if c.is_empty() { Ok(f64::NAN) } else { c.parse() })
                    .collect::<Result<_, _>>()
                    .map_err(|e| anyhow!("{}: row {}: {e}", path.display(), i + 2))?;
                if row.len() != names.len() {
                    bail!(
                        "{}: row {}: expected {} cells, as the header has",
                        path.display(),
                        i + 2,
                        names.len()
                    );
                }
                Ok(row)
            })
            .collect::<Result<_>>()?;
        Ok(Self { path, names, rows })
    }

    /// The number of rows (samples).
    pub fn samples(&self) -> usize {
        self.rows.len()
    }

    /// The column `name`, every sample.
    pub fn column(&self, name: &str) -> Result<Vec<f64>> {
        let Some(i) = self.names.iter().position(|n| n == name) else {
            bail!("{}: no column {name}", self.path.display());
        };
        Ok(self.rows.iter().map(|r| r[i]).collect())
    }

    /// The state block `prefix` (`true`, `measured`, ...), every sample.
    fn states(&self, prefix: &str) -> Result<Vec<[f64; NX]>> {
        let columns = STATE_NAMES
            .iter()
            .map(|n| self.column(&format!("{prefix}_{n}")))
            .collect::<Result<Vec<_>>>()?;
        Ok((0..self.samples()).map(|k| std::array::from_fn(|i| columns[i][k])).collect())
    }
}

/// Reads back what the plots draw of a flight from its trajectory file: the true and
/// measured states, the applied inputs and, if the update at its gate gave one, the
/// reference handed to it.
pub fn read_trajectory(out: &Path, flight: &FlightSummary) -> Result<Trajectory> {
    let file = TrajectoryFile::read(out, flight.j)?;
    let inputs = [file.column("thrust_n")?, file.column("cl")?];
    let isa_dev_k = file.column(AIR_DATA[2])?;
    let measured_temperature_k = file.column(MEASURED_TEMPERATURE)?;
    Ok(Trajectory {
        true_states: file.states(STATE_BLOCKS[0])?,
        measured: file.states(STATE_BLOCKS[1])?,
        applied_inputs: (0..file.samples().saturating_sub(1))
            .map(|k| [inputs[0][k], inputs[1][k]])
            .collect(),
        handed_reference: if flight.has_handed_reference {
            Some(file.states(STATE_BLOCKS[3])?)
        } else {
            None
        },
        isa_dev_k,
        measured_temperature_k,
    })
}

/// An input variation ([`total_variation`]) as `summary.json` gives it, by input.
fn input_variation(variation: [f64; NU]) -> serde_json::Value {
    json!({"thrust_n": variation[THRUST], "cl": variation[CL]})
}

/// `summary.json`: the campaign, its noise floor and reference, per flight the summary, and
/// with a Monte Carlo run its bands (`update_ms` null without timings).
pub fn summary_json(
    config: &CampaignConfig,
    result: &CampaignResult,
    monte_carlo: Option<&MonteCarlo>,
    timings: bool,
) -> Result<serde_json::Value> {
    let floor = &result.achievable_floor;
    let flights: Vec<_> = result
        .flights
        .iter()
        .map(|f| flight_json(&f.summary, result.noise_floor, floor, timings))
        .collect();
    let mut summary = json!({
        "name": config.name,
        "seed": config.seed,
        "flight_mode": match config.mode {
            config::FlightMode::Feedforward => "feedforward",
            config::FlightMode::Reference { .. } => "reference",
        },
        "noise_floor": result.noise_floor,
        "noise_floor_flights": result.noise_floor_flights,
        "achievable_floor": floor.mean,
        "achievable_floor_converged": floor.converged(),
        "achievable_floor_solves": floor.solves.iter().zip(&floor.flights).zip(&floor.without_margin).enumerate().map(|(s, ((solve, flights), without_margin))| json!({
            // Without drift one solve serves every flight; with drift solve s is flight s + 1's.
            "flights": if floor.solves.len() == 1 { json!("all") } else { json!(s + 1) },
            "iterations": solve.iterations,
            "last_change": solve.last_change,
            "converged": solve.converged,
            "status": solve.status,
            "noise_free_weighted_error": solve.noise_free_weighted_error,
            "floor": super::run::mean_of(flights),
            "floor_flights": flights,
            "speed_margin": solve.margin.as_ref().map(|m| json!({
                "binding": m.binding,
                "largest_cas_m_s": m.largest[0],
                "largest_mach": m.largest[1],
                "fuel_kg": m.fuel_kg[0],
                "without": {
                    "noise_free_weighted_error": m.unmargined_weighted_error,
                    "fuel_kg": m.fuel_kg[1],
                    "floor": without_margin,
                },
            })),
        })).collect::<Vec<_>>(),
        "reference": {
            "source": config.reference.to_string(),
            "samples": result.reference.inputs.len(),
            "dt_s": result.reference.dt_s,
            "input_variation": input_variation(total_variation(&result.reference.inputs)),
        },
        "flights": flights,
    });
    if let Some(mc) = monte_carlo {
        let mut value = serde_json::to_value(mc)?;
        if !timings && let Some(flights) = value["flights"].as_array_mut() {
            for f in flights {
                f["update_ms"] = serde_json::Value::Null;
            }
        }
        summary["monte_carlo"] = value;
    }
    Ok(summary)
}

/// A flight's record in `summary.json`, with the noise floor `noise_floor` (NaN: none) and
/// the achievable floor `floor` of its campaign.
pub fn flight_json(
    f: &FlightSummary,
    noise_floor: f64,
    floor: &AchievableFloor,
    timings: bool,
) -> serde_json::Value {
    let achievable = floor.of_flight(f.j);
    json!({
        "j": f.j,
        "weighted_error": f.weighted_error,
        "e_w_over_noise_floor": f.weighted_error / noise_floor,
        "achievable_floor": achievable,
        "e_w_over_achievable_floor": f.weighted_error / achievable,
        "final_alt_error_m": f.final_alt_error_m,
        "fuel_kg": f.fuel_kg,
        "input_variation": input_variation(f.input_variation),
        "update_status": f.update_status,
        "update_iterations": f.update_iterations,
        "update_ms": if timings { json!(f.update_ms) } else { serde_json::Value::Null },
        "rms": STATE_NAMES.iter().zip(f.rms).map(|(n, v)| (n.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "max_abs": STATE_NAMES.iter().zip(f.max_abs).map(|(n, v)| (n.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "waypoint_time_errors_s": f.waypoint_time_errors_s.iter().map(|(n, e)| (n.clone(), json!(e))).collect::<serde_json::Map<_, _>>(),
        "envelope_events": f.envelope_events,
        "stopped": f.stopped,
        "failed": f.failed,
        "thrust_effectiveness": f.thrust_effectiveness,
    })
}

/// `monte_carlo.csv`: per flight, the mean and 10/90 % band of e_w, the final altitude
/// error and the fuel over the campaigns, the campaigns in which the flight failed, in
/// which its true aircraft overspeeded (exceeded its own `V_MO` or `M_MO`) and in which it
/// reached the overspeed warning (by 4 kt or 0.006), and the bands of the flight's achievable
/// floor and of its input variations.
pub fn monte_carlo_csv(mc: &MonteCarlo) -> String {
    let mut out = String::from(
        "j,weighted_error_mean,weighted_error_p10,weighted_error_p90,final_alt_error_m_mean,\
         final_alt_error_m_p10,final_alt_error_m_p90,fuel_kg_mean,fuel_kg_p10,fuel_kg_p90,\
         failed,overspeed,overspeed_warning,achievable_floor_mean,achievable_floor_p10,\
         achievable_floor_p90,variation_thrust_n_mean,variation_thrust_n_p10,\
         variation_thrust_n_p90,variation_cl_mean,variation_cl_p10,variation_cl_p90\n",
    );
    for f in &mc.flights {
        let (e, a, q, g) = (f.weighted_error, f.final_alt_error_m, f.fuel_kg, f.achievable_floor);
        let (t, c) = (f.thrust_variation_n, f.cl_variation);
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            f.j,
            e.mean,
            e.p10,
            e.p90,
            a.mean,
            a.p10,
            a.p90,
            q.mean,
            q.p10,
            q.p90,
            f.failed,
            f.overspeed,
            f.overspeed_warning,
            g.mean,
            g.p10,
            g.p90,
            t.mean,
            t.p10,
            t.p90,
            c.mean,
            c.p10,
            c.p90,
        );
    }
    out
}
