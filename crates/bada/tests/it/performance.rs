//! The performance model against independent computations: the manual's formulas written
//! out by hand from the file coefficients, finite differences, and physical consistency.

use crate::a320;
use approx::assert_relative_eq;
use ilc_atmosphere::num_dual::{Dual64, first_derivative};
use ilc_atmosphere::units::{FT_M, KT_M_S};
use ilc_atmosphere::{isa, speed};
use ilc_bada::{Aircraft, Configuration, SpeedMode};

const G0: f64 = 9.80665;

#[test]
fn lift_and_drag_follow_the_parabolic_polar() {
    let ac = a320();
    let (mass, tas, alt) = (64_000.0, 180.0, 6000.0);
    // Density by hand: p = p0 (T/T0)^5.25588, rho = p / (R T).
    let t = 288.15 - 0.0065 * alt;
    let p = 101_325.0 * (t / 288.15_f64).powf(9.80665 / (0.0065 * 287.05287));
    let rho = p / (287.05287 * t);
    let cl = 2.0 * mass * G0 / (rho * tas * tas * 122.6);
    let cd = 0.018 + 0.039 * cl * cl;
    let (cl_model, cd_model, drag) = ac.level_flight_drag(mass, tas, alt, 0.0);
    assert_relative_eq!(cl_model, cl, max_relative = 1e-12);
    assert_relative_eq!(cd_model, cd, max_relative = 1e-12);
    assert_relative_eq!(drag, cd * 0.5 * rho * tas * tas * 122.6, max_relative = 1e-12);
    // Gear down adds the file's increment; a bank of 30 deg (n = 1/cos) scales C_L.
    let gear = ac.drag_coefficient(cl, Configuration::Cruise, true);
    assert_relative_eq!(gear - cd, ac.opf.aero.cd0_gear, max_relative = 1e-12);
    let banked = ac.lift_coefficient(mass, tas, rho, 1.0 / 30f64.to_radians().cos());
    assert_relative_eq!(banked, cl / 30f64.to_radians().cos(), max_relative = 1e-12);
}

#[test]
fn drag_is_least_at_the_maximum_lift_to_drag_speed() {
    let ac = a320();
    let (mass, alt) = (65_000.0, 5000.0);
    let rho = isa::density(alt, 0.0);
    let (cd0, cd2) = (0.018_f64, 0.039_f64);
    // Minimum drag where C_L = sqrt(C_D0 / C_D2): V_md = sqrt(2 m g / (rho S C_L*)).
    let v_md = (2.0 * mass * G0 / (rho * 122.6 * (cd0 / cd2).sqrt())).sqrt();
    let mut best = (f64::INFINITY, 0.0);
    let mut v = 100.0;
    while v < 300.0 {
        let (_, _, drag) = ac.level_flight_drag(mass, v, alt, 0.0);
        if drag < best.0 {
            best = (drag, v);
        }
        v += 0.01;
    }
    // The scan step is 0.01 m/s, 1e-4 of V_md.
    assert_relative_eq!(best.1, v_md, max_relative = 2e-4);
    // At that speed L/D = 1 / (2 sqrt(C_D0 C_D2)), about 18.9 (domain notes).
    let lift_to_drag = mass * G0 / best.0;
    assert_relative_eq!(lift_to_drag, 1.0 / (2.0 * (cd0 * cd2).sqrt()), max_relative = 1e-6);
    assert!((lift_to_drag - 18.9).abs() < 0.05, "{lift_to_drag}");
}

