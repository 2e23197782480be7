//! The MPC's quadratic program and its structure-exploiting solver: ADMM whose primal step
//! is a Riccati pass with cached gains (the TinyMPC scheme, Nguyen et al., arXiv 2310.16985).
//!
//! **The problem.** Per axis `j` (x, y, z NED) a double integrator with step `h`, exact ZOH:
//! `p⁺ = p + h v + ½h² a`, `v⁺ = v + h a` (`a` the commanded acceleration plus the
//! estimated disturbance `d̂`). In deviations from the reference (`δx_k = x_k − r_k`,
//! `δu_k = u_k − ū_k`, `ū_k = p̈_ref,k − d̂`):
//!
//! ```text
//! min  Σ_{k<N} h (q_p δp_k² + q_v δv_k² + r δu_k²) + δx_Nᵀ P_f δx_N
//! s.t. δx_{k+1} = A δx_k + B δu_k + c_k,   c_k = A r_k + B p̈_ref,k − r_{k+1}
//!      u_k ∈ 𝒰 = { w = (u_x, u_y, g − u_z) : ‖w_xy‖ ≤ tan θ_max w_z, ‖w‖ ≤ f_max / m̂ }
//!      u_z,k ≤ 0.9 g
//!      ‖v_xy,k‖ ≤ v_max,  |v_z,k| ≤ v_z,max            (k = 1..N)
//! ```
//!
//! `P_f` is the discrete algebraic Riccati solution of the same weights, so that without
//! constraints the first input is the LQR law whatever `N` (Bellman). `𝒰` is exact: the
//! thrust `m̂‖w‖` is within its limit and the tilt within `θ_max` (roll `asin` and pitch
//! `atan` of the extraction are both below `atan(‖w_xy‖/w_z)`), whatever the yaw.
//!
//! **ADMM** (scaled form, penalty `ρ`): one slack copy per set (`𝒰`, the dive cap, the speed
//! set), each with a closed-form projection: `𝒰` is a cone intersected with a ball centred at
//! its apex, so its projection is the ball's after the cone's. The primal step is the LQ
//! problem with the penalties added, which the Riccati recursion solves in `O(N)` per axis
//! with gains computed once (the penalties are the same at every iteration; only the linear
//! terms change). The cost is separable per axis: the three axes couple only through the
//! slacks. Iterations stop when the primal residual `max|u − s|` and the dual residual
//! `ρ max|s − s_prev|` are below the tolerance, or at the cap (a fixed number, never a clock).

use glam::DVec3;

/// A 2 × 2 symmetric matrix `[[a, b], [b, c]]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Sym2 {
    pub a: f64,
    pub b: f64,
    pub c: f64,
}

/// The gains of one axis at one step: `δu = −K δx − d` with `K = H⁻¹ Bᵀ P⁺ A`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct StepGain {
    /// `K` [1/s², 1/s].
    pub k: [f64; 2],
    /// `H = R + Bᵀ P⁺ B`.
    pub h: f64,
}

/// The double integrator of step `h`: `A = [[1, h], [0, 1]]`, `B = [h²/2, h]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Integrator {
    pub h: f64,
    pub b0: f64,
}

impl Integrator {
    pub fn new(h: f64) -> Self {
        Self { h, b0: 0.5 * h * h }
    }
    /// `A x + B u`.
    #[inline]
    pub fn step(&self, x: [f64; 2], u: f64) -> [f64; 2] {
        [x[0] + self.h * x[1] + self.b0 * u, x[1] + self.h * u]
    }
    /// `Bᵀ v`.
    #[inline]
    fn bt(&self, v: [f64; 2]) -> f64 {
        self.b0 * v[0] + self.h * v[1]
    }
    /// `Aᵀ v`.
    #[inline]
    fn at(&self, v: [f64; 2]) -> [f64; 2] {
        [v[0], self.h * v[0] + v[1]]
    }
    /// `P v`.
    #[inline]
    fn mul(p: Sym2, v: [f64; 2]) -> [f64; 2] {
        [p.a * v[0] + p.b * v[1], p.b * v[0] + p.c * v[1]]
    }

