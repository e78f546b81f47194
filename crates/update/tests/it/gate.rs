//! The update solved at the next aircraft's gate, with its own initial deviation: its
//! prediction `F u + d_hat + d0(x~0)` against the nominal aircraft flown from that gate, the
//! rows on `x~(0)`, and Eq. (19) with the gate's free response.

use faer::Col;
use ilc_dynamics::linearize::linearize_along;
use ilc_dynamics::reference::{EXAMPLE_TARGETS, ExampleClimb, example_climb};
use ilc_dynamics::vertical::{NU, NX};
use ilc_dynamics::{Discretization, OutputSelection, rollout};
use ilc_envelope::EnvelopeSettings;
use ilc_lifted::{LiftedSystem, Scaling};
use ilc_update::envelope::envelope_constraints;
use ilc_update::{
    ConstraintSet, Formulation, InputUpdate, LinearConstraint, UpdateSettings, Var, next_reference,
    next_reference_at_gate,
};

const DT_S: f64 = 1.0;

/// The example climb, its lifted model (built without an initial deviation, as a campaign
/// builds it) and the envelope rows of Eq. (22) along it.
fn setup(n: usize) -> (ExampleClimb, LiftedSystem, ConstraintSet) {
    let disc = Discretization::new(DT_S);
    let climb = example_climb(&disc, &EXAMPLE_TARGETS, n).expect("bundled data set");
    let lin = linearize_along(&climb.model, &disc, &climb.states, &climb.inputs).expect("ok");
    let lifted =
        LiftedSystem::from_linearization(&lin, &OutputSelection::all(NX), &[0.0; NX]).expect("ok");
    let rows = envelope_constraints(
        &climb.model,
        DT_S,
        &climb.states,
        &climb.inputs,
        &EnvelopeSettings::default(),
    )
    .expect("finite along the climb");
    (climb, lifted, rows)
}

/// The campaign's costs: e_w's scales and weights (the mass not tracked), inputs in 10 kN
/// and 0.01 of C_L.
fn costs(n: usize) -> (Scaling, Scaling) {
    let s = Scaling::new(n, &[1.0, 0.01, 100.0, 10.0, 10.0], &[1.0, 1.0, 1.0, 1.0, 0.0], None)
        .expect("valid");
    let su = Scaling::new(n, &[10_000.0, 0.01], &[1.0; NU], None).expect("valid");
    (s, su)
}

/// The nominal aircraft flown from `x*(0) + x0` under `u* + u`: its deviations `x~(1..=N)`.
fn flown(climb: &ExampleClimb, x0: &[f64; NX], u: &Col<f64>) -> Col<f64> {
    let n = climb.inputs.len();
    let inputs: Vec<[f64; NU]> =
        (0..n).map(|k| std::array::from_fn(|i| climb.inputs[k][i] + u[k * NU + i])).collect();
    let start: [f64; NX] = std::array::from_fn(|i| climb.states[0][i] + x0[i]);
    let states = rollout(&climb.model, &Discretization::new(DT_S), &start, &inputs);
    Col::from_fn(n * NX, |r| states[r / NX + 1][r % NX] - climb.states[r / NX + 1][r % NX])
}

#[test]
fn the_prediction_at_the_gate_is_the_flight_from_the_varied_gate() {
    let n = 300;
    let (climb, lifted, rows) = setup(n);
    let (s, su) = costs(n);
    let settings = UpdateSettings { alpha: 1e-3, ..UpdateSettings::default() };
    let mut update = InputUpdate::new(&lifted, rows, &s, &su, &settings).expect("valid");
    // A gate off the plan at the magnitudes of the gate-variation scenario (speed, path
    // angle, position, altitude, mass), and no repetitive disturbance.
    let x0 = [2.5, 0.005, 300.0, 30.0, 300.0];
    let gate = Col::from_fn(NX, |i| x0[i]);
    let none = Col::<f64>::zeros(n * NX);
    let solution = update
        .solve_at_gate(gate.as_ref(), none.as_ref())
        .expect("valid")
        .solution
        .expect("solved");
    let actual = flown(&climb, &x0, &solution.input);
    // The prediction F u + d0(x~0) against the nominal aircraft flown from the gate: the
    // linear model's error is second order in the deviation, a few per cent of it here.
    let gap = s.weighted_error((&actual - &solution.predicted).as_ref());
    let without_d0 = s.weighted_error((&actual - lifted.apply_f(solution.input.as_ref())).as_ref());
    assert!(gap < 0.05 * without_d0, "gap {gap} against {without_d0} without d0");
    // The input cancels most of the free response: against the planned input from the same
    // gate, the flown e_w falls several-fold (to 0.27 of it here: two inputs cannot undo
    // five states' deviation at once, and Eq. (16) trades them).
    let uncorrected = s.weighted_error(flown(&climb, &x0, &Col::zeros(n * NU)).as_ref());
    let corrected = s.weighted_error(actual.as_ref());
    assert!(corrected < 0.35 * uncorrected, "e_w {corrected} against {uncorrected}");
    // And Eq. (19) at the gate is the same prediction on the desired trajectory.
    let x_desired = Col::from_fn(n * NX, |r| climb.states[r / NX + 1][r % NX]);
    let u_desired = Col::from_fn(n * NU, |r| climb.inputs[r / NU][r % NU]);
    let next = next_reference_at_gate(
        &lifted,
        gate.as_ref(),
        solution.input.as_ref(),
        x_desired.as_ref(),
        u_desired.as_ref(),
        x_desired.as_ref(),
    )
    .expect("sizes");
    let mut expected = solution.predicted.clone();
    expected += &x_desired;
    // The sparse form's predicted states are solver variables, equal to F u + d0 to the
    // solver's tolerance (1e-8 relative in scaled units).
    let state_scale = [1.0, 0.01, 100.0, 10.0, 10.0];
    for r in 0..n * NX {
        let error = (next.states[r] - expected[r]).abs() / state_scale[r % NX];
        assert!(error < 1e-5, "x_N[{r}]: {} against {}", next.states[r], expected[r]);
    }
}

