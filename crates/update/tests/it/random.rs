//! Seeded random problems: stable linear time-varying systems and disturbances.

use faer::{Col, Mat};
use ilc_lifted::LiftedSystem;

/// splitmix64: a tiny portable generator, so the tests need no RNG dependency.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// A stable LTV system: `A(k) = 0.6 I + E` with `|E_ij| <= 0.35 / n_x` (infinity norm below
/// 0.95), `B(k)` uniform, all states measured.
pub fn stable_ltv(rng: &mut Rng, n: usize, nx: usize, nu: usize) -> LiftedSystem {
    let a = (0..n)
        .map(|_| {
            Mat::from_fn(nx, nx, |i, j| {
                0.35 / nx as f64 * rng.uniform() + if i == j { 0.6 } else { 0.0 }
            })
        })
        .collect();
    let b = (0..n).map(|_| Mat::from_fn(nx, nu, |_, _| rng.uniform())).collect();
    let x0 = Col::from_fn(nx, |_| 0.1 * rng.uniform());
    LiftedSystem::new(a, b, Mat::identity(nx, nx), Mat::zeros(nx, nu), x0.as_ref())
        .expect("consistent sizes")
}

/// A disturbance estimate of `len` entries of magnitude up to `scale`.
pub fn disturbance(rng: &mut Rng, len: usize, scale: f64) -> Col<f64> {
    Col::from_fn(len, |_| scale * rng.uniform())
}