#[test]
fn maximum_climb_thrust_matches_the_jet_formula_and_its_temperature_correction() {
    let ac = a320();
    let [c1, c2, c3, c4, c5] = ac.opf.thrust.ctc;
    for alt in [0.0, 3000.0, 9000.0] {
        let hp = alt / 0.3048;
        let isa_thrust = c1 * (1.0 - hp / c2 + c3 * hp * hp);
        assert_relative_eq!(ac.thrust_max_climb(alt, 150.0, 0.0), isa_thrust, max_relative = 1e-12);
        // Below the flat rating no correction; above, 1 - C_Tc5 (dT - C_Tc4); at most -40 %.
        assert_relative_eq!(
            ac.thrust_max_climb(alt, 150.0, c4 - 1.0),
            isa_thrust,
            max_relative = 1e-12
        );
        let warm = c4 + 10.0;
        assert_relative_eq!(
            ac.thrust_max_climb(alt, 150.0, warm),
            isa_thrust * (1.0 - c5 * 10.0),
            max_relative = 1e-12
        );
        assert_relative_eq!(
            ac.thrust_max_climb(alt, 150.0, 200.0),
            isa_thrust * 0.6,
            max_relative = 1e-12
        );
        // Cruise is 0.95 of climb (GPF C_th_cr); idle is C_Tdes x climb.
        assert_relative_eq!(
            ac.thrust_max_cruise(alt, 150.0, 0.0),
            0.95 * isa_thrust,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            ac.thrust_idle(alt, 150.0, 0.0),
            ac.opf.thrust.ctdes_low * isa_thrust,
            max_relative = 1e-12
        );
    }
}

#[test]
fn thrust_and_fuel_are_consistent_with_the_engine_figures() {
    let ac = a320();
    // Max climb thrust at sea level stays below the rated take-off thrust of two engines,
    // and idle is the ICAO 7 % point (to the files' five digits).
    let sea_level = ac.thrust_max_climb(0.0, 100.0, 0.0);
    assert!(sea_level < 2.0 * 117.9e3, "{sea_level}");
    assert_relative_eq!(ac.thrust_idle(0.0, 100.0, 0.0), 0.07 * 2.0 * 117.9e3, max_relative = 1e-4);
    // TSFC by hand, eta = C_f1 (1 + V/C_f2) kg/(min kN); and the cruise figure of the notes.
    let f = &ac.opf.fuel;
    let tas = 237.2;
    let eta = f.cf1 * (1.0 + tas / KT_M_S / f.cf2) / 60.0 / 1000.0;
    assert_relative_eq!(ac.thrust_specific_fuel_consumption(tas), eta, max_relative = 1e-12);
    assert_relative_eq!(ac.fuel_flow_nominal(40_000.0, tas), eta * 40_000.0, max_relative = 1e-12);
    let cruise_tas = speed::mach_to_tas(0.8, 35_000.0 * FT_M, 0.0);
    assert_relative_eq!(
        ac.thrust_specific_fuel_consumption(cruise_tas),
        0.0154e-3,
        max_relative = 1e-3
    );
    // Minimum flow C_f3 (1 - Hp/C_f4) kg/min; at sea level the ICAO idle flow of two engines.
    assert_relative_eq!(ac.fuel_flow_minimum(0.0), 2.0 * 0.107, max_relative = 1e-4);
    let hp = 20_000.0;
    assert_relative_eq!(
        ac.fuel_flow_minimum(hp * FT_M),
        f.cf3 * (1.0 - hp / f.cf4) / 60.0,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        ac.fuel_flow_cruise(30_000.0, tas),
        ac.fuel_flow_nominal(30_000.0, tas) * f.cf_cr
    );
}

#[test]
fn stall_is_below_the_minimum_speed_in_every_configuration() {
    let ac = a320();
    for config in Configuration::ALL {
        for mass in [45_000.0, 65_000.0, 78_000.0] {
            let stall = ac.stall_speed_cas(config, mass);
            let v_ref = ac.opf.aero.configurations[config.index()].v_stall * KT_M_S;
            assert_relative_eq!(stall, v_ref * (mass / 65_000.0_f64).sqrt(), max_relative = 1e-12);
            let min = ac.minimum_speed_cas(config, mass, 1000.0, 0.0);
            let factor = if config == Configuration::TakeOff { 1.2 } else { 1.3 };
            assert_relative_eq!(min, factor * stall, max_relative = 1e-12);
            assert!(stall < min);
        }
    }
    // Flaps lower the stall speed in the order of the configurations.
    let stalls: Vec<f64> =
        Configuration::ALL.iter().map(|c| ac.stall_speed_cas(*c, 65_000.0)).collect();
    assert!(stalls.windows(2).all(|w| w[1] < w[0]), "{stalls:?}");
}

