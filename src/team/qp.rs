//! The allocation as a second-order cone program (clarabel): the closed form's split kept as
//! close as each member's thrust and the team's separation allow.
//!
//! ```text
//! minimise   Σ |μ_i − μ_i°|²                  μ_i°: the closed form (module docs of `team`)
//! such that  Σ μ_i = F                          the load gets its force
//!            |μ_i − m_i g e3| ≤ T_i,max         member i's thrust holds itself and its share
//!            |μ_i| ≤ (n_i · μ_i) / cos α        its cable within α of its hover direction n_i
//! ```
//!
//! **Separation by cones.** Member `i` sits at `p_L + L μ_i / |μ_i|`. Two cables within `α`
//! of hover directions `θ_ij` apart are at least `θ_ij − 2α` apart, so members on cables of
//! length `L` stay `2 L sin((θ_ij − 2α)/2)` apart (the shorter cable's `L` for unequal ones).
//! [`SeparatedAllocation::new`] picks the largest `α` that keeps every pair `d_min` apart:
//! the separation is a convex constraint per member, not a hyperplane per pair as in
//! col-trans, and holds by construction. A force the cones and thrusts cannot produce is
//! refused with the reason (clarabel's infeasibility certificate), never clipped silently.
//!
//! **The closed form first, then the dual.** [`SeparatedAllocation::solve`] first checks
//! whether the preferred split already meets every constraint (the sum to `10⁻⁹` of the
//! force, each cone exactly); then it is the optimum (the objective is zero there and nowhere
//! lower). Else it solves the program's three-unknown dual by semismooth Newton (`dual.rs`:
//! each member's split is the projection of `μ_i° + λ` onto its thrust ball and direction
//! cone, closed form while at most one of the two is active), whose answer, when its sum
//! closes, meets the program's KKT conditions. Only when that path cannot certify its answer
//! (a member at its thrust and its cone at once, a force beyond the team) does clarabel run.
//! [`SeparatedAllocation::solve_cone`] always runs clarabel; the three agree to the solver's
//! tolerance (tested on the bench's forces and on random cases of every kind).
//!
//! Deterministic: a fixed iteration cap (`max_iter`), no time limit.

use clarabel::algebra::CscMatrix;

use crate::sparse::csc;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus,
    SupportedConeT::{SecondOrderConeT, ZeroConeT},
};
use glam::DVec3;

use super::dual::{self, MemberSet};
use super::{Team, TeamError};
use crate::dynamics::ConfigError;

/// clarabel's iteration cap: these cone programs converge in 10–30 (2–10 members).
const MAX_ITERATIONS: u32 = 100;

/// The cone allocation for a team, with its separation cones fixed at construction. It keeps
/// one clarabel solver, set up once; each solve only overwrites the force (`b`) and the
/// preferred split (`q`), so its results depend on the force and the preferred split alone.
pub struct SeparatedAllocation {
    /// clarabel's solver, its matrices (the cones' geometry) fixed.
    solver: DefaultSolver<f64>,
    /// `b` without the force (rows 0–2 are overwritten per solve).
    b: Vec<f64>,
    /// Hover directions of the members' cable forces on the load (unit, NED).
    hover_directions: Vec<DVec3>,
    /// The cones' half-angle `α` [rad].
    cone_half_angle_rad: f64,
    /// The distance the cones keep every pair of members apart [m].
    min_separation_m: f64,
    /// The members' masses [kg] and largest thrusts [N], and gravity [m/s²].
    masses_kg: Vec<f64>,
    max_thrusts_n: Vec<f64>,
    gravity_m_s2: f64,
    /// The members' feasible sets, for the dual path.
    pub(super) sets: Vec<MemberSet>,
}

impl std::fmt::Debug for SeparatedAllocation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SeparatedAllocation")
            .field("members", &self.hover_directions.len())
            .field("cone_half_angle_rad", &self.cone_half_angle_rad)
            .field("min_separation_m", &self.min_separation_m)
            .finish_non_exhaustive()
    }
}

