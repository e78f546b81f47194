//! The BADA 3 performance model in SI units, generic over [`Scalar`] (f64 or dual numbers).
//!
//! Equation references are to the BADA 3 user manual (revision 3.12+), section 3; the file
//! coefficients are converted from the manual's units (ft, kt, t, kg/min, kN) once, here.
//! These are the forces and limits of the paper's Eqs. (21)-(23): `T`, `D(h, V, C_L)`,
//! `eta(V)`, and the envelope of Eq. (22).

use crate::aircraft::Aircraft;
use crate::apf::MassClass;
use crate::opf::{Configuration, EngineType};
use ilc_atmosphere::isa::{self, BETA_T_K_M, G0_M_S2, H_TROP_M, KAPPA, R_J_KG_K};
use ilc_atmosphere::units::{FT_M, FT_S2_M_S2, KG_MIN_KG_S, KN_N, KT_M_S, TONNE_KG};
use ilc_atmosphere::{Scalar, speed};

/// Pressure altitude above which jets also respect the low-speed buffet limit, m (15 000 ft).
pub const BUFFET_CHECK_ALT_M: f64 = 15_000.0 * FT_M;
/// Pressure altitude below which the climb speed is capped at 250 kt, m (10 000 ft).
pub const SPEED_LIMIT_ALT_M: f64 = 10_000.0 * FT_M;
/// The 250 kt speed limit below 10 000 ft, m/s CAS.
pub const SPEED_LIMIT_CAS_M_S: f64 = 250.0 * KT_M_S;
/// Upper limit of the temperature correction of maximum thrust, `C_Tc5 dT_eff <= 0.4`.
const MAX_THRUST_TEMPERATURE_REDUCTION: f64 = 0.4;
/// Reduced climb power applies below this fraction of the maximum altitude.
const REDUCED_POWER_ALT_FRACTION: f64 = 0.8;

/// How the speed evolves in a climb or descent, which sets the energy share factor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpeedMode {
    /// Constant Mach number.
    ConstantMach,
    /// Constant calibrated airspeed.
    ConstantCas,
    /// Constant true airspeed (all energy into altitude).
    ConstantTas,
    /// Accelerating in climb (BADA's fixed share 0.3).
    AcceleratingClimb,
    /// Decelerating in climb (BADA's fixed share 1.7).
    DeceleratingClimb,
}

/// A scheduled climb speed: a calibrated airspeed or a Mach number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ScheduledSpeed {
    /// Calibrated airspeed, m/s.
    Cas(f64),
    /// Mach number.
    Mach(f64),
}

impl ScheduledSpeed {
    /// The true airspeed of the schedule at a pressure altitude, m/s.
    pub fn tas(self, alt_m: f64, isa_dev_k: f64) -> f64 {
        match self {
            Self::Cas(cas) => speed::cas_to_tas(cas, alt_m, isa_dev_k),
            Self::Mach(mach) => speed::mach_to_tas(mach, alt_m, isa_dev_k),
        }
    }

    /// The speed mode that holds the schedule.
    pub fn mode(self) -> SpeedMode {
        match self {
            Self::Cas(_) => SpeedMode::ConstantCas,
            Self::Mach(_) => SpeedMode::ConstantMach,
        }
    }
}

impl Aircraft {
    /// Reference mass `m_ref`, kg.
    pub fn reference_mass_kg(&self) -> f64 {
        self.opf.mass.m_ref * TONNE_KG
    }

    /// Minimum mass `m_min`, kg.
    pub fn minimum_mass_kg(&self) -> f64 {
        self.opf.mass.m_min * TONNE_KG
    }

    /// Maximum mass `m_max`, kg.
    pub fn maximum_mass_kg(&self) -> f64 {
        self.opf.mass.m_max * TONNE_KG
    }

    /// Reference wing area `S`, m^2.
    pub fn wing_area_m2(&self) -> f64 {
        self.opf.aero.s
    }

