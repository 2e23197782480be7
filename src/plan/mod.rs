//! Path planners: the paper's RRT, RRT-Connect, RRT* (informed), a safe-interval planner on
//! a roadmap (SIPP; in space here, in time with [`plan_in_time`]), and path shortcutting.
//!
//! One entry point, [`plan`]: a [`PlannerConfig`], a [`World`], start and goal (NED) and a
//! seeded RNG give a [`Plan`] or a typed [`PlanError`]. Every planner
//! - checks its inputs first (config, bounds, start/goal clearance, the vertical descent),
//! - plans to the *approach point* `approach_height_m` above the goal, because the report
//!   lands vertically (section 2.1: the goal region is a sphere of radius `range_goal`
//!   "displaced 5 meters higher from the goal"),
//! - returns `start, …tree path…, approach point, goal`,
//! - stops after at most `max_iterations` samples and then returns
//!   [`PlanError::NoPath`] with the iterations spent (never loops forever, never panics).
//!
//! Collision model: a node is valid if [`World::is_point_free`] holds for the clearance
//! sphere; an edge if [`World::is_segment_free`] (exact capsule, the default) or the report's
//! `check_line` samples ([`World::is_segment_free_sampled`]) hold, see
//! [`PlannerConfig::exact_segment_check`].

mod in_time;
mod roadmap;
mod rrt;
mod rrt_connect;
mod rrt_star;
mod shortcut;
mod sipp;
mod tree;

use std::fmt;
use std::str::FromStr;

use glam::DVec3;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::frames::DOWN;
use crate::world::{BlockerMemory, World};

pub use in_time::{TimedPlan, TimedQuery, plan_in_time};
pub use shortcut::shortcut_path;
pub use sipp::{WAIT_RESOLUTION_S, WAIT_STEP_S};

/// Which planner [`plan`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlannerKind {
    /// The report's RRT (section 2.1): one tree from the start, stops at the first node in the
    /// goal region.
    #[default]
    Rrt,
    /// RRT-Connect (Kuffner & LaValle 2000): trees from start and approach point, greedy connect.
    RrtConnect,
    /// RRT* (Karaman & Frazzoli 2011) with informed sampling after the first solution
    /// (Gammell et al. 2014), run for an iteration budget.
    RrtStar,
    /// Safe-interval path planning (Phillips & Likhachev 2011) on a seeded roadmap: path and
    /// timing planned together against the movers and other UAVs when planned in time
    /// ([`plan_in_time`]; the mission does so for every leg); in space only, the roadmap's
    /// shortest path.
    Sipp,
}

impl PlannerKind {
    /// Every kind, in a fixed order.
    pub const ALL: [PlannerKind; 4] = [
        PlannerKind::Rrt,
        PlannerKind::RrtConnect,
        PlannerKind::RrtStar,
        PlannerKind::Sipp,
    ];

    /// The name used in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::Rrt => "rrt",
            PlannerKind::RrtConnect => "rrt-connect",
            PlannerKind::RrtStar => "rrt-star",
            PlannerKind::Sipp => "sipp",
        }
    }

    /// Whether the mission plans this kind's legs in time (against the movers, with waits).
    pub fn plans_in_time(self) -> bool {
        self == PlannerKind::Sipp
    }
}

impl fmt::Display for PlannerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Unknown planner name.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown planner \"{0}\" (expected rrt, rrt-connect, rrt-star or sipp)")]
pub struct UnknownPlanner(pub String);

impl FromStr for PlannerKind {
    type Err = UnknownPlanner;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        PlannerKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownPlanner(s.to_owned()))
    }
}

/// The nearest-neighbour index of the planners' trees. Both are exact (the nearest node, of
/// equally near ones the lowest index; the same neighbour sets), so the choice changes the
/// time a plan takes, never the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NeighbourIndex {
    /// Uniform grid, cells sized to the tree's density, searched in shells outward from the
    /// query.
    #[default]
    Grid,
    /// A scan of every node (the reference).
    BruteForce,
}

