//! The flight envelope of Eq. (22) for the vertical model of Eq. (23), written as linear
//! constraints on deviations from a reference and linearised along it.
//!
//! Each limit is a smooth function `g(x, u) <= 0` of one sample's state and input, in SI.
//! Along the reference `(x*(k), u*(k))` it becomes the row
//! `grad_x g . x~(k) + grad_u g . u~(k) <= -g(x*(k), u*(k))`, with the gradient exact by
//! forward-mode automatic differentiation (one pass per variable). Limits that involve the
//! input (thrust, lift coefficient, accelerations) apply at samples `k = 0..N` with the
//! state `x(k)` the input meets (`x~(0)` is the known initial deviation); limits on the
//! state alone apply to the predicted states `k = 1..=N`.
//!
//! Every limit comes from the nominal model the learner uses (its aircraft and parameters),
//! since that is the model of Eq. (15).

use crate::UpdateError;
use crate::constraints::{ConstraintSet, LinearConstraint, Var};
use ilc_atmosphere::num_dual::Dual64;
use ilc_atmosphere::units::KT_M_S;
use ilc_atmosphere::{Scalar, speed};
use ilc_bada::Configuration;
use ilc_dynamics::Dynamics;
use ilc_dynamics::vertical::{self, CL, GAMMA, H, M, NU, NX, THRUST, V, VerticalModel};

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
    /// Optional limit on each input's rate, per second (thrust N/s, `C_L` 1/s).
    pub input_rate_per_s: [Option<f64>; NU],
}

impl Default for EnvelopeSettings {
    /// Every limit of Eq. (22), the flight-path angle within -5 and +15 degrees (our choice:
    /// generous bounds for a transport climb; neither the paper nor BADA gives values), no
    /// input-rate limits.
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
            input_rate_per_s: [None; NU],
        }
    }
}

/// One limit of Eq. (22), `g(x, u) <= 0` on the vertical model's state and input (SI),
/// shared by the learner's constraints and the trajectory planner.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Limit {
    /// `T_idle(h, V) - T <= 0`.
    ThrustIdle,
    /// `T - f T_max,climb(h, V) <= 0`, with `f` the fraction of maximum climb thrust allowed.
    ThrustMaxClimb(f64),
    /// `-C_L <= 0`.
    LiftCoefficientMin,
    /// `C_L - C_L,max <= 0`.
    LiftCoefficientMax(f64),
    /// `gamma_min - gamma <= 0`, rad.
    GammaMin(f64),
    /// `gamma - gamma_max <= 0`, rad.
    GammaMax(f64),
    /// `CAS - V_MO <= 0`, m/s.
    MaxOperatingCas(f64),
    /// `Mach - M_MO <= 0`.
    MaxOperatingMach(f64),
    /// `V_min,CAS(m, h) - CAS <= 0`.
    MinSpeed,
    /// `h - h_max,act(m) <= 0`.
    MaxAltitude,
    /// `sign dV/dt - a_l <= 0` (sign +1 or -1), m/s^2.
    AccelLong(f64, f64),
    /// `sign V dgamma/dt - a_n <= 0` (sign +1 or -1), m/s^2.
    AccelNormal(f64, f64),
}

