//! One UAV's flight software (phases, decisions, holds, replans, the radio): the UAV agent.
//! Its [`Vehicle`] (plant, autopilot, gripper, the physical faults on board) is the
//! environment's ([`super::PhysicalWorld`]).
//!
//! The software commands the vehicle through the vehicle's small interface (start a leg,
//! retarget the speed factor, open the gate, adopt a replanned leg, close or open the
//! gripper, land) and reads what the vehicle's sensors report. A crash of the software
//! ([`FlightSoftware::crashed`]) touches only the software: the vehicle flies on.
//!
//! Inside one lockstep tick the environment flies the vehicle `physics_steps_per_tick`
//! physics steps ([`Vehicle::fly`]: RK4 at 1 kHz, the controller every `control_every_steps`
//! steps on the reference of that instant). Decisions (start a leg, close or open the
//! gripper, finish) are taken at the tick's start ([`FlightSoftware::begin`]), from the
//! previous tick's information, and again at the physics step where a radio message arrives
//! inside the tick ([`FlightSoftware::wake`]: the world stops the vehicle there); the tick
//! ends with [`FlightSoftware::end`].
//!
//! Rooms: this file holds the software and its radio commands; `tick` its three calls of a
//! tick; [`report`] what a UAV is given and reports; `decide` the phases and decisions; `way`
//! the holds for movers and other UAVs, replan requests and the traffic broadcast.
//!
//! Each leg's trajectory is in leg-local time. The vehicle advances a *leg clock* `τ` at the
//! rate of a speed factor `s ∈ [−1, 1]` (`τ̇ = s`), which the software ramps smoothly down
//! when a moving obstacle will cross the path within the horizon or another UAV has the
//! right of way ([`super::traffic`]) (a hold; to −1, backing up along the path, where a mover
//! would sweep the UAV standing still) and back up to 1 when the way is clear;
//! the reference then follows the chain rule, evaluated at every controller update
//! ([`super::time_scaling`] says why both matter). The leg clock also stops at a
//! *gate*: a relay receiver waits at its standoff point (level with the handover point, 1 m
//! out, where its planned leg ends and the septic law is at rest) until the
//! coordinator clears it to move in.

use glam::DVec3;

use crate::dynamics::QuadState;
use crate::world::World;

use super::clock::TickClock;
use super::estimator_unit::EstimatorSample;
use super::link::Delivery;
use super::planner::{Leg, LegId, ReplanReply, ReplanRequest};
use super::protocol::{
    Command, Endpoint, HoldCause, Phase, Progress, RadioBody, RadioMessage, Telemetry, UavEvent,
};
use super::setup::{HandoverMode, HandoverProtocol, MissionSetup};
use super::time_scaling::SpeedProfile;
use super::traffic::{TrafficRules, TrafficSignal};
use super::vehicle::{Flown, Vehicle, Wake};

use tick::TickWork;

mod decide;
mod promise;
mod report;
mod tick;
mod way;

pub use super::vehicle::RecordSample;
pub use report::{
    PayloadContact, RUNAWAY_DISTANCE_M, RUNAWAY_RATE_RAD_S, RUNAWAY_SPEED_M_S, UavTickInput,
    UavTickReport,
};

/// How this UAV takes part in the relay.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Role {
    home_ned: DVec3,
    drop_ned: DVec3,
    /// How it receives the payload (`None`: the first UAV, payload on its platform).
    receive: Option<(HandoverMode, HandoverProtocol)>,
    /// How it gives it (`None`: the last UAV, puts it down at the final drop).
    give: Option<(HandoverMode, HandoverProtocol)>,
    pause_s: f64,
    attach_radius_m: f64,
    /// Mid-air, two-phase: the longest shared hold before the receiver lets go [s].
    shared_hold_timeout_s: f64,
    /// Mid-air, two-phase: the receiver's wait after an aborted hold [s].
    regrip_after_s: f64,
    /// When it departs on its own (the first carrier: 0; a transit: its `depart_after_s`;
    /// `None`: a receiver, told by the coordinator) [s].
    own_departure_s: Option<f64>,
    /// Its first leg ([`crate::mission::Roles::legs`]).
    first_leg: Leg,
    /// It carries in a team: it lets go once its hook feels the team's load set down.
    team_member: bool,
}

/// Distance to home under which a finished UAV counts as landed [m].
const LANDED_DISTANCE_M: f64 = 0.3;
/// Speed under which a finished UAV counts as landed [m/s].
const LANDED_SPEED_M_S: f64 = 0.3;
/// Time for the hold speed factor to go from 1 to 0 or back [s]. The ramp adds `ṡ·ṗ` (up to
/// `1.875/T · |ṗ|`) to the reference acceleration: 1.25 |ṗ| m/s² at 1.5 s.
const HOLD_RAMP_S: f64 = 1.5;
/// Spacing of the look-ahead samples of the moving-obstacle check [s].
const LOOKAHEAD_STEP_S: f64 = 0.25;
/// Clearance a UAV's predicted path keeps from moving obstacles beyond its sphere [m] (the
/// tracking error while it brakes or backs up, and the 0.25 s between look-ahead samples).
const MOVER_MARGIN_M: f64 = 0.15;
/// Speed factor under which a holding UAV may back up along its path.
const BACK_UP_BELOW_SPEED: f64 = 0.2;
/// How long the point where a hold stops must stay clear of moving obstacles after the
/// horizon [s].
const STAND_CHECK_S: f64 = 10.0;
/// How far ahead a way is followed to a haven, a stretch where the UAV could stop and
/// stand clear of the moving obstacles [s].
const HAVEN_HORIZON_S: f64 = 15.0;
/// Time between two moving-obstacle checks (rounded to whole ticks, at least one) [s].
const MOVER_CHECK_PERIOD_S: f64 = 0.1;

