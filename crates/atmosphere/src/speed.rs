//! Compressible airspeed conversions (CAS, TAS, Mach) and the CAS/Mach crossover altitude.
//!
//! CAS and TAS are related through the impact pressure by the Saint-Venant relations with
//! `mu = (kappa - 1) / kappa` (BADA 3 user manual, section 3.1.4). All speeds in m/s.

use crate::Scalar;
use crate::isa::{
    self, A0_M_S, BETA_T_K_M, G0_M_S2, H_TROP_M, KAPPA, P0_PA, R_J_KG_K, RHO0_KG_M3, T0_K,
};

const MU: f64 = (KAPPA - 1.0) / KAPPA;

/// True airspeed from calibrated airspeed at pressure altitude `alt_m`, deviation `isa_dev_k`.
pub fn cas_to_tas<S: Scalar>(cas_m_s: S, alt_m: S, isa_dev_k: S) -> S {
    let p = isa::pressure(alt_m);
    let rho = isa::density(alt_m, isa_dev_k);
    cas_to_tas_at(cas_m_s, p, rho)
}

/// True airspeed from calibrated airspeed at a given static pressure and density.
pub fn cas_to_tas_at<S: Scalar>(cas_m_s: S, pressure_pa: S, density_kg_m3: S) -> S {
    // Impact pressure from the sea-level relation, then the speed at the local state.
    let qc_over_p0 =
        (cas_m_s * cas_m_s * (MU / 2.0 * RHO0_KG_M3 / P0_PA) + 1.0).powf(1.0 / MU) - 1.0;
    let inner = ((qc_over_p0 * P0_PA) / pressure_pa + 1.0).powf(MU) - 1.0;
    (pressure_pa / density_kg_m3 * inner * (2.0 / MU)).sqrt()
}

/// Calibrated airspeed from true airspeed at pressure altitude `alt_m`, deviation `isa_dev_k`.
pub fn tas_to_cas<S: Scalar>(tas_m_s: S, alt_m: S, isa_dev_k: S) -> S {
    let p = isa::pressure(alt_m);
    let rho = isa::density(alt_m, isa_dev_k);
    tas_to_cas_at(tas_m_s, p, rho)
}

/// Calibrated airspeed from true airspeed at a given static pressure and density.
pub fn tas_to_cas_at<S: Scalar>(tas_m_s: S, pressure_pa: S, density_kg_m3: S) -> S {
    let qc_over_p =
        (tas_m_s * tas_m_s * density_kg_m3 / pressure_pa * (MU / 2.0) + 1.0).powf(1.0 / MU) - 1.0;
    let inner = ((qc_over_p * pressure_pa) / P0_PA + 1.0).powf(MU) - 1.0;
    (inner * (2.0 / MU * P0_PA / RHO0_KG_M3)).sqrt()
}

/// Mach number of a true airspeed.
pub fn tas_to_mach<S: Scalar>(tas_m_s: S, alt_m: S, isa_dev_k: S) -> S {
    tas_m_s / isa::sound_speed(alt_m, isa_dev_k)
}

/// True airspeed of a Mach number.
pub fn mach_to_tas<S: Scalar>(mach: S, alt_m: S, isa_dev_k: S) -> S {
    mach * isa::sound_speed(alt_m, isa_dev_k)
}

/// Mach number of a calibrated airspeed.
pub fn cas_to_mach<S: Scalar>(cas_m_s: S, alt_m: S, isa_dev_k: S) -> S {
    tas_to_mach(cas_to_tas(cas_m_s, alt_m, isa_dev_k), alt_m, isa_dev_k)
}

/// Calibrated airspeed of a Mach number.
pub fn mach_to_cas<S: Scalar>(mach: S, alt_m: S, isa_dev_k: S) -> S {
    tas_to_cas(mach_to_tas(mach, alt_m, isa_dev_k), alt_m, isa_dev_k)
}

