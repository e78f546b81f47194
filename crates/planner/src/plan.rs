//! `plan`: the fuel-optimal climb from a problem, with the verification outputs of the
//! collocation (costates, Hamiltonian, active path limits), and its reference trajectory on
//! the learner's time grid.

use crate::PlannerError;
use crate::nlp::{self, Element, Mesh, NP, NS, Nlp, POINT_SCALE};
use crate::problem::{ClimbProblem, Waypoint};
use crate::sqp::{self, KktResidual, SqpSettings};
use ilc_atmosphere::isa;
use ilc_bada::climb::{ClimbSettings, schedule_climb};
use ilc_dynamics::vertical::{self, VerticalModel};
use ilc_dynamics::{Discretization, step};
use ilc_envelope::{EnvelopeSettings, limit_values};

/// Settings of the planner.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanSettings {
    /// About how many collocation intervals in all (at least two between waypoints).
    pub intervals: usize,
    /// The SQP iteration.
    pub sqp: SqpSettings,
}

impl Default for PlanSettings {
    fn default() -> Self {
        Self { intervals: 60, sqp: SqpSettings::default() }
    }
}

/// One collocation point of the plan (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanPoint {
    /// Along-track distance from the departure end, m.
    pub along_track_m: f64,
    /// True airspeed, m/s.
    pub tas_m_s: f64,
    /// Flight-path angle, rad.
    pub gamma_rad: f64,
    /// Altitude, m.
    pub alt_m: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Time since the start, s.
    pub time_s: f64,
    /// Thrust, N.
    pub thrust_n: f64,
    /// Lift coefficient.
    pub cl: f64,
    /// Whether the point is a mesh node (else an interval midpoint).
    pub node: bool,
}

/// The costates at an interval's midpoint, from its Simpson-defect multipliers: the
/// sensitivity of the cost (kg of fuel, plus the cost index times time) to each state, in
/// kg per unit of `V` (m/s), `gamma` (rad), `h` (m), `m` (kg) and `t` (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Costate {
    /// Along-track distance of the midpoint, m.
    pub along_track_m: f64,
    /// `p_V, p_gamma, p_h, p_m, p_t`.
    pub values: [f64; NS],
    /// The Hamiltonian `p . dy/ds` there, kg/m: constant along an optimal climb of a calm
    /// atmosphere, zero with the free final distance, and allowed to jump only at waypoints
    /// whose constraint is active.
    pub hamiltonian: f64,
}

/// A path limit that binds somewhere.
#[derive(Clone, Debug, PartialEq)]
pub struct ActiveLimit {
    /// The limit.
    pub name: &'static str,
    /// Along-track distance of the point, m.
    pub along_track_m: f64,
    /// Its multiplier (cost per unit of the limit's scale).
    pub multiplier: f64,
}

/// A waypoint as planned.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedWaypoint {
    /// The constraint.
    pub waypoint: Waypoint,
    /// Planned altitude there, m.
    pub alt_m: f64,
    /// Planned time there, s.
    pub time_s: f64,
}

