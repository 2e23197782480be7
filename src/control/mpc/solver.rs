//! The MPC's quadratic program and its structure-exploiting solver: ADMM whose primal step
//! is a Riccati pass with cached gains (the TinyMPC scheme, Nguyen et al., arXiv 2310.16985).
//!
//! **The model, per axis** `j` (x, y, z NED): position, velocity, the commanded
//! acceleration `a` and its rate `ȧ` (the jerk), driven by the snap `u`, plus the
//! disturbance acceleration `d̂`: `ṗ = v`, `v̇ = a + d̂`, `ȧ = j`, `j̇ = u`, exact over the
//! step `h` ([`AxisModel`]). Why the snap: the commanded acceleration sets the tilt
//! set-point (`a_xy ≈ g tan θ`), so its second derivative sets the angular acceleration the
//! attitude loop must give (`θ̈ ≈ ä/g`). At the report's 800 rad/s attitude filter the
//! vehicle follows the set-point within a couple of milliseconds *if* the rotors have the
//! torque; a plan of the jerk (a first version) bent the set-point at every plan, each bend an
//! impulse of angular acceleration far beyond the default vehicle's 8 rad/s² (2 N·m on
//! 0.24 kg·m²), and paper-test1 failed. Planning the snap with a snap limit keeps the
//! command's jerk continuous and its angular acceleration inside what the rotors have, so
//! the model (the command is the acceleration) holds. In deviations from the reference
//! (`r_k = (p, v, p̈ − d̂, p⃛)_ref`, `ū_k = (p⃛_ref,k+1 − p⃛_ref,k)/h`, `δx = x − r`,
//! `δu = u − ū`):
//!
//! ```text
//! min  Σ_{k<N} h (q_p δp_k² + q_v δv_k² + q_j δj_k² + r δu_k²) + δx_Nᵀ P_f δx_N
//! s.t. δx_{k+1} = A δx_k + B δu_k + c_k,   c_k = A r_k + B ū_k + e d̂ − r_{k+1}
//!      a_k ∈ 𝒰 = { w = (a_x, a_y, g − a_z) : ‖w_xy‖ ≤ tan θ_max w_z, ‖w‖ ≤ f_max / m̂ }
//!      a_z,k ≤ 0.9 g
//!      ‖v_xy,k‖ ≤ v_max,  |v_z,k| ≤ v_z,max,  |j_x,k|, |j_y,k| ≤ j_max   (k = 1..N)
//!      |u_x,k|, |u_y,k| ≤ s_max                                   (k = 0..N−1)
//! ```
//!
//! `P_f` is the discrete algebraic Riccati solution of the same weights, so that without
//! constraints the first input is the LQR law whatever `N` (Bellman). `𝒰` is exact: the
//! thrust `m̂‖w‖` is within its limit and the tilt within `θ_max` (roll `asin` and pitch
//! `atan` of the extraction are both below `atan(‖w_xy‖/w_z)`), whatever the yaw; and since
//! it is convex, the command between two knots is inside it up to the curvature of one step
//! (the caller clamps it there and counts it).
//!
//! **ADMM** (scaled form): one slack copy per set (`𝒰`, the dive cap, the speed set, the
//! jerk box on the states; the snap box on the inputs), each with a closed-form projection:
//! `𝒰` is a cone intersected with a ball centred at its apex, so its projection is the ball's
//! after the cone's. The primal step is the LQ problem with the penalties added, which the
//! Riccati recursion solves in `O(N)` per axis with gains computed once (the penalties are
//! the same at every iteration; only the linear terms change). The cost is separable per
//! axis: the three axes couple only through the slacks. Iterations stop when the primal
//! residual `max|x − s|` and the slacks' change are below the tolerance, or at the cap (a
//! fixed number, never a clock).

use glam::DVec3;

pub(crate) use super::limits::Limits;
pub(crate) use super::model::{AxisModel, M4, NX, StepGain, V4};
use super::model::{dot, mat_t_vec, mat_vec};

