//! One campaign: flights of the true aircraft, each preceded, at its gate, by the input update
//! (Eqs. (15)-(17)) and its reference (Eq. (19)) for its own measured initial deviation, and
//! followed by the Kalman update of the disturbance estimate (Eqs. (13)-(14)); and the noise
//! floor.

use super::config::{
    AirTemperature, CampaignConfig, FailurePolicy, FlightMode, InitialDeviation, Linearization,
    MeasuredInput, MeasurementSmoothing, ThrustEffectiveness, ThrustLimit,
};
use anyhow::{Context, Result, bail};
use faer::{Col, ColRef};
use ilc_atmosphere::units::KT_M_S;
use ilc_dynamics::linearize::{Matrix, linearize_along};
use ilc_dynamics::vertical::{H, M, NU, NX, THRUST, X};
use ilc_dynamics::{Discretization, ModelParameters, OutputSelection, VerticalModel};
use ilc_envelope::EnvelopeSettings;
use ilc_estimation::{
    Covariance, KalmanFilter, KalmanSettings, MeasurementSmoother, disturbance_measurement,
    input_free_measurement,
};
use ilc_lifted::{LiftedSystem, Scaling, closed_loop, closed_loop_input_response};
use ilc_planner::Reference;
use ilc_sim::{
    Controller, Feedforward, Flight, FlightDrift, Scenario, Simulator, Tracking, flight_seed,
    lqr_gains,
};
use ilc_update::envelope::{envelope_constraints, temperature_tightening};
use ilc_update::{InputUpdate, next_reference, next_reference_at_gate};
use std::time::Instant;

mod achievable;
mod margin;
mod temperature;
mod thrust;
pub(crate) mod transfer;
pub use achievable::{AchievableFloor, FloorMargin, FloorSolve};
pub use margin::SpeedErrors;
pub use thrust::ThrustLimits;
pub use transfer::TransferState;

/// How far above `V_MO` the overspeed warning sounds, kt: the A320's (its FCOM: the warning
/// at `V_MO` + 4 kt or `M_MO` + 0.006), which the outputs count the flights that reached.
pub const OVERSPEED_WARNING_KT: f64 = 4.0;
/// How far above `M_MO` the overspeed warning sounds (the A320's).
pub const OVERSPEED_WARNING_MACH: f64 = 0.006;

/// The range an identified thrust effectiveness is kept in: a fit outside it says more about
/// the flights than about the engine.
const KAPPA_RANGE: (f64, f64) = (0.5, 1.5);

/// The scalars one flight gave: what a campaign keeps of every flight (and checkpoints).
#[derive(Clone, Debug)]
pub struct FlightSummary {
    /// Flight index, from 1.
    pub j: usize,
    /// e_w of Eq. (24) on the measured deviations.
    pub weighted_error: f64,
    /// RMS of each state's measured deviation.
    pub rms: [f64; NX],
    /// Largest absolute measured deviation of each state.
    pub max_abs: [f64; NX],
    /// True altitude minus planned altitude at the end of the climb, m.
    pub final_alt_error_m: f64,
    /// True fuel burned, kg.
    pub fuel_kg: f64,
    /// The total variation of each applied input over the flight ([`total_variation`]):
    /// thrust N, `C_L` 1. NaN for a flight that failed.
    pub input_variation: [f64; NU],
    /// Time errors at the waypoints (true minus planned time at their along-track
    /// positions), s: `(name, error)`.
    pub waypoint_time_errors_s: Vec<(String, f64)>,
    /// The update solved at this aircraft's gate, which gave this flight its input and
    /// reference (from the estimate after the previous flight and this aircraft's measured
    /// initial deviation): its status, or why there was none (the first flight, or the
    /// previous flight failed).
    pub update_status: String,
    /// Interior-point iterations of that update.
    pub update_iterations: u32,
    /// Wall time of that update and its reference (Eq. (19)) at the gate, ms.
    pub update_ms: f64,
    /// Envelope excursions and engine saturations of the true flight.
    pub envelope_events: Vec<EventRecord>,
    /// Whether the flight stopped early (it left the envelope or a state turned
    /// non-finite), and why.
    pub stopped: Option<String>,
    /// Whether the flight failed (stopped early): it gave no measurement, the filter made its
    /// time update alone, the next aircraft's update is skipped, and it flies by
    /// `flight.on_failure`.
    pub failed: bool,
    /// Whether the update at this aircraft's gate gave it a reference (Eq. (19)).
    pub has_handed_reference: bool,
    /// The thrust effectiveness `kappa` the learner's model takes after this flight
    /// (`learning.thrust_effectiveness = "identified"`), or `None`.
    pub thrust_effectiveness: Option<f64>,
}

/// One envelope event of a true flight, as the outputs give it: a run of consecutive samples
/// at which the true aircraft exceeded one limit of Eq. (22) of its own data set, or at
/// which its engine clipped the commanded thrust.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EventRecord {
    /// The limit's key ([`ilc_envelope::Limit::key`]: `V_MO`, `M_MO`, `thrust_max`, ...).
    pub limit: String,
    /// `exceeded` (the limit's `g(x, u) > 0`) or `saturated` (the engine clipped the
    /// commanded thrust to its maximum or idle).
    pub kind: String,
    /// The first sample of the run.
    pub first_sample: usize,
    /// The last sample of the run.
    pub last_sample: usize,
    /// The sample of the worst excess.
    pub worst_sample: usize,
    /// The worst excess over the run, the limit's SI unit: `g(x, u)` of Eq. (22) (m/s for
    /// `V_MO` and `V_min`, Mach for `M_MO`, N for thrust, rad for `gamma`, m for `h_max`,
    /// m/s^2 for `a_l`, `a_n`, 1 for `C_L`), or the thrust clipped off, N.
    pub worst_excess: f64,
}

impl EventRecord {
    /// The kinds of event, as [`EventRecord::kind`] spells them.
    pub const KINDS: [&'static str; 2] = ["exceeded", "saturated"];

    /// The record of the simulator's event.
    pub fn of(event: &ilc_sim::EnvelopeEvent) -> Self {
        let kind = match event.kind {
            ilc_sim::EventKind::Saturated => Self::KINDS[1],
            _ => Self::KINDS[0],
        };
        Self {
            limit: event.key.into(),
            kind: kind.into(),
            first_sample: event.first_k,
            last_sample: event.last_k,
            worst_sample: event.worst_k,
            worst_excess: event.value,
        }
    }

    /// Whether this is the true aircraft exceeding its `V_MO` or `M_MO` (an overspeed).
    pub fn is_overspeed(&self) -> bool {
        self.kind == Self::KINDS[0] && (self.limit == "V_MO" || self.limit == "M_MO")
    }

    /// Whether this overspeed reached the overspeed warning: `V_MO` +
    /// [`OVERSPEED_WARNING_KT`] or `M_MO` + [`OVERSPEED_WARNING_MACH`].
    pub fn is_overspeed_warning(&self) -> bool {
        self.is_overspeed()
            && self.worst_excess
                >= if self.limit == "V_MO" {
                    OVERSPEED_WARNING_KT * KT_M_S
                } else {
                    OVERSPEED_WARNING_MACH
                }
    }
}

/// The total variation of each input over the samples, `sum_k |u(k+1)_i - u(k)_i|`: how
/// much an engine and a wing must move to fly them.
pub fn total_variation(inputs: &[[f64; NU]]) -> [f64; NU] {
    std::array::from_fn(|i| inputs.windows(2).map(|w| (w[1][i] - w[0][i]).abs()).sum())
}

/// The trajectory of one flight: true states, measured states, applied inputs, and the
/// reference handed to this aircraft at its gate (Eq. (19)). [`Learner::run`] hands it to its
/// `after_flight` hook and drops it, so that a campaign's memory does not grow with its
/// flights; the plots read the flights they draw back from `trajectories/`.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// True states, samples `0..=N` (fewer if the flight stopped early).
    pub true_states: Vec<[f64; NX]>,
    /// Measured states, samples `0..=N`.
    pub measured: Vec<[f64; NX]>,
    /// Inputs applied by the engine and wing, `0..N`.
    pub applied_inputs: Vec<[f64; NU]>,
    /// The reference handed to this aircraft at its gate, samples `0..=N`, if the update
    /// there succeeded: in feedforward the learner's model's prediction under its input (the
    /// nominal model's, or with an identified thrust effectiveness the campaign's), `x_N`
    /// of Eq. (19) with the free response of its initial deviation (`x_N(0) = x*(0) + x~0`,
    /// `x~0` as the learner uses it, see `learning.initial_deviation`); in reference mode
    /// what its tracking controller follows, `x*(k) + r~(k)` for `k = 0..N-1`, and no value
    /// (NaN) at `N`, where the controller no longer acts.
    pub handed_reference: Option<Vec<[f64; NX]>>,
    /// The air's temperature deviation from ISA at each true state, K: the truth's, drifted,
    /// with this flight's variation, plus a weather file's field (the Mach number and CAS of
    /// its trajectory file are in it).
    pub isa_dev_k: Vec<f64>,
    /// The static air temperature the aircraft reported at each sample, K.
    pub measured_temperature_k: Vec<f64>,
}

/// What one flight gave: its summary and, where it is held, its trajectory.
#[derive(Clone, Debug)]
pub struct FlightRecord {
    /// The scalars.
    pub summary: FlightSummary,
    /// The trajectory, for the flights read back to be drawn; `None` for the others.
    pub trajectory: Option<Trajectory>,
}

/// Where a campaign stands after a complete flight: everything the next flight and the
/// final outputs need, so that a campaign resumed from it (see `checkpoint`) continues
/// exactly. The next aircraft's update is solved at its gate, from this state and its own
/// measured initial deviation, so it is not part of the state. The flights' noise (and the
/// gate's) comes from `flight_seed(seed, j)`, so no generator state is needed.
#[derive(Clone, Debug)]
pub struct CampaignState {
    /// The summaries of the flights flown, `1..=j`.
    pub records: Vec<FlightSummary>,
    /// The decision deviation (`u~` or `r~`) the next flight flies unless the update at its
    /// gate gives another: this flight's, or after a failed flight the one
    /// `flight.on_failure` keeps.
    pub decision: Vec<f64>,
    /// The decision of the last flight that completed, for `flight.on_failure = "keep_input"`.
    pub last_good_decision: Vec<f64>,
    /// The Kalman filter's learned state.
    pub kalman: ilc_estimation::FilterState,
    /// The learned state of the air's temperature along the reference
    /// (`learning.air_temperature = "measured"`).
    pub temperature: Option<ilc_estimation::FilterState>,
    /// The flights' prediction errors of the speeds, for the margin on `V_MO` and `M_MO`.
    pub speed_errors: SpeedErrors,
    /// The true engine's maximum climb thrust where the flights clipped
    /// (`learning.thrust_limit = "learned"`; nothing known with `"model"`).
    pub thrust_limits: ThrustLimits,
    /// The identification of the thrust effectiveness, when the campaign identifies it.
    pub effectiveness: Option<EffectivenessState>,
    /// The states `x(0..=N)` the campaign's model is linearised along now (with the plan's
    /// inputs), when it re-linearises (`learning.linearization = "estimated"`; none before
    /// its first measured flight).
    pub linearized: Option<Vec<[f64; NX]>>,
    /// The transfer learner's estimate of what a stream's aircraft share (a stream's
    /// `transfer` learner only).
    pub transfer: Option<TransferState>,
}

