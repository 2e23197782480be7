//! The ground station: departure synchronization, the handover protocol, mass inheritance.
//!
//! Its decisions use **only radio traffic** (telemetry and events delivered by the link),
//! so it acts on a delayed, possibly lossy picture of the world, as a real ground station
//! does. Commands are idempotent and resent every `resend_ticks` until telemetry shows their
//! effect. Ground truth (the [`super::Referee`]) is not the coordinator's: it belongs to the
//! environment ([`super::lockstep::Environment`]) and never influences a decision.
//!
//! Per handover `h` (its giver and receiver from [`super::Roles`], point `H`):
//! * departure — `arrive-together`: once the giver reports its start, the receiver is told to
//!   depart at `t_giver_arrival − t_receiver_to_zone` (relay: to its standoff point beside
//!   `H`; mid-air: to its meeting point), the giver's arrival predicted from its plan and what
//!   it reports (start, new paths, transport start); while the receiver still waits on its pad
//!   it is told again whenever that prediction moves by more than a tick. `on-put-down` (the
//!   report): the receiver departs when the giver's release is heard (mid-air: when the giver
//!   is seen within `dsync_m` of `H`).
//! * relay, two-phase: the giver puts the payload down by itself (mass switch) and moves out,
//!   level, away from the receiver's standoff; when its release is heard and it is seen on its
//!   way out (phase `return`, and moving level at [`GIVER_MOVING_M_S`] or more, or already
//!   [`giver_clear_m`] from `H`), the receiver gets `PickupClear` and moves in. Both level
//!   moves are the same septic over the standoff distance and the giver's starts first, so
//!   the two stay at least that far apart (the planner's `RELAY_STANDOFF_M`). Being in phase
//!   `return` is not enough: a giver may stand at the platform in it, held by the traffic
//!   rules for a UAV it does not hear (its link blacked out), and a receiver cleared then
//!   moves in onto it.
//! * relay, distance-trigger: when the giver is seen within `dsync_m` of `H`: `Release` to
//!   the giver and `PickupClear` to the receiver at once.
//! * mid-air, two-phase: the receiver grips by itself when within reach; when its `Attached`
//!   is heard, the giver gets `Release` (which it obeys only while it feels the receiver
//!   holding too: a stray `Release` cannot drop the payload).
//! * mid-air, distance-trigger (the article): when the giver is seen in the handover zone
//!   and the pair within `dsync_m` of each other:
//!   `Release` to the giver and `Grip` to the receiver at once.
//! * inheritance: the giver's estimate (at release for relay; when it was first seen in the
//!   zone for mid-air) goes to the receiver's estimator.

use glam::DVec3;
use serde::Serialize;

use super::clock::TickClock;
use super::planner::standoff_distance_m;
use super::planner::{Leg, LegTrajectory, MissionPlan};
use super::protocol::{
    Command, CoordinatorEvent, Endpoint, HeardVia, Phase, Progress, RadioBody, RadioMessage,
    Telemetry,
};
use super::referee::zone_radius;
use super::roles::{Handover, Roles};
use super::setup::{
    HandoverMode, HandoverProtocol, MissionSetup, SyncRule, TRAFFIC_SEPARATION_MARGIN_M,
    worst_round_trip_s,
};

mod view;
pub use view::{CoordinatorView, HandoverState, HeardUav, OutstandingSend};

/// Smallest resend period [s].
const MIN_RESEND_S: f64 = 0.5;

/// The level speed at which a relay giver in phase `return` is seen to be on its way out
/// [m/s]: its exit's septic reaches it about a sixth of the way into the move (2.5 cm out);
/// seven times the on-board sensor-noise fault's velocity noise of the campaigns
/// (0.036 m/s), so a giver standing at the platform is not taken for one leaving.
pub const GIVER_MOVING_M_S: f64 = 0.25;

