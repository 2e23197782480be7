//! Planning in time: [`plan_in_time`] plans a path and its timing together with the
//! safe-interval search ([`super::sipp`]) on a seeded roadmap, against a [`SpaceTime`] (the
//! movers' motion laws, other UAVs' committed trajectories), and returns only a plan whose
//! whole trajectory, as the UAV will fly it, the query finds free.

use glam::DVec3;
use rand_chacha::ChaCha8Rng;

use super::roadmap::Roadmap;
use super::sipp::{self, Timing};
use super::{PlanError, PlannerConfig, Problem, RawPlan, rrt_connect};
use crate::spacetime::{Occupant, SpaceTime};
use crate::trajectory::{Trajectory, TrajectoryError};
use crate::world::World;

/// A planning problem in time.
pub struct TimedQuery<'a> {
    /// Points flown in order before `start_ned`, from the first (where the UAV stands at
    /// `depart_s`): a fixed prefix such as a carrier's climb off its platform (may be empty),
    /// NED [m]. Its segments are taken as free of the static world (the caller checked them
    /// where it fixed them) and checked in time like every other.
    pub head_ned: &'a [DVec3],
    /// Where the searched path starts, NED [m].
    pub start_ned: DVec3,
    /// The goal; the path ends with the vertical descent from the approach point
    /// `planner.approach_height_m` above it, as every planner's does, NED [m].
    pub goal_ned: DVec3,
    /// When the UAV may leave its first point at the earliest (world time) [s].
    pub depart_s: f64,
    /// The UAV's sphere [m]: the query's clearance is this plus its margin.
    pub radius_m: f64,
    /// Flight time of a straight segment flown rest to rest (the septic law) [s]; must be
    /// positive for a segment of positive length and subadditive (for the search's
    /// heuristic), as the septic time at a mean speed stretched to the limits is.
    pub segment_time: &'a dyn Fn(DVec3, DVec3) -> f64,
}

impl std::fmt::Debug for TimedQuery<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TimedQuery")
            .field("head_ned", &self.head_ned)
            .field("start_ned", &self.start_ned)
            .field("goal_ned", &self.goal_ned)
            .field("depart_s", &self.depart_s)
            .field("radius_m", &self.radius_m)
            .finish_non_exhaustive()
    }
}

/// A path with its timing: waits at its vertices and the flight time of each segment.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedPlan {
    /// `head…, start, …, approach point, goal`, NED [m].
    pub waypoints_ned: Vec<DVec3>,
    /// Wait at waypoint `i` before segment `i` [s] (one per segment).
    pub waits_s: Vec<f64>,
    /// Flight time of segment `i`, rest to rest [s].
    pub durations_s: Vec<f64>,
    /// When the plan leaves its first point, before any wait there (world time) [s].
    pub depart_s: f64,
    /// States the search expanded.
    pub expansions: usize,
    /// Roadmap vertices.
    pub nodes: usize,
    /// Samples drawn: the seed path's and the roadmap's.
    pub iterations: usize,
    /// The roadmap's edges, for drawing.
    pub tree_edges: Vec<(DVec3, DVec3)>,
}

impl TimedPlan {
    /// When the UAV reaches the goal (world time) [s].
    pub fn arrival_s(&self) -> f64 {
        self.depart_s + self.duration_s()
    }

    /// Waits and flights in all [s].
    pub fn duration_s(&self) -> f64 {
        self.waits_s.iter().sum::<f64>() + self.durations_s.iter().sum::<f64>()
    }

    /// Time spent waiting [s].
    pub fn waited_s(&self) -> f64 {
        self.waits_s.iter().sum()
    }

    /// Length of the path [m].
    pub fn length_m(&self) -> f64 {
        super::path_length(&self.waypoints_ned)
    }

    /// The trajectory the UAV flies: each segment the septic law rest to rest in its
    /// duration, each wait a hold, starting at `start_time_s` (its own time).
    pub fn trajectory(&self, start_time_s: f64) -> Result<Trajectory, TrajectoryError> {
        Trajectory::septic_with_holds(
            &self.waypoints_ned,
            &self.durations_s,
            &sipp::holds(&self.waits_s),
            start_time_s,
        )
    }
}

