//! One UAV: plant, controller, trajectory follower, gripper, phases, on-board obstacle hold.
//!
//! Inside one lockstep tick the plant is integrated `physics_steps_per_tick` times with
//! [`crate::dynamics::step`] (RK4, 1 kHz) and the controller runs every
//! `control_every_steps` steps on the reference of that instant (zero-order hold in
//! between, like a digital controller). Decisions (start a leg, close or open the gripper,
//! finish) are taken at the tick's start, from the previous tick's information, and again at
//! the physics step where a radio message arrives inside the tick (the tick is split there).
//!
//! Rooms: this file holds the tick and its decisions; [`report`] what a UAV is given and
//! reports; `fly` the leg clock, the reference and the plant; `way` the holds for movers and
//! other UAVs, replan requests and the traffic broadcast.
//!
//! Each leg's trajectory is in leg-local time. The UAV advances a *leg clock* `τ` at the
//! rate of a speed factor `s ∈ [−1, 1]` (`τ̇ = s`), which ramps smoothly down when a moving
//! obstacle will cross the path within the horizon or another UAV has the right of way
//! ([`super::traffic`]) (a hold; to −1, backing up along the path, where a mover would sweep
//! the UAV standing still) and back up to 1 when the way is clear;
//! the reference then follows the chain rule, evaluated at every controller update
//! ([`super::time_scaling`] says why both matter). The leg clock also stops at a
//! *gate*: a relay receiver waits at its standoff point (level with the handover point, 1 m
//! out, where its planned leg ends and the septic law is at rest) until the
//! coordinator clears it to move in.

use glam::DVec3;

use crate::control::HierarchicalController;
use crate::dynamics::{self, ActuatorCommand, Disturbance, QuadState, QuadrotorParams};
use crate::estimate::EstimatorInput;
use crate::fault::{GripperFailure, OnboardFaults};
use crate::trajectory::ReferenceSample;
use crate::world::World;

use super::MissionError;
use super::clock::TickClock;
use super::estimator_unit::EstimatorSample;
use super::link::Delivery;
use super::planner::{Leg, LegId, LegTrajectory, ReplanReply, ReplanRequest};
use super::protocol::{
    Command, Endpoint, HoldCause, Phase, Progress, RadioBody, RadioMessage, Telemetry, UavEvent,
};
use super::setup::{HandoverMode, HandoverProtocol, MissionSetup};
use super::time_scaling::{SpeedProfile, scale_reference};
use super::traffic::{TrafficRules, TrafficSignal};

mod decide;
mod fly;
mod report;
mod way;

pub use report::{
    PayloadContact, RUNAWAY_DISTANCE_M, RUNAWAY_RATE_RAD_S, RUNAWAY_SPEED_M_S, RecordSample,
    UavTickInput, UavTickReport,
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
}

/// Distance to home under which a finished UAV counts as landed [m].
const LANDED_DISTANCE_M: f64 = 0.3;
/// Speed under which a finished UAV counts as landed [m/s].
const LANDED_SPEED_M_S: f64 = 0.3;
/// A landed UAV touches down on its pad (motors off: it is no longer integrated) once its
/// centre is within this height of home's [m] ...
const TOUCHDOWN_HEIGHT_M: f64 = 0.01;
/// ... moving up or down slower than this [m/s] ...
const TOUCHDOWN_SINK_M_S: f64 = 0.02;
/// ... over the pad: within this distance of home, level [m].
const PAD_RADIUS_M: f64 = 0.1;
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

/// One UAV.
#[derive(Debug, Clone)]
pub struct UavUnit {
    index: usize,
    clock: TickClock,
    params: QuadrotorParams,
    controller: HierarchicalController,
    /// The reference preview the controller asked for, reused from update to update.
    preview: Vec<ReferenceSample>,
    state: QuadState,
    command: ActuatorCommand,
    legs: [LegTrajectory; 3],
    role: Role,
    gated: bool,
    /// The world: its movers for the hold, its platforms under a gripped payload.
    world: World,
    uav_radius_m: f64,
    /// Climb above the grip over which a platform's payload comes onto the UAV [m].
    lift_m: f64,
    /// Look-ahead samples over `sim.mover_horizon_s`, `LOOKAHEAD_STEP_S` apart.
    lookahead_steps: usize,
    /// Who gives way to whom among the UAVs; `None` without deconfliction.
    traffic_rules: Option<TrafficRules>,
    /// Ticks between two moving-obstacle checks.
    mover_check_every_ticks: u64,