/// Planner settings (scenario section `[planner]`). Defaults are the report's test 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    /// Which planner.
    pub kind: PlannerKind,
    /// Step `delta` [m]: a new node is at most this far from its tree neighbour (report: 5).
    pub delta_m: f64,
    /// Radius `range_goal` of the goal region around the approach point [m] (report: 3).
    pub range_goal_m: f64,
    /// `check_line`: number of spheres checked along an edge when
    /// `exact_segment_check` is false (report: 5).
    pub check_line: usize,
    /// Maximum number of samples `a` before giving up (all planners).
    pub max_iterations: usize,
    /// Radius of the clearance sphere `dim` around the UAV [m] (report: 0.4).
    pub clearance_m: f64,
    /// Height of the approach point above the goal [m]; the last leg is a vertical descent
    /// (report: 5).
    pub approach_height_m: f64,
    /// True: edges are checked with the exact swept sphere; false: the report's `check_line`
    /// samples (which can cut through thin obstacles).
    pub exact_segment_check: bool,
    /// Shorten the path after planning, the same way for every planner (not in the report):
    /// the shortest free vertex subsequence, random partial shortcuts, corner cutting, vertex
    /// reduction ([`shortcut_path`]). Off by default: a shortened path runs at the clearance
    /// wherever it bends, and the bundled missions then see more contacts (README, "Planning
    /// against OMPL").
    pub shortcut: bool,
    /// Random partial shortcut attempts when `shortcut` is on (the deterministic vertex
    /// reduction and corner cutting run besides them).
    pub shortcut_iterations: usize,
    /// RRT* iteration budget: RRT* samples this many times (more if no solution yet, up to
    /// `max_iterations`) and returns the best path found.
    pub star_iterations: usize,
    /// RRT*: sample in the informed ellipsoid once a solution exists.
    pub informed: bool,
    /// RRT*: upper bound of the rewiring radius [m]; 0 means `delta_m`.
    pub rewire_radius_m: f64,
    /// Probability of sampling the approach point instead of a uniform point (RRT and RRT*;
    /// 0 in the report, which samples uniformly).
    pub goal_bias: f64,
    /// Nearest-neighbour index of the trees (changes speed, not plans).
    pub neighbours: NeighbourIndex,
    /// SIPP: uniform samples in the roadmap besides the start, the approach point and an
    /// RRT-Connect path's corners.
    pub roadmap_nodes: usize,
    /// SIPP: longest wait at one roadmap vertex in one go [s].
    pub max_wait_s: f64,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            kind: PlannerKind::Rrt,
            delta_m: 5.0,
            range_goal_m: 3.0,
            check_line: 5,
            max_iterations: 20_000,
            clearance_m: 0.4,
            approach_height_m: 5.0,
            exact_segment_check: true,
            shortcut: false,
            shortcut_iterations: 20,
            star_iterations: 1500,
            informed: true,
            rewire_radius_m: 0.0,
            goal_bias: 0.0,
            neighbours: NeighbourIndex::Grid,
            roadmap_nodes: 200,
            max_wait_s: 30.0,
        }
    }
}

/// A bad planner setting: which field and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("planner.{field}: {problem}")]
pub struct ConfigError {
    /// Field name inside `[planner]`.
    pub field: &'static str,
    /// What is wrong with it.
    pub problem: String,
}

