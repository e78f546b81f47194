//! `LiftedSystem`: F, G, H and d0 of Eqs. (9)-(11).

use crate::LiftedError;
use crate::shape::{check_dims, check_len, mismatch};
use faer::linalg::matmul::matmul;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Col, ColMut, ColRef, Mat, MatRef, Par};
use ilc_dynamics::OutputSelection;
use ilc_dynamics::linearize::Linearization;
use rayon::prelude::*;

/// The lifted system of one flight of `N` samples.
#[derive(Clone, Debug)]
pub struct LiftedSystem {
    a: Vec<Mat<f64>>,
    b: Vec<Mat<f64>>,
    c: Mat<f64>,
    d: Mat<f64>,
    x0: Col<f64>,
    d0: Col<f64>,
}

/// Rejects the first entry of `m` that is not finite, naming it `what[(i, j)]`.
fn check_finite(what: impl Fn() -> String, m: MatRef<'_, f64>) -> Result<(), LiftedError> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let value = m[(i, j)];
            if !value.is_finite() {
                return Err(LiftedError::Value {
                    what: format!("{}[({i}, {j})]", what()),
                    value,
                    expected: "a finite number",
                });
            }
        }
    }
    Ok(())
}

/// `out = m v` for a small dense block and a vector segment.
fn block_times(m: MatRef<'_, f64>, v: ColRef<'_, f64>, mut out: ColMut<'_, f64>, accumulate: bool) {
    for i in 0..m.nrows() {
        let mut sum = if accumulate { out[i] } else { 0.0 };
        for j in 0..m.ncols() {
            sum += m[(i, j)] * v[j];
        }
        out[i] = sum;
    }
}

/// `out = m^T v` for a small dense block and a vector segment.
fn block_transpose_times(
    m: MatRef<'_, f64>,
    v: ColRef<'_, f64>,
    mut out: ColMut<'_, f64>,
    accumulate: bool,
) {
    for j in 0..m.ncols() {
        let mut sum = if accumulate { out[j] } else { 0.0 };
        for i in 0..m.nrows() {
            sum += m[(i, j)] * v[i];
        }
        out[j] = sum;
    }
}

impl LiftedSystem {
    /// A lifted system from `A_D(k)`, `B_D(k)` (`k = 0..N`), the output matrices `C_D`, `D_D`
    /// (time-invariant) and the initial deviation `x~(0)`.
    ///
    /// # Errors
    /// [`LiftedError::Value`] naming the first entry of a matrix or of `x~(0)` that is not
    /// finite.
    ///
    /// # Panics
    /// If the sizes do not fit together: no `A_D`, a different number of `B_D`, an `A_D(k)`
    /// that is not `n_x x n_x` (`n_x` of `A_D(0)`), a `B_D(k)` not `n_x x n_u` (`n_u` of
    /// `B_D(0)`), `C_D` not `n_y x n_x`, `D_D` not `n_y x n_u`, or `x~(0)` not `n_x` long.
    #[track_caller]
    pub fn new(
        a: Vec<Mat<f64>>,
        b: Vec<Mat<f64>>,
        c: Mat<f64>,
        d: Mat<f64>,
        x0_deviation: ColRef<'_, f64>,
    ) -> Result<Self, LiftedError> {
        let n = a.len();
        if n == 0 {
            mismatch("A_D", "at least one sample", "none");
        }
        if b.len() != n {
            mismatch("B_D", format_args!("{n} matrices (one per A_D)"), b.len());
        }
        let nx = a[0].nrows();
        let nu = b[0].ncols();
        for (k, (ak, bk)) in a.iter().zip(&b).enumerate() {
            check_dims(format_args!("A_D({k})"), (nx, nx), (ak.nrows(), ak.ncols()));
            check_dims(format_args!("B_D({k})"), (nx, nu), (bk.nrows(), bk.ncols()));
        }
        check_dims("C_D", (c.nrows(), nx), (c.nrows(), c.ncols()));
        check_dims("D_D", (c.nrows(), nu), (d.nrows(), d.ncols()));
        check_len("x~(0)", nx, x0_deviation.nrows());
        for (k, (ak, bk)) in a.iter().zip(&b).enumerate() {
            check_finite(|| format!("A_D({k})"), ak.as_ref())?;
            check_finite(|| format!("B_D({k})"), bk.as_ref())?;
        }
        check_finite(|| "C_D".into(), c.as_ref())?;
        check_finite(|| "D_D".into(), d.as_ref())?;
        check_finite(|| "x~(0)".into(), x0_deviation.as_mat())?;
        let d0 = free_response_of(&a, x0_deviation);
        Ok(Self { a, b, c, d, x0: x0_deviation.to_owned(), d0 })
    }

