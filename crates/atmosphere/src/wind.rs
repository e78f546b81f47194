//! Wind fields: along-track and cross-track wind and their vertical gradients.
//!
//! The dynamics are written for the air-relative velocity; the wind enters the kinematics
//! (ground speed = `V cos(gamma) + along`) and, through its vertical gradient, the dynamic
//! equations. A [`WindField`] answers both at a point given by pressure altitude, along-track
//! distance, time and the track course there.
//!
//! Directions follow the meteorological convention: the direction the wind blows *from*,
//! clockwise from true north. Along-track wind is positive as a tailwind; cross-track wind is
//! positive when it blows towards the right of the track.

use crate::Scalar;
use crate::grid::{AlongTrackGrid, GridError};
use thiserror::Error;

/// Where the wind is asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindQuery<S> {
    /// Pressure altitude, m.
    pub alt_m: S,
    /// Along-track distance from the procedure's origin, m.
    pub along_track_m: S,
    /// Time since the start of the flight, s.
    pub time_s: S,
    /// Track course over the ground, rad clockwise from true north.
    pub course_rad: f64,
}

impl<S: Scalar> WindQuery<S> {
    /// A query at altitude `alt_m` on course `course_rad`, at along-track distance and time 0.
    pub fn at_altitude(alt_m: S, course_rad: f64) -> Self {
        Self { alt_m, along_track_m: S::cst(0.0), time_s: S::cst(0.0), course_rad }
    }
}

/// The wind at one point, resolved on the track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wind<S> {
    /// Wind component along the track (tailwind positive), m/s.
    pub along_m_s: S,
    /// Wind component across the track (towards the right positive), m/s.
    pub cross_m_s: S,
    /// Vertical gradient of the along-track component, 1/s.
    pub d_along_d_alt_per_s: S,
    /// Vertical gradient of the cross-track component, 1/s.
    pub d_cross_d_alt_per_s: S,
}

impl<S: Scalar> Wind<S> {
    /// No wind.
    pub fn calm() -> Self {
        let zero = S::cst(0.0);
        Self {
            along_m_s: zero,
            cross_m_s: zero,
            d_along_d_alt_per_s: zero,
            d_cross_d_alt_per_s: zero,
        }
    }

    /// The wind's `[north, east]` components (the vector it blows towards) on a track of
    /// course `course_rad`: the inverse of resolving it there.
    pub fn north_east(&self, course_rad: f64) -> [S; 2] {
        let (sin_c, cos_c) = course_rad.sin_cos();
        [
            self.along_m_s * cos_c - self.cross_m_s * sin_c,
            self.along_m_s * sin_c + self.cross_m_s * cos_c,
        ]
    }

    /// Resolve a wind given by its north and east components (and their altitude derivatives)
    /// on a track of course `course_rad`.
    fn from_north_east(north: S, east: S, d_north: S, d_east: S, course_rad: f64) -> Self {
        let (sin_c, cos_c) = course_rad.sin_cos();
        Self {
            along_m_s: north * cos_c + east * sin_c,
            cross_m_s: east * cos_c - north * sin_c,
            d_along_d_alt_per_s: d_north * cos_c + d_east * sin_c,
            d_cross_d_alt_per_s: d_east * cos_c - d_north * sin_c,
        }
    }
}

/// A wind field the simulator and the models can query.
pub trait WindField {
    /// The wind at a point.
    fn wind<S: Scalar>(&self, query: &WindQuery<S>) -> Wind<S>;
}

/// Errors in the definition of a wind field.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum WindError {
    /// A tabulated profile needs at least one row.
    #[error("a wind profile needs at least one row")]
    EmptyProfile,
    /// Rows must be in strictly increasing altitude.
    #[error(
        "wind profile row {row}: altitude {alt_m} m is not above the previous row's {previous_m} m"
    )]
    NotIncreasing {
        /// Row index (0-based).
        row: usize,
        /// Its altitude, m.
        alt_m: f64,
        /// The previous row's altitude, m.
        previous_m: f64,
    },
    /// A value is not finite or out of its range.
    #[error("{field}: expected {expected}, found {value}")]
    OutOfRange {
        /// The field.
        field: String,
        /// What was expected.
        expected: &'static str,
        /// The value found.
        value: f64,
    },
}

/// No wind anywhere.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Calm;

impl WindField for Calm {
    fn wind<S: Scalar>(&self, _query: &WindQuery<S>) -> Wind<S> {
        Wind::calm()
    }
}

/// One row of a tabulated wind profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileRow {
    /// Pressure altitude, m.
    pub alt_m: f64,
    /// Wind speed, m/s (non-negative).
    pub speed_m_s: f64,
    /// Direction the wind blows from, rad clockwise from true north.
    pub from_direction_rad: f64,
}

