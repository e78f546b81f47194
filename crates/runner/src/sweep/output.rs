//! A sweep's outputs, from its campaigns in pair order: `sweep.csv` (one row per point),
//! `sweep.json` (the same, with every band) and the console table. The same function makes
//! them for a run on one machine and for `ilc merge`, so both give the same bytes.

use super::shard::{Header, PairResult};
use crate::campaign::stats::{MonteCarlo, Run};
use anyhow::Result;
use serde_json::{Value, json};
use std::fmt::Write as _;

/// The ratio of a flight's mean e_w to its achievable floor below which a point counts as
/// converged (`converged_from_flight`).
pub const CONVERGED_RATIO: f64 = 1.2;

/// One point of a sweep: its values and the Monte Carlo bands over its seeds.
pub struct PointResult {
    /// The point's index.
    pub point: usize,
    /// The value index of each key.
    pub indices: Vec<usize>,
    /// The bands over its campaigns.
    pub monte_carlo: MonteCarlo,
    /// The first flight from which the mean e_w stays at or below [`CONVERGED_RATIO`] times
    /// the flight's achievable floor, if any.
    pub converged_from_flight: Option<usize>,
    /// Failed flights over every campaign of the point.
    pub failed_flights: usize,
    /// Flights over every campaign whose true aircraft exceeded its own V_MO or M_MO.
    pub overspeed_flights: usize,
}

/// The first flight `j` such that every flight from `j` on has a mean e_w at or below
/// [`CONVERGED_RATIO`] times its achievable floor.
fn converged_from(mc: &MonteCarlo) -> Option<usize> {
    let within = |f: &crate::campaign::stats::FlightBands| {
        f.weighted_error.mean <= CONVERGED_RATIO * f.achievable_floor.mean
    };
    let outside = mc.flights.iter().rposition(|f| !within(f));
    match outside {
        None => mc.flights.first().map(|f| f.j),
        Some(i) => mc.flights.get(i + 1).map(|f| f.j),
    }
}

/// The points of a sweep from its campaigns (every pair, in pair order).
pub fn points(header: &Header, pairs: &[PairResult]) -> Vec<PointResult> {
    pairs
        .chunks(header.seeds)
        .enumerate()
        .map(|(point, campaigns)| {
            let runs: Vec<Run<'_>> = campaigns
                .iter()
                .map(|c| Run {
                    flights: &c.flights,
                    noise_floor: c.noise_floor,
                    achievable_floor: &c.achievable_floor,
                })
                .collect();
            let monte_carlo = MonteCarlo::of_runs(&runs);
            PointResult {
                point,
                indices: header.indices(point),
                converged_from_flight: converged_from(&monte_carlo),
                failed_flights: monte_carlo.flights.iter().map(|f| f.failed).sum(),
                overspeed_flights: monte_carlo.flights.iter().map(|f| f.overspeed).sum(),
                monte_carlo,
            }
        })
        .collect()
}