/// Which path found a split.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AllocationPath {
    /// The preferred split met every constraint and is the optimum.
    ClosedForm,
    /// The dual's Newton steps (module docs).
    Dual,
    /// clarabel's cone program.
    ConeProgram,
}

/// What one solve did.
#[derive(Debug, Clone, PartialEq)]
pub struct Allocation {
    /// The members' cable forces on the load, world NED [N].
    pub forces_on_load_ned: Vec<DVec3>,
    /// The path that found them.
    pub path: AllocationPath,
    /// Its iterations: zero for the closed form, Newton steps for the dual, clarabel's
    /// interior-point iterations for the cone program.
    pub iterations: u32,
}

impl SeparatedAllocation {
    /// The cone allocation for `team` keeping its members `min_separation_m` apart (the
    /// hover directions are the closed form's at hover). Errors when the formation is too
    /// tight for that distance.
    pub fn new(team: &Team, min_separation_m: f64) -> Result<Self, TeamError> {
        Self::with_settings(team, min_separation_m, settings())
    }

    /// [`SeparatedAllocation::new`] with clarabel's tolerances tightened to `tolerance` (gap,
    /// feasibility), iterative refinement on and 400 iterations: the reference the tests hold
    /// the faster paths to.
    #[cfg(test)]
    pub(super) fn tight(
        team: &Team,
        min_separation_m: f64,
        tolerance: f64,
    ) -> Result<Self, TeamError> {
        let mut s = settings();
        s.max_iter = 400;
        s.iterative_refinement_enable = true;
        s.tol_gap_abs = tolerance;
        s.tol_gap_rel = tolerance;
        s.tol_feas = tolerance;
        s.tol_ktratio = tolerance;
        Self::with_settings(team, min_separation_m, s)
    }

    fn with_settings(
        team: &Team,
        min_separation_m: f64,
        settings: DefaultSettings<f64>,
    ) -> Result<Self, TeamError> {
        crate::dynamics::require_positive("min_separation_m", min_separation_m)?;
        let g = team.gravity_m_s2;
        // The closed form's directions at hover (not its thrust check: a member too weak for
        // its equal share is what this allocation is for).
        let directions: Vec<DVec3> = team.members().iter().map(|m| m.direction_ned).collect();
        let hover_directions: Vec<DVec3> =
            super::allocate(DVec3::new(0.0, 0.0, -g), &directions, team.cone_rad)
                .into_iter()
                .map(|mu| mu / mu.length())
                .collect();
        let members = team.members();
        let cables_m: Vec<f64> = members.iter().map(|m| m.cable_m).collect();
        let alpha = separation_cone_rad(&hover_directions, &cables_m, min_separation_m)?;
        let masses_kg: Vec<f64> = members.iter().map(|m| m.mass_kg).collect();
        let max_thrusts_n: Vec<f64> = members.iter().map(|m| m.max_thrust_n).collect();
        let (p, a, b, cones) = problem(&hover_directions, alpha, &masses_kg, &max_thrusts_n, g);
        let q = vec![0.0; 3 * hover_directions.len()];
        let solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
            .map_err(|e| TeamError::Config(ConfigError::new("allocation", e.to_string())))?;
        let sets = (0..members.len())
            .map(|i| MemberSet {
                centre: DVec3::Z * (masses_kg[i] * g),
                radius: max_thrusts_n[i],
                axis: hover_directions[i],
                cos: alpha.cos(),
                sin: alpha.sin(),
            })
            .collect();
        Ok(Self {
            solver,
            b,
            hover_directions,
            cone_half_angle_rad: alpha,
            min_separation_m,
            masses_kg,
            max_thrusts_n,
            gravity_m_s2: g,
            sets,
        })
    }

    /// The cones' half-angle `α` [rad].
    pub fn cone_half_angle_rad(&self) -> f64 {
        self.cone_half_angle_rad
    }

    /// The separation the cones keep [m].
    pub fn min_separation_m(&self) -> f64 {
        self.min_separation_m
    }

