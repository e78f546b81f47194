//! The hard limits of the simulated aircraft: where it has truly left its flight envelope
//! (stall, dive speed, altitude, path angle) and the flight stops, as opposed to the soft
//! limits of Eq. (22), whose exceedances are only reported.
//!
//! The soft limits are operating limits with margins built in (`C_v V_stall` with
//! `C_v = 1.3`, `V_MO`, `M_MO`, `h_max,act`, the path-angle band of the learner's envelope):
//! a gust may push a good flight over them for a few samples, and that is an event, not a
//! failure. The hard limits sit beyond those margins, where the aircraft model of Eq. (23)
//! stops describing a transport aircraft in controlled flight: below the stall speed the
//! wing no longer gives the commanded lift, beyond the design dive speed the structure is
//! not certified, below the floor there is ground, and a path angle beyond the hard bound is
//! an upset. A state beyond any of them ends the flight ([`crate::StopReason::LeftEnvelope`]).

use crate::SimError;
use ilc_atmosphere::speed;
use ilc_atmosphere::units::{DEG_RAD, FT_M, KT_M_S};
use ilc_bada::{Aircraft, Configuration};
use ilc_dynamics::vertical::{GAMMA, H, M, NX, V};

/// Default factor on the stall speed below which the flight stops: 1, the stall speed
/// itself (the soft limit is `C_v_min = 1.3` times it).
pub const DEFAULT_STALL_SPEED_FACTOR: f64 = 1.0;

/// Default margin of the hard CAS limit over `V_MO`, m/s (35 kt).
///
/// An approximation of the design dive speed `V_D`: CS 25.335(b) requires a margin between
/// the design cruise speed `V_C` (which bounds `V_MO`) and `V_D` large enough for an upset
/// and for atmospheric variations; BADA 3 gives no `V_D`. For the A320 the published values
/// are `V_MO = 350 kt` and `V_D = 381 kt` (a 31 kt margin; Airbus flight crew bulletin, as
/// quoted by theflyingengineer.com), so 35 kt sits a few knots beyond the A320's `V_D`.
pub const DEFAULT_DIVE_CAS_MARGIN_M_S: f64 = 35.0 * KT_M_S;

/// Default margin of the hard Mach limit over `M_MO` (0.07).
///
/// An approximation of the design dive Mach number `M_D`: CS 25.335(b)(2) asks for
/// `M_D - M_C >= 0.07` where `M_C` is limited by compressibility, unless a rational analysis
/// justifies less, and never less than 0.05. The A320's published `M_D = 0.89` is exactly
/// `M_MO + 0.07` (`M_MO = 0.82`).
pub const DEFAULT_DIVE_MACH_MARGIN: f64 = 0.07;

/// Default altitude floor, m of pressure altitude: 0, ISA mean sea level.
///
/// The model has no terrain; a pressure altitude below 0 m is below sea level on a standard
/// day and far below any departure of interest (Madrid-Barajas lies at about 600 m), so an
/// aircraft there has hit the ground. The atmosphere of `ilc-atmosphere` is valid down to
/// -1000 m, which the floor keeps the flight well above.
pub const DEFAULT_ALTITUDE_FLOOR_M: f64 = 0.0;

/// Default margin of the altitude ceiling over the maximum operating altitude `h_MO` of the
/// OPF envelope, m: 0.
///
/// `h_MO` is a certified limit of the type with no published design margin above it (unlike
/// `V_MO` and `V_D`); above it the cabin pressurisation and the structure are not certified.
/// The soft limit `h <= h_max,act(m)` lies at or below `h_MO` and is only reported.
pub const DEFAULT_ALTITUDE_CEILING_MARGIN_M: f64 = 0.0;

/// Default bound on the magnitude of the flight-path angle, rad (30 degrees).
///
/// Normal-law pitch-attitude protection of the A320 family keeps the pitch attitude within
/// +30 and -15 degrees, its flight controls switch to the abnormal-attitude law below 30
/// degrees nose down (A320 FCOM flight-control descriptions, as quoted by training sites),
/// and the FAA's Airplane Upset Recovery Training Aid calls a pitch attitude beyond +25 or
/// -10 degrees an upset. With the angle of attack positive, a path angle beyond 30 degrees
/// either way is an attitude no transport climb reaches in controlled flight. It is the
/// hard limit that trips first in a steep dive or a zoom climb, before the speed limits;
/// the speed and altitude limits alone would also end every divergent flight tried in the
/// tests before anything turned non-finite, so it is not needed for that.
pub const DEFAULT_PATH_ANGLE_MAX_RAD: f64 = 30.0 * DEG_RAD;