impl PlannerConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let err = |field, problem: String| Err(ConfigError { field, problem });
        let positive = |field, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                err(field, format!("must be a finite number > 0, got {v}"))
            }
        };
        let non_negative = |field, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                err(field, format!("must be a finite number >= 0, got {v}"))
            }
        };
        positive("delta_m", self.delta_m)?;
        positive("range_goal_m", self.range_goal_m)?;
        non_negative("clearance_m", self.clearance_m)?;
        non_negative("approach_height_m", self.approach_height_m)?;
        non_negative("rewire_radius_m", self.rewire_radius_m)?;
        non_negative("max_wait_s", self.max_wait_s)?;
        if self.check_line < 2 && !self.exact_segment_check {
            return err(
                "check_line",
                format!(
                    "must be >= 2 (both ends of an edge), got {}",
                    self.check_line
                ),
            );
        }
        if self.max_iterations == 0 {
            return err("max_iterations", "must be >= 1".into());
        }
        if self.kind == PlannerKind::RrtStar && self.star_iterations == 0 {
            return err("star_iterations", "must be >= 1".into());
        }
        if !(0.0..=1.0).contains(&self.goal_bias) {
            return err(
                "goal_bias",
                format!("must be in [0, 1], got {}", self.goal_bias),
            );
        }
        Ok(())
    }
}

/// A planned path.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// `start, …, approach point, goal`, NED [m]. The last two are the approach point and the
    /// goal (a single point when `approach_height_m = 0`); consecutive points are distinct.
    pub waypoints_ned: Vec<DVec3>,
    /// Samples drawn (the report's iteration counter).
    pub iterations: usize,
    /// Nodes in the tree(s) when planning stopped.
    pub nodes: usize,
    /// Every tree edge (both trees for RRT-Connect), for drawing.
    pub tree_edges: Vec<(DVec3, DVec3)>,
}

impl Plan {
    /// Length of the polyline [m].
    pub fn length_m(&self) -> f64 {
        path_length(&self.waypoints_ned)
    }
}

/// Length of a polyline [m].
pub fn path_length(points: &[DVec3]) -> f64 {
    points.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// Which end of a planning query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Endpoint {
    /// The start point.
    Start,
    /// The goal point.
    Goal,
    /// The approach point above the goal.
    Approach,
}

impl fmt::Display for Endpoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Endpoint::Start => "start",
            Endpoint::Goal => "goal",
            Endpoint::Approach => "approach point",
        })
    }
}

/// Why [`plan`] returned no path.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// The clearance sphere at the start touches an obstacle or the ground.
    #[error("start {} is in collision (clearance {clearance_m} m)", crate::frames::enu_text(*start_ned))]
    StartInCollision {
        /// Start, NED [m].
        start_ned: DVec3,
        /// Clearance used [m].
        clearance_m: f64,
    },
    /// The clearance sphere at the goal touches an obstacle or the ground.
    #[error("goal {} is in collision (clearance {clearance_m} m)", crate::frames::enu_text(*goal_ned))]
    GoalInCollision {
        /// Goal, NED [m].
        goal_ned: DVec3,
        /// Clearance used [m].
        clearance_m: f64,
    },
    /// A point lies outside the world bounds.
    #[error("{which} {} is outside the world bounds", crate::frames::enu_text(*point_ned))]
    OutOfBounds {
        /// Which point.
        which: Endpoint,
        /// The point, NED [m].
        point_ned: DVec3,
    },
    /// The approach point above the goal, or the vertical descent from it, is blocked.
    #[error(
        "the vertical approach from {} down to the goal {} is blocked",
        crate::frames::enu_text(*approach_ned),
        crate::frames::enu_text(*goal_ned)
    )]
    ApproachBlocked {
        /// Approach point, NED [m].
        approach_ned: DVec3,
        /// Goal, NED [m].
        goal_ned: DVec3,
    },
    /// No path within the iteration budget.
    #[error("no path found within {iterations} iterations")]
    NoPath {
        /// Samples drawn before giving up (`<= max_iterations`).
        iterations: usize,
    },
    /// No path in time: the safe-interval search spent its budget or ran out of states (the
    /// movers or other UAVs block every way within the waits allowed).
    #[error(
        "no path free in time within {expansions} expansions (planner.max_iterations) and waits of up to planner.max_wait_s"
    )]
    NoPathInTime {
        /// States expanded.
        expansions: usize,
    },
    /// The timed path's trajectory, re-checked whole, meets a mover or a UAV (a plan is never
    /// returned then).
    #[error("the planned timing meets {with} at {time_s:.2} s")]
    TimedConflict {
        /// When [s].
        time_s: f64,
        /// What with.
        with: String,
    },
    /// A planner setting is invalid.
    #[error("planner.{field}: {problem}")]
    InvalidConfig {
        /// Field name inside `[planner]`.
        field: &'static str,
        /// What is wrong with it.
        problem: String,
    },
}

