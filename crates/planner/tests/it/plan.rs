//! The planned climb against conditions it must meet independently of how it was found: the
//! constraints at every point (re-evaluated by formulas written here), the Hamiltonian and
//! transversality conditions of optimal control, mesh refinement, the cost index's direction,
//! the re-integration of each interval and of the references by a hand-written RK4, the
//! references' exact step map, and failures reported as such.

use ilc_atmosphere::speed;
use ilc_atmosphere::temperature::AlongTrackTemperature;
use ilc_atmosphere::units::{FT_M, KT_M_S};
use ilc_atmosphere::wind::{ProfileRow, WindModel, WindProfile};
use ilc_dynamics::{Course, Discretization, ModelParameters, VerticalModel, step};
use ilc_envelope::EnvelopeSettings;
use ilc_planner::procedure::Procedure;
use ilc_planner::{
    ClimbProblem, InitialState, Plan, PlanConfig, PlanSettings, PlannerError, SqpSettings,
    Waypoint, plan, plan_from,
};

/// The PINAR1U constraints beyond the start (along-track positions of the WGS84 route).
pub fn problem() -> ClimbProblem {
    let model = VerticalModel::new(
        ilc_bada::bundled::open_a320().expect("bundled"),
        ModelParameters::nominal(),
    );
    let wp = |name: &str, s: f64, ft: f64| Waypoint {
        name: name.into(),
        along_track_m: s,
        min_alt_m: Some(ft * FT_M),
        max_alt_m: None,
        max_cas_m_s: None,
    };
    ClimbProblem {
        model,
        initial: InitialState {
            along_track_m: 5500.0,
            tas_m_s: speed::cas_to_tas(220.0 * KT_M_S, 1000.0, 0.0),
            gamma_rad: 3.5f64.to_radians(),
            alt_m: 1000.0,
            mass_kg: 65_000.0,
        },
        final_alt_m: 10_000.0,
        cruise_mach: 0.78,
        cost_index_kg_s: 0.0,
        envelope: EnvelopeSettings { gamma_min_rad: Some(0.0), ..EnvelopeSettings::default() },
        waypoints: vec![
            wp("MD050", 5383.8, 2600.0),
            wp("MD051", 20_894.3, 5700.0),
            wp("RBO", 74_976.8, 13_000.0),
            wp("PINAR", 131_277.2, 13_000.0),
        ],
    }
}

fn solve(problem: ClimbProblem, intervals: usize) -> Plan {
    let plan =
        plan(problem, &PlanSettings { intervals, ..PlanSettings::default() }).expect("plans");
    assert!(
        plan.converged,
        "{} after {} iterations: {:?}",
        plan.message, plan.iterations, plan.residual
    );
    plan
}

#[test]
fn the_climb_meets_every_constraint_and_looks_like_an_a320() {
    let plan = solve(problem(), 60);
    assert!(plan.residual.max() <= 1e-6);
    // Every envelope limit at every node and midpoint (scaled by the limit's unit).
    assert!(plan.max_limit_value <= 1e-6, "a limit exceeds by {}", plan.max_limit_value);
    let (first, last) = (plan.points[0], plan.points[plan.points.len() - 1]);
    assert!((last.alt_m - 10_000.0).abs() < 1e-3 && last.gamma_rad.abs() < 1e-6);
    assert!((speed::tas_to_mach(last.tas_m_s, last.alt_m, 0.0) - 0.78).abs() < 1e-6);
    assert!((first.tas_m_s - problem().initial.tas_m_s).abs() < 1e-6);
    // The waypoints: MD050 lies behind the start; the others are met from above.
    assert_eq!(plan.behind_start.iter().map(|w| w.name.as_str()).collect::<Vec<_>>(), ["MD050"]);
    for w in &plan.waypoints {
        assert!(
            w.alt_m >= w.waypoint.min_alt_m.unwrap_or(f64::NEG_INFINITY) - 1e-3,
            "{}",
            w.waypoint.name
        );
    }
    // A320 figures of the shared notes for 1000 -> 10000 m at 65 t: 12-20 min, 150-250 km,
    // 1.1-1.7 t for typical (schedule) climbs. The fuel optimum of the BADA model climbs
    // faster and shorter: allow 10-20 min, 120-250 km, 0.8-1.7 t.
    assert!((600.0..1200.0).contains(&plan.time_s), "{} s", plan.time_s);
    assert!((120e3..250e3).contains(&plan.distance_m), "{} m", plan.distance_m);
    assert!((800.0..1700.0).contains(&plan.fuel_kg), "{} kg", plan.fuel_kg);
    // The known shape: maximum climb thrust almost everywhere, the longitudinal acceleration
    // limit while accelerating from the initial speed, a push-over to level flight at the end.
    let count = |name: &str| plan.active.iter().filter(|a| a.name == name).count();
    assert!(count("thrust <= max climb") as f64 >= 0.9 * plan.points.len() as f64);
    assert!(count("dV/dt <= a_l") > 0);
    assert!(count("V dgamma/dt >= -a_n") > 0);
}

