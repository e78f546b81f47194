//! Tests of the campaign file: every fixture loads, defaults, and every bad value reported
//! at its file, line and key.

use super::*;
use crate::testing::{line_starting, mutate, mutation, scratch};
use ilc_atmosphere::units::DEG_RAD;
use ilc_atmosphere::wind::WindModel;
use ilc_dynamics::Course;
use proptest::prelude::*;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

/// `fixtures/campaigns/default.toml` with its paths made absolute, so that it loads from a
/// scratch directory.
fn default_text() -> String {
    let text = std::fs::read_to_string(fixtures().join("campaigns/default.toml"))
        .expect("the default campaign");
    text.replace("\"../", &format!("\"{}/", fixtures().display()))
}

fn load_bytes(dir: &Path, bytes: &[u8]) -> (PathBuf, Result<CampaignConfig>) {
    let path = dir.join("campaign.toml");
    std::fs::write(&path, bytes).expect("write the campaign");
    let result = CampaignConfig::load(&path);
    (path, result)
}

/// The error of the campaign `text` against `expected`, `AT => KEY: FRAGMENT ... FRAGMENT`:
/// the message starts `<file>:<line>: KEY: ` with `line` that of the first line of `text`
/// starting with `AT` (or, for `#N`, line N), and holds every fragment.
fn check(dir: &Path, text: &str, expected: &str) {
    let (at, rest) = expected.split_once(" => ").expect("AT => KEY: ...");
    let (key, fragments) = rest.split_once(": ").unwrap_or((rest.trim_end_matches(':'), ""));
    let (path, result) = load_bytes(dir, text.as_bytes());
    let message = match result {
        Ok(_) => panic!("{key}: accepted\n{text}"),
        Err(e) => format!("{e:#}"),
    };
    let line = match at.strip_prefix('#') {
        Some(number) => number.parse().expect("a line number after #"),
        None => line_starting(text, at),
    };
    let head = format!("{}:{line}: {key}: ", path.display());
    assert!(message.starts_with(&head), "expected {head:?}..., got {message:?}");
    for fragment in fragments.split(" ... ").filter(|f| !f.is_empty()) {
        assert!(message.contains(fragment), "{key}: {message:?} lacks {fragment:?}");
    }
}

#[test]
fn the_default_campaign_loads_with_the_values_of_its_file() {
    let dir = scratch("config-default");
    let (path, result) = load_bytes(&dir, default_text().as_bytes());
    let config = result.expect("the default campaign loads");
    assert_eq!((config.name.as_str(), config.seed, config.flights), ("default", 2026, 10));
    assert_eq!(config.noise_floor_flights, 20);
    let pinar1u = crate::procedure::load(&fixtures().join("procedures/LEMD-PINAR1U.toml"));
    assert_eq!(config.route, Some(pinar1u.expect("the procedure fixture").route()));
    assert_eq!(
        config.reference,
        ReferenceSource::File(fixtures().join("references/a320-pinar1u-margin.json"))
    );
    let t = &config.truth;
    assert_eq!(
        [t.thrust_factor, t.drag_factor, t.mass_offset_kg, t.fuel_flow_factor, t.isa_dev_k],
        [0.97, 1.03, 1000.0, 1.03, 5.0]
    );
    assert_eq!((&t.course, &t.wind), (&Course::Fixed(0.0), &WindModel::default()));
    assert_eq!(config.noise.measurement_std, [0.3, 0.0005, 10.0, 5.0, 10.0]);
    assert_eq!(config.noise.gust_time_constant_s, 20.0);
    assert_eq!(config.learning.update.alpha, 0.001);
    assert_eq!(config.learning.p0_std, [10.0, 0.05, 2000.0, 1000.0, 500.0]);
    assert_eq!(config.learning.kalman_measurement_std, [1.5, 0.008, 150.0, 40.0, 20.0]);
    assert_eq!(
        (config.mode, config.on_failure),
        (FlightMode::Feedforward, FailurePolicy::KeepLastGoodInput)
    );
    // The mass offset's line, for validate_mass.
    assert_eq!(config.file, path.display().to_string());
    assert_eq!(config.mass_offset_line, line_starting(&default_text(), "mass_offset_kg"));
}

#[test]
fn the_truth_effects_load_with_the_values_of_their_keys() {
    let dir = scratch("config-effects");
    let text = default_text().replace(
        "isa_dev_k = 5.0",
        "isa_dev_k = 5.0\nthrust_mach_lapse = 0.25\ndrag_rise_mach = 0.78\n\
         drag_rise_factor = 15.0\nspool_time_constant_s = 2.5",
    );
    let (_, result) = load_bytes(&dir, text.as_bytes());
    let config = result.expect("the default campaign with effects loads");
    let want = ilc_sim::TruthEffects {
        thrust_mach_lapse: 0.25,
        drag_rise_mach: Some(0.78),
        drag_rise_factor: 15.0,
        spool_time_constant_s: 2.5,
    };
    assert_eq!(config.truth_effects, want);
}

#[test]
fn every_fixture_campaign_loads() {
    let dir = fixtures().join("campaigns");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).expect("fixtures/campaigns") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            CampaignConfig::load(&path).unwrap_or_else(|e| panic!("{e:#}"));
            count += 1;
        }
    }
    assert!(count >= 7, "{count} campaigns");
}

#[test]
fn absent_keys_take_the_documented_defaults() {
    let dir = scratch("config-defaults");
    let reference = fixtures().join("references/a320-pinar1u-margin.json");
    let text = format!(
        "name = \"minimal\"\nseed = 1\nflights = 2\n[reference]\nfile = {:?}\n[flight]\n\
         on_failure = \"abort\"\n",
        reference.display().to_string()
    );
    let (_, result) = load_bytes(&dir, text.as_bytes());
    let config = result.expect("a minimal campaign loads");
    // The defaults of docs/campaigns.md, written out here.
    assert_eq!(config.truth, ModelParameters::nominal());
    let no_effects = ilc_sim::TruthEffects {
        thrust_mach_lapse: 0.0,
        drag_rise_mach: None,
        drag_rise_factor: 20.0,
        spool_time_constant_s: 0.0,
    };
    assert_eq!(config.truth_effects, no_effects);
    assert_eq!(config.noise, ilc_sim::NoiseSettings::default());
    let l = &config.learning;
    assert_eq!(l.update.norm, ilc_update::Norm::L2);
    assert_eq!(l.update.difference, ilc_update::Difference::First);
    assert_eq!(l.update.formulation, ilc_update::Formulation::Sparse);
    assert_eq!(l.update.alpha, 0.0);
    assert_eq!(l.state_scale, [1.0, 0.01, 100.0, 10.0, 10.0]);
    assert_eq!(l.state_weight, [1.0, 1.0, 1.0, 1.0, 0.0]);
    assert_eq!(l.input_scale, [10_000.0, 0.01]);
    assert_eq!(l.p0_std, [5.0, 0.02, 500.0, 200.0, 200.0]);
    assert_eq!(l.omega_std, [0.5, 0.002, 50.0, 20.0, 20.0]);
    assert_eq!(l.kalman_measurement_std, [0.3, 0.001, 10.0, 5.0, 10.0]);
    assert_eq!(config.noise_floor_flights, 5);
    assert_eq!((config.mode, config.on_failure), (FlightMode::Feedforward, FailurePolicy::Abort));
    assert_eq!(
        (config.aircraft_code.as_str(), config.bada_dir, config.route),
        ("A320", None, None)
    );
    // No [truth] table: a mass outside the limits is reported at line 1.
    assert_eq!(config.mass_offset_line, 1);
}

