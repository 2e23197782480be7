//! Minimum-snap trajectories through the waypoints (Mellinger & Kumar 2011, unconstrained
//! form with fixed segment times).
//!
//! With segment times fixed, the minimiser of `∫ ‖p⁽⁴⁾‖² dt` subject to passing the waypoints
//! and being at rest (zero velocity, acceleration, jerk) at both ends is piecewise degree 7
//! (Euler–Lagrange: `p⁽⁸⁾ = 0`) with derivatives 1‥6 continuous at every interior waypoint.
//! Those conditions give exactly `8n` linear equations for the `8n` coefficients of `n`
//! segments, solved per axis (one matrix, three right-hand sides, a dense LU). Coefficients
//! are in the normalised time of each segment, so the system depends only on the ratios
//! `Tᵢ/Tᵢ₊₁`: scaling every time by `k` leaves them unchanged and divides speed by `k` and
//! acceleration by `k²`, which is how the limits are met.
//!
//! Time allocation: proportional to segment length, then scaled up (never down) to respect
//! the limits, so a leg can last longer than asked.
//!
//! Unlike the septic law the curve leaves the straight segments, so it is sampled densely and
//! every pair of consecutive samples is checked with `is_segment_free` (piece ends are the
//! exact waypoints). Where it collides:
//! 1. the midpoints of the offending segments are inserted (which pulls the curve towards the
//!    checked polyline) and the problem solved again, at most `max_refinements` times;
//! 2. segments that still collide are then flown **straight with the septic law** (rest at
//!    both ends, exactly on the planner's segment), and the smooth runs between them are
//!    re-solved with rest at their ends; repeated until nothing collides. This is needed for
//!    waypoints on the bounds (the paper's homes sit on the 0 m faces of the cube): a curve
//!    through a corner always overshoots it a little, and refining only shrinks the overshoot.
//!
//! The result is an error ([`TrajectoryError::MinimumSnapCollision`]) only when the planner's
//! polyline itself is not free, i.e. when the septic law would collide as well.

use glam::DVec3;
use nalgebra::DMatrix;

use super::timing::{MotionLimits, peaks, split_durations, stretch_septic_durations};
use super::{Piece, TimeLaw, TimeSplit, Trajectory, TrajectoryError, check_waypoints};

/// Samples per piece used to find the peak speed and acceleration.
const PEAK_SAMPLES_PER_PIECE: usize = 256;
/// Safety margin on the time scaling, covering peaks that fall between samples.
const PEAK_MARGIN: f64 = 1.002;

/// Settings of the minimum-snap law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimumSnapOptions {
    /// Speed and acceleration bounds.
    pub limits: MotionLimits,
    /// Rounds of midpoint insertion before giving up.
    pub max_refinements: usize,
    /// Spacing of the collision-check samples along the curve [m].
    pub collision_sample_spacing_m: f64,
}

impl Default for MinimumSnapOptions {
    fn default() -> Self {
        Self {
            limits: MotionLimits::default(),
            max_refinements: 6,
            collision_sample_spacing_m: 0.05,
        }
    }
}

/// `k (k−1) … (k−m+1)`.
fn falling(k: usize, m: usize) -> f64 {
    (0..m).map(|i| (k - i) as f64).product()
}

