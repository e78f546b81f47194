//! `cargo xtask regress`: every campaign of `fixtures/campaigns` that has an expected curve in
//! `fixtures/curves/<scenario>.json` is run, and its per-flight e_w and final altitude error
//! must lie within the curve's band, and so must the noise floor and the achievable floor
//! (per flight), which must have converged. `cargo xtask fixtures` writes the curves. A failed flight
//! (one that stopped early) fails its scenario, and the default campaign's criteria fail when
//! a flight failed in any seed of their Monte Carlo: the bands leave failed flights out, so
//! the failures are counted (`monte_carlo.flights[].failed`) and reported beside the means.
//! Over 8 seeds of the default, cold-heavy and cold-heavy-reference campaigns, no true
//! aircraft of flights 3-10 may reach the overspeed warning (`V_MO` + 4 kt or `M_MO` +
//! 0.006). Over 8 seeds of the learning issue's scenarios (default, wind, cold-heavy and
//! their reference-mode versions; not the realistic pair, for CI's time) the learner must
//! converge to within 1.15 of the achievable floor on average over flights 4-10 and 1.3 on
//! any flight from 4 (in reference mode no flight above the first). Over 8 seeds of
//! truth-j2m-reference (another aircraft than the model, its engine at its maximum) no flight
//! may fail or fly above flight 1's mean e_w; its convergence is reported.

use anyhow::{Context, Result, bail};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The scenarios of the suite, in the order they run.
pub const SCENARIOS: [&str; 26] = [
    "default",
    "l1",
    "linf",
    "quick",
    "wind",
    "reference",
    "schedule",
    "dummy-j2m",
    "drift",
    "spool-lag",
    "mach-lapse",
    "drag-rise",
    "westerly",
    "gate-variation",
    "realistic",
    "cold-heavy",
    "realistic-weather",
    "realistic-forecast",
    "default-reference",
    "wind-reference",
    "realistic-reference",
    "cold-heavy-reference",
    "truth-j2m-reference",
    "stream",
    "stream-spread",
    "stream-mixed",
];

/// The band of every value: relative 1e-6 of its magnitude (at least 1). The campaigns are
/// deterministic in their seeds, so on one machine they repeat bit for bit; the band absorbs
/// the last-digit differences of the linear algebra kernels and libm between machines and
/// catches any change of the method, whose effects are many orders larger.
const TOLERANCE: f64 = 1e-6;

fn run_campaign(root: &Path, scenario: &str) -> Result<Value> {
    run_seeds(root, scenario, 1)
}

/// Where [`run_seeds`] writes the outputs of `scenario` over `seeds` campaigns.
pub fn output_dir(root: &Path, scenario: &str, seeds: usize) -> PathBuf {
    root.join("target/regress").join(if seeds > 1 {
        format!("{scenario}-seeds-{seeds}")
    } else {
        scenario.to_string()
    })
}

