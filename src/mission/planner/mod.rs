//! Planning every leg of every UAV and timing them (the planner actor wraps this).
//!
//! A UAV's legs come from its task ([`crate::mission::Roles::legs`]): a carrier flies three,
//! 0 home → pickup, 1 pickup → drop, 2 drop → home (the report's `travel` matrix); a transit
//! UAV one, home → its goal. Every leg is planned with [`crate::plan::plan`] on its own random
//! stream (`ChaCha8Rng::seed_from_u64(seed)` with stream `1000 + 3·rank + leg`), so a leg's
//! path does not depend on the order or the thread the legs are planned in. A carrier's timing
//! follows the report: its whole route takes `trajectory.total_time_s`, shared over its legs by
//! `trajectory.split`, with `trajectory.pause_s` at take and put. A transit is flown as fast as
//! the trajectory's speed and acceleration limits let it (`trajectory.max_speed_m_s`,
//! `max_acceleration_m_s2`): the report's route time is a relay UAV's.
//!
//! The core never reads a clock: the caller times each [`MissionPlanner::plan_leg`] call and
//! passes the figures in a [`PlanningReport`].
//!
//! Rooms: this file holds the planner and the plan; `finish` the timing of paths planned in
//! space; `leg` the legs' types ([`Leg`],
//! [`LegId`], [`LegPlan`], [`LegTrajectory`]); `build` the trajectory builders and the
//! handover geometry (meeting point, standoff, exit).

use glam::DVec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::spacetime::Committed;
use crate::trajectory::timing::split_durations;
use crate::trajectory::{TimeLaw, Trajectory, TrajectoryConfig, TrajectoryError};
use crate::world::{Obstacle, World};

use super::MissionError;
use super::setup::{HandoverMode, MissionSetup};

mod build;
mod finish;
mod in_time;
mod leg;
mod lift;
mod replan;
mod sling;
mod team;
mod timed;

pub use build::standoff_distance_m;
use build::{meeting_point, route_then_septic, septic_law, shares_of_last};
pub use in_time::LegConflict;
pub use leg::{Leg, LegId, LegPlan, LegTrajectory};
pub use team::{
    HOOK_RAMP_S, LIFT_DEPTH_M, SET_DOWN_DEPTH_M, TEAM_MAX_ACCELERATION_M_S2, TEAM_MAX_SPEED_M_S,
    VerticalBlock, team_durations_s, team_limits, team_load_margin_m, team_load_path,
    team_member_clearance_m, team_rest_ned, team_vertical_blocked,
};

/// All legs of all UAVs.
#[derive(Debug, Clone)]
pub struct MissionPlan {
    /// `legs[uav][leg.index()]`: each UAV's legs ([`crate::mission::Roles::legs`]).
    pub legs: Vec<Vec<LegTrajectory>>,
    /// When each leg starts on its UAV's route timed from 0 (`[uav][leg]`, pauses at take and
    /// put included) [s]; [`MissionPlanner::first_plan_conflicts`] places them in time.
    pub route_starts_s: Vec<Vec<f64>>,
    /// Mid-air meeting point of each handover's receiver (equal to the handover point in
    /// relay mode), world NED [m].
    pub meeting_points_ned: Vec<DVec3>,
    /// When each leg was planned to depart (`[uav][leg]`, world time [s]), for legs planned
    /// in time (`planner.kind = "sipp"`): their waits hold for the movers from these times,
    /// so the coordinator departs each receiver at its first leg's; `None` for plans in space.
    pub departures_s: Option<Vec<Vec<f64>>>,
}

/// Planning figures; the wall-time fields come from the caller's clock.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlanningReport {
    /// Legs planned.
    pub legs: usize,
    /// Total planner iterations.
    pub iterations: usize,
    /// Total path length [m].
    pub path_length_m: f64,
    /// Total planning wall time [ms], if the caller timed it.
    pub total_ms: Option<f64>,
    /// Longest leg [ms], if the caller timed it.
    pub max_ms: Option<f64>,
}

