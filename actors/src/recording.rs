//! Conversion from the simulator's own types (core `skyrelay::mission`, `skyrelay::world`) to
//! the plain input records of the Rerun [`recorder`](crate::recorder).
//!
//! Every value comes from the run's data. Where the data has no source for a record field the
//! closest honest value is used and the choice is documented on the function:
//! * the drawn UAV size is the collision-sphere radius (`uav_radius_m`): the vehicle model has
//!   no arm length, so the body is drawn with its rotor tips on that sphere (true scale), and
//!   the sphere itself is the clearance wireframe;
//! * the payload is a point mass in the simulator; it is drawn as a cube of
//!   [`PAYLOAD_DRAW_HALF_EXTENT_M`] (display only, no physical meaning).

use std::borrow::Cow;
use std::fmt::Write as _;

use skyrelay::DVec3;
use skyrelay::mission::roles::handover_name;
use skyrelay::mission::{
    CoordinatorEvent, LinkEvent, MissionPlan, MissionSetup, MissionSummary, Outcome, OutcomeKind,
    PayloadPhase, PayloadSnapshot, RecordSample, UavEvent,
};
use skyrelay::world::{MovingObstacle, Shape};

pub use crate::story::{
    COORDINATOR_SOURCE, body_text, describe_coordinator_event, describe_fault_event,
    describe_link_event, describe_uav_event, endpoint_name, link_event_is_recorded,
    link_event_level, link_source,
};
use crate::story::{fmt_enu, name_of};

use crate::recorder::{
    ContactRecord, EventKind, EventLevel, EventRecord, FrameRecord, HandoverZoneRecord, LinkInfo,
    LinkSample, MovingObstacleRecord, NamedPoint, ObstacleRecord, PayloadSample, PlanRecord,
    PointKind, SceneRecord, ShapeRecord, UavInfo, UavSample,
};

/// Half size of the cube that draws the (point-mass) payload [m]; display only.
pub const PAYLOAD_DRAW_HALF_EXTENT_M: f64 = 0.15;

/// Samples per drawn trajectory polyline.
const TRAJECTORY_SAMPLES: usize = 200;

fn shape(s: &Shape) -> ShapeRecord {
    match *s {
        Shape::Cuboid { half_extents } => ShapeRecord::Cuboid {
            half_extents_m: half_extents,
        },
        Shape::Cylinder {
            radius_m,
            half_height_m,
        } => ShapeRecord::Cylinder {
            radius_m,
            half_height_m,
        },
    }
}

/// Name of the radio link of UAV `name` (one link per UAV, to the ground coordinator).
pub fn link_name(uav_name: &str) -> String {
    format!("{uav_name}<->ground")
}

/// Fingerprint of the effective input of a run: FNV-1a of the validated setup's `Debug` text
/// (every field of the scenario after `--set` overrides and `--seed`, floats printed exactly,
/// no maps with a random order), so it changes whenever any input changes and not otherwise.
/// Part of the recording id.
pub fn input_fingerprint(setup: &MissionSetup) -> u64 {
    crate::recorder::fnv1a64(format!("{setup:?}").as_bytes())
}

/// The static scene of `setup`: bounds, obstacles, movers, mission points, handover zones
/// (radius `dsync`), the UAVs and their links.
pub fn scene_record(setup: &MissionSetup) -> SceneRecord {
    let world = &setup.world;
    let bounds = world.bounds();
    let mut points: Vec<NamedPoint> = setup
        .uavs
        .iter()
        .map(|u| NamedPoint {
            name: format!("{} home", u.name),
            kind: PointKind::Home,
            position_ned: u.home_ned,
        })
        .collect();
    points.push(NamedPoint {
        name: "pickup".into(),
        kind: PointKind::Pickup,
        position_ned: setup.pickup_ned,
    });
    points.extend(
        setup
            .handover
            .points_ned
            .iter()
            .enumerate()
            .map(|(i, &p)| NamedPoint {
                name: handover_name(i),
                kind: PointKind::Handover,
                position_ned: p,
            }),
    );
    points.push(NamedPoint {
        name: "drop".into(),
        kind: PointKind::Drop,
        position_ned: setup.drop_ned,
    });
    SceneRecord {
        scenario: setup.name.clone(),
        seed: setup.seed,
        input_fingerprint: input_fingerprint(setup),
        bounds_ned: Some((bounds.min_ned, bounds.max_ned)),
        obstacles: world
            .obstacles()
            .iter()
            .map(|o| ObstacleRecord {
                name: o.name.clone(),
                shape: shape(&o.shape),
                center_ned: o.center_ned,
                yaw_rad: o.yaw_rad,
            })
            .collect(),
        moving_obstacles: world
            .moving()
            .iter()
            .map(|m| MovingObstacleRecord {
                name: m.name.clone(),
                shape: shape(&m.shape),
            })
            .collect(),
        points,
        handover_zones: setup
            .handover
            .points_ned
            .iter()
            .enumerate()
            .map(|(i, &p)| HandoverZoneRecord {
                name: handover_name(i),
                center_ned: p,
                radius_m: setup.handover.dsync_m,
            })
            .collect(),
        uavs: setup
            .uavs
            .iter()
            .map(|u| UavInfo {
                name: u.name.clone(),
                // No arm length in the vehicle model: the collision sphere sets the size.
                arm_length_m: setup.uav_radius_m,
                clearance_radius_m: setup.uav_radius_m,
            })
            .collect(),
        payload_half_extents_m: Some(DVec3::splat(PAYLOAD_DRAW_HALF_EXTENT_M)),
        links: setup
            .uavs
            .iter()
            .map(|u| LinkInfo {
                name: link_name(&u.name),
            })
            .collect(),
    }
}

