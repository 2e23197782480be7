//! The course report's seventh-order rest-to-rest time law (section 2.3).
//!
//! On a segment from `p₀` to `p₁` of duration `T`, `p(t) = p₀ + (p₁ − p₀) s(τ)`, `τ = t/T`,
//! with `s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷`: the unique degree-7 polynomial with `s(0) = 0`,
//! `s(1) = 1` and zero velocity, acceleration and jerk at both ends. The report obtains it by
//! solving the 8×8 boundary-value system `A a = b` in MATLAB (its printed `A` has typos: the
//! first row lost its spaces, the second a column, and the jerk rows read `0 0 0 6 0 0 0 0` /
//! `0 0 0 6 24 60 120 210`); the unit test below builds the system correctly and solves it.
//!
//! Because the UAV stops at every waypoint and follows the straight segment exactly, the
//! septic trajectory is collision-free whenever the planner's segments are.

use glam::DVec3;

use super::{Piece, TimeLaw, Trajectory, TrajectoryError, check_waypoints};

/// Coefficients of `s(τ)` in powers of τ (index = power).
pub const SEPTIC_COEFFS: [f64; 8] = [0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0];

/// Peak of `s'(τ)` (at τ = 1/2): the peak speed of a segment is this times `L/T`.
pub const PEAK_SPEED_FACTOR: f64 = 35.0 / 16.0;

/// Peak of `|s''(τ)|` (at τ = (5 ∓ √5)/10, the roots of `s'''` inside (0,1)): the peak
/// acceleration of a segment is this times `L/T²`. ≈ 7.5132.
pub fn peak_acceleration_factor() -> f64 {
    let tau = (5.0 - 5.0_f64.sqrt()) / 10.0;
    septic_profile(tau)[2].abs()
}

/// `[s, s', s'', s''']` at `tau` (derivatives with respect to τ), for `tau` in [0, 1].
pub fn septic_profile(tau: f64) -> [f64; 4] {
    let t = tau.clamp(0.0, 1.0);
    let t2 = t * t;
    let t3 = t2 * t;
    [
        t2 * t2 * (35.0 + t * (-84.0 + t * (70.0 - 20.0 * t))),
        t3 * (140.0 + t * (-420.0 + t * (420.0 - 140.0 * t))),
        t2 * (420.0 + t * (-1680.0 + t * (2100.0 - 840.0 * t))),
        t * (840.0 + t * (-5040.0 + t * (8400.0 - 4200.0 * t))),
    ]
}

/// A hold (pause at rest) inserted when the trajectory reaches a waypoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hold {
    /// Index of the waypoint where the UAV waits.
    pub at_waypoint: usize,
    /// Length of the pause [s], ≥ 0.
    pub duration_s: f64,
}

/// Checks every straight segment with `is_segment_free`.
pub fn check_segments(
    waypoints: &[DVec3],
    is_segment_free: &dyn Fn(DVec3, DVec3) -> bool,
) -> Result<(), TrajectoryError> {
    for (segment, w) in waypoints.windows(2).enumerate() {
        if !is_segment_free(w[0], w[1]) {
            return Err(TrajectoryError::SegmentInCollision {
                segment,
                from: w[0],
                to: w[1],
            });
        }
    }
    Ok(())
}

/// The piece flying from `from` to `to` with the septic law.
fn septic_piece(from: DVec3, to: DVec3, start_time_s: f64, duration_s: f64) -> Piece {
    let delta = to - from;
    let mut coeffs = [DVec3::ZERO; 8];
    coeffs[0] = from;
    for (c, s) in coeffs.iter_mut().zip(SEPTIC_COEFFS).skip(4) {
        *c = delta * s;
    }
    Piece {
        start_time_s,
        duration_s,
        coeffs,
    }
}

impl Trajectory {
    /// The report's law through `waypoints` (NED), segment `i` lasting `durations_s[i]`,
    /// starting at `start_time_s`. A segment of zero length with a positive duration is a
    /// hold; a segment of zero length and zero duration is skipped.
    pub fn septic(
        waypoints: &[DVec3],
        durations_s: &[f64],
        start_time_s: f64,
    ) -> Result<Trajectory, TrajectoryError> {
        Self::septic_with_holds(waypoints, durations_s, &[], start_time_s)
    }

