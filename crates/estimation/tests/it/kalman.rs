//! The filter against hand-derived closed forms: scalar flights, Riccati fixed points, the
//! Joseph form under a tiny measurement noise, and convergence on a noiseless disturbance.

use crate::{
    Rng, max_abs, relative_difference, settings, spd_inverse, symmetric_positive_definite,
};
use approx::assert_relative_eq;
use faer::{Col, Mat};
use ilc_estimation::{Covariance, EstimationError, KalmanFilter, KalmanSettings, OmegaSchedule};
use proptest::prelude::*;

fn scalar(p0: f64, omega: f64, m: f64, schedule: OmegaSchedule) -> KalmanSettings {
    KalmanSettings {
        p0: Covariance::diagonal(&[p0]).expect("positive"),
        omega: Covariance::diagonal(&[omega]).expect("positive"),
        measurement: Covariance::diagonal(&[m]).expect("positive"),
        omega_schedule: schedule,
    }
}

fn one(value: f64) -> Col<f64> {
    Col::from_fn(1, |_| value)
}

fn both_paths(c: f64, settings: &KalmanSettings, d0: f64) -> [KalmanFilter; 2] {
    let c = Mat::from_fn(1, 1, |_, _| c);
    let d0 = one(d0);
    [
        KalmanFilter::block(1, c.as_ref(), settings, d0.as_ref()).expect("valid"),
        KalmanFilter::dense_from_block(1, c.as_ref(), settings, d0.as_ref()).expect("valid"),
    ]
}

/// One scalar flight by hand: `P^- = P + f Om`, `K = P^- c / (c^2 P^- + M)`,
/// `d = d + K (z - c d)`, `P = (1 - K c) P^-`. Returns `(K, d, P)`.
fn scalar_flight(c: f64, p: f64, omega: f64, m: f64, d: f64, z: f64) -> (f64, f64, f64) {
    let prior = p + omega;
    let gain = prior * c / (c * c * prior + m);
    (gain, d + gain * (z - c * d), (1.0 - gain * c) * prior)
}

#[test]
fn scalar_closed_form_two_flights() {
    // Tolerance: a handful of roundoffs on O(1) numbers; the filter's Joseph form and the
    // hand formula (1 - K) P^- differ by roundoff only.
    let (p0, om, m, d0) = (2.0, 0.5, 1.5, 0.3);
    for mut filter in both_paths(1.0, &scalar(p0, om, m, OmegaSchedule::Constant), d0) {
        filter.update(one(1.7).as_ref()).expect("PD");
        let k1 = (p0 + om) / (p0 + om + m);
        let d1 = d0 + k1 * (1.7 - d0);
        let p1 = (1.0 - k1) * (p0 + om);
        assert_relative_eq!(filter.estimate()[0], d1, max_relative = 1e-14);
        assert_relative_eq!(filter.variance()[0], p1, max_relative = 1e-14);

        filter.update(one(-0.4).as_ref()).expect("PD");
        let k2 = (p1 + om) / (p1 + om + m);
        let d2 = d1 + k2 * (-0.4 - d1);
        let p2 = (1.0 - k2) * (p1 + om);
        assert_relative_eq!(filter.estimate()[0], d2, max_relative = 1e-14);
        assert_relative_eq!(filter.variance()[0], p2, max_relative = 1e-14);
        assert_eq!(filter.flights(), 2);
    }
}

#[test]
fn scalar_gain_with_c_two() {
    let (p0, om, m, d0) = (1.0, 0.25, 0.5, -1.0);
    for mut filter in both_paths(2.0, &scalar(p0, om, m, OmegaSchedule::Constant), d0) {
        let (mut d, mut p) = (d0, p0);
        for z in [3.0, 2.5, -1.0] {
            filter.update(one(z).as_ref()).expect("PD");
            let (gain, d_next, p_next) = scalar_flight(2.0, p, om, m, d, z);
            // K = P^- C / (C^2 P^- + M) and P = (1 - K C) P^- = P^- M / (C^2 P^- + M).
            assert_relative_eq!(gain, (p + om) * 2.0 / (4.0 * (p + om) + m), max_relative = 1e-15);
            (d, p) = (d_next, p_next);
            // Absolute 1e-14 on O(1) values: d + K (z - c d) may cancel to a small result.
            assert_relative_eq!(filter.estimate()[0], d, epsilon = 1e-14, max_relative = 1e-14);
            assert_relative_eq!(filter.variance()[0], p, max_relative = 1e-14);
        }
    }
}

