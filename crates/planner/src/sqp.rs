//! Sequential quadratic programming on the collocated program, with clarabel as the QP
//! solver.
//!
//! Each iteration linearises every element at the current point and solves
//! `min 1/2 d^T B d + grad J^T d` subject to `c + A_eq d = 0`, `g + A_in d <= 0`. Far from a
//! solution `B` is the Hessian of the Lagrangian made convex element by element (each
//! element's Hessian projected onto the positive semi-definite cone); once the KKT residual is
//! below 1e-2, `B` is the exact Hessian plus `rho A^T A` over the equality rows and the
//! inequality rows held active (those with a multiplier), a term that vanishes where the QP's
//! solution meets those rows and so leaves its step and multipliers those of Newton's method,
//! falling back to the projected form when that step is poor. A small proximal term keeps `B`
//! positive definite. Inequalities far from binding are left out of the QP (the merit
//! function still counts them). A non-monotone backtracking line search on the l1 merit
//! function `J + rho (||c||_1 + ||max(g, 0)||_1)` globalises the step, and the multipliers
//! are the QP's. Where the linearised rows admit no step (a poor first guess, such as a
//! warm start from another aircraft's plan), the QP is solved in its elastic form, each row
//! allowed a violation at the cost `rho` per unit (Fletcher's Sl1QP, the linearisation of
//! that merit function). The iteration stops when the KKT conditions hold: stationarity of the
//! Lagrangian, feasibility and complementarity, each in the scaled units of the program.

use crate::PlannerError;
use crate::nlp::Nlp;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use faer::{Mat, Side};

/// Settings of the SQP iteration.
#[derive(Clone, Debug, PartialEq)]
pub struct SqpSettings {
    /// Most iterations.
    pub max_iterations: usize,
    /// KKT tolerance (stationarity, feasibility and complementarity, scaled units).
    pub tolerance: f64,
    /// Proximal weight added to the Hessian (scaled units).
    pub proximal: f64,
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self { max_iterations: 200, tolerance: 1e-6, proximal: 1e-6 }
    }
}

/// The first-order optimality measures of an iterate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KktResidual {
    /// Largest entry of the gradient of the Lagrangian.
    pub stationarity: f64,
    /// Largest equality residual or inequality violation.
    pub feasibility: f64,
    /// Largest `|mu_i g_i|`.
    pub complementarity: f64,
}

impl KktResidual {
    /// The largest of the three.
    pub fn max(&self) -> f64 {
        self.stationarity.max(self.feasibility).max(self.complementarity)
    }
}

/// The SQP's result on the program.
pub(crate) struct SqpResult {
    pub z: Vec<f64>,
    /// Multipliers of every element's rows, in element order.
    pub multipliers: Vec<Vec<f64>>,
    pub iterations: usize,
    pub residual: KktResidual,
    pub converged: bool,
    pub message: String,
}

/// Rows of all elements at one point.
struct Linearization {
    /// Per element: values and Jacobian.
    values: Vec<Vec<f64>>,
    jacobians: Vec<Vec<Vec<f64>>>,
}

fn linearize(nlp: &Nlp<'_>, z: &[f64]) -> Linearization {
    let mut values = Vec::with_capacity(nlp.elements.len());
    let mut jacobians = Vec::with_capacity(nlp.elements.len());
    for element in &nlp.elements {
        let (v, j) = nlp.jacobian(element, z);
        values.push(v);
        jacobians.push(j);
    }
    Linearization { values, jacobians }
}

/// Values only (for the line search).
fn values(nlp: &Nlp<'_>, z: &[f64]) -> Vec<Vec<f64>> {
    nlp.elements
        .iter()
        .map(|element| {
            let v: Vec<f64> = nlp.vars(element).iter().map(|&i| z[i]).collect();
            nlp.eval(element, &v)
        })
        .collect()
}

