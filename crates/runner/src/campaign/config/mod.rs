//! The campaign file (TOML): reference, true aircraft, noise, learning settings, flights.
//! Every key is documented in `docs/campaigns.md`.
//!
//! Every error names the file, the line and the key, as `file:line: key: message`: TOML
//! syntax, unknown keys (with the valid ones), wrong types, values out of range, and paths
//! that do not exist. A missing required key is reported at the line of its table (line 1 at
//! the top level). The errors go through [`ilc_tomlfile::Source`], the TOML reporter that
//! the planner's configuration and procedure files use too.

mod check;
mod schema;
#[cfg(test)]
mod tests;

use crate::weather::route::RouteWeather;
use anyhow::{Context, Result};
use check::{Checker, PathKind, section};
use ilc_dynamics::ModelParameters;
use ilc_planner::procedure::Route;
use ilc_tomlfile::{FileError, Source};
use schema::{DEFAULT_NOISE_FLOOR_FLIGHTS, Raw};
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The most flights a campaign (and its noise floor) may fly: a bound that catches a slip of
/// the keyboard before it starts a campaign of years (each flight keeps a record in memory
/// and a trajectory file on disk).
pub const MAX_FLIGHTS: usize = 10_000;
/// `start_time` when the file gives none: an arbitrary day, midnight UTC.
pub const DEFAULT_START_TIME: jiff::Timestamp = jiff::Timestamp::constant(946_684_800, 0);
/// `departure_interval_s` when the file gives none: two minutes, a common spacing of
/// consecutive departures on one SID.
pub const DEFAULT_DEPARTURE_INTERVAL_S: f64 = 120.0;

/// Default LQR state weights of the tracking controller, per `(V, gamma, x, h, m)` in 1/SI^2:
/// speed to about 1 m/s, path angle to 0.01 rad, altitude to 10 m, the along-track position
/// barely (1 km) and the mass not at all.
pub const DEFAULT_TRACKING_Q: [f64; 5] = [1.0, 1e4, 1e-6, 1e-2, 0.0];
/// Default LQR input weights, per `(T, C_L)`: thrust in units of 10 kN, `C_L` of 0.01.
pub const DEFAULT_TRACKING_R: [f64; 2] = [1e-8, 1e4];

/// How the aircraft flies the learner's output.
#[derive(Clone, Debug, PartialEq)]
pub enum FlightMode {
    /// The input `u* + u~_j` open loop (the paper's Figs. 3-5).
    Feedforward,
    /// The aircraft's own time-varying LQR (weights `q`, `r`, designed on the nominal
    /// linearised model) tracks the reference `x* + r~_j`; the learner updates `r~`.
    Reference {
        /// State weights.
        q: [f64; 5],
        /// Input weights.
        r: [f64; 2],
    },
}

/// What a campaign does after a failed flight: one that stopped early (it left the flight
/// envelope or its state became non-finite), so that it gives no complete measurement to
/// learn from (`flight.on_failure`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FailurePolicy {
    /// `keep_input` (the default): the flight is marked failed, the next flight flies the
    /// input of the last complete flight, and the campaign continues.
    #[default]
    KeepLastGoodInput,
    /// `abort`: the campaign stops with an error naming the flight.
    Abort,
}

/// Which initial deviation `x~0` of each flight the learner uses in Eq. (10)'s free response
/// `d0` (`learning.initial_deviation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InitialDeviation {
    /// `measured`: the flight's gate state as its sensors measured it, minus the planned one
    /// (measurement noise included; the learner never sees the true one). Both readings of
    /// `d0` apply: the Kalman measurement of flight `j` removes flight `j`'s own free
    /// response, and the update for aircraft `j + 1`, solved at its gate, predicts with its
    /// own (Eqs. (15), (19)).
    Measured,
    /// `ignored`: `x~0 = 0`, `d0 = 0`; a deviation at the gate is left to the disturbance
    /// estimate (its repetitive part) and to the noise (the rest).
    Ignored,
}