/// A UAV's mission software: phases, decisions, holds, replans, radio in and out, its flight
/// log, and what it was told. It owns no physics: it commands a [`Vehicle`].
#[derive(Debug, Clone)]
pub struct FlightSoftware {
    index: usize,
    clock: TickClock,
    role: Role,
    /// The world: its movers for the hold.
    world: World,
    uav_radius_m: f64,
    /// Look-ahead samples over `sim.mover_horizon_s`, `LOOKAHEAD_STEP_S` apart.
    lookahead_steps: usize,
    /// Who gives way to whom among the UAVs; `None` without deconfliction.
    traffic_rules: Option<TrafficRules>,
    /// Ticks between two moving-obstacle checks.
    mover_check_every_ticks: u64,
    /// The delay-check window `Δ` [s] (`None`: changes of motion take effect at once).
    check_window_s: Option<f64>,
    /// Changes of the speed factor waiting for the delay check, in time order.
    promised: Vec<promise::Promised>,
    /// Changes made at once for safety, before the promise ran out.
    broken_promises: u32,
    /// Its top speed as receivers assume it, broadcast with its signal [m/s].
    top_speed_m_s: f64,
    /// The departure time the coordinator last commanded [s] (with the delay check the UAV
    /// may leave later: `depart_at_s`).
    depart_commanded_s: Option<f64>,

    phase: Phase,
    holding: bool,
    /// The UAV this one holds for (its hold gives way to it).
    giving_way_to: Option<usize>,
    holds: u32,
    hold_since_s: Option<f64>,
    replan_after_s: f64,
    replan_pending: bool,
    replans: u32,
    depart_at_s: Option<f64>,
    /// Send tick of the `Depart` command taken (a newer one re-times the departure; an older
    /// copy that the radio's jitter delivers late is ignored).
    depart_sent_tick: Option<u64>,
    grip_commanded: bool,
    release_commanded: bool,
    attached: bool,
    /// It holds the payload together with another UAV (it feels the shared weight).
    shared: bool,
    /// Start of the current shared hold (the start of the first tick it felt it) [s]. Giver
    /// and receiver feel it from the same tick, so both know when the receiver will let go.
    shared_since_s: Option<f64>,
    /// A mid-air receiver grips no earlier than this (after an aborted hold) [s].
    regrip_at_s: f64,
    /// Shared holds this UAV let go of as a receiver.
    aborted_holds: u32,
    released: bool,
    /// Its payload estimate at the last decision with its own slung load in the air [kg]: what
    /// it hands on when it lets go of a load it has set down (the estimate then, with nothing
    /// hanging, has decayed towards zero).
    estimate_in_air_kg: Option<f64>,
    /// It has told that its team gave its carry up for it ([`UavEvent::TeamGaveUp`]).
    told_team_gave_up: bool,
    pause_until_s: f64,
    /// Every event so far, for telemetry (the coordinator recovers lost events from it).
    progress: Progress,
    /// Silent at the last tick's start (its mission logic paused, its leg clock ramped to 0).
    silenced: bool,
    /// After a crash of its mission software: when it is back (infinite: never) [s].
    software_back_at_s: Option<f64>,
    /// When its mission software went down (the start of its first tick down) [s].
    software_down_since_s: Option<f64>,
    /// What lasts from the tick's start to its end (`None` between ticks).
    work: Option<Box<TickWork>>,
}

