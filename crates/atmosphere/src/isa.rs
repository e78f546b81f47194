//! The International Standard Atmosphere with a temperature deviation, BADA 3 convention.
//!
//! Altitudes are geopotential pressure altitudes `Hp` in metres. With a temperature deviation
//! `dT` the temperature shifts by `dT` at every altitude while the pressure at a pressure
//! altitude is that of the standard day, so `dT` changes density and speed of sound only
//! (BADA 3 user manual, section 3.1). The tropopause stays at 11 000 m.

use crate::Scalar;

/// Standard gravitational acceleration, m/s^2.
pub const G0_M_S2: f64 = 9.80665;
/// Specific gas constant of dry air, J/(kg K).
pub const R_J_KG_K: f64 = 287.05287;
/// Ratio of specific heats of air.
pub const KAPPA: f64 = 1.4;
/// Temperature lapse rate below the tropopause, K/m.
pub const BETA_T_K_M: f64 = -0.0065;
/// Sea-level standard temperature, K.
pub const T0_K: f64 = 288.15;
/// Sea-level standard pressure, Pa.
pub const P0_PA: f64 = 101_325.0;
/// Sea-level standard density, kg/m^3 (`P0 / (R T0)`).
pub const RHO0_KG_M3: f64 = P0_PA / (R_J_KG_K * T0_K);
/// Sea-level standard speed of sound, m/s: `sqrt(kappa R T0)` to full precision (the BADA
/// manual prints 340.294).
pub const A0_M_S: f64 = 340.293_988_026_089;
/// Geopotential pressure altitude of the tropopause, m.
pub const H_TROP_M: f64 = 11_000.0;
/// Standard temperature of the tropopause and the lower stratosphere, K.
pub const T_TROP_K: f64 = T0_K + BETA_T_K_M * H_TROP_M;
/// Upper end of the altitudes this model covers, m (the isothermal layer ends at 20 km).
pub const H_MAX_MODEL_M: f64 = 20_000.0;

/// Exponent of the tropospheric pressure law, `-g0 / (beta R)`.
const PRESSURE_EXPONENT: f64 = -G0_M_S2 / (BETA_T_K_M * R_J_KG_K);

/// Standard pressure at the tropopause, Pa (about 22 632 Pa).
pub fn tropopause_pressure_pa() -> f64 {
    P0_PA * (T_TROP_K / T0_K).powf(PRESSURE_EXPONENT)
}

/// Temperature at pressure altitude `alt_m` with deviation `isa_dev_k`, K.
pub fn temperature<S: Scalar>(alt_m: S, isa_dev_k: S) -> S {
    if alt_m.value() < H_TROP_M {
        alt_m * BETA_T_K_M + T0_K + isa_dev_k
    } else {
        isa_dev_k + T_TROP_K
    }
}

/// Pressure at pressure altitude `alt_m`, Pa. Independent of the temperature deviation.
pub fn pressure<S: Scalar>(alt_m: S) -> S {
    if alt_m.value() < H_TROP_M {
        ((alt_m * BETA_T_K_M + T0_K) / T0_K).powf(PRESSURE_EXPONENT) * P0_PA
    } else {
        ((alt_m - H_TROP_M) * (-G0_M_S2 / (R_J_KG_K * T_TROP_K))).exp() * tropopause_pressure_pa()
    }
}

/// Density from pressure and temperature by the ideal-gas law, kg/m^3.
pub fn density_from<S: Scalar>(pressure_pa: S, temperature_k: S) -> S {
    pressure_pa / (temperature_k * R_J_KG_K)
}

/// Speed of sound at temperature `temperature_k`, m/s.
pub fn sound_speed_from<S: Scalar>(temperature_k: S) -> S {
    (temperature_k * (KAPPA * R_J_KG_K)).sqrt()
}

/// Density at pressure altitude `alt_m` with deviation `isa_dev_k`, kg/m^3.
pub fn density<S: Scalar>(alt_m: S, isa_dev_k: S) -> S {
    density_from(pressure(alt_m), temperature(alt_m, isa_dev_k))
}

/// Speed of sound at pressure altitude `alt_m` with deviation `isa_dev_k`, m/s.
pub fn sound_speed<S: Scalar>(alt_m: S, isa_dev_k: S) -> S {
    sound_speed_from(temperature(alt_m, isa_dev_k))
}

/// Pressure altitude of a static pressure, m: the inverse of [`pressure`].
pub fn pressure_altitude<S: Scalar>(pressure_pa: S) -> S {
    let p_trop = tropopause_pressure_pa();
    if pressure_pa.value() > p_trop {
        ((pressure_pa / P0_PA).powf(1.0 / PRESSURE_EXPONENT) * T0_K - T0_K) / BETA_T_K_M
    } else {
        (pressure_pa / p_trop).ln() * (-R_J_KG_K * T_TROP_K / G0_M_S2) + H_TROP_M
    }
}