    /// The lifted system of a linearisation along a reference, with the measured states of
    /// `output` and the initial deviation `x~(0)`.
    ///
    /// # Errors
    /// As [`LiftedSystem::new`]: a Jacobian or `x~(0)` entry that is not finite.
    ///
    /// # Panics
    /// If `output` selects from a number of states other than `NX`, or the linearisation has
    /// no samples.
    #[track_caller]
    pub fn from_linearization<const NX: usize, const NU: usize>(
        lin: &Linearization<NX, NU>,
        output: &OutputSelection,
        x0_deviation: &[f64; NX],
    ) -> Result<Self, LiftedError> {
        if output.nx() != NX {
            mismatch("output selection", format_args!("{NX} states"), output.nx());
        }
        let a = lin.a.iter().map(|m| Mat::from_fn(NX, NX, |i, j| m[i][j])).collect();
        let b = lin.b.iter().map(|m| Mat::from_fn(NX, NU, |i, j| m[i][j])).collect();
        let c_rows = output.c_d();
        let c = Mat::from_fn(output.ny(), NX, |i, j| c_rows[i][j]);
        let d = Mat::zeros(output.ny(), NU);
        let x0 = Col::from_fn(NX, |i| x0_deviation[i]);
        Self::new(a, b, c, d, x0.as_ref())
    }