/// A wind profile tabulated in altitude, linearly interpolated.
///
/// The north and east components are interpolated, not speed and direction, so a profile
/// that veers through north (350 deg to 10 deg) turns the short way and the vertical gradient
/// is that of the interpolant. Outside the table the end rows hold (gradient zero).
#[derive(Clone, Debug, PartialEq)]
pub struct WindProfile {
    alt_m: Vec<f64>,
    north_m_s: Vec<f64>,
    east_m_s: Vec<f64>,
}

impl WindProfile {
    /// A profile from rows in strictly increasing altitude.
    pub fn new(rows: &[ProfileRow]) -> Result<Self, WindError> {
        if rows.is_empty() {
            return Err(WindError::EmptyProfile);
        }
        let mut profile = Self { alt_m: Vec::new(), north_m_s: Vec::new(), east_m_s: Vec::new() };
        for (i, row) in rows.iter().enumerate() {
            finite(&format!("row {i}: altitude"), row.alt_m)?;
            finite(&format!("row {i}: direction"), row.from_direction_rad)?;
            if !(row.speed_m_s.is_finite() && row.speed_m_s >= 0.0) {
                return Err(WindError::OutOfRange {
                    field: format!("row {i}: speed"),
                    expected: "a finite, non-negative speed",
                    value: row.speed_m_s,
                });
            }
            if let Some(&previous_m) = profile.alt_m.last()
                && row.alt_m <= previous_m
            {
                return Err(WindError::NotIncreasing { row: i, alt_m: row.alt_m, previous_m });
            }
            // The wind blows towards from_direction + pi.
            let (sin_d, cos_d) = row.from_direction_rad.sin_cos();
            profile.alt_m.push(row.alt_m);
            profile.north_m_s.push(-row.speed_m_s * cos_d);
            profile.east_m_s.push(-row.speed_m_s * sin_d);
        }
        Ok(profile)
    }
}

impl WindField for WindProfile {
    fn wind<S: Scalar>(&self, query: &WindQuery<S>) -> Wind<S> {
        let h = query.alt_m;
        let n = self.alt_m.len();
        let zero = S::cst(0.0);
        let (north, east, d_north, d_east) = if n == 1 || h.value() <= self.alt_m[0] {
            (S::cst(self.north_m_s[0]), S::cst(self.east_m_s[0]), zero, zero)
        } else if h.value() >= self.alt_m[n - 1] {
            (S::cst(self.north_m_s[n - 1]), S::cst(self.east_m_s[n - 1]), zero, zero)
        } else {
            // First row strictly above h; the guards above make 1 <= upper <= n - 1.
            let upper = self.alt_m.partition_point(|&a| a <= h.value());
            let lower = upper - 1;
            let span = self.alt_m[upper] - self.alt_m[lower];
            let frac = (h - self.alt_m[lower]) / span;
            let d_north = (self.north_m_s[upper] - self.north_m_s[lower]) / span;
            let d_east = (self.east_m_s[upper] - self.east_m_s[lower]) / span;
            (
                frac * (self.north_m_s[upper] - self.north_m_s[lower]) + self.north_m_s[lower],
                frac * (self.east_m_s[upper] - self.east_m_s[lower]) + self.east_m_s[lower],
                S::cst(d_north),
                S::cst(d_east),
            )
        };
        Wind::from_north_east(north, east, d_north, d_east, query.course_rad)
    }
}

/// The shape of a boundary-layer wind profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BoundaryLayerLaw {
    /// `u(z) = u_ref (z / z_ref)^exponent` (Hellmann power law; about 1/7 over open terrain).
    PowerLaw {
        /// The exponent.
        exponent: f64,
    },
    /// `u(z) = u_ref ln(z / z0) / ln(z_ref / z0)` (neutral logarithmic law).
    Logarithmic {
        /// Aerodynamic roughness length z0, m.
        roughness_m: f64,
    },
}

/// A wind of constant direction whose speed grows with height above ground by a
/// boundary-layer law, capped at a top altitude above which it holds.
///
/// Heights `z` are measured above `ground_alt_m`; below the ground (or the roughness length
/// for the log law) the wind is calm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryLayerWind {
    law: BoundaryLayerLaw,
    speed_ref_m_s: f64,
    height_ref_m: f64,
    ground_alt_m: f64,
    top_alt_m: f64,
    from_direction_rad: f64,
}

