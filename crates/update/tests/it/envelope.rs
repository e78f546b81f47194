//! The envelope rows of Eq. (22) (`envelope_constraints`) against the performance model:
//! gradients by central finite differences of formulas written here from the ilc-bada and
//! ilc-atmosphere functions, the linearisation against the nonlinear limits at a perturbed
//! state, and the acceleration rows against the mean acceleration of a perturbed trajectory
//! and the model's acceleration at a sample's ends. (The limits' values and gradients
//! themselves are ilc-envelope's tests.)

use ilc_atmosphere::speed;
use ilc_atmosphere::units::KT_M_S;
use ilc_bada::Configuration;
use ilc_dynamics::Discretization;
use ilc_dynamics::Dynamics;
use ilc_dynamics::reference::{EXAMPLE_TARGETS, ExampleClimb, example_climb};
use ilc_dynamics::vertical::{NU, NX, VerticalModel};
use ilc_envelope::{EnvelopeSettings, limit_values};
use ilc_update::envelope::{envelope_constraints, temperature_tightening};
use ilc_update::{ConstraintSet, Var};

const DT_S: f64 = 1.0;

fn climb(n: usize) -> ExampleClimb {
    example_climb(&Discretization::new(DT_S), &EXAMPLE_TARGETS, n).expect("bundled data set")
}

/// The envelope rows of the default settings along the climb.
fn rows(climb: &ExampleClimb) -> Result<ConstraintSet, ilc_update::UpdateError> {
    envelope_constraints(
        &climb.model,
        DT_S,
        &climb.states,
        &climb.inputs,
        &EnvelopeSettings::default(),
    )
}

/// The row named `name` at sample `k` as (gradient in x, gradient in u, rhs).
fn row(set: &ConstraintSet, name: &str, k: usize) -> ([f64; NX], [f64; NU], f64) {
    let row = set.rows().iter().find(|r| r.name == name && r.k == k).expect("row present");
    let (mut gx, mut gu) = ([0.0; NX], [0.0; NU]);
    for &(var, c) in &row.terms {
        match var {
            Var::State { i, .. } => gx[i] += c,
            Var::Input { i, .. } => gu[i] += c,
        }
    }
    (gx, gu, row.rhs)
}

type Formula = fn(&VerticalModel, &[f64; NX], &[f64; NU]) -> f64;

/// Each limit as `g(x, u) <= 0`, written from the library functions.
fn formulas() -> Vec<(&'static str, Formula)> {
    vec![
        ("thrust >= idle", |m, x, u| m.aircraft.thrust_idle(x[3], x[0], 0.0) - u[0]),
        ("thrust <= max climb", |m, x, u| u[0] - m.aircraft.thrust_max_climb(x[3], x[0], 0.0)),
        ("C_L <= C_L,max", |m, _, u| u[1] - m.aircraft.lift_coefficient_max(Configuration::Cruise)),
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
    ]
}

/// The acceleration rows' names with, for a sample's start and end states, the mean
/// acceleration over the sample they bound as `g <= 0` (written here).
type MeanFormula = fn(&VerticalModel, &[f64; NX], &[f64; NX]) -> f64;

fn mean_accelerations() -> Vec<(&'static str, MeanFormula)> {
    vec![
        ("dV/dt <= a_l", |m, a, b| (b[0] - a[0]) / DT_S - m.aircraft.acc_long_max_m_s2()),
        ("dV/dt >= -a_l", |m, a, b| -(b[0] - a[0]) / DT_S - m.aircraft.acc_long_max_m_s2()),
        ("V dgamma/dt <= a_n", |m, a, b| {
            0.5 * (a[0] + b[0]) * (b[1] - a[1]) / DT_S - m.aircraft.acc_norm_max_m_s2()
        }),
        ("V dgamma/dt >= -a_n", |m, a, b| {
            -0.5 * (a[0] + b[0]) * (b[1] - a[1]) / DT_S - m.aircraft.acc_norm_max_m_s2()
        }),
    ]
}

/// The value of `row` at the state deviations `dx(k)` (`dx[k]`), its input terms at zero.
fn row_value(row: &ilc_update::LinearConstraint, dx: &[[f64; NX]]) -> f64 {
    let change: f64 = row
        .terms
        .iter()
        .map(|&(var, c)| match var {
            Var::State { k, i } => c * dx[k][i],
            Var::Input { .. } => 0.0,
        })
        .sum();
    change - row.rhs
}

