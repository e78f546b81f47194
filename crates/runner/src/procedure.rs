//! `ilc procedure`: the legs of a SID procedure file, as a table or as JSON.

use anyhow::{Context, Result};
use ilc_planner::procedure::{Procedure, Route};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;

/// Read and parse a procedure file; errors name the file (and the line, for parse errors).
pub fn load(path: &Path) -> Result<Procedure> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{file}: cannot read the procedure file"))?;
    Ok(Procedure::parse(&file, &text)?)
}

/// An optional number as a table cell, `-` when absent.
fn cell(value: Option<f64>, decimals: usize) -> String {
    value.map_or_else(|| "-".to_owned(), |v| format!("{v:.decimals$}"))
}

/// The route as an aligned text table: one row per fix, SI units, true courses in degrees.
pub fn table(procedure: &Procedure, route: &Route) -> String {
    let mut out = String::new();
    let der = procedure.departure_end;
    // Writing to a String cannot fail.
    let _ = writeln!(
        out,
        "{} {} runway {}: DER {:.6} {:.6}, elevation {:.1} m, transition altitude {}; \
         x = 0 at the DER, departure course {:.2} deg true",
        procedure.name,
        procedure.airport,
        procedure.runway,
        der.lat_deg,
        der.lon_deg,
        procedure.departure_end_elevation_m,
        procedure
            .transition_altitude_m
            .map_or_else(|| "not given".to_owned(), |h| format!("{h:.1} m")),
        route.departure_course_deg,
    );
    let header = [
        "fix",
        "lat",
        "lon",
        "leg m",
        "cumulative m",
        "course in",
        "course out",
        "turn",
        "min alt m",
        "max alt m",
    ];
    let rows: Vec<[String; 10]> = route
        .fixes
        .iter()
        .map(|f| {
            [
                f.name.clone(),
                format!("{:.6}", f.lat_deg),
                format!("{:.6}", f.lon_deg),
                format!("{:.1}", f.leg_m),
                format!("{:.1}", f.along_track_m),
                format!("{:.2}", f.course_in_deg),
                cell(f.course_out_deg, 2),
                cell(f.turn_deg, 2),
                cell(f.min_alt_m, 1),
                cell(f.max_alt_m, 1),
            ]
        })
        .collect();
    let mut widths: Vec<usize> = header.iter().map(|h| h.len()).collect();
    for row in &rows {
        for (width, text) in widths.iter_mut().zip(row) {
            *width = (*width).max(text.len());
        }
    }
    let mut line = |cells: &[String]| {
        let mut text = String::new();
        for (i, (c, w)) in cells.iter().zip(&widths).enumerate() {
            // The name is left-aligned, the numbers right-aligned.
            if i == 0 {
                let _ = write!(text, "{c:<w$}");
            } else {
                let _ = write!(text, "  {c:>w$}");
            }
        }
        let _ = writeln!(out, "{}", text.trim_end());
    };
    line(&header.map(str::to_owned));
    for row in &rows {
        line(row);
    }
    out
}

/// The route as JSON: the procedure's identity, the DER and one object per fix (SI; `null`
/// where a value is absent).
pub fn json(procedure: &Procedure, route: &Route) -> String {
    let fixes: Vec<Value> = route
        .fixes
        .iter()
        .map(|f| {
            json!({
                "name": f.name,
                "lat_deg": f.lat_deg,
                "lon_deg": f.lon_deg,
                "leg_m": f.leg_m,
                "along_track_m": f.along_track_m,
                "course_in_deg": f.course_in_deg,
                "course_out_deg": f.course_out_deg,
                "turn_deg": f.turn_deg,
                "min_alt_m": f.min_alt_m,
                "max_alt_m": f.max_alt_m,
                "max_speed_cas_m_s": f.max_speed_cas_m_s,
            })
        })
        .collect();
    let document = json!({
        "name": procedure.name,
        "airport": procedure.airport,
        "runway": procedure.runway,
        "transition_altitude_m": procedure.transition_altitude_m,
        "departure_end": {
            "lat_deg": procedure.departure_end.lat_deg,
            "lon_deg": procedure.departure_end.lon_deg,
            "elevation_m": procedure.departure_end_elevation_m,
            "course_out_deg": route.departure_course_deg,
        },
        "total_m": route.total_m(),
        "fixes": fixes,
    });
    // Serialising a Value built from strings and finite numbers cannot fail; pretty JSON
    // with a final newline.
    let mut text = serde_json::to_string_pretty(&document).unwrap_or_default();
    text.push('\n');
    text
}

/// The report of `ilc procedure`: the table, or JSON with `json`.
pub fn report(path: &Path, json_output: bool) -> Result<String> {
    let procedure = load(path)?;
    let route = procedure.route();
    Ok(if json_output { json(&procedure, &route) } else { table(&procedure, &route) })
}
