//! Everything a mission needs, gathered from a scenario in one validated struct.
//!
//! [`MissionSetup::from_scenario`] is the only place that reads [`Scenario`]; the rest of the
//! mission reads this struct, so the mission can also be set up directly in code (tests,
//! examples) with [`MissionSetup::paper`].

use glam::DVec3;

use crate::control::ControllerConfig;
use crate::dynamics::QuadrotorParams;
use crate::estimate::{EstimatorConfig, EstimatorKind};
use crate::frames::enu_to_ned;
use crate::plan::PlannerConfig;
use crate::scenario::Scenario;
use crate::trajectory::TrajectoryConfig;
use crate::world::World;

use super::MissionError;
use super::link::LinkProfile;

pub use crate::scenario::{HandoverMode, HandoverProtocol, HandoverSync as SyncRule};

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
    /// Handover points, world NED [m]; point `i` is UAV `i`'s drop and UAV `i+1`'s pickup.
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

/// Base of the default shared-hold timeout, to which twice the slowest link's round trip is
/// added [s].
pub const SHARED_HOLD_TIMEOUT_BASE_S: f64 = 5.0;

/// The default `handover.shared_hold_timeout_s` over `links`: [`SHARED_HOLD_TIMEOUT_BASE_S`]
/// plus twice the slowest link's round trip [s].
pub fn default_shared_hold_timeout_s(links: &[LinkProfile]) -> f64 {
    SHARED_HOLD_TIMEOUT_BASE_S + 2.0 * worst_round_trip_s(links)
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
    /// The UAVs, in relay order.
    pub uavs: Vec<UavSetup>,
    /// Handover settings.
    pub handover: HandoverSetup,
    /// Radio profile per UAV.
    pub links: Vec<LinkProfile>,
    /// Injected faults, in scenario order (radio faults act in the radio, the others on
    /// board the UAVs they name).
    pub faults: Vec<crate::fault::Fault>,
}

impl UavSetup {
    /// A UAV with the core's default vehicle, controller and estimator.
    pub fn new(name: &str, home_ned: DVec3) -> UavSetup {
        UavSetup {
            name: name.into(),
            home_ned,
            vehicle: QuadrotorParams::default(),
            control: ControllerConfig::default(),
            estimator: EstimatorConfig::default(),
        }
    }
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
    /// The report's mission (test 1) in the reconstructed paper scene, with the core's
    /// default configurations.
    pub fn paper() -> MissionSetup {
        let enu = |x: f64, y: f64, z: f64| enu_to_ned(DVec3::new(x, y, z));
        let links = vec![
            LinkProfile {
                latency_s: 0.05,
                ..LinkProfile::default()
            };
            2
        ];
        MissionSetup {
            name: "paper-test1".into(),
            seed: 1,
            lockstep_s: 0.05,
            physics_rate_hz: 1000.0,
            control_rate_hz: 1000.0,
            record_rate_hz: 50.0,
            time_limit_s: 400.0,
            uav_radius_m: 0.2,
            mover_horizon_s: 3.0,
            replan_after_s: 5.0,
            deconflict: true,
            world: World::paper_scene(),
            planner: PlannerConfig::default(),
            trajectory: TrajectoryConfig::default(),
            payload_mass_kg: 0.1,
            pickup_ned: enu(17.0, 10.0, 14.5),
            drop_ned: enu(10.0, 3.0, 12.5),
            attach_radius_m: 0.3,
            lift_m: 0.05,
            uavs: vec![
                UavSetup::new("uav1", enu(0.0, 0.0, 0.5)),
                UavSetup::new("uav2", enu(0.0, 20.0, 0.5)),
            ],
            handover: HandoverSetup {
                points_ned: vec![enu(10.0, 15.0, 16.5)],
                mode: HandoverMode::Relay,
                protocol: HandoverProtocol::TwoPhase,
                dsync_m: 0.5,
                sync: SyncRule::ArriveTogether,
                inherit_mass: true,
                meet_offset_m: 0.45,
                min_separation_m: 0.3,
                shared_hold_timeout_s: default_shared_hold_timeout_s(&links),
                regrip_after_s: 2.0,
            },
            links,
            faults: Vec::new(),
        }
    }