#[test]
fn buffet_onset_mach_solves_the_cubic_and_its_derivative_is_exact() {
    let ac = a320();
    let a = &ac.opf.aero;
    for (mass, alt) in [(78_000.0, 12_000.0), (60_000.0, 11_000.0), (65_000.0, 6000.0)] {
        let mach = ac.buffet_onset_mach(mass, alt).expect("the A320 has buffet data");
        let c = 1.2 * mass * G0 / (0.7 * isa::pressure(alt) * a.s);
        let residual = a.k * mach.powi(3) - a.c_lbo * mach * mach + c;
        assert!(residual.abs() < 1e-12, "{residual}");
        // It is the smallest positive root: the cubic is positive on (0, M).
        let below = 0.999 * mach;
        assert!(a.k * below.powi(3) - a.c_lbo * below * below + c > 0.0);
        // d M / d m from the dual-number Newton step against a central difference.
        let (_, dual) = first_derivative(
            |m: Dual64| ac.buffet_onset_mach(m, Dual64::from(alt)).expect("root"),
            mass,
        );
        let h = 1.0;
        let fd = (ac.buffet_onset_mach(mass + h, alt).expect("root")
            - ac.buffet_onset_mach(mass - h, alt).expect("root"))
            / (2.0 * h);
        assert_relative_eq!(dual, fd, max_relative = 1e-6);
    }
    // At FL150 and above the buffet speed enters the minimum speed of a heavy aircraft high up.
    let high = ac.minimum_speed_cas(Configuration::Cruise, 78_000.0, 12_000.0, 0.0);
    let stall_limit = 1.3 * ac.stall_speed_cas(Configuration::Cruise, 78_000.0);
    let buffet: f64 =
        speed::mach_to_cas(ac.buffet_onset_mach(78_000.0, 12_000.0).expect("root"), 12_000.0, 0.0);
    assert_relative_eq!(high, buffet.max(stall_limit), max_relative = 1e-12);
    assert!(buffet > stall_limit, "buffet {buffet} vs stall limit {stall_limit}");
}

#[test]
fn maximum_speed_switches_from_vmo_to_mmo_at_their_crossover() {
    let ac = a320();
    let v_mo = 350.0 * KT_M_S;
    let crossover = speed::crossover_altitude(v_mo, 0.82);
    assert_relative_eq!(ac.maximum_speed_cas(crossover - 500.0, 0.0), v_mo, max_relative = 1e-12);
    let above = crossover + 500.0;
    assert_relative_eq!(
        ac.maximum_speed_cas(above, 0.0),
        speed::mach_to_cas(0.82, above, 0.0),
        max_relative = 1e-12
    );
    assert_relative_eq!(ac.maximum_speed_cas(crossover + 1e-6, 0.0), v_mo, max_relative = 1e-7);
}

#[test]
fn maximum_altitude_follows_mass_and_temperature() {
    let ac = a320();
    let e = &ac.opf.envelope;
    let c4 = ac.opf.thrust.ctc[3];
    let by_hand = |mass: f64, dev: f64| {
        let ft = e.h_max + e.g_t * (dev - c4).max(0.0) + ac.opf.mass.g_w * (78_000.0 - mass);
        (ft.min(e.h_mo)) * FT_M
    };
    for (mass, dev) in [(78_000.0, 0.0), (65_000.0, 0.0), (65_000.0, 30.0), (43_000.0, 0.0)] {
        assert_relative_eq!(
            ac.maximum_altitude(mass, dev),
            by_hand(mass, dev),
            max_relative = 1e-12
        );
    }
    assert!(ac.maximum_altitude(65_000.0, 0.0) > ac.maximum_altitude(78_000.0, 0.0));
    assert!(ac.maximum_altitude(65_000.0, 30.0) < ac.maximum_altitude(65_000.0, 0.0));
    // The bundled aircraft never reaches h_MO by mass alone; a higher h_max shows the cap,
    // and h_max = 0 means "h_MO at every mass" (manual section 3.5).
    let mut capped = ac.clone();
    capped.opf.envelope.h_max = 39_000.0;
    assert_relative_eq!(
        capped.maximum_altitude(50_000.0, 0.0),
        e.h_mo * FT_M,
        max_relative = 1e-12
    );
    capped.opf.envelope.h_max = 0.0;
    assert_relative_eq!(
        capped.maximum_altitude(78_000.0, 30.0),
        e.h_mo * FT_M,
        max_relative = 1e-12
    );
}

