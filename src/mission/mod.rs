//! The relay mission's logic, as plain synchronous objects stepped on a lockstep tick.
//!
//! The agents (each UAV, its estimator, the coordinator, the planner) are the objects the
//! actors in `skyrelay-actors` wrap one to one. The environment (the radio and the referee)
//! and the order of a tick live in one place, the sans-IO schedule [`lockstep::Lockstep`];
//! [`plain`] dispatches it by function calls (the benchmark's baseline and the bit-exactness
//! reference), the actor driver by messages.
//!
//! ```text
//!                       environment: radio (RadioLink: latency, jitter, loss)
//!   FlightSoftware ──telemetry/events──▶ Coordinator ──commands──▶ FlightSoftware
//!      │  ▲  │ commands, sensors               │   └─InheritMass──▶ EstimatorUnit
//!      │  │  └─▶ Vehicle (environment: PhysicalWorld, flown at the physics rate)
//!      │  └── estimate ◀── EstimatorUnit ◀── sample ──┘ (on board, no radio)
//!      └── true state ──▶ environment: Referee (payload, safety, figures, outcome)
//! ```

pub mod clock;
pub mod coordinator;
pub mod estimator_unit;
pub mod link;
mod link_profile;
pub mod lockstep;
pub mod outcome;
pub mod plain;
pub mod planner;
pub mod protocol;
pub mod referee;
pub mod roles;
pub mod safety;
pub mod setup;
pub mod summary;
pub mod time_scaling;
pub mod traffic;
pub mod uav;
pub mod vehicle;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

pub use clock::TickClock;
pub use coordinator::{
    Coordinator, CoordinatorOutput, CoordinatorView, GIVER_MOVING_M_S, HandoverState, HeardUav,
    OutstandingSend, giver_clear_m,
};
pub use estimator_unit::{EstimatorSample, EstimatorUnit, HeldInheritance, OnboardEstimate};
pub use link::{Delivery, LinkEvent, LinkProfile, LinkStats, RadioFaultStats, RadioLink};
pub use lockstep::{
    AgentAnswers, AgentWork, Crash, Environment, EstimatorWork, LinkHealth, Lockstep,
    ScheduleError, TickEnd, V2vNet, V2vStats,
};
pub use plain::{TickRecord, TickView, run_plain, run_plain_clocked, run_plain_timed};
pub use planner::{
    Leg, LegConflict, LegId, LegPlan, LegTrajectory, MissionPlan, MissionPlanner, NoPlanner,
    PlanningReport, ReplanReply, ReplanRequest,
};
pub use protocol::{
    Command, CoordinatorEvent, Endpoint, HeardVia, HoldCause, Phase, Progress, RadioBody,
    RadioMessage, ReleaseStamp, Stamp, Telemetry, UavEvent,
};
pub use referee::{PayloadPhase, PayloadSnapshot, Referee};
pub use roles::{Roles, Task, Transit};
pub use safety::{ContactSummary, ContactWith, SafetyMonitor, TickPath};
pub use setup::{
    HandoverMode, HandoverProtocol, HandoverSetup, MissionSetup, PayloadAttach, SyncRule, UavSetup,
    V2v, mode_name, protocol_name, resting_load_below,
};
pub use summary::{MissionSummary, Outcome, OutcomeKind, WallTimes};
pub use traffic::{TrafficRules, TrafficSignal};
pub use uav::{FlightSoftware, PayloadContact, RecordSample, UavTickInput, UavTickReport};
pub use vehicle::{
    AbortResponse, CableHook, Coupling, CustodyEvent, Flown, HookedLoad, JerkMeter, LeftTo,
    LoadBody, PhysicalWorld, RigidGrip, SHORT_PERSIST_S, STOP_S, SlingSample, SlingTrace,
    TeamAbort, TeamFigures, TeamLoadSample, TeamPlan, Vehicle, Wake,
};

/// Why a mission could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MissionError {
    /// A setting is out of range; `field` is the scenario key.
    #[error("{field}: {problem}")]
    InvalidConfig {
        /// Scenario key, e.g. `sim.control_rate_hz`.
        field: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// A leg could not be planned.
    #[error("planning leg {leg} of {uav}: {message}")]
    Planning {
        /// UAV name.
        uav: String,
        /// Leg index (0 home → pickup, 1 pickup → drop, 2 drop → home).
        leg: usize,
        /// The planner's error.
        message: String,
    },
    /// A leg's trajectory could not be built.
    #[error("trajectory of leg {leg} of {uav}: {message}")]
    Trajectory {
        /// UAV name.
        uav: String,
        /// Leg index.
        leg: usize,
        /// The trajectory error.
        message: String,
    },
}

