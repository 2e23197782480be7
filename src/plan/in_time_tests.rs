//! Tests of [`super`]: a mover crossing a straight leg at a known time and place.

use glam::DVec3;
use rand::SeedableRng;

use super::*;
use crate::trajectory::septic::septic_profile;
use crate::world::{Bounds, MovingObstacle, Shape};

/// Start and goal of the straight leg, NED [m]: 18 m north at 8 m up, nothing in between.
const START: DVec3 = DVec3::new(2.0, 10.0, -8.0);
const GOAL: DVec3 = DVec3::new(20.0, 10.0, -8.0);
/// Mean speed of a segment [m/s]: the straight leg takes 9 s.
const SPEED_M_S: f64 = 2.0;
/// UAV sphere and the margin beyond it [m]: the clearance from a mover's surface is 0.4 m.
const RADIUS_M: f64 = 0.2;
const MARGIN_M: f64 = 0.2;
/// The mover: a 1 m cube crossing the leg eastwards at 1 m/s, its centre on the leg's
/// midpoint at `CROSS_S`, when the UAV flying at once would be there too.
const HALF_M: f64 = 0.5;
const CROSS_SPEED_M_S: f64 = 1.0;
const CROSS_S: f64 = 4.5;

fn crossing_world() -> World {
    let mid = 0.5 * (START + GOAL);
    let mover = MovingObstacle {
        name: "crosser".into(),
        shape: Shape::Cuboid {
            half_extents: DVec3::splat(HALF_M),
        },
        motion: crate::world::Motion::Linear {
            start_ned: mid - DVec3::Y * CROSS_SPEED_M_S * CROSS_S,
            velocity_ned: DVec3::Y * CROSS_SPEED_M_S,
        },
        yaw_rad: 0.0,
    };
    World::new(Bounds::default(), Vec::new(), vec![mover]).expect("world")
}

fn config() -> PlannerConfig {
    PlannerConfig {
        kind: super::super::PlannerKind::Sipp,
        approach_height_m: 0.0,
        ..PlannerConfig::default()
    }
}

fn segment_time(a: DVec3, b: DVec3) -> f64 {
    a.distance(b) / SPEED_M_S
}

fn plan_crossing(world: &World, seed: u64) -> Result<TimedPlan, PlanError> {
    let space = SpaceTime::new(world, MARGIN_M).without_statics();
    let query = TimedQuery {
        head_ned: &[],
        start_ned: START,
        goal_ned: GOAL,
        depart_s: 0.0,
        radius_m: RADIUS_M,
        segment_time: &segment_time,
    };
    plan_in_time(
        &config(),
        world,
        &space,
        &query,
        &mut ChaCha8Rng::seed_from_u64(seed),
    )
}

