//! `cargo xtask slurm-test`: a one-node Slurm cluster on localhost runs a tiny `ilc sweep` as
//! a job array, and the merged result must be the same bytes as the same sweep run on this
//! machine alone.
//!
//! The task needs root and, where Slurm or munge is missing, Debian's apt-get (it installs
//! `slurm-wlm` and `munge`); without them it says why it skipped and succeeds. It starts
//! munged, slurmctld and slurmd as its own children, from a generated `slurm.conf` in
//! `target/slurm-test/` (recreated per run), and stops them by their pids whatever happens
//! after they started (an error, a failed check, a panic). Before the sweep a self-check runs
//! a three-task array and a job that depends on it: the cluster runs jobs, two at once, and
//! honours dependencies.

use anyhow::{Context, Result, bail};
use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::thread::sleep;
use std::time::{Duration, Instant};

/// The Debian packages that bring Slurm and munge.
const PACKAGES: [&str; 2] = ["slurm-wlm", "munge"];
/// The programs the task runs from those packages.
const PROGRAMS: [&str; 11] = [
    "slurmctld",
    "slurmd",
    "sbatch",
    "squeue",
    "sinfo",
    "scontrol",
    "scancel",
    "munged",
    "munge",
    "unmunge",
    "mungekey",
];
/// Written into the scratch directory when it is made: only a directory with it is removed.
const MARKER: &str = ".made-by-slurm-test";
/// The munge key Slurm's munge plugin and munged share.
const MUNGE_KEY: &str = "/etc/munge/munge.key";
/// How long the daemons may take to start and the node to become idle.
const STARTUP_TIMEOUT: Duration = Duration::from_secs(60);
/// How long the self-check's jobs may take (they sleep two seconds each).
const SELF_CHECK_TIMEOUT: Duration = Duration::from_secs(60);
/// How long the sweep's array and merge jobs may take together (the whole sweep takes
/// seconds on one machine).
const SWEEP_TIMEOUT: Duration = Duration::from_secs(300);
/// The shards of the sweep's job array.
const SHARDS: usize = 3;
/// The outputs of a sweep that must be identical.
const OUTPUTS: [&str; 3] = ["sweep.csv", "sweep.json", "sweep.svg"];

/// Runs the test (or says why it cannot, and succeeds).
pub fn run(root: &Path) -> Result<()> {
    let started = Instant::now();
    if let Some(reason) = skip_reason() {
        println!("slurm-test: skipped: {reason}");
        return Ok(());
    }
    let install = install()?;
    eprintln!("slurm-test: install {}", seconds(install));
    let programs = Programs::find()?;

    let t = Instant::now();
    crate::cargo(&["build", "--release", "--bin", "ilc"], &[])?;
    let ilc = root.join("target/release/ilc");
    let build = t.elapsed();

    let dir = scratch(root)?;
    let t = Instant::now();
    let mut cluster = Cluster::start(&dir, programs)?;
    let daemons = t.elapsed();
    eprintln!("slurm-test: daemons up {}", seconds(daemons));

    let t = Instant::now();
    cluster.self_check()?;
    let self_check = t.elapsed();
    eprintln!("slurm-test: self-check array {}", seconds(self_check));

    let sweep = write_tiny_sweep(root, &dir)?;
    let (single, clustered) = run_sweep(&mut cluster, &ilc, &sweep)?;
    drop(cluster);
    eprintln!(
        "slurm-test: install {}, ilc build {}, daemons up {}, self-check {}, single run {}, \
         cluster run {}, total {}",
        seconds(install),
        seconds(build),
        seconds(daemons),
        seconds(self_check),
        seconds(single),
        seconds(clustered),
        seconds(started.elapsed())
    );
    eprintln!(
        "slurm-test: the sweep through a {SHARDS}-task Slurm array and its merge equals the \
         single-machine run byte for byte ({})",
        OUTPUTS.join(", ")
    );
    Ok(())
}

fn seconds(d: Duration) -> String {
    format!("{:.1} s", d.as_secs_f64())
}

