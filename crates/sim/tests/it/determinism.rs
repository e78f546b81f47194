//! Seeds: the same seed gives the same flight bit for bit, different seeds different noise,
//! one seed per flight, and each noise source its own stream.

use crate::{reference, simulator};
use approx::assert_relative_eq;
use ilc_atmosphere::wind::{BoundaryLayerLaw, BoundaryLayerWind, WindModel};
use ilc_dynamics::{Course, ModelParameters};
use ilc_sim::{Flight, NoiseSettings, flight_seed};
use std::collections::HashSet;

fn all_noise() -> NoiseSettings {
    NoiseSettings {
        gust_accel_std_m_s2: 0.05,
        gust_turn_std_rad_s: 2e-4,
        gust_time_constant_s: 5.0,
        measurement_std: [0.5, 1e-3, 10.0, 5.0, 20.0],
        isa_dev_std_k: 2.0,
        wind_scale_std: 0.1,
        initial_state_std: [2.0, 4e-3, 300.0, 30.0, 300.0],
        temperature_std_k: 0.5,
        wind_std_m_s: 2.0,
    }
}

fn windy_truth() -> ModelParameters {
    let law = BoundaryLayerLaw::PowerLaw { exponent: 1.0 / 7.0 };
    let wind = BoundaryLayerWind::new(law, 8.0, 10.0, 600.0, 5000.0, 0.3).expect("valid wind");
    ModelParameters {
        drag_factor: 1.05,
        isa_dev_k: 8.0,
        wind: WindModel::BoundaryLayer(wind),
        course: Course::Fixed(2.5),
        ..ModelParameters::nominal()
    }
}

/// Every number of a flight but its reported wind (see [`bits_with_wind`]).
fn bits(flight: &Flight) -> Vec<u64> {
    let rows = flight.states.iter().chain(&flight.measured).flat_map(|x| x.map(f64::to_bits));
    let inputs =
        flight.applied_inputs.iter().chain(&flight.gusts).flat_map(|u| u.map(f64::to_bits));
    rows.chain(inputs)
        .chain(flight.measured_temperature_k.iter().map(|t| t.to_bits()))
        .chain([flight.conditions.isa_dev_k.to_bits(), flight.conditions.wind_scale.to_bits()])
        .collect()
}

/// Every number of a flight, its reported wind too (the wind of the aircraft's own track:
/// a flight on a turned course reports another).
fn bits_with_wind(flight: &Flight) -> Vec<u64> {
    let wind = flight.measured_wind_m_s.iter().flat_map(|w| w.map(f64::to_bits));
    bits(flight).into_iter().chain(wind).collect()
}

#[test]
fn the_same_seed_gives_the_same_flight_and_another_seed_another() {
    let reference = reference();
    let sim = simulator(&reference, windy_truth(), all_noise());
    let fly = |seed| sim.fly(&reference.states[0], &reference.inputs, seed);
    let (a, b, c) = (fly(flight_seed(5, 0)), fly(flight_seed(5, 0)), fly(flight_seed(5, 1)));
    assert!(a.completed() && c.completed());
    assert_eq!(bits_with_wind(&a), bits_with_wind(&b));
    assert_eq!(a.events, b.events);
    // Every source differs with the seed.
    assert_ne!(a.conditions.isa_dev_k, c.conditions.isa_dev_k);
    assert_ne!(a.conditions.wind_scale, c.conditions.wind_scale);
    assert_ne!(a.gusts[0], c.gusts[0]);
    assert_ne!(a.measured[1], c.measured[1]);
    assert_ne!(a.measured_wind_m_s[1], c.measured_wind_m_s[1]);
    assert!((0..5).all(|i| a.states[0][i] != c.states[0][i]), "every gate state varies");
    let noise = |f: &Flight, k: usize| f.measured[k][3] - f.states[k][3];
    assert!((1..50).all(|k| noise(&a, k) != noise(&c, k)));
}

#[test]
fn each_flight_of_a_campaign_gets_its_own_seed() {
    let seeds: HashSet<u64> = (0..10_000).map(|f| flight_seed(2024, f)).collect();
    assert_eq!(seeds.len(), 10_000);
    let other: HashSet<u64> = (0..10_000).map(|f| flight_seed(2025, f)).collect();
    assert!(seeds.is_disjoint(&other));
}

