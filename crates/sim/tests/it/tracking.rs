//! The tracking controller: its LQR gains against the scalar Riccati fixed point, and the
//! closed loop it makes against its linearised prediction.

use ilc_dynamics::Discretization;
use ilc_dynamics::linearize::linearize_along;
use ilc_dynamics::reference::{EXAMPLE_TARGETS, example_climb};
use ilc_sim::{NoiseSettings, Scenario, Simulator, Tracking, lqr_gains};

#[test]
fn far_from_the_horizon_the_gains_are_the_riccati_fixed_point() {
    // Two decoupled scalar loops x0' = a x0 + b u0 and x1' = a1 x1 + b1 u1, the other states
    // stable and uncontrolled.
    let (a, b, q, r) = (1.05, 0.5, 2.0, 0.3);
    let (a1, b1, q1, r1) = (0.9, 2.0, 1.0, 4.0);
    let mut am = [[0.0; 5]; 5];
    let mut bm = [[0.0; 2]; 5];
    am[0][0] = a;
    am[1][1] = a1;
    for (i, row) in am.iter_mut().enumerate().skip(2) {
        row[i] = 0.5;
    }
    bm[0][0] = b;
    bm[1][1] = b1;
    let gains = lqr_gains(&vec![am; 400], &vec![bm; 400], &[q, q1, 1.0, 1.0, 0.0], &[r, r1]);
    // Scalar DARE: P = q + a^2 P r / (r + b^2 P), i.e. b^2 P^2 + (r - a^2 r - q b^2) P - q r = 0;
    // the gain K = a b P / (r + b^2 P).
    let fixed = |a: f64, b: f64, q: f64, r: f64| {
        let (c2, c1, c0) = (b * b, r - a * a * r - q * b * b, -q * r);
        let p = (-c1 + (c1 * c1 - 4.0 * c2 * c0).sqrt()) / (2.0 * c2);
        a * b * p / (r + b * b * p)
    };
    let k = gains[0];
    assert!((k[0][0] - fixed(a, b, q, r)).abs() < 1e-12, "{} vs {}", k[0][0], fixed(a, b, q, r));
    assert!((k[1][1] - fixed(a1, b1, q1, r1)).abs() < 1e-12);
    assert!(k[0][1].abs() < 1e-15 && k[1][0].abs() < 1e-15 && k[0][2].abs() < 1e-15);
    // At the horizon the gain is that of one step: K = a b q / (r + b^2 q).
    let last = gains[399];
    assert!((last[0][0] - a * b * q / (r + b * b * q)).abs() < 1e-12);
}

#[test]
fn the_tracking_flight_is_its_closed_loop_linearisation_to_second_order() {
    let (n, dt) = (300, 1.0);
    let disc = Discretization::new(dt);
    let climb = example_climb(&disc, &EXAMPLE_TARGETS, n).expect("bundled");
    let lin = linearize_along(&climb.model, &disc, &climb.states, &climb.inputs).expect("ok");
    let q = [1.0, 1e4, 1e-6, 1e-2, 0.0];
    let r = [1e-8, 1e4];
    let gains = lqr_gains(&lin.a, &lin.b, &q, &r);
    let sim = Simulator::new(
        climb.model.aircraft.clone(),
        Scenario { truth: climb.model.params.clone(), noise: NoiseSettings::none() },
        disc,
    )
    .expect("valid");
    // A smooth reference change r~ (speed up, then climb more).
    let offset = |k: usize, scale: f64| -> [f64; 5] {
        let t = k as f64 / n as f64;
        [scale * 3.0 * t, 0.0, 0.0, scale * 60.0 * t * t, 0.0]
    };
    let gap = |scale: f64| {
        let reference: Vec<[f64; 5]> = (0..=n)
            .map(|k| std::array::from_fn(|i| climb.states[k][i] + offset(k, scale)[i]))
            .collect();
        let mut controller =
            Tracking { reference: &reference, feedforward: &climb.inputs, gains: &gains };
        let flight = sim.fly_with(&climb.states[0], n, &mut controller, 1);
        // The closed-loop prediction x~(k+1) = (A - B K) x~ + B K r~, from x~(0) = 0.
        let mut x = [0.0; 5];
        let mut worst: f64 = 0.0;
        for (k, gain) in gains.iter().enumerate() {
            let rk = offset(k, scale);
            let u: [f64; 2] =
                std::array::from_fn(|i| (0..5).map(|j| gain[i][j] * (rk[j] - x[j])).sum());
            let next: [f64; 5] = std::array::from_fn(|i| {
                (0..5).map(|j| lin.a[k][i][j] * x[j]).sum::<f64>()
                    + (0..2).map(|j| lin.b[k][i][j] * u[j]).sum::<f64>()
            });
            x = next;
            let flown = flight.states[k + 1];
            worst = worst.max((flown[3] - climb.states[k + 1][3] - x[3]).abs());
        }
        worst
    };
    let (large, small) = (gap(1.0), gap(0.5));
    assert!(large < 5.0, "the tracking flight is {large} m from its prediction");
    let ratio = large / small;
    assert!((3.0..5.0).contains(&ratio), "gap {large} then {small}: ratio {ratio}");
}
