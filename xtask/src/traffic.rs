//! `cargo xtask traffic-test`: a campaign's `traffic.csv` loads into the `traffic` library
//! (pinned in `xtask/py/traffic-requirements.txt`, installed into `target/traffic/venv`) as
//! it is, and `xtask/py/traffic_check.py` checks what it loaded against the campaign's own
//! trajectory files and the procedure's fixes: UTC datetimes, one Flight per flight_id, start
//! times, durations, maximum altitudes, and positions on the route's geodesics (pyproj's, not
//! ilc's).

use crate::venv::{self, run};
use anyhow::Result;
use std::path::Path;
use std::process::{Command, Stdio};

/// The campaigns exported and checked: the realistic one has its own start time and
/// departure interval, the quick one the defaults.
const CAMPAIGNS: [&str; 2] = ["fixtures/campaigns/realistic.toml", "fixtures/campaigns/quick.toml"];

/// Runs the test.
pub fn run_check(root: &Path) -> Result<()> {
    let python = venv::python(root, "traffic", "xtask/py/traffic-requirements.txt")?;
    crate::cargo(&["build", "--release", "--bin", "ilc"], &[])?;
    let ilc = root.join("target/release/ilc");
    for (i, campaign) in CAMPAIGNS.iter().enumerate() {
        let out = root.join(format!("target/traffic/campaign-{i}"));
        run(
            Command::new(&ilc)
                .arg("campaign")
                .arg(root.join(campaign))
                .arg("--out")
                .arg(&out)
                .args(["--force", "--quiet", "--no-timings"])
                .stdout(Stdio::null())
                .current_dir(root),
            &format!("ilc campaign {campaign}"),
        )?;
        run(
            Command::new(&python)
                .arg(root.join("xtask/py/traffic_check.py"))
                .arg(&out)
                .arg(root.join(campaign))
                .current_dir(root),
            &format!("the traffic check of {campaign}"),
        )?;
    }
    eprintln!("traffic-test: the exports load into traffic and agree with the campaigns");
    Ok(())
}
