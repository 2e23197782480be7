//! The controller seam: the position loop behind one interface.
//!
//! A position loop turns a preview of the reference, the (sensed) state and the estimated
//! mass into the desired acceleration `μ_d` (NED [m/s²]); the thrust/attitude extraction and
//! the attitude loop of [`super::HierarchicalController`] do the rest, whichever loop it is.
//! Two are built in ([`PositionKind`]): the report's PD ([`PdPosition`], the default, bit for
//! bit the loop it always was) and the linear MPC (`MpcPosition` in `mpc`); a user plugs
//! in their own through [`PositionController::custom`], as with estimators.
//!
//! The preview: at every update the loop says how many samples it wants and how far apart
//! ([`PositionLoop::preview_request`]); the caller samples the reference at `now + k · step`
//! (`k = 0..samples`, the leg clock and its speed factor followed) and hands them over. The
//! PD asks for one (now); the MPC asks for its horizon only at the updates where it plans.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::dynamics::QuadState;
use crate::trajectory::ReferenceSample;

use super::ControllerConfig;
use super::solve_timing::SolveClock;

/// The reference over a position loop's horizon: `samples[k]` is the reference `k · step_s`
/// after now (`samples[0]`: now). Never empty.
#[derive(Debug, Clone, Copy)]
pub struct ReferencePreview<'a> {
    samples: &'a [ReferenceSample],
    step_s: f64,
}

impl<'a> ReferencePreview<'a> {
    /// A preview of `samples` spaced `step_s` [s] apart; `None` if `samples` is empty.
    pub fn new(samples: &'a [ReferenceSample], step_s: f64) -> Option<Self> {
        (!samples.is_empty()).then_some(Self { samples, step_s })
    }

    /// A preview of the present only.
    pub fn now_only(sample: &'a ReferenceSample) -> Self {
        Self {
            samples: std::slice::from_ref(sample),
            step_s: 0.0,
        }
    }

    /// The reference now.
    pub fn now(&self) -> &ReferenceSample {
        &self.samples[0]
    }

    /// Every sample, now first.
    pub fn samples(&self) -> &[ReferenceSample] {
        self.samples
    }

    /// Sample `k`, or the last one when the preview is shorter (a reference that holds its
    /// last sample).
    pub fn at(&self, k: usize) -> &ReferenceSample {
        &self.samples[k.min(self.samples.len() - 1)]
    }

    /// Spacing of the samples [s] (0 for a preview of the present only).
    pub fn step_s(&self) -> f64 {
        self.step_s
    }
}

/// How much preview a position loop wants at its next update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreviewRequest {
    /// Number of samples, now included (≥ 1).
    pub samples: usize,
    /// Their spacing [s].
    pub step_s: f64,
}

impl PreviewRequest {
    /// The present only.
    pub const NOW: PreviewRequest = PreviewRequest {
        samples: 1,
        step_s: 0.0,
    };
}

/// Deterministic counters a position loop keeps (the MPC's; zero for the PD). In the JSON
/// with `mean_iterations` (iterations over solves, 0 without a solve) beside them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(into = "PositionFiguresJson")]
pub struct PositionFigures {
    /// Optimisations run.
    pub solves: u64,
    /// Solver iterations over all solves.
    pub iterations: u64,
    /// Most iterations in one solve.
    pub max_iterations: u32,
    /// Solves that did not converge within the iteration cap (or were not finite) and fell
    /// back to the safe command.
    pub fallbacks: u64,
    /// Solves whose first step lies on a constraint (the next commanded acceleration on the
    /// thrust, tilt or 0.9 g dive limit, the jerk on its limit, or the next velocity on the
    /// speed limit), within ten times the tolerance.
    pub at_constraint: u64,
    /// Of the converged solves, those whose next commanded acceleration is on the thrust
    /// limit `f_max / m̂` (within ten times the tolerance; a solve may count in several).
    pub at_thrust: u64,
    /// ... on the tilt limit.
    pub at_tilt: u64,
    /// ... on the 0.9 g dive cap.
    pub at_dive: u64,
    /// ... whose next velocity is on the horizontal or vertical speed limit.
    pub at_speed: u64,
    /// ... whose next jerk is on the jerk limit.
    pub at_jerk: u64,
    /// ... whose first snap is on the snap limit.
    pub at_snap: u64,
    /// Updates whose command between two solves (plan plus feedback) had to be brought back
    /// inside the limits.
    pub clamped: u64,
}

impl PositionFigures {
    /// Solver iterations per solve (0 without a solve).
    pub fn mean_iterations(&self) -> f64 {
        if self.solves == 0 {
            0.0
        } else {
            self.iterations as f64 / self.solves as f64
        }
    }
}

