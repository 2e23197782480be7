//! One vehicle: what flies, whatever its mission software does.
//!
//! The plant (state and parameters), the autopilot (the position and attitude controller, and
//! the reference follower: the three legs' trajectories, the leg clock and its speed profile,
//! the gate where a relay receiver waits, parking on the pad), the gripper, and the physical
//! faults on board (wind on the airframe, rotors that lose thrust, sensors that lie, a gripper
//! that sticks, a radio that goes silent). The flight software
//! ([`super::uav`]) commands it through a small interface: [`Vehicle::start_leg`],
//! [`Vehicle::retarget_speed`], [`Vehicle::adopt_leg`], [`Vehicle::open_gate`],
//! [`Vehicle::land`], [`Vehicle::close_gripper`] / [`Vehicle::open_gripper`]; it reads what
//! the sensors say ([`Vehicle::sense`], [`Vehicle::sensed`]) and the autopilot's plan
//! ([`Vehicle::legs`], [`Vehicle::leg_clock_s`], [`Vehicle::speed`]). A crash of the software
//! leaves the vehicle as it is: it flies on.
//!
//! Rooms: this file the vehicle and its command interface; `fly` the plant integrated with
//! the controller in the loop, step by step through a segment between two calls of its
//! software, the reference and parking; `world` the [`PhysicalWorld`] of every vehicle and
//! the payload that the environment steps; `custody` the payload body, the custody rules and
//! their events; `coupling` what ties a vehicle to the payload (where a new coupling kind
//! goes).
//!
//! The leg clock `τ` advances at the rate of the speed factor `s ∈ [−1, 1]` (`τ̇ = s`) that
//! the software retargets; the reference follows the chain rule ([`super::time_scaling`]).

use glam::DVec3;

use super::MissionError;
use super::clock::TickClock;
use super::planner::{Leg, LegTrajectory};
use super::protocol::Phase;
use super::setup::{HandoverMode, MissionSetup};
use super::time_scaling::SpeedProfile;
use crate::control::{ControlFigures, HierarchicalController};
use crate::dynamics::{ActuatorCommand, QuadState, QuadrotorParams};
use crate::estimate::EstimatorInput;
use crate::fault::{Fault, GripperFailure, OnboardFaults};
use crate::trajectory::ReferenceSample;

mod coupling;
mod custody;
mod fly;
mod jerk;
mod sling;
mod swing_damping;
mod team;
#[cfg(test)]
mod tests_custody;
#[cfg(test)]
mod tests_sling;
#[cfg(test)]
mod tests_team;
#[cfg(test)]
mod tests_team_world;
mod world;

pub use coupling::{CableHook, Coupling, RigidGrip};
pub use custody::{
    CustodyEvent, GRIP_MAX_RELATIVE_SPEED_M_S, LeftTo, LoadBody, PayloadContact, PayloadPhase,
    PayloadSnapshot,
};
pub use jerk::JerkMeter;
pub use sling::{SlingSample, SlingTrace};
pub use team::{HookedMember, TeamSling, TeamStep};

pub use world::{
    AbortResponse, AllocationPaths, ConeProgram, HOOK_RAMP_S, PhysicalWorld, SHORT_PERSIST_S,
    STOP_S, TeamAbort, TeamFigures, TeamPlan, Wake,
};

/// A landed UAV touches down on its pad (motors off: it is no longer integrated) once its
/// centre is within this height of home's [m] ...
const TOUCHDOWN_HEIGHT_M: f64 = 0.01;
/// ... moving up or down slower than this [m/s] ...
const TOUCHDOWN_SINK_M_S: f64 = 0.02;
/// ... over the pad: within this distance of home, level [m].
const PAD_RADIUS_M: f64 = 0.1;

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
    /// The load hanging from it on a cable, when it holds one (`payload.attach = "cable"`).
    pub hooked_load: Option<HookedLoad>,
}

/// What a vehicle integrated with others holds over one physics step
/// ([`Vehicle::control_for_plant`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantInput {
    /// Its rotors' command (what they deliver).
    pub command: ActuatorCommand,
    /// The external wrench on its airframe (its wind's drag).
    pub disturbance: crate::dynamics::Disturbance,
    /// The air's velocity where it flies, world NED [m/s], while a wind fault acts on it: a
    /// load hanging from it flies in it (`None`: no drag, as on its airframe).
    pub air_ned: Option<DVec3>,
}

