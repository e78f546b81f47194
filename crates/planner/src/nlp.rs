//! The collocated climb problem as a nonlinear program: Hermite-Simpson collocation in
//! along-track distance, with the flight envelope at every node and midpoint and the input
//! rates between consecutive points.
//!
//! The independent variable is the along-track distance `s` from the runway's departure
//! end. The states are `y = (V, gamma, h, m, t)` and the inputs `u = (T, C_L)`; with the
//! vertical model's time derivatives `f` (Eq. (23)),
//!
//! ```text
//! dy/ds = (V', gamma', h', m', 1) / s',    s' = V cos(gamma) + W
//! ```
//!
//! The mesh has a node at every constrained waypoint, so the procedure's altitude limits are
//! bounds at nodes; the segment after the last waypoint has a free length `L`. Each interval
//! of length `H` has the separated Hermite-Simpson defects
//!
//! ```text
//! y_{k+1} - y_k - H/6 (f_k + 4 f_c + f_{k+1}) = 0
//! y_c - (y_k + y_{k+1})/2 - H/8 (f_k - f_{k+1}) = 0
//! ```
//!
//! Every function of the program is one small [`Element`] of a few variables, generic over
//! the scalar, so its Jacobian (one dual pass per variable) and the Hessian of its weighted
//! rows (one hyper-dual pass per pair) are exact.

use crate::problem::ClimbProblem;
use ilc_atmosphere::num_dual::{Dual64, HyperDual64};
use ilc_atmosphere::{Scalar, speed};
use ilc_dynamics::vertical::{self, VerticalModel};
use ilc_envelope::Limit;

/// Variables per collocation point: `V, gamma, h, m, t, T, C_L`.
pub(crate) const NP: usize = 7;
/// Index of each variable within a point.
pub(crate) const IV: usize = 0;
pub(crate) const IG: usize = 1;
pub(crate) const IH: usize = 2;
pub(crate) const IM: usize = 3;
pub(crate) const IT: usize = 4;
pub(crate) const ITHRUST: usize = 5;
pub(crate) const ICL: usize = 6;
/// States per point (the first five variables).
pub(crate) const NS: usize = 5;

/// Scale of each point variable (the solver's variable is the physical value divided by it).
pub(crate) const POINT_SCALE: [f64; NP] = [100.0, 0.1, 1000.0, 1000.0, 100.0, 1e5, 1.0];
/// Scale of the free final length, m.
pub(crate) const LENGTH_SCALE: f64 = 1e5;
/// Shortest final segment, m.
pub(crate) const MIN_FINAL_LENGTH_M: f64 = 1000.0;
/// Multipliers below this weigh nothing in the Hessian of the Lagrangian (the SQP skips an
/// element whose every multiplier is below it).
pub(crate) const WEIGHT_FLOOR: f64 = 1e-8;

/// The mesh: points `0..P` (even: nodes, odd: midpoints), intervals between nodes.
#[derive(Clone, Debug)]
pub(crate) struct Mesh {
    /// Along-track position of each point on the fixed part, m; for points of the free
    /// segment, the position of its start.
    pub base_m: Vec<f64>,
    /// For points of the free segment, the fraction of `L` past its start (0 elsewhere).
    pub fraction: Vec<f64>,
    /// For each interval: fixed length (m), or `None` for an interval of the free segment.
    pub interval_m: Vec<Option<f64>>,
    /// Intervals of the free segment.
    pub free_intervals: usize,
    /// The node index of each waypoint constraint.
    pub waypoint_points: Vec<usize>,
}

impl Mesh {
    pub fn points(&self) -> usize {
        self.base_m.len()
    }

    pub fn intervals(&self) -> usize {
        self.interval_m.len()
    }

    /// Along-track position of point `p` for a final length `length_m`.
    pub fn position<S: Scalar>(&self, p: usize, length_m: S) -> S {
        length_m * self.fraction[p] + self.base_m[p]
    }

    /// Length of interval `i` for a final length `length_m`.
    pub fn interval_length<S: Scalar>(&self, i: usize, length_m: S) -> S {
        match self.interval_m[i] {
            Some(h) => S::cst(h),
            None => length_m / self.free_intervals as f64,
        }
    }

