//! Replanning: the rest of a leg from where a holding UAV stands, around the static world and
//! the leg's keep-out boxes, checked in time against the movers and the other UAVs' committed
//! motions ([`SpaceTime`]) and re-timed by waiting where that clears it.

use super::*;
use crate::mission::setup::TRAFFIC_SEPARATION_MARGIN_M;
use crate::spacetime::{Conflict, Occupant, SpaceTime};

/// Paths tried for one replan: after a path whose timing conflicts, the next is planned
/// around the conflict's place (the mover's shape, or the other UAV's sphere, where it is at
/// the conflict's time) as well.
const MAX_CANDIDATES: usize = 6;

/// Longest wait at the start before a candidate path [s], and the step of the wait search.
const MAX_WAIT_S: f64 = 10.0;

/// How much farther than the traffic rules' separation a replan keeps another UAV [m]: the
/// trajectory's rounded corners and the tracking error.
const UAV_SLACK_M: f64 = 0.1;
const WAIT_STEP_S: f64 = 0.25;

impl MissionPlanner {
    /// [`MissionPlanner::replan`] as the reply a UAV takes.
    pub fn replan_reply(&self, request: &ReplanRequest) -> ReplanReply {
        match self.replan(request) {
            Ok(leg) => ReplanReply::NewLeg(Box::new(leg)),
            Err(e) => ReplanReply::Failed(e.to_string()),
        }
    }

    /// A new path for the rest of a leg, from where the UAV stands still (`request`), flown
    /// from rest at the average speed of the leg it replaces, departing at
    /// `request.depart_s`, whose timing is free of the movers (their motion laws) and of the
    /// other UAVs' committed motions (`request.others`): the path is planned around the static
    /// world and the leg's keep-out boxes, then checked in time
    /// ([`SpaceTime::trajectory_conflict`], clearance the planner's `clearance_m`, and the
    /// other UAV's radius for a UAV); where it conflicts, the earliest wait at the start (in
    /// steps of 0.25 s, up to 10 s) that clears it is put in front of it; if none does, the
    /// next candidate is planned around the place of the first conflict too (up to
    /// [`MAX_CANDIDATES`] paths). The random stream depends on the UAV, the leg and the
    /// attempt, so a replan is as reproducible as the first plan.
    pub fn replan(&self, request: &ReplanRequest) -> Result<LegTrajectory, MissionError> {
        let id = request.leg;
        let err = |message: String| MissionError::Planning {
            uav: self.setup.uavs[id.uav].name.clone(),
            leg: id.leg.index(),
            message: format!("replan {}: {message}", request.attempt + 1),
        };
        let (_, goal) = self.endpoints(id);
        let start = request.from_ned;
        let radius = self.setup.uav_radius_m;
        let margin = (self.setup.planner.clearance_m - radius).max(0.0);
        // Another UAV whose known motion covers where this one stands or its goal is left
        // out, as the first plan leaves out the keep-out boxes on its ends: the UAV's check of
        // the way judges the flight there. One that is kept is kept as far as the traffic
        // rules keep it (both spheres plus their margin, and some slack for the trajectory's
        // rounded corners), or as far as its distance to both ends allows: a path the UAV's
        // check of the way would hold on again is no way out of a hold.
        let grow = (TRAFFIC_SEPARATION_MARGIN_M + UAV_SLACK_M - margin).max(0.0);
        let others: Vec<Committed> = request
            .others
            .iter()
            .filter_map(|o| {
                // How far its reach may extend before it covers an end [m].
                let room = [start, goal]
                    .iter()
                    .flat_map(|&p| {
                        o.path
                            .chords(request.depart_s, request.depart_s + MAX_WAIT_S)
                            .into_iter()
                            .map(move |c| segment_distance(c.p0_ned, c.p1_ned, p) - c.err_m)
                    })
                    .fold(f64::INFINITY, f64::min)
                    - (radius + o.radius_m + margin);
                (room > 0.0).then(|| Committed {
                    radius_m: o.radius_m + grow.min(0.99 * room),
                    ..o.clone()
                })
            })
            .collect();
        let space = SpaceTime::new(&self.setup.world, margin)
            .without_statics()
            .with_committed(others);
        let keep_out = self.clear_of(self.keep_out_boxes(id), &[start, goal]);
        // The static world grown by the extra boxes (its BVH reused; the movers it keeps are
        // not seen by the planner's static queries).
        let world_with = |extra: &[Obstacle]| {
            self.setup
                .world
                .with_obstacles(extra.to_vec())
                .map_err(|e| err(e.to_string()))
        };
        let rng_for = || {
            let mut rng = ChaCha8Rng::seed_from_u64(self.setup.seed);
            rng.set_stream(
                REPLAN_STREAM
                    + 1000 * u64::from(request.attempt)
                    + 3 * self.setup.roles.rank(id.uav) as u64
                    + id.leg as u64,
            );
            rng
        };
        if self.setup.planner.kind.plans_in_time() {
            // Path and timing planned together: one search, its waits in the trajectory.
            let world = world_with(&keep_out)?;
            let stream = rng_for().get_stream();
            return self
                .leg_in_time(
                    id,
                    Some(start),
                    request.depart_s,
                    request.average_speed_m_s,
                    &space,
                    &world,
                    false,
                    stream,
                )
                .map(|timed| timed.leg)
                .map_err(err);
        }
        let clearance = self.setup.planner.clearance_m * 0.99;
        // Places of earlier candidates' conflicts, planned around by the next.
        let mut around: Vec<Obstacle> = Vec::new();
        let mut last_conflict = None;
        for _ in 0..MAX_CANDIDATES {
            let world = world_with(&[keep_out.as_slice(), around.as_slice()].concat())?;
            let plan = crate::plan::plan(&self.setup.planner, &world, start, goal, &mut rng_for())
                .map_err(|e| err(with_conflict(e.to_string(), last_conflict.as_ref(), self)))?;
            // The trajectory (its corners and the fixed move in to a platform) is checked as
            // the first plan's is, against the static world and the conflicts' places.
            let world = world_with(&around)?;
            let plan = self.with_move_in(id, plan);
            let duration_s = (plan.length_m / request.average_speed_m_s.max(0.1)).max(1.0);
            let free = |a: DVec3, b: DVec3| world.is_segment_free(a, b, clearance);
            // A replan starts where the UAV stands, past any move out.
            let trajectory = if self.is_relay_giver_leg(id) {
                Trajectory::build(
                    &self.setup.trajectory,
                    &plan.waypoints_ned,
                    duration_s,
                    0.0,
                    &free,
                )
            } else {
                self.build_leg(id, &plan.waypoints_ned, duration_s, &free)
            }
            .map_err(|e| err(e.to_string()))?;
            match earliest_departure(&space, &trajectory, start, request.depart_s, radius) {
                Ok(trajectory) => return Ok(LegTrajectory { plan, trajectory }),
                Err(conflict) => {
                    let place = self.conflict_place(&conflict, &space);
                    let place = self.clear_of(place.into_iter().collect(), &[start, goal]);
                    last_conflict = Some(conflict);
                    // Nothing new to plan around: the next candidate would be this one again.
                    if place.is_empty() || place.iter().all(|p| around.contains(p)) {
                        break;
                    }
                    around.extend(place);
                }
            }
        }
        Err(err(with_conflict(
            "every path conflicts in time".into(),
            last_conflict.as_ref(),
            self,
        )))
    }

