//! One UAV: plant, controller, trajectory follower, gripper, phases, on-board obstacle hold.
//!
//! Inside one lockstep tick the plant is integrated `physics_steps_per_tick` times with
//! [`crate::dynamics::step`] (RK4, 1 kHz) and the controller runs every
//! `control_every_steps` steps on the reference of that instant (zero-order hold in
//! between, like a digital controller). Decisions (start a leg, close or open the gripper,
//! finish) are taken once per tick, at its start, from the previous tick's information.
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
use serde::Serialize;

use crate::control::HierarchicalController;
use crate::dynamics::{self, ActuatorCommand, Disturbance, QuadState, QuadrotorParams};
use crate::estimate::EstimatorInput;
use crate::trajectory::ReferenceSample;
use crate::world::{Obstacle, World};

use super::MissionError;
use super::clock::TickClock;
use super::estimator_unit::EstimatorSample;
use super::link::Delivery;
use super::planner::{LegId, LegTrajectory, ReplanReply, ReplanRequest};
use super::protocol::{
    Command, Endpoint, HoldCause, Phase, RadioBody, RadioMessage, Telemetry, UavEvent,
};
use super::setup::{HandoverMode, HandoverProtocol, MissionSetup};
use super::time_scaling::{SpeedProfile, scale_reference};
use super::traffic::{TrafficRules, TrafficSignal};

/// What the ground truth says about this UAV and the payload (from the coordinator's
/// referee, decided at the end of the previous tick).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PayloadContact {
    /// The gripper holds the payload (alone or shared).
    pub attached: bool,
    /// Payload mass the plant carries this tick (half of it while two UAVs hold) [kg].
    pub carried_kg: f64,
    /// Another UAV holds the payload too (mid-air two-phase transfer in progress).
    pub shared: bool,
    /// Gripped but still resting on its platform: where the UAV gripped it, NED [m]. The
    /// plant carries `carried_kg · clamp(climb / lift_m, 0, 1)`, the climb measured above the
    /// grip point (all of it once the UAV has dragged the payload level off the edge of its
    /// platform), until the fraction reaches 1 (the lift-off, reported in
    /// [`UavTickReport::lifted_off_at_s`]); from then on the whole `carried_kg`.
    pub support_grip_ned: Option<DVec3>,
}

/// Input of one tick.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UavTickInput {
    /// Tick index.
    pub k: u64,
    /// Radio messages for this UAV that arrive inside this tick, in delivery order, each with
    /// the physics step it arrives at (applied there).
    pub inbox: Vec<Delivery>,
    /// Payload-mass estimate from the on-board estimator (its last step) [kg].
    pub payload_estimate_kg: f64,
    /// Ground-truth payload contact for this tick.
    pub contact: PayloadContact,
    /// The planner's answer to this UAV's last replan request, if it came in.
    pub replan: Option<ReplanReply>,
    /// Every UAV's traffic signal from the end of the previous tick, by UAV (empty at the
    /// first tick); this UAV's own is skipped.
    pub traffic: Vec<TrafficSignal>,
}

/// One recorded sample of a UAV, taken inside a tick at the recording rate
/// (`sim.record_rate_hz`), which need not be a multiple of the tick's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordSample {
    /// Simulated time [s].
    pub time_s: f64,
    /// True state.
    pub state: QuadState,
    /// Reference at that time.
    pub reference: ReferenceSample,
    /// The controller's attitude error `η_d − η` at its last update, roll, pitch, yaw [rad].
    pub attitude_error_rpy: DVec3,
    /// The controller's yaw reference at its last update (the trajectory's plus any test yaw
    /// profile): `ψ_d` [rad], `ψ̇_d` [rad/s], `ψ̈_d` [rad/s²].
    pub yaw_reference: DVec3,
    /// Payload-mass estimate the controller used [kg].
    pub payload_estimate_kg: f64,
    /// Payload mass the plant carried (half of it while two UAVs hold) [kg].
    pub carried_kg: f64,
    /// Phase (the one at the end of the tick for a sample at the tick's end).
    pub phase: Phase,
}

