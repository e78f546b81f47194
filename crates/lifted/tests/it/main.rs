//! Integration tests of ilc-lifted: the lifted operators against their definitions (Eq. (11)
//! chains, dense products) and the lifted prediction against the nonlinear simulation.

use approx::assert_relative_eq;
use faer::linalg::matmul::matmul;
use faer::{Accum, Col, Mat, Par};
use ilc_dynamics::linearize::{Linearization, linearize_along};
use ilc_dynamics::reference::{ExampleClimb, SteadyClimb, example_climb};
use ilc_dynamics::{Discretization, OutputSelection, VerticalModel, rollout, vertical};
use ilc_lifted::{LiftedError, LiftedSystem, Scaling};

const N: usize = 40;

struct Case {
    model: VerticalModel,
    disc: Discretization,
    states: Vec<[f64; 5]>,
    inputs: Vec<[f64; 2]>,
    lin: Linearization<5, 2>,
}

fn case(n: usize) -> Case {
    let disc = Discretization::new(2.0);
    let targets = SteadyClimb {
        tas_m_s: 165.0,
        gamma_rad: 0.07,
        speed_gain_per_s: 0.05,
        gamma_gain_per_s: 0.2,
    };
    let ExampleClimb { model, states, inputs } =
        example_climb(&disc, &targets, n).expect("bundled A320");
    let lin = linearize_along(&model, &disc, &states, &inputs).expect("linearises");
    Case { model, disc, states, inputs, lin }
}

/// Deterministic pseudo-random entries in [-1, 1).
fn noise(len: usize, seed: u64) -> Col<f64> {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    Col::from_fn(len, |_| {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    })
}

fn lifted(c: &Case, x0: &[f64; 5]) -> LiftedSystem {
    LiftedSystem::from_linearization(&c.lin, &OutputSelection::all(5), x0).expect("valid")
}

/// F(l, m) (1-based, Eq. (11)) by the explicit chain A_D(l-1) ... A_D(m) B_D(m-1).
fn chain_block(sys: &LiftedSystem, l: usize, m: usize) -> Mat<f64> {
    let mut block = sys.b(m - 1).to_owned();
    for k in m..l {
        let mut next = Mat::zeros(5, 2);
        matmul(next.as_mut(), Accum::Replace, sys.a(k), block.as_ref(), 1.0, Par::Seq);
        block = next;
    }
    block
}

#[test]
fn dense_f_is_block_lower_triangular_and_equals_the_chains_of_eq_11() {
    let c = case(N);
    let sys = lifted(&c, &[0.0; 5]);
    let f = sys.f_dense();
    assert_eq!((f.nrows(), f.ncols()), (N * 5, N * 2));
    for l in 1..=N {
        for m in 1..=N {
            let block = f.as_ref().submatrix((l - 1) * 5, (m - 1) * 2, 5, 2);
            let expected = if m > l { Mat::zeros(5, 2) } else { chain_block(&sys, l, m) };
            if m == l {
                assert_eq!(
                    block.to_owned(),
                    sys.b(l - 1).to_owned(),
                    "F({l},{l}) = B_D({})",
                    l - 1
                );
            }
            for i in 0..5 {
                for j in 0..2 {
                    let e = expected[(i, j)];
                    assert!(
                        (block[(i, j)] - e).abs() <= 1e-12 * e.abs().max(1e-300),
                        "F({l},{m})[{i}][{j}]"
                    );
                }
            }
        }
    }
}

#[test]
fn matrix_free_products_equal_the_dense_ones_and_are_adjoint() {
    let c = case(N);
    let sys = lifted(&c, &[1.0, 0.01, 5.0, -3.0, 20.0]);
    let f = sys.f_dense();
    for seed in 0..5 {
        let u = noise(N * 2, seed);
        let v = noise(N * 5, seed + 100);
        let fu = sys.apply_f(u.as_ref());
        let dense_fu = &f * &u;
        let ftv = sys.apply_f_transpose(v.as_ref());
        let dense_ftv = f.transpose() * &v;
        // Both sides sum the same products in another order: agreement to rounding of the
        // largest entries of F times the vector norms.
        let scale = f.norm_max() * (N as f64);
        assert!((&fu - &dense_fu).norm_max() <= 1e-13 * scale, "F u");
        assert!((&ftv - &dense_ftv).norm_max() <= 1e-13 * scale, "F^T v");
        let lhs = fu.transpose() * &v;
        let rhs = u.transpose() * &ftv;
        assert_relative_eq!(lhs, rhs, max_relative = 1e-12);
    }
}

#[test]
fn free_response_is_the_product_of_the_state_transitions() {
    let c = case(N);
    let x0 = [2.0, -0.01, 10.0, 5.0, -50.0];
    let sys = lifted(&c, &x0);
    let mut z = Col::from_fn(5, |i| x0[i]);
    for k in 0..N {
        z = sys.a(k) * &z;
        for i in 0..5 {
            assert_relative_eq!(sys.d0()[k * 5 + i], z[i], max_relative = 1e-12, epsilon = 1e-12);
        }
    }
}

