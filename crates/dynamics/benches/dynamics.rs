//! Cost of the step map and of its exact Jacobians along a reference.
// criterion's macros generate undocumented items.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use ilc_dynamics::linearize::{discrete_jacobians, linearize_along};
use ilc_dynamics::reference::{EXAMPLE_TARGETS, example_climb};
use ilc_dynamics::{Discretization, ModelParameters, VerticalModel, step};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let aircraft = ilc_bada::bundled::open_a320().expect("bundled data set");
    let model = VerticalModel::new(aircraft, ModelParameters::nominal());
    let disc = Discretization::new(1.0);
    let x = [160.0, 0.03, 0.0, 3000.0, 64_000.0];
    let u = [100e3, 0.5];
    c.bench_function("step_map_rk4_f64", |b| {
        b.iter(|| step(&model, &disc, black_box(&x), black_box(&u), 0))
    });
    c.bench_function("step_map_jacobians_one_sample", |b| {
        b.iter(|| discrete_jacobians(&model, &disc, black_box(&x), black_box(&u), 0))
    });
    let climb = example_climb(&disc, &EXAMPLE_TARGETS, 600).expect("bundled data set");
    let (states, inputs) = (climb.states, climb.inputs);
    c.bench_function("linearize_along_n600", |b| {
        b.iter(|| linearize_along(&model, &disc, black_box(&states), black_box(&inputs)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
