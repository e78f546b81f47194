//! The sweep file's checks: every error names the sweep file, the line and the key, an error
//! of the campaign's own checks about a swept value included.

use super::*;
use crate::testing::{line_starting, scratch};

/// The default campaign fixture, which every sweep here varies.
fn default_campaign() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/campaigns/default.toml")
}

fn sweep_text(sweep: &str) -> String {
    format!("campaign = {:?}\nseeds = 2\n\n[sweep]\n{sweep}\n", default_campaign().display())
}

/// Loads the sweep and every point's campaign, as `ilc sweep` does before it flies.
fn load_all(dir: &Path, text: &str) -> Result<SweepFile> {
    let path = dir.join("sweep.toml");
    std::fs::write(&path, text).expect("write the sweep");
    let sweep = SweepFile::load(&path)?;
    let base = std::fs::read_to_string(&sweep.campaign).expect("the base campaign");
    for p in 0..sweep.points() {
        sweep.point(&base, p)?;
    }
    Ok(sweep)
}

#[test]
fn the_points_run_through_the_values_like_nested_loops_last_key_fastest() {
    let dir = scratch("sweep-file-points");
    let sweep = load_all(
        &dir,
        &sweep_text(
            "\"truth.thrust_factor\" = [0.95, 0.97, 1.0]\n\"learning.norm\" = [\"l2\", \"l1\"]",
        ),
    )
    .expect("a valid sweep");
    assert_eq!((sweep.points(), sweep.seeds, sweep.name.as_str()), (6, 2, "sweep"));
    assert_eq!(
        sweep.keys.iter().map(|k| k.key.as_str()).collect::<Vec<_>>(),
        ["truth.thrust_factor", "learning.norm"]
    );
    assert_eq!(sweep.indices(0), [0, 0]);
    assert_eq!(sweep.indices(1), [0, 1]);
    assert_eq!(sweep.indices(5), [2, 1]);
    assert_eq!(sweep.describe(3), "truth.thrust_factor = 0.97, learning.norm = \"l1\"");
    // Each point's campaign is the base with its values: the base's other keys kept.
    let base = std::fs::read_to_string(default_campaign()).expect("base");
    let config = sweep.point(&base, 3).expect("point 3");
    let original = CampaignConfig::load(&default_campaign()).expect("the base loads");
    assert_eq!(config.truth.thrust_factor, 0.97);
    assert_eq!(sweep.point(&base, 4).expect("point 4").truth.thrust_factor, 1.0);
    assert_eq!(config.learning.update.norm, ilc_update::Norm::L1);
    assert_eq!(config.truth.drag_factor, original.truth.drag_factor);
    assert_eq!(config.seed, original.seed);
    assert_eq!(config.flights, original.flights);
    // A key the base lacks is added, its table made when the base has none.
    let sweep = load_all(
        &dir,
        &sweep_text(
            "\"truth.spool_time_constant_s\" = [0.0, 2.0]\n\"drift.isa_dev_std_k\" = [0.5]",
        ),
    )
    .expect("keys the base lacks");
    let config = sweep.point(&base, 1).expect("point 1");
    assert_eq!(config.drift.isa_dev_std_k, 0.5);
    assert_eq!(config.truth_effects.spool_time_constant_s, 2.0);
}