/// Why the test cannot run here, if it cannot.
fn skip_reason() -> Option<String> {
    match effective_uid() {
        Ok(0) => {}
        Ok(uid) => {
            return Some(format!(
                "not root (effective uid {uid}): the Slurm daemons and the install need root"
            ));
        }
        Err(e) => return Some(format!("cannot tell the user id: {e:#}")),
    }
    let missing = missing_programs();
    if !missing.is_empty() && find_program("apt-get").is_none() {
        return Some(format!(
            "{} missing and no apt-get to install Debian's {}",
            missing.join(", "),
            PACKAGES.join(" and ")
        ));
    }
    None
}

/// The effective user id, from `/proc/self/status` (no libc).
fn effective_uid() -> Result<u32> {
    let status = fs::read_to_string("/proc/self/status").context("reading /proc/self/status")?;
    let line = status
        .lines()
        .find_map(|l| l.strip_prefix("Uid:"))
        .context("/proc/self/status has no Uid line")?;
    // Real, effective, saved and file-system uid.
    let effective = line.split_whitespace().nth(1).context("/proc/self/status: short Uid line")?;
    effective.parse().with_context(|| format!("/proc/self/status: Uid {effective:?}"))
}

/// Where `name` is: on PATH, or in the system directories (a PATH without /usr/sbin still
/// finds the daemons).
fn find_program(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain(["/usr/sbin", "/usr/bin", "/sbin", "/bin"].map(PathBuf::from))
        .map(|dir| dir.join(name))
        .find(|p| p.metadata().is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0))
}

fn missing_programs() -> Vec<&'static str> {
    PROGRAMS.into_iter().filter(|p| find_program(p).is_none()).collect()
}

/// Installs the packages if a program is missing; the time it took.
fn install() -> Result<Duration> {
    let missing = missing_programs();
    if missing.is_empty() {
        eprintln!("slurm-test: {} are installed", PACKAGES.join(" and "));
        return Ok(Duration::ZERO);
    }
    eprintln!("slurm-test: installing {} ({} missing)", PACKAGES.join(" and "), missing.join(", "));
    let t = Instant::now();
    let apt = |args: &[&str]| {
        let mut command = Command::new("apt-get");
        command.args(args).env("DEBIAN_FRONTEND", "noninteractive");
        status(&mut command)
    };
    apt(&["update", "-qq"])?;
    let mut args = vec!["install", "-y", "-qq", "--no-install-recommends"];
    args.extend(PACKAGES);
    apt(&args)?;
    let missing = missing_programs();
    if !missing.is_empty() {
        bail!("{} still missing after installing {}", missing.join(", "), PACKAGES.join(" "));
    }
    Ok(t.elapsed())
}

/// A command as a shell would show it, for messages.
fn describe(command: &Command) -> String {
    let mut words = vec![command.get_program().to_string_lossy().into_owned()];
    words.extend(command.get_args().map(|a| a.to_string_lossy().into_owned()));
    words.join(" ")
}

/// Runs `command` with its output shown; fails naming it unless it succeeds.
fn status(command: &mut Command) -> Result<()> {
    let shown = describe(command);
    eprintln!("$ {shown}");
    let status = command.status().with_context(|| format!("could not start {shown}"))?;
    if !status.success() {
        bail!("{shown} failed ({status})");
    }
    Ok(())
}

/// Runs `command` and returns its standard output; fails naming it, with its standard error,
/// unless it succeeds.
fn output(command: &mut Command) -> Result<String> {
    let shown = describe(command);
    let output = command
        .stdin(Stdio::null())
        .output()
        .with_context(|| format!("could not start {shown}"))?;
    if !output.status.success() {
        bail!(
            "{shown} failed ({}): {}{}",
            output.status,
            String::from_utf8_lossy(&output.stderr).trim(),
            String::from_utf8_lossy(&output.stdout).trim()
        );
    }
    String::from_utf8(output.stdout).with_context(|| format!("{shown}: output is not UTF-8"))
}

