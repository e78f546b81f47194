//! Every bad argument and every numerical breakdown is an error naming what failed, never a
//! panic.

use crate::Rng;
use faer::{Col, Mat};
use ilc_estimation::{Covariance, EstimationError, KalmanFilter, KalmanSettings, OmegaSchedule};

fn what_of(error: EstimationError) -> String {
    match error {
        EstimationError::Dimension { what, .. }
        | EstimationError::Value { what, .. }
        | EstimationError::NotPositiveDefinite { what, .. } => what,
        other => panic!("unexpected error {other:?}"),
    }
}

fn expect_dimension<T: std::fmt::Debug>(result: Result<T, EstimationError>, what: &str) {
    match result {
        Err(EstimationError::Dimension { what: found, .. }) => assert_eq!(found, what),
        other => panic!("expected a dimension error on {what}, got {other:?}"),
    }
}

fn expect_value<T: std::fmt::Debug>(result: Result<T, EstimationError>, what: &str) {
    match result {
        Err(EstimationError::Value { what: found, .. }) => assert_eq!(found, what),
        other => panic!("expected a value error on {what}, got {other:?}"),
    }
}

fn unit_settings(nx: usize, ny: usize) -> KalmanSettings {
    KalmanSettings::new(
        Covariance::diagonal(&vec![1.0; nx]).expect("positive"),
        Covariance::diagonal(&vec![0.1; nx]).expect("positive"),
        Covariance::diagonal(&vec![0.5; ny]).expect("positive"),
    )
}

#[test]
fn covariances_are_validated_entry_by_entry() {
    expect_value(Covariance::diagonal(&[1.0, 2.0, -3.0]), "variance[2]");
    expect_value(Covariance::diagonal(&[0.0]), "variance[0]");
    expect_value(Covariance::from_std(&[1.0, f64::NAN]), "std[1]");
    let mut asymmetric = Mat::<f64>::identity(3, 3);
    asymmetric[(2, 0)] = 0.1;
    expect_value(
        Covariance::from_matrix(asymmetric.as_ref()),
        "covariance[(0, 2)] - covariance[(2, 0)]",
    );
    // Eigenvalues 1, 1 + sqrt(2) 0.9 and 1 - sqrt(2) 0.9 < 0: the third pivot fails.
    let indefinite = Mat::from_fn(3, 3, |i, j| {
        if i == j {
            1.0
        } else if i + j == 2 && i != j {
            0.0
        } else {
            0.9
        }
    });
    match Covariance::from_matrix(indefinite.as_ref()) {
        Err(EstimationError::NotPositiveDefinite { what, flight: 0, sample: None }) => {
            assert!(what.contains("pivot 2"), "{what}")
        }
        other => panic!("expected not positive definite, got {other:?}"),
    }
}

#[test]
fn block_constructor_checks_sizes_and_values() {
    let s = unit_settings(3, 2);
    let c = Mat::<f64>::zeros(2, 3);
    let d0 = Col::<f64>::zeros(12);
    assert!(KalmanFilter::block(4, c.as_ref(), &s, d0.as_ref()).is_ok());
    expect_dimension(KalmanFilter::block(0, c.as_ref(), &s, Col::zeros(0).as_ref()), "N");
    expect_dimension(KalmanFilter::block(4, Mat::zeros(3, 3).as_ref(), &s, d0.as_ref()), "C_D");
    expect_dimension(KalmanFilter::block(4, Mat::zeros(2, 2).as_ref(), &s, d0.as_ref()), "C_D");
    expect_dimension(KalmanFilter::block(4, c.as_ref(), &s, Col::zeros(11).as_ref()), "d^_0");
    let mut bad_omega = s.clone();
    bad_omega.omega = Covariance::diagonal(&[1.0, 1.0]).expect("positive");
    expect_dimension(KalmanFilter::block(4, c.as_ref(), &bad_omega, d0.as_ref()), "Omega");
    let mut nan_c = c.clone();
    nan_c[(1, 2)] = f64::NAN;
    expect_value(KalmanFilter::block(4, nan_c.as_ref(), &s, d0.as_ref()), "C_D[(1, 2)]");
    let nan_d0 = Col::from_fn(12, |i| if i == 5 { f64::INFINITY } else { 0.0 });
    expect_value(KalmanFilter::block(4, c.as_ref(), &s, nan_d0.as_ref()), "d^_0[5]");
    let mut bad_schedule = s.clone();
    bad_schedule.omega_schedule = OmegaSchedule::Geometric { ratio: 1.5, floor: 0.1 };
    expect_value(
        KalmanFilter::block(4, c.as_ref(), &bad_schedule, d0.as_ref()),
        "Omega schedule ratio",
    );
    bad_schedule.omega_schedule = OmegaSchedule::Geometric { ratio: 0.5, floor: 0.0 };
    expect_value(
        KalmanFilter::dense_from_block(4, c.as_ref(), &bad_schedule, d0.as_ref()),
        "Omega schedule floor",
    );
}

#[test]
fn update_rejects_wrong_lengths_and_non_finite_measurements() {
    let c = Mat::<f64>::identity(2, 2);
    let s = unit_settings(2, 2);
    for mut filter in [
        KalmanFilter::block(3, c.as_ref(), &s, Col::zeros(6).as_ref()).expect("valid"),
        KalmanFilter::dense_from_block(3, c.as_ref(), &s, Col::zeros(6).as_ref()).expect("valid"),
    ] {
        expect_dimension(filter.update(Col::zeros(5).as_ref()), "z");
        expect_dimension(filter.update(Col::zeros(7).as_ref()), "z");
        let z = Col::from_fn(6, |i| if i == 4 { f64::NAN } else { 1.0 });
        expect_value(filter.update(z.as_ref()), "z[4]");
        let z = Col::from_fn(6, |i| if i == 0 { f64::NEG_INFINITY } else { 1.0 });
        expect_value(filter.update(z.as_ref()), "z[0]");
        assert_eq!(filter.flights(), 0);
        assert!(filter.estimate().iter().all(|&d| d == 0.0));
        filter.update(Col::from_fn(6, |_| 1.0).as_ref()).expect("a good z still works");
        assert_eq!(filter.flights(), 1);
    }
}

