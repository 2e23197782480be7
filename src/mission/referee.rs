//! Ground truth: where the payload is, who holds it, separation, collisions, figures, outcome.
//!
//! The referee is not a participant: it reads the UAVs' true states from their tick reports
//! and decides what physically happens to the payload (the report's mass switch: a closed
//! gripper within `attach_radius_m` of a resting payload takes it; in mid-air mode, within
//! `dsync_m` of a payload another UAV holds, the two share it). A payload let go within
//! `attach_radius_m` of a put point (a relay handover point or the final drop) is put down
//! there; anywhere else it falls under gravity until it lands on the surface below it, and
//! the mission has failed. The coordinator actor owns the referee, so that the actor run and
//! the plain run decide the same things in the same order.
//!
//! A payload resting on a platform stays supported there after a UAV grips it, until that UAV
//! has climbed `payload.lift_m` above its grip altitude (or dragged it off the platform's
//! edge): the UAV's plant takes the weight on in proportion to the climb ([`super::uav::PayloadContact::support_grip_ned`]) and reports the lift-off.
//! The payload leaves the platform then, never before, so a UAV that sags after the grip sags
//! onto an unloaded grip, not into the platform.
//!
//! Safety ([`super::safety`]) is part of the outcome: any contact with an obstacle, the ground,
//! the bounds or another UAV fails the mission, whatever else happened.
//!
//! The headline figures and how they are defined (each moves when the thing it names moves):
//! * **grip error** of a handover: the distance from where the receiver's centre is when it
//!   grips to where it should grip: the payload (relay), or the payload plus the planned
//!   meeting offset (mid-air: the receiver meets the giver `meet_offset_m` away);
//! * **put error** (relay): where the giver put the payload against the planned point;
//! * **sync time**: from the giver holding the payload at the handover point (holding it
//!   alone, its reference arrived at the point, within `attach_radius_m` of it) to the
//!   receiver's grip (two-phase mid-air: the moment both hold);
//! * **mass convergence**: from the moment the UAV carries the payload's whole weight alone
//!   (lift-off from a platform, or the giver letting go mid-air) until its estimate enters and
//!   then stays within 5 % of the payload's mass for the rest of its carry.

use glam::DVec3;
use serde::Serialize;

use crate::dynamics::payload::{Payload, PayloadState};
use crate::frames::ned_to_enu;
use crate::world::World;

use super::clock::TickClock;
use super::outcome::{Bound, Cause, EstimateNote, Fall, HoldNote, NoPickup, PickupAt, Stuck};
use super::planner::MissionPlan;
use super::protocol::{HoldCause, Phase, UavEvent};
use super::safety::{SafetyMonitor, TickPath};
use super::setup::{HandoverMode, MissionSetup};
use super::summary::{
    HandoverSummary, Outcome, OutcomeKind, PayloadSummary, SafetySummary, UavSummary,
};
use super::uav::{PayloadContact, UavTickReport};

/// Window after an attach in which the pickup transient is measured [s].
const PICKUP_WINDOW_S: f64 = 5.0;
/// Fastest relative motion between a gripper and the payload at which the gripper can close
/// on it [m/s].
const GRIP_MAX_RELATIVE_SPEED_M_S: f64 = 0.1;
/// A reference this close to the handover point has arrived there [m].
const ARRIVED_M: f64 = 1e-3;
/// Mass-convergence band: ±5 % of the true payload mass (issue 4).
const CONVERGENCE_BAND: f64 = 0.05;

/// Where the payload is, as the recorder sees it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PayloadSnapshot {
    /// Position, world NED [m].
    pub position_ned: DVec3,
    /// State.
    pub state: PayloadPhase,
}

/// Payload state with shared holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "state", content = "uav")]
pub enum PayloadPhase {
    /// On a surface.
    Resting,
    /// Held by one UAV.
    HeldBy(usize),
    /// Held by two UAVs (giver, receiver) during a two-phase mid-air handover.
    Shared(usize, usize),
    /// Falling.
    Falling,
}

