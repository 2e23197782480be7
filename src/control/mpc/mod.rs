//! A linear MPC position loop (`control.position = "mpc"`), behind the controller seam.
//!
//! Every `step_s` it plans over `horizon_s` on the translational dynamics (the QP and its
//! solver: [`solver`]), from the sensed position and velocity, the acceleration it is
//! commanding and a preview of the reference, with the thrust limit (at the estimated mass),
//! the tilt limit, the 0.9 g dive cap, a speed limit, a jerk limit and a snap limit as
//! constraints. It plans the snap, so the commanded acceleration and its jerk are continuous
//! (between two plans the command follows the plan's first snap, a quadratic in time): the
//! tilt set-point's angular acceleration is then about `snap/g`, and the snap limit keeps it
//! within a share of what the rotors give (`max_torque / inertia`, 8 rad/s² on the default
//! vehicle). A first version planned the acceleration and held it (a tilt set-point that
//! jumps: unstable on a 2 m step); a second planned the jerk (a set-point that bends at every
//! plan: at the report's 800 rad/s attitude filter each bend asked for an impulse of angular
//! acceleration, the torque saturated, and paper-test1 failed unless the filter was slowed
//! to 40 rad/s). The commanded acceleration goes to the controller's thrust/attitude
//! extraction and attitude loop.
//!
//! **Offset-free.** With `offset_free` the model carries a disturbance acceleration `d̂`
//! estimated from the tracking itself: at each plan, the velocity gained since the last plan
//! against the one the commanded thrust at the believed mass accounts for along the
//! vehicle's actual attitude, `d̂ ← d̂ + γ ((Δv − ∫ a_thrust dt)/T − d̂)`. An unknown load (a
//! mass the estimator has not learnt yet) or a steady wind is such a disturbance; with it
//! integrated, neither leaves a steady error. A thrust loss the estimator has read as mass is
//! not: the command's thrust at that mass is what holds the vehicle up (the rotors' own
//! thrust over it would read as a push upwards and undo the estimate).
//!
//! **Failures.** A solve that does not converge within `max_iterations` (a fixed count:
//! runs stay bit-identical) falls back to a safe first move, its last iterate's slack copy
//! of the first snap (inside its box; the command is kept inside the limits), and is counted; a
//! plan that is not finite falls back to the LQR-like law on the reference inside the limits
//! and forgets its warm start.

mod cases;
mod clarabel_qp;
mod limits;
mod model;
pub(crate) mod solver;
#[cfg(test)]
pub(crate) mod tests;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::dynamics::{ConfigError, QuadState};

use super::position::{PositionFigures, PositionLoop, PreviewRequest, ReferencePreview};
use super::solve_timing::{SolveClock, SolveTimes};
pub use cases::{CaseSolution, ClarabelMpc, QpCase};
use solver::{AxisWeights, Limits, Qp, Settings};

/// The MPC's settings (scenario section `[control.mpc]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MpcConfig {
    /// Planning step `h`, also the time between two plans [s]; a multiple of the control
    /// period.
    pub step_s: f64,

    /// Horizon [s]: `N = horizon_s / step_s` steps (a whole number).
    pub horizon_s: f64,
    /// Position weight `q_p` per axis x, y, z (NED) [1/m²] (the stage cost is
    /// `q_p δp² + q_v δv² + q_j δj² + r δs²`).
    pub position_weight: [f64; 3],
    /// Velocity weight `q_v` per axis [s²/m²].
    pub velocity_weight: [f64; 3],
    /// Jerk weight `q_j` per axis [s⁶/m²] (on the commanded acceleration's rate, against
    /// the reference's jerk).
    pub jerk_weight: [f64; 3],
    /// Snap weight `r` per axis [s⁸/m²] (on the jerk's rate, against the reference's snap).
    pub snap_weight: [f64; 3],
    /// Largest jerk of the command on x and y [m/s³]: how fast the tilt set-point may move
    /// (about `j/g` rad/s); on z it is divided by the `tan θ` the plan expects.
    pub max_jerk_m_s3: f64,
    /// Share of the vehicle's roll/pitch angular acceleration (`max_torque / inertia`) the
    /// plan's snap may ask for, in (0, 1] [-]: the snap limit is `share · g · α_max` (the
    /// tilt set-point's angular acceleration is about `snap/g`); the rest is left to the
    /// attitude loop's own corrections and the `θ̇²` terms of the extraction.
    pub tilt_acceleration_share: f64,
    /// Horizontal speed limit of the plan [m/s].
    pub max_speed_m_s: f64,
    /// Vertical speed limit of the plan [m/s].
    pub max_vertical_speed_m_s: f64,
    /// Estimate a disturbance acceleration from the tracking (offset-free MPC).
    pub offset_free: bool,
    /// Gain `γ` of that estimate per plan, in (0, 1] [-].
    pub disturbance_gain: f64,
    /// Largest disturbance acceleration it may estimate, per axis [m/s²].
    pub max_disturbance_m_s2: f64,
    /// Solver iteration cap per plan.
    pub max_iterations: u32,
    /// Solver tolerance on the primal and dual residuals [m/s², m/s] (the jerk's and snap's
    /// residuals are measured by what they change the acceleration by over one step, `h j`
    /// and `h² s`).
    pub tolerance: f64,
    /// ADMM penalty `ρ` of the thrust/tilt, dive and speed constraints [-].
    pub admm_rho: f64,
    /// ADMM penalty of the jerk limit (in the units of the jerk weight) [s⁶/m²].
    pub admm_rho_jerk: f64,
    /// ADMM penalty of the snap limit (in the units of the snap weight) [s⁸/m²].
    pub admm_rho_snap: f64,
}

