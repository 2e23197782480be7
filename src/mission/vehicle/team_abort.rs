//! A team member short of its share of the load (issue 31): the team gives its carry up and
//! lands the load where it is, or holds it there when it cannot.
//!
//! **When.** A member whose rotors give all they have (at [`super::team_figures::SATURATED`]
//! of what they can, a thrust loss included) cannot follow its share, and its side of the load
//! sags. That alone is no reason to stop: a member at its limit while the load keeps within
//! the plan's margin is carried on (a 40 % loss flown by the cone program, which splits within
//! the thrust left). The path was planned clear with the footprint's radius plus the planner's
//! margin beyond a UAV's sphere ([`TeamPlan::load_margin_m`]): a load further than that from
//! its reference may leave the space the path was planned in. So the team gives up when, at
//! every physics step over [`SHORT_PERSIST_S`], the load was off its path by more than that
//! margin **and** some member was at its thrust limit (the member named is the one at its
//! limit then that has been there longest while hooked). A load off its path with nobody at
//! a limit (a low mass guess, lagging after the lift-off) is the controller's to correct.
//!
//! **How.** The team first stops on its own path: the load's clock slows from the path's rate
//! to rest along a quintic speed ramp over [`STOP_S`] ([`crate::mission::time_scaling`]; the
//! reference stays on the planned path, with its velocity, acceleration and jerk continuous).
//! Stopped, it lowers the load straight down onto the surface below, rest to rest by the
//! septic law at [`LANDING_MAX_SPEED_M_S`] and [`LANDING_MAX_ACCELERATION_M_S2`], when that vertical is clear for the load, each member and
//! its cable ([`crate::mission::planner::team_vertical_blocked`], the planner's own check of
//! the lift and the set-down); there it is set down and let go as at the drop, and the load
//! is put down where it rests (not delivered). When the vertical is not clear (or nothing is
//! below), the team holds the load where it stopped. Either way the mission is over: the
//! referee ends the run, failed, naming the member, once the team has let go or holds.

use glam::DVec3;

use super::TeamPlan;
use crate::mission::planner::{SET_DOWN_DEPTH_M, VerticalBlock, team_vertical_blocked};
use crate::mission::setup::resting_load_below;
use crate::mission::time_scaling::{SpeedProfile, scale_reference};
use crate::trajectory::timing::{MotionLimits, stretch_septic_durations};
use crate::trajectory::{ReferenceSample, Trajectory};
use crate::world::World;

/// How long the load must stay beyond the plan's margin, with a member at its thrust limit,
/// before the team gives its carry up [s]: a member's thrust touches its limit for a moment
/// at the steepest part of a climb (0.80 s over a whole run at a 30 % loss), with the load
/// well within the margin then.
pub const SHORT_PERSIST_S: f64 = 0.5;

/// Over how long the team stops on its path before it lands the load [s]: the quintic ramp's
/// peak deceleration from the team's 1.5 m/s is about 0.94 m/s², within the team's 1 m/s².
pub const STOP_S: f64 = 3.0;

/// The landing's largest speed [m/s] and acceleration [m/s²] (at most the team's): the load
/// is lowered slowly, with a member short of its share. Lowered at the team's limits (1.5 m/s,
/// 1 m/s²), `team-lift.toml`'s uav2 at half its thrust drew two members 0.593 m apart (its
/// `min_separation_m` is 0.6 m); at these the members kept 0.706 m apart.
pub const LANDING_MAX_SPEED_M_S: f64 = 0.5;
pub const LANDING_MAX_ACCELERATION_M_S2: f64 = 0.25;

/// Why and how a team gave its carry up (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct TeamAbort {
    /// The member short of its share, by seat.
    pub seat: usize,
    /// When the load first went beyond the margin with a member at its limit, in the run that
    /// ended the carry [s].
    pub since_s: f64,
    /// When the team gave up ([`SHORT_PERSIST_S`] later) [s].
    pub at_s: f64,
    /// The load's distance from its reference then [m].
    pub load_error_m: f64,
    /// The plan's margin it was beyond [m] ([`TeamPlan::load_margin_m`]).
    pub margin_m: f64,
    /// What the team did once stopped (`None`: still stopping).
    pub response: Option<AbortResponse>,
    /// When the team was done with it: it let go of the landed load, or it holds it [s]
    /// (the referee ends the run then).
    pub ended_s: Option<f64>,
}

