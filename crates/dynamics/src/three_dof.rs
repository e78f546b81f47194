//! The 3-DOF point-mass model of paper Eq. (21), with wind.
//!
//! State layout `x = (V, chi, gamma, x_e, y_e, h_e, m)`: true airspeed m/s, heading rad
//! (clockwise from the x_e axis, which points north), flight-path angle rad, north and east
//! position m, altitude m, mass kg. Input layout `u = (T, mu, C_L)`: thrust N, bank angle rad,
//! lift coefficient.
//!
//! With a horizontal wind `w = (w_x, w_y)(h)` (north, east), the air-relative equations are
//! those of Eq. (21) with the inertial correction `-m w'` projected on the wind axes:
//!
//! ```text
//! V'     = (T - D) / m - g0 sin(gamma) - (w_x' cos chi + w_y' sin chi) cos gamma
//! chi'   = (L sin mu / m + w_x' sin chi - w_y' cos chi) / (V cos gamma)
//! gamma' = (L cos mu - m g0 cos gamma) / (m V) + (w_x' cos chi + w_y' sin chi) sin gamma / V
//! x_e'   = V cos gamma cos chi + w_x
//! y_e'   = V cos gamma sin chi + w_y
//! h_e'   = V sin gamma
//! m'     = -eta(V) T
//! ```
//!
//! with `w' = dw/dh h_e'`. Calm wind gives Eq. (21) exactly.

use crate::model::Dynamics;
use crate::params::ModelParameters;
use crate::vertical::forces;
use ilc_atmosphere::Scalar;
use ilc_atmosphere::isa::G0_M_S2;
use ilc_atmosphere::wind::{WindField, WindQuery};
use ilc_bada::Aircraft;

/// Index of the true airspeed V, m/s.
pub const V: usize = 0;
/// Index of the heading chi, rad.
pub const CHI: usize = 1;
/// Index of the flight-path angle gamma, rad.
pub const GAMMA: usize = 2;
/// Index of the north position x_e, m.
pub const XE: usize = 3;
/// Index of the east position y_e, m.
pub const YE: usize = 4;
/// Index of the altitude h_e, m.
pub const HE: usize = 5;
/// Index of the mass m, kg.
pub const M: usize = 6;
/// Number of states.
pub const NX: usize = 7;
/// Index of the thrust T, N.
pub const THRUST: usize = 0;
/// Index of the bank angle mu, rad.
pub const MU: usize = 1;
/// Index of the lift coefficient C_L.
pub const CL: usize = 2;
/// Number of inputs.
pub const NU: usize = 3;

/// The 3-DOF model of one aircraft under one set of parameters (`params.course` unused: the
/// heading is a state).
#[derive(Clone, Debug, PartialEq)]
pub struct ThreeDofModel {
    /// The aircraft's performance model.
    pub aircraft: Aircraft,
    /// The perturbable parameters.
    pub params: ModelParameters,
}

impl ThreeDofModel {
    /// A model of `aircraft` under `params`.
    pub fn new(aircraft: Aircraft, params: ModelParameters) -> Self {
        Self { aircraft, params }
    }
}

impl Dynamics<NX, NU> for ThreeDofModel {
    const STATE_NAMES: [&'static str; NX] =
        ["V m/s", "chi rad", "gamma rad", "x_e m", "y_e m", "h_e m", "m kg"];
    const INPUT_NAMES: [&'static str; NU] = ["T N", "mu rad", "C_L"];

    /// Eq. (21) with wind.
    fn derivative<S: Scalar>(&self, x: &[S; NX], u: &[S; NU], t_s: f64) -> [S; NX] {
        let (v, chi, gamma, h, m) = (x[V], x[CHI], x[GAMMA], x[HE], x[M]);
        // Along a northbound course the along-track distance is x_e.
        let f = forces(&self.aircraft, &self.params, v, x[XE], h, u[THRUST], u[CL]);
        // Along a northbound course the along-track wind is the north component and the
        // cross-track wind (positive to the right) the east component.
        let query =
            WindQuery { alt_m: h, along_track_m: x[XE], time_s: S::cst(t_s), course_rad: 0.0 };
        let wind = self.params.wind.wind(&query);
        let (sin_g, cos_g) = (gamma.sin(), gamma.cos());
        let (sin_c, cos_c) = (chi.sin(), chi.cos());
        let (sin_mu, cos_mu) = (u[MU].sin(), u[MU].cos());
        let h_dot = v * sin_g;
        let wx_dot = wind.d_along_d_alt_per_s * h_dot;
        let wy_dot = wind.d_cross_d_alt_per_s * h_dot;
        let w_along_heading = wx_dot * cos_c + wy_dot * sin_c;
        let mut dx = [S::cst(0.0); NX];
        dx[V] = (f.thrust_n - f.drag_n) / m - sin_g * G0_M_S2 - w_along_heading * cos_g;
        dx[CHI] = (f.lift_n * sin_mu / m + wx_dot * sin_c - wy_dot * cos_c) / (v * cos_g);
        dx[GAMMA] =
            (f.lift_n * cos_mu - m * cos_g * G0_M_S2) / (m * v) + w_along_heading * sin_g / v;
        dx[XE] = v * cos_g * cos_c + wind.along_m_s;
        dx[YE] = v * cos_g * sin_c + wind.cross_m_s;
        dx[HE] = h_dot;
        dx[M] = -f.fuel_flow_kg_s;
        dx
    }
}
