//! `ilc sweep` and `ilc merge`: a sweep run in shards and merged gives the bytes of the run
//! on one machine, each point is the campaign it names, every point flies the same seeds, a
//! killed shard resumes, and bad input is refused before anything is written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::{default_campaign, stderr, write};
use crate::testing::{line_starting, scratch};

/// `ilc ARGS` with `threads` rayon threads.
fn ilc_on(threads: usize, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ilc"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .output()
        .expect("the ilc binary runs")
}

/// A sweep of the default campaign (`flights` flights, three noise-floor flights) over
/// `sweep` (the `[sweep]` table's lines), `seeds` seeds per point.
fn sweep_file(dir: &Path, flights: usize, seeds: usize, sweep: &str) -> PathBuf {
    write(&dir.join("base.toml"), &default_campaign(flights, 3));
    let path = dir.join("sweep.toml");
    write(
        &path,
        &format!(
            "name = \"tiny\"\ncampaign = \"base.toml\"\nseeds = {seeds}\n\n[sweep]\n{sweep}\n"
        ),
    );
    path
}

fn s(path: &Path) -> &str {
    path.to_str().expect("utf-8")
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("readable")).expect("JSON")
}

const TWO_BY_TWO: &str =
    "\"truth.thrust_factor\" = [0.97, 1.0]\n\"truth.drag_factor\" = [1.0, 1.03]";

