//! The effects the nominal model lacks (`TruthEffects`): each against a formula written out
//! here, and all of them off against the plain simulator, bit for bit.

use crate::{N, reference, simulator};
use approx::assert_relative_eq;
use ilc_dynamics::vertical::{GAMMA, H, M, NX, THRUST, V, VerticalModel};
use ilc_dynamics::{Dynamics, ModelParameters};
use ilc_sim::{FlightModel, NoiseSettings, Simulator, TruthEffects};

/// The ISA troposphere of the BADA convention (pressure independent of `dT`), written out
/// here rather than taken from ilc-atmosphere: `(Mach number, density kg/m^3)` of the state.
fn mach_and_density(x: &[f64; NX], isa_dev_k: f64) -> (f64, f64) {
    let (r, kappa) = (287.052_87, 1.4);
    let isa_temperature_k = 288.15 - 0.0065 * x[H];
    let pressure_pa = 101_325.0 * (isa_temperature_k / 288.15).powf(9.806_65 / (0.0065 * r));
    let temperature_k = isa_temperature_k + isa_dev_k;
    let sound_speed = (kappa * r * temperature_k).sqrt();
    (x[V] / sound_speed, pressure_pa / (r * temperature_k))
}

/// Some noise of every kind, so that a bit-for-bit comparison covers the noisy path too.
fn noise() -> NoiseSettings {
    NoiseSettings {
        gust_accel_std_m_s2: 0.05,
        gust_turn_std_rad_s: 2e-4,
        gust_time_constant_s: 10.0,
        measurement_std: [0.3, 5e-4, 10.0, 5.0, 10.0],
        isa_dev_std_k: 1.0,
        wind_scale_std: 0.05,
        initial_state_std: [0.0; 5],
        temperature_std_k: 0.5,
        wind_std_m_s: 2.0,
    }
}

fn with(sim: &Simulator, effects: TruthEffects) -> Simulator {
    sim.clone().with_effects(effects).expect("valid effects")
}

#[test]
fn all_effects_off_is_the_plain_simulator_bit_for_bit() {
    let reference = reference();
    let truth =
        ModelParameters { thrust_factor: 0.97, isa_dev_k: 5.0, ..ModelParameters::nominal() };
    let plain = simulator(&reference, truth, noise());
    // A drag-rise factor without a critical Mach switches nothing on.
    let off = with(&plain, TruthEffects { drag_rise_factor: 35.0, ..TruthEffects::none() });
    for seed in [1, 2, 3] {
        let (a, b) = (
            plain.fly(&reference.states[0], &reference.inputs, seed),
            off.fly(&reference.states[0], &reference.inputs, seed),
        );
        assert!(a.completed() && b.completed());
        let bits = |rows: &[[f64; NX]]| -> Vec<u64> {
            rows.iter().flat_map(|r| r.map(f64::to_bits)).collect()
        };
        assert_eq!(bits(&a.states), bits(&b.states));
        assert_eq!(bits(&a.measured), bits(&b.measured));
        let input_bits = |f: &ilc_sim::Flight| -> Vec<u64> {
            f.applied_inputs.iter().flat_map(|u| u.map(f64::to_bits)).collect()
        };
        assert_eq!(input_bits(&a), input_bits(&b));
        assert_eq!(a.events, b.events);
    }
}

