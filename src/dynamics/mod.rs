//! The RPY quadrotor rigid-body model of the course report (section 3.1), in NED.
//!
//! ```text
//! m p̈ = m g e3 − u_T R_b e3 + f_ext
//! M(η) η̈ = −C(η, η̇) η̇ + Qᵀ(η) (τ_b + τ_ext)
//! ```
//! integrated with classical RK4 at a fixed step (1 kHz by default).
//!
//! OWNER: flight helper. Contract used by `control`, `estimate` and `mission`; keep the
//! public names, add what you need.

pub mod payload;
pub mod rpy;

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Physical parameters of one quadrotor. Defaults are the course report's values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuadrotorParams {
    /// Mass of the bare UAV [kg].
    pub mass_kg: f64,
    /// Diagonal of the body inertia tensor `I_b` [kg·m²].
    pub inertia_kg_m2: [f64; 3],
    /// Gravitational acceleration [m/s²].
    pub gravity_m_s2: f64,
    /// Largest collective thrust the rotors can give [N]; commands are clamped to `[0, max]`.
    pub max_thrust_n: f64,
    /// Largest body torque per axis [N·m]; commands are clamped to `±max`.
    pub max_torque_nm: [f64; 3],
    /// Time constant of a first-order motor lag [s]; `0` means no lag.
    pub motor_time_constant_s: f64,
}

impl Default for QuadrotorParams {
    /// The report's vehicle (test 1): 0.3 kg, `I_b = diag(0.2416, 0.2416, 2·0.2416)`, g = 9.81.
    ///
    /// The report gives no rotor limits. `max_thrust_n = 10 N` is 3.4 times the bare weight
    /// (2.94 N) and 2.3 times the weight with the heaviest payload of the report, 0.15 kg
    /// (4.41 N): enough for the PD transient after a pickup and the references' vertical
    /// accelerations, yet a real bound (a 10 m climb in under ~2 s saturates it).
    /// `max_torque_nm = 2 N·m` per axis is about 8 rad/s² of roll/pitch acceleration with
    /// this (large) inertia, several times what the attitude loop asks for in the report's
    /// manoeuvres. The motor lag is off by default, as in the report.
    fn default() -> Self {
        Self {
            mass_kg: 0.3,
            inertia_kg_m2: [0.2416, 0.2416, 2.0 * 0.2416],
            gravity_m_s2: 9.81,
            max_thrust_n: 10.0,
            max_torque_nm: [2.0, 2.0, 2.0],
            motor_time_constant_s: 0.0,
        }
    }
}

/// The full state of one quadrotor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadState {
    /// Position of the centre of mass in the world NED frame [m].
    pub position_ned: DVec3,
    /// Velocity in the world NED frame [m/s].
    pub velocity_ned: DVec3,
    /// Roll, pitch, yaw `η = (φ, θ, ψ)` [rad].
    pub attitude_rpy: DVec3,
    /// Euler-angle rates `η̇` [rad/s].
    pub attitude_rate: DVec3,
    /// Thrust the rotors actually produce (after the motor lag) [N].
    pub thrust_n: f64,
    /// Body torque the rotors actually produce (after the motor lag) [N·m].
    pub torque_body_nm: DVec3,
}

/// What the controller asks of the rotors.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ActuatorCommand {
    /// Collective thrust `u_T` along −z body [N].
    pub thrust_n: f64,
    /// Body torque `τ_b` [N·m].
    pub torque_body_nm: DVec3,
}

/// External wrench on the vehicle: gusts, faults, contact.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Disturbance {
    /// External force in the world NED frame [N].
    pub force_ned_n: DVec3,
    /// External torque in the body frame [N·m].
    pub torque_body_nm: DVec3,
}
