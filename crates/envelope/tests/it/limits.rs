//! The limits of Eq. (22) along the bundled example climb: values against formulas written
//! here, gradients against central finite differences, and what each setting switches.

use ilc_atmosphere::speed;
use ilc_atmosphere::units::KT_M_S;
use ilc_bada::Configuration;
use ilc_dynamics::reference::{EXAMPLE_TARGETS, ExampleClimb, example_climb};
use ilc_dynamics::vertical::{NU, NX, VerticalModel};
use ilc_dynamics::{Discretization, Dynamics};
use ilc_envelope::{EnvelopeSettings, Limit, limit_values, limits};

const DT_S: f64 = 1.0;

fn climb(n: usize) -> ExampleClimb {
    example_climb(&Discretization::new(DT_S), &EXAMPLE_TARGETS, n).expect("bundled data set")
}

type Formula = fn(&VerticalModel, &[f64; NX], &[f64; NU]) -> f64;

/// Every limit of the default settings as `g(x, u) <= 0`, written from the library functions
/// in the state layout `(V, gamma, x, h, m)` and input layout `(T, C_L)`.
fn formulas() -> Vec<(&'static str, Formula)> {
    vec![
        ("thrust >= idle", |m, x, u| m.aircraft.thrust_idle(x[3], x[0], 0.0) - u[0]),
        ("thrust <= max climb", |m, x, u| u[0] - m.aircraft.thrust_max_climb(x[3], x[0], 0.0)),
        ("C_L >= 0", |_, _, u| -u[1]),
        ("C_L <= C_L,max", |m, _, u| u[1] - m.aircraft.lift_coefficient_max(Configuration::Cruise)),
        ("gamma >= gamma_min", |_, x, _| -5f64.to_radians() - x[1]),
        ("gamma <= gamma_max", |_, x, _| x[1] - 15f64.to_radians()),
        ("CAS <= V_MO", |m, x, _| {
            speed::tas_to_cas(x[0], x[3], 0.0) - m.aircraft.opf.envelope.v_mo * KT_M_S
        }),
        ("Mach <= M_MO", |m, x, _| {
            speed::tas_to_mach(x[0], x[3], 0.0) - m.aircraft.opf.envelope.m_mo
        }),
        ("CAS >= C_v V_stall", |m, x, _| {
            m.aircraft.minimum_speed_cas(Configuration::Cruise, x[4], x[3], 0.0)
                - speed::tas_to_cas(x[0], x[3], 0.0)
        }),
        ("h <= h_max,act", |m, x, _| x[3] - m.aircraft.maximum_altitude(x[4], 0.0)),
        ("dV/dt <= a_l", |m, x, u| m.derivative(x, u, 0.0)[0] - m.aircraft.acc_long_max_m_s2()),
        ("dV/dt >= -a_l", |m, x, u| -m.derivative(x, u, 0.0)[0] - m.aircraft.acc_long_max_m_s2()),
        ("V dgamma/dt <= a_n", |m, x, u| {
            x[0] * m.derivative(x, u, 0.0)[1] - m.aircraft.acc_norm_max_m_s2()
        }),
        ("V dgamma/dt >= -a_n", |m, x, u| {
            -x[0] * m.derivative(x, u, 0.0)[1] - m.aircraft.acc_norm_max_m_s2()
        }),
    ]
}

#[test]
fn the_default_limits_are_the_formulas_of_eq_22() {
    let climb = climb(400);
    for k in [0, 1, 150, 399] {
        let (x, u) = (climb.states[k], climb.inputs[k]);
        let values = limit_values(&climb.model, &EnvelopeSettings::default(), &x, &u, 0.0);
        let expected = formulas();
        assert_eq!(
            values.iter().map(|v| v.0).collect::<Vec<_>>(),
            expected.iter().map(|f| f.0).collect::<Vec<_>>(),
            "the default settings impose every limit, once each"
        );
        for ((name, g), (_, formula)) in values.iter().zip(&expected) {
            let want = formula(&climb.model, &x, &u);
            // The same arithmetic in a possibly different order: rounding of the terms only.
            assert!((g - want).abs() <= 1e-12 * want.abs().max(1.0), "{name} k {k}: {g} vs {want}");
        }
    }
}