#[test]
fn every_bad_value_is_reported_at_its_file_line_and_key() {
    let dir = scratch("config-errors");
    let text = default_text();
    let edit = |from: &str, to: &str| {
        assert!(text.contains(from), "{from:?}");
        text.replacen(from, to, 1)
    };
    let with_flight = |table: &str| format!("{text}\n[flight]\n{table}\n");
    let reference_line = |line: &str| {
        let start = text.find("file = \"").expect("reference.file");
        let end = start + text[start..].find('\n').expect("end of line");
        format!("{}{line}{}", &text[..start], &text[end..])
    };
    let missing_procedure = dir.join("nowhere/LEMD.toml").display().to_string();
    // One case a line: (replace this, by this, `AT => KEY: FRAGMENT ... FRAGMENT` of check).
    #[rustfmt::skip]
    let edits: &[(&str, &str, &str)] = &[
        // TOML syntax.
        ("seed = 2026", "seed = = 2026", "seed = = => TOML syntax: column"),
        ("[noise]", "[noise", "[noise => TOML syntax:"),
        // Unknown keys, with the valid ones listed.
        ("flights = 10", "flights = 10\nflightz = 3", "flightz => flightz: unknown field `flightz` ... `flights` ... `procedure` ... `noise_floor`"),
        ("isa_dev_k = 5.0", "isa_dev_k = 5.0\nwind_scale = -0.5", "wind_scale => truth.wind_scale: -0.5: expected a finite factor >= 0 on the wind profile"),
        ("isa_dev_k = 5.0", "isa_dev_k = 5.0\nwind_scale = 2.0", "wind_scale => truth.wind_scale: 2: there is no truth.wind or truth.weather to scale"),
        ("[noise]", "[noise]\ngust_std = 0.1", "gust_std => noise.gust_std: unknown field `gust_std` ... `gust_accel_std_m_s2` ... `wind_scale_std`"),
        ("[noise_floor]", "[noise_flor]", "[noise_flor] => noise_flor: unknown field `noise_flor` ... `noise_floor`"),
        // Wrong types.
        ("flights = 10", "flights = \"ten\"", "flights = \"ten\" => flights: invalid type: string \"ten\" ... usize"),
        ("flights = 10", "flights = -1", "flights = -1 => flights: -1 ... usize"),
        ("seed = 2026", "seed = -5", "seed = -5 => seed: u64"),
        ("isa_dev_k = 5.0", "isa_dev_k = true", "isa_dev_k = true => truth.isa_dev_k: invalid type: boolean `true`"),
        ("measurement_std = [0.3, 0.0005", "measurement_std = [0.3, \"x\"", "measurement_std => noise.measurement_std[1]: invalid type: string \"x\""),
        ("measurement_std = [0.3, 0.0005,", "measurement_std = [0.3,", "measurement_std => noise.measurement_std: invalid length 4"),
        // Values out of range.
        ("gust_accel_std_m_s2 = 0.02", "gust_accel_std_m_s2 = -0.02", "gust_accel_std_m_s2 => noise.gust_accel_std_m_s2: -0.02: expected a finite number >= 0"),
        ("[0.3, 0.0005, 10.0, 5.0, 10.0]", "[0.3, 0.0005, -10.0, 5.0, 10.0]", "measurement_std => noise.measurement_std[2]: -10: expected a finite number >= 0"),
        ("isa_dev_std_k = 0.5", "isa_dev_std_k = nan", "isa_dev_std_k => noise.isa_dev_std_k: NaN: expected a finite number >= 0"),
        ("omega_std = [0.2,", "omega_std = [0.0,", "omega_std => learning.omega_std[0]: 0: expected a finite number > 0"),
        ("state_weight = [1.0, 1.0, 1.0, 1.0, 0.0]", "state_weight = [0, 0, 0, 0, 0]", "state_weight => learning.state_weight: expected at least one weight > 0"),
        ("alpha = 0.001", "alpha = -1e-3", "alpha => learning.alpha: -0.001: expected a finite number >= 0"),
        ("flights = 10", "flights = 0", "flights = 0 => flights: 0: expected at least 1"),
        ("flights = 10", "flights = 1000000", "flights = 1000000 => flights: at most 10000"),
        ("flights = 20", "flights = 0", "flights = 0 => noise_floor.flights: 0: expected at least 1"),
        ("thrust_factor = 0.97", "thrust_factor = 3.0", "thrust_factor => truth.thrust_factor: 3: expected a factor in (0.5, 2)"),
        ("mass_offset_kg = 1000.0", "mass_offset_kg = inf", "mass_offset_kg => truth.mass_offset_kg: inf: expected a finite mass"),
        ("isa_dev_k = 5.0", "isa_dev_k = 5.0\ncourse_deg = nan", "course_deg => truth.course_deg: NaN: expected a finite course"),
        ("isa_dev_k = 5.0", "isa_dev_k = 5.0\nthrust_mach_lapse = 1.0", "thrust_mach_lapse => truth.thrust_mach_lapse: 1: expected a lapse k_M in [0, 1)"),
        ("isa_dev_k = 5.0", "isa_dev_k = 5.0\ndrag_rise_mach = 1.2", "drag_rise_mach => truth.drag_rise_mach: 1.2: expected a critical Mach number in (0, 1)"),
        ("isa_dev_k = 5.0", "isa_dev_k = 5.0\ndrag_rise_factor = -20.0", "drag_rise_factor => truth.drag_rise_factor: -20: expected a finite factor >= 0"),
        ("isa_dev_k = 5.0", "isa_dev_k = 5.0\nspool_time_constant_s = nan", "spool_time_constant_s => truth.spool_time_constant_s: NaN: expected a finite time constant >= 0 s"),
        ("isa_dev_k = 5.0", "isa_dev_k = 5.0\nspool_time_constant_s = \"5 s\"", "spool_time_constant_s => truth.spool_time_constant_s: invalid type: string"),
        ("learning]\nnorm = \"l2\"", "learning]\nnorm = \"l3\"", "norm => learning.norm: \"l3\": expected \"l1\", \"l2\" or \"linf\""),
        ("difference = \"first\"", "difference = \"third\"", "difference => learning.difference: expected \"identity\", \"first\" or \"second\""),
        ("name = \"default\"", "name = \"../up\"", "name = => name: '/'"),
        ("name = \"default\"", "name = \" \"", "name = => name: empty"),
        ("code = \"A320\"", "code = \"B738\"", "code = => aircraft.code: \"B738\" ... aircraft.bada_dir"),
        ("code = \"A320\"", "code = \"A320\"\nbada_dir = \"no-bada\"", "bada_dir => aircraft.bada_dir: no-bada does not exist ... directory"),
        ("[noise]", "[truth.aircraft]\ncode = \"B738\"\n\n[noise]", "code = \"B738\" => truth.aircraft.code: \"B738\" ... truth.aircraft.bada_dir"),
        ("[noise]", "[truth.aircraft]\nbada_dir = \"no-bada\"\n\n[noise]", "bada_dir => truth.aircraft.bada_dir: no-bada does not exist ... directory"),
        ("[noise_floor]", "[drift]\nisa_dev_std_k = -0.5\n\n[noise_floor]", "isa_dev_std_k = -0.5 => drift.isa_dev_std_k: -0.5: expected a finite number >= 0"),
        ("[noise_floor]", "[drift]\nwind_direction_trend_deg = inf\n\n[noise_floor]", "wind_direction_trend_deg => drift.wind_direction_trend_deg: inf: expected a finite number"),
        ("[noise_floor]", "[drift]\nwind_speed_std = 0.1\n\n[noise_floor]", "wind_speed_std => drift.wind_speed_std: unknown field ... `wind_scale_std`"),
        ("omega_std = [0.2,", "omega_schedule_ratio = 0.5\nomega_std = [0.2,", "omega_schedule_ratio => learning.omega_schedule_ratio: expected learning.omega_schedule_ratio and learning.omega_schedule_floor together"),
        ("omega_std = [0.2,", "omega_schedule_ratio = 1.5\nomega_schedule_floor = 0.1\nomega_std = [0.2,", "omega_schedule_ratio => learning.omega_schedule_ratio: 1.5: expected a number in (0, 1]"),
        ("wind_scale_std = 0.05", "wind_scale_std = 0.05\ninitial_state_std = [2.5, 0.005, -300.0, 30.0, 300.0]", "initial_state_std => noise.initial_state_std[2]: -300: expected a finite number >= 0"),
        ("wind_scale_std = 0.05", "wind_scale_std = 0.05\ninitial_state_std = [2.5, 0.005]", "initial_state_std => noise.initial_state_std: invalid length 2"),
        ("alpha = 0.001", "alpha = 0.001\ninitial_deviation = \"true\"", "initial_deviation => learning.initial_deviation: \"true\": expected \"measured\" or \"ignored\""),
        ("alpha = 0.001", "alpha = 0.001\nmeasured_input = \"flown\"", "measured_input => learning.measured_input: \"flown\": expected \"commanded\" or \"applied\""),
        ("alpha = 0.001", "alpha = 0.001\nthrust_effectiveness = \"measured\"", "thrust_effectiveness => learning.thrust_effectiveness: \"measured\": expected \"model\" or \"identified\""),
        ("linearization = \"reference\"", "linearization = \"flown\"", "linearization => learning.linearization: \"flown\": expected \"reference\" or \"estimated\""),
        ("alpha = 0.001", "alpha = 0.001\nmodel_error = 1.5", "model_error => learning.model_error: 1.5: expected a relative error in [0, 1]"),
        ("alpha = 0.001", "alpha = 0.001\nair_temperature = \"isa\"", "air_temperature => learning.air_temperature: \"isa\": expected \"measured\" or \"model\""),
        ("alpha = 0.001", "alpha = 0.001\nthrust_limit = \"bada\"", "thrust_limit => learning.thrust_limit: \"bada\": expected \"learned\" or \"model\""),
        ("alpha = 0.001", "alpha = 0.001\ntemperature_std_k = [10.0, 0.0, 1.0]", "temperature_std_k => learning.temperature_std_k[1]: 0: expected a finite number > 0"),
        ("alpha = 0.001", "alpha = 0.001\nspeed_margin_sigma = -1.0", "speed_margin_sigma => learning.speed_margin_sigma: -1: expected a finite number >= 0"),
        ("alpha = 0.001", "alpha = 0.001\nspeed_margin_prior_flights = 0.0", "speed_margin_prior_flights => learning.speed_margin_prior_flights: 0: expected a finite number of flights > 0"),
        ("alpha = 0.001", "alpha = 0.001\nspeed_margin_spread = \"max\"", "speed_margin_spread => learning.speed_margin_spread: \"max\": expected \"pooled\" or \"larger\""),
        ("alpha = 0.001", "alpha = 0.001\nspeed_margin_spread = \"larger\"\nspeed_margin_prior_flights = 2.0", "speed_margin_prior_flights => learning.speed_margin_prior_flights: 2: pools the margin's spreads, which learning.speed_margin_spread = \"larger\" does not"),
        ("measurement_cutoff_s = 0.0", "measurement_cutoff_s = -20.0", "measurement_cutoff_s => learning.measurement_cutoff_s: -20: expected a finite period >= 0 s (0: no smoothing)"),
        ("measurement_cutoff_s = 0.0", "measurement_cutoff_s = 20.0\nmeasurement_smoothing = \"state\"", "measurement_smoothing => learning.measurement_smoothing: \"state\": expected \"innovation\" or \"measurement\""),
        ("measurement_cutoff_s = 0.0", "measurement_cutoff_s = 0.0\nmeasurement_smoothing = \"innovation\"", "measurement_smoothing => learning.measurement_smoothing: \"innovation\": chooses what the measurement smoother smooths, and learning.measurement_cutoff_s = 0 turns it off"),
        ("wind_scale_std = 0.05", "wind_scale_std = 0.05\ntemperature_std_k = -0.5", "temperature_std_k = -0.5 => noise.temperature_std_k: -0.5: expected a finite number >= 0"),
        ("[noise]", "[truth.aircraft]\ncod = \"A320\"\n\n[noise]", "cod = => truth.aircraft.cod: unknown field `cod` ... `bada_dir` ... `code`"),
        // Keys that belong together or are required.
        ("[reference]", "[reference]\nplan = \"a.toml\"", "[reference] => reference: exactly one of ... found `file` and `plan`"),
        ("seed = 2026\n", "", "#1 => seed: missing field `seed`"),
    ];
    for (from, to, expected) in edits {
        check(&dir, &edit(from, to), expected);
    }
    // Cases that are not one edit of the default campaign.
    check(
        &dir,
        &edit(
            "isa_dev_k = 5.0",
            "isa_dev_k = 5.0\nwind = [\n  { alt_m = 5000.0, speed_kt = 10.0, from_deg = 250.0 },\n  \
                 { alt_m = 1000.0, speed_kt = 30.0, from_deg = 260.0 },\n]",
        ),
        "{ alt_m = 1000.0 => truth.wind[1].alt_m: 1000: expected an altitude above the previous row's 5000 m",
    );
    check(
        &dir,
        &edit(
            "isa_dev_k = 5.0",
            "isa_dev_k = 5.0\nwind = [\n  { alt_m = 0.0, speed_kt = -10.0, from_deg = 250.0 },\n]",
        ),
        "{ alt_m = 0.0 => truth.wind[0].speed_kt: -10: expected a finite speed >= 0 kt",
    );
    check(
        &dir,
        &with_flight("mode = \"open\""),
        "mode = \"open\" => flight.mode: \"open\": expected \"feedforward\" or \"reference\"",
    );
    // The thrust effectiveness is feedforward's: in reference mode the decision is the
    // reference.
    check(
        &dir,
        &format!(
            "{}\n[flight]\nmode = \"reference\"\n",
            edit("alpha = 0.001", "alpha = 0.001\nthrust_effectiveness = \"identified\"")
        ),
        "thrust_effectiveness => learning.thrust_effectiveness: \"identified\": expected \"model\" in reference mode",
    );
    check(
        &dir,
        &with_flight("on_failure = \"retry\""),
        "on_failure => flight.on_failure: \"retry\": expected \"keep_input\" or \"abort\"",
    );
    check(
        &dir,
        &with_flight("tracking_r = [1e-8, -1.0]"),
        "tracking_r => flight.tracking_r[1]: -1: expected a finite number > 0",
    );
    // Paths that do not exist, named at their key's line.
    check(
        &dir,
        &edit(
            &format!("procedure = \"{}/procedures/LEMD-PINAR1U.toml\"", fixtures().display()),
            "procedure = \"nowhere/LEMD.toml\"",
        ),
        &format!("procedure = => procedure: {} ... does not exist", missing_procedure.as_str()),
    );
    check(
        &dir,
        &reference_line("file = \"missing.json\""),
        "file = \"missing.json\" => reference.file: missing.json does not exist",
    );
    check(
        &dir,
        &reference_line(&format!("schedule = {:?}", fixtures().display().to_string())),
        "schedule = => reference.schedule: is not a file",
    );
    check(&dir, &reference_line(""), "[reference] => reference: found none");
    check(
        &dir,
        &edit(
            "isa_dev_k = 5.0",
            "isa_dev_k = 5.0\nwind = [\n  { alt_m = 0.0, speed_kt = 10.0 },\n]",
        ),
        "{ alt_m = 0.0 => truth.wind[0].from_deg: missing field `from_deg`",
    );
    // A wind needs a course: the procedure's route or truth.course_deg.
    let windy =
        "isa_dev_k = 5.0\nwind = [\n  { alt_m = 0.0, speed_kt = 10.0, from_deg = 280.0 },\n]";
    let without_procedure = edit("isa_dev_k = 5.0", windy).replacen(
        &format!("procedure = \"{}/procedures/LEMD-PINAR1U.toml\"", fixtures().display()),
        "",
        1,
    );
    check(
        &dir,
        &without_procedure,
        "wind = [ => truth.wind: a wind is resolved on the route's course: expected a \
         `procedure` ... or a `truth.course_deg` (one course)",
    );
    // Nothing but the campaign file was written.
    let entries: Vec<_> = std::fs::read_dir(&dir).expect("dir").collect();
    assert_eq!(entries.len(), 1, "{entries:?}");
}

