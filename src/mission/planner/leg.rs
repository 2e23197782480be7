//! The legs every UAV flies, and what planning one gives.

use super::*;

pub use crate::mission::roles::Leg;

/// One leg of one UAV.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LegId {
    /// UAV index in relay order.
    pub uav: usize,
    /// Which leg.
    pub leg: Leg,
}

/// The planned path of one leg.
#[derive(Debug, Clone, PartialEq)]
pub struct LegPlan {
    /// Which leg.
    pub id: LegId,
    /// Waypoints from start to goal, world NED [m] (the last two: approach point and goal).
    pub waypoints_ned: Vec<DVec3>,
    /// Planner iterations used.
    pub iterations: usize,
    /// Path length [m].
    pub length_m: f64,
    /// Nodes in the planner's tree(s) when it stopped (`skyrelay plan`).
    pub nodes: usize,
    /// The planner's tree edges, world NED [m] (for `--record-tree`).
    pub tree_edges: Vec<(DVec3, DVec3)>,
}

/// One leg, ready to fly: a trajectory in leg-local time (starting at 0).
#[derive(Debug, Clone, PartialEq)]
pub struct LegTrajectory {
    /// The planned path.
    pub plan: LegPlan,
    /// Reference in leg-local time `[0, duration]`.
    pub trajectory: Trajectory,
}

impl LegTrajectory {
    /// Planned duration [s].
    pub fn duration_s(&self) -> f64 {
        self.trajectory.duration_s()
    }

    /// Leg-local time at which the first segment ends (take-off done) [s].
    pub fn first_segment_end_s(&self) -> f64 {
        self.trajectory
            .pieces()
            .first()
            .map_or(0.0, |p| p.end_time_s())
            - self.trajectory.start_time_s()
    }

    /// Leg-local time from which the reference stays within `radius_m` of the leg's end (for a
    /// pickup: when the mass switch attaches, if the UAV tracks its reference) [s]. Sampled
    /// backwards from the end every millisecond (the physics step).
    pub fn within_of_end_s(&self, radius_m: f64) -> f64 {
        const STEP_S: f64 = 1e-3;
        let end = self.trajectory.end_point();
        let duration = self.duration_s();
        let t0 = self.trajectory.start_time_s();
        let mut t = duration;
        while t > 0.0 {
            let next = (t - STEP_S).max(0.0);
            if self.trajectory.at(t0 + next).position_ned.distance(end) > radius_m {
                break;
            }
            t = next;
        }
        t
    }

    /// Leg-local time at which the final approach (approach point → goal) starts [s].
    pub fn final_approach_start_s(&self) -> f64 {
        self.trajectory
            .pieces()
            .last()
            .map_or(0.0, |p| p.start_time_s)
            - self.trajectory.start_time_s()
    }
}

/// The planner's error as a leg's message; an exhausted budget names the key that sets it.
pub(super) fn plan_message(
    e: &crate::plan::PlanError,
    config: &crate::plan::PlannerConfig,
) -> String {
    match e {
        crate::plan::PlanError::NoPath { .. } => format!(
            "{e} (the budget set by planner.max_iterations = {})",
            config.max_iterations
        ),
        other => other.to_string(),
    }
}
