//! The simulator: one open-loop (feedforward) flight of the true aircraft under commanded
//! inputs, with thrust saturation, gusts, measurement noise and envelope reporting.

use crate::SimError;
use crate::drift::FlightDrift;
use crate::flight::{EventKind, EventLog, Flight, FlightConditions, Stop, StopReason};
use crate::hard_limits::{Crossing, HardLimits};
use crate::model::FlightModel;
use crate::noise::{GaussMarkov, standard_normal};
use crate::seed::{Source, source_rng};
use crate::settings::{NoiseSettings, Scenario, TruthEffects, validate_discretization};
use ilc_atmosphere::isa;
use ilc_atmosphere::wind::{WindField, WindModel, WindQuery};
use ilc_bada::Aircraft;
use ilc_dynamics::vertical::{self, GAMMA, H, M, NU, NX, THRUST, V, VerticalModel, X};
use ilc_dynamics::{Course, Discretization, Dynamics, step};
use ilc_envelope::{EnvelopeSettings, Limit, limits};

/// The name of a saturation at maximum climb thrust: that of the envelope's upper thrust
/// limit ([`Limit::name`]; a test checks they agree).
pub const THRUST_MAX_CLIMB: &str = "thrust <= max climb";
/// The name of a saturation at idle thrust: that of the envelope's lower thrust limit.
pub const THRUST_IDLE: &str = "thrust >= idle";

/// The realistic aircraft of a campaign: the true vertical model of Eq. (23) (the
/// scenario's parameters, the repetitive disturbance) flown open loop under commanded
/// inputs, with the scenario's trial-uncorrelated noise.
///
/// One sample `k` of [`Simulator::fly`]:
///
/// 1. the commanded thrust is clamped to `[T_idle, T_max,climb]` of the true aircraft at
///    `x(k)` (BADA, at the flight's temperature deviation); the true engine then produces
///    `thrust_factor` times the clamped command (Eq. (23) through [`VerticalModel`]), so a
///    thrust deficit also lowers the attainable maximum. A clamp is a
///    [`EventKind::Saturated`] event, and at the maximum the engine reports the thrust it
///    clipped to ([`Flight::rated_max_thrust_n`]). With a spool lag ([`TruthEffects`]), the engine's
///    thrust follows the clamped command, and the thrust held over the sample is the mean of
///    the lagged thrust over it (see [`TruthEffects`]); that is the applied input;
/// 2. the limits of Eq. (22) that involve the input are evaluated at `(x(k), u(k))`;
/// 3. the RK4 step map of `ilc-dynamics` ([`step`], Eq. (6)) integrates the true model with
///    the flight's wind and the gust `w(k)` held over the sample ([`FlightModel`]);
/// 4. a non-finite `x(k+1)` (or a non-positive speed or mass) stops the flight, and so does
///    an `x(k+1)` beyond a [`HardLimits`] bound (stall, dive speed, altitude band, path
///    angle; [`StopReason::LeftEnvelope`]); otherwise the state limits are evaluated at
///    `x(k+1)` and `x(k+1)` is measured with noise.
///
/// The true initial state `x(0)` is checked against the hard limits too
/// ([`StopReason::InitialStateOutsideEnvelope`]).
///
/// The envelope is that of [`ilc_envelope::limits`] with the default
/// [`EnvelopeSettings`] (every limit, path angle within -5 and +15 degrees), evaluated on the
/// true aircraft at the flight's temperature deviation. The acceleration limits use the
/// flight's dynamics without the gust: they bound the manoeuvre the inputs command, and the
/// gust is turbulence on top of it. The simulator reports exceedances; it never alters the
/// trajectory to avoid them (only the engine's thrust range is physical). Only beyond the
/// hard limits, where the aircraft has truly left its envelope, does it stop the flight:
/// [`HardLimits::default`] unless [`Simulator::with_hard_limits`] says otherwise.
///
/// The effects the nominal model lacks ([`TruthEffects`]: thrust lapse with Mach, drag rise,
/// spool lag) are off unless [`Simulator::with_effects`] switches them on; with all of them
/// off, a flight is bit for bit that of a simulator without them.
#[derive(Clone, Debug)]
pub struct Simulator {
    truth: VerticalModel,
    scenario: Scenario,
    disc: Discretization,
    limits: Vec<Limit>,
    hard_limits: HardLimits,
    /// The wind whose per-flight variation flights fly on top of the scenario's wind, in
    /// place of the scenario wind's own ([`Simulator::with_wind_variation_of`]).
    wind_variation: Option<WindModel>,
    effects: TruthEffects,
}

