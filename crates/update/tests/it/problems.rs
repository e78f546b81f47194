//! The program against independent solutions: the normal equations of the unconstrained
//! l2 problem, the other formulation, explicit constraint checks, and fresh solves.

use crate::random::{Rng, disturbance, stable_ltv};
use faer::linalg::solvers::Solve;
use faer::{Col, Mat, Side};
use ilc_lifted::{LiftedSystem, Scaling};
use ilc_update::{
    ConstraintSet, Difference, Formulation, InputUpdate, LinearConstraint, Norm, UpdateError,
    UpdateSettings, UpdateStatus, Var,
};

const NX: usize = 3;
const NU: usize = 2;

/// Scalings with unequal units, weights and sample weights, so that a wrong index shows.
fn costs(n: usize) -> (Scaling, Scaling) {
    let time: Vec<f64> = (0..n).map(|k| 1.0 + 0.5 * (k as f64 / n as f64)).collect();
    let s = Scaling::new(n, &[2.0, 0.5, 10.0], &[1.0, 2.0, 0.5], Some(&time)).expect("valid");
    let su = Scaling::new(n, &[3.0, 0.2], &[1.0, 0.7], None).expect("valid");
    (s, su)
}

/// `D S_u` as a dense matrix, built from its definition.
fn difference_matrix(difference: Difference, su: &Scaling, n: usize) -> Mat<f64> {
    let stencil: Vec<f64> = match difference {
        Difference::Identity => vec![1.0],
        Difference::First => vec![-1.0, 1.0],
        Difference::Second => vec![1.0, -2.0, 1.0],
    };
    let per_channel = n + 1 - stencil.len();
    let diag = su.diagonal();
    let mut d = Mat::zeros(NU * per_channel, n * NU);
    for i in 0..NU {
        for k in 0..per_channel {
            for (o, c) in stencil.iter().enumerate() {
                let col = (k + o) * NU + i;
                d[(i * per_channel + k, col)] = c * diag[col];
            }
        }
    }
    d
}

fn relative_difference(a: &Col<f64>, b: &Col<f64>) -> f64 {
    (a - b).norm_l2() / b.norm_l2().max(1e-300)
}

/// Solver tolerance of the cross-checks: tighter than the default 1e-8, so that two solves
/// of one problem can be compared closely.
const SOLVER_TOLERANCE: f64 = 1e-10;

/// Agreement of two interior-point minimisers of one l2 problem. With active constraints an
/// interior-point solution at tolerance eps lies within O(sqrt(eps)) = 1e-5 of the minimiser
/// along weakly curved directions (inputs late in the flight barely move the states); the
/// largest relative difference seen on these problems is 4e-8.
const MINIMISER_TOLERANCE: f64 = 1e-6;

fn settings(
    norm: Norm,
    alpha: f64,
    difference: Difference,
    formulation: Formulation,
) -> UpdateSettings {
    UpdateSettings {
        norm,
        alpha,
        difference,
        formulation,
        tolerance: SOLVER_TOLERANCE,
        ..UpdateSettings::default()
    }
}

fn solve(
    lifted: &LiftedSystem,
    constraints: ConstraintSet,
    settings: &UpdateSettings,
    d_hat: &Col<f64>,
) -> ilc_update::UpdateOutcome {
    let (s, su) = costs(lifted.n());
    let mut update =
        InputUpdate::new(lifted, constraints, &s, &su, settings).expect("valid problem");
    update.solve(d_hat.as_ref()).expect("valid estimate")
}

