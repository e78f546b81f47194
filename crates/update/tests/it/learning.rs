//! A synthetic learning loop (Eqs. (12)-(16)) on a linear plant with a fixed disturbance and
//! no noise: the Kalman filter of ilc-estimation feeds the update, and the tracking error of
//! each flight, computed from the plant itself, must fall monotonically to solver precision.

use crate::random::{Rng, disturbance, stable_ltv};
use faer::Col;
use ilc_estimation::{Covariance, KalmanFilter, KalmanSettings, input_free_measurement};
use ilc_lifted::Scaling;
use ilc_update::{ConstraintSet, Formulation, InputUpdate, Norm, UpdateSettings};

#[test]
fn the_error_falls_monotonically_to_solver_precision() {
    // n_u = n_x, so F (block lower-triangular with invertible B_D(k)) is square and the
    // disturbance can be cancelled exactly.
    let (n, nx, nu) = (30, 3, 3);
    let mut rng = Rng::new(99);
    let lifted = stable_ltv(&mut rng, n, nx, nu);
    let d_true = disturbance(&mut rng, n * nx, 2.0);
    // A trusting filter (M = 1e-12 against Omega = 1: gain 1 - 1e-12, one flight learns almost
    // all) and a cautious one (M = 0.1: steady gain 0.92, the error shrinks about 12x per
    // flight, so it needs about 7 flights to fall by 1e7).
    for (measurement_variance, flights, formulation) in [
        (1e-12, 6, Formulation::Sparse),
        (1e-12, 6, Formulation::Condensed),
        (0.1, 12, Formulation::Sparse),
        (0.1, 12, Formulation::Condensed),
    ] {
        let settings = KalmanSettings::new(
            Covariance::diagonal(&[1.0; 3]).expect("positive"),
            Covariance::diagonal(&[1.0; 3]).expect("positive"),
            Covariance::diagonal(&[measurement_variance; 3]).expect("positive"),
        );
        let mut set = ConstraintSet::new(n, nx, nu);
        // Loose bounds: rows in the program, none active.
        set.input_bounds(&[Some(-1e3); 3], &[Some(1e3); 3]).expect("valid");
        let update_settings = UpdateSettings { norm: Norm::L2, formulation, ..Default::default() };
        let (s, su) = (Scaling::identity(n, nx), Scaling::identity(n, nu));
        let mut update = InputUpdate::new(&lifted, set, &s, &su, &update_settings).expect("valid");
        let mut filter =
            KalmanFilter::block(n, lifted.c(), &settings, lifted.d0()).expect("valid filter");
        let mut u = Col::<f64>::zeros(n * nu);
        let mut errors = Vec::new();
        for _flight in 0..flights {
            // The plant: x = F u + d_true, all states measured without noise (Eq. (12)).
            let mut x = lifted.apply_f(u.as_ref());
            x += &d_true;
            errors.push(s.weighted_error(x.as_ref()));
            let z = input_free_measurement(&lifted, u.as_ref(), x.as_ref()).expect("sizes");
            filter.update(z.as_ref()).expect("positive definite");
            let outcome = update.solve(filter.estimate()).expect("valid");
            u = outcome.solution.expect("solved").input;
        }
        let floor = 1e-7 * errors[0];
        for j in 1..errors.len() {
            assert!(
                errors[j] < errors[j - 1] || errors[j - 1] < floor,
                "{formulation:?}: e_w rose from {:e} to {:e} at flight {}",
                errors[j - 1],
                errors[j],
                j + 1
            );
        }
        let last = errors[errors.len() - 1];
        assert!(last < floor, "{formulation:?}: e_w {errors:?}");
    }
}
