//! The transfer learner of a departure stream (`docs/stream.md`): what the stream's aircraft
//! share, estimated in a form that belongs to no one trajectory, and mapped into each new
//! aircraft's lifted model as its predicted disturbance.
//!
//! **The atmosphere.** Every flight downlinks the wind (`[north, east]`,
//! [`ilc_sim::Flight::measured_wind_m_s`]) and the static air temperature at each sample.
//! Per flight, the north and east wind and the temperature deviation from ISA are fitted by
//! least squares on hat functions of the measured pressure altitude, nodes
//! [`ALTITUDE_STEP_M`] apart ([`flight_atmosphere`]); a node takes part where the flight's
//! samples weigh at least [`MIN_NODE_WEIGHT`] on it. Over the departures, each node's value
//! is a scalar Kalman filter: a random walk (`stream.transfer.wind_drift_m_s`,
//! `temperature_drift_k` per departure) measured by each flight's fit with the noise of a
//! departure's own atmosphere about the morning's (`wind_std_m_s`, `temperature_std_k`)
//! ([`TransferState::learn_atmosphere`]). The wind is an earth-frame vector, so the model
//! resolves it on each leg of the route: the along-track change of the wind an aircraft meets
//! enters through the route's course.
//!
//! **The fleet's force error.** `theta`: the relative errors of the thrust, a hat function of
//! the Mach number on [`MACH_NODES`], and of the drag ([`DRAG_MACH_NODES`], one: a factor).
//! Along the path they are the force `f = sum_l psi_l(M) theta_T,l T - theta_D D`, which in
//! the point-mass model of Eq. (23) is a thrust ([`Learner::force_basis`]). After a flight,
//! the nominal aircraft in that flight's own fitted atmosphere, flown from its measured gate
//! state with its applied inputs plus `f` at the estimate, predicts its measured flight; the
//! residual is, to first order, `r = F Psi (theta - theta^) + F_0 e_0 + v`: `F Psi` the
//! lifted model's (Eq. (11)) response to the basis's thrusts, `F_0 e_0` the free response of
//! the gate's measurement error, fitted beside `theta` and dropped. The flight's own fit
//! `theta~` (weighted by `R^-1`, `R` the Kalman measurement covariance of
//! `learning.kalman_measurement_std`, the mass left out: the fleet's fuel-flow error acts on
//! it, not on the forces) enters the fleet's filter with its covariance plus
//! `sigma_a^2 I` (`aircraft_factor_std`): an aircraft's own deviation from the fleet is
//! zero-mean over the fleet and is weighed as noise, not learned ([`Learner::learn_factors`]).
//!
//! **The update.** At aircraft `j`'s gate the nominal aircraft in the estimated atmosphere,
//! without noise, is its transferred model. With the force error as a thrust along the plan,
//! the model without it flies `u* + v` as the aircraft with it flies `u* + v - f`; `v` is the
//! update's program (Eq. (16), with the envelope of Eq. (22) in the model's air) solved by
//! the achievable floor's Gauss-Newton ([`Learner::program_solve`]: the model linearised
//! about its own flight at each step) from the aircraft's measured gate, to [`TOLERANCE`] or
//! [`MAX_ITERATIONS`] ([`Learner::transfer_at_gate`]).

use super::FloorSolve;
use super::achievable::ProgramSolve;
use super::{
    AtGate, Campaign, CampaignState, Learner, SpeedErrors, Trajectory, is_complete,
    lifted_deviation, margin,
};
use crate::campaign::config::TransferSettings;
use anyhow::{Context, Result, bail};
use faer::linalg::solvers::Solve;
use faer::{Col, Mat, Side};
use ilc_atmosphere::isa;
use ilc_atmosphere::speed::tas_to_mach;
use ilc_atmosphere::temperature::AlongTrackTemperature;
use ilc_atmosphere::wind::{AlongTrackWind, WindField, WindModel, WindQuery};
use ilc_bada::Configuration;
use ilc_dynamics::vertical::{CL, H, M, NU, NX, THRUST, V, X};
use ilc_dynamics::{Discretization, ModelParameters};
use ilc_sim::{Flight, FlightDrift, NoiseSettings, Scenario, Simulator, flight_seed};
use std::time::Instant;

