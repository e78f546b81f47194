//! A climb flown by the total-energy model under the APF speed schedule at maximum climb
//! thrust: the standard BADA way to predict a climb, used to check a data set against the
//! climb figures of the real aircraft and as a feasible first reference.

use crate::aircraft::Aircraft;
use crate::apf::MassClass;
use crate::performance::SpeedMode;
use ilc_atmosphere::speed;
use thiserror::Error;

/// What to fly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClimbSettings {
    /// Initial pressure altitude, m.
    pub from_alt_m: f64,
    /// Final pressure altitude, m.
    pub to_alt_m: f64,
    /// Initial mass, kg.
    pub mass_kg: f64,
    /// Temperature deviation from ISA, K.
    pub isa_dev_k: f64,
    /// Integration step, s.
    pub dt_s: f64,
    /// APF mass class of the speed schedule.
    pub mass_class: MassClass,
}

impl ClimbSettings {
    /// A climb between two altitudes at a mass, ISA, 1 s steps, average-mass schedule.
    pub fn new(from_alt_m: f64, to_alt_m: f64, mass_kg: f64) -> Self {
        Self {
            from_alt_m,
            to_alt_m,
            mass_kg,
            isa_dev_k: 0.0,
            dt_s: 1.0,
            mass_class: MassClass::Average,
        }
    }
}

/// One sample of the climb.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClimbSample {
    /// Time since the start, s.
    pub time_s: f64,
    /// Pressure altitude, m.
    pub alt_m: f64,
    /// Horizontal distance flown through the air (no wind), m.
    pub distance_m: f64,
    /// True airspeed, m/s.
    pub tas_m_s: f64,
    /// Calibrated airspeed, m/s.
    pub cas_m_s: f64,
    /// Mach number.
    pub mach: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Thrust, N.
    pub thrust_n: f64,
    /// Drag, N.
    pub drag_n: f64,
    /// Fuel flow, kg/s.
    pub fuel_flow_kg_s: f64,
    /// Rate of climb, m/s.
    pub rocd_m_s: f64,
    /// How the speed evolves over the step that starts here.
    pub mode: SpeedMode,
}

/// A flown climb.
#[derive(Clone, Debug, PartialEq)]
pub struct ClimbProfile {
    /// Samples from the initial to the final altitude (the last one exactly at it).
    pub samples: Vec<ClimbSample>,
}

/// Why a climb could not be flown.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum ClimbError {
    /// The settings are not usable.
    #[error("climb settings: {0}")]
    Settings(String),
    /// The aircraft cannot climb any more (thrust below drag) before the final altitude.
    #[error(
        "the aircraft cannot climb at {alt_m:.0} m (rate {rocd_m_s:.3} m/s) before reaching {to_alt_m:.0} m"
    )]
    CannotClimb {
        /// Where it stalled in altitude, m.
        alt_m: f64,
        /// The rate there, m/s.
        rocd_m_s: f64,
        /// The final altitude asked for, m.
        to_alt_m: f64,
    },
}

/// Relative speed gap below which the schedule counts as reached.
const SPEED_TOLERANCE: f64 = 1e-9;
/// Climbs longer than this are stopped as unable to climb.
const MAX_CLIMB_TIME_S: f64 = 4.0 * 3600.0;

impl ClimbProfile {
    /// The last sample.
    pub fn last(&self) -> &ClimbSample {
        // A profile always holds the initial sample.
        &self.samples[self.samples.len() - 1]
    }

    /// Duration of the climb, s.
    pub fn duration_s(&self) -> f64 {
        self.last().time_s - self.samples[0].time_s
    }

    /// Fuel burned, kg.
    pub fn fuel_burned_kg(&self) -> f64 {
        self.samples[0].mass_kg - self.last().mass_kg
    }

    /// Horizontal distance, m.
    pub fn distance_m(&self) -> f64 {
        self.last().distance_m - self.samples[0].distance_m
    }

    /// Time at which the climb passes a pressure altitude (linear between samples), s.
    pub fn time_at_altitude(&self, alt_m: f64) -> Option<f64> {
        self.samples.windows(2).find_map(|w| {
            let (a, b) = (&w[0], &w[1]);
            (a.alt_m <= alt_m && alt_m <= b.alt_m && b.alt_m > a.alt_m)
                .then(|| a.time_s + (alt_m - a.alt_m) / (b.alt_m - a.alt_m) * (b.time_s - a.time_s))
        })
    }

    /// Mean vertical rate between two altitudes (altitude gained over time taken), m/s.
    pub fn mean_rate_between(&self, low_m: f64, high_m: f64) -> Option<f64> {
        let t0 = self.time_at_altitude(low_m)?;
        let t1 = self.time_at_altitude(high_m)?;
        (t1 > t0).then(|| (high_m - low_m) / (t1 - t0))
    }

