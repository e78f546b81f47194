//! The speed limits' margin for what the learner cannot predict
//! (`learning.speed_margin_sigma`): a chance constraint on `V_MO` and `M_MO`.
//!
//! At each gate the update predicts the aircraft's trajectory, `x*(k) + x~(k)` of Eq. (15).
//! A row `g(x~(k)) <= q` of a speed limit is exceeded on the flight by the part of the
//! prediction's error that the row's gradient `c` sees, and the row is tightened by `z s(k)`,
//! `s(k)` pooled from two standard deviations of that error (or the larger of them, below):
//!
//! - **the learner's own noise model**: the next flight's measurement of the disturbance
//!   scatters about the estimate with the covariance `P_j + Omega + M` of Eqs. (13)-(14)
//!   (the estimate's uncertainty, a flight's drift, the non-repetitive noise), so
//!   `s_model(k)^2 = c^T (P_j(k) + Omega + M) c` (`predicted_spread`). It needs no flight
//!   and holds from the first update on; it is as right as `learning.kalman_measurement_std`.
//! - **what the flights showed**: each flight reports its speeds (its measured true airspeed
//!   and altitude, with the temperature it reported) against those the update predicted
//!   for it (in the air's temperature the learner had learned, [`super::temperature`]). The
//!   error `e(k) = q_flown(k) - q_predicted(k)` holds the non-repetitive noise, what the
//!   estimate had not learned yet, and the model's error in the response to the change of
//!   input, which the noise model leaves out. Only its positive part overspeeds: its upper
//!   semi-deviation about zero, `s_flown(k)^2 = 2 mean(max(e, 0)^2)` over the flights with a
//!   prediction and the samples within [`WINDOW_S`] of `k` ([`SpeedErrors`]), is the
//!   standard deviation of a zero-mean normal error (whose positive part has half its
//!   variance), and larger where the errors lean positive.
//!
//! With a normal error of that spread, the predicted speed at the tightened limit is
//! exceeded with the one-sided probability of `z` (2.3 % at the default `z = 2`).
//!
//! [`spread`] combines the two. By default (`learning.speed_margin_spread = "pooled"`, with
//! `learning.speed_margin_prior_flights = nu0`, 1) it pools them as a conjugate prior does
//! the variance of a zero-mean normal (Gelman et al., *Bayesian Data Analysis*, 3rd ed.,
//! Sec. 2.6, the scaled inverse-chi-square prior):
//! `s(k)^2 = (nu0 s_model(k)^2 + n s_flown(k)^2) / (nu0 + n)` after `n` flights with a
//! prediction. The noise model holds before the first such flight and counts as `nu0` of them
//! after it. Each flight counts once, not once per sample of its window: the samples a minute
//! apart share the gusts (20 s time constant) and the measurement smoother's (20 s), so a
//! flight gives about one independent look at the spread, and the prior fades no faster than
//! that. With `"larger"` it takes the larger of the two, so that the noise model, whose `M`
//! is a tuning of the filter, sets the margin wherever the flights scatter less than it says
//! (even without noise).

use faer::MatRef;
use ilc_atmosphere::{isa, speed};
use ilc_dynamics::VerticalModel;
use ilc_dynamics::vertical::{H, NX, V, X};
use ilc_envelope::Limit;
use ilc_update::{LinearConstraint, Var};

/// The rows a margin tightens, in the order of [`SpeedErrors::sums`]' entries.
pub(super) fn limit_names() -> [&'static str; 2] {
    [Limit::MaxOperatingCas(0.0).name(), Limit::MaxOperatingMach(0.0).name()]
}

/// The half width of the window of samples a margin pools, s: a minute, some 4-7 km of the
/// climb, over which the spread of the speed's error changes little.
pub(super) const WINDOW_S: f64 = 30.0;