/// What a team that gave its carry up did once stopped on its path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AbortResponse {
    /// It lowers the load straight down from where its reference stopped onto `to_ned` (where
    /// the load rests on the surface below), NED [m].
    Landing { stopped_ned: DVec3, to_ned: DVec3 },
    /// It holds the load where its reference stopped, NED [m]: `blocked` is what stands in the
    /// way below (`None`: no surface below).
    Holding {
        stopped_ned: DVec3,
        blocked: Option<VerticalBlock>,
    },
}

/// The load's reference while a team gives its carry up.
#[derive(Debug, Clone)]
pub(super) struct AbortFlight {
    /// When the team gave up [s], and how far along its path the load's reference was [s].
    at_s: f64,
    tau_s: f64,
    /// The load clock's rate, ramping from 1 to rest over [`STOP_S`].
    speed: SpeedProfile,
    /// Stopping, then landing or holding.
    end: AbortEnd,
}

/// What an [`AbortFlight`] flies once it has stopped on its path.
#[derive(Debug, Clone)]
enum AbortEnd {
    /// Not stopped yet.
    Stopping,
    /// The landing's trajectory (starting when it was planned).
    Landing(Trajectory),
    /// The point held, NED [m].
    Holding(DVec3),
}

impl AbortFlight {
    /// The team gives up at `t_s` with its load's reference `tau_s` into its path.
    pub(super) fn new(t_s: f64, tau_s: f64) -> AbortFlight {
        let mut speed = SpeedProfile::constant(1.0);
        speed.retarget(t_s, 0.0, STOP_S);
        AbortFlight {
            at_s: t_s,
            tau_s,
            speed,
            end: AbortEnd::Stopping,
        }
    }

    /// The landing's end (where the load's reference comes to rest, into the surface), if it
    /// lands.
    pub(super) fn landing_end_ned(&self) -> Option<DVec3> {
        match &self.end {
            AbortEnd::Landing(l) => Some(l.at(l.end_time_s()).position_ned),
            _ => None,
        }
    }

    /// The load's reference at `t_s`.
    pub(super) fn reference(&self, plan: &TeamPlan, t_s: f64) -> ReferenceSample {
        match &self.end {
            AbortEnd::Landing(landing) => landing.at(t_s),
            AbortEnd::Holding(p) => ReferenceSample::hold(*p),
            AbortEnd::Stopping => {
                let duration_s = plan.load_path.duration_s();
                let elapsed_s = (t_s - self.at_s).max(0.0);
                let tau =
                    (self.tau_s + self.speed.advance(self.at_s, elapsed_s)).clamp(0.0, duration_s);
                scale_reference(&plan.load_reference(tau), self.speed.sample(t_s))
            }
        }
    }