    /// Lift coefficient for load factor `load_factor` (1 in level flight): `C_L = 2 m g0 n /
    /// (rho V^2 S)` (manual Eq. 3.6-1 with `n = 1/cos(phi)`).
    pub fn lift_coefficient<S: Scalar>(
        &self,
        mass_kg: S,
        tas_m_s: S,
        density_kg_m3: S,
        load_factor: S,
    ) -> S {
        mass_kg * load_factor * (2.0 * G0_M_S2)
            / (density_kg_m3 * tas_m_s * tas_m_s * self.opf.aero.s)
    }

    /// Drag coefficient `C_D = C_D0 + C_D2 C_L^2` of a configuration (manual Eqs. 3.6-2 to
    /// 3.6-4), with the gear-down increment of `C_D0` when `gear_down`.
    pub fn drag_coefficient<S: Scalar>(
        &self,
        cl: S,
        configuration: Configuration,
        gear_down: bool,
    ) -> S {
        let polar = &self.opf.aero.configurations[configuration.index()];
        let gear = if gear_down { self.opf.aero.cd0_gear } else { 0.0 };
        cl * cl * polar.cd2 + (polar.cd0 + gear)
    }

    /// Dynamic pressure `q = rho V^2 / 2`, Pa.
    pub fn dynamic_pressure<S: Scalar>(density_kg_m3: S, tas_m_s: S) -> S {
        density_kg_m3 * tas_m_s * tas_m_s * 0.5
    }

    /// Aerodynamic force `C q S` for a coefficient `C` (lift or drag), N.
    pub fn aero_force<S: Scalar>(&self, coefficient: S, density_kg_m3: S, tas_m_s: S) -> S {
        coefficient * Self::dynamic_pressure(density_kg_m3, tas_m_s) * self.opf.aero.s
    }

    /// Clean-configuration lift and drag coefficients and the drag force in level flight at
    /// load factor 1: `(C_L, C_D, D)`.
    pub fn level_flight_drag<S: Scalar>(
        &self,
        mass_kg: S,
        tas_m_s: S,
        alt_m: S,
        isa_dev_k: S,
    ) -> (S, S, S) {
        let rho = isa::density(alt_m, isa_dev_k);
        let cl = self.lift_coefficient(mass_kg, tas_m_s, rho, S::cst(1.0));
        let cd = self.drag_coefficient(cl, Configuration::Cruise, false);
        (cl, cd, self.aero_force(cd, rho, tas_m_s))
    }

    /// Maximum climb thrust in ISA (manual Eqs. 3.7-1 to 3.7-3), N. The jet law uses the
    /// pressure altitude in feet; turboprop and piston laws use the true airspeed in knots.
    fn thrust_max_climb_isa<S: Scalar>(&self, alt_m: S, tas_m_s: S) -> S {
        let [c1, c2, c3, _, _] = self.opf.thrust.ctc;
        let hp_ft = alt_m / FT_M;
        match self.opf.engine_type {
            EngineType::Jet => (hp_ft * hp_ft * c3 - hp_ft / c2 + 1.0) * c1,
            EngineType::Turboprop => {
                let v_kt = tas_m_s / KT_M_S;
                (-hp_ft / c2 + 1.0) * c1 / v_kt + c3
            }
            EngineType::Piston => {
                let v_kt = tas_m_s / KT_M_S;
                (-hp_ft / c2 + 1.0) * c1 + v_kt.recip() * c3
            }
        }
    }

    /// Temperature correction factor of maximum thrust: `1 - C_Tc5 (dT - C_Tc4)`, with the
    /// reduction limited to `[0, 0.4]` and a negative `C_Tc5` taken as 0 (manual Eq. 3.7-4).
    pub fn thrust_temperature_factor<S: Scalar>(&self, isa_dev_k: S) -> S {
        let [_, _, _, c4, c5] = self.opf.thrust.ctc;
        let c5 = c5.max(0.0);
        let reduction = (isa_dev_k - c4) * c5;
        if reduction.value() <= 0.0 {
            S::cst(1.0)
        } else if reduction.value() >= MAX_THRUST_TEMPERATURE_REDUCTION {
            S::cst(1.0 - MAX_THRUST_TEMPERATURE_REDUCTION)
        } else {
            -reduction + 1.0
        }
    }

