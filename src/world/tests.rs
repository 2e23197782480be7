//! Tests of [`super`].

use super::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn one_box() -> World {
    // Box from altitude 2 to 6 m, x 4..6, y 4..6.
    let b = Obstacle::aabb("b", DVec3::new(4.0, 4.0, -6.0), DVec3::new(6.0, 6.0, -2.0));
    World::new(Bounds::default(), vec![b], vec![]).expect("valid world")
}

#[test]
fn default_bounds_are_the_report_cube_in_ned() {
    let w = World::default();
    assert!(w.in_bounds(DVec3::new(0.0, 0.0, -0.5)));
    assert!(w.in_bounds(DVec3::new(22.0, 22.0, -22.0)));
    assert!(!w.in_bounds(DVec3::new(5.0, 5.0, 0.5)), "below ground");
    assert!(
        !w.in_bounds(DVec3::new(5.0, 5.0, -22.5)),
        "above the ceiling"
    );
    assert!(!w.in_bounds(DVec3::new(-0.1, 5.0, -1.0)));
}

#[test]
fn clearance_sphere_must_clear_obstacles_and_ground() {
    let w = one_box();
    assert!(
        w.is_point_free(DVec3::new(5.0, 5.0, -6.5), 0.4),
        "0.5 m above the top"
    );
    assert!(
        !w.is_point_free(DVec3::new(5.0, 5.0, -6.3), 0.4),
        "0.3 m above the top"
    );
    assert!(!w.is_point_free(DVec3::new(5.0, 5.0, -4.0), 0.0), "inside");
    assert!(w.is_point_free(DVec3::new(1.0, 1.0, -0.5), 0.4));
    assert!(
        !w.is_point_free(DVec3::new(1.0, 1.0, -0.3), 0.4),
        "sphere touches the ground"
    );
    assert!(
        !w.is_point_free(DVec3::new(-1.0, 1.0, -3.0), 0.4),
        "out of bounds"
    );
}

#[test]
fn exact_segment_test_catches_what_check_line_misses() {
    // A thin wall (0.1 m) across x = 10.
    let wall = Obstacle::wall(
        "w",
        DVec3::new(10.0, 0.0, 0.0),
        DVec3::new(10.0, 22.0, 0.0),
        20.0,
        0.1,
    )
    .expect("valid wall");
    let w = World::new(Bounds::default(), vec![wall], vec![]).expect("world");
    let a = DVec3::new(5.0, 5.0, -5.0);
    let b = DVec3::new(15.0, 5.0, -5.0);
    // Samples at x = 5, 7.5, 10, ... would hit; 4 samples at x = 5, 8.33, 11.67, 15 miss.
    assert!(w.is_segment_free_sampled(a, b, 0.4, 4));
    assert!(!w.is_segment_free(a, b, 0.4));
    // Grazing the wall top: altitude 20.3 with clearance 0.4 touches, 20.5 clears.
    assert!(!w.is_segment_free(
        DVec3::new(5.0, 5.0, -20.3),
        DVec3::new(15.0, 5.0, -20.3),
        0.4
    ));
    assert!(w.is_segment_free(
        DVec3::new(5.0, 5.0, -20.5),
        DVec3::new(15.0, 5.0, -20.5),
        0.4
    ));
}

#[test]
fn segment_past_a_corner_uses_the_swept_sphere() {
    let w = one_box();
    // Diagonal passing the vertical edge at (6, 4): distance from the edge is d.
    let d = 0.5;
    let off = d / std::f64::consts::SQRT_2;
    let a = DVec3::new(6.0 + off - 3.0, 4.0 - off - 3.0, -4.0);
    let b = DVec3::new(6.0 + off + 3.0, 4.0 - off + 3.0, -4.0);
    assert!(w.is_segment_free(a, b, 0.45));
    assert!(!w.is_segment_free(a, b, 0.55));
}

#[test]
fn distance_to_nearest_counts_obstacles_and_ground() {
    let w = one_box();
    assert!((w.distance_to_nearest(DVec3::new(5.0, 5.0, -8.0)) - 2.0).abs() < 1e-9);
    assert!((w.distance_to_nearest(DVec3::new(1.0, 1.0, -1.5)) - 1.5).abs() < 1e-9);
    assert_eq!(w.distance_to_nearest(DVec3::new(5.0, 5.0, -4.0)), 0.0);
    assert!((World::default().distance_to_nearest(DVec3::new(3.0, 3.0, -7.0)) - 7.0).abs() < 1e-12);
}

