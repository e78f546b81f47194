//! Bad campaign and planner files through the `ilc` binary: every error names the file, the
//! line and the key, the exit status is non-zero and nothing is written.

use std::path::Path;

mod common;
use common::{fixture_text, fixtures, ilc, scratch};

/// The 1-based number of the first line of `text` starting with `prefix`.
fn line_starting(text: &str, prefix: &str) -> usize {
    text.lines()
        .position(|l| l.starts_with(prefix))
        .map(|i| i + 1)
        .unwrap_or_else(|| panic!("no line starting with {prefix:?}"))
}

/// Runs `ilc <command> FILE --out DIR` on `text` written to `FILE` and checks the failure:
/// non-zero exit, `FILE:<line>: <key>: ` on stderr, each fragment, and no `DIR`.
fn assert_rejected(
    dir: &Path,
    command: &str,
    case: &str,
    text: &str,
    line: usize,
    key: &str,
    fragments: &[&str],
) {
    let file = dir.join(format!("{case}.toml"));
    std::fs::write(&file, text).expect("write the file");
    let out_dir = dir.join(format!("{case}-out"));
    let out =
        ilc(&[command, file.to_str().expect("utf-8"), "--out", out_dir.to_str().expect("utf-8")]);
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{case}: accepted\n{message}");
    let head = format!("{}:{line}: {key}: ", file.display());
    assert!(message.contains(&head), "{case}: {message:?} lacks {head:?}");
    for fragment in fragments {
        assert!(message.contains(fragment), "{case}: {message:?} lacks {fragment:?}");
    }
    assert!(out.stdout.is_empty(), "{case}: printed {:?}", String::from_utf8_lossy(&out.stdout));
    assert!(!out_dir.exists(), "{case}: created {}", out_dir.display());
}

#[test]
fn a_bad_campaign_file_names_the_file_line_and_key_and_writes_nothing() {
    let dir = scratch("campaign");
    let text = fixture_text("campaigns/default.toml");
    let edit = |from: &str, to: &str| {
        assert!(text.contains(from), "{from:?}");
        text.replacen(from, to, 1)
    };
    let procedure =
        format!("procedure = \"{}/procedures/LEMD-PINAR1U.toml\"", fixtures().display());
    let missing = dir.join("no/such/procedure.toml");
    let missing_message = format!("{} does not exist", missing.display());
    let cases = [
        ("syntax", edit("seed = 2026", "seed = 2026 2027"), "seed =", "TOML syntax", vec![]),
        (
            "unknown",
            edit("[learning]", "[learning]\nnorn = \"l2\""),
            "norn",
            "learning.norn",
            vec!["unknown field `norn`", "`norm`", "`alpha`", "`kalman_measurement_std`"],
        ),
        (
            "type",
            edit("isa_dev_k = 5.0", "isa_dev_k = \"warm\""),
            "isa_dev_k",
            "truth.isa_dev_k",
            vec!["invalid type: string \"warm\""],
        ),
        (
            "negative-std",
            edit("wind_scale_std = 0.05", "wind_scale_std = -0.05"),
            "wind_scale_std",
            "noise.wind_scale_std",
            vec!["-0.05: expected a finite number >= 0"],
        ),
        (
            "zero-flights",
            edit("flights = 10", "flights = 0"),
            "flights = 0",
            "flights",
            vec!["expected at least 1"],
        ),
        (
            "zero-floor",
            edit("flights = 20", "flights = 0"),
            "flights = 0",
            "noise_floor.flights",
            vec!["expected at least 1"],
        ),
        (
            "norm",
            edit("norm = \"l2\"", "norm = \"l7\""),
            "norm",
            "learning.norm",
            vec!["\"l7\": expected \"l1\", \"l2\" or \"linf\""],
        ),
        (
            "procedure",
            edit(&procedure, &format!("procedure = {:?}", missing.display().to_string())),
            "procedure",
            "procedure",
            vec![missing_message.as_str()],
        ),
        (
            "on-failure",
            format!("{text}\n[flight]\non_failure = \"ignore\"\n"),
            "on_failure",
            "flight.on_failure",
            vec!["expected \"keep_input\" or \"abort\""],
        ),
    ];
    for (case, text, at, key, fragments) in &cases {
        assert_rejected(&dir, "campaign", case, text, line_starting(text, at), key, fragments);
    }
}

#[test]
fn a_missing_required_key_is_reported_at_its_table() {
    let dir = scratch("missing");
    let campaign = fixture_text("campaigns/default.toml");
    let text = campaign.replacen("name = \"default\"\n", "", 1);
    assert_rejected(&dir, "campaign", "name", &text, 1, "name", &["missing field `name`"]);
    // The planner's configuration names the key in its table the same way.
    let plan = fixture_text("plans/a320-pinar1u.toml");
    let text = plan.replacen("mass_kg = 65000.0\n", "", 1);
    let table = line_starting(&text, "[initial]");
    assert_rejected(
        &dir,
        "plan",
        "plan-mass",
        &text,
        table,
        "initial.mass_kg",
        &["missing field `mass_kg`"],
    );
}
