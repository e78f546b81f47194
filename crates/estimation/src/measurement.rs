//! The input-free measurement `z_j = y_j - (G F + H) u_j` of Eq. (13), and with a flight's
//! own initial deviation removed as well, `z_j = y_j - (G F + H) u_j - G d0(x~0_j)`.

use crate::{EstimationError, check_finite};
use faer::{Col, ColRef};
use ilc_lifted::LiftedSystem;
use ilc_lifted::shape::mismatch;

/// The input-free measurement of one flight, `z = y - (G F + H) u` (Eqs. (13)-(14)): the
/// flight's lifted measured output deviation `y` (`N n_y`, output units) minus the nominal
/// lifted model's response to the flight's input deviation `u` (`N n_u`, input units).
///
/// Matrix-free, `O(N n_x (n_x + n_u))`: `F u` by the forward sweep of
/// [`LiftedSystem::apply_f`], then `G (F u) + H u` sample by sample with `C_D`, `D_D`
/// ([`LiftedSystem::output`]). The free response `d0` is not subtracted: it is part of the
/// disturbance the filter estimates (Eq. (12) writes `x_j = F u_j + d_j`). Where each flight
/// starts from its own, measured initial deviation, [`disturbance_measurement`] removes it.
///
/// # Errors
/// [`EstimationError::Value`] naming the first entry of `u` or `y` that is not finite.
///
/// # Panics
/// If `u` is not `N n_u` long or `y` not `N n_y`.
#[track_caller]
pub fn input_free_measurement(
    lifted: &LiftedSystem,
    u: ColRef<'_, f64>,
    y: ColRef<'_, f64>,
) -> Result<Col<f64>, EstimationError> {
    let (n, nu, ny) = (lifted.n(), lifted.nu(), lifted.ny());
    if u.nrows() != n * nu {
        mismatch(
            "u",
            format_args!("{} entries (N = {n} samples of {nu} inputs)", n * nu),
            u.nrows(),
        );
    }
    if y.nrows() != n * ny {
        mismatch(
            "y",
            format_args!("{} entries (N = {n} samples of {ny} outputs)", n * ny),
            y.nrows(),
        );
    }
    check_finite("u", u.iter().copied())?;
    check_finite("y", y.iter().copied())?;
    // Both lengths are checked above, so neither lifted call can panic.
    let response = lifted.output(lifted.apply_f(u).as_ref(), u);
    Ok(Col::from_fn(n * ny, |i| y[i] - response[i]))
}