#[test]
fn noise_sources_do_not_share_draws() {
    // Common random numbers: with the same seed, doubling the measurement noise doubles each
    // draw, and switching the gusts and the atmosphere off leaves the draws unchanged.
    let reference = reference();
    let truth = ModelParameters::nominal();
    let base = all_noise();
    let doubled =
        NoiseSettings { measurement_std: base.measurement_std.map(|s| 2.0 * s), ..base.clone() };
    let measurement_only =
        NoiseSettings { measurement_std: base.measurement_std, ..NoiseSettings::none() };
    let fly = |noise: NoiseSettings| {
        simulator(&reference, truth.clone(), noise).fly(&reference.states[0], &reference.inputs, 77)
    };
    let (a, b, c) = (fly(base), fly(doubled), fly(measurement_only));
    // The gate varies in a and b alike (the same draws), and not at all in c.
    assert_eq!(a.states[0], b.states[0]);
    assert_eq!(c.states[0][..4], reference.states[0][..4]);
    for k in 0..a.states.len() {
        for i in 0..5 {
            let draw = |f: &Flight| f.measured[k][i] - f.states[k][i];
            // Measured minus true rounds at the scale of the state (6.5e4 kg at worst, an ulp
            // of 1.5e-11 against draws of order 1): 1e-9 absolute is ample.
            assert_relative_eq!(draw(&b), 2.0 * draw(&a), epsilon = 1e-9, max_relative = 1e-9);
            assert_relative_eq!(draw(&c), draw(&a), epsilon = 1e-9, max_relative = 1e-9);
        }
    }
    assert_eq!(a.gusts, b.gusts);
}

#[test]
fn a_drifted_flight_is_the_flight_of_the_drifted_truth() {
    use ilc_sim::{Feedforward, FlightDrift};
    let reference = reference();
    let seed = flight_seed(11, 3);
    let no_noise = NoiseSettings::none();
    let fly_drifted = |truth: ModelParameters, noise: NoiseSettings, drift: &FlightDrift| {
        let sim = simulator(&reference, truth, noise);
        let mut inputs = Feedforward(&reference.inputs);
        sim.fly_drifted(&reference.states[0], reference.inputs.len(), &mut inputs, seed, drift)
    };
    // No drift is the plain flight, bit for bit, with every noise source on.
    let plain = simulator(&reference, windy_truth(), all_noise()).fly(
        &reference.states[0],
        &reference.inputs,
        seed,
    );
    assert_eq!(bits(&fly_drifted(windy_truth(), all_noise(), &FlightDrift::NONE)), bits(&plain));
    // A drift of the temperature and of the wind direction is the flight of a truth that is
    // warmer by as much and whose wind is resolved on a course turned back by as much.
    let drift = FlightDrift { wind_direction_rad: 0.3, isa_dev_k: 4.0, ..FlightDrift::NONE };
    let moved = ModelParameters {
        isa_dev_k: windy_truth().isa_dev_k + 4.0,
        course: windy_truth().course.turned(-0.3),
        ..windy_truth()
    };
    let drifted = fly_drifted(windy_truth(), no_noise.clone(), &drift);
    assert_eq!(bits(&drifted), bits(&fly_drifted(moved, no_noise.clone(), &FlightDrift::NONE)));
    assert_ne!(
        bits(&drifted),
        bits(&fly_drifted(windy_truth(), no_noise.clone(), &FlightDrift::NONE))
    );
    // The wind-speed factor multiplies the flight's own variation.
    let scaled = FlightDrift { wind_scale: 1.25, ..FlightDrift::NONE };
    let noisy = NoiseSettings { wind_scale_std: 0.1, ..NoiseSettings::none() };
    let base = fly_drifted(windy_truth(), noisy.clone(), &FlightDrift::NONE);
    let with = fly_drifted(windy_truth(), noisy, &scaled);
    assert_relative_eq!(
        with.conditions.wind_scale,
        1.25 * base.conditions.wind_scale,
        max_relative = 1e-15
    );
}

