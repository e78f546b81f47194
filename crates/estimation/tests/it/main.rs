//! Integration tests of ilc-estimation: the Kalman filter of Eqs. (13)-(14) against closed
//! forms, Riccati fixed points, the dense path and hand-built lifted products.

mod cross_check;
mod errors;
mod kalman;
mod measurement;

use faer::linalg::solvers::DenseSolveCore;
use faer::{Col, ColRef, Mat, MatRef, Side};
use ilc_estimation::{Covariance, KalmanSettings, OmegaSchedule};

/// splitmix64: a seeded generator good enough for test matrices, with no dependency.
pub struct Rng(u64);

impl Rng {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    /// A matrix of uniform entries in [-1, 1).
    pub fn mat(&mut self, rows: usize, cols: usize) -> Mat<f64> {
        Mat::from_fn(rows, cols, |_, _| self.uniform())
    }

    /// A vector of uniform entries in [-1, 1).
    pub fn col(&mut self, len: usize) -> Col<f64> {
        Col::from_fn(len, |_| self.uniform())
    }

    /// A full (non-diagonal) SPD matrix `scale (B B^T / n + 0.2 I)`, exactly symmetric, with
    /// eigenvalues in about `[0.2, 2] scale`.
    pub fn spd(&mut self, n: usize, scale: f64) -> Mat<f64> {
        let b = self.mat(n, n);
        let bbt = &b * b.transpose();
        Mat::from_fn(n, n, |i, j| {
            let sym = 0.5 * (bbt[(i, j)] + bbt[(j, i)]) / n as f64;
            scale * (sym + if i == j { 0.2 } else { 0.0 })
        })
    }
}

/// A `Covariance` from a test matrix known to be SPD.
pub fn covariance(m: &Mat<f64>) -> Covariance {
    Covariance::from_matrix(m.as_ref()).expect("test matrices are SPD")
}

/// Block settings from three SPD test matrices.
pub fn settings(
    p0: &Mat<f64>,
    omega: &Mat<f64>,
    measurement: &Mat<f64>,
    schedule: OmegaSchedule,
) -> KalmanSettings {
    KalmanSettings {
        p0: covariance(p0),
        omega: covariance(omega),
        measurement: covariance(measurement),
        omega_schedule: schedule,
    }
}

/// `max_i |v_i|`.
pub fn max_abs_col(v: ColRef<'_, f64>) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// `max_ij |m_ij|`.
pub fn max_abs(m: MatRef<'_, f64>) -> f64 {
    let mut out = 0.0_f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            out = out.max(m[(i, j)].abs());
        }
    }
    out
}

/// `max |a - b| / max |b|`: a norm-wise relative difference, robust to entries near zero.
pub fn relative_difference(a: ColRef<'_, f64>, b: ColRef<'_, f64>) -> f64 {
    assert_eq!(a.nrows(), b.nrows());
    let diff = Col::from_fn(a.nrows(), |i| a[i] - b[i]);
    max_abs_col(diff.as_ref()) / max_abs_col(b)
}

/// The inverse of an SPD matrix (test side only: the library never inverts).
pub fn spd_inverse(m: MatRef<'_, f64>) -> Mat<f64> {
    m.llt(Side::Lower).expect("SPD").inverse()
}

/// Whether `m` is exactly symmetric and has a Cholesky factorisation.
pub fn symmetric_positive_definite(m: MatRef<'_, f64>) -> bool {
    let n = m.nrows();
    let symmetric = (0..n).all(|j| (0..j).all(|i| m[(i, j)] == m[(j, i)]));
    symmetric && m.llt(Side::Lower).is_ok()
}