#[test]
fn gradients_are_the_central_finite_differences_of_the_formulas() {
    let climb = climb(400);
    let settings = EnvelopeSettings::default();
    let model = &climb.model;
    let by_name: Vec<(Limit, Formula)> = limits(model, &settings)
        .into_iter()
        .zip(formulas())
        .map(|(limit, (name, formula))| {
            assert_eq!(limit.name(), name);
            (limit, formula)
        })
        .collect();
    for k in [1, 150, 399] {
        let (x, u) = (climb.states[k], climb.inputs[k]);
        for &(limit, g) in &by_name {
            let (value, gx, gu) = limit.linearize(model, &x, &u, 0.0);
            assert_eq!(value, limit.value(model, &x, &u, 0.0), "{}", limit.name());
            // Central differences with steps of about 1e-6 of each variable's magnitude:
            // truncation error ~1e-12 relative, rounding ~1e-16 |g| / step.
            let steps = [1e-4, 1e-6, 1e-2, 1e-2, 1e-2];
            for j in 0..NX {
                let (mut plus, mut minus) = (x, x);
                plus[j] += steps[j];
                minus[j] -= steps[j];
                let fd = (g(model, &plus, &u) - g(model, &minus, &u)) / (2.0 * steps[j]);
                let tol = 1e-6 * fd.abs().max(1e-6) + 1e-8 * g(model, &x, &u).abs() / steps[j];
                assert!(
                    (gx[j] - fd).abs() <= tol,
                    "{} k {k} d/dx{j}: {} vs {fd}",
                    limit.name(),
                    gx[j]
                );
            }
            let steps_u = [1.0, 1e-6];
            for j in 0..NU {
                let (mut plus, mut minus) = (u, u);
                plus[j] += steps_u[j];
                minus[j] -= steps_u[j];
                let fd = (g(model, &x, &plus) - g(model, &x, &minus)) / (2.0 * steps_u[j]);
                let tol = 1e-6 * fd.abs().max(1e-6) + 1e-8 * g(model, &x, &u).abs() / steps_u[j];
                if limit.uses_input() {
                    assert!(
                        (gu[j] - fd).abs() <= tol,
                        "{} k {k} d/du{j}: {} vs {fd}",
                        limit.name(),
                        gu[j]
                    );
                } else {
                    // A limit on the state alone: no input gradient, and none reported.
                    assert_eq!((gu[j], fd), (0.0, 0.0), "{} k {k} d/du{j}", limit.name());
                }
            }
        }
    }
}

#[test]
fn the_reference_climb_lies_inside_its_envelope() {
    let n = 600;
    let climb = climb(n);
    let settings = EnvelopeSettings::default();
    for k in 0..=n {
        let u = climb.inputs[k.min(n - 1)];
        for (name, g) in limit_values(&climb.model, &settings, &climb.states[k], &u, 0.0) {
            assert!(g <= 1e-9, "{name} at {k}: g = {g}");
        }
    }
}

#[test]
fn each_setting_switches_its_limits() {
    let climb = climb(10);
    let model = &climb.model;
    let none = EnvelopeSettings {
        thrust: false,
        lift_coefficient: false,
        gamma_min_rad: None,
        gamma_max_rad: None,
        max_speed: false,
        min_speed: false,
        max_altitude: false,
        acceleration: false,
        ..EnvelopeSettings::default()
    };
    assert!(limits(model, &none).is_empty());
    let names = |settings: EnvelopeSettings| -> Vec<&str> {
        limits(model, &settings).into_iter().map(Limit::name).collect()
    };
    assert_eq!(
        names(EnvelopeSettings { thrust: true, ..none.clone() }),
        ["thrust >= idle", "thrust <= max climb"]
    );
    assert_eq!(
        names(EnvelopeSettings { gamma_max_rad: Some(0.2), ..none.clone() }),
        ["gamma <= gamma_max"]
    );
    assert_eq!(
        names(EnvelopeSettings { acceleration: true, ..none.clone() }),
        ["dV/dt <= a_l", "dV/dt >= -a_l", "V dgamma/dt <= a_n", "V dgamma/dt >= -a_n"]
    );
    // The thrust margin scales the maximum climb thrust, and nothing else.
    let (x, u) = (climb.states[3], climb.inputs[3]);
    let margin = EnvelopeSettings { thrust: true, max_climb_thrust_fraction: 0.9, ..none };
    let values = limit_values(model, &margin, &x, &u, 0.0);
    let t_max = model.aircraft.thrust_max_climb(x[3], x[0], 0.0);
    assert!((values[1].1 - (u[0] - 0.9 * t_max)).abs() <= 1e-9 * t_max);
    assert_eq!(values[0].1, model.aircraft.thrust_idle(x[3], x[0], 0.0) - u[0]);
}

#[test]
fn the_input_rates_are_the_fractions_of_the_starts_maximum_climb_thrust_and_the_lift_rate() {
    let model = VerticalModel::new(
        ilc_bada::bundled::open_a320().expect("bundled"),
        ilc_dynamics::ModelParameters::nominal(),
    );
    let start = [118.6, 0.06, 5500.0, 1000.0, 65_000.0];
    let rates = EnvelopeSettings::default().input_rates(&model, &start);
    // BADA's maximum climb thrust of a jet in ISA (manual Eq. 3.7-1), from the OPF here.
    let [c1, c2, c3, _, _] = model.aircraft.opf.thrust.ctc;
    let hp_ft = 1000.0 / 0.3048;
    let max_climb = c1 * (1.0 - hp_ft / c2 + c3 * hp_ft * hp_ft);
    let thrust = rates[0].expect("a thrust rate");
    assert!((thrust - 0.16 * max_climb).abs() < 1e-9 * max_climb, "{thrust}");
    // About 23 kN/s for the open A320's two engines at 1000 m.
    assert!((22e3..24e3).contains(&thrust), "{thrust}");
    assert_eq!(rates[1], Some(0.25));
    let none = EnvelopeSettings {
        thrust_rate_per_s: None,
        lift_coefficient_rate_per_s: None,
        ..EnvelopeSettings::default()
    };
    assert_eq!(none.input_rates(&model, &start), [None, None]);
}
