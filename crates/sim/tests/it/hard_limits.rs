//! The hard limits: a flight that leaves the envelope (dive speed, dive Mach, path angle,
//! stall, altitude floor) stops at the first state beyond a bound, found here independently
//! from the same flight flown without limits; nominal climbs are not stopped; with the
//! limits off or relaxed the flight flies on.

use crate::{N, reference, simulator, unlimited};
use approx::assert_relative_eq;
use ilc_atmosphere::units::{FT_M, KT_M_S};
use ilc_atmosphere::{isa, speed};
use ilc_bada::{Aircraft, Configuration};
use ilc_dynamics::ModelParameters;
use ilc_dynamics::vertical::{CL, GAMMA, H, M, NU, NX, THRUST, V};
use ilc_sim::hard_limits::{ALTITUDE_FLOOR, DIVE_CAS, DIVE_MACH, PATH_ANGLE, STALL};
use ilc_sim::{
    Controller, Flight, HardLimits, NoiseSettings, SimError, Simulator, Stop, StopReason,
};

/// The default hard limits crossed by the state `x` (ISA, `dT = 0`), written out by hand
/// from the BADA data and the defaults' definitions (35 kt over `V_MO`, 0.07 over `M_MO`, the
/// floor at 0 m, the ceiling at `h_MO`, 30 degrees), in the simulator's order: each entry is
/// the limit's name, the state's value and the bound.
fn crossed_by_hand(aircraft: &Aircraft, x: &[f64; NX]) -> Vec<(&'static str, f64, f64)> {
    let envelope = &aircraft.opf.envelope;
    let cas = speed::tas_to_cas(x[V], x[H], 0.0);
    let mach = speed::tas_to_mach(x[V], x[H], 0.0);
    // BADA: V_stall = V_stall,ref sqrt(m / m_ref), CAS, the clean (cruise) configuration.
    let v_stall_ref = aircraft.opf.aero.configurations[Configuration::Cruise.index()].v_stall;
    let v_stall = v_stall_ref * KT_M_S * (x[M] / (aircraft.opf.mass.m_ref * 1000.0)).sqrt();
    let v_d = (envelope.v_mo + 35.0) * KT_M_S;
    let m_d = envelope.m_mo + 0.07;
    let h_ceiling = envelope.h_mo * FT_M;
    let gamma_bound = 30f64.to_radians();
    let mut crossed = Vec::new();
    if cas < v_stall {
        crossed.push((STALL, cas, v_stall));
    }
    if cas > v_d {
        crossed.push((DIVE_CAS, cas, v_d));
    }
    if mach > m_d {
        crossed.push((DIVE_MACH, mach, m_d));
    }
    if x[H] < 0.0 {
        crossed.push((ALTITUDE_FLOOR, x[H], 0.0));
    }
    if x[H] > h_ceiling {
        crossed.push(("h <= h_ceiling", x[H], h_ceiling));
    }
    if x[GAMMA].abs() > gamma_bound {
        crossed.push((PATH_ANGLE, x[GAMMA], gamma_bound.copysign(x[GAMMA])));
    }
    crossed
}