#[test]
fn three_shards_merged_are_the_bytes_of_the_run_on_one_machine() {
    let dir = scratch("sweep-shards");
    let sweep = sweep_file(&dir, 3, 2, TWO_BY_TWO);
    let (single, cluster) = (dir.join("single"), dir.join("cluster"));
    let out = ilc_on(1, &["sweep", s(&sweep), "--out", s(&single), "--no-timings", "--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!single.join("checkpoint").exists(), "a finished sweep leaves no checkpoint");
    for i in 0..3 {
        let shard = format!("{i}/3");
        let args = [
            "sweep",
            s(&sweep),
            "--shard",
            &shard,
            "--out",
            s(&cluster),
            "--no-timings",
            "--quiet",
        ];
        let out = ilc_on(2, &args);
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(cluster.join(format!("shard-{i}-of-3/shard.json")).exists());
        assert!(!cluster.join("sweep.csv").exists(), "a shard writes only its own results");
    }
    let out = ilc_on(1, &["merge", s(&cluster)]);
    assert!(out.status.success(), "{}", stderr(&out));
    for file in ["sweep.csv", "sweep.json", "sweep.svg"] {
        let (a, b) = (
            std::fs::read(single.join(file)).expect(file),
            std::fs::read(cluster.join(file)).expect(file),
        );
        assert!(a == b, "{file}: the merged shards differ from the run on one machine");
    }
    // A second merge does not replace the outputs silently.
    let again = ilc_on(1, &["merge", s(&cluster)]);
    assert!(!again.status.success() && stderr(&again).contains("--force"), "{}", stderr(&again));

    // The outputs: four points in the file's order, the last key fastest.
    let csv = std::fs::read_to_string(single.join("sweep.csv")).expect("sweep.csv");
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(&rows[0][..4], ["point", "truth.thrust_factor", "truth.drag_factor", "seeds"]);
    assert_eq!(rows.len(), 5);
    let values: Vec<(&str, &str)> = rows[1..].iter().map(|r| (r[1], r[2])).collect();
    assert_eq!(values, [("0.97", "1.0"), ("0.97", "1.03"), ("1.0", "1.0"), ("1.0", "1.03")]);
    assert!(rows[0].contains(&"e_w_mean_3") && rows[0].contains(&"converged_from_flight"));
    let summary = json(&single.join("sweep.json"));
    let points = summary["points"].as_array().expect("points");
    assert_eq!(points.len(), 4);
    // Common random numbers: the noise floor, the nominal aircraft under the noise of the
    // same seeds, is the same number at every point, whatever its truth.
    let floors: Vec<&serde_json::Value> =
        points.iter().map(|p| &p["monte_carlo"]["noise_floor"]).collect();
    assert!(floors.iter().all(|f| *f == floors[0]), "{floors:?}");
    assert!(points.iter().all(|p| p["monte_carlo"]["flights"][0]["update_ms"].is_null()));

    // Each point is the campaign it names: point 2 (thrust 1.0, drag 1.0) against
    // `ilc campaign` of the base file edited by hand, with the same seeds.
    let campaign = dir.join("point2.toml");
    let text = default_campaign(3, 3);
    let edited = text.replacen("thrust_factor = 0.97", "thrust_factor = 1.0", 1).replacen(
        "drag_factor = 1.03",
        "drag_factor = 1.0",
        1,
    );
    assert!(
        edited != text && edited.contains("thrust_factor = 1.0\ndrag_factor = 1.0"),
        "the default truth moved"
    );
    write(&campaign, &edited);
    let out = ilc_on(
        2,
        &[
            "campaign",
            s(&campaign),
            "--seeds",
            "2",
            "--out",
            s(&dir.join("point2")),
            "--no-timings",
            "--quiet",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let alone = json(&dir.join("point2/summary.json"));
    assert_eq!(
        points[2]["values"],
        serde_json::json!({"truth.thrust_factor": 1.0, "truth.drag_factor": 1.0})
    );
    for key in ["flights", "noise_floor", "achievable_floor"] {
        assert_eq!(points[2]["monte_carlo"][key], alone["monte_carlo"][key], "{key}");
    }
    // The points differ by their truth: no two have the same last flight.
    let last: Vec<f64> = points
        .iter()
        .map(|p| p["monte_carlo"]["flights"][2]["weighted_error"]["mean"].as_f64().expect("e_w"))
        .collect();
    for i in 0..4 {
        for j in i + 1..4 {
            assert_ne!(last[i], last[j], "points {i} and {j}: {last:?}");
        }
    }
}

#[test]
fn shards_run_from_other_directories_merge_but_shards_with_other_options_do_not() {
    let dir = scratch("sweep-paths");
    let sweep = sweep_file(&dir, 2, 2, "\"truth.thrust_factor\" = [0.97, 1.0]");
    let (single, cluster) = (dir.join("single"), dir.join("cluster"));
    let out = ilc_on(1, &["sweep", s(&sweep), "--out", s(&single), "--no-timings", "--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    // Shard 0 named relative to its working directory, shard 1 by its absolute path.
    let relative = Command::new(env!("CARGO_BIN_EXE_ilc"))
        .current_dir(&dir)
        .args([
            "sweep",
            "sweep.toml",
            "--shard",
            "0/2",
            "--out",
            "cluster",
            "--no-timings",
            "--quiet",
        ])
        .output()
        .expect("runs");
    assert!(relative.status.success(), "{}", stderr(&relative));
    let out = ilc_on(
        1,
        &["sweep", s(&sweep), "--shard", "1/2", "--out", s(&cluster), "--no-timings", "--quiet"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let out = ilc_on(1, &["merge", s(&cluster)]);
    assert!(out.status.success(), "{}", stderr(&out));
    for file in ["sweep.csv", "sweep.json", "sweep.svg"] {
        assert!(
            std::fs::read(single.join(file)).expect(file)
                == std::fs::read(cluster.join(file)).expect(file),
            "{file}"
        );
    }
    // Shard 1 again with update timings: the merge names the option.
    let timed = dir.join("timed");
    for (shard, timings) in [("0/2", false), ("1/2", true)] {
        let mut args = vec!["sweep", s(&sweep), "--shard", shard, "--out", s(&timed), "--quiet"];
        if !timings {
            args.push("--no-timings");
        }
        let out = ilc_on(1, &args);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let out = ilc_on(1, &["merge", s(&timed)]);
    assert!(!out.status.success() && stderr(&out).contains("--no-timings"), "{}", stderr(&out));
}

/// Starts `args` and kills it (SIGKILL) once `out` holds `results` finished campaigns;
/// returns whether it was killed before it finished.
fn run_and_kill(args: &[&str], out: &Path, results: usize) -> bool {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ilc"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the ilc binary starts");
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        if let Some(status) = child.try_wait().expect("waitable") {
            assert!(status.success(), "the sweep failed before it was killed");
            return false;
        }
        let finished = std::fs::read_dir(out.join("checkpoint")).map_or(0, |entries| {
            entries
                .filter(|e| {
                    e.as_ref().is_ok_and(|e| e.file_name().to_string_lossy().starts_with("result_"))
                })
                .count()
        });
        if finished >= results {
            child.kill().expect("SIGKILL");
            let _ = child.wait();
            return true;
        }
        assert!(Instant::now() < deadline, "no finished campaign within the deadline");
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn a_killed_shard_resumes_to_the_results_of_an_uninterrupted_one() {
    let dir = scratch("sweep-resume");
    let sweep = sweep_file(&dir, 4, 3, "\"truth.thrust_factor\" = [0.97, 1.0]");
    let (whole, killed) = (dir.join("whole"), dir.join("killed"));
    let args = |out: &Path| -> Vec<String> {
        ["sweep", s(&sweep), "--shard", "0/2", "--out", s(out), "--no-timings", "--quiet"]
            .map(String::from)
            .to_vec()
    };
    let whole_args = args(&whole);
    let out = ilc_on(2, &whole_args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(out.status.success(), "{}", stderr(&out));
    let killed_args = args(&killed);
    let killed_args: Vec<&str> = killed_args.iter().map(String::as_str).collect();
    let was_killed = run_and_kill(&killed_args, &killed.join("shard-0-of-2"), 1);
    if was_killed {
        assert!(!killed.join("shard-0-of-2/shard.json").exists(), "a killed shard has no results");
        let again = ilc_on(2, &killed_args);
        assert!(
            !again.status.success() && stderr(&again).contains("--resume"),
            "{}",
            stderr(&again)
        );
    }
    let mut resume = killed_args.clone();
    resume.push("--resume");
    if was_killed {
        let out = ilc_on(2, &resume);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let file = "shard-0-of-2/shard.json";
    assert!(
        std::fs::read(whole.join(file)).expect("whole")
            == std::fs::read(killed.join(file)).expect("resumed")
    );
    assert!(
        !killed.join("shard-0-of-2/checkpoint").exists(),
        "a finished shard leaves no checkpoint"
    );
    let done = ilc_on(2, &resume);
    assert!(!done.status.success() && stderr(&done).contains("no checkpoint"), "{}", stderr(&done));
}

#[test]
fn bad_sweeps_and_shards_are_refused_before_anything_is_written() {
    let dir = scratch("sweep-refused");
    let out_dir = dir.join("out");
    // A value the true aircraft's mass limits refuse, at its line in the sweep file.
    let sweep = sweep_file(&dir, 3, 2, "\"truth.mass_offset_kg\" = [0.0,\n  40000.0]");
    let text = std::fs::read_to_string(&sweep).expect("sweep");
    let out = ilc_on(1, &["sweep", s(&sweep), "--out", s(&out_dir)]);
    let line = line_starting(&text, "40000.0]");
    let prefix =
        format!("error: {}:{line}: sweep.\"truth.mass_offset_kg\"[1]: 40000: ", sweep.display());
    assert!(!out.status.success() && stderr(&out).starts_with(&prefix), "{}", stderr(&out));
    assert!(!out_dir.exists(), "nothing written");
    // Shard indices out of range, and more shards than campaigns.
    let sweep = sweep_file(&dir, 3, 2, "\"truth.thrust_factor\" = [0.97, 1.0]");
    for (args, fragment) in [
        (
            vec!["--shard", "4/4"],
            "--shard 4/4: the shard index 4 is out of range: expected I from 0 to 3",
        ),
        (vec!["--shard", "x"], "expected I/N"),
        (vec!["--slurm-script", "5"], "more shards than the sweep's 4 campaigns"),
        (vec!["--shard", "0/2", "--slurm-script", "2"], "without --shard"),
        (vec!["--resume"], "no checkpoint to resume"),
    ] {
        let mut all = vec!["sweep", s(&sweep), "--out", s(&out_dir)];
        all.extend(args);
        let out = ilc_on(1, &all);
        assert!(
            !out.status.success() && stderr(&out).contains(fragment),
            "{all:?}: {}",
            stderr(&out)
        );
        assert!(!out_dir.join("sweep.csv").exists() && !out_dir.join("sweep.sbatch").exists());
    }
    // A directory without shards.
    std::fs::create_dir_all(&out_dir).expect("dir");
    let out = ilc_on(1, &["merge", s(&out_dir)]);
    assert!(
        !out.status.success() && stderr(&out).contains("no shard.json in it"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn slurm_scripts_run_an_array_of_shards_and_then_their_merge() {
    let dir = scratch("sweep-slurm");
    let sweep = sweep_file(&dir, 3, 2, "\"truth.thrust_factor\" = [0.97, 1.0]");
    let out_dir = dir.join("cluster");
    let args = ["sweep", s(&sweep), "--slurm-script", "3", "--out", s(&out_dir), "--no-timings"];
    let out = ilc_on(1, &args);
    assert!(out.status.success(), "{}", stderr(&out));
    let read = |name: &str| std::fs::read_to_string(out_dir.join(name)).expect(name);
    let (array, merge, submit) = (read("sweep.sbatch"), read("merge.sbatch"), read("submit.sh"));
    let out_abs = std::fs::canonicalize(&out_dir).expect("absolute");
    assert!(array.contains("#SBATCH --array=0-2\n"), "{array}");
    assert!(array.contains("RAYON_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-1}\""), "{array}");
    assert!(
        array.contains("--shard \"${SLURM_ARRAY_TASK_ID}/3\"") && array.contains("--no-timings"),
        "{array}"
    );
    for i in 0..3 {
        assert!(merge.contains(&format!("'{}/shard-{i}-of-3'", out_abs.display())), "{merge}");
    }
    assert!(submit.contains("--dependency=afterok:\"$array\""), "{submit}");
    assert!(out_dir.join("logs").is_dir(), "sbatch writes the logs into an existing directory");
    // The scripts are shell that parses.
    for name in ["sweep.sbatch", "merge.sbatch"] {
        let status = Command::new("bash").arg("-n").arg(out_dir.join(name)).status().expect("bash");
        assert!(status.success(), "{name}");
    }
    let status = Command::new("sh").arg("-n").arg(out_dir.join("submit.sh")).status().expect("sh");
    assert!(status.success());
    let again = ilc_on(1, &args);
    assert!(!again.status.success() && stderr(&again).contains("--force"), "{}", stderr(&again));

    // The scripts run as Slurm would run them, task by task, then the merge: the bytes of
    // the run on one machine.
    let task = |script: &str, i: usize| {
        Command::new("bash")
            .arg(out_dir.join(script))
            .env("SLURM_ARRAY_TASK_ID", i.to_string())
            .env("SLURM_CPUS_PER_TASK", "1")
            .output()
            .expect("bash")
    };
    for i in 0..3 {
        let out = task("sweep.sbatch", i);
        assert!(out.status.success(), "task {i}: {}", stderr(&out));
    }
    // A task run again after its shard finished says so and succeeds.
    let out = task("sweep.sbatch", 1);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("shard 1/3 has finished"));
    let out = task("merge.sbatch", 0);
    assert!(out.status.success(), "{}", stderr(&out));
    let single = dir.join("single");
    let out = ilc_on(1, &["sweep", s(&sweep), "--out", s(&single), "--no-timings", "--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    for file in ["sweep.csv", "sweep.json", "sweep.svg"] {
        assert!(
            std::fs::read(single.join(file)).expect(file)
                == std::fs::read(out_dir.join(file)).expect(file),
            "{file}"
        );
    }
}