/// The planner's result. A plan that did not converge keeps its last iterate for
/// inspection, but [`Plan::reference`] refuses it.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Whether the KKT conditions hold to the tolerance.
    pub converged: bool,
    /// Why the iteration stopped.
    pub message: String,
    /// SQP iterations.
    pub iterations: usize,
    /// The KKT residuals of the last iterate.
    pub residual: KktResidual,
    /// The collocation points.
    pub points: Vec<PlanPoint>,
    /// Fuel burned, kg.
    pub fuel_kg: f64,
    /// Duration, s.
    pub time_s: f64,
    /// Along-track length of the climb, m.
    pub distance_m: f64,
    /// Costates and Hamiltonian at each interval's midpoint.
    pub costates: Vec<Costate>,
    /// The path limits with a positive multiplier.
    pub active: Vec<ActiveLimit>,
    /// The waypoints beyond the start, as planned.
    pub waypoints: Vec<PlannedWaypoint>,
    /// Waypoints at or before the start, not constrained.
    pub behind_start: Vec<Waypoint>,
    /// The largest value of any path limit `g` (scaled, `<= 0` when feasible) at the points.
    pub max_limit_value: f64,
    /// Whether the end of the climb is held at its shortest distance past the last waypoint
    /// (1 km): then the final distance is not free, and the Hamiltonian need not vanish.
    pub end_held_at_last_waypoint: bool,
    problem: ClimbProblem,
    /// The SQP's multipliers of every element's rows, for a warm start.
    multipliers: Vec<Vec<f64>>,
    /// The mesh's layout (the waypoints' nodes, the free segment's intervals): a program of
    /// the same layout has the same elements in the same order, so these multipliers fit it.
    layout: (Vec<usize>, usize),
}

/// `u` with each input's step from `previous` held to its rate (`rates` in SI, from
/// [`EnvelopeSettings::input_rates`]) over `dt_s`: what a reference's sampled inputs keep,
/// so that the learner's rate rows admit `u~ = 0`.
pub(crate) fn within_rates(
    mut u: [f64; vertical::NU],
    previous: Option<&[f64; vertical::NU]>,
    rates: &[Option<f64>; vertical::NU],
    dt_s: f64,
) -> [f64; vertical::NU] {
    if let Some(previous) = previous {
        for (i, rate) in rates.iter().enumerate() {
            if let Some(rate) = rate {
                u[i] = u[i].clamp(previous[i] - rate * dt_s, previous[i] + rate * dt_s);
            }
        }
    }
    u
}

/// Linear interpolation of `ys` over increasing `xs` at `x` (clamped at the ends).
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let last = xs.len() - 1;
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[last] {
        return ys[last];
    }
    let i = xs.partition_point(|&v| v <= x).clamp(1, last);
    let f = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
    ys[i - 1] + f * (ys[i] - ys[i - 1])
}

/// Where the mesh's free final segment starts, m along track: at the last waypoint, or at
/// the start without one.
fn free_start_m(problem: &ClimbProblem) -> f64 {
    problem.waypoints.last().map_or(problem.initial.along_track_m, |w| w.along_track_m)
}

/// The schedule climb (APF speeds, maximum climb thrust) of `problem` and the mesh for its
/// length: every plan of a problem is on this mesh, however it is started.
fn schedule_mesh(
    problem: &ClimbProblem,
    intervals: usize,
) -> Result<(Mesh, ilc_bada::climb::ClimbProfile, Vec<f64>), PlannerError> {
    let i = &problem.initial;
    let model = &problem.model;
    let mut settings = ClimbSettings::new(i.alt_m, problem.final_alt_m, i.mass_kg);
    // The schedule climb is flown at one deviation: the air's at the start.
    settings.isa_dev_k = model.params.isa_dev_at(i.along_track_m, i.alt_m);
    let climb = schedule_climb(&model.aircraft, &settings)
        .map_err(|e| PlannerError::InitialGuess(e.to_string()))?;
    let samples = &climb.samples;
    let s: Vec<f64> = samples.iter().map(|c| i.along_track_m + c.distance_m).collect();
    let end_m = *s.last().unwrap_or(&i.along_track_m);
    let stops: Vec<f64> = problem.waypoints.iter().map(|w| w.along_track_m).collect();
    let free_start = free_start_m(problem);
    if end_m - free_start < 2.0 * nlp::MIN_FINAL_LENGTH_M {
        return Err(PlannerError::InitialGuess(format!(
            "the schedule climb reaches {} m at {:.0} m along track, before the last waypoint \
             at {:.0} m; the planner needs the climb to end beyond the procedure",
            problem.final_alt_m, end_m, free_start
        )));
    }
    let mesh = Mesh::new(i.along_track_m, &stops, end_m, intervals);
    Ok((mesh, climb, s))
}