/// Pressure altitude, m, at which the calibrated airspeed `cas_m_s` and the Mach number `mach`
/// give the same true airspeed (BADA 3 user manual, section 3.1.5).
///
/// The crossover does not depend on the temperature deviation: both CAS and Mach fix the
/// impact-to-static pressure ratio, so only the pressure ratio enters. Above the tropopause the
/// isothermal pressure law is inverted instead of the tropospheric one.
pub fn crossover_altitude(cas_m_s: f64, mach: f64) -> f64 {
    let g = KAPPA - 1.0;
    let e = KAPPA / g;
    let cas_term = (1.0 + g / 2.0 * (cas_m_s / A0_M_S).powi(2)).powf(e) - 1.0;
    let mach_term = (1.0 + g / 2.0 * mach * mach).powf(e) - 1.0;
    let delta = cas_term / mach_term;
    let theta = delta.powf(-BETA_T_K_M * R_J_KG_K / G0_M_S2);
    let alt = T0_K / BETA_T_K_M * (theta - 1.0);
    if alt <= H_TROP_M { alt } else { isa::pressure_altitude(delta * P0_PA) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::{FT_M, KT_M_S};
    use approx::assert_relative_eq;

    #[test]
    fn cas_equals_tas_at_sea_level_standard_day() {
        for cas in [50.0, 150.0, 250.0] {
            assert_relative_eq!(cas_to_tas(cas, 0.0, 0.0), cas, max_relative = 1e-12);
            assert_relative_eq!(tas_to_cas(cas, 0.0, 0.0), cas, max_relative = 1e-12);
        }
    }

    #[test]
    fn sanity_point_from_the_domain_notes() {
        // 250 kt CAS at 10 000 ft ISA is about 148.5 m/s TAS, Mach 0.452.
        let alt = 10_000.0 * FT_M;
        let tas = cas_to_tas(250.0 * KT_M_S, alt, 0.0);
        assert!((tas - 148.5).abs() < 0.3, "{tas}");
        assert!((tas_to_mach(tas, alt, 0.0) - 0.452).abs() < 1e-3);
    }

    #[test]
    fn low_speed_limit_is_the_equivalent_airspeed_relation() {
        // For vanishing speed, compressibility drops out and TAS = EAS / sqrt(sigma): an
        // independent relation checked at 1 m/s, where the compressible correction is ~1e-6.
        for (alt, dt) in [(3000.0, 0.0), (9000.0, 20.0), (14_000.0, -10.0)] {
            let sigma = isa::density(alt, dt) / RHO0_KG_M3;
            let tas = cas_to_tas(1.0, alt, dt);
            assert_relative_eq!(tas, 1.0 / sigma.sqrt(), max_relative = 1e-5);
        }
    }

    #[test]
    fn conversions_round_trip() {
        for alt in [0.0, 2500.0, 8000.0, 11_000.0, 13_000.0, 19_000.0] {
            for dt in [-20.0, 0.0, 25.0] {
                for cas in [60.0, 120.0, 180.0] {
                    let tas = cas_to_tas(cas, alt, dt);
                    assert_relative_eq!(tas_to_cas(tas, alt, dt), cas, max_relative = 1e-12);
                    let mach = cas_to_mach(cas, alt, dt);
                    assert_relative_eq!(mach_to_cas(mach, alt, dt), cas, max_relative = 1e-12);
                }
            }
        }
    }

    #[test]
    fn crossover_of_300_kt_and_mach_078_is_near_29300_ft() {
        let alt = crossover_altitude(300.0 * KT_M_S, 0.78);
        assert!((alt - 8935.0).abs() < 10.0, "{alt}");
    }

    #[test]
    fn at_the_crossover_both_speeds_give_the_same_tas() {
        for (cas_kt, mach) in [(250.0, 0.70), (300.0, 0.78), (310.0, 0.80), (200.0, 0.80)] {
            let cas = cas_kt * KT_M_S;
            let alt = crossover_altitude(cas, mach);
            for dt in [0.0, 15.0] {
                let from_cas = cas_to_tas(cas, alt, dt);
                let from_mach = mach_to_tas(mach, alt, dt);
                assert_relative_eq!(from_cas, from_mach, max_relative = 1e-9);
            }
        }
    }
}
