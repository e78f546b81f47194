//! SID procedures: the TOML procedure file, its fixes and constraints, and the route on the
//! WGS84 ellipsoid (leg lengths, true courses and positions along the track).
//!
//! # The procedure file
//!
//! ```toml
//! name = "PINAR1U"
//! airport = "LEMD"
//! runway = "14L"
//! transition_altitude = "13000 ft"   # optional
//!
//! [departure_end]                     # the runway's departure end (DER)
//! lat = 40.47                         # decimal degrees (+ north) ...
//! lon = "003 31 57.3 W"               # ... or degrees, minutes, seconds as published
//! elevation = "572 m"
//!
//! [[fixes]]                           # one table per fix, in flying order
//! name = "MD050"
//! lat = "40 25 54.0220 N"
//! lon = "003 29 37.3611 W"
//! altitude = { at_or_above = "2600 ft" }   # optional
//! speed = { at_or_below = "250 kt" }       # optional, calibrated airspeed
//! ```
//!
//! - Latitudes and longitudes are decimal degrees (a TOML number, north and east positive) or a
//!   string `"DD MM SS.sss H"` (latitude, `H` = `N` or `S`) / `"DDD MM SS.sss H"` (longitude,
//!   `H` = `E` or `W`).
//! - Altitudes are strings with a unit: `"2600 ft"`, `"792 m"` or a flight level `"FL130"`
//!   (100 ft per level). All are taken as altitudes above mean sea level; the vertical models
//!   of this workspace do not tell pressure altitude from altitude, so a flight level is simply
//!   its nominal height.
//! - Altitude constraints are exactly one of `at_or_above`, `at_or_below`, `at` or
//!   `between = ["FL100", "FL130"]` (lower limit first). Speeds are `"250 kt"` or
//!   `"128.6 m/s"`; the only speed constraint is `at_or_below`.
//! - Unknown keys are errors. Every error names the file, the line (when the file has one to
//!   point at) and the key, e.g. `fixes[1].lat` (array indices count from 0).
//!
//! # Geometry and conventions
//!
//! The route is the chain of geodesics on the WGS84 ellipsoid from the DER through every fix in
//! order (GeographicLib's algorithms, through `geographiclib-rs`). **The along-track distance
//! `x = 0` is the DER**; `x` grows along the legs, and past the last fix the route continues on
//! the geodesic that leaves the last fix on the last leg's arrival course. Courses are true
//! geodesic azimuths in degrees, `[0, 360)`; a turn is the signed change of course at a fix,
//! positive to the right. Turns are taken at the fixes as corners: fly-by turn anticipation
//! (which cuts kilometres off the path at large turns) is not modelled.
//!
//! ```
//! use ilc_planner::procedure::Procedure;
//!
//! let text = r#"
//! name = "DEMO1A"
//! airport = "LEMD"
//! runway = "14L"
//! [departure_end]
//! lat = 40.47
//! lon = -3.53258
//! elevation = "572 m"
//! [[fixes]]
//! name = "MD050"
//! lat = "40 25 54.0220 N"
//! lon = "003 29 37.3611 W"
//! altitude = { at_or_above = "2600 ft" }
//! "#;
//! let procedure = Procedure::parse("demo.toml", text)?;
//! let route = procedure.route();
//! let md050 = &route.fixes[0];
//! assert!((md050.along_track_m - 5_384.0).abs() < 1.0);
//! assert!((md050.min_alt_m.unwrap_or(0.0) - 792.48).abs() < 1e-9);
//! let (point, course_deg) = route.position_at(md050.along_track_m);
//! assert!((point.lat_deg - md050.lat_deg).abs() < 1e-9 && course_deg > 140.0);
//! # Ok::<(), ilc_planner::PlannerError>(())
//! ```

use crate::PlannerError;
use geographiclib_rs::{DirectGeodesic, Geodesic, InverseGeodesic};
use ilc_atmosphere::isa::H_MAX_MODEL_M;
use ilc_atmosphere::units::{FL_M, FT_M, KT_M_S};
use serde::Deserialize;
use serde::de::{self, Deserializer, Visitor};
use std::fmt::{self, Write as _};
use std::ops::Range;
use std::sync::LazyLock;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// The WGS84 ellipsoid, built once: its series coefficients cost more than one geodesic.
static WGS84: LazyLock<Geodesic> = LazyLock::new(Geodesic::wgs84);

/// Lowest altitude a procedure file may give, m (a few airports lie below sea level).
pub const MIN_ALTITUDE_M: f64 = -1000.0;
/// Highest altitude a procedure file may give, m: the top of the atmosphere model.
pub const MAX_ALTITUDE_M: f64 = H_MAX_MODEL_M;
/// Shortest leg accepted, m: a shorter one has no meaningful course.
pub const MIN_LEG_M: f64 = 1.0;

/// A point on the WGS84 ellipsoid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoPoint {
    /// Geodetic latitude, degrees, north positive, in `[-90, 90]`.
    pub lat_deg: f64,
    /// Longitude, degrees, east positive, in `[-180, 180]`.
    pub lon_deg: f64,
}

impl GeoPoint {
    /// The point at `lat_deg` north and `lon_deg` east (degrees).
    pub const fn new(lat_deg: f64, lon_deg: f64) -> Self {
        Self { lat_deg, lon_deg }
    }
}

/// An altitude constraint at a fix; altitudes in metres above mean sea level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AltitudeConstraint {
    /// At or above this altitude, m.
    AtOrAbove(f64),
    /// At or below this altitude, m.
    AtOrBelow(f64),
    /// At this altitude, m.
    At(f64),
    /// Between a lower and an upper altitude (inclusive, lower first), m.
    Between(f64, f64),
}

impl AltitudeConstraint {
    /// The lowest altitude allowed, m, if there is one.
    pub fn min_m(&self) -> Option<f64> {
        match *self {
            Self::AtOrAbove(h) | Self::At(h) | Self::Between(h, _) => Some(h),
            Self::AtOrBelow(_) => None,
        }
    }

    /// The highest altitude allowed, m, if there is one.
    pub fn max_m(&self) -> Option<f64> {
        match *self {
            Self::AtOrBelow(h) | Self::At(h) | Self::Between(_, h) => Some(h),
            Self::AtOrAbove(_) => None,
        }
    }
}

