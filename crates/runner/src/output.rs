//! Writing results without ever leaving a half-written file or replacing one silently.

use anyhow::{Context, Result, bail};
use std::io::Write;
use std::path::Path;

/// Write `bytes` to `path` through a temporary file in the same directory and a rename, so
/// the file is either absent, the old one, or complete, also after a power cut (the file and
/// then its directory are synced). An existing file is replaced only with `force`.
pub fn write_new_file(path: &Path, bytes: &[u8], force: bool) -> Result<()> {
    write_new_file_with(path, force, |out| Ok(out.write_all(bytes)?))
}

/// [`write_new_file`] for a file written piece by piece: `write` streams the content into
/// the temporary file (buffered), so that a large output need not be held in memory; the
/// same guarantees hold (absent, the old one, or complete), and if `write` fails the
/// temporary file is removed and `path` is untouched.
pub fn write_new_file_with(
    path: &Path,
    force: bool,
    write: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<()> {
    if path.exists() && !force {
        bail!("{} exists; pass --force to replace it", path.display());
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path.file_name().with_context(|| format!("{}: not a file path", path.display()))?;
    let tmp = dir.join(format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id()));
    let result = (|| -> Result<()> {
        let file =
            std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let mut buffered = std::io::BufWriter::new(file);
        write(&mut buffered).with_context(|| format!("writing {}", tmp.display()))?;
        let file = buffered
            .into_inner()
            .map_err(|e| e.into_error())
            .with_context(|| format!("writing {}", tmp.display()))?;
        file.sync_all().with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, path)
            .with_context(|| format!("moving the result to {}", path.display()))?;
        // The rename is durable once the directory is synced: after a power cut, a file
        // written after this one (a checkpoint after a trajectory) is never there without it.
        // Not every file system can sync a directory; the rename has happened regardless.
        if let Ok(handle) = std::fs::File::open(&dir) {
            let _ = handle.sync_all();
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Write `bytes` to standard output.
pub fn write_stdout(bytes: &[u8]) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(bytes).and_then(|()| out.flush()).context("writing to standard output")
}

/// Removes the temporary files [`write_new_file`] leaves when the process is killed while
/// writing one of `names` in `dir` (`.<name>.tmp-<pid>`): they are this program's, and a
/// resumed or replaced run writes those files anew. Nothing else is touched.
pub fn remove_stale_temporaries(dir: &Path, names: &[String]) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(()) };
    for entry in entries {
        let entry = entry.with_context(|| format!("reading {}", dir.display()))?;
        let file = entry.file_name();
        let file = file.to_string_lossy();
        let ours = file.strip_prefix('.').and_then(|rest| rest.rsplit_once(".tmp-")).is_some_and(
            |(name, pid)| {
                !pid.is_empty()
                    && pid.bytes().all(|b| b.is_ascii_digit())
                    && names.iter().any(|n| n == name)
            },
        );
        if ours {
            std::fs::remove_file(entry.path())
                .with_context(|| format!("removing {}", entry.path().display()))?;
        }
    }
    Ok(())
}

/// Removes `path` if it is there (a file this program wrote).
pub fn remove_if_present(path: &Path) -> Result<()> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e).with_context(|| format!("removing {}", path.display())),
    }
}
