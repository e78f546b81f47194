//! `ilc plan`: the fuel-optimal climb of a planner configuration, written as the reference
//! trajectory on the learner's grid (`reference.csv`, `reference.json`) and a report
//! (`plan.json`).

use crate::{output, perf, procedure};
use anyhow::{Context, Result, bail};
use ilc_planner::{Plan, PlanConfig, PlanSettings, Reference, ReferenceCheck};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A solved plan and its reference, with the wall-clock solve time.
pub struct Planned {
    /// The configuration.
    pub config: PlanConfig,
    /// The plan.
    pub plan: Plan,
    /// Its reference on the learner's grid.
    pub reference: Reference,
    /// How the reference compares with the plan.
    pub check: ReferenceCheck,
    /// Solve time, ms (the SQP, without reading files).
    pub solve_ms: f64,
}

/// Reads a planner configuration with its procedure and aircraft: the problem it poses.
pub fn load_problem(config_path: &Path) -> Result<(PlanConfig, ilc_planner::ClimbProblem)> {
    let file = config_path.display().to_string();
    let text = std::fs::read_to_string(config_path)
        .with_context(|| format!("{file}: cannot read the planner configuration"))?;
    let config = PlanConfig::parse(&file, &text)?;
    let base = config_path.parent().map(Path::to_path_buf).unwrap_or_default();
    let procedure = match &config.procedure {
        Some(path) => Some(procedure::load(&base.join(path))?),
        None => None,
    };
    let bada_dir = config.bada_dir.as_ref().map(|d| base.join(d));
    let aircraft = perf::load_aircraft(bada_dir.as_deref(), &config.aircraft_code)?;
    let problem = config.problem(aircraft, procedure.as_ref());
    Ok((config, problem))
}

/// Reads `config_path` (and its procedure and aircraft) and plans; a plan that does not
/// converge is an error carrying its residuals.
pub fn run(config_path: &Path) -> Result<Planned> {
    let (config, problem) = load_problem(config_path)?;
    solve(config_path, config, problem)
}

/// Plans `problem`, posed by the configuration `config` of the file `config_path`.
pub fn solve(
    config_path: &Path,
    config: PlanConfig,
    problem: ilc_planner::ClimbProblem,
) -> Result<Planned> {
    let file = config_path.display().to_string();
    let settings = PlanSettings { intervals: config.intervals, sqp: config.sqp.clone() };
    let start = Instant::now();
    let plan = ilc_planner::plan(problem, &settings)?;
    let solve_ms = start.elapsed().as_secs_f64() * 1e3;
    if !plan.converged {
        bail!(
            "{file}: the planner did not converge after {} SQP iterations ({}): KKT residuals \
             stationarity {:.2e}, feasibility {:.2e}, complementarity {:.2e}; no reference written",
            plan.iterations,
            plan.message,
            plan.residual.stationarity,
            plan.residual.feasibility,
            plan.residual.complementarity
        );
    }
    let (reference, check) = plan.reference(config.dt_s)?;
    Ok(Planned { config, plan, reference, check, solve_ms })
}

/// `t_s,tas_m_s,gamma_rad,x_m,h_m,mass_kg,thrust_n,cl`: one row per sample `k = 0..=N`; the
/// inputs of row `k < N` are held over `[t_k, t_k+1)`, and the last row repeats the inputs of
/// the one before (the reference has `N` inputs for `N + 1` states).
pub fn reference_csv(reference: &Reference) -> String {
    let mut out = String::from("t_s,tas_m_s,gamma_rad,x_m,h_m,mass_kg,thrust_n,cl\n");
    let n = reference.inputs.len();
    for (k, x) in reference.states.iter().enumerate() {
        let u = reference.inputs[k.min(n.saturating_sub(1))];
        // Writing to a String cannot fail.
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{}",
            k as f64 * reference.dt_s,
            x[0],
            x[1],
            x[2],
            x[3],
            x[4],
            u[0],
            u[1]
        );
    }
    out
}

/// The reference as JSON: its serde form (`dt_s`, `states` (`x*(0..=N)`,
/// `[V, gamma, x, h, m]`), `inputs` (`u*(0..N)`, `[T, C_L]`), SI), labelled with the plan's
/// name and the state and input names, which a reader ignores.
pub fn reference_json(name: &str, reference: &Reference) -> Result<Value> {
    let mut value = serde_json::to_value(reference)?;
    value["name"] = json!(name);
    value["state_names"] = json!(["tas_m_s", "gamma_rad", "x_m", "h_m", "mass_kg"]);
    value["input_names"] = json!(["thrust_n", "cl"]);
    Ok(value)
}

