//! The RPY quadrotor rigid-body model of the course report (section 3.1), in NED.
//!
//! ```text
//! m p̈ = m g e3 − u_T R_b e3 + f_ext
//! M(η) η̈ = −C(η, η̇) η̇ + Qᵀ(η) (τ_b + τ_ext)
//! ```
//! integrated with classical RK4 at a fixed step ([`DEFAULT_PHYSICS_STEP_S`], 1 kHz).
//!
//! What is modelled: a rigid body with collective thrust along −z body and a body torque,
//! both clamped to the rotor limits and optionally lagged by a first-order motor model; an
//! external wrench; a flat floor at `z_ned = 0`. A held payload only adds its mass (a point
//! mass at the centre of mass: the inertia tensor is unchanged), as the report's "mass
//! switch" does. Not modelled: rotor speeds and allocation, aerodynamic drag, ground effect,
//! sensor noise, a swinging payload (that is [`crate::physics`], which integrates this model's
//! derivative together with loads on cables).
//!
//! **Floor.** After each RK4 step a vehicle found at or below `z_ned = 0` is put back on the
//! floor (`z = 0`) and, if it was moving down, its velocity is set to zero (an inelastic,
//! no-slip contact). The check runs on the integrated position, whatever the speed, so there
//! is no tunnelling; a vehicle on the floor whose thrust is below its weight stays at rest,
//! and takes off as soon as the thrust exceeds it. The attitude is not constrained by the floor.
//!
//! Used by `control`, `estimate`, `mission` and `physics` (see MODULES.md for the public API).

pub mod payload;
#[cfg(test)]
mod reference_tests;
pub mod rpy;

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Default fixed physics step [s] (1 kHz).
pub const DEFAULT_PHYSICS_STEP_S: f64 = 0.001;

/// A configuration value that cannot be used, naming the field and the problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {problem}")]
pub struct ConfigError {
    /// Dotted name of the field, relative to its section (`max_thrust_n`, `gains.position[2].kp`).
    pub field: String,
    /// What is wrong with the value.
    pub problem: String,
}

impl ConfigError {
    /// Builds an error for `field`.
    pub fn new(field: impl Into<String>, problem: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            problem: problem.into(),
        }
    }
}

/// Checks `value` is finite and strictly positive.
pub(crate) fn require_positive(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("must be a finite number > 0, got {value}"),
        ))
    }
}

/// Checks `value` is finite and not negative.
pub(crate) fn require_non_negative(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("must be a finite number >= 0, got {value}"),
        ))
    }
}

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

