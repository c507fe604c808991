//! The per-tick quadratic program and its two exact solvers.
//!
//! Every IK tick reduces to a strictly convex, box-constrained dense QP
//!
//! ```text
//!     minimise  ½ xᵀ H x + gᵀ x    subject to   lower ≤ x ≤ upper
//! ```
//!
//! with `H` symmetric positive definite (the Levenberg-Marquardt damping guarantees it). Two solvers
//! of this same problem are provided:
//! - [`ActiveSetSolver`]: a primal active-set method on the dense problem with an in-place Cholesky
//!   factorisation of the free block; exact (up to round-off) after finitely many steps; a few µs.
//! - [`ClarabelSolver`]: the Clarabel interior-point solver with the box written as the nonnegative cone
//!   `[I; -I] x + s = [upper; -lower]`, `s ≥ 0`. The solver object is built once per problem size and
//!   reused across ticks through Clarabel's data-update API (`update_P`, `update_q`, `update_b`): the
//!   sparsity pattern (dense upper triangle of `H`, fixed `A`) never changes.

use crate::error::IkError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// A dense box-constrained QP `min ½ xᵀHx + gᵀx, lower ≤ x ≤ upper`. `h` is row-major `n × n`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BoxQp {
    /// Number of variables.
    pub n: usize,
    /// Hessian, row-major `n × n`, symmetric positive definite.
    pub h: Vec<f64>,
    /// Linear term, length `n`.
    pub g: Vec<f64>,
    /// Lower bounds, length `n` (finite).
    pub lower: Vec<f64>,
    /// Upper bounds, length `n` (finite, `≥ lower`).
    pub upper: Vec<f64>,
}

impl BoxQp {
    /// A zero problem of size `n` (H = 0, g = 0, bounds 0); fill its fields before solving.
    pub fn zeros(n: usize) -> Self {
        Self {
            n,
            h: vec![0.0; n * n],
            g: vec![0.0; n],
            lower: vec![0.0; n],
            upper: vec![0.0; n],
        }
    }

    /// The objective `½ xᵀHx + gᵀx` at `x`.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let n = self.n;
        let mut value = 0.0;
        for i in 0..n {
            let row = &self.h[i * n..(i + 1) * n];
            let hx: f64 = row.iter().zip(x).map(|(a, b)| a * b).sum();
            value += x[i] * (0.5 * hx + self.g[i]);
        }
        value
    }

    /// Checks sizes, finiteness and that every box is non-empty.
    pub fn validate(&self) -> Result<(), IkError> {
        let n = self.n;
        for (what, len, expected) in [
            ("QP Hessian", self.h.len(), n * n),
            ("QP linear term", self.g.len(), n),
            ("QP lower bounds", self.lower.len(), n),
            ("QP upper bounds", self.upper.len(), n),
        ] {
            if len != expected {
                return Err(IkError::DimensionMismatch {
                    what,
                    expected,
                    got: len,
                });
            }
        }
        if let Some(&v) = self.h.iter().chain(&self.g).find(|v| !v.is_finite()) {
            return Err(IkError::BadNumber {
                what: "QP data",
                extra: "",
                value: v,
            });
        }
        for i in 0..n {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            if !(lo.is_finite() && hi.is_finite()) || lo > hi {
                return Err(IkError::InfeasibleBox {
                    index: i,
                    lower: lo,
                    upper: hi,
                });
            }
        }
        Ok(())
    }

    /// Largest violation of the first-order optimality (KKT) conditions at `x`: box violation, and
    /// for each variable the part of the gradient that points into the feasible box.
    pub fn kkt_residual(&self, x: &[f64]) -> f64 {
        let n = self.n;
        let mut worst: f64 = 0.0;
        for i in 0..n {
            let row = &self.h[i * n..(i + 1) * n];
            let grad: f64 = row.iter().zip(x).map(|(a, b)| a * b).sum::<f64>() + self.g[i];
            let projected = (x[i] - grad).clamp(self.lower[i], self.upper[i]) - x[i];
            let infeasible = (self.lower[i] - x[i]).max(x[i] - self.upper[i]).max(0.0);
            worst = worst.max(projected.abs()).max(infeasible);
        }
        worst
    }
}

