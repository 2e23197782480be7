//! The story of a run, in one wording: the text and level of every UAV event, coordinator
//! decision and radio event. The tracing log (`RUST_LOG`, `skyrelay run`'s stderr) and the
//! recording's event log both render events through these functions, so the two tell the
//! same story at the same levels.

use skyrelay::DVec3;
use skyrelay::fault::FaultEvent;
use skyrelay::mission::{
    Command, CoordinatorEvent, Endpoint, HeardVia, HoldCause, LinkEvent, RadioBody, RadioMessage,
    UavEvent,
};

/// Severity of an event, in the tracing log and the recording alike (the recorder maps it onto
/// Rerun's text-log levels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum EventLevel {
    /// Very detailed.
    Trace,
    /// Every message.
    Debug,
    /// The story of the mission.
    Info,
    /// Something unexpected (a delayed or dropped message).
    Warn,
    /// A fault or a failed step.
    Error,
    /// The mission cannot continue.
    Critical,
}

/// `ENU (e, n, u) m` of a NED point, for texts: positions in the story are in the viewer's
/// ENU.
pub(crate) fn fmt_enu(p_ned: DVec3) -> String {
    let p = skyrelay::frames::ned_to_enu(p_ned);
    format!("ENU ({:.2}, {:.2}, {:.2}) m", p.x, p.y, p.z)
}

/// Time, level and text of a UAV event (`names`: the UAVs' names in relay order).
pub fn describe_uav_event(names: &[String], event: &UavEvent) -> (f64, EventLevel, String) {
    match *event {
        UavEvent::PhaseChanged { phase, time_s } => {
            (time_s, EventLevel::Info, format!("phase {phase}"))
        }
        UavEvent::LegStarted {
            leg,
            time_s,
            duration_s,
        } => (
            time_s,
            EventLevel::Info,
            format!("leg {leg} started (planned {duration_s:.2} s)"),
        ),
        UavEvent::Attached {
            time_s,
            position_ned,
        } => (
            time_s,
            EventLevel::Info,
            format!("attached the payload at {}", fmt_enu(position_ned)),
        ),
        UavEvent::Released {
            time_s,
            position_ned,
            payload_estimate_kg,
        } => (
            time_s,
            EventLevel::Info,
            format!(
                "released the payload at {}, estimate {payload_estimate_kg:.3} kg",
                fmt_enu(position_ned)
            ),
        ),
        UavEvent::HandoverAborted {
            time_s,
            position_ned,
            attempt,
            shared_s,
        } => (
            time_s,
            EventLevel::Warn,
            format!(
                "let go of the payload at {} after holding it together for {shared_s:.2} s without the giver releasing: handover aborted (attempt {attempt}), the giver keeps it",
                fmt_enu(position_ned)
            ),
        ),
        UavEvent::TeamGaveUp {
            time_s,
            load_error_m,
            margin_m,
        } => (
            time_s,
            EventLevel::Warn,
            format!(
                "short of its share of the team's load (at its thrust limit, the load {load_error_m:.2} m off its path, beyond the plan's {margin_m:.2} m margin): the team gives its carry up, stops on its path and lands the load or holds it"
            ),
        ),
        UavEvent::SoftwareRestarted { time_s, down_s } => (
            time_s,
            EventLevel::Warn,
            format!(
                "mission software back after {down_s:.2} s down (a crash): it resumes from its flight log"
            ),
        ),
        UavEvent::HoldStarted { time_s, cause } => (
            time_s,
            EventLevel::Warn,
            match cause {
                HoldCause::Mover => "holding for a moving obstacle".to_owned(),
                HoldCause::Uav(j) => format!("holding: gives way to {}", name_of(names, j)),
            },
        ),
        UavEvent::HoldEnded { time_s } => (time_s, EventLevel::Info, "hold ended".to_owned()),
        UavEvent::Replanned {
            time_s,
            leg,
            length_m,
            duration_s,
        } => (
            time_s,
            EventLevel::Info,
            format!(
                "new path for leg {leg} around the movers and UAVs in its way: {length_m:.1} m in {duration_s:.1} s"
            ),
        ),
        UavEvent::ReplanFailed {
            time_s,
            leg,
            planner: None,
        } => (
            time_s,
            EventLevel::Warn,
            format!("no path around the movers and UAVs in its way for leg {leg}: holds on"),
        ),
        UavEvent::ReplanFailed {
            time_s,
            leg,
            planner: Some(why),
        } => (
            time_s,
            EventLevel::Warn,
            format!("no answer to its replan of leg {leg} ({why}): holds on"),
        ),
    }
}

