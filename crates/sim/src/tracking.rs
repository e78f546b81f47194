//! The aircraft's own trajectory tracking controller: a time-varying LQR designed on the
//! nominal linearised model, following a reference state trajectory with a feedforward input.
//!
//! With `u(k) = u_ff(k) + K(k) (r(k) - x_meas(k))`, the closed loop of the linearised model is
//! `x~(k+1) = (A_D(k) - B_D(k) K(k)) x~(k) + B_D(k) K(k) r~(k)`: a lifted system whose input is
//! the reference deviation `r~`, which is what the learner updates in the non-intrusive mode.

use crate::simulator::Controller;
use ilc_dynamics::linearize::Matrix;
use ilc_dynamics::vertical::{NU, NX};

/// The gains `K(k)` (`n_u x n_x`) of the finite-horizon LQR minimising
/// `sum_k x~(k)^T Q x~(k) + u~(k)^T R u~(k)` (plus `x~(N)^T Q x~(N)`) for the linearised
/// model `x~(k+1) = A(k) x~(k) + B(k) u~(k)`, with `Q = diag(q)`, `R = diag(r)`, by the
/// backward Riccati recursion `K(k) = (R + B^T P B)^-1 B^T P A`,
/// `P(k) = Q + A^T P (A - B K(k))`, `P = P(k+1)`, `P(N) = Q`. Needs `r > 0`, `q >= 0`.
pub fn lqr_gains(
    a: &[Matrix<NX, NX>],
    b: &[Matrix<NX, NU>],
    q: &[f64; NX],
    r: &[f64; NU],
) -> Vec<Matrix<NU, NX>> {
    let n = a.len();
    let mut p: Matrix<NX, NX> = [[0.0; NX]; NX];
    for i in 0..NX {
        p[i][i] = q[i];
    }
    let mut gains = vec![[[0.0; NX]; NU]; n];
    for k in (0..n).rev() {
        let (ak, bk) = (&a[k], &b[k]);
        // PB = P B (NX x NU), S = R + B^T P B (NU x NU), G = B^T P A (NU x NX).
        let mut pb = [[0.0; NU]; NX];
        for i in 0..NX {
            for j in 0..NU {
                pb[i][j] = (0..NX).map(|l| p[i][l] * bk[l][j]).sum();
            }
        }
        let mut s = [[0.0; NU]; NU];
        for i in 0..NU {
            for j in 0..NU {
                s[i][j] = (0..NX).map(|l| bk[l][i] * pb[l][j]).sum::<f64>();
            }
            s[i][i] += r[i];
        }
        let mut g = [[0.0; NX]; NU];
        for i in 0..NU {
            for j in 0..NX {
                g[i][j] = (0..NX).map(|l| pb[l][i] * ak[l][j]).sum();
            }
        }
        // K = S^-1 G (S is 2 x 2, symmetric positive definite).
        let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
        let inv = [[s[1][1] / det, -s[0][1] / det], [-s[1][0] / det, s[0][0] / det]];
        let mut gain = [[0.0; NX]; NU];
        for i in 0..NU {
            for j in 0..NX {
                gain[i][j] = (0..NU).map(|l| inv[i][l] * g[l][j]).sum();
            }
        }
        // P = Q + A^T P (A - B K).
        let mut closed = *ak;
        for i in 0..NX {
            for j in 0..NX {
                closed[i][j] -= (0..NU).map(|l| bk[i][l] * gain[l][j]).sum::<f64>();
            }
        }
        let mut next = [[0.0; NX]; NX];
        for i in 0..NX {
            for j in 0..NX {
                let mut sum = 0.0;
                for l in 0..NX {
                    let pc: f64 = (0..NX).map(|m| p[l][m] * closed[m][j]).sum();
                    sum += ak[l][i] * pc;
                }
                next[i][j] = sum + if i == j { q[i] } else { 0.0 };
            }
        }
        // Symmetrise against round-off.
        let next: Matrix<NX, NX> =
            std::array::from_fn(|i| std::array::from_fn(|j| 0.5 * (next[i][j] + next[j][i])));
        p = next;
        gains[k] = gain;
    }
    gains
}

/// The tracking law `u(k) = u_ff(k) + K(k) (r(k) - x_meas(k))`.
pub struct Tracking<'a> {
    /// The reference states `r(k)`, `k = 0..N`.
    pub reference: &'a [[f64; NX]],
    /// The feedforward inputs `u_ff(k)`.
    pub feedforward: &'a [[f64; NU]],
    /// The gains `K(k)`.
    pub gains: &'a [Matrix<NU, NX>],
}

impl Controller for Tracking<'_> {
    fn command(&mut self, k: usize, measured: &[f64; NX]) -> [f64; NU] {
        let (r, ff, gain) = (&self.reference[k], &self.feedforward[k], &self.gains[k]);
        std::array::from_fn(|i| {
            ff[i] + (0..NX).map(|j| gain[i][j] * (r[j] - measured[j])).sum::<f64>()
        })
    }
}
