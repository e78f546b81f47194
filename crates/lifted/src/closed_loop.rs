//! The lifted closed loop of reference mode: the linearised model of Eq. (6) under a
//! tracking feedback, whose input is the reference deviation instead of the input deviation.

use crate::shape::check_len;
use crate::{LiftedError, LiftedSystem};
use faer::{Col, Mat};
use ilc_dynamics::linearize::{Linearization, Matrix};

/// The lifted system (Eqs. (9)-(11)) of the linearised model `x~(k+1) = A_D(k) x~(k) +
/// B_D(k) u~(k)` (Eq. (6)) closed by the feedback `u~(k) = K(k) (r~(k) - x~(k))`:
/// `A_cl(k) = A_D(k) - B_D(k) K(k)`, `B_cl(k) = B_D(k) K(k)`, with the reference deviation
/// `r~` (`n_x` per sample) as its input, all states measured (`C_D = I`, `D_D = 0`) and no
/// initial deviation. `gains[k]` is `K(k)` (`n_u x n_x`), one per sample, as
/// `ilc_sim::lqr_gains` designs them; the learner then updates `r~` by Eqs. (12)-(19) as it
/// updates `u~` in feedforward.
///
/// # Errors
/// Non-finite entries in the closed-loop matrices (as [`LiftedSystem::new`]).
///
/// # Panics
/// If there is not one gain per sample of `lin`.
#[track_caller]
pub fn closed_loop<const NX: usize, const NU: usize>(
    lin: &Linearization<NX, NU>,
    gains: &[Matrix<NU, NX>],
) -> Result<LiftedSystem, LiftedError> {
    check_len("feedback gains (one per sample)", lin.a.len(), gains.len());
    check_len("B_D (one per A_D)", lin.a.len(), lin.b.len());
    let bk = |k: usize, i: usize, j: usize| {
        (0..NU).map(|l| lin.b[k][i][l] * gains[k][l][j]).sum::<f64>()
    };
    let a = (0..gains.len())
        .map(|k| Mat::from_fn(NX, NX, |i, j| lin.a[k][i][j] - bk(k, i, j)))
        .collect();
    let b = (0..gains.len()).map(|k| Mat::from_fn(NX, NX, |i, j| bk(k, i, j))).collect();
    let x0 = Col::<f64>::zeros(NX);
    LiftedSystem::new(a, b, Mat::identity(NX, NX), Mat::zeros(NX, NX), x0.as_ref())
}

