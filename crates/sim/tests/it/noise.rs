//! The noise against its configured statistics. Every check is seeded, so it is
//! deterministic; each tolerance is five standard errors of the estimator at the sample size
//! used, so a correct implementation passes for all but a vanishing fraction of seeds.

use crate::{reference, simulator};
use ilc_dynamics::ModelParameters;
use ilc_sim::{Flight, NoiseSettings, flight_seed};

/// Mean, standard deviation about zero (the true mean) and lag-1 autocorrelation about zero
/// of sequences, pooling the lag-1 products within each sequence only.
fn moments(sequences: &[Vec<f64>]) -> (f64, f64, f64, usize) {
    let n: usize = sequences.iter().map(Vec::len).sum();
    let sum: f64 = sequences.iter().flatten().sum();
    let squares: f64 = sequences.iter().flatten().map(|v| v * v).sum();
    let lagged: f64 =
        sequences.iter().map(|s| s.windows(2).map(|w| w[0] * w[1]).sum::<f64>()).sum();
    let pairs: usize = sequences.iter().map(|s| s.len().saturating_sub(1)).sum();
    let variance = squares / n as f64;
    (sum / n as f64, variance.sqrt(), (lagged / pairs as f64) / variance, n)
}

fn flights(noise: &NoiseSettings, count: usize, samples: usize, campaign: u64) -> Vec<Flight> {
    let reference = reference();
    let sim = simulator(&reference, ModelParameters::nominal(), noise.clone());
    (0..count)
        .map(|j| {
            let flight = sim.fly(
                &reference.states[0],
                &reference.inputs[..samples],
                flight_seed(campaign, j),
            );
            assert!(flight.completed(), "flight {j}: {:?}", flight.stopped);
            flight
        })
        .collect()
}

#[test]
fn measurement_noise_has_the_configured_std_zero_mean_and_no_memory() {
    let std = [0.5, 1e-3, 10.0, 5.0, 20.0];
    let noise = NoiseSettings { measurement_std: std, ..NoiseSettings::none() };
    let flown = flights(&noise, 40, 300, 11);
    for (i, &sigma) in std.iter().enumerate() {
        let sequences: Vec<Vec<f64>> = flown
            .iter()
            .map(|f| f.measured.iter().zip(&f.states).map(|(y, x)| y[i] - x[i]).collect())
            .collect();
        let (mean, sample_std, lag1, n) = moments(&sequences);
        assert_eq!(n, 40 * 301);
        // n s^2 / sigma^2 is chi-square with n degrees of freedom (mean known): the relative
        // standard error of s is 1 / sqrt(2 n) = 0.0064, of the mean sigma / sqrt(n), and of
        // a white sequence's lag-1 autocorrelation 1 / sqrt(n) = 0.0091.
        let n = n as f64;
        assert!(
            (sample_std / sigma - 1.0).abs() < 5.0 / (2.0 * n).sqrt(),
            "state {i}: s = {sample_std}"
        );
        assert!(mean.abs() < 5.0 * sigma / n.sqrt(), "state {i}: mean = {mean}");
        assert!(lag1.abs() < 5.0 / n.sqrt(), "state {i}: lag-1 = {lag1}");
    }
}