#[test]
fn the_rows_on_the_initial_deviation_take_the_gates() {
    // x~(k+1) = x~(k) + u~(k), one state, three samples, tracking x~ towards zero; the row
    // u~(0) + x~(0) <= 1 limits the first input by the known initial deviation.
    let n = 3;
    let lifted = LiftedSystem::new(
        vec![faer::Mat::identity(1, 1); n],
        vec![faer::Mat::identity(1, 1); n],
        faer::Mat::identity(1, 1),
        faer::Mat::zeros(1, 1),
        Col::zeros(1).as_ref(),
    )
    .expect("valid");
    let mut rows = ConstraintSet::new(n, 1, 1);
    rows.push(LinearConstraint {
        name: "u~(0) + x~(0) <= 1",
        k: 0,
        terms: vec![(Var::Input { k: 0, i: 0 }, 1.0), (Var::State { k: 0, i: 0 }, 1.0)],
        rhs: 1.0,
    })
    .expect("valid row");
    let (s, su) = (Scaling::identity(n, 1), Scaling::identity(n, 1));
    let d_hat = Col::from_fn(n, |_| -5.0);
    for formulation in [Formulation::Sparse, Formulation::Condensed] {
        let settings = UpdateSettings { formulation, ..UpdateSettings::default() };
        let mut update =
            InputUpdate::new(&lifted, rows.clone(), &s, &su, &settings).expect("valid");
        // Without a gate deviation the prediction is -5 + u~(0) and the row allows u~(0) <= 1.
        let plain = update.solve(d_hat.as_ref()).expect("valid").solution.expect("solved");
        assert!((plain.input[0] - 1.0).abs() < 1e-6, "{formulation:?}: {:?}", plain.input);
        // At a gate 3 off the plan: the prediction gains d0 = 3 at every sample and the row
        // allows u~(0) <= 1 - 3 = -2, where it binds (the free optimum is u~(0) = 2).
        let gate = Col::from_fn(1, |_| 3.0);
        let at_gate = update
            .solve_at_gate(gate.as_ref(), d_hat.as_ref())
            .expect("valid")
            .solution
            .expect("solved");
        assert!((at_gate.input[0] + 2.0).abs() < 1e-6, "{formulation:?}: {:?}", at_gate.input);
        for k in 0..n {
            let predicted: f64 = -5.0 + 3.0 + (0..=k).map(|m| at_gate.input[m]).sum::<f64>();
            assert!((at_gate.predicted[k] - predicted).abs() < 1e-6, "{formulation:?} k {k}");
        }
        // A zero gate deviation is the plain solve, bit for bit (and the vectors go back).
        let zero = update
            .solve_at_gate(Col::zeros(1).as_ref(), d_hat.as_ref())
            .expect("valid")
            .solution
            .expect("solved");
        assert_eq!(zero, plain, "{formulation:?}");
        let nan = Col::from_fn(1, |_| f64::NAN);
        let error = update.solve_at_gate(nan.as_ref(), d_hat.as_ref()).expect_err("NaN");
        assert!(error.to_string().contains("x~0[0]"), "{error}");
    }
}

#[test]
fn eq_19_at_the_gate_is_eq_19_of_a_system_built_with_that_deviation() {
    let n = 50;
    let (climb, lifted, _) = setup(n);
    let x0 = [1.0, -0.002, 50.0, -8.0, 150.0];
    let disc = Discretization::new(DT_S);
    let lin = linearize_along(&climb.model, &disc, &climb.states, &climb.inputs).expect("ok");
    let built = LiftedSystem::from_linearization(&lin, &OutputSelection::all(NX), &x0).expect("ok");
    let u = Col::from_fn(n * NU, |r| if r % NU == 0 { 100.0 } else { -1e-4 } * (r as f64).sin());
    let x_desired = Col::from_fn(n * NX, |r| climb.states[r / NX + 1][r % NX]);
    let u_desired = Col::from_fn(n * NU, |r| climb.inputs[r / NU][r % NU]);
    let at_gate = next_reference_at_gate(
        &lifted,
        Col::from_fn(NX, |i| x0[i]).as_ref(),
        u.as_ref(),
        x_desired.as_ref(),
        u_desired.as_ref(),
        x_desired.as_ref(),
    )
    .expect("sizes");
    let of_built = next_reference(
        &built,
        u.as_ref(),
        x_desired.as_ref(),
        u_desired.as_ref(),
        x_desired.as_ref(),
    )
    .expect("sizes");
    assert_eq!(at_gate, of_built);
    let plain = next_reference(
        &lifted,
        u.as_ref(),
        x_desired.as_ref(),
        u_desired.as_ref(),
        x_desired.as_ref(),
    )
    .expect("sizes");
    assert!((&at_gate.states - &plain.states).norm_max() > 1.0, "the gate moves the reference");
}
