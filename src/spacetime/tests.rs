use super::*;
use crate::trajectory::Trajectory;

use super::path::derivative_bound;
use crate::world::{Bounds, Motion, MovingObstacle, Shape, WaypointMode};

/// A 1 m box crossing the line y = 0 eastwards at 2 m/s, its centre on the line at t = 5 s,
/// at (5, ·, −5).
fn crossing_box() -> MovingObstacle {
    MovingObstacle {
        name: "crosser".into(),
        shape: Shape::Cuboid {
            half_extents: DVec3::splat(0.5),
        },
        motion: Motion::Linear {
            start_ned: DVec3::new(5.0, -10.0, -5.0),
            velocity_ned: DVec3::new(0.0, 2.0, 0.0),
        },
        yaw_rad: 0.0,
    }
}

fn world_with(moving: Vec<MovingObstacle>) -> World {
    World::new(Bounds::default(), Vec::new(), moving).expect("valid world")
}

const RADIUS_M: f64 = 0.2;
const MARGIN_M: f64 = 0.2;

#[test]
fn a_crossing_mover_conflicts_at_its_closed_form_time_and_place() {
    let world = world_with(vec![crossing_box()]);
    let st = SpaceTime::new(&world, MARGIN_M).without_statics();
    // The UAV flies north along y = 0 at 1 m/s: relative to the box it moves along
    // y = −2x and first touches the box grown by 0.4 m on its west face's rounded top,
    // y = 0.9 at x = −0.45: t = 4.55 s, UAV at x = 4.55 m.
    let c = st
        .segment_conflict(
            DVec3::new(0.0, 0.0, -5.0),
            0.0,
            DVec3::new(10.0, 0.0, -5.0),
            10.0,
            RADIUS_M,
        )
        .expect("the box crosses the UAV's way");
    assert_eq!(c.with, Occupant::Mover(0));
    assert!((c.time_s - 4.55).abs() < 1e-6, "time {}", c.time_s);
    assert!(c.position_ned.distance(DVec3::new(4.55, 0.0, -5.0)) < 1e-6);
    // Flown two seconds later, the UAV passes x = 5 at 7 s, long after the box (relative to
    // it the UAV moves along y = −2x − 4, which misses the box grown by 0.4 m).
    assert!(st.is_segment_free(
        DVec3::new(0.0, 0.0, -5.0),
        2.0,
        DVec3::new(10.0, 0.0, -5.0),
        12.0,
        RADIUS_M
    ));
}

#[test]
fn a_point_standing_in_a_movers_lane_is_free_again_when_it_has_passed() {
    let world = world_with(vec![crossing_box()]);
    let st = SpaceTime::new(&world, MARGIN_M).without_statics();
    let p = DVec3::new(5.0, 0.0, -5.0);
    // In conflict while the box's centre is within 0.9 m: t ∈ [4.55, 5.45].
    assert!(st.is_point_free_at(p, 4.54, RADIUS_M));
    assert!(!st.is_point_free_at(p, 4.56, RADIUS_M));
    assert!(!st.is_point_free_at(p, 5.44, RADIUS_M));
    assert!(st.is_point_free_at(p, 5.46, RADIUS_M));
    assert_eq!(st.earliest_free_s(p, 0.0, 1.0, 60.0, RADIUS_M), Some(0.0));
    let t = st
        .earliest_free_s(p, 4.0, 1.0, 60.0, RADIUS_M)
        .expect("free after the crossing");
    assert!((5.45..5.45 + 0.011).contains(&t), "earliest {t}");
    // Standing from 3.5 s for 1 s ends at 4.5 s, before the box arrives.
    assert_eq!(st.earliest_free_s(p, 3.5, 1.0, 60.0, RADIUS_M), Some(3.5));
    assert_eq!(st.earliest_free_s(p, 4.0, 1.0, 5.0, RADIUS_M), None);
}