/// The objective's gradient (constant: fuel and time are linear in the variables).
pub(crate) fn objective_gradient(nlp: &Nlp<'_>) -> Vec<f64> {
    let mut grad = vec![0.0; nlp.n_vars];
    let last = nlp.mesh.points() - 1;
    // J = (m_0 - m_f) / 1000 kg + CI t_f / 1000 kg, in the scaled variables.
    grad[nlp.var(last, crate::nlp::IM)] = -crate::nlp::POINT_SCALE[crate::nlp::IM] / 1000.0;
    grad[nlp.var(last, crate::nlp::IT)] =
        nlp.problem.cost_index_kg_s * crate::nlp::POINT_SCALE[crate::nlp::IT] / 1000.0;
    grad
}

fn objective(z: &[f64], grad: &[f64]) -> f64 {
    grad.iter().zip(z).map(|(g, x)| g * x).sum()
}

/// `sum |c| + sum max(g, 0)`.
fn infeasibility(nlp: &Nlp<'_>, values: &[Vec<f64>]) -> f64 {
    nlp.elements
        .iter()
        .zip(values)
        .map(|(element, v)| {
            if Nlp::is_equality(element) {
                v.iter().map(|x| x.abs()).sum::<f64>()
            } else {
                v.iter().map(|x| x.max(0.0)).sum::<f64>()
            }
        })
        .sum()
}

fn kkt_residual(
    nlp: &Nlp<'_>,
    lin: &Linearization,
    grad: &[f64],
    multipliers: &[Vec<f64>],
) -> KktResidual {
    let mut lagrangian = grad.to_vec();
    let mut residual = KktResidual::default();
    for (e, element) in nlp.elements.iter().enumerate() {
        let vars = nlp.vars(element);
        let equality = Nlp::is_equality(element);
        for (r, value) in lin.values[e].iter().enumerate() {
            let mu = multipliers[e][r];
            for (a, &var) in vars.iter().enumerate() {
                lagrangian[var] += mu * lin.jacobians[e][r][a];
            }
            if equality {
                residual.feasibility = residual.feasibility.max(value.abs());
            } else {
                residual.feasibility = residual.feasibility.max(value.max(0.0));
                residual.complementarity = residual.complementarity.max((mu * value).abs());
            }
        }
    }
    residual.stationarity = lagrangian.iter().fold(0.0, |m, x| m.max(x.abs()));
    residual
}

/// The positive semi-definite part of a small symmetric matrix.
fn convexify(h: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = h.len();
    let m = Mat::from_fn(n, n, |i, j| h[i][j]);
    let Ok(eig) = m.self_adjoint_eigen(Side::Lower) else {
        // No decomposition: drop the element's curvature (the proximal term keeps B > 0).
        return vec![vec![0.0; n]; n];
    };
    let (u, s) = (eig.U(), eig.S().column_vector());
    let mut out = vec![vec![0.0; n]; n];
    for k in 0..n {
        let lambda = s[k];
        if lambda <= 0.0 {
            continue;
        }
        for i in 0..n {
            for j in 0..n {
                out[i][j] += lambda * u[(i, k)] * u[(j, k)];
            }
        }
    }
    out
}

/// The KKT residual below which the SQP tries the exact curvature ([`Curvature::Augmented`]),
/// falling back to the projected one where its step is poor. The projected curvature
/// converges only linearly (by factors of 2.5 to 15 an iteration in a traced warm plan of the
/// stream), so every iteration it takes that Newton's would have is lost. Measured
/// (`a320-pinar1u-margin.toml`, the twenty masses of `stream.toml`, planned from the schedule
/// climb or warm from the nearest earlier plan): 1e-3 takes 9.5 and 5.3 iterations on
/// average, 1e-2 7.6 and 4.0, 3e-2 7.0 and 3.6. At 3e-2 the planner's tests pass but one:
/// the 77 t plan warm from 65 t then needs as many iterations as from the schedule climb (7
/// and 7, against 7 and 8 at 1e-2). 1e-2 keeps that margin, and every fixture's plan
/// converges at it.
const EXACT_BELOW: f64 = 1e-2;

/// How many past iterates the non-monotone line search remembers.
const MERIT_MEMORY: usize = 4;