#[test]
fn unconstrained_l2_matches_the_normal_equations() {
    let n = 25;
    let mut rng = Rng::new(7);
    let lifted = stable_ltv(&mut rng, n, NX, NU);
    let d_hat = disturbance(&mut rng, n * NX, 1.0);
    let (s, su) = costs(n);
    let f = lifted.f_dense();
    let sf = Mat::from_fn(n * NX, n * NU, |r, c| s.diagonal()[r] * f[(r, c)]);
    let sd = Col::from_fn(n * NX, |r| s.diagonal()[r] * d_hat[r]);
    for difference in [Difference::Identity, Difference::First, Difference::Second] {
        for alpha in [0.0, 0.3] {
            // (F^T S^2 F + alpha (D S_u)^T (D S_u)) u = -F^T S^2 d_hat.
            let d = difference_matrix(difference, &su, n);
            let normal = sf.transpose() * &sf + (d.transpose() * &d) * alpha;
            let rhs = -(sf.transpose() * &sd);
            let expected = normal.llt(Side::Lower).expect("positive definite").solve(&rhs);
            for (formulation, iterative_refinement) in [
                (Formulation::Sparse, false),
                (Formulation::Sparse, true),
                (Formulation::Condensed, false),
            ] {
                let settings = UpdateSettings {
                    iterative_refinement,
                    ..settings(Norm::L2, alpha, difference, formulation)
                };
                let outcome = solve(&lifted, ConstraintSet::new(n, NX, NU), &settings, &d_hat);
                assert_eq!(outcome.status, UpdateStatus::Solved);
                let u = outcome.solution.expect("solved").input;
                let error = relative_difference(&u, &expected);
                assert!(
                    error < 1e-8,
                    "{formulation:?} {difference:?} alpha {alpha}: relative error {error:e}"
                );
            }
        }
    }
}

const U_LO: [f64; NU] = [-0.4, -0.3];
const U_HI: [f64; NU] = [0.4, 0.25];

/// Tight constraints that some solutions must meet with equality, feasible by construction:
/// the input bounds `U_LO..U_HI`, and bounds on two states within 0.05 of the prediction of
/// a random input well inside them (`x0 <= x_f0 + 0.05`, `x1 >= x_f1 - 0.05`), which the
/// minimiser (driving `x` to zero) meets wherever `|x_f| > 0.05`. Returns the bounds too.
fn tight_constraints(
    lifted: &LiftedSystem,
    d_hat: &Col<f64>,
    seed: u64,
) -> (ConstraintSet, Vec<[f64; 2]>) {
    let n = lifted.n();
    let mut rng = Rng::new(seed);
    let u_f = Col::from_fn(n * NU, |r| {
        let i = r % NU;
        0.5 * (U_LO[i] + U_HI[i]) + 0.8 * 0.5 * (U_HI[i] - U_LO[i]) * rng.uniform()
    });
    let mut x_f = lifted.apply_f(u_f.as_ref());
    x_f += d_hat;
    let mut set = ConstraintSet::new(n, NX, NU);
    set.input_bounds(&U_LO.map(Some), &U_HI.map(Some)).expect("valid");
    let mut bounds = Vec::new();
    for k in 1..=n {
        let (hi0, lo1) = (x_f[(k - 1) * NX] + 0.05, x_f[(k - 1) * NX + 1] - 0.05);
        bounds.push([hi0, lo1]);
        for (i, c, rhs) in [(0, 1.0, hi0), (1, -1.0, -lo1)] {
            let row = LinearConstraint {
                name: "state bound",
                k,
                terms: vec![(Var::State { k, i }, c)],
                rhs,
            };
            set.push(row).expect("valid row");
        }
    }
    (set, bounds)
}