impl Default for MpcConfig {
    fn default() -> Self {
        Self {
            step_s: 0.05,
            horizon_s: 1.0,
            position_weight: [25.0, 25.0, 100.0],
            velocity_weight: [4.0, 4.0, 9.0],
            jerk_weight: [0.05, 0.05, 0.05],
            snap_weight: [1e-4, 1e-4, 1e-5],
            max_jerk_m_s3: 15.0,
            tilt_acceleration_share: 0.5,
            max_speed_m_s: 10.0,
            max_vertical_speed_m_s: 5.0,
            offset_free: true,
            disturbance_gain: 0.3,
            max_disturbance_m_s2: 5.0,
            max_iterations: 100,
            tolerance: 0.01,
            admm_rho: 5.0,
            admm_rho_jerk: 0.05,
            admm_rho_snap: 0.001,
        }
    }
}

impl MpcConfig {
    /// Number of planning steps `N`.
    pub fn steps(&self) -> usize {
        (self.horizon_s / self.step_s).round() as usize
    }

    /// Checks every field; the error names the first bad one (relative to `mpc`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ConfigError::new(
                    format!("mpc.{field}"),
                    format!("must be a finite number > 0, got {v}"),
                ))
            }
        };
        positive("step_s", self.step_s)?;
        positive("max_jerk_m_s3", self.max_jerk_m_s3)?;
        positive("horizon_s", self.horizon_s)?;
        let n = self.horizon_s / self.step_s;
        if !(1.0..=400.0).contains(&n.round()) || (n - n.round()).abs() > 1e-9 * n {
            return Err(ConfigError::new(
                "mpc.horizon_s",
                format!(
                    "must be a whole number (1 to 400) of steps of {} s, got {} s",
                    self.step_s, self.horizon_s
                ),
            ));
        }
        for i in 0..3 {
            positive(&format!("position_weight[{i}]"), self.position_weight[i])?;
            positive(&format!("jerk_weight[{i}]"), self.jerk_weight[i])?;
            positive(&format!("snap_weight[{i}]"), self.snap_weight[i])?;
            let qv = self.velocity_weight[i];
            if !(qv.is_finite() && qv >= 0.0) {
                return Err(ConfigError::new(
                    format!("mpc.velocity_weight[{i}]"),
                    format!("must be a finite number >= 0, got {qv}"),
                ));
            }
        }
        positive("max_speed_m_s", self.max_speed_m_s)?;
        positive("max_vertical_speed_m_s", self.max_vertical_speed_m_s)?;
        positive("max_disturbance_m_s2", self.max_disturbance_m_s2)?;
        positive("tolerance", self.tolerance)?;
        positive("admm_rho", self.admm_rho)?;
        positive("admm_rho_jerk", self.admm_rho_jerk)?;
        positive("admm_rho_snap", self.admm_rho_snap)?;
        if !(self.tilt_acceleration_share > 0.0 && self.tilt_acceleration_share <= 1.0) {
            return Err(ConfigError::new(
                "mpc.tilt_acceleration_share",
                format!("must be in (0, 1], got {}", self.tilt_acceleration_share),
            ));
        }
        if !(self.disturbance_gain > 0.0 && self.disturbance_gain <= 1.0) {
            return Err(ConfigError::new(
                "mpc.disturbance_gain",
                format!("must be in (0, 1], got {}", self.disturbance_gain),
            ));
        }
        if self.max_iterations == 0 {
            return Err(ConfigError::new("mpc.max_iterations", "must be at least 1"));
        }
        Ok(())
    }
}