#[derive(Debug, Clone, Default)]
struct UavMetrics {
    err_sq_sum: f64,
    samples: u64,
    max_err: f64,
    max_sag: f64,
    attach_t: Option<f64>,
    /// When it first carried the payload's whole weight alone [s].
    loaded_t: Option<f64>,
    peak_err_after: Option<f64>,
    peak_sag_after: Option<f64>,
    carried: bool,
    carry_done: bool,
    mass_estimate: Option<f64>,
    band_since: Option<f64>,
    first_in_band: Option<f64>,
    convergence: Option<f64>,
    holds: u32,
    gave_way: u32,
    replans: u32,
    /// When its current hold started (end of that tick) [s]; `None` while not holding.
    hold_from: Option<f64>,
    phase: Option<Phase>,
}

#[derive(Debug, Clone, Default)]
struct HandoverMetrics {
    /// The giver holding the payload at the point: its reference arrived there and it within
    /// `attach_radius_m` of it [s].
    giver_at_point: Option<f64>,
    attach_t: Option<f64>,
    grip_error: Option<f64>,
    put_error: Option<f64>,
    shared_from: Option<f64>,
    shared_s: Option<f64>,
    completed: bool,
}

#[derive(Debug, Clone)]
struct DropInfo {
    time_s: f64,
    uav: usize,
    from_ned: DVec3,
}

/// The ground-truth referee.
#[derive(Debug, Clone)]
pub struct Referee {
    names: Vec<String>,
    world: World,
    gravity: f64,
    tick_s: f64,
    max_ticks: u64,
    attach_radius: f64,
    dsync: f64,
    mode: HandoverMode,
    points: Vec<DVec3>,
    drop_ned: DVec3,
    drops_of: Vec<DVec3>,
    estimator_off: Vec<bool>,
    payload: Payload,
    holders: Vec<usize>,
    last_holder: Option<usize>,
    delivered: bool,
    drop: Option<DropInfo>,
    landed_after_drop: bool,
    uavs: Vec<UavMetrics>,
    handovers: Vec<HandoverMetrics>,
    /// Per handover: where the receiver should grip relative to the payload, NED [m]
    /// (mid-air: the planned meeting offset; relay: zero).
    grip_offsets: Vec<DVec3>,
    lift_m: f64,
    /// The payload rests on its platform although gripped (not yet lifted off); where the
    /// holder gripped it, NED [m].
    support_grip: Option<DVec3>,
    /// Every UAV's position at the end of the last tick, NED [m].
    last_positions: Vec<DVec3>,
    monitor: SafetyMonitor,
    outcome: Option<Outcome>,
    inherited: Vec<Option<f64>>,
}

impl Referee {
    /// The referee of `setup` flying `plan`, on `clock`.
    pub fn new(setup: &MissionSetup, plan: &MissionPlan, clock: &TickClock) -> Referee {
        let n = setup.uavs.len();
        let (tick_s, max_ticks) = (clock.tick_s, clock.max_ticks);
        let zone = zone_radius(setup);
        let mid_air = setup.handover.mode == HandoverMode::MidAir;
        let meeting: Vec<(usize, DVec3, f64)> = if mid_air {
            setup
                .handover
                .points_ned
                .iter()
                .enumerate()
                .map(|(h, &p)| (h, p, zone))
                .collect()
        } else {
            Vec::new()
        };
        let names: Vec<String> = setup.uavs.iter().map(|u| u.name.clone()).collect();
        let monitor = SafetyMonitor::new(
            names.clone(),
            setup.world.clone(),
            setup.uav_radius_m,
            clock.physics_dt_s,
            clock.physics_steps_per_tick as usize,
            &meeting,
            setup.handover.min_separation_m,
        );
        Referee {
            names,
            world: setup.world.clone(),
            gravity: setup.uavs[0].vehicle.gravity_m_s2,
            tick_s,
            max_ticks,
            attach_radius: setup.attach_radius_m,
            dsync: setup.handover.dsync_m,
            mode: setup.handover.mode,
            points: setup.handover.points_ned.clone(),
            drop_ned: setup.drop_ned,
            drops_of: (0..n).map(|i| setup.drop_of(i)).collect(),
            estimator_off: (0..n).map(|i| setup.estimator_is_off(i)).collect(),
            payload: Payload::resting(setup.payload_mass_kg, setup.pickup_ned),
            holders: Vec::new(),
            last_holder: None,
            delivered: false,
            drop: None,
            landed_after_drop: false,
            uavs: vec![UavMetrics::default(); n],
            handovers: vec![HandoverMetrics::default(); n - 1],
            grip_offsets: setup
                .handover
                .points_ned
                .iter()
                .zip(&plan.meeting_points_ned)
                .map(|(&p, &m)| if mid_air { m - p } else { DVec3::ZERO })
                .collect(),
            lift_m: setup.lift_m,
            support_grip: None,
            last_positions: setup.uavs.iter().map(|u| u.home_ned).collect(),
            monitor,
            outcome: None,
            inherited: vec![None; n - 1],
        }
    }

