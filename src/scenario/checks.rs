//! The value checks every room of the validation shares, and the ranges they are grounded
//! in: each check names the file's key and the problem (a leaf module: it imports nothing of
//! the scenario but its error type).
//!
//! A range is grounded in physics (a quadrotor of 10 g to 100 kg, gravity of the Moon to
//! Jupiter) or in what the simulator can afford (10 h of simulated time, 10⁸ physics steps
//! per UAV, 10 km worlds): a value that would make a run's work or memory explode is refused
//! before anything is allocated or stepped. `scenarios/README.md` lists the same ranges beside
//! each key; the constants below are the single source.

use glam::DVec3;

use super::ScenarioError;
use crate::frames::enu_to_ned;
use crate::world::World;

pub(super) type Result<T> = std::result::Result<T, ScenarioError>;

pub(super) fn field<T>(path: impl Into<String>, problem: impl Into<String>) -> Result<T> {
    Err(ScenarioError::field(path, problem))
}

pub(super) fn positive(path: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        field(path, format!("must be > 0, got {v}"))
    }
}

pub(super) fn non_negative(path: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        field(path, format!("must be >= 0, got {v}"))
    }
}

pub(super) fn probability(path: &str, v: f64) -> Result<()> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        field(
            path,
            format!("is a probability and must be in [0, 1], got {v}"),
        )
    }
}

pub(super) fn finite3(path: &str, v: [f64; 3]) -> Result<DVec3> {
    let p = DVec3::from_array(v);
    if p.is_finite() {
        Ok(p)
    } else {
        field(path, format!("must be finite, got {v:?}"))
    }
}

/// Longest simulated time of a run, and of any duration key [s] (10 h: beyond any battery).
pub const MAX_TIME_S: f64 = 36_000.0;
/// Physics steps one UAV may integrate in a run, `time_limit_s × physics_rate_hz` (about 40 s
/// of wall time per UAV at 0.4 µs a step; the paper's mission is 4·10⁵).
pub const MAX_PHYSICS_STEPS: f64 = 1e8;
/// Lockstep ticks in a run, `time_limit_s / lockstep_s` (about 30 s of wall time at the
/// actors' 7 µs a tick; the paper's mission is 8000).
pub const MAX_TICKS: f64 = 4e6;
/// Largest coordinate or size in a world [m] (10 km: far beyond a quadrotor's range).
pub const MAX_WORLD_M: f64 = 10_000.0;
/// Fastest moving obstacle [m/s] (a fast car; ten times the UAVs' default speed limit).
pub const MAX_MOVER_SPEED_M_S: f64 = 100.0;
/// Largest number of static obstacles (each collision query visits every one).
pub const MAX_OBSTACLES: usize = 1000;
/// Largest number of moving obstacles.
pub const MAX_MOVERS: usize = 64;
/// Largest number of waypoints of one mover.
pub const MAX_MOVER_POINTS: usize = 1000;
/// Largest number of UAVs in a relay.
pub const MAX_UAVS: usize = 32;
/// Largest number of radio outages.
pub const MAX_OUTAGES: usize = 1000;

/// `lo ≤ v ≤ hi`.
pub(super) fn closed(path: &str, v: f64, lo: f64, hi: f64, unit: &str, why: &str) -> Result<()> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        field(
            path,
            format!("must be >= {lo} and <= {hi}{unit} ({why}), got {v}"),
        )
    }
}

/// `lo < v ≤ hi`.
pub(super) fn open_lo(path: &str, v: f64, lo: f64, hi: f64, unit: &str, why: &str) -> Result<()> {
    if v.is_finite() && v > lo && v <= hi {
        Ok(())
    } else {
        field(
            path,
            format!("must be > {lo} and <= {hi}{unit} ({why}), got {v}"),
        )
    }
}

/// A count `lo ≤ n ≤ hi`.
pub(super) fn count(path: &str, n: usize, lo: usize, hi: usize, why: &str) -> Result<()> {
    if (lo..=hi).contains(&n) {
        Ok(())
    } else {
        field(
            path,
            format!("must be >= {lo} and <= {hi} ({why}), got {n}"),
        )
    }
}

pub(super) fn coordinates(path: &str, v: &[f64]) -> Result<()> {
    for (k, x) in v.iter().enumerate() {
        if !(x.is_finite() && x.abs() <= MAX_WORLD_M) {
            return field(
                path,
                format!(
                    "element {k} must be within ±{MAX_WORLD_M} m (the largest world the planner samples), got {v:?}"
                ),
            );
        }
    }
    Ok(())
}

pub(super) fn size(path: &str, v: f64) -> Result<()> {
    open_lo(path, v, 0.0, MAX_WORLD_M, " m", "at most the largest world")
}

pub(super) const TIME_WHY: &str = "10 h of simulated time at most";

/// An ENU point from the file, converted to NED.
pub(super) fn point(path: &str, v: [f64; 3]) -> Result<DVec3> {
    finite3(path, v).map(enu_to_ned)
}

/// Checks that a point (NED) is a place a UAV centre can be: in bounds, above the ground by
/// the clearance, and the clearance sphere free of every static obstacle.
pub(super) fn check_free(world: &World, path: &str, p_ned: DVec3, clearance_m: f64) -> Result<()> {
    if world.is_point_free(p_ned, clearance_m) {
        return Ok(());
    }
    let enu = crate::frames::ned_to_enu(p_ned);
    if !world.in_bounds(p_ned) {
        let b = world.bounds();
        return field(
            path,
            format!(
                "{enu:?} (ENU) is out of bounds {:?}..{:?} (ENU)",
                crate::frames::ned_to_enu(b.min_ned).min(crate::frames::ned_to_enu(b.max_ned)),
                crate::frames::ned_to_enu(b.min_ned).max(crate::frames::ned_to_enu(b.max_ned)),
            ),
        );
    }
    if -p_ned.z <= clearance_m {
        return field(
            path,
            format!(
                "altitude {} m is not above the clearance {clearance_m} m (planner.clearance_m)",
                -p_ned.z
            ),
        );
    }
    // Name the obstacle: test each one alone.
    for o in world.obstacles() {
        let alone = World::new(*world.bounds(), vec![o.clone()], Vec::new());
        if let Ok(alone) = alone
            && !alone.is_point_free(p_ned, clearance_m)
        {
            return field(
                path,
                format!("inside obstacle \"{}\" (clearance {clearance_m} m)", o.name),
            );
        }
    }
    field(
        path,
        format!("{enu:?} (ENU) is not free (clearance {clearance_m} m)"),
    )
}
