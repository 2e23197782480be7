//! The hierarchical controller of the course report (section 3.1), in NED.
//!
//! ```text
//! outer loop   μ_d = −K_p [e_p; ė_p] + p̈_d                       (position PD, e_p = p − p_d)
//!              u_T = m̂ √(μx² + μy² + (μz − g)²)
//!              φ_d = asin( m̂/u_T (μy cψ_d − μx sψ_d) )
//!              θ_d = atan( (μx cψ_d + μy sψ_d) / (μz − g) )
//! filter       (φ_d, θ_d) → 2nd-order low-pass (ω_n = 800 rad/s, ζ = 0.7) → η_d, η̇_d, η̈_d
//! inner loop   τ̃ = −K_e [e_η; ė_η] + η̈_d                         (attitude PD, e_η = η − η_d)
//!              τ_b = I_b Q τ̃ + Q⁻ᵀ C η̇                           (feedback linearization)
//! ```
//!
//! **The seam** ([`position`]): the outer loop is a [`PositionLoop`] that gets a preview of the
//! reference, the state and the estimated mass; the report's PD above is one
//! ([`PdPosition`], the default), the linear MPC of [`mpc`] another (`position = "mpc"`),
//! and a user's own plugs in through [`PositionController::custom`]. Thrust/attitude
//! extraction and the attitude loop below are the same for all.
//!
//! **Signs, derived for NED.** The model is `p̈ = g e3 − (u_T/m) R_b e3`. Asking `p̈ = μ` gives
//! `R_b e3 = m (g e3 − μ) / u_T`, hence `u_T` above. Rotating by `Rz(−ψ_d)`, the third column
//! of `Ry(θ) Rx(φ)` is `(cφ sθ, −sφ, cφ cθ)`; equating components gives exactly the report's
//! `φ_d` and `θ_d` (its printed `μz g` and `μz − q` are `μz − g`). Check: to accelerate north
//! (`μx > 0`) at hover, `θ_d = atan(μx/(−g)) < 0`, nose down in FRD, thrust tilted north.
//!
//! **Linearization, checked against the model.** With `M η̈ = −C η̇ + Qᵀ τ_b` and
//! `τ_b = I_b Q τ̃ + Q⁻ᵀ C η̇`: `Qᵀ τ_b = Qᵀ I_b Q τ̃ + C η̇ = M τ̃ + C η̇`, so `η̈ = τ̃`
//! (a unit test integrates the model to confirm it).
//!
//! **Saturations (not in the report).** A downward demand `μz` above `0.9 g` cannot be
//! produced by a thrust that only pushes up, so `μz` is capped there; roll and pitch
//! set-points are limited to `±max_tilt_rad`, and when that limit acts the thrust is
//! recomputed to keep the vertical acceleration `μz`. The mass estimate is floored at 10 % of
//! the nominal UAV mass so a wild estimate cannot produce a zero or negative thrust.
//!
//! **Yaw.** `ψ_d = reference.yaw_rad + yaw.sample(t)`, where `t` is the time since the last
//! [`HierarchicalController::reset`]; ψ's rate and acceleration come analytically from the
//! reference and the [`YawReference`] (the report imposes "the equation of the derivative of
//! the angular reference"), only `φ_d, θ_d` go through the filter.

pub mod discrete;
pub mod filter;
pub mod mpc;
pub mod position;
mod position_choice;
#[cfg(test)]
mod reference_tests;
pub mod slung;
pub mod solve_timing;
pub mod swing;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::dynamics::{
    ActuatorCommand, ConfigError, DEFAULT_PHYSICS_STEP_S, QuadState, QuadrotorParams,
    require_non_negative, require_positive, rpy,
};
use crate::trajectory::ReferenceSample;
use filter::SecondOrderFilter;
pub use mpc::{CaseSolution, ClarabelMpc, MpcConfig, MpcPosition, QpCase};
pub use position::{
    ControlFigures, CustomPosition, PdPosition, PositionFigures, PositionKind, PositionLoop,
    PreviewRequest, ReferencePreview, UserPosition,
};
pub use position_choice::PositionController;
pub use solve_timing::{SolveClock, SolveTimeSummary, SolveTimes};

