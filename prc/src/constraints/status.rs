//! What a constrained move reports: the FMU's `qp_status`, the QP in use and Clarabel's
//! termination status.

use clarabel::solver::SolverStatus;

/// Outcome of a move computation (the FMU's `qp_status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum QpStatus {
    /// 0: the unconstrained optimum satisfies every limit and is used.
    #[default]
    Unconstrained,
    /// 1: the QP was solved.
    Solved,
    /// 2: the QP failed or is infeasible; the unconstrained first move saturated to the
    /// first-move box is used. The caller should log a warning.
    Fallback,
    /// 3: the QP was solved with an output limit relaxed: no move meets every output
    /// limit over the window, the move minimizes the largest violation first
    /// ([`super::SLACK_WEIGHT`]).
    Softened,
}

impl QpStatus {
    /// Integer code of `qp_status` (docs/interface.md §5).
    pub fn code(self) -> i32 {
        match self {
            QpStatus::Unconstrained => 0,
            QpStatus::Solved => 1,
            QpStatus::Fallback => 2,
            QpStatus::Softened => 3,
        }
    }
}

/// Which QP is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpMode {
    /// Only first-move limits: m-variable box QP after eliminating moves 2..Nc.
    Condensed,
    /// The full Nc·m-variable QP (all-moves or output limits).
    Full,
}

/// Result of one constrained move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MoveReport {
    /// What was used.
    pub status: QpStatus,
    /// Interior-point iterations (0 when no QP was solved).
    pub iterations: u32,
    /// The raw Clarabel status when a QP was solved.
    pub solver_status: Option<SolverStatusCode>,
}

/// Clarabel's termination status, copied so the report is plain data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverStatusCode {
    /// Solved.
    Solved,
    /// Solved to reduced accuracy.
    AlmostSolved,
    /// (Almost) primal infeasible.
    PrimalInfeasible,
    /// (Almost) dual infeasible.
    DualInfeasible,
    /// Iteration or time limit.
    Limit,
    /// Numerical error, lack of progress, other.
    Failed,
}

impl From<SolverStatus> for SolverStatusCode {
    fn from(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Solved => Self::Solved,
            SolverStatus::AlmostSolved => Self::AlmostSolved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Self::PrimalInfeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                Self::DualInfeasible
            }
            SolverStatus::MaxIterations | SolverStatus::MaxTime => Self::Limit,
            _ => Self::Failed,
        }
    }
}
