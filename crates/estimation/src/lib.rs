//! The trial-domain Kalman filter of iterative learning control (paper Section II-B).
//!
//! Over flights `j = 1, 2, ...` the repetitive disturbance `d_j` of the lifted model
//! `x_j = F u_j + d_j`, `y_j = G x_j + H u_j` (Eq. (12)) is modelled as a random walk seen
//! through `G` (Eq. (13)):
//!
//! ```text
//! d_j = d_{j-1} + w_{j-1},    w ~ N(0, Omega_{j-1})
//! z_j = G d_j + mu_j,         mu ~ N(0, M),    z_j = y_j - (G F + H) u_j
//! ```
//!
//! where `z_j` is the *input-free measurement* of flight `j`: its lifted measured output
//! minus the nominal model's response to the flight's own input ([`input_free_measurement`]).
//! A flight that starts from its own initial deviation `x~0_j` (measured at the gate) also has
//! its free response `G d0(x~0_j)` (Eq. (10)) removed ([`disturbance_measurement`]), so that
//! the estimate holds only what repeats from flight to flight.
//! [`KalmanFilter::update`] applies Eq. (14):
//!
//! ```text
//! P^-  = P_{j-1} + Omega_{j-1}
//! S    = G P^- G^T + M                    (factorised by Cholesky, never inverted)
//! K    = P^- G^T S^{-1}
//! d^_j = d^_{j-1} + K (z_j - G d^_{j-1})
//! P_j  = (I - K G) P^- (I - K G)^T + K M K^T   (Joseph form, then symmetrised)
//! ```
//!
//! # Block structure
//!
//! `G = blockdiag(C_D)` is block-diagonal in time (Section II-A). When `P_0`, `Omega` and `M`
//! are block-diagonal in time too (the paper takes them diagonal), every matrix of Eq. (14)
//! stays block-diagonal, and the filter splits into `N` independent `n_x`-state filters,
//! one per sample. [`KalmanFilter::block`] runs that form: `N` covariance blocks
//! (`N n_x^2` doubles) and `O(N n_x^3)` work per flight, no `N n_x x N n_x` matrix ever.
//! [`KalmanFilter::dense`] runs Eq. (14) on full matrices for a general `G` and correlated
//! covariances ([`DenseKalmanSettings`], `O((N n_x)^3)` per flight): for small problems and
//! cross-checks.
//!
//! # Units
//!
//! `d` is in the state units of the lifted layout `x = [x~(1) .. x~(N)]` (Eq. (9)): SI, one
//! block of `n_x` entries per sample, in the state order of the model. `z` is in the output
//! units, `N` blocks of `n_y` entries. Covariances carry the squared units of their vector
//! (`P_0`, `Omega` of `d`, `M` of `z`).
//!
//! # Example
//!
//! ```
//! use faer::{Col, Mat};
//! use ilc_estimation::{Covariance, KalmanFilter, KalmanSettings, OmegaSchedule};
//!
//! // One sample, one state measured directly: P0 = 1, Omega = 0.25, M = 0.75.
//! let settings = KalmanSettings {
//!     p0: Covariance::diagonal(&[1.0])?,
//!     omega: Covariance::diagonal(&[0.25])?,
//!     measurement: Covariance::diagonal(&[0.75])?,
//!     omega_schedule: OmegaSchedule::Constant,
//! };
//! let c = Mat::from_fn(1, 1, |_, _| 1.0);
//! let mut filter = KalmanFilter::block(1, c.as_ref(), &settings, Col::zeros(1).as_ref())?;
//! filter.update(Col::from_fn(1, |_| 2.0).as_ref())?;
//! // P^- = 1.25, K = 1.25 / 2 = 0.625, d^ = 0.625 * 2, P = (1 - K) P^- = 0.46875.
//! assert!((filter.estimate()[0] - 1.25).abs() < 1e-15);
//! assert!((filter.variance()[0] - 0.46875).abs() < 1e-15);
//! assert_eq!(filter.flights(), 1);
//! # Ok::<(), ilc_estimation::EstimationError>(())
//! ```

mod covariance;
mod filter;
mod measurement;
mod settings;
mod smoother;

pub use covariance::Covariance;
pub use filter::{FilterState, KalmanFilter};
pub use measurement::{disturbance_measurement, input_free_measurement};
pub use settings::{DenseKalmanSettings, KalmanSettings, OmegaSchedule};
pub use smoother::MeasurementSmoother;

use thiserror::Error;

/// Errors of the estimation crate: bad data. Bad values are rejected where they are given
/// (construction, [`KalmanFilter::update`]); a covariance that loses positive definiteness
/// during an update is reported with the flight (and sample) and leaves the filter as it was
/// before that update. Arguments whose sizes do not fit together are the caller's mistake and
/// panic instead, with the sizes in the message ([`ilc_lifted::shape`]); each function says
/// when under `# Panics`.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum EstimationError {
    /// A [`FilterState`] to restore does not have the filter's size.
    #[error("restored {what}: expected {expected} entries (the filter's), found {found}")]
    State {
        /// `"estimate"` or `"covariance"`.
        what: &'static str,
        /// The filter's number of entries.
        expected: usize,
        /// The state's.
        found: usize,
    },
    /// A value is out of its range (not finite, not positive, not symmetric).
    #[error("{what} = {value}: expected {expected}")]
    Value {
        /// Which value, with its index.
        what: String,
        /// The value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// A covariance is not (numerically) positive definite: its Cholesky factorisation met a
    /// pivot that is not positive and finite (overflow and NaN included).
    #[error("{what} is not positive definite (flight {flight}{})", sample_suffix(.sample))]
    NotPositiveDefinite {
        /// Which matrix (`S`, `P`, or the argument), with the failing pivot where known.
        what: String,
        /// The flight whose update failed (`1` for the first update); `0` at construction.
        flight: usize,
        /// The sample `k` (block `x~(k+1)`) on the block path; `None` on the dense path and
        /// at construction.
        sample: Option<usize>,
    },
}

fn sample_suffix(sample: &Option<usize>) -> String {
    match sample {
        Some(k) => format!(", sample {k}"),
        None => String::new(),
    }
}

/// Rejects the first entry that is not finite, naming it `what[i]`.
fn check_finite(what: &str, values: impl IntoIterator<Item = f64>) -> Result<(), EstimationError> {
    for (i, value) in values.into_iter().enumerate() {
        if !value.is_finite() {
            return Err(EstimationError::Value {
                what: format!("{what}[{i}]"),
                value,
                expected: "a finite number",
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_flight_and_sample() {
        let e = EstimationError::NotPositiveDefinite {
            what: "updated covariance P".into(),
            flight: 3,
            sample: Some(7),
        };
        assert_eq!(
            e.to_string(),
            "updated covariance P is not positive definite (flight 3, sample 7)"
        );
        let e = EstimationError::NotPositiveDefinite { what: "S".into(), flight: 2, sample: None };
        assert_eq!(e.to_string(), "S is not positive definite (flight 2)");
    }

    #[test]
    fn finite_check_names_the_index() {
        assert!(check_finite("z", [1.0, 2.0]).is_ok());
        match check_finite("z", [1.0, f64::NAN, f64::INFINITY]) {
            Err(EstimationError::Value { what, .. }) => assert_eq!(what, "z[1]"),
            other => panic!("expected a value error, got {other:?}"),
        }
    }
}
