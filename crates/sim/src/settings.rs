//! The scenario of a campaign: the true aircraft's parameters (the repetitive disturbance)
//! and the settings of the trial-uncorrelated noise, with their validation.

use crate::SimError;
use ilc_dynamics::{Discretization, ModelParameters};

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
        Ok(())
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
        finite("truth.course_rad", p.course_rad)?;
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
        let cases: [(Spoil, &str); 6] = [
            (|n| n.gust_accel_std_m_s2 = -1.0, "noise.gust_accel_std_m_s2"),
            (|n| n.gust_turn_std_rad_s = f64::NAN, "noise.gust_turn_std_rad_s"),
            (|n| n.gust_time_constant_s = -0.5, "noise.gust_time_constant_s"),
            (|n| n.measurement_std[3] = -2.0, "noise.measurement_std[3] (h m)"),
            (|n| n.isa_dev_std_k = f64::INFINITY, "noise.isa_dev_std_k"),
            (|n| n.wind_scale_std = f64::NAN, "noise.wind_scale_std"),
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
}
