//! The achievable floor: the e_w (Eq. (24)) of the best decision for the true aircraft
//! itself, found without the learner, so that it does not depend on the learner it judges.
//!
//! The program is the update's (Eq. (16): the objective, the smoothing term, the envelope of
//! Eq. (22)), posed on the noise-free true aircraft with the true aircraft's own limits and
//! solved by Gauss-Newton (sequential quadratic programming on the linearised truth):
//!
//! 1. fly the decision on the true aircraft without its non-repetitive noise
//!    ([`ilc_sim::Simulator::without_noise`]): its repetitive truth alone;
//! 2. linearise the true aircraft about that flight with its exact Jacobians (the step map
//!    the simulator integrated, [`ilc_sim::Simulator::repetitive_model`], by forward-mode
//!    AD): the lifted model of Eqs. (9)-(11) about the flown trajectory, and the envelope
//!    rows about it, written as deviations from the plan;
//! 3. solve the update's program on that model, with the flight's deviation from the plan
//!    as the disturbance (`d = x_flown - x* - F v_flown`, so that the prediction `F v + d`
//!    is the flown trajectory plus the linearised response to `v - v_flown`);
//! 4. step towards the solution, halving the step until the program's objective, evaluated
//!    on the true flight, does not grow; repeat until e_w changes by less than
//!    [`TOLERANCE`] (relative) between iterations, or for at most [`MAX_ITERATIONS`].
//!
//! **The engine.** A thrust command clipped by the true engine is flown clipped: the flight
//! is linearised about the thrust the engine delivered, and the thrust limits of the
//! program keep the next command inside the engine's range. A spool lag
//! ([`ilc_sim::SpoolLag`]) is a linear system between the command and the thrust; it joins
//! the state (`T_e`, the engine's thrust, a sixth state of zero weight in the objective) so
//! that the Jacobians stay exact: the thrust limits bound the command (what the engine
//! clips), the other limits see the delivered thrust.
//!
//! **Reference mode.** The decision is the reference deviation `r~`, and the truth includes
//! the tracking controller (`u = u* + K (x* + r~ - x)`, on the true state, as the flights
//! measure it without noise) and its saturation: the closed loop is linearised about the
//! flown trajectory ([`ilc_lifted::closed_loop`]) and the envelope rows pass through the
//! feedback (`ConstraintSet::through_feedback`), as the learner's do.
//!
//! **The accelerations.** As in the learner's program, the acceleration limits bound the
//! mean acceleration over each sample of the predicted trajectory (here the true aircraft's
//! own, linearised about its flight), so the thrust lapse with Mach and the drag rise of
//! `[truth]`, which are in its dynamics, are in those limits too.
//!
//! **The speed margin.** The learner backs `V_MO` and `M_MO` off by `z` standard deviations
//! of what it cannot predict (`learning.speed_margin_sigma`); the floor keeps the same chance
//! constraint on the spread that the non-repetitive noise gives the true aircraft's speeds,
//! which it measures by flying its decision under that noise ([`FloorMargin`]), so that it
//! judges the learner against what is achievable within the same envelope.

use super::margin::{self, SpeedErrors};
use super::{Learner, is_complete, lifted_deviation};
use anyhow::{Context, Result};
use faer::Col;
use ilc_dynamics::VerticalModel;
use ilc_dynamics::linearize::{Linearization, Matrix, discrete_jacobians};
use ilc_dynamics::vertical::{M, NU, NX, THRUST};
use ilc_envelope::EnvelopeSettings;
use ilc_lifted::{LiftedSystem, Scaling};
use ilc_sim::{
    Flight, FlightDrift, Simulator, SpoolLag, THRUST_IDLE, THRUST_MAX_CLIMB, flight_seed,
    splitmix64,
};
use ilc_update::envelope::envelope_constraints;
use ilc_update::{ConstraintSet, InputUpdate, LinearConstraint, Var};
use std::sync::Arc;

/// The most Gauss-Newton iterations of one floor. `mach-lapse.toml`'s floor takes 56: its
/// trust region stays small (about 0.01-0.04 of the input scale) and e_w creeps down by
/// 1e-6 to 3e-5 per iteration before it settles.
pub const MAX_ITERATIONS: usize = 100;
/// The relative change of e_w between iterations below which the floor has converged.
pub const TOLERANCE: f64 = 1e-6;
/// The status of a floor whose program, linearised about its flight, predicts no decrease.
const STATIONARY: &str = "converged: stationary (the linearised program predicts no decrease)";
/// The most solves of one iteration, each in a smaller trust region.
const MAX_ATTEMPTS: usize = 12;
/// A step is taken when the objective grows by no more than this (relative): the solver's
/// tolerance and rounding, near the optimum.
const OBJECTIVE_SLACK: f64 = 1e-6;
/// Mixed into the campaign seed for the seeds of the achievable floor's noisy flights, so
/// that they are neither the learner's nor the noise floor's.
const FLOOR_SEED_SALT: u64 = 0x6163_6869_6576_6162;
/// The seeds of the flights that measure the spread of the floor's speeds
/// ([`FloorMargin`]): the same in every campaign, so that a floor without drift is solved
/// once.
const MARGIN_SEED_SALT: u64 = 0x6d61_7267_696e_666c;

/// A Gauss-Newton solve of the update's program ([`Learner::program_solve`]): the gate state
/// the aircraft flies from; when it stops (after `max_iterations`, or when e_w changes by
/// less than `tolerance`, relative, between iterations); and `command_below_n`, per sample
/// `k = 0..N`, how far the thrust the aircraft is commanded lies below the model's (N; none:
/// the same), whose engine limits then bound the aircraft's command.
#[derive(Clone, Debug)]
pub(super) struct ProgramSolve {
    pub(super) gate: [f64; NX],
    pub(super) max_iterations: usize,
    pub(super) tolerance: f64,
    pub(super) command_below_n: Option<Vec<f64>>,
    /// Per sample `k = 1..=N`, how far below `V_MO` (m/s) and `M_MO` the speed rows hold the
    /// aircraft (none: at the limits): the floor's chance margin ([`FloorMargin`]).
    pub(super) speed_margin: Option<Vec<[f64; 2]>>,
}

/// How the program's engine rows read the input: with a spool lag (`lagged`, `mu` of
/// [`SpoolLag`]) the thrust limits bound the command and the others the delivered thrust;
/// `command_below_n` is [`ProgramSolve`]'s.
#[derive(Clone, Copy)]
struct EngineRows<'a> {
    mu: f64,
    lagged: bool,
    command_below_n: Option<&'a [f64]>,
}