/// The spacing of the altitude nodes of the atmosphere's estimate, m.
pub const ALTITUDE_STEP_M: f64 = 500.0;
/// The highest node, m (FL 490).
pub const ALTITUDE_TOP_M: f64 = 15_000.0;
/// The least weight of a flight's samples on a node (the sum of their hat functions there)
/// for its fit to measure that node: two samples' worth.
pub const MIN_NODE_WEIGHT: f64 = 2.0;
/// The Mach numbers of the hat functions of the fleet's thrust error: a departure's climb from
/// about Mach 0.3 at the gate to its cruise Mach number. Three nodes hold a factor, a lapse
/// with Mach and its curvature; four thrust and four drag nodes, which one climb cannot tell
/// apart, transferred worse (`docs/stream.md`).
pub const MACH_NODES: [f64; 3] = [0.3, 0.55, 0.8];
/// The Mach numbers of the hat functions of the fleet's drag error: one, a factor (the
/// masses' different drags are what separate it from the thrust's).
pub const DRAG_MACH_NODES: [f64; 1] = [0.5];
/// The parameters of the fleet's force error: the thrust's per Mach node, then the drag's.
pub const FACTORS: usize = MACH_NODES.len() + DRAG_MACH_NODES.len();
/// The most Gauss-Newton iterations of the update at a gate on the transferred model (it
/// converges in 3-4 on `stream.toml`).
pub const MAX_ITERATIONS: usize = 10;
/// The relative change of the transferred model's e_w between Gauss-Newton iterations below
/// which the update at a gate has converged: the model is not known to better than this.
pub const TOLERANCE: f64 = 1e-3;

/// The inverse of the symmetric positive definite `m`, `None` where its Cholesky
/// factorisation fails.
fn inverse(m: &Mat<f64>) -> Option<Mat<f64>> {
    let llt = m.llt(Side::Lower).ok()?;
    Some(llt.solve(Mat::<f64>::identity(m.nrows(), m.nrows())))
}

/// The number of altitude nodes.
fn altitude_nodes() -> usize {
    (ALTITUDE_TOP_M / ALTITUDE_STEP_M).round() as usize + 1
}

/// The hat functions on `nodes` (increasing) at `value`: node `i` with weight `w`, node
/// `i + 1` with `1 - w`; clamped outside the nodes (the end node weighs 1).
fn hat(nodes: &[f64], value: f64) -> [(usize, f64); 2] {
    let last = nodes.len() - 1;
    if !(value > nodes[0]) {
        return [(0, 1.0), (0, 0.0)];
    }
    if value >= nodes[last] {
        return [(last, 1.0), (last, 0.0)];
    }
    let i = nodes.partition_point(|&n| n <= value) - 1;
    let w = (nodes[i + 1] - value) / (nodes[i + 1] - nodes[i]);
    [(i, w), (i + 1, 1.0 - w)]
}

/// What the transfer learner has learned from the stream so far: the atmosphere, which every
/// aircraft shares, and each type's fleet force error, one joint estimate over the types of
/// `stream.types` whose prior correlates the types' errors by
/// `stream.transfer.type_correlation` (a type learns from the others' flights through it).
#[derive(Clone, Debug, PartialEq)]
pub struct TransferState {
    /// The aircraft learned from.
    pub flights: usize,
    /// Per altitude node (`0, ALTITUDE_STEP_M, ..`), the estimated `[north m/s, east m/s,
    /// temperature deviation K]` of the atmosphere; NaN where no flight has reported yet.
    pub atmosphere: Vec<[f64; 3]>,
    /// Their variances.
    pub atmosphere_variance: Vec<[f64; 3]>,
    /// Per type, its fleet's relative thrust errors per Mach node, then its drag errors
    /// ([`FACTORS`] per type, the types in `stream.types`' order).
    pub factors: Vec<f64>,
    /// Their joint covariance, row-major.
    pub factors_covariance: Vec<f64>,
    /// Per type, the aircraft of the type learned from.
    pub type_flights: Vec<usize>,
}

impl TransferState {
    /// Before the first flight of a stream of `types` types: nothing of the atmosphere, every
    /// type's factors at the model's, each with the prior's variance `factor_std^2` and
    /// those of two types correlated by `type_correlation` (factor by factor).
    pub fn new(settings: &TransferSettings, types: usize) -> Self {
        let nodes = altitude_nodes();
        let n = FACTORS * types;
        let variance = settings.factor_std.powi(2);
        let covariance = (0..n * n)
            .map(|i| {
                let (r, c) = (i / n, i % n);
                match (r % FACTORS == c % FACTORS, r / FACTORS == c / FACTORS) {
                    (false, _) => 0.0,
                    (true, true) => variance,
                    (true, false) => settings.type_correlation * variance,
                }
            })
            .collect();
        Self {
            flights: 0,
            atmosphere: vec![[f64::NAN; 3]; nodes],
            atmosphere_variance: vec![[f64::NAN; 3]; nodes],
            factors: vec![0.0; n],
            factors_covariance: covariance,
            type_flights: vec![0; types],
        }
    }

