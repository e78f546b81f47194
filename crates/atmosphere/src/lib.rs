//! ISA atmosphere with a temperature deviation, airspeed conversions, wind fields and units.
//!
//! This crate is the bottom of the ilc stack and has no knowledge of aircraft. It implements the
//! atmosphere the BADA 3 model assumes (EUROCONTROL BADA 3 user manual, section 3.1), which the
//! paper's dynamics (Eqs. (21) and (23)) need for density, speed of sound and the CAS/Mach limits
//! of the flight envelope (Eq. (22)).
//!
//! * [`isa`]: temperature, pressure, density and speed of sound at a pressure altitude with a
//!   temperature deviation `dT` (pressure does not depend on `dT`, as in BADA), and pressure
//!   altitude from pressure. Valid from -1000 m to 20 000 m (troposphere and the isothermal
//!   lower stratosphere).
//! * [`speed`]: compressible CAS/TAS/Mach conversions and the CAS/Mach crossover altitude.
//! * [`wind`]: the [`WindField`](wind::WindField) interface (along-track and cross-track wind and
//!   their vertical gradients) with calm, tabulated and boundary-layer profiles.
//! * [`units`]: the only place where feet, knots, nautical miles, flight levels, feet per minute,
//!   tonnes and kg/min are converted to SI.
//!
//! All quantities are SI (m, s, kg, K, Pa, rad). Every smooth function is generic over
//! [`Scalar`], which `f64` and the dual numbers of `num-dual` implement, so Jacobians of models
//! built on top come from forward-mode automatic differentiation.
//!
//! ```
//! use ilc_atmosphere::{isa, speed, units};
//!
//! let alt_m = 10_000.0 * units::FT_M;
//! let air = isa::Atmosphere::at(alt_m, 0.0);
//! assert!((air.temperature_k - 268.338).abs() < 1e-3);
//! let tas = speed::cas_to_tas(250.0 * units::KT_M_S, alt_m, 0.0);
//! assert!((tas - 148.5).abs() < 0.5);
//! ```

pub mod grid;
pub mod isa;
mod scalar;
pub mod speed;
pub mod temperature;
pub mod units;
pub mod wind;

pub use num_dual;
pub use scalar::Scalar;
