//! The lifted-domain representation of one flight (paper Section II-A) on faer.
//!
//! Over `N` samples the deviations from the reference are stacked as
//! `u = [u~(0) .. u~(N-1)]`, `x = [x~(1) .. x~(N)]`, `y = [y~(1) .. y~(N)]` (Eq. (9)), and the
//! linear time-varying model of Eq. (6) becomes `x = F u + d0`, `y = G x + H u` (Eq. (10)),
//! with `F` block lower-triangular (Eq. (11)) and `d0` the free response to the initial
//! deviation.
//!
//! * [`LiftedSystem`] holds `A_D(k)`, `B_D(k)`, `C_D`, `D_D` and `d0`. It applies `F` and
//!   `F^T` matrix-free by forward and backward sweeps (O(N)), gives the free response `d0`
//!   of any initial deviation ([`LiftedSystem::free_response`], e.g. a flight's measured
//!   one), and builds the dense `F` only when asked, by the recursion
//!   `F(l,m) = A_D(l-1) F(l-1,m)` with the column blocks in parallel (O(N^2 n_x^2 n_u)).
//! * [`closed_loop`]: the lifted system of the model closed by a tracking feedback
//!   `u~ = K (r~ - x~)` (`A_D - B_D K`, `B_D K`), whose input is the reference deviation: the
//!   learner's model in reference mode; [`closed_loop_input_response`], that loop's response
//!   to what an engine applied beyond or short of the feedback's command (a clip, a lag).
//! * [`Scaling`]: the block-diagonal scaling and weighting of Eq. (18) and the weighted error
//!   `e_w = ||S y||_2` of Eq. (24).
//! * [`shape`]: the shape checks of the numeric crates. A caller's shape mistake (a vector of
//!   the wrong length, matrices that do not fit together) panics with a message naming the
//!   argument and both sizes; bad data (a non-finite entry, a scale that is not positive) is a
//!   [`LiftedError`].
//!
//! ```
//! use ilc_lifted::LiftedSystem;
//! use faer::{Col, Mat};
//!
//! // x~(k+1) = 0.5 x~(k) + u~(k), three samples, the state measured.
//! let a = vec![Mat::from_fn(1, 1, |_, _| 0.5); 3];
//! let b = vec![Mat::from_fn(1, 1, |_, _| 1.0); 3];
//! let c = Mat::from_fn(1, 1, |_, _| 1.0);
//! let d = Mat::zeros(1, 1);
//! let x0 = Col::from_fn(1, |_| 2.0);
//! let lifted = LiftedSystem::new(a, b, c, d, x0.as_ref())?;
//! assert_eq!(lifted.d0()[2], 0.25); // 0.5^3 * 2
//! let f = lifted.f_dense();
//! assert_eq!((f[(2, 0)], f[(2, 2)], f[(0, 2)]), (0.25, 1.0, 0.0));
//! # Ok::<(), ilc_lifted::LiftedError>(())
//! ```

mod closed_loop;
mod scaling;
pub mod shape;
mod system;

pub use closed_loop::{closed_loop, closed_loop_input_response};
pub use scaling::Scaling;
pub use system::LiftedSystem;

use thiserror::Error;

/// Errors building lifted operators: bad data. (A wrong size is a panic, see [`shape`].)
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum LiftedError {
    /// A value must be finite (and, for scales and weights, positive or non-negative).
    #[error("{what} = {value}: expected {expected}")]
    Value {
        /// Which value.
        what: String,
        /// The value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
}
