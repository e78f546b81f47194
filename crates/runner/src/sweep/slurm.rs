//! `ilc sweep SWEEP --slurm-script N --out DIR`: the scripts that run a sweep on a Slurm
//! cluster as a job array of `N` shards and merge them (`docs/cluster.md`).
//!
//! - `sweep.sbatch`: the array, `#SBATCH --array=0-(N-1)`; task `I` runs shard `I/N` with as
//!   many threads as Slurm gave it (`RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK`), and resumes
//!   its own checkpoints when it runs again (a requeued or resubmitted task);
//! - `merge.sbatch`: `ilc merge` of the N shard directories into DIR;
//! - `submit.sh`: submits the array, then the merge with `--dependency=afterok:<array>`, and
//!   prints both job ids.
//!
//! Every path in them is absolute (the ilc binary, the sweep file, DIR), so DIR and the
//! binary must be on a filesystem every node sees.

use super::Options;
use super::shard::{Header, Shard};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// The files `--slurm-script` writes into the output directory.
pub const SCRIPTS: [&str; 3] = ["sweep.sbatch", "merge.sbatch", "submit.sh"];
/// The directory of the jobs' logs, inside the output directory.
pub const LOGS: &str = "logs";
/// The most shards a script may have (Slurm's default `MaxArraySize` is 1001).
pub const MAX_SHARDS: usize = 1000;

/// `path` quoted for a POSIX shell.
fn quoted(path: &Path) -> String {
    format!("'{}'", path.display().to_string().replace('\'', r"'\''"))
}

/// An absolute form of `path` (which exists).
fn absolute(path: &Path) -> Result<PathBuf> {
    std::fs::canonicalize(path)
        .with_context(|| format!("{}: cannot resolve the path", path.display()))
}

/// Writes the three scripts of a sweep of `shards` shards into `out`; returns what to type.
pub fn write(
    sweep: &Path,
    out: &Path,
    shards: usize,
    header: &Header,
    options: &Options,
) -> Result<String> {
    if !(1..=MAX_SHARDS).contains(&shards) {
        bail!("--slurm-script {shards}: expected from 1 to {MAX_SHARDS} shards (array tasks)");
    }
    let campaigns = header.points() * header.seeds;
    if shards > campaigns {
        bail!(
            "--slurm-script {shards}: more shards than the sweep's {campaigns} campaigns \
             ({} points x {} seeds); expected at most {campaigns}",
            header.points(),
            header.seeds
        );
    }
    if !options.force
        && let Some(existing) = SCRIPTS.iter().map(|f| out.join(f)).find(|p| p.exists())
    {
        bail!("{} exists; pass --force to replace the Slurm scripts", existing.display());
    }
    std::fs::create_dir_all(out.join(LOGS))
        .with_context(|| format!("creating {}", out.join(LOGS).display()))?;
    let out = absolute(out)?;
    let sweep = absolute(sweep)?;
    let ilc = std::env::current_exe().context("locating the ilc executable")?;
    let ilc = absolute(&ilc)?;
    let timings = if options.timings { "" } else { " --no-timings" };
    let last = shards - 1;
    let shard_dirs: Vec<String> =
        (0..shards).map(|i| quoted(&Shard { index: i, count: shards }.dir(&out))).collect();
    let sweep_sbatch = format!(
        "#!/bin/bash
# The sweep {name} as a Slurm job array: task I runs shard I/{shards} of its
# {campaigns} campaigns ({points} points x {seeds} seeds) into {out}/shard-I-of-{shards}.
# Written by `ilc sweep --slurm-script {shards}`; submit it with submit.sh.
#SBATCH --job-name=ilc-sweep-{name}
#SBATCH --array=0-{last}
#SBATCH --cpus-per-task=1
#SBATCH --output={logs}/sweep-%A_%a.out
# Your cluster may need a partition, an account or a time limit, e.g.:
##SBATCH --partition=compute
##SBATCH --time=01:00:00
set -euo pipefail
# The shard's campaigns run in parallel on the CPUs Slurm gives the task.
export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-1}}\"
shard_dir={out_q}/\"shard-${{SLURM_ARRAY_TASK_ID}}-of-{shards}\"
# A task that runs again (requeued, or resubmitted after a failure) continues its own
# checkpoints; a finished shard is not run over, and the task succeeds.
if [ -e \"$shard_dir/shard.json\" ] && [ ! -e \"$shard_dir/checkpoint/run.json\" ]; then
  echo \"shard ${{SLURM_ARRAY_TASK_ID}}/{shards} has finished: $shard_dir/shard.json\"
  exit 0
fi
resume=
if [ -e \"$shard_dir/checkpoint/run.json\" ]; then
  resume=--resume
fi
exec {ilc} sweep {sweep} --shard \"${{SLURM_ARRAY_TASK_ID}}/{shards}\" --out {out_q} --quiet{timings} $resume
",
        name = header.name,
        points = header.points(),
        seeds = header.seeds,
        out = out.display(),
        out_q = quoted(&out),
        logs = out.join(LOGS).display(),
        ilc = quoted(&ilc),
        sweep = quoted(&sweep),
    );
    let merge_sbatch = format!(
        "#!/bin/bash
# Merges the {shards} shards of the sweep {name} into {out}: sweep.csv, sweep.json and
# sweep.svg, the same bytes a run on one machine writes. submit.sh runs it after the array.
#SBATCH --job-name=ilc-merge-{name}
#SBATCH --cpus-per-task=1
#SBATCH --output={logs}/merge-%j.out
set -euo pipefail
exec {ilc} merge {dirs} --out {out_q}
",
        name = header.name,
        out = out.display(),
        out_q = quoted(&out),
        logs = out.join(LOGS).display(),
        ilc = quoted(&ilc),
        dirs = shard_dirs.join(" "),
    );
    let submit = format!(
        "#!/bin/sh
# Submits the sweep {name}: the job array of its {shards} shards, then their merge, which
# starts once every array task has succeeded. Prints `array <job id>` and `merge <job id>`.
set -eu
array=$(sbatch --parsable {sweep_sbatch})
array=${{array%%;*}}
merge=$(sbatch --parsable --dependency=afterok:\"$array\" {merge_sbatch})
merge=${{merge%%;*}}
echo \"array $array\"
echo \"merge $merge\"
",
        name = header.name,
        sweep_sbatch = quoted(&out.join(SCRIPTS[0])),
        merge_sbatch = quoted(&out.join(SCRIPTS[1])),
    );
    for (name, text) in SCRIPTS.iter().zip([&sweep_sbatch, &merge_sbatch, &submit]) {
        let path = out.join(name);
        crate::output::write_new_file(&path, text.as_bytes(), options.force)?;
        make_executable(&path)?;
    }
    Ok(format!(
        "sweep {}: {} campaigns in {shards} shards: wrote {} in {}\nsubmit with: {}\n",
        header.name,
        campaigns,
        SCRIPTS.join(", "),
        out.display(),
        quoted(&out.join(SCRIPTS[2]))
    ))
}

/// Sets a script's mode to rwxr-xr-x.
fn make_executable(path: &Path) -> Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))
            .with_context(|| format!("making {} executable", path.display()))?;
    }
    #[cfg(not(unix))]
    let _ = path;
    Ok(())
}
