//! `InputUpdate`: the learning update of Eqs. (15)-(17), set up once and re-solved each
//! flight with new vectors.

use crate::UpdateError;
use crate::constraints::ConstraintSet;
use crate::qp::{self, Inputs, Program, difference_rows};
use crate::settings::{Formulation, Norm, UpdateSettings};
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus,
};
use faer::{Col, ColRef};
use ilc_lifted::shape::{check_len, mismatch};
use ilc_lifted::{LiftedSystem, Scaling};

/// The solver's verdict on one update.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum UpdateStatus {
    /// Solved to the requested tolerance.
    Solved,
    /// Solved to the solver's reduced tolerance.
    AlmostSolved,
    /// The constraints cannot all hold (the envelope leaves no room for the disturbance).
    PrimalInfeasible,
    /// The objective is unbounded below.
    DualInfeasible,
    /// Infeasible at reduced accuracy.
    AlmostPrimalInfeasible,
    /// Unbounded at reduced accuracy.
    AlmostDualInfeasible,
    /// The iteration limit was reached.
    MaxIterations,
    /// The time limit was reached.
    MaxTime,
    /// The solver stopped on a numerical error.
    NumericalError,
    /// The solver stopped making progress.
    InsufficientProgress,
    /// The solver did not run.
    Unsolved,
}

impl UpdateStatus {
    fn from_solver(status: SolverStatus) -> Self {
        match status {
            SolverStatus::Solved => Self::Solved,
            SolverStatus::AlmostSolved => Self::AlmostSolved,
            SolverStatus::PrimalInfeasible => Self::PrimalInfeasible,
            SolverStatus::DualInfeasible => Self::DualInfeasible,
            SolverStatus::AlmostPrimalInfeasible => Self::AlmostPrimalInfeasible,
            SolverStatus::AlmostDualInfeasible => Self::AlmostDualInfeasible,
            SolverStatus::MaxIterations => Self::MaxIterations,
            SolverStatus::MaxTime => Self::MaxTime,
            SolverStatus::NumericalError => Self::NumericalError,
            SolverStatus::InsufficientProgress => Self::InsufficientProgress,
            SolverStatus::Unsolved | SolverStatus::CallbackTerminated => Self::Unsolved,
        }
    }

    /// Whether the returned input can be used: solved, at full or reduced accuracy.
    pub fn is_solved(self) -> bool {
        matches!(self, Self::Solved | Self::AlmostSolved)
    }

    /// Whether the solver proved the problem infeasible or unbounded.
    pub fn is_infeasible(self) -> bool {
        matches!(
            self,
            Self::PrimalInfeasible
                | Self::DualInfeasible
                | Self::AlmostPrimalInfeasible
                | Self::AlmostDualInfeasible
        )
    }

    /// A lower-case name for reports (`"solved"`, `"primal_infeasible"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Self::Solved => "solved",
            Self::AlmostSolved => "almost_solved",
            Self::PrimalInfeasible => "primal_infeasible",
            Self::DualInfeasible => "dual_infeasible",
            Self::AlmostPrimalInfeasible => "almost_primal_infeasible",
            Self::AlmostDualInfeasible => "almost_dual_infeasible",
            Self::MaxIterations => "max_iterations",
            Self::MaxTime => "max_time",
            Self::NumericalError => "numerical_error",
            Self::InsufficientProgress => "insufficient_progress",
            Self::Unsolved => "unsolved",
        }
    }
}

impl std::fmt::Display for UpdateStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The solution of one update.
#[derive(Clone, Debug, PartialEq)]
pub struct UpdateSolution {
    /// The next input deviation `u_{j+1}` (lifted, `N n_u`, SI).
    pub input: Col<f64>,
    /// Its predicted state deviation `F u_{j+1} + d_hat_j` of Eq. (15) (lifted, `N n_x`);
    /// solved at the gate ([`InputUpdate::solve_at_gate`]), `F u_{j+1} + d_hat_j +
    /// d0(x~0_{j+1})`.
    pub predicted: Col<f64>,
    /// The value of the objective of Eq. (16) (l2: the squared norms).
    pub objective: f64,
    /// Its first part, `||S (F u + d_hat)||_l` (l2: squared).
    pub tracking: f64,
    /// Its second part without `alpha`, `||D S_u u||_l` (l2: squared).
    pub smoothing: f64,
}

/// What one call of [`InputUpdate::solve`] returns: the status with the residuals, and a
/// solution when the status is usable. A failed solve is an outcome, never a panic; the
/// caller decides what to fly (e.g. the previous input).
#[derive(Clone, Debug, PartialEq)]
pub struct UpdateOutcome {
    /// The solver's verdict.
    pub status: UpdateStatus,
    /// The solution, when `status.is_solved()`.
    pub solution: Option<UpdateSolution>,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Primal residual (scaled problem).
    pub primal_residual: f64,
    /// Dual residual (scaled problem).
    pub dual_residual: f64,
    /// Relative duality gap.
    pub gap_relative: f64,
}