/// Which input the Kalman measurement of a flight removes with the lifted model
/// (`learning.measured_input`): `z = y - (G F + H) u` (Eq. (14)) with `u` one of these.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeasuredInput {
    /// `commanded` (the default in feedforward): the decision the flight was given, `u~_j`
    /// (in reference mode `r~_j`). What the true engine made of it (its clamp, its spool lag)
    /// enters the disturbance estimate.
    Commanded,
    /// `applied` (the default in reference mode): the input the true aircraft applied, as its
    /// engine and wing report it (the command after the engine's limits and spool lag, in
    /// the nominal thrust model's terms, before the true thrust factor): the clamp and the
    /// lag stay out of the estimate, the thrust factor and the lapse stay in. In feedforward
    /// `u` is that input; in reference mode `u` stays `r~_j`, and the closed loop's response
    /// to the applied input minus the controller's command
    /// ([`ilc_lifted::closed_loop_input_response`]) is removed too.
    Applied,
}

/// What the learner's lifted model takes for the effect of a thrust command
/// (`learning.thrust_effectiveness`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ThrustEffectiveness {
    /// `model` (the default): the nominal model's, along the reference.
    Model,
    /// `identified`: the nominal model's times a factor `kappa` identified from the flights:
    /// the change of the measured disturbance between consecutive measured flights regressed
    /// on the model's response to their change of thrust. The repetitive disturbance cancels
    /// in the change; what stays is the part of the true response to the input that the
    /// model lacks. Feedforward only.
    Identified,
}

/// What the measurement smoother (`learning.measurement_cutoff_s`) smooths before the
/// Kalman update of Eq. (14) (`learning.measurement_smoothing`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeasurementSmoothing {
    /// `innovation`: the flight's innovation about the estimate's prediction,
    /// `C d^ + S (z - C d^)` ([`ilc_estimation::MeasurementSmoother::smooth_innovation`]).
    /// Each flight's correction is smooth, and the estimate's fixed point is `z` itself: the
    /// detail of the disturbance finer than the cutoff is learned over flights.
    Innovation,
    /// `measurement` (the default): the measurement itself, `S z`. The estimate's fixed
    /// point is `S z`: the detail finer than the cutoff is never learned (the noise-free
    /// default-reference campaign stops at 2.6 times its achievable floor).
    Measurement,
}

/// Where the learner's lifted model (Eqs. (9)-(10)) is linearised
/// (`learning.linearization`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Linearization {
    /// `reference` (the paper's, and a stream's default): once, along the planned
    /// trajectory.
    Reference,
    /// `estimated` (the default of a campaign): after every measured flight again, along
    /// the states the learner
    /// estimates for that flight (the reference plus the lifted model's prediction
    /// `F u + d^` after the Kalman update) with the plan's inputs, as in nonlinear ILC
    /// (Volckaert, Diehl & Swevers 2013); in reference mode closed by the same controller
    /// gains. The estimate is carried to the new model so that its prediction at the
    /// flight's input stays what it was.
    Estimated,
}

/// Which air the learner's envelope rows of Eq. (22) take their temperature from
/// (`learning.air_temperature`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AirTemperature {
    /// `measured` (the default): its model's temperature plus the offset learned from the
    /// static air temperature the flights report along the reference
    /// ([`ilc_sim::Flight::measured_temperature_k`]), a repetitive disturbance of its own,
    /// estimated per sample by the filter of Eqs. (13)-(14) with `C = 1`
    /// (`learning.temperature_std_k`). The speed limits `V_MO` and `M_MO` hold for the
    /// Mach number and the airspeed of the air the aircraft flies in.
    Measured,
    /// `model`: its model's own, ISA or the forecast's (`[learning.weather]`).
    Model,
}

/// What bounds the learner's thrust from above (`learning.thrust_limit`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ThrustLimit {
    /// `learned` (the default): its model's maximum climb thrust, tightened near where a
    /// flight's engine clipped to the maximum it gave there (`ThrustLimits` of the runner's
    /// campaign: the applied thrust at a saturation over the model's maximum at the measured
    /// state and air).
    Learned,
    /// `model`: its model's maximum climb thrust (BADA's) alone.
    Model,
}

/// The `[truth]` table, checked.
pub(super) struct Truth {
    truth: ModelParameters,
    mass_offset_line: usize,
    truth_aircraft: Option<AircraftChoice>,
    effects: ilc_sim::TruthEffects,
    weather: Option<RouteWeather>,
}

/// The format of a weather file (`truth.weather.format`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum WeatherFormat {
    /// GRIB2 (ERA5 or GFS on pressure levels).
    Grib2,
    /// A table in openap-top's convention.
    Csv,
}