    /// One Riccati step backwards from `P⁺` with stage weights `Q = diag(qp, qv)`, `R = r`:
    /// the gain and `P = Q + Aᵀ P⁺ A − Kᵀ H K`.
    pub fn riccati_step(&self, p_next: Sym2, qp: f64, qv: f64, r: f64) -> (StepGain, Sym2) {
        // P⁺ A = [[a, a h + b], [b, b h + c]]; Bᵀ P⁺ = [b0 a + h b, b0 b + h c].
        let bp = [
            self.b0 * p_next.a + self.h * p_next.b,
            self.b0 * p_next.b + self.h * p_next.c,
        ];
        let h = r + bp[0] * self.b0 + bp[1] * self.h;
        let bpa = [bp[0], bp[0] * self.h + bp[1]];
        let k = [bpa[0] / h, bpa[1] / h];
        // Aᵀ P⁺ A
        let apa = Sym2 {
            a: p_next.a,
            b: p_next.a * self.h + p_next.b,
            c: p_next.a * self.h * self.h + 2.0 * p_next.b * self.h + p_next.c,
        };
        let p = Sym2 {
            a: qp + apa.a - k[0] * h * k[0],
            b: apa.b - k[0] * h * k[1],
            c: qv + apa.c - k[1] * h * k[1],
        };
        (StepGain { k, h }, p)
    }

    /// The discrete algebraic Riccati solution of `Q = diag(qp, qv)`, `R = r` by fixed-point
    /// iteration from `Q` (capped; `None` if it does not settle to 1e-15 relative).
    pub fn dare(&self, qp: f64, qv: f64, r: f64) -> Option<Sym2> {
        let mut p = Sym2 { a: qp, b: 0.0, c: qv };
        for _ in 0..200_000 {
            let (_, next) = self.riccati_step(p, qp, qv, r);
            let change = (next.a - p.a).abs() + (next.b - p.b).abs() + (next.c - p.c).abs();
            let size = next.a.abs() + next.b.abs() + next.c.abs();
            p = next;
            if change <= 1e-15 * size {
                return Some(p);
            }
        }
        None
    }
}

/// What one solve is given.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Limits {
    /// `tan θ_max` (with a hair of margin).
    pub tan_tilt: f64,
    /// `f_max / m̂` [m/s²].
    pub max_specific_thrust: f64,
    /// Largest downward commanded acceleration `0.9 g` [m/s²].
    pub max_down_m_s2: f64,
    /// Gravity [m/s²].
    pub g: f64,
    /// Horizontal speed limit [m/s].
    pub max_speed_m_s: f64,
    /// Vertical speed limit [m/s].
    pub max_vertical_speed_m_s: f64,
}

impl Limits {
    /// The projection of the commanded acceleration `u` (NED) onto `𝒰`: onto the tilt cone
    /// `‖w_xy‖ ≤ tan θ w_z` (apex at `u = g e₃`), then onto the thrust ball around the apex.
    pub fn project_thrust_tilt(&self, u: DVec3) -> DVec3 {
        let (wx, wy, wz) = (u.x, u.y, self.g - u.z);
        let s = (wx * wx + wy * wy).sqrt();
        let alpha = self.tan_tilt;
        let (mut px, mut py, mut pz) = (wx, wy, wz);
        if s > alpha * wz {
            if alpha * s <= -wz {
                (px, py, pz) = (0.0, 0.0, 0.0);
            } else {
                // Onto the boundary ray (x̂ sin θ, cos θ): the length of w along it.
                let cos = 1.0 / (1.0 + alpha * alpha).sqrt();
                let sin = alpha * cos;
                let along = s * sin + wz * cos;
                let radial = along * sin;
                (px, py, pz) = (wx / s * radial, wy / s * radial, along * cos);
            }
        }
        let norm = (px * px + py * py + pz * pz).sqrt();
        if norm > self.max_specific_thrust {
            let f = self.max_specific_thrust / norm;
            (px, py, pz) = (px * f, py * f, pz * f);
        }
        DVec3::new(px, py, self.g - pz)
    }

