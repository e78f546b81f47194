//! The GRIB2 reader: u, v and (if present) t on isobaric levels of a regular latitude/longitude
//! grid, read into a [`WeatherGrid`].
//!
//! The file is decoded by the `grib` crate without its C libraries, so it reads simple packing
//! (data representation template 5.0), complex packing (5.2) and complex packing with spatial
//! differencing (5.3), which cover ERA5 and GFS; other packings (JPEG 2000, PNG, CCSDS, ...) are
//! an error that says how to repack the file with ecCodes.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use grib::{Code, Grib2SubmessageDecoder, LatLons};
use jiff::{SignedDuration, Timestamp, civil, tz::Offset};

use super::grid::WeatherGrid;

/// The isobaric surface (GRIB2 code table 4.5), its value in Pa.
const ISOBARIC_SURFACE: u8 = 100;
/// The packings that decode without C libraries (code table 5.0).
const SUPPORTED_PACKINGS: [u16; 3] = [0, 2, 3];
/// How to turn any packing into one the reader decodes.
const REPACK_HINT: &str = "repack it with ecCodes: grib_set -r -s packingType=grid_simple \
                           in.grib2 out.grib2";

/// The fields the reader keeps, in the order of the value arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Field {
    U,
    V,
    T,
}

impl Field {
    /// The field of a (discipline, category, number) of GRIB2 code tables 0.0, 4.1 and 4.2.
    fn of(discipline: u8, category: u8, number: u8) -> Option<Field> {
        match (discipline, category, number) {
            (0, 2, 2) => Some(Field::U),
            (0, 2, 3) => Some(Field::V),
            (0, 0, 0) => Some(Field::T),
            _ => None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Field::U => "u",
            Field::V => "v",
            Field::T => "t",
        }
    }

    fn description(self) -> &'static str {
        match self {
            Field::U => "u wind (discipline 0, category 2, number 2)",
            Field::V => "v wind (discipline 0, category 2, number 3)",
            Field::T => "temperature (discipline 0, category 0, number 0)",
        }
    }
}

/// A level's key: its pressure in mPa, so that equal levels compare equal whatever their scale
/// factor in the file.
type LevelKey = i64;

/// The grid of the first message kept: its section 3 (compared with every other message's), a
/// label for errors, and its points' latitudes and longitudes in the scan order of the values.
struct FirstGrid {
    section3: Vec<u8>,
    label: String,
    latlons: Vec<(f64, f64)>,
}

/// The decoded values of one field at one valid time and level, in the file's scan order.
struct Layer {
    label: String,
    values: Vec<f64>,
}