#[test]
fn a_reference_beyond_the_acceleration_limit_within_a_sample_satisfies_its_rows() {
    // The climb with one sample's speed raised so that its mean acceleration is 1.01 a_l:
    // the row there allows that mean and no more.
    let n = 50;
    let mut climb = climb(n);
    let a_l = climb.model.aircraft.acc_long_max_m_s2();
    let k = 20;
    let raised = climb.states[k][0] + 1.01 * a_l * DT_S;
    climb.states[k + 1][0] = raised;
    let set = rows(&climb).expect("finite");
    let row = set.rows().iter().find(|r| r.name == "dV/dt <= a_l" && r.k == k).expect("row");
    assert_eq!(row.rhs, 0.0);
    // A speed 0.01 m/s higher at the end of the sample (1 s: 0.01 m/s^2 more) breaks it by 0.01.
    let mut dx = vec![[0.0; NX]; n + 1];
    dx[k + 1][0] = 0.01 * DT_S;
    assert!((row_value(row, &dx) - 0.01).abs() < 1e-12);
}

#[test]
fn the_acceleration_rows_are_the_mean_acceleration_of_the_predicted_trajectory() {
    let n = 400;
    let climb = climb(n);
    let set = rows(&climb).expect("finite along the reference");
    let model = &climb.model;
    // A deviation of the trajectory, smooth in k (a slower, steeper climb).
    let deviation = |k: usize, scale: f64| -> [f64; NX] {
        let t = k as f64 / n as f64;
        [scale * (-3.0 * t + (7.0 * t).sin()), scale * 0.004 * (5.0 * t).cos(), 0.0, 0.0, 0.0]
    };
    for (name, g) in mean_accelerations() {
        for k in [0, 1, 150, 399] {
            let row = set.rows().iter().find(|r| r.name == name && r.k == k).expect("row");
            let (a, b) = (climb.states[k], climb.states[k + 1]);
            // Along the reference: the mean over the sample, within the limit or, where the
            // reference's own mean is beyond it, at it (the reference satisfies every row);
            // the model's own acceleration at the sample's two ends brackets the mean to the
            // curvature of V(t).
            let zero = vec![[0.0; NX]; n + 1];
            let at_reference = g(model, &a, &b).min(0.0);
            assert!((row_value(row, &zero) - at_reference).abs() < 1e-12, "{name} k {k}");
            let at_ends = |x: &[f64; NX]| model.derivative(x, &climb.inputs[k], 0.0);
            let (da, db) = (at_ends(&a), at_ends(&b));
            let mean_v = 0.5 * (da[0] + db[0]);
            assert!(((b[0] - a[0]) / DT_S - mean_v).abs() < 2e-3, "{name} k {k}: {mean_v}");
            let mean_turn = 0.5 * (a[0] * da[1] + b[0] * db[1]);
            let turn = 0.5 * (a[0] + b[0]) * (b[1] - a[1]) / DT_S;
            assert!((turn - mean_turn).abs() < 2e-3, "{name} k {k}: {turn} vs {mean_turn}");
            // Off the reference: the row's linearisation of the perturbed trajectory's mean
            // acceleration, exact for dV/dt (linear), to second order for V dgamma/dt.
            let error = |scale: f64| {
                let dx: Vec<[f64; NX]> = (0..=n).map(|j| deviation(j, scale)).collect();
                let moved = |j: usize| -> [f64; NX] {
                    std::array::from_fn(|i| climb.states[j][i] + dx[j][i])
                };
                (row_value(row, &dx) - g(model, &moved(k), &moved(k + 1))).abs()
            };
            let (large, small) = (error(1.0), error(0.5));
            if name.starts_with("dV") {
                assert!(large < 1e-12, "{name} k {k}: {large}");
            } else {
                assert!((3.9..4.1).contains(&(large / small)), "{name} k {k}: {large} {small}");
            }
        }
    }
}