impl WeatherFormat {
    /// The format a file's extension names, if it names one.
    fn of_extension(path: &Path) -> Option<Self> {
        let extension = path.extension()?.to_str()?.to_ascii_lowercase();
        match extension.as_str() {
            "grib2" | "grb2" | "grib" | "grb" => Some(Self::Grib2),
            "csv" => Some(Self::Csv),
            _ => None,
        }
    }
}

/// A validated campaign (SI).
#[derive(Clone, Debug)]
pub struct CampaignConfig {
    /// Campaign name (the default output directory's name).
    pub name: String,
    /// The campaign seed; each flight's seed derives from it.
    pub seed: u64,
    /// Flights to fly and learn from.
    pub flights: usize,
    /// Where the reference comes from.
    pub reference: ReferenceSource,
    /// The route of the procedure (`procedure`), if any: its fixes give the 4-D time errors
    /// and its legs the course a wind is resolved on without `truth.course_deg`.
    pub route: Option<Route>,
    /// When flight 1 is at its gate (the first sample of its trajectory), UTC: the
    /// timestamps of the traffic export start here (`start_time`).
    pub start_time: jiff::Timestamp,
    /// The time between consecutive flights' gates, s (`departure_interval_s`): flight `j`
    /// is at its gate at `start_time + (j - 1) * departure_interval_s`.
    pub departure_interval_s: f64,
    /// A BADA 3 directory, or the bundled open A320.
    pub bada_dir: Option<PathBuf>,
    /// The aircraft code.
    pub aircraft_code: String,
    /// The true aircraft's parameters: the repetitive disturbance. Its wind is resolved on
    /// `truth.course_deg`, or without it on the procedure's route (`truth.course`).
    pub truth: ModelParameters,
    /// The weather the true aircraft flies through (`[truth.weather]`), sampled along the
    /// route; its wind is `truth.wind`.
    pub weather: Option<RouteWeather>,
    /// The learner's model parameters: the nominal aircraft (every factor 1) in ISA and calm
    /// air, or in the wind and temperature of its forecast (`[learning.weather]`), the wind
    /// resolved on the route's legs. Its lifted model, envelope rows and the reference's plan
    /// are this model's; it reads the forecast from flight 1's gate time (`start_time`) on.
    pub learner_model: ModelParameters,
    /// The learner's forecast (`[learning.weather]`), sampled along the route; its wind and
    /// temperature are `learner_model`'s.
    pub forecast: Option<RouteWeather>,
    /// How the repetitive truth drifts between flights (`[drift]`).
    pub drift: ilc_sim::DriftSettings,
    /// The BADA 3 data set the true aircraft flies (`[truth.aircraft]`), when it is not the
    /// learner's: its own forces, engine, mass limits and envelope make the truth, and the
    /// `truth.*` factors apply on top of it.
    pub truth_aircraft: Option<AircraftChoice>,
    /// The effects of the true aircraft that the nominal model lacks (thrust lapse with
    /// Mach, drag rise, spool lag; `truth.*`), all off by default. The true aircraft only:
    /// the noise floor's nominal aircraft flies without them.
    pub truth_effects: ilc_sim::TruthEffects,
    /// The non-repetitive noise.
    pub noise: ilc_sim::NoiseSettings,
    /// Learning settings.
    pub learning: Learning,
    /// Flights of the nominal aircraft under noise alone that give the noise floor.
    pub noise_floor_flights: usize,
    /// How the aircraft flies.
    pub mode: FlightMode,
    /// What the campaign does after a failed flight (`flight.on_failure`).
    pub on_failure: FailurePolicy,
    /// Where a simulated flight stops: it has left the flight envelope (`[hard_limits]`).
    pub hard_limits: ilc_sim::HardLimits,
    /// A departure stream (`[stream]`): each flight a new aircraft; `None`, the paper's
    /// campaign of one aircraft.
    pub stream: Option<StreamSettings>,
    /// The campaign file as named, for errors found after loading ([`Self::validate_mass`]).
    file: String,
    /// The line of `truth.mass_offset_kg` (of its table, or 1, when it is absent).
    mass_offset_line: usize,
}

/// The take-off masses of a stream's aircraft (`stream.mass_kg` or `stream.masses_kg`), kg:
/// the load sheet's, which the learner plans for.
#[derive(Clone, Debug, PartialEq)]
pub enum StreamMasses {
    /// Drawn uniformly in `[min_kg, max_kg]` per aircraft from the campaign file's `seed`.
    Uniform {
        /// The lightest, kg.
        min_kg: f64,
        /// The heaviest, kg.
        max_kg: f64,
    },
    /// One per aircraft, in order.
    Listed(Vec<f64>),
}