/// Proportional and derivative gain of one axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisGains {
    /// Proportional gain [1/s²] (position loop: (m/s²)/m; attitude loop: (rad/s²)/rad).
    pub kp: f64,
    /// Derivative gain [1/s].
    pub kd: f64,
}

/// Gains of both loops, per axis (x, y, z) and (φ, θ, ψ).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlGains {
    /// Position loop `K_p`, axes x, y, z (NED).
    pub position: [AxisGains; 3],
    /// Attitude loop `K_e`, axes φ, θ, ψ.
    pub attitude: [AxisGains; 3],
}

impl Default for ControlGains {
    /// Test 1 of the report: `K_p = K_e = [5 0 0 2 0 0; 0 4 0 0 3 0; 0 0 3 0 0 4]`, i.e.
    /// (kp, kd) = (5, 2), (4, 3), (3, 4) on the three axes of both loops.
    fn default() -> Self {
        let axes = [
            AxisGains { kp: 5.0, kd: 2.0 },
            AxisGains { kp: 4.0, kd: 3.0 },
            AxisGains { kp: 3.0, kd: 4.0 },
        ];
        Self {
            position: axes,
            attitude: axes,
        }
    }
}

/// The yaw set-point added on top of the reference's yaw.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum YawReference {
    /// No extra yaw (default).
    #[default]
    Zero,
    /// `ψ = A sin(ω t)`.
    Sine {
        /// Amplitude `A` [rad].
        amplitude_rad: f64,
        /// Angular frequency `ω` [rad/s].
        angular_freq_rad_s: f64,
    },
}

impl YawReference {
    /// The report's yaw reference: "a sinusoidal signal of amplitude 0.4 and frequency 1/2π".
    /// Read as a frequency of `1/(2π)` Hz, i.e. `ω = 1 rad/s` (period 6.28 s), which is also
    /// the Simulink Sine Wave block's default; the other reading, `ω = 1/(2π) rad/s`, would
    /// give a 39.5 s period, barely a yaw motion over the report's 180 s legs.
    pub fn report_sine() -> Self {
        Self::Sine {
            amplitude_rad: 0.4,
            angular_freq_rad_s: 1.0,
        }
    }

    /// `(ψ, ψ̇, ψ̈)` at time `t_s` [rad, rad/s, rad/s²].
    pub fn sample(&self, t_s: f64) -> (f64, f64, f64) {
        match *self {
            Self::Zero => (0.0, 0.0, 0.0),
            Self::Sine {
                amplitude_rad: a,
                angular_freq_rad_s: w,
            } => {
                let (s, c) = (w * t_s).sin_cos();
                (a * s, a * w * c, -a * w * w * s)
            }
        }
    }
}

/// Configuration of the hierarchical controller (scenario section `[control]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Gains of both loops.
    pub gains: ControlGains,
    /// Natural frequency of the attitude-reference filter [rad/s].
    pub filter_natural_freq_rad_s: f64,
    /// Damping ratio of the attitude-reference filter [-].
    pub filter_damping: f64,
    /// Extra yaw set-point.
    pub yaw: YawReference,
    /// Largest roll/pitch set-point [rad].
    pub max_tilt_rad: f64,
    /// Integral gain of the position loop, axes x, y, z (NED) [1/s³]: the demanded acceleration
    /// gains `− k_i ∫ e_p dt`. Not in the report (0, its PD, by default). A steady force `F`
    /// (a wind's mean drag) leaves the PD an offset of `F / (m k_p)`; the integral removes it.
    pub position_ki: [f64; 3],
    /// Largest acceleration the integral term may demand on each axis [m/s²] (anti-windup:
    /// the integral stops growing there).
    pub position_integral_limit_m_s2: f64,
    /// Feed the on-board estimator's horizontal disturbance force forward: the demanded
    /// acceleration gains `− F̂_d,xy / m̂` (disturbance-observer-based control). Not in the
    /// report (off by default). With a momentum observer the estimate follows the force
    /// through the observer's own low-pass (`K₁ = 15 rad/s` for order 1), a sample late;
    /// estimators without a force estimate (EKF, none) feed nothing.
    pub disturbance_feedforward: bool,
    /// Bandwidth of the first-order lag through which the feed-forward follows the
    /// estimate [rad/s]. The estimate is sampled at `Ts` from a model integrated by the
    /// trapezoid rule, so it carries errors that follow the vehicle's own tilting; fed
    /// forward at full bandwidth they close a loop through the plant (with the
    /// third-order observer and a 20 rad/s attitude filter, paper-test2 diverged). 3 rad/s
    /// keeps a 4 s gust (1.6 rad/s) at 0.89 of its size.
    pub disturbance_lowpass_rad_s: f64,
    /// Which position loop runs: the report's PD (default) or the MPC.
    pub position: PositionKind,
    /// The MPC's settings (read with `position = "mpc"`).
    pub mpc: MpcConfig,
    /// Damping a slung load's swing (off by default).
    pub swing_damping: swing::SwingDampingConfig,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            gains: ControlGains::default(),
            filter_natural_freq_rad_s: 800.0,
            filter_damping: 0.7,
            yaw: YawReference::Zero,
            max_tilt_rad: 0.6,
            position_ki: [0.0; 3],
            position_integral_limit_m_s2: 1.0,
            disturbance_feedforward: false,
            disturbance_lowpass_rad_s: 3.0,
            position: PositionKind::Pd,
            mpc: MpcConfig::default(),
            swing_damping: swing::SwingDampingConfig::default(),
        }
    }
}

