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

mod parse;

use geographiclib_rs::{DirectGeodesic, Geodesic, InverseGeodesic};
use ilc_atmosphere::isa::H_MAX_MODEL_M;
use ilc_atmosphere::units::DEG_RAD;
use ilc_dynamics::{Course, CourseError, RouteLeg};
use std::sync::LazyLock;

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

    /// The route's course as the vertical-plane model takes it ([`ilc_dynamics::Course`]):
    /// constant on each leg, stepping at each fix, on which a truth resolves its wind.
    ///
    /// A leg from the DER or a fix to the next fix holds the true course of its geodesic at
    /// the leg's midpoint (`position_at`): the geodesic's azimuth changes along a leg (on
    /// PINAR1U by 0.03-0.4 deg), and its middle is the constant closest to it over the leg.
    /// Past the last fix the course is the last leg's arrival course, on which the route
    /// continues; before the DER, the first leg's. The turns are the corners of the route
    /// (no turn anticipation), so the along-track distance and the fixes' positions are
    /// those of [`Route::fixes`].
    ///
    /// # Errors
    /// [`ilc_dynamics::CourseError`] for a route whose fixes are not in increasing
    /// along-track order or whose positions give no finite course; a parsed procedure's route
    /// (legs of at least [`MIN_LEG_M`]) never has one.
    pub fn course(&self) -> Result<Course, CourseError> {
        let mut legs = Vec::with_capacity(self.fixes.len() + 1);
        let mut start_m = 0.0;
        for fix in &self.fixes {
            let (_, course_deg) = self.position_at(start_m + 0.5 * fix.leg_m);
            legs.push(RouteLeg { start_m, course_rad: course_deg * DEG_RAD });
            start_m = fix.along_track_m;
        }
        let beyond_deg = self.fixes.last().map_or(self.departure_course_deg, |f| f.course_in_deg);
        legs.push(RouteLeg { start_m, course_rad: beyond_deg * DEG_RAD });
        Course::route(&legs)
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