    /// Ground-truth contacts before the first tick (nobody holds the payload).
    pub fn initial_contacts(&self) -> Vec<PayloadContact> {
        vec![PayloadContact::default(); self.names.len()]
    }

    /// Records the mass the coordinator sent for inheritance at `handover`.
    pub fn note_inherited(&mut self, handover: usize, kg: f64) {
        if let Some(slot) = self.inherited.get_mut(handover)
            && slot.is_none()
        {
            *slot = Some(kg);
        }
    }

    /// Where the payload is.
    pub fn payload_snapshot(&self) -> PayloadSnapshot {
        let state = match (self.payload.state, self.holders.as_slice()) {
            (_, [a, b, ..]) => PayloadPhase::Shared(*a, *b),
            (_, [a]) => PayloadPhase::HeldBy(*a),
            (PayloadState::Falling, _) => PayloadPhase::Falling,
            _ => PayloadPhase::Resting,
        };
        PayloadSnapshot {
            position_ned: self.payload.position_ned,
            state,
        }
    }

    /// The outcome, once decided.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// Applies tick `k`'s reports (sorted by UAV): payload physics, metrics, safety, outcome.
    /// Returns the contacts for tick `k + 1`.
    pub fn step(&mut self, k: u64, reports: &[UavTickReport]) -> Vec<PayloadContact> {
        let t = (k + 1) as f64 * self.tick_s;
        // A diverged state fails the mission and never reaches a metric (no NaN in a report).
        let diverged = reports
            .iter()
            .find_map(|r| r.divergence().map(|what| (r, what)));
        if let Some((r, what)) = diverged {
            if self.outcome.is_none() {
                let cause = Cause::Diverged {
                    uav: self.names[r.uav].clone(),
                    time_s: r.time_s,
                    what,
                };
                self.outcome = Some(Outcome::new(OutcomeKind::Failed, cause, t));
            }
        } else {
            self.payload_physics(t, reports);
            self.metrics(t, reports);
            self.safety(k, t, reports);
            if self.outcome.is_none() {
                self.decide_outcome(k, t, reports);
            }
        }
        let share = self.payload.mass_kg / self.holders.len().max(1) as f64;
        (0..self.names.len())
            .map(|i| {
                let attached = self.holders.contains(&i);
                PayloadContact {
                    attached,
                    carried_kg: if attached { share } else { 0.0 },
                    shared: attached && self.holders.len() > 1,
                    support_grip_ned: if attached { self.support_grip } else { None },
                }
            })
            .collect()
    }

    fn put_point_near(&self, p: DVec3) -> Option<DVec3> {
        let relay_points = if self.mode == HandoverMode::Relay {
            self.points.as_slice()
        } else {
            &[]
        };
        relay_points
            .iter()
            .chain(std::iter::once(&self.drop_ned))
            .copied()
            .find(|q| q.distance(p) <= self.attach_radius)
    }