    /// Whether the state has the shape this build's learner keeps for `types` types.
    pub fn fits(&self, types: usize) -> bool {
        let (nodes, n) = (altitude_nodes(), FACTORS * types);
        self.atmosphere.len() == nodes
            && self.atmosphere_variance.len() == nodes
            && self.type_flights.len() == types
            && self.factors.len() == n
            && self.factors_covariance.len() == n * n
    }

    /// The factors of type `t`.
    pub fn factors_of(&self, t: usize) -> &[f64] {
        &self.factors[t * FACTORS..(t + 1) * FACTORS]
    }

    /// One flight of type `t` into the joint estimate: its own fit `fitted` of its type's
    /// factors about their estimate (`theta~ - theta^_t`, a column of [`FACTORS`]) and that
    /// fit's covariance `own`. The flight measures its type's block (`H = [0 .. I .. 0]`):
    /// `C = P_tt + own + sigma_a^2 I`, `K = P_:t C^-1`, every type's factors stepped by
    /// `K fitted` through the prior's correlation, `P <- P - K P_t:`. Returns `false`, and
    /// leaves the state, where `C` is not positive definite or there is no type `t`.
    pub fn measure_type(
        &mut self,
        t: usize,
        fitted: &Mat<f64>,
        own: &Mat<f64>,
        settings: &TransferSettings,
    ) -> bool {
        let n = self.factors.len();
        if (t + 1) * FACTORS > n {
            return false;
        }
        let prior = Mat::from_fn(n, n, |r, c| self.factors_covariance[r * n + c]);
        let block = t * FACTORS;
        let spread = settings.aircraft_factor_std.powi(2);
        let total = Mat::from_fn(FACTORS, FACTORS, |r, c| {
            prior[(block + r, block + c)] + own[(r, c)] + if r == c { spread } else { 0.0 }
        });
        let Some(total_inverse) = inverse(&total) else { return false };
        let cross = Mat::from_fn(n, FACTORS, |r, c| prior[(r, block + c)]);
        let gain = &cross * total_inverse;
        let step = &gain * fitted;
        let posterior = &prior - &gain * cross.transpose();
        for p in 0..n {
            self.factors[p] += step[(p, 0)];
            for q in 0..n {
                // Symmetric, as the covariance is.
                self.factors_covariance[p * n + q] = 0.5 * (posterior[(p, q)] + posterior[(q, p)]);
            }
        }
        self.type_flights[t] += 1;
        true
    }

    /// One departure's fitted atmosphere `fit` into the estimate: each node's time update
    /// (the morning's change), then its measurement update where the flight measured it.
    pub fn learn_atmosphere(&mut self, fit: &[Option<[f64; 3]>], settings: &TransferSettings) {
        let r = [settings.wind_std_m_s, settings.wind_std_m_s, settings.temperature_std_k]
            .map(|s| s * s);
        let q = [settings.wind_drift_m_s, settings.wind_drift_m_s, settings.temperature_drift_k]
            .map(|s| s * s);
        for ((estimate, variance), fit) in
            self.atmosphere.iter_mut().zip(&mut self.atmosphere_variance).zip(fit)
        {
            for c in 0..3 {
                if estimate[c].is_finite() {
                    variance[c] += q[c];
                }
                let Some(measured) = fit else { continue };
                if !estimate[c].is_finite() {
                    // The first report: an uninformative prior takes it whole.
                    (estimate[c], variance[c]) = (measured[c], r[c]);
                } else {
                    let gain = variance[c] / (variance[c] + r[c]);
                    estimate[c] += gain * (measured[c] - estimate[c]);
                    variance[c] *= 1.0 - gain;
                }
            }
        }
    }

    /// The estimated atmosphere as the model's fields, `None` before any report.
    pub fn fields(&self) -> Result<Option<(WindModel, AlongTrackTemperature)>> {
        let values: Vec<Option<[f64; 3]>> =
            self.atmosphere.iter().map(|v| v[0].is_finite().then_some(*v)).collect();
        fields_of(&values)
    }
}

