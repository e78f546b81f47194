//! Point-mass aircraft dynamics, their discrete step map and exact Jacobians.
//!
//! * [`vertical::VerticalModel`]: the vertical-plane model of the paper's Eq. (23), states
//!   `(V, gamma, x, h, m)`, inputs `(T, C_L)`; and [`three_dof::ThreeDofModel`], the 3-DOF
//!   model of Eq. (21), states `(V, chi, gamma, x_e, y_e, h_e, m)`, inputs `(T, mu, C_L)`.
//!   Forces and fuel flow come from `ilc-bada`, the atmosphere (with dT) and wind from
//!   `ilc-atmosphere`; the wind enters the kinematics and, through its vertical gradient, the
//!   dynamic equations. In the vertical model the aircraft holds its track by crabbing into
//!   the crosswind: `x' = sqrt((V cos gamma)^2 - W_c^2) + W_a`. Each layout is a set of named
//!   index constants.
//! * [`ModelParameters`]: the drag, thrust and fuel-flow factors, mass offset, dT, wind and
//!   the [`Course`] the wind is resolved on (one course, or a route's legs stepping at the
//!   fixes) that make the "true" aircraft differ from the learner's nominal model.
//! * [`step`]: the step map `x(k+1) = Phi(x(k), u(k), k)` of Eq. (6), inputs held over `dt`,
//!   classical RK4 with optional sub-steps, generic over the scalar.
//! * [`linearize`]: `A_D(k)`, `B_D(k)` as exact Jacobians of that step map by forward-mode
//!   AD (`num-dual`), along a reference; the continuous `A(t)`, `B(t)` of Eq. (4).
//! * [`OutputSelection`]: `C_D`, `D_D` for the measured states (all by default).
//!
//! SI throughout: m, s, kg, N, rad.
//!
//! ```
//! use ilc_dynamics::{Discretization, ModelParameters, linearize, vertical, VerticalModel};
//!
//! let aircraft = ilc_bada::bundled::open_a320()?;
//! let model = VerticalModel::new(aircraft, ModelParameters::nominal());
//! let disc = Discretization::new(1.0);
//! let x = [150.0, 0.05, 0.0, 1000.0, 65_000.0];
//! let u = [120_000.0, 0.5];
//! let (next, a, b) = linearize::discrete_jacobians(&model, &disc, &x, &u, 0);
//! assert!(next[vertical::H] > 1000.0);
//! assert!(a[vertical::H][vertical::GAMMA] > 0.0 && b[vertical::V][vertical::THRUST] > 0.0);
//! # Ok::<(), ilc_bada::BadaError>(())
//! ```

mod course;
pub mod linearize;
mod model;
mod output;
mod params;
pub mod reference;
pub mod three_dof;
pub mod vertical;

pub use course::{Course, CourseError, RouteCourse, RouteLeg};
pub use model::{Discretization, Dynamics, rollout, step};
pub use output::{OutputError, OutputSelection};
pub use params::ModelParameters;
pub use three_dof::ThreeDofModel;
pub use vertical::VerticalModel;