#[test]
fn a_wind_is_resolved_on_the_procedures_route_unless_course_deg_overrides_it() {
    let dir = scratch("config-course");
    let windy =
        "isa_dev_k = 5.0\nwind = [\n  { alt_m = 0.0, speed_kt = 10.0, from_deg = 280.0 },\n]";
    let text = default_text().replacen("isa_dev_k = 5.0", windy, 1);
    let route = crate::procedure::load(&fixtures().join("procedures/LEMD-PINAR1U.toml"))
        .expect("the procedure fixture")
        .route();
    let (_, result) = load_bytes(&dir, text.as_bytes());
    let course = result.expect("a wind on the route").truth.course;
    assert_eq!(course, route.course().expect("a parsed route"));
    // On the legs of PINAR1U: between the fixes, within 0.5 deg of the course each leg
    // leaves its fix on (the geodesic's azimuth turns by up to 0.4 deg along a leg).
    let deg = |x: f64| course.at(x) / DEG_RAD;
    let mut start_m = 0.0;
    for (i, fix) in route.fixes.iter().enumerate() {
        let out = if i == 0 {
            route.departure_course_deg
        } else {
            route.fixes[i - 1].course_out_deg.expect("not last")
        };
        let middle = deg(0.5 * (start_m + fix.along_track_m));
        assert!((middle - out).abs() < 0.5, "{}: {middle} deg against {out} deg", fix.name);
        start_m = fix.along_track_m;
    }
    // truth.course_deg overrides the route: one course, the procedure still gives the fixes.
    let fixed = text.replacen("isa_dev_k = 5.0", "isa_dev_k = 5.0\ncourse_deg = 75.0", 1);
    let (_, result) = load_bytes(&dir, fixed.as_bytes());
    let config = result.expect("a wind on one course");
    assert_eq!(config.truth.course, Course::Fixed(75.0 * std::f64::consts::PI / 180.0));
    assert_eq!(config.route, Some(route));
}