impl From<ConfigError> for PlanError {
    fn from(e: ConfigError) -> Self {
        PlanError::InvalidConfig {
            field: e.field,
            problem: e.problem,
        }
    }
}

/// A planning problem after its inputs have been checked: what every planner needs.
#[derive(Debug)]
pub(crate) struct Problem<'a> {
    pub config: &'a PlannerConfig,
    pub world: &'a World,
    pub start_ned: DVec3,
    pub approach_ned: DVec3,
}

impl<'a> Problem<'a> {
    /// The problem of planning from `start_ned` to `goal_ned` after every input check: the
    /// config, the bounds, start and goal clearance, the approach point and its descent.
    pub fn checked(
        config: &'a PlannerConfig,
        world: &'a World,
        start_ned: DVec3,
        goal_ned: DVec3,
    ) -> Result<Problem<'a>, PlanError> {
        config.validate()?;
        let clearance_m = config.clearance_m;
        if !world.in_bounds(start_ned) {
            return Err(PlanError::OutOfBounds {
                which: Endpoint::Start,
                point_ned: start_ned,
            });
        }
        if !world.in_bounds(goal_ned) {
            return Err(PlanError::OutOfBounds {
                which: Endpoint::Goal,
                point_ned: goal_ned,
            });
        }
        if !world.is_point_free(start_ned, clearance_m) {
            return Err(PlanError::StartInCollision {
                start_ned,
                clearance_m,
            });
        }
        if !world.is_point_free(goal_ned, clearance_m) {
            return Err(PlanError::GoalInCollision {
                goal_ned,
                clearance_m,
            });
        }
        // Up is -z in NED.
        let approach_ned = goal_ned - DOWN * config.approach_height_m;
        if !world.in_bounds(approach_ned) {
            return Err(PlanError::OutOfBounds {
                which: Endpoint::Approach,
                point_ned: approach_ned,
            });
        }
        let problem = Problem {
            config,
            world,
            start_ned,
            approach_ned,
        };
        if !problem.point_free(approach_ned) || !problem.edge_free(approach_ned, goal_ned) {
            return Err(PlanError::ApproachBlocked {
                approach_ned,
                goal_ned,
            });
        }
        Ok(problem)
    }

    /// Node test: the clearance sphere is free.
    pub fn point_free(&self, p: DVec3) -> bool {
        self.world.is_point_free(p, self.config.clearance_m)
    }

    /// Edge test (exact capsule or the report's `check_line` samples).
    pub fn edge_free(&self, a: DVec3, b: DVec3) -> bool {
        if self.config.exact_segment_check {
            self.world.is_segment_free(a, b, self.config.clearance_m)
        } else {
            self.world.is_segment_free_sampled(
                a,
                b,
                self.config.clearance_m,
                self.config.check_line,
            )
        }
    }

    /// [`Problem::edge_free`], the exact check asking `memory`'s obstacles first (the same
    /// answer: [`World::is_segment_free_remembering`]).
    pub fn edge_free_remembering(&self, a: DVec3, b: DVec3, memory: &mut BlockerMemory) -> bool {
        if self.config.exact_segment_check {
            self.world
                .is_segment_free_remembering(a, b, self.config.clearance_m, memory)
        } else {
            self.edge_free(a, b)
        }
    }

    /// The report's steering: `q_rand` itself if it is within `delta` of `q_near`, else the
    /// point `delta` from `q_near` towards it.
    pub fn steer(&self, from: DVec3, towards: DVec3) -> DVec3 {
        let d = from.distance(towards);
        if d <= self.config.delta_m {
            towards
        } else {
            from + (towards - from) * (self.config.delta_m / d)
        }
    }

    /// True if `p` is in the goal region (sphere of `range_goal` around the approach point).
    pub fn in_goal_region(&self, p: DVec3) -> bool {
        p.distance(self.approach_ned) <= self.config.range_goal_m
    }

    /// Smallest cell of the nearest-neighbour grid [m] (RRT*'s radius queries reach `delta`).
    pub fn grid_cell_m(&self) -> f64 {
        self.config.delta_m * 0.25
    }
}