impl ControllerConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (loop_name, axes) in [
            ("position", &self.gains.position),
            ("attitude", &self.gains.attitude),
        ] {
            for (i, g) in axes.iter().enumerate() {
                require_positive(&format!("gains.{loop_name}[{i}].kp"), g.kp)?;
                require_positive(&format!("gains.{loop_name}[{i}].kd"), g.kd)?;
            }
        }
        for (i, &ki) in self.position_ki.iter().enumerate() {
            require_non_negative(&format!("position_ki[{i}]"), ki)?;
        }
        require_positive(
            "position_integral_limit_m_s2",
            self.position_integral_limit_m_s2,
        )?;
        require_positive("disturbance_lowpass_rad_s", self.disturbance_lowpass_rad_s)?;
        require_positive("filter_natural_freq_rad_s", self.filter_natural_freq_rad_s)?;
        require_positive("filter_damping", self.filter_damping)?;
        if let YawReference::Sine {
            amplitude_rad,
            angular_freq_rad_s,
        } = self.yaw
        {
            if !amplitude_rad.is_finite() {
                return Err(ConfigError::new("yaw.amplitude_rad", "must be finite"));
            }
            if !angular_freq_rad_s.is_finite() {
                return Err(ConfigError::new("yaw.angular_freq_rad_s", "must be finite"));
            }
        }
        if !(self.max_tilt_rad.is_finite()
            && self.max_tilt_rad > 0.0
            && self.max_tilt_rad < std::f64::consts::FRAC_PI_2)
        {
            return Err(ConfigError::new(
                "max_tilt_rad",
                format!("must be in (0, π/2), got {}", self.max_tilt_rad),
            ));
        }
        self.swing_damping.validate()?;
        self.mpc.validate()
    }
}

/// What the controller computed at its last update, for plots and checks.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerTelemetry {
    /// Attitude set-point from the outer loop, before the filter (ψ: the reference) [rad].
    pub eta_setpoint: DVec3,
    /// Filtered attitude set-point `η_d` [rad].
    pub eta_d: DVec3,
    /// `η̇_d` [rad/s].
    pub eta_dot_d: DVec3,
    /// `η̈_d` [rad/s²].
    pub eta_ddot_d: DVec3,
    /// Position error `e_p = p − p_d`, NED [m].
    pub position_error_ned: DVec3,
    /// Velocity error `ė_p = v − v_d`, NED [m/s].
    pub velocity_error_ned: DVec3,
    /// Attitude error `e_η = η − η_d` (yaw wrapped to (−π, π]) [rad].
    pub attitude_error: DVec3,
    /// Attitude-rate error `ė_η` [rad/s].
    pub attitude_rate_error: DVec3,
    /// Desired acceleration `μ_d`, NED [m/s²].
    pub desired_acceleration_ned: DVec3,
    /// Mass the thrust was computed with [kg].
    pub mass_used_kg: f64,
    /// The command returned (before the plant clamps it).
    pub command: ActuatorCommand,
}