    phase: Phase,
    leg: Option<Leg>,
    leg_clock_s: f64,
    speed: SpeedProfile,
    holding: bool,
    /// The UAV this one holds for (its hold gives way to it).
    giving_way_to: Option<usize>,
    holds: u32,
    hold_since_s: Option<f64>,
    replan_after_s: f64,
    replan_pending: bool,
    replans: u32,
    parked_after_landing: bool,
    /// Collect [`RecordSample`]s.
    recording: bool,
    depart_at_s: Option<f64>,
    /// Send tick of the `Depart` command taken (a newer one re-times the departure; an older
    /// copy that the radio's jitter delivers late is ignored).
    depart_sent_tick: Option<u64>,
    gate_open: bool,
    grip_commanded: bool,
    release_commanded: bool,
    gripper_closed: bool,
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
    pause_until_s: f64,
    carried_kg: f64,
    /// Grip altitude while the payload still rests on its platform, z NED [m].
    support_grip_ned: Option<DVec3>,
    /// Payload mass the plant carried at the last physics step [kg].
    plant_payload_kg: f64,
    /// Every event so far, for telemetry (the coordinator recovers lost events from it).
    progress: Progress,
    /// The scenario's faults on board this UAV (wind, thrust, sensors, gripper, silence).
    faults: OnboardFaults,
    /// What the UAV measured of itself at the last tick's end (its truth without a sensor
    /// fault); its own checks near the drop and at landing read it under a sensor fault.
    measured: QuadState,
    /// Silent at the last tick's start (its mission logic paused, its leg clock ramped to 0).
    silenced: bool,
    /// After a crash of its mission software: when it is back (infinite: never) [s].
    software_back_at_s: Option<f64>,
    /// When its mission software went down (the start of its first tick down) [s].
    software_down_since_s: Option<f64>,
}

impl UavUnit {
    /// UAV `index` of `setup`, flying `legs`, hovering at home at time 0.
    pub fn new(
        setup: &MissionSetup,
        index: usize,
        legs: [LegTrajectory; 3],
        clock: TickClock,
    ) -> Result<UavUnit, MissionError> {
        let n = setup.uavs.len();
        let handover = (setup.handover.mode, setup.handover.protocol);
        let role = Role {
            home_ned: setup.uavs[index].home_ned,
            drop_ned: setup.drop_of(index),
            receive: (index > 0).then_some(handover),
            give: (index + 1 < n).then_some(handover),
            pause_s: setup.trajectory.pause_s,
            attach_radius_m: setup.attach_radius_m,
            shared_hold_timeout_s: setup.handover.shared_hold_timeout_s,
            regrip_after_s: setup.handover.regrip_after_s,
        };
        let gated = index > 0 && setup.handover.mode == HandoverMode::Relay;
        let u = &setup.uavs[index];
        let state = QuadState::hovering(role.home_ned, u.vehicle.mass_kg, u.vehicle.gravity_m_s2);
        let mut controller = HierarchicalController::new(&u.control, &u.vehicle).map_err(|e| {
            MissionError::InvalidConfig {
                field: "control",
                problem: format!("{}: {e}", u.name),
            }
        })?;
        controller.reset(&state);
        Ok(UavUnit {
            index,
            clock,
            params: u.vehicle.clone(),
            controller,
            preview: Vec::new(),
            state,
            command: ActuatorCommand {
                thrust_n: state.thrust_n,
                torque_body_nm: DVec3::ZERO,
            },
            legs,
            role,
            gated,
            world: setup.world.clone(),
            uav_radius_m: setup.uav_radius_m,
            lift_m: setup.lift_m,
            lookahead_steps: (setup.mover_horizon_s / LOOKAHEAD_STEP_S).ceil() as usize,
            traffic_rules: setup.deconflict.then(|| TrafficRules::for_setup(setup)),
            mover_check_every_ticks: ((MOVER_CHECK_PERIOD_S / clock.tick_s).round() as u64).max(1),
            phase: Phase::Idle,
            leg: None,
            leg_clock_s: 0.0,
            speed: SpeedProfile::constant(1.0),
            holding: false,
            giving_way_to: None,
            holds: 0,
            hold_since_s: None,
            replan_after_s: setup.replan_after_s,
            replan_pending: false,
            replans: 0,
            parked_after_landing: false,
            recording: false,
            // The first UAV starts the mission; the others wait for the coordinator.
            depart_at_s: (index == 0).then_some(0.0),
            depart_sent_tick: None,
            gate_open: false,
            grip_commanded: false,
            release_commanded: false,
            gripper_closed: false,
            attached: false,
            shared: false,
            shared_since_s: None,
            regrip_at_s: 0.0,
            aborted_holds: 0,
            released: false,
            pause_until_s: 0.0,
            carried_kg: 0.0,
            support_grip_ned: None,
            plant_payload_kg: 0.0,
            progress: Progress::default(),
            faults: OnboardFaults::for_uav(&setup.faults, index, setup.seed),
            silenced: false,
            software_back_at_s: None,
            software_down_since_s: None,
            measured: state,
        })
    }