/// One Gauss-Newton solve of the achievable floor's decision for one repetitive truth.
#[derive(Clone, Debug)]
pub struct FloorSolve {
    /// Gauss-Newton iterations (QP solves).
    pub iterations: usize,
    /// The relative change of the noise-free e_w at the last iteration (NaN before the
    /// first step).
    pub last_change: f64,
    /// Whether e_w changed by less than [`TOLERANCE`] between the last two iterations.
    pub converged: bool,
    /// Why it stopped: `converged`, `max_iterations`, or what went wrong.
    pub status: String,
    /// e_w of the decision's flight on the noise-free true aircraft.
    pub noise_free_weighted_error: f64,
    /// The decision deviation (`u~` or `r~`, the learner's layout).
    pub decision: Col<f64>,
    /// The speed limits' margin for the non-repetitive noise (none with
    /// `learning.speed_margin_sigma = 0`, or when the solve without it failed).
    pub margin: Option<FloorMargin>,
}

/// The achievable floor's margin below `V_MO` and `M_MO`: the chance constraint the learner
/// keeps (`learning.speed_margin_sigma = z`, [`super::margin`]), with the spread that the
/// floor, knowing the truth, measures. The floor's decision is first solved at the true
/// limits; that decision is flown `noise_floor.flights` times under the campaign's noise
/// (on seeds of their own, the same in every campaign), and
/// the upper semi-deviation `s(k)` of each flight's true CAS and Mach number about the
/// noise-free flight's ([`super::margin::SpeedErrors`], pooled over the same window as the
/// learner's) backs the limits off by `z s(k)`. Where the noise-free flight of that decision
/// keeps within the backed-off limits the margin does not bind and the decision stands;
/// else the program is solved again with the rows tightened, from that decision. So the
/// floor is what the true aircraft can do while it keeps to the envelope as the learner
/// must: without the margin the floor's own flights overspeed where the learner's may not
/// (in `cold-heavy.toml`, 45 of its 160 flights over 8 seeds reach the overspeed warning).
#[derive(Clone, Debug)]
pub struct FloorMargin {
    /// Whether the margin bound, and the floor's decision is the one solved with it.
    pub binding: bool,
    /// The largest back-off over the samples: CAS (m/s) and Mach number.
    pub largest: [f64; 2],
    /// e_w of the decision solved at the true limits, on the noise-free true aircraft.
    pub unmargined_weighted_error: f64,
    /// The fuel (kg) of the noise-free true aircraft flying the floor's decision and the
    /// decision solved at the true limits.
    pub fuel_kg: [f64; 2],
    /// The decision solved at the true limits (the floor's own when the margin does not
    /// bind).
    pub unmargined_decision: Col<f64>,
}

/// The achievable floor of one campaign.
#[derive(Clone, Debug)]
pub struct AchievableFloor {
    /// The mean over the flights of [`AchievableFloor::per_flight`]: the floor itself
    /// when the truth does not drift.
    pub mean: f64,
    /// Per flight `j` (from 1), the mean e_w of the floor's decision for flight `j`'s
    /// repetitive truth, flown under the campaign's noise (the same for every flight when the
    /// truth does not drift).
    pub per_flight: Vec<f64>,
    /// The solves: one for every flight without drift, one per flight with drift.
    pub solves: Vec<Arc<FloorSolve>>,
    /// e_w of each noisy flight of each solve's decision, in the order of `solves`.
    pub flights: Vec<Vec<f64>>,
    /// Per solve, where its margin bound, the mean e_w of the decision solved at the true
    /// limits flown on the same noise: what the floor would be without the margin.
    pub without_margin: Vec<Option<f64>>,
}

impl AchievableFloor {
    /// A converged floor of `value` at each of `flights` flights, from one solve (for the
    /// tests of the outputs).
    #[cfg(test)]
    pub fn constant(value: f64, flights: usize) -> Self {
        let solve = FloorSolve {
            iterations: 1,
            last_change: 0.0,
            converged: true,
            status: "converged".into(),
            noise_free_weighted_error: value / 2.0,
            decision: Col::zeros(0),
            margin: None,
        };
        Self {
            mean: value,
            per_flight: vec![value; flights],
            solves: vec![Arc::new(solve)],
            flights: vec![vec![value]],
            without_margin: vec![None],
        }
    }

    /// The achievable floor of flight `j` (from 1); NaN for a flight the campaign does not
    /// have.
    pub fn of_flight(&self, j: usize) -> f64 {
        j.checked_sub(1).and_then(|i| self.per_flight.get(i)).copied().unwrap_or(f64::NAN)
    }

    /// Whether every solve converged.
    pub fn converged(&self) -> bool {
        self.solves.iter().all(|s| s.converged)
    }
}

/// A flown trajectory as the point of a linearisation: the flight (its states `x` and the
/// inputs it applied: the thrust the engine delivered), the commands the engine followed,
/// and the state `z` (with the engine's thrust `T_e` when `NZ = NX + 1`).
struct Point<'a, const NZ: usize> {
    x: &'a [[f64; NX]],
    applied: &'a [[f64; NU]],
    z: Vec<[f64; NZ]>,
    commands: Vec<[f64; NU]>,
}

impl<'a, const NZ: usize> Point<'a, NZ> {
    fn of(flight: &'a Flight, lag: Option<&SpoolLag>) -> Self {
        let (x, applied) = (flight.states.as_slice(), flight.applied_inputs.as_slice());
        let thrust: Vec<f64> = applied.iter().map(|u| u[THRUST]).collect();
        let (commanded, engine) = match lag {
            Some(lag) => lag.invert(&thrust),
            None => {
                let engine = thrust.iter().copied().chain(thrust.last().copied()).collect();
                (thrust, engine)
            }
        };
        let commands = applied.iter().zip(&commanded).map(|(u, &t)| [t, u[1]]).collect();
        let z = x
            .iter()
            .zip(&engine)
            .map(|(x, &t)| std::array::from_fn(|i| if i < NX { x[i] } else { t }))
            .collect();
        Self { x, applied, z, commands }
    }
}