/// The full paths of [`PROGRAMS`].
struct Programs(Vec<(&'static str, PathBuf)>);

impl Programs {
    fn find() -> Result<Self> {
        PROGRAMS
            .into_iter()
            .map(|name| Ok((name, find_program(name).with_context(|| format!("no {name}"))?)))
            .collect::<Result<_>>()
            .map(Programs)
    }

    fn get(&self, name: &str) -> PathBuf {
        self.0.iter().find(|(n, _)| *n == name).map_or_else(|| name.into(), |(_, p)| p.clone())
    }
}

/// `target/slurm-test`, made anew: the previous run's directory is removed, and only if it
/// carries the [`MARKER`] this task writes.
fn scratch(root: &Path) -> Result<PathBuf> {
    let dir = root.join("target/slurm-test");
    if dir.exists() {
        if !dir.join(MARKER).is_file() {
            bail!(
                "{} exists but was not made by slurm-test (it has no {MARKER}): move it away",
                dir.display()
            );
        }
        fs::remove_dir_all(&dir).with_context(|| format!("removing {}", dir.display()))?;
    }
    fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    fs::write(dir.join(MARKER), "made by `cargo xtask slurm-test`; its next run removes it\n")
        .with_context(|| format!("writing {}", dir.join(MARKER).display()))?;
    Ok(dir)
}

/// The last `lines` lines of a log file (or why there are none).
fn tail(path: &Path, lines: usize) -> String {
    match fs::read_to_string(path) {
        Ok(text) => {
            let all: Vec<&str> = text.lines().collect();
            let from = all.len().saturating_sub(lines);
            format!(
                "--- {} (last {} lines)\n{}",
                path.display(),
                all.len() - from,
                all[from..].join("\n")
            )
        }
        Err(e) => format!("--- {}: {e}", path.display()),
    }
}

/// Polls `done` every half second until it holds (true) or `timeout` has passed (false).
fn poll(timeout: Duration, mut done: impl FnMut() -> Result<bool>) -> Result<bool> {
    let t = Instant::now();
    loop {
        if done()? {
            return Ok(true);
        }
        if t.elapsed() > timeout {
            return Ok(false);
        }
        sleep(Duration::from_millis(500));
    }
}

/// The error of a [`poll`] that timed out.
fn timed_out(timeout: Duration, what: &str, details: &str) -> anyhow::Error {
    anyhow::anyhow!("timed out after {} waiting for {what}\n{details}", seconds(timeout))
}

/// A daemon this run started, as a child process.
struct Daemon {
    name: &'static str,
    child: Child,
    /// Its standard output and error.
    log: PathBuf,
}

impl Daemon {
    fn spawn(name: &'static str, command: &mut Command, log: PathBuf) -> Result<Self> {
        let file = fs::File::create(&log).with_context(|| format!("creating {}", log.display()))?;
        let stderr = file.try_clone().with_context(|| format!("{}", log.display()))?;
        let shown = describe(command);
        eprintln!("$ {shown}");
        let child = command
            .stdin(Stdio::null())
            .stdout(file)
            .stderr(stderr)
            .spawn()
            .with_context(|| format!("could not start {shown}"))?;
        eprintln!("slurm-test: started {name} (pid {})", child.id());
        Ok(Daemon { name, child, log })
    }

    /// Fails, with its logs, if it has exited.
    fn check_alive(&mut self) -> Result<()> {
        if let Some(status) = self.child.try_wait()? {
            bail!("{} exited ({status})\n{}", self.name, self.log_tail());
        }
        Ok(())
    }

    fn log_tail(&self) -> String {
        tail(&self.log, 30)
    }

    /// SIGTERM, up to ten seconds to exit, then SIGKILL. The child is not reaped before, so
    /// its pid cannot belong to another process.
    fn stop(&mut self) {
        if let Ok(Some(_)) = self.child.try_wait() {
            return;
        }
        let pid = self.child.id();
        let term = Command::new("kill").args(["-TERM", &pid.to_string()]).status();
        if term.is_ok_and(|s| s.success()) {
            let t = Instant::now();
            while t.elapsed() < Duration::from_secs(10) {
                if let Ok(Some(_)) = self.child.try_wait() {
                    eprintln!("slurm-test: stopped {} (pid {pid})", self.name);
                    return;
                }
                sleep(Duration::from_millis(100));
            }
        }
        match self.child.kill().and_then(|()| self.child.wait()) {
            Ok(_) => eprintln!("slurm-test: killed {} (pid {pid})", self.name),
            Err(e) => eprintln!("slurm-test: could not kill {} (pid {pid}): {e}", self.name),
        }
    }
}

/// The cluster: its daemons (stopped on drop) and the jobs submitted to it (cancelled on
/// drop if still queued).
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    host: String,
    programs: Programs,
    daemons: Vec<Daemon>,
    jobs: Vec<String>,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if !self.jobs.is_empty() && self.daemons.len() == 3 {
            let ids = self.jobs.join(",");
            let queued = self.slurm("squeue").args(["-h", "-o", "%i", "-j", &ids]).output();
            if queued.is_ok_and(|o| !o.stdout.is_empty()) {
                eprintln!("slurm-test: cancelling jobs {ids}");
                let _ = self.slurm("scancel").args(ids.split(',')).status();
                let gone = poll(Duration::from_secs(15), || {
                    Ok(self.queue(&ids).is_ok_and(|q| q.trim().is_empty()))
                });
                if !gone.is_ok_and(|g| g) {
                    eprintln!("slurm-test: jobs {ids} still queued after scancel");
                }
            }
        }
        for daemon in self.daemons.iter_mut().rev() {
            daemon.stop();
        }
    }
}