/// The identification of the thrust effectiveness `kappa` (`learning.thrust_effectiveness =
/// "identified"`): the least-squares fit of `dz ~ (kappa - 1) F dT` over the pairs of
/// consecutive measured flights, `dz` the change of the flight's input-free measurement and
/// `dT` its change of thrust input, weighted by the Kalman measurement covariance. Both are
/// taken by the learner's nominal model (`kappa = 1`) along the reference, or with
/// `learning.linearization = "estimated"` along the midpoint of the pair's flown states: a
/// re-linearised model already answers from where the aircraft flies, and a `kappa` fitted
/// along the reference would count that twice.
#[derive(Clone, Debug, PartialEq)]
pub struct EffectivenessState {
    /// The factor the learner's model takes now.
    pub kappa: f64,
    /// The fit's sum of `(F dT)^T W dz`.
    pub numerator: f64,
    /// The fit's sum of `(F dT)^T W (F dT)`.
    pub denominator: f64,
    /// The last measured flight's measured deviation from the reference, `y` of Eq. (13)
    /// (`N n_x`; empty before the first).
    pub previous_deviation: Vec<f64>,
    /// The last measured flight's initial deviation at the gate, as the learner used it
    /// (`n_x`; empty before the first).
    pub previous_gate: Vec<f64>,
    /// The last measured flight's input deviation (`N n_u`; empty before the first).
    pub previous_input: Vec<f64>,
}

/// A finished campaign.
#[derive(Clone)]
pub struct CampaignResult {
    /// One record per flight (without trajectories, as [`Learner::run`] returns them).
    pub flights: Vec<FlightRecord>,
    /// The mean e_w of flights of the nominal aircraft under noise alone.
    pub noise_floor: f64,
    /// e_w of each noise-floor flight.
    pub noise_floor_flights: Vec<f64>,
    /// The achievable floor: the e_w of the best decision for the true aircraft itself.
    pub achievable_floor: AchievableFloor,
    /// The reference.
    pub reference: Reference,
    /// Waypoints (name, along-track m) the time errors refer to.
    pub waypoints: Vec<(String, f64)>,
}

fn lifted_deviation(measured: &[[f64; NX]], reference: &[[f64; NX]]) -> Col<f64> {
    let n = reference.len() - 1;
    Col::from_fn(n * NX, |r| measured[r / NX + 1][r % NX] - reference[r / NX + 1][r % NX])
}

/// The time at which a trajectory passes `along_track_m` (linear interpolation), if it does.
fn passing_time(states: &[[f64; NX]], dt_s: f64, along_track_m: f64) -> Option<f64> {
    states.windows(2).enumerate().find_map(|(k, w)| {
        let (a, b) = (w[0][X], w[1][X]);
        (a <= along_track_m && b > along_track_m)
            .then(|| (k as f64 + (along_track_m - a) / (b - a)) * dt_s)
    })
}

/// Whether a flight flew every sample of the climb.
fn is_complete(flight: &Flight, n: usize) -> bool {
    flight.stopped.is_none() && flight.measured.len() == n + 1
}

/// What every campaign of a run shares, built once and checked before any output is
/// written: the learner's linearisation, lifted model, costs and constraints along the
/// reference, and the simulators of the true and the nominal aircraft.
pub struct Learner<'a> {
    config: &'a CampaignConfig,
    waypoints: Vec<(String, f64)>,
    reference: Reference,
    n: usize,
    /// Decision entries per sample: `n_u` (feedforward) or `n_x` (reference mode).
    nd: usize,
    lifted: LiftedSystem,
    /// The learner's model aircraft, which the model of an identified thrust effectiveness
    /// is made from.
    aircraft: ilc_bada::Aircraft,
    /// The learner's model (its aircraft in its atmosphere), whose envelope rows the learned
    /// air temperature tightens.
    nominal: VerticalModel,
    /// The tracking controller's gains `K(k)` in reference mode.
    gains: Option<Vec<Matrix<NU, NX>>>,
    state_cost: Scaling,
    input_cost: Scaling,
    constraints: ilc_update::ConstraintSet,
    kalman_settings: KalmanSettings,
    /// The smoother of each flight's measurement before the Kalman update
    /// (`learning.measurement_cutoff_s`), or none.
    smoother: Option<MeasurementSmoother>,
    truth: Simulator,
    nominal_truth: Simulator,
    /// The planned states `x*(1..=N)`, lifted.
    x_desired: Col<f64>,
    /// The decision's planned value: `u*(0..N)`, or the reference states `x*(0..N)`.
    decision_desired: Col<f64>,
    /// The planned times at the waypoints, where the reference passes them.
    planned_times: Vec<Option<f64>>,
    /// The update built by [`Learner::new`] to check the program, handed to the first
    /// campaign that starts (every campaign's update is a fresh one of the same program).
    first_update: std::sync::Mutex<Option<InputUpdate>>,
    /// The achievable floor's decision when the truth does not drift: solved once, by the
    /// first campaign that needs it, for all of them.
    floor_without_drift: std::sync::OnceLock<Result<std::sync::Arc<FloorSolve>, String>>,
}

/// The update at an aircraft's gate, as its flight's record reports it.
struct AtGate {
    /// The solver's status, or why no update was solved.
    status: String,
    /// Interior-point iterations.
    iterations: u32,
    /// Wall time of the update and its reference, ms.
    ms: f64,
    /// The reference handed to the aircraft, if the update succeeded.
    handed: Option<Vec<[f64; NX]>>,
    /// The CAS and Mach number the update predicted for the aircraft, samples `1..=N`, if
    /// it succeeded.
    predicted_speeds: Option<Vec<[f64; 2]>>,
}

/// The learning state of one campaign between flights.
struct Campaign {
    update: InputUpdate,
    kalman: KalmanFilter,
    /// The decision deviation (`u~` or `r~`) the next flight flies unless the update at its
    /// gate gives another.
    decision: Col<f64>,
    /// The decision of the last flight that completed.
    last_good: Col<f64>,
    records: Vec<FlightSummary>,
    /// The identification of the thrust effectiveness, when the campaign identifies it.
    identified: Option<EffectivenessState>,
    /// The states the campaign's model is linearised along, when it re-linearises.
    linearized: Option<Vec<[f64; NX]>>,
    /// The campaign's own lifted model, with an identified thrust effectiveness or a
    /// re-linearisation (else every campaign uses the learner's).
    own_model: Option<LiftedSystem>,
    /// The filter of the air's temperature along the reference
    /// (`learning.air_temperature = "measured"`).
    temperature: Option<KalmanFilter>,
    /// The flights' prediction errors of the speeds.
    speed_errors: SpeedErrors,
    /// The true engine's maximum climb thrust where the flights clipped.
    thrust_limits: ThrustLimits,
}

/// The lifted model (Eqs. (9)-(11)) of `lin`: every state an output, from the plan's
/// initial state; in reference mode (`gains`) closed by the tracking controller.
fn lifted_of<const NZ: usize>(
    lin: &ilc_dynamics::linearize::Linearization<NZ, NU>,
    gains: Option<&[Matrix<NU, NZ>]>,
) -> Result<LiftedSystem> {
    Ok(match gains {
        None => LiftedSystem::from_linearization(lin, &OutputSelection::all(NZ), &[0.0; NZ])?,
        Some(gains) => closed_loop(lin, gains)?,
    })
}

/// The lifted model of a campaign: its own, if it has one, else the learner's.
fn model<'c>(own: &'c Option<LiftedSystem>, base: &'c LiftedSystem) -> &'c LiftedSystem {
    own.as_ref().unwrap_or(base)
}

