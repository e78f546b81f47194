//! `KalmanFilter`: Eq. (14) flight after flight, in block-diagonal or dense form.

use crate::covariance::{cholesky, cholesky_scratch, validated_spd};
use crate::{DenseKalmanSettings, EstimationError, KalmanSettings, OmegaSchedule, check_finite};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::solve::solve_in_place_with_conj;
use faer::linalg::matmul::matmul;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Col, ColMut, ColRef, Conj, Mat, MatMut, MatRef, Par};
use ilc_lifted::shape::{check_dims, check_len, mismatch};

/// The trial-domain Kalman filter of Eqs. (13)-(14): the estimate `d^_j` of the repetitive
/// disturbance (`N` blocks of `n_x` entries, state units) and its covariance `P_j`, updated
/// once per flight from the input-free measurement `z_j` (`N` blocks of `n_y` entries for the
/// block form, `m` entries for a general `G`).
///
/// Two representations behind one type:
/// * **block** ([`KalmanFilter::block`]): `G = blockdiag(C_D)` and per-sample `P_0`, `Omega`,
///   `M`, so that `P_j = blockdiag(P_j(k))` for all `j` and the update runs sample by sample:
///   `N n_x^2` doubles of covariance and `O(N (n_x^3 + n_y^3))` work per flight. The form to
///   use with a [`LiftedSystem`](ilc_lifted::LiftedSystem).
/// * **dense** ([`KalmanFilter::dense`]): any `G` (`m x N n_x`) and full covariances:
///   six `n x n` matrices (`n = N n_x`), four `n x m` and two `m x m`, and
///   `O(n^3 + m^3)` work per flight.
///
/// All work matrices are allocated at construction and reused by every update. An update
/// that fails (bad `z`, a covariance that loses positive definiteness) returns an error and
/// leaves the filter as it was.
#[derive(Clone, Debug)]
pub struct KalmanFilter {
    n: usize,
    nx: usize,
    flights: usize,
    omega_schedule: OmegaSchedule,
    d_hat: Col<f64>,
    d_next: Col<f64>,
    form: Form,
}

#[derive(Clone, Debug)]
enum Form {
    Block(BlockForm),
    Dense(DenseForm),
}

/// Stack memory for the sequential Cholesky kernels, allocated once.
struct Scratch {
    req: StackReq,
    buffer: MemBuffer,
}

impl Scratch {
    fn new(req: StackReq) -> Self {
        Self { req, buffer: MemBuffer::new(req) }
    }

    fn stack(&mut self) -> &mut MemStack {
        MemStack::new(&mut self.buffer)
    }
}

impl Clone for Scratch {
    fn clone(&self) -> Self {
        Self::new(self.req)
    }
}

impl std::fmt::Debug for Scratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scratch").field("req", &self.req).finish()
    }
}

/// The work matrices of one update of Eq. (14) with `n` states and `m` measurements.
#[derive(Clone, Debug)]
struct Work {
    /// `P^-` (`n x n`).
    prior: Mat<f64>,
    /// `P^- G^T` (`n x m`).
    prior_gt: Mat<f64>,
    /// `S`, then its lower Cholesky factor (`m x m`).
    s: Mat<f64>,
    /// `K^T = S^{-1} G P^-` (`m x n`).
    gain_t: Mat<f64>,
    /// `I - K G` (`n x n`).
    closed: Mat<f64>,
    /// `(I - K G) P^-`, then the Cholesky factor of `P_j` (`n x n`).
    product: Mat<f64>,
    /// `K M` (`n x m`).
    gain_m: Mat<f64>,
    /// `z - G d^` (`m`).
    innovation: Col<f64>,
    scratch: Scratch,
}

impl Work {
    fn new(n: usize, m: usize) -> Self {
        Self {
            prior: Mat::zeros(n, n),
            prior_gt: Mat::zeros(n, m),
            s: Mat::zeros(m, m),
            gain_t: Mat::zeros(m, n),
            closed: Mat::zeros(n, n),
            product: Mat::zeros(n, n),
            gain_m: Mat::zeros(n, m),
            innovation: Col::zeros(m),
            scratch: Scratch::new(StackReq::any_of(&[cholesky_scratch(n), cholesky_scratch(m)])),
        }
    }
}

