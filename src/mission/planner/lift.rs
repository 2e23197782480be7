//! A carrier's lift-off: a transport leg that starts on a platform climbs straight up first.
//!
//! The payload's weight comes onto the UAV as it climbs off its platform (or all at once as it
//! drags the payload over the platform's edge), and the report's PD sags under it for a few
//! seconds (0.36–0.39 m at the default gains) until the estimator has the mass. A path that
//! leaves the platform sideways runs past the platform's edge at the planner's clearance
//! while the UAV sags: on `relay.toml --seed 561169683` uav1's 0.2 m sphere went 7 cm into
//! block 7 (its pickup platform) for 1.1 s. So the leg starts with the vertical climb to the
//! point `planner.approach_height_m` above the grip point, the same vertical the UAV (or the
//! giver, at a relay handover) came down, which planning checked free; the sag then happens
//! along the climb, and the planned path starts at the top of it.

use super::*;

impl MissionPlanner {
    /// Where UAV `id.uav` grips the payload: the pickup (the first carrier) or the
    /// receiver's meeting point (the end of its first leg, the start of its transport).
    pub(super) fn grip_point(&self, id: LegId) -> DVec3 {
        match self.receives_at(id.uav) {
            None => self.setup.pickup_ned,
            Some(h) => self.meeting_points_ned[h],
        }
    }

    /// The top of the lift-off climb of leg `id`, world NED [m]: `approach_height_m` above
    /// the grip point, for a transport leg that starts on a platform (the first carrier's pickup, a relay
    /// receiver's handover point; a mid-air receiver grips in the air). `None` for other legs
    /// or with `approach_height_m = 0` (no checked vertical to climb).
    pub(super) fn lift_point(&self, id: LegId) -> Option<DVec3> {
        let height_m = self.setup.planner.approach_height_m;
        let on_platform =
            self.receives_at(id.uav).is_none() || self.setup.handover.mode == HandoverMode::Relay;
        (id.leg == Leg::Transport && height_m > 0.0 && on_platform)
            .then(|| self.grip_point(id) - DVec3::Z * height_m)
    }

    /// `plan` (planned from the lift point) with the climb from the grip point in front.
    pub(super) fn with_lift_off(&self, id: LegId, mut plan: LegPlan) -> LegPlan {
        if let Some(lift) = self.lift_point(id) {
            let grip = self.grip_point(id);
            plan.waypoints_ned.insert(0, grip);
            plan.length_m += grip.distance(lift);
        }
        plan
    }

    /// The climb's share of `duration_s` when `waypoints` start with leg `id`'s lift-off (the
    /// configured split's share of the first segment) [s]; `None` when they do not (another
    /// leg, or a replan, which starts where the UAV stands).
    pub(super) fn lift_off_share_s(
        &self,
        id: LegId,
        waypoints: &[DVec3],
        duration_s: f64,
    ) -> Result<Option<f64>, TrajectoryError> {
        let starts_with_climb = self.lift_point(id).is_some_and(|lift| {
            waypoints.len() >= 3 && waypoints[0] == self.grip_point(id) && waypoints[1] == lift
        });
        if !starts_with_climb {
            return Ok(None);
        }
        let shares = split_durations(waypoints, duration_s, self.setup.trajectory.split)?;
        Ok(shares.first().copied())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn transport(uav: usize) -> LegId {
        LegId {
            uav,
            leg: Leg::Transport,
        }
    }

    #[test]
    fn a_transport_leg_from_a_platform_starts_straight_up_to_the_approach_height() {
        let setup = MissionSetup::paper();
        let planner = MissionPlanner::new(&setup).expect("paper setup is valid");
        let up = DVec3::Z * setup.planner.approach_height_m;
        for uav in 0..2 {
            let plan = planner.plan_leg(transport(uav)).expect("plans");
            let grip = planner.grip_point(transport(uav));
            assert_eq!(plan.waypoints_ned[0], grip, "uav {uav} starts at its grip");
            assert_eq!(plan.waypoints_ned[1], grip - up, "uav {uav} climbs first");
            assert_eq!(planner.endpoints(transport(uav)).0, grip - up);
        }
        // The leg's reference climbs along the vertical and stops at its top.
        let plan = planner.plan_all().expect("plans");
        let leg = &plan.legs[0][1];
        let t0 = leg.trajectory.start_time_s();
        let grip = planner.grip_point(transport(0));
        let share = planner
            .lift_off_share_s(transport(0), &leg.plan.waypoints_ned, leg.duration_s())
            .expect("split")
            .expect("a climb");
        for i in 0..=100 {
            let t = t0 + share * f64::from(i) / 100.0;
            let p = leg.trajectory.at(t).position_ned;
            let level = DVec3::new(p.x - grip.x, p.y - grip.y, 0.0).length();
            assert!(level < 1e-9, "{level} m off the vertical at {t} s");
        }
        let top = leg.trajectory.at(t0 + share);
        assert!(top.position_ned.distance(grip - up) < 1e-9);
        assert!(top.velocity_ned.length() < 1e-9, "the climb ends at rest");
    }

    #[test]
    fn other_legs_a_mid_air_receiver_and_a_zero_approach_height_get_no_climb() {
        let mut setup = MissionSetup::paper();
        let planner = MissionPlanner::new(&setup).expect("paper setup is valid");
        assert!(
            planner
                .lift_point(LegId {
                    uav: 0,
                    leg: Leg::ToPickup
                })
                .is_none()
        );
        assert!(
            planner
                .lift_point(LegId {
                    uav: 1,
                    leg: Leg::Return
                })
                .is_none()
        );
        setup.handover.mode = HandoverMode::MidAir;
        let mid_air = MissionPlanner::new(&setup).expect("mid-air setup is valid");
        assert!(
            mid_air.lift_point(transport(0)).is_some(),
            "uav 0 grips on the pickup platform"
        );
        assert!(
            mid_air.lift_point(transport(1)).is_none(),
            "the receiver grips in the air"
        );
        setup.handover.mode = HandoverMode::Relay;
        setup.planner.approach_height_m = 0.0;
        let flat = MissionPlanner::new(&setup).expect("valid");
        assert!(flat.lift_point(transport(0)).is_none());
    }
}
