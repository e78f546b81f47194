//! The Whittaker-Henderson smoother of a flight's measurement, applied before the update of
//! Eq. (14).
//!
//! The filter of Eqs. (13)-(14) takes every sample's disturbance as its own unknown, so what
//! the sensors add at one sample and not the next (white measurement noise) goes into the
//! estimate at the same weight as the disturbance, which is smooth: it is the response of
//! the aircraft's dynamics to forces that change over tens of seconds. An update that
//! cancels that estimate makes the input follow the noise from sample to sample. Each flight's
//! measurement `z_j` is therefore smoothed first, channel by channel: the smoothed `s`
//! minimises
//!
//! ```text
//! sum_k (z(k) - s(k))^2 + lambda sum_k (s(k+1) - 2 s(k) + s(k-1))^2,
//! ```
//!
//! that is `(I + lambda D2^T D2) s = z` with `D2` the second difference (Whittaker 1923;
//! Eilers, Anal. Chem. 75, 2003). It is the estimate of `s` under white measurement noise
//! of variance `sigma^2` and a prior whose second differences are white of variance
//! `sigma^2 / lambda`. Away from the ends its gain at frequency `omega` (rad per sample) is
//! `1 / (1 + lambda (2 - 2 cos omega)^2)`; `lambda` is chosen so that the gain is 1/2 at the
//! cutoff period ([`MeasurementSmoother::lambda_for_cutoff`]). Straight lines pass unchanged,
//! so a disturbance that grows steadily keeps its slope.
//!
//! Smoothed so, `z_j` makes the estimate's fixed point `S z`: the disturbance's detail finer
//! than the cutoff is never learned. [`MeasurementSmoother::smooth_innovation`] smooths the
//! innovation about the filter's prediction instead, whose fixed point is `z`.

use crate::EstimationError;
use faer::linalg::solvers::{Llt, Solve};
use faer::{Col, ColRef, Mat, Side};

/// The smoother of a lifted measurement of `n` samples of `channels` entries each (the
/// layout of `z`: sample after sample), with one `lambda` for every channel. The matrix
/// `I + lambda D2^T D2` is factorised once, at construction.
#[derive(Clone, Debug)]
pub struct MeasurementSmoother {
    n: usize,
    channels: usize,
    lambda: f64,
    factor: Llt<f64>,
}

impl MeasurementSmoother {
    /// The `lambda` whose gain is 1/2 at the period of `cutoff_samples` samples (> 2: the
    /// shortest period a sampled signal has): `lambda (2 - 2 cos(2 pi / P))^2 = 1`.
    pub fn lambda_for_cutoff(cutoff_samples: f64) -> f64 {
        let d = 2.0 - 2.0 * (2.0 * std::f64::consts::PI / cutoff_samples).cos();
        1.0 / (d * d)
    }

    /// The smoother with the cutoff period `cutoff_samples` (samples, > 2).
    ///
    /// # Errors
    /// [`EstimationError::Value`] if the cutoff is not a finite number above 2, or there are
    /// no samples or no channels.
    pub fn new(n: usize, channels: usize, cutoff_samples: f64) -> Result<Self, EstimationError> {
        if !(cutoff_samples.is_finite() && cutoff_samples > 2.0) {
            return Err(EstimationError::Value {
                what: "smoother cutoff (samples)".into(),
                value: cutoff_samples,
                expected: "a finite period above 2 samples",
            });
        }
        for (what, count) in [("smoother samples", n), ("smoother channels", channels)] {
            if count == 0 {
                return Err(EstimationError::Value {
                    what: what.into(),
                    value: 0.0,
                    expected: "at least 1",
                });
            }
        }
        let lambda = Self::lambda_for_cutoff(cutoff_samples);
        // I + lambda D2^T D2, D2 the (n - 2) x n second difference.
        let mut a = Mat::<f64>::identity(n, n);
        for r in 0..n.saturating_sub(2) {
            let stencil = [(r, 1.0), (r + 1, -2.0), (r + 2, 1.0)];
            for &(i, ci) in &stencil {
                for &(j, cj) in &stencil {
                    a[(i, j)] += lambda * ci * cj;
                }
            }
        }
        // Symmetric positive definite by construction (I plus a Gram matrix).
        let factor = a.llt(Side::Lower).map_err(|_| EstimationError::Value {
            what: "smoother matrix".into(),
            value: lambda,
            expected: "a positive definite I + lambda D2^T D2",
        })?;
        Ok(Self { n, channels, lambda, factor })
    }