#[test]
fn the_reported_temperature_is_the_true_airs_with_the_configured_error_and_no_memory() {
    let sigma = 0.5;
    // A flight's own temperature deviation varies too: the report follows the true air.
    let noise =
        NoiseSettings { temperature_std_k: sigma, isa_dev_std_k: 3.0, ..NoiseSettings::none() };
    let flown = flights(&noise, 40, 300, 13);
    let sequences: Vec<Vec<f64>> = flown
        .iter()
        .map(|f| {
            assert_eq!(f.measured_temperature_k.len(), f.states.len());
            f.measured_temperature_k
                .iter()
                .zip(&f.states)
                .zip(&f.isa_dev_k)
                .map(|((t, x), dev)| {
                    // ISA's temperature at the true pressure altitude (below the tropopause).
                    t - (288.15 - 0.0065 * x[3] + dev)
                })
                .collect()
        })
        .collect();
    let (mean, sample_std, lag1, n) = moments(&sequences);
    assert_eq!(n, 40 * 301);
    let n = n as f64;
    assert!((sample_std / sigma - 1.0).abs() < 5.0 / (2.0 * n).sqrt(), "s = {sample_std}");
    assert!(mean.abs() < 5.0 * sigma / n.sqrt(), "mean = {mean}");
    assert!(lag1.abs() < 5.0 / n.sqrt(), "lag-1 = {lag1}");
    // Its own generator: the states and their measurements are those of a flight without it.
    let without = flights(&NoiseSettings { temperature_std_k: 0.0, ..noise }, 2, 300, 13);
    assert_eq!(without[1].states, flown[1].states);
    assert_eq!(without[1].measured, flown[1].measured);
}

#[test]
fn gauss_markov_gust_has_the_stationary_std_and_lag_one_correlation() {
    let (sigma_a, sigma_q, tau_s, dt_s) = (0.05, 2e-4, 10.0, 1.0);
    let noise = NoiseSettings {
        gust_accel_std_m_s2: sigma_a,
        gust_turn_std_rad_s: sigma_q,
        gust_time_constant_s: tau_s,
        ..NoiseSettings::none()
    };
    let flown = flights(&noise, 200, 300, 12);
    let phi = f64::exp(-dt_s / tau_s);
    for (channel, sigma) in [(0, sigma_a), (1, sigma_q)] {
        let sequences: Vec<Vec<f64>> =
            flown.iter().map(|f| f.gusts.iter().map(|g| g[channel]).collect()).collect();
        let (mean, sample_std, lag1, n) = moments(&sequences);
        let n = n as f64;
        // For an AR(1) sequence with coefficient phi the estimators decorrelate slowly: the
        // variance of the mean square is (2 sigma^4 / n) (1 + phi^2) / (1 - phi^2), so s has
        // a relative standard error of sqrt((1 + phi^2) / (2 n (1 - phi^2))) = 0.0091 at
        // n = 60 000; the mean has sigma sqrt((1 + phi) / (n (1 - phi))) = 0.018 sigma; the
        // lag-1 autocorrelation sqrt((1 - phi^2) / n) = 0.0017 (Bartlett). Each flight starts
        // in the stationary distribution, so pooling flights adds no start-up transient.
        let s_err = ((1.0 + phi * phi) / (2.0 * n * (1.0 - phi * phi))).sqrt();
        let mean_err = sigma * ((1.0 + phi) / (n * (1.0 - phi))).sqrt();
        let lag_err = ((1.0 - phi * phi) / n).sqrt();
        assert!(
            (sample_std / sigma - 1.0).abs() < 5.0 * s_err,
            "channel {channel}: s = {sample_std}"
        );
        assert!(mean.abs() < 5.0 * mean_err, "channel {channel}: mean = {mean}");
        assert!((lag1 - phi).abs() < 5.0 * lag_err, "channel {channel}: lag-1 = {lag1} vs {phi}");
    }
}

#[test]
fn white_gust_has_the_std_and_no_memory() {
    let noise = NoiseSettings { gust_accel_std_m_s2: 0.1, ..NoiseSettings::none() };
    let flown = flights(&noise, 40, 300, 13);
    let sequences: Vec<Vec<f64>> =
        flown.iter().map(|f| f.gusts.iter().map(|g| g[0]).collect()).collect();
    let (mean, sample_std, lag1, n) = moments(&sequences);
    let n = n as f64;
    // Independent draws: the chi-square and white-sequence errors of the measurement test.
    assert!((sample_std / 0.1 - 1.0).abs() < 5.0 / (2.0 * n).sqrt(), "s = {sample_std}");
    assert!(mean.abs() < 5.0 * 0.1 / n.sqrt(), "mean = {mean}");
    assert!(lag1.abs() < 5.0 / n.sqrt(), "lag-1 = {lag1}");
    assert!(flown.iter().all(|f| f.gusts.iter().all(|g| g[1] == 0.0)));
}