/// Reads the GRIB2 file at `path` into a [`WeatherGrid`], with valid times in s after
/// `start_time`.
///
/// Keeps u wind, v wind and temperature on isobaric levels; ignores other parameters. Requires u
/// and v at every valid time and level present, the same regular latitude/longitude grid in every
/// message kept, and t everywhere or nowhere. Latitudes are sorted ascending (GRIB files often
/// scan north to south); longitudes are kept as the file gives them (GRIB2 stores `0..360`),
/// unless the grid crosses the 0/360 meridian, where they become `-180..180`. An error names the
/// file and what is wrong.
pub fn read(path: &Path, start_time: Timestamp) -> Result<WeatherGrid> {
    let source = path
        .file_name()
        .map_or_else(|| path.display().to_string(), |name| name.to_string_lossy().into_owned());
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    check_messages(&source, &bytes)?;
    let grib2 = grib::from_bytes(&bytes)
        .map_err(|error| anyhow!("{source}: not a readable GRIB2 file: {error}"))?;

    let mut grid: Option<FirstGrid> = None;
    let mut layers: BTreeMap<(Field, i64, LevelKey), Layer> = BTreeMap::new();
    let mut pressures_pa: BTreeMap<LevelKey, f64> = BTreeMap::new();
    let mut valid_times: BTreeMap<i64, Timestamp> = BTreeMap::new();

    for (index, submessage) in grib2.iter() {
        let message = message_label(index);
        let discipline = submessage.indicator().discipline;
        let prod_def = submessage.prod_def();
        let (Some(category), Some(number)) =
            (prod_def.parameter_category(), prod_def.parameter_number())
        else {
            // A product definition template the crate does not know: not one of ours (u, v and t
            // of analyses and forecasts come in template 4.0 or its ensemble variants).
            continue;
        };
        let Some(field) = Field::of(discipline, category, number) else { continue };
        let name = field.name();

        let (surface, _) = prod_def
            .fixed_surfaces()
            .ok_or_else(|| anyhow!("{source}: {message}: {name} has no fixed surface"))?;
        if surface.surface_type != ISOBARIC_SURFACE {
            bail!(
                "{source}: {message}: {name} is on surfaces of type {} (GRIB2 code table 4.5), \
                 not on isobaric surfaces (type 100); the reader takes pressure levels only: keep \
                 them with ecCodes: grib_copy -w typeOfLevel=isobaricInhPa in.grib2 out.grib2",
                surface.surface_type
            );
        }
        let pressure_pa = surface.value();
        if !(pressure_pa > 0.0) || !pressure_pa.is_finite() {
            bail!("{source}: {message}: {name} is on an isobaric surface of {pressure_pa} Pa");
        }
        let valid_time = valid_time(&source, &message, &submessage)?;
        let place = format!("{} hPa, {valid_time}", pressure_pa / 100.0);

        let grid_template = submessage.grid_def().grid_tmpl_num();
        if grid_template != 0 {
            bail!(
                "{source}: {message}: {name} at {place} is on grid definition template 3.{grid_template}, \
                 not on a regular latitude/longitude grid (template 3.0)"
            );
        }
        let grid_bytes: Vec<u8> = submessage.grid_def().iter().copied().collect();
        match &grid {
            None => {
                let latlons: Vec<(f64, f64)> = submessage
                    .latlons_unchecked()
                    .map_err(|error| anyhow!("{source}: {message}: the grid: {error}"))?
                    .collect();
                let label = format!("{message} ({name} at {place})");
                grid = Some(FirstGrid { section3: grid_bytes, label, latlons });
            }
            Some(FirstGrid { section3, label: first, .. }) if *section3 != grid_bytes => {
                bail!(
                    "{source}: {message} ({name} at {place}) is on another grid than {first}; \
                     the reader takes one grid for the whole file"
                );
            }
            Some(_) => {}
        }

        let packing = submessage.repr_def().repr_tmpl_num();
        if !SUPPORTED_PACKINGS.contains(&packing) {
            bail!(
                "{source}: {message} ({name} at {place}) is packed with data representation \
                 template 5.{packing} ({}), which this build does not decode (it reads simple \
                 packing 5.0 and complex packing 5.2 and 5.3); {REPACK_HINT}",
                packing_name(packing)
            );
        }
        // Octet 48 of template 5.3 (the payload starts at octet 6): the order of spatial
        // differencing, 1 or 2. ecCodes 2.28 writes 0 (reserved) for its
        // grid_complex_spatial_differencing, which the grib crate does not decode.
        let order = submessage.repr_def().iter().nth(42).copied();
        if packing == 3 && !matches!(order, Some(1 | 2)) {
            bail!(
                "{source}: {message} ({name} at {place}) is packed with template 5.3 (complex \
                 packing with spatial differencing) of order {}, not 1 or 2 (ecCodes 2.28 writes \
                 order 0 for grid_complex_spatial_differencing); {REPACK_HINT}",
                order.map_or_else(|| "missing".to_owned(), |order| order.to_string())
            );
        }
        let decoder = Grib2SubmessageDecoder::from(submessage)
            .map_err(|error| anyhow!("{source}: {message} ({name} at {place}): {error}"))?;
        let values: Vec<f64> = decoder
            .dispatch()
            .map_err(|error| anyhow!("{source}: {message} ({name} at {place}): {error}"))?
            .map(f64::from)
            .collect();
        let missing = values.iter().filter(|value| !value.is_finite()).count();
        if missing > 0 {
            bail!(
                "{source}: {message}: {name} at {place} has {missing} missing values (a bit map); \
                 the reader needs complete fields"
            );
        }

        let level = (pressure_pa * 1000.0).round() as LevelKey;
        let time_s = valid_time.duration_since(start_time).as_secs();
        pressures_pa.insert(level, pressure_pa);
        valid_times.insert(time_s, valid_time);
        let layer = Layer { label: message.clone(), values };
        if let Some(earlier) = layers.insert((field, time_s, level), layer) {
            bail!("{source}: {message} and {} both give {name} at {place}", earlier.label);
        }
    }

    let Some(FirstGrid { latlons, .. }) = grid else {
        bail!(
            "{source}: no {} and no {} on isobaric levels",
            Field::U.description(),
            Field::V.description()
        );
    };
    for field in [Field::U, Field::V] {
        if !layers.keys().any(|(f, _, _)| *f == field) {
            bail!("{source}: no {} on isobaric levels", field.description());
        }
    }
    let has_t = layers.keys().any(|(f, _, _)| *f == Field::T);

    // Levels by increasing pressure altitude, i.e. decreasing pressure.
    let levels: Vec<LevelKey> = pressures_pa.keys().rev().copied().collect();
    let times: Vec<i64> = valid_times.keys().copied().collect();
    let (lats_deg, lons_deg, node_of_value) = axes(&source, &latlons)?;
    let nodes_per_layer = lats_deg.len() * lons_deg.len();

    let mut fields = vec![Field::U, Field::V];
    if has_t {
        fields.push(Field::T);
    }
    let nodes = times.len() * levels.len() * nodes_per_layer;
    let mut values: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(nodes));
    for &time_s in &times {
        for &level in &levels {
            for &field in &fields {
                let Some(layer) = layers.get(&(field, time_s, level)) else {
                    let also = if field == Field::T {
                        " (t is given at other times or levels: it must be complete or absent)"
                    } else {
                        ""
                    };
                    bail!(
                        "{source}: no {} at {} hPa, {}{also}",
                        field.name(),
                        pressures_pa[&level] / 100.0,
                        valid_times[&time_s]
                    );
                };
                if layer.values.len() != node_of_value.len() {
                    bail!(
                        "{source}: {}: {} values for a grid of {} points",
                        layer.label,
                        layer.values.len(),
                        node_of_value.len()
                    );
                }
                let target = &mut values[field as usize];
                let start = target.len();
                target.resize(start + nodes_per_layer, f64::NAN);
                for (value, node) in layer.values.iter().zip(&node_of_value) {
                    target[start + node] = *value;
                }
            }
        }
    }

    let [u_m_s, v_m_s, t_k] = values;
    let weather = WeatherGrid {
        source,
        times_s: times.iter().map(|&s| s as f64).collect(),
        levels_m: levels
            .iter()
            .map(|level| ilc_atmosphere::isa::pressure_altitude(pressures_pa[level]))
            .collect(),
        lats_deg,
        lons_deg,
        u_m_s,
        v_m_s,
        t_k: has_t.then_some(t_k),
    };
    weather.validate()?;
    Ok(weather)
}

