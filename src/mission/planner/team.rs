//! Planning a team carry (issue 31): the load's one path, which every member's transport leg
//! follows at its own slot, and the members' legs to their slots and home.
//!
//! **The load's path** ([`MissionPlanner::team_load_points`]): the load rests below the
//! pickup; the team first holds there for [`HOOK_RAMP_S`] (the members take on their shares
//! of the load, `vehicle/team_world.rs`; the path starts [`LIFT_DEPTH_M`] into the
//! surface, so the load leaves it once, on the climb), lifts it straight up until the team's footprint
//! (one sphere around the load, its cables and its members in the hover formation:
//! [`TeamTask::footprint_m`]) clears the ground by the planner's margin, flies the footprint's
//! centre along an RRT path planned with the footprint's radius as its clearance (and kept as
//! far inside the bounds), and lowers
//! the load straight down onto the surface below the drop (to [`SET_DOWN_DEPTH_M`] into it,
//! so that it lands). The two verticals are checked for the load's sphere, each member's
//! sphere at its slot and points along each cable ([`CABLE_CHECK_POINTS`]), since near the
//! ground the footprint's sphere would reach below it. Each segment is timed rest to rest by
//! the septic law at the team's limits ([`team_limits`]).
//!
//! **The members' legs**: home → the slot above the resting load (1 % inside it, so that the
//! cable is just slack when the hook closes), then the load's path shifted by the member's
//! slot offset (its transport leg: the reference the member's software follows and the
//! clock that times the team's load reference), then from its slot above the drop home,
//! climbing straight up first by `planner.approach_height_m` (as the first leg ends with the
//! descent from that height onto the slot). The first and last are planned as any leg and
//! flown at the trajectory's limits, like a transit's, each clear of the other members'
//! verticals there ([`MissionPlanner::team_keep_out`]). Every member plans the load's path on the team's stream (its first seat's), so
//! every member's transport leg is the same path.

use super::*;
use crate::mission::roles::TeamTask;
use crate::mission::setup::resting_load_below;
use crate::trajectory::timing::{MotionLimits, stretch_septic_durations};

/// Over how long after the hook the members take on their shares of the load [s]. The
/// report's attitude loop (`k_p = 5`) tilts a member into its share slowly: while the thrust's
/// tilt lags, the taut cable draws it in towards the load. With three members on 1 m cables at
/// 30° (spacing 0.866 m) they come to 0.700 m apart over a 4 s ramp, 0.579 m over 2 s.
pub const HOOK_RAMP_S: f64 = 4.0;

/// How far into the surface below the drop the load's path ends [m]: the load lands on it
/// before the path's end, and the world sets it down there.
pub const SET_DOWN_DEPTH_M: f64 = 0.05;
/// How far into the surface below the pickup the load's path starts [m]: the members then
/// hang their cables about 2 cm slack, so they pull nothing until the climb (held at the rest
/// point itself, the load sits at the edge of lift-off and taps the ground: four ground
/// contacts during the hook's hold in `scenarios/team-lift.toml`); the load leaves the ground
/// once, lagging its reference by about this much then.
pub const LIFT_DEPTH_M: f64 = 0.02;
/// The team's largest speed [m/s]: the trajectory's, at most this (the load swings behind a
/// fast start: `vehicle::tests_team_world` measures the tracking error against the time).
pub const TEAM_MAX_SPEED_M_S: f64 = 1.5;
/// The team's largest acceleration [m/s²], the trajectory's at most this.
pub const TEAM_MAX_ACCELERATION_M_S2: f64 = 1.0;
/// Points checked along each cable on the lift's and the set-down's verticals (besides its
/// ends, which the load's and the member's spheres cover).
const CABLE_CHECK_POINTS: usize = 3;
/// In how many level directions a landing's vertical is checked again, shifted by the load's
/// sag ([`team_vertical_blocked`]).
const OFF_CHECK_DIRECTIONS: usize = 8;
/// How far above the least height at which the footprint's sphere clears the ground the
/// lift ends [m].
const LIFT_MARGIN_M: f64 = 0.1;

