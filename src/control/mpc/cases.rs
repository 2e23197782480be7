//! One plan's QP kept to solve again, by the MPC's own ADMM or by clarabel: the two solvers
//! on the same problems (`examples/mpc_bench.rs` times them; `tests.rs` checks they agree).

use glam::DVec3;

use super::clarabel_qp;
use super::solver::{Limits, Qp};

/// One plan's QP as the MPC posed it, warm start included ([`MpcPosition::capture_problems`]),
/// to solve again by its ADMM or by clarabel (`examples/mpc_bench.rs`, the tests).
#[derive(Debug, Clone)]
pub struct QpCase {
    pub(super) qp: Qp,
    pub(super) x0: [DVec3; 4],
    pub(super) limits: Limits,
}

/// A solve of a [`QpCase`].
#[derive(Debug, Clone, PartialEq)]
pub struct CaseSolution {
    /// The planned snaps `u_0..u_{N−1}`, NED [m/s⁴].
    pub snaps: Vec<DVec3>,
    /// Iterations spent.
    pub iterations: u32,
    /// Converged within the solver's tolerance and cap.
    pub converged: bool,
}

impl QpCase {
    /// Solves it by the MPC's ADMM from its warm start, at the MPC's settings (the case is
    /// left solved: clone it to solve again).
    pub fn solve_admm(&mut self) -> CaseSolution {
        let r = self.qp.solve(self.x0, &self.limits);
        CaseSolution {
            snaps: self.qp.u.clone(),
            iterations: r.iterations,
            converged: r.converged,
        }
    }

    /// The same with the ADMM's tolerance and iteration cap replaced.
    pub fn solve_admm_with(&mut self, tolerance: f64, max_iterations: u32) -> CaseSolution {
        self.qp.settings.tolerance = tolerance;
        self.qp.settings.max_iterations = max_iterations;
        self.solve_admm()
    }
}

/// The MPC's QP for clarabel, set up once for the horizon, weights and tilt limit of a
/// case and updated per solve ([`clarabel_qp`]).
#[allow(missing_debug_implementations)]
pub struct ClarabelMpc(clarabel_qp::ClarabelQp);

impl ClarabelMpc {
    /// Set up for `case`'s horizon, weights and tilt; `None` if clarabel refuses the data.
    pub fn new(case: &QpCase) -> Option<Self> {
        clarabel_qp::ClarabelQp::new(&case.qp, &case.limits).map(Self)
    }

    /// Solves `case` (its boxes as its ADMM solve sets them); `Err` with clarabel's status.
    pub fn solve(&mut self, case: &QpCase) -> Result<CaseSolution, String> {
        let mut qp = case.qp.clone();
        qp.set_boxes(&case.limits);
        self.0.solve(&qp, case.x0, &case.limits)?;
        Ok(CaseSolution {
            snaps: self.0.u.clone(),
            iterations: self.0.iterations,
            converged: true,
        })
    }
}