/// The schedule climb (APF speeds, maximum climb thrust) as a first guess.
fn initial_guess(
    problem: &ClimbProblem,
    intervals: usize,
) -> Result<(Mesh, Vec<f64>), PlannerError> {
    let model = &problem.model;
    let (mesh, climb, s) = schedule_mesh(problem, intervals)?;
    let samples = &climb.samples;
    let free_start = free_start_m(problem);
    let end_m = *s.last().unwrap_or(&problem.initial.along_track_m);
    let column = |f: &dyn Fn(&ilc_bada::climb::ClimbSample) -> f64| -> Vec<f64> {
        samples.iter().map(f).collect()
    };
    let tas = column(&|c| c.tas_m_s);
    let alt = column(&|c| c.alt_m);
    let mass = column(&|c| c.mass_kg);
    let time = column(&|c| c.time_s);
    let thrust = column(&|c| c.thrust_n);
    let gamma = column(&|c| (c.rocd_m_s / c.tas_m_s).clamp(-1.0, 1.0).asin());
    let length = end_m - free_start;
    let mut z = vec![0.0; mesh.points() * NP + 1];
    for p in 0..mesh.points() {
        let at = mesh.position(p, length);
        let (v, g, h, m) = (
            interpolate(&s, &tas, at),
            interpolate(&s, &gamma, at),
            interpolate(&s, &alt, at),
            interpolate(&s, &mass, at),
        );
        let rho = isa::density(h, model.params.isa_dev_at(at, h));
        let cl = model.aircraft.lift_coefficient(m, v, rho, g.cos());
        let point = [v, g, h, m, interpolate(&s, &time, at), interpolate(&s, &thrust, at), cl];
        for j in 0..NP {
            z[p * NP + j] = point[j] / POINT_SCALE[j];
        }
    }
    z[mesh.points() * NP] = length / nlp::LENGTH_SCALE;
    Ok((mesh, z))
}

/// A first guess from an earlier plan `previous` (of another mass, gate or atmosphere): its
/// points interpolated by along-track distance onto this problem's mesh, the mass shifted by
/// the change of the initial mass, the lift coefficient scaled by the mass ratio (lift
/// balances weight), and the first point the problem's initial state. Measured from a 77 t
/// plan, to 60-76 t: 5-8 SQP iterations, against 8-10 from the schedule climb (before the
/// Hessians' rounding changed: 5-7 with this lift coefficient, 6-8 with the speeds scaled
/// by the root of the mass ratio instead, 6-10 with neither).
fn guess_from(
    problem: &ClimbProblem,
    intervals: usize,
    previous: &Plan,
) -> Result<(Mesh, Vec<f64>), PlannerError> {
    let i = &problem.initial;
    let free_start = free_start_m(problem);
    let end_m = previous.points.last().map_or(i.along_track_m, |p| p.along_track_m);
    if end_m - free_start < 2.0 * nlp::MIN_FINAL_LENGTH_M {
        return Err(PlannerError::InitialGuess(format!(
            "the earlier plan ends at {end_m:.0} m along track, before this problem's last \
             waypoint at {free_start:.0} m; plan from the schedule climb instead"
        )));
    }
    let (mesh, ..) = schedule_mesh(problem, intervals)?;
    let s: Vec<f64> = previous.points.iter().map(|p| p.along_track_m).collect();
    let column = |f: fn(&PlanPoint) -> f64| -> Vec<f64> { previous.points.iter().map(f).collect() };
    let columns = [
        column(|p| p.tas_m_s),
        column(|p| p.gamma_rad),
        column(|p| p.alt_m),
        column(|p| p.mass_kg),
        column(|p| p.time_s),
        column(|p| p.thrust_n),
        column(|p| p.cl),
    ];
    let first = previous.points[0];
    let mass_change = i.mass_kg - first.mass_kg;
    let length = end_m - free_start;
    let mut z = vec![0.0; mesh.points() * NP + 1];
    for p in 0..mesh.points() {
        let at = mesh.position(p, length);
        let mut point: [f64; NP] = std::array::from_fn(|j| interpolate(&s, &columns[j], at));
        let mass = point[nlp::IM] + mass_change;
        point[nlp::ICL] *= mass / point[nlp::IM];
        point[nlp::IM] = mass;
        if p == 0 {
            (point[nlp::IV], point[nlp::IG], point[nlp::IH]) = (i.tas_m_s, i.gamma_rad, i.alt_m);
        }
        for j in 0..NP {
            z[p * NP + j] = point[j] / POINT_SCALE[j];
        }
    }
    z[mesh.points() * NP] = length / nlp::LENGTH_SCALE;
    Ok((mesh, z))
}