/// [`PositionFigures`] as the JSON writes it: its counters and the mean iterations.
#[derive(Serialize)]
struct PositionFiguresJson {
    solves: u64,
    iterations: u64,
    mean_iterations: f64,
    max_iterations: u32,
    fallbacks: u64,
    at_constraint: u64,
    at_thrust: u64,
    at_tilt: u64,
    at_dive: u64,
    at_speed: u64,
    at_jerk: u64,
    at_snap: u64,
    clamped: u64,
}

impl From<PositionFigures> for PositionFiguresJson {
    fn from(f: PositionFigures) -> Self {
        Self {
            solves: f.solves,
            iterations: f.iterations,
            mean_iterations: f.mean_iterations(),
            max_iterations: f.max_iterations,
            fallbacks: f.fallbacks,
            at_constraint: f.at_constraint,
            at_thrust: f.at_thrust,
            at_tilt: f.at_tilt,
            at_dive: f.at_dive,
            at_speed: f.at_speed,
            at_jerk: f.at_jerk,
            at_snap: f.at_snap,
            clamped: f.clamped,
        }
    }
}

/// The position loop's interface.
pub trait PositionLoop {
    /// The preview the next update needs (default: the present only).
    fn preview_request(&self) -> PreviewRequest {
        PreviewRequest::NOW
    }

    /// One update: the desired acceleration `μ_d`, NED [m/s²], to hold over the next `dt_s`.
    /// `mass_kg` is the total mass the controller believes in (floored; the plant's never
    /// enters); the extraction caps `μ_z` at `0.9 g` afterwards.
    fn acceleration(
        &mut self,
        preview: &ReferencePreview,
        state: &QuadState,
        mass_kg: f64,
        dt_s: f64,
    ) -> DVec3;

    /// Restarts at `state` (take-off): integrators and plans forgotten.
    fn reset(&mut self, state: &QuadState);

    /// The estimator's latest horizontal disturbance force, world NED [N] (default: ignored).
    fn set_disturbance_force(&mut self, _force_ned: DVec3) {}

    /// Its counters (default: none).
    fn figures(&self) -> PositionFigures {
        PositionFigures::default()
    }

    /// Times its solves with the caller's clock (`None`: stops; default: nothing to time).
    fn set_solve_clock(&mut self, _clock: Option<SolveClock>) {}

    /// The wall time of each solve timed so far [µs] (default: none). Never part of
    /// [`Self::figures`]: a run's deterministic figures must not see a clock.
    fn solve_times_us(&self) -> &[f32] {
        &[]
    }
}

/// Which position loop runs (`control.position`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PositionKind {
    /// The report's PD (with the optional integral and disturbance feed-forward).
    #[default]
    Pd,
    /// The linear MPC of [`super::mpc`].
    Mpc,
}

impl PositionKind {
    /// `pd` or `mpc`, as the scenario key writes it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Pd => "pd",
            Self::Mpc => "mpc",
        }
    }
}

/// The report's position PD: `μ_d = −K_p e_p − K_d ė_p + p̈_d`, with the optional integral
/// (`position_ki`) and the disturbance feed-forward.
#[derive(Debug, Clone)]
pub struct PdPosition {
    kp_pos: DVec3,
    kd_pos: DVec3,
    ki_pos: DVec3,
    /// Per-axis bound of `|k_i ∫ e_p dt|` [m/s²].
    integral_limit_m_s2: f64,
    /// `∫ e_p dt` since the last reset [m·s].
    position_error_integral: DVec3,
    /// Feed [`Self::disturbance_force_ned`] forward.
    disturbance_feedforward: bool,
    /// The estimator's last horizontal disturbance force, world NED [N].
    disturbance_force_ned: DVec3,
    /// Its lagged copy, the force fed forward [N].
    disturbance_fed_ned: DVec3,
    /// Bandwidth of that lag [rad/s].
    disturbance_lowpass_rad_s: f64,
    /// The lag's step `(dt [s], 1 − e^{−ω dt})`, kept so that the control loop takes the
    /// exponential once, not at every step (NaN dt: not yet computed).
    disturbance_blend: (f64, f64),
}

impl PdPosition {
    /// The PD of `config` (validated by the caller).
    pub fn new(config: &ControllerConfig) -> Self {
        let g = &config.gains.position;
        Self {
            kp_pos: DVec3::new(g[0].kp, g[1].kp, g[2].kp),
            kd_pos: DVec3::new(g[0].kd, g[1].kd, g[2].kd),
            ki_pos: DVec3::from_array(config.position_ki),
            integral_limit_m_s2: config.position_integral_limit_m_s2,
            position_error_integral: DVec3::ZERO,
            disturbance_feedforward: config.disturbance_feedforward,
            disturbance_force_ned: DVec3::ZERO,
            disturbance_fed_ned: DVec3::ZERO,
            disturbance_lowpass_rad_s: config.disturbance_lowpass_rad_s,
            disturbance_blend: (f64::NAN, 0.0),
        }
    }