/// The MPC position loop.
#[derive(Debug, Clone)]
pub struct MpcPosition {
    config: MpcConfig,
    qp: Qp,
    /// Gravity [m/s²].
    g: f64,
    max_thrust_n: f64,
    tan_tilt: f64,
    /// The snap limit `share · g · α_max` [m/s⁴].
    max_snap_m_s4: f64,
    /// Gains of the fallback law on the reference (from the position and velocity weights).
    kp: DVec3,
    kd: DVec3,
    /// A plan is being flown.
    planned: bool,
    /// The commanded acceleration at the last plan, NED [m/s²], its jerk [m/s³] and the
    /// plan's first snap [m/s⁴]: the command `τ` after the plan is `a₀ + j₀ τ + s₀ τ²/2`.
    plan_acceleration: DVec3,
    plan_jerk: DVec3,
    plan_snap: DVec3,
    /// The acceleration commanded at the last update [m/s²] and its jerk [m/s³].
    commanded: DVec3,
    commanded_jerk: DVec3,
    /// The velocity at the last plan [m/s].
    plan_velocity: DVec3,
    /// Control updates since the plan (the plan is re-made every `updates_per_plan`).
    since_plan: u32,
    /// `step_s / dt` (0: not known before the first update).
    updates_per_plan: u32,
    /// `Σ a dt` since the plan, `a` the acceleration the commanded thrust gives at the
    /// believed mass along the vehicle's thrust axis [m/s].
    modelled_dv: DVec3,
    /// Updates summed in it.
    modelled_updates: u32,
    /// The last command's thrust over the believed mass, `‖g e₃ − u‖` [m/s²] (`None` before
    /// the first command).
    last_specific_thrust: Option<f64>,
    /// The disturbance estimate `d̂` [m/s²].
    disturbance: DVec3,
    /// The solver ran warm (its slacks are a shifted plan).
    warm: bool,
    figures: PositionFigures,
    /// The solves' wall times, when a clock is lent (never in `figures`).
    times: SolveTimes,
    /// Every plan's QP as posed, when asked to keep them ([`Self::capture_problems`]).
    captured: Option<Vec<QpCase>>,
}

/// Margin kept inside the tilt and thrust limits, relative: a command on the constraint
/// must not read as beyond it after the extraction's rounding.
const LIMIT_MARGIN: f64 = 1e-6;