/// The solver's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Settings {
    /// Per-step ADMM penalty of the acceleration and velocity copies (thrust/tilt, dive,
    /// speed) (`h ρ`).
    pub rho: f64,
    /// Per-step ADMM penalty of the jerk copy.
    pub rho_jerk: f64,
    /// Per-step ADMM penalty of the snap copy.
    pub rho_snap: f64,
    /// Iteration cap.
    pub max_iterations: u32,
    /// Primal residual and slack-change tolerance [m/s², m/s].
    pub tolerance: f64,
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SolveResult {
    /// Iterations spent.
    pub iterations: u32,
    /// Both residuals within the tolerance, and the plan finite.
    pub converged: bool,
}

/// The smallest `tan θ` the vertical's jerk and snap boxes are divided by (at hover: 20
/// times the horizontal limits).
const TAN_FLOOR: f64 = 0.05;

/// Stage weights of one axis (continuous-time units: the stage cost is `h` times them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AxisWeights {
    /// `q_p` [1/m²].
    pub position: f64,
    /// `q_v` [s²/m²].
    pub velocity: f64,
    /// `q_j` on the jerk's deviation [s⁶/m²].
    pub jerk: f64,
    /// `r` on the snap's deviation [s⁸/m²].
    pub snap: f64,
}

/// The QP of one horizon and its ADMM state (kept between solves for the warm start).
#[derive(Debug, Clone)]
pub(crate) struct Qp {
    pub n: usize,
    pub h: f64,
    pub model: AxisModel,
    /// Stage weights per axis `h (q_p, q_v, 0, q_j)` and `h r`.
    pub q: [V4; 3],
    pub r: [f64; 3],
    /// Terminal cost per axis (the DARE solution).
    pub terminal: [M4; 3],
    /// Penalised Riccati gains per axis and step.
    gains: [Vec<StepGain>; 3],
    /// Penalised cost-to-go per axis, `P_{k+1}` at index k.
    cost_to_go: [Vec<M4>; 3],
    pub settings: Settings,
    // The problem data of this solve (absolute NED), set by the caller.
    /// Reference positions, velocities, accelerations and jerks (k = 0..N).
    pub ref_position: Vec<DVec3>,
    pub ref_velocity: Vec<DVec3>,
    pub ref_acceleration: Vec<DVec3>,
    pub ref_jerk: Vec<DVec3>,
    /// Disturbance acceleration estimate [m/s²].
    pub disturbance: DVec3,
    // Iterates.
    /// Inputs `u_k`: the snap (absolute) [m/s⁴].
    pub u: Vec<DVec3>,
    /// Predicted velocities `v_k`, commanded accelerations `a_k` and their jerks `j_k`,
    /// k = 0..N.
    pub v: Vec<DVec3>,
    pub acc: Vec<DVec3>,
    pub jerk: Vec<DVec3>,
    s_thrust: Vec<DVec3>,
    y_thrust: Vec<DVec3>,
    s_dive: Vec<f64>,
    y_dive: Vec<f64>,
    s_speed: Vec<DVec3>,
    y_speed: Vec<DVec3>,
    s_jerk: Vec<DVec3>,
    y_jerk: Vec<DVec3>,
    s_snap: Vec<DVec3>,
    y_snap: Vec<DVec3>,
    /// Scratch: the feed-forward `d_k` per axis.
    feed: Vec<[f64; 3]>,
    /// Scratch, per axis, set once per solve ([`Self::prepare`]) because the iterations
    /// only change the slacks and duals: the reference states `r_k` (k = 0..N), the nominal
    /// inputs `ū_k`, the gaps `c_k` and `P_{k+1} c_k` (k < N).
    refs: [Vec<V4>; 3],
    nominal: [Vec<f64>; 3],
    gap: [Vec<V4>; 3],
    cost_gap: [Vec<V4>; 3],
    /// Scratch: the jerk box at step k (k = 0..N) and the snap box of step k (k < N),
    /// per axis, set at the start of a solve ([`Self::set_boxes`]).
    jerk_box: Vec<DVec3>,
    snap_box: Vec<DVec3>,
}