    /// A mesh from `start_m` through the waypoints (`stops_m`, increasing, each beyond the
    /// start) to a free end, with about `intervals` intervals in all for a guessed total
    /// length: at least two per segment, the rest by length.
    pub fn new(start_m: f64, stops_m: &[f64], guess_end_m: f64, intervals: usize) -> Self {
        let mut bounds = vec![start_m];
        bounds.extend_from_slice(stops_m);
        let free_start = *bounds.last().unwrap_or(&start_m);
        let total = (guess_end_m - start_m).max(1.0);
        let count = |length: f64| ((intervals as f64 * length / total).round() as usize).max(2);
        let (mut base_m, mut fraction, mut interval_m) = (Vec::new(), Vec::new(), Vec::new());
        let mut waypoint_points = Vec::new();
        for w in bounds.windows(2) {
            let k = count(w[1] - w[0]);
            let h = (w[1] - w[0]) / k as f64;
            for j in 0..k {
                base_m.push(w[0] + j as f64 * h);
                base_m.push(w[0] + (j as f64 + 0.5) * h);
                fraction.extend([0.0, 0.0]);
                interval_m.push(Some(h));
            }
            waypoint_points.push(base_m.len());
        }
        let free_intervals = count(guess_end_m - free_start);
        for j in 0..free_intervals {
            let f = j as f64 / free_intervals as f64;
            base_m.extend([free_start, free_start]);
            fraction.extend([f, f + 0.5 / free_intervals as f64]);
            interval_m.push(None);
        }
        base_m.push(free_start);
        fraction.push(1.0);
        Self { base_m, fraction, interval_m, free_intervals, waypoint_points }
    }
}

/// One function of the program and the variables it reads.
#[derive(Clone, Debug)]
pub(crate) enum Element {
    /// The two Hermite-Simpson defects of an interval (10 equality rows).
    Defect { interval: usize },
    /// The envelope limits at a point (one inequality row per limit).
    Path { point: usize },
    /// The initial state (5 equality rows).
    Initial,
    /// The final altitude, level flight and cruise Mach (3 equality rows).
    Final,
    /// A waypoint's altitude window and speed limit at its node (inequality rows).
    Waypoint { index: usize },
    /// The free segment's minimum length (one inequality row).
    FinalLength,
    /// The input rates between a point and the next, `|u(p+1) - u(p)| <= r (t(p+1) - t(p))`
    /// (two inequality rows per input with a rate limit).
    InputRate { point: usize },
}

/// Whether `limit` is a function of the initial point's variables that the initial state
/// fixes: every limit on the state alone (the initial element fixes `V, gamma, h, m, t`, and
/// the first point's position is fixed). There it is a constant, which
/// [`ClimbProblem::validated`] checks.
pub(crate) fn fixed_at_start(limit: Limit) -> bool {
    !limit.uses_input()
}

/// Whether `limit` is a function of what the final element fixes at the last point (level
/// flight, the cruise Mach): the path-angle limits and M_MO. There it is a constant, which
/// [`ClimbProblem::validated`] checks.
pub(crate) fn fixed_at_end(limit: Limit) -> bool {
    matches!(limit, Limit::GammaMin(_) | Limit::GammaMax(_) | Limit::MaxOperatingMach(_))
}

/// The program: mesh, elements, variable layout.
pub(crate) struct Nlp<'a> {
    pub problem: &'a ClimbProblem,
    pub mesh: Mesh,
    /// The envelope's limits, each a row of every path element but the first and last.
    pub limits: Vec<Limit>,
    /// The limits of the first and last points: those that the initial state and the final
    /// condition do not fix ([`fixed_at_start`], [`fixed_at_end`]). A limit on variables that
    /// the boundary's equalities fix is a constant there, and where it binds (`gamma >= 0`
    /// at the level end of every climb) its gradient is the equality's: the two rows are
    /// linearly dependent, their QP multipliers any split of their sum, and the
    /// interior-point solver's split drifted to large opposite values (1.4e3 to 2.5e5
    /// against a net -2e-3 at 55 t), which set the merit's weight.
    boundary_limits: [Vec<Limit>; 2],
    /// The input-rate limits in SI, from the initial state
    /// ([`ilc_envelope::EnvelopeSettings::input_rates`]).
    pub rates: [Option<f64>; vertical::NU],
    pub elements: Vec<Element>,
    /// Number of variables: `NP` per point and the final length.
    pub n_vars: usize,
}

/// Physical values from scaled variables.
fn unscale<S: Scalar>(v: &[S], scales: &[f64]) -> Vec<S> {
    v.iter().zip(scales).map(|(x, s)| *x * *s).collect()
}

impl<'a> Nlp<'a> {
    pub fn new(problem: &'a ClimbProblem, mesh: Mesh) -> Self {
        let limits = ilc_envelope::limits(&problem.model, &problem.envelope);
        let mut elements = vec![Element::Initial, Element::Final, Element::FinalLength];
        elements.extend((0..mesh.intervals()).map(|interval| Element::Defect { interval }));
        elements.extend((0..mesh.points()).map(|point| Element::Path { point }));
        elements.extend((0..problem.waypoints.len()).map(|index| Element::Waypoint { index }));
        let start = &problem.initial;
        let x0 = [start.tas_m_s, start.gamma_rad, start.along_track_m, start.alt_m, start.mass_kg];
        let rates = problem.envelope.input_rates(&problem.model, &x0);
        if rates.iter().any(Option::is_some) {
            elements.extend((0..mesh.points() - 1).map(|point| Element::InputRate { point }));
        }
        let n_vars = mesh.points() * NP + 1;
        let keep = |fixed: fn(Limit) -> bool| -> Vec<Limit> {
            limits.iter().copied().filter(|l| !fixed(*l)).collect()
        };
        let boundary_limits = [keep(fixed_at_start), keep(fixed_at_end)];
        Self { problem, mesh, limits, boundary_limits, rates, elements, n_vars }
    }