/// The lifted model (Eqs. (9)-(11)) of the true aircraft `model` linearised about the
/// flown `point`: the exact Jacobians of the step map with respect to the delivered input
/// and, with a spool lag (`NZ = NX + 1`, `(mu, delta)` of [`SpoolLag`]), the lag's linear
/// state `T_e` beside them; in reference mode closed by the feedback `gains`.
fn truth_lifted<const NZ: usize>(
    model: &ilc_sim::FlightModel,
    disc: &ilc_dynamics::Discretization,
    point: &Point<'_, NZ>,
    (mu, delta): (f64, f64),
    gains: Option<&[Matrix<NU, NZ>]>,
) -> Result<LiftedSystem> {
    let n = point.applied.len();
    let mut lin: Linearization<NZ, NU> = Linearization {
        a: Vec::with_capacity(n),
        b: Vec::with_capacity(n),
        defect: vec![[0.0; NZ]; n],
    };
    for k in 0..n {
        let (_, a5, b5) = discrete_jacobians(model, disc, &point.x[k], &point.applied[k], k);
        let mut a = [[0.0; NZ]; NZ];
        let mut b = [[0.0; NU]; NZ];
        for i in 0..NX {
            a[i][..NX].copy_from_slice(&a5[i]);
            b[i] = b5[i];
            // The engine starts established (`T_e(0) = T_c(0)`): at k = 0 the command is the
            // thrust, and `T_e(1)` follows it alone.
            if NZ > NX && k > 0 {
                a[i][NX] = b5[i][THRUST] * mu;
                b[i][THRUST] = b5[i][THRUST] * (1.0 - mu);
            }
        }
        if NZ > NX {
            (a[NX][NX], b[NX][THRUST]) = if k > 0 { (delta, 1.0 - delta) } else { (0.0, 1.0) };
        }
        lin.a.push(a);
        lin.b.push(b);
    }
    super::lifted_of(&lin, gains)
}

/// The true calibrated airspeed (m/s) and Mach number of a complete flight at samples
/// `k = 1..=N`, in the air it flew through.
fn true_speeds(flight: &Flight) -> Vec<[f64; 2]> {
    flight
        .states
        .iter()
        .zip(&flight.isa_dev_k)
        .skip(1)
        .map(|(x, &t)| margin::speeds(x, t))
        .collect()
}

/// `values` with `extra` appended, as long as the augmented state `NZ`.
fn augmented<const NZ: usize>(values: &[f64; NX], extra: f64) -> [f64; NZ] {
    std::array::from_fn(|i| if i < NX { values[i] } else { extra })
}

