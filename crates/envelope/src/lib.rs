//! The flight envelope of the paper's Eq. (22) for the vertical model of Eq. (23): each limit
//! as a smooth function `g(x, u) <= 0` of one sample's state and input, with its exact gradient.
//!
//! Eq. (22) bounds the thrust between idle and maximum climb thrust, the lift coefficient
//! between 0 and `C_L,max`, the path angle, the speed between the stall-based minimum and
//! `V_MO` / `M_MO`, the altitude below `h_max,act(m)`, and the longitudinal and normal
//! accelerations by BADA's civil limits `a_l`, `a_n`:
//!
//! ```text
//! T_idle(h, V) <= T <= f T_max,climb(h, V)        0 <= C_L <= C_L,max
//! gamma_min <= gamma <= gamma_max                 C_v,min V_stall(m) <= CAS <= V_MO
//! Mach <= M_MO                                    h <= h_max,act(m)
//! |dV/dt| <= a_l                                  |V dgamma/dt| <= a_n                  (22)
//! ```
//!
//! * [`Limit`]: one of those rows; [`Limit::value`] evaluates `g` generic over the scalar
//!   (so the planner differentiates it twice), [`Limit::linearize`] gives `g` and its gradient
//!   by forward-mode automatic differentiation.
//! * [`EnvelopeSettings`]: which limits to impose, and the values the aircraft data do not
//!   give (path-angle bounds, input rates, a thrust margin).
//! * [`limits`] the limits a settings value asks for, with their values from the aircraft;
//!   [`limit_values`] every `g` at one sample, for reports and tests.
//!
//! The one crate that evaluates the envelope: the learner's constraint rows
//! (`ilc_update::envelope::envelope_constraints`), the planner's collocation rows and the
//! simulator's event reports all use these functions, so they agree on every limit. It has no
//! solver and no matrix library.
//!
//! Units: SI throughout (state `V` m/s, `gamma` rad, `x`, `h` m, `m` kg; input `T` N, `C_L`);
//! each `g` has the unit of its limit ([`Limit::scale`] gives a characteristic magnitude).
//!
//! ```
//! use ilc_dynamics::vertical::{NU, NX};
//! use ilc_dynamics::{ModelParameters, VerticalModel};
//! use ilc_envelope::{EnvelopeSettings, Limit, limit_values};
//!
//! let aircraft = ilc_bada::bundled::open_a320()?;
//! let model = VerticalModel::new(aircraft, ModelParameters::nominal());
//! // 150 m/s at 1000 m, 65 t, a 3 degree climb on 100 kN and C_L = 0.5.
//! let x: [f64; NX] = [150.0, 0.05, 0.0, 1000.0, 65_000.0];
//! let u: [f64; NU] = [100_000.0, 0.5];
//! let values = limit_values(&model, &EnvelopeSettings::default(), &x, &u, 0.0);
//! let cas_margin = values.iter().find(|(name, _)| *name == "CAS <= V_MO").map(|v| v.1);
//! // About 155 m/s CAS, under V_MO = 350 kt = 180 m/s.
//! assert!(cas_margin.is_some_and(|g| g < -20.0));
//! // The gradient of the Mach limit in V is 1 / a (sound speed, about 336 m/s at 1000 m).
//! let (_, gx, _) = Limit::MaxOperatingMach(0.82).linearize(&model, &x, &u, 0.0);
//! assert!((gx[0] - 1.0 / 336.4).abs() < 1e-4);
//! # Ok::<(), ilc_bada::BadaError>(())
//! ```

mod limit;
mod settings;

pub use limit::{KEYS, Limit, limit_values, limits};
pub use settings::{EnvelopeSettings, LIFT_COEFFICIENT_RATE_PER_S, THRUST_RATE_PER_S};