impl Cluster {
    /// Starts munged, slurmctld and slurmd in `dir` and waits until the node is idle.
    fn start(dir: &Path, programs: Programs) -> Result<Self> {
        let host = output(Command::new("hostname").arg("-s"))?.trim().to_string();
        if host.is_empty() {
            bail!("`hostname -s` printed nothing");
        }
        let mut cluster = Cluster {
            dir: dir.to_path_buf(),
            conf: dir.join("slurm.conf"),
            host,
            programs,
            daemons: Vec::new(),
            jobs: Vec::new(),
        };
        let socket = cluster.start_munge()?;
        cluster.write_conf(&socket)?;
        for name in ["slurmctld", "slurmd"] {
            // In the foreground (-D) and without a log file in slurm.conf, each logs to
            // standard error.
            let log = dir.join(format!("{name}.log"));
            let mut command = cluster.slurm(name);
            command.args(["-D", "-f"]).arg(&cluster.conf);
            let daemon = Daemon::spawn(name, &mut command, log)?;
            cluster.daemons.push(daemon);
        }
        let mut state = String::new();
        let idle = poll(STARTUP_TIMEOUT, || {
            for daemon in &mut cluster.daemons {
                daemon.check_alive()?;
            }
            // slurmctld answers only once it listens: until then sinfo fails.
            state = output(cluster.slurm("sinfo").args(["-h", "-o", "%t"]))
                .unwrap_or_else(|e| format!("{e:#}"));
            Ok(state.trim() == "idle")
        })?;
        if !idle {
            let details = format!("sinfo's last answer: {}\n{}", state.trim(), cluster.log_tails());
            return Err(timed_out(
                STARTUP_TIMEOUT,
                "the node to show `idle` in `sinfo -h -o %t` (slurmctld and slurmd up)",
                &details,
            ));
        }
        eprintln!("slurm-test: node {} idle", cluster.host);
        Ok(cluster)
    }

    /// A Slurm command with `SLURM_CONF` pointing at this cluster's configuration.
    fn slurm(&self, name: &str) -> Command {
        let mut command = Command::new(self.programs.get(name));
        command.env("SLURM_CONF", &self.conf);
        command
    }