#[derive(Clone, Debug)]
struct BlockForm {
    /// `C_D` (`n_y x n_x`).
    c: Mat<f64>,
    omega: Mat<f64>,
    measurement: Mat<f64>,
    /// `P_j(k)` side by side: block `k` in columns `k n_x .. (k+1) n_x` (`n_x x N n_x`).
    p: Mat<f64>,
    p_next: Mat<f64>,
    work: Work,
}

#[derive(Clone, Debug)]
struct DenseForm {
    g: Mat<f64>,
    omega: Mat<f64>,
    measurement: Mat<f64>,
    p: Mat<f64>,
    p_next: Mat<f64>,
    work: Work,
    par: Par,
}

/// Why one update of Eq. (14) failed: the Cholesky factorisation of `S` or of `P_j`.
enum UpdateFailure {
    InnovationCovariance(usize),
    Covariance(usize),
}

impl UpdateFailure {
    fn into_error(self, flight: usize, sample: Option<usize>) -> EstimationError {
        let what = match self {
            Self::InnovationCovariance(pivot) => {
                format!("innovation covariance S (pivot {pivot} not positive and finite)")
            }
            Self::Covariance(pivot) => {
                format!("updated covariance P (pivot {pivot} not positive and finite)")
            }
        };
        EstimationError::NotPositiveDefinite { what, flight, sample }
    }
}

/// Eq. (14) for one filter: a sample's block on the block path (`g = C_D`), the whole
/// problem on the dense path. `d_next = d + K (z - G d)` and `p_next` the Joseph-form `P_j`
/// from `P_{j-1} = p` and `P^- = p + omega_factor * omega`. Leaves `p` and `d` untouched, so
/// the caller can discard a failed step.
#[allow(clippy::too_many_arguments)]
fn kalman_step(
    g: MatRef<'_, f64>,
    omega: MatRef<'_, f64>,
    omega_factor: f64,
    measurement: MatRef<'_, f64>,
    p: MatRef<'_, f64>,
    d: ColRef<'_, f64>,
    z: ColRef<'_, f64>,
    mut p_next: MatMut<'_, f64>,
    mut d_next: ColMut<'_, f64>,
    work: &mut Work,
    par: Par,
) -> Result<(), UpdateFailure> {
    let (m, n) = (g.nrows(), g.ncols());
    let Work { prior, prior_gt, s, gain_t, closed, product, gain_m, innovation, scratch } = work;

    // P^- = P_{j-1} + Omega_{j-1}.
    for j in 0..n {
        for i in 0..n {
            prior[(i, j)] = p[(i, j)] + omega_factor * omega[(i, j)];
        }
    }
    // S = G P^- G^T + M, factorised S = L L^T.
    matmul(prior_gt.as_mut(), Accum::Replace, prior.as_ref(), g.transpose(), 1.0, par);
    s.copy_from(measurement);
    matmul(s.as_mut(), Accum::Add, g, prior_gt.as_ref(), 1.0, par);
    cholesky(s.as_mut(), scratch.stack()).map_err(UpdateFailure::InnovationCovariance)?;
    // K^T = S^{-1} G P^- (P^- is symmetric), by two triangular solves with L.
    gain_t.copy_from(prior_gt.transpose());
    solve_in_place_with_conj(s.as_ref(), Conj::No, gain_t.as_mut(), par, scratch.stack());

    // d^_j = d^_{j-1} + K (z_j - G d^_{j-1}).
    for i in 0..m {
        let mut predicted = 0.0;
        for l in 0..n {
            predicted += g[(i, l)] * d[l];
        }
        innovation[i] = z[i] - predicted;
    }
    for l in 0..n {
        let mut correction = 0.0;
        for i in 0..m {
            correction += gain_t[(i, l)] * innovation[i];
        }
        d_next[l] = d[l] + correction;
    }

    // Joseph form P_j = (I - K G) P^- (I - K G)^T + K M K^T: a sum of two positive
    // semi-definite terms, so roundoff cannot make it indefinite the way (I - K G) P^- can
    // when M is small against G P^- G^T.
    closed.fill(0.0);
    for l in 0..n {
        closed[(l, l)] = 1.0;
    }
    matmul(closed.as_mut(), Accum::Add, gain_t.transpose(), g, -1.0, par);
    matmul(product.as_mut(), Accum::Replace, closed.as_ref(), prior.as_ref(), 1.0, par);
    matmul(p_next.rb_mut(), Accum::Replace, product.as_ref(), closed.transpose(), 1.0, par);
    matmul(gain_m.as_mut(), Accum::Replace, gain_t.transpose(), measurement, 1.0, par);
    matmul(p_next.rb_mut(), Accum::Add, gain_m.as_ref(), gain_t.as_ref(), 1.0, par);
    symmetrize(p_next.rb_mut());
    product.copy_from(p_next.rb());
    cholesky(product.as_mut(), scratch.stack()).map_err(UpdateFailure::Covariance)?;
    Ok(())
}

