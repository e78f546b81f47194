//! A weather grid sampled along a procedure's route: the wind the aircraft meets as it flies
//! the route's positions, as an [`AlongTrackWind`] of along-track distance, pressure
//! altitude and time.

use super::grid::{NodeValues, WeatherGrid};
use anyhow::{Result, bail};
use ilc_atmosphere::temperature::AlongTrackTemperature;
use ilc_atmosphere::wind::AlongTrackWind;
use ilc_planner::procedure::Route;

/// The spacing of the along-track samples, m: well under a weather model's grid (about 28 km
/// at 0.25 deg), so that the linear interpolation between samples follows the grid's own.
pub const SAMPLE_M: f64 = 1000.0;
/// How far past the route's last fix the field is sampled, m (the aircraft goes on climbing
/// on the last leg's course), as far as the grid reaches.
pub const BEYOND_LAST_FIX_M: f64 = 300_000.0;

/// The grid along the route, and how far it reaches.
#[derive(Clone, Debug)]
pub struct RouteWeather {
    /// The wind along the route.
    pub wind: AlongTrackWind,
    /// The along-track distance up to which the grid covers the route, m (the field holds
    /// its last sample's wind beyond).
    pub covered_m: f64,
    /// The temperature deviation from ISA along the route, if the grid has a temperature.
    pub temperature: Option<AlongTrackTemperature>,
    /// The lowest and highest of that deviation over the samples, levels and times, K.
    pub isa_dev_range_k: Option<(f64, f64)>,
    /// What the grid was read from.
    pub source: String,
}

/// The grid's longitude for a longitude `lon_deg` in `-180..180`: shifted by 360 deg into
/// the grid's range where the grid runs `0..360`.
fn grid_longitude(grid: &WeatherGrid, lon_deg: f64) -> f64 {
    let first = grid.lons_deg[0];
    if lon_deg < first && lon_deg + 360.0 <= grid.lons_deg[grid.lons_deg.len() - 1] {
        lon_deg + 360.0
    } else {
        lon_deg
    }
}

/// The cell of `axis` holding `value` and the fraction across it, or `None` outside the
/// axis (an axis of one value holds only that value).
fn cell(axis: &[f64], value: f64) -> Option<(usize, f64)> {
    let n = axis.len();
    if n == 1 {
        return (value == axis[0]).then_some((0, 0.0));
    }
    if !(axis[0]..=axis[n - 1]).contains(&value) {
        return None;
    }
    let upper = axis.partition_point(|a| *a <= value).clamp(1, n - 1);
    let lower = upper - 1;
    Some((lower, (value - axis[lower]) / (axis[upper] - axis[lower])))
}

