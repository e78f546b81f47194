//! The true aircraft of one flight as a [`Dynamics`] model: the true vertical model of
//! Eq. (23) under the flight's wind scale, with the effects BADA lacks (thrust lapse with
//! Mach, compressibility drag rise), plus the gust held over the current sample.

use crate::settings::TruthEffects;
use ilc_atmosphere::{Scalar, isa};
use ilc_dynamics::Dynamics;
use ilc_dynamics::vertical::{GAMMA, H, M, NU, NX, THRUST, V, VerticalModel, X};

/// The true aircraft of one flight: `f(x, u) + (a_g, q_g, 0, 0, 0)`, where `f` is the true
/// [`VerticalModel`] (Eq. (23) with wind) with the flight's wind scaled by `s = 1 + eps`,
/// and `a_g` (m/s^2, on `dV/dt`) and `q_g` (rad/s, on `dgamma/dt`) are the gust, constant
/// over a sample.
///
/// **Wind scaling.** The flight's wind is the scenario's wind field with every wind vector
/// multiplied by `s` ([`ilc_atmosphere::wind::WindModel::scaled`]), on the scenario's course. It is scaled at the
/// field because the model is not linear in the wind: the crab angle that holds the track
/// against the crosswind `W_c` gives the ground speed `sqrt((V cos gamma)^2 - W_c^2) + W_a`.
/// With `s = 1` (or calm wind) the model is the true model itself, so such a flight
/// integrates exactly the true model.
///
/// **Effects.** [`FlightModel::with_effects`] adds the thrust lapse with Mach and the
/// compressibility drag rise of [`TruthEffects`], both functions of the state's true Mach
/// number `M = V / a(h, dT)` (at the flight's temperature deviation), so they are evaluated
/// at every RK4 stage: the lapse scales the thrust input before Eq. (23), `T_e (1 - k_M M)`,
/// and the drag rise subtracts `dC_D q S / m` from `dV/dt`. The spool lag is not here: it
/// acts between samples, in the simulator. Without effects nothing of this is evaluated.
///
/// A non-finite state or input gives a NaN derivative without evaluating the model: the
/// tabulated wind's interpolation assumes a finite altitude, and the simulator stops the
/// flight at the first non-finite state anyway.
#[derive(Clone, Debug)]
pub struct FlightModel {
    /// The true model under the flight's (scaled) wind.
    truth: VerticalModel,
    wind_scale: f64,
    gust: [f64; 2],
    /// `k_M` of the thrust lapse; 0 is none.
    thrust_mach_lapse: f64,
    /// `(M_crit, K)` of the drag rise, if any.
    drag_rise: Option<(f64, f64)>,
}

impl FlightModel {
    /// The true model `truth` with its wind scaled by `wind_scale` and no gust yet.
    pub fn new(mut truth: VerticalModel, wind_scale: f64) -> Self {
        if wind_scale != 1.0 {
            truth.params.wind = truth.params.wind.scaled(wind_scale);
        }
        Self { truth, wind_scale, gust: [0.0; 2], thrust_mach_lapse: 0.0, drag_rise: None }
    }

    /// The same model with the thrust lapse and the drag rise of `effects` (its spool lag is
    /// the simulator's).
    pub fn with_effects(mut self, effects: &TruthEffects) -> Self {
        self.thrust_mach_lapse = effects.thrust_mach_lapse;
        self.drag_rise = effects.drag_rise_mach.map(|mach| (mach, effects.drag_rise_factor));
        self
    }

    /// The true vertical model under the flight's wind (the scenario's, scaled).
    pub fn truth(&self) -> &VerticalModel {
        &self.truth
    }

    /// The factor on the scenario's wind.
    pub fn wind_scale(&self) -> f64 {
        self.wind_scale
    }

    /// The gust `[a_g m/s^2, q_g rad/s]` held over the current sample.
    pub fn gust(&self) -> [f64; 2] {
        self.gust
    }

    /// Sets the gust for the next sample: along-path acceleration `accel_m_s2` (on `dV/dt`)
    /// and turn rate `turn_rad_s` (on `dgamma/dt`).
    pub fn set_gust(&mut self, accel_m_s2: f64, turn_rad_s: f64) {
        self.gust = [accel_m_s2, turn_rad_s];
    }

    /// `f(x, u)` without the gust: the flight's deterministic dynamics.
    pub fn derivative_without_gust<S: Scalar>(
        &self,
        x: &[S; NX],
        u: &[S; NU],
        t_s: f64,
    ) -> [S; NX] {
        if !x.iter().chain(u).all(|v| v.value().is_finite()) {
            return [S::cst(f64::NAN); NX];
        }
        if self.thrust_mach_lapse == 0.0 && self.drag_rise.is_none() {
            return self.plain_derivative(x, u, t_s);
        }
        let isa_dev_k = self.truth.params.isa_dev_at(x[X], x[H]);
        let mach = x[V] / isa::sound_speed(x[H], isa_dev_k);
        let mut delivered = *u;
        delivered[THRUST] = u[THRUST] * (S::cst(1.0) - mach * self.thrust_mach_lapse);
        let mut dx = self.plain_derivative(x, &delivered, t_s);
        if let Some((mach_crit, factor)) = self.drag_rise
            && mach.value() > mach_crit
        {
            let excess = mach - mach_crit;
            let added_cd = excess * excess * excess * excess * factor;
            let rho = isa::density(x[H], isa_dev_k);
            dx[V] -= self.truth.aircraft.aero_force(added_cd, rho, x[V]) / x[M];
        }
        dx
    }