/// The roadmap's shortest path in space (`planner.kind = "sipp"` without time): the roadmap
/// seeded with an RRT-Connect path's corners, so that a path exists whenever that one does.
pub(crate) fn roadmap_plan(
    problem: &Problem<'_>,
    rng: &mut ChaCha8Rng,
) -> Result<RawPlan, PlanError> {
    let seed = rrt_connect::plan(problem, rng)?;
    if seed.path.len() <= 2 {
        // The straight line is free: nothing in space is shorter.
        return Ok(seed);
    }
    let (mut map, layout) = Roadmap::build(
        problem,
        &[],
        &[],
        &seed.path,
        problem.config.roadmap_nodes,
        rng,
    );
    let found = sipp::search(
        problem,
        &mut map,
        layout,
        None,
        problem.config.max_iterations,
    )
    .map_err(|iterations| PlanError::NoPath { iterations })?;
    Ok(RawPlan {
        path: found.path,
        iterations: seed.iterations + map.draws,
        nodes: map.len(),
        tree_edges: map.edge_lines(),
    })
}

/// Plans `query` in time: a path around `world`'s static obstacles (the planner's clearance,
/// exact or sampled edges as configured) whose timing, with waits, is free in `space` (which
/// should leave out the statics: [`SpaceTime::without_statics`]), arriving as early as the
/// roadmap allows within the search's resolution ([`super::WAIT_RESOLUTION_S`]). The
/// roadmap holds the start, the approach point, an RRT-Connect path's corners (so a path in
/// space exists whenever RRT-Connect finds one) and `planner.roadmap_nodes` uniform samples;
/// the search is capped at `planner.max_iterations` expansions. The returned plan's whole
/// trajectory ([`TimedPlan::trajectory`] from `query.depart_s`) has been checked free in
/// `space`; one that is not is an error, never a plan.
pub fn plan_in_time(
    config: &PlannerConfig,
    world: &World,
    space: &SpaceTime<'_>,
    query: &TimedQuery<'_>,
    rng: &mut ChaCha8Rng,
) -> Result<TimedPlan, PlanError> {
    let problem = Problem::checked(config, world, query.start_ned, query.goal_ned)?;
    let seed = rrt_connect::plan(&problem, rng)?;
    let tail: Vec<DVec3> = if problem.approach_ned == query.goal_ned {
        Vec::new()
    } else {
        vec![query.goal_ned]
    };
    let mut head: Vec<DVec3> = query.head_ned.to_vec();
    head.dedup();
    if head.last() == Some(&query.start_ned) {
        head.pop();
    }
    let (mut map, layout) = Roadmap::build(
        &problem,
        &head,
        &tail,
        &seed.path,
        config.roadmap_nodes,
        rng,
    );
    let timing = Timing {
        space,
        depart_s: query.depart_s,
        radius_m: query.radius_m,
        segment_time: query.segment_time,
        max_wait_s: config.max_wait_s,
    };
    let found = sipp::search(
        &problem,
        &mut map,
        layout,
        Some(&timing),
        config.max_iterations,
    )
    .map_err(|expansions| PlanError::NoPathInTime { expansions })?;
    let plan = TimedPlan {
        waypoints_ned: found.path,
        waits_s: found.waits_s,
        durations_s: found.durations_s,
        depart_s: query.depart_s,
        expansions: found.expansions,
        nodes: map.len(),
        iterations: seed.iterations + map.draws,
        tree_edges: map.edge_lines(),
    };
    // The whole timed trajectory, as flown, once more: never a plan whose timing conflicts.
    let trajectory = plan
        .trajectory(query.depart_s)
        .map_err(|e| PlanError::TimedConflict {
            time_s: query.depart_s,
            with: format!("no trajectory ({e})"),
        })?;
    if let Some(c) = space.trajectory_conflict(&trajectory, query.depart_s, query.radius_m) {
        return Err(PlanError::TimedConflict {
            time_s: c.time_s,
            with: match c.with {
                Occupant::Static => "a static obstacle".into(),
                Occupant::Mover(i) => format!("mover {i}"),
                Occupant::Uav(j) => format!("uav {j}"),
            },
        });
    }
    Ok(plan)
}

#[cfg(test)]
#[path = "in_time_tests.rs"]
mod tests;
