//! A field tabulated along a route: `N` components on a grid of along-track distances,
//! pressure altitudes and times, interpolated linearly in each (trilinear), with the
//! interpolant's vertical gradient. The weather fields along a route
//! ([`crate::wind::AlongTrackWind`], [`crate::temperature::AlongTrackTemperature`]) are made
//! of it.

use crate::Scalar;
use thiserror::Error;

/// Errors in the definition of a grid.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum GridError {
    /// An axis has no value.
    #[error("the {axis} axis has no value")]
    Empty {
        /// The axis.
        axis: &'static str,
    },
    /// A value is not finite, an axis not strictly increasing, or a component has not one
    /// value per node.
    #[error("{field}: expected {expected}, found {value}")]
    OutOfRange {
        /// The field.
        field: String,
        /// What was expected.
        expected: &'static str,
        /// The value found.
        value: f64,
    },
}

/// `N` components on a grid of along-track distance x altitude x time; each component's
/// value of node `(t, x, h)` at `(t * along + x) * alts + h`.
///
/// Between nodes the components are linear in each coordinate; outside an axis the end
/// nodes' values hold (and the vertical gradient is zero outside the altitudes).
#[derive(Clone, Debug, PartialEq)]
pub struct AlongTrackGrid<const N: usize> {
    along_track_m: Vec<f64>,
    alt_m: Vec<f64>,
    time_s: Vec<f64>,
    values: Vec<[f64; N]>,
}

/// Where a value lies on one axis: the lower node, the upper one, the fraction towards it
/// (zero at or below the first node and at or above the last, where both are the end node),
/// and, strictly inside the axis, the inverse of the segment's length (the slope's factor).
struct Located<S> {
    lower: usize,
    upper: usize,
    fraction: S,
    inverse_span: Option<f64>,
}

fn locate<S: Scalar>(axis: &[f64], q: S) -> Located<S> {
    let n = axis.len();
    let held = |i: usize| Located { lower: i, upper: i, fraction: S::cst(0.0), inverse_span: None };
    if n == 1 || q.value() <= axis[0] {
        return held(0);
    }
    if q.value() >= axis[n - 1] {
        return held(n - 1);
    }
    // The first node strictly above q; the guards make 1 <= upper <= n - 1.
    let upper = axis.partition_point(|&a| a <= q.value());
    let lower = upper - 1;
    let span = axis[upper] - axis[lower];
    Located { lower, upper, fraction: (q - axis[lower]) / span, inverse_span: Some(1.0 / span) }
}

impl<const N: usize> AlongTrackGrid<N> {
    /// A grid on the axes `along_track_m`, `alt_m` and `time_s` (each non-empty, finite and
    /// strictly increasing) with its `N` named `components`, each one finite value per node
    /// in the layout `(t * along_track_m.len() + x) * alt_m.len() + h`.
    pub fn new(
        along_track_m: Vec<f64>,
        alt_m: Vec<f64>,
        time_s: Vec<f64>,
        components: [(&str, Vec<f64>); N],
    ) -> Result<Self, GridError> {
        let out_of_range = |field: String, expected: &'static str, value: f64| {
            GridError::OutOfRange { field, expected, value }
        };
        for (axis, values) in
            [("along-track distance", &along_track_m), ("altitude", &alt_m), ("time", &time_s)]
        {
            if values.is_empty() {
                return Err(GridError::Empty { axis });
            }
            for (i, value) in values.iter().enumerate() {
                if !value.is_finite() {
                    return Err(out_of_range(format!("{axis} {i}"), "a finite number", *value));
                }
                if i > 0 && *value <= values[i - 1] {
                    let expected = "strictly above the one before";
                    return Err(out_of_range(format!("{axis} {i}"), expected, *value));
                }
            }
        }
        let nodes = along_track_m.len() * alt_m.len() * time_s.len();
        for (name, values) in &components {
            if values.len() != nodes {
                let field = format!("the number of {name}s");
                return Err(out_of_range(field, "one per node of the axes", values.len() as f64));
            }
            if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                return Err(out_of_range(format!("{name} {k}"), "a finite number", values[k]));
            }
        }
        let values = (0..nodes).map(|k| std::array::from_fn(|c| components[c].1[k])).collect();
        Ok(Self { along_track_m, alt_m, time_s, values })
    }

    /// The grid's altitudes, m.
    pub fn altitudes_m(&self) -> &[f64] {
        &self.alt_m
    }

    /// The grid's times, s.
    pub fn times_s(&self) -> &[f64] {
        &self.time_s
    }

    /// The same grid with every value multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        Self { values: self.values.iter().map(|v| v.map(|c| c * factor)).collect(), ..self.clone() }
    }

    fn index(&self, t: usize, x: usize, h: usize) -> usize {
        (t * self.along_track_m.len() + x) * self.alt_m.len() + h
    }

    /// The components at along-track distance `x`, altitude `h` and time `t`, and their
    /// derivatives in altitude (the interpolant's: constant between two altitudes, zero
    /// outside them).
    pub fn interpolate<S: Scalar>(&self, x: S, h: S, t: S) -> ([S; N], [S; N]) {
        let (x, h, t) =
            (locate(&self.along_track_m, x), locate(&self.alt_m, h), locate(&self.time_s, t));
        let one = S::cst(1.0);
        let mut values = [S::cst(0.0); N];
        let mut slopes = [S::cst(0.0); N];
        // The four (time, distance) corners, each with its weight; along altitude, the value
        // between the two altitudes and its slope.
        for (ti, wt) in [(t.lower, one - t.fraction), (t.upper, t.fraction)] {
            for (xi, wx) in [(x.lower, one - x.fraction), (x.upper, x.fraction)] {
                let w = wt * wx;
                let (lo, hi) = (
                    &self.values[self.index(ti, xi, h.lower)],
                    &self.values[self.index(ti, xi, h.upper)],
                );
                for c in 0..N {
                    values[c] += w * (h.fraction * (hi[c] - lo[c]) + lo[c]);
                    if let Some(inverse) = h.inverse_span {
                        slopes[c] += w * ((hi[c] - lo[c]) * inverse);
                    }
                }
            }
        }
        (values, slopes)
    }
}