/// Which exact solver runs the per-tick QP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum QpBackend {
    /// The hand-written primal active-set solver ([`ActiveSetSolver`]); the default (fast).
    #[default]
    ActiveSet,
    /// Clarabel's interior-point solver ([`ClarabelSolver`]), reused across ticks.
    Clarabel,
}

/// What a QP solve reports besides the solution.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QpInfo {
    /// Iterations taken (active-set changes, or interior-point iterations).
    pub iterations: usize,
    /// Number of variables at a bound in the solution (within 1e-12).
    pub active_bounds: usize,
}

/// Bound state of one variable in the active-set method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Bound {
    Free,
    Lower,
    Upper,
}

/// Primal active-set solver for [`BoxQp`] with reusable workspace (no allocation once sized).
#[derive(Debug, Clone, Default)]
pub struct ActiveSetSolver {
    state: Vec<Bound>,
    free: Vec<usize>,
    factor: Vec<f64>,
    rhs: Vec<f64>,
    grad: Vec<f64>,
    step: Vec<f64>,
    /// Block of each variable (connected components of `H`'s nonzero pattern).
    block: Vec<usize>,
    /// Variables of the block being solved, and a search stack.
    members: Vec<usize>,
    stack: Vec<usize>,
    /// The sub-problem of one block and its solution.
    sub: BoxQp,
    sub_x: Vec<f64>,
}

impl ActiveSetSolver {
    /// A solver with empty workspace; it sizes itself on the first solve.
    pub fn new() -> Self {
        Self::default()
    }

    /// Solves `qp` into `x` (length `qp.n`). Exact up to round-off for strictly convex problems.
    ///
    /// A box QP whose Hessian is block diagonal (after a permutation) separates into one QP per
    /// block: the blocks (connected components of `H`'s nonzero pattern, e.g. the two arms of a
    /// two-hand IK) are solved one by one, each with its own small factorisations. The reported
    /// iterations and active bounds are summed over the blocks.
    pub fn solve(&mut self, qp: &BoxQp, x: &mut [f64]) -> Result<QpInfo, IkError> {
        let n = qp.n;
        if x.len() != n {
            return Err(IkError::DimensionMismatch {
                what: "QP solution buffer",
                expected: n,
                got: x.len(),
            });
        }
        // Label the blocks by depth-first search over the nonzero off-diagonal entries.
        self.block.clear();
        self.block.resize(n, usize::MAX);
        let mut blocks = 0;
        for start in 0..n {
            if self.block[start] != usize::MAX {
                continue;
            }
            self.block[start] = blocks;
            self.stack.clear();
            self.stack.push(start);
            while let Some(i) = self.stack.pop() {
                for j in 0..n {
                    if self.block[j] == usize::MAX
                        && (qp.h[i * n + j] != 0.0 || qp.h[j * n + i] != 0.0)
                    {
                        self.block[j] = blocks;
                        self.stack.push(j);
                    }
                }
            }
            blocks += 1;
        }
        if blocks <= 1 {
            return self.solve_dense(qp, x);
        }
        // Solve block by block (the workspace buffers are moved out while a block is solved).
        let (mut sub, mut sub_x) = (
            std::mem::take(&mut self.sub),
            std::mem::take(&mut self.sub_x),
        );
        let mut members = std::mem::take(&mut self.members);
        let mut info = QpInfo::default();
        let mut result = Ok(());
        for b in 0..blocks {
            members.clear();
            members.extend((0..n).filter(|&i| self.block[i] == b));
            let m = members.len();
            sub.n = m;
            sub.h.clear();
            for &i in &members {
                sub.h.extend(members.iter().map(|&j| qp.h[i * n + j]));
            }
            sub.g.clear();
            sub.g.extend(members.iter().map(|&i| qp.g[i]));
            sub.lower.clear();
            sub.lower.extend(members.iter().map(|&i| qp.lower[i]));
            sub.upper.clear();
            sub.upper.extend(members.iter().map(|&i| qp.upper[i]));
            sub_x.clear();
            sub_x.resize(m, 0.0);
            match self.solve_dense(&sub, &mut sub_x) {
                Ok(part) => {
                    info.iterations += part.iterations;
                    info.active_bounds += part.active_bounds;
                    for (&i, &v) in members.iter().zip(&sub_x) {
                        x[i] = v;
                    }
                }
                Err(e) => {
                    // Report the offending variable by its index in the whole problem.
                    result = Err(match e {
                        IkError::NotPositiveDefinite { index, pivot } => {
                            IkError::NotPositiveDefinite {
                                index: members[index],
                                pivot,
                            }
                        }
                        other => other,
                    });
                    break;
                }
            }
        }
        (self.sub, self.sub_x, self.members) = (sub, sub_x, members);
        result.map(|()| info)
    }

