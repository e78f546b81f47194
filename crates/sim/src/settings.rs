//! The scenario of a campaign: the true aircraft's parameters (the repetitive disturbance),
//! the effects the nominal BADA model lacks, and the settings of the trial-uncorrelated noise,
//! with their validation.

use crate::SimError;
use ilc_dynamics::{Course, Discretization, ModelParameters};

/// Names of the measured states, for error messages and reports (layout of
/// [`ilc_dynamics::vertical`]).
const MEASURED_NAMES: [&str; 5] = ["V m/s", "gamma rad", "x m", "h m", "m kg"];

/// The non-repetitive disturbances of a flight: every one zero-mean Gaussian and drawn anew
/// for each flight (trial-uncorrelated, the `omega_j` and `mu_j` of paper Eq. (13)).
///
/// Every standard deviation must be finite and non-negative; zero switches that source off.
/// [`NoiseSettings::default`] is noise-free.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NoiseSettings {
    /// Standard deviation of the gust's along-path acceleration, added to `dV/dt`, m/s^2.
    pub gust_accel_std_m_s2: f64,
    /// Standard deviation of the gust's turn rate, added to `dgamma/dt`, rad/s.
    pub gust_turn_std_rad_s: f64,
    /// Correlation time of both gust channels, s: 0 draws an independent value every sample
    /// (white at the sample rate); `tau > 0` makes each channel a first-order Gauss-Markov
    /// process with that time constant and the stationary standard deviation above. Either
    /// way the value is held over the sample (zero-order hold).
    pub gust_time_constant_s: f64,
    /// Standard deviation of the measurement noise on each state, in the state layout
    /// `(V m/s, gamma rad, x m, h m, m kg)`.
    pub measurement_std: [f64; 5],
    /// Standard deviation of the flight's temperature deviation about the scenario's
    /// `truth.isa_dev_k`, K.
    pub isa_dev_std_k: f64,
    /// Standard deviation of the flight's relative wind-speed variation `eps`: the flight's
    /// wind is `(1 + eps)` times the scenario's wind field (dimensionless).
    pub wind_scale_std: f64,
    /// Standard deviation of the flight's initial-state deviation at the gate, in the state
    /// layout `(V m/s, gamma rad, x m, h m, m kg)`: the true initial state is the planned one
    /// (with the scenario's mass offset) plus this flight's draw
    /// ([`crate::Simulator::gate`]). The gate state is measured like every other state.
    pub initial_state_std: [f64; 5],
    /// Standard deviation of the error of the static air temperature the aircraft reports
    /// at each sample ([`crate::Flight::measured_temperature_k`]), K: its air-data system's
    /// total-temperature probe, and the downlink's resolution (Mode-S EHS reports it in
    /// 0.25 K steps).
    pub temperature_std_k: f64,
    /// Standard deviation of the error of each horizontal component of the wind the
    /// aircraft reports at each sample ([`crate::Flight::measured_wind_m_s`]), m/s: the
    /// wind a Mode-S EHS or ADS-B downlink gives, the ground velocity less the air velocity
    /// (true airspeed on the heading), so the errors of both.
    pub wind_std_m_s: f64,
}

impl NoiseSettings {
    /// No noise at all: every flight of the same inputs is the same.
    pub fn none() -> Self {
        Self::default()
    }

    /// Checks every field: finite and non-negative.
    pub fn validate(&self) -> Result<(), SimError> {
        non_negative("noise.gust_accel_std_m_s2", self.gust_accel_std_m_s2)?;
        non_negative("noise.gust_turn_std_rad_s", self.gust_turn_std_rad_s)?;
        non_negative("noise.gust_time_constant_s", self.gust_time_constant_s)?;
        for (i, (&std, name)) in self.measurement_std.iter().zip(MEASURED_NAMES).enumerate() {
            non_negative(&format!("noise.measurement_std[{i}] ({name})"), std)?;
        }
        non_negative("noise.isa_dev_std_k", self.isa_dev_std_k)?;
        non_negative("noise.wind_scale_std", self.wind_scale_std)?;
        for (i, (&std, name)) in self.initial_state_std.iter().zip(MEASURED_NAMES).enumerate() {
            non_negative(&format!("noise.initial_state_std[{i}] ({name})"), std)?;
        }
        non_negative("noise.temperature_std_k", self.temperature_std_k)?;
        non_negative("noise.wind_std_m_s", self.wind_std_m_s)?;
        Ok(())
    }
}

