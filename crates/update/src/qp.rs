//! Assembly of the convex program (17) for clarabel, `min 1/2 z^T P z + q^T z` subject to
//! `A z + s = b`, `s` in a zero cone (the sparse form's dynamics) then a nonnegative cone
//! (the envelope rows and the epigraph rows of l1 / l-inf).
//!
//! The structure (`P`, `A`, the cones) depends only on the lifted model, the constraints and
//! the settings; the disturbance estimate enters linearly through `b = b0 + B_d d_hat +
//! B_0 x~(0)` and `q = q0 + Q_d d_hat`, and so does the known initial deviation `x~(0)` of the
//! rows on it, so a new flight only replaces vectors.
//!
//! Variables are scaled for conditioning: the solver's variable is the physical deviation
//! divided by its characteristic magnitude (the entry scales of the cost `Scaling`s), and
//! every row is divided by its largest coefficient.

use crate::constraints::{ConstraintSet, Var};
use crate::settings::{Difference, Norm, UpdateSettings};
use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;
use faer::linalg::matmul::matmul;
use faer::{Accum, Col, ColRef, Mat, Par};
use ilc_lifted::{LiftedSystem, Scaling};

/// Where the variables sit in `z`.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    pub n: usize,
    pub nx: usize,
    pub nu: usize,
    /// Offset of the predicted state deviations (sparse form only).
    pub x_offset: Option<usize>,
    /// Number of variables.
    pub n_vars: usize,
    /// Physical value of one unit of each solver variable.
    pub var_scale: Vec<f64>,
}

impl Layout {
    pub fn input(&self, k: usize, i: usize) -> usize {
        k * self.nu + i
    }
}

/// The assembled program.
pub(crate) struct Program {
    pub layout: Layout,
    pub p: CscMatrix<f64>,
    pub q0: Vec<f64>,
    pub a: CscMatrix<f64>,
    pub b0: Vec<f64>,
    /// `B_d` in compressed rows: row `r`'s terms are `bd_index/bd_coef[bd_start[r]..bd_start[r+1]]`.
    pub bd_start: Vec<usize>,
    pub bd_index: Vec<usize>,
    pub bd_coef: Vec<f64>,
    /// `B_0`, the rows' terms on the initial deviation `x~(0)`, as `(row, state, coefficient)`.
    pub b0_terms: Vec<(usize, usize, f64)>,
    /// `Q_d d_hat = qd_scale .* F^T (qd_weight .* d_hat)` on the input variables (condensed l2).
    pub qd: Option<(Col<f64>, Vec<f64>)>,
    pub cones: Vec<SupportedConeT<f64>>,
    /// The row of `A` of the constraint set's first row; its rows follow in order.
    pub constraints_start: usize,
    /// The factor each constraint row was divided by (the row normalisation).
    pub constraint_factor: Vec<f64>,
    /// Each constraint row's tightening, normalised: `b` has `b0 - tightening` there.
    pub tightening: Vec<f64>,
}

impl Program {
    /// `b = b0 - tightening + B_d d_hat + B_0 x~(0)`.
    pub fn b(&self, d_hat: ColRef<'_, f64>, x0: ColRef<'_, f64>) -> Vec<f64> {
        let mut b = self.b0.clone();
        for (value, by) in b[self.constraints_start..].iter_mut().zip(&self.tightening) {
            *value -= by;
        }
        for (r, value) in b.iter_mut().enumerate() {
            for t in self.bd_start[r]..self.bd_start[r + 1] {
                *value += self.bd_coef[t] * d_hat[self.bd_index[t]];
            }
        }
        for &(r, i, c) in &self.b0_terms {
            b[r] += c * x0[i];
        }
        b
    }

    /// `q = q0 + Q_d d_hat`.
    pub fn q(&self, lifted: &LiftedSystem, d_hat: ColRef<'_, f64>) -> Vec<f64> {
        let mut q = self.q0.clone();
        if let Some((weight, input_scale)) = &self.qd {
            let weighted = Col::from_fn(d_hat.nrows(), |r| weight[r] * d_hat[r]);
            let g = lifted.apply_f_transpose(weighted.as_ref());
            for (r, scale) in input_scale.iter().enumerate() {
                q[r] += scale * g[r];
            }
        }
        q
    }
}