/// "message 3" (1-based, as `grib_ls` counts), or "message 3, field 2" within a message that
/// holds several fields.
fn message_label((message, submessage): (usize, usize)) -> String {
    if submessage == 0 {
        format!("message {}", message + 1)
    } else {
        format!("message {}, field {}", message + 1, submessage + 1)
    }
}

/// Walks the file's messages by their own lengths before the `grib` crate parses it, so that a
/// GRIB1 file, a truncated file and a file without GRIB data get errors that say so.
fn check_messages(source: &str, bytes: &[u8]) -> Result<()> {
    let find_marker = |from: usize| {
        bytes
            .get(from..)
            .and_then(|rest| rest.windows(4).position(|w| w == b"GRIB"))
            .map(|k| k + from)
    };
    let Some(mut start) = find_marker(0) else {
        bail!("{source}: not a GRIB file (no \"GRIB\" marker)");
    };
    let mut number = 1;
    loop {
        let edition = bytes.get(start + 7).copied().ok_or_else(|| {
            anyhow!("{source}: truncated: message {number} at byte {start} ends within its header")
        })?;
        match edition {
            2 => {}
            1 => bail!(
                "{source}: message {number} is GRIB edition 1, and this reader reads GRIB2 \
                 only. ERA5 pressure-level files come as GRIB1 unless GRIB2 is requested; \
                 convert the file with ecCodes: grib_set -s edition=2 in.grib out.grib2"
            ),
            edition => bail!("{source}: message {number} is GRIB edition {edition}, not 2"),
        }
        let header = bytes.get(start..start + 16).ok_or_else(|| {
            anyhow!("{source}: truncated: message {number} at byte {start} ends within its header")
        })?;
        let mut length = [0u8; 8];
        length.copy_from_slice(&header[8..16]);
        let length = u64::from_be_bytes(length);
        let available = (bytes.len() - start) as u64;
        if length > available {
            bail!(
                "{source}: truncated: message {number} at byte {start} is {length} bytes long, \
                 but the file ends {available} bytes after its start"
            );
        }
        let end = start + length as usize;
        if length < 20 || &bytes[end - 4..end] != b"7777" {
            bail!(
                "{source}: damaged: message {number} at byte {start} does not end with \"7777\" \
                 after its {length} bytes"
            );
        }
        match find_marker(end) {
            Some(next) => start = next,
            None => return Ok(()),
        }
        number += 1;
    }
}

