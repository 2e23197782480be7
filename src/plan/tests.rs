//! Tests of [`super`].

use super::*;
use crate::world::{Bounds, Obstacle, PaperMission};
use rand::SeedableRng;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

#[test]
fn planner_names_round_trip() {
    for k in PlannerKind::ALL {
        assert_eq!(k.name().parse::<PlannerKind>(), Ok(k));
    }
    assert!("rrt*".parse::<PlannerKind>().is_err());
}

#[test]
fn config_errors_name_the_field() {
    let c = PlannerConfig {
        delta_m: -1.0,
        ..PlannerConfig::default()
    };
    let e = plan(
        &c,
        &World::default(),
        DVec3::new(1.0, 1.0, -1.0),
        DVec3::new(5.0, 5.0, -1.0),
        &mut rng(0),
    )
    .expect_err("invalid");
    assert!(
        matches!(
            e,
            PlanError::InvalidConfig {
                field: "delta_m",
                ..
            }
        ),
        "{e}"
    );
    let c = PlannerConfig {
        goal_bias: 1.5,
        ..PlannerConfig::default()
    };
    assert_eq!(c.validate().expect_err("bias").field, "goal_bias");
}

#[test]
fn bad_endpoints_are_typed_errors() {
    let w = World::paper_scene();
    let m = PaperMission::default();
    let c = PlannerConfig::default();
    let inside_block7 = m.take_ned + DOWN * 1.0;
    assert!(matches!(
        plan(&c, &w, inside_block7, m.put_ned, &mut rng(1)),
        Err(PlanError::StartInCollision { .. })
    ));
    assert!(matches!(
        plan(&c, &w, m.home1_ned, inside_block7, &mut rng(1)),
        Err(PlanError::GoalInCollision { .. })
    ));
    assert!(matches!(
        plan(&c, &w, DVec3::new(-3.0, 1.0, -2.0), m.put_ned, &mut rng(1)),
        Err(PlanError::OutOfBounds {
            which: Endpoint::Start,
            ..
        })
    ));
    // A goal under block 8: its approach point is inside the block.
    let under8 = DVec3::new(15.0, 10.0, -8.0);
    assert!(matches!(
        plan(&c, &w, m.home1_ned, under8, &mut rng(1)),
        Err(PlanError::ApproachBlocked { .. })
    ));
    // Goal 20 m up: the approach point would be above the ceiling.
    assert!(matches!(
        plan(
            &c,
            &w,
            m.home1_ned,
            DVec3::new(1.0, 1.0, -20.0),
            &mut rng(1)
        ),
        Err(PlanError::OutOfBounds {
            which: Endpoint::Approach,
            ..
        })
    ));
}

fn check_path(w: &World, c: &PlannerConfig, p: &Plan, start: DVec3, goal: DVec3) {
    assert_eq!(p.waypoints_ned.first(), Some(&start));
    assert_eq!(p.waypoints_ned.last(), Some(&goal));
    let n = p.waypoints_ned.len();
    assert!(n >= 3);
    assert_eq!(p.waypoints_ned[n - 2], goal - DOWN * c.approach_height_m);
    for s in p.waypoints_ned.windows(2) {
        assert!(
            w.is_segment_free(s[0], s[1], c.clearance_m),
            "{} -> {}",
            s[0],
            s[1]
        );
    }
    assert!(p.iterations <= c.max_iterations);
}

#[test]
fn every_planner_solves_every_paper_leg() {
    let w = World::paper_scene();
    for kind in PlannerKind::ALL {
        for shortcut in [false, true] {
            let c = PlannerConfig {
                kind,
                shortcut,
                ..PlannerConfig::default()
            };
            for (i, leg) in PaperMission::default().legs().iter().enumerate() {
                let p = plan(&c, &w, leg.start_ned, leg.goal_ned, &mut rng(i as u64))
                    .unwrap_or_else(|e| panic!("{kind} {} -> {}: {e}", leg.from, leg.to));
                check_path(&w, &c, &p, leg.start_ned, leg.goal_ned);
            }
        }
    }
}

#[test]
fn same_seed_gives_the_same_plan() {
    let w = World::paper_scene();
    let m = PaperMission::default();
    for kind in PlannerKind::ALL {
        let c = PlannerConfig {
            kind,
            shortcut: true,
            ..PlannerConfig::default()
        };
        let a = plan(&c, &w, m.home1_ned, m.take_ned, &mut rng(42)).expect("path");
        let b = plan(&c, &w, m.home1_ned, m.take_ned, &mut rng(42)).expect("path");
        assert_eq!(a, b, "{kind}");
    }
}

#[test]
fn enclosed_goal_gives_no_path_within_the_budget() {
    // A closed box of four walls plus a roof around the goal (the approach point is inside).
    let goal = DVec3::new(11.0, 11.0, -1.0);
    let wall = |name: &str, a: (f64, f64), b: (f64, f64)| {
        Obstacle::wall(
            name,
            DVec3::new(a.0, a.1, 0.0),
            DVec3::new(b.0, b.1, 0.0),
            8.0,
            0.3,
        )
        .expect("wall")
    };
    let roof = Obstacle::aabb(
        "roof",
        DVec3::new(7.0, 7.0, -8.3),
        DVec3::new(15.0, 15.0, -8.0),
    );
    let obstacles = vec![
        wall("s", (7.0, 7.0), (15.0, 7.0)),
        wall("n", (7.0, 15.0), (15.0, 15.0)),
        wall("w", (7.0, 7.0), (7.0, 15.0)),
        wall("e", (15.0, 7.0), (15.0, 15.0)),
        roof,
    ];
    let w = World::new(Bounds::default(), obstacles, vec![]).expect("world");
    for kind in PlannerKind::ALL {
        let c = PlannerConfig {
            kind,
            max_iterations: 3000,
            star_iterations: 500,
            ..PlannerConfig::default()
        };
        match plan(&c, &w, DVec3::new(2.0, 2.0, -1.0), goal, &mut rng(3)) {
            Err(PlanError::NoPath { iterations }) => assert_eq!(iterations, 3000, "{kind}"),
            other => panic!("{kind}: expected NoPath, got {other:?}"),
        }
    }
}

#[test]
fn start_in_the_goal_region_needs_no_sampling() {
    let w = World::default();
    let c = PlannerConfig::default();
    let goal = DVec3::new(5.0, 5.0, -1.0);
    let start = DVec3::new(6.0, 5.0, -5.0);
    for kind in PlannerKind::ALL {
        let c = PlannerConfig { kind, ..c.clone() };
        let p = plan(&c, &w, start, goal, &mut rng(0)).expect("path");
        if kind != PlannerKind::RrtStar {
            assert_eq!(p.iterations, 0, "{kind}");
            assert_eq!(
                p.waypoints_ned,
                vec![start, DVec3::new(5.0, 5.0, -6.0), goal]
            );
        }
    }
}