/// How far from its handover point a relay giver in phase `return` must be seen, if it is not
/// seen moving, before the receiver is cleared to move in [m]: the traffic rules' passing distance (both spheres plus
/// [`TRAFFIC_SEPARATION_MARGIN_M`]), so a giver held there keeps the pair as far apart as the
/// traffic rules would, capped at 90 % of the giver's exit ([`standoff_distance_m`], where
/// its level move out ends) so that a giver standing at the exit's end is seen there through
/// the position noise.
pub fn giver_clear_m(setup: &MissionSetup) -> f64 {
    let passing = 2.0 * setup.uav_radius_m + TRAFFIC_SEPARATION_MARGIN_M;
    passing.min(0.9 * standoff_distance_m(HandoverMode::Relay))
}

/// What the coordinator hands back at the end of a tick (nothing, from a coordinator that
/// crashed and was not restarted).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct CoordinatorOutput {
    /// Radio messages to send, in order.
    pub outgoing: Vec<RadioMessage>,
    /// What the coordinator decided and heard at this tick, in order (for logs and the
    /// recording; nothing in the mission reads it).
    pub events: Vec<CoordinatorEvent>,
}

#[derive(Debug, Clone, Default)]
struct UavView {
    telemetry: Option<Telemetry>,
    telemetry_tick: u64,
    /// What it has done, merged from its events and every telemetry message's copy.
    progress: Progress,
}

impl UavView {
    fn mission_start_s(&self) -> Option<f64> {
        self.progress.leg_started_s[Leg::ToPickup.index()]
    }

    fn transport_start_s(&self) -> Option<f64> {
        self.progress.leg_started_s[Leg::Transport.index()]
    }

    fn released_s(&self) -> Option<f64> {
        self.progress.released.map(|r| r.at.time_s)
    }
}

#[derive(Debug, Clone, Default)]
struct HandoverCtl {
    /// Start time of the last `Depart` sent to the receiver [s].
    depart_start_s: Option<f64>,
    triggered: bool,
    inherit_sent: bool,
    giver_zone_estimate: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Until {
    Departed(usize),
    Attached(usize),
    Released(usize),
    /// The receiver's estimator holds the mass of handover `h`.
    Inherited(usize),
}

#[derive(Debug, Clone)]
struct Outstanding {
    to: Endpoint,
    body: RadioBody,
    next_tick: u64,
    until: Until,
    /// Times sent so far.
    sends: u32,
}

/// The mission coordinator.
#[derive(Debug, Clone)]
pub struct Coordinator {
    clock: TickClock,
    mode: HandoverMode,
    protocol: HandoverProtocol,
    sync: SyncRule,
    inherit: bool,
    dsync: f64,
    zone_radius: f64,
    /// How far from the handover point a relay giver must be seen before the receiver is
    /// cleared to move in [m] ([`giver_clear_m`]).
    giver_clear_m: f64,
    points: Vec<DVec3>,
    meets: Vec<DVec3>,
    leg_durations: Vec<Vec<f64>>,
    /// Per UAV: leg-local time of leg 0 at which the payload attaches (the reference within
    /// the attach radius of the pickup), where its take pause starts [s].
    attach_times: Vec<f64>,
    standby_times: Vec<f64>,
    /// Each UAV's first-leg departure when the legs were planned in time: the receiver
    /// departs then, its plan's waits being timed from it (no correction in flight).
    planned_departures_s: Option<Vec<f64>>,
    resend_ticks: u64,
    pause_s: f64,
    views: Vec<UavView>,
    /// Who gives to whom at each handover.
    roles: Roles,
    handovers: Vec<HandoverCtl>,
    outstanding: Vec<Outstanding>,
    /// Events of the current tick, handed out by `end_of_tick`.
    events: Vec<CoordinatorEvent>,
}

impl Coordinator {
    /// The coordinator of `setup` flying `plan`.
    pub fn new(setup: &MissionSetup, plan: &MissionPlan, clock: TickClock) -> Coordinator {
        let n = setup.uavs.len();
        let worst_rtt_s = worst_round_trip_s(&setup.links);
        let resend_ticks = ((worst_rtt_s.max(MIN_RESEND_S)) / clock.tick_s).ceil() as u64 + 1;
        Coordinator {
            clock,
            mode: setup.handover.mode,
            protocol: setup.handover.protocol,
            sync: setup.handover.sync,
            inherit: setup.handover.inherit_mass,
            dsync: setup.handover.dsync_m,
            zone_radius: zone_radius(setup),
            giver_clear_m: giver_clear_m(setup),
            points: setup.handover.points_ned.clone(),
            meets: plan.meeting_points_ned.clone(),
            leg_durations: plan
                .legs
                .iter()
                .map(|l| l.iter().map(LegTrajectory::duration_s).collect())
                .collect(),
            attach_times: plan
                .legs
                .iter()
                .map(|l| l[0].within_of_end_s(setup.attach_radius_m))
                .collect(),
            standby_times: plan
                .legs
                .iter()
                .map(|l| l[0].final_approach_start_s())
                .collect(),
            planned_departures_s: plan
                .departures_s
                .as_ref()
                .map(|d| d.iter().map(|legs| legs[0]).collect()),
            resend_ticks,
            pause_s: setup.trajectory.pause_s,
            views: vec![UavView::default(); n],
            handovers: vec![HandoverCtl::default(); setup.roles.handover_count()],
            roles: setup.roles.clone(),
            outstanding: Vec::new(),
            events: Vec::new(),
        }
    }