/// One fix of a procedure, as the file gives it.
#[derive(Clone, Debug, PartialEq)]
pub struct Fix {
    /// The fix's name (`MD050`).
    pub name: String,
    /// Where it is.
    pub position: GeoPoint,
    /// The altitude constraint at the fix, if any.
    pub altitude: Option<AltitudeConstraint>,
    /// The highest calibrated airspeed allowed at the fix, m/s, if any.
    pub max_speed_cas_m_s: Option<f64>,
}

/// A standard instrument departure: the runway's departure end and the fixes in flying order.
#[derive(Clone, Debug, PartialEq)]
pub struct Procedure {
    /// The procedure's name (`PINAR1U`).
    pub name: String,
    /// ICAO code of the airport (`LEMD`).
    pub airport: String,
    /// The departure runway (`14L`).
    pub runway: String,
    /// The transition altitude, m, if the file gives one.
    pub transition_altitude_m: Option<f64>,
    /// The runway's departure end (DER), where the along-track distance is zero.
    pub departure_end: GeoPoint,
    /// Elevation of the DER above mean sea level, m.
    pub departure_end_elevation_m: f64,
    /// The fixes, in flying order (at least one in a parsed procedure).
    pub fixes: Vec<Fix>,
}

/// One fix of a [`Route`]: where it is, how far along the track, and the courses around it.
#[derive(Clone, Debug, PartialEq)]
pub struct RouteFix {
    /// The fix's name.
    pub name: String,
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
    /// Length of the geodesic leg into this fix (from the DER for the first fix), m.
    pub leg_m: f64,
    /// Along-track distance from the DER: the sum of the legs up to this fix, m.
    pub along_track_m: f64,
    /// True course of arrival at the fix on the leg into it, degrees in `[0, 360)`.
    pub course_in_deg: f64,
    /// True course of departure on the next leg, degrees in `[0, 360)`; `None` at the last fix.
    pub course_out_deg: Option<f64>,
    /// The turn at the fix, `course_out - course_in` in `(-180, 180]` degrees, positive to the
    /// right; `None` at the last fix.
    pub turn_deg: Option<f64>,
    /// The lowest altitude allowed at the fix, m above mean sea level, if any.
    pub min_alt_m: Option<f64>,
    /// The highest altitude allowed at the fix, m above mean sea level, if any.
    pub max_alt_m: Option<f64>,
    /// The highest calibrated airspeed allowed at the fix, m/s, if any.
    pub max_speed_cas_m_s: Option<f64>,
}

impl RouteFix {
    /// The fix's position.
    pub fn position(&self) -> GeoPoint {
        GeoPoint::new(self.lat_deg, self.lon_deg)
    }
}

/// The altitude window at one fix, placed along the track: what a vertical-plane planner
/// needs of the procedure.
#[derive(Clone, Debug, PartialEq)]
pub struct AltitudeWindow {
    /// The fix's name.
    pub fix: String,
    /// Along-track distance of the fix from the DER, m.
    pub along_track_m: f64,
    /// The lowest altitude allowed, m above mean sea level, if any.
    pub min_m: Option<f64>,
    /// The highest altitude allowed, m above mean sea level, if any.
    pub max_m: Option<f64>,
}

/// The lateral path of a procedure: geodesic legs from the DER (`x = 0`) through every fix,
/// continued past the last fix on the last leg's arrival course.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    /// The runway's departure end, `x = 0`.
    pub departure_end: GeoPoint,
    /// True course of departure from the DER on the first leg, degrees in `[0, 360)` (0 when
    /// there are no fixes, which a parsed procedure never has).
    pub departure_course_deg: f64,
    /// The fixes in flying order, with increasing `along_track_m`.
    pub fixes: Vec<RouteFix>,
}

/// An azimuth in `(-180, 180]` (or any angle) as a course in `[0, 360)`.
fn course(azimuth_deg: f64) -> f64 {
    let c = azimuth_deg.rem_euclid(360.0);
    // rem_euclid rounds a tiny negative angle up to exactly 360.
    if c >= 360.0 { 0.0 } else { c }
}

/// The signed difference `to - from` of two courses in `(-180, 180]`, positive clockwise.
fn signed_turn(from_deg: f64, to_deg: f64) -> f64 {
    let d = (to_deg - from_deg).rem_euclid(360.0);
    if d > 180.0 { d - 360.0 } else { d }
}

impl Procedure {
    /// Parse a procedure file. `file_name` only labels errors; nothing is read from disk.
    ///
    /// # Errors
    /// [`PlannerError::File`] naming the file, the line when there is one, the key and
    /// what was expected: TOML syntax and type errors, unknown keys, missing keys, bad
    /// coordinates, units or constraints, duplicate fix names, and legs shorter than
    /// [`MIN_LEG_M`].
    pub fn parse(file_name: &str, text: &str) -> Result<Procedure, PlannerError> {
        let source = Source { file: file_name, text };
        let raw: RawProcedure = toml::from_str(text).map_err(|e| source.toml_error(&e))?;
        source.procedure(raw)
    }

    /// The route: geodesic legs from the DER through every fix, with along-track distances,
    /// courses, turns and the constraints at each fix.
    pub fn route(&self) -> Route {
        let mut fixes: Vec<RouteFix> = Vec::with_capacity(self.fixes.len());
        let mut from = self.departure_end;
        let mut along_track_m = 0.0;
        let mut departure_course_deg = 0.0;
        for fix in &self.fixes {
            let (leg_m, azi_start, azi_end, _arc): (f64, f64, f64, f64) = WGS84.inverse(
                from.lat_deg,
                from.lon_deg,
                fix.position.lat_deg,
                fix.position.lon_deg,
            );
            let course_out = course(azi_start);
            match fixes.last_mut() {
                Some(previous) => {
                    previous.course_out_deg = Some(course_out);
                    previous.turn_deg = Some(signed_turn(previous.course_in_deg, course_out));
                }
                None => departure_course_deg = course_out,
            }
            along_track_m += leg_m;
            fixes.push(RouteFix {
                name: fix.name.clone(),
                lat_deg: fix.position.lat_deg,
                lon_deg: fix.position.lon_deg,
                leg_m,
                along_track_m,
                course_in_deg: course(azi_end),
                course_out_deg: None,
                turn_deg: None,
                min_alt_m: fix.altitude.and_then(|a| a.min_m()),
                max_alt_m: fix.altitude.and_then(|a| a.max_m()),
                max_speed_cas_m_s: fix.max_speed_cas_m_s,
            });
            from = fix.position;
        }
        Route { departure_end: self.departure_end, departure_course_deg, fixes }
    }