impl Simulator {
    /// The simulator of `aircraft` under `scenario`, sampled by `disc`.
    ///
    /// Rejects non-finite or out-of-range settings with [`SimError::InvalidSetting`] naming
    /// the field: negative or NaN standard deviations, a non-positive drag or thrust factor,
    /// a non-positive sample time, zero RK4 sub-steps. Flights stop at the default
    /// [`HardLimits`]; see [`Simulator::with_hard_limits`].
    pub fn new(
        aircraft: Aircraft,
        scenario: Scenario,
        disc: Discretization,
    ) -> Result<Self, SimError> {
        scenario.validate()?;
        validate_discretization(&disc)?;
        let truth = VerticalModel::new(aircraft, scenario.truth.clone());
        let limits = limits(&truth, &EnvelopeSettings::default());
        Ok(Self {
            truth,
            scenario,
            disc,
            limits,
            hard_limits: HardLimits::default(),
            wind_variation: None,
            effects: TruthEffects::none(),
        })
    }

    /// The same simulator, whose flights fly the scenario's wind as it is plus the per-flight
    /// variation of `wind`: the flight's wind is the scenario's plus `eps` times `wind`
    /// (`eps` drawn with `noise.wind_scale_std`, as in every flight), both on the scenario's
    /// course, instead of `1 + eps` times the scenario's. With the wind a model knows as the
    /// scenario's (calm, or a forecast) and the true wind as `wind`, that is the known wind
    /// with the non-repetitive part of the true wind on top, which the noise floor's nominal
    /// aircraft flies: the rest of the true wind is the learner's to learn, its
    /// flight-to-flight variation is not.
    pub fn with_wind_variation_of(mut self, wind: WindModel) -> Self {
        self.wind_variation = Some(wind);
        self
    }

    /// The wind whose per-flight variation flights fly on top of the scenario's, if
    /// [`Simulator::with_wind_variation_of`] gave one.
    pub fn wind_variation(&self) -> Option<&WindModel> {
        self.wind_variation.as_ref()
    }

    /// The same simulator with the true aircraft's `effects` (thrust lapse with Mach, drag
    /// rise, spool lag). Rejects an invalid setting with [`SimError::InvalidSetting`] naming
    /// the field.
    pub fn with_effects(mut self, effects: TruthEffects) -> Result<Self, SimError> {
        effects.validate()?;
        self.effects = effects;
        Ok(self)
    }

    /// The effects of the true aircraft that the nominal model lacks.
    pub fn effects(&self) -> &TruthEffects {
        &self.effects
    }

    /// The same simulator with flights stopping at `hard_limits` instead
    /// ([`HardLimits::none`]: only at non-finite or non-physical states). Rejects an invalid
    /// setting with [`SimError::InvalidSetting`] naming the field.
    pub fn with_hard_limits(mut self, hard_limits: HardLimits) -> Result<Self, SimError> {
        hard_limits.validate()?;
        self.hard_limits = hard_limits;
        Ok(self)
    }

