//! Everything a mission needs, in one validated struct, and the choices it is made of
//! ([`HandoverMode`], [`HandoverProtocol`], [`SyncRule`]).
//!
//! A scenario file validates straight into it (`crate::scenario`, which imports this module;
//! this module never imports the scenario). The mission reads only this struct, so a mission
//! can also be set up in code: `MissionSetup::paper()` (the empty scenario file, defined in
//! `crate::scenario`) changed field by field; [`MissionSetup::validate`] then checks what
//! the mission relies on.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::control::ControllerConfig;
use crate::dynamics::QuadrotorParams;
use crate::estimate::{EstimatorConfig, EstimatorKind};
use crate::plan::PlannerConfig;
use crate::trajectory::TrajectoryConfig;
use crate::world::World;

use super::link::LinkProfile;
use super::roles::{Delivery, Pickup, Roles};
use super::{MissionError, TickClock};

/// Margin kept between two UAVs' spheres by the deconfliction check [m]: it absorbs the
/// tracking error (the pickup transient sags about 0.4 m) and the one-tick age of the intent.
/// The traffic rules keep it (`traffic.rs`), and so do the planner's replans.
pub const TRAFFIC_SEPARATION_MARGIN_M: f64 = 0.5;

/// How the UAVs' traffic signals reach each other (`sim.v2v`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum V2v {
    /// Every UAV hears every other's signal one tick old, outside the radio and its faults.
    #[default]
    Ideal,
    /// Each signal goes to each other UAV over its own link (the worse of the two UAVs'
    /// `comms` profiles, and the radio faults of either UAV's radio); a receiver keeps the
    /// newest signal per sender ([`super::traffic`]).
    Radio,
}

/// How the payload passes from one UAV to the next (`handover.mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HandoverMode {
    /// The report: the giver puts the payload on the platform, the receiver picks it up.
    #[default]
    Relay,
    /// The article: the two UAVs meet in the air and the payload passes within `dsync_m`.
    MidAir,
}

/// When the giver lets go (`handover.protocol`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HandoverProtocol {
    /// The giver releases only after the receiver's attach confirmation arrives by radio.
    #[default]
    TwoPhase,
    /// The article's rule: release as soon as the coordinator sees the UAVs within `dsync_m`.
    DistanceTrigger,
}

/// When the receiver departs (`handover.sync`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SyncRule {
    /// The coordinator times the receiver's departure so that both arrive together.
    #[default]
    ArriveTogether,
    /// The report's rule: the receiver starts when the giver puts the payload down.
    OnPutDown,
}

/// How the payload hangs from its carrier (`payload.attach`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum PayloadAttach {
    /// A rigid grip: the payload moves with its holder's centre (the report's, the default).
    #[default]
    Rigid,
    /// A hook on a massless, inextensible, unilateral cable ([`crate::physics`]) from the
    /// holder's centre: the load hangs below, swings, and its tension is a force on the plant.
    Cable {
        /// The cable's length [m].
        length_m: f64,
    },
}

impl PayloadAttach {
    /// The cable's length [m], `None` for a rigid grip.
    pub fn cable_length_m(&self) -> Option<f64> {
        match *self {
            PayloadAttach::Rigid => None,
            PayloadAttach::Cable { length_m } => Some(length_m),
        }
    }
}

/// Where a cable's load set down below `point_ned` rests: on the surface below it (a
/// platform's top or the ground), its centre `radius_m` above; `None` without a surface.
pub fn resting_load_below(world: &World, point_ned: DVec3, radius_m: f64) -> Option<DVec3> {
    world
        .support_height_below(point_ned)
        .map(|top_z| DVec3::new(point_ned.x, point_ned.y, top_z - radius_m))
}

/// Scenario spelling of a handover mode.
pub fn mode_name(mode: HandoverMode) -> &'static str {
    match mode {
        HandoverMode::Relay => "relay",
        HandoverMode::MidAir => "mid-air",
    }
}

/// Scenario spelling of a handover protocol.
pub fn protocol_name(protocol: HandoverProtocol) -> &'static str {
    match protocol {
        HandoverProtocol::TwoPhase => "two-phase",
        HandoverProtocol::DistanceTrigger => "distance-trigger",
    }
}

/// One UAV of the relay.
#[derive(Debug, Clone, PartialEq)]
pub struct UavSetup {
    /// Name ("uav1").
    pub name: String,
    /// Home (take-off and landing point), world NED [m].
    pub home_ned: DVec3,
    /// Its vehicle parameters.
    pub vehicle: QuadrotorParams,
    /// Its controller.
    pub control: ControllerConfig,
    /// Its mass estimator.
    pub estimator: EstimatorConfig,
}