impl PlanningReport {
    /// Figures from the plans, with the caller's per-leg wall times in ms (empty: untimed).
    pub fn new(plan: &MissionPlan, leg_ms: &[f64]) -> PlanningReport {
        let plans = plan.legs.iter().flat_map(|l| l.iter().map(|t| &t.plan));
        let (mut legs, mut iterations, mut path_length_m) = (0, 0, 0.0);
        for p in plans {
            legs += 1;
            iterations += p.iterations;
            path_length_m += p.length_m;
        }
        let timed = !leg_ms.is_empty();
        PlanningReport {
            legs,
            iterations,
            path_length_m,
            total_ms: timed.then(|| leg_ms.iter().sum()),
            max_ms: timed.then(|| leg_ms.iter().copied().fold(0.0, f64::max)),
        }
    }
}

/// Plans the legs of a mission.
#[derive(Debug, Clone)]
pub struct MissionPlanner {
    setup: MissionSetup,
    meeting_points_ned: Vec<DVec3>,
    /// The point level with the handover point where the receiver's planned leg 0 ends before
    /// it moves in sideways to its pickup (relay: the handover point, once the giver has left,
    /// `RELAY_STANDOFF_M` out; mid-air: its meeting point, `MEET_STANDOFF_M` out), so its
    /// vertical approach never shares the giver's.
    standoffs_ned: Vec<Option<DVec3>>,
    /// Relay only: where the giver moves out to, level with the handover point on the far
    /// side from the standoff, `RELAY_STANDOFF_M` out, before its return path (`None`
    /// mid-air, where the giver flies on from the meeting).
    exits_ned: Vec<Option<DVec3>>,
}

/// First random stream of replans (first plans use 1000 + 3·uav + leg).
const REPLAN_STREAM: u64 = 100_000;

/// A UAV's request for a new path around moving obstacles.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplanRequest {
    /// The leg to replace.
    pub leg: LegId,
    /// Where the UAV stands still, world NED [m].
    pub from_ned: DVec3,
    /// When it asked [s].
    pub time_s: f64,
    /// Replans of this UAV before this one.
    pub attempt: u32,
    /// When the new leg would start: the UAV takes the answer at its next tick [s].
    pub depart_s: f64,
    /// The other UAVs' motions as this UAV's traffic signals told it (deconflicting; empty
    /// otherwise): the new leg is checked against them in time, as against the world's
    /// movers ([`crate::spacetime::SpaceTime`]).
    pub others: Vec<Committed>,
    /// Planned length over duration of the leg being replaced [m/s].
    pub average_speed_m_s: f64,
}

/// What the planner answers a [`ReplanRequest`] with.
#[derive(Debug, Clone, PartialEq)]
pub enum ReplanReply {
    /// Fly this instead of the rest of the leg (leg-local time from 0).
    NewLeg(Box<LegTrajectory>),
    /// No path: hold on and ask again later.
    Failed(String),
    /// Nobody planned (the schedule's answer): hold on and ask again later.
    Unanswered(NoPlanner),
}

/// Why a replan request got no planner's answer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "why")]
pub enum NoPlanner {
    /// The planner crashed at `at_s` and was not restarted.
    Crashed {
        /// When [s].
        at_s: f64,
    },
    /// The planner hangs: no answer by the tick's deadline.
    Hung,
}

impl std::fmt::Display for NoPlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NoPlanner::Crashed { at_s } => {
                write!(
                    f,
                    "the planner crashed at {at_s:.2} s and was not restarted"
                )
            }
            NoPlanner::Hung => write!(f, "the planner hangs: no answer by the tick's deadline"),
        }
    }
}

/// Horizontal distance from the handover point at which a mid-air receiver ends its planned
/// approach before moving in to its meeting point [m].
const MEET_STANDOFF_M: f64 = 3.0;

/// Relay: how far out (level) the receiver waits beside the platform, and how far out on the
/// other side the giver moves before its return path [m]. The two moves are the same
/// septic at the vehicle's limits ([`MissionPlanner::dock_time_s`]) and the giver starts first,
/// so the two stay at least this far apart while the platform changes hands (five UAV radii
/// at the default 0.2 m).
const RELAY_STANDOFF_M: f64 = 1.0;

