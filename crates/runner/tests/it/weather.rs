//! `[truth.weather]` and `[learning.weather]` through the `ilc` binary: a weather table that
//! holds the westerly scenario's profile flies that scenario's flights; the report counts the
//! samples below the lowest level; a forecast that is the truth's weather leaves the
//! reference no defect on the true aircraft; the errors name the files and what is missing.

use crate::common::{fixture_text, run_campaign, stderr, write};
use crate::testing::scratch;
use std::fmt::Write as _;
use std::path::Path;

/// A table in openap-top's convention on a grid of 40-42 N and 4 W to 0 at 0.5 deg, at the
/// `levels` (pressure altitude m, speed kt, from deg) and the `times` (s), the same wind at
/// every position and time but for a factor per time.
fn table(levels: &[(f64, f64, f64)], times: &[(f64, f64)]) -> String {
    table_with_t(levels, times, None)
}

/// [`table`] with a temperature column `t` of ISA plus `isa_dev_k` (K) at every node, if
/// given (ISA's troposphere, 288.15 K less 6.5 K/km, computed here: levels up to 11 km).
pub fn table_with_t(
    levels: &[(f64, f64, f64)],
    times: &[(f64, f64)],
    isa_dev_k: Option<f64>,
) -> String {
    let mut text = String::from(if isa_dev_k.is_some() {
        "ts,latitude,longitude,h,u,v,t\n"
    } else {
        "ts,latitude,longitude,h,u,v\n"
    });
    for &(ts, factor) in times {
        for &(h, speed_kt, from_deg) in levels {
            let speed = speed_kt * 1852.0 / 3600.0 * factor;
            let from = f64::to_radians(from_deg);
            // The wind blows towards from + 180 deg.
            let (u, v) = (-speed * from.sin(), -speed * from.cos());
            for i in 0..5 {
                for j in 0..9 {
                    let (lat, lon) = (40.0 + 0.5 * f64::from(i), -4.0 + 0.5 * f64::from(j));
                    let t = isa_dev_k
                        .map(|d| format!(",{}", 288.15 - 0.0065 * h + d))
                        .unwrap_or_default();
                    let _ = writeln!(text, "{ts},{lat},{lon},{h},{u},{v}{t}");
                }
            }
        }
    }
    text
}

/// The westerly scenario's rows.
const WESTERLY: [(f64, f64, f64); 2] = [(609.0, 8.0, 280.0), (10000.0, 80.0, 290.0)];

/// The westerly scenario with `flights` flights and one noise-floor flight, its wind
/// replaced by `[truth.weather]` at `file` when given.
fn westerly(flights: usize, weather: Option<&Path>) -> String {
    let text = fixture_text("campaigns/westerly.toml")
        .replacen("flights = 10", &format!("flights = {flights}"), 1)
        .replacen("flights = 20", "flights = 1", 1);
    let Some(file) = weather else { return text };
    let start = text.find("wind = [").expect("the wind rows");
    let end = start + text[start..].find("]\n").expect("their end") + 2;
    let table = format!("[truth.weather]\nfile = {:?}\n", file.display().to_string());
    let text = format!("{}{}", &text[..start], &text[end..]);
    // The weather table after the [truth] table's keys, before [noise].
    text.replacen("[noise]", &format!("{table}\n[noise]"), 1)
}

/// The flights' e_w of a campaign's summary.
fn errors(out: &Path) -> (Vec<f64>, serde_json::Value) {
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("summary.json")).expect("summary.json"),
    )
    .expect("JSON");
    let e_w = summary["flights"]
        .as_array()
        .expect("flights")
        .iter()
        .map(|f| f["weighted_error"].as_f64().expect("e_w"))
        .collect();
    (e_w, summary)
}

/// Runs the campaigns `profile` and `weather` in `dir` and checks that their flights' e_w
/// agree to 1e-9 relative; returns the weather campaign's summary.
fn same_flights(dir: &Path, profile: String, weather: String) -> serde_json::Value {
    let mut runs = Vec::new();
    for (name, text) in [("profile", profile), ("weather", weather)] {
        let (config, out) = (dir.join(format!("{name}.toml")), dir.join(format!("out-{name}")));
        write(&config, &text);
        let output = run_campaign(&config, &out, &["--quiet", "--no-timings"]);
        assert!(output.status.success(), "{}", stderr(&output));
        runs.push(errors(&out));
    }
    let ((a, _), (b, summary)) = (&runs[0], &runs[1]);
    for (a, b) in a.iter().zip(b) {
        assert!((a - b).abs() <= 1e-9 * a.abs(), "{a} against {b}");
    }
    summary.clone()
}

