//! The `ilc` binary end to end: `ilc perf` output, its errors, and its file handling.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{
    default_campaign, fixture_campaign, fixture_text, fixtures, ilc, run_campaign, stderr, write,
};
use crate::testing::scratch;

const HEADER: &str = "alt_m,tas_m_s,mass_kg,isa_dev_k\n";

#[test]
fn perf_prints_every_column_in_si_for_the_bundled_a320() {
    let dir = scratch("cli-ok");
    let points = dir.join("points.csv");
    write(&points, &format!("{HEADER}3048,148.5,65000,0\n10000,231,63600,15\n"));
    let out = ilc(&["perf", "--points", points.to_str().expect("utf-8 path")]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            "alt_m,tas_m_s,mass_kg,isa_dev_k,temp_k,pressure_pa,density_kg_m3,sound_speed_m_s,\
             cas_m_s,mach,cl,cd,drag_n,thrust_max_climb_n,fuel_flow_nominal_kg_s,\
             fuel_flow_at_max_climb_kg_s,vstall_cas_m_s,vmin_cas_m_s,vmax_cas_m_s,h_max_m"
        )
    );
    let row: Vec<f64> =
        lines.next().expect("a row").split(',').map(|c| c.parse().expect("a number")).collect();
    assert_eq!(row.len(), 20);
    // Independent checks of a few columns: ISA at 10 000 ft, 250 kt CAS ~ 148.5 m/s TAS,
    // C_L = 2 m g / (rho V^2 S), fuel flow = eta x drag, V_min = 1.3 V_stall.
    assert!((row[4] - 268.338).abs() < 1e-3);
    assert!((row[8] / (1852.0 / 3600.0) - 250.0).abs() < 0.5);
    let cl = 2.0 * 65_000.0 * 9.80665 / (row[6] * 148.5 * 148.5 * 122.6);
    assert!((row[10] - cl).abs() < 1e-12 * cl.max(1.0) * 10.0);
    assert!((row[17] - 1.3 * row[16]).abs() < 1e-9);
    assert!(row[13] > row[12], "max climb thrust exceeds drag");
    assert!(lines.next().is_some() && lines.next().is_none());
}

#[test]
fn a_bad_cell_names_the_row_and_column_and_writes_nothing() {
    let dir = scratch("cli-bad");
    let points = dir.join("points.csv");
    let out_path = dir.join("results.csv");
    write(&points, &format!("{HEADER}3048,148.5,65000,0\n5000,fast,65000,0\n"));
    let out = ilc(&[
        "perf",
        "--points",
        points.to_str().expect("utf-8"),
        "--out",
        out_path.to_str().expect("utf-8"),
    ]);
    assert!(!out.status.success());
    let message = stderr(&out);
    assert!(
        message.contains("points.csv:3: row 2, column tas_m_s: expected a number, found \"fast\""),
        "{message}"
    );
    assert!(!out_path.exists(), "nothing is written when a row fails");
    assert_eq!(std::fs::read_dir(&dir).expect("dir").count(), 1, "no temporary file is left");
}