/// Rows of `A` under construction.
struct Rows {
    i: Vec<usize>,
    j: Vec<usize>,
    v: Vec<f64>,
    b0: Vec<f64>,
    bd_start: Vec<usize>,
    bd_index: Vec<usize>,
    bd_coef: Vec<f64>,
    b0_terms: Vec<(usize, usize, f64)>,
}

/// One row: coefficients on solver variables, a constant right-hand side and its
/// dependence on `d_hat` and on the initial deviation `x~(0)`.
#[derive(Default)]
struct Row {
    entries: Vec<(usize, f64)>,
    rhs: f64,
    rhs_d: Vec<(usize, f64)>,
    rhs_x0: Vec<(usize, f64)>,
}

impl Rows {
    fn new() -> Self {
        Self {
            i: Vec::new(),
            j: Vec::new(),
            v: Vec::new(),
            b0: Vec::new(),
            bd_start: vec![0],
            bd_index: Vec::new(),
            bd_coef: Vec::new(),
            b0_terms: Vec::new(),
        }
    }

    fn count(&self) -> usize {
        self.b0.len()
    }

    /// Appends a row divided by its largest coefficient (a positive factor: the same set);
    /// returns the factor it was multiplied by.
    fn push(&mut self, row: Row) -> f64 {
        let r = self.count();
        let largest = row.entries.iter().fold(0.0_f64, |m, &(_, c)| m.max(c.abs()));
        let factor = if largest > 0.0 { 1.0 / largest } else { 1.0 };
        for (col, c) in row.entries {
            self.i.push(r);
            self.j.push(col);
            self.v.push(c * factor);
        }
        self.b0.push(row.rhs * factor);
        for (index, c) in row.rhs_d {
            self.bd_index.push(index);
            self.bd_coef.push(c * factor);
        }
        self.bd_start.push(self.bd_index.len());
        for (i, c) in row.rhs_x0 {
            self.b0_terms.push((r, i, c * factor));
        }
        factor
    }
}

/// Everything the assembly reads.
pub(crate) struct Inputs<'a> {
    pub lifted: &'a LiftedSystem,
    pub constraints: &'a ConstraintSet,
    pub state_cost: &'a Scaling,
    pub input_cost: &'a Scaling,
    pub settings: &'a UpdateSettings,
    /// The dense `F` for the condensed form; `None` assembles the sparse form.
    pub f: Option<&'a Mat<f64>>,
}

/// The rows `D S_u u` of the smoothing penalty, each as physical-input terms.
pub(crate) fn difference_rows(
    difference: Difference,
    input_cost: &Scaling,
    n: usize,
    nu: usize,
) -> Vec<Vec<((usize, usize), f64)>> {
    let stencil: &[f64] = match difference {
        Difference::Identity => &[1.0],
        Difference::First => &[-1.0, 1.0],
        Difference::Second => &[1.0, -2.0, 1.0],
    };
    let weight = |k: usize, i: usize| {
        input_cost.sample_weight()[k] * input_cost.entry_weight()[i] / input_cost.entry_scale()[i]
    };
    let mut rows = Vec::new();
    for i in 0..nu {
        for k in 0..(n + 1).saturating_sub(stencil.len()) {
            let row: Vec<_> = stencil
                .iter()
                .enumerate()
                .map(|(offset, &c)| ((k + offset, i), c * weight(k + offset, i)))
                .filter(|&(_, c)| c != 0.0)
                .collect();
            if !row.is_empty() {
                rows.push(row);
            }
        }
    }
    rows
}

/// The diagonal of `S` for lifted index `r` (`x~(r / n_x + 1)`, entry `r % n_x`).
fn state_weight(state_cost: &Scaling, nx: usize, r: usize) -> f64 {
    let (k, i) = (r / nx, r % nx);
    state_cost.sample_weight()[k] * state_cost.entry_weight()[i] / state_cost.entry_scale()[i]
}