impl MissionPlanner {
    /// Checks the setup and works out the mid-air meeting points.
    pub fn new(setup: &MissionSetup) -> Result<MissionPlanner, MissionError> {
        setup.validate()?;
        let mut meeting_points_ned = Vec::with_capacity(setup.handover.points_ned.len());
        let mut standoffs_ned = Vec::with_capacity(setup.handover.points_ned.len());
        let mut exits_ned = Vec::with_capacity(setup.handover.points_ned.len());
        for (h, &point) in setup.handover.points_ned.iter().enumerate() {
            let (m, w, e) = meeting_point(setup, h, point)?;
            meeting_points_ned.push(m);
            standoffs_ned.push(Some(w));
            exits_ned.push(e);
        }
        Ok(MissionPlanner {
            setup: setup.clone(),
            meeting_points_ned,
            standoffs_ned,
            exits_ned,
        })
    }

    /// Every leg, in canonical order (by UAV, then leg).
    pub fn legs(&self) -> Vec<LegId> {
        Self::legs_of(&self.setup.roles)
    }

    /// Every leg of a mission with `roles`, in canonical order (by UAV, then leg).
    pub fn legs_of(roles: &super::Roles) -> Vec<LegId> {
        (0..roles.uav_count())
            .flat_map(|uav| roles.legs(uav).iter().map(move |&leg| LegId { uav, leg }))
            .collect()
    }

    /// Start and goal of a leg, world NED [m].
    pub fn endpoints(&self, id: LegId) -> (DVec3, DVec3) {
        if let Some(ends) = self.team_endpoints(id) {
            return ends;
        }
        let home = self.setup.uavs[id.uav].home_ned;
        if let Some(t) = self.setup.roles.transit(id.uav) {
            return (home, t.goal_ned);
        }
        let pickup = self.grip_point(id);
        let drop = self.setup.drop_of(id.uav);
        let standoff = self.receives_at(id.uav).and_then(|h| self.standoffs_ned[h]);
        match id.leg {
            Leg::ToPickup => (home, standoff.unwrap_or(pickup)),
            Leg::Transport => (self.lift_point(id).unwrap_or(pickup), drop),
            Leg::Return => (self.exit_of(id.uav).unwrap_or(drop), home),
            Leg::Transit => (home, drop),
        }
    }

    /// Where a relay giver moves out to after putting the payload down (`None`: not a relay
    /// giver).
    fn exit_of(&self, uav: usize) -> Option<DVec3> {
        self.gives_at(uav).and_then(|h| self.exits_ned[h])
    }

    /// The handover at which `uav` receives the payload ([`crate::mission::Roles`]).
    fn receives_at(&self, uav: usize) -> Option<usize> {
        self.setup.roles.receives_at(uav)
    }

    /// The handover at which `uav` gives the payload on.
    fn gives_at(&self, uav: usize) -> Option<usize> {
        self.setup.roles.gives_at(uav)
    }

    /// Duration of a relay's level move (the receiver's move in, the giver's move out): the
    /// shortest septic over `RELAY_STANDOFF_M` within the trajectory's speed and acceleration
    /// limits [s]. Not a share of the route's time split: the report's route has no such moves.
    pub fn dock_time_s(&self) -> f64 {
        let ends = [DVec3::ZERO, DVec3::X * RELAY_STANDOFF_M];
        crate::trajectory::timing::stretch_septic_durations(
            &ends,
            &[0.0],
            &self.setup.trajectory.limits(),
        )[0]
    }

    /// Whether leg 0 of `uav` ends with a relay receiver's move in from its standoff.
    fn is_relay_receiver_leg(&self, id: LegId) -> bool {
        id.leg == Leg::ToPickup
            && self.receives_at(id.uav).is_some()
            && self.setup.handover.mode == HandoverMode::Relay
    }

    /// Whether leg 2 of `uav` starts with a relay giver's move out.
    fn is_relay_giver_leg(&self, id: LegId) -> bool {
        id.leg == Leg::Return && self.exit_of(id.uav).is_some()
    }