impl<'a> Learner<'a> {
    /// The learner of `config` along `reference`; `waypoints` are (name, along-track m) for
    /// the 4-D time errors; `aircraft` is the learner's model (and the noise floor's
    /// aircraft), `truth_aircraft` the data set the true aircraft flies (`[truth.aircraft]`,
    /// else the same).
    pub fn new(
        config: &'a CampaignConfig,
        waypoints: Vec<(String, f64)>,
        aircraft: &ilc_bada::Aircraft,
        truth_aircraft: &ilc_bada::Aircraft,
        reference: Reference,
    ) -> Result<Self> {
        let n = reference.inputs.len();
        let disc = Discretization::new(reference.dt_s);
        let nominal = VerticalModel::new(aircraft.clone(), config.learner_model.clone());
        let lin = linearize_along(&nominal, &disc, &reference.states, &reference.inputs)?;
        let learning = &config.learning;
        // Feedforward: the learner's decision is the input deviation u~ (n_u per sample).
        // With a tracking controller it is the reference deviation r~ (n_x per sample), and
        // the lifted model, constraints and input scaling are those of the closed loop.
        let gains = match &config.mode {
            FlightMode::Feedforward => None,
            FlightMode::Reference { q, r } => Some(lqr_gains(&lin.a, &lin.b, q, r)),
        };
        let nd = if gains.is_some() { NX } else { NU };
        let lifted = lifted_of(&lin, gains.as_deref())?;
        let state_cost = Scaling::new(n, &learning.state_scale, &learning.state_weight, None)?;
        let input_cost = match &gains {
            None => Scaling::new(n, &learning.input_scale, &[1.0; NU], None)?,
            Some(_) => Scaling::new(n, &learning.state_scale, &[1.0; NX], None)?,
        };
        let envelope = envelope_constraints(
            &nominal,
            reference.dt_s,
            &reference.states,
            &reference.inputs,
            &EnvelopeSettings::default(),
        )?;
        let constraints = match &gains {
            None => envelope,
            Some(gains) => envelope.through_feedback(gains)?,
        };
        let update = InputUpdate::new(
            &lifted,
            constraints.clone(),
            &state_cost,
            &input_cost,
            &learning.update,
        )?;
        let kalman_settings = KalmanSettings {
            omega_schedule: learning.omega_schedule,
            ..KalmanSettings::new(
                Covariance::from_std(&learning.p0_std)?,
                Covariance::from_std(&learning.omega_std)?,
                Covariance::from_std(&learning.kalman_measurement_std)?,
            )
        };
        KalmanFilter::block(n, lifted.c(), &kalman_settings, lifted.d0())?;
        // The true aircraft: its own data set's forces, engine limits and envelope (for the
        // hard limits and the events), with the truth's factors and the effects the nominal
        // model lacks on top (those only here: the noise floor's nominal aircraft is BADA).
        let truth = Simulator::new(
            truth_aircraft.clone(),
            Scenario { truth: config.truth.clone(), noise: config.noise.clone() },
            disc,
        )?
        .with_hard_limits(config.hard_limits.clone())?
        .with_effects(config.truth_effects.clone())?;
        // The noise floor's aircraft: the learner's model (in its forecast's wind and
        // temperature, if it has one) under exactly the campaign's non-repetitive noise,
        // which includes the per-flight variation of the true wind (`noise.wind_scale_std` on
        // the truth's wind, on the truth's course, which is the forecast's route) but not the
        // repetitive wind itself.
        let course = match &config.forecast {
            Some(_) => config.learner_model.course.clone(),
            None => config.truth.course.clone(),
        };
        let nominal_truth = Simulator::new(
            aircraft.clone(),
            Scenario {
                truth: ModelParameters { course, ..config.learner_model.clone() },
                noise: config.noise.clone(),
            },
            disc,
        )?
        .with_wind_variation_of(config.truth.wind.clone())
        .with_hard_limits(config.hard_limits.clone())?;
        let x_desired = Col::from_fn(n * NX, |r| reference.states[r / NX + 1][r % NX]);
        let decision_desired = match &gains {
            None => Col::from_fn(n * NU, |r| reference.inputs[r / NU][r % NU]),
            Some(_) => Col::from_fn(n * NX, |r| reference.states[r / NX][r % NX]),
        };
        let planned_times = waypoints
            .iter()
            .map(|(_, s)| passing_time(&reference.states, reference.dt_s, *s))
            .collect();
        let cutoff_s = config.learning.measurement_cutoff_s;
        let smoother = (cutoff_s > 0.0)
            .then(|| {
                MeasurementSmoother::new(n, NX, cutoff_s / reference.dt_s).with_context(|| {
                    format!(
                        "learning.measurement_cutoff_s = {cutoff_s}: expected 0 (no smoothing) \
                         or a period above two samples of the reference ({} s)",
                        2.0 * reference.dt_s
                    )
                })
            })
            .transpose()?;
        Ok(Self {
            config,
            waypoints,
            reference,
            n,
            nd,
            lifted,
            aircraft: aircraft.clone(),
            nominal,
            gains,
            state_cost,
            input_cost,
            constraints,
            kalman_settings,
            smoother,
            truth,
            nominal_truth,
            x_desired,
            decision_desired,
            planned_times,
            first_update: std::sync::Mutex::new(Some(update)),
            floor_without_drift: std::sync::OnceLock::new(),
        })
    }

    /// The campaign's own model: the learner's, or with `kappa` the learner's with the thrust
    /// it produces for a command times `kappa` (ilc-dynamics' `thrust_factor`; feedforward),
    /// linearised along the states `along` (the reference's when none) with the plan's
    /// inputs; in reference mode closed by the
    /// tracking controller's gains. Returns its lifted model and the input update on it: the
    /// envelope rows of Eq. (22) are the learner's, or with `kappa` those of that model
    /// along the reference (its forces, so its accelerations, at the commanded thrust); the
    /// program otherwise the learner's.
    fn campaign_model(
        &self,
        kappa: Option<f64>,
        along: Option<&[[f64; NX]]>,
    ) -> Result<(LiftedSystem, InputUpdate)> {
        let reference = &self.reference;
        let identified = kappa.map(|kappa| self.model_aircraft(kappa));
        let lifted = self.lifted_along(identified.as_ref().unwrap_or(&self.nominal), along)?;
        let constraints = match &identified {
            None => self.constraints.clone(),
            Some(model) => envelope_constraints(
                model,
                reference.dt_s,
                &reference.states,
                &reference.inputs,
                &EnvelopeSettings::default(),
            )?,
        };
        let update = InputUpdate::new(
            &lifted,
            constraints,
            &self.state_cost,
            &self.input_cost,
            &self.config.learning.update,
        )?;
        Ok((lifted, update))
    }

    /// The learner's model aircraft with the thrust it produces for a command times `kappa`
    /// (ilc-dynamics' `thrust_factor`).
    fn model_aircraft(&self, kappa: f64) -> VerticalModel {
        VerticalModel::new(
            self.aircraft.clone(),
            ModelParameters { thrust_factor: kappa, ..self.config.learner_model.clone() },
        )
    }

    /// The lifted model of `model` linearised along the states `along` (the reference's when
    /// none) with the plan's inputs; in reference mode closed by the tracking controller's
    /// gains.
    fn lifted_along(
        &self,
        model: &VerticalModel,
        along: Option<&[[f64; NX]]>,
    ) -> Result<LiftedSystem> {
        let lin = self.linearization_along(model, along)?;
        lifted_of(&lin, self.gains.as_deref())
    }

    /// The states the tracking controller follows in reference mode, `x*(k) + r~(k)`,
    /// `k = 0..N`, for the decision `r~`.
    fn tracked_reference(&self, decision: &Col<f64>) -> Vec<[f64; NX]> {
        let reference = &self.reference;
        (0..self.n)
            .map(|k| std::array::from_fn(|i| reference.states[k][i] + decision[k * NX + i]))
            .collect()
    }

    /// The linearisation (Eq. (6)) of `model` along the states `along` (the reference's when
    /// none) with the plan's inputs.
    fn linearization_along(
        &self,
        model: &VerticalModel,
        along: Option<&[[f64; NX]]>,
    ) -> Result<ilc_dynamics::linearize::Linearization<NX, NU>> {
        let reference = &self.reference;
        let disc = Discretization::new(reference.dt_s);
        let states = along.unwrap_or(&reference.states);
        Ok(linearize_along(model, &disc, states, &reference.inputs)?)
    }

    /// Reference mode with `learning.measured_input = "applied"`: the closed loop's response
    /// (`ilc_lifted::closed_loop_input_response`) to what the true engine applied on `flight`
    /// beyond or short of the tracking controller's command, `u(k) - u*(k) - K(k) (x*(k) +
    /// r~(k) - x_measured(k))` (the command the controller computed from the state it
    /// measured; `decision` is `r~`), in the closed loop of the campaign's model (`kappa`,
    /// `along` as [`Learner::campaign_model`]). Where the engine neither clipped nor lagged the
    /// command it is zero.
    fn applied_response(
        &self,
        gains: &[Matrix<NU, NX>],
        flight: &Flight,
        decision: &Col<f64>,
        kappa: Option<f64>,
        along: Option<&[[f64; NX]]>,
    ) -> Result<Col<f64>> {
        // The controller the flight flew, given the states it measured.
        let tracked = self.tracked_reference(decision);
        let mut controller =
            Tracking { reference: &tracked, feedforward: &self.reference.inputs, gains };
        let delta: Vec<[f64; NU]> = (0..self.n)
            .map(|k| {
                let command = controller.command(k, &flight.measured[k]);
                std::array::from_fn(|i| flight.applied_inputs[k][i] - command[i])
            })
            .collect();
        let identified = kappa.map(|kappa| self.model_aircraft(kappa));
        let lin = self.linearization_along(identified.as_ref().unwrap_or(&self.nominal), along)?;
        Ok(closed_loop_input_response(&lin, gains, &delta))
    }

    /// Checks a resumed identification: a factor in [`KAPPA_RANGE`], finite sums (the
    /// second >= 0), and the last measured flight's deviation, gate and input all absent or
    /// all of the campaign's sizes.
    fn check_effectiveness(&self, state: &EffectivenessState) -> Result<()> {
        let sizes =
            (state.previous_deviation.len(), state.previous_gate.len(), state.previous_input.len());
        let ok = state.kappa.is_finite()
            && (KAPPA_RANGE.0..=KAPPA_RANGE.1).contains(&state.kappa)
            && state.numerator.is_finite()
            && state.denominator.is_finite()
            && state.denominator >= 0.0
            && (sizes == (0, 0, 0) || sizes == (self.n * NX, NX, self.n * NU))
            && state
                .previous_deviation
                .iter()
                .chain(&state.previous_gate)
                .chain(&state.previous_input)
                .all(|v| v.is_finite());
        if !ok {
            bail!(
                "the checkpoint's identification of the thrust effectiveness is not one this \
                 campaign made (kappa {}, sums {} and {}, sizes {sizes:?}; a damaged checkpoint?)",
                state.kappa,
                state.numerator,
                state.denominator
            );
        }
        Ok(())
    }

    /// Checks resumed linearisation states: the reference's `N + 1`, finite.
    fn check_along(&self, along: &[[f64; NX]]) -> Result<()> {
        if along.len() != self.n + 1 || !along.iter().flatten().all(|v| v.is_finite()) {
            bail!(
                "the checkpoint's linearisation states are not ones this campaign made ({} \
                 states, the campaign's {}, or a non-finite entry; a damaged checkpoint?)",
                along.len(),
                self.n + 1
            );
        }
        Ok(())
    }

    /// The states to re-linearise along (with the plan's inputs `u*`) after a flight of the
    /// input deviation `u` (the one its measurement removed): the states the learner
    /// estimates for that flight after the Kalman update, the reference plus the prediction
    /// `F u + d^` of `lifted` (the gate at the reference's).
    ///
    /// Not with `u* + u`: the update's input jumps between samples where it meets its
    /// constraints, and Jacobians taken at those jumps let the next update feed on them.
    /// Measured on mach-lapse without noise: along `u* + u` its lift coefficient changed by
    /// 0.04-0.09 a sample between consecutive flights from flight 6 on and e_w rose from 402
    /// to 585, where along `u*` it fell every flight, to 237 at flight 30; with the
    /// estimated thrust and the plan's lift coefficient it was the same as along `u*`.
    fn estimated_trajectory(
        &self,
        lifted: &LiftedSystem,
        u: ColRef<'_, f64>,
        estimate: ColRef<'_, f64>,
    ) -> Vec<[f64; NX]> {
        let reference = &self.reference;
        let predicted = lifted.apply_f(u) + estimate;
        (0..=self.n)
            .map(|k| match k {
                0 => reference.states[0],
                k => std::array::from_fn(|i| reference.states[k][i] + predicted[(k - 1) * NX + i]),
            })
            .collect()
    }