    /// The hard limits at which a flight stops.
    pub fn hard_limits(&self) -> &HardLimits {
        &self.hard_limits
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The discretisation.
    pub fn discretization(&self) -> &Discretization {
        &self.disc
    }

    /// The true vertical model (the scenario's parameters, before per-flight variations).
    pub fn truth(&self) -> &VerticalModel {
        &self.truth
    }

    /// The envelope limits every flight is checked against.
    pub fn limits(&self) -> &[Limit] {
        &self.limits
    }

    /// The gate of the flight with seed `seed`: its true initial state and what its sensors
    /// measure there, before it flies ([`Gate`]). The true initial state is the planned one
    /// `planned_x0` with the true initial mass
    /// ([`ilc_dynamics::ModelParameters::initial_mass_kg`]), plus the flight's initial-state
    /// deviation, a zero-mean Gaussian draw of standard deviation
    /// [`crate::NoiseSettings::initial_state_std`] per state from a generator of its own (so
    /// that the other noise sources draw as they do without it). Its measurement is the first
    /// draw of the flight's measurement noise: [`Simulator::fly_drifted`] with the same seed
    /// starts from `state` and records `measured` as its measurement of `x(0)`, bit for bit.
    pub fn gate(&self, planned_x0: &[f64; NX], seed: u64) -> Gate {
        let state = self.gate_state(planned_x0, seed);
        let mut measurement_rng = source_rng(seed, Source::Measurement);
        let std = &self.scenario.noise.measurement_std;
        let measured =
            std::array::from_fn(|i| state[i] + std[i] * standard_normal(&mut measurement_rng));
        Gate { state, measured }
    }

    /// The true initial state of the flight with seed `seed` (see [`Simulator::gate`]).
    fn gate_state(&self, planned_x0: &[f64; NX], seed: u64) -> [f64; NX] {
        let mut x = *planned_x0;
        x[M] = self.truth.params.initial_mass_kg(planned_x0[M]);
        let mut rng = source_rng(seed, Source::InitialState);
        for (x, std) in x.iter_mut().zip(&self.scenario.noise.initial_state_std) {
            // Every state draws, so that a deviation of one state does not depend on the
            // settings of the others; a zero deviation leaves the state as it is, bit for bit.
            let draw = standard_normal(&mut rng);
            if *std != 0.0 {
                *x += std * draw;
            }
        }
        x
    }

    /// One flight of the inputs `u(0..N)` (SI, layout `(T N, C_L)`), open loop, from the
    /// planned initial state with the true initial mass
    /// ([`ilc_dynamics::ModelParameters::initial_mass_kg`]) and the flight's initial-state
    /// deviation ([`Simulator::gate`]). All the flight's noise comes from `seed` (see
    /// [`crate::flight_seed`]): the same seed gives a bit-identical flight.
    ///
    /// Never panics: a non-finite input or state, or a state beyond the hard limits, ends
    /// the flight with [`Flight::stopped`] set and keeps what was flown.
    pub fn fly(&self, planned_x0: &[f64; NX], inputs: &[[f64; NU]], seed: u64) -> Flight {
        self.fly_with(planned_x0, inputs.len(), &mut Feedforward(inputs), seed)
    }

    /// One flight of `n` samples whose command at each sample comes from `controller`, given
    /// the latest measurement (the measurement of `x(k)`): feedforward inputs, or a tracking
    /// controller following a reference. The noise is drawn exactly as in
    /// [`Simulator::fly`], so a flight's noise does not depend on the controller.
    pub fn fly_with(
        &self,
        planned_x0: &[f64; NX],
        n: usize,
        controller: &mut dyn Controller,
        seed: u64,
    ) -> Flight {
        self.fly_drifted(planned_x0, n, controller, seed, &FlightDrift::NONE)
    }

    /// [`Simulator::fly_with`] with the repetitive truth drifted by `drift` (see
    /// [`crate::DriftSettings::at`]): the wind speed scaled, the wind direction rotated and
    /// the temperature deviation shifted before the flight's own variation. With
    /// [`FlightDrift::NONE`] it is `fly_with`, bit for bit.
    pub fn fly_drifted(
        &self,
        planned_x0: &[f64; NX],
        n: usize,
        controller: &mut dyn Controller,
        seed: u64,
        drift: &FlightDrift,
    ) -> Flight {
        let noise = &self.scenario.noise;
        let dt = self.disc.dt_s;

        // The flight's atmosphere, then its own generators for gusts and measurements.
        let mut atmosphere_rng = source_rng(seed, Source::Atmosphere);
        // The temperature's draw first, then the wind's (the order the generator gives them).
        let isa_dev_draw_k = noise.isa_dev_std_k * standard_normal(&mut atmosphere_rng);
        let wind_scale_draw = noise.wind_scale_std * standard_normal(&mut atmosphere_rng);
        let conditions = self.conditions(drift, isa_dev_draw_k, wind_scale_draw);
        let mut model = self.flight_model(&conditions, drift);
        let mut gust_rng = source_rng(seed, Source::Gust);
        let mut gust = GaussMarkov::new(
            [noise.gust_accel_std_m_s2, noise.gust_turn_std_rad_s],
            noise.gust_time_constant_s,
            dt,
            &mut gust_rng,
        );
        let mut measurement_rng = source_rng(seed, Source::Measurement);
        let mut measure = |x: &[f64; NX]| -> [f64; NX] {
            std::array::from_fn(|i| {
                x[i] + noise.measurement_std[i] * standard_normal(&mut measurement_rng)
            })
        };
        let mut air_data_rng = source_rng(seed, Source::AirData);
        let mut measure_temperature = |x: &[f64; NX], isa_dev_k: f64| -> f64 {
            isa::temperature(x[H], isa_dev_k)
                + noise.temperature_std_k * standard_normal(&mut air_data_rng)
        };

        let mut downlink_rng = source_rng(seed, Source::Downlink);
        let course = &self.truth.params.course;
        let mut measure_wind = |model: &FlightModel, x: &[f64; NX], t_s: f64| -> [f64; 2] {
            let [north, east] = true_wind(model, course, x, t_s);
            let mut error = || noise.wind_std_m_s * standard_normal(&mut downlink_rng);
            [north + error(), east + error()]
        };

        let mut flight = Flight {
            states: Vec::with_capacity(n + 1),
            measured: Vec::with_capacity(n + 1),
            applied_inputs: Vec::with_capacity(n),
            rated_max_thrust_n: Vec::with_capacity(n),
            gusts: Vec::with_capacity(n),
            conditions,
            isa_dev_k: Vec::with_capacity(n + 1),
            measured_temperature_k: Vec::with_capacity(n + 1),
            measured_wind_m_s: Vec::with_capacity(n + 1),
            events: Vec::new(),
            stopped: None,
        };
        let mut x = self.gate_state(planned_x0, seed);
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            let state = VerticalModel::STATE_NAMES[i];
            flight.stopped =
                Some(Stop { k: 0, reason: StopReason::NonFiniteInitialState { state } });
            return flight;
        }
        if let Some(Crossing { limit, value, bound }) = self.left_envelope(&model, &x) {
            let reason = StopReason::InitialStateOutsideEnvelope { limit, value, bound };
            flight.stopped = Some(Stop { k: 0, reason });
            return flight;
        }
        flight.states.push(x);
        let isa_dev_k = model.truth().params.isa_dev_at(x[X], x[H]);
        flight.isa_dev_k.push(isa_dev_k);
        flight.measured_temperature_k.push(measure_temperature(&x, isa_dev_k));
        flight.measured_wind_m_s.push(measure_wind(&model, &x, 0.0));
        flight.measured.push(measure(&x));

        let mut log = EventLog::default();
        let mut engine = SpoolLag::new(self.effects.spool_time_constant_s, dt);
        for k in 0..n {
            let t_s = k as f64 * dt;
            let latest = flight.measured.last().copied().unwrap_or(x);
            let command = &controller.command(k, &latest);
            if let Some(i) = command.iter().position(|v| !v.is_finite()) {
                let input = VerticalModel::INPUT_NAMES[i];
                flight.stopped = Some(Stop { k, reason: StopReason::NonFiniteInput { input } });
                break;
            }
            let (mut u, rated) = self.saturate(model.truth(), &x, command, k, t_s, &mut log);
            if let Some(engine) = &mut engine {
                u[THRUST] = engine.advance(u[THRUST]);
            }
            self.check_limits(&model, &x, &u, k, t_s, true, &mut log);

            let [accel, turn] = gust.value();
            model.set_gust(accel, turn);
            let next = step(&model, &self.disc, &x, &u, k);
            if let Some(reason) = unflyable(&next) {
                flight.stopped = Some(Stop { k, reason });
                break;
            }
            if let Some(Crossing { limit, value, bound }) = self.left_envelope(&model, &next) {
                flight.stopped =
                    Some(Stop { k, reason: StopReason::LeftEnvelope { limit, value, bound } });
                break;
            }
            x = next;
            flight.states.push(x);
            let isa_dev_k = model.truth().params.isa_dev_at(x[X], x[H]);
            flight.isa_dev_k.push(isa_dev_k);
            flight.measured_temperature_k.push(measure_temperature(&x, isa_dev_k));
            flight.measured_wind_m_s.push(measure_wind(&model, &x, t_s + dt));
            flight.measured.push(measure(&x));
            flight.applied_inputs.push(u);
            flight.rated_max_thrust_n.push(rated);
            flight.gusts.push([accel, turn]);
            self.check_limits(&model, &x, &u, k + 1, t_s + dt, false, &mut log);
            gust.advance(&mut gust_rng);
        }
        flight.events = log.into_events();
        flight
    }

