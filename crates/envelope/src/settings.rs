//! `EnvelopeSettings`: which limits of Eq. (22) to impose, and the values BADA does not give.

use ilc_dynamics::VerticalModel;
use ilc_dynamics::vertical::{CL, H, NU, NX, THRUST, V, X};

/// The default thrust rate, per second, as a fraction of the maximum climb thrust at the
/// climb's start. An engine certified to 14 CFR 33.73(b) (EASA CS-E 745) reaches 95 % of its
/// rated take-off thrust within 5 s of flight idle: 80 % or more of it in 5 s, 16 % per
/// second, at the slowest part of its spool-up. Maximum climb thrust is below rated take-off
/// thrust, so 16 % of it per second is slower still: a rate every certified engine gives.
/// Spool-down is bounded by the same rate: certification asks no deceleration time, and a
/// turbofan's fuel control takes it down at least as fast. For the open A320 at the default
/// gate (1000 m, ISA) this is 23 kN/s for the two engines, against 38 kN/s from the
/// CFM56-5B4's rated 117.9 kN each.
pub const THRUST_RATE_PER_S: f64 = 0.16;

/// The default rate of the lift coefficient, 1/s: a pitch rate of 3 degrees per second (the
/// rotation rate of a transport's take-off, more than a climb's autopilot commands) times
/// the lift slope, which DATCOM's formula `2 pi A / (2 + sqrt(4 + A^2 beta^2 (1 + tan^2
/// Lambda / beta^2) / kappa^2))` gives as 4.8 per radian for the A320's wing (aspect ratio
/// 10.5 from its 35.8 m span and 122.6 m^2, half-chord sweep 22 degrees, `kappa` 0.95) at
/// Mach 0.3, and 6.3 at Mach 0.78: the lower value, so that no `C_L` change is faster than
/// the pitch rate allows.
pub const LIFT_COEFFICIENT_RATE_PER_S: f64 = 0.25;

/// Which limits of Eq. (22) to impose, and the ones the aircraft data do not give.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvelopeSettings {
    /// Idle thrust `<= T <=` maximum climb thrust (BADA, at the sample's state).
    pub thrust: bool,
    /// The fraction of maximum climb thrust the upper thrust limit allows (1 by default). A
    /// planner may keep a margin below 1, so that the learner, allowed the full thrust, has
    /// authority left to make up for an aircraft that climbs worse than the nominal one.
    pub max_climb_thrust_fraction: f64,
    /// `0 <= C_L <= C_L,max` of the clean configuration
    /// ([`ilc_bada::Aircraft::lift_coefficient_max`]).
    pub lift_coefficient: bool,
    /// Lower bound on the flight-path angle, rad (`None`: none).
    pub gamma_min_rad: Option<f64>,
    /// Upper bound on the flight-path angle, rad (`None`: none).
    pub gamma_max_rad: Option<f64>,
    /// `CAS <= V_MO` and `Mach <= M_MO`.
    pub max_speed: bool,
    /// `CAS >= C_v_min V_stall` (and the buffet limit at or above 15 000 ft), clean.
    pub min_speed: bool,
    /// `h <= h_max,act(m)`.
    pub max_altitude: bool,
    /// `|dV/dt| <= a_l` and `|V dgamma/dt| <= a_n` (BADA's civil limits).
    pub acceleration: bool,
    /// The limit on the thrust's rate, `|dT/dt| <=` this fraction of the maximum climb thrust
    /// at the climb's start per second (`None`: none).
    pub thrust_rate_per_s: Option<f64>,
    /// The limit on the lift coefficient's rate, `|dC_L/dt| <=` this, 1/s (`None`: none).
    pub lift_coefficient_rate_per_s: Option<f64>,
}

impl Default for EnvelopeSettings {
    /// Every limit of Eq. (22), the flight-path angle within -5 and +15 degrees (our choice:
    /// generous bounds for a transport climb; neither the paper nor BADA gives values), and
    /// the input rates [`THRUST_RATE_PER_S`] and [`LIFT_COEFFICIENT_RATE_PER_S`].
    fn default() -> Self {
        Self {
            thrust: true,
            max_climb_thrust_fraction: 1.0,
            lift_coefficient: true,
            gamma_min_rad: Some(-5f64.to_radians()),
            gamma_max_rad: Some(15f64.to_radians()),
            max_speed: true,
            min_speed: true,
            max_altitude: true,
            acceleration: true,
            thrust_rate_per_s: Some(THRUST_RATE_PER_S),
            lift_coefficient_rate_per_s: Some(LIFT_COEFFICIENT_RATE_PER_S),
        }
    }
}

impl EnvelopeSettings {
    /// The input-rate limits in SI (thrust N/s, `C_L` 1/s) for `model`'s climb that starts
    /// at `start`: the thrust's fraction times the maximum climb thrust there, in the
    /// model's air. The planner and the learner take them from the same start (the plan's
    /// and its reference's first state), so a reference within the planner's limits is within
    /// the learner's.
    pub fn input_rates(&self, model: &VerticalModel, start: &[f64; NX]) -> [Option<f64>; NU] {
        let mut rates = [None; NU];
        rates[THRUST] = self.thrust_rate_per_s.map(|fraction| {
            let dev = model.params.isa_dev_at(start[X], start[H]);
            fraction * model.aircraft.thrust_max_climb(start[H], start[V], dev)
        });
        rates[CL] = self.lift_coefficient_rate_per_s;
        rates
    }
}