/// The drag-rise factor of the Lock/Korn-type form `dC_D = 20 (M - M_crit)^4` when
/// [`TruthEffects::drag_rise_factor`] is not given.
pub const DEFAULT_DRAG_RISE_FACTOR: f64 = 20.0;

/// Effects of the true aircraft that the nominal BADA 3 model (and so the learner's model of
/// Eq. (23)) lacks. They act on the simulated aircraft only; every one is off by default
/// ([`TruthEffects::none`]), and with all of them off the simulator flies exactly as without
/// them, bit for bit.
///
/// * **Thrust lapse with Mach**: the engine delivers `T = T_e (1 - k_M M)`, where `T_e` is
///   the engine's thrust (the clamped, and lagged, command) and `M = V / a(h, dT)` the true
///   Mach number of the state, evaluated at every RK4 stage. BADA 3's maximum climb thrust of
///   a jet depends on altitude and temperature only (manual, Section 3.7), so it has no Mach
///   lapse. The `thrust_factor` of [`ModelParameters`] applies on top, and the fuel flow
///   follows the delivered thrust (BADA's thrust-specific fuel consumption).
/// * **Compressibility drag rise** above the critical Mach `M_crit`: an added drag
///   coefficient `dC_D = K (M - M_crit)^4` for `M > M_crit` (0 below), with `K = 20` in Lock's
///   empirical form, as used with the Korn equation for the drag-divergence Mach (W. H.
///   Mason, *Configuration Aerodynamics* course notes, Virginia Tech, the chapter on
///   transonic aerodynamics: `C_D,wave = 20 (M - M_crit)^4`). The added drag `dC_D q S`
///   (`q = rho V^2 / 2`, `S` the wing area) enters `dV/dt` of Eq. (23) as `-dC_D q S / m`;
///   the `drag_factor` does not scale it.
/// * **Engine spool lag**: the engine's thrust follows the clamped command `T_c` with a
///   first-order lag `dT_e/dt = (T_c - T_e) / tau`. The command is held over each sample
///   (zero-order hold, as the learner's step map of Eq. (6) holds it), so the lag is
///   integrated exactly per sample: `T_e(k+1) = T_c(k) + (T_e(k) - T_c(k)) exp(-dt/tau)`. The
///   thrust that acts over sample `k` is held at the exact mean of the lagged thrust over the
///   sample, `T_c + (T_e(k) - T_c) (tau/dt) (1 - exp(-dt/tau))`, which gives the sample the
///   exact thrust impulse; that mean is what the aircraft flies and what
///   [`crate::Flight::applied_inputs`] reports. The engine starts at the first (clamped)
///   command, `T_e(0) = T_c(0)`: no transient at the gate, where the aircraft is already
///   established in its climb.
///
/// SI: Mach numbers and factors are dimensionless, the time constant in s.
#[derive(Clone, Debug, PartialEq)]
pub struct TruthEffects {
    /// `k_M` of the thrust lapse `T = T_e (1 - k_M M)`, per unit Mach; 0 is no lapse.
    /// Valid in `[0, 1)`.
    pub thrust_mach_lapse: f64,
    /// The critical Mach number `M_crit` above which the drag rises; `None` is no drag rise.
    /// Valid in `(0, 1)`.
    pub drag_rise_mach: Option<f64>,
    /// The factor `K` of `dC_D = K (M - M_crit)^4`, dimensionless (default
    /// [`DEFAULT_DRAG_RISE_FACTOR`]). Finite and non-negative.
    pub drag_rise_factor: f64,
    /// The engine's spool time constant `tau`, s; 0 is no lag. Finite and non-negative.
    pub spool_time_constant_s: f64,
}