impl BoundaryLayerWind {
    /// A boundary-layer wind of speed `speed_ref_m_s` at `height_ref_m` above a ground at
    /// pressure altitude `ground_alt_m`, constant above `top_alt_m`.
    pub fn new(
        law: BoundaryLayerLaw,
        speed_ref_m_s: f64,
        height_ref_m: f64,
        ground_alt_m: f64,
        top_alt_m: f64,
        from_direction_rad: f64,
    ) -> Result<Self, WindError> {
        positive("reference speed", speed_ref_m_s, true)?;
        positive("reference height", height_ref_m, false)?;
        finite("ground altitude", ground_alt_m)?;
        finite("direction", from_direction_rad)?;
        if !(top_alt_m.is_finite() && top_alt_m > ground_alt_m) {
            return Err(WindError::OutOfRange {
                field: "top altitude".into(),
                expected: "a finite altitude above the ground altitude",
                value: top_alt_m,
            });
        }
        match law {
            BoundaryLayerLaw::PowerLaw { exponent } => positive("exponent", exponent, false)?,
            BoundaryLayerLaw::Logarithmic { roughness_m } => {
                positive("roughness length", roughness_m, false)?;
                if roughness_m >= height_ref_m {
                    return Err(WindError::OutOfRange {
                        field: "roughness length".into(),
                        expected: "a roughness length below the reference height",
                        value: roughness_m,
                    });
                }
            }
        }
        Ok(Self { law, speed_ref_m_s, height_ref_m, ground_alt_m, top_alt_m, from_direction_rad })
    }

    /// Wind speed and its vertical derivative at height `z` above ground.
    fn speed<S: Scalar>(&self, z: S) -> (S, S) {
        let zero = S::cst(0.0);
        match self.law {
            BoundaryLayerLaw::PowerLaw { exponent } => {
                if z.value() <= 0.0 {
                    return (zero, zero);
                }
                let u = (z / self.height_ref_m).powf(exponent) * self.speed_ref_m_s;
                (u, u * exponent / z)
            }
            BoundaryLayerLaw::Logarithmic { roughness_m } => {
                if z.value() <= roughness_m {
                    return (zero, zero);
                }
                let scale = self.speed_ref_m_s / (self.height_ref_m / roughness_m).ln();
                ((z / roughness_m).ln() * scale, z.recip() * scale)
            }
        }
    }
}

impl WindField for BoundaryLayerWind {
    fn wind<S: Scalar>(&self, query: &WindQuery<S>) -> Wind<S> {
        let capped = query.alt_m.value() >= self.top_alt_m;
        let alt = if capped { S::cst(self.top_alt_m) } else { query.alt_m };
        let (speed, d_speed) = self.speed(alt - self.ground_alt_m);
        let d_speed = if capped { S::cst(0.0) } else { d_speed };
        let (sin_d, cos_d) = self.from_direction_rad.sin_cos();
        Wind::from_north_east(
            speed * (-cos_d),
            speed * (-sin_d),
            d_speed * (-cos_d),
            d_speed * (-sin_d),
            query.course_rad,
        )
    }
}

/// A wind tabulated along a route: on a grid of along-track distances, pressure altitudes
/// and times, interpolated linearly in each (trilinear), as a weather file's field sampled
/// at the route's positions gives it.
///
/// The north and east components are interpolated (as in [`WindProfile`]), and the vertical
/// gradient is that of the interpolant: constant between two altitudes at a given distance
/// and time, zero outside the altitudes, where the end altitudes' wind holds. Outside the
/// distances and times the end values hold too ([`AlongTrackGrid`]). A query's time is the
/// time since the start of the flight; the field reads it at `start_s` (see
/// [`WindModel::starting_at`]) after its own origin, so that consecutive flights meet the
/// weather of their own departure time.
#[derive(Clone, Debug, PartialEq)]
pub struct AlongTrackWind {
    /// `[north, east]` components, m/s.
    grid: AlongTrackGrid<2>,
    /// The flight's start on the field's time axis, s.
    start_s: f64,
}

impl AlongTrackWind {
    /// A field on the axes `along_track_m`, `alt_m` and `time_s` (each non-empty, finite and
    /// strictly increasing), with `north_m_s` and `east_m_s` given for every node in the
    /// layout `(t * along_track_m.len() + x) * alt_m.len() + h`, all finite.
    pub fn new(
        along_track_m: Vec<f64>,
        alt_m: Vec<f64>,
        time_s: Vec<f64>,
        north_m_s: Vec<f64>,
        east_m_s: Vec<f64>,
    ) -> Result<Self, WindError> {
        let grid = AlongTrackGrid::new(
            along_track_m,
            alt_m,
            time_s,
            [("north component", north_m_s), ("east component", east_m_s)],
        )
        .map_err(|e| match e {
            GridError::Empty { .. } => WindError::EmptyProfile,
            GridError::OutOfRange { field, expected, value } => {
                WindError::OutOfRange { field, expected, value }
            }
        })?;
        Ok(Self { grid, start_s: 0.0 })
    }

    /// The field's altitudes, m.
    pub fn altitudes_m(&self) -> &[f64] {
        self.grid.altitudes_m()
    }

    /// The field's times, s.
    pub fn times_s(&self) -> &[f64] {
        self.grid.times_s()
    }

    fn scaled(&self, factor: f64) -> Self {
        Self { grid: self.grid.scaled(factor), start_s: self.start_s }
    }
}

impl WindField for AlongTrackWind {
    fn wind<S: Scalar>(&self, query: &WindQuery<S>) -> Wind<S> {
        let time_s = query.time_s + self.start_s;
        let ([north, east], [d_north, d_east]) =
            self.grid.interpolate(query.along_track_m, query.alt_m, time_s);
        Wind::from_north_east(north, east, d_north, d_east, query.course_rad)
    }
}