/// Output of one tick.
#[derive(Debug, Clone, PartialEq)]
pub struct UavTickReport {
    /// UAV index.
    pub uav: usize,
    /// Tick index.
    pub k: u64,
    /// Time at the end of the tick [s].
    pub time_s: f64,
    /// True state at the end of the tick.
    pub state: QuadState,
    /// Reference at the end of the tick.
    pub reference: ReferenceSample,
    /// Phase at the end of the tick.
    pub phase: Phase,
    /// The gripper is closed (wants to hold the payload).
    pub gripper_closed: bool,
    /// The payload was attached during this tick.
    pub attached: bool,
    /// Estimate the controller used [kg].
    pub payload_estimate_kg: f64,
    /// ‖reference − position‖ at the end of the tick [m].
    pub position_error_m: f64,
    /// The controller's attitude error `η_d − η` (filtered set-point minus attitude) at its
    /// last update in the tick, roll, pitch, yaw [rad].
    pub attitude_error_rpy: DVec3,
    /// The UAV is holding (for a moving obstacle or another UAV).
    pub holding: bool,
    /// What it broadcasts to the other UAVs for deconfliction ([`super::traffic`]).
    pub traffic: TrafficSignal,
    /// Radio messages to send (telemetry first, then events), in order.
    pub outgoing: Vec<RadioMessage>,
    /// Events of this tick (also in `outgoing`), for the recorder.
    pub events: Vec<UavEvent>,
    /// The estimator's input, when a sample is due at the end of this tick.
    pub estimator_sample: Option<EstimatorSample>,
    /// A request for a new path, after a long hold (for the planner; answered next tick).
    pub replan_request: Option<ReplanRequest>,
    /// The recorder's samples that fall in this tick, in time order (empty unless recording
    /// is on, [`UavUnit::set_recording`]).
    pub record_samples: Vec<RecordSample>,
    /// Position after each physics step of the tick, in order, world NED [m] (the last one is
    /// `state.position_ned`); empty when the UAV was parked and stood still. The referee's
    /// safety monitor checks every one.
    pub path_ned: Vec<DVec3>,
    /// The payload left its platform during this tick, at this time [s] (the climb above
    /// the grip reached `payload.lift_m`).
    pub lifted_off_at_s: Option<f64>,
}

/// Farthest a UAV may be from the world's origin before its state counts as runaway [m]
/// (ten times the largest world a scenario may have).
pub const RUNAWAY_DISTANCE_M: f64 = 1e5;
/// Fastest a UAV may move before its state counts as runaway [m/s].
pub const RUNAWAY_SPEED_M_S: f64 = 1e3;
/// Fastest a UAV may turn before its state counts as runaway [rad/s].
pub const RUNAWAY_RATE_RAD_S: f64 = 1e4;

impl UavTickReport {
    /// Why this UAV's state has diverged (a non-finite number, or a runaway position, speed or
    /// turn rate), or `None`. `name` is the UAV's name. Checked before the state reaches any
    /// metric, so no NaN reaches a report.
    pub fn divergence(&self, name: &str) -> Option<String> {
        let s = &self.state;
        let finite = s.position_ned.is_finite()
            && s.velocity_ned.is_finite()
            && s.attitude_rpy.is_finite()
            && s.attitude_rate.is_finite()
            && s.thrust_n.is_finite()
            && s.torque_body_nm.is_finite()
            && self.payload_estimate_kg.is_finite();
        let what = if !finite {
            "a value is no longer a finite number".to_owned()
        } else if s.position_ned.length() > RUNAWAY_DISTANCE_M {
            format!("it is {:.3e} m from the origin", s.position_ned.length())
        } else if s.velocity_ned.length() > RUNAWAY_SPEED_M_S {
            format!("it moves at {:.3e} m/s", s.velocity_ned.length())
        } else if s.attitude_rate.length() > RUNAWAY_RATE_RAD_S {
            format!("it turns at {:.3e} rad/s", s.attitude_rate.length())
        } else {
            return None;
        };
        Some(format!(
            "{name}'s state diverged at t = {:.2} s ({what}); the simulation cannot go on",
            self.time_s
        ))
    }
}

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
}

/// Distance to home under which a finished UAV counts as landed [m].
const LANDED_DISTANCE_M: f64 = 0.3;
/// Speed under which a finished UAV counts as landed [m/s].
const LANDED_SPEED_M_S: f64 = 0.3;
/// A landed UAV parks (is no longer integrated) within this distance of home [m]...
const PARK_DISTANCE_M: f64 = 1e-3;
/// ... slower than this [m/s] ...
const PARK_SPEED_M_S: f64 = 1e-3;
/// ... and turning slower than this [rad/s].
const PARK_RATE_RAD_S: f64 = 1e-3;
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
/// Time between two moving-obstacle checks (rounded to whole ticks, at least one) [s].
const MOVER_CHECK_PERIOD_S: f64 = 0.1;

