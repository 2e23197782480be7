use super::*;
use crate::spacetime::TimedPath;
use crate::world::{Motion, MovingObstacle, Shape};

const LEG: LegId = LegId {
    uav: 0,
    leg: Leg::ToPickup,
};

fn request(planner: &MissionPlanner, others: Vec<Committed>) -> ReplanRequest {
    ReplanRequest {
        leg: LEG,
        from_ned: planner.endpoints(LEG).0 + DVec3::new(0.0, 0.0, -2.0),
        time_s: 10.0,
        attempt: 0,
        depart_s: 10.05,
        others,
        average_speed_m_s: 1.0,
    }
}

fn with_mover(setup: &MissionSetup, mover: MovingObstacle) -> MissionSetup {
    let mut setup = setup.clone();
    let w = &setup.world;
    setup.world = World::new(*w.bounds(), w.obstacles().to_vec(), vec![mover]).expect("world");
    setup
}

/// The smallest gap [m] between the sphere flying `leg` from `depart_s` and `gap_at(p, t)`,
/// sampled every physics step (1 ms).
fn smallest_gap(leg: &Trajectory, depart_s: f64, gap_at: impl Fn(DVec3, f64) -> f64) -> f64 {
    let steps = (leg.duration_s() / 1e-3).ceil() as usize;
    (0..=steps)
        .map(|k| {
            let tau = k as f64 * 1e-3;
            gap_at(
                leg.at(leg.start_time_s() + tau).position_ned,
                depart_s + tau,
            )
        })
        .fold(f64::INFINITY, f64::min)
}

/// A box crossing the leg the planner would fly without it, where and when the UAV would be
/// halfway: the replan's leg is free of it at every physics step, and the leg planned as if
/// it were not there is not (so the check in time is what makes the difference).
#[test]
fn a_replan_is_free_in_time_of_a_mover_that_crosses_its_way() {
    let setup = MissionSetup::paper();
    let blind = MissionPlanner::new(&setup).expect("planner");
    let req = request(&blind, Vec::new());
    let first = blind.replan(&req).expect("plans without the mover");
    let half = 0.5 * first.duration_s();
    let meet = first.trajectory.at(first.trajectory.start_time_s() + half);
    let t_meet = req.depart_s + half;
    // Across the leg's direction there, horizontally, at 2 m/s.
    let across = meet.velocity_ned.cross(DVec3::Z).normalize() * 2.0;
    let mover = MovingObstacle {
        name: "crosser".into(),
        shape: Shape::Cuboid {
            half_extents: DVec3::splat(0.5),
        },
        motion: Motion::Linear {
            start_ned: meet.position_ned - across * t_meet,
            velocity_ned: across,
        },
        yaw_rad: 0.0,
    };
    let setup = with_mover(&setup, mover);
    let clearance = setup.planner.clearance_m;
    let gap = |p: DVec3, t: f64| setup.world.distance_to_mover_at(0, p, t) - clearance;
    assert!(
        smallest_gap(&first.trajectory, req.depart_s, gap) < 0.0,
        "the blind leg meets the mover"
    );
    let planner = MissionPlanner::new(&setup).expect("planner");
    let leg = planner.replan(&req).expect("a replan in time");
    let g = smallest_gap(&leg.trajectory, req.depart_s, gap);
    assert!(g > -1e-9, "the replan comes {g} m inside the clearance");
    assert!(
        leg.trajectory
            .end_point()
            .distance(first.trajectory.end_point())
            < 1e-9,
        "same goal"
    );
}

/// Another UAV that stands on the way (its intent: standing still): the replan keeps both
/// spheres and the margin apart from it at every physics step; without the intent the same
/// request flies through it.
#[test]
fn a_replan_keeps_clear_of_another_uavs_committed_intent() {
    let setup = MissionSetup::paper();
    let planner = MissionPlanner::new(&setup).expect("planner");
    let blind = planner
        .replan(&request(&planner, Vec::new()))
        .expect("plans");
    let on_way = blind
        .trajectory
        .at(blind.trajectory.start_time_s() + 0.4 * blind.duration_s())
        .position_ned;
    let radius = setup.uav_radius_m;
    let other = Committed {
        uav: 1,
        radius_m: radius,
        path: TimedPath::Samples {
            start_s: 10.0,
            step_s: 0.25,
            points_ned: vec![on_way; 13],
        },
    };
    let req = request(&planner, vec![other.clone()]);
    let reach = setup.planner.clearance_m + radius;
    let gap = |p: DVec3, t: f64| p.distance(other.path.at(t)) - reach;
    assert!(smallest_gap(&blind.trajectory, req.depart_s, gap) < 0.0);
    let leg = planner.replan(&req).expect("a path around it");
    let g = smallest_gap(&leg.trajectory, req.depart_s, gap);
    assert!(g > -1e-9, "the replan comes {g} m inside the reach");
}