/// The measurement of the repetitive disturbance alone by a flight that started from its own
/// initial deviation `x~0` (`n_x`, state units; the flight's measured deviation at the
/// gate): `z = y - (G F + H) u - G d0(x~0)`, with `d0(x~0)` the free response of Eq. (10)
/// ([`LiftedSystem::free_response`]). Eq. (12) then reads `x_j = F u_j + d0(x~0_j) + d_j`:
/// the flight's free response does not enter the estimate of `d_j`, which holds what repeats
/// from flight to flight. With `x~0 = 0` it is [`input_free_measurement`], bit for bit.
///
/// `O(N n_x (n_x + n_u))`, matrix-free as [`input_free_measurement`].
///
/// # Errors
/// [`EstimationError::Value`] naming the first entry of `x~0`, `u` or `y` that is not finite.
///
/// # Panics
/// If `x0` is not `n_x` long, `u` not `N n_u` or `y` not `N n_y`.
#[track_caller]
pub fn disturbance_measurement(
    lifted: &LiftedSystem,
    x0: ColRef<'_, f64>,
    u: ColRef<'_, f64>,
    y: ColRef<'_, f64>,
) -> Result<Col<f64>, EstimationError> {
    let nx = lifted.nx();
    if x0.nrows() != nx {
        mismatch("x~0", format_args!("{nx} entries (one per state)"), x0.nrows());
    }
    check_finite("x~0", x0.iter().copied())?;
    let mut z = input_free_measurement(lifted, u, y)?;
    // x0 has n_x entries (checked above), so neither lifted call can panic.
    let free = lifted.output(lifted.free_response(x0).as_ref(), Col::zeros(u.nrows()).as_ref());
    z -= &free;
    Ok(z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// `x~(k+1) = 0.5 x~(k) + u~(k)`, `y = 2 x + 3 u`, two samples.
    fn scalar_case() -> LiftedSystem {
        let a = vec![Mat::from_fn(1, 1, |_, _| 0.5); 2];
        let b = vec![Mat::from_fn(1, 1, |_, _| 1.0); 2];
        let c = Mat::from_fn(1, 1, |_, _| 2.0);
        let d = Mat::from_fn(1, 1, |_, _| 3.0);
        LiftedSystem::new(a, b, c, d, Col::zeros(1).as_ref()).expect("valid")
    }

    #[test]
    fn scalar_case_by_hand() {
        // x~(k+1) = 0.5 x~(k) + u~(k), y = 2 x + 3 u, two samples.
        let lifted = scalar_case();
        let u = Col::from_fn(2, |k| [1.0, -1.0][k]);
        let y = Col::from_fn(2, |k| [10.0, 20.0][k]);
        let z = input_free_measurement(&lifted, u.as_ref(), y.as_ref()).expect("sizes match");
        // F u = [1, 0.5 * 1 - 1] = [1, -0.5]; (G F + H) u = [2 + 3, -1 - 3] = [5, -4].
        assert_eq!((z[0], z[1]), (5.0, 24.0));
        let nan = Col::from_fn(2, |k| [1.0, f64::NAN][k]);
        match input_free_measurement(&lifted, u.as_ref(), nan.as_ref()) {
            Err(EstimationError::Value { what, .. }) => assert_eq!(what, "y[1]"),
            other => panic!("expected a value error naming y[1], got {other:?}"),
        }
    }

    #[test]
    fn the_initial_deviation_by_hand() {
        // The scalar case above flown from x~0 = 4: d0 = [0.5 * 4, 0.25 * 4] = [2, 1], and G
        // d0 = [4, 2] comes off the measurement.
        let lifted = scalar_case();
        let u = Col::from_fn(2, |k| [1.0, -1.0][k]);
        let y = Col::from_fn(2, |k| [10.0, 20.0][k]);
        let x0 = Col::from_fn(1, |_| 4.0);
        let z = disturbance_measurement(&lifted, x0.as_ref(), u.as_ref(), y.as_ref())
            .expect("sizes match");
        assert_eq!((z[0], z[1]), (1.0, 22.0));
        let zero = disturbance_measurement(&lifted, Col::zeros(1).as_ref(), u.as_ref(), y.as_ref())
            .expect("sizes match");
        let plain = input_free_measurement(&lifted, u.as_ref(), y.as_ref()).expect("sizes match");
        assert_eq!(zero, plain);
        let nan = Col::from_fn(1, |_| f64::NAN);
        match disturbance_measurement(&lifted, nan.as_ref(), u.as_ref(), y.as_ref()) {
            Err(EstimationError::Value { what, .. }) => assert_eq!(what, "x~0[0]"),
            other => panic!("expected a value error naming x~0[0], got {other:?}"),
        }
    }

    #[test]
    #[should_panic(expected = "y: expected 2 entries (N = 2 samples of 1 outputs), found 3")]
    fn a_measurement_of_another_length_panics() {
        let a = vec![Mat::from_fn(1, 1, |_, _| 0.5); 2];
        let b = vec![Mat::from_fn(1, 1, |_, _| 1.0); 2];
        let (c, d) = (Mat::from_fn(1, 1, |_, _| 2.0), Mat::zeros(1, 1));
        let lifted = LiftedSystem::new(a, b, c, d, Col::zeros(1).as_ref()).expect("valid");
        let _ = input_free_measurement(&lifted, Col::zeros(2).as_ref(), Col::zeros(3).as_ref());
    }
}
