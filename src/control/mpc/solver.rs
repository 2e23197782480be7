//! The MPC's quadratic program and its structure-exploiting solver: ADMM whose primal step
//! is a Riccati pass with cached gains (the TinyMPC scheme, Nguyen et al., arXiv 2310.16985).
//!
//! **The model, per axis** `j` (x, y, z NED): position, velocity and the commanded
//! acceleration `a`, driven by its rate, the jerk `u`, plus the disturbance acceleration `d̂`:
//! `ṗ = v`, `v̇ = a + d̂`, `ȧ = u`, exact over the step `h` ([`AxisModel`]). Planning the
//! jerk keeps the command continuous across plans (each starts from the acceleration being
//! commanded), which the attitude loop needs: a tilt set-point that jumps at every plan
//! asks the attitude filter for more angular acceleration than the rotors have (2 N·m on
//! 0.24 kg·m²), and a plan of the acceleration itself went unstable. In deviations from the
//! reference (`r_k = (p, v, p̈ − d̂)_ref`, `ū_k = p⃛_ref`, `δx = x − r`, `δu = u − ū`):
//!
//! ```text
//! min  Σ_{k<N} h (q_p δp_k² + q_v δv_k² + r δu_k²) + δx_Nᵀ P_f δx_N
//! s.t. δx_{k+1} = A δx_k + B δu_k + c_k,   c_k = A r_k + B ū_k + e d̂ − r_{k+1}
//!      a_k ∈ 𝒰 = { w = (a_x, a_y, g − a_z) : ‖w_xy‖ ≤ tan θ_max w_z, ‖w‖ ≤ f_max / m̂ }
//!      a_z,k ≤ 0.9 g
//!      ‖v_xy,k‖ ≤ v_max,  |v_z,k| ≤ v_z,max            (k = 1..N)
//!      |u_j,k| ≤ j_max                                  (k = 0..N−1)
//! ```
//!
//! `P_f` is the discrete algebraic Riccati solution of the same weights, so that without
//! constraints the first input is the LQR law whatever `N` (Bellman). `𝒰` is exact: the
//! thrust `m̂‖w‖` is within its limit and the tilt within `θ_max` (roll `asin` and pitch
//! `atan` of the extraction are both below `atan(‖w_xy‖/w_z)`), whatever the yaw; and since
//! it is convex, the command between two knots inside it is inside too.
//!
//! **ADMM** (scaled form, penalty `ρ`): one slack copy per set (`𝒰`, the dive cap, the speed
//! set, the jerk box), each with a closed-form projection: `𝒰` is a cone intersected with a
//! ball centred at its apex, so its projection is the ball's after the cone's. The primal
//! step is the LQ problem with the penalties added, which the Riccati recursion solves in
//! `O(N)` per axis with gains computed once (the penalties are the same at every iteration;
//! only the linear terms change). The cost is separable per axis: the three axes couple only
//! through the slacks. Iterations stop when the primal residual `max|x − s|` and the slacks'
//! change are below the tolerance, or at the cap (a fixed number, never a clock).

use glam::DVec3;

/// A 3-vector of one axis' state `(p, v, a)`.
pub(crate) type V3 = [f64; 3];
/// A 3 × 3 matrix, row-major.
pub(crate) type M3 = [[f64; 3]; 3];

fn mat_vec(m: &M3, v: V3) -> V3 {
    std::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

fn mat_t_vec(m: &M3, v: V3) -> V3 {
    std::array::from_fn(|i| m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2])
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The gains of one axis at one step: `δu = −K δx − d` with `K = H⁻¹ Bᵀ P⁺ A`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct StepGain {
    pub k: V3,
    /// `H = R + Bᵀ P⁺ B`.
    pub h: f64,
}

/// One axis over one step of `h`: `x⁺ = A x + B u + e d̂` for `x = (p, v, a)`, `u` the
/// jerk (exact: a triple integrator under a constant jerk).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AxisModel {
    pub a: M3,
    pub b: V3,
    pub e: V3,
}