/// Solves the minimum-snap system for fixed durations; returns one coefficient set per segment.
pub(super) fn solve_coefficients(
    waypoints: &[DVec3],
    durations_s: &[f64],
) -> Result<Vec<[DVec3; 8]>, TrajectoryError> {
    let n = waypoints.len() - 1;
    let size = 8 * n;
    let mut a = DMatrix::zeros(size, size);
    let mut b = DMatrix::zeros(size, 3);
    let mut row = 0;
    for i in 0..n {
        // p_i(0) = w_i, p_i(1) = w_{i+1}.
        a[(row, 8 * i)] = 1.0;
        b.row_mut(row).copy_from_slice(&waypoints[i].to_array());
        row += 1;
        a.view_mut((row, 8 * i), (1, 8)).fill(1.0);
        b.row_mut(row).copy_from_slice(&waypoints[i + 1].to_array());
        row += 1;
    }
    // At rest at both ends: derivatives 1..3 vanish.
    for m in 1..4 {
        a[(row, m)] = falling(m, m);
        row += 1;
        for k in m..8 {
            a[(row, 8 * (n - 1) + k)] = falling(k, m);
        }
        row += 1;
    }
    // Interior joints: d^m/dt^m continuous for m = 1..6. In normalised time
    // p_i^(m)(1)/T_i^m = p_{i+1}^(m)(0)/T_{i+1}^m; multiplied by T_i^m to keep rows O(1).
    for i in 0..n.saturating_sub(1) {
        let ratio = durations_s[i] / durations_s[i + 1];
        for m in 1..7 {
            for k in m..8 {
                a[(row, 8 * i + k)] = falling(k, m);
            }
            a[(row, 8 * (i + 1) + m)] = -ratio.powi(m as i32) * falling(m, m);
            row += 1;
        }
    }
    debug_assert_eq!(row, size);
    let singular = TrajectoryError::Singular {
        waypoints: waypoints.len(),
    };
    let x = solve_equilibrated(a, b).ok_or(singular)?.transpose(); // column j: unknown j
    let c = |j: usize| DVec3::new(x[(0, j)], x[(1, j)], x[(2, j)]);
    Ok((0..n)
        .map(|i| std::array::from_fn(|k| c(8 * i + k)))
        .collect())
}

/// Solves `A X = B` by nalgebra's LU (partial pivoting; a few hundred unknowns at most, ≈ 1 ms
/// for 40 segments) after scaling every row of `[A B]` to a largest `|A|` entry of 1, so that
/// the pivot test is relative to each row's own size (the continuity rows carry powers of
/// duration ratios and can differ by many orders of magnitude). `None` (singular for our
/// purposes) for a zero row or a pivot below `1e-12` or not finite.
fn solve_equilibrated(mut a: DMatrix<f64>, mut b: DMatrix<f64>) -> Option<DMatrix<f64>> {
    for (mut row_a, mut row_b) in a.row_iter_mut().zip(b.row_iter_mut()) {
        let max = row_a.iter().fold(0.0_f64, |acc, v| acc.max(v.abs()));
        if max.is_nan() || max <= 0.0 {
            return None;
        }
        row_a /= max;
        row_b /= max;
    }
    let lu = a.lu();
    if lu
        .u()
        .diagonal()
        .iter()
        .any(|p| p.is_nan() || p.abs() <= 1e-12)
    {
        return None;
    }
    lu.solve(&b)
}

pub(super) fn pieces_from(
    coeffs: &[[DVec3; 8]],
    durations_s: &[f64],
    start_time_s: f64,
) -> Vec<Piece> {
    let mut t = start_time_s;
    coeffs
        .iter()
        .zip(durations_s)
        .map(|(c, &d)| {
            let piece = Piece {
                start_time_s: t,
                duration_s: d,
                coeffs: *c,
            };
            t += d;
            piece
        })
        .collect()
}

/// Segments whose sampled curve is not free, each with the sample where the check failed.
/// Piece ends are taken as the exact waypoints (the polynomial's value there differs by
/// rounding, which matters for a waypoint on the bounds). Straight (septic) segments are the
/// planner's own segments and are checked once, whole.
fn colliding_segments(
    pieces: &[Piece],
    points: &[DVec3],
    straight: &[bool],
    spacing_m: f64,
    is_segment_free: &dyn Fn(DVec3, DVec3) -> bool,
) -> Vec<(usize, DVec3)> {
    debug_assert_eq!(pieces.len(), straight.len());
    let mut bad = Vec::new();
    for (index, piece) in pieces.iter().enumerate() {
        let (from, to) = (points[index], points[index + 1]);
        if straight[index] {
            if !is_segment_free(from, to) {
                bad.push((index, from));
            }
            continue;
        }
        // Arc length from a coarse sampling decides how dense the check must be.
        let coarse = 32;
        let arc: f64 = (0..coarse)
            .map(|i| {
                let a = piece.eval_tau(i as f64 / coarse as f64)[0];
                let b = piece.eval_tau((i + 1) as f64 / coarse as f64)[0];
                a.distance(b)
            })
            .sum();
        let samples = ((arc / spacing_m).ceil() as usize).clamp(8, 100_000);
        let mut previous = from;
        for i in 1..=samples {
            let current = if i == samples {
                to
            } else {
                piece.eval_tau(i as f64 / samples as f64)[0]
            };
            if !is_segment_free(previous, current) {
                bad.push((index, current));
                break;
            }
            previous = current;
        }
    }
    bad
}