    /// The integral term `k_i ∫ e_p dt` after adding `e_p` over `dt_s` [m/s²]; on an axis
    /// where it reaches the limit the integral is held there (no windup).
    fn integral_term(&mut self, e_p: DVec3, dt_s: f64) -> DVec3 {
        let integral = self.position_error_integral + e_p * dt_s;
        let limit = DVec3::splat(self.integral_limit_m_s2);
        let term = (self.ki_pos * integral).clamp(-limit, limit);
        // Where k_i is 0 the integral stays 0; elsewhere it is what gives the clamped term.
        self.position_error_integral = DVec3::select(
            self.ki_pos.cmpgt(DVec3::ZERO),
            term / self.ki_pos,
            DVec3::ZERO,
        );
        term
    }
}

impl PositionLoop for PdPosition {
    fn acceleration(
        &mut self,
        preview: &ReferencePreview,
        state: &QuadState,
        mass_kg: f64,
        dt_s: f64,
    ) -> DVec3 {
        let reference = preview.now();
        let e_p = state.position_ned - reference.position_ned;
        let e_v = state.velocity_ned - reference.velocity_ned;
        let mut mu = -self.kp_pos * e_p - self.kd_pos * e_v + reference.acceleration_ned;
        if self.ki_pos != DVec3::ZERO {
            mu -= self.integral_term(e_p, dt_s);
        }
        if self.disturbance_feedforward {
            if self.disturbance_blend.0 != dt_s {
                let blend = 1.0 - (-self.disturbance_lowpass_rad_s * dt_s).exp();
                self.disturbance_blend = (dt_s, blend);
            }
            self.disturbance_fed_ned +=
                self.disturbance_blend.1 * (self.disturbance_force_ned - self.disturbance_fed_ned);
            mu -= self.disturbance_fed_ned / mass_kg;
        }
        mu
    }

    fn reset(&mut self, _state: &QuadState) {
        self.position_error_integral = DVec3::ZERO;
    }

    fn set_disturbance_force(&mut self, force_ned: DVec3) {
        self.disturbance_force_ned = DVec3::new(force_ned.x, force_ned.y, 0.0);
    }
}

/// What a user's position loop must be to fly in a mission: a [`PositionLoop`] that can be
/// cloned (a UAV's software restart copies it), shared with an actor, printed. Every
/// `Clone + Send + Sync + Debug + 'static` loop is one.
pub trait UserPosition: PositionLoop + Send + Sync + std::fmt::Debug {
    /// A boxed copy.
    fn box_clone(&self) -> Box<dyn UserPosition>;
}

impl<T: PositionLoop + Clone + Send + Sync + std::fmt::Debug + 'static> UserPosition for T {
    fn box_clone(&self) -> Box<dyn UserPosition> {
        Box::new(self.clone())
    }
}

/// A boxed [`UserPosition`] (the `Custom` variant of `PositionController`).
#[derive(Debug)]
pub struct CustomPosition(pub Box<dyn UserPosition>);

impl Clone for CustomPosition {
    fn clone(&self) -> Self {
        CustomPosition(self.0.box_clone())
    }
}

/// What the controller counted since it was built (deterministic).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct ControlFigures {
    /// Which position loop (`None`: a user's own).
    pub position: Option<PositionKind>,
    /// Controller updates.
    pub commands: u64,
    /// Commands the extraction had to clip: a tilt set-point beyond `max_tilt_rad`, or a
    /// thrust beyond `max_thrust_n` (the plant clamps it).
    pub beyond_limits: u64,
    /// The position loop's own counters.
    pub loop_figures: PositionFigures,
    /// Swing damping's counters, when it is on (`control.swing_damping`, a UAV carrying on a
    /// cable: `mission/vehicle/swing_damping.rs`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub swing_damping: Option<crate::control::swing::SwingDampingFigures>,
}

impl ControlFigures {
    /// Whether these are the PD's.
    pub fn is_pd(&self) -> bool {
        self.position == Some(PositionKind::Pd)
    }

    /// Whether these are the plain PD's, without swing damping (kept out of the summary's
    /// JSON).
    pub fn is_plain_pd(&self) -> bool {
        self.is_pd() && self.swing_damping.is_none()
    }
}
