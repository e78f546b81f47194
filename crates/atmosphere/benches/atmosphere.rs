//! Cost of the atmosphere and airspeed conversions in `f64` and in dual numbers.
// criterion's macros generate undocumented items.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use ilc_atmosphere::num_dual::Dual64;
use ilc_atmosphere::{isa, speed};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    c.bench_function("isa_at_f64", |b| {
        b.iter(|| isa::Atmosphere::at(black_box(7000.0_f64), black_box(10.0)))
    });
    c.bench_function("isa_at_dual", |b| {
        b.iter(|| {
            isa::Atmosphere::at(black_box(Dual64::from_re(7000.0).derivative()), Dual64::from(10.0))
        })
    });
    c.bench_function("cas_to_tas_f64", |b| {
        b.iter(|| speed::cas_to_tas(black_box(150.0_f64), black_box(7000.0), black_box(0.0)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
