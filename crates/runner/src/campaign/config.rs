//! The campaign file (TOML): reference, true aircraft, noise, learning settings, flights.
//! Every key is documented in `docs/campaigns.md`.

use anyhow::{Context, Result, bail};
use ilc_atmosphere::units::{DEG_RAD, KT_M_S};
use ilc_atmosphere::wind::{ProfileRow, WindModel, WindProfile};
use ilc_dynamics::ModelParameters;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    name: String,
    seed: u64,
    flights: usize,
    procedure: Option<String>,
    reference: RawReference,
    #[serde(default)]
    aircraft: RawAircraft,
    #[serde(default)]
    truth: RawTruth,
    #[serde(default)]
    noise: RawNoise,
    #[serde(default)]
    learning: RawLearning,
    #[serde(default)]
    noise_floor: RawNoiseFloor,
    #[serde(default)]
    flight: RawFlight,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawFlight {
    mode: String,
    tracking_q: [f64; 5],
    tracking_r: [f64; 2],
}

impl Default for RawFlight {
    fn default() -> Self {
        Self {
            mode: "feedforward".into(),
            tracking_q: DEFAULT_TRACKING_Q,
            tracking_r: DEFAULT_TRACKING_R,
        }
    }
}

/// Default LQR state weights of the tracking controller, per `(V, gamma, x, h, m)` in 1/SI^2:
/// speed to about 1 m/s, path angle to 0.01 rad, altitude to 10 m, the along-track position
/// barely (1 km) and the mass not at all.
pub const DEFAULT_TRACKING_Q: [f64; 5] = [1.0, 1e4, 1e-6, 1e-2, 0.0];
/// Default LQR input weights, per `(T, C_L)`: thrust in units of 10 kN, `C_L` of 0.01.
pub const DEFAULT_TRACKING_R: [f64; 2] = [1e-8, 1e4];