/// Handover settings.
#[derive(Debug, Clone, PartialEq)]
pub struct HandoverSetup {
    /// Handover points, world NED [m]; point `h` is where handover `h` is made: its giver's
    /// drop and its receiver's pickup ([`MissionSetup::roles`]).
    pub points_ned: Vec<DVec3>,
    /// Relay or mid-air.
    pub mode: HandoverMode,
    /// Two-phase or distance-trigger.
    pub protocol: HandoverProtocol,
    /// Mid-air transfer distance between the UAVs (and the distance-trigger threshold) [m].
    pub dsync_m: f64,
    /// Departure rule.
    pub sync: SyncRule,
    /// The receiver's estimator starts from the giver's estimate.
    pub inherit_mass: bool,
    /// Mid-air: horizontal distance of the receiver's meeting point from the handover point [m].
    pub meet_offset_m: f64,
    /// Mid-air: the closest giver and receiver may come while both are in the handover zone [m].
    pub min_separation_m: f64,
    /// Mid-air, two-phase: the longest the two hold the payload together; then the receiver
    /// lets go (the hold aborted, the giver keeping the payload) and grips again
    /// `regrip_after_s` later [s].
    pub shared_hold_timeout_s: f64,
    /// Mid-air, two-phase: the receiver's wait after an aborted hold before it grips again [s].
    pub regrip_after_s: f64,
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

/// The slowest link's round trip, `2 · max(latency + jitter)` [s]: the longest a receiver's
/// `Attached` up and the coordinator's `Release` down take without loss.
pub fn worst_round_trip_s(links: &[LinkProfile]) -> f64 {
    links
        .iter()
        .map(|l| 2.0 * (l.latency_s + l.jitter_s))
        .fold(0.0, f64::max)
}

/// The validated inputs of one mission.
#[derive(Debug, Clone)]
pub struct MissionSetup {
    /// Scenario name.
    pub name: String,
    /// What the mission is (the file's `description`; empty when none is given).
    pub description: String,
    /// Seed of every random stream of the mission.
    pub seed: u64,
    /// Lockstep tick [s].
    pub lockstep_s: f64,
    /// Physics rate [Hz].
    pub physics_rate_hz: f64,
    /// Controller rate [Hz].
    pub control_rate_hz: f64,
    /// Recording rate [Hz].
    pub record_rate_hz: f64,
    /// Simulated-time limit [s].
    pub time_limit_s: f64,
    /// Radius of the sphere that stands for a UAV in collision and separation checks [m].
    pub uav_radius_m: f64,
    /// Look-ahead for moving obstacles [s].
    pub mover_horizon_s: f64,
    /// Hold time after which a UAV asks for a new plan around the mover (0: never) [s].
    pub replan_after_s: f64,
    /// The UAVs give way to each other on board ([`super::traffic`]).
    pub deconflict: bool,
    /// How their traffic signals travel (`sim.v2v`).
    pub v2v: V2v,
    /// Over the radio, a change of motion waits for the worst delay and a stale signal is
    /// trusted only that long ([`MissionSetup::v2v_check_window_s`]; `sim.v2v_delay_check`).
    pub v2v_delay_check: bool,
    /// Obstacles and bounds.
    pub world: World,
    /// Planner settings.
    pub planner: PlannerConfig,
    /// Trajectory settings (total route time, pauses, law).
    pub trajectory: TrajectoryConfig,
    /// True payload mass [kg].
    pub payload_mass_kg: f64,
    /// Where the payload starts, world NED [m].
    pub pickup_ned: DVec3,
    /// Final drop point, world NED [m].
    pub drop_ned: DVec3,
    /// Attach/release distance of the report's mass switch [m].
    pub attach_radius_m: f64,
    /// Climb above the grip altitude over which a platform's payload's weight comes onto the
    /// UAV (0: at once, the report's mass switch) [m].
    pub lift_m: f64,
    /// Rigid grip or cable (`payload.attach`, `payload.cable_length_m`).
    pub attach: PayloadAttach,
    /// Radius of the sphere that stands for a hanging load in contact checks, and of its
    /// resting height above a surface (`payload.radius_m`; a cable's load only) [m].
    pub payload_radius_m: f64,
    /// Parasitic drag coefficient of a hanging load, `c_D = ½ ρ C_D A` [kg/m]: the wind's
    /// drag `c_D |w − v| (w − v)` on it, `w` the air where its holder flies
    /// (`payload.drag_kg_m`; by default a smooth sphere of `payload.radius_m`,
    /// [`crate::physics::sphere_drag_kg_m`]).
    pub payload_drag_kg_m: f64,
    /// The UAVs, in the scenario's `[[uav]]` order (their index everywhere).
    pub uavs: Vec<UavSetup>,
    /// Who takes the payload where and hands it to whom ([`super::roles`]).
    pub roles: Roles,
    /// Handover settings.
    pub handover: HandoverSetup,
    /// Radio profile per UAV.
    pub links: Vec<LinkProfile>,
    /// Injected faults, in scenario order (radio faults act in the radio, the others on
    /// board the UAVs they name).
    pub faults: Vec<crate::fault::Fault>,
}

/// The one check of a mid-air meeting offset [m] (the receiver's distance from the handover
/// point while it waits): beyond touching, `2 × uav_radius_m`, and within reach, below
/// `dsync_m`. `None` when it can work, else the problem, in the scenario's keys. Scenario
/// validation calls it for a `handover.meet_offset_m` given in the file,
/// [`MissionSetup::validate`] for the resolved offset of a mid-air mission.
pub fn meet_offset_problem(offset_m: f64, dsync_m: f64, uav_radius_m: f64) -> Option<String> {
    let touch = 2.0 * uav_radius_m;
    (!(offset_m > touch && offset_m < dsync_m)).then(|| {
        format!(
            "must be > 2 × sim.uav_radius_m = {touch} m (the UAVs must not touch while the receiver waits) and < handover.dsync_m = {dsync_m} m (or the UAVs can never be within reach), got {offset_m}"
        )
    })
}

impl MissionSetup {
    /// RMADER's delay-check window `Δ` [s]: the worst delay of a traffic signal over the
    /// vehicle-to-vehicle radio, the largest `latency_s + jitter_s` of any UAV's link
    /// (radio faults that add latency are not foreseen: a signal they make later is stale).
    /// `None` unless `sim.v2v = "radio"` with the delay check on.
    pub fn v2v_check_window_s(&self) -> Option<f64> {
        (self.v2v == V2v::Radio && self.v2v_delay_check).then(|| {
            self.links
                .iter()
                .map(|l| l.latency_s + l.jitter_s)
                .fold(0.0, f64::max)
        })
    }

