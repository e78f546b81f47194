//! The exports of a campaign flown on a procedure, for the tools of air-traffic research:
//! `traffic.csv`, a table in the conventions of the `traffic` library (one row per sample of
//! every flight and of the reference), and `flights.geojson`, the flown paths and the SID's
//! fixes for geojson.io, QGIS or kepler.gl.
//!
//! Both are built from the flights' trajectory files (so a resumed run exports the flights
//! flown before its interruption too) and from the reference as planned.

use super::config::CampaignConfig;
use super::output::{AIR_DATA, GROUND_TRACK, TrajectoryFile, air_data, ground_track};
use crate::weather::route::RouteWeather;
use anyhow::{Context, Result};
use ilc_atmosphere::units::{FPM_M_S, FT_M, KT_M_S};
use ilc_dynamics::vertical::{H, V, X};
use ilc_planner::Reference;
use ilc_planner::procedure::Route;
use serde_json::{Map, Value, json};
use std::fmt::Write as _;
use std::path::Path;

/// The traffic table's file name.
pub const TRAFFIC: &str = "traffic.csv";
/// The GeoJSON file's name.
pub const GEOJSON: &str = "flights.geojson";
/// The files a run on a procedure writes beside the others: the exports and the map.
pub const FILES: [&str; 3] = [TRAFFIC, GEOJSON, super::map::FIGURE];

/// The columns of `traffic.csv`, in the `traffic` library's names and units.
pub const TRAFFIC_COLUMNS: [&str; 14] = [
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
    "CAS",
];

/// One sample of a track, SI (the exports convert at their edge).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time since the gate, s.
    pub t_s: f64,
    /// Latitude, deg (WGS84).
    pub lat_deg: f64,
    /// Longitude, deg (WGS84).
    pub lon_deg: f64,
    /// Pressure altitude, m.
    pub alt_m: f64,
    /// Ground speed, m/s.
    pub groundspeed_m_s: f64,
    /// Track, deg true.
    pub track_deg: f64,
    /// Vertical rate, m/s.
    pub vertical_rate_m_s: f64,
    /// Mach number.
    pub mach: f64,
    /// True airspeed, m/s.
    pub tas_m_s: f64,
    /// Calibrated airspeed, m/s.
    pub cas_m_s: f64,
}

impl Sample {
    /// Whether the sample has a finite position and altitude (a flight that stopped on a
    /// non-finite state has none there): a track holds only these.
    fn has_position(&self) -> bool {
        [self.lat_deg, self.lon_deg, self.alt_m].iter().all(|v| v.is_finite())
    }
}

/// The samples of one flight, or of the reference, with what names it.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// `<campaign>-<j>`, or `<campaign>-reference`.
    pub flight_id: String,
    /// The flight's number, `None` for the reference.
    pub j: Option<usize>,
    /// A synthetic ICAO 24-bit address, six hex digits: `f` and the flight's number (0 for
    /// the reference) in five, so that it is never all digits (which a table reader would
    /// take for a number). Not the address of a real aircraft.
    pub icao24: String,
    /// A synthetic callsign: `ILC` and the flight's number in four digits, `ILCREF` for the
    /// reference.
    pub callsign: String,
    /// The ICAO type designator of the aircraft that flies it.
    pub typecode: String,
    /// When the track is at its gate, s after the campaign's `start_time`.
    pub gate_s: f64,
    /// The samples, `dt_s` apart from the gate.
    pub samples: Vec<Sample>,
}

impl Track {
    /// Flight `j`'s track, read from its trajectory file in `out`: the true aircraft's, its
    /// samples with a finite position and altitude (a flight that stopped on a non-finite
    /// state ends before it).
    pub fn of_flight(config: &CampaignConfig, out: &Path, j: usize) -> Result<Self> {
        let file = TrajectoryFile::read(out, j)?;
        let columns = ["t_s", "true_h_m", "true_tas_m_s"]
            .into_iter()
            .chain(GROUND_TRACK)
            .chain(AIR_DATA.into_iter().take(2))
            .map(|name| file.column(name))
            .collect::<Result<Vec<_>>>()?;
        let samples = (0..file.samples())
            .map(|k| {
                let c = |i: usize| columns[i][k];
                Sample {
                    t_s: c(0),
                    alt_m: c(1),
                    tas_m_s: c(2),
                    lat_deg: c(3),
                    lon_deg: c(4),
                    track_deg: c(5),
                    groundspeed_m_s: c(6),
                    vertical_rate_m_s: c(7),
                    mach: c(8),
                    cas_m_s: c(9),
                }
            })
            .filter(Sample::has_position)
            .collect();
        Ok(Self {
            flight_id: format!("{}-{j}", config.name),
            j: Some(j),
            icao24: format!("f{j:05x}"),
            callsign: format!("ILC{j:04}"),
            typecode: config.truth_aircraft_code().to_owned(),
            gate_s: config.gate_time_s(j),
            samples,
        })
    }

