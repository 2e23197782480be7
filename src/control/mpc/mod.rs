//! A linear MPC position loop (`control.position = "mpc"`), behind the controller seam.
//!
//! Every `step_s` it plans the commanded acceleration over `horizon_s` on the translational
//! double integrator (the QP and its solver: [`solver`]), from the sensed position and
//! velocity and a preview of the reference, with the thrust limit (at the estimated mass),
//! the tilt limit, the 0.9 g dive cap and a speed limit as constraints. Between two plans it
//! runs at the control rate: the plan's first acceleration plus a feedback that pulls the
//! vehicle back onto the predicted path of that plan (`u = u₀ − K_c (x − x̂(τ))`, `K_c` the
//! continuous-time LQR gain of the same weights, `k_p = √(q_p/r)`, `k_d = √(q_v/r + 2 k_p)`),
//! brought back inside the same limits when the feedback pushes past them (counted). The
//! output goes to the controller's thrust/attitude extraction and attitude loop.
//!
//! **Offset-free.** With `offset_free` the model carries a disturbance acceleration `d̂`
//! estimated from the tracking itself: at each plan, the velocity gained since the last plan
//! against the one predicted from the commands and `d̂`, `d̂ ← d̂ + γ (Δv − Δv̂)/T`. An
//! unknown load (a mass the estimator has not learnt yet) or a steady wind is such a
//! disturbance; with it integrated, neither leaves a steady error.
//!
//! **Failures.** A solve that does not converge within `max_iterations` (a fixed count:
//! runs stay bit-identical) or gives a non-finite plan falls back to the safe command, the
//! LQR law on the reference brought inside the limits, and is counted; its warm start is
//! forgotten.

pub(crate) mod solver;
#[cfg(test)]
mod tests;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::dynamics::{ConfigError, QuadState};

use super::position::{PositionFigures, PositionLoop, PreviewRequest, ReferencePreview};
use solver::{Limits, Qp, Settings};

/// The MPC's settings (scenario section `[control.mpc]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MpcConfig {
    /// Planning step `h`, also the time between two plans [s]; a multiple of the control
    /// period.
    pub step_s: f64,
    /// Horizon [s]: `N = horizon_s / step_s` steps (a whole number).
    pub horizon_s: f64,
    /// Position weight `q_p` per axis x, y, z (NED) [1/s⁴] (relative to `r`).
    pub position_weight: [f64; 3],
    /// Velocity weight `q_v` per axis [1/s²].
    pub velocity_weight: [f64; 3],
    /// Acceleration weight `r` per axis [-] (on the deviation from the reference's).
    pub acceleration_weight: [f64; 3],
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
    /// Solver tolerance on the primal and dual residuals [m/s², m/s].
    pub tolerance: f64,
    /// ADMM penalty `ρ` (in the units of the acceleration weight) [-].
    pub admm_rho: f64,
    /// Between two plans, add the feedback that pulls the vehicle onto the plan's predicted
    /// path (off: the plan's first acceleration is held).
    pub feedback_between_plans: bool,
}