    fn payload_physics(&mut self, t: f64, reports: &[UavTickReport]) {
        // Attaches first, in UAV order, so that a receiver closing its gripper in the very
        // tick the giver opens its own takes the payload over (a clean hand-to-hand transfer).
        for r in reports {
            if !r.gripper_closed || self.holders.contains(&r.uav) || self.delivered {
                continue;
            }
            let p = r.state.position_ned;
            let reach = match (self.payload.state, self.holders.len()) {
                (PayloadState::Resting, 0) => self.attach_radius,
                (_, 1) if self.mode == HandoverMode::MidAir => self.dsync,
                _ => continue,
            };
            if p.distance(self.payload.position_ned) > reach {
                continue;
            }
            // A gripper closes on a payload that is nearly still relative to it: a giver
            // still gliding into the handover point is not caught on the move.
            let payload_v = if self.holders.is_empty() {
                DVec3::ZERO
            } else {
                self.payload.velocity_ned
            };
            if (r.state.velocity_ned - payload_v).length() > GRIP_MAX_RELATIVE_SPEED_M_S {
                continue;
            }
            if r.uav > 0 {
                let h = r.uav - 1;
                let should_grip = self.payload.position_ned + self.grip_offsets[h];
                let hm = &mut self.handovers[h];
                if !hm.completed {
                    hm.completed = true;
                    hm.attach_t = Some(t);
                    hm.grip_error = Some(p.distance(should_grip));
                }
            }
            let first = self.holders.is_empty();
            self.holders.push(r.uav);
            if first {
                // Gripped on its platform: the platform keeps the weight until the lift-off.
                if self.payload.state == PayloadState::Resting && self.lift_m > 0.0 {
                    self.support_grip = Some(p);
                } else {
                    self.payload.attach(r.uav, p, r.state.velocity_ned);
                }
            } else {
                // Shared hold; the payload stays with the giver.
                self.handovers
                    .get_mut(r.uav.wrapping_sub(1))
                    .into_iter()
                    .for_each(|h| h.shared_from = Some(t));
            }
            let m = &mut self.uavs[r.uav];
            if m.attach_t.is_none() {
                m.attach_t = Some(t);
                m.carried = true;
            }
        }
        // Lift-off: the holder has taken the whole weight off the platform.
        if self.support_grip.is_some()
            && let Some(&h) = self.holders.first()
            && let Some(r) = reports.get(h)
            && r.lifted_off_at_s.is_some()
            && r.gripper_closed
        {
            self.support_grip = None;
            self.payload
                .attach(h, r.state.position_ned, r.state.velocity_ned);
        }
        // Then releases: a gripper that opened lets go.
        for r in reports {
            if !r.gripper_closed && self.holders.contains(&r.uav) {
                self.holders.retain(|&h| h != r.uav);
                self.last_holder = Some(r.uav);
                if let Some(&other) = self.holders.first() {
                    // The other holder now carries it alone.
                    let p = reports
                        .get(other)
                        .map_or(self.payload.position_ned, |o| o.state.position_ned);
                    let v = reports
                        .get(other)
                        .map_or(DVec3::ZERO, |o| o.state.velocity_ned);
                    self.payload.attach(other, p, v);
                    self.close_shared(t, r.uav);
                } else if self.support_grip.take().is_some() {
                    // Let go before the lift-off: the payload never left its platform.
                } else {
                    self.payload.position_ned = r.state.position_ned;
                    self.payload.velocity_ned = r.state.velocity_ned;
                    match self.put_point_near(r.state.position_ned) {
                        Some(q) => {
                            self.payload.put_down(r.state.position_ned);
                            if q == self.drop_ned && r.uav + 1 == self.names.len() {
                                self.delivered = true;
                            }
                            if let Some(h) = self.points.iter().position(|&p| p == q)
                                && h == r.uav
                            {
                                let hm = &mut self.handovers[h];
                                hm.put_error.get_or_insert(r.state.position_ned.distance(q));
                            }
                        }
                        None => {
                            self.payload.drop_here();
                            if self.drop.is_none() {
                                self.drop = Some(DropInfo {
                                    time_s: t,
                                    uav: r.uav,
                                    from_ned: r.state.position_ned,
                                });
                            }
                        }
                    }
                }
                let m = &mut self.uavs[r.uav];
                m.carry_done = true;
            }
        }
        // Kinematics.
        if self.support_grip.is_some() {
            // Still on its platform.
        } else if let Some(&h) = self.holders.first() {
            if let Some(r) = reports.get(h) {
                self.payload
                    .carry(r.state.position_ned, r.state.velocity_ned);
            }
        } else if self.payload.state == PayloadState::Falling {
            let world = &self.world;
            self.payload
                .step_free(self.tick_s, self.gravity, |p| world.support_height_below(p));
            if self.payload.state == PayloadState::Resting {
                self.landed_after_drop = true;
            }
        }
    }

    fn close_shared(&mut self, t: f64, giver: usize) {
        if let Some(h) = self.handovers.get_mut(giver)
            && let Some(from) = h.shared_from
            && h.shared_s.is_none()
        {
            h.shared_s = Some(t - from);
        }
    }

