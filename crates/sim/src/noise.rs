//! The random processes of a flight: standard normal draws and the first-order Gauss-Markov
//! gust, sampled at the simulator's rate.

use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

/// One standard normal draw (rand_distr's ziggurat).
pub(crate) fn standard_normal(rng: &mut Pcg64) -> f64 {
    StandardNormal.sample(rng)
}

/// `NC` independent first-order Gauss-Markov processes, sampled every `dt`:
///
/// ```text
/// w(0)   = sigma z(0)
/// w(k+1) = phi w(k) + sigma sqrt(1 - phi^2) z(k+1),   phi = exp(-dt / tau)
/// ```
///
/// with `z` independent standard normals. This is the exact discretisation of
/// `w' = -w / tau + noise` observed at the samples, started in its stationary distribution:
/// every `w(k)` has standard deviation `sigma`, and the lag-`l` autocorrelation is `phi^l`.
/// `tau = 0` gives `phi = 0`: independent draws each sample.
#[derive(Clone, Debug)]
pub(crate) struct GaussMarkov<const NC: usize> {
    sigma: [f64; NC],
    phi: f64,
    innovation_gain: f64,
    value: [f64; NC],
}

impl<const NC: usize> GaussMarkov<NC> {
    /// The processes with stationary standard deviations `sigma` and correlation time
    /// `tau_s` (0: white), at sample time `dt_s`, with the first sample drawn from `rng`.
    pub(crate) fn new(sigma: [f64; NC], tau_s: f64, dt_s: f64, rng: &mut Pcg64) -> Self {
        let phi = if tau_s > 0.0 { (-dt_s / tau_s).exp() } else { 0.0 };
        let value = std::array::from_fn(|c| sigma[c] * standard_normal(rng));
        Self { sigma, phi, innovation_gain: (1.0 - phi * phi).sqrt(), value }
    }

    /// The value held over the current sample.
    pub(crate) fn value(&self) -> [f64; NC] {
        self.value
    }

    /// Moves to the next sample.
    pub(crate) fn advance(&mut self, rng: &mut Pcg64) {
        for c in 0..NC {
            let z = standard_normal(rng);
            self.value[c] = self.phi * self.value[c] + self.sigma[c] * self.innovation_gain * z;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seed::{Source, source_rng};

    #[test]
    fn zero_sigma_is_exactly_zero_and_white_has_no_memory() {
        let mut rng = source_rng(7, Source::Gust);
        let mut off = GaussMarkov::new([0.0, 0.0], 5.0, 1.0, &mut rng);
        for _ in 0..10 {
            assert_eq!(off.value(), [0.0, 0.0]);
            off.advance(&mut rng);
        }
        // With tau = 0 each value is sigma times a fresh draw, whatever came before.
        let mut rng = source_rng(7, Source::Gust);
        let mut white = GaussMarkov::new([2.0], 0.0, 1.0, &mut rng);
        let mut check = source_rng(7, Source::Gust);
        for _ in 0..10 {
            assert_eq!(white.value()[0], 2.0 * standard_normal(&mut check));
            white.advance(&mut rng);
        }
    }
}