/// The input update of Eq. (16), `min ||S (F u + d_hat)||_l + alpha ||D S_u u||_l` subject
/// to `L u <= q_max`, posed as the convex program (17).
///
/// The program's structure is built once; [`InputUpdate::solve`] replaces only the vectors
/// that depend on the estimate `d_hat` (clarabel's `update_b`, `update_q`, which need presolve
/// and zero-dropping off, as set here), and [`InputUpdate::solve_at_gate`] those that depend on
/// the next aircraft's initial deviation too.
pub struct InputUpdate {
    lifted: LiftedSystem,
    constraints: ConstraintSet,
    state_cost: Scaling,
    input_cost: Scaling,
    settings: UpdateSettings,
    program: Program,
    solver: DefaultSolver<f64>,
    /// The estimate (with any free response) the solver's vectors were built for.
    current: Col<f64>,
    /// The initial deviation `x~(0)` the solver's vectors were built for.
    current_x0: Col<f64>,
    /// Whether the tightening changed since the solver's vectors were built.
    stale: bool,
}

impl std::fmt::Debug for InputUpdate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InputUpdate")
            .field("settings", &self.settings)
            .field("variables", &self.program.layout.n_vars)
            .field("rows", &self.program.b0.len())
            .finish_non_exhaustive()
    }
}

impl InputUpdate {
    /// Sets the problem up with its vectors built for the nominal estimate `d_hat = d0`.
    ///
    /// # Errors and panics
    /// As [`InputUpdate::with_estimate`].
    #[track_caller]
    pub fn new(
        lifted: &LiftedSystem,
        constraints: ConstraintSet,
        state_cost: &Scaling,
        input_cost: &Scaling,
        settings: &UpdateSettings,
    ) -> Result<Self, UpdateError> {
        Self::with_estimate(lifted, constraints, state_cost, input_cost, settings, lifted.d0())
    }

    /// Sets the problem up with its vectors built for `d_hat`.
    ///
    /// # Errors
    /// [`UpdateError::Value`] for settings out of range or a non-finite `d_hat`;
    /// [`UpdateError::Solver`] if clarabel rejects the program.
    ///
    /// # Panics
    /// If the constraint set or a cost scaling is not of the lifted system's samples, states
    /// and inputs, or `d_hat` is not `N n_x` long.
    #[track_caller]
    pub fn with_estimate(
        lifted: &LiftedSystem,
        constraints: ConstraintSet,
        state_cost: &Scaling,
        input_cost: &Scaling,
        settings: &UpdateSettings,
        d_hat: ColRef<'_, f64>,
    ) -> Result<Self, UpdateError> {
        let (n, nx, nu) = (lifted.n(), lifted.nx(), lifted.nu());
        if (constraints.n(), constraints.nx(), constraints.nu()) != (n, nx, nu) {
            mismatch(
                "constraint set",
                format_args!("{n} samples, {nx} states, {nu} inputs"),
                format_args!(
                    "{} samples, {} states, {} inputs",
                    constraints.n(),
                    constraints.nx(),
                    constraints.nu()
                ),
            );
        }
        check_len("state cost samples", n, state_cost.n());
        check_len("state cost entries", nx, state_cost.entries());
        check_len("input cost samples", n, input_cost.n());
        check_len("input cost entries", nu, input_cost.entries());
        check_len("d_hat", n * nx, d_hat.nrows());
        if !(settings.alpha >= 0.0 && settings.alpha.is_finite()) {
            return Err(UpdateError::Value {
                what: "alpha".into(),
                value: settings.alpha,
                expected: "a finite number >= 0",
            });
        }
        if !(settings.tolerance > 0.0 && settings.tolerance < 1.0) {
            return Err(UpdateError::Value {
                what: "tolerance".into(),
                value: settings.tolerance,
                expected: "a number in (0, 1)",
            });
        }
        if !(settings.static_regularization >= 0.0 && settings.static_regularization < 1.0) {
            return Err(UpdateError::Value {
                what: "static_regularization".into(),
                value: settings.static_regularization,
                expected: "a number in [0, 1)",
            });
        }
        check_finite("d_hat", d_hat)?;
        let f = (settings.formulation == Formulation::Condensed).then(|| lifted.f_dense());
        let program = qp::assemble(&Inputs {
            lifted,
            constraints: &constraints,
            state_cost,
            input_cost,
            settings,
            f: f.as_ref(),
        });
        let solver_settings = solver_settings(settings)?;
        let q = program.q(lifted, d_hat);
        let b = program.b(d_hat, lifted.x0_deviation());
        let solver =
            DefaultSolver::new(&program.p, &q, &program.a, &b, &program.cones, solver_settings)
                .map_err(|e| UpdateError::Solver(e.to_string()))?;
        if !solver.is_data_update_allowed() {
            return Err(UpdateError::Solver(
                "the solver changed the problem structure; vector updates are impossible".into(),
            ));
        }
        Ok(Self {
            lifted: lifted.clone(),
            constraints,
            state_cost: state_cost.clone(),
            input_cost: input_cost.clone(),
            settings: settings.clone(),
            program,
            solver,
            current: d_hat.to_owned(),
            current_x0: lifted.x0_deviation().to_owned(),
            stale: false,
        })
    }

