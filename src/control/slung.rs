//! Flying a slung load along the plan (issue 30, "Flying it"): the carrier's reference that
//! makes the load, not the UAV, follow the planned trajectory.
//!
//! **Differential flatness** (Sreenath, Lee & Kumar 2013, for a quadrotor with a point load
//! on a taut massless cable). The load obeys `m_L p̈_L = m_L g e₃ + t u`, with `u` the unit
//! vector from the load up the cable to the UAV and `t` the tension, so the cable's
//! direction follows from the load's acceleration alone:
//!
//! ```text
//! w = p̈_L − g e₃,   u = w / |w|,   p_Q = p_L + L u
//! ```
//!
//! and the UAV's reference and its derivatives follow from the load's position and its first
//! five derivatives (velocity … crackle). Writing `w = n u` with `n = |w|` and using
//! `u·u = 1` (so `u·u̇ = 0`, `u·ü = −|u̇|²`, `u·u⃛ = −3 u̇·ü`):
//!
//! ```text
//! ṅ = u·ẇ                         u̇ = (ẇ − ṅ u) / n
//! n̈ = u·ẅ + n |u̇|²                ü = (ẅ − n̈ u − 2 ṅ u̇) / n
//! n⃛ = u·w⃛ + 3 ṅ |u̇|² + 3 n u̇·ü     u⃛ = (w⃛ − n⃛ u − 3 n̈ u̇ − 3 ṅ ü) / n
//! ```
//!
//! with `ẇ, ẅ, w⃛` the load's jerk, snap and crackle; then `v_Q = v_L + L u̇`,
//! `a_Q = a_L + L ü`, `j_Q = j_L + L u⃛`.
//!
//! **In a mission** the planner plans the UAV's path (its clearances are for the UAV with the
//! load hanging below it, `mission/planner/sling.rs`), so the plan is taken as the UAV's path
//! *at rest* and the load is asked to follow the plan shifted down by the cable:
//! `p_L,d = p_plan + L e₃`. At rest the UAV's reference is the plan; while the plan
//! accelerates, the UAV leads its load by `L (u − (−e₃))`, about `L |a|/g` sideways (0.2 m for
//! 2 m/s² on a 1 m cable), which is what leaves the load hanging still when the plan stops.
//!
//! **The acceleration the controller is given** is not the UAV's `a_Q`: the report's
//! controller asks for thrust `m̂ (μ − g e₃)` with `m̂` the UAV plus its load's estimate, and
//! the pair needs `m_Q (a_Q − g e₃) + m_L (a_L − g e₃)` (the cable pulls the UAV with
//! `m_L (g e₃ − a_L)`). So the reference's acceleration is the pair's centre-of-mass
//! acceleration, `(m_Q a_Q + m̂_L a_L) / (m_Q + m̂_L)`, and its jerk likewise; the position
//! and velocity are the UAV's.
//!
//! Feedforward only: a swing that a gust or a lift-off starts is left to the cable's own
//! (slow) decay and the position loop; [`crate::control::swing`] is the feedback part.
//!
//! **Not flown in the missions, and why** (`tests/slung_flight.rs`, the report's vehicle with
//! a 0.1 kg load on 1 m): on a leg the vehicle can follow (8 m rest to rest in 8 s) the load's
//! largest distance from its plan falls from 0.121 m to 0.065 m, but the swing left 1 s after
//! the stop grows from 0.61° to 1.76° (on 8 m in 4 s, 5.0° to 31.6°). The septic law stops
//! with a jump in snap, so this reference's acceleration jumps by about `L s/g` there: a tilt
//! step that the report's vehicle (2 N·m on 0.2416 kg·m², 8 rad/s²) follows only slowly, and
//! the lag swings the load. It needs a plan smooth to the fifth derivative at its stops (an
//! eleventh-order rest-to-rest law) or a controller that models the vehicle's attitude
//! authority and the load together (an MPC with the pendulum's states).

use glam::DVec3;

use crate::trajectory::ReferenceSample;

/// The load's reference: the plan shifted down by the cable, with the derivatives the
/// carrier's reference needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadReference {
    /// Position, velocity, acceleration and jerk, NED.
    pub sample: ReferenceSample,
    /// Snap [m/s⁴].
    pub snap_ned: DVec3,
    /// Crackle [m/s⁵].
    pub crackle_ned: DVec3,
}