    /// The mission's tick grid: the tick, the physics, control, estimator (the first UAV's
    /// sample time; every UAV's is checked equal by [`MissionSetup::validate`]) and recording
    /// rates, and the time limit; the error names the key that does not fit the grid.
    pub fn tick_clock(&self) -> Result<TickClock, MissionError> {
        let sample_time_s = self.uavs.first().map_or(0.0, |u| u.estimator.sample_time_s);
        TickClock::new(
            self.lockstep_s,
            self.physics_rate_hz,
            self.control_rate_hz,
            sample_time_s,
            self.record_rate_hz,
            self.time_limit_s,
        )
    }

    /// The steady z error [m] of UAV `i` carrying the payload while its controller believes
    /// it carries nothing (no estimator): `Δm g / (m kp_z)`: the PD position loop's force
    /// deficit divided by its stiffness (the controller's thrust is `m (g + kp e + …)`). With
    /// the defaults 0.1·9.81/(0.3·3) ≈ 1.09 m, larger than `attach_radius_m` (0.3), which is
    /// why the report's test 5 never releases.
    pub fn no_estimator_sag_m(&self, i: usize) -> f64 {
        let u = &self.uavs[i];
        let kp_z = u.control.gains.position[2].kp;
        self.payload_mass_kg * u.vehicle.gravity_m_s2 / (u.vehicle.mass_kg * kp_z)
    }

    /// Whether UAV `i`'s estimator is switched off (its controller never learns the payload).
    pub fn estimator_is_off(&self, i: usize) -> bool {
        self.uavs[i].estimator.kind == EstimatorKind::None
    }

    /// Pickup point of UAV `i` (the payload's start, or the point of the handover at which
    /// it receives the payload; a transit UAV's home).
    pub fn pickup_of(&self, i: usize) -> DVec3 {
        match self.roles.pickup(i) {
            Some(Pickup::Start) => self.pickup_ned,
            Some(Pickup::Handover(h)) => self.handover.points_ned[h],
            None => self.uavs[i].home_ned,
        }
    }