    /// The reference's track on `route`, as planned: the learner's model in its atmosphere
    /// (ISA and calm air, or its forecast's), at flight 1's gate time.
    pub fn of_reference(config: &CampaignConfig, reference: &Reference, route: &Route) -> Self {
        let params = &config.learner_model;
        let states = &reference.states;
        let samples = (0..states.len())
            .map(|k| {
                let [lat_deg, lon_deg, track_deg, groundspeed_m_s, vertical_rate_m_s] =
                    ground_track(route, states, reference.dt_s, k);
                let isa_dev_k = params.isa_dev_at(states[k][X], states[k][H]);
                let [mach, cas_m_s] = air_data(&states[k], isa_dev_k);
                Sample {
                    t_s: k as f64 * reference.dt_s,
                    lat_deg,
                    lon_deg,
                    alt_m: states[k][H],
                    groundspeed_m_s,
                    track_deg,
                    vertical_rate_m_s,
                    mach,
                    tas_m_s: states[k][V],
                    cas_m_s,
                }
            })
            .filter(Sample::has_position)
            .collect();
        Self {
            flight_id: format!("{}-reference", config.name),
            j: None,
            icao24: format!("f{:05x}", 0),
            callsign: "ILCREF".to_owned(),
            typecode: config.aircraft_code.clone(),
            gate_s: config.gate_time_s(1),
            samples,
        }
    }
}

/// The tracks the exports hold, one at a time: the reference's, then those of flights
/// `1..=flights` read from their trajectory files in `out` (so that a campaign of many
/// flights is never held in memory at once).
fn for_each_track(
    config: &CampaignConfig,
    reference: &Reference,
    route: &Route,
    out: &Path,
    flights: usize,
    mut each: impl FnMut(&Track) -> Result<()>,
) -> Result<()> {
    each(&Track::of_reference(config, reference, route))?;
    for j in 1..=flights {
        each(&Track::of_flight(config, out, j)?)?;
    }
    Ok(())
}

/// The rows of `track` in `traffic.csv`, in the `traffic` library's columns and units:
/// `timestamp` ISO 8601 UTC (`start_time` plus the track's gate time plus the sample's time,
/// to `precision` decimals of a second), position in degrees, altitude in ft (pressure
/// altitude), ground speed in kt, track in degrees true, vertical rate in ft/min, TAS and
/// CAS in kt.
fn traffic_rows(config: &CampaignConfig, track: &Track, precision: usize) -> Result<String> {
    let mut rows = String::new();
    for s in &track.samples {
        let timestamp = config
            .instant(track.gate_s + s.t_s)
            .with_context(|| format!("the timestamp of {} at t = {} s", track.flight_id, s.t_s))?;
        let _ = writeln!(
            rows,
            "{timestamp:.precision$},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            track.flight_id,
            track.icao24,
            track.callsign,
            track.typecode,
            s.lat_deg,
            s.lon_deg,
            s.alt_m / FT_M,
            s.groundspeed_m_s / KT_M_S,
            s.track_deg,
            s.vertical_rate_m_s / FPM_M_S,
            s.mach,
            s.tas_m_s / KT_M_S,
            s.cas_m_s / KT_M_S,
        );
    }
    Ok(rows)
}

/// The GeoJSON Feature of a track: a LineString of `[longitude, latitude, altitude]` (deg,
/// pressure altitude in m) with its names and its start and end times; `None` for a track
/// without samples.
fn track_feature(config: &CampaignConfig, track: &Track) -> Result<Option<Value>> {
    let (Some(first), Some(last)) = (track.samples.first(), track.samples.last()) else {
        return Ok(None);
    };
    let time =
        |s: &Sample| -> Result<String> { Ok(config.instant(track.gate_s + s.t_s)?.to_string()) };
    Ok(Some(json!({
        "type": "Feature",
        "geometry": {
            "type": "LineString",
            "coordinates": track.samples.iter()
                .map(|s| [s.lon_deg, s.lat_deg, s.alt_m])
                .collect::<Vec<_>>(),
        },
        "properties": {
            "kind": if track.j.is_some() { "flight" } else { "reference" },
            "flight_id": track.flight_id,
            "j": track.j,
            "icao24": track.icao24,
            "callsign": track.callsign,
            "typecode": track.typecode,
            "start": time(first)?,
            "stop": time(last)?,
            "altitude_unit": "m (pressure altitude)",
        },
    })))
}