    /// The active-set method on the whole (dense) problem.
    fn solve_dense(&mut self, qp: &BoxQp, x: &mut [f64]) -> Result<QpInfo, IkError> {
        let n = qp.n;
        self.resize(n);

        // Initial guess: the unconstrained minimiser, clamped; clamped variables start on their bound.
        self.state.iter_mut().for_each(|s| *s = Bound::Free);
        self.free.clear();
        self.free.extend(0..n);
        for i in 0..n {
            self.rhs[i] = -qp.g[i];
        }
        self.factor_free(qp)?;
        self.solve_free();
        for i in 0..n {
            let v = self.rhs[i];
            if v <= qp.lower[i] {
                x[i] = qp.lower[i];
                self.state[i] = Bound::Lower;
            } else if v >= qp.upper[i] {
                x[i] = qp.upper[i];
                self.state[i] = Bound::Upper;
            } else {
                x[i] = v;
            }
        }

        // Primal active-set iterations from this feasible point (Nocedal & Wright, algorithm 16.3).
        let max_iterations = 10 * n + 20;
        for iteration in 1..=max_iterations {
            // Newton step on the free variables with the fixed ones held at their bounds.
            self.free.clear();
            self.free
                .extend((0..n).filter(|&i| self.state[i] == Bound::Free));
            self.gradient(qp, x);
            let mut step_norm: f64 = 0.0;
            if !self.free.is_empty() {
                for (k, &i) in self.free.iter().enumerate() {
                    self.rhs[k] = -self.grad[i];
                }
                self.factor_free(qp)?;
                self.solve_free();
                for k in 0..self.free.len() {
                    step_norm = step_norm.max(self.rhs[k].abs());
                }
            }
            let scale = 1.0 + x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            if step_norm > 1e-14 * scale {
                // Longest feasible fraction of the step, and the bound that blocks it.
                let mut alpha = 1.0;
                let mut blocking = None;
                for (k, &i) in self.free.iter().enumerate() {
                    let p = self.rhs[k];
                    let room = if p < 0.0 {
                        (qp.lower[i] - x[i]) / p
                    } else if p > 0.0 {
                        (qp.upper[i] - x[i]) / p
                    } else {
                        f64::INFINITY
                    };
                    if room < alpha {
                        alpha = room.max(0.0);
                        blocking = Some((i, if p < 0.0 { Bound::Lower } else { Bound::Upper }));
                    }
                }
                for (k, &i) in self.free.iter().enumerate() {
                    x[i] = (x[i] + alpha * self.rhs[k]).clamp(qp.lower[i], qp.upper[i]);
                }
                if let Some((i, side)) = blocking {
                    x[i] = if side == Bound::Lower {
                        qp.lower[i]
                    } else {
                        qp.upper[i]
                    };
                    self.state[i] = side;
                    continue;
                }
                self.gradient(qp, x);
            }

            // Optimal on this working set: release the bound whose multiplier has the wrong sign most.
            let mut release = None;
            let mut worst = 0.0;
            for i in 0..n {
                let wrong = match self.state[i] {
                    Bound::Lower => -self.grad[i],
                    Bound::Upper => self.grad[i],
                    Bound::Free => 0.0,
                };
                if wrong > worst && qp.lower[i] < qp.upper[i] {
                    worst = wrong;
                    release = Some(i);
                }
            }
            let tolerance = 1e-12 * (1.0 + self.grad.iter().fold(0.0_f64, |m, v| m.max(v.abs())));
            match release {
                Some(i) if worst > tolerance => self.state[i] = Bound::Free,
                _ => {
                    let active_bounds = self.state.iter().filter(|s| **s != Bound::Free).count();
                    return Ok(QpInfo {
                        iterations: iteration,
                        active_bounds,
                    });
                }
            }
        }
        Err(IkError::SolverFailed {
            solver: "active set",
            reason: format!("no optimal working set after {max_iterations} iterations"),
        })
    }