/// Smallest distance [m] from the UAV's centre to the mover's surface over the flight,
/// sampled every millisecond (the physics step).
fn closest_approach_m(world: &World, trajectory: &Trajectory, depart_s: f64) -> f64 {
    let steps = (trajectory.duration_s() * 1000.0).ceil() as usize;
    (0..=steps)
        .map(|k| {
            let tau = k as f64 * 1e-3;
            let p = trajectory.at(trajectory.start_time_s() + tau).position_ned;
            world.distance_to_mover_at(0, p, depart_s + tau)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The latest wait at the start a straight wait-then-go plan needs, in closed form for the
/// cube's clearance box (its surface grown by the clearance, corners square, so an upper
/// bound on the true earliest wait): the box covers the leg's line while its centre is within
/// `HALF_M + clearance` of it, i.e. until `CROSS_S + (HALF_M + c) / CROSS_SPEED_M_S`; the UAV
/// must not reach the box's near face `HALF_M + c` before the midpoint earlier. On the septic
/// `s(σ)`, the face is at `s(σ_f) = (L/2 − HALF_M − c) / L`.
fn wait_then_go_upper_bound_s() -> f64 {
    let c = RADIUS_M + MARGIN_M;
    let length = START.distance(GOAL);
    let clear_s = CROSS_S + (HALF_M + c) / CROSS_SPEED_M_S;
    let frac = (0.5 * length - HALF_M - c) / length;
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if septic_profile(mid)[0] < frac {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let flight_s = length / SPEED_M_S;
    clear_s - lo * flight_s
}

#[test]
fn flying_the_crossed_leg_at_once_meets_the_mover() {
    // The premise: without waiting, the straight leg runs into the cube.
    let world = crossing_world();
    let flight_s = segment_time(START, GOAL);
    let straight = Trajectory::septic(&[START, GOAL], &[flight_s], 0.0).expect("septic");
    assert!(
        closest_approach_m(&world, &straight, 0.0) < RADIUS_M,
        "the cube hits the UAV's sphere"
    );
    // And the closed form's wait clears it (it is an upper bound, so it must).
    let w = wait_then_go_upper_bound_s();
    assert!(w > 0.5 && w < 2.0, "{w}");
    let waited = Trajectory::septic(&[START, GOAL], &[flight_s], w).expect("septic");
    assert!(closest_approach_m(&world, &waited, w) > RADIUS_M + MARGIN_M);
}

#[test]
fn a_leg_crossed_by_a_mover_is_free_at_every_physics_step_and_no_later_than_waiting_then_going() {
    let world = crossing_world();
    let plan = plan_crossing(&world, 7).expect("plans in time");
    let trajectory = plan.trajectory(0.0).expect("trajectory");
    let gap = closest_approach_m(&world, &trajectory, plan.depart_s);
    assert!(
        gap > RADIUS_M + MARGIN_M - 1e-9,
        "closest approach {gap} m to the mover's surface, clearance {} m",
        RADIUS_M + MARGIN_M
    );
    let best_wait_then_go_s = wait_then_go_upper_bound_s() + segment_time(START, GOAL);
    // The search's departures are within WAIT_RESOLUTION_S of the earliest free one.
    let tolerance_s = super::super::WAIT_RESOLUTION_S + 1e-6;
    assert!(
        plan.arrival_s() <= best_wait_then_go_s + tolerance_s,
        "arrives at {} s, waiting then going straight at {best_wait_then_go_s} s ({:?})",
        plan.arrival_s(),
        plan
    );
    // It cannot beat flying straight at once, which the cube blocks.
    assert!(plan.arrival_s() > segment_time(START, GOAL));
    assert_eq!(plan.waypoints_ned.first(), Some(&START));
    assert_eq!(plan.waypoints_ned.last(), Some(&GOAL));
}

#[test]
fn the_same_seed_gives_the_same_timed_plan() {
    let world = crossing_world();
    let a = plan_crossing(&world, 3).expect("plans");
    let b = plan_crossing(&world, 3).expect("plans");
    assert_eq!(a, b);
    let bits = |p: &TimedPlan| {
        p.waits_s
            .iter()
            .chain(&p.durations_s)
            .map(|x| x.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn without_movers_the_timed_plan_flies_straight_at_once() {
    let world = World::new(Bounds::default(), Vec::new(), Vec::new()).expect("world");
    let plan = plan_crossing(&world, 1).expect("plans");
    assert_eq!(plan.waypoints_ned, vec![START, GOAL]);
    assert_eq!(plan.waited_s(), 0.0);
    assert!((plan.arrival_s() - segment_time(START, GOAL)).abs() < 1e-12);
}

#[test]
fn a_mover_parked_on_the_goal_is_an_error_not_a_plan() {
    let mover = MovingObstacle {
        name: "parked".into(),
        shape: Shape::Cuboid {
            half_extents: DVec3::splat(HALF_M),
        },
        motion: crate::world::Motion::Linear {
            start_ned: GOAL,
            velocity_ned: DVec3::ZERO,
        },
        yaw_rad: 0.0,
    };
    let world = World::new(Bounds::default(), Vec::new(), vec![mover]).expect("world");
    let e = match plan_crossing(&world, 1) {
        Ok(p) => panic!("planned into an occupied goal: {:?}", p.waypoints_ned),
        Err(e) => e,
    };
    assert!(matches!(e, PlanError::NoPathInTime { .. }), "{e}");
    assert!(e.to_string().contains("planner.max_iterations"), "{e}");
}
