//! Tests of [`super`].

use super::*;

fn free(_: DVec3, _: DVec3) -> bool {
    true
}

fn zigzag() -> Vec<DVec3> {
    vec![
        DVec3::ZERO,
        DVec3::new(5.0, 0.0, -2.0),
        DVec3::new(5.0, 6.0, -4.0),
        DVec3::new(10.0, 6.0, -4.0),
        DVec3::new(12.0, 1.0, -3.0),
    ]
}

#[test]
fn minimum_snap_passes_through_every_waypoint_and_rests_at_both_ends() {
    let w = zigzag();
    let t = Trajectory::minimum_snap(&w, 40.0, 3.0, &MotionLimits::default(), &free).expect("snap");
    assert_eq!(t.law(), TimeLaw::MinimumSnap);
    assert_eq!(t.refinements(), 0);
    for (piece, pair) in t.pieces().iter().zip(w.windows(2)) {
        assert!(piece.eval_tau(0.0)[0].distance(pair[0]) < 1e-9);
        assert!(piece.eval_tau(1.0)[0].distance(pair[1]) < 1e-9);
    }
    for end in [t.pieces()[0].eval_tau(0.0), t.pieces()[3].eval_tau(1.0)] {
        for d in &end[1..] {
            assert!(d.length() < 1e-8, "{end:?}");
        }
    }
    // Interior waypoints are flown through, not stopped at.
    let joint = t.pieces()[1].end_time_s();
    assert!(t.at(joint).velocity_ned.length() > 0.1);
}

#[test]
fn minimum_snap_is_continuous_in_velocity_acceleration_and_jerk_at_joints() {
    let t = Trajectory::minimum_snap(&zigzag(), 40.0, 0.0, &MotionLimits::default(), &free)
        .expect("snap");
    for pair in t.pieces().windows(2) {
        let left = pair[0].eval_tau(1.0);
        let right = pair[1].eval_tau(0.0);
        for m in 0..4 {
            let scale = left[m].length().max(1.0);
            assert!(
                left[m].distance(right[m]) < 1e-7 * scale,
                "derivative {m}: {} vs {}",
                left[m],
                right[m]
            );
        }
    }
}

#[test]
fn minimum_snap_derivatives_match_finite_differences() {
    let t = Trajectory::minimum_snap(&zigzag(), 40.0, 0.0, &MotionLimits::default(), &free)
        .expect("snap");
    let h = 1e-4;
    let pos = |s: f64| t.at(s).position_ned;
    for i in 1..80 {
        let s = t.end_time_s() * i as f64 / 80.0;
        let v_fd = (pos(s + h) - pos(s - h)) / (2.0 * h);
        let a_fd = (pos(s + h) - 2.0 * pos(s) + pos(s - h)) / (h * h);
        assert!(t.at(s).velocity_ned.distance(v_fd) < 1e-6);
        assert!(t.at(s).acceleration_ned.distance(a_fd) < 1e-4);
    }
}

#[test]
fn minimum_snap_slows_down_to_respect_the_limits() {
    let limits = MotionLimits {
        max_speed_m_s: 1.5,
        max_acceleration_m_s2: 0.8,
    };
    // 5 s for ~27 m would need > 5 m/s.
    let t = Trajectory::minimum_snap(&zigzag(), 5.0, 0.0, &limits, &free).expect("snap");
    assert!(t.duration_s() > 5.0);
    let (v, a) = t.peak_speed_and_acceleration(5000);
    assert!(v <= limits.max_speed_m_s, "speed {v}");
    assert!(a <= limits.max_acceleration_m_s2, "acceleration {a}");
    // The scaling is tight: one limit is within 1 % of active.
    let speed_active = v > 0.99 * limits.max_speed_m_s / PEAK_MARGIN;
    let accel_active = a > 0.99 * limits.max_acceleration_m_s2 / (PEAK_MARGIN * PEAK_MARGIN);
    assert!(speed_active || accel_active, "{v} {a}");
    // A slow leg is left alone.
    let slow = Trajectory::minimum_snap(&zigzag(), 200.0, 0.0, &limits, &free).expect("snap");
    assert!((slow.duration_s() - 200.0).abs() < 1e-9);
}

/// A vertical square pillar (infinite in z) just outside an L-shaped bend, 0.5 m from
/// the first leg, on the side where the smooth curve swings out (by 1.39 m unchecked).
fn pillar_free(a: DVec3, b: DVec3) -> bool {
    let (cx, cy, half) = (6.0, -1.5, 1.0);
    (0..=20).all(|i| {
        let p = a.lerp(b, i as f64 / 20.0);
        (p.x - cx).abs() > half || (p.y - cy).abs() > half
    })
}

