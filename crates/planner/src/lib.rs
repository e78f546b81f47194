//! SID geometry and the fuel-optimal continuous climb (paper Section IV).
//!
//! * [`procedure`]: SID procedure files (TOML, coordinates as published in DMS), the route on
//!   the WGS84 ellipsoid (leg lengths, true courses, along-track distance from the runway's
//!   departure end), and the altitude and speed windows at the fixes.
//! * [`plan`]: the climb of the vertical model of Eq. (23) that minimises fuel (plus a cost
//!   index times time) from an initial state to level flight at a cruise altitude and Mach
//!   number, within the flight envelope of Eq. (22) at every node and midpoint of the mesh
//!   and passing every waypoint inside its altitude window.
//!
//! **Method.** Direct collocation: the along-track distance is the independent variable, so
//! the waypoints are mesh nodes and their altitude windows are bounds there; the segment after
//! the last waypoint has a free length. Hermite-Simpson collocation (separated form) turns the
//! problem into a nonlinear program whose every function is a small element of a few
//! variables, differentiated exactly (dual numbers for Jacobians, hyper-dual numbers for the
//! Hessian of the Lagrangian). Sequential quadratic programming solves it with clarabel for
//! the QPs: projected (convex) curvature far from the solution, the exact curvature with an
//! augmented term near it, an l1 merit line search, and convergence on the KKT residuals. The
//! first guess is the BADA schedule climb.
//!
//! **Verification outputs**, as optimal-control tools give them: the costates (from the
//! Simpson-defect multipliers), the Hamiltonian at each interval (constant, and zero with the
//! free final distance), the active path limits with their multipliers, and the waypoints as
//! planned. [`Plan::reference`] re-integrates the plan with the learner's discrete step map,
//! so that `x*(k+1) = Phi(x*(k), u*(k))` holds exactly.
//!
//! Units: SI; along-track distances in metres from the departure end.
//!
//! ```
//! use ilc_dynamics::{ModelParameters, VerticalModel};
//! use ilc_planner::{ClimbProblem, InitialState, PlanSettings, plan};
//! use ilc_envelope::EnvelopeSettings;
//!
//! let aircraft = ilc_bada::bundled::open_a320()?;
//! let problem = ClimbProblem {
//!     model: VerticalModel::new(aircraft, ModelParameters::nominal()),
//!     initial: InitialState {
//!         along_track_m: 0.0,
//!         tas_m_s: 125.0,
//!         gamma_rad: 0.06,
//!         alt_m: 1000.0,
//!         mass_kg: 65_000.0,
//!     },
//!     final_alt_m: 6000.0,
//!     cruise_mach: 0.6,
//!     cost_index_kg_s: 0.0,
//!     envelope: EnvelopeSettings { gamma_min_rad: Some(0.0), ..EnvelopeSettings::default() },
//!     waypoints: vec![],
//! };
//! let plan = plan(problem, &PlanSettings { intervals: 30, ..PlanSettings::default() })?;
//! assert!(plan.converged, "{}", plan.message);
//! assert!(plan.fuel_kg > 100.0 && plan.fuel_kg < 1000.0);
//! let (reference, _check) = plan.reference(2.0)?; // the learner's grid, 2 s
//! assert_eq!(reference.states.len(), reference.inputs.len() + 1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod config;
mod error;
mod nlp;
mod plan;
mod problem;
pub mod procedure;
mod schedule;
mod sqp;

pub use config::{AircraftTable, PlanConfig};
pub use error::PlannerError;
pub use plan::{
    ActiveLimit, Costate, Plan, PlanPoint, PlanSettings, PlannedWaypoint, Reference,
    ReferenceCheck, nearest_in_mass, plan, plan_from,
};
pub use problem::{ClimbProblem, InitialState, Waypoint};
pub use schedule::schedule_reference;
pub use sqp::{KktResidual, SqpSettings};
