//! The linearized subproblem of one sequential-convex iteration, solved by
//! Clarabel (the only file that talks to it). In relative steps
//! δ_j = Δ_j / x_j, with a slack s ≥ 0 per soft requirement (s_f on the
//! frequency target, s_w on the deflection limit) at a penalty P:
//!
//! ```text
//! max-fundamental:  maximize β − P s_w
//!   s.t.  (λ_i + ∇λ_iᵀ Δ) / λ_ref ≥ β          i = 1..m (every pose)
//!         m_k + ∇m_kᵀ Δ = m_k*  (or ≤ m_k*)     each designed link
//! min-mass:         minimize Σ_k ∇m_kᵀ Δ / M_ref + P (s_f + s_w)
//!   s.t.  (λ_i + ∇λ_iᵀ Δ) / λ* ≥ 1 − s_f        i = 1..m (every pose)
//! both:   |w + ∇wᵀ Δ| / w_max ≤ 1 + s_w         with a static deflection limit
//!         d_min ≤ B (x + Δ) ≤ d_max             at every node
//!         |δ_j| ≤ move limit
//! ```
//!
//! Bounding the least of the linearized eigenvalues rather than λ₁ alone
//! keeps the step from driving a crossing or repeated pair apart
//! (Olhoff 1989, bound formulation). The slack keeps the subproblem
//! feasible from a design that violates a soft row (a start below the
//! frequency target, or sagging too much); P is an exact penalty, larger
//! than any multiplier of these scaled rows. One slack per requirement
//! (an ℓ1 penalty) rather than one for all (ℓ∞): with a shared slack, a
//! requirement the design cannot meet (or not influence) let the other be
//! missed by as much for free: a min-mass run whose sag limit was out of
//! reach gave up a frequency target that its start met. Every row is
//! scaled to O(1).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::design::{Design, Evaluation};
use super::settings::Objective;

/// A solved subproblem.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Δ in design variables.
    pub delta: Vec<f64>,
    /// max-fundamental: β, the predicted least eigenvalue after the step
    /// over λ_ref; min-mass: the predicted mass change over M_ref.
    pub bound: f64,
    /// The slacks of the soft rows, summed (0 when the linearized rows
    /// all hold).
    pub slack: f64,
    /// Clarabel's status (`Solved` or `AlmostSolved`).
    pub status: SolverStatus,
}

/// The exact penalty on the slack of the soft rows (frequency target,
/// deflection limit), and in the solver's merit function on their
/// violation. Their multipliers are O(1) in these scalings: for a solid
/// section λ ∝ d² and m ∝ d², so a relative unit of frequency costs about
/// a relative unit of mass.
pub const PENALTY: f64 = 10.0;
/// The penalty once no step lowers the merit while a soft requirement is
/// still missed: the target is then out of reach, and the merit's minimum
/// at [`PENALTY`] trades violation for objective (1.4e-3 of the best
/// frequency left unused on a generated arm). At this penalty the returned
/// design misses the requirement by as little as the bounds allow, to
/// second order in 1/penalty.
pub const PENALTY_UNREACHABLE: f64 = 1e4;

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

/// Solves the subproblem at `x` (evaluated as `eval`) with `move_limit`,
/// the soft rows' slack weighted by `penalty` ([`PENALTY`] unless the
/// requirement is out of reach).
pub fn solve(
    design: &Design,
    x: &[f64],
    eval: &Evaluation,
    move_limit: f64,
    penalty: f64,
) -> Result<Step, SubproblemError> {
    let n = design.len;
    let min_mass = match design.settings.objective {
        Objective::MinMass { fundamental_min_hz } => Some(fundamental_min_hz),
        Objective::MaxFundamental => None,
    };
    // Columns: Δ/x, then β (max-fundamental), then a slack per soft
    // requirement: the frequency target's (min-mass), the deflection limit's.
    let beta = n;
    let mut columns = if min_mass.is_some() { n } else { n + 1 };
    let mut slack_column = |wanted: bool| {
        wanted.then(|| {
            columns += 1;
            columns - 1
        })
    };
    let frequency_slack = slack_column(min_mass.is_some());
    let deflection_slack = slack_column(design.settings.static_limit.is_some());
    let slacks: Vec<usize> = frequency_slack.iter().chain(&deflection_slack).copied().collect();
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
    let lambda_ref = match min_mass {
        Some(hz) => (std::f64::consts::TAU * hz).powi(2),
        None => eval.eigenvalues[0],
    };
    for (lambda, g) in eval.eigenvalues.iter().zip(&eval.eigenvalue_gradients) {
        let coeffs = (0..n).map(|j| (j, -g[j] * x[j] / lambda_ref));
        match frequency_slack {
            // −∇λᵀΔ/λ* − s_f ≤ λ/λ* − 1
            Some(s) => rows.push(coeffs.chain([(s, -1.0)]), lambda / lambda_ref - 1.0),
            // −∇λᵀΔ/λ_ref + β ≤ λ/λ_ref
            None => rows.push(coeffs.chain([(beta, 1.0)]), lambda / lambda_ref),
        }
    }
    if let (Some(limit), Some((w, g)), Some(s)) = (
        design.settings.static_limit,
        &eval.static_deflection,
        deflection_slack,
    ) {
        let w_max = limit.tip_deflection_max_m;
        for sign in [1.0, -1.0] {
            let coeffs = (0..n).map(|j| (j, sign * g[j] * x[j] / w_max));
            rows.push(coeffs.chain([(s, -1.0)]), 1.0 - sign * w / w_max);
        }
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
    for &s in &slacks {
        rows.push(std::iter::once((s, -1.0)), 0.0);
    }
    let m = rows.len();
    let a = CscMatrix::new_from_triplets(m, columns, rows.i, rows.j, rows.v);
    let p = CscMatrix::zeros((columns, columns));
    let mut q = vec![0.0; columns];
    for &s in &slacks {
        q[s] = penalty;
    }
    let mass_ref = eval.total_mass_kg();
    match min_mass {
        Some(_) => {
            for g in &eval.mass_gradients {
                for j in 0..n {
                    q[j] += g[j] * x[j] / mass_ref;
                }
            }
        }
        None => q[beta] = -1.0,
    }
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
            bound: match min_mass {
                Some(_) => (0..n).map(|j| (q[j]) * sol.x[j]).sum(),
                None => sol.x[beta],
            },
            slack: slacks.iter().map(|&s| sol.x[s].max(0.0)).sum(),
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