/// `a = (a + a^T) / 2` in place.
fn symmetrize(mut a: MatMut<'_, f64>) {
    for j in 0..a.ncols() {
        for i in 0..j {
            let mean = 0.5 * (a[(i, j)] + a[(j, i)]);
            a[(i, j)] = mean;
            a[(j, i)] = mean;
        }
    }
}

pub(crate) fn block_diagonal(block: MatRef<'_, f64>, n: usize) -> Mat<f64> {
    let (r, c) = (block.nrows(), block.ncols());
    let mut m = Mat::zeros(n * r, n * c);
    for k in 0..n {
        m.as_mut().submatrix_mut(k * r, k * c, r, c).copy_from(block);
    }
    m
}

#[track_caller]
fn check_samples(n: usize) {
    if n == 0 {
        mismatch("N", "at least one sample", 0);
    }
}

fn check_matrix_finite(what: &str, m: MatRef<'_, f64>) -> Result<(), EstimationError> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let value = m[(i, j)];
            if !value.is_finite() {
                return Err(EstimationError::Value {
                    what: format!("{what}[({i}, {j})]"),
                    value,
                    expected: "a finite number",
                });
            }
        }
    }
    Ok(())
}

/// Checks the per-sample `C_D` against the settings and `d^_0` against `N n_x` (panics on a
/// size that does not fit), then their values.
#[track_caller]
fn check_block_inputs(
    n: usize,
    c: MatRef<'_, f64>,
    settings: &KalmanSettings,
    d_hat0: ColRef<'_, f64>,
) -> Result<(), EstimationError> {
    check_samples(n);
    let nx = settings.p0.dim();
    let ny = settings.measurement.dim();
    check_dims("Omega (as P0)", (nx, nx), (settings.omega.dim(), settings.omega.dim()));
    check_dims("C_D (n_y of M by n_x of P0)", (ny, nx), (c.nrows(), c.ncols()));
    if d_hat0.nrows() != n * nx {
        mismatch(
            "d^_0",
            format_args!("{} entries (N = {n} samples of {nx} states)", n * nx),
            d_hat0.nrows(),
        );
    }
    check_matrix_finite("C_D", c)?;
    check_finite("d^_0", d_hat0.iter().copied())?;
    settings.omega_schedule.validate()
}

#[track_caller]
fn check_square(what: &str, m: &Mat<f64>, n: usize) {
    check_dims(what, (n, n), (m.nrows(), m.ncols()));
}

impl KalmanFilter {
    /// The block-diagonal filter for `n` samples: `G = blockdiag(C_D)` with the per-sample
    /// output matrix `c` (`n_y x n_x`, as [`LiftedSystem::c`](ilc_lifted::LiftedSystem::c)),
    /// `P_0`, `Omega`, `M` the per-sample blocks of `settings`, and the initial estimate
    /// `d_hat0` (`N n_x`, state units; zeros for no prior knowledge).
    ///
    /// With one set of settings and a time-invariant `C_D`, as here, the `N` covariance
    /// blocks evolve identically (the recursion of `P` does not see the data); they are
    /// kept per sample so that per-sample settings (a measurement noise that varies along
    /// the climb, say) fit without changing the layout.
    pub fn block(
        n: usize,
        c: MatRef<'_, f64>,
        settings: &KalmanSettings,
        d_hat0: ColRef<'_, f64>,
    ) -> Result<Self, EstimationError> {
        check_block_inputs(n, c, settings, d_hat0)?;
        let nx = settings.p0.dim();
        let mut p = Mat::zeros(nx, n * nx);
        for k in 0..n {
            p.as_mut().submatrix_mut(0, k * nx, nx, nx).copy_from(settings.p0.matrix());
        }
        Ok(Self {
            n,
            nx,
            flights: 0,
            omega_schedule: settings.omega_schedule,
            d_hat: d_hat0.to_owned(),
            d_next: d_hat0.to_owned(),
            form: Form::Block(BlockForm {
                c: c.to_owned(),
                omega: settings.omega.matrix().to_owned(),
                measurement: settings.measurement.matrix().to_owned(),
                p_next: p.clone(),
                p,
                work: Work::new(nx, c.nrows()),
            }),
        })
    }