/// The program of `inputs`, step by step: the variables and their scaling, the dynamics
/// equalities (sparse form), the constraint rows `L u <= q_max`, the epigraph rows (l1,
/// l-inf), then the objective.
pub(crate) fn assemble(inputs: &Inputs<'_>) -> Program {
    let variables = variables(inputs);
    let terms = TermMap { f: inputs.f, layout: &variables.layout };
    let mut rows = Rows::new();
    let mut cones = Vec::new();
    if inputs.f.is_none() {
        dynamics_rows(inputs.lifted, &terms, &mut rows);
        cones.push(SupportedConeT::ZeroConeT(rows.count()));
    }
    let n_eq = rows.count();
    let constraint_factor = constraint_rows(inputs.constraints, &terms, &mut rows);
    if inputs.settings.norm != Norm::L2 {
        epigraph_rows(inputs.settings.norm, &variables, &terms, &mut rows);
    }
    let n_ineq = rows.count() - n_eq;
    if n_ineq > 0 {
        cones.push(SupportedConeT::NonnegativeConeT(n_ineq));
    }
    let Objective { p, q0, qd } = objective(inputs, &variables);
    let layout = variables.layout;
    let a = CscMatrix::new_from_triplets(rows.count(), layout.n_vars, rows.i, rows.j, rows.v);
    Program {
        layout,
        p,
        q0,
        a,
        b0: rows.b0,
        bd_start: rows.bd_start,
        bd_index: rows.bd_index,
        bd_coef: rows.bd_coef,
        b0_terms: rows.b0_terms,
        qd,
        cones,
        constraints_start: n_eq,
        tightening: vec![0.0; constraint_factor.len()],
        constraint_factor,
    }
}

/// The solver's variables and what the rows and the cost need to know about them.
struct Variables {
    layout: Layout,
    /// The rows `D S_u u` of the smoothing penalty (none when `alpha = 0`).
    d_rows: Vec<Vec<((usize, usize), f64)>>,
    /// The lifted state entries the tracking term weighs, with their weight in `S`.
    weighted: Vec<(usize, f64)>,
    /// Offset of the epigraph variables `t` of the state error.
    t_offset: usize,
    /// Offset of the epigraph variables `s` of the smoothing term.
    s_offset: usize,
}

/// The variables: inputs, then (sparse form) the predicted states, each scaled by its
/// characteristic magnitude, then the epigraph variables of l1 / l-inf (unscaled).
fn variables(inputs: &Inputs<'_>) -> Variables {
    let lifted = inputs.lifted;
    let settings = inputs.settings;
    let (n, nx, nu) = (lifted.n(), lifted.nx(), lifted.nu());
    let sparse = inputs.f.is_none();
    let n_u_vars = n * nu;
    let x_offset = sparse.then_some(n_u_vars);
    let mut var_scale: Vec<f64> =
        (0..n_u_vars).map(|r| inputs.input_cost.entry_scale()[r % nu]).collect();
    if sparse {
        var_scale.extend((0..n * nx).map(|r| inputs.state_cost.entry_scale()[r % nx]));
    }
    let smoothing = settings.alpha > 0.0;
    let d_rows = if smoothing {
        difference_rows(settings.difference, inputs.input_cost, n, nu)
    } else {
        vec![]
    };
    // An entry of weight zero gets no epigraph rows: for l-inf they would be copies of
    // `-t <= 0`, one per sample, and that degenerate LP stalls the interior-point method
    // short of the tolerance.
    let weighted: Vec<(usize, f64)> = (0..n * nx)
        .map(|r| (r, state_weight(inputs.state_cost, nx, r)))
        .filter(|&(_, w)| w != 0.0)
        .collect();
    // Epigraph variables: t for the state error, s for the smoothing term.
    let (n_t, n_s) = match settings.norm {
        Norm::L2 => (0, 0),
        Norm::L1 => (weighted.len(), d_rows.len()),
        Norm::Linf => (usize::from(!weighted.is_empty()), usize::from(!d_rows.is_empty())),
    };
    let t_offset = var_scale.len();
    let s_offset = t_offset + n_t;
    var_scale.extend(std::iter::repeat_n(1.0, n_t + n_s));
    let layout = Layout { n, nx, nu, x_offset, n_vars: var_scale.len(), var_scale };
    Variables { layout, d_rows, weighted, t_offset, s_offset }
}

/// Maps linear forms over physical deviations onto solver variables.
struct TermMap<'a> {
    /// The dense `F` of the condensed form (`None`: sparse).
    f: Option<&'a Mat<f64>>,
    layout: &'a Layout,
}

