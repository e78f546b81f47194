//! The Python virtual environments of the cross-checks against other projects' code: one per
//! check under `target/<name>/venv`, with the pins of its requirements file, installed once
//! and reused while the pins stay the same.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `command`; an error names `what` and how it ended.
pub fn run(command: &mut Command, what: &str) -> Result<()> {
    let status = command.status().with_context(|| format!("could not start {what}"))?;
    if !status.success() {
        bail!("{what} failed ({status})");
    }
    Ok(())
}

/// The Python of the environment `target/<name>/venv`, made (or remade, when the pins
/// changed) with the packages of `requirements` (relative to `root`).
pub fn python(root: &Path, name: &str, requirements: &str) -> Result<PathBuf> {
    let dir = root.join("target").join(name);
    let venv = dir.join("venv");
    let python = venv.join("bin/python");
    let path = root.join(requirements);
    let pins =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let installed = dir.join("installed-requirements.txt");
    if std::fs::read_to_string(&installed).ok().as_deref() != Some(pins.as_str()) {
        eprintln!("{name}: installing the pins of {requirements} into {}", venv.display());
        let _ = std::fs::remove_dir_all(&venv);
        std::fs::create_dir_all(&dir)?;
        run(
            Command::new("python3").args(["-m", "venv"]).arg(&venv),
            "python3 -m venv (a Python 3 with venv is needed)",
        )?;
        run(
            Command::new(&python)
                .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check", "-r"])
                .arg(&path),
            &format!("pip install -r {requirements}"),
        )?;
        std::fs::write(&installed, &pins)?;
    }
    Ok(python)
}