    /// The dense filter for `n` samples of `N n_x = d_hat0.nrows()` states: any `g`
    /// (`m x N n_x`) and the full covariances of `settings` (`P_0`, `Omega`: `N n_x x N n_x`,
    /// `M`: `m x m`), each finite, symmetric (to `1e-12` of its largest entry, then
    /// symmetrised) and positive definite. `g` is taken by value because the filter keeps it
    /// (it is the largest matrix, `m x N n_x`). `n` fixes the lifted layout
    /// (`n_x = d_hat0.nrows() / n`) for [`KalmanFilter::covariance_block`]. Sequential unless
    /// [`KalmanFilter::with_parallelism`] says otherwise.
    ///
    /// # Errors
    /// A non-finite entry, a covariance that is not symmetric or not positive definite, or
    /// an invalid schedule.
    ///
    /// # Panics
    /// If `n` is 0, `d_hat0` is not a positive multiple of `n` long, `g` has no rows or not
    /// `d_hat0.nrows()` columns, `P_0` or `Omega` is not `N n_x x N n_x`, or `M` not `m x m`.
    #[track_caller]
    pub fn dense(
        n: usize,
        g: Mat<f64>,
        settings: &DenseKalmanSettings,
        d_hat0: ColRef<'_, f64>,
    ) -> Result<Self, EstimationError> {
        let DenseKalmanSettings { p0, omega, measurement, omega_schedule } = settings;
        let omega_schedule = *omega_schedule;
        check_samples(n);
        let states = d_hat0.nrows();
        if states == 0 || states % n != 0 {
            mismatch("d^_0", format_args!("a positive multiple of N = {n} entries"), states);
        }
        let m = g.nrows();
        if m == 0 || g.ncols() != states {
            mismatch(
                "G",
                format_args!("m x {states} with m >= 1 (columns as d^_0)"),
                format_args!("{} x {}", g.nrows(), g.ncols()),
            );
        }
        check_square("P0", p0, states);
        check_square("Omega", omega, states);
        check_square("M", measurement, m);
        check_finite("d^_0", d_hat0.iter().copied())?;
        check_matrix_finite("G", g.as_ref())?;
        let p = validated_spd("P0", p0.as_ref())?;
        let omega = validated_spd("Omega", omega.as_ref())?;
        let measurement = validated_spd("M", measurement.as_ref())?;
        omega_schedule.validate()?;
        Ok(Self {
            n,
            nx: states / n,
            flights: 0,
            omega_schedule,
            d_hat: d_hat0.to_owned(),
            d_next: d_hat0.to_owned(),
            form: Form::Dense(DenseForm {
                g,
                omega,
                measurement,
                p_next: p.clone(),
                p,
                work: Work::new(states, m),
                par: Par::Seq,
            }),
        })
    }

    /// The dense filter with the matrices the block settings stand for: `G = blockdiag(c)`,
    /// `P_0 = blockdiag(settings.p0)` and so on. The same filter as [`KalmanFilter::block`]
    /// at `O((N n_x)^2)` memory and `O((N n_x)^3)` work per flight; for cross-checks and for
    /// adding coupling between samples by hand.
    ///
    /// # Errors and panics
    /// As [`KalmanFilter::block`].
    #[track_caller]
    pub fn dense_from_block(
        n: usize,
        c: MatRef<'_, f64>,
        settings: &KalmanSettings,
        d_hat0: ColRef<'_, f64>,
    ) -> Result<Self, EstimationError> {
        check_block_inputs(n, c, settings, d_hat0)?;
        Self::dense(n, block_diagonal(c, n), &DenseKalmanSettings::from_block(n, settings), d_hat0)
    }

    /// The parallelism of the dense path's products (`Par::Seq` by default); the block path
    /// always runs sequentially, its blocks being a few states each.
    pub fn with_parallelism(mut self, par: Par) -> Self {
        if let Form::Dense(dense) = &mut self.form {
            dense.par = par;
        }
        self
    }