/// Checks that `limited` (the default hard limits) stopped exactly where `free`, the same
/// flight without hard limits, first crossed one by [`crossed_by_hand`] (it flies on past
/// that state, to the end or to a non-physical state): at the sample `k`
/// whose step gave the first state `x(k+1)` outside, with the states before it identical and
/// inside, and the reason naming the crossing with its value and bound. Returns `k` and the
/// first state outside.
fn check_stop_at_first_crossing(
    aircraft: &Aircraft,
    limited: &Flight,
    free: &Flight,
    expected_limit: &str,
) -> (usize, [f64; NX]) {
    let first_outside = free
        .states
        .iter()
        .position(|x| !crossed_by_hand(aircraft, x).is_empty())
        .expect("the flight leaves the envelope");
    assert!(first_outside >= 1, "x(0) is inside");
    let k = first_outside - 1;
    let x_out = free.states[first_outside];
    let (limit, value, bound) = crossed_by_hand(aircraft, &x_out)[0];
    assert_eq!(limit, expected_limit, "{:?}", crossed_by_hand(aircraft, &x_out));
    let stop = limited.stopped.expect("the flight stops");
    assert_eq!(stop.k, k, "{stop}");
    let StopReason::LeftEnvelope { limit: got_limit, value: got_value, bound: got_bound } =
        stop.reason
    else {
        panic!("expected LeftEnvelope, got {stop}");
    };
    assert_eq!(got_limit, limit);
    // The same formulas on the same state, combined in another order (the bounds from kt by
    // hand): equal to rounding, a few ulps.
    assert_relative_eq!(got_value, value, max_relative = 1e-12);
    assert_relative_eq!(got_bound, bound, max_relative = 1e-12);
    // The flight keeps x(0..=k), all inside, bit for bit the unlimited flight's, and the k
    // inputs that produced them.
    assert_eq!(limited.states[..], free.states[..=k]);
    assert!(limited.states.iter().all(|x| crossed_by_hand(aircraft, x).is_empty()));
    assert_eq!(limited.measured.len(), k + 1);
    assert_eq!(limited.applied_inputs[..], free.applied_inputs[..k]);
    assert_eq!(limited.gusts.len(), k);
    (k, x_out)
}

fn idle(c_l: f64, n: usize) -> Vec<[f64; NU]> {
    // Zero thrust is below idle: the engine clips it to idle every sample.
    vec![[0.0, c_l]; n]
}

#[test]
fn an_idle_dive_from_5000_m_stops_at_the_dive_speed() {
    let reference = reference();
    let aircraft = &reference.model.aircraft;
    let sim = simulator(&reference, ModelParameters::nominal(), NoiseSettings::none());
    // Level at 5000 m, 180 m/s TAS (about 146 m/s CAS), idle and C_L = 0.2 (half the lift
    // that holds it): it pitches down to about -25 degrees, inside the path-angle bound, and
    // gains speed until the CAS passes V_MO + 35 kt.
    let x0 = [180.0, 0.0, 0.0, 5000.0, 65_000.0];
    let inputs = idle(0.2, N);
    let flight = sim.fly(&x0, &inputs, 1);
    let free = unlimited(sim.clone()).fly(&x0, &inputs, 1);
    let (k, x_out) = check_stop_at_first_crossing(aircraft, &flight, &free, DIVE_CAS);
    // Measured: x(24) at 199.8 m/s CAS (V_D 198.1 m/s) near 3640 m, gamma about -25 deg.
    assert_eq!(k, 23);
    assert!(x_out[GAMMA].to_degrees() > -30.0 && x_out[H] > 3000.0, "{x_out:?}");
    assert_eq!(
        flight.stopped.map(|s| s.to_string()).as_deref(),
        Some(
            "flight stopped at sample 23: the next state left the envelope: CAS 199.8 m/s \
             above V_D 198.1 m/s"
        )
    );
    // The soft limit was exceeded and reported before the stop.
    assert!(flight.events_named("CAS <= V_MO").next().is_some(), "{:?}", flight.events);
}

#[test]
fn an_idle_dive_at_altitude_stops_at_the_dive_mach_number() {
    let reference = reference();
    let aircraft = &reference.model.aircraft;
    let sim = simulator(&reference, ModelParameters::nominal(), NoiseSettings::none());
    // Level at 10 000 m, Mach 0.78 (235 m/s TAS, about 137 m/s CAS): there M_D = 0.89 comes
    // at a CAS far below V_D, so the Mach limit trips first.
    let x0 = [0.78 * isa::sound_speed(10_000.0, 0.0), 0.0, 0.0, 10_000.0, 62_000.0];
    let inputs = idle(0.25, N);
    let flight = sim.fly(&x0, &inputs, 1);
    let free = unlimited(sim.clone()).fly(&x0, &inputs, 1);
    let (k, x_out) = check_stop_at_first_crossing(aircraft, &flight, &free, DIVE_MACH);
    let cas = speed::tas_to_cas(x_out[V], x_out[H], 0.0);
    assert!(cas < (aircraft.opf.envelope.v_mo + 35.0) * KT_M_S, "CAS {cas}");
    // Measured: x(26) at Mach 0.89+ near 8720 m, gamma about -18 degrees, 181.6 m/s CAS.
    assert_eq!(k, 25);
    assert!(x_out[GAMMA].to_degrees() > -30.0, "{x_out:?}");
}

