//! A temperature deviation from ISA tabulated along a route, as a weather file's temperature
//! sampled at the route's positions gives it.

use crate::Scalar;
use crate::grid::{AlongTrackGrid, GridError};

/// The temperature deviation from ISA on a grid of along-track distances, pressure altitudes
/// and times ([`AlongTrackGrid`]: linear in each, the end nodes' values held outside).
///
/// A flight reads it at its own start time (`start_s` on the field's time axis, see
/// [`AlongTrackTemperature::starting_at`]) for the whole flight: the air's temperature
/// changes by a fraction of a kelvin over a climb of a quarter of an hour, while the
/// flight's limits (the envelope, the hard limits) are functions of its state alone.
#[derive(Clone, Debug, PartialEq)]
pub struct AlongTrackTemperature {
    grid: AlongTrackGrid<1>,
    start_s: f64,
}

impl AlongTrackTemperature {
    /// A field on the axes `along_track_m`, `alt_m` and `time_s` (each non-empty, finite and
    /// strictly increasing) with the deviation `isa_dev_k` (K) for every node in the layout
    /// `(t * along_track_m.len() + x) * alt_m.len() + h`, all finite.
    pub fn new(
        along_track_m: Vec<f64>,
        alt_m: Vec<f64>,
        time_s: Vec<f64>,
        isa_dev_k: Vec<f64>,
    ) -> Result<Self, GridError> {
        let grid = AlongTrackGrid::new(
            along_track_m,
            alt_m,
            time_s,
            [("temperature deviation", isa_dev_k)],
        )?;
        Ok(Self { grid, start_s: 0.0 })
    }

    /// The same field for a flight that starts `start_s` after the field's time origin.
    pub fn starting_at(&self, start_s: f64) -> Self {
        Self { grid: self.grid.clone(), start_s }
    }

    /// The deviation from ISA at along-track distance `along_m` and pressure altitude
    /// `alt_m`, K, at the flight's start time.
    pub fn deviation<S: Scalar>(&self, along_m: S, alt_m: S) -> S {
        self.grid.interpolate(along_m, alt_m, S::cst(self.start_s)).0[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use num_dual::{Dual64, first_derivative};

    #[test]
    fn the_deviation_is_linear_between_nodes_and_read_at_the_flights_start() {
        // -8 K at the ground to -6 K at 10 km, 1 K warmer each hour, 0.5 K colder 100 km on.
        let (xs, hs, ts) = (vec![0.0, 100_000.0], vec![0.0, 10_000.0], vec![0.0, 3600.0]);
        let exact = |x: f64, h: f64, t: f64| -8.0 + 2e-4 * h + t / 3600.0 - 5e-6 * x;
        let mut values = Vec::new();
        for &t in &ts {
            for &x in &xs {
                for &h in &hs {
                    values.push(exact(x, h, t));
                }
            }
        }
        let field = AlongTrackTemperature::new(xs, hs, ts, values).expect("valid");
        let later = field.starting_at(1800.0);
        for (x, h) in [(20_000.0, 3_000.0), (70_000.0, 9_500.0)] {
            assert_relative_eq!(field.deviation(x, h), exact(x, h, 0.0), max_relative = 1e-12);
            assert_relative_eq!(later.deviation(x, h), exact(x, h, 1800.0), max_relative = 1e-12);
            // Its altitude derivative, by dual numbers, is the lapse's 2e-4 K/m.
            let (_, d) = first_derivative(|h: Dual64| later.deviation(Dual64::from(x), h), h);
            assert_relative_eq!(d, 2e-4, max_relative = 1e-9);
        }
        // Above the top: held.
        assert_relative_eq!(
            field.deviation(0.0, 12_000.0),
            exact(0.0, 10_000.0, 0.0),
            max_relative = 1e-12
        );
        assert!(
            AlongTrackTemperature::new(vec![0.0], vec![0.0], vec![0.0], vec![f64::NAN]).is_err()
        );
    }
}