/// Removes consecutive waypoints closer than 1 µm (a zero-length segment makes the system singular).
fn dedup(waypoints: &[DVec3]) -> Vec<DVec3> {
    let mut out: Vec<DVec3> = Vec::with_capacity(waypoints.len());
    for &w in waypoints {
        if out.last().is_none_or(|last| last.distance(w) > 1e-6) {
            out.push(w);
        }
    }
    out
}

impl Trajectory {
    /// Minimum snap through `waypoints` (NED) in `total_duration_s` (or longer, if the limits
    /// demand it) from `start_time_s`, with default refinement settings.
    pub fn minimum_snap(
        waypoints: &[DVec3],
        total_duration_s: f64,
        start_time_s: f64,
        limits: &MotionLimits,
        is_segment_free: &dyn Fn(DVec3, DVec3) -> bool,
    ) -> Result<Trajectory, TrajectoryError> {
        let options = MinimumSnapOptions {
            limits: *limits,
            ..MinimumSnapOptions::default()
        };
        Self::minimum_snap_with(
            waypoints,
            total_duration_s,
            start_time_s,
            &options,
            is_segment_free,
        )
    }

    /// Minimum snap with explicit options; see the module documentation.
    pub fn minimum_snap_with(
        waypoints: &[DVec3],
        total_duration_s: f64,
        start_time_s: f64,
        options: &MinimumSnapOptions,
        is_segment_free: &dyn Fn(DVec3, DVec3) -> bool,
    ) -> Result<Trajectory, TrajectoryError> {
        check_waypoints(waypoints)?;
        let limits = options.limits;
        if !(limits.max_speed_m_s > 0.0 && limits.max_acceleration_m_s2 > 0.0) {
            return Err(TrajectoryError::InvalidConfig {
                field: "limits",
                problem: format!("speed and acceleration limits must be > 0, got {limits:?}"),
            });
        }
        if options.collision_sample_spacing_m.is_nan() || options.collision_sample_spacing_m <= 0.0
        {
            return Err(TrajectoryError::InvalidConfig {
                field: "collision_sample_spacing_m",
                problem: format!("must be > 0, got {}", options.collision_sample_spacing_m),
            });
        }
        let mut points = dedup(waypoints);
        if points.len() < 2 {
            // All waypoints coincide: the leg is a hold.
            let mut t = Trajectory::hold(waypoints[0], start_time_s, total_duration_s.max(0.0));
            t.waypoints = waypoints.to_vec();
            t.law = TimeLaw::MinimumSnap;
            return Ok(t);
        }
        // Solves the hybrid trajectory through `points` and lists its colliding segments.
        let solve_and_check = |points: &[DVec3], straight: &[bool]| {
            let pieces = hybrid_pieces(points, straight, total_duration_s, start_time_s, &limits)?;
            let bad = colliding_segments(
                &pieces,
                points,
                straight,
                options.collision_sample_spacing_m,
                is_segment_free,
            );
            Ok::<_, TrajectoryError>((pieces, bad))
        };
        // Stage 1: midpoint refinement of the colliding segments.
        let mut straight = vec![false; points.len() - 1];
        let mut rounds = 0;
        loop {
            let (pieces, bad) = solve_and_check(&points, &straight)?;
            if bad.is_empty() {
                return Ok(finish(pieces, points, start_time_s, rounds, &straight));
            }
            if rounds == options.max_refinements {
                break;
            }
            rounds += 1;
            // Insert the midpoint of every offending segment (from the back, so indices hold).
            for &(segment, _) in bad.iter().rev() {
                let mid = 0.5 * (points[segment] + points[segment + 1]);
                points.insert(segment + 1, mid);
                straight.insert(segment + 1, false);
            }
        }
        // Stage 2: segments that still collide are flown straight, rest to rest (septic), and
        // the smooth runs between them are solved again with rest at their ends. Each pass
        // straightens at least one more segment, so this ends; all straight is the septic law,
        // which only fails if the polyline itself collides.
        loop {
            let (pieces, bad) = solve_and_check(&points, &straight)?;
            if bad.is_empty() {
                return Ok(finish(pieces, points, start_time_s, rounds, &straight));
            }
            let mut changed = false;
            for &(segment, _) in &bad {
                changed |= !straight[segment];
                straight[segment] = true;
            }
            if !changed {
                return Err(TrajectoryError::MinimumSnapCollision {
                    near: bad[0].1,
                    refinements: rounds,
                    waypoints: points.len(),
                });
            }
        }
    }
}