    /// Makes the munge key if there is none and starts munged on a socket in the scratch
    /// directory; the socket.
    fn start_munge(&mut self) -> Result<PathBuf> {
        let key = Path::new(MUNGE_KEY);
        if !key.exists() {
            eprintln!("slurm-test: no {MUNGE_KEY}: making one");
            fs::create_dir_all("/etc/munge").context("creating /etc/munge")?;
            let mut mungekey = Command::new(self.programs.get("mungekey"));
            status(mungekey.args(["--create", "--keyfile", MUNGE_KEY]))?;
            status(Command::new("chown").args(["munge:munge", MUNGE_KEY]))?;
            fs::set_permissions(key, fs::Permissions::from_mode(0o400))
                .with_context(|| format!("chmod 0400 {MUNGE_KEY}"))?;
        }
        let dir = self.dir.join("munge");
        fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let socket = dir.join("munge.socket");
        let mut command = Command::new(self.programs.get("munged"));
        // Run as root, munged refuses the key the package made (owned by the munge user:
        // `Keyfile is insecure: ... should be owned by UID 0 instead of UID 102`); --force
        // makes that a warning. In the foreground it logs to standard error; its pid file
        // (removed when it exits) and PRNG seed go to the scratch directory, not /run/munge
        // (which the package does not make: `Failed to check PIDfile dir "/run/munge"`) and
        // /var/lib/munge.
        command
            .arg("--foreground")
            .arg("--force")
            .arg(format!("--socket={}", socket.display()))
            .arg(format!("--key-file={MUNGE_KEY}"))
            .arg(format!("--pid-file={}", dir.join("munged.pid").display()))
            .arg(format!("--seed-file={}", dir.join("munged.seed").display()));
        let daemon = Daemon::spawn("munged", &mut command, dir.join("munged.log"))?;
        self.daemons.push(daemon);
        // A credential made and decoded through the socket: munged is up and has the key.
        let mut last = String::new();
        let up = poll(STARTUP_TIMEOUT, || {
            for daemon in &mut self.daemons {
                daemon.check_alive()?;
            }
            match munge_round_trip(&self.programs, &socket) {
                Ok(()) => Ok(true),
                Err(e) => {
                    last = format!("{e:#}");
                    Ok(false)
                }
            }
        })?;
        if !up {
            let details = format!("last error: {last}\n{}", self.log_tails());
            return Err(timed_out(
                STARTUP_TIMEOUT,
                "munged to answer on its socket (`munge -n | unmunge`)",
                &details,
            ));
        }
        Ok(socket)
    }

    /// Writes `slurm.conf` for a one-node cluster on this host.
    fn write_conf(&self, munge_socket: &Path) -> Result<()> {
        let (ctld_port, slurmd_port) = free_ports()?;
        let memory_mb = memory_mb()? / 2;
        let cpus = std::thread::available_parallelism().map_or(2, |n| n.get());
        let d = self.dir.display();
        let host = &self.host;
        let conf = format!(
            "# Written by `cargo xtask slurm-test`: a one-node cluster on localhost.\n\
             ClusterName=ilc-slurm-test\n\
             SlurmctldHost={host}(127.0.0.1)\n\
             SlurmctldPort={ctld_port}\n\
             SlurmdPort={slurmd_port}\n\
             SlurmUser=root\n\
             SlurmdUser=root\n\
             AuthType=auth/munge\n\
             AuthInfo=socket={socket}\n\
             CredType=cred/munge\n\
             ProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\n\
             SelectType=select/cons_tres\n\
             SelectTypeParameters=CR_CPU\n\
             DependencyParameters=kill_invalid_depend\n\
             MinJobAge=3600\n\
             StateSaveLocation={d}/state\n\
             SlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\n\
             SlurmdPidFile={d}/slurmd.pid\n\
             AccountingStorageType=accounting_storage/none\n\
             JobCompType=jobcomp/none\n\
             MailProg=/bin/true\n\
             ReturnToService=2\n\
             MpiDefault=none\n\
             NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={memory_mb} \
             State=UNKNOWN\n\
             PartitionName=ilc Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
            socket = munge_socket.display(),
        );
        for sub in ["state", "spool"] {
            let path = self.dir.join(sub);
            fs::create_dir_all(&path).with_context(|| format!("creating {}", path.display()))?;
        }
        fs::write(&self.conf, conf).with_context(|| format!("writing {}", self.conf.display()))
    }

    fn log_tails(&self) -> String {
        self.daemons.iter().map(Daemon::log_tail).collect::<Vec<_>>().join("\n")
    }