#[test]
fn per_flight_atmosphere_varies_about_the_scenario() {
    let reference = reference();
    let truth = ModelParameters { isa_dev_k: 5.0, ..ModelParameters::nominal() };
    let noise = NoiseSettings { isa_dev_std_k: 3.0, wind_scale_std: 0.2, ..NoiseSettings::none() };
    let sim = simulator(&reference, truth, noise);
    // One sample per flight is enough: the draws happen before the first step.
    let conditions: Vec<_> = (0..4000)
        .map(|j| {
            sim.fly(&reference.states[0], &reference.inputs[..1], flight_seed(14, j)).conditions
        })
        .collect();
    let n = conditions.len() as f64;
    let stats = |values: Vec<f64>, center: f64| {
        let mean = values.iter().sum::<f64>() / n;
        let std = (values.iter().map(|v| (v - center).powi(2)).sum::<f64>() / n).sqrt();
        (mean, std)
    };
    let (dev_mean, dev_std) = stats(conditions.iter().map(|c| c.isa_dev_k).collect(), 5.0);
    let (scale_mean, scale_std) = stats(conditions.iter().map(|c| c.wind_scale).collect(), 1.0);
    // Chi-square again: relative error of s 1 / sqrt(2 n) = 0.011, of the mean 1 / sqrt(n).
    assert!((dev_std / 3.0 - 1.0).abs() < 5.0 / (2.0 * n).sqrt(), "dT std {dev_std}");
    assert!((dev_mean - 5.0).abs() < 5.0 * 3.0 / n.sqrt(), "dT mean {dev_mean}");
    assert!((scale_std / 0.2 - 1.0).abs() < 5.0 / (2.0 * n).sqrt(), "scale std {scale_std}");
    assert!((scale_mean - 1.0).abs() < 5.0 * 0.2 / n.sqrt(), "scale mean {scale_mean}");
    // The two draws are independent: their correlation has standard error 1 / sqrt(n).
    let corr = conditions.iter().map(|c| (c.isa_dev_k - 5.0) * (c.wind_scale - 1.0)).sum::<f64>()
        / (n * 3.0 * 0.2);
    assert!(corr.abs() < 5.0 / n.sqrt(), "correlation {corr}");
}

#[test]
fn the_gate_state_varies_about_the_planned_one_with_the_configured_std() {
    let reference = reference();
    let std = [2.5, 5e-3, 300.0, 30.0, 300.0];
    let truth = ModelParameters { mass_offset_kg: 1000.0, ..ModelParameters::nominal() };
    let noise = NoiseSettings { initial_state_std: std, ..NoiseSettings::none() };
    let sim = simulator(&reference, truth, noise);
    let mut planned = reference.states[0];
    planned[4] += 1000.0;
    let deviations: Vec<[f64; 5]> = (0..4000)
        .map(|j| {
            let gate = sim.gate(&reference.states[0], flight_seed(15, j));
            // No measurement noise: the gate is measured exactly.
            assert_eq!(gate.measured, gate.state);
            std::array::from_fn(|i| gate.state[i] - planned[i])
        })
        .collect();
    let n = deviations.len() as f64;
    for (i, &sigma) in std.iter().enumerate() {
        let mean = deviations.iter().map(|d| d[i]).sum::<f64>() / n;
        let s = (deviations.iter().map(|d| d[i] * d[i]).sum::<f64>() / n).sqrt();
        // The chi-square errors of the measurement test: 1 / sqrt(2 n) relative for s,
        // sigma / sqrt(n) for the mean.
        assert!((s / sigma - 1.0).abs() < 5.0 / (2.0 * n).sqrt(), "state {i}: s = {s}");
        assert!(mean.abs() < 5.0 * sigma / n.sqrt(), "state {i}: mean = {mean}");
    }
    // The states draw independently: each correlation has standard error 1 / sqrt(n).
    for a in 0..5 {
        for b in a + 1..5 {
            let corr = deviations.iter().map(|d| d[a] * d[b]).sum::<f64>() / (n * std[a] * std[b]);
            assert!(corr.abs() < 5.0 / n.sqrt(), "states {a}, {b}: correlation {corr}");
        }
    }
}