impl Qp {
    /// The QP of `n` steps of `h` with `weights` per axis; `None` if a terminal cost does not
    /// settle.
    pub fn new(n: usize, h: f64, weights: [AxisWeights; 3], settings: Settings) -> Option<Qp> {
        let model = AxisModel::new(h);
        let q = weights.map(|w| [w.position * h, w.velocity * h, 0.0, w.jerk * h]);
        let r = weights.map(|w| w.snap * h);
        let mut terminal = [[[0.0; NX]; NX]; 3];
        for j in 0..3 {
            terminal[j] = model.dare(q[j], r[j])?;
        }
        let mut qp = Qp {
            n,
            h,
            model,
            q,
            r,
            terminal,
            gains: Default::default(),
            cost_to_go: Default::default(),
            settings,
            ref_position: vec![DVec3::ZERO; n + 1],
            ref_velocity: vec![DVec3::ZERO; n + 1],
            ref_acceleration: vec![DVec3::ZERO; n + 1],
            ref_jerk: vec![DVec3::ZERO; n + 1],
            disturbance: DVec3::ZERO,
            u: vec![DVec3::ZERO; n],
            v: vec![DVec3::ZERO; n + 1],
            acc: vec![DVec3::ZERO; n + 1],
            jerk: vec![DVec3::ZERO; n + 1],
            s_thrust: vec![DVec3::ZERO; n + 1],
            y_thrust: vec![DVec3::ZERO; n + 1],
            s_dive: vec![0.0; n + 1],
            y_dive: vec![0.0; n + 1],
            s_speed: vec![DVec3::ZERO; n + 1],
            y_speed: vec![DVec3::ZERO; n + 1],
            s_jerk: vec![DVec3::ZERO; n + 1],
            y_jerk: vec![DVec3::ZERO; n + 1],
            s_snap: vec![DVec3::ZERO; n],
            y_snap: vec![DVec3::ZERO; n],
            feed: vec![[0.0; 3]; n],
            refs: std::array::from_fn(|_| vec![[0.0; NX]; n + 1]),
            nominal: std::array::from_fn(|_| vec![0.0; n]),
            gap: std::array::from_fn(|_| vec![[0.0; NX]; n]),
            cost_gap: std::array::from_fn(|_| vec![[0.0; NX]; n]),
            jerk_box: vec![DVec3::ZERO; n + 1],
            snap_box: vec![DVec3::ZERO; n],
        };
        qp.cache_gains(settings.rho, settings.rho_jerk, settings.rho_snap);
        Some(qp)
    }

    /// Penalised gains for penalties `rho` (acceleration and velocity copies), `rho_jerk`
    /// (jerk copies) and `rho_snap` (snap copies) (all 0: the plain unconstrained LQ
    /// problem).
    pub fn cache_gains(&mut self, rho: f64, rho_jerk: f64, rho_snap: f64) {
        for j in 0..3 {
            // State copies at k = 1..N: speed (v), thrust/tilt (a), on z the dive cap (a),
            // and the jerk box (j); input copies: the snap box.
            let acc_copies = if j == 2 { 2.0 } else { 1.0 };
            let r_pen = self.r[j] + rho_snap;
            let penalised = |mut q: V4| {
                q[1] += rho;
                q[2] += rho * acc_copies;
                q[3] += rho_jerk;
                q
            };
            let mut p = self.terminal[j];
            let pen = penalised([0.0; NX]);
            for i in 0..NX {
                p[i][i] += pen[i];
            }
            let mut gains = vec![StepGain::default(); self.n];
            let mut ctg = vec![[[0.0; NX]; NX]; self.n];
            for k in (0..self.n).rev() {
                ctg[k] = p;
                let q = if k >= 1 {
                    penalised(self.q[j])
                } else {
                    self.q[j]
                };
                let (gain, prev) = self.model.riccati_step(&p, q, r_pen);
                gains[k] = gain;
                p = prev;
            }
            self.gains[j] = gains;
            self.cost_to_go[j] = ctg;
        }
    }

    /// The first step's gain on axis `j` (tests).
    #[cfg(test)]
    pub fn first_gain(&self, j: usize) -> StepGain {
        self.gains[j][0]
    }

    /// Reference state `r_k` on axis `j`: `(p, v, p̈ − d̂, p⃛)`.
    #[inline]
    pub fn reference_state(&self, k: usize, j: usize) -> V4 {
        self.reference(k, j)
    }

