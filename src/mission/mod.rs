//! The relay mission's logic, as plain synchronous objects stepped on a lockstep tick.
//!
//! OWNER: mission helper. The actors in `skyrelay-actors` wrap these objects one to one;
//! [`plain`] steps the same objects in a plain loop, in the same order (the benchmark's
//! baseline and the bit-exactness reference). See CONTRACT.md, section "mission", for the
//! tick protocol.

pub mod clock;
pub mod link;
pub mod protocol;
pub mod summary;

pub use clock::TickClock;
pub use link::{LinkProfile, LinkStats, RadioLink};
pub use protocol::{Command, Endpoint, Phase, RadioBody, RadioMessage, Telemetry, UavEvent};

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
}
