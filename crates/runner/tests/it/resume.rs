//! Interrupted and repeated campaigns: a campaign killed with SIGKILL and resumed ends with
//! the outputs of an uninterrupted run, byte for byte, and the same seed gives the same bytes
//! on one and two threads.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{default_campaign, stderr};
use crate::testing::scratch;

fn ilc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ilc"))
}

/// The default campaign with `flights` flights and three noise-floor flights, and a gate
/// state that varies, so that each aircraft's update at its gate (after a resume too) uses
/// its own measured initial deviation.
fn campaign_file(dir: &Path, flights: usize) -> PathBuf {
    campaign_file_with(dir, flights, "")
}

/// [`campaign_file`] with `learning` added to its `[learning]` table.
fn campaign_file_with(dir: &Path, flights: usize, learning: &str) -> PathBuf {
    let path = dir.join("campaign.toml");
    let text = default_campaign(flights, 3)
        .replace(
            "wind_scale_std = 0.05",
            "wind_scale_std = 0.05\ninitial_state_std = [2.5, 0.005, 300.0, 30.0, 300.0]",
        )
        .replace("alpha = 0.001", &format!("alpha = 0.001{learning}"));
    // The default campaign pins the paper's linearisation, which `learning` may set instead.
    let text = if learning.contains("linearization") {
        text.replacen("linearization = \"reference\"\n", "", 1)
    } else {
        text
    };
    assert!(text.contains("initial_state_std"), "the default campaign's noise table moved");
    assert!(text.contains(learning), "the default campaign's learning table moved");
    std::fs::write(&path, text).expect("write the campaign");
    path
}

/// Every file under `dir`, by relative path, with its bytes.
fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, into: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for entry in std::fs::read_dir(dir).expect("readable") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                walk(root, &path, into);
            } else {
                let bytes = std::fs::read(&path).expect("readable");
                into.insert(path.strip_prefix(root).expect("inside").to_path_buf(), bytes);
            }
        }
    }
    let mut all = BTreeMap::new();
    walk(dir, dir, &mut all);
    all
}

fn assert_same_files(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>(), "file sets differ");
    for (name, bytes) in &fa {
        assert!(bytes == &fb[name], "{} differs", name.display());
    }
}

/// Completed flights in campaign `i`'s checkpoint (0 while there is none).
fn checkpointed_flights(out: &Path, i: usize) -> usize {
    let path = out.join("checkpoint").join(format!("campaign_{i}.json"));
    std::fs::read_to_string(path)
        .ok()
        .and_then(|text| serde_json::from_str::<serde_json::Value>(&text).ok())
        .and_then(|json| json["body"]["flights"].as_u64().map(|j| j as usize))
        .unwrap_or(0)
}