/// The team's motion limits: the trajectory's, capped by [`TEAM_MAX_SPEED_M_S`] and
/// [`TEAM_MAX_ACCELERATION_M_S2`].
pub fn team_limits(setup: &MissionSetup) -> MotionLimits {
    let l = setup.trajectory.limits();
    MotionLimits {
        max_speed_m_s: l.max_speed_m_s.min(TEAM_MAX_SPEED_M_S),
        max_acceleration_m_s2: l.max_acceleration_m_s2.min(TEAM_MAX_ACCELERATION_M_S2),
    }
}

/// The durations of the load's path through `points` (its first segment the hook's hold):
/// each segment rest to rest at the team's limits [s].
pub fn team_durations_s(setup: &MissionSetup, points: &[DVec3]) -> Vec<f64> {
    let zeros = vec![0.0; points.len().saturating_sub(1)];
    let mut durations = stretch_septic_durations(points, &zeros, &team_limits(setup));
    if let Some(first) = durations.first_mut() {
        *first = HOOK_RAMP_S;
    }
    durations
}

/// Where the team's load rests at `point_ned` (on the surface below it), NED [m].
pub fn team_rest_ned(setup: &MissionSetup, point_ned: DVec3) -> DVec3 {
    let r = setup.payload_radius_m;
    resting_load_below(&setup.world, point_ned, r).unwrap_or(point_ned)
}

/// The planner's margin beyond a UAV's sphere, kept around the team's footprint too when its
/// load's path is planned (`planner.clearance_m − sim.uav_radius_m`, at least 0) [m].
pub fn team_load_margin_m(setup: &MissionSetup) -> f64 {
    (setup.planner.clearance_m - setup.uav_radius_m).max(0.0)
}

/// How near an obstacle a team member may come on the lift's and the set-down's verticals
/// [m]: the planner's clearance, at least a UAV's radius.
pub fn team_member_clearance_m(setup: &MissionSetup) -> f64 {
    setup.planner.clearance_m.max(setup.uav_radius_m)
}

/// What stands in the way of a team lowering (or lifting) its load straight between `rest`
/// and `up`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VerticalBlock {
    /// An obstacle is in the load's way.
    Load,
    /// The surface below the load does not reach as far around where it would rest as the
    /// load may be off (it might come down on an edge).
    Ledge,
    /// Within `member_clearance_m` of the member of this seat.
    Member(usize),
    /// An obstacle touches the cable of this seat.
    Cable(usize),
}

/// What blocks the vertical from `rest` (where the load rests, touching its support) to `up`
/// for a team with `slots_ned` (each member's offset from the load, seat order): the load's
/// sphere (`load_radius_m`), each member's sphere at its slot (`member_clearance_m`) and points
/// along each cable ([`CABLE_CHECK_POINTS`]); `None`: clear. Near the ground the footprint's
/// sphere would reach below it, so the verticals are checked body by body. `off_m` is how far
/// level the load may be from its place (0 for a plan; for a landing, a sagging load's
/// distance from its reference, while the members fly their slots about the reference): the
/// load's vertical is checked again shifted that far level in each of
/// [`OFF_CHECK_DIRECTIONS`] directions, each cable's points by as much near the load and less
/// towards its member, and the surface below must reach that far around the load's rest,
/// level with it ([`VerticalBlock::Ledge`]). The
/// planner checks the lift and the set-down with it; the world a team's emergency landing
/// (`vehicle::team_world`).
pub fn team_vertical_blocked(
    world: &World,
    slots_ned: &[DVec3],
    load_radius_m: f64,
    member_clearance_m: f64,
    off_m: f64,
    rest: DVec3,
    up: DVec3,
) -> Option<VerticalBlock> {
    let shifts = if off_m > 0.0 { OFF_CHECK_DIRECTIONS } else { 0 };
    let shift = |k: usize| {
        let a = std::f64::consts::TAU * k as f64 / OFF_CHECK_DIRECTIONS as f64;
        DVec3::new(a.cos(), a.sin(), 0.0) * off_m
    };
    let shifted = std::iter::once(DVec3::ZERO).chain((0..shifts).map(shift));
    for d in shifted.clone() {
        let (rest, up) = (rest + d, up + d);
        // From just above where the load rests (it touches its support there).
        let lifted = rest - DVec3::Z * 1e-3;
        if !world.is_segment_free(lifted, up, load_radius_m * 0.99) {
            return Some(VerticalBlock::Load);
        }
    }
    let top = world.support_height_below(rest);
    let level = shifted
        .clone()
        .all(|d| match (world.support_height_below(rest + d), top) {
            (Some(h), Some(top)) => (h - top).abs() <= 1e-6,
            _ => false,
        });
    if !level {
        return Some(VerticalBlock::Ledge);
    }
    for (seat, &slot) in slots_ned.iter().enumerate() {
        if !world.is_segment_free(rest + slot, up + slot, member_clearance_m) {
            return Some(VerticalBlock::Member(seat));
        }
        for k in 1..=CABLE_CHECK_POINTS {
            let f = k as f64 / (CABLE_CHECK_POINTS + 1) as f64;
            let along = slot * f;
            // A cable runs from the (shifted) load to its member: shifted as much near the
            // load, not at all at the member.
            for d in shifted.clone() {
                let (a, b) = (rest + along + d * (1.0 - f), up + along + d * (1.0 - f));
                if !world.is_segment_free(a, b, 0.01) {
                    return Some(VerticalBlock::Cable(seat));
                }
            }
        }
    }
    None
}