#[test]
fn rows_are_the_limits_and_their_finite_difference_gradients() {
    let n = 400;
    let climb = climb(n);
    let set = rows(&climb).expect("finite along the reference");
    for k in [1, 150, 399] {
        let (x, u) = (climb.states[k], climb.inputs[k]);
        for (name, g) in formulas() {
            let (gx, gu, rhs) = row(&set, name, k);
            assert!(
                (rhs + g(&climb.model, &x, &u)).abs() <= 1e-9 * rhs.abs().max(1.0),
                "{name} k {k}"
            );
            // Central differences with steps of 1e-6 of each variable's magnitude: truncation
            // error ~1e-12 relative, rounding ~1e-10 relative of the function's size.
            let steps = [1e-4, 1e-6, 1e-2, 1e-2, 1e-2];
            for j in 0..NX {
                let (mut plus, mut minus) = (x, x);
                plus[j] += steps[j];
                minus[j] -= steps[j];
                let fd =
                    (g(&climb.model, &plus, &u) - g(&climb.model, &minus, &u)) / (2.0 * steps[j]);
                let tol =
                    1e-6 * fd.abs().max(1e-6) + 1e-8 * g(&climb.model, &x, &u).abs() / steps[j];
                assert!((gx[j] - fd).abs() <= tol, "{name} k {k} d/dx{j}: {} vs {fd}", gx[j]);
            }
            let steps_u = [1.0, 1e-6];
            for j in 0..NU {
                let (mut plus, mut minus) = (u, u);
                plus[j] += steps_u[j];
                minus[j] -= steps_u[j];
                let fd =
                    (g(&climb.model, &x, &plus) - g(&climb.model, &x, &minus)) / (2.0 * steps_u[j]);
                let tol =
                    1e-6 * fd.abs().max(1e-6) + 1e-8 * g(&climb.model, &x, &u).abs() / steps_u[j];
                assert!((gu[j] - fd).abs() <= tol, "{name} k {k} d/du{j}: {} vs {fd}", gu[j]);
            }
        }
    }
}

#[test]
fn the_linearisation_predicts_the_limits_of_a_perturbed_state_to_second_order() {
    let n = 300;
    let climb = climb(n);
    let settings = EnvelopeSettings::default();
    let set = envelope_constraints(&climb.model, DT_S, &climb.states, &climb.inputs, &settings)
        .expect("ok");
    let k = 200;
    let (x, u) = (climb.states[k], climb.inputs[k]);
    let direction_x = [1.0, 0.002, 50.0, 20.0, -30.0];
    let direction_u = [2000.0, 0.01];
    let at = |scale: f64| {
        let xs: [f64; NX] = std::array::from_fn(|i| x[i] + scale * direction_x[i]);
        let us: [f64; NU] = std::array::from_fn(|i| u[i] + scale * direction_u[i]);
        limit_values(&climb.model, &settings, &xs, &us, k as f64 * DT_S)
    };
    let base = at(0.0);
    // The first-order error of each limit must fall 4x when the step halves.
    let (large, small) = (at(1.0), at(0.5));
    let mut curved = 0;
    for (i, (name, g0)) in base.iter().enumerate() {
        // The acceleration rows are on two samples' states (the test above).
        if mean_accelerations().iter().any(|(n, _)| n == name) {
            continue;
        }
        let Some(r) = set.rows().iter().find(|r| r.name == *name && r.k == k) else { continue };
        let linear = |scale: f64| {
            let change: f64 = r
                .terms
                .iter()
                .map(|&(var, c)| match var {
                    Var::State { i, .. } => c * scale * direction_x[i],
                    Var::Input { i, .. } => c * scale * direction_u[i],
                })
                .sum();
            g0 + change
        };
        let (e1, e2) = ((large[i].1 - linear(1.0)).abs(), (small[i].1 - linear(0.5)).abs());
        // Affine limits (C_L bounds, gamma bounds) are exact to rounding.
        if e1 < 1e-9 * g0.abs().max(1.0) {
            continue;
        }
        let ratio = e1 / e2;
        assert!((3.0..5.0).contains(&ratio), "{name}: error ratio {ratio} ({e1} vs {e2})");
        curved += 1;
    }
    // Thrust (2) and speeds (3) are nonlinear in the state.
    assert!(curved >= 5, "only {curved} nonlinear limits checked");
}

#[test]
fn the_reference_climb_lies_inside_its_envelope() {
    let n = 600;
    let climb = climb(n);
    let set = rows(&climb).expect("ok");
    // Zero deviation must satisfy every row: the reference itself is flyable.
    let (violation, worst) = set.max_violation(&vec![0.0; n * NU], &vec![0.0; n * NX], &[0.0; NX]);
    assert!(
        violation <= 1e-9,
        "{violation} at {:?}",
        worst.map(|r| (set.rows()[r].name, set.rows()[r].k))
    );
}