    /// The projection of a velocity onto the speed set (a disk times an interval).
    pub fn project_speed(&self, v: DVec3) -> DVec3 {
        let s = (v.x * v.x + v.y * v.y).sqrt();
        let f = if s > self.max_speed_m_s {
            self.max_speed_m_s / s
        } else {
            1.0
        };
        DVec3::new(
            v.x * f,
            v.y * f,
            v.z.clamp(-self.max_vertical_speed_m_s, self.max_vertical_speed_m_s),
        )
    }

    /// How far `u` is inside the input limits (the smallest of the three margins, in m/s²;
    /// negative outside).
    pub fn input_margin(&self, u: DVec3) -> f64 {
        let (wxy, wz) = ((u.x * u.x + u.y * u.y).sqrt(), self.g - u.z);
        let tilt = (self.tan_tilt * wz - wxy) / (1.0 + self.tan_tilt * self.tan_tilt).sqrt();
        let thrust = self.max_specific_thrust - (wxy * wxy + wz * wz).sqrt();
        let dive = self.max_down_m_s2 - u.z;
        tilt.min(thrust).min(dive)
    }
}

/// The solver's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Settings {
    /// Per-step ADMM penalty (`h ρ`).
    pub rho: f64,
    /// Iteration cap.
    pub max_iterations: u32,
    /// Primal and dual residual tolerance [m/s², m/s].
    pub tolerance: f64,
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SolveResult {
    /// Iterations spent.
    pub iterations: u32,
    /// Both residuals within the tolerance.
    pub converged: bool,
}

/// The QP of one horizon and its ADMM state (kept between solves for the warm start).
#[derive(Debug, Clone)]
pub(crate) struct Qp {
    pub n: usize,
    pub model: Integrator,
    /// Stage weights per axis `(h q_p, h q_v, h r)`.
    pub weights: [[f64; 3]; 3],
    /// Terminal cost per axis (the DARE solution).
    pub terminal: [Sym2; 3],
    /// Penalised Riccati gains per axis and step (`N` of them).
    gains: [Vec<StepGain>; 3],
    /// Penalised cost-to-go per axis, `P_1..P_N` (index k − 1).
    cost_to_go: [Vec<Sym2>; 3],
    pub settings: Settings,
    // The problem data of this solve (absolute NED), set by the caller.
    /// Reference states `r_k = (p, v)`, k = 0..N.
    pub ref_position: Vec<DVec3>,
    pub ref_velocity: Vec<DVec3>,
    /// Reference accelerations `p̈_ref,k`, k = 0..N−1.
    pub ref_acceleration: Vec<DVec3>,
    /// Disturbance acceleration estimate [m/s²].
    pub disturbance: DVec3,
    // Iterates.
    /// Inputs `u_k` (absolute commanded acceleration).
    pub u: Vec<DVec3>,
    /// Predicted velocities `v_k`, k = 0..N.
    pub v: Vec<DVec3>,
    s_input: Vec<DVec3>,
    y_input: Vec<DVec3>,
    s_dive: Vec<f64>,
    y_dive: Vec<f64>,
    s_speed: Vec<DVec3>,
    y_speed: Vec<DVec3>,
    /// Scratch: the linear terms of the value function per axis, `p_k`.
    lin: Vec<[[f64; 2]; 3]>,
    /// Scratch: the feed-forward `d_k` per axis.
    feed: Vec<[f64; 3]>,
}