/// One UAV.
#[derive(Debug, Clone)]
pub struct UavUnit {
    index: usize,
    clock: TickClock,
    params: QuadrotorParams,
    controller: HierarchicalController,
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
    leg: Option<usize>,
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
    released: bool,
    pause_until_s: f64,
    carried_kg: f64,
    /// Grip altitude while the payload still rests on its platform, z NED [m].
    support_grip_ned: Option<DVec3>,
    /// Payload mass the plant carried at the last physics step [kg].
    plant_payload_kg: f64,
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
            released: false,
            pause_until_s: 0.0,
            carried_kg: 0.0,
            support_grip_ned: None,
            plant_payload_kg: 0.0,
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
        let mut next = 0;
        while let Some(d) = input.inbox.get(next).filter(|d| step_of(d) == 0) {
            self.apply(&d.message);
            next += 1;
        }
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
        self.carried_kg = input.contact.carried_kg;
        self.support_grip_ned = input.contact.support_grip_ned;
        if let Some(reply) = &input.replan {
            self.take_replan(reply, t0, &mut events);
        }

        self.decide(t0, input.payload_estimate_kg, &mut events);
        let mut replan_request = None;
        let deconflicting = self.traffic_rules.is_some() && input.traffic.len() > 1;
        if (!self.world.moving().is_empty() || deconflicting)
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
        loop {
            let to = input.inbox.get(next).map_or(steps, step_of);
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
            while let Some(d) = input.inbox.get(next).filter(|d| step_of(d) == to) {
                self.apply(&d.message);
                next += 1;
            }
            let t = t0 + f64::from(to) * self.clock.physics_dt_s;
            self.decide(t, input.payload_estimate_kg, &mut events);
            from = to;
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
        let telemetry = Telemetry {
            time_s: t1,
            position_ned: self.state.position_ned,
            velocity_ned: self.state.velocity_ned,
            phase: self.phase,
            attached: self.attached,
            payload_estimate_kg: input.payload_estimate_kg,
        };
        let mut outgoing = Vec::with_capacity(1 + events.len());
        outgoing.push(RadioMessage {
            from: me,
            to: Endpoint::Coordinator,
            sent_tick: k,
            body: RadioBody::Telemetry(telemetry),
        });
        outgoing.extend(events.iter().map(|&e| RadioMessage {
            from: me,
            to: Endpoint::Coordinator,
            sent_tick: k,
            body: RadioBody::Event(e),
        }));
        let estimator_sample = (k + 1)
            .is_multiple_of(self.clock.estimator_every_ticks)
            .then(|| EstimatorSample {
                k,
                time_s: t1,
                attached: self.attached,
                input: EstimatorInput::from_state(&self.state),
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
        }
    }

    /// Times this UAV flew a new path around a moving obstacle.
    pub fn replans(&self) -> u32 {
        self.replans
    }

    /// After `replan_after_s` of holding, standing still on its path, the UAV asks for a
    /// new path to its leg's goal around where the movers and (deconflicting) the other UAVs
    /// will be over the horizon.
    fn replan_request(&mut self, t0: f64, traffic: &[TrafficSignal]) -> Option<ReplanRequest> {
        let (world, Some(leg), Some(since)) = (&self.world, self.leg, self.hold_since_s) else {
            return None;
        };
        let stopped = self.speed.sample(t0).s == 0.0;
        if self.replan_after_s <= 0.0
            || self.replan_pending
            || !stopped
            || t0 - since < self.replan_after_s - 1e-9
            // Not on a final approach: the descent to a platform is the plan's fixed end.
            || matches!(self.phase, Phase::Pickup | Phase::Handover | Phase::Land)
        {
            return None;
        }
        let steps = self.lookahead_steps;
        let movers = world.moving().iter().flat_map(|m| {
            (0..=steps).map(move |j| {
                let mut o = m.obstacle_at(t0 + j as f64 * LOOKAHEAD_STEP_S);
                o.name = format!("{} (in {:.2} s)", m.name, j as f64 * LOOKAHEAD_STEP_S);
                o
            })
        });
        // The other UAVs where they will be, as boxes their sphere wide (the planner keeps its
        // clearance around them too): a UAV standing close by does not put the start inside.
        let half = DVec3::splat(self.uav_radius_m);
        let deconflict = self.traffic_rules.is_some();
        let uavs = traffic
            .iter()
            .filter(|o| deconflict && o.uav != self.index)
            .flat_map(|o| {
                o.intent_ned.iter().enumerate().map(move |(j, &p)| {
                    Obstacle::aabb(
                        format!("uav {} (in {:.2} s)", o.uav, j as f64 * LOOKAHEAD_STEP_S),
                        p - half,
                        p + half,
                    )
                })
            });
        let avoid = movers.chain(uavs).collect();
        let l = &self.legs[leg];
        self.replan_pending = true;
        Some(ReplanRequest {
            leg: LegId {
                uav: self.index,
                leg,
            },
            from_ned: l.trajectory.at(self.leg_clock_s).position_ned,
            time_s: t0,
            attempt: self.replans,
            avoid,
            average_speed_m_s: l.plan.length_m / l.duration_s().max(1e-9),
        })
    }

    /// Switches to a new path (the UAV stands still where it starts), or holds on.
    fn take_replan(&mut self, reply: &ReplanReply, t0: f64, events: &mut Vec<UavEvent>) {
        self.replan_pending = false;
        let Some(leg) = self.leg else { return };
        match reply {
            ReplanReply::NewLeg(new) if self.holding => {
                events.push(UavEvent::Replanned {
                    time_s: t0,
                    leg,
                    length_m: new.plan.length_m,
                    duration_s: new.duration_s(),
                });
                self.legs[leg] = (**new).clone();
                self.leg_clock_s = 0.0;
                // The new path starts at rest where the UAV stands: full speed at once is
                // continuous.
                self.speed = SpeedProfile::constant(1.0);
                self.holding = false;
                self.giving_way_to = None;
                self.hold_since_s = None;
                self.replans += 1;
                events.push(UavEvent::HoldEnded { time_s: t0 });
            }
            // The way cleared while the planner worked: keep the old path.
            ReplanReply::NewLeg(_) => {}
            ReplanReply::Failed(_) => {
                events.push(UavEvent::ReplanFailed { time_s: t0, leg });
                // Ask again after another full wait.
                self.hold_since_s = Some(t0);
            }
        }
    }

    fn start_leg(&mut self, leg: usize, t_s: f64, events: &mut Vec<UavEvent>) {
        if leg == 0 {
            // The yaw law's clock starts at take-off (the report: yaw 0 while not in flight).
            self.controller.reset(&self.state);
        }
        self.leg = Some(leg);
        self.leg_clock_s = 0.0;
        events.push(UavEvent::LegStarted {
            leg,
            time_s: t_s,
            duration_s: self.legs[leg].duration_s(),
        });
        let phase = [Phase::Takeoff, Phase::Transport, Phase::Return][leg];
        self.set_phase(phase, t_s, events);
    }

    fn set_phase(&mut self, phase: Phase, t_s: f64, events: &mut Vec<UavEvent>) {
        if phase > self.phase {
            self.phase = phase;
            events.push(UavEvent::PhaseChanged { phase, time_s: t_s });
        }
    }

    fn arrived(&self, leg: usize) -> bool {
        self.leg == Some(leg) && self.leg_clock_s >= self.legs[leg].duration_s() - 1e-9
    }

    /// Start-of-tick decisions from last tick's information.
    fn decide(&mut self, t0: f64, payload_estimate_kg: f64, events: &mut Vec<UavEvent>) {
        match self.leg {
            None => {
                if self.phase == Phase::Idle && self.depart_at_s.is_some_and(|s| t0 >= s - 1e-9) {
                    self.start_leg(0, t0, events);
                }
            }
            Some(0) => {
                // The gripper closes once the UAV has arrived where it takes the payload (the
                // end of its leg, where the reference is at rest), not on the way in: a grip
                // on the move would take the payload wherever the UAV happens to be within
                // the attach radius. Mid-air with the distance trigger, the coordinator says
                // when.
                let may_grip = match self.role.receive {
                    Some((HandoverMode::MidAir, HandoverProtocol::DistanceTrigger)) => {
                        self.grip_commanded
                    }
                    _ => self.arrived(0),
                };
                if self.phase == Phase::Pickup && may_grip {
                    self.gripper_closed = true;
                }
                if self.attached && self.arrived(0) && t0 >= self.pause_until_s - 1e-9 {
                    self.start_leg(1, t0, events);
                }
            }
            Some(1) => {
                if self.attached && !self.released {
                    let near_drop = self.state.position_ned.distance(self.role.drop_ned)
                        <= self.role.attach_radius_m;
                    let may_release = match self.role.give {
                        None | Some((HandoverMode::Relay, HandoverProtocol::TwoPhase)) => {
                            self.arrived(1) && near_drop
                        }
                        Some(_) => self.release_commanded,
                    };
                    if may_release {
                        self.gripper_closed = false;
                        self.released = true;
                        // At a handover the giver leaves at once: mid-air, the receiver pauses
                        // at its meeting point instead, so the two do not set off side by side;
                        // on a platform, the receiver is waiting beside it for the giver to move
                        // out. Only the final drop keeps the report's pause at put.
                        let handover = self.role.give.is_some();
                        self.pause_until_s = if handover { t0 } else { t0 + self.role.pause_s };
                        events.push(UavEvent::Released {
                            time_s: t0,
                            position_ned: self.state.position_ned,
                            payload_estimate_kg,
                        });
                    }
                }
                if self.released
                    && !self.attached
                    && self.arrived(1)
                    && t0 >= self.pause_until_s - 1e-9
                {
                    self.start_leg(2, t0, events);
                }
            }
            Some(_) => {
                if self.phase != Phase::Done
                    && self.arrived(2)
                    && self.state.position_ned.distance(self.role.home_ned) <= LANDED_DISTANCE_M
                    && self.state.velocity_ned.length() <= LANDED_SPEED_M_S
                {
                    self.set_phase(Phase::Done, t0, events);
                }
            }
        }
    }

    /// Decides, every `MOVER_CHECK_PERIOD_S`, how the leg clock runs over the next
    /// `sim.mover_horizon_s`: on at full speed, held (a hold), or backing up along the path
    /// the UAV came by (a hold that retreats), the first of the three whose predicted path
    /// (at full speed; for the other two, the speed factor's ramp to them; shifted by the
    /// tracking error) keeps
    /// [`MOVER_MARGIN_M`] clear of every moving obstacle and does not meet the intent of a
    /// UAV this one must give way to ([`super::traffic`]). Backing up is for a UAV that would
    /// be swept where it stands (a mover coming from the side); if none is clear, it holds.
    fn check_way(&mut self, t0: f64, traffic: &[TrafficSignal], events: &mut Vec<UavEvent>) {
        let Some(leg) = self.leg else {
            return;
        };
        if self.phase == Phase::Done {
            return;
        }
        let clearance = self.uav_radius_m + MOVER_MARGIN_M;
        let t_end = t0 + self.lookahead_steps as f64 * LOOKAHEAD_STEP_S;
        // The ramp to a new speed factor: a stop's `HOLD_RAMP_S`, longer for a larger change
        // (from backing up to full speed: twice as long, at the same peak of `ṡ`).
        let ramp_s = |from: f64, to: f64| HOLD_RAMP_S * (to - from).abs().max(1.0);
        let mut first_cause = None;
        let mut chosen = None;
        // With nothing clear: of the ways that give way, the one that stays clear of the
        // movers longest (segments ahead); a hold if none gives way.
        let mut best = (0.0, 0usize);
        // Backing up only from (nearly) standing still: a reversal from speed would throw the
        // UAV off its path.
        let may_back_up = self.speed.sample(t0).s <= BACK_UP_BELOW_SPEED;
        for target in [1.0, 0.0, -1.0] {
            if target < 0.0 && !may_back_up {
                continue;
            }
            // Flying on is judged at full speed (where the UAV will be once it is back up to
            // speed, so a hold does not end just to begin again); holding and backing up by
            // the ramp they would really fly.
            let mut trial = self.speed;
            if target == 1.0 {
                trial = SpeedProfile::constant(1.0);
            } else if trial.target() != target {
                trial.retarget(t0, target, ramp_s(trial.sample(t0).s, target));
            }
            let path = self.predicted_path(leg, &trial, t0);
            let clear_segments = if self.world.moving().is_empty() {
                path.len()
            } else {
                let moving = path.windows(2).enumerate().take_while(|(j, w)| {
                    let ta = t0 + *j as f64 * LOOKAHEAD_STEP_S;
                    self.world.is_timed_segment_free(
                        w[0],
                        ta,
                        w[1],
                        ta + LOOKAHEAD_STEP_S,
                        clearance,
                    )
                });
                let n = moving.count();
                // A hold stands where it stops for a while: that point must stay clear for
                // longer than the horizon (a patrol that turns back sweeps it later).
                let stand_clear = target != 0.0
                    || path.last().is_some_and(|&p| {
                        self.world.is_timed_segment_free(
                            p,
                            t_end,
                            p,
                            t_end + STAND_CHECK_S,
                            clearance,
                        )
                    });
                if n + 1 == path.len() && stand_clear {
                    path.len()
                } else {
                    n
                }
            };
            let mover_clear = clear_segments == path.len();
            let give_way_to = match &self.traffic_rules {
                Some(rules) if traffic.len() > 1 => {
                    rules.give_way_to(&self.signal_with(path.clone()), &path, traffic)
                }
                _ => None,
            };
            if mover_clear && give_way_to.is_none() {
                chosen = Some(target);
                break;
            }
            // Only a way that gives way may stand in when no way is clear of the movers.
            if give_way_to.is_none() && clear_segments > best.1 {
                best = (target, clear_segments);
            }
            if first_cause.is_none() {
                first_cause = Some(give_way_to.map_or(HoldCause::Mover, HoldCause::Uav));
            }
        }
        // A retreat only where standing still is not clear.
        let target = chosen.unwrap_or(best.0);
        self.giving_way_to = match first_cause {
            Some(HoldCause::Uav(j)) if target < 1.0 => Some(j),
            _ => None,
        };
        if target != self.speed.target() {
            let duration = ramp_s(self.speed.sample(t0).s, target);
            self.speed.retarget(t0, target, duration);
        }
        if target < 1.0 && !self.holding {
            self.holding = true;
            self.holds += 1;
            self.hold_since_s = Some(t0);
            let cause = first_cause.unwrap_or(HoldCause::Mover);
            events.push(UavEvent::HoldStarted { time_s: t0, cause });
        } else if target == 1.0 && self.holding {
            self.holding = false;
            self.hold_since_s = None;
            events.push(UavEvent::HoldEnded { time_s: t0 });
        }
    }

    /// This UAV's traffic signal with the positions `intent_ned`.
    fn signal_with(&self, intent_ned: Vec<DVec3>) -> TrafficSignal {
        TrafficSignal {
            uav: self.index,
            phase: self.phase,
            carrying: self.attached,
            giving_way_to: self.giving_way_to,
            intent_ned,
        }
    }

    /// What this UAV broadcasts at the end of its tick (time `t1_s`): where its reference will
    /// be at `t1_s + j · LOOKAHEAD_STEP_S` as its leg clock will really advance (the speed
    /// factor's ramp, the gate, the end of the leg, a departure within the horizon), shifted
    /// by the current tracking error.
    fn traffic_signal(&self, t1_s: f64) -> TrafficSignal {
        let steps = self.lookahead_steps;
        let p = self.state.position_ned;
        let intent = match self.leg {
            _ if self.phase == Phase::Done => vec![p; steps + 1],
            None => {
                let leg0 = &self.legs[0].trajectory;
                let home_offset = p - leg0.at(0.0).position_ned;
                (0..=steps)
                    .map(|j| {
                        let t = t1_s + j as f64 * LOOKAHEAD_STEP_S;
                        match self.depart_at_s {
                            Some(d) if t > d => leg0.at(t - d).position_ned + home_offset,
                            _ => p,
                        }
                    })
                    .collect()
            }
            Some(leg) => self.predicted_path(leg, &self.speed, t1_s),
        };
        self.signal_with(intent)
    }

    /// Where the UAV will be on leg `leg` at `t_s + j · LOOKAHEAD_STEP_S`, `j = 0..=steps`,
    /// if its leg clock advances by `speed` from `t_s` (held within the leg and the gate): the
    /// reference there, shifted by the current tracking error, world NED [m].
    fn predicted_path(&self, leg: usize, speed: &SpeedProfile, t_s: f64) -> Vec<DVec3> {
        let traj = &self.legs[leg].trajectory;
        let offset = self.state.position_ned - traj.at(self.leg_clock_s).position_ned;
        let limit = self.clock_limit_s(leg).max(self.leg_clock_s);
        (0..=self.lookahead_steps)
            .map(|j| {
                let advance = speed.advance(t_s, j as f64 * LOOKAHEAD_STEP_S);
                let tau = (self.leg_clock_s + advance).clamp(0.0, limit);
                traj.at(tau).position_ned + offset
            })
            .collect()
    }

    /// Where the leg clock may not pass (end of leg, or the standoff gate).
    fn clock_limit_s(&self, leg: usize) -> f64 {
        if leg == 0 && self.gated && !self.gate_open {
            self.legs[0].final_approach_start_s()
        } else {
            self.legs[leg].duration_s()
        }
    }

    /// The reference at leg-clock reading `leg_clock_s` and time `t_s` (for the speed factor).
    fn reference_at(&self, leg_clock_s: f64, t_s: f64) -> ReferenceSample {
        match self.leg {
            None => ReferenceSample::hold(self.role.home_ned),
            Some(_) if self.phase == Phase::Done => ReferenceSample::hold(self.role.home_ned),
            Some(leg) => {
                let sample = self.legs[leg].trajectory.at(leg_clock_s);
                scale_reference(&sample, self.speed.sample(t_s))
            }
        }
    }

    /// Whether the UAV is parked this tick (parking it once it has landed and settled).
    /// A parked UAV stands on its pad with the motors off and is not integrated: before it
    /// departs (its state is then exactly the initial hover at home, and its controller is
    /// reset at take-off, so skipping the idle ticks changes nothing) and once it has landed
    /// and come to rest (within [`PARK_DISTANCE_M`] of home, slower than [`PARK_SPEED_M_S`]).
    /// An idle UAV costs nothing then: in paper-test1 UAVs wait or stand landed for about a
    /// third of the run.
    fn update_parking(&mut self) -> bool {
        if self.leg.is_none() && self.phase == Phase::Idle {
            return true;
        }
        if self.phase == Phase::Done && !self.parked_after_landing {
            let s = &self.state;
            let settled = s.position_ned.distance(self.role.home_ned) <= PARK_DISTANCE_M
                && s.velocity_ned.length() <= PARK_SPEED_M_S
                && s.attitude_rate.length() <= PARK_RATE_RAD_S;
            if settled {
                // Motors off on the pad: the residual sub-mm/s motion stops.
                self.state.velocity_ned = DVec3::ZERO;
                self.state.attitude_rate = DVec3::ZERO;
                self.parked_after_landing = true;
            }
        }
        self.parked_after_landing
    }

    /// Integrates the plant over physics steps `steps` of tick `k` (all of them unless a
    /// message splits the tick) with the controller in the loop, keeps the position after
    /// every physics step in `path`, and takes the recorder's samples that fall inside (when
    /// recording). Returns the lift-off time if the payload left its platform.
    fn fly(
        &mut self,
        k: u64,
        steps: std::ops::Range<u32>,
        payload_estimate_kg: f64,
        samples: &mut Vec<RecordSample>,
        path: &mut Vec<DVec3>,
    ) -> Option<f64> {
        let dt = self.clock.physics_dt_s;
        let whole_tick = steps.start == 0 && steps.end == self.clock.physics_steps_per_tick;
        // Segment start; the leg clock below advances from it.
        let t0 = self.clock.time_s(k) + f64::from(steps.start) * dt;
        let elapsed = |step: u32| f64::from(step - steps.start) * dt;
        let limit = self.leg.map_or(0.0, |l| self.clock_limit_s(l));
        self.plant_payload_kg = self.carried_kg;
        if self.update_parking() {
            if self.recording {
                for step in steps.start + 1..=steps.end {
                    if self.clock.records_after_step(k, step) {
                        samples.push(self.record_sample(
                            t0,
                            elapsed(step),
                            limit,
                            payload_estimate_kg,
                        ));
                    }
                }
            }
            return None;
        }
        let control_dt = dt * self.clock.control_every_steps as f64;
        let mass_estimate_kg = self.params.mass_kg + payload_estimate_kg;
        let mut lifted_off_at_s = None;
        // The attitude's sines and cosines, carried from step to step by angle addition and
        // shared with the controller; computed afresh once per segment.
        let mut trig = dynamics::rpy::Trig::new(self.state.attitude_rpy);
        for i in steps.clone() {
            if i % self.clock.control_every_steps == 0 {
                let elapsed_s = elapsed(i);
                let tau = (self.leg_clock_s + self.speed.advance(t0, elapsed_s)).clamp(0.0, limit);
                let reference = self.reference_at(tau, t0 + elapsed_s);
                self.command = self.controller.update_with_trig(
                    &reference,
                    &self.state,
                    &trig,
                    mass_estimate_kg,
                    control_dt,
                );
            }
            // The payload's weight comes on as the UAV climbs off its grip point, or at once
            // if it drags the payload sideways off the edge of its platform.
            if let Some(grip) = self.support_grip_ned {
                let p = self.state.position_ned;
                let climb = grip.z - p.z;
                let dragged_off = !self.same_platform(grip, p);
                let fraction = if self.lift_m > 0.0 && !dragged_off {
                    (climb / self.lift_m).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                self.plant_payload_kg = self.carried_kg * fraction;
                if fraction >= 1.0 {
                    self.support_grip_ned = None;
                    lifted_off_at_s = Some(t0 + elapsed(i));
                }
            }
            let plant_mass_kg = self.params.mass_kg + self.plant_payload_kg;
            (self.state, trig) = dynamics::step_carrying_trig(
                &self.params,
                plant_mass_kg,
                &self.state,
                &trig,
                &self.command,
                &Disturbance::default(),
                dt,
            );
            path.push(self.state.position_ned);
            if self.recording && self.clock.records_after_step(k, i + 1) {
                samples.push(self.record_sample(t0, elapsed(i + 1), limit, payload_estimate_kg));
            }
        }
        debug_assert!(self.clock.time_s(k + 1) > self.clock.time_s(k));
        // A whole tick advances by `tick_s` and settles at the tick's end exactly as the
        // schedule's clock says (no split: bit for bit what an unsplit tick always did).
        let (span_s, end_s) = if whole_tick {
            (self.clock.tick_s, self.clock.time_s(k + 1))
        } else {
            (elapsed(steps.end), t0 + elapsed(steps.end))
        };
        if self.leg.is_some() && self.phase != Phase::Done {
            self.leg_clock_s =
                (self.leg_clock_s + self.speed.advance(t0, span_s)).clamp(0.0, limit.max(0.0));
        }
        self.speed.settle(end_s);
        lifted_off_at_s
    }

    /// Whether a payload gripped at `grip_ned` and dragged level to below `p_ned` still rests
    /// on the surface it was gripped on (the top under it is as high as the one under the
    /// grip, within 1 cm).
    fn same_platform(&self, grip_ned: DVec3, p_ned: DVec3) -> bool {
        let dragged = DVec3::new(p_ned.x, p_ned.y, grip_ned.z);
        match (
            self.world.support_height_below(grip_ned),
            self.world.support_height_below(dragged),
        ) {
            (Some(a), Some(b)) => (a - b).abs() < 0.01,
            _ => false,
        }
    }

    /// The recorder's sample at `elapsed_s` into the tick that started at `t0`.
    fn record_sample(
        &self,
        t0: f64,
        elapsed_s: f64,
        limit: f64,
        payload_estimate_kg: f64,
    ) -> RecordSample {
        // As the controller's reference (a parked UAV's is its hold, whatever the leg clock).
        let tau = (self.leg_clock_s + self.speed.advance(t0, elapsed_s)).clamp(0.0, limit);
        RecordSample {
            time_s: t0 + elapsed_s,
            state: self.state,
            reference: self.reference_at(tau, t0 + elapsed_s),
            attitude_error_rpy: -self.controller.telemetry().attitude_error,
            yaw_reference: {
                let t = self.controller.telemetry();
                DVec3::new(t.eta_d.z, t.eta_dot_d.z, t.eta_ddot_d.z)
            },
            payload_estimate_kg,
            carried_kg: self.plant_payload_kg,
            phase: self.phase,
        }
    }

    fn update_phase(&mut self, t1: f64, events: &mut Vec<UavEvent>) {
        let Some(leg) = self.leg else { return };
        let l = &self.legs[leg];
        let c = self.leg_clock_s;
        let phase = match leg {
            0 if c < l.first_segment_end_s() && l.trajectory.pieces().len() > 1 => Phase::Takeoff,
            0 if c < l.final_approach_start_s() => Phase::ToPickup,
            0 => Phase::Pickup,
            1 if c < l.final_approach_start_s() => Phase::Transport,
            1 => Phase::Handover,
            _ if c < l.final_approach_start_s() => Phase::Return,
            _ => Phase::Land,
        };
        self.set_phase(phase, t1, events);
    }
}