/// The state of the air at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Atmosphere<S> {
    /// Static temperature, K.
    pub temperature_k: S,
    /// Static pressure, Pa.
    pub pressure_pa: S,
    /// Density, kg/m^3.
    pub density_kg_m3: S,
    /// Speed of sound, m/s.
    pub sound_speed_m_s: S,
    /// The temperature deviation from ISA the state was computed with, K.
    pub isa_dev_k: S,
}

impl<S: Scalar> Atmosphere<S> {
    /// The air at pressure altitude `alt_m` with temperature deviation `isa_dev_k`.
    pub fn at(alt_m: S, isa_dev_k: S) -> Self {
        let temperature_k = temperature(alt_m, isa_dev_k);
        let pressure_pa = pressure(alt_m);
        Self {
            temperature_k,
            pressure_pa,
            density_kg_m3: density_from(pressure_pa, temperature_k),
            sound_speed_m_s: sound_speed_from(temperature_k),
            isa_dev_k,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use num_dual::{Dual64, first_derivative};

    /// One row of the ICAO standard atmosphere table (ICAO Doc 7488/3, geopotential altitude):
    /// altitude m, temperature K, pressure Pa, density kg/m^3, speed of sound m/s.
    fn check(alt_m: f64, t_k: f64, p_pa: f64, rho: f64, a_m_s: f64) {
        let air = Atmosphere::at(alt_m, 0.0);
        // The table prints 5-6 significant digits; 1e-4 relative covers its rounding.
        assert_relative_eq!(air.temperature_k, t_k, max_relative = 1e-5);
        assert_relative_eq!(air.pressure_pa, p_pa, max_relative = 1e-4);
        assert_relative_eq!(air.density_kg_m3, rho, max_relative = 1e-4);
        assert_relative_eq!(air.sound_speed_m_s, a_m_s, max_relative = 1e-4);
    }

    #[test]
    fn matches_the_published_standard_atmosphere_table() {
        check(0.0, 288.15, 101_325.0, 1.2250, 340.294);
        check(1000.0, 281.65, 89_874.6, 1.11164, 336.434);
        check(5000.0, 255.65, 54_019.9, 0.736_116, 320.529);
        check(11_000.0, 216.65, 22_632.1, 0.363_918, 295.070);
        check(15_000.0, 216.65, 12_044.6, 0.193_674, 295.070);
        check(20_000.0, 216.65, 5_474.89, 0.088_035, 295.070);
        check(-500.0, 291.40, 107_477.0, 1.2849, 342.208);
    }

    #[test]
    fn sea_level_constants_are_consistent() {
        assert_relative_eq!(RHO0_KG_M3, 1.225, max_relative = 1e-5);
        assert_relative_eq!(sound_speed(0.0, 0.0), A0_M_S, max_relative = 1e-14);
        assert_relative_eq!(A0_M_S, 340.294, max_relative = 1e-7);
        assert_relative_eq!(tropopause_pressure_pa(), 22_632.04, max_relative = 1e-6);
    }

    #[test]
    fn temperature_deviation_shifts_temperature_but_not_pressure() {
        for alt in [0.0, 3000.0, 10_999.0, 11_000.0, 16_000.0] {
            let hot = Atmosphere::at(alt, 15.0);
            let std = Atmosphere::at(alt, 0.0);
            assert_relative_eq!(hot.temperature_k - std.temperature_k, 15.0, epsilon = 1e-9);
            assert_eq!(hot.pressure_pa, std.pressure_pa);
            assert!(hot.density_kg_m3 < std.density_kg_m3);
        }
    }

    #[test]
    fn pressure_is_continuous_at_the_tropopause() {
        let below = pressure(H_TROP_M - 1e-6);
        let above = pressure(H_TROP_M);
        assert_relative_eq!(below, above, max_relative = 1e-9);
    }

    #[test]
    fn pressure_altitude_inverts_pressure() {
        let mut alt = -1000.0;
        while alt <= H_MAX_MODEL_M {
            let back = pressure_altitude(pressure(alt));
            assert!((back - alt).abs() < 1e-6, "{alt} -> {back}");
            alt += 137.0;
        }
    }

    #[test]
    fn dual_derivatives_match_the_hydrostatic_equation() {
        // dp/dh = -rho g0 (with the standard temperature) is an independent check of the
        // derivative that the dual numbers carry through both layers.
        for alt in [500.0, 7000.0, 12_500.0] {
            let (p, dp_dh) = first_derivative(|h: Dual64| pressure(h), alt);
            let rho = density_from(p, temperature(alt, 0.0));
            assert_relative_eq!(dp_dh, -rho * G0_M_S2, max_relative = 1e-9);
        }
    }
}
