//! Properties of the planners on random scenes (proptest).
//!
//! - Every returned path starts at the start, ends at the goal, descends vertically from the
//!   approach point, and every segment is free under the *exact* swept-sphere check at the
//!   configured clearance, whatever the planner and with or without shortcutting.
//! - Whatever the scene, `plan` answers with a path or a typed error consistent with the world
//!   queries, and `NoPath` never reports more iterations than the budget.
//! - A goal enclosed in a closed box gives `NoPath` after exactly the budget.

use glam::DVec3;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use skyrelay::plan::{PlanError, PlannerConfig, PlannerKind, plan};
use skyrelay::world::{Bounds, Obstacle, World};

/// Random obstacle: axis-aligned box, yawed box, vertical cylinder or thin wall.
fn obstacle() -> impl Strategy<Value = Obstacle> {
    let center =
        (1.0..21.0f64, 1.0..21.0f64, -20.0..-1.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z));
    let half = (0.2..3.0f64, 0.2..3.0f64, 0.2..4.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z));
    prop_oneof![
        (center.clone(), half.clone()).prop_map(|(c, h)| Obstacle::cuboid("box", c, h, 0.0)),
        (center.clone(), half, -3.2..3.2f64)
            .prop_map(|(c, h, yaw)| Obstacle::cuboid("yawed", c, h, yaw)),
        (center.clone(), 0.2..2.0f64, 1.0..15.0f64)
            .prop_map(|(c, r, height)| Obstacle::cylinder("pole", c, r, height)),
        (center, -3.2..3.2f64, 2.0..12.0f64, 2.0..16.0f64).prop_map(
            |(c, angle, length, height)| {
                let d = DVec3::new(angle.cos(), angle.sin(), 0.0) * (length * 0.5);
                Obstacle::wall("wall", c - d, c + d, height, 0.15).expect("valid wall")
            }
        ),
    ]
}

fn point() -> impl Strategy<Value = DVec3> {
    (0.0..22.0f64, 0.0..22.0f64, -16.0..-0.5f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn kind() -> impl Strategy<Value = PlannerKind> {
    prop_oneof![
        Just(PlannerKind::Rrt),
        Just(PlannerKind::RrtConnect),
        Just(PlannerKind::RrtStar)
    ]
}

fn config(kind: PlannerKind, shortcut: bool) -> PlannerConfig {
    PlannerConfig {
        kind,
        shortcut,
        max_iterations: 3000,
        star_iterations: 300,
        ..PlannerConfig::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn returned_paths_are_collision_free_and_join_start_to_goal(
        obstacles in prop::collection::vec(obstacle(), 0..25),
        start in point(),
        goal in point(),
        kind in kind(),
        shortcut in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let world = World::new(Bounds::default(), obstacles, vec![]).expect("valid scene");
        let c = config(kind, shortcut);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        match plan(&c, &world, start, goal, &mut rng) {
            Ok(p) => {
                let w = &p.waypoints_ned;
                prop_assert_eq!(w.first(), Some(&start));
                prop_assert_eq!(w.last(), Some(&goal));
                prop_assert!(w.len() >= 2);
                prop_assert_eq!(w[w.len() - 2], goal - DVec3::Z * c.approach_height_m);
                for s in w.windows(2) {
                    prop_assert!(s[0] != s[1], "repeated waypoint {}", s[0]);
                    prop_assert!(
                        world.is_segment_free(s[0], s[1], c.clearance_m),
                        "segment {} -> {} collides", s[0], s[1]
                    );
                }
                prop_assert!(p.iterations <= c.max_iterations);
            }
            Err(PlanError::StartInCollision { .. }) => {
                prop_assert!(!world.is_point_free(start, c.clearance_m));
            }
            Err(PlanError::GoalInCollision { .. }) => {
                prop_assert!(world.is_point_free(start, c.clearance_m));
                prop_assert!(!world.is_point_free(goal, c.clearance_m));
            }
            Err(PlanError::ApproachBlocked { approach_ned, goal_ned }) => {
                prop_assert_eq!(goal_ned, goal);
                prop_assert!(
                    !world.is_point_free(approach_ned, c.clearance_m)
                        || !world.is_segment_free(approach_ned, goal, c.clearance_m)
                );
            }
            Err(PlanError::NoPath { iterations }) => {
                prop_assert!(iterations <= c.max_iterations);
            }
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }

    #[test]
    fn an_open_world_always_gives_a_path(
        start in point(),
        goal in point(),
        kind in kind(),
        shortcut in any::<bool>(),
        seed in any::<u64>(),
    ) {
        // Keeps the property above honest: the Ok branch is reachable and taken.
        let world = World::default();
        let c = config(kind, shortcut);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let p = plan(&c, &world, start, goal, &mut rng);
        prop_assert!(p.is_ok(), "{p:?}");
    }

    #[test]
    fn an_enclosed_goal_gives_no_path_within_the_budget(
        center in (6.0..16.0f64, 6.0..16.0f64),
        half in (1.5..4.0f64, 1.5..4.0f64),
        height in 7.0..12.0f64,
        kind in kind(),
        seed in any::<u64>(),
    ) {
        // Four walls and a roof around a goal 1 m up in the middle; the roof is at least 7 m
        // up, so the approach point (6 m up) is free and only the cage blocks the way.
        let (cx, cy) = center;
        let (hx, hy) = half;
        let corner = |sx: f64, sy: f64| DVec3::new(cx + sx * hx, cy + sy * hy, 0.0);
        let wall = |a, b| Obstacle::wall("cage", a, b, height, 0.3).expect("valid wall");
        let roof = Obstacle::aabb(
            "roof",
            DVec3::new(cx - hx - 0.3, cy - hy - 0.3, -height - 0.3),
            DVec3::new(cx + hx + 0.3, cy + hy + 0.3, -height + 0.01),
        );
        let obstacles = vec![
            wall(corner(-1.0, -1.0), corner(1.0, -1.0)),
            wall(corner(1.0, -1.0), corner(1.0, 1.0)),
            wall(corner(1.0, 1.0), corner(-1.0, 1.0)),
            wall(corner(-1.0, 1.0), corner(-1.0, -1.0)),
            roof,
        ];
        let world = World::new(Bounds::default(), obstacles, vec![]).expect("valid scene");
        let goal = DVec3::new(cx, cy, -1.0);
        let start = DVec3::new(0.5, 0.5, -1.0);
        let c = PlannerConfig {
            kind,
            max_iterations: 1500,
            star_iterations: 200,
            ..PlannerConfig::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        match plan(&c, &world, start, goal, &mut rng) {
            Err(PlanError::NoPath { iterations }) => prop_assert_eq!(iterations, c.max_iterations),
            other => prop_assert!(false, "expected NoPath, got {other:?}"),
        }
    }
}