impl PlantInput {
    /// `command` in still air.
    pub fn calm(command: ActuatorCommand) -> PlantInput {
        PlantInput {
            command,
            disturbance: crate::dynamics::Disturbance::default(),
            air_ned: None,
        }
    }
}

/// A load on a vehicle's cable at one instant, for the recorder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HookedLoad {
    /// The load's centre, world NED [m].
    pub load_ned: DVec3,
    /// The load's velocity, world NED [m/s].
    pub load_velocity_ned: DVec3,
    /// The load rests on a surface (before its lift-off, after its set-down).
    pub resting: bool,
    /// The cable's tension [N] (zero when slack).
    pub tension_n: f64,
    /// The cable is taut.
    pub taut: bool,
    /// A hooked team's load: its reference and the mass the team flies (`None` on one UAV's
    /// cable).
    pub team: Option<TeamLoadSample>,
}

/// A hooked team's load at one instant, for the recorder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeamLoadSample {
    /// The load's reference (its path at that instant), world NED [m].
    pub reference_ned: DVec3,
    /// The load's mass the team flies with (known, or its shared estimate) [kg].
    pub flown_load_kg: f64,
}

/// A team gave its carry up for the member told so: it could not give its share
/// (`team_abort.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeamGaveUp {
    /// When the team gave up [s].
    pub time_s: f64,
    /// The load's distance from its path then [m], and the plan's margin it was beyond [m].
    pub load_error_m: f64,
    pub margin_m: f64,
}

/// What flying a span of physics steps gave besides the new state.
#[derive(Debug, Clone, Default)]
pub struct Flown {
    /// Position after each physics step, world NED [m] (nothing while parked).
    pub path_ned: Vec<DVec3>,
    /// The recorder's samples that fell inside (when recording).
    pub record_samples: Vec<RecordSample>,
}

/// The span of physics steps a vehicle is flown between two calls of its software.
#[derive(Debug, Clone)]
struct Segment {
    /// The tick.
    k: u64,
    /// Its first physics step (of the tick).
    start: u32,
    /// Its start time [s].
    t0: f64,
    /// Where the leg clock may not pass over it [s].
    limit: f64,
    /// The payload-mass estimate the controller flies with [kg].
    payload_estimate_kg: f64,
    /// The recorder's label.
    phase: Phase,
    /// Parked: not integrated.
    parked: bool,
    trig: crate::dynamics::rpy::Trig,
}

/// One vehicle: plant, autopilot, gripper, on-board physical faults.
#[derive(Debug, Clone)]
pub struct Vehicle {
    /// Its index in relay order (which faults act on board).
    index: usize,
    clock: TickClock,
    params: QuadrotorParams,
    controller: HierarchicalController,
    /// The reference preview the controller asked for, reused from update to update.
    preview: Vec<ReferenceSample>,
    state: QuadState,
    command: ActuatorCommand,
    /// Its pad, NED [m]: the hold before departure and after landing.
    home_ned: DVec3,
    /// The autopilot's flight plan: its task's legs ([`crate::mission::Roles::legs`]).
    legs: Vec<LegTrajectory>,
    /// The leg it follows (`None`: parked before departure).
    leg: Option<Leg>,
    leg_clock_s: f64,
    speed: SpeedProfile,
    /// The first leg stops at its standoff point until the gate opens (a relay receiver).
    gate_closed: bool,
    /// Told to land: it holds home (the mission is done for it), and parks on touch-down.
    landing: bool,
    parked_after_landing: bool,
    gripper_closed: bool,
    /// Payload mass the plant carries at the current physics step (the world's couplings
    /// set it) [kg].
    plant_payload_kg: f64,
    /// The segment being flown.
    segment: Option<Segment>,
    /// The scenario's faults on board (wind, thrust, sensors, gripper, silence).
    faults: OnboardFaults,
    /// What the sensors said at the last [`Vehicle::sense`] (the truth without a sensor fault).
    measured: QuadState,
    /// Collect [`RecordSample`]s.
    recording: bool,
    /// `∫‖jerk‖² dt` of its flight so far.
    jerk: JerkMeter,
    /// The load on its cable after the last physics step, when it holds one.
    hooked_load: Option<HookedLoad>,
    /// While its team's hook holds the load: the member reference the team's controller gave
    /// for this step (`team_world.rs`), flown instead of its leg's with its own mass.
    team_reference: Option<ReferenceSample>,
    /// Its team's load has been set down at the drop and its hook still holds it (its cable
    /// slack, the load resting: what a member's software opens its hook on).
    team_load_set_down: bool,
    /// It is the member short of its share for which its team gave its carry up
    /// (`team_abort.rs`), as the team's controller told it.
    team_gave_up: Option<TeamGaveUp>,
    /// It carries in a team: it flies with its own mass always (the team's controller feeds
    /// the cable's pull forward while hooked; before and after, it carries nothing), not with
    /// its estimator's payload estimate.
    team_member: bool,
    /// Damping its slung load's swing (`control.swing_damping`; `None`: off or rigid).
    swing_damping: Option<swing_damping::OnboardSwingDamping>,
}