/// Plans the fuel-optimal climb of `problem` (paper Section IV) by Hermite-Simpson
/// collocation and SQP, from the schedule climb as the first guess.
pub fn plan(problem: ClimbProblem, settings: &PlanSettings) -> Result<Plan, PlannerError> {
    let (problem, behind_start) = problem.validated()?;
    let (mesh, z0) = initial_guess(&problem, settings.intervals)?;
    solve(problem, behind_start, mesh, z0, None, settings)
}

/// [`plan`] warm-started from an earlier plan `previous`, as for the next aircraft of a
/// departure stream (another take-off mass, gate speed or atmosphere on the same
/// procedure): its first guess is `previous`'s climb moved to this problem's initial state
/// and mass instead of the schedule climb, and `previous`'s multipliers weight its first
/// Hessian, as they are where the two meshes have the same layout (the same rows), else
/// carried to this mesh's rows as the continuous multipliers they discretise
/// (`Nlp::carried_multipliers`). The mesh is the one [`plan`] takes (from the schedule
/// climb's length), so the optimum is the same; the SQP needs fewer iterations the closer
/// the two problems are (measured: 1 from the same problem's plan; over the twenty aircraft
/// of `stream.toml`, 55-77 t, each from the earlier plan nearest in mass, 4.0 on average
/// against 7.6 from the schedule climb, and 4.4 with the multipliers carried only where the
/// layouts match). Fewer iterations are not always less time: from the 65 t plan, 77 t from
/// 235 kt takes 7 against 8, but the 65 t plan ends at the climb thrust limit, and 12 t
/// heavier its final segment is too short for the linearised defects to reach the cruise
/// Mach, so the first iterates' QPs are elastic, with a slack per row, and cost more than
/// the iteration saved (233 against 220 ms, `cargo bench -p ilc-planner`, one run).
pub fn plan_from(
    problem: ClimbProblem,
    settings: &PlanSettings,
    previous: &Plan,
) -> Result<Plan, PlannerError> {
    let (problem, behind_start) = problem.validated()?;
    let (mesh, z0) = guess_from(&problem, settings.intervals, previous)?;
    solve(problem, behind_start, mesh, z0, Some(previous), settings)
}

/// The plan of `plans` whose take-off mass is nearest `mass_kg` (the latest of equals), with
/// its index: the warm start for [`plan_from`] in a stream of aircraft of different masses.
/// The masses of consecutive departures are independent, so the previous aircraft's plan is
/// on average a third of their range away, and from there a warm start takes about as many
/// SQP iterations as the schedule climb (measured on `stream.toml`'s twenty aircraft, 55-77 t:
/// 7.4 from the previous plan and 7.6 cold, against 4.0 from the nearest).
pub fn nearest_in_mass(plans: &[Plan], mass_kg: f64) -> Option<(usize, &Plan)> {
    let distance =
        |p: &Plan| p.points.first().map_or(f64::INFINITY, |p| (p.mass_kg - mass_kg).abs());
    plans.iter().enumerate().rev().min_by(|a, b| distance(a.1).total_cmp(&distance(b.1)))
}