impl Default for TruthEffects {
    fn default() -> Self {
        Self::none()
    }
}

impl TruthEffects {
    /// No effect: the true aircraft is the BADA model with the scenario's parameters.
    pub fn none() -> Self {
        Self {
            thrust_mach_lapse: 0.0,
            drag_rise_mach: None,
            drag_rise_factor: DEFAULT_DRAG_RISE_FACTOR,
            spool_time_constant_s: 0.0,
        }
    }

    /// Whether every effect is off.
    pub fn is_none(&self) -> bool {
        self.thrust_mach_lapse == 0.0
            && self.drag_rise_mach.is_none()
            && self.spool_time_constant_s == 0.0
    }

    /// Checks every field: finite and within its range.
    pub fn validate(&self) -> Result<(), SimError> {
        let lapse = self.thrust_mach_lapse;
        if !(lapse.is_finite() && (0.0..1.0).contains(&lapse)) {
            return Err(SimError::InvalidSetting {
                field: "truth.thrust_mach_lapse".into(),
                expected: "a lapse k_M in [0, 1) per unit Mach",
                value: lapse,
            });
        }
        if let Some(mach) = self.drag_rise_mach
            && !(mach > 0.0 && mach < 1.0)
        {
            return Err(SimError::InvalidSetting {
                field: "truth.drag_rise_mach".into(),
                expected: "a critical Mach number in (0, 1)",
                value: mach,
            });
        }
        non_negative("truth.drag_rise_factor", self.drag_rise_factor)?;
        non_negative("truth.spool_time_constant_s", self.spool_time_constant_s)
    }
}

/// What makes the simulated aircraft "realistic": its true parameters and its noise.
///
/// `truth` differs from the learner's nominal [`ModelParameters`] by drag, thrust and
/// fuel-flow factors, a mass offset, a temperature deviation and a wind field. It is the
/// **repetitive** disturbance (the `d_j` of paper Eq. (12)): identical every flight. `noise`
/// is the **non-repetitive** part, new every flight. A scenario whose `truth` equals the
/// nominal parameters flies the nominal model plus noise: the noise floor of a campaign.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scenario {
    /// The true aircraft's parameters, identical every flight.
    pub truth: ModelParameters,
    /// The trial-uncorrelated noise.
    pub noise: NoiseSettings,
}

impl Scenario {
    /// The nominal aircraft without noise.
    pub fn nominal() -> Self {
        Self::default()
    }

    /// Checks the true parameters and the noise settings.
    pub fn validate(&self) -> Result<(), SimError> {
        let p = &self.truth;
        positive("truth.drag_factor", p.drag_factor)?;
        positive("truth.thrust_factor", p.thrust_factor)?;
        non_negative("truth.fuel_flow_factor", p.fuel_flow_factor)?;
        finite("truth.mass_offset_kg", p.mass_offset_kg)?;
        finite("truth.isa_dev_k", p.isa_dev_k)?;
        // A route's legs are checked where it is built (`Course::route`).
        if let Course::Fixed(course_rad) = p.course {
            finite("truth.course", course_rad)?;
        }
        self.noise.validate()
    }
}

/// Checks a discretisation: a finite, positive sample time and at least one RK4 sub-step.
pub(crate) fn validate_discretization(disc: &Discretization) -> Result<(), SimError> {
    positive("disc.dt_s", disc.dt_s)?;
    if disc.substeps == 0 {
        return Err(SimError::InvalidSetting {
            field: "disc.substeps".into(),
            expected: "at least one RK4 sub-step per sample",
            value: 0.0,
        });
    }
    Ok(())
}

