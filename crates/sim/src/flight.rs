//! The record of one simulated flight: true and measured states, the inputs the engine
//! produced, the gusts, the envelope and saturation events, and why it stopped, if it did.

use std::fmt;

/// The per-flight draws of the atmosphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlightConditions {
    /// The flight's temperature deviation from ISA, K (the scenario's plus this flight's
    /// variation).
    pub isa_dev_k: f64,
    /// The factor `1 + eps` on the scenario's wind speed (times the drift's); `eps` alone,
    /// on the variation's wind, with [`crate::Simulator::with_wind_variation_of`].
    pub wind_scale: f64,
}

/// What an [`EnvelopeEvent`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum EventKind {
    /// The commanded thrust was outside the true engine's range and was clipped to it;
    /// `value` is by how much, N.
    Saturated,
    /// The flight exceeded a limit of Eq. (22); `value` is the limit's `g(x, u) > 0` in its
    /// SI unit (see [`ilc_envelope::Limit`]).
    Exceeded,
}

/// A run of consecutive samples at which one limit was exceeded (or the thrust saturated).
///
/// Consecutive samples of the same limit are merged into one event: a dip below the minimum
/// speed lasting 40 samples is one event with its first and last sample and its worst value,
/// not 40 lines. Limits that involve the input are evaluated at the input's samples
/// `k = 0..N-1` with the state `x(k)` the input meets; limits on the state alone at the
/// states `k = 1..=N` (the convention of `ilc_envelope`).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvelopeEvent {
    /// Saturation or exceedance.
    pub kind: EventKind,
    /// The limit's name, from [`ilc_envelope::Limit::name`] (e.g. `"thrust <= max
    /// climb"`, `"CAS >= C_v V_stall"`).
    pub limit: &'static str,
    /// The limit's key in the outputs, from [`ilc_envelope::Limit::key`] (e.g. `"thrust_max"`,
    /// `"V_MO"`); a saturation of the engine is `"thrust_max"` or `"thrust_idle"`.
    pub key: &'static str,
    /// The first sample of the run.
    pub first_k: usize,
    /// The last sample of the run (equal to `first_k` for a single sample).
    pub last_k: usize,
    /// The time of the first sample, s.
    pub t_s: f64,
    /// The sample of the worst value.
    pub worst_k: usize,
    /// The worst (largest) value over the run, positive, SI (N for saturation).
    pub value: f64,
}

impl EnvelopeEvent {
    /// The number of samples of the run.
    pub fn samples(&self) -> usize {
        self.last_k - self.first_k + 1
    }

    /// Whether the run covers sample `k`.
    pub fn covers(&self, k: usize) -> bool {
        (self.first_k..=self.last_k).contains(&k)
    }
}

impl fmt::Display for EnvelopeEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match self.kind {
            EventKind::Saturated => "saturated",
            EventKind::Exceeded => "exceeded",
        };
        write!(
            f,
            "{} {what} at samples {}..={} (from t = {} s), worst {} at sample {}",
            self.limit, self.first_k, self.last_k, self.t_s, self.value, self.worst_k
        )
    }
}

/// Why a flight stopped before its last input.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum StopReason {
    /// The planned initial state (or the true initial mass) is not finite; nothing was flown.
    NonFiniteInitialState {
        /// The state's name with unit.
        state: &'static str,
    },
    /// The commanded input `u(k)` is not finite.
    NonFiniteInput {
        /// The input's name with unit.
        input: &'static str,
    },
    /// The step from `x(k)` gave a non-finite state `x(k+1)`.
    NonFiniteState {
        /// The first non-finite state's name with unit.
        state: &'static str,
    },
    /// The step from `x(k)` gave a finite `x(k+1)` with a non-positive speed or mass, where
    /// Eq. (23) (which divides by both) means nothing.
    NonPhysicalState {
        /// The state's name with unit.
        state: &'static str,
        /// Its value.
        value: f64,
    },
    /// The step from `x(k)` gave a finite `x(k+1)` beyond a hard limit
    /// ([`crate::HardLimits`]): the aircraft has left its flight envelope (stalled,
    /// overspeeded past the dive speed, left the altitude band, or upset).
    LeftEnvelope {
        /// The hard limit's name, one of the constants of [`crate::hard_limits`] (e.g.
        /// [`crate::hard_limits::STALL`], `"CAS >= V_stall"`).
        limit: &'static str,
        /// The state's value there, SI: CAS m/s, Mach, pressure altitude m or path angle rad.
        value: f64,
        /// The bound it crossed, same unit (for the path angle, signed like the value).
        bound: f64,
    },
    /// The (finite) true initial state `x(0)` is already beyond a hard limit; nothing was
    /// flown.
    InitialStateOutsideEnvelope {
        /// The hard limit's name, as in [`StopReason::LeftEnvelope`].
        limit: &'static str,
        /// The state's value there, SI.
        value: f64,
        /// The bound it crossed, same unit.
        bound: f64,
    },
}

