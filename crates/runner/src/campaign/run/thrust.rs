//! The engine's maximum climb thrust where the flights met it (`learning.thrust_limit =
//! "learned"`): the envelope's thrust rows of the learner's model tightened to what the true
//! engine gave where it clipped.
//!
//! The learner's rows bound the thrust by its model's maximum climb thrust (BADA's, at the
//! state and the air). A true engine with less (another aircraft, an older engine) clips the
//! command at its own maximum, and the update, which does not know that, keeps asking for
//! the thrust it does not have: its prediction counts on it, and the flight falls short of
//! it. Where a flight saturated at maximum climb thrust, the engine reports the maximum it
//! clipped to, as a FADEC knows its climb rating ([`ilc_sim::Flight::rated_max_thrust_n`];
//! with a spool lag the thrust it applied there, [`ilc_sim::Flight::applied_inputs`], lags
//! it). The learner keeps it per sample as the ratio
//! `rho(k) = T_rated(k) / T_max,model(x_meas(k), dT(k))` to its model's maximum at the
//! measured state, in the air its thrust rows take (so that the climb's altitude and speed
//! do not enter it): with `learning.air_temperature = "measured"` the air the flight
//! measured, `dT_meas(k)`, so that the day's temperature does not enter it either (the rows
//! take the learned mean of that air); with `"model"` the model's own air, in which the rows
//! then bound the thrust, so that the ratio holds what the model's air gets wrong about the
//! maximum. The latest flight's ratio replaces an earlier one's. A flight that applied more
//! at a sample with a known ratio without clipping raises it to that: the engine gave at
//! least that much.
//!
//! At the next update each upper thrust row at input sample `k` is tightened to
//! `rho_hat(k) T_max,model(x*(k))` in the learner's air (at the reference's state: the row
//! keeps the model's gradient), `rho_hat(k)` the mean of the known
//! ratios within [`super::margin::WINDOW_S`] of `k` (the ratio of two engines' maxima
//! changes little over a minute of the climb), at most 1: the rows are only ever tightened,
//! and only near where the engine clipped. Elsewhere the model's maximum stands, and where
//! a later flight clips, that is learned too.

use super::margin::window_samples;
use ilc_atmosphere::isa;
use ilc_dynamics::VerticalModel;
use ilc_dynamics::vertical::{H, NX, THRUST, V, X};
use ilc_envelope::Limit;
use ilc_sim::Flight;
use ilc_update::LinearConstraint;

/// The name of the rows this tightens: the upper thrust limit's.
pub(super) fn limit_name() -> &'static str {
    Limit::ThrustMaxClimb(1.0).name()
}

/// What the flights showed of the true engine's maximum climb thrust: what a campaign keeps
/// (and checkpoints) to tighten its thrust rows.
#[derive(Clone, Debug, PartialEq)]
pub struct ThrustLimits {
    /// Per input sample `k = 0..N-1`, the true maximum over the model's (`rho(k)`, the
    /// module's doc), `NaN` where no flight has clipped.
    pub ratios: Vec<f64>,
}

impl ThrustLimits {
    /// Nothing seen yet, for `n` input samples.
    pub fn new(n: usize) -> Self {
        Self { ratios: vec![f64::NAN; n] }
    }

    /// Learns from `flight` (complete or not: the samples it flew) of the aircraft whose
    /// learner's model is `model`, normalised in the air the flight measured
    /// (`measured_air`) or in the model's own.
    pub(super) fn observe(&mut self, model: &VerticalModel, flight: &Flight, measured_air: bool) {
        let flown = flight.applied_inputs.len().min(self.ratios.len());
        for k in 0..flown {
            let x = &flight.measured[k];
            let air = if measured_air {
                flight.measured_temperature_k[k] - isa::temperature(x[H], 0.0)
            } else {
                model.params.isa_dev_at(x[X], x[H])
            };
            let rated = flight.rated_max_thrust_n.get(k).copied().flatten();
            let thrust = rated.unwrap_or(flight.applied_inputs[k][THRUST]);
            let ratio = thrust / model.aircraft.thrust_max_climb(x[H], x[V], air);
            // What `fits` keeps: a positive, finite ratio (a model's maximum of zero or less,
            // far above the climb, shows nothing).
            if !(ratio.is_finite() && ratio > 0.0) {
                continue;
            }
            // A clip shows the maximum; without one the engine gave at least what it applied
            // (an unknown ratio, NaN, stays unknown: the comparison is false).
            let known = &mut self.ratios[k];
            if rated.is_some() || ratio > *known {
                *known = ratio;
            }
        }
    }