    /// The altitude where the constant-CAS climb at `V_cl,2` starts: the first sample above
    /// 10 000 ft flown at constant CAS (after the acceleration from the low-altitude speed).
    pub fn constant_cas_start_m(&self) -> Option<f64> {
        self.samples
            .iter()
            .find(|s| {
                s.alt_m >= crate::performance::SPEED_LIMIT_ALT_M && s.mode == SpeedMode::ConstantCas
            })
            .map(|s| s.alt_m)
    }
}

/// Fly a climb at maximum climb thrust with reduced climb power, following the APF schedule.
///
/// Where the scheduled speed jumps up (at 10 000 ft, and in the low-altitude bands), the
/// aircraft accelerates with BADA's energy share 0.3 until it reaches it; elsewhere it holds
/// the scheduled CAS or Mach with the energy share factor of that mode. Forward Euler at
/// `dt_s`; the final step is shortened to end at `to_alt_m`.
pub fn schedule_climb(
    aircraft: &Aircraft,
    settings: &ClimbSettings,
) -> Result<ClimbProfile, ClimbError> {
    let s = settings;
    if !(s.dt_s > 0.0 && s.dt_s.is_finite()) {
        return Err(ClimbError::Settings(format!("dt_s = {}: expected a positive step", s.dt_s)));
    }
    if !(s.to_alt_m > s.from_alt_m) {
        return Err(ClimbError::Settings(format!(
            "to_alt_m = {} must be above from_alt_m = {}",
            s.to_alt_m, s.from_alt_m
        )));
    }
    if !(s.mass_kg > 0.0) {
        return Err(ClimbError::Settings(format!(
            "mass_kg = {}: expected a positive mass",
            s.mass_kg
        )));
    }
    let dev = s.isa_dev_k;
    let (mut time, mut alt, mut distance, mut mass) = (0.0, s.from_alt_m, 0.0, s.mass_kg);
    let mut tas = aircraft.climb_schedule(alt, mass, s.mass_class).tas(alt, dev);
    let mut samples = Vec::new();
    loop {
        let target = aircraft.climb_schedule(alt, mass, s.mass_class);
        let target_tas = target.tas(alt, dev);
        let accelerating = tas < target_tas * (1.0 - SPEED_TOLERANCE);
        if !accelerating {
            tas = target_tas;
        }
        let mach = speed::tas_to_mach(tas, alt, dev);
        let mode = if accelerating { SpeedMode::AcceleratingClimb } else { target.mode() };
        let thrust = aircraft.thrust_max_climb(alt, tas, dev);
        let (_, _, drag) = aircraft.level_flight_drag(mass, tas, alt, dev);
        let esf = Aircraft::energy_share_factor(mode, alt, mach, dev);
        let reduced = aircraft.reduced_climb_power(mass, alt, dev);
        let rocd = aircraft.rocd(thrust, drag, tas, mass, alt, dev, esf, reduced);
        let fuel_flow = aircraft.fuel_flow_nominal(thrust, tas);
        samples.push(ClimbSample {
            time_s: time,
            alt_m: alt,
            distance_m: distance,
            tas_m_s: tas,
            cas_m_s: speed::tas_to_cas(tas, alt, dev),
            mach,
            mass_kg: mass,
            thrust_n: thrust,
            drag_n: drag,
            fuel_flow_kg_s: fuel_flow,
            rocd_m_s: rocd,
            mode,
        });
        if alt >= s.to_alt_m {
            break;
        }
        if !(rocd > 0.0) || time > MAX_CLIMB_TIME_S {
            return Err(ClimbError::CannotClimb {
                alt_m: alt,
                rocd_m_s: rocd,
                to_alt_m: s.to_alt_m,
            });
        }
        let dt = s.dt_s.min((s.to_alt_m - alt) / rocd);
        // The total-energy balance: the part of the specific excess power not spent on
        // climbing accelerates the aircraft (manual Eq. 3.2-1 with the energy share factor).
        if accelerating {
            let dv_dt = (1.0 - esf) * (thrust - drag) * reduced / mass;
            tas = (tas + dv_dt * dt).min(target.tas(alt + rocd * dt, dev));
        }
        let gamma = (rocd / tas).asin();
        distance += tas * gamma.cos() * dt;
        mass -= fuel_flow * dt;
        alt = if dt < s.dt_s { s.to_alt_m } else { alt + rocd * dt };
        time += dt;
    }
    Ok(ClimbProfile { samples })
}
