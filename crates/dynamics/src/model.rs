//! The model trait, the RK4 step map with zero-order-hold inputs, and rollouts.

use ilc_atmosphere::Scalar;

/// Continuous dynamics `x' = f(x, u, t)` (paper Eq. (1)) with `NX` states and `NU` inputs.
pub trait Dynamics<const NX: usize, const NU: usize> {
    /// Names of the states, in layout order, with units (for reports).
    const STATE_NAMES: [&'static str; NX];
    /// Names of the inputs, in layout order, with units.
    const INPUT_NAMES: [&'static str; NU];

    /// The state derivative at time `t_s`.
    fn derivative<S: Scalar>(&self, x: &[S; NX], u: &[S; NU], t_s: f64) -> [S; NX];
}

/// How a model is discretised: the step `x(k+1) = Phi(x(k), u(k), k)` of paper Eq. (6) holds
/// the input over `dt_s` and integrates by classical RK4 in `substeps` equal sub-steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Discretization {
    /// Sample time, s.
    pub dt_s: f64,
    /// RK4 sub-steps per sample (at least 1).
    pub substeps: usize,
}

impl Discretization {
    /// `dt_s` with one RK4 step per sample.
    pub fn new(dt_s: f64) -> Self {
        Self { dt_s, substeps: 1 }
    }
}

fn axpy<S: Scalar, const N: usize>(x: &[S; N], a: f64, k: &[S; N]) -> [S; N] {
    std::array::from_fn(|i| x[i] + k[i] * a)
}

/// One sample of the step map from sample `k` (time `k dt`).
pub fn step<M, S, const NX: usize, const NU: usize>(
    model: &M,
    disc: &Discretization,
    x: &[S; NX],
    u: &[S; NU],
    k: usize,
) -> [S; NX]
where
    M: Dynamics<NX, NU>,
    S: Scalar,
{
    let substeps = disc.substeps.max(1);
    let h = disc.dt_s / substeps as f64;
    let mut state = *x;
    for j in 0..substeps {
        let t = k as f64 * disc.dt_s + j as f64 * h;
        let k1 = model.derivative(&state, u, t);
        let k2 = model.derivative(&axpy(&state, h / 2.0, &k1), u, t + h / 2.0);
        let k3 = model.derivative(&axpy(&state, h / 2.0, &k2), u, t + h / 2.0);
        let k4 = model.derivative(&axpy(&state, h, &k3), u, t + h);
        state = std::array::from_fn(|i| {
            state[i] + (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + k4[i]) * (h / 6.0)
        });
    }
    state
}

/// The states `x(0..=N)` from `x0` under the inputs `u(0..N)`.
pub fn rollout<M, const NX: usize, const NU: usize>(
    model: &M,
    disc: &Discretization,
    x0: &[f64; NX],
    inputs: &[[f64; NU]],
) -> Vec<[f64; NX]>
where
    M: Dynamics<NX, NU>,
{
    let mut states = Vec::with_capacity(inputs.len() + 1);
    states.push(*x0);
    for (k, u) in inputs.iter().enumerate() {
        let next = step(model, disc, &states[k], u, k);
        states.push(next);
    }
    states
}