/// The name of the stall limit: CAS below the stall factor times `V_stall` (clean, at the
/// current mass).
pub const STALL: &str = "CAS >= V_stall";
/// The name of the dive-speed limit on CAS: above `V_MO` plus the margin (`V_D`).
pub const DIVE_CAS: &str = "CAS <= V_D";
/// The name of the dive-speed limit on Mach: above `M_MO` plus the margin (`M_D`).
pub const DIVE_MACH: &str = "Mach <= M_D";
/// The name of the altitude floor.
pub const ALTITUDE_FLOOR: &str = "h >= h_floor";
/// The name of the altitude ceiling: above `h_MO` plus the margin.
pub const ALTITUDE_CEILING: &str = "h <= h_ceiling";
/// The name of the path-angle bound (either sign).
pub const PATH_ANGLE: &str = "|gamma| <= gamma_hard";

/// Where the simulated aircraft has left its flight envelope and the flight stops, SI.
///
/// Every limit is checked on the true state `x(0)` and on every new state `x(k+1)` after a
/// step, at the flight's temperature deviation, in this order: stall, dive CAS, dive Mach,
/// altitude floor, altitude ceiling, path angle; the first one crossed is the stop's reason.
/// A state on a bound is inside. `None` switches a limit off; [`HardLimits::none`] switches
/// all off (only non-finite or non-positive speeds and masses stop the flight then).
///
/// [`HardLimits::default`] is every limit at the `DEFAULT_*` constants of this module.
#[derive(Clone, Debug, PartialEq)]
pub struct HardLimits {
    /// Stop below this factor times the stall speed of the true aircraft, CAS: `V_stall =
    /// V_stall,ref sqrt(m / m_ref)` of the clean configuration at the current mass
    /// ([`Aircraft::stall_speed_cas`]). Finite, `> 0`. Default 1
    /// ([`DEFAULT_STALL_SPEED_FACTOR`]).
    pub stall_speed_factor: Option<f64>,
    /// Stop above `V_MO + margin` CAS; the margin in m/s, finite, `>= 0`. Default 35 kt
    /// ([`DEFAULT_DIVE_CAS_MARGIN_M_S`]).
    pub dive_cas_margin_m_s: Option<f64>,
    /// Stop above `M_MO + margin`; finite, `>= 0`. Default 0.07
    /// ([`DEFAULT_DIVE_MACH_MARGIN`]).
    pub dive_mach_margin: Option<f64>,
    /// Stop below this pressure altitude, m; finite. Default 0 m
    /// ([`DEFAULT_ALTITUDE_FLOOR_M`]).
    pub altitude_floor_m: Option<f64>,
    /// Stop above `h_MO + margin` (the OPF's maximum operating altitude), the margin in m,
    /// finite, `>= 0`. Default 0 m ([`DEFAULT_ALTITUDE_CEILING_MARGIN_M`]).
    pub altitude_ceiling_margin_m: Option<f64>,
    /// Stop when `|gamma|` exceeds this, rad; finite, in `(0, pi/2]`. Default 30 degrees
    /// ([`DEFAULT_PATH_ANGLE_MAX_RAD`]).
    pub path_angle_max_rad: Option<f64>,
}

impl Default for HardLimits {
    fn default() -> Self {
        Self {
            stall_speed_factor: Some(DEFAULT_STALL_SPEED_FACTOR),
            dive_cas_margin_m_s: Some(DEFAULT_DIVE_CAS_MARGIN_M_S),
            dive_mach_margin: Some(DEFAULT_DIVE_MACH_MARGIN),
            altitude_floor_m: Some(DEFAULT_ALTITUDE_FLOOR_M),
            altitude_ceiling_margin_m: Some(DEFAULT_ALTITUDE_CEILING_MARGIN_M),
            path_angle_max_rad: Some(DEFAULT_PATH_ANGLE_MAX_RAD),
        }
    }
}