    /// Multipliers for this program, whose points are at `s` m along track, from those of
    /// another mesh of the same problem's structure (`old`, in [`Nlp::new`]'s element order,
    /// of a program whose points were at `old_s`): a warm start from a plan of another
    /// take-off mass, whose schedule climb and so mesh split the route differently. Each
    /// kind of row is carried as the continuous multiplier it discretises, interpolated in
    /// along-track position between rows of its own kind:
    /// - a defect's Simpson rows estimate the costate (`p = -lambda / scale`), whatever the
    ///   interval: interpolated as they are;
    /// - its interpolation rows, and a point's path limits, carry the interval's length as
    ///   their quadrature weight: interpolated per metre and multiplied by the new length,
    ///   nodes from nodes and midpoints from midpoints (Simpson weighs an interval's ends
    ///   and midpoint 1 : 4 : 1);
    /// - the input rates' are an integral of those along the path: interpolated as they
    ///   are;
    /// - the initial state, the final condition, the free segment's length and the
    ///   waypoints are the same rows in both programs: copied.
    ///
    /// `None` where `old` does not have the element and row counts of that layout.
    pub fn carried_multipliers(
        &self,
        s: &[f64],
        old: &[Vec<f64>],
        old_s: &[f64],
    ) -> Option<Vec<Vec<f64>>> {
        let (old_points, waypoints) = (old_s.len(), self.problem.waypoints.len());
        let old_intervals = old_points.checked_sub(1)? / 2;
        let has_rates = self.elements.iter().any(|e| matches!(e, Element::InputRate { .. }));
        let count =
            3 + old_intervals + old_points + waypoints + if has_rates { old_points - 1 } else { 0 };
        if old.len() != count || old_points < 3 || old_points % 2 == 0 {
            return None;
        }
        let (defects, rest) = old[3..].split_at(old_intervals);
        let (path, rest) = rest.split_at(old_points);
        let (waypoint_rows, rate_rows) = rest.split_at(waypoints);
        // The quadrature weight of point p: its interval's length at a midpoint, half of
        // each adjacent interval's at a node.
        let weight = |s: &[f64], p: usize| {
            if p % 2 == 1 {
                s[p + 1] - s[p - 1]
            } else {
                (s[(p + 2).min(s.len() - 1)] - s[p.saturating_sub(2)]) / 2.0
            }
        };
        // Interpolates rows at the sites `at` (increasing) to `x`, each row divided by its
        // site's weight.
        let between = |at: &[(f64, f64, &Vec<f64>)], x: f64| -> Vec<f64> {
            let last = at.len() - 1;
            let upper = at.partition_point(|&(site, ..)| site <= x).clamp(last.min(1), last);
            let ((s0, w0, r0), (s1, w1, r1)) = (at[upper.saturating_sub(1)], at[upper]);
            let f = if s1 > s0 { ((x - s0) / (s1 - s0)).clamp(0.0, 1.0) } else { 0.0 };
            r0.iter().zip(r1).map(|(a, b)| (1.0 - f) * a / w0 + f * b / w1).collect()
        };
        // The old rows of each kind at their sites: (position, weight, rows).
        let per_metre: Vec<_> = defects
            .iter()
            .enumerate()
            .map(|(k, rows)| (old_s[2 * k + 1], old_s[2 * k + 2] - old_s[2 * k], rows))
            .collect();
        let costates: Vec<_> = per_metre.iter().map(|&(x, _, rows)| (x, 1.0, rows)).collect();
        let interior = |parity: usize| -> Vec<_> {
            (1..old_points - 1)
                .filter(|q| q % 2 == parity)
                .map(|q| (old_s[q], weight(old_s, q), &path[q]))
                .collect()
        };
        let (nodes, midpoints) = (interior(0), interior(1));
        let end = |q: usize| [(old_s[q], weight(old_s, q), &path[q])];
        let (first, last) = (end(0), end(old_points - 1));
        let rates: Vec<_> = rate_rows
            .iter()
            .enumerate()
            .map(|(q, rows)| ((old_s[q] + old_s[q + 1]) / 2.0, 1.0, rows))
            .collect();
        let mut out = Vec::with_capacity(self.elements.len());
        for element in &self.elements {
            let rows = match *element {
                Element::Initial => old[0].clone(),
                Element::Final => old[1].clone(),
                Element::FinalLength => old[2].clone(),
                Element::Waypoint { index } => waypoint_rows[index].clone(),
                Element::Defect { interval } => {
                    let (p, h) = (2 * interval + 1, s[2 * interval + 2] - s[2 * interval]);
                    let mut rows = between(&costates, s[p])[..NS].to_vec();
                    rows.extend(between(&per_metre, s[p])[NS..].iter().map(|v| v * h));
                    rows
                }
                Element::Path { point } => {
                    let from: &[_] = match point {
                        0 => &first,
                        p if p + 1 == s.len() => &last,
                        p if p % 2 == 0 => &nodes,
                        _ => &midpoints,
                    };
                    let w = weight(s, point);
                    between(from, s[point]).iter().map(|v| v * w).collect()
                }
                Element::InputRate { point } => between(&rates, (s[point] + s[point + 1]) / 2.0),
            };
            if rows.len() != self.rows(element) {
                return None;
            }
            out.push(rows);
        }
        Some(out)
    }