/// `s_model` of a row: the standard deviation of `c . x~(k)`, `c` its terms on the state at
/// its own sample, under the covariance `P_k + Omega + M` (`p` the filter's block of the
/// sample, `omega_std` and `measurement_std` the standard deviations of `Omega` and `M`).
pub(super) fn predicted_spread(
    row: &LinearConstraint,
    p: MatRef<'_, f64>,
    omega_std: &[f64; NX],
    measurement_std: &[f64; NX],
) -> f64 {
    let c: Vec<(usize, f64)> = row
        .terms
        .iter()
        .filter_map(|&(var, c)| match var {
            Var::State { k, i } if k == row.k => Some((i, c)),
            _ => None,
        })
        .collect();
    let mut variance = 0.0;
    for &(i, ci) in &c {
        for &(j, cj) in &c {
            let diagonal =
                if i == j { omega_std[i].powi(2) + measurement_std[i].powi(2) } else { 0.0 };
            variance += ci * cj * (p[(i, j)] + diagonal);
        }
    }
    variance.max(0.0).sqrt()
}

/// `s(k)` of a row: the learner's own `model` (`s_model`) and the `flown` (`s_flown`) standard
/// deviations of the prediction's error, the latter from `flights` flights. `None`: the larger;
/// `Some(nu0)`: pooled with the noise model as `nu0` prior flights (the module's doc).
pub(super) fn spread(model: f64, flown: f64, flights: usize, prior_flights: Option<f64>) -> f64 {
    match prior_flights {
        None => model.max(flown),
        // Before a flight with a prediction the noise model alone, to the bit.
        Some(_) if flights == 0 => model,
        Some(nu0) => {
            let n = flights as f64;
            ((nu0 * model * model + n * flown * flown) / (nu0 + n)).sqrt()
        }
    }
}

/// The calibrated airspeed (m/s) and Mach number of a state in air `isa_dev_k` from ISA.
pub(super) fn speeds(state: &[f64; NX], isa_dev_k: f64) -> [f64; 2] {
    [
        speed::tas_to_cas(state[V], state[H], isa_dev_k),
        speed::tas_to_mach(state[V], state[H], isa_dev_k),
    ]
}

/// The speeds the learner predicts at samples `k = 1..=N` of the predicted states (absolute),
/// in its model's air plus the learned offset `offset_k` (`k = 0..=N`; zeros without one).
pub(super) fn predicted(
    model: &VerticalModel,
    states: &[[f64; NX]],
    offset_k: &[f64],
) -> Vec<[f64; 2]> {
    states
        .iter()
        .enumerate()
        .map(|(i, x)| speeds(x, model.params.isa_dev_at(x[X], x[H]) + offset_k[i + 1]))
        .collect()
}

/// The sums of the squared positive prediction errors of the flights so far: what a
/// campaign keeps (and checkpoints) to set its margins.
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedErrors {
    /// The flights whose errors are summed (those flown with a prediction that completed).
    pub flights: usize,
    /// Per sample `k = 1..=N`, the sum over those flights of `max(e, 0)^2` of the CAS (m/s)
    /// and the Mach number.
    pub sums: Vec<[f64; 2]>,
}

impl SpeedErrors {
    /// No flight yet, for `n` samples.
    pub fn new(n: usize) -> Self {
        Self { flights: 0, sums: vec![[0.0; 2]; n] }
    }

    /// Adds a complete flight's errors: its measured states `measured` (`k = 0..=N`) and
    /// reported temperatures (K) against the speeds `predicted` for it (`k = 1..=N`).
    pub(super) fn add(
        &mut self,
        predicted: &[[f64; 2]],
        measured: &[[f64; NX]],
        temperature_k: &[f64],
    ) {
        let flown: Vec<[f64; 2]> = (1..measured.len())
            .map(|k| {
                let (x, t) = (&measured[k], temperature_k[k]);
                speeds(x, t - isa::temperature(x[H], 0.0))
            })
            .collect();
        self.add_speeds(predicted, &flown);
    }

    /// Adds a flight's speeds `flown` against those `predicted` for it (both `k = 1..=N`).
    pub(super) fn add_speeds(&mut self, predicted: &[[f64; 2]], flown: &[[f64; 2]]) {
        for ((sum, predicted), flown) in self.sums.iter_mut().zip(predicted).zip(flown) {
            for i in 0..2 {
                sum[i] += (flown[i] - predicted[i]).max(0.0).powi(2);
            }
        }
        self.flights += 1;
    }