fn finish(
    pieces: Vec<Piece>,
    points: Vec<DVec3>,
    start_time_s: f64,
    rounds: usize,
    straight: &[bool],
) -> Trajectory {
    let mut t = Trajectory::from_pieces(pieces, points, start_time_s, TimeLaw::MinimumSnap);
    t.refinements = rounds;
    t.straight_segments = straight.iter().filter(|s| **s).count();
    t
}

/// Pieces for `points` where segments flagged `straight` use the septic law and every
/// maximal run of other segments is one minimum-snap curve at rest at both of its ends.
/// Time: `total_s` split by length, then each run (or straight segment) slowed down as a
/// whole to respect the limits.
fn hybrid_pieces(
    points: &[DVec3],
    straight: &[bool],
    total_s: f64,
    start_time_s: f64,
    limits: &MotionLimits,
) -> Result<Vec<Piece>, TrajectoryError> {
    let durations = split_durations(points, total_s, TimeSplit::ByLength)?;
    let mut pieces = Vec::with_capacity(straight.len());
    let mut t = start_time_s;
    let mut i = 0;
    while i < straight.len() {
        if straight[i] {
            let d = stretch_septic_durations(&points[i..i + 2], &durations[i..i + 1], limits);
            let leg = Trajectory::septic(&points[i..i + 2], &d, t)?;
            t = leg.end_time_s();
            pieces.extend_from_slice(leg.pieces());
            i += 1;
            continue;
        }
        let mut j = i;
        while j < straight.len() && !straight[j] {
            j += 1;
        }
        let run_points = &points[i..=j];
        let mut run_durations = durations[i..j].to_vec();
        let coeffs = solve_coefficients(run_points, &run_durations)?;
        let run = pieces_from(&coeffs, &run_durations, t);
        let (vmax, amax) = peaks(&run, PEAK_SAMPLES_PER_PIECE);
        let scale = (vmax / limits.max_speed_m_s).max((amax / limits.max_acceleration_m_s2).sqrt());
        let run = if scale > 1.0 {
            for d in &mut run_durations {
                *d *= scale * PEAK_MARGIN;
            }
            pieces_from(&coeffs, &run_durations, t)
        } else {
            run
        };
        t = run.last().map_or(t, Piece::end_time_s);
        pieces.extend(run);
        i = j;
    }
    Ok(pieces)
}

#[cfg(test)]
mod tests {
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
        let t =
            Trajectory::minimum_snap(&w, 40.0, 3.0, &MotionLimits::default(), &free).expect("snap");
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
        let t =
            Trajectory::minimum_snap_with(&w, 30.0, 0.0, &options, &pillar_free).expect("hybrid");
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
        let t = Trajectory::minimum_snap(&w, 30.0, 0.0, &MotionLimits::default(), &inside)
            .expect("hybrid");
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
        let t =
            Trajectory::minimum_snap(&w, 20.0, 0.0, &MotionLimits::default(), &free).expect("snap");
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
}