#[test]
fn geometric_schedule_scales_omega_per_flight() {
    let (p0, om, m) = (1.0, 0.8, 1.0);
    let schedule = OmegaSchedule::geometric(0.5, 0.2).expect("valid");
    for mut filter in both_paths(1.0, &scalar(p0, om, m, schedule), 0.0) {
        let mut p = p0;
        // Factors 1, 0.5, 0.25, 0.2, 0.2 on Omega at flights 1..5.
        for (j, factor) in (1..=5).zip([1.0, 0.5, 0.25, 0.2, 0.2]) {
            assert_eq!(schedule.factor(j), factor);
            filter.update(one(0.0).as_ref()).expect("PD");
            p = scalar_flight(1.0, p, factor * om, m, 0.0, 0.0).2;
            assert_relative_eq!(filter.variance()[0], p, max_relative = 1e-14);
        }
    }
}

proptest! {
    #[test]
    fn scalar_flight_matches_the_formula(
        c in prop_oneof![-3.0..-0.1, 0.1..3.0f64],
        p0 in 1e-3..1e3f64,
        om in 1e-3..1e3f64,
        m in 1e-3..1e3f64,
        d0 in -10.0..10.0f64,
        z in -10.0..10.0f64,
    ) {
        for mut filter in both_paths(c, &scalar(p0, om, m, OmegaSchedule::Constant), d0) {
            filter.update(one(z).as_ref()).expect("PD");
            let (_, d, p) = scalar_flight(c, p0, om, m, d0, z);
            // Relative 1e-12: the Joseph form (1 - Kc)^2 P^- + K^2 M against (1 - Kc) P^-
            // cancels when Kc is near 1 (c^2 P^- >> M), losing up to ~1e6 * eps here.
            prop_assert!((filter.estimate()[0] - d).abs() <= 1e-12 * (d.abs() + d0.abs() + z.abs() / c.abs()));
            prop_assert!((filter.variance()[0] - p).abs() <= 1e-10 * p);
        }
    }
}

/// The stationary prior of the scalar random walk seen directly (C = 1). With
/// `P = P^- M / (P^- + M)` and `P^-_next = P + Om`, the fixed point satisfies
/// `P^- (P^- + M) = P^- M + Om (P^- + M)`, i.e. `P^-^2 - Om P^- - Om M = 0`, whose positive
/// root is `P^- = (Om + sqrt(Om^2 + 4 Om M)) / 2`; then `K = P^- / (P^- + M)`.
fn riccati_prior(om: f64, m: f64) -> f64 {
    (om + (om * om + 4.0 * om * m).sqrt()) / 2.0
}

#[test]
fn scalar_steady_state_is_the_riccati_fixed_point() {
    for (p0, om, m) in [(5.0, 0.1, 1.0), (1e-3, 2.0, 0.01), (100.0, 1e-4, 3.0)] {
        let prior = riccati_prior(om, m);
        let gain = prior / (prior + m);
        for mut filter in both_paths(1.0, &scalar(p0, om, m, OmegaSchedule::Constant), 0.0) {
            // The error in P^- contracts by (1 - K)^2 per flight; the slowest case above has
            // K ~ 0.006, so 1e-12 needs ~2300 flights. 5000 leaves margin.
            for _ in 0..5000 {
                filter.update(one(0.0).as_ref()).expect("PD");
            }
            assert_relative_eq!(filter.variance()[0], prior - om, max_relative = 1e-12);
            // With d^ = 0 and z = 1 the next estimate is the gain itself.
            filter.update(one(1.0).as_ref()).expect("PD");
            assert_relative_eq!(filter.estimate()[0], gain, max_relative = 1e-12);
        }
    }
}

/// `||A||_max ||A^{-1}||_max n`: a cheap upper bound on the 2-norm condition number.
fn condition_bound(a: &Mat<f64>) -> f64 {
    max_abs(a.as_ref()) * max_abs(spd_inverse(a.as_ref()).as_ref()) * a.nrows() as f64
}