/// The GeoJSON Features of the route: the departure end of the runway and every fix as
/// Points, each fix with its along-track distance and constraints (altitudes in m and ft,
/// speed in m/s and kt).
fn route_features(route: &Route) -> Vec<Value> {
    let point = |name: &str, lat: f64, lon: f64, mut properties: Value| {
        properties["name"] = json!(name);
        json!({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": [lon, lat]},
            "properties": properties,
        })
    };
    let end = route.departure_end;
    let mut features = vec![point(
        "departure end",
        end.lat_deg,
        end.lon_deg,
        json!({"kind": "departure_end", "along_track_m": 0.0}),
    )];
    let feet = |m: Option<f64>| m.map(|m| m / FT_M);
    for fix in &route.fixes {
        features.push(point(
            &fix.name,
            fix.lat_deg,
            fix.lon_deg,
            json!({
                "kind": "fix",
                "along_track_m": fix.along_track_m,
                "min_alt_m": fix.min_alt_m,
                "max_alt_m": fix.max_alt_m,
                "min_alt_ft": feet(fix.min_alt_m),
                "max_alt_ft": feet(fix.max_alt_m),
                "max_speed_cas_m_s": fix.max_speed_cas_m_s,
                "max_speed_cas_kt": fix.max_speed_cas_m_s.map(|v| v / KT_M_S),
            }),
        ));
    }
    features
}

/// Writes the exports into `out`, reading each trajectory file once: `traffic.csv`, one row
/// per sample of the reference and of flights `1..=flights` ([`traffic_rows`]; timestamps in
/// whole seconds when every offset is whole, else milliseconds, one format for the file),
/// and `flights.geojson`, a FeatureCollection (RFC 7946) of the same tracks as LineStrings,
/// then the route's Points, one Feature a line.
pub fn write_exports(
    config: &CampaignConfig,
    reference: &Reference,
    route: &Route,
    out: &Path,
    flights: usize,
) -> Result<()> {
    let whole_seconds = reference.dt_s.fract() == 0.0
        && config.departure_interval_s.fract() == 0.0
        && config.start_time.subsec_nanosecond() == 0;
    let precision = if whole_seconds { 0 } else { 3 };
    use crate::output::write_new_file_with as write;
    write(&out.join(TRAFFIC), true, |traffic: &mut dyn std::io::Write| {
        write(&out.join(GEOJSON), true, |geojson: &mut dyn std::io::Write| {
            writeln!(traffic, "{}", TRAFFIC_COLUMNS.join(","))?;
            geojson.write_all(b"{\"type\": \"FeatureCollection\", \"features\": [\n")?;
            let mut first = true;
            let mut feature = |geojson: &mut dyn std::io::Write, value: &Value| -> Result<()> {
                if !first {
                    geojson.write_all(b",\n")?;
                }
                first = false;
                serde_json::to_writer(&mut *geojson, value)?;
                Ok(())
            };
            for_each_track(config, reference, route, out, flights, |track| {
                traffic.write_all(traffic_rows(config, track, precision)?.as_bytes())?;
                match track_feature(config, track)? {
                    Some(value) => feature(&mut *geojson, &value),
                    None => Ok(()),
                }
            })?;
            for value in route_features(route) {
                feature(&mut *geojson, &value)?;
            }
            geojson.write_all(b"\n]}\n")?;
            Ok(())
        })
    })
}

/// `summary.json`'s `weather`: the truth's weather file and what its edges did to flights
/// `1..=flights` (from their trajectory files in `out`): per flight, the samples below the
/// lowest level and above the highest (where the end level's wind holds) and beyond the
/// along-track distance the grid covers (where the last covered sample's wind holds).
pub fn weather_report(
    config: &CampaignConfig,
    out: &Path,
    flights: usize,
) -> Result<Option<Value>> {
    let Some(weather) = &config.weather else { return Ok(None) };
    let mut per_flight = Vec::with_capacity(flights);
    for j in 1..=flights {
        let file = TrajectoryFile::read(out, j)?;
        let (h, x) = (file.column("true_h_m")?, file.column("true_x_m")?);
        let mut edges = edge_counts(weather, &x, &h);
        edges.insert("j".into(), json!(j));
        per_flight.push(Value::Object(edges));
    }
    let mut report = weather_description(config, weather)?;
    report.insert("flights".into(), Value::Array(per_flight));
    Ok(Some(Value::Object(report)))
}