/// The cable's direction `u` (load → UAV, unit) and its first three time derivatives for a
/// load whose acceleration, jerk, snap and crackle are given (module docs).
fn cable_direction(load: &LoadReference, gravity_m_s2: f64) -> [DVec3; 4] {
    let w = load.sample.acceleration_ned - DVec3::Z * gravity_m_s2;
    let (w1, w2, w3) = (load.sample.jerk_ned, load.snap_ned, load.crackle_ned);
    let n = w.length();
    let u = w / n;
    let n1 = u.dot(w1);
    let u1 = (w1 - u * n1) / n;
    let n2 = u.dot(w2) + n * u1.length_squared();
    let u2 = (w2 - u * n2 - u1 * (2.0 * n1)) / n;
    let n3 = u.dot(w3) + 3.0 * n1 * u1.length_squared() + 3.0 * n * u1.dot(u2);
    let u3 = (w3 - u * n3 - u1 * (3.0 * n2) - u2 * (3.0 * n1)) / n;
    [u, u1, u2, u3]
}

/// The UAV's position, velocity, acceleration and jerk that keep a load on a taut cable of
/// `cable_m` on `load` (module docs), NED.
pub fn carrier_kinematics(load: &LoadReference, cable_m: f64, gravity_m_s2: f64) -> [DVec3; 4] {
    let [u, u1, u2, u3] = cable_direction(load, gravity_m_s2);
    let s = &load.sample;
    [
        s.position_ned + u * cable_m,
        s.velocity_ned + u1 * cable_m,
        s.acceleration_ned + u2 * cable_m,
        s.jerk_ned + u3 * cable_m,
    ]
}