#[test]
fn a_weather_table_of_the_westerly_profile_flies_the_westerly_scenario() {
    let dir = scratch("weather-westerly");
    let csv = dir.join("westerly.csv");
    write(&csv, &table(&WESTERLY, &[(0.0, 1.0)]));
    // The same wind, interpolated by the along-track field instead of the profile: the
    // flights agree to rounding (measured: bit for bit on flight 1, 9e-15 relative on flight
    // 2).
    let summary = same_flights(&dir, westerly(2, None), westerly(2, Some(&csv)));
    // The report: one time, the two levels, and no sample below 609 m or above 10 km.
    let report = &summary["weather"];
    assert_eq!(report["levels_m"], serde_json::json!([609.0, 10000.0]));
    assert_eq!(report["times"], serde_json::json!(["2000-01-01T00:00:00Z"]));
    for flight in report["flights"].as_array().expect("flights") {
        assert_eq!(flight["samples_below_lowest_level"], 0);
        assert_eq!(flight["samples_beyond_grid"], 0);
    }
}

#[test]
fn the_report_counts_the_samples_below_the_lowest_level() {
    let dir = scratch("weather-levels");
    let csv = dir.join("high.csv");
    // Levels from 2 km: the climb starts at 1 km.
    write(&csv, &table(&[(2000.0, 20.0, 280.0), (10000.0, 80.0, 290.0)], &[(0.0, 1.0)]));
    let config = dir.join("campaign.toml");
    write(&config, &westerly(1, Some(&csv)));
    let out = dir.join("out");
    let output = run_campaign(&config, &out, &["--quiet", "--no-timings"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let (_, summary) = errors(&out);
    let flight = &summary["weather"]["flights"][0];
    // The samples below 2 km, counted by the test from the trajectory.
    let text = std::fs::read_to_string(out.join("trajectories/flight_1.csv")).expect("flight 1");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let h = header.iter().position(|c| *c == "true_h_m").expect("true_h_m");
    let below = lines
        .filter(|l| l.split(',').nth(h).expect("h").parse::<f64>().expect("h") < 2000.0)
        .count();
    assert!(below > 10, "{below}");
    assert_eq!(flight["samples_below_lowest_level"], below);
}

/// A check of campaign texts that must be refused: each call writes its text to `dir` as
/// the next case, runs it, and asserts that it fails with a message containing `expected`
/// and writes no output.
fn refusals(dir: &Path) -> impl FnMut(String, &str) + '_ {
    let mut case = 0;
    move |text: String, expected: &str| {
        case += 1;
        let config = dir.join(format!("case-{case}.toml"));
        write(&config, &text);
        let out = dir.join(format!("out-{case}"));
        let output = run_campaign(&config, &out, &["--quiet"]);
        let message = stderr(&output);
        assert!(!output.status.success(), "case {case} ran");
        assert!(message.contains(expected), "case {case}: {message:?} lacks {expected:?}");
        assert!(!out.exists(), "case {case} wrote {}", out.display());
    }
}

#[test]
fn weather_errors_name_the_file_and_what_is_missing() {
    let dir = scratch("weather-errors");
    let mut fails = refusals(&dir);
    let csv = dir.join("two-hours.csv");
    // 00:00 and 01:00: three flights two minutes apart end within; an hour apart they do not.
    write(&csv, &table(&WESTERLY, &[(0.0, 1.0), (3600.0, 1.2)]));
    fails(
        westerly(3, Some(&csv)).replacen(
            "seed = 2026",
            "seed = 2026\ndeparture_interval_s = 3600.0",
            1,
        ),
        &format!(
            "{}: its times run from 2000-01-01T00:00:00Z to 2000-01-01T01:00:00Z, the flights \
             from 2000-01-01T00:00:00Z to 2000-01-01T02:",
            csv.display()
        ),
    );
    let wind = "[truth]\nwind = [{ alt_m = 0.0, speed_kt = 5.0, from_deg = 90.0 }]";
    fails(
        westerly(1, Some(&csv)).replacen("[truth]", wind, 1),
        "truth.weather.file: a truth.wind profile is given too",
    );
    fails(
        westerly(1, Some(&csv)).replacen("procedure = ", "# procedure = ", 1),
        "truth.weather.file: the weather is met along the route's positions: expected a \
         `procedure`",
    );
    let other = dir.join("weather.txt");
    fails(westerly(1, Some(&other)), "weather.txt does not exist");
    write(&other, "");
    fails(
        westerly(1, Some(&other)),
        "weather.txt: expected a file ending in .grib2, .grb2, .grib or .grb (GRIB2) or .csv",
    );
    // The table's own errors name its line.
    let bad = dir.join("bad.csv");
    write(&bad, &table(&WESTERLY, &[(0.0, 1.0)]).replacen("0,40,-4,609,", "0,40,-4,abc,", 1));
    fails(westerly(1, Some(&bad)), &format!("{}:2: column h: expected a number", bad.display()));
}

#[test]
fn a_weather_tables_temperature_is_the_truths() {
    // The westerly table with the air 5 K warmer than ISA at every node flies the westerly
    // scenario with truth.isa_dev_k = 5, and its trajectories hold the deviation.
    let dir = scratch("weather-temperature");
    let csv = dir.join("warm.csv");
    write(&csv, &table_with_t(&WESTERLY, &[(0.0, 1.0)], Some(5.0)));
    let warm = westerly(2, None).replacen("[truth]", "[truth]\nisa_dev_k = 5.0", 1);
    let summary = same_flights(&dir, warm, westerly(2, Some(&csv)));
    let range = &summary["weather"]["isa_dev_k_range_along_route"];
    for bound in range.as_array().expect("a range") {
        assert!((bound.as_f64().expect("K") - 5.0).abs() < 1e-9, "{range}");
    }
    // The trajectory's deviation: the table's 5 K plus the flight's own draw of
    // noise.isa_dev_std_k, the same at every sample.
    let text = std::fs::read_to_string(dir.join("out-weather/trajectories/flight_1.csv"))
        .expect("flight 1");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let column = header.iter().position(|c| *c == "true_isa_dev_k").expect("true_isa_dev_k");
    let deviations: Vec<f64> =
        lines.map(|l| l.split(',').nth(column).expect("dT").parse().expect("dT")).collect();
    assert!(
        deviations.iter().all(|d| (d - deviations[0]).abs() < 1e-9 && (d - 5.0).abs() < 3.0),
        "{deviations:?}"
    );
}

/// A noise-free campaign of `flights` flights in which the nominal aircraft flies the Madrid
/// morning (`[truth.weather]`), its reference planned from `a320-pinar1u-margin.toml`, with
/// `forecast` as the learner's `[learning.weather]` if given.
fn madrid(flights: usize, forecast: Option<&str>) -> String {
    let fixtures = crate::common::fixtures();
    let at = |path: &str| format!("{:?}", fixtures.join(path).display().to_string());
    let mut text = format!(
        "name = \"madrid\"\nseed = 7\nflights = {flights}\nstart_time = 2026-01-15T07:00:00Z\n\
         departure_interval_s = 600.0\nprocedure = {}\n[reference]\nplan = {}\n\
         [aircraft]\ncode = \"A320\"\n[truth.weather]\nfile = {}\n[noise_floor]\nflights = 1\n",
        at("procedures/LEMD-PINAR1U.toml"),
        at("plans/a320-pinar1u-margin.toml"),
        at("weather/LEMD-2026-01-15.grib2"),
    );
    if let Some(file) = forecast {
        let _ = write!(text, "[learning.weather]\nfile = {}\n", at(file));
    }
    text
}

#[test]
fn a_forecast_that_is_the_truths_weather_leaves_the_reference_no_defect() {
    let dir = scratch("forecast-truth");
    let run = |name: &str, text: String| {
        let (config, out) = (dir.join(format!("{name}.toml")), dir.join(name));
        write(&config, &text);
        let output = run_campaign(&config, &out, &["--quiet", "--no-timings"]);
        assert!(output.status.success(), "{}", stderr(&output));
        errors(&out)
    };
    // The reference planned in the truth's own wind and temperature, flown by the nominal
    // aircraft without noise, is flown as planned: flight 1 is the reference to rounding,
    // as is the noise floor's aircraft (the learner's model, in the forecast).
    let (perfect, summary) = run("perfect", madrid(2, Some("weather/LEMD-2026-01-15.grib2")));
    assert!(perfect[0] < 1e-9, "flight 1's e_w {}", perfect[0]);
    assert!(summary["noise_floor"].as_f64().expect("floor") < 1e-9, "{}", summary["noise_floor"]);
    // Ten minutes later the morning has changed: flight 2 is off the reference (e_w 10.7
    // measured), the forecast's time axis read from flight 1's gate.
    assert!(perfect[1] > 1.0, "flight 2's e_w {}", perfect[1]);
    // Planned in calm ISA, the same reference is far off the same aircraft.
    let (calm, _) = run("calm", madrid(1, None));
    assert!(calm[0] > 100.0, "flight 1's e_w {}", calm[0]);
    // The forecast of the morning, with its errors: its report, and flight 1 between the
    // two.
    let (forecast, summary) =
        run("forecast", madrid(1, Some("weather/LEMD-2026-01-15-forecast.grib2")));
    // Measured: e_w 0 (bit for bit the reference), 93 and 1480.
    assert!(forecast[0] > 10.0 && forecast[0] < 0.1 * calm[0], "{forecast:?} {calm:?}");
    let report = &summary["forecast"];
    assert_eq!(report["source"], "LEMD-2026-01-15-forecast.grib2");
    let times: Vec<&str> = report["times"]
        .as_array()
        .expect("times")
        .iter()
        .map(|t| t.as_str().expect("UTC"))
        .collect();
    assert_eq!(
        times,
        [
            "2026-01-15T06:00:00Z",
            "2026-01-15T07:00:00Z",
            "2026-01-15T08:00:00Z",
            "2026-01-15T09:00:00Z"
        ]
    );
    for key in ["samples_below_lowest_level", "samples_above_highest_level", "samples_beyond_grid"]
    {
        assert_eq!(report["reference"][key], 0, "{key}");
    }
}

#[test]
fn forecast_errors_name_the_key_and_what_is_expected() {
    let dir = scratch("forecast-errors");
    let mut fails = refusals(&dir);
    let forecast = madrid(1, Some("weather/LEMD-2026-01-15-forecast.grib2"));
    let margin = crate::common::fixtures().join("references/a320-pinar1u-margin.json");
    let plan_line = forecast.lines().find(|l| l.starts_with("plan = ")).expect("plan");
    fails(
        forecast.replacen(plan_line, &format!("file = {:?}", margin.display().to_string()), 1),
        "learning.weather.file: the reference is planned in the forecast, and reference.file",
    );
    fails(
        forecast.replacen("[truth.weather]", "[truth]\ncourse_deg = 300.0\n[truth.weather]", 1),
        "truth.course_deg: the forecast is met along the route's positions and resolved on its \
         legs, and so is the true wind: expected no truth.course_deg with [learning.weather]",
    );
    let procedure_line =
        forecast.lines().find(|l| l.starts_with("procedure = ")).expect("procedure");
    fails(
        forecast
            .replacen(procedure_line, "", 1)
            .replacen("[truth.weather]\nfile", "[truth.weather]\n# file", 1)
            .replacen("[truth.weather]", "", 1),
        "learning.weather.file: the forecast is met along the route's positions: expected a \
         `procedure`",
    );
    fails(
        forecast.replace("LEMD-2026-01-15-forecast.grib2", "nowhere.grib2"),
        "nowhere.grib2 does not exist",
    );
    // A plan on another route than the campaign's, along which the forecast is sampled: its
    // departure end 0.02 deg further north.
    let procedure = crate::common::fixture_text("procedures/LEMD-PINAR1U.toml");
    let moved = dir.join("moved-procedure.toml");
    write(&moved, &procedure.replacen("lat = 40.47000", "lat = 40.49000", 1));
    let plan = crate::common::fixture_text("plans/a320-pinar1u-margin.toml");
    let plan_file = dir.join("moved-plan.toml");
    let procedure_key = plan.lines().find(|l| l.starts_with("procedure = ")).expect("procedure");
    write(
        &plan_file,
        &plan.replacen(procedure_key, &format!("procedure = {:?}", moved.display().to_string()), 1),
    );
    fails(
        forecast.replacen(plan_line, &format!("plan = {:?}", plan_file.display().to_string()), 1),
        "moved-plan.toml: its waypoint MD050 at ",
    );
}
