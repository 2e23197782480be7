//! UAV–UAV deconfliction: who holds for whom when two planned paths meet in time.
//!
//! Every leg is planned on its own, around the static world, so two UAVs' paths may cross,
//! and whether they meet depends on when each flies its part (the coordinator's departure
//! times, holds for movers, waits at a gate). The UAVs resolve this on board, the way they
//! resolve movers: each one broadcasts its **intent** (where its reference will be over the
//! next `sim.mover_horizon_s`, at the speed it will really fly: holds, gates and the end of
//! its leg included) and, before flying on, checks its own path at full speed against the
//! others' intents. A UAV **holds** (the same speed-factor ramp as for a mover) when the two
//! would come closer than [`TRAFFIC_SEPARATION_MARGIN_M`] plus both spheres, and the other
//! one has the right of way: it carries the payload, or is not returning home while this
//! one is, or comes earlier in the carrying order ([`super::Roles::carrying_order`]); or it cannot give way any more (its intent stands
//! still: waiting at a gate, pausing, parked, stopped by a hold). The order is strict, so of
//! two moving UAVs exactly one gives way.
//!
//! The broadcast stands for an ideal vehicle-to-vehicle link (an ADS-B–like intent message):
//! one tick old, not subject to the coordinator's radio latency, loss or outages. The pair of
//! a handover does not deconflict from each other in the handover area until the transfer is
//! done: there the protocol keeps them apart (the relay's standoff and exit, the mid-air
//! meeting point) and the safety monitor checks `handover.min_separation_m`.
//!
//! A UAV that would come closer only while the two move apart is not stopped (two UAVs side
//! by side after a mid-air handover leave each other). Two UAVs standing in each other's way
//! are resolved as a mover that parks is: after `sim.replan_after_s` of holding the UAV asks
//! for a new path checked in time against the other UAVs (their intents,
//! [`TrafficSignal::committed`]) and the movers.

use glam::DVec3;

mod seen;

pub use seen::{Seen, TOP_SPEED_MARGIN, closing_below_ball, top_speed_m_s};

use super::planner::standoff_distance_m;
use super::protocol::Phase;
use super::roles::Roles;
use super::setup::MissionSetup;
use crate::spacetime::{Committed, TimedPath};

/// Defined with the setup, so that the planner's replans keep it too without importing the
/// traffic rules (which import the planner).
pub use crate::mission::setup::TRAFFIC_SEPARATION_MARGIN_M;

/// Margin kept when passing a UAV that stands still giving way [m].
pub const PASSING_MARGIN_M: f64 = 0.2;

/// Displacement over the horizon under which an intent counts as standing still [m].
const STANDING_STILL_M: f64 = 0.05;

/// Displacement between an intent's last two samples under which it ends at rest [m]
/// (4 cm/s over their 0.25 s).
const AT_REST_M: f64 = 0.01;

/// What one UAV broadcasts about itself at the end of a tick.
#[derive(Debug, Clone, PartialEq)]
pub struct TrafficSignal {
    /// UAV index in relay order.
    pub uav: usize,
    /// Its phase.
    pub phase: Phase,
    /// It carries the payload (alone or shared).
    pub carrying: bool,
    /// It holds to give way to this UAV.
    pub giving_way_to: Option<usize>,
    /// When its first sample is: the end of its tick [s].
    pub time_s: f64,
    /// Where it will be, world NED [m]: sample `j` at `time_s` plus
    /// `j · INTENT_STEP_S`, the reference as it will really advance, shifted by the
    /// current tracking error.
    pub intent_ned: Vec<DVec3>,
    /// Until when its UAV is sure to follow it [s]: its time plus a tick plus the
    /// delay-check window `Δ` over the vehicle-to-vehicle radio (a change of motion takes
    /// effect only `Δ` after it is broadcast); infinite over the ideal broadcast or without
    /// the check. Set by the receiving side ([`crate::mission::V2vNet`]).
    pub promised_until_s: f64,
    /// Fastest its UAV flies [m/s]: past `promised_until_s` a receiver assumes it anywhere
    /// within `max_speed_m_s · (t − promised_until_s)` of its last promised point (0 over the
    /// ideal broadcast, where it is not needed).
    pub max_speed_m_s: f64,
}