impl HardLimits {
    /// No hard limit: the flight goes on wherever the inputs take it, until a state is not
    /// finite (or its speed or mass not positive).
    pub fn none() -> Self {
        Self {
            stall_speed_factor: None,
            dive_cas_margin_m_s: None,
            dive_mach_margin: None,
            altitude_floor_m: None,
            altitude_ceiling_margin_m: None,
            path_angle_max_rad: None,
        }
    }

    /// Checks every enabled limit's setting (see the fields).
    pub fn validate(&self) -> Result<(), SimError> {
        let invalid = |field: &str, expected: &'static str, value: f64| {
            Err(SimError::InvalidSetting { field: field.into(), expected, value })
        };
        // Each test is written so that NaN fails.
        if let Some(f) = self.stall_speed_factor
            && !(f.is_finite() && f > 0.0)
        {
            return invalid("hard_limits.stall_speed_factor", "a finite, positive number", f);
        }
        let margins = [
            ("hard_limits.dive_cas_margin_m_s", self.dive_cas_margin_m_s),
            ("hard_limits.dive_mach_margin", self.dive_mach_margin),
            ("hard_limits.altitude_ceiling_margin_m", self.altitude_ceiling_margin_m),
        ];
        for (field, margin) in margins {
            if let Some(value) = margin
                && !(value.is_finite() && value >= 0.0)
            {
                return invalid(field, "a finite, non-negative margin", value);
            }
        }
        if let Some(floor) = self.altitude_floor_m
            && !floor.is_finite()
        {
            return invalid("hard_limits.altitude_floor_m", "a finite altitude", floor);
        }
        if let Some(bound) = self.path_angle_max_rad
            && !(bound.is_finite() && bound > 0.0 && bound <= std::f64::consts::FRAC_PI_2)
        {
            return invalid("hard_limits.path_angle_max_rad", "an angle in (0, pi/2] rad", bound);
        }
        Ok(())
    }

    /// The first hard limit the finite state `x` (SI, layout of `ilc_dynamics::vertical`)
    /// has crossed, on `aircraft` at the temperature deviation `isa_dev_k`: the limit's name,
    /// the value (CAS m/s, Mach, h m or gamma rad) and the bound it crossed, same unit.
    pub(crate) fn crossed(
        &self,
        aircraft: &Aircraft,
        isa_dev_k: f64,
        x: &[f64; NX],
    ) -> Option<Crossing> {
        let envelope = &aircraft.opf.envelope;
        let (tas, h) = (x[V], x[H]);
        let cas = speed::tas_to_cas(tas, h, isa_dev_k);
        let below = |limit, value: f64, bound: f64| {
            (value < bound).then_some(Crossing { limit, value, bound })
        };
        let above = |limit, value: f64, bound: f64| {
            (value > bound).then_some(Crossing { limit, value, bound })
        };
        let stall = self.stall_speed_factor.and_then(|factor| {
            let v_stall = aircraft.stall_speed_cas(Configuration::Cruise, x[M]);
            below(STALL, cas, factor * v_stall)
        });
        let dive_cas = || {
            self.dive_cas_margin_m_s
                .and_then(|margin| above(DIVE_CAS, cas, envelope.v_mo * KT_M_S + margin))
        };
        let dive_mach = || {
            self.dive_mach_margin.and_then(|margin| {
                above(DIVE_MACH, speed::tas_to_mach(tas, h, isa_dev_k), envelope.m_mo + margin)
            })
        };
        let floor = || self.altitude_floor_m.and_then(|floor| below(ALTITUDE_FLOOR, h, floor));
        let ceiling = || {
            self.altitude_ceiling_margin_m
                .and_then(|margin| above(ALTITUDE_CEILING, h, envelope.h_mo * FT_M + margin))
        };
        let path_angle = || {
            self.path_angle_max_rad.and_then(|bound| {
                let gamma = x[GAMMA];
                (gamma.abs() > bound).then_some(Crossing {
                    limit: PATH_ANGLE,
                    value: gamma,
                    bound: bound.copysign(gamma),
                })
            })
        };
        stall
            .or_else(dive_cas)
            .or_else(dive_mach)
            .or_else(floor)
            .or_else(ceiling)
            .or_else(path_angle)
    }
}

/// A hard limit crossed by a state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Crossing {
    pub(crate) limit: &'static str,
    pub(crate) value: f64,
    pub(crate) bound: f64,
}