    /// One flight of the identification of the thrust effectiveness: the flight's measured
    /// deviation `y`, initial deviation `x0` and input `u` join the fit with the last
    /// measured flight's. The change of the input-free measurement `measure` makes of the
    /// changes of the three (the measurement is linear in them) is regressed on `base`'s
    /// response to the change of thrust, weighted by the Kalman measurement covariance;
    /// `base` is the nominal model (`kappa = 1`) along the reference or the pair's midpoint,
    /// one model for both flights of the pair. Returns the fit's `kappa`, if the flights so
    /// far determine one.
    fn identify(
        &self,
        state: &mut EffectivenessState,
        base: &LiftedSystem,
        measure: impl Fn(
            &LiftedSystem,
            ColRef<'_, f64>,
            ColRef<'_, f64>,
            ColRef<'_, f64>,
        ) -> Result<Col<f64>>,
        (y, x0, u): (ColRef<'_, f64>, ColRef<'_, f64>, ColRef<'_, f64>),
    ) -> Result<Option<f64>> {
        // The first measured flight has nothing to pair with.
        if state.previous_deviation.is_empty() {
            return Ok(None);
        }
        let change = |now: ColRef<'_, f64>, before: &[f64]| {
            Col::from_fn(now.nrows(), |r| now[r] - before[r])
        };
        let (dy, dx0, du) = (
            change(y, &state.previous_deviation),
            change(x0, &state.previous_gate),
            change(u, &state.previous_input),
        );
        let dz = measure(base, dy.as_ref(), dx0.as_ref(), du.as_ref())?;
        let thrust_change =
            Col::from_fn(du.nrows(), |r| if r % NU == THRUST { du[r] } else { 0.0 });
        let response = base.apply_f(thrust_change.as_ref());
        let std = &self.config.learning.kalman_measurement_std;
        for r in 0..response.nrows() {
            let weight = 1.0 / (std[r % NX] * std[r % NX]);
            state.numerator += response[r] * weight * dz[r];
            state.denominator += response[r] * weight * response[r];
        }
        Ok((state.denominator > 0.0).then(|| {
            (1.0 + state.numerator / state.denominator).clamp(KAPPA_RANGE.0, KAPPA_RANGE.1)
        }))
    }

    /// Tightens the envelope rows for the next update: the rows of the limits that read the
    /// air's temperature (`V_MO`, `M_MO`, the minimum speed, the thrusts, the ceiling) by the
    /// offset learned so far ([`temperature`]; none with `learning.air_temperature =
    /// "model"` or before a flight is measured), and `V_MO` and `M_MO` by the margin for the
    /// prediction's error ([`margin`]); the tightening of `V_MO` and `M_MO` averaged along
    /// the climb ([`margin::smooth_along_the_climb`]); the upper thrust rows down to the
    /// engine's maximum learned near where it clipped ([`thrust`], `learning.thrust_limit =
    /// "learned"`). Returns the offset, `k = 0..=N` (zeros without one).
    fn tighten_rows(&self, campaign: &mut Campaign) -> Result<Vec<f64>> {
        let reference = &self.reference;
        let offset: Vec<f64> = match &campaign.temperature {
            Some(filter) if filter.flights() > 0 => filter.estimate().iter().copied().collect(),
            _ => vec![0.0; self.n + 1],
        };
        let constraints = campaign.update.constraints();
        let mut by = temperature_tightening(
            &self.nominal,
            reference.dt_s,
            &reference.states,
            &reference.inputs,
            &EnvelopeSettings::default(),
            constraints,
            &offset,
        );
        let learning = &self.config.learning;
        let z = learning.speed_margin_sigma;
        if z > 0.0 {
            let flown = campaign.speed_errors.spreads(margin::window_samples(reference.dt_s));
            let names = margin::limit_names();
            for (by, row) in by.iter_mut().zip(constraints.rows()) {
                let Some(i) = names.iter().position(|name| *name == row.name) else { continue };
                // The speed rows are on the states k = 1..=N; block k - 1 is x~(k)'s.
                let p =
                    campaign.kalman.covariance_block(row.k - 1).context("a speed row's sample")?;
                let model = margin::predicted_spread(
                    row,
                    p,
                    &learning.omega_std,
                    &learning.kalman_measurement_std,
                );
                *by += z * margin::spread(
                    model,
                    flown[row.k - 1][i],
                    campaign.speed_errors.flights,
                    learning.speed_margin_prior_flights,
                );
            }
        }
        margin::smooth_along_the_climb(&mut by, constraints.rows(), reference.dt_s);
        if self.config.learning.thrust_limit == ThrustLimit::Learned {
            let states = &reference.states;
            let air = |k: usize| {
                let x = &states[k];
                self.nominal.params.isa_dev_at(x[X], x[H]) + offset[k]
            };
            let thrust = thrust::tightening(
                &campaign.thrust_limits,
                &self.nominal,
                constraints.rows(),
                states,
                air,
                EnvelopeSettings::default().max_climb_thrust_fraction,
                reference.dt_s,
            );
            for (by, more) in by.iter_mut().zip(thrust) {
                *by += more;
            }
        }
        campaign.update.tighten(&by).context("the envelope rows' tightening")?;
        Ok(offset)
    }

    /// The reference handed to an aircraft that flies the decision `decision` from the
    /// initial deviation `x0` (as the learner uses it; samples `0..=N`, see
    /// [`Trajectory::handed_reference`]).
    fn handed_reference(
        &self,
        lifted: &LiftedSystem,
        decision: &Col<f64>,
        x0: &Col<f64>,
    ) -> Result<Vec<[f64; NX]>> {
        let (reference, n) = (&self.reference, self.n);
        if self.gains.is_some() {
            // Reference mode: the decision is r~, and the tracker follows x* + r~.
            let mut handed = self.tracked_reference(decision);
            handed.push([f64::NAN; NX]);
            return Ok(handed);
        }
        // Feedforward: Eq. (19), the learner's model's prediction under u* + u~ (`lifted`: the
        // nominal model's, or the campaign's with an identified thrust effectiveness), from the gate
        // (d0 of Eq. (19) kept).
        let (start, predicted) = match self.config.learning.initial_deviation {
            InitialDeviation::Ignored => (
                reference.states[0],
                next_reference(
                    lifted,
                    decision.as_ref(),
                    self.x_desired.as_ref(),
                    self.decision_desired.as_ref(),
                    self.x_desired.as_ref(),
                )?,
            ),
            InitialDeviation::Measured => (
                std::array::from_fn(|i| reference.states[0][i] + x0[i]),
                next_reference_at_gate(
                    lifted,
                    x0.as_ref(),
                    decision.as_ref(),
                    self.x_desired.as_ref(),
                    self.decision_desired.as_ref(),
                    self.x_desired.as_ref(),
                )?,
            ),
        };
        Ok(std::iter::once(start)
            .chain((0..n).map(|k| std::array::from_fn(|i| predicted.states[k * NX + i])))
            .collect())
    }

    /// The initial deviation `x~0` of the flight with seed `seed` as the learner uses it
    /// (`learning.initial_deviation`): its gate state as measured, minus the planned one
    /// (the sensors' noise included: the learner never sees the true state); or zero.
    fn initial_deviation(&self, seed: u64) -> Col<f64> {
        match self.config.learning.initial_deviation {
            InitialDeviation::Ignored => Col::zeros(NX),
            InitialDeviation::Measured => {
                let planned = &self.reference.states[0];
                let gate = self.truth.gate(planned, seed);
                Col::from_fn(NX, |i| gate.measured[i] - planned[i])
            }
        }
    }

    /// Runs one campaign with the campaign seed `seed`; `progress` advances by one per
    /// flight (the noise-floor and achievable-floor flights included). Each flight `j`: at its
    /// gate, the update for its measured initial deviation gives its decision and reference;
    /// it flies; its measurement updates the Kalman estimate.
    ///
    /// `resume` continues from the state after a flight (flights `1..=j` are not flown
    /// again). After every flight `after_flight` gets the flight's summary, its trajectory
    /// and the campaign's state (to write the trajectory and a checkpoint); an error from
    /// it stops the campaign. The records returned have no trajectories.
    pub fn run(
        &self,
        seed: u64,
        progress: &indicatif::ProgressBar,
        resume: Option<CampaignState>,
        after_flight: &mut dyn FnMut(&FlightSummary, &Trajectory, &CampaignState) -> Result<()>,
    ) -> Result<CampaignResult> {
        let mut campaign = self.start(resume)?;
        progress.inc(campaign.records.len() as u64);
        for j in campaign.records.len() + 1..=self.config.flights {
            let trajectory = self.step(seed, j, &mut campaign)?;
            let state = Self::state_of(&mut campaign);
            let summary = state.records.last().context("the flight just recorded")?;
            after_flight(summary, &trajectory, &state)?;
            campaign.records = state.records;
            progress.inc(1);
        }
        let (noise_floor, noise_floor_flights) = self.noise_floor(seed, progress);
        let achievable_floor = self.achievable_floor(seed, progress)?;
        Ok(CampaignResult {
            flights: campaign
                .records
                .into_iter()
                .map(|summary| FlightRecord { summary, trajectory: None })
                .collect(),
            noise_floor,
            noise_floor_flights,
            achievable_floor,
            reference: self.reference.clone(),
            waypoints: self.waypoints.clone(),
        })
    }

    /// Flight `j` of the campaign of seed `seed`: at its gate the update for its measured
    /// initial deviation, then the flight of the true aircraft, then the learning from it.
    /// Its summary joins the campaign's records; returns its trajectory.
    fn step(&self, seed: u64, j: usize, campaign: &mut Campaign) -> Result<Trajectory> {
        let drift = self.config.drift_of(seed, j);
        let x0 = self.initial_deviation(flight_seed(seed, j));
        let at_gate = self.at_gate(&x0, campaign)?;
        let flight = self.fly(&self.truth, &campaign.decision, flight_seed(seed, j), &drift);
        let (summary, trajectory) = self.learn(j, flight, &x0, at_gate, campaign)?;
        campaign.records.push(summary);
        Ok(trajectory)
    }

    /// The state of `campaign` after a flight; its records move into the state (hand them
    /// back to continue the campaign).
    fn state_of(campaign: &mut Campaign) -> CampaignState {
        let to_vec = |c: &Col<f64>| c.iter().copied().collect::<Vec<f64>>();
        CampaignState {
            records: std::mem::take(&mut campaign.records),
            decision: to_vec(&campaign.decision),
            last_good_decision: to_vec(&campaign.last_good),
            kalman: campaign.kalman.state(),
            temperature: campaign.temperature.as_ref().map(KalmanFilter::state),
            speed_errors: campaign.speed_errors.clone(),
            thrust_limits: campaign.thrust_limits.clone(),
            effectiveness: campaign.identified.clone(),
            linearized: campaign.linearized.clone(),
            transfer: None,
        }
    }

