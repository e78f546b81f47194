//! Bad campaign and planner files through the `ilc` binary: every error names the file, the
//! line and the key, the exit status is non-zero and nothing is written.

use std::path::Path;

use crate::common::{fixture_text, fixtures, ilc};
use crate::testing::{line_starting, scratch};

/// Runs `ilc <command> FILE --out DIR` on `text` written to `FILE` (named after `case`) and
/// checks the failure against `expected`, `AT => KEY: FRAGMENT ... FRAGMENT`: non-zero exit,
/// `FILE:<line>: KEY: ` on stderr with `line` that of the first line of `text` starting with
/// `AT` (or, for `#N`, line N), each fragment, nothing on stdout and no `DIR`.
fn check(dir: &Path, command: &str, case: &str, text: &str, expected: &str) {
    let (at, rest) = expected.split_once(" => ").expect("AT => KEY: ...");
    let (key, fragments) = rest.split_once(": ").unwrap_or((rest.trim_end_matches(':'), ""));
    let line = match at.strip_prefix('#') {
        Some(number) => number.parse().expect("a line number after #"),
        None => line_starting(text, at),
    };
    let file = dir.join(format!("{case}.toml"));
    std::fs::write(&file, text).expect("write the file");
    let out_dir = dir.join(format!("{case}-out"));
    let out =
        ilc(&[command, file.to_str().expect("utf-8"), "--out", out_dir.to_str().expect("utf-8")]);
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{case}: accepted\n{message}");
    let head = format!("{}:{line}: {key}: ", file.display());
    assert!(message.contains(&head), "{case}: {message:?} lacks {head:?}");
    for fragment in fragments.split(" ... ").filter(|f| !f.is_empty()) {
        assert!(message.contains(fragment), "{case}: {message:?} lacks {fragment:?}");
    }
    assert!(out.stdout.is_empty(), "{case}: printed {:?}", String::from_utf8_lossy(&out.stdout));
    assert!(!out_dir.exists(), "{case}: created {}", out_dir.display());
}

#[test]
fn a_bad_campaign_file_names_the_file_line_and_key_and_writes_nothing() {
    let dir = scratch("config-errors-campaign");
    let text = fixture_text("campaigns/default.toml");
    let edit = |from: &str, to: &str| {
        assert!(text.contains(from), "{from:?}");
        text.replacen(from, to, 1)
    };
    let procedure =
        format!("procedure = \"{}/procedures/LEMD-PINAR1U.toml\"", fixtures().display());
    let missing = dir.join("no/such/procedure.toml");
    let missing_message = format!("{} does not exist", missing.display());
    // One case a line: (case, replace this, by this, `AT => KEY: FRAGMENT ... FRAGMENT`).
    #[rustfmt::skip]
    let edits: &[(&str, &str, &str, &str)] = &[
        ("syntax", "seed = 2026", "seed = 2026 2027", "seed = => TOML syntax:"),
        ("unknown", "[learning]", "[learning]\nnorn = \"l2\"", "norn => learning.norn: unknown field `norn` ... `norm` ... `alpha` ... `kalman_measurement_std`"),
        ("type", "isa_dev_k = 5.0", "isa_dev_k = \"warm\"", "isa_dev_k => truth.isa_dev_k: invalid type: string \"warm\""),
        ("negative-std", "wind_scale_std = 0.05", "wind_scale_std = -0.05", "wind_scale_std => noise.wind_scale_std: -0.05: expected a finite number >= 0"),
        ("zero-flights", "flights = 10", "flights = 0", "flights = 0 => flights: expected at least 1"),
        ("zero-floor", "flights = 20", "flights = 0", "flights = 0 => noise_floor.flights: expected at least 1"),
        ("norm", "norm = \"l2\"", "norm = \"l7\"", "norm => learning.norm: \"l7\": expected \"l1\", \"l2\" or \"linf\""),
        ("local-start", "seed = 2026", "seed = 2026\nstart_time = 2026-01-15T07:00:00", "start_time => start_time: 2026-01-15T07:00:00: expected a date and time with its UTC offset, e.g. 2026-01-15T07:00:00Z"),
        ("date-start", "seed = 2026", "seed = 2026\nstart_time = 2026-01-15", "start_time => start_time: 2026-01-15: expected a date and time with its UTC offset"),
        ("text-start", "seed = 2026", "seed = 2026\nstart_time = \"2026-01-15T07:00:00Z\"", "start_time => start_time: invalid type: string \"2026-01-15T07:00:00Z\", expected a TOML datetime"),
        ("interval", "seed = 2026", "seed = 2026\ndeparture_interval_s = -60.0", "departure_interval_s => departure_interval_s: -60: expected a time between departures of at least 0 s"),
    ];
    for (case, from, to, expected) in edits {
        check(&dir, "campaign", case, &edit(from, to), expected);
    }
    let to = format!("procedure = {:?}", missing.display().to_string());
    let expected = format!("procedure => procedure: {missing_message}");
    check(&dir, "campaign", "procedure", &edit(&procedure, &to), &expected);
    let text = format!("{text}\n[flight]\non_failure = \"ignore\"\n");
    let expected = "on_failure => flight.on_failure: expected \"keep_input\" or \"abort\"";
    check(&dir, "campaign", "on-failure", &text, expected);
}

#[test]
fn a_missing_required_key_is_reported_at_its_table() {
    let dir = scratch("config-errors-missing");
    let campaign = fixture_text("campaigns/default.toml");
    let text = campaign.replacen("name = \"default\"\n", "", 1);
    check(&dir, "campaign", "name", &text, "#1 => name: missing field `name`");
    // The planner's configuration names the key in its table the same way.
    let plan = fixture_text("plans/a320-pinar1u.toml");
    let text = plan.replacen("mass_kg = 65000.0\n", "", 1);
    check(
        &dir,
        "plan",
        "plan-mass",
        &text,
        "[initial] => initial.mass_kg: missing field `mass_kg`",
    );
}
