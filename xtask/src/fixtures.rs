//! `cargo xtask fixtures`: the generated references, `fixtures/references/<name>.{json,csv}`,
//! planned from each `fixtures/plans/<name>.toml` by `ilc plan`, then the expected campaign
//! curves `fixtures/curves/<scenario>.json` (see `regress`). With `--check`, compares the
//! references with freshly planned ones (numerically: the solvers' last digits differ between
//! machines) and fails if they are not current; `cargo xtask regress` checks the curves.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Two references agree when every number does to this relative tolerance (of the larger
/// magnitude, at least 1): far above the run-to-run differences of the SQP's converged
/// solution (about 1e-9) and far below anything that changes a campaign.
const TOLERANCE: f64 = 1e-6;

fn plans(root: &Path) -> Result<Vec<PathBuf>> {
    let dir = root.join("fixtures/plans");
    let mut plans: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    plans.sort();
    Ok(plans)
}

fn numbers(value: &serde_json::Value, out: &mut Vec<f64>) {
    match value {
        serde_json::Value::Number(n) => out.extend(n.as_f64()),
        serde_json::Value::Array(items) => items.iter().for_each(|v| numbers(v, out)),
        serde_json::Value::Object(map) => map.values().for_each(|v| numbers(v, out)),
        _ => {}
    }
}

/// Where two JSON documents differ beyond the tolerance, if anywhere.
fn compare(committed: &str, fresh: &str) -> Result<Option<String>> {
    let (a, b): (serde_json::Value, serde_json::Value) =
        (serde_json::from_str(committed)?, serde_json::from_str(fresh)?);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    numbers(&a, &mut x);
    numbers(&b, &mut y);
    if x.len() != y.len() {
        return Ok(Some(format!("{} numbers against {}", x.len(), y.len())));
    }
    for (i, (p, q)) in x.iter().zip(&y).enumerate() {
        if (p - q).abs() > TOLERANCE * p.abs().max(q.abs()).max(1.0) {
            return Ok(Some(format!("number {i}: {p} against {q}")));
        }
    }
    Ok(None)
}

pub fn run(root: &Path, check: bool) -> Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let references = root.join("fixtures/references");
    std::fs::create_dir_all(&references)?;
    let mut stale = Vec::new();
    for config in plans(root)? {
        let name = config.file_stem().context("plan file name")?.to_string_lossy().to_string();
        let out = root.join("target/xtask-fixtures").join(&name);
        let status = Command::new(&cargo)
            .args(["run", "--release", "--quiet", "--bin", "ilc", "--", "plan"])
            .arg(&config)
            .arg("--out")
            .arg(&out)
            .arg("--force")
            .current_dir(root)
            .status()
            .with_context(|| format!("could not start {cargo}"))?;
        if !status.success() {
            bail!("ilc plan {} failed ({status})", config.display());
        }
        for (from, to) in
            [("reference.json", format!("{name}.json")), ("reference.csv", format!("{name}.csv"))]
        {
            let fresh = std::fs::read_to_string(out.join(from))?;
            let target = references.join(&to);
            if check {
                let committed = std::fs::read_to_string(&target).unwrap_or_default();
                let difference = if to.ends_with(".json") {
                    if committed.is_empty() {
                        Some("missing".into())
                    } else {
                        compare(&committed, &fresh)?
                    }
                } else {
                    // The CSV holds the same numbers as the JSON: it must exist and have as many
                    // rows.
                    (committed.lines().count() != fresh.lines().count()).then(|| {
                        format!(
                            "{} rows against {}",
                            committed.lines().count(),
                            fresh.lines().count()
                        )
                    })
                };
                if let Some(d) = difference {
                    stale.push(format!("{}: {d}", target.display()));
                }
            } else {
                std::fs::write(&target, fresh)
                    .with_context(|| format!("writing {}", target.display()))?;
                eprintln!("fixtures: wrote {}", target.display());
            }
        }
    }
    if !stale.is_empty() {
        bail!("fixtures are not current (run `cargo xtask fixtures`):\n  {}", stale.join("\n  "));
    }
    if check {
        eprintln!("fixtures: fixtures/references is current");
    } else {
        // The expected campaign curves depend on the references: regenerate them after.
        crate::regress::write_curves(root)?;
        readme_plots(root)?;
    }
    Ok(())
}

/// The README's plots copied to `docs/img/`: of the default campaign with eight Monte Carlo
/// seeds, its path (Fig. 3) and its error bands (Fig. 5); of the realistic campaign, its map.
fn readme_plots(root: &Path) -> Result<()> {
    // The Monte Carlo whose criteria `cargo xtask regress` checks.
    let seeds = crate::regress::CRITERIA_SEEDS;
    let img = root.join("docs/img");
    std::fs::create_dir_all(&img)?;
    for (scenario, seeds, names) in [
        ("default", seeds, &["fig3_path.svg", "fig5_error_bands.svg"][..]),
        ("realistic", 1, &["fig_map.svg"][..]),
    ] {
        crate::regress::run_seeds(root, scenario, seeds)?;
        let out = crate::regress::output_dir(root, scenario, seeds);
        for name in names {
            std::fs::copy(out.join(name), img.join(name))
                .with_context(|| format!("copying {name} to {}", img.display()))?;
            eprintln!("fixtures: wrote {}", img.join(name).display());
        }
    }
    Ok(())
}
