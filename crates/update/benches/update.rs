//! One full learning update (Kalman filter + input update + next reference) of the bundled
//! A320's example climb with the whole envelope of Eq. (22), for N = 150, 600, 2400 samples
//! (n_x = 5, n_u = 2, l = 2), sparse and condensed. `cargo xtask bench update` reads the
//! medians and prints them as JSON lines.
//!
//! The condensed form runs only up to N = 600: its dense KKT system grows as N^2 in memory
//! and N^3 in time, and at N = 2400 one update would take some 64 times N = 600's. At N = 600
//! one condensed update takes about 100 s on 2 cores, which criterion's sampling would repeat
//! some 55 times, so it is timed outside criterion as `SINGLE_RUNS` single runs, printed as
//! an `ilc-bench-single` line whose median `cargo xtask bench update` reports.
// criterion's macros generate undocumented items.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use faer::Col;
use ilc_dynamics::linearize::linearize_along;
use ilc_dynamics::reference::{EXAMPLE_TARGETS, example_climb};
use ilc_dynamics::{Discretization, OutputSelection};
use ilc_envelope::EnvelopeSettings;
use ilc_estimation::{Covariance, KalmanFilter, KalmanSettings, input_free_measurement};
use ilc_lifted::{LiftedSystem, Scaling};
use ilc_update::envelope::envelope_constraints;
use ilc_update::{Formulation, InputUpdate, UpdateSettings, next_reference};
use std::hint::black_box;
use std::time::Instant;

/// Single timed runs of the updates too slow for criterion's sampling.
const SINGLE_RUNS: usize = 2;

/// The largest N whose condensed update criterion samples; above it, single runs.
const CRITERION_MAX_CONDENSED_N: usize = 150;

/// Characteristic magnitudes of `V, gamma, x, h, m` and `T, C_L`.
const STATE_SCALE: [f64; 5] = [1.0, 0.01, 100.0, 10.0, 10.0];
const INPUT_SCALE: [f64; 2] = [10_000.0, 0.01];

struct Case {
    lifted: LiftedSystem,
    update: InputUpdate,
    kalman: KalmanFilter,
    measurement: Col<f64>,
    x_desired: Col<f64>,
    u_desired: Col<f64>,
}

fn case(n: usize, formulation: Formulation) -> Case {
    let dt = 1.0;
    let disc = Discretization::new(dt);
    let climb = example_climb(&disc, &EXAMPLE_TARGETS, n).expect("bundled data set");
    let lin =
        linearize_along(&climb.model, &disc, &climb.states, &climb.inputs).expect("linearises");
    let lifted =
        LiftedSystem::from_linearization(&lin, &OutputSelection::all(5), &[0.0; 5]).expect("valid");
    // Thrust limits and the acceleration limits of the reference leave room for the update.
    let constraints = envelope_constraints(
        &climb.model,
        dt,
        &climb.states,
        &climb.inputs,
        &EnvelopeSettings::default(),
    )
    .expect("finite");
    let state_cost = Scaling::new(n, &STATE_SCALE, &[1.0; 5], None).expect("valid");
    let input_cost = Scaling::new(n, &INPUT_SCALE, &[1.0; 2], None).expect("valid");
    let settings = UpdateSettings { alpha: 1e-3, formulation, ..UpdateSettings::default() };
    let update = InputUpdate::new(&lifted, constraints, &state_cost, &input_cost, &settings)
        .expect("valid problem");
    let kalman_settings = KalmanSettings::new(
        Covariance::from_std(&STATE_SCALE).expect("positive"),
        Covariance::from_std(&STATE_SCALE.map(|s| 0.1 * s)).expect("positive"),
        Covariance::from_std(&STATE_SCALE.map(|s| 0.05 * s)).expect("positive"),
    );
    let kalman =
        KalmanFilter::block(n, lifted.c(), &kalman_settings, lifted.d0()).expect("valid filter");
    // A measured flight: a slow drift in speed and altitude, as from a headwind and less
    // thrust.
    let measurement = Col::from_fn(n * 5, |r| {
        let (k, i) = (r / 5, r % 5);
        let t = k as f64 / n as f64;
        match i {
            0 => -2.0 * t,
            3 => -80.0 * t * t,
            2 => -150.0 * t * t,
            _ => 0.0,
        }
    });
    let x_desired = Col::from_fn(n * 5, |r| climb.states[r / 5 + 1][r % 5]);
    let u_desired = Col::from_fn(n * 2, |r| climb.inputs[r / 2][r % 2]);
    Case { lifted, update, kalman, measurement, x_desired, u_desired }
}

/// One learning update of `case` from the decision `u`: the Kalman filter, the input update
/// and the next reference.
fn one_update(case: &mut Case, u: &Col<f64>) -> Col<f64> {
    let z =
        input_free_measurement(&case.lifted, u.as_ref(), case.measurement.as_ref()).expect("sizes");
    case.kalman.update(z.as_ref()).expect("positive definite");
    let outcome = case.update.solve(case.kalman.estimate()).expect("valid");
    let input = outcome.solution.expect("solved").input;
    next_reference(
        &case.lifted,
        input.as_ref(),
        case.x_desired.as_ref(),
        case.u_desired.as_ref(),
        case.x_desired.as_ref(),
    )
    .expect("sizes")
    .states
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("update_l2");
    group.sample_size(10);
    for n in [150, 600, 2400] {
        for formulation in [Formulation::Sparse, Formulation::Condensed] {
            if formulation == Formulation::Condensed && n > 600 {
                continue;
            }
            let mut case = case(n, formulation);
            let u = Col::<f64>::zeros(n * 2);
            let name = match formulation {
                Formulation::Sparse => "sparse",
                Formulation::Condensed => "condensed",
            };
            // Read by `cargo xtask bench update`: the solver's storage beside the timing.
            let (variables, rows) = case.update.size();
            println!(
                "ilc-bench-size update_l2 {name} {n} nonzeros {} variables {variables} rows {rows}",
                case.update.nonzeros()
            );
            if formulation == Formulation::Condensed && n > CRITERION_MAX_CONDENSED_N {
                let ms: Vec<String> = (0..SINGLE_RUNS)
                    .map(|_| {
                        let start = Instant::now();
                        black_box(one_update(&mut case, &u));
                        format!("{}", start.elapsed().as_secs_f64() * 1e3)
                    })
                    .collect();
                println!("ilc-bench-single update_l2 {name} {n} ms {}", ms.join(" "));
                continue;
            }
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| black_box(one_update(&mut case, &u)))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
