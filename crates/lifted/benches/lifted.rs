//! Cost of the dense F build against the matrix-free products, for N = 150, 600, 2400: the
//! products must grow linearly in N, the dense build quadratically.
// criterion's macros generate undocumented items.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use faer::Col;
use ilc_dynamics::linearize::linearize_along;
use ilc_dynamics::reference::{EXAMPLE_TARGETS, example_climb};
use ilc_dynamics::{Discretization, OutputSelection};
use ilc_lifted::LiftedSystem;
use std::hint::black_box;

fn system(n: usize) -> LiftedSystem {
    let disc = Discretization::new(1.0);
    let climb = example_climb(&disc, &EXAMPLE_TARGETS, n).expect("bundled data set");
    let lin =
        linearize_along(&climb.model, &disc, &climb.states, &climb.inputs).expect("linearises");
    LiftedSystem::from_linearization(&lin, &OutputSelection::all(5), &[0.0; 5]).expect("valid")
}

fn bench(c: &mut Criterion) {
    let mut products = c.benchmark_group("matrix_free");
    for n in [150, 600, 2400] {
        let sys = system(n);
        let u = Col::from_fn(n * 2, |i| (i as f64 * 0.37).sin());
        let v = Col::from_fn(n * 5, |i| (i as f64 * 0.11).cos());
        let mut out_x = Col::zeros(n * 5);
        let mut out_u = Col::zeros(n * 2);
        products.bench_with_input(BenchmarkId::new("f_times_u", n), &n, |b, _| {
            b.iter(|| sys.apply_f_into(black_box(u.as_ref()), out_x.as_mut()))
        });
        products.bench_with_input(BenchmarkId::new("f_transpose_times_v", n), &n, |b, _| {
            b.iter(|| sys.apply_f_transpose_into(black_box(v.as_ref()), out_u.as_mut()))
        });
    }
    products.finish();
    let mut dense = c.benchmark_group("dense_f_build");
    dense.sample_size(10);
    for n in [150, 600, 2400] {
        let sys = system(n);
        dense.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| b.iter(|| sys.f_dense()));
    }
    dense.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
