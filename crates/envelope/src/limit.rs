//! `Limit`: one limit `g(x, u) <= 0` of Eq. (22), its value and gradient; `limits` and
//! `limit_values`, the limits a settings value asks for.

use crate::EnvelopeSettings;
use ilc_atmosphere::num_dual::Dual64;
use ilc_atmosphere::units::KT_M_S;
use ilc_atmosphere::{Scalar, speed};
use ilc_bada::Configuration;
use ilc_dynamics::vertical::{self, CL, GAMMA, H, M, NU, NX, THRUST, V, VerticalModel, X};

/// One limit of Eq. (22), `g(x, u) <= 0` on the vertical model's state and input (SI),
/// shared by the learner's constraints, the trajectory planner and the simulator's reports.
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

/// Every [`Limit::key`], in the order of Eq. (22)'s limits: the columns of per-limit counts.
pub const KEYS: [&str; 14] = [
    "thrust_idle",
    "thrust_max",
    "C_L_min",
    "C_L_max",
    "gamma_min",
    "gamma_max",
    "V_MO",
    "M_MO",
    "V_min",
    "h_max",
    "a_l_accel",
    "a_l_decel",
    "a_n_up",
    "a_n_down",
];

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

    /// The limit's key in the outputs, after the symbols of Eq. (22): `thrust_idle`,
    /// `thrust_max`, `C_L_min`, `C_L_max`, `gamma_min`, `gamma_max`, `V_MO`, `M_MO`,
    /// `V_min`, `h_max`, `a_l_accel`, `a_l_decel`, `a_n_up`, `a_n_down` (all in [`KEYS`]).
    pub fn key(self) -> &'static str {
        match self {
            Limit::ThrustIdle => "thrust_idle",
            Limit::ThrustMaxClimb(_) => "thrust_max",
            Limit::LiftCoefficientMin => "C_L_min",
            Limit::LiftCoefficientMax(_) => "C_L_max",
            Limit::GammaMin(_) => "gamma_min",
            Limit::GammaMax(_) => "gamma_max",
            Limit::MaxOperatingCas(_) => "V_MO",
            Limit::MaxOperatingMach(_) => "M_MO",
            Limit::MinSpeed => "V_min",
            Limit::MaxAltitude => "h_max",
            Limit::AccelLong(sign, _) if sign > 0.0 => "a_l_accel",
            Limit::AccelLong(..) => "a_l_decel",
            Limit::AccelNormal(sign, _) if sign > 0.0 => "a_n_up",
            Limit::AccelNormal(..) => "a_n_down",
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
        self.value_at(model, x, u, S::cst(t_s))
    }

    /// [`Limit::value`] at a time of the scalar type (the planner's time is a state; the
    /// accelerations read a wind that may change in time).
    pub fn value_at<S: Scalar>(self, model: &VerticalModel, x: &[S; NX], u: &[S; NU], t_s: S) -> S {
        self.value_in_air(model, x, u, t_s, model.params.isa_dev_at(x[X], x[H]))
    }

    /// [`Limit::value_at`] in air whose temperature deviation from ISA is `isa_dev_k` rather
    /// than the model's own there: the speeds, thrusts and ceiling of the limit read it. The
    /// accelerations are the model's dynamics and read the model's temperature.
    pub fn value_in_air<S: Scalar>(
        self,
        model: &VerticalModel,
        x: &[S; NX],
        u: &[S; NU],
        t_s: S,
        isa_dev_k: S,
    ) -> S {
        let ac = &model.aircraft;
        let dev = isa_dev_k;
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
                model.derivative_at(x, u, t_s)[vertical::V] * sign - limit
            }
            Limit::AccelNormal(sign, limit) => {
                v * model.derivative_at(x, u, t_s)[GAMMA] * sign - limit
            }
        }
    }

    /// `g` and its gradient `(g, grad_x g, grad_u g)` at `(x, u)`, exact by forward-mode
    /// automatic differentiation (one pass per variable); the input gradient is zero for a
    /// limit on the state alone. This is the linearisation of Eq. (22) along a reference.
    pub fn linearize(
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

/// Eq. (22) at one sample: the value of each limit `settings` asks for (for reports and
/// tests), as the name and `g(x, u)` (feasible when `<= 0`), SI.
pub fn limit_values(
    model: &VerticalModel,
    settings: &EnvelopeSettings,
    x: &[f64; NX],
    u: &[f64; NU],
    t_s: f64,
) -> Vec<(&'static str, f64)> {
    limits(model, settings).into_iter().map(|l| (l.name(), l.value(model, x, u, t_s))).collect()
}

/// The limits of Eq. (22) that `settings` asks for, with their values from the model's
/// aircraft (`C_L,max`, `V_MO`, `M_MO`, `a_l`, `a_n`), in a fixed order.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_limit_has_its_own_key_and_keys_lists_them_all() {
        let all = [
            Limit::ThrustIdle,
            Limit::ThrustMaxClimb(1.0),
            Limit::LiftCoefficientMin,
            Limit::LiftCoefficientMax(1.5),
            Limit::GammaMin(-0.1),
            Limit::GammaMax(0.2),
            Limit::MaxOperatingCas(180.0),
            Limit::MaxOperatingMach(0.82),
            Limit::MinSpeed,
            Limit::MaxAltitude,
            Limit::AccelLong(1.0, 0.6),
            Limit::AccelLong(-1.0, 0.6),
            Limit::AccelNormal(1.0, 1.5),
            Limit::AccelNormal(-1.0, 1.5),
        ];
        let keys: Vec<&str> = all.iter().map(|l| l.key()).collect();
        assert_eq!(keys, KEYS);
    }
}