#[test]
fn dense_constructor_checks_every_matrix() {
    let mut rng = Rng::new(3);
    let (n, nx, m) = (2, 2, 3);
    let g = rng.mat(m, n * nx);
    let p0 = rng.spd(n * nx, 1.0);
    let omega = rng.spd(n * nx, 0.1);
    let meas = rng.spd(m, 0.5);
    let d0 = Col::<f64>::zeros(n * nx);
    let dense = |g: &Mat<f64>, p0: &Mat<f64>, omega: &Mat<f64>, meas: &Mat<f64>| {
        KalmanFilter::dense(
            n,
            g.clone(),
            p0.clone(),
            omega.clone(),
            meas.clone(),
            OmegaSchedule::Constant,
            d0.as_ref(),
        )
    };
    assert!(dense(&g, &p0, &omega, &meas).is_ok());

    let mut asymmetric = p0.clone();
    asymmetric[(0, 3)] += 1e-6;
    expect_value(dense(&g, &asymmetric, &omega, &meas), "P0[(0, 3)] - P0[(3, 0)]");

    // An indefinite M: an error naming M, not a panic.
    let mut indefinite = meas.clone();
    indefinite[(1, 1)] = -1.0;
    match dense(&g, &p0, &omega, &indefinite) {
        Err(EstimationError::NotPositiveDefinite { what, flight: 0, sample: None }) => {
            assert!(what.starts_with("M "), "{what}")
        }
        other => panic!("expected M not positive definite, got {other:?}"),
    }
    let mut semidefinite = omega.clone();
    semidefinite.fill(0.0);
    assert!(
        what_of(dense(&g, &p0, &semidefinite, &meas).expect_err("zero Omega")).starts_with("Omega")
    );

    expect_dimension(dense(&g, &rng.spd(3, 1.0), &omega, &meas), "P0");
    expect_dimension(dense(&g, &p0, &rng.spd(5, 1.0), &meas), "Omega");
    expect_dimension(dense(&g, &p0, &omega, &rng.spd(4, 1.0)), "M");
    expect_dimension(dense(&rng.mat(m, 5), &p0, &omega, &meas), "G");
    expect_dimension(dense(&Mat::zeros(0, 4), &p0, &omega, &meas), "G");
    let mut nan_g = g.clone();
    nan_g[(2, 1)] = f64::NAN;
    expect_value(dense(&nan_g, &p0, &omega, &meas), "G[(2, 1)]");
    // N must divide the state length.
    expect_dimension(
        KalmanFilter::dense(3, g, p0, omega, meas, OmegaSchedule::Constant, d0.as_ref()),
        "d^_0",
    );
}

#[test]
fn a_singular_innovation_covariance_names_the_flight() {
    // G = [[1, 1], [1, 1]] and M = 1e-300 I: G P^- G^T is exactly singular in floating
    // point and M vanishes against it, so the second pivot of S is 4 - 16 / 4 = 0.
    let g = Mat::from_fn(2, 2, |_, _| 1.0);
    let tiny = KalmanSettings::new(
        Covariance::diagonal(&[1.0, 1.0]).expect("positive"),
        Covariance::diagonal(&[1.0, 1.0]).expect("positive"),
        Covariance::diagonal(&[1e-300, 1e-300]).expect("positive"),
    );
    let d0 = Col::<f64>::zeros(6);
    let mut block = KalmanFilter::block(3, g.as_ref(), &tiny, d0.as_ref()).expect("valid");
    let mut dense =
        KalmanFilter::dense_from_block(3, g.as_ref(), &tiny, d0.as_ref()).expect("valid");
    let z = Col::from_fn(6, |i| i as f64);
    match block.update(z.as_ref()) {
        Err(EstimationError::NotPositiveDefinite { what, flight: 1, sample: Some(0) }) => {
            assert!(what.starts_with("innovation covariance S"), "{what}")
        }
        other => panic!("expected S not PD at flight 1, sample 0, got {other:?}"),
    }
    match dense.update(z.as_ref()) {
        Err(EstimationError::NotPositiveDefinite { what, flight: 1, sample: None }) => {
            assert!(what.starts_with("innovation covariance S"), "{what}")
        }
        other => panic!("expected S not PD at flight 1, got {other:?}"),
    }
    assert_eq!((block.flights(), dense.flights()), (0, 0));

    // Overflow: P^- = 1e308 + 1e308 = inf, so S has an infinite pivot, also reported.
    let huge = KalmanSettings::new(
        Covariance::diagonal(&[1e308]).expect("finite"),
        Covariance::diagonal(&[1e308]).expect("finite"),
        Covariance::diagonal(&[1.0]).expect("positive"),
    );
    let one = Mat::from_fn(1, 1, |_, _| 1.0);
    let mut filter =
        KalmanFilter::block(2, one.as_ref(), &huge, Col::zeros(2).as_ref()).expect("valid");
    let error = filter.update(Col::zeros(2).as_ref()).expect_err("overflow");
    assert_eq!(
        error.to_string(),
        "innovation covariance S (pivot 0 not positive and finite) is not positive definite (flight 1, sample 0)"
    );
}
