//! Timing the planned paths in space ([`MissionPlanner::finish_in_space`]): each UAV's legs
//! from its task, a carrier's by the report's route split, a transit's at the trajectory's
//! limits.

use super::*;

impl MissionPlanner {
    /// [`MissionPlanner::finish`] in space only: the planned paths timed by the route split
    /// (a transit: at the trajectory's limits, [`MissionPlanner::transit_leg`]).
    pub fn finish_in_space(&self, mut plans: Vec<LegPlan>) -> Result<MissionPlan, MissionError> {
        plans.sort_by_key(|p| p.id);
        let n = self.setup.uavs.len();
        let expected = self.legs();
        if plans.len() != expected.len() || plans.iter().zip(&expected).any(|(p, &e)| p.id != e) {
            return Err(MissionError::InvalidConfig {
                field: "planning",
                problem: format!(
                    "expected the {} legs of the {n} UAVs' tasks exactly once, got {} plans",
                    expected.len(),
                    plans.len()
                ),
            });
        }
        let world = &self.setup.world;
        // A hair under the planner's clearance, so a segment the planner accepted at exactly
        // its clearance is not refused by rounding.
        let clearance = self.setup.planner.clearance_m * 0.99;
        let free = |a: DVec3, b: DVec3| world.is_segment_free(a, b, clearance);
        let cfg = &self.setup.trajectory;
        let traj_err = |uav: usize, leg: usize| {
            let name = self.setup.uavs[uav].name.clone();
            move |e: crate::trajectory::TrajectoryError| MissionError::Trajectory {
                uav: name,
                leg,
                message: e.to_string(),
            }
        };
        let mut legs = Vec::with_capacity(n);
        let mut route_starts_s = Vec::with_capacity(n);
        let mut it = plans.into_iter();
        for uav in 0..n {
            let kinds = self.setup.roles.legs(uav);
            let own: Vec<LegPlan> = kinds.iter().filter_map(|_| it.next()).collect();
            let team_member = self.setup.roles.team_seat(uav).is_some();
            if self.setup.roles.transit(uav).is_some() || team_member {
                // A transit, or a team member: its legs at the trajectory's limits (a
                // member's transport leg at the team's: `team.rs`).
                let mut built = Vec::with_capacity(own.len());
                for plan in own {
                    let trajectory = if plan.id.leg == Leg::Transport {
                        self.team_transport_leg(plan.id, &plan.waypoints_ned)
                    } else {
                        self.transit_leg(&plan.waypoints_ned, &free)
                    }
                    .map_err(traj_err(uav, plan.id.leg.index()))?;
                    built.push(LegTrajectory { plan, trajectory });
                }
                // Each leg after the one before (a member's waits at its slots aside).
                let starts = built
                    .iter()
                    .scan(0.0, |t, l: &LegTrajectory| {
                        let start = *t;
                        *t += l.trajectory.duration_s();
                        Some(start)
                    })
                    .collect();
                route_starts_s.push(starts);
                legs.push(built);
                continue;
            }
            let paths: Vec<Vec<DVec3>> = own.iter().map(|p| p.waypoints_ned.clone()).collect();
            let route =
                Trajectory::build_route(cfg, &paths, 0.0, &free).map_err(traj_err(uav, 0))?;
            route_starts_s.push(
                kinds
                    .iter()
                    .map(|l| route.legs[l.index()].start_time_s)
                    .collect(),
            );
            let mut built = Vec::with_capacity(kinds.len());
            for (&leg, plan) in kinds.iter().zip(own) {
                let timing = route.legs[leg.index()];
                let duration = timing.arrival_time_s - timing.start_time_s;
                let trajectory = self
                    .build_leg(LegId { uav, leg }, &plan.waypoints_ned, duration, &free)
                    .map_err(traj_err(uav, leg.index()))?;
                built.push(LegTrajectory { plan, trajectory });
            }
            legs.push(built);
        }
        Ok(MissionPlan {
            legs,
            route_starts_s,
            meeting_points_ned: self.meeting_points_ned.clone(),
            departures_s: None,
        })
    }

    /// A transit's trajectory along `waypoints`, flown as fast as the trajectory's speed and
    /// acceleration limits let each segment rest to rest (the septic law's shortest durations;
    /// a law that does not stop at waypoints gets their sum): leg-local time from 0.
    fn transit_leg(
        &self,
        waypoints: &[DVec3],
        free: &dyn Fn(DVec3, DVec3) -> bool,
    ) -> Result<Trajectory, TrajectoryError> {
        let cfg = &self.setup.trajectory;
        let zeros = vec![0.0; waypoints.len().saturating_sub(1)];
        let shortest =
            crate::trajectory::timing::stretch_septic_durations(waypoints, &zeros, &cfg.limits());
        if cfg.law == TimeLaw::Septic {
            crate::trajectory::septic::check_segments(waypoints, free)?;
            return Trajectory::septic(waypoints, &shortest, 0.0);
        }
        Trajectory::build(cfg, waypoints, shortest.iter().sum(), 0.0, free)
    }
}