    /// One flight of Eq. (14) from the input-free measurement `z` of that flight (see
    /// [`input_free_measurement`](crate::input_free_measurement)), of length
    /// [`KalmanFilter::measurement_len`] and finite. On error the filter is unchanged; a
    /// covariance that is not positive definite names the flight (`flights() + 1`) and, on
    /// the block path, the sample.
    ///
    /// # Errors
    /// A non-finite entry of `z`, or a covariance that is not positive definite.
    ///
    /// # Panics
    /// If `z` is not [`KalmanFilter::measurement_len`] long.
    #[track_caller]
    pub fn update(&mut self, z: ColRef<'_, f64>) -> Result<(), EstimationError> {
        check_len("z", self.measurement_len(), z.nrows());
        check_finite("z", z.iter().copied())?;
        let flight = self.flights + 1;
        let omega_factor = self.omega_schedule.factor(flight);
        let nx = self.nx;
        match &mut self.form {
            Form::Block(block) => {
                let ny = block.c.nrows();
                for k in 0..self.n {
                    kalman_step(
                        block.c.as_ref(),
                        block.omega.as_ref(),
                        omega_factor,
                        block.measurement.as_ref(),
                        block.p.as_ref().submatrix(0, k * nx, nx, nx),
                        self.d_hat.as_ref().subrows(k * nx, nx),
                        z.subrows(k * ny, ny),
                        block.p_next.as_mut().submatrix_mut(0, k * nx, nx, nx),
                        self.d_next.as_mut().subrows_mut(k * nx, nx),
                        &mut block.work,
                        Par::Seq,
                    )
                    .map_err(|failure| failure.into_error(flight, Some(k)))?;
                }
                check_finite("updated estimate d^", self.d_next.iter().copied())?;
                std::mem::swap(&mut block.p, &mut block.p_next);
            }
            Form::Dense(dense) => {
                kalman_step(
                    dense.g.as_ref(),
                    dense.omega.as_ref(),
                    omega_factor,
                    dense.measurement.as_ref(),
                    dense.p.as_ref(),
                    self.d_hat.as_ref(),
                    z,
                    dense.p_next.as_mut(),
                    self.d_next.as_mut(),
                    &mut dense.work,
                    dense.par,
                )
                .map_err(|failure| failure.into_error(flight, None))?;
                check_finite("updated estimate d^", self.d_next.iter().copied())?;
                std::mem::swap(&mut dense.p, &mut dense.p_next);
            }
        }
        std::mem::swap(&mut self.d_hat, &mut self.d_next);
        self.flights = flight;
        Ok(())
    }

    /// Adds `variance` (`N n_x`, state units squared, finite and >= 0) to the diagonal of the
    /// covariance before the next flight's update: process noise beyond `Omega` that the
    /// caller knows of for this flight alone, e.g. the uncertainty of the model's response to
    /// the change of input since the last measured flight (the disturbance `d = x - F u` of a
    /// model whose `F` is off moves when `u` does). On error the filter is unchanged.
    ///
    /// # Errors
    /// A negative or non-finite entry.
    ///
    /// # Panics
    /// If `variance` is not `N n_x` long.
    #[track_caller]
    pub fn add_process_noise(&mut self, variance: ColRef<'_, f64>) -> Result<(), EstimationError> {
        let nx = self.nx;
        check_len("variance", self.n * nx, variance.nrows());
        check_finite("process noise variance", variance.iter().copied())?;
        if let Some(i) = variance.iter().position(|v| *v < 0.0) {
            return Err(EstimationError::Value {
                what: format!("process noise variance[{i}]"),
                value: variance[i],
                expected: "a variance >= 0",
            });
        }
        match &mut self.form {
            Form::Block(block) => {
                for (i, v) in variance.iter().enumerate() {
                    block.p[(i % nx, i)] += v;
                }
            }
            Form::Dense(dense) => {
                for (i, v) in variance.iter().enumerate() {
                    dense.p[(i, i)] += v;
                }
            }
        }
        Ok(())
    }

