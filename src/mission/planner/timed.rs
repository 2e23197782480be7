//! Legs planned in time (`planner.kind = "sipp"`, issue 33): each leg's path and timing
//! planned together from its planned departure against the movers ([`plan_in_time`]), each
//! segment flown rest to rest with the septic law at the first plan's mean speed of that leg
//! (the law and timing the planner checked), waits where the movers need them; and each
//! receiver's departure chosen so that the plan brings it to its standoff when its giver's
//! plan brings the payload to the handover point.

use super::*;
use crate::plan::{TimedPlan, TimedQuery, plan_in_time};
use crate::spacetime::SpaceTime;
use crate::trajectory::timing::stretch_septic_durations;

/// Rounds of the receiver's departure search (each plans its first leg once more).
const DEPARTURE_ROUNDS: usize = 6;

/// A leg planned in time, with the departure it was planned from.
pub(super) struct TimedLeg {
    pub leg: LegTrajectory,
    /// When the leg starts (world time, a whole tick for a receiver's first leg) [s].
    pub depart_s: f64,
}

impl MissionPlanner {
    /// The margin of the planner's clearance beyond the UAV's sphere [m].
    pub(super) fn time_margin_m(&self) -> f64 {
        (self.setup.planner.clearance_m - self.setup.uav_radius_m).max(0.0)
    }

    /// The mean speed [m/s] the route split gives each leg of `plans` (`[uav][leg]`, any
    /// order in): the leg's length over its share of `trajectory.total_time_s` less the
    /// pauses, split as configured over the UAV's whole route (no trajectory is built, so no
    /// law's stretch to the limits is in it).
    pub fn route_split_speeds_m_s(&self, plans: &[LegPlan]) -> Result<Vec<[f64; 3]>, MissionError> {
        let cfg = &self.setup.trajectory;
        let motion_s = cfg.total_time_s - 2.0 * cfg.pause_s;
        let mut out = Vec::with_capacity(self.setup.uavs.len());
        for uav in 0..self.setup.uavs.len() {
            let leg_of = |leg: Leg| {
                plans
                    .iter()
                    .find(|p| p.id == LegId { uav, leg })
                    .ok_or_else(|| MissionError::InvalidConfig {
                        field: "planning",
                        problem: format!("no plan for leg {} of UAV {uav}", leg.index()),
                    })
            };
            let legs = [
                leg_of(Leg::ToPickup)?,
                leg_of(Leg::Transport)?,
                leg_of(Leg::Return)?,
            ];
            let mut route: Vec<DVec3> = Vec::new();
            for l in &legs {
                let skip = usize::from(!route.is_empty());
                route.extend(l.waypoints_ned.iter().skip(skip));
            }
            let shares = split_durations(&route, motion_s, cfg.split).map_err(|e| {
                MissionError::Trajectory {
                    uav: self.setup.uavs[uav].name.clone(),
                    leg: 0,
                    message: e.to_string(),
                }
            })?;
            let mut first = 0;
            let mut speeds = [0.0; 3];
            for (i, l) in legs.iter().enumerate() {
                let n = l.waypoints_ned.len().saturating_sub(1);
                let leg_s: f64 = shares[first..first + n].iter().sum();
                first += n;
                speeds[i] = l.length_m / leg_s.max(1e-9);
            }
            out.push(speeds);
        }
        Ok(out)
    }