    /// The true aircraft of a flight under `conditions`, its repetitive truth drifted by
    /// `drift`, with the effects and no gust yet.
    fn flight_model(&self, conditions: &FlightConditions, drift: &FlightDrift) -> FlightModel {
        let mut truth = self.truth.clone();
        truth.params.isa_dev_k = conditions.isa_dev_k;
        // The wind is resolved on the course: veering it by a turns it a further from the
        // course, as turning the course back by a would.
        truth.params.course = truth.params.course.turned(-drift.wind_direction_rad);
        let mut wind_scale = conditions.wind_scale;
        if let Some(variation) = &self.wind_variation {
            let known = std::mem::take(&mut truth.params.wind);
            truth.params.wind = WindModel::sum(known, variation.scaled(wind_scale));
            wind_scale = 1.0;
        }
        // A weather file's fields are read from the flight's own start on.
        truth.params.start_at(drift.start_s);
        FlightModel::new(truth, wind_scale).with_effects(&self.effects)
    }

    /// The repetitive truth of a flight drifted by `drift`: the true aircraft, its effects and
    /// its atmosphere as a flight of [`Simulator::fly_drifted`] meets them with every draw of
    /// the noise at zero (the scenario's temperature deviation and wind, drifted; no gust).
    /// Its step map is the one a flight of [`Simulator::without_noise`] integrates, so its
    /// exact Jacobians ([`ilc_dynamics::linearize`]) are the true aircraft's. The spool lag
    /// acts between samples and is not in it ([`SpoolLag`]).
    pub fn repetitive_model(&self, drift: &FlightDrift) -> FlightModel {
        self.flight_model(&self.conditions(drift, 0.0, 0.0), drift)
    }

