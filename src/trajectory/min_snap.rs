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
mod tests;