#[test]
fn the_reported_wind_is_the_true_winds_north_and_east_with_the_configured_error() {
    use ilc_atmosphere::wind::{ProfileRow, WindModel, WindProfile};
    use ilc_dynamics::{Course, RouteLeg};
    use ilc_sim::{Feedforward, FlightDrift};
    // A wind of 30 m/s from 250 deg at every altitude, on a route that turns from 120 deg
    // to 10 deg at 8 km: what the aircraft reports does not depend on its course. The
    // flight's wind is 1.1 times the field's, and the drift veers it by 7 deg.
    let (speed, from_deg, scale, veer_deg) = (30.0, 250.0_f64, 1.1, 7.0_f64);
    let wind = WindProfile::new(&[ProfileRow {
        alt_m: 0.0,
        speed_m_s: speed,
        from_direction_rad: from_deg.to_radians(),
    }])
    .expect("a wind");
    let legs = [
        RouteLeg { start_m: 0.0, course_rad: 120f64.to_radians() },
        RouteLeg { start_m: 8000.0, course_rad: 10f64.to_radians() },
    ];
    let truth = ModelParameters {
        wind: WindModel::Profile(wind),
        course: Course::route(&legs).expect("a route"),
        ..ModelParameters::nominal()
    };
    let reference = reference();
    let fly = |sigma: f64| {
        let noise = NoiseSettings { wind_std_m_s: sigma, ..NoiseSettings::none() };
        let sim = simulator(&reference, truth.clone(), noise);
        let drift = FlightDrift {
            wind_scale: scale,
            wind_direction_rad: veer_deg.to_radians(),
            ..FlightDrift::NONE
        };
        let inputs = &reference.inputs[..300];
        let flight =
            sim.fly_drifted(&reference.states[0], 300, &mut Feedforward(inputs), 5, &drift);
        assert!(flight.completed(), "{:?}", flight.stopped);
        assert!(flight.states[300][2] > 8000.0, "the flight flies both legs");
        flight
    };
    // It blows towards 250 + 7 + 180 deg.
    let towards = (from_deg + veer_deg).to_radians();
    let expected = [-scale * speed * towards.cos(), -scale * speed * towards.sin()];
    let quiet = fly(0.0);
    assert_eq!(quiet.measured_wind_m_s.len(), quiet.states.len());
    for (k, w) in quiet.measured_wind_m_s.iter().enumerate() {
        for i in 0..2 {
            assert!((w[i] - expected[i]).abs() < 1e-9, "sample {k}: {w:?} vs {expected:?}");
        }
    }
    let sigma = 2.0;
    let noisy = fly(sigma);
    let sequences: Vec<Vec<f64>> = (0..2)
        .map(|i| noisy.measured_wind_m_s.iter().map(|w| w[i] - expected[i]).collect())
        .collect();
    let (mean, sample_std, lag1, n) = moments(&sequences);
    let n = n as f64;
    assert!((sample_std / sigma - 1.0).abs() < 5.0 / (2.0 * n).sqrt(), "s = {sample_std}");
    assert!(mean.abs() < 5.0 * sigma / n.sqrt(), "mean = {mean}");
    assert!(lag1.abs() < 5.0 / n.sqrt(), "lag-1 = {lag1}");
    // Its own generator: the flight is the quiet one's.
    assert_eq!(noisy.states, quiet.states);
    assert_eq!(noisy.measured, quiet.measured);
}