/// Event source of the coordinator (`events/coordinator`).
pub const COORDINATOR_SOURCE: &str = "coordinator";

/// Event source of UAV `name`'s radio link (`events/<uav>-link`).
pub fn link_source(uav_name: &str) -> String {
    format!("{uav_name}-link")
}

pub(crate) fn name_of(names: &[String], i: usize) -> &str {
    names.get(i).map_or("?", String::as_str)
}

/// `uav1`, `uav1's estimator`, `coordinator`.
pub fn endpoint_name(names: &[String], endpoint: Endpoint) -> String {
    match endpoint {
        Endpoint::Coordinator => COORDINATOR_SOURCE.to_owned(),
        Endpoint::Uav(i) => name_of(names, i).to_owned(),
        Endpoint::Estimator(i) => format!("{}'s estimator", name_of(names, i)),
    }
}

/// A message body as people read it: `Release`, `Depart (start at t = 12.30 s)`,
/// `InheritMass (handover 1, 0.1000 kg)`, `telemetry`, `attached event`.
pub fn body_text(body: &RadioBody) -> String {
    match body {
        RadioBody::Command(Command::Depart { start_time_s }) => {
            format!("Depart (start at t = {start_time_s:.2} s)")
        }
        RadioBody::Command(c) => format!("{c:?}"),
        RadioBody::InheritMass {
            handover,
            payload_mass_kg,
        } => format!(
            "InheritMass (handover {}, {payload_mass_kg:.4} kg)",
            handover + 1
        ),
        RadioBody::Telemetry(_) => "telemetry".to_owned(),
        RadioBody::Event(e) => format!("{} event", uav_event_name(e)),
    }
}

fn uav_event_name(e: &UavEvent) -> &'static str {
    match e {
        UavEvent::PhaseChanged { .. } => "phase-changed",
        UavEvent::LegStarted { .. } => "leg-started",
        UavEvent::Attached { .. } => "attached",
        UavEvent::Released { .. } => "released",
        UavEvent::HandoverAborted { .. } => "handover-aborted",
        UavEvent::SoftwareRestarted { .. } => "software-restarted",
        UavEvent::TeamGaveUp { .. } => "team-gave-up",
        UavEvent::HoldStarted { .. } => "hold-started",
        UavEvent::HoldEnded { .. } => "hold-ended",
        UavEvent::Replanned { .. } => "replanned",
        UavEvent::ReplanFailed { .. } => "replan-failed",
    }
}

pub(crate) fn message_text(names: &[String], m: &RadioMessage) -> String {
    format!(
        "{} {} -> {}",
        body_text(&m.body),
        endpoint_name(names, m.from),
        endpoint_name(names, m.to)
    )
}

/// Level and text of a coordinator event: decisions and what it heard `Info`, resends and
/// confirmations `Debug` (a planned `Depart` is resent until the receiver leaves, so a resend
/// alone is no warning sign).
pub fn describe_coordinator_event(
    names: &[String],
    event: &CoordinatorEvent,
) -> (EventLevel, String) {
    match event {
        CoordinatorEvent::Issued { to, body } => (
            EventLevel::Info,
            format!("sends {} to {}", body_text(body), endpoint_name(names, *to)),
        ),
        CoordinatorEvent::Resent { to, body, sends } => (
            EventLevel::Debug,
            format!(
                "resends {} to {} (send {sends}: no effect seen yet)",
                body_text(body),
                endpoint_name(names, *to)
            ),
        ),
        CoordinatorEvent::Heard { uav, event, via } => {
            let who = name_of(names, *uav);
            // A lost event learnt from telemetry says so: the radio cost that much time.
            let how = match via {
                HeardVia::Event => "",
                HeardVia::Telemetry => " (learnt from telemetry: the event was lost or is late)",
            };
            let text = match *event {
                UavEvent::Attached { time_s, .. } => {
                    format!("heard {who} attached (on board at t = {time_s:.2} s){how}")
                }
                UavEvent::Released {
                    time_s,
                    payload_estimate_kg,
                    ..
                } => format!(
                    "heard {who} released (on board at t = {time_s:.2} s, estimate {payload_estimate_kg:.4} kg){how}"
                ),
                other => format!("heard {who}: {}{how}", uav_event_name(&other)),
            };
            (EventLevel::Info, text)
        }
        CoordinatorEvent::Confirmed { to, body, sends } => (
            EventLevel::Debug,
            format!(
                "{} to {} took effect (sent {sends}x)",
                body_text(body),
                endpoint_name(names, *to)
            ),
        ),
    }
}