    /// Eq. (23) under the flight's wind at `(x, u)`, without effects or gust.
    fn plain_derivative<S: Scalar>(&self, x: &[S; NX], u: &[S; NU], t_s: f64) -> [S; NX] {
        self.truth.derivative(x, u, t_s)
    }
}

impl Dynamics<NX, NU> for FlightModel {
    const STATE_NAMES: [&'static str; NX] = VerticalModel::STATE_NAMES;
    const INPUT_NAMES: [&'static str; NU] = VerticalModel::INPUT_NAMES;

    /// Eq. (23) with the flight's wind, plus the gust on `dV/dt` and `dgamma/dt`.
    fn derivative<S: Scalar>(&self, x: &[S; NX], u: &[S; NU], t_s: f64) -> [S; NX] {
        let mut dx = self.derivative_without_gust(x, u, t_s);
        dx[V] += self.gust[0];
        dx[GAMMA] += self.gust[1];
        dx
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use ilc_atmosphere::wind::{
        BoundaryLayerLaw, BoundaryLayerWind, ProfileRow, WindModel, WindProfile,
    };
    use ilc_dynamics::vertical::{H, M, X};
    use ilc_dynamics::{Course, ModelParameters};

    fn boundary_layer(speed_m_s: f64) -> WindModel {
        boundary_layer_from(speed_m_s, 2.0)
    }

    fn boundary_layer_from(speed_m_s: f64, from_direction_rad: f64) -> WindModel {
        let law = BoundaryLayerLaw::PowerLaw { exponent: 1.0 / 7.0 };
        let wind = BoundaryLayerWind::new(law, speed_m_s, 10.0, 600.0, 4000.0, from_direction_rad);
        WindModel::BoundaryLayer(wind.expect("valid wind"))
    }

    fn model(wind: WindModel) -> VerticalModel {
        let params =
            ModelParameters { wind, course: Course::Fixed(5.5), ..ModelParameters::nominal() };
        VerticalModel::new(ilc_bada::bundled::open_a320().expect("bundled aircraft"), params)
    }

    #[test]
    fn scaled_wind_equals_a_wind_field_of_scaled_speed() {
        let x = [150.0, 0.06, 3000.0, 1200.0, 65_000.0];
        let u = [110_000.0, 0.55];
        // A negative scale (the noise floor flies the variation eps alone) reverses the
        // wind: the same speed from the opposite direction.
        let opposite = 2.0 + std::f64::consts::PI;
        for (scale, direct) in [
            (0.7, boundary_layer(7.0)),
            (1.3, boundary_layer(13.0)),
            (-0.2, boundary_layer_from(2.0, opposite)),
        ] {
            let flight = FlightModel::new(model(boundary_layer(10.0)), scale);
            let got = flight.derivative(&x, &u, 0.0);
            let want = model(direct).derivative(&x, &u, 0.0);
            // The same formulas with the speed scaled before or after the power law (and
            // the direction's sine and cosine of pi apart): a few ulps of each term, and
            // x' is about 150 m/s; 1e-12 relative is ample.
            for i in [V, GAMMA, X, H, M] {
                assert_relative_eq!(got[i], want[i], max_relative = 1e-12, epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn unit_scale_and_no_gust_is_exactly_the_true_model() {
        let truth = model(boundary_layer(10.0));
        let flight = FlightModel::new(truth.clone(), 1.0);
        let x = [150.0, 0.06, 3000.0, 1200.0, 65_000.0];
        let u = [110_000.0, 0.55];
        assert_eq!(flight.derivative(&x, &u, 0.0), truth.derivative(&x, &u, 0.0));
    }

    #[test]
    fn gust_adds_to_speed_and_path_angle_rates() {
        let truth = model(boundary_layer(10.0));
        let mut flight = FlightModel::new(truth.clone(), 1.0);
        flight.set_gust(0.3, -0.002);
        let x = [150.0, 0.06, 3000.0, 1200.0, 65_000.0];
        let u = [110_000.0, 0.55];
        let (got, base) = (flight.derivative(&x, &u, 0.0), truth.derivative(&x, &u, 0.0));
        assert_eq!(got[V], base[V] + 0.3);
        assert_eq!(got[GAMMA], base[GAMMA] - 0.002);
        assert_eq!(got[X..], base[X..]);
    }

    #[test]
    fn non_finite_state_gives_nan_without_panicking() {
        // A tabulated wind at a NaN altitude would index out of its table.
        let rows = [
            ProfileRow { alt_m: 0.0, speed_m_s: 5.0, from_direction_rad: 1.0 },
            ProfileRow { alt_m: 3000.0, speed_m_s: 20.0, from_direction_rad: 1.5 },
        ];
        let wind = WindModel::Profile(WindProfile::new(&rows).expect("valid"));
        let flight = FlightModel::new(model(wind), 1.2);
        let d = flight.derivative(&[150.0, 0.06, 0.0, f64::NAN, 65_000.0], &[1e5, 0.5], 0.0);
        assert!(d.iter().all(|v| v.is_nan()));
    }
}