    /// Sizes the workspace for `n` variables.
    fn resize(&mut self, n: usize) {
        // (Vec::resize: no allocation once the largest size has been seen.)
        if self.state.len() != n {
            self.state.resize(n, Bound::Free);
            self.free.reserve(n);
            self.factor.resize(n * n, 0.0);
            self.rhs.resize(n, 0.0);
            self.grad.resize(n, 0.0);
            self.step.resize(n, 0.0);
        }
    }

    /// `grad = H x + g`.
    fn gradient(&mut self, qp: &BoxQp, x: &[f64]) {
        let n = qp.n;
        for i in 0..n {
            let row = &qp.h[i * n..(i + 1) * n];
            self.grad[i] = row.iter().zip(x).map(|(a, b)| a * b).sum::<f64>() + qp.g[i];
        }
    }

    /// Cholesky factor `L Lᵀ` of `H` restricted to the free variables, into `factor` (lower, row-major, m × m).
    fn factor_free(&mut self, qp: &BoxQp) -> Result<(), IkError> {
        let n = qp.n;
        let m = self.free.len();
        for (a, &i) in self.free.iter().enumerate() {
            for (b, &j) in self.free.iter().enumerate().take(a + 1) {
                self.factor[a * m + b] = qp.h[i * n + j];
            }
        }
        for j in 0..m {
            // Diagonal pivot.
            let mut d = self.factor[j * m + j];
            for k in 0..j {
                d -= self.factor[j * m + k] * self.factor[j * m + k];
            }
            if d.is_nan() || d <= 0.0 || !d.is_finite() {
                return Err(IkError::NotPositiveDefinite {
                    index: self.free[j],
                    pivot: d,
                });
            }
            let d = d.sqrt();
            self.factor[j * m + j] = d;
            // Column below the pivot.
            for i in j + 1..m {
                let mut s = self.factor[i * m + j];
                for k in 0..j {
                    s -= self.factor[i * m + k] * self.factor[j * m + k];
                }
                self.factor[i * m + j] = s / d;
            }
        }
        Ok(())
    }

    /// Solves `L Lᵀ y = rhs` in place (first `free.len()` entries of `rhs`).
    fn solve_free(&mut self) {
        let m = self.free.len();
        // Forward substitution L z = rhs.
        for i in 0..m {
            let mut s = self.rhs[i];
            for k in 0..i {
                s -= self.factor[i * m + k] * self.step[k];
            }
            self.step[i] = s / self.factor[i * m + i];
        }
        // Back substitution Lᵀ y = z.
        for i in (0..m).rev() {
            let mut s = self.step[i];
            for k in i + 1..m {
                s -= self.factor[k * m + i] * self.rhs[k];
            }
            self.rhs[i] = s / self.factor[i * m + i];
        }
    }
}

/// Clarabel interior-point solver of [`BoxQp`], built once per size and updated in place afterwards.
pub struct ClarabelSolver {
    solver: Option<(usize, DefaultSolver<f64>)>,
    p_values: Vec<f64>,
    b_values: Vec<f64>,
    settings: DefaultSettings<f64>,
}

impl std::fmt::Debug for ClarabelSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClarabelSolver")
            .field("size", &self.solver.as_ref().map(|s| s.0))
            .finish_non_exhaustive()
    }
}

impl Default for ClarabelSolver {
    fn default() -> Self {
        Self::new()
    }
}

impl Clone for ClarabelSolver {
    /// A clone starts without a set-up solver (Clarabel's solver is not cloneable); it rebuilds on first use.
    fn clone(&self) -> Self {
        Self {
            solver: None,
            p_values: Vec::new(),
            b_values: Vec::new(),
            settings: self.settings.clone(),
        }
    }
}

impl ClarabelSolver {
    /// A solver with Clarabel's default tolerances (1e-8), quiet, and presolve off so that data
    /// updates stay allowed.
    pub fn new() -> Self {
        Self::with_tolerance(1e-8).expect("1e-8 is a valid tolerance")
    }

