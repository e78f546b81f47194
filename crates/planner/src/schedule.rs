//! The schedule reference: the nominal model flown under the APF climb speed schedule at
//! (a fraction of) maximum climb thrust, on the learner's grid. A feasible reference that
//! needs no optimisation, for campaigns and as a comparison with the planned climb.

use crate::PlannerError;
use crate::plan::{Reference, ReferenceCheck, within_rates};
use crate::problem::ClimbProblem;
use ilc_atmosphere::isa::{self, G0_M_S2};
use ilc_atmosphere::speed;
use ilc_bada::MassClass;
use ilc_dynamics::vertical::{self, NX};
use ilc_dynamics::{Discretization, Dynamics, step};
use ilc_envelope::limit_values;

/// Speed-error gain of the speed-on-pitch law, 1/s.
const SPEED_GAIN_PER_S: f64 = 0.05;
/// Path-angle gain of the lift law, 1/s.
const GAMMA_GAIN_PER_S: f64 = 0.2;
/// Altitude-capture gain of the level-off, 1/s (a 30 s time constant).
const CAPTURE_GAIN_PER_S: f64 = 1.0 / 30.0;
/// The climb ends when the altitude is this close to the cruise altitude, m.
const CAPTURE_TOLERANCE_M: f64 = 1.0;

/// The reference of `problem`'s aircraft flying its APF climb schedule (average mass class,
/// never below 1.02 times the clean minimum speed)
/// from `problem.initial` to `problem.final_alt_m`, sampled every `dt_s`.
///
/// Each sample: the thrust is `f T_max,climb` (`f` the envelope's
/// `max_climb_thrust_fraction`); the path angle is commanded so that the speed approaches the
/// scheduled one at 0.05/s (acceleration within `a_l`), capped by an altitude capture at the
/// cruise altitude; the lift coefficient follows the path angle at 0.2/s. Where the path
/// angle cannot absorb the thrust (the capture, the path-angle floor), the thrust is reduced
/// so that the acceleration stays at the commanded one, and the normal acceleration is cut
/// back to `a_n`, and each input's step is held to the envelope's rate
/// ([`ilc_envelope::EnvelopeSettings::input_rates`]). The inputs are held over each step of the RK4 step map, so
/// `x*(k+1) = Phi(x*(k), u*(k))` holds exactly. The climb's along-track start is
/// `problem.initial.along_track_m`; waypoints are not enforced (a schedule climb does not
/// know them). The check has no plan to compare with (its gaps are 0); it gives the worst
/// limit.
pub fn schedule_reference(
    problem: &ClimbProblem,
    dt_s: f64,
) -> Result<(Reference, ReferenceCheck), PlannerError> {
    if !(dt_s > 0.0 && dt_s.is_finite()) {
        return Err(PlannerError::Problem {
            key: "dt_s".into(),
            message: format!("{dt_s}: expected a positive number of seconds"),
        });
    }
    let model = &problem.model;
    let ac = &model.aircraft;
    let fraction = problem.envelope.max_climb_thrust_fraction;
    let (a_l, a_n) = (ac.acc_long_max_m_s2(), ac.acc_norm_max_m_s2());
    let disc = Discretization::new(dt_s);
    let i = &problem.initial;
    let mut x = [i.tas_m_s, i.gamma_rad, i.along_track_m, i.alt_m, i.mass_kg];
    let rates = problem.envelope.input_rates(model, &x);
    let (mut states, mut inputs): (_, Vec<[f64; vertical::NU]>) = (vec![x], Vec::new());
    let mut worst_limit = ("none", f64::NEG_INFINITY);
    // A climb at 2 m/s would take this long: far more than any real climb.
    let max_steps = ((problem.final_alt_m - i.alt_m) / 2.0 / dt_s).ceil() as usize + 1;
    let mut cl = {
        let rho = isa::density(i.alt_m, model.params.isa_dev_at(i.along_track_m, i.alt_m));
        ac.lift_coefficient(i.mass_kg, i.tas_m_s, rho, i.gamma_rad.cos())
    };
    for k in 0..max_steps {
        let (v, gamma, h, m) = (x[vertical::V], x[vertical::GAMMA], x[vertical::H], x[vertical::M]);
        if problem.final_alt_m - h < CAPTURE_TOLERANCE_M {
            return Ok((
                Reference { dt_s, states, inputs },
                ReferenceCheck { max_alt_gap_m: 0.0, max_tas_gap_m_s: 0.0, worst_limit },
            ));
        }
        let t = k as f64 * dt_s;
        // The air's temperature deviation here.
        let dev = model.params.isa_dev_at(x[vertical::X], h);
        // Never slower than 2 % above the clean minimum speed: the schedule's low-altitude
        // speeds assume the take-off configuration, which the clean model does not fly.
        let floor_cas = 1.02 * ac.minimum_speed_cas(ilc_bada::Configuration::Cruise, m, h, dev);
        let target = ac
            .climb_schedule(h, m, MassClass::Average)
            .tas(h, dev)
            .max(speed::cas_to_tas(floor_cas, h, dev));
        let thrust = fraction * ac.thrust_max_climb(h, v, dev);
        let rho = isa::density(h, dev);
        let q_s = 0.5 * rho * v * v * ac.wing_area_m2();
        let drag = q_s * ac.drag_coefficient(cl, ilc_bada::Configuration::Cruise, false);
        let accel = (SPEED_GAIN_PER_S * (target - v)).clamp(-a_l, a_l);
        let climb = ((thrust - drag) / m - accel) / G0_M_S2;
        let capture = CAPTURE_GAIN_PER_S * (problem.final_alt_m - h) / v;
        let gamma_cmd = climb.clamp(-1.0, 1.0).asin().min(capture.clamp(-1.0, 1.0).asin());
        cl = (m * G0_M_S2 * gamma.cos() + m * v * GAMMA_GAIN_PER_S * (gamma_cmd - gamma)) / q_s;
        // Envelope protection, as in `Plan::reference`: the accelerations are affine in thrust
        // (1/m) and in C_L (q S / m); the cuts are repeated because drag couples them. Where
        // the level-off leaves more thrust than the speed needs, the thrust comes back.
        let idle = ac.thrust_idle(h, v, dev);
        let mut thrust = thrust;
        for _ in 0..4 {
            let d = model.derivative(&x, &[thrust, cl], t);
            let excess = d[vertical::V] - d[vertical::V].clamp(-a_l, accel.max(-a_l));
            thrust =
                (thrust - excess * m / model.params.thrust_factor).clamp(idle, thrust.max(idle));
            let normal = v * d[vertical::GAMMA];
            cl -= (normal - normal.clamp(-a_n, a_n)) * m / q_s;
        }
        // The input rates, as `Plan::reference` keeps them.
        let u = within_rates([thrust, cl], inputs.last(), &rates, dt_s);
        cl = u[vertical::CL];
        for (name, g) in limit_values(model, &problem.envelope, &x, &u, t) {
            if g > worst_limit.1 {
                worst_limit = (name, g);
            }
        }
        inputs.push(u);
        x = step(model, &disc, &x, &u, k);
        if x.iter().any(|v| !v.is_finite()) {
            return Err(PlannerError::Problem {
                key: "schedule".into(),
                message: format!("the schedule climb left the model's domain at sample {k}"),
            });
        }
        states.push(x);
    }
    let reached = states.last().map_or(f64::NAN, |s: &[f64; NX]| s[vertical::H]);
    Err(PlannerError::Problem {
        key: "schedule".into(),
        message: format!(
            "the schedule climb reached only {reached:.0} m of {} m in {max_steps} samples",
            problem.final_alt_m
        ),
    })
}
