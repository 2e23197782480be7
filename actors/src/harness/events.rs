//! The harness's event log: everything a tick reports, typed, with simulated timestamps.

use serde::Serialize;
use skyrelay::fault::FaultEvent;
use skyrelay::mission::{
    CoordinatorEvent, LinkEvent, Outcome, TickRecord, UavEvent, UavTickReport,
};

/// One entry of the event log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimEvent {
    /// Tick in which it happened.
    pub k: u64,
    /// End of that tick [s]: when the schedule learnt of it. A UAV event carries its own
    /// on-board time too ([`SimEvent::on_board_time_s`]).
    pub time_s: f64,
    /// What happened.
    pub what: What,
}

/// What happened, by who reported it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "source")]
pub enum What {
    /// A UAV's on-board event (phase change, leg start, attach, release, hold, replan).
    Uav {
        /// UAV index, relay order.
        uav: usize,
        /// The event.
        event: UavEvent,
    },
    /// A coordinator decision or what it heard.
    Coordinator(CoordinatorEvent),
    /// What the radio did to a message that did not simply arrive on time, or an outage.
    Link(LinkEvent),
    /// A fault started or ended.
    Fault(FaultEvent),
    /// The mission ended.
    Finished(Outcome),
}

impl SimEvent {
    /// The on-board time of a UAV event [s] (inside the tick), else the tick's end.
    pub fn on_board_time_s(&self) -> f64 {
        match &self.what {
            What::Uav { event, .. } => uav_event_time_s(event),
            _ => self.time_s,
        }
    }

    /// UAV `uav`'s event, if this is one of its.
    pub fn uav_event(&self, uav: usize) -> Option<&UavEvent> {
        match &self.what {
            What::Uav { uav: u, event } if *u == uav => Some(event),
            _ => None,
        }
    }

    /// The coordinator's event, if this is one.
    pub fn coordinator_event(&self) -> Option<&CoordinatorEvent> {
        match &self.what {
            What::Coordinator(e) => Some(e),
            _ => None,
        }
    }
}

/// When a UAV event happened on board [s].
pub fn uav_event_time_s(event: &UavEvent) -> f64 {
    match *event {
        UavEvent::PhaseChanged { time_s, .. }
        | UavEvent::LegStarted { time_s, .. }
        | UavEvent::Attached { time_s, .. }
        | UavEvent::Released { time_s, .. }
        | UavEvent::HandoverAborted { time_s, .. }
        | UavEvent::SoftwareRestarted { time_s, .. }
        | UavEvent::TeamGaveUp { time_s, .. }
        | UavEvent::HoldStarted { time_s, .. }
        | UavEvent::HoldEnded { time_s }
        | UavEvent::Replanned { time_s, .. }
        | UavEvent::ReplanFailed { time_s, .. } => time_s,
    }
}

/// Appends the events of `tick` (ended at `time_s`) to `log`, in a fixed order: UAV events
/// by UAV, the coordinator's, the radio's, the faults', the outcome.
pub(super) fn append(log: &mut Vec<SimEvent>, tick: &TickRecord, time_s: f64) {
    let k = tick.end.k;
    let at = |what| SimEvent { k, time_s, what };
    log.extend(
        UavTickReport::events_by_uav(&tick.reports)
            .into_iter()
            .map(|(uav, event)| at(What::Uav { uav, event })),
    );
    log.extend(
        tick.coordinator
            .events
            .iter()
            .cloned()
            .map(|e| at(What::Coordinator(e))),
    );
    log.extend(
        tick.end
            .link_events
            .iter()
            .cloned()
            .map(|e| at(What::Link(e))),
    );
    log.extend(
        tick.end
            .fault_events
            .iter()
            .cloned()
            .map(|e| at(What::Fault(e))),
    );
    if let Some(o) = &tick.end.finished {
        log.push(at(What::Finished(o.clone())));
    }
}