/// The carrier's reference for the controller when its load is to follow `plan` (the UAV's
/// planned reference, with the plan's snap and crackle): position and velocity the UAV's,
/// acceleration and jerk the pair's centre of mass's (module docs). `vehicle_kg` is the bare
/// UAV's mass, `load_estimate_kg` the load's estimate the controller flies with.
pub fn carrier_reference(
    plan: &ReferenceSample,
    snap_ned: DVec3,
    crackle_ned: DVec3,
    cable_m: f64,
    gravity_m_s2: f64,
    vehicle_kg: f64,
    load_estimate_kg: f64,
) -> ReferenceSample {
    let load = LoadReference {
        sample: ReferenceSample {
            position_ned: plan.position_ned + DVec3::Z * cable_m,
            ..*plan
        },
        snap_ned,
        crackle_ned,
    };
    let [p, v, a, j] = carrier_kinematics(&load, cable_m, gravity_m_s2);
    let load_share = load_estimate_kg.max(0.0) / (vehicle_kg + load_estimate_kg.max(0.0));
    ReferenceSample {
        position_ned: p,
        velocity_ned: v,
        acceleration_ned: a.lerp(plan.acceleration_ned, load_share),
        jerk_ned: j.lerp(plan.jerk_ned, load_share),
        ..*plan
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::Trajectory;

    const G: f64 = 9.81;

    fn leg() -> Trajectory {
        Trajectory::septic(
            &[
                DVec3::new(0.0, 0.0, -5.0),
                DVec3::new(6.0, 2.0, -6.0),
                DVec3::new(9.0, -3.0, -5.0),
            ],
            &[4.0, 3.5],
            0.0,
        )
        .expect("a leg")
    }

    fn load_at(t: &Trajectory, t_s: f64) -> LoadReference {
        let [snap_ned, crackle_ned] = t.snap_crackle_at(t_s);
        LoadReference {
            sample: t.at(t_s),
            snap_ned,
            crackle_ned,
        }
    }

    #[test]
    fn snap_and_crackle_are_the_derivatives_of_jerk_and_snap() {
        let t = leg();
        let h = 1e-5;
        for k in 0..40 {
            let ts = t.duration_s() * (k as f64 + 0.37) / 40.0;
            let [snap, crackle] = t.snap_crackle_at(ts);
            let jerk_rate = (t.at(ts + h).jerk_ned - t.at(ts - h).jerk_ned) / (2.0 * h);
            let snap_rate =
                (t.snap_crackle_at(ts + h)[0] - t.snap_crackle_at(ts - h)[0]) / (2.0 * h);
            assert!(
                snap.distance(jerk_rate) < 1e-4 * (1.0 + snap.length()),
                "{ts}"
            );
            assert!(
                crackle.distance(snap_rate) < 1e-3 * (1.0 + crackle.length()),
                "{ts}"
            );
        }
    }

    #[test]
    fn a_hanging_load_at_rest_has_its_uav_straight_above_it() {
        let load = LoadReference {
            sample: ReferenceSample::hold(DVec3::new(1.0, 2.0, -3.0)),
            snap_ned: DVec3::ZERO,
            crackle_ned: DVec3::ZERO,
        };
        let [p, v, a, j] = carrier_kinematics(&load, 1.5, G);
        assert!(p.distance(DVec3::new(1.0, 2.0, -4.5)) < 1e-12);
        assert_eq!([v, a, j], [DVec3::ZERO; 3]);
    }

    #[test]
    fn a_load_accelerating_steadily_hangs_back_at_the_pendulums_angle() {
        // a = 2 m/s² north: the cable leans forward by atan(a/g) from the vertical.
        let load = LoadReference {
            sample: ReferenceSample {
                acceleration_ned: DVec3::X * 2.0,
                ..ReferenceSample::default()
            },
            snap_ned: DVec3::ZERO,
            crackle_ned: DVec3::ZERO,
        };
        let [p, ..] = carrier_kinematics(&load, 1.0, G);
        let lean = p.x.atan2(-p.z);
        assert!((lean - (2.0 / G).atan()).abs() < 1e-12, "{lean}");
        assert!((p.length() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_uavs_velocity_acceleration_and_jerk_are_the_derivatives_of_its_position() {
        let t = leg();
        let h = 1e-4;
        let at = |ts: f64| carrier_kinematics(&load_at(&t, ts), 1.0, G);
        // Off the pieces' joints, where the septic law's snap jumps.
        for k in 0..60 {
            let ts = t.duration_s() * (k as f64 + 0.37) / 60.0;
            let [_, v, a, j] = at(ts);
            let (before, after) = (at(ts - h), at(ts + h));
            for (m, derivative) in [v, a, j].into_iter().enumerate() {
                let numeric = (after[m] - before[m]) / (2.0 * h);
                assert!(
                    derivative.distance(numeric) < 2e-4 * (1.0 + derivative.length()),
                    "t {ts}: derivative {} {derivative} against {numeric}",
                    m + 1
                );
            }
        }
    }

    #[test]
    fn the_cable_always_has_its_length_and_the_load_its_plan() {
        let t = leg();
        for k in 0..=50 {
            let ts = t.duration_s() * k as f64 / 50.0;
            let plan = t.at(ts);
            let [snap, crackle] = t.snap_crackle_at(ts);
            let r = carrier_reference(&plan, snap, crackle, 0.8, G, 0.3, 0.1);
            let load = plan.position_ned + DVec3::Z * 0.8;
            assert!((r.position_ned.distance(load) - 0.8).abs() < 1e-12);
        }
    }

    #[test]
    fn the_controllers_acceleration_is_the_pairs_centre_of_mass() {
        let t = leg();
        let ts = 1.3;
        let plan = t.at(ts);
        let [snap, crackle] = t.snap_crackle_at(ts);
        let r = carrier_reference(&plan, snap, crackle, 1.0, G, 0.3, 0.1);
        let load = LoadReference {
            sample: ReferenceSample {
                position_ned: plan.position_ned + DVec3::Z,
                ..plan
            },
            snap_ned: snap,
            crackle_ned: crackle,
        };
        let [_, _, a_uav, _] = carrier_kinematics(&load, 1.0, G);
        let com = (a_uav * 0.3 + plan.acceleration_ned * 0.1) / 0.4;
        assert!(r.acceleration_ned.distance(com) < 1e-12);
        // Without a load estimate it is the UAV's own.
        let bare = carrier_reference(&plan, snap, crackle, 1.0, G, 0.3, 0.0);
        assert!(bare.acceleration_ned.distance(a_uav) < 1e-12);
    }
}
