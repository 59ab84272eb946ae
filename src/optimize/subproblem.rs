//! The bound-formulation subproblem of one sequential-convex iteration,
//! solved by Clarabel (the only file that talks to it). In relative steps
//! δ_j = Δ_j / x_j and a bound β on the scaled eigenvalues:
//!
//! ```text
//! maximize β
//!   s.t.  (λ_i + ∇λ_iᵀ Δ) / λ_ref ≥ β          i = 1..m
//!         m_k + ∇m_kᵀ Δ = m_k*  (or ≤ m_k*)     each designed link
//!         d_min ≤ B (x + Δ) ≤ d_max             at every node
//!         |δ_j| ≤ move limit
//! ```
//!
//! Maximizing the least of the linearized eigenvalues rather than λ₁ alone
//! keeps the step from driving a crossing or repeated pair apart
//! (Olhoff 1989, bound formulation). Every row is scaled to O(1).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::design::{Design, Evaluation};

/// A solved subproblem.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Δ in design variables.
    pub delta: Vec<f64>,
    /// β: the predicted least eigenvalue after the step, over λ_ref.
    pub bound: f64,
    /// Clarabel's status (`Solved` or `AlmostSolved`).
    pub status: SolverStatus,
}

/// Clarabel's status, re-exported: the typed value the history keeps.
pub use clarabel::solver::SolverStatus as ClarabelStatus;

/// Why a subproblem gave no step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SubproblemError {
    #[error("the subproblem is infeasible (Clarabel: {})", status_name(*.0))]
    Infeasible(SolverStatus),
    #[error("the subproblem solver stopped without a solution (Clarabel: {})", status_name(*.0))]
    Failed(SolverStatus),
    #[error("the subproblem could not be set up: {0}")]
    Setup(String),
}

impl SubproblemError {
    /// Clarabel's status, when it ran.
    pub fn status(&self) -> Option<SolverStatus> {
        match self {
            Self::Infeasible(s) | Self::Failed(s) => Some(*s),
            Self::Setup(_) => None,
        }
    }
}

/// Solves the subproblem at `x` (evaluated as `eval`) with `move_limit`.
pub fn solve(
    design: &Design,
    x: &[f64],
    eval: &Evaluation,
    move_limit: f64,
) -> Result<Step, SubproblemError> {
    let n = design.len;
    let beta = n; // column of β
    let lambda_ref = eval.eigenvalues[0];
    let d_ref = design.settings.diameter_max_m;
    let mut rows = Rows::default();
    // Equality rows first (Clarabel's ZeroCone), then inequalities.
    for (k, (target, equality)) in design.mass_targets.iter().enumerate().filter(|(_, t)| t.1) {
        debug_assert!(*equality);
        let g = &eval.mass_gradients[k];
        rows.push(
            (0..n).map(|j| (j, g[j] * x[j] / target)),
            (target - eval.masses[k]) / target,
        );
    }
    let zero_rows = rows.len();
    for (k, (target, _)) in design.mass_targets.iter().enumerate().filter(|(_, t)| !t.1) {
        let g = &eval.mass_gradients[k];
        rows.push(
            (0..n).map(|j| (j, g[j] * x[j] / target)),
            (target - eval.masses[k]) / target,
        );
    }
    for (lambda, g) in eval.eigenvalues.iter().zip(&eval.eigenvalue_gradients) {
        let coeffs = (0..n)
            .map(|j| (j, -g[j] * x[j] / lambda_ref))
            .chain(std::iter::once((beta, 1.0)));
        rows.push(coeffs, lambda / lambda_ref);
    }
    let (lo, hi) = (design.settings.diameter_min_m, design.settings.diameter_max_m);
    for b in &design.blocks {
        let d = b.diameters(x);
        for (node, &dn) in d.iter().enumerate() {
            let coeff = |sign: f64| {
                (0..b.basis.ncols())
                    .map(move |c| (b.offset + c, sign * b.basis[(node, c)] * x[b.offset + c] / d_ref))
                    .filter(|&(_, v)| v != 0.0)
            };
            rows.push(coeff(1.0), (hi - dn) / d_ref);
            rows.push(coeff(-1.0), (dn - lo) / d_ref);
        }
    }
    for j in 0..n {
        rows.push(std::iter::once((j, 1.0)), move_limit);
        rows.push(std::iter::once((j, -1.0)), move_limit);
    }
    let m = rows.len();
    let a = CscMatrix::new_from_triplets(m, n + 1, rows.i, rows.j, rows.v);
    let p = CscMatrix::zeros((n + 1, n + 1));
    let mut q = vec![0.0; n + 1];
    q[beta] = -1.0;
    let mut cones = Vec::new();
    if zero_rows > 0 {
        cones.push(SupportedConeT::ZeroConeT(zero_rows));
    }
    cones.push(SupportedConeT::NonnegativeConeT(m - zero_rows));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| SubproblemError::Setup(format!("{e:?}")))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &rows.b, &cones, settings)
        .map_err(|e| SubproblemError::Setup(e.to_string()))?;
    solver.solve();
    let sol = &solver.solution;
    let status = sol.status;
    match status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(Step {
            delta: (0..n).map(|j| sol.x[j] * x[j]).collect(),
            bound: sol.x[beta],
            status,
        }),
        SolverStatus::PrimalInfeasible
        | SolverStatus::AlmostPrimalInfeasible
        | SolverStatus::DualInfeasible
        | SolverStatus::AlmostDualInfeasible => Err(SubproblemError::Infeasible(status)),
        SolverStatus::Unsolved
        | SolverStatus::MaxIterations
        | SolverStatus::MaxTime
        | SolverStatus::NumericalError
        | SolverStatus::InsufficientProgress
        | SolverStatus::CallbackTerminated => Err(SubproblemError::Failed(status)),
    }
}

/// Clarabel's status in words.
pub fn status_name(s: SolverStatus) -> &'static str {
    match s {
        SolverStatus::Unsolved => "unsolved",
        SolverStatus::Solved => "solved",
        SolverStatus::PrimalInfeasible => "primal infeasible",
        SolverStatus::DualInfeasible => "dual infeasible",
        SolverStatus::AlmostSolved => "almost solved",
        SolverStatus::AlmostPrimalInfeasible => "almost primal infeasible",
        SolverStatus::AlmostDualInfeasible => "almost dual infeasible",
        SolverStatus::MaxIterations => "max iterations",
        SolverStatus::MaxTime => "max time",
        SolverStatus::NumericalError => "numerical error",
        SolverStatus::InsufficientProgress => "insufficient progress",
        SolverStatus::CallbackTerminated => "callback terminated",
    }
}

/// Constraint rows as triplets with their right-hand sides.
#[derive(Default)]
struct Rows {
    i: Vec<usize>,
    j: Vec<usize>,
    v: Vec<f64>,
    b: Vec<f64>,
}

impl Rows {
    fn push(&mut self, coeffs: impl Iterator<Item = (usize, f64)>, rhs: f64) {
        let r = self.b.len();
        for (j, v) in coeffs {
            self.i.push(r);
            self.j.push(j);
            self.v.push(v);
        }
        self.b.push(rhs);
    }

    fn len(&self) -> usize {
        self.b.len()
    }
}