/// Samples `grid` along `route` every [`SAMPLE_M`] from the departure end to
/// [`BEYOND_LAST_FIX_M`] past the last fix, bilinear in latitude and longitude at every level
/// and time, as far as the grid covers the route. A grid that does not reach the route's
/// last fix is an error that names where the route leaves it.
pub fn along_route(grid: &WeatherGrid, route: &Route) -> Result<RouteWeather> {
    let end_m = route.total_m() + BEYOND_LAST_FIX_M;
    let samples = (end_m / SAMPLE_M).ceil() as usize + 1;
    let mut cells = Vec::with_capacity(samples);
    let mut along_track_m = Vec::with_capacity(samples);
    for s in 0..samples {
        let x = s as f64 * SAMPLE_M;
        let (p, _) = route.position_at(x);
        let lon = grid_longitude(grid, p.lon_deg);
        match (cell(&grid.lats_deg, p.lat_deg), cell(&grid.lons_deg, lon)) {
            (Some(i), Some(j)) => {
                cells.push((i, j));
                along_track_m.push(x);
            }
            _ if x <= route.total_m() => {
                let fix = route.fixes.iter().find(|f| f.along_track_m >= x);
                bail!(
                    "{}: the grid (latitude {} to {} deg, longitude {} to {} deg) does not \
                     cover the route at {:.1} km along it ({:.4} deg N, {:.4} deg E{}): a \
                     weather file must cover the route to its last fix",
                    grid.source,
                    grid.lats_deg[0],
                    grid.lats_deg[grid.lats_deg.len() - 1],
                    grid.lons_deg[0],
                    grid.lons_deg[grid.lons_deg.len() - 1],
                    x / 1e3,
                    p.lat_deg,
                    p.lon_deg,
                    fix.map(|f| format!(", before {}", f.name)).unwrap_or_default()
                );
            }
            _ => break,
        }
    }
    let (levels, times) = (grid.levels_m.len(), grid.times_s.len());
    let nodes = times * along_track_m.len() * levels;
    let (mut north, mut east) = (Vec::with_capacity(nodes), Vec::with_capacity(nodes));
    let mut isa_dev = grid.t_k.as_ref().map(|_| Vec::with_capacity(nodes));
    for t in 0..times {
        for &((i, fi), (j, fj)) in &cells {
            for (l, &h) in grid.levels_m.iter().enumerate() {
                let corner = |di: usize, dj: usize| {
                    let i = (i + di).min(grid.lats_deg.len() - 1);
                    let j = (j + dj).min(grid.lons_deg.len() - 1);
                    grid.at(t, l, i, j)
                };
                let weights = [(1.0 - fi) * (1.0 - fj), (1.0 - fi) * fj, fi * (1.0 - fj), fi * fj];
                let corners = [corner(0, 0), corner(0, 1), corner(1, 0), corner(1, 1)];
                let mix = |value: &dyn Fn(&NodeValues) -> f64| -> f64 {
                    weights.iter().zip(&corners).map(|(w, c)| w * value(c)).sum()
                };
                east.push(mix(&|c| c.0[0]));
                north.push(mix(&|c| c.0[1]));
                if let Some(deviations) = isa_dev.as_mut() {
                    let t_k = mix(&|c| c.1.unwrap_or(f64::NAN));
                    deviations.push(t_k - ilc_atmosphere::isa::temperature(h, 0.0));
                }
            }
        }
    }
    let covered_m = along_track_m.last().copied().unwrap_or(0.0);
    let isa_dev_range_k = isa_dev.as_ref().map(|deviations| {
        deviations
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), d| (l.min(*d), h.max(*d)))
    });
    let temperature = isa_dev
        .map(|deviations| {
            AlongTrackTemperature::new(
                along_track_m.clone(),
                grid.levels_m.clone(),
                grid.times_s.clone(),
                deviations,
            )
        })
        .transpose()
        .map_err(|e| anyhow::anyhow!("{}: {e}", grid.source))?;
    let wind = AlongTrackWind::new(
        along_track_m,
        grid.levels_m.clone(),
        grid.times_s.clone(),
        north,
        east,
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", grid.source))?;
    Ok(RouteWeather { wind, covered_m, temperature, isa_dev_range_k, source: grid.source.clone() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ilc_atmosphere::wind::{WindField, WindQuery};

    /// A grid linear in latitude and longitude (which bilinear interpolation reproduces),
    /// over `lons` at 40-41.5 N, two levels and one time.
    fn linear_grid(lons: &[f64]) -> WeatherGrid {
        let lats = vec![40.0, 40.5, 41.0, 41.5];
        let levels = vec![300.0, 5000.0];
        let mut u = Vec::new();
        let mut v = Vec::new();
        let mut t = Vec::new();
        for h in &levels {
            for lat in &lats {
                for lon in lons {
                    let lon = if *lon > 180.0 { lon - 360.0 } else { *lon };
                    u.push(10.0 + 3.0 * (lat - 40.0) + 2.0 * lon + h / 1000.0);
                    v.push(-2.0 + (lat - 40.0) - lon);
                    t.push(ilc_atmosphere::isa::temperature(*h, 0.0) - 8.0 + lat - 40.0);
                }
            }
        }
        WeatherGrid {
            source: "grid".into(),
            times_s: vec![0.0],
            levels_m: levels,
            lats_deg: lats,
            lons_deg: lons.to_vec(),
            u_m_s: u,
            v_m_s: v,
            t_k: Some(t),
        }
    }

    fn pinar1u() -> Route {
        let path =
            concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/procedures/LEMD-PINAR1U.toml");
        crate::procedure::load(std::path::Path::new(path)).expect("PINAR1U").route()
    }

    #[test]
    fn the_wind_along_the_route_is_the_grids_at_the_routes_positions() {
        let route = pinar1u();
        // The same field on a grid of -180..180 and of 0..360 deg.
        for lons in [vec![-4.0, -3.0, -2.0, -1.0, 0.0], vec![356.0, 357.0, 358.0, 359.0]] {
            let grid = linear_grid(&lons);
            let weather = along_route(&grid, &route).expect("covers the route");
            for x in [3_000.0, 40_500.0, route.total_m()] {
                let (p, _) = route.position_at(x);
                for h in [300.0, 2_650.0] {
                    let query =
                        WindQuery { alt_m: h, along_track_m: x, time_s: 0.0, course_rad: 0.0 };
                    let wind = weather.wind.wind(&query);
                    // On a northbound track the along-track wind is v, the cross-track u.
                    let u = 10.0 + 3.0 * (p.lat_deg - 40.0) + 2.0 * p.lon_deg + h / 1000.0;
                    let v = -2.0 + (p.lat_deg - 40.0) - p.lon_deg;
                    // Between samples 1 km apart the field is linear in the distance, the
                    // grid's in the position: they differ by the geodesic's bow in latitude
                    // and longitude, a sagitta of about L^2 tan(lat) / (8 R) = 0.02 m over
                    // L = 1 km, times the gradient of 3 m/s per degree (3e-5 1/s): under
                    // 1e-6 m/s (measured: 9e-8 at 40.5 km).
                    assert!((wind.cross_m_s - u).abs() < 1e-6, "{x} {h}: {} {u}", wind.cross_m_s);
                    assert!((wind.along_m_s - v).abs() < 1e-6, "{x} {h}: {} {v}", wind.along_m_s);
                }
            }
            let (low, high) = weather.isa_dev_range_k.expect("a temperature");
            assert!(low >= -8.0 && high <= -6.5, "{low} {high}");
        }
    }

    #[test]
    fn a_grid_that_misses_the_route_is_an_error_and_one_that_stops_past_it_is_cut_there() {
        let route = pinar1u();
        // PINAR lies at 2.6 deg W: a grid to 3 deg W stops short of it.
        let short = linear_grid(&[-4.0, -3.5, -3.0]);
        let message = format!("{:#}", along_route(&short, &route).expect_err("misses PINAR"));
        assert!(message.contains("grid: the grid (latitude 40 to 41.5 deg, longitude -4 to -3 deg) does not cover the route at"), "{message}");
        assert!(message.contains("before PINAR"), "{message}");
        // A grid to 1 deg W covers the route and the samples stop where the last leg's
        // extension leaves it, past PINAR.
        let grid = linear_grid(&[-4.0, -3.0, -2.0, -1.0]);
        let weather = along_route(&grid, &route).expect("covers the route");
        assert!(weather.covered_m > route.total_m());
        let lon = |x: f64| route.position_at(x).0.lon_deg;
        assert!(lon(weather.covered_m) <= -1.0 && lon(weather.covered_m + SAMPLE_M) > -1.0);
    }
}