    /// The limits of the path element at `point`, one row each.
    pub fn path_limits(&self, point: usize) -> &[Limit] {
        if point == 0 {
            &self.boundary_limits[0]
        } else if point + 1 == self.mesh.points() {
            &self.boundary_limits[1]
        } else {
            &self.limits
        }
    }

    /// The state `x`, input `u` and time of the path element at `point` from its scaled
    /// variables `v` (the point's and the length), as its limits read them.
    fn path_point<S: Scalar>(
        &self,
        point: usize,
        v: &[S],
    ) -> ([S; vertical::NX], [S; vertical::NU], S) {
        let y = unscale(&v[..NP], &POINT_SCALE);
        let s_m = self.mesh.position(point, v[NP] * LENGTH_SCALE);
        ([y[IV], y[IG], s_m, y[IH], y[IM]], [y[ITHRUST], y[ICL]], y[IT])
    }

    pub fn length_var(&self) -> usize {
        self.n_vars - 1
    }

    pub fn var(&self, point: usize, j: usize) -> usize {
        point * NP + j
    }

    /// The variables an element reads (solver indices), in the order `eval` takes them.
    pub fn vars(&self, element: &Element) -> Vec<usize> {
        let point = |p: usize| (0..NP).map(move |j| p * NP + j);
        let last = self.mesh.points() - 1;
        match *element {
            Element::Defect { interval } => {
                let mut v: Vec<usize> = (2 * interval..=2 * interval + 2).flat_map(point).collect();
                v.push(self.length_var());
                v
            }
            Element::Path { point: p } => {
                let mut v: Vec<usize> = point(p).collect();
                v.push(self.length_var());
                v
            }
            Element::Initial => point(0).collect(),
            Element::Final => {
                let mut v: Vec<usize> = point(last).collect();
                v.push(self.length_var());
                v
            }
            Element::Waypoint { index } => point(self.mesh.waypoint_points[index]).collect(),
            Element::FinalLength => vec![self.length_var()],
            Element::InputRate { point: p } => (p..=p + 1).flat_map(point).collect(),
        }
    }

    /// Whether the element's rows are equalities.
    pub fn is_equality(element: &Element) -> bool {
        matches!(element, Element::Defect { .. } | Element::Initial | Element::Final)
    }

    /// Number of rows of an element.
    pub fn rows(&self, element: &Element) -> usize {
        match *element {
            Element::Defect { .. } => 2 * NS,
            Element::Path { point } => self.path_limits(point).len(),
            Element::Initial => NS,
            Element::Final => 3,
            Element::Waypoint { index } => {
                let w = &self.problem.waypoints[index];
                usize::from(w.min_alt_m.is_some())
                    + usize::from(w.max_alt_m.is_some())
                    + usize::from(w.max_cas_m_s.is_some())
            }
            Element::FinalLength => 1,
            Element::InputRate { .. } => 2 * self.rates.iter().flatten().count(),
        }
    }

    /// `dy/ds` at a point (physical values) and the time derivatives' along-track speed.
    fn slope<S: Scalar>(&self, y: &[S], u: &[S], s_m: S) -> [S; NS] {
        let model: &VerticalModel = &self.problem.model;
        let x = [y[IV], y[IG], s_m, y[IH], y[IM]];
        let uu = [u[0], u[1]];
        let d = model.derivative_at(&x, &uu, y[IT]);
        let ground = d[vertical::X];
        [
            d[vertical::V] / ground,
            d[vertical::GAMMA] / ground,
            d[vertical::H] / ground,
            d[vertical::M] / ground,
            ground.recip(),
        ]
    }

