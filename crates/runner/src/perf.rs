//! `ilc perf`: the performance model evaluated at the points of a CSV file.

use anyhow::{Context, Result, bail};
use ilc_atmosphere::isa::{self, Atmosphere};
use ilc_atmosphere::speed;
use ilc_bada::{Aircraft, BadaDir, Configuration};
use std::fmt::Write as _;
use std::path::Path;

/// Input columns, in the order the header must name them.
pub const INPUT_COLUMNS: [&str; 4] = ["alt_m", "tas_m_s", "mass_kg", "isa_dev_k"];

/// Output columns, in order.
pub const OUTPUT_COLUMNS: [&str; 20] = [
    "alt_m",
    "tas_m_s",
    "mass_kg",
    "isa_dev_k",
    "temp_k",
    "pressure_pa",
    "density_kg_m3",
    "sound_speed_m_s",
    "cas_m_s",
    "mach",
    "cl",
    "cd",
    "drag_n",
    "thrust_max_climb_n",
    "fuel_flow_nominal_kg_s",
    "fuel_flow_at_max_climb_kg_s",
    "vstall_cas_m_s",
    "vmin_cas_m_s",
    "vmax_cas_m_s",
    "h_max_m",
];

/// Largest temperature deviation accepted, K.
const MAX_ISA_DEV_K: f64 = 60.0;
/// Lowest pressure altitude accepted, m.
const MIN_ALT_M: f64 = -1000.0;

/// The aircraft from a model directory, or the bundled open A320 without one.
pub fn load_aircraft(bada_dir: Option<&Path>, code: &str) -> Result<Aircraft> {
    match bada_dir {
        Some(dir) => Ok(BadaDir::open(dir)?.aircraft(code)?),
        None => {
            let bundled = ilc_bada::bundled::open_a320()?;
            let known = ["A320", "A320__"];
            if !known.iter().any(|k| k.eq_ignore_ascii_case(code.trim())) {
                bail!(
                    "the {} data set holds only the A320 (--aircraft A320); for {code:?} pass \
                     --bada-dir with a BADA 3 model directory",
                    ilc_bada::bundled::BUNDLED_NAME
                );
            }
            Ok(bundled)
        }
    }
}

/// One evaluated point.
pub fn evaluate(
    aircraft: &Aircraft,
    alt_m: f64,
    tas_m_s: f64,
    mass_kg: f64,
    isa_dev_k: f64,
) -> [f64; 20] {
    let air = Atmosphere::at(alt_m, isa_dev_k);
    let cas = speed::tas_to_cas(tas_m_s, alt_m, isa_dev_k);
    let mach = tas_m_s / air.sound_speed_m_s;
    let (cl, cd, drag) = aircraft.level_flight_drag(mass_kg, tas_m_s, alt_m, isa_dev_k);
    let thrust_max = aircraft.thrust_max_climb(alt_m, tas_m_s, isa_dev_k);
    [
        alt_m,
        tas_m_s,
        mass_kg,
        isa_dev_k,
        air.temperature_k,
        air.pressure_pa,
        air.density_kg_m3,
        air.sound_speed_m_s,
        cas,
        mach,
        cl,
        cd,
        drag,
        thrust_max,
        aircraft.fuel_flow_nominal(drag, tas_m_s),
        aircraft.fuel_flow_nominal(thrust_max, tas_m_s),
        aircraft.stall_speed_cas(Configuration::Cruise, mass_kg),
        aircraft.minimum_speed_cas(Configuration::Cruise, mass_kg, alt_m, isa_dev_k),
        aircraft.maximum_speed_cas(alt_m, isa_dev_k),
        aircraft.maximum_altitude(mass_kg, isa_dev_k),
    ]
}

/// Check one input value; the message names what is expected.
fn check_value(aircraft: &Aircraft, column: &str, value: f64) -> Result<(), String> {
    let (m_min, m_max) = (aircraft.minimum_mass_kg(), aircraft.maximum_mass_kg());
    let (ok, expected) = match column {
        "alt_m" => (
            (MIN_ALT_M..=isa::H_MAX_MODEL_M).contains(&value),
            format!("a pressure altitude in [{MIN_ALT_M}, {}] m", isa::H_MAX_MODEL_M),
        ),
        "tas_m_s" => (value > 0.0 && value.is_finite(), "a positive true airspeed in m/s".into()),
        "mass_kg" => (
            (m_min..=m_max).contains(&value),
            format!("a mass within the model's limits [{m_min}, {m_max}] kg"),
        ),
        _ => (
            value.abs() <= MAX_ISA_DEV_K,
            format!("a temperature deviation within +-{MAX_ISA_DEV_K} K"),
        ),
    };
    if ok { Ok(()) } else { Err(expected) }
}

/// Evaluate every row of a points file; the whole table, or an error naming the row and
/// column of the first bad value.
pub fn evaluate_file(aircraft: &Aircraft, points: &Path) -> Result<String> {
    let file = points.display();
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(points)
        .with_context(|| format!("{file}: cannot open the points file"))?;
    let header: Vec<String> = reader
        .headers()
        .with_context(|| format!("{file}: cannot read the header"))?
        .iter()
        .map(str::to_string)
        .collect();
    if header != INPUT_COLUMNS {
        bail!(
            "{file}:1: expected the header {}, found {}",
            INPUT_COLUMNS.join(","),
            header.join(",")
        );
    }
    let mut table = OUTPUT_COLUMNS.join(",");
    table.push('\n');
    let mut rows = 0;
    for (index, record) in reader.records().enumerate() {
        let row = index + 1;
        let record = record.map_err(|e| match e.position() {
            Some(pos) => anyhow::anyhow!("{file}:{}: row {row}: {e}", pos.line()),
            None => anyhow::anyhow!("{file}: row {row}: {e}"),
        })?;
        let line = record.position().map_or(row + 1, |p| p.line() as usize);
        let mut values = [0.0; 4];
        for (slot, (column, cell)) in values.iter_mut().zip(INPUT_COLUMNS.iter().zip(record.iter()))
        {
            let value: f64 = cell
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .with_context(|| format!("{file}:{line}: row {row}, column {column}: expected a number, found {cell:?}"))?;
            check_value(aircraft, column, value).map_err(|expected| {
                anyhow::anyhow!(
                    "{file}:{line}: row {row}, column {column}: expected {expected}, found {cell}"
                )
            })?;
            *slot = value;
        }
        let [alt, tas, mass, dev] = values;
        let out = evaluate(aircraft, alt, tas, mass, dev);
        if let Some(bad) = out.iter().position(|v| !v.is_finite()) {
            bail!("{file}:{line}: row {row}: {} is not finite at this point", OUTPUT_COLUMNS[bad]);
        }
        let cells: Vec<String> = out.iter().map(|v| v.to_string()).collect();
        let _ = writeln!(table, "{}", cells.join(","));
        rows += 1;
    }
    if rows == 0 {
        bail!("{file}: no rows after the header");
    }
    Ok(table)
}