    /// Drop point of UAV `i` (the point of the handover at which it gives the payload on, or
    /// the final drop; a transit UAV's goal).
    pub fn drop_of(&self, i: usize) -> DVec3 {
        match self.roles.delivery(i) {
            Some(Delivery::Drop) => self.drop_ned,
            Some(Delivery::Handover(h)) => self.handover.points_ned[h],
            None if self.roles.team_seat(i).is_some() => self.drop_ned,
            None => self
                .roles
                .transit(i)
                .map_or(self.uavs[i].home_ned, |t| t.goal_ned),
        }
    }

    /// What a team carry relies on that the mission does not fly yet (issue 31's next steps):
    /// the error names the key.
    fn validate_team(&self, team: &super::roles::TeamTask) -> Result<(), MissionError> {
        let bad = |field: &'static str, problem: &str| {
            Err(MissionError::InvalidConfig {
                field,
                problem: problem.into(),
            })
        };
        if team.len() != self.uavs.len() {
            return bad(
                "task[0].uavs",
                "a team carry flies with no UAV outside the team yet (the team's traffic with other UAVs is not built): name every UAV in the team",
            );
        }
        if !self.world.moving().is_empty() {
            return bad(
                "moving",
                "a team carry among moving obstacles is not flown yet (the team's load path does not wait for them)",
            );
        }
        // A thrust loss is flown (the cone program splits within what each member's rotors
        // give); the radio's, the software's and the other physical faults are not yet.
        if let Some((i, f)) = self
            .faults
            .iter()
            .enumerate()
            .find(|(_, f)| !matches!(f.kind, crate::fault::FaultKind::ThrustLoss { .. }))
        {
            return Err(MissionError::InvalidConfig {
                field: "faults",
                problem: format!(
                    "a {} fault (faults[{i}]) on a team carry is not flown yet: only thrust-loss is",
                    f.kind.name()
                ),
            });
        }
        if self.planner.kind.plans_in_time() {
            return bad(
                "planner.kind",
                "planning in time does not plan a team carry yet: use a planner in space",
            );
        }
        Ok(())
    }