    /// Tightens the constraint rows: row `r` of [`InputUpdate::constraints`] holds as
    /// `L_r u <= q_max,r - by[r]` in the solves from now on (a negative entry loosens it).
    /// Replaces the previous tightening; zeros give back the rows as built. Only the
    /// right-hand side changes, so the program keeps its structure (a vector update, as for
    /// a new estimate).
    ///
    /// # Errors
    /// [`UpdateError::Value`] for a non-finite entry.
    ///
    /// # Panics
    /// If `by` is not one entry per row of the constraint set.
    #[track_caller]
    pub fn tighten(&mut self, by: &[f64]) -> Result<(), UpdateError> {
        check_len("tightening (one entry per constraint row)", self.constraints.len(), by.len());
        if let Some((r, &value)) = by.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(UpdateError::Value {
                what: format!("tightening of row {r} ({})", self.constraints.rows()[r].name),
                value,
                expected: "a finite number",
            });
        }
        let program = &mut self.program;
        for ((scaled, &value), factor) in
            program.tightening.iter_mut().zip(by).zip(&program.constraint_factor)
        {
            *scaled = value * factor;
        }
        self.stale = true;
        Ok(())
    }

    /// The lifted model the update was built on.
    pub fn lifted(&self) -> &LiftedSystem {
        &self.lifted
    }

    /// The constraints.
    pub fn constraints(&self) -> &ConstraintSet {
        &self.constraints
    }

    /// The settings.
    pub fn settings(&self) -> &UpdateSettings {
        &self.settings
    }

    /// Number of solver variables and constraint rows (sparse: both `O(N)`).
    pub fn size(&self) -> (usize, usize) {
        (self.program.layout.n_vars, self.program.b0.len())
    }

    /// Nonzeros of `P` and `A` handed to the solver.
    pub fn nonzeros(&self) -> usize {
        self.program.p.nnz() + self.program.a.nnz()
    }

    /// Solves Eq. (16) for the estimate `d_hat_j` (lifted, `N n_x`): Eqs. (15)-(17). The
    /// prediction is `F u + d_hat`, so `d_hat` holds the whole disturbance, any free
    /// response included; the rows on `x~(0)` take the lifted system's
    /// ([`LiftedSystem::x0_deviation`]).
    ///
    /// # Errors
    /// [`UpdateError::Value`] for a non-finite `d_hat`; [`UpdateError::Solver`] if clarabel
    /// refuses the new vectors. A solve that fails is an [`UpdateOutcome`], not an error.
    ///
    /// # Panics
    /// If `d_hat` is not `N n_x` long.
    #[track_caller]
    pub fn solve(&mut self, d_hat: ColRef<'_, f64>) -> Result<UpdateOutcome, UpdateError> {
        check_len("d_hat", self.current.nrows(), d_hat.nrows());
        check_finite("d_hat", d_hat)?;
        let x0 = self.lifted.x0_deviation().to_owned();
        self.solve_for(d_hat, x0.as_ref())
    }

    /// Solves Eq. (16) for the next aircraft at its gate, with its own initial deviation
    /// `x~0` (`n_x`, state units, as measured there): the prediction of Eq. (15) is
    /// `F u + d_hat + d0(x~0)`, with `d_hat` the estimate of the repetitive disturbance alone
    /// (as `ilc_estimation::disturbance_measurement` feeds the filter) and `d0(x~0)` the free
    /// response of Eq. (10) ([`LiftedSystem::free_response`]); and the rows on `x~(0)` (e.g.
    /// the envelope's at sample 0, [`crate::Var::State`] `k = 0`) take `x~0`, a known value
    /// on their right-hand side.
    ///
    /// # Errors
    /// [`UpdateError::Value`] for a non-finite `x~0` or `d_hat`; [`UpdateError::Solver`] if
    /// clarabel refuses the new vectors. A solve that fails is an [`UpdateOutcome`].
    ///
    /// # Panics
    /// If `x0` is not `n_x` long or `d_hat` not `N n_x`.
    #[track_caller]
    pub fn solve_at_gate(
        &mut self,
        x0: ColRef<'_, f64>,
        d_hat: ColRef<'_, f64>,
    ) -> Result<UpdateOutcome, UpdateError> {
        check_len("x~0", self.lifted.nx(), x0.nrows());
        check_len("d_hat", self.current.nrows(), d_hat.nrows());
        check_finite("x~0", x0)?;
        check_finite("d_hat", d_hat)?;
        let mut predicted = self.lifted.free_response(x0);
        predicted += d_hat;
        self.solve_for(predicted.as_ref(), x0)
    }

    /// Eqs. (15)-(17) for the disturbance `d` of the prediction `F u + d` and the initial
    /// deviation `x0` of the rows on `x~(0)` (both checked by the caller).
    fn solve_for(
        &mut self,
        d: ColRef<'_, f64>,
        x0: ColRef<'_, f64>,
    ) -> Result<UpdateOutcome, UpdateError> {
        if self.stale || d != self.current.as_ref() || x0 != self.current_x0.as_ref() {
            let b = self.program.b(d, x0);
            self.solver.update_b(&b).map_err(|e| UpdateError::Solver(e.to_string()))?;
            self.stale = false;
            if self.program.qd.is_some() {
                let q = self.program.q(&self.lifted, d);
                self.solver.update_q(&q).map_err(|e| UpdateError::Solver(e.to_string()))?;
            }
            self.current = d.to_owned();
            self.current_x0 = x0.to_owned();
        }
        self.solver.solve();
        let info = &self.solver.info;
        let status = UpdateStatus::from_solver(self.solver.solution.status);
        let solution = status.is_solved().then(|| self.solution(d));
        Ok(UpdateOutcome {
            status,
            solution,
            iterations: info.iterations,
            primal_residual: info.res_primal,
            dual_residual: info.res_dual,
            gap_relative: info.gap_rel,
        })
    }

    fn solution(&self, d_hat: ColRef<'_, f64>) -> UpdateSolution {
        let layout = &self.program.layout;
        let z = &self.solver.solution.x;
        let (n, nx, nu) = (layout.n, layout.nx, layout.nu);
        let input = Col::from_fn(n * nu, |r| z[r] * layout.var_scale[r]);
        let predicted = match layout.x_offset {
            Some(offset) => Col::from_fn(n * nx, |r| z[offset + r] * layout.var_scale[offset + r]),
            None => {
                let mut x = self.lifted.apply_f(input.as_ref());
                x += d_hat;
                x
            }
        };
        let (tracking, smoothing) = self.objective_parts(input.as_ref(), predicted.as_ref());
        UpdateSolution {
            objective: tracking + self.settings.alpha * smoothing,
            input,
            predicted,
            tracking,
            smoothing,
        }
    }

    /// `||S x||_l` and `||D S_u u||_l` (l2: squared) evaluated from their definitions.
    pub fn objective_parts(&self, u: ColRef<'_, f64>, x: ColRef<'_, f64>) -> (f64, f64) {
        let norm = self.settings.norm;
        let combine = |values: &mut dyn Iterator<Item = f64>| match norm {
            Norm::L1 => values.map(f64::abs).sum(),
            Norm::L2 => values.map(|v| v * v).sum(),
            Norm::Linf => values.fold(0.0, |m: f64, v| m.max(v.abs())),
        };
        let tracking = combine(&mut self.state_cost.apply(x).iter().copied());
        let rows = difference_rows(
            self.settings.difference,
            &self.input_cost,
            self.lifted.n(),
            self.lifted.nu(),
        );
        let nu = self.lifted.nu();
        let smoothing = combine(
            &mut rows.iter().map(|row| row.iter().map(|&((k, i), c)| c * u[k * nu + i]).sum()),
        );
        (tracking, smoothing)
    }
}

pub(crate) fn check_finite(what: &str, v: ColRef<'_, f64>) -> Result<(), UpdateError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(r) => Err(UpdateError::Value {
            what: format!("{what}[{r}]"),
            value: v[r],
            expected: "a finite number",
        }),
    }
}

fn solver_settings(settings: &UpdateSettings) -> Result<DefaultSettings<f64>, UpdateError> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(settings.max_iterations)
        .tol_gap_abs(settings.tolerance)
        .tol_gap_rel(settings.tolerance)
        .tol_feas(settings.tolerance)
        // Vector updates between flights need the problem exactly as assembled.
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        // One thread: the same numbers on any machine and thread count.
        .max_threads(1)
        .iterative_refinement_enable(settings.iterative_refinement)
        .static_regularization_constant(settings.static_regularization)
        .build()
        .map_err(|e| UpdateError::Solver(e.to_string()))
}
