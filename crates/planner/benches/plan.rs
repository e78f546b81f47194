//! One solve of the default plan (the bundled A320 on PINAR1U, 60 intervals, from the schedule
//! climb to KKT residual 1e-6): target well under a second in release. And the next aircraft
//! of a departure stream, 77 t from 235 kt, planned from the schedule climb (`cold_77t`) and
//! warm-started from the default 65 t plan (`warm_77t_from_65t`, [`plan_from`]): the stream's
//! target is 100 ms for the warm plan; compare the two in one run (measured: 340 ms cold,
//! 412 ms warm, whose first iterations solve elastic QPs).
// criterion's macros generate undocumented items.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use ilc_atmosphere::speed;
use ilc_atmosphere::units::KT_M_S;
use ilc_planner::procedure::Procedure;
use ilc_planner::{PlanConfig, PlanSettings, plan, plan_from};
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
    let light = plan(config.problem(aircraft.clone(), Some(&procedure)), &settings).expect("plans");
    let heavy = || {
        let mut problem = config.problem(aircraft.clone(), Some(&procedure));
        problem.initial.mass_kg = 77_000.0;
        problem.initial.tas_m_s = speed::cas_to_tas(235.0 * KT_M_S, problem.initial.alt_m, 0.0);
        problem
    };
    group.bench_function("cold_77t", |b| {
        b.iter(|| {
            let plan = plan(black_box(heavy()), &settings).expect("plans");
            assert!(plan.converged);
            plan
        })
    });
    group.bench_function("warm_77t_from_65t", |b| {
        b.iter(|| {
            let plan = plan_from(black_box(heavy()), &settings, &light).expect("plans");
            assert!(plan.converged);
            plan
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
