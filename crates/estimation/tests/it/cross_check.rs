//! The block path against the dense path on the same block-diagonal problem.

use crate::{Rng, relative_difference, settings};
use faer::{Col, Mat};
use ilc_estimation::{DenseKalmanSettings, KalmanFilter, OmegaSchedule};

fn check(seed: u64, n: usize, nx: usize, ny: usize, identity_c: bool) {
    let mut rng = Rng::new(seed);
    let c = if identity_c { Mat::<f64>::identity(nx, nx) } else { rng.mat(ny, nx) };
    let schedule = OmegaSchedule::geometric(0.6, 0.3).expect("valid");
    let s = settings(&rng.spd(nx, 2.0), &rng.spd(nx, 0.5), &rng.spd(ny, 0.3), schedule);
    let d0 = rng.col(n * nx);
    let mut block = KalmanFilter::block(n, c.as_ref(), &s, d0.as_ref()).expect("valid");
    let mut dense = KalmanFilter::dense_from_block(n, c.as_ref(), &s, d0.as_ref()).expect("valid");
    assert_eq!((block.n(), block.nx()), (dense.n(), dense.nx()));
    assert_eq!(block.measurement_len(), n * ny);
    assert_eq!(dense.measurement_len(), n * ny);
    for flight in 1..=5 {
        // From the second flight, a flight's own process noise and a shift of the estimate,
        // the same on both paths.
        if flight > 1 {
            // `uniform` is in [-1, 1): its square is a variance.
            let variance = Col::from_fn(n * nx, |_| rng.uniform().powi(2));
            let shift = Col::from_fn(n * nx, |_| 0.5 * rng.uniform());
            for filter in [&mut block, &mut dense] {
                filter.add_process_noise(variance.as_ref()).expect("a variance");
                filter.shift_estimate(shift.as_ref()).expect("finite");
            }
        }
        let z = Col::from_fn(n * ny, |_| 3.0 * rng.uniform());
        block.update(z.as_ref()).expect("PD");
        dense.update(z.as_ref()).expect("PD");
        // Tolerance 1e-10: the two paths evaluate the same formulas, the dense one with
        // exact zeros in the off-diagonal blocks, so they differ by the summation order of
        // the products and the triangular solves; with S condition numbers of ~1e2 here
        // that is ~1e-14 (measured 1e-16..4e-15), and 1e-10 leaves room for other seeds.
        let estimate = relative_difference(block.estimate(), dense.estimate());
        let variance = relative_difference(block.variance().as_ref(), dense.variance().as_ref());
        assert!(estimate < 1e-10, "seed {seed}, flight {flight}: estimate {estimate:e}");
        assert!(variance < 1e-10, "seed {seed}, flight {flight}: variance {variance:e}");
        // The full blocks too, and the dense P has zero coupling between samples.
        for k in 0..n {
            let pb = block.covariance_block(k).expect("k < N");
            let pd = dense.covariance_block(k).expect("k < N");
            for (i, j) in (0..nx).flat_map(|i| (0..nx).map(move |j| (i, j))) {
                assert!((pb[(i, j)] - pd[(i, j)]).abs() < 1e-10 * pb[(i, i)].max(pb[(j, j)]));
            }
        }
        let p = dense.covariance_dense().expect("dense");
        for (r, col) in (0..n * nx).flat_map(|r| (0..n * nx).map(move |col| (r, col))) {
            if r / nx != col / nx {
                assert_eq!(p[(r, col)], 0.0, "coupling at ({r}, {col})");
            }
        }
    }
    assert_eq!(block.flights(), 5);
}

#[test]
fn block_equals_dense_with_fewer_outputs() {
    for seed in [1, 2, 3, 4] {
        check(seed, 7, 3, 2, false);
    }
}

#[test]
fn block_equals_dense_with_identity_output() {
    for seed in [5, 6] {
        check(seed, 7, 5, 5, true);
    }
}

#[test]
fn dense_accepts_a_coupled_problem() {
    // A general G with coupling across samples: the dense path runs, keeps P symmetric and
    // reduces the variance of every state against the prior.
    let mut rng = Rng::new(9);
    let (n, nx, m) = (4, 2, 5);
    let g = rng.mat(m, n * nx);
    let p0 = rng.spd(n * nx, 1.0);
    let omega = rng.spd(n * nx, 1e-3);
    let settings = DenseKalmanSettings::new(p0.clone(), omega.clone(), rng.spd(m, 0.1));
    let mut filter = KalmanFilter::dense(n, g, &settings, Col::zeros(n * nx).as_ref())
        .expect("valid")
        .with_parallelism(faer::Par::rayon(2));
    filter.update(rng.col(m).as_ref()).expect("PD");
    let p = filter.covariance_dense().expect("dense");
    for i in 0..n * nx {
        // P_j = P^- - P^- G^T S^{-1} G P^- <= P^- on the diagonal.
        assert!(p[(i, i)] <= p0[(i, i)] + omega[(i, i)], "state {i}");
        for j in 0..i {
            assert_eq!(p[(i, j)], p[(j, i)]);
        }
    }
}