impl Vehicle {
    /// UAV `index` of `setup`, following `legs`, hovering at home at time 0.
    pub fn new(
        setup: &MissionSetup,
        index: usize,
        legs: Vec<LegTrajectory>,
        clock: TickClock,
    ) -> Result<Vehicle, MissionError> {
        let u = &setup.uavs[index];
        let home_ned = u.home_ned;
        let state = QuadState::hovering(home_ned, u.vehicle.mass_kg, u.vehicle.gravity_m_s2);
        let mut controller = HierarchicalController::new(&u.control, &u.vehicle).map_err(|e| {
            MissionError::InvalidConfig {
                field: "control",
                problem: format!("{}: {e}", u.name),
            }
        })?;
        controller.reset(&state);
        Ok(Vehicle {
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
            home_ned,
            legs,
            leg: None,
            leg_clock_s: 0.0,
            speed: SpeedProfile::constant(1.0),
            gate_closed: setup.roles.receives_at(index).is_some()
                && setup.handover.mode == HandoverMode::Relay,
            landing: false,
            parked_after_landing: false,
            gripper_closed: false,
            plant_payload_kg: 0.0,
            segment: None,
            faults: OnboardFaults::for_uav(&setup.faults, index, setup.seed),
            measured: state,
            recording: false,
            jerk: JerkMeter::new(clock.physics_dt_s),
            hooked_load: None,
            team_reference: None,
            team_load_set_down: false,
            team_gave_up: None,
            team_member: setup.roles.team_seat(index).is_some(),
            swing_damping: swing_damping::OnboardSwingDamping::new(
                &u.control,
                &u.vehicle,
                setup.attach.cable_length_m(),
            ),
        })
    }

    /// Adds fault `fault` (index `index` in the mission's fault list; its stream of `seed`)
    /// if it acts on board this vehicle, from its window on. Returns whether it acts here.
    pub fn add_fault(&mut self, index: usize, fault: &Fault, seed: u64) -> bool {
        self.faults.add(index, fault, self.index, seed)
    }

    /// Collect [`RecordSample`]s while flying (off by default).
    pub fn set_recording(&mut self, on: bool) {
        self.recording = on;
    }

    // --- The command interface of the flight software. ---

    /// Starts following `leg` from its beginning.
    pub fn start_leg(&mut self, leg: Leg) {
        if leg == Leg::ToPickup {
            // The yaw law's clock starts at take-off (the report: yaw 0 while not in flight).
            self.controller.reset(&self.state);
        }
        self.leg = Some(leg);
        self.leg_clock_s = 0.0;
    }

    /// Follows `trajectory` for `leg` from its beginning at full speed (a replanned path that
    /// starts at rest where the vehicle stands: full speed at once is continuous).
    pub fn adopt_leg(&mut self, leg: Leg, trajectory: LegTrajectory) {
        self.legs[leg.index()] = trajectory;
        self.leg_clock_s = 0.0;
        self.speed = SpeedProfile::constant(1.0);
    }