#[test]
fn condensed_equals_sparse_for_every_norm_with_and_without_active_constraints() {
    let n = 20;
    for seed in [1, 2, 3] {
        let mut rng = Rng::new(seed);
        let lifted = stable_ltv(&mut rng, n, NX, NU);
        let d_hat = disturbance(&mut rng, n * NX, 1.0);
        for norm in [Norm::L1, Norm::L2, Norm::Linf] {
            for constrained in [false, true] {
                let set = || {
                    if constrained {
                        tight_constraints(&lifted, &d_hat, seed + 100).0
                    } else {
                        ConstraintSet::new(n, NX, NU)
                    }
                };
                let [sparse, condensed] = [Formulation::Sparse, Formulation::Condensed].map(|f| {
                    let outcome =
                        solve(&lifted, set(), &settings(norm, 0.1, Difference::First, f), &d_hat);
                    assert_eq!(outcome.status, UpdateStatus::Solved, "{norm:?} {f:?}");
                    outcome.solution.expect("solved")
                });
                // Both objectives are evaluated from their definition (not the solver's value).
                let gap = (sparse.objective - condensed.objective).abs() / condensed.objective;
                assert!(
                    gap < 1e-6,
                    "seed {seed} {norm:?} constrained {constrained}: objectives {} vs {}",
                    sparse.objective,
                    condensed.objective
                );
                // The l2 problem is strictly convex, so its minimiser is unique; l1 and l-inf
                // are linear programs whose minimisers need not be.
                if norm == Norm::L2 {
                    let error = relative_difference(&sparse.input, &condensed.input);
                    assert!(
                        error < MINIMISER_TOLERANCE,
                        "seed {seed} constrained {constrained}: {error:e}"
                    );
                }
                // The sparse form's state variables are the prediction F u + d_hat.
                let mut predicted = lifted.apply_f(sparse.input.as_ref());
                predicted += &d_hat;
                assert!(relative_difference(&sparse.predicted, &predicted) < 1e-7);
            }
        }
    }
}

#[test]
fn a_state_entry_of_weight_zero_is_left_out_of_the_epigraphs() {
    // The campaigns weigh the mass by zero. Its epigraph rows would be copies of `-t <= 0`
    // (l-inf) or leave free epigraph variables (l1, an unbounded program) if built at all.
    let n = 20;
    let mut rng = Rng::new(21);
    let lifted = stable_ltv(&mut rng, n, NX, NU);
    let d_hat = disturbance(&mut rng, n * NX, 1.0);
    let s = Scaling::new(n, &[2.0, 0.5, 10.0], &[1.0, 0.0, 0.5], None).expect("valid");
    let su = Scaling::new(n, &[3.0, 0.2], &[1.0, 0.7], None).expect("valid");
    for norm in [Norm::L1, Norm::Linf] {
        let [sparse, condensed] = [Formulation::Sparse, Formulation::Condensed].map(|f| {
            let settings = settings(norm, 0.1, Difference::First, f);
            let mut update =
                InputUpdate::new(&lifted, ConstraintSet::new(n, NX, NU), &s, &su, &settings)
                    .expect("valid problem");
            let outcome = update.solve(d_hat.as_ref()).expect("valid estimate");
            assert_eq!(outcome.status, UpdateStatus::Solved, "{norm:?} {f:?}");
            outcome.solution.expect("solved")
        });
        let gap = (sparse.objective - condensed.objective).abs() / condensed.objective;
        assert!(gap < 1e-6, "{norm:?}: {} vs {}", sparse.objective, condensed.objective);
        // Optimality against an independent candidate: the minimiser of the problem that
        // also weighs entry 1, evaluated under the weights of this one, is no better.
        let (s_all, _) = costs(n);
        let mut all = InputUpdate::new(
            &lifted,
            ConstraintSet::new(n, NX, NU),
            &s_all,
            &su,
            &settings(norm, 0.1, Difference::First, Formulation::Sparse),
        )
        .expect("valid problem");
        let other = all.solve(d_hat.as_ref()).expect("valid").solution.expect("solved");
        let probe = InputUpdate::new(
            &lifted,
            ConstraintSet::new(n, NX, NU),
            &s,
            &su,
            &settings(norm, 0.1, Difference::First, Formulation::Sparse),
        )
        .expect("valid problem");
        let (tracking, smoothing) =
            probe.objective_parts(other.input.as_ref(), other.predicted.as_ref());
        assert!(sparse.objective <= tracking + 0.1 * smoothing + 1e-6, "{norm:?}");
    }
}