#[test]
fn minimum_snap_refines_instead_of_cutting_a_corner_into_an_obstacle() {
    // Path east along y = 0, then a 90° turn north along x = 10; the pillar fills
    // x, y ∈ [5, 7] × [−2.5, −0.5]: the polyline clears it by 0.5 m, the smooth curve
    // through the three points would swing through it.
    let w = [
        DVec3::ZERO,
        DVec3::new(10.0, 0.0, 0.0),
        DVec3::new(10.0, 10.0, 0.0),
    ];
    assert!(
        w.windows(2).all(|s| pillar_free(s[0], s[1])),
        "the polyline itself is free"
    );
    let unchecked =
        Trajectory::minimum_snap(&w, 30.0, 0.0, &MotionLimits::default(), &free).expect("snap");
    let cuts = unchecked
        .sample_polyline(2000)
        .windows(2)
        .any(|s| !pillar_free(s[0], s[1]));
    assert!(
        cuts,
        "without the check the curve cuts the corner (else the test proves nothing)"
    );
    let t = Trajectory::minimum_snap(&w, 30.0, 0.0, &MotionLimits::default(), &pillar_free)
        .expect("refined");
    assert!(t.refinements() >= 1);
    assert!(t.waypoints().len() > 3);
    let line = t.sample_polyline(20_000);
    assert!(
        line.windows(2).all(|s| pillar_free(s[0], s[1])),
        "refined curve is free"
    );
    // Still passes through the original waypoints.
    for p in w {
        assert!(t.waypoints().iter().any(|q| q.distance(p) < 1e-12));
    }
}

#[test]
fn without_refinements_the_colliding_segment_is_flown_straight() {
    let w = [
        DVec3::ZERO,
        DVec3::new(10.0, 0.0, 0.0),
        DVec3::new(10.0, 10.0, 0.0),
    ];
    let options = MinimumSnapOptions {
        max_refinements: 0,
        ..MinimumSnapOptions::default()
    };
    let t = Trajectory::minimum_snap_with(&w, 30.0, 0.0, &options, &pillar_free).expect("hybrid");
    assert_eq!(t.refinements(), 0);
    assert_eq!(t.straight_segments(), 1);
    let line = t.sample_polyline(20_000);
    assert!(line.windows(2).all(|s| pillar_free(s[0], s[1])));
    // The straight segment stops at the corner.
    let corner = t.pieces()[0].end_time_s();
    assert!(t.at(corner).velocity_ned.length() < 1e-9);
}

#[test]
fn a_colliding_polyline_is_an_error() {
    let w = [DVec3::new(6.0, -4.0, 0.0), DVec3::new(6.0, 2.0, 0.0)];
    let err = Trajectory::minimum_snap(&w, 10.0, 0.0, &MotionLimits::default(), &pillar_free);
    assert!(
        matches!(err, Err(TrajectoryError::MinimumSnapCollision { .. })),
        "{err:?}"
    );
    let config = super::super::TrajectoryConfig::default();
    assert!(matches!(
        Trajectory::build(&config, &w, 10.0, 0.0, &pillar_free),
        Err(TrajectoryError::SegmentInCollision { segment: 0, .. })
    ));
}

#[test]
fn a_waypoint_on_the_boundary_is_reached_without_leaving_the_bounds() {
    // Bounds y >= 0; the path runs to the face y = 0 and then along it.
    let inside = |a: DVec3, b: DVec3| a.y >= 0.0 && b.y >= 0.0;
    let w = [
        DVec3::new(0.0, 5.0, 0.0),
        DVec3::new(5.0, 5.0, 0.0),
        DVec3::new(8.0, 0.0, 0.0),
        DVec3::new(8.0, 0.0, 5.0),
    ];
    let t =
        Trajectory::minimum_snap(&w, 30.0, 0.0, &MotionLimits::default(), &inside).expect("hybrid");
    // The check is sampled (consecutive samples 5 cm apart), so an excursion between two
    // samples near a rest point can escape it; it is bounded here at 1 µm.
    let min_y = t
        .sample_polyline(200_000)
        .iter()
        .fold(f64::INFINITY, |m, p| m.min(p.y));
    assert!(min_y >= -1e-6, "min y {min_y}");
    assert!(t.straight_segments() >= 1);
}

#[test]
fn repeated_waypoints_are_merged() {
    let w = [
        DVec3::ZERO,
        DVec3::ZERO,
        DVec3::X * 4.0,
        DVec3::X * 4.0,
        DVec3::new(4.0, 4.0, 0.0),
    ];
    let t = Trajectory::minimum_snap(&w, 20.0, 0.0, &MotionLimits::default(), &free).expect("snap");
    assert_eq!(t.pieces().len(), 2);
    let hold = Trajectory::minimum_snap(
        &[DVec3::ONE, DVec3::ONE],
        4.0,
        1.0,
        &MotionLimits::default(),
        &free,
    )
    .expect("hold");
    assert_eq!(hold.end_time_s(), 5.0);
    assert_eq!(hold.at(3.0).position_ned, DVec3::ONE);
}
