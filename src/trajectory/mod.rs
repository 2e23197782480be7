//! Time laws that turn a geometric path into position/velocity/acceleration/jerk references.
//!
//! [`ReferenceSample`] is what `control` consumes.
//!
//! Every trajectory is a chain of [`Piece`]s, each a seventh-order polynomial in the
//! normalised time `τ = (t − t₀)/T ∈ [0, 1]` with vector coefficients in the world NED frame.
//! Both laws fit that form:
//!
//! * [`TimeLaw::Septic`] — the course report's law (section 2.3): on every straight segment
//!   between two waypoints `p(τ) = pᵢ + (pᵢ₊₁ − pᵢ) s(τ)`, `s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷`,
//!   so the UAV stops (zero velocity, acceleration and jerk) at every waypoint and flies the
//!   planner's straight, collision-checked segments exactly. See [`septic`].
//! * [`TimeLaw::MinimumSnap`] — one degree-7 polynomial per segment, C⁶ at interior waypoints
//!   and at rest at both ends, so it does not stop at every RRT node; it cuts corners, which
//!   is why it is checked against the world, refined with midpoints, and where that is not
//!   enough flown straight (septic) on the offending segments. See [`min_snap`].
//!
//! Derivatives are analytic (Horner on the coefficients), never finite differences.
//! Yaw is always 0 here; the control module adds its own yaw law.
//!
//! Rooms: this file holds the configuration, the reference sample and the errors;
//! `piecewise` the [`Piece`] chain ([`Trajectory`]) and the route builder; [`septic`],
//! [`min_snap`] and [`timing`] the laws and the timing.

pub mod min_snap;
mod piecewise;
#[cfg(test)]
mod reference_tests;
pub mod septic;
pub mod timing;

use glam::DVec3;
use serde::{Deserialize, Serialize};

pub use min_snap::MinimumSnapOptions;
pub(crate) use piecewise::check_waypoints;
pub use piecewise::{LegTiming, Piece, Route, Trajectory};
pub use timing::{MotionLimits, split_durations};

/// One sample of a flight reference, in the world NED frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReferenceSample {
    /// Desired position [m].
    pub position_ned: DVec3,
    /// Desired velocity [m/s].
    pub velocity_ned: DVec3,
    /// Desired acceleration [m/s²].
    pub acceleration_ned: DVec3,
    /// Desired jerk [m/s³].
    pub jerk_ned: DVec3,
    /// Desired yaw ψ_d [rad].
    pub yaw_rad: f64,
    /// Desired yaw rate ψ̇_d [rad/s].
    pub yaw_rate_rad_s: f64,
    /// Desired yaw acceleration ψ̈_d [rad/s²].
    pub yaw_accel_rad_s2: f64,
}

impl ReferenceSample {
    /// A reference that holds `position_ned` at rest with zero yaw.
    pub fn hold(position_ned: DVec3) -> Self {
        Self {
            position_ned,
            ..Self::default()
        }
    }
}

/// Which time law turns waypoints into a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeLaw {
    /// The report's seventh-order rest-to-rest law per straight segment (stops at every waypoint).
    #[default]
    Septic,
    /// Minimum-snap piecewise polynomial through the waypoints, at rest only at both ends.
    MinimumSnap,
}

/// How a leg's (or a route's) time is shared among its segments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeSplit {
    /// Proportional to each segment's length (constant mean speed).
    ByLength,
    /// The same time for every segment: the report's split (1000 samples per segment over a
    /// `linspace(0, tempo)` time vector).
    #[default]
    Equal,
}

/// The `[trajectory]` section of a scenario: which law, how time is split, limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrajectoryConfig {
    /// Time law. Default: the report's septic law.
    pub law: TimeLaw,
    /// How time is split over segments. Default: equal, as in the report.
    pub split: TimeSplit,
    /// Time for one UAV's whole route (all legs and the pauses between them) [s].
    /// Default 180 s (report, test 1: "time of execution of each trajectory of 180 seconds").
    pub total_time_s: f64,
    /// Pause (hold at rest) at each leg junction, i.e. at take and put [s]. Default 5 s
    /// (the report: "a brief pause ... some seconds"; its exact value is not printed).
    pub pause_s: f64,
    /// Largest reference speed [m/s]; segments are slowed down (never sped up) to respect it.
    pub max_speed_m_s: f64,
    /// Largest reference acceleration norm [m/s²]; same treatment as the speed.
    pub max_acceleration_m_s2: f64,
    /// Minimum snap only: rounds of midpoint insertion before giving up on a colliding curve.
    pub max_refinements: usize,
    /// Minimum snap only: spacing of the samples whose consecutive pairs are checked for
    /// collisions [m].
    pub collision_sample_spacing_m: f64,
}