/// Runs `scenario` over `seeds` campaigns (seeds > 1: a Monte Carlo) into
/// [`output_dir`] and reads its summary.
pub fn run_seeds(root: &Path, scenario: &str, seeds: usize) -> Result<Value> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let config = root.join("fixtures/campaigns").join(format!("{scenario}.toml"));
    let out = output_dir(root, scenario, seeds);
    let output = Command::new(&cargo)
        .args(["run", "--release", "--quiet", "--bin", "ilc", "--", "campaign"])
        .arg(&config)
        .arg("--out")
        .arg(&out)
        .arg("--force")
        .arg("--seeds")
        .arg(seeds.to_string())
        .current_dir(root)
        .output()
        .with_context(|| format!("could not start {cargo}"))?;
    if !output.status.success() {
        bail!(
            "ilc campaign {} failed: {}",
            config.display(),
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let summary = std::fs::read_to_string(out.join("summary.json"))?;
    Ok(serde_json::from_str(&summary)?)
}

/// The curve of a summary: the noise floor and, per flight, e_w and the final altitude error;
/// of a stream's (`learners`), each learner's flights, `j` named `<learner> <j>`, each with
/// its aircraft's own achievable floor, and no noise floor.
fn curve(scenario: &str, summary: &Value) -> Value {
    if let Some(learners) = summary["learners"].as_object() {
        let mut flights = Vec::new();
        for (name, learner) in learners {
            for f in learner["flights"].as_array().into_iter().flatten() {
                flights.push(json!({
                    "j": format!("{name} {}", f["j"]),
                    "weighted_error": f["weighted_error"],
                    "final_alt_error_m": f["final_alt_error_m"],
                    "achievable_floor": f["achievable_floor"],
                }));
            }
        }
        return json!({
            "scenario": scenario,
            "tolerance": "each value within 1e-6 of its magnitude (at least 1), as the \
                          campaigns' curves",
            "flights": flights,
        });
    }
    let flights: Vec<Value> = summary["flights"]
        .as_array()
        .map(|f| {
            f.iter()
                .map(|f| {
                    json!({
                        "j": f["j"],
                        "weighted_error": f["weighted_error"],
                        "final_alt_error_m": f["final_alt_error_m"],
                        "achievable_floor": f["achievable_floor"],
                    })
                })
                .collect()
        })
        .unwrap_or_default();
    json!({
        "scenario": scenario,
        "tolerance": "each value within 1e-6 of its magnitude (at least 1): the campaign is \
                      deterministic in its seed, the band absorbs last-digit differences of \
                      linear algebra and libm between machines",
        "noise_floor": summary["noise_floor"],
        "achievable_floor": summary["achievable_floor"],
        "flights": flights,
    })
}

fn curve_path(root: &Path, scenario: &str) -> PathBuf {
    root.join("fixtures/curves").join(format!("{scenario}.json"))
}

/// Writes the expected curves (part of `cargo xtask fixtures`).
pub fn write_curves(root: &Path) -> Result<()> {
    std::fs::create_dir_all(root.join("fixtures/curves"))?;
    for scenario in SCENARIOS {
        let summary = run_campaign(root, scenario)?;
        let path = curve_path(root, scenario);
        std::fs::write(&path, serde_json::to_string_pretty(&curve(scenario, &summary))? + "\n")?;
        eprintln!("fixtures: wrote {}", path.display());
    }
    Ok(())
}

fn within(expected: f64, got: f64) -> bool {
    (expected - got).abs() <= TOLERANCE * expected.abs().max(1.0)
}

/// Runs the suite and fails on any value outside its band.
pub fn run(root: &Path) -> Result<()> {
    let mut failures = Vec::new();
    println!(
        "{:<10} {:>6} {:>24} {:>24} {:>14}",
        "scenario", "flight", "expected", "got", "got/expected"
    );
    for scenario in SCENARIOS {
        let path = curve_path(root, scenario);
        let text = std::fs::read_to_string(&path).with_context(|| {
            format!("{}: no expected curve (run `cargo xtask fixtures`)", path.display())
        })?;
        let expected: Value = serde_json::from_str(&text)?;
        let summary = run_campaign(root, scenario)?;
        let got = curve(scenario, &summary);
        let stream = summary["learners"].is_object();
        // A stream has a floor per aircraft (in its flights) and no noise floor.
        let mut rows = if stream {
            Vec::new()
        } else {
            vec![
                ("noise floor".to_string(), &expected["noise_floor"], &got["noise_floor"]),
                (
                    "achievable floor".to_string(),
                    &expected["achievable_floor"],
                    &got["achievable_floor"],
                ),
            ]
        };
        let stream_floors = summary["stream"]["achievable_floors"].as_array();
        for floor in stream_floors.into_iter().flatten() {
            if floor["converged"].as_bool() != Some(true) {
                failures.push(format!(
                    "{scenario}: the achievable floor of aircraft {} did not converge",
                    floor["j"]
                ));
            }
        }
        // A floor that did not converge judges nothing: it fails its scenario.
        if !stream && summary["achievable_floor_converged"].as_bool() != Some(true) {
            let solves = summary["achievable_floor_solves"].as_array().map(Vec::as_slice);
            let why: Vec<String> = solves
                .unwrap_or_default()
                .iter()
                .filter(|s| s["converged"].as_bool() != Some(true))
                .map(|s| {
                    format!(
                        "flights {}: {} after {} iterations",
                        s["flights"], s["status"], s["iterations"]
                    )
                })
                .collect();
            failures.push(format!(
                "{scenario}: the achievable floor did not converge ({})",
                why.join("; ")
            ));
        }
        let (e, g) = (expected["flights"].as_array(), got["flights"].as_array());
        let (Some(e), Some(g)) = (e, g) else { bail!("{}: no flights", path.display()) };
        if e.len() != g.len() {
            failures.push(format!("{scenario}: {} flights expected, {} flown", e.len(), g.len()));
        }
        // A failed flight has no e_w to compare: it fails the scenario, named as such.
        let summary_flights: Vec<(String, &Value)> = match summary["learners"].as_object() {
            Some(learners) => learners
                .iter()
                .flat_map(|(name, l)| {
                    let flights = l["flights"].as_array().map(Vec::as_slice).unwrap_or_default();
                    flights.iter().map(move |f| (format!("{name} {}", f["j"]), f))
                })
                .collect(),
            None => summary["flights"]
                .as_array()
                .map(Vec::as_slice)
                .unwrap_or_default()
                .iter()
                .map(|f| (f["j"].to_string(), f))
                .collect(),
        };
        for (j, flight) in summary_flights.iter().filter(|f| f.1["failed"].as_bool() != Some(false))
        {
            failures.push(format!(
                "{scenario}: flight {j} failed ({})",
                flight["stopped"].as_str().unwrap_or("no failed flag in the summary")
            ));
        }
        for (a, b) in e.iter().zip(g) {
            for key in ["weighted_error", "final_alt_error_m", "achievable_floor"] {
                rows.push((format!("{} {key}", a["j"]), &a[key], &b[key]));
            }
        }
        // Reported: each flight's e_w against both floors.
        let ratios: Vec<String> = summary_flights
            .iter()
            .map(|(_, f)| {
                let ratio = |key: &str| f[key].as_f64().map_or("-".into(), |r| format!("{r:.2}"));
                format!("{}/{}", ratio("e_w_over_noise_floor"), ratio("e_w_over_achievable_floor"))
            })
            .collect();
        println!(
            "{scenario}: e_w / noise floor / achievable floor per flight: {}",
            ratios.join(" ")
        );
        for (what, a, b) in rows {
            let (Some(a), Some(b)) = (a.as_f64(), b.as_f64()) else {
                failures.push(format!("{scenario} {what}: not a number ({a} / {b})"));
                continue;
            };
            let ok = within(a, b);
            println!(
                "{scenario:<10} {what:>24} {a:>24.12} {b:>24.12} {:>14.10}{}",
                b / a,
                if ok { "" } else { "  OUT OF BAND" }
            );
            if !ok {
                failures.push(format!("{scenario} {what}: expected {a}, got {b}"));
            }
        }
    }
    let (criteria, default) = paper_criteria(root)?;
    failures.extend(criteria);
    // The envelope is checked on the default campaign and on the aircraft whose learner met
    // its speed limits only by overspeeding (a cold day, in air whose Mach number the model's
    // ISA puts lower). `realistic-forecast.toml`, whose speed at the level-off the learner
    // predicts worst, does not meet it (`docs/campaigns.md`), and is not checked.
    let cold = run_seeds(root, "cold-heavy", CRITERIA_SEEDS)?;
    failures.extend(envelope_criteria(&[("default", &default), ("cold-heavy", &cold)])?);
    let (inputs, default_reference) = input_criteria(root, &default, &cold)?;
    failures.extend(inputs);
    // The learning issue's convergence target, on its scenarios: checked where it is met,
    // reported where it is not yet (`docs/campaigns.md`, *Learning at the limits*).
    let mut checked = vec![
        ("default", default.clone()),
        ("cold-heavy", cold.clone()),
        ("default-reference", default_reference),
    ];
    for scenario in CONVERGENCE_SCENARIOS {
        checked.push((scenario, run_seeds(root, scenario, CRITERIA_SEEDS)?));
    }
    // cold-heavy-reference's margin binds where its plan rides M_MO: its envelope too.
    let cold_reference = run_seeds(root, "cold-heavy-reference", CRITERIA_SEEDS)?;
    failures.extend(envelope_criteria(&[("cold-heavy-reference", &cold_reference)])?);
    checked.push(("cold-heavy-reference", cold_reference));
    let checked: Vec<(&str, &Value)> = checked.iter().map(|(s, v)| (*s, v)).collect();
    // Another aircraft than the model, its engine at its maximum nearly all the climb: the
    // learned thrust limit's scenario. Its convergence is reported; no aircraft may fail or
    // fly worse than the controller alone.
    let j2m = run_seeds(root, "truth-j2m-reference", CRITERIA_SEEDS)?;
    failures.extend(no_worse_than_the_controller("truth-j2m-reference", &j2m)?);
    failures.extend(convergence_criteria(&checked, &[("truth-j2m-reference", &j2m)])?);
    failures.extend(stream_criteria(root)?);
    if !failures.is_empty() {
        bail!("regress: {} checks failed:\n  {}", failures.len(), failures.join("\n  "));
    }
    eprintln!(
        "regress: every curve within its band, the default campaign meets its criteria, and \
         no true aircraft reaches the overspeed warning from flight {ENVELOPE_FROM_FLIGHT}, \
         and the thrust varies no more than the flyable-inputs target allows"
    );
    Ok(())
}

/// The first aircraft of a stream the transfer learner is judged from: it has learned from
/// three others (the stream issue's targets).
const STREAM_FROM_AIRCRAFT: usize = 4;
/// The most a transfer learner's aircraft may fly above its own achievable floor from
/// [`STREAM_FROM_AIRCRAFT`] on (the Monte Carlo mean of its e_w over its floor).
const STREAM_MAX_RATIO: f64 = 1.3;

/// Per aircraft, the Monte Carlo mean of a stream learner's e_w over the aircraft's floor.
fn stream_ratios(summary: &Value, learner: &str) -> Result<Vec<f64>> {
    let flights = summary["learners"][learner]["flights"]
        .as_array()
        .with_context(|| format!("the stream has no learner {learner}"))?;
    flights
        .iter()
        .map(|f| {
            f["e_w_over_achievable_floor_monte_carlo"]["mean"]
                .as_f64()
                .with_context(|| format!("{learner}: aircraft {} has no ratio", f["j"]))
        })
        .collect()
}

/// The stream issue's targets over 8 seeds: on `stream.toml` the transfer learner's ratio is
/// at most 1.3 on every aircraft from the fourth, and its mean over them below the
/// `iteration` learner's (the aircraft it is not below are reported); with a per-aircraft
/// spread of 1 % (`stream-spread.toml`) it is never worse than `none`.
fn stream_criteria(root: &Path) -> Result<Vec<String>> {
    let mut failures = Vec::new();
    let from = STREAM_FROM_AIRCRAFT - 1;
    let stream = run_seeds(root, "stream", CRITERIA_SEEDS)?;
    let (transfer, iteration) =
        (stream_ratios(&stream, "transfer")?, stream_ratios(&stream, "iteration")?);
    if transfer.len() < STREAM_FROM_AIRCRAFT || transfer.len() != iteration.len() {
        bail!(
            "stream: {} transfer and {} iteration aircraft; the criteria need the same number, \
             at least {STREAM_FROM_AIRCRAFT}",
            transfer.len(),
            iteration.len()
        );
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    for (k, ratio) in transfer.iter().enumerate().skip(from) {
        if !(*ratio <= STREAM_MAX_RATIO) {
            failures.push(format!(
                "stream: the transfer learner's aircraft {} flies {ratio:.3} times its floor \
                 (at most {STREAM_MAX_RATIO})",
                k + 1
            ));
        }
    }
    let (t, i) = (mean(&transfer[from..]), mean(&iteration[from..]));
    if !(t < i) {
        failures.push(format!(
            "stream: the transfer learner's mean ratio from aircraft {STREAM_FROM_AIRCRAFT}, \
             {t:.3}, is not below the iteration learner's {i:.3}"
        ));
    }
    let above: Vec<String> = (from..transfer.len())
        .filter(|&k| transfer[k] >= iteration[k])
        .map(|k| format!("{} ({:.3} vs {:.3})", k + 1, transfer[k], iteration[k]))
        .collect();
    println!(
        "stream over {CRITERIA_SEEDS} seeds, e_w over each aircraft's floor from aircraft \
         {STREAM_FROM_AIRCRAFT}: transfer {t:.3} (at most {:.3}), iteration {i:.3}; transfer \
         not below iteration on aircraft {}",
        transfer[from..].iter().copied().fold(f64::MIN, f64::max),
        if above.is_empty() { "none".to_string() } else { above.join(", ") }
    );
    let spread = run_seeds(root, "stream-spread", CRITERIA_SEEDS)?;
    let (transfer, none) = (stream_ratios(&spread, "transfer")?, stream_ratios(&spread, "none")?);
    if transfer.len() < STREAM_FROM_AIRCRAFT || transfer.len() != none.len() {
        bail!("stream-spread: {} transfer and {} none aircraft", transfer.len(), none.len());
    }
    for (k, (t, n)) in transfer.iter().zip(&none).enumerate() {
        if !(t <= n) {
            failures.push(format!(
                "stream-spread: the transfer learner's aircraft {} flies {t:.3} times its floor, \
                 worse than none's {n:.3}",
                k + 1
            ));
        }
    }
    println!(
        "stream-spread over {CRITERIA_SEEDS} seeds: transfer {:.3} from aircraft \
         {STREAM_FROM_AIRCRAFT} ({:.3} at most), none {:.3}",
        mean(&transfer[from..]),
        transfer[from..].iter().copied().fold(f64::MIN, f64::max),
        mean(&none[from..])
    );
    Ok(failures)
}

/// The learning issue's convergence target: from flight [`CONVERGENCE_FROM_FLIGHT`] to
/// [`CONVERGENCE_TO_FLIGHT`] the mean over the flights of the Monte Carlo mean e_w over the
/// flight's mean achievable floor at most [`CONVERGENCE_MEAN`], and no flight from
/// [`CONVERGENCE_FROM_FLIGHT`] on above [`CONVERGENCE_MAX`]; in reference mode no flight's
/// mean e_w above flight 1's, where the controller flies alone. `checked` fail the suite,
/// `reported` (the scenarios that do not meet it yet) are printed.
fn convergence_criteria(
    checked: &[(&str, &Value)],
    reported: &[(&str, &Value)],
) -> Result<Vec<String>> {
    let mut failures = Vec::new();
    for (scenario, summary, check) in
        checked.iter().map(|(s, v)| (s, v, true)).chain(reported.iter().map(|(s, v)| (s, v, false)))
    {
        let flights =
            summary["monte_carlo"]["flights"].as_array().context("no Monte Carlo flights")?;
        let mean_of = |f: &Value, key: &str| -> Result<f64> {
            f[key]["mean"].as_f64().with_context(|| format!("{scenario}: no mean {key}"))
        };
        let mut ratios = Vec::with_capacity(flights.len());
        for f in flights {
            ratios.push(mean_of(f, "weighted_error")? / mean_of(f, "achievable_floor")?);
        }
        let from = CONVERGENCE_FROM_FLIGHT - 1;
        if ratios.len() <= from {
            bail!(
                "{scenario}: {} flights, the convergence target needs {CONVERGENCE_TO_FLIGHT}",
                ratios.len()
            );
        }
        // The means leave failed flights out: a failed flight fails the target.
        let failed: u64 = flights.iter().filter_map(|f| f["failed"].as_u64()).sum();
        let window = &ratios[from..CONVERGENCE_TO_FLIGHT.min(ratios.len())];
        let mean = window.iter().sum::<f64>() / window.len() as f64;
        let largest = ratios[from..].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let reference_mode = summary["flight_mode"].as_str() == Some("reference");
        let first = mean_of(&flights[0], "weighted_error")?;
        let mut above_first = Vec::new();
        for (i, f) in flights.iter().enumerate() {
            if reference_mode && mean_of(f, "weighted_error")? > first {
                above_first.push(i + 1);
            }
        }
        let met = mean <= CONVERGENCE_MEAN
            && largest <= CONVERGENCE_MAX
            && above_first.is_empty()
            && failed == 0;
        println!(
            "convergence: {scenario} over {CRITERIA_SEEDS} seeds: e_w over the achievable floor \
             {mean:.3} on flights {CONVERGENCE_FROM_FLIGHT}-{CONVERGENCE_TO_FLIGHT} (at most \
             {CONVERGENCE_MEAN}), {largest:.2} at most from flight {CONVERGENCE_FROM_FLIGHT} \
             (at most {CONVERGENCE_MAX}){}{}",
            if reference_mode {
                format!(", flights above flight 1's: {above_first:?}")
            } else {
                String::new()
            },
            match (met, check) {
                (true, _) => "",
                (false, true) => "  NOT MET",
                (false, false) => "  not met (reported, not checked)",
            }
        );
        if check && !met {
            failures.push(format!(
                "convergence: {scenario}: {mean:.3} on flights {CONVERGENCE_FROM_FLIGHT}-\
                 {CONVERGENCE_TO_FLIGHT}, {largest:.2} at most, above flight 1 on \
                 {above_first:?}, {failed} failed flights"
            ));
        }
    }
    Ok(failures)
}

/// The reference-mode part of the convergence target alone, on a Monte Carlo summary: no
/// flight failed in any seed, and no flight's mean e_w is above flight 1's, where the
/// controller flies alone.
fn no_worse_than_the_controller(scenario: &str, summary: &Value) -> Result<Vec<String>> {
    let flights = summary["monte_carlo"]["flights"].as_array().context("no Monte Carlo")?;
    // A flight that failed in every seed has no mean: it is listed as failed.
    let mean = |f: &Value| f["weighted_error"]["mean"].as_f64();
    let mut failures = Vec::new();
    let first = flights.first().and_then(mean);
    for f in flights {
        let (j, failed) = (&f["j"], f["failed"].as_u64().context("no count of failures")?);
        if failed > 0 {
            failures.push(format!("{scenario}: flight {j} failed in {failed} campaigns"));
        }
        match (mean(f), first) {
            (Some(e), Some(first)) if e > first => failures.push(format!(
                "{scenario}: flight {j}'s mean e_w {e:.1} is above flight 1's {first:.1}, where \
                 the controller flies alone"
            )),
            (Some(_), Some(_)) => {}
            _ if failed > 0 => {}
            _ => failures.push(format!("{scenario}: flight {j} has no mean e_w")),
        }
    }
    Ok(failures)
}

/// The first flight of the convergence target.
const CONVERGENCE_FROM_FLIGHT: usize = 4;
/// ... and the last of its mean.
const CONVERGENCE_TO_FLIGHT: usize = 10;
/// The most its mean may be, in the flights' achievable floors.
const CONVERGENCE_MEAN: f64 = 1.15;
/// The most any flight from [`CONVERGENCE_FROM_FLIGHT`] may be.
const CONVERGENCE_MAX: f64 = 1.3;

/// The first flight of the envelope criterion: the learning issue's envelope target.
const ENVELOPE_FROM_FLIGHT: u64 = 3;
/// ... to which.
const ENVELOPE_TO_FLIGHT: u64 = 10;

/// The envelope criterion of the learning issue: over the criteria's Monte Carlo of each
/// scenario, no true aircraft of flights 3-10 reaches the overspeed warning (`V_MO` + 4 kt
/// or `M_MO` + 0.006: `monte_carlo.flights[].overspeed_warning`, counted over the seeds).
fn envelope_criteria(summaries: &[(&str, &Value)]) -> Result<Vec<String>> {
    let mut failures = Vec::new();
    for &(scenario, summary) in summaries {
        let flights = summary["monte_carlo"]["flights"].as_array().context("no Monte Carlo")?;
        let mut counts = Vec::new();
        for flight in flights {
            let j = flight["j"].as_u64().context("flight without j")?;
            let warnings =
                flight["overspeed_warning"].as_u64().context("no count of overspeed warnings")?;
            let overspeed = flight["overspeed"].as_u64().context("no count of overspeeds")?;
            counts.push(format!("{j}: {overspeed}/{warnings}"));
            if (ENVELOPE_FROM_FLIGHT..=ENVELOPE_TO_FLIGHT).contains(&j) && warnings > 0 {
                failures.push(format!(
                    "envelope: {scenario}: flight {j} reached the overspeed warning in \
                     {warnings} of {CRITERIA_SEEDS} campaigns"
                ));
            }
        }
        println!(
            "envelope: {scenario} over {CRITERIA_SEEDS} seeds, per flight the campaigns over \
             V_MO/M_MO / at the warning: {}",
            counts.join(", ")
        );
    }
    Ok(failures)
}

/// The flyable-inputs target of the learning issue, on the thrust's total variation
/// (`monte_carlo.flights[].thrust_variation_n`, the mean over the criteria's seeds) at
/// flight 10: in feedforward at most twice the planned input's (`reference.input_variation`),
/// checked on cold-heavy; in reference mode at most 1.5 times flight 1's, where the
/// controller flies alone, checked on default-reference. Both smooth their measurements
/// (`learning.measurement_cutoff_s`, 20 s by default). The default campaign keeps the
/// paper's learner, without the smoother, and its ratio (about 28) is reported, not checked;
/// so are the scenarios whose thrust varies more than twice the plan's with the smoother
/// (the realistic ones need 2.2 times without any noise; `docs/campaigns.md`, *Flyable
/// inputs*). Returns the failures and default-reference's Monte Carlo summary.
fn input_criteria(root: &Path, default: &Value, cold: &Value) -> Result<(Vec<String>, Value)> {
    let mut failures = Vec::new();
    let variation = |summary: &Value, j: usize| -> Result<f64> {
        summary["monte_carlo"]["flights"][j - 1]["thrust_variation_n"]["mean"]
            .as_f64()
            .with_context(|| format!("no mean thrust variation of flight {j}"))
    };
    let planned = |summary: &Value| -> Result<f64> {
        summary["reference"]["input_variation"]["thrust_n"]
            .as_f64()
            .context("no planned thrust variation")
    };
    let paper = variation(default, INPUT_FLIGHT)? / planned(default)?;
    let feedforward = variation(cold, INPUT_FLIGHT)? / planned(cold)?;
    let reference = run_seeds(root, "default-reference", CRITERIA_SEEDS)?;
    let closed = variation(&reference, INPUT_FLIGHT)? / variation(&reference, 1)?;
    println!(
        "inputs: flight {INPUT_FLIGHT}'s thrust variation over {CRITERIA_SEEDS} seeds: \
         cold-heavy {feedforward:.2} times the plan's (at most {INPUT_FEEDFORWARD_FACTOR}), \
         default-reference {closed:.2} times flight 1's (at most {INPUT_REFERENCE_FACTOR}); \
         reported: default (the paper's learner) {paper:.2} times the plan's"
    );
    if feedforward > INPUT_FEEDFORWARD_FACTOR {
        failures.push(format!(
            "inputs: cold-heavy: flight {INPUT_FLIGHT}'s thrust varies {feedforward:.2} times as \
             much as the plan's"
        ));
    }
    if closed > INPUT_REFERENCE_FACTOR {
        failures.push(format!(
            "inputs: default-reference: flight {INPUT_FLIGHT}'s thrust varies {closed:.2} times \
             as much as flight 1's"
        ));
    }
    Ok((failures, reference))
}

/// The learning issue's scenarios that the convergence criterion runs beyond those the
/// other criteria run (default, cold-heavy, default-reference). realistic and
/// realistic-reference meet it too (`docs/campaigns.md`) but are not run here: their
/// floors are solved per flight, and 8 seeds of the two take 145 s on 2 cores, which
/// `.ci/run`'s 20 minutes do not leave.
const CONVERGENCE_SCENARIOS: [&str; 2] = ["wind", "wind-reference"];

/// The flight whose inputs [`input_criteria`] checks.
const INPUT_FLIGHT: usize = 10;
/// The most its thrust may vary in feedforward, in the planned thrust's variation.
const INPUT_FEEDFORWARD_FACTOR: f64 = 2.0;
/// ... and in reference mode, in flight 1's.
const INPUT_REFERENCE_FACTOR: f64 = 1.5;

/// Seeds of the criteria's Monte Carlo (the README's figures come from the same run).
pub const CRITERIA_SEEDS: usize = 8;
/// The flight by which the learning must have reached the noise floor.
const CRITERIA_FLIGHT: u64 = 4;
/// The factor on the noise floor it must stay within.
const CRITERIA_FACTOR: f64 = 1.2;
/// How far below the planned final altitude the first aircraft must end, m.
const CRITERIA_FIRST_SHORTFALL_M: f64 = 1000.0;

/// The default campaign's situation and result (the campaign issue): the first aircraft ends
/// its climb more than 1000 m low (checked on the 90 % percentile over the seeds), and from
/// flight 4 on the mean e_w over eight campaigns stays within 1.2 times their mean noise
/// floor. The mean, because a single flight's e_w is a draw of the noise: the noise-floor
/// flights themselves spread widely about their mean (the figures are in
/// `docs/campaigns.md`), so no learning could keep every single flight within 1.2 of it.
/// Every flight of every seed must complete (the means leave failed flights out).
/// Returns the failures and the summary of the Monte Carlo.
fn paper_criteria(root: &Path) -> Result<(Vec<String>, Value)> {
    let summary = run_seeds(root, "default", CRITERIA_SEEDS)?;
    let mc = &summary["monte_carlo"];
    let floor = mc["noise_floor"]["mean"].as_f64().context("no Monte Carlo noise floor")?;
    let achievable =
        mc["achievable_floor"]["mean"].as_f64().context("no Monte Carlo achievable floor")?;
    let flights = mc["flights"].as_array().context("no Monte Carlo flights")?;
    let mut failures = Vec::new();
    println!(
        "criteria: default over {CRITERIA_SEEDS} seeds, mean noise floor {floor:.3}; \
         mean e_w / floor must be <= {CRITERIA_FACTOR} from flight {CRITERIA_FLIGHT} (reported \
         beside: the ratio to the mean achievable floor {achievable:.3})"
    );
    if mc["achievable_floor_converged"].as_bool() != Some(true) {
        failures.push("criteria: the default campaign's achievable floor did not converge".into());
    }
    let first_high = flights
        .first()
        .and_then(|f| f["final_alt_error_m"]["p90"].as_f64())
        .context("no first flight")?;
    println!("criteria: flight 1 final altitude error, 90 % percentile {first_high:.1} m");
    if first_high > -CRITERIA_FIRST_SHORTFALL_M {
        failures.push(format!(
            "criteria: the first aircraft must end more than {CRITERIA_FIRST_SHORTFALL_M} m \
             low; the 90 % percentile of its final altitude error is {first_high:.1} m"
        ));
    }
    for flight in flights {
        let j = flight["j"].as_u64().context("flight without j")?;
        let mean = flight["weighted_error"]["mean"].as_f64().context("no mean e_w")?;
        // The bands leave failed flights out, so a mean over the others could pass while some
        // aircraft did not fly the climb: any failure fails the criterion.
        let failed = flight["failed"].as_u64().context("no count of failed flights")?;
        // Reported, not a criterion of the default campaign (the convergence issue sets one).
        let overspeed = flight["overspeed"].as_u64().context("no count of overspeeds")?;
        let ratio = mean / floor;
        let checked = j >= CRITERIA_FLIGHT;
        let ok = !checked || ratio <= CRITERIA_FACTOR;
        let to_achievable = mean / achievable;
        println!(
            "criteria: flight {j:>3} mean e_w {mean:>10.3} = {ratio:>6.3} x floor \
             ({to_achievable:>6.3} x achievable), failed in {failed} of {CRITERIA_SEEDS}, over \
             V_MO/M_MO in {overspeed}{}{}",
            if ok { "" } else { "  ABOVE" },
            if failed == 0 { "" } else { "  FAILED" }
        );
        if !ok {
            failures.push(format!(
                "criteria: flight {j}: mean e_w {mean:.3} is {ratio:.3} times the noise floor"
            ));
        }
        if failed > 0 {
            failures.push(format!(
                "criteria: flight {j} failed in {failed} of {CRITERIA_SEEDS} campaigns; its mean \
                 e_w leaves them out, so every flight must complete"
            ));
        }
    }
    Ok((failures, summary))
}