    /// UAV index in relay order.
    pub fn index(&self) -> usize {
        self.index
    }

    /// Collect [`RecordSample`]s at the recording rate into each tick's report (off by
    /// default: a run without a recording keeps nothing). Changes no other output.
    pub fn set_recording(&mut self, on: bool) {
        self.recording = on;
    }

    /// Current true state.
    pub fn state(&self) -> &QuadState {
        &self.state
    }

    /// Current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Times this UAV held for a moving obstacle.
    pub fn holds(&self) -> u32 {
        self.holds
    }

    /// The three legs this UAV flies.
    pub fn legs(&self) -> &[LegTrajectory; 3] {
        &self.legs
    }

    /// Applies one radio command (at the physics step it arrives at).
    fn apply(&mut self, m: &RadioMessage) {
        if let RadioBody::Command(c) = m.body {
            match c {
                Command::Depart { start_time_s } => {
                    let newer = self.depart_sent_tick.is_none_or(|k| m.sent_tick >= k);
                    if self.phase == Phase::Idle && self.leg.is_none() && newer {
                        self.depart_at_s = Some(start_time_s);
                        self.depart_sent_tick = Some(m.sent_tick);
                    }
                }
                Command::PickupClear => self.gate_open = true,
                Command::Grip => self.grip_commanded = true,
                Command::Release => self.release_commanded = true,
            }
        }
    }