/// Wraps an angle to (−π, π].
fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w == -PI { PI } else { w }
}

/// The report's hierarchical controller for one UAV: a position loop behind the seam
/// ([`PositionController`]), the thrust/attitude extraction and the attitude loop.
#[derive(Debug, Clone)]
pub struct HierarchicalController {
    position: PositionController,
    kp_att: DVec3,
    kd_att: DVec3,
    yaw: YawReference,
    max_tilt_rad: f64,
    /// The rotors' thrust limit, for counting commands beyond it [N].
    max_thrust_n: f64,
    inertia: DVec3,
    gravity: f64,
    min_mass_kg: f64,
    roll_filter: SecondOrderFilter,
    pitch_filter: SecondOrderFilter,
    elapsed_s: f64,
    /// Updates whose tilt set-point was clipped or whose thrust exceeded the limit.
    beyond_limits: u64,
    /// Updates run.
    updates: u64,
    telemetry: ControllerTelemetry,
}

impl HierarchicalController {
    /// Builds the controller; its filters start at rest, level.
    pub fn new(config: &ControllerConfig, params: &QuadrotorParams) -> Result<Self, ConfigError> {
        config.validate()?;
        params.validate()?;
        let position = match config.position {
            PositionKind::Pd => PositionController::Pd(PdPosition::new(config)),
            PositionKind::Mpc => PositionController::Mpc(MpcPosition::new(
                &config.mpc,
                params.gravity_m_s2,
                params.max_thrust_n,
                config.max_tilt_rad,
                // Roll and pitch: the smaller of the two axes' torque over inertia.
                (params.max_torque_nm[0] / params.inertia_kg_m2[0])
                    .min(params.max_torque_nm[1] / params.inertia_kg_m2[1]),
            )?),
        };
        Self::with_position(config, params, position)
    }

    /// Builds the controller around a position loop of your own (a user's through
    /// [`PositionController::custom`]); `config`'s attitude loop, filter, yaw and tilt
    /// limit are used, its position keys are not.
    pub fn with_position(
        config: &ControllerConfig,
        params: &QuadrotorParams,
        position: PositionController,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        params.validate()?;
        let g = &config.gains;
        let axes = |gs: &[AxisGains; 3], f: fn(&AxisGains) -> f64| {
            DVec3::new(f(&gs[0]), f(&gs[1]), f(&gs[2]))
        };
        let filter = SecondOrderFilter::new(
            config.filter_natural_freq_rad_s,
            config.filter_damping,
            DEFAULT_PHYSICS_STEP_S,
        );
        Ok(Self {
            position,
            kp_att: axes(&g.attitude, |a| a.kp),
            kd_att: axes(&g.attitude, |a| a.kd),
            yaw: config.yaw,
            max_tilt_rad: config.max_tilt_rad,
            max_thrust_n: params.max_thrust_n,
            inertia: params.inertia(),
            gravity: params.gravity_m_s2,
            min_mass_kg: 0.1 * params.mass_kg,
            roll_filter: filter,
            pitch_filter: filter,
            elapsed_s: 0.0,
            beyond_limits: 0,
            updates: 0,
            telemetry: ControllerTelemetry::default(),
        })
    }

    /// What the controller counted so far.
    pub fn figures(&self) -> ControlFigures {
        ControlFigures {
            position: self.position.kind(),
            commands: self.updates,
            beyond_limits: self.beyond_limits,
            loop_figures: self.position.figures(),
            // The vehicle's, not the controller's (`mission/vehicle/swing_damping.rs`).
            swing_damping: None,
        }
    }

    /// Times the position loop's solves with the caller's `clock` (`None`: stops); never
    /// in [`Self::figures`].
    pub fn set_solve_clock(&mut self, clock: Option<SolveClock>) {
        self.position.set_solve_clock(clock);
    }

    /// The position loop behind the seam.
    pub fn position_loop(&self) -> &PositionController {
        &self.position
    }

    /// The preview the next update needs ([`PositionLoop::preview_request`]).
    pub fn preview_request(&self) -> PreviewRequest {
        self.position.preview_request()
    }