#[test]
fn every_bad_sweep_is_reported_at_its_file_line_and_key() {
    let dir = scratch("sweep-file-errors");
    // (the [sweep] table's lines, the line's start where the error is, `KEY: FRAGMENT`).
    #[rustfmt::skip]
    let cases: &[(&str, &str, &str)] = &[
        // The campaign's own checks of a swept value, at the value's line.
        ("\"truth.thrust_factor\" = [1.0,\n  0.3]", "0.3]", "sweep.\"truth.thrust_factor\"[1]: 0.3: expected a factor in (0.5, 2)"),
        ("\"truth.thrust_factor\" = [\"high\"]", "\"truth", "sweep.\"truth.thrust_factor\"[0]: invalid type: string \"high\", expected f64"),
        ("\"learning.norm\" = [\"l2\", \"l3\"]", "\"learning", "sweep.\"learning.norm\"[1]: \"l3\": expected"),
        ("\"learning.state_scale\" = [[1.0, 0.01, -100.0, 10.0, 10.0]]", "\"learning", "sweep.\"learning.state_scale\"[0][2]: -100"),
        // A key the campaign file does not have: its own error, with the valid keys.
        ("\"truth.thrust_factr\" = [1.0]", "\"truth", "sweep.\"truth.thrust_factr\"[0]: unknown field `thrust_factr`, expected one of"),
        ("\"trut.thrust_factor\" = [1.0]", "\"trut", "sweep.\"trut.thrust_factor\"[0]: unknown field `trut`"),
        // Keys a sweep may not vary.
        ("name = [\"a\", \"b\"]", "name", "sweep.\"name\": not a key a sweep can vary: `name`"),
        ("seed = [1, 2]", "seed = [", "sweep.\"seed\": not a key a sweep can vary: `seed`: every point flies the same seeds"),
        ("flights = [3, 4]", "flights", "sweep.\"flights\": not a key a sweep can vary"),
        ("procedure = [\"x.toml\"]", "procedure", "sweep.\"procedure\": not a key a sweep can vary: `procedure`: a path"),
        ("\"reference.file\" = [\"x.json\"]", "\"reference", "sweep.\"reference.file\": not a key a sweep can vary: `reference`: a path"),
        ("\"aircraft.bada_dir\" = [\"x\"]", "\"aircraft", "sweep.\"aircraft.bada_dir\": not a key a sweep can vary: a path"),
        ("\"stream.mass_kg\" = [1.0]", "\"stream", "sweep.\"stream.mass_kg\": not a key a sweep can vary: `stream`: a [stream] table"),
        ("\"learning.weather.file\" = [\"x.grib2\"]", "\"learning", "sweep.\"learning.weather.file\": not a key a sweep can vary: `learning.weather`: the points share the base campaign's reference"),
        ("\"learning.weathers\" = [1.0]", "\"learning", "sweep.\"learning.weathers\"[0]: unknown field `weathers`"),
        ("\"truth.\" = [1.0]", "\"truth.\"", "sweep.\"truth.\": not a key a sweep can vary: an empty part"),
        // Values a numeric or enumerated key cannot hold, and lists that are no lists of values.
        ("\"truth.wind_scale\" = [0.0, 2.0]", "\"truth", "sweep.\"truth.wind_scale\"[0]: 0: there is no truth.wind or truth.weather to scale"),
        ("\"truth.thrust_factor\" = []", "\"truth", "sweep.\"truth.thrust_factor\": an empty list: expected at least one value"),
        ("\"truth.thrust_factor\" = [1.0, 0.97, 1.0]", "\"truth", "sweep.\"truth.thrust_factor\"[2]: 1.0: the same value as sweep.\"truth.thrust_factor\"[0]"),
        ("\"truth.isa_dev_k\" = [1, 1.0]", "\"truth", "sweep.\"truth.isa_dev_k\"[1]: 1.0: the same value as sweep.\"truth.isa_dev_k\"[0]"),
        ("\"hard_limits.off\" = [[\"stall\"], [1.0, \"x\"]]", "\"hard", "sweep.\"hard_limits.off\"[1]: [1.0, \"x\"]: expected"),
        ("\"truth.wind\" = [[{ alt_m = 0.0, speed_kt = 10.0, from_deg = 270.0 }]]", "\"truth", "sweep.\"truth.wind\"[0]: [{ alt_m = 0.0, from_deg = 270.0, speed_kt = 10.0 }]: expected a number, a name, a boolean, or an array of numbers or of names"),
        ("\"truth\" = [1.0]", "\"truth\"", "sweep.\"truth\"[0]: `truth` is a table of the base campaign; sweep its keys instead"),
        ("\"truth.thrust_factor.x\" = [1.0]", "\"truth", "sweep.\"truth.thrust_factor.x\"[0]: `truth.thrust_factor` is 0.97 in the base campaign, not a table"),
        ("\"truth.thrust_factor\" = 0.97", "\"truth", "sweep.truth.thrust_factor: invalid type: floating point `0.97`, expected a sequence"),
        ("", "[sweep]", "sweep: an empty table: expected at least one key"),
    ];
    for (sweep, at, expected) in cases {
        let text = sweep_text(sweep);
        let message = format!("{:#}", load_all(&dir, &text).map(|_| ()).expect_err(sweep));
        let (key, fragment) = expected.split_once(": ").expect("KEY: FRAGMENT");
        let line = line_starting(&text, at);
        let prefix = format!("{}:{line}: {key}: ", dir.join("sweep.toml").display());
        assert!(message.starts_with(&prefix), "{sweep}\n  expected {prefix}...\n  got {message}");
        assert!(
            message.contains(fragment),
            "{sweep}\n  expected ...{fragment}...\n  got {message}"
        );
    }
    // The sweep file's own keys.
    let file = dir.join("sweep.toml").display().to_string();
    for (text, expected) in [
        (
            "campaign = \"nowhere.toml\"\nseeds = 2\n[sweep]\n\"truth.thrust_factor\" = [1.0]\n"
                .to_string(),
            format!("{file}:1: campaign: "),
        ),
        (
            sweep_text("\"truth.thrust_factor\" = [1.0]").replace("seeds = 2", "seeds = 0"),
            format!("{file}:2: seeds: 0: expected at least 1"),
        ),
        (
            sweep_text("\"truth.thrust_factor\" = [1.0]")
                .replace("seeds = 2", "seeds = 2\nseedz = 3"),
            format!("{file}:3: seedz: unknown field `seedz`"),
        ),
        (
            sweep_text("\"truth.thrust_factor\" = [1.0]")
                .replace("seeds = 2", "seeds = 2\nname = \"a/b\""),
            format!("{file}:3: name: \"a/b\": expected a sweep name"),
        ),
        (
            sweep_text("\"truth.thrust_factor\" = [1.0]").replace("seeds = 2\n", ""),
            format!("{file}:1: seeds: missing field `seeds`"),
        ),
    ] {
        let message = format!("{:#}", load_all(&dir, &text).map(|_| ()).expect_err(&text));
        assert!(message.starts_with(&expected), "expected {expected}...\n  got {message}");
    }
}