    /// Runs one lockstep tick. A message that arrives inside the tick splits it: the UAV
    /// flies to the message's physics step, applies it and decides again there, then flies on.
    pub fn tick(&mut self, input: &UavTickInput) -> UavTickReport {
        let k = input.k;
        let t0 = self.clock.time_s(k);
        let steps = self.clock.physics_steps_per_tick;
        let first_step = k * u64::from(steps);
        // The physics step of this tick before which a message is applied (0: at the start).
        let step_of = |d: &Delivery| {
            d.at_step
                .saturating_sub(first_step)
                .min(u64::from(steps - 1)) as u32
        };
        let mut events = Vec::new();
        // `apply_arrivals` applies the messages that arrive at `step` and returns the step of
        // the next arrival (the tick's end if none); `next` is the first message not applied.
        // A silent UAV hears nothing (its radio is off) and decides nothing; its flight
        // controller holds the reference where the leg clock ramps to a stop.
        let down = self.software_down(t0, &mut events);
        let silent = self.faults.silent(t0) || down;
        if silent != self.silenced {
            self.silenced = silent;
            let target = if silent { 0.0 } else { 1.0 };
            let from = self.speed.sample(t0).s;
            self.speed
                .retarget(t0, target, HOLD_RAMP_S * (target - from).abs().max(1.0));
        }
        let empty = Vec::new();
        let inbox = if silent { &empty } else { &input.inbox };
        let inbox_len = input.inbox.len();
        let mut next = 0;
        let mut apply_arrivals = |unit: &mut Self, step: u32| {
            while let Some(d) = inbox.get(next).filter(|d| step_of(d) == step) {
                unit.apply(&d.message);
                next += 1;
            }
            inbox.get(next).map_or(steps, step_of)
        };
        let mut to = apply_arrivals(self, 0);
        if input.contact.attached && !self.attached {
            events.push(UavEvent::Attached {
                time_s: t0,
                position_ned: self.state.position_ned,
            });
        }
        if input.contact.attached && input.contact.shared {
            // The take pause counts from when this UAV carries alone: a mid-air receiver
            // stays at its meeting point until the giver has let go.
            self.pause_until_s = f64::INFINITY;
        } else if input.contact.attached && (!self.attached || self.pause_until_s.is_infinite()) {
            self.pause_until_s = t0 + self.role.pause_s;
        }
        self.attached = input.contact.attached;
        let shared = input.contact.attached && input.contact.shared;
        if !shared {
            self.shared_since_s = None;
        } else if !self.shared {
            self.shared_since_s = Some(t0);
        }
        self.shared = shared;
        self.carried_kg = input.contact.carried_kg;
        self.support_grip_ned = input.contact.support_grip_ned;
        if let Some(reply) = &input.replan {
            self.take_replan(reply, t0, &mut events);
        }

        if !silent {
            self.decide(t0, input.payload_estimate_kg, &mut events);
        }
        let mut replan_request = None;
        let deconflicting = self.traffic_rules.is_some() && input.traffic.len() > 1;
        if !silent
            && (!self.world.moving().is_empty() || deconflicting)
            && self.leg.is_some()
            && k.is_multiple_of(self.mover_check_every_ticks)
        {
            self.check_way(t0, &input.traffic, &mut events);
            replan_request = self.replan_request(t0, &input.traffic);
        }
        let mut record_samples = Vec::new();
        let mut path_ned = Vec::with_capacity(steps as usize);
        let mut lifted_off_at_s = None;
        let mut from = 0;
        self.controller
            .set_disturbance_force(input.disturbance_force_ned);
        loop {
            let lifted = self.fly(
                k,
                from..to,
                input.payload_estimate_kg,
                &mut record_samples,
                &mut path_ned,
            );
            lifted_off_at_s = lifted_off_at_s.or(lifted);
            if to == steps {
                break;
            }
            let t = t0 + f64::from(to) * self.clock.physics_dt_s;
            from = to;
            to = apply_arrivals(self, from);
            if !silent {
                self.decide(t, input.payload_estimate_kg, &mut events);
            }
        }
        let t1 = self.clock.time_s(k + 1);
        self.update_phase(t1, &mut events);
        if let Some(last) = record_samples.last_mut()
            && (last.time_s - t1).abs() < 0.5 * self.clock.physics_dt_s
        {
            last.phase = self.phase;
        }

        let reference = self.reference_at(self.leg_clock_s, t1);
        let position_error_m = reference.position_ned.distance(self.state.position_ned);
        let me = Endpoint::Uav(self.index);
        for e in &events {
            self.progress.record(e);
        }
        self.progress.inherited_handover = input.inherited_handover;
        // What the UAV measures of itself (the truth without a sensor fault).
        let measured = if self.faults.sensing_faulty(t1) {
            self.faults.measure(t1, &self.state)
        } else {
            self.state
        };
        self.measured = measured;
        let telemetry = Telemetry {
            time_s: t1,
            position_ned: measured.position_ned,
            velocity_ned: measured.velocity_ned,
            phase: self.phase,
            attached: self.attached,
            payload_estimate_kg: input.payload_estimate_kg,
            progress: self.progress,
        };
        // Events first: on a link without jitter the coordinator hears an event as itself, and
        // the telemetry of the same tick only repeats it.
        // A silent UAV's messages are dropped by the radio (its link is blacked out); mission
        // software that is down sends nothing (its flight log, `progress`, keeps the events).
        let mut outgoing: Vec<RadioMessage> = events
            .iter()
            .map(|&e| RadioMessage {
                from: me,
                to: Endpoint::Coordinator,
                sent_tick: k,
                body: RadioBody::Event(e),
            })
            .collect();
        outgoing.push(RadioMessage {
            from: me,
            to: Endpoint::Coordinator,
            sent_tick: k,
            body: RadioBody::Telemetry(telemetry),
        });
        let unheard = if down {
            outgoing.clear();
            inbox_len
        } else {
            0
        };
        let estimator_sample = (k + 1)
            .is_multiple_of(self.clock.estimator_every_ticks)
            .then(|| EstimatorSample {
                k,
                time_s: t1,
                attached: self.attached,
                input: self.estimator_input(t1, &measured),
            });
        UavTickReport {
            uav: self.index,
            k,
            time_s: t1,
            state: self.state,
            reference,
            phase: self.phase,
            gripper_closed: self.gripper_closed,
            attached: self.attached,
            payload_estimate_kg: input.payload_estimate_kg,
            position_error_m,
            attitude_error_rpy: -self.controller.telemetry().attitude_error,
            holding: self.holding,
            traffic: self.traffic_signal(t1),
            outgoing,
            events,
            estimator_sample,
            replan_request,
            record_samples,
            path_ned,
            lifted_off_at_s,
            unheard,
            control: self.controller.figures(),
        }
    }

    /// This UAV after a crash of its mission software at the end of this tick: back at
    /// `back_at_s` (infinite: never). What survives is the flight log and the hardware: the
    /// phase, the leg and its clock, the gripper, the events so far (`progress`), the holds
    /// and the cleared gate; the autopilot (controller, plant, on-board faults) flies on, as
    /// the actor that hosts it is restarted. What is lost is what it was told and had not
    /// acted on yet (a `Grip`, a `Release`, a departure not yet started: the coordinator
    /// resends each until it sees the effect) and every message that arrives while it is down.
    /// Until it is back it decides nothing, sends nothing and hears nothing, and the autopilot
    /// brings its leg clock to rest as for a silent UAV.
    pub fn crashed(&self, back_at_s: f64) -> UavUnit {
        let mut next = self.clone();
        next.grip_commanded = false;
        next.release_commanded = false;
        if next.leg.is_none() {
            next.depart_at_s = (next.index == 0).then_some(0.0);
            next.depart_sent_tick = None;
        }
        next.software_back_at_s = Some(back_at_s);
        next.software_down_since_s = None;
        next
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

    /// Times this UAV flew a new path around a moving obstacle.
    pub fn replans(&self) -> u32 {
        self.replans
    }
}