#[test]
fn matrix_steady_state_satisfies_the_information_form() {
    // n_y >= n_x with C of full column rank: (I, C) is observable, so a steady state exists.
    // (With n_y < n_x there is none; see the next test.)
    let (nx, ny) = (3, 4);
    for seed in [1, 2, 3] {
        let mut rng = Rng::new(seed);
        let c = rng.mat(ny, nx);
        let omega = rng.spd(nx, 0.3);
        let m = rng.spd(ny, 1.0);
        let p0 = rng.spd(nx, 10.0);
        let s = settings(&p0, &omega, &m, OmegaSchedule::Constant);
        let mut filter =
            KalmanFilter::block(2, c.as_ref(), &s, Col::zeros(2 * nx).as_ref()).expect("valid");
        for _ in 0..2000 {
            filter.update(Col::zeros(2 * ny).as_ref()).expect("PD");
        }
        let p = filter.covariance_block(1).expect("sample 1").to_owned();
        // Independent of the covariance form implemented: at the fixed point the posterior
        // information is the prior information plus the measurement information,
        // P^{-1} = (P + Om)^{-1} + C^T M^{-1} C.
        let lhs = spd_inverse(p.as_ref());
        let prior = &p + &omega;
        let rhs = spd_inverse(prior.as_ref()) + c.transpose() * spd_inverse(m.as_ref()) * &c;
        let residual = max_abs((&lhs - &rhs).as_ref()) / max_abs(lhs.as_ref());
        // Each inverse carries a relative error of about cond * eps; the converged P itself
        // carries the same through the Joseph form. 100 * eps * (cond(P) + cond(P + Om) +
        // cond(M)) bounds the sum with margin: measured residuals 2e-16..7e-16 against
        // tolerances 5e-13..1e-12.
        let tolerance = 100.0
            * f64::EPSILON
            * (condition_bound(&p) + condition_bound(&prior) + condition_bound(&m));
        assert!(
            residual < tolerance,
            "seed {seed}: residual {residual:e}, tolerance {tolerance:e}"
        );
        assert!(tolerance < 1e-10, "seed {seed}: ill-conditioned test case ({tolerance:e})");
    }
}

#[test]
fn unobservable_direction_has_no_steady_state() {
    // n_x = 3, n_y = 2: the direction v in the null space of C is never measured, so its
    // variance grows without bound, asymptotically linearly in the number of flights.
    let mut rng = Rng::new(11);
    let c = rng.mat(2, 3);
    let v = [
        c[(0, 1)] * c[(1, 2)] - c[(0, 2)] * c[(1, 1)],
        c[(0, 2)] * c[(1, 0)] - c[(0, 0)] * c[(1, 2)],
        c[(0, 0)] * c[(1, 1)] - c[(0, 1)] * c[(1, 0)],
    ];
    let s = settings(&rng.spd(3, 1.0), &rng.spd(3, 0.1), &rng.spd(2, 0.5), OmegaSchedule::Constant);
    let mut filter = KalmanFilter::block(1, c.as_ref(), &s, Col::zeros(3).as_ref()).expect("valid");
    let mut along_v = Vec::new();
    for flight in 1..=600 {
        filter.update(Col::zeros(2).as_ref()).expect("PD");
        if flight % 200 == 0 {
            let p = filter.covariance_block(0).expect("sample 0");
            let quadratic: f64 =
                (0..3).map(|i| (0..3).map(|j| v[i] * p[(i, j)] * v[j]).sum::<f64>()).sum();
            along_v.push(quadratic);
        }
    }
    let (first, second) = (along_v[1] - along_v[0], along_v[2] - along_v[1]);
    assert!(first > 0.0 && along_v[2] > 2.0 * along_v[0], "{along_v:?}");
    // The transient has died out after 200 flights, so the growth is linear to roundoff
    // (measured 5e-15 relative).
    assert_relative_eq!(first, second, max_relative = 1e-11);
}

/// `||A - A^T||_max / ||A||_max`.
fn asymmetry(a: &Mat<f64>) -> f64 {
    max_abs((a - a.transpose()).as_ref()) / max_abs(a.as_ref())
}