    /// Checks what the mission itself relies on; the error names the scenario key.
    pub fn validate(&self) -> Result<(), MissionError> {
        let bad = |field: &'static str, problem: String| {
            Err(MissionError::InvalidConfig { field, problem })
        };
        let team = self.roles.teams().first();
        if let Some(team) = team {
            self.validate_team(team)?;
        }
        let carriers = self.roles.carrying_order().len();
        if self.uavs.is_empty() || (team.is_none() && self.roles.carries_payload() && carriers < 2)
        {
            let what = if carriers == self.uavs.len() {
                "UAVs"
            } else {
                "carriers (UAVs with task = \"carry\")"
            };
            return bad(
                "uav",
                format!("a relay needs at least 2 {what}, got {carriers}"),
            );
        }
        if self.planner.kind.plans_in_time() && carriers < self.uavs.len() {
            return bad(
                "planner.kind",
                "planning in time does not plan transit tasks yet: use a planner in space".into(),
            );
        }
        if self.roles.uav_count() != self.uavs.len() {
            return bad(
                "uav",
                format!(
                    "the roles are for {} UAVs, the mission has {}",
                    self.roles.uav_count(),
                    self.uavs.len()
                ),
            );
        }
        if self.handover.points_ned.len() != self.roles.handover_count() {
            return bad(
                "handover.points",
                format!(
                    "{} {} need {} handover points, got {}",
                    carriers,
                    if carriers == self.uavs.len() {
                        "UAVs"
                    } else {
                        "carriers"
                    },
                    self.roles.handover_count(),
                    self.handover.points_ned.len()
                ),
            );
        }
        if self.links.len() != self.uavs.len() {
            return bad(
                "comms.link",
                format!(
                    "expected one radio profile per UAV, got {}",
                    self.links.len()
                ),
            );
        }
        for (field, v) in [
            ("payload.mass_kg", self.payload_mass_kg),
            ("payload.attach_radius_m", self.attach_radius_m),
            ("handover.dsync_m", self.handover.dsync_m),
            ("sim.uav_radius_m", self.uav_radius_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, format!("must be finite and > 0, got {v}"));
            }
        }
        if self.handover.mode == HandoverMode::MidAir
            && let Some(problem) = meet_offset_problem(
                self.handover.meet_offset_m,
                self.handover.dsync_m,
                self.uav_radius_m,
            )
        {
            return bad("handover.meet_offset_m", problem);
        }
        if !(self.handover.meet_offset_m.is_finite() && self.handover.meet_offset_m >= 0.0) {
            return bad(
                "handover.meet_offset_m",
                format!(
                    "must be finite and >= 0, got {}",
                    self.handover.meet_offset_m
                ),
            );
        }
        let min_sep = self.handover.min_separation_m;
        if !(min_sep.is_finite() && min_sep > 0.0) {
            return bad(
                "handover.min_separation_m",
                format!("must be finite and > 0, got {min_sep}"),
            );
        }
        if !(self.lift_m.is_finite() && self.lift_m >= 0.0) {
            return bad(
                "payload.lift_m",
                format!("must be finite and >= 0, got {}", self.lift_m),
            );
        }
        if let Some(l) = self.attach.cable_length_m()
            && !(l.is_finite() && l > 0.0)
        {
            return bad(
                "payload.cable_length_m",
                format!("must be finite and > 0, got {l}"),
            );
        }
        if !(self.payload_drag_kg_m.is_finite() && self.payload_drag_kg_m >= 0.0) {
            return bad(
                "payload.drag_kg_m",
                format!("must be finite and >= 0, got {}", self.payload_drag_kg_m),
            );
        }
        if !(self.payload_radius_m.is_finite() && self.payload_radius_m > 0.0) {
            return bad(
                "payload.radius_m",
                format!("must be finite and > 0, got {}", self.payload_radius_m),
            );
        }
        if self.handover.mode == HandoverMode::MidAir && min_sep >= self.handover.meet_offset_m {
            return bad(
                "handover.min_separation_m",
                format!(
                    "the mid-air minimum separation ({min_sep} m) must be below the meeting offset ({} m), or every mid-air handover is a contact",
                    self.handover.meet_offset_m
                ),
            );
        }
        let timeout = self.handover.shared_hold_timeout_s;
        // The Release must be able to arrive inside the window in which the giver obeys it
        // (until a tick before the receiver lets go), or no mid-air handover ever completes.
        let shortest = worst_round_trip_s(&self.links) + 2.0 * self.lockstep_s;
        let two_phase_mid_air = self.handover.mode == HandoverMode::MidAir
            && self.handover.protocol == HandoverProtocol::TwoPhase;
        if two_phase_mid_air && !(timeout.is_finite() && timeout > shortest) {
            return bad(
                "handover.shared_hold_timeout_s",
                format!(
                    "{timeout} s is too short: the receiver's Attached up and the Release down take up to {shortest:.3} s over the slowest link (twice its latency plus jitter, and two ticks), so no mid-air handover could complete"
                ),
            );
        }
        if !(self.handover.regrip_after_s.is_finite() && self.handover.regrip_after_s > 0.0) {
            return bad(
                "handover.regrip_after_s",
                format!(
                    "must be finite and > 0, got {}",
                    self.handover.regrip_after_s
                ),
            );
        }
        let ts = self.uavs[0].estimator.sample_time_s;
        if self.uavs.iter().any(|u| u.estimator.sample_time_s != ts) {
            return bad(
                "estimator.sample_time_s",
                "every UAV's estimator must sample at the same rate".into(),
            );
        }
        if !(self.mover_horizon_s.is_finite() && self.mover_horizon_s >= 0.0) {
            return bad(
                "sim.mover_horizon_s",
                format!("must be finite and >= 0, got {}", self.mover_horizon_s),
            );
        }
        if !(self.replan_after_s.is_finite() && self.replan_after_s >= 0.0) {
            return bad(
                "sim.replan_after_s",
                format!("must be finite and >= 0, got {}", self.replan_after_s),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_meeting_offset_must_lie_between_touching_and_dsync() {
        // UAV radius 0.2 m: touching at 0.4 m; dsync 0.5 m.
        assert_eq!(meet_offset_problem(0.45, 0.5, 0.2), None);
        for bad in [0.4, 0.39, 0.5, 0.6, -1.0, f64::NAN, f64::INFINITY] {
            let problem = meet_offset_problem(bad, 0.5, 0.2).expect("refused");
            assert!(problem.contains(&format!("got {bad}")), "{problem}");
        }
    }

    #[test]
    fn a_mid_air_setup_refuses_an_offset_the_scenario_would_refuse() {
        let mut s = MissionSetup::paper();
        s.handover.mode = HandoverMode::MidAir;
        assert_eq!(s.validate(), Ok(()));
        s.handover.meet_offset_m = 0.4;
        match s.validate() {
            Err(MissionError::InvalidConfig { field, .. }) => {
                assert_eq!(field, "handover.meet_offset_m");
            }
            other => panic!("{other:?}"),
        }
        // A relay does not meet in the air: its offset is not checked against dsync.
        s.handover.mode = HandoverMode::Relay;
        assert_eq!(s.validate(), Ok(()));
    }
}