/// How a stop's message reads a hard limit: the quantity, its unit, the bound's name, and
/// whether the flight stops below the bound (`true`) or above it.
pub(crate) fn describe(limit: &str) -> Option<(&'static str, &'static str, &'static str, bool)> {
    Some(match limit {
        STALL => ("CAS", "m/s", "V_stall", true),
        DIVE_CAS => ("CAS", "m/s", "V_D", false),
        DIVE_MACH => ("Mach", "", "M_D", false),
        ALTITUDE_FLOOR => ("h", "m", "the floor", true),
        ALTITUDE_CEILING => ("h", "m", "the ceiling", false),
        PATH_ANGLE => ("gamma", "rad", "the bound", false),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(limits: HardLimits) -> String {
        match limits.validate() {
            Err(SimError::InvalidSetting { field, .. }) => field,
            other => panic!("expected an invalid setting, got {other:?}"),
        }
    }

    #[test]
    fn defaults_and_none_are_valid() {
        assert_eq!(HardLimits::default().validate(), Ok(()));
        assert_eq!(HardLimits::none().validate(), Ok(()));
        // 35 kt and 30 degrees, through the units module.
        assert!((DEFAULT_DIVE_CAS_MARGIN_M_S - 18.005_555_555).abs() < 1e-8);
        assert!((DEFAULT_PATH_ANGLE_MAX_RAD - std::f64::consts::FRAC_PI_6).abs() < 1e-15);
    }

    #[test]
    fn every_setting_is_checked() {
        type Spoil = fn(&mut HardLimits);
        let cases: [(Spoil, &str); 7] = [
            (|l| l.stall_speed_factor = Some(0.0), "hard_limits.stall_speed_factor"),
            (|l| l.dive_cas_margin_m_s = Some(-1.0), "hard_limits.dive_cas_margin_m_s"),
            (|l| l.dive_mach_margin = Some(f64::NAN), "hard_limits.dive_mach_margin"),
            (|l| l.altitude_floor_m = Some(f64::NEG_INFINITY), "hard_limits.altitude_floor_m"),
            (
                |l| l.altitude_ceiling_margin_m = Some(f64::INFINITY),
                "hard_limits.altitude_ceiling_margin_m",
            ),
            (|l| l.path_angle_max_rad = Some(2.0), "hard_limits.path_angle_max_rad"),
            (|l| l.path_angle_max_rad = Some(f64::NAN), "hard_limits.path_angle_max_rad"),
        ];
        for (spoil, name) in cases {
            let mut limits = HardLimits::default();
            spoil(&mut limits);
            assert_eq!(field_of(limits), name);
        }
    }

    #[test]
    fn every_limit_has_a_description() {
        for name in [STALL, DIVE_CAS, DIVE_MACH, ALTITUDE_FLOOR, ALTITUDE_CEILING, PATH_ANGLE] {
            assert!(describe(name).is_some(), "{name}");
        }
    }

    #[test]
    fn the_first_limit_in_order_is_reported_with_a_signed_path_angle_bound() {
        let aircraft = ilc_bada::bundled::open_a320().expect("bundled aircraft");
        let limits = HardLimits::default();
        // Too slow and too steep at once: the stall comes first in the order.
        let slow_steep = [40.0, -0.7, 0.0, 2000.0, 65_000.0];
        let crossing = limits.crossed(&aircraft, 0.0, &slow_steep).expect("outside");
        assert_eq!(crossing.limit, STALL);
        // A steep dive at a normal speed: the path angle, with the bound's sign.
        let steep = [150.0, -0.7, 0.0, 2000.0, 65_000.0];
        let crossing = limits.crossed(&aircraft, 0.0, &steep).expect("outside");
        assert_eq!((crossing.limit, crossing.value), (PATH_ANGLE, -0.7));
        assert_eq!(crossing.bound, -DEFAULT_PATH_ANGLE_MAX_RAD);
        // On the bound is inside.
        let on_bound = [150.0, DEFAULT_PATH_ANGLE_MAX_RAD, 0.0, 0.0, 65_000.0];
        assert_eq!(limits.crossed(&aircraft, 0.0, &on_bound), None);
        assert_eq!(HardLimits::none().crossed(&aircraft, 0.0, &slow_steep), None);
    }
}