/// Level of a link event (see [`describe_link_event`]); cheap, to skip formatting.
pub fn link_event_level(event: &LinkEvent) -> EventLevel {
    match event {
        LinkEvent::Lost { message, .. } | LinkEvent::BlackedOut { message, .. } => {
            match message.body {
                RadioBody::Telemetry(_) => EventLevel::Debug,
                _ => EventLevel::Warn,
            }
        }
        LinkEvent::Delayed { .. } | LinkEvent::Duplicated { .. } => EventLevel::Debug,
        LinkEvent::OutageStarted { .. } => EventLevel::Warn,
        LinkEvent::OutageEnded { .. } => EventLevel::Info,
    }
}

/// Source, level and text of a link event. A dropped command, event or mass inheritance is
/// `Warn`; dropped telemetry (sent every tick, the next one follows) and delays are `Debug`;
/// an outage starting is `Warn`, ending `Info`.
pub fn describe_link_event(names: &[String], event: &LinkEvent) -> (String, EventLevel, String) {
    let level = link_event_level(event);
    match event {
        LinkEvent::Lost {
            link,
            message,
            fault,
        } => (
            link_source(name_of(names, *link)),
            level,
            format!("lost{}: {}", by_fault(*fault), message_text(names, message)),
        ),
        LinkEvent::BlackedOut {
            link,
            message,
            fault,
        } => (
            link_source(name_of(names, *link)),
            level,
            match fault {
                Some(_) => format!(
                    "dropped{}: {}",
                    by_fault(*fault),
                    message_text(names, message)
                ),
                None => format!("dropped in an outage: {}", message_text(names, message)),
            },
        ),
        LinkEvent::Duplicated {
            link,
            message,
            fault,
        } => (
            link_source(name_of(names, *link)),
            level,
            format!(
                "duplicated{}: {} arrives twice",
                by_fault(Some(*fault)),
                message_text(names, message)
            ),
        ),
        LinkEvent::Delayed {
            link,
            message,
            delay_s,
            nominal_s,
        } => (
            link_source(name_of(names, *link)),
            level,
            format!(
                "delayed: {} takes {delay_s:.3} s (nominal {nominal_s:.3} s)",
                message_text(names, message)
            ),
        ),
        LinkEvent::OutageStarted {
            link,
            start_s,
            end_s,
        } => (
            link_source(name_of(names, *link)),
            level,
            format!("outage: the link drops every message from t = {start_s:.2} s to {end_s:.2} s"),
        ),
        LinkEvent::OutageEnded { link, end_s } => (
            link_source(name_of(names, *link)),
            level,
            format!("outage over: the link carries messages again from t = {end_s:.2} s"),
        ),
    }
}

/// Source, level and text of a fault starting (`Warn`) or ending (`Info`).
pub fn describe_fault_event(event: &FaultEvent) -> (String, EventLevel, String) {
    match event {
        FaultEvent::Started { fault, what, .. } => (
            format!("/faults/{fault}"),
            EventLevel::Warn,
            format!("fault starts: faults[{fault}]: {what}"),
        ),
        FaultEvent::Ended { fault, time_s } => (
            format!("/faults/{fault}"),
            EventLevel::Info,
            format!("fault over: faults[{fault}] stops acting at t = {time_s:.2} s"),
        ),
    }
}

/// " by faults[i]" for a drop or copy a fault made, else nothing.
fn by_fault(fault: Option<usize>) -> String {
    fault.map_or(String::new(), |i| format!(" by faults[{i}]"))
}

/// Whether a link event goes to the recording: every drop and fault, and the delays of
/// everything but telemetry (telemetry leaves every tick; its delays are the latency plot).
pub fn link_event_is_recorded(event: &LinkEvent) -> bool {
    !matches!(
        event,
        LinkEvent::Delayed {
            message: RadioMessage {
                body: RadioBody::Telemetry(_),
                ..
            },
            ..
        }
    )
}