/// `"CAS 51.2 m/s below V_stall 62.0 m/s"`: a hard limit's crossing in words, SI (a path
/// angle also in degrees).
fn write_crossing(f: &mut fmt::Formatter<'_>, limit: &str, value: f64, bound: f64) -> fmt::Result {
    let Some((quantity, unit, bound_name, below)) = crate::hard_limits::describe(limit) else {
        return write!(f, "{limit} crossed: {value} beyond {bound}");
    };
    let side = if below { "below" } else { "above" };
    match unit {
        "" => write!(f, "{quantity} {value:.3} {side} {bound_name} {bound:.3}"),
        "rad" => write!(
            f,
            "{quantity} {value:.4} rad ({:.1} deg) beyond {bound_name} {bound:.4} rad ({:.1} deg)",
            value.to_degrees(),
            bound.to_degrees()
        ),
        _ => write!(f, "{quantity} {value:.1} {unit} {side} {bound_name} {bound:.1} {unit}"),
    }
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StopReason::NonFiniteInitialState { state } => {
                write!(f, "the initial state {state} is not finite")
            }
            StopReason::NonFiniteInput { input } => write!(f, "the input {input} is not finite"),
            StopReason::NonFiniteState { state } => {
                write!(f, "the next state {state} is not finite")
            }
            StopReason::NonPhysicalState { state, value } => {
                write!(f, "the next state {state} = {value} is not positive")
            }
            StopReason::LeftEnvelope { limit, value, bound } => {
                write!(f, "the next state left the envelope: ")?;
                write_crossing(f, limit, *value, *bound)
            }
            StopReason::InitialStateOutsideEnvelope { limit, value, bound } => {
                write!(f, "the initial state is outside the envelope: ")?;
                write_crossing(f, limit, *value, *bound)
            }
        }
    }
}

/// Where and why a flight stopped.
///
/// `k` is the sample whose step could not be flown, or whose step led out of the envelope:
/// the step from `x(k)` under `u(k)` gave a state `x(k+1)` that is not finite, not physical,
/// or beyond a hard limit ([`StopReason::LeftEnvelope`]; that state was at time
/// `(k + 1) dt`). The flight holds the good states `x(0..=k)` and the `k` inputs that
/// produced them, not `u(k)` or `x(k+1)`; the events may still include sample `k`'s
/// saturation and input limits, since those were evaluated before the step. A non-finite
/// input `u(k)` stops at `k` likewise. For an initial state that is not finite or already
/// outside the envelope, `k = 0` and no state is recorded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stop {
    /// The sample whose step failed.
    pub k: usize,
    /// Why.
    pub reason: StopReason,
}

impl fmt::Display for Stop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "flight stopped at sample {}: {}", self.k, self.reason)
    }
}

/// One simulated flight.
///
/// Index conventions: `states[k]` is `x(k)` and `measured[k]` its measurement, for
/// `k = 0..=K` (`K = N` for a complete flight of `N` inputs); `applied_inputs[k]`, the input
/// the engine produced at sample `k` after saturation, and `gusts[k]`, the gust held over
/// that sample, for `k = 0..K`. The learner's lifted output `y = [y(1) .. y(N)]` is
/// `measured[1..]`; `measured[0]` is a noisy measurement of the true initial state.
#[derive(Clone, Debug, PartialEq)]
pub struct Flight {
    /// The true states `x(0..=K)`, SI, layout of `ilc_dynamics::vertical`.
    pub states: Vec<[f64; 5]>,
    /// The measured states `x(k) + mu(k)`, `k = 0..=K`.
    pub measured: Vec<[f64; 5]>,
    /// The inputs flown, after clamping the thrust to the true engine's range, `k = 0..K`.
    pub applied_inputs: Vec<[f64; 2]>,
    /// The maximum climb thrust the engine reports where it clipped the command to it, N, at
    /// its climb rating, as a FADEC knows it (before the spool lag, which the applied thrust
    /// follows); `None` at the samples it did not clip there, `k = 0..K`.
    pub rated_max_thrust_n: Vec<Option<f64>>,
    /// The gust `[a_g m/s^2, q_g rad/s]` held over each sample, `k = 0..K`.
    pub gusts: Vec<[f64; 2]>,
    /// The flight's temperature deviation and wind scale.
    pub conditions: FlightConditions,
    /// The air's temperature deviation from ISA at each true state, K: the conditions' one
    /// everywhere, plus a weather file's field where the truth has one
    /// (`ilc_dynamics::ModelParameters::isa_dev_at`).
    pub isa_dev_k: Vec<f64>,
    /// The static air temperature the aircraft reports at each sample, K: the true air's at
    /// its true state plus the error of [`crate::NoiseSettings::temperature_std_k`]. With the
    /// measured altitude it gives the learner the air's temperature along the flight.
    pub measured_temperature_k: Vec<f64>,
    /// The wind the aircraft reports at each sample, `[north, east]` m/s (the direction it
    /// blows towards): the true wind at its true state plus the error of
    /// [`crate::NoiseSettings::wind_std_m_s`] on each component. With the measured position
    /// and altitude it gives a learner the wind along the flight.
    pub measured_wind_m_s: Vec<[f64; 2]>,
    /// Saturations and envelope exceedances, in order of their first sample.
    pub events: Vec<EnvelopeEvent>,
    /// Why the flight stopped early, if it did (`None`: all inputs flown).
    pub stopped: Option<Stop>,
}

