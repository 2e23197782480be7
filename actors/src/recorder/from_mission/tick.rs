//! What a tick of the mission becomes: the frames (one per recorded instant) and the text-log
//! records of the UAVs', the coordinator's and the environment's events (radio, faults, the
//! outcome). The wording lives in [`crate::story`], shared with the tracing log.

use std::borrow::Cow;

use skyrelay::mission::{
    CoordinatorEvent, LinkEvent, MissionSetup, Outcome, OutcomeKind, PayloadPhase, PayloadSnapshot,
    RecordSample, UavEvent,
};
use skyrelay::world::MovingObstacle;

use crate::recorder::records::{
    CableSample, EventKind, EventLevel, EventRecord, FrameRecord, LinkSample, PayloadSample,
    TeamLoadFrame, UavSample,
};
use crate::story::{
    COORDINATOR_SOURCE, describe_coordinator_event, describe_fault_event, describe_link_event,
    describe_uav_event, name_of,
};

/// What the frame conversion needs from the setup (kept by the recorder actor).
#[derive(Debug, Clone)]
pub struct FrameContext {
    /// Vehicle mass of each UAV, without payload [kg].
    pub vehicle_mass_kg: Vec<f64>,
    /// Moving obstacles, in scene order.
    pub movers: Vec<MovingObstacle>,
    /// Lockstep tick [s] (times of link events).
    pub tick_s: f64,
    /// A team carry's members (UAV indices, seat order; empty without one).
    pub team_members: Vec<usize>,
}

impl FrameContext {
    /// From the setup.
    pub fn new(setup: &MissionSetup) -> FrameContext {
        FrameContext {
            vehicle_mass_kg: setup.uavs.iter().map(|u| u.vehicle.mass_kg).collect(),
            movers: setup.world.moving().to_vec(),
            tick_s: setup.lockstep_s,
            team_members: super::setup::team_members(setup),
        }
    }
}

/// The frame of one recorded instant of tick `k`: one sample per UAV (`(uav index, sample)`,
/// relay order), all taken at the same time. Errors are desired minus actual (the report's
/// `e = p_d − p`); the attitude error is the controller's `η_d − η`. True mass is vehicle plus
/// the payload mass the plant carried (half of it each during a shared hold); estimated mass
/// is vehicle plus the estimate the controller used. A held payload follows its holder's
/// sample: at the holder's centre when gripped, where the world integrated it when it hangs
/// on the holder's cable (with the cable's tension); otherwise it is where the world left it
/// at the end of the tick.
pub fn frame_record(
    ctx: &FrameContext,
    k: u64,
    samples: &[(usize, &RecordSample)],
    payload: &PayloadSnapshot,
    links: Vec<LinkSample>,
) -> FrameRecord {
    let time_s = samples.first().map_or(f64::NAN, |(_, s)| s.time_s);
    let uavs = samples
        .iter()
        .map(|&(uav, r)| {
            let vehicle = ctx.vehicle_mass_kg.get(uav).copied().unwrap_or(f64::NAN);
            let s = &r.state;
            let reference = &r.reference;
            UavSample {
                position_ned: s.position_ned,
                attitude_rpy_rad: s.attitude_rpy,
                desired_position_ned: reference.position_ned,
                position_error_ned: reference.position_ned - s.position_ned,
                velocity_error_ned: reference.velocity_ned - s.velocity_ned,
                velocity_ned: s.velocity_ned,
                desired_velocity_ned: reference.velocity_ned,
                desired_acceleration_ned: reference.acceleration_ned,
                yaw_reference: r.yaw_reference,
                yaw_and_rate: [s.attitude_rpy.z, s.attitude_rate.z],
                attitude_error_rpy_rad: r.attitude_error_rpy,
                true_mass_kg: vehicle + r.carried_kg,
                estimated_mass_kg: vehicle + r.payload_estimate_kg,
                thrust_n: s.thrust_n,
                torque_body_nm: s.torque_body_nm,
                phase: Cow::Borrowed(r.phase.name()),
                holds_payload: r.carried_kg > 0.0,
            }
        })
        .collect();
    let holder = match payload.state {
        PayloadPhase::HeldBy(i) => Some(i),
        // Two-phase mid-air handover: the giver still carries it until it releases.
        PayloadPhase::Shared(giver, _) => Some(giver),
        PayloadPhase::Resting | PayloadPhase::Falling => None,
    };
    let held = holder.and_then(|h| samples.iter().find(|(uav, _)| *uav == h));
    // A load on a cable is where the world integrated it, below its holder; a gripped one at
    // the holder's centre.
    let payload_ned = held.map_or(payload.position_ned, |(_, s)| {
        s.hooked_load
            .map_or(s.state.position_ned, |hooked| hooked.load_ned)
    });
    let cable_of = |s: &RecordSample| {
        s.hooked_load.map(|hooked| CableSample {
            holder_ned: s.state.position_ned,
            tension_n: hooked.tension_n,
            taut: hooked.taut,
        })
    };
    let cables: Vec<CableSample> = if ctx.team_members.is_empty() {
        held.and_then(|(_, s)| cable_of(s)).into_iter().collect()
    } else {
        // A hooked team: every member's cable, in seat order (none before the hook or after).
        let hooked: Vec<CableSample> = ctx
            .team_members
            .iter()
            .filter_map(|m| samples.iter().find(|(uav, _)| uav == m))
            .filter_map(|(_, s)| cable_of(s))
            .collect();
        if hooked.len() == ctx.team_members.len() {
            hooked
        } else {
            Vec::new()
        }
    };
    // A hooked team's load, as its leader's cable carries it.
    let team = ctx.team_members.first().and_then(|leader| {
        let (_, s) = samples.iter().find(|(uav, _)| uav == leader)?;
        let hooked = s.hooked_load?;
        hooked.team.map(|t| TeamLoadFrame {
            load_error_m: hooked.load_ned.distance(t.reference_ned),
            flown_load_kg: t.flown_load_kg,
        })
    });
    FrameRecord {
        step: k,
        time_s,
        uavs,
        payload: Some(PayloadSample {
            position_ned: payload_ned,
            holder,
            cables,
            team,
        }),
        moving_obstacles_ned: ctx.movers.iter().map(|m| m.center_at(time_s)).collect(),
        links,
    }
}