#[test]
fn joseph_form_keeps_p_symmetric_and_positive_definite_under_tiny_noise() {
    // M is 1e-12 of G P^- G^T, so K G is I to ~1e-12: (I - K G) P^- is a difference of
    // nearly equal numbers, which the simple form turns into asymmetric (and eventually
    // indefinite) covariances; the Joseph form adds two PSD terms instead.
    let (n, nx, ny) = (2, 3, 3);
    let mut rng = Rng::new(7);
    let c = rng.mat(ny, nx);
    let p0 = rng.spd(nx, 1.0);
    let omega = rng.spd(nx, 1e-2);
    let m = rng.spd(ny, 1e-14);
    let s = settings(&p0, &omega, &m, OmegaSchedule::Constant);
    let d0 = Col::zeros(n * nx);
    let mut block = KalmanFilter::block(n, c.as_ref(), &s, d0.as_ref()).expect("valid");
    let mut dense = KalmanFilter::dense_from_block(n, c.as_ref(), &s, d0.as_ref()).expect("valid");

    // The simple covariance form P = (I - K C) P^-, run beside the filter in the test.
    let mut simple = p0.clone();
    let mut simple_asymmetry = 0.0_f64;
    for _ in 0..200 {
        let z = rng.col(n * ny);
        block.update(z.as_ref()).expect("Joseph form stays PD");
        dense.update(z.as_ref()).expect("Joseph form stays PD");
        for k in 0..n {
            let pb = block.covariance_block(k).expect("in range").to_owned();
            let pd = dense.covariance_block(k).expect("in range").to_owned();
            assert!(symmetric_positive_definite(pb.as_ref()));
            assert!(symmetric_positive_definite(pd.as_ref()));
        }
        let dense_p = dense.covariance_dense().expect("dense").to_owned();
        assert!(symmetric_positive_definite(dense_p.as_ref()));

        let prior = &simple + &omega;
        let s = &c * &prior * c.transpose() + &m;
        let gain = &prior * c.transpose() * spd_inverse(s.as_ref());
        simple = (Mat::<f64>::identity(nx, nx) - &gain * &c) * &prior;
        simple_asymmetry = simple_asymmetry.max(asymmetry(&simple));
    }
    // Measured: the simple form reaches a relative asymmetry of ~4e-4 here and ends up
    // without a Cholesky factor; the filter's P is exactly symmetric and PD (checked above).
    assert!(simple_asymmetry > 1e-9, "simple form asymmetry {simple_asymmetry:e}");
    let p = block.covariance_block(0).expect("sample 0").to_owned();
    assert_eq!(asymmetry(&p), 0.0);
}

#[test]
fn noiseless_fixed_disturbance_is_recovered() {
    // z = G d_true every flight (C = I). The error e = d^ - d_true obeys e_j = M S_j^{-1}
    // e_{j-1}, S_j = P^-_j + M. With diagonal covariances each entry shrinks on its own;
    // with full ones the M^{-1}-norm shrinks, since M^{-1/2} e_j = (I + M^{-1/2} P^- M^{-1/2})
    // ^{-1} M^{-1/2} e_{j-1} and that symmetric factor has eigenvalues in (0, 1).
    let (n, nx) = (4, 3);
    let mut rng = Rng::new(21);
    let c = Mat::<f64>::identity(nx, nx);
    let d_true = rng.col(n * nx);
    let z = d_true.clone(); // G = I
    let diagonal = KalmanSettings::new(
        Covariance::diagonal(&[1.0, 0.5, 2.0]).expect("positive"),
        Covariance::diagonal(&[1e-3, 1e-2, 1e-4]).expect("positive"),
        Covariance::diagonal(&[0.1, 1.0, 0.01]).expect("positive"),
    );
    let mut filter =
        KalmanFilter::block(n, c.as_ref(), &diagonal, Col::zeros(n * nx).as_ref()).expect("ok");
    // Strictly decreasing until the error reaches the roundoff of d^ itself (a few eps of
    // |d_true| <= 1), where it stalls.
    let floor = 4.0 * f64::EPSILON;
    let mut previous: Vec<f64> = d_true.iter().map(|d| d.abs()).collect();
    for _ in 0..300 {
        filter.update(z.as_ref()).expect("PD");
        let errors: Vec<f64> =
            (0..n * nx).map(|i| (filter.estimate()[i] - d_true[i]).abs()).collect();
        for (i, (now, before)) in errors.iter().zip(&previous).enumerate() {
            assert!(now < before || *now <= floor, "entry {i}: {now:e} after {before:e}");
        }
        previous = errors;
    }
    assert!(relative_difference(filter.estimate(), d_true.as_ref()) < 1e-12);

    let m = rng.spd(nx, 0.2);
    let full = settings(&rng.spd(nx, 1.0), &rng.spd(nx, 1e-3), &m, OmegaSchedule::Constant);
    let m_inv = spd_inverse(m.as_ref());
    let m_norm = |e: &Col<f64>| -> f64 {
        (0..n)
            .map(|k| {
                let block = e.as_ref().subrows(k * nx, nx);
                (block.transpose() * &m_inv * block).abs()
            })
            .sum()
    };
    let mut filter =
        KalmanFilter::block(n, c.as_ref(), &full, Col::zeros(n * nx).as_ref()).expect("ok");
    let mut previous = m_norm(&d_true);
    // Omega / M ~ 5e-3 gives a steady gain of ~0.07: 1000 flights reach roundoff.
    for _ in 0..1000 {
        filter.update(z.as_ref()).expect("PD");
        let error = Col::from_fn(n * nx, |i| filter.estimate()[i] - d_true[i]);
        let now = m_norm(&error);
        // The M^{-1}-norm squared of a roundoff-level error: eps^2 / lambda_min(M) per entry.
        assert!(now < previous || now <= 1e-28, "{now:e} after {previous:e}");
        previous = now;
    }
    assert!(relative_difference(filter.estimate(), d_true.as_ref()) < 1e-12);
}

