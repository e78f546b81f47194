//! The campaign file's TOML schema: the tables and keys as serde reads them, every value with
//! its span for the error reports, and the defaults of absent keys (`docs/campaigns.md`).

use serde::Deserialize;
use toml::Spanned;

/// An optional value with its place in the file.
pub(super) type Field<T> = Option<Spanned<T>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct Raw {
    pub(super) name: Spanned<String>,
    pub(super) seed: u64,
    pub(super) flights: Spanned<usize>,
    pub(super) procedure: Field<String>,
    /// When flight 1 passes its gate: a TOML offset date-time.
    pub(super) start_time: Field<toml::value::Datetime>,
    pub(super) departure_interval_s: Field<f64>,
    pub(super) reference: Spanned<RawReference>,
    /// The `[aircraft]` table, the planner configuration's type.
    pub(super) aircraft: Field<ilc_planner::AircraftTable>,
    pub(super) truth: Field<RawTruth>,
    pub(super) noise: Field<RawNoise>,
    pub(super) learning: Field<RawLearning>,
    pub(super) noise_floor: Field<RawNoiseFloor>,
    pub(super) flight: Field<RawFlight>,
    pub(super) hard_limits: Field<RawHardLimits>,
    pub(super) drift: Field<RawDrift>,
    pub(super) stream: Field<RawStream>,
}

/// `[stream]`: a departure stream, each flight a new aircraft of its own mass (kg) and truth.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStream {
    pub(super) mass_kg: Field<[Spanned<f64>; 2]>,
    pub(super) masses_kg: Field<Vec<Spanned<f64>>>,
    pub(super) thrust_factor_std: Field<f64>,
    pub(super) drag_factor_std: Field<f64>,
    pub(super) load_sheet_error_kg: Field<f64>,
    pub(super) learners: Field<Vec<Spanned<String>>>,
    pub(super) transfer: Field<RawTransfer>,
    /// The BADA code of each flight's aircraft: `aircraft.code` or a `[[stream.types]]`'s.
    pub(super) codes: Field<Vec<Spanned<String>>>,
    pub(super) types: Field<Vec<Spanned<RawStreamType>>>,
}

/// `[[stream.types]]`: a type of a mixed stream other than the campaign's `[aircraft]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStreamType {
    pub(super) code: Spanned<String>,
    pub(super) bada_dir: Field<String>,
    pub(super) plan: Field<String>,
    pub(super) mass_kg: Field<[Spanned<f64>; 2]>,
}

/// `[stream.transfer]`: the transfer learner's filters (standard deviations, SI but the
/// factors, which are relative).
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTransfer {
    pub(super) wind_std_m_s: Field<f64>,
    pub(super) wind_drift_m_s: Field<f64>,
    pub(super) temperature_std_k: Field<f64>,
    pub(super) temperature_drift_k: Field<f64>,
    pub(super) factor_std: Field<f64>,
    pub(super) aircraft_factor_std: Field<f64>,
    pub(super) type_correlation: Field<f64>,
}

/// `[drift]`: the random walk of the repetitive truth over flights (ilc-sim's
/// `DriftSettings`), per flight; the wind direction in degrees, the unit it is quoted in.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDrift {
    pub(super) wind_scale_std: Field<f64>,
    pub(super) wind_scale_trend: Field<f64>,
    pub(super) wind_direction_std_deg: Field<f64>,
    pub(super) wind_direction_trend_deg: Field<f64>,
    pub(super) isa_dev_std_k: Field<f64>,
    pub(super) isa_dev_trend_k: Field<f64>,
}

/// `[hard_limits]`: where the simulated aircraft has left its flight envelope and the flight
/// stops (ilc-sim's `HardLimits`): SI, except the dive speed margin in kt and the path
/// angle in degrees, the units they are quoted in.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawHardLimits {
    pub(super) stall_speed_factor: Field<f64>,
    pub(super) dive_cas_margin_kt: Field<f64>,
    pub(super) dive_mach_margin: Field<f64>,
    pub(super) altitude_floor_m: Field<f64>,
    pub(super) altitude_ceiling_margin_m: Field<f64>,
    pub(super) path_angle_max_deg: Field<f64>,
    pub(super) off: Field<Vec<Spanned<String>>>,
}

