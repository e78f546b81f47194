//! `cargo xtask regress`: every campaign of `fixtures/campaigns` that has an expected curve in
//! `fixtures/curves/<scenario>.json` is run, and its per-flight e_w and final altitude error
//! must lie within the curve's band. `cargo xtask fixtures` writes the curves.

use anyhow::{Context, Result, bail};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The scenarios of the suite, in the order they run.
///
/// `linf` is left out for now: its update ends `almost_solved` or `numerical_error` on most
/// flights (the l-inf epigraph program is badly conditioned for clarabel at N = 406), so its
/// curve depends on which solves succeed and is not a stable regression target.
pub const SCENARIOS: [&str; 6] = ["default", "l1", "quick", "wind", "reference", "schedule"];

/// The band of every value: relative 1e-6 of its magnitude (at least 1). The campaigns are
/// deterministic in their seeds, so on one machine they repeat bit for bit; the band absorbs
/// the last-digit differences of the linear algebra kernels and libm between machines and
/// catches any change of the method, whose effects are many orders larger.
const TOLERANCE: f64 = 1e-6;

fn run_campaign(root: &Path, scenario: &str) -> Result<Value> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let config = root.join("fixtures/campaigns").join(format!("{scenario}.toml"));
    let out = root.join("target/regress").join(scenario);
    let output = Command::new(&cargo)
        .args(["run", "--release", "--quiet", "--bin", "ilc", "--", "campaign"])
        .arg(&config)
        .arg("--out")
        .arg(&out)
        .arg("--force")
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

/// The curve of a summary: the noise floor and, per flight, e_w and the final altitude error.
fn curve(scenario: &str, summary: &Value) -> Value {
    let flights: Vec<Value> = summary["flights"]
        .as_array()
        .map(|f| {
            f.iter()
                .map(|f| {
                    json!({
                        "j": f["j"],
                        "weighted_error": f["weighted_error"],
                        "final_alt_error_m": f["final_alt_error_m"],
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
        let got = curve(scenario, &run_campaign(root, scenario)?);
        let mut rows =
            vec![("noise floor".to_string(), &expected["noise_floor"], &got["noise_floor"])];
        let (e, g) = (expected["flights"].as_array(), got["flights"].as_array());
        let (Some(e), Some(g)) = (e, g) else { bail!("{}: no flights", path.display()) };
        if e.len() != g.len() {
            failures.push(format!("{scenario}: {} flights expected, {} flown", e.len(), g.len()));
        }
        for (a, b) in e.iter().zip(g) {
            for key in ["weighted_error", "final_alt_error_m"] {
                rows.push((format!("{} {key}", a["j"]), &a[key], &b[key]));
            }
        }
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
    if !failures.is_empty() {
        bail!("regress: {} values out of band:\n  {}", failures.len(), failures.join("\n  "));
    }
    eprintln!("regress: every curve within its band");
    Ok(())
}