#[test]
fn noiseless_disturbance_with_fewer_outputs_matches_the_measurement() {
    // n_y < n_x: d_true itself is not identifiable, but the predicted measurement G d^ must
    // converge to z = G d_true (the innovation vanishes).
    let (n, nx, ny) = (3, 3, 2);
    let mut rng = Rng::new(5);
    let c = rng.mat(ny, nx);
    let s =
        settings(&rng.spd(nx, 1.0), &rng.spd(nx, 1e-3), &rng.spd(ny, 0.1), OmegaSchedule::Constant);
    let d_true = rng.col(n * nx);
    let z = Col::from_fn(n * ny, |i| {
        let (k, r) = (i / ny, i % ny);
        (0..nx).map(|l| c[(r, l)] * d_true[k * nx + l]).sum::<f64>()
    });
    let mut filter =
        KalmanFilter::block(n, c.as_ref(), &s, Col::zeros(n * nx).as_ref()).expect("ok");
    for _ in 0..2000 {
        filter.update(z.as_ref()).expect("PD");
    }
    let predicted = Col::from_fn(n * ny, |i| {
        let (k, r) = (i / ny, i % ny);
        (0..nx).map(|l| c[(r, l)] * filter.estimate()[k * nx + l]).sum::<f64>()
    });
    assert!(relative_difference(predicted.as_ref(), z.as_ref()) < 1e-10);
}

#[test]
fn a_restored_filter_continues_bit_for_bit() {
    // Checkpoints of interrupted campaigns: a filter rebuilt from the settings and given the
    // state after two flights gives, on the third, exactly what the uninterrupted one gives.
    let settings = KalmanSettings::new(
        Covariance::diagonal(&[2.0, 0.5]).expect("positive"),
        Covariance::diagonal(&[0.1, 0.02]).expect("positive"),
        Covariance::diagonal(&[0.3, 0.7]).expect("positive"),
    );
    let n = 4;
    let c = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 0.25 });
    let d0 = Col::<f64>::zeros(2 * n);
    let z = |flight: usize| Col::from_fn(2 * n, |r| ((r + 3 * flight) as f64 * 0.7).sin());
    for dense in [false, true] {
        let build = || {
            if dense {
                KalmanFilter::dense_from_block(n, c.as_ref(), &settings, d0.as_ref())
            } else {
                KalmanFilter::block(n, c.as_ref(), &settings, d0.as_ref())
            }
            .expect("valid")
        };
        let mut through = build();
        for flight in 1..=2 {
            through.update(z(flight).as_ref()).expect("update");
        }
        let saved = through.state();
        let mut restored = build();
        restored.restore(&saved).expect("same size");
        assert_eq!(restored.flights(), 2);
        through.update(z(3).as_ref()).expect("update");
        restored.update(z(3).as_ref()).expect("update");
        let bits =
            |f: &KalmanFilter| f.state().estimate.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&through), bits(&restored), "dense {dense}");
        assert_eq!(through.state(), restored.state());
        // A fresh filter differs after one update: the restore did something.
        let mut fresh = build();
        fresh.update(z(3).as_ref()).expect("update");
        assert_ne!(bits(&fresh), bits(&restored));
        // A state of the wrong size or with a non-finite value is refused, the filter kept.
        let mut short = saved.clone();
        short.estimate.pop();
        assert_eq!(
            restored.restore(&short),
            Err(EstimationError::State {
                what: "estimate",
                expected: saved.estimate.len(),
                found: saved.estimate.len() - 1
            })
        );
        let mut bad = saved.clone();
        bad.covariance[0] = f64::NAN;
        assert!(matches!(restored.restore(&bad), Err(EstimationError::Value { .. })));
        assert_eq!(restored.flights(), 3);
    }
}