fn finite(field: &str, value: f64) -> Result<(), SimError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SimError::InvalidSetting { field: field.into(), expected: "a finite number", value })
    }
}

fn non_negative(field: &str, value: f64) -> Result<(), SimError> {
    // Written so that NaN fails too.
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SimError::InvalidSetting {
            field: field.into(),
            expected: "a finite, non-negative number",
            value,
        })
    }
}

fn positive(field: &str, value: f64) -> Result<(), SimError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SimError::InvalidSetting {
            field: field.into(),
            expected: "a finite, positive number",
            value,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(result: Result<(), SimError>) -> String {
        match result {
            Err(SimError::InvalidSetting { field, .. }) => field,
            other => panic!("expected an invalid setting, got {other:?}"),
        }
    }

    #[test]
    fn defaults_are_valid_and_noise_free() {
        assert_eq!(Scenario::nominal().validate(), Ok(()));
        assert_eq!(NoiseSettings::none().measurement_std, [0.0; 5]);
    }

    #[test]
    fn every_noise_field_is_named() {
        type Spoil = fn(&mut NoiseSettings);
        let cases: [(Spoil, &str); 7] = [
            (|n| n.gust_accel_std_m_s2 = -1.0, "noise.gust_accel_std_m_s2"),
            (|n| n.gust_turn_std_rad_s = f64::NAN, "noise.gust_turn_std_rad_s"),
            (|n| n.gust_time_constant_s = -0.5, "noise.gust_time_constant_s"),
            (|n| n.measurement_std[3] = -2.0, "noise.measurement_std[3] (h m)"),
            (|n| n.isa_dev_std_k = f64::INFINITY, "noise.isa_dev_std_k"),
            (|n| n.wind_scale_std = f64::NAN, "noise.wind_scale_std"),
            (|n| n.initial_state_std[4] = -1.0, "noise.initial_state_std[4] (m kg)"),
        ];
        for (spoil, name) in cases {
            let mut noise = NoiseSettings::none();
            spoil(&mut noise);
            assert_eq!(field_of(noise.validate()), name);
        }
    }

    #[test]
    fn truth_and_discretization_are_checked() {
        let mut scenario = Scenario::nominal();
        scenario.truth.thrust_factor = 0.0;
        assert_eq!(field_of(scenario.validate()), "truth.thrust_factor");
        scenario.truth.thrust_factor = 1.0;
        scenario.truth.isa_dev_k = f64::NAN;
        assert_eq!(field_of(scenario.validate()), "truth.isa_dev_k");
        assert_eq!(field_of(validate_discretization(&Discretization::new(-1.0))), "disc.dt_s");
        let disc = Discretization { dt_s: 1.0, substeps: 0 };
        assert_eq!(field_of(validate_discretization(&disc)), "disc.substeps");
    }

    #[test]
    fn every_effect_field_is_named() {
        assert_eq!(TruthEffects::none().validate(), Ok(()));
        assert!(TruthEffects::default().is_none());
        type Spoil = fn(&mut TruthEffects);
        let cases: [(Spoil, &str); 7] = [
            (|e| e.thrust_mach_lapse = 1.0, "truth.thrust_mach_lapse"),
            (|e| e.thrust_mach_lapse = -0.1, "truth.thrust_mach_lapse"),
            (|e| e.thrust_mach_lapse = f64::NAN, "truth.thrust_mach_lapse"),
            (|e| e.drag_rise_mach = Some(1.0), "truth.drag_rise_mach"),
            (|e| e.drag_rise_mach = Some(f64::NAN), "truth.drag_rise_mach"),
            (|e| e.drag_rise_factor = -1.0, "truth.drag_rise_factor"),
            (|e| e.spool_time_constant_s = f64::INFINITY, "truth.spool_time_constant_s"),
        ];
        for (spoil, name) in cases {
            let mut effects = TruthEffects::none();
            spoil(&mut effects);
            assert_eq!(field_of(effects.validate()), name);
        }
    }
}