impl Qp {
    /// The QP of `n` steps of `h` with weights `(q_p, q_v, r)` per axis (continuous-time
    /// units: the stage cost is `h` times them); `None` if a terminal cost does not settle.
    pub fn new(n: usize, h: f64, weights: [[f64; 3]; 3], settings: Settings) -> Option<Qp> {
        let model = Integrator::new(h);
        let weights = weights.map(|w| w.map(|x| x * h));
        let mut terminal = [Sym2::default(); 3];
        for j in 0..3 {
            let [qp, qv, r] = weights[j];
            terminal[j] = model.dare(qp, qv, r)?;
        }
        let mut qp = Qp {
            n,
            model,
            weights,
            terminal,
            gains: Default::default(),
            cost_to_go: Default::default(),
            settings,
            ref_position: vec![DVec3::ZERO; n + 1],
            ref_velocity: vec![DVec3::ZERO; n + 1],
            ref_acceleration: vec![DVec3::ZERO; n],
            disturbance: DVec3::ZERO,
            u: vec![DVec3::ZERO; n],
            v: vec![DVec3::ZERO; n + 1],
            s_input: vec![DVec3::ZERO; n],
            y_input: vec![DVec3::ZERO; n],
            s_dive: vec![0.0; n],
            y_dive: vec![0.0; n],
            s_speed: vec![DVec3::ZERO; n + 1],
            y_speed: vec![DVec3::ZERO; n + 1],
            lin: vec![[[0.0; 2]; 3]; n + 1],
            feed: vec![[0.0; 3]; n],
        };
        qp.cache_gains(settings.rho);
        Some(qp)
    }