impl TermMap<'_> {
    /// Adds `terms` to `row`. In the condensed form a state term expands through the dense
    /// F and its d_hat part moves to the rhs; `x~(0)` is known and moves to the rhs too, as a
    /// term on the `x~(0)` given to each solve.
    fn add(&self, terms: &[(Var, f64)], row: &mut Row) {
        let layout = self.layout;
        let (nx, nu) = (layout.nx, layout.nu);
        let n_u_vars = layout.n * nu;
        let mut dense: Option<Vec<f64>> = None;
        for &(var, c) in terms {
            match var {
                Var::Input { k, i } => {
                    let col = layout.input(k, i);
                    row.entries.push((col, c * layout.var_scale[col]));
                }
                Var::State { k: 0, i } => row.rhs_x0.push((i, -c)),
                Var::State { k, i } => match self.f {
                    None => {
                        // The sparse layout: the states follow the inputs.
                        let col = n_u_vars + (k - 1) * nx + i;
                        row.entries.push((col, c * layout.var_scale[col]));
                    }
                    Some(f) => {
                        let r = (k - 1) * nx + i;
                        let dense = dense.get_or_insert_with(|| vec![0.0; n_u_vars]);
                        for (m, value) in dense.iter_mut().enumerate().take(k * nu) {
                            *value += c * f[(r, m)];
                        }
                        row.rhs_d.push((r, -c));
                    }
                },
            }
        }
        if let Some(dense) = dense {
            for (m, value) in dense.into_iter().enumerate() {
                if value != 0.0 {
                    row.entries.push((m, value * layout.var_scale[m]));
                }
            }
        }
    }
}

/// The dynamics `x~(k+1) - A_D(k) x~(k) - B_D(k) u~(k) = d_hat(k+1) - A_D(k) d_hat(k)` as
/// banded equalities (sparse form), each row divided by its state scale through the row
/// normalisation.
fn dynamics_rows(lifted: &LiftedSystem, terms: &TermMap<'_>, rows: &mut Rows) {
    let (n, nx, nu) = (lifted.n(), lifted.nx(), lifted.nu());
    for k in 0..n {
        for i in 0..nx {
            let mut linear = vec![(Var::State { k: k + 1, i }, 1.0)];
            let mut row = Row { rhs_d: vec![(k * nx + i, 1.0)], ..Row::default() };
            if k > 0 {
                for j in 0..nx {
                    let a = lifted.a(k)[(i, j)];
                    if a != 0.0 {
                        linear.push((Var::State { k, i: j }, -a));
                        row.rhs_d.push(((k - 1) * nx + j, -a));
                    }
                }
            }
            for j in 0..nu {
                let b = lifted.b(k)[(i, j)];
                if b != 0.0 {
                    linear.push((Var::Input { k, i: j }, -b));
                }
            }
            terms.add(&linear, &mut row);
            rows.push(row);
        }
    }
}

/// The rows `L u <= q_max` of the constraint set; returns the factor of each.
fn constraint_rows(constraints: &ConstraintSet, terms: &TermMap<'_>, rows: &mut Rows) -> Vec<f64> {
    constraints
        .rows()
        .iter()
        .map(|constraint| {
            let mut row = Row { rhs: constraint.rhs, ..Row::default() };
            terms.add(&constraint.terms, &mut row);
            rows.push(row)
        })
        .collect()
}

/// The epigraph rows of l1 / l-inf: `+-(S x)_r - t <= 0` and `+-(D S_u u)_r - s <= 0`, one
/// `t` (`s`) per entry for l1, one shared for l-inf.
fn epigraph_rows(norm: Norm, variables: &Variables, terms: &TermMap<'_>, rows: &mut Rows) {
    let nx = variables.layout.nx;
    for (e, &(r, w)) in variables.weighted.iter().enumerate() {
        let var = Var::State { k: r / nx + 1, i: r % nx };
        let t = if norm == Norm::L1 { variables.t_offset + e } else { variables.t_offset };
        for sign in [1.0, -1.0] {
            let mut row = Row::default();
            terms.add(&[(var, sign * w)], &mut row);
            row.entries.push((t, -1.0));
            rows.push(row);
        }
    }
    for (r, d_row) in variables.d_rows.iter().enumerate() {
        let s = if norm == Norm::L1 { variables.s_offset + r } else { variables.s_offset };
        for sign in [1.0, -1.0] {
            let linear: Vec<_> =
                d_row.iter().map(|&((k, i), c)| (Var::Input { k, i }, sign * c)).collect();
            let mut row = Row::default();
            terms.add(&linear, &mut row);
            row.entries.push((s, -1.0));
            rows.push(row);
        }
    }
}

