//! The vertical-plane point-mass model of paper Eq. (23), with wind.
//!
//! State layout `x = (V, gamma, x, h, m)`: true airspeed m/s, flight-path angle rad (air
//! relative), along-track distance m, altitude m (pressure altitude, taken as the height of
//! the model), mass kg. Input layout `u = (T, C_L)`: thrust N, lift coefficient.
//!
//! **Wind.** The aircraft holds its track, whose course `c(x)` is
//! [`ModelParameters::course`] (one course, or a route's legs stepping at the fixes; see
//! [`crate::Course`]). The wind at `(x, h)` resolved on it has an along-track component
//! `W_a` (tailwind positive) and a cross-track one `W_c` (towards the right positive). To
//! hold the track the aircraft crabs into the crosswind: its heading is `c + delta` with
//! `V cos(gamma) sin(delta) = -W_c`, so that the air vector plus the wind vector lies along
//! the track, and the equations for the air-relative velocity are
//!
//! ```text
//! V'     = (T - D) / m - g0 sin(gamma) - W' cos(gamma)
//! gamma' = (L - m g0 cos(gamma)) / (m V) + W' sin(gamma) / V
//! x'     = sqrt((V cos gamma)^2 - W_c^2) + W_a
//! h'     = V sin(gamma)
//! m'     = -eta(V) T
//! ```
//!
//! where `W' = (dW_a/dh cos(delta) + dW_c/dh sin(delta)) h'` is the change of the wind along
//! the heading that the aircraft meets by climbing through the gradient (the wind field is
//! steady and has no along-track variation; at a fix the course steps, the wind vector does
//! not, so the airspeed is continuous there). These are the 3-DOF equations of Eq. (21) (see
//! [`crate::three_dof`]) at the crab heading, wings level: the wind gradient's component
//! across the heading, which would turn the aircraft off its heading, is taken as held by
//! the crew, whose small bank does not change the vertical balance to first order. Without
//! crosswind (`delta = 0`) `W'` is the along-track gradient `dW_a/dh h'` and `x'` is
//! `V cos(gamma) + W_a`. With calm wind these are exactly Eq. (23), computed as before the
//! crab angle was modelled, bit for bit.
//!
//! A crosswind stronger than the horizontal airspeed, `|W_c| >= V cos(gamma)`, leaves no
//! heading that holds the track: the square root is NaN there (the model's domain ends), so
//! a simulated flight stops at a non-finite state and a linearisation reports a non-finite
//! Jacobian. At the model's speeds (over 100 m/s) it would take a crosswind of hurricane
//! strength.

use crate::model::Dynamics;
use crate::params::ModelParameters;
use ilc_atmosphere::Scalar;
use ilc_atmosphere::isa::{self, G0_M_S2};
use ilc_atmosphere::wind::{WindField, WindModel, WindQuery};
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

/// The forces at along-track distance `along_m` (where the temperature is read) and
/// altitude `alt_m`.
pub(crate) fn forces<S: Scalar>(
    aircraft: &Aircraft,
    params: &ModelParameters,
    tas_m_s: S,
    along_m: S,
    alt_m: S,
    thrust_cmd_n: S,
    cl: S,
) -> Forces<S> {
    let rho = isa::density(alt_m, params.isa_dev_at(along_m, alt_m));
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

    /// [`Dynamics::derivative`] at a time `t_s` of the scalar type: for the planner, whose
    /// time is a state, so that a wind that changes in time has its exact derivative in time
    /// too (the trait's time is a plain number).
    pub fn derivative_at<S: Scalar>(&self, x: &[S; NX], u: &[S; NU], t_s: S) -> [S; NX] {
        let (v, gamma, h, m) = (x[V], x[GAMMA], x[H], x[M]);
        let f = forces(&self.aircraft, &self.params, v, x[X], h, u[THRUST], u[CL]);
        // A step in course at each fix: the branch is taken on the real part of x.
        let query = WindQuery {
            alt_m: h,
            along_track_m: x[X],
            time_s: t_s,
            course_rad: self.params.course.at(x[X].value()),
        };
        let wind = self.params.wind.wind(&query);
        let (sin_g, cos_g) = (gamma.sin(), gamma.cos());
        let h_dot = v * sin_g;
        let horizontal = v * cos_g;
        // The air vector's along-track part and the wind change along the heading.
        let (air_along, w_dot) = if matches!(self.params.wind, WindModel::Calm(_)) {
            // Calm: no crab; the expressions of the model without crosswind, bit for bit.
            (horizontal, wind.d_along_d_alt_per_s * h_dot)
        } else {
            // V cos(gamma) cos(delta); cos(delta) and sin(delta) are it and -W_c over
            // V cos(gamma).
            let air_along = (horizontal * horizontal - wind.cross_m_s * wind.cross_m_s).sqrt();
            let along_heading = (wind.d_along_d_alt_per_s * air_along
                - wind.d_cross_d_alt_per_s * wind.cross_m_s)
                / horizontal;
            (air_along, along_heading * h_dot)
        };
        let mut dx = [S::cst(0.0); NX];
        dx[V] = (f.thrust_n - f.drag_n) / m - sin_g * G0_M_S2 - w_dot * cos_g;
        dx[GAMMA] = (f.lift_n - m * cos_g * G0_M_S2) / (m * v) + w_dot * sin_g / v;
        dx[X] = air_along + wind.along_m_s;
        dx[H] = h_dot;
        dx[M] = -f.fuel_flow_kg_s;
        dx
    }
}

impl Dynamics<NX, NU> for VerticalModel {
    const STATE_NAMES: [&'static str; NX] = ["V m/s", "gamma rad", "x m", "h m", "m kg"];
    const INPUT_NAMES: [&'static str; NU] = ["T N", "C_L"];

    /// Eq. (23) with wind, the crosswind held by the crab angle (see the module doc).
    fn derivative<S: Scalar>(&self, x: &[S; NX], u: &[S; NU], t_s: f64) -> [S; NX] {
        self.derivative_at(x, u, S::cst(t_s))
    }
}