impl FlightSoftware {
    /// The software of UAV `index` of `setup`, before its first tick.
    pub fn new(setup: &MissionSetup, index: usize, clock: TickClock) -> FlightSoftware {
        let handover = (setup.handover.mode, setup.handover.protocol);
        let role = Role {
            home_ned: setup.uavs[index].home_ned,
            drop_ned: setup.drop_of(index),
            receive: setup.roles.receives_at(index).map(|_| handover),
            give: setup.roles.gives_at(index).map(|_| handover),
            pause_s: setup.trajectory.pause_s,
            attach_radius_m: setup.attach_radius_m,
            shared_hold_timeout_s: setup.handover.shared_hold_timeout_s,
            regrip_after_s: setup.handover.regrip_after_s,
            own_departure_s: match setup.roles.transit(index) {
                Some(t) => Some(t.depart_after_s),
                None => setup.roles.receives_at(index).is_none().then_some(0.0),
            },
            first_leg: setup.roles.legs(index)[0],
            team_member: setup.roles.team_seat(index).is_some(),
        };
        FlightSoftware {
            index,
            clock,
            role,
            world: setup.world.clone(),
            uav_radius_m: setup.uav_radius_m,
            lookahead_steps: (setup.mover_horizon_s / LOOKAHEAD_STEP_S).ceil() as usize,
            traffic_rules: setup.deconflict.then(|| TrafficRules::for_setup(setup)),
            mover_check_every_ticks: ((MOVER_CHECK_PERIOD_S / clock.tick_s).round() as u64).max(1),
            check_window_s: setup.v2v_check_window_s(),
            promised: Vec::new(),
            broken_promises: 0,
            top_speed_m_s: 0.0,
            depart_commanded_s: None,
            phase: Phase::Idle,
            holding: false,
            giving_way_to: None,
            holds: 0,
            hold_since_s: None,
            replan_after_s: setup.replan_after_s,
            replan_pending: false,
            replans: 0,
            // The first carrier starts the mission, a transit UAV when its window opens; the
            // others wait for the coordinator.
            depart_at_s: role.own_departure_s,
            depart_sent_tick: None,
            grip_commanded: false,
            release_commanded: false,
            attached: false,
            shared: false,
            shared_since_s: None,
            regrip_at_s: 0.0,
            aborted_holds: 0,
            told_team_gave_up: false,
            released: false,
            estimate_in_air_kg: None,
            pause_until_s: 0.0,
            progress: Progress::default(),
            silenced: false,
            software_back_at_s: None,
            software_down_since_s: None,
            work: None,
        }
    }

    /// UAV index in relay order.
    pub fn index(&self) -> usize {
        self.index
    }

    /// Current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Times this UAV held for a moving obstacle.
    pub fn holds(&self) -> u32 {
        self.holds
    }

    /// Times this UAV flew a new path around a moving obstacle.
    pub fn replans(&self) -> u32 {
        self.replans
    }

    /// This software after a crash at the end of this tick: back at `back_at_s` (infinite:
    /// never); `departed`: its vehicle follows a leg. Only the software crashes: the vehicle
    /// (plant, autopilot with its leg and leg clock, gripper, the cleared gate, the on-board
    /// faults) is the world's and flies on. What survives is the flight log: the phase, the
    /// events so far (`progress`), the holds. What is lost is what it was told and had not
    /// acted on yet (a `Grip`, a `Release`, a departure not yet started: the coordinator
    /// resends each until it sees the effect) and every message that arrives while it is
    /// down. Until it is back it decides nothing, sends nothing and hears nothing, and the
    /// autopilot brings its leg clock to rest as for a silent UAV.
    pub fn crashed(&self, back_at_s: f64, departed: bool) -> FlightSoftware {
        let mut next = self.clone();
        next.grip_commanded = false;
        next.release_commanded = false;
        if !departed {
            next.depart_at_s = next.role.own_departure_s;
            next.depart_sent_tick = None;
            next.depart_commanded_s = None;
        }
        next.software_back_at_s = Some(back_at_s);
        next.software_down_since_s = None;
        next
    }

    /// Applies one radio command (at the physics step it arrives at, inside the tick that
    /// starts at `t0`).
    fn apply(&mut self, v: &mut Vehicle, m: &RadioMessage, t0: f64) {
        if let RadioBody::Command(c) = m.body {
            match c {
                Command::Depart { start_time_s } => {
                    let newer = self.depart_sent_tick.is_none_or(|k| m.sent_tick >= k);
                    if self.phase == Phase::Idle && v.leg().is_none() && newer {
                        // With the delay check a departure is a change of motion: it leaves
                        // once its broadcast (at this tick's end) is a window old. A resent
                        // command for the same time keeps the departure as it is.
                        let again = self.depart_commanded_s == Some(start_time_s);
                        if !(self.keeps_promises() && again) {
                            self.depart_at_s = Some(if self.keeps_promises() {
                                start_time_s.max(self.effect_at(t0))
                            } else {
                                start_time_s
                            });
                        }
                        self.depart_commanded_s = Some(start_time_s);
                        self.depart_sent_tick = Some(m.sent_tick);
                    }
                }
                Command::PickupClear => v.open_gate(),
                Command::Grip => self.grip_commanded = true,
                Command::Release => self.release_commanded = true,
            }
        }
    }

    /// Whether the mission software is down at `t0` (a crash, before its reboot is over);
    /// pushes the `SoftwareRestarted` event at the tick it is back.
    fn software_down(&mut self, t0: f64, events: &mut Vec<UavEvent>) -> bool {
        let Some(back) = self.software_back_at_s else {
            return false;
        };
        let since = *self.software_down_since_s.get_or_insert(t0);
        if t0 < back - 1e-9 {
            return true;
        }
        self.software_back_at_s = None;
        self.software_down_since_s = None;
        events.push(UavEvent::SoftwareRestarted {
            time_s: t0,
            down_s: t0 - since,
        });
        false
    }
}