impl Flight {
    /// Whether every input was flown.
    pub fn completed(&self) -> bool {
        self.stopped.is_none()
    }

    /// The events of one kind.
    pub fn events_of(&self, kind: EventKind) -> impl Iterator<Item = &EnvelopeEvent> {
        self.events.iter().filter(move |e| e.kind == kind)
    }

    /// The events of the limit named `limit`.
    pub fn events_named<'a>(
        &'a self,
        limit: &'a str,
    ) -> impl Iterator<Item = &'a EnvelopeEvent> + 'a {
        self.events.iter().filter(move |e| e.limit == limit)
    }
}

/// Collects events sample by sample and merges consecutive samples of the same limit.
#[derive(Debug, Default)]
pub(crate) struct EventLog {
    events: Vec<EnvelopeEvent>,
    /// For each (kind, limit) seen, the index of its latest event.
    latest: Vec<(EventKind, &'static str, usize)>,
}

impl EventLog {
    /// Records that `limit` was violated by `value > 0` at sample `k` (time `t_s`).
    pub(crate) fn record(
        &mut self,
        kind: EventKind,
        (limit, key): (&'static str, &'static str),
        k: usize,
        t_s: f64,
        value: f64,
    ) {
        let latest = self.latest.iter_mut().find(|(kd, name, _)| *kd == kind && *name == limit);
        if let Some((_, _, index)) = latest {
            let event = &mut self.events[*index];
            if event.last_k + 1 == k {
                event.last_k = k;
                if value > event.value {
                    event.value = value;
                    event.worst_k = k;
                }
                return;
            }
            *index = self.events.len();
        } else {
            self.latest.push((kind, limit, self.events.len()));
        }
        self.events.push(EnvelopeEvent {
            kind,
            limit,
            key,
            first_k: k,
            last_k: k,
            t_s,
            worst_k: k,
            value,
        });
    }

    /// The events, in order of their first sample.
    pub(crate) fn into_events(self) -> Vec<EnvelopeEvent> {
        self.events
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hard_limits::{ALTITUDE_CEILING, DIVE_MACH, PATH_ANGLE, STALL};

    #[test]
    fn envelope_stops_read_in_si_with_units() {
        let stop = |limit, value, bound| {
            let reason = StopReason::LeftEnvelope { limit, value, bound };
            Stop { k: 12, reason }.to_string()
        };
        let prefix = "flight stopped at sample 12: the next state left the envelope: ";
        let cases = [
            (stop(STALL, 51.23, 62.0), "CAS 51.2 m/s below V_stall 62.0 m/s"),
            (stop(DIVE_MACH, 0.8912, 0.89), "Mach 0.891 above M_D 0.890"),
            (
                stop(ALTITUDE_CEILING, 12_200.0, 12_131.04),
                "h 12200.0 m above the ceiling 12131.0 m",
            ),
            (
                stop(PATH_ANGLE, -0.55, -std::f64::consts::FRAC_PI_6),
                "gamma -0.5500 rad (-31.5 deg) beyond the bound -0.5236 rad (-30.0 deg)",
            ),
        ];
        for (got, want) in cases {
            assert_eq!(got, format!("{prefix}{want}"));
        }
        let initial =
            StopReason::InitialStateOutsideEnvelope { limit: STALL, value: 1.0, bound: 2.0 };
        assert_eq!(
            initial.to_string(),
            "the initial state is outside the envelope: CAS 1.0 m/s below V_stall 2.0 m/s"
        );
    }

    #[test]
    fn consecutive_samples_merge_and_gaps_split() {
        // Samples in time order, as the simulator records them.
        let mut log = EventLog::default();
        log.record(EventKind::Exceeded, ("a", "a"), 3, 3.0, 1.0);
        log.record(EventKind::Exceeded, ("a", "a"), 4, 4.0, 5.0);
        log.record(EventKind::Saturated, ("a", "a"), 4, 4.0, 9.0);
        log.record(EventKind::Exceeded, ("b", "b"), 4, 4.0, 1.0);
        log.record(EventKind::Exceeded, ("a", "a"), 5, 5.0, 2.0);
        log.record(EventKind::Exceeded, ("a", "a"), 8, 8.0, 0.5);
        let events = log.into_events();
        let summary: Vec<_> =
            events.iter().map(|e| (e.limit, e.first_k, e.last_k, e.worst_k, e.value)).collect();
        assert_eq!(
            summary,
            [("a", 3, 5, 4, 5.0), ("a", 4, 4, 4, 9.0), ("b", 4, 4, 4, 1.0), ("a", 8, 8, 8, 0.5)]
        );
        assert_eq!(events[0].samples(), 3);
        assert!(events[0].covers(5) && !events[0].covers(6));
        assert_eq!(events[1].kind, EventKind::Saturated);
    }
}
