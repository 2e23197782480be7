//! First plans placed in time: each leg checked against the movers (their motion laws) at the
//! departure the plan itself gives it, with [`SpaceTime`].
//!
//! The first plans are made around the static world only (a mover is judged in flight, by
//! the UAV's hold and replan); this says where a first plan's own timing would meet a mover,
//! so a user (and issue 33's planner) can see it before the flight.

use super::*;
use crate::spacetime::{Conflict, SpaceTime};

/// A leg of a first plan whose planned timing meets a mover.
#[derive(Debug, Clone, PartialEq)]
pub struct LegConflict {
    /// Which leg.
    pub id: LegId,
    /// The planned departure it was checked from [s].
    pub departure_s: f64,
    /// The first conflict: when, where, with which mover.
    pub conflict: Conflict,
}

impl MissionPlanner {
    /// When each leg departs by the plan's own timing (`[uav][leg]`, world time [s]): the
    /// first carrier's route from 0, each receiver's route shifted so that its first leg ends
    /// when its giver's transport leg does (the arrive-together rule, without the
    /// coordinator's corrections in flight, its relay standby or the holds).
    /// A plan made in time keeps the departures it was planned from.
    pub fn planned_departures_s(&self, plan: &MissionPlan) -> Vec<Vec<f64>> {
        if let Some(d) = &plan.departures_s {
            return d.clone();
        }
        // A transit departs after its window opens; the carriers in carrying order, so that
        // each giver's departures are known before its receiver's.
        let mut out: Vec<Vec<f64>> = (0..plan.legs.len())
            .map(|uav| {
                let after_s = self
                    .setup
                    .roles
                    .transit(uav)
                    .map_or(0.0, |t| t.depart_after_s);
                plan.route_starts_s[uav]
                    .iter()
                    .map(|s| s + after_s)
                    .collect()
            })
            .collect();
        for &uav in self.setup.roles.carrying_order() {
            let starts = &plan.route_starts_s[uav];
            let shift = match self.setup.roles.giver_of(uav) {
                Some(giver) => {
                    let giver_arrival =
                        out[giver][Leg::Transport.index()] + plan.legs[giver][1].duration_s();
                    let own_arrival = starts[0] + plan.legs[uav][0].duration_s();
                    giver_arrival - own_arrival
                }
                None => 0.0,
            };
            out[uav] = starts.iter().map(|s| s + shift).collect();
        }
        out
    }

    /// Every leg of `plan` whose trajectory, flown from its planned departure
    /// ([`MissionPlanner::planned_departures_s`]), comes within the planner's clearance of a
    /// mover, with the first conflict (conservative: see [`SpaceTime`]). Empty without movers.
    pub fn first_plan_conflicts(&self, plan: &MissionPlan) -> Vec<LegConflict> {
        let world = &self.setup.world;
        if world.moving().is_empty() {
            return Vec::new();
        }
        let radius = self.setup.uav_radius_m;
        let space = SpaceTime::new(world, (self.setup.planner.clearance_m - radius).max(0.0))
            .without_statics();
        let departures = self.planned_departures_s(plan);
        let mut out = Vec::new();
        for (uav, legs) in plan.legs.iter().enumerate() {
            for &leg in self.setup.roles.legs(uav) {
                let departure_s = departures[uav][leg.index()];
                let trajectory = &legs[leg.index()].trajectory;
                if let Some(conflict) = space.trajectory_conflict(trajectory, departure_s, radius) {
                    out.push(LegConflict {
                        id: LegId { uav, leg },
                        departure_s,
                        conflict,
                    });
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spacetime::Occupant;
    use crate::world::{Motion, MovingObstacle, Shape};

    /// A box crossing UAV 0's first leg where and when its planned timing puts the UAV
    /// mid-leg: that leg, and only legs the box really meets, are reported, at the crossing.
    #[test]
    fn a_first_leg_crossed_by_a_mover_at_its_planned_time_is_reported() {
        let setup = MissionSetup::paper();
        let planner = MissionPlanner::new(&setup).expect("planner");
        let plan = planner.plan_all().expect("plans");
        assert!(planner.first_plan_conflicts(&plan).is_empty(), "no movers");
        let departures = planner.planned_departures_s(&plan);
        assert_eq!(departures[0][0], 0.0);
        let leg0 = &plan.legs[0][0].trajectory;
        // Where the UAV flies fastest in the middle of the leg (a septic stops at corners).
        let d = leg0.duration_s();
        let half = (30..=70)
            .map(|k| k as f64 * 0.01 * d)
            .max_by(|a, b| {
                let v = |t: f64| leg0.at(leg0.start_time_s() + t).velocity_ned.length();
                v(*a).total_cmp(&v(*b))
            })
            .expect("samples");
        let meet = leg0.at(leg0.start_time_s() + half);
        let across = meet.velocity_ned.cross(DVec3::Z).normalize() * 3.0;
        let mover = MovingObstacle {
            name: "crosser".into(),
            shape: Shape::Cuboid {
                half_extents: DVec3::splat(0.5),
            },
            motion: Motion::Linear {
                start_ned: meet.position_ned - across * half,
                velocity_ned: across,
            },
            yaw_rad: 0.0,
        };
        let mut with = setup.clone();
        let w = &setup.world;
        with.world = World::new(*w.bounds(), w.obstacles().to_vec(), vec![mover]).expect("world");
        let planner = MissionPlanner::new(&with).expect("planner");
        let conflicts = planner.first_plan_conflicts(&plan);
        let c = conflicts
            .iter()
            .find(|c| {
                c.id == LegId {
                    uav: 0,
                    leg: Leg::ToPickup,
                }
            })
            .expect("leg 0 of uav 0 is reported");
        assert_eq!(c.conflict.with, Occupant::Mover(0));
        assert_eq!(c.departure_s, 0.0);
        // The box reaches the UAV's way a little before the UAV is halfway: the UAV is
        // within 0.9 m (box half width + clearance) plus the box's travel of the meeting point.
        assert!(
            c.conflict.time_s <= half && c.conflict.time_s > half - 1.0,
            "{:?}",
            c.conflict
        );
        assert!(c.conflict.position_ned.distance(meet.position_ned) < 1.5);
        // Every reported leg really comes within the clearance (a dense check).
        for c in &conflicts {
            let t = &plan.legs[c.id.uav][c.id.leg.index()].trajectory;
            let gap = (0..=(t.duration_s() * 100.0) as usize)
                .map(|k| {
                    let tau = k as f64 * 0.01;
                    with.world.distance_to_mover_at(
                        0,
                        t.at(t.start_time_s() + tau).position_ned,
                        c.departure_s + tau,
                    )
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                gap < with.planner.clearance_m + 0.05,
                "{:?}: gap {gap}",
                c.id
            );
        }
    }
}