    /// The procedure as a procedure file: coordinates in decimal degrees, altitudes in metres,
    /// speeds in m/s, all with enough digits that [`Procedure::parse`] gives back exactly this
    /// procedure (for any procedure `parse` accepts).
    pub fn to_toml(&self) -> String {
        let mut out = String::new();
        // Writing to a String cannot fail; the results are ignored for that reason.
        let _ = writeln!(out, "name = {}", toml_string(&self.name));
        let _ = writeln!(out, "airport = {}", toml_string(&self.airport));
        let _ = writeln!(out, "runway = {}", toml_string(&self.runway));
        if let Some(h) = self.transition_altitude_m {
            let _ = writeln!(out, "transition_altitude = \"{h} m\"");
        }
        let _ = writeln!(out, "\n[departure_end]");
        let _ = writeln!(out, "lat = {:?}", self.departure_end.lat_deg);
        let _ = writeln!(out, "lon = {:?}", self.departure_end.lon_deg);
        let _ = writeln!(out, "elevation = \"{} m\"", self.departure_end_elevation_m);
        for fix in &self.fixes {
            let _ = writeln!(out, "\n[[fixes]]");
            let _ = writeln!(out, "name = {}", toml_string(&fix.name));
            let _ = writeln!(out, "lat = {:?}", fix.position.lat_deg);
            let _ = writeln!(out, "lon = {:?}", fix.position.lon_deg);
            match fix.altitude {
                Some(AltitudeConstraint::AtOrAbove(h)) => {
                    let _ = writeln!(out, "altitude = {{ at_or_above = \"{h} m\" }}");
                }
                Some(AltitudeConstraint::AtOrBelow(h)) => {
                    let _ = writeln!(out, "altitude = {{ at_or_below = \"{h} m\" }}");
                }
                Some(AltitudeConstraint::At(h)) => {
                    let _ = writeln!(out, "altitude = {{ at = \"{h} m\" }}");
                }
                Some(AltitudeConstraint::Between(lo, hi)) => {
                    let _ = writeln!(out, "altitude = {{ between = [\"{lo} m\", \"{hi} m\"] }}");
                }
                None => {}
            }
            if let Some(v) = fix.max_speed_cas_m_s {
                let _ = writeln!(out, "speed = {{ at_or_below = \"{v} m/s\" }}");
            }
        }
        out
    }
}

/// A TOML basic string holding `text`, escaped.
fn toml_string(text: &str) -> String {
    toml::Value::String(text.to_owned()).to_string()
}

impl Route {
    /// Along-track distance of the last fix from the DER, m (0 without fixes).
    pub fn total_m(&self) -> f64 {
        self.fixes.last().map_or(0.0, |f| f.along_track_m)
    }

    /// The altitude windows of the fixes that have one, in flying order.
    pub fn altitude_constraints(&self) -> Vec<AltitudeWindow> {
        self.fixes
            .iter()
            .filter(|f| f.min_alt_m.is_some() || f.max_alt_m.is_some())
            .map(|f| AltitudeWindow {
                fix: f.name.clone(),
                along_track_m: f.along_track_m,
                min_m: f.min_alt_m,
                max_m: f.max_alt_m,
            })
            .collect()
    }

    /// The point `along_track_m` metres along the route from the DER and the true course
    /// there (degrees in `[0, 360)`).
    ///
    /// On a leg the point lies on its geodesic (the direct problem from the leg's start on its
    /// departure course); past the last fix, on the geodesic leaving the last fix on its
    /// arrival course; before the DER (`along_track_m < 0`), on the first leg's geodesic
    /// extended backwards. A NaN distance gives a NaN point.
    pub fn position_at(&self, along_track_m: f64) -> (GeoPoint, f64) {
        let Some(last) = self.fixes.last() else {
            return (self.departure_end, self.departure_course_deg);
        };
        // The first fix at or beyond the distance ends the leg that holds it.
        let leg = self.fixes.partition_point(|f| f.along_track_m < along_track_m);
        let (start, start_course_deg, start_along_m) = if along_track_m <= 0.0 || leg == 0 {
            (self.departure_end, self.departure_course_deg, 0.0)
        } else if leg < self.fixes.len() {
            let previous = &self.fixes[leg - 1];
            let next = &self.fixes[leg];
            let course_deg = previous.course_out_deg.unwrap_or_else(|| {
                let (azi_start, _, _): (f64, f64, f64) =
                    WGS84.inverse(previous.lat_deg, previous.lon_deg, next.lat_deg, next.lon_deg);
                azi_start
            });
            (previous.position(), course_deg, previous.along_track_m)
        } else {
            (last.position(), last.course_in_deg, last.along_track_m)
        };
        let (lat_deg, lon_deg, azimuth_deg): (f64, f64, f64) = WGS84.direct(
            start.lat_deg,
            start.lon_deg,
            start_course_deg,
            along_track_m - start_along_m,
        );
        (GeoPoint::new(lat_deg, lon_deg), course(azimuth_deg))
    }
}

