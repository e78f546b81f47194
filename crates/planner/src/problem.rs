//! What to plan: the aircraft, the initial state, the cruise condition, the envelope and
//! the procedure's waypoint constraints.

use crate::PlannerError;
use ilc_atmosphere::speed;
use ilc_atmosphere::units::KT_M_S;
use ilc_bada::Configuration;
use ilc_dynamics::VerticalModel;
use ilc_envelope::{EnvelopeSettings, Limit, limits};

/// The state the climb starts from (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialState {
    /// Along-track distance from the runway's departure end, m.
    pub along_track_m: f64,
    /// True airspeed, m/s.
    pub tas_m_s: f64,
    /// Flight-path angle, rad.
    pub gamma_rad: f64,
    /// Altitude, m.
    pub alt_m: f64,
    /// Mass, kg.
    pub mass_kg: f64,
}

/// A constraint of the procedure at an along-track position.
#[derive(Clone, Debug, PartialEq)]
pub struct Waypoint {
    /// The fix's name.
    pub name: String,
    /// Along-track distance from the departure end, m.
    pub along_track_m: f64,
    /// Lowest altitude there, m.
    pub min_alt_m: Option<f64>,
    /// Highest altitude there, m.
    pub max_alt_m: Option<f64>,
    /// Highest CAS there, m/s.
    pub max_cas_m_s: Option<f64>,
}

/// The fuel-optimal climb problem (paper Section IV).
#[derive(Clone, Debug)]
pub struct ClimbProblem {
    /// The nominal vertical model (aircraft and parameters).
    pub model: VerticalModel,
    /// Where the climb starts.
    pub initial: InitialState,
    /// Cruise altitude, m: the climb ends there in level flight.
    pub final_alt_m: f64,
    /// Cruise Mach number at the end of the climb.
    pub cruise_mach: f64,
    /// Cost of time, kg of fuel per second: the cost is `fuel + cost_index * time`.
    pub cost_index_kg_s: f64,
    /// The limits of Eq. (22) along the climb.
    pub envelope: EnvelopeSettings,
    /// Waypoint constraints beyond the start, by increasing along-track distance.
    pub waypoints: Vec<Waypoint>,
}

impl ClimbProblem {
    /// The problem for take-off mass `mass_kg`, its gate raised to `margin_m_s` above the
    /// aircraft's minimum clean speed `C_v_min V_stall` at that mass (in the model's air at
    /// the gate) where the gate's calibrated airspeed is slower: the problem of one aircraft
    /// of a departure stream. Returns it with the gate's CAS, m/s.
    pub fn at_mass(mut self, mass_kg: f64, margin_m_s: f64) -> (Self, f64) {
        let i = &mut self.initial;
        i.mass_kg = mass_kg;
        let dev = self.model.params.isa_dev_at(i.along_track_m, i.alt_m);
        let v_min =
            self.model.aircraft.minimum_speed_cas(Configuration::Cruise, mass_kg, i.alt_m, dev);
        let planned_cas_m_s = speed::tas_to_cas(i.tas_m_s, i.alt_m, dev);
        let slowest_m_s = v_min + margin_m_s;
        if planned_cas_m_s < slowest_m_s {
            i.tas_m_s = speed::cas_to_tas(slowest_m_s, i.alt_m, dev);
        }
        (self, planned_cas_m_s.max(slowest_m_s))
    }