/// Starts the campaign and kills it (SIGKILL) once campaign 0 has checkpointed `flights`
/// flights; returns whether it was killed before it finished.
fn run_and_kill(args: &[&str], out: &Path, flights: usize) -> bool {
    let mut child = ilc()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the ilc binary starts");
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        if let Some(status) = child.try_wait().expect("waitable") {
            let mut message = String::new();
            if let Some(mut err) = child.stderr.take() {
                let _ = std::io::Read::read_to_string(&mut err, &mut message);
            }
            assert!(status.success(), "the campaign failed before it was killed: {message}");
            return false;
        }
        if checkpointed_flights(out, 0) >= flights {
            child.kill().expect("SIGKILL");
            let _ = child.wait();
            return true;
        }
        assert!(Instant::now() < deadline, "no checkpoint within the deadline");
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn a_killed_campaign_resumes_to_the_outputs_of_an_uninterrupted_one() {
    killed_and_resumed("resume-kill", "");
}

#[test]
fn a_killed_campaign_that_identifies_its_thrust_effectiveness_resumes_too() {
    // Its checkpoints carry the fit and rebuild the model it chose.
    killed_and_resumed("resume-kill-identified", "\nthrust_effectiveness = \"identified\"");
}

#[test]
fn a_killed_campaign_that_re_linearises_its_model_resumes_too() {
    // Its checkpoints carry the trajectory the model is linearised along (with the
    // identified effectiveness on top, the two rebuilt into one model).
    killed_and_resumed(
        "resume-kill-relinearized",
        "\nlinearization = \"estimated\"\nthrust_effectiveness = \"identified\"",
    );
}

/// Runs the campaign of [`campaign_file_with`] whole and killed twice and resumed.
fn killed_and_resumed(name: &str, learning: &str) {
    let dir = scratch(name);
    let config = campaign_file_with(&dir, 6, learning);
    killed_and_resumed_file(&dir, &config);
}

#[test]
fn a_killed_stream_resumes_to_the_outputs_of_an_uninterrupted_one() {
    // Each learner of each campaign checkpoints as a campaign; the plans (each warm from the
    // one of its type before it nearest in mass) are planned again, to the same references.
    // Two types: the transfer learner's estimate holds a force error per type.
    let dir = scratch("resume-kill-stream");
    let masses = [62000.0, 60000.0, 66000.0, 74000.0, 56000.0, 68000.0];
    let path = stream_file(&dir, &masses);
    let dummy = crate::common::fixtures().join("bada3/dummy");
    let plan = crate::common::fixtures().join("plans/j2m-pinar1u-margin.toml");
    let types = format!(
        "codes = [\"A320\", \"J2M\", \"A320\", \"A320\", \"J2M\", \"A320\"]\n\n\
         [[stream.types]]\ncode = \"J2M\"\nbada_dir = {:?}\nplan = {:?}\n\n[stream.transfer]",
        dummy.display().to_string(),
        plan.display().to_string()
    );
    let text = std::fs::read_to_string(&path).expect("the stream").replacen(
        "[stream.transfer]",
        &types,
        1,
    );
    std::fs::write(&path, text).expect("write the mixed stream");
    killed_and_resumed_file(&dir, &path);
    let summary = std::fs::read_to_string(dir.join("whole/summary.json")).expect("the summary");
    let summary: serde_json::Value = serde_json::from_str(&summary).expect("JSON");
    assert_eq!(summary["stream"]["aircraft"][4]["code"], "J2M");
    let fleets = &summary["learners"]["transfer"]["estimate"]["fleets"];
    assert_eq!(
        (&fleets[1]["code"], &fleets[1]["aircraft_learned_from"]),
        (&"J2M".into(), &2.into())
    );
}

/// `fixtures/campaigns/stream.toml` with the aircraft of `masses` and two noise-floor flights.
fn stream_file(dir: &Path, masses: &[f64]) -> PathBuf {
    let path = dir.join("stream.toml");
    let listed: Vec<String> = masses.iter().map(|m| format!("{m:.1}")).collect();
    let text = crate::common::fixture_text("campaigns/stream.toml")
        .replacen("flights = 20", &format!("flights = {}", masses.len()), 1)
        .replacen("flights = 20", "flights = 2", 1)
        .replacen(
            "mass_kg = [55000.0, 77000.0]",
            &format!("masses_kg = [{}]", listed.join(", ")),
            1,
        );
    assert!(text.contains("masses_kg") && text.contains("flights = 2\n"), "the fixture moved");
    std::fs::write(&path, text).expect("write the stream");
    path
}

/// Runs `config` with `--seeds 3 --no-timings` on one and on two threads, checks that the
/// two give the same files, and returns their output directories.
fn on_one_and_two_threads(dir: &Path, config: &Path) -> Vec<PathBuf> {
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let out_dir = dir.join(format!("out-{threads}"));
        let out = ilc()
            .args(["campaign", config.to_str().expect("utf-8"), "--out"])
            .arg(&out_dir)
            .args(["--seeds", "3", "--no-timings", "--quiet"])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .expect("runs");
        assert!(out.status.success(), "{}", stderr(&out));
        outs.push(out_dir);
    }
    assert_same_files(&outs[0], &outs[1]);
    outs
}

#[test]
fn a_stream_gives_the_same_bytes_on_one_and_two_threads() {
    let dir = scratch("resume-threads-stream");
    let config = stream_file(&dir, &[64000.0, 72000.0, 58000.0]);
    on_one_and_two_threads(&dir, &config);
}

/// Runs the campaign file `config` whole and killed twice and resumed, and compares every
/// output file.
fn killed_and_resumed_file(dir: &Path, config: &Path) {
    let config = config.to_str().expect("utf-8");
    let (whole, killed) = (dir.join("whole"), dir.join("killed"));
    let common = ["--seeds", "2", "--no-timings", "--quiet"];
    let whole_args: Vec<&str> = ["campaign", config, "--out", whole.to_str().expect("utf-8")]
        .into_iter()
        .chain(common)
        .collect();
    let out = ilc().args(&whole_args).output().expect("runs");
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!whole.join("checkpoint").exists(), "a finished run leaves no checkpoint");

    let killed_args: Vec<&str> = ["campaign", config, "--out", killed.to_str().expect("utf-8")]
        .into_iter()
        .chain(common)
        .collect();
    // Killed after two flights, resumed and killed again after four, resumed to the end.
    assert!(run_and_kill(&killed_args, &killed, 2), "finished before the first kill");
    assert!(!killed.join("summary.json").exists(), "a killed run has no summary");
    let again = ilc().args(&killed_args).output().expect("runs");
    assert!(!again.status.success(), "an interrupted run is not silently restarted");
    assert!(stderr(&again).contains("--resume"), "{}", stderr(&again));

    let mut resume_args = killed_args.clone();
    resume_args.push("--resume");
    let second_kill = run_and_kill(&resume_args, &killed, 4);
    if second_kill {
        assert!(!killed.join("summary.json").exists());
    }
    let out = ilc().args(&resume_args).output().expect("runs");
    assert!(out.status.success(), "{}", stderr(&out));
    assert_same_files(&whole, &killed);
    // A finished run has nothing to resume.
    let done = ilc().args(&resume_args).output().expect("runs");
    assert!(!done.status.success() && stderr(&done).contains("no checkpoint"), "{}", stderr(&done));
}