/// The SQP from the first guess `z0` on `mesh`, and the plan's verification outputs.
fn solve(
    problem: ClimbProblem,
    behind_start: Vec<Waypoint>,
    mesh: Mesh,
    z0: Vec<f64>,
    previous: Option<&Plan>,
    settings: &PlanSettings,
) -> Result<Plan, PlannerError> {
    let layout = (mesh.waypoint_points.clone(), mesh.free_intervals);
    let nlp = Nlp::new(&problem, mesh);
    // A warm start's multipliers: as they are on the same layout (the same rows), else
    // carried to this mesh's rows.
    let multipliers0 = previous.and_then(|previous| {
        if previous.layout == layout {
            return Some(previous.multipliers.clone());
        }
        let length = z0[nlp.length_var()] * nlp::LENGTH_SCALE;
        let s: Vec<f64> = (0..nlp.mesh.points()).map(|p| nlp.mesh.position(p, length)).collect();
        let old_s: Vec<f64> = previous.points.iter().map(|p| p.along_track_m).collect();
        nlp.carried_multipliers(&s, &previous.multipliers, &old_s)
    });
    let result = sqp::solve(&nlp, z0, multipliers0.as_deref(), &settings.sqp)?;
    let z = &result.z;
    let length = z[nlp.length_var()] * nlp::LENGTH_SCALE;
    let points: Vec<PlanPoint> = (0..nlp.mesh.points())
        .map(|p| {
            let v = |j: usize| z[p * NP + j] * POINT_SCALE[j];
            PlanPoint {
                along_track_m: nlp.mesh.position(p, length),
                tas_m_s: v(nlp::IV),
                gamma_rad: v(nlp::IG),
                alt_m: v(nlp::IH),
                mass_kg: v(nlp::IM),
                time_s: v(nlp::IT),
                thrust_n: v(nlp::ITHRUST),
                cl: v(nlp::ICL),
                node: p % 2 == 0,
            }
        })
        .collect();
    let (first, last) = (points[0], points[points.len() - 1]);
    let mut costates = Vec::new();
    let mut active = Vec::new();
    let mut max_limit_value = f64::NEG_INFINITY;
    let mut end_held = false;
    let values = nlp.elements.iter().map(|e| {
        let v: Vec<f64> = nlp.vars(e).iter().map(|&i| z[i]).collect();
        nlp.eval(e, &v)
    });
    for ((element, multipliers), rows) in nlp.elements.iter().zip(&result.multipliers).zip(values) {
        match *element {
            Element::Defect { interval } => {
                // L = J + lambda . c with c = (y_{k+1} - y_k - ...) / sigma: the costate of
                // Pontryagin's convention is p = -lambda / sigma, in cost units (1000 kg).
                let c = points[2 * interval + 1];
                let mut values = [0.0; NS];
                for j in 0..NS {
                    values[j] = -multipliers[j] / POINT_SCALE[j] * 1000.0;
                }
                let slope = nlp_slope(&problem.model, &c);
                let hamiltonian = values.iter().zip(&slope).map(|(p, f)| p * f).sum();
                costates.push(Costate { along_track_m: c.along_track_m, values, hamiltonian });
            }
            Element::Path { point } => {
                for ((limit, mu), g) in nlp.path_limits(point).iter().zip(multipliers).zip(&rows) {
                    max_limit_value = max_limit_value.max(*g);
                    if *mu > 1e-9 {
                        active.push(ActiveLimit {
                            name: limit.name(),
                            along_track_m: points[point].along_track_m,
                            multiplier: *mu,
                        });
                    }
                }
            }
            Element::FinalLength => end_held = multipliers[0] > 1e-9,
            _ => {}
        }
    }
    let waypoints = problem
        .waypoints
        .iter()
        .zip(&nlp.mesh.waypoint_points)
        .map(|(w, &p)| PlannedWaypoint {
            waypoint: w.clone(),
            alt_m: points[p].alt_m,
            time_s: points[p].time_s,
        })
        .collect();
    Ok(Plan {
        converged: result.converged,
        message: result.message,
        iterations: result.iterations,
        residual: result.residual,
        fuel_kg: first.mass_kg - last.mass_kg,
        time_s: last.time_s - first.time_s,
        distance_m: last.along_track_m - first.along_track_m,
        points,
        costates,
        active,
        waypoints,
        behind_start,
        max_limit_value,
        end_held_at_last_waypoint: end_held,
        problem,
        multipliers: result.multipliers,
        layout,
    })
}