#[test]
fn a_point_that_breaks_an_unswept_key_names_the_point_and_the_key() {
    let dir = scratch("sweep-file-cross");
    // `learning.thrust_effectiveness = "identified"` is feedforward only: the point in
    // reference mode breaks a key the sweep does not vary.
    let base = std::fs::read_to_string(default_campaign())
        .expect("base")
        .replace(
            "\"../",
            &format!(
                "\"{}/",
                default_campaign().parent().and_then(Path::parent).expect("fixtures").display()
            ),
        )
        .replace("[learning]\n", "[learning]\nthrust_effectiveness = \"identified\"\n");
    assert!(base.contains("thrust_effectiveness"), "the default campaign has no [learning] table");
    std::fs::write(dir.join("base.toml"), base).expect("write");
    let text = "campaign = \"base.toml\"\nseeds = 1\n\n[sweep]\n\"flight.mode\" = [\"feedforward\", \"reference\"]\n";
    let message = format!("{:#}", load_all(&dir, text).map(|_| ()).expect_err("a broken point"));
    let prefix = format!(
        "{}:4: sweep: point 1 (flight.mode = \"reference\") makes the base campaign ",
        dir.join("sweep.toml").display()
    );
    assert!(message.starts_with(&prefix), "expected {prefix}...\n  got {message}");
    assert!(message.contains("learning.thrust_effectiveness"), "{message}");
}