/// A deterministic spread of motions: a line, a waypoint shuttle, a circle.
fn three_movers() -> Vec<MovingObstacle> {
    let cube = Shape::Cuboid {
        half_extents: DVec3::new(0.6, 0.4, 0.5),
    };
    let cylinder = Shape::Cylinder {
        radius_m: 0.5,
        half_height_m: 1.0,
    };
    vec![
        MovingObstacle {
            name: "line".into(),
            shape: cube,
            motion: Motion::Linear {
                start_ned: DVec3::new(2.0, 11.0, -6.0),
                velocity_ned: DVec3::new(1.5, -0.3, 0.0),
            },
            yaw_rad: 0.4,
        },
        MovingObstacle {
            name: "shuttle".into(),
            shape: cylinder,
            motion: Motion::Waypoints {
                points_ned: vec![DVec3::new(8.0, 4.0, -6.0), DVec3::new(8.0, 16.0, -6.0)],
                speed_m_s: 2.5,
                mode: WaypointMode::PingPong,
            },
            yaw_rad: 0.0,
        },
        MovingObstacle {
            name: "circle".into(),
            shape: cube,
            motion: Motion::Circular {
                center_ned: DVec3::new(14.0, 10.0, -6.0),
                radius_m: 3.0,
                angular_speed_rad_s: 0.8,
                phase_rad: 1.0,
            },
            yaw_rad: 0.0,
        },
    ]
}

/// The first time in `[t0, t1]` (sampled every `dt`) at which `clearance_gap(t) ≤ 0`.
fn first_sampled(t0: f64, t1: f64, dt: f64, gap: impl Fn(f64) -> f64) -> Option<f64> {
    let n = ((t1 - t0) / dt).ceil() as usize;
    (0..=n)
        .map(|k| (t0 + k as f64 * dt).min(t1))
        .find(|&t| gap(t) <= 0.0)
}

#[test]
fn timed_segments_agree_with_dense_sampling_against_every_motion_law() {
    let world = world_with(three_movers());
    let st = SpaceTime::new(&world, MARGIN_M).without_statics();
    let c = RADIUS_M + MARGIN_M;
    let (mut conflicts, mut frees) = (0, 0);
    for k in 0..120 {
        let f = k as f64;
        let a = DVec3::new(
            1.0 + (f * 1.7) % 18.0,
            1.0 + (f * 3.1) % 18.0,
            -6.0 + (f * 0.37) % 1.0,
        );
        let b = DVec3::new(1.0 + (f * 5.3) % 18.0, 1.0 + (f * 2.3) % 18.0, -6.3);
        let t0 = (f * 0.61) % 9.0;
        let t1 = t0 + 1.0 + (f * 0.9) % 6.0;
        let pos = |t: f64| a.lerp(b, (t - t0) / (t1 - t0));
        let gap = |t: f64| {
            (0..3)
                .map(|i| world.distance_to_mover_at(i, pos(t), t))
                .fold(f64::INFINITY, f64::min)
                - c
        };
        let sampled = first_sampled(t0, t1, 1e-3, gap);
        let answer = st.segment_conflict(a, t0, b, t1, RADIUS_M);
        match (sampled, answer) {
            (Some(ts), Some(conflict)) => {
                conflicts += 1;
                // Never later than the truth, and not much earlier: the circle's chords
                // stray by at most 1 cm, so the grown ball first touches at a true gap of at
                // most 2 cm.
                assert!(
                    conflict.time_s <= ts + 1e-6,
                    "case {k}: {} > {ts}",
                    conflict.time_s
                );
                assert!(
                    gap(conflict.time_s) <= 0.021,
                    "case {k}: gap {}",
                    gap(conflict.time_s)
                );
                assert!(conflict.position_ned.distance(pos(conflict.time_s)) < 1e-9);
            }
            (Some(ts), None) => panic!("case {k}: a false free, sampled conflict at {ts}"),
            (None, Some(conflict)) => {
                // Allowed only for a near miss within the chord tolerance.
                assert!(
                    gap(conflict.time_s) <= 0.021,
                    "case {k}: gap {}",
                    gap(conflict.time_s)
                );
                conflicts += 1;
            }
            (None, None) => frees += 1,
        }
    }
    assert!(
        conflicts >= 20 && frees >= 20,
        "{conflicts} conflicts, {frees} frees"
    );
}

/// Another UAV's committed flight: a septic rest-to-rest move east across the first UAV's
/// line, from (6, 0, −5) at 2 s to (6, 12, −5) at 8 s.
fn crossing_uav() -> Committed {
    let trajectory = Trajectory::septic(
        &[DVec3::new(6.0, 0.0, -5.0), DVec3::new(6.0, 12.0, -5.0)],
        &[6.0],
        0.0,
    )
    .expect("a straight septic");
    Committed {
        uav: 3,
        radius_m: 0.25,
        path: TimedPath::Trajectory {
            trajectory,
            start_s: 2.0,
        },
    }
}