/// `dy/ds` of a plan point (f64).
fn nlp_slope(model: &VerticalModel, p: &PlanPoint) -> [f64; NS] {
    use ilc_dynamics::Dynamics;
    let x = [p.tas_m_s, p.gamma_rad, p.along_track_m, p.alt_m, p.mass_kg];
    let d = model.derivative(&x, &[p.thrust_n, p.cl], p.time_s);
    let ground = d[vertical::X];
    [
        d[vertical::V] / ground,
        d[vertical::GAMMA] / ground,
        d[vertical::H] / ground,
        d[vertical::M] / ground,
        1.0 / ground,
    ]
}

/// A reference trajectory on the learner's time grid: `x*(0..=N)` and `u*(0..N)` every
/// `dt_s`, with `x*(k+1) = Phi(x*(k), u*(k))` for the step map of `ilc-dynamics`. Its serde
/// form is the `reference.json` that `ilc plan` writes and campaigns read: `dt_s`, `states`,
/// `inputs`, SI.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Reference {
    /// Sample period, s.
    pub dt_s: f64,
    /// `x*(0..=N)` in the vertical model's layout `(V, gamma, x, h, m)`.
    pub states: Vec<[f64; vertical::NX]>,
    /// `u*(0..N)`: `(T, C_L)`.
    pub inputs: Vec<[f64; vertical::NU]>,
}

/// How a reference made from a plan (or a schedule) compares with it: the verification
/// figures of the re-integration.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceCheck {
    /// Largest distance of the re-integrated altitude from the plan's, m.
    pub max_alt_gap_m: f64,
    /// Largest distance of the re-integrated speed from the plan's, m/s.
    pub max_tas_gap_m_s: f64,
    /// The limit with the largest value `g` along the reference (SI, `<= 0` when feasible).
    pub worst_limit: (&'static str, f64),
}

impl Plan {
    /// The problem the plan solves.
    pub fn problem(&self) -> &ClimbProblem {
        &self.problem
    }

    /// The plan's state and input at time `t_s` by linear interpolation between the points.
    pub fn at_time(&self, t_s: f64) -> PlanPoint {
        let times: Vec<f64> = self.points.iter().map(|p| p.time_s).collect();
        let column = |f: fn(&PlanPoint) -> f64| -> f64 {
            let ys: Vec<f64> = self.points.iter().map(f).collect();
            interpolate(&times, &ys, t_s)
        };
        PlanPoint {
            along_track_m: column(|p| p.along_track_m),
            tas_m_s: column(|p| p.tas_m_s),
            gamma_rad: column(|p| p.gamma_rad),
            alt_m: column(|p| p.alt_m),
            mass_kg: column(|p| p.mass_kg),
            time_s: t_s,
            thrust_n: column(|p| p.thrust_n),
            cl: column(|p| p.cl),
            node: false,
        }
    }

