//! The reference handed to the next aircraft, Eq. (19).

use crate::UpdateError;
use faer::{Col, ColRef};
use ilc_lifted::LiftedSystem;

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
pub fn next_reference(
    lifted: &LiftedSystem,
    u: ColRef<'_, f64>,
    x_desired: ColRef<'_, f64>,
    u_desired: ColRef<'_, f64>,
    y_desired: ColRef<'_, f64>,
) -> Result<NextReference, UpdateError> {
    let (n, nx, nu, ny) = (lifted.n(), lifted.nx(), lifted.nu(), lifted.ny());
    for (what, len, expected) in [
        ("u", u.nrows(), n * nu),
        ("x_d", x_desired.nrows(), n * nx),
        ("u_d", u_desired.nrows(), n * nu),
        ("y_d", y_desired.nrows(), n * ny),
    ] {
        if len != expected {
            return Err(UpdateError::Dimension {
                what: what.into(),
                expected: expected.to_string(),
                found: len.to_string(),
            });
        }
    }
    let deviation = lifted.predict(u);
    let mut outputs = lifted.output(deviation.as_ref(), u);
    outputs += y_desired;
    let mut states = deviation;
    states += x_desired;
    let mut inputs = u.to_owned();
    inputs += u_desired;
    Ok(NextReference { states, inputs, outputs })
}
