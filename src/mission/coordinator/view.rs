//! What the coordinator knows of the mission, as a copy for tests to read
//! ([`Coordinator::view`]): its picture, built only from the radio traffic it received.

use serde::Serialize;

use super::Coordinator;
use crate::mission::protocol::{Endpoint, Progress, RadioBody, Telemetry};

/// What the coordinator knows of the mission, for a test to read ([`Coordinator::view`]):
/// its picture, built only from the radio traffic it received.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoordinatorView {
    /// By UAV, relay order.
    pub uavs: Vec<HeardUav>,
    /// By handover (its giver and receiver: [`crate::mission::Roles::handover`]).
    pub handovers: Vec<HandoverState>,
    /// Commands and inheritances resent until their effect is seen, in order.
    pub outstanding: Vec<OutstandingSend>,
}

/// What the coordinator heard of one UAV.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeardUav {
    /// The last telemetry received (`None`: none yet).
    pub telemetry: Option<Telemetry>,
    /// The tick at whose end that telemetry was sent (the newest heard so far).
    pub telemetry_sent_tick: Option<u64>,
    /// Its progress, merged from its events and every telemetry's copy.
    pub progress: Progress,
}

/// The coordinator's state of one handover.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HandoverState {
    /// Start time of the last `Depart` sent to the receiver [s].
    pub depart_start_s: Option<f64>,
    /// The handover's trigger fired (distance-trigger: `Release`/`Grip` sent; two-phase:
    /// the step that hands the payload over was decided).
    pub triggered: bool,
    /// The giver's estimate was sent to the receiver's estimator.
    pub inherit_sent: bool,
}

/// A message the coordinator keeps resending.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutstandingSend {
    /// Receiver.
    pub to: Endpoint,
    /// What.
    pub body: RadioBody,
    /// Times sent so far.
    pub sends: u32,
}

impl Coordinator {
    /// What the coordinator knows now (for tests; its decisions never read this copy).
    pub fn view(&self) -> CoordinatorView {
        CoordinatorView {
            uavs: self
                .views
                .iter()
                .map(|v| HeardUav {
                    telemetry: v.telemetry,
                    telemetry_sent_tick: v.telemetry.as_ref().map(|_| v.telemetry_tick),
                    progress: v.progress,
                })
                .collect(),
            handovers: self
                .handovers
                .iter()
                .map(|h| HandoverState {
                    depart_start_s: h.depart_start_s,
                    triggered: h.triggered,
                    inherit_sent: h.inherit_sent,
                })
                .collect(),
            outstanding: self
                .outstanding
                .iter()
                .map(|o| OutstandingSend {
                    to: o.to,
                    body: o.body.clone(),
                    sends: o.sends,
                })
                .collect(),
        }
    }
}
