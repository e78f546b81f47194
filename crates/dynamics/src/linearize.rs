//! Jacobians by forward-mode automatic differentiation: the discrete `A_D(k)`, `B_D(k)` of
//! Eq. (6) as the exact Jacobians of the RK4 step map (discretise, then linearise, so the
//! lifted model and the simulator agree), and the continuous `A(t)`, `B(t)` of Eq. (4).

use crate::model::{Discretization, Dynamics, step};
use ilc_atmosphere::num_dual::Dual64;
use thiserror::Error;

/// A row-major `R x C` matrix of `f64`.
pub type Matrix<const R: usize, const C: usize> = [[f64; C]; R];

/// Errors of a linearisation.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum LinearizeError {
    /// The reference has the wrong number of states for its inputs.
    #[error("a reference of {inputs} inputs needs {} states (x*(0..=N)), found {states}", inputs + 1)]
    Length {
        /// Inputs given.
        inputs: usize,
        /// States given.
        states: usize,
    },
    /// A Jacobian entry is not finite.
    #[error(
        "the Jacobian at sample {sample} is not finite (the reference leaves the model's domain)"
    )]
    NotFinite {
        /// The sample index.
        sample: usize,
    },
}

/// Jacobians of a function of (x, u) by one forward-mode pass per column.
fn jacobians<F, const NX: usize, const NU: usize>(
    x: &[f64; NX],
    u: &[f64; NU],
    f: F,
) -> ([f64; NX], Matrix<NX, NX>, Matrix<NX, NU>)
where
    F: Fn(&[Dual64; NX], &[Dual64; NU]) -> [Dual64; NX],
{
    let x_const: [Dual64; NX] = std::array::from_fn(|i| Dual64::from(x[i]));
    let u_const: [Dual64; NU] = std::array::from_fn(|i| Dual64::from(u[i]));
    let mut a = [[0.0; NX]; NX];
    let mut b = [[0.0; NU]; NX];
    let mut value = [0.0; NX];
    for j in 0..NX {
        let mut xd = x_const;
        xd[j] = Dual64::new(x[j], 1.0);
        let out = f(&xd, &u_const);
        for i in 0..NX {
            a[i][j] = out[i].eps;
            value[i] = out[i].re;
        }
    }
    for j in 0..NU {
        let mut ud = u_const;
        ud[j] = Dual64::new(u[j], 1.0);
        let out = f(&x_const, &ud);
        for i in 0..NX {
            b[i][j] = out[i].eps;
        }
    }
    (value, a, b)
}

/// `A(t) = df/dx`, `B(t) = df/du` at a point (Eq. (4)).
pub fn continuous_jacobians<M, const NX: usize, const NU: usize>(
    model: &M,
    x: &[f64; NX],
    u: &[f64; NU],
    t_s: f64,
) -> (Matrix<NX, NX>, Matrix<NX, NU>)
where
    M: Dynamics<NX, NU>,
{
    let (_, a, b) = jacobians(x, u, |xd, ud| model.derivative(xd, ud, t_s));
    (a, b)
}

/// `Phi(x, u, k)` and its Jacobians `A_D(k) = dPhi/dx`, `B_D(k) = dPhi/du` (Eq. (6)).
pub fn discrete_jacobians<M, const NX: usize, const NU: usize>(
    model: &M,
    disc: &Discretization,
    x: &[f64; NX],
    u: &[f64; NU],
    k: usize,
) -> ([f64; NX], Matrix<NX, NX>, Matrix<NX, NU>)
where
    M: Dynamics<NX, NU>,
{
    jacobians(x, u, |xd, ud| step(model, disc, xd, ud, k))
}

/// The model linearised along a reference `(x*(k), u*(k))`, `k = 0..N`.
#[derive(Clone, Debug, PartialEq)]
pub struct Linearization<const NX: usize, const NU: usize> {
    /// `A_D(k)`, `k = 0..N`.
    pub a: Vec<Matrix<NX, NX>>,
    /// `B_D(k)`, `k = 0..N`.
    pub b: Vec<Matrix<NX, NU>>,
    /// `Phi(x*(k), u*(k), k) - x*(k+1)`: zero for a reference made with the same step map; a
    /// non-zero defect shows up in the learner as a fake disturbance.
    pub defect: Vec<[f64; NX]>,
}

/// Linearise along a reference of states `x*(0..=N)` and inputs `u*(0..N)`.
pub fn linearize_along<M, const NX: usize, const NU: usize>(
    model: &M,
    disc: &Discretization,
    states: &[[f64; NX]],
    inputs: &[[f64; NU]],
) -> Result<Linearization<NX, NU>, LinearizeError>
where
    M: Dynamics<NX, NU>,
{
    if states.len() != inputs.len() + 1 {
        return Err(LinearizeError::Length { inputs: inputs.len(), states: states.len() });
    }
    let mut lin = Linearization {
        a: Vec::with_capacity(inputs.len()),
        b: Vec::with_capacity(inputs.len()),
        defect: Vec::with_capacity(inputs.len()),
    };
    for (k, u) in inputs.iter().enumerate() {
        let (next, a, b) = discrete_jacobians(model, disc, &states[k], u, k);
        let finite = a.iter().flatten().chain(b.iter().flatten()).all(|v| v.is_finite());
        if !finite {
            return Err(LinearizeError::NotFinite { sample: k });
        }
        lin.a.push(a);
        lin.b.push(b);
        lin.defect.push(std::array::from_fn(|i| next[i] - states[k + 1][i]));
    }
    Ok(lin)
}
