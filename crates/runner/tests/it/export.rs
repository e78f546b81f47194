//! The exports of a campaign on a procedure: `traffic.csv`, `flights.geojson` and
//! `fig_map.svg`, against the trajectory files, the procedure as `ilc procedure` parses it,
//! and an ISA and airspeed computation of the test's own.

use crate::common::{default_campaign, fixtures, ilc, run_campaign, stderr, write};
use crate::testing::scratch;
use std::collections::BTreeMap;
use std::path::Path;

/// A table of a CSV file: its header and rows of cells.
fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("header").split(',').map(str::to_owned).collect();
    let rows = lines.map(|l| l.split(',').map(str::to_owned).collect()).collect();
    (header, rows)
}

/// The column `name` of `(header, rows)` as numbers (an empty cell NaN).
fn numbers(header: &[String], rows: &[Vec<String>], name: &str) -> Vec<f64> {
    let i = header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
    rows.iter().map(|r| r[i].parse().unwrap_or(f64::NAN)).collect()
}

/// The ISA pressure (Pa) and temperature (K) at `h` m in the troposphere, `dt` K off ISA
/// (pressure independent of `dt`, as BADA has it).
fn isa(h: f64, dt: f64) -> (f64, f64) {
    let t_isa = 288.15 - 0.0065 * h;
    (101_325.0 * (t_isa / 288.15).powf(9.80665 / (0.0065 * 287.05287)), t_isa + dt)
}

/// Mach number and calibrated airspeed (m/s) of `tas` at `h` with `dt`: the speed of sound
/// of `T`, and the compressible pitot relation through the impact pressure.
fn mach_cas(tas: f64, h: f64, dt: f64) -> (f64, f64) {
    let (kappa, r) = (1.4, 287.05287);
    let (p, t) = isa(h, dt);
    let rho = p / (r * t);
    let (p0, rho0) = (101_325.0, 1.225);
    let mu = (kappa - 1.0) / kappa;
    let impact = p * ((1.0 + mu / 2.0 * rho / p * tas * tas).powf(1.0 / mu) - 1.0);
    let cas = (2.0 / mu * p0 / rho0 * ((1.0 + impact / p0).powf(mu) - 1.0)).sqrt();
    (tas / (kappa * r * t).sqrt(), cas)
}