    /// Whether UAV `i`'s estimator is switched off (its controller never learns the payload).
    pub fn estimator_is_off(&self, i: usize) -> bool {
        self.uavs[i].estimator.kind == EstimatorKind::None
    }

    /// The mission of a validated scenario.
    pub fn from_scenario(scenario: &Scenario) -> MissionSetup {
        let sim = &scenario.sim;
        let dsync = scenario.handover.dsync_m;
        let meet_offset_m = scenario
            .handover
            .meet_offset_m
            .unwrap_or(0.5 * (2.0 * sim.uav_radius_m + dsync));
        let links = scenario.comms.links.clone();
        MissionSetup {
            name: scenario.name.clone(),
            seed: scenario.seed,
            lockstep_s: sim.lockstep_s,
            physics_rate_hz: f64::from(sim.physics_rate_hz),
            control_rate_hz: f64::from(sim.control_rate_hz),
            record_rate_hz: f64::from(sim.record_rate_hz),
            time_limit_s: sim.time_limit_s,
            uav_radius_m: sim.uav_radius_m,
            mover_horizon_s: sim.mover_horizon_s,
            replan_after_s: sim.replan_after_s,
            deconflict: sim.deconflict,
            world: scenario.world.clone(),
            planner: scenario.planner.clone(),
            trajectory: scenario.trajectory.clone(),
            payload_mass_kg: scenario.payload.mass_kg,
            pickup_ned: scenario.payload.pickup_ned,
            drop_ned: scenario.payload.drop_ned,
            attach_radius_m: scenario.payload.attach_radius_m,
            lift_m: scenario.payload.lift_m,
            uavs: scenario
                .uavs
                .iter()
                .map(|u| UavSetup {
                    name: u.name.clone(),
                    home_ned: u.home_ned,
                    vehicle: u.vehicle.clone(),
                    control: u.control,
                    estimator: u.estimator,
                })
                .collect(),
            handover: HandoverSetup {
                points_ned: scenario.handover.points_ned.clone(),
                mode: scenario.handover.mode,
                protocol: scenario.handover.protocol,
                dsync_m: dsync,
                sync: scenario.handover.sync,
                inherit_mass: scenario.handover.inherit_mass,
                meet_offset_m,
                min_separation_m: scenario.handover.min_separation_m,
                shared_hold_timeout_s: scenario
                    .handover
                    .shared_hold_timeout_s
                    .unwrap_or_else(|| default_shared_hold_timeout_s(&links)),
                regrip_after_s: scenario.handover.regrip_after_s,
            },
            links,
            faults: scenario.faults.clone(),
        }
    }

    /// Pickup point of UAV `i` (the payload's start, or the previous handover point).
    pub fn pickup_of(&self, i: usize) -> DVec3 {
        if i == 0 {
            self.pickup_ned
        } else {
            self.handover.points_ned[i - 1]
        }
    }

    /// Drop point of UAV `i` (its handover point, or the final drop for the last UAV).
    pub fn drop_of(&self, i: usize) -> DVec3 {
        if i + 1 == self.uavs.len() {
            self.drop_ned
        } else {
            self.handover.points_ned[i]
        }
    }

    /// Checks what the mission itself relies on; the error names the scenario key.
    pub fn validate(&self) -> Result<(), MissionError> {
        let bad = |field: &'static str, problem: String| {
            Err(MissionError::InvalidConfig { field, problem })
        };
        if self.uavs.len() < 2 {
            return bad(
                "uav",
                format!("a relay needs at least 2 UAVs, got {}", self.uavs.len()),
            );
        }
        if self.handover.points_ned.len() + 1 != self.uavs.len() {
            return bad(
                "handover.points",
                format!(
                    "{} UAVs need {} handover points, got {}",
                    self.uavs.len(),
                    self.uavs.len() - 1,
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