/// The fields of node values (`None`: not measured): a wind and a temperature deviation in
/// altitude alone, on the measured nodes (between two of them the grid interpolates, beyond
/// the ends the end node's value holds); `None` if no node is measured.
pub fn fields_of(
    values: &[Option<[f64; 3]>],
) -> Result<Option<(WindModel, AlongTrackTemperature)>> {
    let measured: Vec<(f64, [f64; 3])> = values
        .iter()
        .enumerate()
        .filter_map(|(i, v)| v.map(|v| (i as f64 * ALTITUDE_STEP_M, v)))
        .collect();
    if measured.is_empty() {
        return Ok(None);
    }
    let column = |c: usize| measured.iter().map(|(_, v)| v[c]).collect::<Vec<f64>>();
    let altitudes: Vec<f64> = measured.iter().map(|(h, _)| *h).collect();
    let wind = AlongTrackWind::new(vec![0.0], altitudes.clone(), vec![0.0], column(0), column(1))
        .context("the transferred wind")?;
    let temperature = AlongTrackTemperature::new(vec![0.0], altitudes, vec![0.0], column(2))
        .context("the transferred temperature")?;
    Ok(Some((WindModel::AlongTrack(wind), temperature)))
}

/// The repetitive atmosphere of the truth `started` for a flight drifted by `drift` (its own
/// per-flight variation left out) at along-track distance `x_m` and altitude `h_m`:
/// `[north m/s, east m/s, temperature deviation K]`, the wind the vector it blows towards.
/// `started` is the truth read from the flight's start on
/// ([`ModelParameters::start_at`]`(drift.start_s)`), as the flight flies it.
pub fn true_atmosphere(
    started: &ModelParameters,
    drift: &FlightDrift,
    x_m: f64,
    h_m: f64,
) -> [f64; 3] {
    let temperature = started.isa_dev_at(x_m, h_m);
    let query = WindQuery { alt_m: h_m, along_track_m: x_m, time_s: 0.0, course_rad: 0.0 };
    let [north, east] = started.wind.wind(&query).north_east(0.0);
    let (north, east) = (north * drift.wind_scale, east * drift.wind_scale);
    // Veered by the drift's angle (clockwise).
    let (sin_a, cos_a) = drift.wind_direction_rad.sin_cos();
    [north * cos_a - east * sin_a, north * sin_a + east * cos_a, temperature + drift.isa_dev_k]
}

/// One flight's atmosphere from what it downlinked: the least-squares fit of the north and
/// east wind and the temperature deviation on the altitude nodes' hat functions, at its
/// measured altitudes; `None` at a node its samples weigh less than [`MIN_NODE_WEIGHT`] on.
pub fn flight_atmosphere(flight: &Flight) -> Result<Vec<Option<[f64; 3]>>> {
    let nodes = altitude_nodes();
    let axis: Vec<f64> = (0..nodes).map(|i| i as f64 * ALTITUDE_STEP_M).collect();
    let mut normal = Mat::<f64>::zeros(nodes, nodes);
    let mut rhs = Mat::<f64>::zeros(nodes, 3);
    let mut weight = vec![0.0; nodes];
    let samples = flight.measured.len().min(flight.measured_wind_m_s.len());
    for k in 0..samples.min(flight.measured_temperature_k.len()) {
        let h = flight.measured[k][H];
        let [north, east] = flight.measured_wind_m_s[k];
        let values = [north, east, flight.measured_temperature_k[k] - isa::temperature(h, 0.0)];
        if values.iter().any(|v| !v.is_finite()) || !h.is_finite() {
            continue;
        }
        let hats = hat(&axis, h);
        for &(a, wa) in &hats {
            weight[a] += wa;
            for &(b, wb) in &hats {
                normal[(a, b)] += wa * wb;
            }
            for (c, v) in values.iter().enumerate() {
                rhs[(a, c)] += wa * v;
            }
        }
    }
    // A node no sample weighs on is its ridge's alone (its value 0, not reported).
    for a in 0..nodes {
        normal[(a, a)] += 1e-9;
    }
    let llt = normal.llt(Side::Lower).map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let fit = llt.solve(&rhs);
    Ok((0..nodes)
        .map(|a| (weight[a] >= MIN_NODE_WEIGHT).then(|| [fit[(a, 0)], fit[(a, 1)], fit[(a, 2)]]))
        .collect())
}