    /// One flight `j` of a stream, of this learner's aircraft, on the noise of the campaign
    /// seed `seed`: from `state`, the state after the stream's previous aircraft as
    /// [`Learner::carried`] made it this aircraft's, or from nothing (the aircraft flies its
    /// plan). Returns the flight's trajectory and the state after it, whose last record is
    /// the flight's.
    pub fn stream_flight(
        &self,
        seed: u64,
        j: usize,
        state: Option<CampaignState>,
    ) -> Result<(Trajectory, CampaignState)> {
        let mut campaign = self.start(state)?;
        let trajectory = self.step(seed, j, &mut campaign)?;
        Ok((trajectory, Self::state_of(&mut campaign)))
    }

    /// The state `state` of another aircraft's learner (another reference, of `N'` samples)
    /// as this one's, of `N`: the paper's learner carried from one aircraft to the next as
    /// the next iteration of one system, its lifted vectors matched by time sample. The
    /// disturbance estimate, its covariance blocks, the learned air temperature, the decision,
    /// the speeds' prediction errors and the learned thrust ratios of samples `k < min(N, N')`
    /// are kept, and a shorter climb drops the rest. A longer one takes for its extra samples
    /// the prior's covariance blocks (`P0`'s), the last kept sample's disturbance estimate and
    /// speed errors, a fresh filter's temperature, no known thrust ratio and a zero decision. The estimate is held, not reset to the
    /// prior's: a jump in the predicted deviation between two samples is an acceleration no
    /// input flies, and with the prior's estimate the update's acceleration rows made the
    /// program primal infeasible for every aircraft whose climb was longer than the one
    /// before (10 of 19 updates of `stream.toml`'s campaign 0). The records and the Kalman
    /// filter's count of flights go on.
    pub fn carried(&self, state: CampaignState) -> Result<CampaignState> {
        if state.effectiveness.is_some() || state.linearized.is_some() {
            bail!(
                "a state with an identified thrust effectiveness or a re-linearisation is not \
                 carried to another aircraft"
            );
        }
        let (n, nd, lifted) = (self.n, self.nd, &self.lifted);
        let prior = KalmanFilter::block(n, lifted.c(), &self.kalman_settings, lifted.d0())?;
        let kalman = spliced_filter(&state.kalman, prior.state(), n, true)?;
        let temperature = match (&state.temperature, self.config.learning.air_temperature) {
            (Some(old), AirTemperature::Measured) => {
                let prior = temperature::filter(n + 1, &self.config.learning.temperature_std_k)?;
                Some(spliced_filter(old, prior.state(), n + 1, false)?)
            }
            (None, AirTemperature::Model) => None,
            _ => bail!("the state carried to another aircraft learns another air temperature"),
        };
        let old_n = state.speed_errors.sums.len();
        if state.decision.len() != old_n * nd || state.last_good_decision.len() != old_n * nd {
            bail!("the state carried to another aircraft is not one of whole samples");
        }
        let keep = n.min(old_n) * nd;
        let decision = |old: &[f64]| {
            let mut new = vec![0.0; n * nd];
            new[..keep].copy_from_slice(&old[..keep]);
            new
        };
        let mut sums = state.speed_errors.sums.clone();
        let last = sums.last().copied().unwrap_or([0.0; 2]);
        sums.resize(n, last);
        Ok(CampaignState {
            records: state.records,
            decision: decision(&state.decision),
            last_good_decision: decision(&state.last_good_decision),
            kalman,
            temperature,
            speed_errors: SpeedErrors { flights: state.speed_errors.flights, sums },
            thrust_limits: state.thrust_limits.resized(n),
            effectiveness: None,
            linearized: None,
            transfer: None,
        })
    }

    /// A campaign before its first flight, or continued from `resume`.
    fn start(&self, resume: Option<CampaignState>) -> Result<Campaign> {
        let (n, nd, lifted) = (self.n, self.nd, &self.lifted);
        let effectiveness = resume.as_ref().and_then(|s| s.effectiveness.clone());
        let linearized = resume.as_ref().and_then(|s| s.linearized.clone());
        let resumed_flights = resume.as_ref().map_or(0, |s| s.records.len());
        let taken = self.first_update.lock().ok().and_then(|mut first| first.take());
        let update = match taken {
            Some(update) => update,
            None => InputUpdate::new(
                lifted,
                self.constraints.clone(),
                &self.state_cost,
                &self.input_cost,
                &self.config.learning.update,
            )?,
        };
        let kalman = KalmanFilter::block(n, lifted.c(), &self.kalman_settings, lifted.d0())?;
        let zero = Col::<f64>::zeros(n * nd);
        let mut campaign = Campaign {
            update,
            kalman,
            decision: zero.clone(),
            last_good: zero,
            records: Vec::with_capacity(self.config.flights),
            identified: None,
            linearized: None,
            own_model: None,
            temperature: match self.config.learning.air_temperature {
                AirTemperature::Measured => {
                    Some(temperature::filter(n + 1, &self.config.learning.temperature_std_k)?)
                }
                AirTemperature::Model => None,
            },
            speed_errors: SpeedErrors::new(n),
            thrust_limits: ThrustLimits::new(n),
        };
        let identifies =
            self.config.learning.thrust_effectiveness == ThrustEffectiveness::Identified;
        if !identifies && effectiveness.is_some() {
            bail!(
                "the checkpoint identifies the thrust effectiveness, which this campaign does \
                 not (learning.thrust_effectiveness = \"model\")"
            );
        }
        if identifies {
            let state = match effectiveness {
                Some(state) => {
                    self.check_effectiveness(&state)?;
                    state
                }
                None if resumed_flights > 0 => bail!(
                    "the checkpoint has no identification of the thrust effectiveness, which \
                     learning.thrust_effectiveness = \"identified\" needs (a damaged \
                     checkpoint?)"
                ),
                None => EffectivenessState {
                    kappa: 1.0,
                    numerator: 0.0,
                    denominator: 0.0,
                    previous_deviation: Vec::new(),
                    previous_gate: Vec::new(),
                    previous_input: Vec::new(),
                },
            };
            campaign.identified = Some(state);
        }
        let relinearizes = self.config.learning.linearization == Linearization::Estimated;
        if let Some(along) = &linearized {
            if !relinearizes {
                bail!(
                    "the checkpoint re-linearises the model, which this campaign does not \
                     (learning.linearization = \"reference\")"
                );
            }
            self.check_along(along)?;
        }
        campaign.linearized = linearized;
        // The campaign's own model: with an identified effectiveness or a re-linearisation.
        if campaign.identified.is_some() || campaign.linearized.is_some() {
            let kappa = campaign.identified.as_ref().map(|state| state.kappa);
            let (model, update) = self.campaign_model(kappa, campaign.linearized.as_deref())?;
            if kappa.is_some_and(|kappa| kappa != 1.0) || campaign.linearized.is_some() {
                campaign.update = update;
            }
            campaign.own_model = Some(model);
        }
        if let Some(state) = resume {
            let len = n * nd;
            if state.decision.len() != len || state.last_good_decision.len() != len {
                bail!(
                    "the checkpoint's input has {} entries, the campaign's {len}",
                    state.decision.len()
                );
            }
            campaign.kalman.restore(&state.kalman).context("the checkpoint's Kalman state")?;
            match (&mut campaign.temperature, &state.temperature) {
                (Some(filter), Some(saved)) => filter
                    .restore(saved)
                    .context("the checkpoint's state of the air's temperature")?,
                (None, None) => {}
                (filter, _) => bail!(
                    "the checkpoint {} the air's temperature, which this campaign {} \
                     (learning.air_temperature; a damaged checkpoint?)",
                    if filter.is_some() { "does not learn" } else { "learns" },
                    if filter.is_some() { "learns" } else { "does not learn" },
                ),
            }
            if !state.speed_errors.fits(n) {
                bail!(
                    "the checkpoint's prediction errors of the speeds are not this campaign's \
                     ({} samples, the campaign's {n}; a damaged checkpoint?)",
                    state.speed_errors.sums.len()
                );
            }
            campaign.speed_errors = state.speed_errors;
            if !state.thrust_limits.fits(n) {
                bail!(
                    "the checkpoint's maximum thrust ratios are not this campaign's ({} \
                     samples, the campaign's {n}; a damaged checkpoint?)",
                    state.thrust_limits.ratios.len()
                );
            }
            campaign.thrust_limits = state.thrust_limits;
            campaign.decision = Col::from_fn(len, |r| state.decision[r]);
            campaign.last_good = Col::from_fn(len, |r| state.last_good_decision[r]);
            campaign.records = state.records;
        }
        Ok(campaign)
    }

    /// One flight of `sim` with the decision deviation `decision`: the input `u* + u~` open
    /// loop, or the tracking controller on the reference `x* + r~`; the repetitive truth
    /// drifted by `drift`.
    fn fly(&self, sim: &Simulator, decision: &Col<f64>, seed: u64, drift: &FlightDrift) -> Flight {
        self.fly_from(sim, &self.reference.states[0], decision, seed, drift)
    }

    /// [`Learner::fly`] from the gate state `gate` in place of the planned one (its mass the
    /// planned one with `sim`'s mass offset; the flight's own gate deviation on top).
    fn fly_from(
        &self,
        sim: &Simulator,
        gate: &[f64; NX],
        decision: &Col<f64>,
        seed: u64,
        drift: &FlightDrift,
    ) -> Flight {
        let (reference, n) = (&self.reference, self.n);
        match &self.gains {
            None => {
                let inputs: Vec<[f64; NU]> = (0..n)
                    .map(|k| std::array::from_fn(|i| reference.inputs[k][i] + decision[k * NU + i]))
                    .collect();
                let mut controller = Feedforward(&inputs);
                sim.fly_drifted(gate, n, &mut controller, seed, drift)
            }
            Some(gains) => {
                let tracked = self.tracked_reference(decision);
                let mut controller =
                    Tracking { reference: &tracked, feedforward: &reference.inputs, gains };
                sim.fly_drifted(gate, n, &mut controller, seed, drift)
            }
        }
    }

    /// The update for the next aircraft at its gate, with its initial deviation `x0` (as the
    /// learner uses it): from the estimate after the previous flight, its decision
    /// (`campaign.decision`, kept where the update fails) and its reference (Eq. (19)). The
    /// first aircraft flies the plan; after a failed flight the update is skipped and the
    /// aircraft flies what `flight.on_failure` kept.
    fn at_gate(&self, x0: &Col<f64>, campaign: &mut Campaign) -> Result<AtGate> {
        let start = Instant::now();
        let (mut iterations, mut handed, mut predicted_speeds) = (0, None, None);
        let status = match campaign.records.last() {
            None => "none: the first flight flies the plan".to_string(),
            Some(previous) if previous.failed => format!("skipped: flight {} failed", previous.j),
            Some(_) => {
                let offset = self.tighten_rows(campaign)?;
                let estimate = campaign.kalman.estimate();
                let outcome = match self.config.learning.initial_deviation {
                    InitialDeviation::Ignored => campaign.update.solve(estimate)?,
                    InitialDeviation::Measured => {
                        campaign.update.solve_at_gate(x0.as_ref(), estimate)?
                    }
                };
                iterations = outcome.iterations;
                // A failed update keeps the previous input (and says so in the status).
                if let Some(solution) = outcome.solution {
                    let states: Vec<[f64; NX]> = (0..self.n)
                        .map(|k| {
                            std::array::from_fn(|i| {
                                self.reference.states[k + 1][i] + solution.predicted[k * NX + i]
                            })
                        })
                        .collect();
                    predicted_speeds = Some(margin::predicted(&self.nominal, &states, &offset));
                    campaign.decision = solution.input;
                    let lifted = model(&campaign.own_model, &self.lifted);
                    handed = Some(self.handed_reference(lifted, &campaign.decision, x0)?);
                }
                outcome.status.name().to_string()
            }
        };
        let ms = start.elapsed().as_secs_f64() * 1e3;
        Ok(AtGate { status, iterations, ms, handed, predicted_speeds })
    }

