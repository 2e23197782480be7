//! The payload: a point mass that is held by a UAV, rests on a surface, or falls.
//!
//! The report's "mass switch" (section 3.2): when a UAV comes within a distance of the take
//! point its plant mass jumps by the payload's mass; at the put point it drops back. Here the
//! payload is an object with its own position, so it can also be dropped and fall. While held
//! it is a point mass at the UAV's centre of mass (the UAV's inertia tensor is unchanged).
//!
//! The mission's physical world (`mission::vehicle::LoadBody`) uses it for the payload body: the
//! report's distance-based "mass switch", and the fall, stepped at the physics rate.

use glam::DVec3;

/// Where the payload is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PayloadState {
    /// At rest on a surface (or the floor).
    Resting,
    /// Carried by the UAV with this index; moves with it.
    HeldBy(usize),
    /// In free fall under gravity until it reaches a support surface.
    Falling,
}

/// A point-mass payload.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// Mass [kg].
    pub mass_kg: f64,
    /// Position in the world NED frame [m].
    pub position_ned: DVec3,
    /// Velocity in the world NED frame [m/s].
    pub velocity_ned: DVec3,
    /// Resting, held or falling.
    pub state: PayloadState,
}

/// The report's distance test for the mass switch: `‖uav − payload‖ ≤ radius_m`.
pub fn within_attach_distance(
    uav_position_ned: DVec3,
    payload_position_ned: DVec3,
    radius_m: f64,
) -> bool {
    uav_position_ned.distance_squared(payload_position_ned) <= radius_m * radius_m
}

impl Payload {
    /// A payload resting at `position_ned`.
    pub fn resting(mass_kg: f64, position_ned: DVec3) -> Self {
        Self {
            mass_kg,
            position_ned,
            velocity_ned: DVec3::ZERO,
            state: PayloadState::Resting,
        }
    }

    /// Mass this payload adds to UAV `uav_index`'s plant [kg]: its mass if that UAV holds it,
    /// else zero.
    pub fn mass_on(&self, uav_index: usize) -> f64 {
        if self.state == PayloadState::HeldBy(uav_index) {
            self.mass_kg
        } else {
            0.0
        }
    }

    /// UAV `uav_index` takes the payload (the mass switch closes).
    pub fn attach(&mut self, uav_index: usize, uav_position_ned: DVec3, uav_velocity_ned: DVec3) {
        self.state = PayloadState::HeldBy(uav_index);
        self.carry(uav_position_ned, uav_velocity_ned);
    }

    /// While held: the payload moves with the UAV.
    pub fn carry(&mut self, uav_position_ned: DVec3, uav_velocity_ned: DVec3) {
        debug_assert!(matches!(self.state, PayloadState::HeldBy(_)));
        self.position_ned = uav_position_ned;
        self.velocity_ned = uav_velocity_ned;
    }

    /// Places the payload at rest on a surface at `position_ned` (a controlled put-down).
    pub fn put_down(&mut self, position_ned: DVec3) {
        self.position_ned = position_ned;
        self.velocity_ned = DVec3::ZERO;
        self.state = PayloadState::Resting;
    }

    /// Lets go: the payload falls from where it is, with the velocity it had.
    pub fn drop_here(&mut self) {
        self.state = PayloadState::Falling;
    }

    /// Advances a falling payload by `dt_s` under gravity `g_m_s2` (exact for constant
    /// gravity) until it reaches the surface below it: `support(p)` gives the `z_ned` of the
    /// first support surface under `p` (the floor, an obstacle top), or `None` if there is
    /// none. Landing is detected on the segment swept during the step, so a fast payload
    /// cannot pass through a surface; it then rests on it. Resting and held payloads are
    /// left unchanged.
    pub fn step_free(&mut self, dt_s: f64, g_m_s2: f64, support: impl Fn(DVec3) -> Option<f64>) {
        if self.state != PayloadState::Falling {
            return;
        }
        let start = self.position_ned;
        let accel = DVec3::new(0.0, 0.0, g_m_s2);
        let mut next = start + self.velocity_ned * dt_s + accel * (0.5 * dt_s * dt_s);
        // The support below the start point (NED: a surface is at larger z than the payload).
        if let Some(surface_z) = support(start)
            && next.z >= surface_z
        {
            next.z = surface_z;
            self.position_ned = next;
            self.velocity_ned = DVec3::ZERO;
            self.state = PayloadState::Resting;
            return;
        }
        self.position_ned = next;
        self.velocity_ned += accel * dt_s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attach_distance_is_inclusive_euclidean() {
        let a = DVec3::new(1.0, 2.0, -3.0);
        assert!(within_attach_distance(
            a,
            a + DVec3::new(0.3, 0.0, 0.4),
            0.5
        ));
        assert!(!within_attach_distance(
            a,
            a + DVec3::new(0.3, 0.0, 0.41),
            0.5
        ));
    }

    #[test]
    fn a_held_payload_adds_mass_only_to_its_carrier() {
        let mut p = Payload::resting(0.1, DVec3::new(0.0, 0.0, -1.0));
        assert_eq!(p.mass_on(0), 0.0);
        p.attach(1, DVec3::new(0.0, 0.0, -1.2), DVec3::X);
        assert_eq!(p.mass_on(1), 0.1);
        assert_eq!(p.mass_on(0), 0.0);
        assert_eq!(p.velocity_ned, DVec3::X);
        p.put_down(DVec3::new(5.0, 0.0, -2.0));
        assert_eq!(p.mass_on(1), 0.0);
        assert_eq!(p.state, PayloadState::Resting);
    }

    #[test]
    fn a_dropped_payload_falls_and_lands_on_the_support() {
        let mut p = Payload::resting(0.1, DVec3::new(0.0, 0.0, -10.0));
        p.attach(0, DVec3::new(0.0, 0.0, -10.0), DVec3::ZERO);
        p.drop_here();
        let g = 9.81;
        let floor = |_: DVec3| Some(-2.0);
        // After 1 s: fallen g/2 = 4.905 m, not yet landed.
        for _ in 0..100 {
            p.step_free(0.01, g, floor);
        }
        assert!((p.position_ned.z - (-10.0 + 0.5 * g)).abs() < 1e-9);
        assert_eq!(p.state, PayloadState::Falling);
        for _ in 0..1000 {
            p.step_free(0.01, g, floor);
        }
        assert_eq!(p.state, PayloadState::Resting);
        assert_eq!(p.position_ned.z, -2.0);
        assert_eq!(p.velocity_ned, DVec3::ZERO);
    }

    #[test]
    fn a_fast_payload_does_not_pass_through_a_surface() {
        let mut p = Payload {
            mass_kg: 0.1,
            position_ned: DVec3::new(0.0, 0.0, -1.0),
            velocity_ned: DVec3::new(0.0, 0.0, 300.0),
            state: PayloadState::Falling,
        };
        p.step_free(0.1, 9.81, |_| Some(0.0));
        assert_eq!(p.position_ned.z, 0.0);
        assert_eq!(p.state, PayloadState::Resting);
    }

    #[test]
    fn without_support_the_payload_keeps_falling() {
        let mut p = Payload {
            state: PayloadState::Falling,
            ..Payload::resting(0.1, DVec3::ZERO)
        };
        p.step_free(1.0, 9.81, |_| None);
        assert!((p.position_ned.z - 4.905).abs() < 1e-12);
        assert!((p.velocity_ned.z - 9.81).abs() < 1e-12);
    }
}