/// Short description of a leg: `home -> pickup`, `pickup -> handover1`, …
fn leg_label(setup: &MissionSetup, uav: usize, leg: usize) -> String {
    let pickup = setup.roles.pickup(uav).name();
    let drop = setup.roles.delivery(uav).name();
    match leg {
        0 => format!("home -> {pickup}"),
        1 => format!("{pickup} -> {drop}"),
        _ => format!("{drop} -> home"),
    }
}

/// One record per UAV and leg: waypoints, the smoothed trajectory and the RRT tree. Every leg
/// is planned before the first tick, so every plan is known at step 0, time 0.
pub fn plan_records(setup: &MissionSetup, plan: &MissionPlan) -> Vec<PlanRecord> {
    plan.legs
        .iter()
        .enumerate()
        .flat_map(|(uav, legs)| {
            legs.iter().enumerate().map(move |(leg, lt)| PlanRecord {
                uav,
                leg,
                label: leg_label(setup, uav, leg),
                step: 0,
                time_s: 0.0,
                waypoints_ned: lt.plan.waypoints_ned.clone(),
                trajectory_ned: lt.trajectory.sample_polyline(TRAJECTORY_SAMPLES),
                tree_edges_ned: lt.plan.tree_edges.clone(),
            })
        })
        .collect()
}

/// What the frame conversion needs from the setup (kept by the recorder actor).
#[derive(Debug, Clone)]
pub struct FrameContext {
    /// Vehicle mass of each UAV, without payload [kg].
    pub vehicle_mass_kg: Vec<f64>,
    /// True payload mass [kg].
    pub payload_mass_kg: f64,
    /// Moving obstacles, in scene order.
    pub movers: Vec<MovingObstacle>,
    /// Lockstep tick [s] (times of link events).
    pub tick_s: f64,
}

impl FrameContext {
    /// From the setup.
    pub fn new(setup: &MissionSetup) -> FrameContext {
        FrameContext {
            vehicle_mass_kg: setup.uavs.iter().map(|u| u.vehicle.mass_kg).collect(),
            payload_mass_kg: setup.payload_mass_kg,
            movers: setup.world.moving().to_vec(),
            tick_s: setup.lockstep_s,
        }
    }
}