/// `summary.json`'s `forecast`: the learner's forecast file (`[learning.weather]`) and what
/// its edges did to the reference planned in it, as `weather` reports the flights'.
pub fn forecast_report(config: &CampaignConfig, reference: &Reference) -> Result<Option<Value>> {
    let Some(forecast) = &config.forecast else { return Ok(None) };
    let column = |i: usize| -> Vec<f64> { reference.states.iter().map(|s| s[i]).collect() };
    let mut report = weather_description(config, forecast)?;
    report.insert("reference".into(), Value::Object(edge_counts(forecast, &column(X), &column(H))));
    Ok(Some(Value::Object(report)))
}

/// A weather file as read: its source, times (UTC), levels, how far it covers the route and
/// the range of its temperature's deviation from ISA there.
fn weather_description(
    config: &CampaignConfig,
    weather: &RouteWeather,
) -> Result<Map<String, Value>> {
    let times: Vec<String> = weather
        .wind
        .times_s()
        .iter()
        .map(|s| config.instant(*s).map(|t| t.to_string()))
        .collect::<Result<_>>()?;
    let isa_dev = weather.isa_dev_range_k.map(|(low, high)| json!([low, high]));
    Ok(Map::from_iter([
        ("source".to_owned(), json!(weather.source)),
        ("times".to_owned(), json!(times)),
        ("levels_m".to_owned(), json!(weather.wind.altitudes_m())),
        ("covered_along_track_m".to_owned(), json!(weather.covered_m)),
        ("isa_dev_k_range_along_route".to_owned(), json!(isa_dev)),
    ]))
}

/// The samples of a path (along-track `x`, altitude `h`) below the weather's lowest level
/// and above its highest (where the end level's values hold) and beyond the along-track
/// distance the grid covers (where the last covered sample's hold).
fn edge_counts(weather: &RouteWeather, x: &[f64], h: &[f64]) -> Map<String, Value> {
    let levels_m = weather.wind.altitudes_m();
    let (lowest, highest) = (levels_m[0], levels_m[levels_m.len() - 1]);
    let count = |f: &dyn Fn(usize) -> bool| json!((0..h.len()).filter(|&k| f(k)).count());
    Map::from_iter([
        ("samples_below_lowest_level".to_owned(), count(&|k| h[k] < lowest)),
        ("samples_above_highest_level".to_owned(), count(&|k| h[k] > highest)),
        ("samples_beyond_grid".to_owned(), count(&|k| x[k] > weather.covered_m)),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::output::GROUND_TRACK;

    #[test]
    fn a_track_leaves_out_the_samples_without_a_finite_position() {
        let dir = crate::testing::scratch("export-track");
        let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/campaigns");
        let config = CampaignConfig::load(&fixtures.join("quick.toml")).expect("quick.toml");
        // A trajectory file of three samples, the last non-finite (a flight that stopped on
        // a non-finite state), in the columns the track reads.
        let mut names = vec!["t_s", "true_h_m", "true_tas_m_s"];
        names.extend(GROUND_TRACK);
        names.extend(["true_mach", "true_cas_m_s"]);
        let row = |t: f64, value: f64| {
            let mut cells = vec![t.to_string()];
            cells.extend((1..names.len()).map(|_| value.to_string()));
            cells.join(",")
        };
        let text = format!(
            "{}\n{}\n{}\n{}\n",
            names.join(","),
            row(0.0, 1.0),
            row(2.0, 2.0),
            row(4.0, f64::NAN)
        );
        std::fs::create_dir_all(dir.join("trajectories")).expect("dir");
        std::fs::write(dir.join("trajectories/flight_2.csv"), text).expect("write");
        let track = Track::of_flight(&config, &dir, 2).expect("reads");
        assert_eq!(track.samples.len(), 2);
        assert_eq!(track.samples[1].t_s, 2.0);
        assert_eq!(track.samples[1].lat_deg, 2.0);
        assert_eq!((track.flight_id.as_str(), track.icao24.as_str()), ("quick-2", "f00002"));
        assert_eq!(track.gate_s, config.departure_interval_s);
    }
}
