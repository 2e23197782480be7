//! `[payload]`: its mass, the mass switch's reach, the lift-off climb and the pickup and drop
//! points (ENU in the file, NED out), each free for a UAV centre.

use glam::DVec3;
use serde::Deserialize;

use super::checks::{Result, check_free, closed, field, non_negative, open_lo, point, positive};
use crate::world::World;

/// `[payload]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct RawPayload {
    pub mass_kg: f64,
    pub pickup: [f64; 3],
    pub drop: [f64; 3],
    pub attach_radius_m: f64,
    pub lift_m: f64,
}

impl Default for RawPayload {
    fn default() -> Self {
        Self {
            mass_kg: 0.1,
            pickup: [17.0, 10.0, 14.5],
            drop: [10.0, 3.0, 12.5],
            attach_radius_m: 0.3,
            lift_m: 0.05,
        }
    }
}

/// The payload's two points, NED [m]; its other values the mission copies as they are.
pub(super) struct PayloadPoints {
    /// Where the first UAV takes it, NED [m].
    pub pickup_ned: DVec3,
    /// Where the last UAV puts it down, NED [m].
    pub drop_ned: DVec3,
}

/// Checks `[payload]` against the world (`clearance_m`: `planner.clearance_m`).
pub(super) fn payload(p: &RawPayload, world: &World, clearance_m: f64) -> Result<PayloadPoints> {
    positive("payload.mass_kg", p.mass_kg)?;
    closed(
        "payload.mass_kg",
        p.mass_kg,
        0.001,
        100.0,
        " kg",
        "a gram to what a 100 kg lifter carries",
    )?;
    positive("payload.attach_radius_m", p.attach_radius_m)?;
    open_lo(
        "payload.attach_radius_m",
        p.attach_radius_m,
        0.0,
        5.0,
        " m",
        "the mass switch's reach",
    )?;
    non_negative("payload.lift_m", p.lift_m)?;
    if p.lift_m > 1.0 {
        return field(
            "payload.lift_m",
            format!(
                "must be at most 1 m (a grip, not a sling), got {}",
                p.lift_m
            ),
        );
    }
    let points = PayloadPoints {
        pickup_ned: point("payload.pickup", p.pickup)?,
        drop_ned: point("payload.drop", p.drop)?,
    };
    check_free(world, "payload.pickup", points.pickup_ned, clearance_m)?;
    check_free(world, "payload.drop", points.drop_ned, clearance_m)?;
    Ok(points)
}