#[test]
fn a_flight_that_starts_later_meets_the_weather_of_its_own_time() {
    use ilc_atmosphere::wind::AlongTrackWind;
    use ilc_sim::{Feedforward, FlightDrift};
    let reference = reference();
    let seed = flight_seed(5, 2);
    // A westerly along the track that doubles from 06:00 to 07:00 (times 0 and 3600 s),
    // stronger with altitude; the second hour alone as a field of one time.
    let (xs, hs) = (vec![0.0, 200_000.0], vec![0.0, 12_000.0]);
    let hour = |factor: f64| -> (Vec<f64>, Vec<f64>) {
        let east = [5.0, 12.0, 6.0, 14.0].map(|e| e * factor).to_vec();
        (vec![1.0; 4], east)
    };
    let (n1, e1) = hour(1.0);
    let (n2, e2) = hour(2.0);
    let both = AlongTrackWind::new(
        xs.clone(),
        hs.clone(),
        vec![0.0, 3600.0],
        [n1, n2.clone()].concat(),
        [e1, e2.clone()].concat(),
    )
    .expect("valid");
    let second = AlongTrackWind::new(xs, hs, vec![0.0], n2, e2).expect("valid");
    let truth = |wind: AlongTrackWind| ModelParameters {
        wind: WindModel::AlongTrack(wind),
        ..windy_truth()
    };
    let fly = |truth: ModelParameters, drift: &FlightDrift| {
        let sim = simulator(&reference, truth, NoiseSettings::none());
        let mut inputs = Feedforward(&reference.inputs);
        bits(&sim.fly_drifted(
            &reference.states[0],
            reference.inputs.len(),
            &mut inputs,
            seed,
            drift,
        ))
    };
    // A flight starting at 07:00 flies the second hour's weather, bit for bit; one starting
    // at 06:00 does not.
    let later = FlightDrift { start_s: 3600.0, ..FlightDrift::NONE };
    assert_eq!(fly(truth(both.clone()), &later), fly(truth(second.clone()), &FlightDrift::NONE));
    assert_ne!(fly(truth(both), &FlightDrift::NONE), fly(truth(second), &FlightDrift::NONE));
}

#[test]
fn a_temperature_field_is_the_airs_temperature_at_each_state() {
    use ilc_atmosphere::temperature::AlongTrackTemperature;
    use ilc_sim::{Feedforward, FlightDrift};
    let reference = reference();
    let seed = flight_seed(9, 4);
    let fly = |truth: ModelParameters, drift: &FlightDrift| {
        let sim = simulator(&reference, truth, all_noise());
        let mut inputs = Feedforward(&reference.inputs);
        sim.fly_drifted(&reference.states[0], reference.inputs.len(), &mut inputs, seed, drift)
    };
    let field = |values: Vec<f64>, times: Vec<f64>| {
        let nodes = values.len();
        AlongTrackTemperature::new(vec![0.0, 200_000.0], vec![0.0, 12_000.0], times, values)
            .unwrap_or_else(|e| panic!("{nodes} values: {e}"))
    };
    // A field of 3 K everywhere is a truth 3 K warmer, with the noise on (its per-flight
    // temperature draw included): the same states, to the rounding of the sums (the field's
    // interpolation weights and the order of the additions; measured: bit for bit). The
    // flights' conditions differ: they hold the uniform part alone.
    let uniform =
        ModelParameters { temperature: Some(field(vec![3.0; 4], vec![0.0])), ..windy_truth() };
    let warmer = ModelParameters { isa_dev_k: windy_truth().isa_dev_k + 3.0, ..windy_truth() };
    let (a, b) = (fly(uniform, &FlightDrift::NONE), fly(warmer, &FlightDrift::NONE));
    assert_eq!(a.states.len(), b.states.len());
    let mut worst = 0.0_f64;
    for (p, q) in a.states.iter().zip(&b.states) {
        for i in 0..p.len() {
            worst = worst.max((p[i] - q[i]).abs() / q[i].abs().max(1.0));
        }
    }
    assert!(worst < 1e-9, "{worst}");
    // The flight records the air's deviation at each state: the flight's own (the truth's
    // and its draw) plus the field's there, read at the flight's start on the field's time
    // axis (2 K warmer an hour on).
    let hourly =
        field([vec![0.0, 4.0, 0.0, 4.0], vec![2.0, 6.0, 2.0, 6.0]].concat(), vec![0.0, 3600.0]);
    let later = FlightDrift { start_s: 1800.0, ..FlightDrift::NONE };
    let flight = fly(ModelParameters { temperature: Some(hourly), ..windy_truth() }, &later);
    assert_eq!(flight.isa_dev_k.len(), flight.states.len());
    for (x, dev) in flight.states.iter().zip(&flight.isa_dev_k) {
        let expected =
            flight.conditions.isa_dev_k + 1.0 + 4.0 * x[ilc_dynamics::vertical::H] / 12_000.0;
        assert_relative_eq!(*dev, expected, max_relative = 1e-12);
    }
}