    /// Learns from flight `j`, which started from the initial deviation `x0` (as the learner
    /// uses it) after the update `at_gate`: a complete flight's measurement, its own free
    /// response removed, updates the Kalman estimate; a failed one leaves the filter its time
    /// update alone and the next flight flies by `flight.on_failure`. Returns the flight's
    /// summary and trajectory.
    fn learn(
        &self,
        j: usize,
        flight: Flight,
        x0: &Col<f64>,
        at_gate: AtGate,
        campaign: &mut Campaign,
    ) -> Result<(FlightSummary, Trajectory)> {
        let (reference, n, lifted) = (&self.reference, self.n, &self.lifted);
        let complete = is_complete(&flight, n);
        if self.config.learning.thrust_limit == ThrustLimit::Learned {
            // The samples a failed flight flew show its engine's maximum too.
            let measured_air = self.config.learning.air_temperature == AirTemperature::Measured;
            campaign.thrust_limits.observe(&self.nominal, &flight, measured_air);
        }
        let mut weighted_error = f64::NAN;
        let (mut rms, mut max_abs) = ([f64::NAN; NX], [f64::NAN; NX]);
        if complete {
            // The change of the decision (the command) since the last measured flight.
            let change = &campaign.decision - &campaign.last_good;
            campaign.last_good = campaign.decision.clone();
            let y = lifted_deviation(&flight.measured, &reference.states);
            weighted_error = self.state_cost.weighted_error(y.as_ref());
            for i in 0..NX {
                let values: Vec<f64> = (0..n).map(|k| y[k * NX + i]).collect();
                rms[i] = (values.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
                max_abs[i] = values.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
            }
            // Eq. (13) with the flight's own free response removed (Eq. (10)'s d0 of its
            // measured initial deviation), so that it does not enter the estimate.
            // The input the measurement removes: the decision, or what the true aircraft
            // applied (`learning.measured_input`): in feedforward the applied input itself,
            // in reference mode the decision and the closed loop's response to what the
            // engine applied beyond or short of the controller's command.
            let (applied, applied_response) =
                match (self.config.learning.measured_input, &self.gains) {
                    (MeasuredInput::Commanded, _) => (None, None),
                    (MeasuredInput::Applied, None) => (
                        Some(Col::from_fn(n * NU, |r| {
                            flight.applied_inputs[r / NU][r % NU] - reference.inputs[r / NU][r % NU]
                        })),
                        None,
                    ),
                    (MeasuredInput::Applied, Some(gains)) => {
                        let kappa = campaign.identified.as_ref().map(|state| state.kappa);
                        let response = self
                            .applied_response(
                                gains,
                                &flight,
                                &campaign.decision,
                                kappa,
                                campaign.linearized.as_deref(),
                            )
                            .with_context(|| format!("the applied input of flight {j}"))?;
                        (None, Some(response))
                    }
                };
            let u = applied.as_ref().unwrap_or(&campaign.decision).as_ref();
            let raw_measure_of = |lifted: &LiftedSystem,
                                  y: ColRef<'_, f64>,
                                  x0: ColRef<'_, f64>,
                                  u: ColRef<'_, f64>|
             -> Result<Col<f64>> {
                let z = match self.config.learning.initial_deviation {
                    InitialDeviation::Ignored => input_free_measurement(lifted, u, y)?,
                    InitialDeviation::Measured => disturbance_measurement(lifted, x0, u, y)?,
                };
                Ok(match &applied_response {
                    Some(response) => z - response,
                    None => z,
                })
            };
            // The identification regresses the change of the smoothed measurement between
            // two flights (the smoother is linear: the smoothed change).
            let measure_of = |lifted: &LiftedSystem,
                              y: ColRef<'_, f64>,
                              x0: ColRef<'_, f64>,
                              u: ColRef<'_, f64>|
             -> Result<Col<f64>> {
                let z = raw_measure_of(lifted, y, x0, u)?;
                Ok(match &self.smoother {
                    Some(smoother) => smoother.smooth(z.as_ref()),
                    None => z,
                })
            };
            if let Some(state) = &mut campaign.identified {
                // A re-linearising campaign measures the pair by the nominal model along the
                // midpoint of the two flights' flown states, where the change between them is
                // its Jacobian's to second order; the others by the learner's model.
                let midpoint;
                let relinearizes = self.config.learning.linearization == Linearization::Estimated;
                let base = if relinearizes && !state.previous_deviation.is_empty() {
                    let states: Vec<[f64; NX]> = (0..=n)
                        .map(|k| match k {
                            0 => reference.states[0],
                            k => std::array::from_fn(|i| {
                                let r = (k - 1) * NX + i;
                                reference.states[k][i] + 0.5 * (y[r] + state.previous_deviation[r])
                            }),
                        })
                        .collect();
                    midpoint = self
                        .lifted_along(&self.nominal, Some(&states))
                        .with_context(|| format!("the identification after flight {j}"))?;
                    &midpoint
                } else {
                    lifted
                };
                let fitted =
                    self.identify(state, base, measure_of, (y.as_ref(), x0.as_ref(), u))?;
                if let Some(kappa) = fitted
                    && kappa != state.kappa
                {
                    // The estimate carried to the new model: the prediction at the last
                    // measured flight's input stays what it was.
                    let (next, update) =
                        self.campaign_model(Some(kappa), campaign.linearized.as_deref())?;
                    let last = Col::from_fn(n * NU, |r| state.previous_input[r]);
                    let now = model(&campaign.own_model, lifted);
                    let shift = now.apply_f(last.as_ref()) - next.apply_f(last.as_ref());
                    campaign
                        .kalman
                        .shift_estimate(shift.as_ref())
                        .with_context(|| format!("the model change after flight {j}"))?;
                    campaign.update = update;
                    (campaign.own_model, state.kappa) = (Some(next), kappa);
                }
                state.previous_deviation = y.iter().copied().collect();
                state.previous_gate = x0.iter().copied().collect();
                state.previous_input = u.iter().copied().collect();
            }
            let lifted = model(&campaign.own_model, lifted);
            // The disturbance `x - F u` of a model whose response `F` is off moves with the
            // input: what the estimate learned at the last measured flight's decision is
            // uncertain by `epsilon F du` at this one's (`learning.model_error`).
            let epsilon = self.config.learning.model_error;
            if epsilon > 0.0 {
                let moved = lifted.apply_f(change.as_ref());
                let variance = Col::from_fn(moved.nrows(), |i| (epsilon * moved[i]).powi(2));
                campaign
                    .kalman
                    .add_process_noise(variance.as_ref())
                    .with_context(|| format!("the model error's process noise of flight {j}"))?;
            }
            // The smoother takes the innovation about the estimate's prediction, or the
            // measurement itself (`learning.measurement_smoothing`).
            let raw = raw_measure_of(lifted, y.as_ref(), x0.as_ref(), u)?;
            let z = match (&self.smoother, self.config.learning.measurement_smoothing) {
                (None, _) => raw,
                (Some(smoother), MeasurementSmoothing::Measurement) => {
                    smoother.smooth(raw.as_ref())
                }
                (Some(smoother), MeasurementSmoothing::Innovation) => smoother.smooth_innovation(
                    raw.as_ref(),
                    campaign.kalman.predicted_measurement().as_ref(),
                ),
            };
            campaign
                .kalman
                .update(z.as_ref())
                .with_context(|| format!("Kalman update after flight {j}"))?;
            if self.config.learning.linearization == Linearization::Estimated {
                // Re-linearised along this flight's estimated trajectory, the estimate carried
                // to the new model so that its prediction at this flight's input stays what
                // the update made it.
                let along = self.estimated_trajectory(lifted, u, campaign.kalman.estimate());
                let kappa = campaign.identified.as_ref().map(|state| state.kappa);
                let (next, update) = self
                    .campaign_model(kappa, Some(&along))
                    .with_context(|| format!("the re-linearisation after flight {j}"))?;
                let shift = lifted.apply_f(u) - next.apply_f(u);
                campaign
                    .kalman
                    .shift_estimate(shift.as_ref())
                    .with_context(|| format!("the re-linearisation after flight {j}"))?;
                campaign.update = update;
                campaign.own_model = Some(next);
                campaign.linearized = Some(along);
            }
            if let Some(filter) = &mut campaign.temperature {
                filter
                    .update(temperature::measurement(&self.nominal, &flight).as_ref())
                    .with_context(|| format!("the air's temperature after flight {j}"))?;
            }
            if let Some(predicted) = &at_gate.predicted_speeds {
                campaign.speed_errors.add(
                    predicted,
                    &flight.measured,
                    &flight.measured_temperature_k,
                );
            }
        } else {
            // No measurement: the filter's time update alone (its drift is not forgotten).
            campaign.kalman.skip();
            if let Some(filter) = &mut campaign.temperature {
                filter.skip();
            }
            let why = flight.stopped.as_ref().map_or_else(
                || "it ended before its last sample".to_string(),
                |stop| stop.to_string(),
            );
            match self.config.on_failure {
                FailurePolicy::Abort => bail!(
                    "flight {j} failed ({why}); the campaign stops (flight.on_failure = \"abort\")"
                ),
                // The next aircraft flies what the last complete flight flew.
                FailurePolicy::KeepLastGoodInput => campaign.decision = campaign.last_good.clone(),
            }
        }
        let waypoint_time_errors_s = self
            .waypoints
            .iter()
            .zip(&self.planned_times)
            .filter_map(|((name, s), planned)| {
                let flown = passing_time(&flight.states, reference.dt_s, *s)?;
                Some((name.clone(), flown - (*planned)?))
            })
            .collect();
        let summary = FlightSummary {
            j,
            weighted_error,
            rms,
            max_abs,
            // A failed flight did not reach the end of the climb (it may not even have
            // started): no final altitude error or fuel.
            final_alt_error_m: if complete {
                flight.states[n][H] - reference.states[n][H]
            } else {
                f64::NAN
            },
            fuel_kg: if complete { flight.states[0][M] - flight.states[n][M] } else { f64::NAN },
            input_variation: if complete {
                total_variation(&flight.applied_inputs)
            } else {
                [f64::NAN; NU]
            },
            waypoint_time_errors_s,
            update_status: at_gate.status,
            update_iterations: at_gate.iterations,
            update_ms: at_gate.ms,
            envelope_events: flight.events.iter().map(EventRecord::of).collect(),
            stopped: flight.stopped.as_ref().map(|s| format!("{s}")),
            failed: !complete,
            has_handed_reference: at_gate.handed.is_some(),
            thrust_effectiveness: campaign.identified.as_ref().map(|state| state.kappa),
        };
        let trajectory = Trajectory {
            true_states: flight.states,
            measured: flight.measured,
            applied_inputs: flight.applied_inputs,
            handed_reference: at_gate.handed,
            isa_dev_k: flight.isa_dev_k,
            measured_temperature_k: flight.measured_temperature_k,
        };
        Ok((summary, trajectory))
    }

    /// The noise floor: the mean e_w of flights of the nominal aircraft under the same
    /// noise, flying the reference (flights that stop early are left out), and the e_w of
    /// each. The noise includes the per-flight variation of the gate state, and nothing is
    /// subtracted: the floor is the error the nominal aircraft flying its plan sees, free
    /// response of its gate deviation included.
    fn noise_floor(&self, seed: u64, progress: &indicatif::ProgressBar) -> (f64, Vec<f64>) {
        let zero = Col::<f64>::zeros(self.n * self.nd);
        let flights = self.floor_flights(
            &self.nominal_truth,
            &zero,
            seed ^ 0x6e6f_6973_6566_6c72,
            &FlightDrift::NONE,
            progress,
        );
        (mean_of(&flights), flights)
    }

    /// The e_w of each of `noise_floor.flights` flights of `sim` flying `decision` with the
    /// repetitive truth drifted by `drift`, on the seeds `flight_seed(salt, i)`, `i = 1..`
    /// (flights that stop early are left out): the flights of either floor.
    fn floor_flights(
        &self,
        sim: &Simulator,
        decision: &Col<f64>,
        salt: u64,
        drift: &FlightDrift,
        progress: &indicatif::ProgressBar,
    ) -> Vec<f64> {
        (0..self.config.noise_floor_flights)
            .filter_map(|i| {
                let flight = self.fly(sim, decision, flight_seed(salt, i + 1), drift);
                progress.inc(1);
                is_complete(&flight, self.n).then(|| {
                    self.state_cost.weighted_error(
                        lifted_deviation(&flight.measured, &self.reference.states).as_ref(),
                    )
                })
            })
            .collect()
    }
}

/// The block filter's state `old` on another number of samples: `prior`, a fresh filter's
/// state on `samples` samples, with `old`'s estimate and covariance blocks in the samples
/// both have; with `hold`, the samples beyond `old`'s take its last sample's estimate (their
/// covariance blocks stay the prior's); the count of flights is `old`'s.
fn spliced_filter(
    old: &ilc_estimation::FilterState,
    prior: ilc_estimation::FilterState,
    samples: usize,
    hold: bool,
) -> Result<ilc_estimation::FilterState> {
    let per_sample = prior.estimate.len() / samples;
    let old_samples = old.estimate.len() / per_sample.max(1);
    if per_sample == 0
        || old.estimate.len() != old_samples * per_sample
        || old.covariance.len() != old_samples * per_sample * per_sample
    {
        bail!("the filter's state carried to another aircraft is not one of whole samples");
    }
    let keep = samples.min(old_samples);
    let mut state = prior;
    state.flights = old.flights;
    state.estimate[..keep * per_sample].copy_from_slice(&old.estimate[..keep * per_sample]);
    if hold && keep > 0 {
        let last = &old.estimate[(keep - 1) * per_sample..keep * per_sample];
        for extra in state.estimate[keep * per_sample..].chunks_mut(per_sample) {
            extra.copy_from_slice(last);
        }
    }
    let block = per_sample * per_sample;
    state.covariance[..keep * block].copy_from_slice(&old.covariance[..keep * block]);
    Ok(state)
}

/// The mean of `values` (NaN for none): of the floors' flights.
pub fn mean_of(values: &[f64]) -> f64 {
    if values.is_empty() { f64::NAN } else { values.iter().sum::<f64>() / values.len() as f64 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn the_total_variation_sums_each_inputs_absolute_steps() {
        let inputs = [[0.0, 0.5], [2.0, 0.25], [1.0, 0.75], [1.0, 0.75]];
        assert_eq!(total_variation(&inputs), [3.0, 0.75]);
        assert_eq!(total_variation(&inputs[..1]), [0.0, 0.0]);
    }

    #[test]
    fn the_truth_effects_reach_the_true_aircraft_and_not_the_noise_floors() {
        let campaigns = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/campaigns");
        let config = CampaignConfig::load(&campaigns.join("spool-lag.toml")).expect("loads");
        let reference = super::super::reference::of(&config).expect("reference");
        let aircraft = crate::perf::load_aircraft(None, "A320").expect("bundled aircraft");
        let learner =
            Learner::new(&config, Vec::new(), &aircraft, &aircraft, reference).expect("learner");
        assert_eq!(learner.truth.effects().spool_time_constant_s, 2.0);
        assert_eq!(learner.truth.effects(), &config.truth_effects);
        // The noise floor's nominal aircraft is plain BADA.
        assert!(learner.nominal_truth.effects().is_none());
    }

    #[test]
    fn the_re_linearised_model_predicts_the_true_aircrafts_response_where_it_flew() {
        // cold-heavy's true aircraft without noise flies the plan on flight 1 some 2.5 km
        // low. The model re-linearised along the states estimated after it should answer a
        // change of input there as the true aircraft does better than the model along the
        // plan: an independent check, against the nonlinear true aircraft flown twice.
        let campaigns = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/campaigns");
        let mut config = CampaignConfig::load(&campaigns.join("cold-heavy.toml")).expect("loads");
        config.noise = ilc_sim::NoiseSettings::none();
        config.learning.linearization = Linearization::Estimated;
        let reference = super::super::reference::of(&config).expect("reference");
        let aircraft = crate::perf::load_aircraft(None, "A320").expect("bundled aircraft");
        let learner =
            Learner::new(&config, Vec::new(), &aircraft, &aircraft, reference).expect("learner");
        let mut campaign = learner.start(None).expect("a campaign");
        let (seed, drift) = (flight_seed(config.seed, 1), config.drift_of(config.seed, 1));
        let x0 = learner.initial_deviation(seed);
        let at_gate = learner.at_gate(&x0, &mut campaign).expect("flight 1 flies the plan");
        let plan = learner.fly(&learner.truth, &campaign.decision, seed, &drift);
        learner.learn(1, plan.clone(), &x0, at_gate, &mut campaign).expect("learns");
        let along = campaign.own_model.as_ref().expect("re-linearised after flight 1");
        // Two more kilonewtons of thrust over samples 20-79 (40-160 s), flown on the truth.
        let n = learner.n;
        let du = Col::from_fn(n * NU, |r| {
            if r % NU == THRUST && (20..80).contains(&(r / NU)) { 2000.0 } else { 0.0 }
        });
        let flown = learner.fly(&learner.truth, &du, seed, &drift);
        let truth = lifted_deviation(&flown.measured, &plan.measured);
        let misfit = |lifted: &LiftedSystem| {
            let predicted = lifted.apply_f(du.as_ref());
            learner.state_cost.weighted_error((&truth - &predicted).as_ref())
        };
        let (along_plan, re_linearised) = (misfit(&learner.lifted), misfit(along));
        // Measured: the response's e_w is 136.6; the misfit 28.3 along the plan, 8.1
        // re-linearised.
        assert!(re_linearised < 0.5 * along_plan, "{re_linearised} against {along_plan}");
    }

    /// The default campaign without any noise, `flights` long, with a noise floor of one
    /// flight.
    fn quiet_default(flights: usize) -> CampaignConfig {
        let campaigns = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/campaigns");
        let mut config = CampaignConfig::load(&campaigns.join("default.toml")).expect("loads");
        config.noise = ilc_sim::NoiseSettings::none();
        config.flights = flights;
        config.noise_floor_flights = 1;
        config
    }

    /// The records of a campaign of `config` and the Kalman estimate after each flight.
    fn run_campaign(config: &CampaignConfig) -> (Vec<FlightSummary>, Vec<Vec<f64>>) {
        let reference = super::super::reference::of(config).expect("reference");
        let aircraft = crate::perf::load_aircraft(None, "A320").expect("bundled aircraft");
        let learner =
            Learner::new(config, Vec::new(), &aircraft, &aircraft, reference).expect("learner");
        let mut estimates = Vec::new();
        let mut keep = |_: &FlightSummary, _: &Trajectory, state: &CampaignState| {
            estimates.push(state.kalman.estimate.clone());
            Ok(())
        };
        let progress = indicatif::ProgressBar::hidden();
        let result = learner.run(config.seed, &progress, None, &mut keep).expect("runs");
        (result.flights.into_iter().map(|f| f.summary).collect(), estimates)
    }

    /// The distance of two estimates in the units of Eq. (18) (the mass included).
    fn distance(a: &[f64], b: &[f64], config: &CampaignConfig) -> f64 {
        let n = a.len() / NX;
        let scaling = Scaling::new(n, &config.learning.state_scale, &[1.0; NX], None).expect("ok");
        scaling.weighted_error(Col::from_fn(a.len(), |r| a[r] - b[r]).as_ref())
    }

    #[test]
    fn a_measured_zero_initial_deviation_learns_as_the_ignored_one_bit_for_bit() {
        // No noise and no mass offset: every gate is the planned state, measured exactly, so
        // the measured deviation is zero and both readings of d0 must leave the numbers as
        // they are without them.
        let mut config = quiet_default(3);
        config.truth.mass_offset_kg = 0.0;
        config.learning.initial_deviation = InitialDeviation::Ignored;
        let (ignored, ignored_estimates) = run_campaign(&config);
        config.learning.initial_deviation = InitialDeviation::Measured;
        let (measured, measured_estimates) = run_campaign(&config);
        let bits = |records: &[FlightSummary]| -> Vec<u64> {
            records
                .iter()
                .flat_map(|r| [r.weighted_error, r.final_alt_error_m])
                .map(f64::to_bits)
                .collect()
        };
        assert_eq!(bits(&ignored), bits(&measured));
        assert_eq!(ignored_estimates, measured_estimates);
        assert_eq!(ignored[1].update_status, "solved");
    }

    #[test]
    fn with_a_varying_gate_the_estimate_learns_the_disturbance_of_a_fixed_gate() {
        // No other noise: the estimate after six flights of a campaign whose gate varies
        // (at the plausible magnitudes of gate-variation.toml, and twice those) against the
        // one of the same campaign with a fixed gate, each learner handling the gate alike.
        // With the flights' own free responses removed from the measurements (the fixed
        // gate's is that of the repetitive mass offset, measured exactly here), what remains
        // is the same repetitive disturbance up to the linear model's error, second order in
        // the deviation; left in, the free responses scatter the estimate, first order.
        let flights = 6;
        let estimate_after = |scale: f64, handling: InitialDeviation| {
            let mut config = quiet_default(flights);
            config.noise.initial_state_std = [2.5, 0.005, 300.0, 30.0, 300.0].map(|s| scale * s);
            config.learning.initial_deviation = handling;
            let (records, estimates) = run_campaign(&config);
            assert!(records.iter().all(|r| !r.failed), "every flight completes");
            estimates[flights - 1].clone()
        };
        let config = quiet_default(flights);
        let gap = |scale: f64, handling: InitialDeviation| {
            let fixed = estimate_after(0.0, handling);
            distance(&estimate_after(scale, handling), &fixed, &config)
        };
        let fixed = estimate_after(0.0, InitialDeviation::Measured);
        let size = distance(&fixed, &vec![0.0; fixed.len()], &config);
        let (with_d0, without_d0) =
            (gap(1.0, InitialDeviation::Measured), gap(1.0, InitialDeviation::Ignored));
        // Measured: 9.0 with d0 against 111 without, of an estimate of size 1365.
        assert!(with_d0 < 0.02 * size, "{with_d0} against the disturbance's {size}");
        assert!(with_d0 < 0.15 * without_d0, "{with_d0} with d0 against {without_d0} without");
        // Twice the variation: the gap with d0 grows about fourfold (41.8; one update of the
        // six is then primal_infeasible, a gate 10 m/s slow against the plan's 7 m/s above
        // the minimum speed), the one without twofold (219).
        let with_twice = gap(2.0, InitialDeviation::Measured);
        let without_twice = gap(2.0, InitialDeviation::Ignored);
        assert!(with_twice / with_d0 > 3.0, "{with_twice} after {with_d0}");
        let ratio = without_twice / without_d0;
        assert!((1.7..2.3).contains(&ratio), "{without_twice} after {without_d0}");
    }

    #[test]
    fn a_smoothed_innovation_learns_the_detail_that_a_smoothed_measurement_never_does() {
        // Noise-free default-reference: with the measurement smoothed the estimate's fixed
        // point is the smoothed measurement, and e_w stops at the detail finer than the
        // cutoff (0.225 from flight 9 on); with the innovation smoothed the estimate goes on
        // to learn it (docs/campaigns.md, *What the smoother smooths*).
        let campaigns = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/campaigns");
        let mut config =
            CampaignConfig::load(&campaigns.join("default-reference.toml")).expect("loads");
        config.noise = ilc_sim::NoiseSettings::none();
        (config.flights, config.noise_floor_flights) = (5, 1);
        assert!(config.learning.measurement_cutoff_s > 0.0, "a smoother");
        assert_eq!(config.learning.measurement_smoothing, MeasurementSmoothing::Measurement);
        let (measurement, _) = run_campaign(&config);
        config.learning.measurement_smoothing = MeasurementSmoothing::Innovation;
        let (innovation, _) = run_campaign(&config);
        let e = |records: &[FlightSummary]| -> Vec<f64> {
            records.iter().map(|r| r.weighted_error).collect()
        };
        let (m, i) = (e(&measurement), e(&innovation));
        // The first flight flies before anything is learned.
        assert_eq!(m[0].to_bits(), i[0].to_bits());
        assert!(i[4] < 0.8 * m[4], "{i:?} against {m:?}");
        assert!(i.windows(2).all(|w| w[1] <= w[0]), "{i:?}");
    }

    #[test]
    fn the_noise_floor_flies_the_wind_variation_on_the_truths_route() {
        let campaigns = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/campaigns");
        let config = CampaignConfig::load(&campaigns.join("westerly.toml")).expect("loads");
        let reference = super::super::reference::of(&config).expect("reference");
        let aircraft = crate::perf::load_aircraft(None, "A320").expect("bundled aircraft");
        let learner =
            Learner::new(&config, Vec::new(), &aircraft, &aircraft, reference).expect("learner");
        let (truth, floor) =
            (&learner.truth.scenario().truth, &learner.nominal_truth.scenario().truth);
        assert!(matches!(truth.course, ilc_dynamics::Course::Route(_)), "{:?}", truth.course);
        // The true wind's variation, on the truth's course, on top of the learner's calm air.
        assert_eq!(learner.nominal_truth.wind_variation(), Some(&truth.wind));
        // Its aircraft is otherwise the nominal one.
        assert_eq!(
            ModelParameters { course: truth.course.clone(), ..ModelParameters::nominal() },
            *floor
        );
    }

    /// The learner of `config` on the reference file `reference` of fixtures/references.
    fn learner_on<'c>(config: &'c CampaignConfig, reference: &str) -> Learner<'c> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/references");
        let reference = super::super::reference::load(&path.join(reference)).expect("reference");
        let aircraft = crate::perf::load_aircraft(None, "A320").expect("bundled aircraft");
        Learner::new(config, Vec::new(), &aircraft, &aircraft, reference).expect("learner")
    }