/// What a planner returns before the approach descent is appended.
#[derive(Debug)]
pub(crate) struct RawPlan {
    /// `start … approach point`.
    pub path: Vec<DVec3>,
    pub iterations: usize,
    pub nodes: usize,
    pub tree_edges: Vec<(DVec3, DVec3)>,
}

/// Plans a path from `start_ned` to `goal_ned` (NED [m]) with the planner in `config`.
///
/// The RNG is the only source of randomness: the same seed gives the same plan.
pub fn plan(
    config: &PlannerConfig,
    world: &World,
    start_ned: DVec3,
    goal_ned: DVec3,
    rng: &mut ChaCha8Rng,
) -> Result<Plan, PlanError> {
    plan_with_stop(config, world, start_ned, goal_ned, rng, None)
}

/// [`plan`], except that RRT* stops as soon as its path (start → approach point → goal,
/// before shortcutting) is at most `target_length_m` long [m], or at `max_iterations`,
/// instead of after `star_iterations`: for measuring the time RRT* takes to reach a length.
/// The other planners ignore the target.
pub fn plan_to_length(
    config: &PlannerConfig,
    world: &World,
    start_ned: DVec3,
    goal_ned: DVec3,
    target_length_m: f64,
    rng: &mut ChaCha8Rng,
) -> Result<Plan, PlanError> {
    plan_with_stop(
        config,
        world,
        start_ned,
        goal_ned,
        rng,
        Some(target_length_m),
    )
}

fn plan_with_stop(
    config: &PlannerConfig,
    world: &World,
    start_ned: DVec3,
    goal_ned: DVec3,
    rng: &mut ChaCha8Rng,
    stop_at_m: Option<f64>,
) -> Result<Plan, PlanError> {
    let problem = Problem::checked(config, world, start_ned, goal_ned)?;
    let raw = match config.kind {
        PlannerKind::Rrt => rrt::plan(&problem, rng)?,
        PlannerKind::RrtConnect => rrt_connect::plan(&problem, rng)?,
        PlannerKind::RrtStar => rrt_star::plan(&problem, rng, stop_at_m)?,
        PlannerKind::Sipp => in_time::roadmap_plan(&problem, rng)?,
    };
    debug_assert_eq!(raw.path.first(), Some(&start_ned));
    debug_assert_eq!(raw.path.last(), Some(&problem.approach_ned));
    let mut path = raw.path;
    if config.shortcut {
        // Neighbouring candidates are mostly blocked by the same obstacles: remember them.
        let mut memory = BlockerMemory::default();
        path = shortcut_path(&path, config.shortcut_iterations, rng, |a, b| {
            problem.edge_free_remembering(a, b, &mut memory)
        });
    }
    path.push(goal_ned);
    path.dedup();
    Ok(Plan {
        waypoints_ned: path,
        iterations: raw.iterations,
        nodes: raw.nodes,
        tree_edges: raw.tree_edges,
    })
}

#[cfg(test)]
mod route_law_tests;
#[cfg(test)]
mod tests;