impl MissionPlanner {
    /// The team and seat of leg `id`'s UAV (`None`: no team member).
    pub(super) fn team_of(&self, id: LegId) -> Option<(&TeamTask, usize)> {
        let seat = self.setup.roles.team_seat(id.uav)?;
        Some((&self.setup.roles.teams()[seat.team], seat.seat))
    }

    /// Whether leg `id` is a team member's transport leg: the load's path, planned for the
    /// team's footprint in its own query ([`Self::team_load_points`]), not [`Self::leg_query`]'s.
    pub fn is_team_transport(&self, id: LegId) -> bool {
        id.leg == Leg::Transport && self.team_of(id).is_some()
    }

    /// A team member's leg ends: home → its slot above the resting load (1 % inside it), its
    /// slot there → its slot above the load set down at the drop, that slot → home.
    pub(super) fn team_endpoints(&self, id: LegId) -> Option<(DVec3, DVec3)> {
        let (team, seat) = self.team_of(id)?;
        let home = self.setup.uavs[id.uav].home_ned;
        let slot = team.slot_offset_ned(seat);
        let pickup = team_rest_ned(&self.setup, self.setup.pickup_ned);
        let drop = team_rest_ned(&self.setup, self.setup.drop_ned);
        Some(match id.leg {
            Leg::ToPickup | Leg::Transit => (home, pickup + 0.99 * slot),
            Leg::Transport => (pickup + slot, drop + slot),
            Leg::Return => (drop + slot - self.team_climb(), home),
        })
    }

    /// A member's return leg starts with a vertical climb from its slot by
    /// `planner.approach_height_m` (the members climb side by side, their formation's spacing
    /// apart, out of the team's area before they part: a path that left the slot sideways
    /// could cross a neighbour's) [m, NED up is −z].
    fn team_climb(&self) -> DVec3 {
        DVec3::Z * self.setup.planner.approach_height_m
    }

    /// `plan` of a team member's return leg (planned from the top of its climb) with the
    /// climb from its slot in front; any other leg as it is.
    pub(super) fn with_team_climb(&self, id: LegId, mut plan: LegPlan) -> LegPlan {
        if id.leg == Leg::Return
            && self.setup.planner.approach_height_m > 0.0
            && let Some((team, seat)) = self.team_of(id)
        {
            let slot = team_rest_ned(&self.setup, self.setup.drop_ned) + team.slot_offset_ned(seat);
            plan.waypoints_ned.insert(0, slot);
            plan.length_m += self.setup.planner.approach_height_m;
        }
        plan
    }

