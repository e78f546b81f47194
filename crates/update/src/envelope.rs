//! The flight envelope of Eq. (22) for the vertical model of Eq. (23), written as linear
//! constraints on deviations from a reference and linearised along it.
//!
//! Each limit is a smooth function `g(x, u) <= 0` of one sample's state and input, in SI.
//! Along the reference `(x*(k), u*(k))` it becomes the row
//! `grad_x g . x~(k) + grad_u g . u~(k) <= -g(x*(k), u*(k))`, with the gradient exact by
//! forward-mode automatic differentiation (one pass per variable). Limits that involve the
//! input (thrust, lift coefficient) apply at samples `k = 0..N` with the state `x(k)` the
//! input meets (`x~(0)` is the known initial deviation); limits on the state alone apply to
//! the predicted states `k = 1..=N`. The accelerations are the exception: each bounds the
//! mean acceleration over sample `k` of the predicted trajectory, from the states `x(k)` and
//! `x(k+1)` (`acceleration_rows`), which carry the learned disturbance.
//!
//! Every limit comes from the nominal model the learner uses (its aircraft and parameters),
//! since that is the model of Eq. (15). The limits themselves, their values and gradients are
//! `ilc-envelope`'s ([`ilc_envelope::Limit`]); this module only writes them as rows of a
//! [`ConstraintSet`].

use crate::UpdateError;
use crate::constraints::{ConstraintSet, LinearConstraint, Var};
use ilc_dynamics::vertical::{GAMMA, H, NU, NX, V, VerticalModel, X};
use ilc_envelope::{EnvelopeSettings, Limit, limits};
use ilc_lifted::shape::mismatch;

/// The rows of Eq. (22) along the reference `x*(0..=N)`, `u*(0..N)` sampled every `dt_s`,
/// for the nominal `model` (Eq. (22)), and the input-rate rows on the total input
/// ([`ConstraintSet::input_rate_limits`]) of the rates `settings` gives for the climb that
/// starts at `x*(0)` ([`EnvelopeSettings::input_rates`]).
///
/// # Errors
/// [`UpdateError::Envelope`] if a limit or its gradient is not finite at a reference sample
/// (the reference leaves the model's domain).
///
/// # Panics
/// If `states` is not one longer than `inputs`.
#[track_caller]
pub fn envelope_constraints(
    model: &VerticalModel,
    dt_s: f64,
    states: &[[f64; NX]],
    inputs: &[[f64; NU]],
    settings: &EnvelopeSettings,
) -> Result<ConstraintSet, UpdateError> {
    let n = inputs.len();
    if states.len() != n + 1 {
        mismatch(
            "reference states",
            format_args!("{} (x*(0..=N) for {n} inputs)", n + 1),
            states.len(),
        );
    }
    let mut set = ConstraintSet::new(n, NX, NU);
    for limit in limits(model, settings) {
        if let Some(rows) = acceleration_rows(limit, dt_s, states) {
            for row in rows {
                set.push(row)?;
            }
            continue;
        }
        let samples = if limit.uses_input() { 0..n } else { 1..n + 1 };
        for k in samples {
            let u = inputs[k.min(n - 1)];
            let (g, gx, gu) = limit.linearize(model, &states[k], &u, k as f64 * dt_s);
            if !(g.is_finite() && gx.iter().chain(&gu).all(|c| c.is_finite())) {
                return Err(UpdateError::Envelope {
                    name: limit.name(),
                    k,
                    why: format!(
                        "not finite at the reference (g = {g}, gradient {gx:?} {gu:?}); the \
                         reference leaves the model's domain"
                    ),
                });
            }
            let mut terms: Vec<(Var, f64)> = Vec::new();
            terms.extend(
                gx.iter()
                    .enumerate()
                    .filter(|(_, c)| **c != 0.0)
                    .map(|(i, &c)| (Var::State { k, i }, c)),
            );
            if limit.uses_input() {
                terms.extend(
                    gu.iter()
                        .enumerate()
                        .filter(|(_, c)| **c != 0.0)
                        .map(|(i, &c)| (Var::Input { k, i }, c)),
                );
            }
            set.push(LinearConstraint { name: limit.name(), k, terms, rhs: -g })?;
        }
    }
    let rates = settings.input_rates(model, &states[0]);
    if rates.iter().any(Option::is_some) {
        let reference: Vec<Vec<f64>> = inputs.iter().map(|u| u.to_vec()).collect();
        set.input_rate_limits(&reference, dt_s, &rates)?;
    }
    Ok(set)
}