/// Time between two samples of an intent [s].
pub const INTENT_STEP_S: f64 = 0.25;

impl TrafficSignal {
    /// What the signal tells of its UAV's motion, for planning in time
    /// ([`crate::spacetime::SpaceTime`]): straight lines between the intent's samples, and at rest
    /// at the last one after it (what a receiver knows; nothing is assumed beyond it). The
    /// UAV's sphere is `radius_m`.
    pub fn committed(&self, radius_m: f64) -> Committed {
        Committed {
            uav: self.uav,
            radius_m,
            path: TimedPath::Samples {
                start_s: self.time_s,
                step_s: INTENT_STEP_S,
                points_ned: self.intent_ned.clone(),
            },
        }
    }

    /// It moves now but is at rest by the end of its horizon (a hold's ramp, a back-up that
    /// reaches its leg's start, the end of its leg): it will stand there, so a UAV with the
    /// right of way must not count on it getting out of the way (swap-4 over the radio at
    /// 200 ms: uav4 backed up to where its back-up ended, uav2 followed it, and by the time
    /// uav4 stood still uav2 could not stop 0.6 m short of it: 0.40 m between centres).
    pub fn comes_to_rest(&self) -> bool {
        match self.intent_ned.as_slice() {
            [.., a, b] => a.distance(*b) <= AT_REST_M,
            _ => true,
        }
    }

    /// It will not move over the horizon (waiting at a gate, pausing, parked, stopped).
    pub fn standing_still(&self) -> bool {
        let Some(&first) = self.intent_ned.first() else {
            return true;
        };
        self.intent_ned
            .iter()
            .all(|p| p.distance(first) <= STANDING_STILL_M)
    }
}

/// Which UAV must give way to which, and when the pair of a handover is left to its protocol.
#[derive(Debug, Clone, PartialEq)]
pub struct TrafficRules {
    /// Who gives to whom at each handover, and the carrying order.
    pub roles: Roles,
    /// Handover points, world NED [m]: handover `h`'s pair is `roles.handover(h)`.
    pub handover_points_ned: Vec<DVec3>,
    /// Radius of the handover area around each point [m]: the pair of a handover both inside
    /// it and the transfer not done are not deconflicted from each other.
    pub handover_area_m: f64,
    /// Closest two UAVs' centres may be predicted to come [m] (both spheres plus the margin).
    pub separation_m: f64,
    /// Closest a UAV passes one that stands still giving way to it [m] (both spheres plus
    /// [`PASSING_MARGIN_M`]): the one that gives way waits for it to go by.
    pub passing_m: f64,
    /// How far below a carrier its load hangs on a cable [m] (0: a rigid grip): a carrier's
    /// track shifted down by it stands for its load's, kept apart from the other UAVs too.
    pub sling_m: f64,
    /// Where a team's load rests at its pickup and at its drop, world NED [m] (empty: no
    /// team): two members both in the area around one of them, or carrying the load, are
    /// left to the team's formation ([`TrafficRules::left_to_team`]).
    pub team_points_ned: Vec<DVec3>,
    /// Radius of a team's area around those points [m]: the longest cable plus
    /// [`TRAFFIC_SEPARATION_MARGIN_M`] (every slot lies within a cable of its load).
    pub team_area_m: f64,
}

impl TrafficRules {
    /// The rules of `setup`'s mission: its handover points, an area reaching
    /// [`TRAFFIC_SEPARATION_MARGIN_M`] past the receiver's standoff (where its move-in starts),
    /// and its UAVs' spheres plus the margin.
    pub fn for_setup(setup: &MissionSetup) -> TrafficRules {
        TrafficRules {
            roles: setup.roles.clone(),
            handover_points_ned: setup.handover.points_ned.clone(),
            handover_area_m: standoff_distance_m(setup.handover.mode) + TRAFFIC_SEPARATION_MARGIN_M,
            separation_m: 2.0 * setup.uav_radius_m + TRAFFIC_SEPARATION_MARGIN_M,
            passing_m: 2.0 * setup.uav_radius_m + PASSING_MARGIN_M,
            sling_m: setup.attach.cable_length_m().unwrap_or(0.0),
            team_points_ned: match setup.roles.teams().first() {
                Some(_) => vec![
                    super::planner::team_rest_ned(setup, setup.pickup_ned),
                    super::planner::team_rest_ned(setup, setup.drop_ned),
                ],
                None => Vec::new(),
            },
            team_area_m: setup.roles.teams().first().map_or(0.0, |t| {
                t.cable_lengths_m.iter().copied().fold(0.0, f64::max) + TRAFFIC_SEPARATION_MARGIN_M
            }),
        }
    }