    /// Sets the speed factor to the constant `s` at once (a replanned leg standing at its
    /// start until the delay check lets it go, then flown at full speed: its reference starts
    /// at rest, so the step is continuous).
    pub fn stand_at(&mut self, s: f64) {
        self.speed = SpeedProfile::constant(s);
    }

    /// Stands on its leg: the speed factor 0 ([`Vehicle::stand_at`]).
    pub fn stand(&mut self) {
        self.stand_at(0.0);
    }

    /// Ramps the speed factor from its value at `t_s` to `target` over `duration_s`.
    pub fn retarget_speed(&mut self, t_s: f64, target: f64, duration_s: f64) {
        self.speed.retarget(t_s, target, duration_s);
    }

    /// The first leg may run on past the standoff point.
    pub fn open_gate(&mut self) {
        self.gate_closed = false;
    }

    /// The mission is done for it: hold home, and stop the motors on touch-down.
    pub fn land(&mut self) {
        self.landing = true;
    }

    /// Closes the gripper at `t_s`; false (it stays open) if a gripper fault stops it.
    pub fn close_gripper(&mut self, t_s: f64) -> bool {
        if self.faults.gripper_fails(t_s, GripperFailure::Close) {
            return false;
        }
        self.gripper_closed = true;
        true
    }

    /// Opens the gripper at `t_s`; false (it stays closed) if a gripper fault stops it.
    pub fn open_gripper(&mut self, t_s: f64) -> bool {
        if self.faults.gripper_fails(t_s, GripperFailure::Open) {
            return false;
        }
        self.gripper_closed = false;
        true
    }

    /// The payload mass its plant carries from the next physics step on [kg] (the world's
    /// couplings: a rigid grip's share, ramped up by the lift off a platform).
    pub fn set_plant_payload_kg(&mut self, kg: f64) {
        self.plant_payload_kg = kg;
    }

    /// The payload mass its plant carried at the last physics step [kg].
    pub fn plant_payload_kg(&self) -> f64 {
        self.plant_payload_kg
    }

    /// The horizontal disturbance force the controller feeds forward, world NED [N].
    pub fn set_disturbance_force(&mut self, force_ned: DVec3) {
        self.controller.set_disturbance_force(force_ned);
    }

    // --- What the vehicle reports. ---

    /// True state (ground truth: for the referee and the reports, not for decisions).
    pub fn state(&self) -> &QuadState {
        &self.state
    }

    /// The legs it follows.
    pub fn legs(&self) -> &[LegTrajectory] {
        &self.legs
    }

    /// The leg it follows.
    pub fn leg(&self) -> Option<Leg> {
        self.leg
    }

    /// Leg-clock reading [s].
    pub fn leg_clock_s(&self) -> f64 {
        self.leg_clock_s
    }

    /// The speed factor's profile.
    pub fn speed(&self) -> &SpeedProfile {
        &self.speed
    }

    /// Whether the gripper is closed.
    pub fn gripper_closed(&self) -> bool {
        self.gripper_closed
    }

    /// Whether it has reached the end of `leg` (its reference at rest there).
    pub fn arrived(&self, leg: Leg) -> bool {
        self.leg == Some(leg) && self.leg_clock_s >= self.legs[leg.index()].duration_s() - 1e-9
    }

    /// The controller's attitude error `η_d − η` at its last update, negated as reported
    /// (roll, pitch, yaw) [rad].
    pub fn attitude_error_rpy(&self) -> DVec3 {
        -self.controller.telemetry().attitude_error
    }

    /// What its controller counted so far.
    pub fn control_figures(&self) -> ControlFigures {
        ControlFigures {
            swing_damping: self.swing_damping.as_ref().map(|d| d.figures()),
            ..self.controller.figures()
        }
    }

    /// The load on its cable, as the world integrated it (`None`: it holds none); the
    /// recorder's samples carry it.
    pub(super) fn set_hooked_load(&mut self, load: Option<HookedLoad>) {
        self.hooked_load = load;
    }

    /// The member reference its team's controller gives it for the next physics step
    /// (`None`: it flies its leg again).
    pub(super) fn set_team_reference(&mut self, reference: Option<ReferenceSample>) {
        self.team_reference = reference;
    }