#[test]
fn out_of_range_values_say_what_was_expected() {
    let dir = scratch("cli-range");
    let points = dir.join("points.csv");
    write(&points, &format!("{HEADER}3048,148.5,90000,0\n"));
    let out = ilc(&["perf", "--points", points.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    let message = stderr(&out);
    assert!(
        message.contains("row 1, column mass_kg: expected a mass within the model's limits [42600, 78000] kg, found 90000"),
        "{message}"
    );
    write(&points, "alt,tas_m_s,mass_kg,isa_dev_k\n1,2,3,4\n");
    let message = stderr(&ilc(&["perf", "--points", points.to_str().expect("utf-8")]));
    assert!(
        message.contains(
            "points.csv:1: expected the header alt_m,tas_m_s,mass_kg,isa_dev_k, found alt,tas_m_s"
        ),
        "{message}"
    );
    write(&points, &format!("{HEADER}3048,148.5,65000\n"));
    let out = ilc(&["perf", "--points", points.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("row 1"), "{}", stderr(&out));
}

#[test]
fn an_existing_output_is_kept_unless_forced() {
    let dir = scratch("cli-force");
    let points = dir.join("points.csv");
    let out_path = dir.join("results.csv");
    write(&points, &format!("{HEADER}3048,148.5,65000,0\n"));
    write(&out_path, "precious\n");
    let args = [
        "perf",
        "--points",
        points.to_str().expect("utf-8"),
        "--out",
        out_path.to_str().expect("utf-8"),
    ];
    let out = ilc(&args);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("exists; pass --force"), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&out_path).expect("kept"), "precious\n");
    let mut forced = args.to_vec();
    forced.push("--force");
    let out = ilc(&forced);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(std::fs::read_to_string(&out_path).expect("written").starts_with("alt_m,"));
}

#[test]
fn a_bada_directory_is_used_when_given_and_its_errors_name_the_file() {
    let dir = scratch("cli-bada");
    let bundled = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/aircraft/open-a320");
    for name in ["A320__.OPF", "A320__.APF", "BADA.GPF", "SYNONYM.NEW"] {
        std::fs::copy(bundled.join(name), dir.join(name)).expect("copy fixture");
    }
    let points = dir.join("points.csv");
    write(&points, &format!("{HEADER}3048,148.5,65000,0\n"));
    let bada = dir.to_str().expect("utf-8");
    let from_dir = ilc(&[
        "perf",
        "--bada-dir",
        bada,
        "--aircraft",
        "A320",
        "--points",
        points.to_str().expect("utf-8"),
    ]);
    let bundled_run = ilc(&["perf", "--points", points.to_str().expect("utf-8")]);
    assert!(from_dir.status.success(), "{}", stderr(&from_dir));
    assert_eq!(from_dir.stdout, bundled_run.stdout, "the directory copy and the bundled set agree");
    // Damage one number of the copy: the error names file, line, columns and field.
    let opf = std::fs::read_to_string(dir.join("A320__.OPF")).expect("read");
    let damaged = opf.replacen(".65000E+02", "x.5000E+02", 1);
    let mass_line = 1 + opf.lines().position(|l| l.contains(".65000E+02")).expect("m_ref");
    write(&dir.join("A320__.OPF"), &damaged);
    let out = ilc(&["perf", "--bada-dir", bada, "--points", points.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    let message = stderr(&out);
    let expected = format!(
        "A320__.OPF:{mass_line}: cols 8-17: expected a number for m_ref, found \"x.5000E+02\""
    );
    assert!(message.contains(&expected), "{message}");
    let unknown = ilc(&[
        "perf",
        "--bada-dir",
        bada,
        "--aircraft",
        "B738",
        "--points",
        points.to_str().expect("utf-8"),
    ]);
    assert!(stderr(&unknown).contains("no aircraft \"B738\""), "{}", stderr(&unknown));
    let no_dir = ilc(&["perf", "--aircraft", "B738", "--points", points.to_str().expect("utf-8")]);
    assert!(stderr(&no_dir).contains("pass --bada-dir"), "{}", stderr(&no_dir));
}

fn pinar1u() -> PathBuf {
    fixtures().join("procedures/LEMD-PINAR1U.toml")
}

#[test]
fn procedure_prints_one_row_per_fix_of_pinar1u() {
    let out = ilc(&["procedure", pinar1u().to_str().expect("utf-8")]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let mut lines = text.lines();
    assert!(lines.next().is_some_and(|l| l.starts_with("PINAR1U LEMD runway 14L: DER")));
    let header: Vec<&str> =
        lines.next().expect("a header").split("  ").filter(|c| !c.is_empty()).collect();
    let header: Vec<&str> = header.iter().map(|c| c.trim()).collect();
    assert_eq!(
        header,
        [
            "fix",
            "lat",
            "lon",
            "leg m",
            "cumulative m",
            "course in",
            "course out",
            "turn",
            "min alt m",
            "max alt m"
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split_whitespace().collect()).collect();
    let names: Vec<&str> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(names, ["MD050", "MD051", "RBO", "PINAR"]);
    let number = |cell: &str| cell.parse::<f64>().expect("a number");
    let mut cumulative = 0.0;
    for row in &rows {
        assert_eq!(row.len(), 10, "{row:?}");
        // The cumulative column adds up the leg column (both printed to 0.1 m).
        assert!((number(row[4]) - (cumulative + number(row[3]))).abs() < 0.11, "{row:?}");
        cumulative = number(row[4]);
    }
    // Runway 14L points about 142.2 deg true; MD050 lies straight ahead.
    assert!((number(rows[0][5]) - 142.2).abs() < 3.0, "{:?}", rows[0]);
    // At or above 2600 ft = 792.48 m; no upper limits; no course out of the last fix.
    assert_eq!((rows[0][8], rows[0][9]), ("792.5", "-"));
    assert_eq!((rows[3][6], rows[3][7]), ("-", "-"));
}

#[test]
fn procedure_json_gives_four_fixes_with_increasing_distances() {
    let out = ilc(&["procedure", pinar1u().to_str().expect("utf-8"), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    assert_eq!(json["name"], "PINAR1U");
    let fixes = json["fixes"].as_array().expect("an array of fixes");
    assert_eq!(fixes.len(), 4);
    let along: Vec<f64> =
        fixes.iter().map(|f| f["along_track_m"].as_f64().expect("a number")).collect();
    assert!(along[0] > 0.0 && along.windows(2).all(|w| w[1] > w[0]), "{along:?}");
    let legs: f64 = fixes.iter().map(|f| f["leg_m"].as_f64().expect("a number")).sum();
    assert!((legs - along[3]).abs() < 1e-6);
    for key in [
        "name",
        "lat_deg",
        "lon_deg",
        "leg_m",
        "along_track_m",
        "course_in_deg",
        "course_out_deg",
        "min_alt_m",
        "max_alt_m",
    ] {
        assert!(fixes.iter().all(|f| f.get(key).is_some()), "{key}");
    }
    assert!(fixes[3]["course_out_deg"].is_null() && fixes[0]["max_alt_m"].is_null());
    assert!(fixes[2]["course_out_deg"].is_number());
    assert!((fixes[0]["min_alt_m"].as_f64().expect("a number") - 792.48).abs() < 1e-9);
}

#[test]
fn a_bad_procedure_file_names_the_file_and_line() {
    let dir = scratch("cli-procedure");
    let text = std::fs::read_to_string(pinar1u()).expect("the fixture");
    let bad = dir.join("bad.toml");
    let damaged = text.replacen("\"40 22 15.4740 N\"", "\"40 62 15.4740 N\"", 1);
    let line = damaged[..damaged.find("40 62").expect("edited")].matches('\n').count() + 1;
    write(&bad, &damaged);
    let out = ilc(&["procedure", bad.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    let message = stderr(&out);
    assert!(
        message.contains(&format!("bad.toml:{line}: fixes[1].lat: minutes must be below 60")),
        "{message}"
    );
    write(&bad, &text.replacen("[[fixes]]", "[[fixes]", 1));
    let out = ilc(&["procedure", bad.to_str().expect("utf-8"), "--json"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("bad.toml:"), "{}", stderr(&out));
    assert!(stderr(&out).contains(": TOML syntax: "), "{}", stderr(&out));
    assert!(out.stdout.is_empty());
    let missing = dir.join("missing.toml");
    let out = ilc(&["procedure", missing.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("missing.toml: cannot read the procedure file"),
        "{}",
        stderr(&out)
    );
}

fn default_plan() -> PathBuf {
    fixtures().join("plans/a320-pinar1u.toml")
}

#[test]
fn plan_writes_the_reference_and_the_report_and_keeps_them_unless_forced() {
    let dir = scratch("cli-plan");
    let out_dir = dir.join("out");
    let config = default_plan();
    let args = ["plan", config.to_str().expect("utf-8"), "--out", out_dir.to_str().expect("utf-8")];
    let out = ilc(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = std::fs::read_to_string(out_dir.join("reference.csv")).expect("reference.csv");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t_s,tas_m_s,gamma_rad,x_m,h_m,mass_kg,thrust_n,cl"));
    let rows: Vec<Vec<f64>> =
        lines.map(|l| l.split(',').map(|c| c.parse().expect("a number")).collect()).collect();
    assert!(rows.len() > 100);
    // Time steps of dt = 2 s; the climb from 1000 m ends near 10000 m.
    assert_eq!(rows[1][0] - rows[0][0], 2.0);
    assert!((rows[0][4] - 1000.0).abs() < 1e-6);
    assert!((rows[rows.len() - 1][4] - 10_000.0).abs() < 100.0, "{:?}", rows.last());
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out_dir.join("plan.json")).expect("plan.json"),
    )
    .expect("JSON");
    for key in
        ["fuel_kg", "time_s", "distance_m", "solve_ms", "kkt_residual", "hamiltonian_max_abs"]
    {
        assert!(report[key].as_f64().is_some_and(f64::is_finite), "{key}: {}", report[key]);
    }
    assert_eq!(report["converged"], true);
    assert!(report["sqp_iterations"].as_u64().is_some());
    let names: Vec<&str> = report["fixes"]
        .as_array()
        .expect("fixes")
        .iter()
        .filter_map(|f| f["name"].as_str())
        .collect();
    assert_eq!(names, ["MD051", "RBO", "PINAR", "MD050"]);
    // A second run without --force keeps the files.
    let again = ilc(&args);
    assert!(!again.status.success());
    assert!(stderr(&again).contains("--force"), "{}", stderr(&again));
}

#[test]
fn a_bad_plan_config_names_the_file_line_and_key_and_writes_nothing() {
    let dir = scratch("cli-plan-bad");
    let text = std::fs::read_to_string(default_plan()).expect("fixture");
    let procedure = fixtures().join("procedures/LEMD-PINAR1U.toml");
    let text = text.replace(
        "procedure = \"../procedures/LEMD-PINAR1U.toml\"",
        &format!("procedure = {:?}", procedure.to_str().expect("utf-8")),
    );
    for (name, edit, expected) in [
        (
            "unknown",
            text.replace("mass_kg = 65000.0", "mass_kg = 65000.0\nmass_t = 65.0"),
            "initial.mass_t",
        ),
        ("negative", text.replace("dt_s = 2.0", "dt_s = -2.0"), "reference.dt_s"),
        ("heavy", text.replace("mass_kg = 65000.0", "mass_kg = 95000.0"), "initial.mass_kg"),
        (
            "unconverged",
            text.replace("intervals = 60", "intervals = 60\nmax_iterations = 2"),
            "did not converge",
        ),
    ] {
        let config = dir.join(format!("{name}.toml"));
        write(&config, &edit);
        let out_dir = dir.join(name);
        let out = ilc(&[
            "plan",
            config.to_str().expect("utf-8"),
            "--out",
            out_dir.to_str().expect("utf-8"),
        ]);
        assert!(!out.status.success(), "{name}");
        let message = stderr(&out);
        assert!(message.contains(expected), "{name}: {message}");
        assert!(!out_dir.join("reference.csv").exists(), "{name}: wrote a reference");
    }
}

/// The default campaign with fewer flights, its paths made absolute.
fn short_campaign(dir: &Path, flights: usize, extra: &str) -> PathBuf {
    let text = default_campaign(flights, 3).replacen(
        &format!("flights = {flights}"),
        &format!("flights = {flights}{extra}"),
        1,
    );
    let path = dir.join("campaign.toml");
    write(&path, &text);
    path
}

#[test]
fn campaign_learns_and_writes_its_outputs_and_keeps_them_unless_forced() {
    let dir = scratch("cli-campaign");
    let config = short_campaign(&dir, 4, "");
    let out_dir = dir.join("out");
    let args =
        ["campaign", config.to_str().expect("utf-8"), "--out", out_dir.to_str().expect("utf-8")];
    let out = ilc(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out_dir.join("summary.json")).expect("summary.json"),
    )
    .expect("JSON");
    let floor = summary["noise_floor"].as_f64().expect("noise floor");
    let flights = summary["flights"].as_array().expect("flights");
    assert_eq!(flights.len(), 4);
    let e: Vec<f64> = flights.iter().map(|f| f["weighted_error"].as_f64().expect("e_w")).collect();
    // The paper's situation: the first aircraft ends far below the plan; learning brings the
    // error down by an order of magnitude within two flights, towards the noise floor.
    assert!(flights[0]["final_alt_error_m"].as_f64().expect("alt") < -1000.0);
    assert!(e[2] < 0.1 * e[0] && e[3] < 0.1 * e[0], "{e:?}");
    assert!(e[3] < 3.0 * floor, "{e:?} against {floor}");
    // The achievable floor: converged, the true aircraft under the same noise (its 3 % thrust
    // deficit made up), so near the noise floor; each flight's ratios to both floors.
    let achievable = summary["achievable_floor"].as_f64().expect("achievable floor");
    assert_eq!(
        summary["achievable_floor_converged"], true,
        "{}",
        summary["achievable_floor_solves"]
    );
    assert!((0.5 * floor..2.0 * floor).contains(&achievable), "{achievable} against {floor}");
    for f in flights {
        let e_w = f["weighted_error"].as_f64().expect("e_w");
        assert_eq!(f["e_w_over_noise_floor"].as_f64(), Some(e_w / floor));
        assert_eq!(f["e_w_over_achievable_floor"].as_f64(), Some(e_w / achievable));
    }
    // The first aircraft flies the plan; each later one the update solved at its gate.
    assert_eq!(flights[0]["update_status"], "none: the first flight flies the plan");
    for f in flights {
        if f["j"] != 1 {
            assert_eq!(f["update_status"], "solved");
        }
        for key in ["fuel_kg", "update_ms"] {
            assert!(f[key].as_f64().is_some_and(f64::is_finite), "{key}");
        }
    }
    let csv = std::fs::read_to_string(out_dir.join("flights.csv")).expect("flights.csv");
    assert_eq!(csv.lines().count(), 5);
    // In feedforward the reference handed to the second aircraft at its gate is Eq. (19)'s
    // prediction: without a gate variation it starts at the planned initial state, is
    // defined at every sample, and is not the plan.
    let (header, rows) = trajectory_table(&out_dir.join("trajectories/flight_2.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let (handed_h, planned_h) = (col("handed_reference_h_m"), col("reference_h_m"));
    assert_eq!(rows[0][handed_h], rows[0][planned_h]);
    assert!(rows.iter().all(|r| r[handed_h].is_finite()));
    assert!(rows.iter().any(|r| r[handed_h] != r[planned_h]));
    // The first aircraft flies the plan, which its trajectory gives as its reference.
    let (header, rows) = trajectory_table(&out_dir.join("trajectories/flight_1.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    assert!(rows.iter().all(|r| r[col("handed_reference_h_m")] == r[col("reference_h_m")]));
    // The input variations are those of the trajectory files' inputs: the applied ones per
    // flight, the planned ones of the reference (the last row has no input).
    let variation = |rows: &[Vec<f64>], c: usize| -> f64 {
        rows[..rows.len() - 1].windows(2).map(|w| (w[1][c] - w[0][c]).abs()).sum()
    };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    let planned = &summary["reference"]["input_variation"];
    for (column, key) in [("reference_thrust_n", "thrust_n"), ("reference_cl", "cl")] {
        let expected = variation(&rows, col(column));
        assert!(close(planned[key].as_f64().expect(key), expected), "{key}: {planned}");
    }
    for f in flights {
        let j = f["j"].as_u64().expect("j");
        let (header, rows) =
            trajectory_table(&out_dir.join(format!("trajectories/flight_{j}.csv")));
        let col = |name: &str| header.iter().position(|h| h == name).expect(name);
        for (column, key) in [("thrust_n", "thrust_n"), ("cl", "cl")] {
            let got = f["input_variation"][key].as_f64().expect(key);
            assert!(close(got, variation(&rows, col(column))), "flight {j} {key}: {got}");
        }
    }
    for j in 1..=4 {
        assert!(out_dir.join(format!("trajectories/flight_{j}.csv")).exists());
    }
    let again = ilc(&args);
    assert!(!again.status.success());
    assert!(stderr(&again).contains("--force"), "{}", stderr(&again));
}

#[test]
fn a_bad_campaign_names_the_file_and_key_and_writes_nothing() {
    let dir = scratch("cli-campaign-bad");
    for (name, extra, expected) in [
        ("unknown", "\nflightz = 3", "flightz"),
        ("norm", "", "learning.norm"),
        ("zero", "", "flights"),
    ] {
        let case = dir.join(name);
        std::fs::create_dir_all(&case).expect("dir");
        let config = short_campaign(&case, 2, extra);
        let text = std::fs::read_to_string(&config).expect("config");
        let text = match name {
            "norm" => text.replace("norm = \"l2\"", "norm = \"l3\""),
            "zero" => text.replacen("flights = 2", "flights = 0", 1),
            _ => text,
        };
        write(&config, &text);
        let out_dir = case.join("out");
        let out = run_campaign(&config, &out_dir, &[]);
        assert!(!out.status.success(), "{name}");
        let message = stderr(&out);
        assert!(
            message.contains("campaign.toml") && message.contains(expected),
            "{name}: {message}"
        );
        assert!(!out_dir.join("summary.json").exists(), "{name}");
    }
}

#[test]
fn the_true_aircraft_flies_its_own_bada_data_set_with_its_own_limits() {
    let dir = scratch("cli-campaign-truth-aircraft");
    let run = |name: &str, truth_aircraft: &str, offset_kg: f64| {
        let case = dir.join(name);
        std::fs::create_dir_all(&case).expect("dir");
        let config = short_campaign(&case, 2, "");
        let text = std::fs::read_to_string(&config)
            .expect("config")
            .replace("mass_offset_kg = 1000.0", &format!("mass_offset_kg = {offset_kg:?}"))
            .replace("\n[noise]", &format!("\n{truth_aircraft}\n[noise]"));
        write(&config, &text);
        let out_dir = case.join("out");
        let out = run_campaign(&config, &out_dir, &["--no-timings"]);
        (out, out_dir)
    };
    // A BADA directory that holds the bundled data set flies exactly the bundled truth.
    let bundled = fixtures().join("aircraft/open-a320");
    let (out, same_dir) = run("bundled", "", 1000.0);
    assert!(out.status.success(), "{}", stderr(&out));
    let copy = format!(
        "[truth.aircraft]\nbada_dir = {:?}\ncode = \"A320\"\n",
        bundled.display().to_string()
    );
    let (out, copy_dir) = run("copy", &copy, 1000.0);
    assert!(out.status.success(), "{}", stderr(&out));
    let flights = |d: &Path| summary_without_timings(d)["flights"].clone();
    assert_eq!(flights(&copy_dir), flights(&same_dir));
    // The DUMMY J2M___ is another aircraft: the first flight differs, and its own mass limit
    // (68 t) applies to the true mass, where the learner's A320 would allow 78 t.
    let dummy = format!(
        "[truth.aircraft]\nbada_dir = {:?}\ncode = \"A320\"\n",
        fixtures().join("bada3/dummy").display().to_string()
    );
    let (out, dummy_dir) = run("dummy", &dummy, 1000.0);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_ne!(flights(&dummy_dir)[0], flights(&same_dir)[0]);
    let (out, heavy_dir) = run("dummy-heavy", &dummy, 4000.0);
    assert!(!out.status.success());
    let message = stderr(&out);
    assert!(
        message.contains("truth.mass_offset_kg")
            && message
                .contains("69000.0 kg lies outside the mass limits [34820, 68000] kg of the true aircraft J2M___; expected an offset in [-30180.0, 3000.0] kg"),
        "{message}"
    );
    assert!(!heavy_dir.join("summary.json").exists());
    let (out, _) = run("a320-heavy", "", 4000.0);
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn envelope_events_are_objects_and_flights_csv_counts_them_per_limit() {
    let dir = scratch("cli-campaign-events");
    let config = short_campaign(&dir, 3, "");
    let out_dir = dir.join("out");
    let out = run_campaign(&config, &out_dir, &["--no-timings"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = summary_without_timings(&out_dir);
    let csv = std::fs::read_to_string(out_dir.join("flights.csv")).expect("flights.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    // The limits of Eq. (22), as ilc-envelope keys them.
    let keys = ilc_envelope::KEYS;
    let mut total = 0;
    for (flight, line) in summary["flights"].as_array().expect("flights").iter().zip(lines) {
        // The `stopped` cell is empty here, so the row splits on its commas.
        let cells: Vec<&str> = line.split(',').collect();
        let events = flight["envelope_events"].as_array().expect("events");
        total += events.len();
        for e in events {
            let (first, worst, last) = (
                e["first_sample"].as_u64().expect("first"),
                e["worst_sample"].as_u64().expect("worst"),
                e["last_sample"].as_u64().expect("last"),
            );
            assert!(first <= worst && worst <= last, "{e}");
            assert!(e["worst_excess"].as_f64().expect("excess") > 0.0, "{e}");
            assert!(keys.contains(&e["limit"].as_str().expect("limit")), "{e}");
        }
        let column = |name: &str| {
            cells[header
                .iter()
                .position(|h| *h == name)
                .unwrap_or_else(|| panic!("no column {name}"))]
        };
        assert_eq!(column("envelope_events"), events.len().to_string());
        for (kind, limit) in keys
            .iter()
            .map(|k| ("exceeded", *k))
            .chain([("saturated", "thrust_max"), ("saturated", "thrust_idle")])
        {
            let count = events.iter().filter(|e| e["kind"] == kind && e["limit"] == limit).count();
            assert_eq!(column(&format!("{kind}_{limit}")), count.to_string(), "{kind} {limit}");
        }
    }
    // The default campaign's learned flights do push the true aircraft past some limits.
    assert!(total > 0, "no events in {summary}");
}

fn summary_without_timings(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    let mut summary: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    for f in summary["flights"].as_array_mut().expect("flights") {
        f.as_object_mut().expect("object").remove("update_ms");
    }
    if let Some(mc) = summary.get_mut("monte_carlo") {
        for f in mc["flights"].as_array_mut().expect("flights") {
            f.as_object_mut().expect("object").remove("update_ms");
        }
    }
    summary
}

#[test]
fn a_monte_carlo_campaign_gives_the_same_numbers_on_one_and_two_threads() {
    let dir = scratch("cli-campaign-threads");
    let config = short_campaign(&dir, 2, "");
    let mut summaries = Vec::new();
    for threads in ["1", "2"] {
        let out_dir = dir.join(format!("out-{threads}"));
        let out = Command::new(env!("CARGO_BIN_EXE_ilc"))
            .args(["campaign", config.to_str().expect("utf-8"), "--out"])
            .arg(&out_dir)
            .args(["--seeds", "3", "--quiet"])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .expect("runs");
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(
            out_dir.join("monte_carlo.csv").exists()
                && out_dir.join("fig5_error_bands.svg").exists()
        );
        summaries.push(summary_without_timings(&out_dir));
    }
    assert_eq!(summaries[0], summaries[1]);
    assert_eq!(summaries[0]["monte_carlo"]["seeds"], 3);
}

#[test]
fn a_campaign_plans_its_reference_from_a_planner_configuration() {
    let dir = scratch("cli-campaign-plan");
    let config = short_campaign(&dir, 1, "");
    let text = std::fs::read_to_string(&config).expect("config");
    let planned = text
        .replace("file = ", "plan = ")
        .replace("references/a320-pinar1u-margin.json", "plans/a320-pinar1u-margin.toml");
    let plan_config = dir.join("planned.toml");
    write(&plan_config, &planned);
    let (from_file, from_plan) = (dir.join("file"), dir.join("plan"));
    for (config, out_dir) in [(&config, &from_file), (&plan_config, &from_plan)] {
        let out = run_campaign(config, out_dir, &[]);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let e = |d: &Path| {
        summary_without_timings(d)["flights"][0]["weighted_error"].as_f64().expect("e_w")
    };
    // The committed reference is this plan (checked to 1e-6 by `cargo xtask fixtures --check`).
    assert!(
        (e(&from_file) - e(&from_plan)).abs() <= 1e-6 * e(&from_file),
        "{} vs {}",
        e(&from_file),
        e(&from_plan)
    );
    let both = planned.replace("plan = ", "file = \"x.json\"\nplan = ");
    write(&plan_config, &both);
    let out = run_campaign(&plan_config, &dir.join("both"), &[]);
    assert!(!out.status.success() && stderr(&out).contains("exactly one of"), "{}", stderr(&out));
}

#[test]
fn a_reference_mode_campaign_learns_on_top_of_the_tracking_controller() {
    let dir = scratch("cli-campaign-reference");
    let text = fixture_text("campaigns/reference.toml")
        .replace("flights = 10", "flights = 3")
        .replace("flights = 20", "flights = 2");
    let config = dir.join("campaign.toml");
    write(&config, &text);
    let out_dir = dir.join("out");
    let out = run_campaign(&config, &out_dir, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = summary_without_timings(&out_dir);
    assert_eq!(summary["flight_mode"], "reference");
    let e: Vec<f64> = summary["flights"]
        .as_array()
        .expect("flights")
        .iter()
        .map(|f| f["weighted_error"].as_f64().expect("e_w"))
        .collect();
    // The controller alone keeps the first flight near the plan; the learned reference
    // lowers the error further (the regression curve holds the exact values).
    assert!(e[0] < 100.0 && e[2] < e[0], "{e:?}");
    // The second trajectory gives the reference its aircraft's controller tracked, handed to
    // it at its gate, x* + r~ at k = 0..N-1, with no value at N: not the planned x* (r~ is
    // not zero after a learning step, also at k = 0) and not a prediction of the states.
    let (header, rows) = trajectory_table(&out_dir.join("trajectories/flight_2.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let (next_h, planned_h) = (col("handed_reference_h_m"), col("reference_h_m"));
    let last = rows.last().expect("rows");
    assert!(last[next_h].is_nan() && last[col("handed_reference_tas_m_s")].is_nan(), "{last:?}");
    assert!(rows[..rows.len() - 1].iter().all(|r| r[next_h].is_finite()));
    let moved = rows[..rows.len() - 1].iter().filter(|r| r[next_h] != r[planned_h]).count();
    assert!(moved > rows.len() / 2, "only {moved} of {} samples moved", rows.len());
}

/// A trajectory CSV: its header and its rows of numbers (`NaN` where a cell says so).
fn trajectory_table(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("trajectory");
    let mut lines = text.lines();
    let header = lines.next().expect("header").split(',').map(str::to_string).collect();
    let rows =
        lines.map(|l| l.split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect()).collect();
    (header, rows)
}

/// The flights of summary.json of the default campaign with `flights` flights, one
/// noise-floor flight and no non-repetitive noise, `learning` added to its `[learning]`
/// table, run in `dir` under `name`.
fn noise_free_flights(
    dir: &Path,
    flights: usize,
    learning: &str,
    name: &str,
) -> Vec<serde_json::Value> {
    noise_free_flights_of("default", dir, flights, learning, name)
}

/// [`noise_free_flights`] of the campaign `fixtures/campaigns/<scenario>.toml`.
fn noise_free_flights_of(
    scenario: &str,
    dir: &Path,
    flights: usize,
    learning: &str,
    name: &str,
) -> Vec<serde_json::Value> {
    let text = fixture_campaign(scenario, flights, 1);
    let start = text.find("[noise]\n").expect("a [noise] table");
    let end = start + text[start..].find("\n\n").expect("the table's end");
    let quiet = format!("{}[noise]{}", &text[..start], &text[end..]);
    let path = dir.join(format!("{name}.toml"));
    write(&path, &quiet.replacen("alpha = 0.001", &format!("alpha = 0.001{learning}"), 1));
    let out_dir = dir.join(name);
    let out = run_campaign(&path, &out_dir, &["--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    summary_without_timings(&out_dir)["flights"].as_array().expect("flights").clone()
}

/// The e_w of each flight.
fn weighted_errors(flights: &[serde_json::Value]) -> Vec<f64> {
    flights.iter().map(|f| f["weighted_error"].as_f64().expect("e_w")).collect()
}

#[test]
fn the_model_errors_process_noise_lets_a_noise_free_campaign_converge_sooner() {
    // The default campaign without its non-repetitive noise: the learner's fixed point is
    // reached in flights, not in the slow 1/j of a filter that averages disturbances the
    // model saw at very different inputs (`learning.model_error`).
    let dir = scratch("cli-model-error");
    let without = weighted_errors(&noise_free_flights(&dir, 3, "", "without"));
    let with = weighted_errors(&noise_free_flights(&dir, 3, "\nmodel_error = 0.1", "with"));
    // Flights 1 and 2 are the same: the first measured flight flew the plan, so the decision
    // had not changed before it.
    assert_eq!(without[..2], with[..2]);
    // Measured: 48.4 without and 26.1 with on the third flight.
    assert!(with[2] < 0.75 * without[2], "{without:?} against {with:?}");
}

#[test]
fn an_identified_thrust_effectiveness_lets_a_noise_free_campaign_pass_the_models_fixed_point() {
    // The default campaign without its noise stalls near e_w = 30 with the nominal model:
    // its envelope rows (the accelerations from the model's forces) bind where the true
    // aircraft, short of thrust, is not at its limit. With the thrust effectiveness
    // identified from flights 1 and 2 the model, its rows and its update are the true
    // aircraft's as far as its thrust goes.
    // Without the margin on the speed limits, which a noise-free campaign does not need and
    // which would bind near M_MO for both learners alike.
    let dir = scratch("cli-effectiveness");
    let no_margin = "\nspeed_margin_sigma = 0";
    let model = noise_free_flights(&dir, 4, no_margin, "model");
    let identified = noise_free_flights(
        &dir,
        4,
        &format!("{no_margin}\nthrust_effectiveness = \"identified\""),
        "identified",
    );
    let (without, with) = (weighted_errors(&model), weighted_errors(&identified));
    // Flights 1 and 2 are the same: the fit needs two measured flights.
    assert_eq!(without[..2], with[..2]);
    // Measured: 44.5 and 30.0 with the model, 7.5 and 5.0 identified.
    assert!(
        with[2] < 0.2 * without[2] && with[3] < 0.2 * without[3],
        "{without:?} against {with:?}"
    );
    // The effectiveness: none with the model; from flight 2 on below one (the true engine
    // gives 3 % less thrust than the model at 5 K warmer: measured 0.953).
    assert!(model.iter().all(|f| f["thrust_effectiveness"].is_null()));
    let kappa: Vec<f64> =
        identified.iter().map(|f| f["thrust_effectiveness"].as_f64().expect("kappa")).collect();
    assert_eq!(kappa[0], 1.0);
    assert!(kappa[1..].iter().all(|k| (0.9..0.97).contains(k)), "{kappa:?}");
}

#[test]
fn a_margin_pooled_with_the_flights_lets_a_noise_free_reference_mode_campaign_converge() {
    // default-reference.toml without its noise: the speed margin's noise model (its filter's
    // `M`, 1.5 m/s on the speed) holds the learned reference off M_MO by about 3 m/s, which
    // the flights, predicted to within a fraction of that, do not need. Pooled with what
    // they show, the margin shrinks with each flight.
    let dir = scratch("cli-margin-pooled");
    let larger = weighted_errors(&noise_free_flights_of(
        "default-reference",
        &dir,
        4,
        "\nspeed_margin_spread = \"larger\"",
        "larger",
    ));
    // Pooled, the default (in reference mode a tenth of a prior flight).
    let pooled =
        weighted_errors(&noise_free_flights_of("default-reference", &dir, 4, "", "pooled"));
    // Flights 1 and 2 are the same: the first update has no flight's error to pool.
    assert_eq!(larger[..2], pooled[..2]);
    // Measured: 3.9 and 3.0 with the larger, 0.26 and 0.24 pooled (the achievable floor's
    // decision gives 0.085).
    assert!(
        pooled[2] < 0.2 * larger[2] && pooled[3] < 0.2 * larger[3],
        "{larger:?} against {pooled:?}"
    );
}

#[test]
fn a_model_re_linearised_along_the_estimated_trajectory_converges_sooner_on_a_heavy_aircraft() {
    // cold-heavy.toml's true aircraft (3 t heavy, 5 % short of thrust, 5 % more drag, ISA-15)
    // without its noise: the model linearised along the reference answers the large change
    // of input between flights 1 and 2 far from how the true aircraft does; re-linearised
    // along each flight's estimated trajectory it answers from where the learner now flies.
    let dir = scratch("cli-relinearization");
    let along = |learning: &str, name: &str| {
        weighted_errors(&noise_free_flights_of("cold-heavy", &dir, 3, learning, name))
    };
    let reference = along("\nlinearization = \"reference\"", "reference");
    let estimated = along("\nlinearization = \"estimated\"", "estimated");
    // Flight 1 flies the plan either way.
    assert_eq!(reference[0], estimated[0]);
    // Measured: 572.5 and 334.7 along the reference, 180.1 and 120.4 re-linearised.
    assert!(
        estimated[1] < 0.5 * reference[1] && estimated[2] < 0.5 * reference[2],
        "{reference:?} against {estimated:?}"
    );
}

#[test]
fn a_re_linearised_campaign_identifies_the_true_engines_thrust_factor() {
    // cold-heavy.toml's true engine gives 0.95 of the commanded thrust. Without noise, the
    // fit of flights 1 and 2 by the nominal model along the midpoint of their flown states
    // finds that factor, the configured truth, an independent number. The model along the
    // reference fits far less: there the factor absorbs what the linearisation misses, and
    // the re-linearisation would then count it twice.
    let dir = scratch("cli-relinearized-effectiveness");
    let kappa = |learning: &str, name: &str| -> Vec<f64> {
        let learning = format!("\nthrust_effectiveness = \"identified\"{learning}");
        let flights = noise_free_flights_of("cold-heavy", &dir, 3, &learning, name);
        flights.iter().map(|f| f["thrust_effectiveness"].as_f64().expect("kappa")).collect()
    };
    let estimated = kappa("\nlinearization = \"estimated\"", "estimated");
    let reference = kappa("\nlinearization = \"reference\"", "reference");
    // Measured: 0.949 after flight 2 re-linearised; 0.828 along the reference.
    assert!((estimated[1] - 0.95).abs() < 0.005, "{estimated:?}");
    assert!(reference[1] < 0.9, "{reference:?}");
}

#[test]
fn trajectories_give_the_true_aircrafts_ground_track_on_the_route() {
    let dir = scratch("cli-ground-track");
    let config = short_campaign(&dir, 2, "");
    let out_dir = dir.join("out");
    let out = run_campaign(&config, &out_dir, &["--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let (header, rows) = trajectory_table(&out_dir.join("trajectories/flight_2.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let (lat, lon, track) =
        (col("true_latitude_deg"), col("true_longitude_deg"), col("true_track_deg"));
    let (gs, vs) = (col("true_groundspeed_m_s"), col("true_vertical_rate_m_s"));
    let (v, gamma, x, h) =
        (col("true_tas_m_s"), col("true_gamma_rad"), col("true_x_m"), col("true_h_m"));
    // In calm air the ground speed is V cos(gamma) and the vertical rate V sin(gamma); the
    // file's are the mean rates over the neighbouring samples (4 s), which the trapezoid rule
    // on the three samples' V cos(gamma), V sin(gamma) gives to 0.1 m/s (measured: 0.03).
    let trapezoid =
        |w: &[Vec<f64>], f: &dyn Fn(&[f64]) -> f64| (f(&w[0]) + 2.0 * f(&w[1]) + f(&w[2])) / 4.0;
    for w in rows.windows(3) {
        let along = trapezoid(w, &|r| r[v] * r[gamma].cos());
        let up = trapezoid(w, &|r| r[v] * r[gamma].sin());
        assert!((w[1][gs] - along).abs() < 0.1, "{:?}", w[1]);
        assert!((w[1][vs] - up).abs() < 0.1, "{:?}", w[1]);
    }
    assert!(rows.iter().all(|r| r[h].is_finite()));
    // The fixes as `ilc procedure` parses them: the samples next to each fix lie as far
    // from its published position (haversine on the mean-radius sphere, 0.5 % of the
    // distance for the ellipsoid) as their along-track distance says, and after a fix the
    // track is the next leg's.
    let out = ilc(&["procedure", pinar1u().to_str().expect("utf-8"), "--json"]);
    let procedure: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let radius_m = 6_371_008.8;
    let haversine = |(lat1, lon1): (f64, f64), (lat2, lon2): (f64, f64)| {
        let (p1, p2) = (lat1.to_radians(), lat2.to_radians());
        let (dp, dl) = (p2 - p1, (lon2 - lon1).to_radians());
        let a = (dp / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
        2.0 * radius_m * a.sqrt().asin()
    };
    let fixes = procedure["fixes"].as_array().expect("fixes");
    let mut passed = 0;
    for fix in fixes {
        let s = fix["along_track_m"].as_f64().expect("along track");
        let published =
            (fix["lat_deg"].as_f64().expect("lat"), fix["lon_deg"].as_f64().expect("lon"));
        // The climb starts at its gate, past the first fix (MD050).
        let Some(k) = rows.iter().position(|r| r[x] > s).filter(|&k| k > 0) else { continue };
        passed += 1;
        for r in [&rows[k - 1], &rows[k]] {
            let d = haversine((r[lat], r[lon]), published);
            let along = (r[x] - s).abs();
            assert!(
                (d - along).abs() < 1.0 + 5e-3 * along,
                "{}: {d} m against {along} m",
                fix["name"]
            );
        }
        if let Some(out_deg) = fix["course_out_deg"].as_f64() {
            let after = &rows[k];
            let diff = ((after[track] - out_deg + 540.0) % 360.0) - 180.0;
            assert!(diff.abs() < 0.5, "{}: track {} against {out_deg}", fix["name"], after[track]);
        }
    }
    assert!(passed >= 2, "the flight passed {passed} fixes");
}