    /// Starts the attitude filters at the vehicle's current roll/pitch and rates (no
    /// transient when the controller takes over a flying vehicle) and restarts the yaw clock.
    pub fn reset(&mut self, state: &QuadState) {
        self.roll_filter
            .reset(state.attitude_rpy.x, state.attitude_rate.x);
        self.pitch_filter
            .reset(state.attitude_rpy.y, state.attitude_rate.y);
        self.elapsed_s = 0.0;
        self.position.reset(state);
        self.telemetry = ControllerTelemetry::default();
    }

    /// What the last update computed.
    pub fn telemetry(&self) -> &ControllerTelemetry {
        &self.telemetry
    }

    /// One control step on the reference of the present only (a loop that asks for more
    /// preview sees it held): the command to hold over the next `dt_s`.
    ///
    /// `mass_estimate_kg` is the total mass the controller believes in (nominal UAV plus the
    /// estimated payload); the plant's true mass never enters here.
    pub fn update(
        &mut self,
        reference: &ReferenceSample,
        state: &QuadState,
        mass_estimate_kg: f64,
        dt_s: f64,
    ) -> ActuatorCommand {
        self.update_previewed(
            &ReferencePreview::now_only(reference),
            state,
            mass_estimate_kg,
            dt_s,
        )
    }

    /// One control step on a preview of the reference ([`Self::preview_request`] says how
    /// much it wants).
    pub fn update_previewed(
        &mut self,
        preview: &ReferencePreview,
        state: &QuadState,
        mass_estimate_kg: f64,
        dt_s: f64,
    ) -> ActuatorCommand {
        let trig = rpy::Trig::new(state.attitude_rpy);
        self.update_with_trig(preview, state, &trig, mass_estimate_kg, dt_s)
    }

    /// Takes the estimator's latest horizontal disturbance force, world NED [N] (the PD uses
    /// it only with `disturbance_feedforward`; the down component is ignored, the mass
    /// estimate carries the vertical).
    pub fn set_disturbance_force(&mut self, force_ned: DVec3) {
        self.position.set_disturbance_force(force_ned);
    }