/// Inequality rows below `-SCREEN` (scaled units) with no multiplier stay out of the QP.
const SCREEN: f64 = 1.0;

/// How the QP's Hessian is made convex.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Curvature {
    /// The exact Hessian of the Lagrangian plus `rho` times the squared linearised rows that
    /// the step is to meet: the equalities and the inequalities held active (a multiplier of
    /// at least [`HELD_MULTIPLIER`]). The added term vanishes where the step meets those rows,
    /// and its gradient there only shifts their multipliers (which [`solve_qp`] undoes), so
    /// the step and multipliers are the exact-Hessian ones, while it makes `P` positive
    /// definite when the Hessian is on the null space of those rows (Finsler). The active
    /// inequalities are needed: the Hessian can have negative curvature that only the active
    /// limits take out (the thrust limit at nearly every point, the acceleration limit early
    /// on). At 55 t with the 85 % thrust margin its least eigenvalue on the null space of the
    /// equalities was -6.8e-3, and +1.4e-4 with the active rows too; with the equalities
    /// alone `P` was indefinite, clarabel stopped (insufficient progress) at the proximal
    /// weights 1e-6 and 1e-4, and the weight 1e-2 that convexified it damped every step to
    /// a linear convergence of a few percent an iteration (200 iterations short of the
    /// tolerance). A held row that the QP's solution leaves inactive (its exact-Hessian
    /// multiplier negative) would bias the step: it is released and the QP solved again
    /// ([`attempt`]).
    Augmented { rho: f64 },
    /// Each element's Hessian projected onto the positive semi-definite cone: always convex,
    /// but it drops negative curvature and so converges only linearly. The fallback.
    Projected,
}

/// An iterate: the point, its linearisation and the multipliers that weight its Hessian.
struct Iterate<'a> {
    z: &'a [f64],
    lin: &'a Linearization,
    multipliers: &'a [Vec<f64>],
}

/// A QP's step, its multipliers in element order, and the l1 norm of what the step leaves
/// of the linearised rows' infeasibility (zero unless elastic).
struct QpSolution {
    step: Vec<f64>,
    multipliers: Vec<Vec<f64>>,
    infeasibility: f64,
}