#[test]
fn free_response_of_any_initial_deviation_is_the_d0_of_a_system_built_with_it() {
    let c = case(N);
    let x0 = [2.0, -0.01, 10.0, 5.0, -50.0];
    // A system built without an initial deviation, as a campaign builds it, gives the free
    // response of a flight's deviation on request: the one a system built with it holds.
    let plain = lifted(&c, &[0.0; 5]);
    let response = plain.free_response(Col::from_fn(5, |i| x0[i]).as_ref());
    let built = lifted(&c, &x0);
    assert_eq!(response, built.d0().to_owned());
    assert_eq!(plain.free_response(Col::zeros(5).as_ref()), Col::<f64>::zeros(N * 5));
    // And it is linear in the deviation: twice the deviation, twice the response (exact in
    // binary floating point).
    let doubled = plain.free_response(Col::from_fn(5, |i| 2.0 * x0[i]).as_ref());
    assert_eq!(doubled, Col::from_fn(N * 5, |r| 2.0 * response[r]));
}

#[test]
fn free_response_matches_the_nonlinear_flight_from_a_perturbed_gate_to_second_order() {
    // The planned inputs flown from a gate state off the plan: the nonlinear step map against
    // the free response of the lifted model linearised along the plan.
    let c = case(N);
    let sys = lifted(&c, &[0.0; 5]);
    let base_dx0 = [2.5, 0.005, 300.0, 30.0, 300.0];
    let residual = |eps: f64| {
        let dx0: [f64; 5] = std::array::from_fn(|i| eps * base_dx0[i]);
        let x0: [f64; 5] = std::array::from_fn(|i| c.states[0][i] + dx0[i]);
        let flown = rollout(&c.model, &c.disc, &x0, &c.inputs);
        let predicted = sys.free_response(Col::from_fn(5, |i| dx0[i]).as_ref());
        // Scaled units, as in the test below.
        let scale = [1.0, 0.01, 10.0, 1.0, 1.0];
        let (mut worst, mut deviation) = (0.0f64, 0.0f64);
        for k in 0..N {
            for i in 0..5 {
                let actual = flown[k + 1][i] - c.states[k + 1][i];
                worst = worst.max((actual - predicted[k * 5 + i]).abs() / scale[i]);
                deviation = deviation.max(actual.abs() / scale[i]);
            }
        }
        (worst, deviation)
    };
    let (r1, d1) = residual(1.0);
    let (r2, _) = residual(0.5);
    let (r4, _) = residual(0.25);
    assert!(r1 < 0.05 * d1, "residual {r1} vs deviation {d1}");
    for ratio in [r1 / r2, r2 / r4] {
        assert!((3.5..=4.5).contains(&ratio), "residual ratio {ratio} ({r1}, {r2}, {r4})");
    }
}

#[test]
#[should_panic(expected = "x~(0): expected 5 entries, found 4")]
fn free_response_of_a_deviation_of_another_length_panics() {
    let c = case(4);
    let _ = lifted(&c, &[0.0; 5]).free_response(Col::zeros(4).as_ref());
}

#[test]
fn lifted_prediction_matches_the_nonlinear_model_to_second_order() {
    let c = case(N);
    let base_du = noise(N * 2, 7);
    let base_dx0 = [0.5, 0.002, 0.0, 2.0, 10.0];
    // Deviations of a few hundred newtons of thrust and a few thousandths of C_L.
    let input_scale = [500.0, 0.004];
    let residual = |eps: f64| {
        let dx0: [f64; 5] = std::array::from_fn(|i| eps * base_dx0[i]);
        let sys = lifted(&c, &dx0);
        let du = Col::from_fn(N * 2, |r| eps * input_scale[r % 2] * base_du[r]);
        let inputs: Vec<[f64; 2]> = c
            .inputs
            .iter()
            .enumerate()
            .map(|(k, u)| [u[0] + du[2 * k], u[1] + du[2 * k + 1]])
            .collect();
        let x0: [f64; 5] = std::array::from_fn(|i| c.states[0][i] + dx0[i]);
        let flown = rollout(&c.model, &c.disc, &x0, &inputs);
        let predicted = sys.predict(du.as_ref());
        // Compare in scaled units so that metres and kilograms weigh alike.
        let scale = [1.0, 0.01, 10.0, 1.0, 1.0];
        let mut worst = 0.0f64;
        let mut deviation = 0.0f64;
        for k in 0..N {
            for i in 0..5 {
                let actual = flown[k + 1][i] - c.states[k + 1][i];
                worst = worst.max((actual - predicted[k * 5 + i]).abs() / scale[i]);
                deviation = deviation.max(actual.abs() / scale[i]);
            }
        }
        (worst, deviation)
    };
    let (r1, d1) = residual(1.0);
    let (r2, _) = residual(0.5);
    let (r4, _) = residual(0.25);
    // The linear part is exact to first order: the residual is a small part of the
    // deviation, and it drops about 4x when the perturbation is halved.
    assert!(r1 < 0.05 * d1, "residual {r1} vs deviation {d1}");
    for ratio in [r1 / r2, r2 / r4] {
        assert!((3.5..=4.5).contains(&ratio), "residual ratio {ratio} ({r1}, {r2}, {r4})");
    }
}

