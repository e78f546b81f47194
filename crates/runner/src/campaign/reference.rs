//! The campaign's reference: read from a reference JSON (as `ilc plan` writes it), planned
//! from a planner configuration, or the APF schedule climb of one; a planned one in the
//! learner's model (its forecast's wind and temperature, if it has one).

use super::config::{CampaignConfig, ReferenceSource};
use anyhow::{Context, Result, bail};
use ilc_planner::Reference;
use ilc_planner::procedure::Route;
use std::path::Path;

/// The reference of a campaign: read from its file, or planned from its configuration in
/// the learner's model (`config.learner_model`), so that it has no defect in that model.
pub fn of(config: &CampaignConfig) -> Result<Reference> {
    let path = match &config.reference {
        ReferenceSource::File(path) => return load(path),
        ReferenceSource::Plan(path) | ReferenceSource::Schedule(path) => path,
    };
    let (plan_config, mut problem) = crate::plan::load_problem(path)?;
    problem.model.params = config.learner_model.clone();
    if let (Some(_), Some(route)) = (&config.forecast, &config.route) {
        same_fixes(path, &problem, route)?;
    }
    if let ReferenceSource::Schedule(_) = &config.reference {
        let (reference, _) = ilc_planner::schedule_reference(&problem, plan_config.dt_s)
            .with_context(|| format!("{}: the schedule reference", path.display()))?;
        return Ok(reference);
    }
    Ok(crate::plan::solve(path, plan_config, problem)?.reference)
}

/// Checks that the planner configuration `path`, whose `[aircraft]` is `planned`, plans for
/// `model`, the data set of `whose` (the learner's): the same performance model, whichever
/// code resolved it.
pub fn plans_for(
    path: &Path,
    planned: &ilc_bada::Aircraft,
    model: &ilc_bada::Aircraft,
    whose: &str,
) -> Result<()> {
    if planned.same_model(model) {
        return Ok(());
    }
    let differ: Vec<&str> = [
        (planned.opf != model.opf, "OPF"),
        (planned.apf != model.apf, "APF"),
        (planned.globals != model.globals, "global parameters"),
    ]
    .into_iter()
    .filter_map(|(differs, what)| differs.then_some(what))
    .collect();
    bail!(
        "{}: plans for {} (its [aircraft]), but {whose} is {} (their {} differ): expected a plan \
         of that data set (the same [aircraft] code and bada_dir)",
        path.display(),
        planned.opf.code,
        model.opf.code,
        differ.join(", ")
    )
}

/// Checks that the campaign `config`'s `reference.plan` or `reference.schedule` plans for
/// `model`, its `aircraft.code`'s data set (a reference file carries no aircraft).
pub fn check_aircraft(config: &CampaignConfig, model: &ilc_bada::Aircraft) -> Result<()> {
    match &config.reference {
        ReferenceSource::File(_) => Ok(()),
        ReferenceSource::Plan(path) | ReferenceSource::Schedule(path) => {
            let (_, problem) = crate::plan::load_problem(path)?;
            plans_for(path, &problem.model.aircraft, model, "the campaign's aircraft.code")
        }
    }
}

/// Checks that the waypoints of the planner configuration `path` lie where the campaign's
/// route has its fixes of the same names (to 1 m): the forecast is sampled along the
/// campaign's route, and the plan that flies through it must be planned on that route.
fn same_fixes(path: &Path, problem: &ilc_planner::ClimbProblem, route: &Route) -> Result<()> {
    for w in &problem.waypoints {
        let fix = route.fixes.iter().find(|f| f.name == w.name);
        if !fix.is_some_and(|f| (f.along_track_m - w.along_track_m).abs() <= 1.0) {
            bail!(
                "{}: its waypoint {} at {:.1} km along its route is {} on the campaign's \
                 procedure: expected the campaign's procedure, along which [learning.weather] \
                 is sampled",
                path.display(),
                w.name,
                w.along_track_m / 1e3,
                fix.map_or("not".to_owned(), |f| format!("at {:.1} km", f.along_track_m / 1e3))
            );
        }
    }
    Ok(())
}