/// A value as a table cell: a name without its quotes, anything else as TOML writes it.
pub fn cell(value: &Value) -> String {
    match value {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// `sweep.csv`: a row per point: the swept values, the seeds, both floors, whether the
/// achievable floor converged, the first flight within 1.2 times it, the failed and
/// overspeeding flights, and per flight the mean and 10/90 % band of e_w, the flight's
/// achievable floor and the mean fuel.
pub fn sweep_csv(header: &Header, points: &[PointResult]) -> Result<String> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    let mut columns: Vec<String> = vec!["point".into()];
    columns.extend(header.keys.iter().map(|k| k.key.clone()));
    columns.extend(
        [
            "seeds",
            "noise_floor",
            "achievable_floor",
            "achievable_floor_converged",
            "converged_from_flight",
            "failed_flights",
            "overspeed_flights",
        ]
        .map(String::from),
    );
    for j in 1..=header.flights {
        for name in ["e_w_mean", "e_w_p10", "e_w_p90", "achievable_floor", "fuel_kg_mean"] {
            columns.push(format!("{name}_{j}"));
        }
    }
    writer.write_record(&columns)?;
    for p in points {
        let mc = &p.monte_carlo;
        let mut row: Vec<String> = vec![p.point.to_string()];
        row.extend(header.keys.iter().zip(&p.indices).map(|(k, &i)| cell(&k.values[i])));
        row.extend([
            mc.seeds.to_string(),
            mc.noise_floor.mean.to_string(),
            mc.achievable_floor.mean.to_string(),
            mc.achievable_floor_converged.to_string(),
            p.converged_from_flight.map(|j| j.to_string()).unwrap_or_default(),
            p.failed_flights.to_string(),
            p.overspeed_flights.to_string(),
        ]);
        for f in &mc.flights {
            let e = f.weighted_error;
            row.extend(
                [e.mean, e.p10, e.p90, f.achievable_floor.mean, f.fuel_kg.mean]
                    .map(|v| v.to_string()),
            );
        }
        writer.write_record(&row)?;
    }
    Ok(String::from_utf8(writer.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?)?)
}

/// `sweep.json`: the sweep and per point its values and every band of its Monte Carlo run
/// (`update_ms` null without timings).
pub fn sweep_json(header: &Header, points: &[PointResult], timings: bool) -> Result<Value> {
    let points = points
        .iter()
        .map(|p| {
            let mut mc = serde_json::to_value(&p.monte_carlo)?;
            if !timings && let Some(flights) = mc["flights"].as_array_mut() {
                for f in flights {
                    f["update_ms"] = Value::Null;
                }
            }
            let values: serde_json::Map<String, Value> = header
                .keys
                .iter()
                .zip(&p.indices)
                .map(|(k, &i)| (k.key.clone(), k.values[i].clone()))
                .collect();
            Ok(json!({
                "point": p.point,
                "values": values,
                "converged_from_flight": p.converged_from_flight,
                "failed_flights": p.failed_flights,
                "overspeed_flights": p.overspeed_flights,
                "monte_carlo": mc,
            }))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(json!({
        "name": header.name,
        "campaign": header.campaign,
        "seed": header.seed,
        "seeds": header.seeds,
        "flights": header.flights,
        "converged_ratio": CONVERGED_RATIO,
        "keys": header.keys.iter().map(|k| json!({"key": k.key, "values": k.values})).collect::<Vec<_>>(),
        "points": points,
    }))
}

/// The console table: per point its values, the last flight's mean e_w and its ratios to
/// both floors, the first flight within 1.2 times the achievable floor, and failed flights.
pub fn table(header: &Header, points: &[PointResult], out: &std::path::Path) -> String {
    let mut table = format!(
        "sweep {}: {} points x {} seeds, {} flights each (base {})\n point  {}  e_w last  /noise  /achv  within {CONVERGED_RATIO}x from  failed\n",
        header.name,
        points.len(),
        header.seeds,
        header.flights,
        header.campaign,
        header.keys.iter().map(|k| k.key.as_str()).collect::<Vec<_>>().join("  "),
    );
    for p in points {
        let mc = &p.monte_carlo;
        let values: Vec<String> = header
            .keys
            .iter()
            .zip(&p.indices)
            .map(|(k, &i)| format!("{:>w$}", cell(&k.values[i]), w = k.key.len()))
            .collect();
        let last = mc.flights.last();
        let e = last.map_or(f64::NAN, |f| f.weighted_error.mean);
        let achievable = last.map_or(f64::NAN, |f| f.achievable_floor.mean);
        let _ = writeln!(
            table,
            " {:>5}  {}  {:>8.3}  {:>6.2}  {:>5.2}  {:>16}  {:>6}{}",
            p.point,
            values.join("  "),
            e,
            e / mc.noise_floor.mean,
            e / achievable,
            p.converged_from_flight.map_or("never".to_string(), |j| format!("flight {j}")),
            p.failed_flights,
            if mc.achievable_floor_converged { "" } else { "  (floor NOT CONVERGED)" },
        );
    }
    let _ = writeln!(table, "outputs: {}", out.display());
    table
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::stats::{Band, FlightBands};
    use crate::sweep::shard::HeaderKey;

    fn band(mean: f64) -> Band {
        Band { mean, p10: mean, p90: mean }
    }

    /// A point whose flights have mean e_w `e_w` over an achievable floor of 100.
    fn point(point: usize, indices: Vec<usize>, e_w: &[f64]) -> PointResult {
        let monte_carlo = MonteCarlo {
            seeds: 8,
            flights: e_w
                .iter()
                .enumerate()
                .map(|(i, &e)| FlightBands {
                    j: i + 1,
                    weighted_error: band(e),
                    final_alt_error_m: band(0.0),
                    fuel_kg: band(1000.0),
                    thrust_variation_n: band(100e3),
                    cl_variation: band(0.5),
                    update_ms: band(1.0),
                    failed: 0,
                    overspeed: 0,
                    overspeed_warning: 0,
                    achievable_floor: band(100.0),
                })
                .collect(),
            noise_floor: band(90.0),
            achievable_floor: band(100.0),
            achievable_floor_converged: true,
            achievable_floor_not_converged: Vec::new(),
        };
        PointResult {
            point,
            indices,
            converged_from_flight: converged_from(&monte_carlo),
            failed_flights: 0,
            overspeed_flights: 0,
            monte_carlo,
        }
    }

    #[test]
    fn a_point_converges_from_the_first_flight_after_its_last_one_above_the_ratio() {
        // Ratios 3, 1.3, 1.1, 1.5, 1.0, 1.2: the fourth is the last above 1.2.
        let p = point(0, vec![0], &[300.0, 130.0, 110.0, 150.0, 100.0, 120.0]);
        assert_eq!(p.converged_from_flight, Some(5));
        assert_eq!(point(0, vec![0], &[110.0, 100.0]).converged_from_flight, Some(1));
        assert_eq!(point(0, vec![0], &[110.0, 121.0]).converged_from_flight, None);
    }

    fn header(keys: usize) -> Header {
        Header {
            name: "grid".into(),
            campaign: "c.toml".into(),
            seed: 1,
            seeds: 8,
            flights: 3,
            keys: (0..keys)
                .map(|k| HeaderKey {
                    key: format!("truth.key_{k}"),
                    values: vec![serde_json::json!(0.5 + k as f64), serde_json::json!("l1")],
                })
                .collect(),
        }
    }

    #[test]
    fn the_csv_has_a_row_per_point_with_its_values_and_its_bands_per_flight() {
        let header = header(2);
        let points: Vec<PointResult> = (0..4)
            .map(|p| point(p, header.indices(p), &[400.0, 150.0 + p as f64, 110.0]))
            .collect();
        let csv = sweep_csv(&header, &points).expect("csv");
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 5);
        assert!(lines[0].starts_with("point,truth.key_0,truth.key_1,seeds,noise_floor,"));
        assert!(
            lines[0].ends_with(",e_w_mean_3,e_w_p10_3,e_w_p90_3,achievable_floor_3,fuel_kg_mean_3")
        );
        // Point 3 is the second value of both keys; it converges from flight 3.
        assert!(
            lines[4].starts_with("3,l1,l1,8,90,100,true,3,0,0,400,400,400,100,1000,153,"),
            "{}",
            lines[4]
        );
        assert!(lines[1].starts_with("0,0.5,1.5,"), "{}", lines[1]);
        let json = sweep_json(&header, &points, false).expect("json");
        assert_eq!(json["points"][3]["values"]["truth.key_0"], "l1");
        assert!(json["points"][0]["monte_carlo"]["flights"][0]["update_ms"].is_null());
        let timed = sweep_json(&header, &points, true).expect("json");
        assert_eq!(timed["points"][0]["monte_carlo"]["flights"][0]["update_ms"]["mean"], 1.0);
    }

    #[test]
    fn the_figure_is_a_heat_map_of_two_keys_and_a_panel_per_key_otherwise() {
        for keys in 1..=3 {
            let header = header(keys);
            let points: Vec<PointResult> = (0..header.points())
                .map(|p| point(p, header.indices(p), &[400.0, 150.0, 110.0 + 50.0 * p as f64]))
                .collect();
            let svg = super::super::plot::figure(&header, &points).expect("rendered");
            assert!(svg.contains("Sweep grid: last flight"), "{keys} keys");
            for k in 0..keys {
                assert!(svg.contains(&format!("truth.key_{k}")), "{keys} keys: key {k}");
            }
            // The heat map writes each cell's ratio: point 0's last flight is 1.1 x its floor.
            assert_eq!(svg.contains("1.1x"), keys == 2, "{keys} keys");
        }
    }
}