/// The message's valid time: its reference time (section 1) plus its forecast time (section 4).
fn valid_time<R>(
    source: &str,
    message: &str,
    submessage: &grib::SubMessage<R>,
) -> Result<Timestamp> {
    let reference = submessage.identification().ref_time_unchecked();
    let reference = civil::DateTime::new(
        i16::try_from(reference.year).unwrap_or(i16::MAX),
        i8::try_from(reference.month).unwrap_or(i8::MAX),
        i8::try_from(reference.day).unwrap_or(i8::MAX),
        i8::try_from(reference.hour).unwrap_or(i8::MAX),
        i8::try_from(reference.minute).unwrap_or(i8::MAX),
        i8::try_from(reference.second).unwrap_or(i8::MAX),
        0,
    )
    .and_then(|time| Offset::UTC.to_timestamp(time))
    .map_err(|error| {
        anyhow!(
            "{source}: {message}: reference time {:04}-{:02}-{:02} {:02}:{:02}:{:02}: {error}",
            reference.year,
            reference.month,
            reference.day,
            reference.hour,
            reference.minute,
            reference.second
        )
    })?;
    let forecast = submessage
        .prod_def()
        .forecast_time()
        .ok_or_else(|| anyhow!("{source}: {message}: no forecast time"))?;
    let unit = match forecast.unit {
        Code::Name(unit) => u8::from(unit),
        Code::Num(unit) => unit,
    };
    // GRIB2 code table 4.4.
    let unit_s: i64 = match unit {
        0 => 60,
        1 => 3600,
        2 => 86_400,
        10 => 3 * 3600,
        11 => 6 * 3600,
        12 => 12 * 3600,
        13 => 1,
        _ => bail!(
            "{source}: {message}: forecast time in unit {unit} of GRIB2 code table 4.4; the reader \
             takes seconds, minutes, hours and days"
        ),
    };
    let forecast = SignedDuration::from_secs(i64::from(forecast.value) * unit_s);
    reference
        .checked_add(forecast)
        .map_err(|error| anyhow!("{source}: {message}: valid time: {error}"))
}

/// The latitude and longitude axes of a regular grid from its points in scan order, each strictly
/// increasing, and for each value of a field (in scan order) its node `i * lons + j`.
type Axes = (Vec<f64>, Vec<f64>, Vec<usize>);