/// The frame of one recorded instant of tick `k`: one sample per UAV (`(uav index, sample)`,
/// relay order), all taken at the same time. Errors are desired minus actual (the report's
/// `e = p_d − p`); the attitude error is the controller's `η_d − η`. True mass is vehicle plus
/// the payload mass the plant carried (half of it each during a shared hold); estimated mass
/// is vehicle plus the estimate the controller used. The payload follows its holder's sample
/// (the referee puts it at the holder's position); otherwise it is where the referee left it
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
    let payload_ned = holder
        .and_then(|h| samples.iter().find(|(uav, _)| *uav == h))
        .map_or(payload.position_ned, |(_, s)| s.state.position_ned);
    FrameRecord {
        step: k,
        time_s,
        uavs,
        payload: Some(PayloadSample {
            position_ned: payload_ned,
            holder,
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
        | UavEvent::SoftwareRestarted { .. } => EventKind::Fault,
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

// ---- Text events: plans, links, coordinator -----------------------------------------------
//
// The wording lives in `crate::story`, shared with the tracing log.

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
/// left out: it differs between runs, and a recording of one seed must not.
pub fn start_event_records(setup: &MissionSetup, plan: &MissionPlan) -> Vec<EventRecord> {
    let planner = setup.planner.kind.name();
    let mut out = Vec::new();
    for (uav, legs) in plan.legs.iter().enumerate() {
        let name = setup.uavs.get(uav).map_or("?", |u| u.name.as_str());
        for (leg, lt) in legs.iter().enumerate() {
            out.push(EventRecord {
                kind: EventKind::Other,
                uav: Some(uav),
                step: 0,
                time_s: 0.0,
                level: EventLevel::Info,
                source: Some(name.to_owned()),
                text: format!(
                    "plan leg {leg} ({}): {planner}, {} samples, {} nodes, {} waypoints, path {:.2} m, trajectory {:.2} s",
                    leg_label(setup, uav, leg),
                    lt.plan.iterations,
                    lt.plan.nodes,
                    lt.plan.waypoints_ned.len(),
                    lt.plan.length_m,
                    lt.duration_s(),
                ),
            });
        }
    }
    for (u, l) in setup.uavs.iter().zip(&setup.links) {
        let mut text = format!(
            "radio: latency {:.0} ms, jitter ±{:.0} ms, loss {:.1} %",
            l.latency_s * 1e3,
            l.jitter_s * 1e3,
            l.loss * 100.0
        );
        for (a, b) in &l.outages_s {
            let _ = write!(text, ", outage {a:.2}-{b:.2} s");
        }
        out.push(EventRecord {
            step: 0,
            time_s: 0.0,
            level: EventLevel::Info,
            source: Some(link_source(&u.name)),
            text,
            kind: EventKind::Other,
            uav: None,
        });
    }
    out
}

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

/// The safety contacts of `summary` (one per episode), each at its start time and placed
/// where its UAV was at the deepest point of the episode (the referee's physics-step check).
pub fn contact_records(
    summary: &MissionSummary,
    names: &[String],
    tick_s: f64,
) -> Vec<ContactRecord> {
    summary
        .safety
        .contacts
        .iter()
        .filter_map(|c| {
            let uav = names.iter().position(|n| *n == c.uav)?;
            let position_ned = skyrelay::frames::enu_to_ned(DVec3::from_array(c.at_enu));
            let step = if tick_s > 0.0 {
                (c.start_s / tick_s).floor().max(0.0) as u64
            } else {
                0
            };
            let what = match c.kind {
                "moving-obstacle" => format!("moving obstacle {}", c.with),
                "uav" => format!("{} (closer than allowed)", c.with),
                _ => c.with.clone(),
            };
            Some(ContactRecord {
                step,
                time_s: c.start_s,
                uav,
                with: format!(
                    "{what}, {:.1} cm deep for {:.3} s",
                    c.max_depth_m * 100.0,
                    c.duration_s
                ),
                position_ned,
            })
        })
        .collect()
}

/// The event of a contact: a warning of its UAV, `contact with <what> at ENU (…) m`.
pub fn contact_event_record(names: &[String], c: &ContactRecord) -> EventRecord {
    EventRecord {
        step: c.step,
        time_s: c.time_s,
        level: EventLevel::Warn,
        source: Some(name_of(names, c.uav).to_owned()),
        text: format!("contact with {} at {}", c.with, fmt_enu(c.position_ned)),
        kind: EventKind::Contact,
        uav: Some(c.uav),
    }
}

/// The summary table at the end of the log (the text `skyrelay run` prints, without the wall
/// times, which differ between runs of one seed), one event of the mission at the outcome's
/// time.
pub fn summary_event_record(k: u64, summary: &MissionSummary) -> EventRecord {
    let summary = summary.without_wall_times();
    let mut table = Vec::new();
    let text = match crate::report::print_summary(&mut table, &summary) {
        Ok(()) => String::from_utf8_lossy(&table).trim_end().to_owned(),
        Err(e) => format!("(summary table unavailable: {e})"),
    };
    EventRecord {
        step: k,
        time_s: summary.sim_time_s,
        level: EventLevel::Info,
        source: None,
        text: format!("summary\n{text}"),
        kind: EventKind::Other,
        uav: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_scene_has_both_uavs_their_links_and_the_mission_points() {
        let setup = MissionSetup::paper();
        let scene = scene_record(&setup);
        assert_eq!(scene.uavs.len(), setup.uavs.len());
        assert_eq!(scene.links.len(), setup.uavs.len());
        assert_eq!(scene.obstacles.len(), setup.world.obstacles().len());
        for name in ["pickup", "drop", "handover1"] {
            assert!(scene.points.iter().any(|p| p.name == name), "{name}");
        }
        assert_eq!(leg_label(&setup, 1, 1), "handover1 -> drop");
    }
}