// ---------------------------------------------------------------------------------------------
// The file as TOML gives it: every key optional, so that a missing key is reported by name.

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProcedure {
    name: Option<Spanned<String>>,
    airport: Option<Spanned<String>>,
    runway: Option<Spanned<String>>,
    transition_altitude: Option<Spanned<AltitudeText>>,
    departure_end: Option<Spanned<RawDepartureEnd>>,
    fixes: Option<Spanned<Vec<Spanned<RawFix>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDepartureEnd {
    lat: Option<Spanned<RawAngle>>,
    lon: Option<Spanned<RawAngle>>,
    elevation: Option<Spanned<AltitudeText>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFix {
    name: Option<Spanned<String>>,
    lat: Option<Spanned<RawAngle>>,
    lon: Option<Spanned<RawAngle>>,
    altitude: Option<Spanned<RawAltitude>>,
    speed: Option<Spanned<RawSpeed>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAltitude {
    at_or_above: Option<Spanned<AltitudeText>>,
    at_or_below: Option<Spanned<AltitudeText>>,
    at: Option<Spanned<AltitudeText>>,
    between: Option<Spanned<Vec<Spanned<AltitudeText>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpeed {
    at_or_below: Option<Spanned<SpeedText>>,
}

/// What an altitude looks like, for messages.
const ALTITUDE_EXPECTED: &str =
    "an altitude with its unit, like \"2600 ft\", \"792 m\" or \"FL130\"";
/// What a speed looks like, for messages.
const SPEED_EXPECTED: &str =
    "a calibrated airspeed with its unit, like \"250 kt\" or \"128.6 m/s\"";
/// What a coordinate looks like, for messages.
const ANGLE_EXPECTED: &str = "decimal degrees (a number) or a string of degrees, minutes, \
                              seconds and hemisphere, like \"40 25 54.0220 N\"";

/// Accepts a string and says what it was for when it meets anything else.
struct TextVisitor(&'static str);

impl Visitor<'_> for TextVisitor {
    type Value = String;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0)
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<String, E> {
        Ok(v.to_owned())
    }
}

/// An altitude as written, parsed later so that errors can name the key.
struct AltitudeText(String);

impl<'de> Deserialize<'de> for AltitudeText {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_str(TextVisitor(ALTITUDE_EXPECTED)).map(AltitudeText)
    }
}

/// A speed as written.
struct SpeedText(String);

impl<'de> Deserialize<'de> for SpeedText {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_str(TextVisitor(SPEED_EXPECTED)).map(SpeedText)
    }
}

/// A latitude or longitude as written: decimal degrees or a DMS string.
enum RawAngle {
    Degrees(f64),
    Dms(String),
}

struct AngleVisitor;

impl Visitor<'_> for AngleVisitor {
    type Value = RawAngle;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(ANGLE_EXPECTED)
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawAngle, E> {
        Ok(RawAngle::Degrees(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawAngle, E> {
        // Every coordinate worth accepting is far below 2^53, so the conversion is exact there;
        // larger values are rejected by the range check.
        Ok(RawAngle::Degrees(v as f64))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawAngle, E> {
        Ok(RawAngle::Degrees(v as f64))
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<RawAngle, E> {
        Ok(RawAngle::Dms(v.to_owned()))
    }
}

impl<'de> Deserialize<'de> for RawAngle {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(AngleVisitor)
    }
}

// ---------------------------------------------------------------------------------------------
// Values: each parser returns what was expected on failure; the caller adds file, line and key.

/// Latitude or longitude.
#[derive(Clone, Copy, PartialEq)]
enum Axis {
    Latitude,
    Longitude,
}

impl Axis {
    fn noun(self) -> &'static str {
        match self {
            Axis::Latitude => "latitude",
            Axis::Longitude => "longitude",
        }
    }

    fn limit_deg(self) -> f64 {
        match self {
            Axis::Latitude => 90.0,
            Axis::Longitude => 180.0,
        }
    }

    fn pattern(self) -> &'static str {
        match self {
            Axis::Latitude => "\"DD MM SS.sss H\" with H = N or S",
            Axis::Longitude => "\"DDD MM SS.sss H\" with H = E or W",
        }
    }

    /// The sign of a hemisphere letter on this axis, or what is wrong with it.
    fn hemisphere_sign(self, letter: &str) -> Result<f64, String> {
        match (self, letter) {
            (Axis::Latitude, "N") | (Axis::Longitude, "E") => Ok(1.0),
            (Axis::Latitude, "S") | (Axis::Longitude, "W") => Ok(-1.0),
            (Axis::Latitude, "E" | "W") => {
                Err(format!("a latitude's hemisphere is N or S, found {letter:?} (a longitude's)"))
            }
            (Axis::Longitude, "N" | "S") => {
                Err(format!("a longitude's hemisphere is E or W, found {letter:?} (a latitude's)"))
            }
            _ => Err(format!(
                "expected the hemisphere {} as the fourth part, found {letter:?}",
                if self == Axis::Latitude { "N or S" } else { "E or W" }
            )),
        }
    }
}

/// `true` for a non-empty run of ASCII digits of at most `max_len`.
fn is_digits(s: &str, max_len: usize) -> bool {
    !s.is_empty() && s.len() <= max_len && s.bytes().all(|b| b.is_ascii_digit())
}

/// A coordinate in degrees, checked against its axis's range.
fn parse_angle(raw: &RawAngle, axis: Axis) -> Result<f64, String> {
    let limit = axis.limit_deg();
    let noun = axis.noun();
    match raw {
        RawAngle::Degrees(v) => {
            if v.is_finite() && v.abs() <= limit {
                Ok(*v)
            } else {
                Err(format!("a {noun} in decimal degrees lies in [-{limit}, {limit}], found {v}"))
            }
        }
        RawAngle::Dms(text) => parse_dms(text, axis),
    }
}

/// Degrees, minutes, seconds and hemisphere, separated by white space.
fn parse_dms(text: &str, axis: Axis) -> Result<f64, String> {
    let noun = axis.noun();
    let pattern = axis.pattern();
    let parts: Vec<&str> = text.split_whitespace().collect();
    let [degrees, minutes, seconds, hemisphere] = parts[..] else {
        return Err(format!(
            "expected a {noun} as {pattern} (4 parts), found {} part{} in {text:?}",
            parts.len(),
            if parts.len() == 1 { "" } else { "s" }
        ));
    };
    if !is_digits(degrees, 3) {
        return Err(format!(
            "expected whole degrees (up to 3 digits) in {text:?}, found {degrees:?}"
        ));
    }
    if !is_digits(minutes, 2) {
        return Err(format!(
            "expected whole minutes (up to 2 digits) in {text:?}, found {minutes:?}"
        ));
    }
    let (whole_seconds, fraction) = seconds.split_once('.').unwrap_or((seconds, "0"));
    if !is_digits(whole_seconds, 2) || !is_digits(fraction, 12) {
        return Err(format!(
            "expected seconds like 54 or 54.0220 (up to 2 digits before the point) in {text:?}, \
             found {seconds:?}"
        ));
    }
    let sign = axis.hemisphere_sign(hemisphere)?;
    // The strings are checked to be short runs of digits, so these parses cannot fail; the
    // fallback keeps library code free of unwrap.
    let number = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
    let (d, m, s) = (number(degrees), number(minutes), number(seconds));
    if m >= 60.0 {
        return Err(format!("minutes must be below 60, found {minutes} in {text:?}"));
    }
    if s >= 60.0 {
        return Err(format!("seconds must be below 60, found {seconds} in {text:?}"));
    }
    let value = d + m / 60.0 + s / 3600.0;
    let limit = axis.limit_deg();
    if !(value <= limit) {
        return Err(format!("a {noun} is at most {limit} degrees, found {text:?}"));
    }
    Ok(sign * value)
}

/// A finite number followed by a unit suffix, or `None`.
fn number_before(text: &str, unit: &str) -> Option<f64> {
    let number = text.strip_suffix(unit)?.trim_end();
    // Reject what f64 parsing would accept but a file should not say: inf, NaN, empty.
    let value: f64 = number.parse().ok()?;
    value.is_finite().then_some(value)
}

/// An altitude in metres: `"2600 ft"`, `"792 m"`, `"FL130"`.
fn parse_altitude(text: &str) -> Result<f64, String> {
    let trimmed = text.trim();
    let metres = if let Some(level) = trimmed.strip_prefix("FL") {
        let level = level.trim_start();
        if !is_digits(level, 3) {
            return Err(format!(
                "expected a flight level like FL130 (up to 3 digits), found {text:?}"
            ));
        }
        level.parse::<f64>().ok().map(|l| l * FL_M)
    } else if let Some(ft) = number_before(trimmed, "ft") {
        Some(ft * FT_M)
    } else {
        number_before(trimmed, "m")
    };
    match metres {
        Some(h) if (MIN_ALTITUDE_M..=MAX_ALTITUDE_M).contains(&h) => Ok(h),
        Some(h) => Err(format!(
            "an altitude lies in [{MIN_ALTITUDE_M}, {MAX_ALTITUDE_M}] m, found {text:?} ({h} m)"
        )),
        None => Err(format!("expected {ALTITUDE_EXPECTED}, found {text:?}")),
    }
}

/// A speed in m/s: `"250 kt"`, `"128.6 m/s"`.
fn parse_speed(text: &str) -> Result<f64, String> {
    let trimmed = text.trim();
    let speed = number_before(trimmed, "kt")
        .map(|kt| kt * KT_M_S)
        .or_else(|| number_before(trimmed, "m/s"));
    match speed {
        Some(v) if v > 0.0 => Ok(v),
        Some(_) => Err(format!("a speed is positive, found {text:?}")),
        None => Err(format!("expected {SPEED_EXPECTED}, found {text:?}")),
    }
}

// ---------------------------------------------------------------------------------------------
// From the raw file to a procedure, with errors that point into the text.

/// A TOML text being parsed and its name, for errors that point into it, as
/// `file:line: key: message` ([`PlannerError::File`]). The procedure file and the planner's
/// configuration report through it; it is public so that the tool's other TOML files report
/// the same way.
pub struct Source<'a> {
    /// The file name as given, for messages.
    pub file: &'a str,
    /// The file's text.
    pub text: &'a str,
}

impl Source<'_> {
    /// The 1-based line holding the byte `offset` (the last line for an offset past the end).
    pub fn line_of(&self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        self.text.as_bytes()[..end].iter().filter(|&&b| b == b'\n').count() + 1
    }

    /// The 1-based column (in characters) of the byte `offset`.
    fn column_of(&self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        let bytes = &self.text.as_bytes()[..end];
        let line_start = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
        // Counting UTF-8 lead bytes counts characters without slicing the str.
        bytes[line_start..].iter().filter(|&&b| (b & 0xC0) != 0x80).count() + 1
    }

    /// An error at the line of `span` (no line when `None`) for `key`: what is wrong and what
    /// was expected.
    pub fn error(&self, span: Option<Range<usize>>, key: &str, message: String) -> PlannerError {
        PlannerError::File {
            file: self.file.to_owned(),
            line: span.map(|s| self.line_of(s.start)),
            key: key.to_owned(),
            message,
        }
    }

    /// A TOML error: a syntax error, or a type, unknown-key or missing-key error of the
    /// deserializer, whose key is found from its position in the document. A missing key is
    /// reported at the line of its table (line 1 at the top level) under its full name.
    pub fn toml_error(&self, error: &toml::de::Error) -> PlannerError {
        let span = error.span();
        let message = error.message().trim().to_owned();
        match DeTable::parse(self.text) {
            Err(_) => {
                let column =
                    span.as_ref().map(|s| format!(" (column {})", self.column_of(s.start)));
                self.error(span, "TOML syntax", format!("{message}{}", column.unwrap_or_default()))
            }
            Ok(document) => {
                let table = span
                    .as_ref()
                    .filter(|s| !s.is_empty())
                    .and_then(|s| key_in_table(document.get_ref(), s.start));
                // serde's words for a required key that is absent: the error's span is then
                // that of the table which lacks it (empty at the top level).
                let missing =
                    message.strip_prefix("missing field `").and_then(|rest| rest.strip_suffix('`'));
                let key = match (missing, table) {
                    (Some(field), Some(table)) => format!("{table}.{field}"),
                    (Some(field), None) => field.to_owned(),
                    (None, Some(key)) => key,
                    (None, None) => "(document)".to_owned(),
                };
                // A missing top-level key has an empty span at the start: line 1.
                let span = span.or(missing.map(|_| 0..0));
                self.error(span, &key, message)
            }
        }
    }

    /// A required value, or an error naming the missing key at the line of its table.
    fn required<'v, T>(
        &self,
        value: &'v Option<Spanned<T>>,
        table_span: Option<Range<usize>>,
        key: &str,
        expected: &str,
    ) -> Result<&'v Spanned<T>, PlannerError> {
        value
            .as_ref()
            .ok_or_else(|| self.error(table_span, key, format!("missing; expected {expected}")))
    }

    /// A required, non-blank name.
    fn name(
        &self,
        value: &Option<Spanned<String>>,
        table_span: Option<Range<usize>>,
        key: &str,
        expected: &str,
    ) -> Result<String, PlannerError> {
        let value = self.required(value, table_span, key, expected)?;
        let name = value.get_ref().trim();
        if name.is_empty() {
            return Err(self.error(
                Some(value.span()),
                key,
                format!("expected {expected}, found an empty string"),
            ));
        }
        Ok(name.to_owned())
    }

    fn angle(&self, value: &Spanned<RawAngle>, axis: Axis, key: &str) -> Result<f64, PlannerError> {
        parse_angle(value.get_ref(), axis).map_err(|m| self.error(Some(value.span()), key, m))
    }

    fn altitude(&self, value: &Spanned<AltitudeText>, key: &str) -> Result<f64, PlannerError> {
        parse_altitude(&value.get_ref().0).map_err(|m| self.error(Some(value.span()), key, m))
    }

    fn position(
        &self,
        lat: &Option<Spanned<RawAngle>>,
        lon: &Option<Spanned<RawAngle>>,
        table_span: Option<Range<usize>>,
        table_key: &str,
    ) -> Result<GeoPoint, PlannerError> {
        let lat_key = format!("{table_key}.lat");
        let lon_key = format!("{table_key}.lon");
        let lat = self.required(
            lat,
            table_span.clone(),
            &lat_key,
            "a latitude, like \"40 25 54.0220 N\" or 40.4317",
        )?;
        let lon = self.required(
            lon,
            table_span,
            &lon_key,
            "a longitude, like \"003 29 37.3611 W\" or -3.4937",
        )?;
        Ok(GeoPoint::new(
            self.angle(lat, Axis::Latitude, &lat_key)?,
            self.angle(lon, Axis::Longitude, &lon_key)?,
        ))
    }

    fn altitude_constraint(
        &self,
        raw: &Spanned<RawAltitude>,
        key: &str,
    ) -> Result<AltitudeConstraint, PlannerError> {
        let table = raw.get_ref();
        let given: Vec<&str> = [
            ("at_or_above", table.at_or_above.is_some()),
            ("at_or_below", table.at_or_below.is_some()),
            ("at", table.at.is_some()),
            ("between", table.between.is_some()),
        ]
        .iter()
        .filter(|(_, present)| *present)
        .map(|(kind, _)| *kind)
        .collect();
        if given.len() != 1 {
            return Err(self.error(
                Some(raw.span()),
                key,
                format!(
                    "expected exactly one of at_or_above, at_or_below, at, between; found {}",
                    if given.is_empty() { "none".to_owned() } else { given.join(" and ") }
                ),
            ));
        }
        if let Some(h) = &table.at_or_above {
            return Ok(AltitudeConstraint::AtOrAbove(
                self.altitude(h, &format!("{key}.at_or_above"))?,
            ));
        }
        if let Some(h) = &table.at_or_below {
            return Ok(AltitudeConstraint::AtOrBelow(
                self.altitude(h, &format!("{key}.at_or_below"))?,
            ));
        }
        if let Some(h) = &table.at {
            return Ok(AltitudeConstraint::At(self.altitude(h, &format!("{key}.at"))?));
        }
        let between_key = format!("{key}.between");
        let Some(between) = &table.between else {
            return Err(self.error(
                Some(raw.span()),
                key,
                "expected an altitude constraint".to_owned(),
            ));
        };
        let [lower, upper] = between.get_ref().as_slice() else {
            return Err(self.error(
                Some(between.span()),
                &between_key,
                format!(
                    "expected two altitudes [lower, upper], like [\"FL100\", \"FL130\"], found {}",
                    between.get_ref().len()
                ),
            ));
        };
        let lower_m = self.altitude(lower, &format!("{between_key}[0]"))?;
        let upper_m = self.altitude(upper, &format!("{between_key}[1]"))?;
        if !(lower_m <= upper_m) {
            return Err(self.error(
                Some(between.span()),
                &between_key,
                format!(
                    "the lower limit {:?} ({lower_m} m) is above the upper limit {:?} \
                     ({upper_m} m); expected [lower, upper]",
                    lower.get_ref().0,
                    upper.get_ref().0
                ),
            ));
        }
        Ok(AltitudeConstraint::Between(lower_m, upper_m))
    }

    fn speed_limit(&self, raw: &Spanned<RawSpeed>, key: &str) -> Result<f64, PlannerError> {
        let limit_key = format!("{key}.at_or_below");
        let value = self.required(
            &raw.get_ref().at_or_below,
            Some(raw.span()),
            &limit_key,
            SPEED_EXPECTED,
        )?;
        parse_speed(&value.get_ref().0).map_err(|m| self.error(Some(value.span()), &limit_key, m))
    }

    fn fix(&self, raw: &Spanned<RawFix>, key: &str) -> Result<Fix, PlannerError> {
        let span = Some(raw.span());
        let fix = raw.get_ref();
        let name = self.name(
            &fix.name,
            span.clone(),
            &format!("{key}.name"),
            "the fix's name, like \"MD050\"",
        )?;
        let position = self.position(&fix.lat, &fix.lon, span, key)?;
        let altitude = match &fix.altitude {
            Some(a) => Some(self.altitude_constraint(a, &format!("{key}.altitude"))?),
            None => None,
        };
        let max_speed_cas_m_s = match &fix.speed {
            Some(s) => Some(self.speed_limit(s, &format!("{key}.speed"))?),
            None => None,
        };
        Ok(Fix { name, position, altitude, max_speed_cas_m_s })
    }

    fn procedure(&self, raw: RawProcedure) -> Result<Procedure, PlannerError> {
        let name = self.name(&raw.name, None, "name", "the procedure's name, like \"PINAR1U\"")?;
        let airport =
            self.name(&raw.airport, None, "airport", "the airport's ICAO code, like \"LEMD\"")?;
        let runway =
            self.name(&raw.runway, None, "runway", "the departure runway, like \"14L\"")?;
        let transition_altitude_m = match &raw.transition_altitude {
            Some(h) => Some(self.altitude(h, "transition_altitude")?),
            None => None,
        };
        let der = self.required(
            &raw.departure_end,
            None,
            "departure_end",
            "a [departure_end] table with the runway's departure end: lat, lon, elevation",
        )?;
        let der_span = Some(der.span());
        let departure_end = self.position(
            &der.get_ref().lat,
            &der.get_ref().lon,
            der_span.clone(),
            "departure_end",
        )?;
        let elevation = self.required(
            &der.get_ref().elevation,
            der_span,
            "departure_end.elevation",
            "the DER's elevation, like \"572 m\" or \"1877 ft\"",
        )?;
        let departure_end_elevation_m = self.altitude(elevation, "departure_end.elevation")?;
        let raw_fixes = self.required(
            &raw.fixes,
            None,
            "fixes",
            "one [[fixes]] table per fix, in flying order",
        )?;
        if raw_fixes.get_ref().is_empty() {
            return Err(self.error(
                Some(raw_fixes.span()),
                "fixes",
                "expected at least one fix".to_owned(),
            ));
        }
        let mut fixes: Vec<Fix> = Vec::with_capacity(raw_fixes.get_ref().len());
        let mut previous = (departure_end, "the departure end".to_owned());
        for (index, raw_fix) in raw_fixes.get_ref().iter().enumerate() {
            let key = format!("fixes[{index}]");
            let fix = self.fix(raw_fix, &key)?;
            if let Some(first) = fixes.iter().position(|f| f.name == fix.name) {
                return Err(self.error(
                    raw_fix.get_ref().name.as_ref().map(Spanned::span),
                    &format!("{key}.name"),
                    format!(
                        "{:?} is also the name of fixes[{first}]; fix names must be unique",
                        fix.name
                    ),
                ));
            }
            let leg_m: f64 = WGS84.inverse(
                previous.0.lat_deg,
                previous.0.lon_deg,
                fix.position.lat_deg,
                fix.position.lon_deg,
            );
            if !(leg_m >= MIN_LEG_M) {
                return Err(self.error(
                    Some(raw_fix.span()),
                    &key,
                    format!(
                        "{} lies {leg_m:.3} m from {}; every leg must be at least {MIN_LEG_M} m \
                         long to have a course",
                        fix.name, previous.1
                    ),
                ));
            }
            previous = (fix.position, fix.name.clone());
            fixes.push(fix);
        }
        Ok(Procedure {
            name,
            airport,
            runway,
            transition_altitude_m,
            departure_end,
            departure_end_elevation_m,
            fixes,
        })
    }
}

