//! The input update of iterative learning control (paper Section II-C) on clarabel.
//!
//! Given the Kalman estimate `d_hat_j` of the repetitive disturbance (Eq. (14)), the next
//! input minimises the expected deviation of the next flight, `E[x_{j+1}] = F u_{j+1} + d_hat_j`
//! (Eq. (15)):
//!
//! ```text
//! min  ||S (F u + d_hat)||_l + alpha ||D S_u u||_l   subject to   L u <= q_max      (16)
//! ```
//!
//! for `l` in {1, 2, inf} ([`Norm`]; l = 2 is taken squared, a QP; 1 and inf are LPs through
//! epigraph variables), with `S`, `S_u` the scalings of Eq. (18) ([`ilc_lifted::Scaling`])
//! and `D` a difference operator ([`Difference`]). It is posed as the convex program (17) and
//! solved by clarabel, in one of two [`Formulation`]s that give the same solution:
//!
//! * **sparse** (default): inputs and predicted deviations are variables, the dynamics banded
//!   equalities; `O(N)` nonzeros, time linear in `N`;
//! * **condensed**: inputs only, with the dense `F` (Eq. (11)); `O(N^2)` nonzeros.
//!
//! The constraints `L u <= q_max` ([`ConstraintSet`]) are stage-wise rows on input and
//! predicted state deviations; [`envelope`] writes the flight envelope of Eq. (22) for the
//! vertical model (Eq. (23)), whose limits `ilc-envelope` evaluates, linearised along the
//! reference. [`InputUpdate`] builds the program
//! once and each flight replaces only the vectors that depend on `d_hat`. A failed solve
//! (infeasible, not converged) is an [`UpdateOutcome`] with the status and residuals, never a
//! panic. [`next_reference`] gives the next aircraft's reference, Eq. (19).
//!
//! Each aircraft starts from its own initial deviation `x~0`, measured at the gate.
//! [`InputUpdate::solve_at_gate`] and [`next_reference_at_gate`] take it: the prediction of
//! Eq. (15) becomes `F u + d_hat + d0(x~0)` with the free response `d0` of Eq. (10), the rows
//! on `x~(0)` take it on their right-hand side, and Eq. (19) keeps `d0(x~0)`.
//!
//! Units: deviations in SI, in the layouts of the lifted system (`x~(1..=N)`, `u~(0..N)`).
//!
//! ```
//! use faer::{Col, Mat};
//! use ilc_lifted::{LiftedSystem, Scaling};
//! use ilc_update::{ConstraintSet, InputUpdate, UpdateSettings};
//!
//! // x~(k+1) = x~(k) + u~(k) over three samples; a disturbance of 1 on every sample.
//! let lifted = LiftedSystem::new(
//!     vec![Mat::identity(1, 1); 3],
//!     vec![Mat::identity(1, 1); 3],
//!     Mat::identity(1, 1),
//!     Mat::zeros(1, 1),
//!     Col::zeros(1).as_ref(),
//! )?;
//! let mut constraints = ConstraintSet::new(3, 1, 1);
//! constraints.input_bounds(&[Some(-0.5)], &[Some(0.5)])?;
//! let (s, su) = (Scaling::identity(3, 1), Scaling::identity(3, 1));
//! let mut update =
//!     InputUpdate::new(&lifted, constraints, &s, &su, &UpdateSettings::default())?;
//! let d_hat = Col::from_fn(3, |_| 1.0);
//! let outcome = update.solve(d_hat.as_ref())?;
//! let u = outcome.solution.expect("solved").input;
//! // Cancelling the disturbance needs u~(0) = -1; the bound holds it at -0.5.
//! assert!((u[0] + 0.5).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod constraints;
pub mod envelope;
mod qp;
mod reference;
mod settings;
mod update;

pub use constraints::{ConstraintSet, LinearConstraint, Var};
pub use reference::{NextReference, next_reference, next_reference_at_gate};
pub use settings::{Difference, Formulation, Norm, UpdateSettings};
pub use update::{InputUpdate, UpdateOutcome, UpdateSolution, UpdateStatus};

use thiserror::Error;

/// Errors setting up or running an update: bad data and solver failures. A solve that ends
/// infeasible or unconverged is not an error: it is an [`UpdateOutcome`]. Arguments whose
/// sizes do not fit together are the caller's mistake and panic instead, with the sizes in
/// the message ([`ilc_lifted::shape`]); each function says when under `# Panics`.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum UpdateError {
    /// A setting or input value is out of range.
    #[error("{what} = {value}: expected {expected}")]
    Value {
        /// Which value.
        what: String,
        /// The value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// A constraint row is malformed.
    #[error("constraint `{name}` at sample {k}: {why}")]
    Constraint {
        /// The row's name.
        name: &'static str,
        /// Its sample.
        k: usize,
        /// What is wrong.
        why: String,
    },
    /// The reference or model cannot be linearised (a non-finite value at a sample).
    #[error("envelope constraint `{name}` at sample {k}: {why}")]
    Envelope {
        /// The constraint.
        name: &'static str,
        /// The sample.
        k: usize,
        /// What is wrong.
        why: String,
    },
    /// The solver rejected the problem data or settings.
    #[error("solver setup: {0}")]
    Solver(String),
}