#[test]
fn support_height_is_the_top_below_or_the_floor() {
    let w = one_box();
    assert_eq!(
        w.support_height_below(DVec3::new(5.0, 5.0, -10.0)),
        Some(-6.0)
    );
    assert_eq!(
        w.support_height_below(DVec3::new(1.0, 1.0, -10.0)),
        Some(0.0)
    );
    assert_eq!(
        w.support_height_below(DVec3::new(5.0, 5.0, -1.0)),
        Some(0.0),
        "under the block"
    );
    assert_eq!(w.support_height_below(DVec3::new(5.0, 5.0, 0.5)), None);
    let top = w
        .support_height_below(DVec3::new(5.0, 5.0, -6.0))
        .expect("some");
    assert!((top + 6.0).abs() < 1e-9);
}

#[test]
fn config_errors_name_the_field() {
    let e = Bounds::new(DVec3::ZERO, DVec3::new(1.0, 0.0, 1.0)).expect_err("flat");
    assert!(e.to_string().starts_with("bounds.min_ned.y"), "{e}");
    let bad = Obstacle::cylinder("pole", DVec3::new(3.0, 3.0, 0.0), -0.2, 4.0);
    let e = World::new(
        Bounds::default(),
        vec![one_box().obstacles()[0].clone(), bad],
        vec![],
    )
    .expect_err("negative radius");
    assert!(e.to_string().contains("obstacles[1].shape.radius_m"), "{e}");
    assert!(e.to_string().contains("pole"), "{e}");
    let flat = Obstacle::aabb("slab", DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0));
    let e = World::new(Bounds::default(), vec![flat], vec![]).expect_err("zero extent");
    assert!(
        e.to_string().contains("obstacles[0].shape.half_extents.z"),
        "{e}"
    );
}

fn random_world(n: usize, seed: u64) -> World {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let bounds = Bounds::default();
    let obstacles = (0..n)
        .map(|i| {
            let c = bounds.sample(&mut rng);
            match i % 3 {
                0 => Obstacle::cuboid(
                    format!("b{i}"),
                    c,
                    DVec3::new(
                        rng.random_range(0.05..0.8),
                        rng.random_range(0.05..0.8),
                        rng.random_range(0.05..0.8),
                    ),
                    0.0,
                ),
                1 => Obstacle::cuboid(
                    format!("r{i}"),
                    c,
                    DVec3::new(
                        rng.random_range(0.05..1.0),
                        0.05,
                        rng.random_range(0.1..0.8),
                    ),
                    rng.random_range(-3.0..3.0),
                ),
                _ => Obstacle {
                    name: format!("c{i}"),
                    shape: Shape::Cylinder {
                        radius_m: rng.random_range(0.05..0.6),
                        half_height_m: rng.random_range(0.1..1.0),
                    },
                    center_ned: c,
                    yaw_rad: 0.0,
                },
            }
        })
        .collect();
    World::new(bounds, obstacles, vec![]).expect("valid")
}

#[test]
fn bvh_answers_match_brute_force_on_hundreds_of_obstacles() {
    let w = random_world(300, 7);
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let brute_point = |p: DVec3, r: f64| {
        w.in_bounds(p)
            && -p.z > r
            && w.parts
                .iter()
                .all(|(pose, s)| s.as_dyn().distance_to_point(pose, p, true) > r)
    };
    let brute_segment = |a: DVec3, b: DVec3, r: f64| {
        let cap = Capsule::new(a, b, r);
        w.in_bounds(a)
            && w.in_bounds(b)
            && -a.z > r
            && -b.z > r
            && w.parts.iter().all(|(pose, s)| {
                !query::intersection_test(&Pose::IDENTITY, &cap, pose, s.as_dyn())
                    .expect("supported")
                    .intersecting
            })
    };
    let brute_distance = |p: DVec3| {
        w.parts
            .iter()
            .map(|(pose, s)| s.as_dyn().distance_to_point(pose, p, true))
            .fold((-p.z).max(0.0), f64::min)
    };
    let (mut free_points, mut free_segments) = (0, 0);
    for _ in 0..2000 {
        let p = w.bounds().sample(&mut rng);
        let r = rng.random_range(0.0..0.6);
        assert_eq!(w.is_point_free(p, r), brute_point(p, r), "point {p}");
        free_points += usize::from(brute_point(p, r));
        let q = p + DVec3::new(
            rng.random_range(-4.0..4.0),
            rng.random_range(-4.0..4.0),
            rng.random_range(-4.0..4.0),
        );
        assert_eq!(
            w.is_segment_free(p, q, r),
            brute_segment(p, q, r),
            "segment {p} {q}"
        );
        free_segments += usize::from(brute_segment(p, q, r));
        assert!((w.distance_to_nearest(p) - brute_distance(p)).abs() < 1e-9);
    }
    // The comparison must have seen both answers.
    assert!(free_points > 200 && free_points < 1900, "{free_points}");
    assert!(
        free_segments > 100 && free_segments < 1900,
        "{free_segments}"
    );
}