    /// Moves the estimate by `delta` (`N n_x`, finite), the covariance unchanged: the
    /// estimate carried across a change of the model it is the disturbance of. When the
    /// model's response `F` becomes `F'`, `delta = (F - F') u` keeps the prediction
    /// `F u + d^` at the input `u` of the last measured flight.
    ///
    /// # Errors
    /// A non-finite entry; the filter is then unchanged.
    ///
    /// # Panics
    /// If `delta` is not `N n_x` long.
    #[track_caller]
    pub fn shift_estimate(&mut self, delta: ColRef<'_, f64>) -> Result<(), EstimationError> {
        check_len("delta", self.n * self.nx, delta.nrows());
        check_finite("estimate shift", delta.iter().copied())?;
        for (d, v) in self.d_hat.iter_mut().zip(delta.iter()) {
            *d += v;
        }
        Ok(())
    }

    /// A flight that gave no measurement (it stopped early): the time update of Eq. (14)
    /// alone, `P_j = P_{j-1} + Omega_{j-1}` and `d^_j = d^_{j-1}`, so that the disturbance's
    /// drift over the flight is not forgotten and [`KalmanFilter::flights`] keeps counting
    /// flights. Cannot fail: a sum of positive definite matrices is positive definite.
    pub fn skip(&mut self) {
        let flight = self.flights + 1;
        let factor = self.omega_schedule.factor(flight);
        let nx = self.nx;
        match &mut self.form {
            Form::Block(block) => {
                for k in 0..self.n {
                    for j in 0..nx {
                        for i in 0..nx {
                            block.p[(i, k * nx + j)] += factor * block.omega[(i, j)];
                        }
                    }
                }
            }
            Form::Dense(dense) => dense.p += &dense.omega * faer::Scale(factor),
        }
        self.flights = flight;
    }

