//! The parameters the simulator perturbs: the "true" aircraft and the learner's nominal model
//! are two values of [`ModelParameters`].

use crate::course::Course;
use ilc_atmosphere::Scalar;
use ilc_atmosphere::temperature::AlongTrackTemperature;
use ilc_atmosphere::wind::WindModel;

/// Model parameters beyond the aircraft's BADA coefficients.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelParameters {
    /// Factor on the drag coefficient (1 nominal).
    pub drag_factor: f64,
    /// Factor between the commanded thrust input and the thrust produced (1 nominal).
    pub thrust_factor: f64,
    /// Offset of the initial mass from the planned one, kg; applied by
    /// [`ModelParameters::initial_mass_kg`], not by the equations of motion.
    pub mass_offset_kg: f64,
    /// Factor on the fuel flow (1 nominal).
    pub fuel_flow_factor: f64,
    /// Temperature deviation from ISA, K: everywhere, on top of `temperature`.
    pub isa_dev_k: f64,
    /// A temperature deviation that varies along the route and with altitude (a weather
    /// file's), K, added to `isa_dev_k` ([`ModelParameters::isa_dev_at`]); `None` is none.
    pub temperature: Option<AlongTrackTemperature>,
    /// The wind field.
    pub wind: WindModel,
    /// Track course of the vertical-plane model as a function of the along-track distance
    /// (one course, or a route's legs); the wind is resolved on it. The 3-DOF model uses its
    /// own heading state instead.
    pub course: Course,
}

impl Default for ModelParameters {
    fn default() -> Self {
        Self {
            drag_factor: 1.0,
            thrust_factor: 1.0,
            mass_offset_kg: 0.0,
            fuel_flow_factor: 1.0,
            isa_dev_k: 0.0,
            temperature: None,
            wind: WindModel::default(),
            course: Course::default(),
        }
    }
}

impl ModelParameters {
    /// The nominal model: ISA, calm, every factor 1 (on the default course, due north).
    pub fn nominal() -> Self {
        Self::default()
    }

    /// The temperature deviation from ISA at along-track distance `along_m` and pressure
    /// altitude `alt_m`, K: `isa_dev_k`, plus the `temperature` field's there if there is one.
    pub fn isa_dev_at<S: Scalar>(&self, along_m: S, alt_m: S) -> S {
        match &self.temperature {
            None => S::cst(self.isa_dev_k),
            Some(field) => field.deviation(along_m, alt_m) + self.isa_dev_k,
        }
    }

    /// Reads the weather fields from a flight's start, `start_s` after their time origin, on:
    /// the wind where it changes with time, and the temperature field (which a flight reads at
    /// its start).
    pub fn start_at(&mut self, start_s: f64) {
        if self.wind.varies_in_time() {
            self.wind = self.wind.starting_at(start_s);
        }
        if let Some(field) = &self.temperature {
            self.temperature = Some(field.starting_at(start_s));
        }
    }

    /// The initial mass of a flight planned at `planned_mass_kg`.
    pub fn initial_mass_kg(&self, planned_mass_kg: f64) -> f64 {
        planned_mass_kg + self.mass_offset_kg
    }
}