    /// [`HierarchicalController::update_previewed`] with the sines and cosines of
    /// `state.attitude_rpy` already at hand (a UAV carries them along with its physics step).
    pub(crate) fn update_with_trig(
        &mut self,
        preview: &ReferencePreview,
        state: &QuadState,
        trig: &rpy::Trig,
        mass_estimate_kg: f64,
        dt_s: f64,
    ) -> ActuatorCommand {
        debug_assert!(mass_estimate_kg.is_finite() && dt_s > 0.0);
        let g = self.gravity;
        let m_hat = mass_estimate_kg.max(self.min_mass_kg);

        // Outer loop: the position loop behind the seam.
        let reference = preview.now();
        let mut mu = self.position.acceleration(preview, state, m_hat, dt_s);
        let e_p = state.position_ned - reference.position_ned;
        let e_v = state.velocity_ned - reference.velocity_ned;
        mu.z = mu.z.min(0.9 * g);

        let (yaw_extra, yaw_rate_extra, yaw_accel_extra) = self.yaw.sample(self.elapsed_s);
        let psi_d = reference.yaw_rad + yaw_extra;
        let psi_dot_d = reference.yaw_rate_rad_s + yaw_rate_extra;
        let psi_ddot_d = reference.yaw_accel_rad_s2 + yaw_accel_extra;

        // Thrust and attitude (module docs for the derivation of the signs).
        let vertical = mu.z - g; // < 0
        let mut thrust = m_hat * (mu.x * mu.x + mu.y * mu.y + vertical * vertical).sqrt();
        let (sp, cp) = psi_d.sin_cos();
        let roll_arg = (m_hat / thrust * (mu.y * cp - mu.x * sp)).clamp(-1.0, 1.0);
        let mut phi_d = roll_arg.asin();
        let mut theta_d = ((mu.x * cp + mu.y * sp) / vertical).atan();
        if phi_d.abs() > self.max_tilt_rad || theta_d.abs() > self.max_tilt_rad {
            phi_d = phi_d.clamp(-self.max_tilt_rad, self.max_tilt_rad);
            theta_d = theta_d.clamp(-self.max_tilt_rad, self.max_tilt_rad);
            // Keep the vertical acceleration: u_T cφ cθ = m̂ (g − μz).
            thrust = m_hat * (-vertical) / (phi_d.cos() * theta_d.cos());
            self.beyond_limits += 1;
        } else if thrust > self.max_thrust_n {
            self.beyond_limits += 1;
        }
        self.updates += 1;

        // Filter and derivatives.
        let (phi_f, phi_dot_f, phi_ddot_f) = self.roll_filter.update(phi_d, dt_s);
        let (theta_f, theta_dot_f, theta_ddot_f) = self.pitch_filter.update(theta_d, dt_s);
        let eta_d = DVec3::new(phi_f, theta_f, psi_d);
        let eta_dot_d = DVec3::new(phi_dot_f, theta_dot_f, psi_dot_d);
        let eta_ddot_d = DVec3::new(phi_ddot_f, theta_ddot_f, psi_ddot_d);

        // Inner loop: attitude PD with feed-forward.
        let eta = state.attitude_rpy;
        let eta_dot = state.attitude_rate;
        let mut e_eta = eta - eta_d;
        e_eta.z = wrap_angle(e_eta.z);
        let e_eta_dot = eta_dot - eta_dot_d;
        let tau_tilde = -self.kp_att * e_eta - self.kd_att * e_eta_dot + eta_ddot_d;

        let torque = feedback_linearization_with(trig, eta_dot, self.inertia, tau_tilde);
        let command = ActuatorCommand {
            thrust_n: thrust,
            torque_body_nm: torque,
        };

        self.elapsed_s += dt_s;
        self.telemetry = ControllerTelemetry {
            eta_setpoint: DVec3::new(phi_d, theta_d, psi_d),
            eta_d,
            eta_dot_d,
            eta_ddot_d,
            position_error_ned: e_p,
            velocity_error_ned: e_v,
            attitude_error: e_eta,
            attitude_rate_error: e_eta_dot,
            desired_acceleration_ned: mu,
            mass_used_kg: m_hat,
            command,
        };
        command
    }
}

/// `τ_b = I_b Q τ̃ + Q⁻ᵀ C η̇`, evaluated as `I_b (Q τ̃ + Q̇ η̇) + ω × I_b ω` (the same
/// expression: `Q⁻ᵀ C η̇ = S(ω) I_b ω + I_b Q̇ η̇` for the report's `C`), so that the model
/// gives `η̈ = τ̃`.
pub fn feedback_linearization(
    eta: DVec3,
    eta_dot: DVec3,
    inertia_kg_m2: DVec3,
    tau_tilde: DVec3,
) -> DVec3 {
    feedback_linearization_with(&rpy::Trig::new(eta), eta_dot, inertia_kg_m2, tau_tilde)
}

/// [`feedback_linearization`] with the sines and cosines of `η` already at hand.
fn feedback_linearization_with(
    trig: &rpy::Trig,
    eta_dot: DVec3,
    inertia_kg_m2: DVec3,
    tau_tilde: DVec3,
) -> DVec3 {
    // Q and Q̇ η̇ written out from sin and cos of φ and θ (this runs at the control rate).
    let (sf, cf, st, ct) = trig.roll_pitch();
    let q_times = |v: DVec3| {
        DVec3::new(
            v.x - st * v.z,
            cf * v.y + ct * sf * v.z,
            -sf * v.y + ct * cf * v.z,
        )
    };
    let (df, dt, dp) = (eta_dot.x, eta_dot.y, eta_dot.z);
    let qdot_eta_dot = DVec3::new(
        -ct * dt * dp,
        -sf * df * dt + (-st * dt * sf + ct * cf * df) * dp,
        -cf * df * dt + (-st * dt * cf - ct * sf * df) * dp,
    );
    let w = q_times(eta_dot);
    inertia_kg_m2 * (q_times(tau_tilde) + qdot_eta_dot) + w.cross(inertia_kg_m2 * w)
}

#[cfg(test)]
mod mpc_clarabel_tests;
#[cfg(test)]
mod tests;