fn axes(source: &str, latlons: &[(f64, f64)]) -> Result<Axes> {
    let distinct = |values: &mut dyn Iterator<Item = f64>| -> Vec<f64> {
        let mut values: Vec<f64> = values.collect();
        values.sort_by(f64::total_cmp);
        values.dedup();
        values
    };
    let lats = distinct(&mut latlons.iter().map(|&(lat, _)| lat));
    let lons_in_file = distinct(&mut latlons.iter().map(|&(_, lon)| lon));
    // A grid across the 0/360 meridian (e.g. 350..10 E) has the longitudes 0..10 and 350..359,
    // with one wide gap between them: place its western part below 0, so that its longitudes
    // increase across the grid.
    let gaps: Vec<f64> = lons_in_file.windows(2).map(|w| w[1] - w[0]).collect();
    let (min_gap, max_gap) =
        gaps.iter().fold((f64::INFINITY, 0.0_f64), |(min, max), &gap| (min.min(gap), max.max(gap)));
    let crosses_meridian = max_gap > 1.5 * min_gap && lons_in_file.iter().any(|&lon| lon >= 180.0);
    let unwrap = |lon: f64| if crosses_meridian && lon >= 180.0 { lon - 360.0 } else { lon };
    let lons = distinct(&mut lons_in_file.iter().map(|&lon| unwrap(lon)));
    if lats.len() * lons.len() != latlons.len() {
        bail!(
            "{source}: the grid's {} points do not form {} latitudes x {} longitudes",
            latlons.len(),
            lats.len(),
            lons.len()
        );
    }
    let index = |axis: &[f64]| -> HashMap<u64, usize> {
        axis.iter().enumerate().map(|(k, &value)| (value.to_bits(), k)).collect()
    };
    let (lat_index, lon_index) = (index(&lats), index(&lons));
    let mut seen = vec![false; latlons.len()];
    let mut node_of_value = Vec::with_capacity(latlons.len());
    for &(lat, lon) in latlons {
        // Both lookups succeed: the axes hold every value of the points, by construction.
        let (Some(&i), Some(&j)) =
            (lat_index.get(&lat.to_bits()), lon_index.get(&unwrap(lon).to_bits()))
        else {
            bail!("{source}: internal error: grid point ({lat}, {lon}) not on the axes");
        };
        let node = i * lons.len() + j;
        if std::mem::replace(&mut seen[node], true) {
            bail!("{source}: the grid has the point ({lat}, {lon}) twice");
        }
        node_of_value.push(node);
    }
    Ok((lats, lons, node_of_value))
}

