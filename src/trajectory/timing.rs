//! Time allocation: splitting a leg's time over its segments, and motion limits.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::{Piece, TimeSplit, TrajectoryError, check_waypoints, septic};

/// Speed and acceleration bounds a reference must respect.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotionLimits {
    /// Largest speed [m/s].
    pub max_speed_m_s: f64,
    /// Largest acceleration norm [m/s²].
    pub max_acceleration_m_s2: f64,
}

impl Default for MotionLimits {
    fn default() -> Self {
        Self {
            max_speed_m_s: 3.0,
            max_acceleration_m_s2: 2.0,
        }
    }
}

/// Splits `total_s` over the segments of `waypoints`.
///
/// `ByLength` gives each segment a share proportional to its length (zero for a repeated
/// point); if every segment has zero length it falls back to the equal split, so the time is
/// spent holding. `Equal` is the report's split.
pub fn split_durations(
    waypoints: &[DVec3],
    total_s: f64,
    split: TimeSplit,
) -> Result<Vec<f64>, TrajectoryError> {
    check_waypoints(waypoints)?;
    if !(total_s.is_finite() && total_s > 0.0) {
        return Err(TrajectoryError::InvalidConfig {
            field: "total_time_s",
            problem: format!("the time to split must be finite and > 0, got {total_s}"),
        });
    }
    let n = waypoints.len() - 1;
    let lengths: Vec<f64> = waypoints.windows(2).map(|w| w[0].distance(w[1])).collect();
    let total_length: f64 = lengths.iter().sum();
    Ok(match split {
        TimeSplit::ByLength if total_length > 0.0 => {
            lengths.iter().map(|l| total_s * l / total_length).collect()
        }
        _ => vec![total_s / n as f64; n],
    })
}

/// Lengthens septic segments whose peak speed `(35/16) L/T` or peak acceleration
/// `7.513 L/T²` would exceed the limits. Never shortens a segment.
pub fn stretch_septic_durations(
    waypoints: &[DVec3],
    durations_s: &[f64],
    limits: &MotionLimits,
) -> Vec<f64> {
    let a_factor = septic::peak_acceleration_factor();
    waypoints
        .windows(2)
        .zip(durations_s)
        .map(|(w, &t)| {
            let length = w[0].distance(w[1]);
            let for_speed = septic::PEAK_SPEED_FACTOR * length / limits.max_speed_m_s;
            let for_accel = (a_factor * length / limits.max_acceleration_m_s2).sqrt();
            t.max(for_speed).max(for_accel)
        })
        .collect()
}

/// Largest speed and acceleration norm over `samples_per_piece + 1` samples of each piece.
pub(crate) fn peaks(pieces: &[Piece], samples_per_piece: usize) -> (f64, f64) {
    let n = samples_per_piece.max(1);
    let mut vmax = 0.0_f64;
    let mut amax = 0.0_f64;
    for piece in pieces {
        for i in 0..=n {
            let [_, v, a, _] = piece.eval_tau(i as f64 / n as f64);
            vmax = vmax.max(v.length());
            amax = amax.max(a.length());
        }
    }
    (vmax, amax)
}

#[cfg(test)]
mod tests {
    use super::super::Trajectory;
    use super::*;

    #[test]
    fn split_by_length_is_proportional_and_sums_to_total() {
        let w = [DVec3::ZERO, DVec3::X, DVec3::X * 4.0, DVec3::X * 4.0];
        let d = split_durations(&w, 12.0, TimeSplit::ByLength).expect("split");
        assert_eq!(d, vec![3.0, 9.0, 0.0]);
        let e = split_durations(&w, 12.0, TimeSplit::Equal).expect("split");
        assert_eq!(e, vec![4.0, 4.0, 4.0]);
        let same = [DVec3::ONE, DVec3::ONE];
        assert_eq!(
            split_durations(&same, 2.0, TimeSplit::ByLength).expect("split"),
            vec![2.0]
        );
        assert!(split_durations(&w, -1.0, TimeSplit::Equal).is_err());
        assert!(split_durations(&w, f64::NAN, TimeSplit::Equal).is_err());
    }

    #[test]
    fn stretched_septic_segments_respect_the_limits() {
        let w = [DVec3::ZERO, DVec3::X * 20.0, DVec3::new(20.0, 1.0, 0.0)];
        let limits = MotionLimits {
            max_speed_m_s: 2.0,
            max_acceleration_m_s2: 1.0,
        };
        let d = stretch_septic_durations(&w, &[1.0, 100.0], &limits);
        assert!(d[0] > 1.0);
        assert_eq!(d[1], 100.0, "a slow segment is not touched");
        let t = Trajectory::septic(&w, &d, 0.0).expect("septic");
        let (v, a) = t.peak_speed_and_acceleration(20_000);
        assert!(v <= 2.0 + 1e-9, "speed {v}");
        assert!(a <= 1.0 + 1e-9, "acceleration {a}");
        // One of the two limits is active.
        assert!((v - 2.0).abs() < 1e-6 || (a - 1.0).abs() < 1e-6, "{v} {a}");
    }
}
