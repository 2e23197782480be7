//! A body set: quadrotor plants and point-mass loads integrated together, with cables
//! between them (issue 30's physics core; the first coupling kind of issue 29's "one
//! physical world").
//!
//! **Cables.** Massless, inextensible and unilateral, from a vehicle's centre of mass to a
//! load. Each cable is *taut* or *slack*:
//! - taut: the distance is held at the length by a tension `t ≥ 0`, found together for
//!   every taut cable from the acceleration-level constraint `d̈ = 0` (a small symmetric
//!   system, [`solve`]). For one cable this is RotorTM's / Sreenath's
//!   `t = m_L (q·f R e3 + m_Q l |q̇|²) / (m_Q + m_L)` with `q` the unit vector from the vehicle
//!   to the load (NED, thrust `−f R e3`, hover: `t = m_L g`);
//! - slack: no force; the bodies move freely.
//!
//! **Switches.** A slack cable becomes taut when its distance reaches the length; a taut one
//! goes slack when its tension would become negative (not only by geometry, as RotorTM's
//! guard). The instant is located inside the physics step by a root-find on the guard over
//! RK4 sub-steps from the step's start (within 10⁻¹⁰ s), and the rest of the step is
//! integrated from there. Snapping taut is a perfectly inelastic impulse along the cable:
//! momentum kept, the relative velocity along the cable removed, so one cable loses
//! `½ μ v_n²` of kinetic energy (`μ = m_Q m_L / (m_Q + m_L)`). At each switch the cables at
//! their length are resolved together (impulses, then which cables pull) as linear
//! complementarity problems, so several cables on one load (N vehicles, a shared hold) are
//! one code path.
//!
//! **Vehicles** use the RPY model of [`crate::dynamics`] unchanged (the same derivative,
//! rotor limits and motor lag); the tension is one more force on the centre of mass, so it
//! gives no torque. [`Motion`] can pin a vehicle (infinite mass, constant velocity) or lock
//! its attitude (tests, and a test stand). **Loads** are point masses with an external
//! force held over the step and a wind drag `c_D |w − v| (w − v)` evaluated at every RK4
//! stage (the shape of [`crate::fault::wind`]).
//!
//! Rigid-body loads (mass, inertia, attach points, attitude) are [`rigid::RigidSet`], beside
//! this set and with the same cables and switches.
//!
//! Not modelled yet: an attach point offset from the vehicle's centre of mass (so no cable
//! torque on the vehicle), cable mass, stretch and damping, the floor (neither
//! vehicles nor loads touch the ground here), contacts between bodies, a cable that goes taut
//! and slack again within one step (a guard is tested at the ends of each (sub-)step).

#[cfg(test)]
mod fixtures;
mod resolve;
pub mod rigid;
mod set;
pub mod solve;
mod step;
#[cfg(test)]
mod tests_slung;
#[cfg(test)]
mod tests_static;
#[cfg(test)]
mod tests_support;
#[cfg(test)]
mod tests_swing;
#[cfg(test)]
mod tests_switch;

pub use rigid::{AttachedCable, RigidForcing, RigidLoad, RigidSet};
pub use set::BodySet;

use crate::DVec3;
use crate::dynamics::{QuadState, QuadrotorParams};

/// How a vehicle may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Motion {
    /// The RPY model with its rotors.
    #[default]
    Free,
    /// Translation under thrust, gravity and cables; attitude and attitude rate held.
    AttitudeLocked,
    /// Held by an infinite mass: constant velocity, attitude held, rotors ignored.
    Pinned,
}

/// One quadrotor plant in the set.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// Physical parameters (the bare UAV's mass: a cable's load is a separate body).
    pub params: QuadrotorParams,
    /// State, world NED.
    pub state: QuadState,
    /// Free, attitude-locked or pinned.
    pub motion: Motion,
}

/// One point-mass load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointLoad {
    /// Mass [kg].
    pub mass_kg: f64,
    /// Position in the world NED frame [m].
    pub position_ned: DVec3,
    /// Velocity in the world NED frame [m/s].
    pub velocity_ned: DVec3,
}

/// Sea-level air density [kg/m³] and a smooth sphere's drag coefficient [-] (subcritical
/// Reynolds numbers): a hanging load's default drag.
pub const AIR_DENSITY_KG_M3: f64 = 1.225;
pub const SPHERE_DRAG_COEFFICIENT: f64 = 0.47;

/// The parasitic drag coefficient `½ ρ C_D π r²` of a sphere of `radius_m` [kg/m]
/// (0.002 26 kg/m for the default 5 cm load).
pub fn sphere_drag_kg_m(radius_m: f64) -> f64 {
    0.5 * AIR_DENSITY_KG_M3 * SPHERE_DRAG_COEFFICIENT * std::f64::consts::PI * radius_m * radius_m
}

/// What acts on a load besides gravity and its cables, held over a step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadForcing {
    /// External force, world NED [N].
    pub force_ned_n: DVec3,
    /// Wind velocity, world NED [m/s].
    pub wind_ned_m_s: DVec3,
    /// Parasitic drag coefficient `c_D = ½ ρ C_D A` [kg/m]; zero: no drag.
    pub drag_kg_m: f64,
}

/// A cable from a vehicle's centre of mass to a load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cable {
    /// Index of the vehicle in the set.
    pub vehicle: usize,
    /// Index of the load in the set.
    pub load: usize,
    /// Length [m].
    pub length_m: f64,
}

/// Whether a cable pulls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CableMode {
    /// Shorter than or at its length, no force.
    Slack,
    /// At its length, pulling.
    Taut,
}

/// A cable's state at the end of the last step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableStatus {
    /// Taut or slack.
    pub mode: CableMode,
    /// Tension [N] (zero when slack).
    pub tension_n: f64,
}

/// A switch of one cable inside the last step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableEvent {
    /// Index of the cable.
    pub cable: usize,
    /// Time from the start of the step [s].
    pub at_s: f64,
    /// Magnitude of the snap impulse along the cable [N·s]; zero for a cable that went slack.
    pub impulse_n_s: f64,
    /// The cable's mode after the switch.
    pub mode: CableMode,
}