/// Stream of the radio's random numbers (planning uses 1000 + 3·uav + leg).
const RADIO_STREAM: u64 = 1;

/// Every object of one mission, ready to step: the agents, and the schedule that owns the
/// environment (the actors take the agents apart).
#[derive(Debug, Clone)]
pub struct MissionParts {
    /// Each UAV's flight software, in relay order (their vehicles are the environment's:
    /// [`Lockstep::world`]).
    pub uavs: Vec<FlightSoftware>,
    /// One per UAV, in relay order.
    pub estimators: Vec<EstimatorUnit>,
    /// The ground station.
    pub coordinator: Coordinator,
    /// Serves replan requests during the run.
    pub planner: MissionPlanner,
    /// The clock, the environment (radio, referee) and the order of a tick.
    pub schedule: Lockstep,
    /// The agents as built, before the first tick: what a crashed agent restarts from.
    pub fresh: FreshAgents,
}

/// The software agents as built, before the first tick: a crashed agent restarts from them
/// (with nothing of its crashed self), recovering what it needs from outside.
#[derive(Debug, Clone)]
pub struct FreshAgents {
    /// One per UAV.
    pub estimators: Vec<EstimatorUnit>,
    /// The coordinator.
    pub coordinator: Coordinator,
    /// The planner.
    pub planner: MissionPlanner,
}

impl FreshAgents {
    /// The planner restarted: the same planner on the same world. It keeps nothing from one
    /// replan to the next (each request carries its start, the places to avoid and its
    /// attempt number, which seeds its draws), so a restart loses only the request it was
    /// given while it was down, and the UAV asks again.
    pub fn planner(&self) -> MissionPlanner {
        self.planner.clone()
    }

    /// UAV `i`'s estimator restarted, resuming from `last`, the last estimate its UAV got.
    pub fn estimator(&self, i: usize, last: OnboardEstimate) -> EstimatorUnit {
        EstimatorUnit::restarted(&self.estimators[i], last)
    }

    /// The coordinator restarted: it knows the mission plan and nothing of what happened,
    /// and learns it again from the UAVs' telemetry (each message carries the UAV's
    /// progress); its commands are idempotent, so deciding them again is harmless.
    pub fn coordinator(&self) -> Coordinator {
        self.coordinator.clone()
    }
}

/// The UAVs whose rotors cannot hold the payload up, as sentences.
fn cannot_lift(setup: &MissionSetup) -> Vec<String> {
    if let Some(team) = setup.roles.teams().first() {
        // Each member at hover: its weight and its cable's `m_L g / (N cos β)` at β out.
        let weight_n = setup.payload_mass_kg * setup.uavs[team.members[0]].vehicle.gravity_m_s2;
        let tension_n = team.hover_tension_n(weight_n);
        let (sin, cos) = team.cone_rad.sin_cos();
        return team
            .members
            .iter()
            .filter_map(|&m| {
                let (u, v) = (&setup.uavs[m], &setup.uavs[m].vehicle);
                let up_n = v.mass_kg * v.gravity_m_s2 + tension_n * cos;
                let need_n = up_n.hypot(tension_n * sin);
                (need_n > v.max_thrust_n).then(|| {
                    format!(
                        "the team cannot lift the {:.3} kg payload: {}'s share takes {need_n:.2} N, its rotors give at most {:.2} N",
                        setup.payload_mass_kg, u.name, v.max_thrust_n
                    )
                })
            })
            .collect();
    }
    setup
        .uavs
        .iter()
        .filter_map(|u| {
            let v = &u.vehicle;
            let need_n = (v.mass_kg + setup.payload_mass_kg) * v.gravity_m_s2;
            (need_n > v.max_thrust_n).then(|| {
                format!(
                    "the {:.3} kg payload is heavier than {} can lift: carrying it takes \
                     {need_n:.2} N, its rotors give at most {:.2} N",
                    setup.payload_mass_kg, u.name, v.max_thrust_n
                )
            })
        })
        .collect()
}