/// The report: the plan's figures, its verification outputs and the waypoints.
pub fn plan_json(planned: &Planned) -> Value {
    let Planned { config, plan, reference, check, solve_ms } = planned;
    let hamiltonian_max_abs = plan.costates.iter().map(|c| c.hamiltonian.abs()).fold(0.0, f64::max);
    // Active path limits: where each binds (first and last along-track position, count).
    let mut active: BTreeMap<&str, (f64, f64, usize)> = BTreeMap::new();
    for a in &plan.active {
        let entry = active.entry(a.name).or_insert((a.along_track_m, a.along_track_m, 0));
        entry.0 = entry.0.min(a.along_track_m);
        entry.1 = entry.1.max(a.along_track_m);
        entry.2 += 1;
    }
    let active: Vec<Value> = active
        .into_iter()
        .map(|(name, (from, to, points))| {
            json!({"limit": name, "from_m": from, "to_m": to, "points": points})
        })
        .collect();
    let fixes: Vec<Value> = plan
        .waypoints
        .iter()
        .map(|w| {
            json!({
                "name": w.waypoint.name,
                "along_track_m": w.waypoint.along_track_m,
                "planned_alt_m": w.alt_m,
                "planned_time_s": w.time_s,
                "min_alt_m": w.waypoint.min_alt_m,
                "max_alt_m": w.waypoint.max_alt_m,
                "margin_m": w.waypoint.min_alt_m.map(|m| w.alt_m - m),
            })
        })
        .chain(plan.behind_start.iter().map(|w| {
            json!({
                "name": w.name,
                "along_track_m": w.along_track_m,
                "planned_alt_m": null,
                "min_alt_m": w.min_alt_m,
                "max_alt_m": w.max_alt_m,
                "note": "behind the start of the climb: not constrained",
            })
        }))
        .collect();
    json!({
        "name": config.name,
        "converged": plan.converged,
        "message": plan.message,
        "fuel_kg": plan.fuel_kg,
        "time_s": plan.time_s,
        "distance_m": plan.distance_m,
        "solve_ms": solve_ms,
        "sqp_iterations": plan.iterations,
        "kkt_residual": plan.residual.max(),
        "kkt": {
            "stationarity": plan.residual.stationarity,
            "feasibility": plan.residual.feasibility,
            "complementarity": plan.residual.complementarity,
        },
        "hamiltonian_max_abs": hamiltonian_max_abs,
        "hamiltonian_unit": "kg/m",
        "end_held_at_last_waypoint": plan.end_held_at_last_waypoint,
        "max_limit_value_scaled": plan.max_limit_value,
        "fixes": fixes,
        "active_limits": active,
        "reference": {
            "dt_s": reference.dt_s,
            "samples": reference.inputs.len(),
            "max_alt_gap_m": check.max_alt_gap_m,
            "max_tas_gap_m_s": check.max_tas_gap_m_s,
            "worst_limit": check.worst_limit.0,
            "worst_limit_value": check.worst_limit.1,
        },
    })
}

/// `ilc plan CONFIG --out DIR`: writes `DIR/reference.csv`, `DIR/reference.json` and
/// `DIR/plan.json` (each through a temporary file; existing ones only with `force`) and
/// returns a short summary for the terminal.
pub fn write(config_path: &Path, out: &Path, force: bool) -> Result<String> {
    let files: Vec<PathBuf> =
        ["reference.csv", "reference.json", "plan.json"].iter().map(|f| out.join(f)).collect();
    if !force && let Some(existing) = files.iter().find(|f| f.exists()) {
        bail!("{} exists; pass --force to replace it", existing.display());
    }
    let planned = run(config_path)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let reference =
        serde_json::to_string_pretty(&reference_json(&planned.config.name, &planned.reference)?)?;
    let report = serde_json::to_string_pretty(&plan_json(&planned))?;
    output::write_new_file(&files[0], reference_csv(&planned.reference).as_bytes(), force)?;
    output::write_new_file(&files[1], reference.as_bytes(), force)?;
    output::write_new_file(&files[2], report.as_bytes(), force)?;
    let p = &planned.plan;
    Ok(format!(
        "{}: fuel {:.1} kg, {:.1} s, {:.1} km; {} SQP iterations, KKT residual {:.1e}, {:.0} ms; \
         reference of {} samples at {} s in {}\n",
        planned.config.name,
        p.fuel_kg,
        p.time_s,
        p.distance_m / 1e3,
        p.iterations,
        p.residual.max(),
        planned.solve_ms,
        planned.reference.inputs.len(),
        planned.reference.dt_s,
        out.display()
    ))
}
