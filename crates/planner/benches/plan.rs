//! One solve of the default plan (the bundled A320 on PINAR1U, 60 intervals, from the schedule
//! climb to KKT residual 1e-6): target well under a second in release. The next aircraft of
//! a departure stream, 77 t from 235 kt, planned from the schedule climb (`cold_77t`) and
//! warm-started from the default 65 t plan (`warm_77t_from_65t`, [`plan_from`]): the worst
//! case, the whole mass range away, whose first iterations solve elastic QPs. And the
//! stream's own warm plans (`stream_warm_plan`): the twenty aircraft of
//! `fixtures/campaigns/stream.toml` at their load-sheet masses, each from the earlier plan
//! nearest in mass ([`nearest_in_mass`]) as the stream plans them; the time is the mean over
//! its 19 warm plans, whose target is 100 ms, against the same 19 from the schedule climb
//! (`stream_cold_plan`). Compare them in one run.
// criterion's macros generate undocumented items.
#![allow(missing_docs)]

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use ilc_atmosphere::speed;
use ilc_atmosphere::units::KT_M_S;
use ilc_planner::procedure::Procedure;
use ilc_planner::{ClimbProblem, Plan, PlanConfig, PlanSettings, nearest_in_mass, plan, plan_from};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// The load-sheet masses of `stream.toml`'s twenty aircraft (drawn from its seed), kg.
const STREAM_MASSES_KG: [f64; 20] = [
    72935.0, 68103.0, 72719.0, 56567.0, 56166.0, 57537.0, 73714.0, 63809.0, 56797.0, 71491.0,
    74614.0, 70591.0, 76420.0, 73651.0, 74433.0, 55022.0, 69960.0, 57496.0, 75211.0, 76635.0,
];

/// The stream's gate: the plan file's speed, or 5 kt above the minimum speed at the mass
/// where that is faster (`ilc_runner`'s `GATE_SPEED_MARGIN_KT`).
const GATE_MARGIN_KT: f64 = 5.0;

/// The mean time per aircraft of `plan_one(k, mass)` over the stream's aircraft after the
/// first, `iterations` times.
fn mean_over_stream(iterations: u64, plan_one: impl Fn(usize, f64) -> Plan) -> Duration {
    let start = Instant::now();
    for _ in 0..iterations {
        for (k, &mass_kg) in STREAM_MASSES_KG.iter().enumerate().skip(1) {
            black_box(plan_one(k, mass_kg));
        }
    }
    let plans = (STREAM_MASSES_KG.len() - 1) as u32;
    start.elapsed().checked_div(plans).unwrap_or(Duration::ZERO)
}

fn bench(c: &mut Criterion) {
    let procedure = Procedure::parse(
        "LEMD-PINAR1U.toml",
        include_str!("../../../fixtures/procedures/LEMD-PINAR1U.toml"),
    )
    .expect("valid procedure");
    let aircraft = ilc_bada::bundled::open_a320().expect("bundled data set");
    let parse = |name: &str, text: &str| {
        let config = PlanConfig::parse(name, text).expect("valid configuration");
        let settings = PlanSettings { intervals: config.intervals, sqp: config.sqp.clone() };
        (config, settings)
    };
    let (config, settings) =
        parse("a320-pinar1u.toml", include_str!("../../../fixtures/plans/a320-pinar1u.toml"));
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
    // The stream's plans: its plan file, each aircraft's gate raised as the stream raises it.
    let (config, settings) = parse(
        "a320-pinar1u-margin.toml",
        include_str!("../../../fixtures/plans/a320-pinar1u-margin.toml"),
    );
    let aircraft_at = |mass_kg: f64| -> ClimbProblem {
        let problem = config.problem(aircraft.clone(), Some(&procedure));
        problem.at_mass(mass_kg, GATE_MARGIN_KT * KT_M_S).0
    };
    let warm = |earlier: &[Plan], mass_kg: f64| {
        let (_, from) = nearest_in_mass(earlier, mass_kg).expect("an earlier plan");
        let plan = plan_from(aircraft_at(mass_kg), &settings, from).expect("plans");
        assert!(plan.converged, "{mass_kg} kg: {}", plan.message);
        plan
    };
    let mut chain = vec![plan(aircraft_at(STREAM_MASSES_KG[0]), &settings).expect("plans")];
    for &mass_kg in &STREAM_MASSES_KG[1..] {
        let next = warm(&chain, mass_kg);
        chain.push(next);
    }
    // Each sample plans the 19 aircraft after the first once (1.5 to 3 s): flat sampling,
    // and the mean per aircraft; warm as the stream plans them, and from the schedule climb.
    group.sampling_mode(SamplingMode::Flat);
    group.bench_function("stream_warm_plan", |b| {
        b.iter_custom(|n| mean_over_stream(n, |k, mass_kg| warm(&chain[..k], mass_kg)))
    });
    group.bench_function("stream_cold_plan", |b| {
        b.iter_custom(|n| {
            mean_over_stream(n, |_, mass_kg| {
                let plan = plan(aircraft_at(mass_kg), &settings).expect("plans");
                assert!(plan.converged, "{mass_kg} kg: {}", plan.message);
                plan
            })
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
