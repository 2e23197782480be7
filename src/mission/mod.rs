//! The relay mission's logic, as plain synchronous objects stepped on a lockstep tick.
//!
//! The actors in `skyrelay-actors` wrap these objects one to one;
//! [`plain`] steps the same objects in a plain loop, in the same order (the benchmark's
//! baseline and the bit-exactness reference). MODULES.md, section "mission", gives the tick.
//!
//! ```text
//!            radio (RadioLink: latency, jitter, loss)
//!   UavUnit ───telemetry/events──▶ Coordinator ──commands──▶ UavUnit
//!      │  ▲                         │   └─InheritMass──▶ EstimatorUnit
//!      │  └── estimate ◀── EstimatorUnit ◀── sample ──┘ (on board, no radio)
//!      └── true state ──▶ Coordinator's Referee (payload, safety, figures, outcome)
//! ```

pub mod clock;
pub mod coordinator;
pub mod estimator_unit;
pub mod link;
pub mod plain;
pub mod planner;
pub mod protocol;
pub mod referee;
pub mod safety;
pub mod setup;
pub mod summary;
pub mod time_scaling;
pub mod traffic;
pub mod uav;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

pub use clock::TickClock;
pub use coordinator::{Coordinator, CoordinatorOutput};
pub use estimator_unit::{EstimatorSample, EstimatorUnit};
pub use link::{LinkEvent, LinkProfile, LinkStats, RadioLink};
pub use plain::{TickView, run_plain, run_plain_timed, run_setup, run_setup_timed};
pub use planner::{
    LegId, LegPlan, LegTrajectory, MissionPlan, MissionPlanner, PlanningReport, ReplanReply,
    ReplanRequest,
};
pub use protocol::{
    Command, CoordinatorEvent, Endpoint, HoldCause, Phase, RadioBody, RadioMessage, Telemetry,
    UavEvent,
};
pub use referee::{PayloadPhase, PayloadSnapshot, Referee};
pub use safety::{ContactSummary, ContactWith, SafetyMonitor, TickPath};
pub use setup::{
    HandoverMode, HandoverProtocol, HandoverSetup, MissionSetup, SyncRule, UavSetup, mode_name,
    protocol_name,
};
pub use summary::{MissionSummary, Outcome, OutcomeKind, WallTimes};
pub use traffic::{TrafficRules, TrafficSignal};
pub use uav::{PayloadContact, RecordSample, UavTickInput, UavTickReport, UavUnit};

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

/// Every object of one mission, ready to step (the actors take them apart).
#[derive(Debug, Clone)]
pub struct MissionParts {
    /// The tick grid.
    pub clock: TickClock,
    /// One per UAV, in relay order.
    pub uavs: Vec<UavUnit>,
    /// One per UAV, in relay order.
    pub estimators: Vec<EstimatorUnit>,
    /// The ground station (and the referee).
    pub coordinator: Coordinator,
    /// The radio.
    pub link: RadioLink,
    /// Serves replan requests during the run.
    pub planner: MissionPlanner,
    /// Payload contacts for tick 0.
    pub initial_contacts: Vec<PayloadContact>,
}

impl MissionParts {
    /// Assembles the mission of `setup` flying `plan`.
    pub fn new(setup: &MissionSetup, plan: MissionPlan) -> Result<MissionParts, MissionError> {
        setup.validate()?;
        let clock = TickClock::new(
            setup.lockstep_s,
            setup.physics_rate_hz,
            setup.control_rate_hz,
            setup.uavs[0].estimator.sample_time_s,
            setup.record_rate_hz,
            setup.time_limit_s,
        )?;
        let coordinator = Coordinator::new(setup, &plan, clock);
        let uavs = plan
            .legs
            .into_iter()
            .enumerate()
            .map(|(i, legs)| UavUnit::new(setup, i, legs, clock))
            .collect::<Result<Vec<_>, _>>()?;
        let estimators = setup
            .uavs
            .iter()
            .enumerate()
            .map(|(i, u)| EstimatorUnit::new(i, &u.estimator, &u.vehicle))
            .collect::<Result<Vec<_>, _>>()?;
        let mut rng = ChaCha8Rng::seed_from_u64(setup.seed);
        rng.set_stream(RADIO_STREAM);
        let link = RadioLink::new(clock.tick_s, setup.links.clone(), rng);
        let initial_contacts = coordinator.initial_contacts();
        Ok(MissionParts {
            clock,
            uavs,
            estimators,
            coordinator,
            link,
            planner: MissionPlanner::new(setup)?,
            initial_contacts,
        })
    }
}

/// Radio messages of one tick, split by receiver (delivery order kept within each).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Inboxes {
    /// For each UAV.
    pub uav: Vec<Vec<RadioMessage>>,
    /// For each UAV's estimator.
    pub estimator: Vec<Vec<RadioMessage>>,
    /// For the coordinator.
    pub coordinator: Vec<RadioMessage>,
}

/// Splits delivered messages by receiver, keeping their order.
pub fn split_inbox(delivered: Vec<RadioMessage>, n_uavs: usize) -> Inboxes {
    let mut inbox = Inboxes {
        uav: vec![Vec::new(); n_uavs],
        estimator: vec![Vec::new(); n_uavs],
        coordinator: Vec::new(),
    };
    for m in delivered {
        match m.to {
            Endpoint::Coordinator => inbox.coordinator.push(m),
            Endpoint::Uav(i) if i < n_uavs => inbox.uav[i].push(m),
            Endpoint::Estimator(i) if i < n_uavs => inbox.estimator[i].push(m),
            _ => {}
        }
    }
    inbox
}