impl Limit {
    /// A short description, e.g. `"thrust <= max climb"`.
    pub fn name(self) -> &'static str {
        match self {
            Limit::ThrustIdle => "thrust >= idle",
            Limit::ThrustMaxClimb(_) => "thrust <= max climb",
            Limit::LiftCoefficientMin => "C_L >= 0",
            Limit::LiftCoefficientMax(_) => "C_L <= C_L,max",
            Limit::GammaMin(_) => "gamma >= gamma_min",
            Limit::GammaMax(_) => "gamma <= gamma_max",
            Limit::MaxOperatingCas(_) => "CAS <= V_MO",
            Limit::MaxOperatingMach(_) => "Mach <= M_MO",
            Limit::MinSpeed => "CAS >= C_v V_stall",
            Limit::MaxAltitude => "h <= h_max,act",
            Limit::AccelLong(sign, _) if sign > 0.0 => "dV/dt <= a_l",
            Limit::AccelLong(..) => "dV/dt >= -a_l",
            Limit::AccelNormal(sign, _) if sign > 0.0 => "V dgamma/dt <= a_n",
            Limit::AccelNormal(..) => "V dgamma/dt >= -a_n",
        }
    }

    /// Whether the limit involves the input (applied at `k = 0..N`) or only the state
    /// (applied at `k = 1..=N`).
    pub fn uses_input(self) -> bool {
        matches!(
            self,
            Limit::ThrustIdle
                | Limit::ThrustMaxClimb(_)
                | Limit::LiftCoefficientMin
                | Limit::LiftCoefficientMax(_)
                | Limit::AccelLong(..)
                | Limit::AccelNormal(..)
        )
    }

    /// A characteristic magnitude of `g` (its unit), to scale rows: thrust 10^5 N, speeds
    /// 100 m/s, Mach and `C_L` 1, angles 0.1 rad, altitude 1000 m, accelerations 1 m/s^2.
    pub fn scale(self) -> f64 {
        match self {
            Limit::ThrustIdle | Limit::ThrustMaxClimb(_) => 1e5,
            Limit::LiftCoefficientMin | Limit::LiftCoefficientMax(_) => 1.0,
            Limit::GammaMin(_) | Limit::GammaMax(_) => 0.1,
            Limit::MaxOperatingCas(_) | Limit::MinSpeed => 100.0,
            Limit::MaxOperatingMach(_) => 1.0,
            Limit::MaxAltitude => 1000.0,
            Limit::AccelLong(..) | Limit::AccelNormal(..) => 1.0,
        }
    }

    /// `g(x, u)`, SI; feasible when `<= 0`. `t_s` is the time the wind field is read at.
    pub fn value<S: Scalar>(self, model: &VerticalModel, x: &[S; NX], u: &[S; NU], t_s: f64) -> S {
        let ac = &model.aircraft;
        let dev = S::cst(model.params.isa_dev_k);
        let (v, h, m) = (x[V], x[H], x[M]);
        match self {
            Limit::ThrustIdle => ac.thrust_idle(h, v, dev) - u[THRUST],
            Limit::ThrustMaxClimb(fraction) => {
                u[THRUST] - ac.thrust_max_climb(h, v, dev) * fraction
            }
            Limit::LiftCoefficientMin => -u[CL],
            Limit::LiftCoefficientMax(cl_max) => u[CL] - cl_max,
            Limit::GammaMin(gamma_min) => -x[GAMMA] + gamma_min,
            Limit::GammaMax(gamma_max) => x[GAMMA] - gamma_max,
            Limit::MaxOperatingCas(v_mo) => speed::tas_to_cas(v, h, dev) - v_mo,
            Limit::MaxOperatingMach(m_mo) => speed::tas_to_mach(v, h, dev) - m_mo,
            Limit::MinSpeed => {
                ac.minimum_speed_cas(Configuration::Cruise, m, h, dev)
                    - speed::tas_to_cas(v, h, dev)
            }
            Limit::MaxAltitude => h - ac.maximum_altitude(m, dev),
            Limit::AccelLong(sign, limit) => {
                model.derivative(x, u, t_s)[vertical::V] * sign - limit
            }
            Limit::AccelNormal(sign, limit) => {
                v * model.derivative(x, u, t_s)[GAMMA] * sign - limit
            }
        }
    }

    /// `g` and its gradient at `(x, u)`.
    fn linearize(
        self,
        model: &VerticalModel,
        x: &[f64; NX],
        u: &[f64; NU],
        t_s: f64,
    ) -> (f64, [f64; NX], [f64; NU]) {
        let xc: [Dual64; NX] = std::array::from_fn(|i| Dual64::from(x[i]));
        let uc: [Dual64; NU] = std::array::from_fn(|i| Dual64::from(u[i]));
        let mut gx = [0.0; NX];
        let mut gu = [0.0; NU];
        let value = self.value(model, x, u, t_s);
        for (j, entry) in gx.iter_mut().enumerate() {
            let mut xd = xc;
            xd[j] = Dual64::new(x[j], 1.0);
            *entry = self.value(model, &xd, &uc, t_s).eps;
        }
        if self.uses_input() {
            for (j, entry) in gu.iter_mut().enumerate() {
                let mut ud = uc;
                ud[j] = Dual64::new(u[j], 1.0);
                *entry = self.value(model, &xc, &ud, t_s).eps;
            }
        }
        (value, gx, gu)
    }
}