    /// As [`Trajectory::septic`], with pauses at the waypoints named in `holds` (the pause at
    /// a waypoint starts when the UAV arrives there).
    pub fn septic_with_holds(
        waypoints: &[DVec3],
        durations_s: &[f64],
        holds: &[Hold],
        start_time_s: f64,
    ) -> Result<Trajectory, TrajectoryError> {
        check_waypoints(waypoints)?;
        if durations_s.len() != waypoints.len() - 1 {
            return Err(TrajectoryError::DurationCount {
                expected: waypoints.len() - 1,
                got: durations_s.len(),
            });
        }
        if !start_time_s.is_finite() {
            return Err(TrajectoryError::InvalidConfig {
                field: "start_time_s",
                problem: format!("must be finite, got {start_time_s}"),
            });
        }
        for hold in holds {
            if hold.at_waypoint >= waypoints.len()
                || !(hold.duration_s >= 0.0 && hold.duration_s.is_finite())
            {
                return Err(TrajectoryError::InvalidConfig {
                    field: "holds",
                    problem: format!(
                        "hold {hold:?} must name one of the {} waypoints and last a finite time >= 0",
                        waypoints.len()
                    ),
                });
            }
        }
        let mut pieces = Vec::with_capacity(waypoints.len() + holds.len());
        let mut t = start_time_s;
        let push_holds = |index: usize, t: &mut f64, pieces: &mut Vec<Piece>| {
            for hold in holds
                .iter()
                .filter(|h| h.at_waypoint == index && h.duration_s > 0.0)
            {
                pieces.push(Piece::hold(waypoints[index], *t, hold.duration_s));
                *t += hold.duration_s;
            }
        };
        push_holds(0, &mut t, &mut pieces);
        for (segment, (w, &duration_s)) in waypoints.windows(2).zip(durations_s).enumerate() {
            if !(duration_s.is_finite() && duration_s >= 0.0) {
                return Err(TrajectoryError::InvalidDuration {
                    segment,
                    duration_s,
                    problem: "must be finite and >= 0",
                });
            }
            let length = w[0].distance(w[1]);
            if duration_s == 0.0 {
                if length > 0.0 {
                    return Err(TrajectoryError::InvalidDuration {
                        segment,
                        duration_s,
                        problem: "a segment of non-zero length needs a positive duration",
                    });
                }
            } else {
                pieces.push(septic_piece(w[0], w[1], t, duration_s));
                t += duration_s;
            }
            push_holds(segment + 1, &mut t, &mut pieces);
        }
        Ok(Trajectory::from_pieces(
            pieces,
            waypoints.to_vec(),
            start_time_s,
            TimeLaw::Septic,
        ))
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    use super::super::ReferenceSample;
    use super::*;

    /// `k (k−1) … (k−m+1)`: the factor of τ^(k−m) in the m-th derivative of τ^k.
    fn falling(k: usize, m: usize) -> f64 {
        (0..m).map(|i| (k - i) as f64).product()
    }

    #[test]
    fn closed_form_coefficients_solve_the_eight_by_eight_boundary_system() {
        // Rows: derivative m = 0..3 at τ = 0 and at τ = 1, unknowns a₀..a₇.
        let mut a = DMatrix::zeros(8, 8);
        let mut b = DVector::zeros(8);
        for m in 0..4 {
            // d^m/dτ^m τ^k at τ=0 is m! if k = m, else 0.
            a[(2 * m, m)] = falling(m, m);
            // at τ=1 it is k!/(k−m)! for k ≥ m.
            for k in m..8 {
                a[(2 * m + 1, k)] = falling(k, m);
            }
        }
        b[1] = 1.0; // s(1) = 1, everything else 0.
        let x = a.lu().solve(&b).expect("the system is regular");
        for (k, (got, want)) in x.iter().zip(SEPTIC_COEFFS).enumerate() {
            assert!(
                (got - want).abs() < 1e-9,
                "a{k}: solved {got}, closed form {want}"
            );
        }
    }

    #[test]
    fn septic_time_law_has_zero_velocity_acceleration_and_jerk_at_both_ends() {
        assert_eq!(septic_profile(0.0), [0.0, 0.0, 0.0, 0.0]);
        let end = septic_profile(1.0);
        assert!((end[0] - 1.0).abs() < 1e-12);
        for d in &end[1..] {
            assert!(d.abs() < 1e-9, "{end:?}");
        }
        let w = [DVec3::new(1.0, 2.0, -3.0), DVec3::new(4.0, -2.0, -8.0)];
        let t = Trajectory::septic(&w, &[7.0], 1.0).expect("septic");
        for time in [1.0, 8.0] {
            let [p, v, a, j] = t.pieces()[0].eval(time);
            assert!(p.distance(if time == 1.0 { w[0] } else { w[1] }) < 1e-12);
            assert!(
                v.length() < 1e-9 && a.length() < 1e-9 && j.length() < 1e-9,
                "{v} {a} {j}"
            );
        }
    }

    #[test]
    fn analytic_derivatives_match_finite_differences_of_the_position() {
        let w = [
            DVec3::ZERO,
            DVec3::new(3.0, -1.0, -4.0),
            DVec3::new(5.0, 2.0, -4.5),
        ];
        let t = Trajectory::septic(&w, &[2.5, 4.0], 0.0).expect("septic");
        let h = 1e-4;
        let pos = |s: f64| t.at(s).position_ned;
        for i in 1..60 {
            let s = 6.5 * i as f64 / 60.0;
            let r = t.at(s);
            let v_fd = (pos(s + h) - pos(s - h)) / (2.0 * h);
            let a_fd = (pos(s + h) - 2.0 * pos(s) + pos(s - h)) / (h * h);
            // The third difference needs a larger step: rounding grows like ε/h³.
            let hj = 2e-3;
            let j_fd = (pos(s + 2.0 * hj) - 2.0 * pos(s + hj) + 2.0 * pos(s - hj)
                - pos(s - 2.0 * hj))
                / (2.0 * hj * hj * hj);
            assert!(
                r.velocity_ned.distance(v_fd) < 1e-6,
                "v at {s}: {} vs {v_fd}",
                r.velocity_ned
            );
            assert!(r.acceleration_ned.distance(a_fd) < 1e-4, "a at {s}");
            assert!(
                r.jerk_ned.distance(j_fd) < 1e-3,
                "j at {s}: {} vs {j_fd}",
                r.jerk_ned
            );
        }
        // The profile's own derivatives too, in τ.
        for i in 1..50 {
            let tau = i as f64 / 50.0;
            let [_, d1, d2, d3] = septic_profile(tau);
            let s = |x: f64| septic_profile(x)[0];
            let hh = 1e-5;
            assert!((d1 - (s(tau + hh) - s(tau - hh)) / (2.0 * hh)).abs() < 1e-7);
            let d1f = |x: f64| septic_profile(x)[1];
            assert!((d2 - (d1f(tau + hh) - d1f(tau - hh)) / (2.0 * hh)).abs() < 1e-6);
            let d2f = |x: f64| septic_profile(x)[2];
            assert!((d3 - (d2f(tau + hh) - d2f(tau - hh)) / (2.0 * hh)).abs() < 1e-5);
        }
    }

    #[test]
    fn position_velocity_acceleration_and_jerk_are_continuous_at_joints() {
        let w = [
            DVec3::ZERO,
            DVec3::X * 5.0,
            DVec3::new(5.0, 5.0, -2.0),
            DVec3::new(0.0, 5.0, -2.0),
        ];
        let t = Trajectory::septic(&w, &[3.0, 4.0, 2.0], 0.0).expect("septic");
        for (k, joint) in [3.0, 7.0].into_iter().enumerate() {
            let before = t.at(joint - 1e-9);
            let after = t.at(joint + 1e-9);
            assert!(before.position_ned.distance(w[k + 1]) < 1e-6);
            assert!(after.position_ned.distance(w[k + 1]) < 1e-6);
            for r in [before, after] {
                // At a joint all derivatives are zero, so they are continuous.
                assert!(r.velocity_ned.length() < 1e-6);
                assert!(r.acceleration_ned.length() < 1e-4);
                assert!(r.jerk_ned.length() < 1e-2);
            }
        }
    }

    #[test]
    fn durations_and_holds_add_up() {
        let w = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let holds = [
            Hold {
                at_waypoint: 1,
                duration_s: 2.0,
            },
            Hold {
                at_waypoint: 2,
                duration_s: 3.0,
            },
        ];
        let t = Trajectory::septic_with_holds(&w, &[1.0, 1.5, 2.5], &holds, 10.0).expect("septic");
        assert!((t.duration_s() - 10.0).abs() < 1e-12);
        assert!((t.end_time_s() - 20.0).abs() < 1e-12);
        // During the first hold (t = 11..13) the UAV waits at waypoint 1.
        assert_eq!(t.at(12.0), ReferenceSample::hold(DVec3::X));
        // During the second (t = 14.5..17.5) at waypoint 2.
        assert_eq!(t.at(16.0), ReferenceSample::hold(DVec3::Y));
    }

    #[test]
    fn peak_speed_and_acceleration_factors_match_dense_sampling() {
        let mut vmax = 0.0_f64;
        let mut amax = 0.0_f64;
        for i in 0..=100_000 {
            let [_, v, a, _] = septic_profile(i as f64 / 100_000.0);
            vmax = vmax.max(v.abs());
            amax = amax.max(a.abs());
        }
        assert!((vmax - PEAK_SPEED_FACTOR).abs() < 1e-9);
        assert!((amax - peak_acceleration_factor()).abs() < 1e-7);
        assert!((peak_acceleration_factor() - 7.5132).abs() < 1e-4);
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let w = [DVec3::ZERO, DVec3::X];
        assert!(matches!(
            Trajectory::septic(&w[..1], &[], 0.0),
            Err(TrajectoryError::TooFewWaypoints { got: 1 })
        ));
        assert!(matches!(
            Trajectory::septic(&w, &[1.0, 2.0], 0.0),
            Err(TrajectoryError::DurationCount {
                expected: 1,
                got: 2
            })
        ));
        assert!(matches!(
            Trajectory::septic(&w, &[0.0], 0.0),
            Err(TrajectoryError::InvalidDuration { .. })
        ));
        assert!(matches!(
            Trajectory::septic(&w, &[-1.0], 0.0),
            Err(TrajectoryError::InvalidDuration { .. })
        ));
        let nan = [DVec3::ZERO, DVec3::new(f64::NAN, 0.0, 0.0)];
        assert!(matches!(
            Trajectory::septic(&nan, &[1.0], 0.0),
            Err(TrajectoryError::NonFiniteWaypoint { index: 1, .. })
        ));
        // Zero-length, zero-duration segments are skipped.
        let dup = [DVec3::ZERO, DVec3::ZERO, DVec3::X];
        let t = Trajectory::septic(&dup, &[0.0, 2.0], 0.0).expect("duplicate point is fine");
        assert_eq!(t.pieces().len(), 1);
    }
}