/// The names of the hard limits in `hard_limits.off`.
pub(super) const HARD_LIMIT_NAMES: [&str; 6] =
    ["stall", "dive_cas", "dive_mach", "altitude_floor", "altitude_ceiling", "path_angle"];

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFlight {
    pub(super) mode: Field<String>,
    pub(super) tracking_q: Field<[Spanned<f64>; 5]>,
    pub(super) tracking_r: Field<[Spanned<f64>; 2]>,
    pub(super) on_failure: Field<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawReference {
    pub(super) file: Field<String>,
    pub(super) plan: Field<String>,
    pub(super) schedule: Field<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWindRow {
    pub(super) alt_m: Spanned<f64>,
    pub(super) speed_kt: Spanned<f64>,
    pub(super) from_deg: Spanned<f64>,
}

/// The true aircraft; an absent key is the nominal aircraft's value in a calm ISA atmosphere.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTruth {
    pub(super) drag_factor: Field<f64>,
    pub(super) thrust_factor: Field<f64>,
    pub(super) mass_offset_kg: Field<f64>,
    pub(super) fuel_flow_factor: Field<f64>,
    pub(super) isa_dev_k: Field<f64>,
    pub(super) course_deg: Field<f64>,
    pub(super) wind: Field<Vec<Spanned<RawWindRow>>>,
    /// A factor on every wind vector of `wind` (so that a sweep can vary the wind speed).
    pub(super) wind_scale: Field<f64>,
    /// The effects the nominal model lacks (ilc-sim's `TruthEffects`); absent is off.
    pub(super) thrust_mach_lapse: Field<f64>,
    pub(super) drag_rise_mach: Field<f64>,
    pub(super) drag_rise_factor: Field<f64>,
    pub(super) spool_time_constant_s: Field<f64>,
    /// `[truth.aircraft]`: the BADA 3 data set the true aircraft flies, when it is not the
    /// learner's `[aircraft]`.
    pub(super) aircraft: Field<ilc_planner::AircraftTable>,
    /// `[truth.weather]`: a weather file the true aircraft flies through, instead of `wind`.
    pub(super) weather: Field<RawWeather>,
}

/// `[truth.weather]` or `[learning.weather]`: a GRIB2 file or a table in openap-top's
/// convention.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWeather {
    pub(super) file: Spanned<String>,
    pub(super) format: Field<String>,
}

/// The noise; an absent key is zero.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawNoise {
    pub(super) gust_accel_std_m_s2: Field<f64>,
    pub(super) gust_turn_std_rad_s: Field<f64>,
    pub(super) gust_time_constant_s: Field<f64>,
    pub(super) measurement_std: Field<[Spanned<f64>; 5]>,
    pub(super) isa_dev_std_k: Field<f64>,
    pub(super) wind_scale_std: Field<f64>,
    pub(super) initial_state_std: Field<[Spanned<f64>; 5]>,
    pub(super) temperature_std_k: Field<f64>,
    pub(super) wind_std_m_s: Field<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLearning {
    pub(super) norm: Field<String>,
    pub(super) alpha: Field<f64>,
    pub(super) difference: Field<String>,
    pub(super) formulation: Field<String>,
    pub(super) state_scale: Field<[Spanned<f64>; 5]>,
    pub(super) state_weight: Field<[Spanned<f64>; 5]>,
    pub(super) input_scale: Field<[Spanned<f64>; 2]>,
    pub(super) p0_std: Field<[Spanned<f64>; 5]>,
    pub(super) omega_std: Field<[Spanned<f64>; 5]>,
    pub(super) kalman_measurement_std: Field<[Spanned<f64>; 5]>,
    pub(super) omega_schedule_ratio: Field<f64>,
    pub(super) omega_schedule_floor: Field<f64>,
    pub(super) initial_deviation: Field<String>,
    pub(super) measured_input: Field<String>,
    pub(super) model_error: Field<f64>,
    pub(super) thrust_effectiveness: Field<String>,
    pub(super) linearization: Field<String>,
    pub(super) air_temperature: Field<String>,
    pub(super) thrust_limit: Field<String>,
    pub(super) temperature_std_k: Field<[Spanned<f64>; 3]>,
    pub(super) speed_margin_sigma: Field<f64>,
    pub(super) speed_margin_spread: Field<String>,
    pub(super) speed_margin_prior_flights: Field<f64>,
    pub(super) measurement_cutoff_s: Field<f64>,
    pub(super) measurement_smoothing: Field<String>,
    /// `[learning.weather]`: the learner's forecast, a weather file its model and the
    /// reference's plan fly through.
    pub(super) weather: Field<RawWeather>,
}