    /// Maximum climb (and take-off) thrust with the temperature correction, N.
    pub fn thrust_max_climb<S: Scalar>(&self, alt_m: S, tas_m_s: S, isa_dev_k: S) -> S {
        self.thrust_max_climb_isa(alt_m, tas_m_s) * self.thrust_temperature_factor(isa_dev_k)
    }

    /// Maximum cruise thrust `C_th,cr` x maximum climb thrust (manual Eq. 3.7-8), N.
    pub fn thrust_max_cruise<S: Scalar>(&self, alt_m: S, tas_m_s: S, isa_dev_k: S) -> S {
        self.thrust_max_climb(alt_m, tas_m_s, isa_dev_k) * self.globals.c_th_cr
    }

    /// Descent (idle) thrust in a configuration (manual Eqs. 3.7-9 to 3.7-12), N: `C_Tdes,high`
    /// above `H_p,des`, `C_Tdes,low` below it, `C_Tdes,app` and `C_Tdes,ld` in the approach and
    /// landing configurations, each times the maximum climb thrust.
    pub fn thrust_descent<S: Scalar>(
        &self,
        alt_m: S,
        tas_m_s: S,
        isa_dev_k: S,
        configuration: Configuration,
    ) -> S {
        let t = &self.opf.thrust;
        let coefficient = match configuration {
            Configuration::Approach => t.ctdes_app,
            Configuration::Landing => t.ctdes_ld,
            _ if alt_m.value() > t.hp_des * FT_M => t.ctdes_high,
            _ => t.ctdes_low,
        };
        self.thrust_max_climb(alt_m, tas_m_s, isa_dev_k) * coefficient
    }

    /// The idle thrust of the envelope's lower bound in clean configuration, N.
    pub fn thrust_idle<S: Scalar>(&self, alt_m: S, tas_m_s: S, isa_dev_k: S) -> S {
        self.thrust_descent(alt_m, tas_m_s, isa_dev_k, Configuration::Cruise)
    }

    /// Thrust specific fuel consumption `eta(V)` (manual Eqs. 3.9-1, 3.9-2), kg/(s N). For
    /// pistons the fuel flow does not scale with thrust and this is zero; see
    /// [`Aircraft::fuel_flow_nominal`].
    pub fn thrust_specific_fuel_consumption<S: Scalar>(&self, tas_m_s: S) -> S {
        let f = &self.opf.fuel;
        let v_kt = tas_m_s / KT_M_S;
        // C_f1 is in kg/(min kN) for jets, kg/(min kN knot) for turboprops.
        let per_n_s = KG_MIN_KG_S / KN_N;
        match self.opf.engine_type {
            EngineType::Jet => (v_kt / f.cf2 + 1.0) * (f.cf1 * per_n_s),
            EngineType::Turboprop => (-v_kt / f.cf2 + 1.0) * (v_kt / 1000.0) * (f.cf1 * per_n_s),
            EngineType::Piston => S::cst(0.0),
        }
    }

    /// Nominal fuel flow at thrust `thrust_n` (manual Eq. 3.9-3, pistons Eq. 3.9-4), kg/s.
    pub fn fuel_flow_nominal<S: Scalar>(&self, thrust_n: S, tas_m_s: S) -> S {
        match self.opf.engine_type {
            EngineType::Piston => S::cst(self.opf.fuel.cf1 * KG_MIN_KG_S),
            _ => self.thrust_specific_fuel_consumption(tas_m_s) * thrust_n,
        }
    }

    /// Minimum (idle descent) fuel flow `C_f3 (1 - Hp / C_f4)` (manual Eq. 3.9-5), kg/s.
    pub fn fuel_flow_minimum<S: Scalar>(&self, alt_m: S) -> S {
        let f = &self.opf.fuel;
        (-(alt_m / FT_M) / f.cf4 + 1.0) * (f.cf3 * KG_MIN_KG_S)
    }

