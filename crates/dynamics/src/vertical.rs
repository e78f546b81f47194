//! The vertical-plane point-mass model of paper Eq. (23), with wind.
//!
//! State layout `x = (V, gamma, x, h, m)`: true airspeed m/s, flight-path angle rad (air
//! relative), along-track distance m, altitude m (pressure altitude, taken as the height of
//! the model), mass kg. Input layout `u = (T, C_L)`: thrust N, lift coefficient.
//!
//! With an along-track wind `W(h)` (tailwind positive), the equations for the air-relative
//! velocity are
//!
//! ```text
//! V'     = (T - D) / m - g0 sin(gamma) - W' cos(gamma)
//! gamma' = (L - m g0 cos(gamma)) / (m V) + W' sin(gamma) / V
//! x'     = V cos(gamma) + W
//! h'     = V sin(gamma)
//! m'     = -eta(V) T
//! ```
//!
//! where `W' = dW/dh h'` is the wind change the aircraft meets by climbing through the
//! gradient (the wind field is steady; its along-track and time variations are not modelled).
//! With calm wind these are exactly Eq. (23).

use crate::model::Dynamics;
use crate::params::ModelParameters;
use ilc_atmosphere::Scalar;
use ilc_atmosphere::isa::{self, G0_M_S2};
use ilc_atmosphere::wind::{WindField, WindQuery};
use ilc_bada::{Aircraft, Configuration};

/// Index of the true airspeed V, m/s.
pub const V: usize = 0;
/// Index of the flight-path angle gamma, rad.
pub const GAMMA: usize = 1;
/// Index of the along-track distance x, m.
pub const X: usize = 2;
/// Index of the altitude h, m.
pub const H: usize = 3;
/// Index of the mass m, kg.
pub const M: usize = 4;
/// Number of states.
pub const NX: usize = 5;
/// Index of the thrust T, N.
pub const THRUST: usize = 0;
/// Index of the lift coefficient C_L.
pub const CL: usize = 1;
/// Number of inputs.
pub const NU: usize = 2;

/// The vertical-plane model of one aircraft under one set of parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct VerticalModel {
    /// The aircraft's performance model.
    pub aircraft: Aircraft,
    /// The perturbable parameters.
    pub params: ModelParameters,
}

/// Lift, drag, thrust produced and fuel flow at a state and input (clean configuration).
pub(crate) struct Forces<S> {
    pub lift_n: S,
    pub drag_n: S,
    pub thrust_n: S,
    pub fuel_flow_kg_s: S,
}

pub(crate) fn forces<S: Scalar>(
    aircraft: &Aircraft,
    params: &ModelParameters,
    tas_m_s: S,
    alt_m: S,
    thrust_cmd_n: S,
    cl: S,
) -> Forces<S> {
    let rho = isa::density(alt_m, S::cst(params.isa_dev_k));
    let cd = aircraft.drag_coefficient(cl, Configuration::Cruise, false) * params.drag_factor;
    let thrust_n = thrust_cmd_n * params.thrust_factor;
    Forces {
        lift_n: aircraft.aero_force(cl, rho, tas_m_s),
        drag_n: aircraft.aero_force(cd, rho, tas_m_s),
        thrust_n,
        fuel_flow_kg_s: aircraft.fuel_flow_nominal(thrust_n, tas_m_s) * params.fuel_flow_factor,
    }
}

impl VerticalModel {
    /// A model of `aircraft` under `params`.
    pub fn new(aircraft: Aircraft, params: ModelParameters) -> Self {
        Self { aircraft, params }
    }
}

impl Dynamics<NX, NU> for VerticalModel {
    const STATE_NAMES: [&'static str; NX] = ["V m/s", "gamma rad", "x m", "h m", "m kg"];
    const INPUT_NAMES: [&'static str; NU] = ["T N", "C_L"];

    /// Eq. (23) with wind.
    fn derivative<S: Scalar>(&self, x: &[S; NX], u: &[S; NU], t_s: f64) -> [S; NX] {
        let (v, gamma, h, m) = (x[V], x[GAMMA], x[H], x[M]);
        let f = forces(&self.aircraft, &self.params, v, h, u[THRUST], u[CL]);
        let query = WindQuery {
            alt_m: h,
            along_track_m: x[X],
            time_s: S::cst(t_s),
            course_rad: self.params.course_rad,
        };
        let wind = self.params.wind.wind(&query);
        let (sin_g, cos_g) = (gamma.sin(), gamma.cos());
        let h_dot = v * sin_g;
        let w_dot = wind.d_along_d_alt_per_s * h_dot;
        let mut dx = [S::cst(0.0); NX];
        dx[V] = (f.thrust_n - f.drag_n) / m - sin_g * G0_M_S2 - w_dot * cos_g;
        dx[GAMMA] = (f.lift_n - m * cos_g * G0_M_S2) / (m * v) + w_dot * sin_g / v;
        dx[X] = v * cos_g + wind.along_m_s;
        dx[H] = h_dot;
        dx[M] = -f.fuel_flow_kg_s;
        dx
    }
}