    /// The keep-out columns of a team member's leg to its slot or from it home: around each
    /// other member's vertical there (its descent onto its slot above the resting load, or its
    /// climb from its slot above the load set down), a cylinder of twice the UAV radius from
    /// the ground to the vertical's top and as far above it. The legs are planned one by one,
    /// so without them a member's path may cross the column a neighbour descends or climbs in
    /// (and a member standing there giving way to the neighbour would block its vertical:
    /// both hold for good, `traffic.rs`). Empty for any other leg.
    pub(super) fn team_keep_out(&self, id: LegId) -> Vec<Obstacle> {
        let Some((team, seat)) = self.team_of(id) else {
            return Vec::new();
        };
        let (rest, verb) = match id.leg {
            Leg::ToPickup => (
                team_rest_ned(&self.setup, self.setup.pickup_ned),
                "descent onto",
            ),
            Leg::Return => (
                team_rest_ned(&self.setup, self.setup.drop_ned),
                "climb from",
            ),
            _ => return Vec::new(),
        };
        let radius_m = 2.0 * self.setup.uav_radius_m;
        (0..team.len())
            .filter(|&other| other != seat)
            .map(|other| {
                let axis = rest + team.slot_offset_ned(other);
                let top_up_m = -(axis.z - self.setup.planner.approach_height_m);
                Obstacle::cylinder(
                    format!(
                        "{}'s {verb} its slot",
                        self.setup.uavs[team.members[other]].name
                    ),
                    axis,
                    radius_m,
                    top_up_m + radius_m,
                )
            })
            .collect()
    }