    fn metrics(&mut self, t: f64, reports: &[UavTickReport]) {
        let true_mass = self.payload.mass_kg;
        let lifted = self.support_grip.is_none();
        for r in reports {
            let m = &mut self.uavs[r.uav];
            m.phase = Some(r.phase);
            match (r.holding, m.hold_from) {
                (true, None) => {
                    m.holds += 1;
                    m.hold_from = Some(r.time_s);
                }
                (false, Some(_)) => m.hold_from = None,
                _ => {}
            }
            m.gave_way += r
                .events
                .iter()
                .filter(|e| {
                    matches!(
                        e,
                        UavEvent::HoldStarted {
                            cause: HoldCause::Uav(_),
                            ..
                        }
                    )
                })
                .count() as u32;
            m.replans += r
                .events
                .iter()
                .filter(|e| matches!(e, UavEvent::Replanned { .. }))
                .count() as u32;
            let flying = !matches!(r.phase, Phase::Idle | Phase::Done);
            let sag = r.state.position_ned.z - r.reference.position_ned.z;
            if flying {
                m.err_sq_sum += r.position_error_m * r.position_error_m;
                m.samples += 1;
                m.max_err = m.max_err.max(r.position_error_m);
                m.max_sag = m.max_sag.max(sag);
            }
            let sole = self.holders.as_slice() == [r.uav];
            if sole && lifted && m.loaded_t.is_none() && !m.carry_done {
                // It carries the whole weight alone from now on: at the lift-off inside this
                // tick, or at the end of the tick that made it the sole holder.
                m.loaded_t = Some(r.lifted_off_at_s.unwrap_or(t).min(t));
            }
            if let Some(tl) = m.loaded_t
                && t - tl <= PICKUP_WINDOW_S
            {
                m.peak_err_after = Some(m.peak_err_after.unwrap_or(0.0).max(r.position_error_m));
                m.peak_sag_after = Some(m.peak_sag_after.unwrap_or(0.0).max(sag));
            }
            if self.holders.len() > 1 && self.holders.first() == Some(&r.uav) {
                // The giver shares the load now: its own carry (and estimate) is over.
                m.carry_done = true;
            }
            if r.attached && sole && lifted && !m.carry_done {
                m.mass_estimate = Some(r.payload_estimate_kg);
                let in_band =
                    (r.payload_estimate_kg - true_mass).abs() <= CONVERGENCE_BAND * true_mass;
                m.band_since = match (in_band, m.band_since) {
                    (true, None) => Some(t),
                    (true, s) => s,
                    (false, _) => None,
                };
                m.convergence = m.band_since.zip(m.loaded_t).map(|(s, a)| (s - a).max(0.0));
                if in_band && m.first_in_band.is_none() {
                    m.first_in_band = m.loaded_t.map(|a| (t - a).max(0.0));
                }
            }
        }
        // The giver at its handover point with the payload: the first tick end at which it
        // holds the payload alone, its reference has arrived at the point (its leg is over)
        // and it is within the attach radius of it.
        for h in 0..self.handovers.len() {
            let point = self.points[h];
            if self.handovers[h].giver_at_point.is_none()
                && !self.handovers[h].completed
                && self.holders.first() == Some(&h)
                && lifted
                && let Some(r) = reports.get(h)
                && r.reference.position_ned.distance(point) <= ARRIVED_M
                && r.state.position_ned.distance(point) <= self.attach_radius
            {
                self.handovers[h].giver_at_point = Some(t);
            }
        }
    }

    fn safety(&mut self, k: u64, t: f64, reports: &[UavTickReport]) {
        let paths: Vec<TickPath<'_>> = reports
            .iter()
            .map(|r| TickPath {
                start_ned: self.last_positions[r.uav],
                steps_ned: &r.path_ned,
            })
            .collect();
        self.monitor.check_tick(k, t, &paths);
        for r in reports {
            self.last_positions[r.uav] = r.state.position_ned;
        }
    }