#[test]
fn constraints_hold_on_the_solution_and_some_are_active() {
    let n = 30;
    let mut rng = Rng::new(11);
    let lifted = stable_ltv(&mut rng, n, NX, NU);
    let d_hat = disturbance(&mut rng, n * NX, 1.5);
    // Solver tolerance 1e-8 on scaled rows of unit size.
    let tol = 1e-6;
    for norm in [Norm::L1, Norm::L2, Norm::Linf] {
        for formulation in [Formulation::Sparse, Formulation::Condensed] {
            let (set, bounds) = tight_constraints(&lifted, &d_hat, 12);
            let outcome =
                solve(&lifted, set, &settings(norm, 0.05, Difference::Second, formulation), &d_hat);
            let solution = outcome.solution.expect("solved");
            let u = &solution.input;
            // The prediction recomputed here by the matrix-free F, not by the solver.
            let mut x = lifted.apply_f(u.as_ref());
            x += &d_hat;
            let mut active = 0;
            for k in 0..n {
                let (u0, u1) = (u[k * NU], u[k * NU + 1]);
                let (x0, x1) = (x[k * NX], x[k * NX + 1]);
                let [hi0, lo1] = bounds[k];
                for (value, lo, hi) in [
                    (u0, U_LO[0], U_HI[0]),
                    (u1, U_LO[1], U_HI[1]),
                    (x0, f64::NEG_INFINITY, hi0),
                    (x1, lo1, f64::INFINITY),
                ] {
                    assert!(
                        value >= lo - tol && value <= hi + tol,
                        "{norm:?} {formulation:?} k {k}: {value} outside [{lo}, {hi}]"
                    );
                    if (value - lo).abs() < 1e-5 || (value - hi).abs() < 1e-5 {
                        active += 1;
                    }
                }
            }
            assert!(active > 0, "{norm:?} {formulation:?}: no constraint is active");
        }
    }
}

#[test]
fn an_infeasible_set_is_reported_as_infeasible() {
    let n = 10;
    let mut rng = Rng::new(5);
    let lifted = stable_ltv(&mut rng, n, NX, NU);
    let d_hat = disturbance(&mut rng, n * NX, 1.0);
    for norm in [Norm::L1, Norm::L2, Norm::Linf] {
        for formulation in [Formulation::Sparse, Formulation::Condensed] {
            let mut set = ConstraintSet::new(n, NX, NU);
            // u~(3)_0 >= 1 and u~(3)_0 <= -1.
            for (c, rhs) in [(-1.0, -1.0), (1.0, -1.0)] {
                set.push(LinearConstraint {
                    name: "contradiction",
                    k: 3,
                    terms: vec![(Var::Input { k: 3, i: 0 }, c)],
                    rhs,
                })
                .expect("valid row");
            }
            let outcome =
                solve(&lifted, set, &settings(norm, 0.0, Difference::First, formulation), &d_hat);
            assert!(outcome.status.is_infeasible(), "{norm:?} {formulation:?}: {}", outcome.status);
            assert!(outcome.solution.is_none());
        }
    }
}

#[test]
fn update_then_solve_equals_a_fresh_solve() {
    let n = 20;
    let mut rng = Rng::new(21);
    let lifted = stable_ltv(&mut rng, n, NX, NU);
    let first = disturbance(&mut rng, n * NX, 1.0);
    let second = disturbance(&mut rng, n * NX, 1.0);
    let (s, su) = costs(n);
    for norm in [Norm::L1, Norm::L2, Norm::Linf] {
        for formulation in [Formulation::Sparse, Formulation::Condensed] {
            let settings = settings(norm, 0.1, Difference::First, formulation);
            let mut reused = InputUpdate::with_estimate(
                &lifted,
                tight_constraints(&lifted, &second, 22).0,
                &s,
                &su,
                &settings,
                first.as_ref(),
            )
            .expect("valid");
            reused.solve(first.as_ref()).expect("valid");
            let updated = reused.solve(second.as_ref()).expect("valid");
            let fresh = InputUpdate::with_estimate(
                &lifted,
                tight_constraints(&lifted, &second, 22).0,
                &s,
                &su,
                &settings,
                second.as_ref(),
            )
            .expect("valid")
            .solve(second.as_ref())
            .expect("valid");
            let (a, b) = (updated.solution.expect("solved"), fresh.solution.expect("solved"));
            assert!(
                (a.objective - b.objective).abs() <= 1e-9 * b.objective,
                "{norm:?} {formulation:?}: {} vs {}",
                a.objective,
                b.objective
            );
            if norm == Norm::L2 {
                let error = relative_difference(&a.input, &b.input);
                assert!(error < MINIMISER_TOLERANCE, "{formulation:?}: {error:e}");
            }
        }
    }
}

