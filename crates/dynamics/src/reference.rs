//! A simple feasible climb of the vertical model, for tests, benchmarks and first flights
//! before a planned reference exists: thrust and lift coefficient from proportional laws on
//! speed and path angle, clipped to idle/max-climb thrust, recorded as the reference inputs.

use crate::model::{Discretization, rollout};
use crate::vertical::{self, VerticalModel};
use ilc_atmosphere::isa;

/// Targets of the simple climb.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyClimb {
    /// Target true airspeed, m/s.
    pub tas_m_s: f64,
    /// Target flight-path angle, rad.
    pub gamma_rad: f64,
    /// Speed gain, 1/s.
    pub speed_gain_per_s: f64,
    /// Path-angle gain, 1/s.
    pub gamma_gain_per_s: f64,
}

/// The inputs and states of `n` samples of the simple climb from `x0`.
pub fn steady_climb(
    model: &VerticalModel,
    disc: &Discretization,
    x0: &[f64; vertical::NX],
    targets: &SteadyClimb,
    n: usize,
) -> (Vec<[f64; vertical::NX]>, Vec<[f64; vertical::NU]>) {
    let ac = &model.aircraft;
    let g = isa::G0_M_S2;
    let mut inputs = Vec::with_capacity(n);
    let mut x = *x0;
    for k in 0..n {
        let (v, gamma, h, m) = (x[vertical::V], x[vertical::GAMMA], x[vertical::H], x[vertical::M]);
        let dev = model.params.isa_dev_at(x[vertical::X], h);
        let rho = isa::density(h, dev);
        let q_s = 0.5 * rho * v * v * ac.wing_area_m2();
        let cl = (m * g * gamma.cos()
            + m * v * targets.gamma_gain_per_s * (targets.gamma_rad - gamma))
            / q_s;
        let (_, _, drag) = ac.level_flight_drag(m, v, h, dev);
        let wanted =
            drag + m * g * gamma.sin() + m * targets.speed_gain_per_s * (targets.tas_m_s - v);
        let thrust = wanted.clamp(ac.thrust_idle(h, v, dev), ac.thrust_max_climb(h, v, dev));
        let u = [thrust, cl];
        inputs.push(u);
        x = crate::model::step(model, disc, &x, &u, k);
    }
    (rollout(model, disc, x0, &inputs), inputs)
}

/// Targets of the example climb the benchmarks share: 160 m/s TAS at a path angle of
/// 0.02 rad (about 3.2 m/s climb rate), reached with gains of 0.05/s and 0.2/s.
pub const EXAMPLE_TARGETS: SteadyClimb =
    SteadyClimb { tas_m_s: 160.0, gamma_rad: 0.02, speed_gain_per_s: 0.05, gamma_gain_per_s: 0.2 };

/// Initial state of the example climb: 150 m/s, 0.05 rad, x = 0, 1000 m, 65 t.
pub const EXAMPLE_INITIAL_STATE: [f64; vertical::NX] = [150.0, 0.05, 0.0, 1000.0, 65_000.0];

/// A climb of the bundled open A320 under nominal parameters.
#[derive(Clone, Debug)]
pub struct ExampleClimb {
    /// The nominal vertical model of the bundled A320.
    pub model: VerticalModel,
    /// `x*(0..=N)`.
    pub states: Vec<[f64; vertical::NX]>,
    /// `u*(0..N)`.
    pub inputs: Vec<[f64; vertical::NU]>,
}

/// `n` samples of [`steady_climb`] of the bundled open A320 from [`EXAMPLE_INITIAL_STATE`]:
/// the reference that examples, tests and benchmarks share.
pub fn example_climb(
    disc: &Discretization,
    targets: &SteadyClimb,
    n: usize,
) -> Result<ExampleClimb, ilc_bada::BadaError> {
    let model =
        VerticalModel::new(ilc_bada::bundled::open_a320()?, crate::ModelParameters::nominal());
    let (states, inputs) = steady_climb(&model, disc, &EXAMPLE_INITIAL_STATE, targets, n);
    Ok(ExampleClimb { model, states, inputs })
}