impl Learner<'_> {
    /// The achievable floor of the campaign with seed `seed`: the floor's decision (solved
    /// once for all campaigns when the truth does not vary between flights, else per flight
    /// from that flight's drifted truth in the weather of its time, each from the previous
    /// flight's), each flown
    /// `noise_floor.flights` times under the campaign's noise on seeds of its own.
    pub(super) fn achievable_floor(
        &self,
        seed: u64,
        progress: &indicatif::ProgressBar,
    ) -> Result<AchievableFloor> {
        let flights = self.config.flights;
        let (solves, drifts): (Vec<Arc<FloorSolve>>, Vec<FlightDrift>) =
            if !self.config.truth_varies() {
                (vec![self.floor_without_drift()?], vec![FlightDrift::NONE])
            } else {
                let quiet = self.truth.without_noise();
                let mut start = Col::zeros(self.n * self.nd);
                let mut solves = Vec::with_capacity(flights);
                let mut drifts = Vec::with_capacity(flights);
                for j in 1..=flights {
                    let drift = self.config.drift_of(seed, j);
                    let solve = self
                        .floor_solve(&quiet, &drift, start.clone())
                        .with_context(|| format!("the achievable floor of flight {j}"))?;
                    if solve.noise_free_weighted_error.is_finite() {
                        start = solve.decision.clone();
                    }
                    solves.push(Arc::new(solve));
                    drifts.push(drift);
                }
                (solves, drifts)
            };
        let mut floors = Vec::with_capacity(solves.len());
        let mut noisy = Vec::with_capacity(solves.len());
        let mut without_margin = Vec::with_capacity(solves.len());
        for (s, (solve, drift)) in solves.iter().zip(&drifts).enumerate() {
            let salt = splitmix64(seed ^ FLOOR_SEED_SALT ^ s as u64);
            let e_w = self.floor_flights(&self.truth, &solve.decision, salt, drift, progress);
            floors.push(super::mean_of(&e_w));
            noisy.push(e_w);
            without_margin.push(self.without_margin(solve, salt, drift, progress));
        }
        let per_flight = if floors.len() == 1 { vec![floors[0]; flights] } else { floors.clone() };
        Ok(AchievableFloor {
            mean: super::mean_of(&per_flight),
            per_flight,
            solves,
            flights: noisy,
            without_margin,
        })
    }

    /// Where `solve`'s margin bound, the mean e_w of its decision solved at the true limits
    /// flown on the floor's noise (`salt`, `drift`): the floor without the margin.
    fn without_margin(
        &self,
        solve: &FloorSolve,
        salt: u64,
        drift: &FlightDrift,
        progress: &indicatif::ProgressBar,
    ) -> Option<f64> {
        let margin = solve.margin.as_ref().filter(|m| m.binding)?;
        let e_w =
            self.floor_flights(&self.truth, &margin.unmargined_decision, salt, drift, progress);
        Some(super::mean_of(&e_w))
    }

    /// The floor's decision when the truth does not drift, solved once for every campaign
    /// (and flight) of this learner.
    fn floor_without_drift(&self) -> Result<Arc<FloorSolve>> {
        self.floor_without_drift
            .get_or_init(|| {
                let quiet = self.truth.without_noise();
                let start = Col::zeros(self.n * self.nd);
                self.floor_solve(&quiet, &FlightDrift::NONE, start)
                    .map(Arc::new)
                    .map_err(|e| format!("{e:#}"))
            })
            .clone()
            .map_err(anyhow::Error::msg)
    }

    /// The achievable floor of flight `j` alone (a stream's aircraft, whose learner is its
    /// own) in the campaign of seed `seed`: the floor's decision for flight `j`'s repetitive
    /// truth (drifted, in the weather of its gate time; solved once for every seed when the
    /// truth does not vary), flown `noise_floor.flights` times under the campaign's noise on
    /// the seeds the campaign's floor gives flight `j` when its truth drifts. Returns the
    /// solve, the e_w of each flight, and the floor without its margin where it bound
    /// ([`Learner::without_margin`]).
    pub(in crate::campaign) fn flight_floor(
        &self,
        seed: u64,
        j: usize,
        progress: &indicatif::ProgressBar,
    ) -> Result<(Arc<FloorSolve>, Vec<f64>, Option<f64>)> {
        let (solve, drift) = if self.config.truth_varies() {
            let drift = self.config.drift_of(seed, j);
            let quiet = self.truth.without_noise();
            let solve = self
                .floor_solve(&quiet, &drift, Col::zeros(self.n * self.nd))
                .with_context(|| format!("the achievable floor of flight {j}"))?;
            (Arc::new(solve), drift)
        } else {
            (self.floor_without_drift()?, FlightDrift::NONE)
        };
        let salt = splitmix64(seed ^ FLOOR_SEED_SALT ^ (j - 1) as u64);
        let e_w = self.floor_flights(&self.truth, &solve.decision, salt, &drift, progress);
        let without_margin = self.without_margin(&solve, salt, &drift, progress);
        Ok((solve, e_w, without_margin))
    }

    /// Reference mode's feedback gains on the state `z`: on the aircraft's states, none on
    /// the engine's `T_e`.
    fn augmented_gains<const NZ: usize>(&self) -> Option<Vec<Matrix<NU, NZ>>> {
        self.gains.as_ref().map(|gains| {
            gains
                .iter()
                .map(|k| {
                    std::array::from_fn(|r| {
                        std::array::from_fn(|c| if c < NX { k[r][c] } else { 0.0 })
                    })
                })
                .collect()
        })
    }

    /// The floor's decision for the repetitive truth drifted by `drift`, from `start`.
    fn floor_solve(
        &self,
        quiet: &Simulator,
        drift: &FlightDrift,
        start: Col<f64>,
    ) -> Result<FloorSolve> {
        let options = ProgramSolve {
            gate: self.reference.states[0],
            max_iterations: MAX_ITERATIONS,
            tolerance: TOLERANCE,
            command_below_n: None,
            speed_margin: None,
        };
        let free = self.program_solve(quiet, drift, start, &options)?;
        let z = self.config.learning.speed_margin_sigma;
        if z <= 0.0 || !free.noise_free_weighted_error.is_finite() {
            return Ok(free);
        }
        let gate = &self.reference.states[0];
        let flight = self.fly_from(quiet, gate, &free.decision, 0, drift);
        let quiet_speeds = true_speeds(&flight);
        // The spread of the true speeds about the noise-free flight's, over flights of the
        // same decision under the campaign's noise (its drift included).
        let mut errors = SpeedErrors::new(self.n);
        for i in 0..self.config.noise_floor_flights {
            let noisy =
                self.fly(&self.truth, &free.decision, flight_seed(MARGIN_SEED_SALT, i + 1), drift);
            if is_complete(&noisy, self.n) {
                errors.add_speeds(&quiet_speeds, &true_speeds(&noisy));
            }
        }
        let by: Vec<[f64; 2]> = errors
            .spreads(margin::window_samples(self.reference.dt_s))
            .iter()
            .map(|s| s.map(|s| z * s))
            .collect();
        let largest = std::array::from_fn(|i| by.iter().map(|b| b[i]).fold(0.0, f64::max));
        // The rows of V_MO and M_MO at the noise-free flight: `-g`, its slack to each limit.
        let model = quiet.repetitive_model(drift);
        let rows = envelope_constraints(
            model.truth(),
            self.reference.dt_s,
            &flight.states,
            &flight.applied_inputs,
            &EnvelopeSettings::default(),
        )?;
        // Only a margin binds: where the noise gives the speeds no upward spread (no noise,
        // or no noisy flight that completed) the floor stays the one at the limits, which
        // its noise-free flight meets to the linearisation's error.
        let names = margin::limit_names();
        let binding = rows.rows().iter().any(|row| {
            names.iter().position(|name| *name == row.name).is_some_and(|i| {
                let by = by[row.k - 1][i];
                by > 0.0 && row.rhs < by
            })
        });
        let fuel = |flight: &Flight| flight.states[0][M] - flight.states[self.n][M];
        let unmargined_fuel = fuel(&flight);
        let margin = |binding: bool, fuel_kg: f64| FloorMargin {
            binding,
            largest,
            unmargined_weighted_error: free.noise_free_weighted_error,
            fuel_kg: [fuel_kg, unmargined_fuel],
            unmargined_decision: free.decision.clone(),
        };
        if !binding {
            return Ok(FloorSolve { margin: Some(margin(false, unmargined_fuel)), ..free });
        }
        let options = ProgramSolve { speed_margin: Some(by), ..options };
        let solve = self.program_solve(quiet, drift, free.decision.clone(), &options)?;
        let flown = self.fly_from(quiet, gate, &solve.decision, 0, drift);
        let fuel_kg = if is_complete(&flown, self.n) { fuel(&flown) } else { f64::NAN };
        Ok(FloorSolve { margin: Some(margin(true, fuel_kg)), ..solve })
    }

    /// The update's program solved by Gauss-Newton on the noise-free aircraft `quiet` (its
    /// repetitive truth drifted by `drift`) from `start`, as `options` says: the floor's solve
    /// ([`Learner::floor_solve`], from the planned gate), and the transfer learner's on its
    /// transferred model, from the aircraft's measured gate.
    pub(super) fn program_solve(
        &self,
        quiet: &Simulator,
        drift: &FlightDrift,
        start: Col<f64>,
        options: &ProgramSolve,
    ) -> Result<FloorSolve> {
        match quiet.spool_lag() {
            None => self.gauss_newton::<NX>(quiet, drift, None, start, options),
            Some(lag) => self.gauss_newton::<{ NX + 1 }>(quiet, drift, Some(&lag), start, options),
        }
    }

    /// Gauss-Newton on the true aircraft (see the module's doc) in the state `z` of `NZ`
    /// entries: the aircraft's, and the engine's thrust with a spool lag.
    fn gauss_newton<const NZ: usize>(
        &self,
        quiet: &Simulator,
        drift: &FlightDrift,
        lag: Option<&SpoolLag>,
        start: Col<f64>,
        options: &ProgramSolve,
    ) -> Result<FloorSolve> {
        let ProgramSolve { gate, max_iterations, tolerance, .. } = options;
        let (max_iterations, tolerance) = (*max_iterations, *tolerance);
        let (n, reference, learning) = (self.n, &self.reference, &self.config.learning);
        let model = quiet.repetitive_model(drift);
        let disc = *quiet.discretization();
        let (mu, delta) = lag.map_or((0.0, 0.0), |l| (l.mean_decay(), l.decay()));
        // The plan in z, the engine's thrust at the planned thrust.
        let planned: Vec<[f64; NZ]> = (0..=n)
            .map(|k| augmented(&reference.states[k], reference.inputs[k.min(n - 1)][THRUST]))
            .collect();
        let thrust_scale = learning.input_scale[THRUST];
        let state_scale: [f64; NZ] = augmented(&learning.state_scale, thrust_scale);
        let state_cost =
            Scaling::new(n, &state_scale, &augmented::<NZ>(&learning.state_weight, 0.0), None)?;
        let gains = self.augmented_gains::<NZ>();
        let input_cost = match &gains {
            None => self.input_cost.clone(),
            Some(_) => Scaling::new(n, &state_scale, &[1.0; NZ], None)?,
        };
        let nd = if gains.is_some() { NZ } else { NU };
        // The learner's decision in the program's layout, and back.
        let to_program = |decision: &Col<f64>| -> Col<f64> {
            Col::from_fn(n * nd, |r| {
                let (k, i) = (r / nd, r % nd);
                if i < self.nd { decision[k * self.nd + i] } else { 0.0 }
            })
        };
        let from_program = |v: &Col<f64>| -> Col<f64> {
            Col::from_fn(n * self.nd, |r| v[(r / self.nd) * nd + r % self.nd])
        };
        let deviation = |flight: &Flight| -> Col<f64> {
            Col::from_fn(n * NZ, |r| {
                let (k, i) = (r / NZ + 1, r % NZ);
                if i < NX { flight.states[k][i] - planned[k][i] } else { 0.0 }
            })
        };
        let weighted_error = |flight: &Flight| {
            self.state_cost
                .weighted_error(lifted_deviation(&flight.states, &reference.states).as_ref())
        };

        let mut decision = start;
        let mut flight = self.fly_from(quiet, gate, &decision, 0, drift);
        if !is_complete(&flight, n) {
            let why =
                flight.stopped.as_ref().map_or("it ended early".to_string(), |s| s.to_string());
            return Ok(FloorSolve {
                iterations: 0,
                last_change: f64::NAN,
                converged: false,
                status: format!("the first decision fails on the noise-free true aircraft: {why}"),
                noise_free_weighted_error: f64::NAN,
                decision,
                margin: None,
            });
        }
        let mut e_w = weighted_error(&flight);
        let (mut iterations, mut last_change) = (0, f64::NAN);
        // The trust region on the decision's change (scaled, max norm); none at first.
        let mut radius: Option<f64> = None;
        let status = loop {
            if iterations == max_iterations {
                break "max_iterations".to_string();
            }
            iterations += 1;
            let point = Point::<NZ>::of(&flight, lag);
            let lifted = truth_lifted(&model, &disc, &point, (mu, delta), gains.as_deref())?;
            // The decision at the linearisation point: the commands the engine followed
            // (feedforward), or the reference flown (reference mode).
            let at_point = match &gains {
                None => Col::from_fn(n * NU, |r| {
                    point.commands[r / NU][r % NU] - reference.inputs[r / NU][r % NU]
                }),
                Some(_) => to_program(&decision),
            };
            // A command beyond the engine's range flew clipped: the decision is what the
            // engine followed, which flies the same flight and is the point of the model.
            if gains.is_none() {
                decision = at_point.clone();
            }
            let response = lifted.apply_f(at_point.as_ref());
            let d = Col::from_fn(n * NZ, |r| {
                let (k, i) = (r / NZ + 1, r % NZ);
                point.z[k][i] - planned[k][i] - response[r]
            });
            let constraints = self.floor_constraints(
                model.truth(),
                &point,
                gains.as_deref(),
                &at_point,
                &planned,
                EngineRows {
                    mu,
                    lagged: lag.is_some(),
                    command_below_n: options.command_below_n.as_deref(),
                },
                options.speed_margin.as_deref(),
            )?;
            let current = to_program(&decision);
            // A margin's solve starts from the decision solved without it, which its
            // tightened rows do not admit (it bound): the first step restores them, whatever
            // it costs the objective, and Gauss-Newton goes on from there.
            let restoring = options.speed_margin.is_some() && iterations == 1;
            let mut attempts = 0usize;
            let step = loop {
                attempts += 1;
                let mut bounded = constraints.clone();
                if let Some(radius) = radius {
                    trust_region(&mut bounded, &current, input_cost.entry_scale(), radius)?;
                }
                let mut update = InputUpdate::with_estimate(
                    &lifted,
                    bounded,
                    &state_cost,
                    &input_cost,
                    &learning.update,
                    d.as_ref(),
                )?;
                let outcome = update.solve(d.as_ref())?;
                let Some(solution) = outcome.solution else {
                    break Err(format!("update {}", outcome.status));
                };
                let objective = |v: &Col<f64>, flight: &Flight| {
                    let (tracking, smoothing) =
                        update.objective_parts(v.as_ref(), deviation(flight).as_ref());
                    tracking + learning.update.alpha * smoothing
                };
                let before = objective(&current, &flight);
                // The model's prediction of the objective at the solution, from the lifted
                // response itself (`F v + d`) rather than the solver's state variables, which
                // hold it only to the solver's feasibility tolerance.
                let mut predicted = lifted.apply_f(solution.input.as_ref());
                predicted += &d;
                let (tracking, smoothing) =
                    update.objective_parts(solution.input.as_ref(), predicted.as_ref());
                let predicted = tracking + learning.update.alpha * smoothing;
                let scale = input_cost.entry_scale();
                let length = (0..current.nrows())
                    .map(|r| (solution.input[r] - current[r]).abs() / scale[r % nd])
                    .fold(0.0, f64::max);
                let limited = radius.is_some_and(|radius| length >= radius * (1.0 - 1e-6));
                // The model of the truth about this flight sees nothing left to gain: a
                // stationary point of the program (for l1 and l-inf, whose objective has
                // kinks there, no step may lower it by rounding's worth).
                if !restoring && !limited && before - predicted <= tolerance * before {
                    break Err(STATIONARY.to_string());
                }
                let trial_decision = from_program(&solution.input);
                let trial_flight = self.fly_from(quiet, gate, &trial_decision, 0, drift);
                let after = if is_complete(&trial_flight, n) {
                    objective(&solution.input, &trial_flight)
                } else {
                    f64::INFINITY
                };
                if restoring && after.is_finite() {
                    break Ok((trial_decision, trial_flight));
                }
                if after <= before * (1.0 + OBJECTIVE_SLACK) {
                    // How well the model predicted the decrease sets the next radius.
                    let ratio = (before - after) / (before - predicted);
                    if ratio < 0.25 {
                        radius = Some(0.25 * length);
                    } else if ratio > 0.75 && limited {
                        radius = radius.map(|radius| 2.0 * radius);
                    }
                    break Ok((trial_decision, trial_flight));
                }
                if attempts == MAX_ATTEMPTS {
                    break Err("no step within the trust region lowers the objective on the true \
                               aircraft"
                        .to_string());
                }
                radius = Some(0.25 * length);
            };
            let (next_decision, next_flight) = match step {
                Ok(step) => step,
                Err(why) => break why,
            };
            let next_e_w = weighted_error(&next_flight);
            last_change = (next_e_w - e_w).abs() / e_w;
            (decision, flight, e_w) = (next_decision, next_flight, next_e_w);
            // A step the trust region cut short is no evidence of convergence.
            if last_change < tolerance {
                break "converged".to_string();
            }
        };
        Ok(FloorSolve {
            iterations,
            last_change,
            converged: status == "converged" || status == STATIONARY,
            status,
            noise_free_weighted_error: e_w,
            decision,
            margin: None,
        })
    }

    /// The envelope of Eq. (22) on the true aircraft `truth` (its own limits), linearised
    /// about the flown `point` and written on deviations from the plan `planned`: the
    /// program's constraints. With a lag (`lag = (mu, true)`) the thrust limits bound the
    /// command and the other limits the delivered thrust `mu T_e + (1 - mu) T_c`; in
    /// reference mode they pass through the feedback `gains`. `at_point` is the decision at
    /// the point (the program's layout); `EngineRows` how the engine's rows read the input;
    /// `speed_margin` how far below `V_MO` and `M_MO` the speed rows hold the aircraft
    /// ([`ProgramSolve::speed_margin`]).
    #[allow(clippy::too_many_arguments)]
    fn floor_constraints<const NZ: usize>(
        &self,
        truth: &VerticalModel,
        point: &Point<'_, NZ>,
        gains: Option<&[Matrix<NU, NZ>]>,
        at_point: &Col<f64>,
        planned: &[[f64; NZ]],
        EngineRows { mu, lagged, command_below_n }: EngineRows<'_>,
        speed_margin: Option<&[[f64; 2]]>,
    ) -> Result<ConstraintSet> {
        let (n, dt) = (self.n, self.reference.dt_s);
        let settings = EnvelopeSettings::default();
        let delivered = envelope_constraints(truth, dt, point.x, point.applied, &settings)?;
        let commanded = lagged
            .then(|| envelope_constraints(truth, dt, point.x, &point.commands, &settings))
            .transpose()?;
        let mut about_point = ConstraintSet::new(n, NZ, NU);
        for (r, row) in delivered.rows().iter().enumerate() {
            let thrust_limit = is_thrust_limit(row.name);
            let row = match &commanded {
                Some(commanded) if thrust_limit => &commanded.rows()[r],
                _ => row,
            };
            let mut terms = Vec::with_capacity(row.terms.len() + 1);
            for &(var, c) in &row.terms {
                match var {
                    Var::Input { k, i: THRUST } if lagged && !thrust_limit && k > 0 => {
                        terms.push((Var::Input { k, i: THRUST }, c * (1.0 - mu)));
                        terms.push((Var::State { k, i: NX }, c * mu));
                    }
                    other => terms.push((other, c)),
                }
            }
            about_point.push(LinearConstraint { name: row.name, k: row.k, terms, rhs: row.rhs })?;
        }
        let about_point = match gains {
            None => about_point,
            Some(gains) => about_point.through_feedback(gains)?,
        };
        // Deviations from the point -> deviations from the plan. The initial state is the
        // point's (the flight's gate state): its terms vanish.
        let nd = about_point.nu();
        let speed_limits = margin::limit_names();
        let mut set = ConstraintSet::new(n, NZ, nd);
        for row in about_point.rows() {
            let mut rhs = row.rhs;
            let mut terms = Vec::with_capacity(row.terms.len());
            // The engine bounds the aircraft's command, `f_k` below the model's:
            // `c (v - f) <= rhs` (feedforward, where the decision is the input).
            let below = command_below_n.filter(|_| gains.is_none() && is_thrust_limit(row.name));
            for &(var, c) in &row.terms {
                match var {
                    Var::State { k: 0, .. } => {}
                    Var::State { k, i } => {
                        rhs += c * (point.z[k][i] - planned[k][i]);
                        terms.push((var, c));
                    }
                    Var::Input { k, i } => {
                        rhs += c * at_point[k * nd + i];
                        if let Some(below) = below
                            && i == THRUST
                        {
                            rhs += c * below[k];
                        }
                        terms.push((var, c));
                    }
                }
            }
            // The speed rows are on the states k = 1..=N.
            if let Some(by) = speed_margin
                && let Some(i) = speed_limits.iter().position(|name| *name == row.name)
            {
                rhs -= by[row.k - 1][i];
            }
            set.push(LinearConstraint { name: row.name, k: row.k, terms, rhs })?;
        }
        Ok(set)
    }
}