/// Reads a reference JSON (`dt_s`, `states`, `inputs`; other keys, like the names
/// `ilc plan` writes beside them, are ignored) and checks its shape and values.
pub fn load(path: &Path) -> Result<Reference> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{file}: cannot read the reference"))?;
    let reference: Reference = serde_json::from_str(&text)
        .with_context(|| format!("{file}: not a reference JSON (dt_s, states, inputs)"))?;
    let Reference { dt_s, states, inputs } = &reference;
    if inputs.is_empty() || states.len() != inputs.len() + 1 {
        bail!(
            "{file}: expected N + 1 states for N >= 1 inputs, found {} and {}",
            states.len(),
            inputs.len()
        );
    }
    if !(*dt_s > 0.0 && dt_s.is_finite()) {
        bail!("{file}: dt_s = {dt_s}: expected a positive number of seconds");
    }
    // Every number is finite: JSON has no NaN or infinity, and serde_json rejects a number
    // out of the range of f64.
    Ok(reference)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{mutate, mutation, scratch};
    use ilc_dynamics::vertical::X;
    use proptest::prelude::*;

    const SMALL: &str = r#"{
  "dt_s": 2.0,
  "states": [[128.6, 0.061, 5500.0, 1000.0, 65000.0], [129.0, 0.06, 5757.0, 1015.0, 64998.0]],
  "inputs": [[120000.0, 0.52]]
}"#;

    /// The error of `text` read as `reference.json` contains the file name and `expected`.
    fn check(dir: &Path, text: &str, expected: &str) {
        let path = dir.join("reference.json");
        std::fs::write(&path, text).expect("write");
        let message = format!("{:#}", load(&path).expect_err(expected));
        assert!(message.contains("reference.json") && message.contains(expected), "{message}");
    }

    #[test]
    fn a_reference_file_loads_and_its_errors_name_the_file_and_what_is_wrong() {
        let dir = scratch("reference-errors");
        let path = dir.join("reference.json");
        std::fs::write(&path, SMALL).expect("write");
        let reference = load(&path).expect("valid");
        assert_eq!((reference.dt_s, reference.states.len(), reference.inputs.len()), (2.0, 2, 1));
        assert_eq!(reference.states[1][X], 5757.0);
        check(&dir, &SMALL.replace("2.0,", "-2.0,"), "dt_s");
        check(&dir, &SMALL.replace("65000.0]", "\"heavy\"]"), "expected f64 at line 3");
        check(&dir, &SMALL.replace(", 0.52]", "]"), "expected an array of length 2");
        check(&dir, &SMALL.replace(", [129.0, 0.06, 5757.0, 1015.0, 64998.0]", ""), "N + 1 states");
        check(&dir, &SMALL.replace('{', "["), "not a reference JSON");
        check(&dir, &SMALL.replace("2.0,", "1e999,"), "not a reference JSON");
    }

    #[test]
    fn a_plan_of_another_data_set_than_the_campaigns_aircraft_is_an_error() {
        let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
        let text = std::fs::read_to_string(fixtures.join("campaigns/default.toml"))
            .expect("the default campaign")
            .replace("\"../", &format!("\"{}/", fixtures.display()));
        let reference = "file = \"".to_owned()
            + &fixtures.display().to_string()
            + "/references/a320-pinar1u-margin.json\"";
        assert!(text.contains(&reference));
        let dir = scratch("reference-aircraft");
        let path = dir.join("campaign.toml");
        let a320 = crate::perf::load_aircraft(None, "A320").expect("the bundled A320");
        let plan = |name: &str| {
            let plan =
                format!("plan = {:?}", fixtures.join("plans").join(name).display().to_string());
            std::fs::write(&path, text.replace(&reference, &plan)).expect("write");
            check_aircraft(&CampaignConfig::load(&path).expect("the campaign loads"), &a320)
        };
        // The A320's plan for the A320 is accepted; the DUMMY J2M's for the A320 is refused.
        assert!(plan("a320-pinar1u.toml").is_ok());
        let message = format!("{:#}", plan("j2m-pinar1u-margin.toml").expect_err("the J2M's"));
        assert!(
            message.contains(
                "j2m-pinar1u-margin.toml: plans for J2M___ (its [aircraft]), but the campaign's \
                 aircraft.code is A320__ (their OPF, APF differ)"
            ),
            "{message}"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn loading_a_mutated_or_arbitrary_reference_never_panics(
            edits in prop::collection::vec(mutation(), 1..6),
            bytes in prop::collection::vec(any::<u8>(), 0..256),
        ) {
            let dir = scratch("reference-mutated");
            let path = dir.join("reference.json");
            std::fs::write(&path, mutate(SMALL, &edits)).expect("write");
            let _ = load(&path);
            std::fs::write(&path, bytes).expect("write");
            let _ = load(&path);
        }
    }
}