    #[inline]
    fn reference(&self, k: usize, j: usize) -> V4 {
        [
            self.ref_position[k][j],
            self.ref_velocity[k][j],
            self.ref_acceleration[k][j] - self.disturbance[j],
            self.ref_jerk[k][j],
        ]
    }

    /// Nominal input `ū_k` on axis `j` (k < N): the reference's snap over the step, from its
    /// jerks at both ends.
    #[inline]
    pub fn nominal_input(&self, k: usize, j: usize) -> f64 {
        (self.ref_jerk[k + 1][j] - self.ref_jerk[k][j]) / self.h
    }

    /// `c_k = A r_k + B ū_k + e d̂ − r_{k+1}` on axis `j`: how far the reference itself
    /// leaves the model (0 for a hold).
    #[inline]
    fn reference_gap(&self, k: usize, j: usize) -> V4 {
        let next = self.model.step(
            self.reference(k, j),
            self.nominal_input(k, j),
            self.disturbance[j],
        );
        let r1 = self.reference(k + 1, j);
        std::array::from_fn(|i| next[i] - r1[i])
    }

    /// Forgets the warm start: every slack at the reference, every dual 0.
    pub fn cold_start(&mut self) {
        for k in 0..=self.n {
            let a = self.ref_acceleration[k] - self.disturbance;
            self.s_thrust[k] = a;
            self.y_thrust[k] = DVec3::ZERO;
            self.s_dive[k] = a.z;
            self.y_dive[k] = 0.0;
            self.s_speed[k] = self.ref_velocity[k];
            self.y_speed[k] = DVec3::ZERO;
            self.s_jerk[k] = self.ref_jerk[k];
            self.y_jerk[k] = DVec3::ZERO;
        }
        for k in 0..self.n {
            self.s_snap[k] = (self.ref_jerk[k + 1] - self.ref_jerk[k]) / self.h;
            self.y_snap[k] = DVec3::ZERO;
        }
    }

    /// Shifts the slacks and duals one step (the next solve starts where this plan goes).
    pub fn shift_warm_start(&mut self) {
        fn shift<T: Copy>(v: &mut [T]) {
            v.rotate_left(1);
            let n = v.len();
            if n >= 2 {
                v[n - 1] = v[n - 2];
            }
        }
        shift(&mut self.s_thrust);
        shift(&mut self.y_thrust);
        shift(&mut self.s_dive);
        shift(&mut self.y_dive);
        shift(&mut self.s_speed);
        shift(&mut self.y_speed);
        shift(&mut self.s_jerk);
        shift(&mut self.y_jerk);
        shift(&mut self.s_snap);
        shift(&mut self.y_snap);
    }

    /// The state copies' linear term at step `k ≥ 1` on axis `j`: `ρ (r_k − s + y)` for the
    /// speed (v), thrust/tilt and dive (a) and jerk (j) copies.
    #[inline]
    fn state_linear(&self, k: usize, j: usize, rho: f64, rho_jerk: f64) -> V4 {
        let r = self.refs[j][k];
        let v = rho * (r[1] - self.s_speed[k][j] + self.y_speed[k][j]);
        let mut a = rho * (r[2] - self.s_thrust[k][j] + self.y_thrust[k][j]);
        if j == 2 {
            a += rho * (r[2] - self.s_dive[k] + self.y_dive[k]);
        }
        let jerk = rho_jerk * (r[3] - self.s_jerk[k][j] + self.y_jerk[k][j]);
        [0.0, v, a, jerk]
    }

    /// What the iterations of one solve share: the reference states, nominal inputs and
    /// gaps of the problem data, and the gaps through the cached cost-to-go (the same values
    /// the primal step computed at every iteration before, once).
    // Axis index loops: `j` picks the axis of every per-step vector, as the formulas do.
    #[allow(clippy::needless_range_loop)]
    fn prepare(&mut self) {
        for j in 0..3 {
            for k in 0..=self.n {
                self.refs[j][k] = self.reference(k, j);
            }
            for k in 0..self.n {
                self.nominal[j][k] = self.nominal_input(k, j);
                let c = self.reference_gap(k, j);
                self.gap[j][k] = c;
                self.cost_gap[j][k] = mat_vec(&self.cost_to_go[j][k], c);
            }
        }
    }

