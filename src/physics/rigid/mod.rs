//! A rigid-body load (a bar, a plate, a box) on unilateral cables from several vehicles,
//! integrated together with them (issue 31's physics; beside [`super::BodySet`], whose point
//! loads the mission flies and which this leaves untouched).
//!
//! **The load's frame.** Body axes `b` fixed in the load with the origin at its centre of
//! mass; the inertia is diagonal in them (`I = diag(I_x, I_y, I_z)` [kg·m²]). The attitude is
//! the unit quaternion `q = world_from_body` (world NED), the angular velocity `ω` is in body
//! axes [rad/s]. Cable `c` is fixed to the load at `r_c` (body axes, from the centre of mass
//! [m]), at `a_c = p + R r_c` in the world.
//!
//! ```text
//! m v̇ = m g e3 + f_ext − Σ t_c q_c                   q_c = (a_c − x_Q) / |a_c − x_Q|
//! I ω̇ = τ_ext − ω × I ω − Σ t_c (r_c × Rᵀ q_c)        q̇ = ½ q ⊗ (0, ω)
//! m_Q ẍ_Q = (the RPY model's force) + t_c q_c          (the vehicle of cable c)
//! ```
//!
//! **Tensions.** A taut cable holds `|a_c − x_Q| = l_c`: `d̈_c = 0` for every taut cable, a
//! small symmetric system `A t = b` (solved as the point loads' are, [`super::solve`]) with
//!
//! ```text
//! A_cs = q_c·q_s (δ_load / m + δ_vehicle / m_Q) + δ_load n_c·I⁻¹ n_s,   n_c = r_c × Rᵀ q_c
//! b_c  = q_c·(ä_c° − ẍ_Q°) + (|ḋ_c|² − (q_c·ḋ_c)²) / d_c
//! ä_c° = v̇° + R (ω̇° × r_c + ω × (ω × r_c))               (° : without the cables)
//! ```
//!
//! `A = J M⁻¹ Jᵀ` with the cable's row `J_c = [q_c, n_c]` on the load: the attach point's
//! acceleration now depends on the load's angular motion through `n_c·I⁻¹ n_s`. With every
//! holder pinned and more cables than the load's constrained freedoms (six vertical cables on a
//! box) `A` is singular and the minimum-norm tensions are RotorTM's `P⁺` split.
//!
//! **Switches** are those of the point loads: a slack cable snaps taut at its length (a
//! perfectly inelastic impulse problem in the same `A`, so linear and angular momentum are
//! kept), a taut one goes slack when its tension would become negative; each instant is
//! located inside the step by a root-find on the guard, the cables are resolved there, and
//! the rest of the step is integrated.
//!
//! Not modelled: loads resting on a support or the floor, contacts, torque on the vehicles
//! (their cables attach at their centres of mass), cable mass and stretch.

mod resolve;
mod set;
mod step;
#[cfg(test)]
mod tests_motion;
#[cfg(test)]
mod tests_static;

pub use set::RigidSet;

use glam::DQuat;

use crate::DVec3;

/// One rigid load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidLoad {
    /// Mass [kg].
    pub mass_kg: f64,
    /// Principal moments of inertia about the centre of mass, body axes [kg·m²].
    pub inertia_body_kg_m2: DVec3,
    /// Centre of mass, world NED [m].
    pub position_ned: DVec3,
    /// Velocity of the centre of mass, world NED [m/s].
    pub velocity_ned: DVec3,
    /// Attitude, `world_from_body` (unit).
    pub world_from_body: DQuat,
    /// Angular velocity, body axes [rad/s].
    pub angular_velocity_body_rad_s: DVec3,
}

impl RigidLoad {
    /// A load at rest at `position_ned` with body axes along the world's.
    pub fn at_rest(mass_kg: f64, inertia_body_kg_m2: DVec3, position_ned: DVec3) -> Self {
        Self {
            mass_kg,
            inertia_body_kg_m2,
            position_ned,
            velocity_ned: DVec3::ZERO,
            world_from_body: DQuat::IDENTITY,
            angular_velocity_body_rad_s: DVec3::ZERO,
        }
    }

    /// Attach point `r_body_m` (body axes, from the centre of mass [m]) in the world [m, NED].
    pub fn point_ned(&self, r_body_m: DVec3) -> DVec3 {
        self.position_ned + self.world_from_body * r_body_m
    }

    /// The velocity of the load's point `r_body_m` [m/s, NED].
    pub fn point_velocity_ned(&self, r_body_m: DVec3) -> DVec3 {
        self.velocity_ned + self.world_from_body * self.angular_velocity_body_rad_s.cross(r_body_m)
    }
}

/// What acts on a rigid load besides gravity and its cables, held over a step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RigidForcing {
    /// Force through the centre of mass, world NED [N].
    pub force_ned_n: DVec3,
    /// Torque about the centre of mass, body axes [N·m].
    pub torque_body_nm: DVec3,
}

/// A cable from a vehicle's centre of mass to a point of a rigid load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttachedCable {
    /// Index of the vehicle in the set.
    pub vehicle: usize,
    /// Index of the rigid load in the set.
    pub load: usize,
    /// The attach point, load body axes from its centre of mass [m].
    pub attach_body_m: DVec3,
    /// Length [m].
    pub length_m: f64,
}
