//! Cost of the performance model in `f64` against dual numbers (what the Jacobians of the
//! dynamics will pay per evaluation), and of a full schedule climb.
// criterion's macros generate undocumented items.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use ilc_atmosphere::num_dual::Dual64;
use ilc_bada::climb::{ClimbSettings, schedule_climb};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let aircraft = ilc_bada::bundled::open_a320().expect("bundled data set");
    c.bench_function("forces_f64", |b| {
        b.iter(|| {
            let (alt, tas, mass) = (black_box(7000.0_f64), black_box(200.0), black_box(64_000.0));
            let (_, _, drag) = aircraft.level_flight_drag(mass, tas, alt, 0.0);
            let thrust = aircraft.thrust_max_climb(alt, tas, 0.0);
            (drag, thrust, aircraft.fuel_flow_nominal(thrust, tas))
        })
    });
    c.bench_function("forces_dual", |b| {
        b.iter(|| {
            let alt = Dual64::from_re(black_box(7000.0)).derivative();
            let (tas, mass) = (Dual64::from(black_box(200.0)), Dual64::from(black_box(64_000.0)));
            let zero = Dual64::from(0.0);
            let (_, _, drag) = aircraft.level_flight_drag(mass, tas, alt, zero);
            let thrust = aircraft.thrust_max_climb(alt, tas, zero);
            (drag, thrust, aircraft.fuel_flow_nominal(thrust, tas))
        })
    });
    c.bench_function("schedule_climb_1000_to_10000_m", |b| {
        let settings = ClimbSettings::new(1000.0, 10_000.0, 65_000.0);
        b.iter(|| schedule_climb(&aircraft, black_box(&settings)).map(|p| p.samples.len()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