    /// The trajectory of leg `id` along `waypoints` in `duration_s`: the configured law and
    /// split, except that a relay's level moves take [`MissionPlanner::dock_time_s`] and end at
    /// rest, and, for a law that does not stop at waypoints (minimum snap), the route ends at
    /// rest at the approach point and the final approach down to the goal (and a receiver's
    /// move in after it) is flown rest to rest with the septic law ([`route_then_septic`]):
    /// the descent onto a platform or home is then the straight vertical the planner checked
    /// and the keep-out boxes assume, where a curve through the approach point swings out
    /// past it (over a metre on moving-obstacle's transport leg, into the receiver waiting
    /// beside the platform).
    fn build_leg(
        &self,
        id: LegId,
        waypoints: &[DVec3],
        duration_s: f64,
        free: &dyn Fn(DVec3, DVec3) -> bool,
    ) -> Result<Trajectory, TrajectoryError> {
        let cfg = &self.setup.trajectory;
        if let Some(climb_s) = self.lift_off_share_s(id, waypoints, duration_s)? {
            // The climb off the platform, rest to rest, then the leg from the lift point.
            let mut t = Trajectory::build(&septic_law(cfg), &waypoints[..2], climb_s, 0.0, free)?;
            t.append(self.build_leg(id, &waypoints[1..], duration_s - climb_s, free)?)?;
            return Ok(t);
        }
        let n = waypoints.len();
        let dock = self.dock_time_s().min(0.5 * duration_s);
        let gated = id.leg == Leg::ToPickup
            && self
                .receives_at(id.uav)
                .is_some_and(|h| self.standoffs_ned[h].is_some());
        if cfg.law == TimeLaw::Septic {
            if self.is_relay_receiver_leg(id) && n >= 3 {
                return route_then_septic(cfg, waypoints, duration_s, &[dock], free);
            }
            if self.is_relay_giver_leg(id) && n >= 3 {
                let mut t = Trajectory::build(&septic_law(cfg), &waypoints[..2], dock, 0.0, free)?;
                t.append(Trajectory::build(
                    cfg,
                    &waypoints[1..],
                    duration_s - dock,
                    0.0,
                    free,
                )?)?;
                return Ok(t);
            }
            return Trajectory::build(cfg, waypoints, duration_s, 0.0, free);
        }
        let descent = usize::from(self.setup.planner.approach_height_m > 0.0);
        if self.is_relay_giver_leg(id) && n >= 3 {
            let mut t = Trajectory::build(&septic_law(cfg), &waypoints[..2], dock, 0.0, free)?;
            let rest = &waypoints[1..];
            let times = shares_of_last(cfg, rest, duration_s - dock, descent)?;
            t.append(route_then_septic(
                cfg,
                rest,
                duration_s - dock,
                &times,
                free,
            )?)?;
            return Ok(t);
        }
        let mut times = shares_of_last(cfg, waypoints, duration_s, descent + usize::from(gated))?;
        if self.is_relay_receiver_leg(id)
            && let Some(move_in) = times.last_mut()
        {
            *move_in = dock;
        }
        route_then_septic(cfg, waypoints, duration_s, &times, free)
    }

    /// Legs that share a handover's airspace are planned around the other UAV's fixed part of
    /// it, so that two independently planned paths do not cross where the handover timing
    /// puts both UAVs at once: the world with keep-out boxes (each the UAV radius twice over
    /// around the segment, so that the path, planned with the planner's clearance, passes the
    /// other UAV with room for both spheres and their tracking errors), or `None` when none
    /// is needed.
    /// * the receiver's first leg, around the giver's final approach (the vertical from its
    ///   approach point down to the handover point);
    /// * the giver's transport leg, around the receiver's final approach (down to its
    ///   standoff; its level move in ends at the giver's goal, so it cannot be kept out);
    /// * a relay giver's return leg, around where the receiver will be while the giver leaves:
    ///   its standoff, its move in, and its climb from the handover point;
    /// * a team member's legs to its slot and home, around the other members' verticals
    ///   there (columns, [`MissionPlanner::team_keep_out`]).
    fn keep_out(&self, id: LegId) -> Option<World> {
        let boxes = self.keep_out_boxes(id);
        if boxes.is_empty() {
            return None;
        }
        let (start, goal) = self.endpoints(id);
        // A box that would cover the leg's own start or goal (spheres too large for the
        // handover's spacing) is left out: the plan stays possible, and the safety monitor
        // judges the flight. The world's own obstacles and BVH are reused, not rebuilt.
        self.setup
            .world
            .with_obstacles(self.clear_of(boxes, &[start, goal]))
            .ok()
    }