    /// A flight's atmosphere: the scenario's temperature deviation and wind drifted by
    /// `drift`, with the flight's own draws (`isa_dev_draw_k`, K, and the relative wind-speed
    /// variation `wind_scale_draw`) on top; with [`Simulator::with_wind_variation_of`] the
    /// wind factor is that of the variation alone.
    fn conditions(
        &self,
        drift: &FlightDrift,
        isa_dev_draw_k: f64,
        wind_scale_draw: f64,
    ) -> FlightConditions {
        let repetitive_wind = if self.wind_variation.is_some() { 0.0 } else { 1.0 };
        FlightConditions {
            isa_dev_k: (self.truth.params.isa_dev_k + drift.isa_dev_k) + isa_dev_draw_k,
            wind_scale: drift.wind_scale * (repetitive_wind + wind_scale_draw),
        }
    }

    /// The same simulator without its non-repetitive noise ([`NoiseSettings::none`]): no
    /// gust, no measurement noise, no per-flight variation of the atmosphere. Its flights
    /// fly the repetitive truth alone, and every flight of the same inputs is the same.
    pub fn without_noise(&self) -> Self {
        let mut quiet = self.clone();
        quiet.scenario.noise = NoiseSettings::none();
        quiet
    }

    /// The engine's spool lag at this simulator's sample time, if the true aircraft has one.
    pub fn spool_lag(&self) -> Option<SpoolLag> {
        SpoolLag::new(self.effects.spool_time_constant_s, self.disc.dt_s)
    }

