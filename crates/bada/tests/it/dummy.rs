//! EUROCONTROL's DUMMY BADA 3 aircraft (`fixtures/bada3/dummy`, EUPL-1.2, not real aircraft
//! data): every parser reads the real layout, the writers give its data lines back column for
//! column, the variants users make of it (CRLF, blanks after `/`, lower-case names) read the
//! same, and the performance model reproduces the climb tables EUROCONTROL computed for the
//! aircraft (`J2M___.PTD`).

use crate::{TempDir, cd_lines};
use ilc_atmosphere::units::{FL_M, FPM_M_S, KT_M_S};
use ilc_atmosphere::{isa, speed};
use ilc_bada::fixed::decode_latin1;
use ilc_bada::{
    Aircraft, Apf, BadaDir, BadaError, Configuration, EngineType, Gpf, MassClass, Opf, Synonyms,
    WakeCategory,
};
use std::path::Path;

/// The vendored DUMMY directory.
const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/bada3/dummy");

/// The files of a BADA 3 model directory that ilc reads.
const MODEL_FILES: [&str; 4] = ["J2M___.OPF", "J2M___.APF", "BADA.GPF", "SYNONYM.NEW"];

fn dummy(name: &str) -> String {
    let path = Path::new(DIR).join(name);
    decode_latin1(&std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

fn aircraft() -> Aircraft {
    BadaDir::open(DIR).and_then(|dir| dir.aircraft("A320")).expect("the DUMMY directory loads")
}

// ---------------------------------------------------------------------------------------------
// 1. Every parser reads the real files, with the values they hold
// ---------------------------------------------------------------------------------------------

#[test]
fn the_opf_parses_with_the_values_of_the_file() {
    let opf = Opf::parse("J2M___.OPF", &dummy("J2M___.OPF")).expect("the DUMMY OPF parses");
    assert_eq!(opf.code, "J2M___");
    assert_eq!(
        (opf.engine_count, opf.engine_type, opf.wake),
        (2, EngineType::Jet, WakeCategory::Medium)
    );
    let m = &opf.mass;
    assert_eq!([m.m_ref, m.m_min, m.m_max, m.m_pyld, m.g_w], [58.0, 34.82, 68.0, 17.8, 0.36172]);
    let e = &opf.envelope;
    assert_eq!([e.v_mo, e.m_mo, e.h_mo, e.h_max, e.g_t], [340.0, 0.82, 37_000.0, 33_448.0, -38.85]);
    let a = &opf.aero;
    assert_eq!([a.s, a.c_lbo, a.k, a.c_m16], [91.09, 1.6087, 0.92058, 0.0]);
    let polars: Vec<(&str, f64, f64, f64)> =
        a.configurations.iter().map(|c| (c.name.as_str(), c.v_stall, c.cd0, c.cd2)).collect();
    assert_eq!(
        polars,
        [
            ("Clean", 152.0, 0.025953, 0.044644),
            ("Flap01", 131.0, 0.0262, 0.0477),
            ("Flap05", 125.0, 0.031, 0.045),
            ("Flap15", 115.0, 0.0477, 0.0433),
            ("Flap30", 109.0, 0.0833, 0.0373),
        ]
    );
    assert_eq!(a.cd0_gear, 0.0228);
    let t = &opf.thrust;
    assert_eq!(t.ctc, [138_990.0, 45_045.0, 1.0941e-10, 9.527, 0.0073089]);
    assert_eq!(
        [t.ctdes_low, t.ctdes_high, t.hp_des, t.ctdes_app, t.ctdes_ld],
        [0.048693, 0.0034663, 31_470.0, 0.16356, 0.29847]
    );
    assert_eq!((t.v_des_ref, t.m_des_ref), (280.0, 0.76));
    let f = &opf.fuel;
    assert_eq!([f.cf1, f.cf2, f.cf3, f.cf4, f.cf_cr], [0.7595, 989.32, 14.769, 52_343.0, 0.97905]);
    let g = &opf.ground;
    assert_eq!([g.tol, g.ldl, g.span, g.length], [2664.0, 1539.0, 28.9, 36.45]);
}

#[test]
fn the_apf_gpf_and_synonyms_parse_with_the_values_of_the_files() {
    let apf = Apf::parse("J2M___.APF", &dummy("J2M___.APF")).expect("the DUMMY APF parses");
    assert_eq!(
        (apf.airline.code.as_str(), apf.airline.short_code.as_str(), apf.airline.name.as_str()),
        ("***", "**", "Default Company")
    );
    assert_eq!(
        (apf.version.as_str(), apf.engines.as_str(), apf.model.as_str()),
        ("100", "", "J2M___")
    );
    for class in MassClass::ALL {
        let s = apf.schedule(class);
        assert_eq!((s.v_cl1, s.v_cl2, s.m_cl), (290.0, 290.0, 0.74), "{class:?}");
        assert_eq!((s.v_cr1, s.v_cr2, s.m_cr), (250.0, 280.0, 0.74), "{class:?}");
        assert_eq!((s.m_des, s.v_des2, s.v_des1), (0.74, 290.0, 290.0), "{class:?}");
    }

    let text = dummy("BADA.GPF");
    let gpf = Gpf::parse("BADA.GPF", &text).expect("the DUMMY GPF parses");
    assert_eq!(gpf.entries.len(), cd_lines(&text).len());
    assert_eq!(gpf.get("C_red_jet", EngineType::Jet, "cl").expect("listed"), 0.15);
    assert_eq!(gpf.get("C_v_min_to", EngineType::Jet, "to").expect("listed"), 1.2);
    // ang_bank_nom appears three times; civil climbs take the 30 deg entry.
    assert_eq!(gpf.get("ang_bank_nom", EngineType::Jet, "cl").expect("listed"), 30.0);

    let text = dummy("SYNONYM.NEW");
    let synonyms = Synonyms::parse("SYNONYM.NEW", &text).expect("the DUMMY SYNONYM.NEW parses");
    assert_eq!(synonyms.entries.len(), cd_lines(&text).len());
    let a320 = synonyms.find("A320").expect("A320 is listed");
    assert_eq!(
        (a320.equivalent, a320.manufacturer.as_str(), a320.model.as_str(), a320.file.as_str()),
        (true, "AIRBUS", "A320-231", "J2M___")
    );
    assert_eq!((a320.icao, a320.line), (true, 23));
    // Names with blanks, and the generic entries flagged `-`.
    let e75l = synonyms.find("E75L").expect("E75L is listed");
    assert_eq!(
        (e75l.manufacturer.as_str(), e75l.model.as_str()),
        ("EMBRAER", "ERJ 170-200 IGW EWT")
    );
    let generic = synonyms.find("J2M").expect("the generic entry is listed");
    assert_eq!(
        (generic.equivalent, generic.icao, generic.manufacturer.as_str()),
        (false, false, "(GENERIC)")
    );
}

#[test]
fn bada_dir_resolves_a320_to_j2m_through_synonym_new() {
    let aircraft = aircraft();
    assert_eq!(aircraft.opf.code, "J2M___");
    assert_eq!(aircraft.synonym.as_ref().map(|s| (s.code.as_str(), s.line)), Some(("A320", 23)));
    assert_eq!(aircraft.globals.c_red, 0.15);
    // The file code works as well, and a type whose model file is not in the directory names
    // the SYNONYM.NEW line that points to it.
    let dir = BadaDir::open(DIR).expect("opens");
    let direct = dir.aircraft("J2M").expect("by file code, padded");
    assert_eq!(direct.opf, aircraft.opf);
    // One model, resolved two ways: the same model, not the same resolution.
    assert!(direct.same_model(&aircraft) && aircraft.same_model(&direct));
    assert_ne!(direct, aircraft);
    let bundled = ilc_bada::bundled::open_a320().expect("the bundled A320");
    assert!(!bundled.same_model(&aircraft));
    let mut heavier = direct.clone();
    heavier.opf.mass.m_max += 1.0;
    assert!(!heavier.same_model(&direct));
    let err = dir.aircraft("A306").expect_err("J2H___ is not vendored");
    let message = err.to_string();
    assert!(message.contains("SYNONYM.NEW:18: A306 maps to model file J2H___"), "{message}");
}

// ---------------------------------------------------------------------------------------------
// 2. The writers give the real layout back
// ---------------------------------------------------------------------------------------------

#[test]
fn every_writer_gives_the_data_lines_back_column_for_column() {
    let opf_text = dummy("J2M___.OPF");
    let opf = Opf::parse("J2M___.OPF", &opf_text).expect("parses");
    let written = opf.to_text(&[]);
    assert_eq!(cd_lines(&written), cd_lines(&opf_text));
    assert_eq!(Opf::parse("written", &written).expect("the written OPF parses"), opf);

    let apf_text = dummy("J2M___.APF");
    let apf = Apf::parse("J2M___.APF", &apf_text).expect("parses");
    let written = apf.to_text("J2M___", &[]);
    assert_eq!(cd_lines(&written), cd_lines(&apf_text));
    assert_eq!(Apf::parse("written", &written).expect("the written APF parses"), apf);

    let gpf_text = dummy("BADA.GPF");
    let gpf = Gpf::parse("BADA.GPF", &gpf_text).expect("parses");
    let written = gpf.to_text(&[]);
    assert_eq!(cd_lines(&written), cd_lines(&gpf_text));
    let again = Gpf::parse("written", &written).expect("the written GPF parses");
    let values = |g: &Gpf| -> Vec<(String, f64)> {
        g.entries.iter().map(|e| (e.name.clone(), e.value)).collect()
    };
    assert_eq!(values(&again), values(&gpf));

    let synonym_text = dummy("SYNONYM.NEW");
    let synonyms = Synonyms::parse("SYNONYM.NEW", &synonym_text).expect("parses");
    let written = synonyms.to_text(&[]);
    assert_eq!(cd_lines(&written), cd_lines(&synonym_text));
    let again = Synonyms::parse("written", &written).expect("the written SYNONYM.NEW parses");
    let codes = |s: &Synonyms| -> Vec<(String, String)> {
        s.entries.iter().map(|e| (e.code.clone(), e.file.clone())).collect()
    };
    assert_eq!(codes(&again), codes(&synonyms));
}

// ---------------------------------------------------------------------------------------------
// 3. The copies users make read the same; damaged fields are still reported
// ---------------------------------------------------------------------------------------------

#[test]
fn crlf_trailing_blanks_and_lower_case_names_read_the_same() {
    let reference = aircraft();
    let tmp = TempDir::new("variants");
    for name in MODEL_FILES {
        let text = dummy(name);
        // CRLF endings and blanks after every closing `/`.
        let copied: String = text.lines().map(|l| format!("{l}   \r\n")).collect();
        tmp.write(&name.to_ascii_lowercase(), &copied);
    }
    let dir = BadaDir::open(tmp.path()).expect("a lower-case, CRLF copy opens");
    let copy = dir.aircraft("a320").expect("and resolves");
    assert_eq!(
        (copy.opf, copy.apf, copy.globals),
        (reference.opf, reference.apf, reference.globals)
    );
}

#[test]
fn a_name_in_two_cases_is_an_error_naming_both() {
    let tmp = TempDir::new("two-cases");
    for name in MODEL_FILES {
        tmp.write(name, dummy(name));
    }
    tmp.write("j2m___.opf", dummy("J2M___.OPF"));
    let dir = BadaDir::open(tmp.path()).expect("the GPF and SYNONYM.NEW are unambiguous");
    let message = dir.aircraft("A320").expect_err("two OPFs").to_string();
    assert!(
        message.contains("J2M___.OPF") && message.contains("j2m___.opf"),
        "the error names both files: {message}"
    );
    tmp.write("bada.gpf", dummy("BADA.GPF"));
    let message = BadaDir::open(tmp.path()).expect_err("two GPFs").to_string();
    assert!(message.contains("BADA.GPF") && message.contains("bada.gpf"), "{message}");
}

/// (line, first column) of every field of the DUMMY OPF that BADA does not use: the list of
/// the real layout (configuration lines field 5; spoiler EXT, gear DOWN and brakes ON fields
/// 4-5; the descent CAS/Mach line fields 3-5; the cruise correction fields 2-5; the ground
/// line field 5).
const UNUSED_OPF_FIELDS: [(usize, usize); 20] = [
    (29, 60),
    (30, 60),
    (31, 60),
    (32, 60),
    (33, 60),
    (36, 47),
    (36, 60),
    (39, 47),
    (39, 60),
    (42, 47),
    (42, 60),
    (49, 34),
    (49, 47),
    (49, 60),
    (56, 21),
    (56, 34),
    (56, 47),
    (56, 60),
    (59, 60),
    (59, 60),
];

/// The text with `replacement` in columns `first..first+10` of line `number` (1-based).
fn with_field(text: &str, number: usize, first: usize, replacement: &str) -> String {
    text.lines()
        .enumerate()
        .map(|(i, l)| {
            let mut line = l.to_string();
            if i + 1 == number {
                line.replace_range(first - 1..first - 1 + replacement.len(), replacement);
            }
            format!("{line}\n")
        })
        .collect()
}

#[test]
fn unused_fields_may_hold_numbers_or_blanks_but_not_garbage() {
    let text = dummy("J2M___.OPF");
    let opf = Opf::parse("J2M___.OPF", &text).expect("parses");
    let mut blanked = text.clone();
    for (number, first) in UNUSED_OPF_FIELDS {
        let field = &text.lines().nth(number - 1).expect("the line exists")[first - 1..first + 9];
        assert_eq!(field, ".00000E+00", "line {number} col {first} is an unused zero");
        blanked = with_field(&blanked, number, first, "          ");
        // Any number there is accepted and ignored.
        let other = with_field(&text, number, first, "-.1234E+05");
        assert_eq!(Opf::parse("other", &other).expect("a number parses"), opf, "line {number}");
    }
    assert_eq!(Opf::parse("blanked", &blanked).expect("blank unused fields parse"), opf);

    // Letters in an unused field mean the columns are off: reported with line and columns.
    match Opf::parse("J2M___.OPF", &with_field(&text, 29, 60, "x.0000E+00")) {
        Err(BadaError::Field { line, first, last, field, expected, .. }) => assert_eq!(
            (line, first, last, field.as_str(), expected.as_str()),
            (29, 60, 69, "field 5 after C_D2 (CR) (unused)", "a number or blanks")
        ),
        other => panic!("expected a Field error, got {other:?}"),
    }
    // A used field is still required: C_D0 (CR) blank is an error, not a zero.
    let err = Opf::parse("J2M___.OPF", &with_field(&text, 29, 34, "          "))
        .expect_err("a blank C_D0 is rejected");
    assert_eq!(
        err.to_string(),
        "J2M___.OPF:29: cols 34-43: expected a number for C_D0 (CR), found \"          \""
    );
}

// ---------------------------------------------------------------------------------------------
// 4. The performance model against EUROCONTROL's tables (J2M___.PTD)
// ---------------------------------------------------------------------------------------------

/// One climb row of the PTD: `FL T p rho a TAS CAS M mass Thrust Drag Fuel ESF ROC TDC PWC`.
#[derive(Debug)]
struct PtdRow {
    class: MassClass,
    values: [f64; 16],
}

/// The three climb tables of the PTD.
fn ptd_climbs() -> Vec<PtdRow> {
    let text = dummy("J2M___.PTD");
    let mut rows = Vec::new();
    let mut class = None;
    for line in text.lines() {
        let title = line.trim();
        match title {
            "Low mass CLIMBS" => class = Some(MassClass::Low),
            "Medium mass CLIMBS" => class = Some(MassClass::Average),
            "High mass CLIMBS" => class = Some(MassClass::High),
            _ if title.ends_with("DESCENTS") => class = None,
            _ => {}
        }
        let Some(class) = class else { continue };
        let fields: Vec<f64> = line.split_whitespace().filter_map(|t| t.parse().ok()).collect();
        if let Ok(values) = <[f64; 16]>::try_from(fields) {
            rows.push(PtdRow { class, values });
        }
    }
    rows
}

/// What ilc-bada computes for one PTD row from its flight level and mass at the true airspeed
/// `tas`, in the table's columns and units; `lift_factor` scales the lift (1: level flight).
fn computed(aircraft: &Aircraft, row: &PtdRow, tas: f64, lift_factor: f64) -> [f64; 16] {
    let [fl, .., mass_kg, _, _, _, _, _, _, _] = row.values;
    let alt_m = fl * FL_M;
    let tas_kt = tas / KT_M_S;
    let temperature = isa::temperature(alt_m, 0.0);
    let density = isa::density(alt_m, 0.0);
    let sound = isa::sound_speed(alt_m, 0.0);
    let mach = tas / sound;
    let thrust = aircraft.thrust_max_climb(alt_m, tas, 0.0);
    let cl = aircraft.lift_coefficient(mass_kg, tas, density, lift_factor);
    let cd = aircraft.drag_coefficient(cl, Configuration::Cruise, false);
    let drag = aircraft.aero_force(cd, density, tas);
    let fuel_kg_min = aircraft.fuel_flow_nominal(thrust, tas) * 60.0;
    let mode = aircraft.climb_schedule(alt_m, mass_kg, row.class).mode();
    let esf = Aircraft::energy_share_factor(mode, alt_m, mach, 0.0);
    let pwc = aircraft.reduced_climb_power(mass_kg, alt_m, 0.0);
    let rocd = aircraft.rocd(thrust, drag, tas, mass_kg, alt_m, 0.0, esf, pwc);
    [
        fl,
        temperature,
        isa::pressure(alt_m),
        density,
        sound,
        tas_kt,
        speed::tas_to_cas(tas, alt_m, 0.0) / KT_M_S,
        mach,
        mass_kg,
        thrust,
        drag,
        fuel_kg_min,
        esf,
        rocd / FPM_M_S,
        (thrust - drag) * pwc,
        pwc,
    ]
}

/// The columns of a PTD climb row and their printed precision (one unit of the last digit).
const COLUMNS: [(&str, f64); 16] = [
    ("FL", 0.0),
    ("T[K]", 1.0),
    ("p[Pa]", 1.0),
    ("rho[kg/m3]", 0.001),
    ("a[m/s]", 1.0),
    ("TAS[kt]", 0.01),
    ("CAS[kt]", 0.01),
    ("M[-]", 0.01),
    ("mass[kg]", 0.0),
    ("Thrust[N]", 1.0),
    ("Drag[N]", 1.0),
    ("Fuel[kgm]", 0.1),
    ("ESF[-]", 0.01),
    ("ROC[fpm]", 1.0),
    ("TDC[N]", 1.0),
    ("PWC[-]", 0.01),
];

/// The speed the table was computed at: the climb schedule's TAS, which is the table's
/// printed TAS to its 0.01 kt (next test).
fn schedule_tas(aircraft: &Aircraft, row: &PtdRow) -> f64 {
    let (alt_m, mass_kg) = (row.values[0] * FL_M, row.values[8]);
    aircraft.climb_schedule(alt_m, mass_kg, row.class).tas(alt_m, 0.0)
}

/// The differences beyond `tolerance(column, row)` between the table and `ours(row)`.
fn differences(
    rows: &[PtdRow],
    ours: impl Fn(&PtdRow) -> [f64; 16],
    tolerance: impl Fn(usize, &PtdRow) -> f64,
) -> Vec<String> {
    let mut failures = Vec::new();
    for row in rows {
        let computed = ours(row);
        for (i, (name, _)) in COLUMNS.iter().enumerate() {
            if (computed[i] - row.values[i]).abs() > tolerance(i, row) {
                failures.push(format!(
                    "{:?} FL{}: {name} = {} in the table, {:.4} computed",
                    row.class, row.values[0], row.values[i], computed[i]
                ));
            }
        }
    }
    failures
}

/// Every column agrees with the table to its printed precision, for 3 masses x 24 flight
/// levels, computed at the table's flight level and mass and the schedule's speed. The model
/// takes the clean configuration and level-flight lift (`C_L = 2 m g0 / (rho V^2 S)`, load
/// factor 1) at every level; that reproduces the table's drag, where lift `m g0 cos(gamma)`
/// of the climb does not (tested below).
#[test]
fn the_climb_tables_of_the_ptd_are_reproduced_to_their_printed_precision() {
    let aircraft = aircraft();
    let rows = ptd_climbs();
    assert_eq!(rows.len(), 3 * 24, "three climb tables of 24 flight levels");
    let failures = differences(
        &rows,
        |row| computed(&aircraft, row, schedule_tas(&aircraft, row), 1.0),
        |i, _| COLUMNS[i].1,
    );
    assert!(failures.is_empty(), "{} differences:\n{}", failures.len(), failures.join("\n"));
}

/// From the table's printed TAS instead, every column agrees to its printed precision plus
/// what the TAS's own rounding (half of 0.01 kt) moves it by: up to about 2 N of drag.
#[test]
fn the_ptd_is_reproduced_from_its_printed_speeds_within_their_rounding() {
    let aircraft = aircraft();
    let rows = ptd_climbs();
    let half_unit = 0.005 * KT_M_S;
    let at_printed =
        |row: &PtdRow, dv: f64| computed(&aircraft, row, row.values[5] * KT_M_S + dv, 1.0);
    let failures = differences(
        &rows,
        |row| at_printed(row, 0.0),
        |i, row| {
            // The column's change over the TAS's rounding interval, by central differences.
            let sensitivity =
                (at_printed(row, half_unit)[i] - at_printed(row, -half_unit)[i]).abs() / 2.0;
            COLUMNS[i].1 + sensitivity
        },
    );
    assert!(failures.is_empty(), "{} differences:\n{}", failures.len(), failures.join("\n"));
}

/// The climb-schedule speed of ilc-bada (APF, GPF increments, 1.3 V_stall,TO at low
/// altitude, crossover) is the table's TAS at every row, to its printed 0.01 kt.
#[test]
fn the_climb_schedule_gives_the_speeds_of_the_ptd() {
    let aircraft = aircraft();
    for row in ptd_climbs() {
        let [fl, .., tas_kt, _, _, mass_kg, _, _, _, _, _, _, _] = row.values;
        let alt_m = fl * FL_M;
        let ours = aircraft.climb_schedule(alt_m, mass_kg, row.class).tas(alt_m, 0.0) / KT_M_S;
        assert!(
            (ours - tas_kt).abs() <= 0.01,
            "{:?} FL{fl}: {tas_kt} kt, {ours:.3} computed",
            row.class
        );
    }
}

/// The lift assumption is what reproduces the table's drag: lift `m g0 cos(gamma)` with the
/// table's own climb angle misses it by far more than its precision.
#[test]
fn lift_equal_to_the_weight_is_the_tables_assumption() {
    let aircraft = aircraft();
    let worst = ptd_climbs()
        .iter()
        .map(|row| {
            let [.., tas_kt, _, _, _, _, drag, _, _, roc_fpm, _, _] = row.values;
            let sin_gamma = roc_fpm * FPM_M_S / (tas_kt * KT_M_S);
            let cos_gamma = (1.0 - sin_gamma * sin_gamma).sqrt();
            (computed(&aircraft, row, schedule_tas(&aircraft, row), cos_gamma)[10] - drag).abs()
        })
        .fold(0.0, f64::max);
    assert!(worst > 100.0, "drag with lift m g0 cos(gamma) is off by at most {worst:.0} N");
}