    /// The keep-out boxes of leg `id` (see [`MissionPlanner::keep_out`]), all of them.
    fn keep_out_boxes(&self, id: LegId) -> Vec<Obstacle> {
        let up = DVec3::Z * self.setup.planner.approach_height_m;
        let mut boxes: Vec<(&str, DVec3, DVec3)> = Vec::new();
        if id.leg == Leg::ToPickup
            && let Some(h) = self.receives_at(id.uav)
        {
            let point = self.setup.handover.points_ned[h];
            boxes.push(("giver's final approach", point - up, point));
        }
        if id.leg == Leg::Transport
            && let Some(h) = self.gives_at(id.uav)
            && let Some(w) = self.standoffs_ned[h]
        {
            boxes.push(("receiver's final approach", w - up, w));
        }
        if id.leg == Leg::Return
            && let Some(h) = self.gives_at(id.uav)
            && self.setup.handover.mode == HandoverMode::Relay
        {
            let point = self.setup.handover.points_ned[h];
            if let Some(w) = self.standoffs_ned[h] {
                boxes.push(("receiver's standoff and move in", w, point));
            }
            boxes.push(("receiver's climb", point - up, point));
        }
        let r = DVec3::splat(2.0 * self.setup.uav_radius_m);
        boxes
            .into_iter()
            .map(|(name, a, b)| Obstacle::aabb(name, a.min(b) - r, a.max(b) + r))
            .chain(self.team_keep_out(id))
            .collect()
    }

    /// The obstacles of `extra` that leave every point of `points` the planner's clearance.
    fn clear_of(&self, extra: Vec<Obstacle>, points: &[DVec3]) -> Vec<Obstacle> {
        let bounds = *self.setup.world.bounds();
        let clearance = self.setup.planner.clearance_m;
        extra
            .into_iter()
            .filter(|o| {
                World::new(bounds, vec![o.clone()], Vec::new())
                    .is_ok_and(|alone| points.iter().all(|&p| alone.is_point_free(p, clearance)))
            })
            .collect()
    }

    /// The planning query of leg `id` exactly as [`MissionPlanner::plan_leg`] poses it to
    /// [`crate::plan::plan`]: the world it plans in (with the keep-out boxes of legs that
    /// share a handover's airspace, [`MissionPlanner::keep_out`]), start and goal, world NED [m]. For benchmarks that plan the
    /// mission's legs with another planner; the standoff move in and the exit move out are
    /// not planned and so not part of it.
    pub fn leg_query(&self, id: LegId) -> (World, DVec3, DVec3) {
        let (start, goal) = self.endpoints(id);
        let world = self
            .keep_out(id)
            .unwrap_or_else(|| self.setup.world.clone());
        let world = self.sling_world(id, &world).unwrap_or(world);
        (world, start, goal)
    }

    /// The random stream leg `id` plans on (of the scenario's seed): by the UAV's place in
    /// the mission's order (carriers first, then transits) and the leg's index in its task,
    /// so the same part of the mission plans the same whichever UAV flies it.
    pub fn leg_stream(&self, id: LegId) -> u64 {
        1000 + 3 * self.setup.roles.rank(id.uav) as u64 + id.leg.index() as u64
    }

