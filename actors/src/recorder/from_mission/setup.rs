//! What the mission's setup and plan become before the first tick: the static scene (bounds,
//! obstacles, movers, mission points, handover zones, the UAVs and their links), one record per
//! planned leg, and the text events of step 0 (plans, radio settings).
//!
//! Every value comes from the run's data. Where the data has no source for a record field the
//! closest honest value is used and the choice is documented on the function:
//! * the drawn UAV size is the collision-sphere radius (`uav_radius_m`): the vehicle model has
//!   no arm length, so the body is drawn with its rotor tips on that sphere (true scale), and
//!   the sphere itself is the clearance wireframe;
//! * the payload is a point mass in the simulator; it is drawn as a cube of
//!   [`PAYLOAD_DRAW_HALF_EXTENT_M`] (display only, no physical meaning).

use std::fmt::Write as _;

use skyrelay::DVec3;
use skyrelay::mission::referee::zone_radius;
use skyrelay::mission::roles::handover_name;
use skyrelay::mission::{HandoverMode, MissionPlan, MissionSetup};
use skyrelay::world::Shape;

use crate::recorder::records::{
    EventKind, EventLevel, EventRecord, HandoverZoneRecord, LinkInfo, MovingObstacleRecord,
    NamedPoint, ObstacleRecord, PlanRecord, PointKind, SceneRecord, ShapeRecord, UavInfo,
};
use crate::story::link_source;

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
    crate::recorder::sink::fnv1a64(format!("{setup:?}").as_bytes())
}

/// The static scene of `setup`: bounds, obstacles, movers, mission points, handover zones
/// (the referee's zone around each handover point), the UAVs and their links.
pub fn scene_record(setup: &MissionSetup) -> SceneRecord {
    let world = &setup.world;
    // The zone the coordinator and the referee judge; in a relay it is `dsync` itself.
    let zone = zone_radius(setup);
    let radius_name = match setup.handover.mode {
        HandoverMode::Relay => "dsync",
        HandoverMode::MidAir => "zone",
    };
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
                radius_m: zone,
                radius_name,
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
        cable_length_m: setup.attach.cable_length_m(),
        team_members: team_members(setup),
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
    let kind = setup.roles.legs(uav)[leg];
    let (from, to) = setup.roles.leg_ends(uav, kind);
    format!("{from} -> {to}")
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

/// The team carry's members (UAV indices, seat order), or none.
pub fn team_members(setup: &MissionSetup) -> Vec<usize> {
    setup
        .roles
        .teams()
        .first()
        .map(|t| t.members.clone())
        .unwrap_or_default()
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

    #[test]
    fn a_handover_zone_is_drawn_as_the_zone_the_referee_judges() {
        // A relay's zone is the report's sync distance, 0.5 m in the paper's setup.
        let relay = MissionSetup::paper();
        let zone = &scene_record(&relay).handover_zones[0];
        assert_eq!((zone.radius_m, zone.radius_name), (0.5, "dsync"));
        // Mid-air, it holds the receiver's meeting position (0.45 m off the point) with the
        // grip radius (0.3 m) to spare: 0.75 m, not the 0.5 m sync distance.
        let mut mid_air = MissionSetup::paper();
        mid_air.handover.mode = HandoverMode::MidAir;
        mid_air.handover.meet_offset_m = 0.45;
        assert_eq!(mid_air.attach_radius_m, 0.3);
        let zone = &scene_record(&mid_air).handover_zones[0];
        assert!((zone.radius_m - 0.75).abs() < 1e-12, "{}", zone.radius_m);
        assert_eq!(zone.radius_name, "zone");
    }
}