#[test]
fn reduced_climb_power_follows_the_manual() {
    let ac = a320();
    let (m_min, m_max) = (42_600.0, 78_000.0);
    let mass = 60_000.0;
    let expected = 1.0 - 0.15 * (m_max - mass) / (m_max - m_min);
    assert_relative_eq!(ac.reduced_climb_power(mass, 3000.0, 0.0), expected, max_relative = 1e-12);
    assert_eq!(ac.reduced_climb_power(m_max, 3000.0, 0.0), 1.0);
    let high = 0.8 * ac.maximum_altitude(mass, 0.0) + 1.0;
    assert_eq!(ac.reduced_climb_power(mass, high, 0.0), 1.0);
}

/// Energy share factor from its definition `f = 1 / (1 + V/g0 dV/dh)`, with `dV/dh` of the
/// held speed taken by a central difference (ISA, where pressure and geopotential altitude
/// coincide).
fn esf_by_definition(alt: f64, tas_at: impl Fn(f64) -> f64) -> f64 {
    let h = 0.5;
    let dv_dh = (tas_at(alt + h) - tas_at(alt - h)) / (2.0 * h);
    1.0 / (1.0 + tas_at(alt) / G0 * dv_dh)
}

#[test]
fn energy_share_factors_match_their_definition() {
    for alt in [2000.0, 8000.0, 10_900.0, 11_100.0, 14_000.0] {
        let cas = 150.0;
        let mach = 0.75;
        let f_cas = esf_by_definition(alt, |h| speed::cas_to_tas(cas, h, 0.0));
        let m_at = speed::cas_to_mach(cas, alt, 0.0);
        let model = Aircraft::energy_share_factor(SpeedMode::ConstantCas, alt, m_at, 0.0);
        // The central difference over 1 m is exact to ~1e-7 here.
        assert_relative_eq!(model, f_cas, max_relative = 1e-6);
        let f_mach = esf_by_definition(alt, |h| speed::mach_to_tas(mach, h, 0.0));
        let model = Aircraft::energy_share_factor(SpeedMode::ConstantMach, alt, mach, 0.0);
        assert_relative_eq!(model, f_mach, max_relative = 1e-6);
    }
    assert_eq!(Aircraft::energy_share_factor(SpeedMode::ConstantTas, 5000.0, 0.5, 0.0), 1.0);
    assert_eq!(Aircraft::energy_share_factor(SpeedMode::AcceleratingClimb, 5000.0, 0.5, 0.0), 0.3);
}

#[test]
fn rocd_closes_the_total_energy_balance() {
    // (T - D) V C_pow = m g0 dh/dt + m V dV/dt with dV/dt = dV/dh dh/dt at constant CAS.
    let ac = a320();
    let (mass, alt, cas, dev) = (65_000.0, 5000.0, 150.0, 0.0);
    let tas = speed::cas_to_tas(cas, alt, dev);
    let mach = speed::tas_to_mach(tas, alt, dev);
    let thrust = ac.thrust_max_climb(alt, tas, dev);
    let (_, _, drag) = ac.level_flight_drag(mass, tas, alt, dev);
    let esf = Aircraft::energy_share_factor(SpeedMode::ConstantCas, alt, mach, dev);
    let reduced = ac.reduced_climb_power(mass, alt, dev);
    let rocd = ac.rocd(thrust, drag, tas, mass, alt, dev, esf, reduced);
    let dv_dh =
        (speed::cas_to_tas(cas, alt + 0.5, dev) - speed::cas_to_tas(cas, alt - 0.5, dev)) / 1.0;
    let power = (thrust - drag) * tas * reduced;
    let balance = mass * G0 * rocd + mass * tas * dv_dh * rocd;
    assert_relative_eq!(balance, power, max_relative = 1e-6);
    // With a temperature deviation the pressure-altitude rate carries (T - dT) / T.
    let warm = ac.rocd(thrust, drag, tas, mass, alt, 20.0, 1.0, 1.0);
    let t = isa::temperature(alt, 20.0);
    assert_relative_eq!(
        warm,
        (t - 20.0) / t * (thrust - drag) * tas / (mass * G0),
        max_relative = 1e-12
    );
}

