//! Ground truth: where the payload is, who holds it, separation, collisions, figures, outcome.
//!
//! The referee is not a participant and moves nothing: it reads the UAVs' true states from
//! their tick reports and the physical world's custody events (grips, lift-offs, releases,
//! puts on a platform, drops, landings, each at its physics step:
//! [`super::vehicle::CustodyEvent`]; the rules that make them are in
//! `src/mission/vehicle/custody.rs`) and judges the mission from them: a payload dropped
//! anywhere but at a put point has failed it. The referee belongs to the environment of the
//! schedule ([`super::lockstep::Environment`]), so the actor run and the plain run decide
//! the same things in the same order, and no agent reads it.
//!
//! Rooms: this file holds the referee's state and its tick (`step`) and safety; `payload`
//! judging custody and the handover figures; `figures` the per-tick figures and the summary
//! parts; `verdict` the outcome's cause.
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

use crate::frames::ned_to_enu;

use super::clock::TickClock;
use super::outcome::{
    AbortNote, Bound, Cause, EstimateNote, Fall, HoldNote, NoPickup, PickupAt, Stuck, TeamEnd,
};
use super::planner::{MissionPlan, NoPlanner, VerticalBlock};
use super::protocol::{HoldCause, Phase, UavEvent};
use super::roles::Roles;
use super::safety::{SafetyMonitor, TickPath};
pub use super::setup::zone_radius;
use super::setup::{HandoverMode, MissionSetup};
pub use super::summary::{CableLegSummary, CableSummary};
use super::summary::{
    HandoverSummary, Outcome, OutcomeKind, PayloadSummary, SafetySummary, TransitSummary,
    UavSummary,
};
use super::uav::UavTickReport;
use super::vehicle::{AbortResponse, SlingTrace, TeamFigures};
use super::vehicle::{CustodyEvent, LeftTo};
use cable::CableFigures;

pub use super::vehicle::{PayloadPhase, PayloadSnapshot};

mod cable;
mod figures;
mod payload;
mod verdict;