#[test]
fn truth_wind_scale_multiplies_the_wind_profile() {
    let dir = scratch("config-wind-scale");
    let windy = |speed_kt: f64, scale: &str| {
        let rows = format!(
            "isa_dev_k = 5.0\n{scale}wind = [\n  {{ alt_m = 0.0, speed_kt = {speed_kt}, from_deg = 280.0 }},\n  \
             {{ alt_m = 9000.0, speed_kt = {}, from_deg = 250.0 }},\n]",
            3.0 * speed_kt
        );
        let text = default_text().replacen("isa_dev_k = 5.0", &rows, 1);
        load_bytes(&dir, text.as_bytes()).1.expect("a wind").truth.wind
    };
    // Twice the wind of 12.5 kt rows is the wind of 25 kt rows (a factor of 2 is exact).
    assert_eq!(windy(12.5, "wind_scale = 2.0\n"), windy(25.0, ""));
    assert_ne!(windy(12.5, ""), windy(25.0, ""));
    // A factor of 0 is calm.
    assert_eq!(windy(12.5, "wind_scale = 0.0\n"), WindModel::default());
}

#[test]
fn bytes_that_are_not_utf8_are_reported_at_their_line() {
    let dir = scratch("config-utf8");
    let mut bytes = default_text().into_bytes();
    let at = bytes.windows(4).position(|w| w == b"seed").expect("seed");
    bytes[at] = 0xff;
    let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
    let (path, result) = load_bytes(&dir, &bytes);
    let message = format!("{:#}", result.expect_err("not UTF-8"));
    assert!(
        message.starts_with(&format!("{}:{line}: TOML syntax: byte 0xff", path.display())),
        "{message}"
    );
}

#[test]
fn hard_limits_are_read_in_their_units_and_switched_off_by_name() {
    let dir = scratch("config-hard-limits");
    let (_, result) = load_bytes(&dir, default_text().as_bytes());
    assert_eq!(result.expect("default").hard_limits, ilc_sim::HardLimits::default());
    let text = default_text()
        + "\n[hard_limits]\nstall_speed_factor = 1.1\ndive_cas_margin_kt = 31.0\n\
           dive_mach_margin = 0.05\naltitude_floor_m = 610.0\n\
           altitude_ceiling_margin_m = 300.0\npath_angle_max_deg = 20.0\n\
           off = [\"dive_mach\"]\n";
    let (_, result) = load_bytes(&dir, text.as_bytes());
    let limits = result.expect("valid hard limits").hard_limits;
    // 1 kt = 1852 m / 3600 s; 1 degree = pi / 180 rad, written out independently here.
    assert_eq!(limits.stall_speed_factor, Some(1.1));
    assert!((limits.dive_cas_margin_m_s.expect("on") - 31.0 * 1852.0 / 3600.0).abs() < 1e-12);
    assert_eq!(limits.dive_mach_margin, None);
    assert_eq!(limits.altitude_floor_m, Some(610.0));
    assert_eq!(limits.altitude_ceiling_margin_m, Some(300.0));
    let gamma = limits.path_angle_max_rad.expect("on");
    assert!((gamma - 20.0 * std::f64::consts::PI / 180.0).abs() < 1e-15);
    for edit in [
        ("path_angle_max_deg = 20.0", "path_angle_max_deg = 95.0"),
        ("stall_speed_factor = 1.1", "stall_speed_factor = 0.0"),
        ("dive_cas_margin_kt = 31.0", "dive_cas_margin_kt = -1.0"),
        ("off = [\"dive_mach\"]", "off = [\"dive_mach\", \"flutter\"]"),
    ] {
        let bad = text.replacen(edit.0, edit.1, 1);
        let (path, result) = load_bytes(&dir, bad.as_bytes());
        let message = format!("{:#}", result.map(|_| ()).expect_err(edit.1));
        let line = line_starting(&bad, edit.1.split(' ').next().expect("key"));
        let key = format!("hard_limits.{}", edit.1.split(' ').next().expect("key"));
        let head = format!("{}:{line}: {key}: ", path.display());
        assert!(message.starts_with(&head), "{message} does not start with {head}");
    }
}

