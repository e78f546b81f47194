//! The `ilc` binary end to end: `ilc perf` output, its errors, and its file handling.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ilc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ilc")).args(args).output().expect("the ilc binary runs")
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ilc-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).expect("write test input");
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

const HEADER: &str = "alt_m,tas_m_s,mass_kg,isa_dev_k\n";

#[test]
fn perf_prints_every_column_in_si_for_the_bundled_a320() {
    let dir = scratch("ok");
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
    let dir = scratch("bad");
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
    let dir = scratch("range");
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
    let dir = scratch("force");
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
    let dir = scratch("bada");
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
    write(&dir.join("A320__.OPF"), &damaged);
    let out = ilc(&["perf", "--bada-dir", bada, "--points", points.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    let message = stderr(&out);
    assert!(
        message
            .contains("A320__.OPF:7: cols 8-17: expected a number for m_ref, found \"x.5000E+02\""),
        "{message}"
    );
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