#[test]
fn a_steep_dive_stops_at_the_path_angle_bound() {
    let reference = reference();
    let aircraft = &reference.model.aircraft;
    let sim = simulator(&reference, ModelParameters::nominal(), NoiseSettings::none());
    // From the climb's start, idle and C_L = 0.05 (an eighth of the weight): the path bends
    // down at about 7 m/s^2 and passes -30 degrees before the speed reaches V_D.
    let inputs = idle(0.05, N);
    let flight = sim.fly(&reference.states[0], &inputs, 1);
    let free = unlimited(sim.clone()).fly(&reference.states[0], &inputs, 1);
    let (k, x_out) = check_stop_at_first_crossing(aircraft, &flight, &free, PATH_ANGLE);
    // Measured: x(12) at -31.8 degrees, 175 m/s CAS, 474 m.
    assert_eq!(k, 11);
    assert!(x_out[GAMMA] < 0.0);
    let Some(Stop { reason: StopReason::LeftEnvelope { bound, .. }, .. }) = flight.stopped else {
        panic!("{:?}", flight.stopped);
    };
    assert_eq!(bound, -30f64.to_radians());
    // Switched off, the same dive stops a few samples later at the dive speed, still above
    // the floor.
    let no_path_angle = HardLimits { path_angle_max_rad: None, ..HardLimits::default() };
    let sim = sim.with_hard_limits(no_path_angle).expect("valid limits");
    let later = sim.fly(&reference.states[0], &inputs, 1);
    let stop = later.stopped.expect("stops");
    assert!(matches!(stop.reason, StopReason::LeftEnvelope { limit: DIVE_CAS, .. }), "{stop}");
    assert!(stop.k > k, "{stop}");
    // Measured: sample 15 (x(16) at 199.1 m/s CAS, 34 m).
    assert_eq!(stop.k, 15);
}

/// Holds level flight at the commanded thrust by the lift coefficient alone: `C_L` for
/// `L = m (g0 cos(gamma) - V gamma / tau)`, which makes `dgamma/dt = -gamma / tau`. At idle
/// the aircraft decelerates in level flight and the required `C_L` grows without bound.
struct HoldLevel {
    wing_area_m2: f64,
    thrust_n: f64,
}

impl Controller for HoldLevel {
    fn command(&mut self, _k: usize, x: &[f64; NX]) -> [f64; NU] {
        let tau_s = 2.0;
        let dynamic_pressure = 0.5 * isa::density(x[H], 0.0) * x[V] * x[V];
        let lift = x[M] * (isa::G0_M_S2 * x[GAMMA].cos() - x[V] * x[GAMMA] / tau_s);
        let mut u = [0.0; NU];
        u[THRUST] = self.thrust_n;
        u[CL] = lift / (dynamic_pressure * self.wing_area_m2);
        u
    }
}