#[test]
fn outputs_follow_the_selection() {
    let c = case(10);
    let selection = OutputSelection::of(5, &[vertical::H, vertical::V]).expect("valid");
    let sys = LiftedSystem::from_linearization(&c.lin, &selection, &[0.0; 5]).expect("valid");
    assert_eq!(sys.ny(), 2);
    let x = noise(50, 1);
    let u = noise(20, 2);
    let y = sys.output(x.as_ref(), u.as_ref());
    for k in 0..10 {
        assert_eq!(y[2 * k], x[5 * k + vertical::H]);
        assert_eq!(y[2 * k + 1], x[5 * k + vertical::V]);
    }
    let dense = sys.g_dense() * &x + sys.h_dense() * &u;
    assert!((&dense - &y).norm_max() == 0.0);
}

#[test]
fn scaling_and_the_weighted_error_of_eq_24() {
    let scale = [10.0, 0.01, 100.0, 30.0, 50.0];
    let weight = [1.0, 1.0, 0.5, 2.0, 0.0];
    let time = [1.0, 2.0, 0.5];
    let s = Scaling::new(3, &scale, &weight, Some(&time)).expect("valid");
    let y = noise(15, 3);
    let mut sum = 0.0;
    for k in 0..3 {
        for i in 0..5 {
            let v = time[k] * weight[i] / scale[i] * y[5 * k + i];
            sum += v * v;
        }
    }
    assert_relative_eq!(s.weighted_error(y.as_ref()), sum.sqrt(), max_relative = 1e-14);
    assert_eq!(s.diagonal()[5 + 3], 2.0 * 2.0 / 30.0);
    assert_relative_eq!(
        Scaling::identity(3, 5).weighted_error(y.as_ref()),
        y.norm_l2(),
        max_relative = 1e-15
    );
    let err = Scaling::new(3, &[1.0, 0.0, 1.0, 1.0, 1.0], &[1.0; 5], None).expect_err("zero scale");
    assert_eq!(
        err,
        LiftedError::Value {
            what: "scale[1]".into(),
            value: 0.0,
            expected: "a finite, positive number"
        }
    );
    assert_eq!(err.to_string(), "scale[1] = 0: expected a finite, positive number");
    let err = Scaling::new(3, &scale, &weight, Some(&[1.0, f64::NAN, 1.0])).expect_err("NaN");
    assert_eq!(err.to_string(), "time_weight[1] = NaN: expected a finite, non-negative number");
}

#[test]
#[should_panic(expected = "scaling weights: expected 5 weights, one per scale, found 4")]
fn scaling_weights_of_another_length_panic() {
    let _ = Scaling::new(3, &[1.0; 5], &[1.0; 4], None);
}

#[test]
#[should_panic(expected = "time weights (one per sample): expected 2 entries, found 3")]
fn time_weights_of_another_length_panic() {
    let _ = Scaling::new(2, &[1.0; 5], &[1.0; 5], Some(&[1.0; 3]));
}

/// A lifted system of three samples with `n_x = 2`, `n_u = 1`, with `b_count` matrices
/// `B_D` and an `x~(0)` of `x0_len` entries.
fn lifted_with(b_count: usize, x0_len: usize) -> Result<LiftedSystem, LiftedError> {
    let a = vec![Mat::<f64>::identity(2, 2); 3];
    let b = vec![Mat::<f64>::zeros(2, 1); b_count];
    LiftedSystem::new(a, b, Mat::identity(2, 2), Mat::zeros(2, 1), Col::zeros(x0_len).as_ref())
}

#[test]
#[should_panic(expected = "B_D: expected 3 matrices (one per A_D), found 2")]
fn a_missing_input_matrix_panics() {
    let _ = lifted_with(2, 2);
}

#[test]
#[should_panic(expected = "x~(0): expected 2 entries, found 3")]
fn an_initial_deviation_of_another_length_panics() {
    let _ = lifted_with(3, 3);
}

#[test]
#[should_panic(expected = "u: expected 3 entries, found 2")]
fn an_input_of_another_length_panics() {
    let lifted = lifted_with(3, 2).expect("consistent and finite");
    let _ = lifted.apply_f(Col::zeros(2).as_ref());
}

#[test]
fn a_non_finite_matrix_entry_is_an_error() {
    assert!(lifted_with(3, 2).is_ok());
    let mut a = vec![Mat::<f64>::identity(2, 2); 3];
    a[1][(0, 1)] = f64::INFINITY;
    let b = vec![Mat::<f64>::zeros(2, 1); 3];
    let err =
        LiftedSystem::new(a, b, Mat::identity(2, 2), Mat::zeros(2, 1), Col::zeros(2).as_ref())
            .expect_err("infinite A_D(1)");
    assert_eq!(err.to_string(), "A_D(1)[(0, 1)] = inf: expected a finite number");
}