    /// `rho_hat(k)` at input sample `k`: the mean of the known ratios within `window` samples,
    /// at most 1; `None` where none is known.
    pub(super) fn ratio_near(&self, k: usize, window: usize) -> Option<f64> {
        let n = self.ratios.len();
        if k >= n {
            return None;
        }
        let (lo, hi) = (k.saturating_sub(window), (k + window).min(n - 1));
        let known = self.ratios[lo..=hi].iter().filter(|r| r.is_finite());
        let (sum, count) = known.fold((0.0, 0usize), |(s, c), r| (s + r, c + 1));
        (count > 0).then(|| (sum / count as f64).min(1.0))
    }

    /// Whether the state fits a campaign of `n` input samples: finite ratios `> 0` or `NaN`.
    pub(super) fn fits(&self, n: usize) -> bool {
        self.ratios.len() == n
            && self.ratios.iter().all(|r| r.is_nan() || (r.is_finite() && *r > 0.0))
    }

    /// The state for a campaign of `n` samples: the ratios of samples `k < n` kept, nothing
    /// known beyond (another aircraft's longer climb).
    pub(super) fn resized(&self, n: usize) -> Self {
        let mut ratios = self.ratios.clone();
        ratios.resize(n, f64::NAN);
        Self { ratios }
    }
}