impl Default for MpcConfig {
    fn default() -> Self {
        Self {
            step_s: 0.05,
            horizon_s: 1.0,
            position_weight: [25.0, 25.0, 100.0],
            velocity_weight: [4.0, 4.0, 9.0],
            acceleration_weight: [1.0, 1.0, 1.0],
            max_speed_m_s: 5.0,
            max_vertical_speed_m_s: 4.0,
            offset_free: true,
            disturbance_gain: 0.15,
            max_disturbance_m_s2: 5.0,
            max_iterations: 100,
            tolerance: 1e-3,
            admm_rho: 10.0,
            feedback_between_plans: true,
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
            positive(&format!("acceleration_weight[{i}]"), self.acceleration_weight[i])?;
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

/// The plan being flown between two solves.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Plan {
    /// Where it started, NED [m], [m/s].
    p0: DVec3,
    v0: DVec3,
    /// Its first acceleration (commanded) [m/s²].
    u0: DVec3,
    /// The disturbance it assumed [m/s²].
    disturbance: DVec3,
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
    /// Continuous-time LQR gains of the feedback between plans.
    kp: DVec3,
    kd: DVec3,
    plan: Option<Plan>,
    /// Control updates since the plan (the plan is re-made every `updates_per_plan`).
    since_plan: u32,
    /// `step_s / dt` (0: not known before the first update).
    updates_per_plan: u32,
    /// `Σ a dt` since the plan, `a` the acceleration the vehicle's thrust and attitude give
    /// at the believed mass [m/s].
    modelled_dv: DVec3,
    /// Updates summed in it.
    modelled_updates: u32,
    /// The disturbance estimate `d̂` [m/s²].
    disturbance: DVec3,
    /// The solver ran warm (its slacks are a shifted plan).
    warm: bool,
    figures: PositionFigures,
}

/// Margin kept inside the tilt and thrust limits, relative: a command on the constraint
/// must not read as beyond it after the extraction's rounding.
const LIMIT_MARGIN: f64 = 1e-6;

impl MpcPosition {
    /// The MPC of `config` for a vehicle with gravity `g` [m/s²], thrust limit
    /// `max_thrust_n` [N] and tilt limit `max_tilt_rad` [rad].
    pub fn new(
        config: &MpcConfig,
        g: f64,
        max_thrust_n: f64,
        max_tilt_rad: f64,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        let weights = std::array::from_fn(|j| {
            [
                config.position_weight[j],
                config.velocity_weight[j],
                config.acceleration_weight[j],
            ]
        });
        let settings = Settings {
            rho: config.admm_rho * config.step_s,
            max_iterations: config.max_iterations,
            tolerance: config.tolerance,
        };
        let qp = Qp::new(config.steps(), config.step_s, weights, settings).ok_or_else(|| {
            ConfigError::new("mpc", "the terminal cost (Riccati) did not settle")
        })?;
        let kp = DVec3::from_array(std::array::from_fn(|j| {
            (config.position_weight[j] / config.acceleration_weight[j]).sqrt()
        }));
        let kd = DVec3::from_array(std::array::from_fn(|j| {
            (config.velocity_weight[j] / config.acceleration_weight[j] + 2.0 * kp[j]).sqrt()
        }));
        Ok(Self {
            config: *config,
            qp,
            g,
            max_thrust_n: max_thrust_n * (1.0 - LIMIT_MARGIN),
            tan_tilt: (max_tilt_rad * (1.0 - LIMIT_MARGIN)).tan(),
            kp,
            kd,
            plan: None,
            since_plan: 0,
            updates_per_plan: 0,
            modelled_dv: DVec3::ZERO,
            modelled_updates: 0,
            disturbance: DVec3::ZERO,
            warm: false,
            figures: PositionFigures::default(),
        })
    }

    /// The disturbance acceleration it estimates, NED [m/s²].
    pub fn disturbance_m_s2(&self) -> DVec3 {
        self.disturbance
    }

    /// The plan's predicted accelerations `u_0..u_{N−1}` of the last solve, NED [m/s²].
    pub fn planned_accelerations(&self) -> &[DVec3] {
        &self.qp.u
    }

    fn limits(&self, mass_kg: f64) -> Limits {
        Limits {
            tan_tilt: self.tan_tilt,
            max_specific_thrust: self.max_thrust_n / mass_kg,
            max_down_m_s2: 0.9 * self.g,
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

    /// Plans from `state` over `preview`; returns the plan's first acceleration.
    fn plan(
        &mut self,
        preview: &ReferencePreview,
        state: &QuadState,
        limits: &Limits,
        dt_s: f64,
    ) -> DVec3 {
        let n = self.qp.n;
        let (p0, v0) = (state.position_ned, state.velocity_ned);
        // The disturbance estimate from the velocity gained since the last plan against the
        // one the thrust and attitude account for (the attitude loop's lag is theirs, not a
        // disturbance).
        if let Some(plan) = self.plan
            && self.config.offset_free
            && self.modelled_updates > 0
        {
            let t = f64::from(self.modelled_updates) * dt_s;
            let innovation = (v0 - plan.v0 - self.modelled_dv) / t - self.disturbance;
            let limit = DVec3::splat(self.config.max_disturbance_m_s2);
            self.disturbance = (self.disturbance + self.config.disturbance_gain * innovation)
                .clamp(-limit, limit);
        }
        for k in 0..=n {
            let r = preview.at(k);
            self.qp.ref_position[k] = r.position_ned;
            self.qp.ref_velocity[k] = r.velocity_ned;
            if k < n {
                self.qp.ref_acceleration[k] = r.acceleration_ned;
            }
        }
        self.qp.disturbance = self.disturbance;
        if self.warm {
            self.qp.shift_warm_start();
        } else {
            self.qp.cold_start();
        }
        let result = self.qp.solve(p0, v0, limits);
        self.figures.solves += 1;
        self.figures.iterations += u64::from(result.iterations);
        self.figures.max_iterations = self.figures.max_iterations.max(result.iterations);
        let u0 = if result.converged {
            self.warm = true;
            let u0 = self.qp.u[0];
            if limits.input_margin(u0) <= 10.0 * self.config.tolerance {
                self.figures.at_constraint += 1;
            }
            u0
        } else {
            if std::env::var("MPC_DEBUG").is_ok() && self.figures.fallbacks < 3 {
                eprintln!("fallback at solve {}: p {:.3} v {:.3} d {:.3} it {} u0 {:.3} v1 {:.3}", self.figures.solves, p0, v0, self.disturbance, result.iterations, self.qp.u[0], self.qp.v[1]);
            }
            self.figures.fallbacks += 1;
            self.warm = false;
            self.safe_command(preview, state, limits)
        };
        self.plan = Some(Plan {
            p0,
            v0,
            u0,
            disturbance: self.disturbance,
        });
        self.since_plan = 0;
        self.modelled_dv = DVec3::ZERO;
        self.modelled_updates = 0;
        u0
    }

    /// The fallback: the LQR law on the reference now, inside the limits.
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

/// The acceleration the vehicle's thrust and attitude give at mass `mass_kg`, NED [m/s²]:
/// `g e₃ − (u_T/m) R_b e₃`.
fn modelled_acceleration(state: &QuadState, mass_kg: f64, g: f64) -> DVec3 {
    let (sf, cf) = state.attitude_rpy.x.sin_cos();
    let (st, ct) = state.attitude_rpy.y.sin_cos();
    let (sp, cp) = state.attitude_rpy.z.sin_cos();
    let thrust_axis = DVec3::new(cp * cf * st + sp * sf, sp * cf * st - cp * sf, cf * ct);
    DVec3::new(0.0, 0.0, g) - thrust_axis * (state.thrust_n / mass_kg)
}

impl PositionLoop for MpcPosition {
    fn preview_request(&self) -> PreviewRequest {
        if self.plan.is_none() || self.since_plan + 1 >= self.updates_per_plan {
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
        let replan = match self.plan {
            None => true,
            Some(_) => self.since_plan + 1 >= self.updates_per_plan,
        };
        let u = if replan {
            self.plan(preview, state, &limits, dt_s)
        } else {
            self.since_plan += 1;
            let plan = self.plan.unwrap_or_default();
            let tau = f64::from(self.since_plan) * dt_s;
            let a = plan.u0 + plan.disturbance;
            let p_hat = plan.p0 + plan.v0 * tau + 0.5 * a * tau * tau;
            let v_hat = plan.v0 + a * tau;
            let u = if self.config.feedback_between_plans {
                plan.u0
                    - self.kp * (state.position_ned - p_hat)
                    - self.kd * (state.velocity_ned - v_hat)
            } else {
                plan.u0
            };
            let inside = self.clamp_inside(u, &limits);
            if (inside - u).abs().max_element() > 1e-9 {
                self.figures.clamped += 1;
            }
            inside
        };
        if self.config.offset_free {
            self.modelled_dv += modelled_acceleration(state, mass_kg, self.g) * dt_s;
            self.modelled_updates += 1;
        }
        u
    }

    fn reset(&mut self, _state: &QuadState) {
        self.plan = None;
        self.since_plan = 0;
        self.modelled_dv = DVec3::ZERO;
        self.modelled_updates = 0;
        self.disturbance = DVec3::ZERO;
        self.warm = false;
    }

    fn figures(&self) -> PositionFigures {
        self.figures
    }
}