/// Any of the wind fields of this crate, for configuration-driven use.
#[derive(Clone, Debug, PartialEq)]
pub enum WindModel {
    /// No wind.
    Calm(Calm),
    /// A tabulated profile.
    Profile(WindProfile),
    /// A boundary-layer law.
    BoundaryLayer(BoundaryLayerWind),
    /// A field tabulated along a route, in altitude and in time (a weather file's).
    AlongTrack(AlongTrackWind),
    /// The sum of two fields, vector by vector (so their vertical gradients add too): a
    /// known wind with a variation of another on top ([`WindModel::sum`]).
    Sum(Box<[WindModel; 2]>),
}

impl Default for WindModel {
    fn default() -> Self {
        Self::Calm(Calm)
    }
}

impl WindModel {
    /// The same field with every wind vector (and so its vertical gradient) multiplied by
    /// `factor`: a factor of 0 is calm, a negative one reverses the wind. This is the
    /// per-flight variation of a wind's speed; the wind is scaled at the field, not in the
    /// model, because the crab angle makes the ground speed non-linear in the wind.
    pub fn scaled(&self, factor: f64) -> Self {
        if factor == 0.0 {
            return Self::Calm(Calm);
        }
        match self {
            Self::Calm(c) => Self::Calm(*c),
            Self::Profile(p) => Self::Profile(WindProfile {
                alt_m: p.alt_m.clone(),
                north_m_s: p.north_m_s.iter().map(|n| n * factor).collect(),
                east_m_s: p.east_m_s.iter().map(|e| e * factor).collect(),
            }),
            Self::BoundaryLayer(b) => Self::BoundaryLayer(BoundaryLayerWind {
                speed_ref_m_s: b.speed_ref_m_s * factor,
                ..*b
            }),
            Self::AlongTrack(a) => Self::AlongTrack(a.scaled(factor)),
            Self::Sum(parts) => {
                let [a, b] = &**parts;
                Self::Sum(Box::new([a.scaled(factor), b.scaled(factor)]))
            }
        }
    }

    /// The field of `a` plus `b`; a calm part is left out, so a sum with calm air is the
    /// other field itself.
    pub fn sum(a: Self, b: Self) -> Self {
        match (a, b) {
            (Self::Calm(_), other) | (other, Self::Calm(_)) => other,
            (a, b) => Self::Sum(Box::new([a, b])),
        }
    }

    /// The same field for a flight that starts `start_s` after the field's time origin: a
    /// query's time (since the start of the flight) is read at `start_s` later in the
    /// field. Only a field that varies in time ([`AlongTrackWind`]) changes.
    pub fn starting_at(&self, start_s: f64) -> Self {
        match self {
            Self::AlongTrack(a) => {
                Self::AlongTrack(AlongTrackWind { start_s, grid: a.grid.clone() })
            }
            Self::Sum(parts) => {
                let [a, b] = &**parts;
                Self::Sum(Box::new([a.starting_at(start_s), b.starting_at(start_s)]))
            }
            other => other.clone(),
        }
    }

    /// Whether the field changes with time.
    pub fn varies_in_time(&self) -> bool {
        match self {
            Self::AlongTrack(a) => a.times_s().len() > 1,
            Self::Sum(parts) => parts.iter().any(Self::varies_in_time),
            _ => false,
        }
    }
}

impl WindField for WindModel {
    fn wind<S: Scalar>(&self, query: &WindQuery<S>) -> Wind<S> {
        match self {
            Self::Calm(w) => w.wind(query),
            Self::Profile(w) => w.wind(query),
            Self::BoundaryLayer(w) => w.wind(query),
            Self::AlongTrack(w) => w.wind(query),
            Self::Sum(parts) => {
                let (a, b) = (parts[0].wind(query), parts[1].wind(query));
                Wind {
                    along_m_s: a.along_m_s + b.along_m_s,
                    cross_m_s: a.cross_m_s + b.cross_m_s,
                    d_along_d_alt_per_s: a.d_along_d_alt_per_s + b.d_along_d_alt_per_s,
                    d_cross_d_alt_per_s: a.d_cross_d_alt_per_s + b.d_cross_d_alt_per_s,
                }
            }
        }
    }
}

fn finite(field: &str, value: f64) -> Result<(), WindError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(WindError::OutOfRange { field: field.into(), expected: "a finite number", value })
    }
}