    /// Whether `forces_ned` (one per member, on the load [N]) meet every constraint of the
    /// cone program for `force_ned`: they sum to it within `10⁻⁹ max(|F|, 1 N)`, and each lies
    /// in its member's thrust cone and direction cone.
    pub fn admits(&self, force_ned: DVec3, forces_ned: &[DVec3]) -> bool {
        if forces_ned.len() != self.hover_directions.len() {
            return false;
        }
        let total: DVec3 = forces_ned.iter().sum();
        if (total - force_ned).length() > 1e-9 * force_ned.length().max(1.0) {
            return false;
        }
        let cos_alpha = self.cone_half_angle_rad.cos();
        forces_ned.iter().enumerate().all(|(i, mu)| {
            let thrust = (*mu - DVec3::Z * (self.masses_kg[i] * self.gravity_m_s2)).length();
            thrust <= self.max_thrusts_n[i]
                && mu.length() * cos_alpha <= self.hover_directions[i].dot(*mu)
        })
    }

    /// The split of `force_ned` nearest to `preferred` (the closed form's, one per member)
    /// within the thrusts and the cones: `preferred` itself when it meets them
    /// ([`SeparatedAllocation::admits`]: it is then the optimum), else the dual's when it
    /// certifies it, else the cone program's (module docs).
    pub fn solve(
        &mut self,
        force_ned: DVec3,
        preferred: &[DVec3],
    ) -> Result<Allocation, TeamError> {
        if self.admits(force_ned, preferred) {
            return Ok(Allocation {
                forces_on_load_ned: preferred.to_vec(),
                path: AllocationPath::ClosedForm,
                iterations: 0,
            });
        }
        if let Some(allocation) = self.solve_dual(force_ned, preferred) {
            return Ok(allocation);
        }
        self.solve_cone(force_ned, preferred)
    }

    /// The dual path alone (module docs): `None` when it cannot certify its answer.
    pub fn solve_dual(&self, force_ned: DVec3, preferred: &[DVec3]) -> Option<Allocation> {
        assert_eq!(
            preferred.len(),
            self.sets.len(),
            "one preferred force per member"
        );
        dual::solve(&self.sets, force_ned, preferred).map(|(forces, steps)| Allocation {
            forces_on_load_ned: forces,
            path: AllocationPath::Dual,
            iterations: steps,
        })
    }

    /// [`SeparatedAllocation::solve`] by the cone program always (no check of `preferred`).
    pub fn solve_cone(
        &mut self,
        force_ned: DVec3,
        preferred: &[DVec3],
    ) -> Result<Allocation, TeamError> {
        let n = self.hover_directions.len();
        assert_eq!(preferred.len(), n, "one preferred force per member");
        // Objective ½ xᵀ (2 I) x − 2 μ°ᵀ x.
        let q: Vec<f64> = preferred
            .iter()
            .flat_map(|m| [-2.0 * m.x, -2.0 * m.y, -2.0 * m.z])
            .collect();
        self.b[..3].copy_from_slice(&force_ned.to_array());
        let updated = self
            .solver
            .update_q(&q)
            .and_then(|()| self.solver.update_b(&self.b));
        updated.map_err(|e| TeamError::Config(ConfigError::new("allocation", e.to_string())))?;
        self.solver.solve();
        let solution = &self.solver.solution;
        match solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(Allocation {
                forces_on_load_ned: (0..n)
                    .map(|i| {
                        DVec3::new(
                            solution.x[3 * i],
                            solution.x[3 * i + 1],
                            solution.x[3 * i + 2],
                        )
                    })
                    .collect(),
                path: AllocationPath::ConeProgram,
                iterations: solution.iterations,
            }),
            status => Err(TeamError::Infeasible {
                force_ned,
                status: format!("{status:?}"),
            }),
        }
    }
}