    /// Checks the problem's numbers and orders the waypoints; waypoints at or before the
    /// start are dropped (the climb begins past them) and returned.
    pub fn validated(mut self) -> Result<(Self, Vec<Waypoint>), PlannerError> {
        let bad = |key: &str, message: String| PlannerError::Problem { key: key.into(), message };
        let i = &self.initial;
        for (key, value) in [
            ("initial.tas_m_s", i.tas_m_s),
            ("initial.alt_m", i.alt_m),
            ("initial.mass_kg", i.mass_kg),
            ("final_alt_m", self.final_alt_m),
            ("cruise_mach", self.cruise_mach),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(bad(key, format!("{value}: expected a positive number")));
            }
        }
        if !(i.gamma_rad.is_finite() && i.along_track_m.is_finite()) {
            return Err(bad("initial", "the path angle and position must be finite".into()));
        }
        if !(self.cost_index_kg_s >= 0.0 && self.cost_index_kg_s.is_finite()) {
            return Err(bad("cost_index", format!("{}: expected >= 0", self.cost_index_kg_s)));
        }
        if !(self.final_alt_m > i.alt_m) {
            return Err(bad(
                "final_alt_m",
                format!("{} m: expected above the initial {} m", self.final_alt_m, i.alt_m),
            ));
        }
        let ac = &self.model.aircraft;
        if !(i.mass_kg >= ac.minimum_mass_kg() && i.mass_kg <= ac.maximum_mass_kg()) {
            return Err(bad(
                "initial.mass_kg",
                format!(
                    "{} kg: expected within the aircraft's {} to {} kg",
                    i.mass_kg,
                    ac.minimum_mass_kg(),
                    ac.maximum_mass_kg()
                ),
            ));
        }
        self.check_initial_state_in_envelope()?;
        self.check_final_condition_in_envelope()?;
        self.waypoints.sort_by(|a, b| a.along_track_m.total_cmp(&b.along_track_m));
        let (behind, ahead): (Vec<_>, Vec<_>) =
            self.waypoints.drain(..).partition(|w| w.along_track_m <= i.along_track_m);
        self.waypoints = ahead;
        for pair in self.waypoints.windows(2) {
            if pair[1].along_track_m - pair[0].along_track_m < 1.0 {
                return Err(bad(
                    "waypoints",
                    format!("{} and {} are less than 1 m apart", pair[0].name, pair[1].name),
                ));
            }
        }
        Ok((self, behind))
    }

    /// The final condition fixes the path angle (level flight) and the Mach number (the
    /// cruise Mach), so the limits on them alone ([`crate::nlp::fixed_at_end`]: the path-angle
    /// limits and M_MO) are constants at the end of the climb, and the program leaves them
    /// out there: they must hold of the final condition itself.
    fn check_final_condition_in_envelope(&self) -> Result<(), PlannerError> {
        let model = &self.model;
        let h = self.final_alt_m;
        // Any temperature gives the cruise Mach's limits the same values; the start's.
        let dev = model.params.isa_dev_at(self.initial.along_track_m, h);
        let tas = speed::mach_to_tas(self.cruise_mach, h, dev);
        let x = [tas, 0.0, self.initial.along_track_m, h, self.initial.mass_kg];
        for limit in
            limits(model, &self.envelope).into_iter().filter(|l| crate::nlp::fixed_at_end(*l))
        {
            let value = limit.value_in_air(model, &x, &[0.0, 0.0], 0.0, dev);
            if !(value <= 1e-6 * limit.scale()) {
                let key =
                    if let Limit::MaxOperatingMach(_) = limit { "cruise_mach" } else { "envelope" };
                return Err(PlannerError::Problem {
                    key: key.into(),
                    message: format!(
                        "level flight at Mach {} violates {} by {value:.4} (SI); no climb to \
                         it is feasible",
                        self.cruise_mach,
                        limit.name()
                    ),
                });
            }
        }
        Ok(())
    }

    /// The initial state is fixed, so it must already satisfy every limit of Eq. (22) on the
    /// state alone (minimum and maximum speed, M_MO, maximum altitude, path angle); otherwise
    /// no trajectory is feasible, and the first QP would only say "primal infeasible". The
    /// error names the limit and, for the minimum speed, the speed to start from.
    fn check_initial_state_in_envelope(&self) -> Result<(), PlannerError> {
        let i = &self.initial;
        let x = [i.tas_m_s, i.gamma_rad, i.along_track_m, i.alt_m, i.mass_kg];
        let model = &self.model;
        let dev = model.params.isa_dev_at(i.along_track_m, i.alt_m);
        let cas_kt = speed::tas_to_cas(i.tas_m_s, i.alt_m, dev) / KT_M_S;
        for limit in limits(model, &self.envelope).into_iter().filter(|l| !l.uses_input()) {
            let value = limit.value(model, &x, &[0.0, 0.0], 0.0);
            // Feasible to the planner's own feasibility tolerance, in the limit's scale.
            if !(value <= 1e-6 * limit.scale()) {
                let at = format!(
                    "the initial state (CAS {cas_kt:.1} kt, {} m, {} kg, path angle {:.2} deg)",
                    i.alt_m,
                    i.mass_kg,
                    i.gamma_rad.to_degrees()
                );
                let message = match limit {
                    Limit::MinSpeed => {
                        let v_min = model.aircraft.minimum_speed_cas(
                            Configuration::Cruise,
                            i.mass_kg,
                            i.alt_m,
                            dev,
                        ) / KT_M_S;
                        format!(
                            "{at} is below the clean minimum speed C_v V_stall = {v_min:.1} kt CAS \
                             at this mass; start at or above it"
                        )
                    }
                    _ => format!(
                        "{at} violates {} by {value:.4} (SI); no climb from it is feasible",
                        limit.name()
                    ),
                };
                return Err(PlannerError::Problem { key: "initial".into(), message });
            }
        }
        Ok(())
    }
}
