//! The simulator against `ilc_dynamics::rollout` of the nominal model: exact reproduction
//! without disturbances, the sign of a thrust deficit, saturation, gusts and the mass offset.

use crate::{N, reference, simulator};
use approx::assert_relative_eq;
use ilc_dynamics::vertical::{GAMMA, H, M, THRUST, V};
use ilc_dynamics::{Discretization, ModelParameters, rollout};
use ilc_sim::{EventKind, NoiseSettings, THRUST_MAX_CLIMB};

#[test]
fn noise_free_nominal_flight_is_the_nominal_rollout_bit_for_bit() {
    let reference = reference();
    let sim = simulator(&reference, ModelParameters::nominal(), NoiseSettings::none());
    let flight = sim.fly(&reference.states[0], &reference.inputs, 12345);
    let expected = rollout(
        &reference.model,
        &Discretization::new(1.0),
        &reference.states[0],
        &reference.inputs,
    );
    assert!(flight.completed());
    // The example climb's thrust law already clips to [idle, max climb], so nothing saturates.
    assert_eq!(flight.events_of(EventKind::Saturated).count(), 0, "{:?}", flight.events);
    assert_eq!(flight.states.len(), N + 1);
    for (k, (got, want)) in flight.states.iter().zip(&expected).enumerate() {
        let (got_bits, want_bits) = (got.map(f64::to_bits), want.map(f64::to_bits));
        assert_eq!(got_bits, want_bits, "sample {k}: {got:?} vs {want:?}");
    }
    assert_eq!(flight.measured, flight.states);
    assert_eq!(flight.applied_inputs, reference.inputs);
    assert!(flight.gusts.iter().all(|g| *g == [0.0, 0.0]));
    // The planned climb stays inside the envelope.
    assert!(flight.events.is_empty(), "{:?}", flight.events);
}

#[test]
fn a_thrust_deficit_ends_lower_than_the_nominal_rollout() {
    let reference = reference();
    let truth = ModelParameters { thrust_factor: 0.9, ..ModelParameters::nominal() };
    let flight = simulator(&reference, truth, NoiseSettings::none()).fly(
        &reference.states[0],
        &reference.inputs,
        1,
    );
    assert!(flight.completed());
    let (flown, planned) = (flight.states[N], reference.states[N]);
    // Ten per cent less thrust is about 11 kN less excess thrust at 65 t: roughly 0.17 m/s^2
    // of climb-or-accelerate authority lost, hundreds of metres over five minutes.
    assert!(flown[H] < planned[H] - 100.0, "final altitude {} vs {}", flown[H], planned[H]);
    // Less thrust also burns less fuel.
    assert!(flown[M] > planned[M]);
}

#[test]
fn thrust_above_max_climb_is_clipped_and_reported_at_its_samples() {
    let reference = reference();
    let sim = simulator(&reference, ModelParameters::nominal(), NoiseSettings::none());
    let aircraft = &reference.model.aircraft;
    let mut inputs = reference.inputs.clone();
    // Command 1.5 x the maximum climb thrust along the reference at samples 100..110; the
    // flight leaves the reference there, but not by 50 %, so every one of them saturates.
    for (u, x) in inputs.iter_mut().zip(&reference.states).take(110).skip(100) {
        u[THRUST] = 1.5 * aircraft.thrust_max_climb(x[H], x[V], 0.0);
    }
    let flight = sim.fly(&reference.states[0], &inputs, 7);
    assert!(flight.completed());
    let saturations: Vec<_> = flight.events_of(EventKind::Saturated).collect();
    assert_eq!(saturations.len(), 1, "{saturations:?}");
    let event = saturations[0];
    assert_eq!((event.limit, event.first_k, event.last_k), (THRUST_MAX_CLIMB, 100, 109));
    assert_eq!(event.t_s, 100.0);
    assert_eq!(flight.applied_inputs.len(), N);
    for (k, (applied, commanded)) in flight.applied_inputs.iter().zip(&inputs).enumerate() {
        let x = flight.states[k];
        if (100..110).contains(&k) {
            // Clipped to the true engine's maximum at the flown state, exactly.
            assert_eq!(applied[THRUST], aircraft.thrust_max_climb(x[H], x[V], 0.0));
            assert!(event.value >= commanded[THRUST] - applied[THRUST]);
        } else {
            assert_eq!(applied, commanded);
        }
    }
    // The states before the saturation are the reference's.
    assert_eq!(flight.states[..=100], reference.states[..=100]);
    assert!(flight.states[110][V] > reference.states[110][V]);
}

#[test]
fn a_gust_changes_the_first_step_by_about_its_integral() {
    let reference = reference();
    // One channel at a time, so that neither's coupling into the other's state blurs it.
    let accel_only = NoiseSettings { gust_accel_std_m_s2: 0.5, ..NoiseSettings::none() };
    let turn_only = NoiseSettings { gust_turn_std_rad_s: 0.005, ..NoiseSettings::none() };
    for (noise, i, channel) in [(accel_only, V, 0), (turn_only, GAMMA, 1)] {
        let sim = simulator(&reference, ModelParameters::nominal(), noise);
        let flight = sim.fly(&reference.states[0], &reference.inputs, 99);
        let gust = flight.gusts[0][channel];
        assert!(gust != 0.0);
        // Over one second the extra rate integrates to itself, plus the model's response to
        // the perturbed state within the step, about 0.5 dt |df_i/dx_i| of it: dV'/dV is
        // about -2 D / (m V) = -0.01/s and dgamma'/dgamma about g sin(gamma) / V = 0.003/s,
        // so below one per cent; 2 % leaves room for the second-order terms.
        let change = flight.states[1][i] - reference.states[1][i];
        assert_relative_eq!(change, gust, max_relative = 0.02);
    }
}

#[test]
fn the_true_initial_mass_carries_the_offset() {
    let reference = reference();
    let truth = ModelParameters { mass_offset_kg: 2500.0, ..ModelParameters::nominal() };
    let flight = simulator(&reference, truth, NoiseSettings::none()).fly(
        &reference.states[0],
        &reference.inputs,
        3,
    );
    assert_eq!(flight.states[0][M], reference.states[0][M] + 2500.0);
    assert_eq!(flight.states[0][..M], reference.states[0][..M]);
    // Heavier: the same lift coefficient holds it less well, and it ends lower.
    assert!(flight.states[N][H] < reference.states[N][H]);
}