    /// Like [`ClarabelSolver::new`] with the gap and feasibility tolerances set to `tolerance`
    /// (finite, in `(0, 1)`).
    pub fn with_tolerance(tolerance: f64) -> Result<Self, IkError> {
        if tolerance.is_nan() || tolerance <= 0.0 || tolerance >= 1.0 {
            return Err(IkError::BadNumber {
                what: "Clarabel tolerance",
                extra: " and in (0, 1)",
                value: tolerance,
            });
        }
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(tolerance)
            .tol_gap_rel(tolerance)
            .tol_feas(tolerance)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .build()
            .map_err(|e| IkError::SolverFailed {
                solver: "clarabel",
                reason: format!("settings: {e}"),
            })?;
        Ok(Self {
            solver: None,
            p_values: Vec::new(),
            b_values: Vec::new(),
            settings,
        })
    }

    /// Whether a set-up solver exists (for tests of the reuse path).
    pub fn is_set_up(&self) -> bool {
        self.solver.is_some()
    }

    /// Solves `qp` into `x`. The first call (or a size change) sets up Clarabel; later calls update
    /// `P`, `q` and `b` in place.
    pub fn solve(&mut self, qp: &BoxQp, x: &mut [f64]) -> Result<QpInfo, IkError> {
        let n = qp.n;
        if x.len() != n {
            return Err(IkError::DimensionMismatch {
                what: "QP solution buffer",
                expected: n,
                got: x.len(),
            });
        }
        // Upper triangle of H in column-major (CSC) order, and b = [upper; -lower].
        self.p_values.clear();
        for j in 0..n {
            for i in 0..=j {
                self.p_values
                    .push(0.5 * (qp.h[i * n + j] + qp.h[j * n + i]));
            }
        }
        self.b_values.clear();
        self.b_values.extend_from_slice(&qp.upper);
        self.b_values.extend(qp.lower.iter().map(|v| -v));

        let reuse = matches!(&self.solver, Some((size, _)) if *size == n);
        if reuse {
            let (_, solver) = self.solver.as_mut().expect("checked above");
            let failed = |e: clarabel::solver::DataUpdateError| IkError::SolverFailed {
                solver: "clarabel",
                reason: format!("data update refused: {e}"),
            };
            solver.update_P(&self.p_values).map_err(failed)?;
            solver.update_q(&qp.g).map_err(failed)?;
            solver.update_b(&self.b_values).map_err(failed)?;
        } else {
            let p = upper_triangle_pattern(n, self.p_values.clone());
            let a = stacked_identity(n);
            let cones = [SupportedConeT::NonnegativeConeT(2 * n)];
            let solver =
                DefaultSolver::new(&p, &qp.g, &a, &self.b_values, &cones, self.settings.clone())
                    .map_err(|e| IkError::SolverFailed {
                        solver: "clarabel",
                        reason: format!("set-up failed: {e}"),
                    })?;
            self.solver = Some((n, solver));
        }

        let (_, solver) = self.solver.as_mut().expect("set up above");
        solver.solve();
        let solution = &solver.solution;
        match solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            status => {
                return Err(IkError::SolverFailed {
                    solver: "clarabel",
                    reason: format!("status {status:?}"),
                })
            }
        }
        // Interior-point iterates sit strictly inside the box up to the tolerance: clamp the last 1e-9.
        let mut active_bounds = 0;
        for i in 0..n {
            x[i] = solution.x[i].clamp(qp.lower[i], qp.upper[i]);
            if (x[i] - qp.lower[i]).abs() < 1e-12 || (x[i] - qp.upper[i]).abs() < 1e-12 {
                active_bounds += 1;
            }
        }
        Ok(QpInfo {
            iterations: solution.iterations as usize,
            active_bounds,
        })
    }
}

/// The dense upper-triangular CSC pattern of an `n × n` matrix with the given values (column-major).
fn upper_triangle_pattern(n: usize, values: Vec<f64>) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(values.len());
    colptr.push(0);
    for j in 0..n {
        rowval.extend(0..=j);
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, values)
}

