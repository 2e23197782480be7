//! The value checks every section's validation shares: each names the file's key and the
//! problem (a leaf module: it imports nothing of the scenario but its error type).

use glam::DVec3;

use super::ScenarioError;
use crate::frames::enu_to_ned;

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

/// An ENU point from the file, converted to NED.
pub(super) fn point(path: &str, v: [f64; 3]) -> Result<DVec3> {
    finite3(path, v).map(enu_to_ned)
}