/// A learner of a stream (`stream.learners`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StreamLearner {
    /// Plans only: every aircraft flies its own plan, nothing is learned.
    None,
    /// The paper's learner, each aircraft the next iteration of one system: its lifted
    /// vectors (the estimate, its covariance, the decision) are matched by time sample, cut
    /// to a shorter aircraft's climb and padded with the prior for a longer one.
    Iteration,
    /// Learns what the stream shares in a form no trajectory owns: the atmosphere along the
    /// route from what the flights downlink, and the fleet's force error as factors on the
    /// thrust and the drag by Mach number; each aircraft's update is solved on its own
    /// model with that estimate (docs/stream.md).
    Transfer,
}

impl StreamLearner {
    /// Every learner, in the order a stream runs and reports them.
    pub const ALL: [Self; 3] = [Self::None, Self::Iteration, Self::Transfer];

    /// Its name in `stream.learners` and the outputs.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Iteration => "iteration",
            Self::Transfer => "transfer",
        }
    }
}

/// A departure stream (`[stream]`): each flight is a new aircraft with its own take-off mass,
/// its own plan, and its own truth around the fleet's (`[truth]`).
#[derive(Clone, Debug, PartialEq)]
pub struct StreamSettings {
    /// The aircraft's load-sheet masses.
    pub masses: StreamMasses,
    /// The std of an aircraft's thrust factor around the fleet's `truth.thrust_factor`,
    /// relative (0.01: 1 %), drawn per aircraft from the file's `seed`.
    pub thrust_factor_std: f64,
    /// The same for the drag factor.
    pub drag_factor_std: f64,
    /// The std of the load sheet's error, kg: an aircraft's true mass is its load-sheet
    /// mass plus `truth.mass_offset_kg` plus this error, drawn per aircraft (0: exact).
    pub load_sheet_error_kg: f64,
    /// The learners flown side by side, in [`StreamLearner::ALL`]'s order.
    pub learners: Vec<StreamLearner>,
    /// The transfer learner's filters.
    pub transfer: TransferSettings,
    /// The stream's aircraft types: the campaign's `[aircraft]` first, then the
    /// `[[stream.types]]` in the file's order.
    pub types: Vec<StreamType>,
    /// Each flight's type, an index into `types` (`stream.codes`; without it, every flight
    /// the campaign's `[aircraft]`).
    pub type_of: Vec<usize>,
}

/// An aircraft type of a stream: its BADA data set, its plan and its masses.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamType {
    /// Its BADA code, as `stream.codes` names it.
    pub code: String,
    /// Its BADA 3 directory, or `None` for the bundled open A320.
    pub bada_dir: Option<PathBuf>,
    /// Its own planner configuration, whose `[aircraft]` must be this type's data set:
    /// `reference.plan` for the campaign's type; `None`, the stream's `reference.plan` flown
    /// by this type's data set (its `[aircraft]` replaced).
    pub plan: Option<PathBuf>,
    /// The range its load-sheet masses are drawn from, `[min, max]` kg (`stream.mass_kg`, or
    /// the type's `mass_kg`); `None` where `stream.masses_kg` lists them.
    pub mass_kg: Option<[f64; 2]>,
    /// The line of its masses (its `mass_kg`, else its table's; the campaign's type's
    /// `stream.mass_kg` or `stream.masses_kg`), for the mass errors found after loading.
    pub(crate) line: usize,
}

/// The filters of the transfer learner (`[stream.transfer]`): what it assumes of the
/// atmosphere's variation between departures and of the aircraft's spread about the fleet.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferSettings {
    /// The std of a departure's own wind about the morning's, per component and altitude,
    /// m/s, the downlink's error included: the measurement noise of the wind's filter.
    pub wind_std_m_s: f64,
    /// The std of the morning's wind's change from one departure to the next, m/s: the
    /// filter's process noise.
    pub wind_drift_m_s: f64,
    /// The same two for the temperature deviation, K.
    pub temperature_std_k: f64,
    /// The process noise of the temperature deviation, K per departure.
    pub temperature_drift_k: f64,
    /// The prior std of the fleet's thrust and drag factors about the model's (relative).
    pub factor_std: f64,
    /// The std of one aircraft's factors about the fleet's (relative): what keeps an
    /// aircraft's own error, and what its flight's noise leaves in its fit, out of the
    /// fleet's estimate.
    pub aircraft_factor_std: f64,
    /// The prior correlation of two types' force errors, factor by factor, in a mixed stream:
    /// the share of a type's error that the fleet's types have in common (its deterioration
    /// in service, the effects every BADA model lacks), the rest its data set's own. 0: the
    /// types learn their errors apart; a stream of one type does not depend on it.
    pub type_correlation: f64,
}