/// `A = [I; -I]` (2n × n) in CSC form.
fn stacked_identity(n: usize) -> CscMatrix<f64> {
    let colptr = (0..=n).map(|j| 2 * j).collect();
    let rowval = (0..n).flat_map(|j| [j, n + j]).collect();
    let nzval = (0..n).flat_map(|_| [1.0, -1.0]).collect();
    CscMatrix::new(2 * n, n, colptr, rowval, nzval)
}

/// Either solver behind one call, chosen by [`QpBackend`].
#[derive(Debug, Clone, Default)]
pub struct QpSolver {
    backend: QpBackend,
    active_set: ActiveSetSolver,
    clarabel: ClarabelSolver,
}

impl QpSolver {
    /// A solver running `backend`. Clarabel runs at a 1e-10 gap/feasibility tolerance: the IK
    /// Hessians are damped by only λ₀ = 1e-5, and at Clarabel's default 1e-8 the step error reaches
    /// the millimetre level in weakly damped directions.
    pub fn new(backend: QpBackend) -> Self {
        Self {
            backend,
            clarabel: ClarabelSolver::with_tolerance(1e-10).expect("1e-10 is a valid tolerance"),
            ..Self::default()
        }
    }

    /// The backend in use.
    pub fn backend(&self) -> QpBackend {
        self.backend
    }