#[test]
fn with_the_wind_variation_of_the_true_wind_a_calm_flight_flies_eps_times_it() {
    let reference = reference();
    let seed = flight_seed(3, 2);
    let fly = |sim: &ilc_sim::Simulator| sim.fly(&reference.states[0], &reference.inputs, seed);
    let calm = ModelParameters { wind: WindModel::default(), ..windy_truth() };
    // Without a per-flight variation, the repetitive wind is gone: the calm flight, bit for
    // bit (gusts and sensors on).
    let noise = NoiseSettings { wind_scale_std: 0.0, ..all_noise() };
    let variation_of = |noise: NoiseSettings| {
        simulator(&reference, calm.clone(), noise).with_wind_variation_of(windy_truth().wind)
    };
    let variation = variation_of(noise.clone());
    let (a, b) = (bits(&fly(&variation)), bits(&fly(&simulator(&reference, calm.clone(), noise))));
    // Everything but the last entry, the wind factor itself (0 against the calm flight's 1).
    assert_eq!(a[..a.len() - 1], b[..b.len() - 1]);
    // With one, the flight's wind factor is the plain flight's less the repetitive 1.
    let plain = fly(&simulator(&reference, windy_truth(), all_noise()));
    let variation = fly(&variation_of(all_noise()));
    assert!(plain.conditions.wind_scale != 1.0);
    assert_relative_eq!(
        variation.conditions.wind_scale,
        plain.conditions.wind_scale - 1.0,
        epsilon = 1e-15
    );
    assert_ne!(bits(&variation), bits(&plain));
    // On a known wind (a forecast's), the flight flies it plus eps times the true wind: bit
    // for bit a flight whose scenario wind is that sum, with no variation of its own.
    let known = ModelParameters { wind: windy_truth().wind.scaled(-0.4), ..calm.clone() };
    let on_known = fly(&simulator(&reference, known.clone(), all_noise())
        .with_wind_variation_of(windy_truth().wind));
    let eps = on_known.conditions.wind_scale;
    assert_eq!(eps.to_bits(), variation.conditions.wind_scale.to_bits());
    let summed = ModelParameters {
        wind: WindModel::sum(known.wind, windy_truth().wind.scaled(eps)),
        ..calm
    };
    let direct =
        fly(&simulator(&reference, summed, NoiseSettings { wind_scale_std: 0.0, ..all_noise() }));
    let (a, b) = (bits(&on_known), bits(&direct));
    assert_eq!(a[..a.len() - 1], b[..b.len() - 1]);
    assert_ne!(bits(&on_known), bits(&variation));
}

#[test]
fn the_gate_is_the_flights_first_state_and_its_measurement() {
    let reference = reference();
    let truth = ModelParameters { mass_offset_kg: 800.0, ..windy_truth() };
    let sim = simulator(&reference, truth.clone(), all_noise());
    for j in 0..5 {
        let seed = flight_seed(21, j);
        let gate = sim.gate(&reference.states[0], seed);
        let flight = sim.fly(&reference.states[0], &reference.inputs, seed);
        assert_eq!(gate.state.map(f64::to_bits), flight.states[0].map(f64::to_bits));
        assert_eq!(gate.measured.map(f64::to_bits), flight.measured[0].map(f64::to_bits));
        assert_ne!(gate.state, gate.measured, "the gate is measured with noise");
    }
    // Without an initial-state deviation the gate is the planned state with the true mass,
    // exactly, whatever the other noise.
    let fixed = NoiseSettings { initial_state_std: [0.0; 5], ..all_noise() };
    let gate = simulator(&reference, truth, fixed).gate(&reference.states[0], 5);
    let mut planned = reference.states[0];
    planned[4] += 800.0;
    assert_eq!(gate.state.map(f64::to_bits), planned.map(f64::to_bits));
}

#[test]
fn the_initial_state_deviation_leaves_the_other_draws_unchanged() {
    // Common random numbers with the new source: switching the gate deviation on changes
    // the start of the flight, and not one draw of the atmosphere, gusts or sensors.
    let reference = reference();
    let without = NoiseSettings { initial_state_std: [0.0; 5], ..all_noise() };
    let fly = |noise: NoiseSettings| {
        simulator(&reference, windy_truth(), noise).fly(
            &reference.states[0],
            &reference.inputs,
            flight_seed(8, 4),
        )
    };
    let (a, b) = (fly(all_noise()), fly(without));
    assert!(a.completed() && b.completed());
    assert_eq!(a.conditions, b.conditions);
    assert_eq!(a.gusts, b.gusts);
    for k in 0..a.states.len() {
        for i in 0..5 {
            // Measured minus true: the same draw times the same std, rounded at the scale of
            // the state (an ulp of 6.5e4 kg is 1.5e-11): 1e-9 absolute is ample.
            let draw = |f: &Flight| f.measured[k][i] - f.states[k][i];
            assert_relative_eq!(draw(&a), draw(&b), epsilon = 1e-9, max_relative = 1e-9);
        }
    }
    assert_ne!(a.states[0], b.states[0]);
    assert_ne!(a.states[100], b.states[100]);
}
