//! `cargo xtask pybada`: ilc-bada against pyBADA, EUROCONTROL's own BADA implementation.
//!
//! A virtual environment under `target/pybada/venv` gets the pinned pyBADA of
//! `xtask/py/requirements.txt` (once; it is reused while the pins stay the same). `ilc perf`
//! evaluates a grid of points on the bundled open A320 and on the DUMMY aircraft of
//! `fixtures/bada3/dummy`, and `xtask/py/pybada_cross_check.py` has pyBADA parse the same
//! directories itself and compare its model at the same points. pyBADA's parser reads the
//! files by column position and token count, so this also checks that our writer's layout is
//! EUROCONTROL's.

use crate::venv::{self, run};
use anyhow::Result;
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// The aircraft compared: (BADA directory, code).
const AIRCRAFT: [(&str, &str); 2] =
    [("fixtures/aircraft/open-a320", "A320"), ("fixtures/bada3/dummy", "A320")];

/// The grid of points: pressure altitude from sea level to 11 km, three true airspeeds,
/// three masses within both aircraft's limits, and three temperature deviations (the thrust
/// correction of the DUMMY starts above C_Tc4 = 9.5 K).
fn grid() -> String {
    let mut csv = String::from("alt_m,tas_m_s,mass_kg,isa_dev_k\n");
    for alt_m in (0..=11).map(|k| f64::from(k) * 1000.0) {
        for tas_m_s in [140.0, 185.0, 230.0] {
            for mass_kg in [48_000.0, 58_000.0, 66_000.0] {
                for isa_dev_k in [-10.0, 0.0, 20.0] {
                    let _ = writeln!(csv, "{alt_m},{tas_m_s},{mass_kg},{isa_dev_k}");
                }
            }
        }
    }
    csv
}

pub fn run_check(root: &Path) -> Result<()> {
    let python = venv::python(root, "pybada", "xtask/py/requirements.txt")?;
    let dir = root.join("target/pybada");
    let points = dir.join("points.csv");
    std::fs::write(&points, grid())?;
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut check = Command::new(&python);
    check.arg(root.join("xtask/py/pybada_cross_check.py"));
    for (i, (bada_dir, code)) in AIRCRAFT.iter().enumerate() {
        let out = dir.join(format!("perf-{i}.csv"));
        run(
            Command::new(&cargo)
                .args(["run", "--release", "--quiet", "--bin", "ilc", "--", "perf", "--bada-dir"])
                .arg(root.join(bada_dir))
                .args(["--aircraft", code, "--points"])
                .arg(&points)
                .arg("--out")
                .arg(&out)
                .arg("--force")
                .current_dir(root),
            "ilc perf",
        )?;
        check.arg(root.join(bada_dir)).arg(code).arg(&out);
    }
    run(check.current_dir(root), "the pyBADA cross-check")?;
    eprintln!("pybada: ilc-bada agrees with pyBADA");
    Ok(())
}