#[test]
fn the_hamiltonian_is_constant_and_zero_with_the_free_final_distance() {
    assert_optimal_control_conditions(&solve(problem(), 60));
}

/// The necessary conditions of optimal control, from the plan's costates: the Hamiltonian
/// constant and zero (calm air, free final distance), the mass costate -1 at the end
/// (transversality: the final mass is free and the cost is `-m_f`) and near it along the
/// climb.
fn assert_optimal_control_conditions(plan: &Plan) {
    assert!(!plan.end_held_at_last_waypoint);
    // Scale: the mean fuel burned per metre.
    let scale = plan.fuel_kg / plan.distance_m;
    let worst = plan.costates.iter().map(|c| c.hamiltonian.abs()).fold(0.0, f64::max);
    assert!(worst < 0.01 * scale, "|H| up to {worst:e} kg/m against {scale:e} kg/m");
    // Transversality: with the final mass free and the cost -m_f, p_m(s_f) = -1; the mass
    // costate stays near -1 along the climb (fuel burned early costs slightly more).
    let p_m = plan.costates.last().expect("intervals").values[3];
    assert!((p_m + 1.0).abs() < 1e-3, "p_m at the end {p_m}");
    for c in &plan.costates {
        assert!(
            (-1.05..-0.95).contains(&c.values[3]),
            "p_m {} at {}",
            c.values[3],
            c.along_track_m
        );
    }
}

#[test]
fn refining_the_mesh_changes_the_fuel_by_less_than_a_tenth_of_a_percent() {
    let coarse = solve(problem(), 60);
    let fine = solve(problem(), 120);
    let change = (coarse.fuel_kg - fine.fuel_kg).abs() / fine.fuel_kg;
    assert!(change < 1e-3, "{} kg vs {} kg", coarse.fuel_kg, fine.fuel_kg);
}

#[test]
fn a_cost_of_time_buys_a_faster_climb_with_more_fuel() {
    let fuel_only = solve(problem(), 60);
    let mut p = problem();
    p.cost_index_kg_s = 0.5;
    let with_time = solve(p, 60);
    assert!(with_time.time_s < fuel_only.time_s);
    assert!(with_time.fuel_kg > fuel_only.fuel_kg);
}

#[test]
fn the_reference_is_the_step_map_exactly_and_stays_near_the_plan() {
    let plan = solve(problem(), 60);
    let dt = 2.0;
    let (reference, check) = plan.reference(dt).expect("converged");
    assert_eq!(reference.states.len(), reference.inputs.len() + 1);
    assert_eq!(reference.inputs.len(), (plan.time_s / dt).floor() as usize);
    let model = &plan.problem().model;
    let disc = Discretization::new(dt);
    for k in 0..reference.inputs.len() {
        let next = step(model, &disc, &reference.states[k], &reference.inputs[k], k);
        assert_eq!(next, reference.states[k + 1], "sample {k}");
    }
    // The re-integration tracks the plan within tens of metres and a metre per second, and
    // keeps the input-side limits (cut back to them at each sample).
    assert!(check.max_alt_gap_m < 50.0, "{} m", check.max_alt_gap_m);
    assert!(check.max_tas_gap_m_s < 2.0, "{} m/s", check.max_tas_gap_m_s);
    assert!(check.worst_limit.1 < 0.01, "{:?}", check.worst_limit);
}

#[test]
fn non_convergence_is_reported_and_gives_no_reference() {
    let settings = PlanSettings {
        sqp: SqpSettings { max_iterations: 2, ..SqpSettings::default() },
        ..PlanSettings::default()
    };
    let plan = plan(problem(), &settings).expect("runs");
    assert!(!plan.converged);
    assert!(plan.residual.max() > 1e-6);
    assert!(plan.message.contains("2 iterations"), "{}", plan.message);
    assert!(plan.reference(2.0).is_err());
}

#[test]
fn bad_problems_are_errors() {
    // Level flight at a cruise Mach above M_MO (0.82) cannot end any climb.
    let mut p = problem();
    p.cruise_mach = 0.85;
    let error = plan(p, &PlanSettings::default()).expect_err("above M_MO");
    assert!(matches!(&error, PlannerError::Problem { key, .. } if key == "cruise_mach"), "{error}");
    let mut p = problem();
    p.initial.mass_kg = 120_000.0;
    let error = plan(p, &PlanSettings::default()).expect_err("too heavy");
    assert!(
        matches!(&error, PlannerError::Problem { key, .. } if key == "initial.mass_kg"),
        "{error}"
    );
    let mut p = problem();
    p.final_alt_m = 500.0;
    assert!(plan(p, &PlanSettings::default()).is_err());
    // A climb that cannot reach cruise beyond the last waypoint.
    let mut p = problem();
    p.final_alt_m = 2000.0;
    let error = plan(p, &PlanSettings::default()).expect_err("ends before PINAR");
    assert!(error.to_string().contains("before the last waypoint"), "{error}");
}