    /// Whether `a` and `b` are members of one team that holds its formation: carrying the
    /// load together, or both in the area around its pickup or its drop now or within the
    /// horizon (their slots there are closer than the separation; the hook's and the
    /// set-down's rules keep them apart, and the safety monitor judges it).
    pub fn left_to_team(&self, a: &TrafficSignal, b: &TrafficSignal) -> bool {
        let seat = |s: &TrafficSignal| {
            (s.uav < self.roles.uav_count())
                .then(|| self.roles.team_seat(s.uav))
                .flatten()
        };
        let (Some(sa), Some(sb)) = (seat(a), seat(b)) else {
            return false;
        };
        if sa.team != sb.team {
            return false;
        }
        if a.carrying && b.carrying {
            return true;
        }
        self.team_points_ned.iter().any(|&point| {
            let inside = |s: &TrafficSignal| {
                s.intent_ned
                    .iter()
                    .any(|p| p.distance(point) <= self.team_area_m)
            };
            inside(a) && inside(b)
        })
    }

    /// Whether `a` and `b` are the pair of a handover in progress, both in its area or
    /// reaching it within the horizon (the protocol keeps them apart there).
    pub fn left_to_handover(&self, a: &TrafficSignal, b: &TrafficSignal) -> bool {
        let pair = |g: &TrafficSignal, r: &TrafficSignal| {
            self.roles
                .gives_at(g.uav)
                .filter(|&h| self.roles.handover(h).receiver == r.uav)
        };
        let (g, r, h) = match (pair(a, b), pair(b, a)) {
            (Some(h), _) => (a, b, h),
            (None, Some(h)) => (b, a, h),
            (None, None) => return false,
        };
        let Some(&point) = self.handover_points_ned.get(h) else {
            return false;
        };
        let done = r.carrying && !g.carrying;
        // A giver that has let go and is held on its way out (giving way to a third UAV, or
        // to the ball of one it no longer hears) is not where the protocol's two level moves
        // put it: the receiver, cleared as it saw the giver start, meets it as traffic (a UAV
        // standing still) and stops short of it.
        let giver_held = !g.carrying && g.giving_way_to.is_some_and(|u| u != r.uav);
        // In the area now or within the horizon (a giver descending onto the point and a
        // receiver waiting beside it).
        let inside = |s: &TrafficSignal| {
            s.intent_ned
                .iter()
                .any(|p| p.distance(point) <= self.handover_area_m)
        };
        !done && !giver_held && inside(g) && inside(r)
    }

    /// Whether `a` has the right of way over `b`: carrying the payload first, then not
    /// returning home, then the earlier in the carrying order. A strict order: of two UAVs
    /// exactly one has it.
    pub fn has_right_of_way(&self, a: &TrafficSignal, b: &TrafficSignal) -> bool {
        let key = |s: &TrafficSignal| {
            let known = s.uav < self.roles.uav_count();
            let rank = if known {
                self.roles.rank(s.uav)
            } else {
                usize::MAX
            };
            (!s.carrying, s.phase >= Phase::Return, rank, s.uav)
        };
        key(a) < key(b)
    }

    /// The first UAV among `others` that `me`, flying on along `path_ned` (its positions at
    /// full speed, at the times of the intents' samples), must give way to: one with the right
    /// of way that the path closes in on below `separation_m`, or one that stands still, below
    /// `separation_m`, or below `passing_m` if it stands still to give way to `me` (so the
    /// two do not wait for each other) or gives way to `me` and comes to rest within its
    /// horizon ([`TrafficSignal::comes_to_rest`]: a back-up that ends, a hold's ramp).
    pub fn give_way_to(
        &self,
        me: &TrafficSignal,
        path_ned: &[DVec3],
        others: &[TrafficSignal],
    ) -> Option<usize> {
        self.first_in_way(me, path_ned, others, false)
    }