    #[test]
    fn a_stream_of_one_reference_flies_as_a_campaign_bit_for_bit() {
        // Each flight a step of its own from the carried state, as a stream flies them: on
        // one reference, carrying is the identity, and the flights are the campaign's.
        let campaigns = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/campaigns");
        let mut config = CampaignConfig::load(&campaigns.join("realistic.toml")).expect("loads");
        config.flights = 4;
        config.noise_floor_flights = 1;
        // A stream's learner keeps its model along the reference (a stream's default).
        config.learning.linearization = crate::campaign::config::Linearization::Reference;
        let learner = learner_on(&config, "a320-pinar1u-margin.json");
        let progress = indicatif::ProgressBar::hidden();
        let mut none = |_: &FlightSummary, _: &Trajectory, _: &CampaignState| Ok(());
        let campaign = learner.run(config.seed, &progress, None, &mut none).expect("runs");
        let mut state = None;
        for (j, record) in campaign.flights.iter().enumerate().map(|(i, r)| (i + 1, r)) {
            let carried = state.map(|s| learner.carried(s).expect("carried"));
            let (_, after) = learner.stream_flight(config.seed, j, carried).expect("flies");
            let flown = after.records.last().expect("recorded");
            assert_eq!(flown.weighted_error.to_bits(), record.summary.weighted_error.to_bits());
            assert_eq!(flown.update_status, record.summary.update_status);
            state = Some(after);
        }
    }