    /// Plans one leg on its own random stream ([`Self::leg_stream`]).
    pub fn plan_leg(&self, id: LegId) -> Result<LegPlan, MissionError> {
        if self.is_team_transport(id) {
            return self.plan_team_transport(id);
        }
        let (start, goal) = self.endpoints(id);
        let mut rng = ChaCha8Rng::seed_from_u64(self.setup.seed);
        rng.set_stream(self.leg_stream(id));
        let keep_out = self.keep_out(id);
        let world = match &keep_out {
            Some(w) => w,
            None => &self.setup.world,
        };
        let sling = self.sling_world(id, world);
        let world = sling.as_ref().unwrap_or(world);
        let plan =
            crate::plan::plan(&self.setup.planner, world, start, goal, &mut rng).map_err(|e| {
                MissionError::Planning {
                    uav: self.setup.uavs[id.uav].name.clone(),
                    leg: id.leg.index(),
                    message: leg::plan_message(&e, &self.setup.planner),
                }
            })?;
        let plan = self.with_lift_off(id, self.with_move_out(id, self.with_move_in(id, plan)));
        Ok(self.with_team_climb(id, plan))
    }

    /// A relay giver's return leg starts with the level move out from the handover point to
    /// its exit (the planned path starts at the exit).
    fn with_move_out(&self, id: LegId, mut plan: LegPlan) -> LegPlan {
        if id.leg == Leg::Return
            && let Some(e) = self.exit_of(id.uav)
        {
            let h = self.setup.drop_of(id.uav);
            plan.waypoints_ned.insert(0, h);
            plan.length_m += h.distance(e);
        }
        plan
    }

    /// The leg plan of `plan`; a relay receiver's first leg gets its sideways move in from
    /// the standoff to its pickup point.
    fn with_move_in(&self, id: LegId, plan: crate::plan::Plan) -> LegPlan {
        let mut length_m = plan.length_m();
        let mut waypoints_ned = plan.waypoints_ned;
        if id.leg == Leg::ToPickup
            && let Some(h) = self.receives_at(id.uav)
            && let Some(w) = self.standoffs_ned[h]
        {
            let m = self.meeting_points_ned[h];
            waypoints_ned.push(m);
            length_m += w.distance(m);
        }
        LegPlan {
            id,
            length_m,
            iterations: plan.iterations,
            nodes: plan.nodes,
            tree_edges: plan.tree_edges,
            waypoints_ned,
        }
    }

    /// Times the planned legs (the report's route time split, pauses at take and put) and
    /// builds their trajectories. `plans` may come in any order. With a planner that plans
    /// in time (`planner.kind = "sipp"`), each leg is instead planned once more, in time, from
    /// its planned departure at the mean speed the route's split gives it (`timed.rs`).
    pub fn finish(&self, plans: Vec<LegPlan>) -> Result<MissionPlan, MissionError> {
        if self.setup.planner.kind.plans_in_time() {
            let speeds = self.route_split_speeds_m_s(&plans)?;
            self.time_legs(&speeds)
        } else {
            self.finish_in_space(plans)
        }
    }

    /// Plans every leg in canonical order and finishes (no timing).
    pub fn plan_all(&self) -> Result<MissionPlan, MissionError> {
        let plans = self
            .legs()
            .into_iter()
            .map(|id| self.plan_leg(id))
            .collect::<Result<Vec<_>, _>>()?;
        self.finish(plans)
    }
}

#[cfg(test)]
mod leg_plan_tests {
    use super::*;

    #[test]
    fn a_leg_plan_carries_the_planners_node_count_and_tree() {
        let setup = MissionSetup::paper();
        let planner = MissionPlanner::new(&setup).expect("paper setup is valid");
        let id = LegId {
            uav: 0,
            leg: Leg::ToPickup,
        };
        let leg = planner.plan_leg(id).expect("paper leg plans");
        let (start, goal) = planner.endpoints(id);
        let mut rng = ChaCha8Rng::seed_from_u64(setup.seed);
        rng.set_stream(1000);
        let direct =
            crate::plan::plan(&setup.planner, &setup.world, start, goal, &mut rng).expect("plans");
        assert_eq!(leg.nodes, direct.nodes);
        assert_eq!(leg.tree_edges, direct.tree_edges);
    }
}
