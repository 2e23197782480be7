//! Frame conventions, stated once.
//!
//! * **World frame inside the core: NED** (x north, y east, z down), metres. Gravity is
//!   `+g e3`. Attitude is roll–pitch–yaw `η = (φ, θ, ψ)` with the ZYX convention
//!   `R_b = Rz(ψ) Ry(θ) Rx(φ)`, body frame forward–right–down.
//! * **Scenario files: ENU** (x east, y north, z up), metres, as the course report prints
//!   its mission points (`take = [17, 10, 14.5]`). [`enu_to_ned`] is applied once, when a
//!   scenario is validated; [`ned_to_enu`] when a result is shown to a person.

use glam::DVec3;

/// Unit vector `e3` of the NED frame: straight down.
pub const DOWN: DVec3 = DVec3::Z;

/// Converts a point or vector from ENU (x east, y north, z up) to NED (x north, y east, z down).
pub fn enu_to_ned(v_enu: DVec3) -> DVec3 {
    DVec3::new(v_enu.y, v_enu.x, -v_enu.z)
}

/// Converts a point or vector from NED to ENU. The map is its own inverse.
pub fn ned_to_enu(v_ned: DVec3) -> DVec3 {
    DVec3::new(v_ned.y, v_ned.x, -v_ned.z)
}

/// A NED point written for a person, in the scenario files' frame: `ENU [x, y, z]` with
/// centimetre precision (errors and reports never show NED coordinates).
pub fn enu_text(p_ned: DVec3) -> String {
    let e = ned_to_enu(p_ned);
    format!("ENU [{:.2}, {:.2}, {:.2}]", e.x, e.y, e.z)
}

/// Altitude above the ground plane `z_ned = 0` [m] (positive up).
pub fn altitude_m(p_ned: DVec3) -> f64 {
    -p_ned.z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enu_ned_round_trip_is_identity() {
        let p = DVec3::new(17.0, 10.0, 14.5);
        assert_eq!(ned_to_enu(enu_to_ned(p)), p);
        assert_eq!(enu_to_ned(p), DVec3::new(10.0, 17.0, -14.5));
    }

    #[test]
    fn up_in_enu_is_minus_down_in_ned() {
        assert_eq!(enu_to_ned(DVec3::Z), -DOWN);
        assert_eq!(altitude_m(enu_to_ned(DVec3::new(0.0, 0.0, 3.0))), 3.0);
    }
}
