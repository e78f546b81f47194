//! The reference handed to the next aircraft, Eq. (19).

use crate::UpdateError;
use crate::update::check_finite;
use faer::{Col, ColRef};
use ilc_lifted::LiftedSystem;
use ilc_lifted::shape::check_len;

/// The next aircraft's reference in absolute values (lifted layouts).
#[derive(Clone, Debug, PartialEq)]
pub struct NextReference {
    /// States `x_N = F u_{j+1} + d0 + x_d`, samples `1..=N` (`N n_x`).
    pub states: Col<f64>,
    /// Inputs `u* + u_{j+1}`, samples `0..N` (`N n_u`).
    pub inputs: Col<f64>,
    /// Outputs `y_N = G (F u_{j+1} + d0) + H u_{j+1} + y_d` (`N n_y`).
    pub outputs: Col<f64>,
}

/// Eq. (19): the nominal lifted model driven by the new input deviation `u` with the
/// disturbance dropped and the initial deviation kept (`F u + d0`), added to the desired
/// states `x_d` (`x*(1..=N)`), inputs `u_d` (`u*(0..N)`) and outputs `y_d`.
///
/// # Errors
/// [`UpdateError::Value`] naming the first entry of a vector that is not finite.
///
/// # Panics
/// If `u` or `u_d` is not `N n_u` long, `x_d` not `N n_x`, or `y_d` not `N n_y`.
#[track_caller]
pub fn next_reference(
    lifted: &LiftedSystem,
    u: ColRef<'_, f64>,
    x_desired: ColRef<'_, f64>,
    u_desired: ColRef<'_, f64>,
    y_desired: ColRef<'_, f64>,
) -> Result<NextReference, UpdateError> {
    check_shapes(lifted, u, x_desired, u_desired, y_desired)?;
    Ok(reference_of(lifted, lifted.d0(), u, x_desired, u_desired, y_desired))
}

/// Eq. (19) for the next aircraft at its gate, with its own initial deviation `x~0` (`n_x`,
/// state units, as measured there): `x_N = F u + d0_{j+1} + x_d` with
/// `d0_{j+1} = d0(x~0)` its free response ([`LiftedSystem::free_response`]), the disturbance
/// dropped and the initial deviation kept, as [`next_reference`] keeps the lifted system's.
///
/// # Errors
/// [`UpdateError::Value`] naming the first entry of a vector that is not finite.
///
/// # Panics
/// If `x0` is not `n_x` long, `u` or `u_d` not `N n_u`, `x_d` not `N n_x`, or `y_d` not
/// `N n_y`.
#[track_caller]
pub fn next_reference_at_gate(
    lifted: &LiftedSystem,
    x0: ColRef<'_, f64>,
    u: ColRef<'_, f64>,
    x_desired: ColRef<'_, f64>,
    u_desired: ColRef<'_, f64>,
    y_desired: ColRef<'_, f64>,
) -> Result<NextReference, UpdateError> {
    check_len("x~0", lifted.nx(), x0.nrows());
    check_shapes(lifted, u, x_desired, u_desired, y_desired)?;
    check_finite("x~0", x0)?;
    let d0 = lifted.free_response(x0);
    Ok(reference_of(lifted, d0.as_ref(), u, x_desired, u_desired, y_desired))
}

/// The lengths (panics) and finiteness (errors) of Eq. (19)'s vectors.
#[track_caller]
fn check_shapes(
    lifted: &LiftedSystem,
    u: ColRef<'_, f64>,
    x_desired: ColRef<'_, f64>,
    u_desired: ColRef<'_, f64>,
    y_desired: ColRef<'_, f64>,
) -> Result<(), UpdateError> {
    let (n, nx, nu, ny) = (lifted.n(), lifted.nx(), lifted.nu(), lifted.ny());
    for (what, vector, expected) in [
        ("u", u, n * nu),
        ("x_d", x_desired, n * nx),
        ("u_d", u_desired, n * nu),
        ("y_d", y_desired, n * ny),
    ] {
        check_len(what, expected, vector.nrows());
    }
    for (what, vector) in [("u", u), ("x_d", x_desired), ("u_d", u_desired), ("y_d", y_desired)] {
        check_finite(what, vector)?;
    }
    Ok(())
}

/// Eq. (19) with the free response `d0` (checked vectors).
fn reference_of(
    lifted: &LiftedSystem,
    d0: ColRef<'_, f64>,
    u: ColRef<'_, f64>,
    x_desired: ColRef<'_, f64>,
    u_desired: ColRef<'_, f64>,
    y_desired: ColRef<'_, f64>,
) -> NextReference {
    // As `LiftedSystem::predict`, with the given free response.
    let mut deviation = lifted.apply_f(u);
    deviation += d0;
    let mut outputs = lifted.output(deviation.as_ref(), u);
    outputs += y_desired;
    let mut states = deviation;
    states += x_desired;
    let mut inputs = u.to_owned();
    inputs += u_desired;
    NextReference { states, inputs, outputs }
}