    /// Cruise fuel flow `C_fcr` x nominal (manual Eq. 3.9-6), kg/s.
    pub fn fuel_flow_cruise<S: Scalar>(&self, thrust_n: S, tas_m_s: S) -> S {
        self.fuel_flow_nominal(thrust_n, tas_m_s) * self.opf.fuel.cf_cr
    }

    /// Stall speed of a configuration at a mass, `V_stall,ref sqrt(m / m_ref)`, m/s CAS.
    pub fn stall_speed_cas<S: Scalar>(&self, configuration: Configuration, mass_kg: S) -> S {
        let v_ref = self.opf.aero.configurations[configuration.index()].v_stall * KT_M_S;
        (mass_kg / self.reference_mass_kg()).sqrt() * v_ref
    }

    /// The maximum lift coefficient of a configuration implied by its stall speed:
    /// `C_L,max = 2 m_ref g0 / (rho0 S V_stall,ref^2)`, the lift coefficient of 1 g flight at
    /// the reference mass and the stall CAS (dynamic pressure `rho0 V_CAS^2 / 2`, exact at low
    /// Mach). BADA 3 gives no `C_L,max`; because `V_stall` scales with `sqrt(m / m_ref)`, this
    /// value does not depend on the mass.
    pub fn lift_coefficient_max(&self, configuration: Configuration) -> f64 {
        let v_stall = self.opf.aero.configurations[configuration.index()].v_stall * KT_M_S;
        2.0 * self.reference_mass_kg() * G0_M_S2
            / (isa::RHO0_KG_M3 * self.wing_area_m2() * v_stall * v_stall)
    }

    /// Low-speed buffet onset Mach number: the smallest positive root of
    /// `K M^3 - C_Lbo M^2 + 1.2 W / (0.7 p S) = 0` (manual Eq. 3.6-6, a 1.2 g margin at
    /// pressure `p` for weight `W = m g0`). `None` when the cubic has no positive root (or the
    /// file gives no buffet data); then only the stall limit applies.
    ///
    /// The root is found in `f64` and then carried through one Newton step in `S`, which
    /// gives the exact first derivatives of the root (implicit function theorem).
    pub fn buffet_onset_mach<S: Scalar>(&self, mass_kg: S, alt_m: S) -> Option<S> {
        let a = &self.opf.aero;
        let (k, clbo) = (a.k, a.c_lbo);
        if !(clbo > 0.0) {
            return None;
        }
        let constant = mass_kg * (1.2 * G0_M_S2) / (isa::pressure(alt_m) * (0.7 * a.s));
        let c = constant.value();
        let f = |m: f64| (k * m - clbo) * m * m + c;
        // f(0) = c > 0. With k > 0 the cubic falls to a minimum at 2 C_Lbo / (3 K); with
        // k <= 0 it falls for all M > 0 and crosses zero below sqrt(c / C_Lbo) * 2.
        let upper = if k > 0.0 {
            let m_min = 2.0 * clbo / (3.0 * k);
            if f(m_min) > 0.0 {
                return None;
            }
            m_min
        } else {
            let mut upper = (c / clbo).sqrt() * 2.0 + 1e-6;
            while f(upper) > 0.0 {
                upper *= 2.0;
            }
            upper
        };
        let (mut low, mut high) = (0.0, upper);
        for _ in 0..200 {
            let mid = 0.5 * (low + high);
            if f(mid) > 0.0 {
                low = mid
            } else {
                high = mid
            }
            if high - low <= 1e-15 * high {
                break;
            }
        }
        let m0 = 0.5 * (low + high);
        let slope = (3.0 * k * m0 - 2.0 * clbo) * m0;
        if slope == 0.0 {
            return Some(S::cst(m0));
        }
        let m = S::cst(m0);
        let residual = (m * k - clbo) * m * m + constant;
        Some(m - residual / slope)
    }