/// The name of a data representation template (GRIB2 code table 5.0), for the error.
fn packing_name(template: u16) -> &'static str {
    match template {
        0 => "simple packing",
        2 => "complex packing",
        3 => "complex packing with spatial differencing",
        4 => "IEEE floating point",
        40 => "JPEG 2000",
        41 => "PNG",
        42 => "CCSDS",
        50 | 51 => "spectral",
        61 => "simple packing with logarithmic preprocessing",
        200 => "run length",
        _ => "see GRIB2 code table 5.0",
    }
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;

    /// A file of `fixtures/weather`, made by `fixtures/weather/make-grib.sh` with ecCodes.
    fn fixture(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/weather").join(name)
    }

    /// 2026-01-15T05:30:00Z: half an hour before the fixtures' reference time, so that the
    /// valid times are not the steps themselves.
    fn start_time() -> Timestamp {
        Timestamp::from_second(1_768_455_000).expect("a valid timestamp")
    }

    /// ISA pressure altitude, m, written out independently of `ilc_atmosphere`: the troposphere
    /// `T0 / L (1 - (p / p0)^(R L / g0))` and the isothermal layer above 11 km.
    fn isa_altitude_m(p_pa: f64) -> f64 {
        let (t0, lapse, r, g0, p0): (f64, f64, f64, f64, f64) =
            (288.15, 0.0065, 287.05287, 9.80665, 101_325.0);
        let p11 = p0 * (1.0 - lapse * 11_000.0 / t0).powf(g0 / (r * lapse));
        if p_pa >= p11 {
            t0 / lapse * (1.0 - (p_pa / p0).powf(r * lapse / g0))
        } else {
            11_000.0 + r * (t0 - lapse * 11_000.0) / g0 * (p11 / p_pa).ln()
        }
    }

    /// One line of a `grib_get_data -p shortName,level,step` dump.
    struct DumpLine {
        lat: f64,
        lon: f64,
        value: f64,
        name: String,
        level_hpa: f64,
        step_h: f64,
    }

    fn dump(name: &str) -> Vec<DumpLine> {
        let text = std::fs::read_to_string(fixture(name)).expect("the dump is committed");
        // grib_get_data prints a header line before each message's values.
        text.lines()
            .filter(|line| !line.starts_with("Latitude"))
            .map(|line| {
                let fields: Vec<&str> = line.split_whitespace().collect();
                let number = |k: usize| fields[k].parse::<f64>().expect("a number in the dump");
                DumpLine {
                    lat: number(0),
                    lon: number(1),
                    value: number(2),
                    name: fields[3].to_owned(),
                    level_hpa: number(4),
                    step_h: number(5),
                }
            })
            .collect()
    }

    /// Decodes `name.grib2` and holds every node to the ecCodes dump `name.dump.txt`; checks the
    /// axes against `levels_hpa` and `steps_h`, and returns the largest relative difference.
    ///
    /// The dump prints each value to 8 significant digits (5e-9 relative) from ecCodes' decoding
    /// in double; the `grib` crate decodes to f32, whose rounding is 6e-8 relative per
    /// operation. Both decode the same packed integers, so they agree to a few f32 roundings:
    /// the tolerance is 1e-6 relative, about 16 f32 ulps, far below the 16-bit packing's own
    /// step (about 1e-5 of a field's range) that a wrong reference, scale or node would show.
    fn check_against_dump(name: &str, levels_hpa: &[f64], steps_h: &[f64]) -> f64 {
        let weather =
            read(&fixture(&format!("{name}.grib2")), start_time()).expect("the fixture reads");
        assert_eq!(weather.source, format!("{name}.grib2"));
        let reference_s = 1800.0;
        let expected_times: Vec<f64> = steps_h.iter().map(|h| reference_s + h * 3600.0).collect();
        assert_eq!(weather.times_s, expected_times);
        assert_eq!(weather.levels_m.len(), levels_hpa.len());
        for (level_m, p_hpa) in weather.levels_m.iter().zip(levels_hpa) {
            approx::assert_abs_diff_eq!(*level_m, isa_altitude_m(p_hpa * 100.0), epsilon = 0.01);
        }
        let lines = dump(&format!("{name}.dump.txt"));
        let fields = 3;
        assert_eq!(lines.len(), weather.nodes() * fields, "one dump line per node and field");
        let position = |axis: &[f64], value: f64, what: &str| {
            // The dump prints latitudes and longitudes to 0.01 deg.
            axis.iter()
                .position(|a| (a - value).abs() < 0.006)
                .unwrap_or_else(|| panic!("{what} {value} of the dump is not on the grid's axis"))
        };
        let t_k = weather.t_k.as_ref().expect("the fixture has t");
        let mut worst = 0.0_f64;
        for line in &lines {
            let t = position(&weather.times_s, reference_s + line.step_h * 3600.0, "time");
            let l = levels_hpa.iter().position(|p| *p == line.level_hpa).expect("a level");
            let i = position(&weather.lats_deg, line.lat, "latitude");
            let j = position(&weather.lons_deg, line.lon, "longitude");
            let k = weather.index(t, l, i, j);
            let ours = match line.name.as_str() {
                "u" => weather.u_m_s[k],
                "v" => weather.v_m_s[k],
                "t" => t_k[k],
                other => panic!("unexpected field {other} in the dump"),
            };
            let relative = (ours - line.value).abs() / line.value.abs().max(1e-3);
            assert!(
                relative <= 1e-6,
                "{name}: {} at {} hPa, step {} h, ({}, {}): ours {ours}, ecCodes {}",
                line.name,
                line.level_hpa,
                line.step_h,
                line.lat,
                line.lon,
                line.value
            );
            worst = worst.max(relative);
        }
        eprintln!("{name}: largest relative difference to the ecCodes dump {worst:.2e}");
        worst
    }

    #[test]
    fn tiny_simple_matches_the_ecc_codes_dump() {
        check_against_dump("tiny-simple", &[850.0, 500.0], &[0.0, 1.0]);
        let weather = read(&fixture("tiny-simple.grib2"), start_time()).expect("reads");
        // North to south in the file, ascending here; longitudes as GRIB2 stores them.
        assert_eq!(weather.lats_deg, [48.0, 49.0, 50.0]);
        assert_eq!(weather.lons_deg, [356.0, 357.0, 358.0, 359.0]);
    }

    #[test]
    fn tiny_complex_packing_with_steps_in_minutes_matches_the_ecc_codes_dump() {
        check_against_dump("tiny-complex", &[850.0, 500.0], &[0.0, 1.0]);
    }

    #[test]
    fn tiny_spatial_differencing_of_the_second_order_matches_the_ecc_codes_dump() {
        // Template 5.3 with second-order spatial differencing, as GFS packs its fields,
        // written and dumped by ecCodes 2.50 (make-grib.sh).
        check_against_dump("tiny-spatial", &[850.0, 500.0], &[0.0, 1.0]);
    }

    #[test]
    fn the_two_packings_give_the_same_field() {
        // The same formula packed two ways: equal to the packings' precision (16 bits over a
        // range of at most 10 m/s or 30 K: 5e-4).
        let simple = read(&fixture("tiny-simple.grib2"), start_time()).expect("reads");
        let complex = read(&fixture("tiny-complex.grib2"), start_time()).expect("reads");
        assert_eq!(simple.times_s, complex.times_s);
        assert_eq!(simple.lats_deg, complex.lats_deg);
        for (a, b) in simple.u_m_s.iter().zip(&complex.u_m_s) {
            approx::assert_abs_diff_eq!(a, b, epsilon = 5e-4);
        }
    }

    #[test]
    fn tiny_simple_follows_its_formula() {
        // u = 10 + 1.5 dlat + 0.7 dlon + 0.01 dp + 0.3 s (make-grib.sh): a swapped or reversed
        // axis would break it. 16 bits over the range of u (about 9 m/s) resolve 2e-4 m/s.
        let weather = read(&fixture("tiny-simple.grib2"), start_time()).expect("reads");
        let levels_hpa = [850.0, 500.0];
        for (t, step) in [0.0, 1.0].iter().enumerate() {
            for (l, p) in levels_hpa.iter().enumerate() {
                for (i, lat) in weather.lats_deg.iter().enumerate() {
                    for (j, lon) in weather.lons_deg.iter().enumerate() {
                        let (dlat, dlon, dp) = (lat - 48.0, lon - 356.0, 1000.0 - p);
                        let u = 10.0 + 1.5 * dlat + 0.7 * dlon + 0.01 * dp + 0.3 * step;
                        let v = -3.0 + 0.4 * dlon - 0.9 * dlat + 0.005 * dp + 0.1 * step;
                        let ([u_read, v_read], _) = weather.at(t, l, i, j);
                        approx::assert_abs_diff_eq!(u_read, u, epsilon = 2e-4);
                        approx::assert_abs_diff_eq!(v_read, v, epsilon = 2e-4);
                    }
                }
            }
        }
    }

    #[test]
    fn madrid_matches_the_ecc_codes_dump() {
        let levels_hpa = [1000.0, 925.0, 850.0, 700.0, 600.0, 500.0, 400.0, 300.0, 250.0, 200.0];
        check_against_dump("LEMD-2026-01-15", &levels_hpa, &[0.0, 1.0, 2.0, 3.0]);
        let weather = read(&fixture("LEMD-2026-01-15.grib2"), start_time()).expect("reads");
        let expected_lats: Vec<f64> = (0..7).map(|k| 40.0 + 0.25 * f64::from(k)).collect();
        let expected_lons: Vec<f64> = (0..12).map(|k| 356.0 + 0.25 * f64::from(k)).collect();
        assert_eq!(weather.lats_deg, expected_lats);
        assert_eq!(weather.lons_deg, expected_lons);
        // 850 hPa is about 1457 m in the ISA.
        approx::assert_abs_diff_eq!(weather.levels_m[2], 1457.0, epsilon = 1.0);
    }

    #[test]
    fn madrid_is_a_january_morning_westerly() {
        // The field make-grib.sh describes: about 15 kt from 270 deg near the ground, about
        // 80 kt from about 290 deg at FL330 (262 hPa, between the 300 and 250 hPa levels),
        // 3 % stronger per hour, and about ISA-8 K low down.
        let weather = read(&fixture("LEMD-2026-01-15.grib2"), start_time()).expect("reads");
        let kt = 1852.0 / 3600.0;
        // Near the grid's centre (40.75 N, 357.5 E), where the horizontal factor is about 1.
        let (i, j) = (3, 6);
        let wind = |t: usize, l: usize| {
            let ([u, v], temperature) = weather.at(t, l, i, j);
            let speed_kt = u.hypot(v) / kt;
            let from_deg = (-u).atan2(-v).to_degrees().rem_euclid(360.0);
            (speed_kt, from_deg, temperature.expect("t"))
        };
        let (ground_kt, ground_from, ground_t) = wind(0, 0);
        assert!((14.0..17.0).contains(&ground_kt), "{ground_kt} kt at 1000 hPa");
        assert!((269.0..273.0).contains(&ground_from), "from {ground_from} at 1000 hPa");
        let isa_t = 288.15 - 0.0065 * isa_altitude_m(100_000.0);
        approx::assert_abs_diff_eq!(ground_t - isa_t, -8.0, epsilon = 0.1);
        let (high_kt, high_from, _) = wind(0, 8);
        assert!((80.0..86.0).contains(&high_kt), "{high_kt} kt at 250 hPa");
        assert!((288.0..292.0).contains(&high_from), "from {high_from} at 250 hPa");
        let (later_kt, _, later_t) = wind(3, 0);
        approx::assert_relative_eq!(later_kt / ground_kt, 1.09, max_relative = 1e-3);
        assert!((2.5..3.0).contains(&(later_t - ground_t)), "{} K in 3 h", later_t - ground_t);
    }

    fn error(name: &str) -> String {
        let error = read(&fixture(name), start_time()).expect_err("the fixture is refused");
        let text = format!("{error:#}");
        assert!(text.contains(name), "the error names the file: {text}");
        text
    }

    #[test]
    fn errors_name_the_file_and_what_is_wrong() {
        let cases: [(&str, &[&str]); 8] = [
            ("tiny.grib1", &["GRIB edition 1", "ERA5", "grib_set -s edition=2 in.grib out.grib2"]),
            ("tiny-no-v.grib2", &["no v wind (discipline 0, category 2, number 3)"]),
            ("tiny-truncated.grib2", &["truncated", "message 5"]),
            (
                "tiny-ccsds.grib2",
                &["message 1", "template 5.42 (CCSDS)", "grib_set -r -s packingType=grid_simple"],
            ),
            ("tiny-gap-v.grib2", &["no v at 500 hPa, 2026-01-15T07:00:00Z"]),
            (
                "tiny-height.grib2",
                &[
                    "message 10: u",
                    "surfaces of type 103",
                    "grib_copy -w typeOfLevel=isobaricInhPa",
                ],
            ),
            (
                "tiny-spatial-order0.grib2",
                &["message 1", "template 5.3", "of order 0", "grid_simple"],
            ),
            ("tiny-gap-t.grib2", &["no t at 850 hPa, 2026-01-15T06:00:00Z", "complete or absent"]),
        ];
        for (name, needles) in cases {
            let text = error(name);
            eprintln!("{text}");
            for needle in needles {
                assert!(text.contains(needle), "{name}: {needle:?} not in {text:?}");
            }
        }
    }
}
