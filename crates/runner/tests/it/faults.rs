//! Numerical faults are reported, not hidden: a flight that leaves the envelope is stopped
//! and marked failed, and the campaign applies its `flight.on_failure` policy.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::default_campaign;
use crate::testing::scratch;

/// The default campaign with an aircraft far too weak for its plan: 60 % of the thrust and
/// 150 % of the drag. Flown open loop, it sinks into the ground before the end.
fn failing_campaign(dir: &Path, policy: &str) -> PathBuf {
    let text = default_campaign(3, 2)
        .replace("thrust_factor = 0.97", "thrust_factor = 0.6")
        .replace("drag_factor = 1.03", "drag_factor = 1.5")
        + &format!("\n[flight]\non_failure = \"{policy}\"\n");
    let path = dir.join("campaign.toml");
    std::fs::write(&path, text).expect("write the campaign");
    path
}

fn campaign(config: &Path, out_dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ilc"))
        .args(["campaign", config.to_str().expect("utf-8"), "--out"])
        .arg(out_dir)
        .arg("--quiet")
        .output()
        .expect("runs")
}

#[test]
fn a_flight_that_leaves_the_envelope_is_failed_and_the_last_good_input_flies_next() {
    let dir = scratch("faults-keep");
    let config = failing_campaign(&dir, "keep_input");
    let out_dir = dir.join("out");
    let out = campaign(&config, &out_dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out_dir.join("summary.json")).expect("summary"),
    )
    .expect("JSON");
    let flights = summary["flights"].as_array().expect("flights");
    assert_eq!(flights.len(), 3);
    for (i, f) in flights.iter().enumerate() {
        assert_eq!(f["failed"], true, "{f}");
        let stopped = f["stopped"].as_str().expect("a reason");
        assert!(stopped.contains("left the envelope"), "{stopped}");
        assert!(f["weighted_error"].is_null(), "no e_w of an incomplete flight");
        // No update at the gate of an aircraft after a failed flight.
        let status = match i {
            0 => "none: the first flight flies the plan".to_string(),
            _ => format!("skipped: flight {i} failed"),
        };
        assert_eq!(f["update_status"], status.as_str());
    }
    // No flight completed, so every flight flew the nominal input: each trajectory's commanded
    // thrust is the planned one wherever the engine did not clip it.
    for j in 1..=3 {
        let csv = std::fs::read_to_string(out_dir.join(format!("trajectories/flight_{j}.csv")))
            .expect("trajectory");
        let header: Vec<&str> = csv.lines().next().expect("header").split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).expect("column");
        let (cl, planned) = (col("cl"), col("reference_cl"));
        let rows: Vec<Vec<f64>> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|c| c.parse().expect("number")).collect())
            .collect();
        let flown = rows.iter().filter(|r| r[cl].is_finite()).count();
        assert!(flown > 100, "flight {j} flew {flown} samples");
        assert!(
            rows.iter().filter(|r| r[cl].is_finite()).all(|r| r[cl] == r[planned]),
            "flight {j}"
        );
    }
}

#[test]
fn with_on_failure_abort_a_failed_flight_stops_the_campaign_with_its_index() {
    let dir = scratch("faults-abort");
    let config = failing_campaign(&dir, "abort");
    let out_dir = dir.join("out");
    let out = campaign(&config, &out_dir);
    assert!(!out.status.success());
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains("flight 1 failed") && message.contains("left the envelope"),
        "{message}"
    );
    assert!(!out_dir.join("summary.json").exists());
}
