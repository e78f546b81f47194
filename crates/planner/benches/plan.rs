//! One solve of the default plan (the bundled A320 on PINAR1U, 60 intervals, from the schedule
//! climb to KKT residual 1e-6): target well under a second in release.
// criterion's macros generate undocumented items.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use ilc_planner::procedure::Procedure;
use ilc_planner::{PlanConfig, PlanSettings, plan};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let config = PlanConfig::parse(
        "a320-pinar1u.toml",
        include_str!("../../../fixtures/plans/a320-pinar1u.toml"),
    )
    .expect("valid configuration");
    let procedure = Procedure::parse(
        "LEMD-PINAR1U.toml",
        include_str!("../../../fixtures/procedures/LEMD-PINAR1U.toml"),
    )
    .expect("valid procedure");
    let aircraft = ilc_bada::bundled::open_a320().expect("bundled data set");
    let settings = PlanSettings { intervals: config.intervals, sqp: config.sqp.clone() };
    let mut group = c.benchmark_group("plan");
    group.sample_size(10);
    group.bench_function("a320_pinar1u", |b| {
        b.iter(|| {
            let problem = config.problem(aircraft.clone(), Some(&procedure));
            let plan = plan(black_box(problem), &settings).expect("plans");
            assert!(plan.converged);
            plan
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