#[test]
fn decelerating_at_idle_in_level_flight_stops_at_the_stall() {
    let reference = reference();
    let aircraft = &reference.model.aircraft;
    let sim = simulator(&reference, ModelParameters::nominal(), NoiseSettings::none());
    let controller = || HoldLevel { wing_area_m2: aircraft.wing_area_m2(), thrust_n: 0.0 };
    let x0 = reference.states[0];
    let flight = sim.fly_with(&x0, N, &mut controller(), 1);
    let free = unlimited(sim.clone()).fly_with(&x0, N, &mut controller(), 1);
    let (k, x_out) = check_stop_at_first_crossing(aircraft, &flight, &free, STALL);
    // Measured: x(211) at 82.19 m/s CAS, V_stall 82.35 m/s, level at 1001 m.
    assert_eq!(k, 210);
    // Without limits the demanded lift coefficient grows without bound (C_L 6 at 40 m/s)
    // until the speed passes through zero: a "flight" that ends only as non-physical.
    let free_stop = free.stopped.expect("the unlimited flight ends too");
    assert!(matches!(free_stop.reason, StopReason::NonPhysicalState { .. }), "{free_stop}");
    assert!(free_stop.k > k + 50, "{free_stop}");
    assert!(x_out[GAMMA].abs() < 1e-2 && (x_out[H] - 1000.0).abs() < 20.0, "{x_out:?}");
    // The BADA API gives the same stall speed as the hand formula.
    let v_stall = aircraft.stall_speed_cas(Configuration::Cruise, x_out[M]);
    let StopReason::LeftEnvelope { bound, .. } = flight.stopped.expect("stops").reason else {
        unreachable!("checked above")
    };
    assert_eq!(bound, v_stall);
    // The wing is at its maximum lift coefficient there: in level flight at V_stall the lift
    // coefficient is C_L,max (BADA's C_L,max is defined by 1 g at V_stall with the dynamic
    // pressure rho0 V_CAS^2 / 2; at Mach 0.25 the compressible CAS differs from the
    // equivalent airspeed by about 0.4 %, so the C_L by about 1 %; allow 2 %).
    let last_c_l = flight.applied_inputs[k - 1][CL];
    let c_l_max = aircraft.lift_coefficient_max(Configuration::Cruise);
    assert_relative_eq!(last_c_l, c_l_max, max_relative = 0.02);
    assert_eq!(
        flight.stopped.map(|s| s.to_string()).as_deref(),
        Some(
            "flight stopped at sample 210: the next state left the envelope: CAS 82.2 m/s \
             below V_stall 82.4 m/s"
        )
    );
}

#[test]
fn the_dive_to_minus_20_km_stops_at_the_altitude_floor_or_flies_on_without_limits() {
    // The old dive of the envelope tests: climb thrust and C_L = 0.05 for five minutes. With
    // no hard limit it flies on below sea level to about -20 km (the atmosphere is only
    // valid to -1000 m).
    let reference = reference();
    let aircraft = &reference.model.aircraft;
    let sim = simulator(&reference, ModelParameters::nominal(), NoiseSettings::none());
    let inputs: Vec<_> = reference.inputs.iter().map(|u| [u[THRUST], 0.05]).collect();
    let x0 = reference.states[0];
    let free = unlimited(sim.clone()).fly(&x0, &inputs, 1);
    assert!(free.completed());
    assert_eq!(free.states.len(), N + 1);
    assert!(free.states[N][H] < -19_000.0, "{:?}", free.states[N]);

    // With the floor alone it stops at the first state below 0 m.
    let floor_only = HardLimits { altitude_floor_m: Some(0.0), ..HardLimits::none() };
    let floored =
        sim.clone().with_hard_limits(floor_only).expect("valid limits").fly(&x0, &inputs, 1);
    let first_below = free.states.iter().position(|x| x[H] < 0.0).expect("dives below 0 m");
    let stop = floored.stopped.expect("stops");
    assert_eq!(stop.k, first_below - 1);
    assert_eq!(
        stop.reason,
        StopReason::LeftEnvelope {
            limit: ALTITUDE_FLOOR,
            value: free.states[first_below][H],
            bound: 0.0
        }
    );
    assert_eq!(floored.states[..], free.states[..first_below]);
    // Measured: sample 16 (x(17) at -110.5 m).
    assert_eq!(stop.k, 16);

    // With all the defaults it stops earlier, at the path angle (x(12), -30.3 degrees).
    let flight = sim.fly(&x0, &inputs, 1);
    let (k, _) = check_stop_at_first_crossing(aircraft, &flight, &free, PATH_ANGLE);
    assert_eq!(k, 11);

    // Relaxed (path angle to 60 degrees, 100 kt over V_MO, 0.5 over M_MO) it flies on to the
    // floor.
    let relaxed = HardLimits {
        path_angle_max_rad: Some(60f64.to_radians()),
        dive_cas_margin_m_s: Some(100.0 * KT_M_S),
        dive_mach_margin: Some(0.5),
        ..HardLimits::default()
    };
    let relaxed = sim.with_hard_limits(relaxed).expect("valid limits").fly(&x0, &inputs, 1);
    let stop = relaxed.stopped.expect("stops");
    assert!(matches!(stop.reason, StopReason::LeftEnvelope { limit: ALTITUDE_FLOOR, .. }));
    assert_eq!(stop.k, 16);
}