    /// The mission ends when the payload has landed after a drop, when it is delivered and
    /// every UAV has landed, or at the time limit. Any contact on the way fails it: the cause
    /// then names the first contact, and the rest of the story follows.
    fn decide_outcome(&mut self, k: u64, t: f64, reports: &[UavTickReport]) {
        let all_done = reports.iter().all(|r| r.phase == Phase::Done);
        let (kind, cause) = if self.landed_after_drop {
            (OutcomeKind::Failed, self.fall_cause())
        } else if self.delivered && all_done {
            (
                OutcomeKind::Completed,
                Cause::Delivered {
                    uavs: self.names.len(),
                },
            )
        } else if k + 1 >= self.max_ticks {
            (
                OutcomeKind::Failed,
                Cause::TimeLimit {
                    limit_s: t,
                    stuck: self.stuck_at_time_limit(reports),
                },
            )
        } else {
            return;
        };
        let contacts = self.monitor.contacts();
        let outcome = match contacts.first() {
            None => Outcome::new(kind, cause, t),
            Some(first) => Outcome::new(
                OutcomeKind::Failed,
                Cause::Contact {
                    first: first.clone(),
                    more: contacts.len() - 1,
                    otherwise: Box::new(cause),
                },
                t,
            ),
        };
        self.outcome = Some(outcome);
    }

    fn fall_cause(&self) -> Cause {
        let Some(d) = &self.drop else {
            return Cause::PayloadFell { fall: None };
        };
        Cause::PayloadFell {
            fall: Some(Fall {
                giver: self.names[d.uav].clone(),
                let_go_s: d.time_s,
                from_put_point_m: d.from_ned.distance(self.drops_of[d.uav]),
                receiver: self.names.get(d.uav + 1).cloned(),
                fell_m: self.payload.position_ned.z - d.from_ned.z,
                landed_enu: ned_to_enu(self.payload.position_ned),
            }),
        }
    }

    fn estimate_note(&self, uav: usize, estimate_kg: f64) -> EstimateNote {
        if self.estimator_off[uav] {
            EstimateNote::EstimatorOff
        } else {
            EstimateNote::Estimate {
                estimate_kg,
                true_kg: self.payload.mass_kg,
            }
        }
    }

    fn stuck_at_time_limit(&self, reports: &[UavTickReport]) -> Stuck {
        let n = self.names.len();
        let bound = |i: usize| {
            if i + 1 == n {
                Bound::DropPoint
            } else {
                Bound::HandoverPoint
            }
        };
        if let Some(&i) = self.holders.first()
            && let Some(r) = reports.get(i)
        {
            let uav = self.names[i].clone();
            let estimate = self.estimate_note(i, r.payload_estimate_kg);
            let hold = self.hold_note(r);
            let offset_ned = r.state.position_ned - self.drops_of[i];
            return match r.phase {
                Phase::Handover => Stuck::NeverReleased {
                    uav,
                    at: bound(i),
                    offset_ned,
                    estimate,
                    hold,
                },
                Phase::Pickup => Stuck::NeverLeftPickup {
                    uav,
                    offset_ned: r.state.position_ned - r.reference.position_ned,
                    estimate,
                    hold,
                },
                phase => Stuck::StillCarrying {
                    uav,
                    phase,
                    towards: bound(i),
                    offset_ned,
                    estimate,
                    hold,
                },
            };
        }
        if !self.delivered {
            let next = self.last_holder.map_or(0, |g| g + 1).min(n - 1);
            let (target, at) = if next == 0 {
                (self.payload.position_ned, PickupAt::Platform)
            } else {
                (self.points[next - 1], PickupAt::HandoverPoint)
            };
            if let Some(r) = reports.get(next) {
                let offset_ned = r.state.position_ned - target;
                let why = match r.phase {
                    Phase::Idle => NoPickup::NeverDeparted,
                    Phase::Pickup if r.gripper_closed => NoPickup::GripperClosed { offset_ned },
                    Phase::Pickup => NoPickup::Waited { offset_ned },
                    phase => NoPickup::InPhase { phase, offset_ned },
                };
                return Stuck::NeverPickedUp {
                    uav: self.names[next].clone(),
                    at,
                    why,
                    hold: self.hold_note(r),
                };
            }
        }
        for r in reports {
            if r.phase != Phase::Done {
                return Stuck::NeverLanded {
                    uav: self.names[r.uav].clone(),
                    phase: r.phase,
                    offset_ned: r.state.position_ned - r.reference.position_ned,
                    hold: self.hold_note(r),
                };
            }
        }
        Stuck::Unfinished
    }