/// The text-log record of one UAV event; `None` for a phase change, which the recorder logs
/// itself from the frames' phases (`phase a -> b`).
pub fn event_record(k: u64, uav: usize, names: &[String], event: &UavEvent) -> Option<EventRecord> {
    let uav_name = name_of(names, uav);
    let kind = match event {
        UavEvent::Attached { .. } => EventKind::Attach,
        UavEvent::Released { .. } => EventKind::Release,
        UavEvent::HoldStarted { .. } | UavEvent::HoldEnded { .. } => EventKind::Hold,
        UavEvent::ReplanFailed { .. }
        | UavEvent::HandoverAborted { .. }
        | UavEvent::SoftwareRestarted { .. }
        | UavEvent::TeamGaveUp { .. } => EventKind::Fault,
        _ => EventKind::Other,
    };
    if matches!(event, UavEvent::PhaseChanged { .. }) {
        // Phases are a series of their own in the recording.
        return None;
    }
    let (time_s, level, text) = describe_uav_event(names, event);
    Some(EventRecord {
        step: k,
        time_s,
        level,
        source: Some(uav_name.to_owned()),
        text,
        kind,
        uav: Some(uav),
    })
}

/// Simulated time a link event refers to [s]: when its message left (end of tick `k`), or the
/// outage boundary.
fn link_event_time_s(k: u64, tick_s: f64, event: &LinkEvent) -> f64 {
    match *event {
        LinkEvent::OutageStarted { start_s, .. } => start_s,
        LinkEvent::OutageEnded { end_s, .. } => end_s,
        _ => (k + 1) as f64 * tick_s,
    }
}

/// The text-log record of a fault starting or ending (at its own boundary time).
pub fn fault_event_record(k: u64, event: &skyrelay::fault::FaultEvent) -> EventRecord {
    use skyrelay::fault::FaultEvent;
    let (source, level, text) = describe_fault_event(event);
    let time_s = match *event {
        FaultEvent::Started { time_s, .. } | FaultEvent::Ended { time_s, .. } => time_s,
    };
    EventRecord {
        step: k,
        time_s,
        level,
        source: Some(source),
        text,
        kind: EventKind::Fault,
        uav: None,
    }
}

/// The text-log record of a coordinator event of tick `k`, decided at `time_s` (end of tick).
pub fn coordinator_event_record(
    k: u64,
    time_s: f64,
    names: &[String],
    event: &CoordinatorEvent,
) -> EventRecord {
    let (level, text) = describe_coordinator_event(names, event);
    EventRecord {
        step: k,
        time_s,
        level,
        source: Some(COORDINATOR_SOURCE.to_owned()),
        text,
        kind: EventKind::Other,
        uav: None,
    }
}

/// The text-log record of a link event of tick `k` (the tick at whose end the message was
/// sent), with the lockstep tick `tick_s` [s].
pub fn link_event_record(k: u64, tick_s: f64, names: &[String], event: &LinkEvent) -> EventRecord {
    let (source, level, text) = describe_link_event(names, event);
    let (kind, uav) = match *event {
        LinkEvent::Lost { link, .. }
        | LinkEvent::BlackedOut { link, .. }
        | LinkEvent::OutageStarted { link, .. }
            if level >= EventLevel::Warn =>
        {
            (EventKind::Fault, Some(link))
        }
        _ => (EventKind::Other, None),
    };
    EventRecord {
        step: k,
        time_s: link_event_time_s(k, tick_s, event),
        level,
        source: Some(source),
        text,
        kind,
        uav,
    }
}

/// Text events at step 0: one per planned leg (planner, samples, tree nodes, waypoints, path
/// length, trajectory duration) and one per radio link (its settings). Planning wall time is
/// The text-log record of the outcome (`Info` when completed, `Error` when failed).
pub fn outcome_record(k: u64, outcome: &Outcome) -> EventRecord {
    let (level, word, kind) = match outcome.kind {
        OutcomeKind::Completed => (EventLevel::Info, "completed", EventKind::Other),
        OutcomeKind::Failed => (EventLevel::Error, "failed", EventKind::Fault),
    };
    EventRecord {
        step: k,
        time_s: outcome.time_s,
        level,
        source: None,
        text: format!("mission {word}: {}", outcome.reason),
        kind,
        uav: None,
    }
}