impl Default for TransferSettings {
    fn default() -> Self {
        Self {
            wind_std_m_s: 3.0,
            wind_drift_m_s: 1.0,
            temperature_std_k: 0.5,
            temperature_drift_k: 0.2,
            factor_std: 0.05,
            aircraft_factor_std: 0.003,
            type_correlation: 0.5,
        }
    }
}

/// An aircraft of a BADA 3 directory, or of the bundled data set (`bada_dir` `None`).
#[derive(Clone, Debug, PartialEq)]
pub struct AircraftChoice {
    /// The BADA 3 directory, or `None` for the bundled open A320.
    pub bada_dir: Option<PathBuf>,
    /// The ICAO or file code.
    pub code: String,
}

/// The source of the planned reference.
#[derive(Clone, Debug, PartialEq)]
pub enum ReferenceSource {
    /// A reference JSON written by `ilc plan` or `cargo xtask fixtures`.
    File(PathBuf),
    /// A planner configuration, planned when the campaign starts.
    Plan(PathBuf),
    /// A planner configuration whose aircraft flies its APF climb schedule (at the
    /// configuration's thrust fraction) from its initial state to its cruise altitude.
    Schedule(PathBuf),
}

impl std::fmt::Display for ReferenceSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::File(path) => write!(f, "file {}", path.display()),
            Self::Plan(path) => write!(f, "plan {}", path.display()),
            Self::Schedule(path) => write!(f, "schedule {}", path.display()),
        }
    }
}

/// The learner's settings.
#[derive(Clone, Debug)]
pub struct Learning {
    /// The input update's settings.
    pub update: ilc_update::UpdateSettings,
    /// Characteristic magnitudes of `V, gamma, x, h, m` (Eq. (18)).
    pub state_scale: [f64; 5],
    /// Weights of the states in the cost and in e_w (Eq. (24)).
    pub state_weight: [f64; 5],
    /// Characteristic magnitudes of `T, C_L`.
    pub input_scale: [f64; 2],
    /// Kalman `P0`, `Omega`, `M` standard deviations per state.
    pub p0_std: [f64; 5],
    /// See `p0_std`.
    pub omega_std: [f64; 5],
    /// See `p0_std`.
    pub kalman_measurement_std: [f64; 5],
    /// How `Omega` changes over flights (`learning.omega_schedule_*`).
    pub omega_schedule: ilc_estimation::OmegaSchedule,
    /// Which initial deviation the learner uses (`learning.initial_deviation`).
    pub initial_deviation: InitialDeviation,
    /// Which input the Kalman measurement removes (`learning.measured_input`).
    pub measured_input: MeasuredInput,
    /// The relative error `epsilon` of the lifted model's response to a change of the
    /// decision (`learning.model_error`): before a flight's Kalman update the covariance of
    /// each entry of the disturbance grows by `(epsilon (F du)_i)^2`, `du` the change of the
    /// decision since the last measured flight, so that an estimate made at other inputs
    /// is trusted less (0: off).
    pub model_error: f64,
    /// What the lifted model takes for the thrust's effect (`learning.thrust_effectiveness`).
    pub thrust_effectiveness: ThrustEffectiveness,
    /// Where the lifted model is linearised (`learning.linearization`).
    pub linearization: Linearization,
    /// Where the envelope rows take the air's temperature from (`learning.air_temperature`).
    pub air_temperature: AirTemperature,
    /// What bounds the thrust from above (`learning.thrust_limit`).
    pub thrust_limit: ThrustLimit,
    /// The standard deviations `P0`, `Omega`, `M` of the filter of the learned temperature
    /// offset, K (`learning.temperature_std_k`).
    pub temperature_std_k: [f64; 3],
    /// `z` of the margin on `V_MO` and `M_MO`, in standard deviations of the prediction's
    /// error there, the Kalman filter's and the flights' measured one pooled, or the larger
    /// of them (`learning.speed_margin_sigma`; 0: none).
    pub speed_margin_sigma: f64,
    /// How the margin's two standard deviations combine: `Some(nu0)` (the default, `nu0` 1),
    /// pooled, the Kalman filter's counting as `nu0` flights against the flights measured so
    /// far (`learning.speed_margin_prior_flights`); `None`, the larger of them
    /// (`learning.speed_margin_spread = "larger"`); `margin::spread` of the runner's campaign.
    pub speed_margin_prior_flights: Option<f64>,
    /// The cutoff period of the Whittaker-Henderson smoother each flight's measurement
    /// passes before the Kalman update, s (`learning.measurement_cutoff_s`; 0: none;
    /// [`ilc_estimation::MeasurementSmoother`]).
    pub measurement_cutoff_s: f64,
    /// What that smoother smooths (`learning.measurement_smoothing`).
    pub measurement_smoothing: MeasurementSmoothing,
}