#[test]
fn a_thrust_margin_keeps_every_planned_thrust_below_its_fraction() {
    let mut p = problem();
    p.envelope.max_climb_thrust_fraction = 0.92;
    let margin = solve(p, 60);
    let full = solve(problem(), 60);
    let ac = &margin.problem().model.aircraft;
    for point in &margin.points {
        let limit = 0.92 * ac.thrust_max_climb(point.alt_m, point.tas_m_s, 0.0);
        assert!(point.thrust_n <= limit * (1.0 + 1e-6), "{} N above {} N", point.thrust_n, limit);
    }
    // Less thrust climbs slower and burns more fuel to the same cruise point.
    assert!(margin.time_s > full.time_s && margin.fuel_kg > full.fuel_kg);
}

/// The campaigns' reference problem, `fixtures/plans/a320-pinar1u-margin.toml` (85 % of the
/// maximum climb thrust) on the PINAR1U procedure fixture, at `mass_kg`, and its settings.
fn margin_problem(mass_kg: f64) -> (ClimbProblem, PlanSettings) {
    let fixture = |path: &str| {
        let path = format!("{}/../../fixtures/{path}", env!("CARGO_MANIFEST_DIR"));
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
    };
    let config =
        PlanConfig::parse("a320-pinar1u-margin.toml", &fixture("plans/a320-pinar1u-margin.toml"))
            .expect("valid configuration");
    let procedure = Procedure::parse("LEMD-PINAR1U.toml", &fixture("procedures/LEMD-PINAR1U.toml"))
        .expect("valid procedure");
    let aircraft = ilc_bada::bundled::open_a320().expect("bundled");
    let mut problem = config.problem(aircraft, Some(&procedure));
    problem.initial.mass_kg = mass_kg;
    (problem, PlanSettings { intervals: config.intervals, sqp: config.sqp.clone() })
}

#[test]
fn the_margin_plan_converges_to_an_optimum_at_light_masses() {
    // The light end of a departure stream at 85 % of the maximum climb thrust. The exact
    // Hessian there has negative curvature that only the active thrust limits take out; the
    // SQP's QP once failed on it and its proximal fallback stalled at stationarity 2e-6 to
    // 5e-6 (55, 56 t: 200 iterations; 57 t: the line search after 110), while 58 t converged
    // in 11. Measured since: 8, 9 and 8 iterations.
    let mut fuel = Vec::new();
    for mass_kg in [55_000.0, 56_000.0, 57_000.0] {
        let (problem, settings) = margin_problem(mass_kg);
        let plan = plan(problem, &settings).expect("plans");
        assert!(
            plan.converged && plan.residual.max() <= 1e-6,
            "{mass_kg} kg: {} after {} iterations: {:?}",
            plan.message,
            plan.iterations,
            plan.residual
        );
        assert!(plan.iterations <= 20, "{mass_kg} kg: {} iterations", plan.iterations);
        assert_optimal_control_conditions(&plan);
        // The margin, by the OPF's coefficients written here: at most 85 % of the maximum
        // climb thrust everywhere, and that much nearly everywhere.
        let model = &plan.problem().model;
        let mut at_margin = 0;
        for p in &plan.points {
            let limit = 0.85 * max_climb_thrust(model, p.alt_m);
            assert!(p.thrust_n <= limit + 0.1, "{mass_kg} kg: {} N above {limit} N", p.thrust_n);
            at_margin += usize::from(p.thrust_n > limit - 1.0);
        }
        assert!(at_margin as f64 >= 0.9 * plan.points.len() as f64, "{mass_kg} kg: {at_margin}");
        assert!(plan.max_limit_value <= 1e-6, "{mass_kg} kg: {}", plan.max_limit_value);
        fuel.push(plan.fuel_kg);
    }
    // A heavier aircraft burns more (measured 836.7, 859.1 and 881.9 kg).
    assert!(fuel.windows(2).all(|w| w[1] > w[0]), "{fuel:?}");
}

/// A thrust rate tight enough to bind (the default plan's thrust changes by up to 880 N/s):
/// 0.002 of the start's maximum climb thrust per second, about 270 N/s.
#[test]
fn a_thrust_rate_holds_between_every_two_points_and_every_two_samples_of_the_reference() {
    let rate_fraction = 0.002;
    let mut p = problem();
    p.envelope.thrust_rate_per_s = Some(rate_fraction);
    let limited = solve(p, 60);
    let free = solve(problem(), 60);
    // The limit in N/s, from the OPF's coefficients at the start (calm ISA, 1000 m).
    let rate = rate_fraction * max_climb_thrust(&limited.problem().model, 1000.0);
    let steepest = |plan: &Plan| {
        plan.points
            .windows(2)
            .map(|w| (w[1].thrust_n - w[0].thrust_n).abs() / (w[1].time_s - w[0].time_s))
            .fold(0.0_f64, f64::max)
    };
    assert!(steepest(&free) > 2.0 * rate, "the free plan's {} N/s", steepest(&free));
    assert!(steepest(&limited) <= rate * (1.0 + 1e-6), "{} N/s above {rate}", steepest(&limited));
    let (reference, _) = limited.reference(2.0).expect("reference");
    for (k, w) in reference.inputs.windows(2).enumerate() {
        let step = (w[1][0] - w[0][0]).abs();
        assert!(step <= rate * 2.0 * (1.0 + 1e-9), "sample {k}: {step} N in 2 s");
    }
    // A constraint that binds costs fuel.
    assert!(limited.fuel_kg > free.fuel_kg);
}