impl MissionParts {
    /// Assembles the mission of `setup` flying `plan`.
    pub fn new(setup: &MissionSetup, plan: MissionPlan) -> Result<MissionParts, MissionError> {
        setup.validate()?;
        let clock = setup.tick_clock()?;
        let coordinator = Coordinator::new(setup, &plan, clock);
        let referee = Referee::new(setup, &plan, &clock);
        let team_plan = TeamPlan::for_mission(setup, &plan.legs)?;
        let vehicles = plan
            .legs
            .into_iter()
            .enumerate()
            .map(|(i, legs)| Vehicle::new(setup, i, legs, clock))
            .collect::<Result<Vec<_>, _>>()?;
        let uavs = (0..vehicles.len())
            .map(|i| FlightSoftware::new(setup, i, clock))
            .collect();
        let estimators = setup
            .uavs
            .iter()
            .enumerate()
            .map(|(i, u)| EstimatorUnit::new(i, &u.estimator, &u.vehicle))
            .collect::<Result<Vec<_>, _>>()?;
        let mut rng = ChaCha8Rng::seed_from_u64(setup.seed);
        rng.set_stream(RADIO_STREAM);
        let radio = RadioLink::new(
            clock.tick_s,
            u64::from(clock.physics_steps_per_tick),
            setup.links.clone(),
            rng,
        )
        .with_faults(&setup.faults, setup.seed);
        // Receivers' bound on each UAV's speed, needed only past a stale signal's promise.
        let top_speeds: Vec<f64> = match setup.v2v_check_window_s() {
            Some(_) => vehicles
                .iter()
                .map(|v| traffic::top_speed_m_s(v.legs()))
                .collect(),
            None => vec![0.0; vehicles.len()],
        };
        let v2v = V2vNet::new(
            setup,
            clock.tick_s,
            u64::from(clock.physics_steps_per_tick),
            &top_speeds,
        );
        let mut world = PhysicalWorld::new(
            vehicles,
            LoadBody::new(setup),
            clock.physics_steps_per_tick,
            clock.physics_dt_s,
        );
        if let Some(team) = team_plan {
            world.plan_team(team);
        }
        let schedule = Lockstep::new(
            clock,
            Environment {
                world,
                radio,
                v2v,
                referee,
                faults: setup.faults.clone(),
                uav_names: setup.uavs.iter().map(|u| u.name.clone()).collect(),
                impossibilities: cannot_lift(setup),
            },
            estimators.iter().map(|e| e.payload_mass_kg()).collect(),
            setup.name.clone(),
            setup.seed,
            protocol_name(setup.handover.protocol),
        );
        let planner = MissionPlanner::new(setup)?;
        Ok(MissionParts {
            fresh: FreshAgents {
                estimators: estimators.clone(),
                coordinator: coordinator.clone(),
                planner: planner.clone(),
            },
            uavs,
            estimators,
            coordinator,
            planner,
            schedule,
        })
    }
}

impl MissionParts {
    /// Replaces UAV `uav`'s estimator by `estimator` before the first tick (a user's own
    /// through [`crate::estimate::Estimator::custom`]); a crashed one restarts from it too.
    /// The schedule's first estimate becomes the new estimator's.
    pub fn replace_estimator(
        &mut self,
        uav: usize,
        estimator: crate::estimate::Estimator,
    ) -> Result<(), ScheduleError> {
        let n = self.estimators.len();
        if uav >= n {
            return Err(ScheduleError::NoSuchUav {
                what: "replace an estimator",
                uav,
                n,
            });
        }
        if self.schedule.ticks_run() > 0 {
            return Err(ScheduleError::InThePast {
                what: "replacing an estimator",
                at_s: 0.0,
                now_s: self.schedule.now_s(),
            });
        }
        let unit = EstimatorUnit::with_estimator(uav, estimator);
        self.schedule
            .set_initial_estimate(uav, unit.payload_mass_kg());
        self.fresh.estimators[uav] = unit.clone();
        self.estimators[uav] = unit;
        Ok(())
    }
}

/// Radio messages of one tick, split by receiver (delivery order kept within each).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Inboxes {
    /// For each UAV, with the physics step each arrives at (a UAV applies it there).
    pub uav: Vec<Vec<Delivery>>,
    /// For each UAV's estimator.
    pub estimator: Vec<Vec<RadioMessage>>,
    /// For the coordinator.
    pub coordinator: Vec<RadioMessage>,
}

/// Splits delivered messages by receiver, keeping their order. The coordinator and the
/// estimators step at the tick's end and take the messages alone.
pub fn split_inbox(delivered: Vec<Delivery>, n_uavs: usize) -> Inboxes {
    let mut inbox = Inboxes {
        uav: vec![Vec::new(); n_uavs],
        estimator: vec![Vec::new(); n_uavs],
        coordinator: Vec::new(),
    };
    for d in delivered {
        match d.message.to {
            Endpoint::Coordinator => inbox.coordinator.push(d.message),
            Endpoint::Uav(i) if i < n_uavs => inbox.uav[i].push(d),
            Endpoint::Estimator(i) if i < n_uavs => inbox.estimator[i].push(d.message),
            _ => {}
        }
    }
    inbox
}