/// The text of a campaign file, or an error at the line of its first byte that is not UTF-8.
fn utf8_text(file: &str, bytes: Vec<u8>) -> Result<String> {
    String::from_utf8(bytes).map_err(|e| {
        let valid = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        // The prefix is valid UTF-8 by construction; it locates the bad byte's line.
        let text = std::str::from_utf8(&bytes[..valid]).unwrap_or_default();
        Source { file, text }
            .error(
                Some(valid..valid),
                "TOML syntax",
                format!(
                    "byte {:#04x} at offset {valid} is not UTF-8; expected a UTF-8 text file",
                    bytes[valid]
                ),
            )
            .into()
    })
}

impl CampaignConfig {
    /// Reads and validates a campaign file; paths in it are relative to it. Every error names
    /// the file, the line and the key.
    pub fn load(path: &Path) -> Result<Self> {
        let file = path.display().to_string();
        let bytes =
            std::fs::read(path).with_context(|| format!("{file}: cannot read the campaign"))?;
        let text = utf8_text(&file, bytes)?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_text(&file, &base, &text)
    }

    /// Parses and validates a campaign's text; `file` names it in errors and `base` is the
    /// directory its relative paths start from (the files they name must exist).
    pub(crate) fn from_text(file: &str, base: &Path, text: &str) -> Result<Self> {
        let source = Source { file, text };
        let mut raw: Raw = toml::from_str(text).map_err(|e| source.toml_error(&e))?;
        let checker = Checker { source, base };
        let name = checker.name(
            &raw.name,
            "name",
            "a campaign name (it names the default output directory)",
        )?;
        if name == "." || name == ".." || name.contains(['/', '\\']) {
            return Err(checker.fail(
                Some(raw.name.span()),
                "name",
                format!(
                    "{name:?}: expected a campaign name without '/' or '\\' that is not '.' or \
                     '..' (it names the default output directory)"
                ),
            ));
        }
        let flights = checker.count(&raw.flights, "flights", 1, MAX_FLIGHTS)?;
        let start_time = checker.start_time(&raw.start_time)?;
        let route = match &raw.procedure {
            Some(p) => {
                let path = checker.path(p, "procedure", PathKind::File)?;
                Some(crate::procedure::load(&path)?.route())
            }
            None => None,
        };
        let reference = checker.reference(&raw.reference)?;
        let departure_interval_s = checker.number(
            &raw.departure_interval_s,
            "departure_interval_s",
            DEFAULT_DEPARTURE_INTERVAL_S,
            check::finite_nonnegative,
            "a time between departures of at least 0 s",
        )?;
        let (bada_dir, aircraft_code) = checker.aircraft(raw.aircraft, "aircraft")?;
        let procedure_span = raw.procedure.as_ref().map(Spanned::span).unwrap_or_default();
        let truth_course_deg =
            raw.truth.as_ref().and_then(|t| t.get_ref().course_deg.as_ref().map(Spanned::span));
        let forecast = match raw.learning.as_mut().and_then(|l| l.get_mut().weather.take()) {
            Some(weather) => Some(checker.forecast(
                &weather,
                &reference,
                truth_course_deg,
                route.as_ref().map(|r| (r, procedure_span.clone())),
                start_time,
            )?),
            None => None,
        };
        let (forecast, learner_model) = match forecast {
            Some((forecast, params)) => (Some(forecast), params),
            None => (None, ModelParameters::nominal()),
        };
        let Truth { truth, mass_offset_line, truth_aircraft, effects: truth_effects, weather } =
            checker.truth(raw.truth, route.as_ref().map(|r| (r, procedure_span)), start_time)?;
        let noise = checker.noise(raw.noise)?;
        let gate_varies = noise.initial_state_std.iter().any(|std| *std != 0.0);
        let (mode, on_failure) = checker.flight(raw.flight)?;
        let reference_mode = matches!(mode, FlightMode::Reference { .. });
        let learning =
            checker.learning(raw.learning, gate_varies, reference_mode, raw.stream.is_some())?;
        let (noise_floor, _) = section(raw.noise_floor);
        let noise_floor_flights = match &noise_floor.flights {
            Some(n) => checker.count(n, "noise_floor.flights", 1, MAX_FLIGHTS)?,
            None => DEFAULT_NOISE_FLOOR_FLIGHTS,
        };
        let hard_limits = checker.hard_limits(raw.hard_limits)?;
        let drift = checker.drift(raw.drift)?;
        let stream = checker.stream(
            raw.stream,
            flights,
            &raw.reference,
            &reference,
            &learning,
            &mode,
            (&bada_dir, &aircraft_code),
            truth_aircraft.as_ref(),
        )?;
        Ok(Self {
            name,
            seed: raw.seed,
            flights,
            reference,
            route,
            start_time,
            departure_interval_s,
            bada_dir,
            aircraft_code,
            truth,
            weather,
            learner_model,
            forecast,
            drift,
            truth_aircraft,
            truth_effects,
            noise,
            learning,
            noise_floor_flights,
            mode,
            on_failure,
            hard_limits,
            stream,
            file: file.to_owned(),
            mass_offset_line,
        })
    }