/// The mean of `t -> T_c + gap exp(-t / tau)` over `[t0, t0 + dt]` by composite Simpson with
/// 200 intervals: an independent quadrature, not the closed form the simulator uses.
fn simpson_mean(command_n: f64, gap_n: f64, tau_s: f64, t0_s: f64, dt_s: f64) -> f64 {
    let intervals = 200;
    let h = dt_s / intervals as f64;
    let f = |t: f64| command_n + gap_n * (-t / tau_s).exp();
    let mut sum = f(t0_s) + f(t0_s + dt_s);
    for i in 1..intervals {
        sum += f(t0_s + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * h / 3.0 / dt_s
}

#[test]
fn spool_lag_follows_a_step_of_the_command_exponentially() {
    let reference = reference();
    let plain = simulator(&reference, ModelParameters::nominal(), NoiseSettings::none());
    let tau_s = 5.0;
    let lagged =
        with(&plain, TruthEffects { spool_time_constant_s: tau_s, ..TruthEffects::none() });
    // A step of -15 kN after the first sample, inside the engine's range throughout.
    let first_n = reference.inputs[0][THRUST];
    let step_n = first_n - 15_000.0;
    let mut inputs = reference.inputs[..40].to_vec();
    inputs[0][THRUST] = first_n;
    for u in &mut inputs[1..] {
        u[THRUST] = step_n;
    }
    let flight = lagged.fly(&reference.states[0], &inputs, 0);
    assert!(flight.completed());
    assert!(flight.events.is_empty(), "no clamp: {:?}", flight.events);
    let applied: Vec<f64> = flight.applied_inputs.iter().map(|u| u[THRUST]).collect();
    // No transient at the gate: the engine starts at the first command.
    assert_eq!(applied[0], first_n);
    // From t = dt on the thrust is T_c + (T(dt) - T_c) exp(-(t - dt) / tau) with T(dt) = the
    // first command; the simulator holds its mean over each sample. Simpson's error with 200
    // intervals of exp(-t/5 s) is below 1e-13 relative; the sums round at about 1e-14.
    let dt_s = 1.0;
    for (k, &got) in applied.iter().enumerate().skip(1) {
        let t0_s = (k - 1) as f64 * dt_s;
        let want = simpson_mean(step_n, first_n - step_n, tau_s, t0_s, dt_s);
        assert_relative_eq!(got, want, max_relative = 1e-11);
    }
    // The thrust after one sample of the new command is T_c + (T0 - T_c) exp(-dt/tau): the
    // gap of each sample's mean shrinks by that factor from one sample to the next.
    let after_one_sample_n = step_n + (first_n - step_n) * (-dt_s / tau_s).exp();
    let mean_factor = (applied[1] - step_n) / (first_n - step_n);
    assert_relative_eq!(
        applied[2],
        step_n + (after_one_sample_n - step_n) * mean_factor,
        max_relative = 1e-12
    );
    // The lagged thrust is what acts: the plain simulator flown with it as the command
    // (inside the range, so unclamped) flies the same flight bit for bit.
    let replay: Vec<_> = flight.applied_inputs.clone();
    let replayed = plain.fly(&reference.states[0], &replay, 0);
    assert_eq!(replayed.states, flight.states);
}

#[test]
fn thrust_lapse_takes_k_m_mach_of_the_thrust_off_the_acceleration() {
    let reference = reference();
    let truth = VerticalModel::new(reference.model.aircraft.clone(), ModelParameters::nominal());
    let k_m = 0.3;
    let effects = TruthEffects { thrust_mach_lapse: k_m, ..TruthEffects::none() };
    let plain = FlightModel::new(truth.clone(), 1.0);
    let lapsing = FlightModel::new(truth, 1.0).with_effects(&effects);
    for k in [0, 150, N - 1] {
        let (x, u) = (reference.states[k], reference.inputs[k]);
        let (mach, _) = mach_and_density(&x, 0.0);
        let (a, b) = (plain.derivative(&x, &u, 0.0), lapsing.derivative(&x, &u, 0.0));
        // Eq. (23): dV/dt = (T - D)/m - ..., so the lapse removes T k_M M / m. Both sides
        // are about 1 m/s^2 and differ by rounding of a few ulps.
        let want = -u[THRUST] * k_m * mach / x[M];
        assert_relative_eq!(b[V] - a[V], want, max_relative = 1e-9);
        assert_eq!(a[GAMMA], b[GAMMA]);
        // Less thrust burns less fuel.
        assert!(b[M] > a[M]);
    }
    // In flight, one sample of 1 s loses about dt T k_M M / m of speed; the state moves
    // within the sample (M by a few 1e-4, V by under 1 m/s), a first-order effect of under
    // 1 % on that estimate.
    let sim = simulator(&reference, ModelParameters::nominal(), NoiseSettings::none());
    let one = &reference.inputs[..1];
    let x0 = reference.states[0];
    let base = sim.fly(&x0, one, 0);
    let lapsed = with(&sim, effects).fly(&x0, one, 0);
    let (mach, _) = mach_and_density(&x0, 0.0);
    let dt_s = 1.0;
    let want = -dt_s * one[0][THRUST] * k_m * mach / x0[M];
    assert_relative_eq!(lapsed.states[1][V] - base.states[1][V], want, max_relative = 0.01);
    // The engine's thrust, before the lapse, is what the record reports.
    assert_eq!(lapsed.applied_inputs, base.applied_inputs);
}

#[test]
fn drag_rise_adds_twenty_times_the_fourth_power_of_the_excess_mach() {
    let reference = reference();
    let aircraft = reference.model.aircraft.clone();
    let truth = VerticalModel::new(aircraft.clone(), ModelParameters::nominal());
    let plain = FlightModel::new(truth.clone(), 1.0);
    for k in [0, 150, N - 1] {
        let (x, u) = (reference.states[k], reference.inputs[k]);
        let (mach, rho) = mach_and_density(&x, 0.0);
        let mach_crit = mach - 0.08;
        let effects = TruthEffects { drag_rise_mach: Some(mach_crit), ..TruthEffects::none() };
        let rising = FlightModel::new(truth.clone(), 1.0).with_effects(&effects);
        let (a, b) = (plain.derivative(&x, &u, 0.0), rising.derivative(&x, &u, 0.0));
        let added_drag_n =
            20.0 * (0.08_f64).powi(4) * 0.5 * rho * x[V] * x[V] * aircraft.wing_area_m2();
        // The difference (about 1e-3 m/s^2) of two accelerations of about 1 m/s^2 carries
        // their rounding, some 1e-16 m/s^2: 1e-9 relative is ample.
        assert_relative_eq!(b[V] - a[V], -added_drag_n / x[M], max_relative = 1e-9);
        assert_eq!(a[GAMMA..], b[GAMMA..]);
        // Below the critical Mach nothing changes.
        let below = TruthEffects { drag_rise_mach: Some(mach + 0.01), ..TruthEffects::none() };
        let subcritical = FlightModel::new(truth.clone(), 1.0).with_effects(&below);
        assert_eq!(subcritical.derivative(&x, &u, 0.0), a);
    }
    // In flight: one sample of 1 s loses about dt dC_D q S / m of speed (the state moves
    // little within the sample; the excess Mach of 0.08 changes by a few 1e-4, which moves
    // its fourth power by about 2 %, hence the 5 % tolerance).
    let sim = simulator(&reference, ModelParameters::nominal(), NoiseSettings::none());
    let x0 = reference.states[0];
    let one = &reference.inputs[..1];
    let (mach, rho) = mach_and_density(&x0, 0.0);
    let effects = TruthEffects { drag_rise_mach: Some(mach - 0.08), ..TruthEffects::none() };
    let base = sim.fly(&x0, one, 0);
    let risen = with(&sim, effects).fly(&x0, one, 0);
    let added_drag_n =
        20.0 * (0.08_f64).powi(4) * 0.5 * rho * x0[V] * x0[V] * aircraft.wing_area_m2();
    assert_relative_eq!(
        risen.states[1][V] - base.states[1][V],
        -added_drag_n / x0[M],
        max_relative = 0.05
    );
}

#[test]
fn invalid_effects_are_rejected_naming_the_field() {
    let reference = reference();
    let sim = simulator(&reference, ModelParameters::nominal(), NoiseSettings::none());
    let bad = TruthEffects { spool_time_constant_s: -1.0, ..TruthEffects::none() };
    let message = sim.with_effects(bad).expect_err("negative time constant").to_string();
    assert!(message.starts_with("truth.spool_time_constant_s: expected"), "{message}");
}