    /// Solves `qp` into `x` with the chosen backend (after validating the problem).
    pub fn solve(&mut self, qp: &BoxQp, x: &mut [f64]) -> Result<QpInfo, IkError> {
        qp.validate()?;
        match self.backend {
            QpBackend::ActiveSet => self.active_set.solve(qp, x),
            QpBackend::Clarabel => self.clarabel.solve(qp, x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random SPD problem (LCG so the unit test needs no rand).
    fn problem(n: usize, seed: u64) -> BoxQp {
        let mut state = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let m: Vec<f64> = (0..n * n).map(|_| next()).collect();
        let mut qp = BoxQp::zeros(n);
        for i in 0..n {
            for j in 0..n {
                qp.h[i * n + j] = (0..n).map(|k| m[i * n + k] * m[j * n + k]).sum::<f64>();
            }
            qp.h[i * n + i] += 0.05;
            qp.g[i] = 3.0 * next();
            qp.lower[i] = -0.2 - 0.3 * next().abs();
            qp.upper[i] = 0.2 + 0.3 * next().abs();
        }
        qp
    }

    #[test]
    fn unconstrained_minimiser_when_bounds_are_wide() {
        let mut qp = BoxQp::zeros(2);
        qp.h = vec![2.0, 0.5, 0.5, 1.0];
        qp.g = vec![-1.0, 0.5];
        qp.lower = vec![-10.0; 2];
        qp.upper = vec![10.0; 2];
        let mut x = vec![0.0; 2];
        ActiveSetSolver::new().solve(&qp, &mut x).unwrap();
        // H x = -g by hand: det 1.75, x = [(-1*... )] solved exactly below.
        let det = 2.0 * 1.0 - 0.25;
        let expected = [
            (1.0 * 1.0 - 0.5 * -0.5) / det,
            (2.0 * -0.5 - 0.5 * 1.0) / det,
        ];
        assert!((x[0] - expected[0]).abs() < 1e-14 && (x[1] - expected[1]).abs() < 1e-14);
    }

    #[test]
    fn active_set_satisfies_kkt_on_random_problems() {
        let mut solver = ActiveSetSolver::new();
        for seed in 0..200 {
            let qp = problem(14, seed);
            let mut x = vec![0.0; 14];
            solver.solve(&qp, &mut x).unwrap();
            assert!(
                qp.kkt_residual(&x) < 1e-9,
                "seed {seed}: {}",
                qp.kkt_residual(&x)
            );
        }
    }

    #[test]
    fn clarabel_and_active_set_agree_and_clarabel_is_reused() {
        let mut fast = ActiveSetSolver::new();
        let mut reference = ClarabelSolver::with_tolerance(1e-11).unwrap();
        for seed in 0..30 {
            let qp = problem(14, seed);
            let (mut a, mut b) = (vec![0.0; 14], vec![0.0; 14]);
            fast.solve(&qp, &mut a).unwrap();
            reference.solve(&qp, &mut b).unwrap();
            assert!(reference.is_set_up());
            let gap = a
                .iter()
                .zip(&b)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max);
            assert!(gap < 1e-6, "seed {seed}: solutions differ by {gap}");
            assert!(qp.objective(&a) <= qp.objective(&b) + 1e-10);
            assert!(qp.kkt_residual(&b) < 1e-6);
        }
    }

    #[test]
    fn rejects_empty_box_and_indefinite_hessian() {
        let mut qp = BoxQp::zeros(1);
        qp.h = vec![1.0];
        qp.lower = vec![1.0];
        qp.upper = vec![0.0];
        let mut x = vec![0.0];
        let err = QpSolver::new(QpBackend::ActiveSet).solve(&qp, &mut x);
        assert!(matches!(err, Err(IkError::InfeasibleBox { index: 0, .. })));
        qp.h = vec![-1.0];
        qp.lower = vec![-1.0];
        let err = QpSolver::new(QpBackend::ActiveSet).solve(&qp, &mut x);
        assert!(matches!(err, Err(IkError::NotPositiveDefinite { .. })));
    }

    /// Two independent problems interleaved into one block-diagonal problem (variables of the
    /// second at the odd indices 1, 3, 5, 7, 9, the rest for the first).
    fn interleaved(a: &BoxQp, b: &BoxQp) -> (BoxQp, Vec<usize>, Vec<usize>) {
        let n = a.n + b.n;
        let ib: Vec<usize> = (0..b.n).map(|k| 2 * k + 1).collect();
        let ia: Vec<usize> = (0..n).filter(|i| !ib.contains(i)).collect();
        let mut qp = BoxQp::zeros(n);
        for (part, idx) in [(a, &ia), (b, &ib)] {
            for (r, &i) in idx.iter().enumerate() {
                for (c, &j) in idx.iter().enumerate() {
                    qp.h[i * n + j] = part.h[r * part.n + c];
                }
                qp.g[i] = part.g[r];
                qp.lower[i] = part.lower[r];
                qp.upper[i] = part.upper[r];
            }
        }
        (qp, ia, ib)
    }

    #[test]
    fn block_diagonal_problems_are_solved_block_by_block_exactly() {
        let mut solver = ActiveSetSolver::new();
        for seed in 0..50 {
            let (a, b) = (problem(9, seed), problem(5, seed + 1000));
            let (qp, ia, ib) = interleaved(&a, &b);
            let (mut xa, mut xb, mut x) = (vec![0.0; 9], vec![0.0; 5], vec![0.0; 14]);
            solver.solve(&a, &mut xa).unwrap();
            solver.solve(&b, &mut xb).unwrap();
            let info = solver.solve(&qp, &mut x).unwrap();
            // The same solution as the two problems alone, and optimal for the whole.
            for (k, &i) in ia.iter().enumerate() {
                assert!((x[i] - xa[k]).abs() < 1e-12, "seed {seed}");
            }
            for (k, &i) in ib.iter().enumerate() {
                assert!((x[i] - xb[k]).abs() < 1e-12, "seed {seed}");
            }
            assert!(qp.kkt_residual(&x) < 1e-9);
            let bound = |v: f64, lo: f64, hi: f64| v <= lo + 1e-12 || v >= hi - 1e-12;
            let active = (0..14)
                .filter(|&i| bound(x[i], qp.lower[i], qp.upper[i]))
                .count();
            assert_eq!(info.active_bounds, active, "seed {seed}");
        }
    }

    #[test]
    fn an_indefinite_block_is_reported_by_its_index_in_the_whole_problem() {
        let (a, mut b) = (problem(9, 1), problem(5, 2));
        // Make the second problem's third variable (index 5 in the whole) indefinite.
        for c in 0..5 {
            b.h[2 * 5 + c] = 0.0;
            b.h[c * 5 + 2] = 0.0;
        }
        b.h[2 * 5 + 2] = -1.0;
        let (qp, _, ib) = interleaved(&a, &b);
        let mut x = vec![0.0; 14];
        let err = ActiveSetSolver::new().solve(&qp, &mut x);
        assert!(
            matches!(err, Err(IkError::NotPositiveDefinite { index, .. }) if index == ib[2]),
            "{err:?}"
        );
    }
}