    /// Penalised gains for penalty `rho` (0: the plain unconstrained LQ problem).
    pub fn cache_gains(&mut self, rho: f64) {
        for j in 0..3 {
            let [qp, qv, r] = self.weights[j];
            // Input copies on axis j: the thrust/tilt set (all axes) and the dive cap (z).
            let r_pen = r + rho * if j == 2 { 2.0 } else { 1.0 };
            let mut p = self.terminal[j];
            p.c += rho;
            let mut gains = vec![StepGain::default(); self.n];
            let mut ctg = vec![Sym2::default(); self.n];
            for k in (0..self.n).rev() {
                ctg[k] = p;
                let qv_k = if k >= 1 { qv + rho } else { qv };
                let (gain, prev) = self.model.riccati_step(p, qp, qv_k, r_pen);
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

    /// Forgets the warm start.
    pub fn cold_start(&mut self) {
        for k in 0..self.n {
            self.s_input[k] = self.ref_acceleration[k] - self.disturbance;
            self.y_input[k] = DVec3::ZERO;
            self.s_dive[k] = self.s_input[k].z;
            self.y_dive[k] = 0.0;
        }
        for k in 0..=self.n {
            self.s_speed[k] = self.ref_velocity[k];
            self.y_speed[k] = DVec3::ZERO;
        }
    }

    /// Shifts the slacks and duals one step (the next solve starts where this plan goes).
    pub fn shift_warm_start(&mut self) {
        self.s_input.rotate_left(1);
        self.y_input.rotate_left(1);
        self.s_dive.rotate_left(1);
        self.y_dive.rotate_left(1);
        self.s_speed.rotate_left(1);
        self.y_speed.rotate_left(1);
        let (n, m) = (self.n, self.n - 1);
        self.s_input[m] = self.s_input[m.saturating_sub(1)];
        self.y_input[m] = self.y_input[m.saturating_sub(1)];
        self.s_dive[m] = self.s_dive[m.saturating_sub(1)];
        self.y_dive[m] = self.y_dive[m.saturating_sub(1)];
        self.s_speed[n] = self.s_speed[n - 1];
        self.y_speed[n] = self.y_speed[n - 1];
    }

    /// The primal step: the penalised LQ problem from `x0 = (p, v)` (absolute), by one
    /// backward and one forward Riccati pass per axis. `rho` must be the penalty the gains
    /// were cached with (0 with no slacks: the unconstrained problem).
    pub fn primal(&mut self, p0: DVec3, v0: DVec3, rho: f64) {
        let n = self.n;
        let m = self.model;
        for j in 0..3 {
            // Terminal linear term: the speed copy at N.
            let e_n = self.ref_velocity[n][j] - self.s_speed[n][j] + self.y_speed[n][j];
            let mut lin = [0.0, rho * e_n];
            self.lin[n][j] = lin;
            for k in (0..n).rev() {
                let p = self.cost_to_go[j][k];
                let c = self.reference_gap(k, j);
                let pc = Integrator::mul(p, c);
                let pcp = [pc[0] + lin[0], pc[1] + lin[1]];
                let ubar = self.ref_acceleration[k][j] - self.disturbance[j];
                let mut lin_u = rho * (ubar - self.s_input[k][j] + self.y_input[k][j]);
                if j == 2 {
                    lin_u += rho * (ubar - self.s_dive[k] + self.y_dive[k]);
                }
                let g = self.gains[j][k];
                let rhs = lin_u + m.bt(pcp);
                let d = rhs / g.h;
                self.feed[k][j] = d;
                let at = m.at(pcp);
                let lin_x_v = if k >= 1 {
                    let e = self.ref_velocity[k][j] - self.s_speed[k][j] + self.y_speed[k][j];
                    rho * e
                } else {
                    0.0
                };
                lin = [at[0] - g.k[0] * rhs, lin_x_v + at[1] - g.k[1] * rhs];
                self.lin[k][j] = lin;
            }
            // Forward.
            let mut dx = [p0[j] - self.ref_position[0][j], v0[j] - self.ref_velocity[0][j]];
            self.v[0][j] = v0[j];
            for k in 0..n {
                let g = self.gains[j][k];
                let du = -g.k[0] * dx[0] - g.k[1] * dx[1] - self.feed[k][j];
                self.u[k][j] = self.ref_acceleration[k][j] - self.disturbance[j] + du;
                let c = self.reference_gap(k, j);
                let next = m.step(dx, du);
                dx = [next[0] + c[0], next[1] + c[1]];
                self.v[k + 1][j] = self.ref_velocity[k + 1][j] + dx[1];
            }
        }
    }

    /// `c_k = A r_k + B p̈_ref,k − r_{k+1}` on axis `j`: how far the reference itself leaves
    /// the model (0 for a hold and for any reference that is a double integrator's path).
    #[inline]
    fn reference_gap(&self, k: usize, j: usize) -> [f64; 2] {
        let r = [self.ref_position[k][j], self.ref_velocity[k][j]];
        let next = self.model.step(r, self.ref_acceleration[k][j]);
        [
            next[0] - self.ref_position[k + 1][j],
            next[1] - self.ref_velocity[k + 1][j],
        ]
    }

    /// Solves from `x0 = (p0, v0)` (absolute NED) with the current slacks and duals as the
    /// warm start; the plan is in [`Self::u`].
    pub fn solve(&mut self, p0: DVec3, v0: DVec3, limits: &Limits) -> SolveResult {
        let Settings {
            rho,
            max_iterations,
            tolerance,
        } = self.settings;
        let n = self.n;
        let mut iterations = 0;
        while iterations < max_iterations {
            iterations += 1;
            self.primal(p0, v0, rho);
            let mut primal_res: f64 = 0.0;
            let mut dual_res: f64 = 0.0;
            for k in 0..n {
                let u = self.u[k];
                let s = limits.project_thrust_tilt(u + self.y_input[k]);
                dual_res = dual_res.max((s - self.s_input[k]).abs().max_element());
                self.s_input[k] = s;
                self.y_input[k] += u - s;
                primal_res = primal_res.max((u - s).abs().max_element());
                let sd = (u.z + self.y_dive[k]).min(limits.max_down_m_s2);
                dual_res = dual_res.max((sd - self.s_dive[k]).abs());
                self.s_dive[k] = sd;
                self.y_dive[k] += u.z - sd;
                primal_res = primal_res.max((u.z - sd).abs());
            }
            for k in 1..=n {
                let v = self.v[k];
                let s = limits.project_speed(v + self.y_speed[k]);
                dual_res = dual_res.max((s - self.s_speed[k]).abs().max_element());
                self.s_speed[k] = s;
                self.y_speed[k] += v - s;
                primal_res = primal_res.max((v - s).abs().max_element());
            }
            // The dual residual as the slacks' own change (m/s², m/s), like the primal one.
            if primal_res <= tolerance && dual_res <= tolerance {
                return SolveResult {
                    iterations,
                    converged: self.u[0].is_finite(),
                };
            }
        }
        SolveResult {
            iterations,
            converged: false,
        }
    }
}
