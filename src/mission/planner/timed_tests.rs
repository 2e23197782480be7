//! Tests of [`super`]: first plans made in time.

use super::*;
use crate::plan::PlannerKind;
use crate::world::{Motion, MovingObstacle, Shape};

fn sipp_setup() -> MissionSetup {
    let mut setup = MissionSetup::paper();
    setup.planner.kind = PlannerKind::Sipp;
    setup
}

/// `setup` with a 1 m cube crossing UAV 0's first leg, as `plan` flies it, where and when
/// that leg is fastest in its middle.
fn with_crosser(setup: &MissionSetup, plan: &MissionPlan) -> MissionSetup {
    let leg0 = &plan.legs[0][0].trajectory;
    let depart = plan.departures_s.as_ref().map_or(0.0, |d| d[0][0]);
    let d = leg0.duration_s();
    let speed = |t: f64| leg0.at(leg0.start_time_s() + t).velocity_ned.length();
    let half = (30..=70)
        .map(|k| k as f64 * 0.01 * d)
        .max_by(|a, b| speed(*a).total_cmp(&speed(*b)))
        .expect("samples");
    let meet = leg0.at(leg0.start_time_s() + half);
    let across = meet.velocity_ned.cross(DVec3::Z).normalize() * 1.5;
    let at_s = depart + half;
    let mover = MovingObstacle {
        name: "crosser".into(),
        shape: Shape::Cuboid {
            half_extents: DVec3::splat(0.5),
        },
        motion: Motion::Linear {
            start_ned: meet.position_ned - across * at_s,
            velocity_ned: across,
        },
        yaw_rad: 0.0,
    };
    let mut with = setup.clone();
    let w = &setup.world;
    with.world = World::new(*w.bounds(), w.obstacles().to_vec(), vec![mover]).expect("world");
    with
}

/// Smallest distance [m] from UAV `uav`'s leg `leg` (flown from its planned departure) to
/// mover 0's surface, every millisecond.
fn closest_approach_m(setup: &MissionSetup, plan: &MissionPlan, uav: usize, leg: Leg) -> f64 {
    let t = &plan.legs[uav][leg.index()].trajectory;
    let depart = MissionPlanner::new(setup)
        .expect("planner")
        .planned_departures_s(plan)[uav][leg.index()];
    (0..=(t.duration_s() * 1000.0) as usize)
        .map(|k| {
            let tau = k as f64 * 1e-3;
            setup.world.distance_to_mover_at(
                0,
                t.at(t.start_time_s() + tau).position_ned,
                depart + tau,
            )
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn a_first_leg_that_would_meet_a_mover_is_planned_around_it_in_time() {
    let setup = sipp_setup();
    let blind = MissionPlanner::new(&setup)
        .expect("planner")
        .plan_all()
        .expect("plans");
    let with = with_crosser(&setup, &blind);
    let planner = MissionPlanner::new(&with).expect("planner");
    // The plan made without the mover meets it at its own timing: the check says so, and
    // the dense truth too.
    let conflicts = planner.first_plan_conflicts(&blind);
    assert!(
        conflicts.iter().any(|c| c.id
            == LegId {
                uav: 0,
                leg: Leg::ToPickup
            }),
        "{conflicts:?}"
    );
    assert!(closest_approach_m(&with, &blind, 0, Leg::ToPickup) < 0.3);
    // Planned in time, no leg meets it, and UAV 0's first leg keeps the clearance at every
    // physics step.
    let timed = planner.plan_all().expect("plans in time");
    assert_eq!(planner.first_plan_conflicts(&timed), Vec::new());
    let gap = closest_approach_m(&with, &timed, 0, Leg::ToPickup);
    assert!(
        gap > with.planner.clearance_m - 1e-9,
        "closest approach {gap} m"
    );
}

#[test]
fn a_receiver_planned_in_time_reaches_its_standoff_when_its_giver_reaches_the_handover_point() {
    let setup = sipp_setup();
    let planner = MissionPlanner::new(&setup).expect("planner");
    let plan = planner.plan_all().expect("plans");
    let d = plan.departures_s.as_ref().expect("planned in time");
    let giver_arrival_s = d[0][1] + plan.legs[0][1].duration_s();
    let at_standoff_s = d[1][0] + plan.legs[1][0].final_approach_start_s();
    assert!(
        (at_standoff_s - giver_arrival_s).abs() <= setup.lockstep_s + 1e-9,
        "receiver at its standoff at {at_standoff_s} s, giver at the point at {giver_arrival_s} s"
    );
    assert!(d[1][0] > 0.0, "the receiver leaves later than the giver");
    let on_tick = d[1][0] / setup.lockstep_s;
    assert!((on_tick - on_tick.round()).abs() < 1e-6, "{}", d[1][0]);
    assert_eq!(planner.planned_departures_s(&plan), d.clone());
}

#[test]
fn the_same_seed_gives_the_same_plan_in_time() {
    let setup = sipp_setup();
    let a = MissionPlanner::new(&setup).expect("planner").plan_all();
    let b = MissionPlanner::new(&setup).expect("planner").plan_all();
    let (a, b) = (a.expect("plans"), b.expect("plans"));
    assert_eq!(a.departures_s, b.departures_s);
    for (la, lb) in a.legs.iter().flatten().zip(b.legs.iter().flatten()) {
        assert_eq!(la, lb);
    }
}