    /// `s_flown(k)` of the CAS (m/s) and the Mach number at samples `k = 1..=N`, pooling
    /// `window` samples either side; zeros before any flight.
    pub(super) fn spreads(&self, window: usize) -> Vec<[f64; 2]> {
        let n = self.sums.len();
        (0..n)
            .map(|k| {
                let (lo, hi) = (k.saturating_sub(window), (k + window).min(n - 1));
                let count = (self.flights * (hi - lo + 1)) as f64;
                std::array::from_fn(|i| {
                    if self.flights == 0 {
                        return 0.0;
                    }
                    let sum: f64 = self.sums[lo..=hi].iter().map(|s| s[i]).sum();
                    (2.0 * sum / count).sqrt()
                })
            })
            .collect()
    }

    /// Whether the state fits a campaign of `n` samples: finite sums `>= 0`.
    pub(super) fn fits(&self, n: usize) -> bool {
        self.sums.len() == n && self.sums.iter().flatten().all(|s| s.is_finite() && *s >= 0.0)
    }
}

/// Averages the tightening `by` of the `V_MO` and `M_MO` rows among `rows` (one entry per
/// row) over the samples within [`WINDOW_S`] of each, among the rows of the same limit:
/// the tightening of a speed row is the learned offset of the air's temperature and the
/// margin, both estimated per sample, while the air and the spread change little over a
/// minute of the climb. Where the plan rides a speed limit the update holds the predicted
/// speed at the tightened limit, so that the estimates' scatter from sample to sample
/// would pass to the thrust (on cold-heavy.toml the learned thrust's total variation on
/// flight 10, 1.99 times the plan's without the average and 1.81 with it, at the same
/// e_w). The other rows are left as they are.
pub(super) fn smooth_along_the_climb(by: &mut [f64], rows: &[LinearConstraint], dt_s: f64) {
    let window = window_samples(dt_s);
    for name in limit_names() {
        let of_limit: Vec<(usize, usize)> = rows
            .iter()
            .enumerate()
            .filter(|(_, row)| row.name == name)
            .map(|(r, row)| (row.k, r))
            .collect();
        let values: Vec<(usize, f64)> = of_limit.iter().map(|&(k, r)| (k, by[r])).collect();
        for &(k, r) in &of_limit {
            let near = values.iter().filter(|(m, _)| m.abs_diff(k) <= window);
            let (sum, count) = near.fold((0.0, 0usize), |(s, c), (_, v)| (s + v, c + 1));
            by[r] = sum / count as f64;
        }
    }
}