    #[test]
    fn a_state_carried_to_another_reference_keeps_the_samples_both_have() {
        let config = quiet_default(2);
        // The plan without and with the thrust margin: two references of different lengths.
        let short = learner_on(&config, "a320-pinar1u.json");
        let long = learner_on(&config, "a320-pinar1u-margin.json");
        let (n_short, n_long) = (short.n, long.n);
        assert!(n_short < n_long, "{n_short} {n_long}");
        let progress = indicatif::ProgressBar::hidden();
        let mut last = None;
        let mut keep = |_: &FlightSummary, _: &Trajectory, state: &CampaignState| {
            last = Some(state.clone());
            Ok(())
        };
        short.run(config.seed, &progress, None, &mut keep).expect("runs");
        let mut state = last.expect("a state");
        // A known maximum thrust ratio at the short climb's last sample, whatever it learned.
        state.thrust_limits.ratios[n_short - 1] = 0.93;
        let fresh = |l: &Learner<'_>| {
            KalmanFilter::block(l.n, l.lifted.c(), &l.kalman_settings, l.lifted.d0())
                .expect("filter")
                .state()
        };
        // Longer: the short climb's samples, then the prior's covariance and a zero decision.
        let carried = long.carried(state.clone()).expect("carried");
        let (prior, s, c) = (fresh(&long), &state, &carried);
        let (e, p) = (n_short * NX, n_short * NX * NX);
        assert_eq!(c.kalman.flights, s.kalman.flights);
        assert_eq!(c.kalman.estimate[..e], s.kalman.estimate[..]);
        // The extra samples hold the last kept sample's estimate, with the prior's covariance.
        let held = &s.kalman.estimate[e - NX..e];
        assert!(c.kalman.estimate[e..].chunks(NX).all(|block| block == held));
        assert_eq!(c.kalman.estimate.len(), n_long * NX);
        assert_eq!(c.kalman.covariance[..p], s.kalman.covariance[..]);
        assert_eq!(c.kalman.covariance[p..], prior.covariance[p..]);
        assert_eq!(c.decision[..n_short * NU], s.decision[..]);
        assert!(c.decision[n_short * NU..].iter().all(|v| *v == 0.0));
        assert_eq!(c.decision.len(), n_long * NU);
        let t = c.temperature.as_ref().expect("the default learns the air's temperature");
        let t0 = s.temperature.as_ref().expect("learned");
        assert_eq!(t.estimate[..=n_short], t0.estimate[..]);
        assert_eq!(t.estimate.len(), n_long + 1);
        let fresh_temperature =
            temperature::filter(n_long + 1, &config.learning.temperature_std_k).expect("filter");
        assert_eq!(t.estimate[n_short + 1..], fresh_temperature.state().estimate[n_short + 1..]);
        assert_eq!(c.speed_errors.sums[..n_short], s.speed_errors.sums[..]);
        let end = s.speed_errors.sums[n_short - 1];
        assert!(c.speed_errors.sums[n_short..].iter().all(|v| *v == end));
        let bits = |r: &[f64]| r.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let ratios = &c.thrust_limits.ratios;
        assert_eq!(bits(&ratios[..n_short]), bits(&s.thrust_limits.ratios));
        assert_eq!(ratios[n_short - 1], 0.93);
        assert!(ratios.len() == n_long && ratios[n_short..].iter().all(|r| r.is_nan()));
        let errors =
            |r: &[FlightSummary]| r.iter().map(|f| f.weighted_error.to_bits()).collect::<Vec<_>>();
        assert_eq!(errors(&c.records), errors(&s.records));
        // And back: the samples the short climb has are the same as before.
        let back = short.carried(carried).expect("carried back");
        assert_eq!(back.kalman, s.kalman);
        assert_eq!(back.decision, s.decision);
        assert_eq!(back.temperature, s.temperature);
        assert_eq!(back.speed_errors, s.speed_errors);
        assert_eq!(bits(&back.thrust_limits.ratios), bits(&s.thrust_limits.ratios));
    }
}
