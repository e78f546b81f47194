//! Cost of one flight of Eq. (14): the block path for N = 150, 600, 2400 (n_x = n_y = 5, the
//! vertical model with every state measured) must grow linearly in N; the dense path is
//! timed at small N for comparison.
// criterion's macros generate undocumented items.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use faer::{Col, Mat};
use ilc_estimation::{Covariance, KalmanFilter, KalmanSettings, OmegaSchedule};
use std::hint::black_box;

const NX: usize = 5;

fn settings() -> KalmanSettings {
    // Full (non-diagonal) blocks: the general per-sample case, not the diagonal shortcut.
    let spd = |scale: f64| {
        Mat::from_fn(NX, NX, |i, j| scale * if i == j { 1.0 } else { 0.1 / (1 + i + j) as f64 })
    };
    KalmanSettings {
        p0: Covariance::from_matrix(spd(1.0).as_ref()).expect("SPD"),
        omega: Covariance::from_matrix(spd(1e-2).as_ref()).expect("SPD"),
        measurement: Covariance::from_matrix(spd(1e-1).as_ref()).expect("SPD"),
        omega_schedule: OmegaSchedule::Constant,
    }
}

fn measurement(len: usize) -> Col<f64> {
    Col::from_fn(len, |i| (i as f64 * 0.37).sin())
}

fn bench(c: &mut Criterion) {
    let s = settings();
    let output = Mat::<f64>::identity(NX, NX);
    let mut block = c.benchmark_group("block_update");
    for n in [150, 600, 2400] {
        let mut filter =
            KalmanFilter::block(n, output.as_ref(), &s, Col::zeros(n * NX).as_ref()).expect("ok");
        let z = measurement(n * NX);
        block.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| filter.update(black_box(z.as_ref())).expect("PD"))
        });
    }
    block.finish();
    let mut dense = c.benchmark_group("dense_update");
    dense.sample_size(10);
    for n in [10, 30] {
        let mut filter =
            KalmanFilter::dense_from_block(n, output.as_ref(), &s, Col::zeros(n * NX).as_ref())
                .expect("ok");
        let z = measurement(n * NX);
        dense.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| filter.update(black_box(z.as_ref())).expect("PD"))
        });
    }
    dense.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