fn positive(field: &str, value: f64, zero_allowed: bool) -> Result<(), WindError> {
    let ok = value.is_finite() && (value > 0.0 || (zero_allowed && value == 0.0));
    if ok {
        Ok(())
    } else {
        let expected = if zero_allowed {
            "a finite, non-negative number"
        } else {
            "a finite, positive number"
        };
        Err(WindError::OutOfRange { field: field.into(), expected, value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use num_dual::{Dual64, first_derivative};
    use std::f64::consts::{FRAC_PI_2, PI, TAU};

    fn deg(d: f64) -> f64 {
        d.to_radians()
    }

    #[test]
    fn north_and_east_come_back_from_a_wind_resolved_on_any_course() {
        let (north, east): (f64, f64) = (-7.5, 12.25);
        for course_deg in [0.0, 37.0, 120.0, 215.0, 359.0] {
            let c: f64 = deg(course_deg);
            let wind = Wind::from_north_east(north, east, 0.0, 0.0, c);
            let [n, e] = wind.north_east(c);
            assert!((n - north).abs() < 1e-12 && (e - east).abs() < 1e-12, "{course_deg}: {n} {e}");
        }
    }

    #[test]
    fn a_wind_from_the_north_is_a_headwind_on_a_northbound_track() {
        let profile = WindProfile::new(&[ProfileRow {
            alt_m: 0.0,
            speed_m_s: 10.0,
            from_direction_rad: 0.0,
        }])
        .expect("valid");
        let north = profile.wind(&WindQuery::at_altitude(500.0, 0.0));
        assert_relative_eq!(north.along_m_s, -10.0, epsilon = 1e-12);
        assert_relative_eq!(north.cross_m_s, 0.0, epsilon = 1e-12);
        // Flying east, a wind from the north pushes to the right (south).
        let east = profile.wind(&WindQuery::at_altitude(500.0, FRAC_PI_2));
        assert_relative_eq!(east.along_m_s, 0.0, epsilon = 1e-12);
        assert_relative_eq!(east.cross_m_s, 10.0, epsilon = 1e-12);
        // Flying south, it is a tailwind.
        let south = profile.wind(&WindQuery::at_altitude(500.0, PI));
        assert_relative_eq!(south.along_m_s, 10.0, epsilon = 1e-12);
    }

    #[test]
    fn profile_interpolates_linearly_and_holds_outside() {
        let rows = [
            ProfileRow { alt_m: 1000.0, speed_m_s: 10.0, from_direction_rad: deg(270.0) },
            ProfileRow { alt_m: 3000.0, speed_m_s: 30.0, from_direction_rad: deg(270.0) },
        ];
        let profile = WindProfile::new(&rows).expect("valid");
        // A west wind on an eastbound track is a tailwind.
        let at = |h: f64| profile.wind(&WindQuery::at_altitude(h, FRAC_PI_2));
        assert_relative_eq!(at(2000.0).along_m_s, 20.0, epsilon = 1e-12);
        assert_relative_eq!(at(2000.0).d_along_d_alt_per_s, 0.01, epsilon = 1e-15);
        assert_relative_eq!(at(500.0).along_m_s, 10.0, epsilon = 1e-12);
        assert_eq!(at(500.0).d_along_d_alt_per_s, 0.0);
        assert_relative_eq!(at(5000.0).along_m_s, 30.0, epsilon = 1e-12);
    }

    #[test]
    fn veering_through_north_takes_the_short_way() {
        let rows = [
            ProfileRow { alt_m: 0.0, speed_m_s: 10.0, from_direction_rad: deg(350.0) },
            ProfileRow { alt_m: 1000.0, speed_m_s: 10.0, from_direction_rad: deg(10.0) },
        ];
        let profile = WindProfile::new(&rows).expect("valid");
        let mid = profile.wind(&WindQuery::at_altitude(500.0, 0.0));
        // Halfway the components average to a wind from due north of 10 cos(10 deg).
        assert_relative_eq!(mid.along_m_s, -10.0 * deg(10.0).cos(), epsilon = 1e-12);
        assert_relative_eq!(mid.cross_m_s, 0.0, epsilon = 1e-12);
    }

    #[test]
    fn profile_rejects_bad_rows() {
        let row = |alt_m, speed_m_s| ProfileRow { alt_m, speed_m_s, from_direction_rad: 0.0 };
        assert_eq!(WindProfile::new(&[]), Err(WindError::EmptyProfile));
        assert!(matches!(
            WindProfile::new(&[row(100.0, 1.0), row(100.0, 2.0)]),
            Err(WindError::NotIncreasing { row: 1, .. })
        ));
        assert!(matches!(WindProfile::new(&[row(100.0, -1.0)]), Err(WindError::OutOfRange { .. })));
        assert!(matches!(
            WindProfile::new(&[row(f64::NAN, 1.0)]),
            Err(WindError::OutOfRange { .. })
        ));
    }

    /// A 1/7 power law of 12 m/s at 10 m above a ground at 600 m, constant above 3000 m,
    /// from 300 degrees.
    fn power_law_wind() -> BoundaryLayerWind {
        let law = BoundaryLayerLaw::PowerLaw { exponent: 1.0 / 7.0 };
        BoundaryLayerWind::new(law, 12.0, 10.0, 600.0, 3000.0, deg(300.0)).expect("valid")
    }

    #[test]
    fn gradients_match_dual_number_derivatives() {
        let power = power_law_wind();
        let log = BoundaryLayerWind::new(
            BoundaryLayerLaw::Logarithmic { roughness_m: 0.1 },
            12.0,
            10.0,
            600.0,
            3000.0,
            deg(300.0),
        )
        .expect("valid");
        let rows = [
            ProfileRow { alt_m: 0.0, speed_m_s: 5.0, from_direction_rad: deg(250.0) },
            ProfileRow { alt_m: 2000.0, speed_m_s: 25.0, from_direction_rad: deg(290.0) },
        ];
        let models = [
            WindModel::BoundaryLayer(power),
            WindModel::BoundaryLayer(log),
            WindModel::Profile(WindProfile::new(&rows).expect("valid")),
        ];
        let course = deg(40.0);
        for model in &models {
            for alt in [700.0, 1500.0, 2900.0] {
                let analytic = model.wind(&WindQuery::at_altitude(alt, course));
                let (_, d_along) = first_derivative(
                    |h: Dual64| model.wind(&WindQuery::at_altitude(h, course)).along_m_s,
                    alt,
                );
                let (_, d_cross) = first_derivative(
                    |h: Dual64| model.wind(&WindQuery::at_altitude(h, course)).cross_m_s,
                    alt,
                );
                assert_relative_eq!(analytic.d_along_d_alt_per_s, d_along, max_relative = 1e-12);
                assert_relative_eq!(analytic.d_cross_d_alt_per_s, d_cross, max_relative = 1e-12);
                // And against a central difference. Its truncation error is h^2 f'''/(6 f'):
                // for z^(1/7) at z = 100 m and h = 0.1 m that is about 3e-7 relative.
                let step = 0.1;
                let up = model.wind(&WindQuery::at_altitude(alt + step, course)).along_m_s;
                let down = model.wind(&WindQuery::at_altitude(alt - step, course)).along_m_s;
                assert_relative_eq!(
                    (up - down) / (2.0 * step),
                    analytic.d_along_d_alt_per_s,
                    max_relative = 1e-6
                );
            }
        }
    }

    #[test]
    fn power_law_gives_the_reference_speed_at_the_reference_height() {
        let wind = BoundaryLayerWind::new(
            BoundaryLayerLaw::PowerLaw { exponent: 0.143 },
            8.0,
            10.0,
            600.0,
            5000.0,
            0.0,
        )
        .expect("valid");
        let w = wind.wind(&WindQuery::at_altitude(610.0, 0.0));
        assert_relative_eq!(w.along_m_s, -8.0, epsilon = 1e-12);
        let above = wind.wind(&WindQuery::at_altitude(6000.0, 0.0));
        assert_eq!(above.d_along_d_alt_per_s, 0.0);
        assert_relative_eq!(
            above.along_m_s,
            -8.0 * (4400.0_f64 / 10.0).powf(0.143),
            max_relative = 1e-12
        );
        assert_eq!(wind.wind(&WindQuery::at_altitude(500.0, 0.0)).along_m_s, 0.0);
    }

    #[test]
    fn a_scaled_field_scales_every_component_and_gradient() {
        let rows = [
            ProfileRow { alt_m: 0.0, speed_m_s: 5.0, from_direction_rad: deg(250.0) },
            ProfileRow { alt_m: 2000.0, speed_m_s: 25.0, from_direction_rad: deg(290.0) },
        ];
        let power = power_law_wind();
        let models = [
            WindModel::Profile(WindProfile::new(&rows).expect("valid")),
            WindModel::BoundaryLayer(power),
        ];
        for model in &models {
            for factor in [1.3, -0.4] {
                let scaled = model.scaled(factor);
                for alt in [700.0, 1500.0, 2900.0] {
                    let q = WindQuery::at_altitude(alt, deg(40.0));
                    let (w, s) = (model.wind(&q), scaled.wind(&q));
                    // One product more or less than the unscaled evaluation: a few ulps of
                    // the components (up to 25 m/s, an ulp 4e-15), also where they cancel.
                    let close = |a: f64, b: f64| (a * factor - b).abs() <= 1e-13 * a.abs().max(1.0);
                    assert!(close(w.along_m_s, s.along_m_s), "{factor} {alt}");
                    assert!(close(w.cross_m_s, s.cross_m_s), "{factor} {alt}");
                    assert!(close(w.d_along_d_alt_per_s, s.d_along_d_alt_per_s), "{factor}");
                    assert!(close(w.d_cross_d_alt_per_s, s.d_cross_d_alt_per_s), "{factor}");
                }
            }
        }
        assert_eq!(WindModel::default().scaled(2.0), WindModel::default());
        assert_eq!(models[0].scaled(0.0), WindModel::default());
    }

    /// A field multilinear in (distance, altitude, time), which trilinear interpolation
    /// reproduces exactly between the nodes: north `1 + 2e-4 x - 3e-3 h + 1e-3 t + 1e-10 x h
    /// t`, east `-4 + 1e-4 x + 2e-3 h - 2e-3 t`, on uneven axes.
    fn multilinear() -> (AlongTrackWind, impl Fn(f64, f64, f64) -> [f64; 4]) {
        let xs = vec![0.0, 5_000.0, 12_000.0, 30_000.0];
        let hs = vec![100.0, 900.0, 3_000.0];
        let ts = vec![0.0, 3_600.0];
        let exact = |x: f64, h: f64, t: f64| {
            let north = 1.0 + 2e-4 * x - 3e-3 * h + 1e-3 * t + 1e-10 * x * h * t;
            let east = -4.0 + 1e-4 * x + 2e-3 * h - 2e-3 * t;
            [north, east, -3e-3 + 1e-10 * x * t, 2e-3]
        };
        let (mut north, mut east) = (Vec::new(), Vec::new());
        for &t in &ts {
            for &x in &xs {
                for &h in &hs {
                    let [n, e, _, _] = exact(x, h, t);
                    north.push(n);
                    east.push(e);
                }
            }
        }
        (AlongTrackWind::new(xs, hs, ts, north, east).expect("valid"), exact)
    }

    #[test]
    fn an_along_track_field_interpolates_trilinearly_with_the_interpolants_gradient() {
        let (field, exact) = multilinear();
        let course = deg(30.0);
        for (x, h, t) in
            [(2_500.0, 500.0, 100.0), (20_000.0, 2_000.0, 3_000.0), (5_000.0, 900.0, 0.0)]
        {
            let wind = field.wind(&WindQuery {
                alt_m: h,
                along_track_m: x,
                time_s: t,
                course_rad: course,
            });
            let [n, e, dn, de] = exact(x, h, t);
            let expected = Wind::from_north_east(n, e, dn, de, course);
            assert_relative_eq!(wind.along_m_s, expected.along_m_s, max_relative = 1e-12);
            assert_relative_eq!(wind.cross_m_s, expected.cross_m_s, max_relative = 1e-12);
            assert_relative_eq!(
                wind.d_along_d_alt_per_s,
                expected.d_along_d_alt_per_s,
                max_relative = 1e-12
            );
            assert_relative_eq!(
                wind.d_cross_d_alt_per_s,
                expected.d_cross_d_alt_per_s,
                max_relative = 1e-12
            );
            // The gradient is the dual-number derivative of the interpolant (off the nodes).
            if h != 900.0 {
                let (_, d_along) = first_derivative(
                    |h: Dual64| {
                        field
                            .wind(&WindQuery {
                                alt_m: h,
                                along_track_m: Dual64::from(x),
                                time_s: Dual64::from(t),
                                course_rad: course,
                            })
                            .along_m_s
                    },
                    h,
                );
                assert_relative_eq!(wind.d_along_d_alt_per_s, d_along, max_relative = 1e-12);
            }
        }
    }

    #[test]
    fn an_along_track_field_holds_its_end_values_and_reads_a_flights_start_later() {
        let (field, exact) = multilinear();
        let query = |x: f64, h: f64, t: f64| WindQuery {
            alt_m: h,
            along_track_m: x,
            time_s: t,
            course_rad: 0.0,
        };
        // Above the top altitude and beyond the last distance and time: the end nodes'
        // wind, no vertical gradient. On a northbound track along is north, cross east.
        let wind = field.wind(&query(50_000.0, 9_000.0, 7_200.0));
        let [n, e, _, _] = exact(30_000.0, 3_000.0, 3_600.0);
        assert_relative_eq!(wind.along_m_s, n, max_relative = 1e-12);
        assert_relative_eq!(wind.cross_m_s, e, max_relative = 1e-12);
        assert_eq!((wind.d_along_d_alt_per_s, wind.d_cross_d_alt_per_s), (0.0, 0.0));
        let below = field.wind(&query(1_000.0, -200.0, 10.0));
        assert_relative_eq!(below.along_m_s, exact(1_000.0, 100.0, 10.0)[0], max_relative = 1e-12);
        // A flight that starts 1000 s later meets at its time 500 s the field's 1500 s.
        let later = WindModel::AlongTrack(field.clone()).starting_at(1_000.0);
        let moved = later.wind(&query(8_000.0, 1_500.0, 500.0));
        let direct = field.wind(&query(8_000.0, 1_500.0, 1_500.0));
        assert_eq!(moved, direct);
        assert!(later.varies_in_time());
        // Scaling scales every component and gradient.
        let double =
            WindModel::AlongTrack(field.clone()).scaled(2.0).wind(&query(8_000.0, 1_500.0, 20.0));
        let single = field.wind(&query(8_000.0, 1_500.0, 20.0));
        assert_relative_eq!(double.along_m_s, 2.0 * single.along_m_s, max_relative = 1e-12);
        assert_relative_eq!(
            double.d_cross_d_alt_per_s,
            2.0 * single.d_cross_d_alt_per_s,
            max_relative = 1e-12
        );
    }

    #[test]
    fn a_sum_of_fields_is_the_field_of_the_summed_components() {
        // Two profiles on the same altitudes sum to the profile of the summed north and
        // east components (interpolation is linear), whose gradient is the sum's too.
        let west =
            |alt_m, speed_m_s| ProfileRow { alt_m, speed_m_s, from_direction_rad: deg(270.0) };
        let north = |alt_m, speed_m_s| ProfileRow { alt_m, speed_m_s, from_direction_rad: 0.0 };
        let a = WindProfile::new(&[west(1000.0, 10.0), west(3000.0, 30.0)]).expect("valid");
        let b = WindProfile::new(&[north(1000.0, 4.0), north(3000.0, 2.0)]).expect("valid");
        // From 270 deg at 10 and from 0 deg at 4: east 10, north -4 (towards the south).
        let hypot = |e: f64, n: f64| (e.hypot(n), (-e).atan2(-n).rem_euclid(TAU));
        let (low, low_from) = hypot(10.0, -4.0);
        let (high, high_from) = hypot(30.0, -2.0);
        let expected = WindProfile::new(&[
            ProfileRow { alt_m: 1000.0, speed_m_s: low, from_direction_rad: low_from },
            ProfileRow { alt_m: 3000.0, speed_m_s: high, from_direction_rad: high_from },
        ])
        .expect("valid");
        let sum = WindModel::sum(WindModel::Profile(a.clone()), WindModel::Profile(b.clone()));
        for (h, course) in [(500.0, 0.3), (1500.0, 1.2), (2500.0, -2.0), (4000.0, 3.0)] {
            let (got, want) = (
                sum.wind(&WindQuery::at_altitude(h, course)),
                expected.wind(&WindQuery::at_altitude(h, course)),
            );
            assert_relative_eq!(got.along_m_s, want.along_m_s, epsilon = 1e-12);
            assert_relative_eq!(got.cross_m_s, want.cross_m_s, epsilon = 1e-12);
            assert_relative_eq!(got.d_along_d_alt_per_s, want.d_along_d_alt_per_s, epsilon = 1e-15);
            assert_relative_eq!(got.d_cross_d_alt_per_s, want.d_cross_d_alt_per_s, epsilon = 1e-15);
        }
        // Scaling scales both parts; a calm part is left out.
        let q = WindQuery::at_altitude(2000.0, 0.7);
        assert_relative_eq!(
            sum.scaled(-1.5).wind(&q).along_m_s,
            -1.5 * sum.wind(&q).along_m_s,
            epsilon = 1e-12
        );
        assert_eq!(
            WindModel::sum(WindModel::default(), WindModel::Profile(a.clone())),
            WindModel::Profile(a.clone())
        );
        assert_eq!(
            WindModel::sum(WindModel::Profile(b.clone()), WindModel::default()),
            WindModel::Profile(b)
        );
        // A flight's start moves the time of every part; the sum varies in time if a part does.
        let (field, _) = multilinear();
        let timed =
            WindModel::sum(WindModel::Profile(a.clone()), WindModel::AlongTrack(field.clone()));
        assert!(timed.varies_in_time() && !sum.varies_in_time());
        let query = |t: f64| WindQuery {
            alt_m: 1_500.0,
            along_track_m: 8_000.0,
            time_s: t,
            course_rad: 0.4,
        };
        let later = timed.starting_at(1_000.0).wind(&query(500.0));
        let parts = (a.wind(&query(0.0)), field.wind(&query(1_500.0)));
        assert_relative_eq!(
            later.along_m_s,
            parts.0.along_m_s + parts.1.along_m_s,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            later.cross_m_s,
            parts.0.cross_m_s + parts.1.cross_m_s,
            epsilon = 1e-12
        );
    }

    #[test]
    fn an_along_track_field_rejects_bad_axes_and_values() {
        let ok = || (vec![0.0, 1.0], vec![0.0, 10.0], vec![0.0], vec![0.0; 4], vec![0.0; 4]);
        let (x, h, t, n, e) = ok();
        assert!(AlongTrackWind::new(x, h, t, n, e).is_ok());
        let (_, h, t, n, e) = ok();
        assert!(AlongTrackWind::new(vec![1.0, 1.0], h, t, n, e).is_err());
        let (x, h, t, _, e) = ok();
        assert!(AlongTrackWind::new(x, h, t, vec![0.0; 3], e).is_err());
        let (x, h, t, n, _) = ok();
        assert!(AlongTrackWind::new(x, h, t, n, vec![0.0, 0.0, f64::NAN, 0.0]).is_err());
        let (x, h, _, n, e) = ok();
        assert!(AlongTrackWind::new(x, h, Vec::new(), n, e).is_err());
    }

    #[test]
    fn calm_is_calm() {
        let w = WindModel::default().wind(&WindQuery::at_altitude(1234.0, 1.0));
        assert_eq!(w, Wind::calm());
    }
}