    /// The element's rows at scaled variables `v` (as listed by [`Nlp::vars`]), each row in
    /// units of its scale (`<= 0` for inequalities, `= 0` for equalities).
    pub fn eval<S: Scalar>(&self, element: &Element, v: &[S]) -> Vec<S> {
        let problem = self.problem;
        match *element {
            Element::Defect { interval } => {
                let length = v[3 * NP] * LENGTH_SCALE;
                let p = |k: usize| unscale(&v[k * NP..(k + 1) * NP], &POINT_SCALE);
                let (a, c, b) = (p(0), p(1), p(2));
                let s = |q: usize| self.mesh.position(2 * interval + q, length);
                let fa = self.slope(&a[..NS], &a[NS..], s(0));
                let fc = self.slope(&c[..NS], &c[NS..], s(1));
                let fb = self.slope(&b[..NS], &b[NS..], s(2));
                let h = self.mesh.interval_length(interval, length);
                let mut rows = Vec::with_capacity(2 * NS);
                for j in 0..NS {
                    let simpson = b[j] - a[j] - h / 6.0 * (fa[j] + fc[j] * 4.0 + fb[j]);
                    rows.push(simpson / POINT_SCALE[j]);
                }
                for j in 0..NS {
                    let interpolation = c[j] - (a[j] + b[j]) * 0.5 - h / 8.0 * (fa[j] - fb[j]);
                    rows.push(interpolation / POINT_SCALE[j]);
                }
                rows
            }
            Element::Path { point } => {
                let (x, u, t) = self.path_point(point, v);
                self.path_limits(point)
                    .iter()
                    .map(|limit| limit.value_at(&problem.model, &x, &u, t) / limit.scale())
                    .collect()
            }
            Element::Initial => {
                let start = &problem.initial;
                let target = [start.tas_m_s, start.gamma_rad, start.alt_m, start.mass_kg, 0.0];
                (0..NS).map(|j| v[j] - target[j] / POINT_SCALE[j]).collect()
            }
            Element::Final => {
                let y = unscale(&v[..NP], &POINT_SCALE);
                // The cruise Mach at the air's temperature where the climb ends.
                let s_m = self.mesh.position(self.mesh.points() - 1, v[NP] * LENGTH_SCALE);
                let dev = problem.model.params.isa_dev_at(s_m, y[IH]);
                let mach = speed::tas_to_mach(y[IV], y[IH], dev);
                vec![
                    (y[IH] - problem.final_alt_m) / POINT_SCALE[IH],
                    y[IG] / POINT_SCALE[IG],
                    mach - problem.cruise_mach,
                ]
            }
            Element::Waypoint { index } => {
                let w = &problem.waypoints[index];
                let y = unscale(&v[..NP], &POINT_SCALE);
                let mut rows = Vec::new();
                if let Some(min) = w.min_alt_m {
                    rows.push((-y[IH] + min) / POINT_SCALE[IH]);
                }
                if let Some(max) = w.max_alt_m {
                    rows.push((y[IH] - max) / POINT_SCALE[IH]);
                }
                if let Some(max) = w.max_cas_m_s {
                    let dev = problem.model.params.isa_dev_at(S::cst(w.along_track_m), y[IH]);
                    rows.push((speed::tas_to_cas(y[IV], y[IH], dev) - max) / 100.0);
                }
                rows
            }
            Element::FinalLength => vec![-v[0] + MIN_FINAL_LENGTH_M / LENGTH_SCALE],
            Element::InputRate { .. } => {
                let (a, b) = (&v[..NP], &v[NP..2 * NP]);
                let elapsed = (b[IT] - a[IT]) * POINT_SCALE[IT];
                let mut rows = Vec::new();
                for (j, rate) in
                    [(ITHRUST, self.rates[vertical::THRUST]), (ICL, self.rates[vertical::CL])]
                {
                    let Some(rate) = rate else { continue };
                    let step = (b[j] - a[j]) * POINT_SCALE[j];
                    for sign in [1.0, -1.0] {
                        rows.push((step * sign - elapsed * rate) / POINT_SCALE[j]);
                    }
                }
                rows
            }
        }
    }

    /// Values and Jacobian (row-major, `rows x vars`) of an element at `z`.
    pub fn jacobian(&self, element: &Element, z: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        let vars = self.vars(element);
        let base: Vec<Dual64> = vars.iter().map(|&i| Dual64::from(z[i])).collect();
        let mut values = Vec::new();
        let mut jac = vec![vec![0.0; vars.len()]; self.rows(element)];
        for a in 0..vars.len() {
            let mut v = base.clone();
            v[a] = Dual64::new(z[vars[a]], 1.0);
            let out = self.eval(element, &v);
            if a == 0 {
                values = out.iter().map(|o| o.re).collect();
            }
            for (r, o) in out.iter().enumerate() {
                jac[r][a] = o.eps;
            }
        }
        (values, jac)
    }

    /// `sum_r w_r row_r` of an element at scaled variables `v`: of a path element only its
    /// limits whose weight is at least [`WEIGHT_FLOOR`] (the others' terms are below the
    /// Hessian's proximal term by far), so that the limits that do not bind cost nothing.
    fn weighted_rows<S: Scalar>(&self, element: &Element, v: &[S], weights: &[f64]) -> S {
        let sum =
            |rows: Vec<S>| rows.iter().zip(weights).fold(S::cst(0.0), |s, (r, w)| s + *r * *w);
        match *element {
            Element::Path { point } => {
                let (x, u, t) = self.path_point(point, v);
                self.path_limits(point)
                    .iter()
                    .zip(weights)
                    .filter(|(_, w)| w.abs() >= WEIGHT_FLOOR)
                    .fold(S::cst(0.0), |sum, (limit, w)| {
                        sum + limit.value_at(&self.problem.model, &x, &u, t) / limit.scale() * *w
                    })
            }
            _ => sum(self.eval(element, v)),
        }
    }