    /// The primal step: the penalised LQ problem from `x0 = (p, v, a, j)` (absolute), by one
    /// backward and one forward Riccati pass per axis, on the data of [`Self::prepare`]. The
    /// penalties must be the ones the gains were cached with (0: the unconstrained problem,
    /// the slacks ignored).
    // Axis index loops: `j` picks the axis of every per-step vector, as the formulas do.
    #[allow(clippy::needless_range_loop)]
    fn primal(&mut self, x0: [DVec3; NX], rho: f64, rho_jerk: f64, rho_snap: f64) {
        let n = self.n;
        let m = self.model;
        for j in 0..3 {
            let mut lin: V4 = self.state_linear(n, j, rho, rho_jerk);
            for k in (0..n).rev() {
                let pc = self.cost_gap[j][k];
                let pcp: V4 = std::array::from_fn(|i| pc[i] + lin[i]);
                let ubar = self.nominal[j][k];
                let lin_u = rho_snap * (ubar - self.s_snap[k][j] + self.y_snap[k][j]);
                let g = self.gains[j][k];
                let rhs = lin_u + dot(m.b, pcp);
                self.feed[k][j] = rhs / g.h;
                let at = mat_t_vec(&m.a, pcp);
                let own = if k >= 1 {
                    self.state_linear(k, j, rho, rho_jerk)
                } else {
                    [0.0; NX]
                };
                lin = std::array::from_fn(|i| own[i] + at[i] - g.k[i] * rhs);
            }
            // Forward.
            let r0 = self.refs[j][0];
            let mut dx: V4 = std::array::from_fn(|i| x0[i][j] - r0[i]);
            self.v[0][j] = x0[1][j];
            self.acc[0][j] = x0[2][j];
            self.jerk[0][j] = x0[3][j];
            for k in 0..n {
                let g = self.gains[j][k];
                let du = -dot(g.k, dx) - self.feed[k][j];
                self.u[k][j] = self.nominal[j][k] + du;
                let c = self.gap[j][k];
                let next = m.step(dx, du, 0.0);
                dx = std::array::from_fn(|i| next[i] + c[i]);
                let r = self.refs[j][k + 1];
                self.v[k + 1][j] = r[1] + dx[1];
                self.acc[k + 1][j] = r[2] + dx[2];
                self.jerk[k + 1][j] = r[3] + dx[3];
            }
        }
    }

    /// Solves from `x0 = (p0, v0, a0, j0)` (absolute NED) with the current slacks and duals
    /// as the warm start; the plan is in [`Self::u`], [`Self::acc`] and [`Self::jerk`].
    pub fn solve(&mut self, x0: [DVec3; NX], limits: &Limits) -> SolveResult {
        let Settings {
            rho,
            rho_jerk,
            rho_snap,
            max_iterations,
            tolerance,
        } = self.settings;
        let n = self.n;
        self.set_boxes(limits);
        // The jerk's and snap's residuals in the acceleration's units: what they change the
        // acceleration by over one step (h j, h² u).
        let (jerk_scale, snap_scale) = (self.h, self.h * self.h);
        self.prepare();
        let mut iterations = 0;
        while iterations < max_iterations {
            iterations += 1;
            self.primal(x0, rho, rho_jerk, rho_snap);
            let mut primal_res: f64 = 0.0;
            let mut dual_res: f64 = 0.0;
            for k in 1..=n {
                let a = self.acc[k];
                let s = limits.project_thrust_tilt(a + self.y_thrust[k]);
                dual_res = dual_res.max((s - self.s_thrust[k]).abs().max_element());
                self.s_thrust[k] = s;
                self.y_thrust[k] += a - s;
                primal_res = primal_res.max((a - s).abs().max_element());
                let sd = (a.z + self.y_dive[k]).min(limits.max_down_m_s2);
                dual_res = dual_res.max((sd - self.s_dive[k]).abs());
                self.s_dive[k] = sd;
                self.y_dive[k] += a.z - sd;
                primal_res = primal_res.max((a.z - sd).abs());
                let v = self.v[k];
                let s = limits.project_speed(v + self.y_speed[k]);
                dual_res = dual_res.max((s - self.s_speed[k]).abs().max_element());
                self.s_speed[k] = s;
                self.y_speed[k] += v - s;
                primal_res = primal_res.max((v - s).abs().max_element());
                let jk = self.jerk[k];
                let s = (jk + self.y_jerk[k]).clamp(-self.jerk_box[k], self.jerk_box[k]);
                dual_res = dual_res.max(jerk_scale * (s - self.s_jerk[k]).abs().max_element());
                self.s_jerk[k] = s;
                self.y_jerk[k] += jk - s;
                primal_res = primal_res.max(jerk_scale * (jk - s).abs().max_element());
            }
            for k in 0..n {
                let u = self.u[k];
                let s = (u + self.y_snap[k]).clamp(-self.snap_box[k], self.snap_box[k]);
                dual_res = dual_res.max(snap_scale * (s - self.s_snap[k]).abs().max_element());
                self.s_snap[k] = s;
                self.y_snap[k] += u - s;
                primal_res = primal_res.max(snap_scale * (u - s).abs().max_element());
            }
            if primal_res <= tolerance && dual_res <= tolerance {
                return SolveResult {
                    iterations,
                    converged: self.u[0].is_finite() && self.acc[1].is_finite(),
                };
            }
        }
        SolveResult {
            iterations,
            converged: false,
        }
    }