    /// The estimate `d^_j` (`N n_x`, state units): `d^_0` before the first update.
    pub fn estimate(&self) -> ColRef<'_, f64> {
        self.d_hat.as_ref()
    }

    /// The measurement the estimate predicts for the next flight, `C_D d^_j(k)` per sample on
    /// the block path and `G d^_j` on the dense one ([`KalmanFilter::measurement_len`] long):
    /// what the innovation `z - C d^` of Eq. (14) takes away from the flight's `z`.
    pub fn predicted_measurement(&self) -> Col<f64> {
        match &self.form {
            Form::Block(block) => {
                let (ny, nx) = (block.c.nrows(), self.nx);
                let mut out = Col::zeros(self.n * ny);
                for k in 0..self.n {
                    let d = self.d_hat.as_ref().subrows(k * nx, nx);
                    out.as_mut().subrows_mut(k * ny, ny).copy_from(&block.c * d);
                }
                out
            }
            Form::Dense(dense) => &dense.g * &self.d_hat,
        }
    }

    /// The number of updates done, `j`.
    pub fn flights(&self) -> usize {
        self.flights
    }

    /// The number of samples `N`.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The states per sample `n_x`.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// The length of `z` that [`KalmanFilter::update`] takes: `N n_y` on the block path,
    /// the rows of `G` on the dense path.
    pub fn measurement_len(&self) -> usize {
        match &self.form {
            Form::Block(block) => self.n * block.c.nrows(),
            Form::Dense(dense) => dense.g.nrows(),
        }
    }

    /// The Omega schedule.
    pub fn omega_schedule(&self) -> OmegaSchedule {
        self.omega_schedule
    }

    /// Whether this is the block-diagonal form.
    pub fn is_block(&self) -> bool {
        matches!(self.form, Form::Block(_))
    }

    /// The diagonal of `P_j` (`N n_x`, state units squared): the variance of each entry of
    /// the estimate, for reports.
    pub fn variance(&self) -> Col<f64> {
        let nx = self.nx;
        match &self.form {
            Form::Block(block) => Col::from_fn(self.n * nx, |i| block.p[(i % nx, i)]),
            Form::Dense(dense) => Col::from_fn(self.n * nx, |i| dense.p[(i, i)]),
        }
    }

    /// The `n_x x n_x` diagonal block `k` of `P_j` (the covariance of `x~(k+1)`'s
    /// disturbance), on either path; `None` if `k >= N`. On the block path this is all of
    /// `P_j` for sample `k`; on the dense path the coupling to other samples is in
    /// [`KalmanFilter::covariance_dense`].
    pub fn covariance_block(&self, k: usize) -> Option<MatRef<'_, f64>> {
        if k >= self.n {
            return None;
        }
        let nx = self.nx;
        Some(match &self.form {
            Form::Block(block) => block.p.as_ref().submatrix(0, k * nx, nx, nx),
            Form::Dense(dense) => dense.p.as_ref().submatrix(k * nx, k * nx, nx, nx),
        })
    }

    /// The full `P_j` (`N n_x x N n_x`) on the dense path; `None` on the block path, which
    /// never forms it (its off-diagonal blocks are zero).
    pub fn covariance_dense(&self) -> Option<MatRef<'_, f64>> {
        match &self.form {
            Form::Block(_) => None,
            Form::Dense(dense) => Some(dense.p.as_ref()),
        }
    }

    /// What the filter has learned after [`KalmanFilter::flights`] updates: `j`, `d^_j` and
    /// `P_j`. A filter built with the same settings and given this state by
    /// [`KalmanFilter::restore`] continues bit for bit as this one would (checkpoints of
    /// interrupted campaigns).
    pub fn state(&self) -> FilterState {
        let p = match &self.form {
            Form::Block(block) => &block.p,
            Form::Dense(dense) => &dense.p,
        };
        FilterState {
            flights: self.flights,
            estimate: self.d_hat.iter().copied().collect(),
            covariance: (0..p.ncols())
                .flat_map(|j| (0..p.nrows()).map(move |i| p[(i, j)]))
                .collect(),
        }
    }

    /// Puts back a [`FilterState`] taken from a filter of the same form and size. The
    /// lengths must match (`N n_x` estimates; `n_x x N n_x` or `N n_x x N n_x` covariance
    /// entries, column by column) and every value be finite; on error the filter is unchanged.
    pub fn restore(&mut self, state: &FilterState) -> Result<(), EstimationError> {
        let p = match &mut self.form {
            Form::Block(block) => &mut block.p,
            Form::Dense(dense) => &mut dense.p,
        };
        let (rows, cols) = (p.nrows(), p.ncols());
        // A state is data (a checkpoint read back from a file, say), not an argument whose
        // shape the calling code fixes: a state of another size is an error, not a panic.
        if state.estimate.len() != self.d_hat.nrows() {
            return Err(EstimationError::State {
                what: "estimate",
                expected: self.d_hat.nrows(),
                found: state.estimate.len(),
            });
        }
        if state.covariance.len() != rows * cols {
            return Err(EstimationError::State {
                what: "covariance",
                expected: rows * cols,
                found: state.covariance.len(),
            });
        }
        check_finite("restored estimate", state.estimate.iter().copied())?;
        check_finite("restored covariance", state.covariance.iter().copied())?;
        *p = Mat::from_fn(rows, cols, |i, j| state.covariance[j * rows + i]);
        self.d_hat = Col::from_fn(state.estimate.len(), |i| state.estimate[i]);
        self.flights = state.flights;
        Ok(())
    }
}

/// The learned state of a [`KalmanFilter`]: see [`KalmanFilter::state`].
#[derive(Clone, Debug, PartialEq)]
pub struct FilterState {
    /// The number of updates `j`.
    pub flights: usize,
    /// `d^_j`, `N n_x` entries.
    pub estimate: Vec<f64>,
    /// `P_j` column by column: the blocks side by side (`n_x x N n_x`) on the block path,
    /// the full matrix on the dense path.
    pub covariance: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Covariance;

    fn scalar_settings(p0: f64, omega: f64, m: f64) -> KalmanSettings {
        KalmanSettings::new(
            Covariance::diagonal(&[p0]).expect("positive"),
            Covariance::diagonal(&[omega]).expect("positive"),
            Covariance::diagonal(&[m]).expect("positive"),
        )
    }

