//! The one place where NED data becomes what the viewer shows.
//!
//! Display frame: **ENU** (x east, y north, z up), the frame of the scenario files and of the
//! report's figures, so "up" is up in the viewer (`world` carries
//! `ViewCoordinates::RIGHT_HAND_Z_UP`). Bodies are drawn forward-left-up.

use glam::{DMat3, DQuat};
use skyrelay::DVec3;
use skyrelay::frames::ned_to_enu;

/// A world NED point as an ENU `[f32; 3]` for Rerun.
pub(crate) fn enu(p_ned: DVec3) -> [f32; 3] {
    let p = ned_to_enu(p_ned);
    [p.x as f32, p.y as f32, p.z as f32]
}

/// A world NED vector as ENU `f64`s, for plots (same map as [`enu`]).
pub(crate) fn enu_f64(v_ned: DVec3) -> [f64; 3] {
    ned_to_enu(v_ned).to_array()
}

/// Half extents given along NED body axes (x forward/north, y east, z down), as half extents
/// along the drawn forward-left-up axes: the magnitudes do not change, only the signs would.
pub(crate) fn half_extents(h_ned: DVec3) -> [f32; 3] {
    let h = h_ned.abs();
    [h.x as f32, h.y as f32, h.z as f32]
}

/// `R_world_from_body` for ZYX roll-pitch-yaw, `R = Rz(ψ) Ry(θ) Rx(φ)` (NED, body FRD).
pub(crate) fn rotation_ned_from_frd(rpy_rad: DVec3) -> DMat3 {
    DMat3::from_rotation_z(rpy_rad.z)
        * DMat3::from_rotation_y(rpy_rad.y)
        * DMat3::from_rotation_x(rpy_rad.x)
}

/// ENU-from-NED as a matrix: it swaps x and y and flips z (a proper rotation, det +1).
const ENU_FROM_NED: DMat3 = DMat3::from_cols_array(&[0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0]);

/// FRD-from-FLU (and back): flips y and z.
const FRD_FROM_FLU: DMat3 = DMat3::from_diagonal(DVec3::new(1.0, -1.0, -1.0));

/// Orientation of a body drawn in ENU with forward-left-up axes, given its NED/FRD
/// orientation: `R_enu_from_flu = R_enu_from_ned · R_ned_from_frd · R_frd_from_flu`.
pub(crate) fn quaternion_enu_from_flu(r_ned_from_frd: DMat3) -> rerun::Quaternion {
    let r = ENU_FROM_NED * r_ned_from_frd * FRD_FROM_FLU;
    let q = DQuat::from_mat3(&r).normalize();
    rerun::Quaternion::from_xyzw([q.x as f32, q.y as f32, q.z as f32, q.w as f32])
}

/// Same as [`quaternion_enu_from_flu`] for a roll-pitch-yaw attitude.
pub(crate) fn attitude_quaternion(rpy_rad: DVec3) -> rerun::Quaternion {
    quaternion_enu_from_flu(rotation_ned_from_frd(rpy_rad))
}

/// Orientation of an obstacle yawed by `yaw_rad` about the NED down axis.
pub(crate) fn yaw_quaternion(yaw_rad: f64) -> rerun::Quaternion {
    quaternion_enu_from_flu(DMat3::from_rotation_z(yaw_rad))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotate(q: rerun::Quaternion, v: DVec3) -> DVec3 {
        let [x, y, z, w] = q.xyzw();
        DQuat::from_xyzw(f64::from(x), f64::from(y), f64::from(z), f64::from(w)) * v
    }

    #[test]
    fn enu_from_ned_is_a_proper_rotation() {
        assert!((ENU_FROM_NED.determinant() - 1.0).abs() < 1e-12);
        assert_eq!(ENU_FROM_NED * DVec3::X, DVec3::Y); // north -> y
        assert_eq!(ENU_FROM_NED * DVec3::Z, -DVec3::Z); // down -> -up
    }

    #[test]
    fn level_uav_facing_north_points_forward_along_enu_y() {
        let q = attitude_quaternion(DVec3::ZERO);
        assert!((rotate(q, DVec3::X) - DVec3::Y).length() < 1e-6);
        assert!((rotate(q, DVec3::Z) - DVec3::Z).length() < 1e-6); // body up = world up
    }

    #[test]
    fn yaw_ninety_degrees_faces_east() {
        let q = attitude_quaternion(DVec3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
        assert!((rotate(q, DVec3::X) - DVec3::X).length() < 1e-6);
    }

    #[test]
    fn positive_roll_lowers_the_right_side() {
        // Roll +φ about forward in FRD turns the right wing (body +y_FRD = -y_FLU) down.
        let q = attitude_quaternion(DVec3::new(0.3, 0.0, 0.0));
        let right_wing_enu = rotate(q, -DVec3::Y);
        assert!(right_wing_enu.z < 0.0, "{right_wing_enu}");
    }

    #[test]
    fn points_are_converted_to_enu() {
        assert_eq!(enu(DVec3::new(10.0, 17.0, -14.5)), [17.0, 10.0, 14.5]);
    }
}