#[test]
fn traffic_csv_and_geojson_hold_the_reference_and_every_flight_on_the_route_in_time() {
    let dir = scratch("export-traffic");
    // Flight 1 at its gate at 06:00 UTC (07:00 at +01:00), 90.5 s between gates: the
    // timestamps need their milliseconds.
    let text = default_campaign(3, 2).replacen(
        "flights = 3",
        "flights = 3\nstart_time = 2026-01-15T07:00:00+01:00\ndeparture_interval_s = 90.5",
        1,
    );
    let config = dir.join("campaign.toml");
    write(&config, &text);
    let out_dir = dir.join("out");
    let out = run_campaign(&config, &out_dir, &["--quiet", "--no-timings"]);
    assert!(out.status.success(), "{}", stderr(&out));

    let (header, rows) = table(&out_dir.join("traffic.csv"));
    assert_eq!(
        header,
        [
            "timestamp",
            "flight_id",
            "icao24",
            "callsign",
            "typecode",
            "latitude",
            "longitude",
            "altitude",
            "groundspeed",
            "track",
            "vertical_rate",
            "mach",
            "TAS",
            "CAS"
        ]
    );
    let mut flights: BTreeMap<String, Vec<Vec<String>>> = BTreeMap::new();
    let mut order = Vec::new();
    for row in &rows {
        if !flights.contains_key(&row[1]) {
            order.push(row[1].clone());
        }
        flights.entry(row[1].clone()).or_default().push(row.clone());
    }
    assert_eq!(order, ["default-reference", "default-1", "default-2", "default-3"]);
    // Each track's first timestamp is its gate's, in UTC.
    let starts =
        ["2026-01-15T06:00:00.000Z", "2026-01-15T06:01:30.500Z", "2026-01-15T06:03:01.000Z"];
    for (id, start) in order.iter().zip(std::iter::once(&starts[0]).chain(&starts)) {
        assert_eq!(&flights[id][0][0], start, "{id}");
        // 2 s between samples.
        let times: Vec<jiff::Timestamp> =
            flights[id].iter().map(|r| r[0].parse().expect("an RFC 3339 time")).collect();
        assert!(
            times.windows(2).all(|w| w[1].as_millisecond() - w[0].as_millisecond() == 2000),
            "{id}"
        );
    }
    for (j, id) in order.iter().enumerate().skip(1) {
        let rows = &flights[id];
        assert!(rows.iter().all(|r| r[2] == format!("f{j:05x}") && r[4] == "A320"), "{id}");
        let (t_header, t_rows) = table(&out_dir.join(format!("trajectories/flight_{j}.csv")));
        assert_eq!(rows.len(), t_rows.len(), "{id}");
        let ours = |name: &str| numbers(&t_header, &t_rows, name);
        let theirs = |name: &str| numbers(&header, rows, name);
        let close = |a: &[f64], b: &[f64], factor: f64, what: &str| {
            for (a, b) in a.iter().zip(b) {
                assert!((a * factor - b).abs() <= 1e-9 * b.abs().max(1.0), "{id} {what}: {a} {b}");
            }
        };
        close(&theirs("latitude"), &ours("true_latitude_deg"), 1.0, "latitude");
        close(&theirs("longitude"), &ours("true_longitude_deg"), 1.0, "longitude");
        close(&theirs("track"), &ours("true_track_deg"), 1.0, "track");
        close(&theirs("altitude"), &ours("true_h_m"), 0.3048, "altitude");
        close(&theirs("groundspeed"), &ours("true_groundspeed_m_s"), 1852.0 / 3600.0, "speed");
        close(&theirs("vertical_rate"), &ours("true_vertical_rate_m_s"), 0.3048 / 60.0, "rate");
        close(&theirs("TAS"), &ours("true_tas_m_s"), 1852.0 / 3600.0, "TAS");
        // Mach and CAS in the flight's own temperature (5 K warm, and its draw).
        let (tas, h, dt) = (ours("true_tas_m_s"), ours("true_h_m"), ours("true_isa_dev_k"));
        assert!(dt.iter().all(|d| (d - 5.0).abs() < 3.0 && *d == dt[0]), "{dt:?}");
        let (mach, cas) = (theirs("mach"), theirs("CAS"));
        for k in 0..tas.len() {
            let (m, c) = mach_cas(tas[k], h[k], dt[k]);
            assert!((mach[k] - m).abs() < 1e-9, "{id} Mach at {k}: {} against {m}", mach[k]);
            // The two computations round differently (measured: 7e-9 relative).
            let cas_kt = c / (1852.0 / 3600.0);
            assert!(
                (cas[k] - cas_kt).abs() < 1e-7 * cas_kt,
                "{id} CAS at {k}: {} against {cas_kt}",
                cas[k]
            );
        }
    }

    // The GeoJSON: the same tracks as LineStrings, the fixes as `ilc procedure` has them.
    let geojson: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out_dir.join("flights.geojson")).expect("flights.geojson"),
    )
    .expect("JSON");
    assert_eq!(geojson["type"], "FeatureCollection");
    let features = geojson["features"].as_array().expect("features");
    let lines: Vec<_> = features.iter().filter(|f| f["geometry"]["type"] == "LineString").collect();
    assert_eq!(lines.len(), order.len());
    for (line, id) in lines.iter().zip(&order) {
        assert_eq!(line["properties"]["flight_id"], id.as_str());
        let coordinates = line["geometry"]["coordinates"].as_array().expect("coordinates");
        assert_eq!(coordinates.len(), flights[id].len(), "{id}");
        for (point, row) in coordinates.iter().zip(&flights[id]) {
            let value = |i: usize| point[i].as_f64().expect("a number");
            let cell = |i: usize| row[i].parse::<f64>().expect("a number");
            assert_eq!((value(0), value(1)), (cell(6), cell(5)), "{id}");
            assert!((value(2) - cell(7) * 0.3048).abs() < 1e-9, "{id}");
        }
    }
    let pinar1u = fixtures().join("procedures/LEMD-PINAR1U.toml");
    let procedure = ilc(&["procedure", pinar1u.to_str().expect("utf-8"), "--json"]);
    let procedure: serde_json::Value = serde_json::from_slice(&procedure.stdout).expect("JSON");
    let fixes: Vec<_> = features.iter().filter(|f| f["properties"]["kind"] == "fix").collect();
    let published = procedure["fixes"].as_array().expect("fixes");
    assert_eq!(fixes.len(), published.len());
    for (fix, published) in fixes.iter().zip(published) {
        assert_eq!(fix["properties"]["name"], published["name"]);
        assert_eq!(fix["geometry"]["coordinates"][0], published["lon_deg"]);
        assert_eq!(fix["geometry"]["coordinates"][1], published["lat_deg"]);
    }
    // PINAR1U's constraints in feet, as published.
    let min_ft: Vec<f64> =
        fixes.iter().map(|f| f["properties"]["min_alt_ft"].as_f64().expect("min")).collect();
    for (ft, published) in min_ft.iter().zip([2600.0, 5700.0, 13000.0, 13000.0]) {
        assert!((ft - published).abs() < 1e-9, "{min_ft:?}");
    }

    // The map names the fixes.
    let map = std::fs::read_to_string(out_dir.join("fig_map.svg")).expect("fig_map.svg");
    for name in ["MD050", "MD051", "RBO", "PINAR", "flight 3", "reference"] {
        assert!(map.contains(&format!("\n{name}\n</text>")), "the map lacks {name}");
    }
}

#[test]
fn without_a_procedure_there_is_nothing_to_export_and_a_forced_rerun_removes_the_exports() {
    let dir = scratch("export-none");
    let with = dir.join("with.toml");
    write(&with, &default_campaign(1, 1));
    let out_dir = dir.join("out");
    let out = run_campaign(&with, &out_dir, &["--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let exports = ["traffic.csv", "flights.geojson", "fig_map.svg"];
    assert!(exports.iter().all(|f| out_dir.join(f).exists()));
    // The default campaign is calm: without its procedure it has no route and no fixes.
    let text = default_campaign(1, 1);
    let procedure = text.lines().find(|l| l.starts_with("procedure =")).expect("procedure");
    let without = dir.join("without.toml");
    write(&without, &text.replacen(procedure, "", 1));
    let out = run_campaign(&without, &out_dir, &["--quiet", "--force"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(out_dir.join("summary.json").exists());
    for file in exports {
        assert!(!out_dir.join(file).exists(), "{file} left from the earlier run");
    }
    let (header, rows) = table(&out_dir.join("trajectories/flight_1.csv"));
    assert!(numbers(&header, &rows, "true_latitude_deg").iter().all(|v| v.is_nan()));
    assert!(numbers(&header, &rows, "true_mach").iter().all(|v| v.is_finite()));
}