    /// When flight `j` (1-based) is at its gate, s after `start_time`: `(j - 1) *
    /// departure_interval_s`.
    pub fn gate_time_s(&self, j: usize) -> f64 {
        (j - 1) as f64 * self.departure_interval_s
    }

    /// The instant `offset_s` seconds after `start_time` (an error outside jiff's range of
    /// years -9999 to 9999).
    pub fn instant(&self, offset_s: f64) -> Result<jiff::Timestamp> {
        let offset = jiff::SignedDuration::try_from_secs_f64(offset_s)?;
        Ok(self.start_time.checked_add(offset)?)
    }

    /// Flight `j`'s drift of the repetitive truth in the campaign of seed `seed`: the random
    /// walk of `[drift]`, and where the flight starts on the time axis of the truth's weather
    /// (its gate time).
    pub fn drift_of(&self, seed: u64, j: usize) -> ilc_sim::FlightDrift {
        ilc_sim::FlightDrift { start_s: self.gate_time_s(j), ..self.drift.at(seed, j) }
    }

    /// Whether the repetitive truth differs from flight to flight: it drifts (`[drift]`), or
    /// its weather changes in time and the flights depart at different times.
    pub fn truth_varies(&self) -> bool {
        !self.drift.is_none()
            || (self.truth.wind.varies_in_time() && self.departure_interval_s > 0.0)
    }

    /// Checks that the truth's weather covers every flight of `reference`, and the learner's
    /// forecast the reference itself: the route to the reference's end, and, where the
    /// weather has several times, the time from the first flight's gate to the last flight's
    /// end (the forecast: to the end of flight 1, which the reference is planned for). The
    /// error names the weather file and what is missing.
    pub fn validate_weather(&self, reference: &ilc_planner::Reference) -> Result<()> {
        let climb_s = reference.inputs.len() as f64 * reference.dt_s;
        // The truth's weather from the first flight's gate to the last flight's end; the
        // learner's forecast over the reference, planned from flight 1's gate.
        let last_flight = self.gate_time_s(self.flights) + climb_s;
        let truth = self.weather.as_ref().map(|w| (w, last_flight, "the flights"));
        let planned = self.gate_time_s(1) + climb_s;
        let forecast = self.forecast.as_ref().map(|w| (w, planned, "the reference's (flight 1)"));
        for (weather, last, what) in truth.into_iter().chain(forecast) {
            self.check_coverage(weather, reference, last, what)?;
        }
        Ok(())
    }