    /// The first plan's legs planned in time (see the module), each at the mean speed
    /// `speeds_m_s[uav][leg]` ([`MissionPlanner::route_split_speeds_m_s`]).
    pub(super) fn time_legs(&self, speeds_m_s: &[[f64; 3]]) -> Result<MissionPlan, MissionError> {
        let space = SpaceTime::new(&self.setup.world, self.time_margin_m()).without_statics();
        let pause = self.setup.trajectory.pause_s;
        let n = self.setup.uavs.len();
        let mut legs: Vec<Option<Vec<LegTrajectory>>> = vec![None; n];
        let mut departures: Vec<Vec<f64>> = vec![Vec::new(); n];
        // In carrying order: a giver is planned before its receiver, whose timing follows it.
        for &uav in self.setup.roles.carrying_order() {
            let rank = self.setup.roles.rank(uav) as u64;
            let speed = |leg: Leg| speeds_m_s[uav][leg.index()];
            let plan = |leg: Leg, depart_s: f64, fold: bool| {
                let id = LegId { uav, leg };
                let (world, _, _) = self.leg_query(id);
                let stream = TIMED_STREAM + 3 * rank + leg.index() as u64;
                self.leg_in_time(id, None, depart_s, speed(leg), &space, &world, fold, stream)
                    .map_err(|message| self.planning_error(id, message))
            };
            // When the giver's plan reaches the handover point.
            let giver_arrival_s = self.setup.roles.giver_of(uav).map(|g| {
                let giver = legs[g]
                    .as_ref()
                    .expect("a giver is planned before its receiver");
                departures[g][1] + giver[1].duration_s()
            });
            let first = match giver_arrival_s {
                None => plan(Leg::ToPickup, 0.0, false)?,
                Some(arrival_s) => {
                    self.receiver_first_leg(arrival_s, &mut |d| plan(Leg::ToPickup, d, true))?
                }
            };
            // A receiver takes the payload once its giver has put it down and left (relay)
            // or met it (mid-air): its transport cannot start before.
            let mut taken_s = first.depart_s + first.leg.duration_s();
            if let Some(giver_arrival_s) = giver_arrival_s {
                let handover_s = match self.setup.handover.mode {
                    HandoverMode::Relay => pause + 2.0 * self.dock_time_s(),
                    HandoverMode::MidAir => 0.0,
                };
                taken_s = taken_s.max(giver_arrival_s + handover_s);
            }
            let transport = plan(Leg::Transport, taken_s + pause, false)?;
            let back = plan(
                Leg::Return,
                transport.depart_s + transport.leg.duration_s() + pause,
                false,
            )?;
            departures[uav] = vec![first.depart_s, transport.depart_s, back.depart_s];
            legs[uav] = Some(vec![first.leg, transport.leg, back.leg]);
        }
        let legs: Vec<Vec<LegTrajectory>> = legs
            .into_iter()
            .map(|l| l.expect("every UAV has a place in the carrying order"))
            .collect();
        let route_starts_s = departures
            .iter()
            .map(|d| d.iter().map(|s| s - d[0]).collect())
            .collect();
        Ok(MissionPlan {
            legs,
            route_starts_s,
            meeting_points_ned: self.meeting_points_ned.clone(),
            departures_s: Some(departures),
        })
    }

    /// Leg `id` planned in time from `depart_s` at `speed_m_s` mean, exactly as
    /// [`MissionPlanner::finish`] plans it for a departure (a receiver's first leg: one round
    /// of its departure search): for benchmarks, which time each call.
    pub fn plan_leg_in_time(
        &self,
        id: LegId,
        depart_s: f64,
        speed_m_s: f64,
    ) -> Result<LegTrajectory, MissionError> {
        let space = SpaceTime::new(&self.setup.world, self.time_margin_m()).without_statics();
        let (world, _, _) = self.leg_query(id);
        let fold = id.leg == Leg::ToPickup && self.receives_at(id.uav).is_some();
        let stream =
            TIMED_STREAM + 3 * self.setup.roles.rank(id.uav) as u64 + id.leg.index() as u64;
        self.leg_in_time(id, None, depart_s, speed_m_s, &space, &world, fold, stream)
            .map(|timed| timed.leg)
            .map_err(|message| self.planning_error(id, message))
    }

    /// A receiver's first leg, departing so that it reaches its standoff (relay: where its
    /// move in starts; mid-air: its meeting point) when its giver reaches the handover point:
    /// from the giver's arrival, each
    /// round moves the departure by how early or late the last timed plan arrived, to a whole
    /// tick, until it is within a tick or stops moving; the last plan is kept (a departure
    /// before 0 is 0: the receiver then arrives late).
    fn receiver_first_leg(
        &self,
        giver_arrival_s: f64,
        plan: &mut dyn FnMut(f64) -> Result<TimedLeg, MissionError>,
    ) -> Result<TimedLeg, MissionError> {
        let tick = self.setup.lockstep_s;
        let on_tick = |t: f64| (t.max(0.0) / tick - 1e-9).ceil() * tick;
        // Where the coordinator's arrive-together rule has it be when the giver arrives:
        // relay, at its standoff (the move in waits for the giver to leave); mid-air, at its
        // meeting point.
        let reach_s = |l: &LegTrajectory| match self.setup.handover.mode {
            HandoverMode::Relay => l.final_approach_start_s(),
            HandoverMode::MidAir => l.duration_s(),
        };
        // The first guess: leave when the giver arrives; the next round corrects by the timed
        // plan's own lateness, and so on.
        let mut depart = on_tick(giver_arrival_s);
        let mut leg = plan(depart)?;
        for _ in 1..DEPARTURE_ROUNDS {
            let late_s = leg.depart_s + reach_s(&leg.leg) - giver_arrival_s;
            let next = on_tick(depart - late_s);
            if late_s.abs() <= tick || next == depart {
                break;
            }
            depart = next;
            leg = plan(depart)?;
        }
        Ok(leg)
    }