/// [`WINDOW_S`] in samples of `dt_s`.
pub(super) fn window_samples(dt_s: f64) -> usize {
    (WINDOW_S / dt_s).round() as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Standard normal draws, Box-Muller on a xorshift generator seeded by `seed` (not 0).
    fn normal_draws(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            let mut uniform = || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64
            };
            let (a, b) = (uniform().max(1e-300), uniform());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        }
    }

    #[test]
    fn the_margin_of_normal_errors_is_z_times_their_standard_deviation() {
        // Errors N(0, sigma^2) on the Mach number and N(0, (10 sigma)^2) on the CAS, drawn by
        // a fixed generator: the upper semi-deviation recovers sigma.
        let (n, flights, sigma) = (40, 200, 0.004);
        let mut errors = SpeedErrors::new(n);
        let mut normal = normal_draws(0x2545_f491_4f6c_dd1d);
        // A state at FL 300 in ISA, and its measured speeds shifted by the draws.
        let x = [240.0, 0.0, 0.0, 9144.0, 6e4];
        let t = isa::temperature(x[H], 0.0);
        let base = speeds(&x, 0.0);
        for _ in 0..flights {
            let predicted: Vec<[f64; 2]> = (0..n)
                .map(|_| [base[0] - 10.0 * sigma * normal(), base[1] - sigma * normal()])
                .collect();
            errors.add(&predicted, &vec![x; n + 1], &vec![t; n + 1]);
        }
        let spreads = errors.spreads(n);
        // 8000 draws: the standard error of s is about 1 / sqrt(2 * 4000) of it.
        for s in &spreads {
            assert!((s[1] / sigma - 1.0).abs() < 0.05, "{s:?}");
            assert!((s[0] / (10.0 * sigma) - 1.0).abs() < 0.05, "{s:?}");
        }
        // Only overspeeds count: errors that are all negative give no margin.
        let mut slow = SpeedErrors::new(n);
        let ahead: Vec<[f64; 2]> = (0..n).map(|_| [base[0] + 1.0, base[1] + 0.01]).collect();
        slow.add(&ahead, &vec![x; n + 1], &vec![t; n + 1]);
        assert!(slow.spreads(3).iter().flatten().all(|s| *s == 0.0));
        assert!(SpeedErrors::new(n).spreads(3).iter().flatten().all(|s| *s == 0.0));
    }

    #[test]
    fn pooling_counts_the_noise_model_as_flights_of_its_spread() {
        // The pooled spread of 2 prior flights and 3 measured ones is that of the 5 flights
        // together, 2 of them scattering as the noise model says: their errors summed by
        // `SpeedErrors` as if they had been flown.
        let (n, a, b) = (12, 0.004, 0.0015);
        let x = [240.0, 0.0, 0.0, 9144.0, 6e4];
        let t = isa::temperature(x[H], 0.0);
        let base = speeds(&x, 0.0);
        // A flight whose every sample is `e` above its prediction (CAS 100 e m/s).
        let flight = |errors: &mut SpeedErrors, e: f64| {
            let predicted: Vec<[f64; 2]> = vec![[base[0] - 100.0 * e, base[1] - e]; n];
            errors.add(&predicted, &vec![x; n + 1], &vec![t; n + 1]);
        };
        let (mut prior, mut flown, mut all) =
            (SpeedErrors::new(n), SpeedErrors::new(n), SpeedErrors::new(n));
        for _ in 0..2 {
            flight(&mut prior, a);
            flight(&mut all, a);
        }
        for _ in 0..3 {
            flight(&mut flown, b);
            flight(&mut all, b);
        }
        let (model, measured, together) = (prior.spreads(2), flown.spreads(2), all.spreads(2));
        for k in 0..n {
            for i in 0..2 {
                let pooled = spread(model[k][i], measured[k][i], 3, Some(2.0));
                assert!((pooled / together[k][i] - 1.0).abs() < 1e-9, "{pooled} {together:?}");
            }
        }
        // No flight yet: the noise model alone; many: the flights'; by default the larger.
        assert_eq!(spread(a, b, 0, Some(2.0)), a);
        // To the bit at any prior weight (reference mode's is a tenth of a flight).
        for nu0 in [0.1, 0.3, 7.0] {
            assert_eq!(spread(a, b, 0, Some(nu0)).to_bits(), a.to_bits(), "{nu0}");
        }
        assert!((spread(a, b, 100_000, Some(2.0)) / b - 1.0).abs() < 1e-4);
        assert_eq!(spread(a, b, 3, None), a);
        assert_eq!(spread(b, a, 3, None), a);
    }

    #[test]
    fn the_predicted_spread_is_the_standard_deviation_of_the_rows_value() {
        // A row on V and h at sample 3 (and a term on sample 4, which is not its own):
        // c^T (P + Omega + M) c against the sample variance of c . x over draws of x with
        // that covariance (P correlated: x = L w, L L^T = P, plus independent Omega and M).
        let row = LinearConstraint {
            name: "Mach <= M_MO",
            k: 3,
            terms: vec![
                (Var::State { k: 3, i: V }, 1.0 / 295.0),
                (Var::State { k: 3, i: H }, 2.0e-5),
                (Var::State { k: 4, i: V }, 7.0),
            ],
            rhs: 0.0,
        };
        let l = [[1.2, 0.0], [30.0, 40.0]];
        let p = faer::Mat::from_fn(NX, NX, |i, j| {
            let at = |i: usize| match i {
                V => Some(0),
                H => Some(1),
                _ => None,
            };
            match (at(i), at(j)) {
                (Some(a), Some(b)) => (0..2).map(|m| l[a][m] * l[b][m]).sum(),
                _ => {
                    if i == j {
                        1.0
                    } else {
                        0.0
                    }
                }
            }
        });
        let omega = [0.2, 0.001, 20.0, 5.0, 5.0];
        let measurement = [1.5, 0.008, 150.0, 40.0, 20.0];
        let spread = predicted_spread(&row, p.as_ref(), &omega, &measurement);
        let mut normal = normal_draws(0x9e37_79b9_7f4a_7c15);
        let draws = 40_000;
        let values: Vec<f64> = (0..draws)
            .map(|_| {
                let (w0, w1) = (normal(), normal());
                let v = l[0][0] * w0 + omega[V] * normal() + measurement[V] * normal();
                let h =
                    l[1][0] * w0 + l[1][1] * w1 + omega[H] * normal() + measurement[H] * normal();
                v / 295.0 + 2.0e-5 * h
            })
            .collect();
        let sample = (values.iter().map(|v| v * v).sum::<f64>() / draws as f64).sqrt();
        // The standard error of a standard deviation from n draws is 1 / sqrt(2 n) of it.
        assert!(
            (spread / sample - 1.0).abs() < 5.0 / (2.0 * draws as f64).sqrt(),
            "{spread} {sample}"
        );
    }

    #[test]
    fn a_speed_rows_tightening_is_averaged_over_its_own_limits_rows_within_the_window() {
        // Rows of M_MO at k = 1..=40 and of V_MO at k = 5..=9, interleaved with rows of
        // another limit, each tightened by its own value: each speed row takes the mean of
        // its limit's rows within 30 s (15 samples at 2 s); the others keep theirs.
        let [cas, mach] = limit_names();
        let mut rows = Vec::new();
        let mut by = Vec::new();
        for k in 1..=40usize {
            let row = |name, rhs| LinearConstraint { name, k, terms: Vec::new(), rhs };
            rows.push(row(mach, 0.0));
            by.push(0.001 * (k as f64).sin());
            rows.push(row("C_L_max", 0.0));
            by.push(7.0 + k as f64);
            if (5..=9).contains(&k) {
                rows.push(row(cas, 0.0));
                by.push(k as f64);
            }
        }
        let before = by.clone();
        smooth_along_the_climb(&mut by, &rows, 2.0);
        for (r, row) in rows.iter().enumerate() {
            let same: Vec<f64> = rows
                .iter()
                .zip(&before)
                .filter(|(other, _)| other.name == row.name && other.k.abs_diff(row.k) <= 15)
                .map(|(_, &v)| v)
                .collect();
            let expected = if row.name == mach || row.name == cas {
                same.iter().sum::<f64>() / same.len() as f64
            } else {
                before[r]
            };
            assert!((by[r] - expected).abs() <= 1e-15 * expected.abs().max(1.0), "row {r}");
        }
        // The V_MO rows are all within the window of each other: each takes their mean, 7.
        assert!(rows.iter().zip(&by).filter(|(row, _)| row.name == cas).all(|(_, &v)| v == 7.0));
    }

    #[test]
    fn the_window_pools_its_neighbours_only() {
        let x = [240.0, 0.0, 0.0, 9144.0, 6e4];
        let t = isa::temperature(x[H], 0.0);
        let base = speeds(&x, 0.0);
        // One error of 0.01 Mach at sample 10 (k = 11) of 30.
        let predicted: Vec<[f64; 2]> =
            (0..30).map(|k| if k == 10 { [base[0], base[1] - 0.01] } else { base }).collect();
        let mut errors = SpeedErrors::new(30);
        errors.add(&predicted, &vec![x; 31], &vec![t; 31]);
        let spreads = errors.spreads(2);
        // Within two samples: 5 samples pooled, sqrt(2 * 1e-4 / 5).
        for (k, m) in spreads.iter().enumerate() {
            let expected = if (8..=12).contains(&k) { (2.0e-4_f64 / 5.0).sqrt() } else { 0.0 };
            assert!((m[1] - expected).abs() < 1e-12, "sample {k}: {m:?}");
            assert!(m[0].abs() < 1e-9, "sample {k}: {m:?}");
        }
    }
}