    /// Minimum speed `C_v_min V_stall` (`C_v_min_to` in take-off), and for jets at or above
    /// 15 000 ft at least the low-speed buffet speed (manual section 3.5), m/s CAS.
    pub fn minimum_speed_cas<S: Scalar>(
        &self,
        configuration: Configuration,
        mass_kg: S,
        alt_m: S,
        isa_dev_k: S,
    ) -> S {
        let c_v = if configuration == Configuration::TakeOff {
            self.globals.c_v_min_to
        } else {
            self.globals.c_v_min
        };
        let stall_limit = self.stall_speed_cas(configuration, mass_kg) * c_v;
        if self.opf.engine_type == EngineType::Jet
            && alt_m.value() >= BUFFET_CHECK_ALT_M
            && let Some(mach) = self.buffet_onset_mach(mass_kg, alt_m)
        {
            return stall_limit.max_re(speed::mach_to_cas(mach, alt_m, isa_dev_k));
        }
        stall_limit
    }

    /// Maximum operating speed: `V_MO` below the `V_MO`/`M_MO` crossover, the CAS of `M_MO`
    /// above, m/s CAS.
    pub fn maximum_speed_cas<S: Scalar>(&self, alt_m: S, isa_dev_k: S) -> S {
        let v_mo = S::cst(self.opf.envelope.v_mo * KT_M_S);
        v_mo.min_re(speed::mach_to_cas(S::cst(self.opf.envelope.m_mo), alt_m, isa_dev_k))
    }

    /// Maximum altitude at a mass and temperature deviation (manual Eq. 3.5-4):
    /// `min(h_MO, h_max + G_t max(dT - C_Tc4, 0) + G_w (m_max - m))`, m. A file with
    /// `h_max = 0` has no mass or temperature dependence and gives `h_MO`.
    pub fn maximum_altitude<S: Scalar>(&self, mass_kg: S, isa_dev_k: S) -> S {
        let e = &self.opf.envelope;
        let h_mo = S::cst(e.h_mo * FT_M);
        if e.h_max == 0.0 {
            return h_mo;
        }
        let c4 = self.opf.thrust.ctc[3];
        let warm = (isa_dev_k - c4).max_re(S::cst(0.0));
        let mass_term = (-mass_kg + self.maximum_mass_kg()) * self.opf.mass.g_w;
        let h_ft = warm * e.g_t + mass_term + e.h_max;
        h_mo.min_re(h_ft * FT_M)
    }

    /// Reduced climb power coefficient `1 - C_red (m_max - m) / (m_max - m_min)` below 0.8 of
    /// the maximum altitude, 1 above (manual Eq. 3.8-1).
    pub fn reduced_climb_power<S: Scalar>(&self, mass_kg: S, alt_m: S, isa_dev_k: S) -> S {
        let h_max = self.maximum_altitude(mass_kg, isa_dev_k);
        if alt_m.value() >= REDUCED_POWER_ALT_FRACTION * h_max.value() {
            return S::cst(1.0);
        }
        let (m_min, m_max) = (self.minimum_mass_kg(), self.maximum_mass_kg());
        -(-mass_kg + m_max) / (m_max - m_min) * self.globals.c_red + 1.0
    }