impl Learner<'_> {
    /// The transfer learner's settings (the defaults outside a stream).
    fn transfer_settings(&self) -> TransferSettings {
        self.config.stream.as_ref().map(|s| s.transfer.clone()).unwrap_or_default()
    }

    /// The learner's aircraft in the atmosphere `wind` and `temperature` (the route's course
    /// the truth flies), without noise: the transferred model.
    fn transferred(
        &self,
        wind: WindModel,
        temperature: AlongTrackTemperature,
    ) -> Result<Simulator> {
        let truth = ModelParameters {
            wind,
            temperature: Some(temperature),
            isa_dev_k: 0.0,
            course: self.config.truth.course.clone(),
            ..self.config.learner_model.clone()
        };
        Ok(Simulator::new(
            self.aircraft.clone(),
            Scenario { truth, noise: NoiseSettings::none() },
            Discretization::new(self.reference.dt_s),
        )?
        .with_hard_limits(self.config.hard_limits.clone())?)
    }

    /// Per sample `k = 0..N` of the states `x(k)` and inputs `u(k)`, the thrust of a unit of
    /// each factor of the fleet's force error: `phi_i(M) T` for the thrust's, `-phi_i(M) D`
    /// for the drag's (the nominal model's thrust and drag, in its air).
    pub(in crate::campaign) fn force_basis(
        &self,
        states: &[[f64; NX]],
        inputs: &[[f64; NU]],
    ) -> Vec<[f64; FACTORS]> {
        let params = &self.nominal.params;
        states
            .iter()
            .zip(inputs)
            .map(|(x, u)| {
                let isa_dev_k = params.isa_dev_at(x[X], x[H]);
                let mach = tas_to_mach(x[V], x[H], isa_dev_k);
                let rho = isa::density(x[H], isa_dev_k);
                let cd = self.aircraft.drag_coefficient(u[CL], Configuration::Cruise, false)
                    * params.drag_factor;
                let drag = self.aircraft.aero_force(cd, rho, x[V]);
                let thrust = u[THRUST] * params.thrust_factor;
                let mut row = [0.0; FACTORS];
                for (i, w) in hat(&MACH_NODES, mach) {
                    row[i] += w * thrust;
                }
                for (i, w) in hat(&DRAG_MACH_NODES, mach) {
                    row[MACH_NODES.len() + i] -= w * drag;
                }
                row
            })
            .collect()
    }

    /// The inputs `inputs` with the fleet's force error at `factors` as a thrust, its basis
    /// `basis`.
    fn with_force(
        inputs: &[[f64; NU]],
        basis: &[[f64; FACTORS]],
        factors: &[f64],
    ) -> Vec<[f64; NU]> {
        inputs
            .iter()
            .zip(basis)
            .map(|(u, b)| {
                let f: f64 = b.iter().zip(factors).map(|(b, t)| b * t).sum();
                let mut u = *u;
                u[THRUST] += f;
                u
            })
            .collect()
    }

    /// The fleet's factors learned from the complete flight `flight`, flown in the
    /// atmosphere it reported (`own`): see the module's documentation. Returns whether its
    /// prediction completed (a prediction that stops teaches nothing).
    fn learn_factors(
        &self,
        flight: &Flight,
        own: (WindModel, AlongTrackTemperature),
        (state, t): (&mut TransferState, usize),
        settings: &TransferSettings,
    ) -> Result<bool> {
        let n = self.n;
        let sim = self.transferred(own.0, own.1)?;
        let basis = self.force_basis(&flight.measured[..n], &flight.applied_inputs);
        let inputs = Self::with_force(&flight.applied_inputs, &basis, state.factors_of(t));
        let predicted = sim.fly(&flight.measured[0], &inputs, 0);
        if !is_complete(&predicted, n) {
            return Ok(false);
        }
        let residual = lifted_deviation(&flight.measured, &predicted.states);
        let std = &self.config.learning.kalman_measurement_std;
        let weight = |r: usize| if r % NX == M { 0.0 } else { 1.0 / (std[r % NX] * std[r % NX]) };
        // The responses to the factors (the thrusts of the basis through F), then to the
        // initial state: the gate as measured is off by the sensors' error, whose free
        // response grows over the climb (0.5 m/s of speed is some 700 m of position after
        // 25 minutes). It is fitted with the factors and left out of them.
        let mut responses: Vec<Col<f64>> = (0..FACTORS)
            .map(|p| {
                let thrusts =
                    Col::from_fn(n * NU, |r| if r % NU == THRUST { basis[r / NU][p] } else { 0.0 });
                self.lifted.apply_f(thrusts.as_ref())
            })
            .collect();
        for i in 0..NX {
            let unit = Col::from_fn(NX, |r| if r == i { 1.0 } else { 0.0 });
            responses.push(self.lifted.free_response(unit.as_ref()));
        }
        let unknowns = responses.len();
        let mut information = Mat::<f64>::zeros(unknowns, unknowns);
        let mut gradient = Mat::<f64>::zeros(unknowns, 1);
        for p in 0..unknowns {
            for q in 0..=p {
                let v: f64 =
                    (0..n * NX).map(|r| responses[p][r] * weight(r) * responses[q][r]).sum();
                (information[(p, q)], information[(q, p)]) = (v, v);
            }
            gradient[(p, 0)] = (0..n * NX).map(|r| responses[p][r] * weight(r) * residual[r]).sum();
        }
        // The directions the flight does not tell apart (the thrust and drag of one Mach
        // node, nearly), made solvable by a ridge far below any the flight determines.
        let largest = (0..unknowns).map(|p| information[(p, p)]).fold(0.0, f64::max);
        if !(largest > 0.0) {
            return Ok(true);
        }
        for p in 0..unknowns {
            information[(p, p)] += 1e-12 * largest;
        }
        // A flight whose fit the factorisation refuses (not positive definite in rounding)
        // teaches nothing; the stream goes on.
        let Some(joint) = inverse(&information) else { return Ok(false) };
        let fitted = &joint * &gradient;
        let own_covariance = Mat::from_fn(FACTORS, FACTORS, |r, c| joint[(r, c)]);
        let innovation = Mat::from_fn(FACTORS, 1, |r, _| fitted[(r, 0)]);
        Ok(state.measure_type(t, &innovation, &own_covariance, settings))
    }

    /// The update at the gate of this aircraft, of type `t`, from the stream's `transfer`
    /// estimate (the atmosphere, and its type's force error), with its initial deviation `x0`
    /// (see the module's documentation); the first aircraft flies its plan. The first
    /// aircraft of a type learns from the atmosphere the others reported, and from their
    /// force errors as far as the prior correlates the types'.
    fn transfer_at_gate(
        &self,
        x0: &Col<f64>,
        (transfer, t): (&TransferState, usize),
        campaign: &mut Campaign,
    ) -> Result<AtGate> {
        let start = Instant::now();
        let (reference, n) = (&self.reference, self.n);
        let none = |status: &str| AtGate {
            status: status.to_string(),
            iterations: 0,
            ms: start.elapsed().as_secs_f64() * 1e3,
            handed: None,
            predicted_speeds: None,
        };
        if transfer.flights == 0 {
            return Ok(none("none: the first aircraft flies its plan"));
        }
        let Some((wind, temperature)) = transfer.fields()? else {
            return Ok(none("none: no flight has reported the atmosphere"));
        };
        let sim = self.transferred(wind, temperature)?;
        // The fleet's force error as a thrust along the plan: the transferred model without
        // it flies `u* + v` as the aircraft with it flies `u* + v - f`.
        let basis = self.force_basis(&reference.states[..n], &reference.inputs);
        let force = Col::<f64>::from_fn(n * NU, |r| {
            if r % NU == THRUST {
                basis[r / NU].iter().zip(transfer.factors_of(t)).map(|(b, f)| b * f).sum()
            } else {
                0.0
            }
        });
        let measured: [f64; NX] = std::array::from_fn(|i| reference.states[0][i] + x0[i]);
        let calm = FlightDrift::NONE;
        let below: Vec<f64> = (0..n).map(|k| force[k * NU + THRUST]).collect();
        let options = |gate: [f64; NX]| ProgramSolve {
            gate,
            max_iterations: MAX_ITERATIONS,
            tolerance: TOLERANCE,
            command_below_n: Some(below.clone()),
            speed_margin: None,
        };
        // A solve that took no step from a program without a solution, or whose first flight
        // stopped, has no decision of its own.
        let solved = |solve: &FloorSolve| {
            let failed_first = solve.iterations <= 1 && solve.status.starts_with("update");
            solve.noise_free_weighted_error.is_finite() && !failed_first
        };
        let mut solve = self.program_solve(&sim, &calm, force.clone(), &options(measured))?;
        if !solved(&solve) {
            // The measured gate leaves the program no decision (a heavy aircraft measured
            // below its minimum speed, which no thrust leaves in one sample): the decision for
            // the planned gate at the measured mass.
            let mut planned = reference.states[0];
            planned[M] = measured[M];
            let from_plan = self.program_solve(&sim, &calm, force.clone(), &options(planned))?;
            let status = format!(
                "{} from the measured gate; from the planned one {}",
                solve.status, from_plan.status
            );
            solve = FloorSolve { status, ..from_plan };
        }
        let (mut handed, mut predicted_speeds) = (None, None);
        if solved(&solve) {
            // What the transferred model predicts for the aircraft, from its measured gate.
            let flight = self.fly_from(&sim, &measured, &solve.decision, 0, &calm);
            if is_complete(&flight, n) {
                let offset: Vec<f64> = flight
                    .isa_dev_k
                    .iter()
                    .zip(&flight.states)
                    .map(|(t, x)| t - self.nominal.params.isa_dev_at(x[X], x[H]))
                    .collect();
                predicted_speeds =
                    Some(margin::predicted(&self.nominal, &flight.states[1..], &offset));
                handed = Some(flight.states);
            }
            campaign.decision = &solve.decision - &force;
        }
        let ms = start.elapsed().as_secs_f64() * 1e3;
        Ok(AtGate {
            status: solve.status,
            iterations: solve.iterations as u32,
            ms,
            handed,
            predicted_speeds,
        })
    }

    /// One flight `j` of a stream with the transfer learner, on the noise of the campaign seed
    /// `seed`: from `state`, the state after the stream's previous aircraft (its records,
    /// the transfer's estimate and the flights' prediction errors of the speeds, carried by
    /// time sample), or from nothing. The aircraft is of type `fleet` of the stream's `types`.
    /// Returns the flight's trajectory and the state after it.
    pub(in crate::campaign) fn transfer_flight(
        &self,
        seed: u64,
        j: usize,
        state: Option<CampaignState>,
        (fleet, types): (usize, usize),
    ) -> Result<(Trajectory, CampaignState)> {
        let settings = self.transfer_settings();
        let n = self.n;
        let mut campaign = self.start(None)?;
        let mut transfer = match state {
            None => TransferState::new(&settings, types),
            Some(state) => {
                let Some(transfer) = state.transfer else {
                    bail!(
                        "the state before aircraft {j} has no transfer estimate (a damaged checkpoint?)"
                    )
                };
                if !transfer.fits(types) {
                    bail!(
                        "the transfer estimate before aircraft {j} is not this learner's shape \
                         for the stream's {types} types"
                    );
                }
                campaign.records = state.records;
                let mut sums = state.speed_errors.sums;
                let last = sums.last().copied().unwrap_or([0.0; 2]);
                sums.resize(n, last);
                campaign.speed_errors = SpeedErrors { flights: state.speed_errors.flights, sums };
                if !state.thrust_limits.fits(state.thrust_limits.ratios.len()) {
                    bail!(
                        "the maximum thrust ratios before aircraft {j} are not ratios > 0 (a \
                         damaged checkpoint?)"
                    );
                }
                campaign.thrust_limits = state.thrust_limits.resized(n);
                transfer
            }
        };
        let drift = self.config.drift_of(seed, j);
        let x0 = self.initial_deviation(flight_seed(seed, j));
        if fleet >= types {
            bail!("aircraft {j} is of type {fleet} of a stream of {types} types");
        }
        let at_gate = self.transfer_at_gate(&x0, (&transfer, fleet), &mut campaign)?;
        let flight = self.fly(&self.truth, &campaign.decision, flight_seed(seed, j), &drift);
        if is_complete(&flight, n) {
            let fit =
                flight_atmosphere(&flight).with_context(|| format!("aircraft {j}'s atmosphere"))?;
            if let Some(own) = fields_of(&fit)? {
                self.learn_factors(&flight, own, (&mut transfer, fleet), &settings)
                    .with_context(|| format!("the fleet's factors after aircraft {j}"))?;
            }
            transfer.learn_atmosphere(&fit, &settings);
            transfer.flights += 1;
        }
        let (summary, trajectory) = self.learn(j, flight, &x0, at_gate, &mut campaign)?;
        campaign.records.push(summary);
        let mut after = Self::state_of(&mut campaign);
        after.transfer = Some(transfer);
        Ok((trajectory, after))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric positive definite `FACTORS` square of magnitude `scale`, from `seed`.
    fn spd(seed: f64, scale: f64) -> Mat<f64> {
        let a = Mat::from_fn(FACTORS, FACTORS, |r, c| ((r * 7 + c * 3) as f64 + seed).sin());
        let mut m = &a * a.transpose();
        for i in 0..FACTORS {
            m[(i, i)] += 0.5;
        }
        Mat::from_fn(FACTORS, FACTORS, |r, c| scale * m[(r, c)])
    }

    #[test]
    fn the_types_joint_filter_is_the_batch_least_squares_of_its_measurements() {
        let settings = TransferSettings::default();
        let types = 2;
        let n = FACTORS * types;
        let mut state = TransferState::new(&settings, types);
        // Two flights, of type 0 then type 1: their fits (absolute) and covariances.
        let z = [
            Mat::from_fn(FACTORS, 1, |r, _| -0.02 + 0.003 * r as f64),
            Mat::from_fn(FACTORS, 1, |r, _| 0.01 - 0.004 * r as f64),
        ];
        let own = [spd(0.3, 1e-5), spd(1.7, 4e-5)];
        let prior = Mat::from_fn(n, n, |r, c| state.factors_covariance[r * n + c]);
        // The first flight's step of the other type is the correlation's share of its own.
        let fitted = z[0].clone();
        assert!(state.measure_type(0, &fitted, &own[0], &settings));
        for p in 0..FACTORS {
            let (own_step, other) = (state.factors[p], state.factors[FACTORS + p]);
            assert!((other - settings.type_correlation * own_step).abs() < 1e-15, "{p}");
        }
        let fitted = Mat::from_fn(FACTORS, 1, |r, _| z[1][(r, 0)] - state.factors_of(1)[r]);
        assert!(state.measure_type(1, &fitted, &own[1], &settings));
        assert_eq!(state.type_flights, [1, 1]);
        // The batch solution: `(P0^-1 + sum H^T R^-1 H)^-1 sum H^T R^-1 z`, `R` a fit's
        // covariance plus the aircraft's own spread.
        let spread = settings.aircraft_factor_std.powi(2);
        let mut information = inverse(&prior).expect("the prior");
        let mut rhs = Mat::<f64>::zeros(n, 1);
        for (t, (z, own)) in z.iter().zip(&own).enumerate() {
            let r = Mat::from_fn(FACTORS, FACTORS, |a, b| {
                own[(a, b)] + if a == b { spread } else { 0.0 }
            });
            let r_inverse = inverse(&r).expect("R");
            let weighted = &r_inverse * z;
            for a in 0..FACTORS {
                rhs[(t * FACTORS + a, 0)] += weighted[(a, 0)];
                for b in 0..FACTORS {
                    information[(t * FACTORS + a, t * FACTORS + b)] += r_inverse[(a, b)];
                }
            }
        }
        let covariance = inverse(&information).expect("the posterior");
        let mean = &covariance * &rhs;
        for p in 0..n {
            let want = mean[(p, 0)];
            assert!((state.factors[p] - want).abs() < 1e-9 * want.abs().max(1e-3), "{p}");
            for q in 0..n {
                let (got, want) = (state.factors_covariance[p * n + q], covariance[(p, q)]);
                assert!((got - want).abs() < 1e-9 * covariance[(p, p)], "{p} {q}: {got} {want}");
            }
        }
    }

    #[test]
    fn one_type_is_the_single_filter_bit_for_bit_whatever_the_types_correlation() {
        // The one-type filter as it was before the types: `K = P C^-1`, `P - K P`.
        let fitted = Mat::from_fn(FACTORS, 1, |r, _| 0.01 * (r as f64 - 1.5));
        let own = spd(0.9, 2e-5);
        for rho in [0.0, 0.9] {
            let settings = TransferSettings { type_correlation: rho, ..Default::default() };
            let mut state = TransferState::new(&settings, 1);
            let prior =
                Mat::from_fn(FACTORS, FACTORS, |r, c| state.factors_covariance[r * FACTORS + c]);
            let spread = settings.aircraft_factor_std.powi(2);
            let total = Mat::from_fn(FACTORS, FACTORS, |r, c| {
                prior[(r, c)] + own[(r, c)] + if r == c { spread } else { 0.0 }
            });
            let gain = &prior * inverse(&total).expect("C");
            let step = &gain * &fitted;
            let posterior = &prior - &gain * &prior;
            assert!(state.measure_type(0, &fitted, &own, &settings));
            for p in 0..FACTORS {
                assert_eq!(state.factors[p].to_bits(), step[(p, 0)].to_bits(), "{rho} {p}");
                for q in 0..FACTORS {
                    let want = 0.5 * (posterior[(p, q)] + posterior[(q, p)]);
                    let got = state.factors_covariance[p * FACTORS + q];
                    assert_eq!(got.to_bits(), want.to_bits(), "{rho} {p} {q}");
                }
            }
            // No type 1 in a stream of one.
            assert!(!state.measure_type(1, &fitted, &own, &settings));
        }
    }
}