    /// The payload estimate its software gave for the segment being flown [kg] (`None`
    /// between segments): a team member's is its own cable's share of the load, which its
    /// team sums when it estimates the load ([`TeamPlan`]).
    pub(super) fn segment_payload_estimate_kg(&self) -> Option<f64> {
        self.segment.as_ref().map(|s| s.payload_estimate_kg)
    }

    /// Its team's load is set down (`true`) or not, as its hook feels it.
    pub(super) fn set_team_load_set_down(&mut self, set_down: bool) {
        self.team_load_set_down = set_down;
    }

    /// Whether the load on its own cable rests on a surface (`None`: its hook holds no load of
    /// its own; a team's is the team's): what a load cell at the hook tells, the cable slack
    /// and the pull off.
    pub fn own_hooked_load_resting(&self) -> Option<bool> {
        self.hooked_load
            .filter(|l| l.team.is_none())
            .map(|l| l.resting)
    }

    /// Whether its team's load has been set down at the drop and its hook feels it resting
    /// (its cable slack, the pull off), or the team has let go of it there.
    pub fn team_load_set_down(&self) -> bool {
        self.team_load_set_down
    }

    /// Its team gave its carry up for it, short of its share (the team's controller tells it).
    pub(super) fn set_team_gave_up(&mut self, gave_up: TeamGaveUp) {
        self.team_gave_up = Some(gave_up);
    }

    /// Whether its team gave its carry up because it was short of its share, and when.
    pub fn team_gave_up(&self) -> Option<TeamGaveUp> {
        self.team_gave_up
    }

    /// Whether it flies a team's member reference.
    pub fn flies_team_reference(&self) -> bool {
        self.team_reference.is_some()
    }

    /// `∫‖jerk‖² dt` of its flight so far ([`JerkMeter`]) [m²/s⁵].
    pub fn jerk_sq_integral_m2_s5(&self) -> f64 {
        self.jerk.integral_m2_s5()
    }

    /// Of that, what the steps right after its software's calls added [m²/s⁵].
    pub fn jerk_sq_at_software_calls_m2_s5(&self) -> f64 {
        self.jerk.at_software_calls_m2_s5()
    }

    /// Times its controller's solves with the caller's `clock` (`None`: stops).
    pub fn set_solve_clock(&mut self, clock: Option<crate::control::SolveClock>) {
        self.controller.set_solve_clock(clock);
    }

    /// The wall time of each of its controller's timed solves [µs].
    pub fn solve_times_us(&self) -> &[f32] {
        use crate::control::PositionLoop as _;
        self.controller.position_loop().solve_times_us()
    }

    /// Whether its radio is silent at `t_s` (a silence fault).
    pub fn radio_silent(&self, t_s: f64) -> bool {
        self.faults.silent(t_s)
    }

    /// Reads the sensors at `t_s` (the truth without a sensor fault) and keeps the reading
    /// for [`Vehicle::sensed`].
    pub fn sense(&mut self, t_s: f64) -> QuadState {
        self.measured = if self.faults.sensing_faulty(t_s) {
            self.faults.measure(t_s, &self.state)
        } else {
            self.state
        };
        self.measured
    }

    /// What the software's own checks read at `t_s`: the truth, or under a sensor fault the
    /// last [`Vehicle::sense`] reading.
    pub fn sensed(&self, t_s: f64) -> &QuadState {
        if self.faults.sensing_faulty(t_s) {
            &self.measured
        } else {
            &self.state
        }
    }

    /// What the on-board estimator reads at `t_s`: the measured motion and the rotor outputs
    /// the flight software believes in. Under a thrust loss the rotors deliver less than the
    /// software thinks, so the estimator reads the undiminished outputs (and sees the
    /// deficit as payload); a team member knows its loss and reads what its rotors deliver.
    pub fn estimator_input(&self, t_s: f64, measured: &QuadState) -> EstimatorInput {
        let mut input = EstimatorInput::from_state(measured);
        let e = self.faults.effectiveness(t_s);
        if e < 1.0 && e > 0.0 && !self.compensates_thrust_loss() {
            input.thrust_n /= e;
            input.torque_body_nm /= e;
        }
        input
    }
}