    /// The reference on a grid of `dt_s` over the climb's duration: the planned inputs at each
    /// sample, corrected by a proportional law on speed and path angle towards the planned
    /// states (gains 0.05/s and 0.2/s) so that the open-loop drift of the re-integration stays
    /// small, each step no faster than the envelope's input rates
    /// ([`EnvelopeSettings::input_rates`]), and held over each step of the RK4 step map.
    /// The recorded inputs are the ones
    /// flown, so `x*(k+1) = Phi(x*(k), u*(k))` holds exactly. Returns the reference and how
    /// it compares with the plan.
    pub fn reference(&self, dt_s: f64) -> Result<(Reference, ReferenceCheck), PlannerError> {
        if !self.converged {
            return Err(PlannerError::Problem {
                key: "plan".into(),
                message: format!(
                    "did not converge ({}; KKT residual {:.2e}): no reference",
                    self.message,
                    self.residual.max()
                ),
            });
        }
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return Err(PlannerError::Problem {
                key: "dt_s".into(),
                message: format!("{dt_s}: expected a positive number of seconds"),
            });
        }
        let model = &self.problem.model;
        let ac = &model.aircraft;
        let disc = Discretization::new(dt_s);
        let n = (self.time_s / dt_s).floor() as usize;
        let start = self.points[0];
        let mut x =
            [start.tas_m_s, start.gamma_rad, start.along_track_m, start.alt_m, start.mass_kg];
        let mut states = vec![x];
        let mut inputs: Vec<[f64; vertical::NU]> = Vec::with_capacity(n);
        let (mut max_alt_gap_m, mut max_tas_gap_m_s) = (0.0_f64, 0.0_f64);
        let mut worst_limit = ("none", f64::NEG_INFINITY);
        let envelope: &EnvelopeSettings = &self.problem.envelope;
        let rates = envelope.input_rates(model, &x);
        use ilc_dynamics::Dynamics;
        for k in 0..n {
            let t = k as f64 * dt_s;
            let target = self.at_time(t);
            let (v, gamma, h, m) =
                (x[vertical::V], x[vertical::GAMMA], x[vertical::H], x[vertical::M]);
            let dev = model.params.isa_dev_at(x[vertical::X], h);
            let q_s = 0.5 * isa::density(h, dev) * v * v * ac.wing_area_m2();
            let mut cl = target.cl + m * v * 0.2 * (target.gamma_rad - gamma) / q_s;
            let (idle, max_climb) = (ac.thrust_idle(h, v, dev), ac.thrust_max_climb(h, v, dev));
            let mut thrust =
                (target.thrust_n + m * 0.05 * (target.tas_m_s - v)).clamp(idle, max_climb);
            // Envelope protection: the accelerations are affine in thrust (1/m) and in C_L
            // (q S / m), so a step that would exceed a_l or a_n is cut back to the limit.
            // The drag changes with C_L, so the two cuts are repeated until they settle.
            let (a_l, a_n) = (ac.acc_long_max_m_s2(), ac.acc_norm_max_m_s2());
            for _ in 0..4 {
                let d = model.derivative(&x, &[thrust, cl], t);
                let excess_long = d[vertical::V] - d[vertical::V].clamp(-a_l, a_l);
                thrust =
                    (thrust - excess_long * m / model.params.thrust_factor).clamp(idle, max_climb);
                let normal = v * d[vertical::GAMMA];
                cl -= (normal - normal.clamp(-a_n, a_n)) * m / q_s;
            }
            // The input rates, last: the plan keeps them between its points, and the
            // corrections above must not step faster than the learner's rows allow.
            let u = within_rates([thrust, cl], inputs.last(), &rates, dt_s);
            for (name, g) in limit_values(model, envelope, &x, &u, t) {
                if g > worst_limit.1 {
                    worst_limit = (name, g);
                }
            }
            inputs.push(u);
            x = step(model, &disc, &x, &u, k);
            states.push(x);
            let planned = self.at_time(t + dt_s);
            max_alt_gap_m = max_alt_gap_m.max((x[vertical::H] - planned.alt_m).abs());
            max_tas_gap_m_s = max_tas_gap_m_s.max((x[vertical::V] - planned.tas_m_s).abs());
        }
        Ok((
            Reference { dt_s, states, inputs },
            ReferenceCheck { max_alt_gap_m, max_tas_gap_m_s, worst_limit },
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedure::Procedure;
    use crate::{PlanConfig, PlanSettings};

    fn problem_and_settings(intervals: usize) -> (ClimbProblem, PlanSettings) {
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
        (config.problem(aircraft, Some(&procedure)), PlanSettings { intervals, sqp: config.sqp })
    }

    #[test]
    fn carried_multipliers_are_those_of_the_other_mesh() {
        // One problem on two meshes of different layouts (60 and 45 intervals, a third
        // longer): the multipliers of the 60-interval plan, carried to the 45-interval mesh,
        // against that mesh's own converged ones. Rows carried without their quadrature
        // weight would be a third off.
        let (problem, fine) = problem_and_settings(60);
        let (_, coarse) = problem_and_settings(45);
        let a = plan(problem.clone(), &fine).expect("plans");
        let b = plan(problem.clone(), &coarse).expect("plans");
        assert!(a.converged && b.converged);
        assert_ne!(a.layout, b.layout);
        let (validated, _) = problem.validated().expect("valid");
        let (mesh, ..) = schedule_mesh(&validated, coarse.intervals).expect("mesh");
        let nlp = Nlp::new(&validated, mesh);
        let s = |p: &Plan| p.points.iter().map(|p| p.along_track_m).collect::<Vec<_>>();
        let carried =
            nlp.carried_multipliers(&s(&b), &a.multipliers, &s(&a)).expect("the same structure");
        // Per kind of row, summed over the mesh (per state component, per limit).
        let sums = |of: &dyn Fn(&nlp::Element) -> bool, rows: std::ops::Range<usize>| {
            let (mut ours, mut theirs, mut worst, mut largest) =
                (vec![0.0; rows.len()], vec![0.0; rows.len()], 0.0_f64, 0.0_f64);
            for (e, _) in nlp.elements.iter().enumerate().filter(|(_, e)| of(e)) {
                for (k, r) in rows.clone().enumerate() {
                    ours[k] += carried[e][r];
                    theirs[k] += b.multipliers[e][r];
                    worst = worst.max((carried[e][r] - b.multipliers[e][r]).abs());
                    largest = largest.max(b.multipliers[e][r].abs());
                }
            }
            (ours, theirs, worst / largest)
        };
        let defect = |e: &nlp::Element| matches!(e, nlp::Element::Defect { .. });
        let last = nlp.mesh.points() - 1;
        let interior = move |e: &nlp::Element| match e {
            nlp::Element::Path { point } => *point > 0 && *point < last,
            _ => false,
        };
        // The Simpson rows are the costates: measured 5e-4 of the largest apart at worst.
        let (_, _, worst) = sums(&defect, 0..NS);
        assert!(worst < 1e-3, "{worst}");
        // The interpolation rows: measured within 1.8 % summed per state component.
        let (ours, theirs, _) = sums(&defect, NS..2 * NS);
        for (o, t) in ours.iter().zip(&theirs).filter(|(_, t)| t.abs() > 1e-6) {
            assert!((o / t - 1.0).abs() < 0.03, "{ours:?} against {theirs:?}");
        }
        // The path limits: the climb thrust limit, active almost everywhere, within 0.1 %
        // (measured); the others, active on short arcs whose ends fall between the points,
        // within 9 %.
        let (ours, theirs, _) = sums(&interior, 0..nlp.path_limits(1).len());
        let total = |v: &[f64]| v.iter().sum::<f64>();
        assert!((total(&ours) / total(&theirs) - 1.0).abs() < 0.01, "{ours:?} against {theirs:?}");
        for (o, t) in ours.iter().zip(&theirs).filter(|(_, t)| **t > 1e-3) {
            assert!((o / t - 1.0).abs() < 0.15, "{ours:?} against {theirs:?}");
        }
    }
}