impl Default for TrajectoryConfig {
    fn default() -> Self {
        Self {
            law: TimeLaw::Septic,
            split: TimeSplit::Equal,
            total_time_s: 180.0,
            pause_s: 5.0,
            max_speed_m_s: 3.0,
            max_acceleration_m_s2: 2.0,
            max_refinements: 6,
            collision_sample_spacing_m: 0.05,
        }
    }
}

impl TrajectoryConfig {
    /// The motion limits of this configuration.
    pub fn limits(&self) -> MotionLimits {
        MotionLimits {
            max_speed_m_s: self.max_speed_m_s,
            max_acceleration_m_s2: self.max_acceleration_m_s2,
        }
    }

    /// The minimum-snap options of this configuration.
    pub fn minimum_snap_options(&self) -> MinimumSnapOptions {
        MinimumSnapOptions {
            limits: self.limits(),
            max_refinements: self.max_refinements,
            collision_sample_spacing_m: self.collision_sample_spacing_m,
        }
    }

    /// Checks every field; the error names the field (relative to `[trajectory]`).
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(TrajectoryError::InvalidConfig {
                    field,
                    problem: format!("must be a finite number > 0, got {v}"),
                })
            }
        };
        positive("total_time_s", self.total_time_s)?;
        positive("max_speed_m_s", self.max_speed_m_s)?;
        positive("max_acceleration_m_s2", self.max_acceleration_m_s2)?;
        positive(
            "collision_sample_spacing_m",
            self.collision_sample_spacing_m,
        )?;
        if !(self.pause_s.is_finite() && self.pause_s >= 0.0) {
            return Err(TrajectoryError::InvalidConfig {
                field: "pause_s",
                problem: format!("must be a finite number >= 0, got {}", self.pause_s),
            });
        }
        if self.max_refinements > 16 {
            return Err(TrajectoryError::InvalidConfig {
                field: "max_refinements",
                problem: format!(
                    "must be <= 16 (each round can double the waypoints), got {}",
                    self.max_refinements
                ),
            });
        }
        Ok(())
    }
}

/// Why a trajectory could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// Fewer than two waypoints were given.
    #[error("a trajectory needs at least 2 waypoints, got {got}")]
    TooFewWaypoints {
        /// Number of waypoints given.
        got: usize,
    },
    /// A waypoint has a NaN or infinite coordinate.
    #[error("waypoint {index} is not finite: {point:?}")]
    NonFiniteWaypoint {
        /// Index of the waypoint.
        index: usize,
        /// The offending point [m].
        point: DVec3,
    },
    /// The number of durations does not match the number of segments.
    #[error("expected {expected} segment durations, got {got}")]
    DurationCount {
        /// Segments (waypoints − 1).
        expected: usize,
        /// Durations given.
        got: usize,
    },
    /// A duration is negative, not finite, or zero on a segment of non-zero length.
    #[error("segment {segment}: duration {duration_s} s is invalid ({problem})")]
    InvalidDuration {
        /// Segment index.
        segment: usize,
        /// The duration [s].
        duration_s: f64,
        /// What is wrong.
        problem: &'static str,
    },
    /// A straight segment between waypoints is not free (septic law).
    #[error(
        "segment {segment} from {} to {} is not collision-free",
        crate::frames::enu_text(*from),
        crate::frames::enu_text(*to)
    )]
    SegmentInCollision {
        /// Segment index.
        segment: usize,
        /// Start of the segment (NED) [m].
        from: DVec3,
        /// End of the segment (NED) [m].
        to: DVec3,
    },
    /// The minimum-snap curve still collides with every offending segment flown straight:
    /// the waypoints' polyline itself is not free.
    #[error(
        "minimum-snap curve still collides near {} after {refinements} refinements ({waypoints} waypoints)",
        crate::frames::enu_text(*near)
    )]
    MinimumSnapCollision {
        /// A sample of the curve where the check failed (NED) [m].
        near: DVec3,
        /// Refinement rounds spent.
        refinements: usize,
        /// Waypoints in the last attempt.
        waypoints: usize,
    },
    /// The linear system of the minimum-snap problem was singular (degenerate input).
    #[error("minimum-snap system is singular ({waypoints} waypoints)")]
    Singular {
        /// Waypoints in the attempt.
        waypoints: usize,
    },
    /// Two trajectories to be chained do not meet.
    #[error("cannot append: gap of {gap_m} m between end and next start")]
    Discontinuous {
        /// Distance between the end of the first and the start of the second [m].
        gap_m: f64,
    },
    /// A configuration value is out of range.
    #[error("{field}: {problem}")]
    InvalidConfig {
        /// Field name inside `[trajectory]`.
        field: &'static str,
        /// What is wrong.
        problem: String,
    },
}