/// Whether the row `name` is one of the engine's thrust limits (max climb or idle).
fn is_thrust_limit(name: &str) -> bool {
    name == THRUST_MAX_CLIMB || name == THRUST_IDLE
}

/// Bounds each entry of the decision `v` (the program's layout, `scale.len()` entries per
/// sample) to `current +- radius scale`: the trust region of one Gauss-Newton iteration.
fn trust_region(
    set: &mut ConstraintSet,
    current: &Col<f64>,
    scale: &[f64],
    radius: f64,
) -> Result<()> {
    let nd = scale.len();
    for r in 0..current.nrows() {
        let (k, i) = (r / nd, r % nd);
        let width = radius * scale[i];
        for sign in [1.0, -1.0] {
            set.push(LinearConstraint {
                name: "trust region",
                k,
                terms: vec![(Var::Input { k, i }, sign)],
                rhs: sign * current[r] + width,
            })?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::config::CampaignConfig;
    use std::path::Path;

    /// Runs `test` on the learner of the campaign `file` of `fixtures/campaigns`.
    fn with_learner(file: &str, test: impl FnOnce(&Learner<'_>)) {
        with_edited_learner(file, |_| {}, test);
    }

    /// Runs `test` on the learner of the campaign `file` of `fixtures/campaigns`, its
    /// configuration changed by `edit`.
    fn with_edited_learner(
        file: &str,
        edit: impl FnOnce(&mut CampaignConfig),
        test: impl FnOnce(&Learner<'_>),
    ) {
        let campaigns = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/campaigns");
        let mut config = CampaignConfig::load(&campaigns.join(file)).expect("loads");
        edit(&mut config);
        let reference = crate::campaign::reference::of(&config).expect("reference");
        let aircraft = crate::perf::load_aircraft(None, "A320").expect("bundled aircraft");
        let learner =
            Learner::new(&config, Vec::new(), &aircraft, &aircraft, reference).expect("learner");
        test(&learner);
    }

    /// The largest error of the lifted truth's prediction of the noise-free flight under a
    /// smooth decision change of `size` characteristic magnitudes, relative to the largest
    /// change the nonlinear flight shows (both scaled by the states' magnitudes).
    fn prediction_error<const NZ: usize>(learner: &Learner<'_>, size: f64) -> f64 {
        let quiet = learner.truth.without_noise();
        let drift = FlightDrift::NONE;
        let model = quiet.repetitive_model(&drift);
        let lag = quiet.spool_lag();
        assert_eq!(NZ > NX, lag.is_some(), "the state has T_e exactly when the engine lags");
        let lag_coefficients = lag.as_ref().map_or((0.0, 0.0), |l| (l.mean_decay(), l.decay()));
        let (n, nd) = (learner.n, learner.nd);
        let base = learner.fly(&quiet, &Col::zeros(n * nd), 0, &drift);
        let point = Point::<NZ>::of(&base, lag.as_ref());
        let gains = learner.augmented_gains::<NZ>();
        let lifted = truth_lifted(
            &model,
            quiet.discretization(),
            &point,
            lag_coefficients,
            gains.as_deref(),
        )
        .expect("finite Jacobians");
        let scale = match learner.gains {
            None => learner.config.learning.input_scale.to_vec(),
            Some(_) => learner.config.learning.state_scale.to_vec(),
        };
        let change = Col::from_fn(n * nd, |r| {
            size * scale[r % nd] * (0.07 * (r / nd) as f64 + (r % nd) as f64).sin()
        });
        let flown = learner.fly(&quiet, &change, 0, &drift);
        assert!(is_complete(&flown, n));
        let nd_z = lifted.nu();
        let change_z = Col::from_fn(n * nd_z, |r| {
            if r % nd_z < nd { change[(r / nd_z) * nd + r % nd_z] } else { 0.0 }
        });
        let predicted = lifted.apply_f(change_z.as_ref());
        let state_scale = learner.config.learning.state_scale;
        let (mut error, mut largest) = (0.0f64, 0.0f64);
        for k in 1..=n {
            for i in 0..NX {
                let actual = (flown.states[k][i] - base.states[k][i]) / state_scale[i];
                error = error.max((actual - predicted[(k - 1) * NZ + i] / state_scale[i]).abs());
                largest = largest.max(actual.abs());
            }
        }
        error / largest
    }

    /// The lifted truth about a flight predicts the nonlinear flight under a change to first
    /// order: the error relative to the response shrinks in proportion to the change (a
    /// quarter of the change, a quarter of the relative error; measured 0.026 -> 0.0064 with
    /// the spool lag, 0.00058 -> 0.00014 through the controller), so the Jacobians are exact,
    /// the spool lag's state and the engine's established start included. A wrong Jacobian
    /// leaves an error of first order, which does not shrink.
    fn check_second_order<const NZ: usize>(learner: &Learner<'_>) {
        let (large, small) =
            (prediction_error::<NZ>(learner, 0.2), prediction_error::<NZ>(learner, 0.05));
        assert!(large < 0.05, "relative error {large} of the prediction");
        // Second order: the relative error falls with the change (by 4 for a quarter);
        // a first-order model error would keep it.
        assert!(
            small < 0.35 * large,
            "relative error {small} at a quarter of the change, {large} at the change"
        );
    }

    #[test]
    fn the_lifted_truth_with_a_spool_lag_predicts_its_flights_to_second_order() {
        with_learner("spool-lag.toml", check_second_order::<{ NX + 1 }>);
    }

    #[test]
    fn the_lifted_truth_through_the_tracking_controller_predicts_its_flights_to_second_order() {
        with_learner("reference.toml", |learner| {
            assert!(learner.gains.is_some(), "reference mode");
            check_second_order::<NX>(learner);
        });
    }

    /// How far the noise-free `flight` comes above `V_MO - by[k][0]` and `M_MO - by[k][1]`
    /// at its worst sample (m/s and Mach; negative: below everywhere), the limits of `truth`.
    fn excess_over(flight: &Flight, by: &[[f64; 2]], truth: &VerticalModel) -> [f64; 2] {
        let envelope = &truth.aircraft.opf.envelope;
        let limits = [envelope.v_mo * ilc_atmosphere::units::KT_M_S, envelope.m_mo];
        let mut worst = [f64::NEG_INFINITY; 2];
        for k in 1..flight.states.len() {
            let (x, t) = (&flight.states[k], flight.isa_dev_k[k]);
            let speeds = [
                ilc_atmosphere::speed::tas_to_cas(
                    x[ilc_dynamics::vertical::V],
                    x[ilc_dynamics::vertical::H],
                    t,
                ),
                ilc_atmosphere::speed::tas_to_mach(
                    x[ilc_dynamics::vertical::V],
                    x[ilc_dynamics::vertical::H],
                    t,
                ),
            ];
            for i in 0..2 {
                worst[i] = worst[i].max(speeds[i] - (limits[i] - by[k - 1][i]));
            }
        }
        worst
    }

    #[test]
    fn the_floor_keeps_the_learners_chance_margin_on_the_spread_its_own_flights_show() {
        // cold-heavy.toml: at ISA-15 the floor's decision at the true limits flies at M_MO,
        // and its flights under the noise overspeed (45 of 160 reach the warning over 8
        // campaigns). The margin is z times the upper semi-deviation of the true speeds of
        // `noise_floor.flights` noisy flights about the noise-free one, pooled over +-30 s,
        // recomputed here from the flights.
        with_learner("cold-heavy.toml", |learner| {
            let quiet = learner.truth.without_noise();
            let calm = FlightDrift::NONE;
            let solve = learner
                .floor_solve(&quiet, &calm, Col::zeros(learner.n * learner.nd))
                .expect("solves");
            assert!(solve.converged, "{}", solve.status);
            let margin = solve.margin.as_ref().expect("a margin");
            assert!(margin.binding, "the margin binds on cold-heavy");
            let n = learner.n;
            let gate = &learner.reference.states[0];
            let unmargined = learner.fly_from(&quiet, gate, &margin.unmargined_decision, 0, &calm);
            let speeds = |f: &Flight| -> Vec<[f64; 2]> {
                (1..=n)
                    .map(|k| {
                        let (x, t) = (&f.states[k], f.isa_dev_k[k]);
                        let (v, h) = (x[ilc_dynamics::vertical::V], x[ilc_dynamics::vertical::H]);
                        [
                            ilc_atmosphere::speed::tas_to_cas(v, h, t),
                            ilc_atmosphere::speed::tas_to_mach(v, h, t),
                        ]
                    })
                    .collect()
            };
            let base = speeds(&unmargined);
            let noisy: Vec<Vec<[f64; 2]>> = (0..learner.config.noise_floor_flights)
                .map(|i| {
                    learner.fly(
                        &learner.truth,
                        &margin.unmargined_decision,
                        flight_seed(MARGIN_SEED_SALT, i + 1),
                        &calm,
                    )
                })
                .filter(|f| is_complete(f, n))
                .map(|f| speeds(&f))
                .collect();
            let window = (30.0 / learner.reference.dt_s).round() as usize;
            let z = learner.config.learning.speed_margin_sigma;
            let by: Vec<[f64; 2]> = (0..n)
                .map(|k| {
                    let (lo, hi) = (k.saturating_sub(window), (k + window).min(n - 1));
                    std::array::from_fn(|i| {
                        let base = &base;
                        let squares: Vec<f64> = noisy
                            .iter()
                            .flat_map(|f| {
                                (lo..=hi).map(move |m| (f[m][i] - base[m][i]).max(0.0).powi(2))
                            })
                            .collect();
                        z * (2.0 * squares.iter().sum::<f64>() / squares.len() as f64).sqrt()
                    })
                })
                .collect();
            for i in 0..2 {
                let largest = by.iter().map(|b| b[i]).fold(0.0, f64::max);
                assert!(
                    (margin.largest[i] / largest - 1.0).abs() < 1e-9,
                    "{i}: {:?} against {largest}",
                    margin.largest
                );
            }
            let truth = quiet.repetitive_model(&calm);
            let margined = learner.fly_from(&quiet, gate, &solve.decision, 0, &calm);
            let over_margined = excess_over(&margined, &by, truth.truth());
            let over_unmargined = excess_over(&unmargined, &by, truth.truth());
            // Measured: the decision solved with the margin keeps within 1.8 % of it (the
            // last Gauss-Newton step's linearisation error), the one at the true limits comes
            // 98 % of it above the backed-off Mach limit.
            let mach_margin = margin.largest[1];
            assert!(over_margined[1] < 0.05 * mach_margin, "{over_margined:?} {mach_margin}");
            assert!(over_unmargined[1] > 0.5 * mach_margin, "{over_unmargined:?} {mach_margin}");
            assert!(over_margined[0] <= 0.05 * margin.largest[0], "{over_margined:?}");
            // The margin costs tracking (noise-free e_w 85.1 against 62.2): the floor rises.
            assert!(
                solve.noise_free_weighted_error > margin.unmargined_weighted_error,
                "{} against {}",
                solve.noise_free_weighted_error,
                margin.unmargined_weighted_error
            );
        });
    }

    #[test]
    fn a_margin_that_does_not_bind_leaves_the_floor_as_solved_at_the_limits() {
        // The default truth climbs below V_MO and M_MO by more than the margin: the floor's
        // decision is the one solved without it, bit for bit, as with no margin at all.
        let solve_of = |z: f64| {
            let mut solve = None;
            with_edited_learner(
                "default.toml",
                |config| config.learning.speed_margin_sigma = z,
                |learner| {
                    let quiet = learner.truth.without_noise();
                    let start = Col::zeros(learner.n * learner.nd);
                    solve = Some(learner.floor_solve(&quiet, &FlightDrift::NONE, start));
                },
            );
            solve.expect("ran").expect("solves")
        };
        let (with, without) = (solve_of(2.0), solve_of(0.0));
        assert!(without.margin.is_none());
        // Without noise there is no spread, and no margin binds, whatever the linearisation
        // leaves of the limits on the noise-free flight (cold-heavy's floor rides M_MO).
        with_edited_learner(
            "cold-heavy.toml",
            |config| config.noise = ilc_sim::NoiseSettings::none(),
            |learner| {
                let quiet = learner.truth.without_noise();
                let start = Col::zeros(learner.n * learner.nd);
                let solve = learner.floor_solve(&quiet, &FlightDrift::NONE, start).expect("solves");
                let margin = solve.margin.as_ref().expect("a margin");
                assert_eq!(margin.largest, [0.0; 2]);
                assert!(!margin.binding);
            },
        );
        let margin = with.margin.as_ref().expect("a margin");
        assert!(!margin.binding);
        assert!(margin.largest[1] > 0.0, "the noise spreads the speeds: {:?}", margin.largest);
        let bits = |c: &Col<f64>| c.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&with.decision), bits(&without.decision));
        assert_eq!(bits(&margin.unmargined_decision), bits(&without.decision));
        assert_eq!(margin.fuel_kg[0].to_bits(), margin.fuel_kg[1].to_bits());
    }

    #[test]
    fn a_thrust_deficit_within_the_planned_margin_is_made_up() {
        // The default truth: 3 % less thrust, 3 % more drag, 1 t heavier, ISA+5, in calm air,
        // planned with a 15 % thrust margin. Without noise, some input flies the plan, to
        // what the program's smoothing term leaves: measured 0.053 against the plan's 1707
        // (3.1e-5). Where the plan's own mean acceleration over a sample is at a_l, the
        // acceleration rows bound the optimum's trade of tracking against smoothness to one
        // side; with 0.001 m/s^2 of slack on them it is 0.001.
        with_learner("default.toml", |learner| {
            let quiet = learner.truth.without_noise();
            let start = Col::zeros(learner.n * learner.nd);
            let plan = learner.fly(&quiet, &start, 0, &FlightDrift::NONE);
            let plan_error = learner
                .state_cost
                .weighted_error(lifted_deviation(&plan.states, &learner.reference.states).as_ref());
            let solve = learner.floor_solve(&quiet, &FlightDrift::NONE, start).expect("solves");
            assert!(solve.converged, "{}", solve.status);
            assert!(solve.iterations <= 10, "{} iterations", solve.iterations);
            assert!(
                solve.noise_free_weighted_error < 1e-4 * plan_error,
                "e_w {} of the floor's decision against {plan_error} of the plan's",
                solve.noise_free_weighted_error
            );
        });
    }
}
