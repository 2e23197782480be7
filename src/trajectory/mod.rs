//! Time laws that turn a geometric path into position/velocity/acceleration/jerk references.
//!
//! OWNER: trajectory helper. [`ReferenceSample`] is the contract with `control`.

use glam::DVec3;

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
        Self { position_ned, ..Self::default() }
    }
}