/// The arguments of `ilc campaign CONFIG --out OUT --quiet`.
fn campaign_args<'a>(config: &'a Path, out: &'a Path) -> [&'a str; 5] {
    ["campaign", config.to_str().expect("utf-8"), "--out", out.to_str().expect("utf-8"), "--quiet"]
}

/// Checks that the run of `args` with `--resume` is refused: its checkpoint is another run's.
fn assert_resume_refused(args: &[&str]) {
    let mut resume = args.to_vec();
    resume.push("--resume");
    let refused = ilc().args(&resume).output().expect("runs");
    assert!(!refused.status.success());
    assert!(stderr(&refused).contains("another run"), "{}", stderr(&refused));
}

#[test]
fn a_checkpoint_of_another_campaign_file_is_not_resumed() {
    let dir = scratch("resume-other");
    let config = campaign_file(&dir, 6);
    let out = dir.join("out");
    let args = campaign_args(&config, &out);
    assert!(run_and_kill(&args, &out, 2), "finished before the kill");
    let text =
        std::fs::read_to_string(&config).expect("config").replace("flights = 6", "flights = 1");
    std::fs::write(&config, text).expect("write");
    assert_resume_refused(&args);
    // --force starts over: the checkpoint is replaced, the run completes.
    let mut force = args.to_vec();
    force.push("--force");
    let over = ilc().args(&force).output().expect("runs");
    assert!(over.status.success(), "{}", stderr(&over));
    assert!(out.join("summary.json").exists() && !out.join("checkpoint").exists());
    // The interrupted run's trajectories (two or three of them) are gone with it.
    let left: Vec<PathBuf> = files(&out.join("trajectories")).into_keys().collect();
    assert_eq!(left, [PathBuf::from("flight_1.csv")]);
}

#[test]
fn a_checkpoint_is_not_resumed_when_the_weather_files_temperature_changed() {
    let dir = scratch("resume-weather");
    // A calm table over PINAR1U, up to the tropopause, whose air is `dt_k` off ISA.
    let table = |dt_k: f64| {
        crate::weather::table_with_t(
            &[(0.0, 0.0, 0.0), (11_000.0, 0.0, 0.0)],
            &[(0.0, 1.0)],
            Some(dt_k),
        )
    };
    let csv = dir.join("weather.csv");
    std::fs::write(&csv, table(5.0)).expect("write");
    let config = campaign_file(&dir, 6);
    let text = std::fs::read_to_string(&config).expect("config");
    let text = format!("{text}\n[truth.weather]\nfile = {:?}\n", csv.display().to_string());
    std::fs::write(&config, text).expect("write");
    let out = dir.join("out");
    let args = campaign_args(&config, &out);
    assert!(run_and_kill(&args, &out, 2), "finished before the kill");
    // The same file and wind, the air a kelvin warmer: another truth.
    std::fs::write(&csv, table(6.0)).expect("write");
    assert_resume_refused(&args);
}

#[test]
fn the_same_seed_gives_the_same_bytes_on_one_and_two_threads() {
    let dir = scratch("resume-threads");
    let config = campaign_file(&dir, 3);
    let outs = on_one_and_two_threads(&dir, &config);
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(outs[0].join("summary.json")).expect("summary"),
    )
    .expect("JSON");
    assert!(summary["flights"][0]["update_ms"].is_null(), "--no-timings leaves update_ms out");
    assert_eq!(summary["monte_carlo"]["seeds"], 3);
}

#[test]
fn force_replaces_the_earlier_run_and_keeps_files_it_did_not_write() {
    let dir = scratch("resume-force");
    let out = dir.join("out");
    let first = campaign_file(&dir, 4);
    let run = |config: &Path, extra: &[&str]| {
        let output = ilc()
            .args(["campaign", config.to_str().expect("utf-8"), "--out"])
            .arg(&out)
            .arg("--quiet")
            .args(extra)
            .output()
            .expect("runs");
        assert!(output.status.success(), "{}", stderr(&output));
    };
    run(&first, &["--seeds", "2"]);
    std::fs::write(out.join("notes.txt"), "mine").expect("write");
    std::fs::write(out.join("trajectories/flight_9.csv"), "mine too").expect("write");
    let second = campaign_file(&dir, 2);
    run(&second, &["--force"]);
    let left: Vec<PathBuf> = files(&out).into_keys().collect();
    let expected: Vec<PathBuf> = [
        "fig3_path.svg",
        "fig4_inputs.svg",
        "fig5_error.svg",
        "fig6_next_reference.svg",
        "fig_map.svg",
        "flights.csv",
        "flights.geojson",
        "notes.txt",
        "summary.json",
        "traffic.csv",
        "trajectories/flight_1.csv",
        "trajectories/flight_2.csv",
        "trajectories/flight_9.csv",
    ]
    .map(PathBuf::from)
    .to_vec();
    assert_eq!(left, expected);
}