/// The cost `1/2 z^T P z + (q0 + Q_d d_hat)^T z`.
struct Objective {
    p: CscMatrix<f64>,
    q0: Vec<f64>,
    qd: Option<(Col<f64>, Vec<f64>)>,
}

/// The cost of Eq. (16): linear in the epigraph variables for l1 / l-inf, quadratic for l2.
fn objective(inputs: &Inputs<'_>, variables: &Variables) -> Objective {
    let layout = &variables.layout;
    match inputs.settings.norm {
        Norm::L1 | Norm::Linf => {
            let mut q0 = vec![0.0; layout.n_vars];
            for value in &mut q0[variables.t_offset..variables.s_offset] {
                *value = 1.0;
            }
            for value in &mut q0[variables.s_offset..] {
                *value = inputs.settings.alpha;
            }
            let p = CscMatrix::zeros((layout.n_vars, layout.n_vars));
            Objective { p, q0, qd: None }
        }
        Norm::L2 => quadratic_objective(inputs, variables),
    }
}

/// The l2 cost `||S (F u + d_hat)||^2 + alpha ||D S_u u||^2` on the scaled variables.
fn quadratic_objective(inputs: &Inputs<'_>, variables: &Variables) -> Objective {
    let layout = &variables.layout;
    let (n, nx) = (layout.n, layout.nx);
    let n_u_vars = n * layout.nu;
    let alpha = inputs.settings.alpha;
    let q0 = vec![0.0; layout.n_vars];
    let mut entries: Vec<(usize, usize, f64)> = Vec::new();
    // alpha ||D S_u u||^2 -> P += 2 alpha d d^T on the input variables.
    for d_row in &variables.d_rows {
        for &((ka, ia), ca) in d_row {
            let a = layout.input(ka, ia);
            for &((kb, ib), cb) in d_row {
                let b = layout.input(kb, ib);
                if a <= b {
                    let value = 2.0 * alpha * ca * cb * layout.var_scale[a] * layout.var_scale[b];
                    entries.push((a, b, value));
                }
            }
        }
    }
    if let Some(f) = inputs.f {
        // ||S (F u + d_hat)||^2 -> P += 2 (S F)^T (S F), q = 2 (S F)^T S d_hat.
        let sf = Mat::from_fn(n * nx, n_u_vars, |r, m| {
            state_weight(inputs.state_cost, nx, r) * f[(r, m)] * layout.var_scale[m]
        });
        let mut gram = Mat::<f64>::zeros(n_u_vars, n_u_vars);
        matmul(gram.as_mut(), Accum::Replace, sf.transpose(), sf.as_ref(), 2.0, Par::Seq);
        for (a, b, value) in entries {
            gram[(a, b)] += value;
            if a != b {
                gram[(b, a)] += value;
            }
        }
        let weight = Col::from_fn(n * nx, |r| 2.0 * state_weight(inputs.state_cost, nx, r).powi(2));
        let qd = Some((weight, layout.var_scale[..n_u_vars].to_vec()));
        Objective { p: dense_upper(&gram, layout.n_vars), q0, qd }
    } else {
        // ||S x||^2 -> P += 2 S^2 on the state variables.
        for r in 0..n * nx {
            let col = n_u_vars + r;
            let w = state_weight(inputs.state_cost, nx, r) * layout.var_scale[col];
            entries.push((col, col, 2.0 * w * w));
        }
        Objective { p: triplets_upper(layout.n_vars, entries), q0, qd: None }
    }
}

/// An upper-triangular CSC matrix from `(row, col, value)` entries with `row <= col`
/// (repeated entries add).
fn triplets_upper(n: usize, entries: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    let (mut i, mut j, mut v) = (Vec::new(), Vec::new(), Vec::new());
    for (a, b, value) in entries {
        i.push(a);
        j.push(b);
        v.push(value);
    }
    CscMatrix::new_from_triplets(n, n, i, j, v)
}

/// The upper triangle of the dense leading block `gram` in an `n x n` CSC matrix.
fn dense_upper(gram: &Mat<f64>, n: usize) -> CscMatrix<f64> {
    let m = gram.nrows();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(m * (m + 1) / 2);
    let mut nzval = Vec::with_capacity(m * (m + 1) / 2);
    colptr.push(0);
    for col in 0..n {
        if col < m {
            for row in 0..=col {
                rowval.push(row);
                nzval.push(gram[(row, col)]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}