    /// Number of samples `N`.
    pub fn n(&self) -> usize {
        self.a.len()
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.a[0].nrows()
    }

    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.b[0].ncols()
    }

    /// Number of outputs.
    pub fn ny(&self) -> usize {
        self.c.nrows()
    }

    /// `A_D(k)`.
    pub fn a(&self, k: usize) -> MatRef<'_, f64> {
        self.a[k].as_ref()
    }

    /// `B_D(k)`.
    pub fn b(&self, k: usize) -> MatRef<'_, f64> {
        self.b[k].as_ref()
    }

    /// `C_D`.
    pub fn c(&self) -> MatRef<'_, f64> {
        self.c.as_ref()
    }

    /// `D_D`.
    pub fn d(&self) -> MatRef<'_, f64> {
        self.d.as_ref()
    }

    /// The initial deviation `x~(0)` (length `n_x`).
    pub fn x0_deviation(&self) -> ColRef<'_, f64> {
        self.x0.as_ref()
    }

    /// The free response `d0` to the initial deviation (length `N n_x`).
    pub fn d0(&self) -> ColRef<'_, f64> {
        self.d0.as_ref()
    }

    /// The free response of Eq. (10) to an initial deviation `x~(0) = x0` (`n_x`, state
    /// units): `d0 = [A_D(0) x0; A_D(1) A_D(0) x0; ...; A_D(N-1) ... A_D(0) x0]` (length
    /// `N n_x`, the layout `x~(1..=N)` of Eq. (9)), by the forward recursion
    /// `z(k+1) = A_D(k) z(k)`, `z(0) = x0`: O(N n_x^2). Of a closed loop
    /// ([`crate::closed_loop`]) it is the response under the feedback, `A_D - B_D K`.
    /// The system's own [`LiftedSystem::d0`] is `free_response(x0_deviation())`, bit for
    /// bit; this gives the free response of any other initial deviation on the same model,
    /// such as a flight's measured one.
    ///
    /// # Panics
    /// If `x0` is not `n_x` long.
    #[track_caller]
    pub fn free_response(&self, x0: ColRef<'_, f64>) -> Col<f64> {
        check_len("x~(0)", self.nx(), x0.nrows());
        free_response_of(&self.a, x0)
    }

    /// `x = F u` by the forward sweep `z(k+1) = A_D(k) z(k) + B_D(k) u~(k)`, `z(0) = 0`:
    /// O(N n_x (n_x + n_u)).
    ///
    /// # Panics
    /// If `u` is not `N n_u` long or `out` not `N n_x`.
    #[track_caller]
    pub fn apply_f_into(&self, u: ColRef<'_, f64>, mut out: ColMut<'_, f64>) {
        let (n, nx, nu) = (self.n(), self.nx(), self.nu());
        check_len("u", n * nu, u.nrows());
        check_len("out", n * nx, out.nrows());
        for k in 0..n {
            let (done, rest) = out.rb_mut().split_at_row_mut(k * nx);
            let mut block = rest.subrows_mut(0, nx);
            block_times(self.b[k].as_ref(), u.subrows(k * nu, nu), block.rb_mut(), false);
            if k > 0 {
                block_times(self.a[k].as_ref(), done.rb().subrows((k - 1) * nx, nx), block, true);
            }
        }
    }

    /// `F u` (see [`LiftedSystem::apply_f_into`]).
    ///
    /// # Panics
    /// If `u` is not `N n_u` long.
    #[track_caller]
    pub fn apply_f(&self, u: ColRef<'_, f64>) -> Col<f64> {
        let mut out = Col::zeros(self.n() * self.nx());
        self.apply_f_into(u, out.as_mut());
        out
    }

    /// `F^T v` by the backward sweep `mu(N) = v(N)`, `mu(l) = v(l) + A_D(l)^T mu(l+1)`, block
    /// `m` of the result `B_D(m-1)^T mu(m)`: O(N n_x (n_x + n_u)).
    ///
    /// # Panics
    /// If `v` is not `N n_x` long or `out` not `N n_u`.
    #[track_caller]
    pub fn apply_f_transpose_into(&self, v: ColRef<'_, f64>, mut out: ColMut<'_, f64>) {
        let (n, nx, nu) = (self.n(), self.nx(), self.nu());
        check_len("v", n * nx, v.nrows());
        check_len("out", n * nu, out.nrows());
        let mut mu = Col::<f64>::zeros(nx);
        let mut next = Col::<f64>::zeros(nx);
        for k in (0..n).rev() {
            // mu for block k (x~(k+1)): v_k + A_D(k+1)^T mu_{k+1}.
            next.copy_from(v.subrows(k * nx, nx));
            if k + 1 < n {
                block_transpose_times(self.a[k + 1].as_ref(), mu.as_ref(), next.as_mut(), true);
            }
            std::mem::swap(&mut mu, &mut next);
            block_transpose_times(
                self.b[k].as_ref(),
                mu.as_ref(),
                out.rb_mut().subrows_mut(k * nu, nu),
                false,
            );
        }
    }

    /// `F^T v` (see [`LiftedSystem::apply_f_transpose_into`]).
    ///
    /// # Panics
    /// If `v` is not `N n_x` long.
    #[track_caller]
    pub fn apply_f_transpose(&self, v: ColRef<'_, f64>) -> Col<f64> {
        let mut out = Col::zeros(self.n() * self.nu());
        self.apply_f_transpose_into(v, out.as_mut());
        out
    }

    /// The predicted deviations `x = F u + d0` (Eq. (10)).
    ///
    /// # Panics
    /// If `u` is not `N n_u` long.
    #[track_caller]
    pub fn predict(&self, u: ColRef<'_, f64>) -> Col<f64> {
        let mut x = self.apply_f(u);
        x += &self.d0;
        x
    }

    /// The outputs `y = G x + H u` (Eq. (10)), block by block.
    ///
    /// # Panics
    /// If `x` is not `N n_x` long or `u` not `N n_u`.
    #[track_caller]
    pub fn output(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> Col<f64> {
        let (n, nx, nu, ny) = (self.n(), self.nx(), self.nu(), self.ny());
        check_len("x", n * nx, x.nrows());
        check_len("u", n * nu, u.nrows());
        let mut y = Col::zeros(n * ny);
        for k in 0..n {
            let mut block = y.as_mut().subrows_mut(k * ny, ny);
            block_times(self.c.as_ref(), x.subrows(k * nx, nx), block.rb_mut(), false);
            block_times(self.d.as_ref(), u.subrows(k * nu, nu), block, true);
        }
        y
    }

    /// The dense `F` (`N n_x x N n_u`, Eq. (11)), built column block by column block by the
    /// recursion `F(l,m) = A_D(l-1) F(l-1,m)`, `F(m,m) = B_D(m-1)`; the column blocks run in
    /// parallel. Memory `N^2 n_x n_u` doubles: ask for it only where a dense form is needed.
    pub fn f_dense(&self) -> Mat<f64> {
        let (n, nx, nu) = (self.n(), self.nx(), self.nu());
        let mut f = Mat::<f64>::zeros(n * nx, n * nu);
        f.as_mut().par_col_chunks_mut(nu).enumerate().for_each(|(m, mut column)| {
            column.rb_mut().submatrix_mut(m * nx, 0, nx, nu).copy_from(self.b[m].as_ref());
            for l in m + 1..n {
                let (above, below) = column.rb_mut().split_at_row_mut(l * nx);
                matmul(
                    below.submatrix_mut(0, 0, nx, nu),
                    Accum::Replace,
                    self.a[l].as_ref(),
                    above.rb().submatrix((l - 1) * nx, 0, nx, nu),
                    1.0,
                    Par::Seq,
                );
            }
        });
        f
    }

    /// The dense block-diagonal `G` (`N n_y x N n_x`).
    pub fn g_dense(&self) -> Mat<f64> {
        block_diagonal(self.c.as_ref(), self.n())
    }

    /// The dense block-diagonal `H` (`N n_y x N n_u`).
    pub fn h_dense(&self) -> Mat<f64> {
        block_diagonal(self.d.as_ref(), self.n())
    }
}

/// `[A_D(0) x0; A_D(1) A_D(0) x0; ...]` of Eq. (10) by the forward recursion (sizes checked
/// by the caller).
fn free_response_of(a: &[Mat<f64>], x0: ColRef<'_, f64>) -> Col<f64> {
    let nx = x0.nrows();
    let mut d0 = Col::<f64>::zeros(a.len() * nx);
    let mut previous = x0.to_owned();
    for (k, ak) in a.iter().enumerate() {
        let mut block = d0.as_mut().subrows_mut(k * nx, nx);
        block_times(ak.as_ref(), previous.as_ref(), block.rb_mut(), false);
        previous = block.to_owned();
    }
    d0
}

fn block_diagonal(block: MatRef<'_, f64>, n: usize) -> Mat<f64> {
    let (r, c) = (block.nrows(), block.ncols());
    let mut m = Mat::zeros(n * r, n * c);
    for k in 0..n {
        m.as_mut().submatrix_mut(k * r, k * c, r, c).copy_from(block);
    }
    m
}
