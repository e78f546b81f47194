//! Drift of the repetitive disturbance between flights: the wind speed, the wind direction
//! and the temperature deviation each follow a random walk over flights, with an optional
//! linear trend. Unlike the per-flight noise, a drift persists: flight `j` starts from where
//! flight `j - 1` drifted to (the random-walk `d_j = d_{j-1} + w_j` of paper Eq. (13)).

use crate::SimError;
use crate::noise::standard_normal;
use crate::seed::{Source, flight_seed, source_rng};

/// How the repetitive truth drifts from one flight to the next. Every field is per flight;
/// all zero (the default) is no drift.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DriftSettings {
    /// Standard deviation of the step of the wind-speed factor, per flight (dimensionless:
    /// 0.05 moves the wind by about 5 % of the scenario's from one flight to the next).
    pub wind_scale_std: f64,
    /// Trend of the wind-speed factor, per flight.
    pub wind_scale_trend: f64,
    /// Standard deviation of the step of the wind direction, rad per flight.
    pub wind_direction_std_rad: f64,
    /// Trend of the wind direction, rad per flight (positive veers: the wind comes from
    /// further clockwise).
    pub wind_direction_trend_rad: f64,
    /// Standard deviation of the step of the temperature deviation, K per flight.
    pub isa_dev_std_k: f64,
    /// Trend of the temperature deviation, K per flight.
    pub isa_dev_trend_k: f64,
}

/// Where the repetitive truth of one flight has drifted to, relative to the scenario's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlightDrift {
    /// Factor on the scenario's wind speed (before the flight's own variation).
    pub wind_scale: f64,
    /// Rotation of the scenario's wind direction, rad (positive veers).
    pub wind_direction_rad: f64,
    /// Added to the scenario's temperature deviation, K.
    pub isa_dev_k: f64,
    /// Where the flight starts on the time axis of a wind that changes with time (a weather
    /// file's), s: its departure after the first flight's. The random walk leaves it at 0;
    /// the campaign sets each flight's.
    pub start_s: f64,
}

impl FlightDrift {
    /// No drift: the scenario's truth itself.
    pub const NONE: Self =
        Self { wind_scale: 1.0, wind_direction_rad: 0.0, isa_dev_k: 0.0, start_s: 0.0 };
}

impl DriftSettings {
    /// Checks every field: standard deviations finite and non-negative, trends finite.
    pub fn validate(&self) -> Result<(), SimError> {
        let fields = [
            ("drift.wind_scale_std", self.wind_scale_std, true),
            ("drift.wind_scale_trend", self.wind_scale_trend, false),
            ("drift.wind_direction_std_rad", self.wind_direction_std_rad, true),
            ("drift.wind_direction_trend_rad", self.wind_direction_trend_rad, false),
            ("drift.isa_dev_std_k", self.isa_dev_std_k, true),
            ("drift.isa_dev_trend_k", self.isa_dev_trend_k, false),
        ];
        for (field, value, non_negative) in fields {
            let ok = value.is_finite() && (!non_negative || value >= 0.0);
            if !ok {
                return Err(SimError::InvalidSetting {
                    field: field.into(),
                    expected: if non_negative {
                        "a finite, non-negative number"
                    } else {
                        "a finite number"
                    },
                    value,
                });
            }
        }
        Ok(())
    }

    /// Whether the truth does not drift at all (every standard deviation and trend 0), so
    /// that every flight meets the scenario's truth itself.
    pub fn is_none(&self) -> bool {
        [
            self.wind_scale_std,
            self.wind_scale_trend,
            self.wind_direction_std_rad,
            self.wind_direction_trend_rad,
            self.isa_dev_std_k,
            self.isa_dev_trend_k,
        ]
        .iter()
        .all(|v| *v == 0.0)
    }

    /// The drift of flight `j` (1-based) of the campaign with seed `campaign_seed`: none at
    /// flight 1, then the sum over flights `i = 2..=j` of `trend + std w_i`, each `w_i` a
    /// standard normal draw of flight `i`'s own generator. So a flight's drift depends on
    /// the campaign seed and its index alone (a resumed campaign drifts as an uninterrupted
    /// one), and not on the per-flight noise, which keeps its own draws.
    pub fn at(&self, campaign_seed: u64, j: usize) -> FlightDrift {
        let mut drift = FlightDrift::NONE;
        for i in 2..=j {
            let mut rng = source_rng(flight_seed(campaign_seed, i), Source::Drift);
            drift.wind_scale +=
                self.wind_scale_trend + self.wind_scale_std * standard_normal(&mut rng);
            drift.wind_direction_rad += self.wind_direction_trend_rad
                + self.wind_direction_std_rad * standard_normal(&mut rng);
            drift.isa_dev_k +=
                self.isa_dev_trend_k + self.isa_dev_std_k * standard_normal(&mut rng);
        }
        drift
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_flight_does_not_drift_and_the_walk_accumulates_its_steps() {
        let settings = DriftSettings {
            wind_scale_std: 0.05,
            wind_scale_trend: 0.01,
            wind_direction_std_rad: 0.02,
            wind_direction_trend_rad: 0.0,
            isa_dev_std_k: 0.3,
            isa_dev_trend_k: -0.1,
        };
        assert_eq!(settings.at(7, 1), FlightDrift::NONE);
        assert_eq!(settings.at(7, 0), FlightDrift::NONE);
        // Each step is drawn from its own flight's generator: the drift at j + 1 is the
        // drift at j plus one step, whatever came before.
        for j in 1..20 {
            let (a, b) = (settings.at(7, j), settings.at(7, j + 1));
            let mut rng = source_rng(flight_seed(7, j + 1), Source::Drift);
            let (w1, w2, w3) =
                (standard_normal(&mut rng), standard_normal(&mut rng), standard_normal(&mut rng));
            assert_eq!(b.wind_scale, a.wind_scale + (0.01 + 0.05 * w1));
            assert_eq!(b.wind_direction_rad, a.wind_direction_rad + (0.0 + 0.02 * w2));
            assert_eq!(b.isa_dev_k, a.isa_dev_k + (-0.1 + 0.3 * w3));
        }
        // Another campaign seed walks elsewhere; no drift settings never move.
        assert_ne!(settings.at(8, 10), settings.at(7, 10));
        assert_eq!(DriftSettings::default().at(7, 10), FlightDrift::NONE);
    }

    #[test]
    fn a_pure_trend_is_linear_in_the_flight_index() {
        let settings =
            DriftSettings { isa_dev_trend_k: 0.25, wind_scale_trend: -0.02, ..Default::default() };
        let d = settings.at(1, 9);
        assert!((d.isa_dev_k - 2.0).abs() < 1e-12 && (d.wind_scale - 0.84).abs() < 1e-12, "{d:?}");
    }

    #[test]
    fn negative_or_non_finite_settings_are_rejected() {
        let bad = DriftSettings { isa_dev_std_k: -1.0, ..Default::default() };
        assert!(bad.validate().is_err());
        let bad = DriftSettings { wind_scale_trend: f64::NAN, ..Default::default() };
        assert!(bad.validate().is_err());
        assert!(DriftSettings::default().validate().is_ok());
    }
}