    /// The first hard limit the finite state `x` has crossed, on the flight's true aircraft
    /// at the flight's temperature deviation.
    fn left_envelope(&self, model: &FlightModel, x: &[f64; NX]) -> Option<Crossing> {
        let truth = model.truth();
        self.hard_limits.crossed(&truth.aircraft, truth.params.isa_dev_at(x[X], x[H]), x)
    }

    /// The command with its thrust clamped to the true engine's range at `x`, and the clamp
    /// recorded as a saturation event; with the maximum climb thrust where it clipped there.
    fn saturate(
        &self,
        truth: &VerticalModel,
        x: &[f64; NX],
        command: &[f64; NU],
        k: usize,
        t_s: f64,
        log: &mut EventLog,
    ) -> ([f64; NU], Option<f64>) {
        let (ac, dev) = (&truth.aircraft, truth.params.isa_dev_at(x[X], x[H]));
        let idle = ac.thrust_idle(x[H], x[V], dev);
        let max_climb = ac.thrust_max_climb(x[H], x[V], dev);
        let mut u = *command;
        let mut rated = None;
        // Explicit comparisons rather than f64::clamp, which panics on inverted bounds.
        if u[THRUST] > max_climb {
            let limit = (THRUST_MAX_CLIMB, Limit::ThrustMaxClimb(1.0).key());
            log.record(EventKind::Saturated, limit, k, t_s, u[THRUST] - max_climb);
            u[THRUST] = max_climb;
            rated = Some(max_climb);
        } else if u[THRUST] < idle {
            let limit = (THRUST_IDLE, Limit::ThrustIdle.key());
            log.record(EventKind::Saturated, limit, k, t_s, idle - u[THRUST]);
            u[THRUST] = idle;
        }
        (u, rated)
    }

    /// Evaluates the limits that involve the input (`with_input`, at `(x(k), u(k))`) or the
    /// state alone (at `x(k)`), and records each exceeded one.
    #[allow(clippy::too_many_arguments)]
    fn check_limits(
        &self,
        model: &FlightModel,
        x: &[f64; NX],
        u: &[f64; NU],
        k: usize,
        t_s: f64,
        with_input: bool,
        log: &mut EventLog,
    ) {
        // The acceleration limits read the flight's own dynamics (scaled wind, no gust).
        let mut rates: Option<[f64; NX]> = None;
        for &limit in self.limits.iter().filter(|l| l.uses_input() == with_input) {
            let value = match limit {
                Limit::AccelLong(sign, a_l) => {
                    let dx = *rates.get_or_insert_with(|| model.derivative_without_gust(x, u, t_s));
                    sign * dx[vertical::V] - a_l
                }
                Limit::AccelNormal(sign, a_n) => {
                    let dx = *rates.get_or_insert_with(|| model.derivative_without_gust(x, u, t_s));
                    sign * x[V] * dx[GAMMA] - a_n
                }
                other => other.value(model.truth(), x, u, t_s),
            };
            if value > 0.0 {
                log.record(EventKind::Exceeded, (limit.name(), limit.key()), k, t_s, value);
            }
        }
    }
}

/// The engine's first-order spool lag `dT_e/dt = (T_c - T_e) / tau` under a command `T_c`
/// held over each sample, integrated exactly from sample to sample ([`TruthEffects`]).
///
/// Over a sample of length `dt`, with `delta = exp(-dt/tau)` and
/// `mu = (tau/dt) (1 - exp(-dt/tau))`:
///
/// ```text
/// T_e(k+1) = delta T_e(k) + (1 - delta) T_c(k)
/// T(k)     = mu T_e(k) + (1 - mu) T_c(k)        (the mean of T_e over the sample)
/// ```
///
/// `T(k)` is the thrust held over the sample, the one Eq. (23) integrates. The first command
/// sets `T_e(0) = T_c(0)`: the engine starts established. Both lines are linear, so the lag
/// is a linear system of its own (one state, `T_e`) between the command and the dynamics.
#[derive(Clone, Debug, PartialEq)]
pub struct SpoolLag {
    /// `exp(-dt/tau)`: the part of the gap to the command left after one sample.
    decay: f64,
    /// `(tau/dt) (1 - exp(-dt/tau))`: the mean over a sample of the gap's decay.
    mean_decay: f64,
    /// `T_e(k)`, N; `None` before the first command.
    thrust_n: Option<f64>,
}