/// The response of the closed loop of [`closed_loop`] to an input `delta(k)` added to the
/// feedback's command, `u~(k) = K(k) (r~(k) - x~(k)) + delta(k)`: the states `x~(1..=N)`
/// (lifted, `N n_x`) of `x~(k+1) = A_cl(k) x~(k) + B_D(k) delta(k)` from `x~(0) = 0`. By
/// superposition, a flight whose engine applied `u_applied(k)` where the feedback commanded
/// `u_commanded(k)` (a clipped or lagged command) flew the closed loop's prediction plus this
/// response to `delta = u_applied - u_commanded`: the measurement of Eq. (13) that subtracts
/// it keeps the clip and the lag out of the disturbance estimate, as
/// `z = y - (G F + H) u_applied` does in feedforward.
///
/// # Panics
/// If there is not one gain and one `delta` per sample of `lin`.
#[track_caller]
pub fn closed_loop_input_response<const NX: usize, const NU: usize>(
    lin: &Linearization<NX, NU>,
    gains: &[Matrix<NU, NX>],
    delta: &[[f64; NU]],
) -> Col<f64> {
    let n = lin.a.len();
    check_len("feedback gains (one per sample)", n, gains.len());
    check_len("B_D (one per A_D)", n, lin.b.len());
    check_len("input perturbations (one per sample)", n, delta.len());
    let mut out = Col::zeros(n * NX);
    let mut x = [0.0; NX];
    for k in 0..n {
        let u: [f64; NU] = std::array::from_fn(|i| {
            delta[k][i] - (0..NX).map(|j| gains[k][i][j] * x[j]).sum::<f64>()
        });
        x = std::array::from_fn(|i| {
            (0..NX).map(|j| lin.a[k][i][j] * x[j]).sum::<f64>()
                + (0..NU).map(|j| lin.b[k][i][j] * u[j]).sum::<f64>()
        });
        for (i, v) in x.iter().enumerate() {
            out[k * NX + i] = *v;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: usize = 6;

    /// A time-varying two-state, one-input model with hand-picked gains.
    fn case() -> (Linearization<2, 1>, Vec<Matrix<1, 2>>) {
        let a = (0..N)
            .map(|k| [[1.0, 0.1 + 0.01 * k as f64], [-0.05, 0.9 - 0.02 * k as f64]])
            .collect();
        let b = (0..N).map(|k| [[0.2], [1.0 + 0.1 * k as f64]]).collect();
        let gains = (0..N).map(|k| [[0.5 - 0.03 * k as f64, 0.8]]).collect();
        (Linearization { a, b, defect: vec![[0.0; 2]; N] }, gains)
    }

    #[test]
    fn the_lifted_closed_loop_predicts_the_feedback_loop_simulated_step_by_step() {
        let (lin, gains) = case();
        let lifted = closed_loop(&lin, &gains).expect("shapes match");
        let r: Vec<[f64; 2]> =
            (0..N).map(|k| [(k as f64 * 0.7).sin(), 0.3 - 0.1 * k as f64]).collect();
        // The loop flown sample by sample: the feedback computes u~, the open-loop model
        // takes it (no lifted algebra).
        let mut x = [0.0; 2];
        let mut simulated = Vec::new();
        for k in 0..N {
            let u = gains[k][0][0] * (r[k][0] - x[0]) + gains[k][0][1] * (r[k][1] - x[1]);
            x = std::array::from_fn(|i| {
                lin.a[k][i][0] * x[0] + lin.a[k][i][1] * x[1] + lin.b[k][i][0] * u
            });
            simulated.extend(x);
        }
        let predicted = lifted.predict(Col::from_fn(2 * N, |q| r[q / 2][q % 2]).as_ref());
        // A handful of products and sums of numbers of order one: a few ulps.
        for (q, expected) in simulated.iter().enumerate() {
            approx::assert_relative_eq!(
                predicted[q],
                *expected,
                epsilon = 1e-14,
                max_relative = 1e-13
            );
        }
        assert_eq!((lifted.nu(), lifted.ny()), (2, 2));
    }

    #[test]
    fn the_closed_loop_free_response_is_the_feedback_loop_from_a_measured_initial_deviation() {
        let (lin, gains) = case();
        let lifted = closed_loop(&lin, &gains).expect("shapes match");
        // The loop flown from x~(0) with the planned reference (r~ = 0): the feedback acts
        // on the state it measures, here exactly the deviation.
        let x0 = [0.8, 0.4];
        let mut x = x0;
        let mut simulated = Vec::new();
        for (k, gain) in gains.iter().enumerate() {
            let u = -(gain[0][0] * x[0] + gain[0][1] * x[1]);
            x = std::array::from_fn(|i| {
                lin.a[k][i][0] * x[0] + lin.a[k][i][1] * x[1] + lin.b[k][i][0] * u
            });
            simulated.extend(x);
        }
        let response = lifted.free_response(Col::from_fn(2, |i| x0[i]).as_ref());
        // As in the test above: a few ulps.
        for (q, expected) in simulated.iter().enumerate() {
            approx::assert_relative_eq!(
                response[q],
                *expected,
                epsilon = 1e-14,
                max_relative = 1e-13
            );
        }
        // Not the open loop's: the feedback changes the response.
        let open = LiftedSystem::new(
            lin.a.iter().map(|m| Mat::from_fn(2, 2, |i, j| m[i][j])).collect(),
            lin.b.iter().map(|m| Mat::from_fn(2, 1, |i, j| m[i][j])).collect(),
            Mat::identity(2, 2),
            Mat::zeros(2, 1),
            Col::from_fn(2, |i| x0[i]).as_ref(),
        )
        .expect("valid");
        assert!((open.d0() - &response).norm_max() > 0.1);
    }

    #[test]
    fn a_clipped_loop_is_the_lifted_prediction_plus_the_response_to_the_clip() {
        let (lin, gains) = case();
        let lifted = closed_loop(&lin, &gains).expect("shapes match");
        let r: Vec<[f64; 2]> =
            (0..N).map(|k| [1.5 * (k as f64 * 0.9).cos(), 0.6 - 0.2 * k as f64]).collect();
        // The loop flown sample by sample with an actuator that clips the command at +-0.4;
        // what it applied against what the feedback commanded is the perturbation.
        let mut x = [0.0; 2];
        let (mut simulated, mut delta) = (Vec::new(), Vec::new());
        for k in 0..N {
            let command = gains[k][0][0] * (r[k][0] - x[0]) + gains[k][0][1] * (r[k][1] - x[1]);
            let applied = command.clamp(-0.4, 0.4);
            delta.push([applied - command]);
            x = std::array::from_fn(|i| {
                lin.a[k][i][0] * x[0] + lin.a[k][i][1] * x[1] + lin.b[k][i][0] * applied
            });
            simulated.extend(x);
        }
        assert!(delta.iter().filter(|d| d[0] != 0.0).count() >= 2, "{delta:?}");
        let predicted = lifted.predict(Col::from_fn(2 * N, |q| r[q / 2][q % 2]).as_ref());
        let response = closed_loop_input_response(&lin, &gains, &delta);
        for (q, expected) in simulated.iter().enumerate() {
            approx::assert_relative_eq!(
                predicted[q] + response[q],
                *expected,
                epsilon = 1e-13,
                max_relative = 1e-12
            );
        }
        // The clip matters: the unclipped prediction misses the flown loop.
        let missed = simulated.iter().zip(predicted.iter()).map(|(s, p)| (s - p).abs());
        assert!(missed.fold(0.0, f64::max) > 0.05);
        // No perturbation, no response.
        let none = closed_loop_input_response(&lin, &gains, &[[0.0]; N]);
        assert_eq!(none.norm_max(), 0.0);
    }

    #[test]
    #[should_panic(expected = "feedback gains (one per sample): expected 6 entries, found 5")]
    fn gains_of_the_wrong_count_panic() {
        let (lin, gains) = case();
        let _ = closed_loop(&lin, &gains[..N - 1]);
    }
}