    /// Whether the element's rows may have a second derivative in their variables: not the
    /// rows linear in them (the initial state, the final length, the input rates). A
    /// defect's Hessian is [`Nlp::defect_hessian`]'s.
    fn curved(element: &Element) -> bool {
        !matches!(element, Element::Initial | Element::FinalLength | Element::InputRate { .. })
    }

    /// `h sum_j c_j f_j` at one point of a defect: the point's slope `f = dy/ds` (its
    /// scaled variables `v`, [`NP`] of them, at position `2 interval + q` of the mesh for the
    /// scaled length `length`) weighted by `c` and times the interval's length `h`. A
    /// defect's rows are linear in its variables but for these terms, one per point.
    fn weighted_slope<S: Scalar>(
        &self,
        interval: usize,
        q: usize,
        v: &[S],
        length: S,
        c: &[f64; NS],
    ) -> S {
        let length = length * LENGTH_SCALE;
        let y = unscale(v, &POINT_SCALE);
        let f = self.slope(&y[..NS], &y[NS..], self.mesh.position(2 * interval + q, length));
        let h = self.mesh.interval_length(interval, length);
        let sum = (0..NS).fold(S::cst(0.0), |sum, j| sum + f[j] * c[j]);
        h * sum
    }

    /// The Hessian of `sum_r w_r row_r` of a defect at `z`. Its Simpson rows are `(b - a -
    /// h/6 (f_a + 4 f_c + f_b)) / scale` and its interpolation rows `(c - (a + b)/2 - h/8
    /// (f_a - f_b)) / scale`, so the weighted sum is linear but for `-sum_q h sum_j c_qj
    /// f_qj`, each term of one point's variables and the length: three Hessians of 8
    /// variables, one slope each per pair, where the rows' Hessian takes three slopes per
    /// pair of 22.
    fn defect_hessian(&self, interval: usize, z: &[f64], weights: &[f64]) -> Vec<Vec<f64>> {
        let vars = self.vars(&Element::Defect { interval });
        let n = vars.len();
        let length = 3 * NP;
        let mut hess = vec![vec![0.0; n]; n];
        for q in 0..3 {
            let c: [f64; NS] = std::array::from_fn(|j| {
                let (simpson, interpolation) =
                    (weights[j] / POINT_SCALE[j], weights[NS + j] / POINT_SCALE[j]);
                match q {
                    0 => simpson / 6.0 + interpolation / 8.0,
                    1 => 4.0 * simpson / 6.0,
                    _ => simpson / 6.0 - interpolation / 8.0,
                }
            });
            // The point's variables and then the length, as positions in `vars`.
            let local: Vec<usize> = (q * NP..(q + 1) * NP).chain([length]).collect();
            let at: Vec<f64> = local.iter().map(|&a| z[vars[a]]).collect();
            let point = hyper_dual_hessian(&at, |v| {
                -self.weighted_slope(interval, q, &v[..NP], v[NP], &c).eps1eps2
            });
            for (a, row) in point.iter().enumerate() {
                for (b, value) in row.iter().enumerate() {
                    hess[local[a]][local[b]] += value;
                }
            }
        }
        hess
    }

    /// The Hessian of `sum_r w_r row_r` of an element at `z` (`vars x vars`, symmetric):
    /// a defect's by [`Nlp::defect_hessian`], zero for rows linear in their variables, the
    /// others' by one hyper-dual evaluation of the rows per pair of variables.
    pub fn hessian(&self, element: &Element, z: &[f64], weights: &[f64]) -> Vec<Vec<f64>> {
        if let Element::Defect { interval } = *element {
            return self.defect_hessian(interval, z, weights);
        }
        let vars = self.vars(element);
        let n = vars.len();
        if !Self::curved(element) {
            return vec![vec![0.0; n]; n];
        }
        let at: Vec<f64> = vars.iter().map(|&i| z[i]).collect();
        hyper_dual_hessian(&at, |v| self.weighted_rows(element, v, weights).eps1eps2)
    }
}