#[test]
fn a_committed_trajectory_conflicts_where_dense_sampling_says() {
    let world = world_with(Vec::new());
    let other = crossing_uav();
    let st = SpaceTime::new(&world, MARGIN_M)
        .without_statics()
        .with_committed(vec![other.clone()]);
    let reach = RADIUS_M + 0.25 + MARGIN_M;
    let mut conflicts = 0;
    for k in 0..60 {
        // Flown north along y = 6 at 2 m/s, starting at different times: some meet the
        // other UAV at the crossing (6, 6) (it passes y = 6 at t = 5 s), some do not.
        let t0 = -3.0 + k as f64 * 0.1;
        let (a, b) = (DVec3::new(0.0, 6.0, -5.0), DVec3::new(12.0, 6.0, -5.0));
        let pos = |t: f64| a.lerp(b, (t - t0) / 6.0);
        let gap = |t: f64| pos(t).distance(other.path.at(t)) - reach;
        let sampled = first_sampled(t0, t0 + 6.0, 1e-3, gap);
        let answer = st.segment_conflict(a, t0, b, t0 + 6.0, RADIUS_M);
        match (sampled, answer) {
            (Some(ts), Some(c)) => {
                conflicts += 1;
                assert_eq!(c.with, Occupant::Uav(3));
                // Their chords stray by at most 1 cm, so the first touch of the grown
                // spheres comes at a true gap of at most 2 cm.
                assert!(c.time_s <= ts + 1e-6 && gap(c.time_s) <= 0.021, "case {k}");
            }
            (Some(ts), None) => panic!("case {k}: a false free, sampled conflict at {ts}"),
            (None, Some(c)) => assert!(gap(c.time_s) <= 0.021, "case {k}"),
            (None, None) => {}
        }
    }
    assert!((3..30).contains(&conflicts), "{conflicts} of 60 meet");
}

#[test]
fn a_trajectory_is_checked_over_its_duration_against_movers_and_uavs() {
    let world = world_with(vec![crossing_box()]);
    let st = SpaceTime::new(&world, MARGIN_M).without_statics();
    // Standing in the box's lane from t = 0 for 10 s: the box arrives at 4.55 s.
    let stand = Trajectory::hold(DVec3::new(5.0, 0.0, -5.0), 0.0, 10.0);
    let c = st
        .trajectory_conflict(&stand, 0.0, RADIUS_M)
        .expect("swept");
    assert!((c.time_s - 4.55).abs() < 1e-6, "{}", c.time_s);
    // The same stand from world time 6 s is after the box.
    assert!(st.trajectory_conflict(&stand, 6.0, RADIUS_M).is_none());
    // A septic leg through the lane, sampled densely, agrees with the query.
    let leg = Trajectory::septic(
        &[DVec3::new(5.0, -3.0, -5.0), DVec3::new(5.0, 3.0, -5.0)],
        &[4.0],
        0.0,
    )
    .expect("septic");
    for start in [0.0, 1.0, 2.0, 2.5, 3.0, 3.5, 4.0, 6.0] {
        let gap = |t: f64| {
            world.distance_to_mover_at(0, leg.at(t - start).position_ned, t) - RADIUS_M - MARGIN_M
        };
        let sampled = first_sampled(start, start + 4.0, 1e-3, gap);
        let answer = st.trajectory_conflict(&leg, start, RADIUS_M);
        match (sampled, answer) {
            (Some(ts), Some(c)) => assert!(c.time_s <= ts + 1e-6 && gap(c.time_s) <= 0.025),
            (Some(ts), None) => panic!("start {start}: a false free at {ts}"),
            (None, Some(c)) => assert!(gap(c.time_s) <= 0.025, "start {start}"),
            (None, None) => {}
        }
    }
    // The other UAV's committed trajectory is seen too.
    let st = SpaceTime::new(&world, MARGIN_M)
        .without_statics()
        .with_committed(vec![crossing_uav()]);
    let stand = Trajectory::hold(DVec3::new(6.0, 6.0, -5.0), 0.0, 10.0);
    let c = st
        .trajectory_conflict(&stand, 0.0, RADIUS_M)
        .expect("the UAV passes");
    assert_eq!(c.with, Occupant::Uav(3));
}