impl QuadrotorParams {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_positive("mass_kg", self.mass_kg)?;
        for (i, v) in self.inertia_kg_m2.iter().enumerate() {
            require_positive(&format!("inertia_kg_m2[{i}]"), *v)?;
        }
        require_positive("gravity_m_s2", self.gravity_m_s2)?;
        require_positive("max_thrust_n", self.max_thrust_n)?;
        for (i, v) in self.max_torque_nm.iter().enumerate() {
            require_positive(&format!("max_torque_nm[{i}]"), *v)?;
        }
        require_non_negative("motor_time_constant_s", self.motor_time_constant_s)?;
        Ok(())
    }

    /// Diagonal of `I_b` as a vector [kg·m²].
    pub fn inertia(&self) -> DVec3 {
        DVec3::from_array(self.inertia_kg_m2)
    }

    /// Clamps a command to the rotor limits: thrust to `[0, max_thrust_n]`, torque to `±max`.
    pub fn clamp_command(&self, command: &ActuatorCommand) -> ActuatorCommand {
        let max_tau = DVec3::from_array(self.max_torque_nm);
        ActuatorCommand {
            thrust_n: command.thrust_n.clamp(0.0, self.max_thrust_n),
            torque_body_nm: command.torque_body_nm.clamp(-max_tau, max_tau),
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

impl QuadState {
    /// At rest at `position_ned`, level, zero yaw, rotors off.
    pub fn at_rest(position_ned: DVec3) -> Self {
        Self {
            position_ned,
            velocity_ned: DVec3::ZERO,
            attitude_rpy: DVec3::ZERO,
            attitude_rate: DVec3::ZERO,
            thrust_n: 0.0,
            torque_body_nm: DVec3::ZERO,
        }
    }

    /// Hovering at `position_ned`: at rest, level, rotors already giving the weight
    /// `total_mass_kg · g` (so a motor lag starts in equilibrium).
    pub fn hovering(position_ned: DVec3, total_mass_kg: f64, gravity_m_s2: f64) -> Self {
        Self {
            thrust_n: total_mass_kg * gravity_m_s2,
            ..Self::at_rest(position_ned)
        }
    }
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

/// The integrated part of the state (position, velocity, η, η̇), for RK4. Also the coupled
/// body set's vehicle state (`physics`), which integrates the same model.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Kinematic {
    pub(crate) p: DVec3,
    pub(crate) v: DVec3,
    pub(crate) eta: DVec3,
    pub(crate) eta_dot: DVec3,
}

impl Kinematic {
    /// The integrated part of `state`.
    pub(crate) fn of(state: &QuadState) -> Kinematic {
        Kinematic {
            p: state.position_ned,
            v: state.velocity_ned,
            eta: state.attitude_rpy,
            eta_dot: state.attitude_rate,
        }
    }

    /// `self + d · h`.
    pub(crate) fn plus(&self, d: &Kinematic, h: f64) -> Kinematic {
        Kinematic {
            p: self.p + d.p * h,
            v: self.v + d.v * h,
            eta: self.eta + d.eta * h,
            eta_dot: self.eta_dot + d.eta_dot * h,
        }
    }
}

/// What a model evaluation needs that is the same for the four stages of a step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StepConstants {
    gravity_m_s2: f64,
    /// `1 / (m + payload)` [1/kg].
    inverse_mass: f64,
    /// `I_b` [kg·m²].
    inertia_kg_m2: DVec3,
    /// `1 / I_b`, element-wise [1/(kg·m²)].
    inverse_inertia: DVec3,
}

impl StepConstants {
    /// For `params` carrying `total_mass_kg` (UAV + held payload) [kg].
    pub(crate) fn new(params: &QuadrotorParams, total_mass_kg: f64) -> Self {
        let inertia_kg_m2 = params.inertia();
        Self {
            gravity_m_s2: params.gravity_m_s2,
            inverse_mass: 1.0 / total_mass_kg,
            inertia_kg_m2,
            inverse_inertia: inertia_kg_m2.recip(),
        }
    }
}

/// The rotor output over one step: the clamped command, held (zero-order hold), and, with a
/// motor lag `T > 0`, the first-order response `y(t) = u + (y₀ − u) e^{−t/T}` to it, exact at
/// any time into the step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RotorProfile {
    command: ActuatorCommand,
    start_thrust_n: f64,
    start_torque_body_nm: DVec3,
    time_constant_s: f64,
}

impl RotorProfile {
    /// From the rotor output in `state` towards `command` (clamped to the limits).
    pub(crate) fn new(
        params: &QuadrotorParams,
        state: &QuadState,
        command: &ActuatorCommand,
    ) -> Self {
        Self {
            command: params.clamp_command(command),
            start_thrust_n: state.thrust_n,
            start_torque_body_nm: state.torque_body_nm,
            time_constant_s: params.motor_time_constant_s,
        }
    }

    /// Thrust [N] and body torque [N·m] at `t_s` into the step.
    #[inline]
    pub(crate) fn at(&self, t_s: f64) -> (f64, DVec3) {
        let cmd = &self.command;
        let tau_m = self.time_constant_s;
        if tau_m > 0.0 {
            let decay = (-t_s / tau_m).exp();
            (
                cmd.thrust_n + (self.start_thrust_n - cmd.thrust_n) * decay,
                cmd.torque_body_nm + (self.start_torque_body_nm - cmd.torque_body_nm) * decay,
            )
        } else {
            (cmd.thrust_n, cmd.torque_body_nm)
        }
    }
}

/// The translational half of [`derivative`]: `p̈ = g e3 − u_T R_b e3 / m + f_ext / m` [m/s²].
#[inline(always)]
pub(crate) fn translational_acceleration(
    c: &StepConstants,
    trig: &rpy::Trig,
    thrust_n: f64,
    disturbance: &Disturbance,
) -> DVec3 {
    // m p̈ = m g e3 − u_T R_b e3 + f_ext
    DVec3::new(0.0, 0.0, c.gravity_m_s2) - trig.body_z_in_world() * (thrust_n * c.inverse_mass)
        + disturbance.force_ned_n * c.inverse_mass
}