/// The QP's step and multipliers, or the solver's status. `held` marks the inequality rows
/// that the exact curvature's augmentation holds active ([`held_rows`]). With
/// `elastic = Some(rho)` every row may be violated at the cost `rho` times its violation
/// (Fletcher's Sl1QP, the linearisation of the l1 merit function): the QP is then feasible
/// from any point, as the linearised rows of a poor first guess may not be.
fn solve_qp(
    nlp: &Nlp<'_>,
    at: &Iterate<'_>,
    grad: &[f64],
    curvature: Curvature,
    held: &[Vec<bool>],
    proximal: f64,
    elastic: Option<f64>,
) -> Result<Result<QpSolution, SolverStatus>, PlannerError> {
    let Iterate { z, lin, multipliers } = *at;
    let n = nlp.n_vars;
    let mut q = grad.to_vec();
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    let mut upper = |a: usize, b: usize, value: f64| {
        if value != 0.0 {
            pi.push(a.min(b));
            pj.push(a.max(b));
            pv.push(value);
        }
    };
    for (e, element) in nlp.elements.iter().enumerate() {
        let vars = nlp.vars(element);
        if multipliers[e].iter().any(|w| w.abs() >= crate::nlp::WEIGHT_FLOOR) {
            let mut h = nlp.hessian(element, z, &multipliers[e]);
            if curvature == Curvature::Projected {
                h = convexify(&h);
            }
            for (a, &va) in vars.iter().enumerate() {
                for (b, &vb) in vars.iter().enumerate().skip(a) {
                    upper(va, vb, h[a][b]);
                }
            }
        }
        if let Curvature::Augmented { rho } = curvature {
            // rho (a^T d + c)^2 / 2 for each equality row and each inequality held active.
            let equality = Nlp::is_equality(element);
            for (r, value) in lin.values[e].iter().enumerate() {
                if !equality && !held[e][r] {
                    continue;
                }
                let row = &lin.jacobians[e][r];
                for (a, &va) in vars.iter().enumerate() {
                    q[va] += rho * row[a] * value;
                    for (b, &vb) in vars.iter().enumerate().skip(a) {
                        upper(va, vb, rho * row[a] * row[b]);
                    }
                }
            }
        }
    }
    for i in 0..n {
        upper(i, i, proximal);
    }
    // Rows: equalities first (zero cone), then inequalities (nonnegative cone). Inequalities
    // far from binding (below -SCREEN in their scaled units, with no multiplier) are left
    // out of this QP: the merit function still counts them, and the next iteration takes
    // them back as soon as a step brings them near.
    let (mut ai, mut aj, mut av, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    // (element, row) of each QP row.
    let mut origin = Vec::new();
    let mut push_rows = |equality: bool, b: &mut Vec<f64>| {
        for (e, element) in nlp.elements.iter().enumerate() {
            if Nlp::is_equality(element) != equality {
                continue;
            }
            let vars = nlp.vars(element);
            for (r, value) in lin.values[e].iter().enumerate() {
                if !equality && *value < -SCREEN && multipliers[e][r] < 1e-6 {
                    continue;
                }
                let row = b.len();
                for (a, &var) in vars.iter().enumerate() {
                    let c = lin.jacobians[e][r][a];
                    if c != 0.0 {
                        ai.push(row);
                        aj.push(var);
                        av.push(c);
                    }
                }
                b.push(-value);
                origin.push((e, r));
            }
        }
    };
    push_rows(true, &mut b);
    let n_eq = b.len();
    push_rows(false, &mut b);
    let m = b.len();
    // Elastic slacks: two per equality row (`a d + c = s+ - s-`), one per inequality row
    // (`a d + g <= w`), each >= 0 and costing `rho`.
    let slacks = if elastic.is_some() { 2 * n_eq + (m - n_eq) } else { 0 };
    if let Some(rho) = elastic {
        for row in 0..m {
            let first = if row < n_eq { n + 2 * row } else { n + 2 * n_eq + (row - n_eq) };
            ai.push(row);
            aj.push(first);
            av.push(-1.0);
            if row < n_eq {
                ai.push(row);
                aj.push(first + 1);
                av.push(1.0);
            }
        }
        for k in 0..slacks {
            ai.push(m + k);
            aj.push(n + k);
            av.push(-1.0);
            b.push(0.0);
        }
        q.extend(std::iter::repeat_n(rho, slacks));
    }
    let p = compressed(n + slacks, n + slacks, &pi, &pj, &pv);
    let a = compressed(m + slacks, n + slacks, &ai, &aj, &av);
    let cones =
        [SupportedConeT::ZeroConeT(n_eq), SupportedConeT::NonnegativeConeT(m - n_eq + slacks)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_threads(1)
        .max_iter(200)
        // As in the input update: refinement doubles the solve time of these well-scaled,
        // banded programs without changing the SQP's iterates at its tolerance.
        .iterative_refinement_enable(false)
        .build()
        .map_err(|e| PlannerError::Solver(e.to_string()))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| PlannerError::Solver(e.to_string()))?;
    solver.solve();
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Ok(Err(status));
    }
    let step = solver.solution.x[..n].to_vec();
    let infeasibility = solver.solution.x[n..].iter().map(|v| v.max(0.0)).sum();
    // Multipliers back in element order (zero for the rows left out).
    let mut out: Vec<Vec<f64>> = lin.values.iter().map(|v| vec![0.0; v.len()]).collect();
    for (&(e, r), dual) in origin.iter().zip(&solver.solution.z) {
        out[e][r] = *dual;
    }
    if let Curvature::Augmented { rho } = curvature {
        // The QP's stationarity is `H d + grad J + sum_i a_i (z_i + rho (a_i^T d + c_i)) = 0`
        // over the augmented rows: the exact-Hessian QP's with the multipliers
        // `z_i + rho (a_i^T d + c_i)`, whatever the rows' residuals at the QP's accuracy.
        for (e, element) in nlp.elements.iter().enumerate() {
            let equality = Nlp::is_equality(element);
            let vars = nlp.vars(element);
            for (r, value) in lin.values[e].iter().enumerate() {
                if equality || held[e][r] {
                    let row = &lin.jacobians[e][r];
                    let linearized =
                        value + vars.iter().zip(row).map(|(&v, a)| a * step[v]).sum::<f64>();
                    out[e][r] += rho * linearized;
                }
            }
        }
    }
    Ok(Ok(QpSolution { step, multipliers: out, infeasibility }))
}