impl MpcPosition {
    /// The MPC of `config` for a vehicle with gravity `g` [m/s²], thrust limit
    /// `max_thrust_n` [N], tilt limit `max_tilt_rad` [rad] and largest roll/pitch angular
    /// acceleration `max_tilt_acceleration_rad_s2` [rad/s²] (`max_torque / inertia`).
    pub fn new(
        config: &MpcConfig,
        g: f64,
        max_thrust_n: f64,
        max_tilt_rad: f64,
        max_tilt_acceleration_rad_s2: f64,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        if !(max_tilt_acceleration_rad_s2.is_finite() && max_tilt_acceleration_rad_s2 > 0.0) {
            return Err(ConfigError::new(
                "mpc",
                format!(
                    "the vehicle's angular acceleration must be finite and > 0, got {max_tilt_acceleration_rad_s2} rad/s²"
                ),
            ));
        }
        let weights = std::array::from_fn(|j| AxisWeights {
            position: config.position_weight[j],
            velocity: config.velocity_weight[j],
            jerk: config.jerk_weight[j],
            snap: config.snap_weight[j],
        });
        let settings = Settings {
            rho: config.admm_rho * config.step_s,
            rho_jerk: config.admm_rho_jerk * config.step_s,
            rho_snap: config.admm_rho_snap * config.step_s,
            max_iterations: config.max_iterations,
            tolerance: config.tolerance,
        };
        let qp = Qp::new(config.steps(), config.step_s, weights, settings)
            .ok_or_else(|| ConfigError::new("mpc", "the terminal cost (Riccati) did not settle"))?;
        // The fallback: a critically damped PD of the position weight's bandwidth.
        let kp = DVec3::from_array(config.position_weight.map(|q| q.sqrt().min(25.0)));
        let kd = 2.0 * DVec3::new(kp.x.sqrt(), kp.y.sqrt(), kp.z.sqrt());
        Ok(Self {
            config: *config,
            qp,
            g,
            max_thrust_n: max_thrust_n * (1.0 - LIMIT_MARGIN),
            tan_tilt: (max_tilt_rad * (1.0 - LIMIT_MARGIN)).tan(),
            max_snap_m_s4: config.tilt_acceleration_share * g * max_tilt_acceleration_rad_s2,
            kp,
            kd,
            planned: false,
            plan_acceleration: DVec3::ZERO,
            plan_jerk: DVec3::ZERO,
            plan_snap: DVec3::ZERO,
            commanded: DVec3::ZERO,
            commanded_jerk: DVec3::ZERO,
            plan_velocity: DVec3::ZERO,
            since_plan: 0,
            updates_per_plan: 0,
            modelled_dv: DVec3::ZERO,
            modelled_updates: 0,
            last_specific_thrust: None,
            disturbance: DVec3::ZERO,
            warm: false,
            figures: PositionFigures::default(),
            times: SolveTimes::default(),
            captured: None,
        })
    }

    /// The disturbance acceleration it estimates, NED [m/s²].
    pub fn disturbance_m_s2(&self) -> DVec3 {
        self.disturbance
    }

    /// Keeps every plan's QP from now on ([`Self::captured`]).
    pub fn capture_problems(&mut self) {
        self.captured.get_or_insert_with(Vec::new);
    }

    /// The plans' QPs kept since [`Self::capture_problems`].
    pub fn captured(&self) -> &[QpCase] {
        self.captured.as_deref().unwrap_or(&[])
    }

    /// The last plan's commanded accelerations `a_0..a_N`, NED [m/s²].
    pub fn planned_accelerations(&self) -> &[DVec3] {
        &self.qp.acc
    }

    /// Whether the next update plans (none yet, or a plan step has passed) rather than
    /// holding the last plan's command.
    fn plans_next(&self) -> bool {
        !self.planned || self.since_plan + 1 >= self.updates_per_plan
    }

    fn limits(&self, mass_kg: f64) -> Limits {
        Limits {
            tan_tilt: self.tan_tilt,
            max_specific_thrust: self.max_thrust_n / mass_kg,
            max_down_m_s2: 0.9 * self.g,
            max_jerk_m_s3: self.config.max_jerk_m_s3,
            max_snap_m_s4: self.max_snap_m_s4,
            g: self.g,
            max_speed_m_s: self.config.max_speed_m_s,
            max_vertical_speed_m_s: self.config.max_vertical_speed_m_s,
        }
    }

    /// The command `u` brought inside the limits: the dive cap and the thrust on the
    /// vertical first (altitude first), then the horizontal part shortened to the tilt and
    /// the thrust left over.
    fn clamp_inside(&self, u: DVec3, limits: &Limits) -> DVec3 {
        let wz = (self.g - u.z)
            .max(self.g - limits.max_down_m_s2)
            .min(limits.max_specific_thrust);
        let thrust_room = (limits.max_specific_thrust * limits.max_specific_thrust - wz * wz)
            .max(0.0)
            .sqrt();
        let room = (limits.tan_tilt * wz).min(thrust_room);
        let horizontal = (u.x * u.x + u.y * u.y).sqrt();
        let f = if horizontal > room {
            room / horizontal
        } else {
            1.0
        };
        DVec3::new(u.x * f, u.y * f, self.g - wz)
    }