#[test]
fn chords_of_a_trajectory_stay_within_their_error_of_it() {
    let traj = Trajectory::septic(
        &[
            DVec3::new(1.0, 1.0, -2.0),
            DVec3::new(6.0, 3.0, -8.0),
            DVec3::new(9.0, 12.0, -4.0),
        ],
        &[3.0, 5.0],
        0.0,
    )
    .expect("septic");
    let path = TimedPath::Trajectory {
        trajectory: traj.clone(),
        start_s: 10.0,
    };
    let chords = path.chords(9.0, 19.5);
    assert!(
        (chords[0].t0_s - 9.0).abs() < 1e-12
            && (chords.last().expect("some").t1_s - 19.5).abs() < 1e-12
    );
    for c in &chords {
        assert!(
            c.err_m <= TRAJECTORY_CHORD_TOLERANCE_M + 1e-12,
            "{}",
            c.err_m
        );
        for k in 0..=50 {
            let t = c.t0_s + (c.t1_s - c.t0_s) * k as f64 / 50.0;
            let truth = traj.at(t - 10.0).position_ned;
            assert!(truth.distance(c.at(t)) <= c.err_m + 1e-12, "at {t}");
        }
    }
    for w in chords.windows(2) {
        assert_eq!(w[0].t1_s, w[1].t0_s);
    }
}

#[test]
fn the_bernstein_bound_holds_and_is_within_twice_the_true_peak() {
    let traj =
        Trajectory::septic(&[DVec3::ZERO, DVec3::new(3.0, 4.0, 0.0)], &[2.0], 0.0).expect("septic");
    let piece = traj.pieces()[0];
    for order in [1, 2] {
        let peak = (0..=2000)
            .map(|k| piece.eval(2.0 * k as f64 / 2000.0)[order].length())
            .fold(0.0, f64::max);
        let bound = derivative_bound(&piece, order);
        assert!(bound >= peak, "order {order}: {bound} < {peak}");
        assert!(
            bound <= 1.5 * peak,
            "order {order}: {bound} loose against {peak}"
        );
    }
}

#[test]
fn sampled_intents_are_lines_between_samples_and_rest_after() {
    let path = TimedPath::Samples {
        start_s: 1.0,
        step_s: 0.5,
        points_ned: vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0)],
    };
    assert_eq!(path.at(0.0), DVec3::ZERO);
    assert!(path.at(1.25).distance(DVec3::new(0.5, 0.0, 0.0)) < 1e-12);
    assert_eq!(path.at(9.0), DVec3::new(1.0, 1.0, 0.0));
    assert!((path.max_speed_m_s() - 2.0).abs() < 1e-12);
    let chords = path.chords(0.0, 3.0);
    let cuts: Vec<f64> = chords.iter().map(|c| c.t0_s).collect();
    assert_eq!(cuts, vec![0.0, 1.0, 1.5, 2.0]);
    // Standing where the samples end conflicts from the time it gets there.
    let world = world_with(Vec::new());
    let st = SpaceTime::new(&world, MARGIN_M)
        .without_statics()
        .with_committed(vec![Committed {
            uav: 1,
            radius_m: RADIUS_M,
            path,
        }]);
    let p = DVec3::new(1.0, 3.0, 0.0);
    // Reach 0.6 m: standing at y = 3 the other UAV never comes within it; at y = 1.5 it
    // does when y(t) ≥ 0.9 on its last line (1, 0) → (1, 1) over [1.5, 2]: t = 1.95 s.
    assert!(st.segment_conflict(p, 0.0, p, 5.0, RADIUS_M).is_none());
    let q = DVec3::new(1.0, 1.5, 0.0);
    let c = st
        .segment_conflict(q, 0.0, q, 5.0, RADIUS_M)
        .expect("it arrives");
    assert!((c.time_s - 1.95).abs() < 1e-9, "{}", c.time_s);
}

#[test]
fn static_obstacles_count_unless_left_out() {
    let world = World::new(
        Bounds::default(),
        vec![crate::world::Obstacle::aabb(
            "block",
            DVec3::new(4.0, 4.0, -10.0),
            DVec3::new(6.0, 6.0, 0.0),
        )],
        Vec::new(),
    )
    .expect("world");
    let (a, b) = (DVec3::new(2.0, 5.0, -5.0), DVec3::new(8.0, 5.0, -5.0));
    let c = SpaceTime::new(&world, MARGIN_M)
        .segment_conflict(a, 0.0, b, 6.0, RADIUS_M)
        .expect("through the block");
    assert_eq!(c.with, Occupant::Static);
    assert!(
        SpaceTime::new(&world, MARGIN_M)
            .without_statics()
            .is_segment_free(a, 0.0, b, 6.0, RADIUS_M)
    );
    assert_eq!(
        SpaceTime::new(&world, MARGIN_M).earliest_free_s(
            DVec3::new(5.0, 5.0, -5.0),
            0.0,
            1.0,
            10.0,
            RADIUS_M
        ),
        None
    );
}