fn crossing_mover(speed: f64) -> World {
    // A 1 m cube sliding along +y through (10, y, -5) at `speed`, at y = 0 when t = 0.
    let m = MovingObstacle {
        name: "slider".into(),
        shape: Shape::Cuboid {
            half_extents: DVec3::splat(0.5),
        },
        motion: Motion::Linear {
            start_ned: DVec3::new(10.0, 0.0, -5.0),
            velocity_ned: DVec3::new(0.0, speed, 0.0),
        },
        yaw_rad: 0.0,
    };
    World::new(Bounds::default(), vec![], vec![m]).expect("world")
}

#[test]
fn timed_segment_sees_a_fast_mover_between_samples() {
    // The UAV crosses x = 10 at y = 11 at t = 1 s, exactly when the mover is there.
    let w = crossing_mover(11.0);
    let a = DVec3::new(5.0, 11.0, -5.0);
    let b = DVec3::new(15.0, 11.0, -5.0);
    assert!(!w.is_timed_segment_free(a, 0.0, b, 2.0, 0.3));
    // Sampling at 0, 0.5 s, 1.5 s, 2 s misses it.
    for t in [0.0, 0.5, 1.5, 2.0] {
        assert!(w.is_point_free_at(a.lerp(b, t / 2.0), 0.3, t));
    }
    // Crossing 3 s later, the mover is far away: free even though the paths cross.
    assert!(w.is_timed_segment_free(a, 3.0, b, 5.0, 0.3));
}

/// A 5 m circle at 0.9 rad/s (4.5 m/s), 6 m up.
fn circling() -> Motion {
    Motion::Circular {
        center_ned: DVec3::new(11.0, 11.0, -6.0),
        radius_m: 5.0,
        angular_speed_rad_s: 0.9,
        phase_rad: 0.0,
    }
}

/// Ping-pong along an L of 14 + 14 m at 3 m/s, 6 m up.
fn patrolling() -> Motion {
    Motion::Waypoints {
        points_ned: vec![
            DVec3::new(4.0, 4.0, -6.0),
            DVec3::new(18.0, 4.0, -6.0),
            DVec3::new(18.0, 18.0, -6.0),
        ],
        speed_m_s: 3.0,
        mode: WaypointMode::PingPong,
    }
}

#[test]
fn timed_segment_is_never_free_when_dense_sampling_collides() {
    let circler = MovingObstacle {
        name: "circler".into(),
        shape: Shape::Cylinder {
            radius_m: 0.6,
            half_height_m: 2.0,
        },
        motion: circling(),
        yaw_rad: 0.0,
    };
    let patrol = MovingObstacle {
        name: "patrol".into(),
        shape: Shape::Cuboid {
            half_extents: DVec3::new(0.4, 0.8, 1.0),
        },
        motion: patrolling(),
        yaw_rad: 0.3,
    };
    let w = World::new(Bounds::default(), vec![], vec![circler, patrol]).expect("world");
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut free, mut blocked) = (0, 0);
    for _ in 0..300 {
        let a = DVec3::new(
            rng.random_range(1.0..21.0),
            rng.random_range(1.0..21.0),
            rng.random_range(-9.0..-3.0),
        );
        let b = DVec3::new(
            rng.random_range(1.0..21.0),
            rng.random_range(1.0..21.0),
            rng.random_range(-9.0..-3.0),
        );
        let t0 = rng.random_range(0.0..20.0);
        let t1 = t0 + rng.random_range(0.5..6.0);
        let exact = w.is_timed_segment_free(a, t0, b, t1, 0.4);
        let sampled = (0..=2000).all(|k| {
            let f = k as f64 / 2000.0;
            w.is_point_free_at(a.lerp(b, f), 0.4, t0 + (t1 - t0) * f)
        });
        if exact {
            assert!(
                sampled,
                "timed test said free but a sample collides: {a} {t0} {b} {t1}"
            );
            free += 1;
        } else {
            blocked += 1;
        }
    }
    assert!(free > 30 && blocked > 30, "free {free} blocked {blocked}");
}