    /// Plans from `state` and the command being given over `preview`.
    fn plan(&mut self, preview: &ReferencePreview, state: &QuadState, limits: &Limits, dt_s: f64) {
        let n = self.qp.n;
        let (p0, v0) = (state.position_ned, state.velocity_ned);
        let (a0, j0) = (self.commanded, self.commanded_jerk);
        // The disturbance estimate from the velocity gained since the last plan against the
        // one the thrust and attitude account for (the attitude loop's lag is theirs, not a
        // disturbance).
        if self.planned && self.config.offset_free && self.modelled_updates > 0 {
            let t = f64::from(self.modelled_updates) * dt_s;
            let innovation = (v0 - self.plan_velocity - self.modelled_dv) / t - self.disturbance;
            let limit = DVec3::splat(self.config.max_disturbance_m_s2);
            self.disturbance =
                (self.disturbance + self.config.disturbance_gain * innovation).clamp(-limit, limit);
        }
        for k in 0..=n {
            let r = preview.at(k);
            self.qp.ref_position[k] = r.position_ned;
            self.qp.ref_velocity[k] = r.velocity_ned;
            self.qp.ref_acceleration[k] = r.acceleration_ned;
            self.qp.ref_jerk[k] = r.jerk_ned;
        }
        self.qp.disturbance = self.disturbance;
        if self.warm {
            self.qp.shift_warm_start();
        } else {
            self.qp.cold_start();
        }
        if let Some(cases) = &mut self.captured {
            cases.push(QpCase {
                qp: self.qp.clone(),
                x0: [p0, v0, a0, j0],
                limits: *limits,
            });
        }
        let started = self.times.start();
        let result = self.qp.solve([p0, v0, a0, j0], limits);
        self.times.stop(started);
        self.figures.solves += 1;
        self.figures.iterations += u64::from(result.iterations);
        self.figures.max_iterations = self.figures.max_iterations.max(result.iterations);
        let tolerance = 10.0 * self.config.tolerance;
        let (acceleration, jerk, snap) = if result.converged {
            self.warm = true;
            let at_snap_limit =
                (self.qp.u[0].abs() - self.qp.snap_box(0)).max_element() >= -tolerance;
            let at_jerk_limit =
                (self.qp.jerk[1].abs() - self.qp.jerk_box(1)).max_element() >= -tolerance;
            let v1 = self.qp.v[1];
            let at_speed_limit = v1.truncate().length() >= limits.max_speed_m_s - tolerance
                || v1.z.abs() >= limits.max_vertical_speed_m_s - tolerance;
            let margins = limits.input_margins(self.qp.acc[1]);
            let counts = [
                (margins.thrust <= tolerance, &mut self.figures.at_thrust),
                (margins.tilt <= tolerance, &mut self.figures.at_tilt),
                (margins.dive <= tolerance, &mut self.figures.at_dive),
                (at_speed_limit, &mut self.figures.at_speed),
                (at_jerk_limit, &mut self.figures.at_jerk),
                (at_snap_limit, &mut self.figures.at_snap),
            ];
            let mut any = false;
            for (on, count) in counts {
                *count += u64::from(on);
                any |= on;
            }
            self.figures.at_constraint += u64::from(any);
            (a0, j0, self.qp.u[0])
        } else {
            self.figures.fallbacks += 1;
            let snap = self.qp.first_step_slack();
            if snap.is_finite() {
                // Its slacks and duals are still the best start the next solve has: a run
                // of capped solves that each started cold never converged (a far set-point
                // step overshot a 3 m/s limit by 0.45 m/s so, issue 32).
                self.warm = true;
                (a0, j0, snap)
            } else {
                self.warm = false;
                let a = self.safe_command(preview, state, limits);
                (a, DVec3::ZERO, DVec3::ZERO)
            }
        };
        self.planned = true;
        self.plan_acceleration = acceleration;
        self.plan_jerk = jerk;
        self.plan_snap = snap;
        self.plan_velocity = v0;
        self.since_plan = 0;
        self.modelled_dv = DVec3::ZERO;
        self.modelled_updates = 0;
    }

    /// The plan's command `τ` after it, `a₀ + j₀ τ + s₀ τ²/2`, brought inside the limits, and
    /// its jerk `j₀ + s₀ τ` inside the jerk box; and whether the clamp moved the command by
    /// more than ten times the tolerance.
    fn plan_at(&self, tau_s: f64, limits: &Limits) -> (bool, (DVec3, DVec3)) {
        let planned = self.plan_acceleration
            + self.plan_jerk * tau_s
            + self.plan_snap * (0.5 * tau_s * tau_s);
        let u = self.clamp_inside(planned, limits);
        let clamped = (u - planned).abs().max_element() > 10.0 * self.config.tolerance;
        let jerk_box = self.qp.jerk_box(0);
        let jerk = (self.plan_jerk + self.plan_snap * tau_s).clamp(-jerk_box, jerk_box);
        (clamped, (u, jerk))
    }