    /// Submits `args` with `sbatch --parsable`; the job id.
    fn sbatch(&mut self, args: &[&str]) -> Result<String> {
        let mut command = self.slurm("sbatch");
        command.arg("--parsable").args(args).current_dir(&self.dir);
        let out = output(&mut command)?;
        // `--parsable` prints `id` or `id;cluster`.
        let id = out.trim().split(';').next().unwrap_or_default().to_string();
        if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
            bail!("{}: no job id in {out:?}", describe(&command));
        }
        self.jobs.push(id.clone());
        Ok(id)
    }

    /// `squeue`'s lines (`id state reason`) for the jobs `ids` (comma-separated) still queued
    /// or running.
    fn queue(&self, ids: &str) -> Result<String> {
        output(self.slurm("squeue").args(["-h", "-o", "%i %T %r", "-j", ids]))
    }

    /// Waits until none of `jobs` (name and id) is queued or running, then fails naming each
    /// job (array task) that did not complete, with the end of its output. The most jobs seen
    /// running at once.
    fn wait_jobs(&self, jobs: &[(&str, &str)], timeout: Duration) -> Result<usize> {
        let ids: Vec<&str> = jobs.iter().map(|(_, id)| *id).collect();
        let ids = ids.join(",");
        let names: Vec<String> = jobs.iter().map(|(n, id)| format!("{n} (job {id})")).collect();
        let names = names.join(" and ");
        let mut queue = String::new();
        let mut most_running = 0;
        let finished = poll(timeout, || {
            queue = self.queue(&ids)?;
            let words = |l: &str| l.split_whitespace().map(str::to_string).collect::<Vec<_>>();
            let jobs: Vec<Vec<String>> = queue.lines().map(words).collect();
            let running = jobs.iter().filter(|w| w.get(1).is_some_and(|s| s == "RUNNING"));
            most_running = most_running.max(running.count());
            // A job whose dependency failed is cancelled (kill_invalid_depend); should it
            // stay, it would wait for ever.
            let never = |w: &Vec<String>| w.get(2).is_some_and(|r| r == "DependencyNeverSatisfied");
            Ok(jobs.iter().all(never))
        })?;
        if !finished {
            let details = format!("squeue shows:\n{queue}\n{}", self.log_tails());
            return Err(timed_out(timeout, &format!("{names} to finish"), &details));
        }
        let mut failures = Vec::new();
        for (name, id) in jobs {
            let records = output(self.slurm("scontrol").args(["-o", "show", "job", id]))?;
            if records.trim().is_empty() {
                bail!("scontrol knows no job {id} ({name})");
            }
            for record in records.lines().filter(|l| !l.trim().is_empty()) {
                let field = |key: &str| {
                    record
                        .split_whitespace()
                        .find_map(|w| w.strip_prefix(key).and_then(|w| w.strip_prefix('=')))
                        .unwrap_or("?")
                };
                let state = field("JobState");
                if state != "COMPLETED" {
                    // An array task is named `<array job>_<task>`, as Slurm writes it.
                    let job = match field("ArrayTaskId") {
                        "?" => field("JobId").to_string(),
                        task => format!("{}_{task}", field("ArrayJobId")),
                    };
                    failures.push(format!(
                        "{name} (job {job}) ended {state} (reason {}, exit code {})\n{}",
                        field("Reason"),
                        field("ExitCode"),
                        tail(Path::new(field("StdOut")), 40)
                    ));
                }
            }
        }
        if !failures.is_empty() {
            bail!("{} Slurm jobs did not complete:\n{}", failures.len(), failures.join("\n"));
        }
        Ok(most_running)
    }

    /// A three-task array, each task sleeping two seconds, and a job that depends on it:
    /// every task's output is its own, two ran at once, and the dependent job ran after.
    fn self_check(&mut self) -> Result<()> {
        let dir = self.dir.join("self-check");
        fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let d = dir.display().to_string();
        let array = self.sbatch(&[
            "--array=0-2",
            "--chdir",
            &d,
            "--output",
            &format!("{d}/slurm-%A_%a.out"),
            "--wrap",
            "sleep 2; echo task $SLURM_ARRAY_TASK_ID on $(hostname -s)",
        ])?;
        let after = self.sbatch(&[
            &format!("--dependency=afterok:{array}"),
            "--chdir",
            &d,
            "--output",
            &format!("{d}/slurm-%j.out"),
            "--wrap",
            "echo after $SLURM_JOB_ID",
        ])?;
        eprintln!("slurm-test: self-check: array job {array}, dependent job {after}");
        let most_running = self.wait_jobs(
            &[("self-check array", &array), ("self-check dependent job", &after)],
            SELF_CHECK_TIMEOUT,
        )?;
        let read = |name: String| {
            let path = dir.join(name);
            fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))
        };
        for task in 0..3 {
            let got = read(format!("slurm-{array}_{task}.out"))?;
            let expected = format!("task {task} on {}\n", self.host);
            if got != expected {
                bail!("self-check: array task {task} wrote {got:?}, expected {expected:?}");
            }
        }
        let got = read(format!("slurm-{after}.out"))?;
        if got != format!("after {after}\n") {
            bail!("self-check: the dependent job {after} wrote {got:?}");
        }
        if most_running < 2 {
            bail!(
                "self-check: at most {most_running} of the array's tasks ran at once, expected \
                 2 (CR_CPU, one CPU each)"
            );
        }
        eprintln!("slurm-test: self-check passed ({most_running} tasks ran at once)");
        Ok(())
    }
}