#[test]
fn a_tightened_update_solves_the_program_whose_rows_have_the_lower_right_hand_sides() {
    let n = 20;
    let mut rng = Rng::new(31);
    let lifted = stable_ltv(&mut rng, n, NX, NU);
    let d_hat = disturbance(&mut rng, n * NX, 1.0);
    let (s, su) = costs(n);
    let (set, _) = tight_constraints(&lifted, &d_hat, 32);
    // Tighten some rows by two amounts, leave the rest: the tightened set lies inside.
    let by: Vec<f64> = (0..set.len()).map(|r| [0.02, 0.0, 0.01][r % 3]).collect();
    let mut lowered = ConstraintSet::new(n, NX, NU);
    for (row, by) in set.rows().iter().zip(&by) {
        lowered.push(LinearConstraint { rhs: row.rhs - by, ..row.clone() }).expect("valid row");
    }
    for norm in [Norm::L1, Norm::L2, Norm::Linf] {
        for formulation in [Formulation::Sparse, Formulation::Condensed] {
            let settings = settings(norm, 0.1, Difference::First, formulation);
            let mut tightened =
                InputUpdate::new(&lifted, set.clone(), &s, &su, &settings).expect("valid");
            // A solve before the tightening, so that the tightened one is a vector update.
            tightened.solve(d_hat.as_ref()).expect("valid");
            tightened.tighten(&by).expect("finite");
            let a = tightened.solve(d_hat.as_ref()).expect("valid").solution.expect("solved");
            let b = solve(&lifted, lowered.clone(), &settings, &d_hat).solution.expect("solved");
            assert!(
                (a.objective - b.objective).abs() <= 1e-9 * b.objective,
                "{norm:?} {formulation:?}: {} vs {}",
                a.objective,
                b.objective
            );
            let (u, x): (Vec<f64>, Vec<f64>) =
                (a.input.iter().copied().collect(), a.predicted.iter().copied().collect());
            let (violation, _) = lowered.max_violation(&u, &x, &[0.0; NX]);
            assert!(violation < 1e-6, "{norm:?} {formulation:?}: violation {violation:e}");
            // The untightened program's optimum is no higher (and for l2, whose every
            // error counts, lower: the tightening is active).
            let untightened =
                solve(&lifted, set.clone(), &settings, &d_hat).solution.expect("solved");
            assert!(
                untightened.objective <= a.objective * (1.0 + 1e-9),
                "{norm:?} {formulation:?}"
            );
            if norm == Norm::L2 {
                assert!(untightened.objective < a.objective * (1.0 - 1e-6), "{formulation:?}");
            }
            // Zeros give back the program as built.
            tightened.tighten(&vec![0.0; set.len()]).expect("finite");
            let c = tightened.solve(d_hat.as_ref()).expect("valid").solution.expect("solved");
            assert!(
                (c.objective - untightened.objective).abs() <= 1e-9 * untightened.objective,
                "{norm:?} {formulation:?}"
            );
        }
    }
}

#[test]
fn a_tightening_that_is_not_finite_is_an_error_naming_its_row() {
    let n = 4;
    let mut rng = Rng::new(33);
    let lifted = stable_ltv(&mut rng, n, NX, NU);
    let (s, su) = costs(n);
    let mut set = ConstraintSet::new(n, NX, NU);
    set.input_bounds(&U_LO.map(Some), &U_HI.map(Some)).expect("valid");
    let settings = settings(Norm::L2, 0.1, Difference::First, Formulation::Sparse);
    let mut update = InputUpdate::new(&lifted, set.clone(), &s, &su, &settings).expect("valid");
    let mut by = vec![0.0; set.len()];
    by[3] = f64::NAN;
    let error = update.tighten(&by).expect_err("NaN");
    assert!(error.to_string().contains("tightening of row 3 (lower bound)"), "{error}");
}