    /// The fallback for a plan that is not finite: a PD on the reference now, inside the
    /// limits.
    fn safe_command(
        &self,
        preview: &ReferencePreview,
        state: &QuadState,
        limits: &Limits,
    ) -> DVec3 {
        let r = preview.now();
        let u = r.acceleration_ned
            - self.disturbance
            - self.kp * (state.position_ned - r.position_ned)
            - self.kd * (state.velocity_ned - r.velocity_ned);
        let u = if u.is_finite() { u } else { DVec3::ZERO };
        self.clamp_inside(u, limits)
    }
}

/// The acceleration a specific thrust `specific_thrust` [m/s²] gives along the vehicle's
/// thrust axis, NED [m/s²]: `g e₃ − (u_T/m̂) R_b e₃`.
fn modelled_acceleration(state: &QuadState, specific_thrust: f64, g: f64) -> DVec3 {
    let (sf, cf) = state.attitude_rpy.x.sin_cos();
    let (st, ct) = state.attitude_rpy.y.sin_cos();
    let (sp, cp) = state.attitude_rpy.z.sin_cos();
    let thrust_axis = DVec3::new(cp * cf * st + sp * sf, sp * cf * st - cp * sf, cf * ct);
    DVec3::new(0.0, 0.0, g) - thrust_axis * specific_thrust
}

impl PositionLoop for MpcPosition {
    fn preview_request(&self) -> PreviewRequest {
        if self.plans_next() {
            PreviewRequest {
                samples: self.qp.n + 1,
                step_s: self.config.step_s,
            }
        } else {
            PreviewRequest::NOW
        }
    }

    fn acceleration(
        &mut self,
        preview: &ReferencePreview,
        state: &QuadState,
        mass_kg: f64,
        dt_s: f64,
    ) -> DVec3 {
        if self.updates_per_plan == 0 {
            self.updates_per_plan = ((self.config.step_s / dt_s).round() as u32).max(1);
        }
        let limits = self.limits(mass_kg);
        if self.plans_next() {
            // The plan starts from the command the last one gives now, so that the command
            // and its jerk run on without a break.
            if self.planned {
                let tau = f64::from(self.since_plan + 1) * dt_s;
                (self.commanded, self.commanded_jerk) = self.plan_at(tau, &limits).1;
            }
            self.plan(preview, state, &limits, dt_s);
        } else {
            self.since_plan += 1;
        }
        let (clamped, (u, jerk)) = self.plan_at(f64::from(self.since_plan) * dt_s, &limits);
        self.figures.clamped += u64::from(clamped);
        (self.commanded, self.commanded_jerk) = (u, jerk);
        if self.config.offset_free {
            // The thrust over the last step: the last command's at the believed mass (the
            // extraction gives m̂ ‖g e₃ − u‖ inside the limits), not the rotors' own over m̂.
            // The two differ when the rotors lose thrust and the estimator reads the loss
            // as mass: the rotors' over m̂ made that a disturbance upwards that undid the
            // estimate (the vehicle hung 0.58 m low under a 27 % loss, issue 32's sweep).
            let specific_thrust = self
                .last_specific_thrust
                .unwrap_or(state.thrust_n / mass_kg);
            self.modelled_dv += modelled_acceleration(state, specific_thrust, self.g) * dt_s;
            self.modelled_updates += 1;
        }
        self.last_specific_thrust = Some((DVec3::new(0.0, 0.0, self.g) - u).length());
        u
    }

    fn reset(&mut self, _state: &QuadState) {
        self.planned = false;
        self.since_plan = 0;
        self.commanded = DVec3::ZERO;
        self.commanded_jerk = DVec3::ZERO;
        self.modelled_dv = DVec3::ZERO;
        self.modelled_updates = 0;
        self.last_specific_thrust = None;
        self.disturbance = DVec3::ZERO;
        self.warm = false;
    }

    fn figures(&self) -> PositionFigures {
        self.figures
    }

    fn set_solve_clock(&mut self, clock: Option<SolveClock>) {
        self.times.set_clock(clock);
    }

    fn solve_times_us(&self) -> &[f32] {
        self.times.solve_us()
    }
}