/// `munge -n` through `socket`, decoded by `unmunge`.
fn munge_round_trip(programs: &Programs, socket: &Path) -> Result<()> {
    let socket = format!("--socket={}", socket.display());
    let credential = output(Command::new(programs.get("munge")).args(["-n", &socket]))?;
    let mut unmunge = Command::new(programs.get("unmunge"))
        .arg(&socket)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .context("could not start unmunge")?;
    if let Some(mut stdin) = unmunge.stdin.take() {
        std::io::Write::write_all(&mut stdin, credential.as_bytes())
            .context("writing to unmunge")?;
    }
    let out = unmunge.wait_with_output().context("running unmunge")?;
    if !out.status.success() {
        bail!("unmunge {socket} failed: {}", String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(())
}

/// Two TCP ports free on every address, for slurmctld and slurmd: Slurm's defaults unless
/// taken.
fn free_ports() -> Result<(u16, u16)> {
    let free = |port: u16| std::net::TcpListener::bind(("0.0.0.0", port)).is_ok();
    (0..20)
        .map(|i| (6817 + 100 * i, 6818 + 100 * i))
        .find(|&(a, b)| free(a) && free(b))
        .context("no free pair of ports for slurmctld and slurmd from 6817/6818 on")
}

/// The machine's memory in MB, from /proc/meminfo.
fn memory_mb() -> Result<u64> {
    let meminfo = fs::read_to_string("/proc/meminfo").context("reading /proc/meminfo")?;
    let kb = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemTotal:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .context("/proc/meminfo: no MemTotal")?;
    Ok(kb / 1024)
}

/// The keys of a campaign file whose values are paths relative to the file.
const PATH_KEYS: [&str; 5] = ["procedure", "file", "plan", "schedule", "bada_dir"];

/// Writes the tiny sweep into `dir`: the default campaign with three flights (its relative
/// paths made absolute) and a sweep of two thrust factors over two seeds; the sweep file.
fn write_tiny_sweep(root: &Path, dir: &Path) -> Result<PathBuf> {
    let source = root.join("fixtures/campaigns/default.toml");
    let text =
        fs::read_to_string(&source).with_context(|| format!("reading {}", source.display()))?;
    let base = source.parent().context("a campaign file without a directory")?;
    let mut table = String::new();
    let mut flights = false;
    let mut lines = Vec::new();
    for line in text.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with('[') {
            table = trimmed.to_string();
        }
        let (key, value) = match trimmed.split_once('=') {
            Some((k, v)) if !trimmed.starts_with('#') => (k.trim(), v.trim()),
            _ => {
                lines.push(line.to_string());
                continue;
            }
        };
        if table.is_empty() && key == "flights" {
            lines.push("flights = 3".into());
            flights = true;
        } else if PATH_KEYS.contains(&key)
            && let Some(path) = value.strip_prefix('"').and_then(|v| v.strip_suffix('"'))
            && !Path::new(path).is_absolute()
        {
            let absolute = base.join(path);
            let absolute = absolute
                .canonicalize()
                .with_context(|| format!("{}: {key} = {value}", source.display()))?;
            let absolute = absolute.to_str().context("a non-UTF-8 fixture path")?;
            let escaped = absolute.replace('\\', "\\\\").replace('"', "\\\"");
            lines.push(format!("{key} = \"{escaped}\""));
        } else {
            lines.push(line.to_string());
        }
    }
    if !flights {
        bail!("{}: no top-level `flights = ...` line to change", source.display());
    }
    let campaign = dir.join("tiny-campaign.toml");
    fs::write(&campaign, lines.join("\n") + "\n")
        .with_context(|| format!("writing {}", campaign.display()))?;
    let sweep = dir.join("tiny.toml");
    fs::write(
        &sweep,
        "# Written by `cargo xtask slurm-test`: 2 thrust factors x 2 seeds of a 3-flight campaign.\n\
         name = \"tiny\"\n\
         campaign = \"tiny-campaign.toml\"\n\
         seeds = 2\n\
         \n\
         [sweep]\n\
         \"truth.thrust_factor\" = [0.97, 1.0]\n",
    )
    .with_context(|| format!("writing {}", sweep.display()))?;
    Ok(sweep)
}

/// Runs `sweep` on this machine and through Slurm and compares the outputs; the wall times
/// of the two runs.
fn run_sweep(cluster: &mut Cluster, ilc: &Path, sweep: &Path) -> Result<(Duration, Duration)> {
    let single = cluster.dir.join("single");
    let clustered = cluster.dir.join("cluster");
    let ilc_sweep = || {
        let mut command = Command::new(ilc);
        command.arg("sweep").arg(sweep).current_dir(&cluster.dir);
        command
    };
    let t = Instant::now();
    status(ilc_sweep().args(["--no-timings", "--quiet", "--out"]).arg(&single))?;
    let single_time = t.elapsed();
    eprintln!("slurm-test: single run {}", seconds(single_time));

    let t = Instant::now();
    status(
        ilc_sweep()
            .args(["--no-timings", "--slurm-script", &SHARDS.to_string(), "--out"])
            .arg(&clustered),
    )?;
    let submit = clustered.join("submit.sh");
    let mut command = Command::new(&submit);
    command.env("SLURM_CONF", &cluster.conf).current_dir(&clustered);
    let printed = output(&mut command)?;
    let job = |word: &str| {
        printed
            .lines()
            .find_map(|l| l.strip_prefix(word).and_then(|l| l.strip_prefix(' ')))
            .map(|id| id.trim().to_string())
            .with_context(|| format!("{}: no `{word} <id>` line in {printed:?}", submit.display()))
    };
    let (array, merge) = (job("array")?, job("merge")?);
    cluster.jobs.extend([array.clone(), merge.clone()]);
    eprintln!("slurm-test: sweep: array job {array}, merge job {merge}");
    cluster.wait_jobs(&[("sweep array", &array), ("merge", &merge)], SWEEP_TIMEOUT)?;
    let cluster_time = t.elapsed();
    eprintln!("slurm-test: cluster run {}", seconds(cluster_time));

    compare(&single, &clustered)?;
    Ok((single_time, cluster_time))
}

/// Fails naming each output that differs between the two runs, with its first differing
/// line.
fn compare(single: &Path, clustered: &Path) -> Result<()> {
    let mut differences = Vec::new();
    for name in OUTPUTS {
        let read = |dir: &Path| {
            let path = dir.join(name);
            fs::read(&path).with_context(|| format!("reading {}", path.display()))
        };
        let (a, b) = (read(single)?, read(clustered)?);
        if a == b {
            continue;
        }
        let (a, b) = (String::from_utf8_lossy(&a), String::from_utf8_lossy(&b));
        let (mut la, mut lb) = (a.lines(), b.lines());
        let mut n = 1;
        loop {
            let (x, y) = (la.next(), lb.next());
            if x.is_none() && y.is_none() {
                differences.push(format!("{name}: the same lines, different line endings"));
                break;
            }
            if x != y {
                let show = |l: Option<&str>| l.map_or("(end of file)".into(), |l| format!("{l:?}"));
                differences.push(format!(
                    "{name} differs from line {n}:\n  single:  {}\n  cluster: {}",
                    show(x),
                    show(y)
                ));
                break;
            }
            n += 1;
        }
    }
    if !differences.is_empty() {
        bail!(
            "the cluster's sweep ({}) differs from the single run ({}):\n{}",
            clustered.display(),
            single.display(),
            differences.join("\n")
        );
    }
    Ok(())
}