    /// A team member's transport leg: the load's path ([`Self::team_load_points`], planned
    /// on the team's stream) shifted by its slot.
    pub(super) fn plan_team_transport(&self, id: LegId) -> Result<LegPlan, MissionError> {
        let (team, seat) = self.team_of(id).expect("a team member's leg");
        let leader = LegId {
            uav: team.members[0],
            leg: Leg::Transport,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(self.setup.seed);
        rng.set_stream(self.leg_stream(leader));
        let (points, plan) =
            self.team_load_points(team, &mut rng)
                .map_err(|message| MissionError::Planning {
                    uav: self.setup.uavs[id.uav].name.clone(),
                    leg: id.leg.index(),
                    message,
                })?;
        let slot = team.slot_offset_ned(seat);
        let waypoints_ned: Vec<DVec3> = points.iter().map(|&p| p + slot).collect();
        Ok(LegPlan {
            id,
            length_m: waypoints_ned.windows(2).map(|w| w[0].distance(w[1])).sum(),
            iterations: plan.iterations,
            nodes: plan.nodes,
            tree_edges: plan.tree_edges,
            waypoints_ned,
        })
    }

    /// The load's path from its rest below the pickup to [`SET_DOWN_DEPTH_M`] into the
    /// surface below the drop (module docs), and the footprint's plan; or why not.
    pub fn team_load_points(
        &self,
        team: &TeamTask,
        rng: &mut ChaCha8Rng,
    ) -> Result<(Vec<DVec3>, crate::plan::Plan), String> {
        let s = &self.setup;
        let r_load = s.payload_radius_m;
        let (c, radius) = team.footprint_m(s.uav_radius_m, r_load);
        let clearance = radius + team_load_margin_m(s);
        let rest = team_rest_ned(s, s.pickup_ned);
        let down = team_rest_ned(s, s.drop_ned);
        // The lift: the footprint's centre (c above the load) `clearance` above the ground.
        let lift_to = |rest: DVec3| {
            let height = -rest.z;
            let lift_m = (clearance + LIFT_MARGIN_M - c - height).max(LIFT_MARGIN_M);
            rest - DVec3::Z * lift_m
        };
        let (up, over) = (lift_to(rest), lift_to(down));
        self.check_team_vertical(team, rest, up, "pickup")?;
        self.check_team_vertical(team, down, over, "drop")?;
        let mut cfg = s.planner.clone();
        cfg.clearance_m = clearance;
        cfg.approach_height_m = 0.0;
        let centre = DVec3::Z * c;
        // The footprint's centre kept its radius inside the bounds, so every member is too.
        let b = s.world.bounds();
        let inset = DVec3::splat(clearance);
        let inner = crate::world::Bounds::new(b.min_ned + inset, b.max_ned - inset)
            .and_then(|bounds| World::new(bounds, s.world.obstacles().to_vec(), Vec::new()))
            .map_err(|_| {
                format!(
                    "the team's footprint (a sphere of {clearance:.2} m around its load, cables and members) does not fit inside the bounds"
                )
            })?;
        let plan = crate::plan::plan(&cfg, &inner, up - centre, over - centre, rng)
            .map_err(|e| {
                format!(
                    "the team's footprint (a sphere of {clearance:.2} m around its load, cables and members) found no way from above the pickup to above the drop: {}",
                    leg::plan_message(&e, &cfg)
                )
            })?;
        // The hook's hold and the climb start `LIFT_DEPTH_M` into the surface (the cables
        // slack until the climb takes the load up: it leaves the ground once, on the way up),
        // the set-down ends `SET_DOWN_DEPTH_M` into it.
        let into = DVec3::Z * SET_DOWN_DEPTH_M;
        let below = DVec3::Z * LIFT_DEPTH_M;
        let mut points = vec![rest + below, rest + below];
        points.extend(plan.waypoints_ned.iter().map(|&p| p + centre));
        points.push(down + into);
        Ok((points, plan))
    }

    /// Whether the team can lift its load straight up from `rest` to `up` (or lower it):
    /// [`team_vertical_blocked`] with the team's slots, named for the file.
    fn check_team_vertical(
        &self,
        team: &TeamTask,
        rest: DVec3,
        up: DVec3,
        at: &str,
    ) -> Result<(), String> {
        let s = &self.setup;
        let slots: Vec<DVec3> = (0..team.len()).map(|k| team.slot_offset_ned(k)).collect();
        let clear = team_member_clearance_m(s);
        let name = |seat: usize| &s.uavs[team.members[seat]].name;
        match team_vertical_blocked(&s.world, &slots, s.payload_radius_m, clear, 0.0, rest, up) {
            None => Ok(()),
            // No ledge without an offset (`off_m` 0).
            Some(VerticalBlock::Load | VerticalBlock::Ledge) => Err(format!(
                "the team cannot lift its load straight up from where it rests below the {at}: an obstacle is in the way"
            )),
            Some(VerticalBlock::Member(seat)) => Err(format!(
                "member {} cannot rise with the load from its slot above the {at}: an obstacle is within the planner's clearance ({clear} m)",
                name(seat)
            )),
            Some(VerticalBlock::Cable(seat)) => Err(format!(
                "the cable of member {} would touch an obstacle as the load rises from the {at}",
                name(seat)
            )),
        }
    }

    /// A team member's transport leg timed: the load's path at the team's limits
    /// ([`team_durations_s`] of the unshifted points), shifted by its slot.
    pub(super) fn team_transport_leg(
        &self,
        id: LegId,
        waypoints_ned: &[DVec3],
    ) -> Result<Trajectory, TrajectoryError> {
        let (team, seat) = self.team_of(id).expect("a team member's leg");
        let slot = team.slot_offset_ned(seat);
        let load: Vec<DVec3> = waypoints_ned.iter().map(|&p| p - slot).collect();
        Trajectory::septic(waypoints_ned, &team_durations_s(&self.setup, &load), 0.0)
    }
}

/// The load's path a team's leader flies at its slot (its transport leg's waypoints less the
/// slot), timed as the planner timed it ([`team_durations_s`]): the reference of the team's
/// load ([`crate::mission::vehicle::TeamPlan`]).
pub fn team_load_path(
    setup: &MissionSetup,
    leader_waypoints_ned: &[DVec3],
    leader_slot_ned: DVec3,
) -> Result<Trajectory, TrajectoryError> {
    let load: Vec<DVec3> = leader_waypoints_ned
        .iter()
        .map(|&p| p - leader_slot_ned)
        .collect();
    Trajectory::septic(&load, &team_durations_s(setup, &load), 0.0)
}