/// The default rate rows bound the total input's step over each sample: a deviation that
/// steps the thrust (then `C_L`) by the rest of the allowed step at one sample meets them,
/// one that steps 1 % further does not. The allowed step is the rate of
/// `EnvelopeSettings::input_rates`, recomputed here: 16 % of BADA's maximum climb thrust at
/// the start per second, and 0.25 per second.
#[test]
fn the_rate_rows_bound_each_step_of_the_total_input() {
    let n = 60;
    let climb = climb(n);
    let set = rows(&climb).expect("ok");
    let mut rates = ConstraintSet::new(n, NX, NU);
    for row in set.rows().iter().filter(|r| r.name.starts_with("input rate")) {
        rates.push(row.clone()).expect("a valid row");
    }
    assert_eq!(rates.rows().len(), 2 * NU * (n - 1));
    let (start, ac) = (climb.states[0], &climb.model.aircraft);
    let dev = climb.model.params.isa_dev_at(start[2], start[3]);
    let allowed = [0.16 * ac.thrust_max_climb(start[3], start[0], dev) * DT_S, 0.25 * DT_S];
    let k = 30;
    for i in 0..NU {
        let planned = climb.inputs[k + 1][i] - climb.inputs[k][i];
        for (factor, holds) in [(0.99, true), (1.01, false)] {
            // u~(k+1) - u~(k) such that the total step is `factor` times the allowed one.
            let mut u = vec![0.0; n * NU];
            for later in k + 1..n {
                u[later * NU + i] = factor * allowed[i] - planned;
            }
            let (violation, worst) = rates.max_violation(&u, &vec![0.0; n * NX], &[0.0; NX]);
            assert_eq!(violation <= 1e-9, holds, "input {i} x{factor}: {violation}");
            if !holds {
                assert_eq!(worst.map(|r| rates.rows()[r].k), Some(k), "input {i}");
            }
        }
    }
}

#[test]
fn a_reference_outside_the_model_domain_is_an_error() {
    let mut climb = climb(20);
    climb.states[7][0] = f64::NAN;
    let error = rows(&climb).expect_err("NaN state");
    assert!(error.to_string().contains("sample 7"), "{error}");
}

#[test]
fn the_temperature_tightening_is_the_rows_of_the_model_in_that_air() {
    let n = 300;
    let climb = climb(n);
    let set = rows(&climb).expect("ok");
    let settings = EnvelopeSettings::default();
    let tightening = |delta: &[f64]| {
        temperature_tightening(
            &climb.model,
            DT_S,
            &climb.states,
            &climb.inputs,
            &settings,
            &set,
            delta,
        )
    };
    // Uniform air 7 K colder: each row's tightening is its right-hand side less that of the
    // rows built for the model on an ISA-7 day, except the accelerations, whose rows are
    // the model's dynamics (which the colder model changes) and are not tightened.
    let cold = -7.0;
    let by = tightening(&vec![cold; n + 1]);
    let mut model = climb.model.clone();
    model.params.isa_dev_k += cold;
    let rebuilt =
        envelope_constraints(&model, DT_S, &climb.states, &climb.inputs, &settings).expect("ok");
    assert_eq!(rebuilt.len(), set.len());
    let accelerations: Vec<&str> = mean_accelerations().iter().map(|(name, _)| *name).collect();
    let mut compared = std::collections::BTreeSet::new();
    for ((row, other), by) in set.rows().iter().zip(rebuilt.rows()).zip(&by) {
        assert_eq!((row.name, row.k), (other.name, other.k));
        if accelerations.contains(&row.name) {
            assert_eq!(*by, 0.0, "{} at {}", row.name, row.k);
            continue;
        }
        let expected = row.rhs - other.rhs;
        assert!(
            (by - expected).abs() <= 1e-9 * (1.0 + expected.abs()),
            "{} at {}: {by} against {expected}",
            row.name,
            row.k
        );
        if by.abs() > 0.0 {
            compared.insert(row.name);
        }
    }
    // The speeds read the temperature; the thrusts and the ceiling of BADA 3 do not on a
    // day colder than ISA (their corrections act above the threshold `C_Tc,4`).
    for name in ["CAS <= V_MO", "Mach <= M_MO", "CAS >= C_v V_stall"] {
        assert!(compared.contains(name), "{name} not tightened: {compared:?}");
    }
    // Air that varies along the climb: the Mach row at sample k is tightened by the Mach
    // number of its reference speed in its own air less that in the model's (ISA).
    let delta: Vec<f64> = (0..=n).map(|k| -15.0 + 0.1 * k as f64).collect();
    let by = tightening(&delta);
    let mut checked = 0;
    for (row, by) in set.rows().iter().zip(&by) {
        if row.name == "Mach <= M_MO" {
            let x = &climb.states[row.k];
            let expected =
                speed::tas_to_mach(x[0], x[3], delta[row.k]) - speed::tas_to_mach(x[0], x[3], 0.0);
            assert!((by - expected).abs() <= 1e-12, "sample {}: {by} against {expected}", row.k);
            // Colder air than the model's: a higher Mach number at the same speed.
            assert_eq!(*by > 0.0, delta[row.k] < 0.0, "sample {}", row.k);
            checked += 1;
        }
    }
    assert_eq!(checked, n);
}