#[test]
fn validate_mass_keeps_the_true_mass_within_the_aircraft_limits() {
    let dir = scratch("config-mass");
    let aircraft = ilc_bada::bundled::open_a320().expect("the bundled A320");
    // The bundled OPF's m_min and m_max are 42.6 t and 78 t (fixtures/aircraft).
    let (m_min, m_max) = (42_600.0, 78_000.0);
    let text = default_text();
    let (path, result) = load_bytes(&dir, text.as_bytes());
    let config = result.expect("the default campaign");
    assert_eq!(config.truth.mass_offset_kg, 1000.0);
    config.validate_mass(&aircraft, 65_000.0).expect("66 t is within the limits");
    config.validate_mass(&aircraft, m_max - 1000.0).expect("m_max itself is allowed");
    let line = line_starting(&text, "mass_offset_kg");
    let head = format!("{}:{line}: truth.mass_offset_kg: ", path.display());
    let message = format!("{:#}", config.validate_mass(&aircraft, 77_500.0).expect_err("78.5 t"));
    assert!(message.starts_with(&head), "{message}");
    for fragment in ["78500.0 kg", "[42600, 78000] kg", "[-34900.0, 500.0] kg"] {
        assert!(message.contains(fragment), "{message} lacks {fragment:?}");
    }
    // Below m_min with a negative offset; a NaN mass is never within the limits.
    let light = text.replacen("mass_offset_kg = 1000.0", "mass_offset_kg = -1000.0", 1);
    let (_, result) = load_bytes(&dir, light.as_bytes());
    let config = result.expect("a lighter true aircraft");
    let message =
        format!("{:#}", config.validate_mass(&aircraft, m_min + 500.0).expect_err("42.1 t"));
    assert!(message.starts_with(&head) && message.contains("42100.0 kg"), "{message}");
    assert!(config.validate_mass(&aircraft, f64::NAN).is_err());
    // Without the key, at the line of its [truth] table.
    let absent = text.replacen("mass_offset_kg = 1000.0\n", "", 1);
    let (_, result) = load_bytes(&dir, absent.as_bytes());
    let config = result.expect("no mass offset");
    let message = format!("{:#}", config.validate_mass(&aircraft, m_max + 1.0).expect_err("over"));
    let table = line_starting(&absent, "[truth]");
    assert!(
        message.starts_with(&format!("{}:{table}: truth.mass_offset_kg: ", path.display())),
        "{message}"
    );
}

/// TOML-shaped noise: lines of the campaign's and the planner's keys and tables with
/// values of every type, so that the parsers get past the syntax.
fn toml_lines() -> impl Strategy<Value = Vec<u8>> {
    let key = prop::sample::select(vec![
        "name",
        "seed",
        "flights",
        "procedure",
        "[reference]",
        "file",
        "plan",
        "schedule",
        "[truth]",
        "mass_offset_kg",
        "wind",
        "[noise]",
        "measurement_std",
        "[learning]",
        "norm",
        "p0_std",
        "[noise_floor]",
        "[flight]",
        "mode",
        "on_failure",
        "tracking_r",
        "[aircraft]",
        "code",
        "bada_dir",
        "[initial]",
        "mass_kg",
        "[cruise]",
        "mach",
        "[planner]",
        "intervals",
        "dt_s",
        "[[truth.wind]]",
        "alt_m",
    ]);
    let value = prop::sample::select(vec![
        "0",
        "-1",
        "1e400",
        "nan",
        "-inf",
        "2.0",
        "18446744073709551616",
        "\"\"",
        "\"l2\"",
        "\"abort\"",
        "\"reference\"",
        "\"/\"",
        "true",
        "[]",
        "[1.0, 2.0]",
        "[1, 2, 3, 4, 5]",
        "[-1.0, 0.0, 1.0, 2.0, 3.0]",
        "{}",
        "[{ alt_m = 0.0, speed_kt = 1.0, from_deg = 2.0 }]",
        "{ alt_m = 1.0 }",
        "1979-05-27",
        "'''\n'''",
    ]);
    prop::collection::vec((key, value), 0..30).prop_map(|lines| {
        let mut out = String::new();
        for (key, value) in lines {
            if key.starts_with('[') {
                out.push_str(&format!("{key}\n"));
            } else {
                out.push_str(&format!("{key} = {value}\n"));
            }
        }
        out.into_bytes()
    })
}

