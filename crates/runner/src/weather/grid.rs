//! A weather field on a regular grid, as the readers give it: valid times, pressure levels
//! (as ISA pressure altitudes), latitudes and longitudes, with the eastward and northward
//! wind and, where the source has it, the temperature at every node.

use anyhow::{Result, bail};

/// The field's values at one node: `[u, v]` (m/s) and the temperature (K) if given.
pub type NodeValues = ([f64; 2], Option<f64>);

/// A weather field on a regular grid of times x levels x latitudes x longitudes.
///
/// Every axis is strictly increasing and the values are complete: a node exists for every
/// combination of the axes' values. The value of node `(t, l, i, j)` (time, level, latitude,
/// longitude) is at [`WeatherGrid::index`].
#[derive(Clone, Debug, PartialEq)]
pub struct WeatherGrid {
    /// What the field was read from (a file's name), for errors and outputs.
    pub source: String,
    /// Valid times, s after the campaign's `start_time`.
    pub times_s: Vec<f64>,
    /// The levels' pressure altitudes, m (ISA: a pressure level `p` is at
    /// `ilc_atmosphere::isa::pressure_altitude(p)`).
    pub levels_m: Vec<f64>,
    /// Latitudes, deg north.
    pub lats_deg: Vec<f64>,
    /// Longitudes, deg east, as the source gives them (`-180..180` or `0..360`).
    pub lons_deg: Vec<f64>,
    /// Eastward wind, m/s, one per node.
    pub u_m_s: Vec<f64>,
    /// Northward wind, m/s, one per node.
    pub v_m_s: Vec<f64>,
    /// Air temperature, K, one per node, if the source has it.
    pub t_k: Option<Vec<f64>>,
}

impl WeatherGrid {
    /// Checks the axes (each non-empty, finite and strictly increasing) and that every value
    /// array has one finite value per node; an error names `source` and what is wrong.
    pub fn validate(&self) -> Result<()> {
        let source = &self.source;
        let axes = [
            ("time", &self.times_s),
            ("level (pressure altitude)", &self.levels_m),
            ("latitude", &self.lats_deg),
            ("longitude", &self.lons_deg),
        ];
        for (name, axis) in axes {
            if axis.is_empty() {
                bail!("{source}: no {name}");
            }
            if let Some(w) = axis.windows(2).find(|w| !(w[1] > w[0]) || !w[0].is_finite()) {
                bail!("{source}: the {name} axis is not strictly increasing at {} {}", w[0], w[1]);
            }
        }
        let nodes = self.nodes();
        let values = [("u", Some(&self.u_m_s)), ("v", Some(&self.v_m_s)), ("t", self.t_k.as_ref())];
        for (name, values) in values {
            let Some(values) = values else { continue };
            if values.len() != nodes {
                bail!("{source}: {} values of {name}, expected {nodes}", values.len());
            }
            if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                bail!("{source}: {name} is not finite at node {k}");
            }
        }
        Ok(())
    }

    /// The number of nodes.
    pub fn nodes(&self) -> usize {
        self.times_s.len() * self.levels_m.len() * self.lats_deg.len() * self.lons_deg.len()
    }

    /// The index of node `(time t, level l, latitude i, longitude j)` in the value arrays.
    pub fn index(&self, t: usize, l: usize, i: usize, j: usize) -> usize {
        ((t * self.levels_m.len() + l) * self.lats_deg.len() + i) * self.lons_deg.len() + j
    }

    /// The values at node `(t, l, i, j)`.
    pub fn at(&self, t: usize, l: usize, i: usize, j: usize) -> NodeValues {
        let k = self.index(t, l, i, j);
        ([self.u_m_s[k], self.v_m_s[k]], self.t_k.as_ref().map(|t| t[k]))
    }
}