/// The cone program's fixed data: `P = 2 I`, and `A`, `b` (force rows zero) and the cones:
/// 3 equalities, then per member a thrust cone and a direction cone (4 rows each).
fn problem(
    hover_directions: &[DVec3],
    alpha: f64,
    masses_kg: &[f64],
    max_thrusts_n: &[f64],
    g: f64,
) -> (
    CscMatrix<f64>,
    CscMatrix<f64>,
    Vec<f64>,
    Vec<clarabel::solver::SupportedConeT<f64>>,
) {
    let n = hover_directions.len();
    let vars = 3 * n;
    let rows = 3 + 8 * n;
    let mut triplets: Vec<(usize, usize, f64)> = Vec::with_capacity(13 * n);
    let mut b = vec![0.0; rows];
    for axis in 0..3 {
        for i in 0..n {
            triplets.push((axis, 3 * i + axis, 1.0));
        }
    }
    let cos_alpha = alpha.cos();
    for i in 0..n {
        let thrust = 3 + 8 * i;
        // s = (T_max, μ_i − m g e3): b − A x with A = [0; −I], b = [T_max; −m g e3].
        b[thrust] = max_thrusts_n[i];
        b[thrust + 3] = -masses_kg[i] * g;
        for axis in 0..3 {
            triplets.push((thrust + 1 + axis, 3 * i + axis, -1.0));
        }
        // s = ((n_i · μ_i)/cos α, μ_i).
        let cone = thrust + 4;
        let d = hover_directions[i];
        for axis in 0..3 {
            triplets.push((cone, 3 * i + axis, -d[axis] / cos_alpha));
            triplets.push((cone + 1 + axis, 3 * i + axis, -1.0));
        }
    }
    let a = csc(rows, vars, &mut triplets);
    let mut cones = vec![ZeroConeT(3)];
    for _ in 0..n {
        cones.push(SecondOrderConeT(4));
        cones.push(SecondOrderConeT(4));
    }
    (diagonal(vars, 2.0), a, b, cones)
}

/// The separation cones' half-angle `α` for members whose cables pull on the load along
/// `hover_directions_ned` (unit) at hover, on cables of `cable_lengths_m`: the largest that
/// keeps every pair `min_separation_m` apart, `2 L sin((θ_ij − 2α)/2) ≥ d` with `L` the
/// shorter cable (module docs) [rad]. An error names the first pair it cannot keep apart.
pub fn separation_cone_rad(
    hover_directions_ned: &[DVec3],
    cable_lengths_m: &[f64],
    min_separation_m: f64,
) -> Result<f64, TeamError> {
    let mut alpha = std::f64::consts::FRAC_PI_2;
    let n = hover_directions_ned.len();
    for i in 0..n {
        for j in i + 1..n {
            let theta = hover_directions_ned[i].angle_between(hover_directions_ned[j]);
            let l = cable_lengths_m[i].min(cable_lengths_m[j]);
            let ratio = min_separation_m / (2.0 * l);
            if ratio >= 1.0 {
                return Err(too_tight(i, j, min_separation_m, theta, l));
            }
            let needed = 2.0 * ratio.asin();
            if theta <= needed {
                return Err(too_tight(i, j, min_separation_m, theta, l));
            }
            alpha = alpha.min((theta - needed) / 2.0);
        }
    }
    Ok(alpha)
}

fn too_tight(i: usize, j: usize, d: f64, theta: f64, l: f64) -> TeamError {
    TeamError::Config(ConfigError::new(
        "min_separation_m",
        format!(
            "members {i} and {j} hang {:.1}° apart on {l} m cables: they cannot be kept {d} m apart",
            theta.to_degrees()
        ),
    ))
}

fn settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(MAX_ITERATIONS)
        .time_limit(f64::INFINITY)
        // Presolve would drop rows and forbid the per-solve updates of q and b.
        .presolve_enable(false)
        // Iterative refinement of each KKT solve: off, the same iterations and results to
        // the solver's tolerance at about 0.7–0.8 of the time (team_allocation_bench).
        .iterative_refinement_enable(false)
        .build()
        .expect("valid settings")
}

fn diagonal(n: usize, value: f64) -> CscMatrix<f64> {
    CscMatrix::new(n, n, (0..=n).collect(), (0..n).collect(), vec![value; n])
}
