//! The measured outputs `y = C_D x + D_D u` of Eq. (6): a selection of states.

use thiserror::Error;

/// Which states are measured. `C_D` is the selection of those rows of the identity and `D_D`
/// is zero; the default measures every state (`G = I`, `H = 0` in the lifted domain).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputSelection {
    states: Vec<usize>,
    nx: usize,
}

/// An output selection that names states the model does not have.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("output selection: state index {index} does not exist (the model has {nx} states)")]
pub struct OutputError {
    /// The bad index.
    pub index: usize,
    /// The model's number of states.
    pub nx: usize,
}

impl OutputSelection {
    /// Every state measured.
    pub fn all(nx: usize) -> Self {
        Self { states: (0..nx).collect(), nx }
    }

    /// The states at `states` (indices of the model's layout), in that order.
    pub fn of(nx: usize, states: &[usize]) -> Result<Self, OutputError> {
        if let Some(&index) = states.iter().find(|&&i| i >= nx) {
            return Err(OutputError { index, nx });
        }
        Ok(Self { states: states.to_vec(), nx })
    }

    /// The measured state indices.
    pub fn states(&self) -> &[usize] {
        &self.states
    }

    /// Number of outputs.
    pub fn ny(&self) -> usize {
        self.states.len()
    }

    /// Number of states of the model.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// `C_D` as rows (ny x nx).
    pub fn c_d(&self) -> Vec<Vec<f64>> {
        self.states
            .iter()
            .map(|&s| (0..self.nx).map(|j| if j == s { 1.0 } else { 0.0 }).collect())
            .collect()
    }

    /// `D_D` as rows (ny x nu): zero, the inputs do not feed through.
    pub fn d_d(&self, nu: usize) -> Vec<Vec<f64>> {
        vec![vec![0.0; nu]; self.ny()]
    }
}