    /// Energy share factor `f{M}` (manual Eqs. 3.2-5 to 3.2-11): the share of the excess power
    /// that goes into climbing, for a speed mode at a Mach number.
    pub fn energy_share_factor<S: Scalar>(mode: SpeedMode, alt_m: S, mach: S, isa_dev_k: S) -> S {
        let one = S::cst(1.0);
        let below_tropopause = alt_m.value() < H_TROP_M;
        let temperature = isa::temperature(alt_m, isa_dev_k);
        let temperature_ratio = (temperature - isa_dev_k) / temperature;
        let mach2 = mach * mach;
        let lapse_term =
            mach2 * temperature_ratio * (KAPPA * R_J_KG_K * BETA_T_K_M / (2.0 * G0_M_S2));
        let cas_term = || {
            let base = mach2 * ((KAPPA - 1.0) / 2.0) + 1.0;
            base.powf(-1.0 / (KAPPA - 1.0)) * (base.powf(KAPPA / (KAPPA - 1.0)) - 1.0)
        };
        match mode {
            SpeedMode::ConstantTas => one,
            SpeedMode::AcceleratingClimb => S::cst(0.3),
            SpeedMode::DeceleratingClimb => S::cst(1.7),
            SpeedMode::ConstantMach if below_tropopause => (lapse_term + 1.0).recip(),
            SpeedMode::ConstantMach => one,
            SpeedMode::ConstantCas if below_tropopause => (lapse_term + cas_term() + 1.0).recip(),
            SpeedMode::ConstantCas => (cas_term() + 1.0).recip(),
        }
    }

    /// Rate of climb or descent of the total-energy model (manual Eq. 3.2-8), m/s of pressure
    /// altitude: `(T - dT)/T (Thr - D) V / (m g0) f{M} C_pow,red`.
    #[allow(clippy::too_many_arguments)]
    pub fn rocd<S: Scalar>(
        &self,
        thrust_n: S,
        drag_n: S,
        tas_m_s: S,
        mass_kg: S,
        alt_m: S,
        isa_dev_k: S,
        energy_share: S,
        reduced_power: S,
    ) -> S {
        let temperature = isa::temperature(alt_m, isa_dev_k);
        let temperature_ratio = (temperature - isa_dev_k) / temperature;
        temperature_ratio * (thrust_n - drag_n) * tas_m_s / (mass_kg * G0_M_S2)
            * energy_share
            * reduced_power
    }

    /// The standard climb speed of the APF schedule for jets (manual section 4.1): below
    /// 6000 ft `C_v_min V_stall,TO` plus the GPF increments at 1500/3000/4000/5000/6000 ft,
    /// capped at `min(V_cl,1, 250 kt)`; that speed up to 10 000 ft; `V_cl,2` up to the
    /// `V_cl,2`/`M_cl` crossover; `M_cl` above. Turboprops and pistons use the
    /// 500/1000/1500 ft bands with increments 6-8 (see [`GlobalParameters::climb_bands`]).
    ///
    /// [`GlobalParameters::climb_bands`]: crate::GlobalParameters::climb_bands
    pub fn climb_schedule(
        &self,
        alt_m: f64,
        mass_kg: f64,
        mass_class: MassClass,
    ) -> ScheduledSpeed {
        let schedule = self.apf.schedule(mass_class);
        let hp_ft = alt_m / FT_M;
        let low = (schedule.v_cl1 * KT_M_S).min(SPEED_LIMIT_CAS_M_S);
        let v_to = self.stall_speed_cas(Configuration::TakeOff, mass_kg) * self.globals.c_v_min;
        if let Some(&(_, increment)) = self.globals.climb_bands.iter().find(|(top, _)| hp_ft < *top)
        {
            return ScheduledSpeed::Cas((v_to + increment * KT_M_S).min(low));
        }
        if alt_m < SPEED_LIMIT_ALT_M {
            return ScheduledSpeed::Cas(low);
        }
        let v_cl2 = schedule.v_cl2 * KT_M_S;
        if alt_m < speed::crossover_altitude(v_cl2, schedule.m_cl) {
            ScheduledSpeed::Cas(v_cl2)
        } else {
            ScheduledSpeed::Mach(schedule.m_cl)
        }
    }

    /// Maximum longitudinal acceleration of civil flights (GPF), m/s^2.
    pub fn acc_long_max_m_s2(&self) -> f64 {
        self.globals.acc_long_max * FT_S2_M_S2
    }

    /// Maximum normal acceleration of civil flights (GPF), m/s^2.
    pub fn acc_norm_max_m_s2(&self) -> f64 {
        self.globals.acc_norm_max * FT_S2_M_S2
    }
}