#[test]
fn the_schedule_reference_flies_the_apf_schedule_to_cruise_with_the_step_map() {
    let mut p = problem();
    p.envelope.max_climb_thrust_fraction = 0.92;
    let dt = 2.0;
    let (reference, check) = ilc_planner::schedule_reference(&p, dt).expect("reaches cruise");
    let model = &p.model;
    let disc = Discretization::new(dt);
    for k in 0..reference.inputs.len() {
        let next = step(model, &disc, &reference.states[k], &reference.inputs[k], k);
        assert_eq!(next, reference.states[k + 1], "sample {k}");
    }
    let last = reference.states[reference.states.len() - 1];
    assert!((last[3] - 10_000.0).abs() < 1.0, "ends at {} m", last[3]);
    // Above the acceleration phases the speed follows the schedule within a few m/s.
    let ac = &model.aircraft;
    let mut checked = 0;
    for (k, x) in reference.states.iter().enumerate().skip(100).step_by(25) {
        if x[3] > 9000.0 {
            break;
        }
        let schedule = ac.climb_schedule(x[3], x[4], ilc_bada::MassClass::Average).tas(x[3], 0.0);
        let minimum = ac.minimum_speed_cas(ilc_bada::Configuration::Cruise, x[4], x[3], 0.0);
        let target = schedule.max(speed::cas_to_tas(1.02 * minimum, x[3], 0.0));
        assert!((x[0] - target).abs() < 8.0, "sample {k}: {} m/s against {target}", x[0]);
        checked += 1;
    }
    assert!(checked > 5);
    // It takes longer and burns more than the fuel-optimal plan with the same margin.
    let planned = solve(p.clone(), 60);
    let time = reference.inputs.len() as f64 * dt;
    let fuel = reference.states[0][4] - last[4];
    assert!(time > planned.time_s && fuel > planned.fuel_kg, "{time} s, {fuel} kg");
    assert!(check.worst_limit.1 < 0.01, "{:?}", check.worst_limit);
    // A tight thrust rate (0.002 of the start's maximum climb thrust per second, recomputed
    // from the OPF) holds between every two samples, where the default schedule steps faster.
    let steepest = |inputs: &[[f64; 2]]| {
        inputs.windows(2).map(|w| (w[1][0] - w[0][0]).abs() / dt).fold(0.0_f64, f64::max)
    };
    let rate = 0.002 * max_climb_thrust(model, 1000.0);
    assert!(steepest(&reference.inputs) > 2.0 * rate, "{}", steepest(&reference.inputs));
    p.envelope.thrust_rate_per_s = Some(0.002);
    let (limited, _) = ilc_planner::schedule_reference(&p, dt).expect("reaches cruise");
    assert!(steepest(&limited.inputs) <= rate * (1.0 + 1e-9), "{}", steepest(&limited.inputs));
}

/// BADA's maximum climb thrust of a jet in ISA (manual Eq. 3.7-1), N, at `dT = 0` with the
/// temperature correction of Eq. 3.7-4: `C_Tc1 (1 - h_ft / C_Tc2 + C_Tc3 h_ft^2)`.
fn max_climb_thrust(model: &VerticalModel, alt_m: f64) -> f64 {
    let [c1, c2, c3, c4, c5] = model.aircraft.opf.thrust.ctc;
    let hp_ft = alt_m / FT_M;
    let reduction = ((0.0 - c4) * c5.max(0.0)).clamp(0.0, 0.4);
    c1 * (1.0 - hp_ft / c2 + c3 * hp_ft * hp_ft) * (1.0 - reduction)
}

/// Calibrated airspeed from true airspeed in ISA (BADA manual Eq. 3.1-23, `mu = 1/3.5`), with
/// `p0`, `rho0` the ISA sea-level values, m/s.
fn cas(tas_m_s: f64, alt_m: f64, isa_dev_k: f64) -> f64 {
    use ilc_atmosphere::isa;
    let (p0, rho0, mu) = (isa::pressure(0.0), isa::density(0.0, 0.0), 1.0 / 3.5);
    let (p, rho) = (isa::pressure(alt_m), isa::density(alt_m, isa_dev_k));
    let impact = (1.0 + mu / 2.0 * rho / p * tas_m_s * tas_m_s).powf(1.0 / mu) - 1.0;
    (2.0 / mu * p0 / rho0 * ((1.0 + p / p0 * impact).powf(mu) - 1.0)).sqrt()
}