    /// The jerk and snap boxes of this solve, per step. The tilt is `θ = atan(‖a_xy‖ / w_z)`,
    /// `w_z = g − a_z`, so its rate and angular acceleration are about `j_xy / ‖w‖` and
    /// `s_xy / ‖w‖` from the horizontal and `tan θ / ‖w‖` times the vertical's, `‖w‖` the
    /// specific thrust: the horizontal boxes are the limits times `min(‖w_k‖, g)/g`, the
    /// vertical's those over `tan θ_k`, of the acceleration the warm start (or the
    /// reference) expects at step `k`, `tan θ` floored at `TAN_FLOOR`. At hover the thrust
    /// is then free to change (the pickup sag needs it); on a leg at the tilt limit it
    /// changes no faster than the tilt may; and below hover thrust (braking a climb) the
    /// tilt moves no faster than at hover. Without that last factor a far set-point step
    /// braking its climb at 0.4 g of thrust swung the tilt set-point faster than the rotors
    /// could follow (0.13 rad behind it), and the flown velocity left the planned one
    /// (issue 32). The factor is capped at 1: above hover thrust the limits stay the
    /// hover's. (Scaling the horizontal boxes by `w_z / g` was tried before: on the
    /// aggressive leg of `examples/mpc_bench.rs` it tracked worse, 0.29 m RMSE against
    /// 0.19 m.)
    pub fn set_boxes(&mut self, limits: &Limits) {
        // (tan θ, min(‖w‖, g)/g) the warm start expects at step k.
        let expected = |k: usize| {
            let a = self.s_thrust[k];
            let wz = (limits.g - a.z).max(1e-3 * limits.g);
            let wxy = (a.x * a.x + a.y * a.y).sqrt();
            let thrust = (wxy * wxy + wz * wz).sqrt().min(limits.g) / limits.g;
            ((wxy / wz).max(TAN_FLOOR), thrust)
        };
        let (j, s) = (limits.max_jerk_m_s3, limits.max_snap_m_s4);
        for k in 0..=self.n {
            let (tan, f) = expected(k);
            self.jerk_box[k] = DVec3::new(j * f, j * f, j * f / tan);
            if k < self.n {
                let (tan1, f1) = expected(k + 1);
                let (tan, f) = (tan.max(tan1), f.min(f1));
                self.snap_box[k] = DVec3::new(s * f, s * f, s * f / tan);
            }
        }
    }

    /// The snap box of step `k`.
    pub fn snap_box(&self, k: usize) -> DVec3 {
        self.snap_box[k]
    }

    /// The jerk box at step `k` (the command's jerk is kept inside it).
    pub fn jerk_box(&self, k: usize) -> DVec3 {
        self.jerk_box[k]
    }

    /// The snap copy of the first step (inside its box): a safe first move when the solve
    /// did not converge.
    pub fn first_step_slack(&self) -> DVec3 {
        self.s_snap[0]
    }
}
