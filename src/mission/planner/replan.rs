//! Replanning: the rest of a leg from where a holding UAV stands, around the static world, the
//! leg's keep-out boxes and where the movers and the other UAVs will be.

use super::*;

impl MissionPlanner {
    /// [`MissionPlanner::replan`] as the reply a UAV takes.
    pub fn replan_reply(&self, request: &ReplanRequest) -> ReplanReply {
        match self.replan(request) {
            Ok(leg) => ReplanReply::NewLeg(Box::new(leg)),
            Err(e) => ReplanReply::Failed(e.to_string()),
        }
    }

    /// A new path for the rest of a leg, from where the UAV stands still (`request`), around
    /// the static world and the obstacles the request names (where the movers will be),
    /// flown from rest at the average speed of the leg it replaces. The random stream depends
    /// on the UAV, the leg and the attempt, so a replan is as reproducible as the first plan.
    pub fn replan(&self, request: &ReplanRequest) -> Result<LegTrajectory, MissionError> {
        let id = request.leg;
        let err = |message: String| MissionError::Planning {
            uav: self.setup.uavs[id.uav].name.clone(),
            leg: id.leg.index(),
            message: format!("replan {}: {message}", request.attempt + 1),
        };
        let (_, goal) = self.endpoints(id);
        let start = request.from_ned;
        // Around the static world, the leg's keep-out boxes and where the movers and the
        // other UAVs will be; first over the whole of the request's window (a path clear of
        // a patrol's whole sweep need not be timed against it), then over the near part
        // alone. A keep-out box or a place of the request that covers where the UAV stands
        // or its goal is left out, as the first plan leaves out the boxes on its ends: the
        // UAV's check of the way judges the flight there.
        let request_near = self.clear_of(request.avoid.clone(), &[start, goal]);
        let mut near = self.clear_of(self.keep_out_boxes(id), &[start, goal]);
        near.extend(request_near.iter().cloned());
        let later = self.clear_of(request.avoid_later.clone(), &[start, goal]);
        // The static world grown by the extra boxes (its BVH reused; the movers it keeps are
        // not seen by the planner's static queries).
        let world_with = |extra: &[Obstacle]| {
            self.setup
                .world
                .with_obstacles(extra.to_vec())
                .map_err(|e| err(e.to_string()))
        };
        let plan_in = |world: &World| {
            let mut rng = ChaCha8Rng::seed_from_u64(self.setup.seed);
            rng.set_stream(
                REPLAN_STREAM
                    + 1000 * u64::from(request.attempt)
                    + 3 * id.uav as u64
                    + id.leg as u64,
            );
            crate::plan::plan(&self.setup.planner, world, start, goal, &mut rng)
        };
        let whole: Vec<Obstacle> = near.iter().chain(&later).cloned().collect();
        let world = world_with(&whole)?;
        let plan = match plan_in(&world) {
            Ok(plan) => plan,
            Err(_) if !later.is_empty() => {
                plan_in(&world_with(&near)?).map_err(|e| err(e.to_string()))?
            }
            Err(e) => return Err(err(e.to_string())),
        };
        // The trajectory (its corners and the fixed move in to a platform) is checked as the
        // first plan's is, against the static world, and against the request's near places.
        let world = world_with(&request_near)?;
        let plan = self.with_move_in(id, plan);
        let duration_s = (plan.length_m / request.average_speed_m_s.max(0.1)).max(1.0);
        let clearance = self.setup.planner.clearance_m * 0.99;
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
        Ok(LegTrajectory { plan, trajectory })
    }
}