    /// The mid-air meeting points (handover points in relay mode), world NED [m].
    pub fn meeting_points_ned(&self) -> &[DVec3] {
        &self.meets
    }

    /// End of tick `k`: decisions from `delivered` (radio messages for the coordinator, in
    /// delivery order).
    pub fn end_of_tick(&mut self, k: u64, delivered: &[RadioMessage]) -> CoordinatorOutput {
        for m in delivered {
            self.ingest(m);
        }
        let mut outgoing = Vec::new();
        for h in 0..self.handovers.len() {
            self.decide(k, h);
        }
        self.resend(k, &mut outgoing);
        CoordinatorOutput {
            outgoing,
            events: std::mem::take(&mut self.events),
        }
    }

    fn ingest(&mut self, m: &RadioMessage) {
        let Endpoint::Uav(i) = m.from else { return };
        if i >= self.views.len() {
            return;
        }
        // Both an event and telemetry's copy of the progress are merged: whichever arrives
        // first tells, the other changes nothing (the radio may lose, reorder or repeat).
        let (heard, via) = match m.body {
            RadioBody::Telemetry(t) => {
                let view = &mut self.views[i];
                // Jitter may reorder: keep the newest position report.
                if view.telemetry.is_none() || m.sent_tick >= view.telemetry_tick {
                    view.telemetry = Some(t);
                    view.telemetry_tick = m.sent_tick;
                }
                (t.progress, HeardVia::Telemetry)
            }
            RadioBody::Event(event) => {
                let mut p = self.views[i].progress;
                p.record(&event);
                (p, HeardVia::Event)
            }
            _ => return,
        };
        for event in heard.news_since(&self.views[i].progress) {
            self.events
                .push(CoordinatorEvent::Heard { uav: i, event, via });
        }
        let released_before = self.views[i].progress.released.is_some();
        self.views[i].progress.merge(&heard);
        if let Some(r) = self.views[i].progress.released
            && !released_before
            && self.mode == HandoverMode::Relay
            && let Some(h) = self.roles.gives_at(i)
            && let Some(ctl) = self.handovers.get_mut(h)
        {
            ctl.giver_zone_estimate = Some(r.payload_estimate_kg);
        }
    }

    fn satisfied(&self, until: Until) -> bool {
        match until {
            Until::Departed(i) => self.views[i]
                .telemetry
                .is_some_and(|t| t.phase != Phase::Idle),
            Until::Attached(i) => {
                self.views[i].progress.attached.is_some()
                    || self.views[i].telemetry.is_some_and(|t| t.attached)
            }
            Until::Released(i) => self.views[i].progress.released.is_some(),
            Until::Inherited(h) => self.views[self.roles.handover(h).receiver]
                .progress
                .inherited_handover
                .is_some_and(|got| got >= h),
        }
    }

    fn command(&mut self, k: u64, to: Endpoint, body: RadioBody, until: Until) {
        self.outstanding.push(Outstanding {
            to,
            body,
            next_tick: k,
            until,
            sends: 0,
        });
    }