fn plan_text() -> String {
    std::fs::read_to_string(fixtures().join("plans/a320-pinar1u.toml")).expect("the plan")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn loading_arbitrary_bytes_never_panics(
        bytes in prop_oneof![prop::collection::vec(any::<u8>(), 0..2048), toml_lines()],
    ) {
        let dir = scratch("config-fuzz-bytes");
        let _ = load_bytes(&dir, &bytes);
        let _ = ilc_planner::PlanConfig::parse("fuzz.toml", &String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn loading_a_mutated_default_campaign_never_panics(
        mutations in prop::collection::vec(mutation(), 1..5),
    ) {
        let dir = scratch("config-fuzz-campaign");
        let _ = load_bytes(&dir, &mutate(&default_text(), &mutations));
    }

    #[test]
    fn parsing_a_mutated_plan_config_never_panics(
        mutations in prop::collection::vec(mutation(), 1..5),
    ) {
        let bytes = mutate(&plan_text(), &mutations);
        let _ = ilc_planner::PlanConfig::parse("fuzz.toml", &String::from_utf8_lossy(&bytes));
    }
}

// ---------------------------------------------------------------------------------------------
// docs/campaigns.md documents every key of the file (the tidy check of the campaign schema)
// ---------------------------------------------------------------------------------------------

/// The keys serde lists for an unknown key `__tidy` placed at `path` (`[]` for the top
/// level), by the schema's own `deny_unknown_fields` error: `None` if the value at `path` is
/// not a table. `as_array` puts the table in an array (an array of tables, `[[...]]`).
fn keys_at(path: &[String], as_array: bool) -> Option<Vec<String>> {
    let mut value = toml::Value::Table(toml::map::Map::from_iter([(
        "__tidy".to_string(),
        toml::Value::Integer(1),
    )]));
    if as_array {
        value = toml::Value::Array(vec![value]);
    }
    for key in path.iter().rev() {
        value = toml::Value::Table(toml::map::Map::from_iter([(key.clone(), value)]));
    }
    let text = toml::to_string(&value).expect("a TOML document");
    let message = match toml::from_str::<schema::Raw>(&text) {
        Ok(_) => panic!("{path:?}: a key `__tidy` was accepted"),
        Err(e) => e.message().to_string(),
    };
    let listed = message.strip_prefix("unknown field `__tidy`, expected ")?;
    // serde lists `a`, `b` or `a`, `b`, `c` as "one of `a`, `b`, `c`" but two as "`a` or `b`".
    let listed = listed.strip_prefix("one of ").unwrap_or(listed);
    Some(
        listed
            .split([',', ' '])
            .filter(|k| k.starts_with('`'))
            .map(|k| k.trim_matches('`').to_string())
            .collect(),
    )
}

/// Every key path of the campaign file, from its schema: (dotted path, the keys of its rows
/// if it is an array of tables).
fn schema_keys(path: &mut Vec<String>, out: &mut Vec<(String, Vec<String>)>) {
    let keys = keys_at(path, false).expect("a table");
    for key in keys {
        path.push(key);
        if keys_at(path, false).is_some() {
            schema_keys(path, out);
        } else {
            let rows = keys_at(path, true).unwrap_or_default();
            out.push((path.join("."), rows));
        }
        path.pop();
    }
}

#[test]
fn docs_campaigns_md_documents_every_key_of_the_campaign_file() {
    let docs_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/campaigns.md");
    let docs = std::fs::read_to_string(&docs_path).expect("docs/campaigns.md");
    // The key table's rows: `| `key` | meaning | ...`.
    let rows: Vec<(&str, &str)> = docs
        .lines()
        .filter_map(|l| {
            let rest = l.strip_prefix("| `")?;
            let (key, _) = rest.split_once('`')?;
            Some((key, l))
        })
        .collect();
    let mut keys = Vec::new();
    schema_keys(&mut Vec::new(), &mut keys);
    assert!(keys.len() > 40, "the schema walk found only {} keys: {keys:?}", keys.len());
    let mut gaps = Vec::new();
    for (key, row_keys) in &keys {
        match rows.iter().find(|(documented, _)| documented == key) {
            None => gaps.push(format!("`{key}` is not in the key table")),
            Some((_, line)) => {
                for row_key in row_keys.iter().filter(|k| !line.contains(k.as_str())) {
                    gaps.push(format!("the row of `{key}` does not name its key `{row_key}`"));
                }
            }
        }
    }
    for (documented, _) in &rows {
        if !keys.iter().any(|(key, _)| key == documented) {
            gaps.push(format!("`{documented}` is documented but is no key of the file"));
        }
    }
    assert!(gaps.is_empty(), "{}:\n  {}", docs_path.display(), gaps.join("\n  "));
}

#[test]
fn the_gate_variation_and_the_learners_initial_deviation_are_read() {
    use super::InitialDeviation;
    let dir = scratch("config-gate");
    // Without the key, no gate variation, and the learner has no deviation to use.
    let (_, result) = load_bytes(&dir, default_text().as_bytes());
    let config = result.expect("the default campaign");
    assert_eq!(config.noise.initial_state_std, [0.0; 5]);
    assert_eq!(config.learning.initial_deviation, InitialDeviation::Ignored);
    // A varying gate: the learner uses each flight's measured deviation, unless told not to.
    let varied = default_text().replace(
        "wind_scale_std = 0.05",
        "wind_scale_std = 0.05\ninitial_state_std = [2.5, 0.005, 300.0, 30.0, 300.0]",
    );
    let (_, result) = load_bytes(&dir, varied.as_bytes());
    let config = result.expect("a varying gate");
    assert_eq!(config.noise.initial_state_std, [2.5, 0.005, 300.0, 30.0, 300.0]);
    assert_eq!(config.learning.initial_deviation, InitialDeviation::Measured);
    let ignored = varied.replace("alpha = 0.001", "alpha = 0.001\ninitial_deviation = \"ignored\"");
    let (_, result) = load_bytes(&dir, ignored.as_bytes());
    assert_eq!(result.expect("ignored").learning.initial_deviation, InitialDeviation::Ignored);
    let measured =
        default_text().replace("alpha = 0.001", "alpha = 0.001\ninitial_deviation = \"measured\"");
    let (_, result) = load_bytes(&dir, measured.as_bytes());
    assert_eq!(result.expect("measured").learning.initial_deviation, InitialDeviation::Measured);
}

#[test]
fn reference_mode_defaults_to_the_applied_input_and_a_tenth_of_a_prior_flight() {
    use super::MeasuredInput;
    let dir = scratch("config-measured-input");
    let (_, result) = load_bytes(&dir, default_text().as_bytes());
    let feedforward = result.expect("feedforward").learning;
    assert_eq!(feedforward.measured_input, MeasuredInput::Commanded);
    assert_eq!(feedforward.speed_margin_prior_flights, Some(1.0));
    let reference = format!("{}\n[flight]\nmode = \"reference\"\n", default_text());
    let (_, result) = load_bytes(&dir, reference.as_bytes());
    let reference_mode = result.expect("reference mode").learning;
    assert_eq!(reference_mode.measured_input, MeasuredInput::Applied);
    assert_eq!(reference_mode.speed_margin_prior_flights, Some(0.1));
    // Either is chosen in either mode.
    let commanded =
        reference.replace("alpha = 0.001", "alpha = 0.001\nmeasured_input = \"commanded\"");
    let (_, result) = load_bytes(&dir, commanded.as_bytes());
    assert_eq!(result.expect("commanded").learning.measured_input, MeasuredInput::Commanded);
    let applied =
        default_text().replace("alpha = 0.001", "alpha = 0.001\nmeasured_input = \"applied\"");
    let (_, result) = load_bytes(&dir, applied.as_bytes());
    assert_eq!(result.expect("applied").learning.measured_input, MeasuredInput::Applied);
}

#[test]
fn the_thrust_limit_is_learned_unless_the_file_keeps_the_models() {
    use super::ThrustLimit;
    let dir = scratch("config-thrust-limit");
    let (_, result) = load_bytes(&dir, default_text().as_bytes());
    assert_eq!(result.expect("default").learning.thrust_limit, ThrustLimit::Learned);
    let model = default_text().replace("alpha = 0.001", "alpha = 0.001\nthrust_limit = \"model\"");
    let (_, result) = load_bytes(&dir, model.as_bytes());
    assert_eq!(result.expect("model").learning.thrust_limit, ThrustLimit::Model);
}

#[test]
fn drift_and_the_omega_schedule_are_read_in_their_units() {
    let dir = scratch("config-drift");
    let text = default_text()
        .replace(
            "[noise_floor]",
            "[drift]\nwind_scale_std = 0.03\nwind_direction_std_deg = 2.0\n\
             wind_direction_trend_deg = -1.0\nisa_dev_trend_k = 0.05\n\n[noise_floor]",
        )
        .replace(
            "omega_std = [0.2,",
            "omega_schedule_ratio = 0.7\nomega_schedule_floor = 0.2\nomega_std = [0.2,",
        );
    let (_, result) = load_bytes(&dir, text.as_bytes());
    let config = result.expect("a drifting campaign");
    let d = &config.drift;
    assert_eq!(
        (d.wind_scale_std, d.wind_scale_trend, d.isa_dev_std_k, d.isa_dev_trend_k),
        (0.03, 0.0, 0.0, 0.05)
    );
    assert!((d.wind_direction_std_rad - 2.0_f64.to_radians()).abs() < 1e-15);
    assert!((d.wind_direction_trend_rad + 1.0_f64.to_radians()).abs() < 1e-15);
    assert_eq!(
        config.learning.omega_schedule,
        ilc_estimation::OmegaSchedule::Geometric { ratio: 0.7, floor: 0.2 }
    );
    // Without the keys: no drift and a constant Omega.
    let (_, result) = load_bytes(&dir, default_text().as_bytes());
    let config = result.expect("the default campaign");
    assert_eq!(config.drift, ilc_sim::DriftSettings::default());
    assert_eq!(config.learning.omega_schedule, ilc_estimation::OmegaSchedule::Constant);
}

/// The default campaign as a stream of `flights` aircraft with `stream`'s keys, planned from
/// the default plan.
fn stream_text(flights: usize, stream: &str) -> String {
    let plan = fixtures().join("plans/a320-pinar1u.toml");
    let text = default_text();
    let start = text.find("[reference]").expect("[reference]");
    let end = start + text[start..].find("\n[").expect("a table after [reference]");
    format!(
        "{}[reference]\nplan = {:?}\n\n[stream]\n{stream}\n{}",
        &text[..start],
        plan.display().to_string(),
        &text[end + 1..]
    )
    .replacen("flights = 10", &format!("flights = {flights}"), 1)
}

#[test]
fn a_stream_loads_its_masses_spreads_and_learners() {
    let dir = scratch("config-stream");
    let text = stream_text(3, "mass_kg = [55000.0, 77000.0]\nthrust_factor_std = 0.01");
    let (_, result) = load_bytes(&dir, text.as_bytes());
    let stream = result.expect("the stream loads").stream.expect("a stream");
    assert_eq!(stream.masses, StreamMasses::Uniform { min_kg: 55000.0, max_kg: 77000.0 });
    assert_eq!((stream.thrust_factor_std, stream.drag_factor_std), (0.01, 0.0));
    assert_eq!(stream.load_sheet_error_kg, 0.0);
    assert_eq!(stream.learners, StreamLearner::ALL.to_vec());
    // Listed learners are reported in one order, whatever the file's.
    let text = stream_text(
        3,
        "masses_kg = [60000.0, 61000.0, 62000.0]\nlearners = [\"iteration\", \"none\"]",
    );
    let stream = load_bytes(&dir, text.as_bytes()).1.expect("loads").stream.expect("a stream");
    assert_eq!(stream.masses, StreamMasses::Listed(vec![60000.0, 61000.0, 62000.0]));
    assert_eq!(stream.learners, vec![StreamLearner::None, StreamLearner::Iteration]);
    // Without [stream], none.
    let (_, result) = load_bytes(&dir, default_text().as_bytes());
    assert_eq!(result.expect("the default campaign").stream, None);
}

/// A `[[stream.types]]` table of the DUMMY J2M with `keys`.
fn j2m_type(keys: &str) -> String {
    let dir = fixtures().join("bada3/dummy");
    format!(
        "\n[[stream.types]]\ncode = \"J2M\"\nbada_dir = {:?}\n{keys}",
        dir.display().to_string()
    )
}

#[test]
fn a_mixed_stream_loads_its_types_and_each_flights() {
    let dir = scratch("config-stream-types");
    let plan = fixtures().join("plans/j2m-pinar1u-margin.toml");
    let keys = format!("plan = {:?}\nmass_kg = [50000.0, 66000.0]", plan.display().to_string());
    let text = stream_text(
        3,
        &format!(
            "mass_kg = [55000.0, 77000.0]\ncodes = [\"A320\", \"j2m\", \"A320\"]\n{}",
            j2m_type(&keys)
        ),
    );
    let stream = load_bytes(&dir, text.as_bytes()).1.expect("loads").stream.expect("a stream");
    assert_eq!(stream.type_of, [0, 1, 0]);
    let codes: Vec<&str> = stream.types.iter().map(|t| t.code.as_str()).collect();
    assert_eq!(codes, ["A320", "J2M"]);
    let (own, j2m) = (&stream.types[0], &stream.types[1]);
    assert_eq!((own.bada_dir.as_ref(), own.plan.as_ref()), (None, None));
    assert_eq!(own.mass_kg, Some([55000.0, 77000.0]));
    assert_eq!(j2m.bada_dir, Some(fixtures().join("bada3/dummy")));
    assert_eq!((j2m.plan.as_ref(), j2m.mass_kg), (Some(&plan), Some([50000.0, 66000.0])));
    // Listed masses are every aircraft's, whatever its type; a type's plan is optional.
    let text = stream_text(
        2,
        &format!("masses_kg = [60000.0, 61000.0]\ncodes = [\"J2M\", \"A320\"]\n{}", j2m_type("")),
    );
    let stream = load_bytes(&dir, text.as_bytes()).1.expect("loads").stream.expect("a stream");
    assert_eq!(stream.type_of, [1, 0]);
    assert_eq!((stream.types[1].plan.as_ref(), stream.types[1].mass_kg), (None, None));
    // Without codes, one type: the campaign's.
    let text = stream_text(2, "mass_kg = [55000.0, 77000.0]");
    let stream = load_bytes(&dir, text.as_bytes()).1.expect("loads").stream.expect("a stream");
    assert_eq!((stream.types.len(), stream.type_of), (1, vec![0, 0]));
}

#[test]
fn a_bad_mixed_stream_is_reported_at_its_key() {
    let dir = scratch("config-stream-type-errors");
    let range = "mass_kg = [55000.0, 77000.0]\n";
    let cases = [
        (
            stream_text(2, &format!("{range}codes = [\"A320\"]")),
            "codes => stream.codes: 1 codes for 2 flights: expected one per flight (`flights`)",
        ),
        (
            stream_text(2, &format!("{range}codes = [\"A320\", \"B738\"]")),
            "codes => stream.codes[1]: \"B738\": expected \"A320\" (`aircraft.code`, or a",
        ),
        (
            stream_text(2, &format!("{range}{}", j2m_type("mass_kg = [50000.0, 66000.0]"))),
            "[stream] => stream.codes: missing: `[[stream.types]]` are flown where",
        ),
        (
            stream_text(2, &format!("{range}codes = [\"A320\", \"J2M\"]{}", j2m_type(""))),
            "[[stream.types]] => stream.types[0].mass_kg: missing: the stream draws each \
             aircraft's mass in its type's range ... for J2M",
        ),
        (
            stream_text(
                2,
                &format!(
                    "masses_kg = [60000.0, 61000.0]\ncodes = [\"A320\", \"J2M\"]{}",
                    j2m_type("mass_kg = [50000.0, 66000.0]")
                ),
            ),
            "mass_kg = [50000.0, 66000.0] => stream.types[0].mass_kg: `stream.masses_kg` lists \
             every aircraft's mass",
        ),
        (
            stream_text(
                2,
                &format!(
                    "{range}codes = [\"A320\", \"J2M\"]{}",
                    j2m_type("mass_kg = [66000.0, 50000.0]")
                ),
            ),
            "mass_kg = [66000.0, 50000.0] => stream.types[0].mass_kg: [66000, 50000]: expected \
             [min, max] with min <= max",
        ),
        (
            stream_text(
                2,
                &format!(
                    "{range}codes = [\"A320\", \"A320\"]\n\n[[stream.types]]\ncode = \"a320\"\n\
                     mass_kg = [1.0, 2.0]"
                ),
            ),
            "code = \"a320\" => stream.types[0].code: \"a320\" is the campaign's `aircraft.code`",
        ),
        (
            stream_text(
                2,
                &format!(
                    "{range}codes = [\"A320\", \"J2M\"]{}{}",
                    j2m_type("mass_kg = [50000.0, 66000.0]"),
                    j2m_type("mass_kg = [50000.0, 66000.0]").replace("\"J2M\"", "\"j2m\"")
                ),
            ),
            "code = \"j2m\" => stream.types[1].code: \"j2m\" is an earlier type",
        ),
        (
            stream_text(
                2,
                &format!("{range}codes = [\"A320\", \"J2M\"]\n\n[[stream.types]]\ncode = \"J2M\""),
            ),
            "code = \"J2M\" => stream.types[0].code: \"J2M\": the bundled open-a320 data set holds \
             only the A320",
        ),
        (
            stream_text(
                2,
                &format!(
                    "{range}codes = [\"A320\", \"J2M\"]{}",
                    j2m_type("plan = \"nowhere.toml\"")
                ),
            ),
            "plan = \"nowhere.toml\" => stream.types[0].plan: nowhere.toml does not exist",
        ),
        (
            stream_text(2, &format!("{range}codes = [\"A320\", \"J2M\"]{}", j2m_type("gate = 1"))),
            "gate = 1 => stream.types[0].gate: unknown field `gate`, expected one of `code`",
        ),
        (
            stream_text(
                2,
                &format!(
                    "{range}codes = [\"A320\", \"J2M\"]{}",
                    j2m_type("mass_kg = [50000.0, 66000.0]")
                ),
            )
            .replacen("[noise]", "[truth.aircraft]\ncode = \"A320\"\n\n[noise]", 1),
            "codes => stream.codes: a mixed stream's truth is each type's own data set",
        ),
    ];
    for (text, expected) in cases {
        check(&dir, &text, expected);
    }
}

#[test]
fn a_stream_without_learners_flies_every_learner_its_mode_allows() {
    let dir = scratch("config-stream-learners");
    let text = stream_text(2, "mass_kg = [55000.0, 77000.0]");
    let all = load_bytes(&dir, text.as_bytes()).1.expect("loads");
    let learners = all.stream.expect("a stream").learners;
    assert_eq!(learners, StreamLearner::ALL);
    // The transfer learner flies feedforward: a stream in reference mode leaves it out.
    let reference = text.replacen("[noise]", "[flight]\nmode = \"reference\"\n\n[noise]", 1);
    let config = load_bytes(&dir, reference.as_bytes()).1.expect("loads");
    let learners = config.stream.expect("a stream").learners;
    assert_eq!(learners, [StreamLearner::None, StreamLearner::Iteration]);
}

#[test]
fn a_bad_stream_is_reported_at_its_key() {
    let dir = scratch("config-stream-errors");
    let cases = [
        (
            stream_text(3, "mass_kg = [77000.0, 55000.0]"),
            "mass_kg => stream.mass_kg: [77000, 55000]: expected [min, max] with min <= max",
        ),
        (
            stream_text(3, "mass_kg = [0.0, 55000.0]"),
            "mass_kg => stream.mass_kg[0]: 0: expected a take-off mass in kg above 0",
        ),
        (
            stream_text(3, "masses_kg = [60000.0, 61000.0]"),
            "masses_kg => stream.masses_kg: 2 masses: expected one per flight (3, `flights`)",
        ),
        (
            stream_text(2, "masses_kg = [60000.0, -1.0]"),
            "masses_kg => stream.masses_kg[1]: -1: expected a take-off mass",
        ),
        (
            stream_text(2, "masses_kg = [60000.0, 61000.0]\nmass_kg = [1.0, 2.0]"),
            "[stream] => stream: expected exactly one of `mass_kg = [min, max]` ... found both",
        ),
        (
            stream_text(2, "thrust_factor_std = 0.01"),
            "[stream] => stream: expected exactly one of ... found neither",
        ),
        (
            stream_text(2, "mass_kg = [55000.0, 77000.0]\ndrag_factor_std = 0.5"),
            "drag_factor_std => stream.drag_factor_std: 0.5: expected a relative spread in [0, 0.1]",
        ),
        (
            stream_text(2, "mass_kg = [55000.0, 77000.0]\nload_sheet_error_kg = -5.0"),
            "load_sheet_error_kg => stream.load_sheet_error_kg: -5: expected a std",
        ),
        (
            stream_text(2, "mass_kg = [55000.0, 77000.0]\nlearners = [\"fleet\"]"),
            "learners => stream.learners: \"fleet\": expected \"none\", \"iteration\" or \"transfer\"",
        ),
        (
            stream_text(2, "mass_kg = [55000.0, 77000.0]\n\n[stream.transfer]\nwind_std_m_s = 0.0"),
            "wind_std_m_s => stream.transfer.wind_std_m_s: 0: expected a std above 0, m/s",
        ),
        (
            stream_text(
                2,
                "mass_kg = [55000.0, 77000.0]\n\n[stream.transfer]\ntemperature_drift_k = -1.0",
            ),
            "temperature_drift_k => stream.transfer.temperature_drift_k: -1: expected a std >= 0, K",
        ),
        (
            stream_text(2, "mass_kg = [55000.0, 77000.0]\n\n[stream.transfer]\ngain = 0.5"),
            "gain => stream.transfer.gain: unknown field `gain`, expected one of `wind_std_m_s`",
        ),
        (
            stream_text(2, "mass_kg = [55000.0, 77000.0]\nlearners = [\"transfer\"]").replacen(
                "[noise]",
                "[flight]\nmode = \"reference\"\n\n[noise]",
                1,
            ),
            "[stream] => stream.learners: \"transfer\" flies feedforward ... expected \
             `flight.mode = \"feedforward\"`",
        ),
        (
            stream_text(2, "mass_kg = [55000.0, 77000.0]\nlearners = [\"none\", \"none\"]"),
            "learners => stream.learners: \"none\" is listed twice",
        ),
        (
            stream_text(2, "mass_kg = [55000.0, 77000.0]\nlearners = []"),
            "learners => stream.learners: []: expected at least one of",
        ),
        (
            stream_text(2, "mass_kg = [55000.0, 77000.0]\nwind = 3"),
            "wind => stream.wind: unknown field `wind`, expected one of `mass_kg`, `masses_kg`",
        ),
        (
            stream_text(2, "mass_kg = [55000.0, 77000.0]").replacen(
                "linearization = \"reference\"",
                "linearization = \"estimated\"",
                1,
            ),
            "[stream] => stream: learning.linearization = \"estimated\" is not carried from one \
             aircraft of a stream to the next: expected \"reference\"",
        ),
        (
            stream_text(2, "mass_kg = [55000.0, 77000.0]").replacen(
                "[learning]\n",
                "[learning]\nthrust_effectiveness = \"identified\"\n",
                1,
            ),
            "[stream] => stream: learning.thrust_effectiveness = \"identified\" is not carried",
        ),
        (
            default_text().replacen(
                "[noise]",
                "[stream]\nmass_kg = [55000.0, 77000.0]\n\n[noise]",
                1,
            ),
            "[reference] => reference: a stream plans each aircraft's own climb: expected `plan`",
        ),
    ];
    for (text, expected) in cases {
        check(&dir, &text, expected);
    }
}