/// The `m x n` compressed-column matrix of the triplets `(rows[k], cols[k], values[k])`,
/// repeated entries summed in the triplets' order: `CscMatrix::new_from_triplets`'s matrix,
/// bit for bit, by a counting sort on the columns and a stable sort of each column's rows
/// instead of one comparison sort of every triplet. Most of `P`'s triplets are repeats (each
/// element's Hessian and each augmented row add to the same band); sorting them took about a
/// tenth of a plan's time.
fn compressed(
    m: usize,
    n: usize,
    rows: &[usize],
    cols: &[usize],
    values: &[f64],
) -> CscMatrix<f64> {
    // Each column's triplets, in their order (a counting sort: stable).
    let mut start = vec![0; n + 1];
    for &c in cols {
        start[c + 1] += 1;
    }
    for c in 0..n {
        start[c + 1] += start[c];
    }
    let mut next = start.clone();
    let mut entries = vec![(0, 0.0); values.len()];
    for ((&r, &c), &v) in rows.iter().zip(cols).zip(values) {
        entries[next[c]] = (r, v);
        next[c] += 1;
    }
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval: Vec<usize> = Vec::with_capacity(values.len());
    let mut nzval: Vec<f64> = Vec::with_capacity(values.len());
    colptr.push(0);
    for c in 0..n {
        let column = &mut entries[start[c]..start[c + 1]];
        column.sort_by_key(|&(r, _)| r);
        let first = rowval.len();
        for &(r, v) in column.iter() {
            match (rowval.last(), nzval.last_mut()) {
                (Some(&last), Some(sum)) if rowval.len() > first && last == r => *sum += v,
                _ => {
                    rowval.push(r);
                    nzval.push(v);
                }
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// Inequality rows whose current multiplier is at least this are held active in the exact
/// curvature's augmentation (the multipliers of rows that do not bind are the QP's
/// interior-point residue: below 1e-9 on the PINAR1U plans).
const HELD_MULTIPLIER: f64 = 1e-6;

/// The inequality rows the exact curvature's augmentation holds active: those with a
/// multiplier of at least [`HELD_MULTIPLIER`] (none for the projected curvature).
fn held_rows(nlp: &Nlp<'_>, at: &Iterate<'_>, curvature: Curvature) -> Vec<Vec<bool>> {
    let augmented = matches!(curvature, Curvature::Augmented { .. });
    nlp.elements
        .iter()
        .zip(at.multipliers)
        .map(|(element, mu)| {
            let inequality = !Nlp::is_equality(element);
            mu.iter().map(|&w| augmented && inequality && w >= HELD_MULTIPLIER).collect()
        })
        .collect()
}

/// Releases the held rows whose multiplier in the exact-Hessian QP (`multipliers`, see
/// [`solve_qp`]) is negative: rows the exact QP would let go, which the augmentation kept
/// near their bound; whether it released any.
fn release(multipliers: &[Vec<f64>], held: &mut [Vec<bool>]) -> bool {
    let mut released = false;
    for (held, multipliers) in held.iter_mut().zip(multipliers) {
        for (h, &mu) in held.iter_mut().zip(multipliers) {
            if *h && mu < 0.0 {
                *h = false;
                released = true;
            }
        }
    }
    released
}

/// One step's outcome: the accepted point, the QP's multipliers, the step length.
struct Step {
    z: Vec<f64>,
    multipliers: Vec<Vec<f64>>,
    alpha: f64,
}

/// Why no step was taken.
enum NoStep {
    Qp(SolverStatus),
    LineSearch,
}

/// The merit function's state across iterations.
struct Merit {
    rho: f64,
    /// (objective, infeasibility) of the last few iterates.
    history: Vec<(f64, f64)>,
}

/// Solves the QP with `curvature` (more proximal weight if the solver fails, the held rows
/// that the solution leaves inactive released) and searches along its step.
fn attempt(
    nlp: &Nlp<'_>,
    at: &Iterate<'_>,
    grad: &[f64],
    curvature: Curvature,
    settings: &SqpSettings,
    merit: &mut Merit,
) -> Result<Result<Step, NoStep>, PlannerError> {
    let (z, lin) = (at.z, at.lin);
    let mut held = held_rows(nlp, at, curvature);
    let mut proximal = settings.proximal;
    let solution = loop {
        let solution = loop {
            match solve_qp(nlp, at, grad, curvature, &held, proximal, None)? {
                Ok(solution) => break solution,
                // Linearised rows that no step meets: the elastic QP at the merit's weight.
                Err(SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible) => {
                    match solve_qp(nlp, at, grad, curvature, &held, proximal, Some(merit.rho))? {
                        Ok(solution) => break solution,
                        Err(status) => return Ok(Err(NoStep::Qp(status))),
                    }
                }
                Err(_) if proximal < 1e2 => proximal *= 100.0,
                Err(status) => return Ok(Err(NoStep::Qp(status))),
            }
        };
        // A held row the step leaves inactive would bias the step through its term: solve
        // again without it.
        if !release(&solution.multipliers, &mut held) {
            break solution;
        }
    };
    let QpSolution { step, multipliers: qp_multipliers, infeasibility: left } = solution;
    let largest = qp_multipliers.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
    merit.rho = merit.rho.max(1.5 * largest);
    let rho = merit.rho;
    let theta = infeasibility(nlp, &lin.values);
    let current = objective(z, grad) + rho * theta;
    // Non-monotone acceptance against the largest of the last few merits (at the current
    // rho): full steps near the solution may raise the l1 merit for one iteration (the
    // Maratos effect) and still converge.
    let reference = merit.history.iter().map(|(j, t)| j + rho * t).fold(current, f64::max);
    // The linearised merit's change along the step: what the step leaves of the rows'
    // infeasibility replaces theta (none but the elastic QP's leaves any).
    let slope: f64 = grad.iter().zip(&step).map(|(g, d)| g * d).sum::<f64>() - rho * (theta - left);
    let mut alpha = 1.0;
    while alpha > 1e-8 {
        let trial: Vec<f64> = z.iter().zip(&step).map(|(x, d)| x + alpha * d).collect();
        let trial_values = values(nlp, &trial);
        let trial_merit = objective(&trial, grad) + rho * infeasibility(nlp, &trial_values);
        if trial_merit.is_finite() && trial_merit <= reference + 1e-4 * alpha * slope.min(0.0) {
            return Ok(Ok(Step { z: trial, multipliers: qp_multipliers, alpha }));
        }
        alpha *= 0.5;
    }
    Ok(Err(NoStep::LineSearch))
}

/// Runs the SQP from `z0`, with the multipliers `multipliers0` (a warm start's, used where
/// they have the program's element and row counts; else zeros) weighting its first Hessian.
pub(crate) fn solve(
    nlp: &Nlp<'_>,
    z0: Vec<f64>,
    multipliers0: Option<&[Vec<f64>]>,
    settings: &SqpSettings,
) -> Result<SqpResult, PlannerError> {
    let grad = objective_gradient(nlp);
    let mut z = z0;
    let fits = |m: &[Vec<f64>]| {
        m.len() == nlp.elements.len()
            && m.iter().zip(&nlp.elements).all(|(m, e)| m.len() == nlp.rows(e))
    };
    let mut multipliers: Vec<Vec<f64>> = match multipliers0 {
        Some(m) if fits(m) => m.to_vec(),
        _ => nlp.elements.iter().map(|e| vec![0.0; nlp.rows(e)]).collect(),
    };
    let mut merit = Merit { rho: 1.0, history: Vec::new() };
    let mut lin = linearize(nlp, &z);
    let mut residual = kkt_residual(nlp, &lin, &grad, &multipliers);
    // The exact curvature's augmentation, raised whenever its step is poor.
    let mut rho_exact = 1e2;
    let stop = |z: Vec<f64>, multipliers, iterations, residual: KktResidual, message: String| {
        let converged = residual.max() <= settings.tolerance;
        SqpResult { z, multipliers, iterations, residual, converged, message }
    };
    for iteration in 0..settings.max_iterations {
        if iteration > 0 && residual.max() <= settings.tolerance {
            let message = "KKT conditions hold to the tolerance".to_string();
            return Ok(stop(z, multipliers, iteration, residual, message));
        }
        merit.history.push((objective(&z, &grad), infeasibility(nlp, &lin.values)));
        if merit.history.len() > MERIT_MEMORY {
            merit.history.remove(0);
        }
        // Far from a solution the projected curvature is the safe model; near one (KKT
        // residual below EXACT_BELOW) the exact curvature gives Newton's fast
        // local convergence. An exact step the line search cuts below a quarter is
        // discarded for a projected one, and the augmentation grows for the next try.
        let mut taken = None;
        let at = Iterate { z: &z, lin: &lin, multipliers: &multipliers };
        if residual.max() < EXACT_BELOW {
            let exact = Curvature::Augmented { rho: rho_exact };
            match attempt(nlp, &at, &grad, exact, settings, &mut merit)? {
                Ok(step) if step.alpha >= 0.25 => taken = Some(step),
                _ => rho_exact = (rho_exact * 10.0).min(1e8),
            }
        }
        let step = match taken {
            Some(step) => step,
            None => {
                let projected = Curvature::Projected;
                match attempt(nlp, &at, &grad, projected, settings, &mut merit)? {
                    Ok(step) => step,
                    Err(NoStep::Qp(status)) => {
                        let message = format!("the QP subproblem ended {status:?}");
                        return Ok(stop(z, multipliers, iteration, residual, message));
                    }
                    Err(NoStep::LineSearch) => {
                        let message =
                            "the line search found no decrease of the merit function".to_string();
                        return Ok(stop(z, multipliers, iteration, residual, message));
                    }
                }
            }
        };
        z = step.z;
        // The QP's multipliers estimate the Lagrangian's at the new point (whatever the step
        // length): they weight the next Hessian and measure stationarity.
        multipliers = step.multipliers;
        lin = linearize(nlp, &z);
        residual = kkt_residual(nlp, &lin, &grad, &multipliers);
    }
    let message = format!("{} iterations without meeting the tolerance", settings.max_iterations);
    Ok(stop(z, multipliers, settings.max_iterations, residual, message))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The counting sort's matrix is clarabel's own assembly of the same triplets, bit
        /// for bit: the same pattern, and repeats summed in the same order (values of mixed
        /// magnitudes, so that another order would round differently).
        #[test]
        fn compressed_is_clarabels_assembly(
            triplets in prop::collection::vec((0usize..7, 0usize..5, -1e6f64..1e6), 0..200)
        ) {
            let (m, n) = (7, 5);
            let rows: Vec<usize> = triplets.iter().map(|t| t.0).collect();
            let cols: Vec<usize> = triplets.iter().map(|t| t.1).collect();
            let values: Vec<f64> =
                triplets.iter().enumerate().map(|(k, t)| t.2 * 10f64.powi(k as i32 % 9 - 4)).collect();
            let ours = compressed(m, n, &rows, &cols, &values);
            let theirs = CscMatrix::new_from_triplets(m, n, rows, cols, values);
            prop_assert_eq!(ours.colptr, theirs.colptr);
            prop_assert_eq!(ours.rowval, theirs.rowval);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(&ours.nzval), bits(&theirs.nzval));
        }
    }
}