/// Window after an attach in which the pickup transient is measured [s].
const PICKUP_WINDOW_S: f64 = 5.0;
/// A reference this close to the handover point has arrived there [m].
const ARRIVED_M: f64 = 1e-3;
/// Mass-convergence band: ±5 % of the true payload mass (issue 4).
const CONVERGENCE_BAND: f64 = 0.05;
/// A transit UAV within this of its goal (true position) when it arrived reached it [m]: the
/// distance under which its software counts itself there.
const GOAL_TOLERANCE_M: f64 = 0.3;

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
    /// Why its last replan of the current hold got no planner's answer, if it did not.
    unanswered_replan: Option<NoPlanner>,
    phase: Option<Phase>,
    /// A transit's arrival (its phase `done`) [s], and its true distance from the goal at
    /// the end of that tick [m].
    arrived: Option<(f64, f64)>,
    /// Its controller's counters at its last report.
    control: crate::control::ControlFigures,
    /// `∫‖jerk‖² dt` of its flight so far [m²/s⁵].
    jerk_sq_integral_m2_s5: f64,
    jerk_sq_at_software_calls_m2_s5: f64,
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
    /// Shared holds the receiver let go of (aborted mid-air attempts).
    aborted_holds: u32,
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
    /// The hooked load over the tick being judged (from the world), and the cable's figures.
    sling: SlingTrace,
    /// A hooked team's cables over the tick ([`Referee::note_team`]).
    team_traces: Vec<SlingTrace>,
    /// The team's figures as the world counts them (`None`: no team).
    team: Option<TeamFigures>,
    cable: CableFigures,
    cable_on: bool,
    dt_s: f64,
    steps_per_tick: u32,
    /// Who gives to whom at each handover.
    roles: Roles,
    tick_s: f64,
    max_ticks: u64,
    attach_radius: f64,
    mode: HandoverMode,
    /// `handover.shared_hold_timeout_s`, for the reasons [s].
    shared_hold_timeout_s: f64,
    points: Vec<DVec3>,
    /// Where the payload should rest when put down at each handover point: the point (a rigid
    /// grip), or the surface below it (a cable's load), NED [m].
    put_targets: Vec<DVec3>,
    drop_ned: DVec3,
    drops_of: Vec<DVec3>,
    estimator_off: Vec<bool>,
    /// The payload's mass [kg].
    payload_mass_kg: f64,
    /// Where the world said the payload was at the last tick's end.
    payload: PayloadSnapshot,
    /// Who holds it, as the custody events said (a shared hold's giver first).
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
    /// The payload rests on its platform although gripped (not lifted off yet).
    support_grip: bool,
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
        let meeting: Vec<(usize, usize, DVec3, f64)> = if mid_air {
            setup
                .handover
                .points_ned
                .iter()
                .enumerate()
                .map(|(h, &p)| {
                    let pair = setup.roles.handover(h);
                    (pair.giver, pair.receiver, p, zone)
                })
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
            sling: SlingTrace::default(),
            team_traces: Vec::new(),
            team: None,
            cable: CableFigures::new(setup.attach.cable_length_m().unwrap_or(0.0)),
            cable_on: setup.attach.cable_length_m().is_some(),
            dt_s: clock.physics_dt_s,
            steps_per_tick: clock.physics_steps_per_tick,
            roles: setup.roles.clone(),
            tick_s,
            max_ticks,
            attach_radius: setup.attach_radius_m,
            mode: setup.handover.mode,
            shared_hold_timeout_s: setup.handover.shared_hold_timeout_s,
            points: setup.handover.points_ned.clone(),
            put_targets: setup
                .handover
                .points_ned
                .iter()
                .map(|&p| put_target(setup, p))
                .collect(),
            drop_ned: setup.drop_ned,
            drops_of: (0..n).map(|i| setup.drop_of(i)).collect(),
            estimator_off: (0..n).map(|i| setup.estimator_is_off(i)).collect(),
            payload_mass_kg: setup.payload_mass_kg,
            payload: PayloadSnapshot {
                position_ned: put_target(setup, setup.pickup_ned),
                state: PayloadPhase::Resting,
            },
            holders: Vec::new(),
            last_holder: None,
            delivered: false,
            drop: None,
            landed_after_drop: false,
            uavs: vec![UavMetrics::default(); n],
            handovers: vec![HandoverMetrics::default(); setup.roles.handover_count()],
            grip_offsets: setup
                .handover
                .points_ned
                .iter()
                .zip(&plan.meeting_points_ned)
                .map(|(&p, &m)| {
                    if mid_air {
                        m - p
                    } else {
                        // A hook grips above its resting load at the point's height.
                        p - put_target(setup, p)
                    }
                })
                .collect(),
            support_grip: false,
            last_positions: setup.uavs.iter().map(|u| u.home_ned).collect(),
            monitor,
            outcome: None,
            inherited: vec![None; setup.roles.handover_count()],
        }
    }

    /// Records the mass the coordinator sent for inheritance at `handover`.
    pub fn note_inherited(&mut self, handover: usize, kg: f64) {
        if let Some(slot) = self.inherited.get_mut(handover)
            && slot.is_none()
        {
            *slot = Some(kg);
        }
    }

    /// Where the payload was at the last tick's end (the world's snapshot).
    pub fn payload_snapshot(&self) -> PayloadSnapshot {
        self.payload
    }

    /// The outcome, once decided.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// Judges tick `k` from its reports (sorted by UAV), the world's custody events of the
    /// tick and where the payload is at its end: custody, metrics, safety, outcome.
    pub fn step(
        &mut self,
        k: u64,
        reports: &[UavTickReport],
        custody: &[CustodyEvent],
        payload: PayloadSnapshot,
    ) {
        self.payload = payload;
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
            self.judge_custody(custody);
            self.metrics(t, reports);
            self.safety(k, t, reports);
            if self.outcome.is_none() {
                self.decide_outcome(k, t, reports);
            }
        }
    }

    /// The world's hooked load over the tick the next [`Referee::step`] judges.
    pub fn note_sling(&mut self, trace: SlingTrace) {
        self.sling = trace;
    }

    /// The world's hooked team over the tick the next [`Referee::step`] judges: each
    /// member's cable (`traces`, seat order) and the team's figures so far.
    pub fn note_team(&mut self, traces: &[SlingTrace], figures: Option<&TeamFigures>) {
        self.team_traces.clear();
        self.team_traces.extend_from_slice(traces);
        self.team = figures.cloned();
    }

    /// The team's figures (`None`: no team).
    pub fn team_figures(&self) -> Option<&TeamFigures> {
        self.team.as_ref()
    }

    /// The team's figures for the summary (`None`: no team).
    pub fn team_summary(&self) -> Option<super::summary::TeamSummary> {
        let (f, task) = (self.team.as_ref()?, self.roles.teams().first()?);
        let finite = |x: f64| x.is_finite().then_some(x);
        Some(super::summary::TeamSummary {
            hooked_s: f.hooked_s,
            lift_off_s: f.lift_off_s,
            set_down_s: f.set_down_s,
            unhooked_s: f.unhooked_s,
            airborne_s: f.airborne_steps as f64 * self.dt_s,
            rms_load_error_m: f.rms_load_error_m(),
            max_load_error_m: f.max_load_error_m,
            cables: task
                .members
                .iter()
                .enumerate()
                .map(|(s, &m)| super::summary::TeamCableSummary {
                    uav: self.names[m].clone(),
                    min_tension_n: f.min_tension_n.get(s).copied().and_then(finite),
                    max_tension_n: (f.airborne_steps > 0)
                        .then(|| f.max_tension_n.get(s).copied())
                        .flatten(),
                    saturated_s: f.saturated_steps.get(s).copied().unwrap_or(0) as f64 * self.dt_s,
                })
                .collect(),
            min_member_distance_m: finite(f.min_member_distance_m),
            min_separation_m: task.min_separation_m,
            steps_below_separation: f.steps_below_separation,
            allocation_refusals: f.allocation_refusals,
            allocation: task.allocation.name(),
            allocation_steps: (task.allocation == crate::mission::roles::TeamAllocation::Cone)
                .then_some(super::summary::AllocationSteps {
                    closed_form: f.allocation_paths.closed_form,
                    dual: f.allocation_paths.dual,
                    cone_program: f.allocation_paths.cone_program,
                }),
            load_mass: task.load_mass.name(),
            flown_load_kg: f.flown_load_kg,
            estimate_settled_s: match task.load_mass {
                crate::mission::roles::TeamMass::Known => None,
                crate::mission::roles::TeamMass::Estimated { .. } => f.estimate_settled_s(),
            },
        })
    }

    /// The cable's figures (`None` for a rigid grip).
    pub fn cable_summary(&self) -> Option<CableSummary> {
        self.cable.summary(self.cable_on)
    }

    fn safety(&mut self, k: u64, t: f64, reports: &[UavTickReport]) {
        let paths: Vec<TickPath<'_>> = reports
            .iter()
            .map(|r| TickPath {
                start_ned: self.last_positions[r.uav],
                steps_ned: &r.path_ned,
            })
            .collect();
        let mut slings = vec![std::mem::take(&mut self.sling)];
        slings.append(&mut self.team_traces);
        self.monitor.check_tick_with_sling(k, t, &paths, &slings);
        self.cable.add_tick(
            &slings[0],
            reports,
            &self.names,
            t,
            self.dt_s,
            self.steps_per_tick,
        );
        for r in reports {
            self.last_positions[r.uav] = r.state.position_ned;
        }
    }
}

/// Where a payload put down at `point_ned` should rest: the point itself for a rigid grip,
/// the surface below it for a cable's load ([`super::setup::resting_load_below`]).
fn put_target(setup: &MissionSetup, point_ned: DVec3) -> DVec3 {
    match setup.attach {
        super::setup::PayloadAttach::Rigid => point_ned,
        super::setup::PayloadAttach::Cable { .. } => {
            super::setup::resting_load_below(&setup.world, point_ned, setup.payload_radius_m)
                .unwrap_or(point_ned)
        }
    }
}