impl SpoolLag {
    /// The lag of time constant `tau_s` sampled at `dt_s`; `None` when there is no lag
    /// (`tau_s = 0`), so that the command then acts unchanged.
    pub fn new(tau_s: f64, dt_s: f64) -> Option<Self> {
        (tau_s > 0.0).then(|| {
            let ratio = dt_s / tau_s;
            // `-expm1(-r)` is `1 - exp(-r)` without the cancellation of a long time constant.
            Self { decay: (-ratio).exp(), mean_decay: -(-ratio).exp_m1() / ratio, thrust_n: None }
        })
    }

    /// `delta = exp(-dt/tau)`: `T_e(k+1) = delta T_e(k) + (1 - delta) T_c(k)`.
    pub fn decay(&self) -> f64 {
        self.decay
    }

    /// `mu = (tau/dt) (1 - exp(-dt/tau))`: `T(k) = mu T_e(k) + (1 - mu) T_c(k)`.
    pub fn mean_decay(&self) -> f64 {
        self.mean_decay
    }

    /// The thrust held over the sample of the (clamped) command `command_n`, N: the mean of
    /// the lagged thrust over the sample. Advances `T_e` to the next sample. The first
    /// command sets `T_e(0)`, so that the engine starts established.
    pub fn advance(&mut self, command_n: f64) -> f64 {
        let start = self.thrust_n.unwrap_or(command_n);
        let gap = start - command_n;
        self.thrust_n = Some(command_n + gap * self.decay);
        command_n + gap * self.mean_decay
    }

    /// The commands `T_c(0..N)` and engine thrusts `T_e(0..=N)` of an engine that starts
    /// established and produced the thrusts `applied` (`T(0..N)`, what
    /// [`SpoolLag::advance`] returned): the lag inverted sample by sample,
    /// `T_c(k) = (T(k) - mu T_e(k)) / (1 - mu)`. A flight's `applied_inputs` give back the
    /// clamped commands its engine followed.
    pub fn invert(&self, applied: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let mut commands = Vec::with_capacity(applied.len());
        let mut engine = Vec::with_capacity(applied.len() + 1);
        let Some(&first) = applied.first() else { return (commands, engine) };
        let mut thrust = first;
        for &t in applied {
            engine.push(thrust);
            let command = (t - self.mean_decay * thrust) / (1.0 - self.mean_decay);
            thrust = command + (thrust - command) * self.decay;
            commands.push(command);
        }
        engine.push(thrust);
        (commands, engine)
    }
}

/// Why the state `x` cannot be flown on, if it cannot.
fn unflyable(x: &[f64; NX]) -> Option<StopReason> {
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Some(StopReason::NonFiniteState { state: VerticalModel::STATE_NAMES[i] });
    }
    for i in [V, M] {
        if !(x[i] > 0.0) {
            let state = VerticalModel::STATE_NAMES[i];
            return Some(StopReason::NonPhysicalState { state, value: x[i] });
        }
    }
    None
}

/// A flight at its gate, before it flies: the true initial state and its measurement (SI,
/// the state layout of `ilc_dynamics::vertical`). The learner knows only `measured`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gate {
    /// The true initial state `x(0)`.
    pub state: [f64; NX],
    /// Its measurement, as the flight records it (`Flight::measured[0]`).
    pub measured: [f64; NX],
}

/// A flight's command law: the input of sample `k` from the latest measurement of the state
/// (SI, the layouts of `ilc_dynamics::vertical`).
pub trait Controller {
    /// The commanded `(T, C_L)` at sample `k`, given the measurement of `x(k)`.
    fn command(&mut self, k: usize, measured: &[f64; NX]) -> [f64; NU];
}

/// Open-loop inputs `u(0..N)`: the command at sample `k` is `u(k)`, whatever was measured.
pub struct Feedforward<'a>(pub &'a [[f64; NU]]);