    fn send_inherit(&mut self, k: u64, h: usize, kg: f64) {
        if !self.inherit || self.handovers[h].inherit_sent {
            return;
        }
        self.handovers[h].inherit_sent = true;
        self.command(
            k,
            Endpoint::Estimator(self.roles.handover(h).receiver),
            RadioBody::InheritMass {
                handover: h,
                payload_mass_kg: kg,
            },
            Until::Inherited(h),
        );
    }

    fn decide(&mut self, k: u64, h: usize) {
        let Handover {
            giver: g,
            receiver: r,
        } = self.roles.handover(h);
        let now = self.clock.time_s(k + 1);
        let point = self.points[h];
        let giver = self.views[g].telemetry;
        let receiver = self.views[r].telemetry;
        let giver_dist = giver.map(|t| t.position_ned.distance(point));
        if self.mode == HandoverMode::MidAir
            && self.handovers[h].giver_zone_estimate.is_none()
            && let Some(t) = giver
            && t.attached
            && t.position_ned.distance(point) <= self.zone_radius
        {
            self.handovers[h].giver_zone_estimate = Some(t.payload_estimate_kg);
        }

        // Departure of the receiver: sent once the giver's timing is known, and sent again
        // (the earlier command withdrawn) while the receiver still waits on its pad if news of
        // the giver, a new path or its transport start, moves the predicted arrival by more
        // than a tick.
        let last = self.handovers[h].depart_start_s;
        let waiting = !self.satisfied(Until::Departed(r));
        if last.is_none() || (waiting && self.sync == SyncRule::ArriveTogether) {
            let start = match (self.sync, self.mode) {
                (SyncRule::ArriveTogether, _) if self.planned_departures_s.is_some() => {
                    self.planned_departures_s.as_ref().map(|d| d[r])
                }
                (SyncRule::ArriveTogether, _) => self.predicted_arrival_s(g).map(|giver_arrival| {
                    let to_zone = match self.mode {
                        HandoverMode::Relay => self.standby_times[r],
                        HandoverMode::MidAir => self.leg_durations[r][0],
                    };
                    giver_arrival - to_zone
                }),
                (SyncRule::OnPutDown, HandoverMode::Relay) => {
                    self.views[g].released_s().map(|_| now)
                }
                (SyncRule::OnPutDown, HandoverMode::MidAir) => {
                    giver_dist.filter(|&d| d <= self.dsync).map(|_| now)
                }
            };
            if let Some(start_time_s) = start
                && last.is_none_or(|s| (s - start_time_s).abs() > self.clock.tick_s)
            {
                let to = Endpoint::Uav(r);
                self.outstanding.retain(|o| {
                    !(o.to == to && matches!(o.body, RadioBody::Command(Command::Depart { .. })))
                });
                self.handovers[h].depart_start_s = Some(start_time_s);
                self.command(
                    k,
                    to,
                    RadioBody::Command(Command::Depart { start_time_s }),
                    Until::Departed(r),
                );
            }
        }

        if self.mode == HandoverMode::MidAir
            && let Some(kg) = self.handovers[h].giver_zone_estimate
            && receiver.is_some_and(|t| t.position_ned.distance(point) <= self.zone_radius)
        {
            self.send_inherit(k, h, kg);
        }
        if self.handovers[h].triggered {
            return;
        }
        match (self.mode, self.protocol) {
            (HandoverMode::Relay, HandoverProtocol::TwoPhase) => {
                let out_of_the_way = giver.is_some_and(|t| {
                    let level_speed = t.velocity_ned.truncate().length();
                    t.phase >= Phase::Return
                        && (level_speed >= GIVER_MOVING_M_S
                            || t.position_ned.distance(point) >= self.giver_clear_m)
                });
                if self.views[g].released_s().is_some() && out_of_the_way {
                    self.handovers[h].triggered = true;
                    self.command(
                        k,
                        Endpoint::Uav(r),
                        RadioBody::Command(Command::PickupClear),
                        Until::Attached(r),
                    );
                    if let Some(kg) = self.handovers[h].giver_zone_estimate {
                        self.send_inherit(k, h, kg);
                    }
                }
            }
            (HandoverMode::Relay, HandoverProtocol::DistanceTrigger) => {
                if let (Some(t), Some(d)) = (giver, giver_dist)
                    && t.attached
                    && d <= self.dsync
                {
                    self.trigger(k, h, Command::PickupClear, t.payload_estimate_kg);
                }
            }
            (HandoverMode::MidAir, HandoverProtocol::TwoPhase) => {
                if self.satisfied(Until::Attached(r)) {
                    self.handovers[h].triggered = true;
                    self.command(
                        k,
                        Endpoint::Uav(g),
                        RadioBody::Command(Command::Release),
                        Until::Released(g),
                    );
                }
            }
            (HandoverMode::MidAir, HandoverProtocol::DistanceTrigger) => {
                if let (Some(tg), Some(tr)) = (giver, receiver)
                    && tg.attached
                    && tg.position_ned.distance(point) <= self.zone_radius
                    && tg.position_ned.distance(tr.position_ned) <= self.dsync
                {
                    let kg = self.handovers[h]
                        .giver_zone_estimate
                        .unwrap_or(tg.payload_estimate_kg);
                    self.trigger(k, h, Command::Grip, kg);
                }
            }
        }
    }