    #[test]
    fn block_and_dense_agree_on_a_scalar_flight() {
        let settings = scalar_settings(1.0, 0.5, 2.0);
        let c = Mat::from_fn(1, 1, |_, _| 3.0);
        let d0 = Col::from_fn(2, |i| i as f64);
        let mut block = KalmanFilter::block(2, c.as_ref(), &settings, d0.as_ref()).expect("ok");
        let mut dense =
            KalmanFilter::dense_from_block(2, c.as_ref(), &settings, d0.as_ref()).expect("ok");
        assert!(block.is_block() && !dense.is_block());
        let z = Col::from_fn(2, |i| 1.0 + i as f64);
        block.update(z.as_ref()).expect("PD");
        dense.update(z.as_ref()).expect("PD");
        // P^- = 1.5, S = 9 * 1.5 + 2 = 15.5, K = 4.5 / 15.5, P = P^- M / S (C^2 P^- + M = S).
        let k = 4.5 / 15.5;
        for (i, d) in [0.0, 1.0].into_iter().enumerate() {
            let expected = d + k * (z[i] - 3.0 * d);
            assert!((block.estimate()[i] - expected).abs() < 1e-15);
            assert!((dense.estimate()[i] - expected).abs() < 1e-15);
        }
        assert!((block.variance()[1] - 1.5 * 2.0 / 15.5).abs() < 1e-15);
        assert!((dense.variance()[1] - 1.5 * 2.0 / 15.5).abs() < 1e-15);
        assert!(block.covariance_dense().is_none());
        assert_eq!(dense.covariance_dense().map(|p| p.nrows()), Some(2));
        assert!(block.covariance_block(2).is_none());
    }

    #[test]
    fn the_predicted_measurement_is_c_d_and_its_innovation_moves_nothing() {
        let settings = KalmanSettings::new(
            Covariance::diagonal(&[1.0, 2.0]).expect("positive"),
            Covariance::diagonal(&[0.1, 0.2]).expect("positive"),
            Covariance::diagonal(&[0.5, 0.7]).expect("positive"),
        );
        let c = Mat::from_fn(2, 2, |i, j| [[1.0, 0.5], [-2.0, 3.0]][i][j]);
        let d0 = Col::from_fn(6, |i| 0.3 * i as f64 - 1.0);
        let mut block = KalmanFilter::block(3, c.as_ref(), &settings, d0.as_ref()).expect("ok");
        let mut dense =
            KalmanFilter::dense_from_block(3, c.as_ref(), &settings, d0.as_ref()).expect("ok");
        let z = Col::from_fn(6, |i| (i as f64).sin());
        block.update(z.as_ref()).expect("PD");
        dense.update(z.as_ref()).expect("PD");
        // C d^(k) sample by sample, written out.
        let d = block.estimate();
        let expected: Vec<f64> = (0..6)
            .map(|r| {
                let (k, i) = (r / 2, r % 2);
                c[(i, 0)] * d[2 * k] + c[(i, 1)] * d[2 * k + 1]
            })
            .collect();
        for (path, filter) in [("block", &block), ("dense", &dense)] {
            let predicted = filter.predicted_measurement();
            for (r, e) in expected.iter().enumerate() {
                assert!((predicted[r] - e).abs() < 1e-12, "{path} {r}: {} vs {e}", predicted[r]);
            }
            // A flight that measures what was predicted has no innovation: Eq. (14) keeps
            // the estimate.
            let mut next = filter.clone();
            let before: Vec<f64> = next.estimate().iter().copied().collect();
            next.update(predicted.as_ref()).expect("PD");
            for (a, b) in next.estimate().iter().zip(&before) {
                assert!((a - b).abs() < 1e-12, "{path}");
            }
        }
    }

    #[test]
    fn a_failed_update_leaves_the_filter_unchanged() {
        let settings = scalar_settings(1.0, 1.0, 1.0);
        let c = Mat::from_fn(1, 1, |_, _| 1.0);
        let mut filter =
            KalmanFilter::block(3, c.as_ref(), &settings, Col::zeros(3).as_ref()).expect("ok");
        let before = filter.clone();
        let bad = Col::from_fn(3, |i| if i == 2 { f64::NAN } else { 1.0 });
        assert!(filter.update(bad.as_ref()).is_err());
        assert_eq!(filter.flights(), 0);
        assert_eq!(filter.estimate(), before.estimate());
        // A finite z so large that K z overflows: the estimate check rejects it.
        let huge = Col::from_fn(3, |_| f64::MAX);
        let mut tiny_m = KalmanFilter::block(
            3,
            c.as_ref(),
            &scalar_settings(f64::MAX / 4.0, f64::MAX / 4.0, 1e-300),
            Col::from_fn(3, |_| -f64::MAX).as_ref(),
        )
        .expect("ok");
        let result = tiny_m.update(huge.as_ref());
        assert!(result.is_err(), "{result:?}");
        assert_eq!(tiny_m.flights(), 0);
    }
}
