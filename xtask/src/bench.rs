//! `cargo xtask bench update`: the criterion benchmark of one learning update, reported as
//! one JSON object per sample count.

use anyhow::{Context, Result, bail};
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const GROUP: &str = "update_l2";

/// One line of the report, its keys in this order.
#[derive(serde::Serialize)]
struct UpdateLine {
    bench: &'static str,
    n: usize,
    sparse_ms: Option<f64>,
    condensed_ms: Option<f64>,
    norm: &'static str,
    condensed_over_sparse: Option<f64>,
    /// How `condensed_ms` was measured: criterion's median, or the median of single runs
    /// (`"median of 2 single runs"`) where criterion's sampling would take too long.
    condensed_timing: Option<String>,
    sparse_nonzeros: Option<usize>,
    condensed_nonzeros: Option<usize>,
}

/// Criterion's median of one benchmark, in milliseconds.
fn median_ms(target: &Path, formulation: &str, n: usize) -> Result<Option<f64>> {
    let path = target
        .join("criterion")
        .join(GROUP)
        .join(formulation)
        .join(n.to_string())
        .join("new/estimates.json");
    if !path.exists() {
        return Ok(None);
    }
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let json: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let ns = json["median"]["point_estimate"]
        .as_f64()
        .with_context(|| format!("{}: no median.point_estimate", path.display()))?;
    Ok(Some(ns * 1e-6))
}

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"))
}

/// Runs the update benchmark (extra criterion arguments pass through) and prints
/// `{"bench": "update", "n": N, "sparse_ms": .., "condensed_ms": .., "norm": "l2", ...}`
/// per N; `condensed_ms` is null where the condensed form is not run.
pub fn update(root: &Path, criterion_args: &[String]) -> Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut args = vec!["bench", "-p", "ilc-update", "--bench", "update", "--"];
    args.extend(criterion_args.iter().map(String::as_str));
    eprintln!("$ cargo {}", args.join(" "));
    let mut child = Command::new(&cargo)
        .args(&args)
        .current_dir(root)
        .stdout(Stdio::piped())
        .spawn()
        .with_context(|| format!("could not start {cargo}"))?;
    // (formulation, n) -> nonzeros, from the bench's size lines; and -> the times of the
    // single runs, from its `ilc-bench-single` lines.
    let mut sizes: BTreeMap<(String, usize), usize> = BTreeMap::new();
    let mut singles: BTreeMap<(String, usize), Vec<f64>> = BTreeMap::new();
    let stdout = child.stdout.take().context("no stdout from cargo bench")?;
    for line in BufReader::new(stdout).lines() {
        let line = line?;
        eprintln!("{line}");
        let fields: Vec<&str> = line.split_whitespace().collect();
        if let ["ilc-bench-size", GROUP, formulation, n, "nonzeros", nonzeros, ..] = fields[..] {
            sizes.insert((formulation.to_string(), n.parse()?), nonzeros.parse()?);
        }
        if let ["ilc-bench-single", GROUP, formulation, n, "ms", ref times @ ..] = fields[..] {
            let times = times.iter().map(|t| t.parse()).collect::<Result<Vec<f64>, _>>()?;
            singles.insert((formulation.to_string(), n.parse()?), times);
        }
    }
    let status = child.wait()?;
    if !status.success() {
        bail!("cargo {} failed ({status})", args.join(" "));
    }
    let target = target_dir(root);
    let mut ns: Vec<usize> = sizes.keys().map(|(_, n)| *n).collect();
    ns.sort_unstable();
    ns.dedup();
    for n in ns {
        let sparse = median_ms(&target, "sparse", n)?;
        // Single runs, where the bench made them, replace criterion's (possibly stale)
        // estimate of an earlier run.
        let (condensed, condensed_timing) = match singles.get(&("condensed".to_string(), n)) {
            Some(times) => {
                let mut sorted = times.clone();
                sorted.sort_by(f64::total_cmp);
                let mid = sorted.len() / 2;
                let median = match sorted.len() {
                    0 => None,
                    len if len % 2 == 0 => Some(0.5 * (sorted[mid - 1] + sorted[mid])),
                    _ => Some(sorted[mid]),
                };
                (median, Some(format!("median of {} single runs", sorted.len())))
            }
            None => {
                let median = median_ms(&target, "condensed", n)?;
                (median, median.map(|_| "criterion median".to_string()))
            }
        };
        let nonzeros = |f: &str| sizes.get(&(f.to_string(), n)).copied();
        let line = UpdateLine {
            bench: "update",
            n,
            sparse_ms: sparse,
            condensed_ms: condensed,
            norm: "l2",
            condensed_over_sparse: sparse.zip(condensed).map(|(s, c)| c / s),
            condensed_timing,
            sparse_nonzeros: nonzeros("sparse"),
            condensed_nonzeros: nonzeros("condensed"),
        };
        println!("{}", serde_json::to_string(&line)?);
    }
    Ok(())
}

/// `cargo xtask bench stream`: one run of `fixtures/campaigns/stream.toml` over 8 campaigns
/// with its three learners (release build), timed by the stream itself (`timings_s` of its
/// summary), printed as one JSON line: the planning and linearisation time, each learner's
/// and the achievable floors' time summed over the campaigns, the wall time of the flights,
/// and the time without the floors on this machine's threads. A single run, as the issue's
/// 60 s target is one: criterion's sampling of a minute-long run would take an hour.
pub fn stream(root: &Path) -> Result<()> {
    let config = root.join("fixtures/campaigns/stream.toml");
    let out = target_dir(root).join("bench-stream");
    // Built before the clock starts: `total_s` is the run's, not cargo's.
    crate::cargo(&["build", "--release", "--quiet", "--bin", "ilc"], &[])?;
    let ilc = target_dir(root).join("release").join(format!("ilc{}", std::env::consts::EXE_SUFFIX));
    let started = std::time::Instant::now();
    let status = Command::new(&ilc)
        .arg("campaign")
        .arg(&config)
        .arg("--out")
        .arg(&out)
        .args(["--force", "--seeds", "8", "--quiet"])
        .current_dir(root)
        .status()
        .with_context(|| format!("could not start {}", ilc.display()))?;
    if !status.success() {
        bail!("ilc campaign {} failed", config.display());
    }
    let total_s = started.elapsed().as_secs_f64();
    let path = out.join("summary.json");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let summary: serde_json::Value = serde_json::from_str(&text)?;
    let t = &summary["timings_s"];
    let number = |v: &serde_json::Value, key: &str| {
        v[key].as_f64().with_context(|| format!("{}: no timings_s.{key}", path.display()))
    };
    let learners = t["learners_summed_over_campaigns"].as_object().with_context(|| {
        format!("{}: no timings_s.learners_summed_over_campaigns", path.display())
    })?;
    let learners_cpu_s: f64 = learners.values().filter_map(serde_json::Value::as_f64).sum();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (planning, linearisation) = (number(t, "planning")?, number(t, "linearisation")?);
    let line = serde_json::json!({
        "bench": "stream",
        "aircraft": summary["stream"]["aircraft"].as_array().map_or(0, Vec::len),
        "seeds": summary["seeds"],
        "total_s": total_s,
        "planning_s": planning,
        "linearisation_s": linearisation,
        "learners_summed_s": learners,
        "floors_summed_s": number(t, "achievable_floors_summed_over_campaigns")?,
        "flights_and_floors_wall_s": number(t, "flights_and_floors_wall")?,
        "threads": threads,
        "without_floors_s": planning + linearisation + learners_cpu_s / threads as f64,
        "target_without_floors_s": 60.0,
    });
    println!("{line}");
    Ok(())
}
