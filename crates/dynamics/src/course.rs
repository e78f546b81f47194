//! The track course the vertical-plane model resolves the wind on: one course everywhere, or
//! a route's legs as a function of the along-track distance.
//!
//! **A route's course steps at the fixes.** It is piecewise constant in `x`: each leg holds
//! its course from its start to the next leg's start, a turn is an instant change of course
//! at the fix (as the procedure's route takes its turns as corners), and the airspeed is
//! continuous through it while the ground speed steps. The course is chosen on the real part
//! of `x` ([`Scalar::value`](ilc_atmosphere::Scalar::value)), so the exact Jacobians of
//! [`crate::linearize`] are those of the leg the point lies on: at a fix, where `x` equals
//! the next leg's start, the one-sided Jacobian from beyond the fix. Away from the fixes the
//! course does not depend on `x`, and the Jacobians are exact. A smooth course through the
//! turns would need the turn geometry (radius, anticipation) that the route does not model.

use thiserror::Error;

/// One leg of a route: the course from its start to the next leg's start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RouteLeg {
    /// Along-track distance where the leg starts, m.
    pub start_m: f64,
    /// True course on the leg, rad clockwise from true north.
    pub course_rad: f64,
}

/// The legs of a route, in flying order with strictly increasing starts (checked by
/// [`Course::route`]).
#[derive(Clone, Debug, PartialEq)]
pub struct RouteCourse {
    legs: Vec<RouteLeg>,
}

impl RouteCourse {
    /// The legs, in flying order.
    pub fn legs(&self) -> &[RouteLeg] {
        &self.legs
    }
}

/// The track course of the vertical-plane model as a function of the along-track distance.
#[derive(Clone, Debug, PartialEq)]
pub enum Course {
    /// One course everywhere, rad clockwise from true north (a single-course study).
    Fixed(f64),
    /// A route: the course of the leg that holds `x`, stepping at the fixes.
    Route(RouteCourse),
}

impl Default for Course {
    /// Due north, the course of Eq. (23) as the paper writes it (`chi = 0`).
    fn default() -> Self {
        Self::Fixed(0.0)
    }
}

/// A route's legs that do not make a route.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum CourseError {
    /// A route needs at least one leg.
    #[error("a route needs at least one leg")]
    NoLegs,
    /// A leg's start or course is not finite.
    #[error("leg {leg}: the {field} {value} is not finite")]
    NotFinite {
        /// The leg's index (0-based).
        leg: usize,
        /// `start_m` or `course_rad`.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A leg does not start beyond the previous one.
    #[error(
        "leg {leg}: it starts at {start_m} m, not beyond the previous leg's start {previous_m} m"
    )]
    NotIncreasing {
        /// The leg's index (0-based).
        leg: usize,
        /// Its start, m.
        start_m: f64,
        /// The previous leg's start, m.
        previous_m: f64,
    },
}

impl Course {
    /// The route of `legs`, in flying order. Before the first leg's start the first leg's
    /// course holds (the route extended backwards); from the last leg's start on, the last
    /// leg's.
    pub fn route(legs: &[RouteLeg]) -> Result<Self, CourseError> {
        if legs.is_empty() {
            return Err(CourseError::NoLegs);
        }
        for (leg, l) in legs.iter().enumerate() {
            for (field, value) in [("start_m", l.start_m), ("course_rad", l.course_rad)] {
                if !value.is_finite() {
                    return Err(CourseError::NotFinite { leg, field, value });
                }
            }
            if leg > 0 && !(l.start_m > legs[leg - 1].start_m) {
                let previous_m = legs[leg - 1].start_m;
                return Err(CourseError::NotIncreasing { leg, start_m: l.start_m, previous_m });
            }
        }
        Ok(Self::Route(RouteCourse { legs: legs.to_vec() }))
    }

    /// The course at along-track distance `along_track_m`, rad clockwise from true north: on
    /// a route, that of the last leg starting at or before it (so at a fix, the next leg's).
    pub fn at(&self, along_track_m: f64) -> f64 {
        match self {
            Self::Fixed(course_rad) => *course_rad,
            Self::Route(route) => {
                let after = route.legs.partition_point(|l| l.start_m <= along_track_m);
                route.legs[after.saturating_sub(1)].course_rad
            }
        }
    }

    /// Every course turned by `angle_rad` (positive clockwise). Turning the course back by
    /// `a` resolves the wind as veering the wind by `a` would.
    pub fn turned(&self, angle_rad: f64) -> Self {
        match self {
            Self::Fixed(course_rad) => Self::Fixed(course_rad + angle_rad),
            Self::Route(route) => Self::Route(RouteCourse {
                legs: route
                    .legs
                    .iter()
                    .map(|l| RouteLeg { course_rad: l.course_rad + angle_rad, ..*l })
                    .collect(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn legs() -> Vec<RouteLeg> {
        vec![
            RouteLeg { start_m: 0.0, course_rad: 2.5 },
            RouteLeg { start_m: 5000.0, course_rad: 1.9 },
            RouteLeg { start_m: 20_000.0, course_rad: 0.2 },
        ]
    }

    #[test]
    fn a_route_steps_at_each_leg_start() {
        let course = Course::route(&legs()).expect("valid legs");
        for (x, want) in [
            (-100.0, 2.5),
            (0.0, 2.5),
            (4999.999, 2.5),
            (5000.0, 1.9),
            (19_999.0, 1.9),
            (20_000.0, 0.2),
            (1e6, 0.2),
        ] {
            assert_eq!(course.at(x), want, "at x = {x}");
        }
        assert_eq!(Course::Fixed(0.7).at(-3.0), 0.7);
        assert_eq!(Course::default().at(1e5), 0.0);
    }

    #[test]
    fn turning_turns_every_leg() {
        let turned = Course::route(&legs()).expect("valid").turned(-0.1);
        assert_eq!(turned.at(100.0), 2.5 - 0.1);
        assert_eq!(turned.at(30_000.0), 0.2 - 0.1);
        assert_eq!(Course::Fixed(1.0).turned(0.25), Course::Fixed(1.25));
    }

    #[test]
    fn bad_legs_are_named() {
        assert_eq!(Course::route(&[]), Err(CourseError::NoLegs));
        let mut back = legs();
        back[2].start_m = 5000.0;
        assert_eq!(
            Course::route(&back),
            Err(CourseError::NotIncreasing { leg: 2, start_m: 5000.0, previous_m: 5000.0 })
        );
        let mut nan = legs();
        nan[1].course_rad = f64::NAN;
        let err = Course::route(&nan).expect_err("NaN course");
        assert_eq!(err.to_string(), "leg 1: the course_rad NaN is not finite");
    }
}