    /// Checks that `weather` covers the route to the reference's end and, where it has
    /// several times, the time from flight 1's gate to `last` (s after `start_time`), the
    /// end of `what` (for the error).
    fn check_coverage(
        &self,
        weather: &RouteWeather,
        reference: &ilc_planner::Reference,
        last: f64,
        what: &str,
    ) -> Result<()> {
        let source = &weather.source;
        let final_x_m = reference.states.last().map_or(0.0, |s| s[ilc_dynamics::vertical::X]);
        if final_x_m > weather.covered_m {
            anyhow::bail!(
                "{source}: the grid covers the route to {:.1} km along it, the reference flies \
                 to {:.1} km: expected a grid that covers the whole climb",
                weather.covered_m / 1e3,
                final_x_m / 1e3
            );
        }
        let times = weather.wind.times_s();
        if times.len() > 1 {
            let first = self.gate_time_s(1);
            let (t0, t1) = (times[0], times[times.len() - 1]);
            if first < t0 || last > t1 {
                let utc =
                    |s: f64| self.instant(s).map_or_else(|_| format!("{s} s"), |t| t.to_string());
                anyhow::bail!(
                    "{source}: its times run from {} to {}, {what} from {} to {}: expected \
                     a weather file whose times cover every flight (start_time, \
                     departure_interval_s)",
                    utc(t0),
                    utc(t1),
                    utc(first),
                    utc(last)
                );
            }
        }
        Ok(())
    }

    /// The code of the aircraft the truth flies: `[truth.aircraft]`'s, else the learner's.
    pub fn truth_aircraft_code(&self) -> &str {
        self.truth_aircraft.as_ref().map_or(&self.aircraft_code, |choice| &choice.code)
    }

    /// The flights one campaign flies, its floors' included: its own, the noise floor's, and
    /// the achievable floor's `noise_floor.flights` once, or once per flight when the truth
    /// drifts (the progress bars count them).
    pub fn flights_flown(&self) -> usize {
        let floor_solves = if self.truth_varies() { self.flights } else { 1 };
        self.flights + (1 + floor_solves) * self.noise_floor_flights
    }

    /// The file's error for aircraft `j` of the stream, whose load-sheet mass `mass_kg` (or
    /// its true mass) is not one `aircraft` can be: at the line of the stream's masses.
    pub fn stream_mass_error(&self, j: usize, message: String) -> anyhow::Error {
        let (line, key) = match &self.stream {
            Some(s) => {
                // Listed masses are all at `stream.masses_kg`, the campaign's type's line.
                let t = match s.masses {
                    StreamMasses::Listed(_) => 0,
                    StreamMasses::Uniform { .. } => {
                        s.type_of.get(j.wrapping_sub(1)).copied().unwrap_or(0)
                    }
                };
                let key = match (&s.masses, t) {
                    (StreamMasses::Listed(_), _) => "stream.masses_kg".to_owned(),
                    (_, 0) => "stream.mass_kg".to_owned(),
                    (_, t) => format!("stream.types[{}].mass_kg", t - 1),
                };
                (s.types.get(t).map_or(1, |kind| kind.line), key)
            }
            None => (1, "stream".into()),
        };
        FileError::new(&self.file, Some(line), &key, format!("aircraft {j}: {message}")).into()
    }

    /// Checks that the true aircraft's initial mass, the planned initial mass
    /// `initial_mass_kg` (the reference's first state) plus `truth.mass_offset_kg`, lies within
    /// the true `aircraft`'s BADA mass limits `[m_min, m_max]` (the `[truth.aircraft]`'s where
    /// there is one); the error names the file, the key's line (its table's when it is
    /// absent), the resulting mass and the limits.
    pub fn validate_mass(&self, aircraft: &ilc_bada::Aircraft, initial_mass_kg: f64) -> Result<()> {
        let true_mass_kg = self.truth.initial_mass_kg(initial_mass_kg);
        let (m_min, m_max) = (aircraft.minimum_mass_kg(), aircraft.maximum_mass_kg());
        if true_mass_kg >= m_min && true_mass_kg <= m_max {
            return Ok(());
        }
        let offset_kg = self.truth.mass_offset_kg;
        Err(FileError::new(
            &self.file,
            Some(self.mass_offset_line),
            "truth.mass_offset_kg",
            format!(
                "{offset_kg}: the planned initial mass {initial_mass_kg:.1} + {offset_kg} = \
                 {true_mass_kg:.1} kg lies outside the mass limits [{m_min}, {m_max}] kg of the \
                 true aircraft {}; expected an offset in [{:.1}, {:.1}] kg",
                aircraft.opf.code,
                m_min - initial_mass_kg,
                m_max - initial_mass_kg
            ),
        )
        .into())
    }
}