    /// As [`TrafficRules::give_way_to`], for a UAV that would start again from a hold: it
    /// also waits for a UAV without the right of way that is moving and that the path closes
    /// in on below `separation_m`. That one gives way only once it sees the starter's new
    /// intent, a tick late and a stop's ramp long, which is too late when the two are close
    /// (two UAVs side by side after a mid-air handover, one replanned past the other).
    pub fn give_way_to_on_start(
        &self,
        me: &TrafficSignal,
        path_ned: &[DVec3],
        others: &[TrafficSignal],
    ) -> Option<usize> {
        self.first_in_way(me, path_ned, others, true)
    }

    fn first_in_way(
        &self,
        me: &TrafficSignal,
        path_ned: &[DVec3],
        others: &[TrafficSignal],
        starting: bool,
    ) -> Option<usize> {
        others
            .iter()
            .filter(|o| {
                o.uav != me.uav && !self.left_to_handover(me, o) && !self.left_to_team(me, o)
            })
            .find(|o| {
                let keep = if self.has_right_of_way(o, me) {
                    self.separation_m
                } else if !o.standing_still() {
                    if starting {
                        self.separation_m
                    } else if o.giving_way_to == Some(me.uav) && o.comes_to_rest() {
                        self.passing_m
                    } else {
                        return false;
                    }
                } else if o.giving_way_to == Some(me.uav) {
                    self.passing_m
                } else {
                    self.separation_m
                };
                let seen = o.seen_from(me.time_s, path_ned.len());
                let (track, ball) = (seen.track(), seen.ball_m());
                closing_below_ball(path_ned, track, ball, keep)
                    || self.sling_m > 0.0
                        && (o.carrying
                            && closing_below_ball(path_ned, &self.hung(track), ball, keep)
                            || me.carrying
                                && closing_below_ball(&self.hung(path_ned), track, ball, keep))
            })
            .map(|o| o.uav)
    }
}

impl TrafficRules {
    /// A carrier's track shifted down by its cable: where its slung load hangs (the swing
    /// aside, which the separation's margin covers for the bundled cables).
    fn hung(&self, track_ned: &[DVec3]) -> Vec<DVec3> {
        track_ned
            .iter()
            .map(|p| *p + crate::frames::DOWN * self.sling_m)
            .collect()
    }
}

/// Whether two point tracks sampled at the same instants (straight between samples) come
/// closer than `separation_m` while closing in: the smallest distance over the common span is
/// below the separation and below the distance at the first sample (two tracks that start
/// too close and move apart are not a conflict).
pub fn closing_below(a_ned: &[DVec3], b_ned: &[DVec3], separation_m: f64) -> bool {
    let n = a_ned.len().min(b_ned.len());
    if n == 0 {
        return false;
    }
    let d0 = a_ned[0].distance(b_ned[0]);
    let mut closest = d0;
    for j in 1..n {
        closest = closest.min(closest_approach(
            a_ned[j - 1] - b_ned[j - 1],
            a_ned[j] - b_ned[j],
        ));
    }
    closest < separation_m && closest < d0 - CLOSING_M
}

/// How much closer than at the first sample two tracks must come to count as closing in [m]
/// (a UAV settling on its point does not close in on a neighbour by its last millimetres).
const CLOSING_M: f64 = 0.02;

/// Smallest `|r0 + u (r1 − r0)|` for `u ∈ [0, 1]`: the closest approach of two points moving
/// straight between two common instants, `r0` and `r1` their offsets at the two ends [m].
fn closest_approach(r0: DVec3, r1: DVec3) -> f64 {
    let dr = r1 - r0;
    let len2 = dr.length_squared();
    let u = if len2 > 0.0 {
        (-r0.dot(dr) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (r0 + u * dr).length()
}

#[cfg(test)]
mod tests;
