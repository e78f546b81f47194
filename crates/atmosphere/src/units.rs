//! Unit conversions to SI, as named constants: multiply to get SI, divide to get the unit back.
//!
//! These are the only conversion factors in the workspace; parsers and reports use them at the
//! edges and everything inside is SI.

/// One foot in metres (exact, international foot).
pub const FT_M: f64 = 0.3048;
/// One knot in metres per second (exact: 1852 m per hour).
pub const KT_M_S: f64 = 1852.0 / 3600.0;
/// One nautical mile in metres (exact).
pub const NM_M: f64 = 1852.0;
/// One flight level (100 ft of pressure altitude) in metres.
pub const FL_M: f64 = 100.0 * FT_M;
/// One foot per minute in metres per second.
pub const FPM_M_S: f64 = FT_M / 60.0;
/// One tonne in kilograms.
pub const TONNE_KG: f64 = 1000.0;
/// One kilogram per minute in kilograms per second.
pub const KG_MIN_KG_S: f64 = 1.0 / 60.0;
/// One kilonewton in newtons.
pub const KN_N: f64 = 1000.0;
/// One foot per second squared in metres per second squared.
pub const FT_S2_M_S2: f64 = FT_M;
/// One degree in radians.
pub const DEG_RAD: f64 = std::f64::consts::PI / 180.0;

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn knot_matches_the_rounded_value_used_by_some_bada_tools() {
        // Domain notes: some tools use 0.514444 m/s; the exact value differs by ~9e-7 relative.
        assert_relative_eq!(KT_M_S, 0.514444, max_relative = 2e-6);
    }

    #[test]
    fn derived_units_are_consistent() {
        assert_relative_eq!(FL_M, 30.48, max_relative = 1e-15);
        assert_relative_eq!(FPM_M_S * 60.0, FT_M, max_relative = 1e-15);
        assert_relative_eq!(NM_M / KT_M_S, 3600.0, max_relative = 1e-15);
    }
}