    /// At `t_s`, once stopped, with the load at `load_ned` and `given_up_off_m` from its
    /// reference when the team gave up: lands the load, or holds it (module docs; the
    /// vertical is checked shifted level by the larger of the two distances, as far as the
    /// sagging load may be from where it should). Returns what it decided, once, at the step
    /// it does.
    pub(super) fn decide(
        &mut self,
        plan: &TeamPlan,
        world: &World,
        t_s: f64,
        load_ned: DVec3,
        given_up_off_m: f64,
    ) -> Option<AbortResponse> {
        if !matches!(self.end, AbortEnd::Stopping) || t_s < self.at_s + STOP_S {
            return None;
        }
        let stopped_ned = self.reference(plan, t_s).position_ned;
        let off_m = given_up_off_m.max(load_ned.distance(stopped_ned));
        let mut hold = |blocked| {
            self.end = AbortEnd::Holding(stopped_ned);
            Some(AbortResponse::Holding {
                stopped_ned,
                blocked,
            })
        };
        let Some(rest) = resting_load_below(world, stopped_ned, plan.load_radius_m) else {
            return hold(None);
        };
        let blocked = team_vertical_blocked(
            world,
            &plan.slots_ned,
            plan.load_radius_m,
            plan.member_clearance_m,
            off_m,
            rest,
            stopped_ned,
        );
        if blocked.is_some() {
            return hold(blocked);
        }
        let points = [stopped_ned, rest + DVec3::Z * SET_DOWN_DEPTH_M];
        let slow = MotionLimits {
            max_speed_m_s: plan.limits.max_speed_m_s.min(LANDING_MAX_SPEED_M_S),
            max_acceleration_m_s2: plan
                .limits
                .max_acceleration_m_s2
                .min(LANDING_MAX_ACCELERATION_M_S2),
        };
        let durations = stretch_septic_durations(&points, &[0.0], &slow);
        // Two distinct points and a positive duration: the septic law takes them.
        let Ok(landing) = Trajectory::septic(&points, &durations, t_s) else {
            return hold(None);
        };
        self.end = AbortEnd::Landing(landing);
        Some(AbortResponse::Landing {
            stopped_ned,
            to_ned: rest,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::roles::{TeamAllocation, TeamMass, TeamTask};
    use crate::team::{Member, Team};
    use crate::world::{Bounds, Obstacle};

    const R_LOAD_M: f64 = 0.1;

    /// Three default-sized members on 1 m cables at 30° over a load whose path climbs 2.5 m
    /// in 4 s after the hook's 4 s hold, flies 8 m north in 8 s and lowers it in 4 s.
    fn plan() -> TeamPlan {
        let task = TeamTask {
            members: vec![0, 1, 2],
            cable_lengths_m: vec![1.0; 3],
            cone_rad: 30f64.to_radians(),
            allocation: TeamAllocation::MinNorm,
            min_separation_m: 0.6,
            load_mass: TeamMass::Known,
        };
        let members = (0..3)
            .map(|s| Member {
                direction_ned: task.direction_ned(s),
                cable_m: 1.0,
                mass_kg: 0.3,
                max_thrust_n: 10.0,
            })
            .collect();
        let team = Team::new(
            members,
            task.cone_rad,
            1.0,
            DVec3::ONE,
            DVec3::splat(1.5),
            9.81,
        )
        .expect("a team");
        let rest = DVec3::new(0.0, 0.0, -R_LOAD_M);
        let (up, over) = (rest - DVec3::Z * 2.5, rest + DVec3::new(8.0, 0.0, -2.5));
        let points = [rest, rest, up, over, rest + DVec3::X * 8.0];
        TeamPlan {
            members: task.members.clone(),
            cable_lengths_m: task.cable_lengths_m.clone(),
            slots_ned: (0..3).map(|s| task.slot_offset_ned(s)).collect(),
            team,
            load_path: Trajectory::septic(&points, &[4.0, 4.0, 8.0, 4.0], 0.0).expect("a path"),
            hook_radius_m: 0.2,
            load_radius_m: R_LOAD_M,
            load_drag_kg_m: 0.0,
            min_separation_m: 0.6,
            load_mass: TeamMass::Known,
            cone: None,
            load_margin_m: 0.2,
            member_clearance_m: 0.4,
            limits: MotionLimits {
                max_speed_m_s: 1.5,
                max_acceleration_m_s2: 1.0,
            },
        }
    }

    fn world(obstacles: Vec<Obstacle>) -> World {
        let bounds = Bounds::new(DVec3::new(-30.0, -30.0, -30.0), DVec3::new(30.0, 30.0, 0.0))
            .expect("bounds");
        World::new(bounds, obstacles, Vec::new()).expect("a world")
    }

    /// Given up at 12 s, halfway through the crossing, at its fastest (8 m in 8 s by the
    /// septic law: 35/16 m/s).
    const GIVE_UP_S: f64 = 12.0;

    #[test]
    fn stopping_keeps_the_reference_on_its_path_and_brings_it_to_rest_halfway_through_the_ramp() {
        let plan = plan();
        let flight = AbortFlight::new(GIVE_UP_S, GIVE_UP_S);
        // At the start it is the path's own reference (no jump in position or velocity).
        let (at, path) = (
            flight.reference(&plan, GIVE_UP_S),
            plan.load_reference(GIVE_UP_S),
        );
        assert!(at.position_ned.distance(path.position_ned) < 1e-12);
        assert!(at.velocity_ned.distance(path.velocity_ned) < 1e-12);
        assert!(
            (path.velocity_ned.length() - 35.0 / 16.0).abs() < 1e-9,
            "{path:?}"
        );
        // The ramp from 1 to 0 is symmetric: its integral over STOP_S is STOP_S / 2, so the
        // load's clock stops STOP_S / 2 further along its path, at rest there.
        let end = flight.reference(&plan, GIVE_UP_S + STOP_S);
        let expected = plan.load_reference(GIVE_UP_S + STOP_S / 2.0).position_ned;
        assert!(end.position_ned.distance(expected) < 1e-9, "{end:?}");
        assert!(end.velocity_ned.length() < 1e-12 && end.acceleration_ned.length() < 1e-9);
        // On the way: on the crossing's line (y = 0, 2.5 m up), never faster than the path,
        // never moving backwards.
        let mut last_x = at.position_ned.x;
        for k in 1..=3000 {
            let t = GIVE_UP_S + k as f64 * 1e-3;
            let r = flight.reference(&plan, t);
            assert!(
                r.position_ned.y.abs() < 1e-12
                    && (r.position_ned.z - at.position_ned.z).abs() < 1e-9
            );
            assert!(r.position_ned.x >= last_x - 1e-12, "at {t} s");
            last_x = r.position_ned.x;
            assert!(r.velocity_ned.length() <= path.velocity_ned.length() + 1e-9);
        }
    }

    #[test]
    fn stopped_over_open_ground_the_team_lowers_the_load_slowly_onto_it() {
        let plan = plan();
        let world = world(Vec::new());
        let mut flight = AbortFlight::new(GIVE_UP_S, GIVE_UP_S);
        // Not before it has stopped.
        assert_eq!(
            flight.decide(&plan, &world, GIVE_UP_S + STOP_S - 1e-3, DVec3::ZERO, 0.0),
            None
        );
        let t_stop = GIVE_UP_S + STOP_S;
        let stopped = flight.reference(&plan, t_stop).position_ned;
        let Some(AbortResponse::Landing {
            stopped_ned,
            to_ned,
        }) = flight.decide(&plan, &world, t_stop, stopped, 0.0)
        else {
            panic!("a landing");
        };
        assert_eq!(stopped_ned, stopped);
        // Onto the ground straight below, the load's centre its radius above it.
        assert_eq!(to_ned, DVec3::new(stopped.x, stopped.y, -R_LOAD_M));
        let end = flight.landing_end_ned().expect("landing");
        assert!(end.distance(to_ned + DVec3::Z * SET_DOWN_DEPTH_M) < 1e-12);
        // Decided once.
        assert_eq!(
            flight.decide(&plan, &world, t_stop + 1.0, stopped, 0.0),
            None
        );
        // Straight down within the landing's limits (the septic law's peak speed at its
        // stretched duration reaches the speed limit or the acceleration limit).
        let (mut top_speed, mut top_accel) = (0.0f64, 0.0f64);
        for k in 0..20_000 {
            let r = flight.reference(&plan, t_stop + k as f64 * 1e-3);
            assert!((r.position_ned - stopped).truncate().length() < 1e-12);
            top_speed = top_speed.max(r.velocity_ned.length());
            top_accel = top_accel.max(r.acceleration_ned.length());
        }
        assert!(top_speed <= LANDING_MAX_SPEED_M_S + 1e-9, "{top_speed}");
        assert!(
            top_accel <= LANDING_MAX_ACCELERATION_M_S2 + 1e-9,
            "{top_accel}"
        );
        assert!(
            top_speed > 0.99 * LANDING_MAX_SPEED_M_S
                || top_accel > 0.99 * LANDING_MAX_ACCELERATION_M_S2,
            "{top_speed} {top_accel}"
        );
    }

    #[test]
    fn stopped_over_a_low_block_the_team_lands_the_load_on_its_top_unless_it_sags_past_an_edge() {
        let plan = plan();
        let t_stop = GIVE_UP_S + STOP_S;
        let mut flight = AbortFlight::new(GIVE_UP_S, GIVE_UP_S);
        let stopped = flight.reference(&plan, t_stop).position_ned;
        // 3 m square, 1 m tall, under the load and every member (0.5 m out from it): the
        // members keep more than the clearance above its top all the way down.
        let low = Obstacle::aabb(
            "block",
            DVec3::new(stopped.x - 1.5, -1.5, -1.0),
            DVec3::new(stopped.x + 1.5, 1.5, 0.0),
        );
        let Some(AbortResponse::Landing { to_ned, .. }) =
            flight
                .clone()
                .decide(&plan, &world(vec![low.clone()]), t_stop, stopped, 0.0)
        else {
            panic!("a landing");
        };
        assert_eq!(to_ned, DVec3::new(stopped.x, stopped.y, -1.0 - R_LOAD_M));
        // On a 0.4 m square post's top it lands too; sagging 0.3 m from its reference (at the
        // give-up, or now), it might come down on the post's edge: it is held.
        let post = Obstacle::aabb(
            "post",
            DVec3::new(stopped.x - 0.2, -0.2, -1.0),
            DVec3::new(stopped.x + 0.2, 0.2, 0.0),
        );
        assert!(matches!(
            flight
                .clone()
                .decide(&plan, &world(vec![post.clone()]), t_stop, stopped, 0.0),
            Some(AbortResponse::Landing { .. })
        ));
        let sagging = stopped + DVec3::new(0.0, 0.3, 0.0);
        for (load_ned, given_up_off_m) in [(stopped, 0.3), (sagging, 0.0)] {
            assert_eq!(
                flight.clone().decide(
                    &plan,
                    &world(vec![post.clone()]),
                    t_stop,
                    load_ned,
                    given_up_off_m
                ),
                Some(AbortResponse::Holding {
                    stopped_ned: stopped,
                    blocked: Some(VerticalBlock::Ledge),
                })
            );
        }
        // On open ground the same sag still lands.
        assert!(matches!(
            flight.decide(&plan, &world(Vec::new()), t_stop, sagging, 0.3),
            Some(AbortResponse::Landing { .. })
        ));
    }

    #[test]
    fn stopped_over_an_obstacle_the_team_holds_the_load_and_names_what_is_below() {
        let plan = plan();
        let t_stop = GIVE_UP_S + STOP_S;
        let stopped = AbortFlight::new(GIVE_UP_S, GIVE_UP_S)
            .reference(&plan, t_stop)
            .position_ned;
        let holds = |obstacle: Obstacle| {
            let mut flight = AbortFlight::new(GIVE_UP_S, GIVE_UP_S);
            let response = flight.decide(&plan, &world(vec![obstacle]), t_stop, stopped, 0.0);
            // Held where it stopped, at rest.
            let r = flight.reference(&plan, t_stop + 5.0);
            assert_eq!(r.position_ned, stopped);
            assert_eq!(flight.landing_end_ned(), None);
            response
        };
        let under = |centre: DVec3, half: f64| {
            Obstacle::aabb(
                "block",
                centre - DVec3::new(half, half, 0.0),
                DVec3::new(centre.x + half, centre.y + half, 0.0),
            )
        };
        // A post under one member's slot only: that member is named.
        let slot = plan.slots_ned[1];
        let post = under(DVec3::new(stopped.x + slot.x, slot.y, -1.0), 0.05);
        assert_eq!(
            holds(post),
            Some(AbortResponse::Holding {
                stopped_ned: stopped,
                blocked: Some(VerticalBlock::Member(1)),
            })
        );
    }
}