    /// The hold in progress when the UAV of `r` is holding at the end.
    fn hold_note(&self, r: &UavTickReport) -> Option<HoldNote> {
        let since_s = self.uavs[r.uav].hold_from.filter(|_| r.holding)?;
        Some(HoldNote {
            since_s,
            giving_way_to: r.traffic.giving_way_to.map(|j| {
                self.names
                    .get(j)
                    .map_or_else(|| "another UAV".to_owned(), Clone::clone)
            }),
        })
    }

    /// Figures per UAV.
    pub fn uav_summaries(&self) -> Vec<UavSummary> {
        self.uavs
            .iter()
            .enumerate()
            .map(|(i, m)| UavSummary {
                id: self.names[i].clone(),
                rms_position_error_m: if m.samples > 0 {
                    (m.err_sq_sum / m.samples as f64).sqrt()
                } else {
                    0.0
                },
                max_position_error_m: m.max_err,
                max_z_sag_m: m.max_sag,
                peak_error_after_pickup_m: m.peak_err_after,
                peak_z_sag_after_pickup_m: m.peak_sag_after,
                mass_true_kg: m.carried.then_some(self.payload.mass_kg),
                mass_estimate_kg: m.mass_estimate,
                mass_convergence_s: m.convergence,
                mass_first_within_band_s: m.first_in_band,
                holds: m.holds,
                gave_way: m.gave_way,
                replans: m.replans,
                final_phase: m.phase.map_or("idle", Phase::name).to_string(),
            })
            .collect()
    }

    /// Figures per handover.
    pub fn handover_summaries(&self, protocol: &str) -> Vec<HandoverSummary> {
        self.handovers
            .iter()
            .enumerate()
            .map(|(h, m)| HandoverSummary {
                from: self.names[h].clone(),
                to: self.names[h + 1].clone(),
                mode: super::setup::mode_name(self.mode).into(),
                protocol: protocol.into(),
                grip_error_m: m.grip_error,
                put_error_m: m.put_error,
                // A receiver that gripped before the giver had arrived waited 0 s.
                sync_time_s: m
                    .attach_t
                    .map(|a| m.giver_at_point.map_or(0.0, |g| (a - g).max(0.0))),
                shared_hold_s: m.shared_s,
                inherited_mass_kg: self.inherited[h],
                completed: m.completed,
            })
            .collect()
    }

    /// Where the payload ended.
    pub fn payload_summary(&self) -> PayloadSummary {
        let p = ned_to_enu(self.payload.position_ned);
        let state = match self.payload_snapshot().state {
            PayloadPhase::Resting => "resting".to_string(),
            PayloadPhase::HeldBy(i) => format!("held by {}", self.names[i]),
            PayloadPhase::Shared(a, b) => {
                format!("shared by {} and {}", self.names[a], self.names[b])
            }
            PayloadPhase::Falling => "falling".to_string(),
        };
        PayloadSummary {
            delivered: self.delivered,
            dropped: self.drop.is_some(),
            final_position: [p.x, p.y, p.z],
            state,
        }
    }

    /// Separation and contacts.
    pub fn safety_summary(&self) -> SafetySummary {
        SafetySummary {
            min_separation_m: self.monitor.min_separation_m(),
            contacts: self.monitor.contacts(),
        }
    }
}

/// The handover zone: a sphere around the handover point that holds both mid-air meeting
/// positions (giver at the point, receiver `meet_offset_m` away) with `attach_radius_m` to
/// spare, and at least `dsync_m` [m].
pub fn zone_radius(setup: &MissionSetup) -> f64 {
    let mut r = setup.handover.dsync_m;
    if setup.handover.mode == HandoverMode::MidAir {
        r = r.max(setup.handover.meet_offset_m + setup.attach_radius_m);
    }
    r
}

/// "1.09 m below", "0.40 m above" or "2.31 m from" (NED offset of a UAV from a point).
pub fn describe_offset(d_ned: DVec3) -> String {
    let len = d_ned.length();
    if d_ned.z.abs() >= 0.7 * len && len > 0.0 {
        let dir = if d_ned.z > 0.0 { "below" } else { "above" };
        format!("{:.2} m {dir}", d_ned.z.abs())
    } else {
        format!("{len:.2} m from")
    }
}