impl Controller for Feedforward<'_> {
    fn command(&mut self, k: usize, _measured: &[f64; NX]) -> [f64; NU] {
        self.0[k]
    }
}

/// The true wind at the state `x` of a flight of `model`, at `t_s` into it, as the vector
/// `[north, east]` m/s it blows towards: the model's wind resolved on its course (which a
/// drifted direction has turned, [`Simulator::fly_drifted`]) and turned back to the north
/// and east of the track `course` the aircraft flies.
fn true_wind(model: &FlightModel, course: &Course, x: &[f64; NX], t_s: f64) -> [f64; 2] {
    let params = &model.truth().params;
    let query = WindQuery {
        alt_m: x[H],
        along_track_m: x[X],
        time_s: t_s,
        course_rad: params.course.at(x[X]),
    };
    params.wind.wind(&query).north_east(course.at(x[X]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ilc_dynamics::ModelParameters;

    #[test]
    fn the_spool_lag_inverted_gives_back_the_commands_and_the_engine_thrust() {
        let mut lag = SpoolLag::new(2.0, 2.0).expect("a lag");
        let commands = [100e3, 100e3, 120e3, 90e3, 90e3, 60e3, 110e3];
        let applied: Vec<f64> = commands.iter().map(|&c| lag.advance(c)).collect();
        let (back, engine) = lag.invert(&applied);
        for (got, want) in back.iter().zip(commands) {
            assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
        }
        // T_e(0) is the first command; T_e(N) is the lag's own state after the last sample.
        assert_eq!(engine[0], commands[0]);
        let last = lag.thrust_n.expect("advanced");
        assert!((engine[commands.len()] - last).abs() < 1e-9 * last);
        // The two lines of the lag, independently: T_e after one sample of a step from
        // 100 kN to 120 kN is 120 - 20 e^-1 kN, and the mean over it 120 - 20 (1 - e^-1).
        let step = SpoolLag::new(2.0, 2.0).expect("a lag");
        let (_, engine) = step.invert(&[100e3, 120e3 - 20e3 * (1.0 - (-1.0f64).exp())]);
        assert!((engine[2] - (120e3 - 20e3 * (-1.0f64).exp())).abs() < 1e-6);
    }

    #[test]
    fn a_noise_free_flight_is_the_repetitive_model_stepped() {
        use crate::settings::NoiseSettings;
        let aircraft = ilc_bada::bundled::open_a320().expect("bundled aircraft");
        let truth =
            ModelParameters { thrust_factor: 0.95, isa_dev_k: 4.0, ..ModelParameters::nominal() };
        let noise =
            NoiseSettings { gust_accel_std_m_s2: 0.1, isa_dev_std_k: 2.0, ..NoiseSettings::none() };
        let sim = Simulator::new(aircraft, Scenario { truth, noise }, Discretization::new(2.0))
            .expect("valid")
            .without_noise();
        let drift = FlightDrift { isa_dev_k: 1.5, ..FlightDrift::NONE };
        let x0 = [110.0, 0.1, 0.0, 600.0, 65_000.0];
        let inputs = vec![[110e3, 0.9]; 5];
        let flight = sim.fly_drifted(&x0, 5, &mut Feedforward(&inputs), 7, &drift);
        assert_eq!(flight.conditions.isa_dev_k, 5.5);
        let model = sim.repetitive_model(&drift);
        let mut x = x0;
        for (k, u) in flight.applied_inputs.iter().enumerate() {
            x = step(&model, sim.discretization(), &x, u, k);
            assert_eq!(x, flight.states[k + 1]);
        }
        assert_eq!(flight.measured, flight.states);
    }

    #[test]
    fn saturation_names_are_the_envelope_thrust_limits() {
        let aircraft = ilc_bada::bundled::open_a320().expect("bundled aircraft");
        let model = VerticalModel::new(aircraft, ModelParameters::nominal());
        let names: Vec<_> =
            limits(&model, &EnvelopeSettings::default()).iter().map(|l| l.name()).collect();
        assert!(names.contains(&THRUST_MAX_CLIMB) && names.contains(&THRUST_IDLE), "{names:?}");
    }
}