/// How the aircraft flies the learner's output.
#[derive(Clone, Debug, PartialEq)]
pub enum FlightMode {
    /// The input `u* + u~_j` open loop (the paper's Figs. 3-5).
    Feedforward,
    /// The aircraft's own time-varying LQR (weights `q`, `r`, designed on the nominal
    /// linearised model) tracks the reference `x* + r~_j`; the learner updates `r~`.
    Reference {
        /// State weights.
        q: [f64; 5],
        /// Input weights.
        r: [f64; 2],
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReference {
    file: Option<String>,
    plan: Option<String>,
    schedule: Option<String>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawAircraft {
    bada_dir: Option<String>,
    code: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWindRow {
    alt_m: f64,
    speed_kt: f64,
    from_deg: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawTruth {
    drag_factor: f64,
    thrust_factor: f64,
    mass_offset_kg: f64,
    fuel_flow_factor: f64,
    isa_dev_k: f64,
    course_deg: f64,
    wind: Vec<RawWindRow>,
}

impl Default for RawTruth {
    /// The nominal aircraft in a calm ISA atmosphere.
    fn default() -> Self {
        let nominal = ModelParameters::nominal();
        Self {
            drag_factor: nominal.drag_factor,
            thrust_factor: nominal.thrust_factor,
            mass_offset_kg: nominal.mass_offset_kg,
            fuel_flow_factor: nominal.fuel_flow_factor,
            isa_dev_k: nominal.isa_dev_k,
            course_deg: nominal.course_rad / DEG_RAD,
            wind: Vec::new(),
        }
    }
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
struct RawNoise {
    gust_accel_std_m_s2: f64,
    gust_turn_std_rad_s: f64,
    gust_time_constant_s: f64,
    measurement_std: [f64; 5],
    isa_dev_std_k: f64,
    wind_scale_std: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawLearning {
    norm: String,
    alpha: f64,
    difference: String,
    formulation: String,
    state_scale: [f64; 5],
    state_weight: [f64; 5],
    input_scale: [f64; 2],
    p0_std: [f64; 5],
    omega_std: [f64; 5],
    kalman_measurement_std: [f64; 5],
}

impl Default for RawLearning {
    fn default() -> Self {
        Self {
            norm: "l2".into(),
            alpha: 0.0,
            difference: "first".into(),
            formulation: "sparse".into(),
            state_scale: [1.0, 0.01, 100.0, 10.0, 10.0],
            state_weight: [1.0, 1.0, 1.0, 1.0, 0.0],
            input_scale: [10_000.0, 0.01],
            p0_std: [5.0, 0.02, 500.0, 200.0, 200.0],
            omega_std: [0.5, 0.002, 50.0, 20.0, 20.0],
            kalman_measurement_std: [0.3, 0.001, 10.0, 5.0, 10.0],
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawNoiseFloor {
    flights: usize,
}

impl Default for RawNoiseFloor {
    fn default() -> Self {
        Self { flights: 5 }
    }
}

/// A validated campaign (SI).
#[derive(Clone, Debug)]
pub struct CampaignConfig {
    /// Campaign name (the default output directory's name).
    pub name: String,
    /// The campaign seed; each flight's seed derives from it.
    pub seed: u64,
    /// Flights to fly and learn from.
    pub flights: usize,
    /// Where the reference comes from.
    pub reference: ReferenceSource,
    /// The procedure whose waypoints give the 4-D time errors, if any.
    pub procedure_file: Option<PathBuf>,
    /// A BADA 3 directory, or the bundled open A320.
    pub bada_dir: Option<PathBuf>,
    /// The aircraft code.
    pub aircraft_code: String,
    /// The true aircraft's parameters: the repetitive disturbance.
    pub truth: ModelParameters,
    /// The non-repetitive noise.
    pub noise: ilc_sim::NoiseSettings,
    /// Learning settings.
    pub learning: Learning,
    /// Flights of the nominal aircraft under noise alone that give the noise floor.
    pub noise_floor_flights: usize,
    /// How the aircraft flies.
    pub mode: FlightMode,
}

/// The source of the planned reference.
#[derive(Clone, Debug, PartialEq)]
pub enum ReferenceSource {
    /// A reference JSON written by `ilc plan` or `cargo xtask fixtures`.
    File(PathBuf),
    /// A planner configuration, planned when the campaign starts.
    Plan(PathBuf),
    /// A planner configuration whose aircraft flies its APF climb schedule (at the
    /// configuration's thrust fraction) from its initial state to its cruise altitude.
    Schedule(PathBuf),
}

impl std::fmt::Display for ReferenceSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::File(path) => write!(f, "file {}", path.display()),
            Self::Plan(path) => write!(f, "plan {}", path.display()),
            Self::Schedule(path) => write!(f, "schedule {}", path.display()),
        }
    }
}

/// The learner's settings.
#[derive(Clone, Debug)]
pub struct Learning {
    /// The input update's settings.
    pub update: ilc_update::UpdateSettings,
    /// Characteristic magnitudes of `V, gamma, x, h, m` (Eq. (18)).
    pub state_scale: [f64; 5],
    /// Weights of the states in the cost and in e_w (Eq. (24)).
    pub state_weight: [f64; 5],
    /// Characteristic magnitudes of `T, C_L`.
    pub input_scale: [f64; 2],
    /// Kalman `P0`, `Omega`, `M` standard deviations per state.
    pub p0_std: [f64; 5],
    /// See `p0_std`.
    pub omega_std: [f64; 5],
    /// See `p0_std`.
    pub kalman_measurement_std: [f64; 5],
}

fn check(
    ok: bool,
    file: &str,
    key: &str,
    value: impl std::fmt::Display,
    expected: &str,
) -> Result<()> {
    if !ok {
        bail!("{file}: {key} = {value}: expected {expected}");
    }
    Ok(())
}

fn finite_nonnegative(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite() && *v >= 0.0)
}

fn positive(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite() && *v > 0.0)
}

impl CampaignConfig {
    /// Reads and validates a campaign file; paths in it are relative to it.
    pub fn load(path: &Path) -> Result<Self> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{file}: cannot read the campaign"))?;
        let raw: Raw = toml::from_str(&text).map_err(|e| anyhow::anyhow!("{file}: {e}"))?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let f = file.as_str();
        check(raw.flights > 0, f, "flights", raw.flights, "at least one flight")?;
        let t = &raw.truth;
        for (key, value) in [
            ("truth.drag_factor", t.drag_factor),
            ("truth.thrust_factor", t.thrust_factor),
            ("truth.fuel_flow_factor", t.fuel_flow_factor),
        ] {
            check(
                value.is_finite() && value > 0.5 && value < 2.0,
                f,
                key,
                value,
                "a factor in (0.5, 2)",
            )?;
        }
        check(t.isa_dev_k.abs() < 40.0, f, "truth.isa_dev_k", t.isa_dev_k, "|dT| < 40 K")?;
        check(
            t.mass_offset_kg.is_finite(),
            f,
            "truth.mass_offset_kg",
            t.mass_offset_kg,
            "a number",
        )?;
        let wind = if t.wind.is_empty() {
            WindModel::default()
        } else {
            let rows: Vec<ProfileRow> = t
                .wind
                .iter()
                .map(|r| ProfileRow {
                    alt_m: r.alt_m,
                    speed_m_s: r.speed_kt * KT_M_S,
                    from_direction_rad: r.from_deg * DEG_RAD,
                })
                .collect();
            WindModel::Profile(
                WindProfile::new(&rows).map_err(|e| anyhow::anyhow!("{file}: truth.wind: {e}"))?,
            )
        };
        let truth = ModelParameters {
            drag_factor: t.drag_factor,
            thrust_factor: t.thrust_factor,
            mass_offset_kg: t.mass_offset_kg,
            fuel_flow_factor: t.fuel_flow_factor,
            isa_dev_k: t.isa_dev_k,
            wind,
            course_rad: t.course_deg * DEG_RAD,
        };
        let n = &raw.noise;
        for (key, values) in [
            ("noise.gust_accel_std_m_s2", &[n.gust_accel_std_m_s2][..]),
            ("noise.gust_turn_std_rad_s", &[n.gust_turn_std_rad_s][..]),
            ("noise.gust_time_constant_s", &[n.gust_time_constant_s][..]),
            ("noise.measurement_std", &n.measurement_std[..]),
            ("noise.isa_dev_std_k", &[n.isa_dev_std_k][..]),
            ("noise.wind_scale_std", &[n.wind_scale_std][..]),
        ] {
            check(finite_nonnegative(values), f, key, format!("{values:?}"), "numbers >= 0")?;
        }
        let noise = ilc_sim::NoiseSettings {
            gust_accel_std_m_s2: n.gust_accel_std_m_s2,
            gust_turn_std_rad_s: n.gust_turn_std_rad_s,
            gust_time_constant_s: n.gust_time_constant_s,
            measurement_std: n.measurement_std,
            isa_dev_std_k: n.isa_dev_std_k,
            wind_scale_std: n.wind_scale_std,
        };
        let l = &raw.learning;
        let norm = match l.norm.as_str() {
            "l1" => ilc_update::Norm::L1,
            "l2" => ilc_update::Norm::L2,
            "linf" => ilc_update::Norm::Linf,
            other => {
                bail!("{file}: learning.norm = {other:?}: expected \"l1\", \"l2\" or \"linf\"")
            }
        };
        let difference = match l.difference.as_str() {
            "identity" => ilc_update::Difference::Identity,
            "first" => ilc_update::Difference::First,
            "second" => ilc_update::Difference::Second,
            other => bail!(
                "{file}: learning.difference = {other:?}: expected \"identity\", \"first\" or \"second\""
            ),
        };
        let formulation = match l.formulation.as_str() {
            "sparse" => ilc_update::Formulation::Sparse,
            "condensed" => ilc_update::Formulation::Condensed,
            other => {
                bail!(
                    "{file}: learning.formulation = {other:?}: expected \"sparse\" or \"condensed\""
                )
            }
        };
        check(
            l.alpha.is_finite() && l.alpha >= 0.0,
            f,
            "learning.alpha",
            l.alpha,
            "a number >= 0",
        )?;
        for (key, values) in [
            ("learning.state_scale", &l.state_scale[..]),
            ("learning.input_scale", &l.input_scale[..]),
            ("learning.p0_std", &l.p0_std[..]),
            ("learning.omega_std", &l.omega_std[..]),
            ("learning.kalman_measurement_std", &l.kalman_measurement_std[..]),
        ] {
            check(positive(values), f, key, format!("{values:?}"), "positive numbers")?;
        }
        check(
            finite_nonnegative(&l.state_weight),
            f,
            "learning.state_weight",
            format!("{:?}", l.state_weight),
            "numbers >= 0",
        )?;
        let update = ilc_update::UpdateSettings {
            norm,
            alpha: l.alpha,
            difference,
            formulation,
            ..ilc_update::UpdateSettings::default()
        };
        let fl = &raw.flight;
        let mode = match fl.mode.as_str() {
            "feedforward" => FlightMode::Feedforward,
            "reference" => {
                check(
                    finite_nonnegative(&fl.tracking_q),
                    f,
                    "flight.tracking_q",
                    format!("{:?}", fl.tracking_q),
                    "numbers >= 0",
                )?;
                check(
                    positive(&fl.tracking_r),
                    f,
                    "flight.tracking_r",
                    format!("{:?}", fl.tracking_r),
                    "positive numbers",
                )?;
                FlightMode::Reference { q: fl.tracking_q, r: fl.tracking_r }
            }
            other => {
                bail!("{file}: flight.mode = {other:?}: expected \"feedforward\" or \"reference\"")
            }
        };
        Ok(Self {
            mode,
            name: raw.name,
            seed: raw.seed,
            flights: raw.flights,
            reference: match (raw.reference.file, raw.reference.plan, raw.reference.schedule) {
                (Some(file), None, None) => ReferenceSource::File(base.join(file)),
                (None, Some(plan), None) => ReferenceSource::Plan(base.join(plan)),
                (None, None, Some(plan)) => ReferenceSource::Schedule(base.join(plan)),
                _ => bail!(
                    "{file}: [reference]: expected exactly one of `file` (a reference JSON), \
                     `plan` (a planner configuration, planned) and `schedule` (a planner \
                     configuration, flown by the APF schedule)"
                ),
            },
            procedure_file: raw.procedure.map(|p| base.join(p)),
            bada_dir: raw.aircraft.bada_dir.map(|d| base.join(d)),
            aircraft_code: raw.aircraft.code.unwrap_or_else(|| "A320".into()),
            truth,
            noise,
            learning: Learning {
                update,
                state_scale: l.state_scale,
                state_weight: l.state_weight,
                input_scale: l.input_scale,
                p0_std: l.p0_std,
                omega_std: l.omega_std,
                kalman_measurement_std: l.kalman_measurement_std,
            },
            noise_floor_flights: raw.noise_floor.flights,
        })
    }
}