    /// What a conflict was with, where it was then: a mover's shape at the conflict's time,
    /// or another UAV's sphere as the replan keeps it (a box its grown radius wide) there.
    fn conflict_place(&self, c: &Conflict, space: &SpaceTime<'_>) -> Option<Obstacle> {
        match c.with {
            Occupant::Mover(i) => {
                let mut o = self.setup.world.moving()[i].obstacle_at(c.time_s);
                o.name = format!("{} (at {:.2} s)", o.name, c.time_s);
                Some(o)
            }
            Occupant::Uav(j) => space.committed().iter().find(|o| o.uav == j).map(|o| {
                let p = o.path.at(c.time_s);
                let half = DVec3::splat(o.radius_m);
                Obstacle::aabb(
                    format!("uav {j} (at {:.2} s)", c.time_s),
                    p - half,
                    p + half,
                )
            }),
            Occupant::Static => None,
        }
    }
}

/// `trajectory` (leg-local, from rest at `start`) departing at `depart_s`, after the earliest
/// wait at `start` (0, 0.25 s, …, 10 s) whose standing and flight are free in `space`; or the
/// conflict of flying at once.
fn earliest_departure(
    space: &SpaceTime<'_>,
    trajectory: &Trajectory,
    start: DVec3,
    depart_s: f64,
    radius_m: f64,
) -> Result<Trajectory, Conflict> {
    let Some(first) = space.trajectory_conflict(trajectory, depart_s, radius_m) else {
        return Ok(trajectory.clone());
    };
    let waits = (MAX_WAIT_S / WAIT_STEP_S).round() as usize;
    for k in 1..=waits {
        let wait = k as f64 * WAIT_STEP_S;
        // Standing longer only adds to the stand: once it conflicts, no longer wait helps.
        if space
            .segment_conflict(start, depart_s, start, depart_s + wait, radius_m)
            .is_some()
        {
            break;
        }
        if space
            .trajectory_conflict(trajectory, depart_s + wait, radius_m)
            .is_none()
        {
            let mut waited = Trajectory::hold(start, trajectory.start_time_s(), wait);
            if waited.append(trajectory.clone()).is_ok() {
                return Ok(waited);
            }
        }
    }
    Err(first)
}

/// Distance [m] from `p` to the segment `a`–`b`.
fn segment_distance(a: DVec3, b: DVec3, p: DVec3) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let s = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * s)
}

/// `message`, followed by the last conflict's time, place and what it was with.
fn with_conflict(message: String, c: Option<&Conflict>, planner: &MissionPlanner) -> String {
    let Some(c) = c else { return message };
    let with = match c.with {
        Occupant::Mover(i) => format!("mover \"{}\"", planner.setup.world.moving()[i].name),
        Occupant::Uav(j) => planner.setup.uavs[j].name.clone(),
        Occupant::Static => "a static obstacle".into(),
    };
    let p = c.position_ned;
    format!(
        "{message} (last: {with} at {:.2} s, NED ({:.2}, {:.2}, {:.2}) m)",
        c.time_s, p.x, p.y, p.z
    )
}

#[cfg(test)]
#[path = "replan_tests.rs"]
mod tests;