/// The value of each active limit's `g` at one sample (for reports and tests): the name and
/// `g(x, u)` (feasible when `<= 0`), SI.
pub fn limit_values(
    model: &VerticalModel,
    settings: &EnvelopeSettings,
    x: &[f64; NX],
    u: &[f64; NU],
    t_s: f64,
) -> Vec<(&'static str, f64)> {
    limits(model, settings).into_iter().map(|l| (l.name(), l.value(model, x, u, t_s))).collect()
}

/// The limits `settings` asks for, with their values from the model's aircraft.
pub fn limits(model: &VerticalModel, settings: &EnvelopeSettings) -> Vec<Limit> {
    let ac = &model.aircraft;
    let mut limits = Vec::new();
    if settings.thrust {
        limits
            .extend([Limit::ThrustIdle, Limit::ThrustMaxClimb(settings.max_climb_thrust_fraction)]);
    }
    if settings.lift_coefficient {
        limits.extend([
            Limit::LiftCoefficientMin,
            Limit::LiftCoefficientMax(ac.lift_coefficient_max(Configuration::Cruise)),
        ]);
    }
    limits.extend(settings.gamma_min_rad.map(Limit::GammaMin));
    limits.extend(settings.gamma_max_rad.map(Limit::GammaMax));
    if settings.max_speed {
        limits.extend([
            Limit::MaxOperatingCas(ac.opf.envelope.v_mo * KT_M_S),
            Limit::MaxOperatingMach(ac.opf.envelope.m_mo),
        ]);
    }
    if settings.min_speed {
        limits.push(Limit::MinSpeed);
    }
    if settings.max_altitude {
        limits.push(Limit::MaxAltitude);
    }
    if settings.acceleration {
        let (a_l, a_n) = (ac.acc_long_max_m_s2(), ac.acc_norm_max_m_s2());
        limits.extend([
            Limit::AccelLong(1.0, a_l),
            Limit::AccelLong(-1.0, a_l),
            Limit::AccelNormal(1.0, a_n),
            Limit::AccelNormal(-1.0, a_n),
        ]);
    }
    limits
}

/// The rows of Eq. (22) along the reference `x*(0..=N)`, `u*(0..N)` sampled every `dt_s`,
/// for the nominal `model`.
pub fn envelope_constraints(
    model: &VerticalModel,
    dt_s: f64,
    states: &[[f64; NX]],
    inputs: &[[f64; NU]],
    settings: &EnvelopeSettings,
) -> Result<ConstraintSet, UpdateError> {
    let n = inputs.len();
    if states.len() != n + 1 {
        return Err(UpdateError::Dimension {
            what: "reference states".into(),
            expected: format!("{} (x*(0..=N) for {n} inputs)", n + 1),
            found: states.len().to_string(),
        });
    }
    let mut set = ConstraintSet::new(n, NX, NU);
    for limit in limits(model, settings) {
        let samples = if limit.uses_input() { 0..n } else { 1..n + 1 };
        for k in samples {
            let u = inputs[k.min(n - 1)];
            let (g, gx, gu) = limit.linearize(model, &states[k], &u, k as f64 * dt_s);
            if !(g.is_finite() && gx.iter().chain(&gu).all(|c| c.is_finite())) {
                return Err(UpdateError::Envelope {
                    name: limit.name(),
                    k,
                    why: format!(
                        "not finite at the reference (g = {g}, gradient {gx:?} {gu:?}); the \
                         reference leaves the model's domain"
                    ),
                });
            }
            let mut terms: Vec<(Var, f64)> = Vec::new();
            terms.extend(
                gx.iter()
                    .enumerate()
                    .filter(|(_, c)| **c != 0.0)
                    .map(|(i, &c)| (Var::State { k, i }, c)),
            );
            if limit.uses_input() {
                terms.extend(
                    gu.iter()
                        .enumerate()
                        .filter(|(_, c)| **c != 0.0)
                        .map(|(i, &c)| (Var::Input { k, i }, c)),
                );
            }
            set.push(LinearConstraint { name: limit.name(), k, terms, rhs: -g })?;
        }
    }
    if settings.input_rate_per_s.iter().any(Option::is_some) {
        let reference: Vec<Vec<f64>> = inputs.iter().map(|u| u.to_vec()).collect();
        set.input_rate_limits(&reference, dt_s, &settings.input_rate_per_s)?;
    }
    Ok(set)
}