/// The learning defaults (`docs/campaigns.md`).
pub(super) const DEFAULT_STATE_SCALE: [f64; 5] = [1.0, 0.01, 100.0, 10.0, 10.0];
pub(super) const DEFAULT_STATE_WEIGHT: [f64; 5] = [1.0, 1.0, 1.0, 1.0, 0.0];
pub(super) const DEFAULT_INPUT_SCALE: [f64; 2] = [10_000.0, 0.01];
pub(super) const DEFAULT_P0_STD: [f64; 5] = [5.0, 0.02, 500.0, 200.0, 200.0];
pub(super) const DEFAULT_OMEGA_STD: [f64; 5] = [0.5, 0.002, 50.0, 20.0, 20.0];
pub(super) const DEFAULT_KALMAN_MEASUREMENT_STD: [f64; 5] = [0.3, 0.001, 10.0, 5.0, 10.0];
/// `nu0` of the pooled speed margin: the learner's own spread counts as one flight.
pub(super) const DEFAULT_SPEED_MARGIN_PRIOR_FLIGHTS: f64 = 1.0;
/// `nu0` in reference mode: a tenth of a flight. The filter's `M` is the feedforward
/// tuning, and the tracking controller takes out most of the gusts it stands for (the
/// flights' spread 0.2-0.4 of the filter's on cold-heavy-, default- and wind-reference), so
/// after the first flight with a prediction the margin follows the flights.
pub(super) const DEFAULT_SPEED_MARGIN_PRIOR_FLIGHTS_REFERENCE: f64 = 0.1;
/// `P0`, `Omega`, `M` of the learned temperature offset, K: a first guess that may be a
/// cold or a hot day off ISA, a drift of a morning's warming (1-2 K an hour) over flights
/// minutes apart, and a flight's own variation with the sensor's error.
pub(super) const DEFAULT_TEMPERATURE_STD_K: [f64; 3] = [10.0, 0.1, 1.0];
/// The margin on `V_MO` and `M_MO` in standard deviations of the prediction's error: a normal
/// error exceeds it with the one-sided probability 2.3 % (the measured trade of 1, 2 and 3 is
/// in `docs/campaigns.md`, *Learning at the limits*).
pub(super) const DEFAULT_SPEED_MARGIN_SIGMA: f64 = 2.0;
/// The cutoff period of the measurement's smoother, s: the longest that leaves the learning
/// without noise as it was (the default campaign's flight 10 without noise: 9.18 unsmoothed,
/// 9.20 at 20 s, 10.03 at 40 s), while the sensors' noise is white from sample to sample;
/// the measurements are in `docs/campaigns.md`, *Flyable inputs*.
pub(super) const DEFAULT_MEASUREMENT_CUTOFF_S: f64 = 20.0;
/// Noise-floor flights when `noise_floor.flights` is absent.
pub(super) const DEFAULT_NOISE_FLOOR_FLIGHTS: usize = 5;

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawNoiseFloor {
    pub(super) flights: Field<usize>,
}
