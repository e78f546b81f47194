//! A weather table in openap-top's convention: CSV with the columns `ts, latitude, longitude,
//! h, u, v` and optionally `t`: `ts` in s from the campaign's `start_time`, `latitude` and
//! `longitude` in degrees, `h` the pressure altitude in m, `u` and `v` the eastward and
//! northward wind in m/s, `t` the temperature in K. Other columns are ignored. The rows must
//! cover a regular grid: one row for every combination of the `ts`, `h`, `latitude` and
//! `longitude` values that occur, in any order.

use super::grid::WeatherGrid;
use anyhow::{Context, Result, anyhow, bail};
use std::collections::HashMap;
use std::path::Path;

/// The columns a table must have.
const REQUIRED: [&str; 6] = ["ts", "latitude", "longitude", "h", "u", "v"];

/// Reads the weather table at `path`.
pub fn read(path: &Path) -> Result<WeatherGrid> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    parse(&path.display().to_string(), &text)
}

/// Parses a weather table's `text`; errors name `source` and the line.
pub fn parse(source: &str, text: &str) -> Result<WeatherGrid> {
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(text.as_bytes());
    let header = reader.headers().with_context(|| format!("{source}: reading the header"))?;
    let find = |name: &str| header.iter().position(|h| h == name);
    let missing: Vec<&str> = REQUIRED.iter().copied().filter(|n| find(n).is_none()).collect();
    if !missing.is_empty() {
        bail!(
            "{source}:1: no column {}: a weather table has the columns ts, latitude, longitude, \
             h, u, v and optionally t (openap-top's convention)",
            missing.join(", ")
        );
    }
    let columns: Vec<usize> = REQUIRED.iter().filter_map(|n| find(n)).collect();
    let t_column = find("t");
    // Each row: its line and its values in the order of REQUIRED, then t.
    let mut rows: Vec<(u64, [f64; 6], Option<f64>)> = Vec::new();
    for record in reader.records() {
        let record = record.with_context(|| format!("{source}: reading a row"))?;
        let line = record.position().map_or(0, |p| p.line());
        let number = |i: usize, name: &str| -> Result<f64> {
            let cell = record.get(i).unwrap_or("");
            let value: f64 = cell.parse().map_err(|_| {
                anyhow!("{source}:{line}: column {name}: expected a number, found {cell:?}")
            })?;
            if !value.is_finite() {
                bail!("{source}:{line}: column {name}: expected a finite number, found {cell}");
            }
            Ok(value)
        };
        let mut values = [0.0; 6];
        for (k, (&i, name)) in columns.iter().zip(REQUIRED).enumerate() {
            values[k] = number(i, name)?;
        }
        let t = t_column.map(|i| number(i, "t")).transpose()?;
        if let Some(t) = t
            && t <= 0.0
        {
            bail!("{source}:{line}: column t: expected a temperature in K above 0, found {t}");
        }
        rows.push((line, values, t));
    }
    if rows.is_empty() {
        bail!("{source}: no rows");
    }
    // The axes: the distinct values of ts, h, latitude and longitude, ascending.
    let axis = |k: usize| -> Vec<f64> {
        let mut values: Vec<f64> = rows.iter().map(|r| r.1[k]).collect();
        values.sort_by(f64::total_cmp);
        values.dedup();
        values
    };
    let (times_s, lats_deg, lons_deg, levels_m) = (axis(0), axis(1), axis(2), axis(3));
    let mut grid = WeatherGrid {
        source: source.to_owned(),
        times_s,
        levels_m,
        lats_deg,
        lons_deg,
        u_m_s: Vec::new(),
        v_m_s: Vec::new(),
        t_k: t_column.map(|_| Vec::new()),
    };
    let nodes = grid.nodes();
    let (mut u, mut v, mut t) = (vec![f64::NAN; nodes], vec![f64::NAN; nodes], vec![0.0; nodes]);
    let mut first_line: HashMap<usize, u64> = HashMap::with_capacity(rows.len());
    let position = |axis: &[f64], value: f64| axis.partition_point(|a| *a < value);
    for (line, values, temperature) in &rows {
        let [ts, lat, lon, h, east, north] = *values;
        let node = grid.index(
            position(&grid.times_s, ts),
            position(&grid.levels_m, h),
            position(&grid.lats_deg, lat),
            position(&grid.lons_deg, lon),
        );
        if let Some(first) = first_line.insert(node, *line) {
            bail!(
                "{source}:{line}: a second row for ts = {ts}, latitude = {lat}, longitude = \
                 {lon}, h = {h} (the first is on line {first})"
            );
        }
        (u[node], v[node]) = (east, north);
        t[node] = temperature.unwrap_or(0.0);
    }
    if first_line.len() != nodes {
        let node = (0..nodes).find(|n| !first_line.contains_key(n)).unwrap_or(0);
        let lons = grid.lons_deg.len();
        let lats = grid.lats_deg.len();
        let levels = grid.levels_m.len();
        let (j, i) = (node % lons, node / lons % lats);
        let (l, s) = (node / (lons * lats) % levels, node / (lons * lats * levels));
        bail!(
            "{source}: no row for ts = {}, latitude = {}, longitude = {}, h = {}: the table must \
             hold every combination of its ts, h, latitude and longitude values ({} of {nodes} \
             rows found)",
            grid.times_s[s],
            grid.lats_deg[i],
            grid.lons_deg[j],
            grid.levels_m[l],
            first_line.len()
        );
    }
    grid.u_m_s = u;
    grid.v_m_s = v;
    if let Some(values) = grid.t_k.as_mut() {
        *values = t;
    }
    grid.validate()?;
    Ok(grid)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table of two times, two levels and a 2 x 3 grid, rows in a shuffled order, with a
    /// formula per value so that an axis swap shows.
    fn table(with_t: bool) -> String {
        let mut rows = Vec::new();
        for ts in [3600.0, 0.0] {
            for h in [1500.0, 300.0] {
                for lat in [40.5, 40.0] {
                    for lon in [-3.0, -3.5, -2.5] {
                        let u = 10.0 + ts / 3600.0 + h / 100.0 + lat + 2.0 * lon;
                        let v = -1.0 - lat / 10.0 + lon;
                        let t = 280.0 - h / 150.0;
                        let extra = if with_t { format!(",{t}") } else { String::new() };
                        rows.push(format!("{ts},{lat},{lon},{h},{u},{v}{extra},x"));
                    }
                }
            }
        }
        let t = if with_t { ",t" } else { "" };
        format!("ts,latitude,longitude,h,u,v{t},note\n{}\n", rows.join("\n"))
    }

    #[test]
    fn a_table_becomes_the_grid_of_its_values() {
        let grid = parse("w.csv", &table(true)).expect("a valid table");
        assert_eq!(grid.times_s, [0.0, 3600.0]);
        assert_eq!(grid.levels_m, [300.0, 1500.0]);
        assert_eq!(grid.lats_deg, [40.0, 40.5]);
        assert_eq!(grid.lons_deg, [-3.5, -3.0, -2.5]);
        for (s, ts) in grid.times_s.iter().enumerate() {
            for (l, h) in grid.levels_m.iter().enumerate() {
                for (i, lat) in grid.lats_deg.iter().enumerate() {
                    for (j, lon) in grid.lons_deg.iter().enumerate() {
                        let ([u, v], t) = grid.at(s, l, i, j);
                        assert_eq!(u, 10.0 + ts / 3600.0 + h / 100.0 + lat + 2.0 * lon);
                        assert_eq!(v, -1.0 - lat / 10.0 + lon);
                        assert_eq!(t, Some(280.0 - h / 150.0));
                    }
                }
            }
        }
        assert_eq!(parse("w.csv", &table(false)).expect("without t").t_k, None);
    }

    #[test]
    fn a_bad_table_names_the_file_line_and_what_is_wrong() {
        let good = table(true);
        let lines: Vec<&str> = good.lines().collect();
        // The table with line `line` (1-based) given `value` in column `column`.
        let edit = |line: usize, column: usize, value: &str| {
            let mut all: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            let mut cells: Vec<String> = all[line - 1].split(',').map(str::to_owned).collect();
            cells[column] = value.to_owned();
            all[line - 1] = cells.join(",");
            all.join("\n")
        };
        let without = |line: usize| {
            let all: Vec<&str> =
                lines.iter().enumerate().filter(|(k, _)| k + 1 != line).map(|(_, l)| *l).collect();
            all.join("\n")
        };
        let cases: Vec<(String, &str)> = vec![
            (edit(1, 0, "time"), "w.csv:1: no column ts"),
            (edit(1, 5, "w"), "w.csv:1: no column v"),
            (edit(4, 4, "abc"), "w.csv:4: column u: expected a number, found \"abc\""),
            (edit(5, 6, "-3"), "w.csv:5: column t: expected a temperature in K above 0"),
            (format!("{good}{}\n", lines[5]), "w.csv:26: a second row for"),
            (without(8), "w.csv: no row for"),
            ("ts,latitude,longitude,h,u,v\n".to_owned(), "w.csv: no rows"),
        ];
        for (text, expected) in cases {
            let message = format!("{:#}", parse("w.csv", &text).expect_err(expected));
            assert!(message.contains(expected), "{message:?} lacks {expected:?}");
        }
    }
}