#[test]
fn a_movers_reach_bounds_how_far_it_gets() {
    let (circular, patrol) = (circling(), patrolling());
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for motion in [circular, patrol] {
        let mut tight = 0;
        for _ in 0..500 {
            let t = rng.random_range(0.0..60.0);
            let dt = rng.random_range(0.0..30.0);
            let reach = motion.reach_within_m(dt);
            let far = (0..=200)
                .map(|k| {
                    let tau = dt * k as f64 / 200.0;
                    motion.center_at(t + tau).distance(motion.center_at(t))
                })
                .fold(0.0, f64::max);
            assert!(
                far <= reach + 1e-9,
                "{motion:?}: {far} m in {dt} s > {reach}"
            );
            tight += usize::from(far > 0.8 * reach);
        }
        // A bound, not a guess: often nearly reached.
        assert!(
            tight > 100,
            "{motion:?}: reached 80 % of the bound {tight} times"
        );
    }
}

/// A crowded arena of side `side_m`: `n` boxes (some yawed), cylinders and thin walls.
fn crowded_world(n: usize, side_m: f64, seed: u64) -> World {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let bounds = Bounds::new(
        DVec3::new(0.0, 0.0, -side_m),
        DVec3::new(side_m, side_m, 0.0),
    )
    .expect("bounds");
    let obstacles = (0..n)
        .map(|i| {
            let c = bounds.sample(&mut rng);
            let yaw = if i % 2 == 0 {
                0.0
            } else {
                rng.random_range(-3.0..3.0)
            };
            match i % 4 {
                0 | 1 => Obstacle::cuboid(
                    format!("b{i}"),
                    c,
                    DVec3::new(
                        rng.random_range(0.2..2.5),
                        rng.random_range(0.2..2.5),
                        rng.random_range(0.2..2.5),
                    ),
                    yaw,
                ),
                2 => Obstacle {
                    name: format!("c{i}"),
                    shape: Shape::Cylinder {
                        radius_m: rng.random_range(0.1..1.0),
                        half_height_m: rng.random_range(0.5..side_m * 0.3),
                    },
                    center_ned: c,
                    yaw_rad: 0.0,
                },
                _ => Obstacle::cuboid(
                    format!("w{i}"),
                    c,
                    DVec3::new(rng.random_range(1.0..6.0), 0.1, rng.random_range(1.0..5.0)),
                    yaw,
                ),
            }
        })
        .collect();
    World::new(bounds, obstacles, vec![]).expect("valid")
}