    /// Plans leg `id` in time from `depart_s`: from where a replanning UAV stands (`from`)
    /// or from the leg's start with its fixed prefix (a carrier's climb off its platform, a
    /// relay giver's move out), around `world`'s statics and `space`'s movers and UAVs, each
    /// segment septic rest to rest at `speed_m_s` mean (stretched to the limits); a
    /// receiver's move in after it (relay: [`MissionPlanner::dock_time_s`]). The whole leg is
    /// checked in `space` from its departure once more. `fold_start_wait`: a wait at the
    /// first point becomes a later departure (on a whole tick; the rest stays a hold), so a
    /// receiver waits parked on its pad. `stream`: the random stream of the roadmap.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn leg_in_time(
        &self,
        id: LegId,
        from: Option<DVec3>,
        depart_s: f64,
        speed_m_s: f64,
        space: &SpaceTime<'_>,
        world: &World,
        fold_start_wait: bool,
        stream: u64,
    ) -> Result<TimedLeg, String> {
        let (leg_start, goal) = self.endpoints(id);
        let (head, start) = match from {
            Some(p) => (Vec::new(), p),
            None => (self.fixed_prefix(id), leg_start),
        };
        let limits = self.setup.trajectory.limits();
        let speed = speed_m_s.max(0.1);
        let segment_time = |a: DVec3, b: DVec3| {
            stretch_septic_durations(&[a, b], &[a.distance(b) / speed], &limits)[0]
        };
        let mut rng = ChaCha8Rng::seed_from_u64(self.setup.seed);
        rng.set_stream(stream);
        let query = TimedQuery {
            head_ned: &head,
            start_ned: start,
            goal_ned: goal,
            depart_s,
            radius_m: self.setup.uav_radius_m,
            segment_time: &segment_time,
        };
        let mut timed: TimedPlan =
            plan_in_time(&self.setup.planner, world, space, &query, &mut rng)
                .map_err(|e| leg::plan_message(&e, &self.setup.planner))?;
        if fold_start_wait && let Some(w) = timed.waits_s.first_mut() {
            let tick = self.setup.lockstep_s;
            let later = ((timed.depart_s + *w) / tick + 1e-9).floor() * tick;
            if later > timed.depart_s {
                *w -= later - timed.depart_s;
                *w = w.max(0.0);
                timed.depart_s = later;
            }
        }
        let mut trajectory = timed.trajectory(0.0).map_err(|e| e.to_string())?;
        let mut waypoints_ned = timed.waypoints_ned.clone();
        let mut length_m = timed.length_m();
        if id.leg == Leg::ToPickup
            && let Some(h) = self.receives_at(id.uav)
            && let Some(w) = self.standoffs_ned[h]
        {
            let m = self.meeting_points_ned[h];
            let move_in_s = match self.setup.handover.mode {
                HandoverMode::Relay => self.dock_time_s(),
                HandoverMode::MidAir => segment_time(w, m),
            };
            trajectory
                .append(Trajectory::septic(&[w, m], &[move_in_s], 0.0).map_err(|e| e.to_string())?)
                .map_err(|e| e.to_string())?;
            waypoints_ned.push(m);
            length_m += w.distance(m);
        }
        if let Some(c) =
            space.trajectory_conflict(&trajectory, timed.depart_s, self.setup.uav_radius_m)
        {
            return Err(format!(
                "the leg's planned timing meets {:?} at {:.2} s",
                c.with, c.time_s
            ));
        }
        Ok(TimedLeg {
            depart_s: timed.depart_s,
            leg: LegTrajectory {
                plan: LegPlan {
                    id,
                    length_m,
                    iterations: timed.iterations,
                    nodes: timed.nodes,
                    tree_edges: timed.tree_edges,
                    waypoints_ned,
                },
                trajectory,
            },
        })
    }

    /// The points a leg flies before its planned path: a carrier's grip point below its lift
    /// point, a relay giver's drop point before its exit.
    fn fixed_prefix(&self, id: LegId) -> Vec<DVec3> {
        if self.lift_point(id).is_some() {
            vec![self.grip_point(id)]
        } else if id.leg == Leg::Return && self.exit_of(id.uav).is_some() {
            vec![self.setup.drop_of(id.uav)]
        } else {
            Vec::new()
        }
    }

    fn planning_error(&self, id: LegId, message: String) -> MissionError {
        MissionError::Planning {
            uav: self.setup.uavs[id.uav].name.clone(),
            leg: id.leg.index(),
            message,
        }
    }
}

/// First random stream of legs planned in time (space plans use 1000 + 3·uav + leg, replans
/// 100000 + …).
const TIMED_STREAM: u64 = 200_000;

#[cfg(test)]
#[path = "timed_tests.rs"]
mod tests;