    /// The `lambda` it smooths with.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// `z` smoothed channel by channel.
    ///
    /// # Panics
    /// If `z` is not `n` samples of `channels` entries.
    #[track_caller]
    pub fn smooth(&self, z: ColRef<'_, f64>) -> Col<f64> {
        let (n, m) = (self.n, self.channels);
        ilc_lifted::shape::check_len("measurement to smooth", n * m, z.nrows());
        let channels = Mat::from_fn(n, m, |k, i| z[k * m + i]);
        let smoothed = self.factor.solve(&channels);
        Col::from_fn(n * m, |r| smoothed[(r / m, r % m)])
    }

    /// `predicted + S (z - predicted)`: the measurement `z` whose innovation about the
    /// filter's `predicted` measurement ([`crate::KalmanFilter::predicted_measurement`]) is
    /// smoothed, and not `z` itself. The update of Eq. (14) then moves the estimate by a
    /// smooth correction, while its fixed point stays `z`: a disturbance's detail finer than
    /// the cutoff is learned over flights (at the smoother's gain per flight) instead of
    /// being cut off for good, as [`MeasurementSmoother::smooth`] on `z` would.
    ///
    /// # Panics
    /// If `z` or `predicted` is not `n` samples of `channels` entries.
    #[track_caller]
    pub fn smooth_innovation(&self, z: ColRef<'_, f64>, predicted: ColRef<'_, f64>) -> Col<f64> {
        ilc_lifted::shape::check_len("predicted measurement", z.nrows(), predicted.nrows());
        let innovation = z - predicted;
        predicted + self.smooth(innovation.as_ref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gain_is_one_half_at_the_cutoff_and_follows_the_transfer_function() {
        let (n, cutoff) = (400, 10.0);
        let smoother = MeasurementSmoother::new(n, 1, cutoff).expect("valid");
        let lambda = smoother.lambda();
        for period in [4.0, 10.0, 25.0, 60.0] {
            let omega = 2.0 * std::f64::consts::PI / period;
            let z = Col::from_fn(n, |k| (omega * k as f64).sin());
            let s = smoother.smooth(z.as_ref());
            // Away from the ends, the output is the input times the gain of the
            // stationary filter, from its definition.
            let gain = 1.0 / (1.0 + lambda * (2.0 - 2.0 * omega.cos()).powi(2));
            for k in 150..250 {
                assert!((s[k] - gain * z[k]).abs() < 1e-6, "period {period} k {k}");
            }
            if period == cutoff {
                assert!((gain - 0.5).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn straight_lines_pass_unchanged_in_every_channel() {
        let (n, m) = (50, 3);
        let smoother = MeasurementSmoother::new(n, m, 20.0).expect("valid");
        let z = Col::from_fn(n * m, |r| {
            let (k, i) = ((r / m) as f64, (r % m) as f64);
            (i + 1.0) * 3.0 - 0.25 * (i - 1.0) * k
        });
        let s = smoother.smooth(z.as_ref());
        for r in 0..n * m {
            assert!((s[r] - z[r]).abs() < 1e-9 * (1.0 + z[r].abs()), "{r}");
        }
    }

    #[test]
    fn white_noise_loses_the_variance_of_its_frequencies_above_the_cutoff() {
        // The variance of smoothed white noise, away from the ends, is sigma^2 times the
        // mean of |H(omega)|^2 over (0, pi): integrated here by the midpoint rule.
        let (n, cutoff) = (4000, 10.0);
        let smoother = MeasurementSmoother::new(n, 1, cutoff).expect("valid");
        let lambda = smoother.lambda();
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let z = Col::from_fn(n, |_| {
            // Box-Muller.
            let (a, b) = (uniform().max(1e-300), uniform());
            (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
        });
        let s = smoother.smooth(z.as_ref());
        let inner = &s.as_ref().subrows(200, n - 400);
        let variance = inner.iter().map(|v| v * v).sum::<f64>() / inner.nrows() as f64;
        let steps = 100_000;
        let expected = (0..steps)
            .map(|i| {
                let omega = std::f64::consts::PI * (i as f64 + 0.5) / steps as f64;
                (1.0 + lambda * (2.0 - 2.0 * omega.cos()).powi(2)).powi(-2)
            })
            .sum::<f64>()
            / steps as f64;
        // 3600 correlated samples: a relative standard error of a few per cent.
        assert!((variance / expected - 1.0).abs() < 0.15, "{variance} against {expected}");
        assert!(expected < 0.2, "{expected}");
    }

    #[test]
    fn smoothing_the_innovation_learns_the_detail_that_smoothing_the_measurement_cuts_off() {
        // A repetitive disturbance of period 6 samples under a cutoff of 10, learned by the
        // scalar recursion of Eq. (14) at a fixed gain K from d = 0. Away from the ends the
        // smoother is the stationary filter of gain g at that frequency, so the remaining
        // error after j flights is (1 - K g)^j z with the innovation smoothed and
        // (1 - g + g (1 - K)^j) z with the measurement smoothed (whose estimate tends to g z).
        let (n, cutoff, period, gain_k, flights) = (400, 10.0, 6.0, 0.5, 12_i32);
        let smoother = MeasurementSmoother::new(n, 1, cutoff).expect("valid");
        let omega = 2.0 * std::f64::consts::PI / period;
        let g = 1.0 / (1.0 + smoother.lambda() * (2.0 - 2.0 * omega.cos()).powi(2));
        assert!(g < 0.3, "{g}");
        let z = Col::from_fn(n, |k| (omega * k as f64).sin());
        let (mut innovation, mut measurement) = (Col::<f64>::zeros(n), Col::<f64>::zeros(n));
        let smoothed = smoother.smooth(z.as_ref());
        for _ in 0..flights {
            let z_i = smoother.smooth_innovation(z.as_ref(), innovation.as_ref());
            innovation = &innovation + (&z_i - &innovation) * faer::Scale(gain_k);
            measurement = &measurement + (&smoothed - &measurement) * faer::Scale(gain_k);
        }
        for k in 150..250 {
            let expected_innovation = (1.0 - gain_k * g).powi(flights) * z[k];
            let expected_measurement = (1.0 - g + g * (1.0 - gain_k).powi(flights)) * z[k];
            assert!((z[k] - innovation[k] - expected_innovation).abs() < 1e-6, "{k}");
            assert!((z[k] - measurement[k] - expected_measurement).abs() < 1e-6, "{k}");
        }
        // A straight-line innovation passes whole, as a straight measurement does.
        let line = Col::from_fn(n, |k| 2.0 - 0.01 * k as f64 + z[k]);
        let through = smoother.smooth_innovation(line.as_ref(), z.as_ref());
        for k in 0..n {
            assert!((through[k] - line[k]).abs() < 1e-9, "{k}");
        }
    }

    #[test]
    fn a_cutoff_of_two_samples_or_less_is_an_error() {
        for cutoff in [2.0, 1.0, f64::NAN, f64::INFINITY] {
            assert!(MeasurementSmoother::new(10, 1, cutoff).is_err(), "{cutoff}");
        }
        assert!(MeasurementSmoother::new(0, 1, 10.0).is_err());
    }
}