#[test]
fn bvh_descent_answers_exactly_as_the_flat_broad_phase_in_crowded_worlds() {
    let (mut free, mut blocked) = (0, 0);
    for (n, side, seed) in [
        (100, 30.0, 1),
        (300, 40.0, 2),
        (1000, 50.0, 3),
        (1000, 25.0, 4),
    ] {
        let w = crowded_world(n, side, seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
        let brute = |a: DVec3, b: DVec3, r: f64| {
            let cap = Capsule::new(a, b, r);
            w.parts.iter().all(|(pose, s)| {
                !query::intersection_test(&Pose::IDENTITY, &cap, pose, s.as_dyn())
                    .expect("supported")
                    .intersecting
            })
        };
        for k in 0..3000 {
            let a = w.bounds().sample(&mut rng);
            // Short steps, planner-sized steps and shortcuts across the arena; some grazing
            // an obstacle (an end on the surface of an obstacle's box grown by the clearance).
            let r = if k % 7 == 0 {
                0.0
            } else {
                rng.random_range(0.05..0.6)
            };
            let b = match k % 4 {
                0 => {
                    a + DVec3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    )
                }
                1 => {
                    a + DVec3::new(
                        rng.random_range(-5.0..5.0),
                        rng.random_range(-5.0..5.0),
                        rng.random_range(-5.0..5.0),
                    )
                }
                2 => w.bounds().sample(&mut rng),
                _ => {
                    let o = &w.aabbs[rng.random_range(0..w.aabbs.len())];
                    let corner = DVec3::new(o.mins.x - r, o.maxs.y + r, o.mins.z - r);
                    // Axis-parallel pieces too (a zero direction component).
                    if rng.random::<f64>() < 0.5 {
                        DVec3::new(corner.x, corner.y, a.z)
                    } else {
                        corner
                    }
                }
            };
            let new = w.is_segment_free(a, b, r);
            assert_eq!(new, w.is_segment_free_flat(a, b, r), "n {n}: {a} {b} r {r}");
            let reference = w.in_bounds(a)
                && w.in_bounds(b)
                && -a.z > r
                && -b.z > r
                && if a == b {
                    w.is_point_free(a, r)
                } else {
                    brute(a, b, r)
                };
            // parry's GJK on a zero-radius capsule (a bare segment) can report a touch the
            // exact slab pre-test rules out, so the all-obstacles reference is for r > 0.
            if r > 0.0 {
                assert_eq!(new, reference, "n {n}: {a} {b} r {r}");
            }
            if new {
                free += 1;
            } else {
                blocked += 1;
            }
        }
    }
    // Both answers were seen often.
    assert!(
        free > 2000 && blocked > 2000,
        "free {free}, blocked {blocked}"
    );
}

#[test]
fn a_world_grown_by_obstacles_answers_as_one_built_whole() {
    let whole = crowded_world(400, 30.0, 8);
    let all = whole.obstacles().to_vec();
    let (base, extra) = all.split_at(300);
    let base = World::new(*whole.bounds(), base.to_vec(), vec![]).expect("base");
    let grown = base.with_obstacles(extra.to_vec()).expect("grown");
    assert_eq!(grown.obstacles(), whole.obstacles());
    let mut rng = ChaCha8Rng::seed_from_u64(81);
    let mut blocked = 0;
    for _ in 0..3000 {
        let a = whole.bounds().sample(&mut rng);
        let b = a + DVec3::new(
            rng.random_range(-6.0..6.0),
            rng.random_range(-6.0..6.0),
            rng.random_range(-6.0..6.0),
        );
        let r = rng.random_range(0.05..0.6);
        assert_eq!(grown.is_point_free(a, r), whole.is_point_free(a, r), "{a}");
        let free = whole.is_segment_free(a, b, r);
        assert_eq!(grown.is_segment_free(a, b, r), free, "{a} {b}");
        blocked += usize::from(!free);
        assert_eq!(grown.distance_to_nearest(a), whole.distance_to_nearest(a));
        assert_eq!(grown.support_height_below(a), whole.support_height_below(a));
    }
    assert!(blocked > 500, "{blocked}");
    // A bad extra obstacle is named by its index in the grown world.
    let bad = Obstacle::cuboid(
        "flat",
        DVec3::new(5.0, 5.0, -5.0),
        DVec3::new(1.0, 0.0, 1.0),
        0.0,
    );
    let e = base.with_obstacles(vec![bad]).expect_err("zero extent");
    assert!(e.to_string().contains("obstacles[300]"), "{e}");
}