#[test]
fn a_skipped_flight_is_the_time_update_alone() {
    // A flight without a measurement: P grows by the flight's Omega and the estimate stays;
    // the next update then starts from P_1 = P_0 + Omega (the hand formula of two flights).
    let (p0, om, m, d0) = (2.0, 0.5, 1.5, 0.3);
    let geometric = OmegaSchedule::Geometric { ratio: 0.5, floor: 0.1 };
    for schedule in [OmegaSchedule::Constant, geometric] {
        for mut filter in both_paths(1.0, &scalar(p0, om, m, schedule), d0) {
            filter.skip();
            assert_eq!(filter.flights(), 1);
            assert_eq!(filter.estimate()[0], d0);
            let p1 = p0 + schedule.factor(1) * om;
            assert_relative_eq!(filter.variance()[0], p1, max_relative = 1e-15);
            filter.update(one(1.7).as_ref()).expect("PD");
            let prior = p1 + schedule.factor(2) * om;
            let k2 = prior / (prior + m);
            assert_relative_eq!(filter.estimate()[0], d0 + k2 * (1.7 - d0), max_relative = 1e-14);
            assert_relative_eq!(filter.variance()[0], (1.0 - k2) * prior, max_relative = 1e-14);
            assert_eq!(filter.flights(), 2);
        }
    }
}

#[test]
fn added_process_noise_enters_the_next_prior_once() {
    // Flight 1 with extra variance q: P^- = P0 + Omega + q (the hand formula with omega + q);
    // flight 2 without: back to Omega alone.
    let (p0, om, m, d0, q) = (2.0, 0.5, 1.5, 0.3, 4.0);
    for mut filter in both_paths(1.0, &scalar(p0, om, m, OmegaSchedule::Constant), d0) {
        filter.add_process_noise(one(q).as_ref()).expect("a variance");
        filter.update(one(1.7).as_ref()).expect("PD");
        let (_, d1, p1) = scalar_flight(1.0, p0, om + q, m, d0, 1.7);
        assert_relative_eq!(filter.estimate()[0], d1, max_relative = 1e-14);
        assert_relative_eq!(filter.variance()[0], p1, max_relative = 1e-14);
        filter.update(one(-0.4).as_ref()).expect("PD");
        let (_, d2, p2) = scalar_flight(1.0, p1, om, m, d1, -0.4);
        assert_relative_eq!(filter.estimate()[0], d2, max_relative = 1e-14);
        assert_relative_eq!(filter.variance()[0], p2, max_relative = 1e-14);
        // A negative or non-finite variance is refused and leaves the filter as it was.
        let before = filter.state();
        for bad in [-1.0, f64::NAN] {
            let e = filter.add_process_noise(one(bad).as_ref()).expect_err("refused");
            assert!(e.to_string().contains("process noise variance[0]"), "{e}");
        }
        assert_eq!(filter.state(), before);
    }
}

#[test]
fn a_shifted_estimate_moves_by_the_shift_and_keeps_its_covariance() {
    for mut filter in both_paths(1.0, &scalar(2.0, 0.5, 1.5, OmegaSchedule::Constant), 0.3) {
        filter.update(one(1.7).as_ref()).expect("PD");
        let (d, p) = (filter.estimate()[0], filter.variance()[0]);
        filter.shift_estimate(one(-0.25).as_ref()).expect("finite");
        assert_eq!(filter.estimate()[0], d - 0.25);
        assert_eq!(filter.variance()[0], p);
        let e = filter.shift_estimate(one(f64::INFINITY).as_ref()).expect_err("refused");
        assert!(e.to_string().contains("estimate shift[0]"), "{e}");
        assert_eq!(filter.estimate()[0], d - 0.25);
    }
}