fn nominal_climbs(sim: &Simulator, reference: &ilc_dynamics::reference::ExampleClimb) {
    for seed in 0..20 {
        let flight = sim.fly(&reference.states[0], &reference.inputs, seed);
        assert!(flight.completed(), "seed {seed}: {:?}", flight.stopped);
        assert_eq!(flight.states.len(), N + 1);
    }
}

#[test]
fn nominal_climbs_with_disturbances_and_strong_gusts_are_not_stopped() {
    let reference = reference();
    let aircraft = &reference.model.aircraft;
    // The planned climb stays far inside every hard limit.
    for x in &reference.states {
        assert!(crossed_by_hand(aircraft, x).is_empty(), "{x:?}");
    }
    // Strong turbulence (ten times the campaign tests' gusts), a thrust deficit and drag
    // excess, a warm day: gusts take it over soft limits, but not out of the envelope.
    let noise = NoiseSettings {
        gust_accel_std_m_s2: 0.5,
        gust_turn_std_rad_s: 2e-3,
        gust_time_constant_s: 5.0,
        measurement_std: [0.5, 1e-3, 10.0, 5.0, 20.0],
        isa_dev_std_k: 2.0,
        wind_scale_std: 0.1,
        initial_state_std: [0.0; 5],
        temperature_std_k: 0.5,
        wind_std_m_s: 2.0,
    };
    let truth = ModelParameters {
        thrust_factor: 0.92,
        drag_factor: 1.08,
        mass_offset_kg: 3000.0,
        isa_dev_k: 10.0,
        ..ModelParameters::nominal()
    };
    nominal_climbs(&simulator(&reference, truth, noise.clone()), &reference);
    nominal_climbs(&simulator(&reference, ModelParameters::nominal(), noise), &reference);
}

#[test]
fn an_initial_state_outside_the_envelope_flies_nothing() {
    let reference = reference();
    let sim = simulator(&reference, ModelParameters::nominal(), NoiseSettings::none());
    let mut slow = reference.states[0];
    slow[V] = 60.0;
    let flight = sim.fly(&slow, &reference.inputs, 1);
    let stop = flight.stopped.expect("stops");
    assert_eq!(stop.k, 0);
    assert!(
        matches!(stop.reason, StopReason::InitialStateOutsideEnvelope { limit: STALL, .. }),
        "{stop}"
    );
    assert!(flight.states.is_empty() && flight.applied_inputs.is_empty());
    let mut low = reference.states[0];
    low[H] = -50.0;
    let flight = sim.fly(&low, &reference.inputs, 1);
    assert_eq!(
        flight.stopped.map(|s| s.to_string()).as_deref(),
        Some(
            "flight stopped at sample 0: the initial state is outside the envelope: h -50.0 m \
             below the floor 0.0 m"
        )
    );
    // Without limits both fly.
    assert!(unlimited(sim.clone()).fly(&low, &reference.inputs, 1).completed());
}

#[test]
fn invalid_hard_limits_are_rejected_with_the_field() {
    let reference = reference();
    let sim = simulator(&reference, ModelParameters::nominal(), NoiseSettings::none());
    let bad = HardLimits { dive_mach_margin: Some(-0.01), ..HardLimits::default() };
    match sim.with_hard_limits(bad) {
        Err(SimError::InvalidSetting { field, .. }) => {
            assert_eq!(field, "hard_limits.dive_mach_margin")
        }
        other => panic!("expected an invalid setting, got {other:?}"),
    }
}