#[test]
fn closed_form_narrow_phase_agrees_with_gjk_on_grazing_segments() {
    // Segments passing each obstacle at clearance ± δ for δ from 0.1 µm to 5 cm, beside its
    // faces, edges and (for poles) its curved side: where the closed forms decide (|δ| above
    // 10 µm) and where they leave it to GJK.
    let w = crowded_world(300, 40.0, 12);
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (mut free, mut blocked) = (0, 0);
    for k in 0..6000 {
        let i = rng.random_range(0..w.obstacles().len());
        let o = &w.obstacles()[i];
        let r = rng.random_range(0.1..0.6);
        let delta =
            [1e-7, 2e-6, 1.2e-5, 1e-4, 1e-2, 5e-2][k % 6] * if k % 2 == 0 { 1.0 } else { -1.0 };
        let (sn, cs) = o.yaw_rad.sin_cos();
        let world_of =
            |p: DVec3| o.center_ned + DVec3::new(cs * p.x - sn * p.y, sn * p.x + cs * p.y, p.z);
        let (a_local, b_local) = match o.shape {
            Shape::Cuboid { half_extents: h } => {
                // Along y beside the +x face (or past the +x/+z edge), over its whole depth.
                let z = if k % 3 == 0 {
                    h.z + r * 0.5
                } else {
                    rng.random_range(-h.z..h.z)
                };
                let x = if k % 3 == 0 {
                    h.x + (r * r - (r * 0.5) * (r * 0.5)).sqrt() + delta
                } else {
                    h.x + r + delta
                };
                (DVec3::new(x, -h.y - 2.0, z), DVec3::new(x, h.y + 2.0, z))
            }
            Shape::Cylinder {
                radius_m,
                half_height_m,
            } => {
                // Horizontal, tangent to the pole's side at its heights.
                let z = rng.random_range(-half_height_m..half_height_m);
                let x = radius_m + r + delta;
                (DVec3::new(x, -3.0, z), DVec3::new(x, 3.0, z))
            }
        };
        let (a, b) = (world_of(a_local), world_of(b_local));
        if !w.in_bounds(a) || !w.in_bounds(b) || -a.z <= r || -b.z <= r {
            continue;
        }
        let answer = w.is_segment_free(a, b, r);
        assert_eq!(
            answer,
            w.is_segment_free_flat(a, b, r),
            "{} δ {delta}: {a} {b} r {r}",
            o.name
        );
        if answer {
            free += 1;
        } else {
            blocked += 1;
        }
    }
    assert!(
        free > 500 && blocked > 1500,
        "free {free}, blocked {blocked}"
    );
}

#[test]
fn remembering_the_latest_blockers_never_changes_an_answer() {
    // Questions as a planner asks them, one memory carried through all of them: a walk of
    // short steps, fans of shortcuts from one point, and segments grazing an obstacle's box
    // grown by the clearance (where a remembered obstacle's box test decides).
    let (mut free, mut blocked, mut front_blocks) = (0, 0, 0);
    for (n, side, seed) in [(300, 40.0, 21), (1000, 50.0, 22)] {
        let w = crowded_world(n, side, seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 7);
        let mut memory = BlockerMemory::default();
        let mut a = w.bounds().sample(&mut rng);
        for k in 0..6000 {
            let r = rng.random_range(0.05..0.6);
            let b = match k % 3 {
                0 => {
                    a + DVec3::new(
                        rng.random_range(-5.0..5.0),
                        rng.random_range(-5.0..5.0),
                        rng.random_range(-5.0..5.0),
                    )
                }
                1 => w.bounds().sample(&mut rng),
                _ => {
                    let o = &w.aabbs[rng.random_range(0..w.aabbs.len())];
                    DVec3::new(o.mins.x - r, o.maxs.y + r, o.mins.z - r)
                }
            };
            let remembered = w.is_segment_free_remembering(a, b, r, &mut memory);
            assert_eq!(
                remembered,
                w.is_segment_free(a, b, r),
                "n {n}: {a} {b} r {r}"
            );
            if remembered {
                free += 1;
            } else {
                blocked += 1;
                // The front of the memory is an obstacle that blocks this very segment.
                let i = memory.recent()[0] as usize;
                let cap = Capsule::new(a, b, r);
                let (pose, s) = &w.parts[i];
                let touches = query::intersection_test(&Pose::IDENTITY, &cap, pose, s.as_dyn())
                    .expect("supported")
                    .intersecting;
                front_blocks += usize::from(touches);
            }
            // A new walk start now and then; else the walk goes on from free ends.
            if k % 50 == 0 || !w.is_point_free(b, 0.05) {
                a = w.bounds().sample(&mut rng);
            } else if remembered {
                a = b;
            }
        }
    }
    assert!(
        free > 2000 && blocked > 4000,
        "free {free}, blocked {blocked}"
    );
    // Out of bounds and into the ground are decided without an obstacle (the memory's
    // front is then an older blocker); every other blocked segment's front blocks it.
    assert!(front_blocks > blocked / 2, "{front_blocks} of {blocked}");
}