/// How much each row of `set` tightens when the air at sample `k` is `delta_k[k]` warmer
/// than the model's own there (`k = 0..=N`): `g(x*(k), u*(k))` of the row's limit in that
/// air minus in the model's, so that `set`'s row `r` with [`InputUpdate::tighten`]'s
/// `by[r]` is the linearisation of the limit in that air (its gradient kept). `set` is
/// [`envelope_constraints`]'s for the same model, reference and settings, directly or
/// through a feedback ([`ConstraintSet::through_feedback`] keeps its rows). Limits that do
/// not read the temperature (the path angle, the lift coefficient, the accelerations, which
/// are the model's dynamics) and rows of no limit (input rates) get zero.
///
/// This is how a learner that measures the air's temperature along the flights keeps the
/// true aircraft's speed limits: `M_MO` and `V_MO` are limits on the Mach number and the
/// calibrated airspeed, which at the same true airspeed differ with the temperature (on an
/// ISA-15 day the Mach number is 3.4 % higher at FL 300 than the ISA model says).
///
/// [`InputUpdate::tighten`]: crate::InputUpdate::tighten
///
/// # Panics
/// If `states` is not one longer than `inputs`, or `delta_k` not as long as `states`.
#[track_caller]
pub fn temperature_tightening(
    model: &VerticalModel,
    dt_s: f64,
    states: &[[f64; NX]],
    inputs: &[[f64; NU]],
    settings: &EnvelopeSettings,
    set: &ConstraintSet,
    delta_k: &[f64],
) -> Vec<f64> {
    let n = inputs.len();
    if states.len() != n + 1 || delta_k.len() != n + 1 {
        mismatch(
            "reference states and temperature offsets",
            format_args!("{} each (samples 0..=N for {n} inputs)", n + 1),
            format_args!("{} and {}", states.len(), delta_k.len()),
        );
    }
    let limits = limits(model, settings);
    set.rows()
        .iter()
        .map(|row| {
            let Some(limit) = limits.iter().find(|l| l.name() == row.name) else {
                return 0.0;
            };
            let (x, u, t) = (&states[row.k], &inputs[row.k.min(n - 1)], row.k as f64 * dt_s);
            let dev = model.params.isa_dev_at(x[X], x[H]);
            limit.value_in_air(model, x, u, t, dev + delta_k[row.k])
                - limit.value_in_air(model, x, u, t, dev)
        })
        .collect()
}

/// The acceleration limits as rows on the predicted trajectory: the mean acceleration over
/// sample `k`, from the predicted states `x*(k) + x~(k)` and `x*(k+1) + x~(k+1)`, within the
/// limit, for `k = 0..N` (`x~(0)` the known initial deviation). `None` for the other limits.
///
/// - `sign dV/dt <= a_l`: `sign (V(k+1) - V(k)) / dt <= a_l`, linear in the deviations;
/// - `sign V dgamma/dt <= a_n`: `sign V_m (gamma(k+1) - gamma(k)) / dt <= a_n` with `V_m` the
///   mean of the two speeds, linearised along the reference.
///
/// The predicted states carry the learned disturbance (Eq. (15): `x~ = F u~ + d_hat`), so
/// the rows bound the acceleration the true aircraft is predicted to fly. The nominal model's
/// force balance at the commanded input, the rows of the other limits' kind, would not: where
/// the plan accelerates at the limit, a true aircraft with less thrust or more drag than the
/// model could not be given the thrust it needs to fly it.
///
/// The limit is on the acceleration at each instant; a reference whose acceleration is at
/// the limit at the start of a sample can exceed it a little within the sample (the
/// committed margin plan's mean over a sample reaches 0.616 m/s^2 against `a_l` = 0.610), so
/// each row bounds the mean at the larger of the limit and the reference's own mean there:
/// the reference, `u~ = 0` without a disturbance, always satisfies the rows.
fn acceleration_rows(
    limit: Limit,
    dt_s: f64,
    states: &[[f64; NX]],
) -> Option<Vec<LinearConstraint>> {
    let n = states.len() - 1;
    let rows = match limit {
        Limit::AccelLong(sign, a_l) => (0..n)
            .map(|k| {
                let mean = sign * (states[k + 1][V] - states[k][V]) / dt_s;
                LinearConstraint {
                    name: limit.name(),
                    k,
                    terms: vec![
                        (Var::State { k: k + 1, i: V }, sign / dt_s),
                        (Var::State { k, i: V }, -sign / dt_s),
                    ],
                    rhs: a_l.max(mean) - mean,
                }
            })
            .collect(),
        Limit::AccelNormal(sign, a_n) => (0..n)
            .map(|k| {
                let (a, b) = (&states[k], &states[k + 1]);
                let (v_m, turn) = (0.5 * (a[V] + b[V]), b[GAMMA] - a[GAMMA]);
                let mean = sign * v_m * turn / dt_s;
                LinearConstraint {
                    name: limit.name(),
                    k,
                    terms: vec![
                        (Var::State { k: k + 1, i: GAMMA }, sign * v_m / dt_s),
                        (Var::State { k, i: GAMMA }, -sign * v_m / dt_s),
                        (Var::State { k: k + 1, i: V }, sign * 0.5 * turn / dt_s),
                        (Var::State { k, i: V }, sign * 0.5 * turn / dt_s),
                    ],
                    rhs: a_n.max(mean) - mean,
                }
            })
            .collect(),
        _ => return None,
    };
    Some(rows)
}
