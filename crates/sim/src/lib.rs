//! The realistic aircraft of a learning campaign: the true vertical model with repetitive and
//! trial-uncorrelated disturbances, flown open loop (feedforward) under commanded inputs.
//!
//! The learner plans and updates with a *nominal* model; the flights it learns from come from
//! this crate's [`Simulator`], whose aircraft differs in two ways (paper Sections III and V,
//! Eqs. (12)-(13)):
//!
//! * **Repetitive disturbance**, identical every flight: the true [`ModelParameters`] of the
//!   [`Scenario`] (drag, thrust and fuel-flow factors, initial-mass offset, temperature
//!   deviation, wind field), entering the vertical model of Eq. (23).
//! * **Effects the nominal model lacks** ([`TruthEffects`], off by default, repetitive too):
//!   thrust lapse with Mach `T = T_e (1 - k_M M)`, compressibility drag rise
//!   `dC_D = 20 (M - M_crit)^4` above the critical Mach, and a first-order engine spool lag
//!   between the clamped command and the thrust ([`Simulator::with_effects`]).
//! * **Non-repetitive noise**, drawn anew each flight ([`NoiseSettings`], all zero-mean
//!   Gaussian): gusts added to `dV/dt` and `dgamma/dt` (white or first-order Gauss-Markov,
//!   held over each sample), measurement noise on every state, a per-flight temperature
//!   deviation and wind-speed factor, and a per-flight deviation of the initial state at the
//!   gate ([`Simulator::gate`]).
//!
//! [`Simulator::fly`] applies the commanded inputs from the planned initial state with the
//! true initial mass and the flight's initial-state deviation, integrates with the RK4 step map of `ilc-dynamics` (Eq. (6)), clamps the
//! thrust to the true engine's `[idle, max climb]` range and reports, without hiding them,
//! every exceedance of the flight envelope of Eq. (22) ([`EnvelopeEvent`]). Those are soft
//! limits, with margins: exceeding them is reported, not stopped. A state beyond the
//! [`HardLimits`] (below the stall speed, beyond the dive speed, outside the altitude band,
//! beyond the path-angle bound), where the aircraft has truly left its envelope, or a
//! non-finite input or state stops the flight ([`Stop`]) and records where and why; nothing
//! panics.
//!
//! **Determinism.** A flight is a pure function of the simulator, the inputs and a `u64`
//! seed; [`flight_seed`] derives one seed per flight of a campaign. Each noise source has
//! its own PCG-64 generator (`rand_pcg`), and there is no global or thread-local generator.
//!
//! SI throughout: m, s, kg, N, rad, K. State layout `(V, gamma, x, h, m)` and input layout
//! `(T, C_L)` of [`ilc_dynamics::vertical`].
//!
//! ```
//! use ilc_dynamics::reference::{EXAMPLE_TARGETS, example_climb};
//! use ilc_dynamics::{Discretization, ModelParameters, vertical};
//! use ilc_sim::{NoiseSettings, Scenario, Simulator, flight_seed};
//!
//! let disc = Discretization::new(1.0);
//! let reference = example_climb(&disc, &EXAMPLE_TARGETS, 60)?;
//! let truth = ModelParameters { thrust_factor: 0.95, ..ModelParameters::nominal() };
//! let measurement_std = [0.5, 1e-3, 10.0, 5.0, 20.0]; // V m/s, gamma rad, x m, h m, m kg
//! let noise = NoiseSettings { measurement_std, ..NoiseSettings::none() };
//! let sim = Simulator::new(reference.model.aircraft.clone(), Scenario { truth, noise }, disc)?;
//! let flight = sim.fly(&reference.states[0], &reference.inputs, flight_seed(1, 0));
//! assert!(flight.completed());
//! // Less thrust than planned: the aircraft ends below the reference.
//! assert!(flight.states[60][vertical::H] < reference.states[60][vertical::H]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod drift;
mod flight;
pub mod hard_limits;
mod model;
mod noise;
mod seed;
mod settings;
mod simulator;
mod tracking;

pub use drift::{DriftSettings, FlightDrift};
pub use flight::{EnvelopeEvent, EventKind, Flight, FlightConditions, Stop, StopReason};
pub use hard_limits::HardLimits;
pub use ilc_dynamics::ModelParameters;
pub use model::FlightModel;
pub use seed::{flight_seed, splitmix64};
pub use settings::{DEFAULT_DRAG_RISE_FACTOR, NoiseSettings, Scenario, TruthEffects};
pub use simulator::{
    Controller, Feedforward, Gate, Simulator, SpoolLag, THRUST_IDLE, THRUST_MAX_CLIMB,
};
pub use tracking::{Tracking, lqr_gains};

use thiserror::Error;

/// Errors building a simulator. A flight that leaves the envelope or stops on a non-finite
/// state is not an error: it is recorded in its [`Flight`].
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// A setting is not finite or out of its range.
    #[error("{field}: expected {expected}, found {value}")]
    InvalidSetting {
        /// The setting, as a path (`noise.measurement_std[3] (h m)`, `truth.thrust_factor`).
        field: String,
        /// What was expected.
        expected: &'static str,
        /// The value found.
        value: f64,
    },
}