    /// The distance trigger of handover `h` (the article's rule): `Release` to the giver and
    /// `to_receiver` (`PickupClear` on a platform, `Grip` mid-air) to the receiver at once,
    /// and the giver's estimate `kg` to the receiver's estimator.
    fn trigger(&mut self, k: u64, h: usize, to_receiver: Command, kg: f64) {
        let Handover {
            giver: g,
            receiver: r,
        } = self.roles.handover(h);
        self.handovers[h].triggered = true;
        self.command(
            k,
            Endpoint::Uav(g),
            RadioBody::Command(Command::Release),
            Until::Released(g),
        );
        self.command(
            k,
            Endpoint::Uav(r),
            RadioBody::Command(to_receiver),
            Until::Attached(r),
        );
        self.send_inherit(k, h, kg);
    }

    /// When the giver `g` should reach its handover point, from what has been heard: its
    /// transport start, or else its mission start (or its last new path for leg 0) plus the
    /// time to attach at the pickup (the take pause starts there, before leg 0 ends), the
    /// pause and leg 1.
    /// An early departure costs the receiver a wait at its standoff or meeting point; a late
    /// one costs the giver a wait holding the payload, so the earliest news is used.
    fn predicted_arrival_s(&self, g: usize) -> Option<f64> {
        let d = &self.leg_durations[g];
        let v = &self.views[g];
        // Attach time on leg 0: planned, or, after a new path, as far before its end as the
        // planned attach was before the planned end (a replan keeps the final approach).
        let attach_s = match v.progress.to_pickup_replanned {
            Some((t, duration_s)) => Some(t + duration_s - (d[0] - self.attach_times[g])),
            None => v.mission_start_s().map(|t| t + self.attach_times[g]),
        };
        v.transport_start_s()
            .map(|t| t + d[1])
            .or_else(|| attach_s.map(|t| t + self.pause_s + d[1]))
    }

    fn resend(&mut self, k: u64, outgoing: &mut Vec<RadioMessage>) {
        let satisfied: Vec<bool> = self
            .outstanding
            .iter()
            .map(|o| self.satisfied(o.until))
            .collect();
        let mut keep = Vec::with_capacity(self.outstanding.len());
        for (mut o, done) in std::mem::take(&mut self.outstanding)
            .into_iter()
            .zip(satisfied)
        {
            if done {
                self.events.push(CoordinatorEvent::Confirmed {
                    to: o.to,
                    body: o.body,
                    sends: o.sends,
                });
                continue;
            }
            if k >= o.next_tick {
                outgoing.push(RadioMessage {
                    from: Endpoint::Coordinator,
                    to: o.to,
                    sent_tick: k,
                    body: o.body.clone(),
                });
                o.next_tick = k + self.resend_ticks;
                o.sends += 1;
                self.events.push(if o.sends == 1 {
                    CoordinatorEvent::Issued {
                        to: o.to,
                        body: o.body.clone(),
                    }
                } else {
                    CoordinatorEvent::Resent {
                        to: o.to,
                        body: o.body.clone(),
                        sends: o.sends,
                    }
                });
            }
            keep.push(o);
        }
        self.outstanding = keep;
    }
}