/// The state `(V, gamma, x, h, m)` after `dt_s` from `x` under the held input `u`, by a
/// classical RK4 written here with `substeps` steps of the model's continuous dynamics.
fn rk4(
    model: &VerticalModel,
    x: [f64; 5],
    u: &[f64; 2],
    t0_s: f64,
    dt_s: f64,
    substeps: usize,
) -> [f64; 5] {
    use ilc_dynamics::Dynamics;
    let h = dt_s / substeps as f64;
    let shift = |x: &[f64; 5], c: f64, d: &[f64; 5]| -> [f64; 5] {
        std::array::from_fn(|i| x[i] + c * d[i])
    };
    let mut x = x;
    for j in 0..substeps {
        let t = t0_s + j as f64 * h;
        let k1 = model.derivative(&x, u, t);
        let k2 = model.derivative(&shift(&x, h / 2.0, &k1), u, t + h / 2.0);
        let k3 = model.derivative(&shift(&x, h / 2.0, &k2), u, t + h / 2.0);
        let k4 = model.derivative(&shift(&x, h, &k3), u, t + h);
        x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    x
}

/// Checks that each sample of `states` follows from the one before under its held input:
/// the step map's RK4 at `dt_s` against a hand-written RK4 at `dt_s / 64` from the same state.
/// The 1/64 step is the continuous solution to ~(1/64)^4 of the `dt_s` error, which is
/// estimated by Richardson extrapolation, `16/15 |x_dt - x_dt/2|` (fourth order). That
/// estimate passes through zero where a state's local error changes sign, so the bound of
/// each state is twice its largest estimate over the flight, plus the rounding of the fine
/// solution's 64 steps (1e-12 of the state).
fn assert_samples_are_the_continuous_model(
    model: &VerticalModel,
    dt_s: f64,
    states: &[[f64; 5]],
    inputs: &[[f64; 2]],
) {
    let mut fine = Vec::with_capacity(inputs.len());
    let mut step_error = [0.0_f64; 5];
    for (k, u) in inputs.iter().enumerate() {
        let (x, t0) = (states[k], k as f64 * dt_s);
        let (one, two) = (rk4(model, x, u, t0, dt_s, 1), rk4(model, x, u, t0, dt_s, 2));
        for i in 0..5 {
            step_error[i] = step_error[i].max(16.0 / 15.0 * (one[i] - two[i]).abs());
        }
        fine.push(rk4(model, x, u, t0, dt_s, 64));
    }
    assert!(step_error.iter().all(|e| e.is_finite()) && step_error[0] > 0.0);
    for (k, fine) in fine.iter().enumerate() {
        for i in 0..5 {
            let rounding = 1e-12 * states[k + 1][i].abs().max(1.0);
            assert!(
                (states[k + 1][i] - fine[i]).abs() <= 2.0 * step_error[i] + rounding,
                "sample {k} state {i}: {} against {} (step error {:e})",
                states[k + 1][i],
                fine[i],
                step_error[i]
            );
        }
    }
}

#[test]
fn the_references_are_the_continuous_model_under_their_held_inputs() {
    let plan = solve(problem(), 60);
    let (reference, _) = plan.reference(2.0).expect("converged");
    assert_samples_are_the_continuous_model(
        &plan.problem().model,
        2.0,
        &reference.states,
        &reference.inputs,
    );
    let mut p = problem();
    p.envelope.max_climb_thrust_fraction = 0.92;
    let (schedule, _) = ilc_planner::schedule_reference(&p, 2.0).expect("reaches cruise");
    assert_samples_are_the_continuous_model(&p.model, 2.0, &schedule.states, &schedule.inputs);
}

/// The plan's largest defects when each interval is integrated afresh from its first node to
/// its last: along-track distance is the independent variable (`d/ds = (d/dt) / (ds/dt)`,
/// calm air), the inputs are the quadratics through the node, midpoint and node values (the
/// controls of Hermite-Simpson collocation), and a hand-written RK4 takes 64 steps per
/// interval. Returns the largest `(V m/s, gamma rad, h m, m kg, t s)` gaps at the far nodes.
fn interval_defects(plan: &Plan) -> [f64; 5] {
    use ilc_dynamics::Dynamics;
    let model = &plan.problem().model;
    let mut worst = [0.0_f64; 5];
    for w in plan.points.windows(3).step_by(2) {
        let [a, mid, b] = [w[0], w[1], w[2]];
        assert!(a.node && !mid.node && b.node);
        let lagrange = |s: f64, f: fn(&ilc_planner::PlanPoint) -> f64| {
            let (s0, s1, s2) = (a.along_track_m, mid.along_track_m, b.along_track_m);
            f(&a) * (s - s1) * (s - s2) / ((s0 - s1) * (s0 - s2))
                + f(&mid) * (s - s0) * (s - s2) / ((s1 - s0) * (s1 - s2))
                + f(&b) * (s - s0) * (s - s1) / ((s2 - s0) * (s2 - s1))
        };
        // y = (V, gamma, h, m, t).
        let rate = |s: f64, y: [f64; 5]| -> [f64; 5] {
            let x = [y[0], y[1], s, y[2], y[3]];
            let u = [lagrange(s, |p| p.thrust_n), lagrange(s, |p| p.cl)];
            let d = model.derivative(&x, &u, y[4]);
            let per_m = 1.0 / d[2];
            [d[0] * per_m, d[1] * per_m, d[3] * per_m, d[4] * per_m, per_m]
        };
        let steps = 64;
        let h = (b.along_track_m - a.along_track_m) / steps as f64;
        let mut y = [a.tas_m_s, a.gamma_rad, a.alt_m, a.mass_kg, a.time_s];
        let shift = |y: &[f64; 5], c: f64, d: &[f64; 5]| -> [f64; 5] {
            std::array::from_fn(|i| y[i] + c * d[i])
        };
        for j in 0..steps {
            let s = a.along_track_m + j as f64 * h;
            let k1 = rate(s, y);
            let k2 = rate(s + h / 2.0, shift(&y, h / 2.0, &k1));
            let k3 = rate(s + h / 2.0, shift(&y, h / 2.0, &k2));
            let k4 = rate(s + h, shift(&y, h, &k3));
            y = std::array::from_fn(|i| {
                y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        let planned = [b.tas_m_s, b.gamma_rad, b.alt_m, b.mass_kg, b.time_s];
        for i in 0..5 {
            worst[i] = worst[i].max((y[i] - planned[i]).abs());
        }
    }
    worst
}

#[test]
fn each_interval_of_the_plan_re_integrates_to_its_next_node() {
    // At 60 intervals (about 2.5 km each) the largest gaps are 0.48 m/s, 2.4e-3 rad, 6.6 m,
    // 2e-3 kg and 4e-3 s; the bounds below leave a factor of about 1.5 to 10 on those. They are
    // the collocation's discretisation error, not the integrator's: doubling the intervals
    // divides the speed and altitude gaps by about 5 (Hermite-Simpson is of fourth order
    // where the solution is smooth, lower where a limit switches inside an interval), so at
    // least 4 is required.
    let coarse = interval_defects(&solve(problem(), 60));
    let fine = interval_defects(&solve(problem(), 120));
    let bounds = [1.0, 0.01, 10.0, 0.05, 0.05];
    for (i, (gap, bound)) in coarse.iter().zip(bounds).enumerate() {
        assert!(*gap < bound, "state {i}: a gap of {gap:e} over one interval");
    }
    for i in [0, 2] {
        assert!(coarse[i] > 4.0 * fine[i], "state {i}: {:e} then {:e}", coarse[i], fine[i]);
    }
}

#[test]
fn every_planned_point_is_inside_the_limits_written_here() {
    // Each limit written from BADA and ISA, independently of ilc-envelope, at every node and
    // midpoint. The tolerance is the planner's feasibility: rows within 1e-6 of the limit's
    // unit (1e5 N of thrust, 100 m/s of speed, 1 of Mach and C_L, 0.1 rad, 1000 m), which the
    // KKT residual of `the_climb_meets_every_constraint_and_looks_like_an_a320` bounds; the
    // formulas agree with the library's to rounding, far below that.
    let plan = solve(problem(), 60);
    let model = &plan.problem().model;
    let ac = &model.aircraft;
    let thrust = &ac.opf.thrust;
    let cl_max = ac.lift_coefficient_max(ilc_bada::Configuration::Cruise);
    for p in &plan.points {
        let at = format!("at {:.1} m along track", p.along_track_m);
        let max_thrust = max_climb_thrust(model, p.alt_m);
        let idle =
            if p.alt_m / FT_M > thrust.hp_des { thrust.ctdes_high } else { thrust.ctdes_low };
        assert!(p.thrust_n <= max_thrust + 0.1, "thrust {} > {max_thrust} N {at}", p.thrust_n);
        assert!(p.thrust_n >= idle * max_thrust - 0.1, "thrust {} below idle {at}", p.thrust_n);
        let v_mo = ac.opf.envelope.v_mo * KT_M_S;
        assert!(cas(p.tas_m_s, p.alt_m, 0.0) <= v_mo + 1e-4, "CAS above V_MO {at}");
        let mach = p.tas_m_s / ilc_atmosphere::isa::sound_speed(p.alt_m, 0.0);
        assert!(mach <= ac.opf.envelope.m_mo + 1e-6, "Mach {mach} above M_MO {at}");
        assert!((-1e-6..=cl_max + 1e-6).contains(&p.cl), "C_L {} {at}", p.cl);
        // The problem's path-angle bounds: 0 (no descent) to the default 15 degrees.
        assert!((-1e-7..=15f64.to_radians() + 1e-7).contains(&p.gamma_rad), "gamma {at}");
    }
    // The altitude windows at the fixes ahead of the start, where the mesh has a node.
    let problem = plan.problem();
    let ahead: Vec<_> = problem.waypoints.iter().filter(|w| w.along_track_m > 5500.0).collect();
    assert_eq!(ahead.len(), 3);
    for w in ahead {
        let node = plan
            .points
            .iter()
            .find(|p| p.node && (p.along_track_m - w.along_track_m).abs() < 1e-6)
            .expect("a node at the waypoint");
        let floor = w.min_alt_m.expect("a floor");
        assert!(node.alt_m >= floor - 1e-3, "{}: {} m below {floor} m", w.name, node.alt_m);
    }
}

#[test]
fn an_initial_state_below_the_minimum_speed_is_named_not_left_to_the_qp() {
    // 77 t from 220 kt at 1000 m: below 1.3 V_stall,CR, which by the bundled OPF's
    // V_stall,CR = 160.13 kt at m_ref = 65 t is 1.3 * 160.13 * sqrt(77 / 65) kt (the buffet
    // limit applies only from 15000 ft).
    let v_min_kt = 1.3 * 160.13 * (77.0_f64 / 65.0).sqrt();
    let at = |cas_kt: f64| {
        let mut p = problem();
        p.initial.mass_kg = 77_000.0;
        p.initial.tas_m_s = speed::cas_to_tas(cas_kt * KT_M_S, 1000.0, 0.0);
        p
    };
    match at(220.0).validated() {
        Err(ilc_planner::PlannerError::Problem { key, message }) => {
            assert_eq!(key, "initial");
            assert!(message.contains("below the clean minimum speed"), "{message}");
            assert!(message.contains(&format!("{v_min_kt:.1} kt CAS")), "{message} ({v_min_kt})");
        }
        other => panic!("expected the initial state to be rejected, got {other:?}"),
    }
    // Just above it the problem is valid (the planner then converges, as from 235 kt).
    assert!(at(v_min_kt + 0.5).validated().is_ok());
    assert!(at(235.0).validated().is_ok());
}

#[test]
fn a_plan_warm_started_from_another_mass_is_the_cold_plan() {
    // The next aircraft of a departure stream: 77 t from 235 kt, warm-started from the 65 t
    // plan from 220 kt, against the same problem planned from the schedule climb. Both are
    // SQP solutions to 1e-6 of one program on one mesh, so they must agree point by point.
    // The warm guess's first QP is infeasible (its linearised rows cannot all be met); the
    // elastic QP steps from it.
    let settings = PlanSettings::default();
    let light = plan(problem(), &settings).expect("plans");
    // From its own plan a problem is solved at once (measured: one iteration, against 10).
    let again = plan_from(problem(), &settings, &light).expect("plans");
    assert!(again.converged && again.iterations <= 2, "{} in {}", again.message, again.iterations);
    assert!(
        (again.fuel_kg - light.fuel_kg).abs() < 1e-3,
        "{} against {}",
        again.fuel_kg,
        light.fuel_kg
    );
    let heavy = || {
        let mut p = problem();
        p.initial.mass_kg = 77_000.0;
        p.initial.tas_m_s = speed::cas_to_tas(235.0 * KT_M_S, 1000.0, 0.0);
        p
    };
    let cold = plan(heavy(), &settings).expect("plans");
    let warm = plan_from(heavy(), &settings, &light).expect("plans");
    assert!(cold.converged && warm.converged, "{} / {}", cold.message, warm.message);
    // Measured: 1160.6486 kg both (independent IPOPT: 1160.62 kg), 9e-7 kg apart.
    assert!(
        (warm.fuel_kg - cold.fuel_kg).abs() < 1e-3,
        "{} against {}",
        warm.fuel_kg,
        cold.fuel_kg
    );
    assert_eq!(warm.points.len(), cold.points.len());
    for (w, c) in warm.points.iter().zip(&cold.points) {
        assert!(
            (w.alt_m - c.alt_m).abs() < 0.5 && (w.tas_m_s - c.tas_m_s).abs() < 0.05,
            "{w:?} against {c:?}"
        );
    }
    // Measured: 7 iterations, against 8.
    assert!(warm.iterations < cold.iterations, "{} against {}", warm.iterations, cold.iterations);
}

/// The problem without its waypoints: nothing on it is fixed to the ground, so a uniform
/// wind only moves it.
fn free_problem(params: ModelParameters) -> ClimbProblem {
    let mut problem = problem();
    problem.waypoints.clear();
    problem.model.params = params;
    problem
}

#[test]
fn in_a_uniform_tailwind_the_climb_is_the_calm_one_carried_by_the_air() {
    // With no waypoint fixed to the ground and no wind gradient, the air-relative problem
    // is the calm one: the same fuel and time, and the ground distance longer by W t.
    let (w, course) = (15.0, 90.0_f64.to_radians());
    let west =
        |alt_m| ProfileRow { alt_m, speed_m_s: w, from_direction_rad: 270.0_f64.to_radians() };
    let wind = WindProfile::new(&[west(0.0), west(20_000.0)]).expect("valid");
    let windy = ModelParameters {
        wind: WindModel::Profile(wind),
        course: Course::Fixed(course),
        ..ModelParameters::nominal()
    };
    let calm = solve(free_problem(ModelParameters::nominal()), 60);
    let carried = solve(free_problem(windy), 60);
    // The mesh is in ground distance, so the two discretise the air path a little
    // differently: to well under the 0.1 % that refining the mesh changes (above); measured
    // 5e-6 of the fuel, 3.6e-5 of the time and 5e-5 of the distance.
    let relative = |a: f64, b: f64| (a - b).abs() / b;
    assert!(relative(carried.fuel_kg, calm.fuel_kg) < 2e-4, "{} {}", carried.fuel_kg, calm.fuel_kg);
    assert!(relative(carried.time_s, calm.time_s) < 2e-4, "{} {}", carried.time_s, calm.time_s);
    let carried_by_air = calm.distance_m + w * calm.time_s;
    assert!(
        relative(carried.distance_m, carried_by_air) < 2e-4,
        "{} against {carried_by_air}",
        carried.distance_m
    );
    // The reference is the windy model's step map exactly.
    let (reference, _) = carried.reference(2.0).expect("converged");
    let disc = Discretization::new(2.0);
    for k in 0..reference.inputs.len() {
        let next =
            step(&carried.problem().model, &disc, &reference.states[k], &reference.inputs[k], k);
        assert_eq!(next, reference.states[k + 1], "sample {k}");
    }
}

#[test]
fn a_temperature_field_is_read_where_the_aircraft_is() {
    // A field of +6 K everywhere is the uniform ISA+6 K (the interpolation's rounding apart:
    // 1e-11 of the fuel measured).
    let uniform = |dev: f64| {
        AlongTrackTemperature::new(
            vec![0.0, 400_000.0],
            vec![0.0, 12_000.0],
            vec![0.0],
            vec![dev; 4],
        )
        .expect("valid")
    };
    let by_field = solve(
        free_problem(ModelParameters {
            temperature: Some(uniform(6.0)),
            ..ModelParameters::nominal()
        }),
        60,
    );
    let by_dev =
        solve(free_problem(ModelParameters { isa_dev_k: 6.0, ..ModelParameters::nominal() }), 60);
    assert!((by_field.fuel_kg - by_dev.fuel_kg).abs() < 1e-9 * by_dev.fuel_kg);
    // The free final distance is where the cost is flat (the Hamiltonian vanishes), so the
    // solver's tolerance leaves it less tied: 1e-4 m of 141 km measured.
    assert!((by_field.distance_m - by_dev.distance_m).abs() < 1e-8 * by_dev.distance_m);
    // A field that cools with distance and warms with height: the cruise Mach and the
    // waypoint's CAS limit hold at the air's own temperature there, by the ISA and pitot
    // formulas written here.
    let field = AlongTrackTemperature::new(
        vec![0.0, 400_000.0],
        vec![0.0, 12_000.0],
        vec![0.0],
        // (x, h) = (0, 0), (0, 12 km), (400 km, 0), (400 km, 12 km).
        vec![-4.0, 8.0, -12.0, 2.0],
    )
    .expect("valid");
    let mut problem = problem();
    problem.model.params.temperature = Some(field.clone());
    let max_cas = 250.0 * KT_M_S;
    problem.waypoints[1].max_cas_m_s = Some(max_cas);
    let plan = solve(problem, 60);
    let dev_at = |x: f64, h: f64| field.deviation(x, h);
    let last = plan.points[plan.points.len() - 1];
    let sound = |h: f64, dev: f64| (1.4 * 287.052_87 * (288.15 - 0.0065 * h + dev)).sqrt();
    let mach = last.tas_m_s / sound(last.alt_m, dev_at(last.along_track_m, last.alt_m));
    assert!((mach - 0.78).abs() < 1e-6, "Mach {mach}");
    // Against the uniform deviation at the start, it would be off by far more.
    assert!((last.tas_m_s / sound(last.alt_m, -4.0) - 0.78).abs() > 1e-3);
    let at_md051 = plan.waypoints.iter().find(|w| w.waypoint.name == "MD051").expect("MD051");
    let point = plan
        .points
        .iter()
        .find(|p| (p.along_track_m - at_md051.waypoint.along_track_m).abs() < 1e-6)
        .expect("a node at MD051");
    let dev = dev_at(point.along_track_m, point.alt_m);
    let cas = cas(point.tas_m_s, point.alt_m, dev);
    assert!(cas <= max_cas + 1e-6, "CAS {cas} m/s at MD051");
}