#[test]
fn an_iteration_limit_is_a_status_not_a_panic() {
    let n = 15;
    let mut rng = Rng::new(3);
    let lifted = stable_ltv(&mut rng, n, NX, NU);
    let d_hat = disturbance(&mut rng, n * NX, 1.0);
    let settings = UpdateSettings { max_iterations: 1, ..UpdateSettings::default() };
    let (set, _) = tight_constraints(&lifted, &d_hat, 13);
    let outcome = solve(&lifted, set, &settings, &d_hat);
    assert_eq!(outcome.status, UpdateStatus::MaxIterations);
    assert!(outcome.solution.is_none());
    assert!(outcome.primal_residual.is_finite() && outcome.dual_residual.is_finite());
}

#[test]
fn bad_inputs_are_errors() {
    let n = 5;
    let mut rng = Rng::new(4);
    let lifted = stable_ltv(&mut rng, n, NX, NU);
    let (s, su) = costs(n);
    let mut update = InputUpdate::new(
        &lifted,
        ConstraintSet::new(n, NX, NU),
        &s,
        &su,
        &UpdateSettings::default(),
    )
    .expect("valid");
    let mut nan = Col::zeros(n * NX);
    nan[4] = f64::NAN;
    let error = update.solve(nan.as_ref()).expect_err("NaN");
    assert!(error.to_string().contains("d_hat[4]"), "{error}");
    let mut set = ConstraintSet::new(n, NX, NU);
    let row = LinearConstraint {
        name: "bad",
        k: 0,
        terms: vec![(Var::Input { k: n, i: 0 }, 1.0)],
        rhs: 0.0,
    };
    assert!(matches!(set.push(row), Err(UpdateError::Constraint { name: "bad", .. })));
    let negative = UpdateSettings { alpha: -1.0, ..UpdateSettings::default() };
    assert!(InputUpdate::new(&lifted, ConstraintSet::new(n, NX, NU), &s, &su, &negative).is_err());
    let regularised =
        UpdateSettings { static_regularization: f64::NAN, ..UpdateSettings::default() };
    assert!(matches!(
        InputUpdate::new(&lifted, ConstraintSet::new(n, NX, NU), &s, &su, &regularised),
        Err(UpdateError::Value { .. })
    ));
}

#[test]
#[should_panic(expected = "d_hat: expected 15 entries, found 3")]
fn an_estimate_of_another_length_panics() {
    let n = 5;
    let lifted = stable_ltv(&mut Rng::new(4), n, NX, NU);
    let (s, su) = costs(n);
    let settings = UpdateSettings::default();
    let mut update = InputUpdate::new(&lifted, ConstraintSet::new(n, NX, NU), &s, &su, &settings)
        .expect("valid");
    let _ = update.solve(Col::zeros(3).as_ref());
}

#[test]
#[should_panic(
    expected = "constraint set: expected 5 samples, 3 states, 2 inputs, found 6 samples"
)]
fn a_constraint_set_of_other_samples_panics() {
    let n = 5;
    let lifted = stable_ltv(&mut Rng::new(4), n, NX, NU);
    let (s, su) = costs(n);
    let wrong = ConstraintSet::new(n + 1, NX, NU);
    let _ = InputUpdate::new(&lifted, wrong, &s, &su, &UpdateSettings::default());
}

#[test]
fn an_update_can_move_to_another_thread() {
    // Monte Carlo campaigns run one update per campaign on rayon's threads.
    fn send<T: Send>() {}
    send::<InputUpdate>();
    send::<ilc_estimation::KalmanFilter>();
}