/// A mover parked over the goal for good: no path and no wait is free (the path around its
/// place cannot reach the goal either), and the error names the mover, when and where.
#[test]
fn a_replan_that_conflicts_everywhere_names_the_conflict() {
    let setup = MissionSetup::paper();
    let planner = MissionPlanner::new(&setup).expect("planner");
    let goal = planner.endpoints(LEG).1;
    let parked = MovingObstacle {
        name: "squatter".into(),
        shape: Shape::Cuboid {
            half_extents: DVec3::splat(0.3),
        },
        motion: Motion::Linear {
            start_ned: goal + DVec3::new(0.0, 0.0, -1.0),
            velocity_ned: DVec3::ZERO,
        },
        yaw_rad: 0.0,
    };
    let setup = with_mover(&setup, parked);
    let planner = MissionPlanner::new(&setup).expect("planner");
    let e = planner
        .replan(&request(&planner, Vec::new()))
        .expect_err("nowhere to go")
        .to_string();
    assert!(
        e.contains("(last: mover \"squatter\" at ") && e.contains(" s, NED (10.00, 17.00, "),
        "{e}"
    );
}

/// Waiting is part of a replan: a mover that sweeps the UAV's start a moment after it would
/// leave, but lingers on the way, is let through by a wait in front of the path.
#[test]
fn a_wait_in_front_is_found_when_flying_at_once_conflicts() {
    let setup = MissionSetup::paper();
    let planner = MissionPlanner::new(&setup).expect("planner");
    let req = request(&planner, Vec::new());
    let blind = planner.replan(&req).expect("plans");
    // A slow box that crosses the path 3 s into the leg, moving away from the start.
    let t_cross = req.depart_s + 3.0;
    let p = blind
        .trajectory
        .at(blind.trajectory.start_time_s() + 3.0)
        .position_ned;
    let across = blind
        .trajectory
        .at(blind.trajectory.start_time_s() + 3.0)
        .velocity_ned
        .cross(DVec3::Z)
        .normalize()
        * 1.0;
    let mover = MovingObstacle {
        name: "slow".into(),
        shape: Shape::Cuboid {
            half_extents: DVec3::splat(0.4),
        },
        motion: Motion::Linear {
            start_ned: p - across * t_cross,
            velocity_ned: across,
        },
        yaw_rad: 0.0,
    };
    let setup = with_mover(&setup, mover);
    let planner = MissionPlanner::new(&setup).expect("planner");
    let leg = planner.replan(&req).expect("plans in time");
    let clearance = setup.planner.clearance_m;
    let gap = |q: DVec3, t: f64| setup.world.distance_to_mover_at(0, q, t) - clearance;
    assert!(smallest_gap(&leg.trajectory, req.depart_s, gap) > -1e-9);
    // The same path after the earliest wait in steps of 0.25 s that clears it.
    let hold = leg.trajectory.pieces()[0];
    assert!(
        hold.coeffs[1..].iter().all(|c| *c == DVec3::ZERO),
        "a hold first"
    );
    let wait = hold.duration_s;
    assert!(((wait / WAIT_STEP_S).round() * WAIT_STEP_S - wait).abs() < 1e-9 && wait <= MAX_WAIT_S);
    assert!((leg.duration_s() - blind.duration_s() - wait).abs() < 1e-9);
    let space = SpaceTime::new(&setup.world, clearance - setup.uav_radius_m).without_statics();
    let r = setup.uav_radius_m;
    assert!(
        space
            .trajectory_conflict(&blind.trajectory, req.depart_s + wait, r)
            .is_none()
    );
    assert!(
        space
            .trajectory_conflict(&blind.trajectory, req.depart_s + wait - WAIT_STEP_S, r)
            .is_some()
    );
}