/// The key path (`fixes[1].lat`) of the entry of `table` at byte `offset`, if any.
///
/// Spans of standard tables and of array-of-tables elements cover only their headers, so the
/// search descends into every table rather than trusting the container's span.
fn key_in_table(table: &DeTable<'_>, offset: usize) -> Option<String> {
    for (key, value) in table.iter() {
        let name = key.get_ref().as_ref();
        // On the key itself, even of a `[[table]]` header whose element spans cover it.
        if key.span().contains(&offset) {
            return Some(name.to_owned());
        }
        if let Some(sub) = key_in_value(value, offset) {
            return Some(format!("{name}{sub}"));
        }
        let key_span = key.span();
        let value_span = value.span();
        let leaf = !value.get_ref().is_table() && !value.get_ref().is_array();
        let on_entry = leaf && (key_span.start..value_span.end).contains(&offset);
        if on_entry || value_span.contains(&offset) {
            return Some(name.to_owned());
        }
    }
    None
}

/// The rest of the key path (`.lat`, `[1].lat`) inside `value` at byte `offset`, if any.
fn key_in_value(value: &Spanned<DeValue<'_>>, offset: usize) -> Option<String> {
    match value.get_ref() {
        DeValue::Table(table) => key_in_table(table, offset).map(|sub| format!(".{sub}")),
        DeValue::Array(items) => items.iter().enumerate().find_map(|(index, item)| {
            key_in_value(item, offset)
                .map(|sub| format!("[{index}]{sub}"))
                .or_else(|| item.span().contains(&offset).then(|| format!("[{index}]")))
        }),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A DMS string and the degrees it means, or a piece of the expected error message.
    fn check_dms(text: &str, axis: Axis, expected: Result<f64, &str>) {
        match (parse_dms(text, axis), expected) {
            // Tolerance: decimal seconds to 4 places are 3e-8 degrees; the sums round at 1e-14.
            (Ok(got), Ok(want)) => assert!((got - want).abs() < 1e-12, "{text}: {got} vs {want}"),
            (Err(got), Err(want)) => assert!(got.contains(want), "{text}: {got:?} lacks {want:?}"),
            (got, want) => panic!("{text}: got {got:?}, expected {want:?}"),
        }
    }

    #[test]
    fn dms_strings_parse_or_say_what_is_wrong() {
        use Axis::{Latitude as Lat, Longitude as Lon};
        check_dms("40 25 54.0220 N", Lat, Ok(40.0 + 25.0 / 60.0 + 54.022 / 3600.0));
        check_dms("003 29 37.3611 W", Lon, Ok(-(3.0 + 29.0 / 60.0 + 37.3611 / 3600.0)));
        check_dms("40 51 14 N", Lat, Ok(40.0 + 51.0 / 60.0 + 14.0 / 3600.0));
        check_dms("  33 52 04.2  S ", Lat, Ok(-(33.0 + 52.0 / 60.0 + 4.2 / 3600.0)));
        check_dms("151 12 36.7 E", Lon, Ok(151.0 + 12.0 / 60.0 + 36.7 / 3600.0));
        check_dms("90 00 00 N", Lat, Ok(90.0));
        check_dms("180 00 00.000 W", Lon, Ok(-180.0));
        check_dms("0 0 0 S", Lat, Ok(0.0));
        check_dms("40 60 00 N", Lat, Err("minutes must be below 60, found 60"));
        check_dms("40 25 60.0 N", Lat, Err("seconds must be below 60, found 60.0"));
        check_dms("90 00 00.1 N", Lat, Err("a latitude is at most 90 degrees"));
        check_dms("91 00 00 S", Lat, Err("a latitude is at most 90 degrees"));
        check_dms("180 00 01 E", Lon, Err("a longitude is at most 180 degrees"));
        check_dms("40 25 54.0 E", Lat, Err("a latitude's hemisphere is N or S, found \"E\""));
        check_dms("003 29 37 N", Lon, Err("a longitude's hemisphere is E or W, found \"N\""));
        check_dms("40 25 54 X", Lat, Err("expected the hemisphere N or S"));
        check_dms("40 25 54 n", Lat, Err("expected the hemisphere N or S"));
        check_dms("40 25 54.0220", Lat, Err("(4 parts), found 3 parts"));
        check_dms("40 25 N", Lat, Err("found 3 parts"));
        check_dms("", Lat, Err("found 0 parts"));
        check_dms("40 25 54 N extra", Lat, Err("found 5 parts"));
        check_dms("40.5 25 54 N", Lat, Err("expected whole degrees"));
        check_dms("-40 25 54 N", Lat, Err("expected whole degrees"));
        check_dms("1000 25 54 E", Lon, Err("expected whole degrees (up to 3 digits)"));
        check_dms("40 2.5 54 N", Lat, Err("expected whole minutes"));
        check_dms("40 25 54. N", Lat, Err("expected seconds"));
        check_dms("40 25 .5 N", Lat, Err("expected seconds"));
        check_dms("40 25 5e1 N", Lat, Err("expected seconds"));
        check_dms("40 25 154 N", Lat, Err("expected seconds"));
        check_dms("40° 25' 54\" N", Lat, Err("expected whole degrees"));
    }

    #[test]
    fn decimal_degrees_are_range_checked() {
        assert_eq!(parse_angle(&RawAngle::Degrees(-3.53258), Axis::Longitude), Ok(-3.53258));
        assert_eq!(parse_angle(&RawAngle::Degrees(90.0), Axis::Latitude), Ok(90.0));
        let err = parse_angle(&RawAngle::Degrees(90.5), Axis::Latitude).expect_err("rejected");
        assert!(
            err.contains("a latitude in decimal degrees lies in [-90, 90], found 90.5"),
            "{err}"
        );
        assert!(parse_angle(&RawAngle::Degrees(-180.01), Axis::Longitude).is_err());
        assert!(parse_angle(&RawAngle::Degrees(f64::NAN), Axis::Longitude).is_err());
    }

    #[test]
    fn altitudes_carry_their_units() {
        // Hand arithmetic with the international foot: FL130 = 13000 ft = 3962.4 m.
        assert_relative_eq!(
            parse_altitude("FL130").expect("accepted"),
            3962.4,
            max_relative = 1e-15
        );
        assert_relative_eq!(
            parse_altitude("FL 100").expect("accepted"),
            3048.0,
            max_relative = 1e-15
        );
        assert_relative_eq!(
            parse_altitude("FL050").expect("accepted"),
            1524.0,
            max_relative = 1e-15
        );
        assert_relative_eq!(
            parse_altitude("2600 ft").expect("accepted"),
            792.48,
            max_relative = 1e-15
        );
        assert_relative_eq!(
            parse_altitude("2600ft").expect("accepted"),
            792.48,
            max_relative = 1e-15
        );
        assert_relative_eq!(
            parse_altitude("1877.5 ft").expect("accepted"),
            572.262,
            max_relative = 1e-15
        );
        assert_eq!(parse_altitude("792 m"), Ok(792.0));
        assert_eq!(parse_altitude(" -3 m "), Ok(-3.0));
        for bad in
            ["2600", "2600 feet", "FL", "FL13.5", "FL1300", "fl130", "ft", "inf m", "NaN ft", "m"]
        {
            let err = parse_altitude(bad).expect_err("rejected");
            assert!(err.contains(&format!("{bad:?}")), "{bad}: {err}");
        }
        assert!(parse_altitude("2600 ft").is_ok());
        let err = parse_altitude("70000 ft").expect_err("rejected");
        assert!(err.contains("an altitude lies in [-1000, 20000] m"), "{err}");
        assert!(parse_altitude("-1001 m").is_err());
    }

    #[test]
    fn speeds_carry_their_units() {
        // 250 kt = 250 x 1852 / 3600 m/s.
        assert_relative_eq!(
            parse_speed("250 kt").expect("accepted"),
            250.0 * 1852.0 / 3600.0,
            max_relative = 1e-15
        );
        assert_relative_eq!(
            parse_speed("210kt").expect("accepted"),
            210.0 * 1852.0 / 3600.0,
            max_relative = 1e-15
        );
        assert_eq!(parse_speed("128.6 m/s"), Ok(128.6));
        assert!(parse_speed("0 kt").expect_err("rejected").contains("positive"));
        assert!(parse_speed("-5 m/s").expect_err("rejected").contains("positive"));
        for bad in ["250", "250 knots", "250 KT", "250 km/h", "m/s", "inf kt"] {
            assert!(
                parse_speed(bad).expect_err("rejected").contains("expected a calibrated airspeed"),
                "{bad}"
            );
        }
    }

    #[test]
    fn courses_and_turns_wrap() {
        assert_eq!(course(-0.0), 0.0);
        assert_eq!(course(-1e-300), 0.0);
        assert_eq!(course(-90.0), 270.0);
        assert_eq!(course(180.0), 180.0);
        assert_eq!(signed_turn(350.0, 10.0), 20.0);
        assert_eq!(signed_turn(10.0, 350.0), -20.0);
        assert_eq!(signed_turn(0.0, 180.0), 180.0);
        assert_eq!(signed_turn(90.0, 270.0), 180.0);
    }

    #[test]
    fn lines_and_columns_count_from_one() {
        let source = Source { file: "f", text: "ab\ncdé\nx" };
        assert_eq!(source.line_of(0), 1);
        assert_eq!(source.line_of(3), 2);
        assert_eq!(source.line_of(8), 3);
        assert_eq!(source.line_of(1000), 3);
        assert_eq!(source.column_of(3), 1);
        assert_eq!(source.column_of(7), 4, "é is one character of two bytes");
    }
}