/// How much each of `rows` tightens (one entry per row, zero but for the upper thrust rows):
/// a thrust row at input sample `k` from its model's bound `f T_max,model(x*(k))` (`f` the
/// learner's fraction of maximum climb thrust) down to `rho_hat(k) T_max,model(x*(k))`,
/// where that is lower. `states` are the reference's `x*(0..=N)`, `isa_dev_k(k)` the air's
/// temperature deviation the learner takes at sample `k` (its model's plus the learned
/// offset), `fraction` the learner's `f`.
pub(super) fn tightening(
    limits: &ThrustLimits,
    model: &VerticalModel,
    rows: &[LinearConstraint],
    states: &[[f64; NX]],
    isa_dev_k: impl Fn(usize) -> f64,
    fraction: f64,
    dt_s: f64,
) -> Vec<f64> {
    let window = window_samples(dt_s);
    rows.iter()
        .map(|row| {
            if row.name != limit_name() {
                return 0.0;
            }
            let Some(rho) = limits.ratio_near(row.k, window) else { return 0.0 };
            let x = &states[row.k];
            let max = model.aircraft.thrust_max_climb(x[H], x[V], isa_dev_k(row.k));
            ((fraction - rho) * max).max(0.0)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use ilc_dynamics::{Discretization, ModelParameters};
    use ilc_sim::{NoiseSettings, Scenario, Simulator, TruthEffects};
    use ilc_update::Var;

    /// The bundled A320 with its maximum climb thrust scaled by `factor` (`C_Tc1`, which
    /// scales it at every altitude, speed and temperature).
    fn engine(factor: f64) -> ilc_bada::Aircraft {
        let mut aircraft = ilc_bada::bundled::open_a320().expect("bundled");
        aircraft.opf.thrust.ctc[0] *= factor;
        aircraft
    }

    /// A noise-free flight of 40 samples of `aircraft` on a day [`DAY_K`] above ISA (above
    /// the A320's `C_Tc4` of 15 K, so that the day lowers the maximum climb thrust), its
    /// engine lagging by realistic.toml's spool time constant (2 s), commanding `thrust(k)` N.
    fn flight(aircraft: ilc_bada::Aircraft, thrust: impl Fn(usize) -> f64) -> Flight {
        let truth = ModelParameters { isa_dev_k: DAY_K, ..ModelParameters::nominal() };
        let scenario = Scenario { truth, noise: NoiseSettings::none() };
        let lag = TruthEffects { spool_time_constant_s: 2.0, ..TruthEffects::none() };
        let sim = Simulator::new(aircraft, scenario, Discretization::new(2.0))
            .and_then(|sim| sim.with_effects(lag))
            .expect("valid");
        let inputs: Vec<[f64; 2]> = (0..40).map(|k| [thrust(k), 0.45]).collect();
        let x0 = [150.0, 0.05, 0.0, 1000.0, 64_000.0];
        let flight = sim.fly(&x0, &inputs, 11);
        assert!(flight.stopped.is_none() && flight.applied_inputs.len() == 40, "{flight:?}");
        flight
    }

    /// The flights' day, K above ISA.
    const DAY_K: f64 = 25.0;

    /// The learner's model: the bundled A320 in ISA (the flights' day is warmer).
    fn model() -> VerticalModel {
        VerticalModel::new(engine(1.0), ModelParameters::nominal())
    }

    #[test]
    fn a_clipped_engine_shows_its_maximum_over_the_models_in_the_air_it_flew() {
        // An engine with 90 % of the model's maximum, commanded far above it over samples
        // 10-19: the ratio there is 0.9 whatever the altitude, speed and day; no ratio where
        // it did not clip.
        let mut limits = ThrustLimits::new(40);
        let weak = flight(engine(0.9), |k| if (10..20).contains(&k) { 400e3 } else { 60e3 });
        limits.observe(&model(), &weak, true);
        // The engine reports its rating: the thrust it applied at the clip's first sample
        // lags it.
        let rated = weak.rated_max_thrust_n[10].expect("clipped");
        assert!(weak.applied_inputs[10][THRUST] < 0.99 * rated, "{weak:?}");
        for (k, r) in limits.ratios.iter().enumerate() {
            if (10..20).contains(&k) {
                assert!((r - 0.9).abs() < 1e-12, "sample {k}: {r}");
            } else {
                assert!(r.is_nan(), "sample {k}: {r}");
            }
        }
        // Normalised in the model's ISA instead (`learning.air_temperature = "model"`), the
        // ratio also holds what the day takes off the maximum: BADA's 1 - C_Tc5 (dT - C_Tc4)
        // with the A320's C_Tc4 = 15 K and C_Tc5 = 0.006 / K.
        let mut in_isa = ThrustLimits::new(40);
        in_isa.observe(&model(), &weak, false);
        let day = 1.0 - 0.006 * (DAY_K - 15.0);
        for k in 10..20 {
            assert!((in_isa.ratios[k] - 0.9 * day).abs() < 1e-12, "sample {k}");
        }
        // A later, stronger engine that gives about 95 % of the model's maximum without
        // clipping raises the known ratios to what it gave, and leaves the unknown ones
        // unknown; a flight below them changes nothing.
        let model = model();
        let at = |f: &Flight, k: usize| {
            let (x, t) = (&f.measured[k], f.measured_temperature_k[k]);
            model.aircraft.thrust_max_climb(x[H], x[V], t - isa::temperature(x[H], 0.0))
        };
        let probe = flight(engine(1.0), |_| 60e3);
        let target: Vec<f64> = (0..40).map(|k| 0.95 * at(&probe, k)).collect();
        let strong = flight(engine(1.2), |k| target[k]);
        assert!(strong.rated_max_thrust_n.iter().all(Option::is_none));
        let before = limits.clone();
        limits.observe(&model, &strong, true);
        for k in 0..40 {
            let applied = strong.applied_inputs[k][THRUST] / at(&strong, k);
            if (10..20).contains(&k) {
                assert!((limits.ratios[k] - applied).abs() < 1e-12, "sample {k}");
                assert!(applied > 0.9, "sample {k}: {applied}");
            } else {
                assert!(limits.ratios[k].is_nan(), "sample {k}");
            }
        }
        let low = flight(engine(1.0), |_| 60e3);
        limits.observe(&model, &low, true);
        assert_eq!(limits.ratios.iter().map(|r| r.to_bits()).collect::<Vec<_>>(), {
            let mut again = before.clone();
            again.observe(&model, &strong, true);
            again.ratios.iter().map(|r| r.to_bits()).collect::<Vec<_>>()
        });
        // A clip replaces a known ratio, lower or not.
        limits.observe(&model, &weak, true);
        assert!((limits.ratios[12] - 0.9).abs() < 1e-12);
    }

    #[test]
    fn thrust_rows_tighten_to_the_learned_maximum_near_where_it_was_seen() {
        // Ratios known at samples 20-22 only: 0.8, 0.9 and 0.85. The thrust rows
        // within 30 s (15 samples at 2 s) take their mean, 0.85, times the model's maximum at
        // the row's state in the learner's air; the others and rows of other limits none.
        let mut limits = ThrustLimits::new(60);
        limits.ratios[20] = 0.8;
        limits.ratios[21] = 0.9;
        limits.ratios[22] = 0.85;
        let states: Vec<[f64; NX]> = (0..=60)
            .map(|k| [140.0 + k as f64, 0.05, 0.0, 800.0 + 60.0 * k as f64, 6.4e4])
            .collect();
        let mut rows = Vec::new();
        for k in 0..60 {
            let terms = vec![(Var::Input { k, i: THRUST }, 1.0)];
            rows.push(LinearConstraint { name: limit_name(), k, terms: terms.clone(), rhs: 0.0 });
            rows.push(LinearConstraint { name: "thrust >= idle", k, terms, rhs: 0.0 });
        }
        let model = model();
        // An air above C_Tc4, where the temperature lowers the maximum.
        let air = |k: usize| 20.0 + 0.01 * k as f64;
        let by = tightening(&limits, &model, &rows, &states, air, 1.0, 2.0);
        for (row, by) in rows.iter().zip(&by) {
            let near = (5..=37).contains(&row.k);
            if row.name != limit_name() || !near {
                assert_eq!(*by, 0.0, "row {} at {}", row.name, row.k);
                continue;
            }
            // The known ratios within 15 samples of the row's.
            let known: Vec<f64> = [(20, 0.8), (21, 0.9), (22, 0.85)]
                .iter()
                .filter(|(m, _)| row.k.abs_diff(*m) <= 15)
                .map(|(_, r)| *r)
                .collect();
            let rho = known.iter().sum::<f64>() / known.len() as f64;
            let x = &states[row.k];
            let max = model.aircraft.thrust_max_climb(x[H], x[V], air(row.k));
            assert!((by - (1.0 - rho) * max).abs() < 1e-9 * max, "row at {}: {by}", row.k);
        }
        // A learner already below the learned maximum (fraction 0.8) is not tightened.
        assert!(
            tightening(&limits, &model, &rows, &states, air, 0.8, 2.0).iter().all(|b| *b == 0.0)
        );
        limits.ratios[21] = 1.3;
        limits.ratios[20] = 1.2;
        limits.ratios[22] = 1.1;
        // Ratios above 1 (a mean of 1.1-1.3 near them) never loosen a row, and tighten one
        // allowed more than the model's maximum (fraction 1.2) to that maximum: the mean is
        // capped at 1 (uncapped it would leave the rows near all three, mean 1.2, as they are).
        assert!(
            tightening(&limits, &model, &rows, &states, air, 1.0, 2.0).iter().all(|b| *b == 0.0)
        );
        let above = tightening(&limits, &model, &rows, &states, air, 1.2, 2.0);
        for (row, by) in rows.iter().zip(&above) {
            let x = &states[row.k];
            let max = model.aircraft.thrust_max_climb(x[H], x[V], air(row.k));
            let near = row.name == limit_name() && (5..=37).contains(&row.k);
            let expected = if near { 0.2 * max } else { 0.0 };
            assert!((by - expected).abs() < 1e-9 * max, "row {} at {}: {by}", row.name, row.k);
        }
    }

    #[test]
    fn the_state_fits_its_campaign_and_carries_to_another_climb() {
        let mut limits = ThrustLimits::new(5);
        assert!(limits.fits(5) && !limits.fits(6));
        limits.ratios[3] = 0.9;
        let longer = limits.resized(7);
        assert_eq!(longer.ratios[3], 0.9);
        assert!(longer.ratios[5].is_nan() && longer.ratios[6].is_nan());
        assert_eq!(limits.resized(3).ratios.len(), 3);
        limits.ratios[1] = -0.2;
        assert!(!limits.fits(5));
        limits.ratios[1] = f64::INFINITY;
        assert!(!limits.fits(5));
    }
}