impl AxisModel {
    /// The model of step `h_s` [s].
    pub fn new(h_s: f64) -> Self {
        let h = h_s;
        Self {
            a: [[1.0, h, 0.5 * h * h], [0.0, 1.0, h], [0.0, 0.0, 1.0]],
            b: [h * h * h / 6.0, 0.5 * h * h, h],
            e: [0.5 * h * h, h, 0.0],
        }
    }

    /// `A x + B u + e d`.
    #[inline]
    pub fn step(&self, x: V3, u: f64, d: f64) -> V3 {
        let ax = mat_vec(&self.a, x);
        std::array::from_fn(|i| ax[i] + self.b[i] * u + self.e[i] * d)
    }

    /// One Riccati step backwards from `P⁺` with stage weights `Q = diag(q)`, `R = r`: the
    /// gain and `P = Q + Aᵀ P⁺ A − Kᵀ H K` (symmetrised).
    // Index loops: the 3 × 3 products and the symmetrisation read as the formulas do.
    #[allow(clippy::needless_range_loop)]
    pub fn riccati_step(&self, p_next: &M3, q: V3, r: f64) -> (StepGain, M3) {
        let pb = mat_vec(p_next, self.b);
        let h = r + dot(self.b, pb);
        // Bᵀ P⁺ A = (P⁺ B)ᵀ A.
        let bpa = mat_t_vec(&self.a, pb);
        let k = bpa.map(|x| x / h);
        let mut pa = [[0.0; 3]; 3];
        for (i, row) in pa.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = (0..3).map(|l| p_next[i][l] * self.a[l][j]).sum();
            }
        }
        let mut p = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let apa: f64 = (0..3).map(|l| self.a[l][i] * pa[l][j]).sum();
                p[i][j] = apa - k[i] * h * k[j] + if i == j { q[i] } else { 0.0 };
            }
        }
        for i in 0..3 {
            for j in 0..i {
                let mean = 0.5 * (p[i][j] + p[j][i]);
                p[i][j] = mean;
                p[j][i] = mean;
            }
        }
        (StepGain { k, h }, p)
    }

    /// The discrete algebraic Riccati solution of `Q = diag(q)`, `R = r` by fixed-point
    /// iteration from `Q` (capped; `None` if it does not settle to 1e-14 relative).
    pub fn dare(&self, q: V3, r: f64) -> Option<M3> {
        let mut p = [[q[0], 0.0, 0.0], [0.0, q[1], 0.0], [0.0, 0.0, q[2]]];
        for _ in 0..200_000 {
            let (_, next) = self.riccati_step(&p, q, r);
            let (mut change, mut size) = (0.0, 0.0);
            for i in 0..3 {
                for j in 0..3 {
                    change += (next[i][j] - p[i][j]).abs();
                    size += next[i][j].abs();
                }
            }
            p = next;
            if change <= 1e-14 * size {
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
    /// Largest jerk per axis [m/s³].
    pub max_jerk_m_s3: f64,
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
    /// Per-step ADMM penalty of the state copies (thrust/tilt, dive, speed) (`h ρ`).
    pub rho: f64,
    /// Per-step ADMM penalty of the jerk copy.
    pub rho_jerk: f64,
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

/// The QP of one horizon and its ADMM state (kept between solves for the warm start).
#[derive(Debug, Clone)]
pub(crate) struct Qp {
    pub n: usize,
    pub model: AxisModel,
    /// Stage weights per axis `h (q_p, q_v, 0)` and `h r`.
    pub q: [V3; 3],
    pub r: V3,
    /// Terminal cost per axis (the DARE solution).
    pub terminal: [M3; 3],
    /// Penalised Riccati gains per axis and step.
    gains: [Vec<StepGain>; 3],
    /// Penalised cost-to-go per axis, `P_{k+1}` at index k.
    cost_to_go: [Vec<M3>; 3],
    pub settings: Settings,
    // The problem data of this solve (absolute NED), set by the caller.
    /// Reference positions, velocities (k = 0..N), accelerations and jerks (k = 0..N).
    pub ref_position: Vec<DVec3>,
    pub ref_velocity: Vec<DVec3>,
    pub ref_acceleration: Vec<DVec3>,
    pub ref_jerk: Vec<DVec3>,
    /// Disturbance acceleration estimate [m/s²].
    pub disturbance: DVec3,
    // Iterates.
    /// Inputs `u_k`: the jerk (absolute) [m/s³].
    pub u: Vec<DVec3>,
    /// Predicted velocities `v_k` and commanded accelerations `a_k`, k = 0..N.
    pub v: Vec<DVec3>,
    pub acc: Vec<DVec3>,
    s_thrust: Vec<DVec3>,
    y_thrust: Vec<DVec3>,
    s_dive: Vec<f64>,
    y_dive: Vec<f64>,
    s_speed: Vec<DVec3>,
    y_speed: Vec<DVec3>,
    s_jerk: Vec<DVec3>,
    y_jerk: Vec<DVec3>,
    /// Scratch: the feed-forward `d_k` per axis.
    feed: Vec<[f64; 3]>,
}

impl Qp {
    /// The QP of `n` steps of `h`, weights `(q_p, q_v, r)` per axis (continuous-time
    /// units: the stage cost is `h` times them); `None` if a terminal cost does not settle.
    pub fn new(n: usize, h: f64, weights: [[f64; 3]; 3], settings: Settings) -> Option<Qp> {
        let model = AxisModel::new(h);
        let q = weights.map(|w| [w[0] * h, w[1] * h, 0.0]);
        let r = weights.map(|w| w[2] * h);
        let mut terminal = [[[0.0; 3]; 3]; 3];
        for j in 0..3 {
            terminal[j] = model.dare(q[j], r[j])?;
        }
        let mut qp = Qp {
            n,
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
            s_thrust: vec![DVec3::ZERO; n + 1],
            y_thrust: vec![DVec3::ZERO; n + 1],
            s_dive: vec![0.0; n + 1],
            y_dive: vec![0.0; n + 1],
            s_speed: vec![DVec3::ZERO; n + 1],
            y_speed: vec![DVec3::ZERO; n + 1],
            s_jerk: vec![DVec3::ZERO; n],
            y_jerk: vec![DVec3::ZERO; n],
            feed: vec![[0.0; 3]; n],
        };
        qp.cache_gains(settings.rho, settings.rho_jerk);
        Some(qp)
    }

    /// Penalised gains for penalties `rho` (state copies) and `rho_jerk` (0 and 0: the
    /// plain unconstrained LQ problem).
    pub fn cache_gains(&mut self, rho: f64, rho_jerk: f64) {
        for j in 0..3 {
            // State copies at k = 1..N: speed (v), thrust/tilt (a), and on z the dive cap (a).
            let acc_copies = if j == 2 { 2.0 } else { 1.0 };
            let r_pen = self.r[j] + rho_jerk;
            let mut p = self.terminal[j];
            p[1][1] += rho;
            p[2][2] += rho * acc_copies;
            let mut gains = vec![StepGain::default(); self.n];
            let mut ctg = vec![[[0.0; 3]; 3]; self.n];
            for k in (0..self.n).rev() {
                ctg[k] = p;
                let mut q = self.q[j];
                if k >= 1 {
                    q[1] += rho;
                    q[2] += rho * acc_copies;
                }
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

    /// Reference state `r_k` on axis `j`: `(p, v, p̈ − d̂)`.
    #[inline]
    fn reference(&self, k: usize, j: usize) -> V3 {
        [
            self.ref_position[k][j],
            self.ref_velocity[k][j],
            self.ref_acceleration[k][j] - self.disturbance[j],
        ]
    }

    /// Nominal input `ū_k` on axis `j`: the reference's jerk.
    #[inline]
    pub fn nominal_input(&self, k: usize, j: usize) -> f64 {
        self.ref_jerk[k][j]
    }

    /// `c_k = A r_k + B ū_k + e d̂ − r_{k+1}` on axis `j`: how far the reference itself
    /// leaves the model (0 for a hold).
    #[inline]
    fn reference_gap(&self, k: usize, j: usize) -> V3 {
        let next = self.model.step(
            self.reference(k, j),
            self.nominal_input(k, j),
            self.disturbance[j],
        );
        let r1 = self.reference(k + 1, j);
        [next[0] - r1[0], next[1] - r1[1], next[2] - r1[2]]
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
        }
        for k in 0..self.n {
            self.s_jerk[k] = self.ref_jerk[k];
            self.y_jerk[k] = DVec3::ZERO;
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
    }

    /// The state copies' linear term at step `k ≥ 1` on axis `j`: `ρ (r_k − s + y)` for the
    /// speed (v) and thrust/tilt and dive (a) copies.
    #[inline]
    fn state_linear(&self, k: usize, j: usize, rho: f64) -> V3 {
        let r = self.reference(k, j);
        let v = rho * (r[1] - self.s_speed[k][j] + self.y_speed[k][j]);
        let mut a = rho * (r[2] - self.s_thrust[k][j] + self.y_thrust[k][j]);
        if j == 2 {
            a += rho * (r[2] - self.s_dive[k] + self.y_dive[k]);
        }
        [0.0, v, a]
    }

    /// The primal step: the penalised LQ problem from `x0 = (p, v, a)` (absolute), by one
    /// backward and one forward Riccati pass per axis. `rho` must be the penalty the gains
    /// were cached with (0: the unconstrained problem, the slacks ignored).
    pub fn primal(&mut self, p0: DVec3, v0: DVec3, a0: DVec3, rho: f64, rho_jerk: f64) {
        let n = self.n;
        let m = self.model;
        for j in 0..3 {
            let mut lin: V3 = self.state_linear(n, j, rho);
            for k in (0..n).rev() {
                let p = &self.cost_to_go[j][k];
                let c = self.reference_gap(k, j);
                let pc = mat_vec(p, c);
                let pcp: V3 = std::array::from_fn(|i| pc[i] + lin[i]);
                let ubar = self.nominal_input(k, j);
                let lin_u = rho_jerk * (ubar - self.s_jerk[k][j] + self.y_jerk[k][j]);
                let g = self.gains[j][k];
                let rhs = lin_u + dot(m.b, pcp);
                self.feed[k][j] = rhs / g.h;
                let at = mat_t_vec(&m.a, pcp);
                let own = if k >= 1 {
                    self.state_linear(k, j, rho)
                } else {
                    [0.0; 3]
                };
                lin = std::array::from_fn(|i| own[i] + at[i] - g.k[i] * rhs);
            }
            // Forward.
            let r0 = self.reference(0, j);
            let mut dx: V3 = [p0[j] - r0[0], v0[j] - r0[1], a0[j] - r0[2]];
            self.v[0][j] = v0[j];
            self.acc[0][j] = a0[j];
            for k in 0..n {
                let g = self.gains[j][k];
                let du = -dot(g.k, dx) - self.feed[k][j];
                self.u[k][j] = self.nominal_input(k, j) + du;
                let c = self.reference_gap(k, j);
                let next = m.step(dx, du, 0.0);
                dx = std::array::from_fn(|i| next[i] + c[i]);
                let r = self.reference(k + 1, j);
                self.v[k + 1][j] = r[1] + dx[1];
                self.acc[k + 1][j] = r[2] + dx[2];
            }
        }
    }

    /// Solves from `x0 = (p0, v0, a0)` (absolute NED) with the current slacks and duals as
    /// the warm start; the plan is in [`Self::u`] and [`Self::acc`].
    pub fn solve(&mut self, p0: DVec3, v0: DVec3, a0: DVec3, limits: &Limits) -> SolveResult {
        let Settings {
            rho,
            rho_jerk,
            max_iterations,
            tolerance,
        } = self.settings;
        let n = self.n;
        let jerk = DVec3::splat(limits.max_jerk_m_s3);
        let mut iterations = 0;
        while iterations < max_iterations {
            iterations += 1;
            self.primal(p0, v0, a0, rho, rho_jerk);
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
            }
            for k in 0..n {
                let u = self.u[k];
                let s = (u + self.y_jerk[k]).clamp(-jerk, jerk);
                dual_res = dual_res.max((s - self.s_jerk[k]).abs().max_element());
                self.s_jerk[k] = s;
                self.y_jerk[k] += u - s;
                primal_res = primal_res.max((u - s).abs().max_element());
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

    /// The slack copies of the first step (jerk within its box, the next acceleration inside
    /// the thrust and tilt limits): a safe first move when the solve did not converge.
    pub fn first_step_slacks(&self) -> (DVec3, DVec3) {
        (self.s_jerk[0], self.s_thrust[1])
    }
}