/// The Hessian of the scalar `f` at `at` (symmetric), by one hyper-dual evaluation per pair
/// of variables: `f` returns the `eps1 eps2` part of its value at the hyper-dual point.
fn hyper_dual_hessian(at: &[f64], f: impl Fn(&[HyperDual64]) -> f64) -> Vec<Vec<f64>> {
    let n = at.len();
    let base: Vec<HyperDual64> = at.iter().map(|&x| HyperDual64::from(x)).collect();
    let mut hess = vec![vec![0.0; n]; n];
    for a in 0..n {
        for b in a..n {
            let mut v = base.clone();
            if a == b {
                v[a] = HyperDual64::new(at[a], 1.0, 1.0, 0.0);
            } else {
                v[a] = HyperDual64::new(at[a], 1.0, 0.0, 0.0);
                v[b] = HyperDual64::new(at[b], 0.0, 1.0, 0.0);
            }
            let value = f(&v);
            hess[a][b] = value;
            hess[b][a] = value;
        }
    }
    hess
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::{ClimbProblem, InitialState};
    use ilc_dynamics::ModelParameters;
    use ilc_envelope::EnvelopeSettings;

    fn problem() -> ClimbProblem {
        ClimbProblem {
            model: VerticalModel::new(
                ilc_bada::bundled::open_a320().expect("bundled"),
                ModelParameters::nominal(),
            ),
            initial: InitialState {
                along_track_m: 0.0,
                tas_m_s: 130.0,
                gamma_rad: 0.05,
                alt_m: 1000.0,
                mass_kg: 65_000.0,
            },
            final_alt_m: 10_000.0,
            cruise_mach: 0.78,
            cost_index_kg_s: 0.5,
            envelope: EnvelopeSettings::default(),
            waypoints: vec![],
        }
    }

    /// A plausible point of the program: a climb at 150-200 m/s.
    fn point(nlp: &Nlp<'_>) -> Vec<f64> {
        let mut z = vec![0.0; nlp.n_vars];
        for p in 0..nlp.mesh.points() {
            let f = p as f64 / nlp.mesh.points() as f64;
            let y = [
                150.0 + 50.0 * f,
                0.05 - 0.03 * f,
                1000.0 + 9000.0 * f,
                65_000.0 - 1000.0 * f,
                600.0 * f,
                1.1e5 - 4e4 * f,
                0.5 + 0.1 * f,
            ];
            for j in 0..NP {
                z[p * NP + j] = y[j] / POINT_SCALE[j] * (1.0 + 0.01 * ((p * 7 + j) as f64).sin());
            }
        }
        z[nlp.length_var()] = 150_000.0 / LENGTH_SCALE;
        z
    }

    /// The problem in a wind and a temperature that change along the track, with altitude
    /// and (the wind) in time, strongly enough that a missing derivative shows, with a
    /// waypoint's CAS limit.
    fn weather_problem() -> ClimbProblem {
        use ilc_atmosphere::temperature::AlongTrackTemperature;
        use ilc_atmosphere::wind::{AlongTrackWind, WindModel};
        let (xs, hs, ts) = (vec![0.0, 80_000.0, 200_000.0], vec![0.0, 12_000.0], vec![0.0, 1800.0]);
        // Layout (t * 3 + x) * 2 + h.
        let node = |f: &dyn Fn(f64, f64, f64) -> f64| -> Vec<f64> {
            let mut values = Vec::new();
            for &t in &ts {
                for &x in &xs {
                    for &h in &hs {
                        values.push(f(x, h, t));
                    }
                }
            }
            values
        };
        let north = node(&|x, h, t| 5.0 + 2e-3 * h - 4e-5 * x + 0.01 * t);
        let east = node(&|x, h, t| -8.0 + 3e-3 * h + 2e-5 * x - 0.02 * t);
        let wind =
            AlongTrackWind::new(xs.clone(), hs.clone(), ts.clone(), north, east).expect("valid");
        let deviation = node(&|x, h, _| -6.0 + 4e-4 * h - 1e-5 * x);
        let temperature =
            AlongTrackTemperature::new(xs, hs, vec![0.0], deviation[..6].to_vec()).expect("valid");
        let mut problem = problem();
        problem.model.params = ModelParameters {
            wind: WindModel::AlongTrack(wind),
            temperature: Some(temperature),
            course: ilc_dynamics::Course::Fixed(0.7),
            ..ModelParameters::nominal()
        };
        problem.waypoints = vec![crate::problem::Waypoint {
            name: "W".into(),
            along_track_m: 60_000.0,
            min_alt_m: Some(5000.0),
            max_alt_m: Some(8000.0),
            max_cas_m_s: Some(140.0),
        }];
        problem
    }

    /// The Hessian of an element's weighted rows by hyper-dual numbers in every pair of its
    /// variables, straight through `eval`: what `Nlp::hessian` must equal.
    fn rows_hessian(nlp: &Nlp<'_>, element: &Element, z: &[f64], weights: &[f64]) -> Vec<Vec<f64>> {
        let vars = nlp.vars(element);
        let pair = |a: usize, b: usize| {
            let mut v: Vec<HyperDual64> = vars.iter().map(|&i| HyperDual64::from(z[i])).collect();
            v[a].eps1 = 1.0;
            v[b].eps2 = 1.0;
            nlp.eval(element, &v).iter().zip(weights).map(|(r, w)| r.eps1eps2 * w).sum()
        };
        (0..vars.len()).map(|a| (0..vars.len()).map(|b| pair(a, b)).collect()).collect()
    }

    /// `nlp.hessian` against [`rows_hessian`], entry by entry, to `tolerance` relative.
    fn assert_hessian_is_the_rows(
        nlp: &Nlp<'_>,
        element: &Element,
        weights: &[f64],
        tolerance: f64,
    ) {
        let z = point(nlp);
        let (got, rows) =
            (nlp.hessian(element, &z, weights), rows_hessian(nlp, element, &z, weights));
        for (a, (got, rows)) in got.iter().zip(&rows).enumerate() {
            for (b, (got, dense)) in got.iter().zip(rows).enumerate() {
                assert!(
                    (got - dense).abs() <= tolerance * (1.0 + dense.abs()),
                    "{element:?} H[{a}][{b}]: {got} against {dense}"
                );
            }
        }
    }

    #[test]
    fn a_defects_hessian_is_the_hessian_of_its_rows() {
        // defect_hessian assembles the weighted rows' Hessian from the three points'
        // weighted slopes; the rows themselves, differentiated in every pair of the 22
        // variables, are an independent path through `eval`.
        for (problem, stops) in [(problem(), vec![]), (weather_problem(), vec![60_000.0])] {
            let nlp = Nlp::new(&problem, Mesh::new(0.0, &stops, 150_000.0, 6));
            let weights: Vec<f64> = (0..2 * NS).map(|r| 0.7 - 0.25 * r as f64).collect();
            for interval in 0..nlp.mesh.intervals() {
                assert_hessian_is_the_rows(&nlp, &Element::Defect { interval }, &weights, 1e-10);
            }
        }
    }

    #[test]
    fn a_path_elements_hessian_leaves_out_only_the_limits_without_weight() {
        // Half the limits without weight, as where they do not bind: the Hessian of the
        // weighted limits is the rows' own hyper-dual Hessian of all of them.
        let problem = weather_problem();
        let nlp = Nlp::new(&problem, Mesh::new(0.0, &[60_000.0], 150_000.0, 6));
        for point in [0, 5, 9] {
            let element = Element::Path { point };
            let weights: Vec<f64> = (0..nlp.rows(&element))
                .map(|r| if r % 2 == 0 { 0.0 } else { 1.0 + r as f64 })
                .collect();
            assert_hessian_is_the_rows(&nlp, &element, &weights, 1e-12);
        }
    }

    #[test]
    fn jacobians_and_hessians_match_central_differences() {
        for (problem, stops) in [(problem(), vec![]), (weather_problem(), vec![60_000.0])] {
            check_derivatives(&problem, &stops);
        }
    }

    fn check_derivatives(problem: &ClimbProblem, stops: &[f64]) {
        let mesh = Mesh::new(0.0, stops, 150_000.0, 6);
        let nlp = Nlp::new(problem, mesh);
        let z = point(&nlp);
        let mut elements = vec![
            Element::Defect { interval: 1 },
            Element::Defect { interval: 4 },
            Element::Path { point: 5 },
            Element::Final,
            // Linear rows: their Hessian is skipped, so the differences must find it zero.
            Element::Initial,
            Element::FinalLength,
            Element::InputRate { point: 3 },
        ];
        elements.extend((0..problem.waypoints.len()).map(|index| Element::Waypoint { index }));
        for element in elements {
            let vars = nlp.vars(&element);
            let rows = nlp.rows(&element);
            let weights: Vec<f64> = (0..rows).map(|r| 1.0 + 0.3 * r as f64).collect();
            let (_, jac) = nlp.jacobian(&element, &z);
            let hess = nlp.hessian(&element, &z, &weights);
            // Central differences of the exact Jacobian: truncation ~h^2, h = 1e-5 of a unit
            // variable.
            let h = 1e-5;
            for (b, &vb) in vars.iter().enumerate() {
                let (mut plus, mut minus) = (z.clone(), z.clone());
                plus[vb] += h;
                minus[vb] -= h;
                let (values_plus, jac_plus) = nlp.jacobian(&element, &plus);
                let (values_minus, jac_minus) = nlp.jacobian(&element, &minus);
                for r in 0..rows {
                    let fd = (values_plus[r] - values_minus[r]) / (2.0 * h);
                    assert!(
                        (jac[r][b] - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                        "{element:?} d{r}/d{b}: {} vs {fd}",
                        jac[r][b]
                    );
                }
                for a in 0..vars.len() {
                    let fd: f64 = (0..rows)
                        .map(|r| weights[r] * (jac_plus[r][a] - jac_minus[r][a]) / (2.0 * h))
                        .sum();
                    assert!(
                        (hess[a][b] - fd).abs() <= 1e-5 * (1.0 + fd.abs()),
                        "{element:?} H[{a}][{b}]: {} vs {fd}",
                        hess[a][b]
                    );
                }
            }
        }
    }
}