#[test]
fn dual_number_derivatives_match_central_differences() {
    let ac = a320();
    let (alt, tas, mass, dev) = (7000.0, 200.0, 63_000.0, 5.0);
    let check = |name: &str, f: &dyn Fn(Dual64) -> Dual64, x: f64, h: f64| {
        let (_, dual) = first_derivative(f, x);
        let fd = (f(Dual64::from(x + h)).re - f(Dual64::from(x - h)).re) / (2.0 * h);
        // Central differences with these steps are accurate to ~1e-7 for smooth formulas.
        assert_relative_eq!(dual, fd, max_relative = 1e-6, epsilon = 1e-12);
        assert!(dual.abs() > 0.0, "{name}: zero derivative");
    };
    let c = |v: f64| Dual64::from(v);
    check("drag/tas", &|v| ac.level_flight_drag(c(mass), v, c(alt), c(dev)).2, tas, 1e-3);
    check("drag/alt", &|h| ac.level_flight_drag(c(mass), c(tas), h, c(dev)).2, alt, 1e-2);
    check("drag/mass", &|m| ac.level_flight_drag(m, c(tas), c(alt), c(dev)).2, mass, 1e-1);
    check("thrust/alt", &|h| ac.thrust_max_climb(h, c(tas), c(dev)), alt, 1e-2);
    check("fuel/tas", &|v| ac.fuel_flow_nominal(c(40_000.0), v), tas, 1e-3);
    check("vmax/alt", &|h| ac.maximum_speed_cas(h, c(dev)), 11_500.0, 1e-2);
    check(
        "rocd/mass",
        &|m| {
            let thrust = ac.thrust_max_climb(c(alt), c(tas), c(dev));
            let drag = ac.level_flight_drag(m, c(tas), c(alt), c(dev)).2;
            ac.rocd(thrust, drag, c(tas), m, c(alt), c(dev), c(0.7), c(1.0))
        },
        mass,
        1e-1,
    );
}

#[test]
fn acceleration_limits_come_from_the_gpf() {
    let ac = a320();
    assert_relative_eq!(ac.acc_long_max_m_s2(), 2.0 * FT_M, max_relative = 1e-12);
    assert_relative_eq!(ac.acc_norm_max_m_s2(), 5.0 * FT_M, max_relative = 1e-12);
}

#[test]
fn maximum_lift_coefficient_is_the_stall_lift_coefficient_at_every_mass() {
    let ac = a320();
    // At sea level in ISA, CAS equals TAS, so 1 g flight at the stall speed of any mass needs
    // exactly C_L,max; the mass cancels because V_stall scales with sqrt(m).
    for configuration in [Configuration::Cruise, Configuration::Landing] {
        let cl_max = ac.lift_coefficient_max(configuration);
        for mass in [45_000.0, 64_000.0, 77_000.0] {
            let v_stall = ac.stall_speed_cas(configuration, mass);
            let cl = ac.lift_coefficient(mass, v_stall, isa::RHO0_KG_M3, 1.0);
            assert_relative_eq!(cl, cl_max, max_relative = 1e-12);
        }
        assert!(cl_max > 1.0 && cl_max < 3.5, "{configuration:?}: C_L,max {cl_max}");
    }
}