/// Right-hand side of the report's model for given rotor outputs.
/// `trig` holds the sines and cosines of `x.eta` (the model's main cost: computed once per
/// step and carried to the other stages by [`rpy::Trig::shifted`]).
#[inline]
pub(crate) fn derivative(
    c: &StepConstants,
    x: &Kinematic,
    trig: &rpy::Trig,
    thrust_n: f64,
    torque_body_nm: DVec3,
    disturbance: &Disturbance,
) -> Kinematic {
    let accel = translational_acceleration(c, trig, thrust_n, disturbance);
    // M η̈ = −C η̇ + Qᵀ (τ_b + τ_ext)
    let eta_ddot = rpy::euler_acceleration_with(
        trig,
        x.eta_dot,
        c.inertia_kg_m2,
        c.inverse_inertia,
        torque_body_nm + disturbance.torque_body_nm,
    );
    Kinematic {
        p: x.v,
        v: accel,
        eta: x.eta_dot,
        eta_dot: eta_ddot,
    }
}

/// Advances one quadrotor by `dt_s` with classical RK4 (four stages, fourth order: the
/// attitude loop's fast filter makes a lower-order scheme visibly less accurate at 1 kHz).
///
/// `total_mass_kg` is the UAV plus whatever payload it holds. The command is clamped to the
/// limits and held over the step (zero-order hold, like a digital controller). With a motor
/// lag `T > 0` the rotor output follows `ẏ = (u − y)/T`, evaluated exactly at the RK4 stage
/// times (`y(t) = u + (y₀ − u) e^{−t/T}`), so any `T`, however small, is stable. The floor
/// contact of the module documentation is applied at the end.
pub fn step(
    params: &QuadrotorParams,
    total_mass_kg: f64,
    state: &QuadState,
    command: &ActuatorCommand,
    disturbance: &Disturbance,
    dt_s: f64,
) -> QuadState {
    let trig = rpy::Trig::new(state.attitude_rpy);
    step_carrying_trig(
        params,
        total_mass_kg,
        state,
        &trig,
        command,
        disturbance,
        dt_s,
    )
    .0
}

/// [`step`] for a caller that keeps the attitude's sines and cosines from one step to the next:
/// `trig` must be those of `state.attitude_rpy`, and the second result is those of the new
/// state's attitude, by angle addition from `trig` ([`rpy::Trig::shifted`]) rather than three
/// `sin_cos` calls. A caller re-anchors with [`rpy::Trig::new`] now and then (a UAV does at
/// every lockstep tick) so that rounding cannot build up.
pub(crate) fn step_carrying_trig(
    params: &QuadrotorParams,
    total_mass_kg: f64,
    state: &QuadState,
    trig: &rpy::Trig,
    command: &ActuatorCommand,
    disturbance: &Disturbance,
    dt_s: f64,
) -> (QuadState, rpy::Trig) {
    debug_assert!(total_mass_kg > 0.0 && total_mass_kg.is_finite());
    debug_assert!(dt_s > 0.0 && dt_s.is_finite());
    let rotor = RotorProfile::new(params, state, command);
    let (f0, t0) = rotor.at(0.0);
    let (fh, th) = rotor.at(0.5 * dt_s);
    let (f1, t1) = rotor.at(dt_s);

    let x0 = Kinematic::of(state);
    let trig0 = *trig;
    let constants = StepConstants::new(params, total_mass_kg);
    let stage = |k: &Kinematic, h: f64, thrust_n: f64, torque_nm: DVec3| {
        let x = x0.plus(k, h);
        let trig = trig0.shifted(x0.eta, k.eta * h);
        derivative(&constants, &x, &trig, thrust_n, torque_nm, disturbance)
    };
    let k1 = derivative(&constants, &x0, &trig0, f0, t0, disturbance);
    let k2 = stage(&k1, 0.5 * dt_s, fh, th);
    let k3 = stage(&k2, 0.5 * dt_s, fh, th);
    let k4 = stage(&k3, dt_s, f1, t1);
    let w = dt_s / 6.0;
    let mut p = x0.p + (k1.p + (k2.p + k3.p) * 2.0 + k4.p) * w;
    let mut v = x0.v + (k1.v + (k2.v + k3.v) * 2.0 + k4.v) * w;
    let eta = x0.eta + (k1.eta + (k2.eta + k3.eta) * 2.0 + k4.eta) * w;
    let eta_dot = x0.eta_dot + (k1.eta_dot + (k2.eta_dot + k3.eta_dot) * 2.0 + k4.eta_dot) * w;

    // Floor at z_ned = 0: inelastic, no-slip contact (module docs).
    if p.z >= 0.0 {
        p.z = 0.0;
        if v.z > 0.0 {
            v = DVec3::ZERO;
        }
    }
    let state = QuadState {
        position_ned: p,
        velocity_ned: v,
        attitude_rpy: eta,
        attitude_rate: eta_dot,
        thrust_n: f1,
        torque_body_nm: t1,
    };
    (state, trig0.shifted(x0.eta, eta - x0.eta))
}

#[cfg(test)]
mod tests;
